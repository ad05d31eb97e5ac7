"""sedi-post on LAMMPS-only beds written by `sedi-lammps --snapshot` (real LAMMPS runs), and on synthetic files
written here with h5py in the snapshot format: Voronoi fractions of lattices against their closed forms, a
poured bed against the packing and coordination numbers of random packings, the bed's weight on its fixed layer,
the kernel profiles' conservation of the grain count, the transport rate of a flux field with a known integral,
and the errors on bad input."""
import math
import shutil

import h5py
import numpy as np
import pytest

from conftest import TOP, run

LATTICE = """units si
atom_style sphere
boundary p {yb} p
newton off
comm_modify vel yes
lattice {style} {a}
region box block 0 {n} 0 {n} 0 {n}
create_box 1 box
create_atoms 1 box
set type 1 diameter {d} density 2650
pair_style gran/hooke/history 2000 NULL 0 NULL 0.5 0
pair_coeff * *
timestep 1e-6
"""


def lattice_snapshot(tmp_path, style, a, d, n=6, yb="p"):
    (tmp_path / "in.lattice").write_text(LATTICE.format(style=style, a=a, d=d, n=n, yb=yb))
    run(["sedi-lammps", "-in", "in.lattice", "--snapshot", "lattice.h5", "-log", "none", "-screen", "none"], tmp_path)
    return tmp_path / "lattice.h5"


def micro(tmp_path, h5, *extra):
    code, out = run(["sedi-post", "micro", str(h5), "--out", "post", *extra], tmp_path)
    summary = dict(line.split(" ", 1) for line in out.strip().splitlines())
    index = summary["snapshot"]
    table = np.loadtxt(tmp_path / "post" / f"micro_{index}.dat")
    return summary, table


def test_touching_fcc_and_simple_cubic_packings_have_their_closed_form_voronoi_fraction(tmp_path):
    d = 1e-3
    for style, a, exact in [("fcc", d * math.sqrt(2), math.pi / (3 * math.sqrt(2))), ("sc", d, math.pi / 6)]:
        folder = tmp_path / style
        folder.mkdir()
        _, t = micro(folder, lattice_snapshot(folder, style, a, d))
        print(f"{style}: Voronoi fraction {t[:, 6].min():.9f} .. {t[:, 6].max():.9f} (exact {exact:.9f})")
        assert np.abs(t[:, 6] - exact).max() < 1e-6


def test_overlapping_lattices_have_their_coordination_numbers(tmp_path):
    d = 1e-3
    for style, a, cn in [("fcc", 0.999 * d * math.sqrt(2), 12), ("sc", 0.999 * d, 6)]:
        folder = tmp_path / style
        folder.mkdir()
        summary, t = micro(folder, lattice_snapshot(folder, style, a, d))
        assert np.all(t[:, 7] == cn), f"{style}: {np.unique(t[:, 7])}"
        # the overlap's volume fraction: the sphere over the lattice's volume per grain
        per_grain = a**3 / (4 if style == "fcc" else 1)
        assert np.abs(t[:, 6] - math.pi / 6 * d**3 / per_grain).max() < 1e-6


def test_voronoi_cells_are_bounded_by_a_non_periodic_bottom(tmp_path):
    # a simple cubic lattice of touching grains whose lowest layer sits at y = 0 on a bounded bottom: those
    # cells are cut at y = 0, half the height of the others, so their fraction is twice pi/6 (as far as the
    # lattice's own box ends above) -- the volume LAMMPS's box gives them, not a periodic image
    _, t = micro(tmp_path, lattice_snapshot(tmp_path, "sc", 1e-3, 1e-3, n=6, yb="f"))
    y = t[:, 4]
    bottom, inner = t[y < 1e-9, 6], t[(y > 1e-4) & (y < 4.5e-3), 6]
    assert np.abs(inner - math.pi / 6).max() < 1e-6
    assert np.abs(bottom - math.pi / 3).max() < 1e-6


@pytest.fixture(scope="module")
def poured(tmp_path_factory):
    """A real LAMMPS pour: 1,872 grains (d = 1 mm) on a fixed hexagonal layer of 120, periodic in x and z, friction
    0.15."""
    folder = tmp_path_factory.mktemp("poured")
    run([str(TOP / "tools" / "hexbed.py"), "--d", "0.001", "--rows", "12", "--per-row", "10", "--layers", "1",
         "--fixed", "1", "--loose", "1872", "--height", "0.04", "--out", "bed.data"], folder)
    # friction 0.15 while pouring: the bed packs between random loose and random close packing (0.3 gives 0.598)
    run(["sedi-lammps", "-in", str(TOP / "tools" / "pour-bed.lammps"), "-var", "data", "bed.data", "-var", "mu", "0.15",
         "--snapshot", "bed.h5", "-log", "log.pour", "-screen", "none"], folder, timeout=900)
    return folder, folder / "bed.h5"


