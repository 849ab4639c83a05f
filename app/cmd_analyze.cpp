// `jamflow analyze`: recompute what can be recomputed from a trajectory (filled in by the dynamics module).
#include "commands.hpp"

namespace jamflow::cli {

void registerAnalyze(CLI::App&, Action&) {}

}  // namespace jamflow::cli
