#!/usr/bin/env bash
# hmr run over a dataset on one big machine: N shards as N processes with GNU parallel, then
# hmr merge. Resumable like every hmr run (frames whose result exists are kept).
#
#   scripts/parallel-run.sh N INPUT OUT [hmr run options...]
#
# Each shard gets THREADS threads (default 2); N x THREADS should not exceed the cores.
set -euo pipefail
if [ $# -lt 3 ]; then
  echo "usage: $0 N INPUT OUT [hmr run options...]" >&2
  exit 2
fi
n=$1
input=$2
out=$3
shift 3
here=$(cd "$(dirname "$0")/.." && pwd)
hmr=${HMR:-$(command -v hmr || echo "$here/build/bin/hmr")}
command -v parallel >/dev/null || { echo "$0: GNU parallel is missing (apt-get install parallel)" >&2; exit 2; }
mkdir -p "$out"
parallel --will-cite --halt never --joblog "$out/parallel.joblog" \
  "$hmr" run "$input" --out "$out" --shard {}/"$n" --threads "${THREADS:-2}" --quiet "$@" \
  '>' "$out/shard_{}_of_$n.log" '2>&1' ::: $(seq 0 $((n - 1))) || true
exec "$hmr" merge "$out"
