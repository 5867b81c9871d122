#!/usr/bin/env bash
# The Slurm job arrays of examples/ on a real single-node Slurm started here: installs Debian's
# slurm-wlm and munge when missing (as root, apt-get), starts munged, slurmctld and slurmd
# with their state under a temporary folder, submits examples/slurm_mc.sh and
# examples/slurm_map.sh as arrays of 4 tasks (`sbatch --wait`), merges, and checks:
#   1. the merged mc summary is the unsharded run's (the whole --json report, every statistic);
#   2. the merged map .npy is bit for bit the unsharded map (and its metadata too);
#   3. a failed array task leaves its shard missing: merge refuses, naming it;
#   4. resubmitting only that task (--array=3) and merging again gives the exact result;
#   5. an mc shard of another run (another seed) is refused, naming the file and the seed;
#   6. a map tile of another map (another grid) is refused, naming the file and the axis.
# Every daemon started here is stopped on exit, whatever happens. Needs target/release/sweetspot
# (cargo build --release). Prints "slurm: P passed, F failed"; exit code 1 when F > 0.
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
BIN="${SWEETSPOT_BIN_DIR:-$ROOT/target/release}"
if [ ! -x "$BIN/sweetspot" ]; then
  echo "slurm: no $BIN/sweetspot (run cargo build --release first)" >&2
  exit 1
fi
t_start=$(date +%s)

