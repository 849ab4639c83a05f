// `jamflow study` driver (see study.hpp): plan, dry run with a measured speed, chained execution with
// concurrency and resume, analysis and figures.
#include "jamflow/study/study.hpp"
#include "jamflow/study/scheduler.hpp"
#include "jamflow/thread_probe.hpp"

#include <fmt/format.h>
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <numeric>
#include <thread>

#include "jamflow/decomposition.hpp"
#include "jamflow/errors.hpp"
#include "jamflow/files.hpp"
#include "jamflow/neighbor_list.hpp"
#include "jamflow/run.hpp"
#include "jamflow/trajectory.hpp"
#include "jamflow/study/analysis.hpp"
#include "jamflow/study/json.hpp"
#include "jamflow/study/study_config.hpp"

namespace fs = std::filesystem;

namespace jamflow::study {

namespace {

// ------------------------------------------------------------------------------------------------ signals
// runCommand installs its own SIGINT/SIGTERM handler at every start (and resets its flag). Between points the
// study installs this handler, which records the signal and forwards it to the run handler (so concurrently
// running points still see it), and checks the flag before starting the next point.
using SignalHandler = void (*)(int);
std::atomic<int> g_study_signal{0};
std::atomic<SignalHandler> g_run_handler{nullptr};

extern "C" void studyOnSignal(int sig) {
  g_study_signal.store(sig);
  if (SignalHandler h = g_run_handler.load()) h(sig);
}

void installStudyHandler() {
  for (int sig : {SIGINT, SIGTERM}) {
    const SignalHandler prev = std::signal(sig, studyOnSignal);
    if (prev != studyOnSignal && prev != SIG_DFL && prev != SIG_IGN && prev != SIG_ERR) g_run_handler.store(prev);
  }
}

// ------------------------------------------------------------------------------------------------- status
enum class Status { New, Done, Extend, Partial, Stale };

const char* statusName(Status s) {
  switch (s) {
    case Status::New: return "to run";
    case Status::Done: return "done";
    case Status::Extend: return "extend";
    case Status::Partial: return "partial";
    case Status::Stale: return "restart";
  }
  return "?";
}

struct PointState {
  Status status = Status::New;
  std::int64_t steps_done = 0;  // steps already made (partial/extend)
};

std::string pathIn(const std::string& dir, const std::string& rel) { return (fs::path(dir) / rel).string(); }

// Last step recorded in a thermo.csv (0 when unreadable).
std::int64_t lastThermoStep(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty() && line[0] >= '0' && line[0] <= '9') last = line;
  if (last.empty()) return 0;
  return static_cast<std::int64_t>(std::atof(last.substr(0, last.find(',')).c_str()));
}

// Status of a point directory; throws InputError when it holds a run of different physics.
PointState pointState(const std::string& dir, const StudyPoint& p) {
  PointState st;
  const std::string pdir = pathIn(dir, p.dir);
  if (!fs::exists(pdir)) return st;
  if (!fs::is_directory(pdir)) throw InputError(fmt::format("'{}' exists and is not a directory", pdir));
  const std::string cfg_path = pathIn(pdir, "config.toml");
  const bool has_ckpt = fileExists(pathIn(pdir, "checkpoint.bin")) || fileExists(pathIn(pdir, "checkpoint.prev.bin"));
  if (fileExists(cfg_path)) {
    const Config stored = loadConfigFile(cfg_path);
    if (const std::string key = p.config.firstPhysicsDifference(stored); !key.empty())
      throw InputError(fmt::format("point '{}' holds a run with a different {} than this study asks for: use a new "
                                   "output directory (or remove that point directory)",
                                   pdir, key));
    if (fileExists(pathIn(pdir, "summary.json"))) {
      if (stored.strain + 1e-12 >= p.strain || !has_ckpt) {
        st.status = Status::Done;
        return st;
      }
      st.status = Status::Extend;
      PointResult r;
      readPointSummary(pdir, r);
      st.steps_done = std::isfinite(r.steps) ? static_cast<std::int64_t>(r.steps) : 0;
      return st;
    }
  }
  if (has_ckpt && fileExists(cfg_path)) {
    st.status = Status::Partial;
    st.steps_done = lastThermoStep(pathIn(pdir, "thermo.csv"));
    return st;
  }
  st.status = fs::is_empty(pdir) ? Status::New : Status::Stale;
  return st;
}

std::string formatDuration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  if (s < 60) return fmt::format("{:.0f} s", s);
  if (s < 3600) return fmt::format("{:.0f} min {:02.0f} s", std::floor(s / 60), std::fmod(s, 60));
  if (s < 86400 * 2) return fmt::format("{:.0f} h {:02.0f} min", std::floor(s / 3600), std::fmod(s / 60, 60));
  if (s < 86400 * 365) return fmt::format("{:.1f} days", s / 86400);
  return fmt::format("{:.1f} years", s / (86400 * 365.25));
}

// -------------------------------------------------------------------------------------------------- speed
// A positive quantity tabulated at some N, interpolated log-log between them (constant beyond the ends).
double logLogAt(const std::map<std::int64_t, double>& table, std::int64_t n) {
  if (table.empty()) return NAN;
  auto hi = table.lower_bound(n);
  if (hi == table.end()) return std::prev(hi)->second;
  if (hi->first == n || hi == table.begin()) return hi->second;
  auto lo = std::prev(hi);
  const double f = std::log(static_cast<double>(n) / static_cast<double>(lo->first)) /
                   std::log(static_cast<double>(hi->first) / static_cast<double>(lo->first));
  return std::exp(std::log(lo->second) + f * (std::log(hi->second) - std::log(lo->second)));
}

