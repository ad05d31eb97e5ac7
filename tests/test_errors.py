"""Misuse gets a clear error that names the file, the entry or the particle, raised by sediFoamRs before LAMMPS
or OpenFOAM stop on their own, and without losing what was written."""
import re

import pytest

from conftest import TOP, copy_case, mpirun, run, set_entry


@pytest.fixture
def case(tmp_path):
    return copy_case("settling", tmp_path / "settling")


def solve(case, np_=1):
    cmd = ["sediFoamRs"] if np_ == 1 else [*mpirun(np_), "sediFoamRs", "-parallel"]
    if np_ > 1:
        run(["decomposePar"], case)
    code, out = run(cmd, case, check=False)
    assert code != 0, f"the run should have failed:\n{out[-2000:]}"
    return out


def test_misspelled_cloud_properties_keyword(case):
    set_entry(case / "constant" / "cloudProperties", "dragModle", "Stokes")
    out = solve(case)
    assert "sedibridge: constant/cloudProperties: entry 'dragModle': unknown keyword; did you mean 'dragModel'?" in out
    assert not (case / "log.lammps").exists(), "LAMMPS must not have been started"


@pytest.mark.parametrize("name, text, why", [
    ("cloudProperties", "", "(it is empty, or has none)"),
    ("cloudProperties", "FoamFile { version 2.0; format ascii; class volScalarField; object cloudProperties; }\n"
                        "lammpsInput \"in.lammps\";\n", "(its class is volScalarField)"),
    ("driveProperties", "drive meanVelocity;\n", "(it is empty, or has none)"),
])
def test_optional_dictionary_that_is_there_but_unreadable(case, name, text, why):
    # read as absent, the run would go on without its particles (fluid only) or its drive, and end with success
    (case / "constant" / name).write_text(text)
    out = solve(case)
    assert f'"constant/{name}" is there but is not a dictionary OpenFOAM reads: it needs a FoamFile header of ' \
           f"class dictionary {why}. Remove the file to run without it." in out, out[-2000:]
    assert not (case / "log.lammps").exists(), "LAMMPS must not have been started"


def test_misspelled_keyword_on_two_ranks(case):
    set_entry(case / "constant" / "cloudProperties", "particleBouyancy", "on")
    out = solve(case, 2)
    assert "entry 'particleBouyancy': unknown keyword; did you mean 'particleBuoyancy'?" in out


def test_malformed_value_says_what_was_expected(case):
    set_entry(case / "constant" / "cloudProperties", "g", "(0 -9.81)")
    out = solve(case)
    assert "entry 'g': '( 0 -9.81 )' has 2 components, not 3 (expected gravitational acceleration in m/s^2" in out


def test_unknown_drag_model_lists_the_known_ones(case):
    set_entry(case / "constant" / "cloudProperties", "dragModel", "Stoks")
    out = solve(case)
    assert ("entry 'dragModel': unknown drag model 'Stoks' (known: Stokes, SchillerNaumann, SyamlalOBrien, DiFelice, "
            "Gidaspow, Beetstra)") in out


def test_missing_lammps_input_script(case):
    set_entry(case / "constant" / "cloudProperties", "lammpsInput", '"bed.in"')
    out = solve(case)
    assert (f"constant/cloudProperties: entry 'lammpsInput': the LAMMPS input script '{case}/bed.in' does not exist"
            in out)
    assert not (case / "log.lammps").exists()


def test_input_script_without_fix_fluid_drag(case):
    script = case / "in.lammps"
    script.write_text(script.read_text().replace("fix             fluid all fluid/drag", ""))
    out = solve(case)
    assert f"LAMMPS input script '{script}': defines no 'fix ID group fluid/drag'" in out


def test_dem_step_that_does_not_divide_the_cfd_step(case):
    script = case / "in.lammps"
    script.write_text(script.read_text().replace("timestep        1e-5", "timestep        3e-5"))
    out = solve(case)
    assert "the CFD time step 0.0001 s (system/controlDict deltaT) is not an integer multiple of the DEM time step" in out


def test_input_script_in_other_units(case):
    script = case / "in.lammps"
    script.write_text(script.read_text().replace("units           si", "units           cgs"))
    out = solve(case)
    assert "uses 'units cgs'; the coupling works in SI: use 'units si'" in out


