// Migration at a list build: particles to the owners of their cells, new keys in the global order (migration.hpp).
#include "jamflow/parallel/migration.hpp"

#include <algorithm>
#include <numeric>

#include "jamflow/neighbor_list.hpp"
#include "jamflow/parallel/records.hpp"

namespace jamflow::parallel {

namespace {
constexpr std::size_t kRecord = kParticleRecord;
}  // namespace

void migrate(MPI_Comm comm, const Decomposition& decomposition, const LeesEdwardsBox& box, Particles& own,
             std::vector<std::uint64_t>& keys) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  const auto usize = static_cast<std::size_t>(size);
  const int n = decomposition.cellsPerSide();
  const double inv_width = NeighborList::inverseCellWidth(box.length(), n);
  const std::size_t count = own.size();
  std::vector<int> destination(count);
  std::vector<int> send_counts(usize, 0), recv_counts;
  for (std::size_t i = 0; i < count; ++i) {
    destination[i] = decomposition.rankOfCell(NeighborList::cellOf(own.x[i], own.y[i], own.z[i], n, inv_width));
    ++send_counts[static_cast<std::size_t>(destination[i])];
  }
  // Pack by destination, each destination's particles in their old key order (they are stored in it).
  std::vector<int> at;
  exclusiveScan(send_counts, at, 1);
  std::vector<double> send(count * kRecord), recv;
  for (std::size_t i = 0; i < count; ++i)
    writeParticleRecord(send.data() + static_cast<std::size_t>(at[static_cast<std::size_t>(destination[i])]++) * kRecord,
                        own, i, keys[i]);
  exchangeRecords(comm, static_cast<int>(kRecord), send, send_counts, recv_counts, recv);
  const std::size_t incoming = recv.size() / kRecord;

  // The new global order restricted to this rank: by (cell, old key), as the single-process counting sort.
  std::vector<std::uint32_t> cell(incoming);
  std::vector<std::uint64_t> old_key(incoming);
  for (std::size_t k = 0; k < incoming; ++k) {
    const double* r = recv.data() + k * kRecord;
    cell[k] = NeighborList::storageCellOf(r[0], r[1], r[2], n, inv_width);
    old_key[k] = recordKey(r);
  }
  std::vector<std::uint32_t> order(incoming);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return cell[a] != cell[b] ? cell[a] < cell[b] : old_key[a] < old_key[b];
  });
  const double mass = own.mass;
  own = Particles();
  own.mass = mass;
  own.resize(incoming);
  keys.resize(incoming);
  std::uint32_t in_cell = 0;
  for (std::size_t k = 0; k < incoming; ++k) {
    const std::uint32_t e = order[k];
    readParticleRecord(recv.data() + static_cast<std::size_t>(e) * kRecord, own, k);
    in_cell = k > 0 && cell[order[k - 1]] == cell[e] ? in_cell + 1 : 0;
    keys[k] = (static_cast<std::uint64_t>(cell[e]) << 32) | in_cell;
  }
}

}  // namespace jamflow::parallel
