// `jamflow study`: a sweep of state points (filled in by the study module).
#include "commands.hpp"

namespace jamflow::cli {

void registerStudy(CLI::App&, Action&) {}

}  // namespace jamflow::cli
