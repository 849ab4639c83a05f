// Power-law fits on synthetic data with known exponents, and the JSON reader used for summary.json.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "jamflow/errors.hpp"
#include "jamflow/study/fit.hpp"
#include "jamflow/study/json.hpp"

using namespace jamflow;
using namespace jamflow::study;

namespace {
std::vector<double> rates(double hi, double lo, int n) {
  std::vector<double> r;
  for (int i = 0; i < n; ++i) r.push_back(hi * std::pow(lo / hi, static_cast<double>(i) / (n - 1)));
  return r;
}
}  // namespace

TEST(PowerLawFit, ExactDataGiveExactExponentAndAmplitude) {
  const auto x = rates(1e-1, 1e-6, 6);
  std::vector<double> y, e;
  for (double r : x) {
    y.push_back(0.3 * std::pow(r, 0.64));
    e.push_back(0.01 * y.back());
  }
  const PowerLawFit f = fitPowerLaw(x, y, e);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.slope, 0.64, 1e-10);
  EXPECT_NEAR(f.amplitude, 0.3, 1e-9);
  EXPECT_TRUE(f.weighted);
  EXPECT_EQ(f.n_points, 6);
  EXPECT_NEAR(f.window_err, 0.0, 1e-10);
  EXPECT_DOUBLE_EQ(f.x_min, 1e-6);
  EXPECT_DOUBLE_EQ(f.x_max, 1e-1);
  EXPECT_GT(f.windows, 0);
}

TEST(PowerLawFit, NoisyDataRecoverExponentWithinError) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g(0.0, 1.0);
  int inside = 0;
  const int trials = 200;
  for (int t = 0; t < trials; ++t) {
    const auto x = rates(1e-1, 1e-5, 9);
    std::vector<double> y, e;
    for (double r : x) {
      const double truth = 2.0 * std::pow(r, -0.27);
      const double rel = 0.03;
      y.push_back(truth * (1.0 + rel * g(rng)));
      e.push_back(rel * truth);
    }
    const PowerLawFit f = fitPowerLaw(x, y, e);
    ASSERT_TRUE(f.ok);
    ASSERT_TRUE(std::isfinite(f.err));
    if (std::abs(f.slope + 0.27) < f.err) ++inside;
  }
  // The total error includes the window error, so coverage of ±1 err is at least the Gaussian 68%.
  EXPECT_GT(inside, trials * 0.6);
}

TEST(PowerLawFit, WindowErrorSeesCurvature) {
  // y = x^0.5 (1 + x/x0): the local slope drifts from 0.5 towards 1.5, so sub-windows disagree.
  const auto x = rates(1e-1, 1e-4, 7);
  std::vector<double> y, e;
  for (double r : x) {
    y.push_back(std::sqrt(r) * (1 + r / 1e-2));
    e.push_back(1e-3 * y.back());
  }
  const PowerLawFit f = fitPowerLaw(x, y, e);
  ASSERT_TRUE(f.ok);
  EXPECT_GT(f.window_err, 0.05);
  EXPECT_GE(f.err, f.window_err);
  EXPECT_GT(f.chi2_dof, 1.0);  // the straight line does not fit within the tiny errors
}

TEST(PowerLawFit, RangeAndExclusions) {
  const auto x = rates(1e-1, 1e-6, 6);
  std::vector<double> y, e;
  for (double r : x) {
    y.push_back(r <= 1.001e-3 ? std::pow(r, 1.0) : std::pow(r, 0.8) * std::pow(1e-3, 0.2));
    e.push_back(0.02 * y.back());
  }
  y[5] = -1.0;  // non-positive: excluded
  PowerLawOptions o;
  o.x_hi = 1e-3;
  o.min_points = 2;
  const PowerLawFit f = fitPowerLaw(x, y, e, o);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(f.slope, 1.0, 1e-9);
  EXPECT_EQ(f.n_points, 3);  // 1e-3, 1e-4, 1e-5
  EXPECT_EQ(f.excluded, 3);  // 1e-1, 1e-2 above the range; 1e-6 negative
  EXPECT_DOUBLE_EQ(f.x_max, 1e-3);
}

TEST(PowerLawFit, UnweightedWithoutErrorsAndTooFewPoints) {
  const std::vector<double> x = {1e-1, 1e-2, 1e-3};
  const std::vector<double> y = {1.0, 0.5, 0.24};
  const PowerLawFit f = fitPowerLaw(x, y, {NAN, NAN, NAN});
  ASSERT_TRUE(f.ok);
  EXPECT_FALSE(f.weighted);
  EXPECT_TRUE(std::isfinite(f.stat_err));
  EXPECT_NE(f.method.find("unweighted"), std::string::npos);
  const PowerLawFit one = fitPowerLaw({1e-2}, {1.0}, {0.1});
  EXPECT_FALSE(one.ok);
  EXPECT_TRUE(std::isnan(one.slope));
  EXPECT_NE(one.method.find("not available"), std::string::npos);
  const PowerLawFit two = fitPowerLaw({1e-1, 1e-2}, {1.0, 0.5}, {NAN, NAN});
  EXPECT_TRUE(two.ok);
  EXPECT_TRUE(std::isnan(two.err));  // no errors, no scatter: honest null
}

TEST(PowerLawFit, RatioPropagatesErrors) {
  const ValueError z = ratio({0.27, 0.03}, {0.23, 0.03});
  EXPECT_NEAR(z.value, 0.27 / 0.23, 1e-12);
  EXPECT_NEAR(z.err, z.value * std::sqrt(std::pow(0.03 / 0.27, 2) + std::pow(0.03 / 0.23, 2)), 1e-12);
  EXPECT_TRUE(std::isnan(ratio({1.0, 0.1}, {NAN, 0.1}).value));
}

TEST(Json, ParsesSummaryLikeDocuments) {
  const Json j = Json::parse(R"({"S": {"mean": 1.5e-3, "err": null}, "n": 4000, "name": "a\"b\u00e9",
                                 "list": [1, 2.5, -3e2], "ok": true, "x": NaN})",
                             "t.json");
  EXPECT_DOUBLE_EQ(j.meanAt("S"), 1.5e-3);
  EXPECT_TRUE(std::isnan(j.errAt("S")));
  EXPECT_DOUBLE_EQ(j.numberAt("n"), 4000);
  EXPECT_DOUBLE_EQ(j.meanAt("n"), 4000);  // bare numbers read as means
  EXPECT_TRUE(std::isnan(j.meanAt("absent")));
  EXPECT_EQ(j.find("name")->string(), "a\"b\xc3\xa9");
  ASSERT_EQ(j.find("list")->array().size(), 3u);
  EXPECT_DOUBLE_EQ(j.find("list")->array()[2].number(), -300.0);
  EXPECT_TRUE(std::isnan(j.numberAt("x")));
  EXPECT_THROW(Json::parse("{\"a\": 1", "bad.json"), jamflow::InputError);
  EXPECT_THROW(Json::parse("{\"a\": 1} x", "bad.json"), jamflow::InputError);
  EXPECT_EQ(jsonNumber(NAN), "null");
  EXPECT_EQ(jsonString("a\"\n"), "\"a\\\"\\n\"");
}
