// DistributedSystem: a System per rank, with its Domain over MPI (distributed_system.hpp).
#include "jamflow/parallel/distributed_system.hpp"

#include <algorithm>
#include <utility>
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
  const NeighborList& list = whole.neighborList();
  const std::size_t n_all = all.size();
  whole_size_ = n_all;
  // Until the first build, a particle belongs to the rank of the cell it is in now, and a rank's ghosts are the
  // partners its own rows list: any split works while the rows are fixed. The keys are the places in the whole
  // system's storage, which orders them as parallel::migrate's keys do.
  const int n = decomposition_.cellsPerSide();
  const double inv_width = NeighborList::inverseCellWidth(whole.box().length(), n);
  std::vector<int> owner(n_all);
  for (std::size_t i = 0; i < n_all; ++i)
    owner[i] = decomposition_.rankOfCell(NeighborList::cellOf(all.x[i], all.y[i], all.z[i], n, inv_width));
  const std::uint32_t stride = list.ellStride();
  const std::uint32_t* count = list.counts();
  std::vector<std::uint32_t> rows(n_all * stride);  // the whole system's rows (ELL)
  for (std::size_t i = 0; i < n_all; ++i) list.ellRow(i, stride, rows.data() + i * stride);
  const auto usize = static_cast<std::size_t>(size_);
  std::vector<char> held(n_all, 0);                    // own or a ghost of this rank
  std::vector<std::vector<std::uint32_t>> send(usize);  // whole-system indices, then local ones
  std::vector<std::vector<char>> sent(usize);
  for (std::size_t i = 0; i < n_all; ++i) {
    const int q = owner[i];
    if (q == rank_) held[i] = 1;
    for (std::uint32_t k = 0; k < count[i]; ++k) {
      const std::uint32_t j = rows[i * stride + k];
      const int o = owner[static_cast<std::size_t>(j)];
      if (q == rank_ && o != rank_) held[j] = 1;
      if (o == rank_ && q != rank_) {
        auto& mark = sent[static_cast<std::size_t>(q)];
        if (mark.empty()) mark.assign(n_all, 0);
        if (!mark[j]) send[static_cast<std::size_t>(q)].push_back(j), mark[j] = 1;
      }
    }
  }
  std::vector<std::uint32_t> local_of(n_all, 0);
  std::vector<std::uint32_t> picked;
  for (std::size_t i = 0; i < n_all; ++i)
    if (held[i]) local_of[i] = static_cast<std::uint32_t>(picked.size()), picked.push_back(static_cast<std::uint32_t>(i));
  Particles local;
  local.mass = all.mass;
  local.resize(picked.size());
  keys_.resize(picked.size());
  is_own_.assign(picked.size(), 0);
  std::vector<std::vector<std::uint32_t>> ghosts(usize);
  for (std::size_t k = 0; k < picked.size(); ++k) {
    const std::uint32_t i = picked[k];
    local.copyParticle(all, i, k);
    keys_[k] = i;
    const int o = owner[i];
    if (o == rank_) is_own_[k] = 1;
    else ghosts[static_cast<std::size_t>(o)].push_back(static_cast<std::uint32_t>(k));
  }
  for (auto& to : send) {
    std::sort(to.begin(), to.end());
    for (auto& j : to) j = local_of[j];
  }
  halo_.adopt(send, ghosts);
  // The own rows, in local indices (the same partners in the same order, the near prefix and its schedule).
  NeighborList::State rows_here;
  rows_here.stride = stride;
  rows_here.build_strain = list.buildStrain();
  rows_here.builds = list.builds();
  rows_here.count.assign(picked.size(), 0);
  rows_here.index.assign(picked.size() * stride, 0);
  if (list.nearValid()) {
    rows_here.near.assign(picked.size(), 0);
    rows_here.filter = list.nearFilter();
  }
  for (std::size_t k = 0; k < picked.size(); ++k) {
    if (!is_own_[k]) continue;
    const std::uint32_t i = picked[k];
    rows_here.count[k] = count[i];
    for (std::uint32_t m = 0; m < count[i]; ++m) rows_here.index[k * stride + m] = local_of[rows[i * stride + m]];
    if (list.nearValid()) rows_here.near[k] = list.nearCounts()[i];
  }
  local_.particles() = std::move(local);
  local_.neighborList().restore(std::move(rows_here));
  // One contact distance only where the whole system has one radius: a rank of a bidisperse system that happens
  // to hold one size must take the general path, as the whole system does (Hertz's R_eff rounds otherwise).
  const auto [lo, hi] = std::minmax_element(all.radius.begin(), all.radius.end());
  whole_uniform_ = lo != all.radius.end() && *lo == *hi;
  if (whole_uniform_) local_.neighborList().noteRadii(local_.particles());
  local_.setDomain(this);
}

