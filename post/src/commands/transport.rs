//! `sedi-post transport`: the transport rate q_sf(t), the fluxes beside it and their means over whole periods.

use super::fluid::{earlier, fluid_snapshots, layers_at, reference, same_bed_top};
use super::{bed_area, write_text, Result};
use crate::TransportArgs;
use sedipost::series::Series;
use sedipost::{eulerian, table};
use std::collections::BTreeMap;
use std::path::Path;

/// Writes transport.dat, with --period also transport_periods.dat, and transport_summary.txt; prints the summary.
pub fn run(args: TransportArgs) -> Result<()> {
    let TransportArgs { files, threshold, period, spinup, settle, bed_shear, bed, prior, out } = args;
    let s = Series::open(&files.files)?;
    let fl = fluid_snapshots(&s)?;
    let r = reference(&s, &fl, &bed)?;
    let area = bed_area(&s);
    let names = ["q_sf", "q_sf_grain_velocity", "grain_flux", "total_load"];
    let (mut t, mut ys, mut q): (Vec<f64>, Vec<f64>, [Vec<f64>; 4]) = Default::default();
    let mut summary_prior = None;
    if let Some(dir) = &prior.prior {
        let path = dir.join("transport.dat");
        let table = table::read(&path, "--prior")?;
        let col = |name| table.column(name, "--prior", &path);
        let snapshot_times: Vec<f64> = fl.with.iter().map(|&i| s.times()[i]).collect();
        let keep = earlier(col("t")?, &snapshot_times, &path)?;
        same_bed_top(col("y_s")?, col("y_s_rel")?, keep, r.y0, &path)?;
        t.extend_from_slice(&col("t")?[..keep]);
        ys.extend_from_slice(&col("y_s")?[..keep]);
        for (c, name) in q.iter_mut().zip(names) {
            c.extend_from_slice(&col(name)?[..keep]);
        }
        summary_prior = Some(format!("prior {keep} earlier times from {}", path.display()));
    }
    for &i in &fl.with {
        let f = eulerian::fluxes(&layers_at(&s, &fl, i)?, threshold);
        let g = eulerian::grain_flux(&s.particles(i)?, area);
        t.push(s.times()[i]);
        ys.push(f.y_s);
        for (c, v) in q.iter_mut().zip([f.q_sf, f.q_sf_grain_velocity, g, f.total_load]) {
            c.push(v);
        }
    }
    let mut summary = vec![
        format!("source {}", s.label()),
        format!("files {}", s.files().len()),
        format!("snapshots {}", fl.with.len()),
        format!("threshold {threshold}"),
        format!("y0 {:e}", r.y0),
        format!("d {:e}", r.d),
    ];
    summary.extend(summary_prior.clone());
    let source = summary_prior.as_ref().map_or(s.label(), |p| format!("{} ({p})", s.label()));
    let comments = vec![
        format!("sedi-post transport {source}: fluxes in m^2/s"),
        format!("q_sf: Eq. 9, eps_s U_f,x from the bottom to y_s, the first height where eps_s < {threshold}; q_sf_grain_velocity: eps_s U_s,x to y_s; grain_flux: sum of V_p u_x / bed area ({area:e} m^2); total_load: eps_s U_f,x over the whole column"),
        r.comment.clone(),
    ];
    let phase: Vec<f64> = t.iter().map(|&ti| period.map_or(f64::NAN, |p| ti / p)).collect();
    let y_rel: Vec<f64> = ys.iter().map(|y| y - r.y0).collect();
    table::write(
        &out.join("transport.dat"),
        &comments,
        &["t", "t_over_T", "y_s", "y_s_rel", "q_sf", "q_sf_grain_velocity", "grain_flux", "total_load"],
        &[&t, &phase, &ys, &y_rel, &q[0], &q[1], &q[2], &q[3]],
    )?;
    if let Some(period) = period {
        let crests = bed_shear.as_deref().map(crest_bed_shear).transpose()?;
        summary.extend(periods(&t, &q, &names, period, crests.as_ref(), spinup, settle, &out)?);
    }
    out!("{}", summary.join("\n"));
    write_text(&out.join("transport_summary.txt"), &summary)?;
    Ok(())
}

