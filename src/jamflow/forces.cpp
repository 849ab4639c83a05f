// Force loop: one branch-free kernel templated on whether contact measures are accumulated (off on
// ordinary steps) and whether the closing half kick is fused in; plus the O(N²) reference.
#include "jamflow/forces.hpp"

#include <algorithm>
#include <cmath>
#if defined(__AVX2__)
#include <immintrin.h>
#endif

namespace jamflow {

ContactMeasures& ContactMeasures::operator+=(const ContactMeasures& o) {
  for (int a = 0; a < 6; ++a) {
    elastic[a] += o.elastic[a];
    dashpot[a] += o.dashpot[a];
  }
  elastic_energy += o.elastic_energy;
  dissipation += o.dissipation;
  contacts += o.contacts;
  max_overlap = std::max(max_overlap, o.max_overlap);
  return *this;
}

namespace {

// Adds one contact's share (weight 1/2 for a full list) to the measures. f, f_dash along n.
inline void accumulateMeasures(ContactMeasures& m, double dx, double dy, double dz, double nx, double ny, double nz,
                               double h, double f_dash, double vn, double weight, const HookeDashpot& law) {
  const double fe = law.k * h * weight;
  const double fd = f_dash * weight;
  const double rn[6][2] = {{dx, nx}, {dy, ny}, {dz, nz}, {dx, ny}, {dx, nz}, {dy, nz}};
  for (int a = 0; a < 6; ++a) {
    m.elastic[a] += rn[a][0] * rn[a][1] * fe;
    m.dashpot[a] += rn[a][0] * rn[a][1] * fd;
  }
  m.elastic_energy += law.elasticEnergy(h) * weight;
  m.dissipation += -f_dash * vn * weight;
  m.contacts += weight;
  m.max_overlap = std::max(m.max_overlap, h);
}


#if defined(__AVX2__)
// Four neighbours per iteration: their two 32-byte halves are loaded and transposed into lane vectors.
inline void transpose4(__m256d a, __m256d b, __m256d c, __m256d d, __m256d& w, __m256d& x, __m256d& y, __m256d& z) {
  const __m256d ab_lo = _mm256_unpacklo_pd(a, b);  // a0 b0 a2 b2
  const __m256d ab_hi = _mm256_unpackhi_pd(a, b);  // a1 b1 a3 b3
  const __m256d cd_lo = _mm256_unpacklo_pd(c, d);
  const __m256d cd_hi = _mm256_unpackhi_pd(c, d);
  w = _mm256_permute2f128_pd(ab_lo, cd_lo, 0x20);  // a0 b0 c0 d0
  x = _mm256_permute2f128_pd(ab_hi, cd_hi, 0x20);
  y = _mm256_permute2f128_pd(ab_lo, cd_lo, 0x31);
  z = _mm256_permute2f128_pd(ab_hi, cd_hi, 0x31);
}

inline double horizontalSum(__m256d v) {
  alignas(32) double t[4];
  _mm256_store_pd(t, v);
  return (t[0] + t[1]) + (t[2] + t[3]);
}

inline double horizontalMax(__m256d v) {
  alignas(32) double t[4];
  _mm256_store_pd(t, v);
  return std::max(std::max(t[0], t[1]), std::max(t[2], t[3]));
}

template <bool Measure, bool Kick>
ContactMeasures forceKernel(const KernelParticle* __restrict P, std::size_t n, Particles& p, const NeighborList& list,
                            const LeesEdwardsBox& box, const HookeDashpot& law, double kick_dt) {
  double* __restrict fx = p.fx.data();
  double* __restrict fy = p.fy.data();
  double* __restrict fz = p.fz.data();
  double* __restrict vx = p.vx.data();
  double* __restrict vy = p.vy.data();
  double* __restrict vz = p.vz.data();
  const __m256d k = _mm256_set1_pd(law.k), zeta = _mm256_set1_pd(law.zeta);
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0), half = _mm256_set1_pd(0.5);
  const bool clip = law.clip_attractive;
  const double kick = kick_dt / p.mass;
  const __m256d lane = _mm256_set_pd(3.0, 2.0, 1.0, 0.0);

