#!/bin/bash
# Runs a detection campaign on a real one-node Slurm cluster through the job-array recipe
# (submit.sh), and checks that the merged summary equals the unsharded run's.
#
#   sudo cluster/slurm/one-node-check.sh [--runs R] [--shards N] [--seed S]
#
# As root on a Debian machine: installs slurm-wlm and munge with apt-get if they are missing,
# writes a one-node slurm.conf in a scratch folder, starts munged, slurmctld -D and slurmd -D,
# and stops them at the end. Not part of .ci/run (it needs root and a few minutes).
set -euo pipefail
runs=200 shards=4 seed=1
while [ $# -gt 0 ]; do
    case "$1" in
        --runs) runs=$2; shift 2 ;;
        --shards) shards=$2; shift 2 ;;
        --seed) seed=$2; shift 2 ;;
        *) echo "error: unknown option $1" >&2; exit 2 ;;
    esac
done
root=$(cd "$(dirname "$0")/../.." && pwd)
[ "$(id -u)" = 0 ] || { echo "error: run as root (it starts munged, slurmctld and slurmd)" >&2; exit 2; }
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi
(cd "$root" && cargo build -p xtask --release --quiet)
bin=$root/target/release/xtask

work=$(mktemp -d /tmp/ftarm-slurm.XXXXXX)
mkdir -p "$work"/{state,spool,log,run}
host=$(hostname -s)
cat >"$work/slurm.conf" <<CONF
ClusterName=ftarm-check
SlurmctldHost=$host
AuthType=auth/munge
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/run/slurmctld.pid
SlurmdPidFile=$work/run/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=check Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$work/slurm.conf
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    [ -n "${munge_pid:-}" ] && kill "$munge_pid" 2>/dev/null || true
}
trap cleanup EXIT

# munge: a key of its own if the machine has none; a socket in the scratch folder.
[ -s /etc/munge/munge.key ] || { mkdir -p /etc/munge; dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null; chmod 400 /etc/munge/munge.key; }
mkdir -p /run/munge
munged --force --pid-file="$work/run/munged.pid" 2>>"$work/log/munged.log"
munge_pid=$(cat "$work/run/munged.pid")
slurmctld -D -f "$SLURM_CONF" >>"$work/log/slurmctld.out" 2>&1 & pids+=($!)
sleep 2
slurmd -D -f "$SLURM_CONF" >>"$work/log/slurmd.out" 2>&1 & pids+=($!)
for _ in $(seq 60); do
    sinfo -h -o %t 2>/dev/null | grep -q idle && break
    sleep 1
done
sinfo -h -o %t | grep -q idle || { echo "error: the node did not come up; see $work/log" >&2; exit 1; }
echo "one-node Slurm up ($host, $(nproc) CPUs); scratch $work"

# The same campaign twice: unsharded, and as $shards shards through the recipe.
spec=$root/fixtures/campaigns/reference.json
robot=$root/fixtures/sirts.json
"$bin" campaign --spec "$spec" --robot "$robot" --runs "$runs" --seed "$seed" \
    --out "$work/whole" --quiet >/dev/null
read -r array merge < <("$root/cluster/slurm/submit.sh" --shards "$shards" --out "$work/sharded" \
    --bin "$bin" -- --spec "$spec" --robot "$robot" --runs "$runs" --seed "$seed")
echo "submitted: shard array $array, merge $merge"
for _ in $(seq 600); do
    state=$(scontrol show job "$merge" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p')
    case "$state" in COMPLETED|FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY) break ;; esac
    sleep 1
done
[ "$state" = COMPLETED ] || { echo "error: the merge job ended $state; see $work/sharded/slurm-*.out" >&2; exit 1; }

python3 - "$work/whole" "$work/sharded/merged" <<'PY'
import json, sys
run_fields = {"jobs", "wall_time_s", "runs_file", "executed_runs", "resumed_runs", "shard", "merged_shards"}
def findings(d):
    s = json.load(open(f"{d}/summary.json"))
    return {k: v for k, v in s.items() if k not in run_fields}
def runs(d):
    return sorted((json.loads(l) for l in open(f"{d}/runs.jsonl")), key=lambda r: r["id"])
whole, merged = sys.argv[1:]
assert findings(whole) == findings(merged), "the merged summary differs from the unsharded one"
assert runs(whole) == runs(merged), "the merged runs differ from the unsharded ones"
s = findings(merged)
print(f"merged summary equals the unsharded one: {s['runs']} runs, {s['detected']} detected, "
      f"{s['false_alarms']} false alarms, {s['failed_runs']} failed")
PY
