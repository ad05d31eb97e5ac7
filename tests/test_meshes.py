"""The paper's meshes: blockMesh builds them, checkMesh passes them, and their size matches Table 1."""
import math
import re
import shutil

import pytest

from conftest import TOP, run

CASES = {  # name: (d, cells, Lx, Ly, Lz) in m
    "case1": (0.27e-3, 576000, 80 * math.sqrt(3) * 0.27e-3, 0.075, 80 * 0.27e-3),
    "case2": (0.46e-3, 324000, 60 * math.sqrt(3) * 0.46e-3, 0.075, 60 * 0.46e-3),
    "case1-reduced": (0.27e-3, 12960, 12 * math.sqrt(3) * 0.27e-3, 0.075, 12 * 0.27e-3),
    "case2-reduced": (0.46e-3, 12960, 12 * math.sqrt(3) * 0.46e-3, 0.075, 12 * 0.46e-3),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_mesh_matches_the_paper(tmp_path, name):
    d, cells, lx, ly, lz = CASES[name]
    case = tmp_path / name
    shutil.copytree(TOP / "cases" / "settling", case)  # any case folder: only the mesh is made here
    run(["blockMesh", "-dict", str(TOP / "cases" / "meshes" / name / "blockMeshDict")], case)
    _, log = run(["checkMesh"], case)
    assert "Mesh OK." in log
    assert re.search(rf"cells:\s+{cells}\b", log)
    bb = re.search(r"Overall domain bounding box \(([^)]*)\) \(([^)]*)\)", log)
    hi = [float(v) for v in bb.group(2).split()]
    assert all(abs(a - b) < 1e-9 for a, b in zip(hi, (lx, ly, lz))), hi
    # streamwise cells of sqrt(3) d, lateral of 2 d
    nx, nz = round(lx / (math.sqrt(3) * d)), round(lz / (2 * d))
    assert nx * 180 * nz == cells
