"""sedi-post on LAMMPS-only beds written by `sedi-lammps --snapshot` (real LAMMPS runs), and on synthetic files
written here with h5py in the snapshot format: Voronoi fractions of lattices against their closed forms, a
poured bed against the packing and coordination numbers of random packings, the bed at rest (each grain's
resultant contact force and the fixed layer's load against the submerged weight), no fixed-fixed contacts, the
kernel profiles' conservation of the grain count, the transport rate of a flux field with a known integral, the
Eq. 9 cut-off, a still bed's fluxes, several snapshot files of a restarted run with known period means, and the
errors on bad input."""
import json
import math
import os
import re
import shutil
import subprocess

import h5py
import numpy as np
import pytest

from conftest import TOP, case_env, run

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
        print(f"{style}: Voronoi fraction {t[:, 7].min():.9f} .. {t[:, 7].max():.9f} (exact {exact:.9f})")
        assert np.abs(t[:, 7] - exact).max() < 1e-6


def test_grains_just_outside_a_periodic_side_are_their_images_inside(tmp_path):
    """LAMMPS remaps atoms into a periodic box only when it rebuilds its lists, so a run's snapshot may hold a grain
    just outside a periodic side: shifted by 1.2 lattice spacings along x, the last column of the simple cubic
    lattice sits 0.2 a beyond the box, and its Voronoi fractions are still the lattice's pi / 6."""
    d = 1e-3
    h5 = lattice_snapshot(tmp_path, "sc", d, d)
    with h5py.File(h5, "r+") as f:
        for s in f["snapshots"].values():
            x = s["particles/x"][()]
            x[:, 0] += 1.2 * d
            assert x[:, 0].max() > 6 * d
            s["particles/x"][...] = x
    _, t = micro(tmp_path, h5)
    assert np.abs(t[:, 7] - math.pi / 6).max() < 1e-6


def test_overlapping_lattices_have_their_coordination_numbers(tmp_path):
    d = 1e-3
    for style, a, cn in [("fcc", 0.999 * d * math.sqrt(2), 12), ("sc", 0.999 * d, 6)]:
        folder = tmp_path / style
        folder.mkdir()
        summary, t = micro(folder, lattice_snapshot(folder, style, a, d))
        assert np.all(t[:, 8] == cn), f"{style}: {np.unique(t[:, 8])}"
        # the overlap's volume fraction: the sphere over the lattice's volume per grain
        per_grain = a**3 / (4 if style == "fcc" else 1)
        assert np.abs(t[:, 7] - math.pi / 6 * d**3 / per_grain).max() < 1e-6


def test_voronoi_cells_are_bounded_by_a_non_periodic_bottom(tmp_path):
    # a simple cubic lattice of touching grains whose lowest layer sits at y = 0 on a bounded bottom: those
    # cells are cut at y = 0, half the height of the others, so their fraction is twice pi/6 (as far as the
    # lattice's own box ends above) -- the volume LAMMPS's box gives them, not a periodic image
    _, t = micro(tmp_path, lattice_snapshot(tmp_path, "sc", 1e-3, 1e-3, n=6, yb="f"))
    y = t[:, 5]
    bottom, inner = t[y < 1e-9, 7], t[(y > 1e-4) & (y < 4.5e-3), 7]
    assert np.abs(inner - math.pi / 6).max() < 1e-6
    assert np.abs(bottom - math.pi / 3).max() < 1e-6


RHO_F, RHO_S, G = 1000.0, 2650.0, 9.81
BUOYANT = 1 - RHO_F / RHO_S  # the submerged weight over the weight


@pytest.fixture(scope="module")
def poured(tmp_path_factory):
    """A real LAMMPS pour: 1,872 grains (d = 1 mm, 2650 kg/m^3) on a fixed hexagonal layer of 120, periodic in x
    and z, friction 0.15, as the sheet-flow cases pour theirs: under the buoyant gravity g (1 - rho_f / rho_s) of
    quartz in water, the file recording the true gravity (by which sedi-post normalises)."""
    folder = tmp_path_factory.mktemp("poured")
    run([str(TOP / "tools" / "hexbed.py"), "--d", "0.001", "--rows", "12", "--per-row", "10", "--layers", "1",
         "--fixed", "1", "--loose", "1872", "--height", "0.04", "--out", "bed.data"], folder)
    # friction 0.15 while pouring: the bed packs between random loose and random close packing (0.3 gives 0.598)
    run(["sedi-lammps", "-in", str(TOP / "tools" / "pour-bed.lammps"), "-var", "data", "bed.data", "-var", "mu", "0.15",
         "-var", "g", str(G * BUOYANT), "--snapshot", "bed.h5", "--gravity", "0", str(-G), "0", "-log", "log.pour",
         "-screen", "none"], folder, timeout=900)
    return folder, folder / "bed.h5"


def test_poured_bed_interior_packs_and_touches_as_random_packings(poured):
    folder, h5 = poured
    s, t = micro(folder, h5, "--fixed-types", "2")
    vor, cn = float(s["interior_mean_voronoi"]), float(s["interior_mean_cn"])
    print(f"interior ({s['interior_particles']} grains): Voronoi fraction {vor:.4f}, coordination number {cn:.3f}")
    assert int(s["particles"]) == 1992 and int(s["mobile_particles"]) == 1872 and int(s["interior_particles"]) > 1000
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
    close = np.einsum("ijk,ijk->ij", r, r) < (0.5 * (d[:, None] + d[None, :])) ** 2
    np.fill_diagonal(close, False)
    # pairs of fixed grains are no contacts (the pour excludes them in LAMMPS, sedi-post leaves out any it finds)
    fixed = t[:, 1] == 2
    expected = (close & ~(fixed[:, None] & fixed[None, :])).sum(axis=1)
    assert np.array_equal(expected, t[:, 8].astype(int)) and np.array_equal(counts, expected)


def test_settled_bed_rests_its_submerged_weight_on_the_fixed_layer(poured):
    """At rest each grain's contacts carry its weight under LAMMPS's gravity, the buoyant one: the median
    resultant contact force over the mobile grains is m g (1 - rho_f / rho_s) within 2%, and the fixed layer
    carries the mobile grains' submerged weight within 0.1%."""
    folder, h5 = poured
    s, t = micro(folder, h5, "--fixed-types", "2", "--fluid-density", str(RHO_F))
    fx, fy, fz = map(float, s["support_force"].split())
    weight, submerged = float(s["supported_weight"]), float(s["supported_submerged_weight"])
    # 1,872 grains of d = 1 mm, 2650 kg/m^3 under 9.81 m/s^2, less the water's 1000 kg/m^3
    assert abs(weight / (1872 * RHO_S * math.pi / 6 * 1e-9 * G) - 1) < 1e-12
    assert abs(submerged / (weight * BUOYANT) - 1) < 1e-12
    resultant = float(s["median_resultant"])
    mobile = t[t[:, 2] == 1]
    assert abs(np.median(mobile[:, 9]) - resultant) < 1e-12
    print(f"force on the fixed layer ({fx:.3e}, {fy:.5e}, {fz:.3e}) N, submerged weight of the mobile bed "
          f"{submerged:.5e} N; median resultant {resultant:.5f} m g (submerged: {BUOYANT:.5f} m g)")
    assert abs(resultant / BUOYANT - 1) < 0.02
    assert abs(float(s["median_resultant_over_submerged_weight"]) - 1) < 0.02
    assert abs(-fy / submerged - 1) < 1e-3
    assert math.hypot(fx, fz) < 1e-3 * submerged


