"""Grains that come and go, run for real: a water column (laterally periodic, 3.2 x 3.2 x 12 mm, z up) with water
entering at the bottom at a superficial 0.03 m/s and leaving at the top, through the patch `outlet` that
cloudProperties names in outletPatches. On the floor a bed of coarse grains (d = 0.4 mm, terminal velocity about
0.05 m/s: they stay); higher up a layer of fines (d = 0.1 mm, terminal velocity about 8 mm/s: the flow carries
them out); fix pour feeds 20 more coarse grains from a region in between. The bridge couples the poured grains from
the first step after LAMMPS creates them and removes the fines as they leave through the outlet, the count check
exact at every step. Two ways out: LAMMPS's box reaching above the outlet (the fines leave the fluid mesh inside
it: the bridge deletes them from LAMMPS), or ending at it (LAMMPS drops them at its fixed boundary)."""
import re

import numpy as np
import pytest

from channel import column_mesh, write, write_numerics
from conftest import particle_table, reference_drag, run

D_COARSE, D_FINE, RHO_P, RHO_F, NU, G = 4e-4, 1e-4, 2650.0, 1000.0, 1e-6, 9.81
WIDTH, HEIGHT, CELLS = 3.2e-3, 12e-3, (4, 4, 24)
U_IN, DT, END = 0.03, 2e-4, 0.24
PER_LAYER = 49            # a 7 x 7 lattice layer
POURED = 20


def column_case(case, lammps_top):
    w, h = WIDTH, HEIGHT
    column_mesh(case / "system" / "blockMeshDict", w, h, CELLS, up="z")
    write(case / "system" / "controlDict", "dictionary", "controlDict", f"""
application sediFoamRs; startFrom startTime; startTime 0; stopAt endTime; endTime {END!r}; deltaT {DT!r};
writeControl timeStep; writeInterval 400; writePrecision 14; runTimeModifiable false;
libs ("libsediFoamRs.so");
""")
    write_numerics(case, tolerance=1e-12, reference_cell=False)
    write(case / "constant" / "transportProperties", "dictionary", "transportProperties",
          f"transportModel Newtonian; nu {NU!r}; rhob {RHO_F!r};\n")
    write(case / "constant" / "turbulenceProperties", "dictionary", "turbulenceProperties",
          "simulationType laminar;\n")
    write(case / "constant" / "cloudProperties", "dictionary", "cloudProperties",
          'lammpsInput "in.lammps"; dragModel SyamlalOBrien; g (0 0 -9.81); trajectoryWriteInterval 1;\n'
          "outletPatches (outlet);\n")
    cyclic = " ".join(f"{a}{k} {{ type cyclic; }}" for a in "xy" for k in "01")
    write(case / "0" / "U", "volVectorField", "U", f"""
dimensions [0 1 -1 0 0 0 0]; internalField uniform (0 0 {U_IN!r});
boundaryField
{{
    {cyclic}
    inlet {{ type superficialVelocityInlet; superficialVelocity table ((0 (0 0 {U_IN!r})) (1 (0 0 {U_IN!r}))); value uniform (0 0 {U_IN!r}); }}
    outlet {{ type zeroGradient; }}
}}
""")
    write(case / "0" / "p", "volScalarField", "p", f"""
dimensions [0 2 -2 0 0 0 0]; internalField uniform 0;
boundaryField {{ {cyclic} inlet {{ type fixedFluxPressure; }} outlet {{ type fixedValue; value uniform 0; }} }}
""")
    spacing = w / 7
    # With the box ending at the outlet, LAMMPS rebuilds its lists at every DEM step, and so drops a fine in the
    # DEM step after it crosses the box's top: the bridge meets it as a grain LAMMPS lost, not as one outside the
    # mesh.
    neighbour_lists = "delay 0" if lammps_top > HEIGHT else "delay 0 every 1 check no"
    (case / "in.lammps").write_text(f"""units           si
atom_style      sphere
atom_modify     map array
boundary        p p f
newton          off
comm_modify     vel yes
region          box block 0 {w!r} 0 {w!r} 0 {lammps_top!r} units box
create_box      2 box
lattice         custom 1e-4 a1 {spacing / 1e-4!r} 0 0 a2 0 {spacing / 1e-4!r} 0 a3 0 0 4.2 basis 0.5 0.5 0.5
region          bed block 0 {w!r} 0 {w!r} 0 0.42e-3 units box
create_atoms    1 region bed
region          fines block 0 {w!r} 0 {w!r} 8.0e-3 8.4e-3 units box
create_atoms    2 region fines
set             type 1 diameter {D_COARSE!r}
set             type 2 diameter {D_FINE!r}
set             type * density {RHO_P!r}
velocity        all set 0 0 0
pair_style      gran/hooke/history 5 1.4286 1e5 5e4 0.4 1
pair_coeff      * *
neighbor        1e-4 bin
neigh_modify    {neighbour_lists}
timestep        2e-6
fix             integrate all nve/sphere
fix             weight all gravity {G!r} vector 0 0 -1
fix             floor all wall/gran hooke/history 5 1.4286 1e5 5e4 0.4 1 zplane 0.0 NULL
region          feed block 0 {w!r} 0 {w!r} 5e-3 6e-3 units box
fix             feed all pour {POURED} 1 4767 region feed diam one {D_COARSE!r} dens {RHO_P!r} {RHO_P!r} vol 0.04 100 vel 0 0 0 0 0
fix             fluid all fluid/drag
thermo_style    custom step atoms
thermo          100000
# the fix's force on the poured grains (tags above the bed's and the fines') at the end of every CFD step
dump            poured all custom 100 dump.poured id f_fluid[1] f_fluid[2] f_fluid[3]
dump_modify     poured thresh id > {2 * PER_LAYER} format float %.17g
""")
    run(["blockMesh"], case)


