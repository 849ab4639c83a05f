// Migration and keys at list builds under MPI (run by CTest with mpirun at 1–4 ranks): the particles are split
// over the ranks by cell, then several rounds of "move, build" follow. In one process that is NeighborList::build
// (a stable counting sort by cell of the old storage order); over ranks it is parallel::migrate. After every
// build the particles gathered in key order must be the single process's storage, particle for particle, with
// every array bit for bit. Grids: the chosen one for R and every other factorisation of R. Two boxes: a dense one
// (10 cells per side) and a dilute one of 41 cells per side, whose cells are stored in y-tiles.
#include <mpi.h>

#include <bit>
#include <cstdint>
#include <cstdio>
#include <numeric>
#include <vector>

#include "jamflow/decomposition.hpp"
#include "jamflow/neighbor_list.hpp"
#include "jamflow/parallel/migration.hpp"
#include "../unit/test_util.hpp"
#include "mpi_test_util.hpp"

using namespace jamflow;

namespace {

// A displacement in [−a, a) that depends on the particle's id and the round only.
double kick(std::int64_t id, int round, int axis, double a) {
  return a * test::hashedUniformPM(static_cast<std::uint64_t>(id) * 7 + static_cast<std::uint64_t>(round * 3 + axis));
}

void moveAll(Particles& p, int round, double L) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    test::moveXZ(p, i, kick(p.id[i], round, 0, 0.4), kick(p.id[i], round, 2, 0.4), L);
    p.dx_na[i] += 1.0;  // some other array, carried along
  }
}

}  // namespace

int main(int argc, char** argv) {
  const test::MpiSession mpi(argc, argv);
  const int rank = mpi.rank, size = mpi.size;
  const std::size_t n_particles = 3000;
  const int rounds = 4;
  long mismatches = 0, cases = 0;
  // φ = 0.01 (a dilute box of 41 cells per side): the storage order's y-tiles (NeighborList::storageCell).
  for (const double phi : {0.64, 0.01}) {
    const double L = test::boxLengthFor(n_particles, phi, false);
    LeesEdwardsBox box(L, 0.1);
    box.setStrain(0.3);
    const Particles start = test::randomParticles(n_particles, box, 21, false, 0.05);
    // The single process: build (sort), move, build, ...
    std::vector<Particles> reference;
    {
      Particles p = start;
      for (int b = 0; b < rounds; ++b) {
        NeighborList list(1.0, 0.3);
        list.build(p, box);
        reference.push_back(p);
        moveAll(p, b, L);
      }
    }
    const int n = NeighborList::cellsPerSide(L, 1.3);
    if (phi < 0.1 && NeighborList::tiles(n) < 2) {
      if (rank == 0) std::printf("FAIL phi %g: %d cells per side, not tiled\n", phi, n);
      ++mismatches;
    }
    for (const ProcessorGrid& grid : test::gridsFor(size, n)) {
      const Decomposition d(grid, n);
      // Start: rank 0 holds everything, in storage (= key) order; the first migration spreads it.
      Particles own;
      std::vector<std::uint64_t> keys;
      if (rank == 0) {
        own = start;
        keys.resize(n_particles);
        std::iota(keys.begin(), keys.end(), std::uint64_t{0});
      }
      for (int b = 0; b < rounds; ++b) {
        parallel::migrate(MPI_COMM_WORLD, d, box, own, keys);
        long bad = 0;
        const double inv_width = NeighborList::inverseCellWidth(L, n);
        for (std::size_t i = 0; i < own.size(); ++i)
          if (d.rankOfCell(NeighborList::cellOf(own.x[i], own.y[i], own.z[i], n, inv_width)) != rank) ++bad;
        // Gather (key, id, x, dx_na) to rank 0 and put them in key order.
        const int mine = static_cast<int>(own.size());
        std::vector<int> counts(static_cast<std::size_t>(size)), displs(static_cast<std::size_t>(size), 0);
        MPI_Gather(&mine, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
        std::vector<double> record(own.size() * 4);
        for (std::size_t i = 0; i < own.size(); ++i) {
          record[4 * i] = std::bit_cast<double>(keys[i]);
          record[4 * i + 1] = std::bit_cast<double>(own.id[i]);
          record[4 * i + 2] = own.x[i];
          record[4 * i + 3] = own.dx_na[i];
        }
        std::vector<int> rcounts(static_cast<std::size_t>(size));
        for (int q = 0; q < size; ++q) rcounts[static_cast<std::size_t>(q)] = counts[static_cast<std::size_t>(q)] * 4;
        for (int q = 1; q < size; ++q)
          displs[static_cast<std::size_t>(q)] = displs[static_cast<std::size_t>(q - 1)] + rcounts[static_cast<std::size_t>(q - 1)];
        std::vector<double> all(rank == 0 ? n_particles * 4 : 0);
        MPI_Gatherv(record.data(), mine * 4, MPI_DOUBLE, all.data(), rcounts.data(), displs.data(), MPI_DOUBLE, 0,
                    MPI_COMM_WORLD);
        if (rank == 0) {
          const long total = std::accumulate(counts.begin(), counts.end(), 0L);
          if (total != static_cast<long>(n_particles)) ++bad;
          std::vector<std::size_t> order(n_particles);
          std::iota(order.begin(), order.end(), std::size_t{0});
          std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t c) {
            return std::bit_cast<std::uint64_t>(all[4 * a]) < std::bit_cast<std::uint64_t>(all[4 * c]);
          });
          const Particles& ref = reference[static_cast<std::size_t>(b)];
          for (std::size_t k = 0; k < n_particles; ++k) {
            const double* r = &all[4 * order[k]];
            if (std::bit_cast<std::int64_t>(r[1]) != ref.id[k] || std::bit_cast<std::uint64_t>(r[2]) != std::bit_cast<std::uint64_t>(ref.x[k]) ||
                r[3] != ref.dx_na[k])
              ++bad;
          }
        }
        long bad_total = 0;
        MPI_Allreduce(&bad, &bad_total, 1, MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
        if (rank == 0 && bad_total)
          std::printf("FAIL %s build %d: %ld mismatches\n", grid.text().c_str(), b, bad_total);
        mismatches += bad_total;
        ++cases;
        moveAll(own, b, L);
      }
    }
  }
  if (rank == 0)
    std::printf("migration: %d rank(s), %ld builds (grids x %d rounds, N = %zu): %ld mismatches against the single "
                "process's storage order\n",
                size, cases, rounds, n_particles, mismatches);
  return mismatches == 0 ? 0 : 1;
}
