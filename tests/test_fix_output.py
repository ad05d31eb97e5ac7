"""fix fluid/drag's output as LAMMPS users read a fix's: its global vector (the fluid force on the group, f_ID[1..3]
in thermo) and its per-atom array (f_ID[1..3] in a dump), against the particle table the bridge writes."""
import re

import numpy as np

from conftest import copy_case, particle_table, run, set_entry

M = 10  # the settling case's DEM steps per CFD step: 1e-4 s / 1e-5 s


def test_thermo_and_dump_give_the_fluid_force_of_the_particle_table(tmp_path):
    """Over 20 CFD steps of the settling case (4 grains): at the end of CFD step k (LAMMPS step k M), thermo's
    f_fluid[1..3] is the sum over the grains, and the dump's f_fluid[1..3] each grain's, of the force the bridge
    computed at that step's coupling (particles.dat's Fx, Fy, Fz at t = (k - 1) dt): the held force, to 1e-12."""
    case = copy_case("settling", tmp_path / "settling")
    set_entry(case / "system" / "controlDict", "endTime", "0.002")
    set_entry(case / "constant" / "cloudProperties", "lammpsOutput", "everyStep")  # thermo at every CFD step
    script = case / "in.lammps"
    text = script.read_text()
    old = "thermo_style    custom step time atoms ke"
    assert old in text
    text = text.replace(old, f"{old} f_fluid[1] f_fluid[2] f_fluid[3]\nthermo_modify   format float %.17g")
    text += f"dump            forces all custom {M} dump.forces id f_fluid[1] f_fluid[2] f_fluid[3]\n"
    text += "dump_modify     forces format float %.17g\n"
    script.write_text(text)
    run(["sediFoamRs"], case)

    table = particle_table(case)
    times = np.unique(table["time"])
    assert len(times) == 20
    force = np.column_stack([table[f"F{c}"] for c in "xyz"])

    log = (case / "log.lammps").read_text()
    rows = re.findall(r"^\s*(\d+)\s+\S+\s+4\s+\S+\s+(\S+)\s+(\S+)\s+(\S+)\s*$", log, flags=re.M)
    # thermo prints at the end of each CFD step's run and again at the start of the next (the new forces by then):
    # the first line of each step
    thermo = {}
    for step, *f in rows:
        thermo.setdefault(int(step), np.array([float(x) for x in f]))
    dumped = {}
    for block in (case / "dump.forces").read_text().split("ITEM: TIMESTEP\n")[1:]:
        lines = block.splitlines()
        step = int(lines[0])
        atoms = lines[lines.index("ITEM: ATOMS id f_fluid[1] f_fluid[2] f_fluid[3]") + 1:]
        dumped.setdefault(step, {int(a.split()[0]): np.array([float(x) for x in a.split()[1:]]) for a in atoms})

    compared = 0
    for k, t in enumerate(times, start=1):
        at = np.isclose(table["time"], t, rtol=0, atol=1e-12)
        total = force[at].sum(axis=0)
        scale = np.abs(force[at]).max()
        assert k * M in thermo, f"no thermo line at LAMMPS step {k * M}"
        assert np.abs(thermo[k * M] - total).max() <= 1e-12 * scale, (k, thermo[k * M], total)
        for tag, f in zip(table["tag"][at], force[at]):
            assert np.abs(dumped[k * M][int(tag)] - f).max() <= 1e-12 * scale, (k, tag)
        compared += 1
    assert compared == 20
