//! Horizontally averaged fluid profiles, phase averages over wave periods, and the transport rate q_sf.
//!
//! The cells of a layer share their centre height (the paper's meshes are structured in y); a layer's value is
//! the volume-weighted mean over its cells, and its thickness the mean vertical extent of its cells.

/// One horizontal layer of cells: its centre height and thickness (m), the volume-weighted means of eps_s, the
/// streamwise fluid velocity U_f,x and solid velocity U_s,x (m/s), and the sediment flux phi = eps_s U_f,x (m/s;
/// the paper's definition, the mean of the cells' products).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Layers {
    pub y: Vec<f64>,
    pub dy: Vec<f64>,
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
    let (lo, hi) = (centre_y.iter().cloned().fold(f64::INFINITY, f64::min), centre_y.iter().cloned().fold(f64::NEG_INFINITY, f64::max));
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
pub fn average(layers: &[Vec<usize>], centre_y: &[f64], volume: &[f64], height: &[f64], eps_s: &[f64], u_x: &[f64], us_x: &[f64]) -> Layers {
    let mut out = Layers::default();
    for cells in layers {
        let v: f64 = cells.iter().map(|&c| volume[c]).sum();
        let mean = |f: &dyn Fn(usize) -> f64| cells.iter().map(|&c| volume[c] * f(c)).sum::<f64>() / v;
        out.y.push(centre_y[cells[0]]);
        out.dy.push(cells.iter().map(|&c| height[c]).sum::<f64>() / cells.len() as f64);
        out.eps_s.push(mean(&|c| eps_s[c]));
        out.u_f.push(mean(&|c| u_x[c]));
        out.u_s.push(mean(&|c| us_x[c]));
        out.flux.push(mean(&|c| eps_s[c] * u_x[c]));
    }
    out
}

/// The transport rate q_sf = ∫ phi dy (m^2/s, the paper's Eq. 9) from the bottom up to the height where the
/// solid fraction first falls below `threshold` (0.08 in the paper), found by linear interpolation between layer
/// centres; phi is constant over each layer. Zero when the lowest layer is already below the threshold.
pub fn transport_rate(l: &Layers, threshold: f64) -> (f64, f64) {
    let Some(k) = l.eps_s.iter().position(|&e| e < threshold) else {
        // solid everywhere up to the top: integrate the whole column
        let top = l.y.last().map_or(0.0, |y| y + 0.5 * l.dy[l.dy.len() - 1]);
        return (l.flux.iter().zip(&l.dy).map(|(f, d)| f * d).sum(), top);
    };
    if k == 0 {
        return (0.0, l.y[0] - 0.5 * l.dy[0]);
    }
    let (e0, e1) = (l.eps_s[k - 1], l.eps_s[k]);
    let ys = l.y[k - 1] + (e0 - threshold) / (e0 - e1) * (l.y[k] - l.y[k - 1]);
    let mut q = 0.0;
    for j in 0..=k {
        let (lo, hi) = (l.y[j] - 0.5 * l.dy[j], l.y[j] + 0.5 * l.dy[j]);
        q += l.flux[j] * (hi.min(ys) - lo).max(0.0);
    }
    (q, ys)
}

/// Phase t/T of time `t` in [0, 1).
pub fn phase(t: f64, period: f64) -> f64 {
    let p = (t / period).rem_euclid(1.0);
    if p > 1.0 - 1e-9 { 0.0 } else { p }
}

/// Distance between two phases on the circle.
pub fn phase_distance(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(1.0);
    d.min(1.0 - d)
}

/// The snapshots (indices into `times`) at phase `target`: those within `tolerance` (in t/T) of it. An error
/// says which phases the run covers when none is.
pub fn at_phase(times: &[f64], period: f64, target: f64, tolerance: f64) -> Result<Vec<usize>, String> {
    if !(0.0..1.0).contains(&target) {
        return Err(format!("phase {target}: a phase t/T must be in [0, 1)"));
    }
    let hits: Vec<usize> = (0..times.len()).filter(|&i| phase_distance(phase(times[i], period), target) <= tolerance).collect();
    if hits.is_empty() {
        let (a, b) = (times.first().copied().unwrap_or(0.0) / period, times.last().copied().unwrap_or(0.0) / period);
        return Err(format!(
            "phase {target}: no snapshot within ±{tolerance:.3} of it (the snapshots span t/T = {a:.4} to {b:.4} with period {period} s)"
        ));
    }
    Ok(hits)
}

