// HrAccumulator: H(r) over snapshots (per-snapshot pair sums kept for error bars) and the correlation
// length ξ (estimator in docs/analysis.md and xiFromH below).
//   H(r_b)   = Σ_snapshots num_b / Σ_snapshots den_b         (pair-weighted average over snapshots)
//   H(0)     = Σ δm_i² / Σ N                                 (the i = j terms, reported as the row r = 0)
//   H_err    standard error of the per-snapshot h(r_b; t) over snapshots
//   ξ        from the averaged H (estimators below); error by jackknife over snapshots
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "jamflow/analysis/pair_correlation.hpp"
#include "jamflow/analysis/state_io.hpp"

namespace jamflow::analysis {

struct HrTable {
  std::vector<double> r, H, pair_count, H_err;  // row 0: r = 0 (i = j terms); then bin centres
  std::size_t size() const { return r.size(); }
};

struct ValueError {
  double mean;
  double err;
};

// Correlation-length estimators on H coarse-grained into shells of width 0.5 starting at r_lo; H̃_k = Σ num /
// Σ den over shell k, r̃_k its centre.
//   xi       the correlation of the field beyond the packing's first two coordination shells (r_lo = 2 d):
//            the 3D Ornstein–Zernike form H̃ = A e^{−r̃/ξ} / r̃ (the Fourier partner of S_m(k) = χ/(1 + k²ξ²),
//            structure_factor.hpp), by weighted least squares on H̃ (weights 1/σ_k², σ_k the snapshot
//            standard error) over the shells r_lo ≤ r̃_k ≤ min(L/3, r_lo + 6ξ) (iterated; periodic images
//            flatten H̃ beyond L/3). H(r) is an average over pairs at r, so the packing's g(r) is
//            divided out; the contact peak and the split second shell (r ≈ 1 … 2) carry the packing's own
//            structure and are left out. NaN with fewer than 3 such shells or no positive, decaying tail. The finite-N offset of a connected
//            correlation, c0 ≈ −S_m(0)/N (δm sums to zero in each snapshot), is estimated from H itself and
//            subtracted first (fitCorrelationTail).
//   xi_zero  first zero crossing of H̃ from r_lo = the largest diameter (linear interpolation); NaN if none
// Errors: jackknife over contiguous blocks of snapshots (jackknifeBlocks, dynamics.hpp).
struct XiEstimate {
  double xi, xi_zero;
};
XiEstimate xiFromH(const HrTable& t, double r_min);

struct TailFit {
  bool ok = false;
  double xi = 0, amplitude = 0, r_lo = 0, r_hi = 0, offset = 0;  // offset: c0 below
};
TailFit fitCorrelationTail(const HrTable& t, double r_lo, double box_length);
struct TailEstimate {
  ValueError xi, amplitude, offset;
};

class HrAccumulator {
 public:
  HrAccumulator() = default;
  HrAccumulator(double bin, double r_min) : bin_(bin), r_min_(r_min) {}

  void add(const PairHistogram& h);
  std::size_t snapshots() const { return self_.size(); }
  double bin() const { return bin_; }

  HrTable table() const;           // all snapshots
  HrTable table(std::size_t leave_out) const;  // all but jackknife block leave_out
  ValueError xi() const;      // tail (OZ) estimator, jackknife error
  ValueError xiZero() const;  // first zero crossing, jackknife error
  TailEstimate tail() const;  // ξ, A and c0 of the tail fit (the fit is of H − c0), jackknife errors
  std::size_t blocks() const;
  double rMin() const { return r_min_; }
  std::string csv() const;        // r,H,pair_count,H_err

  void save(StateWriter& w) const;
  void load(StateReader& r);

 private:
  ValueError jackknife(double (*estimator)(const HrTable&, double)) const;
  double bin_ = 0.05, r_min_ = 1.0;
  std::size_t bins_ = 0;
  std::vector<double> num_, den_;  // [snapshot][bin]
  std::vector<double> self_, n_;   // [snapshot]
};

}  // namespace jamflow::analysis
