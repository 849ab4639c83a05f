// LeesEdwardsBox: the one place in jamflow that knows about shear.
//
// Cubic periodic box [0,L)^3, flow along x, gradient along y, shear rate γ̇ ("sliding brick").
//   cumulative strain       γ(t) = γ̇ t
//   image offset            Δ(t) = γ L  (mod L, kept in [0, L))
//   streaming velocity      u_s(y) = γ̇ (y − L/2) e_x        (y in [0, L); zero-momentum frame)
//   fluctuation velocity    v = ṙ − u_s(y)
// Minimum image of a separation r_ij = r_i − r_j (and of the relative velocity ṙ_ij):
//   if dy >  L/2: dy −= L, dx −= Δ, dvx −= γ̇L
//   if dy < −L/2: dy += L, dx += Δ, dvx += γ̇L
//   then dx, dz wrapped periodically.
// Wrapping a particle that left [0,L) in y:  y ∓= L, x ∓= Δ, vx ∓= γ̇L (fluctuation velocity unchanged),
// image_y ±= 1; x and z wrap plainly.
// Everything is inline: minImage sits in the innermost force loop.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace jamflow {

class LeesEdwardsBox {
 public:
  LeesEdwardsBox() = default;
  LeesEdwardsBox(double length, double shear_rate) : L_(length), inv_L_(1.0 / length), rate_(shear_rate) {}

  double length() const { return L_; }
  double volume() const { return L_ * L_ * L_; }
  double shearRate() const { return rate_; }
  double strain() const { return strain_; }
  double offset() const { return offset_; }
  // Velocity jump between a particle and its image one box up in y.
  double velocityJump() const { return rate_ * L_; }

  // Advance the cumulative strain by γ̇ dt (once per step, before the drift: wrapping needs Δ(t+dt)).
  void advance(double dt) { setStrain(strain_ + rate_ * dt); }
  void setStrain(double strain) {
    strain_ = strain;
    double o = std::fmod(strain_ * L_, L_);
    if (o < 0) o += L_;
    offset_ = o;
  }

  double streamingVelocityX(double y) const { return rate_ * (y - 0.5 * L_); }
  // Fluctuation velocity v_x = ṙ_x − u_s(y) from a stored x velocity: boundary driving stores ṙ_x, SLLOD stores
  // the peculiar velocity itself (stored_is_peculiar).
  double fluctuationVelocityX(double stored_vx, double y, bool stored_is_peculiar) const {
    return stored_is_peculiar ? stored_vx : stored_vx - streamingVelocityX(y);
  }

  // x shift of a partner's image one box up in y (crossing = +1: at x − Δ) or down (−1: at x + Δ); 0: none.
  double imageShiftX(int crossing) const { return crossing > 0 ? -offset_ : crossing < 0 ? offset_ : 0.0; }

  // Sheared (lattice) coordinates s = x − t y, for cell lists, grids and the reciprocal lattice: in (s, y, z)
  // the Lees–Edwards images form the plain cubic lattice of period L, and a separation (ds, dy, dz) there is
  // (ds + t dy, dy, dz) in real space; the wave vectors of the box are k = (2π/L)(n1, n2 − n1 t, n3).
  //   tilt t = Δ/L in [0, 1); folded into (−½, ½] for cells (the lattice {(L,0,0), (tL,L,0), (0,0,L)} is the
  //   same for t and t − 1, and the smaller |t| keeps sheared cells compact).
  double tilt() const { return offset_ / L_; }
  double foldedTilt() const {
    const double t = tilt();
    return t > 0.5 ? t - 1.0 : t;
  }
  // s with the folded tilt, wrapped into [0, L).
  double shearedX(double x, double y) const { return wrapPeriodic(x - foldedTilt() * y); }
  // A coordinate wrapped into [0, L) (rounding at the upper edge lands on 0).
  double wrapPeriodic(double u) const {
    u -= L_ * std::floor(u / L_);
    if (u >= L_) u -= L_;
    if (u < 0.0) u = 0.0;
    return u;
  }

  // Minimum image of a separation. Returns the crossing direction (+1: j imaged from above, i.e. dy was
  // > L/2; −1: from below; 0: none) so that relative velocities can be corrected with velocityJump().
  int minImage(double& dx, double& dy, double& dz) const {
    int crossing = 0;
    if (dy > 0.5 * L_) {
      dy -= L_;
      dx -= offset_;
      crossing = 1;
    } else if (dy < -0.5 * L_) {
      dy += L_;
      dx += offset_;
      crossing = -1;
    }
    dx -= L_ * std::nearbyint(dx * inv_L_);
    dz -= L_ * std::nearbyint(dz * inv_L_);
    return crossing;
  }

  // Minimum image of separation and of the lab-frame relative velocity ṙ_i − ṙ_j.
  void minImage(double& dx, double& dy, double& dz, double& dvx) const {
    const int crossing = minImage(dx, dy, dz);
    dvx -= crossing * velocityJump();
  }