  constexpr std::size_t kBlock = 1024;
  const std::size_t nblocks = (n + kBlock - 1) / kBlock;
  static thread_local std::vector<ContactMeasures> block_measures;
  if constexpr (Measure) block_measures.assign(nblocks, ContactMeasures{});
  ContactMeasures* measures = block_measures.data();

#pragma omp parallel for schedule(static)
  for (std::size_t b = 0; b < nblocks; ++b) {
    // Measure accumulators (per lane): 6 elastic, 6 dashpot, energy, dissipation, contacts, max overlap.
    __m256d acc[16];
    if constexpr (Measure)
      for (auto& a : acc) a = zero;
    const std::size_t end = std::min(n, (b + 1) * kBlock);
    for (std::size_t i = b * kBlock; i < end; ++i) {
      const std::uint32_t* __restrict nb = list.neighbors(i);
      const std::uint32_t cnt = list.count(i);
      const KernelParticle& pi = P[i];
      const __m256d xi = _mm256_set1_pd(pi.x), yi = _mm256_set1_pd(pi.y), zi = _mm256_set1_pd(pi.z);
      const __m256d ri = _mm256_set1_pd(pi.radius);
      const __m256d vxi = _mm256_set1_pd(pi.vx), vyi = _mm256_set1_pd(pi.vy), vzi = _mm256_set1_pd(pi.vz);
      const __m256d count = _mm256_set1_pd(static_cast<double>(cnt));
      __m256d ax = zero, ay = zero, az = zero;
      for (std::uint32_t kk = 0; kk < cnt; kk += 4) {
        const std::uint32_t last = cnt - 1;
        const KernelParticle& p0 = P[nb[kk]];
        const KernelParticle& p1 = P[nb[std::min(kk + 1, last)]];
        const KernelParticle& p2 = P[nb[std::min(kk + 2, last)]];
        const KernelParticle& p3 = P[nb[std::min(kk + 3, last)]];
        __m256d X, Y, Z, R, VX, VY, VZ, unused;
        transpose4(_mm256_load_pd(&p0.x), _mm256_load_pd(&p1.x), _mm256_load_pd(&p2.x), _mm256_load_pd(&p3.x), X, Y, Z,
                   R);
        transpose4(_mm256_load_pd(&p0.vx), _mm256_load_pd(&p1.vx), _mm256_load_pd(&p2.vx), _mm256_load_pd(&p3.vx), VX,
                   VY, VZ, unused);
        __m256d dx = _mm256_sub_pd(xi, X), dy = _mm256_sub_pd(yi, Y), dz = _mm256_sub_pd(zi, Z);
        __m256d dvx = _mm256_sub_pd(vxi, VX);
        const __m256d dvy = _mm256_sub_pd(vyi, VY), dvz = _mm256_sub_pd(vzi, VZ);
        box.minImage4(dx, dy, dz, dvx);
        const __m256d r2 = _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)), _mm256_mul_pd(dz, dz));
        const __m256d dist = _mm256_add_pd(ri, R);
        const __m256d valid = _mm256_cmp_pd(_mm256_add_pd(lane, _mm256_set1_pd(static_cast<double>(kk))), count, _CMP_LT_OQ);
        const __m256d touching = _mm256_and_pd(valid, _mm256_cmp_pd(r2, _mm256_mul_pd(dist, dist), _CMP_LT_OQ));
        if (_mm256_movemask_pd(touching) == 0) continue;
        const __m256d r = _mm256_sqrt_pd(r2);
        const __m256d inv_r = _mm256_div_pd(one, r);
        const __m256d h = _mm256_sub_pd(dist, r);
        const __m256d vn = _mm256_mul_pd(
            _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(dx, dvx), _mm256_mul_pd(dy, dvy)), _mm256_mul_pd(dz, dvz)), inv_r);
        __m256d f = _mm256_sub_pd(_mm256_mul_pd(k, h), _mm256_mul_pd(zeta, vn));
        if (clip) f = _mm256_max_pd(f, zero);
        const __m256d scale = _mm256_and_pd(touching, _mm256_mul_pd(f, inv_r));
        ax = _mm256_add_pd(ax, _mm256_mul_pd(scale, dx));
        ay = _mm256_add_pd(ay, _mm256_mul_pd(scale, dy));
        az = _mm256_add_pd(az, _mm256_mul_pd(scale, dz));
        if constexpr (Measure) {
          // Weight 1/2 per visit (each pair is visited from both sides).
          const __m256d w = _mm256_and_pd(touching, half);
          const __m256d fe = _mm256_mul_pd(_mm256_mul_pd(k, h), w);
          const __m256d fdash = _mm256_sub_pd(f, _mm256_mul_pd(k, h));
          const __m256d fd = _mm256_mul_pd(fdash, w);
          const __m256d nx = _mm256_mul_pd(dx, inv_r), ny = _mm256_mul_pd(dy, inv_r), nz = _mm256_mul_pd(dz, inv_r);
          const __m256d rn[6] = {_mm256_mul_pd(dx, nx), _mm256_mul_pd(dy, ny), _mm256_mul_pd(dz, nz),
                                 _mm256_mul_pd(dx, ny), _mm256_mul_pd(dx, nz), _mm256_mul_pd(dy, nz)};
          for (int a = 0; a < 6; ++a) {
            acc[a] = _mm256_add_pd(acc[a], _mm256_mul_pd(rn[a], fe));
            acc[6 + a] = _mm256_add_pd(acc[6 + a], _mm256_mul_pd(rn[a], fd));
          }
          acc[12] = _mm256_add_pd(acc[12], _mm256_mul_pd(_mm256_mul_pd(half, _mm256_mul_pd(k, _mm256_mul_pd(h, h))), w));
          acc[13] = _mm256_sub_pd(acc[13], _mm256_mul_pd(_mm256_mul_pd(fdash, vn), w));
          acc[14] = _mm256_add_pd(acc[14], w);
          acc[15] = _mm256_max_pd(acc[15], _mm256_and_pd(touching, h));
        }
      }
      const double fxi = horizontalSum(ax), fyi = horizontalSum(ay), fzi = horizontalSum(az);
      fx[i] = fxi;
      fy[i] = fyi;
      fz[i] = fzi;
      if constexpr (Kick) {
        vx[i] += kick * fxi;
        vy[i] += kick * fyi;
        vz[i] += kick * fzi;
      }
    }
    if constexpr (Measure) {
      ContactMeasures local;
      for (int a = 0; a < 6; ++a) {
        local.elastic[a] = horizontalSum(acc[a]);
        local.dashpot[a] = horizontalSum(acc[6 + a]);
      }
      local.elastic_energy = horizontalSum(acc[12]);
      local.dissipation = horizontalSum(acc[13]);
      local.contacts = horizontalSum(acc[14]);
      local.max_overlap = horizontalMax(acc[15]);
      measures[b] = local;
    }
  }
  ContactMeasures total;
  if constexpr (Measure)
    for (std::size_t b = 0; b < nblocks; ++b) total += measures[b];
  return total;
}
#else
template <bool Measure, bool Kick>
ContactMeasures forceKernel(const KernelParticle* __restrict P, std::size_t n, Particles& p, const NeighborList& list,
                            const LeesEdwardsBox& box, const HookeDashpot& law, double kick_dt) {
  double* __restrict fx = p.fx.data();
  double* __restrict fy = p.fy.data();
  double* __restrict fz = p.fz.data();
  double* __restrict vx = p.vx.data();
  double* __restrict vy = p.vy.data();
  double* __restrict vz = p.vz.data();
  const double k = law.k, zeta = law.zeta;
  const bool clip = law.clip_attractive;
  const double kick = kick_dt / p.mass;

  constexpr std::size_t kBlock = 1024;
  const std::size_t nblocks = (n + kBlock - 1) / kBlock;
  static thread_local std::vector<ContactMeasures> block_measures;
  if constexpr (Measure) block_measures.assign(nblocks, ContactMeasures{});
  ContactMeasures* measures = block_measures.data();

#pragma omp parallel for schedule(static)
  for (std::size_t b = 0; b < nblocks; ++b) {
    ContactMeasures local;
    const std::size_t end = std::min(n, (b + 1) * kBlock);
    for (std::size_t i = b * kBlock; i < end; ++i) {
      const std::uint32_t* __restrict nb = list.neighbors(i);
      const std::uint32_t cnt = list.count(i);
      const KernelParticle pi = P[i];
      double ax = 0, ay = 0, az = 0;
      for (std::uint32_t kk = 0; kk < cnt; ++kk) {
        const KernelParticle& pj = P[nb[kk]];
        double dx = pi.x - pj.x, dy = pi.y - pj.y, dz = pi.z - pj.z;
        double dvx = pi.vx - pj.vx;
        const double dvy = pi.vy - pj.vy, dvz = pi.vz - pj.vz;
        box.minImageBranchless(dx, dy, dz, dvx);
        const double r2 = dx * dx + dy * dy + dz * dz;
        const double dist = pi.radius + pj.radius;
        const bool touching = r2 < dist * dist;
        const double r = std::sqrt(r2);
        const double inv_r = 1.0 / r;
        const double h = dist - r;
        const double vn = (dx * dvx + dy * dvy + dz * dvz) * inv_r;
        double f = k * h - zeta * vn;
        if (clip) f = std::max(f, 0.0);
        const double scale = touching ? f * inv_r : 0.0;  // F_ij = f n = (f / r) r_ij
        ax += scale * dx;
        ay += scale * dy;
        az += scale * dz;
        if constexpr (Measure) {
          if (touching)
            accumulateMeasures(local, dx, dy, dz, dx * inv_r, dy * inv_r, dz * inv_r, h, f - k * h, vn, 0.5, law);
        }
      }
      fx[i] = ax;
      fy[i] = ay;
      fz[i] = az;
      if constexpr (Kick) {
        vx[i] += kick * ax;
        vy[i] += kick * ay;
        vz[i] += kick * az;
      }
    }
    if constexpr (Measure) measures[b] = local;
  }
  ContactMeasures total;
  if constexpr (Measure)
    for (std::size_t b = 0; b < nblocks; ++b) total += measures[b];
  return total;
}

