// NeighborList vs brute force: every pair closer than listRadius is listed, for both partners, exactly once,
// and nothing farther is listed; at many strains (offset near 0, L/2, L), with particles on the box faces, for
// small boxes (3 and 4 cells per side), with and without the spatial sort; and the rebuild rule keeps the list
// complete while a sheared system steps.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <set>
#include <vector>

#include "jamflow/config.hpp"
#include "jamflow/errors.hpp"
#include "jamflow/neighbor_list.hpp"
#include "jamflow/system.hpp"
#include "test_util.hpp"

namespace jamflow {
namespace {

using test::uniform01;

// Puts some particles exactly on the faces and corners of the box (y = 0, y just below L, x = 0, ...).
void placeOnFaces(Particles& p, double L, std::mt19937_64& rng) {
  const double below_L = std::nextafter(L, 0.0);
  const double faces[] = {0.0, below_L, 1e-300, L - 1e-12};
  std::size_t k = 0;
  for (double fy : faces)
    for (int t = 0; t < 12 && k < p.size(); ++t, ++k) {
      p.y[k] = fy;
      p.x[k] = t % 3 == 0 ? (t % 2 ? 0.0 : below_L) : uniform01(rng) * L;
      p.z[k] = t % 4 == 1 ? below_L : (t % 4 == 2 ? 0.0 : uniform01(rng) * L);
    }
}

// Returns a description of the first discrepancy, or "" when the list is exact.
std::string compareWithBruteForce(const NeighborList& nl, const Particles& p, const LeesEdwardsBox& box,
                                  std::size_t* listed_pairs, std::size_t* crossing_pairs) {
  const std::size_t n = p.size();
  const double rl2 = nl.listRadius() * nl.listRadius();
  std::size_t total = 0, crossing = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::set<std::uint32_t> listed;
    for (std::uint32_t k = 0; k < nl.count(i); ++k) {
      const std::uint32_t j = nl.neighbor(i, k);
      if (j >= n) return "index out of range";
      if (j == i) return "particle lists itself: " + std::to_string(i);
      if (!listed.insert(j).second) return "duplicate " + std::to_string(j) + " in the list of " + std::to_string(i);
    }
    std::set<std::uint32_t> expected;
    for (std::size_t j = 0; j < n; ++j) {
      if (j == i) continue;
      double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
      const int c = box.minImage(dx, dy, dz);
      if (dx * dx + dy * dy + dz * dz < rl2) {
        expected.insert(static_cast<std::uint32_t>(j));
        if (c != 0) ++crossing;
      }
    }
    if (listed != expected) {
      for (auto j : expected)
        if (!listed.count(j)) {
          double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
          box.minImage(dx, dy, dz);
          return "pair (" + std::to_string(i) + ", " + std::to_string(j) + ") at distance " +
                 std::to_string(std::sqrt(dx * dx + dy * dy + dz * dz)) + " missing; y_i = " + std::to_string(p.y[i]) +
                 ", y_j = " + std::to_string(p.y[j]);
        }
      return "list of " + std::to_string(i) + " holds a pair beyond the list radius";
    }
    total += listed.size();
  }
  // Symmetry follows from both directions being checked against the (symmetric) brute-force set.
  *listed_pairs = total / 2;
  *crossing_pairs = crossing / 2;
  return "";
}

TEST(NeighborList, EqualsBruteForceAtManyStrains) {
  const std::size_t n = 1200;
  const double L = test::boxLengthFor(n, 0.6, true);
  LeesEdwardsBox box(L, 0.1);
  Particles p = test::randomParticles(n, box, 3, true, 0.0);
  std::mt19937_64 rng(4);
  placeOnFaces(p, L, rng);
  const double half = 0.5;
  std::vector<double> strains = {0.0,         1e-15,       1e-9,         half - 1e-12, half, half + 1e-12,
                                 1.0 - 1e-15, 1.0 - 1e-12, 1.0,          -half,        -1e-12, 0.5 / L,
                                 1.0 - 0.5 / L, 2.0 + half, 1.0 / 3.0};
  for (int k = 0; k < 25; ++k) strains.push_back(uniform01(rng) * 3.0 - 1.0);
  std::size_t min_crossing = std::numeric_limits<std::size_t>::max();
  for (double strain : strains) {
    box.setStrain(strain);
    NeighborList nl(1.4, 0.3);
    nl.buildWithoutSorting(p, box);
    std::size_t pairs = 0, crossing = 0;
    const std::string err = compareWithBruteForce(nl, p, box, &pairs, &crossing);
    ASSERT_EQ(err, "") << "strain " << strain << " offset " << box.offset();
    EXPECT_GT(pairs, 5000u);
    min_crossing = std::min(min_crossing, crossing);
  }
  EXPECT_GT(min_crossing, 100u) << "the y boundary must carry many listed pairs";
}

// Tiny boxes where the 27-cell stencil wraps onto few cells (3 and 4 cells per side): no duplicates.
TEST(NeighborList, EqualsBruteForceInSmallBoxes) {
  for (double L : {3.95, 4.0, 5.3, 6.9}) {
    const std::size_t n = static_cast<std::size_t>(0.55 * L * L * L * 6.0 / 3.14159265);
    LeesEdwardsBox box(L, 0.1);
    Particles p = test::randomParticles(n, box, static_cast<std::uint64_t>(L * 100), false, 0.0);
    std::mt19937_64 rng(8);
    placeOnFaces(p, L, rng);
    for (double strain : {0.0, 0.1, 0.5, 0.5 + 1e-12, 0.77, 1.0 - 1e-14}) {
      box.setStrain(strain);
      NeighborList nl(1.0, 0.3);
      nl.buildWithoutSorting(p, box);
      std::size_t pairs = 0, crossing = 0;
      const std::string err = compareWithBruteForce(nl, p, box, &pairs, &crossing);
      ASSERT_EQ(err, "") << "L " << L << " strain " << strain;
      EXPECT_GT(pairs, n);
    }
  }
  // Below 3 cells the list refuses.
  LeesEdwardsBox small(3.8, 0.0);
  Particles p = test::randomParticles(20, small, 1, false, 0.0);
  NeighborList nl(1.0, 0.3);
  EXPECT_THROW(nl.buildWithoutSorting(p, small), InputError);
}

// build() reorders the particles by cell; the list must still equal brute force, and the reordering must be a
// permutation that carries every per-particle array along (checked through the ids).
TEST(NeighborList, BuildWithSortingPermutesConsistently) {
  const std::size_t n = 900;
  const double L = test::boxLengthFor(n, 0.6, false);
  LeesEdwardsBox box(L, 0.1);
  box.setStrain(0.31);
  Particles p = test::randomParticles(n, box, 21, false, 0.1);
  for (std::size_t i = 0; i < n; ++i) p.dx_na[i] = static_cast<double>(i) * 0.5;  // marker
  const Particles before = p;
  NeighborList nl(1.0, 0.3);
  nl.build(p, box);
  std::size_t pairs = 0, crossing = 0;
  ASSERT_EQ(compareWithBruteForce(nl, p, box, &pairs, &crossing), "");
  std::vector<int> seen(n, 0);
  bool moved = false;
  for (std::size_t k = 0; k < n; ++k) {
    const auto id = static_cast<std::size_t>(p.id[k]);
    ASSERT_LT(id, n);
    ++seen[id];
    if (id != k) moved = true;
    EXPECT_EQ(p.x[k], before.x[id]);
    EXPECT_EQ(p.y[k], before.y[id]);
    EXPECT_EQ(p.vz[k], before.vz[id]);
    EXPECT_EQ(p.radius[k], before.radius[id]);
    EXPECT_EQ(p.dx_na[k], 0.5 * static_cast<double>(id));
  }
  EXPECT_TRUE(moved);
  for (int s : seen) EXPECT_EQ(s, 1);
  // Sorted: storage order follows cells, so consecutive particles are close in z (the slowest cell index).
  const double w = L / std::floor(L / nl.listRadius());
  for (std::size_t k = 1; k < n; ++k) EXPECT_GE(std::floor(p.z[k] / w), std::floor(p.z[k - 1] / w));
}

// Large boxes (n² > kUntiledLayerCells cells per layer) store the cells in y-tiles: the list must still equal
// brute force across the tile edges and the sheared faces, and the storage order must follow the tiles (tile,
// then z, then y, then x), each key computed here from the positions and the documented rule.
TEST(NeighborList, TiledStorageOrderEqualsBruteForce) {
  EXPECT_EQ(NeighborList::tiles(39), 1);
  EXPECT_EQ(NeighborList::tiles(40), 3);  // 1600 cells per layer, at most 768 per tile layer
  EXPECT_EQ(NeighborList::tiles(78), 8);
  const double L = 60.0;
  const std::size_t n = 3000;  // dilute: brute force stays cheap in a box of 46 cells per side
  LeesEdwardsBox box(L, 0.1);
  Particles p = test::randomParticles(n, box, 5, false, 0.1);
  std::mt19937_64 rng(6);
  placeOnFaces(p, L, rng);
  NeighborList nl(1.0, 0.3);
  const int cells = NeighborList::cellsPerSide(L, nl.listRadius());
  ASSERT_EQ(cells, 46);
  const int tiles = NeighborList::tiles(cells);
  ASSERT_EQ(tiles, 3);
  const double w = L / cells;
  auto key = [&](std::size_t k) {
    const int cx = std::min(static_cast<int>(p.x[k] / w), cells - 1);
    const int cy = std::min(static_cast<int>(p.y[k] / w), cells - 1);
    const int cz = std::min(static_cast<int>(p.z[k] / w), cells - 1);
    int tile = 0;
    while (cy >= (tile + 1) * cells / tiles) ++tile;
    return std::array<int, 4>{tile, cz, cy, cx};
  };
  for (double strain : {0.0, 0.37, 0.5 + 1e-12, 0.93}) {
    box.setStrain(strain);
    nl.build(p, box);
    std::size_t pairs = 0, crossing = 0;
    ASSERT_EQ(compareWithBruteForce(nl, p, box, &pairs, &crossing), "") << "strain " << strain;
    EXPECT_GT(pairs, 100u);
    EXPECT_GT(crossing, 0u) << "pairs across the sheared y faces";
    std::size_t tile_edges = 0;
    for (std::size_t k = 1; k < n; ++k) {
      ASSERT_LE(key(k - 1), key(k)) << "particle " << k << " at strain " << strain;
      if (key(k - 1)[0] != key(k)[0]) ++tile_edges;
    }
    EXPECT_EQ(tile_edges, 2u);
    nl.buildWithoutSorting(p, box);
    ASSERT_EQ(compareWithBruteForce(nl, p, box, &pairs, &crossing), "") << "unsorted, strain " << strain;
  }
}

// A copy is a list of its own: re-partitioning it leaves the original's rows alone, and it stays valid after
// the original is gone (a System copied for a comparison or a domain holds such copies).
TEST(NeighborList, CopyOwnsItsRows) {
  const std::size_t n = 900;
  const double L = test::boxLengthFor(n, 0.6, false);
  LeesEdwardsBox box(L, 0.1);
  Particles p = test::randomParticles(n, box, 5, false, 0.1);
  auto original = std::make_unique<NeighborList>(1.0, 0.3);
  original->build(p, box);
  auto rows = [](const NeighborList& nl) {
    std::vector<std::uint32_t> r;
    for (std::size_t i = 0; i < nl.size(); ++i)
      for (std::uint32_t k = 0; k < nl.count(i); ++k) r.push_back(nl.neighbor(i, k));
    return r;
  };
  const std::vector<std::uint32_t> before = rows(*original);
  NeighborList copy = *original;
  std::vector<KernelParticle> packed(n);
  for (std::size_t i = 0; i < n; ++i) packed[i] = {p.x[i], p.y[i], p.z[i], p.radius[i], 0.0, 0.0, 0.0, 0.0};
  copy.partitionNear(packed.data(), box);  // reorders the copy's rows (near partners first)
  EXPECT_EQ(rows(*original), before);
  const std::vector<std::uint32_t> partitioned = rows(copy);
  EXPECT_NE(partitioned, before);  // the partition did reorder something
  original.reset();
  EXPECT_EQ(rows(copy), partitioned);
}

TEST(NeighborList, RebuildCriterion) {
  LeesEdwardsBox box(10.0, 0.1);
  NeighborList nl(1.0, 0.3);
  Particles p = test::randomParticles(50, box, 1, false, 0.0);
  box.setStrain(0.2);
  nl.buildWithoutSorting(p, box);
  EXPECT_EQ(nl.buildStrain(), 0.2);
  EXPECT_EQ(nl.builds(), 1u);
  // 2 |δr| + Δγ r_list > skin: 2·0.14 = 0.28 < 0.3; 2·0.151 > 0.3.
  EXPECT_FALSE(nl.needsRebuild(0.14 * 0.14, box));
  EXPECT_TRUE(nl.needsRebuild(0.151 * 0.151, box));
  box.setStrain(0.2 + 0.2 / 1.3 * 0.99);  // Δγ r_list = 0.198
  EXPECT_FALSE(nl.needsRebuild(0.05 * 0.05, box));
  EXPECT_TRUE(nl.needsRebuild(0.052 * 0.052, box));
}

// While a sheared system with large velocity fluctuations steps, the list held by System must always contain every
// touching pair: forces over it equal the O(N²) reference at the same state.
TEST(NeighborList, StaysCompleteWhileSteppingUnderShear) {
  Config cfg;
  cfg.n = 400;
  cfg.phi = 0.62;
  cfg.rate = 0.2;
  cfg.dt = 0.02;
  cfg.dispersity = "bi";
  System sys(cfg);
  // Random overlapping positions: the first steps push particles apart fast (many rebuilds); no FIRE needed.
  Particles& p = sys.particles();
  std::mt19937_64 rng(6);
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.x[i] = test::uniform01(rng) * sys.box().length();
    p.y[i] = test::uniform01(rng) * sys.box().length();
    p.z[i] = test::uniform01(rng) * sys.box().length();
  }
  sys.setUniformShearVelocities();
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.vx[i] += 0.3 * test::uniformPM(rng);
    p.vy[i] += 0.3 * test::uniformPM(rng);
    p.vz[i] += 0.3 * test::uniformPM(rng);
  }
  sys.evaluateForces(false);
  const std::size_t builds0 = sys.neighborList().builds();
  std::vector<double> rx, ry, rz;
  for (int s = 1; s <= 400; ++s) {
    sys.step(false);
    if (s % 5 != 0) continue;
    const ContactMeasures ref = referenceForces(p, test::velocities(p), sys.box(), sys.law(), rx, ry, rz);
    const ContactMeasures fast = computeForces(p, test::velocities(p), sys.neighborList(), sys.box(), sys.law(), true);
    ASSERT_EQ(fast.contacts, ref.contacts) << "step " << s;
    const double scale = std::max(test::maxAbs(rx), 1e-3);
    for (std::size_t i = 0; i < p.size(); ++i) ASSERT_NEAR(p.fx[i], rx[i], 1e-12 * scale) << "step " << s;
  }
  EXPECT_GT(sys.neighborList().builds() - builds0, 10u);
}

