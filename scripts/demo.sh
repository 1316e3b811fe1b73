#!/usr/bin/env bash
# The main job, headless, on the built-in default: installs what is missing, builds, and runs
# `hmr demo` (writes posed OpenBody meshes and the vertex hierarchy to demo_out/).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
./scripts/build.sh
./build/bin/hmr demo --out demo_out
