// Domain decomposition geometry against brute force: the processor grid against every factorisation, the
// ownership tiling, and the halo against every pair within the list radius (and every row of the neighbour
// list) at offsets across the whole period, for grids that split each axis, including uneven splits.
#include "jamflow/decomposition.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <string>
#include <tuple>
#include <vector>

#include "jamflow/contact.hpp"
#include "jamflow/errors.hpp"
#include "jamflow/forces.hpp"
#include "jamflow/neighbor_list.hpp"
#include "test_util.hpp"

namespace jamflow {
namespace {

// Each particle's cell, by the neighbour list's binning rule.
std::vector<std::uint32_t> cellsOf(const Particles& p, int n, double inv_width) {
  std::vector<std::uint32_t> cell(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) cell[i] = NeighborList::cellOf(p.x[i], p.y[i], p.z[i], n, inv_width);
  return cell;
}

TEST(ProcessorGrid, ChoiceMinimisesTheHaloAmongAllFactorisations) {
  for (int n : {3, 5, 10, 31}) {
    for (int ranks = 1; ranks <= 64; ++ranks) {
      int best = 1 << 30;
      std::tuple<int, int> best_zy{0, 0};
      for (int px = 1; px <= ranks; ++px)
        for (int py = 1; py <= ranks; ++py)
          for (int pz = 1; pz <= ranks; ++pz)
            if (px * py * pz == ranks && px <= n && py <= n && pz <= n) {
              if (px + py + pz < best || (px + py + pz == best && std::tuple(pz, py) > best_zy)) {
                best = px + py + pz;
                best_zy = {pz, py};
              }
            }
      if (best == 1 << 30) {
        EXPECT_THROW(chooseProcessorGrid(ranks, n), InputError) << ranks << " ranks, n " << n;
        continue;
      }
      const ProcessorGrid g = chooseProcessorGrid(ranks, n);
      EXPECT_EQ(g.ranks(), ranks);
      EXPECT_EQ(g.dims[0] + g.dims[1] + g.dims[2], best) << ranks << " ranks: " << g.text();
      EXPECT_EQ(std::tuple(g.dims[2], g.dims[1]), best_zy) << ranks << " ranks: " << g.text();
    }
  }
  EXPECT_EQ(chooseProcessorGrid(1, 10).text(), "1x1x1");
  EXPECT_EQ(chooseProcessorGrid(2, 10).text(), "1x1x2");
  EXPECT_EQ(chooseProcessorGrid(4, 10).text(), "1x2x2");
  EXPECT_EQ(chooseProcessorGrid(8, 10).text(), "2x2x2");
  EXPECT_EQ(chooseProcessorGrid(12, 10).text(), "2x2x3");
  EXPECT_EQ(chooseProcessorGrid(7, 10).text(), "1x1x7");
  EXPECT_THROW(chooseProcessorGrid(7, 5), InputError);  // a prime above the cells per side
  EXPECT_THROW(chooseProcessorGrid(0, 5), InputError);
}

TEST(ProcessorGrid, ParseChecksShapeRanksAndCells) {
  EXPECT_EQ(parseProcessorGrid("2x1x2", 4, 10).text(), "2x1x2");
  EXPECT_EQ(parseProcessorGrid("3X1X1", 3, 10).text(), "3x1x1");
  for (const char* bad : {"2x2", "2x1x2x1", "2x1x", "x1x1", "0x1x4", "-1x1x1", "2*1*2", "2x1x2 ", "a"})
    EXPECT_THROW(parseProcessorGrid(bad, 4, 10), InputError) << bad;
  EXPECT_THROW(parseProcessorGrid("2x2x2", 4, 10), InputError);   // 8 ranks, not 4
  EXPECT_THROW(parseProcessorGrid("1x1x11", 11, 10), InputError); // more ranks than cells along z
}

TEST(Decomposition, EveryCellHasOneOwnerAndRangesTile) {
  for (const char* shape : {"1x1x1", "3x1x1", "1x4x1", "2x3x1", "3x2x2", "7x1x3"}) {
    const int n = 10;
    int ranks = 1;
    for (char c : std::string(shape)) ranks *= std::isdigit(c) ? c - '0' : 1;
    const Decomposition d(parseProcessorGrid(shape, ranks, n), n);
    std::vector<int> owned(static_cast<std::size_t>(ranks), 0);
    for (int cz = 0; cz < n; ++cz)
      for (int cy = 0; cy < n; ++cy)
        for (int cx = 0; cx < n; ++cx) {
          const int r = d.rankOfCell(cx, cy, cz);
          ASSERT_GE(r, 0);
          ASSERT_LT(r, ranks);
          ++owned[static_cast<std::size_t>(r)];
          for (int axis = 0; axis < 3; ++axis) {
            const auto [first, end] = d.ownedRange(r, axis);
            const int c = axis == 0 ? cx : axis == 1 ? cy : cz;
            EXPECT_TRUE(first <= c && c < end) << shape << " rank " << r;
          }
          EXPECT_EQ(d.rankOfCell(static_cast<std::uint32_t>((cz * n + cy) * n + cx)), r);
        }
    // Even splits: the sizes along an axis differ by at most one cell.
    const auto [lo, hi] = std::minmax_element(owned.begin(), owned.end());
    const ProcessorGrid& g = d.grid();
    const int most = ((n + g.dims[0] - 1) / g.dims[0]) * ((n + g.dims[1] - 1) / g.dims[1]) *
                     ((n + g.dims[2] - 1) / g.dims[2]);
    const int least = (n / g.dims[0]) * (n / g.dims[1]) * (n / g.dims[2]);
    EXPECT_LE(*hi, most) << shape;
    EXPECT_GE(*lo, least) << shape;
  }
}

// Every particle within r_list of a particle binned in a rank's cells is binned in that rank's cells or its halo,
// at offsets that put the sheared images at every alignment with the cells.
TEST(Decomposition, HaloHoldsEveryPartnerWithinTheListRadius) {
  const double r_list = 1.3;
  const std::size_t n_particles = 2500;
  const double L = test::boxLengthFor(n_particles, 0.64, false);  // 12.6: 9 cells of 1.40
  const int n = NeighborList::cellsPerSide(L, r_list);
  ASSERT_EQ(n, 9);
  const double width = L / n, inv_width = 1.0 / width;
  std::size_t pairs_checked = 0, across_sheared_face = 0;
  for (double strain : {0.0, 0.05, 0.111, 0.37, 0.5, 0.5 + 0.5 / n, 0.77, 0.999}) {
    LeesEdwardsBox box(L, 0.1);
    box.setStrain(strain);
    const Particles p = test::randomParticles(n_particles, box, 11 + static_cast<std::uint64_t>(strain * 1000), false, 0.0);
    const std::vector<std::uint32_t> cell = cellsOf(p, n, inv_width);
    // Every pair within the list radius (brute force), and the whole system's list at this offset: its rows
    // are what the ghosts must supply.
    std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;
    for (std::size_t i = 0; i < n_particles; ++i)
      for (std::size_t j = 0; j < n_particles; ++j) {
        if (j == i) continue;
        double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j], dvx = 0.0;
        box.minImage(dx, dy, dz, dvx);
        if (dx * dx + dy * dy + dz * dz >= r_list * r_list) continue;
        pairs.emplace_back(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j));
        if (std::abs(p.y[i] - p.y[j]) > 0.5 * L) ++across_sheared_face;
      }
    pairs_checked += pairs.size();
    NeighborList list(1.0, r_list - 1.0);
    list.buildWithoutSorting(p, box);
    for (std::size_t i = 0; i < n_particles; ++i)
      for (std::uint32_t k = 0; k < list.count(i); ++k)
        pairs.emplace_back(static_cast<std::uint32_t>(i), list.neighbor(i, k));
    for (const char* shape : {"1x1x1", "2x1x1", "1x2x1", "1x1x2", "3x1x1", "1x3x1", "2x2x1", "4x1x2", "3x3x1", "2x2x2",
                              "1x9x1", "9x1x1"}) {
      int ranks = 1;
      for (char c : std::string(shape)) ranks *= std::isdigit(c) ? c - '0' : 1;
      const Decomposition d(parseProcessorGrid(shape, ranks, n), n);
      std::vector<std::vector<char>> reach(static_cast<std::size_t>(ranks),
                                           std::vector<char>(static_cast<std::size_t>(n) * n * n, 0));
      for (int r = 0; r < ranks; ++r) {
        const std::vector<std::uint32_t> halo = d.haloCells(r, box, r_list);
        ASSERT_TRUE(std::is_sorted(halo.begin(), halo.end()));
        for (std::uint32_t c : halo) ASSERT_NE(d.rankOfCell(c), r) << "a halo cell is the rank's own";
        for (std::uint32_t c : halo) reach[static_cast<std::size_t>(r)][c] = 1;
        if (ranks == 1) {
          EXPECT_TRUE(halo.empty()) << "one rank: every stencil cell is its own";
        }
      }
      for (const auto& [i, j] : pairs) {
        const int r = d.rankOfCell(cell[i]);
        const bool covered = d.rankOfCell(cell[j]) == r || reach[static_cast<std::size_t>(r)][cell[j]] != 0;
        ASSERT_TRUE(covered) << shape << " strain " << strain << ": partner " << j << " of " << i
                             << " outside rank " << r << "'s cells and halo";
      }
    }
  }
  EXPECT_GT(pairs_checked, 100000u);
  EXPECT_GT(across_sheared_face, 1000u);  // the sheared faces are exercised
}

