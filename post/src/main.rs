//! `sedi-post`: the paper's transport and micromechanics quantities from a sediFoamRs run's snapshot files.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// `println!` for the commands' standard output: a reader that closes the pipe early (`sedi-post info F | head`)
/// ends the program quietly with success, as it does Unix's own tools, instead of a panic.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::print_line(format_args!($($arg)*))
    };
}

mod commands;

/// One line of standard output (see `out!`).
fn print_line(line: std::fmt::Arguments) {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = writeln!(stdout, "{line}").and_then(|()| stdout.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("sedi-post: cannot write to standard output: {e}");
        std::process::exit(1);
    }
}

/// A wave period (s): a positive, finite number of seconds.
fn period_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(t) if t.is_finite() && t > 0.0 => Ok(t),
        Ok(t) => Err(format!("the wave period must be a positive number of seconds, not {t}")),
        Err(e) => Err(format!("'{text}' is not a number of seconds ({e})")),
    }
}

#[derive(Parser)]
#[command(
    name = "sedi-post",
    version,
    about = "Transport and micromechanics of a sediFoamRs run, from its snapshot files (postProcessing/snapshots/<startTime>/snapshots.h5, or sedi-lammps --snapshot)",
    long_about = "Transport and micromechanics of a sediFoamRs run, from its snapshot files \
(postProcessing/snapshots/<startTime>/snapshots.h5 of a coupled run, one per start of a run continued across \
restarts, or the file of `sedi-lammps --snapshot`). FILES are files, a run's folder, or quoted patterns: their \
snapshots are read as one series in time order, each time once (from a restart's start time on, its file counts). \
Every command writes whitespace-separated tables (SI units, columns named in the header) into --out; \
tools/sedi-plot.py draws them. x is streamwise and y vertical, as in the paper; y_rel is the height above the \
initial bed top y0 (the height where the bed's horizontally averaged eps_s falls to half its interior value)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Args)]
struct Files {
    /// snapshot files, a run's folder (its postProcessing/snapshots/*/snapshots.h5), or quoted patterns
    #[arg(required = true, num_args = 1..)]
    files: Vec<PathBuf>,
}

#[derive(Args)]
struct Pick {
    /// the snapshot at this time (s), the nearest within half a write interval
    #[arg(long, conflicts_with = "index")]
    time: Option<f64>,
    /// the snapshot with this index in the series (0 = the first); default: the last
    #[arg(long)]
    index: Option<usize>,
}

#[derive(Args)]
struct Grains {
    /// atom types of the fixed grains (the bed's floor), comma-separated: they are left out of every density and
    /// summary of grains, and contacts between two of them are not contacts (counted apart)
    #[arg(long, alias = "support-types", value_delimiter = ',')]
    fixed_types: Vec<i32>,
    /// ghost-atom reach of the Voronoi tessellation across periodic sides, and the height above the highest grain
    /// where its cells end, in diameters of the largest grain (LAMMPS's log of it: voronoi.log.lammps in --out)
    #[arg(long, default_value_t = 6.0)]
    voronoi_cutoff: f64,
    /// mobile grains at least this many (largest) diameters above the lowest mobile grain centre and below the
    /// bed's surface (where the grains' horizontally averaged solid fraction falls to half its interior value)
    /// are the bed's interior, summarised apart
    #[arg(long, default_value_t = 2.0)]
    interior: f64,
}

#[derive(Args)]
struct Bed {
    /// the poured bed (e.g. bed.h5; its last snapshot's grains, deposited on the mesh's layers) defines y0;
    /// default: the eps_s of the first snapshot with fluid fields
    #[arg(long)]
    bed: Option<PathBuf>,
}

#[derive(Args)]
struct Prior {
    /// a folder with the run's earlier tables, as these commands wrote them of the same bed top (e.g. a run
    /// record's chunks): layers.dat for layers and profiles, transport.dat for transport; their rows before the
    /// first snapshot stand for snapshot files that are gone (a run continued on another machine); an error if
    /// they end more than 1.5 write intervals before it
    #[arg(long)]
    prior: Option<PathBuf>,
}

