//! Fluid–particle closures: the force of the fluid on one particle.
//!
//! Every drag law gives an implicit coefficient K (kg/s) with the drag force f = K (U_f − u_p), so that the solver
//! can treat drag semi-implicitly ([`drag`] holds the laws). The other forces are in [`forces`]. Inputs are SI:
//! diameters in m, velocities in m/s, densities in kg/m^3. The batch functions work on structure-of-arrays.

pub mod drag;
pub mod forces;

pub use forces::{added_mass, buoyancy, lift, pressure_gradient_force, sphere_volume};

use crate::config::FluidProperties;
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

    /// K for a batch: `k[i]` for diameter `d[i]`, fluid fraction `eps_f[i]` and slip velocity
    /// (`slip[0][i]`, `slip[1][i]`, `slip[2][i]`). Every eps_f must lie in (0, 1]; the error names the first that
    /// does not, by its index in the batch.
    pub fn coefficients(
        self,
        fluid: &FluidProperties,
        d: &[f64],
        eps_f: &[f64],
        slip: [&[f64]; 3],
        k: &mut [f64],
    ) -> Result<(), ClosureError> {
        let n = k.len();
        assert!(d.len() == n && eps_f.len() == n && slip.iter().all(|s| s.len() == n), "batch sizes differ");
        if let Some(i) = eps_f.iter().position(|e| !(*e > 0.0 && *e <= 1.0)) {
            return Err(ClosureError::FluidFraction { index: i, eps_f: eps_f[i] });
        }
        for i in 0..n {
            let s = crate::vector3::norm([slip[0][i], slip[1][i], slip[2][i]]);
            k[i] = self.coefficient(fluid, d[i], eps_f[i], s);
        }
        Ok(())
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
        DragModel::ALL.into_iter().find(|m| m.name() == s).ok_or_else(|| {
            let names: Vec<&str> = DragModel::ALL.iter().map(|m| m.name()).collect();
            format!("unknown drag model '{s}' (known: {})", names.join(", "))
        })
    }
}

/// The state of a batch of particles in the fluid, structure-of-arrays, one entry per particle.
pub struct ParticleFluidState<'a> {
    /// diameter (m)
    pub d: &'a [f64],
    /// fluid fraction at the particle, in (0, 1]
    pub eps_f: &'a [f64],
    /// slip velocity U_f − u_p (m/s), by component
    pub slip: [&'a [f64]; 3],
    /// fluid vorticity curl U_f at the particle (1/s), by component
    pub vorticity: [&'a [f64]; 3],
}

/// Drag and, if `lift_coefficient` is given (C_l), Saffman lift on a batch: `k[i]` the implicit drag coefficient
/// (kg/s) and `force[c][i]` the sum of both forces (N). The error names the first particle whose eps_f is outside
/// (0, 1].
pub fn drag_and_lift(
    model: DragModel,
    fluid: &FluidProperties,
    lift_coefficient: Option<f64>,
    s: &ParticleFluidState,
    k: &mut [f64],
    force: [&mut [f64]; 3],
) -> Result<(), ClosureError> {
    model.coefficients(fluid, s.d, s.eps_f, s.slip, k)?;
    let [fx, fy, fz] = force;
    for i in 0..k.len() {
        let slip = [s.slip[0][i], s.slip[1][i], s.slip[2][i]];
        let mut f = slip.map(|c| k[i] * c);
        if let Some(c_l) = lift_coefficient {
            let w = [s.vorticity[0][i], s.vorticity[1][i], s.vorticity[2][i]];
            let l = lift(fluid, c_l, s.d[i], slip, w);
            for c in 0..3 {
                f[c] += l[c];
            }
        }
        fx[i] = f[0];
        fy[i] = f[1];
        fz[i] = f[2];
    }
    Ok(())
}

/// A closure input outside its domain.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClosureError {
    #[error("fluid fraction {eps_f} of particle {index} in the batch is outside (0, 1]")]
    FluidFraction { index: usize, eps_f: f64 },
}

#[cfg(test)]
mod tests;