@pytest.fixture(scope="module", params=["above the outlet", "at the outlet"])
def column(tmp_path_factory, request):
    """The column run with LAMMPS's box reaching 2 mm above the outlet, or ending at it."""
    case = tmp_path_factory.mktemp("turnover") / "column"
    column_case(case, HEIGHT + 2e-3 if request.param == "above the outlet" else HEIGHT)
    _, log = run(["sediFoamRs"], case, timeout=900)
    # the way out: the bridge deleted the fines from LAMMPS, or LAMMPS dropped them itself
    deleted = re.findall(r"^Deleted (\d+) atoms", (case / "log.lammps").read_text(), flags=re.M)
    assert (len(deleted) > 0) == (request.param == "above the outlet"), deleted
    table = particle_table(case)
    rows = np.loadtxt(case / "postProcessing" / "outflow" / "0" / "outflow.dat", ndmin=2)
    return case, log, table, rows


def test_the_count_follows_what_came_and_went_at_every_step(column):
    """Step by step, the grains coupled (particles.dat) are those of the step before, less those the outflow
    table lists as gone at this step, plus new tags above the largest before (fix pour's): nothing else appears or
    vanishes. What the log reports created and left adds up to the change of the count, and the last count is
    LAMMPS's."""
    case, log, table, left = column
    times = np.unique(table["time"])
    assert len(times) == round(END / DT)
    tags = [set(table["tag"][table["time"] == t].astype(int)) for t in times]
    assert len(tags[0]) == 2 * PER_LAYER
    created = 0
    for k in range(1, len(times)):
        gone = set(left[np.isclose(left[:, 0], times[k], rtol=0, atol=1e-9), 1].astype(int))
        new = tags[k] - tags[k - 1]
        assert tags[k - 1] - tags[k] == gone, (times[k], tags[k - 1] - tags[k], gone)
        created += len(new)
    assert created == POURED, created
    reported_created = sum(int(n) for n in re.findall(r"LAMMPS created (\d+) grains", log))
    reported_left = sum(int(n) for n in re.findall(r": (\d+) left through outletPatches \(outlet\)", log))
    assert (reported_created, reported_left) == (POURED, len(left)), (reported_created, reported_left, len(left))
    final = len(tags[-1])
    assert final == 2 * PER_LAYER + POURED - len(left)
    atoms = [int(a) for a in re.findall(r"^\s*\d+\s+(\d+)\s*$", (case / "log.lammps").read_text(), flags=re.M)]
    assert atoms[-1] == final, (atoms[-1], final)


