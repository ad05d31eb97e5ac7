"""The reduced sheet-flow cases' wave boundary layer, fluid only (scripts/check-boundary-layer): the cases' fluid,
wave and vertical mesh over their bed held still, with their RANS closure (kOmegaSST) and laminar, two periods.
The laminar run is checked against the closed-form Stokes layer (tools/wave_bl.py), the turbulent one against the
issue's gates for a turbulent wave boundary layer at these conditions; and the column the check runs on against
the case's whole box."""
import json

import numpy as np
import pytest

from conftest import TOP, run, tool_module


def load_report_module():
    return tool_module("boundary-layer-report.py")


def test_stokes_layer_closed_form_against_its_own_equation():
    """wave_bl's Stokes layer solves du/dt = a(t) + nu d2u/dy2 with u = 0 at the wall and u -> u(t) far away,
    and its shear is rho nu du/dy at the wall (finite differences, to their truncation)."""
    wave_bl = load_report_module().wave_bl
    y = np.linspace(0, 0.02, 4001)
    h, dt = y[1] - y[0], 1e-4
    t = np.array([0.7, 0.7 + dt, 0.7 - dt])
    u = wave_bl.stokes_layer(y, t)
    dudt = (u[1] - u[2]) / (2 * dt)
    d2u = (u[0, 2:] - 2 * u[0, 1:-1] + u[0, :-2]) / h**2
    residual = dudt[1:-1] - wave_bl.drive_acceleration(0.7) - wave_bl.NU * d2u
    assert np.abs(residual).max() < 1e-4 * abs(wave_bl.drive_acceleration(0.7))
    assert u[0, 0] == 0 and abs(u[0, -1] - wave_bl.free_stream(0.7)) < 1e-6  # exp(-20 mm / 1.26 mm) = 1e-7
    shear = wave_bl.RHO_F * wave_bl.NU * (-3 * u[0, 0] + 4 * u[0, 1] - u[0, 2]) / (2 * h)
    assert abs(shear - wave_bl.stokes_shear(0.7)) < 1e-4 * abs(shear)


def test_a_layer_without_overshoot_is_as_high_as_it_takes_to_reach_its_free_stream():
    """u = U (1 - exp(-(y - y_b) / delta)) has no overshoot (bl_height None); wave_bl.layer_top gives the lowest
    height within 0.1% of its largest value, delta ln(1000) above the bed to a layer's spacing; a profile with
    the Stokes overshoot keeps its first maximum."""
    wave_bl = load_report_module().wave_bl
    y_b, delta, h = 0.005, 0.004, 1e-4
    y = np.arange(0.0, 0.075, h) + h / 2
    u = np.where(y > y_b, 1.2 * (1 - np.exp(-(y - y_b) / delta)), 0.0)
    assert wave_bl.bl_height(y, u, y_b) is None
    assert abs(wave_bl.layer_top(y, u, y_b) - delta * np.log(1000 * (1 - np.exp(-(0.075 - y_b) / delta)))) <= h
    stokes = wave_bl.stokes_layer(y, [1.25])[0]
    assert wave_bl.bl_height(y, stokes, 0.0) is not None


def test_momentum_integral_gives_the_wall_shear_of_the_stokes_layer():
    """The bed shear stress by the momentum integral (tools/wave_bl.py), on the Stokes layer sampled as the runs
    are (every T/100, on a graded grid of layers over a wall at y_b = 5 mm, with a porous bed below it), equals
    the layer's wall shear stress rho nu du/dy: to the central differences' (w dt)^2 / 6 in time; and the phase
    lead of its first harmonic is 45 degrees."""
    wave_bl = load_report_module().wave_bl
    y_b, height = 5e-3, 0.075
    faces = np.concatenate([np.linspace(0, 7.5e-3, 55), 7.5e-3 + (height - 7.5e-3) * np.linspace(0, 1, 127)[1:] ** 1.5])
    y, dy = 0.5 * (faces[1:] + faces[:-1]), np.diff(faces)
    t = np.arange(0, 501) * 0.05
    fine = np.linspace(0, 1, 41)  # the layers' mean velocity, by 40 sub-samples each
    u = np.array([wave_bl.stokes_layer(np.clip(f0 + (f1 - f0) * fine - y_b, 0, None), t).mean(axis=1)
                  for f0, f1 in zip(faces[:-1], faces[1:])]).T
    eps_f = np.where(y < y_b, 0.38, 1.0)[None, :].repeat(len(t), axis=0)
    t_mid, tau = wave_bl.bed_shear(t, y, dy, eps_f, u, y_b)
    exact = wave_bl.stokes_shear(t_mid)
    assert np.abs(tau - exact).max() < 2e-3 * np.abs(exact).max()
    assert abs(wave_bl.harmonic_lead_deg(t_mid[-100:], tau[-100:]) - 45) < 0.2


