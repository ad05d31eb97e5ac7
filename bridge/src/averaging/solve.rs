//! The implicit steps of a smoothing: the conjugate-gradient solve of each step, its conservative flux update
//! (the Chebyshev scheme's last step too), and the exchanges across processor faces they need, for up to
//! MAX_FIELDS_TOGETHER interleaved fields.

use super::operator::Operator;
use super::SmoothingReport;
use crate::error::{BridgeError, Result};
use crate::mesh::MeshGraph;
use crate::parallel::Comm;

/// Fields solved together at most: the kernels are compiled for 1 to 8 interleaved fields.
pub(super) const MAX_FIELDS_TOGETHER: usize = 8;

/// `$f::<K>($args)` with K the field count `$k` (1 to MAX_FIELDS_TOGETHER): the kernels take the count as a
/// constant, so that their inner loops over the interleaved fields unroll.
macro_rules! for_fields {
    ($k:expr, $f:ident($($arg:expr),* $(,)?)) => {
        match $k {
            1 => $f::<1>($($arg),*),
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            6 => $f::<6>($($arg),*),
            7 => $f::<7>($($arg),*),
            _ => $f::<8>($($arg),*),
        }
    };
}
pub(super) use for_fields;

/// The smoothing's working vectors, kept by the [`Smoother`](super::Smoother) so that its calls reuse their
/// allocations.
#[derive(Default)]
pub(super) struct Work {
    // The vectors interleave the fields solved together: value j of cell i at k i + j.
    pub(super) x: Vec<f64>,
    r: Vec<f64>,
    z: Vec<f64>,
    pub(super) p: Vec<f64>,
    q: Vec<f64>,
    pub(super) halo: HaloBuffers,
    /// the field on the region, and its cells' distance (in face layers) from the particles
    pub(super) region_phi: Vec<f64>,
    pub(super) layer: Vec<u32>,
}

/// The buffers of the exchanges across processor faces (the halo).
#[derive(Default)]
pub(super) struct HaloBuffers {
    pub(super) send: Vec<f64>,
    /// what the face exchange receives at all of the mesh's processor faces
    pub(super) received: Vec<f64>,
    /// the neighbours' values at the operator's processor faces, K interleaved fields
    pub(super) recv: Vec<f64>,
}

/// What every implicit step of a smoothing shares: the mesh-wide cell count and the volume outside the solved
/// cells (for the residual's normalisation), and the solver's limits.
pub(super) struct Solve {
    pub(super) n_total: f64,
    pub(super) outside_volume: f64,
    pub(super) tolerance: f64,
    pub(super) max_iterations: u32,
}

/// The `steps` backward-Euler steps of each of the fields `solved` (their values on the operator's cells), at most
/// MAX_FIELDS_TOGETHER of them in one solve. The report gives, per step, the iterations of the slowest field and
/// the largest final residual.
pub(super) fn implicit_steps(
    op: &Operator,
    w: &mut Work,
    mesh: &MeshGraph,
    comm: &dyn Comm,
    solve: &Solve,
    steps: u32,
    solved: &mut [Vec<f64>],
) -> Result<SmoothingReport> {
    let m = op.n();
    let mut report = SmoothingReport { cells_solved: m, ..SmoothingReport::default() };
    for together in solved.chunks_mut(MAX_FIELDS_TOGETHER) {
        let k = together.len();
        interleave(together, &mut w.region_phi);
        for step in 0..steps as usize {
            let (it, res) = for_fields!(k, implicit_step(op, w, mesh, comm, solve))?;
            // the initial residual's and each iteration's pass over the operator, and the flux update's; the mean,
            // the initial residual's reduction and two an iteration
            report.applications += it + 2;
            report.reductions += 2 * it + 2;
            if step < report.iterations.len() {
                report.iterations[step] = report.iterations[step].max(it);
                report.residuals[step] = report.residuals[step].max(res);
            } else {
                report.iterations.push(it);
                report.residuals.push(res);
            }
        }
        deinterleave(&w.region_phi, together);
    }
    Ok(report)
}

/// The fields `together` interleaved into `out`: value j of cell i at k i + j.
pub(super) fn interleave(together: &[Vec<f64>], out: &mut Vec<f64>) {
    let k = together.len();
    out.clear();
    out.resize(together.first().map_or(0, |f| f.len()) * k, 0.0);
    for (j, phi) in together.iter().enumerate() {
        for (i, v) in phi.iter().enumerate() {
            out[k * i + j] = *v;
        }
    }
}

/// The interleaved fields of `from` back into `together`.
pub(super) fn deinterleave(from: &[f64], together: &mut [Vec<f64>]) {
    let k = together.len();
    for (j, phi) in together.iter_mut().enumerate() {
        for (i, v) in phi.iter_mut().enumerate() {
            *v = from[k * i + j];
        }
    }
}