def test_particle_outside_the_fluid_mesh_is_named(case):
    """A grain that LAMMPS holds but the fluid mesh does not is never silently dropped."""
    script = case / "in.lammps"
    text = script.read_text().replace("0 0.008 0 0.004 units box", "0 0.010 0 0.004 units box")
    text = text.replace("create_atoms    1 single 0.0029 0.0044 0.0031", "create_atoms    1 single 0.0029 0.0090 0.0031")
    script.write_text(text)
    out = solve(case)
    assert "sedibridge: particle 4: at [0.0029, 0.009, 0.0031] m, outside the fluid mesh at CFD step 0 (t = 0 s)" in out


def test_fix_fluid_drag_without_a_fluid(tmp_path):
    """sedi-lammps runs LAMMPS scripts with the project's fix styles but no fluid: fix fluid/drag refuses."""
    code, out = run(["sedi-lammps", "-in", str(TOP / "cases" / "settling" / "in.lammps")], tmp_path, check=False)
    assert code != 0
    assert "ERROR: Fix fluid/drag has no fluid: this LAMMPS was not started by a coupled solver" in out


def test_sedi_lammps_with_a_missing_script(tmp_path):
    code, out = run(["sedi-lammps", "-in", "nowhere.in"], tmp_path, check=False)
    assert code == 2 and "the input script 'nowhere.in' does not exist" in out


def test_non_symmetric_smoothing_tensor(case):
    set_entry(case / "constant" / "cloudProperties", "smoothDirection", "(1 0 0 0.5 1 0 0 0 1)")
    out = solve(case)
    assert "constant/cloudProperties: entry 'smoothDirection':" in out and "is not a finite symmetric tensor" in out
    assert not (case / "log.lammps").exists()


@pytest.mark.parametrize("arguments, message", [
    ("1000", "Illegal fix fluid/drag command: keyword 1000 needs a value"),
    ("density 1000", "unknown keyword density (known: rhof, cvm, substep)"),
    ("rhof -1", "rhof must be a positive density (kg/m^3), not -1"),
    ("cvm 0.5", "give the carrier density with rhof too"),
    ("substep maybe", "substep must be yes or no, not maybe"),
])
def test_fix_fluid_drag_with_bad_arguments(case, arguments, message):
    script = case / "in.lammps"
    script.write_text(script.read_text().replace("fix             fluid all fluid/drag",
                                                 f"fix fluid all fluid/drag {arguments}"))
    assert message in solve(case)


def test_added_mass_density_must_be_the_fluids(case):
    script = case / "in.lammps"
    script.write_text(script.read_text().replace("fix             fluid all fluid/drag", "fix fluid all fluid/drag rhof 1025"))
    assert "fix fluid/drag gives 'rhof 1025' but the fluid's density is 1000 kg/m^3" in solve(case)


def test_fix_fluid_drag_must_come_after_the_forces(case):
    script = case / "in.lammps"
    script.write_text(script.read_text() + "\nfix late all addforce 0 0 0\n")
    assert "Fix fluid/drag must be defined after every fix that adds or sets forces; fix late (style addforce) " \
        "comes after it" in solve(case)


