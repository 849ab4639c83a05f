// OnTheFlyAnalysis: C_V(t) and the non-affine MSD by multiple-tau correlators over a fixed tracer subset,
// H(r), ξ and slab pictures at trajectory frames; τ, τ_int, D, D_y, D_z, l_c, ξ with errors (docs/analysis.md).
//   tracers   K = min(N, 2048) particles with ids ⌊k N / K⌋ (k = 0 … K−1), tracked by id across spatial sorts
//   C_V       MultiTau<float>, p = 16, averaging; channels v_x, v_y, v_z of the K tracers
//   MSD       MultiTau<double>, p = 8, decimation; channels δx, δy, δz (dx_na …) of the K tracers
//   sampling  every round(output.correlation_dt / dt) steps (default 0.1 time units); lags are multiples of it
//   lags      one sample spacing … at least max(10/γ̇, measured run length); levels fixed at construction
//   errors    the measured steps are cut into 8 blocks (of the planned length); each block keeps its own
//             correlator sums (a pair counts in the block of its later time); jackknife over blocks
// JAMFLOW_ANALYSIS=off in the environment switches the module off (for measuring its overhead).
#include "jamflow/analysis/on_the_fly.hpp"

#include <fmt/format.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <limits>

#include <omp.h>
#include <time.h>

#include "jamflow/format.hpp"
#include "jamflow/analysis/dynamics.hpp"
#include "jamflow/analysis/heterogeneity.hpp"
#include "jamflow/analysis/multitau.hpp"
#include "jamflow/analysis/pair_correlation.hpp"
#include "jamflow/analysis/snapshot_analysis.hpp"
#include "jamflow/analysis/picture.hpp"
#include "jamflow/analysis/state_io.hpp"
#include "jamflow/errors.hpp"
#include "jamflow/files.hpp"

namespace jamflow {

using namespace analysis;

namespace {

constexpr std::size_t kMaxTracers = 2048;
constexpr int kPv = 16;      // C_V correlator points per level
constexpr int kPr = 8;       // MSD correlator points per level
constexpr int kBlocks = 8;   // time blocks for the jackknife
constexpr double kSlabHalfThickness = 1.5;
constexpr std::uint64_t kStateMagic = 0x4a464f5446310004ULL;  // "JFOTF1", version 4
constexpr std::uint64_t kStateMagicV3 = 0x4a464f5446310003ULL;  // version 3: H(r) only (SnapshotAnalysis)
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// CPU time of the calling thread (unlike wall time, not inflated when a loaded machine deschedules it).
double threadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

int levelsFor(std::int64_t lag_steps, int p) {
  int l = 1;
  while (MultiTau<double>::lag(l - 1, p - 1) < lag_steps && l < 48) ++l;
  return l;
}

std::string jsonNum(double v) { return jsonNumber(v, 10); }
std::string jsonStat(const char* key, double mean, double err) {
  return fmt::format("\"{}\": {}", key, jsonMeanErr(mean, err, 10));
}
std::string csvNum(double v) { return csvNumber(v, 10); }

std::string tableCsv(const char* header, const CorrTable& t) {
  std::string out = header;
  for (std::size_t k = 0; k < t.size(); ++k)
    out += fmt::format("{},{},{},{},{}\n", csvNum(t.t[k]), csvNum(t.value[k][0]), csvNum(t.value[k][1]),
                       csvNum(t.value[k][2]), csvNum(t.value[k][3]));
  return out;
}

void saveSlab(StateWriter& w, const Slab& s) {
  w.i64(s.step);
  w.num(s.time);
  w.num(s.box_length);
  w.num(s.offset);
  for (const auto* v : {&s.x, &s.y, &s.z, &s.radius, &s.m}) w.vec(*v);
}
void loadSlab(StateReader& r, Slab& s) {
  s.step = r.i64();
  s.time = r.num();
  s.box_length = r.num();
  s.offset = r.num();
  for (auto* v : {&s.x, &s.y, &s.z, &s.radius, &s.m}) r.vec(*v);
}

}  // namespace

struct OnTheFlyAnalysis::Impl {
  bool enabled = true;
  std::size_t n = 0, K = 0;
  double dt = 0;
  std::int64_t planned_steps = 0;  // planned measured samples
  std::int64_t every = 1;          // steps per sample
  // Tracers: tracer k has id tracer_id[k]; gather plan (slot, tracer) sorted by storage slot.
  std::vector<std::int64_t> tracer_id;
  std::vector<std::int32_t> tracer_of_id;
  std::vector<std::uint32_t> gather_slot, gather_tracer;
  MultiTau<float> vcorr;
  MultiTau<double> rcorr;
  std::vector<float> vbuf;
  std::vector<double> rbuf;
  std::int64_t block_len = 1, measured = 0;
  std::vector<double> vsum, vcnt, rsum, rcnt;  // [block][slot][group] and [block][slot]
  SnapshotAnalysis snaps;
  Slab first, last;
  double sample_seconds = 0, sample_cpu_seconds = 0, sample_calls = 0, snapshot_seconds = 0, snapshot_calls = 0;

