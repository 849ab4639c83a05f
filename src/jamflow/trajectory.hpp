// Trajectory: an H5MD 1.1 file (https://www.nongnu.org/h5md/h5md.html), opened by h5py and MDAnalysis.
//   /h5md                          version [1,1], author, creator; modules/units (system "reduced": d, M,
//                                  t0 = sqrt(M/k)) and modules/lees_edwards
//   /particles/all/position        {step, time, value[frames,N,3]}  wrapped into [0,L)^3, particle-id order;
//                                  every other element hard-links this step and time (sampled together)
//   /particles/all/box             dimension 3 (scalar), boundary periodic; edges value[frames,3,3]: the rows
//                                  (L,0,0), (Δ',L,0), (0,0,L), Δ' the offset folded into (−L/2, L/2] — the sheared
//                                  cell whose images are the sliding brick's, so any triclinic-aware tool finds
//                                  the right neighbours
//   /particles/all/velocity        fluctuation velocity v = ṙ − γ̇(y − L/2) e_x (said in its description)
//   /particles/all/box_crossings   face-crossing counts (int32; not H5MD's image, see its description)
//   /particles/all/nonaffine_displacement   δr = ∫ v dt since the start of the run
//   /particles/all/lees_edwards/{offset,direction,normal}   ESPResSo's record: Δ, 0 (x), 1 (y), value[frames,1]
//   /particles/all/radius          fixed [N]
//   /observables/{lees_edwards_offset, strain, shear_rate}   {step, time, value[frames]}
//   /parameters                    the resolved config: config_toml, and one typed attribute per key by section
// Units: a `unit` attribute on every dimensionful value except position, velocity and time, whose unit is in
// their description (MDAnalysis 2.4 refuses unit strings outside its own table, reduced ones among them). Frames are flushed as written; on resume
// the datasets are cut back to the checkpoint's frame count. A missing file on resume starts a new one (with a
// warning); a corrupt one, or one in the layout of an older jamflow, is an error that names the file (move it
// away to continue). The reader also reads the older layout (/observables/lees_edwards/*, edges [frames,3]).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "jamflow/config.hpp"
#include "jamflow/system.hpp"

namespace jamflow {

class TrajectoryWriter {
 public:
  TrajectoryWriter() = default;
  ~TrajectoryWriter();
  TrajectoryWriter(const TrajectoryWriter&) = delete;
  TrajectoryWriter& operator=(const TrajectoryWriter&) = delete;

  // Create a new file, or (resume) reopen an existing one and keep its first `frames` frames.
  // The config goes to the file's parameters group.
  void open(const std::string& path, const System& sys, const Config& cfg, bool resume, std::uint64_t frames);
  void writeFrame(const System& sys, double run_strain);
  std::uint64_t frames() const { return frames_; }
  void close();

 private:
  void writeFrameUnchecked(const System& sys, double run_strain);
  std::string path_;
  std::int64_t file_ = -1;
  std::uint64_t frames_ = 0;
  std::size_t n_ = 0;
  std::vector<double> buf_;
  std::vector<std::int32_t> ibuf_;
};

// A frame read back (for analysis and tests).
struct TrajectoryFrame {
  std::int64_t step = 0;
  double time = 0.0, offset = 0.0, strain = 0.0, shear_rate = 0.0, box_length = 0.0;
  std::vector<double> position, velocity, radius;  // N*3, N*3, N
};

// Throws InputError for a missing or corrupt file.
std::uint64_t trajectoryFrameCount(const std::string& path);
// Whether the HDF5 library may be used by several threads at once (several runs of a study in one process).
bool trajectoryWritersMayShareAProcess();
TrajectoryFrame readTrajectoryFrame(const std::string& path, std::uint64_t frame);

}  // namespace jamflow
