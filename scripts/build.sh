#!/usr/bin/env bash
# Configures and builds the project (Release, Ninja, ccache) into build/.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake --preset default "$@"
cmake --build --preset default
