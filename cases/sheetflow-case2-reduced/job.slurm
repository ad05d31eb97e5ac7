#!/bin/bash
# Slurm batch script for Case 2 reduced: 12 sqrt(3) d x 163 d x 12 d, 4,320 grains.
# Submit from the case folder: sbatch job.slurm (resubmit to continue: the run restarts from its latest write).
# The machine needs the project installed (scripts/install) at SEDIFOAM_TOP.
#SBATCH --job-name=sheetflow-case2-reduced
#SBATCH --ntasks=4
#SBATCH --time=48:00:00
#SBATCH --output=slurm-%j.out
set -euo pipefail
export SEDIFOAM_TOP=${SEDIFOAM_TOP:-$HOME/sediFoamRs}
. "$SEDIFOAM_TOP/scripts/env.sh"
export SEDIFOAM_MPIRUN="${SEDIFOAM_MPIRUN_SLURM:-srun}"
cd "$SLURM_SUBMIT_DIR"
./Allrun -np "$SLURM_NTASKS"
