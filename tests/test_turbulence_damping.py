"""The fvOption particleTurbulenceDamping (foam-plugin/sediFoamRs/fvOptions), the grains' damping of a k-omega
model's turbulence: in a periodic box of fixed grains (a prescribed bed, eps_s = 0.4 everywhere) with the fluid at
rest, Wilcox's kOmega has no production, so

    dk/dt = -betaStar omega k - r k,   domega/dt = -beta omega^2 - C3omega r omega,   r = 2 (1 - t_mf) Kd / eps_f,

t_mf = exp(-B St), St = 6 betaStar omega rho_s eps_s / (rho_f Kd). Against the same box undamped (the same omega
when C3omega = 0): k's ratio is exp(-integral of r dt) (implicit Euler's product), omega's the closed form of its
Riccati equation, and B = 0 (t_mf = 1) changes nothing. Kd is the solver's, per unit volume (eps_f U gets -Kd (U -
Ud)); k is per unit mass of fluid, hence the 1 / eps_f."""
import math
import re

import numpy as np
import pytest

from channel import write
from conftest import run

RHO_F, RHO_S, NU = 1000.0, 2650.0, 1e-6
EPS_S, D = 0.4, 2e-3
K0, OMEGA0 = 1e-4, 10.0
DT, STEPS = 1e-4, 500
BETA, BETA_STAR = 0.072, 0.09   # OpenFOAM's kOmega (Wilcox 1998)


def box_case(case, damping):
    """The periodic box, 2 x 2 x 2 cells of 5 mm, with `damping` the particleTurbulenceDampingCoeffs' entries
    (None: no fvOptions)."""
    w = 0.01
    corners = [(0, 0, 0), (w, 0, 0), (w, w, 0), (0, w, 0), (0, 0, w), (w, 0, w), (w, w, w), (0, w, w)]
    faces = {"x": ("(0 4 7 3)", "(1 2 6 5)"), "y": ("(0 1 5 4)", "(3 7 6 2)"), "z": ("(0 3 2 1)", "(4 5 6 7)")}
    patches = "\n".join(f"    {a}{k} {{ type cyclic; neighbourPatch {a}{1 - k}; faces ({faces[a][k]}); }}"
                        for a in faces for k in (0, 1))
    write(case / "system" / "blockMeshDict", "dictionary", "blockMeshDict", f"""
vertices ({" ".join(f"({x} {y} {z})" for x, y, z in corners)});
blocks (hex (0 1 2 3 4 5 6 7) (2 2 2) simpleGrading (1 1 1));
boundary
(
{patches}
);
""")
    write(case / "system" / "controlDict", "dictionary", "controlDict", f"""
application sediFoamRs; startFrom startTime; startTime 0; stopAt endTime; endTime {DT * STEPS:g}; deltaT {DT:g};
writeControl timeStep; writeInterval {STEPS}; writePrecision 16; runTimeModifiable false;
libs ("libsediFoamRs.so");
""")
    write(case / "system" / "fvSchemes", "dictionary", "fvSchemes", """
ddtSchemes { default Euler; } gradSchemes { default Gauss linear; }
divSchemes { default none; div(epsfPhi,U) Gauss linear; div(phi,k) Gauss upwind; div(phi,omega) Gauss upwind;
             div((nuEff*dev2(T(grad(U))))) Gauss linear; }
laplacianSchemes { default Gauss linear corrected; } interpolationSchemes { default linear; }
snGradSchemes { default corrected; }
""")
    write(case / "system" / "fvSolution", "dictionary", "fvSolution", """
solvers
{
    p { solver PCG; preconditioner DIC; tolerance 1e-14; relTol 0; }
    pFinal { $p; }
    "(U|k|omega)" { solver PBiCGStab; preconditioner DILU; tolerance 1e-16; relTol 0; }
}
PISO { nCorrectors 2; nNonOrthogonalCorrectors 0; pRefCell 0; pRefValue 0; }
""")
    write(case / "constant" / "transportProperties", "dictionary", "transportProperties",
          f"transportModel Newtonian; nu {NU}; rhob {RHO_F};\n")
    write(case / "constant" / "turbulenceProperties", "dictionary", "turbulenceProperties",
          "simulationType RAS; RAS { RASModel kOmega; turbulence on; printCoeffs on; }\n")
    write(case / "constant" / "cloudProperties", "dictionary", "cloudProperties",
          f"dragModel SyamlalOBrien; prescribedSolidFraction {EPS_S}; prescribedDiameter {D};\n")
    cyclic = "boundaryField { \".*\" { type cyclic; } }\n"
    for name, cls, dims, value in [("U", "volVectorField", "[0 1 -1 0 0 0 0]", "(0 0 0)"),
                                   ("p", "volScalarField", "[0 2 -2 0 0 0 0]", "0"),
                                   ("k", "volScalarField", "[0 2 -2 0 0 0 0]", f"{K0}"),
                                   ("omega", "volScalarField", "[0 0 -1 0 0 0 0]", f"{OMEGA0}"),
                                   ("nut", "volScalarField", "[0 2 -1 0 0 0 0]", f"{K0 / OMEGA0}")]:
        write(case / "0" / name, cls, name, f"dimensions {dims};\ninternalField uniform {value};\n" + cyclic)
    if damping is not None:
        entries = " ".join(f"{k} {v};" for k, v in {"fields": "(k omega)", **damping}.items())
        write(case / "system" / "fvOptions", "dictionary", "fvOptions", f"""
particleDamping
{{
    type particleTurbulenceDamping;
    particleTurbulenceDampingCoeffs {{ {entries} }}
}}
""")


