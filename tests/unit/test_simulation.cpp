// Simulation (the Python package's engine) against the run driver, and pairsWithin against brute force: in C++
// too, so the sanitizer build covers simulation.cpp and pairs.cpp (the Python module is not built there).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <utility>

#include <unistd.h>

#include "jamflow/analysis/pairs.hpp"
#include "jamflow/box.hpp"
#include "jamflow/config.hpp"
#include "jamflow/errors.hpp"
#include "jamflow/run.hpp"
#include "jamflow/simulation.hpp"

namespace fs = std::filesystem;
using namespace jamflow;

namespace {

std::vector<std::string> smallOverrides() {
  return {"system.n=300", "shear.rate=0.1", "run.warmup_strain=0.1", "run.strain=0.3", "output.snapshot_every=0"};
}

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path scratch(const char* name) {
  const fs::path d = fs::temp_directory_path() / (std::string("jamflow_unit_sim_") + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

}  // namespace

TEST(Simulation, RowsEqualTheRunDriversThermoCsv) {
  const fs::path dir = scratch("cli");
  RunOptions o;
  o.output_dir = dir.string();
  o.overrides = smallOverrides();
  o.threads = 1;
  o.quiet = true;
  ASSERT_EQ(runCommand(o), 0);
  Config cfg;
  for (const auto& s : smallOverrides()) applyOverride(cfg, s);
  Simulation sim(cfg);
  EXPECT_EQ(sim.run(37), 37);  // in two pieces, one not ending on a thermo row: the same rows
  EXPECT_EQ(sim.run(sim.totalSteps() - 37), sim.totalSteps() - 37);
  EXPECT_EQ(sim.thermoCsv(), readFile(dir / "thermo.csv"));
  Simulation exact(cfg);
  exact.run(exact.totalSteps());
  EXPECT_EQ(exact.thermoCsv(), readFile(dir / "thermo.csv"));
  EXPECT_EQ(exact.rows().size(), 41u);
  // From the run's checkpoint: the same state and rows.
  const auto again = Simulation::fromRun(dir.string());
  EXPECT_EQ(again->step(), exact.step());
  EXPECT_EQ(again->positions(), exact.positions());
  EXPECT_EQ(again->thermoCsv(), exact.thermoCsv());
  fs::remove_all(dir);
}

TEST(Simulation, CheckpointContinuesExactlyAndNeverOverwrites) {
  Config cfg;
  for (const auto& s : smallOverrides()) applyOverride(cfg, s);
  Simulation whole(cfg), first(cfg);
  whole.run(whole.totalSteps());
  first.run(90);
  const fs::path dir = scratch("ck");
  first.checkpoint(dir.string());
  EXPECT_THROW(first.checkpoint(dir.string()), InputError);
  const auto second = Simulation::fromRun(dir.string());
  second->run(second->totalSteps() - second->step());
  EXPECT_EQ(second->thermoCsv(), whole.thermoCsv());
  const auto v = whole.velocities();
  ASSERT_EQ(v.size(), 3u * whole.size());
  double t = 0;
  for (double c : v) t += c * c;
  EXPECT_NEAR(t / static_cast<double>(whole.size()), whole.rows().back().T, 1e-9 * whole.rows().back().T);
  fs::remove_all(dir);
}

TEST(Simulation, BadInputThrowsInputError) {
  Config cfg;
  applyOverride(cfg, "system.n=300");
  cfg.phi = 1.5;
  EXPECT_THROW(Simulation{cfg}, InputError);
  EXPECT_THROW(Simulation::fromRun("/nonexistent/run"), InputError);
  Config ok;
  for (const auto& s : smallOverrides()) applyOverride(ok, s);
  Simulation sim(ok);
  EXPECT_THROW(sim.run(-1), InputError);
}

TEST(PairsWithin, EqualsBruteForceAcrossTheShearedFaces) {
  std::mt19937_64 rng(11);
  const double L = 9.0;
  std::uniform_real_distribution<double> u(0.0, L);
  std::vector<double> x(600), y(600), z(600);
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = u(rng);
    y[i] = u(rng);
    z[i] = u(rng);
  }
  for (double strain : {0.0, 0.37, 0.81}) {
    LeesEdwardsBox box(L, 0.01);
    box.setStrain(strain);
    for (double cutoff : {1.0, 2.5}) {
      const analysis::PairList p = analysis::pairsWithin(x, y, z, box, cutoff);
      std::set<std::pair<std::size_t, std::size_t>> brute;
      std::size_t across = 0;
      for (std::size_t i = 0; i < x.size(); ++i)
        for (std::size_t j = i + 1; j < x.size(); ++j) {
          double dx = x[i] - x[j], dy = y[i] - y[j], dz = z[i] - z[j], dvx = 0;
          const bool wraps_y = std::abs(dy) > 0.5 * L;
          box.minImage(dx, dy, dz, dvx);
          if (std::sqrt(dx * dx + dy * dy + dz * dz) < cutoff) {
            brute.insert({i, j});
            across += wraps_y;
          }
        }
      EXPECT_GT(across, 0u);  // pairs across the sheared y faces are part of the check
      ASSERT_EQ(p.size(), brute.size()) << "strain " << strain << " cutoff " << cutoff;
      std::size_t k = 0;
      for (const auto& [i, j] : brute) {
        EXPECT_EQ(p.i[k], i);
        EXPECT_EQ(p.j[k], j);
        ++k;
      }
    }
  }
  EXPECT_THROW(analysis::pairsWithin({0.5}, {0.5}, {10.0}, LeesEdwardsBox(9.0, 0.0), 1.0), std::invalid_argument);
  EXPECT_THROW(analysis::pairsWithin({0.5}, {0.5}, {0.5}, LeesEdwardsBox(9.0, 0.0), 0.0), std::invalid_argument);
}
