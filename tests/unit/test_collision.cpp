// Two-body head-on collision through System::step against the exact solution of the contact ODE.
// Two spheres (d = 1, M = 1) approach along x with relative speed u0 in a large box, γ̇ = 0. With
// r = r_1 − r_2 = −(1 − h) e_x the law gives F_1 = −(k h + ζ h') e_x, so the overlap obeys
//   μ h'' + ζ h' + k h = 0,  μ = M/2,  h(0) = 0, h'(0) = u0,
// as long as h > 0 (the literal law: the force k h + ζ h' turns attractive while the contact opens, and the
// contact ends only when h returns to 0). Roots λ = (−ζ ± √(ζ² − 4μk)) / (2μ):
//   ζ = 2 (overdamped, the model): λ = −2 ± √2, h(t) = u0 (e^{λ+ t} − e^{λ− t}) / (2√2) > 0 for all t > 0:
//       h never returns to 0, so the pair never separates; the relative velocity decays to 0 (restitution 0),
//       and from t* = ln((k + ζλ−)/(k + ζλ+))/(λ+ − λ−) ≈ 1.25 on the force k h + ζ h' is attractive.
//   ζ = 0.5 (underdamped): h(t) = (u0/ω) e^{−βt} sin ωt, β = ζ/(2μ), ω = √(k/μ − β²); the contact ends at
//       t_c = π/ω with exit relative velocity −u0 e^{−β π/ω} (restitution e^{−βπ/ω}).
// Integrator accuracy: the dashpot force jumps from 0 to ζ u0 when the contact opens (and from −ζ h'(t_c) to 0 when
// it ends), so velocity Verlet is only FIRST order in dt across a contact event. Here the first step's opening
// half kick uses a(0) = 0 instead of a(0+) = −(ζ/μ) u0, so after one step h' is too large by δv = (ζ/(2μ)) u0 dt
// = 2 u0 dt; that perturbation then relaxes like the exact solution itself, δh(t) = δv · h(t)/u0, so
// max |h − h_exact| = 2 dt · h_max = 0.4066 u0 dt. Started inside the contact (smooth force) the scheme is second
// order. Both are asserted below (first-order constant to 5%, second-order ratio 4 to 10%).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "jamflow/config.hpp"
#include "jamflow/system.hpp"

