// H(r): fast method (exact cell list + FFT grid) against the O(N²) minimum-image brute force, analytic fields,
// Lees–Edwards re-imaging invariance, the ξ estimators, and the PNG encoder.
#include <gtest/gtest.h>
#include <zlib.h>

#include <cmath>
#include <random>
#include <vector>

#include "jamflow/analysis/heterogeneity.hpp"
#include "jamflow/analysis/pair_correlation.hpp"
#include "jamflow/analysis/picture.hpp"
#include "jamflow/box.hpp"

using namespace jamflow;
using namespace jamflow::analysis;

namespace {

constexpr double kPi = 3.14159265358979323846;

double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
double normal(std::mt19937_64& rng) {
  const double u1 = 1.0 - uniform01(rng), u2 = uniform01(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

struct Config3 {
  std::vector<double> x, y, z, w;
};

// Poisson positions in [0,L)³; weights: uncorrelated normal noise, plus amplitude·cos(2π y / L) if given.
Config3 randomConfig(std::size_t n, double L, std::uint64_t seed, double amplitude = 0.0, double noise = 1.0) {
  std::mt19937_64 rng(seed);
  Config3 c;
  for (std::size_t i = 0; i < n; ++i) {
    c.x.push_back(uniform01(rng) * L);
    c.y.push_back(uniform01(rng) * L);
    c.z.push_back(uniform01(rng) * L);
  }
  for (std::size_t i = 0; i < n; ++i) c.w.push_back(amplitude * std::cos(2 * kPi * c.y[i] / L) + noise * normal(rng));
  double mean = 0;
  for (double v : c.w) mean += v;
  mean /= static_cast<double>(n);
  for (double& v : c.w) v -= mean;
  return c;
}

LeesEdwardsBox boxAt(double L, double strain) {
  LeesEdwardsBox b(L, 1e-2);
  b.setStrain(strain);
  return b;
}

PairHistogram fast(const Config3& c, const LeesEdwardsBox& box, double r_exact) {
  HrOptions o;
  o.r_exact = r_exact;
  return pairHistogram(c.x, c.y, c.z, c.w, box, o);
}
PairHistogram brute(const Config3& c, const LeesEdwardsBox& box) {
  return pairHistogramBruteForce(c.x, c.y, c.z, c.w, box);
}

// Pair-weighted shells of `width` bins: (num, den) sums.
std::vector<std::pair<double, double>> shells(const PairHistogram& h, std::size_t width) {
  std::vector<std::pair<double, double>> s;
  for (std::size_t b = 0; b < h.bins(); ++b) {
    if (b % width == 0) s.push_back({0, 0});
    s.back().first += h.num[b];
    s.back().second += h.den[b];
  }
  return s;
}

}  // namespace

TEST(PairCorrelation, ExactPartEqualsBruteForceForAnyOffset) {
  const double L = 14.0;
  const Config3 c = randomConfig(3000, L, 1);
  for (double strain : {0.0, 0.3, 0.5, 0.7, 0.999, 12.25}) {
    const LeesEdwardsBox box = boxAt(L, strain);
    const PairHistogram a = fast(c, box, 3.0), b = brute(c, box);
    ASSERT_EQ(a.bins(), b.bins());
    ASSERT_EQ(a.exact_bins, 60u);  // 3.0 / 0.05: the cell-list path, not the all-pairs fallback
    ASSERT_GT(a.grid_size, 0u);
    EXPECT_NEAR(a.self_num, b.self_num, 1e-12 * b.self_num);
    for (std::size_t k = 0; k < a.exact_bins; ++k) {
      EXPECT_EQ(a.den[k], b.den[k]) << "bin " << k << " strain " << strain;
      EXPECT_NEAR(a.num[k], b.num[k], 1e-10 * (std::abs(b.num[k]) + 1e-10 * b.den[k] + 1e-300)) << "bin " << k;
    }
  }
}

TEST(PairCorrelation, SmallBoxFallsBackToExactAllPairs) {
  const double L = 9.0;
  const Config3 c = randomConfig(700, L, 2);
  const LeesEdwardsBox box = boxAt(L, 0.4);
  const PairHistogram a = fast(c, box, 5.0), b = brute(c, box);
  EXPECT_EQ(a.exact_bins, a.bins());
  EXPECT_EQ(a.grid_size, 0u);
  for (std::size_t k = 0; k < a.bins(); ++k) {
    EXPECT_EQ(a.den[k], b.den[k]);
    EXPECT_NEAR(a.num[k], b.num[k], 1e-10 * (std::abs(b.num[k]) + 1e-10));
  }
}

TEST(PairCorrelation, GridPartWithinStatedTolerance) {
  // The FFT part smears each pair over ±2h per axis: compared in shells of 0.5 (10 bins), pair counts agree to
  // 1% and H to 5e-3 H(0) (docs/analysis.md). Checked for uncorrelated and correlated weights.
  const double L = 15.0;
  for (double amplitude : {0.0, 1.0}) {
    const Config3 c = randomConfig(4000, L, 3, amplitude, amplitude > 0 ? 0.5 : 1.0);
    const LeesEdwardsBox box = boxAt(L, 0.37);
    const PairHistogram a = fast(c, box, 1.5), b = brute(c, box);
    ASSERT_EQ(a.exact_bins, 30u);
    const double h0 = b.self_num / static_cast<double>(c.x.size());
    const auto sa = shells(a, 10), sb = shells(b, 10);
    for (std::size_t s = 3; s < sa.size(); ++s) {  // shells beyond r_exact = 1.5
      EXPECT_NEAR(sa[s].second / sb[s].second, 1.0, 0.01) << "shell " << s;
      EXPECT_NEAR(sa[s].first / sa[s].second, sb[s].first / sb[s].second, 5e-3 * h0) << "shell " << s;
    }
  }
}

TEST(PairCorrelation, UncorrelatedFieldIsZeroBeyondContact) {
  // Independent weights: H(0) = ⟨δm²⟩, H(r > 0) = 0 within the noise ⟨δm²⟩/√pairs (plus the −⟨δm²⟩/(N−1)
  // of the mean subtraction).
  const double L = 16.0;
  const Config3 c = randomConfig(5000, L, 4);
  const PairHistogram h = fast(c, boxAt(L, 0.21), 3.0);
  const double h0 = h.self_num / static_cast<double>(c.x.size());
  EXPECT_NEAR(h0, 1.0, 0.05);
  for (const auto& [num, den] : shells(h, 10)) {
    ASSERT_GT(den, 0);
    EXPECT_LT(std::abs(num / den), 5.0 * h0 / std::sqrt(den) + 1e-3);
  }
}

TEST(PairCorrelation, KnownCorrelationOfPlaneWaveField) {
  // w = cos(k y) + noise on Poisson points: H(r) = ½ ⟨cos(k Δy)⟩_sphere = ½ sin(kr)/(kr), k = 2π/L.
  const double L = 18.0, k = 2 * kPi / L;
  const Config3 c = randomConfig(8000, L, 5, 1.0, 0.5);
  const PairHistogram h = fast(c, boxAt(L, 0.66), 3.0);
  const auto s = shells(h, 10);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double r0 = 0.5 * static_cast<double>(i), r1 = r0 + 0.5;
    // Shell average of ½ sinc(kr) weighted by r² (uniform pair density).
    double num = 0, den = 0;
    for (int q = 0; q < 50; ++q) {
      const double r = r0 + (q + 0.5) * (r1 - r0) / 50;
      num += r * r * 0.5 * std::sin(k * r) / (k * r);
      den += r * r;
    }
    if (s[i].second < 50) continue;
    EXPECT_NEAR(s[i].first / s[i].second, num / den, 0.03) << "shell " << i;
  }
}

TEST(PairCorrelation, InvariantUnderLeesEdwardsReimaging) {
  const double L = 16.0;
  Config3 c = randomConfig(4000, L, 6, 1.0, 0.5);
  const double strain = 0.43;
  const LeesEdwardsBox box = boxAt(L, strain);
  const PairHistogram ref = fast(c, box, 3.0);
  // (a) The same lattice after a full box period of strain (offset identical up to rounding).
  for (double extra : {1.0, 5.0}) {
    const PairHistogram h = fast(c, boxAt(L, strain + extra), 3.0);
    for (std::size_t b = 0; b < ref.bins(); ++b) {
      if (b < ref.exact_bins) {
        EXPECT_EQ(h.den[b], ref.den[b]);
      }
      EXPECT_NEAR(h.num[b], ref.num[b], 1e-9 * (std::abs(ref.num[b]) + 1e-6 * ref.den[b] + 1e-12));
    }
  }
  // (b) Every particle with y < L/4 moved to its image one box up: y + L, x + offset (not wrapped back).
  Config3 moved = c;
  for (std::size_t i = 0; i < moved.x.size(); ++i)
    if (moved.y[i] < 0.25 * L) {
      moved.y[i] += L;
      moved.x[i] += box.offset();
    }
  const PairHistogram hm = fast(moved, box, 3.0);
  for (std::size_t b = 0; b < ref.bins(); ++b) {
    if (b < ref.exact_bins) {
      EXPECT_EQ(hm.den[b], ref.den[b]);
    }
    EXPECT_NEAR(hm.num[b], ref.num[b], 1e-9 * (std::abs(ref.num[b]) + 1e-6 * ref.den[b] + 1e-12));
  }
  // (c) The whole configuration translated (Lees–Edwards wrap): exact part identical to rounding; the grid
  // part moves relative to the grid, so it only agrees within the grid tolerance.
  Config3 shifted = c;
  for (std::size_t i = 0; i < shifted.x.size(); ++i) {
    double x = shifted.x[i] + 3.3, y = shifted.y[i] + 7.7, z = shifted.z[i] + 1.1, vx = 0;
    std::int32_t ix = 0, iy = 0, iz = 0;
    box.wrap(x, y, z, vx, ix, iy, iz);
    shifted.x[i] = x;
    shifted.y[i] = y;
    shifted.z[i] = z;
  }
  const PairHistogram hs = fast(shifted, box, 3.0);
  const double h0 = ref.self_num / static_cast<double>(c.x.size());
  for (std::size_t b = 0; b < ref.exact_bins; ++b) {
    EXPECT_EQ(hs.den[b], ref.den[b]);
    EXPECT_NEAR(hs.num[b], ref.num[b], 1e-9 * (std::abs(ref.num[b]) + 1e-6 * ref.den[b] + 1e-12));
  }
  const auto sr = shells(ref, 10), ss = shells(hs, 10);
  for (std::size_t s = ref.exact_bins / 10; s < sr.size(); ++s)
    EXPECT_NEAR(ss[s].first / ss[s].second, sr[s].first / sr[s].second, 5e-3 * h0);
}

TEST(PairCorrelation, MobilityDefinition) {
  const std::vector<double> vx{1, 0, 0, 0}, vy{0, 2, 0, 0}, vz{0, 0, 0, 1};
  const std::vector<double> m = mobility(vx, vy, vz);  // ⟨v²⟩ = 6/4
  EXPECT_NEAR(m[0], std::exp(-1.0 / 1.5), 1e-15);
  EXPECT_NEAR(m[1], std::exp(-4.0 / 1.5), 1e-15);
  EXPECT_NEAR(m[2], 1.0, 1e-15);
  const std::vector<double> dm = mobilityFluctuation(m);
  double s = 0;
  for (double v : dm) s += v;
  EXPECT_NEAR(s, 0.0, 1e-15);
}

TEST(Heterogeneity, XiEstimatorsOnConstructedTables) {
  // H = A e^{−r/ξ}/r beyond contact (the OZ tail): the fit from r = 2 returns ξ; H = cos-like crossing at r0
  // gives xi_zero ≈ r0. N (row 0's pair count) is large, so the finite-N offset is negligible.
  HrTable t;
  t.r.push_back(0);
  t.H.push_back(1);
  t.pair_count.push_back(1e8);
  t.H_err.push_back(0);
  const double xi = 1.7;
  for (int b = 0; b < 300; ++b) {
    const double r = (b + 0.5) * 0.05;
    t.r.push_back(r);
    t.H.push_back(r < 0.9 ? NAN : 0.3 * std::exp(-r / xi) / r);
    t.pair_count.push_back(r < 0.9 ? 0 : 100 * r * r);
    t.H_err.push_back(0);
  }
  const XiEstimate e = xiFromH(t, 1.0);
  EXPECT_NEAR(e.xi, xi, 0.01 * xi);  // shells average e^{−r/ξ}/r over their width: a small bias
  // A pure exponential is not an OZ tail: the fit of ln(r H) sees a slower decay.
  HrTable ex = t;
  for (std::size_t k = 1; k < ex.size(); ++k)
    if (ex.pair_count[k] > 0) ex.H[k] = 0.3 * std::exp(-ex.r[k] / xi);
  EXPECT_GT(xiFromH(ex, 1.0).xi, 1.3 * xi);
  EXPECT_TRUE(std::isnan(e.xi_zero));
  for (std::size_t k = 1; k < t.size(); ++k)
    if (t.pair_count[k] > 0) t.H[k] = 0.3 * (5.0 - t.r[k]);
  const XiEstimate z = xiFromH(t, 1.0);
  EXPECT_NEAR(z.xi_zero, 5.0, 0.05);
}

TEST(Heterogeneity, AccumulatorAveragesSnapshotsWithErrors) {
  const double L = 12.0;
  HrAccumulator acc(0.05, 1.0);
  std::vector<PairHistogram> hs;
  for (int s = 0; s < 4; ++s) {
    const Config3 c = randomConfig(1500, L, 100 + s, 1.0, 0.5);
    hs.push_back(pairHistogramBruteForce(c.x, c.y, c.z, c.w, boxAt(L, 0.1 * s)));
    acc.add(hs.back());
  }
  const HrTable t = acc.table();
  ASSERT_EQ(t.size(), hs[0].bins() + 1);
  double self = 0, n = 0;
  for (const auto& h : hs) {
    self += h.self_num;
    n += static_cast<double>(h.particles);
  }
  EXPECT_NEAR(t.H[0], self / n, 1e-14);
  for (std::size_t b = 40; b < hs[0].bins(); b += 17) {
    double num = 0, den = 0;
    for (const auto& h : hs) {
      num += h.num[b];
      den += h.den[b];
    }
    EXPECT_NEAR(t.H[b + 1], num / den, 1e-12);
    EXPECT_NEAR(t.pair_count[b + 1], den / 4, 1e-9);
    EXPECT_TRUE(std::isfinite(t.H_err[b + 1]));
  }
  // Round trip through the state format.
  StateWriter w;
  acc.save(w);
  HrAccumulator back;
  StateReader r(w.out);
  back.load(r);
  EXPECT_TRUE(r.done());
  EXPECT_EQ(back.csv(), acc.csv());
}

// The accumulator's ξ on snapshots whose H(r) is a prescribed Ornstein–Zernike tail A_s e^{−r/ξ}/r plus the
// finite-N offset that δm's zero sum imposes, c0_s = −S_s/N with S_s = [Σ δm² + 2 Σ_pairs A_s e^{−r/ξ}/r]/N
// (the model fitCorrelationTail assumes; amplitudes differ by snapshot, so the jackknife has a spread): its
// value is the tail fit of the averaged table, and that fit finds ξ and c0. (The estimators' own tests on
// random fields with prescribed lengths are in test_xi_estimators.cpp.)
TEST(HrAccumulator, XiIsTheTailFitOfTheAveragedTable) {
  const double xi = 2.0, bin = 0.05, half_box = 10.0;
  const auto bins = static_cast<std::size_t>(half_box / bin);
  const std::size_t n = 4000;
  HrAccumulator acc(bin, 1.0);
  double offsets = 0;
  for (int s = 0; s < 8; ++s) {
    PairHistogram h;
    h.bin = bin;
    h.particles = n;
    h.exact_bins = bins;
    h.num.assign(bins, 0.0);
    h.den.assign(bins, 0.0);
    h.self_num = 0.2 * static_cast<double>(n);
    const double amplitude = 0.3 * (1.0 + 0.05 * (s % 3));
    double summed = h.self_num;  // N S_s
    for (std::size_t b = 0; b < bins; ++b) {
      const double r = (static_cast<double>(b) + 0.5) * bin;
      if (r < 0.9) continue;  // no pairs inside contact
      h.den[b] = 4.0 * M_PI * r * r * bin * 0.6 * static_cast<double>(n) / 2.0;
      summed += 2.0 * amplitude * std::exp(-r / xi) / r * h.den[b];
    }
    const double c0 = -(summed / static_cast<double>(n)) / static_cast<double>(n);
    offsets += c0 / 8.0;
    for (std::size_t b = 0; b < bins; ++b) {
      const double r = (static_cast<double>(b) + 0.5) * bin;
      if (h.den[b] > 0) h.num[b] = (amplitude * std::exp(-r / xi) / r + c0) * h.den[b];
    }
    acc.add(h);
  }
  const HrTable t = acc.table();
  const TailFit fit = fitCorrelationTail(t, 2.0, 2.0 * t.r.back());
  ASSERT_TRUE(fit.ok);
  const ValueError e = acc.xi();
  EXPECT_DOUBLE_EQ(e.mean, fit.xi);
  EXPECT_NEAR(e.mean, xi, 0.005 * xi);  // shells average e^{−r/ξ}/r over their width: a small bias (0.1 %)
  EXPECT_NEAR(fit.offset, offsets, 0.01 * std::abs(offsets));
  // Every snapshot has the same ξ: leaving blocks out changes only the amplitude, so the error is small.
  EXPECT_TRUE(std::isfinite(e.err));
  EXPECT_LT(e.err, 0.01 * xi);
  EXPECT_DOUBLE_EQ(acc.tail().amplitude.mean, fit.amplitude);
}

TEST(Picture, PngRoundTripsThroughZlib) {
  const int w = 5, h = 3;
  std::vector<std::uint8_t> rgb(w * h * 3);
  for (std::size_t i = 0; i < rgb.size(); ++i) rgb[i] = static_cast<std::uint8_t>(i * 7);
  const std::string png = encodePng(w, h, rgb);
  ASSERT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  // IHDR at 8; IDAT follows IHDR (8 + 4 + 4 + 13 + 4 = 33).
  ASSERT_EQ(png.substr(37, 4), "IDAT");
  const std::uint32_t len = (static_cast<std::uint8_t>(png[33]) << 24) | (static_cast<std::uint8_t>(png[34]) << 16) |
                            (static_cast<std::uint8_t>(png[35]) << 8) | static_cast<std::uint8_t>(png[36]);
  std::vector<std::uint8_t> raw((w * 3 + 1) * h);
  uLongf rawlen = raw.size();
  ASSERT_EQ(uncompress(raw.data(), &rawlen, reinterpret_cast<const Bytef*>(png.data() + 41), len), Z_OK);
  ASSERT_EQ(rawlen, raw.size());
  for (int r = 0; r < h; ++r) {
    EXPECT_EQ(raw[r * (w * 3 + 1)], 0);
    for (int k = 0; k < w * 3; ++k) EXPECT_EQ(raw[r * (w * 3 + 1) + 1 + k], rgb[r * w * 3 + k]);
  }
  EXPECT_EQ(png.substr(png.size() - 8, 4), "IEND");
}

TEST(Picture, SlabSelectsMidPlaneGrains) {
  const std::vector<double> x{1, 2, 3}, y{1, 2, 3}, z{5.0, 6.4, 3.4}, r{0.5, 0.5, 0.5}, m{0.1, 0.9, 0.2};
  const Slab s = extractSlab(x, y, z, r, m, 10.0, 1.5);
  ASSERT_EQ(s.x.size(), 2u);  // |z − 5| < 1.5 keeps z = 5.0 and 6.4, not 3.4
  EXPECT_EQ(s.m[1], 0.9);
  const std::string png = renderSlabPng(s);
  EXPECT_EQ(png.substr(1, 3), "PNG");
}