def test_every_wrong_entry_and_script_check_is_reported_at_once(case):
    """A SediFoam user's port fails once with all it must change, not once per run: two wrong cloudProperties
    entries in one message (each with its entry named), and once they are right, the script's four disagreements
    with the case (rhof against rhob, a fix after fix fluid/drag, gravity against g, a timestep that does not
    divide deltaT) in one message, before the first CFD step."""
    cloud = case / "constant" / "cloudProperties"
    set_entry(cloud, "dragModle", "Stokes")
    set_entry(cloud, "maxPossibleAlpha", "1.5")
    out = solve(case)
    assert "2 entries are wrong:" in out and "entry 'dragModle': unknown keyword" in out, out[-2000:]
    assert "entry 'maxPossibleAlpha': 1.5 is not in (0, 1)" in out, out[-2000:]
    assert not (case / "log.lammps").exists(), "LAMMPS must not have been started"

    text = cloud.read_text()
    cloud.write_text("\n".join(line for line in text.splitlines() if not line.startswith(("dragModle", "maxPossible"))))
    script = case / "in.lammps"
    text = script.read_text().replace("fix             fluid all fluid/drag", "fix fluid all fluid/drag rhof 1025")
    text = re.sub(r"^timestep\s+\S+", "timestep 3e-5", text, flags=re.M)
    text = re.sub(r"^(fix\s+\S+\s+all\s+gravity\s+)\S+", r"\g<1>9.7", text, flags=re.M)
    script.write_text(text + "\nfix late all addforce 0 0 0\n")
    out = solve(case)
    assert "in.lammps': 4 problems:" in out, out[-3000:]
    for part in ("fix fluid/drag gives 'rhof 1025' but the fluid's density is 1000 kg/m^3",
                 "Fix fluid/drag must be defined after every fix that adds or sets forces; fix late (style addforce)",
                 "is not an integer multiple of the DEM time step 0.00003 s",
                 "gravity pulls with (0 -9.7 0) m/s^2, but constant/cloudProperties gives g (0 -9.81 0)"):
        assert part in out, (part, out[-3000:])
    assert "\nTime = " not in out


def test_fix_fluid_drag_needs_spheres(case):
    script = case / "in.lammps"
    text = script.read_text().replace("atom_style      sphere", "atom_style      atomic")
    text = "\n".join(line for line in text.splitlines()
                     if not line.startswith(("set ", "pair_style", "pair_coeff", "fix             integrate",
                                             "fix             bottom")))
    text = text.replace("create_box      1 box", "create_box      1 box\nmass            1 1e-9")
    script.write_text(text + "\n")
    out = solve(case)
    assert "ERROR: Fix fluid/drag requires atom style sphere" in out



@pytest.mark.parametrize("substep, remedy", [
    ("", "holds the drag over the CFD step of 1e-4 s: give the fix 'substep yes' (the drag follows the grain at every "
         "DEM step), or a CFD step below 4.711e-6 s"),
    (" substep yes", "the fix updates the drag every DEM step of 1e-5 s: give LAMMPS a timestep below 4.711e-6 s"),
])
def test_drag_held_over_a_step_longer_than_twice_the_relaxation_time(case, substep, remedy):
    """Grains of 4 um relax to the fluid in m/K = rho_p d^2 / (18 mu) = 2.4e-6 s (Stokes), far below the CFD step
    (1e-4 s) over which the fix holds the drag, and below half the DEM step (1e-5 s) over which 'substep yes'
    holds it: the explicit drag would overshoot and grow until LAMMPS loses the atoms. The bridge stops at the
    first coupling step, naming a grain and the remedy."""
    script = case / "in.lammps"
    text = script.read_text().replace("diameter 80e-6", "diameter 4e-6")
    script.write_text(text.replace("fix             fluid all fluid/drag", "fix             fluid all fluid/drag" + substep))
    out = solve(case)
    # Stokes: 2650 kg/m^3 (4e-6 m)^2 / (18 x 1e-3 Pa s) = 2.356e-6 s
    assert "its drag relaxation time m/K is 2.356e-6 s, below half the step" in out, out[-2000:]
    assert remedy in out and re.search(r"particle [1-4]: at CFD step 0 \(t = 0 s\)", out), out[-2000:]
    assert "Lost atoms" not in out


FIX_FLUID = "fix             fluid all fluid/drag"
GRAVITY = "fix             weight all gravity 9.81 vector 0 -1 0"
BOX = "region          box block 0 0.004 0 0.008 0 0.004 units box"


