//! Horizontally averaged fluid profiles, phase averages over wave periods, the transport rate q_sf (the paper's
//! Eq. 9) and the fluxes beside it, the bed's top, and means over whole wave periods.
//!
//! The cells of a layer share their centre height (the paper's meshes are structured in y); a layer's value is
//! the volume-weighted mean over its cells, and its thickness the mean vertical extent of its cells.

use crate::error::{PostError, Result};
use sedibridge::io::snapshot::ParticleSnapshot;

/// The horizontal layers of cells, bottom to top: each layer's centre height, thickness (m) and volume (m^3), the
/// volume-weighted means of eps_s, the streamwise fluid velocity U_f,x and solid velocity U_s,x (m/s), and the
/// sediment flux phi = eps_s U_f,x (m/s; the paper's definition, the mean of the cells' products).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Layers {
    pub y: Vec<f64>,
    pub dy: Vec<f64>,
    pub volume: Vec<f64>,
    pub eps_s: Vec<f64>,
    pub u_f: Vec<f64>,
    pub u_s: Vec<f64>,
    pub flux: Vec<f64>,
}

/// The mean of profiles on the same layers (a phase average); `profiles` must not be empty.
pub fn mean_of(profiles: &[Layers]) -> Layers {
    let n = profiles.len() as f64;
    let mean = |f: fn(&Layers) -> &Vec<f64>| -> Vec<f64> {
        (0..f(&profiles[0]).len()).map(|k| profiles.iter().map(|l| f(l)[k]).sum::<f64>() / n).collect()
    };
    Layers {
        y: profiles[0].y.clone(),
        dy: profiles[0].dy.clone(),
        volume: profiles[0].volume.clone(),
        eps_s: mean(|l| &l.eps_s),
        u_f: mean(|l| &l.u_f),
        u_s: mean(|l| &l.u_s),
        flux: mean(|l| &l.flux),
    }
}

/// Which cells form each layer: the cells sorted by centre height and cut where the height changes by more than
/// `1e-9` of the mesh's height.
pub fn layers_of(centre_y: &[f64]) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..centre_y.len()).collect();
    order.sort_by(|&a, &b| centre_y[a].total_cmp(&centre_y[b]));
    let (lo, hi) = (
        centre_y.iter().cloned().fold(f64::INFINITY, f64::min),
        centre_y.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
    );
    let tol = 1e-9 * (hi - lo).max(f64::MIN_POSITIVE);
    let mut out: Vec<Vec<usize>> = Vec::new();
    for i in order {
        match out.last_mut() {
            Some(layer) if (centre_y[i] - centre_y[layer[0]]).abs() <= tol => layer.push(i),
            _ => out.push(vec![i]),
        }
    }
    out
}

/// The horizontal averages of one snapshot's fields: `volume` and `height` (vertical extent) per cell, `layers`
/// from [`layers_of`].
pub fn average(
    layers: &[Vec<usize>],
    centre_y: &[f64],
    volume: &[f64],
    height: &[f64],
    eps_s: &[f64],
    u_x: &[f64],
    us_x: &[f64],
) -> Layers {
    let mut out = Layers::default();
    for cells in layers {
        let v: f64 = cells.iter().map(|&c| volume[c]).sum();
        let mean = |f: &dyn Fn(usize) -> f64| cells.iter().map(|&c| volume[c] * f(c)).sum::<f64>() / v;
        out.y.push(centre_y[cells[0]]);
        out.dy.push(cells.iter().map(|&c| height[c]).sum::<f64>() / cells.len() as f64);
        out.volume.push(v);
        out.eps_s.push(mean(&|c| eps_s[c]));
        out.u_f.push(mean(&|c| u_x[c]));
        out.u_s.push(mean(&|c| us_x[c]));
        out.flux.push(mean(&|c| eps_s[c] * u_x[c]));
    }
    out
}

