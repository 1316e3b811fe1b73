#!/usr/bin/env bash
# hmr run over a dataset as a Slurm array job: task i of N runs shard i/N; afterwards
# `hmr merge OUT` checks that every frame is done exactly once and merges the summaries.
#
#   sbatch --array=0-7 scripts/slurm/hmr-run.sbatch INPUT OUT [hmr run options...]
#   hmr merge OUT        # (or: sbatch --dependency=afterok:<job id> --wrap "hmr merge OUT")
#
# Resumable: frames whose result exists are kept, so a task that failed or hit its time limit
# is simply submitted again (sbatch --array=3 ...). Datasets of sequences: pass
# --shard-by sequence so that each sequence stays in one task. HMR sets the hmr executable
# (default: the one on PATH, else this checkout's build/bin/hmr).
#SBATCH --job-name=hmr-run
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=2
#SBATCH --output=hmr-run_%A_%a.log
set -euo pipefail
if [ $# -lt 2 ]; then
  echo "usage: sbatch --array=0-<N-1> $0 INPUT OUT [hmr run options...]" >&2
  exit 2
fi
input=$1
out=$2
shift 2
: "${SLURM_ARRAY_TASK_ID:?not an array task: submit with sbatch --array=0-<N-1>}"
count=${SLURM_ARRAY_TASK_COUNT:-$(( SLURM_ARRAY_TASK_MAX + 1 ))}
here=${SLURM_SUBMIT_DIR:-$(pwd)}
hmr=${HMR:-$(command -v hmr || echo "$here/build/bin/hmr")}
echo "hmr-run: task $SLURM_ARRAY_TASK_ID of $count on $(hostname): $hmr run $input --out $out $*"
exec "$hmr" run "$input" --out "$out" --shard "$SLURM_ARRAY_TASK_ID/$count" \
  --threads "${SLURM_CPUS_PER_TASK:-2}" --quiet "$@"
