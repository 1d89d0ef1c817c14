#!/usr/bin/env bash
# Scale-out on a real Slurm: a single-node cluster on this machine (munge,
# slurmctld, slurmd; generated config in a temp dir, everything on 127.0.0.1),
# the job-array script of docs/cluster.md for scenarios/quick.toml sharded 4 ways,
# `physrc merge`, and the merged summary compared with an unsharded run's.
#
# Run by .ci/run; runnable by hand from anywhere (as root, or with Slurm and
# munge installed): tests/slurm/run.sh
# Needs target/release/physrc and the plugins (cargo build --release --workspace),
# or the physrc binary named by PHYSRC_BIN (its folder holds the plugins);
# tests/tests/slurm.rs runs it so from `cargo test`.
# Exit status: 0 passed, 1 failed, 0 with a last line "SKIPPED: reason" when
# this machine cannot run Slurm (the reason says exactly why).
set -uo pipefail
REPO="$(cd "$(dirname "$0")/../.." && pwd)"
SHARDS=4
WAIT_LIMIT=${PHYSRC_SLURM_WAIT:-1800}   # seconds the array may take (bounded wait)

skip() { echo "SKIPPED: $*"; exit 0; }
fail() { echo "FAILED: $*"; exit 1; }

PHYSRC="${PHYSRC_BIN:-$REPO/target/release/physrc}"
[ -x "$PHYSRC" ] || fail "$PHYSRC missing: run cargo build --release --workspace first"

# 1. Slurm and munge from the Debian packages, if missing.
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
    [ "$(id -u)" = 0 ] || skip "slurmctld/slurmd/munged are not installed and installing them needs root (apt-get install slurm-wlm munge)"
    command -v apt-get >/dev/null || skip "slurmctld/slurmd/munged are not installed and there is no apt-get to install them"
    echo "installing slurm-wlm and munge from the Debian packages"
    if ! (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge) >/tmp/physrc-slurm-apt.log 2>&1; then
        skip "apt-get install slurm-wlm munge failed (no package mirror reachable?): $(tail -n 1 /tmp/physrc-slurm-apt.log)"
    fi
fi
[ "$(id -u)" = 0 ] || skip "slurmd must run as root to launch jobs (this script runs as uid $(id -u))"

# 2. A private cluster in a temp dir; stopped and removed at the end, whatever happens.
T="$(mktemp -d /tmp/physrc-slurm.XXXXXX)"
PIDS=()
cleanup() {
    [ -n "${SLURM_CONF:-}" ] && scancel --quiet -u root >/dev/null 2>&1
    for pid in "${PIDS[@]}"; do kill "$pid" 2>/dev/null; done
    sleep 1
    for pid in "${PIDS[@]}"; do kill -9 "$pid" 2>/dev/null; done
    rm -rf "$T"
}
trap cleanup EXIT
trap 'exit 1' INT TERM
mkdir -p "$T/state" "$T/spool" "$T/munge" "$T/runs"
chmod 700 "$T/munge"

# Free ports for slurmctld and slurmd (asked from the kernel, so parallel runs do not collide).
read -r CTLD_PORT SLURMD_PORT < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*[x.getsockname()[1] for x in s])')

dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$T/munge/munge.key"
munged --key-file="$T/munge/munge.key" --socket="$T/munge/munge.sock" \
       --pid-file="$T/munge/munged.pid" --log-file="$T/munge/munged.log" \
       --seed-file="$T/munge/munged.seed" --force >"$T/munge/start.log" 2>&1 \
    || skip "munged would not start: $(tail -n 1 "$T/munge/start.log") $(tail -n 1 "$T/munge/munged.log" 2>/dev/null)"
PIDS+=("$(cat "$T/munge/munged.pid")")

