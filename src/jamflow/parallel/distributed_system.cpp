// DistributedSystem: a System per rank, with its Domain over MPI (distributed_system.hpp).
#include "jamflow/parallel/distributed_system.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>

#include "jamflow/parallel/migration.hpp"
#include "jamflow/parallel/records.hpp"

namespace jamflow::parallel {

namespace {
// ContactMeasures as doubles: elastic 6, dashpot 6, energy, dissipation, contacts, max overlap.
constexpr int kMeasureDoubles = 16;
void toDoubles(const ContactMeasures& m, double* d) {
  std::copy(m.elastic.begin(), m.elastic.end(), d);
  std::copy(m.dashpot.begin(), m.dashpot.end(), d + 6);
  d[12] = m.elastic_energy, d[13] = m.dissipation, d[14] = m.contacts, d[15] = m.max_overlap;
}
ContactMeasures fromDoubles(const double* d) {
  ContactMeasures m;
  std::copy(d, d + 6, m.elastic.begin());
  std::copy(d + 6, d + 12, m.dashpot.begin());
  m.elastic_energy = d[12], m.dissipation = d[13], m.contacts = d[14], m.max_overlap = d[15];
  return m;
}
}  // namespace

DistributedSystem::DistributedSystem(MPI_Comm comm, const System& whole, const ProcessorGrid& grid)
    : comm_(comm),
      decomposition_(grid, NeighborList::cellsPerSide(whole.box().length(), whole.neighborList().listRadius())),
      halo_(comm, decomposition_),
      local_(whole) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
  if (grid.ranks() != size_) throw std::logic_error("DistributedSystem: the processor grid does not match the ranks");
  const Particles& all = whole.particles();
  const LeesEdwardsBox& box = whole.box();
  // The whole system is stored sorted by cell (its last build, at these positions): its keys are cell · 2^32 +
  // place in the cell, as parallel::migrate numbers them.
  const int n = decomposition_.cellsPerSide();
  const double inv_width = n / box.length();
  std::vector<std::uint32_t> in_cell(static_cast<std::size_t>(n) * n * n, 0);
  std::vector<std::uint32_t> mine;
  std::vector<std::uint64_t> own_keys;
  std::uint32_t last_cell = 0;
  for (std::size_t i = 0; i < all.size(); ++i) {
    const std::uint32_t c = NeighborList::cellOf(all.x[i], all.y[i], all.z[i], n, inv_width);
    if (c < last_cell)
      throw std::logic_error("DistributedSystem: the whole system is not stored by cell (no list build here)");
    last_cell = c;
    const std::uint64_t key = (static_cast<std::uint64_t>(c) << 32) | in_cell[c]++;
    if (decomposition_.rankOfCell(c) == rank_) {
      mine.push_back(static_cast<std::uint32_t>(i));
      own_keys.push_back(key);
    }
  }
  Particles own;
  own.mass = all.mass;
  own.resize(mine.size());
  std::vector<double> record(kParticleRecord);
  for (std::size_t k = 0; k < mine.size(); ++k) {
    writeParticleRecord(record.data(), all, mine[k], own_keys[k]);
    readParticleRecord(record.data(), own, k);
  }
  Particles& local = local_.particles();
  halo_.build(own, own_keys, box, whole.neighborList().listRadius(), local, keys_, is_own_);
  local_.neighborList().buildWithoutSorting(local, local_.box(), is_own_.data());
  local_.setDomain(this);
  // The whole system's last evaluation, on this rank's rows: partitions the near prefix as it did, at the same
  // positions, and refreshes the ghosts' forces.
  local_.evaluateForces(false);
}

std::size_t DistributedSystem::ownCount() const {
  return static_cast<std::size_t>(std::count(is_own_.begin(), is_own_.end(), 1));
}

ContactMeasures DistributedSystem::step(bool measure, bool observed) {
  const ContactMeasures mine = local_.step(measure, observed);
  return measure ? sumOverRanks(mine) : mine;
}

