#!/usr/bin/env bash
# Tracking and the temporal refinement on held-out generated street sequences (README
# "Sequences", docs/accuracy.md#sequences): 50 frames, 10 people of whom two pairs cross and
# two pairs walk side by side, standing people moving (hmr synth scene --crossings 2 --groups 2
# --idle-motion), seeds that chose nothing. Prints, per sequence, hmr run --temporal's identity
# counts against the generator's ids and the bodies per frame and after the track stage; with
# more than one seed, then the bodies over all of them (the summaries pooled with jq).
# With ANNOTATE=1, also the simulated annotator on each sequence (hmr annotate-sim --tracks:
# corrections to bring every person-frame under 8 cm, per frame and along the tracks with the
# studio's propagation; a few minutes per sequence).
#
# HMR_RUN_ARGS adds flags to each hmr run (e.g. "--engine lidar-hmr+fit", "--track-shape",
# "--track-options FILE").
#
#   scripts/sequences.sh [seed ...]        (default: 9101 9102 9103)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
hmr=${HMR:-$here/build/bin/hmr}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
seeds=("$@")
[ ${#seeds[@]} -gt 0 ] || seeds=(9101 9102 9103)
run() {  # run INPUT OUT LABEL
  local log
  # shellcheck disable=SC2086  # HMR_RUN_ARGS: words on purpose
  log=$("$hmr" run "$1" --out "$2" --temporal --quiet ${HMR_RUN_ARGS:-} 2>&1) ||
    { echo "$log" >&2; exit 1; }
  echo "$3:"
  grep -E '^ +(all|tracks|sequences) ' <<<"$log"
}
for s in "${seeds[@]}"; do
  "$hmr" synth scene --seed "$s" --persons 10 --crossings 2 --groups 2 --idle-motion \
    --frames 50 --out "$out/s$s" --quiet >/dev/null
  run "$out/s$s" "$out/r$s" "seed $s"
  if [ "${ANNOTATE:-0}" = 1 ]; then
    "$hmr" annotate-sim --input "$out/s$s" --results "$out/r$s" --tracks --quiet | tail -5
  fi
done
[ ${#seeds[@]} -lt 2 ] || {
  # The bodies over all seeds: each figure weighted by its bodies (acceleration: its samples).
  echo "all seeds (${seeds[*]}):"
  jq -rs '[.[].tracking] as $t | def r: (. * 100 | round) / 100;
    def pool(s): ($t | map(.[s])) as $e | ($e | map(.bodies) | add) as $b |
      ($e | map(.accel_samples) | add) as $a |
      def mean(k): ($e | map(.[k] * .bodies) | add) / $b * 100 | r;
      def amean(k): ($e | map(.[k] * .accel_samples) | add) / $a | r;
      "    \(s): MPJPE \(mean("mpjpe_m")) cm, PA-MPJPE \(mean("pa_mpjpe_m")) cm, " +
      "MPVPE \(mean("mpvpe_m")) cm, MPERE \(($e | map(.mpere * .bodies) | add) / $b * 1000 |
      round / 1000), accel \(amean("accel_error_mm_per_frame2")) mm/frame^2 " +
      "(\($b) bodies, \($a) acceleration samples; the truth'"'"'s own acceleration " +
      "\(amean("true_accel_mm_per_frame2")) mm/frame^2)";
    pool("per_frame"), pool("tracked")' "$out"/r*/summary_0_of_1.json
}
