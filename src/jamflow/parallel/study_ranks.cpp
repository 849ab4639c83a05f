// MpiStudyRanks (study_ranks.hpp).
#include "jamflow/parallel/study_ranks.hpp"

#include <fmt/format.h>

#include <chrono>
#include <thread>

#include "jamflow/errors.hpp"
#include "jamflow/parallel/distributed_run.hpp"
#include "jamflow/run.hpp"

namespace jamflow::parallel {

namespace {
// Until every rank of `comm` has arrived, asleep: a group that has finished its chains must not spin on a core
// that another group's point is stepping on (MPI's blocking collectives poll).
void waitAsleep(MPI_Comm comm) {
  MPI_Request request;
  MPI_Ibarrier(comm, &request);
  int done = 0;
  for (;;) {
    MPI_Test(&request, &done, MPI_STATUS_IGNORE);
    if (done) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}
}  // namespace

MpiStudyRanks::MpiStudyRanks(MPI_Comm world, int ranks_per_point) : world_(world), per_group_(ranks_per_point) {
  MPI_Comm_rank(world_, &rank_);
  MPI_Comm_size(world_, &size_);
  if (per_group_ < 1 || size_ % per_group_ != 0)
    throw InputError(fmt::format("--ranks-per-point {} does not divide the {} MPI ranks (mpirun -np R with R a multiple "
                                 "of it)",
                                 per_group_, size_));
  MPI_Comm here;
  MPI_Comm_split_type(world_, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &here);
  MPI_Comm_size(here, &ranks_here_);
  MPI_Comm_free(&here);
  MPI_Comm_split(world_, rank_ / per_group_, rank_, &group_comm_);
}

MpiStudyRanks::~MpiStudyRanks() {
  if (group_comm_ != MPI_COMM_NULL) MPI_Comm_free(&group_comm_);
}

std::string MpiStudyRanks::firstFailure(const std::string& error) { return firstFailureOf(world_, error); }

void MpiStudyRanks::shareInGroup(std::vector<std::int64_t>& values) {
  MPI_Bcast(values.data(), static_cast<int>(values.size()), MPI_INT64_T, 0, group_comm_);
}

void MpiStudyRanks::combine(std::vector<std::int64_t>& values, bool maxima) {
  waitAsleep(world_);
  MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_INT64_T, maxima ? MPI_MAX : MPI_SUM,
                world_);
}

std::string MpiStudyRanks::gatherText(const std::string& mine) {
  waitAsleep(world_);
  const int length = static_cast<int>(mine.size());
  std::vector<int> lengths(rank_ == 0 ? static_cast<std::size_t>(size_) : 0), offsets;
  MPI_Gather(&length, 1, MPI_INT, lengths.data(), 1, MPI_INT, 0, world_);
  std::string all;
  if (rank_ == 0) {
    offsets.resize(lengths.size());
    int at = 0;
    for (std::size_t r = 0; r < lengths.size(); ++r) {
      offsets[r] = at;
      at += lengths[r];
    }
    all.resize(static_cast<std::size_t>(at));
  }
  MPI_Gatherv(mine.data(), length, MPI_CHAR, all.data(), lengths.data(), offsets.data(), MPI_CHAR, 0, world_);
  return all;
}

int MpiStudyRanks::runPoint(const RunOptions& ro) {
  if (per_group_ == 1) return runCommand(ro);
  return runOverRanks(group_comm_, ro, "");
}

}  // namespace jamflow::parallel
