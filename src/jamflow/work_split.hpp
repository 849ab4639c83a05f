// WorkSplit: contiguous shares of a range of work units (blocks of particles) for the threads of the step's
// parallel regions, re-balanced from the time each thread measured on its share.
//   share_t ∝ s_t,   s_t ← (1 − a) s_t + a (units_t / seconds_t),   a = kSmoothing
// A thread that is slower (a busier virtual CPU, an interrupt-handling core) gets fewer units on the next
// step instead of making the other wait at the barrier. Results never depend on the split: each particle's
// force, drift and kick are computed by one thread from the same inputs in the same order, the contact
// measures are summed per fixed block, and the maxima are order-free. Only the timing feeds back.
// The drift and the force kernel use the same split, so a thread's kernel reads the records its drift wrote.
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

namespace jamflow {

// The unit of work of the step's passes (and of the force kernel's measure reduction): blocks of particles.
inline constexpr std::size_t kForceBlockParticles = 1024;
inline std::size_t forceBlocks(std::size_t n) { return (n + kForceBlockParticles - 1) / kForceBlockParticles; }

class WorkSplit {
 public:
  // An even split of `units` over `threads`; fit() resets only when either differs from the current split.
  void reset(std::size_t units, int threads);
  void fit(std::size_t units, int threads) {
    if (units != units_ || threads != this->threads()) reset(units, threads);
  }
  std::size_t units() const { return units_; }
  int threads() const { return static_cast<int>(bounds_.size()) - 1; }
  // Thread t's units [first, second). When the region has a different thread count or unit count than the
  // split (a caller outside the step), an even split is returned.
  std::pair<std::size_t, std::size_t> range(std::size_t units, int t, int nthreads) const;
  static std::pair<std::size_t, std::size_t> even(std::size_t units, int t, int nthreads);
  // Inside a parallel region: the calling thread's units, from `split` or (null) an even split.
  static std::pair<std::size_t, std::size_t> mine(const WorkSplit* split, std::size_t units);
  // Inside a region: thread t spent `seconds` on its share this step (accumulates over the step's regions).
  void addTime(int t, double seconds) {
    if (t >= 0 && static_cast<std::size_t>(t) < time_.size()) time_[static_cast<std::size_t>(t)] += seconds;
  }
  // Outside regions, once per step: new shares from the times, then the times are cleared.
  void rebalance();

  static constexpr double kSmoothing = 0.25;

 private:
  std::size_t units_ = 0;
  std::vector<std::size_t> bounds_{0, 0};  // threads + 1 entries
  std::vector<double> time_;
  std::vector<double> speed_;  // smoothed units per second
};

}  // namespace jamflow
