// HrAccumulator (see heterogeneity.hpp).
#include "jamflow/analysis/heterogeneity.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "jamflow/analysis/dynamics.hpp"
#include "jamflow/optimize.hpp"

namespace jamflow::analysis {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

namespace {

struct Shells {
  std::vector<double> r, h, pairs, err;  // err: standard error from the snapshot spread (NaN with one snapshot)
};

Shells coarseShells(const HrTable& t, double r_min) {
  constexpr double kWidth = 0.5;
  Shells s;
  std::vector<double> num, den, var;
  for (std::size_t k = 1; k < t.size(); ++k) {  // row 0 is the r = 0 (i = j) row
    if (t.r[k] < r_min || !(t.pair_count[k] > 0) || !std::isfinite(t.H[k])) continue;
    const auto shell = static_cast<std::size_t>((t.r[k] - r_min) / kWidth);
    if (shell >= num.size()) {
      num.resize(shell + 1, 0.0);
      den.resize(shell + 1, 0.0);
      var.resize(shell + 1, 0.0);
    }
    num[shell] += t.H[k] * t.pair_count[k];
    den[shell] += t.pair_count[k];
    const double e = (k < t.H_err.size() ? t.H_err[k] : kNaN) * t.pair_count[k];
    var[shell] += e * e;
  }
  for (std::size_t k = 0; k < num.size(); ++k) {
    if (!(den[k] > 0)) break;  // stop at a gap (the last, partial shell near L/2 is kept)
    s.r.push_back(r_min + (static_cast<double>(k) + 0.5) * kWidth);
    s.h.push_back(num[k] / den[k]);
    s.pairs.push_back(den[k]);
    s.err.push_back(std::sqrt(var[k]) / den[k]);
  }
  return s;
}

// Weighted least squares of H̃_k = A e^{−r̃_k/ξ}/r̃_k over the shells with r̃_k ≤ r_hi: A is linear (solved
// for each ξ), ξ found by a scan and golden section in ln ξ. Weights 1/σ_k² (σ_k the snapshot standard error;
// independent of H̃_k for Gaussian data, so they do not bias the fit, unlike weights built from H̃_k itself);
// the pair counts with a single snapshot.
TailFit tailOnce(const Shells& s, double r_hi) {
  TailFit f;
  std::size_t end = 0;
  while (end < s.h.size() && s.r[end] <= r_hi) ++end;
  if (end < 3) return f;
  bool have_err = true;
  for (std::size_t k = 0; k < end; ++k) have_err = have_err && std::isfinite(s.err[k]) && s.err[k] > 0;
  std::vector<double> w(end);
  for (std::size_t k = 0; k < end; ++k) w[k] = have_err ? 1.0 / (s.err[k] * s.err[k]) : s.pairs[k];
  double amplitude = 0;
  auto chi2 = [&](double log_xi) {
    const double xi = std::exp(log_xi);
    double sgh = 0, sgg = 0, shh = 0;
    for (std::size_t k = 0; k < end; ++k) {
      const double g = std::exp(-s.r[k] / xi) / s.r[k];
      sgh += w[k] * g * s.h[k];
      sgg += w[k] * g * g;
      shh += w[k] * s.h[k] * s.h[k];
    }
    amplitude = sgh / sgg;
    return shh - sgh * sgh / sgg;
  };
  const double lo = std::log(0.05), hi = std::log(std::max(1.0, 2.0 * s.r[end - 1]));
  const Minimum1D m = minimize1D(chi2, lo, hi, 121, 1e-9);
  chi2(m.x);
  if (!(amplitude > 0) || m.x >= hi - 1e-6) return f;  // no positive tail, or no decay inside the window
  f.xi = std::exp(m.x);
  f.amplitude = amplitude;
  f.r_lo = s.r[0];
  f.r_hi = s.r[end - 1];
  f.ok = true;
  return f;
}

}  // namespace

TailFit fitCorrelationTail(const HrTable& t, double r_lo, double box_length) {
  // δm_i = m_i − ⟨m⟩ in each snapshot forces Σ_{i≠j} δm_i δm_j = −Σ δm_i²: beyond the correlation, H sits at
  // c0 ≈ −S_m(0)/N, with S_m(0) = [Σ δm_i² + 2 Σ_{i<j, r<R} (δm_i δm_j − c0)]/N the correlation (H − c0)
  // summed out to R (the end of the fitted tail plus 4ξ). The fit is done on H − c0 over
  // r ≤ min(L/3, r_lo + kTailWindow ξ) (beyond L/3 the periodic images of a long correlation flatten H), then
  // c0 and the window are re-estimated from it.
  constexpr double kTailWindow = 6.0;
  TailFit f;
  if (t.size() < 2 || !(t.pair_count[0] > 0) || !std::isfinite(t.H[0])) return f;
  const double n = t.pair_count[0];
  double c0 = 0, r_hi = box_length / 3.0;
  for (int pass = 0; pass < 5; ++pass) {
    HrTable shifted = t;
    for (std::size_t k = 1; k < shifted.size(); ++k) shifted.H[k] -= c0;
    f = tailOnce(coarseShells(shifted, r_lo), r_hi);
    if (!f.ok) break;
    f.offset = c0;
    // c0 = −[H(0) N + 2 Σ_{r<R} (H − c0) n_pairs] / N², solved for c0 (iterating it instead converges only as
    // q^k after k updates, q = 2 Σ_{r<R} n_pairs / N² ≈ 0.5 for R = L/2: the last fit used c0 after four
    // updates, 6–7 % short).
    const double R = std::min(0.5 * box_length, f.r_hi + 4 * f.xi);
    double s0 = t.H[0] * n, pairs = 0;
    for (std::size_t k = 1; k < t.size(); ++k)
      if (t.r[k] < R && t.pair_count[k] > 0 && std::isfinite(t.H[k])) {
        s0 += 2 * t.H[k] * t.pair_count[k];
        pairs += 2 * t.pair_count[k];
      }
    c0 = -s0 / (n * n - pairs);
    r_hi = std::min(box_length / 3.0, r_lo + kTailWindow * f.xi);
  }
  return f;
}

namespace {

double xiFit(const HrTable& t, double r_min) {
  const TailFit f = fitCorrelationTail(t, 2.0 * r_min, 2.0 * t.r.back());
  return f.ok ? f.xi : kNaN;
}

double xiZeroCrossing(const HrTable& t, double r_min) {
  const Shells s = coarseShells(t, r_min);
  for (std::size_t k = 1; k < s.h.size(); ++k)
    if (s.h[k - 1] > 0 && s.h[k] <= 0) return s.r[k - 1] + s.h[k - 1] / (s.h[k - 1] - s.h[k]) * (s.r[k] - s.r[k - 1]);
  return kNaN;
}

}  // namespace

XiEstimate xiFromH(const HrTable& t, double r_min) { return {xiFit(t, r_min), xiZeroCrossing(t, r_min)}; }

std::size_t HrAccumulator::blocks() const { return jackknifeBlocks(snapshots()); }

void HrAccumulator::add(const PairHistogram& h) {
  if (self_.empty()) {
    bin_ = h.bin;
    bins_ = h.bins();
  } else if (h.bins() != bins_ || h.bin != bin_) {
    throw std::invalid_argument("HrAccumulator: snapshots with different binning");
  }
  num_.insert(num_.end(), h.num.begin(), h.num.end());
  den_.insert(den_.end(), h.den.begin(), h.den.end());
  self_.push_back(h.self_num);
  n_.push_back(static_cast<double>(h.particles));
}

HrTable HrAccumulator::table(std::size_t leave_out) const {
  HrTable t;
  const std::size_t ns = snapshots();
  double self = 0, n = 0, used = 0;
  auto left = [&](std::size_t s) { return leave_out != SIZE_MAX && jackknifeBlockOf(s, ns) == leave_out; };
  for (std::size_t s = 0; s < ns; ++s)
    if (!left(s)) {
      self += self_[s];
      n += n_[s];
      used += 1;
    }
  if (used == 0) return t;
  t.r.push_back(0.0);
  t.H.push_back(n > 0 ? self / n : kNaN);
  t.pair_count.push_back(n / used);
  t.H_err.push_back(kNaN);
  {  // spread of the per-snapshot self term
    double s1 = 0, s2 = 0;
    for (std::size_t s = 0; s < ns; ++s)
      if (!left(s) && n_[s] > 0) {
        const double v = self_[s] / n_[s];
        s1 += v;
        s2 += v * v;
      }
    t.H_err[0] = standardErrorOfMean(s1, s2, used);
  }
  for (std::size_t b = 0; b < bins_; ++b) {
    double sn = 0, sd = 0, s1 = 0, s2 = 0, m = 0;
    for (std::size_t s = 0; s < ns; ++s) {
      if (left(s)) continue;
      const double nu = num_[s * bins_ + b], de = den_[s * bins_ + b];
      sn += nu;
      sd += de;
      if (de > 0) {
        const double h = nu / de;
        s1 += h;
        s2 += h * h;
        m += 1;
      }
    }
    t.r.push_back((static_cast<double>(b) + 0.5) * bin_);
    t.H.push_back(sd > 0 ? sn / sd : kNaN);
    t.pair_count.push_back(sd / used);
    t.H_err.push_back(standardErrorOfMean(s1, s2, m));
  }
  return t;
}

HrTable HrAccumulator::table() const { return table(SIZE_MAX); }

ValueError HrAccumulator::jackknife(double (*estimator)(const HrTable&, double)) const {
  const double mean = estimator(table(), r_min_);
  std::vector<double> loo;
  if (blocks() >= 2)
    for (std::size_t b = 0; b < blocks(); ++b) loo.push_back(estimator(table(b), r_min_));
  return {mean, jackknifeError(loo)};
}

ValueError HrAccumulator::xi() const { return tail().xi; }
ValueError HrAccumulator::xiZero() const { return jackknife(&xiZeroCrossing); }

TailEstimate HrAccumulator::tail() const {
  // One fit per (leave-out) table gives ξ, A and c0 together.
  auto fit = [this](const HrTable& t) { return fitCorrelationTail(t, 2.0 * r_min_, 2.0 * t.r.back()); };
  auto part = [](const TailFit& f, double TailFit::*member) { return f.ok ? f.*member : kNaN; };
  const TailFit all = fit(table());
  std::vector<TailFit> loo;
  if (blocks() >= 2)
    for (std::size_t b = 0; b < blocks(); ++b) loo.push_back(fit(table(b)));
  auto estimate = [&](double TailFit::*member) {
    std::vector<double> v;
    for (const TailFit& f : loo) v.push_back(part(f, member));
    return ValueError{part(all, member), jackknifeError(v)};
  };
  return {estimate(&TailFit::xi), estimate(&TailFit::amplitude), estimate(&TailFit::offset)};
}

std::string HrAccumulator::csv() const {
  const HrTable t = table();
  std::string out = "r,H,pair_count,H_err\n";
  auto num = [](double v) { return std::isfinite(v) ? fmt::format("{:.10g}", v) : std::string("nan"); };
  for (std::size_t k = 0; k < t.size(); ++k)
    out += fmt::format("{:.4f},{},{},{}\n", t.r[k], num(t.H[k]), num(t.pair_count[k]), num(t.H_err[k]));
  return out;
}

void HrAccumulator::save(StateWriter& w) const {
  w.num(bin_);
  w.num(r_min_);
  w.u64(bins_);
  w.vec(num_);
  w.vec(den_);
  w.vec(self_);
  w.vec(n_);
}

void HrAccumulator::load(StateReader& r) {
  bin_ = r.num();
  r_min_ = r.num();
  bins_ = r.u64();
  r.vec(num_);
  r.vec(den_);
  r.vec(self_);
  r.vec(n_);
  if (num_.size() != bins_ * self_.size() || den_.size() != num_.size() || n_.size() != self_.size())
    StateReader::fail("H(r) arrays are inconsistent");
}

}  // namespace jamflow::analysis