/// One backward-Euler step of K interleaved fields: solve, then the conservative update.
fn implicit_step<const K: usize>(
    op: &Operator,
    w: &mut Work,
    mesh: &MeshGraph,
    comm: &dyn Comm,
    solve: &Solve,
) -> Result<(u32, f64)> {
    let mut mean = [0.0; K];
    for cell in w.region_phi.chunks_exact(K) {
        for j in 0..K {
            mean[j] += cell[j];
        }
    }
    comm.sum_many(&mut mean);
    mean.iter_mut().for_each(|s| *s /= solve.n_total);
    let result = solve_step::<K>(op, w, mesh, comm, &mean, solve)?;
    flux_update::<K>(op, w, mesh, comm);
    Ok(result)
}

/// Solve M x_j = V phi_j for each of the K interleaved fields of `w.region_phi` by conjugate gradients from x = phi,
/// preconditioned by the operator's [`Lines`](super::preconditioner::Lines), the fields in lockstep (one pass over
/// the operator per iteration for all) and the vector updates fused into few passes over memory; a field stops where
/// it has converged. `mean[j]` is the mesh-wide mean of field j, for OpenFOAM's residual normalisation:
/// sum |Ax − A xRef| + |b − A xRef|, with A xRef = V xRef as L annihilates a uniform field; cells outside the
/// region (x = b = 0) add 2 V |xRef| each, which the sum over the mesh's volume accounts for. Returns the
/// iterations of the slowest field and the largest final residual.
fn solve_step<const K: usize>(
    op: &Operator,
    w: &mut Work,
    mesh: &MeshGraph,
    comm: &dyn Comm,
    mean: &[f64; K],
    solve: &Solve,
) -> Result<(u32, f64)> {
    let n = op.n();
    let (tolerance, max_iterations) = (solve.tolerance, solve.max_iterations);
    for buf in [&mut w.x, &mut w.r, &mut w.z, &mut w.p, &mut w.q] {
        buf.resize(n * K, 0.0);
    }
    let Work { x, r, z, p, q, halo: bufs, region_phi: b, .. } = w;
    x.copy_from_slice(b);
    p.copy_from_slice(b);
    let (x, r, z, p, q, b) = (
        x.as_chunks_mut::<K>().0,
        r.as_chunks_mut::<K>().0,
        z.as_chunks_mut::<K>().0,
        p.as_chunks_mut::<K>().0,
        q.as_chunks_mut::<K>().0,
        b.as_chunks::<K>().0,
    );
    for ((qc, bc), &d) in q.iter_mut().zip(b).zip(&op.diag) {
        *qc = bc.map(|v| d * v);
    }
    add_faces::<K>(op, p.as_flattened(), q.as_flattened_mut(), bufs, mesh, comm);
    // per field: normalisation, residual; r = V phi − M x
    let (mut norm, mut res) = ([0.0; K], [0.0; K]);
    for ((rc, qc), (bc, &v)) in r.iter_mut().zip(q.iter()).zip(b.iter().zip(&op.volume)) {
        for j in 0..K {
            let a_ref = v * mean[j];
            let vb = v * bc[j];
            norm[j] += (qc[j] - a_ref).abs() + (vb - a_ref).abs();
            rc[j] = vb - qc[j];
            res[j] += rc[j].abs();
        }
    }
    let rz = op.lines.apply::<K>(r, z);
    let [mut norm, mut res, mut rz] = sum_over_ranks(comm, [norm, res, rz]);
    for j in 0..K {
        norm[j] += 2.0 * solve.outside_volume * mean[j].abs() + 1e-300;
        res[j] /= norm[j];
    }
    let mut active: [bool; K] = std::array::from_fn(|j| res[j] > tolerance);
    let mut beta = [0.0; K];
    let mut it = 0;
    while active.iter().any(|a| *a) && it < max_iterations {
        // p = z + beta p (0 for a converged field), q = diag p
        let gate: [f64; K] = std::array::from_fn(|j| if active[j] { 1.0 } else { 0.0 });
        let gb: [f64; K] = std::array::from_fn(|j| gate[j] * beta[j]);
        let mut pq = [0.0; K];
        for ((pc, qc), (zc, &d)) in p.iter_mut().zip(q.iter_mut()).zip(z.iter().zip(&op.diag)) {
            for j in 0..K {
                let pj = gate[j] * zc[j] + gb[j] * pc[j];
                pc[j] = pj;
                qc[j] = d * pj;
                pq[j] += qc[j] * pj;
            }
        }
        let off = add_faces::<K>(op, p.as_flattened(), q.as_flattened_mut(), bufs, mesh, comm);
        let [pq] = sum_over_ranks::<K, 1>(comm, [std::array::from_fn(|j| pq[j] - off[j])]);
        let alpha: [f64; K] = std::array::from_fn(|j| if active[j] { rz[j] / pq[j] } else { 0.0 });
        let mut res_local = [0.0; K];
        for ((xc, rc), (pc, qc)) in x.iter_mut().zip(r.iter_mut()).zip(p.iter().zip(q.iter())) {
            for j in 0..K {
                xc[j] += alpha[j] * pc[j];
                rc[j] -= alpha[j] * qc[j];
                res_local[j] += rc[j].abs();
            }
        }
        let rz_local = op.lines.apply::<K>(r, z);
        let [rz_new, res_new] = sum_over_ranks(comm, [rz_local, res_local]);
        for j in 0..K {
            if active[j] {
                res[j] = res_new[j] / norm[j];
                beta[j] = rz_new[j] / rz[j];
                rz[j] = rz_new[j];
                active[j] = res[j] > tolerance;
            }
        }
        it += 1;
    }
    let worst = res.iter().cloned().fold(0.0, f64::max);
    if worst > tolerance {
        return Err(BridgeError::Numerical(format!(
            "smoothing did not converge: residual {worst:e} after {it} iterations (tolerance {tolerance:e})"
        )));
    }
    Ok((it, worst))
}

