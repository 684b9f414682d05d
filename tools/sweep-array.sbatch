#!/usr/bin/env bash
# One shard of the Fig. 1 demo sweep per task of a SLURM job array; docs/cluster.md explains
# the submission, the merge job and what happens on a requeue. From the repository root:
#
#   cargo build --release --example sweep
#   jobid=$(sbatch --parsable tools/sweep-array.sbatch)
#   sbatch --dependency=afterok:$jobid --kill-on-invalid-dep=yes --job-name=fig1-merge \
#       --wrap 'target/release/examples/sweep --out results --merge results/fig1-shard-*-of-8.jsonl'
#
# Options given to sbatch override the #SBATCH lines below (--array, --cpus-per-task, ...).
# Environment (sbatch passes on the submitting shell's environment by default):
#   SWEEP_BIN     the sweep binary [target/release/examples/sweep, from the submit folder]
#   SWEEP_OUT     the output folder, shared by all tasks [results]
#   SWEEP_SHARDS  the number of shards N [SLURM_ARRAY_TASK_COUNT]; set it when submitting only
#                 some tasks of an array again: SWEEP_SHARDS=8 sbatch --array=3,5 ...
#
#SBATCH --job-name=fig1-sweep
#SBATCH --array=0-7
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
#SBATCH --output=%x-%A_%a.out
#SBATCH --open-mode=append
#SBATCH --requeue
set -euo pipefail

bin=${SWEEP_BIN:-target/release/examples/sweep}
out=${SWEEP_OUT:-results}
task=${SLURM_ARRAY_TASK_ID:?submit this script as a job array: sbatch --array=0-N-1}
shards=${SWEEP_SHARDS:-$SLURM_ARRAY_TASK_COUNT}

echo "task $task of $shards on $(hostname -s), ${SLURM_CPUS_PER_TASK:-1} threads," \
    "restart ${SLURM_RESTART_COUNT:-0}"
exec "$bin" --shard "$task/$shards" --threads "${SLURM_CPUS_PER_TASK:-1}" \
    --out "$out" --quiet
