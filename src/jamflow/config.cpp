// Config parsing: toml++ for the syntax, a table of keys for strictness (unknown keys get a did-you-mean),
// and range checks that explain the bound.
#include "jamflow/config.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <type_traits>
#include <numbers>
#include <sstream>
#include <toml++/toml.h>
#include <variant>

#include "jamflow/errors.hpp"

namespace jamflow {

namespace {

// The config keys, one row each, in config.toml's order: key (section.key), the Config member it sets, unit,
// one-line meaning, and how a resume or --from compares it (Physics: must be equal; Free: may change;
// CorrelationSteps: equal in whole steps between correlator samples). A new key is a Config member, a row here
// and its range check in Config::validate().
using Member = std::variant<std::int64_t Config::*, double Config::*, bool Config::*, std::string Config::*>;
enum class Compare { Physics, Free, CorrelationSteps };
struct ConfigKey {
  const char* name;
  Member member;
  const char* unit;
  const char* meaning;
  Compare compare;
};

const std::vector<ConfigKey>& configTable() {
  static const std::vector<ConfigKey> keys = {
      {"system.n", &Config::n, "", "number of particles", Compare::Physics},
      {"system.phi", &Config::phi, "", "volume fraction (sets the box length)", Compare::Physics},
      {"system.seed", &Config::seed, "", "seed of the random start", Compare::Physics},
      {"system.dispersity", &Config::dispersity, "", "\"mono\" (d = 1) or \"bi\" (50:50, d = 1 and 1.4)",
       Compare::Physics},
      {"contact.law", &Config::contact_law, "",
       "\"hooke\": F = k h - zeta v_n, or \"hertz\": F = sqrt(h R_eff) (k h - zeta v_n)", Compare::Physics},
      {"contact.k", &Config::k, "force / length", "normal spring constant", Compare::Physics},
      {"contact.zeta", &Config::zeta, "force / velocity", "normal dashpot coefficient", Compare::Physics},
      {"contact.clip_attractive", &Config::clip_attractive, "", "clip the contact force at zero: max(k h - zeta v_n, 0)",
       Compare::Physics},
      {"shear.rate", &Config::rate, "1 / time", "shear rate (flow x, gradient y)", Compare::Physics},
      {"shear.driving", &Config::driving, "", "\"boundary\" (Lees-Edwards images only) or \"sllod\"",
       Compare::Physics},
      {"run.dt", &Config::dt, "time", "time step (velocity Verlet)", Compare::Physics},
      {"run.warmup_strain", &Config::warmup_strain, "strain", "discarded strain before the measurement",
       Compare::Physics},
      {"run.strain", &Config::strain, "strain", "measured strain", Compare::Free},
      {"run.skin", &Config::skin, "length", "neighbour-list skin", Compare::Physics},
      {"output.thermo_every", &Config::thermo_every, "strain", "interval of thermo.csv rows", Compare::Physics},
      {"output.checkpoint_every", &Config::checkpoint_every, "strain", "checkpoint interval (0: only at the end)",
       Compare::Free},
      {"output.snapshot_every", &Config::snapshot_every, "strain",
       "interval of trajectory frames and H(r), S_m(k) snapshots (0: none)", Compare::Free},
      {"output.correlation_dt", &Config::correlation_dt, "time",
       "time between C_V / MSD correlator samples (whole steps, at least one)", Compare::CorrelationSteps},
  };
  return keys;
}

const char* kindName(const Member& m) {
  switch (m.index()) {
    case 0: return "an integer";
    case 1: return "a number";
    case 2: return "true or false";
    default: return "a string";
  }
}

// The value of a key in config.toml's notation (strings quoted; reals with all 17 digits, which read back to
// the same bits, or, for people, the shortest form that does).
std::string tomlValue(const Config& c, const Member& m, bool all_digits = true) {
  return std::visit(
      [&c, all_digits](auto member) -> std::string {
        using T = std::remove_cvref_t<decltype(c.*member)>;
        if constexpr (std::is_same_v<T, double>) return all_digits ? fmt::format("{:.17g}", c.*member) : fmt::format("{}", c.*member);
        else if constexpr (std::is_same_v<T, std::string>) return fmt::format("\"{}\"", c.*member);
        else return fmt::format("{}", c.*member);
      },
      m);
}

std::string didYouMean(const std::string& key) {
  std::string best;
  std::size_t best_d = 1000;
  for (const auto& s : configTable()) {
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

const ConfigKey* findKey(const std::string& key) {
  for (const auto& s : configTable())
    if (key == s.name) return &s;
  return nullptr;
}

bool typeMatches(const Member& m, const toml::node& n) {
  switch (m.index()) {
    case 0: return n.is_integer();
    case 1: return n.is_floating_point() || n.is_integer();
    case 2: return n.is_boolean();
    default: return n.is_string();
  }
}

void setKey(Config& cfg, const std::string& key, const toml::node& node, const std::string& where) {
  const ConfigKey* spec = findKey(key);
  if (!spec) throw InputError(fmt::format("{}: unknown key '{}'{}", where, key, didYouMean(key)));
  if (!typeMatches(spec->member, node))
    throw InputError(fmt::format("{}: key '{}' must be {}", where, key, kindName(spec->member)));
  if (node.is_floating_point() && !std::isfinite(*node.value<double>()))
    throw InputError(fmt::format("{}: key '{}' must be a finite number (got {})", where, key, *node.value<double>()));
  std::visit(
      [&](auto member) {
        using T = std::remove_cvref_t<decltype(cfg.*member)>;
        if constexpr (std::is_same_v<T, double>) cfg.*member = *node.value<double>();  // integers widen
        else cfg.*member = *node.value<T>();
      },
      spec->member);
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
  for (const auto& s : configTable()) out.emplace_back(s.name);
  return out;
}

std::string configKeysHelp() {
  const Config d;
  std::string out;
  for (const auto& s : configTable())
    out += fmt::format("  {:<24} {}{} (default {})\n", s.name, s.meaning, *s.unit ? fmt::format(" [{}]", s.unit) : "",
                       tomlValue(d, s.member, false));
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
  if (contact_law != "hooke" && contact_law != "hertz")
    fail(fmt::format("contact.law = \"{}\" is unknown: allowed \"hooke\" or \"hertz\"", contact_law));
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
  std::string out = "# jamflow resolved configuration (rerun with: jamflow run config.toml -o NEWDIR)\n";
  std::string section;
  for (const auto& s : configTable()) {
    const std::string name = s.name, sec = name.substr(0, name.find('.'));
    if (sec != section) {
      out += fmt::format("{}[{}]\n", section.empty() ? "" : "\n", sec);
      section = sec;
    }
    out += fmt::format("{} = {}\n", name.substr(sec.size() + 1), tomlValue(*this, s.member));
  }
  return out;
}

std::vector<Config::Entry> Config::entries() const {
  std::vector<Entry> out;
  for (const auto& s : configTable())
    out.push_back({s.name, std::visit([this](auto member) -> decltype(Entry::value) { return this->*member; }, s.member),
                   s.unit, s.meaning});
  return out;
}

std::int64_t Config::stepsForStrain(double strain_amount) const {
  if (rate <= 0.0) return 0;
  return static_cast<std::int64_t>(std::llround(strain_amount / (rate * dt)));
}

std::int64_t Config::correlationEverySteps() const {
  return std::max<std::int64_t>(1, static_cast<std::int64_t>(std::llround(correlation_dt / dt)));
}

std::string Config::firstPhysicsDifference(const Config& o) const {
  for (const auto& s : configTable()) {
    const bool differ = s.compare == Compare::CorrelationSteps
                            ? correlationEverySteps() != o.correlationEverySteps()
                            : std::visit([&](auto member) { return this->*member != o.*member; }, s.member);
    if (differ && s.compare != Compare::Free) return s.name;
  }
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
  const ConfigKey* spec = findKey(key);
  if (!spec) throw InputError(fmt::format("--set: unknown key '{}'{}", key, didYouMean(key)));
  if (std::holds_alternative<std::string Config::*>(spec->member) && value.front() != '"') value = "\"" + value + "\"";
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
