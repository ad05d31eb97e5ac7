//! The coupling step itself: route the grains, average the particle phase onto the mesh, compute the grains'
//! forces, send them back to LAMMPS, and average their reaction for the fluid.

use super::routing::{owned_grains, reply, route, Census, GrainState, Particles, StepAt};
use super::Bridge;
use crate::averaging::{deposit, fluid_fraction, Smoother};
use crate::closures::pressure_gradient_force;
use crate::closures::{grain_forces, CellFlow, Eddies, FluidAtCells, GrainForces, Grains, HeldForce};
use crate::error::{BridgeError, Result, CLOUD_PROPERTIES};
use crate::geom::{sphere_volume, Vector3};
use crate::host::{FixOptions, LocalAtoms};
use crate::io::timing::{SediTimer, Stopwatch};
use crate::mesh::MeshGraph;
use crate::parallel::{Comm, RankBoxes};

impl CellFlow<'_> {
    fn check(&self, n_cells: usize) -> Result<()> {
        let sizes =
            [self.u.len(), self.grad_u.len(), self.grad_p.len(), self.ddt_u.len(), self.k.len(), self.epsilon.len()];
        if sizes.iter().any(|&n| n != n_cells) {
            return Err(BridgeError::usage(format!("couple: {n_cells} cells, but fields of sizes {sizes:?} given")));
        }
        if let Some(i) = self.u.iter().position(|v| v.iter().any(|c| !c.is_finite())) {
            return Err(BridgeError::usage(format!("couple: cell {i} has fluid velocity {:?}", self.u[i])));
        }
        let turbulence = self.k.iter().zip(self.epsilon);
        if let Some((i, (k, e))) = turbulence.enumerate().find(|(_, (k, e))| !(**k >= 0.0 && **e >= 0.0)) {
            return Err(BridgeError::usage(format!("couple: cell {i} has turbulence k {k}, epsilon {e}")));
        }
        Ok(())
    }
}

/// Deposit the extensive per-grain `amounts` into their cells, turn them into densities and smooth them together,
/// with the cell fields `alongside` sampled through the same kernels.
/// A coupling step's particles and forces, until they are sent to LAMMPS (after the fluid step, with
/// `particlePressureGradTheta` above 0).
pub(super) struct PendingForces {
    time: f64,
    particles: Particles,
    forces: GrainForces,
    eps_f: Vec<f64>,
}

fn average(
    smoother: &mut Smoother,
    mesh: &MeshGraph,
    comm: &dyn Comm,
    cells: &[i32],
    amounts: &[Vec<f64>],
    alongside: &mut [Vec<f64>],
) -> Result<Vec<Vec<f64>>> {
    let volumes = mesh.volumes();
    let mut fields: Vec<Vec<f64>> = amounts
        .iter()
        .map(|amount| {
            let mut field = vec![0.0; mesh.n_cells()];
            deposit(cells, amount, &mut field);
            for (f, v) in field.iter_mut().zip(volumes) {
                *f /= v;
            }
            field
        })
        .collect();
    let mut views: Vec<&mut [f64]> = fields.iter_mut().map(|f| f.as_mut_slice()).collect();
    let mut along: Vec<&mut [f64]> = alongside.iter_mut().map(|f| f.as_mut_slice()).collect();
    smoother.smooth_alongside(mesh, comm, &mut views, &mut along)?;
    Ok(fields)
}

impl Bridge {
    /// One coupling step at simulated time `time` (s), given this rank's cell fields: route the particles to the
    /// ranks whose cells hold them, average them onto the mesh, compute their forces, and send the forces back to
    /// LAMMPS's owner ranks, where `fix fluid/drag` takes them.
    ///
    /// The particle phase is averaged onto the mesh (deposition and diffusion smoothing): the solid fraction eps_s
    /// (capped at maxPossibleAlpha), the solid velocity U_s and the drag coefficient Kd, for `cell_fields`; each
    /// particle's drag uses eps_f = 1 − eps_s of its cell. On return, `force_density` (three per local cell) holds
    /// the smoothed reaction of the particles' drag and lift on the fluid (N/m^3), whose integral is minus the
    /// sum of those forces to 1e-10 (checked).
    pub fn couple(&mut self, time: f64, flow: &CellFlow, force_density: &mut [[f64; 3]]) -> Result<()> {
        let n_cells = self.mesh()?.n_cells();
        flow.check(n_cells)?;
        if force_density.len() != n_cells {
            return Err(BridgeError::usage(format!(
                "couple: {n_cells} cells but {} force densities",
                force_density.len()
            )));
        }
        if self.pending.is_some() {
            return Err(BridgeError::usage("couple: the last step's pressure force was not given (pressure_force)"));
        }
        if !self.has_coupled && self.config.turbulent_dispersion {
            let k_max = self.comm.max(flow.k.iter().cloned().fold(0.0, f64::max));
            if k_max == 0.0 {
                return Err(BridgeError::Dictionary {
                    file: CLOUD_PROPERTIES.into(),
                    entry: "turbulentDispersion".into(),
                    message: "on, but the turbulence model's k is zero everywhere (constant/turbulenceProperties: \
                              laminar?): the grains would see no eddy; switch it off, or use a RAS model"
                        .into(),
                });
            }
        }
        let at = StepAt { step: self.running()?.step, time };
        let particles = self.route(at)?;
        let (forces, eps_f) = self.couple_routed(at, &particles, flow, force_density)?;
        self.has_coupled = true;
        let pending = PendingForces { time, particles, forces, eps_f };
        if self.pressure_force_at_end() {
            self.pending = Some(pending);
            return Ok(());
        }
        self.send_forces(pending)
    }

