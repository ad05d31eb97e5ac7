//! Routing grains between LAMMPS's decomposition and OpenFOAM's. The two codes decompose space independently, so
//! at every coupling step each grain goes from its LAMMPS owner rank to the fluid ranks whose part of the mesh may
//! hold it ([`route`]), and its force comes back ([`reply`]).
//!
//! The protocol of [`route`], with one typed record per message, every message sized by counts:
//! 1. each owner sends each grain's [`GrainState`] to the ranks whose mesh box contains it (usually one; two or
//!    more on a border);
//! 2. those ranks look for its cell and answer with the cell, or −1;
//! 3. the owner picks the lowest rank that found it and tells every candidate whether it was chosen;
//! 4. the chosen rank keeps the grain. A grain that no rank's cells hold has left the fluid mesh: through an
//!    outlet patch if a rank had it in a cell on one at the last step (it is then removed, see
//!    [`Census`]), and otherwise it is an error that names it (the same on every rank, after the collectives,
//!    so that none waits for another). The global counts are checked at every step: no grain is lost or coupled
//!    twice.

use crate::closures::HeldForce;
use crate::error::{BridgeError, Result};
use crate::geom::{sphere_volume, SimulationBox};
use crate::host::{ForceTable, LocalAtoms};
use crate::io::timing::{SediTimer, Stopwatch, Timers};
use crate::parallel::{all_gather, all_to_all, Comm, RankBoxes};
use bytemuck::{Pod, Zeroable};

/// One grain's state as its LAMMPS owner rank sends it to the fluid ranks that may hold it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GrainState {
    /// LAMMPS's atom tag
    pub tag: i64,
    /// position (m), mapped into the periodic box
    pub x: [f64; 3],
    /// velocity (m/s)
    pub v: [f64; 3],
    /// radius (m) and mass (kg)
    pub radius: f64,
    pub mass: f64,
}

/// A grain's held force on its way back to the LAMMPS rank that owns it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
struct ForceReply {
    tag: i64,
    held: HeldForce,
}

/// The particles this rank couples in a CFD step (those in its part of the fluid mesh), sorted by tag.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Particles {
    pub tag: Vec<i32>,
    /// position (m), mapped into the periodic box
    pub x: Vec<[f64; 3]>,
    /// velocity (m/s)
    pub v: Vec<[f64; 3]>,
    /// diameter (m)
    pub d: Vec<f64>,
    /// density (kg/m^3)
    pub rho: Vec<f64>,
    /// the local cell holding it
    pub cell: Vec<u32>,
    /// the LAMMPS rank that owns it, where its force goes
    pub lammps_rank: Vec<i32>,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.tag.len()
    }
    pub fn is_empty(&self) -> bool {
        self.tag.is_empty()
    }

    /// Add a routed grain, its cell here and the LAMMPS rank it came from.
    fn push(&mut self, g: &GrainState, cell: u32, lammps_rank: i32) {
        let d = 2.0 * g.radius;
        self.tag.push(g.tag as i32);
        self.x.push(g.x);
        self.v.push(g.v);
        self.d.push(d);
        self.rho.push(g.mass / sphere_volume(d));
        self.cell.push(cell);
        self.lammps_rank.push(lammps_rank);
    }

    /// The same particles, ordered by tag (so that output and summation orders do not depend on the routing).
    fn sorted_by_tag(self) -> Particles {
        let mut order: Vec<usize> = (0..self.len()).collect();
        order.sort_unstable_by_key(|&i| self.tag[i]);
        Particles {
            tag: order.iter().map(|&i| self.tag[i]).collect(),
            x: order.iter().map(|&i| self.x[i]).collect(),
            v: order.iter().map(|&i| self.v[i]).collect(),
            d: order.iter().map(|&i| self.d[i]).collect(),
            rho: order.iter().map(|&i| self.rho[i]).collect(),
            cell: order.iter().map(|&i| self.cell[i]).collect(),
            lammps_rank: order.iter().map(|&i| self.lammps_rank[i]).collect(),
        }
    }
}

/// The coupling step a routing belongs to, for its messages.
#[derive(Clone, Copy, Debug)]
pub struct StepAt {
    /// the CFD step and its simulated time (s)
    pub step: u64,
    pub time: f64,
}

