// `jamflow run`: one state point (options map onto jamflow::RunOptions).
#include <fmt/format.h>

#include <memory>
#include <string>
#include <utility>

#include "commands.hpp"
#include "jamflow/config.hpp"
#include "jamflow/errors.hpp"
#include "jamflow/run.hpp"
#include "launch.hpp"

#ifdef JAMFLOW_HAVE_MPI
#include "jamflow/parallel/distributed_run.hpp"
#endif

namespace jamflow::cli {

namespace {

// One state point: in this process, or, started by mpirun / srun with several ranks, over them.
int runPoint(RunOptions opts, const std::string& grid) {
  if (launchedRanks() == 1) {
    if (!grid.empty()) throw InputError("--grid applies to a run over MPI ranks (mpirun -np R jamflow run ...)");
    return runCommand(opts);
  }
#ifdef JAMFLOW_HAVE_MPI
  return parallel::runOverRanks(MPI_COMM_WORLD, std::move(opts), grid);
#else
  throw InputError(fmt::format("started as one of {} MPI ranks, but this jamflow was built without MPI (install "
                               "libopenmpi-dev and rebuild); start jamflow once, with --threads for the cores",
                               launchedRanks()));
#endif
}

}  // namespace

void registerRun(CLI::App& app, Action& action) {
  auto run = std::make_shared<RunOptions>();
  auto grid = std::make_shared<std::string>();
  const std::string keys_help =
      "Config keys (TOML [section] key = value, or --set section.key=value; unknown keys are errors):\n" +
      configKeysHelp();
  auto* cmd = app.add_subcommand("run", "Simulate one state point and measure its rheology");
  cmd->footer(keys_help +
              "Exit codes: 0 done, 2 bad input, 3 numerical blow-up, 128+signal interrupted (resumable).");
  cmd->add_option("config", run->config_path, "TOML config file (omit for the built-in defaults)");
  cmd->add_option("-o,--output", run->output_dir, "Run directory to create")->required();
  cmd->add_option("--set", run->overrides, "Override a key: section.key=value (repeatable)");
  cmd->add_option("--threads", run->threads,
                  "OpenMP threads (default: OMP_NUM_THREADS, else measured: the fewest that step fastest, tried now "
                  "and every 5 minutes; over MPI ranks as many as pay at this N)");
  cmd->add_option("--from", run->from_dir,
                  "Start from the final state of another run directory, or from a LAMMPS data file (atom_style "
                  "sphere) or a GSD frame, which then define N, L and the diameters (docs/interchange.md)");
  cmd->add_option("--frame", run->from_frame, "With --from FILE.gsd: the frame to start from (default the last)");
  cmd->add_flag("--resume", run->resume, "Continue the run in DIR from its last checkpoint");
  cmd->add_flag("--force", run->force, "Replace the results in an existing DIR");
  cmd->add_flag("--quiet", run->quiet, "No progress line");
  cmd->add_option("--grid", *grid,
                  "Under mpirun -np R: the processor grid PXxPYxPZ (PX PY PZ = R; default: the least halo, "
                  "docs/parallel.md)");
  cmd->callback([run, grid, &action] { action = [run, grid] { return runPoint(*run, *grid); }; });
}

}  // namespace jamflow::cli
