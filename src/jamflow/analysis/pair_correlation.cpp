// H(r) pair sums (see pair_correlation.hpp): exact sheared cell list at short range, FFT grid beyond.
#include "jamflow/analysis/pair_correlation.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <mutex>
#include <numbers>
#include <stdexcept>

#include "jamflow/analysis/fft.hpp"

namespace jamflow::analysis {

namespace {

// Work is split into fixed chunks (independent of the thread count) whose partial sums are added in order.
constexpr std::size_t kChunks = 128;
std::size_t chunkBegin(std::size_t c, std::size_t chunks, std::size_t n) { return c * n / chunks; }

void checkInput(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
                const std::vector<double>& w) {
  if (y.size() != x.size() || z.size() != x.size() || w.size() != x.size())
    throw std::invalid_argument("pairHistogram: x, y, z, w must have the same length");
}

PairHistogram emptyHistogram(std::size_t n, double L, double bin, const std::vector<double>& w) {
  if (!(bin > 0.0)) throw std::invalid_argument("pairHistogram: bin width must be > 0");
  PairHistogram h;
  h.bin = bin;
  h.particles = n;
  const std::size_t nb = binCount(L, bin);
  h.num.assign(nb, 0.0);
  h.den.assign(nb, 0.0);
  for (double wi : w) h.self_num += wi * wi;
  return h;
}

// All pairs i < j with r < bins·Δr, into h.num/h.den[0, bins).
void allPairs(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
              const std::vector<double>& w, const LeesEdwardsBox& box, std::size_t bins, PairHistogram& h) {
  const std::size_t n = x.size();
  const double rmax = static_cast<double>(bins) * h.bin, rmax2 = rmax * rmax, inv_bin = 1.0 / h.bin;
  // Fixed chunks of i, each with its own partial histogram, summed in chunk order: the result does not depend
  // on the thread count or the schedule.
  const std::size_t chunks = std::min<std::size_t>(n, kChunks);
  std::vector<double> part(chunks * 2 * bins, 0.0);
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t ch = 0; ch < chunks; ++ch) {
    double* num = part.data() + ch * 2 * bins;
    double* den = num + bins;
    for (std::size_t i = chunkBegin(ch, chunks, n); i < chunkBegin(ch + 1, chunks, n); ++i) {
      for (std::size_t j = i + 1; j < n; ++j) {
        double dx = x[j] - x[i], dy = y[j] - y[i], dz = z[j] - z[i];
        box.minImage(dx, dy, dz);
        const double r2 = dx * dx + dy * dy + dz * dz;
        if (r2 >= rmax2) continue;
        const auto b = std::min(static_cast<std::size_t>(std::sqrt(r2) * inv_bin), bins - 1);
        num[b] += w[i] * w[j];
        den[b] += 1.0;
      }
    }
  }
  for (std::size_t ch = 0; ch < chunks; ++ch)
    for (std::size_t b = 0; b < bins; ++b) {
      h.num[b] += part[ch * 2 * bins + b];
      h.den[b] += part[ch * 2 * bins + bins + b];
    }
}

// Exact pairs with r < bins·Δr by a cell list in sheared coordinates (s, y, z), s = x − t y, in which the
// Lees–Edwards lattice is the plain cubic lattice of period L: a periodic image of j is (s_j + a L, y_j + b L,
// z_j + c L) and its real separation from i is (ds + t dy, dy, dz). Cells are sorted with s fastest, so a row
// of cells along s is one contiguous range; for each particle and each row of the half stencil in (y, z), the
// range of s-cells is cut to the ones that can hold a partner within r_c (exact bound from the row's y/z gap).
// Returns false when the box is too small for such a stencil (the caller falls back to allPairs).
bool cellPairs(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
               const std::vector<double>& w, const LeesEdwardsBox& box, std::size_t bins, PairHistogram& h) {
  const std::size_t n = x.size();
  const double L = box.length(), tilt = box.foldedTilt();
  const double rc = static_cast<double>(bins) * h.bin, rc2 = rc * rc, inv_bin = 1.0 / h.bin;
  const int nc = std::max(1, static_cast<int>(std::floor(L / std::max(0.25 * rc, 0.5))));
  const double cs = L / nc, inv_cs = 1.0 / cs;
  const int k = static_cast<int>(std::ceil(rc * inv_cs));
  // Rows must not alias (2k+1 ≤ nc) and an s-range (half-width ≤ r_c + |t| (r_c + cs) + cs) must stay below L.
  if (2 * k + 1 > nc || 2.0 * (rc + std::abs(tilt) * (rc + cs) + 2.0 * cs) >= L) return false;

  // Counting sort by cell (s fastest); sheared coordinates and weights in cell order.
  const auto ncell = static_cast<std::size_t>(nc) * nc * nc;
  auto cidx = [nc](int a, int b, int c) { return (static_cast<std::size_t>(c) * nc + b) * nc + a; };
  auto cellOf = [&](double u) { return std::min(nc - 1, static_cast<int>(u * inv_cs)); };
  std::vector<std::uint32_t> cell(n);
  std::vector<std::size_t> start(ncell + 1, 0);
  std::vector<double> us(n), uy(n), uz(n);
  for (std::size_t i = 0; i < n; ++i) {
    us[i] = box.shearedX(x[i], y[i]);
    uy[i] = box.wrapPeriodic(y[i]);
    uz[i] = box.wrapPeriodic(z[i]);
    cell[i] = static_cast<std::uint32_t>(cidx(cellOf(us[i]), cellOf(uy[i]), cellOf(uz[i])));
    ++start[cell[i] + 1];
  }
  for (std::size_t c = 0; c < ncell; ++c) start[c + 1] += start[c];
  std::vector<double> cs_(n), cy(n), cz(n), cw(n);
  std::vector<int> ca(n), cb(n), cc(n);
  {
    std::vector<std::size_t> fill(start.begin(), start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t d = fill[cell[i]]++;
      cs_[d] = us[i];
      cy[d] = uy[i];
      cz[d] = uz[i];
      cw[d] = w[i];
      ca[d] = static_cast<int>(cell[i] % nc);
      cb[d] = static_cast<int>((cell[i] / nc) % nc);
      cc[d] = static_cast<int>(cell[i] / (static_cast<std::size_t>(nc) * nc));
    }
  }
  auto gap = [](double lo, double hi) { return lo > 0 ? lo : (hi < 0 ? -hi : 0.0); };
  auto floorDiv = [](int a, int m) { return a >= 0 ? a / m : -((-a + m - 1) / m); };

  // Per chunk kLanes interleaved copies of num[0..bins] and den[0..bins] (bin `bins` is the overflow): pair q
  // goes to copy q mod kLanes, which breaks the store-to-load dependency of repeated hits on one bin.
  constexpr std::size_t kLanes = 4;
  const std::size_t lane = bins + 1, stride = 2 * kLanes * lane;
  const auto fbins = static_cast<double>(bins);
  const std::size_t chunks = std::min<std::size_t>(n, kChunks);
  std::vector<double> part(chunks * stride, 0.0);
#pragma omp parallel for schedule(dynamic, 1)
  for (std::size_t ch = 0; ch < chunks; ++ch) {
    double* num = part.data() + ch * stride;
    double* den = num + kLanes * lane;
    for (std::size_t i = chunkBegin(ch, chunks, n); i < chunkBegin(ch + 1, chunks, n); ++i) {
      const double si = cs_[i], yi = cy[i], zi = cz[i], wi = cw[i];
      for (int dc = -k; dc <= k; ++dc) {
        const int cu = cc[i] + dc;  // unwrapped row index in z
        const double dzmin = gap(cu * cs - zi, (cu + 1) * cs - zi);
        if (dzmin >= rc) continue;
        const int wz = floorDiv(cu, nc), c = cu - wz * nc;
        const double shift_z = wz * L - zi;
        for (int db = -k; db <= k; ++db) {
          if (dc < 0 || (dc == 0 && db < 0)) continue;  // half stencil; row (0,0) uses j > i
          const int bu = cb[i] + db;
          const double ylo = bu * cs - yi, yhi = ylo + cs;
          const double dymin = gap(ylo, yhi);
          const double rem = rc2 - dymin * dymin - dzmin * dzmin;
          if (rem <= 0) continue;
          const double rho = std::sqrt(rem);
          const int wy = floorDiv(bu, nc), b = bu - wy * nc;
          const double shift_y = wy * L - yi;
          // Partners have ds = dx − t dy with |dx| < ρ and dy ∈ [ylo, yhi].
          const double ds_lo = -rho - std::max(tilt * ylo, tilt * yhi), ds_hi = rho - std::min(tilt * ylo, tilt * yhi);
          const int alo = static_cast<int>(std::floor((si + ds_lo) * inv_cs));
          const int ahi = static_cast<int>(std::floor((si + ds_hi) * inv_cs));
          const bool same_row = dc == 0 && db == 0;
          for (int ws = -1; ws <= 1; ++ws) {
            const int a0 = std::max(alo, ws * nc), a1 = std::min(ahi, ws * nc + nc - 1);
            if (a0 > a1) continue;
            std::size_t j0 = start[cidx(a0 - ws * nc, b, c)];
            const std::size_t j1 = start[cidx(a1 - ws * nc, b, c) + 1];
            if (same_row) j0 = std::max(j0, i + 1);
            if (j0 >= j1) continue;
            const std::size_t m = j1 - j0;
            const double shift_s = ws * L - si;
            const double* sj = cs_.data() + j0;
            const double* yj = cy.data() + j0;
            const double* zj = cz.data() + j0;
            const double* wj = cw.data() + j0;
            // Branch-free (the accept test would be mispredicted often): pairs beyond r_c land in the
            // overflow bin `bins`; the sqrt is computed for every candidate.
            for (std::size_t q = 0; q < m; ++q) {
              const double dy = yj[q] + shift_y, dz = zj[q] + shift_z;
              const double dx = sj[q] + shift_s + tilt * dy;
              const double r2 = dx * dx + dy * dy + dz * dz;
              const double rb = std::min(std::sqrt(r2) * inv_bin, fbins);
              const std::size_t slot = static_cast<std::size_t>(rb) + (q % kLanes) * lane;
              num[slot] += wi * wj[q];
              den[slot] += 1.0;
            }
          }
        }
      }
    }
  }
  for (std::size_t ch = 0; ch < chunks; ++ch)
    for (std::size_t b = 0; b < bins; ++b) {
      for (std::size_t l = 0; l < kLanes; ++l) {
        h.num[b] += part[ch * stride + l * lane + b];
        h.den[b] += part[ch * stride + (kLanes + l) * lane + b];
      }
    }
  return true;
}

// Bins [first, nbins) from the FFT autocorrelation of the cloud-in-cell fields.
void gridPairs(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
               const std::vector<double>& w, const LeesEdwardsBox& box, std::size_t first, double spacing,
               PairHistogram& h) {
  const std::size_t n = x.size(), nb = h.bins();
  const double L = box.length(), tilt = box.foldedTilt();
  std::size_t g = 16;
  while (L / static_cast<double>(g) > spacing && g < 1024) g *= 2;
  h.grid_size = g;
  const double hs = L / static_cast<double>(g), inv_h = 1.0 / hs;
  const std::size_t g2 = g * g, g3 = g2 * g;
  // The grid (g³ complex values, 33 MB for g = 128) is kept between calls: fresh pages cost more than the FFT.
  // (A plain static, not thread_local: OpenMP workers would see their own empty thread_local copy; a
  // concurrent second caller gets a grid of its own.)
  static std::mutex grid_mutex;
  static std::vector<std::complex<double>> grid_store;
  std::unique_lock<std::mutex> lock(grid_mutex, std::try_to_lock);
  std::vector<std::complex<double>> own;
  std::vector<std::complex<double>>& f = lock.owns_lock() ? grid_store : own;
  f.resize(g3);
  std::fill(f.begin(), f.end(), std::complex<double>(0.0, 0.0));
  auto wrapIdx = [g](std::size_t i) { return i >= g ? i - g : i; };
  for (std::size_t i = 0; i < n; ++i) {
    const double u[3] = {box.shearedX(x[i], y[i]) * inv_h, box.wrapPeriodic(y[i]) * inv_h, box.wrapPeriodic(z[i]) * inv_h};
    std::size_t i0[3], i1[3];
    double f1[3];
    for (int d = 0; d < 3; ++d) {
      const double fl = std::floor(u[d]);
      f1[d] = u[d] - fl;
      i0[d] = std::min(static_cast<std::size_t>(fl), g - 1);
      i1[d] = wrapIdx(i0[d] + 1);
    }
    for (int cz = 0; cz < 2; ++cz)
      for (int cy = 0; cy < 2; ++cy)
        for (int cx = 0; cx < 2; ++cx) {
          const double wt = (cx ? f1[0] : 1 - f1[0]) * (cy ? f1[1] : 1 - f1[1]) * (cz ? f1[2] : 1 - f1[2]);
          const std::size_t idx = ((cz ? i1[2] : i0[2]) * g + (cy ? i1[1] : i0[1])) * g + (cx ? i1[0] : i0[0]);
          f[idx] += std::complex<double>(w[i] * wt, wt);
        }
  }
  const Fft3 fft(g);
  fft.forward(f);
  // F = Â + i B̂ with A, B real: Â_k = (F_k + F*_{−k})/2, B̂_k = (F_k − F*_{−k})/(2i). Replace F_k (and F_{−k})
  // by |Â_k|² + i |B̂_k|²; the inverse transform then holds both autocorrelations (real, imaginary part).
  auto neg = [g](std::size_t i) { return i == 0 ? 0 : g - i; };
#pragma omp parallel for schedule(static)
  for (std::size_t kz = 0; kz < g; ++kz)
    for (std::size_t ky = 0; ky < g; ++ky)
      for (std::size_t kx = 0; kx < g; ++kx) {
        const std::size_t idx = (kz * g + ky) * g + kx, nidx = (neg(kz) * g + neg(ky)) * g + neg(kx);
        if (nidx < idx) continue;
        const std::complex<double> fk = f[idx], fn = std::conj(f[nidx]);
        const std::complex<double> a = 0.5 * (fk + fn), b = (fk - fn) * std::complex<double>(0.0, -0.5);
        const std::complex<double> p(std::norm(a), std::norm(b));
        f[idx] = p;
        f[nidx] = p;
      }
  fft.inverse(f);
  // Bin grid displacements by minimum-image length.
  const double inv_bin = 1.0 / h.bin, rmax = static_cast<double>(nb) * h.bin;
  const double norm = 0.5 / static_cast<double>(g3);  // ordered → unordered pairs, and the 1/g³ of the inverse
  // One partial histogram per grid plane kz, summed in order (independent of the thread count).
  std::vector<double> part(g * 3 * nb, 0.0);
#pragma omp parallel for schedule(static)
  for (std::size_t kz = 0; kz < g; ++kz) {
    {
      double* num = part.data() + kz * 3 * nb;
      double* den = num + nb;
      double* pts = den + nb;
      const double dz = hs * (kz < g / 2 ? static_cast<double>(kz) : static_cast<double>(kz) - static_cast<double>(g));
      for (std::size_t ky = 0; ky < g; ++ky) {
        const double dy = hs * (ky < g / 2 ? static_cast<double>(ky) : static_cast<double>(ky) - static_cast<double>(g));
        for (std::size_t kx = 0; kx < g; ++kx) {
          double dx = hs * (kx < g / 2 ? static_cast<double>(kx) : static_cast<double>(kx) - static_cast<double>(g));
          dx += tilt * dy;
          dx -= L * std::nearbyint(dx / L);
          const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
          if (r >= rmax) continue;
          const auto b = static_cast<std::size_t>(r * inv_bin);
          if (b < first || b >= nb) continue;
          const std::complex<double> c = f[(kz * g + ky) * g + kx];
          num[b] += norm * c.real();
          den[b] += norm * c.imag();
          pts[b] += 1.0;
        }
      }
    }
  }
  std::vector<double> num(nb, 0.0), den(nb, 0.0), pts(nb, 0.0);
  for (std::size_t kz = 0; kz < g; ++kz)
    for (std::size_t b = 0; b < nb; ++b) {
      num[b] += part[kz * 3 * nb + b];
      den[b] += part[kz * 3 * nb + nb + b];
      pts[b] += part[kz * 3 * nb + 2 * nb + b];
    }
  // Each grid displacement stands for a volume h³; rescale so that a bin holds its shell's volume.
  const double cell_volume = hs * hs * hs;
  for (std::size_t b = first; b < nb; ++b) {
    if (pts[b] <= 0.0) continue;
    const double r0 = static_cast<double>(b) * h.bin, r1 = r0 + h.bin;
    const double shell = 4.0 / 3.0 * std::numbers::pi * (r1 * r1 * r1 - r0 * r0 * r0);
    const double scale = shell / (pts[b] * cell_volume);
    h.num[b] = num[b] * scale;
    h.den[b] = den[b] * scale;
  }
}

}  // namespace

