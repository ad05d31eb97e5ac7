"""tools/sedifoam-convert.py on a SediFoam-style fluidised bed (its 0/Ub, 0/Ua, 0/alpha, a dynamic p in Pa, the
transportProperties of rhoa, rhob, nua, nub, da, constant/g, SediFoam's cloudProperties keywords, the blockMeshDict
in constant/polyMesh, a LAMMPS script ending with its own run): the converted case runs with sediFoamRs as it is,
2,016 grains over 1e5 DEM steps, its log under 5 MB, and the fluidised bed carries its buoyant weight."""
import re

import numpy as np
import pytest

from channel import column_mesh, write
from conftest import TOP, run

D, RHO_P, RHO_F, NU, G = 2e-4, 2650.0, 1000.0, 1e-6, 9.81
WIDTH, HEIGHT, CELLS = 8.08 * D, 75 * D, (4, 38, 4)
LAYERS = 56
N_GRAINS = 6 * 6 * LAYERS
U_IN, DT, DT_DEM, END = 3e-3, 1e-4, 2e-6, 0.2


def sedifoam_case(case):
    """The bed as a SediFoam user has it."""
    w, h = WIDTH, HEIGHT
    column_mesh(case / "constant" / "polyMesh" / "blockMeshDict", w, h, CELLS)
    write(case / "system" / "controlDict", "dictionary", "controlDict", f"""
application lammpsFoam; startFrom startTime; startTime 0; stopAt endTime; endTime {END!r}; deltaT {DT!r};
writeControl timeStep; writeInterval 500; writePrecision 10; runTimeModifiable false;
functions
{{
    inletPressure
    {{
        type surfaceFieldValue; libs ("libfieldFunctionObjects.so"); regionType patch; name inlet;
        operation areaAverage; fields (p); writeFields false; writeControl timeStep; writeInterval 20; log false;
    }}
}}
""")
    write(case / "system" / "fvSchemes", "dictionary", "fvSchemes", """
ddtSchemes { default Euler; } gradSchemes { default Gauss linear; }
divSchemes { default none; div(phia,Ua) Gauss limitedLinearV 1; div(phib,Ub) Gauss limitedLinearV 1; }
laplacianSchemes { default Gauss linear corrected; } interpolationSchemes { default linear; }
snGradSchemes { default corrected; }
""")
    write(case / "system" / "fvSolution", "dictionary", "fvSolution", """
solvers { p { solver PCG; preconditioner DIC; tolerance 1e-10; relTol 0; } "(Ua|Ub)" { solver PBiCG;
preconditioner DILU; tolerance 1e-10; relTol 0; } }
PISO { nCorrectors 2; nNonOrthogonalCorrectors 0; pRefCell 0; pRefValue 0; }
""")
    write(case / "constant" / "transportProperties", "dictionary", "transportProperties",
          f"rhoa {RHO_P!r}; rhob {RHO_F!r}; nua {NU!r}; nub {NU!r}; da {D!r}; Cvm 0.5; Cl 1.6;\n")
    write(case / "constant" / "g", "uniformDimensionedVectorField", "g",
          f"dimensions [0 1 -2 0 0 0 0]; value (0 {-G!r} 0);\n")
    write(case / "constant" / "RASProperties", "dictionary", "RASProperties", "RASModel laminar; turbulence off;\n")
    write(case / "constant" / "cloudProperties", "dictionary", "cloudProperties", f"""
interpolationSchemes {{ U cell; }}
dragModel GidaspowErgunWenYu; subCycles 1; diffusionSteps 6; diffusionBandWidth {4 * D!r};
maxPossibleAlpha 0.64; particleDrag on; particlePressureGrad on; particleBuoyancy on; particleAddedMass off;
particleLift off; particleHistoryForce off; lubricationForce off; UfSmooth off; UpSmooth on; dragSmooth on;
alphaSmooth on; smoothDirection (1 0 0 0 1 0 0 0 1);
""")
    cyclic = " ".join(f"{a}{k} {{ type cyclic; }}" for a in "xz" for k in "01")
    for name, inlet in (("Ub", f"fixedValue; value uniform (0 {U_IN!r} 0)"), ("Ua", "fixedValue; value uniform (0 0 0)")):
        write(case / "0" / name, "volVectorField", name, f"""
dimensions [0 1 -1 0 0 0 0]; internalField uniform (0 0 0);
boundaryField {{ {cyclic} inlet {{ type {inlet}; }} outlet {{ type zeroGradient; }} }}
""")
    write(case / "0" / "alpha", "volScalarField", "alpha", f"""
dimensions [0 0 0 0 0 0 0]; internalField uniform 0;
boundaryField {{ {cyclic} inlet {{ type zeroGradient; }} outlet {{ type zeroGradient; }} }}
""")
    write(case / "0" / "p", "volScalarField", "p", f"""
dimensions [1 -1 -2 0 0 0 0]; internalField uniform 0;
boundaryField {{ {cyclic} inlet {{ type zeroGradient; }} outlet {{ type fixedValue; value uniform 0; }} }}
""")
    (case / "in.lammps").write_text(f"""# a fluidised bed, SediFoam style
units           si
atom_style      sphere
atom_modify     map array
boundary        p f p
newton          off
comm_modify     vel yes
region          box block 0 {w!r} 0 {h!r} 0 {w!r} units box
create_box      1 box
lattice         custom 1e-4 a1 {w / 6e-4!r} 0 0 a2 0 2.2 0 a3 0 0 {w / 6e-4!r} basis 0.5 0.5 0.5
region          cloud block 0 {w!r} 0 {LAYERS * 2.2e-4!r} 0 {w!r} units box
create_atoms    1 region cloud
set             type 1 diameter {D!r}
set             type 1 density {RHO_P!r}
velocity        all set 0 0 0
pair_style      gran/hooke/history 20 5.7143 9.0e4 4.5e4 0.4 1
pair_coeff      * *
neighbor        {0.25 * D!r} bin
neigh_modify    delay 0
timestep        {DT_DEM!r}
fix             1 all nve/sphere
fix             2 all gravity {G!r} vector 0 -1 0
fix             3 all wall/gran hooke/history 20 5.7143 9.0e4 4.5e4 0.4 1 yplane 0.0 NULL
fix             4 all fluid/drag
thermo          1000
run             {round(END / DT_DEM)}
""")


