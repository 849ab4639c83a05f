// NeighborList: counting sort by cell, then a per-particle 27-cell stencil with the Lees–Edwards shift
// applied (via the box offset) to rows that wrap in y. See neighbor_list.hpp for the rebuild rule.
#include "jamflow/neighbor_list.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "jamflow/errors.hpp"

namespace jamflow {

namespace {
// Periodic cell index; c is at most a few cells outside [0, n), so no integer division is needed.
inline int wrapIndex(int c, int n) {
  while (c < 0) c += n;
  while (c >= n) c -= n;
  return c;
}
}  // namespace

void NeighborList::binParticles(const Particles& p, const LeesEdwardsBox& box) {
  const double L = box.length();
  ncell_ = static_cast<int>(std::floor(L / listRadius()));
  if (ncell_ < 3) {
    throw InputError(fmt::format("box length {:.4g} is too small for the neighbour list radius {:.4g} "
                                 "(need L >= 3 x radius: use more particles)",
                                 L, listRadius()));
  }
  cell_width_ = L / ncell_;
  const std::size_t n = p.size();
  const std::size_t ncells = static_cast<std::size_t>(ncell_) * ncell_ * ncell_;
  cell_of_.resize(n);
  cell_start_.assign(ncells + 1, 0);
  const double inv_w = 1.0 / cell_width_;
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(p.x[i]) || !std::isfinite(p.y[i]) || !std::isfinite(p.z[i]))
      throw NumericalError(fmt::format("non-finite position of particle {} at a neighbour-list build; likely cause: "
                                       "run.dt too large for contact.k and shear.rate",
                                       p.id[i]));
    const int cx = std::min(static_cast<int>(p.x[i] * inv_w), ncell_ - 1);
    const int cy = std::min(static_cast<int>(p.y[i] * inv_w), ncell_ - 1);
    const int cz = std::min(static_cast<int>(p.z[i] * inv_w), ncell_ - 1);
    const auto c = static_cast<std::uint32_t>((cz * ncell_ + cy) * ncell_ + cx);
    cell_of_[i] = c;
    ++cell_start_[c + 1];
  }
  for (std::size_t c = 0; c < ncells; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_items_.assign(n + simd::kKernelLanes, 0);  // padded: the fill reads whole vectors of indices
  order_.assign(cell_start_.begin(), cell_start_.end() - 1);  // running insert positions
  for (std::size_t i = 0; i < n; ++i) cell_items_[order_[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
}

void NeighborList::build(Particles& p, const LeesEdwardsBox& box) {
  binParticles(p, box);
  // cell_items_ is a stable counting sort of the particles by cell: apply it as the new storage order.
  order_.assign(cell_items_.begin(), cell_items_.begin() + static_cast<std::ptrdiff_t>(p.size()));
  p.permute(order_, scratch_real_, scratch_id_);
  for (std::size_t k = 0; k < p.size(); ++k) cell_items_[k] = static_cast<std::uint32_t>(k);
  // cell_of_ must follow the permutation too.
  for (std::size_t c = 0; c + 1 < cell_start_.size(); ++c)
    for (std::uint32_t k = cell_start_[c]; k < cell_start_[c + 1]; ++k) cell_of_[k] = static_cast<std::uint32_t>(c);
  while (!fillList(p, box, true)) {
  }
  compact();
  build_strain_ = box.strain();
  ++builds_;
}

void NeighborList::buildWithoutSorting(const Particles& p, const LeesEdwardsBox& box) {
  binParticles(p, box);
  while (!fillList(p, box, false)) {
  }
  compact();
  build_strain_ = box.strain();
  ++builds_;
}

bool NeighborList::fillList(const Particles& p, const LeesEdwardsBox& box, bool sorted) {
  using S = simd::Lanes;
  using V = S::V;
  using M = S::M;
  const std::size_t n = p.size();
  count_.resize(n);
  index_.resize(n * stride_);
  // Candidates are read in cell order, so every stencil row is one or two contiguous ranges. Sorted storage
  // is already in cell order; otherwise a cell-ordered copy of the positions is made.
  const double* xs = p.x.data();
  const double* ys = p.y.data();
  const double* zs = p.z.data();
  if (!sorted) {
    for (auto* a : {&sorted_x_, &sorted_y_, &sorted_z_}) a->resize(n);
    for (std::size_t k = 0; k < n; ++k) {
      sorted_x_[k] = p.x[cell_items_[k]];
      sorted_y_[k] = p.y[cell_items_[k]];
      sorted_z_[k] = p.z[cell_items_[k]];
    }
    xs = sorted_x_.data();
    ys = sorted_y_.data();
    zs = sorted_z_.data();
    order_.resize(n);  // free after binning: reused as the inverse (particle → place in cell order)
    for (std::size_t k = 0; k < n; ++k) order_[cell_items_[k]] = static_cast<std::uint32_t>(k);
  }
  const std::uint32_t* place = sorted ? nullptr : order_.data();
  const std::uint32_t* items = cell_items_.data();  // padded by a vector: compressIndices reads W entries
  const V r_list_sq = S::set1(listRadius() * listRadius()), zero = S::zero();
  const double r_list = listRadius();
  const double inv_w = 1.0 / cell_width_;
  const int nc = ncell_;
  std::uint32_t overflow = 0;

#pragma omp parallel for schedule(static) reduction(max : overflow)
  for (std::size_t i = 0; i < n; ++i) {
    std::uint32_t row[kMaxNeighbors + 2 * S::W];
    std::uint32_t m = 0;
    const V xi = S::set1(p.x[i]), yi = S::set1(p.y[i]), zi = S::set1(p.z[i]);
    const std::uint32_t c = cell_of_[i];
    const std::uint32_t self = sorted ? static_cast<std::uint32_t>(i) : place[i];
    const int cz0 = static_cast<int>(c / (nc * nc));
    const int cy0 = static_cast<int>(c / nc) - cz0 * nc;
    auto scan = [&](std::uint32_t begin, std::uint32_t end) {
      for (std::uint32_t jj = begin; jj < end && m <= kMaxNeighbors; jj += S::W) {
        M live = S::firstLanes(end - jj);
        if (self >= jj && self < jj + S::W) live = S::withoutLane(live, self - jj);
        V dx = S::sub(xi, S::loadFirst(xs + jj, live));
        V dy = S::sub(yi, S::loadFirst(ys + jj, live));
        V dz = S::sub(zi, S::loadFirst(zs + jj, live));
        V unused = zero;
        box.minImageLanes<S>(dx, dy, dz, unused);
        const V r2 = S::add(S::add(S::mul(dx, dx), S::mul(dy, dy)), S::mul(dz, dz));
        const M listed = S::both(live, S::less(r2, r_list_sq));
        m += S::compressIndices(row + m, listed, items + jj);
      }
    };
    for (int dzc = -1; dzc <= 1; ++dzc) {
      const int cz = wrapIndex(cz0 + dzc, nc);
      for (int dyc = -1; dyc <= 1; ++dyc) {
        const int cy_raw = cy0 + dyc;
        const int cy = wrapIndex(cy_raw, nc);
        // A partner one box up in y is imaged at x + Δ, so we look for x_j ≈ x_i − Δ there (and + Δ below).
        double shift = 0.0;
        if (cy_raw >= nc) shift = -box.offset();
        if (cy_raw < 0) shift = box.offset();
        const double xc = p.x[i] + shift;
        const int xlo = static_cast<int>(std::floor((xc - r_list) * inv_w));
        const int xhi = static_cast<int>(std::floor((xc + r_list) * inv_w));
        const int first = wrapIndex(xlo, nc);
        const int len = std::min(xhi - xlo + 1, nc);
        const std::size_t row_base = static_cast<std::size_t>(cz * nc + cy) * nc;
        // Cells first .. first + len − 1 (periodic in x): one contiguous range, or two if it wraps.
        const int end1 = std::min(first + len, nc);
        scan(cell_start_[row_base + first], cell_start_[row_base + end1]);
        if (first + len > nc) scan(cell_start_[row_base], cell_start_[row_base + (first + len - nc)]);
      }
    }
    count_[i] = std::min(m, stride_);
    std::copy_n(row, count_[i], index_.data() + i * stride_);
    overflow = std::max(overflow, m);
  }
  if (overflow >= stride_) {  // a full slot row counts as overflow (keeps the old regrowth rule)
    if (overflow > kMaxNeighbors) {
      throw NumericalError(fmt::format(
          "neighbour-list overflow: a particle has more than {} neighbours within {:.3g}; the packing has "
          "collapsed, most likely because dt is too large or the initial overlaps were not relaxed",
          kMaxNeighbors, r_list));
    }
    stride_ = ((overflow + 3) / 4) * 4 + 4;
    return false;
  }
  return true;
}

void NeighborList::compact() {
  const std::size_t n = count_.size();
  const std::size_t ngroups = (n + kLanes - 1) / kLanes;
  group_depth_.assign(ngroups, 0);
  lane_count_.assign(ngroups * kLanes, 0);
  group_offset_.resize(ngroups + 1);
  group_offset_[0] = 0;
  for (std::size_t g = 0; g < ngroups; ++g) {
    std::uint32_t depth = 0;
    for (std::size_t i = g * kLanes; i < std::min(n, (g + 1) * kLanes); ++i) {
      lane_count_[i] = count_[i];
      depth = std::max(depth, count_[i]);
    }
    group_depth_[g] = depth;
    group_offset_[g + 1] = group_offset_[g] + std::uint64_t{depth} * kLanes;
  }
  group_index_.resize(group_offset_[ngroups]);
#pragma omp parallel for schedule(static)
  for (std::size_t g = 0; g < ngroups; ++g) {
    std::uint32_t* out = group_index_.data() + group_offset_[g];
    for (std::uint32_t k = 0; k < group_depth_[g]; ++k)
      for (unsigned l = 0; l < kLanes; ++l) {
        const std::size_t i = std::min(g * kLanes + l, n - 1);
        out[k * kLanes + l] =
            kRecordStride * (k < lane_count_[g * kLanes + l] ? index_[i * stride_ + k] : static_cast<std::uint32_t>(i));
      }
  }
}

bool NeighborList::needsRebuild(double max_nonaffine_displacement_sq, const LeesEdwardsBox& box) const {
  const double strain_since = std::abs(box.strain() - build_strain_);
  return 2.0 * std::sqrt(max_nonaffine_displacement_sq) + strain_since * listRadius() > skin_;
}

}  // namespace jamflow