  std::size_t vslots() const { return vcorr.slots(); }
  std::size_t rslots() const { return rcorr.slots(); }
  std::size_t blocks() const { return vcnt.size() / vslots(); }

  void remap(const System::Reader& p) {
    gather_slot.clear();
    gather_tracer.clear();
    for (std::size_t s = 0; s < p.size(); ++s) {
      const std::int64_t id = p.id()[s];
      if (id < 0 || static_cast<std::size_t>(id) >= n) throw NumericalError("analysis: particle id out of range");
      const std::int32_t t = tracer_of_id[static_cast<std::size_t>(id)];
      if (t >= 0) {
        gather_slot.push_back(static_cast<std::uint32_t>(s));
        gather_tracer.push_back(static_cast<std::uint32_t>(t));
      }
    }
  }

  // Fill vbuf (velocities) or rbuf (displacements); false if the storage order changed since the last remap
  // (every tracer's id is checked; both halves read the same slots, so they agree). The tracers are visited
  // in storage order, each touching one cache line per array: prefetched kAhead tracers ahead, since these
  // scattered reads are about half of the module's cost at N = 80000.
  // Reads through System::Reader, which gives the settled values on unobserved steps too (system.hpp).
  template <bool Velocities, bool CheckIds>
  bool gather(const System& sys) {
    const System::Reader p = sys.reader();
    const std::size_t k = gather_slot.size();
    if (k != K) return false;
    const std::int64_t* id = p.id();
    const double *dx = p.dxNonaffine(), *dy = p.dyNonaffine(), *dz = p.dzNonaffine();
    const std::uint32_t* slot = gather_slot.data();
    const std::uint32_t* tracer = gather_tracer.data();
    const std::int64_t* want = tracer_id.data();
    float* v = vbuf.data();
    double* r = rbuf.data();
    constexpr std::size_t kAhead = 48;
    for (std::size_t q = 0; q < k; ++q) {
      if (q + kAhead < k) {
        const std::uint32_t f = slot[q + kAhead];
        if constexpr (CheckIds) __builtin_prefetch(id + f);
        if constexpr (Velocities) {
          p.prefetchVelocity(f);
        } else {
          for (const double* a : {dx, dy, dz}) __builtin_prefetch(a + f);
        }
      }
      const std::uint32_t s = slot[q], t = tracer[q];
      if (CheckIds && id[s] != want[t]) return false;
      if constexpr (Velocities) {
        v[t] = static_cast<float>(p.fluctuationVx(s));
        v[K + t] = static_cast<float>(p.vy(s));
        v[2 * K + t] = static_cast<float>(p.vz(s));
      } else {
        r[t] = dx[s];
        r[K + t] = dy[s];
        r[2 * K + t] = dz[s];
      }
    }
    return true;
  }
  bool gatherBoth(const System& sys) { return gather<true, true>(sys) && gather<false, true>(sys); }
  // Storage-order version at the last verified gather: while unchanged, the ids need no check.
  std::uint64_t order_version = UINT64_MAX;

