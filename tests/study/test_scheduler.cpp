// The study's core scheduler (study/scheduler.hpp) and the thread model (thread_model.hpp):
//   - the model gives a second thread only where it pays (not at N = 1220, at N = 80000);
//   - CorePool hands a retired worker's core to the running point that gains from it, and takes it back when
//     that point ends; a point too small to gain leaves it spare;
//   - the makespan simulation: equal chains pack perfectly, one long large chain beside short ones takes the
//     spare cores (within 15 % of the ideal work / cores), and --jobs 1 is the plain sum.
#include <gtest/gtest.h>

#include <numeric>

#include "jamflow/study/scheduler.hpp"
#include "jamflow/thread_model.hpp"

using namespace jamflow;
using namespace jamflow::study;

TEST(ThreadModel, SecondThreadOnlyWhereItPays) {
  EXPECT_EQ(usefulThreads(1220, 2), 1);
  EXPECT_EQ(usefulThreads(80000, 2), 2);
  EXPECT_EQ(usefulThreads(80000, 1), 1);
  EXPECT_GE(usefulThreads(80000, 16), 8);
  EXPECT_DOUBLE_EQ(threadSpeedup(1000, 1), 1.0);
  EXPECT_GT(threadSpeedup(80000, 2), 1.9);
}

TEST(CorePool, SpareCoresGoToPointsThatGain) {
  CorePool pool(2, 2);
  EXPECT_EQ(pool.spare(), 0);
  pool.startPoint(0, 80000);
  pool.startPoint(1, 1220);
  EXPECT_EQ(pool.budget(0)->load(), 1);
  EXPECT_EQ(pool.budget(1)->load(), 1);
  pool.endPoint(1);
  pool.retire(1);  // its core goes to the large point at once
  EXPECT_EQ(pool.budget(0)->load(), 2);
  EXPECT_EQ(pool.spare(), 0);
  pool.endPoint(0);  // back to the pool while the chain moves to its next point
  EXPECT_EQ(pool.spare(), 1);
  pool.startPoint(0, 1220);  // too small to gain: the core stays spare
  EXPECT_EQ(pool.budget(0)->load(), 1);
  EXPECT_EQ(pool.spare(), 1);
  pool.endPoint(0);
  pool.startPoint(0, 9763);
  EXPECT_EQ(pool.budget(0)->load(), 2);
}

TEST(CorePool, MoreCoresThanChains) {
  CorePool pool(4, 1);
  EXPECT_EQ(pool.spare(), 3);
  pool.startPoint(0, 80000);
  EXPECT_EQ(pool.budget(0)->load(), 4);
}

TEST(Makespan, SimulationOfThePolicy) {
  // Four equal single-point chains at N = 1220 on 2 cores: two rounds, no thread wasted.
  std::vector<ChainWork> equal(4, ChainWork{{1220}, {100.0}});
  EXPECT_NEAR(simulateMakespan(equal, 2), 200.0, 1e-9);
  // One long N = 80000 chain (600 s of one thread) beside three short N = 1220 chains (100 s each): the large
  // point takes the second core once the small ones are done; ideal 900 / 2 = 450 s.
  std::vector<ChainWork> mixed = {ChainWork{{80000, 80000}, {300.0, 300.0}}, ChainWork{{1220}, {100.0}},
                                  ChainWork{{1220}, {100.0}}, ChainWork{{1220}, {100.0}}};
  const double t = simulateMakespan(mixed, 2);
  EXPECT_LT(t, 1.15 * 450.0);
  EXPECT_GT(t, 450.0 - 1e-9);
  // One core: the plain sum.
  EXPECT_NEAR(simulateMakespan(mixed, 1), 900.0, 1e-9);
  // Measured speed-ups instead of the model (the dry run's calibration): 2 threads at 1.5x. The small chains
  // fill the second core for 300 s, the long chain's first point ends then, its second (300 s of one thread)
  // runs on both cores: 300 + 300 / 1.5 = 500 s; at 1.0x (a second thread that does not pay) 600 s.
  EXPECT_NEAR(simulateMakespan(mixed, 2, [](std::int64_t, int budget) { return budget > 1 ? 1.5 : 1.0; }), 500.0, 1e-9);
  EXPECT_NEAR(simulateMakespan(mixed, 2, [](std::int64_t, int) { return 1.0; }), 600.0, 1e-9);
}
