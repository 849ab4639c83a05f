// Ordering guard (order_parameters.hpp): Q6 of perfect FCC and HCP lattices against the textbook values, the
// cell list against an all-pairs std::sph_legendre evaluation under Lees–Edwards offsets, thread-count
// independence, a FIRE-made random packing at φ = 0.639 (amorphous: small Q6 and layering), perfect and random
// layers, and the time for N = 80000 (printed, not asserted: the machine may be shared).
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <complex>
#include <cstdio>
#include <ctime>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include "jamflow/analysis/order_parameters.hpp"
#include "jamflow/analysis/snapshot_analysis.hpp"
#include "jamflow/box.hpp"
#include "jamflow/config.hpp"
#include "jamflow/system.hpp"

using namespace jamflow;
using namespace jamflow::analysis;

namespace {

constexpr double kPi = 3.14159265358979323846;
// Steinhardt et al. 1983 (12 nearest neighbours), to 12 digits (sums of Y_6m over the 12 bond directions).
constexpr double kFccQ6 = 0.574524259714, kHcpQ6 = 0.484761685224;

double threadSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

struct Positions {
  std::vector<double> x, y, z;
  std::size_t size() const { return x.size(); }
};

Positions randomPositions(std::size_t n, double L, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  Positions p;
  for (std::size_t i = 0; i < n; ++i) {
    p.x.push_back(uniform01(rng) * L);
    p.y.push_back(uniform01(rng) * L);
    p.z.push_back(uniform01(rng) * L);
  }
  return p;
}

LeesEdwardsBox boxAt(double L, double strain) {
  LeesEdwardsBox b(L, 1e-2);
  b.setStrain(strain);
  return b;
}

// Wrap a coordinate into [0, L) for lattice sites that land on a face up to rounding.
double wrapped(double u, double L) {
  u -= L * std::floor(u / L + 1e-12);
  return std::clamp(u, 0.0, std::nextafter(L, 0.0));
}

// FCC, nearest-neighbour distance 1: cubic cell a = √2, `cells` cells per axis, box L = cells·a.
Positions fcc(int cells) {
  const double a = std::sqrt(2.0);
  const double basis[4][3] = {{0, 0, 0}, {0.5, 0.5, 0}, {0.5, 0, 0.5}, {0, 0.5, 0.5}};
  Positions p;
  for (int i = 0; i < cells; ++i)
    for (int j = 0; j < cells; ++j)
      for (int k = 0; k < cells; ++k)
        for (const auto& b : basis) {
          p.x.push_back((i + b[0]) * a);
          p.y.push_back((j + b[1]) * a);
          p.z.push_back((k + b[2]) * a);
        }
  return p;
}

// HCP (ABAB), nearest-neighbour distance 1, in a periodic cubic box of side 6√2. No cubic box is commensurate
// with HCP in its natural orientation (c/a = √(8/3) against a and a√3), but an oblique one is: in the hexagonal
// lattice coordinates (a1 = (1,0,0), a2 = (½,√3/2,0), c = (0,0,√(8/3))) the lattice vectors
//   A = −8 a1 + 4 a2 − 3 c,   D = 4 a1 − 8 a2 − 3 c,   B = −4 a1 − 4 a2 + 3 c
// are mutually orthogonal and all of length √72 = 6√2 (found by an integer search over the hexagonal metric;
// 72 is the smallest such |A|²). Rotating A, D, B onto x, y, z makes the box an exact period of the crystal:
// 864 sites = 432 hexagonal cells of volume √2 in L³ = 432√2, each site with its 12 neighbours at distance 1.
// The same box with offset 0 is a plain periodic cube, so nothing about the lattice is approximate and all
// bonds (no surface) enter Q6.
Positions hcp(double& L) {
  const double s3 = std::sqrt(3.0), c = std::sqrt(8.0 / 3.0);
  const std::array<double, 3> a1{1, 0, 0}, a2{0.5, s3 / 2, 0}, cv{0, 0, c};
  auto lat = [&](double n1, double n2, double n3) {
    return std::array<double, 3>{n1 * a1[0] + n2 * a2[0] + n3 * cv[0], n1 * a1[1] + n2 * a2[1] + n3 * cv[1],
                                 n1 * a1[2] + n2 * a2[2] + n3 * cv[2]};
  };
  L = 6.0 * std::sqrt(2.0);
  std::array<std::array<double, 3>, 3> e{lat(-8, 4, -3), lat(4, -8, -3), lat(-4, -4, 3)};  // → x, y, z
  for (auto& v : e)
    for (double& comp : v) comp /= L;
  const double det = e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1]) - e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0]) +
                     e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0]);
  if (det < 0)
    for (double& comp : e[1]) comp = -comp;  // −D is a lattice vector too; keep the frame right-handed
  Positions p;
  std::set<std::tuple<long long, long long, long long>> seen;
  for (int n1 = -20; n1 <= 20; ++n1)
    for (int n2 = -20; n2 <= 20; ++n2)
      for (int n3 = -8; n3 <= 8; ++n3)
        for (int site = 0; site < 2; ++site) {
          const double f = site ? 1.0 / 3.0 : 0.0;
          const auto r = lat(n1 + f, n2 + f, n3 + 0.5 * site);
          double u[3];
          for (int d = 0; d < 3; ++d) u[d] = wrapped(r[0] * e[d][0] + r[1] * e[d][1] + r[2] * e[d][2], L);
          std::tuple<long long, long long, long long> key;
          long long k[3];
          for (int d = 0; d < 3; ++d) k[d] = std::llround(u[d] * 1e6) % std::llround(L * 1e6);
          key = {k[0], k[1], k[2]};
          if (!seen.insert(key).second) continue;
          p.x.push_back(u[0]);
          p.y.push_back(u[1]);
          p.z.push_back(u[2]);
        }
  return p;
}

