// The two heterogeneity lengths on fields with a known answer: a Gaussian random field with the 3D
// Ornstein–Zernike covariance C(r) ∝ e^{−r/ξ0}/r (spectrum 1/(1 + k²ξ0²), smoothed at the grain scale),
// sampled at the grain positions of real packings (exactly through the box's sheared reciprocal lattice, or
// through a fine grid in large boxes), turned into m_i by an affine map (both estimators are invariant under
// it), with and without an uncorrelated part.
//   - on Gaussian fields, real space (H(r) tail, heterogeneity.hpp) and k space (OZ fit of S_m(k),
//     structure_factor.hpp) recover ξ0 = 1 within max(10 %, 3 errors) (docs/analysis.md has the tables);
//   - on fixed-amplitude fields (no sample variance of the modes) real space within 10 % of ξ0 and k space
//     within 10 % of √(ξ0² + a²) for ξ0 = 1, 2, 4, each with and without an uncorrelated part, ordered 1 < 2 < 4;
//   - a plain OZ fit without the constant, on the same data, does not (why the constant is there);
//   - an uncorrelated field gives χ_m and ξ consistent with zero;
//   - the jackknife errors of both cover the spread of independent realisations in about 68 % of them.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <random>
#include <vector>

#include "jamflow/analysis/fft.hpp"
#include "jamflow/analysis/heterogeneity.hpp"
#include "jamflow/analysis/pair_correlation.hpp"
#include "jamflow/analysis/structure_factor.hpp"
#include "jamflow/config.hpp"
#include "jamflow/system.hpp"

using namespace jamflow;
using namespace jamflow::analysis;

