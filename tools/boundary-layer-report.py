#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""The wave boundary layer of fluid-only check runs (tools/sheetflow-case.py --fluid-check; scripts/check-boundary-
layer runs them): the bed shear stress tau_b(t) by the momentum integral above the bed top (tools/wave_bl.py), its
crest and the phase lead of its first harmonic over u1 sin(wt), and the height of the first velocity maximum at
t/T = 0.25, all over the last period run; beside each the laminar run's and the Stokes layer's (closed form).
Writes OUT/boundary-layer.json, OUT/boundary-layer.md and OUT/boundary-layer.png.

Usage: tools/boundary-layer-report.py --case NAME --turbulent RUN --laminar RUN --out DIR [--command TEXT]
"""
import argparse
import json
import math
import os
import re
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import wave_bl  # noqa: E402
from foam_files import read_field, read_points  # noqa: E402

PERIOD = wave_bl.PERIOD
GATES = wave_bl.GATES
# crest / |trough| of the paper's free stream, and of a quasi-steady stress u|u| of it (its square)
FREE_STREAM = wave_bl.free_stream_period()
FREE_ASYMMETRY = float(FREE_STREAM.max() / -FREE_STREAM.min())
SWART_ASYMMETRY = FREE_ASYMMETRY**2


def mesh_height(run):
    """The mesh's extent in y (m), from its points (ascii, as the fluid-only check writes them)."""
    y = read_points(os.path.join(run, "constant", "polyMesh", "points"))[:, 1]
    return y.max() - y.min()


def run_profiles(run):
    """Times, layer centres y, thicknesses dy, and the horizontally averaged eps_f and u_x (times x layers)."""
    centres = read_field(os.path.join(run, "0", "C"))
    volumes = read_field(os.path.join(run, "0", "V"))[:, 0]
    height = mesh_height(run)
    area = volumes.sum() / height
    layer, y, layer_volume = wave_bl.layers_of(centres[:, 1], volumes)
    dy = layer_volume / area
    times = sorted((float(t), t) for t in os.listdir(run) if re.fullmatch(r"[0-9.e+-]+", t))
    eps_f, u = [], []
    for _, name in times:
        folder = os.path.join(run, name)
        # The start has no epsf: the bed is fixed, so it is the first write's.
        e = read_field(os.path.join(folder if name != "0" else os.path.join(run, times[1][1]), "epsf"))[:, 0]
        e = np.broadcast_to(e, volumes.shape) if e.size == 1 else e
        ux = np.broadcast_to(read_field(os.path.join(folder, "U"))[:, 0], volumes.shape)
        eps_f.append(np.bincount(layer, weights=volumes * e) / layer_volume)
        u.append(np.bincount(layer, weights=volumes * e * ux) / np.bincount(layer, weights=volumes * e))
    return np.array([t for t, _ in times]), y, dy, np.array(eps_f), np.array(u), len(y)


def mm(metres):
    return None if metres is None else 1e3 * metres


def figures(run):
    t, y, dy, eps_f, u, _ = run_profiles(run)
    bed = eps_f[0] < 1 - 1e-12
    y_bed = float((y + dy / 2)[bed].max()) if bed.any() else float((y - dy / 2).min())
    t_mid, tau = wave_bl.bed_shear(t, y, dy, eps_f, u, y_bed)
    periods = math.floor(t[-1] / PERIOD + 1e-9)
    if periods < 1:
        raise ValueError(f"{run}: the check needs a whole period, it ran to t = {t[-1]} s")
    per_period = []
    for k in range(periods):
        inside = (t_mid >= k * PERIOD - 1e-9) & (t_mid <= (k + 1) * PERIOD + 1e-9)
        if inside.sum() < 20:
            continue
        quarter = int(np.argmin(abs(t - (k + 0.25) * PERIOD)))
        in_period = (t > k * PERIOD + 1e-9) & (t <= (k + 1) * PERIOD + 1e-9)
        per_period.append({
            "period": k + 1,
            "crest_bed_shear_pa": float(tau[inside].max()),
            "crest_phase": float((t_mid[inside][np.argmax(tau[inside])] / PERIOD) % 1),
            # the offshore crest: a stress linear in u keeps about the free stream's crest / |trough|, a
            # quasi-steady one (u|u|) squares it; Ribberink's net rate follows that asymmetry
            "trough_bed_shear_pa": float(tau[inside].min()),
            "lead_deg": wave_bl.harmonic_lead_deg(t_mid[inside], tau[inside]),
            "bl_height_mm": mm(wave_bl.bl_height(y, u[quarter], y_bed)),
            # how far the top's velocity is from the free stream u(t): the layer's reach to the lid
            "top_departure": float(np.abs(u[in_period, -1] - wave_bl.free_stream(t[in_period])).max() / wave_bl.U1),
        })
    if not per_period:
        raise ValueError(f"{run}: no period with enough samples (it ran to t = {t[-1]} s)")
    last = per_period[-1]
    k = last["period"] - 1
    quarter = int(np.argmin(abs(t - (k + 0.25) * PERIOD)))
    return {"run": run, "y_bed_mm": 1e3 * y_bed, "periods": per_period, "last": last,
            "series": (t_mid, tau), "profile": (y - y_bed, u[quarter], t[quarter])}


