//! `sedi-post`: the paper's transport and micromechanics quantities from a sediFoamRs snapshot file.

use clap::{Args, Parser, Subcommand};
use sedibridge::snapshot::{ParticleSnapshot, SnapshotReader};
use sedibridge::vector3::norm;
use sedipost::{eulerian, kernel, micro, table, voronoi, vtk};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "sedi-post",
    version,
    about = "Transport and micromechanics of a sediFoamRs run, from its snapshot file (postProcessing/snapshots/<startTime>/snapshots.h5, or sedi-lammps --snapshot)",
    long_about = "Transport and micromechanics of a sediFoamRs run, from its snapshot file \
(postProcessing/snapshots/<startTime>/snapshots.h5 of a coupled run, or the file of `sedi-lammps --snapshot`). \
Every command writes whitespace-separated tables (SI units, columns named in the header) into --out; \
tools/sedi-plot.py draws them. x is streamwise and y vertical, as in the paper."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Args)]
struct Pick {
    /// the snapshot at this time (s), the nearest within half a write interval
    #[arg(long, conflicts_with = "index")]
    time: Option<f64>,
    /// the snapshot with this index (0 = the first); default: the last
    #[arg(long)]
    index: Option<usize>,
}

#[derive(Args)]
struct Micro {
    /// ghost-atom reach of the Voronoi tessellation across periodic sides, and the height above the highest grain
    /// where its cells end, in diameters of the largest grain (LAMMPS's log of it: voronoi.log.lammps in --out)
    #[arg(long, default_value_t = 6.0)]
    voronoi_cutoff: f64,
    /// grains at least this many (largest) diameters from the lowest and the highest grain centre are the
    /// bed's interior, summarised apart
    #[arg(long, default_value_t = 2.0)]
    interior: f64,
}

