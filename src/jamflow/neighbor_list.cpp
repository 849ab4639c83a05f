// NeighborList: counting sort by cell, then a per-particle 27-cell stencil with the Lees–Edwards shift
// applied (via the box offset) to rows that wrap in y. See neighbor_list.hpp for the rebuild rule.
#include "jamflow/neighbor_list.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>

#include <omp.h>

#include "jamflow/errors.hpp"

namespace jamflow {

namespace {
// The depth of a group of the sliced ELL: its largest lane count.
inline std::uint32_t groupDepthOf(const std::uint32_t* lane_counts) {
  std::uint32_t depth = 0;
  for (unsigned l = 0; l < NeighborList::kLanes; ++l) depth = std::max(depth, lane_counts[l]);
  return depth;
}

// Periodic cell index; c is at most a few cells outside [0, n), so no integer division is needed.
inline int wrapIndex(int c, int n) {
  while (c < 0) c += n;
  while (c >= n) c -= n;
  return c;
}
}  // namespace

int NeighborList::cellsPerSide(double box_length, double list_radius) {
  const int n = static_cast<int>(std::floor(box_length / list_radius));
  if (n < 3) {
    throw InputError(fmt::format("box length {:.4g} is too small for the neighbour list radius {:.4g} "
                                 "(need L >= 3 x radius: use more particles)",
                                 box_length, list_radius));
  }
  return n;
}

std::uint32_t NeighborList::cellOf(double x, double y, double z, int n, double inv_width) {
  const int cx = std::min(static_cast<int>(x * inv_width), n - 1);
  const int cy = std::min(static_cast<int>(y * inv_width), n - 1);
  const int cz = std::min(static_cast<int>(z * inv_width), n - 1);
  return static_cast<std::uint32_t>((cz * n + cy) * n + cx);
}

std::pair<int, int> NeighborList::stencilX(double x, int y_image, const LeesEdwardsBox& box, double list_radius,
                                           double inv_width) {
  // A partner one box up in y is imaged at x + Δ, so we look for x_j ≈ x_i − Δ there (and + Δ below).
  const double xc = x + box.imageShiftX(y_image);
  return {static_cast<int>(std::floor((xc - list_radius) * inv_width)),
          static_cast<int>(std::floor((xc + list_radius) * inv_width))};
}

std::uint32_t NeighborList::storageCell(int cx, int cy, int cz, int n) {
  const int t = tiles(n);
  // The tile of row cy: k n / t <= cy < (k + 1) n / t. The guess floor(cy t / n) is never too high.
  int k = cy * t / n;
  while ((k + 1) * n / t <= cy) ++k;
  const int y0 = k * n / t, height = (k + 1) * n / t - y0;
  // n y0 rows in the tiles before, then this tile's rows z-major
  const auto row = static_cast<std::uint32_t>(n * y0 + cz * height + (cy - y0));
  return row * static_cast<std::uint32_t>(n) + static_cast<std::uint32_t>(cx);
}

std::uint32_t NeighborList::storageCellOf(double x, double y, double z, int n, double inv_width) {
  const std::uint32_t raster = cellOf(x, y, z, n, inv_width);
  const auto un = static_cast<std::uint32_t>(n);
  return storageCell(static_cast<int>(raster % un), static_cast<int>(raster / un % un), static_cast<int>(raster / (un * un)), n);
}

void NeighborList::layOutCells() {
  const int n = ncell_;
  const auto rows = static_cast<std::size_t>(n) * static_cast<std::size_t>(n);
  if (row_first_.size() == rows) return;  // laid out for this n already (n² determines n)
  row_first_.resize(rows);
  row_z_.resize(rows);
  row_y_.resize(rows);
  for (int cz = 0; cz < n; ++cz)
    for (int cy = 0; cy < n; ++cy) {
      const std::uint32_t first = storageCell(0, cy, cz, n);
      row_first_[static_cast<std::size_t>(cz * n + cy)] = first;
      row_z_[first / static_cast<std::uint32_t>(n)] = cz;
      row_y_[first / static_cast<std::uint32_t>(n)] = cy;
    }
}

void NeighborList::binParticles(const Particles& p, const LeesEdwardsBox& box) {
  const double L = box.length();
  ncell_ = cellsPerSide(L, listRadius());
  const std::size_t n = p.size();
  const std::size_t ncells = static_cast<std::size_t>(ncell_) * ncell_ * ncell_;
  cell_of_.resize(n);
  cell_start_.assign(ncells + 1, 0);
  layOutCells();
  const double inv_w = inverseCellWidth(L, ncell_);
  const auto nc = static_cast<std::uint32_t>(ncell_);
  noteRadii(p);
  requireFinitePositions(p);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t raster = cellOf(p.x[i], p.y[i], p.z[i], ncell_, inv_w);
    const std::uint32_t c = row_first_[raster / nc] + raster % nc;
    cell_of_[i] = c;
    ++cell_start_[c + 1];
  }
  for (std::size_t c = 0; c < ncells; ++c) cell_start_[c + 1] += cell_start_[c];
  cell_items_.assign(n + simd::kKernelLanes, 0);  // padded: the fill reads whole vectors of indices
  order_.assign(cell_start_.begin(), cell_start_.end() - 1);  // running insert positions
  for (std::size_t i = 0; i < n; ++i) cell_items_[order_[cell_of_[i]]++] = static_cast<std::uint32_t>(i);
}

