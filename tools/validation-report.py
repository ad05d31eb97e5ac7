#!/usr/bin/python3
# SPDX-License-Identifier: GPL-3.0-or-later
"""Write the validation report of a sheet-flow run against the paper's numbers: report.md (Markdown with the
figures of tools/sedi-plot.py beside it) and summary.json (the figures in machine-readable form), from the tables
that sedi-post wrote into POST (transport, layers, profiles, densities) and the run's timing files.
scripts/validate runs the case, sedi-post, sedi-plot and this.

Usage: tools/validation-report.py CASE_DIR POST_DIR --case 1|2 [--out DIR]   (default DIR: POST_DIR)

summary.json holds, in the units its keys name (null where the run cannot give a value; the report and
"null_reasons" say why):
  net_transport_mm2_s, net_transport_stderr_mm2_s  the mean of the measured periods' mean q_sf, std / sqrt(n)
  periods_measured, spinup_periods                  from sedi-post transport (given, or its automatic spin-up:
                                                    the first period k >= 1 whose mean q_sf and crest tau_b the
                                                    next period's are within 10% of)
  qsf_peak_phase, qsf_peak_mm2_s                    the peak of the phase-averaged q_sf (Eq. 9)
  grain_flux_at_peak_mm2_s, grain_flux_peak_phase   the grains' own flux at q_sf's peak, and where it peaks
  still_bed_floor_mm2_s                             the still-bed floor at q_sf's peak: the phase-averaged q_sf of
                                                    the run of the bed held still, from OUT/held-still.json
  crest_bed_shear_pa                                the peak of the phase-averaged bed shear stress (the
                                                    momentum integral of tools/wave_bl.py under the run's wave:
                                                    POST/bed_shear.dat of tools/bed-shear.py)
  bed_shear_phase_lead_deg                          its first harmonic's lead over u1 sin(wt) (whole periods)
  bl_height_mm, bl_height_no_overshoot              the first maximum of U_f,x at t/T = 0.25 above the bed top;
                                                    without an overshoot (no_overshoot true) the lowest height
                                                    within 0.1% of the largest velocity above the bed
  voronoi_peak, cn_peak                             peaks of the interior mobile grains' densities at phase 0
                                                    (Voronoi bins of 0.005)
  contact_force_peak_log                            F_n / m g at the peak of the per-contact density on log10
                                                    bins, phase 0
  law_wave_friction_{peak,net}_mm2_s                Ribberink's quasi-steady law under Swart's wave-friction
                                                    stress (k_s = 2.5 d) of the case's free stream
                                                    (tools/transport_law.py): the experiments' conditions
  law_from_bed_shear_{peak,net}_mm2_s               the same law under the run's phase-averaged tau_b(t)
  law_shields_of_qsf_peak                           the Shields number at which the law gives the run's peak
  trough_bed_shear_pa, wave_friction_trough_pa      the offshore crest (the minimum, Pa) of the run's
                                                    phase-averaged tau_b (whole periods) and of Swart's stress
  cubic_net_from_qsf_peak_mm2_s                     the net rate of a q_sf(t) that follows u|u|^2 from the peak
  wall_s_per_period, wall_split                     the run's cost: wall seconds per simulated period, and the
                                                    fractions of its parts
Phase averages are over the measured periods (after the spin-up) when there are any, else over all snapshots
(the report says which).

With --held-still, CASE_DIR is a run of the bed held still (scripts/validate -held-still), and the report is
held-still.md and held-still.json instead: its phase-averaged q_sf (the still-bed floor: floor_phase,
floor_mm2_s), the largest |grains' own flux| (zero for a bed that does not move), and the boundary layer's
figures over the still grains.
"""
import argparse
import glob
import json
import math
import os
import re
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import transport_law  # noqa: E402
import wave_bl  # noqa: E402

PERIOD = 5.0
# The paper's numbers (Sun & Xiao, sheet flow, section 4) and the experiments it cites (O'Donoghue & Wright).
PAPER = {
    1: {"net": 53.0, "experiment": 56.0, "d": 0.27e-3},
    2: {"net": 44.0, "experiment": 45.0, "d": 0.46e-3},
}
# The gates of issue 13 for the boundary layer (tools/wave_bl.py; a turbulent layer passes them, a laminar one not).
GATES = {"crest_bed_shear_pa": f"at least {wave_bl.GATES['crest_bed_shear_pa']:g} Pa (laminar about 1.5)",
         "bed_shear_phase_lead_deg": "{:g}-{:g} (laminar 45)".format(*wave_bl.GATES["lead_deg"]),
         "bl_height_mm": f"at least {wave_bl.GATES['bl_height_mm']:g} mm (laminar about 3)"}


def table(path):
    """A sedi-post table: (column names, data, comment lines)."""
    lines = open(path).read().splitlines()
    comments = [line[2:] for line in lines if line.startswith("# ")]
    return comments[-1].split(), np.loadtxt(path, ndmin=2), comments[:-1]


def columns(path):
    names, t, _ = table(path)
    return {n: t[:, k] for k, n in enumerate(names)}


