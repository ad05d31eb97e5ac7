#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Horizontal layer means of any of a decomposed run's OpenFOAM fields (nut, k, omega, ...: those the snapshot
files do not hold) at its write times, and their phase averages at given heights above the initial bed top: what
the turbulence closure does over the wave's period.

The cells are those of the run's snapshot files (postProcessing/snapshots/<start>/snapshots.h5, their mesh: the
ranks' cells in rank order, each rank's in its own order, as processor<r>/<time>/FIELD holds them; every start's
file must hold the same mesh); each rank's cell count is checked against its processor<r>/constant/polyMesh/owner.
A layer is the cells of one centre height, its mean volume-weighted. y0, the initial bed top, is sedi-post's
(y - y_rel of RUN/post/layers.dat), or --y0.

Usage: tools/layer-field.py RUN FIELD [--component I] [--from T0] [--to T1] [--heights MM,...] [--period T]
                            [--crests PHASES] [--y0 M] [--out FILE]

Writes FILE (default RUN/post/layers_FIELD.dat): t, y, y - y0 and the layer mean, one row per layer and write
time in [T0, T1]. With --heights, prints the phase averages over the whole periods in [T0, T1] (k T < t <= (k + 1)
T, one bin per write interval) at the layers nearest those heights above y0 (mm), and at each height the values at
the free stream's onshore and offshore crests (--crests) and their ratio, onshore over |offshore|: about 1 where
the closure's eddy viscosity is the same under both crests, u_on / |u_off| (1.52 for the paper's waves) where it
follows the free stream quasi-steadily, as a log layer's nut = kappa u_* y does.
"""
import argparse
import glob
import os
import re
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import wave_bl  # noqa: E402
from foam_files import cell_count, read_field  # noqa: E402


def fail(message):
    sys.exit(f"layer-field: {message}")


def snapshot_mesh(run):
    """(cell centre heights y, volumes) of the run's snapshot files' mesh, the same in every start's file."""
    files = sorted(glob.glob(os.path.join(run, "postProcessing", "snapshots", "*", "snapshots.h5")))
    if not files:
        fail(f"{run}/postProcessing/snapshots/*/snapshots.h5: no snapshot file, whose mesh gives the cells")
    meshes = []
    for path in files:
        with h5py.File(path, "r", locking=False) as f:
            if "mesh/centre" not in f or "mesh/volume" not in f:
                fail(f"{path}: expected a mesh group with centre and volume")
            meshes.append((f["mesh/centre"][:, 1], f["mesh/volume"][:]))
    for path, (y, volume) in zip(files[1:], meshes[1:]):
        if not (np.array_equal(y, meshes[0][0]) and np.array_equal(volume, meshes[0][1])):
            fail(f"{path}: its mesh is not {files[0]}'s: the starts' cells differ, and the fields' order with them")
    return meshes[0]


def bed_top(run, given):
    """y0 (m): given, or sedi-post's, y - y_rel of RUN/post/layers.dat."""
    if given is not None:
        return given
    path = os.path.join(run, "post", "layers.dat")
    if not os.path.exists(path):
        fail(f"{path}: missing, which gives the initial bed top y0 (run sedi-post layers, or give --y0)")
    return wave_bl.read_layers(path)[-1]


def ranks_of(run, y):
    """The processor<r> folders in rank order and their cell counts, which must add up to the mesh's."""
    found = {}
    for path in glob.glob(os.path.join(run, "processor*")):
        m = re.fullmatch(r"processor(\d+)", os.path.basename(path))
        if m:
            found[int(m.group(1))] = path
    if not found or sorted(found) != list(range(len(found))):
        fail(f"{run}: expected processor0 ... processor<N-1> folders of a decomposed run, found ranks {sorted(found)}")
    ranks = [found[r] for r in range(len(found))]
    counts = []
    for rank in ranks:
        owner = os.path.join(rank, "constant", "polyMesh", "owner")
        try:
            counts.append(cell_count(owner))
        except (OSError, ValueError) as e:
            fail(str(e))
    if sum(counts) != len(y):
        fail(f"{run}/processor*/constant/polyMesh: {sum(counts)} cells ({counts}) for the snapshot mesh's {len(y)}")
    return ranks, counts


def write_times(rank0, lo, hi):
    names = [os.path.basename(p) for p in glob.glob(os.path.join(rank0, "*"))]
    times = sorted((float(n), n) for n in names if re.fullmatch(r"[-+]?[0-9.]+([eE][-+]?[0-9]+)?", n))
    return [(t, n) for t, n in times if lo - 1e-9 <= t <= hi + 1e-9]


