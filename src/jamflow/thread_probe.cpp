// The measured thread choice (see thread_probe.hpp): windows of steps on each candidate count, median step
// times, the fewest threads within kMinGain of the fastest.
#include "jamflow/thread_probe.hpp"

#include <algorithm>

namespace jamflow {

namespace {
double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m), v.end());
  const double hi = v[m];
  if (v.size() % 2 == 1) return hi;
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m)));
}
}  // namespace

ThreadProbe::ThreadProbe(int most) { setMost(most); }

void ThreadProbe::setMost(int most) {
  most_ = std::max(1, most);
  candidates_.clear();
  for (int t = 1; t < most_; t *= 2) candidates_.push_back(t);
  candidates_.push_back(most_);
  chosen_ = std::min(std::max(chosen_, 1), most_);
  start();
}

void ThreadProbe::start() {
  times_.assign(candidates_.size(), {});
  window_ = 0;
  window_steps_ = 0;
  window_seconds_ = 0.0;
  since_probe_ = 0.0;
  if (candidates_.size() == 1) chosen_ = candidates_[0];
}

void ThreadProbe::stepTook(double seconds) {
  if (!probing()) {
    since_probe_ += seconds;
    if (since_probe_ >= kReprobeSeconds) start();
    return;
  }
  // The first step of a window changes the thread count and refits the work split: not counted.
  if (window_steps_ > 0) times_[current()].push_back(seconds);
  ++window_steps_;
  window_seconds_ += seconds;
  if (window_steps_ > kWindowSteps && window_seconds_ >= kWindowSeconds) {
    ++window_;
    window_steps_ = 0;
    window_seconds_ = 0.0;
    if (!probing()) finish();
  }
}

void ThreadProbe::finish() {
  std::vector<double> cost(candidates_.size());
  for (std::size_t c = 0; c < candidates_.size(); ++c) cost[c] = median(times_[c]);
  const double fastest = *std::min_element(cost.begin(), cost.end());
  // Candidates go up in threads: the first within kMinGain of the fastest is the fewest that pays.
  std::size_t pick = 0;
  while (cost[pick] > (1.0 + kMinGain) * fastest) ++pick;
  chosen_ = candidates_[pick];
  speedups_.resize(candidates_.size());
  for (std::size_t c = 0; c < candidates_.size(); ++c) speedups_[c] = cost[c] > 0.0 ? cost[0] / cost[c] : 1.0;
  ++probes_done_;
}

}  // namespace jamflow