#endif  // __AVX2__

}  // namespace

ContactMeasures computeForcesPacked(const std::vector<KernelParticle>& packed, Particles& p, const NeighborList& list,
                                    const LeesEdwardsBox& box, const HookeDashpot& law, bool measure,
                                    double kick_dt) {
  const std::size_t n = p.size();
  if (kick_dt > 0.0)
    return measure ? forceKernel<true, true>(packed.data(), n, p, list, box, law, kick_dt)
                   : forceKernel<false, true>(packed.data(), n, p, list, box, law, kick_dt);
  return measure ? forceKernel<true, false>(packed.data(), n, p, list, box, law, 0.0)
                 : forceKernel<false, false>(packed.data(), n, p, list, box, law, 0.0);
}

ContactMeasures computeForces(Particles& p, VelocityView v, const NeighborList& list, const LeesEdwardsBox& box,
                              const HookeDashpot& law, bool measure) {
  std::vector<KernelParticle> packed(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    packed[i] = {p.x[i], p.y[i], p.z[i], p.radius[i], v.vx[i], v.vy[i], v.vz[i], 0.0};
  return computeForcesPacked(packed, p, list, box, law, measure, 0.0);
}

ContactMeasures referenceForces(const Particles& p, VelocityView v, const LeesEdwardsBox& box, const HookeDashpot& law,
                                std::vector<double>& fx, std::vector<double>& fy, std::vector<double>& fz) {
  const std::size_t n = p.size();
  fx.assign(n, 0.0);
  fy.assign(n, 0.0);
  fz.assign(n, 0.0);
  ContactMeasures m;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
      double dvx = v.vx[i] - v.vx[j];
      box.minImage(dx, dy, dz, dvx);
      const double dist = p.radius[i] + p.radius[j];
      const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
      if (r >= dist) continue;
      const double nx = dx / r, ny = dy / r, nz = dz / r;
      const double h = dist - r;
      const double vn = nx * dvx + ny * (v.vy[i] - v.vy[j]) + nz * (v.vz[i] - v.vz[j]);
      const double f = law.normalForce(h, vn);
      fx[i] += f * nx;
      fy[i] += f * ny;
      fz[i] += f * nz;
      fx[j] -= f * nx;
      fy[j] -= f * ny;
      fz[j] -= f * nz;
      accumulateMeasures(m, dx, dy, dz, nx, ny, nz, h, law.dashpotForce(h, vn), vn, 1.0, law);
    }
  }
  return m;
}

}  // namespace jamflow
