//! `sedi-post`: the paper's transport and micromechanics quantities from a sediFoamRs run's snapshot files.

use clap::{Args, Parser, Subcommand};
use sedibridge::io::snapshot::{Contacts, ParticleSnapshot};
use sedibridge::geom::norm;
use sedipost::series::Series;
use sedipost::{eulerian, kernel, micro, table, voronoi, vtk};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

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
struct Phases {
    /// the wave period T (s)
    #[arg(long)]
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
    Info {
        #[command(flatten)]
        files: Files,
    },
    /// Per grain: Voronoi solid fraction, coordination number, resultant contact force and sum of normal contact
    /// forces over the weight (micro_<i>.dat), and a summary (micro_<i>_summary.txt): contact counts, means over
    /// the mobile grains and over the interior, medians of the per-contact F_n / m g and of the resultant, and the
    /// contact force that the fixed grains take from the others beside the mobile grains' weight
    Micro {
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
    },
    /// Gaussian-kernel profiles (paper's Eqs. A.1-A.2) on a 1 x N x 1 grid of cell height h, mirrored at the
    /// bottom, of all grains: number density, solid fraction, and kernel means of the Voronoi fraction,
    /// coordination number, resultant and normal-sum contact force / weight and streamwise grain velocity
    /// (kernel_<i>.dat)
    Kernel {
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
    },
    /// The horizontally averaged eps_s, eps_f = 1 - eps_s, U_f,x, U_s,x and phi = eps_s U_f,x of every layer at
    /// every snapshot with fluid fields, one row per time and layer (layers.dat)
    Layers {
        #[command(flatten)]
        files: Files,
        #[command(flatten)]
        bed: Bed,
        #[arg(long, default_value = "post")]
        out: PathBuf,
    },
    /// Horizontally averaged eps_s, U_f,x, U_s,x and the flux phi = eps_s U_f,x at the given phases, averaged
    /// over every period from --spinup on (profiles_phase_<phase>.dat)
    Profiles {
        #[command(flatten)]
        files: Files,
        #[command(flatten)]
        timing: Phases,
        /// phases t/T, comma-separated (default: the paper's eight)
        #[arg(long, value_delimiter = ',', default_value = "0,0.08,0.21,0.33,0.42,0.56,0.71,0.89")]
        phases: Vec<f64>,
        #[command(flatten)]
        bed: Bed,
        #[arg(long, default_value = "post")]
        out: PathBuf,
    },
    /// The transport rate q_sf(t) (paper's Eq. 9: eps_s U_f,x integrated from the bottom to where eps_s first
    /// falls below the threshold), beside it the same with the grains' velocity, the grains' own flux, the total
    /// load and the still-bed floor, at every snapshot with fluid fields (transport.dat); with --period each whole
    /// period's means (transport_periods.dat), the spin-up, and the net rates over the measured periods with
    /// their standard errors (transport_summary.txt)
    Transport {
        #[command(flatten)]
        files: Files,
        #[arg(long, default_value_t = 0.08)]
        threshold: f64,
        /// the wave period T (s)
        #[arg(long)]
        period: Option<f64>,
        /// periods to skip before measuring; default: the automatic spin-up (the first period k >= 1 whose mean
        /// q_sf the next period's is within --settle of)
        #[arg(long)]
        spinup: Option<usize>,
        /// the relative change of consecutive periods' mean q_sf that ends the automatic spin-up
        #[arg(long, default_value_t = 0.1)]
        settle: f64,
        #[command(flatten)]
        bed: Bed,
        #[arg(long, default_value = "post")]
        out: PathBuf,
    },
    /// Probability densities, at the given phases of the periods from --spinup on and over the mobile grains, of
    /// the Voronoi fraction and coordination number (all and interior), the per-contact normal force F_n / m g
    /// (linear and log10 bins), the per-grain resultant and normal-sum contact force / weight, the mean
    /// coordination number against the Voronoi fraction, and a summary with the counts and peaks
    /// (pdf_*_phase_<phase>.dat, cn_vs_voronoi_phase_<phase>.dat, pdf_summary_phase_<phase>.txt)
    Pdf {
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
    },
    /// The contact-force network as VTK polydata lines with the force as cell data (for Tube in ParaView)
    Network {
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
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // A run writing its snapshot file holds HDF5's lock on it; every snapshot is flushed whole before the next, so
    // reading it meanwhile (watching a run) is safe: do not ask for the lock.
    std::env::set_var("HDF5_USE_FILE_LOCKING", "FALSE");
    match run(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("sedi-post: {e}");
            ExitCode::FAILURE
        }
    }
}

