// Config: defaults, a full TOML file, --set overrides, strictness (unknown key with did-you-mean, wrong type,
// malformed TOML with its line number) and validate() ranges. Every problem is a jamflow::InputError.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <unistd.h>

#include "jamflow/config.hpp"
#include "jamflow/errors.hpp"
#include "jamflow/system.hpp"

namespace jamflow {
namespace {

// Runs f, expects an InputError whose message contains every string in `parts`; returns the message.
std::string expectInputError(const std::function<void()>& f, std::initializer_list<std::string> parts) {
  try {
    f();
  } catch (const InputError& e) {
    const std::string msg = e.what();
    for (const auto& part : parts) EXPECT_NE(msg.find(part), std::string::npos) << "'" << part << "' not in: " << msg;
    return msg;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected InputError, got another exception: " << e.what();
    return "";
  }
  ADD_FAILURE() << "expected InputError, nothing thrown";
  return "";
}

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("jamflow_unit_" + std::to_string(::getpid()) + "_" + name))
      .string();
}

TEST(Config, Defaults) {
  const Config c;
  EXPECT_EQ(c.n, 80000);
  EXPECT_EQ(c.phi, 0.639);
  EXPECT_EQ(c.seed, 1);
  EXPECT_EQ(c.dispersity, "mono");
  EXPECT_EQ(c.k, 1.0);
  EXPECT_EQ(c.zeta, 2.0);
  EXPECT_FALSE(c.clip_attractive);
  EXPECT_EQ(c.rate, 1e-2);
  EXPECT_EQ(c.driving, "boundary");
  EXPECT_EQ(c.dt, 0.02);
  EXPECT_EQ(c.warmup_strain, 1.0);
  EXPECT_EQ(c.strain, 2.0);
  EXPECT_EQ(c.skin, 0.2);
  EXPECT_EQ(c.mass, 1.0);
  EXPECT_NO_THROW(c.validate());
  // N π d³/6 / L³ = φ; the physics notes quote L = 40.32 for N = 80000.
  const double L = c.boxLength();
  EXPECT_NEAR(80000 * M_PI / 6 / (L * L * L), 0.639, 1e-14);
  EXPECT_NEAR(L, 40.32, 5e-3);
  // Bidisperse 50:50, diameters 1 and 1.4.
  Config b;
  b.dispersity = "bi";
  b.n = 1000;
  const double Lb = b.boxLength();
  EXPECT_NEAR(500 * M_PI / 6 * (1.0 + 1.4 * 1.4 * 1.4) / (Lb * Lb * Lb), 0.639, 1e-14);
  EXPECT_EQ(b.largeDiameter(), 1.4);
  // dt bound 0.5 / max(√(k/μ), ζ/μ), μ = 1/2: 0.5 / max(1.414, 4) = 0.125.
  EXPECT_DOUBLE_EQ(c.maxStableDt(), 0.125);
  // Empty text parses to the defaults.
  const Config e = parseConfig("", "empty");
  EXPECT_EQ(e.toToml(), c.toToml());
  EXPECT_EQ(configKeys().size(), 18u);
  EXPECT_EQ(c.correlation_dt, 0.1);
  EXPECT_EQ(c.correlationEverySteps(), 5);
}

const char* kFullToml = R"(# every key, none at its default
[system]
n = 4000
phi = 0.62
seed = 42
dispersity = "bi"

[contact]
k = 2.5
zeta = 1.5
clip_attractive = true

[shear]
rate = 1e-3
driving = "boundary"

[run]
dt = 0.01
warmup_strain = 0.5
strain = 3.0
skin = 0.4

[output]
thermo_every = 0.02
checkpoint_every = 0.25
snapshot_every = 0.0
correlation_dt = 0.05
)";

void expectFull(const Config& c) {
  EXPECT_EQ(c.n, 4000);
  EXPECT_EQ(c.phi, 0.62);
  EXPECT_EQ(c.seed, 42);
  EXPECT_EQ(c.dispersity, "bi");
  EXPECT_EQ(c.k, 2.5);
  EXPECT_EQ(c.zeta, 1.5);
  EXPECT_TRUE(c.clip_attractive);
  EXPECT_EQ(c.rate, 1e-3);
  EXPECT_EQ(c.driving, "boundary");
  EXPECT_EQ(c.dt, 0.01);
  EXPECT_EQ(c.warmup_strain, 0.5);
  EXPECT_EQ(c.strain, 3.0);
  EXPECT_EQ(c.skin, 0.4);
  EXPECT_EQ(c.thermo_every, 0.02);
  EXPECT_EQ(c.checkpoint_every, 0.25);
  EXPECT_EQ(c.snapshot_every, 0.0);
  EXPECT_EQ(c.correlation_dt, 0.05);
  EXPECT_EQ(c.correlationEverySteps(), 5);
}

