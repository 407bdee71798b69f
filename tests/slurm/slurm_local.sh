#!/usr/bin/env bash
# A real single-node SLURM on localhost, for tests: `slurm_local.sh start DIR` writes DIR/slurm.conf
# (this host, its CPUs, one partition), starts munged (unless one runs), slurmctld and slurmd with
# their state, spool and logs in DIR, and waits until the node is idle; `slurm_local.sh stop DIR`
# stops exactly what start started. Clients need SLURM_CONF=DIR/slurm.conf.
# Exit 77 (skipped) when the Debian packages slurm-wlm and munge are not installed.
set -euo pipefail
cmd=$1
dir=$(cd "$2" && pwd)
for b in slurmctld slurmd munged sbatch sinfo scontrol; do
  command -v "$b" >/dev/null 2>&1 || { echo "slurm_local: $b not found (apt-get install slurm-wlm munge)"; exit 77; }
done
export SLURM_CONF=$dir/slurm.conf
case $cmd in
start)
  host=$(hostname -s)
  cpus=$(nproc)
  mkdir -p "$dir/state" "$dir/spool" "$dir/log"
  cat >"$SLURM_CONF" <<CONF
ClusterName=qstest
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldPort=$((6817 + RANDOM % 500))
SlurmdPort=$((7400 + RANDOM % 500))
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
SlurmdTimeout=300
InactiveLimit=0
KillWait=30
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=qs Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
  if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then  # no working munged: start one
    mkdir -p /run/munge && chown munge:munge /run/munge 2>/dev/null || true
    if id munge >/dev/null 2>&1; then runuser -u munge -- munged; else munged --force; fi
    touch "$dir/started-munged"
    for _ in $(seq 1 50); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.1; done
  fi
  slurmctld -f "$SLURM_CONF"
  slurmd -f "$SLURM_CONF"
  for _ in $(seq 1 100); do
    if sinfo -h -o '%t' 2>/dev/null | grep -qE '^idle'; then echo "slurm_local: up ($host, $cpus CPUs)"; exit 0; fi
    sleep 0.3
  done
  echo "slurm_local: the node did not become idle"; sinfo 2>&1 || true
  tail -n 20 "$dir/log/slurmctld.log" "$dir/log/slurmd.log" 2>/dev/null || true
  exit 1
  ;;
stop)
  for f in slurmd slurmctld; do
    if [ -s "$dir/$f.pid" ]; then
      pid=$(cat "$dir/$f.pid")
      kill "$pid" 2>/dev/null || true
      for _ in $(seq 1 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    fi
  done
  if [ -e "$dir/started-munged" ]; then
    pkill -x munged || true
    for _ in $(seq 1 50); do pgrep -x munged >/dev/null || break; sleep 0.1; done
    rm -f "$dir/started-munged"
  fi
  ;;
*)
  echo "usage: slurm_local.sh start|stop DIR"; exit 2 ;;
esac
