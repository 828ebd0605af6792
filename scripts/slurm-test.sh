#!/usr/bin/env bash
# `make slurm-test`: a real single-node Slurm on this machine, from Debian's packages (slurm-wlm,
# munge). Writes a minimal slurm.conf, starts munged, slurmctld and slurmd, submits
# plans/slurm-test.toml as a 3-task array job with a merge job that depends on it
# (deploy/slurm/submit.sh), waits, compares the merged results.csv with an unsharded run byte for
# byte, and stops the daemons it started. Safe to run twice; needs root (or sudo) for apt-get.
set -euo pipefail
cd "$(dirname "$0")/.."
repo=$(pwd)

missing=()
for p in slurm-wlm munge; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "slurm-test: installing ${missing[*]}"
  sudo_cmd=(); [ "$(id -u)" -ne 0 ] && sudo_cmd=(sudo)
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

cargo build --release --bin heliotwist
export HELIOTWIST="$repo/target/release/heliotwist"

work=$(mktemp -d /tmp/heliotwist-slurm.XXXXXX)
pids=()
cleanup() {
  status=$?
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  daemons=()
  for f in "$work"/slurmd.pid "$work"/slurmctld.pid; do
    [ -f "$f" ] && daemons+=("$(cat "$f")")
  done
  [ -n "${munged_pid:-}" ] && daemons+=("$munged_pid")
  for pid in "${daemons[@]}"; do kill "$pid" 2>/dev/null || true; done
  # Wait (10 s at most) until they are gone, so a second run finds the ports free.
  for _ in $(seq 50); do
    alive=0
    for pid in "${daemons[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ $alive -eq 0 ] && break
    sleep 0.2
  done
  if [ $status -ne 0 ]; then
    echo "slurm-test: FAILED; the daemons' logs:" >&2
    tail -n 30 "$work"/*.log >&2 2>/dev/null || true
  fi
  rm -rf "$work"
  exit $status
}
trap cleanup EXIT

# munge: a key of our own and its own socket, so nothing of the machine's is touched.
dd if=/dev/urandom of="$work/munge.key" bs=1024 count=1 status=none
chmod 400 "$work/munge.key"
mkdir -p "$work/munge"
munged --force --key-file="$work/munge.key" --socket="$work/munge/munge.socket" \
  --pid-file="$work/munged.pid" --log-file="$work/munged.log" --seed-file="$work/munge.seed"
munged_pid=$(cat "$work/munged.pid")

host=$(uname -n | cut -d. -f1)
mkdir -p "$work/state" "$work/spool"
cat > "$work/slurm.conf" <<CONF
ClusterName=heliotwist
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$work/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
SlurmctldPort=16817
SlurmdPort=16818
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
JobCompType=jobcomp/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$work/slurm.conf"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF" -N "$host"

for _ in $(seq 60); do
  state=$(sinfo -h -o %T 2>/dev/null | head -n1 || true)
  [ "$state" = "idle" ] && break
  sleep 1
done
[ "$state" = "idle" ] || { echo "slurm-test: the node never became idle (state '$state')" >&2; exit 1; }
echo "slurm-test: single-node Slurm up ($(sinfo -h -o '%P %D %c CPUs %T'))"

out="$work/results"
submitted=$(deploy/slurm/submit.sh plans/slurm-test.toml "$out" 3)
echo "slurm-test: $submitted"
for _ in $(seq 300); do
  [ -z "$(squeue -h 2>/dev/null)" ] && break
  sleep 1
done
[ -z "$(squeue -h)" ] || { echo "slurm-test: jobs still queued after 300 s" >&2; squeue >&2; exit 1; }
[ -f "$out/merged/results.csv" ] || {
  echo "slurm-test: no merged results (a task or the merge failed)" >&2
  cat "$out"/*.out >&2 || true
  exit 1
}
"$HELIOTWIST" sweep --plan plans/slurm-test.toml --out "$work/unsharded" > /dev/null
if cmp -s "$out/merged/results.csv" "$work/unsharded/results.csv"; then
  cases=$(($(wc -l < "$out/merged/results.csv") - 1))
  echo "slurm-test: OK: 3 array tasks + a dependent merge gave $cases cases, identical to the unsharded run"
  cat "$out/merged/results.csv"
else
  echo "slurm-test: merged results differ from the unsharded run" >&2
  diff "$out/merged/results.csv" "$work/unsharded/results.csv" >&2 || true
  exit 1
fi
