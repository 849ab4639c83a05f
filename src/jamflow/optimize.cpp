// Nelder–Mead and a scan + golden-section 1-D minimiser (see optimize.hpp).
#include "jamflow/optimize.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace jamflow {

Minimum nelderMead(const Objective& f, std::vector<double> x0, const std::vector<double>& step, int max_evals,
                   double ftol) {
  const std::size_t n = x0.size();
  Minimum out;
  if (n == 0) {
    out.x = x0;
    out.f = f(x0);
    out.evaluations = 1;
    return out;
  }
  std::vector<std::vector<double>> simplex(n + 1, x0);
  for (std::size_t i = 0; i < n; ++i) simplex[i + 1][i] += step[i];
  std::vector<double> fv(n + 1);
  int evals = 0;
  auto eval = [&](const std::vector<double>& x) {
    ++evals;
    const double v = f(x);
    return std::isfinite(v) ? v : 1e300;
  };
  for (std::size_t i = 0; i <= n; ++i) fv[i] = eval(simplex[i]);
  std::vector<std::size_t> order(n + 1);
  while (evals < max_evals) {
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return fv[a] < fv[b]; });
    const std::size_t best = order.front(), worst = order.back(), second = order[n - 1];
    if (std::abs(fv[worst] - fv[best]) <= ftol * (std::abs(fv[best]) + ftol)) break;
    std::vector<double> centroid(n, 0.0);
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t i = 0; i < n; ++i) centroid[i] += simplex[order[k]][i] / static_cast<double>(n);
    auto along = [&](double t) {
      std::vector<double> x(n);
      for (std::size_t i = 0; i < n; ++i) x[i] = centroid[i] + t * (simplex[worst][i] - centroid[i]);
      return x;
    };
    const std::vector<double> xr = along(-1.0);
    const double fr = eval(xr);
    if (fr < fv[best]) {
      const std::vector<double> xe = along(-2.0);
      const double fe = eval(xe);
      if (fe < fr) {
        simplex[worst] = xe;
        fv[worst] = fe;
      } else {
        simplex[worst] = xr;
        fv[worst] = fr;
      }
      continue;
    }
    if (fr < fv[second]) {
      simplex[worst] = xr;
      fv[worst] = fr;
      continue;
    }
    const bool outside = fr < fv[worst];
    const std::vector<double> xc = along(outside ? -0.5 : 0.5);
    const double fc = eval(xc);
    if (fc < (outside ? fr : fv[worst])) {
      simplex[worst] = xc;
      fv[worst] = fc;
      continue;
    }
    // Shrink towards the best vertex.
    for (std::size_t k = 1; k <= n; ++k) {
      const std::size_t v = order[k];
      for (std::size_t i = 0; i < n; ++i) simplex[v][i] = simplex[best][i] + 0.5 * (simplex[v][i] - simplex[best][i]);
      fv[v] = eval(simplex[v]);
    }
  }
  const std::size_t b = static_cast<std::size_t>(std::min_element(fv.begin(), fv.end()) - fv.begin());
  out.x = simplex[b];
  out.f = fv[b];
  out.evaluations = evals;
  return out;
}

Minimum1D minimize1D(const std::function<double(double)>& f, double lo, double hi, int n_scan, double xtol) {
  n_scan = std::max(n_scan, 3);
  const double h = (hi - lo) / static_cast<double>(n_scan - 1);
  int best = 0;
  double fbest = 1e300;
  for (int k = 0; k < n_scan; ++k) {
    const double v = f(lo + h * k);
    if (std::isfinite(v) && v < fbest) {
      fbest = v;
      best = k;
    }
  }
  double a = lo + h * std::max(0, best - 1);
  double b = lo + h * std::min(n_scan - 1, best + 1);
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  double c = b - g * (b - a), d = a + g * (b - a);
  double fc = f(c), fd = f(d);
  while (b - a > xtol) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - g * (b - a);
      fc = f(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + g * (b - a);
      fd = f(d);
    }
  }
  Minimum1D out;
  out.x = 0.5 * (a + b);
  out.f = f(out.x);
  if (!(out.f <= fbest)) {
    out.x = lo + h * best;
    out.f = fbest;
  }
  return out;
}

}  // namespace jamflow
