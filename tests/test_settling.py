"""The shipped settling case, run for real: four grains settling in a closed box of water."""
import re

import numpy as np

from conftest import cell_values, copy_case, particle_table, run, set_entry

RHO_F, NU, G = 1000.0, 1e-6, 9.81  # the case's constant/transportProperties and cloudProperties


def by_tag(table):
    return {int(t): {k: v[table["tag"] == t] for k, v in table.items()} for t in np.unique(table["tag"])}


def test_slip_reaches_the_terminal_velocity_of_stokes_drag(settling_serial):
    """Slip (grain velocity minus the fluid velocity at the grain) against the terminal velocity of Stokes drag,
    v_t = (rho_p - rho_f) g d^2 / (18 mu): within 1% over the last 3 ms of the run, 30 relaxation times
    tau_p = rho_p d^2 / (18 mu) after the release. (A grain entering a new cell sees that cell's fluid velocity,
    a jump that relaxes within a few tau_p: grain 1 does so at 17.7 ms.)"""
    grains = by_tag(particle_table(settling_serial))
    assert len(grains) == 4
    for tag, p in grains.items():
        d, rho_p = p["d"][0], p["rho"][0]
        v_t = (rho_p - RHO_F) * G * d * d / (18 * RHO_F * NU)
        tau_p = rho_p * d * d / (18 * RHO_F * NU)
        late = p["time"] > p["time"].max() - 3e-3
        assert p["time"].max() - 3e-3 > 25 * tau_p, "the run is too short to reach the terminal velocity"
        slip = -(p["vy"] - p["Ufy"])[late]
        assert np.all(np.abs(slip / v_t - 1) < 0.01), f"grain {tag}: slip/v_t in [{slip.min() / v_t}, {slip.max() / v_t}]"
        # The grain drags its cell's fluid along: its own velocity exceeds v_t, so the slip is what was tested.
        assert -p["vy"][-1] > 1.01 * v_t


def test_reaction_on_the_fluid_balances_the_drag(settling_serial):
    """Momentum conservation: the force density the particles put into the fluid, integrated over the mesh,
    equals minus the sum of the drag forces (the table's Fd: the fluid force less buoyancy and the pressure-gradient
    force) of the same coupling step."""
    table = particle_table(settling_serial)
    t_write = 0.01
    # The field written at t = 0.01 s comes from the coupling at the start of the last step, t = 0.0099 s.
    rows = np.isclose(table["time"], t_write - 1e-4, rtol=0, atol=1e-9)
    assert rows.sum() == 4
    drag_y = table["Fdy"][rows]
    field = (settling_serial / "0.01" / "fParticle").read_text()
    body = field.split("internalField")[1].split(";")[0]
    values = np.array(re.findall(r"\(([^()]+)\)", body), dtype=object)
    fp = np.array([[float(x) for x in v.split()] for v in values])
    assert fp.shape == (8 * 16 * 8, 3)
    cell_volume = 0.5e-3 ** 3
    total = fp.sum(axis=0) * cell_volume
    assert abs(total[1] + drag_y.sum()) < 1e-6 * abs(drag_y.sum())
    assert np.all(np.abs(total[[0, 2]]) < 1e-3 * abs(drag_y.sum()))


def test_two_ranks_follow_the_serial_paths(settling_serial, settling_parallel):
    """On 2 ranks (OpenFOAM split along x, LAMMPS along y, grains crossing LAMMPS's border), the trajectories agree
    with the serial run to 1e-6 particle diameters."""
    case, log = settling_parallel
    assert "1 by 2 by 1 MPI processor grid" in (case / "log.lammps").read_text()
    serial, parallel = particle_table(settling_serial), particle_table(case)
    assert len(serial["tag"]) == len(parallel["tag"]) == 4 * 300
    d = serial["d"][0]
    for k in ("x", "y", "z"):
        assert np.max(np.abs(serial[k] - parallel[k])) < 1e-6 * d, k
    # The grains did cross y = 4 mm, the border between the two LAMMPS subdomains.
    first, last = serial["time"] == 0, serial["time"] == serial["time"].max()
    assert np.any((serial["y"][first] > 4e-3) & (serial["y"][last] < 4e-3))