namespace {

constexpr double kPi = 3.14159265358979323846;

struct Packing {
  std::vector<double> x, y, z;
  LeesEdwardsBox box;
};

// A sheared packing at φ = 0.639: FIRE-relaxed random start, then `steps` steps of shear at 1e-2.
Packing shearedPacking(std::int64_t n, int steps) {
  Config cfg;
  cfg.n = n;
  cfg.rate = 1e-2;
  cfg.validate();
  System sys(cfg);
  sys.initialiseRandom(11, true);
  for (int s = 0; s < steps; ++s) sys.step(false, true);
  const Particles& p = sys.particles();
  return {p.x, p.y, p.z, sys.box()};
}

double normal(std::mt19937_64& rng) { return std::normal_distribution<double>(0.0, 1.0)(rng); }

// Unit-variance Gaussian field with spectrum e^{−k²a²}/(1 + k²ξ0²), a = 0.3 ξ0, on the box's sheared reciprocal
// lattice (modes up to e^{−k²a²} = e^{−6.25}), evaluated exactly at the positions. Its covariance is the Yukawa
// e^{−r/ξ0}/r smoothed by a Gaussian (finite variance), whose decay length is exactly ξ0 for r ≫ a; an OZ fit of
// its spectrum expects sqrt(ξ0² + a²) = 1.044 ξ0.
// fixed: every mode with |a_k|² = P(k) exactly and a random phase (a "fixed-amplitude" field, Angulo & Pontzen,
// MNRAS 462, L1 (2016)): the same spectrum and two-point function in expectation as the Gaussian field, without
// the realisation-to-realisation scatter of the mode amplitudes that dominates the error of a length measured in
// a box of a few ξ0 (at ξ0 = 4 in L = 40 only ≈ 17 modes per snapshot have k < 1/ξ0). What remains is the
// estimators' own bias, the sampling at the grains and the uncorrelated part.
std::vector<double> ozField(const Packing& p, double xi0, std::mt19937_64& rng, bool fixed = false) {
  const double L = p.box.length(), dk = 2 * kPi / L, t = p.box.offset() / L;
  const double a = 0.3 * xi0, kcut = 2.5 / a;
  const int nmax = static_cast<int>(std::ceil(kcut / dk)) + 1;
  struct Mode {
    int n1, n2, n3;
    std::complex<double> a;
  };
  std::vector<Mode> modes;
  for (int n1 = 0; n1 <= nmax; ++n1)
    for (int n2 = -2 * nmax; n2 <= 2 * nmax; ++n2)
      for (int n3 = -nmax; n3 <= nmax; ++n3) {
        if (n1 == 0 && (n2 < 0 || (n2 == 0 && n3 <= 0))) continue;
        const double kx = dk * n1, ky = dk * (n2 - n1 * t), kz = dk * n3;
        const double k = std::sqrt(kx * kx + ky * ky + kz * kz);
        if (k > kcut) continue;
        const double P = std::exp(-k * k * a * a) / (1.0 + k * k * xi0 * xi0);
        const double s = std::sqrt(0.5 * P);
        if (fixed) {
          const double phase = 2 * kPi * std::uniform_real_distribution<double>(0.0, 1.0)(rng);
          modes.push_back({n1, n2, n3, std::polar(std::sqrt(P), phase)});
        } else {
          modes.push_back({n1, n2, n3, {s * normal(rng), s * normal(rng)}});
        }
      }
  // Modes are generated with n3 innermost, so those of one (n1, n2) form a contiguous row: the sum factors into
  // e1·e2·Σ_row a·e3, one complex multiply-add per mode.
  struct Row {
    int n1, n2, n3_lo;
    std::size_t begin, end;
  };
  std::vector<Row> rows;
  std::vector<double> are(modes.size()), aim(modes.size());
  int m2 = 0;
  for (std::size_t j = 0; j < modes.size(); ++j) {
    const Mode& m = modes[j];
    are[j] = m.a.real();
    aim[j] = m.a.imag();
    m2 = std::max(m2, std::abs(m.n2));
    if (rows.empty() || rows.back().n1 != m.n1 || rows.back().n2 != m.n2 ||
        m.n3 != rows.back().n3_lo + static_cast<int>(j - rows.back().begin))
      rows.push_back({m.n1, m.n2, m.n3, j, j});
    rows.back().end = j + 1;
  }
  const std::size_t n = p.x.size();
  std::vector<double> u(n);
#pragma omp parallel
  {
    std::vector<std::complex<double>> e1(nmax + 1), e2(2 * m2 + 1);
    std::vector<double> e3re(2 * nmax + 1), e3im(2 * nmax + 1);
    auto powers = [](std::complex<double>* out, int lo, int hi, double phase) {
      const std::complex<double> b(std::cos(phase), std::sin(phase));
      std::complex<double> q = 1.0;
      out[-lo] = q;
      for (int k = 1; k <= hi; ++k) out[-lo + k] = (q *= b);
      q = 1.0;
      for (int k = 1; k <= -lo; ++k) out[-lo - k] = (q *= std::conj(b));
    };
    std::vector<std::complex<double>> e3(2 * nmax + 1);
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < n; ++i) {
      powers(e1.data(), 0, nmax, 2 * kPi * (p.x[i] - t * p.y[i]) / L);
      powers(e2.data(), -m2, m2, 2 * kPi * p.y[i] / L);
      powers(e3.data(), -nmax, nmax, 2 * kPi * p.z[i] / L);
      for (std::size_t k = 0; k < e3.size(); ++k) {
        e3re[k] = e3[k].real();
        e3im[k] = e3[k].imag();
      }
      double s = 0;
      for (const Row& r : rows) {
        const double *ar = are.data() + r.begin, *ai = aim.data() + r.begin;
        const double *cr = e3re.data() + (r.n3_lo + nmax), *ci = e3im.data() + (r.n3_lo + nmax);
        const std::size_t len = r.end - r.begin;
        double sr = 0, si = 0;
#pragma omp simd reduction(+ : sr, si)
        for (std::size_t q = 0; q < len; ++q) {
          sr += ar[q] * cr[q] - ai[q] * ci[q];
          si += ar[q] * ci[q] + ai[q] * cr[q];
        }
        s += (e1[r.n1] * e2[r.n2 + m2] * std::complex<double>(sr, si)).real();
      }
      u[i] = 2 * s;
    }
  }
  double mean = 0, var = 0;
  for (double v : u) mean += v;
  mean /= static_cast<double>(n);
  for (double v : u) var += (v - mean) * (v - mean);
  var /= static_cast<double>(n);
  for (double& v : u) v = (v - mean) / std::sqrt(var);
  return u;
}

