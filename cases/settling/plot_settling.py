#!/usr/bin/python3
"""Plot the settling case: each grain's slip velocity (its velocity minus the fluid velocity at it) against the
terminal velocity of Stokes drag, v_t = (rho_p - rho_f) |g| d^2 / (18 mu). Writes settling.png and settling.pdf."""
import re
import sys

import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def entry(path, key):
    """The value text of a top-level entry of an OpenFOAM dictionary (simple entries only)."""
    text = re.sub(r"//.*", "", open(path).read())
    m = re.search(rf"^\s*{key}\s+([^;]+);", text, re.M)
    if not m:
        sys.exit(f"plot_settling: {path} has no entry '{key}'")
    return m.group(1).strip()


rho_f = float(entry("constant/transportProperties", "rhob"))
nu = float(entry("constant/transportProperties", "nu"))
g = np.array([float(c) for c in entry("constant/cloudProperties", "g").strip("()").split()])
table = np.loadtxt("postProcessing/particles/0/particles.dat")
cols = open("postProcessing/particles/0/particles.dat").readlines()[1].split()[1:]
c = {name: i for i, name in enumerate(cols)}

fig, ax = plt.subplots(figsize=(6, 4))
for tag in np.unique(table[:, c["tag"]]):
    p = table[table[:, c["tag"]] == tag]
    d, rho_p = p[0, c["d"]], p[0, c["rho"]]
    v_t = (rho_p - rho_f) * np.linalg.norm(g) * d * d / (18 * rho_f * nu)
    ghat = g / np.linalg.norm(g)
    v = p[:, [c["vx"], c["vy"], c["vz"]]] @ ghat
    u = p[:, [c["Ufx"], c["Ufy"], c["Ufz"]]] @ ghat
    slip = v - u
    ax.plot(p[:, c["time"]] * 1e3, slip / v_t, label=f"grain {int(tag)}: slip")
    ax.plot(p[:, c["time"]] * 1e3, v / v_t, "--", lw=0.8, label=f"grain {int(tag)}: velocity")
    print(f"grain {int(tag)}: final slip = {slip[-1]:.6e} m/s = {slip[-1] / v_t:.4f} v_t (v_t = {v_t:.6e} m/s)")
ax.axhline(1.0, color="k", lw=0.8)
ax.set_xlabel("t (ms)")
ax.set_ylabel("downward velocity / terminal velocity")
ax.set_title("Grains settling in water (Stokes drag)")
ax.legend(fontsize=7, ncol=2)
fig.tight_layout()
for ext in ("png", "pdf"):
    fig.savefig(f"settling.{ext}", dpi=150)
