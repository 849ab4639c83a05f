// Interchange with other simulation and analysis tools (docs/interchange.md):
//   export  a trajectory frame → GSD (HOOMD-blue's format, schema "hoomd" 1.4), a LAMMPS data file (atom_style
//           sphere), a LAMMPS dump (custom), extended XYZ;
//   import  a LAMMPS data file or a GSD frame → the start of a run (`jamflow run --from FILE`).
// One state in jamflow's own conventions sits between them (InterchangeState): the cubic box [0, L)³ with the
// Lees–Edwards offset Δ (box.hpp: the image one box up in y is at x + Δ, with vx + γ̇L), fluctuation velocities
// v = ṙ − γ̇(y − L/2) e_x. Each format's writer and reader translate to and from that format's convention:
//   tilt    the sliding brick is the lattice {(L,0,0), (Δ',L,0), (0,0,L)} with Δ' = Δ folded into (−L/2, L/2]:
//           LAMMPS xy = Δ', GSD tilt factor xy = Δ'/L (lattice vector a2 = (xy L, L, 0));
//   origin  LAMMPS: [0, L) (xlo = ylo = zlo = 0); GSD: centred on 0 ([−L/2, L/2)); XYZ: cell origin 0;
//   velocity lab frame, in each tool's streaming convention: LAMMPS (fix deform, compute temp/deform)
//           u = γ̇(y − ylo), GSD u = γ̇ y_hoomd = jamflow's ṙ, XYZ jamflow's ṙ = v + γ̇(y − L/2) e_x;
//   units   d = M = k = 1 (LAMMPS `units lj`); mass 1 for every diameter (LAMMPS density 6/(π d³)).
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "jamflow/config.hpp"
#include "jamflow/system.hpp"
#include "jamflow/trajectory.hpp"

namespace jamflow {

struct InterchangeState {
  double box_length = 0.0;  // L
  double offset = 0.0;      // Lees–Edwards offset Δ in [0, L)
  // Shear rate of the source (the lab velocities' streaming profile); NaN when the file does not say.
  double shear_rate = std::numeric_limits<double>::quiet_NaN();
  std::int64_t step = 0;
  double time = 0.0, strain = 0.0;  // as the source reports them (informational)
  std::vector<double> position;     // N*3, wrapped into [0, L)³, in particle-id order
  std::vector<double> velocity;     // N*3, fluctuation velocity v = ṙ − γ̇(y − L/2) e_x
  std::vector<double> radius;       // N
  std::size_t size() const { return radius.size(); }
};

// Δ folded into (−L/2, L/2]: the LAMMPS xy tilt (and GSD xy · L). Exact: Δ − L has no rounding for Δ in (L/2, L).
double foldedOffset(double offset, double box_length);

InterchangeState stateFromFrame(const TrajectoryFrame& frame);
// The settled state of a System, in particle-id order (for tests and tools).
InterchangeState stateFromSystem(const System& sys);

// ---- export ----
enum class ExportFormat { Gsd, LammpsData, LammpsDump, Xyz };
ExportFormat exportFormatNamed(const std::string& name);  // "gsd", "lammps-data", "lammps-dump", "xyz"
const char* exportExtension(ExportFormat f);              // ".gsd", ".data", ".dump", ".xyz"
// The file's complete contents. `title` goes into the LAMMPS data file's first line and the XYZ comment.
std::string exportBytes(const InterchangeState& s, ExportFormat f, const std::string& title = "");
// Writes `contents` to `path` crash-safely (a temporary file beside it, then renamed): refuses an existing
// path unless `force`, and leaves no partial file on an error (InputError naming the path).
void writeNewFile(const std::string& path, const std::string& contents, bool force);

struct ExportOptions {
  std::string source;  // a run directory (its trajectory.h5) or a trajectory file
  std::string format;  // exportFormatNamed
  std::string output;  // empty: frame_<K><ext> beside the trajectory
  std::int64_t frame = -1;  // -1: the last
  bool force = false, quiet = false;
};
int exportCommand(const ExportOptions& opts);

// ---- import ----
// Whether `path` names a file (not a run directory) for `run --from`.
bool isInterchangeFile(const std::string& path);
// Reads frame `frame` (-1: the last; GSD only) of a GSD file or a LAMMPS data file (told apart by the GSD magic
// number). Lab velocities become fluctuation velocities with the file's own shear rate when it records one
// (jamflow's exports do), else with `fallback_rate`; a file without velocities gives v = 0 (the uniform shear
// profile). Anything jamflow cannot represent throws InputError with one line naming file and problem.
InterchangeState readInterchangeFile(const std::string& path, std::int64_t frame, double fallback_rate);
// The config of a run that starts from `s`: the file defines N, L and the diameters, so system.n, system.phi
// (the value for which Config::boxLength() is exactly the file's L) and system.dispersity ("mono": every
// d = 1; "bi": d = 1 and 1.4) are taken from it; one of them that the user stated (`stated`: keys given in
// the config file or by --set) must agree with the file. Snaps diameters within 1e-6 of 1 or 1.4 to those.
Config configForImport(const Config& cfg, InterchangeState& s, const std::vector<std::string>& stated,
                       const std::string& source);
// The system keys (system.n, system.phi, system.dispersity) a config file and --set overrides state.
std::vector<std::string> statedSystemKeys(const std::string& config_path, const std::vector<std::string>& overrides);
// Puts `s` into `sys` (a fresh System of configForImport's config): positions, radii, velocities (the
// configured driving's storage of v), the Lees–Edwards offset (a strain whose offset is Δ, bit for bit);
// image counts and nonaffine displacements start at zero, the step at 0. Forces are left to the caller.
void loadInterchangeState(System& sys, const InterchangeState& s);

}  // namespace jamflow
