"""The paper's sheet-flow cases (cases/sheetflow-case{1,2}[-reduced], written by tools/sheetflow-case.py), run for
real: the reduced Case 1 from its poured bed through scripts/validate (run, post-processing, report), restarted
from a write time against the uninterrupted run, and the full cases starting and running 10 CFD steps on 2
ranks."""
import filecmp
import glob
import json
import os
import re
import shutil

import h5py
import numpy as np
import pytest

from conftest import TOP, cell_values, mpirun, run, tool_module

RHO_S, RHO_F, G = 2650.0, 1000.0, 9.81


def test_shipped_cases_are_the_generators_output(tmp_path):
    run(["/usr/bin/python3", str(TOP / "tools" / "sheetflow-case.py"), "--all", str(tmp_path)], tmp_path)
    for name in ["sheetflow-case1", "sheetflow-case2", "sheetflow-case1-reduced", "sheetflow-case2-reduced"]:
        generated = sorted(p.relative_to(tmp_path / name) for p in (tmp_path / name).rglob("*") if p.is_file())
        shipped = sorted(p.relative_to(TOP / "cases" / name) for p in (TOP / "cases" / name).rglob("*") if p.is_file())
        assert generated == shipped, name
        for rel in generated:
            assert filecmp.cmp(tmp_path / name / rel, TOP / "cases" / name / rel, shallow=False), f"{name}/{rel}"


def test_a_case_coarsened_laterally_keeps_its_vertical_mesh_and_whole_cells(tmp_path):
    """--lateral-cells 20 10: the full Case 2 with 20 x 10 cells across (3 x 3 of its own each), its 180 in y and
    every other file as shipped; a count that does not divide the case's is refused."""
    gen = ["/usr/bin/python3", str(TOP / "tools" / "sheetflow-case.py"), "--case", "sheetflow-case2"]
    run([*gen, "--lateral-cells", "20", "10", str(tmp_path)], tmp_path)
    coarse, shipped = tmp_path / "sheetflow-case2-lateral-20x10", TOP / "cases" / "sheetflow-case2"
    assert "hex (0 1 2 3 4 5 6 7) (20 180 10)" in (coarse / "system" / "blockMeshDict").read_text()
    assert "hex (0 1 2 3 4 5 6 7) (60 180 30)" in (shipped / "system" / "blockMeshDict").read_text()
    for rel in (p.relative_to(shipped) for p in shipped.rglob("*") if p.is_file()):
        if str(rel) not in ("system/blockMeshDict", "README.md"):
            assert filecmp.cmp(coarse / rel, shipped / rel, shallow=False), rel
    code, out = run([*gen, "--lateral-cells", "7", "10", str(tmp_path)], tmp_path, check=False)
    assert code != 0 and "divisors" in out


def grains_volume(s):
    return (np.pi / 6 * s["particles/d"][:] ** 3).sum()


def snapshots(path):
    f = h5py.File(path, "r")
    return f, [f["snapshots"][k] for k in sorted(f["snapshots"])]


def check_run(case, grains, max_deficit=0.005, capped_below=None):
    """Every snapshot holds every grain; the averaged solid fraction holds their volume, but for what the cap
    maxPossibleAlpha = 0.64 takes from the cells of the fixed hexagonal layers (packed at 0.74, and the cells there
    are half a grain high), and with `capped_below` (m) every capped cell lies below that height; the mixture's
    continuity holds to round-off at every corrector."""
    f, snaps = snapshots(case / "postProcessing" / "snapshots" / "0" / "snapshots.h5")
    with f:
        volume = f["mesh/volume"][:]
        centre_y = f["mesh/centre"][:, 1]
        times = [s.attrs["time"] for s in snaps]
        for s in snaps:
            assert len(s["particles/tag"]) == grains
            assert np.array_equal(np.sort(s["particles/tag"][:]), np.arange(1, grains + 1))
            eps = s["fluid/eps_s"][:]
            capped = eps >= 0.64 - 1e-12
            assert eps.max() <= 0.64 + 1e-12 and capped.any()
            deficit = 1 - (eps * volume).sum() / grains_volume(s)
            print(f"t = {s.attrs['time']:.4g} s: {capped.sum()} cells at the cap, solid volume deficit {deficit:.2e}")
            assert 0 <= deficit < max_deficit
            if capped_below is not None:
                assert centre_y[capped].max() < capped_below, (centre_y[capped].max(), capped_below)
    log = (case / "log.sediFoamRs").read_text()
    errors = [abs(float(x)) for x in re.findall(r"global = (\S+),", log)]
    assert errors and max(errors) < 1e-12, max(errors)
    return times


