//! `sedi-lammps`: run a LAMMPS input script, with the project's fix styles registered, without a fluid.
//!
//! For the DEM-only stages of a case (pouring and settling a bed, say) with the same LAMMPS the coupled solver
//! hosts. `fix fluid/drag` needs the fluid, so here it stops with a message that says so.
//!
//! Usage: `sedi-lammps -in SCRIPT [LAMMPS options...]`, serial or under `mpirun`.

use sedibridge::fix_link::register_fix_styles;
use sedibridge::lammps::Lammps;
use std::path::PathBuf;
use std::process::ExitCode;

const USAGE: &str = "usage: sedi-lammps -in SCRIPT [LAMMPS command-line options, e.g. -log FILE -var NAME VALUE]";

fn main() -> ExitCode {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    if args.iter().any(|a| a == "-h" || a == "--help") {
        println!("{USAGE}\nRuns a LAMMPS input script with fix styles of sediFoamRs registered, without a fluid.");
        return ExitCode::SUCCESS;
    }
    let Some(pos) = args.iter().position(|a| a == "-in" || a == "-i") else {
        eprintln!("sedi-lammps: no input script given\n{USAGE}");
        return ExitCode::from(2);
    };
    let Some(script) = args.get(pos + 1).map(PathBuf::from) else {
        eprintln!("sedi-lammps: -in needs a file name\n{USAGE}");
        return ExitCode::from(2);
    };
    args.drain(pos..pos + 2);
    if !script.is_file() {
        eprintln!("sedi-lammps: the input script '{}' does not exist", script.display());
        return ExitCode::from(2);
    }
    let Some(universe) = mpi::initialize() else {
        eprintln!("sedi-lammps: MPI could not be initialised");
        return ExitCode::FAILURE;
    };
    let result = (|| {
        use mpi::topology::Communicator;
        let lammps = Lammps::open(universe.world().duplicate(), &args)?;
        register_fix_styles(&lammps, std::ptr::null_mut())?;
        lammps.file(&script)
    })();
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sedi-lammps: {e}");
            ExitCode::FAILURE
        }
    }
}
