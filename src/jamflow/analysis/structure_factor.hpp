// Structure factor of the mobility field and the Ornstein–Zernike length (docs/analysis.md, "ξ_k and χ_m").
//   S_m(k) = |Σ_i δm_i e^{i k·r_i}|² / N
//   k = (2π/L) (n1, n2 − n1 t, n3), n integers, t = Δ/L: the reciprocal lattice of the sliding brick, whose
//       lattice vectors are (L,0,0), (Δ,L,0), (0,0,L), so k·r is the same for every image of a particle.
//   Shells of width dk = 2π/L in |k| (shell j ≥ 1: |k| ∈ [(j − ½) dk, (j + ½) dk)) up to k_max; one of each ±k
//   pair (S_m(−k) = S_m(k)); at most `max_vectors` per shell, evenly strided through the shell's list.
//   OZ fit: S_m(k) = c + d k² + χ_m / (1 + k²ξ_k²) over the shells with |k| ≤ k_fit. The constant c carries
//       the uncorrelated part of the field (its self term); without it a large self term drags ξ_k to a fraction
//       of the true length. d k² is the smooth background of a field seen through the packing: for a field
//       independent of the positions S_m = ρ P(k) + Σ_{q≠−k} P(q) S(k + q)/V, the packing's S(k) (≈ 0 at small
//       k, ≈ 0.5 at k = 4) smoothed by the field's own spectrum, c + d k² + O(k⁴) at the fit's k. (b S(k) in its
//       place is right only for ξ ≫ 1, where P is narrow: it biased ξ_k +11-19 % at ξ0 = 2 on fixed-amplitude
//       fields, docs/analysis.md.) S(k) = |Σ_i e^{ik·r_i}|²/N is still measured and written to sk.csv.
//       Weighted least squares with σ_j = S_fit(k_j) / sqrt(vectors_j · snapshots) (|F_k|² of
//       a Gaussian field is exponentially distributed); (c, χ_m) are linear for fixed ξ, ξ by a scan of ln ξ
//       and golden section (minimize1D). Window: k_fit = min(k_max, max(kFitMin, kFitTimesXi / ξ_k)),
//       iterated from k_max: the plateau and the decay (k ξ up to ~6) at every ξ, and at least k = 2.5, so that
//       d is fixed by the shells beyond the OZ turnover at large ξ.
//   Errors: jackknife over contiguous blocks of snapshots (at most 8 blocks), so that correlated consecutive
//       snapshots do not shrink the error.
#pragma once

#include <cstddef>
#include <vector>

#include "jamflow/analysis/state_io.hpp"
#include "jamflow/box.hpp"

namespace jamflow::analysis {

struct StructureFactorOptions {
  double k_max = 4.0;           // largest |k| computed (units 1/d)
  std::size_t max_vectors = 64;  // per shell
};

// One snapshot: per shell, Σ over its vectors of |F_k|²/N, the vector count, and Σ |k|.
struct ShellSums {
  double dk = 0;
  std::size_t particles = 0;
  std::vector<double> s_sum, k_sum, vectors;  // index j − 1 for shell j
  std::vector<double> rho_sum;                // Σ |Σ_i e^{ik·r_i}|²/N: the packing's own S(k), same vectors
  std::size_t shells() const { return s_sum.size(); }
};

// The wavevectors (sheared lattice at the box's offset) grouped by shell; exposed for tests.
struct WaveVector {
  int n1, n2, n3;
  double kx, ky, kz;
  std::size_t shell;  // j − 1
};
std::vector<WaveVector> shellVectors(const LeesEdwardsBox& box, const StructureFactorOptions& opt);

// S_m(k) of weights w (δm) at positions wrapped into the box.
ShellSums fieldStructureFactor(const std::vector<double>& x, const std::vector<double>& y,
                               const std::vector<double>& z, const std::vector<double>& w,
                               const LeesEdwardsBox& box, const StructureFactorOptions& opt = {});

struct OzFit {
  bool ok = false;
  double xi = 0, chi = 0, background = 0, background_slope = 0, k_fit = 0;  // c, d
  std::size_t shells = 0;
};
constexpr double kFitTimesXi = 6.0;
constexpr double kFitMin = 2.5;
// k, S, weight counts (vectors · snapshots) per shell.
// With `basis` (a value per shell; the accumulator passes k²) the model gains a term d·basis(k).
OzFit fitOrnsteinZernike(const std::vector<double>& k, const std::vector<double>& S, const std::vector<double>& counts,
                         double k_max, const std::vector<double>& basis = {});

struct XiChi {
  double xi, xi_err, chi, chi_err;
};

class StructureFactorAccumulator {
 public:
  void add(const ShellSums& s);
  std::size_t snapshots() const { return particles_.size(); }
  // Shell table over all snapshots but those of block `leave_out` (SIZE_MAX: all).
  void table(std::size_t leave_out, std::vector<double>& k, std::vector<double>& S, std::vector<double>& counts,
             std::vector<double>* S_pack = nullptr) const;
  OzFit fit(std::size_t leave_out = SIZE_MAX) const;
  XiChi estimate() const;  // fit of all snapshots, jackknife errors over blocks
  std::size_t blocks() const;
  std::string csv() const;  // k,S_m,vectors,S_err (per-snapshot spread)

  void save(StateWriter& w) const;
  void load(StateReader& r);

 private:
  double dk_ = 0;
  std::size_t shells_ = 0;
  std::vector<double> snap_s_, snap_k_, snap_n_, snap_p_;  // [snapshot][shell], flattened
  std::vector<double> particles_;                  // [snapshot]
};

}  // namespace jamflow::analysis
