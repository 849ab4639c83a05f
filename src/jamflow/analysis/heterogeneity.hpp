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

// Correlation-length estimators on H coarse-grained into shells of width 0.5 starting at r_min (the largest
// grain diameter, i.e. beyond the contact peak); H̃_k = Σ num / Σ den over shell k, r̃_k its centre.
//   xi       exponential fit: least squares of ln H̃_k = a − r̃_k/ξ over the shells k < k_end, k_end the first
//            shell with H̃_k ≤ e^{-3} H̃_0 (or ≤ 0); needs H̃_0 > 0 and two shells (NaN otherwise)
//   xi_zero  first zero crossing of H̃ (linear interpolation between shell centres); NaN if none up to L/2
struct XiEstimate {
  double xi, xi_zero;
};
XiEstimate xiFromH(const HrTable& t, double r_min);

class HrAccumulator {
 public:
  HrAccumulator() = default;
  HrAccumulator(double bin, double r_min) : bin_(bin), r_min_(r_min) {}

  void add(const PairHistogram& h);
  std::size_t snapshots() const { return self_.size(); }
  double bin() const { return bin_; }

  HrTable table() const;           // all snapshots
  HrTable table(std::size_t leave_out) const;  // all but one (jackknife)
  ValueError xi() const;      // exponential-fit estimator, jackknife error
  ValueError xiZero() const;  // first zero crossing, jackknife error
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
