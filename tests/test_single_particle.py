"""SediFoam's single-particle benchmark (its test "xiaocase3"), run for real: a sphere (d = 83 um, 2000 kg/m^3)
at rest in a 0.05 m/s water stream, Syamlal-O'Brien drag, no gravity, CFD step 2e-5 s, 100 DEM steps of 2e-7 s."""
import shutil

import numpy as np
import pytest

from conftest import copy_case, particle_table, reference_drag, run

U_STREAM, DT_CFD = 0.05, 2e-5


@pytest.fixture(scope="module")
def sphere(tmp_path_factory):
    case = copy_case("single-particle", tmp_path_factory.mktemp("single") / "single-particle")
    run(["sediFoamRs"], case)
    return case, particle_table(case)


def test_against_the_equation_of_motion_with_the_solvers_own_fluid(sphere):
    """The sphere's velocity against m dv/dt = K (U_f - v) + F_p, K from the independent drag script, with the fluid
    velocity and fraction the solver has at the sphere, F_p = -V_p grad(p) the pressure-gradient force of the
    solver's pressure there (the table's F - Fd, about 1% of the drag), and the force held over each CFD step. The coupling asks
    for 0.5%; it holds to round-off, 1e-9, which also catches a force that lags by one DEM step at each CFD step
    (2e-4 here: LAMMPS's 'run N pre no' integrates the previous forces in its first half-step)."""
    _, t = sphere
    drag = reference_drag()
    d, rho = t["d"][0], t["rho"][0]
    mass = rho * np.pi * d ** 3 / 6
    v = 0.0
    worst = 0.0
    for n in range(len(t["time"]) - 1):
        slip = np.array([t[f"Uf{c}"][n] - t[f"v{c}"][n] for c in "xyz"])
        speed = np.linalg.norm(slip)
        force = drag(d, t["epsf"][n], speed) / speed * slip[1]
        assert abs(force - t["Fdy"][n]) <= 1e-9 * abs(force) + 1e-30, f"step {n}: drag {t['Fdy'][n]} vs {force}"
        v += (force + t["Fy"][n] - t["Fdy"][n]) / mass * DT_CFD
        worst = max(worst, abs(v - t["vy"][n + 1]) / U_STREAM)
    print(f"largest difference from the equation of motion: {worst:.2e} of the stream speed")
    assert worst < 1e-9
    assert 0.99 < t["epsf"].min() < 1.0, "the sphere's own volume, averaged, lowers eps_f a little"


def test_openfoams_utilities_read_the_run(sphere, tmp_path):
    """decomposePar, reconstructPar and foamToVTK on the run's last time: the fields split in two and put together
    again are the run's (its ascii files, to the digit)."""
    case, _ = sphere
    copy = tmp_path / "copy"
    shutil.copytree(case, copy)
    (copy / "system" / "decomposeParDict").write_text(
        "FoamFile { version 2.0; format ascii; class dictionary; object decomposeParDict; }\n"
        "numberOfSubdomains 2; method simple; coeffs { n (2 1 1); }\n")
    run(["decomposePar", "-latestTime"], copy)
    shutil.move(copy / "0.006", tmp_path / "written")
    run(["reconstructPar", "-latestTime"], copy)
    run(["foamToVTK", "-latestTime"], copy)
    assert any((copy / "VTK").iterdir())
    for name in ("U", "p", "epss", "ULast"):
        written = (tmp_path / "written" / name).read_text().split("internalField")[1].split("boundaryField")[0]
        assert (copy / "0.006" / name).read_text().split("internalField")[1].split("boundaryField")[0] == written, name


def test_against_sediFoams_reference_curve(sphere):
    """Within 5% of the stream speed at every point of the reference curve, and within 2% after 2.5 ms."""
    case, t = sphere
    ref = np.loadtxt(case / "reference" / "single-particle-acceleration.dat")
    v = np.interp(ref[:, 0], t["time"], t["vy"])
    diff = np.abs(v - ref[:, 1]) / U_STREAM
    print(f"largest difference from the curve: {diff.max():.2%}; after 2.5 ms: {diff[ref[:, 0] > 2.5e-3].max():.2%}")
    assert diff.max() < 0.05
    assert diff[ref[:, 0] > 2.5e-3].max() < 0.02


def run_with_fix(tmp_path, keywords):
    case = copy_case("single-particle", tmp_path / "single-particle")
    script = case / "in.lammps"
    script.write_text(script.read_text().replace("fix             fluid all fluid/drag",
                                                 f"fix             fluid all fluid/drag {keywords}"))
    run(["sediFoamRs"], case)
    return particle_table(case)


def test_added_mass_slows_the_sphere_by_its_inertia(tmp_path):
    """With `rhof 1000 cvm 2` (an unphysically large C_vm, to make the effect large) the sphere's inertia is
    m + C_vm rho_f V_p = 2 m (its density is 2000 kg/m^3): it follows v_n+1 = v_n + (F_n + m_a A_n) dt / (m + m_a),
    F_n the held fluid force and A_n the fluid's acceleration DU_f/Dt at the sphere, both from the table. The
    sphere without added mass runs far from it: a wrong inertia cannot pass."""
    t = run_with_fix(tmp_path, "rhof 1000 cvm 2.0")
    d, rho = t["d"][0], t["rho"][0]
    mass = rho * np.pi * d ** 3 / 6
    added = 2.0 * 1000.0 * np.pi * d ** 3 / 6
    v_am, v_plain, worst, apart = 0.0, 0.0, 0.0, 0.0
    for n in range(len(t["time"]) - 1):
        v_am += (t["Fy"][n] + added * t["Ay"][n]) / (mass + added) * DT_CFD
        v_plain += t["Fy"][n] / mass * DT_CFD
        worst = max(worst, abs(v_am - t["vy"][n + 1]) / U_STREAM)
        apart = max(apart, abs(v_plain - t["vy"][n + 1]) / U_STREAM)
    print(f"added mass: largest difference from the equation of motion {worst:.2e} of the stream speed "
          f"(without added mass: {apart:.2e})")
    assert worst < 1e-9
    assert apart > 0.05


def test_substep_drag_follows_the_sphere_within_each_step(tmp_path):
    """With `substep yes` the drag is updated at every DEM step, K (U_f - v): over a CFD step of length dt the
    slip decays as exp(-K dt / m), not linearly as with the held force. The table's K = Fd / slip and U_f give
    the exact per-step solution v_n+1 = U_f - (U_f - v_n) exp(-K dt / m) (the fluid velocity's change along the
    sphere's path within a step is small here); the held form's Euler step differs from it by dt / (2 tau) of
    each increment."""
    t = run_with_fix(tmp_path, "substep yes")
    d, rho = t["d"][0], t["rho"][0]
    mass = rho * np.pi * d ** 3 / 6
    worst, apart = 0.0, 0.0
    for n in range(len(t["time"]) - 1):
        u, v = t["Ufy"][n], t["vy"][n]
        k = t["Fdy"][n] / (u - v)
        other = t["Fy"][n] - t["Fdy"][n]    # the pressure-gradient force, held
        exact = u + other / k - (u + other / k - v) * np.exp(-k * DT_CFD / mass)
        held = v + t["Fy"][n] / mass * DT_CFD
        worst = max(worst, abs(exact - t["vy"][n + 1]) / U_STREAM)
        apart = max(apart, abs(held - t["vy"][n + 1]) / U_STREAM)
    print(f"substep: largest step difference from the exponential solution {worst:.2e} of the stream speed "
          f"(from the held force's step: {apart:.2e})")
    assert worst < 0.1 * apart
