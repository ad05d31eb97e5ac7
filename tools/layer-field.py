#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Horizontal layer means of any of a decomposed run's OpenFOAM fields (nut, k, omega, ...: those the snapshot
files do not hold) at its write times, and their phase averages at given heights above the bed top: what the
turbulence closure does over the wave's period.

The cells are those of the run's snapshot file (postProcessing/snapshots/<first start>/snapshots.h5, its mesh: the
ranks' cells in rank order, each rank's in its own order, as processor<r>/<time>/FIELD holds them); a layer is the
cells of one centre height, its mean volume-weighted. y0, the initial bed top, is read from sedi-post's
RUN/post/layers.dat header (or --y0).

Usage: tools/layer-field.py RUN FIELD [--component I] [--from T0] [--to T1] [--heights MM,...] [--period T]
                            [--crests PHASES] [--y0 M] [--out FILE]

Writes FILE (default RUN/post/layers_FIELD.dat): t, y, y - y0 and the layer mean, one row per layer and write
time in [T0, T1]. With --heights, prints the phase averages (over the whole periods in [T0, T1], one bin per write
interval) at the layers nearest those heights above y0 (mm), and at each height the values at the free stream's
onshore and offshore crests (--crests) and their ratio: about 1 where the closure's eddy viscosity is the same
under both crests, u_on / |u_off| (1.52 for the paper's waves) where it follows the free stream quasi-steadily.
"""
import argparse
import glob
import os
import re
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from foam_files import read_field  # noqa: E402


def fail(message):
    sys.exit(f"layer-field: {message}")


def snapshot_mesh(run):
    """(cell centre heights y, volumes) of the run's first snapshot file's mesh."""
    files = sorted(glob.glob(os.path.join(run, "postProcessing", "snapshots", "*", "snapshots.h5")),
                   key=lambda p: float(os.path.basename(os.path.dirname(p))))
    if not files:
        fail(f"{run}/postProcessing/snapshots/*/snapshots.h5: no snapshot file, whose mesh gives the cells")
    with h5py.File(files[0], "r", locking=False) as f:
        if "mesh" not in f:
            fail(f"{files[0]}: no mesh group")
        return f["mesh/centre"][:, 1], f["mesh/volume"][:]


def bed_top(run, given):
    if given is not None:
        return given
    path = os.path.join(run, "post", "layers.dat")
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                m = re.match(r"# y0 ([-+0-9.eE]+) m", line)
                if m:
                    return float(m.group(1))
    fail(f"{path}: no '# y0 ... m' line (run sedi-post layers first, or give --y0)")


def write_times(run, lo, hi):
    names = [os.path.basename(p) for p in glob.glob(os.path.join(run, "processor0", "*"))]
    times = sorted((float(n), n) for n in names if re.fullmatch(r"[-+0-9.eE]+", n))
    return [(t, n) for t, n in times if lo - 1e-9 <= t <= hi + 1e-9]


def layer_means(run, name, field, component, y, volume):
    """The field at write time `name`: every rank's cells in rank order, then its volume-weighted layer means."""
    ranks = sorted(glob.glob(os.path.join(run, "processor*")), key=lambda p: int(p.rsplit("processor", 1)[1]))
    parts = []
    for rank in ranks:
        path = os.path.join(rank, name, field)
        if not os.path.exists(path):
            fail(f"{path}: missing (the field is written at every write time of a run that has it)")
        values = read_field(path)
        if component >= values.shape[1]:
            fail(f"{path}: component {component} of a field of {values.shape[1]}")
        parts.append(values[:, component])
    cells = np.concatenate(parts) if all(len(p) > 1 for p in parts) else None
    if cells is None or len(cells) != len(y):
        fail(f"{run}/processor*/{name}/{field}: {sum(len(p) for p in parts)} values for the snapshot mesh's "
             f"{len(y)} cells (a uniform field, or another decomposition)")
    heights, layer = np.unique(np.round(y, 12), return_inverse=True)
    weight = np.bincount(layer, volume)
    return heights, np.bincount(layer, volume * cells) / weight


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run")
    ap.add_argument("field")
    ap.add_argument("--component", type=int, default=0, help="of a vector field (default 0, x)")
    ap.add_argument("--from", dest="lo", type=float, default=-np.inf, help="first write time (s)")
    ap.add_argument("--to", dest="hi", type=float, default=np.inf, help="last write time (s)")
    ap.add_argument("--heights", help="mm above y0 at which to print the phase averages, comma-separated")
    ap.add_argument("--period", type=float, default=5.0, help="the wave's period (s, default 5)")
    ap.add_argument("--crests", type=lambda v: [float(x) for x in v.split(",")], default=[0.25, 0.75],
                    help="the onshore and offshore crests' phases t/T whose values --heights compares "
                         "(default 0.25,0.75: the paper's waves, u1 sin wt - u2 cos 2wt)")
    ap.add_argument("--y0", type=float, help="the initial bed top (m; default from RUN/post/layers.dat)")
    ap.add_argument("--out", help="the table (default RUN/post/layers_FIELD.dat)")
    a = ap.parse_args()
    y, volume = snapshot_mesh(a.run)
    y0 = bed_top(a.run, a.y0)
    times = write_times(a.run, a.lo, a.hi)
    if not times:
        fail(f"{a.run}/processor0: no write time in [{a.lo:g}, {a.hi:g}] s")
    rows = []
    for t, name in times:
        heights, means = layer_means(a.run, name, a.field, a.component, y, volume)
        rows.append(means)
    means = np.array(rows)
    t = np.array([t for t, _ in times])
    out = a.out or os.path.join(a.run, "post", f"layers_{a.field}.dat")
    os.makedirs(os.path.dirname(os.path.abspath(out)), exist_ok=True)
    table = np.column_stack([np.repeat(t, len(heights)), np.tile(heights, len(t)), np.tile(heights - y0, len(t)),
                             means.ravel()])
    np.savetxt(out, table, fmt="%.10e", header=f"tools/layer-field.py {a.run} {a.field} (component {a.component}): "
               f"volume-weighted layer means; y0 {y0:.6e} m\nt y y_rel {a.field}")
    print(f"layer-field: {out}: {len(t)} write times of {len(heights)} layers")
    if not a.heights:
        return
    # the whole periods in the range, one phase bin per write interval
    first, last = np.ceil(t[0] / a.period - 1e-9), np.floor(t[-1] / a.period + 1e-9)
    keep = (t > first * a.period + 1e-9) & (t <= last * a.period + 1e-9)
    if last <= first or keep.sum() < 2:
        fail(f"--heights: the write times {t[0]:g}-{t[-1]:g} s hold no whole period of {a.period:g} s")
    bins = int(round(a.period / np.median(np.diff(t))))
    phase_bin = np.round((t[keep] % a.period) / a.period * bins).astype(int) % bins
    used = np.unique(phase_bin)
    layers = [int(np.argmin(np.abs(heights - y0 - 1e-3 * float(h)))) for h in a.heights.split(",")]
    averaged = np.array([means[keep][phase_bin == b].mean(axis=0) for b in used])[:, layers]
    print(f"# phase averages over periods {int(first)}-{int(last) - 1} (t = {first * a.period:g}-"
          f"{last * a.period:g} s) at y - y0 (mm): " + " ".join(f"{1e3 * (heights[k] - y0):.2f}" for k in layers))
    for b, row in zip(used, averaged):
        print(f"{b / bins:.3f} " + " ".join(f"{v:.5e}" for v in row))
    # the free stream's onshore and offshore crests (u1 sin wt - u2 cos 2wt: t/T = 0.25 and 0.75)
    at = [int(np.argmin(np.abs(used / bins - c))) for c in a.crests]
    for k, h in enumerate(layers):
        on, off = averaged[at[0], k], averaged[at[1], k]
        print(f"# y - y0 = {1e3 * (heights[h] - y0):.2f} mm: {on:.5e} at t/T = {used[at[0]] / bins:.3f}, "
              f"{off:.5e} at t/T = {used[at[1]] / bins:.3f}, ratio {on / off:.3f}")

if __name__ == "__main__":
    main()