TEST(Config, FullTomlFileAndRoundTrip) {
  const std::string path = tempPath("full.toml");
  {
    std::ofstream out(path);
    out << kFullToml;
  }
  const Config c = loadConfigFile(path);
  std::filesystem::remove(path);
  expectFull(c);
  EXPECT_NO_THROW(c.validate());
  // The resolved dump parses back to the same values, bit for bit (printed with 17 digits).
  const Config back = parseConfig(c.toToml(), "dump");
  expectFull(back);
  EXPECT_EQ(back.toToml(), c.toToml());
  EXPECT_EQ(c.firstPhysicsDifference(back), "");
  Config other = c;
  other.zeta = 1.6;
  EXPECT_EQ(c.firstPhysicsDifference(other), "contact.zeta");
  other = c;
  other.strain = 9.0;  // run length is not physics
  EXPECT_EQ(c.firstPhysicsDifference(other), "");
  expectInputError([] { loadConfigFile("/nonexistent/dir/none.toml"); }, {"cannot read", "none.toml"});
}

// The key table is the one source: every key of configKeys() is settable through --set, appears in the dump
// with the value set, is named by the resume check when it is physics (and only then), and has a help line
// with its default. The expected "free" set is written here independently.
TEST(Config, EveryKeyGoesThroughTheOneTable) {
  const std::set<std::string> free = {"run.strain", "output.checkpoint_every", "output.snapshot_every"};
  const std::map<std::string, std::string> changed = {
      {"system.n", "4000"},          {"system.phi", "0.6"},          {"system.seed", "7"},
      {"system.dispersity", "bi"},   {"contact.law", "hertz"},       {"contact.k", "2"},             {"contact.zeta", "1"},
      {"contact.clip_attractive", "true"}, {"shear.rate", "0.003"},  {"shear.driving", "sllod"},
      {"run.dt", "0.01"},            {"run.warmup_strain", "0.25"},  {"run.strain", "5"},
      {"run.skin", "0.3"},           {"output.thermo_every", "0.05"}, {"output.checkpoint_every", "0.125"},
      {"output.snapshot_every", "0.75"}, {"output.correlation_dt", "0.3"}};
  const std::vector<std::string> keys = configKeys();
  ASSERT_EQ(keys.size(), changed.size());
  const std::string help = configKeysHelp();
  const Config base;
  for (const std::string& key : keys) {
    ASSERT_TRUE(changed.count(key)) << key;
    Config c = base;
    applyOverride(c, key + "=" + changed.at(key));
    const std::string leaf = key.substr(key.find('.') + 1);
    const std::string toml = c.toToml();
    const std::string value = changed.at(key);
    EXPECT_NE(toml.find("\n" + leaf + " = "), std::string::npos) << key;
    EXPECT_NE(toml, base.toToml()) << key << " did not reach the dump";
    EXPECT_EQ(parseConfig(toml, "dump").toToml(), toml) << key;
    EXPECT_EQ(base.firstPhysicsDifference(c), free.count(key) ? "" : key) << key;
    EXPECT_NE(help.find("  " + key + " "), std::string::npos) << key;
  }
  EXPECT_NE(help.find("shear.rate"), std::string::npos);
  EXPECT_NE(help.find("(default 0.01)"), std::string::npos) << help;
}

TEST(Config, IntegerAcceptedForRealKey) {
  const Config c = parseConfig("[contact]\nk = 2\nzeta = 0\n[shear]\nrate = 1\n", "ints");
  EXPECT_EQ(c.k, 2.0);
  EXPECT_EQ(c.zeta, 0.0);
  EXPECT_EQ(c.rate, 1.0);
}