// Reference: every pair i < j through minImage, Y_6m from std::sph_legendre and the bond angles.
OrderParameters bruteForce(const Positions& p, const LeesEdwardsBox& box, const OrderOptions& opt = {}) {
  std::array<std::complex<double>, 7> q{};
  std::size_t bonds = 0;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i], dz = p.z[j] - p.z[i];
      box.minImage(dx, dy, dz);
      const double r2 = dx * dx + dy * dy + dz * dz;
      if (!(r2 < opt.q6_cutoff * opt.q6_cutoff) || r2 == 0.0) continue;
      const double theta = std::acos(std::clamp(dz / std::sqrt(r2), -1.0, 1.0)), phi = std::atan2(dy, dx);
      for (unsigned m = 0; m <= 6; ++m) q[m] += std::sph_legendre(6, m, theta) * std::polar(1.0, m * phi);
      ++bonds;
    }
  OrderParameters r;
  r.bonds = bonds;
  double s = std::norm(q[0]);
  for (int m = 1; m <= 6; ++m) s += 2.0 * std::norm(q[m]);
  r.q6 = std::sqrt(4.0 * kPi / 13.0 * s) / static_cast<double>(bonds);
  const double L = box.length();
  r.layering = -1.0;
  for (int n = 1; n <= static_cast<int>(L / opt.layer_spacing_min); ++n) {
    const double spacing = L / n;
    if (spacing < opt.layer_spacing_min || spacing > opt.layer_spacing_max) continue;
    std::complex<double> rho = 0.0;
    for (double yi : p.y) rho += std::polar(1.0, 2.0 * kPi * n * yi / L);
    const double v = std::abs(rho) / static_cast<double>(p.size());
    if (v > r.layering) {
      r.layering = v;
      r.layer_spacing = spacing;
    }
  }
  return r;
}

OrderParameters of(const Positions& p, const LeesEdwardsBox& box) { return orderParameters(p.x, p.y, p.z, box); }

// Sets the OpenMP thread count for a scope and restores it.
class Threads {
 public:
  explicit Threads(int n) : saved_(omp_get_max_threads()) { omp_set_num_threads(n); }
  ~Threads() { omp_set_num_threads(saved_); }
  Threads(const Threads&) = delete;
  Threads& operator=(const Threads&) = delete;

 private:
  int saved_;
};

}  // namespace

TEST(OrderParameters, FccLatticeGivesTextbookQ6) {
  const Positions p = fcc(6);
  const double L = 6.0 * std::sqrt(2.0);
  // Offset 0, and offsets of one and two cubic cells (a = L/6: x-periods of the lattice, so the sheared box is
  // still a period of the crystal and every site keeps its 12 neighbours).
  for (double strain : {0.0, 1.0 / 6.0, 2.0 / 6.0 + 5.0}) {
    const LeesEdwardsBox box = boxAt(L, strain);
    const OrderParameters r = of(p, box);
    std::printf("FCC N=%zu strain=%.4f: Q6 = %.7f, bonds = %zu\n", p.size(), strain, r.q6, r.bonds);
    EXPECT_EQ(r.bonds, 6 * p.size()) << "12 nearest neighbours per site";
    EXPECT_NEAR(r.q6, kFccQ6, 1e-3);
    EXPECT_NEAR(r.q6, kFccQ6, 1e-9) << "a perfect lattice gives the exact value";
  }
  // An offset that is not a period breaks the crystal across the y faces: the guard must see it.
  const OrderParameters broken = of(p, boxAt(L, 0.5 / 6.0));
  EXPECT_LT(broken.bonds, 6 * p.size());
  EXPECT_GT(std::abs(broken.q6 - kFccQ6), 1e-3);
}