#[derive(Subcommand)]
enum Command {
    /// List the snapshots: time, particle count, whether fluid fields and contacts were written
    Info { file: PathBuf },
    /// Per grain: Voronoi solid fraction, coordination number, normal contact force / weight (micro_<i>.dat),
    /// and a summary (micro_<i>_summary.txt): means over all grains and over the interior, and the contact force
    /// that the grains of --support-types take from the others (the fixed bottom layers carry the bed's weight)
    Micro {
        file: PathBuf,
        #[command(flatten)]
        pick: Pick,
        #[command(flatten)]
        micro: Micro,
        /// atom types that support the bed (the fixed layers), comma-separated
        #[arg(long, value_delimiter = ',')]
        support_types: Vec<i32>,
        #[arg(long, default_value = "post")]
        out: PathBuf,
    },
    /// Gaussian-kernel profiles (paper's Eqs. A.1-A.2) on a 1 x N x 1 grid of cell height h, mirrored at the
    /// bottom: number density, solid fraction, and kernel means of the Voronoi fraction, coordination number,
    /// contact force / weight and streamwise grain velocity (kernel_<i>.dat)
    Kernel {
        file: PathBuf,
        #[command(flatten)]
        pick: Pick,
        #[command(flatten)]
        micro: Micro,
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
        #[arg(long, default_value = "post")]
        out: PathBuf,
    },
    /// Horizontally averaged eps_s, U_f,x, U_s,x and the flux phi = eps_s U_f,x at the given phases, averaged
    /// over every period the snapshots hold (profiles_phase_<phase>.dat)
    Profiles {
        file: PathBuf,
        /// the wave period T (s)
        #[arg(long)]
        period: f64,
        /// phases t/T, comma-separated (default: the paper's eight)
        #[arg(long, value_delimiter = ',', default_value = "0,0.08,0.21,0.33,0.42,0.56,0.71,0.89")]
        phases: Vec<f64>,
        /// how far from a phase a snapshot may be, in t/T (default half the write interval)
        #[arg(long)]
        tolerance: Option<f64>,
        #[arg(long, default_value = "post")]
        out: PathBuf,
    },
    /// The transport rate q_sf(t) (paper's Eq. 9: phi integrated from the bottom to where eps_s falls below the
    /// threshold) at every snapshot with fluid fields (transport.dat), and with --period the net rate over the
    /// whole periods
    Transport {
        file: PathBuf,
        #[arg(long, default_value_t = 0.08)]
        threshold: f64,
        /// the wave period T (s)
        #[arg(long)]
        period: Option<f64>,
        #[arg(long, default_value = "post")]
        out: PathBuf,
    },
    /// Probability densities of the Voronoi fraction, coordination number and contact force / weight, and the
    /// mean coordination number against the Voronoi fraction, at the given phases (pdf_phase_<phase>.dat,
    /// cn_vs_voronoi_phase_<phase>.dat), from the snapshots there that hold contacts
    Pdf {
        file: PathBuf,
        #[arg(long)]
        period: f64,
        #[arg(long, value_delimiter = ',', default_value = "0,0.21,0.71")]
        phases: Vec<f64>,
        #[arg(long)]
        tolerance: Option<f64>,
        #[command(flatten)]
        micro: Micro,
        #[arg(long, default_value = "post")]
        out: PathBuf,
    },
    /// The contact-force network as VTK polydata lines with the force as cell data (for Tube in ParaView)
    Network {
        file: PathBuf,
        #[command(flatten)]
        pick: Pick,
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

fn open(file: &Path) -> Result<SnapshotReader> {
    SnapshotReader::open(file).map_err(|e| e.to_string())
}

fn pick(r: &SnapshotReader, p: &Pick) -> Result<usize> {
    let n = r.times().len();
    if n == 0 {
        return Err(format!("{}: the file holds no snapshots", r.path().display()));
    }
    if let Some(i) = p.index {
        return if i < n { Ok(i) } else { Err(format!("{}: snapshot {i} does not exist (0 .. {})", r.path().display(), n - 1)) };
    }
    let Some(t) = p.time else { return Ok(n - 1) };
    let times = r.times();
    let tol = eulerian::default_tolerance(times, 1.0).max(1e-12 * t.abs());
    let i = (0..n).min_by(|&a, &b| (times[a] - t).abs().total_cmp(&(times[b] - t).abs())).expect("n > 0");
    if (times[i] - t).abs() > tol {
        return Err(format!(
            "{}: no snapshot at t = {t} s (the snapshots span {} to {} s)",
            r.path().display(),
            times[0],
            times[n - 1]
        ));
    }
    Ok(i)
}

fn particles(r: &SnapshotReader, i: usize) -> Result<ParticleSnapshot> {
    let p = r.particles(i).map_err(|e| e.to_string())?;
    if p.is_empty() {
        return Err(format!("{}: snapshot {i} (t = {} s) has no particles", r.path().display(), r.times()[i]));
    }
    Ok(p)
}

/// Per-grain micromechanics of snapshot i: Voronoi fraction, coordination number, contact force / weight.
struct Grains {
    p: ParticleSnapshot,
    voronoi: Vec<f64>,
    cn: Vec<f64>,
    load: Vec<f64>,
    contacts: sedibridge::snapshot::Contacts,
}

fn grains(r: &SnapshotReader, i: usize, m: &Micro, world: &mpi::topology::SimpleCommunicator, out: &Path) -> Result<Grains> {
    use mpi::topology::Communicator;
    let p = particles(r, i)?;
    let contacts = r.contacts(i).map_err(|e| e.to_string())?.ok_or_else(|| {
        format!("{}: snapshot {i} (t = {} s) has no contacts (written at contactWriteInterval)", r.path().display(), r.times()[i])
    })?;
    let info = r.info().map_err(|e| e.to_string())?;
    let g = norm(info.gravity);
    let (cn, load) = micro::coordination_and_load(&p, &contacts, g).map_err(|e| format!("{}: {e}", r.path().display()))?;
    let dmax = p.d.iter().cloned().fold(0.0, f64::max);
    std::fs::create_dir_all(out).map_err(|e| format!("create {}: {e}", out.display()))?;
    let voronoi = voronoi::solid_fractions(world.duplicate(), &info, &p, m.voronoi_cutoff * dmax, &out.join("voronoi.log.lammps"))?;
    Ok(Grains { p, voronoi, cn: cn.iter().map(|&c| f64::from(c)).collect(), load, contacts })
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { f64::NAN } else { s / n as f64 }
}

fn phase_name(phase: f64) -> String {
    format!("{phase:.2}")
}

fn run(command: Command) -> Result<()> {
    let universe = mpi::initialize().ok_or("MPI could not be initialised")?;
    let world = {
        use mpi::topology::Communicator;
        universe.world().duplicate()
    };
    match command {
        Command::Info { file } => {
            let r = open(&file)?;
            let info = r.info().map_err(|e| e.to_string())?;
            println!("{}: box {:?} .. {:?}, periodic {:?}, gravity {:?}", file.display(), info.sim_box.lo, info.sim_box.hi, info.sim_box.periodic, info.gravity);
            let cells = r.mesh().map_err(|e| e.to_string())?.map(|m| m.volume.len());
            println!("fluid mesh: {}", cells.map_or("none".into(), |c| format!("{c} cells")));
            println!("# index time particles fluid contacts");
            for (i, t) in r.times().iter().enumerate() {
                let n = r.particles(i).map_err(|e| e.to_string())?.len();
                let fluid = cells.map(|c| r.fluid(i, c)).transpose().map_err(|e| e.to_string())?.flatten().is_some();
                let contacts = r.contacts(i).map_err(|e| e.to_string())?.map_or(0, |c| c.len());
                println!("{i} {t:e} {n} {} {contacts}", if fluid { "yes" } else { "no" });
            }
        }
        Command::Micro { file, pick: which, micro: m, support_types, out } => {
            let r = open(&file)?;
            let i = pick(&r, &which)?;
            let gr = grains(&r, i, &m, &world, &out)?;
            let p = &gr.p;
            let col = |f: &dyn Fn(usize) -> f64| (0..p.len()).map(f).collect::<Vec<f64>>();
            let path = out.join(format!("micro_{i}.dat"));
            let comments = vec![format!("sedi-post micro {} snapshot {i} t = {:e} s", file.display(), r.times()[i]), "load = sum of |normal contact force| / (m |g|)".into()];
            table::write(
                &path,
                &comments,
                &["tag", "type", "d", "x", "y", "z", "voronoi", "cn", "load"],
                &[&col(&|k| f64::from(p.tag[k])), &col(&|k| f64::from(p.kind[k])), &p.d, &col(&|k| p.x[k][0]), &col(&|k| p.x[k][1]), &col(&|k| p.x[k][2]), &gr.voronoi, &gr.cn, &gr.load],
            )?;
            let dmax = p.d.iter().cloned().fold(0.0, f64::max);
            let (ylo, yhi) = p.x.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x[1]), b.max(x[1])));
            let interior: Vec<usize> = (0..p.len()).filter(|&k| p.x[k][1] >= ylo + m.interior * dmax && p.x[k][1] <= yhi - m.interior * dmax).collect();
            let info = r.info().map_err(|e| e.to_string())?;
            let mut summary = vec![
                format!("snapshot {i}"),
                format!("time {:e}", r.times()[i]),
                format!("particles {}", p.len()),
                format!("contacts {}", gr.contacts.len()),
                format!("mean_voronoi {:e}", mean(gr.voronoi.iter().copied())),
                format!("mean_cn {:e}", mean(gr.cn.iter().copied())),
                format!("interior_particles {}", interior.len()),
                format!("interior_mean_voronoi {:e}", mean(interior.iter().map(|&k| gr.voronoi[k]))),
                format!("interior_mean_cn {:e}", mean(interior.iter().map(|&k| gr.cn[k]))),
                format!("interior_mean_load {:e}", mean(interior.iter().map(|&k| gr.load[k]))),
            ];
            if !support_types.is_empty() {
                let held = |k: usize| support_types.contains(&p.kind[k]);
                let f = micro::force_on(p, &gr.contacts, held).map_err(|e| format!("{}: {e}", file.display()))?;
                let g = norm(info.gravity);
                let weight: f64 = (0..p.len()).filter(|&k| !held(k)).map(|k| p.mass(k) * g).sum();
                summary.push(format!("support_force {:e} {:e} {:e}", f[0], f[1], f[2]));
                summary.push(format!("supported_weight {weight:e}"));
            }
            let text = summary.join("\n") + "\n";
            print!("{text}");
            let spath = out.join(format!("micro_{i}_summary.txt"));
            std::fs::write(&spath, text).map_err(|e| format!("write {}: {e}", spath.display()))?;
        }
        Command::Kernel { file, pick: which, micro: m, bandwidth, cells, height, bottom, out } => {
            let r = open(&file)?;
            let i = pick(&r, &which)?;
            let gr = grains(&r, i, &m, &world, &out)?;
            let p = &gr.p;
            let info = r.info().map_err(|e| e.to_string())?;
            let dmax = p.d.iter().cloned().fold(0.0, f64::max);
            let (b, h) = (bandwidth.unwrap_or(4.0 * dmax), height.unwrap_or(dmax));
            if !(b > 0.0 && h > 0.0 && cells > 0) {
                return Err(format!("--bandwidth {b}, --height {h} and --cells {cells} must be positive"));
            }
            let (lo, hi) = (info.sim_box.lo, info.sim_box.hi);
            let grid = kernel::Grid { bottom: bottom.unwrap_or(lo[1]), h, cells, area: (hi[0] - lo[0]) * (hi[2] - lo[2]) };
            let y: Vec<f64> = p.x.iter().map(|x| x[1]).collect();
            let vol: Vec<f64> = (0..p.len()).map(|i| p.volume(i)).collect();
            let ux: Vec<f64> = p.v.iter().map(|v| v[0]).collect();
            let prof = kernel::profiles(&grid, b, &y, &vol, &[&gr.voronoi, &gr.cn, &gr.load, &ux]);
            let yc: Vec<f64> = (0..cells).map(|k| grid.centre(k)).collect();
            let top = grid.bottom + cells as f64 * h;
            let counted: f64 = prof.number_density.iter().map(|n| n * h * grid.area).sum();
            let comments = vec![
                format!("sedi-post kernel {} snapshot {i} t = {:e} s: b = {b:e} m, {cells} cells of {h:e} m from y = {:e} m, area {:e} m^2", file.display(), r.times()[i], grid.bottom, grid.area),
                format!("grains {} , integral of n over the grid {counted:.9e} (grains within 3b of the top {})", p.len(), y.iter().filter(|&&yi| yi > top - 3.0 * b).count()),
            ];
            table::write(&out.join(format!("kernel_{i}.dat")), &comments, &["y", "n", "solid_fraction", "voronoi", "cn", "load", "u_x"], &[&yc, &prof.number_density, &prof.solid_fraction, &prof.means[0], &prof.means[1], &prof.means[2], &prof.means[3]])?;
            println!("{}", comments.join("\n"));
        }
        Command::Profiles { file, period, phases, tolerance, out } => {
            let r = open(&file)?;
            let (mesh, fluid_times) = fluid_snapshots(&r)?;
            let times: Vec<f64> = fluid_times.iter().map(|&i| r.times()[i]).collect();
            let tol = tolerance.unwrap_or_else(|| eulerian::default_tolerance(&times, period));
            let centre_y: Vec<f64> = mesh.centre.iter().map(|c| c[1]).collect();
            let layers = eulerian::layers_of(&centre_y);
            for &ph in &phases {
                let hits = eulerian::at_phase(&times, period, ph, tol).map_err(|e| format!("{}: {e}", file.display()))?;
                let at_phase = hits
                    .iter()
                    .map(|&h| layers_at(&r, &mesh, &layers, &centre_y, fluid_times[h]))
                    .collect::<Result<Vec<_>>>()?;
                let s = eulerian::mean_of(&at_phase);
                let comments = vec![format!("sedi-post profiles {}: phase t/T = {ph} (period {period} s), mean of {} snapshots at t = {:?} s", file.display(), hits.len(), hits.iter().map(|&h| times[h]).collect::<Vec<_>>())];
                table::write(&out.join(format!("profiles_phase_{}.dat", phase_name(ph))), &comments, &["y", "dy", "eps_s", "U_fx", "U_sx", "phi"], &[&s.y, &s.dy, &s.eps_s, &s.u_f, &s.u_s, &s.flux])?;
            }
            println!("wrote {} phase profiles to {}", phases.len(), out.display());
        }
        Command::Transport { file, threshold, period, out } => {
            let r = open(&file)?;
            let (mesh, fluid_times) = fluid_snapshots(&r)?;
            let centre_y: Vec<f64> = mesh.centre.iter().map(|c| c[1]).collect();
            let layers = eulerian::layers_of(&centre_y);
            let (mut t, mut q, mut ys) = (Vec::new(), Vec::new(), Vec::new());
            for &i in &fluid_times {
                let l = layers_at(&r, &mesh, &layers, &centre_y, i)?;
                let (qi, yi) = eulerian::transport_rate(&l, threshold);
                t.push(r.times()[i]);
                q.push(qi);
                ys.push(yi);
            }
            let mut comments = vec![format!("sedi-post transport {}: q_sf = integral of eps_s U_f,x dy up to eps_s = {threshold}", file.display())];
            if let Some(period) = period {
                match eulerian::net_rate(&t, &q, period) {
                    Some((rate, n)) => comments.push(format!("net_rate {rate:e} m^2/s over {n} period(s) of {period} s")),
                    None => comments.push(format!("net_rate not available: the snapshots span less than one period of {period} s")),
                }
            }
            let phase: Vec<f64> = t.iter().map(|&ti| period.map_or(f64::NAN, |p| ti / p)).collect();
            table::write(&out.join("transport.dat"), &comments, &["t", "t_over_T", "q_sf", "y_s"], &[&t, &phase, &q, &ys])?;
            println!("{}", comments.join("\n"));
        }
        Command::Pdf { file, period, phases, tolerance, micro: m, out } => {
            let r = open(&file)?;
            let with_contacts: Vec<usize> = (0..r.times().len()).filter(|&i| matches!(r.contacts(i), Ok(Some(_)))).collect();
            if with_contacts.is_empty() {
                return Err(format!("{}: no snapshot holds contacts", file.display()));
            }
            let times: Vec<f64> = with_contacts.iter().map(|&i| r.times()[i]).collect();
            let tol = tolerance.unwrap_or_else(|| eulerian::default_tolerance(&times, period));
            for &ph in &phases {
                let hits = eulerian::at_phase(&times, period, ph, tol).map_err(|e| format!("{}: snapshots with contacts: {e}", file.display()))?;
                let (mut vor, mut cn, mut load) = (Vec::new(), Vec::new(), Vec::new());
                for &h in &hits {
                    let gr = grains(&r, with_contacts[h], &m, &world, &out)?;
                    vor.extend(gr.voronoi);
                    cn.extend(gr.cn);
                    load.extend(gr.load);
                }
                let (vx, vp, _) = micro::density(&vor, 0.0, 1.0, 50);
                let cmax = cn.iter().cloned().fold(0.0, f64::max).max(12.0);
                let (cx, cp, _) = micro::density(&cn, -0.5, cmax + 0.5, cmax as usize + 1);
                let lmax = load.iter().cloned().fold(0.0, f64::max).max(1.0);
                let (lx, lp, _) = micro::density(&load, 0.0, lmax, 50);
                let name = phase_name(ph);
                let comments = vec![format!("sedi-post pdf {}: phase {ph}, {} grains from {} snapshot(s)", file.display(), vor.len(), hits.len())];
                table::write(&out.join(format!("pdf_voronoi_phase_{name}.dat")), &comments, &["voronoi", "pdf"], &[&vx, &vp])?;
                table::write(&out.join(format!("pdf_cn_phase_{name}.dat")), &comments, &["cn", "pdf"], &[&cx, &cp])?;
                table::write(&out.join(format!("pdf_load_phase_{name}.dat")), &comments, &["load", "pdf"], &[&lx, &lp])?;
                let (bx, bm, bc) = micro::binned_mean(&vor, &cn, 0.0, 1.0, 50);
                let bc: Vec<f64> = bc.iter().map(|&c| c as f64).collect();
                table::write(&out.join(format!("cn_vs_voronoi_phase_{name}.dat")), &comments, &["voronoi", "mean_cn", "grains"], &[&bx, &bm, &bc])?;
            }
            println!("wrote probability densities at {} phase(s) to {}", phases.len(), out.display());
        }
        Command::Network { file, pick: which, out } => {
            let r = open(&file)?;
            let i = pick(&r, &which)?;
            let p = particles(&r, i)?;
            let c = r.contacts(i).map_err(|e| e.to_string())?.ok_or_else(|| format!("{}: snapshot {i} has no contacts", file.display()))?;
            let g = norm(r.info().map_err(|e| e.to_string())?.gravity);
            if let Some(dir) = out.parent() {
                std::fs::create_dir_all(dir).map_err(|e| format!("create {}: {e}", dir.display()))?;
            }
            vtk::write_network(&out, &p, &c, g)?;
            println!("wrote {} contacts of snapshot {i} to {}", c.len(), out.display());
        }
    }
    Ok(())
}

