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

class System;
struct Config;
struct ContactMeasures;

// How runCommand steps its state point when it runs over several processes (parallel/distributed_run.hpp:
// MPI ranks). Every rank runs runCommand with the same options; rank 0 (writes()) alone takes the directory,
// writes every file and prints. Every other call is collective: all ranks make it, in the same order.
class PointStepper {
 public:
  virtual ~PointStepper() = default;
  virtual bool writes() const = 0;
  virtual int ranks() const = 0;
  // Ranks on this machine (they share its cores).
  virtual int ranksHere() const = 0;
  // Checks what depends on the resolved config (the processor grid against the cells); InputError alike on all.
  virtual void checkConfig(const Config& cfg) = 0;
  // Called once by every rank: with its error if its set-up failed, else "". Returns "" when every rank's set-up
  // succeeded, else the error of the lowest rank that failed (every rank then stops).
  virtual std::string firstFailure(const std::string& error) = 0;
  // From the whole state, the same on every rank (settled; checked): each rank takes its part.
  virtual void start(const System& whole) = 0;
  virtual ContactMeasures evaluateForces(bool measure) = 0;
  virtual ContactMeasures step(bool measure, bool observed) = 0;
  virtual std::int64_t stepCount() const = 0;
  // What rank 0 reads of the state on a step: nothing, what the correlators sample, the whole state (thermo
  // rows, snapshots), the whole state with the list rows (checkpoints).
  enum class Wanted { nothing = 0, correlators = 1, state = 2, checkpoint = 3 };
  // After a step: the largest of the ranks' signals (0: none) and of what they want (rank 0 alone wants).
  virtual void agree(int& signal, Wanted& wanted) = 0;
  // On rank 0, `whole` is brought up to date with the distributed run, as far as `wanted` says.
  virtual void mirror(System& whole, Wanted wanted) = 0;
};

struct RunOptions {
  std::string config_path;             // empty: built-in defaults
  std::string output_dir;
  std::vector<std::string> overrides;  // section.key=value
  std::string from_dir;                // continue from another run's final state, or start from a file
                                       // (LAMMPS data or GSD: interchange.hpp)
  std::int64_t from_frame = -1;        // the GSD frame of a from_dir file (-1: the last)
  int threads = 0;                     // 0: measured (thread_probe.hpp; over ranks usefulThreads), said on stderr
  // When set, the run may use up to this many threads, read every step (a study re-packs its cores while the
  // point runs); within it the run's probe picks the count (thread_probe.hpp). Results do not depend on it.
  const std::atomic<int>* thread_budget = nullptr;
  bool resume = false;
  bool force = false;
  bool quiet = false;
  // Set when the point runs over several processes (mpirun -np R jamflow run …; docs/parallel.md).
  PointStepper* stepper = nullptr;
};

int runCommand(const RunOptions& opts);

// The newest readable checkpoint of a run directory (checkpoint.bin, else checkpoint.prev.bin; validated by
// streaming it): its path in used_path, its config TOML returned. InputError when none is readable.
std::string findRunCheckpoint(const std::string& dir, std::string& used_path);

}  // namespace jamflow
