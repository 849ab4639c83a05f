// Run driver (see run.hpp): directory policy, the step loop with its output schedule, checkpoints, signals.
#include "jamflow/run.hpp"
#include "jamflow/format.hpp"
#include "jamflow/thread_model.hpp"
#include "jamflow/thread_probe.hpp"

#include <fmt/format.h>
#include <omp.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <optional>

#include <unistd.h>

#include "jamflow/analysis/on_the_fly.hpp"
#include "jamflow/checkpoint.hpp"
#include "jamflow/errors.hpp"
#include "jamflow/files.hpp"
#include "jamflow/interchange.hpp"
#include "jamflow/observables.hpp"
#include "jamflow/run_schedule.hpp"
#include "jamflow/statistics.hpp"
#include "jamflow/system.hpp"
#include "jamflow/trajectory.hpp"

namespace fs = std::filesystem;

namespace jamflow {

namespace {

std::atomic<int> g_signal{0};
extern "C" void onSignal(int sig) { g_signal.store(sig); }

std::string jsonStat(const MeanError& m) {
  return jsonMeanErr(m.mean, m.err);
}

class RunDirectory {
 public:
  explicit RunDirectory(std::string dir) : dir_(std::move(dir)) {}
  std::string path(const char* name) const { return (fs::path(dir_) / name).string(); }
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
};

void writeCheckpoint(const RunDirectory& d, System& sys, RunState& state, AppendFile& thermo,
                     const OnTheFlyAnalysis& analysis, double wall) {
  thermo.sync();
  state.stream_analysis_size = analysis.stateSize();
  state.stream_analysis = [&analysis](const std::function<void(const double*, std::size_t)>& sink) {
    analysis.streamState(sink);
  };
  state.thermo_bytes = thermo.size();
  state.wall_seconds = wall;
  const std::string cur = d.path("checkpoint.bin");
  // The previous checkpoint stays readable (as checkpoint.prev.bin) until the new one is complete.
  if (fileExists(cur)) replaceFile(cur, d.path("checkpoint.prev.bin"));
  writeCheckpointFile(cur, sys, state);
  state.stream_analysis = nullptr;
}

std::string formatDuration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  if (s < 60) return fmt::format("{:.0f}s", s);
  if (s < 3600) return fmt::format("{:.0f}m{:02.0f}s", std::floor(s / 60), std::fmod(s, 60));
  return fmt::format("{:.0f}h{:02.0f}m", std::floor(s / 3600), std::fmod(s / 60, 60));
}

}  // namespace

std::string findRunCheckpoint(const std::string& dir, std::string& used_path) {
  const RunDirectory d(dir);
  std::string first_error;
  for (const char* name : {"checkpoint.bin", "checkpoint.prev.bin"}) {
    const std::string p = d.path(name);
    if (!fileExists(p)) continue;
    try {
      std::string config = checkpointFileConfig(p);
      used_path = p;
      return config;
    } catch (const InputError& e) {
      if (first_error.empty()) first_error = e.what();
    }
  }
  if (!first_error.empty()) throw InputError(first_error);
  throw InputError(fmt::format("no checkpoint in '{}' to resume from", d.dir()));
}