def test_openfoams_utilities_read_the_two_rank_run(settling_serial, settling_parallel):
    """reconstructPar and foamToVTK on the 2-rank run: the reconstructed solid fraction (with the grains' volume
    in it) and fluid velocity at t = 0.03 are the serial run's, to 1e-6 of their largest values."""
    case, _ = settling_parallel
    run(["reconstructPar"], case)
    run(["foamToVTK", "-latestTime"], case)
    assert any((case / "VTK").iterdir())
    for name in ("epss", "U"):
        a, b = (cell_values(folder / "0.03" / name, 3 if name == "U" else 1) for folder in (settling_serial, case))
        assert a.shape == b.shape and np.abs(b - a).max() <= 1e-6 * np.abs(a).max(), (name, np.abs(b - a).max())


def test_grains_feel_the_drives_pressure_gradient(tmp_path):
    """With a driving pressure gradient gradP = (-20 0 0) Pa/m (a = 0.02 m/s^2 along x), a grain at rest in water at
    rest feels, at the first coupling step, exactly the drive's pressure-gradient force V_p rho_f a (no drag yet)."""
    from conftest import copy_case, run
    from channel import write

    case = copy_case("settling", tmp_path / "driven")
    write(case / "constant" / "driveProperties", "dictionary", "driveProperties",
          "drive pressureGradient; pressureGradientCoeffs { gradP (-20 0 0); }\n")
    run(["sediFoamRs"], case)
    table = particle_table(case)
    first = table["time"] == 0
    volume = np.pi * table["d"][first] ** 3 / 6
    expected = volume * RHO_F * 0.02
    assert np.all(np.abs(table["Fx"][first] / expected - 1) < 1e-12)


def test_frozen_grain_stays_put_while_the_others_settle(tmp_path):
    """fix fluid/drag beside fix freeze (the paper's fixed bottom layers, held by freeze and left out of the fix's
    group): grain 1 keeps its position to the bit while the fluid moves past it (the bridge computes its drag,
    whose reaction goes to the fluid), and the other grains settle."""
    from conftest import copy_case, run

    case = copy_case("settling", tmp_path / "frozen")
    script = case / "in.lammps"
    script.write_text(script.read_text().replace(
        "fix             fluid all fluid/drag",
        "group           held id 1\ngroup           free subtract all held\nfix             hold held freeze\n"
        "fix             fluid free fluid/drag"))
    run(["sediFoamRs"], case)
    grains = by_tag(particle_table(case))
    held = grains[1]
    assert np.all(held["x"] == held["x"][0]) and np.all(held["y"] == held["y"][0]) and np.all(held["vy"] == 0)
    assert np.abs(held["Fdy"]).max() > 0, "the fluid moves past the frozen grain and drags on it"
    for tag in (2, 3, 4):
        assert grains[tag]["y"][-1] < grains[tag]["y"][0] - 1e-4, f"grain {tag} settles"


def test_solid_fraction_holds_the_grains_volume(settling_serial):
    """The averaged solid fraction written by the solver integrates to the grains' volume (the averaging conserves
    it), and is spread beyond the grains' cells (b = 4 d by default)."""
    field = (settling_serial / "0.01" / "epss").read_text()
    body = field.split("internalField")[1].split(";")[0]
    values = np.array(body.split("(", 1)[1].rsplit(")", 1)[0].split(), dtype=float)
    cell_volume = 0.5e-3 ** 3
    table = particle_table(settling_serial)
    grains = np.pi * table["d"][table["time"] == 0] ** 3 / 6
    assert abs(values.sum() * cell_volume / grains.sum() - 1) < 1e-10
    assert (values > 0).sum() > 4 * 8, "smoothed beyond the four grains' cells"
    assert values.min() >= 0