/// LAMMPS's atoms on this rank as routing records: finite state, positive radius and mass (atom style sphere),
/// positions mapped into the periodic box (LAMMPS remaps its atoms only when it rebuilds its neighbour lists).
pub fn owned_grains(local: &LocalAtoms, sim_box: Option<&SimulationBox>) -> Result<Vec<GrainState>> {
    (0..local.tag.len())
        .map(|i| {
            let tag = local.tag[i].into();
            if local.x[i].iter().chain(&local.v[i]).any(|c| !c.is_finite()) {
                return Err(BridgeError::Particle {
                    tag,
                    message: format!("non-finite state from LAMMPS: x = {:?}, v = {:?}", local.x[i], local.v[i]),
                });
            }
            let (radius, mass) = (local.radius[i], local.mass[i]);
            if !(radius > 0.0 && mass > 0.0) {
                return Err(BridgeError::Particle {
                    tag,
                    message: format!("radius {radius} m and mass {mass} kg must be positive (atom_style sphere)"),
                });
            }
            let x = sim_box.map_or(local.x[i], |b| b.wrap(local.x[i]));
            Ok(GrainState { tag, x, v: local.v[i], radius, mass })
        })
        .collect()
}

/// What the routing checks its counts against: LAMMPS's, and which grains were at an outlet at the last step.
pub struct Census<'a> {
    /// LAMMPS's global atom count (none for a prescribed bed, whose counts are not checked)
    pub lammps_atoms: Option<u64>,
    /// whether this rank had the grain of a tag in a cell on an outlet patch at the last step
    pub at_outlet: &'a dyn Fn(i64) -> bool,
}

/// What a routing found (see [`route`]).
pub struct Routed {
    /// this rank's particles, sorted by tag
    pub particles: Particles,
    /// the grains LAMMPS owns, over all ranks
    pub owned: u64,
    /// the grains that left the fluid mesh through an outlet since the last step, over all ranks (the same list on
    /// every rank, by tag): not coupled, for LAMMPS to remove
    pub leaving: Vec<GrainState>,
}

/// Route this rank's `owned` grains to the ranks whose cells hold them (collective; see the module). `locate`
/// finds a received grain's local cell. With the census's LAMMPS count, the counts are checked: every atom owned
/// once, and coupled once or leaving through an outlet.
pub fn route(
    comm: &dyn Comm,
    boxes: &RankBoxes,
    owned: &[GrainState],
    at: StepAt,
    locate: impl Fn(&GrainState) -> Option<u32>,
    census: &Census,
    timers: &mut Timers,
) -> Result<Routed> {
    let clock = Stopwatch::start(comm, SediTimer::Routing);
    let outside = |g: &GrainState| BridgeError::Particle {
        tag: g.tag,
        message: format!("at {:?} m, outside the fluid mesh at CFD step {} (t = {} s)", g.x, at.step, at.time),
    };

    // 1. Each grain to its candidate ranks; `routes` remembers (grain, rank, slot) in ascending rank order.
    let mut send: Vec<Vec<GrainState>> = vec![Vec::new(); comm.size()];
    let mut routes: Vec<(u32, u32, u32)> = Vec::with_capacity(owned.len());
    let mut candidates = Vec::new();
    // This rank's grains that no rank holds: dealt with after the collectives, so that no rank waits for one that
    // has stopped.
    let mut outside_mesh: Vec<GrainState> = Vec::new();
    for (i, g) in owned.iter().enumerate() {
        boxes.candidates(g.x, &mut candidates);
        if candidates.is_empty() {
            outside_mesh.push(*g);
        }
        for &r in &candidates {
            routes.push((i as u32, r as u32, send[r].len() as u32));
            send[r].push(*g);
        }
    }
    let received = all_to_all(comm, &send);
    clock.stop(timers);

    // 2. Look for each received grain's cell.
    let clock = Stopwatch::start(comm, SediTimer::Location);
    let found: Vec<Vec<i32>> =
        received.iter().map(|grains| grains.iter().map(|g| locate(g).map_or(-1, |c| c as i32)).collect()).collect();
    clock.stop(timers);

    // 3. The answers back to the owners, who pick the lowest rank that found each grain.
    let clock = Stopwatch::start(comm, SediTimer::Routing);
    let answers = all_to_all(comm, &found);
    let mut accept: Vec<Vec<u8>> = answers.iter().map(|a| vec![0u8; a.len()]).collect();
    for grain in routes.chunk_by(|a, b| a.0 == b.0) {
        match grain.iter().find(|&&(_, r, slot)| answers[r as usize][slot as usize] >= 0) {
            Some(&(_, r, slot)) => accept[r as usize][slot as usize] = 1,
            None => outside_mesh.push(owned[grain[0].0 as usize]),
        }
    }
    let accepted = all_to_all(comm, &accept);

    // 4. Keep the accepted ones, and check that each of LAMMPS's atoms is coupled exactly once.
    let mut particles = Particles::default();
    for (source, grains) in received.iter().enumerate() {
        for (k, g) in grains.iter().enumerate() {
            if accepted[source][k] == 1 {
                particles.push(g, found[source][k] as u32, source as i32);
            }
        }
    }
    let mut totals = [owned.len() as u64, particles.len() as u64, outside_mesh.len() as u64];
    comm.sum_counts(&mut totals);
    let mut leaving = Vec::new();
    if totals[2] > 0 {
        // Every rank sees every grain outside the mesh; those that a rank had at an outlet left through it, and
        // every rank names the same other one: the first of the lowest rank that has one.
        let everyone: Vec<GrainState> = all_gather(comm, &outside_mesh).concat();
        let mut through_outlet: Vec<u64> = everyone.iter().map(|g| u64::from((census.at_outlet)(g.tag))).collect();
        comm.sum_counts(&mut through_outlet);
        if let Some(k) = through_outlet.iter().position(|&n| n == 0) {
            return Err(outside(&everyone[k]));
        }
        leaving = everyone;
        leaving.sort_by_key(|g| g.tag);
    }
    if let Some(total) = census.lammps_atoms {
        check_count(at.step, total, totals[0], totals[1] + leaving.len() as u64)?;
    }
    clock.stop(timers);
    Ok(Routed { particles: particles.sorted_by_tag(), owned: totals[0], leaving })
}