int runCommand(const RunOptions& opts) {
  if (opts.output_dir.empty()) throw InputError("missing output directory: use -o DIR");
  if (opts.resume && opts.force) throw InputError("--resume and --force exclude each other");
  if (opts.resume && !opts.from_dir.empty()) throw InputError("--resume and --from exclude each other");
  if (opts.threads < 0) throw InputError(fmt::format("--threads {} must be >= 1", opts.threads));
  const RunDirectory dir(opts.output_dir);
  // Over several processes (opts.stepper), rank 0 alone takes the directory, writes and prints. The ranks
  // agree on the set-up once, before they step together (PointStepper::firstFailure; a rank that fails before
  // that point joins the agreement from its error path, app/cmd_run.cpp).
  PointStepper* const stepper = opts.stepper;
  const bool writer = stepper == nullptr || stepper->writes();
  const bool quiet = opts.quiet || !writer;
  auto asWriter = [&](const auto& write) {
    if (writer) write();
  };
  // Installed before the set-up so that a signal during start-up is honoured at the first step.
  g_signal.store(0);
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);

  // Resolve the configuration.
  Config cfg;
  if (!opts.config_path.empty()) cfg = loadConfigFile(opts.config_path);
  for (const auto& o : opts.overrides) applyOverride(cfg, o);
  cfg.validate();
  if (stepper != nullptr) stepper->checkConfig(cfg);
  // --from FILE (a LAMMPS data file or a GSD frame; interchange.hpp): the file defines N, L and the diameters.
  std::optional<InterchangeState> imported;
  if (!opts.from_dir.empty() && !opts.resume && isInterchangeFile(opts.from_dir)) {
    imported = readInterchangeFile(opts.from_dir, opts.from_frame, cfg.rate);
    cfg = configForImport(cfg, *imported, statedSystemKeys(opts.config_path, opts.overrides), opts.from_dir);
  } else if (opts.from_frame != -1) {
    throw InputError("--frame selects a frame of a GSD file given to --from");
  }

  const bool exists = fs::exists(opts.output_dir);
  std::optional<DirectoryLock> lock;
  asWriter([&] {
    if (exists && !fs::is_directory(opts.output_dir))
      throw InputError(fmt::format("output '{}' exists and is not a directory", opts.output_dir));
    if (!exists && opts.resume) throw InputError(fmt::format("--resume: no run directory '{}'", opts.output_dir));
    // One writer per run directory, from here to the end of the run (a study's point included: it comes here).
    // Taken before the directory is looked at, so that two runs started together cannot both find it new.
    lock.emplace(opts.output_dir, "run");
    if (!opts.resume && !opts.force && !directoryEmptyButLock(opts.output_dir))
      throw InputError(fmt::format("output directory '{}' exists: use --resume to continue it or --force to replace "
                                   "it",
                                   opts.output_dir));
  });
  if (opts.resume) {  // the run's own config, which the given one may only repeat
    const Config stored = loadConfigFile(dir.path("config.toml"));
    if (opts.config_path.empty() && opts.overrides.empty()) {
      cfg = stored;
    } else if (const std::string key = cfg.firstPhysicsDifference(stored); !key.empty()) {
      throw InputError(fmt::format("--resume: the given config changes {} from the run in '{}'; start a new "
                                   "run (or --from) instead",
                                   key, opts.output_dir));
    }
    cfg.validate();
  }
  // Threads: --threads, else OMP_NUM_THREADS, else measured in one process (thread_probe.hpp: the fewest that
  // step fastest here, now), over ranks as many as pay at this N (thread_model.hpp). A study passes a core
  // budget that may change while the point runs (thread_budget); the probe picks within it.
  int threads_now = opts.threads;
  std::optional<ThreadProbe> thread_probe;
  if (threads_now <= 0) {
    const char* env = std::getenv("OMP_NUM_THREADS");
    // Ranks on one machine share its cores.
    const int cores = std::max(1, omp_get_num_procs() / (stepper ? stepper->ranksHere() : 1));
    if (env && std::atoi(env) > 0) {
      threads_now = std::atoi(env);
    } else if (stepper == nullptr) {
      thread_probe.emplace(cores, cores);
    } else {
      const std::int64_t n = cfg.n;
      threads_now = usefulThreads(n, cores);
      if (threads_now < cores && !quiet)
        std::fprintf(stderr, "jamflow: N = %lld runs on %d of %d cores: one more thread would gain under %.0f %% at "
                     "this size (--threads overrides)\n",
                     static_cast<long long>(n), threads_now, cores, 100 * kMinThreadGain);
    }
  } else if (opts.thread_budget != nullptr && stepper == nullptr) {
    thread_probe.emplace(threads_now, std::max(threads_now, omp_get_num_procs()));
  }
  if (thread_probe) threads_now = thread_probe->threads();
  omp_set_num_threads(threads_now);
  // This process's steps and stepping seconds on each thread count (the summary's "threads" is the count that
  // took the most steps), in slots reserved here for the counts it can start with and up to 1024 (a study's
  // budget may grow; larger counts are booked in the last slot): no allocation while stepping.
  std::vector<std::int64_t> steps_on_threads(
      static_cast<std::size_t>(std::max({threads_now, omp_get_num_procs(), 1024})) + 1, 0);
  std::vector<double> seconds_on_threads(steps_on_threads.size(), 0.0);
  auto slotOf = [&](int t) { return std::min(static_cast<std::size_t>(std::max(t, 0)), steps_on_threads.size() - 1); };
  int probe_choice_said = thread_probe ? thread_probe->most() : 0;
  // After a probe (every few minutes at most): say when it runs on fewer threads than it may, or changed its
  // mind; like a progress line, the message is the loop's one output between output intervals.
  auto sayProbe = [&] {
    const std::vector<int>& c = thread_probe->candidates();
    const std::vector<double>& s = thread_probe->lastSpeedups();
    if (quiet || thread_probe->threads() == probe_choice_said) return;
    probe_choice_said = thread_probe->threads();
    std::string measured;
    for (std::size_t k = 1; k < c.size(); ++k)
      measured += fmt::format("{}{} threads {:.2f}x", k > 1 ? ", " : "", c[k], s[k]);
    std::fprintf(stderr, "%sjamflow: N = %lld runs on %d of %d threads: measured against one thread, %s "
                 "(--threads overrides)\n", ::isatty(STDERR_FILENO) == 1 ? "\n" : "", static_cast<long long>(cfg.n),
                 thread_probe->threads(), thread_probe->most(), measured.c_str());
  };

  // Where a checkpoint fixes the system's config, the System is replaced in place (destroyed first, then
  // built again in the same storage, to which `sys` keeps referring): never two copies of the state at once.
  std::optional<System> sys_storage(std::in_place, cfg);
  System& sys = *sys_storage;
  auto rebuildSystem = [&](const Config& c) {
    sys_storage.reset();
    sys_storage.emplace(c);
  };
  RunState state;
  std::string resumed_from;
  if (opts.resume) {
    findRunCheckpoint(dir.dir(), resumed_from);
    deserializeCheckpointFile(resumed_from, sys, state);
    const std::string current = dir.path("checkpoint.bin");
    if (resumed_from != current && fileExists(current)) {
      asWriter([&] {
        // checkpoint.bin is unreadable: keep it for inspection, but never let it replace the good previous one.
        replaceFile(current, dir.path("checkpoint.bin.corrupt"));
        std::fprintf(stderr, "jamflow: warning: checkpoint.bin was unreadable (kept as checkpoint.bin.corrupt); "
                             "resumed from checkpoint.prev.bin\n");
      });
    }
    std::error_code size_ec;
    const auto thermo_size = fs::file_size(dir.path("thermo.csv"), size_ec);
    if (size_ec || thermo_size < state.thermo_bytes)
      throw InputError(fmt::format("--resume: '{}' is missing or shorter than the checkpoint records ({} bytes); the "
                                   "run directory was modified, so it cannot be continued exactly",
                                   dir.path("thermo.csv"), state.thermo_bytes));
    const Config in_ckpt = parseConfig(state.config_toml, resumed_from);
    if (const std::string key = cfg.firstPhysicsDifference(in_ckpt); !key.empty())
      throw InputError(fmt::format("--resume: checkpoint '{}' belongs to a run with a different {}", resumed_from, key));
  } else {
    auto createOutput = [&] { asWriter([&] {
      std::error_code ec;
      fs::create_directories(opts.output_dir, ec);
      if (ec) throw InputError(fmt::format("cannot create output directory '{}': {}", opts.output_dir, ec.message()));
      const std::string probe = dir.path(".jamflow-write-test");
      writeFileAtomically(probe, "");
      fs::remove(probe, ec);
    }); };
    if (imported) {
      loadInterchangeState(sys, *imported);
      if (!quiet)
        std::fprintf(stderr, "jamflow: --from %s: N = %zu, L = %.10g, Lees-Edwards offset %.10g; lab velocities taken "
                     "at shear rate %.6g\n", opts.from_dir.c_str(), imported->size(), imported->box_length,
                     imported->offset, imported->shear_rate);
      imported.reset();
      state.start_strain = sys.box().strain();
      sys.evaluateForces(false);
      createOutput();
    } else if (!opts.from_dir.empty()) {
      std::string used;
      const Config src = parseConfig(findRunCheckpoint(opts.from_dir, used), used);
      if (src.n != cfg.n || src.phi != cfg.phi || src.dispersity != cfg.dispersity)
        throw InputError(fmt::format("--from '{}': its system (n, phi, dispersity) differs from this config",
                                     opts.from_dir));
      // Restore straight into one System and retarget it: no second copy of the state (peak memory).
      rebuildSystem(src);
      {
        RunState ignored;
        deserializeCheckpointFile(used, sys, ignored);
      }
      sys.applyConfig(cfg);
      sys.setStepCount(0);
      for (auto* a : {&sys.particles().dx_na, &sys.particles().dy_na, &sys.particles().dz_na})
        std::fill(a->begin(), a->end(), 0.0);
      state.start_strain = sys.box().strain();
      sys.evaluateForces(false);
      createOutput();
    } else {
      createOutput();  // before the (possibly long) relaxation: fail early on an unwritable directory
      sys.initialiseRandom(static_cast<std::uint64_t>(cfg.seed), quiet);
    }
    asWriter([&] {
      if (opts.force)
        for (const char* name : {"thermo.csv", "summary.json", "trajectory.h5", "checkpoint.bin", "checkpoint.prev.bin"})
          fs::remove(dir.path(name));
      writeFileAtomically(dir.path("config.toml"), cfg.toToml());
    });
    state.config_toml = cfg.toToml();
  }

  const RunSchedule schedule(cfg);
  const std::int64_t warmup_steps = schedule.warmup_steps, total_steps = schedule.total_steps;
  const std::int64_t checkpoint_every = schedule.checkpoint_every,
                     snapshot_every = schedule.snapshot_every;
  const double run_rate_dt = schedule.rate_dt;

  // The analysis and the files are rank 0's (a rank-0 mirror of the whole state feeds them: step() below).
  std::optional<OnTheFlyAnalysis> analysis_storage;
  if (writer) analysis_storage.emplace(cfg, sys);
  OnTheFlyAnalysis* analysis = writer ? &*analysis_storage : nullptr;
  if (opts.resume && writer) {
    analysis->loadState(state.analysis);
    std::vector<double>().swap(state.analysis);  // loaded: the analysis holds it now
  }

  AppendFile thermo;
  TrajectoryWriter traj;
  asWriter([&] {
    thermo.open(dir.path("thermo.csv"), opts.resume ? state.thermo_bytes : 0);
    if (!opts.resume) thermo.append(ThermoSample::csvHeader());
    if (snapshot_every > 0) traj.open(dir.path("trajectory.h5"), sys, cfg, opts.resume, state.frames);
  });
  if (stepper != nullptr) {
    if (const std::string failure = stepper->firstFailure(""); !failure.empty()) throw InputError(failure);
    stepper->start(sys);
    if (!writer) sys.particles() = Particles();  // rank 0 alone keeps the whole state (its mirror)
  }
  // One step of the point (in this process, or over the ranks; then rank 0's `sys` mirrors the state whenever
  // it is read: thermo rows, the correlators' samples, snapshots, checkpoints).
  auto stepsDone = [&] { return stepper != nullptr ? stepper->stepCount() : sys.stepCount(); };
  auto stepOnce = [&](bool measure, bool observed) {
    return stepper != nullptr ? stepper->step(measure, observed) : sys.step(measure, observed);
  };

  const auto t0 = std::chrono::steady_clock::now();
  const double wall_before = state.wall_seconds;
  auto wall = [&] { return wall_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(); };
  const std::int64_t first_step = sys.stepCount();
  auto last_progress = t0;
  // Progress: on a terminal one line rewritten in place ("\r") every 2 s; elsewhere (a log file, a pipe) a plain
  // line every 30 s, so that logs hold no carriage returns.
  const bool progress_tty = ::isatty(STDERR_FILENO) == 1;
  const auto progress_every = std::chrono::seconds(progress_tty ? 2 : 30);
  double measured_wall = 0.0;
  std::int64_t measured_steps = 0;
  auto sampleNow = [&](const ContactMeasures& m) {
    if (!writer) return;
    thermo.append(recordThermoRow(sys, m, schedule, state).csvRow(!state.thermo_without_order));
    sys.checkHealth(m.max_overlap);
  };
  auto checkpointNow = [&] {  // (over ranks, `sys` mirrors the state with its rows by then)
    if (writer) writeCheckpoint(dir, sys, state, thermo, *analysis, wall());
  };

  if (sys.stepCount() == 0 && state.samples.empty()) {
    sampleNow(stepper != nullptr ? stepper->evaluateForces(true) : sys.evaluateForces(true));
    // A checkpoint right after the set-up: the (possibly long) relaxation is never lost, and a blow-up in
    // the first interval still leaves a good state to inspect.
    if (checkpoint_every > 0) checkpointNow();
  }

  int exit_code = 0;
  try {
    while (stepsDone() < total_steps) {
      const std::int64_t next = stepsDone() + 1;
      const bool measure = schedule.thermoAt(next);
      const bool snapshot_now = snapshot_every > 0 && next % snapshot_every == 0;
      const bool checkpoint_now = checkpoint_every > 0 && next % checkpoint_every == 0 && next != total_steps;
      // Only the steps whose state is read complete their closing half kick (system.hpp); the correlators
      // read their tracers through System::Reader, which needs no settled state.
      const bool observed = measure || snapshot_now || checkpoint_now;
      if (opts.thread_budget) {
        const int b = opts.thread_budget->load(std::memory_order_relaxed);
        if (thread_probe && b > 0 && b != thread_probe->most())
          thread_probe->setMost(b);
        else if (!thread_probe && b > 0 && b != threads_now)
          omp_set_num_threads(threads_now = b);
      }
      if (thread_probe && thread_probe->threads() != threads_now) omp_set_num_threads(threads_now = thread_probe->threads());
      const auto ts0 = std::chrono::steady_clock::now();
      const ContactMeasures m = stepOnce(measure, observed);
      const double step_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - ts0).count();
      ++steps_on_threads[slotOf(threads_now)];
      seconds_on_threads[slotOf(threads_now)] += step_seconds;
      if (next > warmup_steps) {
        measured_wall += step_seconds;
        ++measured_steps;
      }
      if (thread_probe) {
        const int probes = thread_probe->probesDone();
        thread_probe->stepTook(step_seconds);
        if (thread_probe->probesDone() != probes) sayProbe();
      }
      int sig = g_signal.load();
      if (stepper != nullptr) {
        // Every rank stops on the same step; rank 0 says what it reads of the state.
        using Wanted = PointStepper::Wanted;
        Wanted wanted = !writer                     ? Wanted::nothing
                        : measure || snapshot_now   ? Wanted::state
                        : analysis->samplesAt(next, next > warmup_steps) ? Wanted::correlators
                                                                         : Wanted::nothing;
        stepper->agree(sig, wanted);
        if (checkpoint_now || sig != 0) wanted = Wanted::checkpoint;
        if (wanted != Wanted::nothing)
          stepper->mirror(sys, wanted);
        else
          sys.setStepCount(next);  // what the analysis schedules by; the state is not read on this step
      }
      if (measure) sampleNow(m);
      if (writer) analysis->sample(sys, next > warmup_steps);
      if (snapshot_now && writer) {
        analysis->snapshot(sys, next > warmup_steps);
        traj.writeFrame(sys, static_cast<double>(next) * run_rate_dt);
        state.frames = traj.frames();
      }
      if (checkpoint_now) checkpointNow();
      if (sig != 0) {
        if (stepper == nullptr) sys.settle();
        checkpointNow();
        if (!quiet)
          std::fprintf(stderr, "%sjamflow: caught signal %d at step %lld: checkpoint written; continue with --resume\n",
                       progress_tty ? "\n" : "", sig, static_cast<long long>(next));
        exit_code = 128 + sig;
        break;
      }
      if (!quiet) {
        const auto now = std::chrono::steady_clock::now();
        if (now - last_progress > progress_every || next == total_steps) {
          last_progress = now;
          const double elapsed = std::chrono::duration<double>(now - t0).count();
          const double done = static_cast<double>(next - first_step);
          const double left = static_cast<double>(total_steps - next);
          const double ns = elapsed / done / static_cast<double>(cfg.n) * 1e9;
          const std::string line = fmt::format("jamflow: strain {:.3f} / {:.3f}  ETA {}  {:.1f} ns/particle-step",
                                               static_cast<double>(next) * run_rate_dt,
                                               static_cast<double>(total_steps) * run_rate_dt,
                                               formatDuration(elapsed / done * left), ns);
          if (progress_tty)
            std::fprintf(stderr, "\r%s   ", line.c_str());
          else
            std::fprintf(stderr, "%s\n", line.c_str());
          std::fflush(stderr);
        }
      }
    }
  } catch (const NumericalError&) {
    thermo.sync();
    throw;
  }
  if (!quiet && progress_tty) std::fprintf(stderr, "\n");
  if (exit_code != 0) return exit_code;
  if (stepper != nullptr) stepper->mirror(sys, PointStepper::Wanted::checkpoint);  // for the summary, the checkpoint
  if (!writer) return 0;

  // Summary over the measured window.
  const std::size_t nsamp = state.samples.size() / ThermoSample::kFields;
  std::vector<std::vector<double>> series(ThermoSample::kFields);
  for (std::size_t s = 0; s < nsamp; ++s) {
    const ThermoSample ts = ThermoSample::fromArray(state.samples.data() + s * ThermoSample::kFields);
    if (ts.measuring < 0.5) continue;
    const auto arr = ts.asArray();
    for (int f = 0; f < ThermoSample::kFields; ++f) series[f].push_back(arr[f]);
  }
  auto stat = [&](double ThermoSample::*member) {
    return blockAverage(series[static_cast<std::size_t>(thermoFieldIndex(member))]);
  };
  const MeanError S = stat(&ThermoSample::S), P = stat(&ThermoSample::P), T = stat(&ThermoSample::T),
                  z = stat(&ThermoSample::z), power = stat(&ThermoSample::shear_power),
                  diss = stat(&ThermoSample::dissipation);
  std::string thermo_json;  // the block averages of kThermoFields' summary members, in table order
  for (const ThermoField& f : kThermoFields)
    if (f.summary) thermo_json += fmt::format("  \"{}\": {},\n", f.summary, jsonStat(stat(f.member)));
  std::array<double, kLayers> mean_layers{};
  for (int l = 0; l < kLayers; ++l) mean_layers[l] = state.layer_samples > 0 ? state.layer_sum[l] / state.layer_samples : 0;
  const double deviation = profileDeviation(mean_layers, sys.box().velocityJump());
  const double balance = diss.mean != 0 ? power.mean / diss.mean : NAN;
  const double total_wall = wall();
  const double ns_per = measured_steps > 0 ? measured_wall / static_cast<double>(measured_steps) / static_cast<double>(cfg.n) * 1e9 : NAN;
  std::string layer_list;
  for (int l = 0; l < kLayers; ++l) layer_list += fmt::format("{}{}", l ? ", " : "", jsonNumber(mean_layers[l]));
  std::string extra = analysis->summaryJson();
  if (!extra.empty()) extra = "  " + extra + ",\n";
  const auto busiest = std::max_element(steps_on_threads.begin(), steps_on_threads.end());
  const auto threads_reported = *busiest > 0 ? busiest - steps_on_threads.begin() : threads_now;
  std::string seconds_by_threads;  // {"1": s, "2": s}: this process's stepping time on each thread count used
  for (std::size_t t = 0; t < steps_on_threads.size(); ++t)
    if (steps_on_threads[t] > 0)
      seconds_by_threads += fmt::format("{}\"{}\": {}", seconds_by_threads.empty() ? "" : ", ", t,
                                        jsonNumber(seconds_on_threads[t]));
  const std::string json = fmt::format(
      "{{\n{}{}  \"energy_balance\": {},\n  \"max_profile_deviation\": {},\n"
      "  \"layer_vx\": [{}],\n  \"samples\": {},\n  \"steps\": {},\n  \"measured_strain\": {},\n  \"n\": {},\n"
      "  \"L\": {},\n  \"rate\": {},\n  \"neighbor_builds\": {},\n  \"wall_seconds\": {},\n  \"ns_per_particle_step\": {},\n"
      "  \"threads\": {},\n  \"step_seconds_by_threads\": {{{}}}\n}}\n",
      extra, thermo_json, jsonNumber(balance), jsonNumber(deviation), layer_list, series.front().size(), total_steps,
      jsonNumber(cfg.strain), cfg.n, jsonNumber(sys.box().length()), jsonNumber(cfg.rate), sys.neighborList().builds(),
      jsonNumber(total_wall), jsonNumber(ns_per), threads_reported, seconds_by_threads);
  writeCheckpoint(dir, sys, state, thermo, *analysis, total_wall);
  thermo.close();
  traj.close();
  analysis->writeResults(dir.dir());
  writeFileAtomically(dir.path("summary.json"), json);
  if (const std::string w = analysis->orderingWarning(); !w.empty())
    std::fprintf(stderr, "jamflow: warning: %s\n", w.c_str());
  if (!quiet)
    std::fprintf(stderr, "jamflow: done: S = %.5g +- %.2g, P = %.5g +- %.2g, T = %.5g +- %.2g, z = %.4g; %s\n", S.mean,
                 S.err, P.mean, P.err, T.mean, T.err, z.mean, dir.path("summary.json").c_str());
  return 0;
}

}  // namespace jamflow
