// Subcommand registration: each command lives in its own file and, when parsed, sets `action`.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace jamflow::cli {

using Action = std::function<int()>;

void registerRun(CLI::App& app, Action& action);
void registerAnalyze(CLI::App& app, Action& action);
void registerStudy(CLI::App& app, Action& action);
void registerExport(CLI::App& app, Action& action);

}  // namespace jamflow::cli
