// analyseStudy on a synthetic study directory: hand-written summary.json / vacf.csv / hr.csv with known
// exponents must come back in exponents.json; missing dynamics files must only give NaN and notes.
#include <gtest/gtest.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>

#include "jamflow/files.hpp"
#include "jamflow/observables.hpp"
#include "jamflow/study/analysis.hpp"
#include "jamflow/study/json.hpp"
#include "jamflow/study/study_config.hpp"

using namespace jamflow::study;
namespace fs = std::filesystem;

namespace {

struct TempDir {
  std::string path;
  TempDir() {
    std::string t = (fs::temp_directory_path() / "jamflow-study-test-XXXXXX").string();
    path = ::mkdtemp(t.data());
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

constexpr double kA_S = 2.5, kA_P = 2.0, kB = 4.0;

double fss(double rate, double L, double a) {
  const double u = rate * std::pow(L, kB);
  return std::pow(L, -a) * std::sqrt(std::pow(u, 2 * a / kB) + 1.0);
}

void writePoint(const std::string& dir, const StudyPoint& p, bool dynamics, std::mt19937_64& rng) {
  std::normal_distribution<double> g(0.0, 1.0);
  fs::create_directories(dir);
  const double L = p.config.boxLength();
  const double S = fss(p.rate, L, kA_S), P = fss(p.rate, L, kA_P), T = 0.05 * std::pow(p.rate, 1.2);
  const double rel = 0.005;
  std::string extra;
  if (dynamics)
    extra = fmt::format("\"D\": {{\"mean\": {}, \"err\": {}}}, \"tau\": {{\"mean\": {}, \"err\": null}}, "
                        "\"xi\": {{\"mean\": {}, \"err\": {}}}, \"xi_k\": {{\"mean\": {}, \"err\": {}}}, "
                        "\"chi_m\": {{\"mean\": {}, \"err\": {}}}, \"q6\": {{\"mean\": 0.02, \"err\": 0.001}}, "
                        "\"ordered\": false, ",
                        0.02 * std::pow(p.rate, 0.8), 0.0002 * std::pow(p.rate, 0.8), 1.0, 1.2 * std::pow(p.rate, -0.23),
                        0.012 * std::pow(p.rate, -0.23), 1.1 * std::pow(p.rate, -0.25), 0.011 * std::pow(p.rate, -0.25),
                        0.3 * std::pow(p.rate, -0.6), 0.003 * std::pow(p.rate, -0.6));
  jamflow::writeFileAtomically(
      dir + "/summary.json",
      fmt::format("{{{}\"S\": {{\"mean\": {}, \"err\": {}}}, \"P\": {{\"mean\": {}, \"err\": {}}}, "
                  "\"T\": {{\"mean\": {}, \"err\": {}}}, \"z\": {{\"mean\": 6.0, \"err\": 0.01}}, \"steps\": 1000, "
                  "\"wall_seconds\": 2.0, \"ns_per_particle_step\": 50, \"measured_strain\": 1, \"n\": {}, \"L\": {}, "
                  "\"rate\": {}, \"max_profile_deviation\": 0.01, \"energy_balance\": 1.0}}\n",
                  extra, S * (1 + rel * g(rng)), rel * S, P * (1 + rel * g(rng)), rel * P, T * (1 + rel * g(rng)),
                  rel * T, p.n, L, p.rate));
  if (!dynamics) return;
  const double tau = 1.7 * std::pow(p.rate, -0.27), xi = 1.2 * std::pow(p.rate, -0.23);
  std::string v = "t,C_V,C_Vx,C_Vy,C_Vz\n0,1,1,1,1\n";
  for (double t = 0.02; t < 100 * tau; t *= 1.2) {
    const double c = std::exp(-t / tau) * std::cos(0.5 * t / tau);
    v += fmt::format("{},{},{},{},{}\n", t, c, c, c, c);
  }
  jamflow::writeFileAtomically(dir + "/vacf.csv", v);
  std::string h = "r,H,pair_count,H_err\n0,0.08,1000,0\n";
  for (double r = 0.025; r < L / 2; r += 0.05)
    h += r < 0.9 ? fmt::format("{},0,0,0\n", r) : fmt::format("{},{},{},0\n", r, 0.08 * 0.4 * std::exp(-r / xi), 100);
  jamflow::writeFileAtomically(dir + "/hr.csv", h);
}

}  // namespace

TEST(StudyAnalysis, RecoversKnownExponentsFromASyntheticStudy) {
  const StudySpec spec = parseStudy(R"(
[study]
rates = [1e-1, 1e-2, 1e-3, 1e-4, 1e-5]
sizes = [500, 1000, 2000]
seeds = [1]
main_size = 2000
[study.fit]
S = [1e-3, 1e-1]
P = [1e-3, 1e-1]
[study.fss]
bootstrap = 20
)",
                                    "synthetic.toml");
  TempDir tmp;
  std::mt19937_64 rng(2);
  for (const auto& p : spec.points) writePoint(tmp.path + "/" + p.dir, p, p.n == 2000, rng);
  // One point that ordered, as a later `jamflow analyze` found (analysis.json supersedes summary.json), with
  // values that would spoil every fit it entered.
  jamflow::writeFileAtomically(tmp.path + "/N2000_seed1/rate1e-03/analysis.json",
                               "{\"xi\": {\"mean\": 500, \"err\": 1}, \"q6\": {\"mean\": 0.45, \"err\": 0.01}, "
                               "\"ordered\": true}\n");
  const StudyAnalysis a = analyseStudy(tmp.path, spec);
  ASSERT_EQ(a.points.size(), 15u);
  EXPECT_EQ(a.unfinished, 0);
  const Json j = Json::parse(a.exponents_json, "exponents.json");
  auto value = [&](const char* k) { return j.find(k)->numberAt("value"); };
  auto err = [&](const char* k) { return j.find(k)->numberAt("err"); };
  for (const char* k : {"inv_delta_S", "inv_delta_P", "y_T", "beta", "alpha", "y_D", "z", "inv_y_S", "inv_y_P",
                        "inv_y_rate"}) {
    ASSERT_NE(j.find(k), nullptr) << k;
    EXPECT_TRUE(std::isfinite(value(k))) << k << ": " << j.find(k)->find("method")->string();
    EXPECT_NE(j.find(k)->find("fit_range"), nullptr);
    EXPECT_NE(j.find(k)->find("method"), nullptr);
  }
  EXPECT_NEAR(value("inv_delta_S"), kA_S / kB, 0.03);
  EXPECT_NEAR(value("inv_delta_P"), kA_P / kB, 0.03);
  EXPECT_NEAR(value("y_T"), 1.2, std::max(3 * err("y_T"), 0.01));
  EXPECT_NEAR(value("y_D"), 0.8, 1e-6);
  EXPECT_NEAR(value("beta"), 0.27, 0.01);
  EXPECT_NEAR(value("alpha"), 0.23, 0.01);
  const Json* ordered = j.find("study")->find("ordered_points");
  ASSERT_NE(ordered, nullptr);
  ASSERT_EQ(ordered->array().size(), 1u);
  EXPECT_EQ(ordered->array()[0].string(), "N2000_seed1/rate1e-03");
  EXPECT_NE(a.summary_csv.find(",0.45,"), std::string::npos);  // q6 of the ordered point is still listed
  EXPECT_NEAR(value("alpha_k"), 0.25, 0.01);
  EXPECT_NEAR(value("gamma_chi"), 0.6, 0.01);
  EXPECT_NEAR(value("z"), 0.27 / 0.23, 0.08);
  EXPECT_NE(j.find("beta")->find("method")->string().find("tau_collapse"), std::string::npos);
  EXPECT_NEAR(value("inv_y_rate"), kB, std::max(4 * err("inv_y_rate"), 0.1));
  EXPECT_NEAR(value("inv_y_S"), kA_S, std::max(4 * err("inv_y_S"), 0.1));
  EXPECT_NEAR(value("inv_y_P"), kA_P, std::max(4 * err("inv_y_P"), 0.1));
  EXPECT_DOUBLE_EQ(j.find("study")->numberAt("main_size"), 2000);
  // summary.csv: header + one row per point, collapse columns filled for the dynamics points only.
  const std::string& csv = a.summary_csv;
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 16);
  EXPECT_EQ(csv.rfind(summaryCsvHeader(), 0), 0u);
  EXPECT_NE(csv.find("N2000_seed1/rate1e-05"), std::string::npos);
  // Every thermo average of summary.json has its column (from kThermoFields, with no study code of its own).
  for (const jamflow::ThermoField& f : jamflow::kThermoFields)
    if (f.summary) {
      EXPECT_NE(summaryCsvHeader().find(std::string(",") + f.summary + ","), std::string::npos) << f.summary;
    }
  for (const auto& p : a.points) {
    EXPECT_EQ(std::isfinite(p.tau_collapse), p.n == 2000) << p.dir;
    EXPECT_EQ(std::isfinite(p.xi_collapse), p.n == 2000) << p.dir;
  }
  EXPECT_FALSE(a.notes.empty());  // the missing vacf/hr of the smaller sizes are noted
}