// The same field (spectrum e^{−k²a²}/(1 + k²ξ0²)) for large boxes, where the exact sum over modes is too slow:
// Gaussian amplitudes on an n³ grid in sheared coordinates (s = x − t y, y, z; grid mode m ↔ k = (2π/L)(m1,
// m2 − m1 t, m3)), one inverse FFT, trilinear interpolation at the grains. a = smoothing: the grid spacing L/n is
// kept below a/1.5, so interpolation changes the spectrum by < 3 % at the k of the fit.
// fixed: as ozField's; the grid is then filled Hermitian (g_{−m} = conj g_m), so that the inverse FFT is real and
// each mode keeps its amplitude (the Gaussian case takes the real part of independent complex modes instead).
std::vector<double> ozFieldOnGrid(const Packing& p, double xi0, double a, std::size_t n, std::mt19937_64& rng,
                                  bool fixed = false) {
  const double L = p.box.length(), dk = 2 * kPi / L, t = p.box.offset() / L;
  std::vector<std::complex<double>> g(n * n * n);
  const auto signedIndex = [n](std::size_t m) { return m < n / 2 ? static_cast<double>(m) : static_cast<double>(m) - static_cast<double>(n); };
  for (std::size_t k3 = 0; k3 < n; ++k3)
    for (std::size_t k2 = 0; k2 < n; ++k2)
      for (std::size_t k1 = 0; k1 < n; ++k1) {
        const double m1 = signedIndex(k1), m2 = signedIndex(k2), m3 = signedIndex(k3);
        const double kx = dk * m1, ky = dk * (m2 - m1 * t), kz = dk * m3, k2s = kx * kx + ky * ky + kz * kz;
        const double P = (k1 == 0 && k2 == 0 && k3 == 0) ? 0.0 : std::exp(-k2s * a * a) / (1.0 + k2s * xi0 * xi0);
        const double sd = std::sqrt(0.5 * P);
        if (!fixed) {
          g[(k3 * n + k2) * n + k1] = {sd * normal(rng), sd * normal(rng)};
          continue;
        }
        const std::size_t self = (k3 * n + k2) * n + k1;
        const std::size_t mirror = (((n - k3) % n) * n + (n - k2) % n) * n + (n - k1) % n;
        if (mirror < self) continue;  // filled with its partner
        const double phase = 2 * kPi * std::uniform_real_distribution<double>(0.0, 1.0)(rng);
        if (mirror == self) {
          g[self] = {std::sqrt(P) * (std::cos(phase) < 0 ? -1.0 : 1.0), 0.0};
        } else {
          g[self] = std::polar(std::sqrt(P), phase);
          g[mirror] = std::conj(g[self]);
        }
      }
  Fft3(n).inverse(g);
  const double h = L / static_cast<double>(n);
  std::vector<double> u(p.x.size());
  for (std::size_t i = 0; i < u.size(); ++i) {
    double sx = p.x[i] - t * p.y[i];
    sx -= L * std::floor(sx / L);
    const double c[3] = {sx / h, p.y[i] / h, p.z[i] / h};
    std::size_t lo[3];
    double fr[3];
    for (int d = 0; d < 3; ++d) {
      const double fl = std::floor(c[d]);
      lo[d] = static_cast<std::size_t>(fl) % n;
      fr[d] = c[d] - fl;
    }
    double v = 0;
    for (int corner = 0; corner < 8; ++corner) {
      double wgt = 1;
      std::size_t idx[3];
      for (int d = 0; d < 3; ++d) {
        const bool up = (corner >> d) & 1;
        wgt *= up ? fr[d] : 1 - fr[d];
        idx[d] = up ? (lo[d] + 1) % n : lo[d];
      }
      v += wgt * g[(idx[2] * n + idx[1]) * n + idx[0]].real();
    }
    u[i] = v;
  }
  double mean = 0, var = 0;
  for (double v : u) mean += v;
  mean /= static_cast<double>(u.size());
  for (double v : u) var += (v - mean) * (v - mean);
  var /= static_cast<double>(u.size());
  for (double& v : u) v = (v - mean) / std::sqrt(var);
  return u;
}

