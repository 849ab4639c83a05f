// `jamflow export`: one trajectory frame in another tool's format (options map onto jamflow::ExportOptions;
// formats and conventions in src/jamflow/interchange.hpp and docs/interchange.md).
#include <memory>

#include "commands.hpp"
#include "jamflow/interchange.hpp"

namespace jamflow::cli {

void registerExport(CLI::App& app, Action& action) {
  auto opts = std::make_shared<ExportOptions>();
  auto* cmd = app.add_subcommand("export", "Write a trajectory frame as GSD, LAMMPS data or dump, or extended XYZ");
  cmd->footer(
      "Reads frame K of DIR/trajectory.h5 (or of a trajectory file) and writes it, by default to frame_K.<ext> beside "
      "the trajectory. Formats: gsd (HOOMD-blue, schema hoomd 1.4; lab-frame velocities), lammps-data (atom_style "
      "sphere: read_data, or jamflow run --from), lammps-dump (custom, triclinic), xyz (extended XYZ). The tilt of "
      "each format's cell is the Lees-Edwards offset (docs/interchange.md).\n"
      "An existing output file is kept unless --force. Exit codes: 0 done, 2 bad input.");
  cmd->add_option("source", opts->source, "Run directory (or an H5MD trajectory file)")->required();
  cmd->add_option("--format", opts->format, "gsd, lammps-data, lammps-dump or xyz")->required();
  cmd->add_option("--frame", opts->frame, "Frame to write, 0 = first (default: the last)");
  cmd->add_option("-o,--output", opts->output, "Output file (default: frame_K.<ext> beside the trajectory)");
  cmd->add_flag("--force", opts->force, "Replace an existing output file");
  cmd->add_flag("--quiet", opts->quiet, "No summary line");
  cmd->callback([opts, &action] { action = [opts] { return exportCommand(*opts); }; });
}

}  // namespace jamflow::cli
