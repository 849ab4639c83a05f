// Power-law fits y = A x^s by weighted least squares on logarithms.
//   Y = ln y, X = ln x, σ_Y = σ_y / y. With every point error positive and finite the fit is weighted by 1/σ_Y²
//   and the slope variance is the covariance-matrix value, multiplied by χ²/dof when that exceeds 1 (Birge
//   ratio: the point errors are then too small to explain the scatter). Without usable point errors the fit is
//   unweighted and the variance comes from the residual scatter (needs ≥ 3 points).
//   Window error: the fit is repeated on every sub-window that drops up to `max_trim` points at either end and
//   keeps at least `min_points`; the largest change of the slope is the window (systematic) error.
//   Reported error = sqrt(stat² + window²). Points with y ≤ 0, non-finite values, or x outside [x_lo, x_hi]
//   are excluded (and counted).
#pragma once

#include <limits>
#include <string>
#include <vector>

namespace jamflow::study {

struct LineFit {
  double intercept = 0.0, slope = 0.0;
  double var_intercept = 0.0, var_slope = 0.0, cov = 0.0;
  double chi2 = 0.0;
  int n = 0;
  bool ok = false;
};

// Weighted straight line Y = a + b X (w = 1/σ²; pass all w = 1 for an unweighted fit). The variances are the
// bare covariance-matrix values Σ = (AᵀWA)⁻¹ (no residual scaling).
LineFit fitLine(const std::vector<double>& X, const std::vector<double>& Y, const std::vector<double>& w);

struct PowerLawOptions {
  double x_lo = 0.0;
  double x_hi = std::numeric_limits<double>::infinity();
  int min_points = 3;  // smallest sub-window in the window variation
  int max_trim = 1;    // points dropped at either end in the window variation (2 when ≥ 8 points)
};

struct PowerLawFit {
  bool ok = false;
  double slope = std::numeric_limits<double>::quiet_NaN();
  double err = std::numeric_limits<double>::quiet_NaN();  // total
  double stat_err = std::numeric_limits<double>::quiet_NaN();
  double window_err = std::numeric_limits<double>::quiet_NaN();
  double amplitude = std::numeric_limits<double>::quiet_NaN();  // A of y = A x^slope
  double x_min = std::numeric_limits<double>::quiet_NaN(), x_max = std::numeric_limits<double>::quiet_NaN();
  double chi2_dof = std::numeric_limits<double>::quiet_NaN();
  int n_points = 0;
  int excluded = 0;
  bool weighted = false;
  int windows = 0;
  std::string method;  // one-line description of what was done (or why nothing could be)
};

PowerLawFit fitPowerLaw(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& yerr,
                        const PowerLawOptions& opt = {});

// Ratio q = a / b with independent errors propagated to first order.
struct ValueError {
  double value = std::numeric_limits<double>::quiet_NaN();
  double err = std::numeric_limits<double>::quiet_NaN();
};
ValueError ratio(const ValueError& a, const ValueError& b);

}  // namespace jamflow::study