@pytest.fixture(scope="module")
def reduced(tmp_path_factory):
    """scripts/validate on the reduced Case 1: its bed poured (5,760 grains), 16 CFD steps of 2.5e-4 s written
    every 8, post-processed and reported."""
    folder = tmp_path_factory.mktemp("reduced") / "case"
    run([str(TOP / "scripts" / "validate"), "sheetflow-case1-reduced", "-np", "2", "-until", "0.0008",
         "-write", "8", "-dir", str(folder), "-report", str(folder.parent / "report")], TOP, timeout=1800)
    return folder


def test_reduced_case_pours_its_bed_onto_the_fixed_layers(reduced):
    with h5py.File(reduced / "bed.h5") as f:
        s = f["snapshots/000000"]
        assert s.attrs["time"] == 0.0
        kinds = s["particles/type"][:]
        assert len(kinds) == 5760 and (kinds == 2).sum() == 3 * 288
        top = (s["particles/x"][:, 1] + 0.5 * s["particles/d"][:]).max()
    # the poured bed: 17 layers' worth of grains on 3 fixed layers, 0.27 mm grains, at a packing below the
    # hexagonal layers' 0.74: higher than their 20 layers would stand (4.46 mm)
    assert 4.5e-3 < top < 6.5e-3, top
    summary = dict(line.split(" ", 1) for line in
                   run(["sedi-post", "micro", "bed.h5", "--support-types", "2", "--out", "post-bed"], reduced)[1]
                   .strip().splitlines())
    fy = float(summary["support_force"].split()[1])
    # poured under the buoyant gravity g (1 - rho_f / rho_s): the fixed layers carry the mobile grains' buoyant
    # weight (the file's weights are the true ones)
    buoyant = float(summary["supported_weight"]) * (1 - RHO_F / RHO_S)
    print(f"fixed layers carry {-fy:.5e} N, the mobile grains' buoyant weight is {buoyant:.5e} N; interior "
          f"Voronoi fraction {float(summary['interior_mean_voronoi']):.3f}, CN {float(summary['interior_mean_cn']):.2f}")
    assert abs(-fy / buoyant - 1) < 0.01


def test_reduced_case_runs_conserving_grains_and_mixture(reduced):
    # The bed poured at friction 0.1 packs at 0.62 against the cap's 0.64, the fixed layers at 0.74: at the case's
    # b = 2 d the cap takes 1.0% of the solid volume (0.52% at 4 d), from the cells of the fixed layers and of the
    # poured grains nested in their top, within b above it (measured: cell centres up to 1.04 mm; the layers' top
    # 0.71 mm)
    with h5py.File(reduced / "bed.h5") as f:
        s = f["snapshots/000000"]
        fixed = s["particles/type"][:] == 2
        fixed_top = (s["particles/x"][:, 1] + 0.5 * s["particles/d"][:])[fixed].max()
    b = float(re.search(r"diffusionBandWidth\s+([^;]+);", (reduced / "constant" / "cloudProperties").read_text())[1])
    times = check_run(reduced, 5760, max_deficit=0.012, capped_below=fixed_top + b)
    assert [round(t, 9) for t in times] == [0.002, 0.004]
    # the grains start from the poured bed of bed.data and the fluid from -u2
    with h5py.File(reduced / "postProcessing" / "snapshots" / "0" / "snapshots.h5") as f:
        u = f["snapshots/000001/fluid/U"][:]
        y = f["mesh/centre"][:, 1]
        assert abs(u[y > 0.05, 0].mean() + 0.22) < 0.01


def test_reduced_case_is_post_processed_and_reported(reduced):
    post, report_dir = reduced / "post", reduced.parent / "report"
    names = [line for line in (post / "transport.dat").read_text().splitlines() if line.startswith("# ")][-1][2:].split()
    t = np.loadtxt(post / "transport.dat", ndmin=2)
    assert t.shape == (2, 8) and np.all(np.isfinite(t))
    q = dict(zip(names, t.T))
    # U = -u2 offshore: what moves, moves offshore, by Eq. 9 and by the grains' own flux
    assert np.all(q["q_sf"] <= 1e-12) and np.all(q["grain_flux"] <= 1e-12)
    for name in ["transport.png", "pdf.png", "kernel_0.png", "report.md", "summary.json"]:
        assert (report_dir / name).stat().st_size > 500, name
    summary = json.loads((report_dir / "summary.json").read_text())
    # 40 steps: no whole period, so no net rate (null, with its reason); the poured bed's CN peak is the paper's
    assert summary["net_transport_mm2_s"] is None and summary["cn_peak"] == 5
    report = (report_dir / "report.md").read_text()
    assert "| net transport rate | 53 mm^2/s | 56 mm^2/s | not available" in report
    assert "coordination number, peak of the PDF | 5 at t/T = 0 |" in report


