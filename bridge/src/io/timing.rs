//! Where a coupled run's wall time goes, after SediFoam's breakdown: the fluid, LAMMPS, and each part of the
//! coupling. Cumulative seconds per part; written with the run's write times to
//! `postProcessing/timing/<startTime>/timing.dat` and printed by the solver. A [`Stopwatch`] times a part and
//! counts the bridge's messages meanwhile to the same part ([`crate::parallel::traffic`]).

use super::trajectory::create_table;
use crate::error::{BridgeError, Result};
use crate::parallel::traffic::{enter, InPart, Part};
use crate::parallel::Comm;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::time::Instant;

/// The parts of a coupling step, in the order of the timing file's columns.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SediTimer {
    /// the fluid solver (measured by the solver)
    Cfd = 0,
    /// LAMMPS's sub-steps, without the fix's exchange with the bridge
    Dem = 1,
    /// moving particle data between the ranks of the two codes
    Routing = 2,
    /// finding each particle's cell
    Location = 3,
    /// deposition and smoothing
    Averaging = 4,
    /// the fluid–particle forces
    Closures = 5,
    /// fix fluid/drag fetching its atoms' forces
    FixExchange = 6,
}

impl SediTimer {
    /// The part of the traffic counters the bridge's messages go to while this part runs (the fluid and LAMMPS
    /// send none of the bridge's: theirs go to the rest).
    pub fn traffic_part(self) -> Part {
        match self {
            SediTimer::Routing => Part::Routing,
            SediTimer::Location => Part::Location,
            SediTimer::Averaging => Part::Averaging,
            SediTimer::Closures => Part::Closures,
            SediTimer::FixExchange => Part::FixExchange,
            SediTimer::Cfd | SediTimer::Dem => Part::Other,
        }
    }
}

pub const TIMER_NAMES: [&str; 7] = ["cfd", "dem", "routing", "location", "averaging", "closures", "fix_exchange"];

/// Cumulative seconds per part.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Timers {
    pub seconds: [f64; 7],
}

impl Timers {
    pub fn add(&mut self, part: SediTimer, seconds: f64) {
        self.seconds[part as usize] += seconds;
    }
}

/// A part of the step being timed: from its start, `comm`'s calls count to the part's traffic; stopped, its wall
/// time is added to the timers and the counting goes back to the part it interrupted. Dropped without being
/// stopped (an error), it adds no time.
pub struct Stopwatch<'c> {
    part: SediTimer,
    clock: Instant,
    _counting: InPart<'c>,
}

impl<'c> Stopwatch<'c> {
    pub fn start(comm: &'c dyn Comm, part: SediTimer) -> Self {
        Stopwatch { part, clock: Instant::now(), _counting: enter(comm, part.traffic_part()) }
    }

    pub fn stop(self, timers: &mut Timers) {
        timers.add(self.part, self.clock.elapsed().as_secs_f64());
    }
}

/// The timing file, written by rank 0.
pub struct TimingWriter {
    out: BufWriter<File>,
    path: std::path::PathBuf,
}

impl TimingWriter {
    pub fn create(case_dir: &Path, start_time: &str) -> Result<Self> {
        let header = format!(
            "# sedibridge timing: cumulative wall seconds per part (the slowest rank's)\n# time steps {}",
            TIMER_NAMES.join(" ")
        );
        let (path, out) = create_table(case_dir, "timing", start_time, "timing.dat", &header)?;
        Ok(TimingWriter { out, path })
    }

    pub fn write(&mut self, time: f64, steps: u64, t: &Timers) -> Result<()> {
        let cols: Vec<String> = t.seconds.iter().map(|s| format!("{s:.6e}")).collect();
        writeln!(self.out, "{time:e} {steps} {}", cols.join(" "))
            .and_then(|_| self.out.flush())
            .map_err(BridgeError::io(format!("write {}", self.path.display())))
    }
}
