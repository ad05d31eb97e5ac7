#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Plot the tables of sedi-post in the manner of the sheet-flow paper's figures, as PNG and PDF.

Reads a folder written by sedi-post and draws what it finds:
  profiles_phase_*.dat      -> profiles.png/.pdf: eps_s, U_f,x and phi = eps_s U_f,x against height, one line
                               per phase (the paper's eight)
  transport.dat             -> transport.png/.pdf: q_sf against t/T (or t), with the net rate in the title
  pdf_{voronoi,cn,load}_phase_*.dat -> pdf.png/.pdf: the three probability densities, one line per phase
  cn_vs_voronoi_phase_*.dat -> cn_vs_voronoi.png/.pdf: mean coordination number against the Voronoi fraction
  kernel_*.dat              -> kernel_<i>.png/.pdf: kernel profiles of solid fraction, Voronoi fraction, CN and
                               contact force / weight
Heights are in units of the diameter when --d is given (the paper's y/d), else in mm.
"""
import argparse
import glob
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(path):
    """A sedi-post table: (column names, data, comment lines)."""
    with open(path) as f:
        lines = f.read().splitlines()
    comments = [line[2:] for line in lines if line.startswith("# ")]
    names = comments[-1].split()
    data = np.loadtxt(path, ndmin=2)
    return names, data, comments[:-1]


def phase_of(path):
    return float(re.search(r"phase_([0-9.]+)\.dat$", path).group(1))


def save(fig, out, name):
    for ext in ("png", "pdf"):
        fig.savefig(os.path.join(out, f"{name}.{ext}"), dpi=150, bbox_inches="tight")
    plt.close(fig)
    return [os.path.join(out, f"{name}.{ext}") for ext in ("png", "pdf")]


def height(y, d):
    return (y / d, "y / d") if d else (y * 1e3, "y (mm)")


def plot_profiles(folder, out, d):
    files = sorted(glob.glob(os.path.join(folder, "profiles_phase_*.dat")), key=phase_of)
    if not files:
        return []
    fig, axes = plt.subplots(1, 3, figsize=(12, 4.5), sharey=True)
    for path in files:
        names, t, _ = load(path)
        y, label = height(t[:, names.index("y")], d)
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


def plot_transport(folder, out):
    path = os.path.join(folder, "transport.dat")
    if not os.path.exists(path):
        return []
    names, t, comments = load(path)
    phase = t[:, names.index("t_over_T")]
    x, xlabel = (phase, "t/T") if np.all(np.isfinite(phase)) else (t[:, names.index("t")], "t (s)")
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(x, t[:, names.index("q_sf")] * 1e6, "r-")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(r"$q_{sf}$ (mm$^2$/s)")
    net = [c for c in comments if c.startswith("net_rate ")]
    if net and "not available" not in net[0]:
        ax.set_title(f"net rate {float(net[0].split()[1]) * 1e6:.1f} mm$^2$/s")
    return save(fig, out, "transport")


def plot_pdfs(folder, out):
    kinds = [("voronoi", "Voronoi solid fraction"), ("cn", "coordination number"), ("load", r"$\sum |F_n| / (m g)$")]
    found = [sorted(glob.glob(os.path.join(folder, f"pdf_{k}_phase_*.dat")), key=phase_of) for k, _ in kinds]
    if not any(found):
        return []
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    for ax, (kind, label), files in zip(axes, kinds, found):
        for path in files:
            names, t, _ = load(path)
            style = "o-" if kind == "cn" else "-"
            ax.plot(t[:, 0], t[:, 1], style, ms=3, label=f"t/T = {phase_of(path):.2f}")
        ax.set_xlabel(label)
        ax.set_ylabel("probability density")
    axes[0].legend(fontsize=8)
    files = sorted(glob.glob(os.path.join(folder, "cn_vs_voronoi_phase_*.dat")), key=phase_of)
    written = save(fig, out, "pdf")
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
        names, t, _ = load(path)
        y, label = height(t[:, names.index("y")], d)
        fig, axes = plt.subplots(1, 4, figsize=(13, 4.5), sharey=True)
        for ax, col, xl in zip(axes, ["solid_fraction", "voronoi", "cn", "load"],
                               ["kernel solid fraction", "Voronoi solid fraction", "coordination number",
                                r"$\sum |F_n| / (m g)$"]):
            ax.plot(t[:, names.index(col)], y, "k-")
            ax.set_xlabel(xl)
        axes[0].set_ylabel(label)
        written += save(fig, out, os.path.splitext(os.path.basename(path))[0])
    return written


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folder", help="a folder of sedi-post tables")
    parser.add_argument("--out", help="where the figures go (default: the folder)")
    parser.add_argument("--d", type=float, help="grain diameter (m): heights as y/d")
    args = parser.parse_args()
    if not os.path.isdir(args.folder):
        sys.exit(f"sedi-plot: '{args.folder}' is not a folder of sedi-post tables")
    out = args.out or args.folder
    os.makedirs(out, exist_ok=True)
    written = (plot_profiles(args.folder, out, args.d) + plot_transport(args.folder, out)
               + plot_pdfs(args.folder, out) + plot_kernel(args.folder, out, args.d))
    if not written:
        sys.exit(f"sedi-plot: no sedi-post tables in '{args.folder}'")
    for path in written:
        print(path)


if __name__ == "__main__":
    main()