#[derive(Args)]
struct Phases {
    /// the wave period T (s)
    #[arg(long, value_parser = period_seconds)]
    period: f64,
    /// how far from a phase a snapshot may be, in t/T (default half the write interval)
    #[arg(long)]
    tolerance: Option<f64>,
    /// leave out the snapshots before this many periods (spin-up)
    #[arg(long, default_value_t = 0)]
    spinup: usize,
}

#[derive(Subcommand)]
enum Command {
    /// List the series: each file with the snapshots that count, then each snapshot's time, particle count,
    /// whether fluid fields and contacts were written, and its file
    Info(Files),
    /// Per grain: Voronoi solid fraction, coordination number, resultant contact force and sum of normal contact
    /// forces over the weight (micro_<i>.dat), and a summary (micro_<i>_summary.txt): contact counts, means over
    /// the mobile grains and over the interior, medians of the per-contact F_n / m g and of the resultant, and the
    /// contact force that the fixed grains take from the others beside the mobile grains' weight
    Micro(MicroArgs),
    /// Gaussian-kernel profiles (paper's Eqs. A.1-A.2) on a 1 x N x 1 grid of cell height h, mirrored at the
    /// bottom, of all grains: number density, solid fraction, and kernel means of the Voronoi fraction,
    /// coordination number, resultant and normal-sum contact force / weight and streamwise grain velocity
    /// (kernel_<i>.dat)
    Kernel(KernelArgs),
    /// The horizontally averaged eps_s, eps_f = 1 - eps_s, U_f,x, U_s,x and phi = eps_s U_f,x of every layer at
    /// every snapshot with fluid fields, one row per time and layer (layers.dat)
    Layers(LayersArgs),
    /// Horizontally averaged eps_s, U_f,x, U_s,x and the flux phi = eps_s U_f,x at the given phases, averaged
    /// over every period from --spinup on (profiles_phase_<phase>.dat)
    Profiles(ProfilesArgs),
    /// The transport rate q_sf(t) (paper's Eq. 9: eps_s U_f,x integrated from the bottom to where eps_s first
    /// falls below the threshold), beside it the same with the grains' velocity, the grains' own flux and the
    /// total load, at every snapshot with fluid fields (transport.dat; of a run of the bed held still, q_sf is
    /// the still-bed floor); with --period each whole
    /// period's means (transport_periods.dat), the spin-up, and the net rates over the measured periods with
    /// their standard errors (transport_summary.txt)
    Transport(TransportArgs),
    /// Probability densities, at the given phases of the periods from --spinup on and over the mobile grains, of
    /// the Voronoi fraction and coordination number (all and interior), the per-contact normal force F_n / m g
    /// (linear and log10 bins), the per-grain resultant and normal-sum contact force / weight, the mean
    /// coordination number against the Voronoi fraction, and a summary with the counts and peaks
    /// (pdf_*_phase_<phase>.dat, cn_vs_voronoi_phase_<phase>.dat, pdf_summary_phase_<phase>.txt)
    Pdf(PdfArgs),
    /// The contact-force network as VTK polydata lines with the force as cell data (for Tube in ParaView)
    Network(NetworkArgs),
}

/// The options of `micro`.
#[derive(Args)]
struct MicroArgs {
    #[command(flatten)]
    files: Files,
    #[command(flatten)]
    pick: Pick,
    #[command(flatten)]
    grains: Grains,
    /// fluid density (kg/m^3) for the submerged weight (m - rho_f V) |g| that a grain at rest in still fluid
    /// puts on its contacts; 0: dry
    #[arg(long, default_value_t = 0.0)]
    fluid_density: f64,
    #[arg(long, default_value = "post")]
    out: PathBuf,
}