// The halo is no larger than it must be where the answer is known: splits along z or y only (x whole) need
// exactly the two neighbouring layers of n² cells; a split along x gains one extra cell per row across the
// sheared faces when the offset is not a whole number of cells.
TEST(Decomposition, HaloSizesOfSimpleGrids) {
  const double r_list = 1.3, L = 12.6;
  const int n = NeighborList::cellsPerSide(L, r_list);
  LeesEdwardsBox box(L, 0.1);
  box.setStrain(0.123);
  for (const char* shape : {"1x1x3", "1x3x1"}) {
    const Decomposition d(parseProcessorGrid(shape, 3, n), n);
    for (int r = 0; r < 3; ++r) EXPECT_EQ(d.haloCells(r, box, r_list).size(), static_cast<std::size_t>(2 * n * n)) << shape;
  }
  const Decomposition dx(parseProcessorGrid("3x1x1", 3, n), n);
  for (int r = 0; r < 3; ++r) {
    const std::size_t halo = dx.haloCells(r, box, r_list).size();
    // Own width 3 of 9: one column each side in every row (2 n² cells); in the rows across the two sheared y
    // faces the shifted range of 5 or 6 columns may miss the own ones: at most 4 more per z-row and face.
    EXPECT_GE(halo, static_cast<std::size_t>(2 * n * n)) << r;
    EXPECT_LE(halo, static_cast<std::size_t>(2 * n * n + 2 * 4 * n)) << r;
  }
}

