#!/usr/bin/python3
"""Write a LAMMPS data file (atom_style sphere) of a bed of hexagonal close-packed layers, the paper's bottom
layers: layers of the triangular lattice in the x-z plane (rows along z at spacing d, alternate rows shifted by
d/2, rows sqrt(3)/2 d apart in x), stacked ABC at sqrt(2/3) d, the first resting on the wall at y = 0. The box's x
and z lengths must be whole numbers of rows and of diameters (80 sqrt(3) d = 160 rows for the paper's Case 1); y
runs from 0 to the domain height. The lowest `--fixed` layers are atom type 2 (for fix freeze / a frozen group),
the rest type 1. With `--loose N`, N more grains (type 1) stand on a simple cubic lattice of spacing `--spacing`
d above the layers, each moved by up to a tenth of d at random: the start of a pour (tools/pour-bed.lammps lets
them fall and settle).

Usage: tools/hexbed.py --d 2.7e-4 --rows 160 --per-row 16 --layers 20 --fixed 3 --height 0.075 --out bed.data
       tools/hexbed.py --d 2.7e-4 --rows 24 --per-row 12 --layers 3 --fixed 3 --loose 4896 --height 0.075 --out start.data
"""
import argparse
import math
import random
import sys


def hex_bed(d, rows, per_row, layers):
    """Positions (x, y, z) of the bed's grains, layer by layer."""
    if rows % 2:
        raise SystemExit(f"hexbed: --rows {rows} must be even (alternate rows are shifted)")
    dx, dy = math.sqrt(3) / 2 * d, math.sqrt(2 / 3) * d
    shifts = [(0.0, 0.0), (dx / 3, d / 2), (2 * dx / 3, 0.0)]   # A, B, C: the hollows of the layer below
    lx, lz = rows * dx, per_row * d
    for k in range(layers):
        sx, sz = shifts[k % 3]
        for i in range(rows):
            for j in range(per_row):
                x = (i * dx + sx) % lx
                z = (j * d + (d / 2 if i % 2 else 0.0) + sz) % lz
                yield k, (x, d / 2 + k * dy, z)


def loose_grains(d, lx, lz, bottom, n, spacing, height, seed):
    """n positions on a cubic lattice of spacing `spacing` d from `bottom` up, jittered by up to d/10."""
    a = spacing * d
    nx, nz = int(lx // a), int(lz // a)
    if nx == 0 or nz == 0:
        raise SystemExit(f"hexbed: a lattice of spacing {a} m does not fit the box ({lx} x {lz} m)")
    rng = random.Random(seed)
    out = []
    for m in range(n):
        k, rest = divmod(m, nx * nz)
        i, j = divmod(rest, nz)
        y = bottom + d / 2 + k * a
        if y + d / 2 > height:
            raise SystemExit(f"hexbed: {n} loose grains need {y + d / 2} m, more than the domain's {height} m")
        jitter = lambda: rng.uniform(-0.1, 0.1) * d
        out.append(((i + 0.5) * lx / nx + jitter(), y + jitter(), (j + 0.5) * lz / nz + jitter()))
    return out


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--d", type=float, required=True, help="grain diameter (m)")
    p.add_argument("--rows", type=int, required=True, help="rows along x per layer (even); L_x = rows sqrt(3)/2 d")
    p.add_argument("--per-row", type=int, required=True, help="grains per row along z; L_z = per_row d")
    p.add_argument("--layers", type=int, required=True, help="number of layers")
    p.add_argument("--fixed", type=int, default=3, help="lowest layers of type 2, to be held fixed (default 3)")
    p.add_argument("--height", type=float, required=True, help="domain height (m), y from 0")
    p.add_argument("--density", type=float, default=2650.0, help="grain density (kg/m^3, default 2650)")
    p.add_argument("--loose", type=int, default=0, help="grains to add above the layers for a pour (default 0)")
    p.add_argument("--spacing", type=float, default=1.25, help="their lattice spacing, in d (default 1.25)")
    p.add_argument("--seed", type=int, default=4711, help="seed of their jitter (default 4711)")
    p.add_argument("--out", required=True, help="the LAMMPS data file to write")
    a = p.parse_args(argv)
    top = a.d / 2 + (a.layers - 1) * math.sqrt(2 / 3) * a.d + a.d / 2
    if top > a.height:
        raise SystemExit(f"hexbed: the bed ({top} m) is higher than the domain ({a.height} m)")
    lx, lz = a.rows * math.sqrt(3) / 2 * a.d, a.per_row * a.d
    grains = list(hex_bed(a.d, a.rows, a.per_row, a.layers))
    grains += [(a.fixed, x) for x in loose_grains(a.d, lx, lz, top + a.d, a.loose, a.spacing, a.height, a.seed)]
    with open(a.out, "w") as out:
        out.write(f"LAMMPS data file: {a.layers} hexagonal layers of {a.rows} x {a.per_row} grains and {a.loose} "
                  f"loose ones, d = {a.d} m (tools/hexbed.py)\n\n{len(grains)} atoms\n2 atom types\n\n"
                  f"0 {lx!r} xlo xhi\n0 {a.height!r} ylo yhi\n0 {lz!r} zlo zhi\n\nAtoms # sphere\n\n")
        for n, (k, (x, y, z)) in enumerate(grains, 1):
            out.write(f"{n} {2 if k < a.fixed else 1} {a.d!r} {a.density!r} {x!r} {y!r} {z!r}\n")
    print(f"hexbed: {len(grains)} grains: {a.layers} layers ({a.fixed} fixed) and {a.loose} loose, box {lx} x {a.height} x {lz} m, "
          f"bed top {top} m -> {a.out}")


if __name__ == "__main__":
    main(sys.argv[1:])
