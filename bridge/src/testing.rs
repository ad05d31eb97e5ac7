//! Deterministic pseudo-random numbers for the tests and benchmarks (splitmix64), so that they need no crate
//! and scripts/bench-smoothing can rebuild the benchmark's field in Python; and the smoothing kernels' yardsticks
//! on a box (the Gaussian, the exact diffusion kernel), for the tests and the benchmark that report them.

/// A sequence of numbers in [0, 1) from `seed` (splitmix64, 53 bits per number).
pub fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed;
    move || {
        s = s.wrapping_add(0x9E3779B97F4A7C15);
        let mut z = s;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58476D1CE4E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D049BB133111EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// How a smoothed single deposit compares with the Gaussian kernel exp(−r^2 / b^2) / (pi^(3/2) b^3).
#[derive(Clone, Copy, Debug)]
pub struct KernelFit {
    /// the L2 distance from the Gaussian at the cell centres, relative to the Gaussian's norm (volume-weighted)
    pub l2: f64,
    /// the value in the deposit's cell over the Gaussian's peak
    pub peak_ratio: f64,
    /// sqrt(2/3 <r^2>), which is b for the Gaussian
    pub moment_width: f64,
}

/// A box of n[d] cells of width h[d] along each axis (as `mesh::graded_box` with uniform widths), periodic along
/// the axes `periodic`: the distance vector from the centre of cell `from` (i, j, k) to each cell's centre
/// (the nearest image across periodic sides), cell (i, j, k) at index i + n0 (j + n1 k).
fn box_offsets(n: [usize; 3], h: [f64; 3], periodic: [bool; 3], from: [usize; 3]) -> Vec<[f64; 3]> {
    let axis = |d: usize| -> Vec<f64> {
        (0..n[d])
            .map(|i| {
                let dx = (i as f64 - from[d] as f64).abs() * h[d];
                if periodic[d] {
                    dx.min(n[d] as f64 * h[d] - dx)
                } else {
                    dx
                }
            })
            .collect()
    };
    by_cell(&axis(0), &axis(1), &axis(2), |dx, dy, dz| [dx, dy, dz])
}

/// `f(x_i, y_j, z_k)` for every cell (i, j, k) of a box, at index i + n0 (j + n1 k), from the three axes' values.
fn by_cell<T>(x: &[f64], y: &[f64], z: &[f64], f: impl Fn(f64, f64, f64) -> T) -> Vec<T> {
    z.iter()
        .flat_map(|&c| y.iter().flat_map(move |&b| x.iter().map(move |&a| (a, b, c))))
        .map(|(a, b, c)| f(a, b, c))
        .collect()
}

/// `phi`, the smoothing of one unit deposited in cell `from` of the box (see `box_offsets`), against the Gaussian
/// of bandwidth `b` centred on that cell's centre.
pub fn gaussian_fit(
    n: [usize; 3],
    h: [f64; 3],
    periodic: [bool; 3],
    from: [usize; 3],
    b: f64,
    phi: &[f64],
) -> KernelFit {
    let volume = h[0] * h[1] * h[2];
    let norm = 1.0 / (std::f64::consts::PI.powf(1.5) * b * b * b);
    let (mut diff2, mut ref2, mut m2) = (0.0, 0.0, 0.0);
    for (o, p) in box_offsets(n, h, periodic, from).iter().zip(phi) {
        let r2 = o[0] * o[0] + o[1] * o[1] + o[2] * o[2];
        let g = norm * (-r2 / (b * b)).exp();
        diff2 += (p - g) * (p - g);
        ref2 += g * g;
        m2 += r2 * p * volume;
    }
    let centre = from[0] + n[0] * (from[1] + n[1] * from[2]);
    KernelFit { l2: (diff2 / ref2).sqrt(), peak_ratio: phi[centre] / norm, moment_width: (2.0 / 3.0 * m2).sqrt() }
}

/// The exact diffusion kernel on the box (see `box_offsets`; walls zero-flux), exp(−tau A) of one unit deposited
/// in cell `from`, A the mesh's operator (faces' a_f = |S_f| / |d|) with the unit tensor: independent of the
/// smoothing's code, as the product of the three axes' one-dimensional kernels, each by the eigenvectors of its
/// operator (1 / h^2) (2 u_i − u_(i−1) − u_(i+1)): Fourier modes, eigenvalues (4 / h^2) sin^2(pi k / n), on a
/// periodic axis; cos(pi k (i + 1/2) / n), eigenvalues (4 / h^2) sin^2(pi k / (2 n)), between walls.
pub fn exact_box_kernel(n: [usize; 3], h: [f64; 3], periodic: [bool; 3], from: [usize; 3], tau: f64) -> Vec<f64> {
    use std::f64::consts::PI;
    let axis = |d: usize| -> Vec<f64> {
        let (n, h, c) = (n[d], h[d], from[d] as f64);
        (0..n)
            .map(|i| {
                let i = i as f64;
                let nf = n as f64;
                let sum: f64 = (0..n)
                    .map(|k| {
                        let k = k as f64;
                        if periodic[d] {
                            let lambda = 4.0 / (h * h) * (PI * k / nf).sin().powi(2);
                            (-tau * lambda).exp() * (2.0 * PI * k * (i - c) / nf).cos() / nf
                        } else {
                            let lambda = 4.0 / (h * h) * (PI * k / (2.0 * nf)).sin().powi(2);
                            let weight = if k == 0.0 { 1.0 / nf } else { 2.0 / nf };
                            (-tau * lambda).exp()
                                * weight
                                * (PI * k * (i + 0.5) / nf).cos()
                                * (PI * k * (c + 0.5) / nf).cos()
                        }
                    })
                    .sum();
                sum / h
            })
            .collect()
    };
    by_cell(&axis(0), &axis(1), &axis(2), |kx, ky, kz| kx * ky * kz)
}