def summary(path):
    """A sedi-post summary (key value lines) as a dict of strings."""
    return dict(line.split(" ", 1) for line in open(path).read().splitlines() if " " in line)


def phase_of(path):
    return float(re.search(r"phase_([0-9.]+)\.(dat|txt)$", path).group(1))


class Basis:
    """Which samples the phase averages take: those in the measured periods (k T < t <= (k + 1) T for the periods
    after the spin-up), or all when there are none; and the phase bins, one per write interval."""

    def __init__(self, t, measured_periods):
        self.periods = measured_periods
        gaps = np.diff(t)
        self.dt = float(np.median(gaps[gaps > 0])) if len(t) > 1 else PERIOD / 100
        self.bins = max(1, int(round(PERIOD / self.dt)))
        if measured_periods:
            lo, hi = min(measured_periods) * PERIOD, (max(measured_periods) + 1) * PERIOD
            self.text = (f"the measured periods {min(measured_periods)}-{max(measured_periods)} "
                         f"(t = {lo:g}-{hi:g} s)")
            self.window = (lo, hi)
        else:
            self.text = "all of the run's snapshots (no measured period)"
            self.window = (-np.inf, np.inf)

    def select(self, t):
        lo, hi = self.window
        tol = 1e-6 * PERIOD
        return (t > lo + tol) & (t <= hi + tol) if np.isfinite(lo) else np.ones(len(t), bool)

    def bin_of(self, t):
        return wave_bl.phase_bin(t, self.bins, PERIOD)

    def average(self, t, values):
        """The phase average of values (n, ...) sampled at t: (phases t/T, means) of the bins that hold samples."""
        keep = self.select(t)
        b = self.bin_of(t[keep])
        v = np.asarray(values)[keep]
        used = np.unique(b)
        return used / self.bins, np.array([v[b == k].mean(axis=0) for k in used])


def timing(case_dir):
    """The run's cost from postProcessing/timing/*/timing.dat (cumulative wall seconds per part at each write
    time, one file per start): the wall seconds actually spent (reruns of a restart included), per part, and
    per simulated period."""
    files = sorted(glob.glob(os.path.join(case_dir, "postProcessing", "timing", "*", "timing.dat")))
    if not files:
        return None
    names = open(files[0]).read().splitlines()[1].lstrip("# ").split()[2:]
    rows = []  # (end time, simulated seconds, wall seconds per part) of each interval between rows
    for path in files:
        t = np.loadtxt(path, ndmin=2)
        if not len(t):
            continue
        start = float(os.path.basename(os.path.dirname(path)))
        previous_time, previous = start, np.zeros(len(names))
        for row in t:
            rows.append((row[0], row[0] - previous_time, row[2:] - previous))
            previous_time, previous = row[0], row[2:]
    if not rows:
        return None
    ends = np.array([r[0] for r in rows])
    simulated = sum(r[1] for r in rows)
    parts = np.sum([r[2] for r in rows], axis=0)
    per_period = {}
    for end, _, wall in rows:
        per_period.setdefault(int(math.ceil(end / PERIOD - 1e-6)) - 1, []).append(wall.sum())
    last = ends.max()
    whole = {k: float(np.sum(v)) for k, v in per_period.items() if (k + 1) * PERIOD <= last + 1e-6 * PERIOD}
    total = float(parts.sum())
    if whole:
        per = float(np.mean(list(whole.values())))
        basis = f"the mean of {len(whole)} whole period(s) simulated"
    else:
        per = total / simulated * PERIOD if simulated > 0 else None
        basis = f"extrapolated from {simulated:.4g} s simulated (less than a period)"
    return {"files": len(files), "total": total, "simulated": simulated, "parts": dict(zip(names, parts)),
            "per_period": per, "basis": basis, "whole": whole, "end": float(last)}