  // Branch-free minimum image on the lanes of a kernel lane type S (simd.hpp: W separations at once; the
  // scalar type gives the one-pair form): the same result as minImage above, also for dvx, with
  // c = +1 / −1 / 0 for a partner imaged from above / below / not at all.
  // `parts` (imageParts below) limits it to the corrections that can be non-zero; the skipped ones would
  // change nothing (c = 0, round(d/L) = 0), so every choice of parts that covers the need is bit-identical.
  static constexpr unsigned kImageX = 1, kImageY = 2, kImageZ = 4, kImageAll = 7;
  template <class S>
  void minImageLanes(typename S::V& dx, typename S::V& dy, typename S::V& dz, typename S::V& dvx,
                     unsigned parts = kImageAll) const {
    using V = typename S::V;
    const V l = S::set1(L_);
    const V inv_l = S::set1(inv_L_);
    if (parts & kImageY) {
      const V one = S::set1(1.0);
      const V c = S::sub(S::orZero(S::greater(dy, S::set1(0.5 * L_)), one),
                         S::orZero(S::less(dy, S::set1(-0.5 * L_)), one));
      dy = S::sub(dy, S::mul(c, l));
      dx = S::sub(dx, S::mul(c, S::set1(offset_)));
      dvx = S::sub(dvx, S::mul(c, S::set1(rate_ * L_)));
    }
    if (parts & kImageX) dx = S::sub(dx, S::mul(l, S::roundNearest(S::mul(dx, inv_l))));
    if (parts & kImageZ) dz = S::sub(dz, S::mul(l, S::roundNearest(S::mul(dz, inv_l))));
  }

  // Lane forms (simd.hpp lane type S) of the streaming velocity, the SLLOD coupling, and the test whether a
  // particle must be wrapped (any coordinate outside [0, L)); the wrap itself is the scalar one below.
  template <class S>
  typename S::V streamingVelocityXLanes(typename S::V y) const {
    return S::mul(S::set1(rate_), S::sub(y, S::set1(0.5 * L_)));
  }
  template <class S>
  typename S::V sllodAccelerationXLanes(typename S::V peculiar_vy) const {
    return S::mul(S::set1(-rate_), peculiar_vy);
  }
  template <class S>
  typename S::M outsideLanes(typename S::V x, typename S::V y, typename S::V z) const {
    const typename S::V zero = S::zero(), l = S::set1(L_);
    return S::either(S::either(S::either(S::less(x, zero), S::greaterEqual(x, l)),
                               S::either(S::less(y, zero), S::greaterEqual(y, l))),
                     S::either(S::less(z, zero), S::greaterEqual(z, l)));
  }

  // The parts of the minimum image that partners closer than `reach` of W particles can need: kImageX / kImageZ
  // when some particle is within reach of an x / z face, kImageY | kImageX near a y face (the Lees–Edwards
  // shift moves dx by the offset, which the x image then brings back), 0 when all are interior.
  template <class S>
  unsigned imageParts(typename S::V x, typename S::V y, typename S::V z, double reach) const {
    const typename S::V lo = S::set1(reach), hi = S::set1(L_ - reach);
    unsigned parts = 0;
    if (S::any(S::either(S::less(x, lo), S::greater(x, hi)))) parts |= kImageX;
    if (S::any(S::either(S::less(y, lo), S::greater(y, hi)))) parts |= kImageY | kImageX;
    if (S::any(S::either(S::less(z, lo), S::greater(z, hi)))) parts |= kImageZ;
    return parts;
  }

  // Bring a particle back into [0,L)^3, applying the Lees–Edwards shift and velocity jump to the lab-frame vx.
  void wrap(double& x, double& y, double& z, double& vx, std::int32_t& ix, std::int32_t& iy, std::int32_t& iz) const {
    wrapImpl<true>(x, y, z, vx, ix, iy, iz);
  }
  // The same for a particle whose velocity is stored as the peculiar (fluctuation) velocity (SLLOD):
  // the velocity is continuous across the boundary, so only the position is shifted.
  void wrapPeculiar(double& x, double& y, double& z, std::int32_t& ix, std::int32_t& iy, std::int32_t& iz) const {
    double unused = 0.0;
    wrapImpl<false>(x, y, z, unused, ix, iy, iz);
  }
  // SLLOD coupling for planar shear: dc_x/dt = F_x/M − γ̇ c_y.
  double sllodAccelerationX(double peculiar_vy) const { return -rate_ * peculiar_vy; }

 private:
  template <bool Jump>
  void wrapImpl(double& x, double& y, double& z, double& vx, std::int32_t& ix, std::int32_t& iy,
                std::int32_t& iz) const {
    if (y >= L_) {
      y -= L_;
      x -= offset_;
      if constexpr (Jump) vx -= velocityJump();
      ++iy;
    } else if (y < 0.0) {
      y += L_;
      x += offset_;
      if constexpr (Jump) vx += velocityJump();
      --iy;
    }
    // A pathological (blown-up) step can move more than one box: shift by whole boxes at once.
    if (y >= L_ || y < 0.0) {
      if (!std::isfinite(y)) return;
      const double s = std::floor(y * inv_L_);
      y -= s * L_;
      if (y >= L_) y -= L_;
      if (y < 0.0) y = 0.0;
      x -= s * offset_;
      if constexpr (Jump) vx -= s * velocityJump();
      iy += static_cast<std::int32_t>(std::clamp(s, -1e9, 1e9));
    }
    wrapPlain(x, ix);
    wrapPlain(z, iz);
  }

  void wrapPlain(double& c, std::int32_t& image) const {
    if ((c >= L_ || c < 0.0) && std::isfinite(c)) {
      const double shift = std::floor(c * inv_L_);
      c -= shift * L_;
      if (c >= L_) c -= L_;  // rounding at the upper edge
      if (c < 0.0) c = 0.0;
      image += static_cast<std::int32_t>(std::clamp(shift, -1e9, 1e9));
    }
  }

  double L_ = 1.0;
  double inv_L_ = 1.0;
  double rate_ = 0.0;
  double strain_ = 0.0;
  double offset_ = 0.0;
};

}  // namespace jamflow
