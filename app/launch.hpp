// How this process was started: alone, or as one of the ranks of mpirun / mpiexec (Open MPI, MPICH) or Slurm's
// srun, read from the variables each sets in every rank's environment.
#pragma once

#include <cstdlib>

namespace jamflow::cli {

// The number of ranks started (1 when none of the launchers' variables is set).
inline int launchedRanks() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "SLURM_STEP_NUM_TASKS"}) {
    const char* v = std::getenv(name);
    if (v && std::atoi(v) > 1) return std::atoi(v);
  }
  return 1;
}

// This process's rank among them (0 when alone).
inline int launchedRank() {
  for (const char* name : {"OMPI_COMM_WORLD_RANK", "PMI_RANK", "SLURM_PROCID"}) {
    const char* v = std::getenv(name);
    if (v) return std::atoi(v);
  }
  return 0;
}

}  // namespace jamflow::cli
