// HaloExchange: ghosts as exact copies, merged in key order (halo_exchange.hpp).
#include "jamflow/parallel/halo_exchange.hpp"

#include <algorithm>
#include <numeric>

#include "jamflow/neighbor_list.hpp"
#include "jamflow/parallel/records.hpp"

namespace jamflow::parallel {

namespace {
constexpr int kBuildRecord = 8;   // key, x, y, z, vx, vy, vz, radius (doubles; the key's bits copied)
constexpr int kUpdateRecord = 6;  // x, y, z, vx, vy, vz
constexpr int kUpdateTag = 7301;
}  // namespace

HaloExchange::HaloExchange(MPI_Comm comm, const Decomposition& decomposition)
    : comm_(comm), decomposition_(decomposition) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
}

void HaloExchange::build(const Particles& own, const std::vector<std::uint64_t>& own_keys, const LeesEdwardsBox& box,
                         double list_radius, Particles& local, std::vector<std::uint64_t>& local_keys,
                         std::vector<char>& is_own) {
  const int n = decomposition_.cellsPerSide();
  const double inv_width = n / box.length();
  const std::size_t n_own = own.size();
  std::vector<std::uint32_t> cell(n_own);
  for (std::size_t i = 0; i < n_own; ++i) cell[i] = NeighborList::cellOf(own.x[i], own.y[i], own.z[i], n, inv_width);

  // Which own particles each other rank needs: those in its halo cells.
  const auto usize = static_cast<std::size_t>(size_);
  std::vector<std::vector<std::uint32_t>> send_own(usize);
  std::vector<char> in_halo(static_cast<std::size_t>(n) * n * n);
  for (int q = 0; q < size_; ++q) {
    if (q == rank_) continue;
    std::fill(in_halo.begin(), in_halo.end(), 0);
    for (std::uint32_t c : decomposition_.haloCells(q, box, list_radius)) in_halo[c] = 1;
    for (std::size_t i = 0; i < n_own; ++i)
      if (in_halo[cell[i]]) send_own[static_cast<std::size_t>(q)].push_back(static_cast<std::uint32_t>(i));
  }
  send_counts_.assign(usize, 0);
  for (std::size_t q = 0; q < usize; ++q) send_counts_[q] = static_cast<int>(send_own[q].size());
  const std::size_t n_send = static_cast<std::size_t>(std::accumulate(send_counts_.begin(), send_counts_.end(), 0));
  send_buffer_.resize(n_send * kBuildRecord);
  std::size_t at = 0;
  for (std::size_t q = 0; q < usize; ++q)
    for (std::uint32_t i : send_own[q]) {
      double* r = send_buffer_.data() + at * kBuildRecord;
      r[0] = bitsAsDouble(own_keys[i]);
      r[1] = own.x[i], r[2] = own.y[i], r[3] = own.z[i];
      r[4] = own.vx[i], r[5] = own.vy[i], r[6] = own.vz[i];
      r[7] = own.radius[i];
      ++at;
    }
  exchangeRecords(comm_, kBuildRecord, send_buffer_, send_counts_, recv_counts_, recv_buffer_);
  const std::size_t n_recv = recv_buffer_.size() / kBuildRecord;

  // Own and ghosts merged in key order: entry k < n_own is own particle k, else ghost k − n_own. (A cell's
  // particles all come from its one owner, which sends them in key order, so the list's stable binning would
  // see each cell in the global order anyway; the merge also makes the local order the global one.)
  std::vector<std::uint64_t> key(n_own + n_recv);
  for (std::size_t i = 0; i < n_own; ++i) key[i] = own_keys[i];
  for (std::size_t g = 0; g < n_recv; ++g) key[n_own + g] = doubleAsBits<std::uint64_t>(recv_buffer_[g * kBuildRecord]);
  std::vector<std::uint32_t> order(key.size());
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return key[a] < key[b]; });

  local = Particles();
  local.mass = own.mass;
  local.resize(order.size());
  local_keys.resize(order.size());
  is_own.assign(order.size(), 0);
  std::vector<std::uint32_t> own_local(n_own);
  ghost_slot_.assign(n_recv, 0);
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::uint32_t e = order[k];
    local_keys[k] = key[e];
    if (e < n_own) {
      own_local[e] = static_cast<std::uint32_t>(k);
      is_own[k] = 1;
      local.x[k] = own.x[e], local.y[k] = own.y[e], local.z[k] = own.z[e];
      local.vx[k] = own.vx[e], local.vy[k] = own.vy[e], local.vz[k] = own.vz[e];
      local.radius[k] = own.radius[e];
      local.id[k] = own.id[e];
    } else {
      const double* r = recv_buffer_.data() + (e - n_own) * kBuildRecord;
      ghost_slot_[e - n_own] = static_cast<std::uint32_t>(k);
      local.x[k] = r[1], local.y[k] = r[2], local.z[k] = r[3];
      local.vx[k] = r[4], local.vy[k] = r[5], local.vz[k] = r[6];
      local.radius[k] = r[7];
      local.id[k] = -1;  // a ghost: not this rank's
    }
  }
  send_local_.clear();
  for (std::size_t q = 0; q < usize; ++q)
    for (std::uint32_t i : send_own[q]) send_local_.push_back(own_local[i]);
  // The update's counts and displacements, in doubles (fixed until the next build: update() allocates nothing).
  update_send_counts_ = scaled(send_counts_, kUpdateRecord);
  update_recv_counts_ = scaled(recv_counts_, kUpdateRecord);
  exclusiveScan(send_counts_, update_send_displs_, kUpdateRecord);
  exclusiveScan(recv_counts_, update_recv_displs_, kUpdateRecord);
  send_partners_.clear();
  recv_partners_.clear();
  for (int q = 0; q < size_; ++q) {
    if (send_counts_[static_cast<std::size_t>(q)] > 0) send_partners_.push_back(q);
    if (recv_counts_[static_cast<std::size_t>(q)] > 0) recv_partners_.push_back(q);
  }
  requests_.resize(send_partners_.size() + recv_partners_.size());
}

