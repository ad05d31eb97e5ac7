//! Cell fields at particle positions.
//!
//! Two schemes: the value of the particle's cell (SediFoam's default, what PCM deposition mirrors), and a linear
//! reconstruction from the cell centre with the cell's gradient, phi(p) = phi_c + (p − x_c)·grad(phi)_c, exact
//! for linear fields on any mesh. Gradients follow OpenFOAM's convention for a vector field U:
//! grad[i][j] = d U_j / d x_i.

use crate::geom::{Matrix3, Vector3};

/// How cell fields are taken to the particles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// the value of the particle's cell
    Cell,
    /// the cell value corrected by the cell gradient
    CellLinear,
}

/// A vector field at point `p` of a cell with centre `centre`, value `value` and gradient `grad`.
#[inline]
pub fn vector_at(
    scheme: Interpolation,
    value: [f64; 3],
    grad: &[[f64; 3]; 3],
    centre: [f64; 3],
    p: [f64; 3],
) -> Vector3<f64> {
    let value = Vector3::from(value);
    match scheme {
        Interpolation::Cell => value,
        Interpolation::CellLinear => {
            // phi_j = phi_c,j + sum_i dx_i grad[i][j]: the rows of grad are the columns of nalgebra's matrix, which
            // is then grad^T. As the gemv phi <- grad^T dx + phi, the sum accumulates onto phi_c term by term,
            // ((phi_c + dx_x g_x) + dx_y g_y) + dx_z g_z, as the hand-written sum did (phi_c + grad^T dx would add
            // phi_c last, and round differently).
            let dx = Vector3::from(p) - Vector3::from(centre);
            let mut phi = value;
            phi.gemv(1.0, &Matrix3::from(*grad), &dx, 1.0);
            phi
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A linear field U = U0 + x·G is reproduced exactly by the linear scheme, anywhere in the cell.
    #[test]
    fn linear_scheme_is_exact_for_linear_fields() {
        let g = [[0.5, -1.0, 2.0], [3.0, 0.25, -0.5], [0.0, 1.5, 1.0]];
        let u = |x: [f64; 3]| -> [f64; 3] {
            std::array::from_fn(|j| 1.0 + j as f64 + (0..3).map(|i| x[i] * g[i][j]).sum::<f64>())
        };
        let c = [0.2, -0.1, 0.4];
        for p in [[0.25, -0.05, 0.41], [0.1, 0.0, 0.3], c] {
            let got = vector_at(Interpolation::CellLinear, u(c), &g, c, p);
            let want = u(p);
            assert!((0..3).all(|j| (got[j] - want[j]).abs() < 1e-14), "{got:?} vs {want:?}");
        }
        assert_eq!(vector_at(Interpolation::Cell, u(c), &g, c, [9.0; 3]), Vector3::from(u(c)));
    }

    /// For a smooth field, the error of the cell value falls like h and that of the linear scheme like h^2.
    #[test]
    fn orders_of_accuracy() {
        let u = |x: f64| (3.0 * x).sin();
        let du = |x: f64| 3.0 * (3.0 * x).cos();
        let err = |scheme, h: f64| {
            let (c, p) = (0.4, 0.4 + 0.5 * h);
            let mut g = [[0.0; 3]; 3];
            g[0][0] = du(c);
            (vector_at(scheme, [u(c), 0.0, 0.0], &g, [c, 0.0, 0.0], [p, 0.0, 0.0])[0] - u(p)).abs()
        };
        for (scheme, order) in [(Interpolation::Cell, 1.0), (Interpolation::CellLinear, 2.0)] {
            let observed = (err(scheme, 1e-2) / err(scheme, 5e-3)).log2();
            assert!((observed - order).abs() < 0.05, "{scheme:?}: order {observed}");
        }
    }
}
