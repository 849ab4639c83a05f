// `jamflow study`: a sweep of state points (options map onto jamflow::study::StudyOptions; see
// src/jamflow/study/study.hpp and docs/study.md).
#include <fmt/format.h>

#include <memory>
#include <string>

#include "commands.hpp"
#include "jamflow/errors.hpp"
#include "jamflow/study/study.hpp"
#include "launch.hpp"

#ifdef JAMFLOW_HAVE_MPI
#include "jamflow/parallel/study_ranks.hpp"
#endif

namespace jamflow::cli {

namespace {

// In this process, or, started by mpirun / srun with several ranks, over them (groups of --ranks-per-point).
int runStudy(study::StudyOptions opts) {
  if (launchedRanks() == 1) return study::studyCommand(opts);
#ifdef JAMFLOW_HAVE_MPI
  parallel::MpiStudyRanks ranks(MPI_COMM_WORLD, opts.ranks_per_point > 0 ? opts.ranks_per_point : 1);
  opts.ranks = &ranks;
  return study::studyCommand(opts);
#else
  throw InputError(fmt::format("started as one of {} MPI ranks, but this jamflow was built without MPI (install "
                               "libopenmpi-dev and rebuild); start jamflow once, with --jobs and --threads for the cores",
                               launchedRanks()));
#endif
}

}  // namespace

void registerStudy(CLI::App& app, Action& action) {
  auto opts = std::make_shared<study::StudyOptions>();
  auto* cmd = app.add_subcommand("study", "Run a grid of state points (rates x sizes x seeds), fit exponents, draw figures");
  cmd->footer(
      "STUDY.toml: a base config (the sections and keys of 'jamflow run') plus\n"
      "  [study]\n"
      "  rates = [1e-1, 1e-2, 1e-3]     shear rates (required; each (N, seed) chain runs them high -> low,\n"
      "                                 every rate starting from the previous rate's final state)\n"
      "  sizes = [4000, 1000]           particle numbers N (default: system.n)\n"
      "  seeds = [1]                    initial-condition seeds (default: system.seed)\n"
      "  strains = [2, 2, 3]            measured strain per rate, or one number (default: run.strain)\n"
      "  warmup_strains = [1, 0.5, 0.5] warm-up strain per rate, or one number (default: run.warmup_strain)\n"
      "  first_warmup_strain = 1        warm-up of each chain's first rate (random start)\n"
      "  snapshot_every = [1, 0.5, 0.2] snapshot interval per rate, or one number (default: output.snapshot_every)\n"
      "  [study.fit]  S = [lo, hi] ...  rate windows of the power-law fits (S P T tau D xi l_c), min_points\n"
      "  [study.fss]  a_range, b_range, bootstrap, rates = [lo, hi]   finite-size-scaling collapse settings\n"
      "  [study.collapse]  cv_floor, h_floor                          C_V and H(r) collapse floors\n"
      "Outputs in DIR: one run directory per point (DIR/N<n>_seed<s>/rate<r>), summary.csv, exponents.json,\n"
      "figures/fig1..fig5 (.png, .pdf; needs python3 with matplotlib). See docs/study.md.\n"
      "Exit codes: 0 done, 2 bad input, 3 a chain stopped on a numerical failure, 128+signal interrupted\n"
      "(resumable with --resume).\n"
      "Over MPI: mpirun -np R jamflow study STUDY.toml -o DIR --ranks-per-point K runs R/K chains at once, each point\n"
      "on K ranks (examples/slurm/study.sbatch).");
  cmd->add_option("study", opts->study_path, "Study TOML file")->required();
  cmd->add_option("-o,--output", opts->output_dir, "Study directory")->required();
  auto jobs = std::make_shared<std::string>("auto");
  cmd->add_option("--jobs", *jobs,
                  "Chains run at once: 'auto' (one core per chain while chains wait, spare cores to the running "
                  "points that gain from them) or a number J (each on threads/J threads)")
      ->capture_default_str();
  cmd->add_option("--threads", opts->threads,
                  "Total OpenMP threads (default: all cores); under mpirun, threads per rank (default: the machine's "
                  "cores shared among its ranks)");
  cmd->add_option("--ranks-per-point", opts->ranks_per_point,
                  "Under mpirun -np R: K ranks step each point, R/K chains run at once (R a multiple of K; default 1; "
                  "docs/parallel.md)")
      ->check(CLI::Range(1, 1 << 20));
  cmd->add_flag("--resume", opts->resume, "Continue the study in DIR: keep finished points, resume partial ones");
  cmd->add_flag("--dry-run", opts->dry_run,
                "Print every point with its steps, particle-steps and an estimated wall time; run nothing");
  cmd->add_option("--speed", opts->speed_ns,
                  "With --dry-run: assume this many ns per particle-step instead of measuring");
  cmd->add_flag("--analyze-only", opts->analyze_only,
                "Analyse the finished points of an existing DIR (summary.csv, exponents.json, figures); run nothing");
  cmd->add_flag("--no-figures", opts->no_figures, "Do not run scripts/figures.py at the end");
  cmd->add_option("--figures-script", opts->figures_script, "Path of figures.py (default: found next to the build)");
  cmd->add_flag("--quiet", opts->quiet, "No progress output");
  cmd->callback([opts, jobs, &action] {
    if (*jobs == "auto") {
      opts->jobs = 0;
    } else {
      std::size_t used = 0;
      int j = 0;
      try {
        j = std::stoi(*jobs, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != jobs->size() || j < 1) throw CLI::ValidationError("--jobs", "must be 'auto' or a number >= 1, not '" + *jobs + "'");
      opts->jobs = j;
    }
    action = [opts] { return runStudy(*opts); };
  });
}

}  // namespace jamflow::cli
