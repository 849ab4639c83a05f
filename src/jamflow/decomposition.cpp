// Domain decomposition geometry: the processor grid, which rank owns a cell, a rank's halo (decomposition.hpp).
#include "jamflow/decomposition.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <limits>

#include "jamflow/errors.hpp"
#include "jamflow/neighbor_list.hpp"

namespace jamflow {

namespace {
int wrapCell(int c, int n) { return ((c % n) + n) % n; }
}  // namespace

std::string ProcessorGrid::text() const { return fmt::format("{}x{}x{}", dims[0], dims[1], dims[2]); }

ProcessorGrid chooseProcessorGrid(int ranks, int cells_per_side) {
  if (ranks < 1) throw InputError(fmt::format("the number of ranks must be at least 1, not {}", ranks));
  ProcessorGrid best;
  int best_sum = std::numeric_limits<int>::max();
  // Among equal sums: the largest pz, then the largest py (split z first, then y).
  for (int px = 1; px <= std::min(ranks, cells_per_side); ++px) {
    if (ranks % px != 0) continue;
    for (int py = 1; py <= std::min(ranks / px, cells_per_side); ++py) {
      if ((ranks / px) % py != 0) continue;
      const int pz = ranks / px / py;
      if (pz > cells_per_side) continue;
      const int sum = px + py + pz;
      const bool tie_won = sum == best_sum && (pz > best.dims[2] || (pz == best.dims[2] && py > best.dims[1]));
      if (sum < best_sum || tie_won) {
        best = ProcessorGrid{{px, py, pz}};
        best_sum = sum;
      }
    }
  }
  if (best_sum == std::numeric_limits<int>::max()) {
    throw InputError(fmt::format("cannot split the box over {} ranks: its {} neighbour-list cells per side allow at "
                                 "most {} ranks along each axis; use fewer ranks or more particles",
                                 ranks, cells_per_side, cells_per_side));
  }
  return best;
}

ProcessorGrid parseProcessorGrid(const std::string& text, int ranks, int cells_per_side) {
  ProcessorGrid g;
  const char* p = text.data();
  const char* end = text.data() + text.size();
  for (int d = 0; d < 3; ++d) {
    const auto [next, ec] = std::from_chars(p, end, g.dims[static_cast<std::size_t>(d)]);
    const bool separator_ok = d == 2 ? next == end : (next != end && (*next == 'x' || *next == 'X'));
    if (ec != std::errc() || !separator_ok || g.dims[static_cast<std::size_t>(d)] < 1)
      throw InputError(fmt::format("--grid '{}': expected three positive integers such as 2x1x2", text));
    p = next + (d == 2 ? 0 : 1);
  }
  if (g.ranks() != ranks)
    throw InputError(fmt::format("--grid {} has {} ranks, but the run has {}", g.text(), g.ranks(), ranks));
  for (int d = 0; d < 3; ++d) {
    if (g.dims[static_cast<std::size_t>(d)] > cells_per_side)
      throw InputError(fmt::format("--grid {}: {} ranks along {} but the box has only {} neighbour-list cells per "
                                   "side",
                                   g.text(), g.dims[static_cast<std::size_t>(d)], "xyz"[d], cells_per_side));
  }
  return g;
}

Decomposition::Decomposition(ProcessorGrid grid, int cells_per_side) : grid_(grid), n_(cells_per_side) {
  for (std::size_t d = 0; d < 3; ++d) {
    const int p = grid_.dims[d];
    if (p < 1 || p > n_)
      throw InputError(fmt::format("processor grid {} does not fit {} cells per side", grid_.text(), n_));
    owner_[d].resize(static_cast<std::size_t>(n_));
    for (int k = 0; k < p; ++k)
      for (int c = k * n_ / p; c < (k + 1) * n_ / p; ++c) owner_[d][static_cast<std::size_t>(c)] = k;
  }
}

std::array<int, 3> Decomposition::coordinates(int rank) const {
  const int px = grid_.dims[0], py = grid_.dims[1];
  return {rank % px, (rank / px) % py, rank / (px * py)};
}

int Decomposition::rankOfCell(int cx, int cy, int cz) const {
  return (ownerAlong(2, cz) * grid_.dims[1] + ownerAlong(1, cy)) * grid_.dims[0] + ownerAlong(0, cx);
}

int Decomposition::rankOfCell(std::uint32_t cell) const {
  const auto n = static_cast<std::uint32_t>(n_);
  return rankOfCell(static_cast<int>(cell % n), static_cast<int>(cell / n % n), static_cast<int>(cell / (n * n)));
}

std::array<int, 2> Decomposition::ownedRange(int rank, int axis) const {
  const int k = coordinates(rank)[static_cast<std::size_t>(axis)];
  const int p = grid_.dims[static_cast<std::size_t>(axis)];
  return {k * n_ / p, (k + 1) * n_ / p};
}

std::vector<std::uint32_t> Decomposition::haloCells(int rank, const LeesEdwardsBox& box, double list_radius) const {
  const int n = n_;
  const double width = box.length() / n, inv_width = 1.0 / width;
  // A particle binned in cell cx lies in [cx w, (cx + 1) w) up to rounding: widened by a hair, so that the
  // union of its stencils is a superset of every particle's.
  const double hair = 1e-9 * width;
  std::vector<char> in_halo(static_cast<std::size_t>(n) * n * n, 0);
  const auto [x0, x1] = ownedRange(rank, 0);
  const auto [y0, y1] = ownedRange(rank, 1);
  const auto [z0, z1] = ownedRange(rank, 2);
  for (int cz = z0; cz < z1; ++cz)
    for (int cy = y0; cy < y1; ++cy)
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy) {
          const int row_z = wrapCell(cz + dz, n), cy_raw = cy + dy, row_y = wrapCell(cy_raw, n);
          const int y_image = cy_raw >= n ? 1 : cy_raw < 0 ? -1 : 0;
          // The x-range of the whole row of own cells [x0, x1) at once: stencilX is monotone in x.
          const int first = NeighborList::stencilX(x0 * width - hair, y_image, box, list_radius, inv_width).first;
          const int last = NeighborList::stencilX(x1 * width + hair, y_image, box, list_radius, inv_width).second;
          for (int cx = first; cx <= std::min(last, first + n - 1); ++cx) {
            const auto cell = static_cast<std::uint32_t>((row_z * n + row_y) * n + wrapCell(cx, n));
            if (rankOfCell(cell) != rank) in_halo[cell] = 1;
          }
        }
  std::vector<std::uint32_t> halo;
  for (std::size_t c = 0; c < in_halo.size(); ++c)
    if (in_halo[c]) halo.push_back(static_cast<std::uint32_t>(c));
  return halo;
}

}  // namespace jamflow
