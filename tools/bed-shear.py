#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""The bed shear stress of a run from sedi-post's layers.dat: tau_b(t) by the momentum integral above the initial
bed top y0 (tools/wave_bl.py's bed_shear; y0 = y - y_rel of layers.dat), and each period's crest, the
largest tau_b in k T < t <= (k + 1) T.

Writes POST/bed_shear.dat (t, tau_b in Pa, at every snapshot but the first and the last: central differences)
and POST/bed_shear_periods.dat (period, crest_bed_shear in Pa, crest_phase t/T), the table that
`sedi-post transport --bed-shear` reads so that its automatic spin-up waits for both the period-mean q_sf and the
crest tau_b to settle (issue 13's rule). It lists every period that holds samples (k T < t <= (k + 1) T, to
1e-6 T, as sedi-post counts them); sedi-post takes the crests of the periods it finds whole, so that which periods
are whole is decided in one place. The central differences lose the series' first and last snapshot. A run of
fewer than 3 snapshots has no tau_b: both tables are written with their headers only.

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


def period_crests(t_mid, tau, period):
    """(period k, crest tau_b, its phase t/T) of each period k >= 0 that holds samples of tau (at t_mid)."""
    k_of = wave_bl.period_index(t_mid, period)
    rows = []
    for k in np.unique(k_of[k_of >= 0]):
        inside = np.nonzero(k_of == k)[0]
        j = inside[np.argmax(tau[inside])]
        rows.append((int(k), float(tau[j]), float(t_mid[j] / period)))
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
    times, y, dy, eps_f, u, y0 = wave_bl.read_layers(path)
    source = (f"tools/bed-shear.py {a.post}: tau_b (Pa) by the momentum integral above y0 = {y0:e} m, free stream "
              f"{a.u1:g} sin(wt) - {a.u2:g} cos(2wt) m/s, T = {a.period:g} s")
    if len(times) < 3:
        print(f"bed-shear: {path} has {len(times)} snapshot(s); the bed shear stress needs 3: no rows written")
        t_mid, tau = np.zeros(0), np.zeros(0)
    else:
        t_mid, tau = wave_bl.bed_shear(times, y, dy, eps_f, u, y0, u1=a.u1, u2=a.u2, period=a.period)
    np.savetxt(os.path.join(a.post, "bed_shear.dat"), np.column_stack([t_mid, tau]), fmt="%.10e",
               header=f"{source}\nt tau_b", comments="# ")
    rows = period_crests(t_mid, tau, a.period)
    np.savetxt(os.path.join(a.post, "bed_shear_periods.dat"), np.array(rows, dtype=float).reshape(-1, 3),
               fmt=["%d", "%.10e", "%.6f"], header=f"{source}; each period's crest\nperiod crest_bed_shear "
               "crest_phase", comments="# ")
    for k, crest, phase in rows:
        print(f"period {k}: crest tau_b {crest:.3f} Pa at t/T = {phase:.3f}")


if __name__ == "__main__":
    main()
