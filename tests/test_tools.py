"""tools/hexbed.py, the bed of the paper's cases: hexagonal close-packed layers that tile the periodic box."""
import math
import subprocess

import numpy as np

from conftest import TOP


def test_hexagonal_bed_is_close_packed_and_periodic(tmp_path):
    d, rows, per_row, layers = 2.7e-4, 8, 4, 5
    out = tmp_path / "bed.data"
    subprocess.run(["/usr/bin/python3", str(TOP / "tools" / "hexbed.py"), "--d", str(d), "--rows", str(rows),
                    "--per-row", str(per_row), "--layers", str(layers), "--fixed", "2", "--height", "0.01",
                    "--out", str(out)], check=True, capture_output=True)
    lines = out.read_text().splitlines()
    assert f"{rows * per_row * layers} atoms" in lines
    atoms = np.array([line.split() for line in lines[lines.index("Atoms # sphere") + 2:]], dtype=float)
    assert len(atoms) == rows * per_row * layers
    types, x = atoms[:, 1], atoms[:, 4:7]
    assert np.sum(types == 2) == 2 * rows * per_row, "the two lowest layers are type 2"
    assert np.allclose(np.sort(np.unique(np.round(x[:, 1] / d, 9)))[:2], [0.5, 0.5 + math.sqrt(2 / 3)])
    box = np.array([rows * math.sqrt(3) / 2 * d, np.inf, per_row * d])
    r = x[:, None, :] - x[None, :, :]
    r[..., [0, 2]] -= box[[0, 2]] * np.round(r[..., [0, 2]] / box[[0, 2]])
    dist = np.sqrt((r ** 2).sum(-1)) + np.eye(len(x)) * 9
    assert dist.min() > d * (1 - 1e-12), "no two grains overlap, across the periodic sides too"
    contacts = (dist < d * (1 + 1e-9)).sum(1)
    layer = np.round((x[:, 1] / d - 0.5) / math.sqrt(2 / 3)).astype(int)
    assert np.all(contacts[(layer > 0) & (layer < layers - 1)] == 12), "close packing: 12 touching neighbours"
    assert np.all(contacts[layer == 0] == 9), "6 in the layer and 3 above"