def boundary_layer(post, basis, y0, give, values, reasons):
    """The wave boundary layer's figures from POST/layers.dat (given to `give`) and the report's lines on them:
    the crest bed shear stress and its first harmonic's lead (the momentum integral above y0: POST/bed_shear.dat of
    tools/bed-shear.py), and the
    height of the first maximum of U_f,x at t/T = 0.25. Returns the lines and the phase-averaged bed shear stress
    (phases t/T, Pa), None without 3 snapshots."""
    times, y, _, _, u, _ = wave_bl.read_layers(os.path.join(post, "layers.dat"))
    shear_path = os.path.join(post, "bed_shear.dat")
    if len(times) >= 3:
        if not os.path.exists(shear_path):
            sys.exit(f"validation-report: {shear_path} is missing: run tools/bed-shear.py {post} first")
        shear = columns(shear_path)
        t_mid, tau = shear["t"], shear["tau_b"]
        ph_tau, tau_avg = basis.average(t_mid, tau)
        kt = int(np.argmax(tau_avg))
        give("crest_bed_shear_pa", float(tau_avg[kt]))
        keep = basis.select(t_mid)
        try:
            give("bed_shear_phase_lead_deg", float(wave_bl.harmonic_lead_deg(t_mid[keep], tau[keep])))
        except ValueError as e:
            give("bed_shear_phase_lead_deg", None, str(e))
        crest_phase = float(ph_tau[kt])
        tau_phase = (ph_tau, tau_avg)
    else:
        give("crest_bed_shear_pa", None, f"the bed shear stress needs 3 snapshots, the run has {len(times)}")
        give("bed_shear_phase_lead_deg", None, reasons["crest_bed_shear_pa"])
        crest_phase = None
        tau_phase = None
    ph_u, u_avg = basis.average(times, u)
    near = int(np.argmin(np.abs(ph_u - 0.25)))
    if len(ph_u) and abs(ph_u[near] - 0.25) <= 0.5 / basis.bins + 1e-9:
        profile = u_avg[near]
        height = wave_bl.bl_height(y, profile, y0)
        values["bl_height_no_overshoot"] = height is None
        if height is None:
            # no overshoot: the layer fills the column; its height is where it reaches its free stream
            height = wave_bl.layer_top(y, profile, y0)
        if height is not None:
            give("bl_height_mm", 1e3 * height)
        else:
            give("bl_height_mm", None, "no layer of the profile at t/T = 0.25 lies above the bed top")
    else:
        give("bl_height_mm", None, f"no snapshot at t/T = 0.25 in {basis.text}")
        values["bl_height_no_overshoot"] = False
    lines = ["## Wave boundary layer", "",
              "The bed shear stress tau_b by the momentum integral above the initial bed top (tools/wave_bl.py "
              "under the run's wave, constant/driveProperties: bed_shear.dat of tools/bed-shear.py), "
              "phase-averaged over " + basis.text + ".", "",
              "| | gate (issue 13) | this run |", "| --- | --- | --- |"]
    for key, label in [("crest_bed_shear_pa", "crest bed shear stress (Pa)"),
                       ("bed_shear_phase_lead_deg", "phase lead of tau_b's first harmonic over u1 sin(wt) (deg)"),
                       ("bl_height_mm", "first maximum of U_f,x at t/T = 0.25 above the bed top (mm)")]:
        v = values[key]
        shown = (f"{v:.2f}" + (f" at t/T = {crest_phase:.3f}" if key == "crest_bed_shear_pa" else "")
                 + (" (no overshoot: the layer fills the column; the lowest height within 0.1% of the largest "
                    "velocity above the bed, a bound the domain sets)"
                    if key == "bl_height_mm" and values.get("bl_height_no_overshoot") else "")
                 if v is not None else f"not available: {reasons[key]}")
        lines.append(f"| {label} | {GATES[key]} | {shown} |")
    lines += [""]
    return lines, tau_phase


# The paper's free stream sampled evenly over a period, for the estimates from it (m/s).
WAVE = wave_bl.free_stream_period(period=PERIOD)


def wave_friction_estimate(d):
    """Ribberink's law under Swart's wave-friction stress of the paper's free stream (k_s = KS_OVER_D d) for grains
    of d (m): (the stress's crest and trough (Pa), the peak and the net rate (m^2/s))."""
    tau = transport_law.wave_friction_stress(WAVE, transport_law.KS_OVER_D * d, wave_bl.U1, PERIOD)
    return (float(tau.max()), float(tau.min()), *transport_law.period_estimate(tau, d))


