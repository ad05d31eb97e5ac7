//! Fluid–particle closures: the force of the fluid on one particle.
//!
//! Every drag law gives an implicit coefficient K (kg/s) with the drag force f = K (U_f − u_p), so that the solver
//! can treat drag semi-implicitly. Inputs are SI: diameters in m, velocities in m/s, densities in kg/m^3.

use crate::config::FluidProperties;
use std::f64::consts::PI;
use std::str::FromStr;

/// A drag law, selected by the `dragModel` keyword.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DragModel {
    /// Stokes drag on an isolated sphere, f = 3 pi mu d (U_f − u_p); valid for particle Reynolds numbers below ~1.
    Stokes,
}

impl DragModel {
    pub const NAMES: &'static [&'static str] = &["Stokes"];

    /// Implicit drag coefficient K (kg/s) of one particle of diameter `d` (m) at slip velocity `slip` (m/s).
    pub fn coefficient(self, fluid: &FluidProperties, d: f64, _slip: [f64; 3]) -> f64 {
        match self {
            DragModel::Stokes => 3.0 * PI * fluid.mu() * d,
        }
    }
}

impl FromStr for DragModel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "Stokes" => Ok(DragModel::Stokes),
            other => Err(format!("unknown drag model '{other}' (known: {})", DragModel::NAMES.join(", "))),
        }
    }
}

/// Volume of a sphere of diameter d, V_p = pi d^3 / 6 (m^3).
pub fn sphere_volume(d: f64) -> f64 {
    PI * d * d * d / 6.0
}

/// Buoyancy on a particle of diameter d in a fluid whose pressure has no hydrostatic part:
/// f = −rho_f V_p g (N).
pub fn buoyancy(fluid: &FluidProperties, d: f64, g: [f64; 3]) -> [f64; 3] {
    let m_f = fluid.rho * sphere_volume(d);
    [-m_f * g[0], -m_f * g[1], -m_f * g[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At the terminal velocity of Stokes' law, drag balances the buoyant weight:
    /// 3 pi mu d v_t = (rho_p − rho_f) V_p g, i.e. v_t = (rho_p − rho_f) g d^2 / (18 mu).
    #[test]
    fn stokes_drag_balances_buoyant_weight_at_terminal_velocity() {
        let fluid = FluidProperties::new(1000.0, 1e-6).unwrap();
        let (d, rho_p, g) = (80e-6, 2650.0, 9.81);
        let v_t = (rho_p - fluid.rho) * g * d * d / (18.0 * fluid.mu());
        let k = DragModel::Stokes.coefficient(&fluid, d, [0.0, v_t, 0.0]);
        let weight = rho_p * sphere_volume(d) * g;
        let lift = buoyancy(&fluid, d, [0.0, -g, 0.0])[1];
        assert!(((k * v_t + lift - weight) / weight).abs() < 1e-14);
    }
}
