// ExactSum against an independent exact reference (integers summed in Int128, converted by the compiler's
// correctly rounded int128 → double), against cases whose rounding is known, and for independence of order
// and of how the terms are split into partial sums.
#include "jamflow/exact_sum.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cfloat>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace jamflow {
namespace {

double exactSum(const std::vector<double>& xs) {
  ExactSum s;
  for (double x : xs) s.add(x);
  return s.value();
}

std::uint64_t bitsOf(double x) { return std::bit_cast<std::uint64_t>(x); }

TEST(ExactSum, KnownRoundings) {
  EXPECT_EQ(exactSum({}), 0.0);
  EXPECT_EQ(exactSum({1e100, 1.0, -1e100}), 1.0);
  EXPECT_EQ(exactSum({0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1}), 1.0);  // Python's math.fsum too
  const double two53 = 9007199254740992.0;
  EXPECT_EQ(exactSum({two53, 1.0}), two53);                      // a tie: to even
  EXPECT_EQ(exactSum({two53 + 2.0, 1.0}), two53 + 4.0);          // a tie: to even, upwards
  EXPECT_EQ(exactSum({two53, 1.0, 0x1p-60}), two53 + 2.0);       // just above the tie (the sticky bit)
  EXPECT_EQ(exactSum({two53, 1.0, -0x1p-60}), two53);            // just below
  EXPECT_EQ(exactSum({1.0, 0x1p-53, 0x1p-1074}), 1.0 + 0x1p-52); // sticky from the lowest word
  EXPECT_EQ(exactSum({DBL_MAX, DBL_MAX, -DBL_MAX}), DBL_MAX);    // no overflow on the way
  EXPECT_EQ(exactSum({DBL_MAX, DBL_MAX}), HUGE_VAL);
  EXPECT_EQ(exactSum({-DBL_MAX, -DBL_MAX}), -HUGE_VAL);
  const double tiny = std::numeric_limits<double>::denorm_min();
  EXPECT_EQ(exactSum({tiny, tiny, tiny}), 3 * tiny);
  EXPECT_EQ(exactSum({DBL_MIN, -tiny}), DBL_MIN - tiny);
  EXPECT_EQ(exactSum({0.3, -0.3}), 0.0);
  EXPECT_EQ(bitsOf(exactSum({-0.0, -0.0})), bitsOf(0.0));  // an exact zero is +0
  EXPECT_EQ(exactSum({-1.5, -2.25}), -3.75);
  EXPECT_EQ(exactSum({1.0, HUGE_VAL}), HUGE_VAL);
  EXPECT_TRUE(std::isnan(exactSum({HUGE_VAL, -HUGE_VAL})));
  EXPECT_TRUE(std::isnan(exactSum({1.0, std::nan("")})));
}

// Terms m 2^e with |m| < 2^62 and e in [e0, e0 + 40]: their exact sum is an integer number of 2^e0 that fits
// in Int128, so (double) of it (correctly rounded) times 2^e0 is the exact sum rounded once.
TEST(ExactSum, EqualsAnIndependentInt128Reference) {
  std::mt19937_64 rng(12345);
  for (int e0 : {-1074, -1060, -600, -60, 0, 40, 900}) {
    for (int trial = 0; trial < 40; ++trial) {
      const int terms = 1 + static_cast<int>(rng() % 2000);
      std::vector<double> xs;
      Int128 total = 0;
      for (int t = 0; t < terms; ++t) {
        const int shift = static_cast<int>(rng() % 41);
        // 53 significant bits at most, so that m 2^shift is a double exactly.
        const auto m = static_cast<std::int64_t>(rng() >> 11) * ((rng() & 1) ? 1 : -1);
        const double x = std::ldexp(static_cast<double>(m), e0 + shift);
        if (!std::isfinite(x)) continue;
        xs.push_back(x);
        total += static_cast<Int128>(m) << shift;
      }
      const double expected = std::ldexp(static_cast<double>(total), e0);
      ASSERT_EQ(bitsOf(exactSum(xs)), bitsOf(expected == 0.0 ? 0.0 : expected))
          << "e0 " << e0 << ", trial " << trial << ": " << exactSum(xs) << " vs " << expected;
    }
  }
}

TEST(ExactSum, IndependentOfOrderAndOfPartialSums) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-300, 300);
  std::vector<double> xs(5000);
  for (double& x : xs) x = std::ldexp(mantissa(rng), exponent(rng));
  // Cancellation far below the largest terms, where an ordered double sum loses everything.
  xs.push_back(1e300);
  xs.push_back(-1e300);
  const double reference = exactSum(xs);
  double naive_forward = 0.0, naive_backward = 0.0;
  for (double x : xs) naive_forward += x;
  for (auto it = xs.rbegin(); it != xs.rend(); ++it) naive_backward += *it;
  for (int trial = 0; trial < 20; ++trial) {
    std::shuffle(xs.begin(), xs.end(), rng);
    const std::size_t parts = 1 + rng() % 7;
    std::vector<ExactSum> partial(parts);
    for (double x : xs) partial[rng() % parts].add(x);
    ExactSum merged;
    for (const ExactSum& p : partial) merged += p;
    ASSERT_EQ(bitsOf(merged.value()), bitsOf(reference)) << "trial " << trial;
  }
  // The check above would be empty if ordered sums agreed anyway: here they do not.
  EXPECT_TRUE(naive_forward != reference || naive_backward != reference);
}

TEST(ExactSum, ManyTermsCarryCorrectly) {
  // 3e6 terms of 2^32 − 1 units at the same position: each word overflows 32 bits many times.
  ExactSum s;
  const double x = std::ldexp(4294967295.0, -1074);
  for (int t = 0; t < 3'000'000; ++t) s.add(x);
  EXPECT_EQ(s.value(), std::ldexp(4294967295.0 * 3e6, -1074));
  ExactSum neg;
  for (int t = 0; t < 3'000'000; ++t) neg.add(-1.0 / 3.0);
  s = ExactSum();
  s += neg;
  s.add(1e6);
  // 1e6 − 3e6 fl(1/3): fl(1/3) = 1/3 − 2^-54/3, so the sum is 3e6 2^-54 / 3 = 1e6 2^-54 exactly.
  EXPECT_EQ(s.value(), 1e6 * 0x1p-54);
}

}  // namespace
}  // namespace jamflow
