// NeighborList: cell list + full Verlet list (every pair stored for both partners) with a skin.
//   list radius    r_list = 2 R_max + skin
//   rebuild when   2 max_i |δr_i^nl| + (γ − γ_build) r_list > skin
// where δr^nl is the nonaffine displacement since the build (the particle's own affine drift, which grows
// with y, does not count; neither does a boundary crossing). A pair's separation changes between builds by
// (δr_i − δr_j) + (γ − γ_build) dy_ij e_x, with |dy_ij| ≤ r_list for listed and nearly-listed pairs.
// At each build the particles are counting-sorted by cell (spatial sort), in the storage order of the cells:
//   y-tiles of whole rows, tile by tile; within a tile z, then y, then x (x fastest),
//   T = 1 for n² ≤ kUntiledLayerCells (plain z-y-x order, n ≤ 39), else T = ceil(n² / kTileCells),
//   tile k holding the rows cy ∈ [k n / T, (k + 1) n / T).
// A particle's partners then lie within about one tile layer (n²/T cells) of it in storage order, which keeps
// the force kernel's partner records in cache at large N (bench/RESULTS.md). Then each particle's neighbours
// are gathered from the 27-cell stencil; for rows that wrap in y the stencil's x-range is shifted by ∓Δ
// (the Lees–Edwards offset) per particle, so no extra rebuild is needed when the offset moves.
// Near prefix (two-level list): each lane's entries are kept partitioned, partners closer than
//   r_near = 2 R_max + near_skin (near_skin = skin / 4) first, and the force kernel stops at the near count.
//   The partition is redone when 2 Σ_steps max_i |Δr_i| + (γ − γ_filter) r_list > near_skin (Δr_i the
//   nonaffine displacement of one step; by the triangle inequality Σ max bounds every particle's displacement
//   since the partition), and at every build. Until the first partition the near prefix is the whole row.
//   Where partitions would come less than kMinPartitionSteps steps apart (high rates), the prefix is switched
//   off (whole rows) until the next build. Skipped entries contribute exactly zero, but the partition reorders
//   rows, so its history fixes the summation order: the near state is part of the checkpoint.
// Storage (sliced ELL): particles in groups of W = simd::kKernelLanes consecutive (spatially sorted) rows;
// group g holds depth_g = max count in the group columns of W entries, column k = every lane's k-th neighbour
// (a lane past its count repeats its own index, which the kernel masks). The kernel treats W particles per
// vector, one column per iteration. Each thread fills its (static) share of the groups into its own slab, so
// no per-particle fixed-stride copy exists (at N = 1e6 that copy was ~100 MB). Checkpoints hold the list as
// fixed-stride rows ("ELL": count, stride, rows padded with 0), streamed row by row from this storage.
#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include "jamflow/box.hpp"
#include "jamflow/particles.hpp"
#include "jamflow/simd.hpp"
#include "jamflow/work_split.hpp"

namespace jamflow {

class NeighborList {
 public:
  NeighborList() = default;
  NeighborList(double interaction_range, double skin) : range_(interaction_range), skin_(skin) {}

  double listRadius() const { return range_ + skin_; }
  // The cell grid of a build: floor(L / r_list) cells per side (InputError below 3), each L / n wide.
  static int cellsPerSide(double box_length, double list_radius);
  // The cell of a position in [0, L)^3 (index (cz n + cy) n + cx; the last layer also takes x = L exactly).
  static std::uint32_t cellOf(double x, double y, double z, int n, double inv_width);
  // The inv_width of a build's binning, 1 / (L / n): whoever bins as the list does (the ranks of a decomposition)
  // must use these bits (n / L can differ in the last one and put a particle on a cell edge in the other cell).
  static double inverseCellWidth(double box_length, int n) { return 1.0 / (box_length / n); }
  // The x-range of stencil cells [first, last] (unwrapped: may lie outside [0, n)) that holds every partner
  // within list_radius of a particle at x, in the cell row y_image boxes up (−1, 0 or 1: the Lees–Edwards
  // image there is shifted by ∓Δ). The list fill and the domain decomposition's halo both use it.
  static std::pair<int, int> stencilX(double x, int y_image, const LeesEdwardsBox& box, double list_radius,
                                      double inv_width);
  // 2R when every particle has radius R (noted at each build and by noteRadii; 0 otherwise and after a
  // restore until noted): lets the force kernel use one contact distance, with the same bits.
  double uniformContactDistance() const { return uniform_contact_; }
  void noteRadii(const Particles& p);
  void useGeneralRadii() { uniform_contact_ = 0.0; }  // the path for any radii (a part of a bidisperse system)
  double skin() const { return skin_; }

