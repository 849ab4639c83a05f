// OnTheFlyAnalysis inside a real (small) simulation: tracers followed by id across spatial sorts, exact
// checkpoint round trip, warm-up samples ignored, the off switch, and the result files.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "jamflow/analysis/on_the_fly.hpp"
#include "jamflow/config.hpp"
#include "jamflow/errors.hpp"
#include "jamflow/system.hpp"

using namespace jamflow;
namespace fs = std::filesystem;

namespace {

Config smallConfig() {
  Config cfg;
  cfg.n = 400;
  cfg.rate = 0.1;
  cfg.warmup_strain = 0.0;
  cfg.strain = 1.0;
  cfg.snapshot_every = 0.1;
  cfg.validate();
  return cfg;
}

System makeSystem(const Config& cfg) {
  System sys(cfg);
  sys.initialiseRandom(7, true);
  return sys;
}

fs::path tempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("jamflow_analysis_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::vector<std::vector<double>> readCsv(const fs::path& p, std::string* header = nullptr) {
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  if (header) *header = line;
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) row.push_back(std::strtod(cell.c_str(), nullptr));
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

namespace {

// The MSD correlator's level 0 (every origin, exact) against a brute-force MSD over the sampled steps,
// sampling every `every` steps (output.correlation_dt = every · dt).
void checkMsdAgainstBruteForce(int every) {
  Config cfg = smallConfig();
  cfg.correlation_dt = cfg.dt * every;
  System sys = makeSystem(cfg);
  OnTheFlyAnalysis a(cfg, sys);  // N = 400 ≤ 2048: every particle is a tracer
  const std::size_t n = sys.particles().size();
  std::vector<std::vector<double>> hist;  // [sample][3 id + c]
  const std::size_t builds0 = sys.neighborList().builds();
  for (int s = 0; s < 300 * every; ++s) {
    sys.step(false);
    a.sample(sys, true);
    if (sys.stepCount() % every != 0) continue;
    const Particles& p = sys.particles();
    std::vector<double> row(3 * n);
    for (std::size_t k = 0; k < n; ++k) {
      const auto id = static_cast<std::size_t>(p.id[k]);
      row[3 * id] = p.dx_na[k];
      row[3 * id + 1] = p.dy_na[k];
      row[3 * id + 2] = p.dz_na[k];
    }
    hist.push_back(row);
  }
  ASSERT_EQ(hist.size(), 300u);
  ASSERT_GT(sys.neighborList().builds(), builds0 + 1) << "the test needs spatial sorts during the run";
  const fs::path dir = tempDir("msd");
  a.writeResults(dir.string());
  std::string header;
  const auto rows = readCsv(dir / "msd.csv", &header);
  EXPECT_EQ(header, "t,msd,msd_x,msd_y,msd_z");
  int checked = 0;
  for (const auto& row : rows) {
    const double lag_real = row[0] / (cfg.dt * every);
    const auto lag = static_cast<std::size_t>(std::llround(lag_real));
    EXPECT_NEAR(lag_real, static_cast<double>(lag), 1e-9) << "lags are whole sample spacings";
    if (lag == 0 || lag >= 8) continue;  // level 0 of the MSD correlator: every origin, exact
    double m[3] = {0, 0, 0};
    for (std::size_t t = lag; t < hist.size(); ++t)
      for (std::size_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) {
          const double d = hist[t][3 * i + c] - hist[t - lag][3 * i + c];
          m[c] += d * d;
        }
    const double norm = static_cast<double>((hist.size() - lag) * n);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(row[2 + c], m[c] / norm, 1e-8 * m[c] / norm) << "lag " << lag;
    ++checked;
  }
  EXPECT_EQ(checked, 7);
  fs::remove_all(dir);
}

}  // namespace

TEST(OnTheFly, MsdFollowsParticlesByIdAcrossSorts) { checkMsdAgainstBruteForce(1); }

TEST(OnTheFly, MsdSampledEveryFewStepsMatchesBruteForce) { checkMsdAgainstBruteForce(3); }

namespace {

// 120 measured steps, every analysis sampled after each and given a snapshot every 40.
void stepSampled(System& sys, std::initializer_list<OnTheFlyAnalysis*> analyses) {
  for (int s = 0; s < 120; ++s) {
    sys.step(false);
    for (OnTheFlyAnalysis* a : analyses) a->sample(sys, true);
    if (s % 40 == 39)
      for (OnTheFlyAnalysis* a : analyses) a->snapshot(sys, true);
  }
}

}  // namespace

TEST(OnTheFly, StateRoundTripIsExact) {
  const Config cfg = smallConfig();
  System sys = makeSystem(cfg);
  OnTheFlyAnalysis a(cfg, sys);
  stepSampled(sys, {&a});
  const std::vector<double> mid = a.saveState();
  OnTheFlyAnalysis b(cfg, sys);
  b.loadState(mid);
  stepSampled(sys, {&a, &b});
  std::vector<double> sa = a.saveState(), sb = b.saveState();
  ASSERT_EQ(sa.size(), sb.size());
  // The last five values are timings; everything else must be bit-identical.
  ASSERT_GT(sa.size(), 5u);
  EXPECT_EQ(std::memcmp(sa.data(), sb.data(), (sa.size() - 5) * sizeof(double)), 0);
  // A checkpoint of the previous format (H(r) only) resumes: H(r) keeps its snapshots, S_m(k) and Q6 start
  // afresh; the H(r) table equals that of the uninterrupted run.
  OnTheFlyAnalysis old(cfg, sys);
  old.loadState(a.saveState(true));
  const std::string js = old.summaryJson();
  EXPECT_NE(js.find("\"xi_k\": {\"mean\": null"), std::string::npos) << js;
  EXPECT_NE(js.find("\"q6\": {\"mean\": null"), std::string::npos);
  EXPECT_NE(js.find("\"hr_snapshots\": 6"), std::string::npos) << js;
  for (int s = 0; s < 40; ++s) {
    sys.step(false);
    old.sample(sys, true);
  }
  old.snapshot(sys, true);
  EXPECT_EQ(old.summaryJson().find("\"q6\": {\"mean\": null"), std::string::npos);
  // Bad states are rejected with an InputError.
  std::vector<double> bad = mid;
  bad.resize(bad.size() / 2);
  OnTheFlyAnalysis c(cfg, sys);
  EXPECT_THROW(c.loadState(bad), InputError);
}

// The checkpoint streams the state (streamState, stateSize) instead of copying it (saveState): the same values.
TEST(OnTheFly, StreamedStateEqualsTheSavedOne) {
  const Config cfg = smallConfig();
  System sys = makeSystem(cfg);
  OnTheFlyAnalysis a(cfg, sys);
  stepSampled(sys, {&a});
  const std::vector<double> saved = a.saveState();
  std::vector<double> streamed;
  std::size_t calls = 0;
  a.streamState([&](const double* d, std::size_t count) {
    streamed.insert(streamed.end(), d, d + count);
    ++calls;
  });
  EXPECT_EQ(a.stateSize(), saved.size());
  ASSERT_EQ(streamed.size(), saved.size());
  EXPECT_EQ(std::memcmp(streamed.data(), saved.data(), saved.size() * sizeof(double)), 0);
  EXPECT_LT(calls, saved.size() / 4) << "whole arrays go to the sink at once";
}

TEST(OnTheFly, WarmupSamplesAreIgnoredAndFilesWritten) {
  const Config cfg = smallConfig();
  System sys = makeSystem(cfg);
  OnTheFlyAnalysis a(cfg, sys);
  for (int s = 0; s < 50; ++s) {
    sys.step(false);
    a.sample(sys, false);
    a.snapshot(sys, false);
  }
  const fs::path d0 = tempDir("warm");
  a.writeResults(d0.string());
  EXPECT_TRUE(fs::is_empty(d0));
  EXPECT_NE(a.summaryJson().find("\"tau\": {\"mean\": null"), std::string::npos);
  for (int s = 0; s < 200; ++s) {
    sys.step(false);
    a.sample(sys, true);
    if (s % 50 == 49) a.snapshot(sys, true);
  }
  a.writeResults(d0.string());
  for (const char* f : {"vacf.csv", "msd.csv", "hr.csv", "snapshot_first.png", "snapshot_last.png"})
    EXPECT_TRUE(fs::exists(d0 / f)) << f;
  std::string header;
  const auto v = readCsv(d0 / "vacf.csv", &header);
  EXPECT_EQ(header, "t,C_V,C_Vx,C_Vy,C_Vz");
  ASSERT_FALSE(v.empty());
  EXPECT_EQ(v[0][0], 0.0);
  EXPECT_NEAR(v[0][1], 1.0, 1e-12);
  const auto h = readCsv(d0 / "hr.csv", &header);
  EXPECT_EQ(header, "r,H,pair_count,H_err");
  EXPECT_EQ(h[0][0], 0.0);
  EXPECT_EQ(h[0][2], 400.0);
  const std::string json = a.summaryJson();
  for (const char* key : {"\"tau\"", "\"tau_int\"", "\"D\"", "\"D_y\"", "\"D_z\"", "\"l_c\"", "\"xi\"", "\"xi_amp\"",
                          "\"xi_k\"", "\"chi_m\"", "\"q6\"", "\"layering\""})
    EXPECT_NE(json.find(std::string(key) + ": {\"mean\": "), std::string::npos) << key;
  EXPECT_NE(json.find("\"ordered\": false"), std::string::npos);
  EXPECT_TRUE(fs::exists(d0 / "sk.csv"));
  fs::remove_all(d0);
}

TEST(OnTheFly, EnvironmentSwitchTurnsItOff) {
  const Config cfg = smallConfig();
  System sys = makeSystem(cfg);
  ::setenv("JAMFLOW_ANALYSIS", "off", 1);
  OnTheFlyAnalysis a(cfg, sys);
  ::unsetenv("JAMFLOW_ANALYSIS");
  sys.step(false);
  a.sample(sys, true);
  a.snapshot(sys, true);
  EXPECT_TRUE(a.saveState().empty());
  EXPECT_EQ(a.summaryJson(), "");
}

TEST(OnTheFly, BoundaryDrivingAndSllodAgreeOnTheSameState) {
  // For planar shear with Lees–Edwards images, SLLOD is Newton's equations written for the peculiar velocity:
  // from one state the two drivings follow the same trajectory (up to round-off), so C_V(t), the MSD and T must
  // agree. SLLOD stores the peculiar velocity, boundary driving ṙ_x: a correlator that subtracts the streaming
  // velocity from SLLOD's stored vx again sees γ̇(y − L/2) as a frozen velocity (C_Vx ≈ 1 at every lag).
  Config cfg = smallConfig();
  cfg.n = 1000;
  cfg.rate = 1e-2;
  cfg.correlation_dt = cfg.dt;
  cfg.validate();
  System boundary = makeSystem(cfg);
  for (int s = 0; s < 2000; ++s) boundary.step(false);  // strain 0.4: a sheared state with its own fluctuations
  boundary.settle();
  Config sllod_cfg = cfg;
  sllod_cfg.driving = "sllod";
  sllod_cfg.validate();
  System sllod = boundary;
  sllod.applyConfig(sllod_cfg);
  ASSERT_TRUE(sllod.peculiarVelocities());
  ASSERT_FALSE(boundary.peculiarVelocities());
  OnTheFlyAnalysis a(cfg, boundary), b(sllod_cfg, sllod);
  double t_boundary = 0, t_sllod = 0;
  constexpr int kSteps = 500;  // t = 10: several collision times, well before round-off differences grow
  for (int s = 0; s < kSteps; ++s) {
    boundary.step(false);
    sllod.step(false);
    a.sample(boundary, true);
    b.sample(sllod, true);
    boundary.settle();
    for (std::size_t i = 0; i < boundary.particles().size(); ++i) {
      const Particles &p = boundary.particles(), &q = sllod.particles();
      t_boundary += boundary.fluctuationVx(i) * boundary.fluctuationVx(i) + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i];
      t_sllod += sllod.fluctuationVx(i) * sllod.fluctuationVx(i) + q.vy[i] * q.vy[i] + q.vz[i] * q.vz[i];
    }
  }
  EXPECT_NEAR(t_sllod / t_boundary, 1.0, 1e-6) << "T differs between the drivings";
  const fs::path da = tempDir("drive_boundary"), db = tempDir("drive_sllod");
  a.writeResults(da.string());
  b.writeResults(db.string());
  for (const char* file : {"vacf.csv", "msd.csv"}) {
    const auto ra = readCsv(da / file), rb = readCsv(db / file);
    ASSERT_EQ(ra.size(), rb.size()) << file;
    ASSERT_GT(ra.size(), 10u) << file;
    int compared = 0;
    for (std::size_t r = 0; r < ra.size(); ++r) {
      if (ra[r][0] > 0.5 * kSteps * cfg.dt) break;
      for (std::size_t c = 1; c < ra[r].size(); ++c) {
        const double scale = std::string(file) == "vacf.csv" ? 1.0 : std::fabs(ra[r][c]);
        EXPECT_NEAR(rb[r][c], ra[r][c], 1e-3 * scale) << file << " t = " << ra[r][0] << " column " << c;
      }
      ++compared;
    }
    EXPECT_GT(compared, 10) << file;
  }
  fs::remove_all(da);
  fs::remove_all(db);
}