type Result<T> = std::result::Result<T, String>;

fn pick(s: &Series, p: &Pick) -> Result<usize> {
    let n = s.len();
    if n == 0 {
        return Err(format!("{}: no snapshots", s.label()));
    }
    if let Some(i) = p.index {
        return if i < n { Ok(i) } else { Err(format!("{}: snapshot {i} does not exist (0 .. {})", s.label(), n - 1)) };
    }
    let Some(t) = p.time else { return Ok(n - 1) };
    let times = s.times();
    let tol = eulerian::default_tolerance(times, 1.0).max(1e-12 * t.abs());
    let i = (0..n).min_by(|&a, &b| (times[a] - t).abs().total_cmp(&(times[b] - t).abs())).expect("n > 0");
    if (times[i] - t).abs() > tol {
        return Err(format!("{}: no snapshot at t = {t} s (the snapshots span {} to {} s)", s.label(), times[0], times[n - 1]));
    }
    Ok(i)
}

fn largest_diameter(p: &ParticleSnapshot) -> f64 {
    p.d.iter().cloned().fold(0.0, f64::max)
}

/// The bed's area (m^2): the box's extent in x times its extent in z.
fn bed_area(s: &Series) -> f64 {
    let b = &s.info().sim_box;
    (b.hi[0] - b.lo[0]) * (b.hi[2] - b.lo[2])
}

/// The surface of a snapshot's grains (m): [`eulerian::bed_top`] of their solid fraction deposited on horizontal
/// slabs one largest diameter thick from the box's bottom, over the box's area.
fn grain_surface(p: &ParticleSnapshot, bottom: f64, area: f64) -> Result<f64> {
    let h = largest_diameter(p);
    let top = p.x.iter().zip(&p.d).map(|(x, d)| x[1] + 0.5 * d).fold(bottom, f64::max);
    let n = ((top - bottom) / h).ceil().max(1.0) as usize;
    let lo: Vec<f64> = (0..n).map(|k| bottom + k as f64 * h).collect();
    let hi: Vec<f64> = lo.iter().map(|l| l + h).collect();
    let y: Vec<f64> = p.x.iter().map(|x| x[1]).collect();
    let eps = eulerian::deposit(&lo, &hi, &vec![h * area; n], &y, &p.d);
    let centre: Vec<f64> = lo.iter().map(|l| l + 0.5 * h).collect();
    Ok(eulerian::bed_top(&centre, &vec![h; n], &eps)?.0)
}

/// The micromechanics of one snapshot (see `micro`): the grains, their counted contacts and forces, Voronoi
/// fractions, which are mobile and which of those form the interior.
struct Sample {
    p: ParticleSnapshot,
    contacts: Contacts,
    mobile: Vec<bool>,
    counted: micro::Counted,
    loads: micro::GrainLoads,
    forces: micro::ContactForces,
    voronoi: Vec<f64>,
    interior: Vec<bool>,
    surface: f64,
}

fn sample(s: &Series, i: usize, g: &Grains, world: &mpi::topology::SimpleCommunicator, out: &Path) -> Result<Sample> {
    use mpi::topology::Communicator;
    let p = s.particles(i)?;
    let contacts = s.contacts(i)?.ok_or_else(|| format!("{}: has no contacts (written at contactWriteInterval)", s.name(i)))?;
    let info = s.info();
    let gravity = norm(info.gravity);
    let mobile = micro::mobile(&p, &g.fixed_types);
    if !mobile.iter().any(|&m| m) {
        return Err(format!("{}: no mobile grains (every grain's type is in --fixed-types {:?})", s.name(i), g.fixed_types));
    }
    let counted = micro::counted(&p, &contacts, &mobile).map_err(|e| format!("{}: {e}", s.name(i)))?;
    let loads = micro::grain_loads(&p, &contacts, &counted, gravity);
    let forces = micro::contact_forces(&p, &contacts, &counted, gravity);
    let dmax = largest_diameter(&p);
    std::fs::create_dir_all(out).map_err(|e| format!("create {}: {e}", out.display()))?;
    let voronoi = voronoi::solid_fractions(world.duplicate(), info, &p, g.voronoi_cutoff * dmax, &out.join("voronoi.log.lammps"))?;
    let surface = grain_surface(&p, info.sim_box.lo[1], bed_area(s)).map_err(|e| format!("{}: {e}", s.name(i)))?;
    let lowest = (0..p.len()).filter(|&k| mobile[k]).map(|k| p.x[k][1]).fold(f64::INFINITY, f64::min);
    let interior = (0..p.len()).map(|k| mobile[k] && p.x[k][1] >= lowest + g.interior * dmax && p.x[k][1] <= surface - g.interior * dmax).collect();
    Ok(Sample { p, contacts, mobile, counted, loads, forces, voronoi, interior, surface })
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        s / n as f64
    }
}

