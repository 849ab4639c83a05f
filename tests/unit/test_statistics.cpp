// blockAverage: error bars that can be trusted.
//   * Calibration against AR(1) series x_t = a x_{t−1} + σ e_t (stationary start x_0 ~ N(0, σ_x²),
//     σ_x² = σ²/(1 − a²)), whose standard error of the mean is known exactly:
//       Var(mean) = (σ_x²/n) [1 + 2 Σ_{k=1}^{n−1} (1 − k/n) a^k].
//     Over 400 independent realisations (fixed seeds) of n = 2^14 samples, for a = 0, 0.5, 0.9, 0.99
//     (integrated correlation time 1, 3, 19, 199 samples), the fraction with |mean − 0| ≤ err must be about
//     68 % (asserted in [0.55, 0.85], never below 0.5) and the median reported err within ±25 % of the exact one.
//     Normal deviates by Box–Muller from the top 53 bits of mt19937_64 (no std distribution, so the numbers are
//     the same on every platform).
//   * Too short to estimate an error (fewer than 2 values): err is NaN, never 0. Zero variance (constant series
//     of length ≥ 2): err is exactly 0 and the mean is exactly the constant.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "jamflow/statistics.hpp"
#include "test_util.hpp"

namespace jamflow {
namespace {

using test::uniform01;

// Standard normal deviates, Box–Muller (pairs).
class Normal {
 public:
  explicit Normal(std::uint64_t seed) : rng_(seed) {}
  double operator()() {
    if (have_) {
      have_ = false;
      return spare_;
    }
    const double u1 = 1.0 - uniform01(rng_);  // (0, 1]
    const double u2 = uniform01(rng_);
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double phi = 2.0 * 3.14159265358979323846 * u2;
    spare_ = r * std::sin(phi);
    have_ = true;
    return r * std::cos(phi);
  }