void NeighborList::requireFinitePositions(const Particles& p, const char* rows_for) {
  for (std::size_t i = 0; i < p.size(); ++i)
    if ((rows_for == nullptr || rows_for[i] != 0) &&
        (!std::isfinite(p.x[i]) || !std::isfinite(p.y[i]) || !std::isfinite(p.z[i])))
      throw NumericalError(fmt::format("non-finite position of particle {} at a neighbour-list build; likely cause: "
                                       "run.dt too large for contact.k and shear.rate",
                                       p.id[i]));
}

void NeighborList::noteRadii(const Particles& p) {
  const auto [lo, hi] = std::minmax_element(p.radius.begin(), p.radius.end());
  uniform_contact_ = lo != p.radius.end() && *lo == *hi && *lo > 0.0 ? *lo + *hi : 0.0;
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
  fillList(p, box, true);
  build_strain_ = box.strain();
  ++builds_;
}

void NeighborList::buildWithoutSorting(const Particles& p, const LeesEdwardsBox& box, const char* rows_for) {
  binParticles(p, box);
  fillList(p, box, false, rows_for);
  build_strain_ = box.strain();
  ++builds_;
}

void NeighborList::resizeGroups(std::size_t n) {
  n_ = n;
  const std::size_t ngroups = (n + kLanes - 1) / kLanes;
  group_depth_.resize(ngroups);
  group_slab_.resize(ngroups);
  group_start_.resize(ngroups);
  lane_count_.assign(ngroups * kLanes, 0);
}

void NeighborList::writeGroup(std::vector<std::uint32_t>& slab, std::size_t& used, std::size_t g,
                              const std::uint32_t* rows, std::size_t row_stride) {
  const std::uint32_t* counts = lane_count_.data() + g * kLanes;
  const std::uint32_t depth = groupDepthOf(counts);
  const std::size_t need = used + std::size_t{depth} * kLanes;
  if (need > slab.size()) slab.resize(std::max(need, slab.size() + slab.size() / 4 + 65536));  // rare: kept
  std::uint32_t* out = slab.data() + used;
  for (std::uint32_t k = 0; k < depth; ++k)
    for (unsigned l = 0; l < kLanes; ++l) {
      const auto i = static_cast<std::uint32_t>(std::min(g * kLanes + l, n_ - 1));
      out[k * kLanes + l] = kRecordStride * (k < counts[l] ? rows[l * row_stride + k] : i);
    }
  group_depth_[g] = depth;
  group_start_[g] = used;
  used = need;
}

