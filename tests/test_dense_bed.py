"""A dense case: 4,410 grains (d = 0.2 mm) poured in water onto the floor of a 5.6 x 4 x 5.6 mm box, with contacts
and walls, Syamlal-O'Brien drag at the averaged eps_f, 0.4 s (the hindered settling is over by then), run for real
on 1 rank and on 2 ranks (OpenFOAM split along x, LAMMPS as it chooses). The two runs keep the same grains at every
step, and the beds they build agree."""
import glob

import h5py
import numpy as np
import pytest

from conftest import copy_case, mpirun, particle_table, run, set_entry

GRAINS = 21 * 10 * 21

SCRIPT = """units           si
atom_style      sphere
atom_modify     map array
boundary        f f f
newton          off
comm_modify     vel yes
region          box block 0 0.0056 0 0.004 0 0.0056 units box
create_box      1 box
lattice         sc 0.00025
region          cloud block 0.0001 0.0053 0.0015 0.0039 0.0001 0.0053 units box
create_atoms    1 region cloud
set             type 1 diameter 2e-4
set             type 1 density 2650
displace_atoms  all random 2e-5 2e-5 2e-5 4129 units box
velocity        all set 0 0 0
pair_style      gran/hooke/history 20 5.7143 9.0e4 4.5e4 0.4 1
pair_coeff      * *
neighbor        5e-5 bin
neigh_modify    delay 0
timestep        2e-6
fix             integrate all nve/sphere
fix             weight all gravity 9.81 vector 0 -1 0
fix             floor all wall/gran hooke/history 20 5.7143 9.0e4 4.5e4 0.4 1 yplane 0.0 0.004
fix             sidesx all wall/gran hooke/history 20 5.7143 9.0e4 4.5e4 0.4 1 xplane 0.0 0.0056
fix             sidesz all wall/gran hooke/history 20 5.7143 9.0e4 4.5e4 0.4 1 zplane 0.0 0.0056
fix             fluid all fluid/drag
compute         cn all contact/atom
dump            bed all custom 200000 bed.*.dump id x y z c_cn
thermo          25000
"""


def dense_case(path, n_ranks):
    case = path / "dense"
    import shutil
    from conftest import TOP
    shutil.copytree(TOP / "cases" / "settling", case)
    mesh = (case / "system" / "blockMeshDict").read_text()
    mesh = mesh.replace("(0 0 0) (4 0 0) (4 8 0) (0 8 0)\n    (0 0 4) (4 0 4) (4 8 4) (0 8 4)",
                        "(0 0 0) (5.6 0 0) (5.6 4 0) (0 4 0)\n    (0 0 5.6) (5.6 0 5.6) (5.6 4 5.6) (0 4 5.6)")
    mesh = mesh.replace("(8 16 8)", "(14 10 14)")
    (case / "system" / "blockMeshDict").write_text(mesh)
    set_entry(case / "system" / "controlDict", "endTime", "0.4")
    set_entry(case / "system" / "controlDict", "writeInterval", "4000")
    set_entry(case / "constant" / "cloudProperties", "dragModel", "SyamlalOBrien")
    # the table every 100 CFD steps (the bridge itself checks the count at every step, and stops if it is off)
    set_entry(case / "constant" / "cloudProperties", "trajectoryWriteInterval", "100")
    (case / "in.lammps").write_text(SCRIPT)
    run(["blockMesh"], case)
    if n_ranks > 1:
        run(["decomposePar"], case)
        run([*mpirun(n_ranks), "sediFoamRs", "-parallel"], case)
    else:
        run(["sediFoamRs"], case)
    return case


def summary(case):
    t = particle_table(case)
    times, counts = np.unique(np.round(t["time"], 9), return_counts=True)
    last = t["time"] == t["time"].max()
    dump = np.loadtxt(sorted(glob.glob(str(case / "bed.*.dump")))[-1], skiprows=9)
    dump = dump[np.argsort(dump[:, 0])]
    with h5py.File(case / "postProcessing" / "snapshots" / "0" / "snapshots.h5") as f:
        s = f["snapshots"][sorted(f["snapshots"])[-1]]
        snapshot = {"time": s.attrs["time"], "tag": s["particles/tag"][:], "x": s["particles/x"][:],
                    "contacts": s["particles/contacts"][:], "pairs": s["contacts/ids"][:],
                    "eps_s": s["fluid/eps_s"][:], "volume": f["mesh/volume"][:], "d": s["particles/d"][:]}
    return {"counts": counts, "steps": len(times), "height": t["y"][last].mean(), "cn": dump[:, 4].mean(),
            "eps_f_min": t["epsf"].min(), "dump": dump, "snapshot": snapshot}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    return summary(dense_case(tmp_path_factory.mktemp("dense1"), 1)), summary(dense_case(tmp_path_factory.mktemp("dense2"), 2))


def test_no_grain_lost_or_doubled(runs):
    for r in runs:
        assert r["steps"] == 40 and np.all(r["counts"] == GRAINS)


def test_snapshot_holds_the_bed_with_lammps_own_contact_counts(runs):
    """The snapshot at the end (t = 0.4 s): every grain, at the positions of LAMMPS's dump of the same step, with
    each grain's contacts counted as LAMMPS's compute contact/atom counts them; on 2 ranks the pairs that cross the
    ranks' border are each listed once. The averaged solid fraction in the file holds the grains' volume."""
    for r in runs:
        s, dump = r["snapshot"], r["dump"]
        assert abs(s["time"] - 0.4) < 1e-9
        assert np.array_equal(s["tag"], dump[:, 0].astype(int))
        assert np.allclose(s["x"], dump[:, 1:4], rtol=5e-6, atol=0)  # the dump prints 6 digits
        assert np.array_equal(s["contacts"], dump[:, 4].astype(int))
        pairs = np.sort(s["pairs"], axis=1)
        assert len(np.unique(pairs, axis=0)) == len(pairs) and 2 * len(pairs) == s["contacts"].sum()
        grains = (np.pi / 6 * s["d"] ** 3).sum()
        assert abs((s["eps_s"] * s["volume"]).sum() / grains - 1) < 1e-10


def test_one_and_two_ranks_build_the_same_bed(runs):
    serial, parallel = runs
    print(f"bed height {serial['height']:.4e} / {parallel['height']:.4e} m, "
          f"coordination {serial['cn']:.3f} / {parallel['cn']:.3f}")
    assert serial["height"] < 0.6e-3, "the grains, released from 1.5-3.9 mm, have built a bed on the floor"
    assert abs(parallel["height"] / serial["height"] - 1) < 0.02
    # Contacts make the two runs diverge chaotically (from round-off of the parallel solvers), so their beds are two
    # realisations: with 490 grains the mean coordination number of each scattered by about 1.5%, so with 4,410 by
    # about 0.5%, and their difference by about 0.7%: 2% is three of those.
    assert 3.0 < serial["cn"] < 4.5
    assert abs(parallel["cn"] / serial["cn"] - 1) < 0.02
    # The bed is dense enough for eps_f to fall well below 1, and stays above 1 - maxPossibleAlpha.
    assert 0.36 <= serial["eps_f_min"] < 0.7
