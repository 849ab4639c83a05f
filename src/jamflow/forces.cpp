// Force loop: one branch-free kernel templated on whether contact measures are accumulated (off on
// ordinary steps) and whether the closing half kick is fused in; plus the O(N²) reference. Both call the
// contact law's evaluator (contact.hpp): the kernel on simd::Lane<S> values (W pairs), the reference on double.
#include "jamflow/forces.hpp"

#include <algorithm>
#include <cmath>
#include <type_traits>

#include <omp.h>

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
template <class Law>
void accumulateMeasures(ContactMeasures& m, double dx, double dy, double dz, double nx, double ny, double nz,
                        double h, double r_eff, double f_dash, double vn, double weight, const Law& law) {
  const double fe = law.elasticForce(h, r_eff) * weight;
  const double fd = f_dash * weight;
  const double rn[6][2] = {{dx, nx}, {dy, ny}, {dz, nz}, {dx, ny}, {dx, nz}, {dy, nz}};
  for (int a = 0; a < 6; ++a) {
    m.elastic[a] += rn[a][0] * rn[a][1] * fe;
    m.dashpot[a] += rn[a][0] * rn[a][1] * fd;
  }
  m.elastic_energy += law.elasticEnergy(h, r_eff) * weight;
  m.dissipation += -f_dash * vn * weight;
  m.contacts += weight;
  m.max_overlap = std::max(m.max_overlap, h);
}


constexpr std::uint32_t kPrefetchColumns = 4;

