#!/usr/bin/env bash
# Builds the libFuzzer harnesses (clang-14, ASan + UBSan; preset `fuzz`) and runs each for
# SECONDS (default 60), two at a time, from seeds written by the project's own writers
# (make_fuzz_seeds, from the default build) plus the saved regressions. Fails when any
# harness finds a crash, a sanitizer report, a leak, a timeout or an out-of-memory; the
# input is left in build-fuzz/findings/<name>/ (copy it to tests/fuzz/regressions/<name>/
# once fixed). Usage: scripts/fuzz.sh [SECONDS] [HARNESS...]
#
# FUZZ_SEED (default 1) fixes libFuzzer's random seed, so a run is reproducible: CI, starting
# from an empty corpus, explores the same inputs as any earlier run with that seed and at least
# as much time. FUZZ_SEED=random draws a new seed per harness (a campaign, to find new bugs;
# the seed is printed). The corpus in build-fuzz/corpus/ grows across local runs.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
shift || true
cmake --preset fuzz > /dev/null
cmake --build --preset fuzz
[ -x build/bin/make_fuzz_seeds ] || cmake --build --preset default --target make_fuzz_seeds
rm -rf build-fuzz/seeds build-fuzz/findings
./build/bin/make_fuzz_seeds build-fuzz/seeds > /dev/null
names=("$@")
if [ ${#names[@]} -eq 0 ]; then
  for f in build-fuzz/bin/fuzz_*; do names+=("${f##*/fuzz_}"); done
fi
run_one() {
  local name=$1 seconds=$2 seed=${FUZZ_SEED:-1}
  [ "$seed" = random ] && seed=$(( (RANDOM << 15 | RANDOM) + 1 ))
  local corpus=build-fuzz/corpus/$name findings=build-fuzz/findings/$name
  mkdir -p "$corpus" "$findings" "build-fuzz/seeds/$name"
  local extra=()
  [ -d "tests/fuzz/regressions/$name" ] && extra+=("tests/fuzz/regressions/$name")
  if build-fuzz/bin/fuzz_"$name" -seed="$seed" -max_total_time="$seconds" -rss_limit_mb=2560 -timeout=20 \
       -max_len=65536 -print_final_stats=1 -artifact_prefix="$findings/" \
       "$corpus" "build-fuzz/seeds/$name" "${extra[@]}" > "$findings.log" 2>&1; then
    local execs
    execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$findings.log" | grep -o '[0-9]*$' || echo 0)
    echo "fuzz $name: ${seconds} s, seed $seed, $execs inputs, corpus $(ls "$corpus" | wc -l), no findings"
  else
    echo "fuzz $name: FINDING with seed $seed (log build-fuzz/findings/$name.log):"
    # The report (CI keeps no files): from the first error line, with the stack.
    sed -n '/ERROR\|runtime error\|terminate called\|deadly signal/,$p' "$findings.log" | head -40
    grep -E "Test unit written|^Base64" "$findings.log" | head -2
    return 1
  fi
}
export -f run_one
printf '%s\n' "${names[@]}" | xargs -P 2 -I{} bash -c "run_one {} $seconds"
