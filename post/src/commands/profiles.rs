//! `sedi-post profiles`: the horizontally averaged profiles at given wave phases.

use super::fluid::{fluid_snapshots, prior_note, reference, Timeline};
use super::{after_spinup, phase_name, Result};
use crate::ProfilesArgs;
use sedipost::series::Series;
use sedipost::{eulerian, table};

/// Writes profiles_phase_<phase>.dat for each phase: the mean over the periods from the spin-up on.
pub fn run(args: ProfilesArgs) -> Result<()> {
    let ProfilesArgs { files, timing, phases, bed, prior, out } = args;
    let s = Series::open(&files.files)?;
    let fl = fluid_snapshots(&s)?;
    let r = reference(&s, &fl, &bed)?;
    let line = Timeline::new(&s, &fl, r.y0, &prior)?;
    let with = after_spinup(&line.times, timing.period, timing.spinup);
    let times: Vec<f64> = with.iter().map(|&j| line.times[j]).collect();
    let tol = timing.tolerance.unwrap_or_else(|| eulerian::default_tolerance(&times, timing.period));
    for &ph in &phases {
        let hits = eulerian::at_phase(&times, timing.period, ph, tol).map_err(|e| e.at(s.label()))?;
        let at_phase = hits.iter().map(|&h| line.layers(&s, &fl, with[h])).collect::<Result<Vec<_>>>()?;
        let m = eulerian::mean_of(&at_phase);
        let y_rel: Vec<f64> = m.y.iter().map(|y| y - r.y0).collect();
        let comments = vec![
            format!(
                "sedi-post profiles {}{}: phase t/T = {ph} (period {} s), mean of {} snapshots at t = {:?} s",
                s.label(),
                prior_note(&line, &prior),
                timing.period,
                hits.len(),
                hits.iter().map(|&h| times[h]).collect::<Vec<_>>()
            ),
            r.comment.clone(),
        ];
        table::write(
            &out.join(format!("profiles_phase_{}.dat", phase_name(ph))),
            &comments,
            &["y", "y_rel", "dy", "eps_s", "U_fx", "U_sx", "phi"],
            &[&m.y, &y_rel, &m.dy, &m.eps_s, &m.u_f, &m.u_s, &m.flux],
        )?;
    }
    out!("{}\nwrote {} phase profiles to {}", r.comment, phases.len(), out.display());
    Ok(())
}
