//! Per-grain and per-contact micromechanics from a snapshot's contacts: coordination numbers, the normal contact
//! forces normalised by the grains' weight (the paper's F_n / m g, per contact), the resultant contact force on
//! each grain, the force a set of grains (the fixed bottom layers) takes from the others, and probability
//! densities.
//!
//! The fixed grains (types given by the caller) are the bed's floor, not its sample: a contact between two fixed
//! grains is not a contact (touching lattice neighbours whose distance rounds below d); it is counted apart and
//! left out of everything here.

use crate::error::{PostError, Result};
use sedibridge::geom::Vector3;
use sedibridge::io::snapshot::{Contacts, ParticleSnapshot};

/// Whether each grain of `p` moves: its type is not one of `fixed_types`.
pub fn mobile(p: &ParticleSnapshot, fixed_types: &[i32]) -> Vec<bool> {
    p.kind.iter().map(|k| !fixed_types.contains(k)).collect()
}

/// The contacts of a snapshot that count: those with at least one mobile grain, as indices into the snapshot's
/// grains and into its contacts; the fixed–fixed pairs left out are counted.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Counted {
    /// the two grains (indices into the particles) of each counted contact, in the contact's order
    pub pairs: Vec<[usize; 2]>,
    /// the index of each counted contact in the snapshot's contacts
    pub contact: Vec<usize>,
    /// contacts between two fixed grains, left out
    pub fixed_fixed: usize,
}

/// The contacts of `c` that count (see [`Counted`]). A contact naming a grain the snapshot lacks is an error (of
/// data whose snapshot the caller names, [`PostError::at`]).
pub fn counted(p: &ParticleSnapshot, c: &Contacts, mobile: &[bool]) -> Result<Counted> {
    let index = p.index_by_tag();
    let mut out = Counted::default();
    for (k, &[a, b]) in c.ids.iter().enumerate() {
        let find = |t: i32| {
            index.get(&t).copied().ok_or_else(|| PostError::Data {
                what: None,
                message: format!("contact {k} names grain {t}, which the snapshot lacks"),
            })
        };
        let (i, j) = (find(a)?, find(b)?);
        if mobile[i] || mobile[j] {
            out.pairs.push([i, j]);
            out.contact.push(k);
        } else {
            out.fixed_fixed += 1;
        }
    }
    Ok(out)
}

/// The weight (N) that normalises the force of a contact between grains i and j: the mean of their weights,
/// (m_i + m_j) |g| / 2 (for one sand, the grain's weight m g).
pub fn pair_weight(p: &ParticleSnapshot, [i, j]: [usize; 2], g: f64) -> f64 {
    0.5 * (p.mass(i) + p.mass(j)) * g
}

/// The normal force of contact `k` along the line of centres (N): the component of the normal force on the first
/// grain along the branch vector (from the second grain's centre to the first's); positive when it pushes the
/// grains apart (compressive), negative when it pulls them together (tensile, as a damped spring can while the
/// grains part).
pub fn normal_component(c: &Contacts, k: usize) -> f64 {
    let (b, f) = (Vector3::from(c.branch[k]), Vector3::from(c.normal_force[k]));
    let length = b.norm();
    if length > 0.0 {
        f.dot(&b) / length
    } else {
        f.norm()
    }
}

/// The paper's normal contact forces, per counted contact: F_n / (m g) of the compressive ones ([`pair_weight`],
/// |g| = `g`), and how many were tensile or exactly zero (left out).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ContactForces {
    pub over_weight: Vec<f64>,
    pub tensile: usize,
    pub zero: usize,
}

pub fn contact_forces(p: &ParticleSnapshot, c: &Contacts, counted: &Counted, g: f64) -> ContactForces {
    let mut out = ContactForces::default();
    for (&k, &pair) in counted.contact.iter().zip(&counted.pairs) {
        let f = normal_component(c, k);
        if f > 0.0 {
            out.over_weight.push(f / pair_weight(p, pair, g));
        } else if f < 0.0 {
            out.tensile += 1;
        } else {
            out.zero += 1;
        }
    }
    out
}