ContactMeasures DistributedSystem::sumOverRanks(const ContactMeasures& mine) {
  double d[kMeasureDoubles];
  toDoubles(mine, d);
  std::vector<double> all(static_cast<std::size_t>(kMeasureDoubles) * static_cast<std::size_t>(size_));
  MPI_Allgather(d, kMeasureDoubles, MPI_DOUBLE, all.data(), kMeasureDoubles, MPI_DOUBLE, comm_);
  // In rank order on every rank: every rank has the same bits.
  ContactMeasures total = fromDoubles(all.data());
  for (int q = 1; q < size_; ++q) total += fromDoubles(all.data() + static_cast<std::size_t>(q) * kMeasureDoubles);
  return total;
}

Particles DistributedSystem::gather() {
  local_.settle();
  const Particles& local = local_.particles();
  const std::size_t n_own = ownCount();
  std::vector<double> send(n_own * kParticleRecord);
  std::size_t at = 0;
  for (std::size_t k = 0; k < local.size(); ++k)
    if (is_own_[k]) writeParticleRecord(send.data() + (at++) * kParticleRecord, local, k, keys_[k]);
  const int send_doubles = static_cast<int>(send.size());
  std::vector<int> counts(static_cast<std::size_t>(size_), 0), displs;
  MPI_Gather(&send_doubles, 1, MPI_INT, counts.data(), 1, MPI_INT, 0, comm_);
  exclusiveScan(counts, displs, 1);
  std::vector<double> recv;
  if (rank_ == 0) recv.resize(static_cast<std::size_t>(displs.back()) + static_cast<std::size_t>(counts.back()));
  MPI_Gatherv(send.data(), send_doubles, MPI_DOUBLE, recv.data(), counts.data(), displs.data(), MPI_DOUBLE, 0, comm_);
  Particles whole;
  whole.mass = local.mass;
  if (rank_ != 0) return whole;
  const std::size_t n = recv.size() / kParticleRecord;
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
    return recordKey(recv.data() + a * kParticleRecord) < recordKey(recv.data() + b * kParticleRecord);
  });
  whole.resize(n);
  for (std::size_t k = 0; k < n; ++k) readParticleRecord(recv.data() + order[k] * kParticleRecord, whole, k);
  return whole;
}

void DistributedSystem::maxOverRanks(double* values, int count) {
  MPI_Allreduce(MPI_IN_PLACE, values, count, MPI_DOUBLE, MPI_MAX, comm_);
}

void DistributedSystem::rebuild(Particles& local, NeighborList& list, const LeesEdwardsBox& box) {
  // This rank's own particles (in key order), then each to the owner of its new cell with its new key.
  const std::size_t n_own = ownCount();
  Particles own;
  own.mass = local.mass;
  own.resize(n_own);
  std::vector<std::uint64_t> own_keys(n_own);
  std::vector<double> record(kParticleRecord);
  std::size_t at = 0;
  for (std::size_t k = 0; k < local.size(); ++k)
    if (is_own_[k]) {
      writeParticleRecord(record.data(), local, k, keys_[k]);
      own_keys[at] = readParticleRecord(record.data(), own, at);
      ++at;
    }
  migrate(comm_, decomposition_, box, own, own_keys);
  halo_.build(own, own_keys, box, list.listRadius(), local, keys_, is_own_);
  list.buildWithoutSorting(local, box, is_own_.data());
}

void DistributedSystem::refreshGhosts(Particles& local, bool velocities) {
  if (velocities)
    halo_.refresh(local, {&Particles::fx, &Particles::fy, &Particles::fz, &Particles::vx, &Particles::vy, &Particles::vz});
  else
    halo_.refresh(local, {&Particles::fx, &Particles::fy, &Particles::fz});
}

}  // namespace jamflow::parallel
