// Study analysis: reads the finished points of a study directory and writes summary.csv and exponents.json.
//   - per point: summary.json (S P T z and, once the dynamics module writes them, tau tau_int D D_y D_z l_c xi)
//   - per (N, seed) chain: scale collapses of C_V(t) (vacf.csv) → τ_collapse and of H(r) (hr.csv) → ξ_collapse
//   - seeds are averaged per (N, rate): mean; error = max(propagated point errors / k, sd / √k) for k ≥ 2 seeds
//   - exponents at the main size (the N with the most rates; ties → larger N), power-law fits (fit.hpp):
//       inv_delta_S (S ~ γ̇^{1/δ_S}), inv_delta_P, y_T (T ~ γ̇^{y_T}), beta (τ ~ γ̇^{-β}), y_D (D ~ γ̇^{y_D}),
//       alpha (ξ ~ γ̇^{-α}), z = β/α; β and α from the collapse values where available (as in the paper),
//       otherwise from the summary values; both variants are also written (beta_collapse, beta_summary, ...)
//   - finite-size scaling (collapse.hpp) of S and P over all sizes with a shared 1/y_γ̇:
//       inv_y_S, inv_y_P, inv_y_rate (null with a method note when fewer than 2 sizes)
// Missing files/keys give NaN ("nan" in the CSV, null in JSON) and a note, never an error.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "jamflow/study/study_config.hpp"

namespace jamflow::study {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

struct PointResult {
  std::string dir;
  std::int64_t n = 0, seed = 0;
  double L = kNaN, rate = kNaN;
  double S = kNaN, S_err = kNaN, P = kNaN, P_err = kNaN, T = kNaN, T_err = kNaN, z = kNaN, z_err = kNaN;
  double tau = kNaN, tau_err = kNaN, tau_int = kNaN, tau_collapse = kNaN, tau_collapse_err = kNaN;
  double D = kNaN, D_err = kNaN, D_y = kNaN, D_y_err = kNaN, D_z = kNaN, D_z_err = kNaN;
  double l_c = kNaN, l_c_err = kNaN, xi = kNaN, xi_err = kNaN, xi_collapse = kNaN, xi_collapse_err = kNaN;
  double xi_amp = kNaN, xi_offset = kNaN, xi_k = kNaN, xi_k_err = kNaN, chi_m = kNaN, chi_m_err = kNaN;
  double q6 = kNaN, layering = kNaN, ordered = kNaN;  // ordered: 1 / 0 (NaN: not measured)
  double measured_strain = kNaN, max_profile_deviation = kNaN, energy_balance = kNaN;
  double steps = kNaN, wall_seconds = kNaN, ns_per_particle_step = kNaN;
  // The other thermo averages of summary.json (kThermoFields' summary members without a column of their own
  // above: S_kin, S_el, …, power_diss), mean and error in table order; summary.csv gains a column pair each.
  std::vector<double> thermo_mean, thermo_err;
};

// A numeric CSV file (header line, '#' comments allowed). ok = false when missing or unreadable.
struct CsvTable {
  bool ok = false;
  std::vector<std::string> header;
  std::vector<std::vector<double>> columns;
  const std::vector<double>* column(const std::string& name) const;
};
CsvTable readCsv(const std::string& path);

struct StudyAnalysis {
  std::vector<PointResult> points;  // finished points, sorted by N, seed, rate (descending)
  std::string summary_csv;
  std::string exponents_json;
  std::vector<std::string> notes;
  int unfinished = 0;
};

StudyAnalysis analyseStudy(const std::string& dir, const StudySpec& spec);

// Reads one point's summary.json (throws InputError when malformed; returns false when absent).
bool readPointSummary(const std::string& point_dir, PointResult& out);

std::string summaryCsvHeader();

}  // namespace jamflow::study