struct SpeedModel {
  std::map<std::int64_t, double> ns;  // N → ns per particle-step (whole step loop, with sampling and output)
  double init_ns_per_particle = NAN;  // start-up (random packing + FIRE) per particle
  // Measured N → speed-up on `speedup_threads` threads against one (empty: the model, thread_model.hpp).
  std::map<std::int64_t, double> speedup;
  int speedup_threads = 0;
  std::string source;
  double at(std::int64_t n) const { return logLogAt(ns, n); }
  // How fast a point of n runs on a budget of t threads: within the measured sizes, linear in t up to the
  // measured count, and 1 where more threads gain under the probe's kMinGain (the point keeps one thread,
  // thread_probe.hpp); outside them the model.
  double speedupAt(std::int64_t n, int t) const {
    if (speedup.empty() || speedup_threads < 2 || n < speedup.begin()->first || n > speedup.rbegin()->first)
      return threadSpeedup(n, t);
    const int tt = std::clamp(t, 1, speedup_threads);
    const double s = 1.0 + (logLogAt(speedup, n) - 1.0) * (tt - 1) / (speedup_threads - 1);
    return s < 1.0 + ThreadProbe::kMinGain ? 1.0 : s;
  }
};

// A short run at size n (fresh temporary directory): the speed of the whole step loop and of the start-up.
// At the study's lowest rate, where almost all of a long study's steps are, with one thermo sample: at high
// rates and in a few hundred steps the thermo sampling (every output.thermo_every strain) dominates and the
// estimate came out 2-3x the production speed.
void calibrate(const StudySpec& spec, std::int64_t n, int threads, SpeedModel& model) {
  const Config& b = spec.base;
  const double rate = *std::min_element(spec.rates.begin(), spec.rates.end());
  const std::int64_t steps = std::clamp<std::int64_t>(static_cast<std::int64_t>(1e8 / static_cast<double>(n)), 200, 5000);
  const double strain = static_cast<double>(steps) * rate * b.dt;
  const std::string tmp_root = fs::temp_directory_path().string() + "/jamflow-calibrate-XXXXXX";
  std::vector<char> buf(tmp_root.begin(), tmp_root.end());
  buf.push_back('\0');
  char* made = ::mkdtemp(buf.data());
  if (!made) throw InputError("cannot create a temporary directory for the speed calibration");
  const std::string tmp = made;
  RunOptions ro;
  ro.output_dir = tmp + "/run";
  ro.threads = threads;
  ro.quiet = true;
  const std::string base_path = tmp + "/base.toml";
  writeFileAtomically(base_path, spec.base_toml);
  ro.config_path = base_path;
  ro.overrides = {fmt::format("system.n={}", n), fmt::format("system.seed={}", spec.seeds.front()),
                  fmt::format("shear.rate={:.17g}", rate), "run.warmup_strain=0", fmt::format("run.strain={:.17g}", strain),
                  fmt::format("output.thermo_every={:.17g}", strain),
                  "output.checkpoint_every=0", "output.snapshot_every=0"};
  std::fprintf(stderr, "jamflow study: measuring the speed at N = %lld with %d thread%s (%lld steps)...\n",
               static_cast<long long>(n), threads, threads == 1 ? "" : "s", static_cast<long long>(steps));
  const auto t0 = std::chrono::steady_clock::now();
  int rc = 0;
  try {
    rc = runCommand(ro);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  PointResult r;
  const bool ok = rc == 0 && readPointSummary(ro.output_dir, r);
  std::error_code ec;
  fs::remove_all(tmp, ec);
  if (!ok) throw InputError(fmt::format("speed calibration at N = {} did not finish (exit {})", n, rc));
  const double loop = r.wall_seconds;
  model.ns[n] = loop / (static_cast<double>(steps) * static_cast<double>(n)) * 1e9;
  const double init = std::max(0.0, total - loop) / static_cast<double>(n) * 1e9;
  model.init_ns_per_particle = std::isfinite(model.init_ns_per_particle) ? std::max(model.init_ns_per_particle, init) : init;
}

// `pooled_cores` > 1 (--jobs auto): the calibration also runs on that many threads, for the speed-ups.
SpeedModel buildSpeedModel(const StudySpec& spec, const std::string& dir, int threads, double given_ns,
                           int pooled_cores) {
  SpeedModel m;
  if (given_ns > 0) {
    for (auto n : spec.sizes) m.ns[n] = given_ns;
    m.init_ns_per_particle = 4000.0 * given_ns;  // FIRE start-up: a few thousand force evaluations
    m.source = fmt::format("--speed {:g} ns/particle-step (start-up assumed 4000 particle-steps per particle)", given_ns);
    return m;
  }
  // Existing finished points of this study.
  std::map<std::int64_t, std::vector<double>> same, any;
  for (const auto& p : spec.points) {
    const std::string pdir = pathIn(dir, p.dir);
    PointResult r;
    try {
      if (!readPointSummary(pdir, r)) continue;
    } catch (const InputError&) {
      continue;
    }
    if (!(r.wall_seconds > 0 && r.steps > 0)) continue;
    const double ns = r.wall_seconds / (r.steps * static_cast<double>(p.n)) * 1e9;
    const std::string js = readFile(pathIn(pdir, "summary.json"));
    const double t = Json::parse(js, pdir).numberAt("threads");
    any[p.n].push_back(ns);
    if (t == threads) same[p.n].push_back(ns);
  }
  std::vector<std::int64_t> missing;
  int from_existing = 0;
  for (auto n : spec.sizes) {
    auto& v = !same[n].empty() ? same[n] : any[n];
    if (v.empty()) {
      missing.push_back(n);
      continue;
    }
    std::sort(v.begin(), v.end());
    m.ns[n] = v[v.size() / 2];
    ++from_existing;
  }
  std::string src;
  if (from_existing > 0) src = fmt::format("median wall time per particle-step of the finished points ({} size{})",
                                           from_existing, from_existing == 1 ? "" : "s");
  if (!missing.empty()) {
    std::sort(missing.begin(), missing.end());
    std::vector<std::int64_t> cal = {missing.front()};
    if (missing.back() != missing.front()) cal.push_back(missing.back());
    SpeedModel measured;
    for (auto n : cal) calibrate(spec, n, threads, measured);
    for (auto n : missing) m.ns[n] = measured.at(n);
    m.init_ns_per_particle = measured.init_ns_per_particle;
    std::string sizes;
    for (auto n : cal) sizes += fmt::format("{}{} ({:.0f} ns)", sizes.empty() ? "" : ", ", n, measured.ns[n]);
    src += fmt::format("{}calibration runs of this build at N = {}{}", src.empty() ? "" : "; ", sizes,
                       cal.size() < missing.size() ? " (log-log interpolation between them)" : "");
    if (pooled_cores > 1 && threads == 1) {
      SpeedModel many;
      std::string gains;
      for (auto n : cal) {
        calibrate(spec, n, pooled_cores, many);
        m.speedup[n] = measured.ns[n] / many.ns[n];
        gains += fmt::format("{}{} {:.2f}x", gains.empty() ? "" : ", ", n, m.speedup[n]);
      }
      m.speedup_threads = pooled_cores;
      src += fmt::format("; on {} threads against one, measured: N = {} (a point keeps one thread where more do "
                         "not pay)", pooled_cores, gains);
    }
  }
  if (!std::isfinite(m.init_ns_per_particle)) m.init_ns_per_particle = 4000.0 * m.at(spec.sizes.front());
  m.source = src;
  return m;
}

// Chains (indices into spec.chains) longest first by particle-steps.
std::vector<std::size_t> chainsLongestFirst(const StudySpec& spec, std::vector<double>& cost) {
  std::vector<std::size_t> order(spec.chains.size());
  cost.assign(spec.chains.size(), 0.0);
  for (std::size_t c = 0; c < spec.chains.size(); ++c) {
    order[c] = c;
    for (int pi : spec.chains[c].points) cost[c] += spec.points[static_cast<std::size_t>(pi)].particleSteps();
  }
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return cost[a] > cost[b]; });
  return order;
}

