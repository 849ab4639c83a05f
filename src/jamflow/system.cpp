// System: initial state, FIRE relaxation, and the velocity-Verlet step (equations in system.hpp).
#include "jamflow/system.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "jamflow/errors.hpp"

namespace jamflow {

namespace {
// Uniform double in [0,1) from 53 random bits: the same on every platform (unlike std distributions).
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
}  // namespace

System::System(const Config& cfg)
    : cfg_(cfg),
      box_(cfg.boxLength(), cfg.rate),
      list_(cfg.largeDiameter(), cfg.skin),
      law_{cfg.k, cfg.zeta, cfg.clip_attractive},
      dt_(cfg.dt) {
  sllod_ = cfg.driving == "sllod";
  p_.mass = cfg.mass;
  p_.resize(static_cast<std::size_t>(cfg.n));
  for (std::size_t i = 0; i < p_.size(); ++i)
    p_.radius[i] = 0.5 * ((cfg.dispersity == "bi" && (i % 2 == 1)) ? 1.4 : 1.0);
  packed_.resize(p_.size());
}

void System::initialiseRandom(std::uint64_t seed, bool quiet) {
  std::mt19937_64 rng(seed);
  const double L = box_.length();
  for (std::size_t i = 0; i < p_.size(); ++i) {
    p_.x[i] = uniform01(rng) * L;
    p_.y[i] = uniform01(rng) * L;
    p_.z[i] = uniform01(rng) * L;
  }
  relaxOverlaps(quiet);
  setUniformShearVelocities();
  for (auto* a : {&p_.dx_na, &p_.dy_na, &p_.dz_na}) std::fill(a->begin(), a->end(), 0.0);
  evaluateForces(false);
}

void System::setUniformShearVelocities() {
  for (std::size_t i = 0; i < p_.size(); ++i) {
    p_.vx[i] = sllod_ ? 0.0 : box_.streamingVelocityX(p_.y[i]);
    p_.vy[i] = 0.0;
    p_.vz[i] = 0.0;
  }
}

void System::applyConfig(const Config& cfg) {
  std::vector<double> fluct(p_.size());
  for (std::size_t i = 0; i < p_.size(); ++i) fluct[i] = fluctuationVx(i);
  const double strain = box_.strain();
  box_ = LeesEdwardsBox(box_.length(), cfg.rate);
  box_.setStrain(strain);
  sllod_ = cfg.driving == "sllod";
  for (std::size_t i = 0; i < p_.size(); ++i) p_.vx[i] = fluct[i] + (sllod_ ? 0.0 : box_.streamingVelocityX(p_.y[i]));
  law_ = HookeDashpot{cfg.k, cfg.zeta, cfg.clip_attractive};
  dt_ = cfg.dt;
  if (cfg.skin != cfg_.skin) {
    list_ = NeighborList(cfg.largeDiameter(), cfg.skin);
    rebuildList();
  }
  cfg_ = cfg;
}

// FIRE (Bitzek et al., PRL 97, 170201, 2006) on the elastic energy only, at zero strain, until the largest
// force is below 1e-4 k d or 1000 iterations. At φ near jamming some residual overlap may remain.
void System::relaxOverlaps(bool quiet) {
  const HookeDashpot saved = law_;
  law_.zeta = 0.0;
  const double rate = box_.shearRate();
  box_ = LeesEdwardsBox(box_.length(), 0.0);
  const std::size_t n = p_.size();
  for (auto* a : {&p_.vx, &p_.vy, &p_.vz}) std::fill(a->begin(), a->end(), 0.0);
  rebuildList();
  evaluateForces(false);
  double dt = 0.05;
  const double dt_max = 0.2;
  double alpha = 0.1;
  int since_negative = 0;
  int iter = 0;
  double fmax = 0.0;
  for (; iter < 1000; ++iter) {
    double power = 0, vnorm2 = 0, fnorm2 = 0;
    fmax = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      power += p_.fx[i] * p_.vx[i] + p_.fy[i] * p_.vy[i] + p_.fz[i] * p_.vz[i];
      vnorm2 += p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i];
      const double f2 = p_.fx[i] * p_.fx[i] + p_.fy[i] * p_.fy[i] + p_.fz[i] * p_.fz[i];
      fnorm2 += f2;
      fmax = std::max(fmax, f2);
    }
    fmax = std::sqrt(fmax);
    if (fmax < 1e-4 * law_.k) break;
    const double mix = fnorm2 > 0 ? alpha * std::sqrt(vnorm2 / fnorm2) : 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      p_.vx[i] = (1 - alpha) * p_.vx[i] + mix * p_.fx[i];
      p_.vy[i] = (1 - alpha) * p_.vy[i] + mix * p_.fy[i];
      p_.vz[i] = (1 - alpha) * p_.vz[i] + mix * p_.fz[i];
    }
    if (power > 0) {
      if (++since_negative > 5) {
        dt = std::min(dt * 1.1, dt_max);
        alpha *= 0.99;
      }
    } else {
      since_negative = 0;
      dt *= 0.5;
      alpha = 0.1;
      for (auto* a : {&p_.vx, &p_.vy, &p_.vz}) std::fill(a->begin(), a->end(), 0.0);
    }
    // Semi-implicit Euler step of the fictitious dynamics.
    double max_disp2 = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      p_.vx[i] += dt * p_.fx[i] / p_.mass;
      p_.vy[i] += dt * p_.fy[i] / p_.mass;
      p_.vz[i] += dt * p_.fz[i] / p_.mass;
      const double ddx = dt * p_.vx[i], ddy = dt * p_.vy[i], ddz = dt * p_.vz[i];
      p_.x[i] += ddx;
      p_.y[i] += ddy;
      p_.z[i] += ddz;
      p_.dx_nl[i] += ddx;
      p_.dy_nl[i] += ddy;
      p_.dz_nl[i] += ddz;
      max_disp2 = std::max(max_disp2, p_.dx_nl[i] * p_.dx_nl[i] + p_.dy_nl[i] * p_.dy_nl[i] + p_.dz_nl[i] * p_.dz_nl[i]);
      box_.wrap(p_.x[i], p_.y[i], p_.z[i], p_.vx[i], p_.ix[i], p_.iy[i], p_.iz[i]);
    }
    if (list_.needsRebuild(max_disp2, box_)) rebuildList();
    evaluateForces(false);
  }
  if (!quiet) std::fprintf(stderr, "jamflow: relaxed overlaps with FIRE: %d iterations, max force %.3g\n", iter, fmax);
  law_ = saved;
  box_ = LeesEdwardsBox(box_.length(), rate);
  for (auto* a : {&p_.ix, &p_.iy, &p_.iz}) std::fill(a->begin(), a->end(), 0);
  rebuildList();
}