TEST(OrderParameters, HcpLatticeGivesTextbookQ6) {
  double L = 0;
  const Positions p = hcp(L);
  ASSERT_EQ(p.size(), 864u) << "432 hexagonal cells of two sites in the commensurate cube";
  const OrderParameters r = of(p, boxAt(L, 0.0));
  std::printf("HCP N=%zu L=%.6f: Q6 = %.7f, bonds = %zu\n", p.size(), L, r.q6, r.bonds);
  EXPECT_EQ(r.bonds, 6 * p.size()) << "12 nearest neighbours per site at distance 1 (a commensurate box)";
  EXPECT_NEAR(r.q6, kHcpQ6, 1e-3);
  EXPECT_NEAR(r.q6, kHcpQ6, 1e-9);
  const OrderParameters ref = bruteForce(p, boxAt(L, 0.0));
  EXPECT_EQ(r.bonds, ref.bonds);
  EXPECT_NEAR(r.q6, ref.q6, 1e-12);
}

TEST(OrderParameters, CellListEqualsAllPairsUnderLeesEdwardsOffsets) {
  // L = 3.5: too small for the cell list (all-pairs path); 4: 3 cells per axis (the smallest stencil without
  // aliasing; every s-range is a whole row); 5.5: 4 cells; 11: 9 cells. Strains give folded tilts 0, 0.37,
  // −0.2 (0.8), 0.25 (12.25), −0.499 (0.501).
  for (double L : {3.5, 4.0, 5.5, 11.0}) {
    const auto n = static_cast<std::size_t>(1.15 * L * L * L);
    const Positions p = randomPositions(n, L, 17 + static_cast<std::uint64_t>(L));
    for (double strain : {0.0, 0.37, 0.8, 12.25, 0.501}) {
      const LeesEdwardsBox box = boxAt(L, strain);
      const OrderParameters r = of(p, box), ref = bruteForce(p, box);
      EXPECT_GT(ref.bonds, n) << "L=" << L;
      EXPECT_EQ(r.bonds, ref.bonds) << "L=" << L << " strain=" << strain;
      EXPECT_NEAR(r.q6, ref.q6, 1e-12) << "L=" << L << " strain=" << strain;
      EXPECT_NEAR(r.layering, ref.layering, 1e-12) << "L=" << L;
      EXPECT_EQ(r.layer_spacing, ref.layer_spacing) << "L=" << L;
    }
  }
}

TEST(OrderParameters, SameBitsForAnyThreadCount) {
  const double L = 16.0;
  const Positions p = randomPositions(4700, L, 5);
  const LeesEdwardsBox box = boxAt(L, 0.63);
  OrderParameters one, three;
  {
    const Threads t(1);
    one = of(p, box);
  }
  {
    const Threads t(3);
    three = of(p, box);
  }
  EXPECT_EQ(one.bonds, three.bonds);
  EXPECT_EQ(one.q6, three.q6);
  EXPECT_EQ(one.layering, three.layering);
}

// The amorphous floor of the layering is not 1/sqrt(N): each k_y is one Fourier mode of the density, with
// ⟨|ρ(k)|²⟩ = S(k)/N, and the scan [0.7, 1.2] covers the first peak of S(k) (k d ≈ 7, S ≈ 3 in a dense
// packing). Measured for FIRE packings at φ = 0.639: N = 4000, seeds 1–12: layering 0.023–0.056 (seed 6 above
// 0.05), Q6 0.011–0.024; N = 8000, seeds 1–16: layering 0.013–0.049, Q6 0.009–0.019. So layering < 0.05 holds
// here for this seed (2024: 0.0385), not for every amorphous packing of this size; Q6 < 0.1 has a wide margin.
// A FIRE-relaxed random packing at φ = 0.639. One thread: FIRE's many short parallel regions crawl when the
// cores are shared (10 s instead of 0.3 s with 2 threads beside a running campaign); the packing is the same
// for any thread count.
System firePacking(std::int64_t n, std::uint64_t seed) {
  Config cfg;
  cfg.n = n;
  cfg.phi = 0.639;
  cfg.validate();
  System sys(cfg);
  const Threads t(1);
  sys.initialiseRandom(seed, true);
  return sys;
}

TEST(OrderParameters, RandomDensePackingIsAmorphous) {
  const System sys = firePacking(4000, 2024);
  const double phi = 0.639;
  const Particles& part = sys.particles();
  const OrderParameters r = orderParameters(part.x, part.y, part.z, sys.box());
  std::printf("random packing N=%zu phi=%.3f L=%.4f: Q6 = %.5f, bonds = %zu (%.2f per particle), layering = %.5f at "
              "spacing %.4f\n",
              part.size(), phi, sys.box().length(), r.q6, r.bonds, 2.0 * static_cast<double>(r.bonds) / 4000.0,
              r.layering, r.layer_spacing);
  EXPECT_GT(r.bonds, 4000u * 3) << "a dense packing has more than 6 neighbours within 1.2 d";
  EXPECT_LT(r.q6, 0.1);
  EXPECT_LT(r.layering, 0.05);
}

