#!/bin/bash
# One production run of bplbm-mpi under SLURM: srun with every task of the allocation.
#
#   INPUT=inputs/case.cfg sbatch jobscripts/slurm-run.sh
#   INPUT=inputs/case.cfg SET="output.dir=out/case1 run.steps=100000" sbatch --nodes=4 jobscripts/slurm-run.sh
#
# Placeholders (edit here or override on the sbatch command line):
#   --nodes NODES, --ntasks-per-node TASKS (ranks per node), --time TIME,
#   --partition PARTITION and --account: site specific; remove one '#' to enable
# Environment:
#   INPUT        solver input (required)
#   SET          "key=value key=value"  settings overriding the input (each becomes --set key=value)
#   SRUN_ARGS    extra srun arguments   (default --cpu-bind=cores)
#   REPO         repository root        (default the directory sbatch was called from)
# Time limit: SLURM sends SIGUSR1 to every task 120 s before --time (--signal); the solver writes a
# checkpoint, the fields and summary.json ("interrupted") and exits with 5, and the job requeues itself
# (--requeue; set REQUEUE=0 to stop instead). Every start is --restart latest: a requeued job continues
# from the newest checkpoint in output.dir, a first one starts afresh.
#SBATCH --job-name=bplbm-run
#SBATCH --nodes=1
#SBATCH --ntasks-per-node=32
#SBATCH --cpus-per-task=1
#SBATCH --time=04:00:00
##SBATCH --partition=PARTITION
##SBATCH --account=ACCOUNT
#SBATCH --output=bplbm-run-%j.out
#SBATCH --signal=USR1@120
#SBATCH --requeue
#SBATCH --open-mode=append

set -euo pipefail

: "${INPUT:?set INPUT to the solver input file, e.g. INPUT=inputs/case.cfg sbatch $0}"
cd "${REPO:-${SLURM_SUBMIT_DIR:-.}}"

# Site modules (compiler, MPI, PETSc, HDF5) would be loaded here, e.g.: module load gcc openmpi

if [[ ! -x build/bplbm-mpi ]]; then
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release && cmake --build build -j
fi

sets=()
for kv in ${SET:-}; do sets+=(--set "$kv"); done

# shellcheck disable=SC2086  # SRUN_ARGS is a list of words
set +e
# A job requeued before its first checkpoint (a node failure) starts its own run afresh over the results
# it had written; otherwise --restart latest continues from the newest checkpoint.
again=()
if [[ "${SLURM_RESTART_COUNT:-0}" -gt 0 ]]; then again=(--overwrite); fi
srun ${SRUN_ARGS:---cpu-bind=cores} build/bplbm-mpi "$INPUT" ${sets[@]+"${sets[@]}"} --restart latest \
  ${again[@]+"${again[@]}"}
code=$?
set -e
if [[ $code -eq 5 && "${REQUEUE:-1}" == 1 ]]; then
  echo "bplbm-run: interrupted with a checkpoint (exit 5); requeueing job $SLURM_JOB_ID"
  scontrol requeue "$SLURM_JOB_ID"
fi
exit "$code"
