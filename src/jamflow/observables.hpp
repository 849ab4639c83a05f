// Observables measured on the fly at thermo steps.
//   fluctuation velocity  v_i = ṙ_i − u_s(y_i) − v̄      (v̄ = mean, so the frame has zero total momentum)
//   pressure tensor       P_αβ = (1/V)[Σ_i M v_iα v_iβ + Σ_{i<j} r_ij,α F_ij,β]   (kinetic + elastic + dashpot)
//   S = −P_xy,  P = tr(P)/3,  T = ⟨|v_i|²⟩ (full 3D square),  z = 2 N_contacts / N
//   shear power S γ̇ V  vs  dissipation Σ_contacts −f_dash v_n  (their ratio → 1 in steady state)
//   layer profile: ⟨v_x⟩ in kLayers slabs of y; deviation max_l |⟨v_x⟩_l − v̄_x| / (γ̇ L)
#pragma once

#include <array>
#include <limits>
#include <string>
#include <vector>

#include "jamflow/forces.hpp"
#include "jamflow/system.hpp"

namespace jamflow {

struct ThermoSample {
  double step, time, strain;
  double S, P, T, z;
  double S_kin, S_el, S_dash;
  double P_kin, P_el, P_dash;
  double elastic_energy;
  double shear_power, dissipation;
  double profile_deviation;
  double measuring;  // 1 inside the measured window, 0 during warm-up
  // Ordering monitor (order_parameters.hpp), on the rows the run driver picks (orderRow); NaN on the others.
  double q6 = std::numeric_limits<double>::quiet_NaN();
  double layering = std::numeric_limits<double>::quiet_NaN();

  static constexpr int kFields = 20;
  static constexpr int kFieldsWithoutOrder = 18;  // checkpoint format ≤ 2
  std::array<double, kFields> asArray() const;
  static ThermoSample fromArray(const double* a);
  // with_order = false: the columns before q6 and layering existed (a run resumed from such a checkpoint keeps
  // its thermo.csv consistent).
  static std::string csvHeader(bool with_order = true);
  std::string csvRow(bool with_order = true) const;
};

// The thermo fields, one row each, in thermo.csv's column order (also the order of a checkpoint's samples and
// of asArray): the CSV column, the summary.json member (nullptr: not block-averaged into summary.json), the
// number format in thermo.csv, and whether the field belongs to the ordering monitor (q6 and layering: absent
// from thermo.csv files begun under checkpoint format ≤ 2, "nan" on rows where they were not measured).
// A new observable is a member of ThermoSample, a row here and its computation in measureThermo.
struct ThermoField {
  const char* csv;
  const char* summary;
  const char* format;
  double ThermoSample::*member;
  bool order_monitor = false;
};
inline constexpr std::array<ThermoField, ThermoSample::kFields> kThermoFields{{
    {"step", nullptr, "{:.0f}", &ThermoSample::step},
    {"time", nullptr, "{:.10g}", &ThermoSample::time},
    {"strain", nullptr, "{:.10g}", &ThermoSample::strain},
    {"S", "S", "{:.12e}", &ThermoSample::S},
    {"P", "P", "{:.12e}", &ThermoSample::P},
    {"T", "T", "{:.12e}", &ThermoSample::T},
    {"z", "z", "{:.8f}", &ThermoSample::z},
    {"S_kin", "S_kin", "{:.12e}", &ThermoSample::S_kin},
    {"S_el", "S_el", "{:.12e}", &ThermoSample::S_el},
    {"S_dash", "S_dash", "{:.12e}", &ThermoSample::S_dash},
    {"P_kin", "P_kin", "{:.12e}", &ThermoSample::P_kin},
    {"P_el", "P_el", "{:.12e}", &ThermoSample::P_el},
    {"P_dash", "P_dash", "{:.12e}", &ThermoSample::P_dash},
    {"E_el", "elastic_energy", "{:.12e}", &ThermoSample::elastic_energy},
    {"power_shear", "power_shear", "{:.12e}", &ThermoSample::shear_power},
    {"power_diss", "power_diss", "{:.12e}", &ThermoSample::dissipation},
    {"profile_dev", nullptr, "{:.6e}", &ThermoSample::profile_deviation},
    {"measuring", nullptr, "{:.0f}", &ThermoSample::measuring},
    {"q6", nullptr, "{:.6f}", &ThermoSample::q6, true},
    {"layering", nullptr, "{:.6f}", &ThermoSample::layering, true},
}};
// Position of a field in kThermoFields (and in asArray()).
constexpr int thermoFieldIndex(double ThermoSample::*member) {
  for (int f = 0; f < ThermoSample::kFields; ++f)
    if (kThermoFields[static_cast<std::size_t>(f)].member == member) return f;
  return -1;
}
static_assert(thermoFieldIndex(&ThermoSample::layering) == ThermoSample::kFields - 1, "every row filled");
static_assert(!kThermoFields[ThermoSample::kFieldsWithoutOrder - 1].order_monitor &&
                  kThermoFields[ThermoSample::kFieldsWithoutOrder].order_monitor,
              "the ordering monitor's fields come last (checkpoint format ≤ 2 ends before them)");

constexpr int kLayers = 10;

// Measures the current state. `layer_vx` receives the kLayers layer means of the fluctuation v_x.
ThermoSample measureThermo(const System& sys, const ContactMeasures& contacts, double run_strain, bool measuring,
                           std::array<double, kLayers>& layer_vx);

double profileDeviation(const std::array<double, kLayers>& layer_vx, double velocity_jump);

}  // namespace jamflow