void NeighborList::fillList(const Particles& p, const LeesEdwardsBox& box, bool sorted, const char* rows_for) {
  using S = simd::Lanes;
  using V = S::V;
  using M = S::M;
  const std::size_t n = p.size();
  resizeGroups(n);
  const std::size_t ngroups = group_depth_.size();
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
  const double inv_w = inverseCellWidth(box.length(), ncell_);
  const int nc = ncell_;
  std::uint32_t most = 0;
  const double mean_neighbors =
      4.0 / 3.0 * M_PI * r_list * r_list * r_list * static_cast<double>(n) / (box.length() * box.length() * box.length());
  slabs_.resize(static_cast<std::size_t>(std::max(1, omp_get_max_threads())));
  // A restored list sits whole in slab 0, every page touched; refilled in place, the part beyond thread 0's
  // share would stay resident beside the other threads' new slabs (+50 MB at N = 1e6). The fill reads only
  // the cells, so the old list is dropped first.
  if (slabs_restored_) {
    for (auto& slab : slabs_) std::vector<std::uint32_t>().swap(slab);
    slabs_restored_ = false;
  }
  constexpr std::size_t kRow = kMaxNeighbors + 2 * S::W;  // compressIndices may write W past the cap

#pragma omp parallel reduction(max : most)
  {
    std::vector<std::uint32_t>& slab = slabs_[static_cast<std::size_t>(omp_get_thread_num())];
    // Address space for this thread's share at twice the mean neighbour count (reserved, not touched, so
    // it costs no memory), so that growing the slab does not copy it while the old copy is still held.
    const std::size_t share = (ngroups + static_cast<std::size_t>(omp_get_num_threads()) - 1) /
                              static_cast<std::size_t>(omp_get_num_threads());
    slab.reserve(share * kLanes * (2 * static_cast<std::size_t>(mean_neighbors) + 8));
    std::size_t used = 0;
    std::uint32_t rows[kLanes * kRow];
    // This thread's groups go, in order, into its own slab (first touched here; the force kernel's static
    // partition of the same groups reads them from the same thread).
#pragma omp for schedule(static)
    for (std::size_t g = 0; g < ngroups; ++g) {
      for (unsigned l = 0; l < kLanes; ++l) {
        const std::size_t i = g * kLanes + l;
        if (i >= n) break;
        if (rows_for != nullptr && rows_for[i] == 0) {
          lane_count_[i] = 0;
          continue;
        }
        std::uint32_t* row = rows + l * kRow;
        std::uint32_t m = 0;
        const V xi = S::set1(p.x[i]), yi = S::set1(p.y[i]), zi = S::set1(p.z[i]);
        const std::uint32_t c = cell_of_[i];
        const std::uint32_t self = sorted ? static_cast<std::uint32_t>(i) : place[i];
        const int cz0 = row_z_[c / static_cast<std::uint32_t>(nc)];
        const int cy0 = row_y_[c / static_cast<std::uint32_t>(nc)];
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
            const auto [xlo, xhi] = stencilX(p.x[i], cy_raw >= nc ? 1 : cy_raw < 0 ? -1 : 0, box, r_list, inv_w);
            const int first = wrapIndex(xlo, nc);
            const int len = std::min(xhi - xlo + 1, nc);
            const std::size_t row_base = row_first_[static_cast<std::size_t>(cz * nc + cy)];
            // Cells first .. first + len − 1 (periodic in x): one contiguous range, or two if it wraps.
            const int end1 = std::min(first + len, nc);
            scan(cell_start_[row_base + first], cell_start_[row_base + end1]);
            if (first + len > nc) scan(cell_start_[row_base], cell_start_[row_base + (first + len - nc)]);
          }
        }
        lane_count_[i] = std::min(m, kMaxNeighbors);
        most = std::max(most, m);
      }
      writeGroup(slab, used, g, rows, kRow);
      group_slab_[g] = static_cast<std::uint16_t>(omp_get_thread_num());
    }
  }
  if (most > kMaxNeighbors) {
    throw NumericalError(fmt::format(
        "neighbour-list overflow: a particle has more than {} neighbours within {:.3g}; the packing has "
        "collapsed, most likely because dt is too large or the initial overlaps were not relaxed",
        kMaxNeighbors, r_list));
  }
  resetNear();
}

