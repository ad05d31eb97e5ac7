//! The Chebyshev scheme of the smoothing: the exact diffusion kernel exp(−tau A), A = V^(−1) L, applied as a
//! Chebyshev polynomial of A.
//!
//! With lambda_max the Gershgorin bound max_i 2 sum_f a_f / V_i of A's spectrum (all ranks' cells), the walk
//! W = I − (2 / lambda_max) A is a stochastic matrix (non-negative, rows summing to 1) whose spectrum lies in
//! [−1, 1], and exp(−tau lambda) = e^(−alpha) e^(alpha w) = e^(−alpha) [I_0(alpha) + 2 sum_k I_k(alpha) T_k(w)],
//! w = 1 − 2 lambda / lambda_max, alpha = tau lambda_max / 2. The series is cut at the degree m where what it
//! leaves, 2 sum_(k > m) 2 e^(−alpha) I_k(alpha), is below the target error; its constant term is then set so that
//! p(lambda = 0) = 1. It is applied as p(A) phi = phi − (2 / lambda_max) V^(−1) L h(W) phi, h = (1 − p) / (1 − w)
//! (a polynomial of degree m − 1, by Clenshaw's recurrence), and the last step is the flux-form update of the
//! implicit scheme: every face's flux enters its two cells with opposite signs, so that sum_i V_i phi_i is kept to
//! round-off whatever the series' error. m applications of the operator in all, each one halo exchange and no
//! global reduction.
//!
//! A degree-m polynomial moves a deposit exactly m face layers: a region of m layers around the deposits, with
//! zero flux at its border, gives the whole mesh's result (see [`Smoother`](super::Smoother)).
//!
//! Positivity: exp(−tau A) is non-negative (−A has non-negative off-diagonal entries) and p(A) differs from it by
//! at most the truncation error err in the V-norm (A is self-adjoint in sum V u v), so a non-negative field's
//! smoothed value in cell i is at least −err ||phi||_V / sqrt(V_i) >= −err sqrt(V_total / V_min) max phi. The
//! target error is chosen so that this is at least −tolerance × max phi ([`target_error`]).

use super::operator::Operator;
use super::solve::{
    deinterleave, exchange, flux_update, for_fields, interleave, HaloBuffers, Work, MAX_FIELDS_TOGETHER,
};
use super::SmoothingReport;
use crate::mesh::MeshGraph;
use crate::parallel::Comm;

/// Highest degree of the series (operator applications of one smoothing). The degree grows as b / h: about 33 at
/// b = 4 d on the sheet-flow meshes (b = 7.8 of their flattest cells' heights), 54 at b = 8 h on a uniform mesh;
/// 1000 is reached near b = 110 h, where a smoothing costs 30 times the sheet-flow meshes' and `Euler` may be
/// cheaper.
pub const MAX_DEGREE: u32 = 1000;

/// e^(−alpha) I_k(alpha), the exponentially scaled modified Bessel functions of the first kind, for k = 0..=n
/// (alpha > 0), by Miller's backward recurrence I_(k−1) = I_(k+1) + (2 k / alpha) I_k from far enough above n that
/// the start's error is below round-off, normalised by e^alpha = I_0 + 2 sum_(k >= 1) I_k.
pub(super) fn scaled_bessel_i(alpha: f64, n: usize) -> Vec<f64> {
    assert!(alpha > 0.0 && alpha.is_finite(), "scaled_bessel_i: alpha = {alpha}");
    // I_k / I_0 falls as exp(−k^2 / (2 alpha)) for large alpha, as (alpha / 2)^k / k! for small.
    let start = n + 30 + (10.0 * alpha.sqrt()) as usize;
    let mut out = vec![0.0; n + 1];
    let (mut above, mut here) = (0.0f64, 1e-280f64);
    let mut sum = 0.0; // of the values at k >= 1
    for k in (1..=start).rev() {
        if k <= n {
            out[k] = here;
        }
        sum += here;
        let below = here * (2.0 * k as f64 / alpha) + above;
        above = here;
        here = below;
        if here > 1e250 {
            const SHRINK: f64 = 1e-250;
            here *= SHRINK;
            above *= SHRINK;
            sum *= SHRINK;
            out[k.min(n + 1)..].iter_mut().for_each(|v| *v *= SHRINK);
        }
    }
    out[0] = here;
    let norm = here + 2.0 * sum;
    out.iter_mut().for_each(|v| *v /= norm);
    out
}

