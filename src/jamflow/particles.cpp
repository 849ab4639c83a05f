// Particles: permutation (spatial sorting) and simple queries.
#include "jamflow/particles.hpp"

#include <algorithm>

namespace jamflow {

void Particles::permute(const std::vector<std::uint32_t>& order, std::vector<double>& scratch_real,
                        std::vector<std::int64_t>& scratch_id) {
  const std::size_t n = size();
  scratch_real.resize(n);
  for (auto* a : realArrays()) {
    for (std::size_t k = 0; k < n; ++k) scratch_real[k] = (*a)[order[k]];
    a->swap(scratch_real);
  }
  scratch_id.resize(n);
  for (auto* a : intArrays()) {
    for (std::size_t k = 0; k < n; ++k) scratch_id[k] = (*a)[order[k]];
    for (std::size_t k = 0; k < n; ++k) (*a)[k] = static_cast<std::int32_t>(scratch_id[k]);
  }
  for (std::size_t k = 0; k < n; ++k) scratch_id[k] = id[order[k]];
  id.swap(scratch_id);
}

double Particles::maxRadius() const {
  return radius.empty() ? 0.0 : *std::max_element(radius.begin(), radius.end());
}

}  // namespace jamflow
