// Scale collapse (Bhattacharjee–Seno) and finite-size-scaling collapse (Houdayer–Hartmann); see collapse.hpp.
#include "jamflow/study/collapse.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <random>

#include "jamflow/optimize.hpp"

namespace jamflow::study {

namespace {

// Part of a curve used in the collapse: from its maximum (x > 0) until it first drops below floor × max.
// Returns x > 0 ascending; y normalised by the maximum when `normalise`.
Curve trimCurve(const Curve& c, double floor, bool normalise, double* peak = nullptr) {
  Curve out;
  std::vector<std::size_t> idx;
  for (std::size_t i = 0; i < c.x.size() && i < c.y.size(); ++i)
    if (std::isfinite(c.x[i]) && c.x[i] > 0 && std::isfinite(c.y[i])) idx.push_back(i);
  std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return c.x[a] < c.x[b]; });
  if (idx.empty()) return out;
  std::size_t imax = 0;
  for (std::size_t k = 1; k < idx.size(); ++k)
    if (c.y[idx[k]] > c.y[idx[imax]]) imax = k;
  const double ymax = c.y[idx[imax]];
  if (peak) *peak = ymax;
  if (!(ymax > 0)) return out;
  for (std::size_t k = imax; k < idx.size(); ++k) {
    const double y = c.y[idx[k]];
    if (y < floor * ymax) break;
    out.x.push_back(c.x[idx[k]]);
    out.y.push_back(normalise ? y / ymax : y);
  }
  return out;
}

// Where the curve first falls to 1/e of its maximum (log-linear interpolation); NaN if it never does.
double eFold(const Curve& c) {
  const Curve t = trimCurve(c, 0.0, true);
  const double target = std::exp(-1.0);
  for (std::size_t k = 1; k < t.x.size(); ++k) {
    if (t.y[k] <= target) {
      const double f = (t.y[k - 1] - target) / (t.y[k - 1] - t.y[k]);
      return std::exp(std::log(t.x[k - 1]) + f * (std::log(t.x[k]) - std::log(t.x[k - 1])));
    }
  }
  return NAN;
}

double interpolate(const std::vector<double>& u, const std::vector<double>& y, double at) {
  const auto it = std::upper_bound(u.begin(), u.end(), at);
  if (it == u.begin()) return y.front();
  if (it == u.end()) return y.back();
  const std::size_t k = static_cast<std::size_t>(it - u.begin());
  const double f = (at - u[k - 1]) / (u[k] - u[k - 1]);
  return y[k - 1] + f * (y[k] - y[k - 1]);
}

}  // namespace

double scaleCollapseQuality(const std::vector<Curve>& trimmed, const std::vector<double>& log_scale,
                            int* overlap_count) {
  std::vector<std::vector<double>> u(trimmed.size());
  for (std::size_t p = 0; p < trimmed.size(); ++p)
    for (double x : trimmed[p].x) u[p].push_back(std::log(x) - log_scale[p]);
  double sum = 0.0;
  int count = 0;
  for (std::size_t p = 0; p < trimmed.size(); ++p) {
    if (u[p].size() < 2) continue;
    for (std::size_t j = 0; j < trimmed.size(); ++j) {
      if (j == p) continue;
      for (std::size_t k = 0; k < u[j].size(); ++k) {
        if (u[j][k] < u[p].front() || u[j][k] > u[p].back()) continue;
        const double r = trimmed[j].y[k] - interpolate(u[p], trimmed[p].y, u[j][k]);
        sum += r * r;
        ++count;
      }
    }
  }
  if (overlap_count) *overlap_count = count;
  if (count == 0) return 1e6;
  return std::sqrt(sum / count);
}