void HaloExchange::update(Particles& local) {
  const std::size_t n_send = send_local_.size(), n_recv = ghost_slot_.size();
  send_buffer_.resize(n_send * kUpdateRecord);
  for (std::size_t s = 0; s < n_send; ++s) {
    const std::uint32_t i = send_local_[s];
    double* r = send_buffer_.data() + s * kUpdateRecord;
    r[0] = local.x[i], r[1] = local.y[i], r[2] = local.z[i];
    r[3] = local.vx[i], r[4] = local.vy[i], r[5] = local.vz[i];
  }
  recv_buffer_.resize(n_recv * kUpdateRecord);
  // Point to point with the ranks that share a halo only (a handful, whatever R is), not a collective over all.
  std::size_t posted = 0;
  for (int q : recv_partners_) {
    const auto u = static_cast<std::size_t>(q);
    MPI_Irecv(recv_buffer_.data() + update_recv_displs_[u], update_recv_counts_[u], MPI_DOUBLE, q, kUpdateTag, comm_,
              &requests_[posted++]);
  }
  for (int q : send_partners_) {
    const auto u = static_cast<std::size_t>(q);
    MPI_Isend(send_buffer_.data() + update_send_displs_[u], update_send_counts_[u], MPI_DOUBLE, q, kUpdateTag, comm_,
              &requests_[posted++]);
  }
  MPI_Waitall(static_cast<int>(posted), requests_.data(), MPI_STATUSES_IGNORE);
  for (std::size_t g = 0; g < n_recv; ++g) {
    const std::uint32_t k = ghost_slot_[g];
    const double* r = recv_buffer_.data() + g * kUpdateRecord;
    local.x[k] = r[0], local.y[k] = r[1], local.z[k] = r[2];
    local.vx[k] = r[3], local.vy[k] = r[4], local.vz[k] = r[5];
  }
  bytes_sent_ = n_send * kUpdateRecord * sizeof(double);
  messages_sent_ = send_partners_.size();
}

}  // namespace jamflow::parallel
