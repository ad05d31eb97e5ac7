#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Write a case folder of the paper's oscillatory sheet flow (Table 1 of Sun & Xiao's sheet-flow CFD-DEM paper;
numbers in ../shared/design.md): Case 1 (medium sand, d = 0.27 mm) or Case 2 (coarse sand, d = 0.46 mm), full or
reduced in width. The folders cases/sheetflow-case{1,2}[-reduced] are this script's output (tests/test_cases.py
checks that they still are): edit this script, not them, and rerun

    tools/sheetflow-case.py --all cases

What a case holds: the mesh of cases/meshes (blockMesh), the locally averaged equations with kEqn LES, backward
time and central space differences, PISO, the wave drive u(t) = u1 sin(wt) - u2 cos(2wt) (u1 1.06, u2 0.22 m/s,
T 5 s) started from U = -u2, Syamlal-O'Brien drag with b = 4 d; LAMMPS's grains with gran/hooke/history
(K_n 20 N/m, K_t 2/7 K_n, restitution 0.01, friction 0.4, DEM step 2e-6 s), three fixed hexagonal layers and
a mobile bed poured onto them (Allrun.pre), and a Slurm batch script.
"""
import argparse
import math
import os
import re
import shutil
import stat
import sys

TOP = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(TOP, "bridge", "src", "closures", "reference"))
import drag_reference  # noqa: E402  (water: the cases' RHO_F and NU)

RHO_S, RHO_F, NU, G = 2650.0, 1000.0, 1e-6, 9.81
KN, FRICTION, RESTITUTION = 20.0, 0.4, 0.01
# The paper's steps (Table 1): CFD 1e-4 s, DEM 2e-6 s, in the full cases (the reduced ones' are below). The
# explicit coupling bounds the CFD step by the packed bed's counterflow (counterflow_step_bound): measured on the
# reduced Case 1's poured bed (2026-12-20, issue 15), with the grains' pressure force of the step's start (as
# SediFoam, particlePressureGradTheta 0) 1.2e-4 s ran 300 CFD steps steadily, 1.5e-4 s diverged after about 150
# and 2e-4 s (as 2.5e-4 s) after 20 to 50, in the mode the bound describes: the bed's grains moving together one
# way and its pore fluid the other (eps_f u_f + eps_s u_s = 0 to three digits, uniform across), their velocity's
# sign turning every second step (a period of 4 steps); with the pressure of the step's end (theta 1) it diverged
# at 2.5e-4 s after 40 steps, the sign turning every step; with theta 0.8 (0.6 and 0.75 alike) 2.5e-4 s ran 1,200
# steps from t/T = 0.26 on steadily. Those are the 1-D model's modes and ordering.
DT_CFD, DT_DEM = 1e-4, 2e-6
# the reduced Case 1's: its CFD step, the share of the step's end in its grains' pressure force, and its DEM step:
# 2.5e-6 s is 1/58 of a contact of two mobile grains (the paper's criterion: at least 50 steps), and half the CFD
# step is still a whole number of DEM steps (50), as scripts/check-steps needs; 2e-6 s would make it 62.5. The
# beds are poured at DT_DEM whatever the wave's DEM step.
REDUCED_DT_CFD, REDUCED_THETA, REDUCED_DT_DEM = 2.5e-4, 0.8, 2.5e-6
# the reduced Case 2's, with the same theta: its grains' drag relaxation time is 3 times Case 1's and so is the
# model's bound (8.1e-4 to 1.1e-3 s); 5e-4 s ran from the poured bed through the first crest with q_sf within 3%
# of the paper's steps (2026-12-21); 5e-6 s is 1/65 of its grains' contact, and half the CFD step 50 DEM steps.
REDUCED2_DT_CFD, REDUCED2_DT_DEM = 5e-4, 5e-6
U1, U2, PERIOD = 1.06, 0.22, 5.0
LIFT_COEFFICIENT = 1.6  # Saffman, the paper's C_l
# The bed's pour: a lower friction than the wave's gives the paper's interior Voronoi fraction (0.62; the pour at
# 0.1 gave a PDF peak of 0.6225 and a CN peak of 5 in the reduced Case 1, at 0.4 a peak of 0.59); the case's
# friction (FRICTION) holds from the wave's start on.
POUR_FRICTION = 0.1
# The coupling's averaging (the paper is silent on it; its b = 4 d is its post-processing kernel's), in grain
# diameters, in every direction: per sand the widest b at which the transport has converged in b and a bed held
# still counts under 15% of the crest's q_sf (the measurements are in the case READMEs' "The coupling's
# averaging", below, and docs/validation/sheetflow-case{1,2}-reduced/bandwidth.json).
BANDWIDTH_MEDIUM_SAND, BANDWIDTH_COARSE_SAND = 2.0, 1.0
# The bed's solid fraction for its height estimate and the fluid-only check's porous bed: the paper's Voronoi peak.
BED_SOLID_FRACTION = 0.62
# RANS start (reduced cases): k0 (m^2/s^2), a turbulence intensity of 1% of u1, and omega0 = sqrt(k0) / (Cmu^1/4 L0)
# with a mixing length L0 of 5 mm: nut0 = k0 / omega0 = 29 nu, enough to start the turbulence's production.
K0, MIXING_LENGTH0, CMU = (0.01 * U1) ** 2, 5e-3, 0.09
# LES start (full cases): the initial velocity's perturbation (tools/perturb-velocity.py), its amplitude as a
# fraction of u2 and its height scale delta above the bed top (m), so that the LES trips instead of staying laminar.
LES_PERTURBATION, LES_PERTURBATION_DELTA = 0.3, 2e-3
# ... on the boundary layer of a precursor at phase 0: the case's fluid-only RANS column (kOmegaSST over the bed held
# still) after this many periods at this CFD step (s), scripts/check-boundary-layer's (its crest shear moves by 0.4%
# from the second period to the third, and 5e-4 s keeps tau_b within 0.17% of 1e-4 s's).
LES_PRECURSOR_PERIODS, LES_PRECURSOR_DT = 2, 5e-4

# name: diameter (m), rows along x (2 per sqrt(3) d), grains per row (L_z / d), layers, mesh, default end time (s),
# the coupling's bandwidth (d)
CASES = {
    "sheetflow-case1": dict(d=0.27e-3, rows=160, per_row=80, layers=20, mesh="case1", end=2 * PERIOD, closure="LES",
                            bandwidth=BANDWIDTH_MEDIUM_SAND,
                            title="Case 1 (medium sand), full: 80 sqrt(3) d x 278 d x 80 d, 256,000 grains"),
    "sheetflow-case2": dict(d=0.46e-3, rows=120, per_row=60, layers=15, mesh="case2", end=2 * PERIOD, closure="LES",
                            bandwidth=BANDWIDTH_COARSE_SAND,
                            title="Case 2 (coarse sand), full: 60 sqrt(3) d x 163 d x 60 d, 108,000 grains"),
    "sheetflow-case1-reduced": dict(d=0.27e-3, rows=24, per_row=12, layers=20, mesh="case1-reduced",
                                    end=PERIOD / 4, closure="RAS", dt=REDUCED_DT_CFD, theta=REDUCED_THETA,
                                    dt_dem=REDUCED_DT_DEM, bandwidth=BANDWIDTH_MEDIUM_SAND,
                                    title="Case 1 reduced: 12 sqrt(3) d x 278 d x 12 d, 5,760 grains"),
    "sheetflow-case2-reduced": dict(d=0.46e-3, rows=24, per_row=12, layers=15, mesh="case2-reduced",
                                    end=PERIOD / 4, closure="RAS", dt=REDUCED2_DT_CFD, theta=REDUCED_THETA,
                                    dt_dem=REDUCED2_DT_DEM, bandwidth=BANDWIDTH_COARSE_SAND,
                                    title="Case 2 reduced: 12 sqrt(3) d x 163 d x 12 d, 4,320 grains"),
}
for _case in CASES.values():
    _case.setdefault("dt", DT_CFD)
    _case.setdefault("dt_dem", DT_DEM)
    _case.setdefault("theta", 0.0)
FIXED_LAYERS = 3
HEIGHT = 0.075




def write_steps(c):
    """CFD steps per write: T / 100."""
    return round(PERIOD / 100 / c["dt"])


def contact_time(d):
    """Duration (s) of a contact between two mobile grains of diameter d: the damped linear spring K_n, restitution
    RESTITUTION, LAMMPS's effective mass m/2."""
    m = RHO_S * math.pi / 6 * d**3
    zeta = -math.log(RESTITUTION) / math.sqrt(math.pi**2 + math.log(RESTITUTION) ** 2)
    return math.pi / (math.sqrt(2 * KN / m) * math.sqrt(1 - zeta**2))