/// Per grain, over its counted contacts: the coordination number (the grains it touches), the resultant contact
/// force |Σ (F_n + F_t)| / (m |g|) (at rest it balances the grain's weight less what the fluid carries: the
/// submerged weight, m (1 − ρ_f / ρ_p) |g|, in still fluid), and the old load Σ |F_n| / (m |g|).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GrainLoads {
    pub cn: Vec<u32>,
    pub resultant: Vec<f64>,
    pub normal_sum: Vec<f64>,
}

pub fn grain_loads(p: &ParticleSnapshot, c: &Contacts, counted: &Counted, g: f64) -> GrainLoads {
    let n = p.len();
    let (mut cn, mut total, mut normal_sum) = (vec![0u32; n], vec![Vector3::zeros(); n], vec![0.0; n]);
    for (&k, &[i, j]) in counted.contact.iter().zip(&counted.pairs) {
        let f_n = Vector3::from(c.normal_force[k]);
        let (f, magnitude) = (f_n + Vector3::from(c.tangential_force[k]), f_n.norm());
        for (grain, sign) in [(i, 1.0), (j, -1.0)] {
            cn[grain] += 1;
            normal_sum[grain] += magnitude;
            total[grain] += sign * f; // the force on the second grain is the reaction
        }
    }
    let weight = |i: usize| p.mass(i) * g;
    GrainLoads {
        cn,
        resultant: (0..n).map(|i| total[i].norm() / weight(i)).collect(),
        normal_sum: (0..n).map(|i| normal_sum[i] / weight(i)).collect(),
    }
}

