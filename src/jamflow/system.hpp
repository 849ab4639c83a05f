// System: the exact dynamical state (particles, box, neighbour list, step counter) and its time stepping.
// Integrator: velocity Verlet with a predicted velocity for the velocity-dependent (dashpot) force:
//   v½ = v(t) + (dt/2) a(t)
//   r(t+dt) = r(t) + dt v½            (then wrapped by the box; the box applies the Lees–Edwards jump)
//   ṽ = v½ + (dt/2) a(t)              (prediction of v(t+dt), used only inside the force)
//   a(t+dt) = F(r(t+dt), ṽ) / M
//   v(t+dt) = v½ + (dt/2) a(t+dt)
// Nonaffine displacement, exact for the straight drift: δr += (v½ − u_s(y_mid)) dt, y_mid = y + v½_y dt/2.
// Boundary-driven shear (default): velocities are lab-frame; the box supplies all shear knowledge.
// SLLOD (shear.driving = "sllod"): velocities are stored as peculiar velocities c,
//   ṙ = c + u_s(y) e_x,  ċ = F/M − γ̇ c_y e_x   (the coupling term from the box, kicked with the force),
//   and a boundary crossing shifts x only. The kernel always sees lab-frame predicted velocities.
// One step is two passes over the particles: drift (+ prediction, packed for the kernel) and the force
// kernel (+ the closing half kick, fused); a neighbour-list rebuild, when due, sits between them. Both passes
// split the particles into the same per-thread block ranges, re-balanced each step from their timings.
// A step nobody observes leaves two things for later, so that neither pass streams arrays it need not:
//   - its closing half kick: the next drift applies it first, with the same arithmetic (v ← v + (dt/2) F/M,
//     then v½ = v + (dt/2) F/M), so the kernel does not read and write the velocities;
//   - the positions: the drift reads and writes them in the kernel's packed records only, and the arrays
//     x, y, z are brought up to date when needed (observed steps, list builds, settle()).
// The results are the same bits either way. The state is readable (particles(), fluctuationVx, checkHealth)
// only when settled: step(measure, observed = true) or settle() make it so; reading it otherwise throws
// std::logic_error. The non-const particles() also marks the packed records stale (the caller may change
// the state); the next step re-packs them.
#pragma once

#include <cstdint>
#include <vector>

#include "jamflow/box.hpp"
#include "jamflow/config.hpp"
#include "jamflow/contact.hpp"
#include "jamflow/domain.hpp"
#include "jamflow/forces.hpp"
#include "jamflow/neighbor_list.hpp"
#include "jamflow/particles.hpp"
#include "jamflow/work_split.hpp"

namespace jamflow {

class System {
 public:
  System() = default;
  explicit System(const Config& cfg);

  // Random positions (overlaps allowed), FIRE relaxation of the overlaps, uniform-shear velocity profile.
  void initialiseRandom(std::uint64_t seed, bool quiet);
  // Fluctuation velocities v = ṙ − u_s(y) set to zero: ṙ = u_s(y) (the uniform-shear start).
  void setUniformShearVelocities();
  // Retarget a restored state to another config of the same system (n, φ, dispersity): shear rate, driving,
  // contact law, dt and skin change in place; fluctuation velocities and the Lees–Edwards offset are kept.
  void applyConfig(const Config& cfg);

  // One step. With `measure`, the force evaluation also returns the contact measures. Without `observed`
  // the closing half kick is left pending (see above): call it so on the steps whose state is read.
  ContactMeasures step(bool measure, bool observed = true);
  // Read access to single particles that is valid whether or not the state is settled: each value is the
  // one settle() would give, bit for bit (test DeferredStep.ReaderGivesTheSettledValues). For readers of a
  // few particles on steps that are not observed: the on-the-fly correlators' tracers.
  class Reader {
   public:
    double vx(std::size_t i) const { return kick_pending_ ? settledVelocity(p_->vx[i], p_->fx[i]) : p_->vx[i]; }
    double vy(std::size_t i) const { return kick_pending_ ? settledVelocity(p_->vy[i], p_->fy[i]) : p_->vy[i]; }
    double vz(std::size_t i) const { return kick_pending_ ? settledVelocity(p_->vz[i], p_->fz[i]) : p_->vz[i]; }
    double y(std::size_t i) const { return positions_in_packed_ ? packed_[i].y : p_->y[i]; }
    // Fluctuation velocity v_x − u_s(y), whichever velocity the driving stores.
    double fluctuationVx(std::size_t i) const { return box_->fluctuationVelocityX(vx(i), y(i), peculiar_); }
    // Prefetches what vx, vy, vz and y of particle i will read.
    void prefetchVelocity(std::size_t i) const {
      for (const auto* a : {&p_->vx, &p_->vy, &p_->vz}) __builtin_prefetch(a->data() + i);
      if (kick_pending_)
        for (const auto* a : {&p_->fx, &p_->fy, &p_->fz}) __builtin_prefetch(a->data() + i);
      __builtin_prefetch(positions_in_packed_ ? &packed_[i].y : p_->y.data() + i);
    }
    // Arrays that unobserved steps keep up to date.
    const std::int64_t* id() const { return p_->id.data(); }
    const double* dxNonaffine() const { return p_->dx_na.data(); }
    const double* dyNonaffine() const { return p_->dy_na.data(); }
    const double* dzNonaffine() const { return p_->dz_na.data(); }
    std::size_t size() const { return p_->size(); }

