// Simulation: one state point stepped in-process (the engine of the Python package, python/). The set-up, the
// step loop and the thermo rows are those of `jamflow run` (run_schedule.hpp), without a run directory, so the
// rows equal that run's thermo.csv bit for bit for the same config (test python/tests/test_simulation.py).
//   rows        every output.thermo_every of strain and at the config's last step (warm-up + run.strain)
//   state       copies ordered by particle id (storage is structure-of-arrays and re-sorted spatially at list
//               builds, so no stable zero-copy view of an (N, 3) array exists)
//   velocities  fluctuation velocities v = ṙ − γ̇ (y − L/2) e_x (box.hpp)
// Not done here: trajectory frames, the on-the-fly correlators (C_V, MSD, H(r)): run `jamflow run` for those.
// The interface holds no engine type (pimpl), so code compiled for any x86-64 level may call it (the portable
// library's copies differ in the kernel's lane width).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "jamflow/config.hpp"
#include "jamflow/observables.hpp"

namespace jamflow {

class Simulation {
 public:
  // A random start relaxed as `jamflow run` does it (seed from cfg); validates cfg (InputError).
  explicit Simulation(const Config& cfg, bool quiet = true);
  // The exact state of a run directory's newest valid checkpoint (checkpoint.bin, else checkpoint.prev.bin),
  // with its thermo rows; stepping on continues as `jamflow run --resume` would.
  static std::unique_ptr<Simulation> fromRun(const std::string& dir);
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  const Config& config() const;
  std::int64_t step() const;
  std::int64_t totalSteps() const;  // the config's warm-up + run.strain, in steps
  std::int64_t stepsForStrain(double strain) const;

  // Advances up to `steps` steps. `keep_going(step)` is called every `check_every` steps and after the last;
  // false stops at once (the state stays consistent). Returns the steps done. Throws NumericalError on a
  // blow-up (the health check of every thermo row).
  std::int64_t run(std::int64_t steps, const std::function<bool(std::int64_t)>& keep_going = {},
                   std::int64_t check_every = 100);

  std::vector<ThermoSample> rows() const;
  const std::vector<double>& samples() const;  // the rows' values, ThermoSample::kFields per row, in order
  std::string thermoCsv() const;  // header and rows, as thermo.csv

  std::size_t size() const;
  // The arrays below are in increasing particle id (the ids of ids()).
  std::vector<std::int64_t> ids() const;
  std::vector<double> positions() const;      // N × 3, wrapped into [0, L)
  std::vector<double> velocities() const;     // N × 3, fluctuation velocities
  std::vector<double> diameters() const;
  double boxLength() const;
  double strain() const;                      // cumulative γ
  double offset() const;                      // Lees–Edwards offset Δ in [0, L)
  double shearRate() const;
  double time() const;

  // Writes DIR/config.toml, DIR/thermo.csv and DIR/checkpoint.bin (DIR new or empty; InputError otherwise), a
  // state that `jamflow run --from DIR` and fromRun(DIR) continue.
  void checkpoint(const std::string& dir);

 private:
  Simulation();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace jamflow
