// The thread speed-up model (see thread_model.hpp).
#include "jamflow/thread_model.hpp"

#include <algorithm>

namespace jamflow {

double threadSpeedup(std::int64_t n, int threads) {
  const double t = std::max(1, threads);
  return t / (1.0 + (t - 1.0) * kSyncParticles / std::max<double>(1.0, static_cast<double>(n)));
}

int usefulThreads(std::int64_t n, int cores) {
  int t = 1;
  while (t < cores && threadSpeedup(n, t + 1) >= (1.0 + kMinThreadGain) * threadSpeedup(n, t)) ++t;
  return t;
}

}  // namespace jamflow