std::size_t binCount(double box_length, double bin) {
  return static_cast<std::size_t>(std::floor(0.5 * box_length / bin + 1e-9));
}

std::vector<double> mobility(const std::vector<double>& vx, const std::vector<double>& vy, const std::vector<double>& vz) {
  const std::size_t n = vx.size();
  std::vector<double> m(n);
  double mean = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    m[i] = vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i];
    mean += m[i];
  }
  mean /= static_cast<double>(std::max<std::size_t>(n, 1));
  for (double& v : m) v = mean > 0.0 ? std::exp(-v / mean) : 1.0;
  return m;
}

std::vector<double> mobilityFluctuation(const std::vector<double>& m) {
  double mean = 0.0;
  for (double v : m) mean += v;
  mean /= static_cast<double>(std::max<std::size_t>(m.size(), 1));
  std::vector<double> d(m.size());
  for (std::size_t i = 0; i < m.size(); ++i) d[i] = m[i] - mean;
  return d;
}

PairHistogram pairHistogram(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
                            const std::vector<double>& w, const LeesEdwardsBox& box, const HrOptions& opts) {
  checkInput(x, y, z, w);
  PairHistogram h = emptyHistogram(x.size(), box.length(), opts.bin, w);
  const std::size_t nb = h.bins();
  if (nb == 0) return h;
  std::size_t exact = std::min(nb, static_cast<std::size_t>(std::max(1.0, std::round(opts.r_exact / opts.bin))));
  if (exact < nb && !cellPairs(x, y, z, w, box, exact, h)) exact = nb;  // too small for cells: all exact
  if (exact == nb) {
    h.num.assign(nb, 0.0);
    h.den.assign(nb, 0.0);
    allPairs(x, y, z, w, box, nb, h);
  } else {
    gridPairs(x, y, z, w, box, exact, opts.grid_spacing, h);
  }
  h.exact_bins = exact;
  return h;
}

PairHistogram pairHistogramBruteForce(const std::vector<double>& x, const std::vector<double>& y,
                                      const std::vector<double>& z, const std::vector<double>& w,
                                      const LeesEdwardsBox& box, double bin) {
  checkInput(x, y, z, w);
  PairHistogram h = emptyHistogram(x.size(), box.length(), bin, w);
  if (h.bins() > 0) allPairs(x, y, z, w, box, h.bins(), h);
  h.exact_bins = h.bins();
  return h;
}

}  // namespace jamflow::analysis
