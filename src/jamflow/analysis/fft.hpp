// Fft3: in-place complex FFT on an n×n×n periodic grid (n a power of two, ≥ 8), iterative radix-2 along each axis,
// OpenMP over grid lines. Layout: index (k·n + j)·n + i, i fastest. No normalisation in either direction
// (inverse(forward(f)) = n³ f). Used by the large-r part of H(r) (pair_correlation.hpp).
#pragma once

#include <complex>
#include <cstddef>
#include <vector>

namespace jamflow::analysis {

class Fft3 {
 public:
  explicit Fft3(std::size_t n);
  std::size_t size() const { return n_; }
  void forward(std::vector<std::complex<double>>& grid) const { transform(grid, false); }
  void inverse(std::vector<std::complex<double>>& grid) const { transform(grid, true); }

 private:
  void transform(std::vector<std::complex<double>>& grid, bool inverse) const;
  void line(std::complex<double>* a, bool inverse) const;  // one contiguous length-n transform

  std::size_t n_;
  int log2n_;
  std::vector<std::size_t> bitrev_;
  std::vector<std::complex<double>> twiddle_;  // e^{-2πik/n}, k < n/2
};

}  // namespace jamflow::analysis
