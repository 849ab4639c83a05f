// Multiple-tau correlator and dynamics estimators against brute force and analytic synthetic data.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "jamflow/analysis/dynamics.hpp"
#include "jamflow/analysis/multitau.hpp"

using namespace jamflow::analysis;

namespace {

double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
// Standard normal by Box–Muller on the platform-independent uniforms.
double normal(std::mt19937_64& rng) {
  const double u1 = 1.0 - uniform01(rng), u2 = uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * 3.14159265358979323846 * u2);
}

// K channels per group, 3 groups; AR(1) series with C(t) = exp(−t/τ) (t in samples); x[t][channel].
std::vector<std::vector<double>> ar1Series(std::size_t channels, std::size_t steps, double tau, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const double a = std::exp(-1.0 / tau), b = std::sqrt(1.0 - a * a);
  std::vector<std::vector<double>> x(steps, std::vector<double>(channels));
  for (std::size_t c = 0; c < channels; ++c) x[0][c] = normal(rng);
  for (std::size_t t = 1; t < steps; ++t)
    for (std::size_t c = 0; c < channels; ++c) x[t][c] = a * x[t - 1][c] + b * normal(rng);
  return x;
}

struct Sums {
  std::vector<double> sums, counts;
};

template <class T>
Sums feed(MultiTau<T>& mt, const std::vector<std::vector<double>>& x) {
  Sums r{std::vector<double>(mt.slots() * mt.groups(), 0.0), std::vector<double>(mt.slots(), 0.0)};
  std::vector<T> buf(mt.channels());
  for (const auto& row : x) {
    for (std::size_t c = 0; c < buf.size(); ++c) buf[c] = static_cast<T>(row[c]);
    mt.add(buf.data(), r.sums.data(), r.counts.data());
  }
  return r;
}

// Brute-force Σ over origins and channels of group g, and the number of origins, at lag `lag`.
std::pair<double, double> bruteProduct(const std::vector<std::vector<double>>& x, std::size_t lag, std::size_t g,
                                       std::size_t per_group) {
  double s = 0;
  for (std::size_t t = 0; t + lag < x.size(); ++t)
    for (std::size_t c = g * per_group; c < (g + 1) * per_group; ++c) s += x[t][c] * x[t + lag][c];
  return {s, static_cast<double>(x.size() - lag)};
}

}  // namespace

TEST(MultiTau, LevelZeroEqualsBruteForceAndCoarseLevelsTrackIt) {
  const std::size_t K = 8, steps = 1 << 14;
  const double tau = 40.0;  // samples
  const auto x = ar1Series(3 * K, steps, tau, 11);
  MultiTau<double> mt(3, K, 16, 12, CorrKernel::Product, Coarsen::Average);
  const Sums r = feed(mt, x);
  for (int l = 0; l < mt.levels(); ++l)
    for (int j = mt.firstLag(l); j < mt.p(); ++j) {
      const std::size_t slot = static_cast<std::size_t>(l) * mt.p() + j;
      const auto lag = static_cast<std::size_t>(MultiTau<double>::lag(l, j));
      // Beyond ~6τ the coarse levels average over blocks comparable to τ and C is noise; not compared.
      if (static_cast<double>(lag) > 6 * tau) continue;
      for (std::size_t g = 0; g < 3; ++g) {
        const auto [bs, bn] = bruteProduct(x, lag, g, K);
        const auto [b0, n0] = bruteProduct(x, 0, g, K);
        const double brute = bs / bn / (b0 / n0);
        const double multi = r.sums[slot * 3 + g] / r.counts[slot] / (r.sums[g] / r.counts[0]);
        if (l == 0) {
          // Same pairs as the brute force: equal up to summation order.
          EXPECT_NEAR(r.counts[slot], bn, 0.0);
          EXPECT_NEAR(multi, brute, 1e-12) << "lag " << lag;
        } else {
          // Block-averaged values: the smoothing bias is ≤ (2/p)²/12 · t²|C''|/C ~ 0.1% · (t/τ)² relative; both
          // use the same data, so the difference is that bias plus the change of origins (a few 1e-3).
          EXPECT_NEAR(multi, brute, 0.01) << "lag " << lag << " level " << l;
        }
      }
    }
}

TEST(MultiTau, RecoversKnownExponentialTau) {
  const std::size_t K = 64, steps = 1 << 15;
  const double tau = 50.0, dt = 0.02;
  const auto x = ar1Series(3 * K, steps, tau, 5);
  MultiTau<float> mt(3, K, 16, 14, CorrKernel::Product, Coarsen::Average);
  const Sums r = feed(mt, x);
  const CorrTable v = vacfTable(r.sums, r.counts, 16, 14, dt);
  // Against the exact C(t) = exp(−t/τ) (statistical error ~ sqrt(2τ/(K·3·steps)) ~ 0.01 near t = τ).
  for (std::size_t k = 0; k < v.size(); ++k) {
    if (v.t[k] <= 4 * tau * dt) {
      EXPECT_NEAR(v.value[k][0], std::exp(-v.t[k] / (tau * dt)), 0.02) << "t " << v.t[k];
    }
  }
  const CorrTable m;  // no MSD needed for τ
  const DynamicsEstimate e = estimateDynamics(v, m, static_cast<double>(steps) * dt);
  EXPECT_NEAR(e.tau, tau * dt, 0.03 * tau * dt);
  EXPECT_NEAR(e.tau_int, tau * dt, 0.05 * tau * dt);
}