def test_poured_bed_interior_packs_and_touches_as_random_packings(poured):
    folder, h5 = poured
    s, t = micro(folder, h5, "--support-types", "2")
    vor, cn = float(s["interior_mean_voronoi"]), float(s["interior_mean_cn"])
    print(f"interior ({s['interior_particles']} grains): Voronoi fraction {vor:.4f}, coordination number {cn:.3f}")
    assert int(s["particles"]) == 1992 and int(s["interior_particles"]) > 1000
    assert 0.60 <= vor <= 0.64
    assert 4.5 <= cn <= 5.5
    # the coordination numbers are the overlapping neighbours found here from the positions alone (minimum image
    # across the periodic x and z), and the snapshot's own counts
    with h5py.File(h5) as f:
        p = f["snapshots/000000/particles"]
        x, d, counts = p["x"][:], p["d"][:], p["contacts"][:]
        length = f.attrs["box_hi"] - f.attrs["box_lo"]
    r = x[:, None, :] - x[None, :, :]
    for axis in (0, 2):
        r[..., axis] -= length[axis] * np.round(r[..., axis] / length[axis])
    overlapping = (np.einsum("ijk,ijk->ij", r, r) < (0.5 * (d[:, None] + d[None, :])) ** 2).sum(axis=1) - 1
    assert np.array_equal(overlapping, t[:, 7].astype(int)) and np.array_equal(counts, t[:, 7].astype(int))


def test_settled_bed_rests_its_weight_on_the_fixed_layer(poured):
    folder, h5 = poured
    s, _ = micro(folder, h5, "--support-types", "2")
    fx, fy, fz = map(float, s["support_force"].split())
    weight = float(s["supported_weight"])
    # 1,872 grains of d = 1 mm, 2650 kg/m^3 under 9.81 m/s^2
    assert abs(weight - 1872 * 2650 * math.pi / 6 * 1e-9 * 9.81) < 1e-12
    print(f"force on the fixed layer ({fx:.3e}, {fy:.4e}, {fz:.3e}) N, weight of the mobile bed {weight:.4e} N")
    assert abs(-fy / weight - 1) < 0.01
    assert math.hypot(fx, fz) < 0.01 * weight


def test_kernel_profiles_conserve_the_grain_count(poured):
    folder, h5 = poured
    run(["sedi-post", "kernel", str(h5), "--out", "post"], folder)
    k = np.loadtxt(folder / "post" / "kernel_0.dat")
    y, n = k[:, 0], k[:, 1]
    with h5py.File(h5) as f:
        ys = f["snapshots/000000/particles/x"][:, 1]
        lo, hi = f.attrs["box_lo"], f.attrs["box_hi"]
    h, b = 1e-3, 4e-3
    assert len(y) == 30 and abs(y[0] - 0.5 * h) < 1e-15
    assert ys.max() < 30 * h - 3 * b, "the check needs no grain within 3b of the grid's top"
    count = (n * h * (hi[0] - lo[0]) * (hi[2] - lo[2])).sum()
    print(f"integral of the number density: {count:.9f} for {len(ys)} grains")
    assert abs(count / len(ys) - 1) < 1e-6
    # inside the bed the kernel solid fraction is that of the packing
    assert 0.5 < k[8, 2] < 0.66


def test_force_network_lines_carry_the_contacts(poured):
    folder, h5 = poured
    run(["sedi-post", "network", str(h5), "--out", "post/network.vtp"], folder)
    text = (folder / "post" / "network.vtp").read_text()
    with h5py.File(h5) as f:
        contacts = f["snapshots/000000/contacts/normal_force"][:]
    assert f'NumberOfLines="{len(contacts)}"' in text
    forces = text.split('Name="normal_force" format="ascii">')[1].split("<")[0].split()
    assert np.allclose(np.array(forces, float), np.linalg.norm(contacts, axis=1), rtol=1e-12)
    # ParaView reads it: as many lines, each as long as its contact's branch vector
    script = folder / "read_network.py"
    script.write_text("import sys\nfrom paraview.simple import XMLPolyDataReader, CellSize, servermanager\n"
                      "data = servermanager.Fetch(CellSize(Input=XMLPolyDataReader(FileName=[sys.argv[1]])))\n"
                      "lengths = data.GetCellData().GetArray('Length')\n"
                      "print('lines', data.GetNumberOfLines(), *[lengths.GetValue(i) for i in range(data.GetNumberOfLines())])\n")
    code, out = run(["pvbatch", str(script), str(folder / "post" / "network.vtp")], folder)
    line = next(line for line in out.splitlines() if line.startswith("lines"))
    values = np.array(line.split()[1:], float)
    with h5py.File(h5) as f:
        branch = f["snapshots/000000/contacts/branch"][:]
    assert int(values[0]) == len(contacts) and np.allclose(values[1:], np.linalg.norm(branch, axis=1), rtol=1e-6)
    assert np.all(np.linalg.norm(branch, axis=1) < 1e-3), "contacts overlap: branch vectors shorter than d"