ContactMeasures DistributedSystem::evaluateForces(bool measure) {
  const ContactMeasures mine = local_.evaluateForces(measure);
  return measure ? sumOverRanks(mine) : mine;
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

const std::vector<std::uint32_t>& DistributedSystem::placesOf(const std::vector<double>& recv, std::size_t width,
                                                               std::size_t key_at) {
  // The records arrive rank by rank, each rank's own particles in key order: the same sequence until the next
  // list build, so the sort is done once per build.
  const std::size_t n = recv.size() / width;
  if (places_builds_ == local_.neighborList().builds() && places_.size() == n) return places_;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> by_key(n);
  for (std::size_t r = 0; r < n; ++r)
    by_key[r] = {doubleAsBits<std::uint64_t>(recv[r * width + key_at]), static_cast<std::uint32_t>(r)};
  std::sort(by_key.begin(), by_key.end());
  places_.resize(n);
  record_at_.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    places_[by_key[k].second] = static_cast<std::uint32_t>(k);
    record_at_[k] = by_key[k].second;
  }
  places_builds_ = local_.neighborList().builds();
  return places_;
}

void DistributedSystem::gatherParticlesInto(Particles& whole) {
  local_.settle();
  const Particles& local = local_.particles();
  const std::size_t n_own = ownCount();
  std::vector<double>& send = light_send_;
  send.resize(n_own * kParticleRecord);
  std::size_t at = 0;
  for (std::size_t k = 0; k < local.size(); ++k)
    if (is_own_[k]) writeParticleRecord(send.data() + (at++) * kParticleRecord, local, k, keys_[k]);
  const std::vector<double> recv = gatherOnRoot(comm_, send);
  whole.mass = local.mass;
  if (rank_ != 0) return;
  const std::size_t n = recv.size() / kParticleRecord;
  placesOf(recv, kParticleRecord, kParticleReals + 4);
  if (whole.size() != n) whole.resize(n);
  // Place by place (each record read once, every array written in order), not record by record (21 arrays
  // written at scattered places): the gather's cost on rank 0 at N = 80000.
  for (std::size_t i = 0; i < n; ++i)
    readParticleRecord(recv.data() + static_cast<std::size_t>(record_at_[i]) * kParticleRecord, whole, i);
}

Particles DistributedSystem::gather() {
  Particles whole;
  gatherParticlesInto(whole);
  return whole;
}

void DistributedSystem::watchTracers(const std::vector<std::int64_t>& ids) {
  is_tracer_.assign(whole_size_, 0);
  for (const std::int64_t id : ids) {
    if (id < 0 || static_cast<std::size_t>(id) >= whole_size_) throw std::logic_error("DistributedSystem: tracer id out of range");
    is_tracer_[static_cast<std::size_t>(id)] = 1;
  }
  watched_ = static_cast<std::size_t>(std::count(is_tracer_.begin(), is_tracer_.end(), 1));
  tracer_slot_.clear();
  own_tracers_builds_ = ~std::uint64_t{0};
}