// m_i = 0.5 + 0.1 (√(1−f) u_i + √f η_i): a fraction f of the variance uncorrelated; returns δm.
std::vector<double> mobilityField(const std::vector<double>& u, double f, std::mt19937_64& rng) {
  std::vector<double> m(u.size());
  for (std::size_t i = 0; i < u.size(); ++i) m[i] = 0.5 + 0.1 * (std::sqrt(1 - f) * u[i] + std::sqrt(f) * normal(rng));
  return mobilityFluctuation(m);
}

struct Estimates {
  ValueError xi_h, amp;
  XiChi k;
  double plain_xi = NAN;  // OZ fit without the constant, for contrast
  double nopack_xi = NAN;  // OZ fit with the constant but without the k² background (printed only)
  double pack_xi = NAN;    // with b S(k) in place of d k² (printed only; docs/analysis.md)
};

struct Accumulators {
  HrAccumulator hr{0.05, 1.0};
  StructureFactorAccumulator sk;
  void add(const Packing& p, const std::vector<double>& dm) {
    hr.add(pairHistogram(p.x, p.y, p.z, dm, p.box));
    sk.add(fieldStructureFactor(p.x, p.y, p.z, dm, p.box));
  }
  Estimates result() const {
    const TailEstimate tail = hr.tail();
    Estimates e{tail.xi, tail.amplitude, sk.estimate()};
    // Plain OZ, S = χ/(1 + k²ξ²): 1/S is linear in k², fitted on the same shells as the full fit.
    std::vector<double> k, S, n, S_pack;
    sk.table(SIZE_MAX, k, S, n, &S_pack);
    const OzFit full = sk.fit();
    double sx = 0, sy = 0, sxx = 0, sxy = 0, m = 0;
    for (std::size_t j = 0; j < k.size(); ++j)
      if (n[j] > 0 && k[j] <= full.k_fit * (1 + 1e-12)) {
        const double X = k[j] * k[j], Y = 1.0 / S[j];
        sx += X;
        sy += Y;
        sxx += X * X;
        sxy += X * Y;
        m += 1;
      }
    const double slope = (m * sxy - sx * sy) / (m * sxx - sx * sx), icpt = (sy - slope * sx) / m;
    if (slope > 0 && icpt > 0) e.plain_xi = std::sqrt(slope / icpt);
    const OzFit nopack = fitOrnsteinZernike(k, S, n, 4.0);
    if (nopack.ok) e.nopack_xi = nopack.xi;
    const OzFit pack = fitOrnsteinZernike(k, S, n, 4.0, S_pack);
    if (pack.ok) e.pack_xi = pack.xi;
    return e;
  }
};

// Each snapshot a new field; the same correlated field enters every fraction f (each with its own noise).
std::vector<Estimates> estimate(const Packing& p, double xi0, const std::vector<double>& fractions, int snapshots,
                                std::uint64_t seed, std::size_t grid = 0, bool fixed = false) {
  std::mt19937_64 rng(seed);
  std::vector<Accumulators> acc(fractions.size());
  for (int s = 0; s < snapshots; ++s) {
    const bool need_field = std::any_of(fractions.begin(), fractions.end(), [](double f) { return f < 1; });
    std::vector<double> u(p.x.size(), 0.0);
    if (need_field) u = grid > 0 ? ozFieldOnGrid(p, xi0, 0.5, grid, rng, fixed) : ozField(p, xi0, rng, fixed);
    for (std::size_t q = 0; q < fractions.size(); ++q) acc[q].add(p, mobilityField(u, fractions[q], rng));
  }
  std::vector<Estimates> out;
  for (const auto& a : acc) out.push_back(a.result());
  return out;
}

const Packing& packing4000() {
  static const Packing p = shearedPacking(4000, 300);
  return p;
}

}  // namespace

