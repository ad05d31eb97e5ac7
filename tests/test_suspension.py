"""Batch settling of a homogeneous suspension in a fully periodic box, run for real: sand grains (d = 0.2 mm,
2650 kg/m^3) in water at eps_s = 0.1 (512 grains) and 0.3 (1728 grains), Syamlal-O'Brien drag, contacts on, the mixture's volume flux
eps_s U_s + eps_f U_f held at zero by the meanVelocity drive (flux mixture), as in a settling column.

Two numbers someone outside the code can check:
- the mean pressure gradient the drive takes is the mixture's weight, rho_mix g: the drive's gradient plus the
  hydrostatic rho_f g that sediFoamRs's p leaves out (p itself is periodic), within 1%;
- the grains settle at Richardson and Zaki's u_t eps_f^n, n = (5.1 + 0.27 Re_t^0.9) / (1 + 0.1 Re_t^0.9)
  (Garside and Al-Dibouni's fit), with u_t and Re_t of one sphere under the same drag law, within 10%.
"""
import re

import numpy as np
import pytest

from conftest import particle_table, reference_drag, run
from channel import write, write_numerics

D, RHO_P, RHO_F, NU, G = 2e-4, 2650.0, 1000.0, 1e-6, 9.81
DT, END = 1e-4, 0.05             # CFD step (s) and end (s); 50 DEM steps of 2e-6 s per CFD step
AVERAGE_FROM = 0.03              # the settling is steady after ~5 particle response times (tau_p = 5.9 ms)


def suspension_case(case, eps_s, cells, per_cell):
    """A periodic cube of `cells`^3 cells holding a simple cubic lattice of `per_cell`^3 grains per cell at
    solid fraction eps_s: commensurate with the mesh, so that the suspension is homogeneous at the cell scale (a
    lattice that beats against the mesh leaves density waves the averaging only damps, and they drive convection)."""
    spacing = D * (np.pi / (6 * eps_s)) ** (1 / 3)
    L = cells * per_cell * spacing
    n_side = cells * per_cell
    faces = {"x": ("(0 4 7 3)", "(1 2 6 5)"), "y": ("(0 1 5 4)", "(3 7 6 2)"), "z": ("(0 3 2 1)", "(4 5 6 7)")}
    patches = "\n".join(f"    {a}{k} {{ type cyclic; neighbourPatch {a}{1 - k}; faces ({faces[a][k]}); }}"
                         for a in "xyz" for k in (0, 1))
    write(case / "system" / "blockMeshDict", "dictionary", "blockMeshDict", f"""
vertices ((0 0 0) ({L} 0 0) ({L} {L} 0) (0 {L} 0) (0 0 {L}) ({L} 0 {L}) ({L} {L} {L}) (0 {L} {L}));
blocks (hex (0 1 2 3 4 5 6 7) ({cells} {cells} {cells}) simpleGrading (1 1 1));
boundary
(
{patches}
);
""")
    write(case / "system" / "controlDict", "dictionary", "controlDict", f"""
application sediFoamRs; startFrom startTime; startTime 0; stopAt endTime; endTime {END!r}; deltaT {DT!r};
writeControl timeStep; writeInterval 500; writeFormat ascii; writePrecision 14;
timeFormat general; timePrecision 8; runTimeModifiable false;
""")
    write_numerics(case, tolerance=1e-12)
    write(case / "constant" / "transportProperties", "dictionary", "transportProperties",
          f"transportModel Newtonian; nu {NU!r}; rhob {RHO_F!r};\n")
    write(case / "constant" / "turbulenceProperties", "dictionary", "turbulenceProperties",
          "simulationType laminar;\n")
    write(case / "constant" / "driveProperties", "dictionary", "driveProperties",
          "drive meanVelocity;\nmeanVelocityCoeffs { Ubar (0 0 0); direction (0 1 0); flux mixture; }\n")
    write(case / "constant" / "cloudProperties", "dictionary", "cloudProperties",
          'lammpsInput "in.lammps"; dragModel SyamlalOBrien; g (0 -9.81 0); trajectoryWriteInterval 10;\n')
    cyclic = " ".join(f"{a}{k} {{ type cyclic; }}" for a in "xyz" for k in "01")
    write(case / "0" / "U", "volVectorField", "U",
          f"dimensions [0 1 -1 0 0 0 0]; internalField uniform (0 0 0); boundaryField {{ {cyclic} }}\n")
    write(case / "0" / "p", "volScalarField", "p",
          f"dimensions [0 2 -2 0 0 0 0]; internalField uniform 0; boundaryField {{ {cyclic} }}\n")
    (case / "in.lammps").write_text(f"""units           si
atom_style      sphere
atom_modify     map array
boundary        p p p
newton          off
comm_modify     vel yes
region          box block 0 {L!r} 0 {L!r} 0 {L!r} units box
create_box      1 box
lattice         sc {spacing!r} origin 0.5 0.5 0.5
create_atoms    1 box
set             type 1 diameter {D!r}
set             type 1 density {RHO_P!r}
displace_atoms  all random {0.05 * D!r} {0.05 * D!r} {0.05 * D!r} 2917 units box
velocity        all set 0 0 0
pair_style      gran/hooke/history 20 5.7143 6.32e4 3.16e4 0.4 1
pair_coeff      * *
neighbor        {0.25 * D!r} bin
neigh_modify    delay 0
timestep        2e-6
fix             integrate all nve/sphere
fix             weight all gravity {G!r} vector 0 -1 0
fix             fluid all fluid/drag
thermo          25000
""")
    run(["blockMesh"], case)
    code, log = run(["sediFoamRs"], case)
    return log, n_side ** 3, L


