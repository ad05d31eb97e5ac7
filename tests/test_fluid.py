"""Verification of sediFoamRs's fluid solver against analytic flows (no particles)."""
import math
import re

import numpy as np
import pytest

from channel import channel_case, read_probe_ux, read_ux
from conftest import mpirun, run

NU = 1e-6


def test_oscillatory_boundary_layer_is_stokes_second_problem(tmp_path):
    """Stokes' second problem: the wave drive with u2 = 0 over a wall, laminar (U0 delta / nu = 56), started from the
    exact profile. After one period the profile is U0 [sin wt - exp(-y/delta) sin(wt - y/delta)], delta =
    sqrt(2 nu / w), within 1% of U0 at four phases."""
    U0, T = 0.1, 1.0
    w = 2 * math.pi / T
    delta = math.sqrt(2 * NU / w)
    assert U0 * delta / NU < 100
    ny, height = 200, 10 * delta
    case = tmp_path / "stokes"
    exact = lambda y, t: U0 * (np.sin(w * t) - np.exp(-y / delta) * np.sin(w * t - y / delta))
    drive = f"drive wave; waveCoeffs {{ u1 {U0}; u2 0; period {T}; direction (1 0 0); }}\n"
    centres = (np.arange(ny) + 0.5) * height / ny
    y = channel_case(case, ny, height, dt=T / 1000, end=1.75 * T, write_interval=250, drive=drive,
                     U=exact(centres, 0.0))
    run(["blockMesh"], case)
    run(["sediFoamRs"], case)
    for phase in ("1", "1.25", "1.5", "1.75"):
        u = read_ux(case, phase)
        err = np.max(np.abs(u - exact(y, float(phase)))) / U0
        print(f"Stokes' second problem, t = {phase} T: max error {err:.2e} U0")
        assert err < 0.01, f"t = {phase} T: error {err:.4f} U0"


def test_wave_free_stream_follows_the_drive(tmp_path):
    """The paper's wave, u(t) = u1 sin wt - u2 cos 2wt (u1 = 1.06, u2 = 0.22 m/s, T = 5 s), started from
    U = u(0) = -u2: over one period the free stream follows u(t) within 1% of u1, and its mean is below 0.01 u1."""
    u1, u2, T = 1.06, 0.22, 5.0
    w = 2 * math.pi / T
    case = tmp_path / "wave"
    drive = f"drive wave; waveCoeffs {{ u1 {u1}; u2 {u2}; period {T}; direction (1 0 0); }}\n"
    ny, height = 100, 0.075
    channel_case(case, ny, height, dt=T / 1000, end=T, write_interval=1000, drive=drive, U=[-u2] * ny,
                 probe_y=0.9 * height)
    run(["blockMesh"], case)
    _, log = run(["sediFoamRs"], case)
    assert "the wave's free stream" not in log, "no start-up warning: the run starts from u(0)"
    probe = read_probe_ux(case)
    t, u = probe[:, 0], probe[:, 1]
    assert len(t) == 1000
    expected = u1 * np.sin(w * t) - u2 * np.cos(2 * w * t)
    print(f"wave: free-stream error {np.max(np.abs(u - expected)) / u1:.2e} u1, period mean {np.mean(u) / u1:.2e} u1")
    assert np.max(np.abs(u - expected)) < 0.01 * u1
    assert abs(np.mean(u)) < 0.01 * u1
    # The mixture's continuity errors, printed each step, stay below 1e-8.
    errors = [float(x) for x in re.findall(r"continuity errors \(eps_f U \+ eps_s Us\) : sum local = ([^,]+),", log)]
    assert len(errors) == 1000 * 2 and max(errors) < 1e-8


