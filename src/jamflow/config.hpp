// Config: every run parameter, its default, TOML parsing with strict validation, and the resolved dump.
// Keys (TOML section.key): one table in config.cpp (key, member, unit, meaning, how a resume compares it) that
// parsing, --set, config.toml, the resume check and `jamflow run --help` all read. Among them:
//   output.thermo_every, output.checkpoint_every, output.snapshot_every   (strain units; 0 = never)
//   output.correlation_dt   time between samples of the C_V / MSD correlators (time units, rounded to whole
//                           steps, at least one step; default 0.1, far below the contact time π√(μ/k) ≈ 2.2)
// Box length from the volume fraction: L = (Σ_i π d_i³ / 6 / φ)^(1/3).
// Time-step bound: dt ≤ 0.5 / max(√(k/μ), ζ/μ), μ = M/2 the reduced mass of a contact
// (0.125 for k = 1, ζ = 2, M = 1; runs above it lose stability or energy balance).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

namespace jamflow {

struct Config {
  // system
  std::int64_t n = 80000;
  double phi = 0.639;
  std::int64_t seed = 1;
  std::string dispersity = "mono";
  // contact
  std::string contact_law = "hooke";
  double k = 1.0;
  double zeta = 2.0;
  bool clip_attractive = false;
  // shear
  double rate = 1e-2;
  std::string driving = "boundary";
  // run
  double dt = 0.02;
  double warmup_strain = 1.0;
  double strain = 2.0;
  double skin = 0.2;
  // output
  double thermo_every = 0.01;
  double checkpoint_every = 0.5;
  double snapshot_every = 0.5;
  double correlation_dt = 0.1;
  // Steps between correlator samples: round(correlation_dt / dt), at least 1.
  std::int64_t correlationEverySteps() const;
  // Steps that shear the box by `strain`: round(strain / (rate dt)); 0 without shear. The one strain → steps.
  std::int64_t stepsForStrain(double strain) const;

  double mass = 1.0;  // not configurable: the unit of mass

  double boxLength() const;
  double largeDiameter() const { return dispersity == "bi" ? 1.4 : 1.0; }
  double maxStableDt() const;
  // Throws InputError naming the first impossible parameter.
  void validate() const;
  std::string toToml() const;
  // Every key with its resolved value, unit and meaning, in the one table's order (self-describing outputs:
  // the trajectory's H5MD parameters group).
  struct Entry {
    std::string key;  // section.key
    std::variant<std::int64_t, double, bool, std::string> value;
    std::string unit, meaning;
  };
  std::vector<Entry> entries() const;
  // Physics keys differ (everything except run.strain and output.*)? Returns the first differing key or "".
  std::string firstPhysicsDifference(const Config& other) const;
};

// Parse a TOML file (throws InputError with file and line on any problem).
Config loadConfigFile(const std::string& path);
// Parse TOML text (`origin` names it in errors).
Config parseConfig(const std::string& text, const std::string& origin);
// Apply one "section.key=value" override.
void applyOverride(Config& cfg, const std::string& assignment);

std::vector<std::string> configKeys();
// One line per key: name, meaning, [unit], default (the help text of `jamflow run`).
std::string configKeysHelp();

// Levenshtein distance, for did-you-mean suggestions (also used by the study parser).
std::size_t editDistance(const std::string& a, const std::string& b);

}  // namespace jamflow
