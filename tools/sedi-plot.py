#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Plot the tables of sedi-post in the manner of the sheet-flow paper's figures, as PNG and PDF.

Reads a folder written by sedi-post and draws what it finds:
  profiles_phase_*.dat      -> profiles.png/.pdf: eps_s, U_f,x and phi = eps_s U_f,x against height, one line
                               per phase (the paper's eight)
  transport.dat             -> transport.png/.pdf: q_sf (Eq. 9), the same with the grains' velocity, the grains'
                               own flux and the total load against t/T (or t), with the net rate of
                               transport_summary.txt in the title; with --floor JSON, the still-bed floor (the
                               phase-averaged q_sf of the bed held still: held-still.json of scripts/validate)
  pdf_{voronoi,cn,resultant,normal_sum}_phase_*.dat -> pdf.png/.pdf: the per-grain densities, one line per phase
  pdf_contact_force{,_log}_phase_*.dat -> contact_force.png/.pdf: the per-contact F_n / m g, linear and log10 bins
  cn_vs_voronoi_phase_*.dat -> cn_vs_voronoi.png/.pdf: mean coordination number against the Voronoi fraction
  kernel_*.dat              -> kernel_<i>.png/.pdf: kernel profiles of solid fraction, Voronoi fraction, CN and
                               contact force / weight
Heights are above the initial bed top y0 (the tables' y_rel), in units of the diameter d (the paper's y/d; d from
--d or the tables' header), else in mm.
"""
import argparse
import json
import glob
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


FORMATS = ("png", "pdf")


def load(path):
    """A sedi-post table: (column names, data, comment lines)."""
    with open(path) as f:
        lines = f.read().splitlines()
    comments = [line[2:] for line in lines if line.startswith("# ")]
    names = comments[-1].split()
    data = np.loadtxt(path, ndmin=2)
    return names, data, comments[:-1]


def summary(path):
    """A sedi-post summary (key value lines) as a dict of strings, empty if there is none."""
    if not os.path.exists(path):
        return {}
    return dict(line.split(" ", 1) for line in open(path).read().splitlines() if " " in line)


def phase_of(path):
    return float(re.search(r"phase_([0-9.]+)\.dat$", path).group(1))


def save(fig, out, name):
    fig.tight_layout()
    for ext in FORMATS:
        fig.savefig(os.path.join(out, f"{name}.{ext}"), dpi=150, bbox_inches="tight")
    plt.close(fig)
    return [os.path.join(out, f"{name}.{ext}") for ext in FORMATS]


def height(names, t, comments, d):
    """The heights of a table above the bed top (y_rel, else the mesh's y) in d if known, else in mm."""
    y = t[:, names.index("y_rel" if "y_rel" in names else "y")]
    if d is None:
        found = [re.search(r"\bd ([0-9.e+-]+) m", c) for c in comments]
        d = next((float(m.group(1)) for m in found if m), None)
    above = "y - y0" if "y_rel" in names else "y"
    return (y / d, f"({above}) / d") if d else (y * 1e3, f"{above} (mm)")


def plot_profiles(folder, out, d):
    files = sorted(glob.glob(os.path.join(folder, "profiles_phase_*.dat")), key=phase_of)
    if not files:
        return []
    fig, axes = plt.subplots(1, 3, figsize=(12, 4.5), sharey=True)
    for path in files:
        names, t, comments = load(path)
        y, label = height(names, t, comments, d)
        ph = phase_of(path)
        axes[0].plot(t[:, names.index("eps_s")], y, label=f"t/T = {ph:.2f}")
        axes[1].plot(t[:, names.index("U_fx")], y)
        axes[2].plot(t[:, names.index("phi")], y)
    axes[0].set_xlabel(r"$\varepsilon_s$")
    axes[1].set_xlabel(r"$U_{f,x}$ (m/s)")
    axes[2].set_xlabel(r"$\varphi = \varepsilon_s U_{f,x}$ (m/s)")
    axes[0].set_ylabel(label)
    axes[0].legend(fontsize=8)
    return save(fig, out, "profiles")


def plot_transport(folder, out, floor=None):
    path = os.path.join(folder, "transport.dat")
    if not os.path.exists(path):
        return []
    names, t, comments = load(path)
    phase = t[:, names.index("t_over_T")]
    x, xlabel = (phase, "t/T") if np.all(np.isfinite(phase)) else (t[:, names.index("t")], "t (s)")
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for col, style, label in [("q_sf", "r-", r"$q_{sf}$, Eq. 9 ($\varepsilon_s U_{f,x}$)"),
                              ("q_sf_grain_velocity", "b-", r"Eq. 9 with $\varepsilon_s U_{s,x}$"),
                              ("grain_flux", "g-", r"grains' own flux $\sum V_p u_x / A$"),
                              ("total_load", "k--", "total load (whole column)")]:
        if col in names:
            ax.plot(x, t[:, names.index(col)] * 1e6, style, label=label)
    if floor and xlabel == "t/T":
        held = json.load(open(floor))
        ph = np.array(held["floor_phase"])
        ax.plot(x, np.interp(x % 1.0, ph, held["floor_mm2_s"], period=1.0), "m:",
                label="still-bed floor (Eq. 9 of the bed held still)")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(r"flux (mm$^2$/s)")
    ax.legend(fontsize=7)
    net = summary(os.path.join(folder, "transport_summary.txt")).get("net_q_sf", "nan nan").split()
    if np.isfinite(float(net[0])):
        err = f" $\\pm$ {float(net[1]) * 1e6:.1f}" if np.isfinite(float(net[1])) else ""
        ax.set_title(f"net rate {float(net[0]) * 1e6:.1f}{err} mm$^2$/s")
    return save(fig, out, "transport")


def plot_densities(folder, out, kinds, name):
    """One panel per kind of density (pdf_<kind>_phase_*.dat), one line per phase (x: the first column, y: the
    last); the interior grains' density dashed where the table has one."""
    found = [sorted(glob.glob(os.path.join(folder, f"pdf_{k}_phase_*.dat")), key=phase_of) for k, _, _ in kinds]
    if not any(found):
        return []
    fig, axes = plt.subplots(1, len(kinds), figsize=(4.3 * len(kinds), 4))
    for ax, (kind, label, xlog), files in zip(axes, kinds, found):
        for path in files:
            names, t, _ = load(path)
            x = t[:, names.index("fn_over_mg")] if "fn_over_mg" in names else t[:, 0]
            y = t[:, names.index("pdf_per_log10")] if "pdf_per_log10" in names else t[:, names.index("pdf")]
            line, = ax.plot(x, y, "o-" if kind == "cn" else "-", ms=3, label=f"t/T = {phase_of(path):.2f}")
            if "pdf_interior" in names:
                ax.plot(x, t[:, names.index("pdf_interior")], "--", color=line.get_color(), lw=0.8)
        if xlog:
            ax.set_xscale("log")
        ax.set_xlabel(label)
        ax.set_ylabel("probability density" + (" per unit log10" if xlog else ""))
    axes[0].legend(fontsize=8)
    return save(fig, out, name)


def plot_pdfs(folder, out):
    written = plot_densities(folder, out, [("voronoi", "Voronoi solid fraction (dashed: interior)", False),
                                           ("cn", "coordination number (dashed: interior)", False),
                                           ("resultant", r"$|\sum \mathbf{F}_c| / (m g)$ per grain", False),
                                           ("normal_sum", r"$\sum |F_n| / (m g)$ per grain", False)], "pdf")
    written += plot_densities(folder, out, [("contact_force", r"$F_n / (m g)$ per contact", False),
                                            ("contact_force_log", r"$F_n / (m g)$ per contact (log10 bins)", True)],
                              "contact_force")
    files = sorted(glob.glob(os.path.join(folder, "cn_vs_voronoi_phase_*.dat")), key=phase_of)
    if files:
        fig, ax = plt.subplots(figsize=(5, 4))
        for path in files:
            names, t, _ = load(path)
            keep = t[:, 2] >= 5  # bins of at least 5 grains
            ax.plot(t[keep, 0], t[keep, 1], "o-", ms=3, label=f"t/T = {phase_of(path):.2f}")
        ax.set_xlabel("Voronoi solid fraction")
        ax.set_ylabel("mean coordination number")
        ax.legend(fontsize=8)
        written += save(fig, out, "cn_vs_voronoi")
    return written


def plot_kernel(folder, out, d):
    written = []
    for path in sorted(glob.glob(os.path.join(folder, "kernel_*.dat"))):
        names, t, comments = load(path)
        y, label = height(names, t, comments, d)
        fig, axes = plt.subplots(1, 4, figsize=(13, 4.5), sharey=True)
        for ax, col, xl in zip(axes, ["solid_fraction", "voronoi", "cn", "resultant"],
                               ["kernel solid fraction", "Voronoi solid fraction", "coordination number",
                                r"$|\sum \mathbf{F}_c| / (m g)$"]):
            ax.plot(t[:, names.index(col)], y, "k-")
            ax.set_xlabel(xl)
        axes[0].set_ylabel(label)
        written += save(fig, out, os.path.splitext(os.path.basename(path))[0])
    return written


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folder", help="a folder of sedi-post tables")
    parser.add_argument("--out", help="where the figures go (default: the folder)")
    parser.add_argument("--d", type=float, help="grain diameter (m): heights in d (default: the tables' header)")
    parser.add_argument("--formats", default="png,pdf", help="figure formats, comma-separated (default png,pdf)")
    parser.add_argument("--floor", help="held-still.json: the still-bed floor to draw beside the fluxes")
    args = parser.parse_args()
    global FORMATS
    FORMATS = tuple(args.formats.split(","))
    if not os.path.isdir(args.folder):
        sys.exit(f"sedi-plot: '{args.folder}' is not a folder of sedi-post tables")
    out = args.out or args.folder
    os.makedirs(out, exist_ok=True)
    written = (plot_profiles(args.folder, out, args.d) + plot_transport(args.folder, out, args.floor)
               + plot_pdfs(args.folder, out) + plot_kernel(args.folder, out, args.d))
    if not written:
        sys.exit(f"sedi-plot: no sedi-post tables in '{args.folder}'")
    for path in written:
        print(path)


if __name__ == "__main__":
    main()
