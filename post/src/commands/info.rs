//! `sedi-post info`: the series' files and snapshots.

use super::Result;
use crate::Files;
use sedipost::series::Series;

/// Lists the box, the fluid mesh, each file with the snapshots that count and each snapshot.
pub fn run(files: Files) -> Result<()> {
    let s = Series::open(&files.files)?;
    let info = s.info();
    out!(
        "box {:?} .. {:?}, periodic {:?}, gravity {:?}",
        info.sim_box.lo,
        info.sim_box.hi,
        info.sim_box.periodic,
        info.gravity
    );
    out!("fluid mesh: {}", s.mesh().map_or("none".into(), |m| format!("{} cells", m.volume.len())));
    out!("# file snapshots_counted snapshots_held path");
    for (f, path) in s.files().iter().enumerate() {
        let (c, h) = s.counted(f);
        out!("{f} {c} {h} {}", path.display());
    }
    out!("# index time particles fluid contacts");
    for i in 0..s.len() {
        let n = s.particle_count(i)?;
        let fluid = s.fluid(i)?.is_some();
        let contacts = s.contacts(i)?.map_or(0, |c| c.len());
        out!("{i} {:e} {n} {} {contacts}", s.times()[i], if fluid { "yes" } else { "no" });
    }
    Ok(())
}
