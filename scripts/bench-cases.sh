# The benchmarks' cases, sourced by scripts/bench-coupling, bench-scaling, bench-parts and bench-model.
# slab_case DIR W NP STEPS: the lateral slab of the paper's Case 1: 80 sqrt(3) d x 278 d x 16 W d (d = 0.27 mm),
# 80 x 180 x 8 W cells graded toward the bed, 51,200 W grains in 20 hexagonal layers (tools/hexbed.py, the lowest 3
# frozen), kEqn LES under the wave, CFD step 1e-4 s, M = 50; STEPS CFD steps, written every 2; OpenFOAM decomposed
# (NP 1 1), LAMMPS processors NP 1 1.
# case_at_start NAME DIR NP BED [ALLRUN_OPTIONS]: a shipped case ready to run from t = 0.
# Needs $top (the checkout) and scripts/env.sh sourced.
header() { printf 'FoamFile { version 2.0; format ascii; class %s; object %s; }\n' "$1" "$2"; }

slab_case() {   # slab_case DIR W NP STEPS
    local c=$1 w=$2 np=$3 steps=$4
    local nz=$((8 * w))
    mkdir -p "$c/system" "$c/constant" "$c/0"
    local lz; lz=$(/usr/bin/python3 -c "print(16 * $w * 0.27)")
    { header dictionary blockMeshDict; cat <<EOF
scale 0.001;
vertices ((0 0 0) (37.41229744 0 0) (37.41229744 75 0) (0 75 0) (0 0 $lz) (37.41229744 0 $lz) (37.41229744 75 $lz) (0 75 $lz));
blocks (hex (0 1 2 3 4 5 6 7) (80 180 $nz) simpleGrading (1 ((0.1 0.3 1) (0.9 0.7 8)) 1));
boundary
(
    left   { type cyclic; neighbourPatch right; faces ((0 4 7 3)); }
    right  { type cyclic; neighbourPatch left;  faces ((1 2 6 5)); }
    front  { type cyclic; neighbourPatch back;  faces ((0 3 2 1)); }
    back   { type cyclic; neighbourPatch front; faces ((4 5 6 7)); }
    bottom { type wall;  faces ((0 1 5 4)); }
    top    { type patch; faces ((3 7 6 2)); }
);
EOF
    } > "$c/system/blockMeshDict"
    { header dictionary controlDict; cat <<EOF
application sediFoamRs; startFrom startTime; startTime 0; stopAt endTime; endTime $(/usr/bin/python3 -c "print(round($steps * 1e-4, 10))");
deltaT 1e-4; writeControl timeStep; writeInterval 2; writeFormat binary; purgeWrite 1; runTimeModifiable false;
EOF
    } > "$c/system/controlDict"
    { header dictionary fvSchemes; cat <<'EOF'
ddtSchemes { default backward; } gradSchemes { default Gauss linear; }
divSchemes { default none; div(epsfPhi,U) Gauss linear; div(phi,k) Gauss limitedLinear 1;
             div((nuEff*dev2(T(grad(U))))) Gauss linear; }
laplacianSchemes { default Gauss linear corrected; } interpolationSchemes { default linear; }
snGradSchemes { default corrected; }
EOF
    } > "$c/system/fvSchemes"
    { header dictionary fvSolution; cat <<'EOF'
solvers
{
    p { solver PCG; preconditioner DIC; tolerance 1e-6; relTol 0.05; }
    pFinal { $p; relTol 0; }
    "(U|k)" { solver smoothSolver; smoother symGaussSeidel; tolerance 1e-6; relTol 0; }
}
PISO { nCorrectors 2; nNonOrthogonalCorrectors 0; pRefCell 0; pRefValue 0; }
EOF
    } > "$c/system/fvSolution"
    { header dictionary decomposeParDict; echo "numberOfSubdomains $np; method simple; simpleCoeffs { n ($np 1 1); delta 0.001; }"; } > "$c/system/decomposeParDict"
    { header dictionary transportProperties; echo "transportModel Newtonian; nu 1e-06; rhob 1000;"; } > "$c/constant/transportProperties"
    { header dictionary turbulenceProperties; cat <<'EOF'
simulationType LES;
LES { LESModel kEqn; turbulence on; printCoeffs on; delta cubeRootVol; cubeRootVolCoeffs { deltaCoeff 1; } }
EOF
    } > "$c/constant/turbulenceProperties"
    { header dictionary driveProperties; echo "drive wave; waveCoeffs { u1 1.06; u2 0.22; period 5; direction (1 0 0); }"; } > "$c/constant/driveProperties"
    { header dictionary cloudProperties; echo 'lammpsInput "in.lammps"; dragModel SyamlalOBrien; trajectoryWriteInterval 0;'; } > "$c/constant/cloudProperties"
    bc() { printf 'boundaryField { left { type cyclic; } right { type cyclic; } front { type cyclic; } back { type cyclic; } bottom { type %s; } top { type %s; } }\n' "$1" "$2"; }
    { header volVectorField U; echo "dimensions [0 1 -1 0 0 0 0]; internalField uniform (-0.22 0 0);"; bc noSlip slip; } > "$c/0/U"
    { header volScalarField p; echo "dimensions [0 2 -2 0 0 0 0]; internalField uniform 0;"; bc "fixedFluxPressure; value uniform 0" "fixedFluxPressure; value uniform 0"; } > "$c/0/p"
    { header volScalarField k; echo "dimensions [0 2 -2 0 0 0 0]; internalField uniform 1e-5;"; bc "fixedValue; value uniform 0" zeroGradient; } > "$c/0/k"
    { header volScalarField nut; echo "dimensions [0 2 -1 0 0 0 0]; internalField uniform 0;"; bc zeroGradient "calculated; value uniform 0"; } > "$c/0/nut"
    "$top/tools/hexbed.py" --d 2.7e-4 --rows 160 --per-row $((16 * w)) --layers 20 --fixed 3 --height 0.075 --out "$c/bed.data" > /dev/null
    sed "s/@NP@/$np/" > "$c/in.lammps" <<'EOF'
# Case 1's grains (Table 1): Kn = 20 N/m, Kt = 2/7 Kn, restitution 0.01 (gamma_n = 6.32e4 1/s), friction 0.4
units           si
atom_style      sphere
atom_modify     map array
boundary        p f p
newton          off
comm_modify     vel yes
processors      @NP@ 1 1
read_data       bed.data
pair_style      gran/hooke/history 20 5.7143 6.32e4 3.16e4 0.4 1
pair_coeff      * *
neighbor        5.4e-5 bin
neigh_modify    delay 0
timestep        2e-6
group           mobile type 1
group           bottom type 2
fix             integrate mobile nve/sphere
fix             weight mobile gravity 9.81 vector 0 -1 0
fix             fixed bottom freeze
fix             floor all wall/gran hooke/history 20 5.7143 6.32e4 3.16e4 0.4 1 yplane 0.0 NULL
fix             fluid mobile fluid/drag
thermo          1000
EOF
}