void System::rebuildList() {
  list_.build(p_, box_);
  for (auto* a : {&p_.dx_nl, &p_.dy_nl, &p_.dz_nl}) std::fill(a->begin(), a->end(), 0.0);
}

ContactMeasures System::evaluateForces(bool measure) {
  if (list_.builds() == 0) rebuildList();
  packState(0.0);
  return computeForcesPacked(packed_, p_, list_, box_, law_, measure, 0.0);
}

void System::packState(double half_dt) {
  const std::size_t n = p_.size();
  const double kick = half_dt / p_.mass;
  KernelParticle* __restrict out = packed_.data();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    // Lab-frame predicted velocity; for SLLOD the peculiar velocity plus the streaming profile.
    const double vy = p_.vy[i] + kick * p_.fy[i];
    const double vx = sllod_ ? p_.vx[i] + half_dt * (p_.fx[i] / p_.mass + box_.sllodAccelerationX(p_.vy[i])) +
                                   box_.streamingVelocityX(p_.y[i])
                             : p_.vx[i] + kick * p_.fx[i];
    out[i] = {p_.x[i], p_.y[i], p_.z[i], p_.radius[i], vx, vy, p_.vz[i] + kick * p_.fz[i], 0.0};
  }
}

template <bool Sllod>
double System::drift(double dt) {
  const std::size_t n = p_.size();
  const double half = 0.5 * dt;
  const double inv_m = 1.0 / p_.mass;
  double max_disp2 = 0.0;
  double* __restrict x = p_.x.data();
  double* __restrict y = p_.y.data();
  double* __restrict z = p_.z.data();
  double* __restrict vx = p_.vx.data();
  double* __restrict vy = p_.vy.data();
  double* __restrict vz = p_.vz.data();
  const double* __restrict fx = p_.fx.data();
  const double* __restrict fy = p_.fy.data();
  const double* __restrict fz = p_.fz.data();
  const double* __restrict rad = p_.radius.data();
  double* __restrict nax = p_.dx_na.data();
  double* __restrict nay = p_.dy_na.data();
  double* __restrict naz = p_.dz_na.data();
  double* __restrict nlx = p_.dx_nl.data();
  double* __restrict nly = p_.dy_nl.data();
  double* __restrict nlz = p_.dz_nl.data();
  std::int32_t* __restrict imx = p_.ix.data();
  std::int32_t* __restrict imy = p_.iy.data();
  std::int32_t* __restrict imz = p_.iz.data();
  KernelParticle* __restrict out = packed_.data();
  const LeesEdwardsBox& box = box_;
#pragma omp parallel for schedule(static) reduction(max : max_disp2)
  for (std::size_t i = 0; i < n; ++i) {
    const double ay = fy[i] * inv_m, az = fz[i] * inv_m;
    const double ax = fx[i] * inv_m + (Sllod ? box.sllodAccelerationX(vy[i]) : 0.0);
    const double hx = vx[i] + half * ax;
    const double hy = vy[i] + half * ay;
    const double hz = vz[i] + half * az;
    const double y_mid = y[i] + half * hy;
    // Nonaffine displacement over the straight drift: (lab velocity − streaming velocity at mid-step) dt.
    const double ddx = (Sllod ? hx : hx - box.streamingVelocityX(y_mid)) * dt;
    const double ddy = hy * dt;
    const double ddz = hz * dt;
    nax[i] += ddx;
    nay[i] += ddy;
    naz[i] += ddz;
    nlx[i] += ddx;
    nly[i] += ddy;
    nlz[i] += ddz;
    max_disp2 = std::max(max_disp2, nlx[i] * nlx[i] + nly[i] * nly[i] + nlz[i] * nlz[i]);
    const double lab_hx = Sllod ? hx + box.streamingVelocityX(y_mid) : hx;
    double px = x[i] + dt * lab_hx, py = y[i] + dt * hy, pz = z[i] + dt * hz;
    double wx = hx;
    if constexpr (Sllod)
      box.wrapPeculiar(px, py, pz, imx[i], imy[i], imz[i]);
    else
      box.wrap(px, py, pz, wx, imx[i], imy[i], imz[i]);
    x[i] = px;
    y[i] = py;
    z[i] = pz;
    vx[i] = wx;
    vy[i] = hy;
    vz[i] = hz;
    const double pred_x = Sllod ? wx + half * (fx[i] * inv_m + box.sllodAccelerationX(hy)) + box.streamingVelocityX(py)
                                : wx + half * ax;
    out[i] = {px, py, pz, rad[i], pred_x, hy + half * ay, hz + half * az, 0.0};
  }
  return max_disp2;
}

