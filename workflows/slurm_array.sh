#!/bin/bash
# Run an organoid sweep as a SLURM job array: array task I runs shard I of N
# (`organoid sweep --shard I/N`), N = the number of array tasks. Shards are disjoint,
# round-robin parts of the sweep's deterministic expansion, so together they run every
# run exactly once, and they may all write into the same results directory at once.
#
#   sbatch --array=1-16 workflows/slurm_array.sh                      # SWEEP, OUT below
#   sbatch --array=1-16 --export=ALL,SWEEP=configs/paper/fig1f.yaml,OUT=results/fig1f \
#          workflows/slurm_array.sh
#
# Choosing N (the array size) - see workflows/README.md:
#   1. `organoid sweep SWEEP -o OUT --dry-run --jobs C` prints R (runs to do) and the
#      cost per run t (from the results already in OUT when there are any, otherwise
#      the development machine's 0.35 us per cell per step; cluster cores may be
#      faster or slower: run a shard or two first and dry-run again to calibrate).
#   2. Each task runs ceil(R / N) runs on C = --cpus-per-task workers, i.e.
#      ceil(ceil(R / N) / C) rounds of t.  Pick the smallest N with
#          ceil(ceil(R / N) / C) x t  <=  ~0.8 x the --time limit
#      (leave headroom: a run cut by the time limit is lost and redone).
#   Example: configs/paper/suppfig5.yaml, R = 1200, t = 17.6 min, C = 8, --time=04:00:00:
#   at most floor(0.8 x 240 / 17.6) = 10 rounds = 80 runs per task -> N = 15.
#   Example: configs/paper/fig1e.yaml, R = 325, t = 35 min, C = 8, 4 h: 5 rounds = 40 runs
#   per task -> N = 9.
#   Any N gives the same results: it only decides how the runs are split.
#
# Resuming: every finished run is a file OUT/runs/<run_id>.h5 (written atomically,
# named by the hash of its resolved spec), and a rerun skips runs whose file is there.
# So after tasks were killed (time limit, node failure, scancel), submit the same
# array again: only the missing runs are run. You may also resubmit with a different
# N. To resubmit only some task ids (e.g. --array=3,7), keep the partition by passing
# the original N: --export=ALL,SHARDS=16 (otherwise N would be the new array's size).
# Runs recorded as "unstable" (the model blew up: a deterministic result of the spec)
# count as done; add --retry-failed via EXTRA_ARGS to rerun them. Runs that died with
# an "error" record are rerun automatically.
#
# Exit code of each task = that of `organoid sweep`: 0 all runs of the shard finished;
# 1 some run failed (unstable / error, listed in the task log; every other result is
# kept on disk, nothing is lost), or the worker pool broke (rerun to resume);
# 2 bad input (sweep file, shard, results directory), nothing run; 143 stopped by
# SIGTERM (scancel, the time limit): the runs in flight are lost, resubmit to resume.
# SLURM shows tasks with exit 1 or 2 as FAILED, cancelled ones as CANCELLED (`sacct -j
# JOBID` where the site keeps accounting; `scontrol show job JOBID` in any case, for
# some minutes after the job ended).
#
# Afterwards: each task rebuilds OUT/catalog.csv from the run files present when it
# ends, so while tasks run side by side the catalog is whatever the last one saw.
# When all tasks have finished, rebuild it once:
#     organoid catalog OUT
# (or let SLURM do it: sbatch --dependency=afterany:JOBID --wrap "organoid catalog OUT").
# Progress at any time: organoid status OUT

#SBATCH --job-name=organoid-sweep
#SBATCH --array=1-16               # N shards; override on the command line (see above)
#SBATCH --cpus-per-task=8          # C workers per task, one single-threaded run each
#SBATCH --mem-per-cpu=1G           # a N_c = 300 run needs about 250 MB; 632 cells ~ 0.5 GB
#SBATCH --time=04:00:00            # per task; see "Choosing N" above
#SBATCH --output=organoid-sweep-%A_%a.out   # %A job id, %a array task id (in the submit directory)
##SBATCH --partition=compute       # site-specific: uncomment and set
##SBATCH --account=myproject

