use super::*;
use crate::mesh::{decompose, structured_box};
use crate::parallel::{SerialComm, ThreadComm};
use crate::testing::uniform;

fn total(mesh: &MeshGraph, phi: &[f64]) -> f64 {
    mesh.volumes().iter().zip(phi).map(|(v, p)| v * p).sum()
}

fn smoothing(bandwidth: f64, steps: u32) -> Smoothing {
    Smoothing::isotropic(bandwidth, steps, 1e-12)
}

/// Sparse particle-like deposits: a random amount in one cell of every ~20.
fn deposits(n: usize, seed: u64) -> Vec<f64> {
    let mut rnd = uniform(seed);
    (0..n).map(|_| if rnd() < 0.05 { rnd() } else { 0.0 }).collect()
}

/// Smooth `phi0` on the parts of `mesh` given by `rank_of`, each part on a thread standing in for a rank: the
/// field put back together on the whole mesh, and the cells each part solved on.
fn smooth_on_threads(
    mesh: &MeshGraph,
    rank_of: &[i32],
    n_ranks: i32,
    s: &Smoothing,
    phi0: &[f64],
) -> (Vec<f64>, Vec<(usize, usize)>) {
    let parts = decompose(mesh, rank_of, n_ranks);
    assert!(parts.iter().all(|(m, _)| m.n_processor_faces() > 0));
    let halos = ThreadComm::group(n_ranks as usize);
    let results: Vec<(Vec<usize>, Vec<f64>, usize)> = std::thread::scope(|scope| {
        let handles: Vec<_> = parts
            .iter()
            .zip(halos)
            .map(|((m, ids), halo)| {
                let mut phi: Vec<f64> = ids.iter().map(|&c| phi0[c]).collect();
                scope.spawn(move || {
                    let report = Smoother::new(m, s).unwrap().smooth(m, &halo, &mut phi).unwrap();
                    (ids.clone(), phi, report.cells_solved)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let mut whole = vec![0.0; mesh.n_cells()];
    for (ids, phi, _) in &results {
        for (&c, &v) in ids.iter().zip(phi) {
            whole[c] = v;
        }
    }
    (whole, results.iter().map(|(ids, _, solved)| (*solved, ids.len())).collect())
}

#[test]
fn pcm_deposition_sums_into_cells() {
    let mut out = vec![0.0; 3];
    deposit(&[2, 0, -1, 2], &[1.0, 2.0, 5.0, 0.5], &mut out);
    assert_eq!(out, vec![2.0, 0.0, 1.5]);
}

/// Walls, cyclic faces and processor faces: two subdomains as two threads of this process, through the halo
/// trait. The integral is conserved to 1e-12 and the result is the undecomposed mesh's.
#[test]
fn smoothing_conserves_across_walls_cyclics_and_processor_faces() {
    let h = 1e-3;
    let mesh = structured_box([12, 10, 8], h, [0.0; 3], [true, false, true]);
    let phi0 = deposits(mesh.n_cells(), 1);
    let s = smoothing(3.0 * h, 6);

    let mut serial = phi0.clone();
    Smoother::new(&mesh, &s).unwrap().smooth(&mesh, &SerialComm, &mut serial).unwrap();
    let before = total(&mesh, &phi0);
    assert!((total(&mesh, &serial) - before).abs() <= 1e-12 * before);

    // Split along x, across the cyclic direction's interior, and along z, whose cyclic faces then join the parts.
    let rank_of: Vec<i32> =
        mesh.centres().iter().map(|c| (c[0] > 6.0 * h) as i32 + 2 * (c[2] > 4.0 * h) as i32).collect();
    let (decomposed, _) = smooth_on_threads(&mesh, &rank_of, 4, &s, &phi0);
    let after = total(&mesh, &decomposed);
    assert!((after - before).abs() <= 1e-12 * before, "relative change {}", (after - before) / before);
    let peak = serial.iter().cloned().fold(0.0, f64::max);
    let worst = serial.iter().zip(&decomposed).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-9 * peak, "decomposed differs from serial by {worst} (peak {peak})");
}

/// The region around the particles grows across processor faces: deposits on one rank (a thread here) next to
/// its border spread into the neighbour, which has none of its own; each rank solves only its part of the
/// region, and the result is the undecomposed mesh's, with the integral kept to round-off.
#[test]
fn region_grows_across_processor_faces() {
    let h = 1e-3;
    let n = [80, 40, 14];
    let mesh = structured_box(n, h, [0.0; 3], [false, false, true]);
    let mut rnd = uniform(5);
    let phi0: Vec<f64> = mesh
        .centres()
        .iter()
        .map(|c| if c[1] < 2.0 * h && (36.0 * h..40.0 * h).contains(&c[0]) { rnd() } else { 0.0 })
        .collect();
    let s = smoothing(1.5 * h, 6);
    let mut serial = phi0.clone();
    let report = Smoother::new(&mesh, &s).unwrap().smooth(&mesh, &SerialComm, &mut serial).unwrap();
    assert!(report.cells_solved < mesh.n_cells() / 2, "the serial run solves a region ({} cells)", report.cells_solved);
    let rank_of: Vec<i32> = mesh.centres().iter().map(|c| (c[0] > 40.0 * h) as i32).collect();
    let (decomposed, solved) = smooth_on_threads(&mesh, &rank_of, 2, &s, &phi0);
    for (solved, cells) in solved {
        assert!(solved > 0 && solved < cells, "each rank solves a region ({solved} of {cells} cells)");
    }
    let before = total(&mesh, &phi0);
    assert!((total(&mesh, &decomposed) - before).abs() <= 1e-12 * before);
    let peak = serial.iter().cloned().fold(0.0, f64::max);
    let worst = serial.iter().zip(&decomposed).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(worst < 1e-9 * peak, "decomposed differs from serial by {worst} (peak {peak})");
}

/// Fields smoothed together (one solve for all, in lockstep) give what each gives alone, to the solver's
/// tolerance, and each keeps its integral to round-off; more fields than the kernels take at once are split.
#[test]
fn fields_smoothed_together_match_each_alone() {
    let h = 1e-3;
    let mesh = structured_box([12, 10, 8], h, [0.0; 3], [true, false, true]);
    let s = smoothing(3.0 * h, 6);
    let mut smoother = Smoother::new(&mesh, &s).unwrap();
    // Different deposits, one of them all zero (it must stay zero, not turn into NaN), six of them in all.
    let fields0: Vec<Vec<f64>> =
        (0..6).map(|k| if k == 2 { vec![0.0; mesh.n_cells()] } else { deposits(mesh.n_cells(), 10 + k) }).collect();
    let mut together = fields0.clone();
    let mut views: Vec<&mut [f64]> = together.iter_mut().map(|f| f.as_mut_slice()).collect();
    smoother.smooth_many(&mesh, &SerialComm, &mut views).unwrap();
    for (k, phi0) in fields0.iter().enumerate() {
        let mut alone = phi0.clone();
        smoother.smooth(&mesh, &SerialComm, &mut alone).unwrap();
        let peak = alone.iter().cloned().fold(0.0, f64::max);
        let worst = alone.iter().zip(&together[k]).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(worst <= 1e-9 * peak, "field {k}: together differs from alone by {worst} (peak {peak})");
        let before = total(&mesh, phi0);
        assert!((total(&mesh, &together[k]) - before).abs() <= 1e-12 * before.max(1e-300), "field {k}");
    }
    assert!(together[2].iter().all(|v| *v == 0.0));
}

struct KernelFit {
    l2: f64,
    peak_ratio: f64,
    /// sqrt(2/3 <r^2>), which is b for the Gaussian exp(−r^2 / b^2)
    moment_width: f64,
}

/// One unit deposited at the centre of a periodic n^3 box of spacing h, smoothed, against the Gaussian
/// exp(−r^2 / b^2) / (pi^(3/2) b^3) at the cell centres (periodic distance).
fn fit_gaussian(n: usize, h: f64, b: f64, steps: u32) -> KernelFit {
    let mesh = structured_box([n; 3], h, [0.0; 3], [true; 3]);
    let centre = (n / 2) + n * ((n / 2) + n * (n / 2));
    let mut phi = vec![0.0; mesh.n_cells()];
    phi[centre] = 1.0 / mesh.volumes()[centre];
    Smoother::new(&mesh, &smoothing(b, steps)).unwrap().smooth(&mesh, &SerialComm, &mut phi).unwrap();
    let x0 = mesh.centres()[centre];
    let len = n as f64 * h;
    let r2 = |c: &[f64; 3]| -> f64 {
        (0..3)
            .map(|d| {
                let dx = (c[d] - x0[d]).abs();
                let dx = dx.min(len - dx);
                dx * dx
            })
            .sum()
    };
    let norm = 1.0 / (std::f64::consts::PI.powf(1.5) * b * b * b);
    let (mut diff2, mut ref2, mut m2) = (0.0, 0.0, 0.0);
    for (c, (p, v)) in mesh.centres().iter().zip(phi.iter().zip(mesh.volumes())) {
        let g = norm * (-r2(c) / (b * b)).exp();
        diff2 += (p - g) * (p - g);
        ref2 += g * g;
        m2 += r2(c) * p * v;
    }
    KernelFit { l2: (diff2 / ref2).sqrt(), peak_ratio: phi[centre] / norm, moment_width: (2.0 / 3.0 * m2).sqrt() }
}

/// b = 8h in 100 steps gives the Gaussian kernel of bandwidth b within 2% (L2). Few large steps peak higher with
/// heavier tails, while the second moment stays that of the Gaussian (backward Euler keeps it exactly; here within
/// 0.5%, as the periodic box cuts the heavier tails of few steps).
#[test]
fn smoothing_tends_to_the_gaussian_kernel() {
    let (n, h) = (48, 1.0);
    let b = 8.0 * h;
    let fine = fit_gaussian(n, h, b, 100);
    println!("b = 8h, 100 steps: L2 distance {:.4}, peak {:.3} x Gaussian", fine.l2, fine.peak_ratio);
    assert!(fine.l2 < 0.02, "L2 distance {}", fine.l2);
    // The design notes' figures for backward Euler at b = 8h: 38%, 18%, 5.6% after 3, 6, 20 steps; a peak
    // 2.5 times the Gaussian's after 3 steps.
    for (steps, l2) in [(3, 0.38), (6, 0.18), (20, 0.056)] {
        let f = fit_gaussian(n, h, b, steps);
        println!(
            "b = 8h, {steps} steps: L2 distance {:.3}, peak {:.2} x Gaussian, second-moment width {:.4} b",
            f.l2,
            f.peak_ratio,
            f.moment_width / b
        );
        assert!((f.l2 - l2).abs() < 0.1 * l2, "{steps} steps: L2 {}", f.l2);
        assert!((f.moment_width / b - 1.0).abs() < 5e-3);
        if steps == 3 {
            assert!((f.peak_ratio - 2.5).abs() < 0.15, "{}", f.peak_ratio);
        }
    }
}

#[test]
fn zero_bandwidth_is_pcm() {
    let mesh = structured_box([5, 4, 3], 0.1, [0.0; 3], [false; 3]);
    let phi0 = deposits(mesh.n_cells(), 3);
    let mut phi = phi0.clone();
    let report = Smoother::new(&mesh, &smoothing(0.0, 6)).unwrap().smooth(&mesh, &SerialComm, &mut phi).unwrap();
    assert_eq!(phi, phi0);
    assert!(report.iterations.is_empty());
}

/// smoothDirection (1 0 0, 0 0 0, 0 0 1): smoothing in x and z only; nothing leaves the deposit's y layer.
#[test]
fn anisotropic_tensor_smooths_only_along_its_directions() {
    let (nx, ny, nz) = (9, 7, 9);
    let mesh = structured_box([nx, ny, nz], 1.0, [0.0; 3], [false; 3]);
    let source = 4 + nx * (3 + ny * 4);
    let mut phi = vec![0.0; mesh.n_cells()];
    phi[source] = 1.0;
    let s = Smoothing { tensor: [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]], ..smoothing(2.0, 6) };
    Smoother::new(&mesh, &s).unwrap().smooth(&mesh, &SerialComm, &mut phi).unwrap();
    let layer = |c: usize| (c / nx) % ny;
    for (c, v) in phi.iter().enumerate() {
        if layer(c) != 3 {
            assert_eq!(*v, 0.0, "cell {c} in layer {}", layer(c));
        }
    }
    let spread = phi.iter().filter(|v| **v > 1e-6).count();
    assert!(spread > 9, "it did smooth within the layer ({spread} cells)");
    assert!((phi.iter().sum::<f64>() - 1.0).abs() < 1e-14);
}

/// Non-negative input stays non-negative, including few large steps; a uniform field stays uniform.
#[test]
fn positivity_and_uniformity() {
    let mesh = structured_box([16, 12, 10], 1.0, [0.0; 3], [true, false, false]);
    for (b, steps) in [(8.0, 1), (8.0, 3), (4.0, 6), (2.0, 20)] {
        let mut phi = deposits(mesh.n_cells(), 7);
        // at the default tolerance
        Smoother::new(&mesh, &Smoothing::isotropic(b, steps, 1e-10))
            .unwrap()
            .smooth(&mesh, &SerialComm, &mut phi)
            .unwrap();
        let min = phi.iter().cloned().fold(f64::MAX, f64::min);
        assert!(min >= 0.0, "b = {b}, {steps} steps: minimum {min}");
    }
    let mut uniform = vec![0.3; mesh.n_cells()];
    Smoother::new(&mesh, &smoothing(4.0, 6)).unwrap().smooth(&mesh, &SerialComm, &mut uniform).unwrap();
    assert!(uniform.iter().all(|v| (v - 0.3).abs() <= 1e-15), "{:?}", uniform.iter().cloned().fold(0.0, f64::max));
}

#[test]
fn bad_settings_and_fields_are_named() {
    let mesh = structured_box([3, 3, 3], 1.0, [0.0; 3], [false; 3]);
    let e = Smoother::new(&mesh, &smoothing(1.0, 0)).err().unwrap().to_string();
    assert!(e.contains("entry 'diffusionSteps'"), "{e}");
    let s = Smoothing { tensor: [[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], ..smoothing(1.0, 2) };
    let e = Smoother::new(&mesh, &s).err().unwrap().to_string();
    assert!(e.contains("entry 'smoothDirection'") && e.contains("symmetric"), "{e}");
    let mut phi = vec![0.0; 27];
    phi[13] = f64::NAN;
    let e = Smoother::new(&mesh, &smoothing(1.0, 2)).unwrap().smooth(&mesh, &SerialComm, &mut phi).unwrap_err();
    assert!(e.to_string().contains("cell 13 holds NaN"), "{e}");
}

/// Solving on the region around the particles gives the whole-mesh answer: a bed in the lower 10 of 60 layers,
/// smoothed on the region, against the same bed in a box only 36 layers high, where the region would be most of
/// the mesh and the whole mesh is solved. Beyond the region the mass is below 1e-14 of the total.
#[test]
fn region_smoothing_matches_the_whole_mesh() {
    // big enough for regions; in the short box the region would cover more than 3/4 of it, which is then solved whole
    const NX: usize = 24;
    const NZ: usize = 16;
    let h = 0.4676e-3;
    let s = Smoothing::isotropic(4.0 * 0.27e-3, 6, 1e-13);
    // The same bed in both: a value from each cell's (i, j, k).
    let bed = |ny: usize| -> Vec<f64> {
        let mut v = Vec::new();
        for k in 0..NZ {
            for j in 0..ny {
                for i in 0..NX {
                    v.push(if j < 10 { uniform((i + NX * (j + 10 * k)) as u64)() } else { 0.0 });
                }
            }
        }
        v
    };
    let tall = structured_box([NX, 60, NZ], h, [0.0; 3], [true, false, true]);
    let short = structured_box([NX, 36, NZ], h, [0.0; 3], [true, false, true]);
    let (mut a, mut b) = (bed(60), bed(36));
    let ra = Smoother::new(&tall, &s).unwrap().smooth(&tall, &SerialComm, &mut a).unwrap();
    let rb = Smoother::new(&short, &s).unwrap().smooth(&short, &SerialComm, &mut b).unwrap();
    assert!(ra.cells_solved < tall.n_cells(), "the region was used ({} cells)", ra.cells_solved);
    assert_eq!(rb.cells_solved, short.n_cells());
    let at = |v: &[f64], ny: usize, i: usize, j: usize, k: usize| v[i + NX * (j + ny * k)];
    let peak = b.iter().cloned().fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for k in 0..NZ {
        for j in 0..36 {
            for i in 0..NX {
                worst = worst.max((at(&a, 60, i, j, k) - at(&b, 36, i, j, k)).abs());
            }
        }
    }
    assert!(worst < 1e-11 * peak, "region and whole mesh differ by {worst} (peak {peak})");
    let (ta, tb) = (total(&tall, &a), total(&short, &b));
    assert!((ta - tb).abs() < 1e-12 * tb);
    println!("region: {} of {} cells, iterations {:?}", ra.cells_solved, tall.n_cells(), ra.iterations);
}

#[test]
fn vectors_deposit_and_smooth_by_component() {
    let mesh = structured_box([6, 6, 6], 1.0, [0.0; 3], [true; 3]);
    let mut field = vec![[0.0; 3]; mesh.n_cells()];
    deposit_vector(&[10, -1, 100], &[[1.0, -2.0, 0.5], [9.0; 3], [0.0, 1.0, 0.0]], &mut field);
    assert_eq!(field[10], [1.0, -2.0, 0.5]);
    let mut smoother = Smoother::new(&mesh, &smoothing(1.5, 6)).unwrap();
    smoother.smooth_vector(&mesh, &SerialComm, &mut field).unwrap();
    let sum = field.iter().fold([0.0; 3], |s, v| [s[0] + v[0], s[1] + v[1], s[2] + v[2]]);
    assert!((sum[0] - 1.0).abs() < 1e-13 && (sum[1] + 1.0).abs() < 1e-13 && (sum[2] - 0.5).abs() < 1e-13, "{sum:?}");
    assert!(field[10][0] < 1.0 && field[10][0] > 0.0);
}

/// The solid fraction is capped at maxPossibleAlpha; bad values are named.
#[test]
fn fluid_fraction_caps_the_solid_fraction() {
    let mut eps_f = vec![0.0; 3];
    fluid_fraction(&[0.0, 0.3, 0.9], 0.64, 0.0, &mut eps_f).unwrap();
    assert_eq!(eps_f[0], 1.0);
    assert!((eps_f[1] - 0.7).abs() < 1e-15 && (eps_f[2] - 0.36).abs() < 1e-15);
    // The smoothing's solution error near zero counts as zero.
    fluid_fraction(&[-3.4e-48, -1e-7, 0.5], 0.64, 1e-6, &mut eps_f).unwrap();
    assert_eq!(&eps_f[..2], &[1.0, 1.0]);
    let e = fluid_fraction(&[0.1, -0.2, 0.0], 0.64, 1e-6, &mut eps_f).unwrap_err().to_string();
    assert!(e.contains("cell 1: solid fraction -0.2"), "{e}");
    let e = fluid_fraction(&[0.1], 1.0, 0.0, &mut eps_f).unwrap_err().to_string();
    assert!(e.contains("entry 'maxPossibleAlpha'"), "{e}");
}

/// The smoothing's regions start from the layers the last smoothing needed: fewer than the bound, and the only
/// state carried from call to call. A smoother resumed with those layers (as a restart reads them back) smooths
/// exactly as the one that went on.
#[test]
fn regions_learn_their_layers_and_resume_exactly() {
    const NX: usize = 24;
    const NZ: usize = 16;
    let h = 0.4676e-3;
    let s = Smoothing::isotropic(4.0 * 0.27e-3, 6, 1e-4);
    let mesh = structured_box([NX, 60, NZ], h, [0.0; 3], [true, false, true]);
    let bed = |seed: u64| -> Vec<f64> {
        let mut rnd = uniform(seed);
        mesh.centres().iter().map(|x| if x[1] < 10.0 * h { rnd() } else { 0.0 }).collect()
    };
    let mut going_on = Smoother::new(&mesh, &s).unwrap();
    let first = going_on.smooth(&mesh, &SerialComm, &mut bed(1)).unwrap();
    let learned = going_on.layers_needed().expect("a region was used");
    assert!(learned < going_on.layers, "learned {learned} layers, bound {}", going_on.layers);
    let mut resumed = Smoother::new(&mesh, &s).unwrap();
    resumed.resume_layers(Some(learned));
    let (mut a, mut b) = (bed(2), bed(2));
    let ra = going_on.smooth(&mesh, &SerialComm, &mut a).unwrap();
    let rb = resumed.smooth(&mesh, &SerialComm, &mut b).unwrap();
    assert!(ra.cells_solved < first.cells_solved, "{} cells, then {}", first.cells_solved, ra.cells_solved);
    assert_eq!(ra, rb);
    assert_eq!(a, b);
}

/// On a sheet-flow mesh, whose bed cells are 3.4 times flatter than wide (b = 4 d spans 8 of them vertically), the
/// lines through the cells' top and bottom faces take up the stiff direction: each implicit step converges to
/// 1e-4 in at most 6 iterations (Jacobi needed 11 to 15 on the Case 1 slab), and the integral stays exact.
#[test]
fn lines_take_up_the_flat_cells_stiff_direction() {
    let mesh = crate::mesh::graded_box(
        [vec![0.4677e-3; 20], vec![0.1389e-3; 60], vec![0.54e-3; 6]],
        [0.0; 3],
        [true, false, true],
    );
    let mut rnd = uniform(9);
    let mut phi: Vec<f64> = mesh.centres().iter().map(|x| if x[1] < 4.4e-3 { 0.6 * rnd() } else { 0.0 }).collect();
    let before = total(&mesh, &phi);
    let s = Smoothing::isotropic(4.0 * 0.27e-3, 6, 1e-4);
    let report = Smoother::new(&mesh, &s).unwrap().smooth(&mesh, &SerialComm, &mut phi).unwrap();
    println!("iterations per step {:?}", report.iterations);
    assert!(report.iterations.iter().all(|&i| (1..=6).contains(&i)), "{:?}", report.iterations);
    assert!((total(&mesh, &phi) - before).abs() < 1e-12 * before);
}
