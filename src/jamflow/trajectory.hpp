// Trajectory: H5MD 1.1 file (https://www.nongnu.org/h5md/h5md.html) readable with h5py.
//   /h5md                         version, author, creator; /h5md/modules/lees_edwards (version)
//   /particles/all/box            dimension 3, boundary periodic; edges {step,time,value[frames,3]}
//   /particles/all/position       {step,time,value[frames,N,3]}  wrapped positions, rows in particle-id order
//   /particles/all/velocity       fluctuation velocity v = ṙ − γ̇(y − L/2) e_x
//   /particles/all/image          box-crossing counts (int32)
//   /particles/all/nonaffine_displacement   δr = ∫ v dt since the start of the run
//   /particles/all/radius         fixed [N]
//   /observables/lees_edwards/{offset,strain,shear_rate}  {step,time,value[frames]}
// Frames are flushed to disk as they are written; on resume the datasets are cut back to the frame count
// stored in the checkpoint. A missing file on resume starts a new one (with a warning); a corrupt one is an
// error that names the file (move it away to continue).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "jamflow/system.hpp"

namespace jamflow {

class TrajectoryWriter {
 public:
  TrajectoryWriter() = default;
  ~TrajectoryWriter();
  TrajectoryWriter(const TrajectoryWriter&) = delete;
  TrajectoryWriter& operator=(const TrajectoryWriter&) = delete;

  // Create a new file, or (resume) reopen an existing one and keep its first `frames` frames.
  void open(const std::string& path, const System& sys, bool resume, std::uint64_t frames);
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