/// q += (M − diag M) p for the K interleaved fields of `p`: each face subtracts dtau a_f p_j from q_i; a
/// processor face takes p_j from the neighbour. Returns what the faces take from each field's p·q on this rank,
/// 2 dtau a_f p_i p_j per face.
fn add_faces<const K: usize>(
    op: &Operator,
    p: &[f64],
    q: &mut [f64],
    bufs: &mut HaloBuffers,
    mesh: &MeshGraph,
    comm: &dyn Comm,
) -> [f64; K] {
    exchange::<K>(op, mesh, comm, p, bufs);
    let (pc, qc) = (p.as_chunks::<K>().0, q.as_chunks_mut::<K>().0);
    let mut off = [0.0; K];
    for ([o, n], &d) in op.faces.iter().zip(&op.da) {
        let (o, n) = (*o as usize, *n as usize);
        let (po, pn) = (pc[o], pc[n]);
        for j in 0..K {
            qc[o][j] -= d * pn[j];
            qc[n][j] -= d * po[j];
            off[j] += 2.0 * d * po[j] * pn[j];
        }
    }
    for ((&c, &d), remote) in op.proc_cell.iter().zip(&op.da_proc).zip(bufs.recv.as_chunks::<K>().0) {
        let c = c as usize;
        for j in 0..K {
            qc[c][j] -= d * remote[j];
            off[j] += d * pc[c][j] * remote[j];
        }
    }
    off
}

/// Each entry of `parts` summed over all ranks, in one reduction.
fn sum_over_ranks<const K: usize, const N: usize>(comm: &dyn Comm, parts: [[f64; K]; N]) -> [[f64; K]; N] {
    let mut flat: Vec<f64> = parts.iter().flatten().copied().collect();
    comm.sum_many(&mut flat);
    std::array::from_fn(|i| std::array::from_fn(|j| flat[K * i + j]))
}

/// phi_i += 1 / V_i sum_f dtau a_f (x_j − x_i) for each interleaved field: the step in conservative flux form (the
/// Chebyshev scheme's faces carry (2 / lambda_max) a_f instead of dtau a_f).
pub(super) fn flux_update<const K: usize>(op: &Operator, w: &mut Work, mesh: &MeshGraph, comm: &dyn Comm) {
    let Work { x, q, halo: bufs, region_phi: phi, .. } = w;
    exchange::<K>(op, mesh, comm, x, bufs);
    q.clear();
    q.resize(x.len(), 0.0);
    let (x, q, phi) = (x.as_chunks::<K>().0, q.as_chunks_mut::<K>().0, phi.as_chunks_mut::<K>().0);
    for ([o, n], &d) in op.faces.iter().zip(&op.da) {
        let (o, n) = (*o as usize, *n as usize);
        for j in 0..K {
            let flux = d * (x[n][j] - x[o][j]);
            q[o][j] += flux;
            q[n][j] -= flux;
        }
    }
    for ((&c, &d), remote) in op.proc_cell.iter().zip(&op.da_proc).zip(bufs.recv.as_chunks::<K>().0) {
        let c = c as usize;
        for j in 0..K {
            q[c][j] += d * (remote[j] - x[c][j]);
        }
    }
    for ((pc, qc), &v) in phi.iter_mut().zip(q.iter()).zip(&op.volume) {
        for j in 0..K {
            pc[j] += qc[j] / v;
        }
    }
}

/// Send the K interleaved fields of `field` at the operator's processor-face cells (zero at the mesh's other
/// processor faces) and receive the neighbours' values for those faces into `bufs.recv`, interleaved the same
/// way, in one exchange. Every rank calls it, with or without processor faces, so that a [`Comm`] whose face
/// exchanges synchronise all ranks (threads) works.
pub(super) fn exchange<const K: usize>(
    op: &Operator,
    mesh: &MeshGraph,
    comm: &dyn Comm,
    field: &[f64],
    bufs: &mut HaloBuffers,
) {
    let all = mesh.n_processor_faces();
    let field = field.as_chunks::<K>().0;
    bufs.send.clear();
    bufs.send.resize(all * K, 0.0);
    bufs.received.resize(all * K, 0.0);
    let send = bufs.send.as_chunks_mut::<K>().0;
    for (&c, &slot) in op.proc_cell.iter().zip(&op.proc_slot) {
        send[slot as usize] = field[c as usize];
    }
    comm.exchange_faces(mesh, K, &bufs.send, &mut bufs.received);
    let received = bufs.received.as_chunks::<K>().0;
    bufs.recv.clear();
    bufs.recv.extend(op.proc_slot.iter().flat_map(|&slot| received[slot as usize]));
}
