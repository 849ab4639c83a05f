// System::step with observed = false: the closing half kick and the position arrays are left for later
// (system.hpp). Checked here: the same bits as observed steps after settle(), across list rebuilds and
// boundary crossings, for monodisperse and bidisperse systems; System::Reader gives the settled values on
// an unsettled state; reading an unsettled state otherwise throws; a change made through particles()
// reaches the next step.
#include <gtest/gtest.h>

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "jamflow/config.hpp"
#include "jamflow/system.hpp"

namespace jamflow {
namespace {

Config smallConfig(const std::string& dispersity) {
  Config cfg;
  cfg.n = 2000;
  cfg.phi = 0.639;
  cfg.dispersity = dispersity;
  cfg.rate = 0.05;  // γ̇L ≈ 0.7: crossings and several list builds within the steps below
  cfg.dt = 0.02;
  return cfg;
}

void expectSameState(const System& a, const System& b) {
  const Particles& p = a.particles();
  const Particles& q = b.particles();
  const std::vector<double>* pa[] = {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.fx, &p.fy, &p.fz, &p.dx_na, &p.dz_na, &p.dx_nl};
  const std::vector<double>* qa[] = {&q.x, &q.y, &q.z, &q.vx, &q.vy, &q.vz, &q.fx, &q.fy, &q.fz, &q.dx_na, &q.dz_na, &q.dx_nl};
  for (std::size_t k = 0; k < std::size(pa); ++k)
    EXPECT_EQ(0, std::memcmp(pa[k]->data(), qa[k]->data(), pa[k]->size() * sizeof(double))) << "array " << k;
  EXPECT_EQ(p.ix, q.ix);
  EXPECT_EQ(p.iy, q.iy);
  EXPECT_EQ(p.id, q.id);
}

class DeferredStep : public ::testing::TestWithParam<std::string> {};

// Every 7th step observed (as the run loop does at output steps) against every step observed.
TEST_P(DeferredStep, SameBitsAsObservedSteps) {
  const Config cfg = smallConfig(GetParam());
  System observed(cfg), deferred(cfg);
  observed.initialiseRandom(5, true);
  deferred.initialiseRandom(5, true);
  const auto builds0 = observed.neighborList().builds();
  for (int s = 1; s <= 400; ++s) {
    const bool measure = s % 50 == 0;
    const ContactMeasures a = observed.step(measure, true);
    const ContactMeasures b = deferred.step(measure, s % 7 == 0);
    EXPECT_EQ(deferred.settled(), s % 7 == 0);
    if (measure) {
      EXPECT_EQ(0, std::memcmp(&a.elastic, &b.elastic, sizeof(a.elastic))) << "step " << s;
    }
    if (s % 7 == 0) expectSameState(observed, deferred);
  }
  deferred.settle();
  expectSameState(observed, deferred);
  EXPECT_GE(observed.neighborList().builds() - builds0, 3u) << "the steps should cross list builds";
  EXPECT_EQ(observed.neighborList().builds(), deferred.neighborList().builds());
}

// System::Reader on an unsettled state gives, bit for bit, what settle() then stores (velocities, y).
TEST_P(DeferredStep, ReaderGivesTheSettledValues) {
  System sys(smallConfig(GetParam()));
  sys.initialiseRandom(11, true);
  for (int s = 0; s < 30; ++s) sys.step(false, false);
  ASSERT_FALSE(sys.settled());
  const System::Reader r = sys.reader();
  const std::size_t n = r.size();
  std::vector<double> vx(n), vy(n), vz(n), y(n);
  for (std::size_t i = 0; i < n; ++i) {
    vx[i] = r.vx(i);
    vy[i] = r.vy(i);
    vz[i] = r.vz(i);
    y[i] = r.y(i);
  }
  sys.settle();
  const Particles& p = sys.particles();
  EXPECT_EQ(0, std::memcmp(vx.data(), p.vx.data(), n * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(vy.data(), p.vy.data(), n * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(vz.data(), p.vz.data(), n * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(y.data(), p.y.data(), n * sizeof(double)));
  const System::Reader settled = sys.reader();  // and on a settled state, the arrays themselves
  for (std::size_t i = 0; i < n; i += 97) {
    EXPECT_EQ(settled.vx(i), p.vx[i]);
    EXPECT_EQ(settled.y(i), p.y[i]);
  }
}

INSTANTIATE_TEST_SUITE_P(Dispersity, DeferredStep, ::testing::Values("mono", "bi"));

TEST(DeferredStepContract, ReadingAnUnsettledStateThrows) {
  System sys(smallConfig("mono"));
  sys.initialiseRandom(3, true);
  sys.step(false, false);
  EXPECT_FALSE(sys.settled());
  const System& view = sys;
  EXPECT_THROW((void)view.particles(), std::logic_error);
  EXPECT_THROW((void)sys.particles(), std::logic_error);
  EXPECT_THROW((void)view.fluctuationVx(0), std::logic_error);
  EXPECT_THROW(view.checkHealth(0.0), std::logic_error);
  sys.settle();
  EXPECT_NO_THROW((void)view.particles());
}

// A position changed through particles() is what the next step moves (the packed records are re-made).
TEST(DeferredStepContract, ChangeThroughParticlesReachesTheNextStep) {
  const Config cfg = smallConfig("mono");
  System moved(cfg), kept(cfg);
  moved.initialiseRandom(9, true);
  kept.initialiseRandom(9, true);
  moved.step(false, false);
  kept.step(false, false);
  moved.settle();
  kept.settle();
  // A particle well inside the box, so that the shift does not make it cross a face.
  const Particles& k = kept.particles();
  const double L = kept.box().length();
  std::size_t i = 0;
  while (k.x[i] < 0.3 * L || k.x[i] > 0.7 * L || k.y[i] < 0.3 * L || k.y[i] > 0.7 * L) ++i;
  moved.particles().z[i] = kept.particles().z[i] + 1e-3;
  const double z_shifted = moved.particles().z[i];
  moved.step(false, false);
  kept.step(false, false);
  moved.settle();
  kept.settle();
  const double wrapped = moved.particles().z[i] - kept.particles().z[i];
  const double dz = wrapped > 0.5 * L ? wrapped - L : (wrapped < -0.5 * L ? wrapped + L : wrapped);
  EXPECT_NEAR(dz, 1e-3, 2e-4) << "z before the step " << z_shifted;
}

}  // namespace
}  // namespace jamflow
