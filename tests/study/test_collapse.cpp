// Collapse code on synthetic data with known scales and exponents.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "jamflow/study/collapse.hpp"
#include "jamflow/study/fit.hpp"
#include "jamflow/optimize.hpp"

using namespace jamflow;
using namespace jamflow::study;

TEST(Optimize, NelderMeadFindsRosenbrockMinimum) {
  auto f = [](const std::vector<double>& v) {
    return 100 * std::pow(v[1] - v[0] * v[0], 2) + std::pow(1 - v[0], 2);
  };
  const Minimum m = nelderMead(f, {-1.2, 1.0}, {0.5, 0.5}, 10000, 1e-16);
  EXPECT_NEAR(m.x[0], 1.0, 1e-3);
  EXPECT_NEAR(m.x[1], 1.0, 2e-3);
  const Minimum1D g = minimize1D([](double x) { return (x - 0.3) * (x - 0.3) + 1; }, -2, 5);
  EXPECT_NEAR(g.x, 0.3, 1e-5);
}

namespace {

// Multi-tau-like lag grid and a master curve with a negative lobe, as C_V has.
Curve vacfCurve(double tau, double noise, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  Curve c;
  for (double t = 0.02; t < 200 * tau; t *= 1.15) {
    const double s = t / tau;
    c.x.push_back(t);
    c.y.push_back(std::exp(-s) * std::cos(0.6 * s) + noise * g(rng));
  }
  return c;
}

}  // namespace

TEST(ScaleCollapse, RecoversRelaxationTimesAndBeta) {
  std::mt19937_64 rng(11);
  const std::vector<double> rates = {1e-1, 1e-2, 1e-3, 1e-4, 1e-5};
  std::vector<Curve> curves;
  std::vector<double> truth;
  for (double r : rates) {
    truth.push_back(1.7 * std::pow(r, -0.27));
    curves.push_back(vacfCurve(truth.back(), 0.002, rng));
  }
  const ScaleCollapse c = collapseByScale(curves);
  ASSERT_TRUE(c.ok) << c.method;
  EXPECT_LT(c.quality, 0.01);
  // Ratios to the first curve are what a collapse determines.
  for (std::size_t p = 1; p < rates.size(); ++p)
    EXPECT_NEAR(c.scale[p] / c.scale[0], truth[p] / truth[0], 0.01 * truth[p] / truth[0]) << p;
  // Anchor: geometric mean of scale / (1/e time) = 1.
  double g = 0;
  for (std::size_t p = 0; p < rates.size(); ++p) g += std::log(c.scale[p] / c.e_fold[p]);
  EXPECT_NEAR(g, 0.0, 1e-9);
  const PowerLawFit f = fitPowerLaw(rates, c.scale, c.scale_err);
  ASSERT_TRUE(f.ok);
  EXPECT_NEAR(-f.slope, 0.27, std::max(3 * f.err, 0.005));
}

TEST(ScaleCollapse, NormalisedCurvesWithDifferentAmplitudes) {
  // Curves A_p g(r/ξ_p) with different amplitudes (and an empty core, like H(r) inside contact): with
  // `normalise` each is divided by its maximum, which leaves g(r/ξ_p) up to the sampling of the maximum.
  std::vector<Curve> curves;
  const std::vector<double> xi = {1.0, 1.6, 2.5};
  for (std::size_t p = 0; p < xi.size(); ++p) {
    Curve c;
    for (double r = 0.01; r < 40; r *= 1.05) {
      c.x.push_back(r);
      const double s = r / xi[p];
      c.y.push_back(s < 0.3 ? 0.0 : (0.2 + 0.1 * static_cast<double>(p)) * std::exp(-(s - 0.3) * (s - 0.3)));
    }
    curves.push_back(c);
  }
  ScaleCollapseOptions o;
  o.normalise = true;
  const ScaleCollapse c = collapseByScale(curves, o);
  ASSERT_TRUE(c.ok);
  EXPECT_NEAR(c.scale[1] / c.scale[0], 1.6, 0.02);
  EXPECT_NEAR(c.scale[2] / c.scale[0], 2.5, 0.03);
  EXPECT_LT(c.quality, 0.01);
}

