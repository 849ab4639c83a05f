// `jamflow analyze`: recompute H(r), m_i pictures and ξ from a run's trajectory (options map onto
// jamflow::analysis::AnalyzeOptions; behaviour documented in src/jamflow/analysis/analyze.hpp).
#include <memory>

#include "commands.hpp"
#include "jamflow/analysis/analyze.hpp"

namespace jamflow::cli {

void registerAnalyze(CLI::App& app, Action& action) {
  auto opts = std::make_shared<analysis::AnalyzeOptions>();
  auto* cmd = app.add_subcommand("analyze", "Recompute H(r), xi and snapshot pictures from a trajectory");
  cmd->footer(
      "Reads DIR/trajectory.h5 (or a trajectory file) and writes hr.csv, frame_NNNN.png and analysis.json: into DIR "
      "when it is a jamflow run directory (nothing else there is touched), else into -o OUT or '<source>-analysis'.\n"
      "Exit codes: 0 done, 2 bad input (missing or corrupt trajectory).");
  cmd->add_option("dir", opts->source, "Run directory (or an H5MD trajectory file)")->required();
  cmd->add_option("-o,--output", opts->output, "Write into this (new or earlier analyze) directory instead");
  cmd->add_option("--pictures", opts->pictures, "Snapshot pictures to write, evenly spaced (default 8)");
  cmd->add_flag("--all-frames", opts->all_frames, "Use warm-up frames too");
  cmd->add_flag("--quiet", opts->quiet, "No summary line");
  cmd->callback([opts, &action] { action = [opts] { return analysis::analyzeCommand(*opts); }; });
}

}  // namespace jamflow::cli