@pytest.fixture(scope="module")
def converted(tmp_path_factory):
    top = tmp_path_factory.mktemp("sedifoam")
    sedifoam_case(top / "sedifoam")
    _, report = run(["/usr/bin/python3", str(TOP / "tools" / "sedifoam-convert.py"), "sedifoam", "converted"], top)
    case = top / "converted"
    run(["blockMesh"], case)
    _, log = run(["sediFoamRs"], case, timeout=1200)
    (case / "log.sediFoamRs").write_text(log)
    return case, report, log


def test_the_report_lists_what_changed_and_what_is_left(converted):
    case, report, _ = converted
    assert report.strip() == (case / "CONVERSION.md").read_text().strip()
    for change in ("0/Ub is 0/U", "0/Ua removed", "0/alpha removed", "constant/polyMesh/blockMeshDict moved",
                   "dragModel GidaspowErgunWenYu is sediFoamRs's Gidaspow", "diffusionScheme Euler",
                   "UfSmooth off dropped", "'run 100000' commented out", "application sediFoamRs",
                   "0/p: kinematic", "constant/g's value (0 -9.81 0) is cloudProperties' g"):
        assert change in report, change
    assert "the grains' density rhoa 2650 and diameter da 0.0002 are the LAMMPS script's" in report


def test_added_mass_sub_cycles_and_smoothing_off_are_carried_or_listed(tmp_path):
    """The converter's other branches, without a run: particleAddedMass on and subCycles 5 become the fix's
    `rhof 1000 cvm 0.5 substep yes`; alphaSmooth off (sediFoamRs always smooths) is listed as left to the user."""
    sedifoam_case(tmp_path / "sedifoam")
    cloud = tmp_path / "sedifoam" / "constant" / "cloudProperties"
    cloud.write_text(cloud.read_text().replace("particleAddedMass off", "particleAddedMass on")
                     .replace("subCycles 1", "subCycles 5").replace("alphaSmooth on", "alphaSmooth off"))
    _, report = run(["/usr/bin/python3", str(TOP / "tools" / "sedifoam-convert.py"), "sedifoam", "converted"], tmp_path)
    assert "fix 4 all fluid/drag rhof 1000 cvm 0.5 substep yes" in (tmp_path / "converted" / "in.lammps").read_text()
    left = report.split("## Left for you")[1]
    assert "alphaSmooth off dropped" in left and "(not as the SediFoam case had it)" in left, left


def test_the_converted_case_runs_with_a_short_log_and_carries_the_bed(converted):
    """The run: 2,000 CFD steps of 50 DEM steps each, the log under 5 MB (LAMMPS's output only at the write
    times); once fluidised (from 0.1 s on), the pressure drop across the bed (p at the inlet against the outlet's
    0, times rho_f) is the bed's buoyant weight per unit area, N V_p (rho_p - rho_f) g / A, within 5%."""
    case, _, log = converted
    assert log.count("\nTime = ") == round(END / DT)
    size = len(log.encode())
    print(f"log: {size / 1e6:.2f} MB for {N_GRAINS} grains and {round(END / DT_DEM)} DEM steps")
    assert size < 5e6
    assert len(re.findall(r"^Loop time of", log, flags=re.M)) <= 6
    rows = np.loadtxt(case / "postProcessing" / "inletPressure" / "0" / "surfaceFieldValue.dat")
    t, dp = rows[:, 0], rows[:, 1] * RHO_F
    weight = N_GRAINS * np.pi * D ** 3 / 6 * (RHO_P - RHO_F) * G / WIDTH ** 2
    ratio = dp[t > 0.1] / weight
    print(f"dp / buoyant weight after 0.1 s: mean {ratio.mean():.4f}, {ratio.min():.4f} .. {ratio.max():.4f}")
    assert abs(ratio.mean() - 1) < 0.05
