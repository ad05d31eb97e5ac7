#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Whether a full LES case's seeded start develops turbulence that the wave sustains: the resolved velocity
fluctuations of fluid-only LES runs over the bed held still (scripts/check-les-turbulence runs them), with the wave
from one or more start times and, for reference, at rest (the same seed with no shear to feed it).

At each write time, per horizontal layer of cells (horizontal means <.> over the layer, f' = f - <f>):
    E_res = (<u'u'> + <v'v'> + <w'w'>) / 2      the resolved fluctuations' kinetic energy (m^2/s^2)
    k_sgs = <k>                                  the kEqn model's subgrid energy (m^2/s^2)
    P     = -<u'v'> d<u>/dy                      the shear's production of E_res (m^2/s^3)
each as a volume-weighted mean over the seeded band y_b < y < y_b + 3 delta (the seed's envelope), with, at
y_b + delta (the seed's peak), the resolved Reynolds stress -rho <u'v'> against the total stress there by the
momentum integral above it (tools/wave_bl.py's bed_shear with that height for the bed's): the share of the
momentum flux that the resolved eddies carry (none in a laminar layer). Each run's growth rate is the least-squares
slope of ln E_res over its second half (1/s): negative is decay; the same of E_res + k_sgs beside it (but the
kEqn model makes k_sgs of the mean shear too, laminar or not, so only the resolved figure tells eddies).

Verdict, per run with the wave: the resolved fluctuations are sustained when E_res at the end is at least its
value at the first write (after the first steps' projection has removed the seed's divergent part) and its growth
rate over the second half is not negative; the run at rest must decay by the same two measures, or the measures
could not tell.

Writes OUT/les-turbulence.json, OUT/les-turbulence.md and OUT/les-turbulence.png.

Usage: tools/les-turbulence-report.py --case NAME --wave RUN [RUN ...] --still RUN --out DIR [--command TEXT]
                                      [--wall-time TEXT]
"""
import argparse
import importlib.util
import json
import math
import os
import re
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import wave_bl  # noqa: E402
from foam_files import read_field, read_points  # noqa: E402


def generator():
    """tools/sheetflow-case.py as a module: the cases' bed tops and the seed's height scale."""
    spec = importlib.util.spec_from_file_location(
        "sheetflow_case", os.path.join(os.path.dirname(os.path.abspath(__file__)), "sheetflow-case.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def layer_statistics(u, k, layer, counts):
    """Per layer: the mean velocity (layers, 3), the resolved variances (layers, 3), <u'v'> and <k>."""
    mean = np.stack([np.bincount(layer, weights=u[:, i]) / counts for i in range(3)], axis=1)
    fluct = u - mean[layer]
    var = np.stack([np.bincount(layer, weights=fluct[:, i] ** 2) / counts for i in range(3)], axis=1)
    uv = np.bincount(layer, weights=fluct[:, 0] * fluct[:, 1]) / counts
    return mean, var, uv, np.bincount(layer, weights=k) / counts


def run_series(run, y_bed, delta):
    """The run's times and, at each, the band means and the stresses at y_b + delta (module doc), with the
    profiles of the first and last writes."""
    centres = read_field(os.path.join(run, "0", "C"))
    volumes = read_field(os.path.join(run, "0", "V"))[:, 0]
    layer, y, layer_volume = wave_bl.layers_of(centres[:, 1], volumes)
    counts = np.bincount(layer)
    points_y = read_points(os.path.join(run, "constant", "polyMesh", "points"))[:, 1]
    dy = layer_volume / (volumes.sum() / np.ptp(points_y))  # a layer's volume over the box's area
    band = (y > y_bed) & (y < y_bed + 3 * delta)
    if not band.any():
        raise SystemExit(f"les-turbulence-report: {run}: no layer between y_b = {y_bed:g} m and y_b + 3 delta")
    w_band = layer_volume[band] / layer_volume[band].sum()
    times = sorted((float(t), t) for t in os.listdir(run) if re.fullmatch(r"[0-9.e+-]+", t) and os.path.isfile(
        os.path.join(run, t, "U")))
    # the run's writes have uniform/time; its start (0, or the copy of 0 at a later start) has not
    written = [os.path.isdir(os.path.join(run, name, "uniform")) for _, name in times]
    start = max((t for (t, _), w in zip(times, written) if not w), default=times[0][0])
    times = [(t, name) for (t, name), w in zip(times, written) if w and t > start]
    if len(times) < 4:
        raise SystemExit(f"les-turbulence-report: {run}: {len(times)} writes after the start; at least 4 are needed")
    eps_f = read_field(os.path.join(run, times[0][1], "epsf"))[:, 0]
    eps_layer = np.bincount(layer, weights=eps_f) / counts
    rows, means, profiles = [], [], {}
    for i, (t, name) in enumerate(times):
        u = read_field(os.path.join(run, name, "U"))
        k = read_field(os.path.join(run, name, "k"))[:, 0]
        mean, var, uv, k_layer = layer_statistics(u, k, layer, counts)
        energy = 0.5 * var.sum(axis=1)
        shear = np.gradient(mean[:, 0], y)
        production = -uv * shear
        rows.append(dict(t=t, e_res=float(energy[band] @ w_band), k_sgs=float(k_layer[band] @ w_band),
                         production=float(production[band] @ w_band),
                         uv_peak=float(np.interp(y_bed + delta, y, uv)),
                         shear_peak=float(np.interp(y_bed + delta, y, shear))))
        means.append(mean[:, 0])
        if i in (0, len(times) - 1):
            profiles["first" if i == 0 else "last"] = dict(y=y - y_bed, u_rms=np.sqrt(var.sum(axis=1) / 3), uv=uv)
    t = np.array([r["t"] for r in rows])
    means = np.array(means)
    drive = open(os.path.join(run, "constant", "driveProperties")).read()
    still = all(float(v) == 0 for v in re.findall(r"\bu[12]\s+([-+0-9.eE]+)\s*;", drive))
    if not still:
        # the total stress at y_b + delta: the momentum integral above that height, with the drive's
        _, tau = wave_bl.bed_shear(t, y, dy, np.tile(eps_layer, (len(t), 1)), means, y_bed + delta)
        for r, value in zip(rows[1:-1], tau):
            r["tau_total_peak"] = float(value)
    # the last write with the total stress (the momentum integral's central difference leaves out the last)
    stressed = next((r for r in reversed(rows) if "tau_total_peak" in r), None)
    stress = None if stressed is None else (-wave_bl.RHO_F * stressed["uv_peak"], stressed["tau_total_peak"])
    e = np.array([r["e_res"] for r in rows])
    total = e + np.array([r["k_sgs"] for r in rows])
    half = t >= t[0] + (t[-1] - t[0]) / 2
    return dict(run=os.path.basename(run.rstrip("/")), start=start, rows=rows,
                growth_rate=float(np.polyfit(t[half], np.log(e[half]), 1)[0]), end_over_first=float(e[-1] / e[0]),
                total_growth_rate=float(np.polyfit(t[half], np.log(total[half]), 1)[0]),
                total_end_over_first=float(total[-1] / total[0]), profiles=profiles, at_rest=still,
                stress_pa=stress)


def verdict(series):
    return series["end_over_first"] >= 1.0 and series["growth_rate"] >= 0.0


def figure(path, name, series):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax_e, ax_u, ax_s) = plt.subplots(1, 3, figsize=(15, 4.6))
    for s in series:
        t = np.array([r["t"] for r in s["rows"]]) - s["start"]
        label = "at rest" if s["at_rest"] else f"wave from t = {s['start']:g} s (t/T = {s['start'] / wave_bl.PERIOD:g})"
        ax_e.semilogy(t, [r["e_res"] for r in s["rows"]], label=label + " (resolved)")
        ax_e.semilogy(t, [r["k_sgs"] for r in s["rows"]], ls=":", color=ax_e.lines[-1].get_color(),
                      label=label + " (subgrid k)")
        first, last = s["profiles"]["first"], s["profiles"]["last"]
        color = ax_e.lines[-1].get_color()
        ax_u.plot(first["u_rms"], first["y"] * 1e3, color=color, ls="--")
        ax_u.plot(last["u_rms"], last["y"] * 1e3, color=color, label=label)
        ax_s.plot(-last["uv"] * wave_bl.RHO_F, last["y"] * 1e3, color=color, label=label)
    ax_e.set_xlabel("t - t0 (s)")
    ax_e.set_ylabel("band mean, y_b < y < y_b + 3 delta (m^2/s^2)")
    ax_e.set_title(f"{name}: fluctuations' energy")
    ax_e.legend(fontsize=7)
    for ax in (ax_u, ax_s):
        ax.set_ylim(-2, 30)
        ax.set_ylabel("y - y_b (mm)")
        ax.axhline(0, color="k", lw=0.5)
    ax_u.set_xlabel("u_rms = sqrt(<u_i'u_i'> / 3) (m/s): first write dashed, last solid")
    ax_s.set_xlabel("resolved Reynolds stress -rho <u'v'> at the last write (Pa)")
    ax_u.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--case", required=True)
    p.add_argument("--wave", nargs="+", required=True, help="the runs with the wave")
    p.add_argument("--still", required=True, help="the run at rest")
    p.add_argument("--out", required=True)
    p.add_argument("--command", default="")
    p.add_argument("--wall-time", default="")
    a = p.parse_args()
    gen = generator()
    if a.case not in gen.CASES:
        p.error(f"--case {a.case}: not one of {', '.join(sorted(gen.CASES))}")
    y_bed, delta = gen.bed_top(gen.CASES[a.case]), gen.LES_PERTURBATION_DELTA
    series = [run_series(run, y_bed, delta) for run in a.wave] + [run_series(a.still, y_bed, delta)]
    if not series[-1]["at_rest"]:
        p.error(f"--still {a.still}: its fluid is not at rest (a run of --fluid-check LES --still)")
    waves, rest = series[:-1], series[-1]
    summary = dict(case=a.case, y_bed_m=y_bed, delta_m=delta, band_m=[y_bed, y_bed + 3 * delta],
                   reference_decays=not verdict(rest), runs=[])
    for s in series:
        rows = s["rows"]
        summary["runs"].append(dict(
            run=s["run"], start_s=s["start"], end_s=rows[-1]["t"], at_rest=s["at_rest"],
            e_res_first=rows[0]["e_res"], e_res_end=rows[-1]["e_res"], end_over_first=s["end_over_first"],
            growth_rate_second_half_per_s=s["growth_rate"], k_sgs_end=rows[-1]["k_sgs"],
            total_end_over_first=s["total_end_over_first"],
            total_growth_rate_second_half_per_s=s["total_growth_rate"],
            resolved_stress_share_end=None if s["stress_pa"] is None else s["stress_pa"][0] / s["stress_pa"][1],
            production_end=rows[-1]["production"], sustained=None if s["at_rest"] else verdict(s),
            series=rows))
    summary["sustained_from_s"] = [s["start"] for s in waves if verdict(s)] if summary["reference_decays"] else []
    summary["decaying_from_s"] = [s["start"] for s in waves if not verdict(s)]
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "les-turbulence.json"), "w") as f:
        json.dump(summary, f, indent=1)
    figure(os.path.join(a.out, "les-turbulence.png"), a.case, series)
    lines = [f"# {a.case}: does the seeded LES start stay turbulent?", "",
             f"Written by `tools/les-turbulence-report.py` (`{a.command}`). Fluid-only kEqn LES on the case's whole "
             f"mesh over its bed held still (porous, up to y_b = {y_bed * 1e3:.3f} mm), started as the case's "
             "Allrun starts it: the precursor's boundary layer (the case's RANS column over the same bed) at the "
             "start's phase, and the seed of `tools/perturb-velocity.py` on it; beside them the same seed in fluid "
             f"at rest. Band: y_b to y_b + 3 delta = {3 * delta * 1e3:g} mm above the bed.", "",
             "| run | t (s) | E_res first / end (m^2/s^2) | end / first | growth, 2nd half (1/s) | k_sgs end | "
             "E_res + k_sgs: end / first, growth (1/s) | P end (m^2/s^3) | -rho<u'v'> / tau at y_b + delta | "
             "resolved fluctuations |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for s, r in zip(series, summary["runs"]):
        share = "-" if s["stress_pa"] is None else f"{s['stress_pa'][0]:.3g} / {s['stress_pa'][1]:.3g} Pa"
        state = ("reference: " + ("decays" if summary["reference_decays"] else "does NOT decay")) if s["at_rest"] \
            else ("sustained" if r["sustained"] else "decays")
        lines.append(f"| {'at rest' if s['at_rest'] else 'wave'} | {r['start_s']:g}-{r['end_s']:g} | "
                     f"{r['e_res_first']:.3g} / {r['e_res_end']:.3g} | {r['end_over_first']:.3g} | "
                     f"{r['growth_rate_second_half_per_s']:+.3g} | {r['k_sgs_end']:.3g} | "
                     f"{r['total_end_over_first']:.3g}, {r['total_growth_rate_second_half_per_s']:+.3g} | "
                     f"{r['production_end']:.3g} | {share} | {state} |")
    lines += ["", "Verdict (the tool's doc): the resolved fluctuations are sustained when the band's E_res ends at "
              "least at its first write's and does not fall over the run's second half, and the run at rest falls by "
              "both. **" + ("The run at rest does not decay by these measures: they cannot tell." if not
                            summary["reference_decays"] else
                            f"Sustained in the run(s) from t = {', '.join(f'{t:g}' for t in summary['sustained_from_s']) or '(none)'} s; "
                            f"decaying in the run(s) from t = {', '.join(f'{t:g}' for t in summary['decaying_from_s']) or '(none)'} s.") + "**", "",
              "![fluctuations](les-turbulence.png)", "", a.wall_time, ""]
    with open(os.path.join(a.out, "les-turbulence.md"), "w") as f:
        f.write("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
