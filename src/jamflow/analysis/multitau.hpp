// MultiTau: multiple-tau ("logarithmic") time correlator over many channels at once
// (Ramírez, Sukumaran, Vorselaars & Likhtman, J. Chem. Phys. 133, 154103 (2010); m = 2).
//
//   level 0 holds the last p raw samples; lags j = 0 … p−1 (in samples)
//   level l ≥ 1 holds the last p coarse-grained samples, each standing for 2^l raw samples;
//               lags j·2^l for j = p/2 … p−1, so the levels tile the lag axis without overlap
//   coarse-graining from level l to l+1: Average (mean of 2 consecutive values — for velocities, the standard
//               multiple-tau scheme; the smoothing error at lag t is O((2^l/t)² t² C''), i.e. ≤ (2/p)² relative)
//               or Decimate (keep every second value — exact for displacements: the MSD at a coarse lag is the
//               exact MSD, just from fewer time origins)
//   kernel:     Product  Σ_c x_c(t) x_c(t+lag)            (velocity autocorrelation)
//               SquaredDifference  Σ_c (x_c(t+lag) − x_c(t))²  (mean-square displacement)
// Channels are grouped (e.g. x, y, z components of all tracers: group g = channels [g·K, (g+1)·K)); each
// add() accumulates per-group sums and a pair count per (level, lag) into caller-owned arrays, so the caller
// can split the time axis into blocks for error estimates. Memory: levels·p·channels values, fixed at
// construction (logarithmic in the longest lag, independent of the run length).
// Summation order is fixed (32 partial sums per group), so results do not depend on the thread count.
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace jamflow::analysis {

enum class CorrKernel { Product, SquaredDifference };
enum class Coarsen { Average, Decimate };

template <class T>
class MultiTau {
 public:
  MultiTau() = default;
  MultiTau(std::size_t groups, std::size_t per_group, int p, int levels, CorrKernel kernel, Coarsen coarsen)
      : groups_(groups), per_group_(per_group), p_(p), levels_(levels), kernel_(kernel), coarsen_(coarsen) {
    const std::size_t c = channels();
    buf_.assign(static_cast<std::size_t>(levels_) * p_ * c, T{});
    if (coarsen_ == Coarsen::Average) acc_.assign(static_cast<std::size_t>(levels_) * c, T{});
    inserted_.assign(levels_, 0);
    pending_.assign(levels_, 0);
  }

  std::size_t channels() const { return groups_ * per_group_; }
  std::size_t groups() const { return groups_; }
  int p() const { return p_; }
  int levels() const { return levels_; }
  // Number of (level, lag) slots; slot (l, j) is at index l·p + j (unused slots: j < p/2 for l ≥ 1).
  std::size_t slots() const { return static_cast<std::size_t>(levels_) * p_; }
  // Lag of slot (l, j) in raw samples.
  static std::int64_t lag(int l, int j) { return static_cast<std::int64_t>(j) << l; }
  int firstLag(int l) const { return l == 0 ? 0 : p_ / 2; }
  // Largest lag the correlator can measure, in raw samples.
  std::int64_t maxLag() const { return lag(levels_ - 1, p_ - 1); }

  // Add one sample (channels() values). sums: slots()·groups() doubles, counts: slots() doubles.
  void add(const T* x, double* sums, double* counts) { addAt(0, x, sums, counts); }

  // Raw state for checkpoints.
  std::vector<T>& buffer() { return buf_; }
  std::vector<T>& accumulator() { return acc_; }
  std::vector<std::int64_t>& inserted() { return inserted_; }
  std::vector<std::int64_t>& pending() { return pending_; }
  const std::vector<T>& buffer() const { return buf_; }
  const std::vector<T>& accumulator() const { return acc_; }
  const std::vector<std::int64_t>& inserted() const { return inserted_; }
  const std::vector<std::int64_t>& pending() const { return pending_; }

 private:
  T* row(int l, std::int64_t slot) { return buf_.data() + (static_cast<std::size_t>(l) * p_ + slot) * channels(); }

  void addAt(int l, const T* x, double* sums, double* counts) {
    const std::size_t c = channels();
    const std::int64_t head = inserted_[l] % p_;
    T* dst = row(l, head);
    std::copy(x, x + c, dst);
    ++inserted_[l];
    const int jmax = static_cast<int>(std::min<std::int64_t>(p_, inserted_[l])) - 1;
    for (int j = firstLag(l); j <= jmax; ++j) {
      const T* old = row(l, (head - j + p_) % p_);
      double* s = sums + (static_cast<std::size_t>(l) * p_ + j) * groups_;
      for (std::size_t g = 0; g < groups_; ++g) s[g] += groupSum(dst + g * per_group_, old + g * per_group_);
      counts[static_cast<std::size_t>(l) * p_ + j] += 1.0;
    }
    if (l + 1 >= levels_) return;
    if (coarsen_ == Coarsen::Average) {
      T* acc = acc_.data() + static_cast<std::size_t>(l) * c;
      if (pending_[l] == 0) {
        std::copy(dst, dst + c, acc);
        pending_[l] = 1;
      } else {
#pragma omp simd
        for (std::size_t i = 0; i < c; ++i) acc[i] = static_cast<T>(0.5) * (acc[i] + dst[i]);
        pending_[l] = 0;
        addAt(l + 1, acc, sums, counts);
      }
    } else {
      if (pending_[l] == 0) {
        pending_[l] = 1;
      } else {
        pending_[l] = 0;
        addAt(l + 1, dst, sums, counts);  // level l+1 copies it first; deeper levels never touch level l
      }
    }
  }

  // Σ_i f(a_i, b_i) with kW independent partial sums (four 512-bit registers' worth: a single accumulator
  // would make the loop latency-bound on the add chain), accumulated in T (float: each partial sum holds
  // ≤ n/64 terms, relative rounding ~1e-6) and summed in double; fixed order, independent of threads.
  double groupSum(const T* a, const T* b) const {
    constexpr std::size_t kW = 4 * 64 / sizeof(T);
    const std::size_t n = per_group_;
    T acc[kW] = {};
    const std::size_t whole = n - n % kW;
    if (kernel_ == CorrKernel::Product) {
      for (std::size_t i = 0; i < whole; i += kW) {
#pragma omp simd
        for (std::size_t u = 0; u < kW; ++u) acc[u] += a[i + u] * b[i + u];
      }
    } else {
      for (std::size_t i = 0; i < whole; i += kW) {
#pragma omp simd
        for (std::size_t u = 0; u < kW; ++u) {
          const T d = a[i + u] - b[i + u];
          acc[u] += d * d;
        }
      }
    }
    double s = 0.0;
    for (std::size_t u = 0; u < kW; ++u) s += static_cast<double>(acc[u]);
    if (kernel_ == CorrKernel::Product) {
      for (std::size_t q = whole; q < n; ++q) s += static_cast<double>(a[q]) * static_cast<double>(b[q]);
    } else {
      for (std::size_t q = whole; q < n; ++q) {
        const double d = static_cast<double>(a[q]) - static_cast<double>(b[q]);
        s += d * d;
      }
    }
    return s;
  }

  std::size_t groups_ = 0, per_group_ = 0;
  int p_ = 16, levels_ = 1;
  CorrKernel kernel_ = CorrKernel::Product;
  Coarsen coarsen_ = Coarsen::Average;
  std::vector<T> buf_;                 // [level][slot][channel] ring buffers
  std::vector<T> acc_;                 // [level][channel] running average (Average only)
  std::vector<std::int64_t> inserted_;  // values inserted per level
  std::vector<std::int64_t> pending_;   // values waiting to be coarse-grained per level (0 or 1)
};

}  // namespace jamflow::analysis