std::uint32_t NeighborList::ellStride() const {
  std::uint32_t most = 0;
  for (std::size_t i = 0; i < n_; ++i) most = std::max(most, lane_count_[i]);
  return ((most + 3) / 4) * 4 + 4;  // the stride rule of earlier versions: room to spare, a multiple of 4
}

void NeighborList::ellRow(std::size_t i, std::uint32_t stride, std::uint32_t* out) const {
  const std::uint32_t c = lane_count_[i];
  for (std::uint32_t k = 0; k < c; ++k) out[k] = neighbor(i, k);
  std::fill(out + c, out + stride, 0u);
}

NeighborList::State NeighborList::state() const {
  State s;
  s.stride = ellStride();
  s.build_strain = build_strain_;
  s.builds = builds_;
  s.count.assign(lane_count_.begin(), lane_count_.begin() + static_cast<std::ptrdiff_t>(n_));
  s.index.resize(n_ * s.stride);
  for (std::size_t i = 0; i < n_; ++i) ellRow(i, s.stride, s.index.data() + i * s.stride);
  if (near_valid_) {
    s.near.assign(lane_near_.begin(), lane_near_.begin() + static_cast<std::ptrdiff_t>(n_));
    s.filter = near_filter_;
  }
  return s;
}

void NeighborList::restore(State&& s) {
  const std::uint32_t stride = s.stride;
  const std::uint32_t* rows = s.index.data();
  restore(s.build_strain, s.builds, s.count, stride, [&](std::uint32_t* dst, std::size_t count) {
    std::copy_n(rows, count * stride, dst);
    rows += count * stride;
  });
  if (!s.near.empty()) restoreNear(s.near, s.filter);
}

void NeighborList::restore(double build_strain, std::uint64_t builds, const std::vector<std::uint32_t>& count,
                           std::uint32_t stride, const std::function<void(std::uint32_t*, std::size_t)>& read_rows) {
  build_strain_ = build_strain;
  builds_ = builds;
  uniform_contact_ = 0.0;  // unknown until noteRadii or the next build: the general path (the same bits)
  const std::size_t n = count.size();
  resizeGroups(n);
  std::copy(count.begin(), count.end(), lane_count_.begin());
  // Everything goes into slab 0, sized once; the other threads' slabs are freed (the next build refills them).
  slabs_.resize(std::max<std::size_t>(1, slabs_.size()));
  for (std::size_t t = 1; t < slabs_.size(); ++t) std::vector<std::uint32_t>().swap(slabs_[t]);
  std::size_t total = 0;
  for (std::size_t g = 0; g < group_depth_.size(); ++g)
    total += std::size_t{groupDepthOf(lane_count_.data() + g * kLanes)} * kLanes;
  slabs_[0].resize(total);
  slabs_restored_ = true;
  std::vector<std::uint32_t> rows(std::size_t{kLanes} * stride);
  std::size_t used = 0;
  for (std::size_t g = 0; g < group_depth_.size(); ++g) {
    const std::size_t first = g * kLanes, in_group = std::min<std::size_t>(kLanes, n - first);
    read_rows(rows.data(), in_group);
    writeGroup(slabs_[0], used, g, rows.data(), stride);
    group_slab_[g] = 0;
  }
  resetNear();
}

void NeighborList::useWholeRows() {
  lane_near_ = lane_count_;
  group_near_depth_ = group_depth_;
}

void NeighborList::setNearDepths() {
  for (std::size_t g = 0; g < group_near_depth_.size(); ++g)
    group_near_depth_[g] = groupDepthOf(lane_near_.data() + g * kLanes);
}

void NeighborList::resetNear() {
  useWholeRows();
  near_filter_ = NearFilter{};
  near_valid_ = false;
}