def test_no_contact_between_fixed_grains_is_counted(poured, tmp_path):
    """Touching lattice neighbours of the fixed layer, whose distance rounds below d (as files written before the
    pour excluded them in LAMMPS hold them, with forces of 1e-17 N), are not contacts: counted apart, and in no
    count, force or density."""
    folder, h5 = poured
    shutil.copy(h5, tmp_path / "bed.h5")
    with h5py.File(tmp_path / "bed.h5", "a") as f:
        s = f["snapshots/000000"]
        tags, kinds, x = s["particles/tag"][:], s["particles/type"][:], s["particles/x"][:]
        length = f.attrs["box_hi"] - f.attrs["box_lo"]
        c = s["contacts"]
        old = {name: c[name][:] for name in ("ids", "normal_force", "tangential_force", "branch")}
        fixed = np.nonzero(kinds == 2)[0]
        r = x[fixed][:, None, :] - x[fixed][None, :, :]
        for axis in (0, 2):
            r[..., axis] -= length[axis] * np.round(r[..., axis] / length[axis])
        i, j = np.nonzero(np.triu(np.linalg.norm(r, axis=2) < 1.0001e-3, 1))
        assert len(i) > 100, "the fixed layer's lattice neighbours"
        branch = r[i, j]
        new = {"ids": np.stack([tags[fixed[i]], tags[fixed[j]]], axis=1).astype(np.int32),
               "normal_force": 1e-17 * branch / np.linalg.norm(branch, axis=1)[:, None],
               "tangential_force": np.zeros((len(i), 3)), "branch": branch}
        for name in old:
            del c[name]
            c[name] = np.concatenate([old[name], new[name]])
    injected, real = len(i), len(old["ids"])
    print(f"{injected} fixed-fixed pairs added to the {real} contacts of the poured bed")
    for folder_, file in [(folder, h5), (tmp_path, tmp_path / "bed.h5")]:
        run(["sedi-post", "pdf", str(file), "--period", "1", "--phases", "0.24", "--fixed-types", "2", "--out",
             "post-ff"], folder_)
    a, b = (dict(line.split(" ", 1) for line in (f / "post-ff" / "pdf_summary_phase_0.24.txt").read_text().splitlines())
            for f in (folder, tmp_path))
    assert int(b["contacts"]) == real + injected and int(b["contacts_fixed_fixed"]) == injected
    assert int(a["contacts_fixed_fixed"]) == 0 and int(b["contacts_counted"]) == real
    assert int(b["contacts_compressive"]) + int(b["contacts_tensile"]) + int(b["contacts_zero"]) == real
    for key in ["mobile_grains", "contacts_compressive", "voronoi_peak", "cn_peak", "contact_force_peak_log",
                "contact_force_median", "resultant_median"]:
        assert a[key] == b[key], key
    for name in ["pdf_cn", "pdf_contact_force_log", "pdf_resultant", "pdf_normal_sum"]:
        assert np.array_equal(np.loadtxt(folder / "post-ff" / f"{name}_phase_0.24.dat"),
                              np.loadtxt(tmp_path / "post-ff" / f"{name}_phase_0.24.dat")), name
    s, t = micro(tmp_path, tmp_path / "bed.h5", "--fixed-types", "2")
    assert int(s["contacts_fixed_fixed"]) == injected and t[:, 8].sum() == 2 * real
    code, out = run(["sedi-post", "network", "bed.h5", "--fixed-types", "2", "--out", "mobile.vtp"], tmp_path)
    assert f"({injected} between fixed grains left out)" in out
    assert f'NumberOfLines="{real}"' in (tmp_path / "mobile.vtp").read_text()