    /// Whether the particles' pressure-gradient force waits for the pressure the fluid step solves for
    /// (`particlePressureGradTheta` above 0), given by [`Bridge::pressure_force`] after the fluid step.
    fn pressure_force_at_end(&self) -> bool {
        self.config.particle_pressure_grad && self.config.pressure_gradient_theta > 0.0
    }

    /// With `particlePressureGradTheta` theta above 0, after the fluid step: add to the forces of the step's
    /// particles theta times the pressure-gradient force of the solved pressure `grad_p` (Pa/m, per local cell;
    /// the start's 1 − theta and the drive's are in already), sampled through the step's kernels as at the start,
    /// and send the forces to LAMMPS. Nothing to do otherwise.
    pub fn pressure_force(&mut self, grad_p: &[[f64; 3]]) -> Result<()> {
        let Some(mut pending) = self.pending.take() else {
            return Ok(());
        };
        let mesh = self.mesh.as_ref().ok_or_else(|| BridgeError::usage("the mesh was not handed to the bridge"))?;
        if grad_p.len() != mesh.n_cells() {
            return Err(BridgeError::usage(format!(
                "pressure_force: {} cells but {} pressure gradients",
                mesh.n_cells(),
                grad_p.len()
            )));
        }
        let theta = self.config.pressure_gradient_theta;
        let comm = self.comm.as_ref();
        let clock = Stopwatch::start(comm, SediTimer::Averaging);
        let p = &pending.particles;
        let cells: Vec<i32> = p.cell.iter().map(|&c| c as i32).collect();
        let volume: Vec<f64> = p.d.iter().map(|d| sphere_volume(*d)).collect();
        let mut seen: Vec<Vec<f64>> = (0..3).map(|k| grad_p.iter().map(|g| g[k]).collect()).collect();
        let smoother = self.smoother.as_mut().expect("built at the step's coupling");
        // the same deposits as at the coupling, so the same region and kernel: the complement of the fluid's
        // −eps_f grad(p) again
        average(smoother, mesh, comm, &cells, &[volume], &mut seen)?;
        for (i, held) in pending.forces.held.iter_mut().enumerate() {
            let c = p.cell[i] as usize;
            let f = theta * pressure_gradient_force(p.d[i], Vector3::new(seen[0][c], seen[1][c], seen[2][c]));
            for k in 0..3 {
                held.force[k] += f[k];
            }
        }
        clock.stop(&mut self.timers);
        self.send_forces(pending)
    }

    /// Send each particle's held force to the LAMMPS rank that owns it, write the particle table, and count the
    /// coupling step.
    fn send_forces(&mut self, step: PendingForces) -> Result<()> {
        let clock = Stopwatch::start(self.comm.as_ref(), SediTimer::Routing);
        reply(self.comm.as_ref(), &step.particles, &step.forces.held, self.running()?.table());
        clock.stop(&mut self.timers);
        self.write_trajectory(step.time, &step.particles, &step.forces, &step.eps_f)?;
        self.running_mut()?.step += 1;
        Ok(())
    }

