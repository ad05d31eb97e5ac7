"""The HDF5 snapshot file of a coupled run (postProcessing/snapshots/0/snapshots.h5 and its XDMF sidecar), from
the shipped settling case on 1 and 2 ranks: what it holds against the run's other outputs, the averaging's
conservation in it, and ParaView (Debian's pvbatch) opening it."""
import subprocess

import h5py
import numpy as np
import pytest

from conftest import case_env, particle_table

SNAPSHOTS = "postProcessing/snapshots/0/snapshots.h5"
BOX = np.array([4e-3, 8e-3, 4e-3])


def snapshot_file(case):
    return h5py.File(case / SNAPSHOTS, "r")


@pytest.fixture(params=["serial", "parallel"])
def case(request, settling_serial, settling_parallel):
    return settling_serial if request.param == "serial" else settling_parallel[0]


def test_snapshots_at_the_write_times_hold_the_grains_of_the_particle_table(case):
    table = particle_table(case)
    with snapshot_file(case) as f:
        times = [f["snapshots"][k].attrs["time"] for k in sorted(f["snapshots"])]
        assert np.allclose(times, [0.01, 0.02, 0.03], rtol=0, atol=1e-12)
        for k in ["000000", "000001"]:
            s = f["snapshots"][k]
            t = s.attrs["time"]
            p = s["particles"]
            assert list(p["tag"][:]) == [1, 2, 3, 4]
            # the state at the write time is the one coupled at the start of the next step (the table's row at t)
            rows = np.isclose(table["time"], t, rtol=0, atol=1e-9)
            assert rows.sum() == 4
            assert np.array_equal(p["x"][:], np.column_stack([table[c][rows] for c in "xyz"]))
            assert np.array_equal(p["v"][:], np.column_stack([table[c][rows] for c in ("vx", "vy", "vz")]))
            # the fluid force is the one held over the step that ended at t (coupled at t - deltaT)
            held = np.isclose(table["time"], t - 1e-4, rtol=0, atol=1e-9)
            assert np.array_equal(p["fluid_force"][:], np.column_stack([table[c][held] for c in ("Fx", "Fy", "Fz")]))
            assert np.allclose(p["d"][:], table["d"][rows], rtol=1e-15)
            assert np.allclose(p["density"][:], table["rho"][rows], rtol=1e-12)


def test_solid_fraction_in_the_file_integrates_to_the_grains_volume(case):
    with snapshot_file(case) as f:
        volume = f["mesh/volume"][:]
        assert len(volume) == 1024 and abs(volume.sum() / BOX.prod() - 1) < 1e-12
        for k in f["snapshots"]:
            s = f["snapshots"][k]
            grains = (np.pi / 6 * s["particles/d"][:] ** 3).sum()
            assert abs((s["fluid/eps_s"][:] * volume).sum() / grains - 1) < 1e-10


def test_two_ranks_write_the_whole_mesh_once(settling_serial, settling_parallel):
    with snapshot_file(settling_serial) as a, snapshot_file(settling_parallel[0]) as b:
        # the centres to 1e-12 m (decomposePar's processor meshes compute them again: round-off differs)
        ca, cb = np.round(a["mesh/centre"][:], 12), np.round(b["mesh/centre"][:], 12)
        oa, ob = np.lexsort(ca.T), np.lexsort(cb.T)
        assert np.array_equal(ca[oa], cb[ob]), "the cells of the two ranks, each once"
        ea, eb = a["snapshots/000002/fluid/eps_s"][:][oa], b["snapshots/000002/fluid/eps_s"][:][ob]
        assert np.abs(ea - eb).max() < 1e-9


PARAVIEW = """
import sys
from paraview.simple import XDMFReader, CellSize, servermanager
reader = XDMFReader(FileNames=[sys.argv[1]])
reader.UpdatePipelineInformation()
print("times", *reader.TimestepValues)
sizes = CellSize(Input=reader)
sizes.UpdatePipeline(reader.TimestepValues[-1])
data = servermanager.Fetch(sizes)
for i in range(data.GetNumberOfBlocks()):
    block = data.GetBlock(i)
    names = [block.GetCellData().GetArrayName(k) for k in range(block.GetCellData().GetNumberOfArrays())]
    names += [block.GetPointData().GetArrayName(k) for k in range(block.GetPointData().GetNumberOfArrays())]
    print("block", i, block.GetNumberOfPoints(), block.GetNumberOfCells(), *names)
    if block.GetNumberOfCells() > 100:
        volume = block.GetCellData().GetArray("Volume")
        print("volumes", *[volume.GetValue(c) for c in range(block.GetNumberOfCells())])
"""


def test_paraview_opens_the_xdmf_file_with_both_grids(case, tmp_path):
    script = tmp_path / "open.py"
    script.write_text(PARAVIEW)
    out = subprocess.run(["pvbatch", str(script), str(case / SNAPSHOTS.replace(".h5", ".xmf"))], env=case_env(),
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300).stdout
    lines = {line.split()[0] + (line.split()[1] if line.startswith("block") else ""): line.split()
             for line in out.splitlines() if line.split() and line.split()[0] in ("times", "block", "volumes")}
    assert np.allclose([float(t) for t in lines["times"][1:]], [0.01, 0.02, 0.03]), out[-3000:]
    particles, fluid = lines["block0"], lines["block1"]
    assert particles[2:4] == ["4", "4"] and {"tag", "d", "v", "fluid_force", "contacts"} <= set(particles)
    assert fluid[3] == "1024" and {"eps_s", "U", "Us", "p"} <= set(fluid)
    # the hexahedra, in the vertex order ParaView reads, have the mesh's cell volumes
    with snapshot_file(case) as f:
        volume = f["mesh/volume"][:]
    assert np.allclose(np.array(lines["volumes"][1:], float), volume, rtol=1e-9)
