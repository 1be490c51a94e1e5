#!/bin/bash
# A rainforge dataset as a Slurm job array: one task a shard; rainforge reads
# SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT and SLURM_ARRAY_TASK_MIN, and
# renders the samples whose id % count equals the task's place in the array.
# Every task writes into the same folder on a shared file system; a task
# that is requeued skips the samples it had finished.
#
#   mkdir -p logs
#   jobid=$(sbatch --parsable examples/cluster/dataset.sbatch)
#   sbatch --dependency=afterok:$jobid --wrap "rainforge dataset merge $OUT"
#
# With the container image instead of a rainforge on the PATH:
#   apptainer build rainforge.sif docker-daemon://rainforge:latest
#   RAINFORGE="apptainer exec rainforge.sif rainforge" sbatch examples/cluster/dataset.sbatch
#SBATCH --job-name=rainforge-dataset
#SBATCH --array=0-7
#SBATCH --cpus-per-task=4
#SBATCH --mem=4G
#SBATCH --time=24:00:00
#SBATCH --requeue
#SBATCH --output=logs/rainforge-%A_%a.out
set -euo pipefail

SPEC=${SPEC:-examples/datasets/rain-sweep.ron}
OUT=${OUT:-${SCRATCH:-$PWD}/rain-sweep}
RAINFORGE=${RAINFORGE:-rainforge}
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-$(mktemp -d)}

# one JSON line per finished sample in the task's log
srun $RAINFORGE dataset "$SPEC" --out "$OUT" --log-json
