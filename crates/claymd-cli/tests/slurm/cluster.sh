#!/usr/bin/env bash
# A single-node Slurm cluster on localhost for the sweep tests: munged, slurmctld and slurmd,
# all private to one folder (their own key, socket, spool, state, logs and slurm.conf), so
# that nothing on the machine is changed and several test runs do not meet.
#
#   cluster.sh start DIR   start the daemons; prints `export SLURM_CONF=DIR/slurm.conf`
#   cluster.sh stop DIR    stop them
#
# Needs root (slurmd starts jobs as their user) and Debian's slurmctld, slurmd,
# slurm-client and munge packages; exits 77 ("skip") when they are missing.
set -euo pipefail
cmd=${1:?usage: cluster.sh start|stop DIR}
dir=$(realpath -m "${2:?usage: cluster.sh start|stop DIR}")

stop() {
  for d in slurmd slurmctld munged; do
    if [[ -f "$dir/$d.pid" ]]; then
      kill "$(cat "$dir/$d.pid")" 2>/dev/null || true
    fi
  done
  sleep 1
  for d in slurmd slurmctld munged; do
    if [[ -f "$dir/$d.pid" ]]; then
      kill -9 "$(cat "$dir/$d.pid")" 2>/dev/null || true
      rm -f "$dir/$d.pid"
    fi
  done
}

if [[ $cmd == stop ]]; then
  stop
  exit 0
fi

for tool in munged slurmctld slurmd sbatch squeue scontrol; do
  if ! command -v "$tool" >/dev/null 2>&1 && [[ ! -x /usr/sbin/$tool ]]; then
    echo "cluster.sh: $tool not found (apt-get install slurmctld slurmd slurm-client munge)" >&2
    exit 77
  fi
done
if [[ $(id -u) -ne 0 ]]; then
  echo "cluster.sh: needs root to start slurmd" >&2
  exit 77
fi
export PATH=$PATH:/usr/sbin
mkdir -p "$dir"/{spool,state,munge}
chmod 700 "$dir/munge"

# munge: a private key and socket
dd if=/dev/urandom of="$dir/munge/munge.key" bs=1 count=1024 status=none
chmod 400 "$dir/munge/munge.key"
munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/socket" \
  --pid-file="$dir/munged.pid" --log-file="$dir/munged.log" --seed-file="$dir/munge/seed"

host=$(hostname -s)
cpus=$(nproc)
# a free port pair for slurmctld and slurmd
base=$(( 20000 + ($$ % 20000) ))
cat > "$dir/slurm.conf" <<CONF
# single-node test cluster (written by cluster.sh)
ClusterName=claymdtest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$base
SlurmdPort=$((base + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/socket
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
# schedule at once (the defaults wait up to a minute between passes)
SchedulerParameters=sched_interval=1,bf_interval=1,defer_batch=0
MpiDefault=none
ReturnToService=2
KillWait=30
InactiveLimit=0
MinJobAge=300
SlurmctldTimeout=30
SlurmdTimeout=30
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$dir/slurm.conf
slurmctld -i -f "$dir/slurm.conf"
slurmd -f "$dir/slurm.conf"
for _ in $(seq 1 60); do
  if sinfo -h -o %T 2>/dev/null | grep -qx idle; then
    echo "export SLURM_CONF=$dir/slurm.conf"
    exit 0
  fi
  sleep 0.5
done
echo "cluster.sh: the node did not come up; logs in $dir" >&2
sinfo >&2 || true
tail -n 20 "$dir/slurmctld.log" "$dir/slurmd.log" >&2 || true
stop
exit 1
