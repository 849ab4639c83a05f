// HookeDashpot: f = k h − ζ v_n (literal or clipped), elastic energy k h²/2 with f_el = dU/dh, the same bits on
// the kernel's lanes as on double, and one pair evaluated through both force paths, including a pair that
// touches through the Lees–Edwards boundary.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "jamflow/contact.hpp"
#include "jamflow/forces.hpp"
#include "jamflow/neighbor_list.hpp"
#include "jamflow/simd.hpp"
#include "test_util.hpp"

namespace jamflow {
namespace {

TEST(HookeDashpot, ElasticForceIsDerivativeOfEnergy) {
  // U = k h²/2 is quadratic, so the central difference is exact up to rounding: |error| ≲ ε_mach U / ε.
  for (double k : {1.0, 0.37, 25.0}) {
    const HookeDashpot law{k, 2.0, false};
    for (double h : {1e-6, 1e-3, 0.01, 0.1, 0.35}) {
      const double eps = 1e-3 * h;
      const double fd = (law.elasticEnergy(h + eps) - law.elasticEnergy(h - eps)) / (2 * eps);
      EXPECT_NEAR(fd, law.normalForce(h, 0.0), 1e-10 * k * h) << "k=" << k << " h=" << h;
      EXPECT_DOUBLE_EQ(law.normalForce(h, 0.0), k * h);
      EXPECT_DOUBLE_EQ(law.elasticEnergy(h), 0.5 * k * h * h);
    }
  }
}

TEST(HookeDashpot, LiteralLawMayBeAttractiveClippedLawNot) {
  const HookeDashpot literal{1.0, 2.0, false};
  const HookeDashpot clipped{1.0, 2.0, true};
  // Approaching (v_n < 0): repulsive dashpot adds to the spring.
  EXPECT_DOUBLE_EQ(literal.normalForce(0.01, -0.1), 0.01 + 0.2);
  EXPECT_DOUBLE_EQ(literal.dashpotPart(literal.normalForce(0.01, -0.1), 0.01), 0.2);
  // Opening fast (v_n > k h / ζ): literal force is attractive.
  EXPECT_DOUBLE_EQ(literal.normalForce(0.01, 0.1), 0.01 - 0.2);
  EXPECT_LT(literal.normalForce(0.01, 0.1), 0.0);
  EXPECT_DOUBLE_EQ(literal.dashpotPart(literal.normalForce(0.01, 0.1), 0.01), -0.2);
  EXPECT_EQ(clipped.normalForce(0.01, 0.1), 0.0);
  EXPECT_DOUBLE_EQ(clipped.dashpotPart(clipped.normalForce(0.01, 0.1), 0.01), -0.01);  // only the part that cancels the spring
  // Opening slowly: both equal.
  EXPECT_DOUBLE_EQ(clipped.normalForce(0.01, 0.001), 0.01 - 0.002);
  EXPECT_DOUBLE_EQ(literal.normalForce(0.01, 0.001), clipped.normalForce(0.01, 0.001));
}

// The law is one text for double and for the kernel's lanes: on simd::Lane<simd::Lanes> it gives, lane by
// lane, the bits it gives on double (also where clipping acts and for NaN input), for every method.
// exact: the same bits (Hooke: measured so, and thermo.csv is byte-identical to the inline kernel's);
// otherwise within a few ulp.
template <class Law>
void expectLanesGiveTheBitsOfDouble(const Law& law, bool exact) {
  using S = simd::Lanes;
  using L = simd::Lane<S>;
  constexpr unsigned W = S::W;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int rep = 0; rep < 200; ++rep) {
    alignas(64) double h[W], vn[W], reff[W];
    for (unsigned l = 0; l < W; ++l) {
      h[l] = 0.05 * std::fabs(u(rng));
      vn[l] = 0.1 * u(rng);
      reff[l] = 0.25 + 0.05 * std::fabs(u(rng));
    }
    if (rep == 0) vn[0] = std::numeric_limits<double>::quiet_NaN();
    const L hl = S::loadu(h), vl = S::loadu(vn), rl = S::loadu(reff);
    const L f = law.normalForce(hl, vl, rl);
    alignas(64) double out[4][W];
    S::storeu(out[0], f.v);
    S::storeu(out[1], law.elasticForce(hl, rl).v);
    S::storeu(out[2], law.dashpotPart(f, hl, rl).v);
    S::storeu(out[3], law.elasticEnergy(hl, rl).v);
    for (unsigned l = 0; l < W; ++l) {
      const double fd = law.normalForce(h[l], vn[l], reff[l]);
      const double want[4] = {fd, law.elasticForce(h[l], reff[l]), law.dashpotPart(fd, h[l], reff[l]),
                              law.elasticEnergy(h[l], reff[l])};
      for (int m = 0; m < 4; ++m) {
        if (std::isnan(want[m])) {
          EXPECT_TRUE(std::isnan(out[m][l])) << "method " << m;
        } else if (exact) {
          EXPECT_EQ(out[m][l], want[m]) << "method " << m << " lane " << l << " clip " << law.clip_attractive;
        } else {
          // The compiler may fuse a multiply and a subtraction (FMA) in one instantiation and not in the
          // other: a few ulp of the operands (the dashpot part is a difference of two near-equal terms).
          const double scale = std::max({std::fabs(want[m]), std::fabs(want[0]), std::fabs(want[1])});
          EXPECT_LE(std::fabs(out[m][l] - want[m]), 4 * std::numeric_limits<double>::epsilon() * scale)
              << "method " << m << " lane " << l << " clip " << law.clip_attractive;
        }
      }
    }
  }
}

TEST(ContactLaws, LanesGiveTheBitsOfDouble) {
  for (const HookeDashpot law : {HookeDashpot{1.0, 2.0, false}, HookeDashpot{0.7, 1.3, true}})
    expectLanesGiveTheBitsOfDouble(law, true);
  for (const HertzDashpot law : {HertzDashpot{1.0, 2.0, false}, HertzDashpot{0.7, 1.3, true}})
    expectLanesGiveTheBitsOfDouble(law, false);
}

// Hertz: the elastic part is dU/dh, and the law is the Hookean one times √(h R_eff).
TEST(HertzDashpot, ElasticForceIsDerivativeOfEnergyAndHookeTimesRootHR) {
  const HertzDashpot hertz{1.3, 2.0, false};
  const HookeDashpot hooke{1.3, 2.0, false};
  for (double r : {0.25, 0.29}) {
    for (double h : {1e-4, 1e-3, 0.01, 0.1}) {
      const double eps = 1e-4 * h;
      const double fd = (hertz.elasticEnergy(h + eps, r) - hertz.elasticEnergy(h - eps, r)) / (2 * eps);
      EXPECT_NEAR(fd, hertz.elasticForce(h, r), 1e-8 * hertz.elasticForce(h, r)) << "h=" << h;
      for (double vn : {-0.1, 0.0, 0.05}) {
        EXPECT_NEAR(hertz.normalForce(h, vn, r), std::sqrt(h * r) * hooke.normalForce(h, vn), 1e-15) << h << " " << vn;
      }
    }
  }
}

// One touching pair, evaluated by the reference and the fast path, against a hand computation.
struct PairCase {
  double xi, yi, zi, xj, yj, zj;
};

void checkPair(const PairCase& c, double strain, double rate, bool through_boundary) {
  const double L = 10.0;
  LeesEdwardsBox box(L, rate);
  box.setStrain(strain);
  Particles p;
  p.resize(2);
  p.x = {c.xi, c.xj};
  p.y = {c.yi, c.yj};
  p.z = {c.zi, c.zj};
  p.radius = {0.5, 0.7};
  // Both particles move with the streaming profile plus a small fluctuation.
  p.vx = {box.streamingVelocityX(c.yi) + 0.01, box.streamingVelocityX(c.yj) - 0.02};
  p.vy = {0.03, -0.01};
  p.vz = {-0.02, 0.005};
  const HookeDashpot law{1.0, 2.0, false};

  // Hand computation: the image of j nearest to i; relative velocity of that image is the affine γ̇ dy e_x
  // plus the fluctuation difference.
  double dx = c.xi - c.xj, dy = c.yi - c.yj, dz = c.zi - c.zj;
  double jump_x = 0.0, dvx_corr = 0.0;
  if (dy > L / 2) {
    dy -= L;
    jump_x = -box.offset();
    dvx_corr = -rate * L;
  } else if (dy < -L / 2) {
    dy += L;
    jump_x = box.offset();
    dvx_corr = rate * L;
  }
  ASSERT_EQ(through_boundary, dvx_corr != 0.0);
  dx += jump_x;
  dx -= L * std::round(dx / L);
  dz -= L * std::round(dz / L);
  const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
  const double h = 1.2 - r;
  ASSERT_GT(h, 0.0);
  const double nx = dx / r, ny = dy / r, nz = dz / r;
  const double dvx = p.vx[0] - p.vx[1] + dvx_corr;
  EXPECT_NEAR(dvx, rate * dy + 0.03, 1e-14);
  const double vn = nx * dvx + ny * (p.vy[0] - p.vy[1]) + nz * (p.vz[0] - p.vz[1]);
  const double f = h - 2.0 * vn;

  std::vector<double> fx, fy, fz;
  const ContactMeasures ref = referenceForces(p, test::velocities(p), box, law, fx, fy, fz);
  NeighborList nl(1.4, 0.3);
  nl.buildWithoutSorting(p, box);
  ASSERT_EQ(nl.count(0), 1u);
  ASSERT_EQ(nl.count(1), 1u);
  const ContactMeasures fast = computeForces(p, test::velocities(p), nl, box, law, true);
  const double tol = 1e-14;
  EXPECT_NEAR(fx[0], f * nx, tol);
  EXPECT_NEAR(fy[0], f * ny, tol);
  EXPECT_NEAR(fz[0], f * nz, tol);
  EXPECT_NEAR(fx[1], -f * nx, tol);
  EXPECT_NEAR(p.fx[0], f * nx, tol);
  EXPECT_NEAR(p.fy[0], f * ny, tol);
  EXPECT_NEAR(p.fz[0], f * nz, tol);
  EXPECT_NEAR(p.fx[1], -f * nx, tol);
  EXPECT_NEAR(p.fy[1], -f * ny, tol);
  EXPECT_NEAR(p.fz[1], -f * nz, tol);
  for (const ContactMeasures* m : {&ref, &fast}) {
    EXPECT_DOUBLE_EQ(m->contacts, 1.0);
    EXPECT_NEAR(m->max_overlap, h, tol);
    EXPECT_NEAR(m->elastic_energy, 0.5 * h * h, tol);
    EXPECT_NEAR(m->dissipation, 2.0 * vn * vn, tol);
    // xy component of Σ r_α F_β, split into spring and dashpot parts.
    EXPECT_NEAR(m->elastic[3], dx * h * ny, tol);
    EXPECT_NEAR(m->dashpot[3], dx * (-2.0 * vn) * ny, tol);
    EXPECT_NEAR(m->elastic[0], dx * h * nx, tol);
    EXPECT_NEAR(m->dashpot[5], dy * (-2.0 * vn) * nz, tol);
  }
}

TEST(PairForce, InsideTheBox) { checkPair({5.0, 5.0, 5.0, 5.6, 5.5, 4.8}, 0.2, 0.1, false); }

TEST(PairForce, ThroughTheTopBoundaryUsesShiftedImageAndCorrectedVelocity) {
  // i near the top, j near the bottom; j's image above is at x_j + Δ. Δ = 3.7.
  checkPair({2.0, 9.8, 5.0, 2.0 - 3.7 + 0.5 + 10.0, 0.3, 5.2}, 0.37, 0.5, true);
}

TEST(PairForce, ThroughTheBottomBoundary) { checkPair({2.0 - 3.7 + 0.5 + 10.0, 0.3, 5.2, 2.0, 9.8, 5.0}, 0.37, 0.5, true); }

TEST(PairForce, ThroughTheBoundaryWithOffsetNearL) {
  // Δ = 9.99: the image of j above at x_j + 9.99 ≡ x_j − 0.01; also wraps in x and z.
  checkPair({0.2, 9.9, 0.1, 0.5, 0.4, 9.8}, 0.999, 0.2, true);
}

}  // namespace
}  // namespace jamflow
