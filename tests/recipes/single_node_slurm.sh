#!/usr/bin/env bash
# A single-node Slurm for a test: munged, slurmctld and slurmd started in a temporary directory
# (their own sockets, ports, state and logs; nothing under /etc is changed), the command given run
# with SLURM_CONF pointing at it, then the daemons stopped.
#
# Usage: single_node_slurm.sh COMMAND [ARGS...]
# Needs Debian's slurm-wlm (slurmctld, slurmd, sbatch) and munge; run as root (the daemons run as
# root, as SlurmUser). Exit 77 (skipped) when they are not installed.
set -euo pipefail
for tool in slurmctld slurmd sbatch munged; do
  if ! command -v "$tool" > /dev/null && [[ ! -x /usr/sbin/$tool ]]; then
    echo "skipped: $tool not installed (apt-get install slurm-wlm)" >&2
    exit 77
  fi
done
export PATH=$PATH:/usr/sbin
dir=$(mktemp -d "${TMPDIR:-/tmp}/obstab_slurm_XXXXXX")
chmod 755 "$dir"
pids=()
cleanup() {
  local pid
  for pid in "${pids[@]}"; do kill "$pid" 2> /dev/null || true; done
  # slurmd may take a few seconds to stop: then it is killed
  for ((i = 0; i < 50; ++i)); do
    kill -0 "${pids[@]}" 2> /dev/null || break
    sleep 0.1
  done
  for pid in "${pids[@]}"; do kill -9 "$pid" 2> /dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2> /dev/null || true; done
  rm -rf "$dir"
}
trap cleanup EXIT
trap "exit 143" TERM INT
host=$(hostname -s)
# ports from the PID, so that two runs at once do not collide
port=$((20000 + ($$ % 20000) * 2))
mkdir -p "$dir/munge" "$dir/state" "$dir/spool"
cp /etc/munge/munge.key "$dir/munge/munge.key"
chmod 711 "$dir/munge"
chmod 600 "$dir/munge/munge.key"
munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/socket" \
  --pid-file="$dir/munge/munged.pid" --seed-file="$dir/munge/seed" --log-file="$dir/munge/log" -F 2>> "$dir/munge/log" &
pids+=($!)
cat > "$dir/slurm.conf" <<CONF
ClusterName=obstabtest
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
AuthInfo=socket=$dir/munge/socket
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
SlurmdTimeout=30
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$dir/slurm.conf
for ((i = 0; i < 50; ++i)); do
  [[ -S $dir/munge/socket ]] && break
  sleep 0.1
done
slurmctld -D -f "$SLURM_CONF" 2>> "$dir/slurmctld.log" &
pids+=($!)
slurmd -D -f "$SLURM_CONF" 2>> "$dir/slurmd.log" &
pids+=($!)
# the node is idle when sinfo says so (about a second or two)
for ((i = 0; i < 300; ++i)); do
  state=$(sinfo -h -n "$host" -o %t 2> /dev/null || true)
  [[ $state == idle ]] && break
  sleep 0.2
done
if [[ $state != idle ]]; then
  echo "single-node Slurm did not come up (node state '$state'); logs:" >&2
  tail -20 "$dir/slurmctld.log" "$dir/slurmd.log" >&2 || true
  exit 1
fi
status=0
"$@" || status=$?
if ((status != 0)); then tail -20 "$dir/slurmctld.log" "$dir/slurmd.log" >&2 || true; fi
exit "$status"
