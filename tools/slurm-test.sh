#!/usr/bin/env bash
# Runs the demo sweep of examples/sweep.rs as a SLURM job array on a single-node SLURM that
# this script starts on localhost, and checks that the merged shards equal an unsharded run,
# wall-clock fields and version aside. On the way it checks the resume of a task whose last
# write was cut short and of a task that SLURM requeues, and that docs/cluster.md shows the
# sbatch script as it is.
#
# Installs Debian's slurmctld, slurmd, slurm-client and munge when they are missing (as root,
# with apt-get), then starts munged, slurmctld and slurmd by hand, without systemd, with
# their key, socket, configuration, state and logs in a temporary folder, and stops them on
# exit. The machine's own /etc/munge and /etc/slurm are not used. Nothing is written to the
# repository except cargo's build folder.
#
# Usage: bash tools/slurm-test.sh    (or SLURM_TEST=1 bash .ci/run)
#   SLURM_TEST_KEEP=1  keeps the temporary folder (logs, configuration, results) for a look.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)
started=$SECONDS
export PATH="$PATH:/usr/sbin:/sbin"

say() { echo "slurm-test: $*"; }
fail() {
  echo "slurm-test: FAIL: $*" >&2
  exit 1
}

# --- packages ------------------------------------------------------------------------------
need=()
command -v slurmctld >/dev/null 2>&1 || need+=(slurmctld)
command -v slurmd >/dev/null 2>&1 || need+=(slurmd)
command -v sbatch >/dev/null 2>&1 || need+=(slurm-client)
command -v munged >/dev/null 2>&1 || need+=(munge)
command -v python3 >/dev/null 2>&1 || need+=(python3)
if [ "${#need[@]}" -gt 0 ]; then
  [ "$(id -u)" -eq 0 ] || fail "missing ${need[*]}; run as root to install them with apt-get"
  say "installing ${need[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi
command -v cargo >/dev/null 2>&1 || fail "cargo is required (the Rust toolchain)"
# docs/cluster.md shows the sbatch script that this test submits: the copy must be the file.
python3 - tools/sweep-array.sbatch docs/cluster.md <<'EOF'
import sys
if open(sys.argv[1]).read() not in open(sys.argv[2]).read():
    sys.exit(f"slurm-test: FAIL: {sys.argv[2]} does not show {sys.argv[1]} as it is")
EOF

# --- the temporary folder and the clean-up --------------------------------------------------
# Under /tmp, not $TMPDIR: the munge socket's path must stay short (108 bytes at most).
tmp=$(mktemp -d /tmp/slurm-test.XXXXXX)
chmod 755 "$tmp" # munged wants every folder above its socket searchable by all
mkdir -p "$tmp/log" "$tmp/state" "$tmp/spool"
munge_pid="" ctld_pid="" slurmd_pid=""

stop_pid() { # PID: SIGTERM, up to 10 s to exit, then SIGKILL
  local pid=$1 i
  [ -n "$pid" ] || return 0
  kill "$pid" 2>/dev/null || return 0
  for i in $(seq 1 50); do
    kill -0 "$pid" 2>/dev/null || return 0
    sleep 0.2
  done
  kill -9 "$pid" 2>/dev/null || true
}

