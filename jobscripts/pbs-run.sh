#!/bin/bash
# One production run of bplbm-mpi under PBS Pro / Torque: mpirun with every slot of the job.
#
#   qsub -v INPUT=inputs/case.cfg jobscripts/pbs-run.sh
#   qsub -v INPUT=inputs/case.cfg,SET="output.dir=out/case1 run.steps=100000" jobscripts/pbs-run.sh
#
# Placeholders (edit here or override on the qsub command line):
#   select=NODES:ncpus=TASKS:mpiprocs=TASKS   NODES nodes with TASKS ranks each (PBS Pro syntax;
#                                             Torque: -l nodes=NODES:ppn=TASKS)
#   walltime TIME; -q QUEUE and -A account: site specific; remove one '#' to enable
# Environment:
#   INPUT        solver input (required)
#   SET          "key=value key=value"  settings overriding the input (each becomes --set key=value)
#   NP           number of ranks        (default: lines in $PBS_NODEFILE)
#   MPIRUN_ARGS  extra mpirun arguments (default none; e.g. "--bind-to core" for Open MPI,
#                "--hostfile $PBS_NODEFILE" if your MPI was built without PBS/TM support)
#   REPO         repository root        (default the directory qsub was called from)
#   WALL_LIMIT   seconds after which the solver stops with a checkpoint (--wall-limit; default: the job's
#                walltime less 300 s when qstat reports it). It writes a checkpoint, the fields and
#                summary.json ("interrupted") and exits with 5; the job then reruns itself (qrerun; set
#                REQUEUE=0 to stop instead). A SIGTERM from PBS is passed on as SIGUSR1, which mpirun
#                forwards to the ranks (a SIGTERM to mpirun would kill them after 1 s). Every start is
#                --restart latest: a rerun continues from the newest checkpoint in output.dir.
#PBS -N bplbm-run
#PBS -l select=1:ncpus=32:mpiprocs=32
#PBS -l walltime=04:00:00
##PBS -q QUEUE
##PBS -A ACCOUNT
#PBS -j oe

set -euo pipefail

: "${INPUT:?set INPUT to the solver input file, e.g. qsub -v INPUT=inputs/case.cfg $0}"
cd "${REPO:-${PBS_O_WORKDIR:-.}}"

# Site modules (compiler, MPI, PETSc, HDF5) would be loaded here, e.g.: module load gcc openmpi

if [[ ! -x build/bplbm-mpi ]]; then
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release && cmake --build build -j
fi

if [[ -z "${NP:-}" ]]; then
  if [[ -n "${PBS_NODEFILE:-}" && -r "${PBS_NODEFILE}" ]]; then
    NP=$(grep -c . "$PBS_NODEFILE")
  else
    NP=$(nproc)
  fi
fi

sets=()
for kv in ${SET:-}; do sets+=(--set "$kv"); done

if [[ -z "${WALL_LIMIT:-}" && -n "${PBS_JOBID:-}" ]]; then
  walltime=$(qstat -f "$PBS_JOBID" 2>/dev/null | awk -F'= ' '/Resource_List.walltime/ {print $2}')
  if [[ "$walltime" =~ ^([0-9]+):([0-9]+):([0-9]+)$ ]]; then
    WALL_LIMIT=$((10#${BASH_REMATCH[1]} * 3600 + 10#${BASH_REMATCH[2]} * 60 + 10#${BASH_REMATCH[3]} - 300))
  fi
fi
limit=()
if [[ -n "${WALL_LIMIT:-}" && "${WALL_LIMIT}" -gt 0 ]]; then limit=(--wall-limit "$WALL_LIMIT"); fi

# shellcheck disable=SC2086  # MPIRUN_ARGS is a list of words
mpirun -n "$NP" ${MPIRUN_ARGS:-} build/bplbm-mpi "$INPUT" ${sets[@]+"${sets[@]}"} ${limit[@]+"${limit[@]}"} \
  --restart latest &
pid=$!
trap 'kill -USR1 "$pid" 2>/dev/null' TERM USR1
set +e
wait "$pid"
code=$?
while kill -0 "$pid" 2>/dev/null; do wait "$pid"; code=$?; done  # a trapped signal ends the first wait
set -e
if [[ $code -eq 5 && "${REQUEUE:-1}" == 1 && -n "${PBS_JOBID:-}" ]]; then
  echo "bplbm-run: interrupted with a checkpoint (exit 5); rerunning job $PBS_JOBID"
  qrerun "$PBS_JOBID"
fi
exit "$code"
