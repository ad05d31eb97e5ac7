"""A one-dimensional-like channel case for sediFoamRs, written from Python for the fluid verification tests:
one cell along the flow (x, cyclic), one across it (z, empty), ny cells from a no-slip wall at y = 0 to a slip or
no-slip top at y = height; no particles (no cloudProperties), laminar."""
import re
from pathlib import Path

import numpy as np

HEADER = "FoamFile {{ version 2.0; format ascii; class {cls}; object {obj}; }}\n"


def write(path, cls, obj, body):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(HEADER.format(cls=cls, obj=obj) + body)


def column_mesh(path, width, height, cells, up="y"):
    """The blockMeshDict at `path` of a column `width` x `width` across, periodic there (cyclic patches x0/x1 and
    the other lateral pair), `height` tall along `up` (y or z), with patches `inlet` at the bottom and `outlet` at
    the top; `cells` per axis (x, y, z)."""
    w, h = width, height
    if up == "y":
        corners = [(0, 0, 0), (w, 0, 0), (w, h, 0), (0, h, 0), (0, 0, w), (w, 0, w), (w, h, w), (0, h, w)]
        lateral, inlet, outlet = {"x": ("(0 4 7 3)", "(1 2 6 5)"), "z": ("(0 3 2 1)", "(4 5 6 7)")}, "(0 1 5 4)", "(3 7 6 2)"
    else:
        corners = [(0, 0, 0), (w, 0, 0), (w, w, 0), (0, w, 0), (0, 0, h), (w, 0, h), (w, w, h), (0, w, h)]
        lateral, inlet, outlet = {"x": ("(0 4 7 3)", "(1 2 6 5)"), "y": ("(0 1 5 4)", "(3 7 6 2)")}, "(0 3 2 1)", "(4 5 6 7)"
    vertices = " ".join(f"({x} {y} {z})" for x, y, z in corners)
    patches = "\n".join(f"    {a}{k} {{ type cyclic; neighbourPatch {a}{1 - k}; faces ({lateral[a][k]}); }}"
                        for a in lateral for k in (0, 1))
    write(path, "dictionary", "blockMeshDict", f"""
vertices ({vertices});
blocks (hex (0 1 2 3 4 5 6 7) ({cells[0]} {cells[1]} {cells[2]}) simpleGrading (1 1 1));
boundary
(
{patches}
    inlet {{ type patch; faces ({inlet}); }}
    outlet {{ type patch; faces ({outlet}); }}
);
""")


def write_numerics(case: Path, tolerance=1e-13, n_correctors=2, reference_cell=True):
    """system/fvSchemes and system/fvSolution of the verification cases: second order in space and time, tight
    tolerances; a pressure reference cell for domains without a fixed-pressure boundary."""
    write(case / "system" / "fvSchemes", "dictionary", "fvSchemes", """
ddtSchemes { default backward; } gradSchemes { default Gauss linear; }
divSchemes { default none; div(epsfPhi,U) Gauss linear; div((nuEff*dev2(T(grad(U))))) Gauss linear; }
laplacianSchemes { default Gauss linear corrected; } interpolationSchemes { default linear; }
snGradSchemes { default corrected; }
""")
    reference = "pRefCell 0; pRefValue 0;" if reference_cell else ""
    write(case / "system" / "fvSolution", "dictionary", "fvSolution", f"""
solvers
{{
    p {{ solver PCG; preconditioner DIC; tolerance {tolerance}; relTol 0; }}
    pFinal {{ $p; }}
    U {{ solver PBiCGStab; preconditioner DILU; tolerance {tolerance}; relTol 0; }}
}}
PISO {{ nCorrectors {n_correctors}; nNonOrthogonalCorrectors 0; {reference} }}
""")


