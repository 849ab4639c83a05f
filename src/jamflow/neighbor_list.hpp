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
// also the checkpointed form), then compacted to CSR for the force kernel.
#pragma once

#include <cstdint>
#include <vector>

#include "jamflow/box.hpp"
#include "jamflow/particles.hpp"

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
  // Compact (CSR) view used by the force kernel: no padding, so each step streams only the real pairs.
  const std::uint32_t* neighbors(std::size_t i) const { return compact_index_.data() + compact_offset_[i]; }
  std::uint32_t count(std::size_t i) const { return count_[i]; }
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
  void restore(const State& s) {
    stride_ = s.stride;
    build_strain_ = s.build_strain;
    builds_ = s.builds;
    count_ = s.count;
    index_ = s.index;
    compact();
  }

  static constexpr std::uint32_t kMaxNeighbors = 512;

 private:
  void binParticles(const Particles& p, const LeesEdwardsBox& box);
  bool fillList(const Particles& p, const LeesEdwardsBox& box);
  void compact();  // ELL (count_, index_) → CSR (compact_offset_, compact_index_)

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
  std::vector<double> scratch_real_;
  std::vector<std::int64_t> scratch_id_;
  std::vector<std::uint32_t> count_;
  std::vector<std::uint32_t> index_;
  std::vector<std::uint64_t> compact_offset_;
  std::vector<std::uint32_t> compact_index_;
};

}  // namespace jamflow
