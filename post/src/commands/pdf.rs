//! `sedi-post pdf`: probability densities of the grains' micromechanics at given wave phases.

use super::sample::{sample, Sample};
use super::{after_spinup, phase_name, write_text, Result};
use crate::PdfArgs;
use mpi::topology::SimpleCommunicator;
use sedipost::error::PostError;
use sedipost::series::Series;
use sedipost::{eulerian, micro, table};
use std::path::Path;

/// Writes the densities and the summary of each phase (see [`write_pdfs`]) over the snapshots with contacts from
/// the spin-up on.
pub fn run(args: PdfArgs, world: &SimpleCommunicator) -> Result<()> {
    let PdfArgs { files, timing, phases, grains: g, out } = args;
    let s = Series::open(&files.files)?;
    let mut with_contacts = Vec::new();
    for i in 0..s.len() {
        if s.contacts(i)?.is_some() {
            with_contacts.push(i);
        }
    }
    let times_all: Vec<f64> = with_contacts.iter().map(|&i| s.times()[i]).collect();
    let with_contacts: Vec<usize> =
        after_spinup(&times_all, timing.period, timing.spinup).into_iter().map(|k| with_contacts[k]).collect();
    if with_contacts.is_empty() {
        return Err(PostError::data(
            s.label(),
            format!("no snapshot from t = {} s on holds contacts", timing.spinup as f64 * timing.period),
        ));
    }
    let times: Vec<f64> = with_contacts.iter().map(|&i| s.times()[i]).collect();
    let tol = timing.tolerance.unwrap_or_else(|| eulerian::default_tolerance(&times, timing.period));
    for &ph in &phases {
        let hits = eulerian::at_phase(&times, timing.period, ph, tol)
            .map_err(|e| e.at(format_args!("{}: snapshots with contacts", s.label())))?;
        let samples =
            hits.iter().map(|&h| sample(&s, with_contacts[h], &g, world, &out)).collect::<Result<Vec<_>>>()?;
        write_pdfs(
            &samples,
            &format!(
                "sedi-post pdf {}: phase {ph}, snapshots at t = {:?} s",
                s.label(),
                hits.iter().map(|&h| times[h]).collect::<Vec<_>>()
            ),
            &phase_name(ph),
            &out,
        )?;
    }
    out!("wrote probability densities at {} phase(s) to {}", phases.len(), out.display());
    Ok(())
}

