//! The coupling dictionary, `constant/cloudProperties`.
//!
//! The solver reads the dictionary with OpenFOAM's own parser and hands every entry to the bridge as text (the
//! entry's tokens); the bridge knows the schema: which keywords exist, their types, units and defaults. An unknown
//! keyword is an error that suggests the nearest known one, so a misspelling never silently falls back to a default.
//! Where a keyword means the same as in SediFoam's `cloudProperties`, it has SediFoam's name.

use crate::averaging::Smoothing;
use crate::closures::{ClosureSettings, DragModel};
pub use crate::error::CLOUD_PROPERTIES;
use crate::error::{BridgeError, Result};
use crate::mesh::Interpolation;
use std::path::PathBuf;

/// Settings of the coupling, all in SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct CouplingConfig {
    /// `lammpsInput`: the LAMMPS input script, relative to the case folder. Default `in.lammps`.
    pub lammps_input: PathBuf,
    /// `dragModel`: the drag law. Default `Stokes`.
    pub drag_model: DragModel,
    /// `particleDrag`: apply the drag force to the particles (and its reaction to the fluid). Default `on`.
    pub particle_drag: bool,
    /// `particleBuoyancy`: apply the buoyancy −rho_f V_p g to the particles. Default `on`.
    /// The fluid's pressure carries no hydrostatic part in this solver, so buoyancy must be added here.
    pub particle_buoyancy: bool,
    /// `particlePressureGrad`: the pressure-gradient force −V_p grad(p_total) on the particles, p_total being the
    /// solved pressure (its gradient at the particle's cell) plus the drive's, grad(p_drive) = −rho_f a_drive
    /// (constant/driveProperties). Default `on`: the drag laws are written for this form.
    pub particle_pressure_grad: bool,
    /// `particleLift`: Saffman lift on the particles (van Rijn's form, as SediFoam). Default `off`; the paper's
    /// sheet-flow runs have it on with C_l = 1.6 (its Eq. for f^lift), and so do the sheet-flow cases.
    pub particle_lift: bool,
    /// `Cl`: the lift coefficient C_l. Default 1.6 (Saffman).
    pub lift_coefficient: f64,
    /// `interpolation`: how the fluid velocity reaches the particles: `cell` (default; the value of the particle's
    /// cell, what SediFoam does and what PCM deposition mirrors) or `cellLinear` (the cell value corrected by the
    /// cell's gradient to the particle's position: second order).
    pub interpolation: Interpolation,
    /// `g`: gravitational acceleration (m/s^2) used for buoyancy; it must match the LAMMPS script's gravity.
    /// Default `(0 -9.81 0)` (y vertical, as in the paper's cases).
    pub g: [f64; 3],
    /// `trajectoryWriteInterval`: write the particle table every this many CFD steps (0: never). Default 1.
    pub trajectory_write_interval: u64,
    /// `snapshots`: write the HDF5 snapshot file (`postProcessing/snapshots/<startTime>/snapshots.h5`) at the
    /// solver's write times. Default on.
    pub snapshots: bool,
    /// `contactWriteInterval`: put the contacts into every this many snapshots (0: never). Default 1.
    pub contact_write_interval: u64,
    /// `lammpsRestart`: write LAMMPS's state (`write_restart`, contact history included) to
    /// `lammpsRestart/<time>` at the solver's write times, so that a run can continue from any of them. Default on.
    pub lammps_restart: bool,
    /// `diffusionBandWidth`: bandwidth b (m) of the diffusion-based averaging of the particle fields; 0 gives
    /// PCM. Default (None): 4 times the largest particle diameter (the paper's bandwidth for its post-processing
    /// kernel; it does not give the coupling's).
    pub diffusion_bandwidth: Option<f64>,
    /// `diffusionSteps`: backward-Euler steps of the averaging. Default 6, as SediFoam's example cases.
    pub diffusion_steps: u32,
    /// `diffusionTolerance`: convergence of each implicit step of the averaging, OpenFOAM's normalised residual
    /// (as `tolerance` in fvSolution). Default 1e-4. The averaging conserves each field to round-off whatever
    /// the tolerance (its update is in flux form); the tolerance sets how closely the kernel is the exact
    /// backward-Euler one, which itself departs from a Gaussian by 18% (L2, 6 steps): 1e-4 is far below that,
    /// and costs a third less than 1e-6 on Case 1's mesh.
    pub diffusion_tolerance: f64,
    /// `smoothDirection`: the averaging's diffusion tensor, row-major. Default the unit tensor (isotropic).
    pub smooth_direction: [[f64; 3]; 3],
    /// `maxPossibleAlpha`: cap of the solid fraction, so that eps_f >= 1 − maxPossibleAlpha. Default 0.64, the
    /// random close packing of spheres.
    pub max_possible_alpha: f64,
    /// `prescribedSolidFraction`: a fixed, uniform bed of particles at this solid fraction, without LAMMPS
    /// (fixed porous beds, and verification of the fluid solver). Default 0: off, LAMMPS moves the particles.
    pub prescribed_solid_fraction: f64,
    /// `prescribedDiameter`: the diameter (m) of the prescribed bed's particles. Needed when
    /// `prescribedSolidFraction` is set.
    pub prescribed_diameter: f64,
    /// `prescribedBedHeight`: the prescribed bed fills only the cells whose centre lies below this height (m),
    /// measured against gravity (along −`g`) from the origin: a bed with clear fluid above it, as under a wave.
    /// Default: none, the bed fills every cell.
    pub prescribed_bed_height: Option<f64>,
}