fn phase_name(phase: f64) -> String {
    format!("{phase:.2}")
}

fn write_text(path: &Path, lines: &[String]) -> Result<()> {
    let text = lines.join("\n") + "\n";
    std::fs::write(path, text).map_err(|e| format!("write {}: {e}", path.display()))
}

/// The fluid side of a series: its mesh's layers and the snapshots with fluid fields; an error if there are none.
struct Fluid {
    layers: Vec<Vec<usize>>,
    centre_y: Vec<f64>,
    with: Vec<usize>,
}

fn fluid_snapshots(s: &Series) -> Result<Fluid> {
    let mesh = s.mesh().ok_or_else(|| format!("{}: no fluid mesh (/mesh): not a coupled run", s.label()))?;
    let mut with = Vec::new();
    for i in 0..s.len() {
        if s.fluid(i)?.is_some() {
            with.push(i);
        }
    }
    if with.is_empty() {
        return Err(format!("{}: no snapshot holds fluid fields", s.label()));
    }
    let centre_y: Vec<f64> = mesh.centre.iter().map(|c| c[1]).collect();
    Ok(Fluid { layers: eulerian::layers_of(&centre_y), centre_y, with })
}

fn layers_at(s: &Series, fl: &Fluid, i: usize) -> Result<eulerian::Layers> {
    let mesh = s.mesh().expect("a fluid series");
    let f = s.fluid(i)?.ok_or_else(|| format!("{}: no fluid fields", s.name(i)))?;
    let ux: Vec<f64> = f.u.iter().map(|u| u[0]).collect();
    let usx: Vec<f64> = f.u_s.iter().map(|u| u[0]).collect();
    Ok(eulerian::average(&fl.layers, &fl.centre_y, &mesh.volume, &mesh.height, &f.eps_s, &ux, &usx))
}

/// The bed at the start: the still bed's eps_s per layer (the first snapshot with fluid fields: the coupling's
/// own averaging of the bed before it moves), the initial bed top y0 (m, of `--bed`'s grains deposited on the
/// layers, or of that first snapshot) and the grain diameter d (m, the largest) for y/d.
struct Reference {
    still: Vec<f64>,
    y0: f64,
    d: f64,
    comment: String,
}

fn reference(s: &Series, fl: &Fluid, bed: &Bed) -> Result<Reference> {
    let first = fl.with[0];
    let l = layers_at(s, fl, first)?;
    let d = largest_diameter(&s.particles(first)?);
    let (eps, source) = match &bed.bed {
        Some(path) => {
            let b = Series::open(std::slice::from_ref(path))?;
            let p = b.particles(b.len().checked_sub(1).ok_or_else(|| format!("{}: no snapshots", path.display()))?)?;
            let lo: Vec<f64> = l.y.iter().zip(&l.dy).map(|(y, d)| y - 0.5 * d).collect();
            let hi: Vec<f64> = l.y.iter().zip(&l.dy).map(|(y, d)| y + 0.5 * d).collect();
            let y: Vec<f64> = p.x.iter().map(|x| x[1]).collect();
            (eulerian::deposit(&lo, &hi, &l.volume, &y, &p.d), format!("the grains of {} deposited on the layers", path.display()))
        }
        None => (l.eps_s.clone(), format!("the eps_s of {}", s.name(first))),
    };
    let (y0, interior) = eulerian::bed_top(&l.y, &l.dy, &eps).map_err(|e| format!("{source}: {e}"))?;
    let comment = format!(
        "y0 {y0:e} m: the initial bed top, where {source} falls to half its interior value {interior:.4}; d {d:e} m; still bed: the eps_s of {}",
        s.name(first)
    );
    Ok(Reference { still: l.eps_s, y0, d, comment })
}

