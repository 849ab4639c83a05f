// Spatial correlation of the velocity-fluctuation field (Hatano's H(r); definitions in docs/analysis.md).
//   m_i  = exp(−p_i² / ⟨p_i²⟩_i),  p_i = M v_i (uniform mass: m_i = exp(−v_i² / ⟨v²⟩))
//   δm_i = m_i − ⟨m⟩_i
//   H(r) = Σ_{i≥j} δm_i δm_j δ(r − r_ij) / Σ_{i≥j} δ(r − r_ij), r_ij the Lees–Edwards minimum-image distance
// pairHistogram() returns the two sums binned in r (bin b = [b·Δr, (b+1)·Δr), up to r ≤ L/2) over distinct
// pairs i < j, and the i = j terms separately (they all sit at r = 0: H(0) = ⟨δm²⟩).
// Method (N = 80000 to L/2 in well under 2 s on 2 cores; an all-pairs loop would be 3.2e9 pairs):
//   r < r_exact  exact: cell list in the box's sheared coordinates s = x − t y (LeesEdwardsBox::shearedX,
//                folded tilt t), in which the Lees–Edwards lattice is a plain cubic lattice; a candidate's real
//                separation is (ds + t dy, dy, dz) with the cell row's image shift in (ds, dy, dz). Identical
//                to the all-pairs sum (LeesEdwardsBox::minImage on every pair) up to rounding (tested).
//   r ≥ r_exact  FFT: both fields (weights δm_i and ones) are assigned cloud-in-cell to a periodic grid in
//                sheared coordinates (spacing h ≤ grid_spacing), autocorrelated by one complex FFT pair, and
//                each grid displacement is binned by its Lees–Edwards minimum-image length. Each pair is
//                smeared over ±2h per axis (a cubic B-spline), so the large-r part is the exact histogram
//                convolved with a kernel of r.m.s. width ≈ 0.58 h; counts per bin are corrected for the
//                number of grid points in the shell. Tolerance: see docs/analysis.md and the tests.
// Systems too small for the cell list (L/2 below about 3.5 r_exact) use the exact all-pairs loop throughout.
#pragma once

#include <cstddef>
#include <vector>

#include "jamflow/box.hpp"

namespace jamflow::analysis {

struct HrOptions {
  double bin = 0.05;           // bin width Δr
  double r_exact = 5.0;        // pairs closer than this are counted exactly (rounded to a bin edge)
  double grid_spacing = 0.35;  // largest FFT grid spacing; the grid size is the next power of two
};

struct PairHistogram {
  double bin = 0.05;
  std::size_t particles = 0;
  std::size_t exact_bins = 0;    // bins [0, exact_bins) are exact, the rest from the FFT grid
  std::size_t grid_size = 0;     // FFT grid points per axis (0: no grid part)
  std::vector<double> num, den;  // Σ_{i<j} δm_i δm_j and Σ_{i<j} 1 per bin
  double self_num = 0.0;         // Σ_i δm_i²  (the i = j terms, r = 0)
  std::size_t bins() const { return num.size(); }
};

// Number of bins up to L/2.
std::size_t binCount(double box_length, double bin);

// m_i from the fluctuation velocities (any common factor such as the mass cancels).
std::vector<double> mobility(const std::vector<double>& vx, const std::vector<double>& vy, const std::vector<double>& vz);
// δm_i = m_i − ⟨m⟩.
std::vector<double> mobilityFluctuation(const std::vector<double>& m);

// The fast method (exact below r_exact, FFT beyond). Positions wrapped into the box.
PairHistogram pairHistogram(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
                            const std::vector<double>& w, const LeesEdwardsBox& box, const HrOptions& opts = {});
// Reference: every pair i < j through LeesEdwardsBox::minImage (O(N²)); all bins exact.
PairHistogram pairHistogramBruteForce(const std::vector<double>& x, const std::vector<double>& y,
                                      const std::vector<double>& z, const std::vector<double>& w,
                                      const LeesEdwardsBox& box, double bin = 0.05);

}  // namespace jamflow::analysis