def test_densities_of_the_poured_bed_and_their_plots(poured):
    """The probability densities integrate to one; the coordination number's peaks at 5, as the paper's bed at
    t/T = 0; denser Voronoi cells have more contacts (the correlation the paper draws); sedi-plot draws them."""
    folder, h5 = poured
    with h5py.File(h5) as f:
        t = f["snapshots/000000"].attrs["time"]
    run(["sedi-post", "pdf", str(h5), "--period", str(4 * t), "--phases", "0.25", "--out", "post"], folder)
    cn = np.loadtxt(folder / "post" / "pdf_cn_phase_0.25.dat")
    vor = np.loadtxt(folder / "post" / "pdf_voronoi_phase_0.25.dat")
    assert abs(cn[:, 1].sum() - 1) < 1e-12 and abs(vor[:, 1].sum() * 0.02 - 1) < 1e-12
    assert cn[np.argmax(cn[:, 1]), 0] == 5
    corr = np.loadtxt(folder / "post" / "cn_vs_voronoi_phase_0.25.dat")
    loose, dense = corr[(corr[:, 0] > 0.5) & (corr[:, 0] < 0.56)], corr[(corr[:, 0] > 0.6) & (corr[:, 0] < 0.66)]
    mean = lambda rows: (rows[:, 1] * rows[:, 2]).sum() / rows[:, 2].sum()
    print(f"mean coordination number at Voronoi 0.50-0.56: {mean(loose):.2f}, at 0.60-0.66: {mean(dense):.2f}")
    assert mean(dense) > mean(loose) + 0.5
    code, out = run([str(TOP / "tools" / "sedi-plot.py"), "post", "--d", "0.001"], folder)
    for name in ["pdf", "cn_vs_voronoi"]:
        for ext in ("png", "pdf"):
            assert (folder / "post" / f"{name}.{ext}").stat().st_size > 10000


def synthetic_run(path, period=2.0, samples=40, periods=2.25, u0=0.3, u1=1.2, bed=7, cells_y=20, dy=1e-3):
    """A snapshot file of a 'run' whose flux is known: eps_s = 0.5 in the lowest `bed` layers and 0 above, the
    streamwise fluid velocity u0 + u1 sin(2 pi t / T) everywhere, on a mesh of 2 x cells_y x 2 cells; so
    q_sf(t) = 0.5 (u0 + u1 sin) bed dy and the net rate 0.5 u0 bed dy."""
    nx = nz = 2
    ys = (np.arange(cells_y) + 0.5) * dy
    centre = np.array([[(i + 0.5) * dy, y, (k + 0.5) * dy] for y in ys for i in range(nx) for k in range(nz)])
    n = len(centre)
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "sediFoamRs snapshots 1"
        f.attrs["box_lo"] = [0.0, 0.0, 0.0]
        f.attrs["box_hi"] = [nx * dy, cells_y * dy, nz * dy]
        f.attrs["periodic"] = np.array([1, 0, 1], dtype=np.int32)
        f.attrs["gravity"] = [0.0, -9.81, 0.0]
        f["mesh/centre"] = centre
        f["mesh/volume"] = np.full(n, dy**3)
        f["mesh/height"] = np.full(n, dy)
        times = np.arange(int(samples * periods) + 1) * period / samples
        for i, t in enumerate(times):
            g = f.create_group(f"snapshots/{i:06d}")
            g.attrs["time"] = t
            g.attrs["step"] = np.uint64(i)
            p = g.create_group("particles")
            p["tag"] = np.array([1], np.int32)
            p["type"] = np.array([1], np.int32)
            p["d"] = [dy]
            p["density"] = [2650.0]
            p["x"] = [[dy, dy, dy]]
            p["v"] = [[0.0, 0.0, 0.0]]
            p["fluid_force"] = [[0.0, 0.0, 0.0]]
            p["contacts"] = np.array([0], np.int32)
            fl = g.create_group("fluid")
            fl["eps_s"] = np.where(centre[:, 1] < bed * dy, 0.5, 0.0)
            u = np.zeros((n, 3))
            u[:, 0] = u0 + u1 * math.sin(2 * math.pi * t / period)
            fl["U"] = u
            fl["Us"] = u
            fl["p"] = np.zeros(n)
    return times


