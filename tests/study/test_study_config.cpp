// Study TOML parsing: the grid, chains, budgets, and every error being one clear InputError.
#include <gtest/gtest.h>

#include <string>

#include "jamflow/errors.hpp"
#include "jamflow/study/study_config.hpp"

using namespace jamflow::study;

namespace {

std::string errorOf(const std::string& text) {
  try {
    parseStudy(text, "s.toml");
  } catch (const jamflow::InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(StudyConfig, GridChainsAndBudgets) {
  const StudySpec s = parseStudy(R"(
[system]
phi = 0.64
[run]
dt = 0.02
[study]
rates = [1e-3, 1e-1, 1e-2]     # any order
sizes = [1000, 500]
seeds = [1, 2]
strains = [3, 1, 2]            # aligned with rates as given
warmup_strains = 0.5
first_warmup_strain = 1.5
[study.fit]
D = [1e-4, 1e-3]
[study.fss]
bootstrap = 10
b_range = [1, 6]
)",
                                 "s.toml");
  ASSERT_EQ(s.rates.size(), 3u);
  EXPECT_DOUBLE_EQ(s.rates[0], 1e-1);
  EXPECT_DOUBLE_EQ(s.rates[2], 1e-3);
  ASSERT_EQ(s.points.size(), 12u);
  ASSERT_EQ(s.chains.size(), 4u);
  EXPECT_EQ(s.chains[0].n, 1000);
  EXPECT_EQ(s.chains[1].seed, 2);
  const StudyPoint& first = s.points[static_cast<std::size_t>(s.chains[0].points[0])];
  const StudyPoint& last = s.points[static_cast<std::size_t>(s.chains[0].points[2])];
  EXPECT_EQ(first.dir, "N1000_seed1/rate1e-01");
  EXPECT_EQ(first.from_dir, "");
  EXPECT_DOUBLE_EQ(first.warmup_strain, 1.5);
  EXPECT_DOUBLE_EQ(first.strain, 1.0);
  EXPECT_EQ(last.dir, "N1000_seed1/rate1e-03");
  EXPECT_EQ(last.from_dir, "N1000_seed1/rate1e-02");
  EXPECT_DOUBLE_EQ(last.strain, 3.0);
  EXPECT_DOUBLE_EQ(last.warmup_strain, 0.5);
  EXPECT_EQ(last.config.n, 1000);
  EXPECT_DOUBLE_EQ(last.config.rate, 1e-3);
  EXPECT_DOUBLE_EQ(last.config.phi, 0.64);
  EXPECT_EQ(last.steps(), static_cast<std::int64_t>(3.5 / (1e-3 * 0.02) + 0.5));
  EXPECT_DOUBLE_EQ(s.fit_ranges.at("D").hi, 1e-3);
  EXPECT_EQ(s.fss_bootstrap, 10);
  EXPECT_DOUBLE_EQ(s.fss_b_lo, 1.0);
}

TEST(StudyConfig, DefaultsFromTheBase) {
  const StudySpec s = parseStudy("[system]\nn = 600\nseed = 4\n[run]\nstrain = 0.7\n[study]\nrates = [0.05]\n", "s.toml");
  ASSERT_EQ(s.points.size(), 1u);
  EXPECT_EQ(s.points[0].n, 600);
  EXPECT_EQ(s.points[0].seed, 4);
  EXPECT_DOUBLE_EQ(s.points[0].strain, 0.7);
  EXPECT_EQ(s.points[0].dir, "N600_seed4/rate5e-02");
}

TEST(StudyConfig, RateLabels) {
  EXPECT_EQ(rateLabel(1e-2), "1e-02");
  EXPECT_EQ(rateLabel(2.5e-3), "2.5e-03");
  EXPECT_EQ(rateLabel(0.1), "1e-01");
  EXPECT_EQ(rateLabel(3e-6), "3e-06");
}

TEST(StudyConfig, EmptyGridIsAnError) {
  EXPECT_NE(errorOf("[study]\nrates = []\nsizes = [500]\n").find("study.rates is empty"), std::string::npos);
  EXPECT_NE(errorOf("[study]\nrates = [0.1]\nsizes = []\n").find("study.sizes is empty"), std::string::npos);
  EXPECT_NE(errorOf("[study]\nrates = [0.1]\nsizes = [500]\nseeds = []\n").find("study.seeds is empty"),
            std::string::npos);
  EXPECT_NE(errorOf("[study]\nsizes = [500]\n").find("needs rates"), std::string::npos);
  EXPECT_NE(errorOf("[system]\nn = 500\n").find("no [study] table"), std::string::npos);
}

TEST(StudyConfig, BadValuesNameTheKeyAndLine) {
  const std::string typo = errorOf("[study]\nrates = [0.1]\nsizes = [500]\nstrain = [1]\n");
  EXPECT_NE(typo.find("s.toml:4"), std::string::npos) << typo;
  EXPECT_NE(typo.find("unknown key 'study.strain'"), std::string::npos) << typo;
  EXPECT_NE(typo.find("did you mean 'strains'"), std::string::npos) << typo;
  EXPECT_NE(errorOf("[study]\nrates = [0.1, -1]\nsizes = [500]\n").find("must be > 0"), std::string::npos);
  EXPECT_NE(errorOf("[study]\nrates = [0.1, 0.1]\nsizes = [500]\n").find("twice"), std::string::npos);
  EXPECT_NE(errorOf("[study]\nrates = 0.1\nsizes = [500]\n").find("array of numbers"), std::string::npos);
  EXPECT_NE(errorOf("[study]\nrates = [0.1]\nsizes = [500.5]\n").find("integers"), std::string::npos);
  EXPECT_NE(errorOf("[study]\nrates = [0.1]\nsizes = [1]\n").find("need N >= 2"), std::string::npos);
  EXPECT_NE(errorOf("[study]\nrates = [0.1, 0.01]\nsizes = [500]\nstrains = [1, 2, 3]\n").find("has 3 entries but rates has 2"),
            std::string::npos);
  EXPECT_NE(errorOf("[study]\nrates = [0.1]\nsizes = [500]\nstrains = [0]\n").find("must be > 0"), std::string::npos);
  EXPECT_NE(errorOf("[study]\nrates = [0.1]\nsizes = [500]\n[study.fit]\nS = [1e-2]\n").find("[lo, hi]"),
            std::string::npos);
  EXPECT_NE(errorOf("[study]\nrates = [0.1]\nsizes = [500]\n[study.fss]\nboot = 3\n").find("study.fss.boot"),
            std::string::npos);
  EXPECT_NE(errorOf("[study]\nrates = [0.1]\nsizes = [500]\n[study.collapse]\ncv_floor = 2\n").find("(0, 1)"),
            std::string::npos);
  EXPECT_NE(errorOf("[study\nrates = [0.1]\n").find("malformed TOML"), std::string::npos);
}

TEST(StudyConfig, BaseConfigErrorsKeepTheirLineNumbers) {
  // The [study] lines are blanked before the base is parsed, so base errors point at the right line.
  const std::string e = errorOf("[study]\nrates = [\n  0.1,\n  0.01,\n]\nsizes = [500]\n[system]\nphii = 0.6\n");
  EXPECT_NE(e.find("s.toml:8"), std::string::npos) << e;
  EXPECT_NE(e.find("system.phii"), std::string::npos) << e;
}

TEST(StudyConfig, GridKeysMayNotAlsoBeInTheBase) {
  EXPECT_NE(errorOf("[system]\nn = 500\n[study]\nrates = [0.1]\nsizes = [500]\n").find("system.n is set per point"),
            std::string::npos);
  EXPECT_NE(errorOf("[shear]\nrate = 0.1\n[study]\nrates = [0.1]\nsizes = [500]\n").find("shear.rate"),
            std::string::npos);
  EXPECT_NE(errorOf("[system]\nseed = 3\n[study]\nrates = [0.1]\nsizes = [500]\nseeds = [1]\n").find("system.seed"),
            std::string::npos);
  EXPECT_NE(errorOf("[run]\nstrain = 3\n[study]\nrates = [0.1]\nsizes = [500]\nstrains = 2\n").find("run.strain"),
            std::string::npos);
}

TEST(StudyConfig, EveryPointIsValidatedUpFront) {
  // N = 20 gives a box too small for the neighbour search: the error names the point.
  const std::string e = errorOf("[study]\nrates = [0.1]\nsizes = [500, 20]\n");
  EXPECT_NE(e.find("point N20_seed1/rate1e-01"), std::string::npos) << e;
  EXPECT_NE(e.find("too small"), std::string::npos) << e;
  // thermo_every shorter than one step at the highest rate.
  const std::string t = errorOf("[output]\nthermo_every = 1e-5\n[study]\nrates = [1e-4, 0.1]\nsizes = [500]\n");
  EXPECT_NE(t.find("rate1e-01"), std::string::npos) << t;
}

TEST(StudyConfig, LowestRatePerSizeAndMainSize) {
  const StudySpec s = parseStudy(R"(
[study]
rates = [1e-1, 1e-2, 1e-3, 1e-4]
sizes = [8000, 1000]
lowest_rates = [1e-2, 1e-4]
main_size = 8000
)",
                                 "s.toml");
  ASSERT_EQ(s.chains.size(), 2u);
  ASSERT_EQ(s.chains[0].points.size(), 2u);  // N = 8000: 1e-1, 1e-2
  ASSERT_EQ(s.chains[1].points.size(), 4u);  // N = 1000: all four
  EXPECT_EQ(s.main_size, 8000);
  const StudyPoint& small_last = s.points[static_cast<std::size_t>(s.chains[1].points[3])];
  EXPECT_EQ(small_last.dir, "N1000_seed1/rate1e-04");
  EXPECT_EQ(small_last.from_dir, "N1000_seed1/rate1e-03");
  EXPECT_EQ(small_last.position, 3);
  EXPECT_EQ(s.points[static_cast<std::size_t>(s.chains[1].points[0])].from_dir, "");
  EXPECT_NE(errorOf("[study]\nrates = [1e-1]\nsizes = [1000, 500]\nlowest_rates = [1e-1]\n").find("one per size"),
            std::string::npos);
  EXPECT_NE(errorOf("[study]\nrates = [1e-1]\nsizes = [1000]\nlowest_rates = 1e-0\n").find("has no rate"),
            std::string::npos);
  EXPECT_NE(errorOf("[study]\nrates = [1e-1]\nsizes = [1000]\nmain_size = 500\n").find("not one of"),
            std::string::npos);
}