/// The Chebyshev series of one smoothing: exp(−tau lambda) on [0, lambda_max] to a known error.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Series {
    /// 2 / lambda_max, W = I − scale A
    pub(super) scale: f64,
    /// a_k of p(w) = sum_k a_k T_k(w), k = 0..=m, a_0 set so that p(1) = 1 (lambda = 0)
    pub(super) a: Vec<f64>,
    /// d_k of h(w) = (1 − p(w)) / (1 − w) = sum_k d_k T_k(w), k = 0..m − 1
    pub(super) h: Vec<f64>,
    /// the largest |p − exp(−tau lambda)| on [0, lambda_max]: 2 sum_(k > m) a_k, the series' tail and the
    /// constant term's change
    pub(super) error: f64,
}

impl Series {
    /// The series of exp(−tau lambda) on [0, lambda_max] whose error is at most `target` (the lowest degree that
    /// gives it, at least 1); None if that needs more than MAX_DEGREE.
    pub(super) fn new(tau: f64, lambda_max: f64, target: f64) -> Option<Series> {
        assert!(tau > 0.0 && lambda_max > 0.0 && target > 0.0);
        let alpha = 0.5 * tau * lambda_max;
        // The tail beyond m is about erfc(m / sqrt(2 alpha)): a degree below 4 sqrt(alpha) leaves more than 1e-4.
        if 4.0 * alpha.sqrt() > MAX_DEGREE as f64 {
            return None;
        }
        let n = 30 + (10.0 * alpha.sqrt()) as usize;
        let ive = scaled_bessel_i(alpha, n);
        // tail[k] = sum_(j >= k) e^(−alpha) I_j(alpha), summed from the smallest
        let mut tail = vec![0.0; n + 2];
        for k in (0..=n).rev() {
            tail[k] = tail[k + 1] + ive[k];
        }
        let m = (1..=n).find(|&m| 4.0 * tail[m + 1] <= target)?;
        if m > MAX_DEGREE as usize {
            return None;
        }
        let mut a: Vec<f64> = (0..=m).map(|k| 2.0 * ive[k]).collect();
        a[0] = 1.0 - a[1..].iter().sum::<f64>();
        // (1 − w) h = 1 − p: the coefficient of T_j on the left is d_j − (d_(j−1) + d_(j+1)) / 2 for j >= 2 and
        // d_1 − d_0 − d_2 / 2 for j = 1, on the right −a_j; solved from the top (j = 0 holds as p(1) = 1).
        let mut h = vec![0.0; m + 2];
        h[m - 1] = 2.0 * a[m];
        for j in (2..m).rev() {
            h[j - 1] = 2.0 * (h[j] + a[j]) - h[j + 1];
        }
        if m >= 2 {
            h[0] = h[1] - 0.5 * h[2] + a[1];
        } else {
            h[0] = a[1];
        }
        h.truncate(m);
        Some(Series { scale: 2.0 / lambda_max, a, h, error: 4.0 * tail[m + 1] })
    }

    /// The degree m: the operator applications of one smoothing.
    pub(super) fn degree(&self) -> u32 {
        self.h.len() as u32
    }

    /// p(lambda) as the smoothing applies it, 1 − scale lambda h(1 − scale lambda).
    #[cfg(test)]
    pub(super) fn kernel(&self, lambda: f64) -> f64 {
        let w = 1.0 - self.scale * lambda;
        let (mut b1, mut b2) = (0.0, 0.0);
        for &d in self.h.iter().skip(1).rev() {
            (b1, b2) = (d + 2.0 * w * b1 - b2, b1);
        }
        1.0 - self.scale * lambda * (self.h[0] + w * b1 - b2)
    }
}

/// The error the series is cut at: `tolerance` times the smaller of 1e-3 and sqrt(V_min / V_total) (all ranks'
/// cells), so that a non-negative field smooths to values of at least −tolerance max phi (module doc); never below
/// 1e-15, round-off.
pub(super) fn target_error(tolerance: f64, total_volume: f64, min_volume: f64) -> f64 {
    (tolerance * (1e-3f64).min((min_volume / total_volume).sqrt())).max(1e-15)
}

/// The Gershgorin bound of A = V^(−1) L on this rank's cells, max_i 2 sum_f a_f / V_i over each cell's faces
/// (processor faces included), from the faces' coefficients `a` (between this rank's cells) and `a_proc`.
pub(super) fn gershgorin(mesh: &MeshGraph, a: &[f64], a_proc: &[f64]) -> f64 {
    let mut row = vec![0.0; mesh.n_cells()];
    for (f, a) in mesh.faces().iter().zip(a) {
        row[f.owner as usize] += a;
        row[f.neighbour as usize] += a;
    }
    let proc = mesh.processor_patches().iter().flat_map(|p| p.faces.iter().map(|f| f.cell));
    for (c, a) in proc.zip(a_proc) {
        row[c as usize] += a;
    }
    row.iter().zip(mesh.volumes()).map(|(r, v)| 2.0 * r / v).fold(0.0, f64::max)
}