// The chains of each group of ranks: in `order`, each to the group with the least cost so far (the lowest
// group on a tie): the longest-processing-time rule, fixed before anything runs.
std::vector<std::vector<std::size_t>> assignChains(const std::vector<std::size_t>& order, const std::vector<double>& cost,
                                                   int groups) {
  std::vector<std::vector<std::size_t>> mine(static_cast<std::size_t>(groups));
  std::vector<double> load(static_cast<std::size_t>(groups), 0.0);
  for (std::size_t c : order) {
    const auto g = static_cast<std::size_t>(std::min_element(load.begin(), load.end()) - load.begin());
    mine[g].push_back(c);
    load[g] += cost[c];
  }
  return mine;
}

// The largest of the shares' summed costs.
double longestShare(const std::vector<std::vector<std::size_t>>& shares, const std::vector<double>& cost) {
  double most = 0.0;
  for (const auto& share : shares) {
    double t = 0.0;
    for (std::size_t c : share) t += cost[c];
    most = std::max(most, t);
  }
  return most;
}

// Longest-processing-time assignment of chain costs to `jobs` workers; returns the makespan.
double makespan(const std::vector<double>& costs, int jobs) {
  std::vector<std::size_t> order(costs.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return costs[a] > costs[b]; });
  return longestShare(assignChains(order, costs, std::max(1, jobs)), costs);
}

int totalThreads(int requested) {
  if (requested > 0) return requested;
  if (const char* env = std::getenv("OMP_NUM_THREADS"); env && std::atoi(env) > 0) return std::atoi(env);
  return std::max(1, omp_get_num_procs());
}

// ----------------------------------------------------------------------------------------------- figures
// Debian's interpreter first (the figure dependencies are Debian packages), then whatever python3 is on PATH.
std::string pythonInterpreter() {
  if (const char* env = std::getenv("JAMFLOW_PYTHON"); env && *env) return env;
  if (fileExists("/usr/bin/python3")) return "/usr/bin/python3";
  return "python3";
}

std::string shellQuote(const std::string& s);

bool pythonHasMatplotlib(const std::string& python) {
  const std::string cmd = shellQuote(python) + " -c 'import matplotlib' >/dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

std::string shellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

}  // namespace