TEST(MultiTau, BallisticMsdIsExactAtEveryLevel) {
  // δr(t) = v t per channel: MSD(lag) = v² lag² exactly with decimation.
  const std::size_t K = 5, steps = 5000;
  MultiTau<double> mt(3, K, 8, 12, CorrKernel::SquaredDifference, Coarsen::Decimate);
  std::vector<double> vel(3 * K), buf(3 * K);
  for (std::size_t c = 0; c < vel.size(); ++c) vel[c] = 0.01 * static_cast<double>(c + 1);
  std::vector<double> sums(mt.slots() * 3, 0.0), counts(mt.slots(), 0.0);
  for (std::size_t t = 0; t < steps; ++t) {
    for (std::size_t c = 0; c < buf.size(); ++c) buf[c] = vel[c] * static_cast<double>(t);
    mt.add(buf.data(), sums.data(), counts.data());
  }
  const CorrTable m = msdTable(sums, counts, 8, 12, 1.0, K);
  ASSERT_GT(m.size(), 30u);
  for (std::size_t g = 0; g < 3; ++g) {
    double v2 = 0;
    for (std::size_t c = g * K; c < (g + 1) * K; ++c) v2 += vel[c] * vel[c];
    v2 /= static_cast<double>(K);
    for (std::size_t k = 1; k < m.size(); ++k)
      EXPECT_NEAR(m.value[k][1 + g], v2 * m.t[k] * m.t[k], 1e-10 * v2 * m.t[k] * m.t[k]) << "t " << m.t[k];
  }
}

TEST(MultiTau, DiffusiveMsdGivesKnownD) {
  // Independent random walks with step variance σ² per component: MSD_α(lag) = σ² lag.
  const std::size_t K = 256, steps = 1 << 14;
  const double sigma = 0.1;
  std::mt19937_64 rng(3);
  MultiTau<double> mt(3, K, 8, 14, CorrKernel::SquaredDifference, Coarsen::Decimate);
  std::vector<double> pos(3 * K, 0.0), sums(mt.slots() * 3, 0.0), counts(mt.slots(), 0.0);
  for (std::size_t t = 0; t < steps; ++t) {
    mt.add(pos.data(), sums.data(), counts.data());
    for (double& p : pos) p += sigma * normal(rng);
  }
  const CorrTable m = msdTable(sums, counts, 8, 14, 1.0, K);
  for (std::size_t k = 1; k < m.size(); ++k) {
    if (m.t[k] > steps / 8) break;
    for (int g = 1; g <= 3; ++g) EXPECT_NEAR(m.value[k][g] / (sigma * sigma * m.t[k]), 1.0, 0.05) << "t " << m.t[k];
  }
}

TEST(Dynamics, EstimatorsOnAnalyticOrnsteinUhlenbeck) {
  // C_V = exp(−t/τ); per-component MSD of an OU velocity: 2 D (t − τ(1 − e^{−t/τ})), D = ⟨v_α²⟩ τ.
  const double tau = 3.0, D = 2e-4, dt = 0.02;
  CorrTable v, m;
  for (int l = 0; l < 20; ++l)
    for (int j = (l == 0 ? 0 : 8); j < 16; ++j) {
      const double t = static_cast<double>(std::int64_t{j} << l) * dt;
      const double c = std::exp(-t / tau), msd1 = 2 * D * (t - tau * (1 - c));
      v.t.push_back(t);
      v.value.push_back({c, c, c, c});
      m.t.push_back(t);
      m.value.push_back({3 * msd1, msd1, msd1, msd1});
    }
  const DynamicsEstimate e = estimateDynamics(v, m, 400 * tau);
  EXPECT_NEAR(e.tau, tau, 2e-3 * tau);  // linear interpolation of an exponential
  EXPECT_NEAR(e.tau_int, tau, 5e-3 * tau);  // trapezoid on the logarithmic lag grid
  // Window [5τ, 200τ]: slope of 2D(t − τ) + 2Dτe^{−t/τ} is 2D to within e^{-5}.
  EXPECT_NEAR(e.D_y, D, 1e-2 * D);
  EXPECT_NEAR(e.D_z, D, 1e-2 * D);
  EXPECT_NEAR(e.D, D, 1e-2 * D);
  const double lc = std::sqrt(3 * 2 * D * (tau - tau * (1 - std::exp(-1.0))));
  EXPECT_NEAR(e.l_c, lc, 2e-3 * lc);
}

TEST(Dynamics, JackknifeError) {
  // Leave-one-out means of n values: jackknife error = standard error of the mean.
  const std::vector<double> x{1, 2, 4, 8, 3};
  const double n = 5, mean = 18.0 / 5;
  std::vector<double> loo;
  double ss = 0;
  for (double v : x) {
    loo.push_back((18.0 - v) / (n - 1));
    ss += (v - mean) * (v - mean);
  }
  EXPECT_NEAR(jackknifeError(loo), std::sqrt(ss / (n - 1) / n), 1e-12);
  EXPECT_TRUE(std::isnan(jackknifeError({1.0})));
}
