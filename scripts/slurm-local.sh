#!/usr/bin/env bash
# A single-node Slurm on localhost for CI and for trying `monoscope-cli sweep --engine slurm`:
# munged, slurmctld and slurmd from Debian (slurm-wlm, munge), every file (config, key, state,
# logs, sockets) in one temporary folder, ports 16817/16818 on localhost only.
#   scripts/slurm-local.sh start [DIR]   starts it; prints "export SLURM_CONF=DIR/slurm.conf"
#   scripts/slurm-local.sh stop [DIR]    stops the daemons it started (by their pid files)
#   scripts/slurm-local.sh test BUILD    start, a 2 x 2 sweep through it to the merged table, stop
# DIR defaults to ${TMPDIR:-/tmp}/monoscope-slurm. Runs as the current user (root in CI).
set -euo pipefail
cmd=${1:-}
here=$(cd "$(dirname "$0")/.." && pwd)

start() {
  local d=$1
  mkdir -p "$d"/{state,spool,log,munge}
  chmod 700 "$d/munge"
  [ -f "$d/munge/munge.key" ] || { head -c 1024 /dev/urandom >"$d/munge/munge.key"; chmod 400 "$d/munge/munge.key"; }
  local sock=$d/munge/munge.socket
  munged --force --key-file="$d/munge/munge.key" --socket="$sock" --pid-file="$d/munge/munged.pid" \
    --log-file="$d/log/munged.log" --seed-file="$d/munge/munge.seed"
  local cpus; cpus=$(nproc)
  cat >"$d/slurm.conf" <<EOF
ClusterName=monoscope-ci
SlurmctldHost=localhost
SlurmUser=$(id -un)
SlurmdUser=$(id -un)
AuthType=auth/munge
AuthInfo=socket=$sock
CredType=cred/munge
SlurmctldPort=16817
SlurmdPort=16818
StateSaveLocation=$d/state
SlurmdSpoolDir=$d/spool
SlurmctldPidFile=$d/slurmctld.pid
SlurmdPidFile=$d/slurmd.pid
SlurmctldLogFile=$d/log/slurmctld.log
SlurmdLogFile=$d/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
MaxArraySize=100001
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=local Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
  export SLURM_CONF=$d/slurm.conf
  slurmctld -f "$SLURM_CONF"
  slurmd -f "$SLURM_CONF"
  for _ in $(seq 1 60); do
    if sinfo -h -o %T 2>/dev/null | grep -q idle; then echo "export SLURM_CONF=$SLURM_CONF"; return 0; fi
    sleep 1
  done
  echo "slurm-local: the node did not come up; logs in $d/log" >&2
  tail -5 "$d"/log/*.log >&2 || true
  return 1
}

stop() {
  local d=$1
  for f in "$d/slurmd.pid" "$d/slurmctld.pid" "$d/munge/munged.pid"; do
    [ -f "$f" ] && kill "$(cat "$f")" 2>/dev/null || true
  done
}

dir=${2:-${TMPDIR:-/tmp}/monoscope-slurm}
case $cmd in
  start) start "$dir" ;;
  stop) stop "$dir" ;;
  test)
    build=${2:?usage: slurm-local.sh test BUILD_DIR}
    build=$(cd "$build" && pwd)
    d=$(mktemp -d "${TMPDIR:-/tmp}/monoscope-slurm.XXXXXX")
    trap 'stop "$d"' EXIT
    start "$d" >/dev/null
    export SLURM_CONF=$d/slurm.conf
    cli=$build/app/cli/monoscope-cli
    "$cli" simulate --out "$d/log" --set sim_frames=30 --set sim_width=64 --set sim_height=48 \
      --set sim_threads=1 --set seed=5 >/dev/null 2>&1
    cat >"$d/t.sweep.json" <<EOF
{"format": "monoscope-sweep", "version": 1, "subcommand": "localize",
 "datasets": [{"name": "tiny", "path": "$d/log"}], "seeds": [1, 2],
 "grid": {"mcl_particles": [600, 1000]}, "goals": [{"figure": "rmse_m", "max": 0.5}]}
EOF
    "$cli" sweep "$d/t.sweep.json" --engine slurm --jobs 2 --out "$d/sweep"
    for _ in $(seq 1 300); do
      [ -f "$d/sweep/slurm/merge.out" ] && ! squeue -h | grep -q . && break
      sleep 1
    done
    cat "$d/sweep/slurm/merge.out"
    rows=$(($(wc -l <"$d/sweep/runs.csv") - 1))
    ok=$(grep -c ',ok,' "$d/sweep/runs.csv" || true)
    echo "slurm-local: $rows runs merged, $ok ok"
    [ "$rows" = 4 ] && [ "$ok" = 4 ] || { echo "slurm-local: FAILED; files kept in $d" >&2; exit 1; }
    stop "$d"; trap - EXIT; sleep 1; rm -rf "$d"
    ;;
  *) echo "usage: $0 start|stop [DIR] | test BUILD_DIR" >&2; exit 2 ;;
esac