std::string findFiguresScript(const std::string& hint) {
  if (!hint.empty()) return fileExists(hint) ? hint : "";
  if (const char* env = std::getenv("JAMFLOW_FIGURES"); env && fileExists(env)) return env;
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    fs::path d = exe.parent_path();
    for (int up = 0; up < 5 && !d.empty(); ++up, d = d.parent_path()) {
      // The source tree's scripts/, or an installed prefix's share/jamflow/scripts/ (cmake --install).
      for (const fs::path& cand : {d / "scripts" / "figures.py", d / "share" / "jamflow" / "scripts" / "figures.py"})
        if (fs::exists(cand, ec)) return cand.string();
      if (d == d.parent_path()) break;
    }
  }
  const fs::path cwd = fs::current_path(ec) / "scripts" / "figures.py";
  if (!ec && fs::exists(cwd, ec)) return cwd.string();
  return "";
}

// Analyse the finished points of DIR (unfinished ones are left out with a note), write summary.csv and
// exponents.json, and draw the figures unless --no-figures.
int analyseAndDraw(const std::string& dir, const StudySpec& spec, const StudyOptions& opts,
                   std::chrono::steady_clock::time_point t_start) {
  auto log = [&](const std::string& line) {
    if (!opts.quiet) std::fprintf(stderr, "%s\n", line.c_str());
  };
  const StudyAnalysis a = analyseStudy(dir, spec);
  writeFileAtomically(pathIn(dir, "summary.csv"), a.summary_csv);
  writeFileAtomically(pathIn(dir, "exponents.json"), a.exponents_json);
  for (const auto& n : a.notes) log("jamflow study: note: " + n);
  {
    const Json ex = Json::parse(a.exponents_json, "exponents.json");
    std::string line;
    for (const char* k : {"inv_delta_S", "inv_delta_P", "y_T", "beta", "y_D", "alpha", "z", "inv_y_S", "inv_y_P",
                          "inv_y_rate"}) {
      const Json* e = ex.find(k);
      const double v = e ? e->numberAt("value") : NAN, er = e ? e->numberAt("err") : NAN;
      line += std::isfinite(v) ? fmt::format("  {} = {:.3f}{}", k, v, std::isfinite(er) ? fmt::format(" +- {:.3f}", er) : "")
                               : fmt::format("  {} = n/a", k);
    }
    log("jamflow study: exponents:" + line);
  }
  log(fmt::format("jamflow study: {} points finished ({} in this session); wrote {} and {}", a.points.size(),
                  formatDuration(std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count()),
                  pathIn(dir, "summary.csv"), pathIn(dir, "exponents.json")));

  if (!opts.no_figures) {
    const std::string script = findFiguresScript(opts.figures_script);
    if (script.empty()) {
      log("jamflow study: note: scripts/figures.py not found (set JAMFLOW_FIGURES=/path/to/figures.py); no figures");
    } else if (const std::string py = pythonInterpreter(); !pythonHasMatplotlib(py)) {
      log("jamflow study: note: " + py + " with matplotlib is not available; no figures (install python3-matplotlib "
          "and run: python3 " + script + " " + dir + ")");
    } else {
      const std::string cmd = shellQuote(py) + " " + shellQuote(script) + " " + shellQuote(dir);
      const int frc = std::system(cmd.c_str());
      if (frc != 0)
        log(fmt::format("jamflow study: note: the figure script failed (exit {}); rerun: {}", frc, cmd));
      else
        log("jamflow study: figures in " + pathIn(dir, "figures"));
    }
  }
  return 0;
}

