//! `sedi-post micro`: the micromechanics of one snapshot, per grain and summarised.

use super::sample::sample;
use super::{pick, write_text, Result};
use crate::MicroArgs;
use mpi::topology::SimpleCommunicator;
use sedibridge::geom::Vector3;
use sedipost::series::Series;
use sedipost::{micro, table};

/// Writes micro_<i>.dat (per grain) and micro_<i>_summary.txt of the picked snapshot, and prints the summary.
pub fn run(args: MicroArgs, world: &SimpleCommunicator) -> Result<()> {
    let MicroArgs { files, pick: which, grains: g, fluid_density, out } = args;
    let s = Series::open(&files.files)?;
    let i = pick(&s, &which)?;
    let sm = sample(&s, i, &g, world, &out)?;
    let p = &sm.p;
    let gravity = Vector3::from(s.info().gravity).norm();
    let col = |f: &dyn Fn(usize) -> f64| (0..p.len()).map(f).collect::<Vec<f64>>();
    let comments = vec![
        format!("sedi-post micro {}", s.name(i)),
        "mobile: 1 unless the type is in --fixed-types; cn: counted contacts (not fixed-fixed); resultant = |sum of contact forces| / (m |g|); normal_sum = sum of |F_n| / (m |g|)".into(),
    ];
    table::write(
        &out.join(format!("micro_{i}.dat")),
        &comments,
        &["tag", "type", "mobile", "d", "x", "y", "z", "voronoi", "cn", "resultant", "normal_sum"],
        &[
            &col(&|k| f64::from(p.tag[k])),
            &col(&|k| f64::from(p.kind[k])),
            &col(&|k| f64::from(u8::from(sm.mobile[k]))),
            &p.d,
            &col(&|k| p.x[k][0]),
            &col(&|k| p.x[k][1]),
            &col(&|k| p.x[k][2]),
            &sm.voronoi,
            &col(&|k| f64::from(sm.loads.cn[k])),
            &sm.loads.resultant,
            &sm.loads.normal_sum,
        ],
    )?;
    let mobile: Vec<usize> = (0..p.len()).filter(|&k| sm.mobile[k]).collect();
    let interior: Vec<usize> = (0..p.len()).filter(|&k| sm.interior[k]).collect();
    let submerged = |k: usize| (p.mass(k) - fluid_density * p.volume(k)) * gravity;
    let mut summary = vec![
        format!("snapshot {i}"),
        format!("time {:e}", s.times()[i]),
        format!("source {}", s.name(i)),
        format!("particles {}", p.len()),
        format!("mobile_particles {}", mobile.len()),
        format!("fixed_particles {}", p.len() - mobile.len()),
        format!("contacts {}", sm.contacts.len()),
        format!("contacts_fixed_fixed {}", sm.counted.fixed_fixed),
        format!("contacts_counted {}", sm.counted.contact.len()),
        format!("contacts_compressive {}", sm.forces.over_weight.len()),
        format!("contacts_tensile {}", sm.forces.tensile),
        format!("contacts_zero {}", sm.forces.zero),
        format!("mean_voronoi {:e}", mean(mobile.iter().map(|&k| sm.voronoi[k]))),
        format!("mean_cn {:e}", mean(mobile.iter().map(|&k| f64::from(sm.loads.cn[k])))),
        format!("bed_surface {:e}", sm.surface),
        format!("interior_particles {}", interior.len()),
        format!("interior_mean_voronoi {:e}", mean(interior.iter().map(|&k| sm.voronoi[k]))),
        format!("interior_mean_cn {:e}", mean(interior.iter().map(|&k| f64::from(sm.loads.cn[k])))),
        format!("interior_mean_resultant {:e}", mean(interior.iter().map(|&k| sm.loads.resultant[k]))),
        format!("interior_mean_normal_sum {:e}", mean(interior.iter().map(|&k| sm.loads.normal_sum[k]))),
        format!("median_contact_force {:e}", micro::median(&sm.forces.over_weight)),
        format!(
            "median_resultant {:e}",
            micro::median(&mobile.iter().map(|&k| sm.loads.resultant[k]).collect::<Vec<_>>())
        ),
        format!("fluid_density {fluid_density:e}"),
        format!(
            "median_resultant_over_submerged_weight {:e}",
            micro::median(
                &mobile.iter().map(|&k| sm.loads.resultant[k] * p.mass(k) * gravity / submerged(k)).collect::<Vec<_>>()
            )
        ),
    ];
    if !g.fixed_types.is_empty() {
        let f = micro::force_on(&sm.contacts, &sm.counted, |k| !sm.mobile[k]);
        summary.push(format!("support_force {:e} {:e} {:e}", f[0], f[1], f[2]));
        summary.push(format!("supported_weight {:e}", mobile.iter().map(|&k| p.mass(k) * gravity).sum::<f64>()));
        summary.push(format!("supported_submerged_weight {:e}", mobile.iter().map(|&k| submerged(k)).sum::<f64>()));
    }
    out!("{}", summary.join("\n"));
    write_text(&out.join(format!("micro_{i}_summary.txt")), &summary)?;
    Ok(())
}

/// The mean of `v`; NaN if it is empty.
fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        s / n as f64
    }
}
