#!/usr/bin/env bash
# Tracking and the temporal refinement on held-out generated street sequences (README
# "Sequences", docs/accuracy.md#sequences): 50 frames, 10 people of whom two pairs cross and
# two pairs walk side by side, standing people moving (hmr synth scene --crossings 2 --groups 2
# --idle-motion), seeds that chose nothing. Prints, per sequence, hmr run --temporal's identity
# counts against the generator's ids and the bodies per frame and after the track stage.
# With ANNOTATE=1, also the simulated annotator on each sequence (hmr annotate-sim --tracks:
# corrections to bring every person-frame under 8 cm, per frame and along the tracks with the
# studio's propagation; a few minutes per sequence).
#
#   scripts/sequences.sh [seed ...]        (default: 9101 9102 9103)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
hmr=${HMR:-$here/build/bin/hmr}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
seeds=("$@")
[ ${#seeds[@]} -gt 0 ] || seeds=(9101 9102 9103)
for s in "${seeds[@]}"; do
  "$hmr" synth scene --seed "$s" --persons 10 --crossings 2 --groups 2 --idle-motion \
    --frames 50 --out "$out/s$s" --quiet >/dev/null
  log=$("$hmr" run "$out/s$s" --out "$out/r$s" --temporal --quiet 2>&1) || { echo "$log" >&2; exit 1; }
  echo "seed $s:"
  grep -E '^ +(all|tracks|sequences) ' <<<"$log"
  if [ "${ANNOTATE:-0}" = 1 ]; then
    "$hmr" annotate-sim --input "$out/s$s" --results "$out/r$s" --tracks --quiet | tail -5
  fi
done
