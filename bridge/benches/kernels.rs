//! Benchmarks of sedibridge's per-step kernels, each beside a baseline measured in the same run.
//! Run on one core: `taskset -c 0 cargo bench --bench kernels` (or `scripts/bench`).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use sedibridge::averaging::{deposit, DiffusionScheme, Smoother, Smoothing};
use sedibridge::closures::{grain_forces, CellFlow, Eddies, FluidAtCells, FluidProperties, Grains};
use sedibridge::config::CouplingConfig;
use sedibridge::mesh::{graded_box, structured_box, CellLocator, PolyMesh};
use sedibridge::parallel::SerialComm;
use sedibridge::testing::{exact_box_kernel, gaussian_fit, uniform, KernelFit};
use std::hint::black_box;

/// The per-grain loop of the coupled step (`closures::grain_forces`, what `step` calls) on sheet-flow-like grains:
/// d = 0.27 mm, 100,000 of them in 20,000 cells, eps_f in [0.4, 1], fluid velocity up to 1 m/s, slip up to
/// 0.1 m/s, velocity gradients up to 100 1/s; the case's closures (Syamlal-O'Brien drag, lift, buoyancy, the
/// pressure force) against a baseline of Stokes drag alone (the same loads and stores, next to no arithmetic),
/// and with the grains' turbulent dispersion on (k up to 0.05 m^2/s^2, eddies of 0.01-0.1 s, the CFD step
/// 2.5e-4 s: each grain's eddy found among the starts of a block or two).
fn closures(c: &mut Criterion) {
    let (n, n_cells) = (100_000, 20_000);
    let mut rnd = uniform(1);
    let mut vector = |s: f64| -> [f64; 3] { std::array::from_fn(|_| s * (2.0 * rnd() - 1.0)) };
    let u: Vec<[f64; 3]> = (0..n_cells).map(|_| vector(1.0)).collect();
    let grad_u: Vec<[[f64; 3]; 3]> = (0..n_cells).map(|_| [vector(100.0), vector(100.0), vector(100.0)]).collect();
    let grad_p: Vec<[f64; 3]> = (0..n_cells).map(|_| vector(1e4)).collect();
    let ddt_u: Vec<[f64; 3]> = (0..n_cells).map(|_| vector(1.0)).collect();
    let centres: Vec<[f64; 3]> = (0..n_cells).map(|_| vector(0.01)).collect();
    let mut rnd = uniform(11);
    let eps_f: Vec<f64> = (0..n_cells).map(|_| 0.4 + 0.6 * rnd()).collect();
    // In cell order, as LAMMPS's spatial sort keeps them.
    let mut cell: Vec<u32> = (0..n).map(|_| (rnd() * n_cells as f64) as u32).collect();
    cell.sort_unstable();
    let x: Vec<[f64; 3]> = cell.iter().map(|&c| centres[c as usize]).collect();
    let v: Vec<[f64; 3]> =
        cell.iter().map(|&c| std::array::from_fn(|k| u[c as usize][k] + 0.1 * (2.0 * rnd() - 1.0))).collect();
    let tag: Vec<i32> = (1..=n as i32).collect();
    let d = vec![0.27e-3; n];
    let grains = Grains { tag: &tag, x: &x, v: &v, d: &d, cell: &cell };
    // the sheet's turbulence: k up to 0.05 m^2/s^2, omega 100-1000 1/s (eddies of 0.01-0.1 s)
    let k: Vec<f64> = (0..n_cells).map(|_| 0.05 * rnd()).collect();
    let epsilon: Vec<f64> = k.iter().map(|k| 0.09 * k * (100.0 + 900.0 * rnd())).collect();
    let flow = CellFlow { u: &u, grad_u: &grad_u, grad_p: &grad_p, ddt_u: &ddt_u, k: &k, epsilon: &epsilon };
    let at = FluidAtCells {
        flow: &flow,
        centres: &centres,
        eps_f: &eps_f,
        grad_p_seen: &grad_p,
        drive_grad_p: [0.0; 3],
        eddies: None,
    };
    let fluid = FluidProperties::new(1000.0, 1e-6).unwrap();
    let mut case = CouplingConfig::default();
    for (keyword, value) in [("dragModel", "SyamlalOBrien"), ("particleLift", "on")] {
        case.set(keyword, value).unwrap();
    }
    let mut stokes = CouplingConfig::default();
    for (keyword, value) in [("particleBuoyancy", "off"), ("particlePressureGrad", "off")] {
        stokes.set(keyword, value).unwrap();
    }
    let mut dispersed = case.clone();
    dispersed.set("turbulentDispersion", "on").unwrap();
    let eddies = Eddies { dispersion: dispersed.dispersion().unwrap(), step: 100_000, dt: 2.5e-4 };
    let with_eddies = FluidAtCells { eddies: Some(eddies), ..at };
    let mut g = c.benchmark_group("closures");
    g.throughput(Throughput::Elements(n as u64));
    for (name, config, at) in [
        ("baseline: Stokes drag", &stokes, &at),
        ("Syamlal-O'Brien drag + lift + buoyancy + pressure", &case, &at),
        ("the same + turbulentDispersion (the reduced Case 1's CFD step)", &dispersed, &with_eddies),
    ] {
        let settings = config.closures();
        g.bench_function(name, |b| b.iter(|| grain_forces(&settings, &fluid, black_box(&grains), at).unwrap()));
    }
    g.finish();
}