def test_bed_shear_tool_gives_the_stokes_layers_wall_shear_and_its_crest_per_period(tmp_path):
    """tools/bed-shear.py on a layers.dat as sedi-post writes it (the Stokes layer over a wall at y0 = 5 mm, with a
    porous bed below, sampled every T/100 over three periods): bed_shear.dat is the layer's wall shear stress to
    the momentum integral's 2e-3 of its crest, and bed_shear_periods.dat holds each whole period's crest, the
    closed form's largest value at the samples, and where it falls."""
    wave_bl = load_report_module().wave_bl
    y_b, height = 5e-3, 0.075
    faces = np.concatenate([np.linspace(0, 7.5e-3, 55), 7.5e-3 + (height - 7.5e-3) * np.linspace(0, 1, 127)[1:] ** 1.5])
    y, dy = 0.5 * (faces[1:] + faces[:-1]), np.diff(faces)
    t = np.arange(1, 301) * 0.05  # a run's writes: from T/100 to 3 T
    fine = np.linspace(0, 1, 41)
    u = np.array([wave_bl.stokes_layer(np.clip(f0 + (f1 - f0) * fine - y_b, 0, None), t).mean(axis=1)
                  for f0, f1 in zip(faces[:-1], faces[1:])]).T
    eps_f = np.where(y < y_b, 0.38, 1.0)
    rows = [[ti, y[k], y[k] - y_b, dy[k], 1 - eps_f[k], eps_f[k], u[i, k], 0.0, 0.0]
            for i, ti in enumerate(t) for k in range(len(y))]
    post = tmp_path / "post"
    post.mkdir()
    np.savetxt(post / "layers.dat", rows, header="sedi-post layers run: a Stokes layer\nt y y_rel dy eps_s eps_f "
               "U_fx U_sx phi", comments="# ")
    run(["/usr/bin/python3", str(TOP / "tools" / "bed-shear.py"), str(post)], tmp_path)
    shear = np.loadtxt(post / "bed_shear.dat")
    assert np.allclose(shear[:, 0], t[1:-1], rtol=0, atol=1e-12)
    exact = wave_bl.stokes_shear(shear[:, 0])
    assert np.abs(shear[:, 1] - exact).max() < 2e-3 * np.abs(exact).max()
    crests = np.loadtxt(post / "bed_shear_periods.dat", ndmin=2)
    assert crests[:, 0].tolist() == [0, 1, 2]  # the series starts at T/100 and ends at 3 T: all three are whole
    for k, crest, phase in crests:
        inside = (shear[:, 0] > k * 5.0 + 1e-9) & (shear[:, 0] <= (k + 1) * 5.0 + 1e-9)
        j = np.argmax(exact[inside])
        assert abs(crest - exact[inside][j]) < 2e-3 * exact.max()
        assert abs(phase - shear[inside, 0][j] / 5.0) < 0.011