/// Each period's crest bed shear stress (Pa) from `path`, a table with the columns `period` (k) and
/// `crest_bed_shear` (tools/bed-shear.py writes it); `periods` takes those of the whole periods.
fn crest_bed_shear(path: &Path) -> Result<BTreeMap<usize, f64>> {
    let t = table::read(path, "--bed-shear")?;
    let k = t.column("period", "--bed-shear", path)?;
    let crest = t.column("crest_bed_shear", "--bed-shear", path)?;
    Ok(k.iter().zip(crest).map(|(&k, &c)| (k.round() as usize, c)).collect())
}

/// The per-period part of `transport`: each whole period's means of the quantities `q` (named `names`), and with
/// `crests` each period's crest bed shear stress, into transport_periods.dat; the spin-up (given, or automatic: on
/// q_sf = q[0], and on the crests where given, with relative change `settle`), and the summary lines: the net rate
/// of each quantity over the measured periods with its standard error.
#[allow(clippy::too_many_arguments)]
fn periods(
    t: &[f64],
    q: &[Vec<f64>],
    names: &[&str],
    period: f64,
    crests: Option<&BTreeMap<usize, f64>>,
    spinup: Option<usize>,
    settle: f64,
    out: &Path,
) -> Result<Vec<String>> {
    let whole = eulerian::whole_periods(t, period);
    let means: Vec<Vec<f64>> =
        q.iter().map(|qi| whole.iter().map(|p| eulerian::period_mean(t, qi, p)).collect()).collect();
    let crest: Option<Vec<f64>> =
        crests.map(|c| whole.iter().map(|p| c.get(&p.k).copied().unwrap_or(f64::NAN)).collect());
    let mut lines = vec![format!("period {period:e}"), format!("whole_periods {}", whole.len())];
    let settled = if crest.is_some() {
        "mean q_sf and crest bed shear stress the next period's are"
    } else {
        "mean q_sf the next period's is"
    };
    let skip = match spinup {
        Some(n) => {
            lines.push(format!("spinup_periods {n} given"));
            Some(n)
        }
        None => {
            let mut series: Vec<&[f64]> = vec![&means[0]];
            series.extend(crest.as_deref());
            let found = eulerian::spinup(&whole, &series, settle);
            lines.push(match found {
                Some(n) => {
                    format!("spinup_periods {n} automatic: period {n} is the first (>= 1) whose {settled} within {settle} of")
                }
                None => format!(
                    "spinup_periods none automatic: no period >= 1 whose {settled} within {settle} of ({} whole periods)",
                    whole.len()
                ),
            });
            found
        }
    };
    let measured: Vec<bool> = whole.iter().map(|p| skip.is_some_and(|n| p.k >= n)).collect();
    let n = measured.iter().filter(|&&m| m).count();
    lines.push(format!("periods_measured {n}"));
    for (name, m) in names.iter().zip(&means) {
        let values: Vec<f64> = m.iter().zip(&measured).filter(|(_, &k)| k).map(|(v, _)| *v).collect();
        let (mean, err) = if values.is_empty() { (f64::NAN, f64::NAN) } else { eulerian::mean_and_stderr(&values) };
        lines.push(format!("net_{name} {mean:e} {err:e}"));
    }
    let col = |f: &dyn Fn(usize) -> f64| (0..whole.len()).map(f).collect::<Vec<f64>>();
    let mut columns = vec![
        col(&|j| whole[j].k as f64),
        col(&|j| whole[j].k as f64 * period),
        col(&|j| (whole[j].k + 1) as f64 * period),
        col(&|j| whole[j].samples.len() as f64),
        col(&|j| f64::from(u8::from(measured[j]))),
    ];
    columns.extend(means.iter().cloned());
    let mut header = vec!["period", "t_start", "t_end", "samples", "measured"];
    header.extend(names);
    if let Some(c) = crest {
        columns.push(c);
        header.push("crest_bed_shear");
    }
    let refs: Vec<&[f64]> = columns.iter().map(|c| c.as_slice()).collect();
    let comments = vec![format!("sedi-post transport: the mean of each quantity (m^2/s) over each whole period of {period} s (the rectangle rule on the snapshots); measured: after the spin-up{}", if crests.is_some() { "; crest_bed_shear: the period's largest bed shear stress (Pa, from --bed-shear; nan where it has none)" } else { "" })];
    table::write(&out.join("transport_periods.dat"), &comments, &header, &refs)?;
    Ok(lines)
}
