#!/bin/bash
# Strong-scaling study of bplbm-mpi under PBS Pro / Torque (runs tools/strong-scaling with mpirun).
#
#   qsub jobscripts/pbs-strong-scaling.sh                     # from the repository root
#   qsub -v INPUT=inputs/other.cfg,RANKS=1,2,4 jobscripts/pbs-strong-scaling.sh
#     (qsub -v splits at commas: quote RANKS, e.g. -v "RANKS='1,2,4'", or edit the default below)
#
# Placeholders (edit here or override on the qsub command line):
#   select=NODES:ncpus=TASKS:mpiprocs=TASKS   NODES nodes with TASKS ranks each (PBS Pro syntax;
#                                             Torque: -l nodes=NODES:ppn=TASKS)
#   walltime     TIME: wall-clock limit for ALL runs of the series together
#   -q           QUEUE and -A account: site specific; remove one '#' to enable
# Environment (all optional):
#   INPUT        solver input             (default inputs/bench-periodic.cfg)
#   RANKS        rank counts              (default 1,2,4,8,16,32)
#   OUT          output directory         (default scaling-pbs-$PBS_JOBID)
#   SET          "key=value key=value"    extra solver settings (each becomes --set key=value)
#   MPIRUN_ARGS  extra mpirun arguments   (default "auto", see tools/strong-scaling; add
#                "--hostfile $PBS_NODEFILE" if your MPI was built without PBS/TM support)
#   REPO         repository root          (default the directory qsub was called from)
#   PYTHON       interpreter with numpy + matplotlib (default: the script's /usr/bin/python3)
#PBS -N bplbm-scaling
#PBS -l select=1:ncpus=32:mpiprocs=32
#PBS -l walltime=01:00:00
##PBS -q QUEUE
##PBS -A ACCOUNT
#PBS -j oe

set -euo pipefail

cd "${REPO:-${PBS_O_WORKDIR:-.}}"
[[ -x tools/strong-scaling ]] || { echo "not the bplbm-mpi repository: $(pwd)" >&2; exit 2; }

# Site modules (compiler, MPI, PETSc, HDF5) would be loaded here, e.g.: module load gcc openmpi

if [[ ! -x build/bplbm-mpi ]]; then
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release && cmake --build build -j
fi

sets=()
for kv in ${SET:-}; do sets+=(--set "$kv"); done

exec ${PYTHON:-} tools/strong-scaling "${INPUT:-inputs/bench-periodic.cfg}" \
  --build build \
  --ranks "${RANKS:-1,2,4,8,16,32}" \
  --out "${OUT:-scaling-pbs-${PBS_JOBID:-local}}" \
  --mpirun mpirun \
  --mpirun-args "${MPIRUN_ARGS:-auto}" \
  ${sets[@]+"${sets[@]}"}
