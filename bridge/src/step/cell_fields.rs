//! The particle phase as the solver's cell fields: the averages of the last coupling step, or a prescribed bed.

use super::Bridge;
use crate::error::{BridgeError, Result};
use crate::geom::{sphere_volume, Vector3};

impl Bridge {
    /// The particle phase as cell fields, given the fluid velocity `u` of each cell (m/s): the solid fraction
    /// `eps_s`, the solid velocity `u_s` (m/s), and the drag's implicit part, a coefficient `k_d` (1/s) and the
    /// velocity `u_d` it pulls the fluid toward (m/s): the fluid gets −k_d (U − u_d).
    /// - LAMMPS's particles: the averages of the last `couple`, and u_d = u, the fluid velocity of the coupling:
    ///   the implicit part then only stabilises the explicit reaction of `couple`, and vanishes as U → u.
    /// - A prescribed bed of diameter d at solid fraction eps_s: u_s = u_d = 0 and
    ///   k_d = eps_s / V_p K(d, 1 − eps_s, |U|) / rho_f, K the drag law's coefficient of one particle, in every
    ///   cell or, with `prescribedBedHeight` h, in the cells whose centre x has −x·g/|g| < h (clear fluid above:
    ///   eps_s = k_d = 0).
    pub fn cell_fields(
        &self,
        u: &[[f64; 3]],
        eps_s: &mut [f64],
        u_s: &mut [[f64; 3]],
        k_d: &mut [f64],
        u_d: &mut [[f64; 3]],
    ) -> Result<()> {
        let n = self.mesh()?.n_cells();
        if u.len() != n || eps_s.len() != n || u_s.len() != n || k_d.len() != n || u_d.len() != n {
            return Err(BridgeError::usage(format!("cell_fields: {n} cells, but fields of other sizes given")));
        }
        self.running()?;
        if let Some(i) = u.iter().position(|v| v.iter().any(|c| !c.is_finite())) {
            return Err(BridgeError::usage(format!("cell_fields: cell {i} has fluid velocity {:?}", u[i])));
        }
        if !self.config.prescribed() {
            // Before the first coupling step the solver's eps_s and U_s stay: those of its start time's folder (a
            // restart continues with the particle phase it wrote), or zero at a fresh start.
            if self.has_coupled {
                eps_s.copy_from_slice(&self.eps_s);
                u_s.copy_from_slice(&self.u_s);
            }
            k_d.copy_from_slice(&self.k_d);
            u_d.copy_from_slice(u);
            return Ok(());
        }
        let fluid = self.fluid.expect("checked at start");
        let (alpha, d) = (self.config.prescribed_solid_fraction, self.config.prescribed_diameter);
        let per_volume = alpha / sphere_volume(d) / fluid.rho;
        u_s.iter_mut().for_each(|v| *v = [0.0; 3]);
        u_d.iter_mut().for_each(|v| *v = [0.0; 3]);
        let g = Vector3::from(self.config.g);
        let up = -g / g.norm();
        let centres = self.mesh()?.centres();
        for i in 0..n {
            let in_bed = self.config.prescribed_bed_height.is_none_or(|h| Vector3::from(centres[i]).dot(&up) < h);
            if in_bed {
                eps_s[i] = alpha;
                let speed = Vector3::from(u[i]).norm();
                k_d[i] = per_volume * self.config.drag_model.coefficient(&fluid, d, 1.0 - alpha, speed);
            } else {
                eps_s[i] = 0.0;
                k_d[i] = 0.0;
            }
        }
        Ok(())
    }
}