def test_transport_rate_and_net_rate_of_a_known_flux(tmp_path):
    times = synthetic_run(tmp_path / "run.h5")
    code, out = run(["sedi-post", "transport", "run.h5", "--period", "2.0", "--out", "post"], tmp_path)
    t = np.loadtxt(tmp_path / "post" / "transport.dat")
    expected = 0.5 * (0.3 + 1.2 * np.sin(2 * np.pi * times / 2.0)) * 7e-3
    assert np.allclose(t[:, 0], times) and np.abs(t[:, 2] - expected).max() < 1e-15
    net = float(out.split("net_rate ")[1].split()[0])
    print(f"net transport rate {net:.12e} m^2/s (exact {0.5 * 0.3 * 7e-3:.12e}) over 2 periods")
    assert abs(net - 0.5 * 0.3 * 7e-3) < 1e-14
    assert "over 2 period(s)" in out
    run([str(TOP / "tools" / "sedi-plot.py"), "post"], tmp_path)
    assert (tmp_path / "post" / "transport.png").stat().st_size > 10000


def test_phase_profiles_average_the_periods(tmp_path):
    synthetic_run(tmp_path / "run.h5")
    run(["sedi-post", "profiles", "run.h5", "--period", "2.0", "--phases", "0.25,0.5", "--out", "post"], tmp_path)
    p = np.loadtxt(tmp_path / "post" / "profiles_phase_0.25.dat")
    assert p.shape == (20, 6)
    assert np.allclose(p[:7, 2], 0.5) and np.all(p[7:, 2] == 0)
    assert np.allclose(p[:, 3], 0.3 + 1.2)  # U_f,x at t/T = 0.25 of both periods
    assert np.allclose(p[:7, 5], 0.5 * 1.5)
    run([str(TOP / "tools" / "sedi-plot.py"), "post"], tmp_path)
    assert (tmp_path / "post" / "profiles.pdf").stat().st_size > 5000


def test_bad_input_is_named(tmp_path):
    synthetic_run(tmp_path / "run.h5", periods=0.25)
    # a phase the run never reached
    code, out = run(["sedi-post", "profiles", "run.h5", "--period", "2.0", "--phases", "0.71"], tmp_path, check=False)
    assert code != 0 and "phase 0.71" in out and "t/T = 0.0000 to 0.2500" in out, out
    # a missing dataset
    shutil.copy(tmp_path / "run.h5", tmp_path / "broken.h5")
    with h5py.File(tmp_path / "broken.h5", "a") as f:
        del f["snapshots/000003/fluid/U"]
    code, out = run(["sedi-post", "transport", "broken.h5"], tmp_path, check=False)
    assert code != 0 and "broken.h5" in out and "/snapshots/000003/fluid/U" in out and "missing dataset" in out, out
    # an empty snapshot
    with h5py.File(tmp_path / "run.h5", "a") as f:
        for name in ["tag", "type", "d", "density", "contacts"]:
            del f[f"snapshots/000000/particles/{name}"]
            f[f"snapshots/000000/particles/{name}"] = np.zeros(0, np.int32 if name in ("tag", "type", "contacts") else float)
        for name in ["x", "v", "fluid_force"]:
            del f[f"snapshots/000000/particles/{name}"]
            f[f"snapshots/000000/particles/{name}"] = np.zeros((0, 3))
    code, out = run(["sedi-post", "network", "run.h5", "--index", "0"], tmp_path, check=False)
    assert code != 0 and "snapshot 0" in out and "has no particles" in out, out
    # no contacts, and a file that is not a snapshot file
    code, out = run(["sedi-post", "micro", "run.h5", "--index", "1"], tmp_path, check=False)
    assert code != 0 and "has no contacts" in out, out
    (tmp_path / "other.h5").write_bytes(b"")
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = [1.0]
    code, out = run(["sedi-post", "info", "other.h5"], tmp_path, check=False)
    assert code != 0 and "not a sediFoamRs snapshot file" in out, out
    code, out = run(["sedi-post", "info", "nowhere.h5"], tmp_path, check=False)
    assert code != 0 and "nowhere.h5" in out and "does not exist" in out, out


def test_help_names_every_command(tmp_path):
    code, out = run(["sedi-post", "--help"], tmp_path)
    for command in ["info", "micro", "kernel", "profiles", "transport", "pdf", "network"]:
        assert f"  {command}" in out
    code, out = run(["sedi-post", "kernel", "--help"], tmp_path)
    assert "--bandwidth" in out and "--cells" in out
