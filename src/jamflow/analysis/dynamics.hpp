// Dynamics estimators from multiple-tau correlator sums (definitions and choices: docs/analysis.md).
//   C_V(t)  = ⟨v_i(t)·v_i(0)⟩ / ⟨v_i²⟩ (and per component, each normalised by its own variance)
//   MSD(t)  = ⟨|δr_i(t) − δr_i(0)|²⟩, δr the exact non-affine displacement (and per component)
//   τ       C_V(τ) = 1/e, linear interpolation between the bracketing lags of the first downward crossing
//   τ_int   ∫_0^{t₃} C_V dt (trapezoid on the lag grid), t₃ the first lag with C_V < e^{-3}, plus the
//           exponential tail C_V(t₃)·τ_e, τ_e = (t₃ − τ)/ln(C_V(τ)/C_V(t₃)); NaN without τ
//   D_α     ½ d MSD_α/dt, D = (1/6) d MSD/dt: least-squares slope over the lags in [5τ, t_hi],
//           t_hi = min(largest lag with data, measured time / 2); needs ≥ 3 lags, else NaN
//   l_c     sqrt(MSD(τ)), MSD interpolated log–log between the bracketing lags
#pragma once

#include <array>
#include <cstddef>
#include <vector>

namespace jamflow::analysis {

// Rows with data, in increasing lag; value[0] the total, value[1..3] x, y, z.
struct CorrTable {
  std::vector<double> t;
  std::vector<std::array<double, 4>> value;
  std::size_t size() const { return t.size(); }
};

// sums: slots·3 (per x,y,z group), counts: slots; slot (l, j) ↔ lag j·2^l samples (MultiTau layout).
CorrTable vacfTable(const std::vector<double>& sums, const std::vector<double>& counts, int p, int levels, double dt);
CorrTable msdTable(const std::vector<double>& sums, const std::vector<double>& counts, int p, int levels, double dt,
                   std::size_t tracers);

struct DynamicsEstimate {
  double tau = 0, tau_int = 0, D = 0, D_y = 0, D_z = 0, l_c = 0;
  std::array<double, 6> asArray() const { return {tau, tau_int, D, D_y, D_z, l_c}; }
};

DynamicsEstimate estimateDynamics(const CorrTable& vacf, const CorrTable& msd, double measured_time);

// Jackknife over leave-one-out estimates θ_(b): err = sqrt((n−1)/n Σ (θ_(b) − mean θ_(·))²); non-finite
// estimates are dropped; NaN with fewer than 2.
double jackknifeError(const std::vector<double>& leave_one_out);

// Snapshot jackknife: at most kMaxJackknifeBlocks contiguous blocks of snapshots, so that correlated consecutive
// snapshots do not shrink the error; snapshot s of n belongs to block s · blocks / n.
constexpr std::size_t kMaxJackknifeBlocks = 8;
inline std::size_t jackknifeBlocks(std::size_t snapshots) { return snapshots < kMaxJackknifeBlocks ? snapshots : kMaxJackknifeBlocks; }
inline std::size_t jackknifeBlockOf(std::size_t s, std::size_t snapshots) { return s * jackknifeBlocks(snapshots) / snapshots; }

// Standard error of the mean of m values from their sum and sum of squares; NaN with fewer than 2.
double standardErrorOfMean(double sum, double sum_sq, double m);

}  // namespace jamflow::analysis
