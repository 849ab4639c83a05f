// Simulation (simulation.hpp): the run driver's set-up and step loop in-process, rows kept in memory.
#include "jamflow/simulation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

#include "jamflow/checkpoint.hpp"
#include "jamflow/errors.hpp"
#include "jamflow/files.hpp"
#include "jamflow/run.hpp"
#include "jamflow/run_schedule.hpp"
#include "jamflow/system.hpp"

namespace fs = std::filesystem;

namespace jamflow {

struct Simulation::Impl {
  explicit Impl(const Config& c) : cfg(c), sys(c), schedule(c) {}
  Config cfg;
  System sys;
  RunSchedule schedule;
  RunState state;  // the thermo rows (samples) and layer sums: what a checkpoint carries

  void sample(const ContactMeasures& m) {
    recordThermoRow(sys, m, schedule, state);
    sys.checkHealth(m.max_overlap);
  }
  // Storage indices in increasing particle id (storage order follows the spatial sort).
  std::vector<std::size_t> idOrder() const {
    const Particles& p = sys.particles();
    std::vector<std::size_t> order(p.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p.id[a] < p.id[b]; });
    return order;
  }
  template <class Get>
  std::vector<double> byId(unsigned components, Get get) const {
    const std::vector<std::size_t> order = idOrder();
    std::vector<double> out(order.size() * components);
    for (std::size_t k = 0; k < order.size(); ++k)
      for (unsigned c = 0; c < components; ++c) out[k * components + c] = get(order[k], c);
    return out;
  }
};

Simulation::Simulation() = default;
Simulation::~Simulation() = default;

Simulation::Simulation(const Config& cfg, bool quiet) {
  cfg.validate();
  impl_ = std::make_unique<Impl>(cfg);
  impl_->state.config_toml = cfg.toToml();
  impl_->sys.initialiseRandom(static_cast<std::uint64_t>(cfg.seed), quiet);
  impl_->sample(impl_->sys.evaluateForces(true));  // the row of step 0, as `jamflow run`
}

std::unique_ptr<Simulation> Simulation::fromRun(const std::string& dir) {
  std::string used;
  const Config cfg = parseConfig(findRunCheckpoint(dir, used), used);
  std::unique_ptr<Simulation> s(new Simulation());
  s->impl_ = std::make_unique<Impl>(cfg);
  Impl& m = *s->impl_;
  deserializeCheckpointFile(used, m.sys, m.state);
  std::vector<double>().swap(m.state.analysis);  // the correlators' state: not continued in-process
  return s;
}

const Config& Simulation::config() const { return impl_->cfg; }
std::int64_t Simulation::step() const { return impl_->sys.stepCount(); }
std::int64_t Simulation::totalSteps() const { return impl_->schedule.total_steps; }
std::int64_t Simulation::stepsForStrain(double strain) const { return impl_->cfg.stepsForStrain(strain); }

std::int64_t Simulation::run(std::int64_t steps, const std::function<bool(std::int64_t)>& keep_going,
                             std::int64_t check_every) {
  if (steps < 0) throw InputError(fmt::format("steps {} must be >= 0", steps));
  Impl& m = *impl_;
  check_every = std::max<std::int64_t>(1, check_every);
  std::int64_t done = 0;
  while (done < steps) {
    const std::int64_t next = m.sys.stepCount() + 1;
    const bool measure = m.schedule.thermoAt(next);
    const ContactMeasures c = m.sys.step(measure, measure);
    ++done;
    if (measure) m.sample(c);
    if (keep_going && (done % check_every == 0 || done == steps)) {
      m.sys.settle();
      if (!keep_going(m.sys.stepCount())) break;
    }
  }
  m.sys.settle();  // the same bits as an observed step (system.hpp)
  return done;
}

const std::vector<double>& Simulation::samples() const { return impl_->state.samples; }

std::vector<ThermoSample> Simulation::rows() const {
  const std::vector<double>& s = impl_->state.samples;
  std::vector<ThermoSample> out;
  for (std::size_t k = 0; k + ThermoSample::kFields <= s.size(); k += ThermoSample::kFields)
    out.push_back(ThermoSample::fromArray(s.data() + k));
  return out;
}

std::string Simulation::thermoCsv() const {
  const bool with_order = !impl_->state.thermo_without_order;
  std::string out = ThermoSample::csvHeader(with_order);
  for (const ThermoSample& r : rows()) out += r.csvRow(with_order);
  return out;
}

std::size_t Simulation::size() const { return impl_->sys.particles().size(); }

std::vector<std::int64_t> Simulation::ids() const {
  const Particles& p = impl_->sys.particles();
  std::vector<std::int64_t> out;
  for (const std::size_t i : impl_->idOrder()) out.push_back(p.id[i]);
  return out;
}

std::vector<double> Simulation::positions() const {
  const Particles& p = impl_->sys.particles();
  return impl_->byId(3, [&](std::size_t i, unsigned c) { return c == 0 ? p.x[i] : c == 1 ? p.y[i] : p.z[i]; });
}

std::vector<double> Simulation::velocities() const {
  const System& sys = impl_->sys;
  const Particles& p = sys.particles();
  return impl_->byId(3, [&](std::size_t i, unsigned c) { return c == 0 ? sys.fluctuationVx(i) : c == 1 ? p.vy[i] : p.vz[i]; });
}

std::vector<double> Simulation::diameters() const {
  const Particles& p = impl_->sys.particles();
  return impl_->byId(1, [&](std::size_t i, unsigned) { return 2.0 * p.radius[i]; });
}

double Simulation::boxLength() const { return impl_->sys.box().length(); }
double Simulation::strain() const { return impl_->sys.box().strain(); }
double Simulation::offset() const { return impl_->sys.box().offset(); }
double Simulation::shearRate() const { return impl_->sys.box().shearRate(); }
double Simulation::time() const { return impl_->sys.time(); }

void Simulation::checkpoint(const std::string& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec) && !(fs::is_directory(dir, ec) && fs::is_empty(dir, ec)))
    throw InputError(fmt::format("checkpoint: '{}' exists and is not an empty directory", dir));
  fs::create_directories(dir, ec);
  if (ec) throw InputError(fmt::format("checkpoint: cannot create '{}': {}", dir, ec.message()));
  const std::string csv = thermoCsv();
  RunState state = impl_->state;
  state.thermo_bytes = csv.size();
  state.frames = 0;
  writeFileAtomically((fs::path(dir) / "config.toml").string(), impl_->cfg.toToml());
  writeFileAtomically((fs::path(dir) / "thermo.csv").string(), csv);
  writeCheckpointFile((fs::path(dir) / "checkpoint.bin").string(), impl_->sys, state);
}

}  // namespace jamflow
