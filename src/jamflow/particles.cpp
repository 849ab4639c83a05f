// Particles: permutation (spatial sorting) and simple queries.
#include "jamflow/particles.hpp"

#include <algorithm>

namespace jamflow {

void Particles::permute(const std::vector<std::uint32_t>& order, std::vector<double>& scratch_real,
                        std::vector<std::int64_t>& scratch_id) {
  // Array by array, each one a parallel gather (a plain copy per element: the same for any thread count).
  const std::size_t n = size();
  const std::uint32_t* from = order.data();
  scratch_real.resize(n);
  for (auto* a : realArrays()) {
    const double* src = a->data();
    double* dst = scratch_real.data();
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < n; ++k) dst[k] = src[from[k]];
    a->swap(scratch_real);
  }
  scratch_id.resize(n);
  for (auto* a : intArrays()) {
    std::int32_t* v = a->data();
    std::int64_t* tmp = scratch_id.data();
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < n; ++k) tmp[k] = v[from[k]];
#pragma omp parallel for schedule(static)
    for (std::size_t k = 0; k < n; ++k) v[k] = static_cast<std::int32_t>(tmp[k]);
  }
  const std::int64_t* ids = id.data();
  std::int64_t* tmp = scratch_id.data();
#pragma omp parallel for schedule(static)
  for (std::size_t k = 0; k < n; ++k) tmp[k] = ids[from[k]];
  id.swap(scratch_id);
}

double Particles::maxRadius() const {
  return radius.empty() ? 0.0 : *std::max_element(radius.begin(), radius.end());
}

}  // namespace jamflow