@pytest.mark.parametrize("old, new, message", [
    # a script that runs LAMMPS before the solver does: LAMMPS would stay ahead of the fluid all run
    (FIX_FLUID, f"run 10\n{FIX_FLUID}",
     "LAMMPS is at step 10 before the coupled run starts at time 0 (DEM step 0): the script runs LAMMPS itself"),
    # the grains' weight (LAMMPS) and their buoyancy (the bridge, from g) under different gravities
    (GRAVITY, GRAVITY.replace("9.81", "98.1"),
     "fix weight gravity pulls with (0 -98.1 0) m/s^2, but constant/cloudProperties gives g (0 -9.81 0)"),
    (GRAVITY, GRAVITY.replace("0 -1 0", "0 0 -1"),
     "fix weight gravity pulls with (0 0 -9.81) m/s^2, but constant/cloudProperties gives g (0 -9.81 0)"),
    (GRAVITY, "", "has no fix gravity, but constant/cloudProperties gives g (0 -9.81 0)"),
    # LAMMPS periodic where the mesh has walls: a grain would pass through the wall
    ("boundary        f f f", "boundary        p f f",
     "makes the box periodic along x ('boundary' p), but the fluid mesh has no cyclic patches along x"),
    # a box smaller than the mesh: a grain placed above 7 mm is never created
    (BOX, BOX.replace("0 0.008", "0 0.007"),
     "LAMMPS's box spans 0 to 0.007 m along y, the fluid mesh 0 to 0.008 m: the box must cover the mesh"),
    # grains that fix nve/sphere moves but the fluid does not push
    (FIX_FLUID, "group           some id 1 2\nfix             fluid some fluid/drag",
     "Fix fluid/drag: fix integrate (style nve/sphere) moves 2 atoms outside fix fluid/drag's group some (atom 3 "
     "first): they would feel no fluid force"),
])
def test_lammps_and_the_case_disagree(case, old, new, message):
    """What the script and the case must agree on is checked before the coupled run starts, each disagreement
    named with the entry to change (the settling case's box is 4 x 8 x 4 mm, walls all round, g (0 -9.81 0))."""
    script = case / "in.lammps"
    assert old in script.read_text()
    script.write_text(script.read_text().replace(old, new))
    out = solve(case)
    assert message in out, out[-2000:]
    assert "Lost atoms" not in out


@pytest.mark.parametrize("scheme", ["Euler", "Chebyshev"])
def test_bandwidth_wider_than_the_domain(case, scheme):
    """0.2 m, 25 times the settling box's 8 mm height: refused before LAMMPS starts, whatever the kernel."""
    set_entry(case / "constant" / "cloudProperties", "diffusionScheme", scheme)
    set_entry(case / "constant" / "cloudProperties", "diffusionBandWidth", "0.2")
    out = solve(case)
    assert "entry 'diffusionBandWidth': 0.2 m is wider than the fluid mesh, at most 0.008 m across" in out, out[-2000:]
    assert not (case / "log.lammps").exists(), "LAMMPS must not have been started"


@pytest.mark.parametrize("value, says", [("water", "has no number"), ("-1000", "-1000 is not positive")])
def test_fluid_density_that_is_not_one(case, value, says):
    set_entry(case / "constant" / "transportProperties", "rhob", value)
    out = solve(case)
    assert f"constant/transportProperties: entry 'rhob': {says}; expected the fluid density in kg/m^3" in out, \
        out[-2000:]
    assert not (case / "log.lammps").exists(), "LAMMPS must not have been started"


@pytest.mark.parametrize("np_", [1, 2])
def test_grain_lost_through_a_wall_is_named(case, np_):
    """Without the settling case's floor (fix wall/gran), a grain started 0.2 mm above the bottom of the box at
    1 m/s downwards leaves LAMMPS's box (f, the mesh's bottom) within 3 CFD steps: LAMMPS drops it and would stop
    with "Lost atoms: original 4 current 3" only; the bridge names it, where and how fast it went, and why."""
    script = case / "in.lammps"
    text = script.read_text()
    text = text.replace("create_atoms    1 single 0.0011 0.0041 0.0011", "create_atoms    1 single 0.0011 0.0002 0.0011")
    text = text.replace("velocity        all set 0 0 0", "velocity        all set 0 -1 0")
    script.write_text("\n".join(line for line in text.splitlines() if "wall/gran" not in line) + "\n")
    out = solve(case, np_)
    assert re.search(r"LAMMPS lost 1 of its 4 grains over the last CFD step's DEM steps: grain 1 \(last coupled at "
                     r"x = \[0\.0011\d*, [0-9.e-]+, 0\.0011\d*\] m, v = \[[^]]+\] m/s: at that velocity it left "
                     r"through the lower y boundary of LAMMPS's box \(0 m\) within the CFD step\)", out), out[-2000:]
    assert "ERROR: Lost atoms" not in out


