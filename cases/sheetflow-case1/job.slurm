#!/bin/bash
# Slurm batch script for Case 1 (medium sand), full: 80 sqrt(3) d x 278 d x 80 d, 256,000 grains.
# Submit from the case folder: sbatch job.slurm (resubmit to continue: the run restarts from its latest write).
# The machine needs the project installed (scripts/install) at SEDIFOAM_TOP.
#SBATCH --job-name=sheetflow-case1
#SBATCH --ntasks=64
#SBATCH --time=48:00:00
#SBATCH --output=slurm-%j.out
set -euo pipefail
export SEDIFOAM_TOP=${SEDIFOAM_TOP:-$HOME/sediFoamRs}
. "$SEDIFOAM_TOP/scripts/env.sh"
export SEDIFOAM_MPIRUN="${SEDIFOAM_MPIRUN_SLURM:-srun}"
cd "$SLURM_SUBMIT_DIR"
./Allrun -np "$SLURM_NTASKS"
