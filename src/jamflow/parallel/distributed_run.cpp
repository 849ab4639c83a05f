// DistributedRun: the PointStepper over MPI ranks (distributed_run.hpp).
#include "jamflow/parallel/distributed_run.hpp"

#include <limits>
#include <stdexcept>
#include <utility>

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

bool DistributedRun::allOk(bool ok) {
  int all = ok ? 1 : 0;
  MPI_Allreduce(MPI_IN_PLACE, &all, 1, MPI_INT, MPI_MIN, comm_);
  return all == 1;
}

void DistributedRun::start(const System& whole) {
  const int cells = NeighborList::cellsPerSide(whole.box().length(), whole.neighborList().listRadius());
  // The same on every rank (the same config): an InputError here is every rank's.
  grid_ = grid_text_.empty() ? chooseProcessorGrid(size_, cells) : parseProcessorGrid(grid_text_, size_, cells);
  parts_ = std::make_unique<DistributedSystem>(comm_, whole, grid_);
}

ContactMeasures DistributedRun::evaluateForces(bool measure) { return parts_->evaluateForces(measure); }

ContactMeasures DistributedRun::step(bool measure, bool observed) { return parts_->step(measure, observed); }

std::int64_t DistributedRun::stepCount() const { return parts_->local().stepCount(); }

void DistributedRun::agree(int& signal, bool& state_wanted) {
  int v[2] = {signal, state_wanted ? 1 : 0};
  MPI_Allreduce(MPI_IN_PLACE, v, 2, MPI_INT, MPI_MAX, comm_);
  signal = v[0];
  state_wanted = v[1] != 0;
}

void DistributedRun::mirror(System& whole, bool rows) { parts_->gatherInto(whole, rows); }

}  // namespace jamflow::parallel