/// The total contact force (normal plus tangential, N) that the grains for which `held(i)` is true take from the
/// others, over the counted contacts.
pub fn force_on(c: &Contacts, counted: &Counted, held: impl Fn(usize) -> bool) -> [f64; 3] {
    let mut f = Vector3::zeros();
    for (&k, &[i, j]) in counted.contact.iter().zip(&counted.pairs) {
        let sign = match (held(i), held(j)) {
            (true, false) => 1.0, // the force on the first grain of the pair
            (false, true) => -1.0,
            _ => continue,
        };
        f += sign * (Vector3::from(c.normal_force[k]) + Vector3::from(c.tangential_force[k]));
    }
    f.into()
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

/// A probability density of positive `values` in bins of `width` on [0, max], max the largest value rounded up
/// to a whole bin: bin centres and densities.
pub fn linear_density(values: &[f64], width: f64) -> (Vec<f64>, Vec<f64>) {
    let max = values.iter().cloned().fold(0.0, f64::max);
    let bins = ((max / width).floor() as usize + 1).max(1);
    let (x, pdf, _) = density(values, 0.0, bins as f64 * width, bins);
    (x, pdf)
}

/// The probability density of log10 of positive `values` (per unit of log10) in bins of `width` (in log10) on
/// whole decades covering them: the bins' centres in log10 and the densities.
pub fn log_density(values: &[f64], width: f64) -> (Vec<f64>, Vec<f64>) {
    let logs: Vec<f64> = values.iter().filter(|v| **v > 0.0).map(|v| v.log10()).collect();
    let lo = logs.iter().cloned().fold(f64::INFINITY, f64::min).floor();
    let hi = logs.iter().cloned().fold(f64::NEG_INFINITY, f64::max).floor() + 1.0;
    if !(lo.is_finite() && hi.is_finite()) {
        return (Vec::new(), Vec::new());
    }
    let bins = ((hi - lo) / width).round() as usize;
    let (x, pdf, _) = density(&logs, lo, hi, bins);
    (x, pdf)
}

/// The bin centre where a density peaks (the first of equal maxima); NaN for an empty density.
pub fn peak(centres: &[f64], pdf: &[f64]) -> f64 {
    let best = pdf.iter().enumerate().fold(None, |best: Option<(usize, f64)>, (k, &v)| match best {
        Some((_, b)) if b >= v => best,
        _ => Some((k, v)),
    });
    best.map_or(f64::NAN, |(k, _)| centres[k])
}

/// The median of `values` (the mean of the middle two for an even count); NaN when empty.
pub fn median(values: &[f64]) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| !x.is_nan()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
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
        // grains 1 and 4 fixed at the bottom, side by side and touching; 2 on 1, 3 on 2; unit weights (m g = 1 N
        // at g = 1 for d, rho below)
        let d = 1.0;
        let rho = 6.0 / std::f64::consts::PI;
        let p = ParticleSnapshot {
            tag: vec![1, 2, 3, 4],
            kind: vec![2, 1, 1, 2],
            d: vec![d; 4],
            density: vec![rho; 4],
            x: vec![[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 2.0, 0.0], [1.0, 0.0, 0.0]],
            v: vec![[0.0; 3]; 4],
            fluid_force: vec![[0.0; 3]; 4],
            contacts: vec![2, 2, 1, 1],
        };
        let c = Contacts {
            ids: vec![[2, 1], [3, 2], [4, 1]],
            // on the upper grain of each pair; the fixed pair's is a rounding's 1e-17 N
            normal_force: vec![[0.0, 2.0, 0.0], [0.0, 1.0, 0.0], [1e-17, 0.0, 0.0]],
            tangential_force: vec![[0.0; 3]; 3],
            branch: vec![[0.0, 1.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]],
        };
        (p, c)
    }

    #[test]
    fn a_column_at_rest_carries_its_weight_and_fixed_pairs_are_not_contacts() {
        let (p, c) = three_in_a_column();
        let m = mobile(&p, &[2]);
        let k = counted(&p, &c, &m).unwrap();
        assert_eq!((k.contact.clone(), k.fixed_fixed), (vec![0, 1], 1));
        let loads = grain_loads(&p, &c, &k, 1.0);
        assert_eq!(loads.cn, vec![1, 2, 1, 0]);
        // the resultant on 2 is its weight (2 up from 1, 1 down from 3), on 3 its weight; the old load sums 3
        assert!((loads.resultant[1] - 1.0).abs() < 1e-12 && (loads.resultant[2] - 1.0).abs() < 1e-12);
        assert!((loads.normal_sum[1] - 3.0).abs() < 1e-12 && (loads.normal_sum[2] - 1.0).abs() < 1e-12);
        let f = contact_forces(&p, &c, &k, 1.0);
        assert_eq!((f.over_weight.len(), f.tensile, f.zero), (2, 0, 0));
        assert!((f.over_weight[0] - 2.0).abs() < 1e-12 && (f.over_weight[1] - 1.0).abs() < 1e-12, "{f:?}");
        // the fixed grains take the weight of the two above them
        let f = force_on(&c, &k, |i| !m[i]);
        assert!((f[1] + 2.0).abs() < 1e-12, "{f:?}");
    }

    #[test]
    fn a_pulling_contact_is_tensile_and_left_out() {
        let (p, mut c) = three_in_a_column();
        c.normal_force[1] = [0.0, -0.5, 0.0];
        c.normal_force[0] = [0.0; 3];
        let k = counted(&p, &c, &mobile(&p, &[2])).unwrap();
        let f = contact_forces(&p, &c, &k, 1.0);
        assert_eq!((f.over_weight.len(), f.tensile, f.zero), (0, 1, 1));
    }

    #[test]
    fn densities_integrate_to_one_and_peak_where_the_values_gather() {
        let v: Vec<f64> = (0..1000).map(|i| i as f64 / 1000.0).collect();
        let (_, pdf, outside) = density(&v, 0.0, 1.0, 20);
        assert_eq!(outside, 0);
        assert!((pdf.iter().sum::<f64>() * 0.05 - 1.0).abs() < 1e-12);
        // 10^(0.01 .. 2.99) uniformly in log10, plus a cluster at 12: the log density is 1/3 per decade, peaks in
        // the bin of log10 12 = 1.079
        let w: Vec<f64> = (0..300).map(|i| 10f64.powf(0.005 + i as f64 * 0.01)).chain([12.0; 30]).collect();
        let (x, pdf) = log_density(&w, 0.05);
        assert_eq!(x.len(), 60);
        assert!((pdf.iter().sum::<f64>() * 0.05 - 1.0).abs() < 1e-12);
        assert!((peak(&x, &pdf) - 1.075).abs() < 1e-12, "{}", peak(&x, &pdf));
        let (x, pdf) = linear_density(&w, 0.5);
        assert!((pdf.iter().sum::<f64>() * 0.5 - 1.0).abs() < 1e-12 && x.len() == 1978);
        assert_eq!(median(&[3.0, 1.0, 2.0, 10.0]), 2.5);
    }
}
