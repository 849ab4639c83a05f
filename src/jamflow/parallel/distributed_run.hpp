// DistributedRun: runCommand's PointStepper over the ranks of an MPI communicator (run.hpp, docs/parallel.md).
//   Every rank runs runCommand; the state point is stepped by a DistributedSystem, and rank 0's System mirrors
//   the whole state (DistributedSystem::gatherInto) on the steps whose state is read, so that every output is
//   written by rank 0 from the single process's state: thermo.csv, the correlators, trajectory.h5, and
//   checkpoints that resume on any number of ranks. Before the ranks divide the state they check that they all
//   hold the same one (a hash of every particle's bits): a rank that read another checkpoint or ran on a
//   different library copy is found there, not as a silently different trajectory.
#pragma once

#include <mpi.h>

#include <memory>
#include <string>

#include "jamflow/decomposition.hpp"
#include "jamflow/parallel/distributed_system.hpp"
#include "jamflow/run.hpp"

namespace jamflow::parallel {

class DistributedRun final : public PointStepper {
 public:
  // `grid`: "PXxPYxPZ" (--grid), or empty for chooseProcessorGrid.
  DistributedRun(MPI_Comm comm, std::string grid);
  bool writes() const override { return rank_ == 0; }
  int ranks() const override { return size_; }
  int ranksHere() const override { return ranks_here_; }
  void checkConfig(const Config& cfg) override;
  std::string firstFailure(const std::string& error) override;
  void start(const System& whole) override;
  ContactMeasures evaluateForces(bool measure) override;
  ContactMeasures step(bool measure, bool observed) override;
  std::int64_t stepCount() const override;
  void agree(int& signal, Wanted& wanted) override;
  void mirror(System& whole, Wanted wanted) override;
  const ProcessorGrid& grid() const { return grid_; }
  // Whether firstFailure was called (the ranks agreed on the set-up), and whether start() began dividing the
  // state (from then on a failure on one rank leaves the others waiting: the job must end).
  bool agreed() const { return agreed_; }
  bool started() const { return starting_; }

 private:
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1, ranks_here_ = 1;
  std::string grid_text_;
  ProcessorGrid grid_;
  std::unique_ptr<DistributedSystem> parts_;
  bool agreed_ = false, starting_ = false;
};

// Collective over `comm`: "" when every rank passed "", else the error of the lowest rank that did not.
std::string firstFailureOf(MPI_Comm comm, const std::string& error);

// runCommand over the ranks of `comm`, stepped by a DistributedRun. A failure before the ranks agreed on the
// set-up joins that agreement: every rank throws the first failing rank's error. Once they step together the
// others would wait in a collective: one line on stderr, then MPI_Abort of the whole job with 2 (3: numerical).
int runOverRanks(MPI_Comm comm, RunOptions opts, const std::string& grid);

}  // namespace jamflow::parallel
