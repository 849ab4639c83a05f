// Fft3 (see fft.hpp).
#include "jamflow/analysis/fft.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace jamflow::analysis {

Fft3::Fft3(std::size_t n) : n_(n), log2n_(0) {
  if (n < 8 || (n & (n - 1)) != 0) throw std::invalid_argument("Fft3: n must be a power of two >= 8");
  while ((std::size_t{1} << log2n_) < n) ++log2n_;
  bitrev_.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    std::size_t r = 0;
    for (int b = 0; b < log2n_; ++b)
      if (i & (std::size_t{1} << b)) r |= std::size_t{1} << (log2n_ - 1 - b);
    bitrev_[i] = r;
  }
  twiddle_.resize(n / 2);
  for (std::size_t k = 0; k < n / 2; ++k) {
    const double a = -2.0 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(n);
    twiddle_[k] = {std::cos(a), std::sin(a)};
  }
}

void Fft3::line(std::complex<double>* a, bool inverse) const {
  const std::size_t n = n_;
  for (std::size_t i = 0; i < n; ++i)
    if (i < bitrev_[i]) std::swap(a[i], a[bitrev_[i]]);
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const std::size_t half = len / 2, step = n / len;
    for (std::size_t start = 0; start < n; start += len) {
      for (std::size_t k = 0; k < half; ++k) {
        std::complex<double> w = twiddle_[k * step];
        if (inverse) w = std::conj(w);
        const std::complex<double> u = a[start + k];
        // Plain complex multiply (avoids the NaN-checking library routine).
        const double tr = w.real() * a[start + k + half].real() - w.imag() * a[start + k + half].imag();
        const double ti = w.real() * a[start + k + half].imag() + w.imag() * a[start + k + half].real();
        a[start + k] = {u.real() + tr, u.imag() + ti};
        a[start + k + half] = {u.real() - tr, u.imag() - ti};
      }
    }
  }
}

void Fft3::transform(std::vector<std::complex<double>>& grid, bool inverse) const {
  const std::size_t n = n_, n2 = n * n;
  if (grid.size() != n2 * n) throw std::invalid_argument("Fft3: grid size is not n^3");
  std::complex<double>* g = grid.data();
  // Axis i (contiguous).
#pragma omp parallel for schedule(static)
  for (std::size_t l = 0; l < n2; ++l) line(g + l * n, inverse);
  // Axes j and k (strided): gather blocks of B adjacent lines into a contiguous scratch, transform, scatter.
  constexpr std::size_t B = 8;
  for (int axis = 1; axis <= 2; ++axis) {
    const std::size_t stride = axis == 1 ? n : n2;
#pragma omp parallel
    {
      std::vector<std::complex<double>> scratch(B * n);
#pragma omp for schedule(static)
      for (std::size_t blk = 0; blk < n2 / B; ++blk) {
        // Lines are indexed by (other, i): other = k (axis j) or j (axis k), i the contiguous index.
        const std::size_t first = blk * B;
        const std::size_t other = first / n, i0 = first % n;
        const std::size_t base = axis == 1 ? other * n2 + i0 : other * n + i0;
        for (std::size_t t = 0; t < n; ++t)
          for (std::size_t b = 0; b < B; ++b) scratch[b * n + t] = g[base + t * stride + b];
        for (std::size_t b = 0; b < B; ++b) line(scratch.data() + b * n, inverse);
        for (std::size_t t = 0; t < n; ++t)
          for (std::size_t b = 0; b < B; ++b) g[base + t * stride + b] = scratch[b * n + t];
      }
    }
  }
}

}  // namespace jamflow::analysis