/// The 80 x 180 x 40 mesh of the paper's Case 1 (uniform here), as a polyhedral mesh for location.
fn box_polymesh(n: [usize; 3], h: [f64; 3]) -> PolyMesh {
    let v = |i: usize, j: usize, k: usize| (i + (n[0] + 1) * (j + (n[1] + 1) * k)) as u32;
    let cell = |i: usize, j: usize, k: usize| (i + n[0] * (j + n[1] * k)) as u32;
    let mut points = Vec::new();
    for k in 0..=n[2] {
        for j in 0..=n[1] {
            for i in 0..=n[0] {
                points.push([i as f64 * h[0], j as f64 * h[1], k as f64 * h[2]]);
            }
        }
    }
    let mut mesh = PolyMesh { points, faces: vec![], owner: vec![], neighbour: vec![] };
    let mut add = |f: Vec<u32>, o: u32, nb: i32| {
        mesh.faces.push(f);
        mesh.owner.push(o);
        mesh.neighbour.push(nb);
    };
    for k in 0..n[2] {
        for j in 0..n[1] {
            for i in 0..n[0] {
                let c = cell(i, j, k);
                // the +x, +y, +z faces of each cell, and the boundary faces on the low sides
                let px = vec![v(i + 1, j, k), v(i + 1, j + 1, k), v(i + 1, j + 1, k + 1), v(i + 1, j, k + 1)];
                let py = vec![v(i, j + 1, k), v(i, j + 1, k + 1), v(i + 1, j + 1, k + 1), v(i + 1, j + 1, k)];
                let pz = vec![v(i, j, k + 1), v(i + 1, j, k + 1), v(i + 1, j + 1, k + 1), v(i, j + 1, k + 1)];
                add(px, c, if i + 1 < n[0] { cell(i + 1, j, k) as i32 } else { -1 });
                add(py, c, if j + 1 < n[1] { cell(i, j + 1, k) as i32 } else { -1 });
                add(pz, c, if k + 1 < n[2] { cell(i, j, k + 1) as i32 } else { -1 });
                if i == 0 {
                    add(vec![v(0, j, k), v(0, j, k + 1), v(0, j + 1, k + 1), v(0, j + 1, k)], c, -1);
                }
                if j == 0 {
                    add(vec![v(i, 0, k), v(i + 1, 0, k), v(i + 1, 0, k + 1), v(i, 0, k + 1)], c, -1);
                }
                if k == 0 {
                    add(vec![v(i, j, 0), v(i, j + 1, 0), v(i + 1, j + 1, 0), v(i + 1, j, 0)], c, -1);
                }
            }
        }
    }
    mesh
}