impl Default for CouplingConfig {
    fn default() -> Self {
        CouplingConfig {
            lammps_input: PathBuf::from("in.lammps"),
            drag_model: DragModel::Stokes,
            particle_drag: true,
            particle_buoyancy: true,
            particle_pressure_grad: true,
            particle_lift: false,
            lift_coefficient: 1.6,
            interpolation: Interpolation::Cell,
            g: [0.0, -9.81, 0.0],
            trajectory_write_interval: 1,
            snapshots: true,
            contact_write_interval: 1,
            lammps_restart: true,
            diffusion_bandwidth: None,
            diffusion_steps: 6,
            diffusion_tolerance: 1e-4,
            smooth_direction: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            max_possible_alpha: 0.64,
            prescribed_solid_fraction: 0.0,
            prescribed_diameter: 0.0,
            prescribed_bed_height: None,
        }
    }
}

type Setter = fn(&mut CouplingConfig, &str) -> std::result::Result<(), String>;

/// One keyword of the dictionary: its name, what it means (with its default), and how it is read.
pub struct Keyword {
    pub name: &'static str,
    pub doc: &'static str,
    set: Setter,
}

/// The schema of `constant/cloudProperties`.
pub const KEYWORDS: &[Keyword] = &[
    Keyword {
        name: "lammpsInput",
        doc: "LAMMPS input script, relative to the case folder (default \"in.lammps\")",
        set: |c, v| {
            c.lammps_input = PathBuf::from(parse_word(v)?);
            Ok(())
        },
    },
    Keyword {
        name: "dragModel",
        doc: "drag law, one of: Stokes (default), SchillerNaumann, SyamlalOBrien, DiFelice, Gidaspow, Beetstra",
        set: |c, v| {
            c.drag_model = parse_word(v)?.parse()?;
            Ok(())
        },
    },
    Keyword {
        name: "particleDrag",
        doc: "switch: drag on the particles and its reaction on the fluid (default on)",
        set: |c, v| {
            c.particle_drag = parse_switch(v)?;
            Ok(())
        },
    },
    Keyword {
        name: "particleBuoyancy",
        doc: "switch: buoyancy -rho_f V_p g on the particles (default on)",
        set: |c, v| {
            c.particle_buoyancy = parse_switch(v)?;
            Ok(())
        },
    },
    Keyword {
        name: "particlePressureGrad",
        doc: "switch: the pressure-gradient force -V_p grad(p + p_drive) on the particles (default on)",
        set: |c, v| {
            c.particle_pressure_grad = parse_switch(v)?;
            Ok(())
        },
    },
    Keyword {
        name: "particleLift",
        doc: "switch: Saffman lift C_l rho_f nu^0.5 d^2 (U_r x w)/sqrt|w| on the particles (default off)",
        set: |c, v| {
            c.particle_lift = parse_switch(v)?;
            Ok(())
        },
    },
    Keyword {
        name: "Cl",
        doc: "lift coefficient C_l, non-negative (default 1.6)",
        set: |c, v| {
            let x = parse_scalar(v)?;
            if x < 0.0 {
                return Err(format!("{x} is negative"));
            }
            c.lift_coefficient = x;
            Ok(())
        },
    },
    Keyword {
        name: "interpolation",
        doc: "fluid velocity at the particles: cell (default, the cell's value) or cellLinear (with the cell gradient)",
        set: |c, v| {
            c.interpolation = match parse_word(v)?.as_str() {
                "cell" => Interpolation::Cell,
                "cellLinear" => Interpolation::CellLinear,
                other => return Err(format!("unknown interpolation '{other}' (known: cell, cellLinear)")),
            };
            Ok(())
        },
    },
    Keyword {
        name: "g",
        doc: "gravitational acceleration in m/s^2, a vector (default (0 -9.81 0))",
        set: |c, v| {
            c.g = parse_vector(v)?;
            Ok(())
        },
    },
    Keyword {
        name: "trajectoryWriteInterval",
        doc: "write postProcessing/particles every this many CFD steps, 0 for never (default 1)",
        set: |c, v| {
            c.trajectory_write_interval = parse_count(v)?;
            Ok(())
        },
    },
    Keyword {
        name: "snapshots",
        doc: "on/off: write postProcessing/snapshots/<startTime>/snapshots.h5 (particles, fluid fields, contacts) at the write times (default on)",
        set: |c, v| {
            c.snapshots = parse_switch(v)?;
            Ok(())
        },
    },
    Keyword {
        name: "contactWriteInterval",
        doc: "put the grain contacts into every this many snapshots, 0 for never (default 1)",
        set: |c, v| {
            c.contact_write_interval = parse_count(v)?;
            Ok(())
        },
    },
    Keyword {
        name: "lammpsRestart",
        doc: "on/off: write LAMMPS's state to lammpsRestart/<time> at the write times, for restarts (default on)",
        set: |c, v| {
            c.lammps_restart = parse_switch(v)?;
            Ok(())
        },
    },
    Keyword {
        name: "diffusionBandWidth",
        doc: "bandwidth in m of the averaging, 0 for PCM (default 4 times the largest particle diameter)",
        set: |c, v| {
            let x = parse_scalar(v)?;
            if x < 0.0 {
                return Err(format!("{x} is negative"));
            }
            c.diffusion_bandwidth = Some(x);
            Ok(())
        },
    },
    Keyword {
        name: "diffusionSteps",
        doc: "backward-Euler steps of the averaging, at least 1 (default 6)",
        set: |c, v| {
            let n = parse_count(v)?;
            if n == 0 || n > 10_000 {
                return Err(format!("{n} is not between 1 and 10000"));
            }
            c.diffusion_steps = n as u32;
            Ok(())
        },
    },
    Keyword {
        name: "diffusionTolerance",
        doc: "normalised residual of each implicit step of the averaging, in (0, 0.1] (default 1e-4)",
        set: |c, v| {
            let x = parse_scalar(v)?;
            if !(x > 0.0 && x <= 0.1) {
                return Err(format!("{x} is not in (0, 0.1]"));
            }
            c.diffusion_tolerance = x;
            Ok(())
        },
    },
    Keyword {
        name: "smoothDirection",
        doc: "the averaging's diffusion tensor (xx xy xz yx yy yz zx zy zz) (default the unit tensor)",
        set: |c, v| {
            let t = parse_tensor(v)?;
            c.smooth_direction = t;
            Ok(())
        },
    },
    Keyword {
        name: "maxPossibleAlpha",
        doc: "cap of the solid fraction, in (0, 1) (default 0.64)",
        set: |c, v| {
            let x = parse_scalar(v)?;
            if !(x > 0.0 && x < 1.0) {
                return Err(format!("{x} is not in (0, 1)"));
            }
            c.max_possible_alpha = x;
            Ok(())
        },
    },
    Keyword {
        name: "prescribedSolidFraction",
        doc: "solid fraction in [0, 1) of a fixed uniform bed without LAMMPS (default 0: off)",
        set: |c, v| {
            let x = parse_scalar(v)?;
            if !(0.0..1.0).contains(&x) {
                return Err(format!("{x} is not in [0, 1)"));
            }
            c.prescribed_solid_fraction = x;
            Ok(())
        },
    },
    Keyword {
        name: "prescribedDiameter",
        doc: "particle diameter in m of the prescribed bed (no default)",
        set: |c, v| {
            let x = parse_scalar(v)?;
            if x <= 0.0 {
                return Err(format!("{x} is not a positive length"));
            }
            c.prescribed_diameter = x;
            Ok(())
        },
    },
    Keyword {
        name: "prescribedBedHeight",
        doc: "height in m (along -g) below which the prescribed bed fills the cells (default: every cell)",
        set: |c, v| {
            c.prescribed_bed_height = Some(parse_scalar(v)?);
            Ok(())
        },
    },
];

