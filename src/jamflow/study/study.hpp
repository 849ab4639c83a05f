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
//
// Over MPI ranks (mpirun -np R jamflow study … --ranks-per-point K; docs/parallel.md): the ranks form R/K groups
// of K. The chains, longest first, go to the group with the least work so far (a fixed assignment: no rank
// has to answer requests while it steps); each group runs its chains one point at a time over its K ranks
// (K = 1: an ordinary run in each rank). Rank 0 of the world holds the study directory, and it alone writes
// the study's files and analyses at the end; the first rank of each group writes its points.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace jamflow {
struct RunOptions;
}

namespace jamflow::study {

// The ranks a study runs over (parallel/study_ranks.hpp implements it with MPI). Each call is collective over
// the ranks it names, in the same order on each.
class StudyRanks {
 public:
  virtual ~StudyRanks() = default;
  virtual int rank() const = 0;  // in the world; rank 0 holds the study directory
  virtual int size() const = 0;
  virtual int groups() const = 0;
  virtual int group() const = 0;
  virtual int ranksPerGroup() const = 0;
  virtual bool leadsGroup() const = 0;  // the group's first rank: writes its points
  virtual int ranksHere() const = 0;    // ranks on this machine (they share its cores)
  // All ranks: "" when every rank passed "", else the error of the lowest rank that did not.
  virtual std::string firstFailure(const std::string& error) = 0;
  // The group's ranks: every rank gets the group leader's values.
  virtual void shareInGroup(std::vector<std::int64_t>& values) = 0;
  // All ranks, each idle one sleeping until the last arrives: element-wise sums, or maxima.
  virtual void combine(std::vector<std::int64_t>& values, bool maxima) = 0;
  // All ranks: world rank 0 gets every rank's text, in rank order; the others "".
  virtual std::string gatherText(const std::string& mine) = 0;
  // The group's ranks: one point over them (a distributed run when K > 1). A failure after the ranks began
  // stepping together ends the whole job (its checkpoints are kept: --resume).
  virtual int runPoint(const RunOptions& ro) = 0;
};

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
  int ranks_per_point = 0;     // --ranks-per-point (0: not given; 1 under mpirun)
  StudyRanks* ranks = nullptr;  // set when started as several MPI ranks
};

int studyCommand(const StudyOptions& opts);

// Path of scripts/figures.py ("" when not found).
std::string findFiguresScript(const std::string& hint);

}  // namespace jamflow::study
