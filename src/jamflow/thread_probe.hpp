// The measured thread choice of a run whose thread count is the engine's to pick (no --threads, no
// OMP_NUM_THREADS). The model of thread_model.hpp guesses from N alone; what a second thread gains also depends
// on the machine (on a VM whose two vCPUs sit on different L3 caches, a cache line moves between them in
// ~250 ns, and each step moves the records of the particles on the threads' shared boundary: 2 threads were
// 0.92× one thread at N = 4119 there, bench/RESULTS.md). Results do not depend on the thread count (fixed-order
// sums), so the run can simply try:
//   a probe times alternating windows of steps on each candidate count (1, 2, 4, … up to the most allowed, and
//   the most itself; the most first), each window at least kWindowSteps steps and kWindowSeconds long, two rounds; a count's
//   cost is the median step time over its windows (the first step of a window, which refits the work split,
//   left out), and the run keeps the fewest threads within kMinGain of the fastest cost.
// Probes repeat after every kReprobeSeconds of stepping (the machine's speed drifts) and when the most allowed
// changes (a study's core budget). The clock is the caller's: stepTook() is given each step's duration.
// Storage is reserved at construction (up to kMaxSamples step times per window), so stepping allocates nothing
// unless a budget grows beyond the counts reserved for.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace jamflow {

class ThreadProbe {
 public:
  static constexpr std::int64_t kWindowSteps = 16;
  static constexpr double kWindowSeconds = 0.01;
  static constexpr int kRounds = 2;
  static constexpr double kMinGain = 0.05;
  static constexpr double kReprobeSeconds = 300.0;
  static constexpr std::size_t kMaxSamples = 512;  // step times kept per window (a window may be longer)

  // `most_ever`: the largest budget setMost() is expected to give (storage is reserved for its candidates).
  explicit ThreadProbe(int most, int most_ever = 0);
  // The thread count for the next step.
  int threads() const { return probing() ? candidates_[current()] : chosen_; }
  // The step taken on threads() lasted `seconds`.
  void stepTook(double seconds);
  // A new upper bound (a study's budget): the probe starts again over the counts it allows.
  void setMost(int most);
  int most() const { return most_; }
  bool probing() const { return window_ < windows(); }
  // After a probe: how fast each candidate stepped relative to one thread (cost(1) / cost(t)), in the order of
  // candidates(); empty before the first probe has ended.
  const std::vector<int>& candidates() const { return candidates_; }
  const std::vector<double>& lastSpeedups() const { return speedups_; }
  // Increments when a probe ends (for the caller's message).
  int probesDone() const { return probes_done_; }

 private:
  std::size_t windows() const { return candidates_.size() > 1 ? kRounds * candidates_.size() : 0; }
  // The candidate of the current window: the most threads first, so that a budget that grows is used at once.
  std::size_t current() const { return candidates_.size() - 1 - window_ % candidates_.size(); }
  void start();
  void finish();

  int most_ = 1;
  std::vector<int> candidates_;
  std::vector<std::vector<double>> times_;  // per candidate: its windows' step times
  std::vector<double> cost_;
  std::size_t window_ = 0;
  std::int64_t window_steps_ = 0;
  double window_seconds_ = 0.0;
  double since_probe_ = 0.0;
  int chosen_ = 1;
  std::vector<double> speedups_;
  int probes_done_ = 0;
};

}  // namespace jamflow
