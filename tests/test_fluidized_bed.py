"""A fluidised bed, run for real: 1512 sand grains (d = 0.2 mm, 2650 kg/m^3) poured onto the floor of a water column
(laterally periodic, 8.08 d x 60 d x 8.08 d; poured by LAMMPS alone, with viscous damping, before the coupling
starts), with contacts; water enters at the bottom through a superficialVelocityInlet
whose velocity is ramped up in time, and leaves at the top at fixed pressure. Gidaspow drag: below eps_f = 0.8
it is Ergun's, so that the packed bed's pressure drop is Ergun's equation,
    dp / H = 150 mu U (1 - eps)^2 / (eps^3 d^2) + 1.75 rho_f U^2 (1 - eps) / (eps^3 d),
with U the superficial velocity and eps the bed's voidage. Once fluidised, the fluid carries the bed: the pressure
drop is its buoyant weight per unit area, N V_p (rho_p - rho_f) g / A. The pressure drop is sediFoamRs's p at the
inlet (it leaves out the hydrostatic part) against the outlet's 0, from a surfaceFieldValue function object.
"""
import numpy as np
import pytest

from channel import column_mesh, write, write_numerics
from conftest import cell_values, mpirun, particle_table, run

D, RHO_P, RHO_F, NU, G = 2e-4, 2650.0, 1000.0, 1e-6, 9.81
MU = RHO_F * NU
LAYERS = 42
N_GRAINS = 6 * 6 * LAYERS          # released from a jittered lattice, 6 x 6 per layer
WIDTH, HEIGHT = 8.08 * D, 60 * D
CELLS = (4, 30, 4)
# The inlet's superficial velocity (m/s) in time (s): two held levels in the packed regime (the soft contacts
# let the bed decompress while the flow rises, so the packed bed is measured at rest, at the end of each hold),
# then a ramp through fluidisation.
INLET = [(0.0, 0.0), (0.02, 0.0), (0.025, 1.2e-4), (0.06, 1.2e-4), (0.065, 2.4e-4), (0.10, 2.4e-4), (0.26, 3e-3)]
HOLDS = [(0.045, 0.06), (0.085, 0.10)]
U_MAX = INLET[-1][1]
END = INLET[-1][0]
BANDWIDTH = 4 * D                   # the averaging's b, the paper's 4 d


def ergun(u, eps, height):
    """Ergun's pressure drop (Pa) across a packed bed of voidage eps and height `height` at superficial u."""
    return height * (150 * MU * u * (1 - eps) ** 2 / (eps ** 3 * D ** 2) + 1.75 * RHO_F * u ** 2 * (1 - eps) / (eps ** 3 * D))


def bed_case(case):
    column_mesh(case / "system" / "blockMeshDict", WIDTH, HEIGHT, CELLS)
    w, h = WIDTH, HEIGHT
    write(case / "system" / "controlDict", "dictionary", "controlDict", f"""
application sediFoamRs; startFrom startTime; startTime 0; stopAt endTime; endTime {END!r}; deltaT 1e-4;
writeControl timeStep; writeInterval 100; writePrecision 14; runTimeModifiable false;
libs ("libsediFoamRs.so");  // superficialVelocityInlet, for decomposePar and reconstructPar
functions
{{
    inletPressure
    {{
        type surfaceFieldValue; libs ("libfieldFunctionObjects.so"); regionType patch; name inlet;
        operation areaAverage; fields (p); writeFields false; writeControl timeStep; writeInterval 20; log false;
    }}
}}
""")
    write_numerics(case, tolerance=1e-12, reference_cell=False)
    write(case / "constant" / "transportProperties", "dictionary", "transportProperties",
          f"transportModel Newtonian; nu {NU!r}; rhob {RHO_F!r};\n")
    write(case / "constant" / "turbulenceProperties", "dictionary", "turbulenceProperties",
          "simulationType laminar;\n")
    write(case / "constant" / "cloudProperties", "dictionary", "cloudProperties",
          'lammpsInput "in.lammps"; dragModel Gidaspow; g (0 -9.81 0); trajectoryWriteInterval 20;\n'
          f'diffusionBandWidth {BANDWIDTH!r};\n')
    cyclic = " ".join(f"{a}{k} {{ type cyclic; }}" for a in "xz" for k in "01")
    table = " ".join(f"({t!r} (0 {u!r} 0))" for t, u in INLET)
    write(case / "0" / "U", "volVectorField", "U", f"""
dimensions [0 1 -1 0 0 0 0]; internalField uniform (0 0 0);
boundaryField
{{
    {cyclic}
    inlet {{ type superficialVelocityInlet; superficialVelocity table ({table}); value uniform (0 0 0); }}
    outlet {{ type zeroGradient; }}
}}
""")
    write(case / "0" / "p", "volScalarField", "p", f"""
dimensions [0 2 -2 0 0 0 0]; internalField uniform 0;
boundaryField {{ {cyclic} inlet {{ type fixedFluxPressure; }} outlet {{ type fixedValue; value uniform 0; }} }}
""")
    (case / "in.lammps").write_text(f"""units           si
atom_style      sphere
atom_modify     map array
boundary        p f p
newton          off
comm_modify     vel yes
region          box block 0 {w!r} 0 {h!r} 0 {w!r} units box
create_box      1 box
lattice         custom 1e-4 a1 {w / 6e-4!r} 0 0 a2 0 2.2 0 a3 0 0 {w / 6e-4!r} basis 0.5 0.5 0.5
region          cloud block 0 {w!r} 0 {LAYERS * 2.2e-4!r} 0 {w!r} units box
create_atoms    1 region cloud
displace_atoms  all random 3.5e-5 0.9e-5 3.5e-5 4721 units box
set             type 1 diameter {D!r}
set             type 1 density {RHO_P!r}
velocity        all set 0 0 0
pair_style      gran/hooke/history 20 5.7143 9.0e4 4.5e4 0.4 1
pair_coeff      * *
neighbor        {0.25 * D!r} bin
neigh_modify    delay 0
timestep        2e-6
fix             integrate all nve/sphere
fix             weight all gravity {G!r} vector 0 -1 0
fix             floor all wall/gran hooke/history 20 5.7143 9.0e4 4.5e4 0.4 1 yplane 0.0 NULL
# The pour, LAMMPS alone: the grains fall onto the floor through a viscous medium and come to rest.
fix             pour all viscous 5e-7
run             50000
unfix           pour
reset_timestep  0               # the coupled run starts at the fluid's time 0
fix             fluid all fluid/drag
thermo          50000
""")
    run(["blockMesh"], case)