def terminal_velocity(drag):
    """One sphere's terminal velocity under `drag` (bisection on drag = buoyant weight)."""
    weight = (RHO_P - RHO_F) * np.pi * D ** 3 / 6 * G
    lo, hi = 1e-8, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if drag(D, 1.0, mid) < weight else (lo, mid)
    return 0.5 * (lo + hi)


@pytest.fixture(scope="module", params=[(0.1, 8, 1), (0.3, 6, 2)], ids=["eps_s=0.1", "eps_s=0.3"])
def settled(request, tmp_path_factory):
    eps_s, cells, per_cell = request.param
    case = tmp_path_factory.mktemp(f"suspension{eps_s}") / "suspension"
    log, n, L = suspension_case(case, eps_s, cells, per_cell)
    return case, log, n, L


def steady(table, column):
    """The mean of a particle-table column over the particles and the steady part of the run."""
    rows = table["time"] >= AVERAGE_FROM
    return table[column][rows].mean()


def test_drive_carries_the_mixture_weight(settled):
    case, log, n, L = settled
    eps_s = n * np.pi * D ** 3 / 6 / L ** 3
    times = [float(t) for t in re.findall(r"^Time = (\S+)$", log, re.M)]
    gradients = [float(g) for g in re.findall(r"meanVelocity drive: .* gradient (\S+) m/s\^2", log)]
    per_step = len(gradients) // len(times)
    a_drive = np.array(gradients[per_step - 1::per_step])  # the last pressure corrector of each step
    assert len(a_drive) == len(times)
    steady_a = a_drive[np.array(times) >= AVERAGE_FROM].mean()
    # -grad(p_total)_y = -grad(p_drive)_y - rho_f g_y = rho_f a_drive + rho_f g, against rho_mix g.
    rho_mix = eps_s * RHO_P + (1 - eps_s) * RHO_F
    measured = RHO_F * (steady_a + G)
    print(f"eps_s {eps_s:.4f}: mean pressure gradient {measured:.2f} Pa/m, rho_mix g {rho_mix * G:.2f} Pa/m")
    assert abs(measured / (rho_mix * G) - 1) < 0.01


def test_settling_velocity_follows_richardson_zaki(settled):
    case, log, n, L = settled
    table = particle_table(case)
    assert np.all(np.unique(table["time"], return_counts=True)[1] == n), "every grain at every output step"
    eps_f = 1 - n * np.pi * D ** 3 / 6 / L ** 3
    u_t = terminal_velocity(reference_drag("syamlal_obrien"))
    re_t = u_t * D / NU
    exponent = (5.1 + 0.27 * re_t ** 0.9) / (1 + 0.1 * re_t ** 0.9)
    expected = u_t * eps_f ** exponent
    settling = -steady(table, "vy")
    # The mixture is held at rest: the fluid rises as the grains fall.
    mixture = (1 - eps_f) * steady(table, "vy") + eps_f * steady(table, "Ufy")
    print(f"eps_f {eps_f:.4f}: u_t {u_t:.4e} m/s (Re_t {re_t:.2f}, n {exponent:.3f}), settling {settling:.4e} m/s "
          f"vs Richardson-Zaki {expected:.4e} m/s ({settling / expected - 1:+.2%}); mixture flux {mixture:.1e} m/s")
    assert abs(settling / expected - 1) < 0.10
    assert abs(mixture) < 0.02 * settling
