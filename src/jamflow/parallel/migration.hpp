// Migration at a list build, over MPI: every particle goes to the rank that owns its new cell, and gets its new
// key, its place in the global storage order (docs/parallel.md, item 1).
//   The single-process build sorts the particles by cell, stably (a counting sort of the old storage order):
//     new order = sort by (cell, old place), cells in their storage order (NeighborList::storageCell).
//   Here each rank receives the particles of its cells (all of each cell: a cell has one owner), sorts them by
//   (cell, old key) and numbers them key = cell · 2^32 + rank within the cell. The keys are not dense, but
//   they order the particles exactly as the single process stores them, whatever R is.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <vector>

#include "jamflow/box.hpp"
#include "jamflow/decomposition.hpp"
#include "jamflow/particles.hpp"

namespace jamflow::parallel {

// Moves every particle of `own` (all its arrays, with its key) to the owner of its cell, then sorts each rank's
// particles into the new global order and rewrites `keys`. Collective over `comm`.
void migrate(MPI_Comm comm, const Decomposition& decomposition, const LeesEdwardsBox& box, Particles& own,
             std::vector<std::uint64_t>& keys);

}  // namespace jamflow::parallel