// The design of docs/parallel.md at the core: a rank that holds its own particles and the ghosts of its halo
// (exact copies), stored in the global order, builds each own particle's row with the same partners in the
// same order as the whole system's list, so its forces are the same bits, at the build and after the box and
// the particles have moved on without a new build.
TEST(Decomposition, OwnRowsAndForcesOfEachRankEqualTheWholeSystems) {
  const std::size_t n_particles = 3000;
  const double L = test::boxLengthFor(n_particles, 0.64, false);
  const HookeDashpot law{1.0, 2.0, false};
  for (double strain : {0.03, 0.5 + 0.21, 0.96}) {
    LeesEdwardsBox box(L, 0.1);
    box.setStrain(strain);
    Particles p = test::randomParticles(n_particles, box, 99 + static_cast<std::uint64_t>(strain * 100), false, 0.05);
    NeighborList whole(1.0, 0.3);
    whole.buildWithoutSorting(p, box);
    const int n = NeighborList::cellsPerSide(L, whole.listRadius());
    const double inv_width = NeighborList::inverseCellWidth(L, n);
    const std::vector<std::uint32_t> cell = cellsOf(p, n, inv_width);
    const LeesEdwardsBox build_box = box;
    // Later: the offset has moved and every particle by up to a tenth of the skin (no rebuild due).
    LeesEdwardsBox later_box = box;
    later_box.setStrain(strain + 0.004);
    Particles later = p;
    std::mt19937_64 rng(5);
    for (std::size_t i = 0; i < n_particles; ++i) {
      later.x[i] += 0.03 * test::uniformPM(rng);
      later.z[i] += 0.03 * test::uniformPM(rng);
      later.x[i] -= L * std::floor(later.x[i] / L);
      later.z[i] -= L * std::floor(later.z[i] / L);
    }
    computeForces(p, test::velocities(p), whole, build_box, law, false);
    const std::vector<double> fx_build = p.fx, fz_build = p.fz;
    computeForces(later, test::velocities(later), whole, later_box, law, false);
    const std::vector<double> fx_later = later.fx, fy_later = later.fy;
    for (const char* shape : {"2x1x1", "1x2x1", "1x1x3", "2x2x1", "3x1x2"}) {
      int ranks = 1;
      for (char c : std::string(shape)) ranks *= std::isdigit(c) ? c - '0' : 1;
      const Decomposition d(parseProcessorGrid(shape, ranks, n), n);
      std::size_t own_total = 0;
      for (int r = 0; r < ranks; ++r) {
        std::vector<char> held(static_cast<std::size_t>(n) * n * n, 0);
        for (std::uint32_t c : d.haloCells(r, build_box, whole.listRadius())) held[c] = 1;
        // Own and ghost particles, in the global order (here the whole system's storage order).
        std::vector<std::uint32_t> local;
        for (std::size_t i = 0; i < n_particles; ++i)
          if (d.rankOfCell(cell[i]) == r || held[cell[i]]) local.push_back(static_cast<std::uint32_t>(i));
        Particles mine = test::subset(p, local);
        NeighborList rows(1.0, 0.3);
        rows.buildWithoutSorting(mine, build_box);
        computeForces(mine, test::velocities(mine), rows, build_box, law, false);
        Particles mine_later = test::subset(later, local);
        computeForces(mine_later, test::velocities(mine_later), rows, later_box, law, false);
        for (std::size_t k = 0; k < local.size(); ++k) {
          const std::size_t i = local[k];
          if (d.rankOfCell(cell[i]) != r) continue;  // a ghost: its row is not this rank's
          ++own_total;
          ASSERT_EQ(rows.count(k), whole.count(i)) << shape << " rank " << r;
          for (std::uint32_t e = 0; e < rows.count(k); ++e)
            ASSERT_EQ(local[rows.neighbor(k, e)], whole.neighbor(i, e)) << shape << ": row order";
          ASSERT_EQ(std::bit_cast<std::uint64_t>(mine.fx[k]), std::bit_cast<std::uint64_t>(fx_build[i])) << shape;
          ASSERT_EQ(std::bit_cast<std::uint64_t>(mine.fz[k]), std::bit_cast<std::uint64_t>(fz_build[i])) << shape;
          ASSERT_EQ(std::bit_cast<std::uint64_t>(mine_later.fx[k]), std::bit_cast<std::uint64_t>(fx_later[i]))
              << shape << ": after the box moved on";
          ASSERT_EQ(std::bit_cast<std::uint64_t>(mine_later.fy[k]), std::bit_cast<std::uint64_t>(fy_later[i]));
        }
      }
      EXPECT_EQ(own_total, n_particles) << shape << ": every particle has one owner";
    }
  }
}

}  // namespace
}  // namespace jamflow