// One kernel for every lane type S (simd.hpp): W particles i per vector, one neighbour column per iteration.
// Each lane sums its own particle's pair forces in list order, so results do not depend on the thread count.
template <class S, class Law, bool Measure, bool Kick, bool Uniform>
ContactMeasures forceKernel(const KernelParticle* __restrict P, std::size_t n, Particles& p, const NeighborList& list,
                            const LeesEdwardsBox& box, const Law& law, double kick_dt, WorkSplit* split) {
  using V = typename S::V;
  using M = typename S::M;
  constexpr unsigned W = S::W;
  static_assert(W == NeighborList::kLanes, "the list is grouped for the kernel's lane width");
  double* __restrict fx = p.fx.data();
  double* __restrict fy = p.fy.data();
  double* __restrict fz = p.fz.data();
  double* __restrict vx = p.vx.data();
  double* __restrict vy = p.vy.data();
  double* __restrict vz = p.vz.data();
  using L = simd::Lane<S>;  // the contact law and the pair arithmetic below are written with its operators
  const V zero = S::zero(), half = S::set1(0.5);
  const double kick = kick_dt / p.mass;
  const V kick_v = S::set1(kick);
  // How far the partners the kernel visits can be (the rebuild and re-partition rules, neighbor_list.hpp).
  const double reach = list.kernelReach();
  // Uniform: every particle has the same radius (list.uniformContactDistance() > 0), so the contact distance
  // R_i + R_j is one constant (the same bits as the sum) and the partners' radii are not read.
  const V contact = S::set1(list.uniformContactDistance());
  const V contact_sq = S::mul(contact, contact);
  const V uniform_r_eff = S::set1(0.25 * list.uniformContactDistance());  // R/2 for R_i = R_j = R

  // Reductions in fixed blocks of particles, so the measures too are independent of the thread count; each
  // thread takes a contiguous range of blocks (its share of the split, timed for the next re-balance).
  constexpr std::size_t kBlockGroups = kForceBlockParticles / W;
  const std::size_t ngroups = list.groups();
  const std::size_t nblocks = forceBlocks(n);
  static thread_local std::vector<ContactMeasures> block_measures;
  if constexpr (Measure) block_measures.assign(nblocks, ContactMeasures{});
  ContactMeasures* measures = block_measures.data();

#pragma omp parallel
  {
    const int thread = omp_get_thread_num();
    const double start = split ? omp_get_wtime() : 0.0;
    const auto [first_block, end_block] = WorkSplit::mine(split, nblocks);
    for (std::size_t b = first_block; b < end_block; ++b) {
      // Measure accumulators (per lane): 6 elastic, 6 dashpot, energy, dissipation, contacts, max overlap.
      L acc[16] = {zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero, zero};
      const std::size_t gend = std::min(ngroups, (b + 1) * kBlockGroups);
      for (std::size_t g = b * kBlockGroups; g < gend; ++g) {
        const std::size_t i0 = g * W;
        std::uint32_t self[W];
        for (unsigned l = 0; l < W; ++l)
          self[l] = NeighborList::kRecordStride * static_cast<std::uint32_t>(std::min(i0 + l, n - 1));
        const typename S::Records me = S::gather(P, self);
        // Only the parts of the minimum image that this group's partners can need (none far from every face;
        // most groups near a face are near one x or z face, where the image is one rounding): bit-identical.
        const unsigned image = box.imageParts<S>(me.x, me.y, me.z, reach);
        // Only the near prefix of each lane's row: every contact is in it (neighbor_list.hpp).
        const std::uint32_t* __restrict counts = list.laneNearCounts(g);
        const std::uint32_t* __restrict column = list.groupOffsets(g);
        const std::uint32_t depth = list.groupNearDepth(g);
        L ax = zero, ay = zero, az = zero;
        for (std::uint32_t kk = 0; kk < depth; ++kk, column += W) {
          // The partners' records kPrefetchColumns columns ahead, so the gathers below rarely wait for memory.
          if (kk + kPrefetchColumns < depth)
            for (unsigned l = 0; l < W; ++l) __builtin_prefetch(&P->x + column[kPrefetchColumns * W + l]);
          const typename S::Records o = S::gather(P, column);
          V dx = S::sub(me.x, o.x), dy = S::sub(me.y, o.y), dz = S::sub(me.z, o.z);
          V dvx = S::sub(me.vx, o.vx);
          if (image) box.minImageLanes<S>(dx, dy, dz, dvx, image);
          const L rx = dx, ry = dy, rz = dz, vx_ij = dvx, vy_ij = S::sub(me.vy, o.vy), vz_ij = S::sub(me.vz, o.vz);
          const L r2 = rx * rx + ry * ry + rz * rz;
          const L dist = Uniform ? contact : S::add(me.radius, o.radius);
          const M touching =
              S::both(S::lanesBelowCount(kk, counts), S::less(r2.v, Uniform ? contact_sq : (dist * dist).v));
          if (!S::any(touching)) continue;
          // 1/r is zeroed in lanes that do not touch (padding lanes have r = 0), so the measures below are
          // finite and zero there; the force is masked again so that a non-finite neighbour (a blown-up state)
          // cannot spread into the forces of particles it does not touch.
          const L inv_r = S::orZero(touching, S::rsqrt(r2.v));
          const L h = dist - r2 * inv_r;
          const L vn = (rx * vx_ij + ry * vy_ij + rz * vz_ij) * inv_r;
          L r_eff = zero;  // R_i R_j / (R_i + R_j), for the laws that use it
          if constexpr (Law::kNeedsEffectiveRadius) r_eff = Uniform ? L(uniform_r_eff) : L(me.radius) * o.radius / dist;
          const L f = law.normalForce(h, vn, r_eff);
          const L scale = S::orZero(touching, (f * inv_r).v);  // F_ij = f n = (f / r) r_ij
          ax += scale * rx;
          ay += scale * ry;
          az += scale * rz;
          if constexpr (Measure) {
            // Weight 1/2 per visit (each pair is visited from both sides).
            const L w = S::orZero(touching, half);
            const L fe = law.elasticForce(h, r_eff) * w;
            const L fdash = law.dashpotPart(f, h, r_eff);
            const L fd = fdash * w;
            const L nx = rx * inv_r, ny = ry * inv_r, nz = rz * inv_r;
            const L rn[6] = {rx * nx, ry * ny, rz * nz, rx * ny, rx * nz, ry * nz};
            for (int a = 0; a < 6; ++a) {
              acc[a] += rn[a] * fe;
              acc[6 + a] += rn[a] * fd;
            }
            acc[12] += law.elasticEnergy(h, r_eff) * w;
            acc[13] -= fdash * vn * w;
            acc[14] += w;
            acc[15] = S::max(acc[15].v, S::orZero(touching, h.v));
          }
        }
        if (i0 + W <= n) {
          S::storeu(fx + i0, ax.v);
          S::storeu(fy + i0, ay.v);
          S::storeu(fz + i0, az.v);
          if constexpr (Kick) {
            S::storeu(vx + i0, (S::loadu(vx + i0) + kick_v * ax).v);
            S::storeu(vy + i0, (S::loadu(vy + i0) + kick_v * ay).v);
            S::storeu(vz + i0, (S::loadu(vz + i0) + kick_v * az).v);
          }
        } else {  // the last, partial group: the kick is the vector expression too (the same bits in any lane)
          alignas(64) double t[6][W] = {};
          for (std::size_t i = i0; i < n; ++i) t[3][i - i0] = vx[i], t[4][i - i0] = vy[i], t[5][i - i0] = vz[i];
          S::storeu(t[0], ax.v);
          S::storeu(t[1], ay.v);
          S::storeu(t[2], az.v);
          if constexpr (Kick) {
            S::storeu(t[3], (S::loadu(t[3]) + kick_v * ax).v);
            S::storeu(t[4], (S::loadu(t[4]) + kick_v * ay).v);
            S::storeu(t[5], (S::loadu(t[5]) + kick_v * az).v);
          }
          for (std::size_t i = i0; i < n; ++i) {
            fx[i] = t[0][i - i0], fy[i] = t[1][i - i0], fz[i] = t[2][i - i0];
            vx[i] = t[3][i - i0], vy[i] = t[4][i - i0], vz[i] = t[5][i - i0];
          }
        }
      }
      if constexpr (Measure) {
        ContactMeasures local;
        for (int a = 0; a < 6; ++a) {
          local.elastic[a] = S::sum(acc[a].v);
          local.dashpot[a] = S::sum(acc[6 + a].v);
        }
        local.elastic_energy = S::sum(acc[12].v);
        local.dissipation = S::sum(acc[13].v);
        local.contacts = S::sum(acc[14].v);
        local.max_overlap = S::maxLane(acc[15].v);
        measures[b] = local;
      }
    }
    if (split) split->addTime(thread, omp_get_wtime() - start);
  }
  ContactMeasures total;
  if constexpr (Measure)
    for (std::size_t b = 0; b < nblocks; ++b) total += measures[b];
  return total;
}

}  // namespace

