use super::chebyshev::Series;
use super::*;
use crate::mesh::{decompose, structured_box};
use crate::parallel::{SerialComm, ThreadComm};
use crate::testing::{exact_box_kernel, gaussian_fit, uniform, KernelFit};

fn total(mesh: &MeshGraph, phi: &[f64]) -> f64 {
    mesh.volumes().iter().zip(phi).map(|(v, p)| v * p).sum()
}

fn smoothing(bandwidth: f64, steps: u32) -> Smoothing {
    Smoothing::isotropic(bandwidth, steps, 1e-12)
}

/// The same bandwidth by both schemes: backward Euler in `steps` steps, and the Chebyshev series.
fn both(bandwidth: f64, steps: u32) -> [Smoothing; 2] {
    [smoothing(bandwidth, steps), Smoothing::chebyshev(bandwidth, 1e-12)]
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

/// Walls, cyclic faces and processor faces: four subdomains as four threads of this process, through the halo
/// trait. The integral is conserved to 1e-12 and the result is the undecomposed mesh's, for both schemes.
#[test]
fn smoothing_conserves_across_walls_cyclics_and_processor_faces() {
    let h = 1e-3;
    let mesh = structured_box([12, 10, 8], h, [0.0; 3], [true, false, true]);
    let phi0 = deposits(mesh.n_cells(), 1);
    for s in both(3.0 * h, 6) {
        conserves_across_walls_cyclics_and_processor_faces(&mesh, &s, &phi0);
    }
}

fn conserves_across_walls_cyclics_and_processor_faces(mesh: &MeshGraph, s: &Smoothing, phi0: &[f64]) {
    let (mesh, phi0, h) = (mesh, phi0.to_vec(), 1e-3);
    let mut serial = phi0.clone();
    Smoother::new(mesh, s).unwrap().smooth(mesh, &SerialComm, &mut serial).unwrap();
    let before = total(mesh, &phi0);
    assert!((total(mesh, &serial) - before).abs() <= 1e-12 * before, "{:?}", s.scheme);

    // Split along x, across the cyclic direction's interior, and along z, whose cyclic faces then join the parts.
    let rank_of: Vec<i32> =
        mesh.centres().iter().map(|c| (c[0] > 6.0 * h) as i32 + 2 * (c[2] > 4.0 * h) as i32).collect();
    let (decomposed, _) = smooth_on_threads(mesh, &rank_of, 4, s, &phi0);
    let after = total(mesh, &decomposed);
    println!(
        "{:?}: relative change of the integral {:.1e} serial, {:.1e} on 4 threads",
        s.scheme,
        (total(mesh, &serial) - before) / before,
        (after - before) / before
    );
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
    for s in both(1.5 * h, 6) {
        region_grows(&mesh, &s, &phi0);
    }
}

fn region_grows(mesh: &MeshGraph, s: &Smoothing, phi0: &[f64]) {
    let (h, phi0) = (1e-3, phi0.to_vec());
    let mut serial = phi0.clone();
    let report = Smoother::new(mesh, s).unwrap().smooth(mesh, &SerialComm, &mut serial).unwrap();
    assert!(report.cells_solved < mesh.n_cells() / 2, "the serial run solves a region ({} cells)", report.cells_solved);
    let rank_of: Vec<i32> = mesh.centres().iter().map(|c| (c[0] > 40.0 * h) as i32).collect();
    let (decomposed, solved) = smooth_on_threads(mesh, &rank_of, 2, s, &phi0);
    for (solved, cells) in solved {
        assert!(solved > 0 && solved < cells, "each rank solves a region ({solved} of {cells} cells)");
    }
    let before = total(mesh, &phi0);
    assert!((total(mesh, &decomposed) - before).abs() <= 1e-12 * before);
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
    for s in both(3.0 * h, 6) {
        together_match_alone(&mesh, &s);
    }
}

fn together_match_alone(mesh: &MeshGraph, s: &Smoothing) {
    let mesh = mesh.clone();
    let mut smoother = Smoother::new(&mesh, s).unwrap();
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

/// One unit deposited at the centre of a periodic n^3 box of spacing h, smoothed by `s`, against the Gaussian
/// exp(−r^2 / b^2) / (pi^(3/2) b^3) at the cell centres (periodic distance).
fn fit(n: usize, h: f64, s: &Smoothing) -> KernelFit {
    let mesh = structured_box([n; 3], h, [0.0; 3], [true; 3]);
    let centre = (n / 2) + n * ((n / 2) + n * (n / 2));
    let mut phi = vec![0.0; mesh.n_cells()];
    phi[centre] = 1.0 / mesh.volumes()[centre];
    Smoother::new(&mesh, s).unwrap().smooth(&mesh, &SerialComm, &mut phi).unwrap();
    gaussian_fit([n; 3], [h; 3], [true; 3], [n / 2; 3], s.bandwidth, &phi)
}

/// `fit` for backward Euler in `steps` steps.
fn fit_gaussian(n: usize, h: f64, b: f64, steps: u32) -> KernelFit {
    fit(n, h, &smoothing(b, steps))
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
    for s in both(0.0, 6) {
        let mut phi = phi0.clone();
        let report = Smoother::new(&mesh, &s).unwrap().smooth(&mesh, &SerialComm, &mut phi).unwrap();
        assert_eq!(phi, phi0);
        assert_eq!(report, SmoothingReport::default());
    }
}

/// smoothDirection (1 0 0, 0 0 0, 0 0 1): smoothing in x and z only; nothing leaves the deposit's y layer (both
/// schemes).
#[test]
fn anisotropic_tensor_smooths_only_along_its_directions() {
    let (nx, ny, nz) = (9, 7, 9);
    let mesh = structured_box([nx, ny, nz], 1.0, [0.0; 3], [false; 3]);
    let source = 4 + nx * (3 + ny * 4);
    for s in both(2.0, 6) {
        let mut phi = vec![0.0; mesh.n_cells()];
        phi[source] = 1.0;
        let s = Smoothing { tensor: [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0]], ..s };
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
    // The Chebyshev series at the default tolerance: its bound (chebyshev.rs) is −1e-4 times the largest deposit,
    // and none is negative here; a uniform field stays uniform to round-off.
    for b in [8.0, 4.0, 2.0, 1.0, 0.3] {
        let mut phi = deposits(mesh.n_cells(), 7);
        let largest = phi.iter().cloned().fold(0.0, f64::max);
        Smoother::new(&mesh, &Smoothing::chebyshev(b, 1e-4)).unwrap().smooth(&mesh, &SerialComm, &mut phi).unwrap();
        let min = phi.iter().cloned().fold(f64::MAX, f64::min);
        println!("Chebyshev, b = {b}: minimum {min:e} (bound {:e})", -1e-4 * largest);
        assert!(min >= -1e-4 * largest, "b = {b}: minimum {min}");
    }
    let mut uniform = vec![0.3; mesh.n_cells()];
    Smoother::new(&mesh, &Smoothing::chebyshev(4.0, 1e-4)).unwrap().smooth(&mesh, &SerialComm, &mut uniform).unwrap();
    let worst = uniform.iter().map(|v| (v - 0.3).abs()).fold(0.0, f64::max);
    assert!(worst <= 1e-14, "{worst}");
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
    for s in [Smoothing::isotropic(4.0 * 0.27e-3, 6, 1e-13), Smoothing::chebyshev(4.0 * 0.27e-3, 1e-13)] {
        region_matches_whole(&s);
    }
}

fn region_matches_whole(s: &Smoothing) {
    // big enough for regions; in the short box the region would cover more than 3/4 of it, which is then solved whole
    const NX: usize = 24;
    const NZ: usize = 16;
    let h = 0.4676e-3;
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
    let ra = Smoother::new(&tall, s).unwrap().smooth(&tall, &SerialComm, &mut a).unwrap();
    let rb = Smoother::new(&short, s).unwrap().smooth(&short, &SerialComm, &mut b).unwrap();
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
    println!(
        "{:?}: region {} of {} cells, iterations {:?}, {} applications; differs from the whole mesh by {:.1e} of the peak",
        s.scheme,
        ra.cells_solved,
        tall.n_cells(),
        ra.iterations,
        ra.applications,
        worst / peak
    );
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

/// A sheet-flow mesh (the Case 1 slab's cells: 0.4677 mm across, 0.1389 mm high in the bed's 60 layers, 0.54 mm
/// above; periodic in x and z) with a dense bed of random solid fractions up to 0.6 in its lowest 4.4 mm.
fn sheet_flow_bed() -> (MeshGraph, Vec<f64>) {
    let mesh = crate::mesh::graded_box(
        [vec![0.4677e-3; 20], vec![0.1389e-3; 60], vec![0.54e-3; 6]],
        [0.0; 3],
        [true, false, true],
    );
    let mut rnd = uniform(9);
    let phi = mesh.centres().iter().map(|x| if x[1] < 4.4e-3 { 0.6 * rnd() } else { 0.0 }).collect();
    (mesh, phi)
}

/// On a sheet-flow mesh, whose bed cells are 3.4 times flatter than wide (b = 4 d spans 8 of them vertically), the
/// lines through the cells' top and bottom faces take up the stiff direction: each implicit step converges to
/// 1e-4 in at most 6 iterations (Jacobi needed 11 to 15 on the Case 1 slab), and the integral stays exact.
#[test]
fn lines_take_up_the_flat_cells_stiff_direction() {
    let (mesh, mut phi) = sheet_flow_bed();
    let before = total(&mesh, &phi);
    let s = Smoothing::isotropic(4.0 * 0.27e-3, 6, 1e-4);
    let report = Smoother::new(&mesh, &s).unwrap().smooth(&mesh, &SerialComm, &mut phi).unwrap();
    println!("iterations per step {:?}", report.iterations);
    assert!(report.iterations.iter().all(|&i| (1..=6).contains(&i)), "{:?}", report.iterations);
    assert!((total(&mesh, &phi) - before).abs() < 1e-12 * before);
}

/// e^(−alpha) I_k(alpha) by Miller's recurrence against values computed to 40 digits (mpmath's besseli), and the
/// identity e^(−alpha) (I_0 + 2 sum_k I_k) = 1.
#[test]
#[allow(clippy::excessive_precision)] // the reference's 17 digits, as computed
fn scaled_bessel_functions_match_reference_values() {
    use super::chebyshev::scaled_bessel_i;
    let reference = [
        (0.5, 0, 0.64503527044915007),
        (0.5, 1, 0.1564208031848717),
        (0.5, 2, 0.01935205770966328),
        (0.5, 5, 4.9876055214701639e-6),
        (8.0, 0, 0.14343178185685031),
        (8.0, 1, 0.13414249329269818),
        (8.0, 8, 0.0028291594165316665),
        (8.0, 20, 3.2071519141013333e-10),
        (34.9, 0, 0.067775983779876724),
        (34.9, 10, 0.016003165595143401),
        (34.9, 33, 2.4600222815686994e-8),
        (34.9, 60, 3.3067000540162006e-21),
        (1000.0, 0, 0.012617240455891257),
        (1000.0, 100, 8.5155875815481561e-5),
        (1000.0, 400, 6.0778449190471747e-37),
    ];
    for (alpha, k, value) in reference {
        let ive = scaled_bessel_i(alpha, 400);
        let relative = (ive[k] - value).abs() / value;
        assert!(relative < 1e-13, "alpha {alpha}, k {k}: {} against {value} ({relative:e})", ive[k]);
        let sum = ive[0] + 2.0 * ive[1..].iter().sum::<f64>();
        assert!((sum - 1.0).abs() < 1e-14, "alpha {alpha}: sum {sum}");
    }
}

/// The series is exp(−tau lambda) to its stated error (at most the target) all over [0, lambda_max], exactly 1 at
/// lambda = 0, and its degree is the lowest that gives the target. Degrees at the sheet-flow mesh's
/// alpha = tau lambda_max / 2 = 34.9 (b = 4 d on cells 0.139 mm high) and at b = 8 h on a uniform mesh (96).
#[test]
fn chebyshev_series_is_the_exponential_to_its_error() {
    for (alpha, target, degree) in
        [(34.9, 1e-7, 33), (34.9, 1e-4, 24), (96.0, 1e-7, 54), (8.0, 1e-7, 17), (0.01, 1e-7, 2)]
    {
        let (tau, lambda_max) = (alpha * 2e-3, 1e3);
        let s = Series::new(tau, lambda_max, target).unwrap();
        assert_eq!(s.kernel(0.0), 1.0);
        let worst = (0..=4000)
            .map(|i| {
                let lambda = lambda_max * i as f64 / 4000.0;
                (s.kernel(lambda) - (-tau * lambda).exp()).abs()
            })
            .fold(0.0, f64::max);
        println!("alpha {alpha}, target {target:e}: degree {}, error {worst:.2e} (bound {:.2e})", s.degree(), s.error);
        assert!(worst <= s.error * (1.0 + 1e-6) + 1e-15 && s.error <= target, "{worst:e}, {:e}", s.error);
        assert_eq!(s.degree(), degree, "alpha {alpha}, target {target:e}");
        // one degree fewer would not do: it leaves 4 sum_(k >= m) e^(−alpha) I_k(alpha)
        let ive = super::chebyshev::scaled_bessel_i(alpha, 400);
        assert!(4.0 * ive[degree as usize..].iter().sum::<f64>() > target);
    }
    assert!(Series::new(1.0, 1e7, 1e-7).is_none(), "degree above MAX_DEGREE");
}

/// b = 8h on a uniform mesh (the backward-Euler figures' case): the Chebyshev series at the default tolerance is
/// within 1% (L2) of the Gaussian (goal: 5%; 6 backward-Euler steps: 18%), the distance of the exact kernel on
/// this mesh (closed form, `exact_box_kernel`) to 1e-5, with the Gaussian's second-moment width b.
#[test]
fn chebyshev_is_the_exact_kernel_on_a_uniform_mesh() {
    let (n, h) = (48, 1.0);
    let b = 8.0 * h;
    let s = Smoothing::chebyshev(b, 1e-4);
    let f = fit(n, h, &s);
    let exact = exact_box_kernel([n; 3], [h; 3], [true; 3], [n / 2; 3], b * b / 4.0);
    let e = gaussian_fit([n; 3], [h; 3], [true; 3], [n / 2; 3], b, &exact);
    let mesh = structured_box([n; 3], h, [0.0; 3], [true; 3]);
    let mut smoother = Smoother::new(&mesh, &s).unwrap();
    let mut phi = vec![0.0; mesh.n_cells()];
    let centre = (n / 2) * (1 + n + n * n);
    phi[centre] = 1.0;
    let report = smoother.smooth(&mesh, &SerialComm, &mut phi).unwrap();
    let from_exact = relative_l2(&phi, &exact);
    println!(
        "b = 8h, Chebyshev: degree {}, L2 distance {:.4} (exact kernel {:.4}; from it {from_exact:.1e}), peak {:.3} x \
         Gaussian, second-moment width {:.5} b, {} applications, {} reductions",
        smoother.chebyshev_degree().unwrap(),
        f.l2,
        e.l2,
        f.peak_ratio,
        f.moment_width / b,
        report.applications,
        report.reductions
    );
    assert!(f.l2 < 0.01, "L2 {}", f.l2);
    assert!((f.l2 - e.l2).abs() < 1e-5 && from_exact < 1e-5, "{} against {}", f.l2, e.l2);
    assert!((f.moment_width / b - 1.0).abs() < 1e-3, "{}", f.moment_width / b);
    assert_eq!(report.applications, 54);
    assert_eq!(report.reductions, 0);
}

fn relative_l2(a: &[f64], reference: &[f64]) -> f64 {
    let d: f64 = a.iter().zip(reference).map(|(x, y)| (x - y) * (x - y)).sum();
    (d / reference.iter().map(|y| y * y).sum::<f64>()).sqrt()
}

/// The sheet-flow mesh's bed cells (0.4677 x 0.1389 x 0.54 mm, 3.4 times flatter than wide) at b = 4 d: the exact
/// diffusion kernel on this mesh (closed form, `exact_box_kernel`, checked against 400 backward-Euler steps) is
/// 8.9% (L2) from the Gaussian, the mesh's own floor; the Chebyshev series at the default tolerance is within 1.1
/// times that (it is the exact kernel to 1e-5), where 6 backward-Euler steps are 28% from the Gaussian.
#[test]
fn chebyshev_reaches_the_sheet_flow_mesh_floor() {
    let (n, h, periodic) = ([24, 64, 20], [0.4677e-3, 0.1389e-3, 0.54e-3], [true, false, true]);
    let from = [12, 32, 10];
    let b = 4.0 * 0.27e-3;
    let mesh = crate::mesh::graded_box([vec![h[0]; n[0]], vec![h[1]; n[1]], vec![h[2]; n[2]]], [0.0; 3], periodic);
    let source = from[0] + n[0] * (from[1] + n[1] * from[2]);
    let smoothed = |s: &Smoothing| -> (Vec<f64>, SmoothingReport) {
        let mut phi = vec![0.0; mesh.n_cells()];
        phi[source] = 1.0 / mesh.volumes()[source];
        let report = Smoother::new(&mesh, s).unwrap().smooth(&mesh, &SerialComm, &mut phi).unwrap();
        (phi, report)
    };
    let exact = exact_box_kernel(n, h, periodic, from, b * b / 4.0);
    let of = |phi: &[f64]| gaussian_fit(n, h, periodic, from, b, phi);
    let floor = of(&exact).l2;
    let (cheb, cheb_report) = smoothed(&Smoothing::chebyshev(b, 1e-4));
    let (euler, euler_report) = smoothed(&Smoothing::isotropic(b, 6, 1e-4));
    let (fine, _) = smoothed(&Smoothing::isotropic(b, 400, 1e-10));
    let (c, e, f) = (of(&cheb), of(&euler), of(&fine));
    println!(
        "sheet-flow mesh, b = 4d: exact kernel {floor:.4} from the Gaussian; Chebyshev {:.4} ({:.3} x the exact's; \
         {} applications, {} reductions), 6 Euler steps {:.4} ({} applications, {} reductions, iterations {:?}), \
         400 Euler steps {:.4}; Chebyshev from the exact kernel {:.1e}, 400 Euler steps from it {:.1e}",
        c.l2,
        c.l2 / floor,
        cheb_report.applications,
        cheb_report.reductions,
        e.l2,
        euler_report.applications,
        euler_report.reductions,
        euler_report.iterations,
        f.l2,
        relative_l2(&cheb, &exact),
        relative_l2(&fine, &exact),
    );
    assert!((floor - 0.0886).abs() < 0.002, "exact kernel {floor}");
    assert!(c.l2 <= 1.1 * floor, "Chebyshev {} against the floor {floor}", c.l2);
    assert!(relative_l2(&cheb, &exact) < 1e-5);
    // the independent exact kernel, against backward Euler's limit (first order in the step: 1/400 of the way)
    assert!(relative_l2(&fine, &exact) < 0.005, "{}", relative_l2(&fine, &exact));
    assert!((e.l2 - 0.28).abs() < 0.02, "6 Euler steps {}", e.l2);
    assert_eq!(cheb_report.applications, 33);
}

/// The Chebyshev series is self-adjoint to round-off, on a region as on the mesh: sum V phi (S g) = sum V (S phi) g
/// for the deposits phi and a field g smoothed alongside them on their region.
#[test]
fn chebyshev_is_self_adjoint_on_its_region() {
    let h = 1e-3;
    let mesh = structured_box([40, 60, 12], h, [0.0; 3], [true, false, true]);
    let mut rnd = uniform(21);
    let phi0: Vec<f64> = mesh.centres().iter().map(|c| if c[1] < 4.0 * h { rnd() } else { 0.0 }).collect();
    let g0: Vec<f64> = mesh.centres().iter().map(|c| (c[0] / h).sin() + c[1] / h + rnd()).collect();
    let (mut phi, mut g) = (phi0.clone(), g0.clone());
    let report = Smoother::new(&mesh, &Smoothing::chebyshev(3.0 * h, 1e-4))
        .unwrap()
        .smooth_alongside(&mesh, &SerialComm, &mut [&mut phi], &mut [&mut g])
        .unwrap();
    assert!(report.cells_solved < mesh.n_cells(), "a region ({} cells)", report.cells_solved);
    let dot = |a: &[f64], b: &[f64]| -> f64 { mesh.volumes().iter().zip(a).zip(b).map(|((v, x), y)| v * x * y).sum() };
    let (left, right) = (dot(&phi0, &g), dot(&phi, &g0));
    println!("sum V phi (S g) = {left:e}, sum V (S phi) g = {right:e}, relative {:.1e}", (left - right) / right);
    assert!((left - right).abs() <= 1e-13 * right.abs());
}

/// A dense bed on the sheet-flow mesh (solid fraction up to 0.6 in the lowest 4.4 mm), smoothed by the Chebyshev
/// series at the default tolerance: no value is below the bound −1e-4 times the largest deposit, far less than
/// the coupling's noise (100 times the tolerance of the largest smoothed value), so `fluid_fraction` takes it; the
/// integral is kept to round-off.
#[test]
fn chebyshev_keeps_a_dense_bed_within_the_fluid_fractions_noise() {
    let (mesh, mut phi) = sheet_flow_bed();
    let (before, largest_in) = (total(&mesh, &phi), phi.iter().cloned().fold(0.0, f64::max));
    let tolerance = 1e-4;
    let report = Smoother::new(&mesh, &Smoothing::chebyshev(4.0 * 0.27e-3, tolerance))
        .unwrap()
        .smooth(&mesh, &SerialComm, &mut phi)
        .unwrap();
    let min = phi.iter().cloned().fold(f64::MAX, f64::min);
    let largest = phi.iter().cloned().fold(0.0, f64::max);
    let noise = 100.0 * tolerance * largest;
    println!(
        "dense bed: minimum {min:e}, bound {:e}, noise {noise:e}; {} applications, integral {:.1e}",
        -tolerance * largest_in,
        report.applications,
        (total(&mesh, &phi) - before) / before
    );
    assert!(min >= -tolerance * largest_in && tolerance * largest_in < noise);
    let mut eps_f = vec![0.0; mesh.n_cells()];
    fluid_fraction(&phi, 0.64, noise, &mut eps_f).unwrap();
    assert!((total(&mesh, &phi) - before).abs() < 1e-12 * before);
}

/// The Chebyshev scheme keeps no state between smoothings: a smoother that has smoothed another field smooths as
/// a new one, to the bit, and has no layers to carry over a restart.
#[test]
fn chebyshev_keeps_no_state() {
    let h = 0.4676e-3;
    let s = Smoothing::chebyshev(4.0 * 0.27e-3, 1e-4);
    let mesh = structured_box([24, 60, 16], h, [0.0; 3], [true, false, true]);
    let bed = |seed: u64, height: f64| -> Vec<f64> {
        let mut rnd = uniform(seed);
        mesh.centres().iter().map(|x| if x[1] < height * h { rnd() } else { 0.0 }).collect()
    };
    let mut going_on = Smoother::new(&mesh, &s).unwrap();
    going_on.smooth(&mesh, &SerialComm, &mut bed(1, 14.0)).unwrap();
    assert_eq!(going_on.layers_needed(), None);
    let mut fresh = Smoother::new(&mesh, &s).unwrap();
    fresh.resume_layers(Some(3));
    let (mut a, mut b) = (bed(2, 10.0), bed(2, 10.0));
    let ra = going_on.smooth(&mesh, &SerialComm, &mut a).unwrap();
    let rb = fresh.smooth(&mesh, &SerialComm, &mut b).unwrap();
    assert!(ra.cells_solved < mesh.n_cells());
    assert_eq!(ra, rb);
    assert_eq!(a, b);
}

/// A bandwidth whose series would need more than MAX_DEGREE is an error naming diffusionScheme, before any
/// smoothing.
#[test]
fn chebyshev_names_a_bandwidth_beyond_its_degree() {
    let mesh = structured_box([8, 8, 8], 1e-4, [0.0; 3], [false; 3]);
    let e = Smoother::new(&mesh, &Smoothing::chebyshev(0.1, 1e-4)).err().unwrap().to_string();
    assert!(e.contains("entry 'diffusionScheme'") && e.contains("use Euler"), "{e}");
    assert!(Smoother::new(&mesh, &Smoothing::chebyshev(1e-3, 1e-4)).is_ok());
}