    /// Route LAMMPS's atoms to the ranks whose cells hold them (see [`route`]), each searched from its cell at
    /// the last step when this rank had it, and account for the grains that came and went since (see
    /// [`super::turnover`]).
    fn route(&mut self, at: StepAt) -> Result<Particles> {
        let clock = Stopwatch::start(self.comm.as_ref(), SediTimer::Routing);
        let (local, sim_box, natoms) = match self.running()?.lammps.as_ref() {
            Some(lammps) => (lammps.local_atoms()?, Some(lammps.simulation_box()?), Some(lammps.natoms() as u64)),
            None => (LocalAtoms::default(), None, None), // a prescribed bed: no discrete particles
        };
        let owned = owned_grains(&local, sim_box.as_ref())?;
        if self.rank_boxes.is_none() {
            self.rank_boxes = Some(RankBoxes::gather(self.comm.as_ref(), self.mesh_bounds));
        }
        clock.stop(&mut self.timers);
        let locator =
            self.locator.as_ref().ok_or_else(|| BridgeError::usage("the cells were not handed to the bridge"))?;
        let last_cell = &self.last_cell;
        let locate = |g: &GrainState| locator.locate(g.x, last_cell.get(&(g.tag as i32)).copied());
        let boxes = self.rank_boxes.as_ref().expect("gathered above");
        let ledger = &self.ledger;
        let at_outlet = |tag: i64| ledger.at_outlet(tag).is_some();
        let census = Census { lammps_atoms: natoms, at_outlet: &at_outlet };
        let routed = route(self.comm.as_ref(), boxes, &owned, at, locate, &census, &mut self.timers)?;
        let comm = std::rc::Rc::clone(&self.comm);
        let clock = Stopwatch::start(comm.as_ref(), SediTimer::Routing);
        let grains = self.account_turnover(at, &owned, routed.owned, &routed.leaving, sim_box.as_ref())?;
        clock.stop(&mut self.timers);
        let particles = routed.particles;
        self.ledger.routed(&particles);
        self.grains_coupled = Some(grains);
        self.most_grains = self.most_grains.max(particles.len());
        self.last_cell = particles.tag.iter().copied().zip(particles.cell.iter().copied()).collect();
        Ok(particles)
    }

