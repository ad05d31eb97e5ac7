"""The paper's meshes: blockMesh builds them, checkMesh passes them, and their size matches Table 1."""
import math
import re
import shutil

import pytest

from conftest import TOP, run

CASES = {  # name: (d, cells, Lx, Ly, Lz in m, streamwise and lateral cell sizes over d)
    "case1": (0.27e-3, 576000, 80 * math.sqrt(3) * 0.27e-3, 0.075, 80 * 0.27e-3, math.sqrt(3), 2),
    "case2": (0.46e-3, 324000, 60 * math.sqrt(3) * 0.46e-3, 0.075, 60 * 0.46e-3, math.sqrt(3), 2),
    # the reduced cases coarser across: their RANS flow is horizontally homogeneous (the cases' README.md)
    "case1-reduced": (0.27e-3, 1440, 12 * math.sqrt(3) * 0.27e-3, 0.075, 12 * 0.27e-3, 3 * math.sqrt(3), 6),
    "case2-reduced": (0.46e-3, 1440, 12 * math.sqrt(3) * 0.46e-3, 0.075, 12 * 0.46e-3, 3 * math.sqrt(3), 6),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_mesh_matches_the_paper(tmp_path, name):
    d, cells, lx, ly, lz, cell_x, cell_z = CASES[name]
    case = tmp_path / name
    shutil.copytree(TOP / "cases" / "settling", case)  # any case folder: only the mesh is made here
    run(["blockMesh", "-dict", str(TOP / "cases" / "meshes" / name / "blockMeshDict")], case)
    _, log = run(["checkMesh"], case)
    assert "Mesh OK." in log
    assert re.search(rf"cells:\s+{cells}\b", log)
    bb = re.search(r"Overall domain bounding box \(([^)]*)\) \(([^)]*)\)", log)
    hi = [float(v) for v in bb.group(2).split()]
    assert all(abs(a - b) < 1e-9 for a, b in zip(hi, (lx, ly, lz))), hi
    # whole cells of the given sizes across (of sqrt(3) d, a hexagonal layer's column, streamwise), 180 in y
    nx, nz = round(lx / (cell_x * d)), round(lz / (cell_z * d))
    assert nx * 180 * nz == cells
