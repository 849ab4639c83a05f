// The measured thread choice (see thread_probe.hpp): windows of steps on each candidate count, median step
// times, the fewest threads within kMinGain of the fastest.
#include "jamflow/thread_probe.hpp"

#include <algorithm>

namespace jamflow {

namespace {
// The median, reordering v in place (its samples are not needed after).
double medianInPlace(std::vector<double>& v) {
  if (v.empty()) return 0.0;
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m), v.end());
  const double hi = v[m];
  if (v.size() % 2 == 1) return hi;
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m)));
}

// The counts a probe under `most` tries: 1, 2, 4, … below it, and `most` itself.
void fillCandidates(int most, std::vector<int>& out) {
  out.clear();
  for (int t = 1; t < most; t *= 2) out.push_back(t);
  out.push_back(most);
}
}  // namespace

ThreadProbe::ThreadProbe(int most, int most_ever) {
  fillCandidates(std::max({1, most, most_ever}), candidates_);
  const std::size_t c = candidates_.size();
  cost_.reserve(c);
  speedups_.reserve(c);
  times_.resize(c);
  for (auto& t : times_) t.reserve(kRounds * kMaxSamples);
  setMost(most);
}

void ThreadProbe::setMost(int most) {
  most_ = std::max(1, most);
  fillCandidates(most_, candidates_);
  chosen_ = std::min(std::max(chosen_, 1), most_);
  start();
}

void ThreadProbe::start() {
  if (times_.size() < candidates_.size()) times_.resize(candidates_.size());
  for (auto& t : times_) t.clear();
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
  std::vector<double>& kept = times_[current()];
  if (window_steps_ > 0 && kept.size() < (window_ / candidates_.size() + 1) * kMaxSamples) kept.push_back(seconds);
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
  cost_.resize(candidates_.size());
  for (std::size_t c = 0; c < candidates_.size(); ++c) cost_[c] = medianInPlace(times_[c]);
  const double fastest = *std::min_element(cost_.begin(), cost_.end());
  // Candidates go up in threads: the first within kMinGain of the fastest is the fewest that pays.
  std::size_t pick = 0;
  while (cost_[pick] > (1.0 + kMinGain) * fastest) ++pick;
  chosen_ = candidates_[pick];
  speedups_.resize(candidates_.size());
  for (std::size_t c = 0; c < candidates_.size(); ++c) speedups_[c] = cost_[c] > 0.0 ? cost_[0] / cost_[c] : 1.0;
  ++probes_done_;
}

}  // namespace jamflow