def test_traffic_is_counted_per_rank_and_part(settling_serial, settling_parallel):
    """postProcessing/traffic holds, at each write time, each rank's communication per part of the step and CFD
    step, then their maximum: on two ranks the routing and the averaging send messages and the location, the
    closures and the fix's exchange none; the snapshots' gathers go from rank 1 to rank 0; on one rank nothing."""
    def table(case):
        path = case / "postProcessing" / "traffic" / "0" / "traffic.dat"
        lines = path.read_text().splitlines()
        names = lines[3].split()[1:]
        rows = [line.split() for line in lines if not line.startswith("#")]
        return names, rows
    names, rows = table(settling_parallel[0])
    assert names[:4] == ["time", "steps", "rank", "routing_messages"] and names[-1] == "heap_peak"
    assert len(names) == 3 + 4 * 7 + 1 and all(len(r) == len(names) for r in rows)
    assert [r[2] for r in rows] == ["0", "1", "max"] * 3 and [r[1] for r in rows[::3]] == ["100", "200", "300"]
    col = {n: i for i, n in enumerate(names)}
    last = {r[2]: {n: float(r[col[n]]) for n in names[3:]} for r in rows[-3:]}
    for rank in ("0", "1"):
        for part in ("routing", "averaging"):
            assert last[rank][f"{part}_messages"] > 0 and last[rank][f"{part}_collectives"] > 0, (rank, part)
        for part in ("location", "closures", "fix_exchange"):
            assert all(last[rank][f"{part}_{c}"] == 0 for c in ("messages", "bytes_sent", "collectives")), part
        assert last[rank]["heap_peak"] > 0
    # the face exchanges are symmetric between the two ranks; the gathers go to rank 0
    assert last["0"]["averaging_bytes_sent"] == last["1"]["averaging_bytes_received"] > 0
    assert last["1"]["writing_bytes_sent"] > 0 and last["0"]["writing_messages"] == 0
    assert all(last["max"][n] == max(last["0"][n], last["1"][n]) for n in names[3:])
    _, serial = table(settling_serial)
    assert [r[2] for r in serial] == ["0", "max"] * 3
    assert all(float(v) == 0 for r in serial for v in r[3:-1])


def test_timing_breakdown_is_written_at_write_times(settling_serial):
    """postProcessing/timing holds, at each write time, the cumulative wall seconds of each part of the step; they
    only grow, and together they are no more than the run's wall time."""
    path = settling_serial / "postProcessing" / "timing" / "0" / "timing.dat"
    lines = path.read_text().splitlines()
    assert lines[1].split()[1:] == ["time", "steps", "cfd", "dem", "routing", "location", "averaging", "closures",
                                    "fix_exchange"]
    rows = np.loadtxt(path, ndmin=2)
    assert np.allclose(rows[:, 0], [0.01, 0.02, 0.03]) and list(rows[:, 1]) == [100, 200, 300]
    assert np.all(np.diff(rows[:, 2:], axis=0) >= 0) and np.all(rows[:, 2:] >= 0)
    log = (settling_serial / "log.sediFoamRs").read_text()
    import re
    wall = float(re.findall(r"ClockTime = ([0-9]+) s", log)[-1])  # whole seconds
    assert rows[-1, 2:].sum() <= wall + 1
    assert "Timing (wall s, slowest rank): cfd" in log


def runs_shown(log):
    """LAMMPS's output of the CFD steps' runs in a log: the last thermo step of each run shown, one per "Loop time"."""
    last, shown = None, []
    for line in log.splitlines():
        words = line.split()
        if words[:1] == ["Step"]:
            last = None
        elif words and words[0].isdigit() and len(words) > 1:
            last = int(words[0])
        elif line.startswith("Loop time of"):
            shown.append(last)
    return shown


def test_lammps_shows_the_first_step_and_the_write_times(settling_serial, tmp_path):
    """`lammpsOutput writeTimes` (the default): of the 300 CFD steps' LAMMPS runs (10 DEM steps each), the log and
    log.lammps show the first step's (its thermo ends at DEM step 10) and those that end on the write times, every
    100 CFD steps (thermo at DEM steps 1000, 2000, 3000); `everyStep` shows all of them (50 of a 50-step run)."""
    for log in ((settling_serial / "log.sediFoamRs").read_text(), (settling_serial / "log.lammps").read_text()):
        assert runs_shown(log) == [10, 1000, 2000, 3000], runs_shown(log)
    case = copy_case("settling", tmp_path / "settling")
    set_entry(case / "constant" / "cloudProperties", "lammpsOutput", "everyStep")
    set_entry(case / "system" / "controlDict", "endTime", "0.005")
    _, out = run(["sediFoamRs"], case)
    assert runs_shown(out) == [10 * (n + 1) for n in range(50)], runs_shown(out)