NODE="$(hostname -s)"
CPUS="$(nproc)"
cat >"$T/slurm.conf" <<CONF
ClusterName=physrc-ci
SlurmctldHost=$NODE(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$T/munge/munge.sock
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
SlurmdTimeout=60
NodeName=$NODE NodeAddr=127.0.0.1 CPUs=$CPUS State=UNKNOWN
PartitionName=ci Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$T/slurm.conf"

slurmctld -f "$SLURM_CONF" -i >"$T/slurmctld.out" 2>&1 \
    || skip "slurmctld would not start: $(tail -n 2 "$T/slurmctld.out" "$T/slurmctld.log" 2>/dev/null | tr '\n' ' ')"
for _ in $(seq 50); do [ -s "$T/slurmctld.pid" ] && break; sleep 0.2; done
[ -s "$T/slurmctld.pid" ] && PIDS+=("$(cat "$T/slurmctld.pid")")
slurmd -f "$SLURM_CONF" -N "$NODE" >"$T/slurmd.out" 2>&1 \
    || skip "slurmd would not start: $(tail -n 2 "$T/slurmd.out" "$T/slurmd.log" 2>/dev/null | tr '\n' ' ')"
for _ in $(seq 50); do [ -s "$T/slurmd.pid" ] && break; sleep 0.2; done
[ -s "$T/slurmd.pid" ] && PIDS+=("$(cat "$T/slurmd.pid")")

up=""
for _ in $(seq 60); do
    state="$(sinfo -h -n "$NODE" -o '%T' 2>/dev/null | head -n 1)"
    case "$state" in idle*|mixed*|alloc*) up=1; break ;; esac
    sleep 1
done
[ -n "$up" ] || skip "the node never became idle (state '${state:-none}'): $(tail -n 3 "$T/slurmd.log" "$T/slurmctld.log" 2>/dev/null | tr '\n' ' ')"
echo "slurm: single-node cluster up ($NODE, $CPUS CPUs, ports $CTLD_PORT/$SLURMD_PORT)"

# 3. The job-array script of docs/cluster.md, for quick.toml sharded 4 ways.
sed -n '/A Slurm job array for the paper sweep/,/^```$/p' "$REPO/docs/cluster.md" | sed -n '/^#!/,/^```$/p' | sed '$d' >"$T/readme-job.sh"
grep -q -- '--shard' "$T/readme-job.sh" || fail "could not find the job-array script in docs/cluster.md"
sed -e "s|--array=1-20|--array=1-$SHARDS|" \
    -e "s|--cpus-per-task=4|--cpus-per-task=1|" \
    -e "s|scenarios/paper.toml|scenarios/quick.toml|" \
    -e "s|}/20\"|}/$SHARDS\"|" \
    -e "s|runs/paper-shard-|$T/runs/quick-shard-|" \
    -e "s|srun target/release/physrc |srun $PHYSRC |" \
    "$T/readme-job.sh" >"$T/job.sh"
grep -q "quick.toml" "$T/job.sh" && grep -q "/$SHARDS\"" "$T/job.sh" || fail "the job script of docs/cluster.md did not take the substitutions: $(cat "$T/job.sh")"
JOB="$(cd "$REPO" && sbatch --parsable --chdir="$REPO" --output="$T/runs/slurm-%A_%a.out" "$T/job.sh")" \
    || fail "sbatch refused the job script"
echo "slurm: submitted array job $JOB ($SHARDS tasks)"

# 4. Wait (bounded), then check every task completed.
waited=0
while squeue -h -j "$JOB" 2>/dev/null | grep -q .; do
    sleep 5; waited=$((waited + 5))
    [ "$waited" -lt "$WAIT_LIMIT" ] || fail "the array job was still running after $WAIT_LIMIT s"
done
for k in $(seq "$SHARDS"); do
    out="$T/runs/quick-shard-$k"
    [ -s "$out/trials.jsonl" ] || fail "shard $k left no trials.jsonl; its log: $(tail -n 5 "$T"/runs/slurm-*_"$k".out 2>/dev/null)"
done
echo "slurm: all $SHARDS shards finished in ~$waited s"

# 5. Merge, and compare with an unsharded run.
"$PHYSRC" merge "$T"/runs/quick-shard-* --output "$T/runs/merged" >"$T/merge.log" 2>&1 \
    || fail "physrc merge failed: $(tail -n 3 "$T/merge.log")"
(cd "$REPO" && "$PHYSRC" run scenarios/quick.toml --output "$T/runs/whole") >"$T/whole.log" 2>&1 \
    || fail "the unsharded run failed: $(tail -n 3 "$T/whole.log")"
cmp -s "$T/runs/merged/summary.csv" "$T/runs/whole/summary.csv" \
    || fail "merged summary differs from the unsharded one: $(diff "$T/runs/merged/summary.csv" "$T/runs/whole/summary.csv" | head -n 5)"
rows=$(($(wc -l <"$T/runs/whole/summary.csv") - 1))
echo "PASSED: slurm array of $SHARDS shards merged into a summary identical to the unsharded run's ($rows rows)"
