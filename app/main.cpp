// jamflow command line: a thin layer over the library. Every error is one line on stderr:
// bad input → exit 2, numerical blow-up → exit 3.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <cstdio>
#include <exception>
#include <string>

#include "jamflow/config.hpp"
#include "jamflow/errors.hpp"
#include "jamflow/run.hpp"

int main(int argc, char** argv) {
  CLI::App app{"jamflow: rheology and dynamical heterogeneity of sheared frictionless beads (Lees-Edwards MD)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "jamflow 0.1.0");

  jamflow::RunOptions run;
  std::string keys_help = "Config keys (TOML [section] key = value; unknown keys are errors):\n";
  for (const auto& k : jamflow::configKeys()) keys_help += "  " + k + "\n";
  const jamflow::Config defaults;
  keys_help += fmt::format(
      "Defaults: n={} phi={} seed={} dispersity={} k={} zeta={} clip_attractive={} rate={} driving={} dt={} "
      "warmup_strain={} strain={} skin={} thermo_every={} checkpoint_every={} snapshot_every={} (strain units)\n",
      defaults.n, defaults.phi, defaults.seed, defaults.dispersity, defaults.k, defaults.zeta, defaults.clip_attractive,
      defaults.rate, defaults.driving, defaults.dt, defaults.warmup_strain, defaults.strain, defaults.skin,
      defaults.thermo_every, defaults.checkpoint_every, defaults.snapshot_every);
  auto* cmd_run = app.add_subcommand("run", "Simulate one state point and measure its rheology");
  cmd_run->footer(keys_help + "Exit codes: 0 done, 2 bad input, 3 numerical blow-up, 128+signal interrupted (resumable).");
  cmd_run->add_option("config", run.config_path, "TOML config file (omit for the built-in defaults)");
  cmd_run->add_option("-o,--output", run.output_dir, "Run directory to create")->required();
  cmd_run->add_option("--set", run.overrides, "Override a key: section.key=value (repeatable)");
  cmd_run->add_option("--threads", run.threads, "OpenMP threads (default: all cores)");
  cmd_run->add_option("--from", run.from_dir, "Start from the final state of another run directory");
  cmd_run->add_flag("--resume", run.resume, "Continue the run in DIR from its last checkpoint");
  cmd_run->add_flag("--force", run.force, "Replace the results in an existing DIR");
  cmd_run->add_flag("--quiet", run.quiet, "No progress line");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "jamflow: error: %s\n", e.what());
    return 2;
  }
  try {
    if (cmd_run->parsed()) return jamflow::runCommand(run);
  } catch (const jamflow::InputError& e) {
    std::fprintf(stderr, "jamflow: error: %s\n", e.what());
    return 2;
  } catch (const jamflow::NumericalError& e) {
    std::fprintf(stderr, "jamflow: numerical failure: %s (the last good checkpoint is kept)\n", e.what());
    return 3;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "jamflow: error: out of memory\n");
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "jamflow: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
