#!/usr/bin/env bash
# Runs the cluster/ batch scripts on a real single-node Slurm started here: munged, slurmctld and
# slurmd on loopback ports with a configuration in a temporary folder (Debian slurm-wlm, munge).
#  1. a 2-task cluster/scaling.sbatch job; its CSV must hold the 1- and 2-rank rows;
#  2. a 2-task cluster/long_run.sbatch job that is signalled (SIGTERM to the batch shell, as Slurm
#     does before a time limit), checkpoints, requeues itself, restarts from its checkpoint and
#     finishes; its final state must equal an uninterrupted run bitwise.
# Every daemon it started is stopped at exit.
#   bash cluster/test_slurm.sh MSS_BINARY
set -euo pipefail
mss=$(readlink -f "$1")
root=$(cd "$(dirname "$0")/.." && pwd)
for program in munged slurmctld slurmd sbatch; do
  command -v "$program" > /dev/null || { echo "test_slurm: $program not found: apt-get install slurm-wlm munge"; exit 2; }
done
work=$(mktemp -d /tmp/mss-slurm-test.XXXXXX)
host=$(hostname -s)
port=$((20000 + $$ % 20000))
cleanup() {
  SLURM_CONF=$work/slurm.conf scontrol shutdown > /dev/null 2>&1 || true
  sleep 1
  for pidfile in "$work"/run/slurmctld.pid "$work"/run/slurmd.pid "$work"/munge/munged.pid; do
    [ -f "$pidfile" ] && kill "$(cat "$pidfile")" 2> /dev/null || true
  done
  sleep 1
  rm -rf "$work"
}
trap cleanup EXIT
mkdir -p "$work"/{state,spool,log,run,munge}
chmod 700 "$work/munge"
dd if=/dev/urandom of="$work/munge/munge.key" bs=1024 count=1 2> /dev/null
chmod 400 "$work/munge/munge.key"
munged --key-file="$work/munge/munge.key" --socket="$work/munge/munge.socket" --pid-file="$work/munge/munged.pid" \
  --log-file="$work/munge/munged.log" --seed-file="$work/munge/munged.seed" --force
cat > "$work/slurm.conf" <<CONF
ClusterName=msstest
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=$port
SlurmdPort=$((port + 1))
AuthType=auth/munge
AuthInfo=socket=$work/munge/munge.socket,cred_expire=10
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/run/slurmctld.pid
SlurmdPidFile=$work/run/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
JobRequeue=1
KillWait=10
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP OverSubscribe=FORCE:4
CONF
export SLURM_CONF=$work/slurm.conf
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for attempt in $(seq 1 60); do
  sinfo -h -o %t 2> /dev/null | grep -q idle && break
  sleep 0.5
done
sinfo -h -o %t | grep -q idle || { echo "test_slurm: the node did not come up"; cat "$work"/log/*.log; exit 1; }
launcher="mpirun --oversubscribe"
[ "$(id -u)" = 0 ] && launcher="$launcher --allow-run-as-root"
failures=0
cd "$root"

# 1. scaling job
sbatch --wait -n 2 -o "$work/scaling.out" \
  --export=ALL,MSS="$mss",MSS_RESULTS="$work/scaling.csv",MSS_LAUNCHER="$launcher" cluster/scaling.sbatch 6 10 \
  > /dev/null || true
rows=$(tail -n +2 "$work/scaling.csv" 2> /dev/null | wc -l)
if [ "$rows" -eq 4 ] && grep -q "^2,strong" "$work/scaling.csv" && grep -q "^2,weak" "$work/scaling.csv"; then
  echo "scaling job: 4 rows (1 and 2 ranks, strong and weak): ok"
else
  echo "scaling job: FAILED"; cat "$work/scaling.out" "$work/scaling.csv" 2> /dev/null; failures=$((failures + 1))
fi

# 2. preemption and requeue of a long run
scene=tests/scenes/checkpoint_block.yaml
# a fixed small step, so that the run lasts about 2 s: the signal must arrive while it runs
options=(-ts_max_time 3 -ts_dt 5e-5 -checkpoint_interval 0.25 -progress_interval 0)
$launcher -n 2 "$mss" run "$scene" -output_dir "$work/continuous" "${options[@]}" > /dev/null
job=$(sbatch --parsable -n 2 -o "$work/long.out" --export=ALL,MSS="$mss",MSS_LAUNCHER="$launcher" \
  cluster/long_run.sbatch "$scene" "$work/long" "${options[@]}")
for attempt in $(seq 1 600); do
  ls "$work"/long/checkpoint-*.h5 > /dev/null 2>&1 && break
  sleep 0.1
done
scancel --signal=TERM --batch "$job"
# wait for the requeued job to finish the run (the summary says ok), at most 5 minutes
run_status() { /usr/bin/python3 -c "import json; print(json.load(open('$work/long/summary.json'))['status'])" 2> /dev/null || true; }
for attempt in $(seq 1 1200); do
  [ "$(run_status)" = ok ] && break
  # (a requeued job starts after the credential lifetime, cred_expire = 10 s in this configuration)
  sleep 0.25
done
for attempt in $(seq 1 120); do # then for the job to leave the queue
  squeue -h -j "$job" 2> /dev/null | grep -q . || break
  sleep 0.25
done
starts=$(grep -c "start" "$work/long/job-history.txt" 2> /dev/null || true)
status=$(run_status)
same=$(/usr/bin/python3 - "$work/continuous/final.h5" "$work/long/final.h5" <<'PY' 2> /dev/null || echo no
import sys, h5py, numpy as np
a, b = h5py.File(sys.argv[1], "r"), h5py.File(sys.argv[2], "r")
print("yes" if all(np.array_equal(a[k][...], b[k][...]) for k in ("position", "velocity", "particle_id")) else "no")
PY
)
if [ "$starts" -ge 2 ] && grep -q requeueing "$work/long/job-history.txt" && [ "$status" = ok ] && [ "$same" = yes ]; then
  echo "long run: signalled, checkpointed, requeued, restarted ($starts starts), finished, bitwise equal: ok"
else
  echo "long run: FAILED (starts $starts, status '$status', equal to the continuous run: $same)"
  cat "$work/long/job-history.txt" "$work/long.out" 2> /dev/null | tail -20
  failures=$((failures + 1))
fi
echo "$((2 - failures)) passed, $failures failed"
exit $((failures > 0))
