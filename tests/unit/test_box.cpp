// LeesEdwardsBox: offset, minimum image (vs a brute-force search over the image lattice), velocity jump across
// the boundary, and wrapping of a particle that crosses y (also through System::step).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "jamflow/box.hpp"
#include "jamflow/simd.hpp"
#include "jamflow/config.hpp"
#include "jamflow/system.hpp"
#include "test_util.hpp"

namespace jamflow {
namespace {

using test::uniform01;

TEST(LeesEdwardsBox, OffsetIsStrainTimesLengthModuloL) {
  LeesEdwardsBox box(10.0, 0.5);
  EXPECT_DOUBLE_EQ(box.velocityJump(), 5.0);
  EXPECT_DOUBLE_EQ(box.volume(), 1000.0);
  EXPECT_EQ(box.streamingVelocityX(5.0), 0.0);
  EXPECT_DOUBLE_EQ(box.streamingVelocityX(0.0), -2.5);
  EXPECT_DOUBLE_EQ(box.streamingVelocityX(10.0), 2.5);
  const double strains[] = {0.0, 0.25, 0.5, 0.999, 1.0, 1.25, 3.75, -0.25, -1.5, 1e-14};
  const double expected[] = {0.0, 2.5, 5.0, 9.99, 0.0, 2.5, 7.5, 7.5, 5.0, 1e-13};
  for (int k = 0; k < 10; ++k) {
    box.setStrain(strains[k]);
    EXPECT_EQ(box.strain(), strains[k]);
    EXPECT_NEAR(box.offset(), expected[k], 1e-12) << "strain " << strains[k];
    EXPECT_GE(box.offset(), 0.0);
    EXPECT_LT(box.offset(), box.length());
  }
  // advance(dt) adds γ̇ dt to the cumulative strain (not wrapped).
  box.setStrain(0.0);
  for (int s = 0; s < 300; ++s) box.advance(0.01);
  EXPECT_NEAR(box.strain(), 300 * 0.01 * 0.5, 1e-12);
  EXPECT_NEAR(box.offset(), 5.0, 1e-10);
}

// The image of particle j shifted by (a, b, c) boxes sits at (x_j + a L + b Δ, y_j + b L, z_j + c L).
// For any separation shorter than L/2 that image is unique; minImage must return it.
TEST(LeesEdwardsBox, MinimumImageMatchesBruteForceImageSearch) {
  const double L = 7.3;
  std::mt19937_64 rng(11);
  const double strains[] = {0.0, 1e-13, 0.13, 0.5 - 1e-12, 0.5, 0.5 + 1e-12, 0.77, 1.0 - 1e-13, -0.4, 5.31};
  int checked_short = 0, checked_crossing = 0;
  for (double strain : strains) {
    LeesEdwardsBox box(L, 0.1);
    box.setStrain(strain);
    const double D = box.offset();
    for (int t = 0; t < 4000; ++t) {
      const double xi = uniform01(rng) * L, yi = uniform01(rng) * L, zi = uniform01(rng) * L;
      const double xj = uniform01(rng) * L, yj = uniform01(rng) * L, zj = uniform01(rng) * L;
      double dx = xi - xj, dy = yi - yj, dz = zi - zj;
      const int crossing = box.minImage(dx, dy, dz);
      ASSERT_LE(std::abs(dx), 0.5 * L * (1 + 1e-15));
      ASSERT_LE(std::abs(dy), 0.5 * L * (1 + 1e-15));
      ASSERT_LE(std::abs(dz), 0.5 * L * (1 + 1e-15));
      // Brute force over images.
      double best = std::numeric_limits<double>::max(), bx = 0, by = 0, bz = 0;
      int bb = 0;
      for (int b = -2; b <= 2; ++b)
        for (int a = -3; a <= 3; ++a)
          for (int c = -2; c <= 2; ++c) {
            const double ex = xi - (xj + a * L + b * D), ey = yi - (yj + b * L), ez = zi - (zj + c * L);
            const double r2 = ex * ex + ey * ey + ez * ez;
            if (r2 < best) {
              best = r2;
              bx = ex;
              by = ey;
              bz = ez;
              bb = b;
            }
          }
      if (std::sqrt(best) < 0.5 * L - 1e-9) {
        ++checked_short;
        if (bb != 0) ++checked_crossing;
        ASSERT_NEAR(dx, bx, 1e-12) << "strain " << strain;
        ASSERT_NEAR(dy, by, 1e-12);
        ASSERT_NEAR(dz, bz, 1e-12);
        ASSERT_EQ(crossing, bb) << "crossing flag must be the y-image index of j";
      }
    }
  }
  EXPECT_GT(checked_short, 5000);
  EXPECT_GT(checked_crossing, 1000);
}

// The sheared frame: in (s, y, z), s = shearedX(x, y), every image of j is (s_j + a L, y_j + b L, z_j + c L)
// for whole a, b, c, and (ds + t dy, dy, dz) with the folded tilt t is the real separation; so the smallest
// such separation over the plain cubic lattice is the minimum image. The stencil shift imageShiftX is the x of
// the image one box up / down.
TEST(LeesEdwardsBox, ShearedFrameIsThePlainLatticeOfTheImages) {
  const double L = 7.3;
  std::mt19937_64 rng(5);
  int checked = 0;
  for (double strain : {0.0, 0.13, 0.5, 0.5 + 1e-12, 0.77, 1.0 - 1e-13, 2.31}) {
    LeesEdwardsBox box(L, 0.1);
    box.setStrain(strain);
    const double t = box.foldedTilt();
    EXPECT_GT(t, -0.5);
    EXPECT_LE(t, 0.5);
    EXPECT_NEAR(std::remainder(box.tilt() - t, 1.0), 0.0, 1e-15) << "the same lattice";
    EXPECT_EQ(box.imageShiftX(1), -box.offset());
    EXPECT_EQ(box.imageShiftX(-1), box.offset());
    EXPECT_EQ(box.imageShiftX(0), 0.0);
    for (int k = 0; k < 2000; ++k) {
      const double xi = uniform01(rng) * L, yi = uniform01(rng) * L, zi = uniform01(rng) * L;
      const double xj = uniform01(rng) * L, yj = uniform01(rng) * L, zj = uniform01(rng) * L;
      const double si = box.shearedX(xi, yi), sj = box.shearedX(xj, yj);
      ASSERT_GE(si, 0.0);
      ASSERT_LT(si, L);
      double best = std::numeric_limits<double>::max(), bx = 0, by = 0, bz = 0;
      for (int b = -1; b <= 1; ++b)
        for (int a = -2; a <= 2; ++a)
          for (int c = -1; c <= 1; ++c) {
            const double dy = yi - (yj + b * L), dz = zi - (zj + c * L);
            const double dx = si - (sj + a * L) + t * dy;
            const double r2 = dx * dx + dy * dy + dz * dz;
            if (r2 < best) {
              best = r2;
              bx = dx;
              by = dy;
              bz = dz;
            }
          }
      double dx = xi - xj, dy = yi - yj, dz = zi - zj;
      box.minImage(dx, dy, dz);
      if (std::sqrt(best) >= 0.5 * L - 1e-9) continue;
      ++checked;
      ASSERT_NEAR(bx, dx, 1e-12) << "strain " << strain;
      ASSERT_NEAR(by, dy, 1e-12);
      ASSERT_NEAR(bz, dz, 1e-12);
    }
  }
  EXPECT_GT(checked, 3000);
  LeesEdwardsBox box(L, 0.1);
  EXPECT_EQ(box.wrapPeriodic(-1e-17), 0.0);  // −1e-17 + L rounds to L: lands on 0, not L
  EXPECT_EQ(box.wrapPeriodic(L), 0.0);
  EXPECT_NEAR(box.wrapPeriodic(-0.5), L - 0.5, 1e-15);
  EXPECT_NEAR(box.wrapPeriodic(2 * L + 0.25), 0.25, 1e-14);
}

// The partial minimum image the force kernel uses (only the parts imageParts says a particle near the faces
// needs) gives the same bits as the full one for every partner closer than the reach, and the right
// separation; each part is needed: dropping one breaks some pairs.
TEST(LeesEdwardsBox, PartialMinimumImageEqualsFullWithinReach) {
  using S = simd::Scalar;
  const double L = 9.1, reach = 1.1;
  std::mt19937_64 rng(5);
  int by_part[8] = {};
  for (double strain : {0.0, 0.21, 0.5, 0.93}) {
    LeesEdwardsBox box(L, 0.3);
    box.setStrain(strain);
    for (int t = 0; t < 20000; ++t) {
      const double xi = uniform01(rng) * L, yi = uniform01(rng) * L, zi = uniform01(rng) * L;
      // A partner at separation e (|e| < reach) in the imaged frame, brought into the box by the box itself.
      double ex, ey, ez;
      do {
        ex = (2 * uniform01(rng) - 1) * reach;
        ey = (2 * uniform01(rng) - 1) * reach;
        ez = (2 * uniform01(rng) - 1) * reach;
      } while (ex * ex + ey * ey + ez * ez >= reach * reach);
      double xj = xi - ex, yj = yi - ey, zj = zi - ez, vxj = 0.0;
      std::int32_t ix = 0, iy = 0, iz = 0;
      box.wrap(xj, yj, zj, vxj, ix, iy, iz);
      const unsigned parts = box.imageParts<S>(xi, yi, zi, reach);
      ++by_part[parts];
      double fx = xi - xj, fy = yi - yj, fz = zi - zj, fv = 0.0;
      box.minImageLanes<S>(fx, fy, fz, fv);
      double px = xi - xj, py = yi - yj, pz = zi - zj, pv = 0.0;
      box.minImageLanes<S>(px, py, pz, pv, parts);
      ASSERT_EQ(px, fx) << "parts " << parts;
      ASSERT_EQ(py, fy);
      ASSERT_EQ(pz, fz);
      ASSERT_EQ(pv, fv);
      ASSERT_NEAR(px, ex, 1e-12);
      ASSERT_NEAR(py, ey, 1e-12);
      ASSERT_NEAR(pz, ez, 1e-12);
    }
  }
  // Interior, near an x face only, near a z face only, near a y face (Lees–Edwards, with the x image).
  EXPECT_GT(by_part[0], 10000);
  EXPECT_GT(by_part[LeesEdwardsBox::kImageX], 5000);
  EXPECT_GT(by_part[LeesEdwardsBox::kImageZ], 5000);
  EXPECT_GT(by_part[LeesEdwardsBox::kImageX | LeesEdwardsBox::kImageY], 5000);
  EXPECT_EQ(by_part[LeesEdwardsBox::kImageY], 0) << "the y part never comes without the x part";
  // Each part is needed somewhere: without it the separation is wrong for a pair across that face.
  LeesEdwardsBox box(L, 0.3);
  box.setStrain(0.37);
  const unsigned all = LeesEdwardsBox::kImageAll;
  for (unsigned drop : {LeesEdwardsBox::kImageX, LeesEdwardsBox::kImageY, LeesEdwardsBox::kImageZ}) {
    const double xi = 0.2, yi = drop == LeesEdwardsBox::kImageY ? 0.2 : 4.0, zi = 0.2;
    double xj = xi - (drop == LeesEdwardsBox::kImageX ? 0.5 : 0.0), yj = yi - 0.5, zj = zi - 0.5, v = 0.0;
    std::int32_t ix = 0, iy = 0, iz = 0;
    box.wrap(xj, yj, zj, v, ix, iy, iz);
    double dx = xi - xj, dy = yi - yj, dz = zi - zj, dv = 0.0;
    box.minImageLanes<S>(dx, dy, dz, dv, all & ~drop);
    EXPECT_GT(std::abs(dx) + std::abs(dy) + std::abs(dz), 1.5) << "dropping part " << drop;
  }
}

// Two particles on the streaming profile that touch through the y boundary: the lab relative velocity must be
// corrected by ∓γ̇L so that it equals the affine relative velocity γ̇ dy e_x of the imaged pair.
TEST(LeesEdwardsBox, RelativeVelocityAcrossBoundaryIsCorrectedByJump) {
  const double L = 10.0, rate = 0.3;
  LeesEdwardsBox box(L, rate);
  box.setStrain(0.37);  // offset 3.7
  const double yi = L - 0.2, yj = 0.25;
  const double xi = 1.0, xj = xi - box.offset() + 0.4;  // j's image above sits at xj + Δ = xi + 0.4
  for (int swap = 0; swap < 2; ++swap) {
    double ax = xi, ay = yi, bx = xj, by = yj;
    if (swap) {
      std::swap(ax, bx);
      std::swap(ay, by);
    }
    double dx = ax - bx, dy = ay - by, dz = 0.0;
    double dvx = box.streamingVelocityX(ay) - box.streamingVelocityX(by);  // ≈ ±γ̇ L before correction
    EXPECT_NEAR(std::abs(dvx), rate * (L - 0.45), 1e-12);
    box.minImage(dx, dy, dz, dvx);
    const double sign = swap ? -1.0 : 1.0;
    EXPECT_NEAR(dx, sign * -0.4, 1e-12);
    EXPECT_NEAR(dy, sign * -0.45, 1e-12);
    EXPECT_NEAR(dvx, rate * dy, 1e-12) << "relative velocity must be the affine one, γ̇ dy";
    // The crossing flag drives the same correction.
    double ex = ax - bx, ey = ay - by, ez = 0.0;
    EXPECT_EQ(box.minImage(ex, ey, ez), swap ? -1 : 1);
  }
}

TEST(LeesEdwardsBox, WrapAcrossTopAndBottomShiftsXAndJumpsVelocity) {
  const double L = 10.0, rate = 0.2;
  LeesEdwardsBox box(L, rate);
  box.setStrain(0.31);  // offset 3.1
  const double D = box.offset();
  {  // leaves through the top
    double x = 2.0, y = L + 0.3, z = 4.0, vx = 1.1;
    const double fluct_before = vx - box.streamingVelocityX(y);
    std::int32_t ix = 0, iy = 0, iz = 0;
    box.wrap(x, y, z, vx, ix, iy, iz);
    EXPECT_NEAR(y, 0.3, 1e-14);
    EXPECT_NEAR(x, 2.0 - D + L, 1e-14);  // 2 − 3.1 wrapped into [0, L)
    EXPECT_EQ(ix, -1);
    EXPECT_EQ(iy, 1);
    EXPECT_EQ(iz, 0);
    EXPECT_NEAR(vx, 1.1 - rate * L, 1e-14);
    EXPECT_NEAR(vx - box.streamingVelocityX(y), fluct_before, 1e-14) << "fluctuation velocity unchanged";
  }
  {  // leaves through the bottom
    double x = 8.0, y = -0.4, z = -0.5, vx = -0.7;
    const double fluct_before = vx - box.streamingVelocityX(y);
    std::int32_t ix = 0, iy = 0, iz = 0;
    box.wrap(x, y, z, vx, ix, iy, iz);
    EXPECT_NEAR(y, L - 0.4, 1e-14);
    EXPECT_NEAR(x, 8.0 + D - L, 1e-14);
    EXPECT_NEAR(z, L - 0.5, 1e-14);
    EXPECT_EQ(ix, 1);
    EXPECT_EQ(iy, -1);
    EXPECT_EQ(iz, -1);
    EXPECT_NEAR(vx, -0.7 + rate * L, 1e-14);
    EXPECT_NEAR(vx - box.streamingVelocityX(y), fluct_before, 1e-14);
  }
  {  // a rounding-edge case: y = −tiny rounds to L on the shift and must still end in [0, L)
    double x = 5.0, y = -1e-18, z = 1.0, vx = 0.3;
    std::int32_t ix = 0, iy = 0, iz = 0;
    box.wrap(x, y, z, vx, ix, iy, iz);
    EXPECT_GE(y, 0.0);
    EXPECT_LT(y, L);
    EXPECT_GE(x, 0.0);
    EXPECT_LT(x, L);
    // Physically the particle is at y ≈ 0: position and velocity consistent with the image count.
    EXPECT_NEAR(x + iy * D + ix * L, 5.0, 1e-12);
    EXPECT_NEAR(vx + iy * rate * L, 0.3, 1e-14);
    EXPECT_NEAR(vx - box.streamingVelocityX(y), 0.3 - box.streamingVelocityX(0.0), 1e-14);
  }
  {  // inside: untouched
    double x = 5.0, y = 5.0, z = 5.0, vx = 0.3;
    std::int32_t ix = 0, iy = 0, iz = 0;
    box.wrap(x, y, z, vx, ix, iy, iz);
    EXPECT_EQ(x, 5.0);
    EXPECT_EQ(y, 5.0);
    EXPECT_EQ(vx, 0.3);
    EXPECT_EQ(ix + iy + iz, 0);
  }
}

// Through the integrator: a free particle that crosses the top (bottom) boundary in one step gets x ∓= Δ(t+dt),
// iy ±= 1 and, with boundary driving, vx ∓= γ̇L (lab-frame velocities); with SLLOD the stored (peculiar) velocity
// is continuous. Either way its fluctuation velocity and nonaffine displacement change exactly as those of an
// identical particle that does not cross (so the crossing itself adds nothing).
void stepAcrossBoundary(const char* driving) {
  SCOPED_TRACE(driving);
  Config cfg;
  cfg.n = 3;
  cfg.phi = 3 * 3.14159265358979 / 6 / 1000.0;  // L = 10
  cfg.rate = 0.05;
  cfg.dt = 0.02;
  cfg.driving = driving;
  System sys(cfg);
  const bool peculiar = sys.peculiarVelocities();
  ASSERT_EQ(peculiar, std::string(driving) == "sllod");
  const double L = sys.box().length();
  ASSERT_NEAR(L, 10.0, 1e-9);
  sys.box().setStrain(0.123);
  Particles& p = sys.particles();
  const double vy = 0.5, fluct = 0.1;
  // id 0 crosses the top, id 1 the bottom, id 2 stays inside; all have the same fluctuation velocity.
  const double y0[3] = {L - 0.004, 0.003, 0.5 * L};
  const double vy0[3] = {vy, -vy, vy};
  double lab_vx[3];
  for (int i = 0; i < 3; ++i) {
    p.x[i] = 1.0 + 3.0 * i;
    p.y[i] = y0[i];
    p.z[i] = 2.0 + 3.0 * i;
    lab_vx[i] = sys.box().streamingVelocityX(y0[i]) + fluct;
    p.vx[i] = peculiar ? fluct : lab_vx[i];
    p.vy[i] = vy0[i];
    p.vz[i] = 0.0;
  }
  sys.evaluateForces(false);
  std::vector<double> x_before(3), vx_before(3), fl_before(3);
  for (std::size_t k = 0; k < 3; ++k) {
    const auto id = static_cast<std::size_t>(p.id[k]);
    x_before[id] = p.x[k];
    vx_before[id] = p.vx[k];
    fl_before[id] = sys.fluctuationVx(k);
    EXPECT_NEAR(fl_before[id], fluct, 1e-15);
  }
  sys.step(false);
  const double D = sys.box().offset();
  ASSERT_NEAR(sys.box().strain(), 0.123 + cfg.rate * cfg.dt, 1e-15);
  double fl_after[3], na_x[3];
  for (std::size_t k = 0; k < 3; ++k) {
    const auto id = static_cast<std::size_t>(p.id[k]);
    fl_after[id] = sys.fluctuationVx(k);
    na_x[id] = p.dx_na[k];
    EXPECT_EQ(p.fx[k], 0.0);
    // Lab-frame drift x + dt ṙ_x (ṙ_x constant in free flight), then the Lees–Edwards shift.
    const double shift = id == 0 ? -D : (id == 1 ? D : 0.0);
    double xe = x_before[id] + cfg.dt * lab_vx[id] + shift;
    xe -= L * std::floor(xe / L);
    EXPECT_NEAR(p.x[k], xe, 1e-13) << "id " << id;
    if (id == 0) {
      EXPECT_EQ(p.iy[k], 1);
      EXPECT_NEAR(p.y[k], 0.006, 1e-13);
      if (!peculiar) {
        EXPECT_NEAR(p.vx[k], vx_before[0] - cfg.rate * L, 1e-14);
      }
    } else if (id == 1) {
      EXPECT_EQ(p.iy[k], -1);
      EXPECT_NEAR(p.y[k], L - 0.007, 1e-13);
      if (!peculiar) {
        EXPECT_NEAR(p.vx[k], vx_before[1] + cfg.rate * L, 1e-14);
      }
    } else {
      EXPECT_EQ(p.iy[k], 0);
      if (!peculiar) {
        EXPECT_EQ(p.vx[k], vx_before[2]);
      }
    }
  }
  // Free flight: the fluctuation velocity changes by −γ̇ vy dt (the moving reference profile; for SLLOD the
  // coupling term), for every particle, crossing or not.
  EXPECT_NEAR(fl_after[2] - fl_before[2], -cfg.rate * vy * cfg.dt, 1e-15);
  EXPECT_NEAR(fl_after[0] - fl_before[0], fl_after[2] - fl_before[2], 1e-14);
  EXPECT_NEAR(fl_after[1] - fl_before[1], +cfg.rate * vy * cfg.dt, 1e-14);
  // Nonaffine displacement: exact for the straight drift, ∫ (ṙ_x − γ̇(y(t) − L/2)) dt = (fluct ∓ γ̇ vy dt / 2) dt.
  EXPECT_NEAR(na_x[0], na_x[2], 1e-15);
  EXPECT_NEAR(na_x[2], (fluct - 0.5 * cfg.rate * vy * cfg.dt) * cfg.dt, 1e-16);
  EXPECT_NEAR(na_x[1], (fluct + 0.5 * cfg.rate * vy * cfg.dt) * cfg.dt, 1e-16);
}

TEST(LeesEdwardsBox, SystemStepAcrossBoundaryKeepsFluctuationVelocity) { stepAcrossBoundary("boundary"); }
TEST(LeesEdwardsBox, SllodStepAcrossBoundaryKeepsPeculiarVelocity) { stepAcrossBoundary("sllod"); }

}  // namespace
}  // namespace jamflow