/// The first height (m) above the centre of layer `from` where `values`, linear between layer centres `y`, fall
/// below `level`: the bottom face of layer `from` if it is below already, the top face of the highest layer if
/// none falls below.
fn first_below(y: &[f64], dy: &[f64], values: &[f64], level: f64, from: usize) -> f64 {
    if values[from] < level {
        return y[from] - 0.5 * dy[from];
    }
    match (from + 1..values.len()).find(|&k| values[k] < level) {
        Some(k) => {
            let (e0, e1) = (values[k - 1], values[k]);
            y[k - 1] + (e0 - level) / (e0 - e1) * (y[k] - y[k - 1])
        }
        None => y[y.len() - 1] + 0.5 * dy[dy.len() - 1],
    }
}

/// The top y_s of the sheet-flow layer (m): the first height from the bottom where the solid fraction `eps_s`
/// (linear between layer centres) falls below `threshold` (0.08 in the paper); the bottom when the lowest layer
/// is below it, the top of the column when no layer is.
pub fn sheet_top(y: &[f64], dy: &[f64], eps_s: &[f64], threshold: f64) -> f64 {
    first_below(y, dy, eps_s, threshold, 0)
}

/// ∫ phi dy (m^2/s for phi in m/s) from the bottom of the layers up to `top` (m), phi constant over each layer.
pub fn integral_to(y: &[f64], dy: &[f64], phi: &[f64], top: f64) -> f64 {
    (0..y.len()).map(|j| phi[j] * ((y[j] + 0.5 * dy[j]).min(top) - (y[j] - 0.5 * dy[j])).max(0.0)).sum()
}

/// The fluxes of one snapshot's layers (m^2/s, heights in m):
/// - `q_sf`: the paper's Eq. 9, q_sf = ∫ phi dy with phi = eps_s U_f,x, from the bottom to y_s ([`sheet_top`]);
/// - `y_s`: that top;
/// - `q_sf_grain_velocity`: the same integral with the grains' velocity, ∫ eps_s U_s,x dy to y_s;
/// - `total_load`: ∫ eps_s U_f,x dy over the whole column (the measured rates are total load).
///
/// The still-bed floor, Eq. 9's flux of a bed that does not move, is the `q_sf` of a run of the bed held still
/// (scripts/validate -held-still): its fluid is not the moving bed's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fluxes {
    pub q_sf: f64,
    pub y_s: f64,
    pub q_sf_grain_velocity: f64,
    pub total_load: f64,
}

/// The [`Fluxes`] of layers `l`.
pub fn fluxes(l: &Layers, threshold: f64) -> Fluxes {
    let y_s = sheet_top(&l.y, &l.dy, &l.eps_s, threshold);
    let grains: Vec<f64> = l.eps_s.iter().zip(&l.u_s).map(|(e, u)| e * u).collect();
    Fluxes {
        q_sf: integral_to(&l.y, &l.dy, &l.flux, y_s),
        y_s,
        q_sf_grain_velocity: integral_to(&l.y, &l.dy, &grains, y_s),
        total_load: integral_to(&l.y, &l.dy, &l.flux, f64::INFINITY),
    }
}

/// The grains' own flux (m^2/s): Σ V_p u_x over the grains divided by the bed's area `area` (m^2), the whole
/// column (no cut).
pub fn grain_flux(p: &ParticleSnapshot, area: f64) -> f64 {
    (0..p.len()).map(|i| p.volume(i) * p.v[i][0]).sum::<f64>() / area
}

/// The solid volume fraction of grains (centre heights `y`, diameters `d`, m) in the horizontal slabs `lo[k]` ..
/// `hi[k]` (m, sorted, not overlapping) of volumes `volume` (m^3): each grain's volume split exactly over the
/// slabs it crosses (the sphere's slices, π ∫ (r² − z²) dz), what lies outside every slab left out.
pub fn deposit(lo: &[f64], hi: &[f64], volume: &[f64], y: &[f64], d: &[f64]) -> Vec<f64> {
    let mut solid = vec![0.0; lo.len()];
    let slice = |r: f64, a: f64, b: f64| {
        let (a, b) = (a.clamp(-r, r), b.clamp(-r, r));
        std::f64::consts::PI * ((r * r * b - b * b * b / 3.0) - (r * r * a - a * a * a / 3.0))
    };
    for (&yi, &di) in y.iter().zip(d) {
        let r = 0.5 * di;
        let first = hi.partition_point(|&h| h <= yi - r);
        for k in (first..lo.len()).take_while(|&k| lo[k] < yi + r) {
            solid[k] += slice(r, lo[k] - yi, hi[k] - yi);
        }
    }
    solid.iter().zip(volume).map(|(s, v)| s / v).collect()
}

