//! Forces other than drag, each switchable in `constant/cloudProperties`. SI units: N for forces.

use super::FluidProperties;
use crate::geom::{sphere_volume, Vector3};

/// Buoyancy f = −rho_f V_p g (N), for a fluid pressure that carries no hydrostatic part (sediFoamRs's p).
/// With a pressure that does carry it, the hydrostatic part is in [`pressure_gradient_force`] and this force must be
/// off, or buoyancy would be counted twice.
pub fn buoyancy(fluid: &FluidProperties, d: f64, g: Vector3<f64>) -> Vector3<f64> {
    -fluid.rho * sphere_volume(d) * g
}

/// Pressure-gradient force f = −V_p grad(p) (N), with grad(p) in Pa/m of the pressure the fluid is solved for
/// (sediFoamRs: without its hydrostatic part, plus the pressure of a driving gradient; buoyancy then comes from
/// [`buoyancy`]). For a driving gradient grad(p_drive) = −rho_f du/dt this gives +V_p rho_f du/dt.
pub fn pressure_gradient_force(d: f64, grad_p: Vector3<f64>) -> Vector3<f64> {
    -sphere_volume(d) * grad_p
}

/// Saffman lift in the form of van Rijn and SediFoam: f = C_l rho_f nu^0.5 d^2 (U_r × w) / sqrt(|w|) (N), with
/// U_r = U_f − u_p (m/s) and w = curl U_f (1/s) at the particle; C_l = 1.6 in Saffman's analysis. Zero where w = 0.
#[inline]
pub fn lift(fluid: &FluidProperties, c_l: f64, d: f64, slip: Vector3<f64>, vorticity: Vector3<f64>) -> Vector3<f64> {
    let w = vorticity.norm();
    if w == 0.0 {
        return Vector3::zeros();
    }
    c_l * fluid.rho * fluid.nu.sqrt() * d * d / w.sqrt() * slip.cross(&vorticity)
}