cleanup() {
  local rc=$?
  set +e
  if [ "$rc" -ne 0 ]; then
    for f in "$tmp"/log/*; do
      [ -f "$f" ] || continue
      echo "----- ${f#"$tmp"/} (last 25 lines)" >&2
      tail -n 25 "$f" >&2
    done
  fi
  stop_pid "$slurmd_pid"
  stop_pid "$ctld_pid"
  stop_pid "$munge_pid"
  wait 2>/dev/null
  if [ "${SLURM_TEST_KEEP:-0}" = 1 ]; then
    say "kept $tmp"
  else
    rm -rf "$tmp"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# --- munge: a key of its own and its own socket ---------------------------------------------
mkdir -m 755 "$tmp/munge"
sock=$tmp/munge/munge.socket
dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 600 "$tmp/munge/munge.key"
munged --foreground --socket="$sock" --key-file="$tmp/munge/munge.key" \
  --log-file="$tmp/log/munged.log" --pid-file="$tmp/munge/munged.pid" \
  --seed-file="$tmp/munge/munged.seed" >"$tmp/log/munged.out" 2>&1 &
munge_pid=$!
for i in $(seq 1 50); do
  munge -n -S "$sock" 2>/dev/null | unmunge -S "$sock" >/dev/null 2>&1 && break
  kill -0 "$munge_pid" 2>/dev/null || fail "munged exited (log/munged.out, log/munged.log below)"
  [ "$i" -lt 50 ] || fail "munged did not answer in 10 s"
  sleep 0.2
done

# --- slurm.conf: one node, this host, no cgroups, no accounting -----------------------------
node=$(hostname -s)
# The node's hardware as slurmd sees it: CPUs=... Boards=... ... RealMemory=...
hardware=$(slurmd -C | sed -n "1s/^NodeName=[^ ]* //p")
user=$(id -un)
# Two free ports on localhost, so a SLURM already on the machine is not disturbed.
read -r ctld_port slurmd_port < <(python3 -c '
import socket
s = [socket.socket() for _ in range(2)]
for x in s: x.bind(("127.0.0.1", 0))
print(*(x.getsockname()[1] for x in s))')
export SLURM_CONF=$tmp/slurm.conf
cat >"$SLURM_CONF" <<EOF
ClusterName=sweeptest
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=$user
SlurmdUser=$user
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$sock
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
PlugStackConfig=$tmp/plugstack.conf
MailProg=/bin/true
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
NodeName=$node NodeAddr=127.0.0.1 $hardware State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
: >"$tmp/plugstack.conf"

# --- the daemons, in the foreground of background jobs ---------------------------------------
slurmctld -D -f "$SLURM_CONF" >"$tmp/log/slurmctld.out" 2>&1 &
ctld_pid=$!
slurmd -D -N "$node" -f "$SLURM_CONF" >"$tmp/log/slurmd.out" 2>&1 &
slurmd_pid=$!
state=""
for i in $(seq 1 60); do
  state=$(sinfo -h -n "$node" -o %t 2>/dev/null || true)
  [ "$state" = idle ] && break
  kill -0 "$ctld_pid" 2>/dev/null || fail "slurmctld exited (log/slurmctld.* below)"
  kill -0 "$slurmd_pid" 2>/dev/null || fail "slurmd exited (log/slurmd.* below)"
  [ "$i" -lt 60 ] || fail "node $node not idle after 60 s (state '${state:-none}')"
  sleep 1
done
say "SLURM $(sinfo -V | awk '{print $2}') up: node $node ($hardware) idle after $((SECONDS - started)) s"

# --- the sweep binary, built once ------------------------------------------------------------
cargo build --release --quiet --example sweep
target=$(cd "${CARGO_TARGET_DIR:-target}" && pwd)
bin=$target/release/examples/sweep
[ -x "$bin" ] || fail "no $bin after the build"

# --- the reference: the whole sweep in one process ------------------------------------------
"$bin" --out "$tmp/whole" --quiet >"$tmp/log/whole.out"
say "unsharded run done ($(wc -l <"$tmp/whole/fig1.jsonl") records)"

# --- shard 3 as a task killed while writing its third record would leave it -----------------
# Its first two records (taken from the reference: a point's record does not depend on the
# sharding) and the first half of the third one, without its newline.
mkdir -p "$tmp/shards"
python3 - "$tmp/whole/fig1.jsonl" "$tmp/shards/fig1-shard-3-of-4.jsonl" <<'EOF'
import json, sys
lines = sorted((l for l in open(sys.argv[1]) if l.strip()), key=lambda l: json.loads(l)["index"])
mine = [l for l in lines if json.loads(l)["index"] % 4 == 3]
with open(sys.argv[2], "w") as f:
    f.write(mine[0] + mine[1] + mine[2][: len(mine[2]) // 2])
EOF

# --- the job array: one shard per task, the sbatch script of docs/cluster.md -----------------
export SWEEP_BIN=$bin SWEEP_OUT=$tmp/shards
jobid=$(timeout 600 sbatch --parsable --wait --array=0-3 --cpus-per-task=1 --time=10:00 \
  --chdir="$tmp" --output="$tmp/log/%x-%A_%a.out" tools/sweep-array.sbatch) ||
  fail "the job array failed or timed out (sbatch --wait: exit $?)"
jobid=${jobid%%;*}
say "job array $jobid done"
tasklog() { echo "$tmp/log/fig1-sweep-${jobid}_$1.out"; }
for k in 0 1 2; do
  grep -q "^5 tasks: 0 already done, 5 written (0 failed), 0 remaining$" "$(tasklog $k)" ||
    fail "task $k did not write its 5 points: $(cat "$(tasklog $k)")"
done
grep -q "^5 tasks: 2 already done, 3 written (0 failed), 0 remaining$" "$(tasklog 3)" ||
  fail "task 3 did not resume after its 2 complete records: $(cat "$(tasklog 3)")"
say "task 3 kept its 2 complete records and ran the cut one again"

# --- a requeue: task 1 runs again and finds all its points written ---------------------------
scontrol requeue "${jobid}_1"
# A requeued job waits for the credential lifetime (120 s) before it may start; start it now.
scontrol update JobId="${jobid}_1" StartTime=now
for i in $(seq 1 60); do
  info=$(scontrol show job "${jobid}_1")
  if grep -q "JobState=COMPLETED" <<<"$info" && grep -q "Restarts=1" <<<"$info"; then
    break
  fi
  grep -qE "JobState=(FAILED|CANCELLED|TIMEOUT|NODE_FAIL)" <<<"$info" &&
    fail "the requeued task 1 ended badly: $(grep -o 'JobState=[A-Z_]*' <<<"$info")"
  [ "$i" -lt 60 ] || fail "the requeued task 1 did not finish in 60 s"
  sleep 1
done
grep -q "restart 1" "$(tasklog 1)" && grep -q "^5 tasks: 5 already done, 0 written" "$(tasklog 1)" ||
  fail "the requeued task 1 did not skip its written points: $(cat "$(tasklog 1)")"
say "requeued task 1 skipped its 5 written points"

# --- the merge, as a job that depends on the array -------------------------------------------
timeout 300 sbatch --parsable --wait --dependency=afterok:"$jobid" --kill-on-invalid-dep=yes \
  --job-name=fig1-merge --chdir="$tmp" --output="$tmp/log/%x-%j.out" \
  --wrap "$bin --out $SWEEP_OUT --merge $SWEEP_OUT/fig1-shard-*-of-4.jsonl" >/dev/null ||
  fail "the merge job failed or timed out (exit $?)"
grep -q "^merged 20 records (0 duplicates left out) .*; 0 of 20 tasks missing$" \
  "$tmp"/log/fig1-merge-*.out || fail "unexpected merge: $(cat "$tmp"/log/fig1-merge-*.out)"

# --- the check: merged shards equal the unsharded run ----------------------------------------
python3 - "$tmp/whole/fig1.jsonl" "$tmp/shards/fig1.jsonl" <<'EOF'
import json, sys

def records(path):
    out = []
    for line in open(path):
        if not line.strip():
            continue
        r = json.loads(line)
        r.pop("version", None)
        if r.get("cost"):
            r["cost"].pop("warm_up_seconds", None)
            r["cost"].pop("measure_seconds", None)
        out.append(r)
    return sorted(out, key=lambda r: r["index"])

whole, merged = records(sys.argv[1]), records(sys.argv[2])
if [r["index"] for r in merged] != list(range(len(whole))):
    sys.exit(f"slurm-test: FAIL: merged indices {[r['index'] for r in merged]}, "
             f"expected 0..{len(whole) - 1}")
bad = [a["key"] for a, b in zip(whole, merged) if a != b]
if bad:
    sys.exit(f"slurm-test: FAIL: {len(bad)} of {len(whole)} merged records differ from the "
             f"unsharded run: {', '.join(bad)}")
print(f"slurm-test: the {len(merged)} merged records equal the unsharded run "
      "(wall-clock fields and version aside)")
EOF
say "ok in $((SECONDS - started)) s"