namespace jamflow {
namespace {

constexpr double kL = 10.0;

struct Exact {
  double k, zeta, mu, u0, h0;
  // h(t) for h(0) = h0, h'(0) = u0 (valid while h > 0), and h'(t).
  double h(double t) const { return value(t, false); }
  double hdot(double t) const { return value(t, true); }
  double value(double t, bool deriv) const {
    const double disc = zeta * zeta - 4 * mu * k;
    if (disc > 0) {
      const double s = std::sqrt(disc) / (2 * mu);
      const double lp = -zeta / (2 * mu) + s, lm = -zeta / (2 * mu) - s;
      // h = A e^{lp t} + B e^{lm t}: A + B = h0, lp A + lm B = u0.
      const double A = (u0 - lm * h0) / (lp - lm), B = h0 - A;
      return deriv ? A * lp * std::exp(lp * t) + B * lm * std::exp(lm * t) : A * std::exp(lp * t) + B * std::exp(lm * t);
    }
    const double beta = zeta / (2 * mu), w = std::sqrt(k / mu - beta * beta);
    // h = e^{−βt}(h0 cos wt + C sin wt), C = (u0 + β h0)/w.
    const double C = (u0 + beta * h0) / w;
    const double e = std::exp(-beta * t), c = std::cos(w * t), s = std::sin(w * t);
    if (!deriv) return e * (h0 * c + C * s);
    return e * (-beta * (h0 * c + C * s) + (-h0 * w * s + C * w * c));
  }
};

struct Trajectory {
  std::vector<double> t, h, hdot, f;  // f: force on the left sphere along −x (repulsive > 0)
};

// Left sphere id 0 at x = 5 − (1 − h0)/2, right id 1 at 5 + (1 − h0)/2, velocities ±u0/2.
Trajectory simulate(double zeta, double dt, double u0, double h0, double t_end, const char* law = "hooke") {
  Config cfg;
  cfg.n = 2;
  cfg.phi = 2 * M_PI / 6 / (kL * kL * kL);
  cfg.rate = 0.0;
  cfg.contact_law = law;
  cfg.zeta = zeta;
  cfg.dt = dt;
  System sys(cfg);
  EXPECT_NEAR(sys.box().length(), kL, 1e-12);
  Particles& p = sys.particles();
  const double half_gap = 0.5 * (1.0 - h0);
  p.x = {5.0 - half_gap, 5.0 + half_gap};
  p.y = {5.0, 5.0};
  p.z = {5.0, 5.0};
  p.vx = {0.5 * u0, -0.5 * u0};
  p.vy = {0.0, 0.0};
  p.vz = {0.0, 0.0};
  sys.evaluateForces(false);
  Trajectory tr;
  auto record = [&] {
    const std::size_t a = p.id[0] == 0 ? 0 : 1, b = 1 - a;
    tr.t.push_back(sys.time());
    tr.h.push_back(1.0 - (p.x[b] - p.x[a]));
    tr.hdot.push_back(p.vx[a] - p.vx[b]);
    tr.f.push_back(-p.fx[a]);
    EXPECT_EQ(p.fx[a], -p.fx[b]);
    EXPECT_EQ(p.fy[a], 0.0);
    EXPECT_EQ(p.vy[a], 0.0);
  };
  record();
  const auto steps = static_cast<long>(std::llround(t_end / dt));
  for (long s = 0; s < steps; ++s) {
    sys.step(false);
    record();
  }
  return tr;
}

// First recorded step with h <= 0 after the start (0: the contact never ended).
std::size_t contactEnd(const Trajectory& tr) {
  for (std::size_t k = 1; k < tr.h.size(); ++k)
    if (tr.h[k] <= 0) return k;
  return 0;
}

double maxError(const Trajectory& tr, const Exact& ex, double t_max) {
  double e = 0;
  for (std::size_t k = 0; k < tr.t.size() && tr.t[k] <= t_max; ++k) e = std::max(e, std::abs(tr.h[k] - ex.h(tr.t[k])));
  return e;
}

const double kU0 = 0.1;

TEST(TwoBodyCollision, OverdampedContactFollowsExactSolution) {
  const Exact ex{1.0, 2.0, 0.5, kU0, 0.0};
  // Exact maximum overlap: h' = 0 at t_m = ln(λ−/λ+)/(λ+ − λ−).
  const double lp = -2 + std::sqrt(2.0), lm = -2 - std::sqrt(2.0);
  const double t_m = std::log(lm / lp) / (lp - lm);
  const double h_max = ex.h(t_m);
  EXPECT_NEAR(ex.hdot(t_m), 0.0, 1e-15);
  EXPECT_NEAR(h_max, kU0 * (std::exp(lp * t_m) - std::exp(lm * t_m)) / (2 * std::sqrt(2.0)), 1e-15);

  const double T = 12.0;
  const Trajectory fine = simulate(2.0, 1e-3, kU0, 0.0, T);
  const Trajectory half = simulate(2.0, 2e-3, kU0, 0.0, T);
  const Trajectory coarse = simulate(2.0, 0.02, kU0, 0.0, T);
  const double e_fine = maxError(fine, ex, T), e_half = maxError(half, ex, T), e_coarse = maxError(coarse, ex, T);
  std::printf("overdamped: h_max = %.6g; max |h − h_exact|: dt=1e-3 %.3e, 2e-3 %.3e, 0.02 %.3e\n", h_max, e_fine,
              e_half, e_coarse);
  // First order across the contact onset (see the header): max error = 2 dt h_max.
  EXPECT_NEAR(e_fine, 2 * 1e-3 * h_max, 0.05 * 2 * 1e-3 * h_max);
  EXPECT_NEAR(e_half, 2 * 2e-3 * h_max, 0.05 * 2 * 2e-3 * h_max);
  EXPECT_NEAR(e_coarse, 2 * 0.02 * h_max, 0.05 * 2 * 0.02 * h_max) << "default dt: first-order error 2 dt h_max";

  // Relative velocity at the end vs exact, and the never-ending contact: h stays > 0, h' → 0−, attractive force.
  // The velocity perturbation δv = 2 u0 dt relaxes like h, so h' is off by ≈ 2 dt relative: allow 3 dt.
  for (const Trajectory* tr : {&fine, &coarse}) {
    const double hd_exact = ex.hdot(T);
    const double dt = tr == &fine ? 1e-3 : 0.02;
    EXPECT_LT(hd_exact, 0.0);
    EXPECT_NEAR(tr->hdot.back(), hd_exact, 3 * dt * std::abs(hd_exact));
    for (std::size_t k = 1; k < tr->h.size(); ++k) ASSERT_GT(tr->h[k], 0.0) << "overdamped: the contact never ends";
  }
  // Attractive phase: exact force k h + ζ h' < 0 after t*; simulated force changes sign at the same time.
  const double t_star = std::log((1 + 2 * lm) / (1 + 2 * lp)) / (lp - lm);
  EXPECT_NEAR(ex.h(t_star) + 2 * ex.hdot(t_star), 0.0, 1e-15);
  double t_sign = -1;
  for (std::size_t k = 1; k < fine.f.size(); ++k)
    if (fine.f[k - 1] > 0 && fine.f[k] <= 0) {
      t_sign = fine.t[k];
      break;
    }
  EXPECT_NEAR(t_sign, t_star, 0.02) << "force turns attractive at t* = " << t_star;
  EXPECT_LT(fine.f.back(), 0.0);
}

TEST(TwoBodyCollision, SecondOrderWhenStartedInsideTheContact) {
  // Smooth force for all t > 0: h(0) = 0.02, h'(0) = u0 (h stays positive).
  const Exact ex{1.0, 2.0, 0.5, kU0, 0.02};
  const double T = 8.0;
  const double e1 = maxError(simulate(2.0, 0.01, kU0, 0.02, T), ex, T);
  const double e2 = maxError(simulate(2.0, 0.005, kU0, 0.02, T), ex, T);
  const double e_def = maxError(simulate(2.0, 0.02, kU0, 0.02, T), ex, T);
  std::printf("in-contact start: max |h − h_exact|: dt=0.02 %.3e, 0.01 %.3e, 0.005 %.3e\n", e_def, e1, e2);
  EXPECT_NEAR(e1 / e2, 4.0, 0.4);
  EXPECT_NEAR(e_def / e1, 4.0, 0.4);
}

TEST(TwoBodyCollision, UnderdampedContactEndsWithExactExitVelocity) {
  const double zeta = 0.5;
  const Exact ex{1.0, zeta, 0.5, kU0, 0.0};
  const double beta = zeta / (2 * 0.5), w = std::sqrt(1.0 / 0.5 - beta * beta);
  const double t_c = M_PI / w;
  const double v_exit = -kU0 * std::exp(-beta * t_c);
  EXPECT_NEAR(ex.h(t_c), 0.0, 1e-15);
  EXPECT_NEAR(ex.hdot(t_c), v_exit, 1e-15);
  for (double dt : {1e-3, 0.02}) {
    const Trajectory tr = simulate(zeta, dt, kU0, 0.0, t_c + 2.0);
    const std::size_t end = contactEnd(tr);
    ASSERT_GT(end, 0u) << "contact must end";
    const double t_end = tr.t[end];
    double err = 0;
    for (std::size_t k = 0; k < end; ++k) err = std::max(err, std::abs(tr.h[k] - ex.h(tr.t[k])));
    std::printf("underdamped dt=%g: t_c %.5f (exact %.5f), exit %.6e (exact %.6e), max err h %.2e\n", dt, t_end, t_c,
                tr.hdot.back(), v_exit, err);
    // Contact ends at the first step after t_c (within the O(dt) shift of the discrete trajectory); afterwards free
    // flight with the exit velocity, first-order accurate (measured 0.8 dt and 0.7 dt relative).
    EXPECT_NEAR(t_end, t_c, 2 * dt);
    EXPECT_GE(t_end, t_c - 0.5 * dt);
    EXPECT_NEAR(tr.hdot.back(), v_exit, std::abs(v_exit) * 1.2 * dt);
    EXPECT_EQ(tr.f.back(), 0.0);
    EXPECT_EQ(tr.hdot.back(), tr.hdot[tr.hdot.size() - 2]);
    // The literal law is attractive before the end: the last in-contact force is negative.
    EXPECT_LT(tr.f[end - 1], 0.0);
  }
}


// Hertz with viscoelastic damping, F = √(h R_eff) (k h − ζ v_n), R_eff = 1/4 for d = 1: the overlap obeys
//   μ h'' = −√(h/4) (k h + ζ h'),  h(0) = 0, h'(0) = u0,
// no closed form; the reference integrates it by classical RK4 at dt = 1e-5 up to the first return to h = 0
// (crossing interpolated linearly). Unlike Hooke's, this law's restitution depends on the impact speed
// (viscoelastic spheres, Brilliantov et al., PRE 53, 5382 (1996): e → 1 as u0 → 0), and the contact time grows
// as the speed falls (u0^{−1/5} for the elastic part). Measured: u0 = 0.1: t_c 5.3197, e 0.701996; u0 = 0.02:
// t_c 7.2469, e 0.772572; jamflow within 1e-6 (dt = 1e-3) and 1e-4 (dt = 0.02) of e.
struct HertzReference {
  double t_c, exit_velocity;
};
HertzReference hertzReference(double k, double zeta, double u0) {
  const double mu = 0.5, R = 0.25;
  auto acc = [&](double h, double v) { return h > 0 ? -std::sqrt(h * R) * (k * h + zeta * v) / mu : 0.0; };
  double h = 0, v = u0, t = 0;
  const double dt = 1e-5;
  for (;;) {
    const double k1h = v, k1v = acc(h, v);
    const double k2h = v + 0.5 * dt * k1v, k2v = acc(h + 0.5 * dt * k1h, v + 0.5 * dt * k1v);
    const double k3h = v + 0.5 * dt * k2v, k3v = acc(h + 0.5 * dt * k2h, v + 0.5 * dt * k2v);
    const double k4h = v + dt * k3v, k4v = acc(h + dt * k3h, v + dt * k3v);
    const double hn = h + dt / 6 * (k1h + 2 * k2h + 2 * k3h + k4h), vn = v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
    if (t > 0 && hn <= 0) {
      const double frac = h / (h - hn);
      return {t + frac * dt, v + frac * (vn - v)};
    }
    h = hn;
    v = vn;
    t += dt;
  }
}

TEST(TwoBodyCollision, HertzContactTimeAndRestitution) {
  const double zeta = 0.5;
  double e_faster = 0;
  for (double u0 : {0.1, 0.02}) {
    const HertzReference ref = hertzReference(1.0, zeta, u0);
    const double e_ref = -ref.exit_velocity / u0;
    if (u0 == 0.02) {
      EXPECT_GT(e_ref, e_faster + 0.05) << "slower impacts lose less (viscoelastic restitution)";
    }
    e_faster = e_ref;
    for (double dt : {1e-3, 0.02}) {
      const Trajectory tr = simulate(zeta, dt, u0, 0.0, ref.t_c + 2.0, "hertz");
      const std::size_t end = contactEnd(tr);
      ASSERT_GT(end, 0u) << "contact must end";
      const double e = -tr.hdot.back() / u0;
      std::printf("hertz u0=%g dt=%g: t_c %.5f (reference %.5f), restitution %.6f (reference %.6f)\n", u0, dt,
                  tr.t[end], ref.t_c, e, e_ref);
      EXPECT_NEAR(tr.t[end], ref.t_c, 2 * dt);
      EXPECT_GE(tr.t[end], ref.t_c - 0.5 * dt);
      EXPECT_NEAR(e, e_ref, 0.01 * dt);
      EXPECT_EQ(tr.f.back(), 0.0);
    }
  }
}

// A deep contact under shear (h ≈ 0.29, closing and rotating with the flow, never opening over t = 2): the force is
// smooth, so both drivings must be second order. Errors of the final positions and fluctuation velocities against
// a dt = 1e-4 boundary-driven reference; halving dt must divide them by 4 (±10%). Both drivings converge to the same
// trajectory (difference of the two dt = 1e-4 runs < 1e-6).
std::vector<double> shearedPair(const char* driving, double dt, double rate) {
  Config cfg;
  cfg.n = 2;
  cfg.phi = 2 * M_PI / 6 / (kL * kL * kL);
  cfg.rate = rate;
  cfg.dt = dt;
  cfg.driving = driving;
  System sys(cfg);
  Particles& p = sys.particles();
  p.x = {5.0, 5.5};
  p.y = {5.0, 5.5};
  p.z = {5.0, 5.0};
  const double fl[2][3] = {{0.05, 0.1, 0.0}, {-0.05, -0.1, 0.02}};
  for (int i = 0; i < 2; ++i) {
    p.vx[i] = fl[i][0] + (sys.peculiarVelocities() ? 0.0 : sys.box().streamingVelocityX(p.y[i]));
    p.vy[i] = fl[i][1];
    p.vz[i] = fl[i][2];
  }
  sys.evaluateForces(false);
  const long steps = std::lround(2.0 / dt);
  for (long s = 0; s < steps; ++s) sys.step(false);
  std::vector<double> out(12);
  for (std::size_t k = 0; k < 2; ++k) {
    const auto id = static_cast<std::size_t>(p.id[k]);
    EXPECT_EQ(p.iy[k], 0);
    const double v[6] = {p.x[k] + p.ix[k] * kL, p.y[k], p.z[k], sys.fluctuationVx(k), p.vy[k], p.vz[k]};
    for (int a = 0; a < 6; ++a) out[6 * id + static_cast<std::size_t>(a)] = v[a];
  }
  return out;
}

double maxDiff(const std::vector<double>& a, const std::vector<double>& b) {
  double e = 0;
  for (std::size_t i = 0; i < a.size(); ++i) e = std::max(e, std::abs(a[i] - b[i]));
  return e;
}

class ShearedContactOrder : public ::testing::TestWithParam<const char*> {};

TEST_P(ShearedContactOrder, SecondOrderInSmoothContact) {
  const double rate = 1.0;
  const std::vector<double> ref = shearedPair("boundary", 1e-4, rate);
  EXPECT_LT(maxDiff(ref, shearedPair("sllod", 1e-4, rate)), 1e-6) << "boundary and sllod must converge together";
  double e[3];
  int k = 0;
  for (double dt : {0.02, 0.01, 0.005}) e[k++] = maxDiff(shearedPair(GetParam(), dt, rate), ref);
  std::printf("%s: max error %.3e %.3e %.3e, ratios %.2f %.2f\n", GetParam(), e[0], e[1], e[2], e[0] / e[1],
              e[1] / e[2]);
  EXPECT_LT(e[0], 5e-5);
  EXPECT_NEAR(e[0] / e[1], 4.0, 0.4) << GetParam() << " must be second order";
  EXPECT_NEAR(e[1] / e[2], 4.0, 0.4) << GetParam() << " must be second order";
}

INSTANTIATE_TEST_SUITE_P(Driving, ShearedContactOrder, ::testing::Values("boundary", "sllod"),
                         [](const ::testing::TestParamInfo<const char*>& pinfo) { return std::string(pinfo.param); });

}  // namespace
}  // namespace jamflow