namespace {

// Collapse at one floor: returns ln λ (unanchored, NaN for unusable curves) and the quality.
std::vector<double> collapseAt(const std::vector<Curve>& curves, double floor, bool normalise,
                               const std::vector<double>& guess, double* quality) {
  std::vector<Curve> trimmed;
  std::vector<std::size_t> used;
  for (std::size_t p = 0; p < curves.size(); ++p) {
    Curve t = trimCurve(curves[p], floor, normalise);
    if (t.x.size() >= 2 && std::isfinite(guess[p])) {
      trimmed.push_back(std::move(t));
      used.push_back(p);
    }
  }
  std::vector<double> out(curves.size(), NAN);
  if (used.empty()) return out;
  if (used.size() == 1) {
    out[used[0]] = guess[used[0]];
    if (quality) *quality = NAN;
    return out;
  }
  // Reference: the first usable curve keeps its guess; optimise the others.
  const double ref = guess[used[0]];
  const int total = std::accumulate(trimmed.begin(), trimmed.end(), 0,
                                    [](int s, const Curve& c) { return s + static_cast<int>(c.x.size()); });
  auto objective = [&](const std::vector<double>& v) {
    std::vector<double> ls(used.size());
    ls[0] = ref;
    for (std::size_t k = 1; k < used.size(); ++k) ls[k] = v[k - 1];
    int overlap = 0;
    const double q = scaleCollapseQuality(trimmed, ls, &overlap);
    // Reject shifts that leave a curve without overlap (a trivial "collapse").
    if (overlap < std::max(3, total / 5)) return 1e6 + (total - overlap);
    return q;
  };
  std::vector<double> x0, step;
  for (std::size_t k = 1; k < used.size(); ++k) {
    x0.push_back(guess[used[k]]);
    step.push_back(0.2);
  }
  Minimum m = nelderMead(objective, x0, step, 4000, 1e-12);
  m = nelderMead(objective, m.x, std::vector<double>(step.size(), 0.05), 4000, 1e-12);
  out[used[0]] = ref;
  for (std::size_t k = 1; k < used.size(); ++k) out[used[k]] = m.x[k - 1];
  if (quality) *quality = m.f;
  return out;
}

}  // namespace

ScaleCollapse collapseByScale(const std::vector<Curve>& curves, const ScaleCollapseOptions& opt) {
  ScaleCollapse out;
  const std::size_t n = curves.size();
  out.scale.assign(n, NAN);
  out.scale_err.assign(n, NAN);
  out.e_fold.assign(n, NAN);
  std::vector<double> guess(n, NAN);
  int usable = 0;
  for (std::size_t p = 0; p < n; ++p) {
    out.e_fold[p] = eFold(curves[p]);
    const Curve t = trimCurve(curves[p], opt.floor, opt.normalise);
    if (t.x.size() < 2) continue;
    guess[p] = std::log(std::isfinite(out.e_fold[p]) ? out.e_fold[p] : t.x.back());
    ++usable;
  }
  if (usable == 0) {
    out.method = "not available: no curve with at least 2 usable points";
    return out;
  }
  double quality = NAN;
  std::vector<double> ls = collapseAt(curves, opt.floor, opt.normalise, guess, &quality);
  // Anchor: geometric mean of λ_p / x_{1/e,p} = 1.
  auto anchor = [&](std::vector<double>& v) {
    double shift = 0.0;
    int k = 0;
    for (std::size_t p = 0; p < n; ++p)
      if (std::isfinite(v[p]) && std::isfinite(out.e_fold[p])) {
        shift += std::log(out.e_fold[p]) - v[p];
        ++k;
      }
    if (k > 0)
      for (double& x : v) x += shift / k;
  };
  anchor(ls);
  std::vector<double> spread(n, 0.0);
  int variants = 0;
  for (double f : opt.error_floors) {
    std::vector<double> alt = collapseAt(curves, f, opt.normalise, ls, nullptr);
    anchor(alt);
    ++variants;
    for (std::size_t p = 0; p < n; ++p)
      if (std::isfinite(alt[p]) && std::isfinite(ls[p])) spread[p] = std::max(spread[p], std::abs(alt[p] - ls[p]));
  }
  for (std::size_t p = 0; p < n; ++p) {
    if (!std::isfinite(ls[p])) continue;
    out.scale[p] = std::exp(ls[p]);
    out.scale_err[p] = variants > 0 ? out.scale[p] * spread[p] : NAN;
  }
  out.quality = quality;
  out.ok = true;
  if (usable == 1) {
    out.method = "single curve: its 1/e point";
  } else {
    std::string floors;
    for (double f : opt.error_floors) floors += fmt::format("{}{:g}", floors.empty() ? "" : ", ", f);
    out.method = fmt::format(
        "scale collapse of {} curves{} (Bhattacharjee-Seno q=2 quality {:.3g}, curves used down to {:g} of their "
        "maximum; scale fixed by geometric mean of lambda/x_1/e = 1; errors: change of ln lambda with floors {})",
        usable, opt.normalise ? " normalised by their maxima" : "", quality, opt.floor, floors);
  }
  return out;
}