impl CouplingConfig {
    /// The averaging's settings, for bandwidth `bandwidth` (m).
    pub fn smoothing(&self, bandwidth: f64) -> Smoothing {
        Smoothing {
            tensor: self.smooth_direction,
            ..Smoothing::isotropic(bandwidth, self.diffusion_steps, self.diffusion_tolerance)
        }
    }

    /// The closures' settings.
    pub fn closures(&self) -> ClosureSettings {
        ClosureSettings {
            drag_model: self.drag_model,
            drag: self.particle_drag,
            lift: self.particle_lift,
            lift_coefficient: self.lift_coefficient,
            buoyancy: self.particle_buoyancy,
            pressure_gradient: self.particle_pressure_grad,
            interpolation: self.interpolation,
            g: self.g,
        }
    }

    /// Whether the particles are a prescribed fixed bed rather than LAMMPS's.
    pub fn prescribed(&self) -> bool {
        self.prescribed_solid_fraction > 0.0
    }

    /// Set one entry from its text form (the tokens of the OpenFOAM entry, separated by blanks).
    pub fn set(&mut self, keyword: &str, value: &str) -> Result<()> {
        let err =
            |message: String| BridgeError::Dictionary { file: CLOUD_PROPERTIES.into(), entry: keyword.into(), message };
        let spec = KEYWORDS.iter().find(|k| k.name == keyword).ok_or_else(|| {
            let known: Vec<&str> = KEYWORDS.iter().map(|k| k.name).collect();
            let hint = nearest(keyword, &known).map(|n| format!("did you mean '{n}'? ")).unwrap_or_default();
            err(format!("unknown keyword; {hint}known keywords: {}", known.join(", ")))
        })?;
        (spec.set)(self, value).map_err(|m| err(format!("{m} (expected {})", spec.doc)))
    }
}

