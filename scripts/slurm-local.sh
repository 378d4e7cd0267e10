#!/usr/bin/env bash
# A single-node Slurm on this machine, for `predgait study submit --slurm` and its integration test.
#
#   scripts/slurm-local.sh start    start munged (unless running) + slurmctld + slurmd; wait until idle
#   scripts/slurm-local.sh stop     stop what start started (by pidfile, never by name)
#   scripts/slurm-local.sh status   exit 0 when the node is up
#   scripts/slurm-local.sh env      print `export SLURM_CONF=…` for clients (sbatch, squeue, sinfo)
#
# Needs root and the Debian packages slurm-wlm and munge (scripts/setup.sh --tests installs them).
# State, spool, logs, pidfiles and slurm.conf live in $PREDGAIT_SLURM_DIR (default /tmp/predgait-slurm).
# Exit status 3: Slurm or munge not installed, or not root (callers skip).
set -euo pipefail
dir="${PREDGAIT_SLURM_DIR:-/tmp/predgait-slurm}"
conf="$dir/slurm.conf"
export SLURM_CONF="$conf"
host="$(hostname -s)"

need() {
  if [[ $(id -u) -ne 0 ]]; then echo "slurm-local: needs root (slurmd runs as root)" >&2; exit 3; fi
  for c in slurmctld slurmd sbatch sinfo munged munge unmunge mungekey; do
    command -v "$c" >/dev/null || { echo "slurm-local: '$c' not found (apt-get install slurm-wlm munge)" >&2; exit 3; }
  done
}

# The pid in pidfile $1, only if it is a plain positive number (never signal 0, -1 or a group).
pid_of() {
  local p
  p="$(cat "$1" 2>/dev/null || true)"
  [[ "$p" =~ ^[0-9]+$ && "$p" -gt 1 ]] && echo "$p"
}

alive() {
  local p
  p="$(pid_of "$1")" && kill -0 "$p" 2>/dev/null
}

# Wait (up to $2 s) until the process of pidfile $1 has exited (the daemons linger ~2 s).
wait_gone() {
  local pid i
  pid="$(pid_of "$1")" || return 0
  for ((i = 0; i < $2 * 10; i++)); do
    kill -0 "$pid" 2>/dev/null || return 0
    sleep 0.1
  done
  return 1
}

node_state() { sinfo -h -n "$host" -o %T 2>/dev/null | head -1; }

start_munge() {
  local pidfile=/run/munge/munged.pid
  if alive "$pidfile"; then return 0; fi
  mkdir -p /run/munge /var/log/munge /var/lib/munge
  chown munge:munge /run/munge /var/log/munge /var/lib/munge
  chmod 0755 /run/munge
  if [[ ! -s /etc/munge/munge.key ]]; then
    mungekey -c
  fi
  chown munge:munge /etc/munge/munge.key
  chmod 0400 /etc/munge/munge.key
  runuser -u munge -- munged
  touch "$dir/munged.ours"
  for _ in $(seq 50); do
    munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && return 0
    sleep 0.1
  done
  echo "slurm-local: munged does not answer (munge -n | unmunge)" >&2
  exit 1
}

write_conf() {
  local node
  node="$(slurmd -C | head -1)"
  cat >"$conf" <<CONF
# single-node Slurm written by scripts/slurm-local.sh
ClusterName=predgait
SlurmctldHost=$host(127.0.0.1)
AuthType=auth/munge
SlurmUser=root
SlurmdUser=root
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MailProg=/bin/true
MpiDefault=none
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
$node NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=debug Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
}

start() {
  need
  if alive "$dir/slurmctld.pid" && alive "$dir/slurmd.pid" && [[ "$(node_state)" == idle* ]]; then
    echo "slurm-local: already running ($conf)"
    return 0
  fi
  mkdir -p "$dir/state" "$dir/spool"
  start_munge
  write_conf
  alive "$dir/slurmctld.pid" || slurmctld -c
  alive "$dir/slurmd.pid" || slurmd
  for _ in $(seq 100); do
    if [[ "$(node_state)" == idle* ]]; then
      echo "slurm-local: node $host idle; export SLURM_CONF=$conf"
      return 0
    fi
    sleep 0.1
  done
  echo "slurm-local: node $host did not become idle in 10 s (state: $(node_state)); logs in $dir" >&2
  tail -5 "$dir/slurmctld.log" "$dir/slurmd.log" >&2 || true
  exit 1
}

stop() {
  local f
  for f in "$dir/slurmd.pid" "$dir/slurmctld.pid"; do
    if alive "$f"; then kill "$(pid_of "$f")"; wait_gone "$f" 10 || echo "slurm-local: $(basename "$f" .pid) still running" >&2; fi
  done
  if [[ -e "$dir/munged.ours" ]] && alive /run/munge/munged.pid; then
    kill "$(pid_of /run/munge/munged.pid)"
    wait_gone /run/munge/munged.pid 10 || true
  fi
  rm -f "$dir/munged.ours"
  echo "slurm-local: stopped"
}

case "${1:-}" in
  start) start ;;
  stop) stop ;;
  status) need; alive "$dir/slurmctld.pid" && alive "$dir/slurmd.pid" && [[ "$(node_state)" == idle* || "$(node_state)" == mix* || "$(node_state)" == alloc* ]] ;;
  env) echo "export SLURM_CONF=$conf" ;;
  *) echo "usage: $0 start|stop|status|env" >&2; exit 2 ;;
esac