# --- Slurm and munge from Debian ------------------------------------------------------------
need=()
command -v slurmctld >/dev/null || need+=(slurmctld)
command -v slurmd >/dev/null || need+=(slurmd)
command -v sbatch >/dev/null || need+=(slurm-client)
command -v munged >/dev/null || need+=(munge)
if [ ${#need[@]} -gt 0 ]; then
  echo "slurm: installing ${need[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends slurm-wlm munge "${need[@]}" >/dev/null
fi

# --- a one-node cluster under a temporary folder --------------------------------------------
WORK="$(mktemp -d "${TMPDIR:-/tmp}/sweetspot-slurm.XXXXXX")"
PIDS=()
cleanup() {
  local rc=$?
  # Cancel what is still queued or running (an interrupted run), so that no job step outlives
  # the daemons; then stop the daemons this script started (by their process ids).
  if [ -n "${SLURM_CONF:-}" ] && [ -n "$(squeue -h -o %i 2>/dev/null)" ]; then
    scancel --quiet --full $(squeue -h -o %A 2>/dev/null | sort -u) 2>/dev/null || true
    for _ in $(seq 50); do [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break; sleep 0.2; done
  fi
  for ((k = ${#PIDS[@]} - 1; k >= 0; k--)); do
    kill "${PIDS[k]}" 2>/dev/null || true
  done
  for p in "${PIDS[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
    kill -9 "$p" 2>/dev/null || true
  done
  if [ "$rc" -ne 0 ] && [ -d "$WORK/log" ]; then
    echo "slurm: daemon logs (last lines):" >&2
    tail -n 15 "$WORK"/log/* >&2 || true
  fi
  rm -rf "$WORK"
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM
mkdir -p "$WORK"/{munge,state,spool,log,run}
chmod 700 "$WORK/munge"
chmod 755 "$WORK" "$WORK/run"

# A port nothing listens on, from the one given up.
free_port() {
  local p=$1
  while (exec 3<>"/dev/tcp/127.0.0.1/$p") 2>/dev/null; do p=$((p + 1)); done
  echo "$p"
}
CTLD_PORT=$(free_port 6817)
SLURMD_PORT=$(free_port $((CTLD_PORT + 1)))

# munge: a fresh key, the daemon in the foreground (its pid is ours), its socket in WORK.
dd if=/dev/urandom of="$WORK/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$WORK/munge/munge.key"
SOCKET="$WORK/run/munge.socket"
munged -F -f --key-file="$WORK/munge/munge.key" --socket="$SOCKET" \
  --pid-file="$WORK/run/munged.pid" --log-file="$WORK/log/munged.log" \
  --seed-file="$WORK/munge/munged.seed" >>"$WORK/log/munged.out" 2>&1 &
PIDS+=($!)
for _ in $(seq 50); do [ -S "$SOCKET" ] && break; sleep 0.1; done

# The node as slurmd sees it (CPUs, sockets, cores, threads, memory).
NODE="$(hostname -s)"
NODE_LINE="$(slurmd -C | head -n 1 | sed "s/^NodeName=[^ ]*/NodeName=$NODE/")"
export SLURM_CONF="$WORK/slurm.conf"
cat >"$SLURM_CONF" <<CONF
ClusterName=sweetspot-ci
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$SOCKET
CredType=cred/munge
StateSaveLocation=$WORK/state
SlurmdSpoolDir=$WORK/spool
SlurmctldPidFile=$WORK/run/slurmctld.pid
SlurmdPidFile=$WORK/run/slurmd.pid
SlurmctldLogFile=$WORK/log/slurmctld.log
SlurmdLogFile=$WORK/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/builtin
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
KillWait=5
$NODE_LINE NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=compute Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
CONF
echo "slurm: $(sinfo --version)"
slurmctld -D -i -f "$SLURM_CONF" >>"$WORK/log/slurmctld.out" 2>&1 &
PIDS+=($!)
slurmd -D -N "$NODE" -f "$SLURM_CONF" >>"$WORK/log/slurmd.out" 2>&1 &
PIDS+=($!)
state=""
for _ in $(seq 120); do
  state="$(sinfo -h -N -n "$NODE" -o %T 2>/dev/null || true)"
  [ "$state" = "idle" ] && break
  sleep 0.5
done
if [ "$state" != "idle" ]; then
  echo "slurm: node $NODE is '${state:-unreachable}', not idle, after 60 s" >&2
  exit 1
fi
echo "slurm: node $NODE idle ($NODE_LINE)"

# --- the jobs ---------------------------------------------------------------------------
export PATH="$BIN:$PATH"
JOBS="$WORK/jobs"
mkdir -p "$JOBS"
cp -r "$ROOT/examples" "$JOBS/examples"
cd "$JOBS"
passed=0
failed=0
check() { # check NAME COMMAND...: one line per check
  if "${@:2}"; then
    passed=$((passed + 1))
    echo "slurm: ok   $1"
  else
    failed=$((failed + 1))
    echo "slurm: FAIL $1"
  fi
}
# The run's inputs: small enough for two cores, four shards each.
MC=(N_SHARDS=4 MC_N=40000 MC_SEED=2024 PARTS=parts)
MAP=(N_SHARDS=4 "MAP_KAPPA=1e-2:1e2:96:log" "MAP_LAMBDA=0:1:37" PARTS=tiles)
join() { local IFS=,; echo "$*"; }
submit() { # submit SCRIPT ARRAY VARS...: sbatch --wait, one core per task
  local script=$1 array=$2
  shift 2
  sbatch --wait --quiet --array="$array" --cpus-per-task=1 --time=00:05:00 \
    --export="ALL,$(join "$@")" "examples/$script"
}

# The unsharded references.
sweetspot mc --config examples/dth_granite.toml -n 40000 --seed 2024 --json >mc-full.json 2>/dev/null
sweetspot map --kappa 1e-2:1e2:96:log --lambda 0:1:37 --data map-full.npy >/dev/null 2>&1

# 1. The mc array, merged.
submit slurm_mc.sh 1-4 "${MC[@]}"
mc_same() {
  sweetspot merge parts/mc-*.json --json >mc-merged.json && cmp -s mc-full.json mc-merged.json
}
check "mc: 4 array tasks merged = the unsharded run (every statistic)" mc_same

# 2. The map array, merged.
submit slurm_map.sh 1-4 "${MAP[@]}"
map_same() {
  sweetspot merge tiles/tile-*.npy --data map-merged.npy >/dev/null &&
    cmp -s map-full.npy map-merged.npy && cmp -s map-full.json map-merged.json
}
check "map: 4 array tasks merged = the unsharded map, bit for bit" map_same

# 3. A task that fails (task 3: its sweetspot exits 1) leaves its shard missing.
rm -rf parts
mkdir -p failing
cat >failing/sweetspot <<'SH'
#!/bin/bash
if [ "${SLURM_ARRAY_TASK_ID:-}" = 3 ]; then echo "task 3 fails on purpose" >&2; exit 1; fi
exec "$REAL_SWEETSPOT" "$@"
SH
chmod +x failing/sweetspot
failed_task() {
  local rc=0 err
  PATH="$JOBS/failing:$PATH" REAL_SWEETSPOT="$BIN/sweetspot" submit slurm_mc.sh 1-4 "${MC[@]}" || rc=$?
  [ "$rc" -ne 0 ] || { echo "  sbatch --wait returned 0 with a failed task" >&2; return 1; }
  [ ! -e parts/mc-3.json ] || return 1
  rc=0
  err="$(sweetspot merge parts/mc-*.json --json -o merged.json 2>&1 >/dev/null)" || rc=$?
  echo "  merge: $err"
  [ "$rc" -eq 2 ] && [[ "$err" == *"missing shard 3/4"* ]] && [ ! -e merged.json ]
}
check "mc: a failed task makes merge refuse, naming the missing shard" failed_task

# 4. Only the failed task again.
rerun() {
  submit slurm_mc.sh 3 "${MC[@]}" && mc_same
}
check "mc: resubmitting --array=3 alone, then merge = the unsharded run" rerun

# 5. A shard of another run in the set.
foreign_mc() {
  local rc=0 err
  submit slurm_mc.sh 2 N_SHARDS=4 MC_N=40000 MC_SEED=7 PARTS=other || return 1
  cp other/mc-2.json parts/mc-2.json
  err="$(sweetspot merge parts/mc-*.json --json 2>&1 >/dev/null)" || rc=$?
  echo "  merge: $err"
  [ "$rc" -eq 2 ] && [[ "$err" == *"parts/mc-2.json: seed 7 differs from the run's 2024"* ]]
}
check "mc: a shard of another seed is refused, naming the file and the seed" foreign_mc

# 6. A tile of another map in the set.
foreign_map() {
  local rc=0 err
  submit slurm_map.sh 4 N_SHARDS=4 "MAP_KAPPA=1e-2:1e2:96:log" "MAP_LAMBDA=0:1:41" PARTS=other ||
    return 1
  cp other/tile-4.npy tiles/tile-4.npy
  cp other/tile-4.json tiles/tile-4.json
  err="$(sweetspot merge tiles/tile-*.npy --data bad.npy 2>&1 >/dev/null)" || rc=$?
  echo "  merge: $err"
  [ "$rc" -eq 2 ] && [[ "$err" == *"tiles/tile-4.json: --lambda 0:1:41 differs from the run's 0:1:37"* ]] &&
    [ ! -e bad.npy ]
}
check "map: a tile of another grid is refused, naming the file and the axis" foreign_map

echo "slurm: $passed passed, $failed failed ($(($(date +%s) - t_start)) s)"
[ "$failed" -eq 0 ]
