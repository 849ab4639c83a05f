// Domain: a System's share of a decomposition over processes (docs/parallel.md).
//   The System then holds one rank's own particles and its ghosts (whole copies of other ranks' particles
//   within the list radius), stored in the global storage order. It steps all of them: a ghost's drift is its
//   owner's, bit for bit, from the same inputs. Three things need the other ranks, and the System asks its
//   domain for them at the points of the step where the single process would use the whole system:
//     the rebuild and near-partition schedules: global maxima of the displacements (exact: MPI_MAX);
//     a list build: particles to the owners of their new cells, new ghosts, rows for own particles only;
//     after each force evaluation: the ghosts' forces (and velocities, when the kick was fused) from their
//     owners, who alone hold whole rows.
// The engine knows nothing of MPI; parallel/distributed_system.hpp implements this over MPI.
#pragma once

#include "jamflow/box.hpp"
#include "jamflow/neighbor_list.hpp"
#include "jamflow/particles.hpp"

namespace jamflow {

class Domain {
 public:
  virtual ~Domain() = default;
  // values[k] ← max over the ranks of values[k]; collective.
  virtual void maxOverRanks(double* values, int count) = 0;
  // A list build at the box's current strain: redistributes `local` (own + ghosts) and builds `list` with rows
  // for own particles only. The displacements since the build are reset by the caller. Collective.
  virtual void rebuild(Particles& local, NeighborList& list, const LeesEdwardsBox& box) = 0;
  // Ghosts' forces, and with `velocities` their velocities, from their owners. Collective.
  virtual void refreshGhosts(Particles& local, bool velocities) = 0;
};

}  // namespace jamflow
