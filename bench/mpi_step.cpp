// The distributed step's cost (docs/parallel.md, issue: R ranks × T threads against one process):
//   mpirun -np R jamflow_mpi_step [N [STEPS [whole]]]
// Every rank makes the same state (random positions, FIRE, uniform shear at γ̇ = 1e-3, dt = 0.02), steps it
// 200 times to start moving, then times STEPS steps (thermo measured every 5th, as a run at this rate does
// far less often): with R = 1 and "whole" the plain single-process System (no domain), otherwise the
// DistributedSystem. Prints ns per particle-step (wall time of the slowest rank), the halo per step and the
// list builds. The state is not a steady sheared one: the timings compare paths, they are not the engine's speed.
#include <mpi.h>

#include <omp.h>

#include <cstdio>
#include <string>

#include "jamflow/config.hpp"
#include "jamflow/parallel/distributed_system.hpp"
#include "jamflow/system.hpp"

using namespace jamflow;

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0, size = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &size);
  Config cfg;
  cfg.n = argc > 1 ? std::stoll(argv[1]) : 80000;
  const long steps = argc > 2 ? std::stol(argv[2]) : 1000;
  const bool whole_path = argc > 3 && std::string(argv[3]) == "whole" && size == 1;
  cfg.rate = 1e-3;
  cfg.dt = 0.02;
  System start(cfg);
  start.initialiseRandom(1, true);
  for (int s = 0; s < 200; ++s) start.step(false, true);
  start.settle();
  // A state whose list was just built (DistributedSystem's precondition): rebuild by re-applying the config
  // with another skin, then back.
  Config other = cfg;
  other.skin = cfg.skin * 1.0000001;
  start.applyConfig(other);
  start.evaluateForces(false);
  double seconds = 0.0;
  std::size_t builds = 0, halo_bytes = 0, ghosts = 0;
  if (whole_path) {
    const std::size_t b0 = start.neighborList().builds();
    const double t0 = MPI_Wtime();
    for (long s = 0; s < steps; ++s) start.step(s % 5 == 0, s % 5 == 0);
    seconds = MPI_Wtime() - t0;
    builds = start.neighborList().builds() - b0;
  } else {
    parallel::DistributedSystem parts(MPI_COMM_WORLD, start, chooseProcessorGrid(size, NeighborList::cellsPerSide(
        start.box().length(), start.neighborList().listRadius())));
    const std::size_t b0 = parts.local().neighborList().builds();
    MPI_Barrier(MPI_COMM_WORLD);
    const double t0 = MPI_Wtime();
    for (long s = 0; s < steps; ++s) parts.step(s % 5 == 0, s % 5 == 0);
    seconds = MPI_Wtime() - t0;
    builds = parts.local().neighborList().builds() - b0;
    halo_bytes = parts.halo().bytesSent();
    ghosts = parts.halo().ghosts();
  }
  MPI_Allreduce(MPI_IN_PLACE, &seconds, 1, MPI_DOUBLE, MPI_MAX, MPI_COMM_WORLD);
  MPI_Allreduce(MPI_IN_PLACE, &halo_bytes, 1, MPI_UNSIGNED_LONG, MPI_MAX, MPI_COMM_WORLD);
  MPI_Allreduce(MPI_IN_PLACE, &ghosts, 1, MPI_UNSIGNED_LONG, MPI_MAX, MPI_COMM_WORLD);
  if (rank == 0)
    std::printf("mpi_step: N %lld, R %d x T %d, %s: %.2f ns per particle-step (%ld steps, %zu list builds; per rank "
                "at most %zu ghosts, %zu bytes per refresh)\n",
                static_cast<long long>(cfg.n), size, omp_get_max_threads(), whole_path ? "single process" : "distributed",
                seconds * 1e9 / (static_cast<double>(steps) * static_cast<double>(cfg.n)), steps, builds, ghosts,
                halo_bytes);
  MPI_Finalize();
  return 0;
}
