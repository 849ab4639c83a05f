// Config parsing: toml++ for the syntax, a table of keys for strictness (unknown keys get a did-you-mean),
// and range checks that explain the bound.
#include "jamflow/config.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <sstream>
#include <toml++/toml.h>

#include "jamflow/errors.hpp"

namespace jamflow {

namespace {

enum class Kind { Integer, Real, Bool, String };

struct KeySpec {
  const char* name;
  Kind kind;
  std::function<void(Config&, const toml::node&)> set;
};

const char* kindName(Kind k) {
  switch (k) {
    case Kind::Integer: return "an integer";
    case Kind::Real: return "a number";
    case Kind::Bool: return "true or false";
    case Kind::String: return "a string";
  }
  return "?";
}

double realOf(const toml::node& n) {
  if (auto v = n.value<double>()) return *v;
  return 0.0;
}

const std::vector<KeySpec>& keySpecs() {
  static const std::vector<KeySpec> specs = {
      {"system.n", Kind::Integer, [](Config& c, const toml::node& n) { c.n = *n.value<std::int64_t>(); }},
      {"system.phi", Kind::Real, [](Config& c, const toml::node& n) { c.phi = realOf(n); }},
      {"system.seed", Kind::Integer, [](Config& c, const toml::node& n) { c.seed = *n.value<std::int64_t>(); }},
      {"system.dispersity", Kind::String,
       [](Config& c, const toml::node& n) { c.dispersity = *n.value<std::string>(); }},
      {"contact.k", Kind::Real, [](Config& c, const toml::node& n) { c.k = realOf(n); }},
      {"contact.zeta", Kind::Real, [](Config& c, const toml::node& n) { c.zeta = realOf(n); }},
      {"contact.clip_attractive", Kind::Bool,
       [](Config& c, const toml::node& n) { c.clip_attractive = *n.value<bool>(); }},
      {"shear.rate", Kind::Real, [](Config& c, const toml::node& n) { c.rate = realOf(n); }},
      {"shear.driving", Kind::String, [](Config& c, const toml::node& n) { c.driving = *n.value<std::string>(); }},
      {"run.dt", Kind::Real, [](Config& c, const toml::node& n) { c.dt = realOf(n); }},
      {"run.warmup_strain", Kind::Real, [](Config& c, const toml::node& n) { c.warmup_strain = realOf(n); }},
      {"run.strain", Kind::Real, [](Config& c, const toml::node& n) { c.strain = realOf(n); }},
      {"run.skin", Kind::Real, [](Config& c, const toml::node& n) { c.skin = realOf(n); }},
      {"output.thermo_every", Kind::Real, [](Config& c, const toml::node& n) { c.thermo_every = realOf(n); }},
      {"output.checkpoint_every", Kind::Real,
       [](Config& c, const toml::node& n) { c.checkpoint_every = realOf(n); }},
      {"output.snapshot_every", Kind::Real, [](Config& c, const toml::node& n) { c.snapshot_every = realOf(n); }},
      {"output.correlation_dt", Kind::Real, [](Config& c, const toml::node& n) { c.correlation_dt = realOf(n); }},
  };
  return specs;
}

std::string didYouMean(const std::string& key) {
  std::string best;
  std::size_t best_d = 1000;
  for (const auto& s : keySpecs()) {
    const std::string name = s.name;
    std::size_t d = editDistance(key, name);
    const std::string leaf = name.substr(name.find('.') + 1);
    const std::string key_leaf = key.substr(key.find('.') + 1);  // whole key when it has no section
    d = std::min(d, editDistance(key_leaf, leaf) + 1);
    if (d < best_d) {
      best_d = d;
      best = name;
    }
  }
  return best_d <= 4 ? fmt::format(" (did you mean '{}'?)", best) : std::string(" (see 'jamflow run --help' for keys)");
}

const KeySpec* findSpec(const std::string& key) {
  for (const auto& s : keySpecs())
    if (key == s.name) return &s;
  return nullptr;
}

bool typeMatches(Kind kind, const toml::node& n) {
  switch (kind) {
    case Kind::Integer: return n.is_integer();
    case Kind::Real: return n.is_floating_point() || n.is_integer();
    case Kind::Bool: return n.is_boolean();
    case Kind::String: return n.is_string();
  }
  return false;
}

void setKey(Config& cfg, const std::string& key, const toml::node& node, const std::string& where) {
  const KeySpec* spec = findSpec(key);
  if (!spec) throw InputError(fmt::format("{}: unknown key '{}'{}", where, key, didYouMean(key)));
  if (!typeMatches(spec->kind, node))
    throw InputError(fmt::format("{}: key '{}' must be {}", where, key, kindName(spec->kind)));
  if (node.is_floating_point() && !std::isfinite(*node.value<double>()))
    throw InputError(fmt::format("{}: key '{}' must be a finite number (got {})", where, key, *node.value<double>()));
  spec->set(cfg, node);
}

std::string location(const std::string& origin, const toml::source_region& src) {
  if (src.begin.line == 0) return origin;
  return fmt::format("{}:{}", origin, src.begin.line);
}

}  // namespace

std::size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::vector<std::string> configKeys() {
  std::vector<std::string> out;
  for (const auto& s : keySpecs()) out.emplace_back(s.name);
  return out;
}

double Config::boxLength() const {
  const double d_small = 1.0;
  double volume_per_particle = std::numbers::pi / 6.0 * d_small * d_small * d_small;
  if (dispersity == "bi") volume_per_particle = std::numbers::pi / 6.0 * 0.5 * (1.0 + 1.4 * 1.4 * 1.4);
  return std::cbrt(static_cast<double>(n) * volume_per_particle / phi);
}

double Config::maxStableDt() const {
  const double mu = mass / 2.0;
  return 0.5 / std::max(std::sqrt(k / mu), zeta / mu);
}

void Config::validate() const {
  auto fail = [](const std::string& msg) { throw InputError(msg); };
  if (n < 2) fail(fmt::format("system.n = {} is impossible: need at least 2 particles", n));
  // The force kernel addresses neighbour records by 32-bit offsets in doubles (8 per record): n < 2^29.
  if (n > 500000000LL) fail(fmt::format("system.n = {} is too large (at most 5e8)", n));
  if (!(phi > 0.0) || !(phi < 1.0)) fail(fmt::format("system.phi = {} must lie in (0, 1)", phi));
  if (dispersity != "mono" && dispersity != "bi")
    fail(fmt::format("system.dispersity = \"{}\" is unknown: allowed \"mono\" or \"bi\"", dispersity));
  if (!(k > 0.0)) fail(fmt::format("contact.k = {} must be > 0", k));
  if (!(zeta >= 0.0)) fail(fmt::format("contact.zeta = {} must be >= 0", zeta));
  if (!(rate >= 0.0)) fail(fmt::format("shear.rate = {} must be >= 0 (the flow is along +x)", rate));
  if (driving != "boundary" && driving != "sllod")
    fail(fmt::format("shear.driving = \"{}\" is unknown: allowed \"boundary\" or \"sllod\"", driving));
  if (!(dt > 0.0)) fail(fmt::format("run.dt = {} must be > 0", dt));
  if (dt > maxStableDt())
    fail(fmt::format("run.dt = {} exceeds the stability bound {:.4g} = 0.5/max(sqrt(k/mu), zeta/mu) with reduced "
                     "mass mu = M/2 (k = {}, zeta = {}, M = {})",
                     dt, maxStableDt(), k, zeta, mass));
  if (!(warmup_strain >= 0.0)) fail(fmt::format("run.warmup_strain = {} must be >= 0", warmup_strain));
  if (!(strain >= 0.0)) fail(fmt::format("run.strain = {} must be >= 0", strain));
  if (!(skin > 0.0) || skin > 2.0) fail(fmt::format("run.skin = {} must lie in (0, 2]", skin));
  if (rate == 0.0 && (strain > 0.0 || warmup_strain > 0.0))
    fail("shear.rate = 0 cannot reach a positive strain: set run.strain = 0 or a positive rate");
  if (!(thermo_every > 0.0)) fail(fmt::format("output.thermo_every = {} must be > 0", thermo_every));
  if (!(checkpoint_every >= 0.0)) fail(fmt::format("output.checkpoint_every = {} must be >= 0", checkpoint_every));
  if (!(snapshot_every >= 0.0)) fail(fmt::format("output.snapshot_every = {} must be >= 0", snapshot_every));
  if (!(correlation_dt > 0.0) || !std::isfinite(correlation_dt) || correlation_dt > 1e6)
    fail(fmt::format("output.correlation_dt = {} must lie in (0, 1e6] (time units)", correlation_dt));
  if (rate > 0.0 && thermo_every / rate < dt)
    fail(fmt::format("output.thermo_every = {} strain is shorter than one time step (dt * rate = {:.3g})",
                     thermo_every, dt * rate));
  const double L = boxLength();
  if (L < 3.0 * (largeDiameter() + skin))
    fail(fmt::format("system.n = {} gives a box of length {:.3g}, too small for the neighbour search (need L >= "
                     "{:.3g}: use n >= {})",
                     n, L, 3.0 * (largeDiameter() + skin),
                     static_cast<long long>(std::ceil(static_cast<double>(n) *
                                                      std::pow(3.0 * (largeDiameter() + skin) / L, 3)))));
}

std::string Config::toToml() const {
  return fmt::format(
      "# jamflow resolved configuration (rerun with: jamflow run config.toml -o NEWDIR)\n"
      "[system]\nn = {}\nphi = {:.17g}\nseed = {}\ndispersity = \"{}\"\n\n"
      "[contact]\nk = {:.17g}\nzeta = {:.17g}\nclip_attractive = {}\n\n"
      "[shear]\nrate = {:.17g}\ndriving = \"{}\"\n\n"
      "[run]\ndt = {:.17g}\nwarmup_strain = {:.17g}\nstrain = {:.17g}\nskin = {:.17g}\n\n"
      "[output]\nthermo_every = {:.17g}\ncheckpoint_every = {:.17g}\nsnapshot_every = {:.17g}\n"
      "correlation_dt = {:.17g}\n",
      n, phi, seed, dispersity, k, zeta, clip_attractive, rate, driving, dt, warmup_strain, strain, skin, thermo_every,
      checkpoint_every, snapshot_every, correlation_dt);
}

std::int64_t Config::correlationEverySteps() const {
  return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::llround(correlation_dt / dt)));
}