TEST(Config, Overrides) {
  Config c;
  applyOverride(c, "system.n=4000");
  applyOverride(c, "shear.rate=1e-3");
  applyOverride(c, "system.dispersity=bi");  // strings need no quotes on the command line
  applyOverride(c, "shear.driving=\"sllod\"");
  applyOverride(c, "contact.clip_attractive=true");
  applyOverride(c, "run.dt=0.01");
  applyOverride(c, "contact.k=3");  // integer for a real key
  EXPECT_EQ(c.n, 4000);
  EXPECT_EQ(c.rate, 1e-3);
  EXPECT_EQ(c.dispersity, "bi");
  EXPECT_EQ(c.driving, "sllod");
  EXPECT_TRUE(c.clip_attractive);
  EXPECT_EQ(c.dt, 0.01);
  EXPECT_EQ(c.k, 3.0);
  // Later overrides win.
  applyOverride(c, "system.n=5000");
  EXPECT_EQ(c.n, 5000);
  expectInputError([&] { applyOverride(c, "shear.rat=1"); }, {"unknown key 'shear.rat'", "did you mean 'shear.rate'"});
  expectInputError([&] { applyOverride(c, "system.n"); }, {"expected section.key=value"});
  expectInputError([&] { applyOverride(c, "=3"); }, {"expected section.key=value"});
  expectInputError([&] { applyOverride(c, "system.n="); }, {"missing value"});
  expectInputError([&] { applyOverride(c, "system.n=abc"); }, {"system.n"});
  expectInputError([&] { applyOverride(c, "system.n=1.5"); }, {"'system.n' must be an integer"});
  expectInputError([&] { applyOverride(c, "contact.clip_attractive=1"); }, {"true or false"});
  expectInputError([&] { applyOverride(c, "run.dt=nan"); }, {"finite"});
  EXPECT_EQ(c.n, 5000) << "a failed override leaves the config alone";
}

TEST(Config, UnknownKeysGetDidYouMean) {
  expectInputError([] { parseConfig("[system]\nn = 10\nphii = 0.5\n", "cfg.toml"); },
                   {"cfg.toml:3", "unknown key 'system.phii'", "did you mean 'system.phi'"});
  // A bare leaf on the command line finds its section.
  Config c;
  expectInputError([&] { applyOverride(c, "dt=0.01"); }, {"unknown key 'dt'", "did you mean 'run.dt'"});
  expectInputError([&] { applyOverride(c, "sed=3"); }, {"did you mean 'system.seed'"});
  expectInputError([] { parseConfig("[sytem]\nn = 10\n", "cfg.toml"); },
                   {"unknown key 'sytem.n'", "did you mean 'system.n'"});
  // Nothing close: a pointer to the help instead.
  expectInputError([] { parseConfig("[output]\ncompletely_unrelated_name = 1\n", "cfg.toml"); },
                   {"unknown key", "--help"});
  // A top-level key is not a section.
  expectInputError([] { parseConfig("n = 10\n", "cfg.toml"); }, {"cfg.toml:1", "'n' must be a [section]"});
}

TEST(Config, WrongTypesAreRejectedWithLine) {
  expectInputError([] { parseConfig("[system]\nseed = 1\nn = 1.5\n", "t.toml"); },
                   {"t.toml:3", "'system.n' must be an integer"});
  expectInputError([] { parseConfig("[system]\nphi = \"dense\"\n", "t.toml"); },
                   {"t.toml:2", "'system.phi' must be a number"});
  expectInputError([] { parseConfig("[system]\ndispersity = 2\n", "t.toml"); }, {"'system.dispersity' must be a string"});
  expectInputError([] { parseConfig("[contact]\nclip_attractive = \"yes\"\n", "t.toml"); }, {"true or false"});
  expectInputError([] { parseConfig("[run]\ndt = inf\n", "t.toml"); }, {"'run.dt' must be a finite number"});
  expectInputError([] { parseConfig("[run]\ndt = [0.1]\n", "t.toml"); }, {"'run.dt' must be a number"});
}

TEST(Config, MalformedTomlReportsLine) {
  expectInputError([] { parseConfig("[system]\nn = 10\nphi = = 0.5\n", "bad.toml"); }, {"bad.toml:3", "malformed TOML"});
  expectInputError([] { parseConfig("[system\nn = 10\n", "bad.toml"); }, {"bad.toml:1", "malformed TOML"});
  expectInputError([] { parseConfig("[system]\nn = 10\n\n\n[run]\ndt = 0.01\ndt = 0.02\n", "bad.toml"); },
                   {"bad.toml:7", "malformed TOML"});
}