// ---------------------------------------------------------------------------------------------- finite-size

namespace {

struct SizeCurve {
  double lnL = 0;
  std::vector<double> lnx, lny, dY;  // sorted by lnx
};

std::vector<SizeCurve> prepare(const FssDataset& set, double min_rel_err) {
  std::map<double, std::vector<FssPoint>> by_size;
  for (const auto& p : set.points)
    if (p.L > 0 && p.x > 0 && p.y > 0 && std::isfinite(p.y)) by_size[p.L].push_back(p);
  std::vector<SizeCurve> out;
  for (auto& [L, pts] : by_size) {
    std::sort(pts.begin(), pts.end(), [](const FssPoint& a, const FssPoint& b) { return a.x < b.x; });
    SizeCurve c;
    c.lnL = std::log(L);
    for (const auto& p : pts) {
      c.lnx.push_back(std::log(p.x));
      c.lny.push_back(std::log(p.y));
      const double rel = std::isfinite(p.yerr) && p.yerr > 0 ? p.yerr / p.y : 0.0;
      c.dY.push_back(std::max(rel, min_rel_err));
    }
    out.push_back(std::move(c));
  }
  return out;
}

double hhQuality(const std::vector<SizeCurve>& curves, double a, double b, double min_overlap_fraction) {
  double sum = 0.0;
  int terms = 0, total = 0;
  std::vector<double> fx, fy, fw;
  for (std::size_t p = 0; p < curves.size(); ++p) {
    const SizeCurve& cp = curves[p];
    for (std::size_t i = 0; i < cp.lnx.size(); ++i) {
      ++total;
      const double Xi = cp.lnx[i] + b * cp.lnL;
      const double Yi = cp.lny[i] + a * cp.lnL;
      fx.clear();
      fy.clear();
      fw.clear();
      for (std::size_t j = 0; j < curves.size(); ++j) {
        if (j == p) continue;
        const SizeCurve& cj = curves[j];
        const double shiftX = b * cj.lnL, shiftY = a * cj.lnL;
        for (std::size_t k = 0; k + 1 < cj.lnx.size(); ++k) {
          const double x0 = cj.lnx[k] + shiftX, x1 = cj.lnx[k + 1] + shiftX;
          if (x0 <= Xi && Xi <= x1) {
            for (std::size_t m : {k, k + 1}) {
              fx.push_back(cj.lnx[m] + shiftX);
              fy.push_back(cj.lny[m] + shiftY);
              fw.push_back(1.0 / (cj.dY[m] * cj.dY[m]));
            }
            break;
          }
        }
      }
      if (fx.size() < 2) continue;
      double S = 0, Sx = 0, Sy = 0, Sxx = 0, Sxy = 0;
      for (std::size_t m = 0; m < fx.size(); ++m) {
        S += fw[m];
        Sx += fw[m] * fx[m];
        Sy += fw[m] * fy[m];
        Sxx += fw[m] * fx[m] * fx[m];
        Sxy += fw[m] * fx[m] * fy[m];
      }
      const double det = S * Sxx - Sx * Sx;
      if (!(det > 0)) continue;
      const double slope = (S * Sxy - Sx * Sy) / det;
      const double icpt = (Sxx * Sy - Sx * Sxy) / det;
      const double Ybar = icpt + slope * Xi;
      const double dYbar2 = (Sxx - 2.0 * Xi * Sx + Xi * Xi * S) / det;
      const double r = Yi - Ybar;
      sum += r * r / (cp.dY[i] * cp.dY[i] + dYbar2);
      ++terms;
    }
  }
  if (total == 0) return 1e12;
  const double frac = static_cast<double>(terms) / total;
  if (terms == 0 || frac < min_overlap_fraction) return 1e12 * (1.0 + min_overlap_fraction - frac);
  return sum / terms;
}

struct JointFit {
  double b = NAN;
  std::vector<double> a;
  std::vector<double> q;
  double total = NAN;
};

double totalQuality(const std::vector<std::vector<SizeCurve>>& sets, const std::vector<double>& v, const FssOptions& opt,
                    std::vector<double>* per_set = nullptr) {
  const double b = v[0];
  double pen = 0.0;
  if (b < opt.b_lo) pen += 1e12 * (1 + opt.b_lo - b);
  if (b > opt.b_hi) pen += 1e12 * (1 + b - opt.b_hi);
  double sum = 0.0;
  for (std::size_t m = 0; m < sets.size(); ++m) {
    const double a = v[m + 1];
    if (a < opt.a_lo) pen += 1e12 * (1 + opt.a_lo - a);
    if (a > opt.a_hi) pen += 1e12 * (1 + a - opt.a_hi);
    const double q = hhQuality(sets[m], a, b, opt.min_overlap_fraction);
    if (per_set) per_set->push_back(q);
    sum += q;
  }
  return sum / static_cast<double>(sets.size()) + pen;
}

JointFit minimiseJoint(const std::vector<std::vector<SizeCurve>>& sets, const FssOptions& opt, const double* start) {
  JointFit out;
  std::vector<double> x0(sets.size() + 1);
  if (start) {
    x0.assign(start, start + sets.size() + 1);
  } else {
    double best = 1e300;
    const int nb = std::max(opt.b_scan, 3);
    for (int k = 0; k < nb; ++k) {
      const double b = opt.b_lo + (opt.b_hi - opt.b_lo) * k / (nb - 1);
      double sum = 0.0;
      std::vector<double> as;
      for (const auto& s : sets) {
        const Minimum1D m = minimize1D([&](double a) { return hhQuality(s, a, b, opt.min_overlap_fraction); },
                                       opt.a_lo, opt.a_hi, 41, 1e-4);
        sum += m.f;
        as.push_back(m.x);
      }
      if (sum < best) {
        best = sum;
        x0[0] = b;
        for (std::size_t m = 0; m < as.size(); ++m) x0[m + 1] = as[m];
      }
    }
  }
  auto f = [&](const std::vector<double>& v) { return totalQuality(sets, v, opt); };
  std::vector<double> step(x0.size(), 0.1);
  Minimum m = nelderMead(f, x0, step, 3000, 1e-10);
  m = nelderMead(f, m.x, std::vector<double>(x0.size(), 0.02), 2000, 1e-12);
  out.b = m.x[0];
  out.a.assign(m.x.begin() + 1, m.x.end());
  out.total = totalQuality(sets, m.x, opt, &out.q);
  return out;
}

}  // namespace