def test_kernel_profiles_conserve_the_grain_count(poured):
    folder, h5 = poured
    run(["sedi-post", "kernel", str(h5), "--fixed-types", "2", "--out", "post"], folder)
    k = np.loadtxt(folder / "post" / "kernel_0.dat")
    y, n = k[:, 0], k[:, 2]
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
    assert 0.5 < k[8, 3] < 0.66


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
    t/T = 0; denser Voronoi cells have more contacts (the correlation the paper draws); the per-contact forces'
    densities on linear and log10 bins, with their summary; sedi-plot draws them."""
    folder, h5 = poured
    with h5py.File(h5) as f:
        t = f["snapshots/000000"].attrs["time"]
    run(["sedi-post", "pdf", str(h5), "--period", str(4 * t), "--phases", "0.25", "--fixed-types", "2", "--out",
         "post"], folder)
    cn = np.loadtxt(folder / "post" / "pdf_cn_phase_0.25.dat")
    vor = np.loadtxt(folder / "post" / "pdf_voronoi_phase_0.25.dat")
    for col in (1, 2):
        assert abs(cn[:, col].sum() - 1) < 1e-12 and abs(vor[:, col].sum() * 0.005 - 1) < 1e-12
    assert cn[np.argmax(cn[:, 1]), 0] == 5
    summary = dict(line.split(" ", 1) for line in (folder / "post" / "pdf_summary_phase_0.25.txt").read_text()
                   .splitlines())
    assert float(summary["cn_peak"]) == 5 and abs(float(summary["voronoi_peak"]) - vor[np.argmax(vor[:, 1]), 0]) < 1e-12
    linear = np.loadtxt(folder / "post" / "pdf_contact_force_phase_0.25.dat")
    log = np.loadtxt(folder / "post" / "pdf_contact_force_log_phase_0.25.dat")
    assert abs(linear[:, 1].sum() * 0.5 - 1) < 1e-12 and abs(log[:, 2].sum() * 0.05 - 1) < 1e-12
    assert abs(float(summary["contact_force_peak_log"]) - log[np.argmax(log[:, 2]), 1]) < 1e-9
    print(f"per-contact F_n / m g: median {float(summary['contact_force_median']):.3f}, log-binned peak "
          f"{float(summary['contact_force_peak_log']):.3f}")
    corr = np.loadtxt(folder / "post" / "cn_vs_voronoi_phase_0.25.dat")
    loose, dense = corr[(corr[:, 0] > 0.5) & (corr[:, 0] < 0.56)], corr[(corr[:, 0] > 0.6) & (corr[:, 0] < 0.66)]
    mean = lambda rows: (rows[:, 1] * rows[:, 2]).sum() / rows[:, 2].sum()
    print(f"mean coordination number at Voronoi 0.50-0.56: {mean(loose):.2f}, at 0.60-0.66: {mean(dense):.2f}")
    assert mean(dense) > mean(loose) + 0.5
    code, out = run([str(TOP / "tools" / "sedi-plot.py"), "post", "--d", "0.001"], folder)
    for name in ["pdf", "contact_force", "cn_vs_voronoi"]:
        for ext in ("png", "pdf"):
            assert (folder / "post" / f"{name}.{ext}").stat().st_size > 10000


def synthetic_run(path, period=2.0, samples=40, periods=2.25, u0=0.3, u1=1.2, bed=7, cells_y=20, dy=1e-3,
                  times=None, offset=lambda t: 0.0, eps=None, grain_factor=1.0, lx=None, lz=None, shape=None):
    """A snapshot file of a 'run' whose flux is known: eps_s = 0.5 in the lowest `bed` layers and 0 above (or the
    layer profile `eps`), the streamwise fluid velocity u(t) = u0 + u1 sin(2 pi t / T) + offset(t) everywhere and
    the solid velocity grain_factor u(t), on a mesh of 2 x cells_y x 2 cells over a box lx x cells_y dy x lz
    (default 2 dy wide); one grain (d = dy) per layer of the bed, each moving at the solid velocity. So
    q_sf(t) = 0.5 u(t) bed dy and the net rate 0.5 u0 bed dy. Snapshots at `times`, default every T / samples
    from 0 over `periods` periods. With `shape` (a factor per layer), the fluid velocity is u(t) shape(y)."""
    nx = nz = 2
    lx, lz = lx or nx * dy, lz or nz * dy
    ys = (np.arange(cells_y) + 0.5) * dy
    centre = np.array([[(i + 0.5) * lx / nx, y, (k + 0.5) * lz / nz] for y in ys for i in range(nx) for k in range(nz)])
    n = len(centre)
    eps = np.where(np.arange(cells_y) < bed, 0.5, 0.0) if eps is None else np.asarray(eps)
    grains = max(bed, 1)
    if times is None:
        times = np.arange(int(samples * periods) + 1) * period / samples
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "sediFoamRs snapshots 1"
        f.attrs["box_lo"] = [0.0, 0.0, 0.0]
        f.attrs["box_hi"] = [lx, cells_y * dy, lz]
        f.attrs["periodic"] = np.array([1, 0, 1], dtype=np.int32)
        f.attrs["gravity"] = [0.0, -9.81, 0.0]
        f["mesh/centre"] = centre
        f["mesh/volume"] = np.full(n, dy * lx * lz / (nx * nz))
        f["mesh/height"] = np.full(n, dy)
        for i, t in enumerate(times):
            u_t = u0 + u1 * math.sin(2 * math.pi * t / period) + offset(t)
            g = f.create_group(f"snapshots/{i:06d}")
            g.attrs["time"] = t
            g.attrs["step"] = np.uint64(i)
            p = g.create_group("particles")
            p["tag"] = np.arange(1, grains + 1, dtype=np.int32)
            p["type"] = np.ones(grains, np.int32)
            p["d"] = np.full(grains, dy)
            p["density"] = np.full(grains, 2650.0)
            p["x"] = [[dy, (k + 0.5) * dy, dy] for k in range(grains)]
            p["v"] = [[grain_factor * u_t, 0.0, 0.0]] * grains
            p["fluid_force"] = np.zeros((grains, 3))
            p["contacts"] = np.zeros(grains, np.int32)
            fl = g.create_group("fluid")
            fl["eps_s"] = eps[np.searchsorted(ys, centre[:, 1])]
            u = np.zeros((n, 3))
            u[:, 0] = u_t
            fl["Us"] = grain_factor * u
            if shape is not None:
                u[:, 0] *= np.asarray(shape)[np.searchsorted(ys, centre[:, 1])]
            fl["U"] = u
            fl["p"] = np.zeros(n)
    return np.asarray(times)


def transport(folder, *args):
    """sedi-post transport: the table (a dict of columns), the summary (a dict of lines) and the periods' table."""
    code, out = run(["sedi-post", "transport", *map(str, args), "--out", "post"], folder)
    path = folder / "post" / "transport.dat"
    names = path.read_text().splitlines()[3].lstrip("# ").split()
    table = dict(zip(names, np.loadtxt(path, ndmin=2).T))
    summary = dict(line.split(" ", 1) for line in out.strip().splitlines())
    periods = folder / "post" / "transport_periods.dat"
    return table, summary, (np.loadtxt(periods, ndmin=2) if "--period" in args else None)


def test_transport_rate_and_net_rate_of_a_known_flux(tmp_path):
    times = synthetic_run(tmp_path / "run.h5")
    t, s, periods = transport(tmp_path, "run.h5", "--period", "2.0", "--spinup", "0")
    expected = 0.5 * (0.3 + 1.2 * np.sin(2 * np.pi * times / 2.0)) * 7e-3
    assert np.allclose(t["t"], times) and np.abs(t["q_sf"] - expected).max() < 1e-15
    net, err = map(float, s["net_q_sf"].split())
    print(f"net transport rate {net:.12e} m^2/s (exact {0.5 * 0.3 * 7e-3:.12e}) over 2 periods, stderr {err:.1e}")
    assert abs(net - 0.5 * 0.3 * 7e-3) < 1e-14 and err < 1e-15
    assert s["periods_measured"] == "2" and s["whole_periods"] == "2" and s["spinup_periods"] == "0 given"
    assert periods.shape == (2, 9) and np.all(periods[:, 3] == 40)
    # the bed top: eps_s 0.5 up to 7 layers, half of it at 7 mm
    assert abs(float(s["y0"]) - 7e-3) < 1e-15 and np.allclose(t["y_s_rel"], 0.34e-3)
    run([str(TOP / "tools" / "sedi-plot.py"), "post"], tmp_path)
    assert (tmp_path / "post" / "transport.png").stat().st_size > 10000


def test_eq9_integrates_to_the_first_fall_below_the_threshold(tmp_path):
    """eps_s 0.5 in 5 layers of 1 mm, then 0.1, 0.05 and a cloud of 0.2 above: Eq. 9 stops 0.4 mm above the
    centre of the 0.1 layer, so q_sf = u (5 x 0.5 + 0.9 x 0.1) mm; the total load takes the cloud too,
    u (2.5 + 0.1 + 0.05 + 0.2) mm; the grains, at 0.4 u, give 0.4 q_sf."""
    eps = [0.5] * 5 + [0.1, 0.05, 0.2] + [0.0] * 12
    times = synthetic_run(tmp_path / "run.h5", eps=eps, periods=0.5, grain_factor=0.4)
    t, s, _ = transport(tmp_path, "run.h5")
    u = 0.3 + 1.2 * np.sin(np.pi * times)
    assert np.allclose(t["y_s"], 5.9e-3, rtol=0, atol=1e-15)
    assert np.abs(t["q_sf"] - u * 2.59e-3).max() < 1e-15
    assert np.abs(t["total_load"] - u * 2.85e-3).max() < 1e-15
    assert np.abs(t["q_sf_grain_velocity"] - 0.4 * t["q_sf"]).max() < 1e-15


