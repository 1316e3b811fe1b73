#!/usr/bin/env bash
# The reliability checks CI runs after the tests: an ASan + UBSan build of the engine, the
# plugins, the tools and every test, all tests run on it (zero findings allowed: sanitizers
# abort on the first), then every libFuzzer harness for HMR_FUZZ_SECONDS (default 60) each.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/setup.sh
start=$(date +%s)
cmake --preset asan > /dev/null
cmake --build --preset asan
ctest --preset asan
echo "reliability: sanitizer build and tests in $(( $(date +%s) - start )) s"
start=$(date +%s)
./scripts/fuzz.sh "${HMR_FUZZ_SECONDS:-60}"
echo "reliability: fuzzing in $(( $(date +%s) - start )) s"