def value(case, field):
    """A field's value at the end (uniform over the box: the mean of its cells, which must agree)."""
    body = (case / f"{DT * STEPS:g}" / field).read_text().split("internalField")[1].split(";")[0]
    if "nonuniform" in body:
        v = np.array(body.split("(", 1)[1].rsplit(")", 1)[0].split(), dtype=float)
        assert np.ptp(v) <= 1e-12 * abs(v).max(), (field, v)
        return float(v.mean())
    return float(body.split()[-1])


@pytest.fixture(scope="module")
def boxes(tmp_path_factory):
    root = tmp_path_factory.mktemp("damping")
    variants = {"undamped": None,
                "no_share": {"particleDensity": RHO_S, "B": 0},
                "full": {"particleDensity": RHO_S, "B": 1e6, "C3omega": 0},
                "full_c3": {"particleDensity": RHO_S, "B": 1e6, "C3omega": 0.35},
                "default_b": {"particleDensity": RHO_S, "C3omega": 0}}
    cases = {}
    for name, damping in variants.items():
        case = root / name
        box_case(case, damping)
        run(["blockMesh"], case)
        _, log = run(["sediFoamRs"], case)
        if damping is not None:
            assert "Selecting finite volume options type particleTurbulenceDamping" in log
        cases[name] = case
    return cases


def test_without_the_grains_share_nothing_changes(boxes):
    """B = 0: t_mf = 1, the grains follow the eddies and take nothing from them."""
    for field in ("k", "omega"):
        assert value(boxes["no_share"], field) == value(boxes["undamped"], field)


def test_k_decays_at_twice_the_drag_rate_when_the_grains_do_not_follow(boxes):
    """B large, C3omega = 0: omega as undamped, and each implicit Euler step divides k by 1 + dt (betaStar omega +
    r) instead of 1 + dt betaStar omega (omega of the step's end, solved before k): k's ratio is the product of
    (1 + a) / (1 + a + r dt), a = dt betaStar omega, r = 2 Kd / eps_f, about exp(-r t)."""
    kd = value(boxes["full"], "Kd")
    assert 1 < kd < 100, kd  # SyamlalOBrien at zero slip, eps_s 0.4, d 2 mm
    assert value(boxes["full"], "omega") == pytest.approx(value(boxes["undamped"], "omega"), rel=1e-12)
    ratio = value(boxes["full"], "k") / value(boxes["undamped"], "k")
    a = DT * BETA_STAR * OMEGA0 / (1 + BETA * OMEGA0 * DT * np.arange(1, STEPS + 1))
    r = 2 * kd / (1 - EPS_S)
    assert ratio == pytest.approx(float(np.prod((1 + a) / (1 + a + r * DT))), rel=1e-6)
    assert ratio == pytest.approx(math.exp(-r * DT * STEPS), rel=5e-3)


def test_omega_takes_c3omega_of_the_rate(boxes):
    """C3omega = 0.35: domega/dt = -beta omega^2 - a omega, a = 0.35 r, r = 2 Kd / eps_f: omega = a w0 e^-at / (a + beta w0 (1 -
    e^-at)), against the undamped w0 / (1 + beta w0 t)."""
    kd, t = value(boxes["full_c3"], "Kd"), DT * STEPS
    a = 0.35 * 2 * kd / (1 - EPS_S)
    damped = a * OMEGA0 * math.exp(-a * t) / (a + BETA * OMEGA0 * (1 - math.exp(-a * t)))
    undamped = OMEGA0 / (1 + BETA * OMEGA0 * t)
    assert value(boxes["undamped"], "omega") == pytest.approx(undamped, rel=1e-3)
    assert value(boxes["full_c3"], "omega") / value(boxes["undamped"], "omega") == pytest.approx(
        damped / undamped, rel=1e-3)


def test_the_grains_share_follows_their_stokes_number(boxes):
    """The default B = 0.25: r = 2 (1 - exp(-B St)) Kd / eps_f with St = 6 betaStar omega(t) rho_s eps_s / (rho_f Kd),
    omega(t) the undamped one (C3omega = 0): k's ratio exp(-integral of r dt)."""
    kd, t = value(boxes["default_b"], "Kd"), np.linspace(0, DT * STEPS, 2001)
    omega = OMEGA0 / (1 + BETA * OMEGA0 * t)
    st = 6 * BETA_STAR * omega * RHO_S * EPS_S / (RHO_F * kd)
    r = 2 * (1 - np.exp(-0.25 * st)) * kd / (1 - EPS_S)
    expected = math.exp(-float(np.sum((r[1:] + r[:-1]) / 2 * np.diff(t))))
    assert expected < 0.99  # the test sees the damping
    assert value(boxes["default_b"], "k") / value(boxes["undamped"], "k") == pytest.approx(expected, rel=2e-3)


@pytest.mark.parametrize("entries, message", [
    ({"particleDensity": RHO_S, "fields": "(omega k)"}, "entry 'fields': omega has dimensions"),
    ({}, "entry 'particleDensity': is missing; expected the grains' density in kg/m^3"),
    ({"particleDensity": "sand"}, "entry 'particleDensity': has no number; expected the grains' density"),
    ({"particleDensity": RHO_S, "C3omega": -1}, "entry 'C3omega': -1 is negative; expected the share"),
])
def test_bad_coefficients_are_named(tmp_path, entries, message):
    box_case(tmp_path, entries)
    run(["blockMesh"], tmp_path)
    code, log = run(["sediFoamRs"], tmp_path, check=False)
    assert code != 0 and message in log, log[-2000:]
    assert re.search(r"system/fvOptions\S*: entry", log), log[-2000:]