def test_a_still_bed_moves_nothing(tmp_path):
    """Grains at rest under a moving fluid: their own flux and the solid velocity's flux are exactly zero, while
    Eq. 9 counts q_sf = 0.5 u(t) 7 mm (the still-bed floor); grains moving at u(t) give 7 grains' volume times u
    over the bed's area."""
    times = synthetic_run(tmp_path / "still.h5", grain_factor=0.0, periods=0.5)
    t, _, _ = transport(tmp_path, "still.h5")
    assert np.all(t["grain_flux"] == 0) and np.all(t["q_sf_grain_velocity"] == 0)
    assert np.allclose(t["q_sf"], 0.5 * 7e-3 * (0.3 + 1.2 * np.sin(np.pi * times)), rtol=1e-12, atol=0)
    times = synthetic_run(tmp_path / "moving.h5", periods=0.5)
    t, _, _ = transport(tmp_path, "moving.h5")
    u = 0.3 + 1.2 * np.sin(np.pi * times)
    assert np.allclose(t["grain_flux"], 7 * math.pi / 6 * 1e-9 * u / 4e-6, rtol=1e-12)


def test_restarted_runs_are_read_once_in_time_order_with_their_period_means(tmp_path):
    """Three snapshot files as a run restarted twice writes them: postProcessing/snapshots/0 to t = 1.5 T,
    /2 from the write time T (its first snapshot repeats T; what /0 wrote after T was undone), /6 from 3 T to 4 T.
    The fluid velocity's mean is a_k in period k: the series holds each time once, the period means are a_k, the
    automatic spin-up ends after period 0 (2 -> 2.1 is within 10%), and the net rate is the mean of a_1..a_3 with
    its standard error."""
    T, a = 2.0, [4.0, 2.0, 2.1, 2.05]
    level = level_offset(a, T)
    root = tmp_path / "run" / "postProcessing" / "snapshots"
    for start in ("0", "2", "6"):
        (root / start).mkdir(parents=True)
    step = T / 40
    synthetic_run(root / "0" / "snapshots.h5", times=np.arange(1, 61) * step,
                  offset=lambda t: level(t) if t <= T + 1e-9 else 100.0)
    synthetic_run(root / "2" / "snapshots.h5", times=np.arange(40, 121) * step, offset=level)
    synthetic_run(root / "6" / "snapshots.h5", times=np.arange(120, 161) * step, offset=level)
    code, out = run(["sedi-post", "info", "run"], tmp_path)
    # counted of held: /0 up to before T (its T is the restart's first), /2 from T to before 3 T, /6 all
    assert "0 39 60" in out and "1 80 81" in out and "2 41 41" in out, out
    t, s, periods = transport(tmp_path, "run", "--period", T)
    assert np.allclose(t["t"], np.arange(1, 161) * step, rtol=0, atol=1e-12)
    flux = 0.5 * 7e-3
    assert np.abs(periods[:, 5] / flux - a).max() < 1e-12, periods[:, 5] / flux
    assert s["spinup_periods"].startswith("1 automatic") and s["periods_measured"] == "3"
    net, err = map(float, s["net_q_sf"].split())
    assert abs(net / flux - np.mean(a[1:])) < 1e-12
    assert abs(err / flux - np.std(a[1:], ddof=1) / math.sqrt(3)) < 1e-12
    # a quoted pattern reads the same series; --spinup 2 measures the last two periods
    t2, s2, _ = transport(tmp_path, "run/postProcessing/snapshots/*/snapshots.h5", "--period", T, "--spinup", 2)
    assert np.array_equal(t2["q_sf"], t["q_sf"]) and s2["periods_measured"] == "2"
    assert abs(float(s2["net_q_sf"].split()[0]) / flux - np.mean(a[2:])) < 1e-12


def test_a_run_continued_from_its_earlier_tables_is_the_whole_run(tmp_path):
    """A run in two chunks whose first chunk's snapshot file is gone (a run continued on another machine from its
    record): the second file starts a write after the restart's write time 1.25 T, as the solver writes it, after
    snapshots of the first chunk that the continuation redid (their flux is off by 100, as a chunk that ran past
    its last complete write leaves them), and --prior gives the first chunk's tables. layers.dat, transport.dat, the period means, the spin-up, the net rate
    and the phase profiles are the whole run's, to the last bit; a prior that ends more than a write interval
    before the snapshots, or whose heights are above another bed top, or whose layers are another mesh's, is
    named."""
    T, a = 2.0, [4.0, 2.0, 2.1, 2.05]
    level = level_offset(a, T)
    step = T / 40
    synthetic_run(tmp_path / "whole.h5", times=np.arange(1, 161) * step, offset=level)
    synthetic_run(tmp_path / "first.h5", times=np.arange(1, 71) * step,
                  offset=lambda t: level(t) if t < 1.25 * T + 1e-9 else 100.0)
    synthetic_run(tmp_path / "second.h5", times=np.arange(51, 161) * step, offset=level)
    for name, files, prior in [("whole", ["whole.h5"], []), ("first", ["first.h5"], []),
                               ("second", ["second.h5"], ["--prior", "first"])]:
        run(["sedi-post", "layers", *files, *prior, "--out", name], tmp_path)
        run(["sedi-post", "transport", *files, "--period", str(T), *prior, "--out", name], tmp_path)
        run(["sedi-post", "profiles", *files, "--period", str(T), "--phases", "0,0.25", "--spinup", "1", *prior,
             "--out", name], tmp_path)
    rows = lambda name, table: np.loadtxt(tmp_path / name / table, ndmin=2)
    for table in ["layers.dat", "transport.dat", "transport_periods.dat", "profiles_phase_0.00.dat",
                  "profiles_phase_0.25.dat"]:
        assert np.array_equal(rows("second", table), rows("whole", table)), table
    assert np.abs(rows("second", "transport_periods.dat")[:, 5] / (0.5 * 7e-3) - a).max() < 1e-12
    summary = lambda name: dict(line.split(" ", 1) for line in (tmp_path / name / "transport_summary.txt")
                                .read_text().splitlines())
    whole, second = summary("whole"), summary("second")
    assert second["spinup_periods"] == whole["spinup_periods"] and second["net_q_sf"] == whole["net_q_sf"]
    assert second["prior"].startswith("50 earlier times from first/transport.dat"), second["prior"]
    # the first chunk's tables end at 1.75 T; snapshots from 2.5 T on leave a gap of 30 write intervals
    synthetic_run(tmp_path / "late.h5", times=np.arange(100, 161) * step, offset=level)
    for command in ["layers", "transport"]:
        code, out = run(["sedi-post", command, "late.h5", "--prior", "first", "--out", "late"], tmp_path, check=False)
        assert code != 0 and "first/" in out and "it ends at t = 3.5 s" in out and "are missing" in out, out
    # tables of another bed top (y0 1 mm lower)
    (tmp_path / "shifted").mkdir()
    for table, column in [("layers.dat", 2), ("transport.dat", 3)]:
        lines = (tmp_path / "first" / table).read_text().splitlines()
        rows = np.loadtxt(tmp_path / "first" / table, ndmin=2)
        rows[:, column] += 1e-3
        np.savetxt(tmp_path / "shifted" / table, rows, header="\n".join(l[2:] for l in lines if l.startswith("#")),
                   comments="# ")
    for command in ["layers", "transport"]:
        code, out = run(["sedi-post", command, "second.h5", "--prior", "shifted", "--out", "bad"], tmp_path,
                        check=False)
        assert code != 0 and f"shifted/{command}.dat" in out and "above the bed top y0 = 6e-3 m" in out, out
    # another mesh's layers
    synthetic_run(tmp_path / "coarse.h5", times=np.arange(1, 61) * step, cells_y=10, dy=2e-3)
    run(["sedi-post", "layers", "coarse.h5", "--out", "coarse"], tmp_path)
    code, out = run(["sedi-post", "layers", "second.h5", "--prior", "coarse", "--out", "bad"], tmp_path, check=False)
    assert code != 0 and "coarse/layers.dat" in out and "are not the 20 layers of this run's mesh" in out, out