TEST(ScaleCollapse, DegenerateInputs) {
  EXPECT_FALSE(collapseByScale({}).ok);
  Curve flat;
  flat.x = {1, 2};
  flat.y = {0, 0};
  EXPECT_FALSE(collapseByScale({flat}).ok);
  std::mt19937_64 rng(1);
  const ScaleCollapse one = collapseByScale({vacfCurve(3.0, 0.0, rng)});
  ASSERT_TRUE(one.ok);
  EXPECT_NEAR(one.scale[0], one.e_fold[0], 1e-9);
}

namespace {

// S(γ̇, L) = L^{-a} f(γ̇ L^b), f(u) = sqrt(u^{2c} + 1): power law γ̇^c at large u, L^{-a} plateau at small u.
std::vector<FssPoint> fssData(double a, double b, double c, double rel, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<FssPoint> pts;
  for (double L : {7.43, 9.36, 11.8, 14.9})
    for (double r = 1e-1; r > 5e-7; r /= std::sqrt(10.0)) {
      const double u = r * std::pow(L, b);
      const double y = std::pow(L, -a) * std::sqrt(std::pow(u, 2 * c) + 1.0);
      pts.push_back({L, r, y * (1 + rel * g(rng)), rel * y});
    }
  return pts;
}

}  // namespace

TEST(FiniteSizeScaling, RecoversPaperLikeExponents) {
  std::mt19937_64 rng(3);
  const double aS = 2.5, aP = 2.0, b = 4.0;
  FssDataset S{"S", fssData(aS, b, aS / b, 0.01, rng)};
  FssDataset P{"P", fssData(aP, b, aP / b, 0.01, rng)};
  FssOptions o;
  o.bootstrap = 40;
  const FssResult r = fssCollapse({S, P}, o);
  ASSERT_TRUE(r.ok) << r.method;
  EXPECT_FALSE(r.ill_determined) << r.method;
  EXPECT_EQ(r.sizes, 4);
  EXPECT_LT(r.total_quality, 5.0);
  ASSERT_TRUE(std::isfinite(r.b_err));
  EXPECT_NEAR(r.b, b, std::max(4 * r.b_err, 0.05)) << r.method;
  EXPECT_NEAR(r.a[0], aS, std::max(4 * r.a_err[0], 0.05));
  EXPECT_NEAR(r.a[1], aP, std::max(4 * r.a_err[1], 0.05));
  EXPECT_GT(r.b_err, 0.0);
  EXPECT_LT(r.b_err, 0.5);
  // The quality is ~1 at the truth and much worse away from it.
  const double at = houdayerHartmann(S, aS, b, o);
  const double off = houdayerHartmann(S, aS + 0.5, b, o);
  EXPECT_LT(at, 5.0);  // ~1 up to the curvature the two-point brackets miss
  EXPECT_GT(off, 10 * at);
}

TEST(FiniteSizeScaling, NeedsTwoSizes) {
  std::mt19937_64 rng(5);
  std::vector<FssPoint> one;
  for (const auto& p : fssData(2.5, 4, 0.625, 0.01, rng))
    if (p.L == 7.43) one.push_back(p);
  const FssResult r = fssCollapse({{"S", one}}, {});
  EXPECT_FALSE(r.ok);
  EXPECT_TRUE(std::isnan(r.b));
  EXPECT_NE(r.method.find("2 system sizes"), std::string::npos);
}

TEST(FiniteSizeScaling, PurePowerLawIsFlaggedIllDetermined) {
  // Without a crossover every b with a = c b collapses the data: the method must say so.
  std::mt19937_64 rng(9);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<FssPoint> pts;
  for (double L : {9.36, 14.9})
    for (double r : {1e-1, 3e-2, 1e-2, 3e-3, 1e-3}) {
      const double y = 0.1 * std::pow(r, 0.64);
      pts.push_back({L, r, y * (1 + 0.01 * g(rng)), 0.01 * y});
    }
  FssOptions o;
  o.bootstrap = 20;
  const FssResult r = fssCollapse({{"S", pts}}, o);
  ASSERT_TRUE(r.ok);
  EXPECT_TRUE(r.ill_determined) << r.method << " b = " << r.b << " +- " << r.b_err;
  EXPECT_NE(r.method.find("ILL-DETERMINED"), std::string::npos);
}
