// Domain decomposition of the box over R ranks (the geometry; the MPI exchange builds on it).
//   The neighbour list's cell grid (n = floor(L / r_list) cells per side, NeighborList::cellsPerSide) is split
//   into a processor grid px × py × pz = R: rank (kx, ky, kz), number (kz py + ky) px + kx, owns the cells
//   c_d in [⌊k_d n / p_d⌋, ⌊(k_d + 1) n / p_d⌋) along each axis d, whole cells only.
//   The grid minimises px + py + pz, i.e. the halo surface of equal sub-boxes, 2 n² (px + py + pz) / R cells
//   per rank; ties are split along z first, then y, then x.
//   A rank's halo is the set of cells outside its own that the list stencils of its cells reach: the 3 × 3 × 3
//   neighbours, with the rows across the sheared y faces shifted by ∓Δ (NeighborList::stencilX, over the
//   whole x-extent of each cell). Particles are owned by the rank of the cell they were binned in at the last
//   list build, so nothing migrates between builds; the halo, and so the set of ghosts, is fixed until the next.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "jamflow/box.hpp"

namespace jamflow {

struct ProcessorGrid {
  std::array<int, 3> dims{1, 1, 1};  // px, py, pz
  int ranks() const { return dims[0] * dims[1] * dims[2]; }
  std::string text() const;  // "2x1x2"
};

// The grid for R ranks on n cells per side; InputError if R cannot be split with at most n ranks per axis.
ProcessorGrid chooseProcessorGrid(int ranks, int cells_per_side);
// "PXxPYxPZ" as given by --grid, checked against R and n; InputError naming what is wrong.
ProcessorGrid parseProcessorGrid(const std::string& text, int ranks, int cells_per_side);

class Decomposition {
 public:
  Decomposition(ProcessorGrid grid, int cells_per_side);

  const ProcessorGrid& grid() const { return grid_; }
  int cellsPerSide() const { return n_; }
  // Cell (cx, cy, cz), 0 ≤ c < n, has linear index (cz n + cy) n + cx, as NeighborList::cellOf gives it (the
  // list's storage order of the cells may differ: NeighborList::storageCell).
  int rankOfCell(int cx, int cy, int cz) const;
  int rankOfCell(std::uint32_t cell) const;
  // The rank's own cells along axis d: [first, end).
  std::array<int, 2> ownedRange(int rank, int axis) const;
  // The halo of `rank` at the box's current offset for list radius r_list: linear cell indices, ascending.
  std::vector<std::uint32_t> haloCells(int rank, const LeesEdwardsBox& box, double list_radius) const;

 private:
  std::array<int, 3> coordinates(int rank) const;
  int ownerAlong(int axis, int c) const { return owner_[axis][static_cast<std::size_t>(c)]; }
  ProcessorGrid grid_;
  int n_;
  std::array<std::vector<int>, 3> owner_;  // per axis: the grid coordinate owning each cell layer
};

}  // namespace jamflow
