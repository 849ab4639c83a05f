// Ordering guard: does a sheared packing stay amorphous? Two global order parameters, cheap enough to be
// evaluated a few times per strain unit during a run (N = 80000: about 30 ms on one core).
// Bond orientational order (Steinhardt, Nelson & Ronchetti, PRB 28, 784, 1983). A bond joins i and j when their
// Lees–Edwards minimum-image distance is below q6_cutoff; each bond is counted once (l = 6 is even, so
// Y_6m(−r̂) = Y_6m(r̂): the sign of a bond does not matter).
//     Q_6m = (1/N_bonds) Σ_bonds Y_6m(r̂_ij),   Q6 = sqrt(4π/13 Σ_{m=−6..6} |Q_6m|²)
//   Q6 is rotationally invariant, so the orientation of a crystal does not matter. Perfect lattices, first
//   shell as bonds: FCC 0.57452, HCP 0.48476, BCC 0.62854 (8 nn) / 0.51069 (14 nn), SC 0.35355, icosahedron
//   0.66332. Uncorrelated bond directions give ≈ 1/sqrt(N_bonds) (amorphous FIRE packings at φ = 0.639,
//   N = 4000: 0.01–0.02); one crystallite holding a fraction f of the bonds adds about f times its lattice
//   value. The default cutoff 1.2 d lies between the first shell (1) and the second FCC/HCP shell (√2).
// Layering (layers of particles stacked along the gradient, the ordering that shear favours):
//     ρ(k) = |(1/N) Σ_i exp(i k y_i)|,  k = 2π n / L,
//   maximised over the integers n whose wavelength L/n lies in [layer_spacing_min, layer_spacing_max] (around
//   the diameter, where layers of spheres sit). y is periodic with period exactly L in the sliding-brick box (a
//   y crossing shifts x only), so these k are exact wavevectors of the periodic system. Perfect layers give 1.
//   The amorphous floor is set by the structure factor, ⟨ρ(k)²⟩ = S(k)/N, and the scan covers its first peak
//   (S ≈ 3): measured 0.02–0.06 at N = 4000 and 0.01–0.05 at N = 8000 (see the tests); a guard threshold must
//   sit well above that, or be scaled with sqrt(N).
// Neighbour search: a cell list in sheared coordinates s = x − t y (t = offset/L), in which the Lees–Edwards
// lattice is a plain cubic one; every candidate separation goes through LeesEdwardsBox::minImage, so the bonds
// are exactly those of the all-pairs loop (boxes below 3 cutoffs use that loop). Fixed chunks summed in order:
// the result does not depend on the number of OpenMP threads.
#pragma once

#include <cstddef>
#include <limits>
#include <vector>

#include "jamflow/box.hpp"

namespace jamflow::analysis {

struct OrderOptions {
  double q6_cutoff = 1.2;          // bond if the minimum-image distance is < cutoff (diameter d = 1)
  double layer_spacing_min = 0.7;  // layering scan: wavelengths L/n in [min, max]
  double layer_spacing_max = 1.2;
};

struct OrderParameters {
  double q6 = std::numeric_limits<double>::quiet_NaN();  // NaN when there is no bond
  std::size_t bonds = 0;
  // NaN without particles, or when no wavelength L/n falls in [layer_spacing_min, layer_spacing_max].
  double layering = std::numeric_limits<double>::quiet_NaN();
  double layer_spacing = std::numeric_limits<double>::quiet_NaN();  // L/n at the maximum (the largest on a tie)
};

// Positions must be wrapped into [0, L)³ (as System keeps them). Throws std::invalid_argument otherwise, for
// arrays of different lengths, a cutoff that is not > 0, or unless 0 < layer_spacing_min <= layer_spacing_max.
// With L < 2·cutoff only the minimum image of a pair can be a bond. Coincident particles form no bond.
OrderParameters orderParameters(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
                                const LeesEdwardsBox& box, const OrderOptions& opt = {});

}  // namespace jamflow::analysis
