"""Faults lose nothing: a second run started in the folder of a running one is refused before it writes, and a
run stopped between a write time's snapshot and its LAMMPS restart (a deterministic fault hook) keeps the
snapshot, and its restart from the write time before continues as the uninterrupted run, its snapshots' step
counting on."""
import os
import re
import signal
import subprocess
import time

import h5py
import numpy as np
import pytest

from conftest import case_env, copy_case, mpirun, run, set_entry


@pytest.fixture
def case(tmp_path):
    return copy_case("settling", tmp_path / "settling")


def snapshots(path):
    """(time, step, grain positions by tag) of each snapshot in a snapshot file, in time order."""
    with h5py.File(path) as f:
        out = []
        for g in f["snapshots"].values():
            order = np.argsort(g["particles/tag"][()])
            out.append((float(g.attrs["time"]), int(g.attrs["step"]), g["particles/x"][()][order]))
    return sorted(out, key=lambda s: s[0])



def test_second_run_in_a_running_case_folder_is_refused_before_it_writes(case):
    """A second sediFoamRs started in the folder of a running one stops at once with an error that names the lock
    and the first run's pid, on every rank; the first run goes on and its files are whole (the snapshot file
    opens and holds every write time, the timing table has no NUL bytes, log.lammps is the first's). After the
    first is killed with SIGKILL the operating system has released the lock: a new run in the folder goes
    through."""
    set_entry(case / "system" / "controlDict", "endTime", "0.3")
    with open(case / "log.first", "w") as log:
        first = subprocess.Popen(["sediFoamRs"], cwd=case, env=case_env(), stdout=log, stderr=subprocess.STDOUT)
    lock = case / ".sediFoamRs.lock"
    deadline = time.time() + 120
    while not ((case / "log.first").read_text().count("\nTime = ") > 5 and lock.exists()):
        assert first.poll() is None and time.time() < deadline, (case / "log.first").read_text()[-2000:]
        time.sleep(0.2)
    for cmd in (["sediFoamRs"], [*mpirun(2), "sediFoamRs", "-parallel"]):
        if len(cmd) > 1:
            run(["decomposePar", "-force"], case)
        code, out = run(cmd, case, check=False)
        assert code != 0 and first.poll() is None, out[-2000:]
        assert f'is not free for this run: "{case}/.sediFoamRs.lock": another run holds it (pid {first.pid} on' in out, \
            out[-2000:]
    assert first.wait(timeout=600) == 0, (case / "log.first").read_text()[-2000:]
    with h5py.File(case / "postProcessing" / "snapshots" / "0" / "snapshots.h5") as f:
        times = sorted(float(g.attrs["time"]) for g in f["snapshots"].values())
    assert len(times) == 30 and abs(times[-1] - 0.3) < 1e-9, times
    assert b"\0" not in (case / "postProcessing" / "timing" / "0" / "timing.dat").read_bytes()
    assert "Total wall time" in (case / "log.lammps").read_text()

    set_entry(case / "system" / "controlDict", "endTime", "0.02")
    with open(case / "log.killed", "w") as log:
        killed = subprocess.Popen(["sediFoamRs"], cwd=case, env=case_env(), stdout=log, stderr=subprocess.STDOUT)
    while "\nTime = " not in (case / "log.killed").read_text():
        assert killed.poll() is None, (case / "log.killed").read_text()[-2000:]
        time.sleep(0.1)
    os.kill(killed.pid, signal.SIGKILL)
    killed.wait()
    code, out = run(["sediFoamRs"], case, check=False)
    assert code == 0 and "is not free" not in out, out[-2000:]


def test_a_run_stopped_between_the_snapshot_and_the_restart_keeps_the_snapshot(case, tmp_path):
    """SEDIBRIDGE_ABORT_BEFORE_RESTART=0.02 stops the run after the snapshot of t = 0.02 and before its LAMMPS
    restart: the snapshot file opens and holds t = 0.02, lammpsRestart/ has 0.01 and not 0.02. Restarted from 0.01
    (the latest write with a LAMMPS restart), the run goes on to the end: its snapshots from 0.02 on equal the
    uninterrupted run's to the bit (both write binary fields), with the same step numbers (100 CFD steps of 1e-4 s
    per 0.01 s). The grains have added mass (`rhof 1000 cvm 0.5`), whose force takes the fluid's acceleration
    DU_f/Dt from the velocity of the step before: the solver keeps it across the restart (0.01/ULast)."""
    whole = copy_case("settling", tmp_path / "whole")
    for folder in (whole, case):  # full precision: the restart continues the run to the bit
        set_entry(folder / "system" / "controlDict", "writeFormat", "binary")
        script = folder / "in.lammps"
        script.write_text(script.read_text().replace("fluid all fluid/drag", "fluid all fluid/drag rhof 1000 cvm 0.5"))
    run(["sediFoamRs"], whole)
    reference = snapshots(whole / "postProcessing" / "snapshots" / "0" / "snapshots.h5")
    assert [s[1] for s in reference] == [round(s[0] / 1e-4) for s in reference], [s[:2] for s in reference]
    env = {**case_env(), "SEDIBRIDGE_ABORT_BEFORE_RESTART": "0.02"}
    p = subprocess.run(["sediFoamRs"], cwd=case, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                       text=True, timeout=600)
    assert p.returncode != 0 and "SEDIBRIDGE_ABORT_BEFORE_RESTART=0.02: aborting after the snapshot" in p.stdout, \
        p.stdout[-2000:]
    stopped = snapshots(case / "postProcessing" / "snapshots" / "0" / "snapshots.h5")
    assert abs(stopped[-1][0] - 0.02) < 1e-12, [s[:2] for s in stopped]
    restarts = case / "lammpsRestart"
    assert (restarts / "0.01").exists() and (restarts / "0.01.sedibridge").exists()
    assert not (restarts / "0.02").exists()
    assert (case / "0.01" / "ULast").exists()
    set_entry(case / "system" / "controlDict", "startTime", "0.01")
    run(["sediFoamRs"], case)
    continued = snapshots(case / "postProcessing" / "snapshots" / "0.01" / "snapshots.h5")
    later = [s for s in reference if s[0] > 0.01 + 1e-9]
    continued = [s for s in continued if s[0] > 0.01 + 1e-9]
    assert [s[1] for s in continued] == [s[1] for s in later]
    for mine, theirs in zip(continued, later):
        # the times only to their sums' round-off (OpenFOAM adds the steps from the start time)
        assert abs(mine[0] - theirs[0]) < 1e-12 and np.array_equal(mine[2], theirs[2]), (mine[:2], theirs[:2])