def stokes_figures():
    """The laminar Stokes layer's crest, lead and overshoot height (closed form, tools/wave_bl.py)."""
    t = np.linspace(0, PERIOD, 2001)[:-1]
    tau = wave_bl.stokes_shear(t)
    y = np.linspace(0, 0.02, 20001)
    u = wave_bl.stokes_layer(y, [0.25 * PERIOD])[0]
    return {"crest_bed_shear_pa": float(tau.max()), "crest_phase": float(t[np.argmax(tau)] / PERIOD),
            "trough_bed_shear_pa": float(tau.min()),
            "lead_deg": wave_bl.harmonic_lead_deg(t, tau), "bl_height_mm": mm(wave_bl.bl_height(y, u, 0.0))}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--case", required=True)
    p.add_argument("--turbulent", required=True)
    p.add_argument("--laminar", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--closure", default="kOmegaSST")
    p.add_argument("--command", default="scripts/check-boundary-layer")
    p.add_argument("--wall-time", default="", help="the runs' wall times, for the report")
    a = p.parse_args()
    turb, lam, stokes = figures(a.turbulent), figures(a.laminar), stokes_figures()
    tl, ll = turb["last"], lam["last"]
    checks = {
        "crest_bed_shear_pa": bool(tl["crest_bed_shear_pa"] >= GATES["crest_bed_shear_pa"]),
        "lead_deg": bool(GATES["lead_deg"][0] <= tl["lead_deg"] <= GATES["lead_deg"][1]),
        "bl_height_mm": bool(tl["bl_height_mm"] is not None and ll["bl_height_mm"] is not None
                             and tl["bl_height_mm"] >= GATES["bl_height_mm"]
                             and tl["bl_height_mm"] >= GATES["bl_height_over_laminar"] * ll["bl_height_mm"]),
    }
    summary = {
        "case": a.case, "closure": a.closure, "y_bed_mm": turb["y_bed_mm"],
        "turbulent": {"periods": turb["periods"], **tl},
        "laminar": {"periods": lam["periods"], **ll},
        "stokes": stokes, "gates": GATES, "passed": checks,
    }
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "boundary-layer.json"), "w") as f:
        json.dump(summary, f, indent=2)
        f.write("\n")
    draw(a.out, turb, lam)
    write_report(a, summary, turb)
    print(json.dumps({"turbulent": tl, "laminar": ll, "stokes": stokes, "passed": checks}))


def draw(out, turb, lam):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
    for r, label in ((turb, "turbulent (RANS)"), (lam, "laminar")):
        t, tau = r["series"]
        ax1.plot(t / PERIOD, tau, label=label)
    t = np.linspace(0, turb["series"][0][-1], 2000)
    ax1.plot(t / PERIOD, wave_bl.stokes_shear(t), "k:", label="Stokes layer (closed form)")
    ax1.plot(t / PERIOD, wave_bl.free_stream(t), "0.6", lw=0.8, label="u(t) (m/s)")
    ax1.set_xlabel("t/T")
    ax1.set_ylabel("bed shear stress tau_b (Pa)")
    ax1.legend(fontsize=8)
    for r, label in ((turb, "turbulent (RANS)"), (lam, "laminar")):
        y, u, _ = r["profile"]
        keep = y > -2e-3
        ax2.plot(u[keep], 1e3 * y[keep], label=label)
    y = np.linspace(0, 0.07, 700)
    ax2.plot(wave_bl.stokes_layer(y, [turb["profile"][2]])[0], 1e3 * y, "k:", label="Stokes layer")
    ax2.set_xlabel("horizontally averaged u (m/s) at t/T = 0.25")
    ax2.set_ylabel("height above the bed top (mm)")
    ax2.set_yscale("symlog", linthresh=1)
    ax2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "boundary-layer.png"), dpi=120)