def test_openfoams_utilities_read_the_two_rank_run(reduced, tmp_path):
    """reconstructPar and foamToVTK on the reduced Case 1's 2-rank run (its fluid drive and fields need nothing
    of sediFoamRs's): the reconstructed solid fraction at t = 0.004 holds the values of the snapshot there (the
    bridge's own gather of the two ranks' cells), to the 17 digits written."""
    case = tmp_path / "case"
    shutil.copytree(reduced, case, ignore=shutil.ignore_patterns("lammpsRestart", "post*"))
    control = case / "system" / "controlDict"
    control.write_text(re.sub(r"writeFormat\s+binary;", "writeFormat ascii; writePrecision 17;", control.read_text()))
    run(["reconstructPar", "-latestTime"], case)
    run(["foamToVTK", "-latestTime"], case)
    assert any((case / "VTK").iterdir())
    reconstructed = np.sort(cell_values(case / "0.004" / "epss"))
    with h5py.File(reduced / "postProcessing" / "snapshots" / "0" / "snapshots.h5") as f:
        snapshot = np.sort(f["snapshots/000001/fluid/eps_s"][:])
    assert len(reconstructed) == len(snapshot) == 4 * 180 * 2  # the case's cells
    assert np.abs(reconstructed - snapshot).max() <= 1e-15, np.abs(reconstructed - snapshot).max()


def test_restart_reproduces_the_uninterrupted_run(reduced, tmp_path):
    """Stopped at the write time 0.002 s and restarted: after 8 more CFD steps the fluid fields and the grains
    agree with the uninterrupted run within 1e-8 relative (to the bit, here)."""
    case = tmp_path / "restarted"
    shutil.copytree(reduced, case, ignore=shutil.ignore_patterns("postProcessing", "post*", "log.sediFoamRs"))
    for later in glob.glob(str(case / "processor*" / "0.004")):
        shutil.rmtree(later)
    (case / "lammpsRestart" / "0.004").unlink()
    code, out = run([*mpirun(2), "sediFoamRs", "-parallel"], case)
    assert "Starting time loop" in out and "Time = 0.00225\n" in out and "Time = 0.00025\n" not in out
    a, b = (h5py.File(p) for p in (reduced / "postProcessing" / "snapshots" / "0" / "snapshots.h5",
                                   case / "postProcessing" / "snapshots" / "0.002" / "snapshots.h5"))
    with a, b:
        sa, sb = a["snapshots/000001"], b["snapshots/000000"]
        assert abs(sa.attrs["time"] - sb.attrs["time"]) < 1e-12
        for group, name in [("particles", "x"), ("particles", "v"), ("particles", "fluid_force"), ("fluid", "U"),
                            ("fluid", "p"), ("fluid", "eps_s"), ("fluid", "Us")]:
            x, y = sa[group][name][:], sb[group][name][:]
            err = np.abs(x - y).max() / np.abs(x).max()
            print(f"{group}/{name}: {err:.1e}")
            assert err < 1e-8, f"{group}/{name}"
        contacts_a = {tuple(sorted(p)) for p in sa["contacts/ids"][:]}
        assert contacts_a == {tuple(sorted(p)) for p in sb["contacts/ids"][:]}


