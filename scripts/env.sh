# Environment for running sediFoamRs cases; sourced by the scripts (and by users: `. scripts/env.sh`).
# Debian's OpenFOAM needs only WM_PROJECT_DIR (its etc/bashrc is broken: do not source it).
sedifoam_top=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export SEDIFOAM_TOP="$sedifoam_top"
export WM_PROJECT_DIR=/usr/share/openfoam
export PATH="$sedifoam_top/build/bin:$PATH"
# libsediFoamRs.so (the boundary conditions and drives), for OpenFOAM's utilities on cases that name it in `libs`
export LD_LIBRARY_PATH="$sedifoam_top/build/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
export OMP_NUM_THREADS=1
# mpirun as root needs to be told; --oversubscribe lets a case use more ranks than cores.
if [ "$(id -u)" -eq 0 ]; then
  export SEDIFOAM_MPIRUN="mpirun --allow-run-as-root --oversubscribe"
else
  export SEDIFOAM_MPIRUN="mpirun --oversubscribe"
fi
export OMPI_MCA_rmaps_base_oversubscribe=1