TEST(StudyAnalysis, ToleratesMissingDynamicsAndUnfinishedPoints) {
  const StudySpec spec = parseStudy("[study]\nrates = [1e-1, 1e-2, 1e-3]\nsizes = [500]\n", "s.toml");
  TempDir tmp;
  std::mt19937_64 rng(4);
  writePoint(tmp.path + "/" + spec.points[0].dir, spec.points[0], false, rng);
  writePoint(tmp.path + "/" + spec.points[1].dir, spec.points[1], false, rng);
  const StudyAnalysis a = analyseStudy(tmp.path, spec);
  EXPECT_EQ(a.points.size(), 2u);
  EXPECT_EQ(a.unfinished, 1);
  const Json j = Json::parse(a.exponents_json, "exponents.json");
  EXPECT_TRUE(std::isfinite(j.find("inv_delta_S")->numberAt("value")));
  EXPECT_TRUE(j.find("beta")->find("value")->isNull());
  EXPECT_TRUE(j.find("z")->find("value")->isNull());
  EXPECT_TRUE(j.find("inv_y_rate")->find("value")->isNull());
  EXPECT_NE(j.find("inv_y_rate")->find("method")->string().find("2 system sizes"), std::string::npos);
  EXPECT_NE(a.summary_csv.find(",nan,"), std::string::npos);
}