double houdayerHartmann(const FssDataset& set, double a, double b, const FssOptions& opt) {
  return hhQuality(prepare(set, opt.min_rel_err), a, b, opt.min_overlap_fraction);
}

FssResult fssCollapse(const std::vector<FssDataset>& sets, const FssOptions& opt) {
  FssResult out;
  std::vector<std::vector<SizeCurve>> prepared;
  int min_sizes = 1 << 30;
  for (const auto& s : sets) {
    auto p = prepare(s, opt.min_rel_err);
    int sizes_with_two = 0;
    for (const auto& c : p)
      if (c.lnx.size() >= 2) ++sizes_with_two;
    min_sizes = std::min(min_sizes, static_cast<int>(p.size()));
    if (p.size() < 2 || sizes_with_two < 1) {
      out.method = fmt::format("not available: needs at least 2 system sizes (the {} data have {}), one with 2+ rates",
                               s.name, p.size());
      out.a.assign(sets.size(), NAN);
      out.a_err.assign(sets.size(), NAN);
      out.quality.assign(sets.size(), NAN);
      out.sizes = static_cast<int>(p.size());
      return out;
    }
    prepared.push_back(std::move(p));
  }
  if (sets.empty()) {
    out.method = "not available: no data";
    return out;
  }
  out.sizes = min_sizes;
  const JointFit best = minimiseJoint(prepared, opt, nullptr);
  out.b = best.b;
  out.a = best.a;
  out.quality = best.q;
  out.total_quality = best.total;
  if (!(best.total < 1e11)) {
    out.a.assign(sets.size(), NAN);
    out.a_err.assign(sets.size(), NAN);
    out.b = NAN;
    out.method = "not available: no exponents within the search ranges give overlapping sizes";
    return out;
  }
  out.ok = true;
  // Parametric bootstrap.
  std::mt19937_64 rng(opt.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::vector<double> start(sets.size() + 1);
  start[0] = best.b;
  for (std::size_t m = 0; m < sets.size(); ++m) start[m + 1] = best.a[m];
  std::vector<std::vector<double>> reps;
  for (int r = 0; r < opt.bootstrap; ++r) {
    auto replica = prepared;
    for (auto& set : replica)
      for (auto& c : set)
        for (std::size_t i = 0; i < c.lny.size(); ++i) c.lny[i] += c.dY[i] * gauss(rng);
    const JointFit f = minimiseJoint(replica, opt, start.data());
    if (!(f.total < 1e11)) continue;
    std::vector<double> v{f.b};
    v.insert(v.end(), f.a.begin(), f.a.end());
    reps.push_back(std::move(v));
  }
  out.replicas = static_cast<int>(reps.size());
  const double inflate = best.total > 1.0 ? std::sqrt(best.total) : 1.0;
  auto sd = [&](std::size_t k) -> double {
    if (reps.size() < 2) return NAN;
    double mean = 0.0;
    for (const auto& v : reps) mean += v[k] / static_cast<double>(reps.size());
    double var = 0.0;
    for (const auto& v : reps) var += (v[k] - mean) * (v[k] - mean) / static_cast<double>(reps.size() - 1);
    return std::sqrt(var) * inflate;
  };
  out.b_err = sd(0);
  out.a_err.resize(sets.size());
  for (std::size_t m = 0; m < sets.size(); ++m) out.a_err[m] = sd(m + 1);
  const double span = opt.b_hi - opt.b_lo;
  const bool at_bound = best.b < opt.b_lo + 1e-3 * span || best.b > opt.b_hi - 1e-3 * span;
  out.ill_determined = at_bound || !(out.b_err < span / 8.0);
  std::string names;
  for (const auto& s : sets) names += (names.empty() ? "" : ", ") + s.name;
  out.method = fmt::format(
      "finite-size collapse y = L^-a f(rate L^b) of {} over {} sizes (shared b; Houdayer-Hartmann quality {:.3g}; "
      "scan of b in [{:g}, {:g}] + Nelder-Mead; errors: sd of {} parametric bootstrap replicas{})",
      names, min_sizes, best.total, opt.b_lo, opt.b_hi, out.replicas,
      inflate > 1 ? fmt::format(" x sqrt(Q) = {:.3g}", inflate) : std::string());
  if (out.ill_determined)
    out.method += at_bound ? "; ILL-DETERMINED: optimum at the edge of the search range"
                           : "; ILL-DETERMINED: the data do not fix b (no finite-size crossover resolved)";
  return out;
}

}  // namespace jamflow::study
