// How a study shares the machine's cores among its chains (`jamflow study --jobs auto`, the default).
//
// Speed-up model of one point on t threads: threadSpeedup / usefulThreads (thread_model.hpp).
//
// Policy (CorePool): the study runs min(C, chains) workers; each owns one core and runs chains longest first,
// one after another. A worker that finds no chain left gives its core to the pool, and every spare core goes at
// once to the running point that gains most from one more thread (the point polls its budget every step, so it
// takes the core in the middle of a long run); a point that ends returns its extra cores to the pool. Results
// do not depend on the thread count (fixed-order sums), so re-packing changes only the wall time.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <mutex>
#include <vector>

#include "jamflow/thread_model.hpp"

namespace jamflow::study {

// Wall time of chains (each a list of (N, single-thread seconds) points run in order) on `cores` cores under
// the CorePool policy, by event simulation; the dry run's estimate. The pool hands out cores by the model;
// `speedup(N, t)` is how fast a point then runs on a budget of t (the dry run passes measured speed-ups).
struct ChainWork {
  std::vector<std::int64_t> n;
  std::vector<double> seconds;  // single-thread seconds of each point
};
using SpeedupFunction = std::function<double(std::int64_t n, int threads)>;
double simulateMakespan(const std::vector<ChainWork>& chains, int cores, const SpeedupFunction& speedup = threadSpeedup);

class CorePool {
 public:
  CorePool(int cores, int workers);
  // The budget a worker's running point polls; 1 while its point starts.
  const std::atomic<int>* budget(int worker) const { return &slots_[static_cast<std::size_t>(worker)].budget; }
  void startPoint(int worker, std::int64_t n);
  void endPoint(int worker);
  void retire(int worker);  // no chain left for this worker: its core goes to the pool
  int spare() const;

 private:
  struct Slot {
    std::atomic<int> budget{1};
    std::int64_t n = 0;
    bool running = false;
  };
  void rebalance();  // with mutex_ held
  mutable std::mutex mutex_;
  std::vector<Slot> slots_;
  int cores_, spare_;
};

}  // namespace jamflow::study
