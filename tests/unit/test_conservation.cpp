// Conservation laws of the integrator under Lees–Edwards shear.
//   Fluctuation momentum: d/dt Σ (v_x − u_s(y)) = Σ F_x/M − γ̇ Σ v_y = 0 when Σ v_y = 0 (Σ F = 0 by Newton's third
//   law; a boundary crossing changes v_x and u_s(y) by the same γ̇L). Σ v_y and Σ v_z are conserved outright.
//   The same holds for SLLOD (peculiar velocities c: d/dt Σ c_x = Σ F_x/M − γ̇ Σ c_y).
//   SLLOD and boundary driving are the same dynamics for planar shear: from one state they agree to O(dt).
//   Energy without shear and dashpot: velocity Verlet conserves K + U up to a bounded O(dt²) error.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "jamflow/config.hpp"
#include "jamflow/observables.hpp"
#include "jamflow/system.hpp"
#include "test_util.hpp"

namespace jamflow {
namespace {

void randomStart(System& sys, std::uint64_t seed, double noise) {
  Particles& p = sys.particles();
  const double L = sys.box().length();
  std::mt19937_64 rng(seed);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.x[i] = test::uniform01(rng) * L;
    p.y[i] = test::uniform01(rng) * L;
    p.z[i] = test::uniform01(rng) * L;
  }
  sys.setUniformShearVelocities();
  double my = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.vx[i] += noise * (test::uniformPM(rng) + 0.3);  // nonzero mean fluctuation momentum in x and z
    p.vy[i] = noise * test::uniformPM(rng);
    p.vz[i] = noise * (test::uniformPM(rng) - 0.2);
    my += p.vy[i];
  }
  my /= static_cast<double>(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) p.vy[i] -= my;
}

struct Momentum {
  double x = 0, y = 0, z = 0;
};

Momentum fluctuationMomentum(const System& sys) {
  Momentum m;
  const Particles& p = sys.particles();
  for (std::size_t i = 0; i < p.size(); ++i) {
    m.x += sys.fluctuationVx(i);
    m.y += p.vy[i];
    m.z += p.vz[i];
  }
  return m;
}

TEST(Conservation, FluctuationMomentumUnderShear) {
  struct Case {
    const char* dispersity;
    const char* driving;
  };
  for (const Case c : {Case{"mono", "boundary"}, Case{"bi", "boundary"}, Case{"bi", "sllod"}}) {
    const std::string label = std::string(c.dispersity) + "/" + c.driving;
    const char* dispersity = label.c_str();
    Config cfg;
    cfg.n = 1000;
    cfg.phi = 0.639;
    cfg.dispersity = c.dispersity;
    cfg.driving = c.driving;
    cfg.rate = 0.1;  // strong shear: γ̇L ≈ 1, so a mishandled crossing would show at once
    cfg.dt = 0.02;
    System sys(cfg);
    randomStart(sys, 17, 0.1);
    sys.evaluateForces(false);
    const Momentum m0 = fluctuationMomentum(sys);
    ASSERT_GT(std::abs(m0.x), 5.0);
    ASSERT_GT(std::abs(m0.z), 5.0);
    ASSERT_LT(std::abs(m0.y), 1e-12);
    long crossings = 0;
    std::vector<std::int32_t> iy_prev(sys.particles().iy);
    std::vector<std::int64_t> id_prev(sys.particles().id);
    double worst = 0;
    for (int s = 1; s <= 2000; ++s) {
      sys.step(false);
      const Particles& p = sys.particles();
      if (p.id != id_prev) {  // re-sorted at a rebuild: compare by id
        std::vector<std::int32_t> by_id(p.size());
        for (std::size_t k = 0; k < p.size(); ++k) by_id[static_cast<std::size_t>(id_prev[k])] = iy_prev[k];
        for (std::size_t k = 0; k < p.size(); ++k) iy_prev[k] = by_id[static_cast<std::size_t>(p.id[k])];
        id_prev = p.id;
      }
      for (std::size_t k = 0; k < p.size(); ++k) crossings += std::abs(p.iy[k] - iy_prev[k]);
      iy_prev = p.iy;
      if (s % 50 == 0) {
        const Momentum m = fluctuationMomentum(sys);
        worst = std::max({worst, std::abs(m.x - m0.x), std::abs(m.y - m0.y), std::abs(m.z - m0.z)});
        ASSERT_NEAR(m.x, m0.x, 1e-10) << dispersity << " step " << s;
        ASSERT_NEAR(m.y, m0.y, 1e-10) << dispersity << " step " << s;
        ASSERT_NEAR(m.z, m0.z, 1e-10) << dispersity << " step " << s;
      }
    }
    std::printf("%s: %ld y-crossings, worst momentum drift %.2e (|P_x| = %.3g)\n", dispersity, crossings, worst, m0.x);
    EXPECT_GT(crossings, 100) << "the test needs many boundary crossings";
  }
}