/// A word or a quoted string.
fn parse_word(v: &str) -> std::result::Result<String, String> {
    let t = v.trim();
    let t = t.strip_prefix('"').and_then(|s| s.strip_suffix('"')).unwrap_or(t);
    if t.is_empty() || t.contains(char::is_whitespace) {
        return Err(format!("'{v}' is not a single word"));
    }
    Ok(t.to_string())
}

/// OpenFOAM's Switch words.
fn parse_switch(v: &str) -> std::result::Result<bool, String> {
    match v.trim() {
        "on" | "true" | "yes" | "y" | "t" => Ok(true),
        "off" | "false" | "no" | "n" | "f" | "none" => Ok(false),
        other => Err(format!("'{other}' is not a switch (on/off, true/false, yes/no)")),
    }
}

fn parse_scalar(v: &str) -> std::result::Result<f64, String> {
    let x: f64 = v.trim().parse().map_err(|_| format!("'{v}' is not a number"))?;
    if x.is_finite() {
        Ok(x)
    } else {
        Err(format!("'{v}' is not finite"))
    }
}

/// A non-negative integer count.
fn parse_count(v: &str) -> std::result::Result<u64, String> {
    v.trim().parse().map_err(|_| format!("'{v}' is not a non-negative integer"))
}

/// A vector in OpenFOAM's form `(x y z)`.
fn parse_vector(v: &str) -> std::result::Result<[f64; 3], String> {
    let inner = v
        .trim()
        .strip_prefix('(')
        .and_then(|s| s.strip_suffix(')'))
        .ok_or_else(|| format!("'{v}' is not a vector (x y z)"))?;
    let parts: Vec<&str> = inner.split_whitespace().collect();
    if parts.len() != 3 {
        return Err(format!("'{v}' has {} components, not 3", parts.len()));
    }
    let mut out = [0.0; 3];
    for (o, p) in out.iter_mut().zip(parts) {
        *o = parse_scalar(p)?;
    }
    Ok(out)
}