/// The mesh (with cell heights) and the snapshots that hold fluid fields; an error if there are none.
fn fluid_snapshots(r: &SnapshotReader) -> Result<(sedibridge::snapshot::FluidMesh, Vec<usize>)> {
    let mesh = r.mesh().map_err(|e| e.to_string())?.ok_or_else(|| format!("{}: no fluid mesh (/mesh): not a coupled run", r.path().display()))?;
    let mut with = Vec::new();
    for i in 0..r.times().len() {
        if r.fluid(i, mesh.volume.len()).map_err(|e| e.to_string())?.is_some() {
            with.push(i);
        }
    }
    if with.is_empty() {
        return Err(format!("{}: no snapshot holds fluid fields", r.path().display()));
    }
    Ok((mesh, with))
}

fn layers_at(r: &SnapshotReader, mesh: &sedibridge::snapshot::FluidMesh, layers: &[Vec<usize>], centre_y: &[f64], i: usize) -> Result<eulerian::Layers> {
    let f = r.fluid(i, mesh.volume.len()).map_err(|e| e.to_string())?.expect("a fluid snapshot");
    let ux: Vec<f64> = f.u.iter().map(|u| u[0]).collect();
    let usx: Vec<f64> = f.u_s.iter().map(|u| u[0]).collect();
    Ok(eulerian::average(layers, centre_y, &mesh.volume, &mesh.height, &f.eps_s, &ux, &usx))
}