def test_wave_from_rest_is_warned_about(tmp_path):
    case = tmp_path / "rest"
    drive = "drive wave; waveCoeffs { u1 1.06; u2 0.22; period 5; direction (1 0 0); }\n"
    channel_case(case, 10, 0.075, dt=0.005, end=0.01, write_interval=10, drive=drive, U=[0.0] * 10)
    run(["blockMesh"], case)
    _, log = run(["sediFoamRs"], case)
    assert "the initial mean velocity along (1 0 0) is 0 m/s but the wave's free stream is u(t0) = -0.22 m/s" in log


def test_wave_from_a_developed_layer_is_not_warned_about(tmp_path):
    """A start that carries a boundary layer (a precursor's profile, a restart) has a mean below the free stream's
    by the layer's deficit, which is not a current: only a uniform start is checked. Here u(0) = -u2 with a layer
    u(0) (1 - exp(-y / 10 mm)), whose mean over the 75 mm column is 13% short of u(0): a uniform start so far off
    would be warned about (the test above)."""
    case = tmp_path / "layer"
    drive = "drive wave; waveCoeffs { u1 1.06; u2 0.22; period 5; direction (1 0 0); }\n"
    y = (np.arange(10) + 0.5) * 0.075 / 10
    u = -0.22 * (1 - np.exp(-y / 0.01))
    assert abs(np.mean(u) + 0.22) > 0.01 * 1.06
    channel_case(case, 10, 0.075, dt=0.005, end=0.01, write_interval=10, drive=drive, U=list(u))
    run(["blockMesh"], case)
    _, log = run(["sediFoamRs"], case)
    assert "Time = 0.01" in log and "the initial mean velocity" not in log


def poiseuille(tmp_path, n_ranks=1):
    H, Ubar = 1e-3, 0.01
    case = tmp_path / f"poiseuille{n_ranks}"
    drive = f"drive meanVelocity; meanVelocityCoeffs {{ Ubar ({Ubar} 0 0); }}\n"
    y = channel_case(case, 40, H, dt=5e-3, end=3.0, write_interval=600, drive=drive, U=[0.0] * 40, top="wall",
                     n_ranks=n_ranks)
    run(["blockMesh"], case)
    if n_ranks > 1:
        run(["decomposePar"], case)
        run([*mpirun(n_ranks), "sediFoamRs", "-parallel"], case)
        run(["reconstructPar", "-latestTime"], case)
    else:
        run(["sediFoamRs"], case)
    return case, y, H, Ubar


def test_poiseuille_under_the_mean_velocity_drive(tmp_path):
    """A laminar channel between two walls under the meanVelocity drive: u = 6 Ubar (y/H)(1 - y/H) within 1%."""
    case, y, H, Ubar = poiseuille(tmp_path)
    u = read_ux(case, "3")
    exact = 6 * Ubar * (y / H) * (1 - y / H)
    print(f"Poiseuille: max error {np.max(np.abs(u - exact)) / exact.max():.2e} u_max")
    assert np.max(np.abs(u - exact)) < 0.01 * exact.max()
    assert abs(u.mean() - Ubar) < 1e-6 * Ubar


def test_two_ranks_equal_the_serial_run(tmp_path):
    """The channel on two ranks (split across the flow) gives the serial profile to the solver tolerance."""
    serial, *_ = poiseuille(tmp_path)
    parallel, *_ = poiseuille(tmp_path, n_ranks=2)
    a, b = read_ux(serial, "3"), read_ux(parallel, "3")
    assert np.max(np.abs(a - b)) < 1e-9 * a.max()


def test_unknown_drive_entry_is_named(tmp_path):
    case = tmp_path / "bad"
    drive = "drive wave; waveCoeffs { u1 1; u2 0; periode 5; direction (1 0 0); }\n"
    channel_case(case, 10, 0.01, dt=0.005, end=0.01, write_interval=10, drive=drive, U=[0.0] * 10)
    run(["blockMesh"], case)
    code, log = run(["sediFoamRs"], case, check=False)
    assert code != 0
    assert "unknown entry 'periode' in" in log and "expected: u1 u2 period direction" in log