/// The bed's top y0 (m) and its interior solid fraction: where the profile `eps_s` (layer centres `y`,
/// thicknesses `dy`, bottom to top, linear between centres) falls to half its interior value. The interior value
/// is the mean (weighted by thickness) over the layers whose centres lie in the middle third of the bed, from the
/// bottom of the layers to a first estimate of the top, where eps_s falls below half its maximum; the search for
/// y0 starts from the highest of those layers. An error when the profile holds no solid (of data whose source the
/// caller names, [`PostError::at`]).
pub fn bed_top(y: &[f64], dy: &[f64], eps_s: &[f64]) -> Result<(f64, f64)> {
    let (top_of_max, max) =
        eps_s.iter().enumerate().fold((0, f64::NEG_INFINITY), |(k, m), (j, &e)| if e > m { (j, e) } else { (k, m) });
    if y.is_empty() || max.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return Err(PostError::Data {
            what: None,
            message: "the bed's profile holds no solid (eps_s is nowhere above 0)".into(),
        });
    }
    let bottom = y[0] - 0.5 * dy[0];
    let estimate = first_below(y, dy, eps_s, 0.5 * max, top_of_max);
    let third = (estimate - bottom) / 3.0;
    let middle: Vec<usize> = (0..y.len()).filter(|&k| y[k] >= bottom + third && y[k] <= bottom + 2.0 * third).collect();
    let middle = if middle.is_empty() {
        let centre = bottom + 1.5 * third;
        vec![(0..y.len()).min_by(|&a, &b| (y[a] - centre).abs().total_cmp(&(y[b] - centre).abs())).expect("not empty")]
    } else {
        middle
    };
    let interior = middle.iter().map(|&k| eps_s[k] * dy[k]).sum::<f64>() / middle.iter().map(|&k| dy[k]).sum::<f64>();
    Ok((first_below(y, dy, eps_s, 0.5 * interior, middle[middle.len() - 1]), interior))
}

/// Phase t/T of time `t` in [0, 1).
pub fn phase(t: f64, period: f64) -> f64 {
    let p = (t / period).rem_euclid(1.0);
    if p > 1.0 - 1e-9 {
        0.0
    } else {
        p
    }
}

/// Distance between two phases on the circle.
pub fn phase_distance(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(1.0);
    d.min(1.0 - d)
}

/// The snapshots (indices into `times`) at phase `target`: those within `tolerance` (in t/T) of it. An error
/// (of `--phases`, whose series the caller names, [`PostError::at`]) says which phases the run covers when none
/// is.
pub fn at_phase(times: &[f64], period: f64, target: f64, tolerance: f64) -> Result<Vec<usize>> {
    let phases = |message: String| PostError::Input { option: "--phases".into(), what: None, message };
    if !(0.0..1.0).contains(&target) {
        return Err(phases(format!("phase {target}: a phase t/T must be in [0, 1)")));
    }
    let hits: Vec<usize> =
        (0..times.len()).filter(|&i| phase_distance(phase(times[i], period), target) <= tolerance).collect();
    if hits.is_empty() {
        let (a, b) = (times.first().copied().unwrap_or(0.0) / period, times.last().copied().unwrap_or(0.0) / period);
        return Err(phases(format!(
            "phase {target}: no snapshot within ±{tolerance:.3} of it (the snapshots span t/T = {a:.4} to {b:.4} with period {period} s)"
        )));
    }
    Ok(hits)
}

/// Half the median spacing of `times` in units of `period`: the default tolerance of [`at_phase`].
pub fn default_tolerance(times: &[f64], period: f64) -> f64 {
    let gap = median_spacing(times);
    if gap > 0.0 {
        0.5 * gap / period * (1.0 + 1e-6)
    } else {
        1e-6
    }
}

/// Wave period k, from k T to (k + 1) T, and the samples in it: those with k T < t <= (k + 1) T (to 1e-6 T).
#[derive(Clone, Debug, PartialEq)]
pub struct Period {
    pub k: usize,
    pub samples: std::ops::Range<usize>,
}