def lammps_step(case):
    """LAMMPS's last thermo step in log.lammps."""
    return int(re.findall(r"^\s+(\d+)\s", (case / "log.lammps").read_text(), flags=re.M)[-1])


def test_adjusted_time_steps_are_whole_dem_steps_ending_on_the_write_times(tmp_path):
    """adjustTimeStep yes with maxCo and maxDeltaT, as pimpleFoam: from deltaT 1e-4 s the step grows by at most 20%
    a step to maxDeltaT 2.35e-4 s rounded down to whole DEM steps (1e-5 s: 2.3e-4 s), and the steps before each
    write time of writeControl adjustableRunTime (every 0.005 s, not a multiple of 2.3e-4 s) share its DEM steps so
    that one ends on it; LAMMPS's step count then stays the time over its timestep."""
    case = copy_case("settling", tmp_path / "settling")
    control = case / "system" / "controlDict"
    for key, value in [("adjustTimeStep", "yes"), ("maxCo", "0.5"), ("maxDeltaT", "2.35e-4"),
                       ("writeControl", "adjustableRunTime"), ("writeInterval", "0.005"), ("endTime", "0.02")]:
        set_entry(control, key, value)
    _, out = run(["sediFoamRs"], case)
    steps = [float(x) for x in re.findall(r"^deltaT = (\S+)$", out, flags=re.M)]
    dem = [s / 1e-5 for s in steps]
    assert all(abs(m - round(m)) < 1e-6 for m in dem), dem
    ramp = [round(m) for m in dem[:5]]
    assert ramp == [12, 14, 16, 19, 22], ramp  # 1.2 times the last, rounded down
    assert max(round(m) for m in dem) == 23
    times = sorted(float(p.name) for p in case.iterdir() if re.fullmatch(r"[0-9.e-]+", p.name) and p.name != "0")
    assert times == [0.005, 0.01, 0.015, 0.02]
    assert "sedibridge: deltaT = 0.00023 s, 23 DEM sub-steps per CFD step" in out
    assert lammps_step(case) == 2000
    table = particle_table(case)
    assert np.allclose(np.round(table["time"] / 1e-5), table["time"] / 1e-5, rtol=0, atol=1e-6)


def test_deltaT_edited_during_the_run_re_derives_the_dem_sub_steps(tmp_path):
    """With runTimeModifiable, deltaT edited in system/controlDict while the run goes (1e-4 s to 2e-4 s) takes
    effect at the next step, and LAMMPS runs 20 DEM steps per CFD step from then on; a deltaT that is not a whole
    number of DEM steps stops the run with the entry named, before LAMMPS runs."""
    import os
    import subprocess
    import time

    from conftest import case_env

    case = copy_case("settling", tmp_path / "settling")
    control = case / "system" / "controlDict"
    set_entry(control, "runTimeModifiable", "true")
    set_entry(control, "endTime", "0.1")
    # OpenFOAM sees a file as modified only if its time stamp moved by more than fileModificationSkew (10 s)
    old = time.time() - 60
    os.utime(control, (old, old))
    log = case / "log.sediFoamRs"
    with open(log, "w") as f:
        p = subprocess.Popen(["sediFoamRs"], cwd=case, env=case_env(), stdout=f, stderr=subprocess.STDOUT)
    try:
        while "Time = 0.005\n" not in log.read_text():
            assert p.poll() is None, log.read_text()[-3000:]
            time.sleep(0.2)
        set_entry(control, "deltaT", "2e-4")
        assert p.wait(timeout=600) == 0, log.read_text()[-3000:]
    finally:
        p.kill()
    out = log.read_text()
    assert "20 DEM sub-steps per CFD step" in out
    # LAMMPS's step is the time over its 1e-5 s step, whatever the step when the edit was read. (Edited on an odd
    # step, the 2e-4 s steps end at 0.0999 s: OpenFOAM stops within half a step of endTime.)
    end = float(re.findall(r"^Time = (\S+)$", out, flags=re.M)[-1])
    assert end > 0.0998 and lammps_step(case) == round(end / 1e-5), (end, lammps_step(case))

    set_entry(control, "deltaT", "1.5e-5")
    code, out = run(["sediFoamRs"], case, check=False)
    assert code != 0 and "deltaT" in out and "0.000015 s (system/controlDict deltaT) is not an integer multiple of the DEM time step" in out, out[-2000:]
