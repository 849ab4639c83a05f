// ExactSum: the exact sum of any doubles, rounded once (to nearest, ties to even) when read.
//   A finite double is ±m 2^(e−1075) with m < 2^53, i.e. ±m 2^(e−1) units of 2^−1074, so every finite double
//   is an integer number of units. The accumulator holds that integer as kWords signed 64-bit words of 32
//   bits each, value = Σ_k w_k 2^(32 k) units; add() splits m 2^(e−1) into a 32-bit and a 53-bit part and adds
//   them to two words without carrying (a word absorbs 2^9 such parts before it could overflow); normalize()
//   carries.
// Why: a sum rounded once is independent of the order of its terms, so a global sum over particles or contacts
// is the same bits for any thread count, storage order or domain decomposition (MPI ranks add their words:
// integer addition is associative), and more accurate than any ordered double sum. Infinities and NaNs are
// summed apart and returned as such. Cost: 8–11 ns per term on the development VM (13 interleaved
// accumulators), about 20× a double sum, which is why the single-process engine does not use it
// (bench/RESULTS.md, ninth session); it is for the reductions over ranks (docs/parallel.md). Debian has no
// long-accumulator library; MPFR's mpfr_sum needs the terms in memory at once.
#pragma once

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>

namespace jamflow {

// 128-bit integers (GCC and Clang; __extension__ keeps -Wpedantic quiet about them).
__extension__ typedef unsigned __int128 Uint128;
__extension__ typedef __int128 Int128;

class ExactSum {
 public:
  // 2^1024 (past the largest double) is word 65 with bit 2 set; two words more leave room for the carries of
  // sums far beyond the double range, which round to ±inf.
  static constexpr int kWords = 68;

  void add(double x) {
    const std::uint64_t bits = std::bit_cast<std::uint64_t>(x);
    const int biased = static_cast<int>((bits >> 52) & 0x7ff);
    std::uint64_t m = bits & ((std::uint64_t{1} << 52) - 1);
    if (biased == 0x7ff) {  // inf or NaN
      nonfinite_ += x;
      has_nonfinite_ = true;
      return;
    }
    if (biased != 0) m |= std::uint64_t{1} << 52;
    const int position = (biased == 0 ? 1 : biased) - 1;  // of m's lowest bit, in units of 2^-1074
    const int k = position >> 5;
    const int s = position & 31;
    // m 2^s = low + high 2^32 with low < 2^32 and high = m >> (32 − s) < 2^53: two words per term (the upper
    // one takes up to 53 bits, hence a normalize every kNormalizeEvery terms). A negative term adds both parts
    // negated, branch-free (mixed signs would mispredict); normalize() sorts out the signs of the words.
    const auto sign = static_cast<std::int64_t>(bits) >> 63;  // 0 or −1
    const auto low = static_cast<std::int64_t>((m << s) & 0xffffffffu);
    const auto high = static_cast<std::int64_t>(m >> (32 - s));
    w_[k] += (low ^ sign) - sign;
    w_[k + 1] += (high ^ sign) - sign;
    if (++pending_ >= kNormalizeEvery) normalize();
  }

  ExactSum& operator+=(const ExactSum& o) {
    normalize();  // this one's words below 2^32, the other's within its own bound: the sum stays in range
    for (int k = 0; k < kWords; ++k) w_[k] += o.w_[k];
    nonfinite_ += o.nonfinite_;
    has_nonfinite_ = has_nonfinite_ || o.has_nonfinite_;
    pending_ = o.pending_ + 1;
    if (pending_ >= kNormalizeEvery) normalize();
    return *this;
  }

  // The exact sum rounded to the nearest double (ties to even); ±inf beyond the range; an exact zero is +0.
  double value() const;

  // Carries so that words 0 … kWords−2 lie in [0, 2^32) and the last holds the sign. The value is unchanged.
  void normalize() {
    for (int k = 0; k + 1 < kWords; ++k) {
      const std::int64_t carry = w_[k] >> 32;  // floor division by 2^32 (arithmetic shift)
      w_[k] -= carry * (std::int64_t{1} << 32);
      w_[k + 1] += carry;
    }
    pending_ = 0;
  }

 private:
  // A word gains less than 2^53 per term: 2^9 terms keep it below 2^62 (and a merge below 2^63).
  static constexpr std::uint32_t kNormalizeEvery = std::uint32_t{1} << 9;
  std::array<std::int64_t, kWords> w_{};
  std::uint32_t pending_ = 0;  // chunks added to a word since the last normalize (bounds |w_k|)
  bool has_nonfinite_ = false;
  double nonfinite_ = 0.0;
};

inline double ExactSum::value() const {
  if (has_nonfinite_) return nonfinite_;
  ExactSum a = *this;
  a.normalize();
  const bool negative = a.w_[kWords - 1] < 0;
  if (negative) {
    for (auto& w : a.w_) w = -w;
    a.normalize();
  }
  int h = kWords - 1;
  while (h >= 0 && a.w_[h] == 0) --h;
  if (h < 0) return 0.0;
  if (h < 2) h = 2;
  // The top three words as one integer (96 bits at most: each is below 2^32 but the last, which is small
  // wherever the sum is finite), the rest only as a sticky bit.
  if (h == kWords - 1 && a.w_[h] >= (std::int64_t{1} << 32)) return negative ? -HUGE_VAL : HUGE_VAL;
  Uint128 top = 0;
  for (int k = h; k >= h - 2; --k) top = (top << 32) | static_cast<std::uint64_t>(a.w_[k]);
  bool sticky = false;
  for (int k = 0; k < h - 2; ++k) sticky = sticky || a.w_[k] != 0;
  const auto hi = static_cast<std::uint64_t>(top >> 64), lo = static_cast<std::uint64_t>(top);
  const int length = hi != 0 ? 128 - std::countl_zero(hi) : 64 - std::countl_zero(lo);
  int exponent = 32 * (h - 2) - 1074;  // of top's lowest bit
  std::uint64_t mantissa;
  if (length <= 53) {
    mantissa = lo;  // exact
  } else {
    const int shift = length - 53;
    mantissa = static_cast<std::uint64_t>(top >> shift);
    const Uint128 rest = top & ((static_cast<Uint128>(1) << shift) - 1);
    const Uint128 half = static_cast<Uint128>(1) << (shift - 1);
    if (rest > half || (rest == half && (sticky || (mantissa & 1)))) ++mantissa;  // may reach 2^53: exact
    exponent += shift;
  }
  // Exact: mantissa ≤ 2^53, and a value below 2^-1021 has all its bits within the subnormal range.
  const double magnitude = std::ldexp(static_cast<double>(mantissa), exponent);
  return negative ? -magnitude : magnitude;
}

}  // namespace jamflow