def transport_estimates(tau_phase, d, basis, give, values, reasons):
    """Independent estimates of the transport (tools/transport_law.py; given to `give`) and the report's lines on
    them: Ribberink's quasi-steady law driven by the run's own phase-averaged bed shear stress (over a whole
    period of phases only: a net rate over part of one is no net rate), the same law under Swart's wave-friction
    stress of the case's free stream (the experiments' conditions), the Shields number at which the law gives the
    run's own q_sf peak, and the net rate that the run's peak implies if q_sf followed u|u|^2 (= u^3)."""
    crest_wave, trough_wave, wave_peak, wave_net = wave_friction_estimate(d)
    give("law_wave_friction_net_mm2_s", wave_net * 1e6)
    give("law_wave_friction_peak_mm2_s", wave_peak * 1e6)
    give("wave_friction_trough_pa", trough_wave)
    if tau_phase is None:
        for key in ("law_from_bed_shear_net_mm2_s", "law_from_bed_shear_peak_mm2_s", "trough_bed_shear_pa"):
            give(key, None, reasons["crest_bed_shear_pa"])
    else:
        own_peak, own_net = transport_law.period_estimate(tau_phase[1], d)
        give("law_from_bed_shear_peak_mm2_s", own_peak * 1e6)
        # a net rate, and the offshore crest, of whole measured periods only: without them the phase averages
        # mix the spin-up's periods with the last one's part
        if not basis.periods:
            partial = "no measured period: the phase averages over all snapshots mix the spin-up and part periods"
        elif len(tau_phase[0]) != basis.bins:
            partial = f"the bed shear stress covers {len(tau_phase[0])} of the period's {basis.bins} phases"
        else:
            partial = None
        give("law_from_bed_shear_net_mm2_s", own_net * 1e6 if partial is None else None, partial)
        # the offshore crest: the law's net rate is the difference of its onshore and offshore halves, so the
        # stress's asymmetry (crest over |trough|) sets it as much as the crest does
        give("trough_bed_shear_pa", float(tau_phase[1].min()) if partial is None else None, partial)
    peak = values["qsf_peak_mm2_s"] * 1e-6
    give("law_shields_of_qsf_peak", transport_law.shields_of_rate(peak, d))
    give("cubic_net_from_qsf_peak_mm2_s", transport_law.cubic_net_over_peak(WAVE) * peak * 1e6)
    shown = lambda key: (f"{values[key]:.1f} mm^2/s" if values[key] is not None  # noqa: E731
                         else f"not available: {reasons[key]}")
    net = values["net_transport_mm2_s"]
    crest = values["crest_bed_shear_pa"]
    cases = "; ".join(f"Case {k} {wave_friction_estimate(p['d'])[3] * 1e6:.0f} mm^2/s against the measured "
                      f"{p['experiment']:g}" for k, p in sorted(PAPER.items()))
    trough = values["trough_bed_shear_pa"]
    crest_shown = f"{crest:.2f}" if crest is not None else f"not available: {reasons['crest_bed_shear_pa']}"
    if trough is None:
        trough_shown = f"not available: {reasons['trough_bed_shear_pa']} |"
    else:
        trough_shown = f"{trough:.2f} | " + (f"{crest / -trough:.2f}" if crest is not None and trough < 0 else "")
    scale = (transport_law.RHO_S - transport_law.RHO_F) * transport_law.G * d
    lines = ["## Independent estimates", "",
             "Ribberink's (1998) quasi-steady law for oscillatory sheet flow, q = 11 sqrt((s - 1) g d^3) "
             "(|theta| - 0.05)^1.65 sign(theta), theta = tau_b / ((rho_s - rho) g d) (tools/transport_law.py), "
             f"under two stresses: Swart's wave friction rho f_w u|u| / 2 of the free stream with k_s = "
             f"{transport_law.KS_OVER_D:g} d (f_w = "
             f"{transport_law.swart_friction(transport_law.KS_OVER_D * d, wave_bl.U1, PERIOD):.4f}; for the "
             f"paper's cases: {cases}, the scale of the measured rates but not their order), and this "
             f"run's own bed shear stress tau_b(t), phase-averaged over {basis.text}. Beside them: the net rate "
             f"that q_sf would have if it followed u|u|^2 from this run's peak (net = "
             f"{transport_law.cubic_net_over_peak(WAVE):.4f} of the peak for this wave: 3 u1^2 u2 / 4 over "
             "(u1 + u2)^3), and the Shields number at which the law gives this run's peak.", "",
             "| | peak (mm^2/s) | net (mm^2/s) |", "| --- | --- | --- |",
             f"| the law, wave friction (crest {crest_wave:.1f} Pa) | {shown('law_wave_friction_peak_mm2_s')} | "
             f"{shown('law_wave_friction_net_mm2_s')} |",
             "| the law, this run's tau_b" + (f" (crest {crest:.1f} Pa)" if crest is not None else "") + " | "
             f"{shown('law_from_bed_shear_peak_mm2_s')} | {shown('law_from_bed_shear_net_mm2_s')} |",
             f"| u\\|u\\|^2 from this run's q_sf peak | {values['qsf_peak_mm2_s']:.1f} mm^2/s | "
             f"{shown('cubic_net_from_qsf_peak_mm2_s')} |",
             f"| this run (Eq. 9) | {values['qsf_peak_mm2_s']:.1f} mm^2/s | "
             + (f"{net:.1f} mm^2/s" if net is not None else f"not available: {reasons['net_transport_mm2_s']}")
             + " |", "",
             "The law's net rate is what is left of its onshore half after its offshore half, so it follows the "
             "stress's asymmetry: the onshore crest over the offshore one, crest / |trough|. A quasi-steady stress "
             "(wave friction, u|u|) squares the free stream's asymmetry; a stress linear in u (an eddy viscosity "
             "steady over the period) keeps about the free stream's own, the laminar Stokes layer less (1.33: each "
             "harmonic leads by 45 degrees of its own phase, tools/wave_bl.py).", "",
             "| bed shear stress | crest (Pa) | trough (Pa) | crest / \\|trough\\| |", "| --- | --- | --- | --- |",
             f"| wave friction | {crest_wave:.2f} | {trough_wave:.2f} | {crest_wave / -trough_wave:.2f} |",
             f"| this run | {crest_shown} | {trough_shown} |",
             f"| for scale: the free stream u (m/s), which a stress linear in u follows | {WAVE.max():.2f} | "
             f"{WAVE.min():.2f} | {WAVE.max() / -WAVE.min():.2f} |", "",
             f"The law gives this run's q_sf peak at theta = {values['law_shields_of_qsf_peak']:.2f} "
             f"(tau_b = {values['law_shields_of_qsf_peak'] * scale:.1f} Pa)"
             + (f", against the run's crest theta of {transport_law.shields(crest, d):.2f}" if crest is not None
                else "") + ".", ""]
    return lines