/// The options of `kernel`.
#[derive(Args)]
struct KernelArgs {
    #[command(flatten)]
    files: Files,
    #[command(flatten)]
    pick: Pick,
    #[command(flatten)]
    grains: Grains,
    /// bandwidth b (m); default 4 times the largest diameter (the paper's)
    #[arg(long)]
    bandwidth: Option<f64>,
    /// number of cells N
    #[arg(long, default_value_t = 30)]
    cells: usize,
    /// cell height h (m); default the largest diameter (the paper's)
    #[arg(long)]
    height: Option<f64>,
    /// bottom of the grid (m); default the bottom of the run's box
    #[arg(long)]
    bottom: Option<f64>,
    /// the initial bed top (m) for y_rel; default the surface of this snapshot's grains
    #[arg(long)]
    y0: Option<f64>,
    #[arg(long, default_value = "post")]
    out: PathBuf,
}

/// The options of `layers`.
#[derive(Args)]
struct LayersArgs {
    #[command(flatten)]
    files: Files,
    #[command(flatten)]
    bed: Bed,
    #[command(flatten)]
    prior: Prior,
    #[arg(long, default_value = "post")]
    out: PathBuf,
}

/// The options of `profiles`.
#[derive(Args)]
struct ProfilesArgs {
    #[command(flatten)]
    files: Files,
    #[command(flatten)]
    timing: Phases,
    /// phases t/T, comma-separated (default: the paper's eight)
    #[arg(long, value_delimiter = ',', default_value = "0,0.08,0.21,0.33,0.42,0.56,0.71,0.89")]
    phases: Vec<f64>,
    #[command(flatten)]
    bed: Bed,
    #[command(flatten)]
    prior: Prior,
    #[arg(long, default_value = "post")]
    out: PathBuf,
}

/// The options of `transport`.
#[derive(Args)]
struct TransportArgs {
    #[command(flatten)]
    files: Files,
    #[arg(long, default_value_t = 0.08)]
    threshold: f64,
    /// the wave period T (s)
    #[arg(long, value_parser = period_seconds)]
    period: Option<f64>,
    /// periods to skip before measuring; default: the automatic spin-up (the first period k >= 1 whose mean
    /// q_sf, and with --bed-shear whose crest bed shear stress, the next period's are within --settle of)
    #[arg(long)]
    spinup: Option<usize>,
    /// the relative change of consecutive periods' figures that ends the automatic spin-up
    #[arg(long, default_value_t = 0.1)]
    settle: f64,
    /// each period's crest bed shear stress (a table with the columns period and crest_bed_shear in Pa, as
    /// tools/bed-shear.py writes it): the automatic spin-up waits for it to settle too, and
    /// transport_periods.dat shows it
    #[arg(long)]
    bed_shear: Option<PathBuf>,
    #[command(flatten)]
    bed: Bed,
    #[command(flatten)]
    prior: Prior,
    #[arg(long, default_value = "post")]
    out: PathBuf,
}

/// The options of `pdf`.
#[derive(Args)]
struct PdfArgs {
    #[command(flatten)]
    files: Files,
    #[command(flatten)]
    timing: Phases,
    #[arg(long, value_delimiter = ',', default_value = "0,0.21,0.71")]
    phases: Vec<f64>,
    #[command(flatten)]
    grains: Grains,
    #[arg(long, default_value = "post")]
    out: PathBuf,
}

/// The options of `network`.
#[derive(Args)]
struct NetworkArgs {
    #[command(flatten)]
    files: Files,
    #[command(flatten)]
    pick: Pick,
    /// atom types of the fixed grains: contacts between two of them are left out
    #[arg(long, alias = "support-types", value_delimiter = ',')]
    fixed_types: Vec<i32>,
    /// the .vtp file to write
    #[arg(long, default_value = "post/network.vtp")]
    out: PathBuf,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // A run writing its snapshot file holds HDF5's lock on it for the whole run: do not ask for it. The reader takes
    // the snapshot file's own lock instead (sedibridge's SnapshotLock), so it sees whole snapshots only.
    std::env::set_var("HDF5_USE_FILE_LOCKING", "FALSE");
    match commands::run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sedi-post: {e}");
            ExitCode::FAILURE
        }
    }
}
