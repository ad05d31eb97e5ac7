"""tools/hexbed.py, the bed of the paper's cases: hexagonal close-packed layers that tile the periodic box; and
tools/layer-field.py, the layer means of a decomposed run's OpenFOAM fields."""
import math
import subprocess

import h5py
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


FOAM_HEADER = """FoamFile
{{
    version     2.0;
    format      {fmt};
    class       volScalarField;
    arch        "LSB;label=32;scalar=64";
    location    "{time}";
    object      nut;
}}

dimensions      [0 2 -1 0 0 0 0];

internalField   nonuniform List<scalar>
{n}
("""


def write_nut(path, values, binary):
    """An OpenFOAM volScalarField as OpenFOAM writes it, binary or ascii."""
    head = FOAM_HEADER.format(fmt="binary" if binary else "ascii", time=path.parent.name, n=len(values)).encode()
    body = values.astype("<f8").tobytes() if binary else "\n".join(f"{v:.17g}" for v in values).encode() + b"\n"
    tail = b")\n;\n\nboundaryField\n{\n    bottom { type zeroGradient; }\n}\n"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(head + body + tail)


def test_layer_field_averages_a_decomposed_runs_field_by_layer(tmp_path):
    """Two ranks' cells (rank 0 the lower half, its cells shuffled; a binary rank and an ascii one; both uniform
    at t = 0, as OpenFOAM writes its initial fields), nut = (1 + y / 1 mm) (c + s_k (y / 1 mm) sin wt) (1 + 0.1
    (v / 1 mm^3 - 3)) over periods k = 0-2 with s_k = 0.1 (1 + k) and cell volumes v of 1-4 mm^3 across a layer:
    every layer's volume-weighted mean is the closed form, and over periods 1-2 the ratio at the crests t/T = 0.25
    and 0.75 at height y is (c + s y) / (c - s y), s = 0.25, the mean of s_1 and s_2."""
    T, layers, across, c = 5.0, 6, 4, 2.0
    y = np.repeat((np.arange(layers) + 0.5) * 1e-3, across)
    volume = np.tile([1.0, 2.0, 3.0, 4.0], layers) * 1e-9
    order = [np.random.default_rng(1).permutation(12), 12 + np.arange(12)]  # rank 0's cells, rank 1's
    snapshots = tmp_path / "postProcessing" / "snapshots" / "0"
    snapshots.mkdir(parents=True)
    with h5py.File(snapshots / "snapshots.h5", "w") as f:
        cells = np.concatenate(order)
        f["mesh/centre"] = np.column_stack([np.zeros(24), y[cells], np.zeros(24)])
        f["mesh/volume"] = volume[cells]
    for rank, cells in enumerate(order):
        owner = tmp_path / f"processor{rank}" / "constant" / "polyMesh" / "owner"
        owner.parent.mkdir(parents=True)
        owner.write_text(f'FoamFile\n{{\n    class labelList;\n    note "nPoints:0 nCells:{len(cells)} nFaces:0";\n}}\n')
        zero = tmp_path / f"processor{rank}" / "0" / "nut"
        zero.parent.mkdir(parents=True)
        zero.write_text(FOAM_HEADER.format(fmt="ascii", time="0", n=0).split("internalField")[0]
                        + "internalField   uniform 2;\n\nboundaryField\n{\n}\n")
    amplitude = lambda t: 0.1 * (1 + np.ceil(t / T - 1e-6) - 1)  # noqa: E731  s_k of t's period k
    times = np.arange(1, 61) * T / 20  # three periods, 20 writes each
    for t in times:
        for rank, cells in enumerate(order):
            v, h = volume[cells] / 1e-9, y[cells] / 1e-3
            nut = (1 + h) * (c + amplitude(t) * h * math.sin(2 * math.pi * t / T)) * (1 + 0.1 * (v - 3))
            write_nut(tmp_path / f"processor{rank}" / f"{t:g}" / "nut", nut, binary=rank == 0)
    out = tmp_path / "nut.dat"
    run = subprocess.run(["/usr/bin/python3", str(TOP / "tools" / "layer-field.py"), str(tmp_path), "nut", "--y0",
                          "1e-3", "--out", str(out), "--from", "0", "--to", "15"], check=True, capture_output=True,
                         text=True)
    table = np.loadtxt(out)
    assert table.shape == ((len(times) + 1) * layers, 4)
    t, height, above, mean = table.T
    assert np.allclose(above, height - 1e-3, rtol=0, atol=1e-15)
    h = height / 1e-3
    expected = np.where(t == 0, 2.0, (1 + h) * (c + amplitude(t) * h * np.sin(2 * np.pi * t / T)))
    assert np.allclose(mean, expected, rtol=1e-9, atol=0)  # %.10e; the plain means would be 5% lower
    run = subprocess.run(["/usr/bin/python3", str(TOP / "tools" / "layer-field.py"), str(tmp_path), "nut", "--y0",
                          "1e-3", "--out", str(out), "--from", "4.75", "--to", "15", "--heights=-0.5,3.5"],
                         check=True, capture_output=True, text=True)
    assert "over periods 1-2 (t = 5-15 s) at y - y0 (mm): -0.50 3.50" in run.stdout, run.stdout
    ratios = [float(line.rsplit("ratio ", 1)[1]) for line in run.stdout.splitlines() if "ratio" in line]
    s = 0.25
    assert np.allclose(ratios, [(c + s * 0.5) / (c - s * 0.5), (c + s * 4.5) / (c - s * 4.5)], rtol=1e-3)