def drag_relaxation_time(d, eps_f, slip):
    """The drag relaxation time m / K (s) of a grain of diameter d in a bed of fluid fraction eps_f at the slip
    `slip` (m/s), K = |f| / slip of the cases' drag law, Syamlal-O'Brien, from the independent reference script of
    the drag laws (bridge/src/closures/reference/drag_reference.py)."""
    return RHO_S * drag_reference.vol(d) * slip / drag_reference.syamlal_obrien(d, eps_f, slip)


def counterflow_growth(x, theta, eps_f):
    """The largest amplification per CFD step of a packed bed's counterflow mode, in a 1-D model of its two phases.

    When the bed's grains move together at u (and their pore fluid back, eps_f u_f = -eps_s u by the mixture's
    continuity), the pore pressure pushes on them: its gradient balances the fluid's drag and the fluid's
    acceleration, so per unit grain mass, with a = eps_s / eps_f and r = rho_f / rho_s, its force is
    -(a (1 + a) u_k-1 x + r a (u_k-1 - u_k-2)) / dt at time k (the PISO of step k answers the grains of k-1). The
    grains of step n see the drag of U^n, x (U^n - u^n) / dt with x = dt / tau_d (tau_d = m / K, their drag
    relaxation time), and the pressure force (1 - theta) P^n + theta P^n+1 (particlePressureGradTheta):
    u^n+1 = c0 u^n + c1 u^n-1 + c2 u^n-2; this returns the largest root's modulus (stable below 1)."""
    import numpy as np
    a = (1 - eps_f) / eps_f
    c = RHO_F / RHO_S * a
    c0 = 1 - x + theta * (-x * a * (1 + a) - c)
    c1 = -x * a + theta * c + (1 - theta) * (-x * a * (1 + a) - c)
    c2 = (1 - theta) * c
    return max(abs(np.roots([1, -c0, -c1, -c2])))


def counterflow_step_bound(d, eps_f, slip, theta):
    """The largest CFD step (s) at which the explicit coupling keeps a packed bed's counterflow mode stable in the
    1-D model of counterflow_growth, for grains of diameter d at the slip `slip` (m/s)."""
    tau_d = drag_relaxation_time(d, eps_f, slip)
    x = next(i / 1000 for i in range(1, 3000) if counterflow_growth(i / 1000, theta, eps_f) > 1 + 1e-9)
    return x * tau_d


HEX_LINE = re.compile(r"hex \(0 1 2 3 4 5 6 7\) \((\d+) (\d+) (\d+)\)")


def mesh_cells(c):
    """The case mesh's cells (x, y, z) from its blockMeshDict's one block."""
    with open(os.path.join(TOP, "cases", "meshes", c["mesh"], "blockMeshDict")) as f:
        return tuple(int(n) for n in HEX_LINE.search(f.read()).groups())


# What each reduced case's CFD step (at its particlePressureGradTheta) did in a coupled run, measured.
STEP_CHECKS = {
    "sheetflow-case1-reduced": (
        "at 2.5e-4 s it ran 1,200 steps from t/T = 0.26 on steadily (with 12 x 6 cells across and the DEM step of "
        "2e-6 s; the DEM step is now 2.5e-6 s, since with 2e-6 s half the CFD step would be 62.5 DEM steps)."),
    "sheetflow-case2-reduced": (
        "at 5e-4 s (with DEM 5e-6 s, undamped) it ran from the poured bed through the first crest steadily, and from "
        "t = 0.25 s on its q_sf stayed within 3% of the same run at the paper's steps (CFD 1e-4 s, DEM 2e-6 s, "
        "theta 0): the peak 181.4 against 180.3 mm^2/s at t = 1.0 and 1.05 s, the mean over the quarter period "
        "109.8 against 109.1; before, in the start from rest (q_sf below 30 mm^2/s), they were up to 18 mm^2/s "
        "apart (8.1 against -10.0 at t = 0.05 s)."),
}
# The reduced cases' step checks over a whole period after the spin-up (scripts/check-steps), where they have run.
WHOLE_PERIOD_CHECKS = {
    "sheetflow-case1-reduced": (
        "Over a whole period after the spin-up, at half this step (scripts/check-steps from the seven-period run's "
        "write at t = 30 s, at b = 4 d; docs/validation/sheetflow-case1-reduced/4d/step-check.md), the mean q_sf was 10.69 against "
        "10.57 mm^2/s (allowed 0.68) and its peak 195.4 against 194.5 (allowed 9.7): passed."),
    "sheetflow-case2-reduced": (
        "Over a whole period after the spin-up, at half this step (scripts/check-steps from the six-period run's "
        "write at t = 10 s, at b = 4 d; docs/validation/sheetflow-case2-reduced/4d/step-check.md), the mean q_sf was 11.00 against "
        "10.81 mm^2/s (allowed 1.23) and its peak 270.3 against 273.0 (allowed 13.7): passed; at the case's b = 1 d "
        "(from its six-period run's write at t = 10 s; docs/validation/sheetflow-case2-reduced/step-check.md) 15.43 "
        "against 15.22 mm^2/s (allowed 1.32) and 193.5 against 190.8 (allowed 9.5): passed."),
}


def steps_text(name, c):
    """The case README's account of its steps and their checks."""
    tc, dt, dt_dem = contact_time(c["d"]), c["dt"], c["dt_dem"]
    cell = box(c)[0] / mesh_cells(c)[0]  # streamwise
    # The poured beds' interior: eps_s 0.612 (the reduced Case 1's averaged profile); slips of a still bed's pores
    # (1e-5 m/s) to 0.1 mm/s.
    tau = [drag_relaxation_time(c["d"], 0.388, slip) for slip in (1e-5, 1e-4)]
    bound = {theta: [counterflow_step_bound(c["d"], 0.388, slip, theta) for slip in (1e-5, 1e-4)]
             for theta in (0.0, c["theta"])}
    text = (f"CFD {dt:g} s (Courant {1.35 * dt / cell:.2g} at 1.35 m/s, u1 and the boundary layer's "
            f"overshoot, on the {cell / c['d']:.3g} d cells along the flow), DEM {dt_dem:g} s ({tc / dt_dem:.0f} steps per contact of two mobile "
            f"grains, {tc:.2e} s; the paper's criterion is 50; {round(dt / dt_dem)} per CFD step). The explicit "
            "coupling bounds the CFD step by the packed bed's counterflow (the grains moving together one way, the "
            "pore fluid the other, and the pore pressure that this takes pushing back on the grains a step late): "
            f"in a 1-D model of the bed's two phases (tools/sheetflow-case.py, counterflow_growth; the grains' drag "
            f"relaxation time tau_d {tau[0]:.2e} to {tau[1]:.2e} s at eps_f 0.388 and slips of 0 to 0.1 mm/s), "
            f"below {bound[0.0][0]:.2e} to {bound[0.0][1]:.2e} s with the pressure force of the step's start, as "
            "SediFoam (particlePressureGradTheta 0). Measured on the reduced Case 1's poured bed (12 x 6 cells across, "
            "DEM 2e-6 s), that scheme ran "
            "300 steps steadily at 1.2e-4 s (the model is pessimistic there) and diverged after about 150 at "
            "1.5e-4 s and after 20 to 50 at 2e-4 and 2.5e-4 s, in the model's mode (the bed's velocity turning "
            "sign every second step); with the pressure of the step's end (theta 1) it diverged at 2.5e-4 s after "
            "40 steps, turning sign every step, as the model has it.")
    if c["theta"] > 0:
        text += (f" The case takes particlePressureGradTheta {c['theta']:g} (the grains' pressure force of "
                 f"(1 - theta) grad(p) of the step's start and theta grad(p) of its end; the fluid's -eps_f grad(p) "
                 f"is the end's), whose bound in the model is {bound[c['theta']][0]:.2e} to "
                 f"{bound[c['theta']][1]:.2e} s: {STEP_CHECKS[name]} ")
        text += WHOLE_PERIOD_CHECKS.get(name, "Its effect on the transport over whole periods against half this "
                                        "step is `scripts/check-steps`'s to measure (issue 15).")
        text += f" Half of it is {round(dt / 2 / dt_dem)} DEM steps, the whole number that the check needs."
    else:
        text += (" The reduced Case 2 (DEM 5e-6 s) ran 300 steps at 5e-4 s steadily and diverged after about 35 at "
                 "7.5e-4 s, but at 2.5e-4 s it diverged under the wave's crest, at t/T = 0.19 (step 3,767), in the "
                 "same mode. So the case keeps the paper's step.")
    return text


