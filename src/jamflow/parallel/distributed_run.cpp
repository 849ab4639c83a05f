// DistributedRun: the PointStepper over MPI ranks (distributed_run.hpp).
#include "jamflow/parallel/distributed_run.hpp"

#include <cstdint>
#include <cstdio>
#include <exception>
#include <limits>
#include <stdexcept>
#include <utility>

#include "jamflow/analysis/on_the_fly.hpp"
#include "jamflow/config.hpp"
#include "jamflow/errors.hpp"
#include "jamflow/neighbor_list.hpp"

namespace jamflow::parallel {

DistributedRun::DistributedRun(MPI_Comm comm, std::string grid) : comm_(comm), grid_text_(std::move(grid)) {
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
  MPI_Comm here;
  MPI_Comm_split_type(comm_, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &here);
  MPI_Comm_size(here, &ranks_here_);
  MPI_Comm_free(&here);
  // The shape and the product now, before anything is written; the cells per side at start().
  if (!grid_text_.empty()) parseProcessorGrid(grid_text_, size_, std::numeric_limits<int>::max());
}

void DistributedRun::checkConfig(const Config& cfg) {
  if (!grid_text_.empty())
    parseProcessorGrid(grid_text_, size_, NeighborList::cellsPerSide(cfg.boxLength(), cfg.largeDiameter() + cfg.skin));
}

std::string firstFailureOf(MPI_Comm comm, const std::string& error) {
  int rank = 0, size = 1;
  MPI_Comm_rank(comm, &rank);
  MPI_Comm_size(comm, &size);
  int first = error.empty() ? size : rank;
  MPI_Allreduce(MPI_IN_PLACE, &first, 1, MPI_INT, MPI_MIN, comm);
  if (first == size) return "";
  std::string text = rank == first ? error : std::string();
  unsigned long long length = text.size();
  MPI_Bcast(&length, 1, MPI_UNSIGNED_LONG_LONG, first, comm);
  text.resize(length);
  MPI_Bcast(text.data(), static_cast<int>(length), MPI_CHAR, first, comm);
  return text.empty() ? "the set-up failed on rank " + std::to_string(first) : text;
}

std::string DistributedRun::firstFailure(const std::string& error) {
  agreed_ = true;
  return firstFailureOf(comm_, error);
}

namespace {
// FNV-1a over every array of every particle and the box's strain: equal on two ranks only if their states are.
std::uint64_t stateHash(const System& s) {
  std::uint64_t h = 1469598103934665603ull;
  auto add = [&h](const void* data, std::size_t bytes) {
    const auto* b = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < bytes; ++i) h = (h ^ b[i]) * 1099511628211ull;
  };
  const Particles& p = s.particles();
  for (const auto* a : p.realArrays()) add(a->data(), a->size() * sizeof(double));
  for (const auto* a : p.intArrays()) add(a->data(), a->size() * sizeof(std::int32_t));
  add(p.id.data(), p.id.size() * sizeof(std::int64_t));
  const double strain = s.box().strain();
  add(&strain, sizeof strain);
  return h;
}
}  // namespace

void DistributedRun::start(const System& whole) {
  const int cells = NeighborList::cellsPerSide(whole.box().length(), whole.neighborList().listRadius());
  // The same on every rank (the same config): an InputError here is every rank's.
  grid_ = grid_text_.empty() ? chooseProcessorGrid(size_, cells) : parseProcessorGrid(grid_text_, size_, cells);
  std::uint64_t range[2] = {stateHash(whole), ~stateHash(whole)};  // min and max at once
  MPI_Allreduce(MPI_IN_PLACE, range, 2, MPI_UINT64_T, MPI_MIN, comm_);
  if (range[0] != ~range[1])
    throw InputError("the ranks hold different start states (a checkpoint changed while they read it, or the "
                     "ranks run different builds or machines of different kinds); start the run again");
  starting_ = true;
  parts_ = std::make_unique<DistributedSystem>(comm_, whole, grid_);
  parts_->watchTracers(OnTheFlyAnalysis::tracerIds(whole.particles().size()));
}

ContactMeasures DistributedRun::evaluateForces(bool measure) { return parts_->evaluateForces(measure); }

ContactMeasures DistributedRun::step(bool measure, bool observed) { return parts_->step(measure, observed); }

std::int64_t DistributedRun::stepCount() const { return parts_->local().stepCount(); }

void DistributedRun::agree(int& signal, Wanted& wanted) {
  int v[2] = {signal, static_cast<int>(wanted)};
  MPI_Allreduce(MPI_IN_PLACE, v, 2, MPI_INT, MPI_MAX, comm_);
  signal = v[0];
  wanted = static_cast<Wanted>(v[1]);
}

void DistributedRun::mirror(System& whole, Wanted wanted) {
  using G = DistributedSystem::Gather;
  if (wanted != Wanted::nothing)
    parts_->gatherInto(whole, wanted == Wanted::correlators ? G::correlators
                              : wanted == Wanted::state     ? G::state
                                                            : G::checkpoint);
}

int runOverRanks(MPI_Comm comm, RunOptions opts, const std::string& grid) {
  DistributedRun stepper(comm, grid);
  opts.stepper = &stepper;
  try {
    return runCommand(opts);
  } catch (const std::exception& e) {
    if (!stepper.agreed()) {
      stepper.firstFailure(e.what()[0] != '\0' ? e.what() : "the set-up failed");
      throw;
    }
    if (!stepper.started()) throw;  // the agreement said so on every rank
    const bool numerical = dynamic_cast<const NumericalError*>(&e) != nullptr;
    std::fprintf(stderr, numerical ? "jamflow: numerical failure: %s (the last good checkpoint is kept)\n"
                                   : "jamflow: error: %s\n",
                 e.what());
    std::fflush(stderr);
    MPI_Abort(MPI_COMM_WORLD, numerical ? 3 : 2);
    return numerical ? 3 : 2;
  }
}

}  // namespace jamflow::parallel
