// Force kernels: Newton's third law (Σ F = 0), fast path (NeighborList) == O(N²) reference, forces are
// −∇U of the total elastic energy (ζ = 0), and the contact measures match their definitions.
#include <gtest/gtest.h>

#include <omp.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "jamflow/forces.hpp"
#include "jamflow/neighbor_list.hpp"
#include "jamflow/system.hpp"
#include "test_util.hpp"

namespace jamflow {
namespace {

using test::randomParticles;
using test::velocities;

struct Scene {
  LeesEdwardsBox box;
  Particles p;
};

Scene denseRandom(std::size_t n, double phi, bool bi, double rate, double strain, std::uint64_t seed) {
  Scene s;
  s.box = LeesEdwardsBox(test::boxLengthFor(n, phi, bi), rate);
  s.box.setStrain(strain);
  s.p = randomParticles(n, s.box, seed, bi, 0.05);
  return s;
}

// Σ_i F_i vanishes up to rounding: |Σ F| ≤ 1e-12 Σ |F| (each pair's force enters twice with opposite sign).
TEST(Forces, PairForcesSumToZero) {
  for (bool bi : {false, true}) {
    Scene s = denseRandom(2000, 0.64, bi, 0.1, 0.43, bi ? 5 : 6);
    NeighborList nl(bi ? 1.4 : 1.0, 0.3);
    nl.buildWithoutSorting(s.p, s.box);
    const HookeDashpot law{1.0, 2.0, false};
    const ContactMeasures m = computeForces(s.p, velocities(s.p), nl, s.box, law, true);
    ASSERT_GT(m.contacts, 3000.0);
    std::vector<double> rx, ry, rz;
    referenceForces(s.p, velocities(s.p), s.box, law, rx, ry, rz);
    for (int path = 0; path < 2; ++path) {
      const std::vector<double>& fx = path ? rx : s.p.fx;
      const std::vector<double>& fy = path ? ry : s.p.fy;
      const std::vector<double>& fz = path ? rz : s.p.fz;
      double sx = 0, sy = 0, sz = 0, sabs = 0;
      for (std::size_t i = 0; i < s.p.size(); ++i) {
        sx += fx[i];
        sy += fy[i];
        sz += fz[i];
        sabs += std::abs(fx[i]) + std::abs(fy[i]) + std::abs(fz[i]);
      }
      EXPECT_LT(std::abs(sx), 1e-12 * sabs) << "bi=" << bi << " path=" << path;
      EXPECT_LT(std::abs(sy), 1e-12 * sabs);
      EXPECT_LT(std::abs(sz), 1e-12 * sabs);
    }
  }
}

void expectMeasuresEqual(const ContactMeasures& a, const ContactMeasures& b, double rel) {
  // Off-diagonal components are sums with cancellations: compare against the scale of the diagonal.
  const double scale_el = std::abs(b.elastic[0]) + std::abs(b.elastic[1]) + std::abs(b.elastic[2]);
  const double scale_da = std::abs(b.dashpot[0]) + std::abs(b.dashpot[1]) + std::abs(b.dashpot[2]);
  for (int c = 0; c < 6; ++c) {
    EXPECT_NEAR(a.elastic[c], b.elastic[c], rel * scale_el) << "elastic component " << c;
    EXPECT_NEAR(a.dashpot[c], b.dashpot[c], rel * scale_da) << "dashpot component " << c;
  }
  EXPECT_NEAR(a.elastic_energy, b.elastic_energy, rel * b.elastic_energy);
  EXPECT_NEAR(a.dissipation, b.dissipation, rel * std::abs(b.dissipation));
  EXPECT_EQ(a.contacts, b.contacts);
  EXPECT_NEAR(a.max_overlap, b.max_overlap, rel * b.max_overlap);  // FMA contraction may differ by an ulp
}

// Fast path over the neighbour list == reference O(N²) path, forces and measures, at strains that put the
// offset near 0, L/2 and L, with and without clipping, mono and bidisperse.
TEST(Forces, FastPathEqualsReference) {
  const double strains[] = {0.0, 1e-12, 0.2, 0.5 - 1e-13, 0.5, 0.5 + 1e-13, 1.0 - 1e-14, 1.7, -0.3};
  int k = 0;
  for (bool bi : {false, true}) {
    for (bool clip : {false, true}) {
      for (double strain : strains) {
        Scene s = denseRandom(1500, 0.6, bi, 0.05, strain, static_cast<std::uint64_t>(100 + k++));
        NeighborList nl(bi ? 1.4 : 1.0, 0.3);
        nl.buildWithoutSorting(s.p, s.box);
        const HookeDashpot law{1.0, 2.0, clip};
        const ContactMeasures fast = computeForces(s.p, velocities(s.p), nl, s.box, law, true);
        std::vector<double> rx, ry, rz;
        const ContactMeasures ref = referenceForces(s.p, velocities(s.p), s.box, law, rx, ry, rz);
        ASSERT_GT(ref.contacts, 1000.0);
        const double fscale = std::max({test::maxAbs(rx), test::maxAbs(ry), test::maxAbs(rz)});
        for (std::size_t i = 0; i < s.p.size(); ++i) {
          ASSERT_NEAR(s.p.fx[i], rx[i], 1e-12 * fscale) << "particle " << i << " strain " << strain;
          ASSERT_NEAR(s.p.fy[i], ry[i], 1e-12 * fscale);
          ASSERT_NEAR(s.p.fz[i], rz[i], 1e-12 * fscale);
        }
        expectMeasuresEqual(fast, ref, 1e-12);
        // Without measuring, the forces are the same bit for bit.
        std::vector<double> fx_measured = s.p.fx;
        const ContactMeasures none = computeForces(s.p, velocities(s.p), nl, s.box, law, false);
        EXPECT_EQ(none.contacts, 0.0);
        EXPECT_EQ(s.p.fx, fx_measured);
      }
    }
  }
}

// Contact measures against their definitions, recomputed here pair by pair (literal law):
//   elastic_αβ = Σ r_α k h n_β, dashpot_αβ = Σ r_α (−ζ v_n) n_β, U = Σ k h²/2, dissipation = Σ ζ v_n².
TEST(Forces, MeasuresMatchDefinitions) {
  Scene s = denseRandom(800, 0.6, true, 0.2, 0.61, 77);
  const HookeDashpot law{1.0, 2.0, false};
  std::vector<double> rx, ry, rz;
  const ContactMeasures ref = referenceForces(s.p, velocities(s.p), s.box, law, rx, ry, rz);
  ContactMeasures mine;
  for (std::size_t i = 0; i < s.p.size(); ++i)
    for (std::size_t j = i + 1; j < s.p.size(); ++j) {
      double dx = s.p.x[i] - s.p.x[j], dy = s.p.y[i] - s.p.y[j], dz = s.p.z[i] - s.p.z[j];
      double dvx = s.p.vx[i] - s.p.vx[j];
      s.box.minImage(dx, dy, dz, dvx);
      const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double h = s.p.radius[i] + s.p.radius[j] - r;
      if (h <= 0) continue;
      const double n[3] = {dx / r, dy / r, dz / r};
      const double rr[3] = {dx, dy, dz};
      const double vn = n[0] * dvx + n[1] * (s.p.vy[i] - s.p.vy[j]) + n[2] * (s.p.vz[i] - s.p.vz[j]);
      const int ab[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {0, 2}, {1, 2}};
      for (int c = 0; c < 6; ++c) {
        mine.elastic[c] += rr[ab[c][0]] * h * n[ab[c][1]];
        mine.dashpot[c] += rr[ab[c][0]] * (-2.0 * vn) * n[ab[c][1]];
      }
      mine.elastic_energy += 0.5 * h * h;
      mine.dissipation += 2.0 * vn * vn;
      mine.contacts += 1;
      mine.max_overlap = std::max(mine.max_overlap, h);
    }
  ASSERT_GT(mine.contacts, 500);
  const double scale_el = std::abs(mine.elastic[0]) + std::abs(mine.elastic[1]) + std::abs(mine.elastic[2]);
  const double scale_da = std::abs(mine.dashpot[0]) + std::abs(mine.dashpot[1]) + std::abs(mine.dashpot[2]);
  for (int c = 0; c < 6; ++c) {
    EXPECT_NEAR(ref.elastic[c], mine.elastic[c], 1e-12 * scale_el) << c;
    EXPECT_NEAR(ref.dashpot[c], mine.dashpot[c], 1e-12 * scale_da) << c;
  }
  EXPECT_NEAR(ref.elastic_energy, mine.elastic_energy, 1e-12 * mine.elastic_energy);
  EXPECT_NEAR(ref.dissipation, mine.dissipation, 1e-12 * mine.dissipation);
  EXPECT_EQ(ref.contacts, mine.contacts);
  EXPECT_NEAR(ref.max_overlap, mine.max_overlap, 1e-15);
  // Virial trace identity: Σ r·F_el = Σ k h r.
  double trace_identity = 0.0;
  for (std::size_t i = 0; i < s.p.size(); ++i)
    for (std::size_t j = i + 1; j < s.p.size(); ++j) {
      double dx = s.p.x[i] - s.p.x[j], dy = s.p.y[i] - s.p.y[j], dz = s.p.z[i] - s.p.z[j];
      s.box.minImage(dx, dy, dz);
      const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double h = s.p.radius[i] + s.p.radius[j] - r;
      if (h > 0) trace_identity += h * r;
    }
  EXPECT_NEAR(ref.elastic[0] + ref.elastic[1] + ref.elastic[2], trace_identity, 1e-12 * trace_identity);
}

// Elastic forces are −∇U: central differences of the total elastic energy (from the reference path) with respect
// to one coordinate of a particle vs the fast-path force with ζ = 0. U is piecewise quadratic in h; the difference
// error is ≲ ε² U'''/6 + ε_mach U/ε ≈ 1e-10 + 2e-9 for ε = 1e-5, U ~ 100; coordinates whose pairs are within
// 1e-4 of touching (where U has a kink) are skipped.
TEST(Forces, ElasticForceIsMinusGradientOfTotalEnergy) {
  Scene s = denseRandom(400, 0.5, true, 0.1, 0.47, 9);
  const HookeDashpot law{1.0, 0.0, false};
  NeighborList nl(1.4, 0.3);
  nl.buildWithoutSorting(s.p, s.box);
  computeForces(s.p, velocities(s.p), nl, s.box, law, false);
  std::vector<double> fx, fy, fz;
  auto energy = [&](Particles& q) { return referenceForces(q, velocities(q), s.box, law, fx, fy, fz).elastic_energy; };
  const double U0 = energy(s.p);
  ASSERT_GT(U0, 10.0);
  const double eps = 1e-5;
  int checked = 0, boundary_pairs_checked = 0;
  for (std::size_t i = 0; i < s.p.size(); i += 7) {
    double min_gap = 1e9;
    bool crosses = false;
    for (std::size_t j = 0; j < s.p.size(); ++j) {
      if (j == i) continue;
      double dx = s.p.x[i] - s.p.x[j], dy = s.p.y[i] - s.p.y[j], dz = s.p.z[i] - s.p.z[j];
      const int c = s.box.minImage(dx, dy, dz);
      const double h = s.p.radius[i] + s.p.radius[j] - std::sqrt(dx * dx + dy * dy + dz * dz);
      min_gap = std::min(min_gap, std::abs(h));
      if (c != 0 && h > 0) crosses = true;
    }
    if (min_gap < 1e-4) continue;
    const double force[3] = {s.p.fx[i], s.p.fy[i], s.p.fz[i]};
    for (int a = 0; a < 3; ++a) {
      Particles q = s.p;
      std::vector<double>* qc[3] = {&q.x, &q.y, &q.z};
      const double c0 = (*qc[a])[i];
      (*qc[a])[i] = c0 + eps;
      const double up = energy(q);
      (*qc[a])[i] = c0 - eps;
      const double down = energy(q);
      const double fd = -(up - down) / (2 * eps);
      EXPECT_NEAR(fd, force[a], 1e-8) << "particle " << i << " axis " << a;
    }
    ++checked;
    if (crosses) ++boundary_pairs_checked;
  }
  EXPECT_GT(checked, 30);
  EXPECT_GT(boundary_pairs_checked, 2) << "some checked particles must touch through the y boundary";
}

// The kernel sums each particle's force in list order and reduces measures over fixed blocks: results must be
// bit-identical for any thread count (the suite runs with OMP_NUM_THREADS=1; this test forces 1, 2 and 3).
// Monodisperse: the kernel's one-contact-distance path gives the same bits as the general R_i + R_j path.
TEST(Forces, UniformRadiusPathEqualsGeneralPath) {
  Scene s = denseRandom(3000, 0.64, false, 0.1, 0.37, 8);
  NeighborList nl(1.0, 0.3);
  nl.buildWithoutSorting(s.p, s.box);
  ASSERT_EQ(nl.uniformContactDistance(), 1.0);
  const HookeDashpot law{1.0, 2.0, false};
  const ContactMeasures uniform = computeForces(s.p, velocities(s.p), nl, s.box, law, true);
  const std::vector<double> fx = s.p.fx, fy = s.p.fy, fz = s.p.fz;
  Particles other = s.p;
  other.radius[0] = 0.51;  // not uniform: the list notes it, the particles used below are unchanged
  nl.noteRadii(other);
  ASSERT_EQ(nl.uniformContactDistance(), 0.0);
  const ContactMeasures general = computeForces(s.p, velocities(s.p), nl, s.box, law, true);
  ASSERT_GT(uniform.contacts, 2000.0);
  EXPECT_EQ(0, std::memcmp(fx.data(), s.p.fx.data(), fx.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(fy.data(), s.p.fy.data(), fy.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(fz.data(), s.p.fz.data(), fz.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(&uniform.elastic, &general.elastic, sizeof(uniform.elastic)));
  EXPECT_EQ(0, std::memcmp(&uniform.dashpot, &general.dashpot, sizeof(uniform.dashpot)));
  EXPECT_EQ(uniform.elastic_energy, general.elastic_energy);
  EXPECT_EQ(uniform.dissipation, general.dissipation);
  // Bidisperse particles are never treated as uniform.
  Scene b = denseRandom(1000, 0.64, true, 0.1, 0.0, 9);
  NeighborList nb(1.4, 0.3);
  nb.buildWithoutSorting(b.p, b.box);
  EXPECT_EQ(nb.uniformContactDistance(), 0.0);
}

TEST(Forces, BitIdenticalForAnyThreadCount) {
  Scene s = denseRandom(3500, 0.62, true, 0.05, 0.45, 31);  // 4 blocks of 1024
  NeighborList nl(1.4, 0.3);
  nl.buildWithoutSorting(s.p, s.box);
  const HookeDashpot law{1.0, 2.0, false};
  const int saved = omp_get_max_threads();
  std::vector<std::vector<double>> fx;
  std::vector<ContactMeasures> ms;
  std::vector<std::vector<double>> x_after;
  for (int threads : {1, 2, 3}) {
    omp_set_num_threads(threads);
    ms.push_back(computeForces(s.p, velocities(s.p), nl, s.box, law, true));
    fx.push_back(s.p.fx);
    // And a few integrator steps (drift, rebuilds, fused kick).
    Config cfg;
    cfg.n = 1500;
    cfg.phi = 0.62;
    cfg.rate = 0.1;
    System sys(cfg);
    Particles& p = sys.particles();
    std::mt19937_64 rng(5);
    for (std::size_t i = 0; i < p.size(); ++i) {
      p.x[i] = test::uniform01(rng) * sys.box().length();
      p.y[i] = test::uniform01(rng) * sys.box().length();
      p.z[i] = test::uniform01(rng) * sys.box().length();
    }
    sys.setUniformShearVelocities();
    sys.evaluateForces(false);
    for (int k = 0; k < 30; ++k) sys.step(k % 3 == 0);
    x_after.push_back(p.x);
    x_after.back().insert(x_after.back().end(), p.vx.begin(), p.vx.end());
    x_after.back().insert(x_after.back().end(), p.fy.begin(), p.fy.end());
  }
  omp_set_num_threads(saved);
  for (std::size_t t = 1; t < fx.size(); ++t) {
    EXPECT_EQ(0, std::memcmp(fx[t].data(), fx[0].data(), fx[0].size() * sizeof(double))) << "threads " << t + 1;
    EXPECT_EQ(0, std::memcmp(&ms[t].elastic, &ms[0].elastic, sizeof(ms[0].elastic)));
    EXPECT_EQ(0, std::memcmp(&ms[t].dashpot, &ms[0].dashpot, sizeof(ms[0].dashpot)));
    EXPECT_EQ(ms[t].dissipation, ms[0].dissipation);
    EXPECT_EQ(ms[t].elastic_energy, ms[0].elastic_energy);
    EXPECT_EQ(0, std::memcmp(x_after[t].data(), x_after[0].data(), x_after[0].size() * sizeof(double)))
        << "System::step with " << t + 1 << " threads";
  }
}

}  // namespace
}  // namespace jamflow
