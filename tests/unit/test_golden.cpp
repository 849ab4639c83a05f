// Regression against golden files: per-particle forces and the stress tensor of small fixed configurations.
// The configurations are generated here (mt19937_64 bits → doubles, no FIRE, no std distributions), so the inputs
// are identical on every platform and the golden values only change when the force law or the observables do.
// Compared to 1e-12 relative (FMA/vectorisation reorder sums at the 1e-16 level).
//
// To regenerate after an intended change of the physics, run
//   JAMFLOW_REGEN_GOLDEN=1 build-unit/tests/unit/jamflow_unit_tests --gtest_filter='Golden.*'
// which rewrites tests/unit/golden/*.txt in the source tree (the tests then report SKIPPED); review the diff.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "jamflow/config.hpp"
#include "jamflow/forces.hpp"
#include "jamflow/observables.hpp"
#include "jamflow/system.hpp"
#include "test_util.hpp"

#ifndef JAMFLOW_GOLDEN_DIR
#error "JAMFLOW_GOLDEN_DIR must point to tests/unit/golden"
#endif

namespace jamflow {
namespace {

struct GoldenCase {
  const char* name;
  std::int64_t n;
  double phi;
  const char* dispersity;
  double rate, strain, zeta;
  bool clip;
  std::uint64_t seed;
};

const GoldenCase kCases[] = {
    {"mono343", 343, 0.64, "mono", 1e-2, 0.77, 2.0, false, 20240601},
    {"bi300_clip", 300, 0.62, "bi", 0.1, 0.3, 2.0, true, 777},
};

struct Result {
  std::vector<std::array<double, 3>> force;  // by particle id
  std::vector<std::pair<std::string, double>> stress;
};

Result compute(const GoldenCase& gc) {
  Config cfg;
  cfg.n = gc.n;
  cfg.phi = gc.phi;
  cfg.dispersity = gc.dispersity;
  cfg.rate = gc.rate;
  cfg.zeta = gc.zeta;
  cfg.clip_attractive = gc.clip;
  System sys(cfg);
  sys.box().setStrain(gc.strain);
  Particles& p = sys.particles();
  std::mt19937_64 rng(gc.seed);
  const double L = sys.box().length();
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.x[i] = test::uniform01(rng) * L;
    p.y[i] = test::uniform01(rng) * L;
    p.z[i] = test::uniform01(rng) * L;
  }
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.vx[i] = sys.box().streamingVelocityX(p.y[i]) + 0.05 * test::uniformPM(rng);
    p.vy[i] = 0.05 * test::uniformPM(rng);
    p.vz[i] = 0.05 * test::uniformPM(rng);
  }
  sys.neighborList().buildWithoutSorting(p, sys.box());  // keep storage order = id order
  const ContactMeasures m = sys.evaluateForces(true);
  std::array<double, kLayers> layers{};
  const ThermoSample t = measureThermo(sys, m, gc.strain, true, layers);

  // The reference path must agree before anything is written or compared.
  std::vector<double> rx, ry, rz;
  const ContactMeasures ref = referenceForces(p, test::velocities(p), sys.box(), sys.law(), rx, ry, rz);
  const double scale = std::max({test::maxAbs(rx), test::maxAbs(ry), test::maxAbs(rz)});
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_NEAR(p.fx[i], rx[i], 1e-12 * scale);
    EXPECT_NEAR(p.fy[i], ry[i], 1e-12 * scale);
    EXPECT_NEAR(p.fz[i], rz[i], 1e-12 * scale);
  }
  // The contact entries of the stress file too: without this only the file written by this same code backs them
  // (a regenerated golden file would bless any change of the tensors, energy, dissipation or contact count).
  double tscale = 0.0;
  for (int c = 0; c < 6; ++c) tscale = std::max({tscale, std::abs(ref.elastic[c]), std::abs(ref.dashpot[c])});
  for (int c = 0; c < 6; ++c) {
    EXPECT_NEAR(m.elastic[c], ref.elastic[c], 1e-12 * tscale) << "elastic component " << c << " vs reference";
    EXPECT_NEAR(m.dashpot[c], ref.dashpot[c], 1e-12 * tscale) << "dashpot component " << c << " vs reference";
  }
  EXPECT_NEAR(m.elastic_energy, ref.elastic_energy, 1e-12 * ref.elastic_energy);
  EXPECT_NEAR(m.dissipation, ref.dissipation, 1e-12 * std::abs(ref.dissipation));
  EXPECT_EQ(m.contacts, ref.contacts);
  EXPECT_GT(ref.contacts, 0.0);
  EXPECT_NEAR(m.max_overlap, ref.max_overlap, 1e-12 * ref.max_overlap);

  Result r;
  r.force.resize(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) r.force[static_cast<std::size_t>(p.id[i])] = {p.fx[i], p.fy[i], p.fz[i]};
  const char* comp[6] = {"xx", "yy", "zz", "xy", "xz", "yz"};
  for (int c = 0; c < 6; ++c) r.stress.emplace_back(std::string("contact_elastic_") + comp[c], m.elastic[c]);
  for (int c = 0; c < 6; ++c) r.stress.emplace_back(std::string("contact_dashpot_") + comp[c], m.dashpot[c]);
  r.stress.emplace_back("elastic_energy", m.elastic_energy);
  r.stress.emplace_back("dissipation", m.dissipation);
  r.stress.emplace_back("contacts", m.contacts);
  r.stress.emplace_back("max_overlap", m.max_overlap);
  r.stress.emplace_back("S", t.S);
  r.stress.emplace_back("S_kin", t.S_kin);
  r.stress.emplace_back("S_el", t.S_el);
  r.stress.emplace_back("S_dash", t.S_dash);
  r.stress.emplace_back("P", t.P);
  r.stress.emplace_back("P_kin", t.P_kin);
  r.stress.emplace_back("P_el", t.P_el);
  r.stress.emplace_back("P_dash", t.P_dash);
  r.stress.emplace_back("T", t.T);
  r.stress.emplace_back("z", t.z);
  r.stress.emplace_back("shear_power", t.shear_power);
  return r;
}

