// HookeDashpot: the contact force law as a tiny evaluator (one pair, or W pairs at once; no loops).
//   overlap    h = R_i + R_j − |r_ij|          (contact only for h > 0)
//   normal     n = r_ij / |r_ij|,  r_ij = r_i − r_j
//   normal relative velocity  v_n = n · (ṙ_i − ṙ_j)
//   force on i F_ij = [k h − ζ v_n] n           (literal law; may be slightly attractive while opening)
//   clipped:   F_ij = max(k h − ζ v_n, 0) n     (contact.clip_attractive = true)
//   elastic part k h = dU/dh of the elastic energy U = k h² / 2; dashpot part f − k h
//   dissipation rate of the contact  −(f − k h) v_n  (ζ v_n², or less where clipping cut the force)
// The factor returned is f = F_ij · n (magnitude along n); F_ij = f n.
// Every method is a template over the value type X: double (the reference path, the two-body tests) or
// simd::Lane<S> (the force kernel's W pairs at once, simd.hpp), so the law is one text for both and the
// kernel, the reference and the measures cannot disagree about it.
#pragma once

#include "jamflow/simd.hpp"

namespace jamflow {

struct HookeDashpot {
  double k = 1.0;
  double zeta = 2.0;
  bool clip_attractive = false;

  // f = k h − ζ v_n (or clipped at 0); h > 0 is the caller's precondition.
  template <class X>
  X normalForce(X h, X vn) const {
    const X f = elasticForce(h) - zeta * vn;
    return clip_attractive ? simd::max(f, 0.0) : f;
  }
  template <class X>
  X elasticForce(X h) const {
    return k * h;
  }
  // The dashpot part of a force f = normalForce(h, v_n): what is not elastic, after any clipping.
  template <class X>
  X dashpotPart(X f, X h) const {
    return f - elasticForce(h);
  }
  template <class X>
  X elasticEnergy(X h) const {
    return 0.5 * (k * (h * h));
  }
};

}  // namespace jamflow