   private:
    friend class System;
    double settledVelocity(double v, double f) const { return v + kick_ * f; }  // settle()'s expression
    const Particles* p_ = nullptr;
    const KernelParticle* packed_ = nullptr;
    const LeesEdwardsBox* box_ = nullptr;
    double kick_ = 0.0;
    bool kick_pending_ = false, positions_in_packed_ = false, peculiar_ = false;
  };
  Reader reader() const;

  // Applies a pending closing half kick and brings x, y, z up to date (nothing when already settled).
  void settle();
  bool settled() const { return !kick_pending_ && !positions_in_packed_; }
  // Force evaluation at the current state (start of a run / after restoring without stored forces).
  ContactMeasures evaluateForces(bool measure);

  Particles& particles() {
    requireSettled();
    packed_stale_ = true;
    return p_;
  }
  const Particles& particles() const {
    requireSettled();
    return p_;
  }
  LeesEdwardsBox& box() { return box_; }
  const LeesEdwardsBox& box() const { return box_; }
  NeighborList& neighborList() { return list_; }
  const NeighborList& neighborList() const { return list_; }
  // Changes whenever the storage order may have changed: a spatial sort (only at list builds), or a caller that
  // put the particles back in another order without a build (noteReordered: the rank-0 mirror of a run over
  // MPI ranks, whose build count follows the ranks').
  std::uint64_t storageOrderVersion() const { return list_.builds() + (reorders_ << 40); }
  void noteReordered() { ++reorders_; }
  const ContactLaw& law() const { return law_; }
  double dt() const { return dt_; }
  std::int64_t stepCount() const { return step_; }
  void setStepCount(std::int64_t s) { step_ = s; }
  double time() const { return static_cast<double>(step_) * dt_; }

  // Fluctuation velocity of particle i.
  double fluctuationVx(std::size_t i) const {
    requireSettled();
    return box_.fluctuationVelocityX(p_.vx[i], p_.y[i], sllod_);
  }
  bool peculiarVelocities() const { return sllod_; }

  // One rank's part of a decomposition over processes (domain.hpp): the particles and the list are the rank's
  // (filled by the domain, which outlives this System's steps); null for the whole system in one process.
  void setDomain(Domain* domain);
  const Domain* domain() const { return domain_; }

  // Checks the state for NaN/inf and overlaps beyond a diameter; throws NumericalError with a diagnosis.
  void checkHealth(double max_overlap) const;

 private:
  void rebuildList();
  struct DriftMaxima {
    double since_build_sq;  // max |δr since build|²
    double step_sq;         // max |δr of this step|²
  };
  template <bool Sllod, bool KickPending, bool WritePositions>
  DriftMaxima drift(double dt);
  void copyPositionsFromPacked();
  void requireSettled() const;
  void partitionNear();  // the list's near prefix from packed_ (current positions)
  void closingSllodKick(double half_dt);
  void relaxOverlaps(bool quiet);

  Config cfg_;
  Domain* domain_ = nullptr;
  Particles p_;
  LeesEdwardsBox box_;
  NeighborList list_;
  ContactLaw law_;
  double dt_ = 0.02;
  std::int64_t step_ = 0;
  bool sllod_ = false;
  bool kick_pending_ = false;        // velocities are v½ of the last step; its closing half kick is still due
  bool positions_in_packed_ = false;  // x, y, z are behind: the packed records hold the positions
  bool packed_stale_ = false;         // the state may have changed outside: re-pack before the next drift
  std::uint64_t reorders_ = 0;        // noteReordered() calls
  void packState(double half_dt);  // refresh packed_ from the state: positions and ṽ = v + half_dt F / M
  std::vector<KernelParticle> packed_;  // the force kernel's view of the state (positions, radius, ṽ)
  WorkSplit split_;                     // the threads' shares of the drift and the kernel, re-balanced per step
};

}  // namespace jamflow