def test_a_run_restored_from_its_record_continues_exactly(reduced, tmp_path):
    """The reduced Case 1's run stopped after its write at 0.002 s (its snapshot at 0.004 s written, the restart
    not) and recorded (scripts/record); validate -record restores it into a new folder, as on another machine,
    runs on to 0.004 s and post-processes the whole run, the snapshot of 0.002 s read from the record's tables:
    the continuation's snapshot is the uninterrupted run's to the bit, and so are the whole run's tables."""
    first = tmp_path / "first"
    shutil.copytree(reduced, first, ignore=shutil.ignore_patterns("log.sediFoamRs"))
    for later in glob.glob(str(first / "processor*" / "0.004")) + glob.glob(str(first / "lammpsRestart" / "0.004*")):
        shutil.rmtree(later) if os.path.isdir(later) else os.unlink(later)
    record = tmp_path / "record"
    run([str(TOP / "scripts" / "record"), "save", str(first), str(record), "sheetflow-case1-reduced", "0"],
        tmp_path)
    assert sorted(p.name for p in (record / "chunks").iterdir()) == ["0.002_0.002"]
    second = tmp_path / "second"
    code, out = run([str(TOP / "scripts" / "validate"), "sheetflow-case1-reduced", "-np", "2", "-dir", str(second),
                     "-record", str(record), "-report", str(tmp_path / "report")], TOP, timeout=1200)
    assert "restored from" in out and (second / "prior" / "transport.dat").exists()
    a, b = (h5py.File(p) for p in (reduced / "postProcessing" / "snapshots" / "0" / "snapshots.h5",
                                   second / "postProcessing" / "snapshots" / "0.002" / "snapshots.h5"))
    with a, b:
        sa, sb = a["snapshots/000001"], b["snapshots/000000"]
        assert sa.attrs["time"] == sb.attrs["time"]
        for name in ["particles/x", "particles/v", "fluid/U", "fluid/eps_s"]:
            assert np.array_equal(sa[name][:], sb[name][:]), name
    for table in ["transport.dat", "layers.dat"]:
        assert np.array_equal(np.loadtxt(second / "post" / table), np.loadtxt(reduced / "post" / table)), table
    assert sorted(p.name for p in (record / "chunks").iterdir()) == ["0.002_0.002", "0.004_0.004"]


@pytest.mark.parametrize("theta, stable", [(0, False), (0.8, True)])
def test_packed_bed_at_the_reduced_step_needs_the_pressure_of_the_step_end(reduced, tmp_path, theta, stable):
    """The reduced Case 1 at its CFD step of 2.5e-4 s, from its poured bed at rest under the wave's start: with the
    grains' pressure force of the step's start (SediFoam's, particlePressureGradTheta 0) the bed's counterflow
    mode grows until the run diverges (measured: within 20 to 50 steps; the 1-D model's bound is 0.10 tau_d, about
    6e-5 s), with the case's 0.8 (0.49 tau_d, about 3e-4 s) the bed stays put over 100 steps: its grains' mean
    vertical velocity (the mode's) below 10 um/s (measured 5e-8 m/s; at theta 0 it grows to m/s), none faster than
    1 cm/s (the surface's, under the flow), and the Courant number near the flow's (0.22 m/s: 0.12)."""
    case = tmp_path / "case"
    shutil.copytree(reduced, case, ignore=shutil.ignore_patterns("postProcessing", "post*", "log.*", "lammpsRestart"))
    for later in glob.glob(str(case / "processor*" / "0.*")):
        shutil.rmtree(later)
    cloud = case / "constant" / "cloudProperties"
    cloud.write_text(re.sub(r"particlePressureGradTheta +[^;]+;", f"particlePressureGradTheta {theta};",
                            cloud.read_text()) + "snapshots off;\nlammpsRestart off;\ntrajectoryWriteInterval 100;\n")
    control = case / "system" / "controlDict"
    text = re.sub(r"endTime +[^;]+;", "endTime 0.025;", control.read_text())
    control.write_text(re.sub(r"writeInterval +[^;]+;", "writeInterval 1000;", text))
    code, out = run([*mpirun(2), "sediFoamRs", "-parallel"], case, check=False)
    courant = [float(x) for x in re.findall(r"Courant Number mean: \S+ max: (\S+)", out)]
    print(f"theta {theta}: rc {code}, {len(courant)} steps, largest Courant number {max(courant):.3g}")
    if stable:
        assert code == 0 and len(courant) == 100 and max(courant) < 0.3, out[-2000:]
        table = np.loadtxt(case / "postProcessing" / "particles" / "0" / "particles.dat", ndmin=2)
        names = (case / "postProcessing" / "particles" / "0" / "particles.dat").read_text().splitlines()[1][2:].split()
        v = table[:, [names.index(f"v{k}") for k in "xyz"]]
        print(f"grains' largest speed {np.linalg.norm(v, axis=1).max():.3g} m/s, mean vertical {v[:, 1].mean():.3g}")
        assert np.linalg.norm(v, axis=1).max() < 1e-2 and abs(v[:, 1].mean()) < 1e-5
    else:
        assert code != 0 or max(courant) > 1.5, f"theta 0 stayed stable: Courant number up to {max(courant)}"


