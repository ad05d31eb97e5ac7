//! The per-grain loop of the coupled step: the fluid at each grain, and the forces on it.
//!
//! For each grain in cell c, with U_f the fluid velocity at the grain (the cell's, or corrected by its gradient,
//! plus with `turbulentDispersion` the velocity u' of the unresolved eddy it is in, [`super::dispersion`]),
//! U_r = U_f − u_p the slip and eps_f the cell's fluid fraction:
//!   f = K U_r + f_lift + f_buoyancy + f_pressure,
//! with K the drag law's coefficient K(d, eps_f, |U_r|), f_lift Saffman's lift, f_buoyancy = −rho_f V_p g and
//! f_pressure = −V_p (grad p + grad p_drive), each switchable. The fluid gets the reaction of drag and lift only
//! (the `exchanged` part): buoyancy and the pressure force are already in its momentum equation.

use super::dispersion::Dispersion;
use super::{buoyancy, lift, pressure_gradient_force, ClosureError, DragModel, FluidProperties};
use crate::geom::Vector3;
use crate::mesh::{vector_at, Interpolation};

/// Which forces act, and how: the closure entries of `constant/cloudProperties`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosureSettings {
    pub drag_model: DragModel,
    pub drag: bool,
    pub lift: bool,
    pub lift_coefficient: f64,
    pub buoyancy: bool,
    pub pressure_gradient: bool,
    pub interpolation: Interpolation,
    /// gravitational acceleration (m/s^2)
    pub g: [f64; 3],
}

/// This rank's cell fields, as the solver hands them over at each coupling step.
pub struct CellFlow<'a> {
    /// fluid velocity U_f (m/s)
    pub u: &'a [[f64; 3]],
    /// its gradient, grad[i][j] = dU_j/dx_i (1/s)
    pub grad_u: &'a [[[f64; 3]; 3]],
    /// gradient of the solved pressure (Pa/m): without its hydrostatic part and without the drive's
    pub grad_p: &'a [[f64; 3]],
    /// the fluid's material acceleration DU_f/Dt (m/s^2)
    pub ddt_u: &'a [[f64; 3]],
    /// the turbulence model's kinetic energy k (m^2/s^2) and its dissipation rate epsilon (m^2/s^3), zero for a
    /// laminar fluid: the unresolved eddies of the grains' dispersion
    pub k: &'a [f64],
    pub epsilon: &'a [f64],
}

/// The grains whose forces are computed, each with the local cell that holds it.
pub struct Grains<'a> {
    pub tag: &'a [i32],
    /// position (m) and velocity (m/s)
    pub x: &'a [[f64; 3]],
    pub v: &'a [[f64; 3]],
    /// diameter (m)
    pub d: &'a [f64],
    pub cell: &'a [u32],
}

/// What `fix fluid/drag` holds for one atom over the sub-steps of a CFD step (the C ABI's `SediHeldForce`). With
/// the fix's default, it applies `force` at every sub-step. With `substep yes` it updates the drag with the atom's
/// sub-step position x and velocity v:
///   f = force + K ((x − x_n)·grad U_f − (v − v_n)),
/// that is the drag K (U_f(x) − v) with U_f carried linearly from the coupling position x_n. With `rhof` the fix
/// adds the added mass C_vm rho_f V_p (DU_f/Dt − dv/dt), implicitly, from `fluid_acceleration`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct HeldForce {
    /// the fluid force on the atom at the coupling step (N)
    pub force: [f64; 3],
    /// the drag's coefficient K (kg/s), drag = K (U_f − v)
    pub drag_coefficient: f64,
    /// the atom's position x_n (m) and velocity v_n (m/s) at the coupling step
    pub position: [f64; 3],
    pub velocity: [f64; 3],
    /// grad U_f at the atom (1/s), row-major, grad[i][j] = dU_j/dx_i
    pub velocity_gradient: [f64; 9],
    /// the fluid's material acceleration DU_f/Dt at the atom (m/s^2)
    pub fluid_acceleration: [f64; 3],
}

/// The forces of a set of grains, in their order.
#[derive(Debug, Default)]
pub struct GrainForces {
    /// the records `fix fluid/drag` holds
    pub held: Vec<HeldForce>,
    /// the part of the force whose reaction the fluid gets, drag and lift (N)
    pub exchanged: Vec<[f64; 3]>,
    /// the fluid velocity at the grain (m/s), with the eddy's under `turbulentDispersion`
    pub fluid_velocity: Vec<[f64; 3]>,
}

