"""The grains' turbulent dispersion (`turbulentDispersion`, bridge/src/closures/dispersion.rs), coupled for real:
tracer grains in a closed box of water at rest, under a frozen, uniform turbulence (Wilcox's kOmega with
`turbulence off`: k and omega stay their initial values, epsilon = betaStar k omega), on 2 ranks. With the eddy
lifetime k / epsilon (the crossing time switched off: `dispersionCrossingCoeff` so large that it never binds), each
grain sees eddy velocities of variance 2 k / 3 per component, renewed at the rate p = dt epsilon / k per CFD step
of dt (a Poisson process), so its velocity's autocorrelation is (2 k / 3) q^m over m steps (q = e^-p, no start in
m steps), and Taylor's theorem gives the mean square displacement of each component over n steps,

    <x^2>(n dt) = (2 k / 3) dt^2 (n + 2 sum_{m=1}^{n-1} (n - m) q^m),

for a grain that follows its eddy (its drag relaxation time, 2.2 ms, is a fiftieth of the eddies' 0.11 s)."""
import numpy as np
import pytest

from channel import write, write_numerics
from conftest import mpirun, particle_table, run, set_entry

RHO, NU = 1000.0, 1e-6
K, OMEGA, BETA_STAR = 1e-4, 100.0, 0.09          # epsilon = 9e-4 m^2/s^3, k / epsilon = 0.111 s
DT, STEPS, TABLE_EVERY = 1e-3, 500, 50
N_GRAINS, D = 1000, 2e-4                          # tracers: tau_p = rho d^2 / (18 mu) = 2.2 ms
WIDTH = 0.03                                      # the grains start in the middle 1 cm and spread about 2.4 mm


def box_case(case, end=DT * STEPS):
    """The closed box, 3 x 3 x 3 cells, walls all round, the fluid at rest, and the tracers in its middle."""
    w = WIDTH
    corners = [(0, 0, 0), (w, 0, 0), (w, w, 0), (0, w, 0), (0, 0, w), (w, 0, w), (w, w, w), (0, w, w)]
    write(case / "system" / "blockMeshDict", "dictionary", "blockMeshDict", f"""
vertices ({" ".join(f"({x} {y} {z})" for x, y, z in corners)});
blocks (hex (0 1 2 3 4 5 6 7) (3 3 3) simpleGrading (1 1 1));
boundary ( walls {{ type wall; faces ((0 4 7 3) (1 2 6 5) (0 1 5 4) (3 7 6 2) (0 3 2 1) (4 5 6 7)); }} );
""")
    write(case / "system" / "controlDict", "dictionary", "controlDict", f"""
application sediFoamRs;
startFrom latestTime;
startTime 0;
stopAt endTime;
endTime {end:g};
deltaT {DT:g};
writeControl timeStep;
writeInterval {STEPS // 2};
writeFormat binary;             // as the cases: the restart reads back every bit
writePrecision 16;
runTimeModifiable false;
libs ("libsediFoamRs.so");
""")
    write_numerics(case, tolerance=1e-12)
    write(case / "system" / "decomposeParDict", "dictionary", "decomposeParDict",
          "numberOfSubdomains 2; method simple; simpleCoeffs { n (2 1 1); }\n")
    write(case / "constant" / "transportProperties", "dictionary", "transportProperties",
          f"transportModel Newtonian; nu {NU}; rhob {RHO};\n")
    write(case / "constant" / "turbulenceProperties", "dictionary", "turbulenceProperties",
          "simulationType RAS; RAS { RASModel kOmega; turbulence off; printCoeffs on; }\n")
    write(case / "constant" / "cloudProperties", "dictionary", "cloudProperties", f"""
lammpsInput "in.lammps"; dragModel Stokes; particleBuoyancy off; g (0 0 0);
turbulentDispersion on; dispersionSeed 11; dispersionCrossingCoeff 1e12;
trajectoryWriteInterval {TABLE_EVERY};
""")
    walls = {"U": "type noSlip;", "p": "type zeroGradient;", "k": "type zeroGradient;",
             "omega": "type zeroGradient;", "nut": "type zeroGradient;"}
    for name, cls, dims, value in [("U", "volVectorField", "[0 1 -1 0 0 0 0]", "(0 0 0)"),
                                   ("p", "volScalarField", "[0 2 -2 0 0 0 0]", "0"),
                                   ("k", "volScalarField", "[0 2 -2 0 0 0 0]", f"{K}"),
                                   ("omega", "volScalarField", "[0 0 -1 0 0 0 0]", f"{OMEGA}"),
                                   ("nut", "volScalarField", "[0 2 -1 0 0 0 0]", f"{K / OMEGA}")]:
        write(case / "0" / name, cls, name,
              f"dimensions {dims};\ninternalField uniform {value};\nboundaryField {{ walls {{ {walls[name]} }} }}\n")
    lo, hi = WIDTH / 2 - 0.005, WIDTH / 2 + 0.005
    (case / "in.lammps").write_text(f"""\
variable        sedi_restarting index 0
units           si
atom_style      sphere
atom_modify     map array
boundary        f f f
newton          off
comm_modify     vel yes
if "${{sedi_restarting}} == 1" then "read_restart ${{sedi_restart_file}}" "jump SELF grains_made"
region          box block 0 {WIDTH} 0 {WIDTH} 0 {WIDTH} units box
create_box      1 box
region          middle block {lo} {hi} {lo} {hi} {lo} {hi} units box
create_atoms    1 random {N_GRAINS} 4711 middle units box
set             type 1 diameter {D}
set             type 1 density {RHO}
velocity        all set 0 0 0
label           grains_made
pair_style      zero {2 * D}
pair_coeff      * *
neighbor        {D} bin
timestep        1e-4
fix             integrate all nve/sphere
fix             fluid all fluid/drag
thermo          1000
""")