/// The densities of `pdf` over the mobile grains (and their counted contacts) of `samples`, into the tables of
/// phase `name`, with a summary of the counts and the peaks.
fn write_pdfs(samples: &[Sample], what: &str, name: &str, out: &Path) -> Result<()> {
    let pick = |f: &dyn Fn(&Sample, usize) -> Option<f64>| -> Vec<f64> {
        samples.iter().flat_map(|sm| (0..sm.p.len()).filter_map(move |k| f(sm, k))).collect()
    };
    let mobile = |f: fn(&Sample, usize) -> f64| pick(&|sm, k| sm.mobile[k].then(|| f(sm, k)));
    let interior = |f: fn(&Sample, usize) -> f64| pick(&|sm, k| sm.interior[k].then(|| f(sm, k)));
    let (vor, vor_in) = (mobile(|sm, k| sm.voronoi[k]), interior(|sm, k| sm.voronoi[k]));
    let (cn, cn_in) = (mobile(|sm, k| f64::from(sm.loads.cn[k])), interior(|sm, k| f64::from(sm.loads.cn[k])));
    let resultant = mobile(|sm, k| sm.loads.resultant[k]);
    let normal_sum = mobile(|sm, k| sm.loads.normal_sum[k]);
    let forces: Vec<f64> = samples.iter().flat_map(|sm| sm.forces.over_weight.iter().copied()).collect();
    let count = |f: fn(&Sample) -> usize| samples.iter().map(f).sum::<usize>();
    let comments = vec![
        format!("{what}: {} mobile grains ({} interior), {} counted contacts", vor.len(), vor_in.len(), forces.len()),
        "over the mobile grains; F_n / m g per compressive contact with at least one mobile grain, m g the mean weight of the pair".into(),
    ];
    let (vx, vp, _) = micro::density(&vor, 0.0, 1.0, 200);
    let (_, vpi, _) = micro::density(&vor_in, 0.0, 1.0, 200);
    table::write(
        &out.join(format!("pdf_voronoi_phase_{name}.dat")),
        &comments,
        &["voronoi", "pdf", "pdf_interior"],
        &[&vx, &vp, &vpi],
    )?;
    let cmax = cn.iter().cloned().fold(12.0, f64::max);
    let (cx, cp, _) = micro::density(&cn, -0.5, cmax + 0.5, cmax as usize + 1);
    let (_, cpi, _) = micro::density(&cn_in, -0.5, cmax + 0.5, cmax as usize + 1);
    table::write(
        &out.join(format!("pdf_cn_phase_{name}.dat")),
        &comments,
        &["cn", "pdf", "pdf_interior"],
        &[&cx, &cp, &cpi],
    )?;
    let (fx, fp) = micro::linear_density(&forces, 0.5);
    table::write(
        &out.join(format!("pdf_contact_force_phase_{name}.dat")),
        &comments,
        &["fn_over_mg", "pdf"],
        &[&fx, &fp],
    )?;
    let (lx, lp) = micro::log_density(&forces, 0.05);
    let lf: Vec<f64> = lx.iter().map(|x| 10f64.powf(*x)).collect();
    table::write(
        &out.join(format!("pdf_contact_force_log_phase_{name}.dat")),
        &comments,
        &["log10_fn_over_mg", "fn_over_mg", "pdf_per_log10"],
        &[&lx, &lf, &lp],
    )?;
    let (rx, rp) = micro::linear_density(&resultant, 0.01);
    table::write(&out.join(format!("pdf_resultant_phase_{name}.dat")), &comments, &["resultant", "pdf"], &[&rx, &rp])?;
    let (nx, np) = micro::linear_density(&normal_sum, 1.0);
    table::write(
        &out.join(format!("pdf_normal_sum_phase_{name}.dat")),
        &comments,
        &["normal_sum", "pdf"],
        &[&nx, &np],
    )?;
    let (bx, bm, bc) = micro::binned_mean(&vor, &cn, 0.0, 1.0, 50);
    let bc: Vec<f64> = bc.iter().map(|&c| c as f64).collect();
    table::write(
        &out.join(format!("cn_vs_voronoi_phase_{name}.dat")),
        &comments,
        &["voronoi", "mean_cn", "grains"],
        &[&bx, &bm, &bc],
    )?;
    let summary = vec![
        format!("source {what}"),
        format!("snapshots {}", samples.len()),
        format!("mobile_grains {}", vor.len()),
        format!("interior_grains {}", vor_in.len()),
        format!("contacts {}", count(|sm| sm.contacts.len())),
        format!("contacts_fixed_fixed {}", count(|sm| sm.counted.fixed_fixed)),
        format!("contacts_counted {}", count(|sm| sm.counted.contact.len())),
        format!("contacts_compressive {}", forces.len()),
        format!("contacts_tensile {}", count(|sm| sm.forces.tensile)),
        format!("contacts_zero {}", count(|sm| sm.forces.zero)),
        format!("voronoi_peak {:e}", micro::peak(&vx, &vp)),
        format!("voronoi_peak_interior {:e}", micro::peak(&vx, &vpi)),
        format!("cn_peak {:e}", micro::peak(&cx, &cp)),
        format!("cn_peak_interior {:e}", micro::peak(&cx, &cpi)),
        format!("contact_force_peak_linear {:e}", micro::peak(&fx, &fp)),
        format!("contact_force_peak_log {:e}", 10f64.powf(micro::peak(&lx, &lp))),
        format!("contact_force_median {:e}", micro::median(&forces)),
        format!("resultant_median {:e}", micro::median(&resultant)),
    ];
    write_text(&out.join(format!("pdf_summary_phase_{name}.txt")), &summary)
}
