// NeighborList: cell list + full Verlet list (every pair stored for both partners) with a skin.
//   list radius    r_list = 2 R_max + skin
//   rebuild when   2 max_i |δr_i^nl| + (γ − γ_build) r_list > skin
// where δr^nl is the nonaffine displacement since the build (the particle's own affine drift, which grows
// with y, does not count; neither does a boundary crossing). A pair's separation changes between builds by
// (δr_i − δr_j) + (γ − γ_build) dy_ij e_x, with |dy_ij| ≤ r_list for listed and nearly-listed pairs.
// At each build the particles are counting-sorted by cell (spatial sort), then each particle's neighbours
// are gathered from the 27-cell stencil; for rows that wrap in y the stencil's x-range is shifted by ∓Δ
// (the Lees–Edwards offset) per particle, so no extra rebuild is needed when the offset moves.
// Storage: filled with a fixed stride per particle ("ELL", grown automatically if a particle overflows; this is
// also the checkpointed form), then compacted for the force kernel into a sliced ELL: particles in groups of
// W = simd::kKernelLanes consecutive (spatially sorted) rows; group g holds depth_g = max count in the group
// columns of W indices, column k = every lane's k-th neighbour (a lane past its count repeats its own index,
// which the kernel masks). The kernel then treats W particles per vector, one column per iteration.
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "jamflow/box.hpp"
#include "jamflow/particles.hpp"
#include "jamflow/simd.hpp"

namespace jamflow {

class NeighborList {
 public:
  NeighborList() = default;
  NeighborList(double interaction_range, double skin) : range_(interaction_range), skin_(skin) {}

  double listRadius() const { return range_ + skin_; }
  double skin() const { return skin_; }

  // Sort particles spatially and rebuild the list. Throws NumericalError if a particle has more than
  // kMaxNeighbors neighbours (a blown-up state).
  void build(Particles& p, const LeesEdwardsBox& box);
  // Build without reordering the particles (used by tests and after restoring a checkpoint).
  void buildWithoutSorting(const Particles& p, const LeesEdwardsBox& box);

  bool needsRebuild(double max_nonaffine_displacement_sq, const LeesEdwardsBox& box) const;

  std::uint32_t stride() const { return stride_; }
  // Neighbours of particle i: count(i) indices.
  const std::uint32_t* neighbors(std::size_t i) const { return index_.data() + i * stride_; }
  std::uint32_t count(std::size_t i) const { return count_[i]; }

  // Kernel layout (sliced ELL, see above): groups of kLanes particles starting at g * kLanes.
  static constexpr unsigned kLanes = simd::kKernelLanes;
  std::size_t groups() const { return group_depth_.size(); }
  std::uint32_t groupDepth(std::size_t g) const { return group_depth_[g]; }
  // depth × kLanes entries, column-major: element k * kLanes + l is lane l's k-th neighbour j, stored as
  // kRecordStride × j (its record's offset in doubles in the kernel's packed array).
  static constexpr std::uint32_t kRecordStride = sizeof(KernelParticle) / sizeof(double);
  const std::uint32_t* groupOffsets(std::size_t g) const { return group_index_.data() + group_offset_[g]; }
  // kLanes counts (0 for lanes past the last particle).
  const std::uint32_t* laneCounts(std::size_t g) const { return lane_count_.data() + g * kLanes; }
  std::size_t builds() const { return builds_; }
  double buildStrain() const { return build_strain_; }

  // Raw access for checkpointing (the list is part of the exact state: its order fixes summation order).
  struct State {
    std::uint32_t stride;
    double build_strain;
    std::uint64_t builds;
    std::vector<std::uint32_t> count;
    std::vector<std::uint32_t> index;
  };
  const std::vector<std::uint32_t>& counts() const { return count_; }
  const std::vector<std::uint32_t>& indices() const { return index_; }
  State state() const { return {stride_, build_strain_, builds_, count_, index_}; }
  void restore(State&& s) {
    stride_ = s.stride;
    build_strain_ = s.build_strain;
    builds_ = s.builds;
    count_ = std::move(s.count);
    index_ = std::move(s.index);
    compact();
  }

  static constexpr std::uint32_t kMaxNeighbors = 512;

 private:
  void binParticles(const Particles& p, const LeesEdwardsBox& box);
  bool fillList(const Particles& p, const LeesEdwardsBox& box, bool sorted);
  void compact();  // ELL (count_, index_) → sliced ELL (group_*, lane_count_)

  double range_ = 1.0;
  double skin_ = 0.3;
  std::uint32_t stride_ = 16;
  double build_strain_ = 0.0;
  std::uint64_t builds_ = 0;
  int ncell_ = 0;  // cells per side
  double cell_width_ = 0.0;
  std::vector<std::uint32_t> cell_of_;     // cell index of each particle
  std::vector<std::uint32_t> cell_start_;  // CSR over cells (size ncell^3 + 1)
  std::vector<std::uint32_t> cell_items_;  // particle indices by cell
  std::vector<std::uint32_t> order_;
  std::vector<double> sorted_x_, sorted_y_, sorted_z_;  // cell-ordered positions (unsorted builds only)
  std::vector<double> scratch_real_;
  std::vector<std::int64_t> scratch_id_;
  std::vector<std::uint32_t> count_;
  std::vector<std::uint32_t> index_;
  std::vector<std::uint64_t> group_offset_;
  std::vector<std::uint32_t> group_depth_;
  std::vector<std::uint32_t> lane_count_;
  std::vector<std::uint32_t> group_index_;
};

}  // namespace jamflow
