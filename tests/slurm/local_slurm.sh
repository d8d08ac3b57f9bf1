#!/usr/bin/env bash
# A throw-away single-node Slurm on this machine, for the Slurm tests and the throughput note (docs/slurm.md).
#
#   local_slurm.sh start DIR   munged, slurmctld and slurmd on 127.0.0.1 with everything (key, slurm.conf, spool,
#                              state, logs, pid files, sockets) under DIR; prints `export SLURM_CONF=DIR/slurm.conf`.
#                              Exit 1 with the daemons' logs when they do not come up.
#   local_slurm.sh stop DIR    stops exactly the daemons that `start DIR` started (their pid files), nothing else.
#   local_slurm.sh logs DIR    prints the daemons' logs.
#
# Needs root and Debian's slurm-wlm and munge (make deps); DIR at most 60 characters long (sockets live in it).
# Nothing outside DIR is touched: a private munge socket
# (AuthInfo=socket=...), free TCP ports chosen at start, so several instances (parallel test runs) coexist.
# proctrack/linuxproc, task/none and no accounting: no cgroups, which containers often lack.
set -euo pipefail

cmd=${1:-}
dir=${2:-}
if [[ -z "$cmd" || -z "$dir" ]]; then
  echo "usage: $0 start|stop|logs DIR" >&2
  exit 2
fi

logs() {
  local f
  for f in "$dir"/munged.log "$dir"/slurmctld.log "$dir"/slurmd.log "$dir"/slurmctld.stderr "$dir"/slurmd.stderr \
           "$dir"/munged.stderr; do
    [[ -s "$f" ]] || continue
    echo "----- $f (last 40 lines) -----"
    tail -n 40 "$f"
  done
}

stop_pidfile() {  # stop_pidfile FILE NAME: TERM, then KILL after 10 s, only if the pid still runs NAME
  local f=$1 name=$2 pid i
  [[ -s "$f" ]] || return 0
  pid=$(cat "$f")
  if [[ -n "$pid" ]] && kill -0 "$pid" 2>/dev/null && grep -q "$name" "/proc/$pid/comm" 2>/dev/null; then
    kill -TERM "$pid" 2>/dev/null || true
    for i in $(seq 100); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.1
    done
    kill -0 "$pid" 2>/dev/null && kill -KILL "$pid" 2>/dev/null || true
  fi
  rm -f "$f"
}

stop() {
  # slurmd first: it may still be running a job step (slurmstepd) that talks to slurmctld.
  stop_pidfile "$dir/slurmd.pid" slurmd
  stop_pidfile "$dir/slurmctld.pid" slurmctld
  stop_pidfile "$dir/munged.pid" munged
}

port_in_use() {  # listening TCP sockets, from /proc (no ss/netstat needed)
  local hex
  hex=$(printf '%04X' "$1")
  grep -qi ":$hex 00000000:0000 0A" /proc/net/tcp /proc/net/tcp6 2>/dev/null
}

free_port() {
  local p
  while :; do
    p=$((20000 + RANDOM % 40000))
    port_in_use "$p" || port_in_use $((p + 1)) || { echo "$p"; return; }
  done
}

fail() {
  echo "local_slurm: $*" >&2
  logs >&2
  stop
  exit 1
}