def test_bed_shear_crests_fall_in_sedi_posts_periods():
    """tools/bed-shear.py's crest of period k is the largest tau_b in k T < t <= (k + 1) T (sedi-post's periods, to
    1e-6 T): a crest at t = (k + 1) T is period k's; a period that holds samples is listed whether or not it is
    whole (sedi-post transport takes the crests of its whole periods)."""
    tool = tool_module("bed-shear.py")
    T = 5.0
    t = np.arange(121) * T / 40
    tau = np.where(np.isclose(t, 2 * T), 9.0, np.sin(2 * np.pi * t / T))
    crests = tool.period_crests(t[1:-1], tau[1:-1], T)
    assert [k for k, _, _ in crests] == [0, 1, 2] and crests[1][1:] == (9.0, 2.0)
    assert abs(crests[2][1] - 1.0) < 1e-12 and abs(crests[2][2] - 2.25) < 1e-12
    assert [k for k, _, _ in tool.period_crests(t[1:90], tau[1:90], T)] == [0, 1, 2]


def test_the_column_is_the_box(tmp_path):
    """The check runs on a column of one cell across: the RANS flow over the bed is horizontally homogeneous, so
    the case's whole box (12 x 180 x 6 cells) gives the same horizontally averaged profiles (here after 100 steps
    of 5e-4 s), to what the linear solvers leave (they stop at a residual of 1e-7 on either mesh: some 1e-5 of
    the velocity, not round-off)."""
    blr = load_report_module()
    profiles = {}
    for box in (False, True):
        dest = tmp_path / ("box" if box else "column")
        args = ["--box"] if box else []
        run(["/usr/bin/python3", str(TOP / "tools" / "sheetflow-case.py"), str(dest), "--case",
             "sheetflow-case1-reduced", "--fluid-check", "RAS", "--dt", "5e-4", *args], tmp_path)
        case = dest / "sheetflow-case1-reduced-fluid-RAS"
        control = (case / "system" / "controlDict").read_text()
        assert "endTime         10;" in control
        (case / "system" / "controlDict").write_text(control.replace("endTime         10;", "endTime         0.05;"))
        run([str(case / "Allrun")], case)
        profiles[box] = blr.run_profiles(str(case))
    (t0, y0, dy0, e0, u0, n0), (t1, y1, dy1, e1, u1, n1) = profiles[False], profiles[True]
    assert n0 == n1 == 180 and np.allclose(y0, y1, rtol=0, atol=1e-12) and np.allclose(dy0, dy1, rtol=1e-9)
    assert np.allclose(e0, e1, rtol=1e-12, atol=0)
    assert np.abs(u1 - u0).max() < 1e-4 * np.abs(u0).max()


@pytest.mark.parametrize("case", ["sheetflow-case1-reduced", "sheetflow-case2-reduced"])
def test_wave_boundary_layer_is_turbulent(tmp_path, case):
    """Two periods at a CFD step of 5e-4 s (the case's 1e-4 s gave tau_b within 0.17% of its crest over the
    reduced Case 1's first 0.3 T). The laminar run is the Stokes layer (crest 1.49 Pa, lead 45
    degrees, overshoot 2.86 mm) over a wall a little below the bed top, because the porous bed's top cell takes
    the momentum over its height (a wall 0.09 mm, 0.65 of a 0.139 mm cell, below y_b gives, at y_b, a shear 7%
    lower and 4 degrees later, and an overshoot 0.09 mm lower): crest within 10%, lead 40-45 degrees,
    overshoot within 5%. The RANS run is a turbulent wave boundary layer by the issue's gates: crest tau_b at least 3 Pa (twice
    the laminar), a lead of 10-28 degrees, an overshoot at least 8 mm and 3 times the laminar's above the bed."""
    report = tmp_path / "report"
    run([str(TOP / "scripts" / "check-boundary-layer"), case, "-periods", "2", "-dt", "5e-4",
         "-dir", str(tmp_path / "runs"), "-report", str(report)], tmp_path, timeout=1500)
    s = json.loads((report / "boundary-layer.json").read_text())
    lam, stokes, turb = s["laminar"], s["stokes"], s["turbulent"]
    assert abs(stokes["crest_bed_shear_pa"] - 1.488) < 0.005 and abs(stokes["lead_deg"] - 45) < 1e-6
    assert abs(lam["crest_bed_shear_pa"] / stokes["crest_bed_shear_pa"] - 1) < 0.10
    assert 40 <= lam["lead_deg"] <= 45
    assert abs(lam["bl_height_mm"] / stokes["bl_height_mm"] - 1) < 0.05
    assert turb["crest_bed_shear_pa"] >= 3.0 and turb["crest_bed_shear_pa"] >= 2 * lam["crest_bed_shear_pa"]
    assert 10 <= turb["lead_deg"] <= 28
    assert turb["bl_height_mm"] >= 8 and turb["bl_height_mm"] >= 3 * lam["bl_height_mm"]
    assert all(s["passed"].values())
    assert (report / "boundary-layer.md").is_file() and (report / "boundary-layer.png").stat().st_size > 10_000