@pytest.fixture(scope="module", params=[1, 2], ids=["serial", "2 ranks"])
def bed(tmp_path_factory, request):
    """The bed run serially, or on 2 ranks split along y through the bed (decomposePar, the solver with -parallel,
    reconstructPar, foamToVTK on the last time): the tests hold the 2-rank run to the serial run's bounds."""
    case = tmp_path_factory.mktemp("fluidised") / "bed"
    bed_case(case)
    if request.param == 1:
        run(["sediFoamRs"], case)
    else:
        write(case / "system" / "decomposeParDict", "dictionary", "decomposeParDict",
              "numberOfSubdomains 2; method simple; coeffs { n (1 2 1); }\n")
        run(["decomposePar"], case)
        run([*mpirun(2), "sediFoamRs", "-parallel"], case)
        run(["reconstructPar"], case)
        run(["foamToVTK", "-latestTime"], case)
        assert any((case / "VTK").iterdir())
    rows = np.loadtxt(case / "postProcessing" / "inletPressure" / "0" / "surfaceFieldValue.dat")
    t, p = rows[:, 0], rows[:, 1] * RHO_F
    u = np.interp(t, *zip(*INLET))
    return case, t, u, p


def test_bed_is_a_stack_of_all_grains(bed):
    case, *_ = bed
    table = particle_table(case)
    assert np.all(np.unique(table["time"], return_counts=True)[1] == N_GRAINS)


def test_packed_bed_follows_ergun(bed):
    """At the end of each hold, the pressure drop is Ergun's, summed over the cells with the fluid fraction the
    coupled solver has there (the averaged eps_f), within 10%. Against the bed's own voidage, from the grains'
    positions, the ratio is lower: the averaging (b = 4 d) smears the bed's surface over a few d, and Ergun's
    convex dependence on eps_s then gives less drag there (printed, not asserted)."""
    case, t, u, dp = bed
    table = particle_table(case)
    n = N_GRAINS
    weight = n * np.pi * D ** 3 / 6 * (RHO_P - RHO_F) * G / WIDTH ** 2
    # The bed's height and voidage from the grains before the flow: for a bed of uniform voidage on the floor,
    # the grains' mean height is half the bed's.
    start = table["time"] == table["time"][table["time"] <= INLET[1][0]].max()
    height = 2 * table["y"][start].mean()
    eps = 1 - n * np.pi * D ** 3 / 6 / (WIDTH ** 2 * height)
    speeds = np.linspace(0, U_MAX, 3001)
    u_mf = np.interp(weight, ergun(speeds, eps, height), speeds)
    h = HEIGHT / CELLS[1]
    for t0, t1 in HOLDS:
        level = np.interp(t1, *zip(*INLET))
        assert level < 0.6 * u_mf, "the holds are in the packed regime"
        eps_f = cell_values(case / f"{t1:g}" / "epsf")
        model = ergun(level, eps_f[eps_f < 0.999], h).sum() / (CELLS[0] * CELLS[2])
        measured = dp[(t > t0) & (t <= t1 + 1e-9)]
        ratio, bed_ratio = measured / model, measured / ergun(level, eps, height)
        print(f"U {level:.2e} m/s ({level / u_mf:.2f} U_mf; bed {height * 1e3:.3f} mm, eps {eps:.4f}): "
              f"dp / Ergun(averaged eps_f) {ratio.min():.4f} .. {ratio.max():.4f}; "
              f"dp / Ergun(bed voidage) {bed_ratio.mean():.4f}")
        assert len(measured) >= 5
        assert np.all(np.abs(ratio - 1) < 0.10)


def test_fluidised_bed_carries_its_buoyant_weight(bed):
    case, t, u, dp = bed
    weight = N_GRAINS * np.pi * D ** 3 / 6 * (RHO_P - RHO_F) * G / WIDTH ** 2
    fluidised = u > 0.8 * U_MAX
    ratio = dp[fluidised] / weight
    print(f"fluidised dp / buoyant weight: mean {ratio.mean():.4f}, {ratio.min():.4f} .. {ratio.max():.4f} over "
          f"{fluidised.sum()} samples (weight {weight:.3f} Pa)")
    assert fluidised.sum() > 10
    # A fluidised bed's pressure drop fluctuates as it bubbles: its mean is the weight.
    assert abs(ratio.mean() - 1) < 0.03
    table = particle_table(case)
    last = table["time"] == table["time"].max()
    assert table["vy"][last].mean() > 0 or table["y"][last].min() > D / 2, "the bed has lifted off the floor"
