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
#include "launch.hpp"
#include "version.hpp"

#ifdef JAMFLOW_HAVE_MPI
#include <mpi.h>
#endif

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

#ifdef JAMFLOW_HAVE_MPI
// MPI for the process's life when it is one of several ranks (mpirun -np R jamflow run ...).
struct MpiScope {
  bool on = false;
  MpiScope(bool needed, int& argc, char**& argv) : on(needed) {
    int provided = 0;  // OpenMP threads run between MPI calls, which only the main thread makes
    if (on) MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided);
  }
  ~MpiScope() { finish(); }
  void finish() {
    if (on) MPI_Finalize();
    on = false;
  }
  MpiScope(const MpiScope&) = delete;
  MpiScope& operator=(const MpiScope&) = delete;
};
#endif

}  // namespace

int main(int argc, char** argv) {
  shortOpenMpSpin(argv);
  using jamflow::cli::launchedRank;
  using jamflow::cli::launchedRanks;
  const int ranks = launchedRanks();
  // One line per failure: with several ranks, rank 0 says it (the others fail alike, or agreed to stop).
  const bool speaks = launchedRank() == 0;
  // `run` and `study` run over ranks; the other commands are refused below.
  const bool over_ranks = argc > 1 && (std::string(argv[1]) == "run" || std::string(argv[1]) == "study");
#ifdef JAMFLOW_HAVE_MPI
  MpiScope mpi(ranks > 1 && over_ranks, argc, argv);
  if (mpi.on) {
    // A launcher that started R processes without connecting them (srun without its PMIx plugin: each process
    // is an MPI world of one) would have R ranks each run the whole point into one directory.
    int world = 0;
    MPI_Comm_size(MPI_COMM_WORLD, &world);
    if (world != ranks) {
      if (speaks)
        std::fprintf(stderr,
                     "jamflow: error: the launcher started %d processes but MPI connects %d of them (under Slurm: "
                     "srun --mpi=pmix, or MpiDefault=pmix)\n",
                     ranks, world);
      mpi.finish();
      return 2;
    }
  }
#endif
  CLI::App app{"jamflow: rheology and dynamical heterogeneity of sheared frictionless beads (Lees-Edwards MD)"};
  app.require_subcommand(1);
  // --version: the version, the commit built, and which copy of the library (kernel width) this machine loaded.
  app.set_version_flag("--version", [] {
    return std::string("jamflow ") + jamflow::cli::version() + " (commit " + jamflow::cli::gitCommit() + ")\n" +
           "library: " + jamflow::describeBuild() +
#ifdef JAMFLOW_HAVE_MPI
           "\nmpi: built with MPI (mpirun -np R jamflow run: one state point over R ranks; jamflow study "
           "--ranks-per-point K: R/K points at once)";
#else
           "\nmpi: built without MPI";
#endif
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
  auto fail = [&](int code) {
    std::fflush(stderr);
    std::fflush(stdout);
#ifdef JAMFLOW_HAVE_MPI
    mpi.finish();
#endif
    std::_Exit(code);
  };
  // Several ranks run one state point (jamflow run) or a study's points; the other commands would each do the
  // whole work into the same directory.
  if (ranks > 1 && !over_ranks) {
    if (speaks)
      std::fprintf(stderr,
                   "jamflow: error: started as one of %d MPI ranks: only 'jamflow run' and 'jamflow study' run over "
                   "ranks (docs/parallel.md); start this command once, with --threads for the cores\n",
                   ranks);
    return 2;
  }
  try {
    if (action) return action();
  } catch (const jamflow::InputError& e) {
    if (speaks) std::fprintf(stderr, "jamflow: error: %s\n", e.what());
    fail(2);
  } catch (const jamflow::NumericalError& e) {
    if (speaks) std::fprintf(stderr, "jamflow: numerical failure: %s (the last good checkpoint is kept)\n", e.what());
    fail(3);
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "jamflow: error: out of memory\n");
    fail(2);
  } catch (const std::exception& e) {
    if (speaks) std::fprintf(stderr, "jamflow: error: %s\n", e.what());
    fail(2);
  }
  return 0;
}