void NeighborList::restoreNear(const std::vector<std::uint32_t>& near, const NearFilter& filter) {
  std::copy(near.begin(), near.end(), lane_near_.begin());
  setNearDepths();
  near_filter_ = filter;
  near_valid_ = true;
}

bool NeighborList::needsNearPartition(const LeesEdwardsBox& box) const {
  if (!near_valid_) return true;
  if (near_filter_.off) return false;
  return 2.0 * near_filter_.travel + std::abs(box.strain() - near_filter_.strain) * listRadius() > nearSkin();
}

void NeighborList::partitionNear(const KernelParticle* P, const LeesEdwardsBox& box, const WorkSplit* split) {
  if (near_valid_ && near_filter_.steps_since_partition < kMinPartitionSteps) {  // too frequent to pay
    useWholeRows();
    near_filter_.off = true;
    return;
  }
  using S = simd::Lanes;
  static_assert(S::W == kLanes, "the list is grouped for the lane width");
  using V = S::V;
  const std::size_t ngroups = group_depth_.size();
  const V r_near_sq = S::set1(nearRadius() * nearRadius());
  constexpr std::size_t kBlockGroups = kForceBlockParticles / kLanes;
  const std::size_t nblocks = forceBlocks(n_);
#pragma omp parallel
  {
    const auto [first_block, end_block] = WorkSplit::mine(split, nblocks);
    const std::size_t g_end = std::min(ngroups, end_block * kBlockGroups);
    for (std::size_t g = first_block * kBlockGroups; g < g_end; ++g) {
      std::uint32_t* column = slabs_[group_slab_[g]].data() + group_start_[g];
      const std::uint32_t depth = group_depth_[g];
      const std::uint32_t* counts = lane_count_.data() + g * kLanes;
      std::uint32_t self[kLanes];
      for (unsigned l = 0; l < kLanes; ++l)
        self[l] = kRecordStride * static_cast<std::uint32_t>(std::min(g * kLanes + l, n_ - 1));
      const typename S::Records me = S::gather(P, self);
      std::uint8_t near_bits[kMaxNeighbors];
      for (std::uint32_t k = 0; k < depth; ++k) {
        const typename S::Records o = S::gather(P, column + k * kLanes);
        V dx = S::sub(me.x, o.x), dy = S::sub(me.y, o.y), dz = S::sub(me.z, o.z), unused = S::zero();
        box.minImageLanes<S>(dx, dy, dz, unused);
        const V r2 = S::add(S::add(S::mul(dx, dx), S::mul(dy, dy)), S::mul(dz, dz));
        near_bits[k] = static_cast<std::uint8_t>(S::bits(S::both(S::lanesBelowCount(k, counts), S::less(r2, r_near_sq))));
      }
      for (unsigned l = 0; l < kLanes; ++l) {
        std::uint32_t far[kMaxNeighbors];
        std::uint32_t nn = 0, nf = 0;
        for (std::uint32_t k = 0; k < counts[l]; ++k) {
          const std::uint32_t e = column[k * kLanes + l];
          if ((near_bits[k] >> l) & 1u)
            column[(nn++) * kLanes + l] = e;  // nn ≤ k: never overwrites an entry not yet read
          else
            far[nf++] = e;
        }
        for (std::uint32_t f = 0; f < nf; ++f) column[(nn + f) * kLanes + l] = far[f];
        lane_near_[g * kLanes + l] = nn;
      }
      group_near_depth_[g] = groupDepthOf(lane_near_.data() + g * kLanes);
    }
  }
  near_filter_ = NearFilter{0.0, box.strain(), 0, false};
  near_valid_ = true;
}

bool NeighborList::needsRebuild(double max_nonaffine_displacement_sq, const LeesEdwardsBox& box) const {
  const double strain_since = std::abs(box.strain() - build_strain_);
  return 2.0 * std::sqrt(max_nonaffine_displacement_sq) + strain_since * listRadius() > skin_;
}

}  // namespace jamflow
