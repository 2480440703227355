#!/usr/bin/env bash
# SPDX-License-Identifier: GPL-2.0-or-later
# A one-node SLURM cluster on this machine, to run a sweep's job array (`wetshear sweep ...
# --emit-slurm DIR`, then `sbatch DIR/sweep.sbatch`) through a real scheduler.
#
#   workflow/sweep/slurm_local.sh start    install slurm-wlm + munge if missing (apt-get), write
#                                          DIR/slurm.conf (this host as controller and only node,
#                                          CPUs as nproc reports), start munged, slurmctld and
#                                          slurmd, wait until sinfo shows the node idle
#   workflow/sweep/slurm_local.sh stop     cancel the jobs left on this cluster, stop the daemons
#                                          that `start` started (their PID files in DIR) and no other
#   workflow/sweep/slurm_local.sh status   which of them run; the line to point the clients at it
#
# DIR is $WETSHEAR_SLURM_DIR (default /tmp/wetshear-slurm): config, munge key and socket, state,
# spool, logs and PID files; nothing is written elsewhere.  The controller listens on
# $WETSHEAR_SLURM_PORT (default 16817), slurmd on the next port: neither clashes with a system
# SLURM on 6817/6818.  The clients (sbatch, squeue, sinfo, scancel) find the cluster by
# SLURM_CONF=DIR/slurm.conf, which `start` prints.  Running `start` again on a running cluster
# only checks it; it waits $WETSHEAR_SLURM_WAIT_S (default 90) s for the node.  Needs root (the
# daemons run as root, as in a one-node test set-up).  Make targets: `make slurm`, `make slurm-stop`,
# `make slurm-status`.
set -euo pipefail
export PATH="$PATH:/usr/sbin:/sbin"   # the daemons live there; a user's PATH may lack them

DIR=${WETSHEAR_SLURM_DIR:-/tmp/wetshear-slurm}
PORT=${WETSHEAR_SLURM_PORT:-16817}
CONF=$DIR/slurm.conf
SOCK=$DIR/munge/munge.socket
PACKAGES="slurm-wlm munge"
WAIT_S=${WETSHEAR_SLURM_WAIT_S:-90}

die() { echo "slurm_local: error: $*" >&2; exit 2; }
say() { echo "slurm_local: $*"; }