    /// Average this rank's routed particles onto its cells and compute their forces (see `couple`); with them, the
    /// fluid fraction at each particle.
    fn couple_routed(
        &mut self,
        at: StepAt,
        p: &Particles,
        flow: &CellFlow,
        force_density: &mut [[f64; 3]],
    ) -> Result<(GrainForces, Vec<f64>)> {
        let fluid = self.fluid.expect("checked at start");
        let held_over = self.held_drag_step()?;
        let eddies = self.eddies()?;
        let config = &self.config;
        let mesh = self.mesh.as_ref().ok_or_else(|| BridgeError::usage("the mesh was not handed to the bridge"))?;
        let n_cells = mesh.n_cells();
        let comm = self.comm.as_ref();
        let n = p.len();
        let clock = Stopwatch::start(comm, SediTimer::Averaging);
        let cells: Vec<i32> = p.cell.iter().map(|&c| c as i32).collect();

        // The averaging's bandwidth defaults to 4 times the largest diameter (the paper's b = 4 d).
        if self.smoother.is_none() {
            let bandwidth = match config.diffusion_bandwidth {
                Some(b) => b,
                None => 4.0 * comm.max(p.d.iter().cloned().fold(0.0, f64::max)),
            };
            let mut smoother = Smoother::new(mesh, &config.smoothing(bandwidth))?;
            smoother.resume_layers(self.resumed.region_layers);
            self.smoother = Some(smoother);
        }
        let smoother = self.smoother.as_mut().expect("built above");
        let volumes = mesh.volumes();

        // Solid fraction first, with the solid momentum: the drag of each particle depends on eps_f at it.
        // Alongside, the pressure gradient the particles feel, sampled through the same kernels: the smoothing
        // is self-adjoint (volume-weighted), so sum_i V_p (S grad p)(cell_i) = integral of eps_s grad p, and the
        // particles' pressure force is exactly the complement of the fluid's −eps_f grad p: the mixture carries
        // the whole gradient (a fluidised bed's pressure drop is its weight).
        let particle_volume: Vec<f64> = p.d.iter().map(|d| sphere_volume(*d)).collect();
        // the start's share of the solved pressure's gradient (all of it at theta = 0), the end's after the step
        let start_share = 1.0 - config.pressure_gradient_theta;
        let pressure_now = config.particle_pressure_grad && start_share > 0.0;
        let mut grad_p: Vec<Vec<f64>> = if pressure_now {
            (0..3).map(|k| flow.grad_p.iter().map(|g| g[k]).collect()).collect()
        } else {
            Vec::new()
        };
        let momentum = |k: usize| (0..n).map(|i| particle_volume[i] * p.v[i][k]).collect();
        let amounts = [particle_volume.clone(), momentum(0), momentum(1), momentum(2)];
        let mut phase = average(smoother, mesh, comm, &cells, &amounts, &mut grad_p)?.into_iter();
        let solid = phase.next().expect("four fields");
        let momentum: Vec<Vec<f64>> = phase.collect();
        let mut eps_f_cells = vec![0.0; n_cells];
        // The smoothing's solution is exact to its tolerance, relative to the field: 100 times that is noise.
        let largest = solid.iter().cloned().fold(0.0, f64::max);
        fluid_fraction(
            &solid,
            config.max_possible_alpha,
            100.0 * config.diffusion_tolerance * largest,
            &mut eps_f_cells,
        )?;
        let grad_p_seen: Vec<[f64; 3]> = if pressure_now {
            (0..n_cells).map(|c| std::array::from_fn(|k| start_share * grad_p[k][c])).collect()
        } else if config.particle_pressure_grad {
            vec![[0.0; 3]; n_cells] // the drive's part now, the solved pressure's after the fluid step
        } else {
            Vec::new()
        };
        clock.stop(&mut self.timers);

        // Forces on the particles: drag (implicit coefficient K), lift, buoyancy, the pressure gradient.
        let clock = Stopwatch::start(comm, SediTimer::Closures);
        let grains = Grains { tag: &p.tag, x: &p.x, v: &p.v, d: &p.d, cell: &p.cell };
        let seen = FluidAtCells {
            flow,
            centres: mesh.centres(),
            eps_f: &eps_f_cells,
            grad_p_seen: &grad_p_seen,
            drive_grad_p: self.drive_acceleration.map(|a| -fluid.rho * a),
            eddies,
        };
        let forces = grain_forces(&config.closures(), &fluid, &grains, &seen)
            .map_err(|e| BridgeError::from(e).at_step(at.step, at.time))?;
        // the grain whose held drag is least stable here, judged after the reaction's sums (no reduction of its own)
        let least_stable = held_over.and_then(|h| least_stable_drag(h, p, &forces.held, fluid.rho));
        clock.stop(&mut self.timers);

        // The particle phase on the mesh: eps_s, U_s = (V_p u_p averaged) / eps_s, Kd = (K averaged) / rho_f,
        // and the reaction, minus the averaged drag and lift.
        let clock = Stopwatch::start(comm, SediTimer::Averaging);
        let reaction = |k: usize| forces.exchanged.iter().map(|f| -f[k]).collect();
        let amounts = [forces.held.iter().map(|h| h.drag_coefficient).collect(), reaction(0), reaction(1), reaction(2)];
        let mut exchanged = average(smoother, mesh, comm, &cells, &amounts, &mut [])?.into_iter();
        let k_d = exchanged.next().expect("four fields");
        let r: Vec<Vec<f64>> = exchanged.collect();
        // The reaction conserves momentum: its integral is minus the sum of the forces, over all ranks.
        let mut sums = [0.0; 8];
        for j in 0..n_cells {
            force_density[j] = [r[0][j], r[1][j], r[2][j]];
            for c in 0..3 {
                sums[c] += force_density[j][c] * volumes[j];
            }
        }
        for f in &forces.exchanged {
            for c in 0..3 {
                sums[3 + c] += f[c];
            }
            sums[6] += Vector3::from(*f).norm();
        }
        sums[7] = f64::from(u8::from(least_stable.is_some_and(|(ratio, _)| ratio > 1.0)));
        comm.sum_many(&mut sums);
        if sums[7] > 0.0 {
            let held_over = held_over.expect("only a held drag is judged");
            return Err(unstable_drag(comm, held_over, at, p, least_stable));
        }
        let (integral, sum_forces, magnitude) = ([sums[0], sums[1], sums[2]], [sums[3], sums[4], sums[5]], sums[6]);
        let imbalance = (0..3).map(|c| (integral[c] + sum_forces[c]).abs()).fold(0.0, f64::max);
        if imbalance > 1e-10 * magnitude {
            return Err(BridgeError::Numerical(format!(
                "CFD step {}: the averaged reaction integrates to {integral:?} N but the particles' drag and \
                 lift sum to {sum_forces:?} N (imbalance {imbalance:e} N, more than 1e-10 of {magnitude:e} N)",
                at.step
            )));
        }
        clock.stop(&mut self.timers);
        for j in 0..n_cells {
            self.eps_s[j] = (1.0 - eps_f_cells[j]).max(0.0);
            self.k_d[j] = k_d[j] / fluid.rho;
            self.u_s[j] = if solid[j] > 0.0 { std::array::from_fn(|c| momentum[c][j] / solid[j]) } else { [0.0; 3] };
        }
        let eps_f = p.cell.iter().map(|&c| eps_f_cells[c as usize]).collect();
        Ok((forces, eps_f))
    }