def write_report(a, s, turb):
    tl, ll, st = s["turbulent"], s["laminar"], s["stokes"]
    ok = lambda b: "yes" if b else "**no**"  # noqa: E731
    asym = lambda f: f"{f['crest_bed_shear_pa'] / -f['trough_bed_shear_pa']:.2f}"  # noqa: E731
    h = lambda v: "none (no overshoot)" if v is None else f"{v:.2f}"  # noqa: E731
    rows = "\n".join(
        f"| {p['period']} | {p['crest_bed_shear_pa']:.2f} at t/T = {p['crest_phase']:.3f} | {p['lead_deg']:.1f} | "
        f"{h(p['bl_height_mm'])} | {100 * p['top_departure']:.1f}% |" for p in tl["periods"])
    lo, hi = wave_bl.EXPECTED["crest_bed_shear_pa"]
    t_lo, t_hi = wave_bl.EXPECTED["thickness_mm"]
    crest = tl["crest_bed_shear_pa"]
    judged = []
    if not lo <= crest <= hi:
        judged.append(f"its crest tau_b, {crest:.1f} Pa, is {'above' if crest > hi else 'below'} the {lo:g}-{hi:g} Pa "
                      "of wave-friction formulas for k_s of 2.5-20 d")
    if tl["bl_height_mm"] is not None and tl["bl_height_mm"] > t_hi:
        judged.append(f"its overshoot, {tl['bl_height_mm']:.0f} mm above the bed, lies above the {t_lo:g}-{t_hi:g} mm "
                      "thickness of the measured turbulent layer")
    if tl["top_departure"] > 0.02:
        judged.append(f"the velocity at the lid departs from u(t) by up to {100 * tl['top_departure']:.0f}% of u1: the "
                      "layer reaches the top of the 75 mm domain")
    verdict = ("It is turbulent by the gates, and within what is known of the real layer." if not judged else
               "It is turbulent by the gates, but not the real layer's: " + "; ".join(judged) + ". Over the "
               "porous bed the model's wall distance counts from the mesh's bottom under the bed: the layer is "
               "rougher and thicker than the measured one.")
    text = f"""# The wave boundary layer of {a.case}, fluid only

Written by `tools/boundary-layer-report.py`; rerun: `{a.command}`.
The case's fluid, wave and vertical mesh over its bed held still (a porous bed of its grains at solid fraction
0.62 up to y_b = {s['y_bed_mm']:.3f} mm of the mesh; `tools/sheetflow-case.py --fluid-check`), with the case's
closure ({a.closure}) and with none (laminar). tau_b is the momentum integral above the bed top (tools/wave_bl.py):
the momentum the flow above y_b gives, per unit bed area and time, to the bed below it. Figures over the last
period run; the laminar run and the closed-form Stokes layer are the independent references. The laminar run is
the Stokes layer over a wall a little below y_b: the porous bed's top cell takes the momentum over its height, and
a wall 0.65 of that cell's height below y_b gives at y_b a shear some 7% lower and 4 degrees later than the
Stokes layer's, and an overshoot as much lower.
{a.wall_time}

| | turbulent ({a.closure}) | laminar run | Stokes layer (closed form) | gate (turbulent) | passed |
| --- | --- | --- | --- | --- | --- |
| crest tau_b (Pa) | {crest:.2f} at t/T = {tl['crest_phase']:.3f} | {ll['crest_bed_shear_pa']:.2f} at t/T = {ll['crest_phase']:.3f} | {st['crest_bed_shear_pa']:.2f} at t/T = {st['crest_phase']:.3f} | >= 3 | {ok(s['passed']['crest_bed_shear_pa'])} |
| crest / \\|trough\\| of tau_b (Swart's quasi-steady u\\|u\\|: {SWART_ASYMMETRY:.2f}; the free stream's own {FREE_ASYMMETRY:.2f}) | {asym(tl)} | {asym(ll)} | {asym(st)} | | |
| lead of tau_b's first harmonic over u1 sin(wt) (degrees) | {tl['lead_deg']:.1f} | {ll['lead_deg']:.1f} | {st['lead_deg']:.1f} | 10-28 | {ok(s['passed']['lead_deg'])} |
| first maximum of u at t/T = 0.25, above y_b (mm) | {h(tl['bl_height_mm'])} | {h(ll['bl_height_mm'])} | {h(st['bl_height_mm'])} | >= 8 and >= 3 x laminar | {ok(s['passed']['bl_height_mm'])} |

Turbulent run, period by period (spin-up), with the largest departure of the velocity at the lid from u(t):

| period | crest tau_b (Pa) | lead (degrees) | first maximum at t/T = 0.25 (mm) | lid's departure from u(t) / u1 |
| --- | --- | --- | --- | --- |
{rows}

Against what is known of the real layer (not gates): wave-friction formulas give a crest tau_b of {lo:g}-{hi:g} Pa for
a roughness k_s of 2.5-20 d at these conditions (Re = u1^2 T / (2 pi nu) about 10^6), rough turbulent models a
lead of 15-22 degrees, and the measured turbulent layer is {t_lo:g}-{t_hi:g} mm thick. {verdict}

![tau_b(t) and the velocity profile at t/T = 0.25](boundary-layer.png)
"""
    with open(os.path.join(a.out, "boundary-layer.md"), "w") as f:
        f.write(text)


if __name__ == "__main__":
    main()
