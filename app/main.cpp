// jamflow command line: a thin layer over the library. Every error is one line on stderr:
// bad input → exit 2, numerical blow-up → exit 3.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <new>

#include "commands.hpp"
#include "jamflow/errors.hpp"

int main(int argc, char** argv) {
  CLI::App app{"jamflow: rheology and dynamical heterogeneity of sheared frictionless beads (Lees-Edwards MD)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "jamflow 0.1.0");
  jamflow::cli::Action action;
  jamflow::cli::registerRun(app, action);
  jamflow::cli::registerAnalyze(app, action);
  jamflow::cli::registerStudy(app, action);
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
  try {
    if (action) return action();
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
