#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""The bed shear stress of a run from sedi-post's layers.dat: tau_b(t) by the momentum integral above the initial
bed top y0 (tools/wave_bl.py's bed_shear; y0 = y - y_rel of layers.dat), and each whole period's crest, the
largest tau_b in k T < t <= (k + 1) T.

Writes POST/bed_shear.dat (t, tau_b in Pa, at every snapshot but the first and the last: central differences)
and POST/bed_shear_periods.dat (period, crest_bed_shear in Pa, crest_phase t/T), the table that
`sedi-post transport --bed-shear` reads so that its automatic spin-up waits for both the period-mean q_sf and the
crest tau_b to settle (issue 13's rule). The whole periods are sedi-post's (eulerian::whole_periods, on the
snapshot times): period k holds the samples k T < t <= (k + 1) T (to 1e-6 T), and is whole when its first
snapshot follows k T by at most 1.5 median write intervals and its last is less than one interval before (k + 1) T
(or at it). Its crest is the largest tau_b there (the central differences lose the series' first and last
snapshot). A run of fewer than 3 snapshots has no tau_b: both tables are written with their headers only.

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


def period_index(t, period):
    """The period k of the times t: k T < t <= (k + 1) T, to 1e-6 T (sedi-post's)."""
    return (np.ceil(np.asarray(t) / period - 1e-6) - 1).astype(int)


def whole_periods(times, period):
    """The whole periods that the snapshot times cover, as sedi-post's eulerian::whole_periods (module doc)."""
    times = np.asarray(times, dtype=float)
    gaps = np.diff(times)
    gap = float(np.median(np.sort(gaps[gaps > 0]))) * (1 + 1e-6) if np.any(gaps > 0) else 0.0
    k_of = period_index(times, period)
    whole = []
    for k in np.unique(k_of):
        inside = times[k_of == k]
        short = (k + 1) * period - inside[-1]
        ends = short <= 1e-6 * period or short < gap * (1 - 2e-6)
        if k >= 0 and ends and inside[0] - k * period <= 1.5 * gap:
            whole.append(int(k))
    return whole


def period_crests(times, t_mid, tau, period):
    """(period k, crest tau_b, its phase t/T) of each whole period of the snapshot times, tau sampled at t_mid."""
    k_of = period_index(t_mid, period)
    rows = []
    for k in whole_periods(times, period):
        inside = np.nonzero(k_of == k)[0]
        if len(inside):
            j = inside[np.argmax(tau[inside])]
            rows.append((k, float(tau[j]), float(t_mid[j] / period)))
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
    source = (f"tools/bed-shear.py {a.post}: tau_b (Pa) by the momentum integral above y0 = {y0:e} m, free stream "
              f"{a.u1:g} sin(wt) - {a.u2:g} cos(2wt) m/s, T = {a.period:g} s")
    if len(times) < 3:
        print(f"bed-shear: {path} has {len(times)} snapshot(s); the bed shear stress needs 3: no rows written")
        t_mid, tau = np.zeros(0), np.zeros(0)
    else:
        t_mid, tau = wave_bl.bed_shear(times, y, dy, eps_f, u, y0, u1=a.u1, u2=a.u2, period=a.period)
    np.savetxt(os.path.join(a.post, "bed_shear.dat"), np.column_stack([t_mid, tau]), fmt="%.10e",
               header=f"{source}\nt tau_b", comments="# ")
    rows = period_crests(times, t_mid, tau, a.period)
    np.savetxt(os.path.join(a.post, "bed_shear_periods.dat"), np.array(rows, dtype=float).reshape(-1, 3),
               fmt=["%d", "%.10e", "%.6f"], header=f"{source}; each whole period's crest\nperiod crest_bed_shear "
               "crest_phase", comments="# ")
    for k, crest, phase in rows:
        print(f"period {k}: crest tau_b {crest:.3f} Pa at t/T = {phase:.3f}")


if __name__ == "__main__":
    main()