def test_the_fines_leave_through_the_outlet_and_the_coarse_grains_stay(column):
    """Every fine has left by the end and no coarse grain has; each left from the cells on the outlet (its last
    coupled height within the top cell layer), at the fluid's velocity less its terminal slip: w_t from the
    independent drag script, where Syamlal-O'Brien's drag balances the buoyant weight, the rise
    within 3% of w_t of U_f - w_t over the fines' way up through the clear fluid."""
    _, _, table, left = column
    first = table["time"] == 0
    fines = set(table["tag"][first & np.isclose(table["d"], D_FINE)].astype(int))
    assert len(fines) == PER_LAYER
    assert set(left[:, 1].astype(int)) == fines and np.allclose(left[:, 2], D_FINE)
    top_layer = HEIGHT - HEIGHT / CELLS[2]
    for tag in fines:
        mine = table["tag"] == tag
        assert table["z"][mine][-1] > top_layer, (tag, table["z"][mine][-1])
    drag = reference_drag()
    weight = (RHO_P - RHO_F) * G * np.pi * D_FINE ** 3 / 6

    def terminal(epsf):
        lo, hi = 1e-6, 0.1  # the drag grows with the slip: bisect for drag = weight
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if drag(D_FINE, epsf, mid) < weight else (lo, mid)
        return 0.5 * (lo + hi)

    fine_rows = np.isin(table["tag"], list(fines)) & (table["z"] > 9.5e-3) & (table["z"] < 11e-3)
    assert fine_rows.sum() > 1000
    worst = 0.0
    for epsf, uf, vz in zip(table["epsf"][fine_rows], table["Ufz"][fine_rows], table["vz"][fine_rows]):
        w_t = terminal(epsf)
        worst = max(worst, abs((uf - vz) / w_t - 1))
    print(f"fines' slip against the terminal velocity: at most {worst:.2%} off")
    assert worst < 0.03


def test_poured_grains_feel_the_drag_from_their_first_coupling(column):
    """A poured grain feels no fluid force in the CFD step LAMMPS creates it in (fix fluid/drag's per-atom force,
    dumped at the end of each CFD step, is zero there), the bridge couples it at the next step's start, the
    step's end time of its creation (its first row in particles.dat), and its drag there is the law's at its slip
    and fluid fraction (the independent script, to 1e-9)."""
    case, _, table, _ = column
    first = table["time"] == 0
    drag = reference_drag()
    initial = set(table["tag"][first].astype(int))
    dumped = {}
    for block in (case / "dump.poured").read_text().split("ITEM: TIMESTEP\n")[1:]:
        lines = block.splitlines()
        atoms = lines[lines.index("ITEM: ATOMS id f_fluid[1] f_fluid[2] f_fluid[3]") + 1:]
        for a in atoms:
            dumped.setdefault(int(a.split()[0]), (int(lines[0]), [float(x) for x in a.split()[1:]]))
    checked = 0
    for tag in sorted(set(table["tag"].astype(int)) - initial):
        step, force = dumped[tag]  # its first dump: the end of the CFD step LAMMPS created it in
        assert force == [0.0, 0.0, 0.0], (tag, step, force)
        row = np.flatnonzero(table["tag"] == tag)[0]
        assert abs(table["time"][row] - step * 2e-6) < 1e-9, (tag, table["time"][row], step)
        slip = np.array([table[f"Uf{c}"][row] - table[f"v{c}"][row] for c in "xyz"])
        expected = drag(table["d"][row], table["epsf"][row], np.linalg.norm(slip))
        assert abs(np.linalg.norm([table[f"Fd{c}"][row] for c in "xyz"]) - expected) <= 1e-9 * expected, tag
        assert expected > 0
        checked += 1
    assert checked == POURED
