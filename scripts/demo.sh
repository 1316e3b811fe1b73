#!/usr/bin/env bash
# The main job, headless, on the built-in default: installs what is missing, builds, and runs
# `hmr demo` into demo_out/: OpenBody examples (posed meshes, shape extremes, the vertex
# hierarchy), one simulated crop fitted and put through MeshIK, then the scene demo: three
# generated HDL-64E street frames with 8 people, every person found, verified and reconstructed
# by the default engine (lidar-hmr), and the recall / false persons / body errors printed
# against the ground truth; frame 0's people as scene_person{k}_{points,fit,truth} files.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
./scripts/build.sh
./build/bin/hmr demo --out demo_out
