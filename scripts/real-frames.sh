#!/usr/bin/env bash
# The default engine on the shared real frames (../shared/realdata: KITTI, nuScenes, Argoverse 2,
# SUSTechPOINTS): per frame the persons reported, the labelled persons with 20 points or more
# within 30 m that were found, and the false persons (more than 1 m from every labelled person;
# KITTI 000008 has none labelled in its camera view, so every person there is false).
#
#   scripts/real-frames.sh [hmr run options...]      (e.g. --verifier FILE, --engine NAME)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
hmr=${HMR:-$here/build/bin/hmr}
real=${HMR_REAL_DATA:-$here/../shared/realdata}
[ -d "$real" ] || { echo "$0: no real frames at $real (set HMR_REAL_DATA)" >&2; exit 2; }
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
printf '%-42s %8s %16s %14s\n' frame persons "found (>=20 pts)" "false persons"
for f in kitti_000008.bin nuscenes_lidar_top_1532402927647951.bin av2_315973157959879000.bin \
         sustechpoints; do
  rm -rf "$out/r"
  log=$("$hmr" run "$real/$f" --out "$out/r" --eval-min-points 20 --quiet "$@" 2>&1) || {
    echo "$log" >&2; exit 1; }
  persons=$(sed -n 's/.*failed; \([0-9]*\) persons.*/\1/p' <<<"$log")
  found=$(sed -n 's/^ *all *recall [^(]*(\([0-9]* of [0-9]*\)).*/\1/p' <<<"$log")
  false=$(sed -n 's/.*false positives [0-9.]* per frame (\([0-9]*\) of.*/\1/p' <<<"$log")
  printf '%-42s %8s %16s %14s\n' "$f" "$persons" "${found:-n/a}" "${false:-$persons}"
done