def held_still_transport(values, phases, avg, tr, y0, d, basis, out, floor_at):
    """The held-still report's transport lines: the floor (its q_sf) at the phases, the grains' own flux, which a
    bed that does not move must not have (recorded as grain_flux_max_abs_mm2_s), and, where the case's report
    (OUT/summary.json) is there, the floor at its q_sf peak (floor_at_case_peak_mm2_s, case_qsf_peak_mm2_s)."""
    values["grain_flux_max_abs_mm2_s"] = float(np.abs(tr["grain_flux"]).max() * 1e6)
    values["grain_velocity_flux_max_abs_mm2_s"] = float(np.abs(tr["q_sf_grain_velocity"]).max() * 1e6)
    lines = ["## The still-bed floor", "",
             f"y = 0 is the initial bed top y0 = {y0 * 1e3:.3f} mm ({y0 / d:.2f} d, d = {d * 1e3:.3g} mm). The "
             f"bed's grains are held still (in.lammps: sedi_held_still 1) under the case's wave, fluid and coupling; "
             f"phase averages over {basis.text}.", "",
             f"The grains' own flux: at most {values['grain_flux_max_abs_mm2_s']:.3g} mm^2/s in magnitude, with "
             f"U_s,x {values['grain_velocity_flux_max_abs_mm2_s']:.3g} mm^2/s (a bed that does not move: 0).", "",
             "| t/T | floor: q_sf of the bed held still (Eq. 9, mm^2/s) | total load (mm^2/s) |", "| --- | --- | --- |"]
    for ph in np.arange(0.0, 1.0, 0.05):  # the sampled phases nearest to every 0.05 of the period
        gap = np.abs((phases - ph + 0.5) % 1.0 - 0.5)
        j = int(np.argmin(gap))
        if gap[j] <= 0.5 / basis.bins + 1e-9:
            lines.append(f"| {phases[j]:.2f} | {avg[j, 0] * 1e6:.1f} | {avg[j, 3] * 1e6:.1f} |")
    k = int(np.argmax(avg[:, 0]))
    lines += ["", f"Its peak: {avg[k, 0] * 1e6:.1f} mm^2/s at t/T = {phases[k]:.2f}. The case's report "
              "(report.md) reads the floor at its own q_sf peak's phase from held-still.json.", ""]
    case_summary = os.path.join(out, "summary.json")
    values["floor_at_case_peak_mm2_s"] = values["case_qsf_peak_mm2_s"] = None
    if os.path.exists(case_summary):
        case = json.load(open(case_summary))
        if case.get("qsf_peak_mm2_s") and case.get("qsf_peak_phase") is not None:
            at = floor_at(case["qsf_peak_phase"]) * 1e6
            values["floor_at_case_peak_mm2_s"], values["case_qsf_peak_mm2_s"] = at, case["qsf_peak_mm2_s"]
            lines += [f"At the case's q_sf peak (summary.json beside this: {case['qsf_peak_mm2_s']:.1f} mm^2/s at "
                      f"t/T = {case['qsf_peak_phase']:.2f}) the floor is {at:.1f} mm^2/s, "
                      f"{at / case['qsf_peak_mm2_s']:.0%} of the peak (gate: at most 15%).", ""]
    return lines


