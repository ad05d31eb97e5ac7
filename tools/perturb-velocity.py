#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Seed a sheet-flow case's initial velocity with perturbations, so that its LES develops turbulence instead of
staying a laminar Stokes layer (an unperturbed, uniform field never trips). On top of the uniform start U0, or
of a precursor's boundary layer (--base: a fluid-only column run's horizontally uniform profile u_x(y) at one of
its times, so that the seed meets a sheared layer instead of a uniform stream with no shear to feed it), it adds, above the bed top y_b, streamwise streaks and spanwise-alternating vertical and lateral motions of the
near-wall kind (after de Villiers' perturbU for channel flows) plus random noise, with the envelope
g(eta) = eta exp((1 - eta^2) / 2), eta = (y - y_b) / delta (peak 1 at one delta above the bed, zero in the bed):

    u' = A g [cos(2 pi n_z z / L_z) + r_x / 3],  v' = A g [sin(2 pi n_x x / L_x) sin(2 pi n_z z / L_z) / 2 + r_y / 3],
    w' = A g [sin(2 pi n_x x / L_x) + r_z / 3],   r uniform in [-1, 1] (seeded: the same field every time)

with n_x, n_z the number of waves of about 4 delta across the box. The pressure equation of the first step makes
the field solenoidal. Reads the cell centres (0/C, ascii: `postProcess -func writeCellCentres -time 0` with
writeFormat ascii) and rewrites 0/U's internal field (ascii), keeping its boundary conditions.

Usage: tools/perturb-velocity.py CASE_DIR --bed-top Y_B --amplitude A --delta DELTA --length LX LZ [--seed S]
                                 [--base COLUMN_RUN TIME]
"""
import argparse
import math
import os
import re
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from foam_files import read_field  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("case")
    p.add_argument("--bed-top", type=float, required=True, help="y_b (m): no perturbation below it")
    p.add_argument("--amplitude", type=float, required=True, help="A (m/s)")
    p.add_argument("--delta", type=float, required=True, help="the envelope's height scale delta (m)")
    p.add_argument("--length", type=float, nargs=2, required=True, metavar=("LX", "LZ"), help="box (m)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--base", nargs=2, metavar=("COLUMN_RUN", "TIME"),
                   help="start from the profile u_x(y) of a column run (ascii COLUMN_RUN/0/C and COLUMN_RUN/TIME/U, "
                        "one cell across) instead of the uniform U0")
    a = p.parse_args()
    c = read_field(os.path.join(a.case, "0", "C"))
    if c.shape[1] != 3 or len(c) == 1:
        raise SystemExit(f"perturb-velocity: {a.case}/0/C is not a list of cell centres")
    u_file = os.path.join(a.case, "0", "U")
    text = open(u_file).read()
    m = re.search(r"internalField\s+uniform\s+\(([^)]*)\)\s*;", text)
    if not m:
        raise SystemExit(f"perturb-velocity: {u_file}: internalField is not uniform (perturbed already?)")
    u0 = np.array(m.group(1).split(), dtype=float)
    if a.base:
        u0 = base_profile(*a.base, c[:, 1])
    eta = np.clip((c[:, 1] - a.bed_top) / a.delta, 0.0, None)
    g = eta * np.exp((1 - eta**2) / 2)
    lx, lz = a.length
    nx, nz = max(1, round(lx / (4 * a.delta))), max(1, round(lz / (4 * a.delta)))
    sx, sz = np.sin(2 * math.pi * nx * c[:, 0] / lx), 2 * math.pi * nz * c[:, 2] / lz
    r = np.random.default_rng(a.seed).uniform(-1.0, 1.0, size=c.shape) / 3
    du = a.amplitude * g[:, None] * np.column_stack(
        [np.cos(sz) + r[:, 0], 0.5 * sx * np.sin(sz) + r[:, 1], sx + r[:, 2]])
    u = u0 + du
    body = "\n".join(f"({x:.9g} {y:.9g} {z:.9g})" for x, y, z in u)
    field = f"internalField   nonuniform List<vector>\n{len(u)}\n(\n{body}\n)\n;"
    open(u_file, "w").write(text[:m.start()] + field + text[m.end():])
    print(f"perturb-velocity: {len(u):,} cells, A = {a.amplitude:g} m/s up to about {3 * a.delta * 1e3:g} mm "
          f"above y_b = {a.bed_top * 1e3:.3g} mm, {nx} x {nz} waves"
          + (f", on {a.base[0]}'s profile at t = {a.base[1]} s" if a.base else ""))


def base_profile(run, time, y):
    """The column run's u_x at heights y (m): (len(y), 3) velocities (u_x(y), 0, 0), u_x interpolated linearly
    between the column's cell centres (the same mesh in y gives its values exactly)."""
    column_y = read_field(os.path.join(run, "0", "C"))[:, 1]
    u_path = os.path.join(run, time, "U")
    u = read_field(u_path)
    if len(u) != len(column_y) or u.shape[1] != 3:
        raise SystemExit(f"perturb-velocity: {u_path}: expected {len(column_y)} velocities, one per cell of "
                         f"{run}/0/C")
    order = np.argsort(column_y)
    if np.any(np.diff(column_y[order]) <= 0):
        raise SystemExit(f"perturb-velocity: {run} is not a column of one cell across: its cell centres repeat heights")
    base = np.zeros((len(y), 3))
    base[:, 0] = np.interp(y, column_y[order], u[order, 0])
    return base


if __name__ == "__main__":
    main()