std::string forcesPath(const GoldenCase& gc) { return std::string(JAMFLOW_GOLDEN_DIR) + "/" + gc.name + "_forces.txt"; }
std::string stressPath(const GoldenCase& gc) { return std::string(JAMFLOW_GOLDEN_DIR) + "/" + gc.name + "_stress.txt"; }

std::string header(const GoldenCase& gc) {
  return fmt::format(
      "# jamflow golden file (tests/unit/test_golden.cpp; regenerate with JAMFLOW_REGEN_GOLDEN=1)\n"
      "# case {}: n = {}, phi = {}, dispersity = {}, rate = {}, strain = {}, zeta = {}, clip = {}, seed = {}\n",
      gc.name, gc.n, gc.phi, gc.dispersity, gc.rate, gc.strain, gc.zeta, gc.clip, gc.seed);
}

void writeGolden(const GoldenCase& gc, const Result& r) {
  std::ofstream f(forcesPath(gc));
  f << header(gc) << "# id fx fy fz\n";
  for (std::size_t i = 0; i < r.force.size(); ++i)
    f << fmt::format("{} {:.17g} {:.17g} {:.17g}\n", i, r.force[i][0], r.force[i][1], r.force[i][2]);
  std::ofstream s(stressPath(gc));
  s << header(gc) << "# contact tensors are Σ_{i<j} r_α F_β (not divided by V); S, P are the ThermoSample values\n";
  for (const auto& [k, v] : r.stress) s << fmt::format("{} {:.17g}\n", k, v);
}

std::vector<std::string> dataLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  std::string line;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '#') out.push_back(line);
  return out;
}

class Golden : public ::testing::TestWithParam<GoldenCase> {};

TEST_P(Golden, ForcesAndStressMatch) {
  const GoldenCase& gc = GetParam();
  const Result r = compute(gc);
  if (const char* regen = std::getenv("JAMFLOW_REGEN_GOLDEN"); regen && std::string(regen) == "1") {
    writeGolden(gc, r);
    GTEST_SKIP() << "regenerated " << forcesPath(gc) << " and " << stressPath(gc);
  }
  const auto flines = dataLines(forcesPath(gc));
  ASSERT_EQ(flines.size(), r.force.size()) << "missing or short golden file " << forcesPath(gc)
                                           << " (regenerate with JAMFLOW_REGEN_GOLDEN=1)";
  double fscale = 0.0;
  std::vector<std::array<double, 3>> golden(flines.size());
  for (std::size_t k = 0; k < flines.size(); ++k) {
    std::istringstream ls(flines[k]);
    std::size_t id;
    ls >> id >> golden[k][0] >> golden[k][1] >> golden[k][2];
    ASSERT_EQ(id, k);
    for (double v : golden[k]) fscale = std::max(fscale, std::abs(v));
  }
  ASSERT_GT(fscale, 0.1);
  int nonzero = 0;
  for (std::size_t k = 0; k < golden.size(); ++k)
    for (int a = 0; a < 3; ++a) {
      if (golden[k][a] != 0.0) ++nonzero;
      ASSERT_NEAR(r.force[k][a], golden[k][a], 1e-12 * fscale) << gc.name << " particle " << k << " axis " << a;
    }
  EXPECT_GT(nonzero, static_cast<int>(2 * golden.size())) << "most particles must carry a force";

  std::map<std::string, double> gs;
  for (const auto& line : dataLines(stressPath(gc))) {
    std::istringstream ls(line);
    std::string key;
    double v;
    ls >> key >> v;
    gs[key] = v;
  }
  ASSERT_EQ(gs.size(), r.stress.size()) << stressPath(gc);
  double sscale = 0.0;  // off-diagonal and kinetic parts are compared on the scale of the largest entry's group
  for (const auto& [k, v] : r.stress)
    if (k.rfind("contact_", 0) == 0) sscale = std::max(sscale, std::abs(v));
  for (const auto& [k, v] : r.stress) {
    ASSERT_TRUE(gs.count(k)) << k;
    const double g = gs[k];
    const double scale = k.rfind("contact_", 0) == 0 ? sscale : std::abs(g);
    EXPECT_NEAR(v, g, 1e-12 * std::max(scale, 1e-300)) << gc.name << " " << k;
  }
}

INSTANTIATE_TEST_SUITE_P(Cases, Golden, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<GoldenCase>& pinfo) { return std::string(pinfo.param.name); });

}  // namespace
}  // namespace jamflow