def write_held_still(out, values, reasons, floor, command, lines):
    """held-still.md and held-still.json: the floor's phase curve and the boundary layer over the still grains."""
    keep = ("wall_s_per_period", "wall_split", "periods_measured", "spinup_periods", "grain_flux_max_abs_mm2_s",
            "grain_velocity_flux_max_abs_mm2_s", "crest_bed_shear_pa", "bed_shear_phase_lead_deg", "bl_height_mm",
            "bl_height_no_overshoot", "floor_at_case_peak_mm2_s", "case_qsf_peak_mm2_s")
    record = {k: values.get(k) for k in keep}
    record.update(command=command, floor_phase=[float(x) for x in floor["phase"]],
                  floor_mm2_s=[float(x) * 1e6 for x in floor["q_sf"]],
                  null_reasons={k: v for k, v in reasons.items() if k in keep})
    if reasons:
        lines += ["## Not available", ""] + [f"- {k}: {v}" for k, v in sorted(record["null_reasons"].items())] + [""]
    with open(os.path.join(out, "held-still.md"), "w") as f:
        f.write("\n".join(lines))
    with open(os.path.join(out, "held-still.json"), "w") as f:
        json.dump(record, f, indent=2, sort_keys=True)
        f.write("\n")
    print(os.path.join(out, "held-still.md"))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("case_dir")
    p.add_argument("post")
    p.add_argument("--case", type=int, choices=(1, 2), required=True)
    p.add_argument("--name", default=None, help="the case's name for the title (default: CASE_DIR's folder name)")
    p.add_argument("--command", default=None, help="the command that reproduces the run, for the report")
    p.add_argument("--out", default=None, help="folder of report.md and summary.json (default: POST)")
    p.add_argument("--held-still", action="store_true",
                   help="CASE_DIR is a run of the bed held still: write held-still.{md,json} (its q_sf: the floor)")
    a = p.parse_args()
    paper = PAPER[a.case]
    out = a.out or a.post
    os.makedirs(out, exist_ok=True)
    values, reasons = {}, {}

    def give(key, value, reason=None):
        values[key] = value if (value is None or not isinstance(value, float) or math.isfinite(value)) else None
        if values[key] is None:
            reasons[key] = reason or "not computed"

    name = a.name or os.path.basename(os.path.abspath(a.case_dir))
    lines = [f"# The bed of {name} held still: the still-bed floor of Eq. 9" if a.held_still else
             f"# Validation: {name} against the paper (Case {a.case})", ""]
    if a.command:
        lines += [f"Rerun: `{a.command}`", ""]

    # ---- the run's cost
    cost = timing(a.case_dir)
    if cost:
        split = {k: v / cost["total"] for k, v in cost["parts"].items()} if cost["total"] > 0 else {}
        give("wall_s_per_period", cost["per_period"], "no timing")
        values["wall_split"] = split
        lines += [f"Simulated up to t = {cost['end']:.4g} s (t/T = {cost['end'] / PERIOD:.3f}) in {cost['files']} "
                  f"start(s); wall time {cost['total']:.0f} s ({cost['total'] / 3600:.2f} h: what the starts spent, "
                  f"reruns included), {cost['per_period'] / 60:.1f} min per period ({cost['basis']}), split "
                  "(slowest rank): " + ", ".join(f"{k} {v:.1%}" for k, v in split.items()) + ".", ""]
        if cost["whole"]:
            lines += ["| period | wall time (min) |", "| --- | --- |"]
            lines += [f"| {k} | {w / 60:.1f} |" for k, w in sorted(cost["whole"].items())] + [""]
    else:
        give("wall_s_per_period", None, "no timing file (postProcessing/timing/*/timing.dat)")
        values["wall_split"] = None

    # ---- transport
    s = summary(os.path.join(a.post, "transport_summary.txt"))
    tr = columns(os.path.join(a.post, "transport.dat"))
    d = float(s["d"])
    y0 = float(s["y0"])
    periods_path = os.path.join(a.post, "transport_periods.dat")
    has_rows = os.path.exists(periods_path) and any(
        line.strip() and not line.startswith("#") for line in open(periods_path))
    per = columns(periods_path) if has_rows else {}
    measured = [int(k) for k, m in zip(per.get("period", []), per.get("measured", [])) if m]
    spin = s.get("spinup_periods", "none").split()
    values["spinup_periods"] = int(spin[0]) if spin[0] != "none" else None
    if values["spinup_periods"] is None:
        reasons["spinup_periods"] = ("the automatic spin-up did not settle: " + " ".join(spin[2:]) if len(spin) > 2
                                     else "no whole period")
    values["periods_measured"] = len(measured)
    net, err = (float(x) for x in s.get("net_q_sf", "nan nan").split())
    why_net = ("the run covers less than one period" if not per else
               "no measured period: " + reasons.get("spinup_periods", "spin-up"))
    give("net_transport_mm2_s", net * 1e6 if measured else None, why_net)
    give("net_transport_stderr_mm2_s", err * 1e6 if len(measured) > 1 else None,
         why_net if not measured else "one measured period: no standard error")
    basis = Basis(tr["t"], measured)
    phases, avg = basis.average(tr["t"], np.stack([tr[k] for k in ("q_sf", "q_sf_grain_velocity", "grain_flux",
                                                                   "total_load")], axis=1))
    k = int(np.argmax(avg[:, 0]))
    kg = int(np.argmax(avg[:, 2]))
    give("qsf_peak_phase", float(phases[k]))
    give("qsf_peak_mm2_s", float(avg[k, 0] * 1e6))
    give("grain_flux_at_peak_mm2_s", float(avg[k, 2] * 1e6))
    give("grain_flux_peak_phase", float(phases[kg]))
    held_path = os.path.join(out, "held-still.json")
    if a.held_still:
        floor = {"phase": phases, "q_sf": avg[:, 0]}
    elif os.path.exists(held_path):
        held = json.load(open(held_path))
        floor = {"phase": np.array(held["floor_phase"]), "q_sf": np.array(held["floor_mm2_s"]) * 1e-6,
                 "source": f"the run of the bed held still ({held['command']}; held-still.md)"}
    else:
        floor = None
    floor_at = (lambda ph: float(np.interp(ph, floor["phase"], floor["q_sf"], period=1.0))) if floor else None
    give("still_bed_floor_mm2_s", floor_at(phases[k]) * 1e6 if floor else None,
         f"no run of the bed held still ({held_path}: scripts/validate {name} -held-still)")
    if a.held_still:
        lines += held_still_transport(values, phases, avg, tr, y0, d, basis, out, floor_at)
        lines += boundary_layer(a.post, basis, y0, give, values, reasons)[0]
        return write_held_still(out, values, reasons, floor, a.command, lines)

    lines += ["## Transport rate", "",
              f"y = 0 is the initial bed top y0 = {y0 * 1e3:.3f} mm of the mesh ({y0 / d:.2f} d, d = "
              f"{d * 1e3:.3g} mm): where the poured bed's horizontally averaged eps_s falls to half its interior "
              "value (the mean over the middle third of the bed).", "",
              f"Spin-up: {s.get('spinup_periods', 'none')}; {len(measured)} period(s) measured. Phase averages "
              f"below are over {basis.text}.", ""]
    ours = (f"{values['net_transport_mm2_s']:.1f} mm^2/s" if values["net_transport_mm2_s"] is not None
            else f"not available: {reasons['net_transport_mm2_s']}")
    if values["net_transport_stderr_mm2_s"] is not None:
        ours += f" +- {values['net_transport_stderr_mm2_s']:.1f} (standard error, {len(measured)} periods)"
    lines += ["| | paper (CFD-DEM) | experiment | this run |", "| --- | --- | --- | --- |",
              f"| net transport rate | {paper['net']:g} mm^2/s | {paper['experiment']:g} mm^2/s | {ours} |",
              f"| peak of q_sf(t) (Eq. 9) | at t/T = 0.21 (onshore) | | {values['qsf_peak_mm2_s']:.1f} mm^2/s at "
              f"t/T = {values['qsf_peak_phase']:.3f} |",
              f"| grains' own flux (sum of V_p u_x / area) | | | {values['grain_flux_at_peak_mm2_s']:.1f} mm^2/s at "
              f"q_sf's peak; peaks at t/T = {values['grain_flux_peak_phase']:.3f} |",
              "| still-bed floor at q_sf's peak | | | " + (
                  f"{values['still_bed_floor_mm2_s']:.1f} mm^2/s ({values['still_bed_floor_mm2_s'] / values['qsf_peak_mm2_s']:.0%} "
                  "of the peak; gate: at most 15%) |" if floor else f"not available: {reasons['still_bed_floor_mm2_s']} |"),
              ""]
    if per:
        crest = "crest_bed_shear" in per
        rule = ("given" if s.get("spinup_periods", "").split()[1:2] == ["given"] else
                "which waits for two consecutive periods whose mean q_sf" + (" and crest tau_b" if crest else "") +
                " agree within 10%")
        lines += ["Each whole period's means (mm^2/s) and crest bed shear stress (Pa); measured: after the spin-up, "
                  f"{rule}:", "",
                  "| period | q_sf (Eq. 9) | with U_s,x | grains' own flux | total load | crest tau_b | measured |",
                  "| --- | --- | --- | --- | --- | --- | --- |"]
        for j in range(len(per["period"])):
            means = " | ".join(f"{per[c][j] * 1e6:.1f}" for c in ("q_sf", "q_sf_grain_velocity", "grain_flux",
                                                                  "total_load"))
            tau = f"{per['crest_bed_shear'][j]:.2f}" if crest and math.isfinite(per["crest_bed_shear"][j]) else "-"
            lines.append(f"| {int(per['period'][j])} | {means} | {tau} | {'yes' if per['measured'][j] else 'no'} |")
        nets = ", ".join(f"{c} {float(s[f'net_{c}'].split()[0]) * 1e6:.1f}" for c in
                         ("q_sf_grain_velocity", "grain_flux", "total_load")
                         if f"net_{c}" in s and measured)
        lines += ["", f"Net rates over the measured periods (mm^2/s): {nets}." if nets else "", ""]
    lines += ["q_sf is the paper's Eq. 9: phi = eps_s U_f,x integrated from the bottom to the first height where "
              "eps_s < 0.08. Beside it: the same with the grains' velocity U_s,x, the grains' own flux (their "
              "volume times velocity over the bed's area, the whole column), the total load (phi over the whole "
              "column: what the experiments measure), and the still-bed floor: Eq. 9 of the same bed held still "
              "under the same wave (" + (floor["source"] if floor else "not run") + "), what the averaging's smear "
              "of a bed that does not move counts as transport.",
              "", "![fluxes against t/T](transport.png)", ""]

    bl_lines, tau_phase = boundary_layer(a.post, basis, y0, give, values, reasons)
    lines += bl_lines
    lines += transport_estimates(tau_phase, d, basis, give, values, reasons)

    # ---- profiles at the phases
    profiles = sorted(glob.glob(os.path.join(a.post, "profiles_phase_*.dat")), key=phase_of)
    if profiles:
        lines += ["## Profiles at the phases", "",
                  "| t/T | sheet-flow top y_s - y0 (d) | max U_f,x (m/s) | max phi (mm/s) | q_sf, Eq. 9 (mm^2/s) | "
                  "with U_s,x (mm^2/s) | grains' own flux (mm^2/s) | total load (mm^2/s) | still-bed floor (mm^2/s) |",
                  "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        ph_ys, ys_avg = basis.average(tr["t"], tr["y_s_rel"])
        for path in profiles:
            pr = columns(path)
            ph = phase_of(path)
            j = int(np.argmin(np.abs(phases - ph)))
            fluxes = " | ".join([f"{avg[j, c] * 1e6:.1f}" for c in range(4)] +
                                [f"{floor_at(phases[j]) * 1e6:.1f}" if floor else "not run"])
            lines.append(f"| {ph:.2f} | {ys_avg[j] / d:.1f} | {pr['U_fx'].max():.3f} | {pr['phi'].max() * 1e3:.2f} | "
                         f"{fluxes} |")
        lines += ["", "The fluxes are the phase averages of transport.dat at the nearest sampled phase. The paper "
                  "shows the profiles as figures (velocity and flux against O'Donoghue & Wright's measurements at "
                  "eight phases) without tabulated values: compare the shapes in the figure.", "",
                  "![profiles](profiles.png)", ""]

    # ---- micromechanics
    zero = sorted(glob.glob(os.path.join(a.post, "pdf_summary_phase_0.00.txt")))
    if zero:
        z = summary(zero[0])
        give("voronoi_peak", float(z["voronoi_peak_interior"]), "no interior grains")
        give("cn_peak", float(z["cn_peak_interior"]), "no interior grains")
        give("contact_force_peak_log", float(z["contact_force_peak_log"]), "no compressive contacts")
        source = z["source"]
    else:
        for key in ("voronoi_peak", "cn_peak", "contact_force_peak_log"):
            give(key, None, "no densities at phase 0")
        source = "none"
    lines += ["## Micromechanics", "", f"At phase 0: {source}.", "",
              "| | paper | this run |", "| --- | --- | --- |"]
    for kind, label, paper_value, key in [
            ("voronoi", "Voronoi fraction, peak of the interior mobile grains' PDF (bins of 0.005)",
             "near 0.62 at t/T = 0 (gate 0.62 +- 0.01)", "voronoi_peak_interior"),
            ("cn", "coordination number, peak of the PDF", "5 at t/T = 0", "cn_peak_interior"),
            ("contact_force_log", "per-contact F_n / m g, peak of the PDF on log10 bins", "near 10",
             "contact_force_peak_log"),
            ("contact_force", "per-contact F_n / m g, peak of the PDF on linear bins of 0.5", "near 10",
             "contact_force_peak_linear")]:
        found = sorted(glob.glob(os.path.join(a.post, "pdf_summary_phase_*.txt")), key=phase_of)
        ours = ", ".join(f"{float(summary(f)[key]):.3g} at t/T = {phase_of(f):.2f}" for f in found) or "not computed"
        lines.append(f"| {label} | {paper_value} | {ours} |")
    counts = [summary(f) for f in sorted(glob.glob(os.path.join(a.post, "pdf_summary_phase_*.txt")), key=phase_of)]
    if counts:
        c = counts[0]
        lines += ["", f"Counts at phase {phase_of(zero[0]) if zero else 0:.2f}: {c['mobile_grains']} mobile grains "
                  f"({c['interior_grains']} interior), {c['contacts_counted']} contacts with a mobile grain, of which "
                  f"{c['contacts_tensile']} tensile and {c['contacts_zero']} zero (left out of the force densities); "
                  f"{c['contacts_fixed_fixed']} between fixed grains found and left out."]
    lines += ["", "Definitions: every density is over the mobile grains (the fixed layers are the bed's floor), "
              "the peaks of the Voronoi fraction and the coordination number over the interior: the mobile "
              "grains at least 2 d above the lowest mobile centre and 2 d below the bed's surface. F_n is each "
              "contact's normal force along the line of centres, compressive only, over the mean weight of the "
              "pair's grains m g (the true gravity; a bed at rest under the buoyant gravity carries "
              "(1 - rho_f / rho_s) m g per grain: the median resultant). Beside it (pdf.png) the "
              "per-grain resultant |sum of contact forces| / m g, which at rest balances the submerged weight, "
              "and the old per-grain sum of |F_n| / m g.", "",
              "![per-grain densities](pdf.png)", "", "![per-contact forces](contact_force.png)", "",
              "![CN against the Voronoi fraction](cn_vs_voronoi.png)", ""]
    kernel = sorted(glob.glob(os.path.join(out, "kernel_*.png")))
    lines += [f"![kernel profiles]({os.path.basename(k)})" for k in kernel] + [""]

    # ---- what the run could not give, and what differs
    if reasons:
        lines += ["## Not available", ""] + [f"- {k}: {v}" for k, v in sorted(reasons.items())] + [""]
    lines += ["## What differs", "",
              "- A reduced case averages over 44 times fewer grains than the full one and cuts the turbulence at "
              "its narrower width (see the case's README.md).",
              "- The paper's bed was poured as ours is, but its preparation (friction, time) is not given; the "
              "bed's packing sets the Voronoi and coordination-number peaks at t/T = 0.", ""]
    with open(os.path.join(out, "report.md"), "w") as f:
        f.write("\n".join(lines))
    values["null_reasons"] = reasons
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump(values, f, indent=2, sort_keys=True)
        f.write("\n")
    print(os.path.join(out, "report.md"))


if __name__ == "__main__":
    main()