set -euo pipefail

# ---------------------------------------------------------------- what to run
SWEEP="${SWEEP:-configs/paper/fig1e.yaml}"     # sweep preset (relative to the submit directory)
OUT="${OUT:-results/fig1e}"              # results directory, on a filesystem all nodes share
VENV="${VENV:-.venv}"                    # virtualenv with organoid installed ('' to skip activation)
EXTRA_ARGS="${EXTRA_ARGS:-}"             # e.g. --retry-failed
SHARDS="${SHARDS:-${SLURM_ARRAY_TASK_COUNT:-}}"   # N; see "Resuming" above

# ---------------------------------------------------------------- environment
cd "${SLURM_SUBMIT_DIR:-.}"
if [[ -n "${VENV}" ]]; then
    # shellcheck disable=SC1091
    source "${VENV}/bin/activate"
fi
# One simulation is one thread: keep libraries from starting their own thread pools.
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 NUMBA_NUM_THREADS=1
# Thomson shells are cached on disk (atomic writes): share one cache between tasks.
export ORGANOID_CACHE="${ORGANOID_CACHE:-${HOME}/.cache/organoid/thomson}"

if [[ -z "${SLURM_ARRAY_TASK_ID:-}" || -z "${SHARDS}" ]]; then
    echo "slurm_array.sh: not an array task; submit with sbatch --array=1-N" >&2
    exit 2
fi
TASK="${SLURM_ARRAY_TASK_ID}"
if (( TASK < 1 || TASK > SHARDS )); then
    echo "slurm_array.sh: array task id ${TASK} outside 1..${SHARDS}: use --array=1-N (1-based)" >&2
    exit 2
fi
JOBS="${SLURM_CPUS_PER_TASK:-1}"

echo "organoid sweep ${SWEEP} -> ${OUT}: shard ${TASK}/${SHARDS} on $(hostname) with ${JOBS} workers," \
     "job ${SLURM_ARRAY_JOB_ID:-?}_${TASK}, $(date -Is)"

# ---------------------------------------------------------------- run the shard
# scancel and the time limit send SIGTERM to every process of the task, then SIGKILL
# after the site's KillWait (30 s by default). organoid answers SIGTERM by giving up the
# runs in flight (their claims released) and rebuilding the catalog; this trap keeps the
# script waiting for that instead of ending first (which would end the task, and kill
# organoid, at once).
trap 'echo "shard ${TASK}/${SHARDS}: SIGTERM (scancel or the time limit): organoid is recording and stopping" >&2' TERM
rc=0
# shellcheck disable=SC2086  # EXTRA_ARGS is a list of options
organoid sweep "${SWEEP}" -o "${OUT}" \
    --shard "${TASK}/${SHARDS}" \
    --jobs "${JOBS}" \
    --quiet ${EXTRA_ARGS} || rc=$?

case "${rc}" in
    0) echo "shard ${TASK}/${SHARDS}: all runs done" ;;
    1) echo "shard ${TASK}/${SHARDS}: some runs failed (listed above); finished runs are kept in ${OUT}" >&2 ;;
    2) echo "shard ${TASK}/${SHARDS}: bad input, nothing run" >&2 ;;
    143) echo "shard ${TASK}/${SHARDS}: stopped by SIGTERM; runs in flight are lost, finished ones kept in ${OUT}; resubmit to resume" >&2 ;;
    *) echo "shard ${TASK}/${SHARDS}: organoid exited with ${rc} (killed or interrupted?); resubmit to resume" >&2 ;;
esac
echo "when every task has ended: organoid catalog ${OUT}   (progress: organoid status ${OUT})"
exit "${rc}"