TEST(OrderParameters, PerfectLayersAndRandomY) {
  const double L = 12.0;
  for (int layers : {12, 14, 10}) {  // spacings 1.0, 0.857, 1.2 (the upper end of the scan)
    Positions p = randomPositions(layers * 250, L, 3);
    for (std::size_t i = 0; i < p.size(); ++i) p.y[i] = (static_cast<double>(i % layers) + 0.5) * L / layers;
    const OrderParameters r = of(p, boxAt(L, 0.3));
    EXPECT_NEAR(r.layering, 1.0, 1e-12) << layers;
    EXPECT_NEAR(r.layer_spacing, L / layers, 1e-12) << layers;
  }
  // Uncorrelated y: |ρ(k)| √N is Rayleigh distributed (P(> 4) = e^−16 per wavevector).
  for (std::size_t n : {500u, 4000u, 20000u}) {
    const Positions p = randomPositions(n, L, 11 + n);
    const OrderParameters r = of(p, boxAt(L, 0.3));
    EXPECT_LT(r.layering, 4.0 / std::sqrt(static_cast<double>(n))) << n;
    EXPECT_GE(r.layer_spacing, 0.7);
    EXPECT_LE(r.layer_spacing, 1.2);
  }
}

TEST(OrderParameters, TimingAtN80000) {
  const double phi = 0.639;
  const std::size_t n = 80000;
  const double L = std::cbrt(static_cast<double>(n) * kPi / 6.0 / phi);
  const Positions p = randomPositions(n, L, 99);  // Poisson at the packing's density: the same pairs within 1.2
  const LeesEdwardsBox box = boxAt(L, 0.41);
  // Wall time and the calling thread's CPU time (the one OpenMP thread is the caller): on a shared machine the
  // second is the cost, the first what the run waits.
  double best_wall = 1e9, best_cpu = 1e9;
  OrderParameters r;
  {
    const Threads t(1);
    for (int rep = 0; rep < 5; ++rep) {
      const auto t0 = std::chrono::steady_clock::now();
      const double c0 = threadSeconds();
      r = of(p, box);
      best_cpu = std::min(best_cpu, threadSeconds() - c0);
      best_wall = std::min(best_wall, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
  }
  std::printf("N=%zu L=%.3f, one thread, best of 5: %.1f ms wall, %.1f ms CPU; bonds = %zu, Q6 = %.5f, layering = %.5f\n",
              n, L, 1e3 * best_wall, 1e3 * best_cpu, r.bonds, r.q6, r.layering);
  // Poisson: bonds ≈ ½ N ρ (4π/3) rc³ with ρ = 6φ/π.
  const double expected = 0.5 * static_cast<double>(n) * (6.0 * phi / kPi) * 4.0 / 3.0 * kPi * 1.2 * 1.2 * 1.2;
  EXPECT_NEAR(static_cast<double>(r.bonds), expected, 0.02 * expected);
  EXPECT_LT(r.q6, 0.05);
}

TEST(OrderingGuard, FlagsACrystalNotAPacking) {
  // The guard of a run (SnapshotAnalysis::ordered, summary.json "ordered"): an FCC crystal with random
  // velocities is ordered, a FIRE packing at φ = 0.639 is not; the summary says which.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 1e-3);
  auto velocities = [&](std::size_t n) {
    std::vector<double> v(n);
    for (double& x : v) x = g(rng);
    return v;
  };
  const Positions crystal = fcc(6);
  const double L = 6.0 * std::sqrt(2.0);
  jamflow::analysis::SnapshotAnalysis on_crystal(0.5);
  for (int s = 0; s < 2; ++s)
    on_crystal.add(crystal.x, crystal.y, crystal.z, velocities(crystal.size()), velocities(crystal.size()),
                   velocities(crystal.size()), boxAt(L, 0.0));
  EXPECT_TRUE(on_crystal.ordered());
  EXPECT_NE(on_crystal.summaryMembers().find("\"ordered\": true"), std::string::npos);

  const System sys = firePacking(2000, 99);
  const Particles& p = sys.particles();
  jamflow::analysis::SnapshotAnalysis on_packing(0.5);
  for (int s = 0; s < 2; ++s)
    on_packing.add(p.x, p.y, p.z, velocities(p.size()), velocities(p.size()), velocities(p.size()), sys.box());
  EXPECT_FALSE(on_packing.ordered());
  EXPECT_LT(on_packing.q6().mean, jamflow::analysis::kOrderedQ6 / 3);
  EXPECT_NE(on_packing.summaryMembers().find("\"ordered\": false"), std::string::npos);
}