std::string Config::firstPhysicsDifference(const Config& o) const {
  if (n != o.n) return "system.n";
  if (phi != o.phi) return "system.phi";
  if (seed != o.seed) return "system.seed";
  if (dispersity != o.dispersity) return "system.dispersity";
  if (k != o.k) return "contact.k";
  if (zeta != o.zeta) return "contact.zeta";
  if (clip_attractive != o.clip_attractive) return "contact.clip_attractive";
  if (rate != o.rate) return "shear.rate";
  if (driving != o.driving) return "shear.driving";
  if (dt != o.dt) return "run.dt";
  if (warmup_strain != o.warmup_strain) return "run.warmup_strain";
  if (skin != o.skin) return "run.skin";
  if (thermo_every != o.thermo_every) return "output.thermo_every";
  if (correlationEverySteps() != o.correlationEverySteps()) return "output.correlation_dt";
  return "";
}

Config parseConfig(const std::string& text, const std::string& origin) {
  toml::table root;
  try {
    root = toml::parse(std::string_view(text), std::string_view(origin));
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}:{}: malformed TOML: {}", origin, e.source().begin.line, e.description()));
  }
  Config cfg;
  for (const auto& [section_key, section] : root) {
    const std::string section_name(section_key.str());
    const auto* table = section.as_table();
    if (!table) {
      throw InputError(fmt::format("{}: '{}' must be a [section] (keys are section.key, e.g. system.n){}",
                                   location(origin, section.source()), section_name, didYouMean(section_name)));
    }
    for (const auto& [key, node] : *table) {
      setKey(cfg, section_name + "." + std::string(key.str()), node, location(origin, node.source()));
    }
  }
  return cfg;
}

Config loadConfigFile(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    throw InputError(fmt::format("cannot read config file '{}'{}", path,
                                 std::filesystem::is_directory(path, ec) ? " (it is a directory)" : ""));
  std::ifstream in(path);
  if (!in) throw InputError(fmt::format("cannot read config file '{}'", path));
  std::stringstream ss;
  ss << in.rdbuf();
  return parseConfig(ss.str(), path);
}

void applyOverride(Config& cfg, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError(fmt::format("--set '{}': expected section.key=value", assignment));
  const std::string key = assignment.substr(0, eq);
  std::string value = assignment.substr(eq + 1);
  if (value.empty()) throw InputError(fmt::format("--set {}: missing value", key));
  const KeySpec* spec = findSpec(key);
  if (!spec) throw InputError(fmt::format("--set: unknown key '{}'{}", key, didYouMean(key)));
  if (spec->kind == Kind::String && value.front() != '"') value = "\"" + value + "\"";
  toml::table t;
  try {
    t = toml::parse(std::string_view("v = " + value), std::string_view("--set"));
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("--set {}: cannot read value '{}': {}", key, assignment.substr(eq + 1),
                                 e.description()));
  }
  setKey(cfg, key, *t.get("v"), "--set");
}

}  // namespace jamflow