 private:
  std::mt19937_64 rng_;
  double spare_ = 0.0;
  bool have_ = false;
};

// Exact standard error of the mean of n stationary AR(1) samples (sum over lags).
double exactStdErr(double a, std::size_t n, double sigma) {
  const double var_x = sigma * sigma / (1.0 - a * a);
  const double dn = static_cast<double>(n);
  double sum = 0.0, ak = 1.0;
  for (std::size_t k = 1; k < n; ++k) {
    ak *= a;
    if (ak == 0.0) break;
    sum += (1.0 - static_cast<double>(k) / dn) * ak;
  }
  return std::sqrt(var_x / dn * (1.0 + 2.0 * sum));
}

TEST(BlockAverage, ExactAr1StdErrMatchesClosedForm) {
  // Σ_{k=1}^{n−1} (1 − k/n) a^k = a/(1 − a) − a (1 − a^n) / (n (1 − a)²).
  for (double a : {0.5, 0.9, 0.99}) {
    for (std::size_t n : {std::size_t{10}, std::size_t{1000}, std::size_t{16384}}) {
      const double dn = static_cast<double>(n);
      const double s = a / (1.0 - a) - a * (1.0 - std::pow(a, dn)) / (dn * (1.0 - a) * (1.0 - a));
      const double closed = std::sqrt(1.0 / (1.0 - a * a) / dn * (1.0 + 2.0 * s));
      EXPECT_NEAR(exactStdErr(a, n, 1.0), closed, 1e-10 * closed) << "a " << a << " n " << n;
    }
  }
  EXPECT_DOUBLE_EQ(exactStdErr(0.0, 400, 2.0), 0.1);  // white noise: σ/√n
}

struct Calibration {
  double coverage;      // fraction of realisations with |mean| <= err
  double median_ratio;  // median(err) / exact standard error
};

Calibration calibrate(double a, std::size_t n, int realisations, std::uint64_t seed) {
  const double sigma = 1.0;
  const double sigma_x = sigma / std::sqrt(1.0 - a * a);
  Normal normal(seed);
  std::vector<double> x(n);
  std::vector<double> errs;
  errs.reserve(static_cast<std::size_t>(realisations));
  int covered = 0;
  for (int r = 0; r < realisations; ++r) {
    x[0] = sigma_x * normal();
    for (std::size_t t = 1; t < n; ++t) x[t] = a * x[t - 1] + sigma * normal();
    const MeanError me = blockAverage(x);
    errs.push_back(me.err);
    if (std::abs(me.mean) <= me.err) ++covered;
  }
  std::sort(errs.begin(), errs.end());
  const std::size_t m = errs.size() / 2;
  const double median = errs.size() % 2 ? errs[m] : 0.5 * (errs[m - 1] + errs[m]);
  return {static_cast<double>(covered) / realisations, median / exactStdErr(a, n, sigma)};
}

void expectCalibrated(double a, std::uint64_t seed) {
  constexpr std::size_t kN = std::size_t{1} << 14;
  constexpr int kRealisations = 400;
  const Calibration c = calibrate(a, kN, kRealisations, seed);
  std::printf("[ stats    ] AR(1) a = %.2f, n = %zu, %d realisations: 1-sigma coverage %.3f, median err / exact %.3f\n",
              a, kN, kRealisations, c.coverage, c.median_ratio);
  EXPECT_GE(c.coverage, 0.5) << "a = " << a;
  EXPECT_GE(c.coverage, 0.55) << "a = " << a;
  EXPECT_LE(c.coverage, 0.85) << "a = " << a;
  EXPECT_GE(c.median_ratio, 0.75) << "a = " << a;
  EXPECT_LE(c.median_ratio, 1.25) << "a = " << a;
}

TEST(BlockAverage, Ar1CoverageWhiteNoise) { expectCalibrated(0.0, 0x5eed0000u); }
TEST(BlockAverage, Ar1CoverageA050) { expectCalibrated(0.5, 0x5eed0050u); }
TEST(BlockAverage, Ar1CoverageA090) { expectCalibrated(0.9, 0x5eed0090u); }
TEST(BlockAverage, Ar1CoverageA099) { expectCalibrated(0.99, 0x5eed0099u); }

TEST(BlockAverage, EmptySeriesHasNoMeanAndNoError) {
  const MeanError me = blockAverage({});
  EXPECT_TRUE(std::isnan(me.mean));
  EXPECT_TRUE(std::isnan(me.err));
}

TEST(BlockAverage, OneValueGivesNaNErrorNeverZero) {
  for (double v : {0.0, 1.0, -3.25, 1e300}) {
    const MeanError me = blockAverage({v});
    EXPECT_EQ(me.mean, v);
    EXPECT_TRUE(std::isnan(me.err)) << "value " << v << ": err " << me.err;
  }
}

TEST(BlockAverage, DefaultMeanErrorIsUnknown) {
  const MeanError me;
  EXPECT_TRUE(std::isnan(me.mean));
  EXPECT_TRUE(std::isnan(me.err));
}

TEST(BlockAverage, ConstantSeriesGivesExactlyZeroError) {
  for (double c : {0.0, 0.1, 1.0 / 3.0, -7.7, 50.123456789, 1e-300}) {
    for (std::size_t n : {2, 3, 7, 8, 9, 1000, 12345}) {
      const MeanError me = blockAverage(std::vector<double>(n, c));
      EXPECT_EQ(me.mean, c) << "c " << c << " n " << n;
      EXPECT_EQ(me.err, 0.0) << "c " << c << " n " << n;
    }
  }
}

TEST(BlockAverage, ShortSeriesGiveTheNaiveError) {
  // Fewer than 16 values: only level 0 has at least 8 blocks, so err = sqrt(Σ (x − mean)² / (n (n − 1))).
  std::mt19937_64 rng(7);
  for (std::size_t n = 2; n < 16; ++n) {
    std::vector<double> x(n);
    for (double& v : x) v = uniform01(rng);
    double mean = 0.0;
    for (double v : x) mean += v;
    mean /= static_cast<double>(n);
    double ss = 0.0;
    for (double v : x) ss += (v - mean) * (v - mean);
    const double naive = std::sqrt(ss / static_cast<double>(n) / static_cast<double>(n - 1));
    const MeanError me = blockAverage(x);
    EXPECT_DOUBLE_EQ(me.mean, mean) << "n " << n;
    EXPECT_DOUBLE_EQ(me.err, naive) << "n " << n;
    EXPECT_GT(me.err, 0.0) << "n " << n;
  }
  const MeanError two = blockAverage({1.0, 3.0});
  EXPECT_DOUBLE_EQ(two.mean, 2.0);
  EXPECT_DOUBLE_EQ(two.err, 1.0);
}

TEST(BlockAverage, NonzeroVarianceNeverGivesZeroError) {
  EXPECT_GT(blockAverage({1.0, 1.0, 1.0, 2.0}).err, 0.0);
  std::vector<double> x(100, 5.0);
  x[37] = std::nextafter(5.0, 6.0);
  EXPECT_GT(blockAverage(x).err, 0.0);
}

TEST(BlockAverage, NonFiniteValuesGiveNaNError) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(std::isnan(blockAverage({1.0, kNaN, 2.0}).err));
  EXPECT_TRUE(std::isnan(blockAverage(std::vector<double>(20, kNaN)).err));
  std::vector<double> x(20, 1.0);
  x[3] = kInf;
  EXPECT_TRUE(std::isnan(blockAverage(x).err));
  EXPECT_TRUE(std::isnan(blockAverage(std::vector<double>(20, kInf)).err));  // "constant", but not finite
  EXPECT_TRUE(std::isnan(blockAverage({-kInf, -kInf}).err));
}

}  // namespace
}  // namespace jamflow
