// HaloExchange: the ghosts of one rank of a domain decomposition (decomposition.hpp), over MPI.
//   At a list build (build()): each rank sends the particles it owns that lie in another rank's halo cells to
//   that rank (counts by MPI_Alltoall, records by MPI_Alltoallv). A ghost is an exact copy of its owner's
//   wrapped position, velocity and radius, with the particle's key (its place in the global storage order).
//   The rank's local particles are its own and its ghosts merged in key order, so that the list fill sees each
//   cell's particles in the global order and builds every own row as the whole system would (docs/parallel.md).
//   A ghost is the whole particle (every array), so that a rank can step its ghosts as their owners do.
//   Between builds (refresh()): the same particles, in the same order, send the given arrays (the forces after
//   each evaluation; update(): positions and velocities), point to point (MPI_Isend / MPI_Irecv) with only
//   the ranks that share a halo.
// The build's collectives are over all ranks (O(R) per build, not per step).
#pragma once

#include <mpi.h>

#include <cstdint>
#include <initializer_list>
#include <vector>

#include "jamflow/box.hpp"
#include "jamflow/decomposition.hpp"
#include "jamflow/particles.hpp"

namespace jamflow::parallel {

class HaloExchange {
 public:
  HaloExchange(MPI_Comm comm, const Decomposition& decomposition);

  // From this rank's own particles (`own`, with their keys) at a list build: fills `local` with own and ghost
  // particles in key order, `local_keys` with their keys and `is_own` with which are this rank's.
  void build(const Particles& own, const std::vector<std::uint64_t>& own_keys, const LeesEdwardsBox& box,
             double list_radius, Particles& local, std::vector<std::uint64_t>& local_keys, std::vector<char>& is_own);
  // The same exchange from given lists (a start from a state whose list rows fix the ghosts): `send[q]` the local
  // indices of the own particles rank q holds as ghosts, `ghosts[q]` the local indices of this rank's ghosts
  // owned by q, each in key order (so the two sides agree). No message is sent.
  void adopt(const std::vector<std::vector<std::uint32_t>>& send, const std::vector<std::vector<std::uint32_t>>& ghosts);
  // After the own particles of `local` have moved: refreshes every ghost from its owner (positions, velocities).
  void update(Particles& local);
  // Refreshes the given arrays of every ghost from its owner; allocates nothing.
  using Field = std::vector<double> Particles::*;
  static constexpr std::size_t kMaxRefreshFields = 6;
  void refresh(Particles& local, std::initializer_list<Field> fields);

  std::size_t ghosts() const { return ghost_slot_.size(); }
  // Bytes and messages this rank sent at the last update (the halo traffic of one step).
  std::size_t bytesSent() const { return bytes_sent_; }
  std::size_t messagesSent() const { return messages_sent_; }

 private:
  void setPlan();  // partners, buffers and requests from the counts and lists
  MPI_Comm comm_;
  const Decomposition& decomposition_;
  int rank_ = 0, size_ = 1;
  std::vector<std::uint32_t> send_local_;  // local indices of the own particles sent, grouped by destination
  std::vector<int> send_counts_, recv_counts_;  // records per rank
  std::vector<std::uint32_t> ghost_slot_;  // local index of each received ghost, in receive order
  std::vector<double> send_buffer_, recv_buffer_;
  std::vector<int> send_partners_, recv_partners_;  // the ranks with something to send to / receive from
  std::vector<MPI_Request> requests_;                // one per partner of an update
  std::size_t bytes_sent_ = 0, messages_sent_ = 0;
};

}  // namespace jamflow::parallel
