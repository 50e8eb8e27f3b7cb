#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for tests/slurm/run.sh: munged, slurmctld and
# slurmd from the distribution's packages (slurm-wlm, munge), configured in a folder of
# their own, so nothing under /etc/slurm is touched.
#   source tests/slurm/cluster.sh start   # exports SLURM_CONF; daemons in the background
#   bash tests/slurm/cluster.sh stop
# Needs root or sudo (slurmd runs jobs as their submitting user). Process tracking by the process
# tree (proctrack/linuxproc) and no task confinement: containers often lack the cgroups that
# the default plugins want.
set -euo pipefail
state=${LAWER_SLURM_STATE:-/tmp/lawer-slurm}
export SLURM_CONF=$state/slurm.conf
# The daemons run as root; a user with sudo (CI) starts them through it.
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"

start() {
  rm -rf "$state"/ctld "$state"/spool  # no jobs of an earlier run
  mkdir -p "$state"/{ctld,spool,log}
  local node cpus mem
  node=$(uname -n | cut -d. -f1)
  cpus=$(nproc)
  mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 512 ))
  cat > "$SLURM_CONF" <<CONF
ClusterName=lawer-test
SlurmctldHost=$node(127.0.0.1)
SlurmUser=root
SlurmctldPort=${LAWER_SLURM_PORT:-6817}
SlurmdPort=$(( ${LAWER_SLURM_PORT:-6817} + 1 ))
AuthType=auth/munge
StateSaveLocation=$state/ctld
SlurmdSpoolDir=$state/spool
SlurmctldPidFile=$state/slurmctld.pid
SlurmdPidFile=$state/slurmd.pid
SlurmctldLogFile=$state/log/slurmctld.log
SlurmdLogFile=$state/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
SlurmdTimeout=300
InactiveLimit=0
KillWait=5
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
  [ -f /etc/munge/munge.key ] || $SUDO mungekey --create
  # munged answers if a credential encodes and decodes (a dead munged's zombie or stale
  # socket does not).
  if ! munge -n </dev/null 2>/dev/null | unmunge >/dev/null 2>&1; then
    touch "$state/started-munged"
    $SUDO mkdir -p /run/munge
    $SUDO chown munge:munge /run/munge 2>/dev/null || true
    $SUDO runuser -u munge -- /usr/sbin/munged --force
    munge -n </dev/null | unmunge >/dev/null || { echo "munged did not start" >&2; return 1; }
  fi
  $SUDO env SLURM_CONF="$SLURM_CONF" slurmctld
  $SUDO env SLURM_CONF="$SLURM_CONF" slurmd
  # The node is up once sinfo says idle.
  for _ in $(seq 1 60); do
    if sinfo -h -o %T 2>/dev/null | grep -q idle; then return 0; fi
    sleep 1
  done
  echo "the one-node Slurm cluster did not come up; logs in $state/log" >&2
  tail -n 20 "$state"/log/*.log >&2 || true
  return 1
}

stop() {
  local pids=()
  for f in "$state"/slurmd.pid "$state"/slurmctld.pid; do
    [ -f "$f" ] && pids+=("$(cat "$f")")
  done
  [ ${#pids[@]} -gt 0 ] && { $SUDO kill "${pids[@]}" 2>/dev/null || true; }
  # Then SIGKILL whatever has not ended within 10 s.
  for _ in $(seq 1 20); do
    alive=""
    for p in "${pids[@]}"; do
      if [ -e "/proc/$p" ] && ! grep -q '^State:.*Z' "/proc/$p/status" 2>/dev/null; then
        alive=1
      fi
    done
    [ -z "$alive" ] && break
    sleep 0.5
  done
  [ -n "${alive:-}" ] && { $SUDO kill -9 "${pids[@]}" 2>/dev/null || true; }
  rm -f "$state"/slurmd.pid "$state"/slurmctld.pid
  if [ -f "$state/started-munged" ]; then
    $SUDO pkill -x munged 2>/dev/null || true
    rm -f "$state/started-munged"
  fi
  sleep 1
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  *) echo "usage: cluster.sh start|stop" >&2; exit 2 ;;
esac
