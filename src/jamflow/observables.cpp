// Observables: kinetic tensor in the zero-momentum fluctuation frame, contact tensors, layer profile.
#include "jamflow/observables.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace jamflow {

std::array<double, ThermoSample::kFields> ThermoSample::asArray() const {
  std::array<double, kFields> a{};
  for (int f = 0; f < kFields; ++f) a[static_cast<std::size_t>(f)] = this->*kThermoFields[static_cast<std::size_t>(f)].member;
  return a;
}

ThermoSample ThermoSample::fromArray(const double* a) {
  ThermoSample t{};
  for (int f = 0; f < kFields; ++f) t.*kThermoFields[static_cast<std::size_t>(f)].member = a[f];
  return t;
}

std::string ThermoSample::csvHeader(bool with_order) {
  std::string h;
  for (const ThermoField& f : kThermoFields) {
    if (f.order_monitor && !with_order) continue;
    if (!h.empty()) h += ',';
    h += f.csv;
  }
  return h + '\n';
}

std::string ThermoSample::csvRow(bool with_order) const {
  std::string row;
  for (const ThermoField& f : kThermoFields) {
    if (f.order_monitor && !with_order) continue;
    if (!row.empty()) row += ',';
    const double v = this->*f.member;
    row += f.order_monitor && !std::isfinite(v) ? std::string("nan") : fmt::format(fmt::runtime(f.format), v);
  }
  return row + '\n';
}

double profileDeviation(const std::array<double, kLayers>& layer_vx, double velocity_jump) {
  if (velocity_jump <= 0.0) return 0.0;
  double mean = 0.0;
  for (double v : layer_vx) mean += v / kLayers;
  double dev = 0.0;
  for (double v : layer_vx) dev = std::max(dev, std::abs(v - mean));
  return dev / velocity_jump;
}

ThermoSample measureThermo(const System& sys, const ContactMeasures& c, double run_strain, bool measuring,
                           std::array<double, kLayers>& layer_vx) {
  const Particles& p = sys.particles();
  const LeesEdwardsBox& box = sys.box();
  const std::size_t n = p.size();
  const double L = box.length();
  double mx = 0, my = 0, mz = 0;
  for (std::size_t i = 0; i < n; ++i) {
    mx += sys.fluctuationVx(i);
    my += p.vy[i];
    mz += p.vz[i];
  }
  const double inv_n = 1.0 / static_cast<double>(n);
  mx *= inv_n;
  my *= inv_n;
  mz *= inv_n;
  std::array<double, 6> kin{};  // xx yy zz xy xz yz
  std::array<double, kLayers> sum{};
  std::array<double, kLayers> count{};
  for (std::size_t i = 0; i < n; ++i) {
    const double ux = sys.fluctuationVx(i) - mx, uy = p.vy[i] - my, uz = p.vz[i] - mz;
    kin[0] += ux * ux;
    kin[1] += uy * uy;
    kin[2] += uz * uz;
    kin[3] += ux * uy;
    kin[4] += ux * uz;
    kin[5] += uy * uz;
    // Clamped (a non-finite y of a blown-up state lands in layer 0; the health check then reports it).
    const double f = p.y[i] / L * kLayers;
    const int layer = f >= 0.0 ? std::min(kLayers - 1, static_cast<int>(std::min(f, double{kLayers}))) : 0;
    sum[layer] += ux + mx;
    count[layer] += 1.0;
  }
  for (int l = 0; l < kLayers; ++l) layer_vx[l] = count[l] > 0 ? sum[l] / count[l] : 0.0;
  const double V = box.volume();
  const double M = p.mass;
  ThermoSample s{};
  s.step = static_cast<double>(sys.stepCount());
  s.time = sys.time();
  s.strain = run_strain;
  s.S_kin = -M * kin[3] / V;
  s.S_el = -c.elastic[3] / V;
  s.S_dash = -c.dashpot[3] / V;
  s.S = s.S_kin + s.S_el + s.S_dash;
  s.P_kin = M * (kin[0] + kin[1] + kin[2]) / (3 * V);
  s.P_el = (c.elastic[0] + c.elastic[1] + c.elastic[2]) / (3 * V);
  s.P_dash = (c.dashpot[0] + c.dashpot[1] + c.dashpot[2]) / (3 * V);
  s.P = s.P_kin + s.P_el + s.P_dash;
  s.T = (kin[0] + kin[1] + kin[2]) * inv_n;
  s.z = 2.0 * c.contacts * inv_n;
  s.elastic_energy = c.elastic_energy;
  s.shear_power = s.S * box.shearRate() * V;
  s.dissipation = c.dissipation;
  s.profile_deviation = profileDeviation(layer_vx, box.velocityJump());
  s.measuring = measuring ? 1.0 : 0.0;
  return s;
}

}  // namespace jamflow
