// RunSchedule: which steps of a run are measured, and the thermo row of such a step — shared by the run driver
// (run.cpp, which writes thermo.csv) and the in-process Simulation (simulation.hpp), so both give the same rows.
//   warm-up steps   round(run.warmup_strain / (γ̇ dt));  total = warm-up + round(run.strain / (γ̇ dt))
//   thermo rows     every max(1, round(output.thermo_every / (γ̇ dt))) steps, and the last step of the run
//   ordering monitor (Q6, layering) on the thermo rows every kOrderStrain of strain, never more often than every
//                   kOrderMinSteps steps (≤ 1 % of the step time at N = 80000: ~28 ms per evaluation)
#pragma once

#include <array>
#include <cstdint>

#include "jamflow/checkpoint.hpp"
#include "jamflow/config.hpp"
#include "jamflow/forces.hpp"
#include "jamflow/observables.hpp"
#include "jamflow/system.hpp"

namespace jamflow {

struct RunSchedule {
  static constexpr double kOrderStrain = 0.1;
  static constexpr std::int64_t kOrderMinSteps = 2000;

  explicit RunSchedule(const Config& cfg);
  std::int64_t warmup_steps, total_steps, thermo_every, order_every, checkpoint_every, snapshot_every;
  double rate_dt;  // strain per step

  bool thermoAt(std::int64_t step) const { return step % thermo_every == 0 || step == total_steps; }
  bool measuringAt(std::int64_t step) const { return step > warmup_steps; }
};

// The thermo row of the system's current step, from the contact measures of its force evaluation; the order
// parameters on the schedule's rows. `layers` receives the layer means of the fluctuation v_x.
ThermoSample thermoRow(const System& sys, const ContactMeasures& m, const RunSchedule& schedule,
                       std::array<double, kLayers>& layers);

// thermoRow, recorded as a run records it: appended to state.samples and its layer profile added to the measured
// window's sums. Returns the row (the caller writes it, then runs the health check on m.max_overlap).
ThermoSample recordThermoRow(const System& sys, const ContactMeasures& m, const RunSchedule& schedule, RunState& state);

}  // namespace jamflow
