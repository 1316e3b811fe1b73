#!/usr/bin/env bash
# Regenerates the images in screenshots/ from the built project (needs xvfb-run).
set -euo pipefail
cd "$(dirname "$0")/.."
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
./build/bin/hmr demo --out "$out" > /dev/null
root=$(pwd)
render() { xvfb-run -a -s "-screen 0 2560x1440x24" "$root/build/bin/hmr-render-mesh" "$@"; }
(cd "$out" && render rest.obj walk.obj sit.obj phone.obj beta0_-2.obj beta0_+2.obj beta1_-2.obj beta1_+2.obj \
   --size 360 --out "$root/screenshots/openbody_poses_shapes.png")
(cd "$out" && render level0.obj level2.obj level4.obj level6.obj level8.obj level9.obj --edges --size 360 \
   --out "$root/screenshots/openbody_hierarchy.png")
echo "wrote screenshots/openbody_poses_shapes.png screenshots/openbody_hierarchy.png"
