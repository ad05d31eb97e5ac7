#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Write the validation report (Markdown with figures) of a sheet-flow run against the paper's numbers, from the
tables sedi-post wrote into POST and the run's timing file. scripts/validate runs the case, sedi-post and this.

Usage: tools/validation-report.py CASE_DIR POST_DIR --case 1|2 [--out report.md]
"""
import argparse
import glob
import os
import re

import numpy as np

PERIOD = 5.0
# The paper's numbers (Sun & Xiao, sheet flow, section 4) and the experiments it cites (O'Donoghue & Wright).
PAPER = {
    1: {"net": 53.0, "experiment": 56.0, "d": 0.27e-3},
    2: {"net": 44.0, "experiment": 45.0, "d": 0.46e-3},
}
PAPER_MICRO = {"voronoi": 0.62, "cn": 5, "load": 10}


def table(path):
    lines = open(path).read().splitlines()
    comments = [line[2:] for line in lines if line.startswith("# ")]
    return comments[-1].split(), np.loadtxt(path, ndmin=2), comments[:-1]


def mode(path):
    names, t, _ = table(path)
    return t[np.argmax(t[:, 1]), 0]


def phase_of(path):
    return float(re.search(r"phase_([0-9.]+)\.dat$", path).group(1))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("case_dir")
    p.add_argument("post")
    p.add_argument("--case", type=int, choices=(1, 2), required=True)
    p.add_argument("--out", default=None)
    a = p.parse_args()
    paper = PAPER[a.case]
    d = paper["d"]
    out = a.out or os.path.join(a.post, "report.md")
    lines = [f"# Validation: {os.path.basename(os.path.abspath(a.case_dir))} against the paper (Case {a.case})", ""]

    timing = sorted(glob.glob(os.path.join(a.case_dir, "postProcessing", "timing", "*", "timing.dat")))
    if timing:
        names = open(timing[0]).read().splitlines()[1].lstrip("# ").split()
        rows = np.vstack([np.loadtxt(t, ndmin=2) for t in timing])
        last = rows[-1]
        parts = dict(zip(names[2:], last[2:]))
        total = sum(parts.values())
        lines += [f"Simulated up to t = {last[0]:.4g} s (t/T = {last[0] / PERIOD:.3f}) in {int(last[1])} CFD steps of "
                  f"this run; wall time {total:.0f} s ({total / 60:.1f} min; summed over restarts: "
                  f"{len(timing)} run(s)), split (slowest rank): "
                  + ", ".join(f"{k} {v / total:.1%}" for k, v in parts.items()) + ".", ""]

    lines += ["## Transport rate", ""]
    tpath = os.path.join(a.post, "transport.dat")
    if os.path.exists(tpath):
        names, t, comments = table(tpath)
        q = t[:, names.index("q_sf")] * 1e6
        phase = t[:, names.index("t_over_T")]
        k = int(np.argmax(q))
        net = [c for c in comments if c.startswith("net_rate ")]
        ours = (f"{float(net[0].split()[1]) * 1e6:.1f} mm^2/s" if net and "not available" not in net[0]
                else "not available: the run covers less than one period")
        lines += ["| | paper (CFD-DEM) | experiment | this run |", "| --- | --- | --- | --- |",
                  f"| net transport rate | {paper['net']:g} mm^2/s | {paper['experiment']:g} mm^2/s | {ours} |",
                  f"| peak of q_sf(t) | at t/T = 0.21 (onshore) | | {q[k]:.1f} mm^2/s at t/T = {phase[k]:.3f} |",
                  "", "![q_sf(t)](transport.png)", ""]
    lines += ["## Profiles at the phases", ""]
    profiles = sorted(glob.glob(os.path.join(a.post, "profiles_phase_*.dat")), key=phase_of)
    if profiles:
        lines += ["| t/T | sheet-flow top (eps_s = 0.08), y/d | max U_f,x (m/s) | max phi (mm/s) | "
                  "integral of phi = eps_s U_f,x (mm^2/s) | of eps_s U_s,x, the grains' own flux (mm^2/s) |",
                  "| --- | --- | --- | --- | --- | --- |"]
        for path in profiles:
            names, t, _ = table(path)
            y, dy, eps, u, us, phi = (t[:, names.index(n)] for n in ("y", "dy", "eps_s", "U_fx", "U_sx", "phi"))
            below = np.nonzero(eps < 0.08)[0]
            top = y[below[0]] / d if len(below) else float("nan")
            lines.append(f"| {phase_of(path):.2f} | {top:.1f} | {u.max():.3f} | {phi.max() * 1e3:.2f} | "
                         f"{(phi * dy).sum() * 1e6:.1f} | {(eps * us * dy).sum() * 1e6:.1f} |")
        lines += ["", "The paper's flux uses the fluid velocity (as the experiments must); where the averaged "
                  "eps_s reaches above the bed into fast fluid (the averaging's bandwidth is 4 d) it counts "
                  "transport the grains do not make: the last column, with the grains' own velocity, says how "
                  "much."]
        lines += ["", "The paper shows these as figures (velocity and flux profiles against O'Donoghue & Wright's "
                  "measurements at eight phases) without tabulated values: compare the shapes in the figure.", "",
                  "![profiles](profiles.png)", ""]
    lines += ["## Micromechanics", ""]
    rows = ["| | paper | this run |", "| --- | --- | --- |"]
    for kind, label, paper_value in [("voronoi", "Voronoi fraction, peak of the PDF", "near 0.62 at t/T = 0"),
                                     ("cn", "coordination number, peak of the PDF", "5 at t/T = 0"),
                                     ("load", "contact force / m g, peak of the PDF", "near 10")]:
        found = sorted(glob.glob(os.path.join(a.post, f"pdf_{kind}_phase_*.dat")), key=phase_of)
        ours = ", ".join(f"{mode(f):.3g} at t/T = {phase_of(f):.2f}" for f in found) or "not computed"
        rows.append(f"| {label} | {paper_value} | {ours} |")
    lines += rows + ["", "t/T = 0 is the poured bed before the wave (bed.h5); later phases are the run's "
                     "snapshots. The contact force is the sum of the magnitudes of a grain's normal contact "
                     "forces over its weight m g (full gravity); the paper does not define its F_n further.", "",
                     "![PDFs](pdf.png)", "", "![CN against the Voronoi fraction](cn_vs_voronoi.png)", ""]
    kernel = sorted(glob.glob(os.path.join(a.post, "kernel_*.png")))
    lines += [f"![kernel profiles]({os.path.basename(k)})" for k in kernel] + [""]
    lines += ["## What differs", "",
              "- A run shorter than a period has no net transport rate, and its phases are single samples, "
              "not the paper's phase averages over several periods.",
              "- A reduced case averages over 20 times fewer grains and cuts the turbulence at its narrower "
              "width (see the case's README.md).",
              "- The paper's bed was poured as ours is, but its preparation (friction, time) is not given; the "
              "bed's packing sets the Voronoi and coordination-number peaks at t/T = 0.", ""]
    with open(out, "w") as f:
        f.write("\n".join(lines))
    print(out)


if __name__ == "__main__":
    main()
