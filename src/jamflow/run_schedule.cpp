// RunSchedule and the thermo row (run_schedule.hpp).
#include "jamflow/run_schedule.hpp"

#include <algorithm>

#include "jamflow/analysis/order_parameters.hpp"

namespace jamflow {

RunSchedule::RunSchedule(const Config& cfg)
    : warmup_steps(cfg.stepsForStrain(cfg.warmup_strain)),
      total_steps(warmup_steps + cfg.stepsForStrain(cfg.strain)),
      thermo_every(std::max<std::int64_t>(1, cfg.stepsForStrain(cfg.thermo_every))),
      order_every(0),
      checkpoint_every(cfg.checkpoint_every > 0 ? std::max<std::int64_t>(1, cfg.stepsForStrain(cfg.checkpoint_every)) : 0),
      snapshot_every(cfg.snapshot_every > 0 ? std::max<std::int64_t>(1, cfg.stepsForStrain(cfg.snapshot_every)) : 0),
      rate_dt(cfg.rate * cfg.dt) {
  const std::int64_t wanted = std::max(cfg.stepsForStrain(kOrderStrain), kOrderMinSteps);
  order_every = thermo_every * ((wanted + thermo_every - 1) / thermo_every);  // on thermo rows
}

ThermoSample thermoRow(const System& sys, const ContactMeasures& m, const RunSchedule& schedule,
                       std::array<double, kLayers>& layers) {
  const std::int64_t s = sys.stepCount();
  ThermoSample ts = measureThermo(sys, m, static_cast<double>(s) * schedule.rate_dt, schedule.measuringAt(s), layers);
  if (s % schedule.order_every == 0) {
    const Particles& p = sys.particles();
    const analysis::OrderParameters o = analysis::orderParameters(p.x, p.y, p.z, sys.box());
    ts.q6 = o.q6;
    ts.layering = o.layering;
  }
  return ts;
}

ThermoSample recordThermoRow(const System& sys, const ContactMeasures& m, const RunSchedule& schedule, RunState& state) {
  std::array<double, kLayers> layers{};
  const ThermoSample ts = thermoRow(sys, m, schedule, layers);
  const auto arr = ts.asArray();
  state.samples.insert(state.samples.end(), arr.begin(), arr.end());
  if (schedule.measuringAt(sys.stepCount())) {
    for (int l = 0; l < kLayers; ++l) state.layer_sum[l] += layers[l];
    state.layer_samples += 1.0;
  }
  return ts;
}

}  // namespace jamflow