  void ensureBlock(std::size_t b) {
    while (blocks() <= b) {
      vsum.resize(vsum.size() + vslots() * 3, 0.0);
      vcnt.resize(vcnt.size() + vslots(), 0.0);
      rsum.resize(rsum.size() + rslots() * 3, 0.0);
      rcnt.resize(rcnt.size() + rslots(), 0.0);
    }
  }

  // Correlator sums over all blocks except `skip` (SIZE_MAX: none).
  void sums(std::size_t skip, std::vector<double>& vs, std::vector<double>& vc, std::vector<double>& rs,
            std::vector<double>& rc) const {
    vs.assign(vslots() * 3, 0.0);
    vc.assign(vslots(), 0.0);
    rs.assign(rslots() * 3, 0.0);
    rc.assign(rslots(), 0.0);
    for (std::size_t b = 0; b < blocks(); ++b) {
      if (b == skip) continue;
      for (std::size_t i = 0; i < vs.size(); ++i) vs[i] += vsum[b * vs.size() + i];
      for (std::size_t i = 0; i < vc.size(); ++i) vc[i] += vcnt[b * vc.size() + i];
      for (std::size_t i = 0; i < rs.size(); ++i) rs[i] += rsum[b * rs.size() + i];
      for (std::size_t i = 0; i < rc.size(); ++i) rc[i] += rcnt[b * rc.size() + i];
    }
  }

