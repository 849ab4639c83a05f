// jamflow command line: a thin layer over the library. Every error is one line on stderr:
// bad input → exit 2, numerical blow-up → exit 3.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <new>
#include <string>

#include <unistd.h>

#include "commands.hpp"
#include "jamflow/build_info.hpp"
#include "jamflow/errors.hpp"
#include "version.hpp"

namespace {

// OpenMP threads that wait at a barrier spin before they sleep; libgomp's default spin (300000 rounds, several
// milliseconds) is harmless on dedicated cores but, when two multi-threaded processes share the cores, a
// waiting thread burns the time slice its partner needs (two 2-thread runs on 2 cores: 3.4-14x slower than
// one after the other, bench/shared-cores). 1000 rounds cost nothing measurable on dedicated cores and remove
// that loss (bench/RESULTS.md). libgomp reads GOMP_SPINCOUNT when it loads, before main, so the process
// restarts itself once with it set; a user's OMP_WAIT_POLICY or GOMP_SPINCOUNT is left alone.
void shortOpenMpSpin(char** argv) {
  if (std::getenv("GOMP_SPINCOUNT") || std::getenv("OMP_WAIT_POLICY")) return;
  if (::setenv("GOMP_SPINCOUNT", "1000", 1) != 0) return;
  ::execv("/proc/self/exe", argv);  // returns only on failure: go on with libgomp's default spin
}

// How many ranks the launcher started (mpirun / mpiexec of Open MPI or MPICH, Slurm's srun), from the
// variables each sets in every rank's environment; 1 when none is set.
int launchedRanks() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "SLURM_STEP_NUM_TASKS"}) {
    const char* v = std::getenv(name);
    if (v && std::atoi(v) > 1) return std::atoi(v);
  }
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  shortOpenMpSpin(argv);
  CLI::App app{"jamflow: rheology and dynamical heterogeneity of sheared frictionless beads (Lees-Edwards MD)"};
  app.require_subcommand(1);
  // --version: the version, the commit built, and which copy of the library (kernel width) this machine loaded.
  app.set_version_flag("--version", [] {
    return std::string("jamflow ") + jamflow::cli::version() + " (commit " + jamflow::cli::gitCommit() + ")\n" +
           "library: " + jamflow::describeBuild();
  });
  jamflow::cli::Action action;
  jamflow::cli::registerRun(app, action);
  jamflow::cli::registerAnalyze(app, action);
  jamflow::cli::registerStudy(app, action);
  jamflow::cli::registerExport(app, action);
  if (argc > 1 && argv[1][0] != '-') {
    const std::string cmd = argv[1];
    if (cmd != "run" && cmd != "analyze" && cmd != "study" && cmd != "export") {
      std::fprintf(stderr, "jamflow: error: unknown command '%s' (commands: run, analyze, study, export; see jamflow "
                   "--help)\n",
                   cmd.c_str());
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "jamflow: error: %s\n", e.what());
    return 2;
  }
  // Error paths end with std::_Exit: every result file is already synced or closed by then, and skipping the
  // atexit handlers keeps a library whose file failed mid-write (HDF5 on a full disk) from crashing at exit.
  auto fail = [](int code) {
    std::fflush(stderr);
    std::fflush(stdout);
    std::_Exit(code);
  };
  // Several ranks would each run the whole state point into the same directory: until the domain
  // decomposition runs a point over ranks (docs/parallel.md), one line instead.
  if (const int ranks = launchedRanks(); ranks > 1) {
    std::fprintf(stderr,
                 "jamflow: error: started as one of %d MPI ranks, but a state point runs in one process (the "
                 "decomposition over ranks is not available yet, docs/parallel.md); start jamflow once, with "
                 "--threads for the cores\n",
                 ranks);
    return 2;
  }
  try {
    if (action) return action();
  } catch (const jamflow::InputError& e) {
    std::fprintf(stderr, "jamflow: error: %s\n", e.what());
    fail(2);
  } catch (const jamflow::NumericalError& e) {
    std::fprintf(stderr, "jamflow: numerical failure: %s (the last good checkpoint is kept)\n", e.what());
    fail(3);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "jamflow: error: out of memory\n");
    fail(2);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "jamflow: error: %s\n", e.what());
    fail(2);
  }
  return 0;
}