/// 256,000 grains in the lower third of the Case 1 mesh, in cell order (as LAMMPS's spatial sort keeps them),
/// each moved by up to half a cell since the last step: locate from the last cell and deposit their volume.
fn location_and_deposition(c: &mut Criterion) {
    let n = [80, 180, 40];
    let h = [0.4676e-3, 0.4167e-3, 0.54e-3];
    let mesh = box_polymesh(n, h);
    let locator = CellLocator::new(&mesh).unwrap();
    let mut rnd = uniform(2);
    let np = 256_000;
    let mut x: Vec<[f64; 3]> =
        (0..np).map(|_| [rnd() * n[0] as f64 * h[0], rnd() * 60.0 * h[1], rnd() * n[2] as f64 * h[2]]).collect();
    let mut last: Vec<i32> = x.iter().map(|p| locator.locate(*p, None).unwrap() as i32).collect();
    let mut order: Vec<usize> = (0..np).collect();
    order.sort_by_key(|&i| last[i]);
    x = order.iter().map(|&i| x[i]).collect();
    last = order.iter().map(|&i| last[i]).collect();
    let moved: Vec<[f64; 3]> = x
        .iter()
        .map(|p| {
            let q: [f64; 3] = std::array::from_fn(|d| p[d] + 0.5 * h[d] * (2.0 * rnd() - 1.0));
            std::array::from_fn(|d| q[d].clamp(1e-9, n[d] as f64 * h[d] - 1e-9))
        })
        .collect();
    let volume = vec![std::f64::consts::PI * 0.27e-3f64.powi(3) / 6.0; np];
    let mut cells = last.clone();
    let mut field = vec![0.0; locator.n_cells()];
    let mut g = c.benchmark_group("deposition");
    g.throughput(Throughput::Elements(np as u64));
    g.bench_function("baseline: deposition into known cells", |b| {
        b.iter(|| {
            field.iter_mut().for_each(|v| *v = 0.0);
            deposit(black_box(&last), &volume, &mut field);
        })
    });
    g.bench_function("location from last cell + deposition", |b| {
        b.iter(|| {
            for i in 0..np {
                cells[i] = locator.locate(black_box(moved[i]), Some(last[i] as u32)).map_or(-1, |c| c as i32);
            }
            field.iter_mut().for_each(|v| *v = 0.0);
            deposit(black_box(&cells), &volume, &mut field);
        })
    });
    g.finish();
    assert!(cells.iter().all(|&c| c >= 0));
}

/// One unit deposited in cell `from` of a box of n cells of widths h (periodic along `periodic`), smoothed by `s`:
/// its distance from the Gaussian, and the smoothing's operator applications and reductions.
fn kernel_fit(
    n: [usize; 3],
    h: [f64; 3],
    periodic: [bool; 3],
    from: [usize; 3],
    s: &Smoothing,
) -> (KernelFit, u32, u32) {
    let mesh = graded_box([vec![h[0]; n[0]], vec![h[1]; n[1]], vec![h[2]; n[2]]], [0.0; 3], periodic);
    let source = from[0] + n[0] * (from[1] + n[1] * from[2]);
    let mut phi = vec![0.0; mesh.n_cells()];
    phi[source] = 1.0 / mesh.volumes()[source];
    let report = Smoother::new(&mesh, s).unwrap().smooth(&mesh, &SerialComm, &mut phi).unwrap();
    (gaussian_fit(n, h, periodic, from, s.bandwidth, &phi), report.applications, report.reductions)
}