/// One grain that LAMMPS lost, as the bridge last coupled it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct LostGrain {
    pub tag: i64,
    /// position (m) and velocity (m/s) at the last coupling step
    pub x: [f64; 3],
    pub v: [f64; 3],
}

/// The error naming the grains that LAMMPS lost over the last CFD step's DEM steps (`lost`, sorted by tag; at
/// most the first three are described), with the likely cause of each: at its last velocity it left LAMMPS's box
/// through a fixed boundary within the step (`dt_cfd`, s), or it was inside and a force overshot.
pub fn lost_grains_error(
    at: StepAt,
    before: u64,
    now: u64,
    lost: &[LostGrain],
    sim_box: &SimulationBox,
    dt_cfd: f64,
) -> BridgeError {
    const AXES: [&str; 3] = ["x", "y", "z"];
    let describe = |g: &LostGrain| {
        let reached: Vec<f64> = (0..3).map(|d| g.x[d] + g.v[d] * dt_cfd).collect();
        let exit = (0..3).filter(|&d| !sim_box.periodic[d]).find_map(|d| {
            if reached[d] < sim_box.lo[d] {
                Some(format!("the lower {} boundary of LAMMPS's box ({} m)", AXES[d], sim_box.lo[d]))
            } else if reached[d] > sim_box.hi[d] {
                Some(format!("the upper {} boundary of LAMMPS's box ({} m)", AXES[d], sim_box.hi[d]))
            } else {
                None
            }
        });
        let cause = match exit {
            Some(boundary) => format!("at that velocity it left through {boundary} within the CFD step"),
            None => "it was inside the box and would have stayed there at that velocity: a force overshot within \
                     the step (grains overlapping far, a DEM timestep too large for the contacts, or a drag held \
                     over too long a step)"
                .into(),
        };
        format!("grain {} (last coupled at x = {:?} m, v = {:?} m/s: {cause})", g.tag, g.x, g.v)
    };
    let named: Vec<String> = lost.iter().take(3).map(describe).collect();
    let more = if lost.len() > 3 { format!(", and {} more", lost.len() - 3) } else { String::new() };
    BridgeError::Numerical(format!(
        "CFD step {} (t = {} s): LAMMPS lost {} of its {before} grains over the last CFD step's DEM steps: {}{more}",
        at.step,
        at.time,
        before - now,
        named.join("; ")
    ))
}

/// The check the routing makes at every step: as many particles coupled on the fluid ranks (or leaving through an
/// outlet) as LAMMPS holds.
fn check_count(step: u64, lammps_total: u64, lammps_owned: u64, accounted: u64) -> Result<()> {
    if lammps_total != lammps_owned || lammps_owned != accounted {
        return Err(BridgeError::Numerical(format!(
            "CFD step {step}: particle count mismatch: LAMMPS has {lammps_total} atoms, its ranks own {lammps_owned}, \
             and the fluid ranks coupled {accounted} or saw them leave (a particle was lost or counted twice)"
        )));
    }
    Ok(())
}

/// Send each particle's held force to the LAMMPS rank that owns it (collective), and publish what this rank owns
/// in `table`, where `fix fluid/drag` takes it.
pub fn reply(comm: &dyn Comm, particles: &Particles, held: &[HeldForce], table: &ForceTable) {
    let mut send: Vec<Vec<ForceReply>> = vec![Vec::new(); comm.size()];
    for (i, h) in held.iter().enumerate() {
        send[particles.lammps_rank[i] as usize].push(ForceReply { tag: particles.tag[i].into(), held: *h });
    }
    let received = all_to_all(comm, &send);
    table.publish(received.iter().flatten().map(|r| (r.tag as i32, r.held)));
}

#[cfg(test)]
mod tests;