  // NumericalError naming the first particle i (rows_for[i] != 0, or any) whose position is not finite: a
  // blown-up state has no cell.
  static void requireFinitePositions(const Particles& p, const char* rows_for = nullptr);
  // Sort particles spatially and rebuild the list. Throws NumericalError if a particle has more than
  // kMaxNeighbors neighbours (a blown-up state).
  void build(Particles& p, const LeesEdwardsBox& box);
  // Build without reordering the particles (used by tests and after restoring a checkpoint). With `rows_for`,
  // only particles i with rows_for[i] != 0 get rows (the others count 0 neighbours): a rank of a domain
  // decomposition lists its own particles, whose partners may be ghosts.
  void buildWithoutSorting(const Particles& p, const LeesEdwardsBox& box, const char* rows_for = nullptr);

  bool needsRebuild(double max_nonaffine_displacement_sq, const LeesEdwardsBox& box) const;

  // The k-th neighbour of particle i (k < count(i)), as a particle index.
  std::uint32_t neighbor(std::size_t i, std::uint32_t k) const {
    return groupOffsets(i / kLanes)[k * kLanes + i % kLanes] / kRecordStride;
  }
  std::uint32_t count(std::size_t i) const { return lane_count_[i]; }
  std::size_t size() const { return n_; }

  // Kernel layout (sliced ELL, see above): groups of kLanes particles starting at g * kLanes.
  static constexpr unsigned kLanes = simd::kKernelLanes;
  std::size_t groups() const { return group_depth_.size(); }
  std::uint32_t groupDepth(std::size_t g) const { return group_depth_[g]; }
  // depth × kLanes entries, column-major: element k * kLanes + l is lane l's k-th neighbour j, stored as
  // kRecordStride × j (its record's offset in doubles in the kernel's packed array).
  static constexpr std::uint32_t kRecordStride = sizeof(KernelParticle) / sizeof(double);
  // (Found from the slab and the start, not stored as a pointer: a copied list then reads its own slabs.)
  const std::uint32_t* groupOffsets(std::size_t g) const { return slabs_[group_slab_[g]].data() + group_start_[g]; }
  // kLanes counts (0 for lanes past the last particle).
  const std::uint32_t* laneCounts(std::size_t g) const { return lane_count_.data() + g * kLanes; }
  // The near prefix: its depth and per-lane counts (see above); all contacts are within it.
  std::uint32_t groupNearDepth(std::size_t g) const { return group_near_depth_[g]; }
  const std::uint32_t* laneNearCounts(std::size_t g) const { return lane_near_.data() + g * kLanes; }
  double nearRadius() const { return range_ + nearSkin(); }
  // The largest separation of a pair the force kernel visits: near-prefix partners stay closer than
  // r_near + near_skin between partitions, listed ones closer than r_list + skin between builds.
  double kernelReach() const {
    return near_valid_ && !near_filter_.off ? nearRadius() + nearSkin() : listRadius() + skin_;
  }
  double nearSkin() const { return 0.25 * skin_; }
  // Per step: the largest nonaffine displacement of any particle in the step.
  void addTravel(double max_step_displacement) {
    near_filter_.travel += max_step_displacement;
    ++near_filter_.steps_since_partition;
  }
  static constexpr std::uint64_t kMinPartitionSteps = 8;
  bool needsNearPartition(const LeesEdwardsBox& box) const;
  // Reorders each lane's entries (stable: near ones first) from the packed positions P; resets the travel.
  // With a split, each thread takes its blocks' groups (the ones its drift packed).
  void partitionNear(const KernelParticle* P, const LeesEdwardsBox& box, const WorkSplit* split = nullptr);
  std::size_t builds() const { return builds_; }
  // For a copy that mirrors another list's storage order without its rows (rank 0's view of a distributed run).
  void setBuildCount(std::uint64_t builds) { builds_ = builds; }
  double buildStrain() const { return build_strain_; }