def damping(d):
    """gamma_n (1/s) of restitution e between two mobile grains, LAMMPS's effective mass m/2."""
    m = RHO_S * math.pi / 6 * d**3
    zeta = -math.log(RESTITUTION) / math.sqrt(math.pi**2 + math.log(RESTITUTION) ** 2)
    return 2 * zeta * math.sqrt(2 * KN / m)


def header(cls, obj, location=None):
    loc = f'\n    location    "{location}";' if location else ""
    return ("/*--------------------------------*- C++ -*----------------------------------*\\\n"
            "  sediFoamRs: written by tools/sheetflow-case.py; edit that, not this file\n"
            "\\*---------------------------------------------------------------------------*/\n"
            f"FoamFile\n{{\n    version     2.0;\n    format      ascii;\n    class       {cls};{loc}\n"
            f"    object      {obj};\n}}\n\n")


def write(path, text, executable=False):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        f.write(text)
    if executable:
        os.chmod(path, os.stat(path).st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)


# The boundary conditions of every field: cyclic sides, {bottom} and {top} to fill in.
BOUNDARY_FIELD = ("boundaryField\n{{\n    left   {{ type cyclic; }}\n    right  {{ type cyclic; }}\n"
                  "    front  {{ type cyclic; }}\n    back   {{ type cyclic; }}\n    bottom {{ {bottom} }}\n"
                  "    top    {{ {top} }}\n}}\n")
LES_PROPERTIES = """\
simulationType  LES;
LES
{
    LESModel        kEqn;           // the paper's one-equation eddy-viscosity SGS model
    turbulence      on;
    printCoeffs     on;
    delta           cubeRootVol;
    cubeRootVolCoeffs { deltaCoeff 1; }
}
"""


def ras_properties(model):
    """constant/turbulenceProperties' body for the RAS model `model`."""
    return f"""\
simulationType  RAS;
RAS
{{
    RASModel        {model};      // a reduced box cannot hold LES eddies: RANS, see the case's README.md
    turbulence      on;
    printCoeffs     on;
}}
"""


# The RAS models that the fluid-only check can take (--ras-model): Debian's OpenFOAM (v1912)'s and sediFoamRs'
# kOmega2006 (Wilcox 2006, in libsediFoamRs.so), by the fields each solves besides nut: the grains' damping
# (system/fvOptions) acts on k and omega, so only the k-omega ones keep it.
RAS_MODEL_FIELDS = {
    "kOmegaSST": ("k", "omega"), "kOmega": ("k", "omega"), "kOmega2006": ("k", "omega"),
    "kEpsilon": ("k", "epsilon"), "realizableKE": ("k", "epsilon"), "RNGkEpsilon": ("k", "epsilon"),
    "SpalartAllmaras": ("nuTilda",),
}
RAS_MODEL = "kOmegaSST"  # the reduced cases' own
LAMINAR_PROPERTIES = """\
simulationType  laminar;            // the check's laminar reference: a Stokes layer
"""


def turbulence_fields(closure, ras_model=RAS_MODEL, wall_ks=None):
    """The turbulence fields of a closure (LES: k, nut; RAS: nut and those of `ras_model`, RAS_MODEL_FIELDS;
    laminar: none): cyclic sides, a smooth wall at the bottom (under the bed; with `wall_ks`, a rough wall of
    that Nikuradse height K_s in m, nutkRoughWallFunction), free slip at the top."""
    bc = BOUNDARY_FIELD
    files = {}
    if closure == "laminar":
        return files
    if closure == "LES":
        files["0/k"] = header("volScalarField", "k", "0") + """\
dimensions      [0 2 -2 0 0 0 0];
internalField   uniform 1e-5;
""" + bc.format(bottom="type fixedValue; value uniform 0;", top="type zeroGradient;")
        files["0/nut"] = header("volScalarField", "nut", "0") + """\
dimensions      [0 2 -1 0 0 0 0];
internalField   uniform 0;
""" + bc.format(bottom="type zeroGradient;", top="type calculated; value uniform 0;")
        return files
    fields = RAS_MODEL_FIELDS[ras_model]
    omega0 = math.sqrt(K0) / (CMU**0.25 * MIXING_LENGTH0)
    epsilon0 = CMU**0.75 * K0**1.5 / MIXING_LENGTH0
    if "k" in fields:
        files["0/k"] = header("volScalarField", "k", "0") + f"""\
dimensions      [0 2 -2 0 0 0 0];
internalField   uniform {K0:.6g};     // (1% of u1)^2: a turbulence to grow from
""" + bc.format(bottom=f"type kqRWallFunction; value uniform {K0:.6g};", top="type zeroGradient;")
    if "omega" in fields:
        files["0/omega"] = header("volScalarField", "omega", "0") + f"""\
dimensions      [0 0 -1 0 0 0 0];
internalField   uniform {omega0:.6g};     // sqrt(k) / (Cmu^1/4 L), L = {MIXING_LENGTH0 * 1e3:g} mm
""" + bc.format(bottom=f"type omegaWallFunction; value uniform {omega0:.6g};", top="type zeroGradient;")
    if "epsilon" in fields:
        files["0/epsilon"] = header("volScalarField", "epsilon", "0") + f"""\
dimensions      [0 2 -3 0 0 0 0];
internalField   uniform {epsilon0:.6g};     // Cmu^3/4 k^3/2 / L, L = {MIXING_LENGTH0 * 1e3:g} mm
""" + bc.format(bottom=f"type epsilonWallFunction; value uniform {epsilon0:.6g};", top="type zeroGradient;")
    if "nuTilda" in fields:
        files["0/nuTilda"] = header("volScalarField", "nuTilda", "0") + f"""\
dimensions      [0 2 -1 0 0 0 0];
internalField   uniform {NU:g};     // the fluid's viscosity: a turbulence to grow from
""" + bc.format(bottom="type fixedValue; value uniform 0;", top="type zeroGradient;")
    if wall_ks is not None:
        nut_wall = f"type nutkRoughWallFunction; Ks uniform {wall_ks:g}; Cs uniform 0.5; value uniform 0;"
    elif "k" in fields:
        nut_wall = "type nutkWallFunction; value uniform 0;"
    else:
        nut_wall = "type nutUSpaldingWallFunction; value uniform 0;"
    files["0/nut"] = header("volScalarField", "nut", "0") + """\
dimensions      [0 2 -1 0 0 0 0];
internalField   uniform 0;
""" + bc.format(bottom=nut_wall, top="type calculated; value uniform 0;")
    return files


# The reduced Case 1's fluid-only check (scripts/check-boundary-layer, 3 periods, the last one's figures), with the
# grains' damping of k and omega and without it: for its README.
BL_CHECK_CASE1 = ("a crest of 14.4 Pa, at the top of the 7-15 Pa of wave-friction formulas, an overshoot 33 mm "
                  "above the bed against a 20-26 mm layer, a lead of 23 degrees; without the damping 18.3 Pa, "
                  "41 mm, 22 degrees")


# The lateral mesh's check, per case whose mesh is coarser across than one cell per hexagonal column.
LATERAL_CHECKS = {
    "sheetflow-case1-reduced": (
        "- **The mesh across**: 4 x 2 cells (3 sqrt(3) d x 6 d each), its 180 cells in y the full case's. The RANS "
        "flow is horizontally homogeneous, so the cells across carry only the grains' own heterogeneity (which the "
        "averaging's b smooths in part). Checked coupled, at b = 4 d, from the poured bed over the first crest against 12 x 6 "
        "cells (one per hexagonal column; with the paper's steps, CFD 1e-4 s and DEM 2e-6 s, before the run went to "
        "2.5e-4 s at t = 2.15 s): q_sf within 1% throughout (128.2 against 127.6 mm^2/s at t = 1.05 s, 112.0 "
        "against 111.6 at 1.25 s, 55.5 against 55.4 at 1.5 s), the fluid's part of the step five times cheaper "
        "(0.011 s against 0.052-0.062 s a CFD step, 200 steps from the poured bed, two rounds alone).\n"),
    "sheetflow-case2-reduced": (
        "- **The mesh across**: 4 x 2 cells (3 sqrt(3) d x 6 d each), its 180 cells in y the full case's, as the "
        "reduced Case 1 (its RANS flow is horizontally homogeneous). Checked coupled from the poured bed over the "
        "first quarter period against 12 x 6 cells (both undamped, at the paper's steps, CFD 1e-4 s and DEM 2e-6 s): "
        "q_sf within 3.3% from t = 0.2 s on (peak 180.3 against 185.1 mm^2/s at t = 1.05 and 1.0 s, mean over "
        "the quarter period 109.1 against 109.6; the grains' own flux's peak 133.5 against 137.9), 22.7 against "
        "5.6 CFD steps a second (2 ranks alone, 2026-12-21).\n"),
}


