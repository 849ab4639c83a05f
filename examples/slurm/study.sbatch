#!/bin/bash
# A whole study over MPI ranks under Slurm: `STUDY=examples/hatano.toml DIR=runs/hatano sbatch study.sbatch`.
# The ranks form ntasks / RANKS_PER_POINT groups; each runs its share of the chains (sizes x seeds), one point at a
# time over its ranks (docs/parallel.md, "Running a study over ranks"). Sizing: RANKS_PER_POINT as for one point
# (docs/scaling.md: about 20000 particles or more per rank; with the default correlator samples more than a few
# ranks per point buy little), and ntasks / RANKS_PER_POINT no more than the chains: a group without a chain
# waits. `jamflow study STUDY -o DIR --dry-run --ranks-per-point K` under mpirun prints the plan and an estimate.
# Resubmitting the same script (or a requeue) continues the study with --resume, at any ntasks.
#SBATCH --job-name=jamflow-study
#SBATCH --ntasks=8
#SBATCH --cpus-per-task=2
#SBATCH --time=48:00:00
#SBATCH --output=jamflow-study-%j.log
set -euo pipefail
# Open MPI connects the ranks through Slurm's PMIx plugin (srun --mpi=list); a site that names it otherwise sets
# SRUN_MPI. Without it each process would be a world of one: jamflow refuses that with one line.
export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
export OMP_PROC_BIND=close OMP_PLACES=cores
STUDY=${STUDY:-examples/hatano.toml}
DIR=${DIR:-runs/hatano}
RANKS_PER_POINT=${RANKS_PER_POINT:-1}
resume=()
if [ -f "$DIR/study.toml" ]; then
  resume=(--resume)  # requeued or resubmitted: finished points are kept, partial ones resume
fi
srun --mpi="${SRUN_MPI:-pmix}" --cpu-bind=cores jamflow study "$STUDY" -o "$DIR" --ranks-per-point "$RANKS_PER_POINT" "${resume[@]}"
