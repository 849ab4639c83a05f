// `jamflow analyze`: recompute from a trajectory (H5MD, trajectory.hpp) everything that does not need the
// full time series: m_i, H(r), ξ, slab pictures. C_V and the MSD need every step and come only from the run.
//   source      a run directory (DIR/trajectory.h5, DIR/config.toml) or a trajectory file
//   output      default: the run directory itself when source is a jamflow run directory (has config.toml);
//               otherwise "<source>-analysis" beside it. An output directory other than the source must be
//               new, empty, or an earlier analyze output (it holds analysis.json).
//   written     hr.csv (r, H, pair_count, H_err; same format as the run's), frame_NNNN.png (at most
//               `pictures` frames, evenly spaced, the last included), analysis.json (xi, xi_zero, frames,
//               timing). Nothing else in a run directory is touched.
//   frames      those with step > warm-up steps when the run's config.toml is available (as in the run);
//               all frames with all_frames or without a config
// Missing or corrupt trajectories throw InputError (the CLI prints one line and exits 2).
#pragma once

#include <string>

namespace jamflow::analysis {

struct AnalyzeOptions {
  std::string source;
  std::string output;
  bool all_frames = false;
  int pictures = 8;
  bool quiet = false;
};

int analyzeCommand(const AnalyzeOptions& opts);

}  // namespace jamflow::analysis
