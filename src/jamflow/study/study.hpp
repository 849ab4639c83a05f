// `jamflow study`: runs every state point of a study (study_config.hpp) as an ordinary run directory, then
// analyses them (analysis.hpp) and draws the figures (scripts/figures.py).
//
//   DIR/study.toml            the study file as given (latest invocation)
//   DIR/base-config.toml      the resolved base config that every point's config is derived from
//   DIR/N<n>_seed<s>/rate<r>/ one `jamflow run` directory per point (inspect or resume it alone)
//   DIR/summary.csv           one row per finished point
//   DIR/exponents.json        power-law and finite-size-scaling exponents with errors, windows and methods
//   DIR/figures/fig1..fig5    .png and .pdf (when python3 with matplotlib is available)
//
// Execution: each (N, seed) is a chain, run from the highest rate to the lowest, every point after the first
// starting (--from) from the previous point's final state. Chains are independent and run longest first:
// --jobs auto (the default) shares the cores as scheduler.hpp says (one thread per chain while chains wait,
// spare cores to the running points that gain from them); --jobs J runs J at once, each on threads/J threads. A finished point (summary.json present) is skipped
// (or extended when the study now asks for a longer strain); a partial point resumes from its checkpoint; a
// point directory without any checkpoint restarts. SIGINT/SIGTERM: the running points write checkpoints and
// the study stops with exit code 128+signal; rerun with --resume to continue.
#pragma once

#include <string>

namespace jamflow::study {

struct StudyOptions {
  std::string study_path;
  std::string output_dir;
  int jobs = 0;             // 0: auto (study/scheduler.hpp)
  int threads = 0;          // total OpenMP threads (0: all)
  bool resume = false;
  bool dry_run = false;
  bool no_figures = false;
  bool analyze_only = false;  // analyse the finished points of an existing DIR, run nothing
  bool quiet = false;
  double speed_ns = 0.0;    // dry run: assumed ns per particle-step (0: measure)
  std::string figures_script;  // "" : located next to the executable (../scripts/figures.py) or $JAMFLOW_FIGURES
};

int studyCommand(const StudyOptions& opts);

// Path of scripts/figures.py ("" when not found).
std::string findFiguresScript(const std::string& hint);

}  // namespace jamflow::study
