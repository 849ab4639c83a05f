// Observables: kinetic tensor in the zero-momentum fluctuation frame, contact tensors, layer profile.
#include "jamflow/observables.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace jamflow {

std::array<double, ThermoSample::kFields> ThermoSample::asArray() const {
  return {step,  time,  strain, S,     P,     T,           z,           S_kin,           S_el,      S_dash,
          P_kin, P_el,  P_dash, elastic_energy, shear_power, dissipation, profile_deviation, measuring, q6, layering};
}

ThermoSample ThermoSample::fromArray(const double* a) {
  return {a[0],  a[1],  a[2],  a[3],  a[4],  a[5],  a[6],  a[7],  a[8],  a[9],
          a[10], a[11], a[12], a[13], a[14], a[15], a[16], a[17], a[18], a[19]};
}

std::string ThermoSample::csvHeader(bool with_order) {
  return std::string("step,time,strain,S,P,T,z,S_kin,S_el,S_dash,P_kin,P_el,P_dash,E_el,power_shear,power_diss,"
                     "profile_dev,measuring") +
         (with_order ? ",q6,layering\n" : "\n");
}

std::string ThermoSample::csvRow(bool with_order) const {
  auto order = [](double v) { return std::isfinite(v) ? fmt::format("{:.6f}", v) : std::string("nan"); };
  return fmt::format("{:.0f},{:.10g},{:.10g},{:.12e},{:.12e},{:.12e},{:.8f},{:.12e},{:.12e},{:.12e},{:.12e},{:.12e},"
                     "{:.12e},{:.12e},{:.12e},{:.12e},{:.6e},{:.0f}{}\n",
                     step, time, strain, S, P, T, z, S_kin, S_el, S_dash, P_kin, P_el, P_dash, elastic_energy,
                     shear_power, dissipation, profile_deviation, measuring,
                     with_order ? fmt::format(",{},{}", order(q6), order(layering)) : std::string());
}

double profileDeviation(const std::array<double, kLayers>& layer_vx, double rate, double L) {
  if (rate <= 0.0) return 0.0;
  double mean = 0.0;
  for (double v : layer_vx) mean += v / kLayers;
  double dev = 0.0;
  for (double v : layer_vx) dev = std::max(dev, std::abs(v - mean));
  return dev / (rate * L);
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
  s.profile_deviation = profileDeviation(layer_vx, box.shearRate(), L);
  s.measuring = measuring ? 1.0 : 0.0;
  return s;
}

}  // namespace jamflow
