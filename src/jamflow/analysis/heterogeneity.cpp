// HrAccumulator (see heterogeneity.hpp).
#include "jamflow/analysis/heterogeneity.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <stdexcept>

#include "jamflow/analysis/dynamics.hpp"

namespace jamflow::analysis {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

namespace {

struct Shells {
  std::vector<double> r, h;
};

Shells coarseShells(const HrTable& t, double r_min) {
  constexpr double kWidth = 0.5;
  Shells s;
  std::vector<double> num, den;
  for (std::size_t k = 1; k < t.size(); ++k) {  // row 0 is the r = 0 (i = j) row
    if (t.r[k] < r_min || !(t.pair_count[k] > 0) || !std::isfinite(t.H[k])) continue;
    const auto shell = static_cast<std::size_t>((t.r[k] - r_min) / kWidth);
    if (shell >= num.size()) {
      num.resize(shell + 1, 0.0);
      den.resize(shell + 1, 0.0);
    }
    num[shell] += t.H[k] * t.pair_count[k];
    den[shell] += t.pair_count[k];
  }
  for (std::size_t k = 0; k < num.size(); ++k) {
    if (!(den[k] > 0)) break;  // stop at a gap (the last, partial shell near L/2 is kept)
    s.r.push_back(r_min + (static_cast<double>(k) + 0.5) * kWidth);
    s.h.push_back(num[k] / den[k]);
  }
  return s;
}

double xiFit(const HrTable& t, double r_min) {
  const Shells s = coarseShells(t, r_min);
  if (s.h.empty() || !(s.h[0] > 0)) return kNaN;
  const double stop = std::exp(-3.0) * s.h[0];
  std::size_t end = 0;
  while (end < s.h.size() && s.h[end] > stop) ++end;
  if (end < 2) return kNaN;
  double n = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < end; ++k) {
    const double y = std::log(s.h[k]);
    n += 1;
    sx += s.r[k];
    sy += y;
    sxx += s.r[k] * s.r[k];
    sxy += s.r[k] * y;
  }
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  return slope < 0 ? -1.0 / slope : kNaN;
}

double xiZeroCrossing(const HrTable& t, double r_min) {
  const Shells s = coarseShells(t, r_min);
  for (std::size_t k = 1; k < s.h.size(); ++k)
    if (s.h[k - 1] > 0 && s.h[k] <= 0) return s.r[k - 1] + s.h[k - 1] / (s.h[k - 1] - s.h[k]) * (s.r[k] - s.r[k - 1]);
  return kNaN;
}

}  // namespace

XiEstimate xiFromH(const HrTable& t, double r_min) { return {xiFit(t, r_min), xiZeroCrossing(t, r_min)}; }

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
  for (std::size_t s = 0; s < ns; ++s)
    if (s != leave_out) {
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
      if (s != leave_out && n_[s] > 0) {
        const double v = self_[s] / n_[s];
        s1 += v;
        s2 += v * v;
      }
    if (used >= 2) t.H_err[0] = std::sqrt(std::max(0.0, (s2 - s1 * s1 / used) / (used - 1)) / used);
  }
  for (std::size_t b = 0; b < bins_; ++b) {
    double sn = 0, sd = 0, s1 = 0, s2 = 0, m = 0;
    for (std::size_t s = 0; s < ns; ++s) {
      if (s == leave_out) continue;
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
    t.H_err.push_back(m >= 2 ? std::sqrt(std::max(0.0, (s2 - s1 * s1 / m) / (m - 1)) / m) : kNaN);
  }
  return t;
}

HrTable HrAccumulator::table() const { return table(static_cast<std::size_t>(-1)); }

ValueError HrAccumulator::jackknife(double (*estimator)(const HrTable&, double)) const {
  const double mean = estimator(table(), r_min_);
  std::vector<double> loo;
  if (snapshots() >= 2)
    for (std::size_t s = 0; s < snapshots(); ++s) loo.push_back(estimator(table(s), r_min_));
  return {mean, jackknifeError(loo)};
}

ValueError HrAccumulator::xi() const { return jackknife(&xiFit); }
ValueError HrAccumulator::xiZero() const { return jackknife(&xiZeroCrossing); }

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
