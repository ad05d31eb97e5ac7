//! Fluid–particle closures: the force of the fluid on one particle.
//!
//! Every drag law gives an implicit coefficient K (kg/s) with the drag force f = K (U_f − u_p), so that the solver
//! can treat drag semi-implicitly ([`drag`] holds the laws). The other forces are in [`forces`], the eddies of
//! the grains' turbulent dispersion in [`dispersion`]; [`grain_forces`] is the per-grain loop of the coupled step,
//! which puts them together. Inputs are SI: diameters in m, velocities
//! in m/s, densities in kg/m^3. Added mass is applied by `fix fluid/drag` inside LAMMPS, implicitly at every DEM
//! sub-step, from the fluid acceleration that [`HeldForce`] carries.

pub mod dispersion;
pub mod drag;
pub mod forces;
mod grain_forces;

pub use forces::{buoyancy, lift, pressure_gradient_force};
pub use grain_forces::{
    grain_forces, vorticity, CellFlow, ClosureSettings, Eddies, FluidAtCells, GrainForces, Grains, HeldForce,
};

use crate::error::{BridgeError, Result as BridgeResult};
use crate::geom::sphere_volume;
use std::str::FromStr;

/// A drag law, selected by the `dragModel` keyword.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DragModel {
    /// [`drag::stokes`]: an isolated sphere at Re << 1.
    Stokes,
    /// [`drag::schiller_naumann`]: an isolated sphere.
    SchillerNaumann,
    /// [`drag::syamlal_obrien`]: the law of the paper's runs.
    SyamlalOBrien,
    /// [`drag::di_felice`].
    DiFelice,
    /// [`drag::gidaspow`]: Ergun below eps_f = 0.8, Wen–Yu above (discontinuous at the switch).
    Gidaspow,
    /// [`drag::beetstra`]: Beetstra, van der Hoef & Kuipers (2007).
    Beetstra,
}

impl DragModel {
    pub const ALL: [DragModel; 6] = [
        DragModel::Stokes,
        DragModel::SchillerNaumann,
        DragModel::SyamlalOBrien,
        DragModel::DiFelice,
        DragModel::Gidaspow,
        DragModel::Beetstra,
    ];

    /// The name used in `constant/cloudProperties`.
    pub fn name(self) -> &'static str {
        match self {
            DragModel::Stokes => "Stokes",
            DragModel::SchillerNaumann => "SchillerNaumann",
            DragModel::SyamlalOBrien => "SyamlalOBrien",
            DragModel::DiFelice => "DiFelice",
            DragModel::Gidaspow => "Gidaspow",
            DragModel::Beetstra => "Beetstra",
        }
    }

    /// Implicit drag coefficient K (kg/s) of one particle of diameter `d` (m) at fluid fraction `eps_f` and slip
    /// speed `slip` = |U_f − u_p| (m/s): f = K (U_f − u_p). `eps_f` must lie in (0, 1].
    #[inline]
    pub fn coefficient(self, fluid: &FluidProperties, d: f64, eps_f: f64, slip: f64) -> f64 {
        let (rho, mu) = (fluid.rho, fluid.mu());
        match self {
            DragModel::Stokes => drag::stokes(mu, d),
            DragModel::SchillerNaumann => drag::schiller_naumann(rho, mu, d, slip),
            DragModel::SyamlalOBrien => drag::syamlal_obrien(rho, mu, d, eps_f, slip),
            DragModel::DiFelice => drag::di_felice(rho, mu, d, eps_f, slip),
            DragModel::Gidaspow => drag::gidaspow(rho, mu, d, eps_f, slip),
            DragModel::Beetstra => drag::beetstra(rho, mu, d, eps_f, slip),
        }
    }

    /// Terminal settling speed (m/s) of a sphere of diameter `d` and density `rho_p` in a fluid at rest, at fluid
    /// fraction `eps_f`, under gravity `g` (m/s^2): the root of K(v) v = (rho_p − rho_f) V_p g, drag balancing
    /// the buoyant weight. Found by bracketing and bisection to round-off. Requires rho_p > rho_f.
    pub fn terminal_velocity(self, fluid: &FluidProperties, d: f64, rho_p: f64, eps_f: f64, g: f64) -> f64 {
        assert!(rho_p > fluid.rho && g > 0.0, "a sphere settles only if it is heavier than the fluid");
        let weight = (rho_p - fluid.rho) * sphere_volume(d) * g;
        let excess = |v: f64| self.coefficient(fluid, d, eps_f, v) * v - weight;
        let (mut lo, mut hi) = (0.0, 1e-6);
        while excess(hi) < 0.0 {
            lo = hi;
            hi *= 2.0;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if excess(mid) < 0.0 {
                lo = mid
            } else {
                hi = mid
            }
        }
        0.5 * (lo + hi)
    }
}

impl FromStr for DragModel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        crate::error::by_name(s, &DragModel::ALL, DragModel::name, "drag model")
    }
}

/// A grain whose forces cannot be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClosureError {
    /// The averaged fluid fraction at the grain is outside (0, 1]: the averaging went wrong.
    #[error("particle {tag}: fluid fraction {eps_f} at it is outside (0, 1]")]
    FluidFraction { tag: i32, eps_f: f64 },
    /// The force or the fluid velocity at the grain is not finite.
    #[error("particle {tag}: non-finite force or fluid velocity ({value})")]
    NonFinite { tag: i32, value: f64 },
}

impl From<ClosureError> for BridgeError {
    fn from(e: ClosureError) -> Self {
        match e {
            ClosureError::FluidFraction { .. } => BridgeError::Numerical(e.to_string()),
            ClosureError::NonFinite { tag, value } => BridgeError::Particle {
                tag: tag.into(),
                message: format!("non-finite force or fluid velocity ({value})"),
            },
        }
    }
}

/// Properties of the carrier fluid, from `constant/transportProperties`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FluidProperties {
    /// `rhob`: fluid density (kg/m^3).
    pub rho: f64,
    /// `nu`: kinematic viscosity (m^2/s).
    pub nu: f64,
}

impl FluidProperties {
    pub fn new(rho: f64, nu: f64) -> BridgeResult<Self> {
        for (name, v) in [("rhob", rho), ("nu", nu)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(BridgeError::Dictionary {
                    file: "constant/transportProperties".into(),
                    entry: name.into(),
                    message: format!("{v} is not a positive number"),
                });
            }
        }
        Ok(FluidProperties { rho, nu })
    }
    /// Dynamic viscosity mu = rho nu (Pa s).
    pub fn mu(&self) -> f64 {
        self.rho * self.nu
    }
}

#[cfg(test)]
mod tests;