/// Half the median spacing of `times` in units of `period`: the default tolerance of [`at_phase`].
pub fn default_tolerance(times: &[f64], period: f64) -> f64 {
    let mut gaps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).filter(|g| *g > 0.0).collect();
    if gaps.is_empty() {
        return 1e-6;
    }
    gaps.sort_by(f64::total_cmp);
    0.5 * gaps[gaps.len() / 2] / period * (1.0 + 1e-6)
}

/// The net transport rate (m^2/s): the mean of q_sf(t) over the largest whole number of periods that the samples
/// span from the first, by the trapezoidal rule (exact for a periodic signal sampled uniformly). None when the
/// samples span less than one period.
pub fn net_rate(t: &[f64], q: &[f64], period: f64) -> Option<(f64, usize)> {
    let t0 = *t.first()?;
    let span = t.last()? - t0;
    let n = (span / period + 1e-6).floor() as usize;
    if n == 0 {
        return None;
    }
    let end = t0 + n as f64 * period;
    let last = t.iter().position(|&ti| ti > end + 1e-6 * period).unwrap_or(t.len());
    let integral: f64 = (1..last).map(|i| 0.5 * (q[i] + q[i - 1]) * (t[i] - t[i - 1])).sum();
    Some((integral / (t[last - 1] - t0), n))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bed(h: f64, n: usize, bed_layers: usize, u: f64) -> Layers {
        Layers {
            y: (0..n).map(|k| (k as f64 + 0.5) * h).collect(),
            dy: vec![h; n],
            eps_s: (0..n).map(|k| if k < bed_layers { 0.5 } else { 0.0 }).collect(),
            u_f: vec![u; n],
            u_s: vec![u; n],
            flux: (0..n).map(|k| if k < bed_layers { 0.5 * u } else { 0.0 }).collect(),
        }
    }

    #[test]
    fn transport_rate_of_a_uniform_sheet() {
        let (q, ys) = transport_rate(&bed(0.1, 20, 7, 2.0), 0.08);
        assert!((q - 0.5 * 2.0 * 0.7).abs() < 1e-12, "{q}");
        assert!((ys - (0.65 + 0.84 * 0.1)).abs() < 1e-12, "{ys}");
        assert_eq!(transport_rate(&bed(0.1, 20, 0, 2.0), 0.08).0, 0.0);
    }

    #[test]
    fn net_rate_of_a_sampled_wave_is_its_mean() {
        // q = 1 + 3 sin(2 pi t / T) + cos(4 pi t / T), 40 samples per period over 2.5 periods: the mean over 2
        // whole periods is 1
        let period = 2.0;
        let t: Vec<f64> = (0..=100).map(|i| i as f64 * period / 40.0).collect();
        let w = 2.0 * std::f64::consts::PI / period;
        let q: Vec<f64> = t.iter().map(|t| 1.0 + 3.0 * (w * t).sin() + (2.0 * w * t).cos()).collect();
        let (rate, n) = net_rate(&t, &q, period).unwrap();
        assert_eq!(n, 2);
        assert!((rate - 1.0).abs() < 1e-12, "{rate}");
        assert!(net_rate(&t[..30], &q[..30], period).is_none());
    }

    #[test]
    fn phases_outside_the_run_are_named() {
        let times: Vec<f64> = (0..=10).map(|i| i as f64 * 0.1).collect(); // t/T up to 0.25 for T = 4
        assert_eq!(at_phase(&times, 4.0, 0.2, 0.0126).unwrap(), vec![8]);
        let msg = at_phase(&times, 4.0, 0.71, 0.0126).unwrap_err();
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
