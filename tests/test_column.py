"""A fixed porous column: uniform eps_s = 0.4 of fixed grains (cloudProperties' prescribed bed, no LAMMPS), an
inlet of superficial velocity U_in at the bottom, a fixed pressure at the top, no gravity. In steady plug flow,
-dp/dy = eps_s C U_in / eps_f^2, C the drag law's coefficient per unit particle volume at the interstitial slip
U_in / eps_f, taken here from the independent reference script of the closures."""
import math
import re

import numpy as np
import pytest

from channel import write, write_numerics
from conftest import cell_values, drag_reference, mpirun, run

RHO, NU = 1000.0, 1e-6
EPS_S, D, U_IN, HEIGHT, NY = 0.4, 1e-3, 0.01, 0.1, 50


def reference_law(name):
    return drag_reference().LAWS[name]


def column_case(case, drag):
    dx = HEIGHT / NY
    write(case / "system" / "blockMeshDict", "dictionary", "blockMeshDict", f"""
vertices ((0 0 0) ({dx} 0 0) ({dx} {HEIGHT} 0) (0 {HEIGHT} 0) (0 0 {dx}) ({dx} 0 {dx}) ({dx} {HEIGHT} {dx}) (0 {HEIGHT} {dx}));
blocks (hex (0 1 2 3 4 5 6 7) (1 {NY} 1) simpleGrading (1 1 1));
boundary
(
    left {{ type cyclic; neighbourPatch right; faces ((0 4 7 3)); }}
    right {{ type cyclic; neighbourPatch left; faces ((1 2 6 5)); }}
    inlet {{ type patch; faces ((0 1 5 4)); }}
    outlet {{ type patch; faces ((3 7 6 2)); }}
    frontAndBack {{ type empty; faces ((0 3 2 1) (4 5 6 7)); }}
);
""")
    write(case / "system" / "controlDict", "dictionary", "controlDict", """
application sediFoamRs; startFrom startTime; startTime 0; stopAt endTime; endTime 0.5; deltaT 1e-3;
writeControl timeStep; writeInterval 500; writePrecision 14; runTimeModifiable false;
libs ("libsediFoamRs.so");  // superficialVelocityInlet, for OpenFOAM's utilities
""")
    write_numerics(case, tolerance=1e-14, n_correctors=3, reference_cell=False)
    write(case / "constant" / "transportProperties", "dictionary", "transportProperties",
          f"transportModel Newtonian; nu {NU}; rhob {RHO};\n")
    write(case / "constant" / "turbulenceProperties", "dictionary", "turbulenceProperties", "simulationType laminar;\n")
    write(case / "constant" / "cloudProperties", "dictionary", "cloudProperties",
          f"dragModel {drag}; prescribedSolidFraction {EPS_S}; prescribedDiameter {D};\n")
    write(case / "0" / "U", "volVectorField", "U", f"""
dimensions [0 1 -1 0 0 0 0];
internalField uniform (0 {U_IN / (1 - EPS_S)} 0);
boundaryField
{{
    left {{ type cyclic; }} right {{ type cyclic; }} frontAndBack {{ type empty; }}
    inlet {{ type superficialVelocityInlet; superficialVelocity constant (0 {U_IN} 0); value uniform (0 0 0); }}
    outlet {{ type zeroGradient; }}
}}
""")
    write(case / "0" / "p", "volScalarField", "p", """
dimensions [0 2 -2 0 0 0 0];
internalField uniform 0;
boundaryField
{
    left { type cyclic; } right { type cyclic; } frontAndBack { type empty; }
    inlet { type fixedFluxPressure; } outlet { type fixedValue; value uniform 0; }
}
""")


@pytest.mark.parametrize("drag", ["SyamlalOBrien", "DiFelice", "Gidaspow"])
def test_pressure_drop_of_a_fixed_porous_column(tmp_path, drag):
    case = tmp_path / drag
    column_case(case, drag)
    run(["blockMesh"], case)
    _, log = run(["sediFoamRs"], case)
    assert "a prescribed bed of fixed particles, no LAMMPS" in log
    # The mixture's continuity, div(eps_f phi + eps_s phiS), holds to 1e-8 at every step (eps_f = 0.6 here).
    errors = [float(x) for x in re.findall(r"continuity errors \(eps_f U \+ eps_s Us\) : sum local = ([^,]+),", log)]
    assert len(errors) == 500 * 3 and max(errors) < 1e-8
    eps_f = 1 - EPS_S
    slip = U_IN / eps_f
    k = reference_law(drag)(D, eps_f, slip) / slip  # one particle's K = |f| / |U_r| (kg/s)
    c = k / (math.pi * D ** 3 / 6)
    expected = EPS_S * c * U_IN / eps_f ** 2
    # Plug flow beyond the first cells: next to the inlet the cell velocity (reconstructed from the pressure
    # gradient) departs from the face flux, as in OpenFOAM's other solvers; the plug flow holds from cell 10 on.
    p = cell_values(case / "0.5" / "p")[10:] * RHO
    y = ((np.arange(NY) + 0.5) * HEIGHT / NY)[10:]
    u = cell_values(case / "0.5" / "U", 3)[10:, 1]
    assert np.allclose(u, slip, rtol=1e-5), f"plug flow at the interstitial velocity U_in / eps_f: {u[:3]}"
    slope = -np.polyfit(y, p, 1)[0]
    print(f"{drag}: -dp/dy = {slope:.7g} Pa/m, expected {expected:.7g} Pa/m, relative {slope / expected - 1:.2e}")
    assert abs(slope / expected - 1) < 1e-3


def test_column_on_two_ranks_through_openfoams_utilities(tmp_path):
    """The column split in two along y, through decomposePar, the solver on 2 ranks, reconstructPar and foamToVTK,
    gives the serial run's pressure to 1e-9 relative. Its inlet (superficialVelocityInlet) is in libsediFoamRs.so,
    which its controlDict names, so the utilities construct the condition itself (without the library, Debian's
    v1912 utilities fall back to a generic patch field, which keeps the entries but cannot evaluate them)."""
    serial, split = tmp_path / "serial", tmp_path / "split"
    for case in (serial, split):
        column_case(case, "SyamlalOBrien")
        run(["blockMesh"], case)
    write(split / "system" / "decomposeParDict", "dictionary", "decomposeParDict",
          "numberOfSubdomains 2; method simple; coeffs { n (1 2 1); }\n")
    run(["sediFoamRs"], serial)
    run(["decomposePar"], split)
    run([*mpirun(2), "sediFoamRs", "-parallel"], split)
    run(["reconstructPar", "-latestTime"], split)
    run(["foamToVTK", "-latestTime"], split)
    assert any((split / "VTK").iterdir())
    a, b = cell_values(serial / "0.5" / "p"), cell_values(split / "0.5" / "p")
    assert np.abs(b - a).max() <= 1e-9 * np.abs(a).max(), np.abs(b - a).max() / np.abs(a).max()
