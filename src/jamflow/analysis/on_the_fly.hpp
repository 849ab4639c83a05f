// OnTheFlyAnalysis: dynamics and heterogeneity measured while a run steps (issue: C_V, MSD, H(r), τ, D, ξ).
// Called by the run driver: sample() after every step, snapshot() at every trajectory frame, the state is
// carried in checkpoints (saveState/loadState), and results are written at the end of the run.
// Contract with the driver (keep stable):
//   - sample(sys, measuring) is called after every completed step; `measuring` is false during warm-up.
//   - snapshot(sys, measuring) is called at each trajectory frame.
//   - saveState() must round-trip exactly through loadState() (bit-identical resume).
//   - writeResults(dir) writes its CSV/PNG files atomically; summaryJson() returns extra summary.json members
//     without braces, e.g. "\"tau\": {\"mean\": 1.0, \"err\": null},\n  \"D\": {...}" (empty string: none).
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "jamflow/config.hpp"
#include "jamflow/system.hpp"

namespace jamflow {
namespace analysis {
class StateWriter;
}

class OnTheFlyAnalysis {
 public:
  OnTheFlyAnalysis(const Config& cfg, const System& sys);
  ~OnTheFlyAnalysis();
  OnTheFlyAnalysis(const OnTheFlyAnalysis&) = delete;
  OnTheFlyAnalysis& operator=(const OnTheFlyAnalysis&) = delete;

  // The ids of the tracers whose velocities and displacements the correlators read, ascending, for N
  // particles: the only particles sample() reads.
  static std::vector<std::int64_t> tracerIds(std::size_t n);

  void sample(const System& sys, bool measuring);
  // Whether sample() at step `step` takes a sample (it reads through System::Reader: no settled state needed).
  bool samplesAt(std::int64_t step, bool measuring) const;
  void snapshot(const System& sys, bool measuring);
  // format3: the layout of the previous format (H(r) without S_m(k) and order parameters), for the test that
  // such checkpoints still resume.
  std::vector<double> saveState(bool format3 = false) const;
  // The same values as saveState(), counted, or handed to `sink` in order without a copy (the checkpoint).
  std::size_t stateSize() const;
  void streamState(const std::function<void(const double*, std::size_t)>& sink) const;
  void loadState(const std::vector<double>& state);
  void writeResults(const std::string& dir) const;
  std::string summaryJson() const;
  // The ordering guard over the measured snapshots (snapshot_analysis.hpp); empty when it did not trip.
  std::string orderingWarning() const;

 private:
  struct Impl;
  Impl* impl_;
  void writeState(analysis::StateWriter& w, bool format3) const;
};

}  // namespace jamflow