def channel_case(case: Path, ny, height, dt, end, write_interval, drive, U, top="slip", nu=1e-6,
                 n_ranks=1, probe_y=None):
    """`drive`: the text of constant/driveProperties; `U`: the initial x-velocity of each cell (array of ny)."""
    dx = height / ny
    write(case / "system" / "blockMeshDict", "dictionary", "blockMeshDict", f"""
vertices ((0 0 0) ({dx} 0 0) ({dx} {height} 0) (0 {height} 0) (0 0 {dx}) ({dx} 0 {dx}) ({dx} {height} {dx}) (0 {height} {dx}));
blocks (hex (0 1 2 3 4 5 6 7) (1 {ny} 1) simpleGrading (1 1 1));
boundary
(
    left {{ type cyclic; neighbourPatch right; faces ((0 4 7 3)); }}
    right {{ type cyclic; neighbourPatch left; faces ((1 2 6 5)); }}
    bottom {{ type wall; faces ((0 1 5 4)); }}
    top {{ type {"patch" if top == "slip" else "wall"}; faces ((3 7 6 2)); }}
    frontAndBack {{ type empty; faces ((0 3 2 1) (4 5 6 7)); }}
);
""")
    probes = ""
    if probe_y is not None:
        probes = f"""
functions
{{
    freeStream
    {{
        type probes; libs ("libsampling.so"); writeControl timeStep; writeInterval 1;
        fields (U); probeLocations (({dx / 2} {probe_y} {dx / 2}));
    }}
}}
"""
    write(case / "system" / "controlDict", "dictionary", "controlDict", f"""
application sediFoamRs; startFrom startTime; startTime 0; stopAt endTime; endTime {end!r}; deltaT {dt!r};
writeControl timeStep; writeInterval {write_interval}; writeFormat ascii; writePrecision 14;
timeFormat general; timePrecision 8; runTimeModifiable false;
{probes}
""")
    write_numerics(case)
    if n_ranks > 1:
        write(case / "system" / "decomposeParDict", "dictionary", "decomposeParDict",
              f"numberOfSubdomains {n_ranks}; method simple; simpleCoeffs {{ n (1 {n_ranks} 1); delta 0.001; }}\n")
    write(case / "constant" / "transportProperties", "dictionary", "transportProperties",
          f"transportModel Newtonian; nu {nu!r}; rhob 1000;\n")
    write(case / "constant" / "turbulenceProperties", "dictionary", "turbulenceProperties",
          "simulationType laminar;\n")
    write(case / "constant" / "driveProperties", "dictionary", "driveProperties", drive)
    values = "\n".join(f"({u!r} 0 0)" for u in U)
    top_u = "slip" if top == "slip" else "noSlip"
    write(case / "0" / "U", "volVectorField", "U", f"""
dimensions [0 1 -1 0 0 0 0];
internalField nonuniform List<vector> {len(U)}
(
{values}
);
boundaryField {{ left {{ type cyclic; }} right {{ type cyclic; }} bottom {{ type noSlip; }}
                top {{ type {top_u}; }} frontAndBack {{ type empty; }} }}
""")
    write(case / "0" / "p", "volScalarField", "p", """
dimensions [0 2 -2 0 0 0 0];
internalField uniform 0;
boundaryField { left { type cyclic; } right { type cyclic; } bottom { type zeroGradient; }
                top { type zeroGradient; } frontAndBack { type empty; } }
""")
    return (np.arange(ny) + 0.5) * height / ny


def read_ux(case: Path, time: str):
    """The x-velocity of each cell at a time folder."""
    text = (case / time / "U").read_text()
    body = text.split("internalField")[1].split(";")[0]
    if "nonuniform" not in body:
        raise AssertionError(f"{case / time / 'U'} holds a uniform field")
    return np.array([float(v.split()[0]) for v in re.findall(r"\(([^()]+)\)", body)])


def read_probe_ux(case: Path):
    """Time and x-velocity at the probe, from postProcessing/freeStream/0/U."""
    rows = []
    for line in (case / "postProcessing" / "freeStream" / "0" / "U").read_text().splitlines():
        if line.startswith("#") or not line.strip():
            continue
        t, rest = line.split(None, 1)
        rows.append((float(t), float(rest.strip().strip("()").split()[0])))
    return np.array(rows)
