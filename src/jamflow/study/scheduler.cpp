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

double simulateMakespan(const std::vector<ChainWork>& chains, int cores, const SpeedupFunction& speedup) {
  // The pool itself decides the threads (the policy is written once); this loop only advances time.
  cores = std::max(1, cores);
  std::vector<std::size_t> order(chains.size());
  std::iota(order.begin(), order.end(), 0);
  auto total = [&](std::size_t c) { return std::accumulate(chains[c].seconds.begin(), chains[c].seconds.end(), 0.0); };
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return total(a) > total(b); });
  const int workers = static_cast<int>(std::min<std::size_t>(static_cast<std::size_t>(cores), chains.size()));
  if (workers == 0) return 0.0;
  CorePool pool(cores, workers);
  struct Worker {
    int chain = -1;
    std::size_t point = 0;
    double left = 0.0;  // single-thread seconds left in the current point
  };
  std::vector<Worker> w(static_cast<std::size_t>(workers));
  std::size_t next = 0;
  auto nOf = [&](const Worker& k) { return chains[static_cast<std::size_t>(k.chain)].n[k.point]; };
  auto startNext = [&](int id) {  // the worker's next point (its chain's, else a new chain's), or retire
    Worker& k = w[static_cast<std::size_t>(id)];
    while (true) {
      if (k.chain >= 0 && k.point + 1 < chains[static_cast<std::size_t>(k.chain)].seconds.size()) {
        ++k.point;
      } else if (next < order.size()) {
        k.chain = static_cast<int>(order[next++]);
        k.point = 0;
        if (chains[static_cast<std::size_t>(k.chain)].seconds.empty()) continue;
      } else {
        k.chain = -1;
        pool.retire(id);
        return;
      }
      k.left = chains[static_cast<std::size_t>(k.chain)].seconds[k.point];
      pool.startPoint(id, nOf(k));
      return;
    }
  };
  auto speed = [&](int id) { return speedup(nOf(w[static_cast<std::size_t>(id)]), pool.budget(id)->load()); };
  for (int id = 0; id < workers; ++id) startNext(id);
  double now = 0.0;
  while (true) {
    double dt = std::numeric_limits<double>::infinity();
    for (int id = 0; id < workers; ++id)
      if (w[static_cast<std::size_t>(id)].chain >= 0) dt = std::min(dt, w[static_cast<std::size_t>(id)].left / speed(id));
    if (!(dt < std::numeric_limits<double>::infinity())) break;
    now += dt;
    std::vector<int> done;
    for (int id = 0; id < workers; ++id) {
      Worker& k = w[static_cast<std::size_t>(id)];
      if (k.chain < 0) continue;
      k.left -= dt * speed(id);
      if (k.left <= 1e-12 * std::max(1.0, now)) done.push_back(id);
    }
    for (int id : done) {  // budgets change only after every point has advanced by dt
      pool.endPoint(id);
      startNext(id);
    }
  }
  return now;
}

}  // namespace jamflow::study
