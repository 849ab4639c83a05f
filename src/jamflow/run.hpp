// Run driver: one state point from a config to a finished run directory.
//   DIR/config.toml   resolved config (written atomically)
//   DIR/thermo.csv    one row per output.thermo_every strain (append log, cut back on resume)
//   DIR/summary.json  block-averaged means over the measured window (written atomically at the end)
//   DIR/trajectory.h5 H5MD frames every output.snapshot_every strain
//   DIR/checkpoint.bin (+ checkpoint.prev.bin) every output.checkpoint_every strain, at SIGINT/SIGTERM, at the end
// Exit codes: 0 done, 2 bad input, 3 numerical blow-up (last good checkpoint kept), 130/143 interrupted.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

namespace jamflow {

struct RunOptions {
  std::string config_path;             // empty: built-in defaults
  std::string output_dir;
  std::vector<std::string> overrides;  // section.key=value
  std::string from_dir;                // continue from another run's final state, or start from a file
                                       // (LAMMPS data or GSD: interchange.hpp)
  std::int64_t from_frame = -1;        // the GSD frame of a from_dir file (-1: the last)
  int threads = 0;                     // 0: usefulThreads(N, cores) (study/scheduler.hpp), said on stderr
  // When set, the thread count follows this value, read every step (a study re-packs its cores while the
  // point runs; results do not depend on the thread count).
  const std::atomic<int>* thread_budget = nullptr;
  bool resume = false;
  bool force = false;
  bool quiet = false;
};

int runCommand(const RunOptions& opts);

// The newest readable checkpoint of a run directory (checkpoint.bin, else checkpoint.prev.bin; validated by
// streaming it): its path in used_path, its config TOML returned. InputError when none is readable.
std::string findRunCheckpoint(const std::string& dir, std::string& used_path);

}  // namespace jamflow
