// Micro-benchmarks (Google Benchmark), each fast path beside a naive reference loop, on a sheared dense
// state (φ = 0.639, N = 80000 by default; JAMFLOW_BENCH_N overrides) prepared once per process:
//   Forces/packed       the production kernel (packed AoS, branch-free, fused kick off)
//   Forces/naive        SoA arrays, branchy minimum image, skip non-contacts with `continue`
//   NeighborBuild       cell list + spatial sort + full list
//   NeighborBrute       O(N²) all-pairs list (at N ≤ 8000 only)
//   Step                one full integrator step (drift, maybe rebuild, forces + kick)
//   AnalysisSample      one on-the-fly correlator sample (C_V and MSD of 2048 tracers), the per-step cost of
//                       the dynamics analysis (compare with Step)
// items_per_second counts particles; with --benchmark_format=console the CPU column is per call.
// Under load from other processes compare the CPU column with OMP_NUM_THREADS=1.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <memory>

#include "jamflow/analysis/on_the_fly.hpp"
#include "jamflow/config.hpp"
#include "jamflow/forces.hpp"
#include "jamflow/system.hpp"

namespace {

using namespace jamflow;

std::int64_t benchN() {
  const char* e = std::getenv("JAMFLOW_BENCH_N");
  return e ? std::atoll(e) : 80000;
}

System& preparedSystem() {
  static std::unique_ptr<System> sys = [] {
    Config cfg;
    cfg.n = benchN();
    cfg.rate = 1e-3;
    auto s = std::make_unique<System>(cfg);
    s->initialiseRandom(7, true);
    for (int k = 0; k < 500; ++k) s->step(false);
    return s;
  }();
  return *sys;
}

// items_per_second = particles per second; ns per particle = 1e9 / items_per_second.
void perParticle(benchmark::State& st, std::size_t n) {
  st.SetItemsProcessed(static_cast<std::int64_t>(n) * static_cast<std::int64_t>(st.iterations()));
}

void Forces_packed(benchmark::State& st) {
  System& sys = preparedSystem();
  Particles& p = sys.particles();
  std::vector<KernelParticle> packed(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) packed[i] = {p.x[i], p.y[i], p.z[i], p.radius[i], p.vx[i], p.vy[i], p.vz[i], 0};
  for (auto _ : st) {
    auto m = computeForcesPacked(packed, p, sys.neighborList(), sys.box(), sys.law(), false, 0.0);
    benchmark::DoNotOptimize(m);
    benchmark::DoNotOptimize(p.fx.data());
  }
  perParticle(st, p.size());
  // Lane occupancy of the sliced-ELL list: listed pairs / slots the kernel visits (1 = no padding).
  const NeighborList& list = sys.neighborList();
  double pairs = 0, slots = 0;
  for (std::size_t g = 0; g < list.groups(); ++g) slots += double(list.groupDepth(g)) * NeighborList::kLanes;
  for (std::size_t i = 0; i < p.size(); ++i) pairs += list.count(i);
  st.counters["neighbours"] = pairs / double(p.size());
  st.counters["lane_occupancy"] = pairs / slots;
}

void Forces_naive(benchmark::State& st) {
  System& sys = preparedSystem();
  Particles& p = sys.particles();
  const NeighborList& list = sys.neighborList();
  const LeesEdwardsBox& box = sys.box();
  const HookeDashpot law{sys.law().k, sys.law().zeta, sys.law().clip_attractive};  // the naive loop: Hooke only
  for (auto _ : st) {
#pragma omp parallel for schedule(static)
    for (std::size_t i = 0; i < p.size(); ++i) {
      double ax = 0, ay = 0, az = 0;
      for (std::uint32_t k = 0; k < list.count(i); ++k) {
        const std::uint32_t j = list.neighbor(i, k);
        double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
        double dvx = p.vx[i] - p.vx[j];
        box.minImage(dx, dy, dz, dvx);
        const double dist = p.radius[i] + p.radius[j];
        const double r2 = dx * dx + dy * dy + dz * dz;
        if (r2 >= dist * dist) continue;
        const double r = std::sqrt(r2);
        const double vn = (dx * dvx + dy * (p.vy[i] - p.vy[j]) + dz * (p.vz[i] - p.vz[j])) / r;
        const double f = law.normalForce(dist - r, vn) / r;
        ax += f * dx;
        ay += f * dy;
        az += f * dz;
      }
      p.fx[i] = ax;
      p.fy[i] = ay;
      p.fz[i] = az;
    }
    benchmark::DoNotOptimize(p.fx.data());
  }
  perParticle(st, p.size());
}

void NeighborBuild(benchmark::State& st) {
  System& sys = preparedSystem();
  for (auto _ : st) sys.neighborList().build(sys.particles(), sys.box());
  perParticle(st, sys.particles().size());
}

void NeighborBrute(benchmark::State& st) {
  System& sys = preparedSystem();
  const Particles& p = sys.particles();
  if (p.size() > 8000) {
    st.SkipWithError("brute-force list only at N <= 8000 (set JAMFLOW_BENCH_N)");
    return;
  }
  const double rl2 = sys.neighborList().listRadius() * sys.neighborList().listRadius();
  std::vector<std::uint32_t> out;
  out.reserve(p.size() * 16);
  for (auto _ : st) {
    out.clear();
    for (std::size_t i = 0; i < p.size(); ++i)
      for (std::size_t j = 0; j < p.size(); ++j) {
        if (i == j) continue;
        double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
        sys.box().minImage(dx, dy, dz);
        if (dx * dx + dy * dy + dz * dz < rl2) out.push_back(static_cast<std::uint32_t>(j));
      }
    benchmark::DoNotOptimize(out.data());
  }
  perParticle(st, p.size());
}

void Step(benchmark::State& st) {
  System& sys = preparedSystem();
  for (auto _ : st) {
    auto m = sys.step(false);
    benchmark::DoNotOptimize(m);
  }
  perParticle(st, sys.particles().size());
}

void AnalysisSample(benchmark::State& st) {
  System& sys = preparedSystem();
  Config cfg;
  cfg.n = benchN();
  cfg.rate = 1e-3;
  OnTheFlyAnalysis analysis(cfg, sys);
  for (auto _ : st) analysis.sample(sys, true);
  perParticle(st, sys.particles().size());
}

BENCHMARK(Forces_packed)->Unit(benchmark::kMillisecond);
BENCHMARK(Forces_naive)->Unit(benchmark::kMillisecond);
BENCHMARK(NeighborBuild)->Unit(benchmark::kMillisecond);
BENCHMARK(NeighborBrute)->Unit(benchmark::kMillisecond);
BENCHMARK(Step)->Unit(benchmark::kMillisecond);
BENCHMARK(AnalysisSample)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