def wall_figures(tmp_path, closure):
    """The last of two periods (CFD step 5e-4 s) of the reduced Case 1's fluid-only column over a wall at y = 0
    instead of its porous bed (rough, K_s = 2.5 d, under RAS; smooth under laminar)."""
    d = 0.27e-3
    run(["/usr/bin/python3", str(TOP / "tools" / "sheetflow-case.py"), str(tmp_path), "--case",
         "sheetflow-case1-reduced", "--fluid-check", closure, "--dt", "5e-4", "--wall", f"{2.5 * d:g}"],
        tmp_path)
    case = next(tmp_path.glob("sheetflow-case1-reduced-fluid-*-wall"))
    assert "prescribedBedHeight 0;" in (case / "constant" / "cloudProperties").read_text()
    run([str(case / "Allrun")], case, timeout=900)
    f = load_report_module().figures(str(case))
    assert abs(f["y_bed_mm"]) < 1e-9  # no porous cell: the layer stands on the wall
    return f["last"]


def test_laminar_column_over_the_wall_is_the_stokes_layer(tmp_path):
    """Without the porous bed the laminar column is the Stokes layer on its wall at y = 0 (closed form,
    tools/wave_bl.py: crest 1.488 Pa, lead 45 degrees, overshoot 2.86 mm): crest within 2%, lead within 1 degree,
    overshoot within 3% (the mesh's 0.14 mm cells at the wall, 9 in the Stokes thickness)."""
    blr = load_report_module()
    stokes, last = blr.stokes_figures(), wall_figures(tmp_path, "laminar")
    assert abs(last["crest_bed_shear_pa"] / stokes["crest_bed_shear_pa"] - 1) < 0.02
    assert abs(last["lead_deg"] - stokes["lead_deg"]) < 1.0
    assert abs(last["bl_height_mm"] / stokes["bl_height_mm"] - 1) < 0.03


def test_sst_column_over_a_rough_wall_is_the_issues_measurement(tmp_path):
    """k-omega SST over a rough wall (nutkRoughWallFunction, K_s = 2.5 d) at y = 0, as issue 13 measured it for scale
    (its second period at a CFD step of 2e-4 s on the case's mesh: crest tau_b 3.8 Pa at t/T = 0.226, a
    first-harmonic lead of 16.5 degrees, the first velocity maximum 12.5 mm up): within 5%, 1.5 degrees and 1 mm,
    a turbulent layer by the issue's gates, and a crest / |trough| above the porous bed's 1.6 (the linear drag of
    the bed's pores takes part of the stress) yet below the quasi-steady u|u| of the free stream's (2.32)."""
    blr = load_report_module()
    last = wall_figures(tmp_path, "RAS")
    assert abs(last["crest_bed_shear_pa"] / 3.8 - 1) < 0.05 and abs(last["crest_phase"] - 0.226) < 0.011
    assert abs(last["lead_deg"] - 16.5) < 1.5
    assert abs(last["bl_height_mm"] - 12.5) < 1.0
    gates = blr.GATES
    assert last["crest_bed_shear_pa"] >= gates["crest_bed_shear_pa"] and last["bl_height_mm"] >= gates["bl_height_mm"]
    assert gates["lead_deg"][0] <= last["lead_deg"] <= gates["lead_deg"][1]
    asymmetry = last["crest_bed_shear_pa"] / -last["trough_bed_shear_pa"]
    assert 1.7 < asymmetry < blr.SWART_ASYMMETRY