TEST(XiEstimators, GaussianFieldsWithinTheirErrors) {
  // ξ0 = 1 in the sheared N = 4000 box (L = 13.7, offset ≠ 0: the sheared reciprocal lattice is exercised), on
  // Gaussian fields (the mode amplitudes scatter as in a real measurement): each estimate within 10 %, or within
  // 3 of its own errors where the sample variance of the box's few long modes exceeds 10 % (the bias alone is
  // tested at 10 % on fixed-amplitude fields, below, and the errors' coverage further down).
  const Packing& base = packing4000();
  ASSERT_GT(base.box.offset(), 0.1);
  const std::vector<double> fractions = {0.0, 0.6};
  const auto es = estimate(base, 1.0, fractions, 32, 101);
  for (std::size_t q = 0; q < fractions.size(); ++q) {
    const Estimates& e = es[q];
    std::printf("Gaussian field, xi0 = 1, uncorrelated %.0f%%: xi_H = %.3f +- %.3f, xi_k = %.3f +- %.3f, chi = %.4g, "
                "plain OZ xi = %.3f\n",
                100 * fractions[q], e.xi_h.mean, e.xi_h.err, e.k.xi, e.k.xi_err, e.k.chi, e.plain_xi);
    EXPECT_NEAR(e.xi_h.mean, 1.0, std::max(0.1, 3 * e.xi_h.err)) << "real space, case " << q;
    EXPECT_NEAR(e.k.xi, 1.0, std::max(0.1, 3 * e.k.xi_err)) << "k space, case " << q;
    EXPECT_GT(e.k.chi, 0.0);
  }
}

TEST(XiEstimators, RecoverPrescribedLengthsWithinTenPercent) {
  // The same three cases with fixed-amplitude fields (ozField): the sample variance of the modes is gone, so
  // the estimators' bias shows at the 10 % level with a few snapshots (the uncorrelated part still adds noise:
  // 128 snapshots at ξ0 = 1). Real space within 10 % of ξ0, k space within 10 % of the OZ length of the
  // smoothed spectrum, √(ξ0² + a²) = 1.04, 1.03, 1.01 ξ0, in all six cases.
  const Packing& base = packing4000();
  const Packing p32 = shearedPacking(32000, 20), p80 = shearedPacking(80000, 20);
  struct Case {
    const Packing* p;
    double xi0;
    int snapshots;
    std::size_t grid;
  };
  std::vector<std::vector<double>> seen_h(2), seen_k(2);
  for (const Case c : {Case{&base, 1.0, 128, 0}, Case{&p32, 2.0, 8, 128}, Case{&p80, 4.0, 4, 128}}) {
    // An OZ fit at small k sees the smoothed spectrum's √(ξ0² + a²) (1/P = 1 + k²(ξ0² + a²) + …); the real-space
    // tail decays with exactly ξ0 beyond a few a.
    const double a = c.grid > 0 ? 0.5 : 0.3 * c.xi0, xi_k0 = std::sqrt(c.xi0 * c.xi0 + a * a);
    const auto es = estimate(*c.p, c.xi0, {0.0, 0.6}, c.snapshots, 300 + static_cast<std::uint64_t>(c.xi0), c.grid, true);
    for (std::size_t q = 0; q < es.size(); ++q) {
      const Estimates& e = es[q];
      std::printf("fixed amplitudes, xi0 = %.0f, uncorrelated %d%%: xi_H = %.3f +- %.3f, xi_k = %.3f +- %.3f, "
                  "chi = %.4g, without the k^2 term %.3f, with b S(k) instead %.3f, plain OZ %.3f\n",
                  c.xi0, q == 0 ? 0 : 60, e.xi_h.mean, e.xi_h.err, e.k.xi, e.k.xi_err, e.k.chi, e.nopack_xi, e.pack_xi,
                  e.plain_xi);
      EXPECT_NEAR(e.xi_h.mean, c.xi0, 0.1 * c.xi0) << "real space, xi0 = " << c.xi0 << ", case " << q;
      EXPECT_NEAR(e.k.xi, xi_k0, 0.1 * xi_k0) << "k space, xi0 = " << c.xi0 << ", case " << q;
      EXPECT_GT(e.k.chi, 0.0);
      seen_h[q].push_back(e.xi_h.mean);
      seen_k[q].push_back(e.k.xi);
      // Without the constant an uncorrelated part drags the OZ length down where it is comparable to the
      // correlated signal in the window (ξ0 = 1; at ξ0 = 2 and 4, χ_m dwarfs it and the plain fit, 1/S linear
      // in k² on the same shells, swings with the window instead: printed only).
      if (q == 1 && c.xi0 == 1.0) {
        EXPECT_FALSE(e.plain_xi > 0.6 * c.xi0) << "a plain OZ fit should fail with an uncorrelated part";
      }
    }
  }
  for (std::size_t q = 0; q < 2; ++q) {  // both see the growth 1 → 2 → 4
    EXPECT_LT(seen_h[q][0], seen_h[q][1]);
    EXPECT_LT(seen_h[q][1], seen_h[q][2]);
    EXPECT_LT(seen_k[q][0], seen_k[q][1]);
    EXPECT_LT(seen_k[q][1], seen_k[q][2]);
  }
}

