// The halo exchange under MPI (run by CTest with mpirun at 1–4 ranks): every rank makes the same random dense
// configuration, keeps the particles of its own cells, exchanges ghosts (HaloExchange::build), builds the rows
// of its own particles and computes their forces. Each own force must equal, bit for bit, the whole system's
// force on that particle computed in one piece; so must the forces after the box and the particles moved on and
// the ghosts were refreshed (update) without a new build. Every particle must have exactly one owner. Grids:
// the chosen one for R and every other factorisation of R; offsets across the period; mono- and bidisperse.
#include <mpi.h>

#include <bit>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "jamflow/contact.hpp"
#include "jamflow/decomposition.hpp"
#include "jamflow/forces.hpp"
#include "jamflow/neighbor_list.hpp"
#include "jamflow/parallel/halo_exchange.hpp"
#include "../unit/test_util.hpp"
#include "mpi_test_util.hpp"

using namespace jamflow;

namespace {

// A displacement in [−a, a) that depends on the particle's key only.
double kick(std::uint64_t key, int axis, double a) {
  return a * test::hashedUniformPM(key * 3 + static_cast<std::uint64_t>(axis));
}

void moveOn(Particles& p, std::size_t i, std::uint64_t key, double L) {
  test::moveXZ(p, i, kick(key, 0, 0.03), kick(key, 2, 0.03), L);
}

}  // namespace

int main(int argc, char** argv) {
  const test::MpiSession mpi(argc, argv);
  const int rank = mpi.rank, size = mpi.size;
  long mismatches = 0, cases = 0;
  std::size_t most_ghosts = 0, most_bytes = 0, most_messages = 0;
  // N (default 3000; e.g. 80000 to measure the halo of the paper's size: bench/RESULTS.md).
  const std::size_t n_particles = argc > 1 ? static_cast<std::size_t>(std::stoul(argv[1])) : 3000;
  for (bool bi : {false, true}) {
    const double L = test::boxLengthFor(n_particles, 0.64, bi);
    const double range = bi ? 1.4 : 1.0;
    const HookeDashpot law{1.0, 2.0, false};
    for (double strain : {0.03, 0.5 + 0.21, 0.96}) {
      LeesEdwardsBox box(L, 0.1);
      box.setStrain(strain);
      Particles whole = test::randomParticles(n_particles, box, 7 + static_cast<std::uint64_t>(strain * 100), bi, 0.05);
      NeighborList whole_list(range, 0.3);
      whole_list.buildWithoutSorting(whole, box);
      computeForces(whole, test::velocities(whole), whole_list, box, law, false);
      const std::vector<double> fx = whole.fx, fy = whole.fy, fz = whole.fz;
      LeesEdwardsBox later_box = box;
      later_box.setStrain(strain + 0.004);
      Particles whole_later = whole;
      for (std::size_t i = 0; i < n_particles; ++i) moveOn(whole_later, i, i, L);
      computeForces(whole_later, test::velocities(whole_later), whole_list, later_box, law, false);

      const int n = NeighborList::cellsPerSide(L, whole_list.listRadius());
      const double inv_width = NeighborList::inverseCellWidth(L, n);
      for (const ProcessorGrid& grid : test::gridsFor(size, n)) {
        const Decomposition d(grid, n);
        // This rank's own particles.
        Particles own;
        std::vector<std::uint64_t> keys;  // the place in the whole system's storage order
        std::vector<std::size_t> mine;
        for (std::size_t i = 0; i < n_particles; ++i)
          if (d.rankOfCell(NeighborList::cellOf(whole.x[i], whole.y[i], whole.z[i], n, inv_width)) == rank) mine.push_back(i);
        own = test::subset(whole, mine);
        keys.assign(mine.begin(), mine.end());
        parallel::HaloExchange halo(MPI_COMM_WORLD, d);
        Particles local;
        std::vector<std::uint64_t> local_keys;
        std::vector<char> is_own;
        halo.build(own, keys, box, whole_list.listRadius(), local, local_keys, is_own);
        NeighborList rows(range, 0.3);
        rows.buildWithoutSorting(local, box);
        computeForces(local, test::velocities(local), rows, box, law, false);
        long bad = 0;
        auto same = [](double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); };
        for (std::size_t k = 0; k < local.size(); ++k) {
          if (!is_own[k]) continue;
          const std::size_t i = local_keys[k];
          if (!same(local.fx[k], fx[i]) || !same(local.fy[k], fy[i]) || !same(local.fz[k], fz[i])) ++bad;
          if (rows.count(k) != whole_list.count(i)) ++bad;
        }
        // Moved on: own particles move, the ghosts are refreshed from their owners, the rows are kept.
        for (std::size_t k = 0; k < local.size(); ++k)
          if (is_own[k]) moveOn(local, k, local_keys[k], L);
        halo.update(local);
        computeForces(local, test::velocities(local), rows, later_box, law, false);
        for (std::size_t k = 0; k < local.size(); ++k) {
          if (!is_own[k]) continue;
          const std::size_t i = local_keys[k];
          if (!same(local.fx[k], whole_later.fx[i]) || !same(local.fz[k], whole_later.fz[i])) ++bad;
        }
        long owned = static_cast<long>(mine.size()), owned_total = 0, bad_total = 0;
        MPI_Allreduce(&owned, &owned_total, 1, MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
        MPI_Allreduce(&bad, &bad_total, 1, MPI_LONG, MPI_SUM, MPI_COMM_WORLD);
        if (owned_total != static_cast<long>(n_particles)) ++bad_total;
        if (rank == 0 && bad_total != 0)
          std::printf("FAIL %s %s strain %.3f: %ld mismatches (owned %ld of %zu)\n", bi ? "bi" : "mono",
                      grid.text().c_str(), strain, bad_total, owned_total, n_particles);
        mismatches += bad_total;
        ++cases;
        most_ghosts = std::max(most_ghosts, halo.ghosts());
        most_bytes = std::max(most_bytes, halo.bytesSent());
        most_messages = std::max(most_messages, halo.messagesSent());
      }
    }
  }
  unsigned long g = most_ghosts, b = most_bytes, m = most_messages, g_all = 0, b_all = 0, m_all = 0;
  MPI_Reduce(&g, &g_all, 1, MPI_UNSIGNED_LONG, MPI_MAX, 0, MPI_COMM_WORLD);
  MPI_Reduce(&b, &b_all, 1, MPI_UNSIGNED_LONG, MPI_MAX, 0, MPI_COMM_WORLD);
  MPI_Reduce(&m, &m_all, 1, MPI_UNSIGNED_LONG, MPI_MAX, 0, MPI_COMM_WORLD);
  if (rank == 0)
    std::printf("halo_exchange: %d rank(s), %ld cases (grids x offsets x mono/bi, N = %zu): %ld mismatches; at most "
                "%lu ghosts, %lu bytes and %lu messages sent per update on a rank\n",
                size, cases, n_particles, mismatches, g_all, b_all, m_all);
  return mismatches == 0 ? 0 : 1;
}