def turbulence_damping():
    """system/fvOptions of the RANS cases: the grains' damping of k and omega (particleTurbulenceDamping, the
    solver's README: SedFoam-2.0's drag sink), without which k-omega's turbulence passes unhindered into the bed."""
    return header("dictionary", "fvOptions", "system") + f"""\
// The grains take k at the rate 2 (1 - t_mf) Kd and omega at C3omega of it (the case's README.md)
particleDamping
{{
    type            particleTurbulenceDamping;
    particleTurbulenceDampingCoeffs
    {{
        fields          (k omega);
        particleDensity {RHO_S:g};     // kg/m^3
        C3omega         0.35;     // SedFoam-2.0's (the default)
        B               0.25;     // t_mf = exp(-B St), SedFoam-2.0's (the default)
    }}
}}
"""


def box(c):
    """The domain's streamwise and lateral lengths (m): rows of sqrt(3) d / 2, grains of d per row."""
    return c["rows"] * math.sqrt(3) / 2 * c["d"], c["per_row"] * c["d"]


def les_start_commands(name, indent="", precursor=True, start=0.0):
    """The commands that give an LES case its start (shell, from the case folder, its cell centres in 0/C, ascii):
    the precursor, the case's fluid-only RANS column run LES_PRECURSOR_PERIODS periods (and `start`, s) into
    precursor/, and its profile at that phase under 0/U (without `precursor`: 0/U's uniform start), seeded by
    tools/perturb-velocity.py with LES_PERTURBATION u2 peaking LES_PERTURBATION_DELTA above the bed top."""
    c = CASES[name]
    lx, lz = box(c)
    column, end = f"precursor/{name}-fluid-RAS", f"{LES_PRECURSOR_PERIODS * PERIOD + start:g}"
    lines = [f'[ -d {column}/{end} ] || {{',
             f'  "$SEDIFOAM_TOP/tools/sheetflow-case.py" precursor --case {name} --fluid-check RAS '
             f'--end {end} --dt {LES_PRECURSOR_DT:g} > /dev/null',
             f'  {column}/Allrun',
             '}'] if precursor else []
    lines += [f'"$SEDIFOAM_TOP/tools/perturb-velocity.py" . --bed-top {bed_top(c):.6g} --amplitude '
              f'{LES_PERTURBATION * U2:.6g} --delta {LES_PERTURBATION_DELTA:g} \\',
              f'  --length {lx:.9g} {lz:.9g}{f" --base {column} {end}" if precursor else ""} > log.perturb']
    return "".join(indent + line + "\n" for line in lines)


def bed_top(c):
    """The bed's height (m) estimated from its grains: their volume over the bed area at BED_SOLID_FRACTION."""
    lx, lz = box(c)
    grains = c["rows"] * c["per_row"] * c["layers"]
    return grains * math.pi / 6 * c["d"] ** 3 / (lx * lz * BED_SOLID_FRACTION)


