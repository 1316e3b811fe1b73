#!/usr/bin/env bash
# cmake --install into a temp prefix, then the installed programs run from there and load only
# what the prefix holds: `hmr paths` names files under PREFIX for the model, prior, weights and
# verifier; `hmr demo` runs; `hmr-studio --screenshot` (under Xvfb) opens the demo's scene and
# results and writes a PNG.
#   tests/install_test.sh BUILD_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
prefix=$(mktemp -d "${TMPDIR:-/tmp}/hmr-install.XXXXXX")
trap 'rm -rf "$prefix"' EXIT
cmake --install "$build" --prefix "$prefix" > "$prefix/install.log"
for f in bin/hmr bin/hmr-net bin/hmr-view bin/hmr-studio share/applications/hmr-studio.desktop \
         share/lidar-hmr-studio/openbody.npz share/lidar-hmr-studio/lidar_hmr.pt \
         share/lidar-hmr-studio/person_verifier.json share/lidar-hmr-studio/pose_prior.npz \
         share/lidar-hmr-studio/sensors/hdl32e.json; do
  [ -e "$prefix/$f" ] || { echo "install: $f is not installed"; exit 1; }
done
cd "$prefix"  # nothing of the source tree in reach by relative paths
paths=$("$prefix/bin/hmr" paths)
echo "$paths"
for what in "body model" "pose prior" "weights" "verifier"; do
  line=$(echo "$paths" | grep "^$what ")
  case "$line" in
    *" $prefix/share/lidar-hmr-studio/"*) ;;
    *) echo "install: the installed hmr finds its $what outside the prefix: $line"; exit 1 ;;
  esac
done
"$prefix/bin/hmr" demo --out "$prefix/demo" > "$prefix/demo.log" 2>&1 || { cat "$prefix/demo.log"; exit 1; }
grep "engine: lidar-hmr" "$prefix/demo.log" || { echo "install: the installed demo did not run the learned engine"; cat "$prefix/demo.log"; exit 1; }
xvfb-run -a -s "-screen 0 1400x900x24" "$prefix/bin/hmr-studio" "$prefix/demo/scene" \
  --results "$prefix/demo/results" --screenshot "$prefix/studio.png" > "$prefix/studio.log" 2>&1 \
  || { cat "$prefix/studio.log"; exit 1; }
[ -s "$prefix/studio.png" ] || { echo "install: the installed studio wrote no screenshot"; exit 1; }
echo "install: the installed hmr demo and hmr-studio --screenshot ran from $prefix"