/// The snapshots (indices into `times`) from `spinup` periods on.
fn after_spinup(times: &[f64], period: f64, spinup: usize) -> Vec<usize> {
    (0..times.len()).filter(|&i| times[i] >= spinup as f64 * period * (1.0 - 1e-9)).collect()
}

fn run(command: Command) -> Result<()> {
    let universe = mpi::initialize().ok_or("MPI could not be initialised")?;
    let world = {
        use mpi::topology::Communicator;
        universe.world().duplicate()
    };
    match command {
        Command::Info { files } => {
            let s = Series::open(&files.files)?;
            let info = s.info();
            println!("box {:?} .. {:?}, periodic {:?}, gravity {:?}", info.sim_box.lo, info.sim_box.hi, info.sim_box.periodic, info.gravity);
            println!("fluid mesh: {}", s.mesh().map_or("none".into(), |m| format!("{} cells", m.volume.len())));
            println!("# file snapshots_counted snapshots_held path");
            for (f, path) in s.files().iter().enumerate() {
                let (c, h) = s.counted(f);
                println!("{f} {c} {h} {}", path.display());
            }
            println!("# index time particles fluid contacts");
            for i in 0..s.len() {
                let n = s.particle_count(i)?;
                let fluid = s.fluid(i)?.is_some();
                let contacts = s.contacts(i)?.map_or(0, |c| c.len());
                println!("{i} {:e} {n} {} {contacts}", s.times()[i], if fluid { "yes" } else { "no" });
            }
        }
        Command::Micro { files, pick: which, grains: g, fluid_density, out } => {
            let s = Series::open(&files.files)?;
            let i = pick(&s, &which)?;
            let sm = sample(&s, i, &g, &world, &out)?;
            let p = &sm.p;
            let gravity = norm(s.info().gravity);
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
                format!("median_resultant {:e}", micro::median(&mobile.iter().map(|&k| sm.loads.resultant[k]).collect::<Vec<_>>())),
                format!("fluid_density {fluid_density:e}"),
                format!(
                    "median_resultant_over_submerged_weight {:e}",
                    micro::median(&mobile.iter().map(|&k| sm.loads.resultant[k] * p.mass(k) * gravity / submerged(k)).collect::<Vec<_>>())
                ),
            ];
            if !g.fixed_types.is_empty() {
                let f = micro::force_on(&sm.contacts, &sm.counted, |k| !sm.mobile[k]);
                summary.push(format!("support_force {:e} {:e} {:e}", f[0], f[1], f[2]));
                summary.push(format!("supported_weight {:e}", mobile.iter().map(|&k| p.mass(k) * gravity).sum::<f64>()));
                summary.push(format!("supported_submerged_weight {:e}", mobile.iter().map(|&k| submerged(k)).sum::<f64>()));
            }
            println!("{}", summary.join("\n"));
            write_text(&out.join(format!("micro_{i}_summary.txt")), &summary)?;
        }
        Command::Kernel { files, pick: which, grains: g, bandwidth, cells, height, bottom, y0, out } => {
            let s = Series::open(&files.files)?;
            let i = pick(&s, &which)?;
            let sm = sample(&s, i, &g, &world, &out)?;
            let p = &sm.p;
            let dmax = largest_diameter(p);
            let (b, h) = (bandwidth.unwrap_or(4.0 * dmax), height.unwrap_or(dmax));
            if !(b > 0.0 && h > 0.0 && cells > 0) {
                return Err(format!("--bandwidth {b}, --height {h} and --cells {cells} must be positive"));
            }
            let grid = kernel::Grid { bottom: bottom.unwrap_or(s.info().sim_box.lo[1]), h, cells, area: bed_area(&s) };
            let y: Vec<f64> = p.x.iter().map(|x| x[1]).collect();
            let vol: Vec<f64> = (0..p.len()).map(|i| p.volume(i)).collect();
            let ux: Vec<f64> = p.v.iter().map(|v| v[0]).collect();
            let cn: Vec<f64> = sm.loads.cn.iter().map(|&c| f64::from(c)).collect();
            let prof = kernel::profiles(&grid, b, &y, &vol, &[&sm.voronoi, &cn, &sm.loads.resultant, &sm.loads.normal_sum, &ux]);
            let y0 = y0.unwrap_or(sm.surface);
            let yc: Vec<f64> = (0..cells).map(|k| grid.centre(k)).collect();
            let y_rel: Vec<f64> = yc.iter().map(|y| y - y0).collect();
            let top = grid.bottom + cells as f64 * h;
            let counted: f64 = prof.number_density.iter().map(|n| n * h * grid.area).sum();
            let comments = vec![
                format!(
                    "sedi-post kernel {}: b = {b:e} m, {cells} cells of {h:e} m from y = {:e} m, area {:e} m^2",
                    s.name(i),
                    grid.bottom,
                    grid.area
                ),
                format!(
                    "grains {} , integral of n over the grid {counted:.9e} (grains within 3b of the top {})",
                    p.len(),
                    y.iter().filter(|&&yi| yi > top - 3.0 * b).count()
                ),
                format!("y0 {y0:e} m (y_rel = y - y0), d {dmax:e} m"),
            ];
            table::write(
                &out.join(format!("kernel_{i}.dat")),
                &comments,
                &["y", "y_rel", "n", "solid_fraction", "voronoi", "cn", "resultant", "normal_sum", "u_x"],
                &[
                    &yc,
                    &y_rel,
                    &prof.number_density,
                    &prof.solid_fraction,
                    &prof.means[0],
                    &prof.means[1],
                    &prof.means[2],
                    &prof.means[3],
                    &prof.means[4],
                ],
            )?;
            println!("{}", comments.join("\n"));
        }
        Command::Layers { files, bed, out } => {
            let s = Series::open(&files.files)?;
            let fl = fluid_snapshots(&s)?;
            let r = reference(&s, &fl, &bed)?;
            let mut cols: [Vec<f64>; 9] = Default::default();
            for &i in &fl.with {
                let l = layers_at(&s, &fl, i)?;
                for k in 0..l.y.len() {
                    let row = [s.times()[i], l.y[k], l.y[k] - r.y0, l.dy[k], l.eps_s[k], 1.0 - l.eps_s[k], l.u_f[k], l.u_s[k], l.flux[k]];
                    for (c, v) in cols.iter_mut().zip(row) {
                        c.push(v);
                    }
                }
            }
            let comments = vec![
                format!(
                    "sedi-post layers {}: {} snapshots of {} layers, volume-weighted horizontal means; eps_f = 1 - eps_s",
                    s.label(),
                    fl.with.len(),
                    fl.layers.len()
                ),
                r.comment.clone(),
            ];
            let refs: Vec<&[f64]> = cols.iter().map(|c| c.as_slice()).collect();
            table::write(&out.join("layers.dat"), &comments, &["t", "y", "y_rel", "dy", "eps_s", "eps_f", "U_fx", "U_sx", "phi"], &refs)?;
            println!("{}", comments.join("\n"));
        }
        Command::Profiles { files, timing, phases, bed, out } => {
            let s = Series::open(&files.files)?;
            let fl = fluid_snapshots(&s)?;
            let r = reference(&s, &fl, &bed)?;
            let with: Vec<usize> = after_spinup(&fl.with.iter().map(|&i| s.times()[i]).collect::<Vec<_>>(), timing.period, timing.spinup)
                .into_iter()
                .map(|k| fl.with[k])
                .collect();
            let times: Vec<f64> = with.iter().map(|&i| s.times()[i]).collect();
            let tol = timing.tolerance.unwrap_or_else(|| eulerian::default_tolerance(&times, timing.period));
            for &ph in &phases {
                let hits = eulerian::at_phase(&times, timing.period, ph, tol).map_err(|e| format!("{}: {e}", s.label()))?;
                let at_phase = hits.iter().map(|&h| layers_at(&s, &fl, with[h])).collect::<Result<Vec<_>>>()?;
                let m = eulerian::mean_of(&at_phase);
                let y_rel: Vec<f64> = m.y.iter().map(|y| y - r.y0).collect();
                let comments = vec![
                    format!(
                        "sedi-post profiles {}: phase t/T = {ph} (period {} s), mean of {} snapshots at t = {:?} s",
                        s.label(),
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
            println!("{}\nwrote {} phase profiles to {}", r.comment, phases.len(), out.display());
        }
        Command::Transport { files, threshold, period, spinup, settle, bed, out } => {
            let s = Series::open(&files.files)?;
            let fl = fluid_snapshots(&s)?;
            let r = reference(&s, &fl, &bed)?;
            let area = bed_area(&s);
            let names = ["q_sf", "q_sf_grain_velocity", "grain_flux", "total_load", "still_bed_floor"];
            let (mut t, mut ys, mut q): (Vec<f64>, Vec<f64>, [Vec<f64>; 5]) = Default::default();
            for &i in &fl.with {
                let f = eulerian::fluxes(&layers_at(&s, &fl, i)?, &r.still, threshold);
                let g = eulerian::grain_flux(&s.particles(i)?, area);
                t.push(s.times()[i]);
                ys.push(f.y_s);
                for (c, v) in q.iter_mut().zip([f.q_sf, f.q_sf_grain_velocity, g, f.total_load, f.still_bed_floor]) {
                    c.push(v);
                }
            }
            let mut summary = vec![
                format!("source {}", s.label()),
                format!("files {}", s.files().len()),
                format!("snapshots {}", t.len()),
                format!("threshold {threshold}"),
                format!("y0 {:e}", r.y0),
                format!("d {:e}", r.d),
            ];
            let comments = vec![
                format!("sedi-post transport {}: fluxes in m^2/s", s.label()),
                format!("q_sf: Eq. 9, eps_s U_f,x from the bottom to y_s, the first height where eps_s < {threshold}; q_sf_grain_velocity: eps_s U_s,x to y_s; grain_flux: sum of V_p u_x / bed area ({area:e} m^2); total_load: eps_s U_f,x over the whole column; still_bed_floor: eps_s0 U_f,x by Eq. 9, eps_s0 the still bed's"),
                r.comment.clone(),
            ];
            let phase: Vec<f64> = t.iter().map(|&ti| period.map_or(f64::NAN, |p| ti / p)).collect();
            let y_rel: Vec<f64> = ys.iter().map(|y| y - r.y0).collect();
            table::write(
                &out.join("transport.dat"),
                &comments,
                &["t", "t_over_T", "y_s", "y_s_rel", "q_sf", "q_sf_grain_velocity", "grain_flux", "total_load", "still_bed_floor"],
                &[&t, &phase, &ys, &y_rel, &q[0], &q[1], &q[2], &q[3], &q[4]],
            )?;
            if let Some(period) = period {
                summary.extend(periods(&t, &q, &names, period, spinup, settle, &out)?);
            }
            println!("{}", summary.join("\n"));
            write_text(&out.join("transport_summary.txt"), &summary)?;
        }
        Command::Pdf { files, timing, phases, grains: g, out } => {
            let s = Series::open(&files.files)?;
            let mut with_contacts = Vec::new();
            for i in 0..s.len() {
                if s.contacts(i)?.is_some() {
                    with_contacts.push(i);
                }
            }
            let times_all: Vec<f64> = with_contacts.iter().map(|&i| s.times()[i]).collect();
            let with_contacts: Vec<usize> = after_spinup(&times_all, timing.period, timing.spinup).into_iter().map(|k| with_contacts[k]).collect();
            if with_contacts.is_empty() {
                return Err(format!("{}: no snapshot from t = {} s on holds contacts", s.label(), timing.spinup as f64 * timing.period));
            }
            let times: Vec<f64> = with_contacts.iter().map(|&i| s.times()[i]).collect();
            let tol = timing.tolerance.unwrap_or_else(|| eulerian::default_tolerance(&times, timing.period));
            for &ph in &phases {
                let hits = eulerian::at_phase(&times, timing.period, ph, tol).map_err(|e| format!("{}: snapshots with contacts: {e}", s.label()))?;
                let samples = hits.iter().map(|&h| sample(&s, with_contacts[h], &g, &world, &out)).collect::<Result<Vec<_>>>()?;
                write_pdfs(
                    &samples,
                    &format!("sedi-post pdf {}: phase {ph}, snapshots at t = {:?} s", s.label(), hits.iter().map(|&h| times[h]).collect::<Vec<_>>()),
                    &phase_name(ph),
                    &out,
                )?;
            }
            println!("wrote probability densities at {} phase(s) to {}", phases.len(), out.display());
        }
        Command::Network { files, pick: which, fixed_types, out } => {
            let s = Series::open(&files.files)?;
            let i = pick(&s, &which)?;
            let p = s.particles(i)?;
            let c = s.contacts(i)?.ok_or_else(|| format!("{}: has no contacts", s.name(i)))?;
            let counted = micro::counted(&p, &c, &micro::mobile(&p, &fixed_types)).map_err(|e| format!("{}: {e}", s.name(i)))?;
            if let Some(dir) = out.parent() {
                std::fs::create_dir_all(dir).map_err(|e| format!("create {}: {e}", dir.display()))?;
            }
            vtk::write_network(&out, &p, &c, &counted, norm(s.info().gravity))?;
            println!(
                "wrote {} contacts of {} to {} ({} between fixed grains left out)",
                counted.contact.len(),
                s.name(i),
                out.display(),
                counted.fixed_fixed
            );
        }
    }
    Ok(())
}

/// The per-period part of `transport`: each whole period's means of the quantities `q` (named `names`) into
/// transport_periods.dat, the spin-up (given, or automatic on q_sf = q[0] with relative change `settle`), and the
/// summary lines: the net rate of each quantity over the measured periods with its standard error.
fn periods(t: &[f64], q: &[Vec<f64>], names: &[&str], period: f64, spinup: Option<usize>, settle: f64, out: &Path) -> Result<Vec<String>> {
    let whole = eulerian::whole_periods(t, period);
    let means: Vec<Vec<f64>> = q.iter().map(|qi| whole.iter().map(|p| eulerian::period_mean(t, qi, p, period)).collect()).collect();
    let mut lines = vec![format!("period {period:e}"), format!("whole_periods {}", whole.len())];
    let skip = match spinup {
        Some(n) => {
            lines.push(format!("spinup_periods {n} given"));
            Some(n)
        }
        None => {
            let found = eulerian::spinup(&whole, &means[0], settle);
            lines.push(match found {
                Some(n) => {
                    format!("spinup_periods {n} automatic: period {n} is the first (>= 1) whose mean q_sf the next period's is within {settle} of")
                }
                None => format!(
                    "spinup_periods none automatic: no period >= 1 whose mean q_sf the next period's is within {settle} of ({} whole periods)",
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
    let refs: Vec<&[f64]> = columns.iter().map(|c| c.as_slice()).collect();
    let comments = vec![format!("sedi-post transport: the mean of each quantity (m^2/s) over each whole period of {period} s (the rectangle rule on the snapshots); measured: after the spin-up")];
    table::write(&out.join("transport_periods.dat"), &comments, &header, &refs)?;
    Ok(lines)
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
    table::write(&out.join(format!("pdf_voronoi_phase_{name}.dat")), &comments, &["voronoi", "pdf", "pdf_interior"], &[&vx, &vp, &vpi])?;
    let cmax = cn.iter().cloned().fold(12.0, f64::max);
    let (cx, cp, _) = micro::density(&cn, -0.5, cmax + 0.5, cmax as usize + 1);
    let (_, cpi, _) = micro::density(&cn_in, -0.5, cmax + 0.5, cmax as usize + 1);
    table::write(&out.join(format!("pdf_cn_phase_{name}.dat")), &comments, &["cn", "pdf", "pdf_interior"], &[&cx, &cp, &cpi])?;
    let (fx, fp) = micro::linear_density(&forces, 0.5);
    table::write(&out.join(format!("pdf_contact_force_phase_{name}.dat")), &comments, &["fn_over_mg", "pdf"], &[&fx, &fp])?;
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
    table::write(&out.join(format!("pdf_normal_sum_phase_{name}.dat")), &comments, &["normal_sum", "pdf"], &[&nx, &np])?;
    let (bx, bm, bc) = micro::binned_mean(&vor, &cn, 0.0, 1.0, 50);
    let bc: Vec<f64> = bc.iter().map(|&c| c as f64).collect();
    table::write(&out.join(format!("cn_vs_voronoi_phase_{name}.dat")), &comments, &["voronoi", "mean_cn", "grains"], &[&bx, &bm, &bc])?;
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
