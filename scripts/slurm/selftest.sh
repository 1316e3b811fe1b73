#!/usr/bin/env bash
# A real Slurm check on this machine: brings up a single-node Slurm (Debian's slurm-wlm and
# munge; config, state and logs in a temp folder; the daemons started here and stopped at the
# end), submits scripts/slurm/hmr-run.sbatch as a 3-task array job over a small generated
# sequence, waits, runs hmr merge, and compares every frame's result with a local run; then
# submits scripts/slurm/hmr-train.sbatch with 2 tasks (a few steps of a tiny network, the
# ranks found from srun's environment) and checks that both ranks trained and agree.
#
#   scripts/slurm/selftest.sh [BUILD_DIR]      (default build; needs root or a user that may
#                                               start slurmd, and slurm-wlm + munge installed)
# Exit 0 when the array job's merged results equal the local run's and the training job's
# two ranks hold the same weights.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
build=$(cd "${1:-$here/build}" && pwd)
hmr=$build/bin/hmr
for tool in slurmctld slurmd sbatch squeue sinfo munged mungekey; do
  command -v "$tool" >/dev/null || { echo "selftest: $tool is missing (scripts/setup.sh installs slurm-wlm and munge)"; exit 2; }
done
[ -x "$hmr" ] || { echo "selftest: $hmr is not built"; exit 2; }
if [ "$(id -u)" -ne 0 ]; then
  echo "selftest: skipped: slurmd runs jobs as other users only as root (run as root, e.g. in CI)"
  exit 77
fi

tmp=$(mktemp -d "${TMPDIR:-/tmp}/hmr-slurm.XXXXXX")
chmod 755 "$tmp"  # munged's socket folder must be reachable
node=$(hostname -s)
user=$(id -un)
# Ports of our own, away from a system Slurm's 6817/6818.
ctld_port=$(( 17000 + $$ % 1000 )); slurmd_port=$(( ctld_port + 1000 ))
export SLURM_CONF=$tmp/slurm.conf
cleanup() {
  set +e
  [ -f "$tmp/slurmd.pid" ] && kill "$(cat "$tmp/slurmd.pid")" 2>/dev/null
  [ -f "$tmp/slurmctld.pid" ] && kill "$(cat "$tmp/slurmctld.pid")" 2>/dev/null
  sleep 1
  [ -f "$tmp/munged.pid" ] && kill "$(cat "$tmp/munged.pid")" 2>/dev/null
  if [ "${keep:-0}" = 1 ]; then echo "selftest: logs kept in $tmp"; else rm -rf "$tmp"; fi
}
trap cleanup EXIT
fail() { echo "selftest: FAILED: $*"; keep=1; for f in "$tmp"/*.log; do echo "--- $f"; tail -20 "$f"; done; exit 1; }
wait_job() {  # job id, what
  for _ in $(seq 600); do
    [ -z "$(squeue -h -j "$1" 2>/dev/null)" ] && return 0
    sleep 1
  done
  fail "$2 $1 still queued or running after 10 minutes"
}


echo "selftest: munge and Slurm in $tmp (node $node, ports $ctld_port/$slurmd_port)"
mungekey --create --keyfile "$tmp/munge.key"
chmod 600 "$tmp/munge.key"
munged --force --socket="$tmp/munge.socket" --key-file="$tmp/munge.key" --log-file="$tmp/munged.log" \
  --pid-file="$tmp/munged.pid" --seed-file="$tmp/munged.seed"
mkdir -p "$tmp/state" "$tmp/spool" "$tmp/work"
cpus=$(nproc)
memory=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 / 2 ))
cat > "$SLURM_CONF" <<CONF
ClusterName=hmr-selftest
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=$user
SlurmdUser=$user
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$tmp/munge.socket
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/pgid
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
MpiDefault=none
ReturnToService=2
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
SlurmdTimeout=30
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=selftest Nodes=$node Default=YES MaxTime=30 State=UP
CONF
slurmctld -i || fail "slurmctld did not start"
slurmd || fail "slurmd did not start"
for _ in $(seq 60); do
  state=$(sinfo -h -N -o %t 2>/dev/null | head -1 || true)
  [ "$state" = idle ] && break
  sleep 1
done
[ "$state" = idle ] || fail "the node is '$state', not idle"
echo "selftest: node $node idle ($cpus CPUs)"

work=$tmp/work
"$hmr" synth scene --frames 6 --persons 3 --seed 77 --out "$work/seq" --quiet >/dev/null
start=$(date +%s)
job=$(sbatch --parsable --array=0-2 --cpus-per-task=1 --chdir="$work" --output="$tmp/task_%a.log" \
  --export=ALL,HMR="$hmr" "$here/scripts/slurm/hmr-run.sbatch" "$work/seq" "$work/slurm_out")
echo "selftest: submitted array job $job (3 tasks)"
wait_job "$job" "array job"
echo "selftest: array job $job done in $(( $(date +%s) - start )) s"
for a in 0 1 2; do head -1 "$tmp/task_$a.log"; done
"$hmr" merge "$work/slurm_out" || fail "hmr merge found the array job's results incomplete"
"$hmr" run "$work/seq" --out "$work/local_out" --threads 1 --quiet >/dev/null
# Every frame's result equal to the local run's, less timings (jq-free: the timing fields are
# dropped with sed).
strip() { sed -E 's/"(read|localize|reconstruct|total|seconds)": ?[-0-9.e+]+/"\1":0/g' "$1"; }
differ=0
for f in "$work"/local_out/frame_*.json; do
  name=$(basename "$f")
  cmp -s <(strip "$f") <(strip "$work/slurm_out/$name") || { echo "selftest: $name differs"; differ=1; }
done
[ "$differ" = 0 ] || fail "the array job's results differ from the local run's"
echo "selftest: $(ls "$work"/local_out/frame_*.json | wc -l) frames from 3 Slurm array tasks, merged, equal the local run's"

cat > "$work/tiny.json" <<JSON
{"net": {"num_points": 128, "point_tokens": 16, "channels": [16, 24], "grid_m": [0.15],
         "neighbours": 8, "token_dim": 32},
 "prn_steps": 6, "e2e_steps": 0, "prn_batch": 4, "e2e_batch": 2, "val_steps": 6,
 "val_samples": 4, "log_steps": 1, "checkpoint_steps": 3}
JSON
start=$(date +%s)
job=$(sbatch --parsable --ntasks=2 --cpus-per-task=1 --chdir="$work" --output="$tmp/train.log" \
  --export=ALL,HMR="$hmr" "$here/scripts/slurm/hmr-train.sbatch" "$work/tiny.json" "$work/train")
echo "selftest: submitted training job $job (2 tasks)"
wait_job "$job" "training job"
grep -q "data-parallel: 2 ranks (slurm)" "$tmp/train.log" || fail "the training job did not run 2 ranks from srun's environment"
grep -q "now at step 6/6" "$tmp/train.log" || fail "the training job did not finish its 6 steps"
sums=$(grep weights_checksums "$work/train/train.log" | tail -1)
echo "$sums" | grep -Eq '\[(-?[0-9]+),\1\]' || fail "the two ranks disagree: $sums"
echo "selftest: training job $job done in $(( $(date +%s) - start )) s: $(grep "data-parallel" "$tmp/train.log")"
echo "selftest: last weights check: $sums"
echo "selftest: PASSED"
