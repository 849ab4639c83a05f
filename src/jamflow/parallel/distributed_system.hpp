// DistributedSystem: one state point over the ranks of an MPI communicator (docs/parallel.md).
//   Each rank holds a System of its own particles (those binned in its cells at the last list build) and its
//   ghosts, all in the global storage order (keys). It steps them as the single process steps the whole system;
//   the System asks this class, as its Domain, for what needs the other ranks: global maxima for the rebuild
//   and partition schedules, the migration + halo build at list builds (rows for own particles only), and the
//   ghosts' forces after each evaluation. Every own particle's row, force and trajectory are then the single
//   process's bits, at any R and any processor grid (test mpi.distributed_step).
//   Sums over particles (the contact measures) are summed per rank, then over ranks in rank order on every
//   rank: the same bits for a fixed R at any thread count, within rounding (~1e-16 relative) of the single
//   process's across R.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <vector>

#include "jamflow/decomposition.hpp"
#include "jamflow/domain.hpp"
#include "jamflow/parallel/halo_exchange.hpp"
#include "jamflow/system.hpp"

namespace jamflow::parallel {

class DistributedSystem final : public Domain {
 public:
  // `whole` is the same settled state on every rank of `comm` (a fresh start, a checkpoint read by every rank,
  // another run's state); each rank keeps its part. Until the first list build, a particle belongs to the rank
  // of the cell it is in, and the ghosts are the partners of the own rows; from then on, to the rank of the cell
  // it was binned in. Collective.
  DistributedSystem(MPI_Comm comm, const System& whole, const ProcessorGrid& grid);
  DistributedSystem(const DistributedSystem&) = delete;
  DistributedSystem& operator=(const DistributedSystem&) = delete;

  // This rank's own particles and ghosts; step it only through step() (all ranks together).
  System& local() { return local_; }
  const System& local() const { return local_; }
  const std::vector<char>& isOwn() const { return is_own_; }
  std::size_t ownCount() const;
  const Decomposition& decomposition() const { return decomposition_; }
  const HaloExchange& halo() const { return halo_; }

  // One step on every rank (System::step); with `measure`, the whole system's contact measures. Collective.
  ContactMeasures step(bool measure, bool observed = true);
  // The force evaluation at the current state (System::evaluateForces), measures summed over ranks. Collective.
  ContactMeasures evaluateForces(bool measure);
  // On rank 0, the whole state (settled) in the single-process storage order; an empty set elsewhere. Collective.
  Particles gather();
  // On rank 0, `whole` becomes the single process's System at this step (elsewhere it is untouched; collective):
  //   checkpoint:  particles, box, step count, and the list rows with the near prefix and its schedule;
  //   state:       the same without the rows (only the list's build count, its storage-order version);
  //   correlators: of the tracers (watchTracers) only what the correlators read (velocities, y, the nonaffine
  //                displacements), each into the slot of `whole` that holds its id; `whole` must already hold the
  //                whole system, and nothing else of it changes (its storage order stays as the last state or
  //                checkpoint gather left it, and its other particles stay behind).
  enum class Gather { correlators, state, checkpoint };
  void gatherInto(System& whole, Gather what = Gather::checkpoint);
  // The ids of the particles Gather::correlators brings to rank 0 (OnTheFlyAnalysis::tracerIds: at most 2048,
  // whatever N, so that a correlator sample costs rank 0 the same as in one process). Alike on every rank.
  void watchTracers(const std::vector<std::int64_t>& ids);

  void maxOverRanks(double* values, int count) override;
  void rebuild(Particles& local, NeighborList& list, const LeesEdwardsBox& box) override;
  void refreshGhosts(Particles& local, bool velocities) override;

 private:
  ContactMeasures sumOverRanks(const ContactMeasures& mine);
  void gatherCorrelatorView(System& whole);
  void gatherParticlesInto(Particles& whole);  // gather()'s work, into `whole` on rank 0
  void mirrorClock(System& whole) const;  // box, step count, the list's build count
  // Rank 0: the place in the whole system's storage of each gathered record (key at key_at of `width`).
  const std::vector<std::uint32_t>& placesOf(const std::vector<double>& recv, std::size_t width, std::size_t key_at);
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  Decomposition decomposition_;
  HaloExchange halo_;
  System local_;
  std::vector<std::uint64_t> keys_;  // of the local particles, ascending
  std::vector<char> is_own_;
  bool whole_uniform_ = false;  // every particle of the whole system has one radius
  std::vector<std::uint32_t> places_;  // placesOf's cache, valid for the list build places_builds_
  std::vector<std::uint32_t> record_at_;  // its inverse: the record of each place
  std::uint64_t places_builds_ = ~std::uint64_t{0};
  std::vector<double> light_send_;
  std::size_t whole_size_ = 0;              // N
  std::vector<char> is_tracer_;             // by id (watchTracers)
  std::size_t watched_ = 0;                 // how many
  std::vector<std::uint32_t> tracer_slot_;  // rank 0: by tracer, its slot in the last `whole` gathered into
  std::vector<std::uint32_t> own_tracers_;  // local indices of the own tracers, for the list build below
  std::uint64_t own_tracers_builds_ = ~std::uint64_t{0};
};

}  // namespace jamflow::parallel