// ζ = 0, γ̇ = 0: E = K + U is conserved to O(dt²) with no drift; halving dt divides the error by ≈ 4.
double maxEnergyError(double dt, double t_end) {
  Config cfg;
  cfg.n = 500;
  cfg.phi = 0.6;
  cfg.rate = 0.0;
  cfg.zeta = 0.0;
  cfg.dt = dt;
  System sys(cfg);
  randomStart(sys, 3, 0.2);
  auto energy = [&](const ContactMeasures& m) {
    const Particles& p = sys.particles();
    double k = 0;
    for (std::size_t i = 0; i < p.size(); ++i) k += 0.5 * (p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
    return k + m.elastic_energy;
  };
  const double e0 = energy(sys.evaluateForces(true));
  double worst = 0;
  const auto steps = std::llround(t_end / dt);
  for (long long s = 1; s <= steps; ++s) {
    const ContactMeasures m = sys.step(true);  // ζ = 0: predicted velocities do not enter U
    worst = std::max(worst, std::abs(energy(m) - e0));
  }
  return worst / e0;
}

TEST(Conservation, EnergyWithoutShearOrDampingIsSecondOrder) {
  const double e1 = maxEnergyError(0.02, 20.0);
  const double e2 = maxEnergyError(0.01, 20.0);
  std::printf("relative energy error: dt=0.02 %.3e, dt=0.01 %.3e, ratio %.2f\n", e1, e2, e1 / e2);
  EXPECT_LT(e1, 2e-3);
  EXPECT_NEAR(e1 / e2, 4.0, 1.0);
}


// SLLOD (peculiar velocities) and boundary driving integrate the same ODE. From the same dense state, over a short
// time (t = 1, before chaos amplifies differences much), positions and fluctuation velocities agree, and the
// difference shrinks when dt is halved.
double drivingDifference(double dt) {
  std::vector<double> state[2], init[2];
  LeesEdwardsBox box;
  int k = 0;
  for (const char* driving : {"boundary", "sllod"}) {
    Config cfg;
    cfg.n = 400;
    cfg.phi = 0.6;
    cfg.dispersity = "bi";
    cfg.rate = 0.1;
    cfg.dt = dt;
    cfg.driving = driving;
    System sys(cfg);
    randomStart(sys, 11, 0.05);
    Particles& p = sys.particles();
    init[k].resize(p.size());  // randomStart gives both the same fluctuation velocities (lab or peculiar storage)
    for (std::size_t i = 0; i < p.size(); ++i) init[k][static_cast<std::size_t>(p.id[i])] = sys.fluctuationVx(i);
    sys.evaluateForces(false);
    const auto steps = std::llround(1.0 / dt);
    for (long long s = 0; s < steps; ++s) sys.step(false);
    box = sys.box();
    std::vector<double>& out = state[k++];
    out.assign(6 * p.size(), 0.0);
    for (std::size_t i = 0; i < p.size(); ++i) {
      const auto id = static_cast<std::size_t>(p.id[i]);
      const double v[6] = {p.x[i], p.y[i], p.z[i], sys.fluctuationVx(i), p.vy[i], p.vz[i]};
      std::copy(v, v + 6, out.begin() + static_cast<std::ptrdiff_t>(6 * id));
    }
  }
  for (std::size_t id = 0; id < init[0].size(); ++id) EXPECT_NEAR(init[0][id], init[1][id], 1e-15);
  double worst = 0;
  for (std::size_t id = 0; id < state[0].size() / 6; ++id) {
    const double* a = &state[0][6 * id];
    const double* b = &state[1][6 * id];
    double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    box.minImage(dx, dy, dz);  // one of the two may have crossed a face the other has not yet reached
    worst = std::max({worst, std::abs(dx), std::abs(dy), std::abs(dz), std::abs(a[3] - b[3]), std::abs(a[4] - b[4]),
                      std::abs(a[5] - b[5])});
  }
  return worst;
}

TEST(Conservation, SllodAgreesWithBoundaryDriving) {
  const double d1 = drivingDifference(0.02), d2 = drivingDifference(0.01);
  std::printf("max |boundary − sllod| after t = 1: dt=0.02 %.3e, dt=0.01 %.3e, ratio %.2f\n", d1, d2, d1 / d2);
  EXPECT_LT(d1, 1e-3);
  EXPECT_GT(d1 / d2, 1.7) << "the two discretisations must converge to the same trajectory";
}

}  // namespace
}  // namespace jamflow