/// The median spacing of the sample times `t` (s).
pub fn median_spacing(t: &[f64]) -> f64 {
    let mut gaps: Vec<f64> = t.windows(2).map(|w| w[1] - w[0]).filter(|g| *g > 0.0).collect();
    if gaps.is_empty() {
        return 0.0;
    }
    gaps.sort_by(f64::total_cmp);
    gaps[gaps.len() / 2]
}

/// The whole periods that the sample times `t` (increasing, s) cover: those whose first sample follows k T by at
/// most 1.5 times the median spacing of the samples and whose last sample is less than one spacing before
/// (k + 1) T (at it, to 1e-6 T, when the writes fall on the period's ends; half a spacing before when a run's
/// writes are offset from them, as after a change of its CFD step).
pub fn whole_periods(t: &[f64], period: f64) -> Vec<Period> {
    let index = |ti: f64| ((ti / period - 1e-6).ceil() - 1.0) as i64;
    let gap = median_spacing(t) * (1.0 + 1e-6);
    let mut out = Vec::new();
    let mut i = 0;
    while i < t.len() {
        let k = index(t[i]);
        let j = (i..t.len()).find(|&j| index(t[j]) != k).unwrap_or(t.len());
        let (start, end) = (k as f64 * period, (k + 1) as f64 * period);
        let short = end - t[j - 1];
        let ends = short <= 1e-6 * period || short < gap * (1.0 - 2e-6);
        if k >= 0 && ends && t[i] - start <= 1.5 * gap {
            out.push(Period { k: k as usize, samples: i..j });
        }
        i = j;
    }
    out
}

/// The mean of q over period `p` (the rectangle rule on the samples, each standing for the time back to the
/// sample before, in this period or the last one, or one median spacing where there is none): exact for a
/// periodic signal sampled uniformly, a trigonometric polynomial of lower degree than the samples per period,
/// whether the samples fall on the period's ends or are offset from them.
pub fn period_mean(t: &[f64], q: &[f64], p: &Period) -> f64 {
    let gap = median_spacing(t);
    let first = p.samples.start;
    let before_first = if first > 0 && t[first] - t[first - 1] <= 1.5 * gap { t[first - 1] } else { t[first] - gap };
    let mut sum = 0.0;
    for i in p.samples.clone() {
        let before = if i == first { before_first } else { t[i - 1] };
        sum += q[i] * (t[i] - before);
    }
    sum / (t[p.samples.end - 1] - before_first)
}

/// The automatic spin-up: the number of leading periods to skip, the first period k >= 1 whose figures (each of
/// `series` holds one per period of `periods`: the mean q_sf, the crest bed shear stress) the next period's all
/// change by less than `change` (relative, 0.1 for 10%) of them; consecutive periods only, and a figure that is
/// missing (NaN) does not settle. None when no pair of consecutive periods settles so.
pub fn spinup(periods: &[Period], series: &[&[f64]], change: f64) -> Option<usize> {
    let settles = |v: &[f64], j: usize| (v[j + 1] - v[j]).abs() < change * v[j].abs();
    (0..periods.len().saturating_sub(1))
        .filter(|&j| periods[j].k >= 1 && periods[j + 1].k == periods[j].k + 1)
        .find(|&j| series.iter().all(|v| settles(v, j)))
        .map(|j| periods[j].k)
}

