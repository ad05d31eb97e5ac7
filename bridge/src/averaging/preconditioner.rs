//! The line preconditioner of the smoothing's conjugate gradients.

/// The conjugate gradients' preconditioner: block Jacobi whose blocks are lines of strongly coupled cells, each
/// solved exactly (a tridiagonal system, by its LDL^T factors). On the sheet-flow meshes the cells in the bed are
/// several times flatter than wide, so that dtau a_f / V is about 3 across their top and bottom faces and 0.2
/// across the others: lines through the top and bottom faces take up the stiff direction whole, and the
/// iterations need only resolve the weak coupling across the lines (Mavriplis' line-implicit relaxation). A face
/// joins a line when it is among the two most strongly coupled faces of both its cells, so that each cell has at
/// most two line neighbours; a closed loop (a periodic direction) is cut once. A cell in no line is a block of
/// one: Jacobi. The blocks are diagonal blocks of M, so the preconditioner is symmetric positive definite as M is.
#[derive(Default)]
pub(super) struct Lines {
    /// l_i = M(c_{i−1}, c_i) / d_{i−1} at each cell in line order (0 at the first cell of a line)
    lower: Vec<f64>,
    /// 1 / d_i, the inverse pivots d_i = M(c_i, c_i) − l_i M(c_{i−1}, c_i)
    inv_pivot: Vec<f64>,
}

impl Lines {
    /// The lines of M given by its diagonal and faces; returns the cells line after line, in order along each,
    /// the order in which `lower` and `inv_pivot` are kept.
    pub(super) fn build(&mut self, diag: &[f64], faces: &[[u32; 2]], da: &[f64]) -> Vec<u32> {
        let n = diag.len();
        const NONE: u32 = u32::MAX;
        // each cell's two most strongly coupled faces
        let mut best = vec![[NONE; 2]; n];
        let stronger = |f: u32, g: u32| g == NONE || da[f as usize] > da[g as usize];
        for (f, [o, nb]) in faces.iter().enumerate() {
            for c in [*o, *nb] {
                let b = &mut best[c as usize];
                let f = f as u32;
                if stronger(f, b[0]) {
                    b[1] = b[0];
                    b[0] = f;
                } else if stronger(f, b[1]) {
                    b[1] = f;
                }
            }
        }
        // line neighbours and the coupling to each
        let mut next = vec![[NONE; 2]; n];
        let mut coupling = vec![[0.0; 2]; n];
        for (f, ([o, nb], d)) in faces.iter().zip(da).enumerate() {
            let f = f as u32;
            let (o, nb) = (*o as usize, *nb as usize);
            if *d <= 0.0 || !best[o].contains(&f) || !best[nb].contains(&f) || next[o].contains(&(nb as u32)) {
                continue;
            }
            let (so, sn) = (next[o].iter().position(|&x| x == NONE), next[nb].iter().position(|&x| x == NONE));
            if let (Some(so), Some(sn)) = (so, sn) {
                next[o][so] = nb as u32;
                coupling[o][so] = -d;
                next[nb][sn] = o as u32;
                coupling[nb][sn] = -d;
            }
        }
        let mut order = Vec::with_capacity(n);
        self.lower.clear();
        self.inv_pivot.clear();
        let mut placed = vec![false; n];
        let ends = (0..n).filter(|&c| next[c][1] == NONE);
        // open lines from one of their ends, then the closed loops from any of their cells
        for start in ends.chain(0..n) {
            if placed[start] {
                continue;
            }
            let (mut c, mut previous, mut a) = (start, NONE, 0.0);
            let mut pivot = 0.0;
            loop {
                placed[c] = true;
                let l = if previous == NONE { 0.0 } else { a / pivot };
                pivot = diag[c] - l * a;
                order.push(c as u32);
                self.lower.push(l);
                self.inv_pivot.push(1.0 / pivot);
                let step =
                    (0..2).find(|&s| next[c][s] != NONE && next[c][s] != previous && !placed[next[c][s] as usize]);
                match step {
                    Some(s) => {
                        previous = c as u32;
                        a = coupling[c][s];
                        c = next[c][s] as usize;
                    }
                    None => break,
                }
            }
        }
        order
    }

    /// z = P^(−1) r for K interleaved fields; returns each field's r·z on this rank.
    pub(super) fn apply<const K: usize>(&self, r: &[[f64; K]], z: &mut [[f64; K]]) -> [f64; K] {
        // forward: y_i = r_i − l_i y_(i−1), in z
        let mut y = [0.0; K];
        for ((rc, zc), &l) in r.iter().zip(z.iter_mut()).zip(&self.lower) {
            for j in 0..K {
                y[j] = rc[j] - l * y[j];
            }
            *zc = y;
        }
        // backward: z_i = y_i / d_i − l_(i+1) z_(i+1)
        let mut rz = [0.0; K];
        let mut after = [0.0; K];
        let mut l_after = 0.0;
        for (((rc, zc), &l), &inv) in r.iter().zip(z.iter_mut()).zip(&self.lower).zip(&self.inv_pivot).rev() {
            for j in 0..K {
                after[j] = zc[j] * inv - l_after * after[j];
                rz[j] += rc[j] * after[j];
            }
            *zc = after;
            l_after = l;
        }
        rz
    }
}
