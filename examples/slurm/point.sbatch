#!/bin/bash
# One state point of the paper (the built-in defaults: N = 80000, phi = 0.639, k = 1, zeta = 2) over MPI ranks under
# Slurm: `RATE=1e-4 DIR=runs/point-1e-4 sbatch point.sbatch` (further keys: EXTRA="--set run.strain=2").
# Sizing (docs/scaling.md): a rank pays while it holds about 20000 particles or more, so N = 80000 takes up to
# 4 ranks and N = 1e6 up to about 50; the correlators (C_V, MSD) are computed on rank 0 from a gathered copy
# of the state, so with them on (the default) more than a few ranks buy little: raise output.correlation_dt
# or run the point on fewer ranks with more threads each (--cpus-per-task).
# The run directory holds the single process's files; `--resume` continues it on any number of ranks.
#SBATCH --job-name=jamflow-point
#SBATCH --ntasks=4
#SBATCH --cpus-per-task=2
#SBATCH --time=24:00:00
#SBATCH --output=jamflow-point-%j.log
set -euo pipefail
# Open MPI connects the ranks through Slurm's PMIx plugin (srun --mpi=list); a site that names it otherwise sets
# SRUN_MPI. Without it each process would be a world of one: jamflow refuses that with one line.
export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-1}
export OMP_PROC_BIND=close OMP_PLACES=cores
DIR=${DIR:-runs/point-1e-4}
RATE=${RATE:-1e-4}
if [ -f "$DIR/checkpoint.bin" ]; then
  # Requeued or resubmitted: continue from the last checkpoint (any rank count).
  srun --mpi="${SRUN_MPI:-pmix}" --cpu-bind=cores jamflow run -o "$DIR" --resume
else
  # shellcheck disable=SC2086
  srun --mpi="${SRUN_MPI:-pmix}" --cpu-bind=cores jamflow run -o "$DIR" --set shear.rate="$RATE" ${EXTRA:-}
fi