def test_the_automatic_spin_up_waits_for_the_crest_bed_shear_stress(tmp_path):
    """sedi-post transport --bed-shear (a table of each period's crest tau_b, as tools/bed-shear.py writes it): the
    automatic spin-up asks the crests of two consecutive periods to agree within 10% as well as their mean q_sf
    (issue 13's rule). The mean q_sf settles after period 0 (a_k = 4, 2, 2.1, 2.05); crests that settle with it
    keep the spin-up at 1, crests that change by 40% from period 1 to 2 put it at 2, and a period without a crest
    does not settle. transport_periods.dat shows the crests beside the means."""
    T, a = 2.0, [4.0, 2.0, 2.1, 2.05]
    synthetic_run(tmp_path / "run.h5", periods=4, offset=lambda t: a[min(int(math.ceil(t / T - 1e-9)) - 1, 3)] - 0.3)
    for crests, spin in [({0: 9.0, 1: 5.0, 2: 5.2, 3: 5.1}, "1 automatic"), ({0: 9.0, 1: 5.0, 2: 7.0, 3: 7.2},
                         "2 automatic"), ({0: 9.0, 1: 5.0, 3: 5.1}, "none automatic")]:
        np.savetxt(tmp_path / "crests.dat", [[k, c, 0.2] for k, c in crests.items()], comments="# ",
                   header="tools/bed-shear.py: each whole period's crest\nperiod crest_bed_shear crest_phase")
        _, s, periods = transport(tmp_path, "run.h5", "--period", T, "--bed-shear", "crests.dat")
        assert s["spinup_periods"].startswith(spin) and "mean q_sf and crest bed shear stress" in s["spinup_periods"]
        names = (tmp_path / "post" / "transport_periods.dat").read_text().splitlines()[1].lstrip("# ").split()
        column = periods[:, names.index("crest_bed_shear")]
        assert [crests.get(k, "missing") for k in range(4)] == [c if np.isfinite(c) else "missing" for c in column]
    _, s, _ = transport(tmp_path, "run.h5", "--period", T)
    assert s["spinup_periods"].startswith("1 automatic") and "crest" not in s["spinup_periods"]
    (tmp_path / "crests.dat").write_text("# period crest\n0 9\n")
    code, out = run(["sedi-post", "transport", "run.h5", "--period", str(T), "--bed-shear", "crests.dat"], tmp_path,
                    check=False)
    assert code != 0 and "crests.dat: no column 'crest_bed_shear' (its columns: period crest)" in out, out


VALIDATE_LEVELS = [4.0, 2.0, 2.1, 2.05]


def level_offset(a, T):
    """The offset of synthetic_run's fluid velocity that makes its mean a_k in period k (u0 = 0.3), a_0 before."""
    return lambda t: a[min(max(int(math.ceil(t / T - 1e-9)) - 1, 0), len(a) - 1)] - 0.3


def synthetic_case(case, h5, starts, T=5.0, samples=20, a=VALIDATE_LEVELS):
    """A run folder of the reduced Case 1 as its starts leave it: the poured bed `h5` as bed.h5 and the case's
    wave, and for each start (its folder name, the first and last write k, at t = k T / samples) a snapshot file of
    a synthetic flux, q_sf = 8e-3 m x u(t) with period means a_k, and its timing table: a second of fluid and half
    a second of DEM per write interval, from the start's first write on. Returns the box's lx and lz."""
    (case / "constant").mkdir(parents=True, exist_ok=True)
    shutil.copy(h5, case / "bed.h5")
    shutil.copy(TOP / "cases" / "sheetflow-case1-reduced" / "constant" / "driveProperties", case / "constant")
    with h5py.File(h5) as f:
        lx, _, lz = f.attrs["box_hi"] - f.attrs["box_lo"]
    level = level_offset(a, T)
    step = T / samples
    for start, first, last in starts:
        (case / "postProcessing" / "snapshots" / start).mkdir(parents=True)
        # the fluid velocity grows from the bed's top to the lid (no overshoot): a layer that fills the column
        synthetic_run(case / "postProcessing" / "snapshots" / start / "snapshots.h5", period=T, bed=16, cells_y=40,
                      times=np.arange(first, last + 1) * step, offset=level, lx=lx, lz=lz,
                      shape=1 + 0.5 * np.clip(np.arange(40) - 15, 0, None) / 40)
        timing = case / "postProcessing" / "timing" / start / "timing.dat"
        timing.parent.mkdir(parents=True)
        k0 = round(float(start) / step)
        rows = [[k * step, k, (k - k0) * 1.0, (k - k0) * 0.5] + [0.0] * 5 for k in range(k0 + 1, last + 1)]
        np.savetxt(timing, rows, header="sedibridge timing\ntime steps cfd dem routing location averaging closures "
                   "fix_exchange", comments="# ")
    return lx, lz