/// A tensor in OpenFOAM's form `(xx xy xz yx yy yz zx zy zz)`.
fn parse_tensor(v: &str) -> std::result::Result<[[f64; 3]; 3], String> {
    let inner = v
        .trim()
        .strip_prefix('(')
        .and_then(|s| s.strip_suffix(')'))
        .ok_or_else(|| format!("'{v}' is not a tensor (xx xy xz yx yy yz zx zy zz)"))?;
    let parts: Vec<&str> = inner.split_whitespace().collect();
    if parts.len() != 9 {
        return Err(format!("'{v}' has {} components, not 9", parts.len()));
    }
    let mut t = [[0.0; 3]; 3];
    for (k, p) in parts.into_iter().enumerate() {
        t[k / 3][k % 3] = parse_scalar(p)?;
    }
    Ok(t)
}

/// The known name nearest to `word` by edit distance, if it is plausibly a misspelling of it.
fn nearest<'a>(word: &str, known: &[&'a str]) -> Option<&'a str> {
    let lower = word.to_lowercase();
    known
        .iter()
        .map(|k| (edit_distance(&lower, &k.to_lowercase()), *k))
        .min()
        .filter(|(d, k)| *d <= (k.len() / 3).max(2))
        .map(|(_, k)| k)
}

/// Levenshtein distance between two strings.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let cur = row[j + 1];
            row[j + 1] = (prev + usize::from(ca != *cb)).min(row[j] + 1).min(cur + 1);
            prev = cur;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_openfoam_token_text() {
        let mut c = CouplingConfig::default();
        c.set("g", "( 0 0 -9.8 )").unwrap();
        c.set("particleBuoyancy", "off").unwrap();
        c.set("lammpsInput", "\"bed.in\"").unwrap();
        c.set("trajectoryWriteInterval", "10").unwrap();
        assert_eq!(c.g, [0.0, 0.0, -9.8]);
        assert!(!c.particle_buoyancy);
        assert_eq!(c.lammps_input, PathBuf::from("bed.in"));
        assert_eq!(c.trajectory_write_interval, 10);
    }

    #[test]
    fn misspelled_keyword_names_the_file_the_entry_and_the_fix() {
        let mut c = CouplingConfig::default();
        let msg = c.set("dragModle", "Stokes").unwrap_err().to_string();
        assert!(msg.starts_with("constant/cloudProperties: entry 'dragModle'"), "{msg}");
        assert!(msg.contains("did you mean 'dragModel'"), "{msg}");
    }

    #[test]
    fn malformed_values_say_what_was_expected() {
        let mut c = CouplingConfig::default();
        let msg = c.set("g", "(0 -9.81)").unwrap_err().to_string();
        assert!(msg.contains("2 components, not 3") && msg.contains("a vector"), "{msg}");
        let msg = c.set("particleDrag", "maybe").unwrap_err().to_string();
        assert!(msg.contains("'maybe' is not a switch"), "{msg}");
        let msg = c.set("dragModel", "Stoke").unwrap_err().to_string();
        assert!(msg.contains("unknown drag model 'Stoke'"), "{msg}");
    }
}