def test_kOmega2006_with_the_1988_coefficients_and_neither_limiter_nor_cross_diffusion_is_debians_kOmega(tmp_path):
    """sediFoamRs' kOmega2006 (Wilcox 2006, libsediFoamRs.so) shares its equations with Debian's kOmega (Wilcox
    1988) but for the stress limiter (Clim), the cross diffusion (sigmaDo), the vortex stretching of beta (zero in
    the column's pure shear) and the coefficients beta0 0.0708 / alphaK 0.6 (1988: 0.072 / 0.5). With Clim 0,
    sigmaDo 0, beta0 0.072 and alphaK 0.5 it must be Debian's kOmega: over one period of the reduced Case 1's column
    over a rough wall, the layers' u within 1e-3 u1 of each other and the crest tau_b within 1e-3 (the diffusivities'
    values on the wall differ: k / omega of the wall functions' k and omega against the wall function's nut)."""
    blr = load_report_module()
    runs = {}
    for model in ("kOmega2006", "kOmega"):
        run(["/usr/bin/python3", str(TOP / "tools" / "sheetflow-case.py"), str(tmp_path / model), "--case",
             "sheetflow-case1-reduced", "--fluid-check", "RAS", "--periods", "1", "--dt", "5e-4", "--ras-model", model,
             "--wall", f"{2.5 * 0.27e-3:g}"], tmp_path)
        case = next((tmp_path / model).glob("sheetflow-case1-reduced-fluid-*-wall"))
        if model == "kOmega2006":
            properties = case / "constant" / "turbulenceProperties"
            text = properties.read_text()
            assert "RASModel        kOmega2006;" in text
            properties.write_text(text.replace(
                "printCoeffs     on;", "printCoeffs     on;\n    kOmega2006Coeffs { beta0 0.072; alphaK 0.5; Clim 0; sigmaDo 0; }"))
        run([str(case / "Allrun")], case, timeout=600)
        runs[model] = case
    wilcox2006, wilcox1988 = (blr.run_profiles(str(runs[m])) for m in ("kOmega2006", "kOmega"))
    assert np.array_equal(wilcox2006[0], wilcox1988[0]) and len(wilcox2006[0]) == 101
    assert np.abs(wilcox2006[4] - wilcox1988[4]).max() < 1e-3 * 1.06
    crest = [blr.figures(str(runs[m]))["last"]["crest_bed_shear_pa"] for m in ("kOmega2006", "kOmega")]
    assert abs(crest[0] / crest[1] - 1) < 1e-3 and crest[1] > 3.0


def test_kOmega2006_column_over_a_rough_wall_is_turbulent_and_as_asymmetric_as_debians_two_equation_models(tmp_path):
    """Wilcox's 2006 k-omega over the rough wall (K_s = 2.5 d) of the SST test above, two periods: a turbulent wave
    boundary layer by the issue's gates (crest tau_b at least 3 Pa, a lead of 10-28 degrees, the overshoot at least
    8 mm), and a crest / |trough| as Debian's two-equation models give over that wall (README, closure table; 1.93
    in its second period, SST 1.87), below 2 and so well below the quasi-steady 2.32: its stress limiter does not
    make the eddy viscosity follow the crests."""
    blr = load_report_module()
    d = 0.27e-3
    run(["/usr/bin/python3", str(TOP / "tools" / "sheetflow-case.py"), str(tmp_path), "--case",
         "sheetflow-case1-reduced", "--fluid-check", "RAS", "--dt", "5e-4", "--ras-model", "kOmega2006",
         "--wall", f"{2.5 * d:g}"], tmp_path)
    case = next(tmp_path.glob("sheetflow-case1-reduced-fluid-kOmega2006-wall"))
    run([str(case / "Allrun")], case, timeout=900)
    last = load_report_module().figures(str(case))["last"]
    gates = blr.GATES
    assert last["crest_bed_shear_pa"] >= gates["crest_bed_shear_pa"] and last["bl_height_mm"] >= gates["bl_height_mm"]
    assert gates["lead_deg"][0] <= last["lead_deg"] <= gates["lead_deg"][1]
    asymmetry = last["crest_bed_shear_pa"] / -last["trough_bed_shear_pa"]
    assert 1.7 < asymmetry < 2.0 < blr.SWART_ASYMMETRY
