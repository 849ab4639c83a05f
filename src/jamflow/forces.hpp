// Pair forces over the neighbour list, and the obviously-correct O(N²) reference that checks them.
//   F_i = Σ_j f_ij n_ij,  f_ij = law(h_ij, n_ij·ṙ_ij, R_eff)    (ṙ_ij minimum-imaged by the box; contact.hpp)
// With Measure = true the same loop also accumulates, over contacts (each pair once):
//   contact pressure tensor  Σ_{i<j} r_ij,α F_ij,β  split into elastic and dashpot parts,
//   elastic energy Σ U(h), dissipation rate Σ −f_dash v_n, contact count.
// The kernel and the reference are templates over the law's evaluator type (ContactLaw::visit picks it once
// per call).
// The kernel reads a packed copy of the state (KernelParticle: position, radius, velocity in one 64-byte
// line, so each neighbour costs one cache line), treats W = simd::kKernelLanes particles per vector (one
// neighbour column of the list's sliced ELL per iteration, over each row's near prefix, which holds every
// possible contact) and is branch-free over the neighbours:
// non-touching pairs are masked, not skipped. The full list visits every pair twice and each particle sums
// its force in list order: race-free under OpenMP and bit-identical for any thread count. Reductions use
// fixed blocks of kForceBlockParticles; threads take contiguous ranges of blocks (work_split.hpp).
#pragma once

#include <array>
#include <vector>

#include "jamflow/box.hpp"
#include "jamflow/contact.hpp"
#include "jamflow/neighbor_list.hpp"
#include "jamflow/particles.hpp"
#include "jamflow/work_split.hpp"

namespace jamflow {

struct ContactMeasures {
  std::array<double, 6> elastic{};   // xx yy zz xy xz yz of Σ_{i<j} r_α F^el_β
  std::array<double, 6> dashpot{};   // same for the dashpot part
  double elastic_energy = 0.0;
  double dissipation = 0.0;          // Σ −f_dash v_n  (energy per time)
  double contacts = 0.0;             // number of touching pairs
  double max_overlap = 0.0;
  ContactMeasures& operator+=(const ContactMeasures& o);
};

// Velocities passed separately: the integrator evaluates forces with predicted velocities.
struct VelocityView {
  const double* vx;
  const double* vy;
  const double* vz;
};

// Fast path. Writes p.fx, p.fy, p.fz. Returns measures only when `measure` is true.
ContactMeasures computeForces(Particles& p, VelocityView v, const NeighborList& list, const LeesEdwardsBox& box,
                              const ContactLaw& law, bool measure);

// Fast path on a packed state, as the integrator uses it. Writes f*; with `kick_dt` > 0 also applies the
// closing half kick v += kick_dt F / M to p.vx, p.vy, p.vz right after each particle's force is final.
// With a split (units = forceBlocks(n)), threads take its shares of the blocks and add their times to it.
ContactMeasures computeForcesPacked(const std::vector<KernelParticle>& packed, Particles& p, const NeighborList& list,
                                    const LeesEdwardsBox& box, const ContactLaw& law, bool measure, double kick_dt,
                                    WorkSplit* split = nullptr);

// Reference path: every pair i<j, minimum image, same law. Writes f* into the given arrays.
ContactMeasures referenceForces(const Particles& p, VelocityView v, const LeesEdwardsBox& box, const ContactLaw& law,
                                std::vector<double>& fx, std::vector<double>& fy, std::vector<double>& fz);

}  // namespace jamflow