def cell_values(ranks, counts, name, field, component):
    """The field at write time `name`, every rank's cells in rank order (a rank's uniform value on all of them)."""
    parts = []
    for rank, n in zip(ranks, counts):
        path = os.path.join(rank, name, field)
        if not os.path.exists(path):
            fail(f"{path}: missing: expected at every write time of processor0 (an incomplete write, or a field "
                 "the run does not write)")
        try:
            values = read_field(path)
        except ValueError as e:
            fail(str(e))
        if component >= values.shape[1]:
            fail(f"{path}: component {component} out of range: the field has {values.shape[1]}")
        if len(values) == 1 and n != 1:
            values = np.repeat(values, n, axis=0)  # uniform
        if len(values) != n:
            fail(f"{path}: {len(values)} values for the rank's {n} cells (its constant/polyMesh/owner)")
        parts.append(values[:, component])
    return np.concatenate(parts)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("run")
    ap.add_argument("field")
    ap.add_argument("--component", type=int, default=0, help="of a vector or tensor field (default 0, x)")
    ap.add_argument("--from", dest="lo", type=float, default=-np.inf, help="first write time (s)")
    ap.add_argument("--to", dest="hi", type=float, default=np.inf, help="last write time (s)")
    ap.add_argument("--heights", help="mm above y0 at which to print the phase averages, comma-separated")
    ap.add_argument("--period", type=float, default=wave_bl.PERIOD,
                    help=f"the wave's period (s, default {wave_bl.PERIOD:g}: the paper's)")
    ap.add_argument("--crests", default="0.25,0.75",
                    help="the onshore and offshore crests' phases t/T that --heights compares (default 0.25,0.75: "
                         "the paper's waves, u1 sin wt - u2 cos 2wt)")
    ap.add_argument("--y0", type=float, help="the initial bed top (m; default sedi-post's, from RUN/post/layers.dat)")
    ap.add_argument("--out", help="the table (default RUN/post/layers_FIELD.dat)")
    a = ap.parse_args()
    crests = [float(c) for c in a.crests.split(",")]
    if len(crests) != 2:
        fail(f"--crests {a.crests}: expected two phases t/T, the onshore crest's and the offshore one's")
    y, volume = snapshot_mesh(a.run)
    y0 = bed_top(a.run, a.y0)
    ranks, counts = ranks_of(a.run, y)
    times = write_times(ranks[0], a.lo, a.hi)
    if not times:
        fail(f"{ranks[0]}: no write time in [{a.lo:g}, {a.hi:g}] s")
    layer, heights, weight = wave_bl.layers_of(y, volume)
    means = np.array([np.bincount(layer, volume * cell_values(ranks, counts, name, a.field, a.component)) / weight
                      for _, name in times])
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
    # period p's samples are p T < t <= (p + 1) T: whole where the write times reach from its first to its last
    step, tol = float(np.median(np.diff(t))) if len(t) > 1 else a.period, 1e-6 * a.period
    k = wave_bl.period_index(t, a.period)
    whole = [int(p) for p in np.unique(k)
             if p >= 0 and t[0] <= p * a.period + step + tol and t[-1] >= (p + 1) * a.period - tol]
    if not whole:
        fail(f"--heights: the write times {t[0]:g}-{t[-1]:g} s hold no whole period of {a.period:g} s")
    keep = np.isin(k, whole)
    bins = int(round(a.period / step))
    phase = wave_bl.phase_bin(t[keep], bins, a.period)
    used = np.unique(phase)
    rows = [int(np.argmin(np.abs(heights - y0 - 1e-3 * float(h)))) for h in a.heights.split(",")]
    averaged = np.array([means[keep][phase == b].mean(axis=0) for b in used])[:, rows]
    print(f"# phase averages over periods {min(whole)}-{max(whole)} (t = {min(whole) * a.period:g}-"
          f"{(max(whole) + 1) * a.period:g} s) at y - y0 (mm): "
          + " ".join(f"{1e3 * (heights[r] - y0):.2f}" for r in rows))
    for b, row in zip(used, averaged):
        print(f"{b / bins:.3f} " + " ".join(f"{v:.5e}" for v in row))
    at = []
    for c in crests:
        gap = np.abs((used / bins - c + 0.5) % 1.0 - 0.5)
        if gap.min() > 0.5 / bins + 1e-9:
            fail(f"--crests: no phase bin at t/T = {c:g} (the nearest is {gap.min():.3f} away)")
        at.append(int(np.argmin(gap)))
    for j, r in enumerate(rows):
        on, off = averaged[at[0], j], averaged[at[1], j]
        print(f"# y - y0 = {1e3 * (heights[r] - y0):.2f} mm: {on:.5e} at t/T = {used[at[0]] / bins:.3f}, "
              f"{off:.5e} at t/T = {used[at[1]] / bins:.3f}, ratio {on / abs(off):.3f}")


if __name__ == "__main__":
    main()
