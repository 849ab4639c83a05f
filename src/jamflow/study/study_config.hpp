// Study description: a base run config (the same [system] [contact] [shear] [run] [output] sections and keys as
// `jamflow run`) plus a [study] table that spans the grid of state points.
//
//   [study]
//   rates  = [1e-1, 1e-2, 1e-3]      # required, shear rates (any order; each chain runs them high → low)
//   sizes  = [4000, 1000]            # N values (default: [system] n)
//   seeds  = [1, 2]                  # initial-condition seeds (default: [system] seed)
//   strains = [2, 2, 3]              # measured strain per rate (number or one per rate; default run.strain)
//   warmup_strains = [1, 0.5, 0.5]   # warm-up strain per rate (number or one per rate; default run.warmup_strain)
//   first_warmup_strain = 1.0        # warm-up of a chain's first (highest) rate, which starts from a random
//                                    # packing (default: that rate's warm-up)
//   snapshot_every = [1, 0.5, 0.2]   # trajectory/H(r)/m_i snapshot interval per rate (strain; number or one
//                                    # per rate; default output.snapshot_every)
//   lowest_rates = [1e-4, 1e-5]      # per size (or one number): that size runs only rates >= this (default all)
//   main_size = 80000                # the size of the rate exponents (default: the size with the most rates)
//   [study.fit]                      # optional rate windows [lo, hi] of the power-law fits, and their minimum
//   S = [1e-3, 1e-1]                 #   sub-window (keys S P T tau D xi xi_k chi_m l_c; min_points)
//   [study.fss]                      # optional finite-size-scaling search ranges and bootstrap size
//   a_range = [-2, 8]  b_range = [0, 8]  bootstrap = 200  rates = [lo, hi]
//   [study.collapse]                 # optional floors of the C_V and H collapses (fraction of the maximum)
//   cv_floor = 0.05  h_floor = 0.05
//
// system.n / system.seed / shear.rate may not be set in the base when sizes / seeds / rates set them, and
// run.strain / run.warmup_strain / output.snapshot_every not when strains / warmup_strains / snapshot_every do
// (one source for every value).
// Every point's config is validated up front, so a bad grid fails before anything runs.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "jamflow/config.hpp"

namespace jamflow::study {

struct StudyPoint {
  std::int64_t n = 0;
  std::int64_t seed = 0;
  double rate = 0;
  double warmup_strain = 0;
  double strain = 0;
  int chain = 0;           // index into StudySpec::chains
  int position = 0;        // position in the chain (0 = highest rate, random start)
  std::string dir;         // relative to the study directory, e.g. "N4000_seed1/rate1e-02"
  std::string from_dir;    // relative directory of the previous rate ("" for the first)
  std::vector<std::string> overrides;  // section.key=value applied to the base config
  Config config;           // resolved
  std::int64_t steps() const;
  double particleSteps() const { return static_cast<double>(steps()) * static_cast<double>(n); }
};

struct StudyChain {
  std::int64_t n = 0;
  std::int64_t seed = 0;
  std::vector<int> points;  // indices into StudySpec::points, high rate → low rate
};

struct FitRange {
  double lo = 0.0;
  double hi = std::numeric_limits<double>::infinity();
};

struct StudySpec {
  std::string origin;
  std::string text;       // the study file as given
  Config base;            // base config (defaults where unset)
  std::string base_toml;  // base.toToml()
  std::vector<double> rates;  // descending
  std::vector<std::int64_t> sizes;
  std::vector<std::int64_t> seeds;
  std::int64_t main_size = 0;  // 0: the size with the most rates
  std::map<std::string, FitRange> fit_ranges;  // by quantity: S P T tau D xi l_c
  int fit_min_points = 3;
  double fss_a_lo = -2.0, fss_a_hi = 8.0, fss_b_lo = 0.0, fss_b_hi = 8.0;
  int fss_bootstrap = 200;
  FitRange fss_rates;
  double cv_floor = 0.05, h_floor = 0.05;
  std::vector<StudyPoint> points;
  std::vector<StudyChain> chains;
};

// Parse a study file / text; throws InputError (with file and line where known) on any problem.
StudySpec loadStudyFile(const std::string& path);
StudySpec parseStudy(const std::string& text, const std::string& origin);

// "1e-02", "2.5e-03": the rate as it appears in point directory names.
std::string rateLabel(double rate);

}  // namespace jamflow::study
