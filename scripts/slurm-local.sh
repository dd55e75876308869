#!/usr/bin/env bash
# A throwaway single-node Slurm cluster for tests, CI and trying `--executor slurm` on one
# machine. It installs nothing: the packages come first (see docs/cluster.md):
#   apt-get install -y --no-install-recommends slurmctld slurmd slurm-client munge
#
#   scripts/slurm-local.sh start [DIR]   start munged, slurmctld and slurmd; print `export SLURM_CONF=...`
#   scripts/slurm-local.sh stop  [DIR]   cancel its jobs, then stop exactly the daemons it started
#   scripts/slurm-local.sh env   [DIR]   print `export SLURM_CONF=...` for a running cluster
#
# DIR (default $GAITLAB_SLURM_DIR or /tmp/gaitlab-slurm) holds everything: config, munge key and
# socket, state, spool, pid and log files. It must lie under /tmp (or another path whose every
# folder is world-executable): munged refuses a socket below /root.
# Ports: GAITLAB_SLURM_CTLD_PORT (default 6817) and GAITLAB_SLURM_D_PORT (default 6818), so a
# host that runs its own Slurm can keep its ports. Must run as root (slurmd launches the jobs).
set -euo pipefail

cmd="${1:-}"
dir="${2:-${GAITLAB_SLURM_DIR:-/tmp/gaitlab-slurm}}"
ctld_port="${GAITLAB_SLURM_CTLD_PORT:-6817}"
d_port="${GAITLAB_SLURM_D_PORT:-6818}"
conf="$dir/slurm.conf"

die() {
  echo "slurm-local: $*" >&2
  exit 1
}

require_tools() {
  local missing=()
  for t in munged mungekey slurmctld slurmd sinfo sbatch squeue scontrol scancel; do
    command -v "$t" >/dev/null || missing+=("$t")
  done
  if [ "${#missing[@]}" -gt 0 ]; then
    echo "slurm-local: not installed: ${missing[*]}" >&2
    echo "slurm-local: apt-get install -y --no-install-recommends slurmctld slurmd slurm-client munge" >&2
    exit 3
  fi
}

# Sends SIGTERM to the pid in a pid file, waits up to 5 s, then SIGKILL; only that pid.
stop_pid_file() {
  local file="$1" pid
  [ -f "$file" ] || return 0
  pid="$(cat "$file")"
  if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
    kill "$pid" 2>/dev/null || true
    for _ in $(seq 50); do
      kill -0 "$pid" 2>/dev/null || break
      sleep 0.1
    done
    kill -0 "$pid" 2>/dev/null && kill -9 "$pid" 2>/dev/null || true
  fi
  rm -f "$file"
}

write_conf() {
  local cpus mem
  cpus="$(nproc)"
  # 90 % of the machine's memory: more than it has makes the node `inval` (Low RealMemory).
  mem="$(free -m | awk '/^Mem:/ { print int($2 * 0.9) }')"
  cat >"$conf" <<EOF
# Written by scripts/slurm-local.sh: a throwaway single-node cluster.
ClusterName=gaitlab
SlurmctldHost=localhost
SlurmctldPort=$ctld_port
SlurmdPort=$d_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/log/jobcomp.txt
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerParameters=batch_sched_delay=0,kill_invalid_depend
ReturnToService=2
MinJobAge=3600
KillWait=2
MailProg=/bin/true
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
}

start() {
  require_tools
  [ "$(id -u)" = 0 ] || die "must run as root (slurmd starts the jobs)"
  if [ -f "$dir/run/slurmctld.pid" ] && kill -0 "$(cat "$dir/run/slurmctld.pid")" 2>/dev/null; then
    die "a cluster is already running in $dir (stop it first: $0 stop $dir)"
  fi
  rm -rf "$dir/state" "$dir/spool" "$dir/run" "$dir/munge"
  mkdir -p "$dir"/{munge,state,spool,run,log}
  # munged needs every folder above its socket world-executable.
  chmod 755 "$dir" "$dir"/{munge,state,spool,run,log}
  mungekey -c -b 1024 -k "$dir/munge/munge.key" >/dev/null 2>&1 ||
    die "mungekey failed"
  chmod 600 "$dir/munge/munge.key"
  munged --socket="$dir/munge/munge.socket" --key-file="$dir/munge/munge.key" \
    --pid-file="$dir/run/munged.pid" --log-file="$dir/log/munged.log" \
    --seed-file="$dir/munge/munge.seed" ||
    die "munged did not start (see $dir/log/munged.log)"
  write_conf
  slurmctld -f "$conf" || die "slurmctld did not start (see $dir/log/slurmctld.log)"
  slurmd -f "$conf" || die "slurmd did not start (see $dir/log/slurmd.log)"
  export SLURM_CONF="$conf"
  local state=""
  for _ in $(seq 200); do
    state="$(sinfo -h -N -o %t 2>/dev/null || true)"
    [ "$state" = idle ] && break
    sleep 0.1
  done
  [ "$state" = idle ] ||
    die "node not idle after 20 s (sinfo says '${state}'; logs in $dir/log)"
  echo "export SLURM_CONF=$conf"
}

stop() {
  if [ -f "$conf" ] && [ -f "$dir/run/slurmctld.pid" ]; then
    export SLURM_CONF="$conf"
    local jobs
    jobs="$(squeue -h -o %i 2>/dev/null || true)"
    # shellcheck disable=SC2086 # one job id per word
    [ -z "$jobs" ] || scancel $jobs 2>/dev/null || true
  fi
  stop_pid_file "$dir/run/slurmd.pid"
  stop_pid_file "$dir/run/slurmctld.pid"
  stop_pid_file "$dir/run/munged.pid"
}

case "$cmd" in
start) start ;;
stop) stop ;;
env) [ -f "$conf" ] || die "no cluster configured in $dir"; echo "export SLURM_CONF=$conf" ;;
*)
  echo "usage: $0 start|stop|env [DIR]" >&2
  exit 2
  ;;
esac