def test_restart_without_lammps_restart_is_refused(reduced, tmp_path):
    case = tmp_path / "norestart"
    shutil.copytree(reduced, case, ignore=shutil.ignore_patterns("postProcessing", "post*", "lammpsRestart"))
    code, out = run([*mpirun(2), "sediFoamRs", "-parallel"], case, check=False)
    assert code != 0 and "the run starts at time 0.004" in out and "lammpsRestart/0.004" in out, out[-2000:]


@pytest.mark.parametrize("name,grains", [("sheetflow-case1", 256000), ("sheetflow-case2", 108000)])
def test_full_case_starts_and_runs_ten_steps_on_two_ranks(name, grains, tmp_path):
    """The full cases as the paper set them up (mesh, grains, wave), with the hexagonal bed of Allrun.pre -layered
    (the poured one is for a cluster): 10 CFD steps on 2 ranks, every grain in the snapshot, mixture conserved."""
    case = tmp_path / name
    shutil.copytree(TOP / "cases" / name, case)
    run(["foamDictionary", "-entry", "endTime", "-set", "0.001", "system/controlDict"], case)
    run(["foamDictionary", "-entry", "writeInterval", "-set", "10", "system/controlDict"], case)
    run(["./Allrun", "-np", "2", "-layered"], case, timeout=1800)
    log = (case / "log.sediFoamRs").read_text()
    assert log.count("\nTime = ") == 10
    # the hexagonal bed packs at pi / (3 sqrt 2) = 0.74 throughout: the cap takes at most 1 - 0.64 / 0.74 of it
    times = check_run(case, grains, max_deficit=1 - 0.64 / (np.pi / (3 * np.sqrt(2))))
    assert len(times) == 1 and abs(times[0] - 0.001) < 1e-12
    # OpenFOAM's utilities read the 2-rank run (Allrun decomposed it)
    run(["reconstructPar", "-latestTime"], case)
    run(["foamToVTK", "-latestTime", "-no-lagrangian"], case)
    assert (case / "0.001" / "epss").exists() and any((case / "VTK").iterdir())
    check_les_start(case, name)


def check_les_start(case, name):
    """The LES starts from its precursor's boundary layer at phase 0 (the RANS column two periods on, t = 10 s)
    with tools/perturb-velocity.py's seed on it: horizontally, the start's mean u_x is the column's profile (the
    seed's streaks cos(2 pi n_z z / L_z) average out over whole waves; its noise, uniform in [-1, 1] / 3, leaves
    a mean of standard deviation A / (3 sqrt(3 N)) over a layer's N cells: allowed 4 of them), its v and w means
    vanish alike; the seed's rms at its peak height y_b + delta is A sqrt(1/2 + 1/27) in u (streaks and noise) and
    nothing within the bed."""
    gen, read_field = tool_module("sheetflow-case.py"), tool_module("foam_files.py").read_field
    layers_of = tool_module("wave_bl.py").layers_of
    layer_statistics = tool_module("les-turbulence-report.py").layer_statistics
    c = gen.CASES[name]
    y_b, delta, amplitude = gen.bed_top(c), gen.LES_PERTURBATION_DELTA, gen.LES_PERTURBATION * gen.U2
    column = case / "precursor" / f"{name}-fluid-RAS"
    column_y, column_u = read_field(column / "0" / "C")[:, 1], read_field(column / "10" / "U")[:, 0]
    run(["postProcess", "-func", "writeCellCentres", "-time", "0"], case)
    centres, u = read_field(case / "0" / "C"), read_field(case / "0" / "U")
    layer, y, _ = layers_of(centres[:, 1], np.ones(len(centres)))
    counts = np.bincount(layer)
    mean, var, _, _ = layer_statistics(u, np.zeros(len(u)), layer, counts)
    order = np.argsort(column_y)
    allowed = 4 * amplitude / (3 * np.sqrt(3 * counts))
    assert np.all(np.abs(mean[:, 0] - np.interp(y, column_y[order], column_u[order])) < allowed)
    assert np.all(np.abs(mean[:, 1:]) < allowed[:, None])
    assert np.abs(column_u).max() > 0.2  # the profile is a wave's, not a start at rest
    rms = np.sqrt(var[:, 0])
    at_peak = np.argmin(abs(y - (y_b + delta)))
    envelope = (y[at_peak] - y_b) / delta * np.exp((1 - ((y[at_peak] - y_b) / delta) ** 2) / 2)
    assert abs(rms[at_peak] / (amplitude * envelope * np.sqrt(1 / 2 + 1 / 27)) - 1) < 0.05
    assert rms[y < y_b].max() < 1e-12