def case_files(name, transported=RAS_MODEL_FIELDS[RAS_MODEL]):
    """The files of case `name`; `transported`: the turbulence fields its schemes and solvers name (the cases'
    k-omega; a fluid-only check under another closure names its own)."""
    c = CASES[name]
    d = c["d"]
    per_layer = c["rows"] * c["per_row"]
    grains = per_layer * c["layers"]
    fixed = per_layer * FIXED_LAYERS
    gn = damping(d)
    kt = 2.0 / 7.0 * KN
    lx, lz = box(c)
    g_buoyant = G * (1 - RHO_F / RHO_S)
    bc = BOUNDARY_FIELD
    files = {}
    mesh_dict = os.path.join(TOP, "cases", "meshes", c["mesh"], "blockMeshDict")
    with open(mesh_dict) as f:
        files["system/blockMeshDict"] = f.read()
    files["system/controlDict"] = header("dictionary", "controlDict", "system") + f"""\
application     sediFoamRs;
startFrom       latestTime;
startTime       0;
stopAt          endTime;
endTime         {c['end']:g};          // t/T = {c['end'] / PERIOD:g}
deltaT          {c['dt']:g};
writeControl    timeStep;
writeInterval   {write_steps(c)};           // T/100: the fields, a snapshot and a LAMMPS restart
purgeWrite      0;
writeFormat     binary;        // full precision: a restart continues the run to round-off
writeCompression off;
timeFormat      general;
timePrecision   8;
runTimeModifiable false;
"""
    files["system/fvSchemes"] = header("dictionary", "fvSchemes", "system") + """\
ddtSchemes      { default backward; }
gradSchemes     { default Gauss linear; }
divSchemes
{
    default         none;
    div(epsfPhi,U)  Gauss linear;
""" + "".join(f"    {f'div(phi,{field})':<15} Gauss limitedLinear 1;\n" for field in transported) + """\
    div((nuEff*dev2(T(grad(U))))) Gauss linear;
}
laplacianSchemes { default Gauss linear corrected; }
interpolationSchemes { default linear; }
snGradSchemes   { default corrected; }
wallDist        { method meshWave; }
"""
    # The pressure solvers, measured on the reduced Case 1's poured bed (2026-12-20): alternating rounds of 150 CFD
    # steps at 1.2e-4 s on 2 ranks, each from the same bed, the timing file's cfd column per step. PCG with relTol
    # 0.05 then 0 (285 iterations a step): 101.3 and 93.5 ms; GAMG relTol 0.05 then PCG: 77.6 and 82.3 ms. GAMG to
    # relTol 0.2 was faster still (69 and 75 ms) but the fluid-only RAS check of the reduced Case 2 at 5e-4 s
    # (tests/test_boundary_layer.py) diverged with it at t = 1.04 s; GAMG for the last corrector too: 30 cycles,
    # 111 and 95 ms.
    files["system/fvSolution"] = header("dictionary", "fvSolution", "system") + """\
solvers
{
    // The first corrector by GAMG (a few cycles to relTol 0.05), the last to the absolute tolerance by PCG
    // (about 150 iterations, where GAMG took 30 cycles at 5 iterations' cost each): against PCG for both, the
    // reduced Case 1's fluid part of the step is 15% shorter (measured: tools/sheetflow-case.py).
    p       { solver GAMG; smoother DICGaussSeidel; tolerance 1e-7; relTol 0.05; }
    pFinal  { solver PCG; preconditioner DIC; tolerance 1e-7; relTol 0; }
""" + f'    "(U|{"|".join(transported)})" {{ solver smoothSolver; smoother symGaussSeidel; tolerance 1e-7; relTol 0; }}\n' + """\
}
PISO
{
    nCorrectors     2;
    nNonOrthogonalCorrectors 0;
    pRefCell        0;
    pRefValue       0;
}
"""
    files["system/decomposeParDict"] = header("dictionary", "decomposeParDict", "system") + """\
numberOfSubdomains 2;       // Allrun -np N sets both
method          simple;     // slabs along x; LAMMPS splits along x too (processors * 1 1 in in.lammps)
simpleCoeffs    { n (2 1 1); delta 0.001; }
"""
    files["constant/transportProperties"] = header("dictionary", "transportProperties", "constant") + f"""\
transportModel  Newtonian;
nu              {NU:g};      // m^2/s
rhob            {RHO_F:g};      // kg/m^3
"""
    files["constant/turbulenceProperties"] = header("dictionary", "turbulenceProperties", "constant") + (
        ras_properties(RAS_MODEL) if c["closure"] == "RAS" else LES_PROPERTIES)
    if c["closure"] == "RAS":
        files["system/fvOptions"] = turbulence_damping()
    files["constant/driveProperties"] = header("dictionary", "driveProperties", "constant") + f"""\
drive           wave;
waveCoeffs
{{
    u1          {U1:g};       // m/s
    u2          {U2:g};       // m/s
    period      {PERIOD:g};          // s
    direction   (1 0 0);
}}
"""
    theta_entry = (f"particlePressureGradTheta {c['theta']:g};   // the pressure force's grad(p): (1 - theta) of the "
                   "step's start, theta of its end (the case's README.md)\n") if c["theta"] > 0 else ""
    files["constant/cloudProperties"] = header("dictionary", "cloudProperties", "constant") + f"""\
lammpsInput         "in.lammps";
dragModel           SyamlalOBrien;
particlePressureGrad on;
{theta_entry}particleBuoyancy    on;
particleLift        on;             // the paper's runs: Saffman lift, C_l = 1.6
Cl                  {LIFT_COEFFICIENT:g};
g                   (0 -{G:g} 0);
diffusionBandWidth  {c['bandwidth'] * d:.6g};        // m: {c['bandwidth']:g} d, isotropic (the case's README.md)
diffusionScheme     Chebyshev;      // the exact diffusion kernel on the mesh (Euler: SediFoam's implicit steps)
trajectoryWriteInterval 0;      // the particles go into the snapshots at the write times
snapshots           on;
contactWriteInterval 1;
"""
    files["0/U"] = header("volVectorField", "U", "0") + f"""\
dimensions      [0 1 -1 0 0 0 0];
internalField   uniform (-{U2:g} 0 0);     // u(0) = -u2: from rest the drive would keep a current of u2
""" + bc.format(bottom="type noSlip;", top="type slip;")
    files["0/p"] = header("volScalarField", "p", "0") + """\
dimensions      [0 2 -2 0 0 0 0];
internalField   uniform 0;
""" + bc.format(bottom="type fixedFluxPressure; value uniform 0;", top="type fixedFluxPressure; value uniform 0;")
    files.update(turbulence_fields(c["closure"]))
    files["in.lammps"] = f"""\
# {c['title']}: the grains for sediFoamRs (written by tools/sheetflow-case.py).
# Contacts (Table 1): K_n {KN:g} N/m, K_t 2/7 K_n, restitution {RESTITUTION:g} between two mobile grains
# (gamma_n {gn:.4g} 1/s, gamma_t gamma_n / 2), friction {FRICTION:g}; DEM step {c['dt_dem']:g} s (M = {round(c['dt'] / c['dt_dem'])} per CFD step).
# The bed (bed.data) comes from Allrun.pre. When sediFoamRs restarts from a write time it sets sedi_restarting
# to 1 and sedi_restart_file to LAMMPS's restart of that time. sedi_held_still 1 holds the bed still (no grain
# moves, at rest; the wave and the coupling as ever): Eq. 9's flux of a bed that does not move, the still-bed
# floor (scripts/validate -held-still).
variable        sedi_restarting index 0
variable        sedi_held_still index 0
units           si
atom_style      sphere
atom_modify     map array
boundary        p f p
newton          off
comm_modify     vel yes
processors      * 1 1
if "${{sedi_restarting}} == 1" then "read_restart ${{sedi_restart_file}}" else "read_data bed.data"
pair_style      gran/hooke/history {KN:g} {kt:.6g} {gn:.6g} {gn / 2:.6g} {FRICTION:g} 1
pair_coeff      * *
neighbor        {0.2 * d:.4g} bin
neigh_modify    delay 0 exclude type 2 2   # the fixed layers' grains do not touch one another
timestep        {c['dt_dem']:g}
group           mobile type 1
group           bottom type 2
if "${{sedi_held_still}} == 0" then "fix integrate mobile nve/sphere" else &
   "velocity mobile set 0 0 0" "set group mobile omega 0 0 0"
fix             weight mobile gravity {G:g} vector 0 -1 0
fix             fixed bottom freeze
fix             fluid mobile fluid/drag
thermo          5000
"""
    loose = grains - fixed
    files["Allrun.pre"] = f"""\
#!/usr/bin/env bash
# The bed of {c['title']}:
# {FIXED_LAYERS} fixed hexagonal layers ({fixed:,} grains, tools/hexbed.py) and {loose:,} grains poured onto them
# (tools/pour-bed.lammps: from a jittered lattice above the layers, under the buoyant gravity
# {g_buoyant:.4g} m/s^2 with the case's contacts at friction {POUR_FRICTION:g}, {POUR_STEPS:,} DEM steps of {DT_DEM:g} s),
# written to bed.data,
# with its snapshot bed.h5 (the bed at t/T = 0 for sedi-post; its gravity is the true one, by which sedi-post
# normalises the contact forces). -layered: all {c['layers']} layers hexagonal instead
# (seconds: for start-up checks; not the paper's bed).
# Usage: ./Allrun.pre [-np N] [-layered]        (the environment of scripts/env.sh)
set -euo pipefail
cd "$(dirname "$0")"
np=1; layered=0
while [ $# -gt 0 ]; do
  case "$1" in -np) np=$2; shift 2 ;; -layered) layered=1; shift ;; *) echo "Allrun.pre: unknown option $1" >&2; exit 2 ;; esac
done
: "${{SEDIFOAM_TOP:?source scripts/env.sh first}}"
hexbed="$SEDIFOAM_TOP/tools/hexbed.py --d {d:g} --rows {c['rows']} --per-row {c['per_row']} --fixed {FIXED_LAYERS} --height {HEIGHT:g}"
if [ $layered -eq 1 ]; then
  $hexbed --layers {c['layers']} --out bed.data
  exit 0
fi
$hexbed --layers {FIXED_LAYERS} --loose {loose} --out start.data
launch=""; [ "$np" -gt 1 ] && launch="$SEDIFOAM_MPIRUN -np $np"
$launch sedi-lammps -in "$SEDIFOAM_TOP/tools/pour-bed.lammps" -var data start.data -var out bed.data \\
  -var kn {KN:g} -var gn {gn:.6g} -var mu {POUR_FRICTION:g} -var g {g_buoyant:.6g} -var dt {DT_DEM:g} \\
  -var steps {POUR_STEPS} -var skin {0.2 * d:.4g} \\
  --snapshot bed.h5 --gravity 0 -{G:g} 0 --time 0 -log log.pour > /dev/null
rm -f start.data
echo "Allrun.pre: poured bed in bed.data ({grains:,} grains), its snapshot in bed.h5"
"""
    files["Allrun"] = f"""\
#!/usr/bin/env bash
# Run {c['title']}: the bed (Allrun.pre, if there is no bed.data yet), the mesh, and sediFoamRs on N ranks.
# It continues from the latest write time when there is one (startFrom latestTime; LAMMPS from its restart).
# Usage: ./Allrun [-np N] [-layered]   |   ./Allrun -results        (the environment of scripts/env.sh)
set -euo pipefail
cd "$(dirname "$0")"
if [ "${{1:-}}" = "-results" ]; then
  cat <<MSG
  log.sediFoamRs                              the solver's log, with progress (simulated time, steps/s, time left)
  <time> folders (processor*/ on N ranks)     fields (binary): U, p, k, nut, epss, epsf, Us, Kd, fParticle
  lammpsRestart/<time>                        LAMMPS's state at each write time (a run continues from the latest),
  lammpsRestart/<time>.sedibridge             with the bridge's, so that it continues exactly
  postProcessing/snapshots/0/snapshots.h5     grains, contacts and fluid fields at the write times (open
                                              snapshots.xmf in ParaView); bed.h5: the bed at t/T = 0
  postProcessing/timing/0/timing.dat          where the wall time went
Analyse with sedi-post (e.g. sedi-post transport postProcessing/snapshots/0/snapshots.h5 --period {PERIOD:g}) or
all at once with scripts/validate.
MSG
  exit 0
fi
np=1; pre=()
while [ $# -gt 0 ]; do
  case "$1" in -np) np=$2; shift 2 ;; -layered) pre+=(-layered); shift ;; *) echo "Allrun: unknown option $1" >&2; exit 2 ;; esac
done
: "${{SEDIFOAM_MPIRUN:?source scripts/env.sh first}}"
[ -f bed.data ] || ./Allrun.pre -np "$np" "${{pre[@]}}"
[ -f constant/polyMesh/faces ] || blockMesh > log.blockMesh 2>&1
{{perturb}}if [ "$np" -gt 1 ]; then
  foamDictionary -entry numberOfSubdomains -set "$np" system/decomposeParDict > /dev/null
  foamDictionary -entry simpleCoeffs/n -set "($np 1 1)" system/decomposeParDict > /dev/null
  [ -d processor0 ] || decomposePar > log.decomposePar 2>&1
  $SEDIFOAM_MPIRUN -np "$np" sediFoamRs -parallel >> log.sediFoamRs 2>&1 || {{ tail -20 log.sediFoamRs; exit 1; }}
else
  sediFoamRs >> log.sediFoamRs 2>&1 || {{ tail -20 log.sediFoamRs; exit 1; }}
fi
grep '^Progress' log.sediFoamRs | tail -1
"""
    files["Allrun"] = files["Allrun"].replace("{perturb}", "" if c["closure"] != "LES" else f"""\
if grep -q '^internalField *uniform' 0/U; then
  # An LES from a uniform field stays laminar: start it from a precursor's boundary layer, seeded (the README's
  # Turbulence), from the cell centres.
  foamDictionary -entry writeFormat -set ascii system/controlDict > /dev/null
  postProcess -func writeCellCentres -time 0 > log.cellCentres 2>&1
  foamDictionary -entry writeFormat -set binary system/controlDict > /dev/null
{les_start_commands(name, "  ")}  rm -f 0/C 0/Cx 0/Cy 0/Cz
fi
""")
    files["Allclean"] = """\
#!/usr/bin/env bash
# Remove everything a run of this case wrote (the bed too: -keep-bed keeps bed.data and bed.h5).
cd "$(dirname "$0")"
rm -rf [1-9]* 0.[0-9]* processor* postProcessing lammpsRestart constant/polyMesh log.* case.foam start.data post .sediFoamRs.lock precursor
[ "${1:-}" = "-keep-bed" ] || rm -f bed.data bed.h5 bed.xmf
"""
    files["job.slurm"] = f"""\
#!/bin/bash
# Slurm batch script for {c['title']}.
# Submit from the case folder: sbatch job.slurm (resubmit to continue: the run restarts from its latest write).
# The machine needs the project installed (scripts/install) at SEDIFOAM_TOP.
#SBATCH --job-name={name}
#SBATCH --ntasks={64 if 'reduced' not in name else 4}
#SBATCH --time=48:00:00
#SBATCH --output=slurm-%j.out
set -euo pipefail
export SEDIFOAM_TOP=${{SEDIFOAM_TOP:-$HOME/sediFoamRs}}
. "$SEDIFOAM_TOP/scripts/env.sh"
export SEDIFOAM_MPIRUN="${{SEDIFOAM_MPIRUN_SLURM:-srun}}"
cd "$SLURM_SUBMIT_DIR"
./Allrun -np "$SLURM_NTASKS"
"""
    reduced = "reduced" in name
    full = name.replace("-reduced", "")
    ratio = (CASES[full]["rows"] * CASES[full]["per_row"]) / per_layer
    closure = ("k-omega SST RANS (`kOmegaSST`), started from k = (1% of u1)^2" if c["closure"] == "RAS" else
               "the paper's kEqn LES, from a perturbed start (`tools/perturb-velocity.py`, in Allrun)")
    files["README.md"] = f"""\
# {name}: {c['title']}

Written by `tools/sheetflow-case.py` (edit that, not these files). d = {d * 1e3:g} mm, density {RHO_S:g}
kg/m^3; {c['layers']} layers' worth of grains ({grains:,}: {FIXED_LAYERS} fixed hexagonal layers of {per_layer:,}
and {loose:,} poured onto them); domain {lx * 1e3:.4g} x {HEIGHT * 1e3:g} x {lz * 1e3:.4g} mm, mesh
`cases/meshes/{c['mesh']}`; the wave u1 = {U1:g} m/s, u2 = {U2:g} m/s, T = {PERIOD:g} s; CFD step {c['dt']:g} s,
DEM step {c['dt_dem']:g} s; contacts K_n = {KN:g} N/m, K_t = 2/7 K_n, gamma_n = {gn:.4g} 1/s (restitution
{RESTITUTION:g}), friction {FRICTION:g}; Syamlal-O'Brien drag, lift (C_l = {LIFT_COEFFICIENT:g}), buoyancy and
pressure gradient; {closure}. End time {c['end']:g} s (t/T = {c['end'] / PERIOD:g};
`foamDictionary -entry endTime -set 5 system/controlDict` for a whole period).

    ./Allrun -np 2          # bed (Allrun.pre), mesh, run; again to continue from the latest write time
    sbatch job.slurm        # on a cluster
    scripts/validate {name}  # from the project's folder: run it, post-process, write the report

## The choices, and the checks behind them

- **y = 0** in every profile and plot is the initial bed top: the height where the poured bed's horizontally
  averaged solid fraction (bed.h5) falls to half its interior value (`sedi-post`'s y0; about
  {bed_top(c) * 1e3:.2g} mm of the mesh, the grains' volume over the bed area at {BED_SOLID_FRACTION:g}).
- **The bed** is poured at friction {POUR_FRICTION:g} (the wave's is {FRICTION:g}, from its start): the paper does not
  give its preparation, and a pour at the wave's friction packs looser (interior Voronoi peak 0.59) than the
  paper's bed (0.62); at {POUR_FRICTION:g} the reduced Case 1's bed peaks at 0.6225 with its coordination number at 5.
  The fixed layers' grains do not touch one another (`neigh_modify exclude type 2 2`): touching lattice
  neighbours are not contacts, and `fix freeze` holds them anyway.
- **Turbulence.** {"The wave boundary layer is turbulent (Re = u1^2 T / (2 pi nu) about 10^6, 20-26 mm thick), but a box " + f"{lx * 1e3:.3g} x {lz * 1e3:.3g} mm across cannot hold LES eddies of that size (an LES here stays a laminar Stokes layer, 3 mm thick, whose bed shear leads the free stream by 45 degrees): the reduced case uses RANS, Debian's k-omega SST, which is turbulent in a periodic box of any width, with the grains' damping of k and omega (`system/fvOptions`: `particleTurbulenceDamping`, SedFoam-2.0's drag sink, see the solver's section of the project's README): without it the model's turbulence passes unhindered into the packed bed and mixes momentum deep into it. Its check, fluid only over the bed held still (`scripts/check-boundary-layer {name}`, report in docs/validation/{name}/boundary-layer.md), passes the gates of a turbulent wave boundary layer (a crest bed shear stress several times the laminar one, a lead of 10-28 degrees, an overshoot well above the laminar one) but is rougher and thicker than the real layer (for the reduced Case 1 {BL_CHECK_CASE1}): the damping saturates in the bed (0.6 times its rate gave a crest 5% higher, 15.1 Pa, and C3omega 0 instead of 0.35 moved that by 0.4%: k dies in the bed either way), so what remains is the model's flow above the bed, whose wall distance is the mesh floor's under the bed. Coupled (the reduced Case 1 from its poured bed, over the first crest), the damping raised q_sf by 21% (155.7 against 128.2 mm^2/s at t = 1.05 s, 98 against 56 at t = 1.5 s; the grains' own flux 137 against 112). Over a whole width (the full case) the LES's eddies carry the turbulence instead." if reduced else "The paper's LES (kEqn) on the paper's mesh. Allrun starts it from a precursor's boundary layer (the case's fluid-only RANS column, k-omega SST over the bed held still, " + f"{LES_PRECURSOR_PERIODS} periods at {LES_PRECURSOR_DT:g} s, about two minutes, in precursor/" + "; its profile at phase 0 on every cell of the same height) and seeds it with perturbations above the bed (`tools/perturb-velocity.py`: streaks and spanwise motions of " + f"{LES_PERTURBATION:g} u2 peaking {LES_PERTURBATION_DELTA * 1e3:g} mm above the bed, and noise): an unperturbed uniform start never trips, and a seed on the uniform stream has no shear to feed it. `scripts/check-les-turbulence {name}` runs the start fluid only and shows whether the fluctuations last (its report: docs/validation/{name}/les-turbulence.md)."}
- **Lift** on, C_l = {LIFT_COEFFICIENT:g}, as in the paper's runs (Saffman, van Rijn's form).
- **The coupling's averaging** (the paper gives b = 4 d for its post-processing kernel only): b = {c['bandwidth']:g} d
  ({c['bandwidth'] * d * 1e3:.2f} mm) in every direction, by the exact diffusion kernel on the mesh (`diffusionScheme
  Chebyshev`). For each sand it is the widest b at which the transport has converged in b and the bed held still
  under the wave counts under 15% of the crest's q_sf (the still-bed floor: the Eq. 9 flux of a bed that no grain
  moves, what the kernel's smear of the bed's top into the fast fluid counts as transport; `scripts/validate CASE
  -held-still -until 2 -spinup 1`, held-still.md beside the case's report): 2 d (0.54 mm) for the medium sand, 1 d
  (0.46 mm) for the coarse, whose sheet is thinner in grains (3.9 and 3.2 d at the crest).
  The medium sand: the reduced Case 1, continued from its seven-period run at 4 d (its write at t = 30 s, after the
  spin-up; 2026-12-22) to the first crest at b = 2, 4 and 8 d, gave a grains' own flux of 158.9, 175.4 and 241.0
  mm^2/s and a q_sf (Eq. 9) of 161.6, 193.5 and 315.5. Both follow q0 + c b^2, the leading term of a Gaussian
  smoothing's error (variance b^2 / 2): fitted on 2 and 4 d, the grains' flux has q0 = 153.4 mm^2/s and predicts
  241.4 at 8 d, q_sf q0 = 151.0 and 321. So at 2 d the transport is within 4% (the grains' flux) and 7% (q_sf) of
  its limit b -> 0, at 4 d 14% and 28% above it, at 8 d 57% and 109%: a wider kernel smears the bed's top into the
  fast fluid, lowers the drag's solid fraction there and lets the fluid carry more grains. The floor peaks at
  15.6, 34.6 and 83.9 mm^2/s at 2, 4 and 8 d (2026-12-25), 10%, 18% and 27% of the crest's q_sf. Over six periods
  from its pour (docs/validation/sheetflow-case1-reduced/, 2026-12-25, against the run at 4 d in 4d/), the reduced
  Case 1 nets 12.6 +- 0.1 mm^2/s at 2 d against 10.3 +- 0.1 at 4 d, its q_sf peaks at 163.9 against 193.9 and its
  floor there is 9% of the peak against 18%.
  The coarse sand: the reduced Case 2's floor peaks at 22.0, 28.9, 37.0 and 77.6 mm^2/s at 1, 1.5, 2 and 4 d
  (2026-12-25). Over six periods from its pour (docs/validation/sheetflow-case2-reduced/bandwidth.json, the runs
  at 2 and 4 d in 2d/ and 4d/), it nets 15.9 +- 0.2, 14.2 +- 0.2 and 11.4 +- 0.2 mm^2/s at 1, 2 and 4 d, its q_sf
  peaks at 193.6, 207.9 and 272.9 (q0 + c b^2 fitted on 2 and 4 d predicts 186.2 at b -> 0 and 191.6 at 1 d), and
  its floor there is 11%, 18% and 28% of the peak: the narrower kernel takes more from the trough than from
  the crest.
  Both reduced cases run steadily from their poured beds through the first crest at these bandwidths (with
  particlePressureGradTheta 0.8; before it, 2 d diverged within 140 CFD steps in a two-step oscillation): the
  reduced Case 1's q_sf peaks at 122.3 mm^2/s at 2 d against 156.6 at 4 d (the grains' own flux 119.0 against
  138.5; 2026-12-25), the reduced Case 2's at 137.1 at 1 d, 158 at 2 d and 223 at 4 d. The cap `maxPossibleAlpha`
  (0.64) takes 1.0% of the grains' volume from the reduced Case 1's averaged field at 2 d (0.5% at 4 d), all of it
  in the cells of the fixed layers and the first poured layer on them (the bottom 1.04 mm), which do not move; at
  1 d it takes 2.2% (at most 2.4%) from the reduced Case 2's, in cells of the packed bed at least 1.5 d below the bed's top,
  where a kernel as narrow as a grain sees the packing's own fluctuations.
- **Steps.** {steps_text(name, c)} K_t = 2/7 K_n and gamma_t = gamma_n / 2 (LAMMPS's defaults for
  gran/hooke/history), as the paper's Table 1 where it speaks.
{LATERAL_CHECKS.get(name, "")}{f"- **Reduced in width only**: the bed depth, the mesh in y and the wave are the full case's. With {lx * 1e3:.3g} x {lz * 1e3:.3g} mm of bed instead of the full width, the horizontal averages are over {ratio:.0f} times fewer grains (their scatter about {math.sqrt(ratio):.1f} times larger) and the periodic box correlates the grains across it: the sheet-flow layer's thickness and the transport rate may move by some tens of percent; the Voronoi fraction, coordination number and contact-force distributions, which are local, much less." if reduced else "- The full case is for a cluster: the bed's pour alone is about 75,000 DEM steps of all grains."}
"""
    return files


