//! Per-grain micromechanics from a snapshot's contacts: coordination numbers, the normal contact force
//! normalised by the grain's weight, the force a set of grains (the fixed bottom layers) takes from the others,
//! and probability densities.

use sedibridge::snapshot::{Contacts, ParticleSnapshot};
use sedibridge::vector3::norm;

/// Per grain: the coordination number (grains it touches) and the sum of the magnitudes of the normal contact
/// forces on it divided by its weight m |g|. Contacts naming a grain the snapshot lacks are an error.
pub fn coordination_and_load(p: &ParticleSnapshot, c: &Contacts, g: f64) -> Result<(Vec<u32>, Vec<f64>), String> {
    let index = p.index_by_tag();
    let mut cn = vec![0u32; p.len()];
    let mut load = vec![0.0; p.len()];
    for (k, ids) in c.ids.iter().enumerate() {
        let fn_ = norm(c.normal_force[k]);
        for t in ids {
            let &i = index.get(t).ok_or_else(|| format!("contact {k} names grain {t}, which the snapshot lacks"))?;
            cn[i] += 1;
            load[i] += fn_;
        }
    }
    for (i, l) in load.iter_mut().enumerate() {
        *l /= p.mass(i) * g;
    }
    Ok((cn, load))
}

/// The total contact force (normal plus tangential, N) that the grains for which `held(i)` is true take from the
/// others.
pub fn force_on(p: &ParticleSnapshot, c: &Contacts, held: impl Fn(usize) -> bool) -> Result<[f64; 3], String> {
    let index = p.index_by_tag();
    let mut f = [0.0; 3];
    for (k, &[a, b]) in c.ids.iter().enumerate() {
        let find = |t: i32| index.get(&t).copied().ok_or_else(|| format!("contact {k} names grain {t}, which the snapshot lacks"));
        let (i, j) = (find(a)?, find(b)?);
        let sign = match (held(i), held(j)) {
            (true, false) => 1.0, // the force on the first grain of the pair
            (false, true) => -1.0,
            _ => continue,
        };
        for d in 0..3 {
            f[d] += sign * (c.normal_force[k][d] + c.tangential_force[k][d]);
        }
    }
    Ok(f)
}

/// A probability density of `values` over `bins` equal bins on [lo, hi]: bin centres and densities (values
/// outside are left out, and counted in the third result).
pub fn density(values: &[f64], lo: f64, hi: f64, bins: usize) -> (Vec<f64>, Vec<f64>, usize) {
    let w = (hi - lo) / bins as f64;
    let mut count = vec![0usize; bins];
    let mut outside = 0;
    for &v in values {
        let k = ((v - lo) / w).floor();
        if v.is_finite() && k >= 0.0 && (k as usize) < bins {
            count[k as usize] += 1;
        } else if v == hi {
            count[bins - 1] += 1;
        } else {
            outside += 1;
        }
    }
    let n = values.len().max(1) as f64;
    let centres = (0..bins).map(|k| lo + (k as f64 + 0.5) * w).collect();
    (centres, count.iter().map(|&c| c as f64 / (n * w)).collect(), outside)
}

/// The mean of `y` in equal bins of `x` on [lo, hi] (NaN in empty bins), with the count per bin.
pub fn binned_mean(x: &[f64], y: &[f64], lo: f64, hi: f64, bins: usize) -> (Vec<f64>, Vec<f64>, Vec<usize>) {
    let w = (hi - lo) / bins as f64;
    let (mut sum, mut count) = (vec![0.0; bins], vec![0usize; bins]);
    for (&xi, &yi) in x.iter().zip(y) {
        let k = ((xi - lo) / w).floor();
        if xi.is_finite() && k >= 0.0 && (k as usize) < bins {
            sum[k as usize] += yi;
            count[k as usize] += 1;
        }
    }
    let centres = (0..bins).map(|k| lo + (k as f64 + 0.5) * w).collect();
    let mean = sum.iter().zip(&count).map(|(s, &c)| if c > 0 { s / c as f64 } else { f64::NAN }).collect();
    (centres, mean, count)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn three_in_a_column() -> (ParticleSnapshot, Contacts) {
        // grain 1 fixed at the bottom, 2 on it, 3 on 2; unit weights (m g = 1 N at g = 1 for d, rho below)
        let d = 1.0;
        let rho = 6.0 / std::f64::consts::PI;
        let p = ParticleSnapshot {
            tag: vec![1, 2, 3],
            kind: vec![2, 1, 1],
            d: vec![d; 3],
            density: vec![rho; 3],
            x: vec![[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 2.0, 0.0]],
            v: vec![[0.0; 3]; 3],
            fluid_force: vec![[0.0; 3]; 3],
            contacts: vec![1, 2, 1],
        };
        let c = Contacts {
            ids: vec![[2, 1], [3, 2]],
            normal_force: vec![[0.0, 2.0, 0.0], [0.0, 1.0, 0.0]], // on the upper grain of each pair
            tangential_force: vec![[0.0; 3]; 2],
            branch: vec![[0.0, 1.0, 0.0]; 2],
        };
        (p, c)
    }

    #[test]
    fn a_column_at_rest_carries_its_weight() {
        let (p, c) = three_in_a_column();
        let (cn, load) = coordination_and_load(&p, &c, 1.0).unwrap();
        assert_eq!(cn, vec![1, 2, 1]);
        assert!((load[1] - 3.0).abs() < 1e-12 && (load[2] - 1.0).abs() < 1e-12);
        // the fixed grain takes the weight of the two above it
        let f = force_on(&p, &c, |i| p.kind[i] == 2).unwrap();
        assert!((f[1] + 2.0).abs() < 1e-12, "{f:?}");
    }

    #[test]
    fn densities_integrate_to_one() {
        let v: Vec<f64> = (0..1000).map(|i| i as f64 / 1000.0).collect();
        let (_, pdf, outside) = density(&v, 0.0, 1.0, 20);
        assert_eq!(outside, 0);
        assert!((pdf.iter().sum::<f64>() * 0.05 - 1.0).abs() < 1e-12);
    }
}