void System::closingSllodKick(double half_dt) {
  // The kernel's fused kick added (dt/2) F_x/M; SLLOD adds the coupling (dt/2)(−γ̇ c_y(t+dt)), and vy already
  // holds c_y(t+dt) after that kick.
  const std::size_t n = p_.size();
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) p_.vx[i] += half_dt * box_.sllodAccelerationX(p_.vy[i]);
}

ContactMeasures System::step(bool measure) {
  const double half = 0.5 * dt_;
  box_.advance(dt_);
  const double max_disp2 = sllod_ ? drift<true>(dt_) : drift<false>(dt_);
  if (list_.needsRebuild(max_disp2, box_)) {
    rebuildList();
    packState(half);
  }
  const ContactMeasures m = computeForcesPacked(packed_, p_, list_, box_, law_, measure, half);
  if (sllod_) closingSllodKick(half);
  ++step_;
  return m;
}

void System::checkHealth(double max_overlap) const {
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const double vals[] = {p_.x[i], p_.y[i], p_.z[i], p_.vx[i], p_.vy[i], p_.vz[i], p_.fx[i], p_.fy[i], p_.fz[i]};
    for (double v : vals) {
      if (!std::isfinite(v)) {
        throw NumericalError(fmt::format(
            "non-finite state at step {}: particle {} has position ({:.6g}, {:.6g}, {:.6g}), velocity ({:.6g}, "
            "{:.6g}, {:.6g}), force ({:.6g}, {:.6g}, {:.6g}); likely cause: run.dt = {} too large",
            step_, p_.id[i], p_.x[i], p_.y[i], p_.z[i], p_.vx[i], p_.vy[i], p_.vz[i], p_.fx[i], p_.fy[i], p_.fz[i],
            dt_));
      }
    }
  }
  // A healthy dense packing has overlaps of a few percent of a diameter; half a diameter means collapse.
  if (max_overlap > p_.maxRadius())
    throw NumericalError(fmt::format("overlap {:.4g} exceeds half a diameter at step {}; likely cause: run.dt = {} "
                                     "too large or shear.rate too high for contact.k",
                                     max_overlap, step_, dt_));
  // A particle that would cross a quarter of a diameter per step (in the fluctuation frame) is blowing up.
  const double v_limit = 0.25 * 2.0 * p_.maxRadius() / dt_;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const double v2 = fluctuationVx(i) * fluctuationVx(i) + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i];
    if (v2 > v_limit * v_limit)
      throw NumericalError(fmt::format("particle {} has fluctuation speed {:.4g} > {:.3g} (a quarter diameter per "
                                       "step) at step {}; likely cause: run.dt = {} too large or shear.rate too high",
                                       p_.id[i], std::sqrt(v2), v_limit, step_, dt_));
  }
}

}  // namespace jamflow