POUR_STEPS = 75000


def fluid_check_files(name, closure=None, column=True, periods=2, dt=DT_CFD, ras_model=RAS_MODEL, wall_ks=None,
                      end=None, write_steps=None, still=False, start=0.0):
    """The fluid-only check of a case (scripts/check-boundary-layer, scripts/check-les-turbulence): its mesh in y
    (a column of one cell across when `column`: the RANS flow is horizontally homogeneous, so the box's cells across
    only repeat it), its fluid set-up and wave, its closure (or `closure`: laminar for the Stokes-layer reference; a
    RAS closure by `ras_model`, RAS_MODEL_FIELDS), over a fixed porous bed of the case's grains up to the bed top
    (`prescribedSolidFraction` BED_SOLID_FRACTION, `prescribedBedHeight` bed_top), or with `wall_ks` (K_s, m)
    over a rough wall at y = 0 instead, no LAMMPS, for `periods` wave periods (or until `end`, s) with CFD step `dt`
    (s), written every T/100 (or every `write_steps` steps) in ascii. An LES starts from the case's seeded field
    (les_start_commands), at t = `start` (s, a multiple of T/100: the precursor's writes); `still`: with no wave,
    the fluid at rest (the seed's decay, for reference)."""
    c = CASES[name]
    closure = closure or c["closure"]
    files = case_files(name, RAS_MODEL_FIELDS[ras_model] if closure == "RAS" else RAS_MODEL_FIELDS[RAS_MODEL])
    for rel in ("in.lammps", "Allrun.pre", "job.slurm", "0/k", "0/omega", "0/nut"):
        files.pop(rel, None)
    if closure != "RAS" and ras_model != RAS_MODEL:
        raise ValueError(f"a RAS model ({ras_model}) is for the RAS fluid check, not {closure}")
    if wall_ks is not None and (closure == "LES" or wall_ks <= 0 or
                                   (closure == "RAS" and "k" not in RAS_MODEL_FIELDS[ras_model])):
        raise ValueError(f"a rough wall needs a positive K_s (m) and a laminar check or a RAS model with k (its "
                         f"nutkRoughWallFunction), not {wall_ks:g} m with {ras_model if closure == 'RAS' else closure}")
    files["constant/turbulenceProperties"] = header("dictionary", "turbulenceProperties", "constant") + {
        "RAS": ras_properties(ras_model),
        "LES": LES_PROPERTIES, "laminar": LAMINAR_PROPERTIES}[closure]
    files.update(turbulence_fields(closure, ras_model, wall_ks))
    if still:
        files["constant/driveProperties"] = re.sub(r"(u[12] +)[0-9.]+;", r"\g<1>0;", files["constant/driveProperties"])
        files["0/U"] = re.sub(r"internalField +uniform \([^)]*\);.*", "internalField   uniform (0 0 0);     // at rest: no wave",
                              files["0/U"])
    fields = RAS_MODEL_FIELDS[ras_model] if closure == "RAS" else ()
    if "omega" not in fields:
        files.pop("system/fvOptions", None)  # the grains' damping acts on a k-omega closure's k and omega
    else:
        files.setdefault("system/fvOptions", turbulence_damping())  # the LES cases' RANS column (precursor)
    if column:
        files["system/blockMeshDict"] = HEX_LINE.sub(r"hex (0 1 2 3 4 5 6 7) (1 \2 1)", files["system/blockMeshDict"])
    h = bed_top(c)
    if wall_ks is None:
        bed = (f"// The case's bed held still: a porous bed of its grains up to its top, no LAMMPS.\n"
               f"prescribedBedHeight {h:.6g};    // m: the grains' volume over the bed area at solid fraction "
               f"{BED_SOLID_FRACTION:g}\n")
        under = (f"porous bed of its grains (solid fraction {BED_SOLID_FRACTION:g}, d = {c['d'] * 1e3:g} mm) up to "
                 f"{h * 1e3:.4g} mm")
    else:
        # a laminar layer has no eddy viscosity for the wall function to set: its wall is a smooth one
        wall = (f"a rough wall at y = 0 (nutkRoughWallFunction, K_s = {wall_ks:g} m, {wall_ks / c['d']:.3g} d)"
                if closure == "RAS" else "a smooth wall at y = 0")
        bed = f"// No bed: {wall} stands for it, no LAMMPS.\nprescribedBedHeight 0;    // m: no cell is porous\n"
        under = f"{wall.removeprefix('a ')} instead of its bed"
    if start and (closure != "LES" or still or abs(start * 100 / PERIOD - round(start * 100 / PERIOD)) > 1e-9 or
                  (end is not None and end <= start)):
        raise ValueError(f"a start at t = {start:g} s is for an LES with the wave, at a multiple of T/100 "
                         f"({PERIOD / 100:g} s) before its end")
    seed = les_start_commands(name, precursor=not still, start=start) if closure == "LES" else ""
    if start:
        seed += f"cp -r 0 {start:g}    # the precursor's phase: the run starts there (startFrom latestTime)\n"
    files["constant/cloudProperties"] = header("dictionary", "cloudProperties", "constant") + bed + f"""\
dragModel           SyamlalOBrien;
prescribedSolidFraction {BED_SOLID_FRACTION:g};
prescribedDiameter  {c['d']:g};      // m
g                   (0 -{G:g} 0);
"""
    control = files["system/controlDict"]
    control = re.sub(r"endTime +[^;]+;.*", f"endTime         {end:g};" if end is not None else
                     f"endTime         {periods * PERIOD:g};          // {periods} periods", control)
    control = re.sub(r"writeFormat +binary;.*", "writeFormat     ascii;\nwritePrecision  12;", control)
    control = re.sub(r"deltaT +[^;]+;", f"deltaT          {dt:g};", control)
    control = re.sub(r"writeInterval +[^;]+;.*", f"writeInterval   {write_steps};" if write_steps else
                     f"writeInterval   {round(PERIOD / 100 / dt)};           // T/100", control)
    files["system/controlDict"] = control
    files["Allrun"] = f"""\
#!/usr/bin/env bash
# The fluid-only check of {name} ({closure}{", no wave" if still else ""}): mesh, cell centres and volumes{", the LES's seed" if closure == "LES" else ""}, sediFoamRs (serial).
set -euo pipefail
cd "$(dirname "$0")"
: "${{SEDIFOAM_TOP:?source scripts/env.sh first}}"
blockMesh > log.blockMesh 2>&1
postProcess -func writeCellCentres -time 0 > log.cellCentres 2>&1
postProcess -func writeCellVolumes -time 0 > log.cellVolumes 2>&1
{seed}sediFoamRs > log.sediFoamRs 2>&1 || {{ tail -20 log.sediFoamRs; exit 1; }}
"""
    files["README.md"] = f"""\
# Fluid-only check of {name}: the wave boundary layer over {"the bed held still" if wall_ks is None else "a wall"} ({closure if closure != "RAS" else ras_model})

Written by `tools/sheetflow-case.py --fluid-check` for `scripts/check-boundary-layer` (see its report in
docs/validation/{name}/boundary-layer.md). The case's fluid, wave and mesh in y, {"a column of one cell across (the flow is horizontally homogeneous)" if column else "its full mesh"}, over a
{under}, {f"from t = {start:g} s to {end:g} s" if end is not None else f"for {periods} periods"}{", with no wave (the fluid at rest)" if still else ""}.
"""
    return files


