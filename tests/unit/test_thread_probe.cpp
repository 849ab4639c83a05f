// ThreadProbe (thread_probe.hpp) against step times with a known answer: a machine whose step time on t
// threads is given, the probe must keep the fewest threads within 5 % of the fastest, try the most threads
// first, repeat after kReprobeSeconds of stepping and follow a new budget.
#include <gtest/gtest.h>

#include <functional>
#include <map>

#include "jamflow/thread_probe.hpp"

using jamflow::ThreadProbe;

namespace {
// Steps until the probe ends (at most `limit`), each as long as `step_time(threads)`; counts the steps per count.
std::map<int, int> stepUntilChosen(ThreadProbe& probe, const std::function<double(int)>& step_time, int limit = 100000) {
  std::map<int, int> steps;
  const int before = probe.probesDone();
  for (int k = 0; k < limit && probe.probesDone() == before; ++k) {
    ++steps[probe.threads()];
    probe.stepTook(step_time(probe.threads()));
  }
  return steps;
}
}  // namespace

TEST(ThreadProbe, KeepsTheCountThatPays) {
  ThreadProbe probe(2);
  EXPECT_TRUE(probe.probing());
  EXPECT_EQ(probe.threads(), 2);  // the most first
  // 2 threads take 0.6 of one thread's time (a 1.67x speed-up).
  const auto steps = stepUntilChosen(probe, [](int t) { return t == 1 ? 1e-3 : 0.6e-3; });
  EXPECT_FALSE(probe.probing());
  EXPECT_EQ(probe.threads(), 2);
  ASSERT_EQ(probe.lastSpeedups().size(), 2u);
  EXPECT_NEAR(probe.lastSpeedups()[1], 1.0 / 0.6, 1e-12);
  // Each window is at least kWindowSteps counted steps and kWindowSeconds long; two rounds.
  EXPECT_GE(steps.at(1), 2 * (ThreadProbe::kWindowSteps + 1));
  EXPECT_GE(steps.at(1) * 1e-3, 2 * ThreadProbe::kWindowSeconds);
  EXPECT_GE(steps.at(2) * 0.6e-3, 2 * ThreadProbe::kWindowSeconds);
}

TEST(ThreadProbe, RunsOneThreadWhereASecondLosesOrGainsUnderFivePercent) {
  for (double two : {1.08e-3, 0.97e-3}) {  // 0.93x and 1.03x
    ThreadProbe probe(2);
    stepUntilChosen(probe, [&](int t) { return t == 1 ? 1e-3 : two; });
    EXPECT_EQ(probe.threads(), 1) << "2 threads at " << 1e-3 / two << "x";
  }
}

TEST(ThreadProbe, MedianIgnoresRareSlowSteps) {
  // Every 10th step is 50x slower on one thread (a list build, say): the median still sees 1 thread as faster.
  ThreadProbe probe(2);
  int k = 0;
  stepUntilChosen(probe, [&](int t) { return t == 1 ? (++k % 10 == 0 ? 50e-3 : 1e-3) : 1.2e-3; });
  EXPECT_EQ(probe.threads(), 1);
}

TEST(ThreadProbe, CandidatesArePowersOfTwoAndTheMost) {
  ThreadProbe probe(6);
  EXPECT_EQ(probe.candidates(), (std::vector<int>{1, 2, 4, 6}));
  // Speed-up t / (1 + (t - 1) / 8): 4 threads are within 5 % of 6? 2.91 vs 3.69: no, 6 is the pick.
  stepUntilChosen(probe, [](int t) { return (1.0 + (t - 1) / 8.0) / t * 1e-3; });
  EXPECT_EQ(probe.threads(), 6);
  // Saturating at 2: 4 and 6 are no faster than 2, so 2 is kept.
  probe.setMost(6);
  stepUntilChosen(probe, [](int t) { return t == 1 ? 1e-3 : 0.5e-3; });
  EXPECT_EQ(probe.threads(), 2);
}

TEST(ThreadProbe, ProbesAgainAfterItsIntervalAndFollowsTheMachine) {
  ThreadProbe probe(2);
  stepUntilChosen(probe, [](int t) { return t == 1 ? 1e-3 : 0.5e-3; });
  ASSERT_EQ(probe.threads(), 2);
  // Just under the interval: no new probe.
  const int steps_before = static_cast<int>(ThreadProbe::kReprobeSeconds / 0.5e-3) - 10;
  for (int k = 0; k < steps_before; ++k) probe.stepTook(0.5e-3);
  EXPECT_FALSE(probe.probing());
  for (int k = 0; k < 20; ++k) probe.stepTook(0.5e-3);
  EXPECT_TRUE(probe.probing());
  // The machine changed: a second thread no longer pays.
  stepUntilChosen(probe, [](int t) { return t == 1 ? 1e-3 : 1.1e-3; });
  EXPECT_EQ(probe.threads(), 1);
  EXPECT_EQ(probe.probesDone(), 2);
}

TEST(ThreadProbe, ABudgetChangedMidProbeStartsAgainWithinIt) {
  ThreadProbe probe(4);
  for (int k = 0; k < 30; ++k) probe.stepTook(1e-3);  // part of the first windows
  ASSERT_TRUE(probe.probing());
  probe.setMost(2);  // shrinks: the next step is within it, and the probe starts over on {1, 2}
  EXPECT_TRUE(probe.probing());
  EXPECT_LE(probe.threads(), 2);
  EXPECT_EQ(probe.candidates(), (std::vector<int>{1, 2}));
  const auto steps = stepUntilChosen(probe, [](int t) { return t == 1 ? 1e-3 : 0.5e-3; });
  EXPECT_EQ(steps.count(4), 0u);
  EXPECT_EQ(probe.threads(), 2);
  EXPECT_EQ(probe.probesDone(), 1);
}

TEST(ThreadProbe, OneAllowedThreadNeverProbes) {
  ThreadProbe probe(1);
  EXPECT_FALSE(probe.probing());
  EXPECT_EQ(probe.threads(), 1);
  for (int k = 0; k < 1000; ++k) probe.stepTook(1.0);
  EXPECT_EQ(probe.threads(), 1);
  EXPECT_EQ(probe.probesDone(), 0);
  // A budget that grows starts a probe; one that shrinks below the choice caps it at once.
  probe.setMost(2);
  EXPECT_TRUE(probe.probing());
  EXPECT_EQ(probe.threads(), 2);  // a grown budget is used at once
  stepUntilChosen(probe, [](int t) { return t == 1 ? 1e-3 : 0.5e-3; });
  EXPECT_EQ(probe.threads(), 2);
  probe.setMost(1);
  EXPECT_FALSE(probe.probing());
  EXPECT_EQ(probe.threads(), 1);
}