  struct Tables {
    CorrTable vacf, msd;
  };
  Tables tables(std::size_t skip) const {
    std::vector<double> vs, vc, rs, rc;
    sums(skip, vs, vc, rs, rc);
    return {vacfTable(vs, vc, vcorr.p(), vcorr.levels(), dt), msdTable(rs, rc, rcorr.p(), rcorr.levels(), dt, K)};
  }
  double measuredTime(std::size_t skip) const {
    double steps = static_cast<double>(measured);
    if (skip < blocks()) steps -= vcnt[skip * vslots()];
    return steps * dt;
  }
};

OnTheFlyAnalysis::OnTheFlyAnalysis(const Config& cfg, const System& sys) : impl_(new Impl) {
  Impl& a = *impl_;
  if (const char* env = std::getenv("JAMFLOW_ANALYSIS"); env != nullptr && std::strcmp(env, "off") == 0) {
    a.enabled = false;
    return;
  }
  const Particles& p = sys.particles();
  a.n = p.size();
  // One correlator sample every `every` steps: all counts below are in samples, a.dt is the sample spacing.
  a.every = cfg.correlationEverySteps();
  a.dt = cfg.dt * static_cast<double>(a.every);
  a.tracer_id = tracerIds(a.n);
  a.K = a.tracer_id.size();
  a.planned_steps = cfg.stepsForStrain(cfg.strain) / a.every;
  const std::int64_t ten_over_rate =
      cfg.rate > 0 ? static_cast<std::int64_t>(std::ceil(10.0 / (cfg.rate * a.dt))) : 1000000;
  const std::int64_t cover = std::max<std::int64_t>({ten_over_rate, a.planned_steps, 16});
  a.block_len = std::max<std::int64_t>(1, (a.planned_steps + kBlocks - 1) / kBlocks);
  a.tracer_of_id.assign(a.n, -1);
  for (std::size_t k = 0; k < a.K; ++k) a.tracer_of_id[static_cast<std::size_t>(a.tracer_id[k])] = static_cast<std::int32_t>(k);
  a.vcorr = MultiTau<float>(3, a.K, kPv, levelsFor(cover, kPv), CorrKernel::Product, Coarsen::Average);
  a.rcorr = MultiTau<double>(3, a.K, kPr, levelsFor(cover, kPr), CorrKernel::SquaredDifference, Coarsen::Decimate);
  a.vbuf.assign(3 * a.K, 0.0f);
  a.rbuf.assign(3 * a.K, 0.0);
  a.snaps = SnapshotAnalysis(p.maxRadius());
  if (a.K > 0) a.remap(sys.reader());
}

OnTheFlyAnalysis::~OnTheFlyAnalysis() { delete impl_; }

std::vector<std::int64_t> OnTheFlyAnalysis::tracerIds(std::size_t n) {
  const std::size_t count = std::min(n, kMaxTracers);
  std::vector<std::int64_t> ids(count);
  for (std::size_t k = 0; k < count; ++k) ids[k] = static_cast<std::int64_t>(k * n / count);
  return ids;
}

bool OnTheFlyAnalysis::samplesAt(std::int64_t step, bool measuring) const {
  const Impl& a = *impl_;
  return a.enabled && measuring && a.K > 0 && step % a.every == 0;
}

void OnTheFlyAnalysis::sample(const System& sys, bool measuring) {
  Impl& a = *impl_;
  if (!a.enabled || !measuring || a.K == 0) return;
  a.sample_calls += 1;  // per measured step, so that the module's cost is reported per step
  if (!samplesAt(sys.stepCount(), measuring)) return;
  const auto t0 = std::chrono::steady_clock::now();
  const double c0 = threadCpuSeconds();
  const auto block = static_cast<std::size_t>(a.measured / a.block_len);
  a.ensureBlock(block);
  auto addVelocities = [&] {
    a.vcorr.add(a.vbuf.data(), a.vsum.data() + block * a.vslots() * 3, a.vcnt.data() + block * a.vslots());
  };
  auto addDisplacements = [&] {
    a.rcorr.add(a.rbuf.data(), a.rsum.data() + block * a.rslots() * 3, a.rcnt.data() + block * a.rslots());
  };
  // The two correlators are independent: with two or more threads each runs on its own thread (gather and
  // add), so the module's serial ~0.1 ms per step is halved; each correlator's arithmetic is the same as on
  // one thread, so results do not depend on the thread count.
  // Ids are checked only when the storage order may have changed since the last verified gather.
  const std::uint64_t version = sys.storageOrderVersion();
  const bool check = version != a.order_version;
  bool ok_v = true, ok_r = true;
#pragma omp parallel sections num_threads(2) if (omp_get_max_threads() > 1)
  {
#pragma omp section
    {
      ok_v = check ? a.gather<true, true>(sys) : a.gather<true, false>(sys);
      if (ok_v) addVelocities();
    }
#pragma omp section
    {
      ok_r = check ? a.gather<false, true>(sys) : a.gather<false, false>(sys);
      if (ok_r) addDisplacements();
    }
  }
  if (ok_v != ok_r) throw NumericalError("analysis: tracer gather inconsistent");  // same slots: cannot happen
  if (!ok_v) {  // the storage order changed (a spatial sort): find the tracers again, then add both
    a.remap(sys.reader());
    if (!a.gatherBoth(sys)) throw NumericalError("analysis: tracer particles missing from the state");
    addVelocities();
    addDisplacements();
  }
  a.order_version = version;
  ++a.measured;
  a.sample_cpu_seconds += threadCpuSeconds() - c0;
  a.sample_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void OnTheFlyAnalysis::snapshot(const System& sys, bool measuring) {
  Impl& a = *impl_;
  if (!a.enabled || !measuring || a.n == 0) return;
  const auto t0 = std::chrono::steady_clock::now();
  const Particles& p = sys.particles();
  std::vector<double> vx(a.n);
  for (std::size_t i = 0; i < a.n; ++i) vx[i] = sys.fluctuationVx(i);
  const std::vector<double> m = a.snaps.add(p.x, p.y, p.z, vx, p.vy, p.vz, sys.box());
  Slab s = extractSlab(p.x, p.y, p.z, p.radius, m, sys.box().length(), kSlabHalfThickness);
  s.step = sys.stepCount();
  s.time = sys.time();
  s.offset = sys.box().offset();
  if (a.first.empty()) a.first = s;
  a.last = std::move(s);
  a.snapshot_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  a.snapshot_calls += 1;
}

void OnTheFlyAnalysis::writeState(StateWriter& w, bool format3) const {
  const Impl& a = *impl_;
  w.u64(format3 ? kStateMagicV3 : kStateMagic);
  w.u64(a.n);
  w.u64(a.K);
  w.u64(static_cast<std::uint64_t>(a.vcorr.levels()));
  w.u64(static_cast<std::uint64_t>(a.rcorr.levels()));
  w.i64(a.block_len);
  w.i64(a.measured);
  w.vec(a.vcorr.buffer());
  w.vec(a.vcorr.accumulator());
  w.vec(a.vcorr.inserted());
  w.vec(a.vcorr.pending());
  w.vec(a.rcorr.buffer());
  w.vec(a.rcorr.inserted());
  w.vec(a.rcorr.pending());
  w.vec(a.vsum);
  w.vec(a.vcnt);
  w.vec(a.rsum);
  w.vec(a.rcnt);
  if (format3) {
    a.snaps.saveHrOnly(w);
  } else {
    a.snaps.save(w);
  }
  saveSlab(w, a.first);
  saveSlab(w, a.last);
  for (double v : {a.sample_seconds, a.sample_cpu_seconds, a.sample_calls, a.snapshot_seconds, a.snapshot_calls})
    w.num(v);
}

std::size_t OnTheFlyAnalysis::stateSize() const {
  if (!impl_->enabled) return 0;
  StateWriter count(true);
  writeState(count, false);
  return count.size();
}

void OnTheFlyAnalysis::streamState(const std::function<void(const double*, std::size_t)>& sink) const {
  if (!impl_->enabled) return;
  StateWriter w(sink);
  writeState(w, false);
  w.flush();
}

std::vector<double> OnTheFlyAnalysis::saveState(bool format3) const {
  if (!impl_->enabled) return {};
  StateWriter count(true);
  writeState(count, format3);
  StateWriter w;
  w.reserve(count.size());
  writeState(w, format3);
  return std::move(w.out);
}

void OnTheFlyAnalysis::loadState(const std::vector<double>& state) {
  Impl& a = *impl_;
  if (!a.enabled || state.empty()) return;  // empty: a checkpoint written without this module
  a.order_version = UINT64_MAX;             // verify the tracer slots at the next sample
  StateReader r(state);
  const std::uint64_t magic = r.u64();
  if (magic != kStateMagic && magic != kStateMagicV3) StateReader::fail("unknown format version");
  if (r.u64() != a.n || r.u64() != a.K) StateReader::fail("particle or tracer count differs from the run");
  const auto lv = static_cast<int>(r.u64()), lr = static_cast<int>(r.u64());
  // The correlators' depth is fixed when a run starts; a resumed run keeps it even if run.strain grew.
  a.vcorr = MultiTau<float>(3, a.K, kPv, lv, CorrKernel::Product, Coarsen::Average);
  a.rcorr = MultiTau<double>(3, a.K, kPr, lr, CorrKernel::SquaredDifference, Coarsen::Decimate);
  a.block_len = r.i64();
  a.measured = r.i64();
  r.vecExpect(a.vcorr.buffer(), a.vcorr.buffer().size(), "C_V buffer");
  r.vecExpect(a.vcorr.accumulator(), a.vcorr.accumulator().size(), "C_V accumulator");
  r.vecExpect(a.vcorr.inserted(), static_cast<std::size_t>(lv), "C_V counters");
  r.vecExpect(a.vcorr.pending(), static_cast<std::size_t>(lv), "C_V counters");
  r.vecExpect(a.rcorr.buffer(), a.rcorr.buffer().size(), "MSD buffer");
  r.vecExpect(a.rcorr.inserted(), static_cast<std::size_t>(lr), "MSD counters");
  r.vecExpect(a.rcorr.pending(), static_cast<std::size_t>(lr), "MSD counters");
  r.vec(a.vsum);
  r.vec(a.vcnt);
  r.vec(a.rsum);
  r.vec(a.rcnt);
  if (a.vcnt.size() % a.vslots() != 0 || a.vsum.size() != 3 * a.vcnt.size() ||
      a.rcnt.size() != a.blocks() * a.rslots() || a.rsum.size() != 3 * a.rcnt.size() || a.block_len < 1)
    StateReader::fail("correlator sums are inconsistent");
  if (magic == kStateMagicV3) {
    a.snaps.loadHrOnly(r);
    if (a.snaps.snapshots() > 0)
      std::fprintf(stderr, "jamflow: note: checkpoint from an older jamflow: its %zu snapshot(s) enter H(r) and xi; "
                           "S_m(k), Q6 and the layering use the snapshots from here on\n",
                   a.snaps.snapshots());
  } else {
    a.snaps.load(r);
  }
  loadSlab(r, a.first);
  loadSlab(r, a.last);
  a.sample_seconds = r.num();
  a.sample_cpu_seconds = r.num();
  a.sample_calls = r.num();
  a.snapshot_seconds = r.num();
  a.snapshot_calls = r.num();
  if (!r.done()) StateReader::fail("trailing data");
}

void OnTheFlyAnalysis::writeResults(const std::string& dir) const {
  const Impl& a = *impl_;
  if (!a.enabled) return;
  namespace fs = std::filesystem;
  auto path = [&](const char* name) { return (fs::path(dir) / name).string(); };
  if (a.measured > 0) {
    const Impl::Tables t = a.tables(SIZE_MAX);
    writeFileAtomically(path("vacf.csv"), tableCsv("t,C_V,C_Vx,C_Vy,C_Vz\n", t.vacf));
    writeFileAtomically(path("msd.csv"), tableCsv("t,msd,msd_x,msd_y,msd_z\n", t.msd));
  }
  a.snaps.writeFiles(dir);
  if (!a.first.empty()) writeFileAtomically(path("snapshot_first.png"), renderSlabPng(a.first));
  if (!a.last.empty()) writeFileAtomically(path("snapshot_last.png"), renderSlabPng(a.last));
}

std::string OnTheFlyAnalysis::summaryJson() const {
  const Impl& a = *impl_;
  if (!a.enabled) return "";
  std::array<double, 6> mean{kNaN, kNaN, kNaN, kNaN, kNaN, kNaN}, err = mean;
  if (a.measured > 0) {
    const Impl::Tables t = a.tables(SIZE_MAX);
    mean = estimateDynamics(t.vacf, t.msd, a.measuredTime(SIZE_MAX)).asArray();
    std::array<std::vector<double>, 6> loo;
    for (std::size_t b = 0; b < a.blocks(); ++b) {
      if (a.vcnt[b * a.vslots()] <= 0) continue;
      const Impl::Tables tb = a.tables(b);
      const auto e = estimateDynamics(tb.vacf, tb.msd, a.measuredTime(b)).asArray();
      for (int q = 0; q < 6; ++q) loo[q].push_back(e[q]);
    }
    for (int q = 0; q < 6; ++q) err[q] = jackknifeError(loo[q]);
  }
  const char* names[6] = {"tau", "tau_int", "D", "D_y", "D_z", "l_c"};
  std::string out;
  for (int q = 0; q < 6; ++q) out += jsonStat(names[q], mean[q], err[q]) + ",\n  ";
  out += a.snaps.summaryMembers();
  auto perParticleStep = [&](double seconds) {
    return a.sample_calls > 0 && a.n > 0 ? seconds / a.sample_calls / static_cast<double>(a.n) * 1e9 : kNaN;
  };
  const double s_snap = a.snapshot_calls > 0 ? a.snapshot_seconds / a.snapshot_calls : kNaN;
  out += fmt::format("\"analysis_tracers\": {},\n  \"analysis_ns_per_particle_step\": {},\n"
                     "  \"analysis_cpu_ns_per_particle_step\": {},\n  \"hr_snapshots\": {},\n"
                     "  \"hr_seconds_per_snapshot\": {}",
                     a.K, jsonNum(perParticleStep(a.sample_seconds)), jsonNum(perParticleStep(a.sample_cpu_seconds)),
                     a.snaps.snapshots(), jsonNum(s_snap));
  return out;
}

std::string OnTheFlyAnalysis::orderingWarning() const {
  const Impl& a = *impl_;
  if (!a.enabled || !a.snaps.ordered()) return "";
  return fmt::format("the steady state ordered (Q6 = {:.3f}, layering = {:.3f}; thresholds {} and {}): "
                     "\"ordered\": true in summary.json, and a study leaves this point out of its fits",
                     a.snaps.q6().mean, a.snaps.layering().mean, kOrderedQ6, kOrderedLayering);
}

}  // namespace jamflow