@pytest.mark.parametrize("scheme", ["Euler", "Chebyshev"])
def test_a_rank_without_cells_reaches_every_collective(case, tmp_path, scheme):
    """The settling case on a mesh of one cell, on two ranks: the second holds no cells (and no grains), and the
    averaging's solves must still meet the first's in every reduction (the run hung in the smoothing, whose bound
    of face layers was each rank's own and 0 on a mesh without faces). It runs to the end, its grains where the
    serial run puts them."""
    finals = []
    for folder, ranks in ((case, 1), (copy_case("settling", tmp_path / "parallel"), 2)):
        text = (folder / "system" / "blockMeshDict").read_text()
        (folder / "system" / "blockMeshDict").write_text(text.replace("(8 16 8) simpleGrading", "(1 1 1) simpleGrading"))
        set_entry(folder / "constant" / "cloudProperties", "diffusionScheme", scheme)
        set_entry(folder / "system" / "controlDict", "endTime", "0.002")
        set_entry(folder / "system" / "controlDict", "writeInterval", "10")
        run(["blockMesh"], folder)
        if ranks > 1:
            code, out = run(["decomposePar"], folder)
            assert "Processor 1: Number of cells = 0" in out, out[-2000:]
            run([*mpirun(2), "sediFoamRs", "-parallel"], folder, timeout=120)
        else:
            run(["sediFoamRs"], folder, timeout=120)
        last = snapshots(folder / "postProcessing" / "snapshots" / "0" / "snapshots.h5")[-1]
        assert abs(last[0] - 0.002) < 1e-12
        finals.append(last[2])
    assert np.allclose(finals[0], finals[1], rtol=0, atol=1e-12), finals


def test_purge_write_keeps_the_latest_lammps_restarts_and_the_run_continues(case):
    """purgeWrite 2 over 5 write times (every 10 CFD steps to 0.005 s): OpenFOAM keeps the time folders of the 2
    latest, and so does the bridge with LAMMPS's restarts and their states; the run then continues from the latest
    (0.005 s) to 0.008 s, and the purge goes on as OpenFOAM's, over the continued run's own write times: the LAMMPS
    restarts are always those of the time folders."""
    control = case / "system" / "controlDict"
    for key, value in [("purgeWrite", "2"), ("writeInterval", "10"), ("endTime", "0.005")]:
        set_entry(control, key, value)

    def kept():
        times = sorted(p.name for p in case.iterdir() if p.name[0].isdigit() and p.name != "0")
        restarts = sorted(p.name for p in (case / "lammpsRestart").iterdir())
        assert restarts == sorted([*times, *(f"{t}.sedibridge" for t in times)]), (times, restarts)
        return times

    run(["sediFoamRs"], case)
    assert kept() == ["0.004", "0.005"]
    set_entry(control, "endTime", "0.008")
    set_entry(control, "startFrom", "latestTime")
    code, out = run(["sediFoamRs"], case)
    assert "Time = 0.0051\n" in out and "Time = 0.0001\n" not in out
    # progress is the share of the case's span, 0 to 0.008 s (7/8), not of this sitting's (2/3)
    assert re.search(r"Progress: t = 0\.007 s of 0\.008 s \(8[78]%\)", out), out[-2000:]
    # (OpenFOAM purges only what this run wrote: the folders of the run before stay)
    assert kept() == ["0.004", "0.005", "0.007", "0.008"]


def test_a_run_started_again_at_the_same_time_keeps_the_earlier_outputs(case):
    """Run to 0.002 s, then again from 0 to 0.001 s in the same folder: the first run's snapshot file (2 write times)
    and tables are kept beside the second's (renamed <file>.1), which readers of the run's outputs skip."""
    control = case / "system" / "controlDict"
    set_entry(control, "endTime", "0.002")
    set_entry(control, "writeInterval", "10")
    run(["sediFoamRs"], case)
    first = snapshots(case / "postProcessing" / "snapshots" / "0" / "snapshots.h5")
    set_entry(control, "endTime", "0.001")
    code, out = run(["sediFoamRs"], case)
    folder = case / "postProcessing" / "snapshots" / "0"
    times = lambda path: [round(s[0], 9) for s in snapshots(path)]  # noqa: E731
    assert times(folder / "snapshots.h5.1") == [round(s[0], 9) for s in first] == [0.001, 0.002]
    assert times(folder / "snapshots.h5") == [0.001]
    for table in ["particles/0/particles.dat", "timing/0/timing.dat", "traffic/0/traffic.dat"]:
        assert (case / "postProcessing" / f"{table}.1").is_file(), table
    assert "of an earlier run is kept as" in out
