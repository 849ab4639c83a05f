// HaloExchange: ghosts as exact copies, merged in key order (halo_exchange.hpp).
#include "jamflow/parallel/halo_exchange.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>

#include "jamflow/neighbor_list.hpp"
#include "jamflow/parallel/records.hpp"

namespace jamflow::parallel {

namespace {
constexpr int kBuildRecord = static_cast<int>(kParticleRecord);  // a ghost is the whole particle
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
  const double inv_width = NeighborList::inverseCellWidth(box.length(), n);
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
    for (std::uint32_t i : send_own[q]) writeParticleRecord(send_buffer_.data() + (at++) * kBuildRecord, own, i, own_keys[i]);
  exchangeRecords(comm_, kBuildRecord, send_buffer_, send_counts_, recv_counts_, recv_buffer_);
  const std::size_t n_recv = recv_buffer_.size() / kBuildRecord;

  // Own and ghosts merged in key order: entry k < n_own is own particle k, else ghost k − n_own. (A cell's
  // particles all come from its one owner, which sends them in key order, so the list's stable binning would
  // see each cell in the global order anyway; the merge also makes the local order the global one.)
  std::vector<std::uint64_t> key(n_own + n_recv);
  for (std::size_t i = 0; i < n_own; ++i) key[i] = own_keys[i];
  for (std::size_t g = 0; g < n_recv; ++g) key[n_own + g] = recordKey(recv_buffer_.data() + g * kBuildRecord);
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
      local.copyParticle(own, e, k);
    } else {
      // A ghost is a whole copy (every array), so that stepping it locally gives its owner's bits until the
      // forces, which only the owner can sum, are refreshed (refresh()).
      ghost_slot_[e - n_own] = static_cast<std::uint32_t>(k);
      readParticleRecord(recv_buffer_.data() + (e - n_own) * kBuildRecord, local, k);
    }
  }
  send_local_.clear();
  for (std::size_t q = 0; q < usize; ++q)
    for (std::uint32_t i : send_own[q]) send_local_.push_back(own_local[i]);
  setPlan();
}

void HaloExchange::adopt(const std::vector<std::vector<std::uint32_t>>& send,
                         const std::vector<std::vector<std::uint32_t>>& ghosts) {
  const auto usize = static_cast<std::size_t>(size_);
  send_counts_.assign(usize, 0);
  recv_counts_.assign(usize, 0);
  send_local_.clear();
  ghost_slot_.clear();
  for (std::size_t q = 0; q < usize; ++q) {
    send_counts_[q] = static_cast<int>(send[q].size());
    recv_counts_[q] = static_cast<int>(ghosts[q].size());
    send_local_.insert(send_local_.end(), send[q].begin(), send[q].end());
    ghost_slot_.insert(ghost_slot_.end(), ghosts[q].begin(), ghosts[q].end());
  }
  setPlan();
}

void HaloExchange::setPlan() {
  send_partners_.clear();
  recv_partners_.clear();
  for (int q = 0; q < size_; ++q) {
    if (send_counts_[static_cast<std::size_t>(q)] > 0) send_partners_.push_back(q);
    if (recv_counts_[static_cast<std::size_t>(q)] > 0) recv_partners_.push_back(q);
  }
  // Room for the widest refresh, so that refresh() allocates nothing until the next build.
  send_buffer_.resize(send_local_.size() * kMaxRefreshFields);
  recv_buffer_.resize(ghost_slot_.size() * kMaxRefreshFields);
  requests_.resize(send_partners_.size() + recv_partners_.size());
}

void HaloExchange::update(Particles& local) {
  refresh(local, {&Particles::x, &Particles::y, &Particles::z, &Particles::vx, &Particles::vy, &Particles::vz});
}

void HaloExchange::refresh(Particles& local, std::initializer_list<Field> fields) {
  const auto width = static_cast<int>(fields.size());
  if (fields.size() > kMaxRefreshFields) throw std::logic_error("HaloExchange::refresh: too many fields");
  const std::size_t n_send = send_local_.size(), n_recv = ghost_slot_.size();
  for (std::size_t s = 0; s < n_send; ++s) {
    const std::uint32_t i = send_local_[s];
    double* r = send_buffer_.data() + s * fields.size();
    for (const Field f : fields) *r++ = (local.*f)[i];
  }
  // Point to point with the ranks that share a halo only (a handful, whatever R is), not a collective over all.
  // Each partner's records are contiguous, in rank order, as the build received them.
  std::size_t posted = 0, recv_at = 0, send_at = 0;
  for (int q : recv_partners_) {
    const int count = recv_counts_[static_cast<std::size_t>(q)] * width;
    MPI_Irecv(recv_buffer_.data() + recv_at, count, MPI_DOUBLE, q, kUpdateTag, comm_, &requests_[posted++]);
    recv_at += static_cast<std::size_t>(count);
  }
  for (int q = 0; q < size_; ++q) {
    const int count = send_counts_[static_cast<std::size_t>(q)] * width;
    if (count > 0) MPI_Isend(send_buffer_.data() + send_at, count, MPI_DOUBLE, q, kUpdateTag, comm_, &requests_[posted++]);
    send_at += static_cast<std::size_t>(count);
  }
  MPI_Waitall(static_cast<int>(posted), requests_.data(), MPI_STATUSES_IGNORE);
  for (std::size_t g = 0; g < n_recv; ++g) {
    const std::uint32_t k = ghost_slot_[g];
    const double* r = recv_buffer_.data() + g * fields.size();
    for (const Field f : fields) (local.*f)[k] = *r++;
  }
  bytes_sent_ = n_send * fields.size() * sizeof(double);
  messages_sent_ = send_partners_.size();
}

}  // namespace jamflow::parallel