// Each impossible value is refused with a message naming the key; the bounds themselves are allowed.
TEST(Config, ValidateRanges) {
  struct Case {
    std::function<void(Config&)> set;
    std::string key;
  };
  const std::vector<Case> bad = {
      {[](Config& c) { c.n = 1; }, "system.n"},
      {[](Config& c) { c.n = 3000000000LL; }, "system.n"},
      {[](Config& c) { c.n = 20; }, "system.n = 20 gives a box"},
      {[](Config& c) { c.phi = 0.0; }, "system.phi"},
      {[](Config& c) { c.phi = 1.0; }, "system.phi"},
      {[](Config& c) { c.phi = -0.3; }, "system.phi"},
      {[](Config& c) { c.dispersity = "tri"; }, "system.dispersity"},
      {[](Config& c) { c.k = 0.0; }, "contact.k"},
      {[](Config& c) { c.zeta = -0.1; }, "contact.zeta"},
      {[](Config& c) { c.rate = -1e-3; }, "shear.rate"},
      {[](Config& c) { c.driving = "wall"; }, "shear.driving"},
      {[](Config& c) { c.dt = 0.0; }, "run.dt"},
      {[](Config& c) { c.dt = 0.1251; }, "run.dt = 0.1251 exceeds the stability bound"},
      {[](Config& c) { c.warmup_strain = -1; }, "run.warmup_strain"},
      {[](Config& c) { c.strain = -1; }, "run.strain"},
      {[](Config& c) { c.skin = 0.0; }, "run.skin"},
      {[](Config& c) { c.skin = 2.01; }, "run.skin"},
      {[](Config& c) { c.rate = 0.0; }, "shear.rate = 0"},
      {[](Config& c) { c.thermo_every = 0.0; }, "output.thermo_every"},
      {[](Config& c) { c.thermo_every = 1e-5; }, "shorter than one time step"},
      {[](Config& c) { c.checkpoint_every = -1; }, "output.checkpoint_every"},
      {[](Config& c) { c.snapshot_every = -1; }, "output.snapshot_every"},
      {[](Config& c) { c.correlation_dt = 0.0; }, "output.correlation_dt"},
      {[](Config& c) { c.correlation_dt = 1e7; }, "output.correlation_dt"},
  };
  for (const auto& b : bad) {
    Config c;
    b.set(c);
    expectInputError([&] { c.validate(); }, {b.key});
  }
  const std::vector<std::function<void(Config&)>> good = {
      [](Config& c) { c.dt = 0.125; },
      [](Config& c) { c.skin = 2.0; },
      [](Config& c) { c.zeta = 0.0; },
      [](Config& c) { c.rate = 0.0, c.strain = 0.0, c.warmup_strain = 0.0; },
      [](Config& c) { c.n = 2, c.phi = 1e-3; },
      [](Config& c) { c.thermo_every = 1.001 * c.rate * c.dt; },
      [](Config& c) { c.dispersity = "bi", c.n = 200; },
      // Stiffer contacts tighten the dt bound: k = 100 → √(k/μ) = 14.1, bound 0.0354.
      [](Config& c) { c.k = 100.0, c.dt = 0.035; },
  };
  for (const auto& g : good) {
    Config c;
    g(c);
    EXPECT_NO_THROW(c.validate()) << c.toToml();
  }
  Config stiff;
  stiff.k = 100.0;
  EXPECT_NEAR(stiff.maxStableDt(), 0.5 / std::sqrt(200.0), 1e-15);
  EXPECT_NO_THROW(stiff.validate());  // dt = 0.02 is below 0.0354
  stiff.dt = 0.04;
  expectInputError([&] { stiff.validate(); }, {"run.dt = 0.04 exceeds the stability bound 0.03536"});
}

TEST(Config, DrivingSelectsVelocityConvention) {
  Config c;
  c.n = 100;
  c.rate = 0.1;
  for (const char* d : {"boundary", "sllod"}) {
    c.driving = d;
    System s(c);
    EXPECT_EQ(s.peculiarVelocities(), std::string(d) == "sllod");
    s.particles().y[0] = 0.1 * s.box().length();
    s.setUniformShearVelocities();
    // Uniform shear: lab ṙ_x = u_s(y); stored vx is lab (boundary) or peculiar = 0 (sllod); fluctuation 0 for both.
    EXPECT_NEAR(s.particles().vx[0], s.peculiarVelocities() ? 0.0 : s.box().streamingVelocityX(s.particles().y[0]),
                1e-15);
    EXPECT_NEAR(s.fluctuationVx(0), 0.0, 1e-15);  // FMA contraction may differ between the two evaluations
  }
}

}  // namespace
}  // namespace jamflow
