// Force loop: one kernel templated on whether contact measures are accumulated (off on ordinary steps).
#include "jamflow/forces.hpp"

#include <algorithm>
#include <cmath>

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

// One contact, shared by the fast and the reference path. Returns false when not touching.
struct PairResult {
  double f;       // total normal force magnitude on i along n
  double f_dash;  // dashpot part
  double h;
  double vn;
  double nx, ny, nz;
  double r;
};

inline bool evaluatePair(double dx, double dy, double dz, double dvx, double dvy, double dvz, double contact_sq,
                         double contact_dist, const HookeDashpot& law, PairResult& out) {
  const double r2 = dx * dx + dy * dy + dz * dz;
  if (r2 >= contact_sq) return false;
  const double r = std::sqrt(r2);
  const double inv_r = 1.0 / r;
  out.nx = dx * inv_r;
  out.ny = dy * inv_r;
  out.nz = dz * inv_r;
  out.h = contact_dist - r;
  out.vn = out.nx * dvx + out.ny * dvy + out.nz * dvz;
  out.f = law.normalForce(out.h, out.vn);
  out.f_dash = out.f - law.k * out.h;
  out.r = r;
  return true;
}

inline void accumulateMeasures(ContactMeasures& m, const PairResult& c, double dx, double dy, double dz,
                               double weight, const HookeDashpot& law) {
  const double fe = law.k * c.h * weight;
  const double fd = c.f_dash * weight;
  const double rn[6][2] = {{dx, c.nx}, {dy, c.ny}, {dz, c.nz}, {dx, c.ny}, {dx, c.nz}, {dy, c.nz}};
  for (int a = 0; a < 6; ++a) {
    m.elastic[a] += rn[a][0] * rn[a][1] * fe;
    m.dashpot[a] += rn[a][0] * rn[a][1] * fd;
  }
  m.elastic_energy += law.elasticEnergy(c.h) * weight;
  m.dissipation += -c.f_dash * c.vn * weight;
  m.contacts += weight;
  m.max_overlap = std::max(m.max_overlap, c.h);
}

template <bool Measure>
ContactMeasures forceKernel(Particles& p, VelocityView v, const NeighborList& list, const LeesEdwardsBox& box,
                            const HookeDashpot& law) {
  const std::size_t n = p.size();
  const double* __restrict x = p.x.data();
  const double* __restrict y = p.y.data();
  const double* __restrict z = p.z.data();
  const double* __restrict vx = v.vx;
  const double* __restrict vy = v.vy;
  const double* __restrict vz = v.vz;
  const double* __restrict rad = p.radius.data();
  double* __restrict fx = p.fx.data();
  double* __restrict fy = p.fy.data();
  double* __restrict fz = p.fz.data();
  const double jump = box.velocityJump();

  constexpr std::size_t kBlock = 1024;
  const std::size_t nblocks = (n + kBlock - 1) / kBlock;
  std::vector<ContactMeasures> block_measures(Measure ? nblocks : 0);

#pragma omp parallel for schedule(static)
  for (std::size_t b = 0; b < nblocks; ++b) {
    ContactMeasures local;
    const std::size_t end = std::min(n, (b + 1) * kBlock);
    for (std::size_t i = b * kBlock; i < end; ++i) {
      const std::uint32_t* __restrict nb = list.neighbors(i);
      const std::uint32_t cnt = list.count(i);
      double ax = 0, ay = 0, az = 0;
      for (std::uint32_t k = 0; k < cnt; ++k) {
        const std::uint32_t j = nb[k];
        double dx = x[i] - x[j], dy = y[i] - y[j], dz = z[i] - z[j];
        double dvx = vx[i] - vx[j];
        const int crossing = box.minImage(dx, dy, dz);
        dvx -= crossing * jump;
        const double dist = rad[i] + rad[j];
        PairResult c;
        if (!evaluatePair(dx, dy, dz, dvx, vy[i] - vy[j], vz[i] - vz[j], dist * dist, dist, law, c)) continue;
        ax += c.f * c.nx;
        ay += c.f * c.ny;
        az += c.f * c.nz;
        if constexpr (Measure) accumulateMeasures(local, c, dx, dy, dz, 0.5, law);
      }
      fx[i] = ax;
      fy[i] = ay;
      fz[i] = az;
    }
    if constexpr (Measure) block_measures[b] = local;
  }
  ContactMeasures total;
  if constexpr (Measure)
    for (const auto& m : block_measures) total += m;
  return total;
}

}  // namespace

ContactMeasures computeForces(Particles& p, VelocityView v, const NeighborList& list, const LeesEdwardsBox& box,
                              const HookeDashpot& law, bool measure) {
  return measure ? forceKernel<true>(p, v, list, box, law) : forceKernel<false>(p, v, list, box, law);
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
      PairResult c;
      if (!evaluatePair(dx, dy, dz, dvx, v.vy[i] - v.vy[j], v.vz[i] - v.vz[j], dist * dist, dist, law, c)) continue;
      fx[i] += c.f * c.nx;
      fy[i] += c.f * c.ny;
      fz[i] += c.f * c.nz;
      fx[j] -= c.f * c.nx;
      fy[j] -= c.f * c.ny;
      fz[j] -= c.f * c.nz;
      accumulateMeasures(m, c, dx, dy, dz, 1.0, law);
    }
  }
  return m;
}

}  // namespace jamflow
