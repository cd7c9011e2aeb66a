#!/bin/bash
# A long run that survives time limits and preemption: it checkpoints every CHECKPOINT_INTERVAL of
# simulated time; when Slurm signals the job (SIGTERM before the time limit with
# --signal=B:TERM@120, or on preemption), the signal is passed to mss as SIGUSR1 (Open MPI's mpirun
# forwards it to every rank), mss writes a checkpoint and exits with code 4, and the job requeues
# itself; the next start continues from the newest checkpoint, until the run is done.
#   sbatch -n 4 --signal=B:TERM@120 cluster/long_run.sbatch SCENE.yaml OUTPUT_DIR [-option value ...]
#SBATCH --job-name=mss-long
#SBATCH --output=mss-long-%j.out
#SBATCH --open-mode=append
#SBATCH --requeue
set -uo pipefail
scene=$1
output=$2
shift 2
mss=${MSS:-build/mss}
launcher=${MSS_LAUNCHER:-mpirun}
ranks=${SLURM_NTASKS:-1}
mkdir -p "$output"
echo "mss long run: start $((${SLURM_RESTART_COUNT:-0} + 1)) of job ${SLURM_JOB_ID:-local} on $ranks ranks" \
  | tee -a "$output/job-history.txt"
latest=$(ls "$output"/checkpoint-*.h5 2> /dev/null | sort | tail -n 1)
if [ -n "$latest" ]; then
  command=("$mss" restart "$latest" -output_dir "$output" "$@")
else
  command=("$mss" run "$scene" -output_dir "$output" "$@")
fi
$launcher -n "$ranks" "${command[@]}" &
pid=$!
trap 'kill -USR1 "$pid" 2> /dev/null' TERM USR1
wait "$pid"
status=$?
while kill -0 "$pid" 2> /dev/null; do # wait returns early when the trap runs
  wait "$pid"
  status=$?
done
echo "mss long run: exit code $status" | tee -a "$output/job-history.txt"
if [ "$status" -eq 4 ] && [ -n "${SLURM_JOB_ID:-}" ]; then
  echo "mss long run: stopped with a checkpoint, requeueing" | tee -a "$output/job-history.txt"
  scontrol requeue "$SLURM_JOB_ID"
fi
exit "$status"
