#!/usr/bin/python3
"""The sphere's velocity along the stream against SediFoam's benchmark curve: single-particle.png and .pdf."""
import numpy as np
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

path = "postProcessing/particles/0/particles.dat"
cols = open(path).readlines()[1].split()[1:]
c = {n: i for i, n in enumerate(cols)}
t = np.loadtxt(path)
ref = np.loadtxt("reference/single-particle-acceleration.dat")
v = np.interp(ref[:, 0], t[:, c["time"]], t[:, c["vy"]])
print(f"largest difference from the reference curve: {np.max(np.abs(v - ref[:, 1])) / 0.05:.2%} of the stream speed")
fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(t[:, c["time"]] * 1e3, t[:, c["vy"]], label="sediFoamRs")
ax.plot(ref[:, 0] * 1e3, ref[:, 1], "o", label="SediFoam (xiaocase3)")
ax.set_xlabel("t (ms)")
ax.set_ylabel("particle velocity (m/s)")
ax.legend()
fig.tight_layout()
for ext in ("png", "pdf"):
    fig.savefig(f"single-particle.{ext}", dpi=150)