/// The kernels of both schemes beside each other, printed with the timings: the L2 distance from the Gaussian of
/// one deposit at b = 8 h on a uniform periodic 48^3 mesh, and at b = 4 d on the sheet-flow mesh's bed cells
/// (0.4677 x 0.1389 x 0.54 mm, 24 x 64 x 20 of them) beside the exact diffusion kernel's there (closed form), with
/// each smoothing's operator applications and global reductions (the tests assert these figures).
fn print_kernel_distances() {
    let schemes = |b: f64| {
        [
            ("Euler, 6 steps", Smoothing { scheme: DiffusionScheme::Euler, ..CouplingConfig::default().smoothing(b) }),
            ("Chebyshev", Smoothing { scheme: DiffusionScheme::Chebyshev, ..CouplingConfig::default().smoothing(b) }),
        ]
    };
    println!("smoothing kernels (diffusionTolerance 1e-4), L2 distance from the Gaussian exp(-r^2/b^2):");
    let (n, h) = ([48; 3], [1.0; 3]);
    for (name, s) in schemes(8.0) {
        let (f, applications, reductions) = kernel_fit(n, h, [true; 3], [24; 3], &s);
        println!(
            "  uniform mesh, b = 8h, {name}: {:.4} (peak {:.2} x, width {:.4} b), {applications} operator \
             applications, {reductions} reductions",
            f.l2,
            f.peak_ratio,
            f.moment_width / 8.0
        );
    }
    let (n, h, periodic, from) = ([24, 64, 20], [0.4677e-3, 0.1389e-3, 0.54e-3], [true, false, true], [12, 32, 10]);
    let b = 4.0 * 0.27e-3;
    let floor = gaussian_fit(n, h, periodic, from, b, &exact_box_kernel(n, h, periodic, from, b * b / 4.0)).l2;
    println!("  sheet-flow mesh, b = 4d, the exact diffusion kernel on the mesh: {floor:.4}");
    for (name, s) in schemes(b) {
        let (f, applications, reductions) = kernel_fit(n, h, periodic, from, &s);
        println!(
            "  sheet-flow mesh, b = 4d, {name}: {:.4} ({:.2} x the exact kernel's), {applications} operator \
             applications, {reductions} reductions",
            f.l2,
            f.l2 / floor
        );
    }
}