def test_frozen_grains_inside_the_fluid_forces_group(case):
    """fix freeze zeroes its atoms' forces before fix fluid/drag adds the fluid's: a frozen grain in the fix's
    group would move (it rose 3.9 um in 2 ms at 3 mm/s before this check)."""
    script = case / "in.lammps"
    text = script.read_text().replace("fix             weight all gravity",
                                      "group           one id 1\nfix             hold one freeze\nfix             weight all gravity")
    script.write_text(text)
    out = solve(case)
    assert "Fix fluid/drag: fix hold (style freeze) holds 1 atoms inside fix fluid/drag's group all (atom 1 first)" \
        in out, out[-2000:]


def test_prescribed_bed_beside_a_lammps_script(case):
    """A prescribed bed runs without LAMMPS: the script the case names would be ignored, and its grains with it."""
    cloud = case / "constant" / "cloudProperties"
    cloud.write_text(cloud.read_text() + "\nprescribedSolidFraction 0.3;\nprescribedDiameter 1e-4;\n")
    out = solve(case)
    assert ("entry 'prescribedSolidFraction': makes the run a prescribed bed without LAMMPS, but lammpsInput names a "
            "LAMMPS script too") in out, out[-2000:]


def test_prescribed_bed_denser_than_the_cap(case):
    cloud = case / "constant" / "cloudProperties"
    text = "\n".join(line for line in cloud.read_text().splitlines() if not line.startswith("lammpsInput"))
    cloud.write_text(text + "\nprescribedSolidFraction 0.9;\nprescribedDiameter 1e-4;\n")
    out = solve(case)
    assert "entry 'prescribedSolidFraction': 0.9 is above maxPossibleAlpha 0.64" in out, out[-2000:]


def test_end_time_before_the_start(case):
    set_entry(case / "system" / "controlDict", "endTime", "-0.001")
    out = solve(case)
    assert "system/controlDict: endTime -0.001 is before the start time 0: there is nothing to run" in out
    assert not (case / "log.lammps").exists(), "LAMMPS must not have been started"


def test_adjusted_step_below_one_dem_step(case):
    """maxDeltaT 5e-6 s under LAMMPS's timestep of 1e-5 s: every CFD step would have been one DEM step, twice
    what maxDeltaT allows, without a word."""
    control = case / "system" / "controlDict"
    for key, value in [("adjustTimeStep", "yes"), ("maxCo", "0.5"), ("maxDeltaT", "5e-6")]:
        set_entry(control, key, value)
    out = solve(case)
    assert ("entry 'adjustTimeStep': the fluid asks for a CFD step of 5e-6 s (maxCo, maxDeltaT) at t = 0 s, below "
            "one DEM step of 1e-5 s") in out, out[-2000:]


def test_settings_in_effect_and_contacts_are_said(case):
    """A keyword given twice holds its last value, as OpenFOAM reads dictionaries: the log says what holds. A pair
    style that is not granular gives snapshots without contacts: the log says so."""
    cloud = case / "constant" / "cloudProperties"
    cloud.write_text(cloud.read_text() + "\ndragModel SchillerNaumann;\n")
    script = case / "in.lammps"
    text = re.sub(r"^pair_style .*$", "pair_style      lj/cut 1e-4", script.read_text(), flags=re.M)
    script.write_text(re.sub(r"^pair_coeff .*$", "pair_coeff      * * 0 1e-5", text, flags=re.M))
    set_entry(case / "system" / "controlDict", "endTime", "0.0002")
    code, out = run(["sediFoamRs"], case, check=False)
    assert code == 0, out[-2000:]
    said = next(line for line in out.splitlines() if line.startswith("sedibridge: constant/cloudProperties: "))
    assert "dragModel SchillerNaumann" in said and "dragModel Stokes" not in said, said
    assert "sedibridge: the pair style (lj/cut) is not granular: the snapshots carry no contacts" in out


def test_turbulent_dispersion_without_turbulence(case):
    """The settling case is laminar: its k is zero everywhere, so the grains would see no eddy."""
    set_entry(case / "constant" / "cloudProperties", "turbulentDispersion", "on")
    out = solve(case)
    assert ("constant/cloudProperties: entry 'turbulentDispersion': on, but the turbulence model's k is zero "
            "everywhere (constant/turbulenceProperties: laminar?)") in out, out[-2000:]
