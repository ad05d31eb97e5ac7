//! `sedi-lammps`: run a LAMMPS input script, with the project's fix styles registered, without a fluid.
//!
//! For the DEM-only stages of a case (pouring and settling a bed, say) with the same LAMMPS the coupled solver
//! hosts. `fix fluid/drag` needs the fluid, so here it stops with a message that says so.
//!
//! Usage: `sedi-lammps -in SCRIPT [--snapshot FILE.h5 [--gravity GX GY GZ]] [LAMMPS options...]`, serial or under
//! `mpirun`. With `--snapshot`, the state at the end of the script (grains, contact counts and contacts) is
//! written as one snapshot of an HDF5 file (see `sedibridge::snapshot`), for `sedi-post`.

use sedibridge::host::{register_fix_styles, Lammps, SnapshotProbe};
use sedibridge::io::snapshot::{RunInfo, SnapshotWriter};
use sedibridge::parallel::MpiComm;
use std::path::PathBuf;
use std::process::ExitCode;

const USAGE: &str = "usage: sedi-lammps -in SCRIPT [--snapshot FILE.h5 [--gravity GX GY GZ] [--time T]] \
[LAMMPS command-line options, e.g. -log FILE -var NAME VALUE]";
const HELP: &str = "Runs a LAMMPS input script with fix styles of sediFoamRs registered, without a fluid.
  --snapshot FILE.h5   at the end of the script, write the grains (tag, type, d, density, x, v, contact count)
                       and their contacts (ids, normal and tangential force, branch vector) to FILE.h5, the
                       snapshot format of sediFoamRs runs, which sedi-post reads (needs a gran/* or granular
                       pair style for the contacts)
  --gravity GX GY GZ   the gravitational acceleration recorded in that file, m/s^2 (default 0 -9.81 0); sedi-post
                       normalises contact forces by the grains' weight with it
  --time T             the time recorded for the snapshot, s (default LAMMPS's simulated time; 0 for a bed that
                       is the start of a coupled run)";

/// Remove `flag` and its `n` values from `args`; None if absent, an error if values are missing.
fn take_option(args: &mut Vec<String>, flag: &str, n: usize) -> Result<Option<Vec<String>>, String> {
    let Some(pos) = args.iter().position(|a| a == flag) else { return Ok(None) };
    if pos + n >= args.len() {
        return Err(format!("{flag} needs {n} value(s)"));
    }
    let values: Vec<String> = args.drain(pos..pos + 1 + n).skip(1).collect();
    Ok(Some(values))
}

/// Remove `flag` and its `n` numbers (in `unit`) from `args`.
fn take_numbers(args: &mut Vec<String>, flag: &str, n: usize, unit: &str) -> Result<Option<Vec<f64>>, String> {
    let Some(values) = take_option(args, flag, n)? else { return Ok(None) };
    match values.iter().map(|c| c.parse::<f64>()).collect::<Result<Vec<f64>, _>>() {
        Ok(x) if x.iter().all(|c| c.is_finite()) => Ok(Some(x)),
        _ => Err(format!("{flag} needs {n} number(s) ({unit}), got {values:?}")),
    }
}

/// What the command line asks beyond LAMMPS's own options (left in `args`).
struct Options {
    script: PathBuf,
    snapshot: Option<PathBuf>,
    gravity: [f64; 3],
    time: Option<f64>,
}

fn parse(args: &mut Vec<String>) -> Result<Options, String> {
    let snapshot = take_option(args, "--snapshot", 1)?.map(|v| PathBuf::from(&v[0]));
    let gravity = take_numbers(args, "--gravity", 3, "m/s^2")?.map_or([0.0, -9.81, 0.0], |g| [g[0], g[1], g[2]]);
    let time = take_numbers(args, "--time", 1, "s")?.map(|t| t[0]);
    let pos = args.iter().position(|a| a == "-in" || a == "-i").ok_or("no input script given")?;
    let script = args.get(pos + 1).map(PathBuf::from).ok_or("-in needs a file name")?;
    args.drain(pos..pos + 2);
    if !script.is_file() {
        return Err(format!("the input script '{}' does not exist", script.display()));
    }
    Ok(Options { script, snapshot, gravity, time })
}

fn main() -> ExitCode {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "-h" || a == "--help") {
        println!("{USAGE}\n{HELP}");
        return ExitCode::SUCCESS;
    }
    let Options { script, snapshot, gravity, time } = match parse(&mut args) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("sedi-lammps: {e}\n{USAGE}");
            return ExitCode::from(2);
        }
    };
    let Some(universe) = mpi::initialize() else {
        eprintln!("sedi-lammps: MPI could not be initialised");
        return ExitCode::FAILURE;
    };
    let result = (|| -> sedibridge::error::Result<()> {
        use mpi::topology::Communicator;
        let comm = universe.world().duplicate();
        let lammps = Lammps::open(comm.duplicate(), &args)?;
        let fixes = register_fix_styles(&lammps, std::ptr::null_mut(), std::ptr::null())?;
        lammps.file(&script)?;
        let Some(path) = snapshot else { return Ok(()) };
        let probe = SnapshotProbe::define(&lammps, fixes.pair_style(&lammps).as_deref())?;
        if !probe.has_contacts() {
            eprintln!("sedi-lammps: the pair style is not granular: the snapshot has no contacts");
        }
        lammps.command("run 0 post no")?; // initialises the computes and builds the neighbour lists
        let step = lammps.step()?;
        if let Some((particles, contacts)) =
            probe.gather(&lammps, &MpiComm::new(comm.duplicate()), |_| [0.0; 3], true)?
        {
            let info = RunInfo { sim_box: lammps.simulation_box()?, gravity };
            let mut out = SnapshotWriter::create(&path, &info)?;
            let t = match time {
                Some(t) => t,
                None => lammps.time()?,
            };
            out.write(t, step, &particles, None, contacts.as_ref())?;
            println!(
                "sedi-lammps: wrote {} grains and {} contacts to {}",
                particles.len(),
                contacts.map_or(0, |c| c.len()),
                path.display()
            );
        }
        Ok(())
    })();
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sedi-lammps: {e}");
            ExitCode::FAILURE
        }
    }
}
