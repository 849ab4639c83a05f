// Power-law fits (see fit.hpp).
#include "jamflow/study/fit.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace jamflow::study {

LineFit fitLine(const std::vector<double>& X, const std::vector<double>& Y, const std::vector<double>& w) {
  LineFit f;
  f.n = static_cast<int>(X.size());
  if (X.size() < 2) return f;
  double S = 0, Sx = 0, Sy = 0;
  for (std::size_t i = 0; i < X.size(); ++i) {
    S += w[i];
    Sx += w[i] * X[i];
    Sy += w[i] * Y[i];
  }
  const double xm = Sx / S, ym = Sy / S;
  double Sxx = 0, Sxy = 0;
  for (std::size_t i = 0; i < X.size(); ++i) {
    Sxx += w[i] * (X[i] - xm) * (X[i] - xm);
    Sxy += w[i] * (X[i] - xm) * (Y[i] - ym);
  }
  if (!(Sxx > 0)) return f;
  f.slope = Sxy / Sxx;
  f.intercept = ym - f.slope * xm;
  f.var_slope = 1.0 / Sxx;
  f.var_intercept = 1.0 / S + xm * xm / Sxx;
  f.cov = -xm / Sxx;
  for (std::size_t i = 0; i < X.size(); ++i) {
    const double r = Y[i] - f.intercept - f.slope * X[i];
    f.chi2 += w[i] * r * r;
  }
  f.ok = true;
  return f;
}

namespace {

struct Prepared {
  std::vector<double> X, Y, sY, x;
};

// Slope, its statistical error and amplitude for points [b, e) of the prepared (sorted) data.
struct WindowFit {
  bool ok = false;
  double slope = NAN, stat = NAN, amplitude = NAN, chi2_dof = NAN;
};

WindowFit fitWindow(const Prepared& p, std::size_t b, std::size_t e, bool weighted) {
  WindowFit out;
  const std::vector<double> X(p.X.begin() + static_cast<std::ptrdiff_t>(b), p.X.begin() + static_cast<std::ptrdiff_t>(e));
  const std::vector<double> Y(p.Y.begin() + static_cast<std::ptrdiff_t>(b), p.Y.begin() + static_cast<std::ptrdiff_t>(e));
  std::vector<double> w(X.size(), 1.0);
  if (weighted)
    for (std::size_t i = 0; i < X.size(); ++i) w[i] = 1.0 / (p.sY[b + i] * p.sY[b + i]);
  const LineFit f = fitLine(X, Y, w);
  if (!f.ok) return out;
  out.ok = true;
  out.slope = f.slope;
  out.amplitude = std::exp(f.intercept);
  const int dof = f.n - 2;
  if (weighted) {
    double var = f.var_slope;
    if (dof > 0) {
      out.chi2_dof = f.chi2 / dof;
      var *= std::max(1.0, out.chi2_dof);
    }
    out.stat = std::sqrt(var);
  } else if (dof > 0) {
    out.chi2_dof = f.chi2 / dof;  // residual variance of ln y
    out.stat = std::sqrt(f.var_slope * out.chi2_dof);
  }
  return out;
}

}  // namespace

PowerLawFit fitPowerLaw(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& yerr,
                        const PowerLawOptions& opt) {
  PowerLawFit out;
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (std::isfinite(x[i]) && x[i] > 0 && std::isfinite(y[i]) && y[i] > 0 && x[i] >= opt.x_lo * (1 - 1e-9) &&
        x[i] <= opt.x_hi * (1 + 1e-9))
      idx.push_back(i);
    else
      ++out.excluded;
  }
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  Prepared p;
  bool weighted = !idx.empty();
  for (std::size_t i : idx) {
    p.x.push_back(x[i]);
    p.X.push_back(std::log(x[i]));
    p.Y.push_back(std::log(y[i]));
    const double e = i < yerr.size() ? yerr[i] : NAN;
    p.sY.push_back(e / y[i]);
    if (!(std::isfinite(e) && e > 0)) weighted = false;
  }
  const std::size_t n = p.X.size();
  out.n_points = static_cast<int>(n);
  out.weighted = weighted;
  if (n < 2) {
    out.method = fmt::format("not available: {} usable point{} (need 2)", n, n == 1 ? "" : "s");
    return out;
  }
  const WindowFit full = fitWindow(p, 0, n, weighted);
  if (!full.ok) {
    out.method = "not available: all points at the same x";
    return out;
  }
  out.ok = true;
  out.slope = full.slope;
  out.stat_err = full.stat;
  out.amplitude = full.amplitude;
  out.chi2_dof = full.chi2_dof;
  out.x_min = p.x.front();
  out.x_max = p.x.back();
  // Window variation.
  const int trim = n >= 8 ? std::max(opt.max_trim, 2) : opt.max_trim;
  const std::size_t min_pts = static_cast<std::size_t>(std::max(2, opt.min_points));
  double window = 0.0;
  int windows = 0;
  for (int lo = 0; lo <= trim; ++lo)
    for (int hi = 0; hi <= trim; ++hi) {
      if (lo == 0 && hi == 0) continue;
      const std::size_t b = static_cast<std::size_t>(lo);
      if (n < b + static_cast<std::size_t>(hi) + min_pts) continue;
      const std::size_t e = n - static_cast<std::size_t>(hi);
      const WindowFit w = fitWindow(p, b, e, weighted);
      if (!w.ok) continue;
      ++windows;
      window = std::max(window, std::abs(w.slope - full.slope));
    }
  out.windows = windows;
  out.window_err = windows > 0 ? window : NAN;
  if (std::isfinite(out.stat_err))
    out.err = std::sqrt(out.stat_err * out.stat_err + (windows > 0 ? window * window : 0.0));
  else if (windows > 0)
    out.err = window;
  std::string how = weighted ? "weighted least squares on ln y vs ln rate (1/sigma^2 from the point errors"
                             : "unweighted least squares on ln y vs ln rate (no point errors; scatter-based";
  how += weighted && std::isfinite(full.chi2_dof) && full.chi2_dof > 1
             ? fmt::format(", errors scaled by sqrt(chi2/dof) = {:.2g})", std::sqrt(full.chi2_dof))
             : ")";
  if (windows > 0)
    out.method = fmt::format("{}, {} points; error = stat (+) max slope change over {} sub-window{} dropping <= {} "
                             "end point{}",
                             how, n, windows, windows == 1 ? "" : "s", trim, trim == 1 ? "" : "s");
  else
    out.method = fmt::format("{}, {} points; too few points to vary the window (error: statistical only)", how, n);
  if (!std::isfinite(out.err)) out.method += "; no error estimate (2 points without errors)";
  return out;
}

ValueError ratio(const ValueError& a, const ValueError& b) {
  ValueError q;
  if (!std::isfinite(a.value) || !std::isfinite(b.value) || b.value == 0) return q;
  q.value = a.value / b.value;
  if (std::isfinite(a.err) && std::isfinite(b.err)) {
    const double ra = a.value != 0 ? a.err / a.value : 0.0;
    const double rb = b.err / b.value;
    q.err = std::abs(q.value) * std::sqrt(ra * ra + rb * rb);
    if (a.value == 0) q.err = a.err / std::abs(b.value);
  }
  return q;
}

}  // namespace jamflow::study