# case_at_start NAME DIR NP BED [ALLRUN_OPTIONS]: cases/NAME copied to DIR and made ready to run from t = 0 by its
# own Allrun on NP ranks with endTime 0 (the mesh, the bed: BED's bed.data if BED is not empty, else its Allrun.pre
# with ALLRUN_OPTIONS, e.g. -layered; decomposed on NP > 1; the full case's perturbed start), after the case's
# Allclean (what a run in the checkout's case folder left); what that run wrote besides t = 0 removed.
case_at_start() {
    local name=$1 c=$2 np=$3 bed=$4
    shift 4
    cp -r "$top/cases/$name" "$c"
    "$c/Allclean" > /dev/null  # what a run in the checkout's own case folder left there
    [ -z "$bed" ] || cp "$bed" "$c/bed.data"
    foamDictionary -entry endTime -set 0 "$c/system/controlDict" > /dev/null
    # (Allrun's last line greps the progress report, which a run of no steps does not print)
    (cd "$c" && ./Allrun -np "$np" "$@" > log.Allrun 2>&1) || grep -q '^End' "$c/log.sediFoamRs" \
        || { tail -20 "$c/log.Allrun"; exit 1; }
    rm -rf "$c"/0.* "$c"/processor*/0.* "$c/postProcessing" "$c/lammpsRestart" "$c/log.sediFoamRs"
}
