//! The region around the particles that a smoothing solves on: how many face layers it spans, and how it is
//! grown from the cells with deposits, across processor faces.

use super::operator::MeshDiffusion;
use super::Smoother;
use crate::mesh::MeshGraph;
use crate::parallel::Comm;

/// A smoothing on a region starts from the layers in which the last one's mass fell below this fraction of the
/// tail (or from the bound, the first time): a margin for the deposits' spread changing between calls, as they
/// do between coupling steps. Should the outermost layer then still hold more than the tail, the layers are
/// doubled and the smoothing redone, as from the bound.
pub(super) const LAYERS_MARGIN: f64 = 0.1;

/// Meshes (this rank's part) below this many cells are always solved whole: finding a region costs about one
/// conjugate-gradient iteration. The reduced Case 1 (6,480 cells a rank, the bed in its lowest 40 of 180 layers)
/// runs 18% more CFD steps per second with its regions than solved whole.
const REGION_MIN_CELLS: usize = 2_000;

/// Mass a smoothing may leave beyond its region, relative to the total: the region around the particles grows
/// until its outermost layer holds less than 1e-3 times the solver's tolerance of the total (1e-7 at the default
/// `diffusionTolerance` 1e-4), three orders of magnitude below what the solution's own error may be, and never
/// less than 1e-14, near round-off.
pub(super) fn region_tail(tolerance: f64) -> f64 {
    (1e-3 * tolerance).max(1e-14)
}

/// Face layers beyond which n backward-Euler steps leave less than `tail` of the mass. One step's kernel
/// decays by e^(−mu) per layer, cosh(mu) = 1 + 1 / (2 lambda), lambda = max over faces of dtau a_f / V (the
/// one-dimensional resolvent, worst face); n steps convolve n such kernels, which leaves at most
/// C(m + n − 1, n − 1) e^(−mu m) at m layers.
pub(super) fn region_layers(op: &MeshDiffusion, steps: u32, tail: f64) -> u32 {
    let lambda = op
        .faces
        .iter()
        .zip(&op.da)
        .map(|([o, n], d)| d / op.volume[*o as usize].min(op.volume[*n as usize]))
        .chain(op.proc_cell.iter().zip(&op.da_proc).map(|(c, d)| d / op.volume[*c as usize]))
        .fold(0.0, f64::max);
    if lambda == 0.0 {
        return 0;
    }
    let mu = (1.0 + 0.5 / lambda).acosh();
    let ln_tail = tail.ln();
    let ln_choose = |m: f64| -> f64 { (1..steps).map(|k| ((m + k as f64) / k as f64).ln()).sum() };
    (1..100_000).find(|&m| ln_choose(m as f64) - mu * m as f64 <= ln_tail).unwrap_or(100_000)
}

impl Smoother {
    /// Mark the cells within `layers` face layers of a cell where `nonzero` holds, on any rank (the layers grow
    /// across processor faces, in rounds of one exchange, until no rank's change), and build the region's
    /// operator from them. A processor face is coupled when the cells on both of its sides are in their regions;
    /// otherwise it is a zero-flux border on both sides, so the integral stays exact. False (the whole mesh is
    /// solved, on every rank) if the mesh has fewer than REGION_MIN_CELLS cells or the region would cover more
    /// than 3/4 of it, on any rank. The last region is kept when no rank's seeds or layers changed (a coupling
    /// step's second smoothing deposits in the cells of its first). Collective.
    pub(super) fn build_region(
        &mut self,
        mesh: &MeshGraph,
        comm: &dyn Comm,
        nonzero: impl Fn(usize) -> bool,
        layers: u32,
    ) -> bool {
        let n = mesh.n_cells();
        let small = comm.sum(if n < REGION_MIN_CELLS { 1.0 } else { 0.0 });
        if small > 0.0 {
            return false;
        }
        let seeds: Vec<u32> = (0..n as u32).filter(|&c| nonzero(c as usize)).collect();
        let unchanged = matches!(&self.last_region, Some((s, l, _)) if *s == seeds && *l == layers);
        if comm.sum(if unchanged { 0.0 } else { 1.0 }) == 0.0 {
            return self.last_region.as_ref().expect("unchanged").2;
        }
        let use_region = self.grow_region(mesh, comm, &mut seeds.clone(), layers);
        self.last_region = Some((seeds, layers, use_region));
        use_region
    }

