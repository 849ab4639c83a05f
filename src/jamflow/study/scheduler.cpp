// CorePool, the speed-up model and the makespan simulation (see scheduler.hpp).
#include "jamflow/study/scheduler.hpp"

#include <algorithm>
#include <limits>
#include <numeric>

namespace jamflow::study {

namespace {
// The gain of one more thread for a point of size n now on t threads (0 when it would not pay).
double marginalGain(std::int64_t n, int t, int cores) {
  if (t >= usefulThreads(n, cores)) return 0.0;
  return threadSpeedup(n, t + 1) / threadSpeedup(n, t) - 1.0;
}
}  // namespace

CorePool::CorePool(int cores, int workers)
    : slots_(static_cast<std::size_t>(std::max(1, workers))), cores_(std::max(1, cores)),
      spare_(std::max(0, cores_ - std::max(1, workers))) {}

int CorePool::spare() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return spare_;
}

void CorePool::startPoint(int worker, std::int64_t n) {
  std::lock_guard<std::mutex> lock(mutex_);
  Slot& s = slots_[static_cast<std::size_t>(worker)];
  s.n = n;
  s.running = true;
  s.budget.store(1);
  rebalance();
}

void CorePool::endPoint(int worker) {
  std::lock_guard<std::mutex> lock(mutex_);
  Slot& s = slots_[static_cast<std::size_t>(worker)];
  spare_ += s.budget.load() - 1;
  s.budget.store(1);
  s.running = false;
  rebalance();
}

void CorePool::retire(int worker) {
  std::lock_guard<std::mutex> lock(mutex_);
  Slot& s = slots_[static_cast<std::size_t>(worker)];
  if (s.running) spare_ += s.budget.load() - 1;
  s.running = false;
  s.budget.store(0);
  spare_ += 1;
  rebalance();
}

void CorePool::rebalance() {
  while (spare_ > 0) {
    Slot* best = nullptr;
    double best_gain = 0.0;
    for (auto& s : slots_) {
      if (!s.running) continue;
      const double g = marginalGain(s.n, s.budget.load(), cores_);
      if (g > best_gain) {
        best_gain = g;
        best = &s;
      }
    }
    if (!best) return;
    best->budget.store(best->budget.load() + 1);
    --spare_;
  }
}

double simulateMakespan(const std::vector<ChainWork>& chains, int cores) {
  cores = std::max(1, cores);
  std::vector<std::size_t> order(chains.size());
  std::iota(order.begin(), order.end(), 0);
  auto total = [&](std::size_t c) { return std::accumulate(chains[c].seconds.begin(), chains[c].seconds.end(), 0.0); };
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return total(a) > total(b); });
  const int workers = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(cores), chains.size()));
  if (workers == 0) return 0.0;
  struct Worker {
    int chain = -1;
    std::size_t point = 0;
    double left = 0.0;  // single-thread seconds left in the current point
    int threads = 1;
  };
  std::vector<Worker> w(static_cast<std::size_t>(workers));
  std::size_t next = 0;
  int spare = cores - workers;
  auto startNext = [&](Worker& k) {
    while (true) {
      if (k.chain >= 0 && k.point + 1 < chains[static_cast<std::size_t>(k.chain)].seconds.size()) {
        ++k.point;
      } else if (next < order.size()) {
        k.chain = static_cast<int>(order[next++]);
        k.point = 0;
        if (chains[static_cast<std::size_t>(k.chain)].seconds.empty()) continue;
      } else {
        k.chain = -1;
        return;
      }
      k.left = chains[static_cast<std::size_t>(k.chain)].seconds[k.point];
      k.threads = 1;
      return;
    }
  };
  auto nOf = [&](const Worker& k) { return chains[static_cast<std::size_t>(k.chain)].n[k.point]; };
  auto rebalance = [&] {
    while (spare > 0) {
      Worker* best = nullptr;
      double g = 0.0;
      for (auto& k : w)
        if (k.chain >= 0) {
          const double gk = marginalGain(nOf(k), k.threads, cores);
          if (gk > g) {
            g = gk;
            best = &k;
          }
        }
      if (!best) return;
      ++best->threads;
      --spare;
    }
  };
  for (auto& k : w) startNext(k);
  rebalance();
  double now = 0.0;
  while (true) {
    double dt = std::numeric_limits<double>::infinity();
    for (const auto& k : w)
      if (k.chain >= 0) dt = std::min(dt, k.left / threadSpeedup(nOf(k), k.threads));
    if (!(dt < std::numeric_limits<double>::infinity())) break;
    now += dt;
    for (auto& k : w) {
      if (k.chain < 0) continue;
      k.left -= dt * threadSpeedup(nOf(k), k.threads);
      if (k.left <= 1e-12 * std::max(1.0, now)) {
        spare += k.threads - 1;
        startNext(k);
        if (k.chain < 0) spare += 1;
      }
    }
    rebalance();
  }
  return now;
}

}  // namespace jamflow::study