case "$DIR" in /*) ;; *) DIR=$(pwd)/$DIR; CONF=$DIR/slurm.conf; SOCK=$DIR/munge/munge.socket;; esac
# a unix socket path is at most 107 bytes
[ ${#SOCK} -le 100 ] || die "WETSHEAR_SLURM_DIR=$DIR: too long a path for the munge socket (keep it under 80 characters)"
case "$WAIT_S" in ''|*[!0-9]*) die "WETSHEAR_SLURM_WAIT_S=$WAIT_S: give whole seconds";; esac
case "$PORT" in ''|*[!0-9]*) die "WETSHEAR_SLURM_PORT=$PORT: give a port number";; esac
[ "$PORT" -ge 1024 ] && [ "$PORT" -lt 65535 ] || die "WETSHEAR_SLURM_PORT=$PORT: give a port in 1024 .. 65534"

# ---- the daemons of this DIR ---------------------------------------------------------------------
# pid NAME: the PID in DIR/NAME.pid if that process is alive and is ours (its command line names
# DIR: a PID file left by a dead daemon, or a PID reused by another process, is not ours).
pid() {
  local f=$DIR/$1.pid p cmd
  [ -f "$f" ] || return 1
  p=$(tr -dc 0-9 <"$f")
  [ -n "$p" ] && [ -r "/proc/$p/cmdline" ] || return 1
  cmd=$(tr '\0' ' ' <"/proc/$p/cmdline" 2>/dev/null) || return 1
  [[ $cmd == *"$DIR/"* ]] || return 1
  echo "$p"
}

node_state() {  # the node's state as sinfo reports it ("idle", "mixed", "down*", ...), or nothing
  SLURM_CONF=$CONF timeout 10 sinfo -h -N -o %T 2>/dev/null | head -1 || true
}

stop_one() {
  local name=$1 p i
  if p=$(pid "$name"); then
    kill -TERM "$p" 2>/dev/null || true
    for i in $(seq 1 100); do [ -d "/proc/$p" ] || break; sleep 0.2; done
    if [ -d "/proc/$p" ]; then kill -KILL "$p" 2>/dev/null || true; sleep 0.5; fi
    say "stopped $name (pid $p)"
  fi
  rm -f "$DIR/$name.pid"
}

stop() {
  if pid slurmctld >/dev/null; then   # the jobs left on this one-node cluster are its own
    local ids
    ids=$(SLURM_CONF=$CONF timeout 10 squeue -h -o %A 2>/dev/null | sort -u | tr '\n' ' ' || true)
    if [ -n "${ids// /}" ]; then
      say "cancelling jobs $ids"
      SLURM_CONF=$CONF timeout 10 scancel $ids 2>/dev/null || true
      for _ in $(seq 1 60); do
        [ -z "$(SLURM_CONF=$CONF timeout 10 squeue -h -o %A 2>/dev/null || true)" ] && break; sleep 0.5
      done
    fi
  fi
  stop_one slurmd
  stop_one slurmctld
  stop_one munged
}

# ---- install -------------------------------------------------------------------------------------
install() {
  local missing="" p
  for p in $PACKAGES; do dpkg -s "$p" >/dev/null 2>&1 || missing="$missing $p"; done
  for p in munged slurmctld slurmd sbatch; do command -v "$p" >/dev/null || missing="$missing $p"; done
  [ -z "$missing" ] && return 0
  say "apt: installing $PACKAGES (missing:$missing)"
  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $PACKAGES; } \
    >"${TMPDIR:-/tmp}/wetshear-slurm-apt.log" 2>&1 \
    || die "apt-get could not install $PACKAGES (see ${TMPDIR:-/tmp}/wetshear-slurm-apt.log): this machine cannot run the SLURM route"
  for p in munged slurmctld slurmd sbatch; do
    command -v "$p" >/dev/null || die "$p not found after installing $PACKAGES"
  done
}

write_conf() {
  local host ncpu tmp
  host=$(hostname -s)
  ncpu=$(nproc)
  tmp=$CONF.tmp.$$
  cat >"$tmp" <<EOF
# One-node SLURM cluster of wetshear (workflow/sweep/slurm_local.sh); rewritten by every start.
ClusterName=wetshear
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$SOCK
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SwitchType=switch/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$DIR/log/jobcomp.txt
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SlurmdParameters=config_overrides
ReturnToService=2
MailProg=/bin/true
NodeName=$host NodeAddr=127.0.0.1 CPUs=$ncpu State=UNKNOWN
PartitionName=local Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
  mv -f "$tmp" "$CONF"
}

start() {
  # slurmd starts every job as its user: a one-node test cluster runs its daemons as root
  [ "$(id -u)" = 0 ] || die "start needs root (slurmd runs the jobs as their users); run it with sudo"
  install
  if pid munged >/dev/null && pid slurmctld >/dev/null && pid slurmd >/dev/null; then
    case "$(node_state)" in
      idle*|mixed*|alloc*) say "already running in $DIR (node $(node_state))"; status_line; return 0;;
    esac
  fi
  stop >/dev/null   # a half-started cluster of this DIR: start it anew
  mkdir -p "$DIR"/{munge,state,spool,log}
  chmod 755 "$DIR" "$DIR/munge"
  write_conf
  if [ ! -s "$DIR/munge/munge.key" ]; then
    mungekey --create --keyfile="$DIR/munge/munge.key" 2>/dev/null \
      || dd if=/dev/urandom of="$DIR/munge/munge.key" bs=1024 count=1 status=none
    chmod 400 "$DIR/munge/munge.key"
  fi
  munged --force --socket="$SOCK" --key-file="$DIR/munge/munge.key" --pid-file="$DIR/munged.pid" \
    --log-file="$DIR/log/munged.log" --seed-file="$DIR/munge/munged.seed" \
    || die "munged did not start (see $DIR/log/munged.log)"
  munge -n -S "$SOCK" | unmunge -S "$SOCK" >/dev/null || die "munged does not answer on $SOCK"
  slurmctld -f "$CONF" || die "slurmctld did not start (see $DIR/log/slurmctld.log)"
  slurmd -f "$CONF" -N "$(hostname -s)" || die "slurmd did not start (see $DIR/log/slurmd.log)"
  local t0=$SECONDS st=""
  while [ $((SECONDS - t0)) -lt "$WAIT_S" ]; do
    st=$(node_state)
    case "$st" in idle*) break;; esac
    pid slurmctld >/dev/null || die "slurmctld stopped (see $DIR/log/slurmctld.log)"
    pid slurmd >/dev/null || die "slurmd stopped (see $DIR/log/slurmd.log)"
    sleep 1
  done
  case "$st" in
    idle*) say "one-node cluster up in $((SECONDS - t0)) s: node $(hostname -s), $(nproc) CPUs, state in $DIR";;
    *) die "the node is not idle after $WAIT_S s (sinfo: ${st:-no answer}; see $DIR/log/)";;
  esac
  status_line
}

status_line() { echo "export SLURM_CONF=$CONF"; }

status() {
  local n rc=0 p
  for n in munged slurmctld slurmd; do
    if p=$(pid "$n"); then say "$n running (pid $p)"; else say "$n not running"; rc=1; fi
  done
  [ $rc = 0 ] && say "node: $(node_state)" && status_line
  return $rc
}

case "${1:-}" in
  start) start;;
  stop) stop;;
  status) status;;
  *) die "usage: $0 start|stop|status (state in \$WETSHEAR_SLURM_DIR, default /tmp/wetshear-slurm)";;
esac