    /// The grains' turbulent dispersion at this CFD step, with `turbulentDispersion` and LAMMPS's grains: the
    /// step counted from the run's first start, and its length, a whole number of DEM steps.
    fn eddies(&self) -> Result<Option<Eddies>> {
        let run = self.running()?;
        Ok(match (self.config.dispersion(), &run.lammps) {
            (Some(dispersion), Some(_)) => Some(Eddies {
                dispersion,
                step: self.resumed.cfd_steps + run.step,
                dt: run.substeps as f64 * run.dem_time_step,
            }),
            _ => None,
        })
    }

    /// How `fix fluid/drag` holds the drag, for [`least_stable_drag`]; none without LAMMPS (a prescribed bed).
    fn held_drag_step(&self) -> Result<Option<HeldDrag>> {
        let run = self.running()?;
        Ok(run.lammps.as_ref().map(|_| {
            let options = run.table().fix_options();
            HeldDrag {
                step: if options.holds_drag { run.substeps as f64 * run.dem_time_step } else { run.dem_time_step },
                options,
            }
        }))
    }
}

/// The step over which `fix fluid/drag` holds a grain's drag (s), with its options.
#[derive(Clone, Copy, Debug)]
struct HeldDrag {
    step: f64,
    options: FixOptions,
}

/// The explicit drag is stable for a grain only while the step over which it is held, dt, is below twice the
/// grain's drag relaxation time tau = m / K (m its mass, plus the added mass C_vm rho_f V_p when the fix has
/// `rhof`; K its drag coefficient): over a step its slip goes from s to (1 − dt / tau) s. dt is the CFD step when
/// `fix fluid/drag` holds the drag over the sub-steps (its default), the DEM step with `substep yes`. Returns, of
/// this rank's grains, dt / (2 tau) of the shortest tau (unstable above 1) and the grain's index.
fn least_stable_drag(held_drag: HeldDrag, p: &Particles, held: &[HeldForce], rho_f: f64) -> Option<(f64, usize)> {
    let HeldDrag { step: dt, options } = held_drag;
    let added_density = options.carrier_density.map_or(0.0, |_| options.added_mass_coefficient * rho_f);
    // dt / (2 tau) = dt K / (2 m), one pass
    (0..p.len())
        .map(|i| (dt * held[i].drag_coefficient / (2.0 * (p.rho[i] + added_density) * sphere_volume(p.d[i])), i))
        .max_by(|a, b| a.0.total_cmp(&b.0))
}

/// The error of an unstable held drag (see [`least_stable_drag`]), naming the grain of the shortest relaxation
/// time over all ranks. Collective: every rank returns it.
fn unstable_drag(
    comm: &dyn Comm,
    held_drag: HeldDrag,
    at: StepAt,
    p: &Particles,
    least_stable: Option<(f64, usize)>,
) -> BridgeError {
    let HeldDrag { step: dt, options } = held_drag;
    let mut ratio = [least_stable.map_or(0.0, |(r, _)| r)];
    comm.max_many(&mut ratio);
    let mut tag = [least_stable.filter(|(r, _)| *r == ratio[0]).map_or(-1.0, |(_, i)| f64::from(p.tag[i]))];
    comm.max_many(&mut tag);
    let tau_min = dt / (2.0 * ratio[0]);
    let remedy = if options.holds_drag {
        format!(
            "fix fluid/drag holds the drag over the CFD step of {dt:e} s: give the fix 'substep yes' (the drag \
             follows the grain at every DEM step), or a CFD step below {:.3e} s (system/controlDict deltaT)",
            2.0 * tau_min
        )
    } else {
        format!(
            "the fix updates the drag every DEM step of {dt:e} s: give LAMMPS a timestep below {:.3e} s",
            2.0 * tau_min
        )
    };
    BridgeError::Particle {
        tag: tag[0] as i64,
        message: format!(
            "at CFD step {} (t = {} s) its drag relaxation time m/K is {tau_min:.3e} s, below half the step over \
             which its drag is held: the explicit drag overshoots the fluid's velocity and grows (the slip times \
             {:.3} a step). {remedy}",
            at.step,
            at.time,
            1.0 - 2.0 * ratio[0]
        ),
    }
}
