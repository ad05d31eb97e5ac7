#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""The bed shear stress of a run from sedi-post's layers.dat: tau_b(t) by the momentum integral above the initial
bed top y0 (tools/wave_bl.py's bed_shear; y0 = y - y_rel of layers.dat), and each whole period's crest, the
largest tau_b in k T < t <= (k + 1) T.

Writes POST/bed_shear.dat (t, tau_b in Pa, at every snapshot but the first and the last: central differences)
and POST/bed_shear_periods.dat (period, crest_bed_shear in Pa, crest_phase t/T), the table that
`sedi-post transport --bed-shear` reads so that its automatic spin-up waits for both the period-mean q_sf and the
crest tau_b to settle (issue 13's rule). A period counts as whole when bed_shear.dat reaches within two and a half
write intervals of both its ends (a run writes first one interval after its start, and the central differences
lose one sample at each end of the series).

Usage: tools/bed-shear.py POST [--period T] [--u1 U1] [--u2 U2]
  --period, --u1, --u2  the wave (s, m/s): the free stream u1 sin(wt) - u2 cos(2wt) whose acceleration drives the
                        flow (paper Eqs. 7-8; the case's constant/driveProperties). Defaults: the paper's,
                        5 s, 1.06 m/s, 0.22 m/s
"""
import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import wave_bl  # noqa: E402


def read_layers(path):
    """layers.dat as (times, y, dy, eps_f (n, m), U_fx (n, m), y0)."""
    lines = open(path).read().splitlines()
    names = [line[2:] for line in lines if line.startswith("# ")][-1].split()
    data = np.loadtxt(path, ndmin=2)
    col = {n: data[:, k] for k, n in enumerate(names)}
    times = np.unique(col["t"])
    m = len(col["t"]) // len(times)
    grid = lambda c: col[c].reshape(len(times), m)  # noqa: E731
    y0 = float(col["y"][0] - col["y_rel"][0])
    return times, grid("y")[0], grid("dy")[0], grid("eps_f"), grid("U_fx"), y0


def period_crests(t, tau, period):
    """(period k, crest tau_b, its phase t/T) of each whole period of the series tau(t) (module doc)."""
    if len(t) < 2:
        return []
    gap = float(np.median(np.diff(t)))
    rows = []
    for k in range(int(np.floor(t[0] / period + 1e-9)), int(np.ceil(t[-1] / period - 1e-9))):
        lo, hi = k * period, (k + 1) * period
        if t[0] > lo + 2.5 * gap or t[-1] < hi - 2.5 * gap:
            continue
        inside = np.nonzero((t > lo + 1e-9 * period) & (t <= hi + 1e-9 * period))[0]
        j = inside[np.argmax(tau[inside])]
        rows.append((k, float(tau[j]), float(t[j] / period)))
    return rows


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("post", help="a folder with sedi-post's layers.dat, where the tables go")
    p.add_argument("--period", type=float, default=wave_bl.PERIOD)
    p.add_argument("--u1", type=float, default=wave_bl.U1)
    p.add_argument("--u2", type=float, default=wave_bl.U2)
    a = p.parse_args()
    path = os.path.join(a.post, "layers.dat")
    if not os.path.exists(path):
        sys.exit(f"bed-shear: {path} is missing: run sedi-post layers RUN --out {a.post} first")
    times, y, dy, eps_f, u, y0 = read_layers(path)
    if len(times) < 3:
        sys.exit(f"bed-shear: {path} has {len(times)} snapshot(s); the bed shear stress needs 3")
    t_mid, tau = wave_bl.bed_shear(times, y, dy, eps_f, u, y0, u1=a.u1, u2=a.u2, period=a.period)
    source = (f"tools/bed-shear.py {a.post}: tau_b (Pa) by the momentum integral above y0 = {y0:e} m, free stream "
              f"{a.u1:g} sin(wt) - {a.u2:g} cos(2wt) m/s, T = {a.period:g} s")
    np.savetxt(os.path.join(a.post, "bed_shear.dat"), np.column_stack([t_mid, tau]), fmt="%.10e",
               header=f"{source}\nt tau_b", comments="# ")
    rows = period_crests(t_mid, tau, a.period)
    np.savetxt(os.path.join(a.post, "bed_shear_periods.dat"), np.array(rows, dtype=float).reshape(-1, 3),
               fmt=["%d", "%.10e", "%.6f"], header=f"{source}; each whole period's crest\nperiod crest_bed_shear "
               "crest_phase", comments="# ")
    for k, crest, phase in rows:
        print(f"period {k}: crest tau_b {crest:.3f} Pa at t/T = {phase:.3f}")


if __name__ == "__main__":
    main()
