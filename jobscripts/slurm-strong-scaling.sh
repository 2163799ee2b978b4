#!/bin/bash
# Strong-scaling study of bplbm-mpi under SLURM (runs tools/strong-scaling with srun).
#
#   sbatch jobscripts/slurm-strong-scaling.sh                 # from the repository root
#   INPUT=inputs/other.cfg RANKS=1,2,4,8 sbatch jobscripts/slurm-strong-scaling.sh
#
# Placeholders (edit here or override on the sbatch command line, e.g. sbatch --nodes=2):
#   --nodes      NODES: enough nodes for the largest rank count
#   --ntasks     TASKS: at least the largest entry of RANKS
#   --time       TIME:  wall-clock limit for ALL runs of the series together
#   --partition  PARTITION and --account: site specific; remove one '#' to enable
# Environment (all optional):
#   INPUT        solver input            (default inputs/bench-periodic.cfg)
#   RANKS        rank counts             (default 1,2,4,8,16,32)
#   OUT          output directory        (default scaling-slurm-$SLURM_JOB_ID)
#   SET          "key=value key=value"   extra solver settings (each becomes --set key=value)
#   MPIRUN_ARGS  extra srun arguments    (default --cpu-bind=cores)
#   REPO         repository root         (default the directory sbatch was called from)
#   PYTHON       interpreter with numpy + matplotlib (default: the script's /usr/bin/python3)
#SBATCH --job-name=bplbm-scaling
#SBATCH --nodes=1
#SBATCH --ntasks=32
#SBATCH --cpus-per-task=1
#SBATCH --time=01:00:00
##SBATCH --partition=PARTITION
##SBATCH --account=ACCOUNT
#SBATCH --output=bplbm-scaling-%j.out

set -euo pipefail

cd "${REPO:-${SLURM_SUBMIT_DIR:-.}}"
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
  --out "${OUT:-scaling-slurm-${SLURM_JOB_ID:-local}}" \
  --mpirun srun \
  --mpirun-args "${MPIRUN_ARGS:---cpu-bind=cores}" \
  ${sets[@]+"${sets[@]}"}
