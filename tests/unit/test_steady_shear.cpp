// Steady shear at the model's state point, N = 2000, φ = 0.639, γ̇ = 1e-2, dt = 0.02 (FIRE start, linear profile),
// warm-up strain 1, then strain 2 measured at every step:
//   energy balance  ⟨S γ̇ V⟩ / ⟨dissipation⟩ = 1 within 2%: the work done by the boundary shear goes into the
//     dashpots, d/dt (K + U) = S γ̇ V − Σ ζ v_n². Over a window T the exact statement is
//     ⟨S γ̇ V⟩ − ⟨diss⟩ = ΔE / T; the residual of that identity is the integrator's error, checked to 0.3%
//     (measured −0.1% at dt = 0.02 for five seeds and windows of strain 1–6). The plain ratio also carries
//     ΔE / (T ⟨diss⟩), the slow tail of the start-up transient: −0.2% to −1.6% for windows of strain 1 at four seeds.
//   linear mean velocity profile: time-averaged lab ⟨v_x⟩ in 10 y-layers equals γ̇(ȳ_l − L/2) (ȳ_l the mean y
//     of the layer's particles) and γ̇(y_l − L/2) at the layer centre, within 2% of γ̇L. At N = 2000 the slow
//     long-wavelength velocity modes leave 0.9–1.7% in windows of strain 1 (0.9% at strain 6), so the window is 2.
// One test for both, so the run is paid once (about 10 s on one core), for boundary and SLLOD driving.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include "jamflow/config.hpp"
#include "jamflow/observables.hpp"
#include "jamflow/system.hpp"

namespace jamflow {
namespace {

class SteadyShear : public ::testing::TestWithParam<const char*> {};

TEST_P(SteadyShear, EnergyBalanceAndLinearVelocityProfile) {
  Config cfg;
  cfg.driving = GetParam();
  cfg.n = 2000;
  cfg.phi = 0.639;
  cfg.rate = 1e-2;
  cfg.dt = 0.02;
  cfg.validate();
  System sys(cfg);
  sys.initialiseRandom(2024, true);
  const double L = sys.box().length();
  const long steps_per_strain = std::lround(1.0 / (cfg.rate * cfg.dt));
  for (long s = 0; s < steps_per_strain; ++s) sys.step(false);

  double power = 0, diss = 0, e_first = 0, e_last = 0, z = 0;
  std::array<double, kLayers> sum_vx{}, sum_us{}, count{}, layers{};
  long samples = 0;
  const long window = 2 * steps_per_strain;
  for (long s = 0; s < window; ++s) {
    const ContactMeasures m = sys.step(true);
    const ThermoSample t = measureThermo(sys, m, 0.0, true, layers);
    power += t.shear_power;
    diss += t.dissipation;
    z += t.z;
    const double e = 0.5 * t.T * static_cast<double>(cfg.n) + t.elastic_energy;
    if (s == 0) e_first = e;
    e_last = e;
    ++samples;
    if (s % 5 == 0) {
      const Particles& p = sys.particles();
      for (std::size_t i = 0; i < p.size(); ++i) {
        const int l = std::min(kLayers - 1, static_cast<int>(p.y[i] / L * kLayers));
        sum_vx[l] += p.vx[i] + (sys.peculiarVelocities() ? sys.box().streamingVelocityX(p.y[i]) : 0.0);  // lab
        sum_us[l] += sys.box().streamingVelocityX(p.y[i]);
        count[l] += 1;
      }
    }
  }
  power /= static_cast<double>(samples);
  diss /= static_cast<double>(samples);
  z /= static_cast<double>(samples);
  const double ratio = power / diss;
  const double t_window = static_cast<double>(samples) * cfg.dt;
  std::printf("%s N=%lld L=%.4f: <S rate V> = %.6e, <diss> = %.6e, ratio = %.5f, dE/(T<diss>) = %.2e, z = %.3f\n",
              GetParam(), static_cast<long long>(cfg.n), L, power, diss, ratio, (e_last - e_first) / (t_window * diss), z);
  EXPECT_GT(diss, 0.0);
  EXPECT_GT(z, 4.0) << "a dense sheared packing";
  EXPECT_NEAR(ratio, 1.0, 0.02);
  const double residual = (power - diss - (e_last - e_first) / t_window) / diss;
  EXPECT_NEAR(residual, 0.0, 3e-3) << "energy equation d/dt(K + U) = S γ̇ V − dissipation violated";

  const double scale = cfg.rate * L;
  double worst_mean = 0, worst_centre = 0;
  for (int l = 0; l < kLayers; ++l) {
    ASSERT_GT(count[l], 0);
    const double vx = sum_vx[l] / count[l];
    const double affine_mean = sum_us[l] / count[l];
    const double affine_centre = cfg.rate * ((l + 0.5) * L / kLayers - 0.5 * L);
    std::printf("layer %d: <vx> = %+.5e  gamma(ybar-L/2) = %+.5e  gamma(y_c-L/2) = %+.5e\n", l, vx, affine_mean,
                affine_centre);
    worst_mean = std::max(worst_mean, std::abs(vx - affine_mean) / scale);
    worst_centre = std::max(worst_centre, std::abs(vx - affine_centre) / scale);
    EXPECT_NEAR(vx, affine_mean, 0.02 * scale) << "layer " << l;
    EXPECT_NEAR(vx, affine_centre, 0.02 * scale) << "layer " << l;
  }
  std::printf("max profile deviation / (rate L): vs layer mean %.4f, vs layer centre %.4f\n", worst_mean, worst_centre);
}

INSTANTIATE_TEST_SUITE_P(Driving, SteadyShear, ::testing::Values("boundary", "sllod"),
                         [](const ::testing::TestParamInfo<const char*>& pinfo) { return std::string(pinfo.param); });

}  // namespace
}  // namespace jamflow