void DistributedSystem::gatherCorrelatorView(System& whole) {
  // Id, the fluctuation velocity's inputs (v, y) and the nonaffine displacement of each own tracer: what the
  // correlators read (OnTheFlyAnalysis::sample).
  constexpr std::size_t kWidth = 8;
  if (is_tracer_.empty()) throw std::logic_error("DistributedSystem: Gather::correlators before watchTracers");
  local_.settle();
  const Particles& local = local_.particles();
  // This rank's own tracers: the same local indices until the next list build.
  if (own_tracers_builds_ != local_.neighborList().builds()) {
    own_tracers_.clear();
    for (std::size_t k = 0; k < local.size(); ++k)
      if (is_own_[k] && is_tracer_[static_cast<std::size_t>(local.id[k])]) own_tracers_.push_back(static_cast<std::uint32_t>(k));
    own_tracers_builds_ = local_.neighborList().builds();
  }
  std::vector<double>& send = light_send_;
  send.clear();
  for (const std::uint32_t k : own_tracers_)
    send.insert(send.end(), {bitsAsDouble(local.id[k]), local.vx[k], local.vy[k], local.vz[k], local.y[k],
                             local.dx_na[k], local.dy_na[k], local.dz_na[k]});
  const std::vector<double> recv = gatherOnRoot(comm_, send);
  if (rank_ != 0) return;
  Particles& p = whole.particles();
  if (p.size() != whole_size_) throw std::logic_error("DistributedSystem: the mirror does not hold the whole system");
  // Where each tracer sits in `whole`: kept while `whole`'s order stands (checked id by id), found again when a
  // state gather or the caller reordered it.
  const std::size_t count = recv.size() / kWidth;
  if (count != watched_) throw std::logic_error("DistributedSystem: a watched tracer has no owner");
  std::vector<std::int64_t> ids(count);
  for (std::size_t r = 0; r < count; ++r) ids[r] = doubleAsBits<std::int64_t>(recv[r * kWidth]);
  std::sort(ids.begin(), ids.end());
  bool placed = tracer_slot_.size() == count;
  for (std::size_t t = 0; placed && t < count; ++t) placed = p.id[tracer_slot_[t]] == ids[t];
  if (!placed) {
    tracer_slot_.assign(count, ~std::uint32_t{0});
    for (std::size_t i = 0; i < p.size(); ++i) {
      const auto at = std::lower_bound(ids.begin(), ids.end(), p.id[i]);
      if (at != ids.end() && *at == p.id[i]) tracer_slot_[static_cast<std::size_t>(at - ids.begin())] = static_cast<std::uint32_t>(i);
    }
    for (const std::uint32_t slot : tracer_slot_)
      if (slot == ~std::uint32_t{0}) throw std::logic_error("DistributedSystem: a tracer is missing from the mirror");
  }
  for (std::size_t r = 0; r < count; ++r) {
    const double* v = recv.data() + r * kWidth;
    const auto t = static_cast<std::size_t>(std::lower_bound(ids.begin(), ids.end(), doubleAsBits<std::int64_t>(v[0])) - ids.begin());
    const std::uint32_t i = tracer_slot_[t];
    p.vx[i] = v[1], p.vy[i] = v[2], p.vz[i] = v[3], p.y[i] = v[4];
    p.dx_na[i] = v[5], p.dy_na[i] = v[6], p.dz_na[i] = v[7];
  }
  mirrorClock(whole);
}

void DistributedSystem::mirrorClock(System& whole) const {
  whole.box() = local_.box();
  whole.setStepCount(local_.stepCount());
  whole.neighborList().setBuildCount(local_.neighborList().builds());
}