/// The series applied to each of the fields `solved` (their values on the operator's cells, whose faces carry
/// (2 / lambda_max) a_f), at most MAX_FIELDS_TOGETHER of them at once.
pub(super) fn series_steps(
    op: &Operator,
    w: &mut Work,
    mesh: &MeshGraph,
    comm: &dyn Comm,
    series: &Series,
    solved: &mut [Vec<f64>],
) -> SmoothingReport {
    let mut report = SmoothingReport { cells_solved: op.n(), ..SmoothingReport::default() };
    for together in solved.chunks_mut(MAX_FIELDS_TOGETHER) {
        interleave(together, &mut w.region_phi);
        for_fields!(together.len(), apply(op, w, mesh, comm, &series.h));
        deinterleave(&w.region_phi, together);
        report.applications += series.degree();
    }
    report
}

/// phi = p(A) phi for the K interleaved fields of `w.region_phi`: x = h(W) phi by Clenshaw's recurrence
/// b_k = d_k phi + 2 W b_(k+1) − b_(k+2), x = d_0 phi + W b_1 − b_2 (one vector fewer than the forward
/// recurrence T_(k+1) = 2 W T_k − T_(k−1) and its sum), then phi −= scale V^(−1) L x in flux form.
fn apply<const K: usize>(op: &Operator, w: &mut Work, mesh: &MeshGraph, comm: &dyn Comm, h: &[f64]) {
    let n = op.n();
    let m = h.len();
    {
        let Work { x, p: other, halo, region_phi, .. } = &mut *w;
        for v in [&mut *x, &mut *other] {
            v.clear();
            v.resize(n * K, 0.0);
        }
        // b1 = b_(m−1) = d_(m−1) phi, b2 = b_m = 0
        let phi = region_phi.as_chunks::<K>().0;
        let (mut b1, mut b2) = (other, x);
        for (b, p) in b1.as_chunks_mut::<K>().0.iter_mut().zip(phi) {
            *b = p.map(|v| h[m - 1] * v);
        }
        if m >= 2 {
            for &d in h[1..m - 1].iter().rev() {
                walk_step::<K>(op, halo, mesh, comm, d, 2.0, phi, b1, b2);
                std::mem::swap(&mut b1, &mut b2);
            }
            walk_step::<K>(op, halo, mesh, comm, h[0], 1.0, phi, b1, b2);
        }
    }
    // x is in b2, which is w.x after an even number of swaps; for m = 1 it is b1, w.p
    if m == 1 || (m - 2) % 2 == 1 {
        std::mem::swap(&mut w.x, &mut w.p);
    }
    flux_update::<K>(op, w, mesh, comm);
}

/// out = d phi + c W b1 − out, one application of the walk W = I − scale A: each cell gathers from its faces
/// (the operator's rows), then from its processor faces.
#[allow(clippy::too_many_arguments)]
fn walk_step<const K: usize>(
    op: &Operator,
    halo: &mut HaloBuffers,
    mesh: &MeshGraph,
    comm: &dyn Comm,
    d: f64,
    c: f64,
    phi: &[[f64; K]],
    b1: &[f64],
    out: &mut [f64],
) {
    exchange::<K>(op, mesh, comm, b1, halo);
    let (b1, out) = (b1.as_chunks::<K>().0, out.as_chunks_mut::<K>().0);
    let rows = &op.rows;
    for (i, ((o, p), &stay)) in out.iter_mut().zip(phi).zip(&rows.stay).enumerate() {
        let mut s = b1[i].map(|v| stay * v);
        let (start, end) = (rows.start[i] as usize, rows.start[i + 1] as usize);
        for (&nb, &wt) in rows.cell[start..end].iter().zip(&rows.weight[start..end]) {
            let bn = &b1[nb as usize];
            for j in 0..K {
                s[j] += wt * bn[j];
            }
        }
        for j in 0..K {
            o[j] = d * p[j] + c * s[j] - o[j];
        }
    }
    for ((&cell, &wt), remote) in op.proc_cell.iter().zip(&rows.proc_weight).zip(halo.recv.as_chunks::<K>().0) {
        let o = &mut out[cell as usize];
        for j in 0..K {
            o[j] += c * wt * remote[j];
        }
    }
}