start() {
  [[ "$(id -u)" == 0 ]] || { echo "local_slurm: must run as root (slurmd launches jobs as their user)" >&2; exit 1; }
  local b
  for b in munged slurmctld slurmd scontrol sinfo; do
    command -v "$b" >/dev/null || PATH=$PATH:/usr/sbin:/sbin
    command -v "$b" >/dev/null || { echo "local_slurm: '$b' not found: install slurm-wlm and munge (make deps)" >&2; exit 1; }
  done
  mkdir -p "$dir"
  dir=$(cd "$dir" && pwd)
  # Unix socket paths (munge's, slurmd's step sockets under the spool) must stay below 108 bytes.
  if (( ${#dir} > 60 )); then
    echo "local_slurm: '$dir' is ${#dir} characters long; use a folder of at most 60 (its sockets need short paths)" >&2
    exit 1
  fi
  chmod 700 "$dir"
  mkdir -p "$dir/state" "$dir/spool" "$dir/munge"
  chmod 700 "$dir/munge"

  # munge: a fresh 1 KiB key readable by root only.
  dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
  chmod 400 "$dir/munge/munge.key"
  local sock="$dir/munge/munge.socket"
  munged --force --key-file="$dir/munge/munge.key" --socket="$sock" --pid-file="$dir/munged.pid" \
    --log-file="$dir/munged.log" --seed-file="$dir/munge/munged.seed" 2>"$dir/munged.stderr" ||
    fail "munged did not start"
  local i
  for i in $(seq 50); do [[ -S "$sock" ]] && break; sleep 0.1; done
  [[ -S "$sock" ]] || fail "munged did not create its socket $sock"

  local host cpus mem
  host=$(hostname -s)
  cpus=$(nproc)
  mem=$(awk '/MemTotal/ {print int($2 / 1024 * 0.9)}' /proc/meminfo)
  # slurmctld binds to its SlurmctldHost address (127.0.0.1); slurmd to the address the host name resolves to,
  # which is loopback on most machines, else to every address (its port is still only used over loopback).
  local comm=NoCtldInAddrAny
  [[ "$(getent hosts "$host" | awk '{print $1; exit}')" == 127.* ]] && comm=NoCtldInAddrAny,NoInAddrAny
  local attempt ctld_port slurmd_port
  for attempt in 1 2 3; do
    ctld_port=$(free_port)
    slurmd_port=$((ctld_port + 1))
    cat >"$dir/slurm.conf" <<EOF
# Written by tests/slurm/local_slurm.sh: a single node on the loopback interface, nothing outside $dir.
ClusterName=vprbench
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$sock
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
SchedulerParameters=sched_interval=1
MpiDefault=none
ReturnToService=2
SlurmdParameters=config_overrides
CommunicationParameters=$comm
MinJobAge=300
KillWait=5
InactiveLimit=0
NodeName=vprnode NodeHostname=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=vprnode Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
EOF
    export SLURM_CONF="$dir/slurm.conf"
    rm -f "$dir/slurmctld.log" "$dir/slurmd.log"
    slurmctld -c -f "$SLURM_CONF" 2>"$dir/slurmctld.stderr" || fail "slurmctld did not start"
    for i in $(seq 100); do scontrol ping 2>/dev/null | grep -q UP && break; sleep 0.1; done
    if scontrol ping 2>/dev/null | grep -q UP; then break; fi
    # A port taken between the check and the bind: try others.
    if grep -q "Address already in use" "$dir/slurmctld.log" 2>/dev/null && [[ $attempt -lt 3 ]]; then
      stop_pidfile "$dir/slurmctld.pid" slurmctld
      continue
    fi
    fail "slurmctld does not answer 'scontrol ping'"
  done
  slurmd -N vprnode -f "$SLURM_CONF" 2>"$dir/slurmd.stderr" || fail "slurmd did not start"
  local state=""
  for i in $(seq 200); do
    state=$(sinfo -h -N -n vprnode -o '%t' 2>/dev/null || true)
    [[ "$state" == idle* || "$state" == mix* || "$state" == alloc* ]] && break
    sleep 0.1
  done
  [[ "$state" == idle* || "$state" == mix* || "$state" == alloc* ]] ||
    fail "node vprnode is '${state:-unknown}', not idle, after 20 s"
  echo "export SLURM_CONF=$dir/slurm.conf"
}

case "$cmd" in
  start) start ;;
  stop) stop ;;
  logs) logs ;;
  *) echo "usage: $0 start|stop|logs DIR" >&2; exit 2 ;;
esac
