// MpiStudyRanks: a study over the ranks of an MPI communicator (study.hpp's StudyRanks; docs/parallel.md).
//   R ranks, K per point: group g = rank / K holds ranks gK … gK + K − 1 (consecutive ranks, so that a group
//   shares a node where the launcher fills nodes in order); R must be a multiple of K.
#pragma once

#include <mpi.h>

#include <cstdint>
#include <string>
#include <vector>

#include "jamflow/study/study.hpp"

namespace jamflow::parallel {

class MpiStudyRanks final : public study::StudyRanks {
 public:
  // InputError (alike on every rank) unless 1 <= K and K divides the communicator's size.
  MpiStudyRanks(MPI_Comm world, int ranks_per_point);
  ~MpiStudyRanks() override;
  MpiStudyRanks(const MpiStudyRanks&) = delete;
  MpiStudyRanks& operator=(const MpiStudyRanks&) = delete;
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  int groups() const override { return size_ / per_group_; }
  int group() const override { return rank_ / per_group_; }
  int ranksPerGroup() const override { return per_group_; }
  bool leadsGroup() const override { return rank_ % per_group_ == 0; }
  int ranksHere() const override { return ranks_here_; }
  std::string firstFailure(const std::string& error) override;
  void shareInGroup(std::vector<std::int64_t>& values) override;
  void combine(std::vector<std::int64_t>& values, bool maxima) override;
  std::string gatherText(const std::string& mine) override;
  int runPoint(const RunOptions& ro) override;

 private:
  MPI_Comm world_, group_comm_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1, per_group_ = 1, ranks_here_ = 1;
};

}  // namespace jamflow::parallel