def test_validate_reports_a_restarted_run_from_its_snapshot_files(poured, tmp_path):
    """scripts/validate -post-only on a run folder as a restarted run leaves it (two starts), with the poured bed:
    report.md and summary.json with every figure issue 13 names; the net rate, its standard error and the peak
    are the synthetic flux's, q_sf = 8e-3 m x u(t) with period means a_k; the cost is the timing files'."""
    folder, h5 = poured
    case = tmp_path / "run"
    T, a, samples = 5.0, VALIDATE_LEVELS, 20
    lx, lz = synthetic_case(case, h5, [("0", 1, 45), ("11.25", 45, 80)])
    step = T / samples
    # the same bed held still (scripts/validate -held-still) over two periods: q_sf = 8e-3 m x (u0 + u1 sin wt),
    # the grains at rest
    still = tmp_path / "still"
    (still / "postProcessing" / "snapshots" / "0").mkdir(parents=True)
    shutil.copytree(case / "constant", still / "constant")
    shutil.copy(h5, still / "bed.h5")
    synthetic_run(still / "postProcessing" / "snapshots" / "0" / "snapshots.h5", period=T, bed=16, cells_y=40,
                  times=np.arange(1, 2 * samples + 1) * step, grain_factor=0.0, lx=lx, lz=lz)
    report = tmp_path / "report"
    run([str(TOP / "scripts" / "validate"), "sheetflow-case1-reduced", "-held-still", "-post-only", "-dir",
         str(still), "-report", str(report), "-spinup", "1"], tmp_path)
    held = json.loads((report / "held-still.json").read_text())
    assert held["periods_measured"] == 1 and held["grain_flux_max_abs_mm2_s"] == 0
    floor = dict(zip(held["floor_phase"], held["floor_mm2_s"]))
    assert abs(floor[0.25] / (8e3 * 1.5) - 1) < 1e-9 and abs(floor[0.75] / (8e3 * -0.9) - 1) < 1e-9
    # the spin-up given: the synthetic velocity's steps at the periods' ends make the crest tau_b jump (the rule
    # that waits for it: test_the_automatic_spin_up_waits_for_the_crest_bed_shear_stress)
    run([str(TOP / "scripts" / "validate"), "sheetflow-case1-reduced", "-post-only", "-dir", str(case), "-report",
         str(report), "-spinup", "1"], tmp_path)
    summary = json.loads((report / "summary.json").read_text())
    keys = ["net_transport_mm2_s", "net_transport_stderr_mm2_s", "periods_measured", "spinup_periods",
            "qsf_peak_phase", "qsf_peak_mm2_s", "grain_flux_at_peak_mm2_s", "grain_flux_peak_phase",
            "still_bed_floor_mm2_s", "crest_bed_shear_pa", "bed_shear_phase_lead_deg", "bl_height_mm", "voronoi_peak",
            "cn_peak", "contact_force_peak_log", "wall_s_per_period", "wall_split"]
    assert all(k in summary for k in keys), [k for k in keys if k not in summary]
    print({k: summary[k] for k in keys})
    assert summary["spinup_periods"] == 1 and summary["periods_measured"] == 3
    # each whole period's crest tau_b (tools/bed-shear.py) in transport_periods.dat and the report's table
    crests = np.loadtxt(case / "post" / "bed_shear_periods.dat", ndmin=2)
    names = (case / "post" / "transport_periods.dat").read_text().splitlines()[1].lstrip("# ").split()
    per = np.loadtxt(case / "post" / "transport_periods.dat", ndmin=2)
    assert crests[:, 0].tolist() == per[:, 0].tolist() == [0, 1, 2, 3]
    assert np.array_equal(per[:, names.index("crest_bed_shear")], crests[:, 1])
    row = next(line for line in (report / "report.md").read_text().splitlines()
               if line.startswith("| 1 | ") and line.endswith(" | yes |"))  # the period means' row, not the cost's
    assert row.startswith(f"| 1 | {8e3 * a[1]:.1f} |") and row.endswith(f"| {crests[1, 1]:.2f} | yes |"), row
    assert abs(summary["net_transport_mm2_s"] / (8e3 * np.mean(a[1:])) - 1) < 1e-9
    assert abs(summary["net_transport_stderr_mm2_s"] / (8e3 * np.std(a[1:], ddof=1) / math.sqrt(3)) - 1) < 1e-9
    # the phase average over periods 1-3: 8e-3 m (mean a + u1 sin), peak at t/T = 0.25, where the bed held still
    # gives 8e-3 m (u0 + u1)
    assert summary["qsf_peak_phase"] == 0.25 and summary["grain_flux_peak_phase"] == 0.25
    assert abs(summary["qsf_peak_mm2_s"] / (8e3 * (np.mean(a[1:]) + 1.2)) - 1) < 1e-9
    assert abs(summary["still_bed_floor_mm2_s"] / (8e3 * 1.5) - 1) < 1e-9
    assert 0.55 < summary["voronoi_peak"] < 0.68 and 4 <= summary["cn_peak"] <= 6
    assert summary["contact_force_peak_log"] > 0
    assert summary["crest_bed_shear_pa"] is not None and summary["bed_shear_phase_lead_deg"] is not None
    # the synthetic velocity grows to the lid, no overshoot: the lowest layer within 0.1% of the largest velocity
    # is the lid's (39.5 mm; the one below it is 0.96% slower), above y0
    y0 = float(re.search(r"initial bed top y0 = ([0-9.]+) mm", (report / "report.md").read_text()).group(1))
    assert summary["bl_height_no_overshoot"] is True and abs(summary["bl_height_mm"] - (39.5 - y0)) < 1e-3
    # the independent estimates (tools/transport_law.py): u|u|^2 = u^3 from the peak is 3 u1^2 u2 / 4 over (u1 + u2)^3
    # of it for this wave (0.0884), Ribberink's law at the reported Shields number gives the peak, and the law under
    # Swart's stress (k_s = 2.5 d) is the one written out here
    assert abs(summary["cubic_net_from_qsf_peak_mm2_s"] / summary["qsf_peak_mm2_s"]
               - 0.75 * 1.06**2 * 0.22 / 1.28**3) < 1e-6
    d = 1e-3 * float(re.search(r"d = ([0-9.]+) mm\)", (report / "report.md").read_text()).group(1))
    theta, scale = summary["law_shields_of_qsf_peak"], 11 * math.sqrt(1.65 * 9.81 * d**3)
    assert abs(scale * (theta - 0.05) ** 1.65 * 1e6 / summary["qsf_peak_mm2_s"] - 1) < 1e-9
    w = 2 * math.pi / T
    u = 1.06 * np.sin(w * np.arange(1000) / 1000 * T) - 0.22 * np.cos(2 * w * np.arange(1000) / 1000 * T)
    fw = math.exp(5.213 * (2.5 * d / (1.06 / w)) ** 0.194 - 5.977)
    shields = 0.5 * 1000 * fw * u * np.abs(u) / (1650 * 9.81 * d)
    q = scale * np.maximum(np.abs(shields) - 0.05, 0) ** 1.65 * np.sign(shields)
    assert abs(summary["law_wave_friction_net_mm2_s"] / (q.mean() * 1e6) - 1) < 1e-9
    assert summary["law_from_bed_shear_net_mm2_s"] is not None  # the measured periods cover every phase
    # the offshore crests: Swart's stress at the free stream's trough, and the least of the phase averages of
    # tools/bed-shear.py's tau_b over the measured periods 1-3 (t = 5-20 s)
    assert abs(summary["wave_friction_trough_pa"] / (0.5 * 1000 * fw * (u * np.abs(u)).min()) - 1) < 1e-9
    shear = np.loadtxt(case / "post" / "bed_shear.dat", ndmin=2)
    kept = shear[(shear[:, 0] > T + 1e-6) & (shear[:, 0] <= 4 * T + 1e-6)]
    phase = np.round(kept[:, 0] % T / step).astype(int) % samples
    trough = min(kept[phase == k, 1].mean() for k in np.unique(phase))
    assert trough < 0 and abs(summary["trough_bed_shear_pa"] / trough - 1) < 1e-9
    crest = summary["crest_bed_shear_pa"]
    assert (f"| this run | {crest:.2f} | {trough:.2f} | {crest / -trough:.2f} |"
            in (report / "report.md").read_text())
    assert abs(summary["wall_s_per_period"] - 1.5 * samples) < 1e-9 and abs(summary["wall_split"]["cfd"] - 2 / 3) < 1e-9
    text = (report / "report.md").read_text()
    assert "| net transport rate | 53 mm^2/s | 56 mm^2/s | 16400.0 mm^2/s" in text
    for name in ["transport.png", "pdf.png", "contact_force.png", "profiles.png", "kernel_0.png"]:
        assert (report / name).stat().st_size > 10000, name


