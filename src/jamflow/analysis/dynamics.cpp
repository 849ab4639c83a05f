// Dynamics estimators (see dynamics.hpp).
#include "jamflow/analysis/dynamics.hpp"

#include <cmath>
#include <cstdint>
#include <limits>

namespace jamflow::analysis {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

template <class F>
void forSlots(const std::vector<double>& counts, int p, int levels, F&& f) {
  for (int l = 0; l < levels; ++l)
    for (int j = (l == 0 ? 0 : p / 2); j < p; ++j) {
      const std::size_t slot = static_cast<std::size_t>(l) * p + j;
      if (slot < counts.size() && counts[slot] > 0) f(slot, static_cast<double>(static_cast<std::int64_t>(j) << l));
    }
}

}  // namespace

CorrTable vacfTable(const std::vector<double>& sums, const std::vector<double>& counts, int p, int levels, double dt) {
  CorrTable t;
  if (counts.empty() || counts[0] <= 0) return t;
  const double c0[3] = {sums[0] / counts[0], sums[1] / counts[0], sums[2] / counts[0]};
  const double c0t = c0[0] + c0[1] + c0[2];
  forSlots(counts, p, levels, [&](std::size_t slot, double lag) {
    const double* s = &sums[slot * 3];
    const double n = counts[slot];
    std::array<double, 4> v{};
    v[0] = c0t > 0 ? (s[0] + s[1] + s[2]) / n / c0t : kNaN;
    for (int g = 0; g < 3; ++g) v[1 + g] = c0[g] > 0 ? s[g] / n / c0[g] : kNaN;
    t.t.push_back(lag * dt);
    t.value.push_back(v);
  });
  return t;
}

CorrTable msdTable(const std::vector<double>& sums, const std::vector<double>& counts, int p, int levels, double dt,
                   std::size_t tracers) {
  CorrTable t;
  forSlots(counts, p, levels, [&](std::size_t slot, double lag) {
    const double* s = &sums[slot * 3];
    const double n = counts[slot] * static_cast<double>(tracers);
    std::array<double, 4> v{};
    for (int g = 0; g < 3; ++g) v[1 + g] = s[g] / n;
    v[0] = v[1] + v[2] + v[3];
    t.t.push_back(lag * dt);
    t.value.push_back(v);
  });
  return t;
}

DynamicsEstimate estimateDynamics(const CorrTable& vacf, const CorrTable& msd, double measured_time) {
  DynamicsEstimate e{kNaN, kNaN, kNaN, kNaN, kNaN, kNaN};
  // τ: first downward crossing of 1/e.
  const double target = std::exp(-1.0);
  for (std::size_t k = 1; k < vacf.size(); ++k) {
    const double a = vacf.value[k - 1][0], b = vacf.value[k][0];
    if (a >= target && b < target) {
      e.tau = vacf.t[k - 1] + (a - target) / (a - b) * (vacf.t[k] - vacf.t[k - 1]);
      break;
    }
  }
  // τ_int: ∫ C_V up to t₃, the first lag with C_V < e^{-3}, plus the exponential tail C_V(t₃) τ_e, where
  // τ_e = (t₃ − τ) / ln(C_V(τ) / C_V(t₃)) is the decay time between τ and t₃ (exact for an exponential).
  if (std::isfinite(e.tau)) {
    const double stop = std::exp(-3.0);
    double integral = 0.0;
    for (std::size_t k = 1; k < vacf.size(); ++k) {
      const double a = vacf.value[k - 1][0], b = vacf.value[k][0];
      integral += 0.5 * (a + b) * (vacf.t[k] - vacf.t[k - 1]);
      if (b < stop) {
        const double t3 = vacf.t[k];
        double tail = 0.0;
        if (b > 0 && t3 > e.tau) tail = b * (t3 - e.tau) / std::log(target / b);
        e.tau_int = integral + tail;
        break;
      }
    }
  }
  // D: least-squares slope of the MSD over [5τ, t_hi], t_hi = min(largest lag, measured time / 2), ≥ 3 lags.
  if (msd.size() >= 2 && std::isfinite(e.tau)) {
    const double tmax = std::min(msd.t.back(), measured_time / 2.0);
    const double tmin = 5.0 * e.tau;
    double sw = 0, st = 0, stt = 0;
    std::array<double, 4> sv{}, stv{};
    for (std::size_t k = 0; k < msd.size(); ++k) {
      if (msd.t[k] < tmin || msd.t[k] > tmax) continue;
      sw += 1;
      st += msd.t[k];
      stt += msd.t[k] * msd.t[k];
      for (int c = 0; c < 4; ++c) {
        sv[c] += msd.value[k][c];
        stv[c] += msd.t[k] * msd.value[k][c];
      }
    }
    const double den = sw * stt - st * st;
    if (sw >= 3 && den > 0) {
      auto slope = [&](int c) { return (sw * stv[c] - st * sv[c]) / den; };
      e.D = slope(0) / 6.0;
      e.D_y = slope(2) / 2.0;
      e.D_z = slope(3) / 2.0;
    }
  }
  // l_c = sqrt(MSD(τ)).
  if (std::isfinite(e.tau)) {
    for (std::size_t k = 1; k < msd.size(); ++k) {
      if (msd.t[k - 1] <= e.tau && msd.t[k] >= e.tau && msd.t[k - 1] > 0 && msd.value[k - 1][0] > 0 &&
          msd.value[k][0] > 0) {
        const double f = std::log(e.tau / msd.t[k - 1]) / std::log(msd.t[k] / msd.t[k - 1]);
        const double lm = std::log(msd.value[k - 1][0]) + f * (std::log(msd.value[k][0]) - std::log(msd.value[k - 1][0]));
        e.l_c = std::sqrt(std::exp(lm));
        break;
      }
    }
  }
  return e;
}

double standardErrorOfMean(double sum, double sum_sq, double m) {
  if (!(m >= 2)) return kNaN;
  return std::sqrt(std::max(0.0, (sum_sq - sum * sum / m) / (m - 1)) / m);
}

double jackknifeError(const std::vector<double>& leave_one_out) {
  double sum = 0;
  std::size_t n = 0;
  for (double v : leave_one_out)
    if (std::isfinite(v)) {
      sum += v;
      ++n;
    }
  if (n < 2) return kNaN;
  const double mean = sum / static_cast<double>(n);
  double ss = 0;
  for (double v : leave_one_out)
    if (std::isfinite(v)) ss += (v - mean) * (v - mean);
  return std::sqrt(static_cast<double>(n - 1) / static_cast<double>(n) * ss);
}

}  // namespace jamflow::analysis