TEST(XiEstimators, UncorrelatedFieldGivesNothing) {
  const Estimates e = estimate(packing4000(), 1.0, {1.0}, 8, 7)[0];
  std::printf("uncorrelated: xi_H = %.3f +- %.3f (A = %.3g +- %.2g), xi_k = %.3f +- %.3f, chi = %.3g +- %.2g\n",
              e.xi_h.mean, e.xi_h.err, e.amp.mean, e.amp.err, e.k.xi, e.k.xi_err, e.k.chi, e.k.chi_err);
  EXPECT_LT(std::fabs(e.k.chi), 2.5 * e.k.chi_err);
  // With no correlated part the fit's error is huge (chi_err ≈ 28), so the line above tolerates |chi| up to ~70
  // here: a bias of the estimator at zero signal would pass it. The correlated fields at xi0 = 1 give chi = 0.13 (all correlated) and 0.054 (60 %
  // uncorrelated) in GaussianFieldsWithinTheirErrors: "nothing" must be far below those.
  EXPECT_LT(std::fabs(e.k.chi), 0.01) << "an uncorrelated field must give chi ~ 0 (correlated ones: 0.05-0.13)";
  // Either no positive tail at all (NaN) or a length and amplitude consistent with zero.
  if (std::isfinite(e.xi_h.mean)) {
    EXPECT_LT(e.amp.mean, 2.5 * e.amp.err);
  }
}

TEST(XiEstimators, JackknifeErrorsCoverTheSpread) {
  // 20 independent realisations of 5 snapshots each (ξ0 = 1, 60 % uncorrelated): the fraction whose
  // |ξ − ⟨ξ⟩| ≤ err, with ⟨ξ⟩ the mean over realisations, is about 68 %.
  const Packing& p = packing4000();
  constexpr int kReal = 20;
  std::vector<double> xh, eh, xk, ek;
  for (int r = 0; r < kReal; ++r) {
    const Estimates e = estimate(p, 1.0, {0.6}, 5, 1000 + static_cast<std::uint64_t>(r))[0];
    xh.push_back(e.xi_h.mean);
    eh.push_back(e.xi_h.err);
    xk.push_back(e.k.xi);
    ek.push_back(e.k.xi_err);
  }
  // Realisations without an estimate count as not covered.
  auto coverage = [](const std::vector<double>& v, const std::vector<double>& err) {
    double mean = 0, n = 0;
    for (double x : v)
      if (std::isfinite(x)) {
        mean += x;
        n += 1;
      }
    mean /= n;
    int in = 0;
    for (std::size_t i = 0; i < v.size(); ++i) in += std::isfinite(v[i]) && std::fabs(v[i] - mean) <= err[i];
    return static_cast<double>(in) / static_cast<double>(v.size());
  };
  const double ch = coverage(xh, eh), ck = coverage(xk, ek);
  std::printf("coverage over %d realisations: real space %.2f, k space %.2f\n", kReal, ch, ck);
  EXPECT_GE(ch, 0.5);
  EXPECT_LE(ch, 0.92);
  EXPECT_GE(ck, 0.5);
  EXPECT_LE(ck, 0.92);
}
