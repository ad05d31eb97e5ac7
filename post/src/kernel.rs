//! Gaussian-kernel averaging of particle quantities onto a vertical grid (the paper's appendix, Eqs. A.1–A.2).
//!
//! Each grain i carries the kernel h_i(x) = exp(−|x − x_i|^2 / b^2) / (b^2 π)^(3/2). On a grid of one cell in x
//! and z (horizontal averages) the kernel integrated over a horizontal slab of area A is the 1-D Gaussian
//! exp(−(y − y_i)^2 / b^2) / (b sqrt(π)) / A. Each cell takes the kernel's integral over its height (erf
//! differences), so nothing is lost between cells, and the kernel is mirrored at the bottom (an image at
//! 2 y_0 − y_i): every grain's weight above the bottom is exactly one, and the profile of the number density
//! integrates to the grain count, apart from what reaches beyond the top of the grid.

/// A vertical grid of `cells` cells of height `h` (m) from `bottom` (m), over a horizontal area `area` (m^2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub bottom: f64,
    pub h: f64,
    pub cells: usize,
    pub area: f64,
}

impl Grid {
    /// Height of the centre of cell k (m).
    pub fn centre(&self, k: usize) -> f64 {
        self.bottom + (k as f64 + 0.5) * self.h
    }
}

/// Fraction of a 1-D Gaussian of bandwidth `b` about `y` (mirrored at `bottom`) that falls in [lo, hi].
fn mass_between(y: f64, b: f64, bottom: f64, lo: f64, hi: f64) -> f64 {
    let part = |c: f64| 0.5 * (libm::erf((hi - c) / b) - libm::erf((lo - c) / b));
    part(y) + part(2.0 * bottom - y)
}

/// Kernel weights of each grain over the cells: `w[i][k]` is grain i's share in cell k (sums to 1 per grain
/// when the grid reaches 3b or more above it).
fn weights(grid: &Grid, b: f64, y: &[f64]) -> Vec<Vec<f64>> {
    y.iter()
        .map(|&yi| {
            (0..grid.cells)
                .map(|k| {
                    let lo = grid.bottom + k as f64 * grid.h;
                    mass_between(yi, b, grid.bottom, lo, lo + grid.h)
                })
                .collect()
        })
        .collect()
}

/// Kernel profiles on `grid` with bandwidth `b` (m) of grains at heights `y` (m) with volumes `volume` (m^3):
/// the number density n (1/m^3), the solid fraction (Σ V_i h_i), and the kernel-weighted mean of each quantity in
/// `values` (Σ Z_i h_i / Σ h_i; NaN where no grain reaches).
pub struct Profiles {
    pub number_density: Vec<f64>,
    pub solid_fraction: Vec<f64>,
    pub means: Vec<Vec<f64>>,
}

pub fn profiles(grid: &Grid, b: f64, y: &[f64], volume: &[f64], values: &[&[f64]]) -> Profiles {
    let w = weights(grid, b, y);
    let cell_volume = grid.h * grid.area;
    let mut n = vec![0.0; grid.cells];
    let mut phi = vec![0.0; grid.cells];
    let mut sums = vec![vec![0.0; grid.cells]; values.len()];
    for (i, wi) in w.iter().enumerate() {
        for k in 0..grid.cells {
            n[k] += wi[k];
            phi[k] += wi[k] * volume[i];
            for (q, z) in values.iter().enumerate() {
                sums[q][k] += wi[k] * z[i];
            }
        }
    }
    let means = sums
        .into_iter()
        .map(|s| s.iter().zip(&n).map(|(s, n)| if *n > 1e-12 { s / n } else { f64::NAN }).collect())
        .collect();
    Profiles {
        number_density: n.iter().map(|c| c / cell_volume).collect(),
        solid_fraction: phi.iter().map(|c| c / cell_volume).collect(),
        means,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirrored_kernel_conserves_the_count_even_at_the_bottom() {
        let grid = Grid { bottom: 0.0, h: 1.0, cells: 30, area: 2.0 };
        // grains on the bottom itself and just above it: without the mirror half of their weight would leak
        let y = [0.0, 0.3, 1.7, 5.0, 11.9];
        let volume = [0.1; 5];
        let p = profiles(&grid, 4.0, &y, &volume, &[&[1.0, 2.0, 3.0, 4.0, 5.0]]);
        let count: f64 = p.number_density.iter().map(|n| n * grid.h * grid.area).sum();
        assert!((count - 5.0).abs() < 1e-9, "{count}");
        let solid: f64 = p.solid_fraction.iter().map(|s| s * grid.h * grid.area).sum();
        assert!((solid - 0.5).abs() < 1e-10, "{solid}");
        // a constant quantity averages to itself
        let q = profiles(&grid, 4.0, &y, &volume, &[&[0.6; 5]]);
        assert!(q.means[0].iter().all(|m| (m - 0.6).abs() < 1e-12));
    }

    #[test]
    fn one_grain_far_from_the_bottom_gives_the_gaussian_cell_integrals() {
        let grid = Grid { bottom: 0.0, h: 0.5, cells: 80, area: 1.0 };
        let (y, b) = (20.0, 2.0);
        let p = profiles(&grid, b, &[y], &[1.0], &[]);
        for k in 0..grid.cells {
            let (lo, hi) = (k as f64 * 0.5, k as f64 * 0.5 + 0.5);
            let exact = 0.5 * (libm::erf((hi - y) / b) - libm::erf((lo - y) / b)) / 0.5;
            assert!((p.number_density[k] - exact).abs() < 1e-15);
        }
    }
}