ContactMeasures computeForcesPacked(const std::vector<KernelParticle>& packed, Particles& p, const NeighborList& list,
                                    const LeesEdwardsBox& box, const ContactLaw& contact_law, bool measure,
                                    double kick_dt, WorkSplit* split) {
  const std::size_t n = p.size();
  const double kick = kick_dt > 0.0 ? kick_dt : 0.0;
  auto run = [&](auto measure_tag, auto kick_tag, auto uniform_tag) {
    return contact_law.visit([&](const auto& law) {
      return forceKernel<simd::Lanes, std::decay_t<decltype(law)>, decltype(measure_tag)::value,
                         decltype(kick_tag)::value, decltype(uniform_tag)::value>(packed.data(), n, p, list, box, law,
                                                                                  kick, split);
    });
  };
  auto by_uniform = [&](auto measure_tag, auto kick_tag) {
    return list.uniformContactDistance() > 0.0 ? run(measure_tag, kick_tag, std::true_type{})
                                               : run(measure_tag, kick_tag, std::false_type{});
  };
  auto by_kick = [&](auto measure_tag) {
    return kick_dt > 0.0 ? by_uniform(measure_tag, std::true_type{}) : by_uniform(measure_tag, std::false_type{});
  };
  return measure ? by_kick(std::true_type{}) : by_kick(std::false_type{});
}

ContactMeasures computeForces(Particles& p, VelocityView v, const NeighborList& list, const LeesEdwardsBox& box,
                              const ContactLaw& law, bool measure) {
  std::vector<KernelParticle> packed(p.size());
  for (std::size_t i = 0; i < p.size(); ++i)
    packed[i] = {p.x[i], p.y[i], p.z[i], p.radius[i], v.vx[i], v.vy[i], v.vz[i], 0.0};
  return computeForcesPacked(packed, p, list, box, law, measure, 0.0, nullptr);
}

namespace {
template <class Law>
ContactMeasures referenceForcesWith(const Particles& p, VelocityView v, const LeesEdwardsBox& box, const Law& law,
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
      const double r_eff = p.radius[i] * p.radius[j] / dist;
      const double f = law.normalForce(h, vn, r_eff);
      fx[i] += f * nx;
      fy[i] += f * ny;
      fz[i] += f * nz;
      fx[j] -= f * nx;
      fy[j] -= f * ny;
      fz[j] -= f * nz;
      accumulateMeasures(m, dx, dy, dz, nx, ny, nz, h, r_eff, law.dashpotPart(f, h, r_eff), vn, 1.0, law);
    }
  }
  return m;
}
}  // namespace

ContactMeasures referenceForces(const Particles& p, VelocityView v, const LeesEdwardsBox& box,
                                const ContactLaw& contact_law, std::vector<double>& fx, std::vector<double>& fy,
                                std::vector<double>& fz) {
  return contact_law.visit([&](const auto& law) { return referenceForcesWith(p, v, box, law, fx, fy, fz); });
}


}  // namespace jamflow
