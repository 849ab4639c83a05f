// Contact force laws as tiny evaluators (one pair, or W pairs at once; no loops).
//   overlap    h = R_i + R_j − |r_ij|          (contact only for h > 0)
//   normal     n = r_ij / |r_ij|,  r_ij = r_i − r_j
//   normal relative velocity  v_n = n · (ṙ_i − ṙ_j);  effective radius R_eff = R_i R_j / (R_i + R_j)
// HookeDashpot (contact.law = "hooke", the paper's law, LAMMPS gran/hooke):
//   F_ij = [k h − ζ v_n] n,                      elastic energy U = k h² / 2
// HertzDashpot (contact.law = "hertz", LAMMPS gran/hertz/history without tangential force; Silbert et al.,
//   PRE 64, 051302 (2001), eqs. 1–3: the Hookean force times √(h R_eff)):
//   F_ij = √(h R_eff) [k h − ζ v_n] n,           elastic energy U = (2/5) k √R_eff h^{5/2}
//   i.e. F = k' h^{3/2} − γ' h^{1/2} v_n with k' = k √R_eff, γ' = ζ √R_eff (viscoelastic damping ∝ √h, whose
//   restitution does not depend on the impact speed).
// Both: the literal law may be slightly attractive while a contact opens; clipped (contact.clip_attractive):
//   F = max(f, 0) n. The factor returned is f = F_ij · n; elastic part = dU/dh; dashpot part f − elastic part;
//   dissipation rate of the contact −(dashpot part) v_n.
// Every method is a template over the value type X: double (the reference path, the two-body tests) or
// simd::Lane<S> (the force kernel's W pairs at once, simd.hpp), so a law is one text for both and the kernel,
// the reference and the measures cannot disagree about it. ContactLaw is the configured law (kind and
// constants); visit() hands the code that loops over pairs the evaluator type itself, once per call.
#pragma once

#include <stdexcept>
#include <string>

#include "jamflow/simd.hpp"

namespace jamflow {

struct HookeDashpot {
  double k = 1.0;
  double zeta = 2.0;
  bool clip_attractive = false;
  static constexpr bool kNeedsEffectiveRadius = false;

  // f = k h − ζ v_n (or clipped at 0); h > 0 is the caller's precondition. r_eff is not used.
  template <class X>
  X normalForce(X h, X vn, X r_eff = X{}) const {
    const X f = elasticForce(h, r_eff) - zeta * vn;
    return clip_attractive ? simd::max(f, 0.0) : f;
  }
  template <class X>
  X elasticForce(X h, X /*r_eff*/ = X{}) const {
    return k * h;
  }
  // The dashpot part of a force f = normalForce(h, v_n): what is not elastic, after any clipping.
  template <class X>
  X dashpotPart(X f, X h, X r_eff = X{}) const {
    return f - elasticForce(h, r_eff);
  }
  template <class X>
  X elasticEnergy(X h, X /*r_eff*/ = X{}) const {
    return 0.5 * (k * (h * h));
  }
};

struct HertzDashpot {
  double k = 1.0;
  double zeta = 2.0;
  bool clip_attractive = false;
  static constexpr bool kNeedsEffectiveRadius = true;

  template <class X>
  X normalForce(X h, X vn, X r_eff) const {
    const X f = simd::sqrt(h * r_eff) * (k * h - zeta * vn);
    return clip_attractive ? simd::max(f, 0.0) : f;
  }
  template <class X>
  X elasticForce(X h, X r_eff) const {
    return simd::sqrt(h * r_eff) * (k * h);
  }
  template <class X>
  X dashpotPart(X f, X h, X r_eff) const {
    return f - elasticForce(h, r_eff);
  }
  template <class X>
  X elasticEnergy(X h, X r_eff) const {
    return 0.4 * (simd::sqrt(h * r_eff) * (k * (h * h)));
  }
};

struct ContactLaw {
  enum class Kind { Hooke, Hertz };
  Kind kind = Kind::Hooke;
  double k = 1.0;
  double zeta = 2.0;
  bool clip_attractive = false;

  ContactLaw() = default;
  ContactLaw(Kind law_kind, double k_, double zeta_, bool clip) : kind(law_kind), k(k_), zeta(zeta_), clip_attractive(clip) {}
  ContactLaw(const HookeDashpot& h) : k(h.k), zeta(h.zeta), clip_attractive(h.clip_attractive) {}  // NOLINT
  ContactLaw(const HertzDashpot& h) : kind(Kind::Hertz), k(h.k), zeta(h.zeta), clip_attractive(h.clip_attractive) {}  // NOLINT
  // "hooke" / "hertz" (config key contact.law).
  static Kind kindNamed(const std::string& name) {
    if (name == "hooke") return Kind::Hooke;
    if (name == "hertz") return Kind::Hertz;
    throw std::invalid_argument("unknown contact law '" + name + "'");
  }
  template <class F>
  decltype(auto) visit(F&& f) const {
    if (kind == Kind::Hertz) return f(HertzDashpot{k, zeta, clip_attractive});
    return f(HookeDashpot{k, zeta, clip_attractive});
  }
};

}  // namespace jamflow