/// The mean of `v` and its standard error std / sqrt(n) (the sample standard deviation, n − 1; NaN for n < 2).
pub fn mean_and_stderr(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    if v.len() < 2 {
        return (mean, f64::NAN);
    }
    let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bed(h: f64, n: usize, bed_layers: usize, u: f64) -> Layers {
        Layers {
            y: (0..n).map(|k| (k as f64 + 0.5) * h).collect(),
            dy: vec![h; n],
            volume: vec![h; n],
            eps_s: (0..n).map(|k| if k < bed_layers { 0.5 } else { 0.0 }).collect(),
            u_f: vec![u; n],
            u_s: vec![u; n],
            flux: (0..n).map(|k| if k < bed_layers { 0.5 * u } else { 0.0 }).collect(),
        }
    }

    #[test]
    fn transport_rate_of_a_uniform_sheet() {
        let l = bed(0.1, 20, 7, 2.0);
        let f = fluxes(&l, 0.08);
        assert!((f.q_sf - 0.5 * 2.0 * 0.7).abs() < 1e-12, "{f:?}");
        assert!((f.y_s - (0.65 + 0.84 * 0.1)).abs() < 1e-12, "{f:?}");
        assert_eq!((f.q_sf_grain_velocity, f.total_load), (f.q_sf, f.q_sf));
        let empty = bed(0.1, 20, 0, 2.0);
        assert_eq!(fluxes(&empty, 0.08).q_sf, 0.0);
    }

    #[test]
    fn eq9_stops_at_the_first_fall_below_the_threshold() {
        // eps_s 0.5 in 5 layers of 1 mm, then 0.1, 0.05, and a second rise of 0.2 above (a cloud): the cut lies
        // 0.4 mm above the centre of the 0.1 layer, so q_sf = U (5 * 0.5 + 0.9 * 0.1) mm; the cloud is in the
        // total load only
        let mut l = bed(1e-3, 12, 5, 0.0);
        l.eps_s[5..8].copy_from_slice(&[0.1, 0.05, 0.2]);
        let u = 1.5;
        l.u_f = vec![u; 12];
        l.u_s = vec![0.5 * u; 12];
        l.flux = l.eps_s.iter().map(|e| e * u).collect();
        let f = fluxes(&l, 0.08);
        assert!((f.y_s - 5.9e-3).abs() < 1e-15, "{f:?}");
        assert!((f.q_sf - u * (2.5 + 0.09) * 1e-3).abs() < 1e-15, "{f:?}");
        assert!((f.q_sf_grain_velocity - 0.5 * f.q_sf).abs() < 1e-15, "{f:?}");
        assert!((f.total_load - u * (2.5 + 0.1 + 0.05 + 0.2) * 1e-3).abs() < 1e-15, "{f:?}");
    }

    #[test]
    fn deposited_grains_keep_their_volume_and_the_bed_top_is_at_half_the_interior() {
        // 1 mm slabs over a 10 x 10 mm area; grains of d = 1 mm at random heights within 0.5 .. 9.5 mm, one
        // grain across the bottom face (half of it outside)
        let (lo, hi): (Vec<f64>, Vec<f64>) = (0..20).map(|k| (k as f64 * 1e-3, (k + 1) as f64 * 1e-3)).unzip();
        let volume = vec![1e-7; 20];
        let y: Vec<f64> = (0..200).map(|i| 0.5e-3 + 9e-3 * ((i as f64 * 0.618_034) % 1.0)).chain([0.0]).collect();
        let d = vec![1e-3; y.len()];
        let eps = deposit(&lo, &hi, &volume, &y, &d);
        let solid: f64 = eps.iter().zip(&volume).map(|(e, v)| e * v).sum();
        let grain = std::f64::consts::PI / 6.0 * 1e-9;
        assert!((solid / (200.5 * grain) - 1.0).abs() < 1e-12, "{solid}");
        // a profile of 0.6 up to 10 mm and 0 above, linear in between centres: half of 0.6 at 10 mm
        let yc: Vec<f64> = (0..20).map(|k| (k as f64 + 0.5) * 1e-3).collect();
        let step: Vec<f64> = yc.iter().map(|&y| if y < 10e-3 { 0.6 } else { 0.0 }).collect();
        let (top, interior) = bed_top(&yc, &[1e-3; 20], &step).unwrap();
        assert!((top - 10e-3).abs() < 1e-15 && (interior - 0.6).abs() < 1e-15, "{top} {interior}");
        assert!(bed_top(&yc, &[1e-3; 20], &[0.0; 20]).is_err());
    }

    #[test]
    fn period_means_of_a_sampled_wave_are_its_means() {
        // q = a_k + 3 sin(2 pi t / T) + cos(4 pi t / T) in period k, 40 samples per period from t = 0 over 3.5
        // periods: the whole periods are 0, 1, 2 and their means a_k
        let period = 2.0;
        let a = [4.0, 2.0, 2.1];
        let t: Vec<f64> = (0..=140).map(|i| i as f64 * period / 40.0).collect();
        let w = 2.0 * std::f64::consts::PI / period;
        let wave = |t: f64| {
            a[((t / period - 1e-9).ceil() as usize).saturating_sub(1).min(2)]
                + 3.0 * (w * t).sin()
                + (2.0 * w * t).cos()
        };
        let q: Vec<f64> = t.iter().map(|&t| wave(t)).collect();
        let p = whole_periods(&t, period);
        assert_eq!(p.iter().map(|p| p.k).collect::<Vec<_>>(), vec![0, 1, 2]);
        assert_eq!(p[0].samples, 1..41);
        let means: Vec<f64> = p.iter().map(|p| period_mean(&t, &q, p)).collect();
        for (m, a) in means.iter().zip(a) {
            assert!((m - a).abs() < 1e-12, "{means:?}");
        }
        // 2 -> 2.1 changes by 5%: spun up after period 0
        assert_eq!(spinup(&p, &[&means], 0.1), Some(1));
        assert_eq!(spinup(&p, &[&means], 0.01), None);
        // a second figure that settles only later, or is missing, holds the spin-up back
        assert_eq!(spinup(&p, &[&means, &[9.0, 5.0, 5.2]], 0.1), Some(1));
        assert_eq!(spinup(&p, &[&means, &[9.0, 5.0, 7.0]], 0.1), None);
        assert_eq!(spinup(&p, &[&means, &[9.0, f64::NAN, 5.0]], 0.1), None);
        // samples from t = T/40 on (a run's first write) still make period 0 whole; one missing end does not
        assert_eq!(whole_periods(&t[1..], period).len(), 3);
        assert_eq!(whole_periods(&t[..80], period).len(), 1);
        // writes offset by half a spacing from the period's ends (a run whose CFD step changed): the same periods
        // and means; without the last write the last period is not whole
        let t_off: Vec<f64> = (0..120).map(|i| (i as f64 + 0.5) * period / 40.0).collect();
        let q_off: Vec<f64> = t_off.iter().map(|&t| wave(t)).collect();
        let p_off = whole_periods(&t_off, period);
        assert_eq!(p_off.iter().map(|p| p.k).collect::<Vec<_>>(), vec![0, 1, 2]);
        for (p, a) in p_off.iter().zip(a) {
            assert!((period_mean(&t_off, &q_off, p) - a).abs() < 1e-12);
        }
        assert_eq!(whole_periods(&t_off[..119], period).len(), 2);
        let (m, e) = mean_and_stderr(&[1.0, 2.0, 3.0]);
        assert!((m - 2.0).abs() < 1e-15 && (e - (1.0f64 / 3.0).sqrt()).abs() < 1e-15);
    }

    #[test]
    fn phases_outside_the_run_are_named() {
        let times: Vec<f64> = (0..=10).map(|i| i as f64 * 0.1).collect(); // t/T up to 0.25 for T = 4
        assert_eq!(at_phase(&times, 4.0, 0.2, 0.0126).unwrap(), vec![8]);
        let msg = at_phase(&times, 4.0, 0.71, 0.0126).unwrap_err().to_string();
        assert!(msg.contains("0.71") && msg.contains("t/T = 0.0000 to 0.2500"), "{msg}");
    }

    #[test]
    fn phase_mean_averages_each_profile_on_the_same_layers() {
        let (a, b) = (bed(0.1, 4, 2, 1.0), bed(0.1, 4, 2, 3.0));
        let m = mean_of(&[a.clone(), b]);
        assert_eq!(m.y, a.y);
        assert_eq!(m.u_f, vec![2.0; 4]);
        assert_eq!(m.flux, vec![1.0, 1.0, 0.0, 0.0]);
        assert_eq!(m.eps_s, a.eps_s);
    }

    #[test]
    fn layers_group_equal_heights() {
        let l = layers_of(&[0.5, 0.1, 0.5, 0.1 + 1e-13, 0.3]);
        assert_eq!(l, vec![vec![1, 3], vec![4], vec![0, 2]]);
    }
}
