// How many threads a point of N particles can use, as a model of N alone: the study scheduler's guess where
// to place its cores (study/scheduler.hpp), the thread count over MPI ranks and of a Python Simulation. A run
// in one process measures instead (thread_probe.hpp). Model: the step's parallel work grows with N, its per-step
// synchronisation (fork/join, barriers) does not, so on t threads
//   s(N, t) = t / (1 + (t − 1) N_sync / N),   N_sync = kSyncParticles,
// a second thread pays (s > 1) only for N > N_sync, and usefulThreads(N, C) is the largest t ≤ C whose last
// thread still adds at least kMinThreadGain. bench/RESULTS.md has the measurements behind N_sync (bench/thread-scaling).
#pragma once

#include <cstdint>

namespace jamflow {

constexpr double kSyncParticles = 1500.0;
constexpr double kMinThreadGain = 0.10;

double threadSpeedup(std::int64_t n, int threads);
int usefulThreads(std::int64_t n, int cores);

}  // namespace jamflow
