#!/usr/bin/env bash
# Data-parallel `hmr train` over Slurm tasks (one rank a task, c10d Gloo over TCP):
#
#   sbatch --nodes=4 --ntasks-per-node=1 scripts/slurm/hmr-train.sbatch CONFIG OUT [options...]
#
# srun sets SLURM_PROCID / SLURM_STEP_NUM_TASKS / SLURM_STEP_NODELIST, which hmr train reads
# (rank 0 serves the rendezvous on the first node, port 29500 + job id % 1000 unless
# MASTER_PORT is set). OUT must be on a file system every node sees (rank 0 writes it, every
# rank reads it on --resume). On a time limit Slurm signals every task: they stop after the
# same step and rank 0 checkpoints; submit again with --resume to go on, at any task count.
#SBATCH --job-name=hmr-train
#SBATCH --cpus-per-task=2
#SBATCH --output=hmr-train_%j.log
#SBATCH --signal=TERM@120
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: sbatch --ntasks=N $0 CONFIG OUT [hmr train options...]" >&2
  exit 2
fi
config=$1
out=$2
shift 2
here=${SLURM_SUBMIT_DIR:-$(pwd)}
hmr=${HMR:-$(command -v hmr || echo "$here/build/bin/hmr")}
exec srun --kill-on-bad-exit=1 "$hmr" train --config "$config" --out "$out" \
  --threads "${SLURM_CPUS_PER_TASK:-2}" --quiet "$@"