def test_a_run_recorded_in_chunks_is_reported_as_the_whole_run(poured, tmp_path):
    """scripts/record and validate -record: the synthetic run of the test above in two chunks, as on two machines.
    The first chunk's folder wrote to t = 12.5 s, but its last complete write is at 11.25 s (the restart of 12.5 s
    lacks the bridge's file); it is post-processed and recorded. A new folder restored from the record holds its
    set-up and the write at 11.25 s byte for byte and the chunk's tables in prior/; given the continuation's
    snapshot file from the next write on (11.5 s) and a write at 20 s, validate -post-only -record reports the
    whole run's net rate, standard error, spin-up, crests and phase-averaged peak, and the record lists both
    chunks. The first folder, older than the record now, and another case are refused, and a record that lost a
    chunk is not restored."""
    folder, h5 = poured
    validate = lambda *args: run([str(TOP / "scripts" / "validate"), "sheetflow-case1-reduced", "-post-only",
                                  "-spinup", "1", *map(str, args)], tmp_path)
    synthetic_case(tmp_path / "whole", h5, [("0", 1, 45), ("11.25", 45, 80)])
    validate("-dir", tmp_path / "whole", "-report", tmp_path / "whole-report")
    first = tmp_path / "first"
    synthetic_case(first, h5, [("0", 1, 50)])
    state = {"bed.data": b"pour", "in.lammps": b"run 0", "system/controlDict": b"endTime 40;",
             "constant/polyMesh/points": b"mesh", "processor0/constant/polyMesh/points": b"part",
             "processor0/11.25/U": b"U at 11.25", "lammpsRestart/11.25": b"LAMMPS at 11.25",
             "lammpsRestart/11.25.sedibridge": b"bridge at 11.25", "processor0/12.5/U": b"U at 12.5",
             "lammpsRestart/12.5": b"LAMMPS at 12.5", "log.sediFoamRs": b"a long log"}
    for name, content in state.items():
        (first / name).parent.mkdir(parents=True, exist_ok=True)
        (first / name).write_bytes(content)
    record = tmp_path / "record"
    validate("-dir", first, "-report", tmp_path / "first-report", "-record", record)
    assert sorted(p.name for p in (record / "chunks").iterdir()) == ["0.25_11.25"]
    second = tmp_path / "second"
    run([str(TOP / "scripts" / "record"), "restore", str(record), str(second)], tmp_path)
    kept = {n for n in state if n not in ("processor0/12.5/U", "lammpsRestart/12.5", "log.sediFoamRs")}
    assert all((second / n).read_bytes() == state[n] for n in kept) and not (second / "processor0" / "12.5").exists()
    assert (second / "bed.h5").read_bytes() == h5.read_bytes()
    assert (second / "postProcessing" / "timing" / "0" / "timing.dat").exists()
    assert np.loadtxt(second / "prior" / "transport.dat", ndmin=2)[-1, 0] == 11.25
    synthetic_case(second, h5, [("11.25", 46, 80)])
    for name in ["processor0/20/U", "lammpsRestart/20", "lammpsRestart/20.sedibridge"]:
        (second / name).parent.mkdir(parents=True, exist_ok=True)
        (second / name).write_bytes(b"the write at 20 s")
    validate("-dir", second, "-report", tmp_path / "second-report", "-record", record)
    whole, chunked = (json.loads((tmp_path / r / "summary.json").read_text()) for r in ("whole-report", "second-report"))
    for key in ["net_transport_mm2_s", "net_transport_stderr_mm2_s", "periods_measured", "spinup_periods",
                "qsf_peak_mm2_s", "qsf_peak_phase", "crest_bed_shear_pa", "bed_shear_phase_lead_deg", "bl_height_mm"]:
        assert chunked[key] == whole[key], (key, chunked[key], whole[key])
    assert abs(chunked["net_transport_mm2_s"] / (8e3 * np.mean(VALIDATE_LEVELS[1:])) - 1) < 1e-9
    assert sorted(p.name for p in (record / "chunks").iterdir()) == ["0.25_11.25", "11.5_20"]
    assert "| 0.25 | 11.25 | 45 |" in (record / "README.md").read_text()
    save = [str(TOP / "scripts" / "record"), "save"]
    code, out = run([*save, str(first), str(record), "sheetflow-case1-reduced", "0"], tmp_path, check=False)
    assert code != 0 and "an older folder of the run" in out, out
    code, out = run([*save, str(second), str(record), "sheetflow-case2-reduced", "0"], tmp_path, check=False)
    assert code != 0 and "the record of another run: its case is sheetflow-case1-reduced" in out, out
    code, out = run([str(TOP / "scripts" / "validate"), "sheetflow-case1-reduced", "-continue", "-dir", str(first),
                     "-record", str(record)], tmp_path, check=False)
    assert code != 0 and "is older than" in out and "restore it from the record" in out, out
    # a record that lost a chunk is not restored
    for lost, message in [("0.25_11.25", "the first chunk is missing"), ("11.5_20", "its write is at t = 20 s")]:
        damaged = tmp_path / f"damaged-{lost}"
        shutil.copytree(record, damaged)
        shutil.rmtree(damaged / "chunks" / lost)
        code, out = run([str(TOP / "scripts" / "record"), "restore", str(damaged), str(tmp_path / "third")], tmp_path,
                        check=False)
        assert code != 0 and message in out, out


