// WorkSplit: shares proportional to each thread's smoothed speed (equations in work_split.hpp).
#include "jamflow/work_split.hpp"

#include <algorithm>
#include <cmath>

#include <omp.h>

namespace jamflow {

std::pair<std::size_t, std::size_t> WorkSplit::even(std::size_t units, int t, int nthreads) {
  const auto n = static_cast<std::size_t>(std::max(nthreads, 1));
  const auto k = static_cast<std::size_t>(t);
  return {units * k / n, units * (k + 1) / n};
}

void WorkSplit::reset(std::size_t units, int threads) {
  threads = std::max(threads, 1);
  units_ = units;
  bounds_.resize(static_cast<std::size_t>(threads) + 1);
  for (int t = 0; t <= threads; ++t)
    bounds_[static_cast<std::size_t>(t)] = t == threads ? units : even(units, t, threads).first;
  time_.assign(static_cast<std::size_t>(threads), 0.0);
  speed_.assign(static_cast<std::size_t>(threads), 0.0);
}

std::pair<std::size_t, std::size_t> WorkSplit::mine(const WorkSplit* split, std::size_t units) {
  const int t = omp_get_thread_num(), nthreads = omp_get_num_threads();
  return split ? split->range(units, t, nthreads) : even(units, t, nthreads);
}

std::pair<std::size_t, std::size_t> WorkSplit::range(std::size_t units, int t, int nthreads) const {
  if (nthreads != threads() || units != units_) return even(units, t, nthreads);
  return {bounds_[static_cast<std::size_t>(t)], bounds_[static_cast<std::size_t>(t) + 1]};
}

void WorkSplit::rebalance() {
  const std::size_t nt = time_.size();
  if (nt < 2 || units_ == 0) {
    std::fill(time_.begin(), time_.end(), 0.0);
    return;
  }
  bool measured = true;
  for (std::size_t t = 0; t < nt; ++t) measured = measured && time_[t] > 0.0 && bounds_[t + 1] > bounds_[t];
  if (measured) {
    for (std::size_t t = 0; t < nt; ++t) {
      const double s = static_cast<double>(bounds_[t + 1] - bounds_[t]) / time_[t];
      speed_[t] = speed_[t] > 0.0 ? (1.0 - kSmoothing) * speed_[t] + kSmoothing * s : s;
    }
    double total = 0.0;
    for (double s : speed_) total += s;
    // Cumulative shares, at least one unit each, rounded to the nearest unit.
    double cumulative = 0.0;
    for (std::size_t t = 1; t < nt; ++t) {
      cumulative += speed_[t - 1];
      const auto ideal = static_cast<std::size_t>(std::llround(cumulative / total * static_cast<double>(units_)));
      const std::size_t lo = bounds_[t - 1] + 1, hi = units_ - (nt - t);
      bounds_[t] = lo <= hi ? std::clamp(ideal, lo, hi) : bounds_[t];
    }
  }
  std::fill(time_.begin(), time_.end(), 0.0);
}

}  // namespace jamflow