int studyCommand(const StudyOptions& opts) {
  StudyRanks* const ranks = opts.ranks;
  // The process that holds the study directory: the only one, or rank 0 of the world.
  const bool head = ranks == nullptr || ranks->rank() == 0;
  if (ranks == nullptr && opts.ranks_per_point > 1)
    throw InputError(fmt::format("--ranks-per-point {} runs a study's points over MPI ranks: start it with mpirun -np R "
                                 "(R a multiple of {}); docs/parallel.md",
                                 opts.ranks_per_point, opts.ranks_per_point));
  if (ranks != nullptr && opts.jobs > 1)
    throw InputError(fmt::format("--jobs {}: over MPI ranks each group of ranks runs one chain at a time (--ranks-per-point "
                                 "K: R/K groups); leave --jobs out",
                                 opts.jobs));
  if (opts.study_path.empty()) throw InputError("missing study file: jamflow study STUDY.toml -o DIR");
  if (opts.output_dir.empty()) throw InputError("missing output directory: use -o DIR");
  if (opts.jobs < 0) throw InputError(fmt::format("--jobs {} must be >= 1 (or 0: auto)", opts.jobs));
  if (opts.threads < 0) throw InputError(fmt::format("--threads {} must be >= 1", opts.threads));
  if (opts.speed_ns < 0) throw InputError(fmt::format("--speed {} must be > 0", opts.speed_ns));
  // Over ranks, only the head dry-runs or analyses (the others have nothing to do and end).
  if (!head && (opts.dry_run || opts.analyze_only)) return 0;
  // Over ranks every rank reads the study file (on a shared file system); a rank that cannot, or that read other
  // text (the chains' shares are computed from it), stops every rank with one line.
  const StudySpec spec = [&] {
    if (ranks == nullptr || opts.dry_run || opts.analyze_only) return loadStudyFile(opts.study_path);  // one reader
    StudySpec loaded;
    std::string error;
    try {
      loaded = loadStudyFile(opts.study_path);
    } catch (const std::exception& e) {
      error = e.what();
    }
    if (const std::string failure = ranks->firstFailure(error); !failure.empty()) throw InputError(failure);
    std::vector<std::int64_t> hash = {static_cast<std::int64_t>(std::hash<std::string>{}(loaded.text) >> 1), 0};
    hash[1] = -hash[0];
    ranks->combine(hash, true);  // the largest hash and the largest negated hash: equal only if all agree
    if (hash[0] != -hash[1])
      throw InputError(fmt::format("the MPI ranks read different texts from '{}' (it changed while they read it, or "
                                   "the ranks see different files): start the study again",
                                   opts.study_path));
    return loaded;
  }();
  const std::string dir = opts.output_dir;

  // Over ranks: --threads is per rank (default: this machine's cores shared among the ranks on it), one chain at
  // a time per group.
  const int total = ranks != nullptr ? (opts.threads > 0 ? opts.threads : std::max(1, totalThreads(0) / ranks->ranksHere()))
                                     : totalThreads(opts.threads);
  const bool auto_jobs = opts.jobs == 0 && ranks == nullptr;
  int jobs = ranks != nullptr ? 1 : std::min<int>(auto_jobs ? total : opts.jobs, static_cast<int>(spec.chains.size()));
  jobs = std::max(1, jobs);
  if (jobs > total) {
    std::fprintf(stderr, "jamflow study: --jobs %d exceeds the %d available threads; using %d jobs\n", opts.jobs, total,
                 total);
    jobs = total;
  }
  if (jobs > 1 && spec.base.snapshot_every > 0) {
    if (!trajectoryWritersMayShareAProcess()) {
      std::fprintf(stderr, "jamflow study: this HDF5 library is not thread-safe; running one job at a time\n");
      jobs = 1;
    }
  }
  // auto: every worker starts on one thread and the pool hands out the rest (scheduler.hpp).
  const bool pooled = auto_jobs && total > 1;
  const int threads = pooled ? 1 : std::max(1, total / jobs);
  const int groups = ranks != nullptr ? ranks->groups() : 1;
  const int per_group = ranks != nullptr ? ranks->ranksPerGroup() : 1;
  const std::string jobs_label =
      ranks != nullptr ? fmt::format("{} group{} of {} MPI rank{} x {} thread{}", groups, groups == 1 ? "" : "s",
                                     per_group, per_group == 1 ? "" : "s", threads, threads == 1 ? "" : "s")
      : pooled ? fmt::format("--jobs auto ({} workers on {} cores)", jobs, total)
               : fmt::format("--jobs {} ({} thread{} each)", jobs, threads, threads == 1 ? "" : "s");
  std::vector<double> cost;
  const std::vector<std::size_t> order = chainsLongestFirst(spec, cost);
  const std::string base_path = pathIn(dir, "base-config.toml");

  // The head's set-up; over ranks, every rank learns whether it failed before any of them goes on.
  const bool exists = head && fs::exists(dir);
  DirectoryLock study_lock;  // one writer per study directory (each point's run also locks its own)
  std::vector<PointState> states(spec.points.size());
  std::string setup_error;
  try {
    if (head) {
      if (exists && !fs::is_directory(dir)) throw InputError(fmt::format("output '{}' exists and is not a directory", dir));
      if (!opts.dry_run) study_lock = DirectoryLock(dir, "study");  // a dry run only reads
      if (!opts.resume && !opts.dry_run && !opts.analyze_only && !directoryEmptyButLock(dir))
        throw InputError(fmt::format("output directory '{}' exists: use --resume to continue that study (finished "
                                     "points are kept), or choose a new directory",
                                     dir));
      // Over groups of K > 1 ranks, every point must split into K parts (cells per side against the grid).
      if (per_group > 1)
        for (const StudyPoint& p : spec.points) {
          try {
            chooseProcessorGrid(per_group,
                                NeighborList::cellsPerSide(p.config.boxLength(), p.config.largeDiameter() + p.config.skin));
          } catch (const InputError& e) {
            throw InputError(fmt::format("point {} cannot run on --ranks-per-point {}: {}", p.dir, per_group,
                                         e.what()));
          }
        }
      // States of all points (also checks that existing point directories belong to this study).
      if (exists)
        for (std::size_t i = 0; i < spec.points.size(); ++i) states[i] = pointState(dir, spec.points[i]);
      if (!opts.dry_run && !opts.analyze_only) {
        std::error_code ec;
        fs::create_directories(dir, ec);
        if (ec) throw InputError(fmt::format("cannot create output directory '{}': {}", dir, ec.message()));
        writeFileAtomically(pathIn(dir, "study.toml"), spec.text);
        writeFileAtomically(base_path, spec.base_toml);
        // Over ranks the chains' directories are made here, so that a group's first rank has nothing to make
        // alone while its partners wait for it.
        if (ranks != nullptr)
          for (const StudyPoint& p : spec.points) fs::create_directories(fs::path(pathIn(dir, p.dir)).parent_path());
      }
    }
  } catch (const std::exception& e) {
    if (ranks == nullptr || opts.dry_run || opts.analyze_only) throw;  // then the head is alone
    setup_error = e.what()[0] != '\0' ? e.what() : "the study's set-up failed";
  }
  if (ranks != nullptr && !opts.dry_run && !opts.analyze_only)
    if (const std::string failure = ranks->firstFailure(setup_error); !failure.empty()) throw InputError(failure);

  // ---------------------------------------------------------------------------------------------- dry run
  if (opts.dry_run) {
    const SpeedModel speed = buildSpeedModel(spec, dir, threads, opts.speed_ns, pooled ? total : 0);
    std::printf("jamflow study %s -o %s: %zu points in %zu chains (sizes x seeds), rates high -> low\n",
                opts.study_path.c_str(), dir.c_str(), spec.points.size(), spec.chains.size());
    std::printf("%-30s %8s %9s %8s %8s %12s %12s %8s %14s\n", "point", "N", "rate", "warmup", "strain", "steps",
                "part.-steps", "status", "est. time");
    std::vector<ChainWork> chain_work(spec.chains.size());
    double all_ps = 0.0, left_ps = 0.0;
    for (std::size_t i = 0; i < spec.points.size(); ++i) {
      const StudyPoint& p = spec.points[i];
      const std::int64_t steps = p.steps();
      std::int64_t left = steps;
      if (states[i].status == Status::Done) left = 0;
      if (states[i].status == Status::Partial || states[i].status == Status::Extend)
        left = std::max<std::int64_t>(0, steps - states[i].steps_done);
      const double ps = static_cast<double>(steps) * static_cast<double>(p.n);
      const double left_p = static_cast<double>(left) * static_cast<double>(p.n);
      double t = left_p * speed.at(p.n) * 1e-9;
      if (p.position == 0 && (states[i].status == Status::New || states[i].status == Status::Stale))
        t += speed.init_ns_per_particle * static_cast<double>(p.n) * 1e-9;
      chain_work[static_cast<std::size_t>(p.chain)].n.push_back(p.n);
      chain_work[static_cast<std::size_t>(p.chain)].seconds.push_back(t);
      all_ps += ps;
      left_ps += left_p;
      std::printf("%-30s %8lld %9s %8.3g %8.3g %12.4g %12.4g %8s %14s\n", p.dir.c_str(), static_cast<long long>(p.n),
                  rateLabel(p.rate).c_str(), p.warmup_strain, p.strain, static_cast<double>(steps), ps,
                  statusName(states[i].status), formatDuration(t).c_str());
    }
    std::vector<double> chain_cost;
    for (const ChainWork& c : chain_work) chain_cost.push_back(std::accumulate(c.seconds.begin(), c.seconds.end(), 0.0));
    // Over ranks: the groups' fixed shares of the chains, each point K times as fast as on one rank (an upper
    // bound on the speed: docs/scaling.md gives the measured efficiency).
    const double wall = pooled             ? simulateMakespan(chain_work, total,
                                                                [&](std::int64_t n, int t) { return speed.speedupAt(n, t); })
                        : ranks != nullptr ? longestShare(assignChains(order, cost, groups), chain_cost) / per_group
                                           : makespan(chain_cost, jobs);
    double cpu = 0.0;
    for (double c : chain_cost) cpu += c;
    std::printf("speed: %s\n", speed.source.c_str());
    for (const auto& [n, ns] : speed.ns)
      std::printf("  N = %-8lld %8.1f ns per particle-step with %d thread%s\n", static_cast<long long>(n), ns, threads,
                  threads == 1 ? "" : "s");
    // With one thread per point the chain costs are single-thread work, whose share per core is the ideal.
    const std::string ideal = pooled ? fmt::format(" (ideal on {} cores: {})", total, formatDuration(cpu / total))
                              : ranks != nullptr && per_group > 1
                                  ? fmt::format(" (each point assumed {} times as fast on its {} ranks)", per_group, per_group)
                                  : "";
    std::printf("total: %.4g particle-steps (%.4g remaining); estimated wall time %s with %s; sum over chains %s%s\n",
                all_ps, left_ps, formatDuration(wall).c_str(), jobs_label.c_str(), formatDuration(cpu).c_str(),
                ideal.c_str());
    return 0;
  }

  if (opts.analyze_only) {
    if (!exists) throw InputError(fmt::format("--analyze-only: no study directory '{}'", dir));
    return analyseAndDraw(dir, spec, opts, std::chrono::steady_clock::now());
  }

  // ---------------------------------------------------------------------------------------------- execute
  // The chains this process runs: all of them, taken in order by whichever worker is free; over ranks, the
  // group's fixed share.
  const std::vector<std::size_t> queue = ranks != nullptr ? assignChains(order, cost, groups)[static_cast<std::size_t>(ranks->group())]
                                                          : order;
  const bool leads = ranks == nullptr || ranks->leadsGroup();
  // "[k/n]": the points finished of all of them; over several groups, of this group's share.
  std::size_t share_points = 0;
  for (std::size_t c : queue) share_points += spec.chains[c].points.size();
  auto counted = [&, share_points](int k) {
    return groups > 1 ? fmt::format("[{}/{} of group {}]", k, share_points, ranks->group())
                      : fmt::format("[{}/{}]", k, spec.points.size());
  };

  std::mutex log_mutex;
  auto log = [&](const std::string& s) {
    if (opts.quiet || !leads) return;
    std::lock_guard<std::mutex> lock(log_mutex);
    std::fprintf(stderr, "%s\n", s.c_str());
  };
  const std::size_t npoints = spec.points.size();
  std::atomic<int> completed{0};
  std::atomic<bool> stop{false};
  std::atomic<int> interrupt_rc{0};
  // Points that failed (exit 2: bad input, a busy or broken directory; exit 3: numerical): each stops the rest
  // of its chain (the next rate starts from its state), the other chains go on, and the study ends non-zero
  // naming them.
  struct FailedPoint {
    std::string dir, reason;
    int code;
  };
  std::vector<FailedPoint> failed_points;
  std::mutex failed_mutex;
  auto fail = [&](const StudyPoint& p, const StudyChain& c, const std::string& reason, int code) {
    if (!leads) return;
    log(fmt::format("jamflow study: {}: {}: {}; the rest of the N = {}, seed {} chain is skipped{}", p.dir,
                    code == 3 ? "numerical failure" : "failed", reason, c.n, c.seed,
                    code == 3 ? " (the last good checkpoint is kept)" : ""));
    std::lock_guard<std::mutex> guard(failed_mutex);
    failed_points.push_back({p.dir, reason, code});
  };
  std::atomic<std::size_t> next_chain{0};
  std::exception_ptr first_error;
  std::mutex error_mutex;

  // The handlers of the caller are restored when the points are done (or on an exception).
  struct RestoreSignals {
    SignalHandler old_int = std::signal(SIGINT, studyOnSignal);
    SignalHandler old_term = std::signal(SIGTERM, studyOnSignal);
    bool done = false;
    void restore() {
      if (done) return;
      std::signal(SIGINT, old_int == SIG_ERR ? SIG_DFL : old_int);
      std::signal(SIGTERM, old_term == SIG_ERR ? SIG_DFL : old_term);
      done = true;
    }
    ~RestoreSignals() { restore(); }
  } restore_signals;
  g_study_signal.store(0);
  installStudyHandler();
  if (head)
    log(fmt::format("jamflow study: {} points in {} chains -> {}  ({})", npoints, spec.chains.size(), dir, jobs_label));
  CorePool pool(total, jobs);
  const auto t_start = std::chrono::steady_clock::now();

  // A signal that arrives while a point is still starting up (before its run loop installed the run handler,
  // which also clears the run's flag) would otherwise be noticed only when that point ends: keep forwarding it
  // to the run handler until every worker has stopped.
  std::atomic<bool> workers_done{false};
  std::thread monitor([&] {
    while (!workers_done.load()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
      if (const int sig = g_study_signal.load(); sig != 0) {
        installStudyHandler();  // also picks up the handler of a run that has started since
        if (SignalHandler h = g_run_handler.load()) h(sig);
      }
    }
  });

  auto worker = [&](int w) {
    while (!stop.load()) {
      const std::size_t ci = next_chain.fetch_add(1);
      if (ci >= queue.size()) {
        if (pooled) pool.retire(w);
        return;
      }
      const StudyChain& chain = spec.chains[queue[ci]];
      for (int pi : chain.points) {
        if (stop.load()) return;
        const StudyPoint& p = spec.points[static_cast<std::size_t>(pi)];
        // The point's state and whether a signal came, as the group's first rank sees them: its partners do
        // what it does (over ranks, the next point starts on all of them or on none).
        PointState st;
        std::string state_error;
        if (leads) {
          try {
            st = pointState(dir, p);
          } catch (const std::exception& e) {
            state_error = e.what();
          }
        }
        installStudyHandler();
        int sig = g_study_signal.load();
        if (ranks != nullptr) {
          std::vector<std::int64_t> seen = {static_cast<std::int64_t>(st.status), st.steps_done, state_error.empty() ? 0 : 1, sig};
          ranks->shareInGroup(seen);
          st.status = static_cast<Status>(seen[0]);
          st.steps_done = seen[1];
          if (seen[2] != 0) {
            fail(p, chain, state_error, 2);
            break;
          }
          sig = static_cast<int>(seen[3]);
        } else if (!state_error.empty()) {
          std::lock_guard<std::mutex> lock(error_mutex);
          if (!first_error) first_error = std::make_exception_ptr(InputError(state_error));
          stop.store(true);
          return;
        }
        if (st.status == Status::Done) {
          if (leads) {
            const int k = completed.fetch_add(1) + 1;
            log(fmt::format("{} {}: finished earlier, kept", counted(k), p.dir));
          }
          continue;
        }
        RunOptions ro;
        ro.config_path = base_path;
        ro.output_dir = pathIn(dir, p.dir);
        ro.overrides = p.overrides;
        ro.threads = threads;
        ro.quiet = opts.quiet || jobs > 1 || groups > 1;
        if (pooled) {
          pool.startPoint(w, p.n);
          ro.thread_budget = pool.budget(w);
          ro.threads = ro.thread_budget->load();
        }
        if (st.status == Status::Partial || st.status == Status::Extend) {
          ro.resume = true;
        } else {
          ro.force = st.status == Status::Stale;
          if (!p.from_dir.empty()) ro.from_dir = pathIn(dir, p.from_dir);
        }
        const char* what = st.status == Status::Partial  ? "resuming from its checkpoint"
                           : st.status == Status::Extend ? "extending to the longer strain"
                           : st.status == Status::Stale  ? "restarting (no checkpoint)"
                           : p.from_dir.empty()          ? "starting from a random packing"
                                                         : "starting from the previous rate";
        if (sig != 0) {
          interrupt_rc.store(128 + sig);
          stop.store(true);
          return;
        }
        log(fmt::format("[start] {}: {} steps, {}", p.dir, p.steps(), what));
        const auto t0 = std::chrono::steady_clock::now();
        int rc = 0;
        struct EndPoint {  // the point's extra cores go back to the pool however it ends
          CorePool* pool;
          int w;
          ~EndPoint() {
            if (pool) pool->endPoint(w);
          }
        } end_point{pooled ? &pool : nullptr, w};
        try {
          if (ranks == nullptr) {
            std::filesystem::create_directories(fs::path(ro.output_dir).parent_path());
            rc = runCommand(ro);
          } else {
            rc = ranks->runPoint(ro);
          }
        } catch (const NumericalError& e) {
          fail(p, chain, e.what(), 3);
          break;
        } catch (const std::exception& e) {
          fail(p, chain, e.what(), 2);
          break;
        }
        if (rc != 0) {
          interrupt_rc.store(rc);
          stop.store(true);
          return;
        }
        if (!leads) continue;
        const int k = completed.fetch_add(1) + 1;
        // A finished point keeps its final checkpoint.bin (the next rate starts from it, --resume can extend
        // it); the backup of the one before is no longer needed (with the dynamics state it is large).
        std::error_code rm_ec;
        fs::remove(pathIn(ro.output_dir, "checkpoint.prev.bin"), rm_ec);
        PointResult r;
        try {  // for the log line only: over ranks a throw here would leave the group's partners waiting
          readPointSummary(ro.output_dir, r);
        } catch (const std::exception&) {
        }
        log(fmt::format("{} {}: done in {:.1f} s: S = {:.5g} +- {:.2g}, P = {:.5g}, T = {:.4g}, z = {:.4g}",
                        counted(k), p.dir,
                        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), r.S, r.S_err, r.P,
                        r.T, r.z));
      }
    }
  };
  try {
    if (jobs == 1) {
      worker(0);
    } else {
      std::vector<std::thread> workers;
      for (int j = 0; j < jobs; ++j) workers.emplace_back(worker, j);
      for (auto& t : workers) t.join();
    }
  } catch (...) {
    workers_done.store(true);
    monitor.join();
    throw;
  }
  workers_done.store(true);
  monitor.join();
  restore_signals.restore();
  if (first_error) std::rethrow_exception(first_error);
  int rc = interrupt_rc.load();
  if (rc == 0 && g_study_signal.load() != 0) rc = 128 + g_study_signal.load();
  int done_points = completed.load();
  if (ranks != nullptr) {
    // Every group's count, code and failed points, to the head (the groups that finish first wait asleep).
    std::vector<std::int64_t> counts = {done_points};
    ranks->combine(counts, false);
    std::vector<std::int64_t> codes = {rc};
    ranks->combine(codes, true);
    done_points = static_cast<int>(counts[0]);
    rc = static_cast<int>(codes[0]);
    std::string mine;
    for (const auto& f : failed_points) {
      std::string reason = f.reason;
      std::replace_if(reason.begin(), reason.end(), [](char c) { return c == '\t' || c == '\n'; }, ' ');
      mine += fmt::format("{}\t{}\t{}\n", f.code, f.dir, reason);
    }
    const std::string all = ranks->gatherText(mine);
    failed_points.clear();
    for (std::size_t at = 0; at < all.size();) {
      const std::size_t end = all.find('\n', at), tab1 = all.find('\t', at), tab2 = all.find('\t', tab1 + 1);
      failed_points.push_back({all.substr(tab1 + 1, tab2 - tab1 - 1), all.substr(tab2 + 1, end - tab2 - 1),
                               std::atoi(all.substr(at, tab1 - at).c_str())});
      at = end + 1;
    }
  }
  if (rc != 0) {
    if (head)
      std::fprintf(stderr,
                   "jamflow study: interrupted (%d of %zu points finished); continue with: jamflow study %s -o %s "
                   "--resume\n",
                   done_points, npoints, opts.study_path.c_str(), dir.c_str());
    return rc;
  }

  // The head analyses; over ranks the others wait for its code, so that every rank ends alike.
  int code = 0;
  std::string analysis_error;
  if (head) {
    try {
      code = analyseAndDraw(dir, spec, opts, t_start);
      if (code == 0 && !failed_points.empty()) {
        code = 3;
        for (const auto& f : failed_points) {
          std::fprintf(stderr, "jamflow study: point %s failed (exit %d): %s\n", f.dir.c_str(), f.code, f.reason.c_str());
          if (f.code == 2) code = 2;
        }
        std::fprintf(stderr,
                     "jamflow study: %zu point%s failed (above; the rest of each one's chain was skipped, the other "
                     "chains finished); fix the cause and continue with --resume\n",
                     failed_points.size(), failed_points.size() == 1 ? "" : "s");
      }
    } catch (const std::exception& e) {
      if (ranks == nullptr) throw;
      analysis_error = e.what();
    }
  }
  if (ranks != nullptr) {
    std::vector<std::int64_t> ending = {code, analysis_error.empty() ? 0 : 1};
    ranks->combine(ending, true);
    if (!analysis_error.empty()) throw InputError(analysis_error);
    if (ending[1] != 0) return 2;
    code = static_cast<int>(ending[0]);
  }
  return code;
}

}  // namespace jamflow::study