void DistributedSystem::gatherInto(System& whole, Gather what) {
  if (what == Gather::correlators) return gatherCorrelatorView(whole);
  if (what == Gather::state) {  // into the mirror's own arrays (no new 21 arrays of N at every thermo row)
    Particles elsewhere;
    gatherParticlesInto(rank_ == 0 ? whole.particles() : elsewhere);
    if (rank_ != 0) return;
    whole.noteReordered();  // the order of the last list build, which correlator gathers since did not bring
    mirrorClock(whole);
    return;
  }
  Particles gathered = gather();
  // Each own row as [key, count, near count, partner keys ...], gathered on rank 0 and turned into places in
  // the key order of the gathered particles.
  const Particles& local = local_.particles();
  const NeighborList& list = local_.neighborList();
  const bool near = list.nearValid();
  const std::uint32_t stride = list.ellStride();
  std::vector<std::uint32_t> row(stride);
  std::vector<double> send;
  for (std::size_t k = 0; k < local.size(); ++k) {
    if (!is_own_[k]) continue;
    list.ellRow(k, stride, row.data());
    const std::uint32_t c = list.counts()[k];
    send.push_back(bitsAsDouble(keys_[k]));
    send.push_back(c);
    send.push_back(near ? list.nearCounts()[k] : 0);
    for (std::uint32_t m = 0; m < c; ++m) send.push_back(bitsAsDouble(keys_[row[m]]));
  }
  const std::vector<double> recv = gatherOnRoot(comm_, send);
  if (rank_ != 0) return;
  // The rows arrive in the particles' sequence (rank by rank, each in key order): record r goes to places_[r],
  // the place gather() just used; a partner's key becomes its place by a search in the keys of those places.
  const std::size_t n = gathered.size();
  std::vector<std::size_t> row_of(n);
  std::vector<std::uint64_t> key_of(n);  // ascending: the keys in storage order
  std::uint32_t most = 0;
  for (std::size_t at = 0, r = 0; at < recv.size(); ++r) {
    row_of[places_[r]] = at;
    key_of[places_[r]] = doubleAsBits<std::uint64_t>(recv[at]);
    most = std::max(most, static_cast<std::uint32_t>(recv[at + 1]));
    at += 3 + static_cast<std::size_t>(recv[at + 1]);
  }
  auto place = [&](std::uint64_t key) {
    return static_cast<std::uint32_t>(std::lower_bound(key_of.begin(), key_of.end(), key) - key_of.begin());
  };
  NeighborList::State rows;
  rows.stride = std::max<std::uint32_t>(most, 1);  // any stride that holds every row (a checkpoint sets its own)
  rows.build_strain = list.buildStrain();
  rows.builds = list.builds();
  rows.count.resize(n);
  rows.index.assign(n * rows.stride, 0);
  if (near) {
    rows.near.resize(n);
    rows.filter = list.nearFilter();
  }
  for (std::size_t g = 0; g < n; ++g) {
    const double* r = recv.data() + row_of[g];
    const auto c = static_cast<std::uint32_t>(r[1]);
    rows.count[g] = c;
    if (near) rows.near[g] = static_cast<std::uint32_t>(r[2]);
    for (std::uint32_t m = 0; m < c; ++m) rows.index[g * rows.stride + m] = place(doubleAsBits<std::uint64_t>(r[3 + m]));
  }
  whole.particles() = std::move(gathered);
  whole.noteReordered();
  mirrorClock(whole);
  whole.neighborList().restore(std::move(rows));  // the rows, with the build count and strain they carry
  whole.neighborList().noteRadii(whole.particles());
}

void DistributedSystem::maxOverRanks(double* values, int count) {
  MPI_Allreduce(MPI_IN_PLACE, values, count, MPI_DOUBLE, MPI_MAX, comm_);
}

void DistributedSystem::rebuild(Particles& local, NeighborList& list, const LeesEdwardsBox& box) {
  // A blown-up state has no cell: say so as the single process's build does, before anything is sent.
  NeighborList::requireFinitePositions(local, is_own_.data());
  // This rank's own particles (in key order), then each to the owner of its new cell with its new key.
  const std::size_t n_own = ownCount();
  Particles own;
  own.mass = local.mass;
  own.resize(n_own);
  std::vector<std::uint64_t> own_keys(n_own);
  std::size_t at = 0;
  for (std::size_t k = 0; k < local.size(); ++k)
    if (is_own_[k]) {
      own.copyParticle(local, k, at);
      own_keys[at++] = keys_[k];
    }
  migrate(comm_, decomposition_, box, own, own_keys);
  halo_.build(own, own_keys, box, list.listRadius(), local, keys_, is_own_);
  list.buildWithoutSorting(local, box, is_own_.data());
  if (!whole_uniform_) list.useGeneralRadii();
}

void DistributedSystem::refreshGhosts(Particles& local, bool velocities) {
  if (velocities)
    halo_.refresh(local, {&Particles::fx, &Particles::fy, &Particles::fz, &Particles::vx, &Particles::vy, &Particles::vz});
  else
    halo_.refresh(local, {&Particles::fx, &Particles::fy, &Particles::fz});
}

}  // namespace jamflow::parallel