def write_files(folder, files):
    if os.path.isdir(folder):
        shutil.rmtree(folder)
    for rel, text in files.items():
        write(os.path.join(folder, rel), text, executable=rel in ("Allrun", "Allrun.pre", "Allclean", "job.slurm"))
    return folder


def write_case(name, dest):
    return write_files(os.path.join(dest, name), case_files(name))


def coarsened(name, nx, nz):
    """The case `name` with its mesh coarsened laterally to nx x nz cells (its vertical mesh as it is): whole
    multiples of its cells, so that the fixed hexagonal layers still give every bottom cell the same solid
    fraction. For the reduced (RANS, horizontally homogeneous) cases the lateral cells carry only the grains' own
    heterogeneity; whether a coarser mesh keeps the transport is for a run to show (issue 15)."""
    files = case_files(name)
    cx, cy, cz = mesh_cells(CASES[name])
    if nx < 1 or nz < 1 or cx % nx or cz % nz:
        raise SystemExit(f"sheetflow-case.py: --lateral-cells {nx} {nz}: {name}'s mesh has {cx} x {cz} cells across; "
                         "give divisors of them")
    files["system/blockMeshDict"] = HEX_LINE.sub(f"hex (0 1 2 3 4 5 6 7) ({nx} {cy} {nz})", files["system/blockMeshDict"])
    files["README.md"] += (f"\n## Coarsened laterally\n\nThis folder is `{name}` with its mesh coarsened across to "
                           f"{nx} x {nz} cells (from {cx} x {cz}; `tools/sheetflow-case.py --lateral-cells {nx} {nz}`), "
                           f"each {cx // nx} x {cz // nz} of the case's cells, its {cy} cells in y as they are. Not "
                           "the shipped case: a run of it must show against the case's own that the transport stays "
                           "(issue 15).\n")
    return files


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("dest", help="the folder to write the case folder(s) into")
    p.add_argument("--case", choices=sorted(CASES), action="append", help="a case to write (repeatable)")
    p.add_argument("--all", action="store_true", help="write all four")
    p.add_argument("--fluid-check", choices=("RAS", "LES", "laminar", "case"),
                   help="write the fluid-only check of each case instead (over its bed held still), with this "
                        "closure (case: the case's own), into DEST/<case>-fluid-<closure>")
    p.add_argument("--box", action="store_true", help="with --fluid-check: the case's whole mesh, not a column")
    p.add_argument("--periods", type=int, default=2, help="with --fluid-check: wave periods to run (default 2)")
    p.add_argument("--lateral-cells", type=int, nargs=2, metavar=("NX", "NZ"),
                   help="write each case with its mesh coarsened across to NX x NZ cells (divisors of its own), "
                        "into DEST/<case>-lateral-NXxNZ")
    p.add_argument("--ras-model", choices=sorted(RAS_MODEL_FIELDS), default=RAS_MODEL,
                   help=f"with --fluid-check RAS: Debian's OpenFOAM RAS model to run (default {RAS_MODEL}, the "
                        "reduced cases'; the grains' damping only with the k-omega ones), into "
                        "DEST/<case>-fluid-<model>")
    p.add_argument("--wall", type=float, metavar="KS",
                   help="with --fluid-check: a wall at y = 0 instead of the porous bed, rough with Nikuradse height "
                        "KS (m) under a RAS closure (nutkRoughWallFunction; a laminar layer's is smooth), into "
                        "DEST/<case>-fluid-<closure>-wall")
    p.add_argument("--dt", type=float, default=DT_CFD,
                   help=f"with --fluid-check: the CFD step (s; default the case's, {DT_CFD:g})")
    p.add_argument("--end", type=float, help="with --fluid-check: the end time (s) instead of --periods")
    p.add_argument("--write-steps", type=int,
                   help="with --fluid-check: write every this many CFD steps (default every T/100)")
    p.add_argument("--still", action="store_true",
                   help="with --fluid-check: no wave, the fluid at rest (an LES's seed decaying, for reference), "
                        "into DEST/<case>-fluid-<closure>-still")
    p.add_argument("--start", type=float, default=0.0,
                   help="with --fluid-check LES: start at this time (s, a multiple of T/100) from the precursor's "
                        "boundary layer at its phase, into DEST/<case>-fluid-LES-from-<start>")
    a = p.parse_args(argv)
    names = sorted(CASES) if a.all else (a.case or [])
    if not names:
        p.error("name a --case, or --all")
    if not a.fluid_check and (a.ras_model != RAS_MODEL or a.wall is not None or a.end is not None or a.still or
                              a.write_steps is not None or a.start):
        p.error("--ras-model, --wall, --end, --write-steps, --still and --start are options of a --fluid-check")
    if (a.end is not None and a.end <= 0) or (a.write_steps is not None and a.write_steps < 1):
        p.error("--end must be a positive time (s) and --write-steps a positive number of steps")
    for name in names:
        if a.fluid_check:
            closure = CASES[name]["closure"] if a.fluid_check == "case" else a.fluid_check
            if closure == "LES" and not a.box:
                p.error("an LES needs the box's width for its eddies: give --box with an LES fluid check")
            try:
                files = fluid_check_files(name, closure, column=not a.box, periods=a.periods, dt=a.dt,
                                          ras_model=a.ras_model, wall_ks=a.wall, end=a.end,
                                          write_steps=a.write_steps, still=a.still, start=a.start)
            except ValueError as e:
                p.error(str(e))
            label = closure if a.ras_model == RAS_MODEL else a.ras_model
            label += ("" if a.wall is None else "-wall") + ("-still" if a.still else "")
            label += f"-from-{a.start:g}" if a.start else ""
            print(write_files(os.path.join(a.dest, f"{name}-fluid-{label}"), files))
        elif a.lateral_cells:
            nx, nz = a.lateral_cells
            print(write_files(os.path.join(a.dest, f"{name}-lateral-{nx}x{nz}"), coarsened(name, nx, nz)))
        else:
            print(write_case(name, a.dest))


if __name__ == "__main__":
    main(sys.argv[1:])