/// The smoothing to b = 4d on the 576,000-cell Case 1 mesh (uniform cells here), from a bed-like solid fraction,
/// by six implicit steps (`Euler`; scripts/bench-smoothing compares it with laplacianFoam on the same mesh) and by
/// the Chebyshev series; and on one rank's half of the Case 1 slab, by both.
fn smoothing(c: &mut Criterion) {
    print_kernel_distances();
    let n = [80, 180, 40];
    let h = 0.4676e-3;
    let mesh = structured_box(n, h, [0.0; 3], [false; 3]);
    let mut rnd = uniform(3);
    let phi0: Vec<f64> = mesh.centres().iter().map(|x| if x[1] < 60.0 * h { 0.6 * rnd() } else { 0.0 }).collect();
    let with = |scheme: DiffusionScheme| Smoothing { scheme, ..CouplingConfig::default().smoothing(4.0 * 0.27e-3) };
    let mut g = c.benchmark_group("smoothing");
    g.sample_size(10);
    let four: Vec<Vec<f64>> = (0..4).map(|k| phi0.iter().map(|v| v * (1.0 + k as f64)).collect()).collect();
    {
        // The coupling's averaging by backward Euler (6 steps, the keyword's default), at b = 4 d.
        let s = with(DiffusionScheme::Euler);
        let steps = s.steps;
        let mut smoother = Smoother::new(&mesh, &s).unwrap();
        g.bench_with_input(BenchmarkId::new("576k cells, b = 4d", steps), &steps, |b, _| {
            b.iter(|| {
                let mut phi = phi0.clone();
                smoother.smooth(&mesh, &SerialComm, &mut phi).unwrap()
            })
        });
        // Four fields (a coupling step's eps_s and U_s): one after the other (the baseline), and together.
        g.bench_function("576k cells, b = 4d, 4 fields one by one", |b| {
            b.iter(|| {
                let mut fields = four.clone();
                for f in fields.iter_mut() {
                    smoother.smooth(&mesh, &SerialComm, f).unwrap();
                }
            })
        });
        g.bench_function("576k cells, b = 4d, 4 fields together", |b| {
            b.iter(|| {
                let mut fields = four.clone();
                let mut views: Vec<&mut [f64]> = fields.iter_mut().map(|f| f.as_mut_slice()).collect();
                smoother.smooth_many(&mesh, &SerialComm, &mut views).unwrap();
            })
        });
    }
    {
        // The same by the Chebyshev series (its degree is the benchmark's parameter).
        let mut smoother = Smoother::new(&mesh, &with(DiffusionScheme::Chebyshev)).unwrap();
        smoother.smooth(&mesh, &SerialComm, &mut phi0.clone()).unwrap();
        let degree = smoother.chebyshev_degree().unwrap();
        g.bench_with_input(BenchmarkId::new("576k cells, b = 4d, Chebyshev", degree), &degree, |b, _| {
            b.iter(|| {
                let mut phi = phi0.clone();
                smoother.smooth(&mesh, &SerialComm, &mut phi).unwrap()
            })
        });
        g.bench_with_input(
            BenchmarkId::new("576k cells, b = 4d, 4 fields together, Chebyshev", degree),
            &degree,
            |b, _| {
                b.iter(|| {
                    let mut fields = four.clone();
                    let mut views: Vec<&mut [f64]> = fields.iter_mut().map(|f| f.as_mut_slice()).collect();
                    smoother.smooth_many(&mesh, &SerialComm, &mut views).unwrap();
                })
            },
        );
    }
    // One rank's half of scripts/bench-coupling's Case 1 slab: 40 x 180 x 8 cells, 0.468 mm x graded y x 0.54 mm,
    // y as blockMesh's simpleGrading (1 ((0.1 0.3 1) (0.9 0.7 8)) 1) over 75 mm (54 uniform cells of 0.139 mm, then
    // 126 growing to 8 times the first), the bed's deposits in the lowest 4.4 mm; x periodic as the slab's halves
    // are not (they border the other rank), z periodic.
    let graded = |length: f64, cells: usize, ratio: f64| -> Vec<f64> {
        let r = ratio.powf(1.0 / (cells as f64 - 1.0));
        let first =
            if ratio == 1.0 { length / cells as f64 } else { length * (r - 1.0) / (r.powi(cells as i32) - 1.0) };
        (0..cells).map(|i| first * r.powi(i as i32)).collect()
    };
    let y: Vec<f64> = graded(7.5e-3, 54, 1.0).into_iter().chain(graded(67.5e-3, 126, 8.0)).collect();
    let slab = graded_box([vec![0.4677e-3; 40], y, vec![0.54e-3; 8]], [0.0; 3], [false, false, true]);
    let mut rnd = uniform(5);
    let bed: Vec<f64> = slab.centres().iter().map(|x| if x[1] < 4.4e-3 { 0.6 * rnd() } else { 0.0 }).collect();
    let four: Vec<Vec<f64>> = (0..4).map(|k| bed.iter().map(|v| v * (1.0 + k as f64)).collect()).collect();
    for (name, scheme) in [
        ("Case 1 slab, one rank (57,600 cells), b = 4d, 4 fields together", DiffusionScheme::Euler),
        ("Case 1 slab, one rank (57,600 cells), b = 4d, 4 fields together, Chebyshev", DiffusionScheme::Chebyshev),
    ] {
        let mut smoother = Smoother::new(&slab, &with(scheme)).unwrap();
        let mut fields = four.clone();
        let mut views: Vec<&mut [f64]> = fields.iter_mut().map(|f| f.as_mut_slice()).collect();
        let report = smoother.smooth_many(&slab, &SerialComm, &mut views).unwrap();
        println!(
            "{name}: {} cells solved, {} operator applications, {} reductions, iterations {:?}",
            report.cells_solved, report.applications, report.reductions, report.iterations
        );
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut fields = four.clone();
                let mut views: Vec<&mut [f64]> = fields.iter_mut().map(|f| f.as_mut_slice()).collect();
                smoother.smooth_many(&slab, &SerialComm, &mut views).unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, closures, location_and_deposition, smoothing);
criterion_main!(benches);