    /// The region's cells and operator, for `build_region`.
    fn grow_region(&mut self, mesh: &MeshGraph, comm: &dyn Comm, seeds: &mut Vec<u32>, layers: u32) -> bool {
        let n = mesh.n_cells();
        let w = &mut self.work;
        w.layer.clear();
        w.layer.resize(n, u32::MAX);
        for &c in seeds.iter() {
            w.layer[c as usize] = 0;
        }
        let d = &self.mesh;
        let n_proc = d.proc_cell.len();
        loop {
            grow(&mut w.layer, seeds, layers, &d.faces, &d.cell_face_start, &d.cell_faces);
            // The neighbours' layers across the processor faces seed ours one further.
            w.halo.send.clear();
            w.halo.send.extend(d.proc_cell.iter().map(|&c| f64::from(w.layer[c as usize])));
            w.halo.received.resize(n_proc, 0.0);
            comm.exchange_faces(mesh, 1, &w.halo.send, &mut w.halo.received);
            seeds.clear();
            for (&c, &remote) in d.proc_cell.iter().zip(&w.halo.received) {
                let across = remote + 1.0;
                if across <= f64::from(layers) && across < f64::from(w.layer[c as usize]) {
                    w.layer[c as usize] = across as u32;
                    seeds.push(c);
                }
            }
            if comm.sum(seeds.len() as f64) == 0.0 {
                break;
            }
        }
        let reached = w.layer.iter().filter(|&&l| l != u32::MAX).count();
        if comm.sum(if 4 * reached > 3 * n { 1.0 } else { 0.0 }) > 0.0 {
            return false;
        }
        let local: Vec<u32> = (0..n as u32).filter(|&c| w.layer[c as usize] != u32::MAX).collect();
        // Which processor faces have their other side in the neighbour's region.
        w.halo.send.clear();
        w.halo.send.extend(d.proc_cell.iter().map(|&c| if w.layer[c as usize] != u32::MAX { 1.0 } else { 0.0 }));
        comm.exchange_faces(mesh, 1, &w.halo.send, &mut w.halo.received);
        let received = &w.halo.received;
        let lines = self.scheme == super::DiffusionScheme::Euler;
        self.region.restrict(d, &local, |f| received[f] == 1.0, lines);
        true
    }
}

/// Breadth-first growth of face-layer distances: from `seeds` (whose `layer` is set), every cell within `layers`
/// gets its distance in face layers to the nearest seed, or keeps a smaller one it had.
fn grow(
    layer: &mut [u32],
    seeds: &[u32],
    layers: u32,
    faces: &[[u32; 2]],
    cell_face_start: &[u32],
    cell_faces: &[u32],
) {
    // Buckets by layer: seeds may start at different layers (those seeded across processor faces).
    let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); layers as usize + 1];
    for &c in seeds {
        buckets[layer[c as usize] as usize].push(c);
    }
    for l in 0..layers as usize {
        let current = std::mem::take(&mut buckets[l]);
        for c in current {
            if layer[c as usize] as usize != l {
                continue; // reached at a smaller layer since
            }
            for &f in &cell_faces[cell_face_start[c as usize] as usize..cell_face_start[c as usize + 1] as usize] {
                let [o, nb] = faces[f as usize];
                let other = if o == c { nb } else { o };
                if layer[other as usize] > l as u32 + 1 {
                    layer[other as usize] = l as u32 + 1;
                    buckets[l + 1].push(other);
                }
            }
        }
    }
}