def taylor(n, p):
    """<x^2> / (2 k / 3 dt^2) after n steps of a velocity renewed at the rate p per step."""
    m = np.arange(1, n)
    return n + 2 * np.sum((n - m) * np.exp(-p * m))


def positions(table, time):
    at = np.isclose(table["time"], time, rtol=0, atol=1e-9)
    order = np.argsort(table["tag"][at])
    return table["tag"][at][order], np.stack([table[c][at][order] for c in ("x", "y", "z")], axis=1)


@pytest.fixture(scope="module")
def dispersed(tmp_path_factory):
    case = tmp_path_factory.mktemp("dispersion") / "box"
    box_case(case)
    run(["blockMesh"], case)
    run(["decomposePar"], case)
    _, log = run([*mpirun(2), "sediFoamRs", "-parallel"], case)
    assert "turbulentDispersion on" in log
    return case


def test_tracers_spread_as_taylors_random_walk(dispersed):
    """The mean square displacement over the 1,000 tracers, at every tenth of the run from the second to the ninth, against
    Taylor's <x^2> above, less the grains' lag behind their eddies (a first-order lag of tau_p takes
    tau_p d<x^2>/dt off: 1-9%): the mean over the three components within 8% (its standard error over 3,000
    displacements is 2.6%), each component within 15% (4.5%); the mean displacement within 4 standard errors of
    zero. Without the eddies the tracers would not move: the fluid is at rest."""
    table = particle_table(dispersed)
    tags, x0 = positions(table, 0.0)
    assert len(tags) == N_GRAINS
    p = DT * BETA_STAR * OMEGA
    tau_p = RHO * D**2 / (18 * RHO * NU)
    for n in range(2 * TABLE_EVERY, STEPS, TABLE_EVERY):  # the table holds the couplings, the last at 0.45 s
        t = n * DT
        tags_n, x = positions(table, t)
        assert np.array_equal(tags, tags_n)
        dx = x - x0
        taylor_n = [2 * K / 3 * DT**2 * taylor(m, p) for m in (n - 1, n, n + 1)]
        expected = taylor_n[1] - tau_p * (taylor_n[2] - taylor_n[0]) / (2 * DT)
        msd = (dx**2).mean(axis=0)
        assert abs(msd.mean() / expected - 1) < 0.08, f"t = {t:g} s: <dx^2> {msd} against {expected}"
        assert np.all(np.abs(msd / expected - 1) < 0.15), f"t = {t:g} s: <dx^2> {msd} against {expected}"
        assert np.all(np.abs(dx.mean(axis=0)) < 4 * np.sqrt(expected / N_GRAINS)), f"t = {t:g} s: mean {dx.mean(0)}"


def test_the_eddies_continue_across_a_restart_to_the_bit(dispersed, tmp_path):
    """The eddies are a hash of (seed, grain, CFD step): a run stopped at its write at half time and continued
    puts every tracer where the run in one go does, to the bit."""
    case = tmp_path / "box"
    box_case(case, end=DT * STEPS / 2)
    run(["blockMesh"], case)
    run(["decomposePar"], case)
    run([*mpirun(2), "sediFoamRs", "-parallel"], case)
    set_entry(case / "system" / "controlDict", "endTime", f"{DT * STEPS:g}")
    run([*mpirun(2), "sediFoamRs", "-parallel"], case)
    end = DT * (STEPS - TABLE_EVERY)  # the table's last coupling
    continued = particle_table(case, start=f"{DT * STEPS / 2:g}")
    tags, x = positions(continued, end)
    tags_once, x_once = positions(particle_table(dispersed), end)
    assert len(tags) == N_GRAINS and np.array_equal(tags, tags_once)
    assert np.array_equal(x, x_once)