// The near prefix (two-level list) must hold every pair closer than 2 R_max at every step, between partitions
// too, and be shorter than the full rows (so the kernel skips pairs).
TEST(NeighborList, NearPrefixHoldsEveryContactBetweenPartitions) {
  Config cfg;
  cfg.n = 2000;
  cfg.phi = 0.639;
  cfg.rate = 0.05;
  cfg.dt = 0.02;
  System sys(cfg);
  sys.initialiseRandom(11, true);
  const Particles& p = sys.particles();
  const NeighborList& nl = sys.neighborList();
  const double range = nl.nearRadius() - nl.nearSkin();  // 2 R_max
  std::size_t near_total = 0, full_total = 0, partitions = 0;
  double last_travel = 0.0;
  for (int s = 1; s <= 600; ++s) {
    sys.step(false);
    if (nl.nearFilter().travel < last_travel) ++partitions;
    last_travel = nl.nearFilter().travel;
    if (s % 3 != 0) continue;
    ASSERT_TRUE(nl.nearValid());
    for (std::size_t i = 0; i < p.size(); ++i) {
      const std::uint32_t* near = nl.laneNearCounts(i / NeighborList::kLanes);
      const std::uint32_t nn = near[i % NeighborList::kLanes];
      ASSERT_LE(nn, nl.count(i));
      near_total += nn;
      full_total += nl.count(i);
      std::set<std::uint32_t> in_near;
      for (std::uint32_t k = 0; k < nn; ++k) in_near.insert(nl.neighbor(i, k));
      for (std::uint32_t k = 0; k < nl.count(i); ++k) {
        const std::uint32_t j = nl.neighbor(i, k);
        double dx = p.x[i] - p.x[j], dy = p.y[i] - p.y[j], dz = p.z[i] - p.z[j];
        sys.box().minImage(dx, dy, dz);
        if (dx * dx + dy * dy + dz * dz < range * range) {
          ASSERT_TRUE(in_near.count(j)) << "step " << s << " pair " << i << "," << j;
        }
      }
    }
  }
  EXPECT_GT(partitions, 5u);
  EXPECT_LT(static_cast<double>(near_total), 0.85 * static_cast<double>(full_total));
}

}  // namespace
}  // namespace jamflow
