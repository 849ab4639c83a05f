// HookeDashpot: the contact force law as a tiny evaluator (one pair, no loops).
//   overlap    h = R_i + R_j − |r_ij|          (contact only for h > 0)
//   normal     n = r_ij / |r_ij|,  r_ij = r_i − r_j
//   normal relative velocity  v_n = n · (ṙ_i − ṙ_j)
//   force on i F_ij = [k h − ζ v_n] n           (literal law; may be slightly attractive while opening)
//   clipped:   F_ij = max(k h − ζ v_n, 0) n     (contact.clip_attractive = true)
//   elastic energy U = k h² / 2, so k h = −dU/d|r_ij|·(−1) = dU/dh
//   dissipation rate of the contact  ζ v_n²  (literal) or (ζ v_n)·v_n restricted to the unclipped part
// The factor returned is f = F_ij · n (magnitude along n); F_ij = f n.
#pragma once

#include <algorithm>

namespace jamflow {

struct HookeDashpot {
  double k = 1.0;
  double zeta = 2.0;
  bool clip_attractive = false;

  // f = k h − ζ v_n (or clipped); h > 0 is the caller's precondition.
  double normalForce(double h, double vn) const {
    const double f = k * h - zeta * vn;
    return clip_attractive ? std::max(f, 0.0) : f;
  }
  double elasticEnergy(double h) const { return 0.5 * k * h * h; }
  // Dashpot part of f (the part that is not k h), after any clipping.
  double dashpotForce(double h, double vn) const { return normalForce(h, vn) - k * h; }
};

}  // namespace jamflow
