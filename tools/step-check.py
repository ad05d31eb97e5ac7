#!/usr/bin/env python3
"""Do a case's steps move its transport? (scripts/check-steps; issue 15, goal 2)

    step-check.py --reference RUN --check RUN2 --at T0 [--periods N] [--period 5] [--spinup N] [--bed bed.h5]
                  --out DIR [--command TEXT] [--steps TEXT]

RUN is a run of the case at its own steps; RUN2 the same case continued from RUN's write at T0 at other steps (a
CFD step divided by a factor), writing at the same times. For each of the N periods from T0 on, and both runs, the
period's mean of q_sf (Eq. 9, by sedi-post transport; the mean of the snapshots t_start < t <= t_end, sedi-post's
rectangle rule for evenly spaced writes) and its peak. RUN2 passes where each differs from RUN's by at most
max(5% of RUN's, 2 standard errors of the difference). The two runs part chaotically after T0, so a period of one
against the same period of the other differs as two periods do: the standard error of the difference is
sqrt(2) times the standard deviation of the figure over RUN's own measured periods (after its spin-up, period to
period). Writes DIR/step-check.md and DIR/step-check.json, and exits 1 when a figure falls outside.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

TOLERANCE = 0.05


def transport(run, period, bed, out, spinup=None):
    """sedi-post transport of a run folder: (t, q_sf) and the summary's lines. Where scripts/validate has left the
    run's crests of the bed shear stress (RUN/post/bed_shear_periods.dat), the automatic spin-up waits for them too,
    as the run's report's does."""
    cmd = ["sedi-post", "transport", run, "--period", str(period), "--out", out]
    if bed:
        cmd += ["--bed", bed]
    crests = os.path.join(run, "post", "bed_shear_periods.dat")
    if os.path.exists(crests):
        cmd += ["--bed-shear", crests]
    if spinup is not None:
        cmd += ["--spinup", str(spinup)]
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    path = os.path.join(out, "transport.dat")
    names = [line for line in open(path) if line.startswith("# t ")][0][2:].split()
    table = np.loadtxt(path, ndmin=2)
    summary = dict(line.rstrip("\n").split(" ", 1) for line in open(os.path.join(out, "transport_summary.txt")))
    return table[:, names.index("t")], table[:, names.index("q_sf")], summary


def window(t, start, period):
    """Which samples fall in the period (start, start + period]."""
    return (t > start + 1e-9 * period) & (t <= start + period + 1e-9 * period)


def period_figures(t, q, start, period):
    """(mean, peak, sample times) of q_sf over the period from `start`, m^2/s; None where it has no sample."""
    keep = window(t, start, period)
    if not keep.any():
        return None
    return float(q[keep].mean()), float(q[keep].max()), t[keep]


def difference_errors(t, q, summary, period):
    """The standard errors (mean, peak) of the difference of one period's figure between two runs that have parted:
    sqrt(2) times the figure's standard deviation over the reference's measured periods; and how many there are."""
    first = summary["spinup_periods"].split()[0]
    whole = int(summary["whole_periods"])
    if first == "none":
        return None, None, 0
    spinup = int(first)
    n = whole - spinup
    if n < 2:
        return None, None, max(n, 0)
    figs = [period_figures(t, q, k * period, period) for k in range(spinup, whole)]
    means, peaks = np.array([f[0] for f in figs]), np.array([f[1] for f in figs])
    return float(math.sqrt(2) * means.std(ddof=1)), float(math.sqrt(2) * peaks.std(ddof=1)), n


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--reference", required=True)
    p.add_argument("--check", required=True)
    p.add_argument("--at", type=float, required=True, help="T0 (s), where the check run starts from the reference")
    p.add_argument("--periods", type=int, default=1)
    p.add_argument("--period", type=float, default=5.0)
    p.add_argument("--spinup", type=int, default=None, help="the reference's spin-up periods (default automatic)")
    p.add_argument("--bed", default=None, help="the poured bed (bed.h5), for y0; default the reference's")
    p.add_argument("--out", required=True)
    p.add_argument("--command", default="scripts/check-steps")
    p.add_argument("--steps", default="", help="the two runs' steps, for the report")
    a = p.parse_args()
    bed = a.bed or (os.path.join(a.reference, "bed.h5") if os.path.exists(os.path.join(a.reference, "bed.h5")) else None)
    with tempfile.TemporaryDirectory() as tmp:
        tr, qr, sr = transport(a.reference, a.period, bed, os.path.join(tmp, "reference"), a.spinup)
        tc, qc, _ = transport(a.check, a.period, bed, os.path.join(tmp, "check"))
    se_mean, se_peak, n_se = difference_errors(tr, qr, sr, a.period)
    rows, passed = [], True
    for k in range(a.periods):
        start = a.at + k * a.period
        ref, chk = period_figures(tr, qr, start, a.period), period_figures(tc, qc, start, a.period)
        if ref is None or chk is None or len(ref[2]) != len(chk[2]) or not np.allclose(ref[2], chk[2], rtol=0,
                                                                                        atol=1e-6 * a.period):
            sys.exit(f"step-check: the period from t = {start:g} s is not sampled at the same times by both runs "
                     f"(reference {None if ref is None else len(ref[2])} snapshots, check "
                     f"{None if chk is None else len(chk[2])})")
        for what, i, se in (("mean", 0, se_mean), ("peak", 1, se_peak)):
            allowed = max(TOLERANCE * abs(ref[i]), 2 * se if se is not None else 0.0)
            ok = abs(chk[i] - ref[i]) <= allowed
            passed &= ok
            rows.append({"period_start_s": start, "figure": what, "reference_mm2_s": ref[i] * 1e6,
                         "check_mm2_s": chk[i] * 1e6, "difference_mm2_s": (chk[i] - ref[i]) * 1e6,
                         "allowed_mm2_s": allowed * 1e6, "passed": bool(ok), "samples": len(ref[2])})
    result = {"reference": os.path.abspath(a.reference), "check": os.path.abspath(a.check), "at_s": a.at,
              "periods": a.periods, "steps": a.steps, "tolerance": TOLERANCE,
              "standard_error_mean_mm2_s": None if se_mean is None else se_mean * 1e6,
              "standard_error_peak_mm2_s": None if se_peak is None else se_peak * 1e6, "standard_error_periods": n_se,
              "rows": rows, "passed": bool(passed)}
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "step-check.json"), "w") as f:
        json.dump(result, f, indent=1)
    se_text = (f"the reference's {n_se} measured periods give a difference's standard errors (sqrt(2) times their "
               f"standard deviations) of {se_mean * 1e6:.2f} mm^2/s (mean) and {se_peak * 1e6:.2f} mm^2/s (peak)"
               if se_mean is not None else
               f"the reference has {n_se} measured period(s), too few for a standard error: 5% alone")
    lines = [f"# Do the steps move the transport?\n\nWritten by `tools/step-check.py`; rerun: `{a.command}`.\n",
             f"{a.steps} The check run continues the reference from its write at t = {a.at:g} s; q_sf by Eq. 9 "
             f"(sedi-post transport), each period's mean and peak; allowed: max(5% of the reference's, 2 standard "
             f"errors), where {se_text}.\n",
             "| period from (s) | figure | reference (mm^2/s) | check (mm^2/s) | difference | allowed | passed |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        lines.append(f"| {r['period_start_s']:g} | {r['figure']} | {r['reference_mm2_s']:.2f} | {r['check_mm2_s']:.2f} "
                     f"| {r['difference_mm2_s']:+.2f} | {r['allowed_mm2_s']:.2f} | {'yes' if r['passed'] else 'no'} |")
    lines.append(f"\n{'Passed' if passed else 'Failed'}.\n")
    with open(os.path.join(a.out, "step-check.md"), "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines))
    sys.exit(0 if passed else 1)


if __name__ == "__main__":
    main()
