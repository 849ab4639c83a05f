// Scaling collapses.
//
// 1. Scale collapse of curves y_p(x) (C_V(t) across rates → τ_p; H(r) across rates → ξ_p): find scales λ_p such
//    that the curves y_p(x/λ_p) fall on one master curve. Each curve is used from its maximum (x > 0) until it
//    first drops below `floor` × maximum (the noisy tail is left out); with `normalise` it is divided by its
//    maximum first. Quality (Bhattacharjee & Seno, J. Phys. A 34, 6375 (2001), with q = 2): for every ordered
//    pair of curves (p, j) and every point of j inside the range of p on the u = ln x − ln λ axis, the residual
//    y_j − y_p(u) (linear interpolation of p in u); Q = sqrt(mean residual²). Q is minimised over ln λ_p (one
//    curve held fixed) by Nelder–Mead from the 1/e-crossing points. The overall factor, which a collapse cannot
//    fix, is chosen so that the geometric mean of λ_p / x_{1/e,p} is 1 (x_{1/e,p}: where curve p first falls to
//    1/e of its maximum), so λ is "the 1/e time/length" averaged over the curves. Errors: the collapse is
//    repeated with each floor in `error_floors`; the largest change of ln λ_p gives its relative error.
//
// 2. Finite-size scaling collapse: y(x, L) = L^{-a} f(x L^{b}) for several data sets (S and P) sharing b. In
//    logarithms, X = ln x + b ln L, Y = ln y + a ln L. Quality (Houdayer & Hartmann, Phys. Rev. B 70, 014418
//    (2004)): for each point i, the two points of every other size that bracket X_i define, by a weighted
//    straight-line fit, the master-curve estimate Ȳ_i ± dȲ_i; Q = mean (Y_i − Ȳ_i)² / (dY_i² + dȲ_i²) over
//    the points that have a bracket (Q ≈ 1 for a collapse within errors). Parameter sets for which fewer than
//    `min_overlap_fraction` of the points overlap another size are rejected. Minimisation: a scan of b over
//    [b_lo, b_hi] with each a minimised on [a_lo, a_hi] (scan + golden section), then Nelder–Mead in all
//    parameters. Errors: parametric bootstrap (each Y resampled with its error, `bootstrap` replicas, fixed
//    RNG seed so the result is reproducible), the standard deviation of the replica optima, multiplied by
//    sqrt(Q_min) when Q_min > 1.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace jamflow::study {

struct Curve {
  std::vector<double> x, y;
};

struct ScaleCollapseOptions {
  double floor = 0.05;
  std::vector<double> error_floors = {0.1, 0.2};
  bool normalise = false;
};

struct ScaleCollapse {
  bool ok = false;
  std::vector<double> scale;      // λ_p (NaN for an unusable curve)
  std::vector<double> scale_err;  // absolute
  std::vector<double> e_fold;     // x_{1/e,p}
  double quality = std::numeric_limits<double>::quiet_NaN();
  std::string method;
};

ScaleCollapse collapseByScale(const std::vector<Curve>& curves, const ScaleCollapseOptions& opt = {});

// Bhattacharjee–Seno quality of curves at given ln λ (curves already trimmed and normalised); exposed for tests.
double scaleCollapseQuality(const std::vector<Curve>& trimmed, const std::vector<double>& log_scale,
                            int* overlap_count = nullptr);

struct FssPoint {
  double L = 0, x = 0, y = 0, yerr = 0;
};

struct FssDataset {
  std::string name;
  std::vector<FssPoint> points;
};

struct FssOptions {
  double a_lo = -2.0, a_hi = 8.0;
  double b_lo = 0.0, b_hi = 8.0;
  int b_scan = 81;
  int bootstrap = 200;
  std::uint64_t seed = 20240607;
  double min_rel_err = 1e-3;  // floor of dY = σ_y / y
  double min_overlap_fraction = 0.3;
};

struct FssResult {
  bool ok = false;
  double b = std::numeric_limits<double>::quiet_NaN(), b_err = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> a, a_err, quality;  // per data set
  double total_quality = std::numeric_limits<double>::quiet_NaN();
  int replicas = 0;
  int sizes = 0;
  bool ill_determined = false;
  std::string method;
};

FssResult fssCollapse(const std::vector<FssDataset>& sets, const FssOptions& opt = {});

// Houdayer–Hartmann quality of one data set at (a, b); returns a large penalty when too few points overlap.
double houdayerHartmann(const FssDataset& set, double a, double b, const FssOptions& opt);

}  // namespace jamflow::study
