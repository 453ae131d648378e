#!/usr/bin/env bash
# A throw-away single-node Slurm cluster on this machine, for tests/batch/test_slurm.sh.
#   scripts/slurm/local_cluster.sh start DIR   install (Debian: slurm-wlm munge) if missing, configure
#                                              everything under DIR, start munged, slurmctld, slurmd;
#                                              prints 'export SLURM_CONF=DIR/slurm.conf'
#   scripts/slurm/local_cluster.sh stop DIR    cancel jobs, stop the three daemons started from DIR
# Needs root. Nothing outside DIR is configured: its own munge key and socket, its own
# free TCP ports, its own state and spool directories; the daemons are stopped by the
# process ids recorded in DIR. Known to work with Debian 12's Slurm 22.05 without systemd:
# proctrack/linuxproc, task/none, no accounting, NodeName=localhost NodeAddr=127.0.0.1.
set -euo pipefail
cmd=${1:-}
dir=${2:-}
[[ ($cmd == start || $cmd == stop) && -n $dir ]] || { sed -n '2,10p' "$0" >&2; exit 2; }
log() { echo "local_cluster: $*" >&2; }

stop() {
  export SLURM_CONF=$dir/slurm.conf
  if [[ -f $dir/slurm.conf ]] && command -v scancel >/dev/null; then timeout 10 scancel --full --user=root >/dev/null 2>&1 || true; fi
  for d in slurmd slurmctld munged; do
    [[ -f $dir/$d.pid.ours ]] || continue
    pid=$(cat "$dir/$d.pid.ours")
    if kill -0 "$pid" 2>/dev/null; then
      kill "$pid" 2>/dev/null || true
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -0 "$pid" 2>/dev/null && kill -9 "$pid" 2>/dev/null || true
    fi
    rm -f "$dir/$d.pid.ours"
  done
  log "stopped (logs in $dir)"
}

if [[ $cmd == stop ]]; then stop; exit 0; fi

[[ $(id -u) -eq 0 ]] || { log "needs root"; exit 77; }
if ! command -v slurmctld >/dev/null || ! command -v slurmd >/dev/null || ! command -v munged >/dev/null; then
  log "installing slurm-wlm and munge with apt-get"
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y -qq slurm-wlm munge >/dev/null 2>&1 || { apt-get update -qq && apt-get install -y -qq slurm-wlm munge >/dev/null; }
fi
id munge >/dev/null 2>&1 || { log "no 'munge' user after installing munge"; exit 1; }

mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
chmod 755 "$dir"
mkdir -p "$dir/munge" "$dir/state" "$dir/spool"
chown munge:munge "$dir/munge"
setpriv --reuid=munge --regid=munge --init-groups test -x "$dir/munge" ||
  { log "the munge user cannot reach $dir/munge (make every parent directory of $dir world-executable)"; exit 1; }
chmod 700 "$dir/munge"
# A key of our own, so that this cluster trusts nothing else on the machine.
dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
chown munge:munge "$dir/munge/munge.key"
chmod 400 "$dir/munge/munge.key"
# munged also wants its run directory owned by munge (Debian's default socket lives there).
install -d -o munge -g munge -m 755 /run/munge

free_port() { /usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }
ctl_port=$(free_port)
d_port=$(free_port)
while [[ $d_port == "$ctl_port" ]]; do d_port=$(free_port); done
cpus=$(nproc)
cat >"$dir/slurm.conf" <<CONF
ClusterName=uwbsimtest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$ctl_port
SlurmdPort=$d_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket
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
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MinJobAge=2
SlurmdTimeout=30
InactiveLimit=0
KillWait=5
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$dir/slurm.conf

setpriv --reuid=munge --regid=munge --init-groups munged --foreground --force \
  --socket="$dir/munge/munge.socket" --key-file="$dir/munge/munge.key" \
  --pid-file="$dir/munge/munged.pid" --log-file="$dir/munge/munged.log" --seed-file="$dir/munge/munged.seed" \
  >/dev/null 2>&1 &
echo $! >"$dir/munged.pid.ours"
for _ in $(seq 50); do [[ -S $dir/munge/munge.socket ]] && break; sleep 0.1; done
[[ -S $dir/munge/munge.socket ]] || { log "munged did not start (see $dir/munge/munged.log)"; stop; exit 1; }

slurmctld -D -f "$dir/slurm.conf" >"$dir/slurmctld.out" 2>&1 &
echo $! >"$dir/slurmctld.pid.ours"
slurmd -D -f "$dir/slurm.conf" >"$dir/slurmd.out" 2>&1 &
echo $! >"$dir/slurmd.pid.ours"

for _ in $(seq 150); do
  state=$(sinfo -h -N -o '%t' 2>/dev/null | head -1 || true)
  [[ $state == idle* ]] && break
  sleep 0.2
done
if [[ $state != idle* ]]; then
  log "the node did not come up (state '${state:-none}'; see $dir/slurmctld.log, $dir/slurmd.log)"
  stop
  exit 1
fi
log "up: $(sinfo -h -o '%P %D nodes, %c CPUs' | head -1), ports $ctl_port/$d_port"
echo "export SLURM_CONF=$dir/slurm.conf"