def test_phase_profiles_average_the_periods(tmp_path):
    synthetic_run(tmp_path / "run.h5")
    run(["sedi-post", "profiles", "run.h5", "--period", "2.0", "--phases", "0.25,0.5", "--out", "post"], tmp_path)
    p = np.loadtxt(tmp_path / "post" / "profiles_phase_0.25.dat")
    assert p.shape == (20, 7)
    assert np.allclose(p[:, 1], p[:, 0] - 7e-3)  # heights above the bed top
    assert np.allclose(p[:7, 3], 0.5) and np.all(p[7:, 3] == 0)
    assert np.allclose(p[:, 4], 0.3 + 1.2)  # U_f,x at t/T = 0.25 of both periods
    assert np.allclose(p[:7, 6], 0.5 * 1.5)
    # from the second period on: the same, of the later snapshots
    run(["sedi-post", "profiles", "run.h5", "--period", "2.0", "--phases", "0.25", "--spinup", "1", "--out", "late"],
        tmp_path)
    assert "mean of 2 snapshots at t = [2.5, 4.5] s" in (tmp_path / "late" / "profiles_phase_0.25.dat").read_text()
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


def test_a_period_must_be_positive_and_a_closed_pipe_ends_quietly(tmp_path):
    synthetic_run(tmp_path / "run.h5", periods=0.5)
    for period in ["0", "-2", "nan"]:
        for command in [["transport"], ["profiles", "--phases", "0.25"]]:
            code, out = run(["sedi-post", command[0], "run.h5", f"--period={period}", *command[1:]], tmp_path,
                            check=False)
            assert code == 2 and "the wave period must be a positive number of seconds" in out, out
    # a reader that has gone (the pipe's read end closed before sedi-post writes, as `| head -1` does to a long
    # listing): a quiet end with success, not a panic
    read_end, write_end = os.pipe()
    os.close(read_end)
    p = subprocess.run(["sedi-post", "info", "run.h5"], cwd=tmp_path, env=case_env(), stdout=write_end,
                       stderr=subprocess.PIPE, text=True)
    os.close(write_end)
    assert p.returncode == 0 and p.stderr == "", p.stderr


def test_help_names_every_command(tmp_path):
    code, out = run(["sedi-post", "--help"], tmp_path)
    for command in ["info", "micro", "kernel", "layers", "profiles", "transport", "pdf", "network"]:
        assert f"  {command}" in out
    code, out = run(["sedi-post", "kernel", "--help"], tmp_path)
    assert "--bandwidth" in out and "--cells" in out


@pytest.mark.parametrize("levels, shift, passed", [
    ([4.0, 2.0, 2.02, 2.01], 0.05, True),  # the periods agree: 5% of the reference decides
    ([4.0, 2.0, 2.02, 2.01], 0.2, False),
    ([4.0, 2.0, 2.4, 2.2], 0.3, True),     # the periods scatter: 2 standard errors decide
    ([4.0, 2.0, 2.4, 2.2], 0.7, False),
])
def test_step_check_compares_a_period_against_the_run_and_its_standard_errors(tmp_path, levels, shift, passed):
    """tools/step-check.py (scripts/check-steps -post-only): a reference run of 4 periods whose period means are
    flux x a_k (spin-up 1, measured a_1..a_3) and a check run continuing it from t = 10 s with the level of period 3
    raised by `shift`: the mean and the peak differ by flux x shift, allowed max(5% of the reference's, 2 standard
    errors of the difference, sqrt(2) x the standard deviation over the measured periods)."""
    T, a, samples, flux = 5.0, levels, 20, 0.5 * 7e-3
    step = T / samples
    level = level_offset(a, T)
    ref, check = tmp_path / "reference", tmp_path / "check"
    (ref / "postProcessing" / "snapshots" / "0").mkdir(parents=True)
    (check / "postProcessing" / "snapshots" / "10").mkdir(parents=True)
    synthetic_run(ref / "postProcessing" / "snapshots" / "0" / "snapshots.h5", period=T,
                  times=np.arange(1, 4 * samples + 1) * step, offset=level)
    synthetic_run(check / "postProcessing" / "snapshots" / "10" / "snapshots.h5", period=T,
                  times=np.arange(2 * samples + 1, 3 * samples + 1) * step, offset=lambda t: level(t) + shift)
    code, out = run(["/usr/bin/python3", str(TOP / "tools" / "step-check.py"), "--reference", str(ref), "--check",
                     str(check), "--at", "10", "--spinup", "1", "--out", str(tmp_path / "report")], tmp_path,
                    check=False)
    assert code == (0 if passed else 1), out
    result = json.loads((tmp_path / "report" / "step-check.json").read_text())
    # the peaks scatter as the means do (each period's curve is the same sine on its level)
    se = flux * math.sqrt(2) * np.std(a[1:], ddof=1)
    assert result["standard_error_periods"] == 3
    assert abs(result["standard_error_mean_mm2_s"] / (se * 1e6) - 1) < 1e-9
    assert abs(result["standard_error_peak_mm2_s"] / (se * 1e6) - 1) < 1e-9
    mean, peak = (r for r in result["rows"])
    peak_ref = flux * (a[2] + 1.2 * max(math.sin(2 * math.pi * k / samples) for k in range(samples)))
    assert abs(mean["reference_mm2_s"] / (flux * a[2] * 1e6) - 1) < 1e-9
    assert abs(peak["reference_mm2_s"] / (peak_ref * 1e6) - 1) < 1e-9
    for r, ref_value in ((mean, flux * a[2]), (peak, peak_ref)):
        assert abs(r["difference_mm2_s"] / (flux * shift * 1e6) - 1) < 1e-9
        assert abs(r["allowed_mm2_s"] / (max(0.05 * ref_value, 2 * se) * 1e6) - 1) < 1e-9
    assert result["passed"] is passed and (tmp_path / "report" / "step-check.md").read_text().count("| 10 |") == 2


def test_step_check_refuses_periods_sampled_at_other_times(tmp_path):
    """A check run whose snapshots fall half a write interval off the reference's is refused, not compared."""
    T, samples = 5.0, 20
    step = T / samples
    ref, check = tmp_path / "reference", tmp_path / "check"
    (ref / "postProcessing" / "snapshots" / "0").mkdir(parents=True)
    (check / "postProcessing" / "snapshots" / "10").mkdir(parents=True)
    synthetic_run(ref / "postProcessing" / "snapshots" / "0" / "snapshots.h5", period=T,
                  times=np.arange(1, 4 * samples + 1) * step)
    synthetic_run(check / "postProcessing" / "snapshots" / "10" / "snapshots.h5", period=T,
                  times=(np.arange(2 * samples + 1, 3 * samples + 1) - 0.5) * step)
    code, out = run(["/usr/bin/python3", str(TOP / "tools" / "step-check.py"), "--reference", str(ref), "--check",
                     str(check), "--at", "10", "--spinup", "1", "--out", str(tmp_path / "report")], tmp_path,
                    check=False)
    assert code != 0 and "not sampled at the same times" in out