/// The vorticity curl U (1/s) of a velocity gradient grad[i][j] = dU_j/dx_i: w_i = e_ijk dU_k/dx_j, written by
/// component (nalgebra has `cross_matrix`, w -> [w]x, but not its inverse: w is the axial vector of grad^T − grad).
pub fn vorticity(g: &[[f64; 3]; 3]) -> Vector3<f64> {
    Vector3::new(g[1][2] - g[2][1], g[2][0] - g[0][2], g[0][1] - g[1][0])
}

/// What the grains of each cell see of the fluid.
pub struct FluidAtCells<'a> {
    /// the solver's cell fields
    pub flow: &'a CellFlow<'a>,
    /// the cell centres (m)
    pub centres: &'a [[f64; 3]],
    /// the fluid fraction of each cell
    pub eps_f: &'a [f64],
    /// the pressure gradient each cell's grains feel (Pa/m): the solved pressure's, smoothed as the grains'
    /// volume is; read with the pressure force on
    pub grad_p_seen: &'a [[f64; 3]],
    /// the drive's pressure gradient (Pa/m)
    pub drive_grad_p: [f64; 3],
    /// the unresolved eddies the grains see, with `turbulentDispersion`
    pub eddies: Option<Eddies>,
}

/// The grains' turbulent dispersion at one CFD step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Eddies {
    pub dispersion: Dispersion,
    /// the CFD step, counted from the run's first start (on across restarts), and its length (s)
    pub step: u64,
    pub dt: f64,
}

/// The forces on `grains` (see the module's equation), given the fluid at their cells.
pub fn grain_forces(
    s: &ClosureSettings,
    fluid: &FluidProperties,
    grains: &Grains,
    at: &FluidAtCells,
) -> Result<GrainForces, ClosureError> {
    let FluidAtCells { flow, centres, eps_f, grad_p_seen, drive_grad_p, eddies } = *at;
    let n = grains.tag.len();
    let mut out = GrainForces {
        held: Vec::with_capacity(n),
        exchanged: Vec::with_capacity(n),
        fluid_velocity: Vec::with_capacity(n),
    };
    for i in 0..n {
        let c = grains.cell[i] as usize;
        let (x, v, d) = (grains.x[i], grains.v[i], grains.d[i]);
        let g = &flow.grad_u[c];
        let mut u_f = vector_at(s.interpolation, flow.u[c], g, centres[c], x);
        if let Some(Eddies { dispersion, step, dt }) = eddies {
            u_f += dispersion.velocity(grains.tag[i], step, dt, flow.k[c], flow.epsilon[c], u_f - Vector3::from(v));
        }
        let slip = u_f - Vector3::from(v);
        let mut f = Vector3::zeros();
        let mut k = 0.0;
        if s.drag {
            if !(eps_f[c] > 0.0 && eps_f[c] <= 1.0) {
                return Err(ClosureError::FluidFraction { tag: grains.tag[i], eps_f: eps_f[c] });
            }
            k = s.drag_model.coefficient(fluid, d, eps_f[c], slip.norm());
            f = k * slip;
        }
        if s.lift {
            f += lift(fluid, s.lift_coefficient, d, slip, vorticity(g));
        }
        let exchanged = f;
        if s.buoyancy {
            f += buoyancy(fluid, d, s.g.into());
        }
        if s.pressure_gradient {
            f += pressure_gradient_force(d, Vector3::from(grad_p_seen[c]) + Vector3::from(drive_grad_p));
        }
        if let Some(&value) = f.as_slice().iter().chain(u_f.as_slice()).find(|x| !x.is_finite()) {
            return Err(ClosureError::NonFinite { tag: grains.tag[i], value });
        }
        out.held.push(HeldForce {
            force: f.into(),
            drag_coefficient: k,
            position: x,
            velocity: v,
            velocity_gradient: bytemuck::cast(*g),
            fluid_acceleration: flow.ddt_u[c],
        });
        out.exchanged.push(exchanged.into());
        out.fluid_velocity.push(u_f.into());
    }
    Ok(out)
}
