// Pairs closer than a cutoff under the Lees–Edwards minimum image (for users' analysis of any frame, the Python
// package's neighbor_pairs): the engine's own neighbour list (NeighborList, list radius = cutoff, no skin) over
// positions wrapped into [0, L)³, each pair i < j once with its minimum-image separation r_i − r_j; boxes
// below three cutoffs go through the all-pairs loop of LeesEdwardsBox::minImage. Sorted by (i, j).
#pragma once

#include <cstddef>
#include <vector>

#include "jamflow/box.hpp"

namespace jamflow::analysis {

struct PairList {
  std::vector<std::size_t> i, j;
  std::vector<double> dx, dy, dz, r;
  std::size_t size() const { return i.size(); }
};

// Throws std::invalid_argument for arrays of different lengths, a cutoff that is not > 0, or positions outside
// [0, L).
PairList pairsWithin(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& z,
                     const LeesEdwardsBox& box, double cutoff);

}  // namespace jamflow::analysis