  // Checkpoint form (the list is part of the exact state: its order fixes summation order): per particle
  // its count and a row of `stride` entries (neighbours, then 0). ellStride() is a multiple of 4 above the
  // largest count; ellRow writes row i. state() materialises the whole form (tests); restore() takes it.
  // The near prefix's schedule (checkpoint format 2, with the near counts).
  struct NearFilter {
    double travel = 0.0;         // Σ_steps max_i |Δr_i| since the last partition
    double strain = 0.0;         // γ at the last partition
    std::uint64_t steps_since_partition = 0;
    bool off = false;            // whole rows until the next build (partitions were too frequent)
  };
  struct State {
    std::uint32_t stride;
    double build_strain;
    std::uint64_t builds;
    std::vector<std::uint32_t> count;
    std::vector<std::uint32_t> index;
    std::vector<std::uint32_t> near;  // empty: no partition yet (the prefix is the whole row, one is due)
    NearFilter filter;
  };
  // Near state (for the checkpoint writer): valid once partitioned; counts (size() entries); schedule.
  bool nearValid() const { return near_valid_; }
  const std::uint32_t* nearCounts() const { return lane_near_.data(); }
  const NearFilter& nearFilter() const { return near_filter_; }
  // After restore(): install the saved near prefix (counts checked against the rows by the caller).
  void restoreNear(const std::vector<std::uint32_t>& near, const NearFilter& filter);
  std::uint32_t ellStride() const;
  void ellRow(std::size_t i, std::uint32_t stride, std::uint32_t* out) const;
  const std::uint32_t* counts() const { return lane_count_.data(); }  // size() entries
  State state() const;
  void restore(State&& s);
  // The same from a stream: read_rows(dst, k) writes the next k rows (k × stride entries) to dst.
  void restore(double build_strain, std::uint64_t builds, const std::vector<std::uint32_t>& count,
               std::uint32_t stride, const std::function<void(std::uint32_t*, std::size_t)>& read_rows);

  static constexpr std::uint32_t kMaxNeighbors = 512;
  // The storage order's tiles (see above): none while a z-layer has at most kUntiledLayerCells cells (its
  // partner window then fits a core's L2 cache, and tile edges would only cost), else layers of at most
  // kTileCells cells (measured at N = 80000 and 1e6, bench/RESULTS.md).
  static constexpr int kUntiledLayerCells = 1536;
  static constexpr int kTileCells = 768;
  // The number of y-tiles T for n cells per side (see above).
  static int tiles(int n) {
    return n * n <= kUntiledLayerCells ? 1 : std::clamp((n * n + kTileCells - 1) / kTileCells, 1, n);
  }
  // The storage-order index of cell (cx, cy, cz) (see above); of the cell holding a position. The particles'
  // storage order, here and on the ranks of a decomposition (their keys), is by this index.
  static std::uint32_t storageCell(int cx, int cy, int cz, int n);
  static std::uint32_t storageCellOf(double x, double y, double z, int n, double inv_width);

 private:
  void binParticles(const Particles& p, const LeesEdwardsBox& box);
  void fillList(const Particles& p, const LeesEdwardsBox& box, bool sorted, const char* rows_for = nullptr);
  void resizeGroups(std::size_t n);
  // Append group g (rows: kLanes rows of row_stride entries, counts in lane_count_) to a slab.
  void writeGroup(std::vector<std::uint32_t>& slab, std::size_t& used, std::size_t g, const std::uint32_t* rows,
                  std::size_t row_stride);

  double range_ = 1.0;
  double uniform_contact_ = 0.0;
  double skin_ = 0.3;
  double build_strain_ = 0.0;
  std::uint64_t builds_ = 0;
  std::size_t n_ = 0;
  int ncell_ = 0;  // cells per side
  std::vector<std::uint32_t> cell_of_;     // storage-order cell index of each particle
  // The storage order of the cells (see above), n² x-rows of n cells: row_first_[cz n + cy] is the storage
  // index of cell (0, cy, cz); row_z_ and row_y_ give the z and y of the k-th row in storage order.
  std::vector<std::uint32_t> row_first_;
  std::vector<std::int32_t> row_z_, row_y_;
  void layOutCells();
  std::vector<std::uint32_t> cell_start_;  // CSR over cells (size ncell^3 + 1)
  std::vector<std::uint32_t> cell_items_;  // particle indices by cell
  std::vector<std::uint32_t> order_;
  std::vector<double> sorted_x_, sorted_y_, sorted_z_;  // cell-ordered positions (unsorted builds only)
  std::vector<double> scratch_real_;
  std::vector<std::int64_t> scratch_id_;
  std::vector<std::vector<std::uint32_t>> slabs_;  // one per thread of the last fill
  bool slabs_restored_ = false;  // slab 0 holds a whole restored list (touched): freed at the next build
  std::vector<std::uint16_t> group_slab_;          // which slab holds group g
  std::vector<std::size_t> group_start_;           // where in it
  std::vector<std::uint32_t> group_near_depth_;
  std::vector<std::uint32_t> lane_near_;
  NearFilter near_filter_;
  bool near_valid_ = false;  // false: the near prefix is the whole row (after a build or an old checkpoint)
  void resetNear();          // near prefix := whole rows, partition due
  void useWholeRows();       // near counts := full counts
  void setNearDepths();      // group_near_depth_ from lane_near_
  std::vector<std::uint32_t> group_depth_;
  std::vector<std::uint32_t> lane_count_;
};

}  // namespace jamflow
