//! Geometry that every layer shares: 3-vectors and 3x3 tensors (nalgebra's `Vector3<f64>` and `Matrix3<f64>`,
//! re-exported here), axis-aligned boxes, LAMMPS's periodic simulation box, and the volume of a sphere.
//!
//! The records (C ABI, MPI, snapshots) keep `[f64; 3]`; the algebra converts at their edge with
//! `Vector3::from(a)` and `.into()`, which cost nothing (the same three contiguous f64). nalgebra's `dot` and
//! `norm` of 3-vectors sum a_x b_x + a_y b_y + a_z b_z left to right and its `cross` forms the same differences of
//! products, as the hand-written functions they replaced did: results are bit-identical. Its matrix-vector
//! product A x sums (A_i0 x_0 + A_i1 x_1) + A_i2 x_2, column by column.

use std::f64::consts::PI;

pub use nalgebra::{Matrix3, Vector3};

/// Volume of a sphere of diameter d, V_p = pi d^3 / 6 (m^3).
#[inline]
pub fn sphere_volume(d: f64) -> f64 {
    PI * d * d * d / 6.0
}

/// An axis-aligned box, lower and upper corners (m).
pub type Bounds = [[f64; 3]; 2];

/// The bounding box of a set of points; empty (lower > upper) for none.
pub fn bounds_of(points: &[[f64; 3]]) -> Bounds {
    let mut b = [[f64::INFINITY; 3], [f64::NEG_INFINITY; 3]];
    for p in points {
        for d in 0..3 {
            b[0][d] = b[0][d].min(p[d]);
            b[1][d] = b[1][d].max(p[d]);
        }
    }
    b
}

/// LAMMPS's simulation box: its corners (m) and which directions are periodic.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimulationBox {
    pub lo: [f64; 3],
    pub hi: [f64; 3],
    pub periodic: [bool; 3],
}

impl SimulationBox {
    /// A position mapped into the box along its periodic directions. LAMMPS remaps its atoms only when it
    /// rebuilds its neighbour lists, so between rebuilds an atom may sit just outside a periodic box.
    pub fn wrap(&self, mut x: [f64; 3]) -> [f64; 3] {
        for d in 0..3 {
            if self.periodic[d] {
                let length = self.hi[d] - self.lo[d];
                let mut s = (x[d] - self.lo[d]).rem_euclid(length);
                if s >= length {
                    s -= length; // rem_euclid of a tiny negative number rounds to the length itself
                }
                x[d] = self.lo[d] + s;
            }
        }
        x
    }

    /// The shortest vector from `b` to `a` across the periodic directions.
    pub fn minimum_image(&self, a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|d| {
            let mut r = a[d] - b[d];
            if self.periodic[d] {
                let length = self.hi[d] - self.lo[d];
                r -= length * (r / length).round();
            }
            r
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_maps_into_the_box_and_back_to_the_same_image() {
        let b = SimulationBox { lo: [0.0, -1.0, 0.0], hi: [2.0, 1.0, 1.0], periodic: [true, false, true] };
        assert_eq!(b.wrap([2.5, 3.0, -0.25]), [0.5, 3.0, 0.75]);
        let w = b.wrap([-1e-300, 0.0, 0.0]);
        assert!(w[0] >= 0.0 && w[0] < 2.0, "{w:?}");
        let r = b.minimum_image([0.1, 0.0, 0.9], [1.9, 0.5, 0.1]);
        assert!((r[0] - 0.2).abs() < 1e-15 && (r[1] + 0.5).abs() < 1e-15 && (r[2] + 0.2).abs() < 1e-15, "{r:?}");
    }
}
