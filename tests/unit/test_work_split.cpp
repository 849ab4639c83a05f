// WorkSplit: shares cover the range contiguously, start even, move towards the faster thread, never empty;
// and the force kernel gives the same bits for any split.
#include <gtest/gtest.h>

#include <omp.h>

#include <cstring>
#include <vector>

#include "jamflow/forces.hpp"
#include "jamflow/work_split.hpp"
#include "test_util.hpp"

namespace jamflow {
namespace {

std::size_t share(const WorkSplit& s, int t) {
  const auto [a, b] = s.range(s.units(), t, s.threads());
  return b - a;
}

void expectContiguous(const WorkSplit& s) {
  std::size_t next = 0;
  for (int t = 0; t < s.threads(); ++t) {
    const auto [a, b] = s.range(s.units(), t, s.threads());
    EXPECT_EQ(a, next) << "thread " << t;
    EXPECT_GE(b, a);
    next = b;
  }
  EXPECT_EQ(next, s.units());
}

// `steps` re-balances where thread t takes cost_per_unit[t] seconds per unit of its share.
void feed(WorkSplit& s, const std::vector<double>& cost_per_unit, int steps) {
  for (int step = 0; step < steps; ++step) {
    for (int t = 0; t < s.threads(); ++t)
      s.addTime(t, cost_per_unit[static_cast<std::size_t>(t)] * static_cast<double>(share(s, t)));
    s.rebalance();
    expectContiguous(s);
  }
}

TEST(WorkSplit, StartsEvenAndCoversTheRange) {
  WorkSplit s;
  s.reset(79, 3);
  expectContiguous(s);
  EXPECT_EQ(share(s, 0), 26u);
  EXPECT_EQ(share(s, 1), 26u);
  EXPECT_EQ(share(s, 2), 27u);
}

// Thread 0 takes twice as long per unit: its share converges to a third.
TEST(WorkSplit, MovesWorkToTheFasterThread) {
  WorkSplit s;
  s.reset(300, 2);
  feed(s, {2e-6, 1e-6}, 60);
  EXPECT_NEAR(static_cast<double>(share(s, 0)), 100.0, 2.0);
  s.fit(300, 2);  // same units and threads: the learned split stays
  EXPECT_NEAR(static_cast<double>(share(s, 0)), 100.0, 2.0);
  s.fit(300, 3);  // another thread count: even again
  EXPECT_EQ(share(s, 0), 100u);
  EXPECT_EQ(s.threads(), 3);
}

TEST(WorkSplit, NoShareBecomesEmpty) {
  WorkSplit s;
  s.reset(10, 3);
  feed(s, {1.0, 1e-9, 1.0}, 30);
  EXPECT_GE(share(s, 0), 1u);
  EXPECT_GE(share(s, 2), 1u);
  EXPECT_GE(share(s, 1), 7u);
}

TEST(WorkSplit, ForeignThreadOrUnitCountGetsAnEvenSplit) {
  WorkSplit s;
  s.reset(100, 2);
  s.addTime(0, 10.0);
  s.addTime(1, 1.0);
  s.rebalance();
  EXPECT_LT(share(s, 0), 50u);
  EXPECT_EQ(s.range(100, 1, 4), WorkSplit::even(100, 1, 4));
  EXPECT_EQ(s.range(64, 0, 2), WorkSplit::even(64, 0, 2));
  EXPECT_EQ(WorkSplit::even(64, 0, 2), (std::pair<std::size_t, std::size_t>{0, 32}));
}

// A badly skewed split (one block for thread 0) gives the same forces and measures as no split.
TEST(WorkSplit, ForcesBitIdenticalForAnySplit) {
  LeesEdwardsBox box(test::boxLengthFor(4000, 0.62, false), 0.05);
  box.setStrain(0.3);
  Particles p = test::randomParticles(4000, box, 17, false, 0.05);
  NeighborList nl(1.0, 0.3);
  nl.buildWithoutSorting(p, box);
  const HookeDashpot law{1.0, 2.0, false};
  std::vector<KernelParticle> packed(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) packed[i] = {p.x[i], p.y[i], p.z[i], p.radius[i], p.vx[i], p.vy[i], p.vz[i], 0.0};
  const int saved = omp_get_max_threads();
  omp_set_num_threads(2);
  const ContactMeasures even = computeForcesPacked(packed, p, nl, box, law, true, 0.0, nullptr);
  const std::vector<double> fx = p.fx, fz = p.fz;
  WorkSplit skewed;
  skewed.reset(forceBlocks(p.size()), 2);
  feed(skewed, {100.0, 1.0}, 20);
  ASSERT_EQ(share(skewed, 0), 1u);
  std::fill(p.fx.begin(), p.fx.end(), 0.0);
  const ContactMeasures split = computeForcesPacked(packed, p, nl, box, law, true, 0.0, &skewed);
  omp_set_num_threads(saved);
  EXPECT_EQ(0, std::memcmp(fx.data(), p.fx.data(), fx.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(fz.data(), p.fz.data(), fz.size() * sizeof(double)));
  EXPECT_EQ(0, std::memcmp(&even.elastic, &split.elastic, sizeof(even.elastic)));
  EXPECT_EQ(0, std::memcmp(&even.dashpot, &split.dashpot, sizeof(even.dashpot)));
  EXPECT_EQ(even.dissipation, split.dissipation);
  EXPECT_GT(even.contacts, 1000.0);
}

}  // namespace
}  // namespace jamflow
