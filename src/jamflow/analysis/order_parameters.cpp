// Global Q6 and layering (see order_parameters.hpp): bonds from a sheared cell list, every candidate through
// LeesEdwardsBox::minImage.
#include "jamflow/analysis/order_parameters.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace jamflow::analysis {

namespace {

// Σ over bonds of the unnormalised harmonics, and the bond count. With w = (x + i y)/r and u = z/r,
// Y_6m(r̂) = c_m N_6m w^m P6^(m)(u) for m ≥ 0, where P6^(m) is the m-th derivative of the Legendre
// polynomial P6, N_6m² = 13/(4π) (6−m)!/(6+m)!, and |c_m| = 1 (the Condon–Shortley sign drops out of |Q_6m|).
// Cartesian rather than std::sph_legendre: no angles, no special-function calls (7 per bond would cost more
// than the whole neighbour search).
struct BondSums {
  std::array<double, 7> re{}, im{};  // A_m = Σ_bonds w^m 16 P6^(m)(u), as real and imaginary parts
  std::size_t bonds = 0;

  void add(double dx, double dy, double dz, double r2) {
    const double inv_r = 1.0 / std::sqrt(r2);
    const double u = dz * inv_r, u2 = u * u, wr = dx * inv_r, wi = dy * inv_r;
    // 16 P6^(m)(u), m = 0..6 (the common 1/16 is folded into the normalisation).
    const double p[7] = {((231.0 * u2 - 315.0) * u2 + 105.0) * u2 - 5.0,
                         ((1386.0 * u2 - 1260.0) * u2 + 210.0) * u,
                         (6930.0 * u2 - 3780.0) * u2 + 210.0,
                         (27720.0 * u2 - 7560.0) * u,
                         83160.0 * u2 - 7560.0,
                         166320.0 * u,
                         166320.0};
    re[0] += p[0];
    double cr = wr, ci = wi;  // w^m, by hand: no NaN-checking complex multiply in the innermost loop
    for (int m = 1; m <= 6; ++m) {
      re[m] += cr * p[m];
      im[m] += ci * p[m];
      const double nr = cr * wr - ci * wi;
      ci = cr * wi + ci * wr;
      cr = nr;
    }
    ++bonds;
  }
  void add(const BondSums& o) {
    for (int m = 0; m <= 6; ++m) {
      re[m] += o.re[m];
      im[m] += o.im[m];
    }
    bonds += o.bonds;
  }
  // Q6 = sqrt(4π/13 Σ_m |Q_6m|²) = sqrt(|A_0|² + 2 Σ_{m>0} (6−m)!/(6+m)! |A_m|²) / (16 N_b).
  double q6() const {
    if (bonds == 0) return std::numeric_limits<double>::quiet_NaN();
    double s = re[0] * re[0], ratio = 1.0;
    for (int m = 1; m <= 6; ++m) {
      ratio /= static_cast<double>((6 + m) * (7 - m));  // (6−m)!/(6+m)!
      s += 2.0 * ratio * (re[m] * re[m] + im[m] * im[m]);
    }
    return std::sqrt(s) / (16.0 * static_cast<double>(bonds));
  }
};

// One candidate pair: separation of j from i through the box's minimum image, a bond when closer than rc.
inline void tryPair(const LeesEdwardsBox& box, double rc2, double xi, double yi, double zi, double xj, double yj,
                    double zj, BondSums& sums) {
  double dx = xj - xi, dy = yj - yi, dz = zj - zi;
  box.minImage(dx, dy, dz);
  const double r2 = dx * dx + dy * dy + dz * dz;
  if (r2 < rc2 && r2 > 0.0) sums.add(dx, dy, dz, r2);
}

BondSums allPairBonds(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
                      const LeesEdwardsBox& box, double rc2) {
  BondSums sums;
  for (std::size_t i = 0; i < x.size(); ++i)
    for (std::size_t j = i + 1; j < x.size(); ++j) tryPair(box, rc2, x[i], y[i], z[i], x[j], y[j], z[j], sums);
  return sums;
}

struct Workspace {
  std::vector<std::uint32_t> cell;
  std::vector<std::size_t> start, fill;
  std::vector<double> unsorted_s, s, x, y, z;
  std::vector<int> b, c;
};

// Cell list in the box's sheared coordinates (s, y, z) (LeesEdwardsBox::shearedX, folded tilt t), in which the
// periodic images of a particle form a plain cubic lattice: an image of j sits at real separation
// (ds + t dy, dy, dz).
// Cells of side cs ≥ rc (nc ≥ 3 per axis), sorted with s fastest, so a row of cells along s is one contiguous
// range. A partner within rc lies in one of the 3×3 rows dy, dz ∈ {−1, 0, 1} (distinct modulo nc); only the
// forward half of them is searched, plus the own row with j > i in cell order, so each pair is met exactly
// once. Per particle and row the s-range is cut to what can hold a partner: with ρ² = rc² − (y gap)² −
// (z gap)² and |dx| < ρ, ds = dx − t dy lies within ρ + |t| |dy| of the row; a range of nc cells or more is
// the whole row, taken once. (Cells of rc/2 or rc/3 cut the candidates further but cost more in row set-up
// and cell look-ups than they save: measured.) The bond itself is decided by minImage on the original
// coordinates, as in the all-pairs loop (for rc < L/2 the image within rc is the minimum one); the search
// radius carries a margin of 1e-9 (1 + L) against rounding in the cell bounds, which only adds candidates.
// Candidates are written to a buffer unconditionally and kept by advancing its end on acceptance (many are
// rejected: a branch there would be mispredicted), then summed in order.
// Returns false when the box is too small for 3 cells per axis.
bool cellBonds(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
               const LeesEdwardsBox& box, double rc, BondSums& out) {
  const std::size_t n = x.size();
  const double L = box.length(), t = box.foldedTilt();
  const double reach = rc + 1e-9 * (1.0 + L), reach2 = reach * reach;
  // Not many more cells than particles (a tiny cutoff must not allocate L³/rc³ cells).
  const double most = std::max(5.0, std::floor(std::cbrt(2.0 * static_cast<double>(n))));
  const int nc = static_cast<int>(std::min(std::floor(L / reach), most));
  if (nc < 3) return false;
  const double cs = L / nc, inv_cs = 1.0 / cs;
  auto cellOf = [&](double u) { return std::clamp(static_cast<int>(u * inv_cs), 0, nc - 1); };
  const auto ncell = static_cast<std::size_t>(nc) * nc * nc;
  auto cidx = [nc](int a, int b, int c) { return (static_cast<std::size_t>(c) * nc + b) * nc + a; };

  // Counting sort by cell; sheared s and the original coordinates in cell order. The arrays are kept between
  // calls (per calling thread): fresh pages for them cost as much as the search. The OpenMP workers below
  // use them through these references, never by naming the thread_local.
  static thread_local Workspace tls;
  Workspace& w = tls;
  std::vector<std::uint32_t>& cell = w.cell;
  std::vector<std::size_t>& start = w.start;
  std::vector<double>&us = w.unsorted_s, &cs_s = w.s, &cx = w.x, &cy = w.y, &cz = w.z;
  std::vector<int>&cb = w.b, &cc = w.c;
  for (auto* v : {&us, &cs_s, &cx, &cy, &cz}) v->resize(n);
  for (auto* v : {&cb, &cc}) v->resize(n);
  cell.resize(n);
  start.assign(ncell + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {
    us[i] = box.shearedX(x[i], y[i]);
    cell[i] = static_cast<std::uint32_t>(cidx(cellOf(us[i]), cellOf(y[i]), cellOf(z[i])));
    ++start[cell[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) start[c + 1] += start[c];
  {
    w.fill.assign(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t d = w.fill[cell[i]]++;
      cs_s[d] = us[i];
      cx[d] = x[i];
      cy[d] = y[i];
      cz[d] = z[i];
      cb[d] = static_cast<int>(cell[i] / nc % nc);
      cc[d] = static_cast<int>(cell[i] / nc / nc);
    }
  }
  auto gap = [](double lo, double hi) { return lo > 0 ? lo : (hi < 0 ? -hi : 0.0); };
  auto floorDiv = [](int a, int m) { return a >= 0 ? a / m : -((-a + m - 1) / m); };

  const double rc2 = rc * rc;
  // Fixed chunks of particles (independent of the thread count), partial sums added in chunk order.
  const std::size_t chunks = std::min<std::size_t>(n, 256);
  std::vector<BondSums> part(chunks);
#pragma omp parallel
  {
  std::vector<double> bx(256), by(256), bz(256), br2(256);  // this thread's candidate buffer
#pragma omp for schedule(dynamic, 1)
  for (std::size_t ch = 0; ch < chunks; ++ch) {
    BondSums& sums = part[ch];
    for (std::size_t i = ch * n / chunks; i < (ch + 1) * n / chunks; ++i) {
      const double si = cs_s[i], xi = cx[i], yi = cy[i], zi = cz[i];
      std::size_t kept = 0;
      for (int dc = 0; dc <= 1; ++dc) {
        const int cu = cc[i] + dc;  // unwrapped row index in z
        const double dzmin = gap(cu * cs - zi, (cu + 1) * cs - zi);
        if (dzmin >= reach) continue;
        const int c = cu - floorDiv(cu, nc) * nc;
        for (int db = (dc == 0 ? 0 : -1); db <= 1; ++db) {
          const int bu = cb[i] + db;
          const double ylo = bu * cs - yi, yhi = ylo + cs, dymin = gap(ylo, yhi);
          const double rem = reach2 - dymin * dymin - dzmin * dzmin;
          if (rem <= 0) continue;
          const double rho = std::sqrt(rem);
          const int b = bu - floorDiv(bu, nc) * nc;
          int alo = static_cast<int>(std::floor((si - rho - std::max(t * ylo, t * yhi)) * inv_cs));
          int ahi = static_cast<int>(std::floor((si + rho - std::min(t * ylo, t * yhi)) * inv_cs));
          if (ahi - alo + 1 >= nc) {
            alo = 0;
            ahi = nc - 1;
          }
          for (int ws = -1; ws <= 1; ++ws) {
            const int a0 = std::max(alo, ws * nc), a1 = std::min(ahi, ws * nc + nc - 1);
            if (a0 > a1) continue;
            std::size_t j0 = start[cidx(a0 - ws * nc, b, c)];
            const std::size_t j1 = start[cidx(a1 - ws * nc, b, c) + 1];
            if (dc == 0 && db == 0) j0 = std::max(j0, i + 1);
            if (j0 >= j1) continue;
            if (kept + (j1 - j0) > bx.size())
              for (auto* v : {&bx, &by, &bz, &br2}) v->resize(2 * (kept + (j1 - j0)));
            for (std::size_t j = j0; j < j1; ++j) {
              double dx = cx[j] - xi, dy = cy[j] - yi, dz = cz[j] - zi;
              box.minImage(dx, dy, dz);
              const double r2 = dx * dx + dy * dy + dz * dz;
              bx[kept] = dx;
              by[kept] = dy;
              bz[kept] = dz;
              br2[kept] = r2;
              kept += static_cast<std::size_t>(r2 < rc2) & static_cast<std::size_t>(r2 > 0.0);
            }
          }
        }
      }
      for (std::size_t q = 0; q < kept; ++q) sums.add(bx[q], by[q], bz[q], br2[q]);
    }
  }
  }
  for (const BondSums& p : part) out.add(p);
  return true;
}

}  // namespace

OrderParameters orderParameters(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
                                const LeesEdwardsBox& box, const OrderOptions& opt) {
  const std::size_t n = x.size();
  if (y.size() != n || z.size() != n) throw std::invalid_argument("orderParameters: x, y, z must have the same length");
  if (!(opt.q6_cutoff > 0.0)) throw std::invalid_argument("orderParameters: q6_cutoff must be > 0");
  if (!(opt.layer_spacing_min > 0.0 && opt.layer_spacing_max >= opt.layer_spacing_min))
    throw std::invalid_argument("orderParameters: need 0 < layer_spacing_min <= layer_spacing_max");
  const double L = box.length();
  for (std::size_t i = 0; i < n; ++i)
    if (!(x[i] >= 0.0 && x[i] < L && y[i] >= 0.0 && y[i] < L && z[i] >= 0.0 && z[i] < L))
      throw std::invalid_argument("orderParameters: positions must be wrapped into [0, L)^3 (particle " +
                                  std::to_string(i) + ")");
  OrderParameters r;
  BondSums sums;
  if (!cellBonds(x, y, z, box, opt.q6_cutoff, sums)) sums = allPairBonds(x, y, z, box, opt.q6_cutoff * opt.q6_cutoff);
  r.bonds = sums.bonds;
  r.q6 = sums.q6();

  // Layering: n from the largest wavelength L/n ≤ max down to the smallest ≥ min; e^{i k_n y} by recurrence
  // from e^{i k_nlo y} (error ~ (n_hi − n_lo) ε, far below the 1/sqrt(N) noise floor).
  // The n range is nudged so that exactly the n with L/n in [min, max] (as computed) are scanned.
  double n_lo = std::max(1.0, std::ceil(L / opt.layer_spacing_max)), n_hi = std::floor(L / opt.layer_spacing_min);
  while (L / n_lo > opt.layer_spacing_max) ++n_lo;
  while (n_lo > 1.0 && L / (n_lo - 1.0) <= opt.layer_spacing_max) --n_lo;
  while (n_hi >= 1.0 && L / n_hi < opt.layer_spacing_min) --n_hi;
  while (L / (n_hi + 1.0) >= opt.layer_spacing_min) ++n_hi;
  if (n == 0 || !(n_hi >= n_lo)) return r;
  if (n_hi - n_lo >= 1e5) throw std::invalid_argument("orderParameters: layering scan of more than 1e5 wavevectors");
  const auto count = static_cast<std::size_t>(n_hi - n_lo) + 1;
  // Blocks of particles small enough for L1; within a block, 8 fixed partial sums per wavevector (the
  // recurrence and the sums vectorise; the order of the additions is fixed, so is the result).
  constexpr std::size_t kBlock = 512, kLanes = 8;
  std::vector<double> rho_re(count, 0.0), rho_im(count, 0.0);
  std::array<double, kBlock> er, ei, sr, si;
  const double k1 = 2.0 * std::numbers::pi / L;
  for (std::size_t b0 = 0; b0 < n; b0 += kBlock) {
    const std::size_t m = std::min(kBlock, n - b0), padded = (m + kLanes - 1) / kLanes * kLanes;
    for (std::size_t l = 0; l < padded; ++l) {
      const double yl = l < m ? y[b0 + l] : 0.0, on = l < m ? 1.0 : 0.0;
      sr[l] = std::cos(k1 * yl);
      si[l] = std::sin(k1 * yl);
      er[l] = on * std::cos(k1 * n_lo * yl);
      ei[l] = on * std::sin(k1 * n_lo * yl);
    }
    for (std::size_t q = 0; q < count; ++q) {
      std::array<double, kLanes> ar{}, ai{};
      for (std::size_t l0 = 0; l0 < padded; l0 += kLanes)
        for (std::size_t l = l0; l < l0 + kLanes; ++l) {
          ar[l - l0] += er[l];
          ai[l - l0] += ei[l];
          const double nr = er[l] * sr[l] - ei[l] * si[l];
          ei[l] = er[l] * si[l] + ei[l] * sr[l];
          er[l] = nr;
        }
      for (std::size_t l = 0; l < kLanes; ++l) {
        rho_re[q] += ar[l];
        rho_im[q] += ai[l];
      }
    }
  }
  r.layering = -1.0;
  for (std::size_t q = 0; q < count; ++q) {
    const double v = std::hypot(rho_re[q], rho_im[q]) / static_cast<double>(n);
    if (v > r.layering) {
      r.layering = v;
      r.layer_spacing = L / (n_lo + static_cast<double>(q));
    }
  }
  return r;
}

}  // namespace jamflow::analysis
