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

constexpr int kLayers = 10;

// Measures the current state. `layer_vx` receives the kLayers layer means of the fluctuation v_x.
ThermoSample measureThermo(const System& sys, const ContactMeasures& contacts, double run_strain, bool measuring,
                           std::array<double, kLayers>& layer_vx);

double profileDeviation(const std::array<double, kLayers>& layer_vx, double rate, double L);

}  // namespace jamflow
