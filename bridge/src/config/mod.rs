//! The coupling dictionary, `constant/cloudProperties`.
//!
//! The solver reads the dictionary with OpenFOAM's own parser and hands every entry to the bridge as text (the
//! entry's tokens); the bridge knows the schema: which keywords exist, their types, units and defaults. An unknown
//! keyword is an error that suggests the nearest known one, so a misspelling never silently falls back to a default.
//! Where a keyword means the same as in SediFoam's `cloudProperties`, it has SediFoam's name.
//!
//! The schema is written once, in the `schema!` invocation below: one entry per keyword, from which the struct
//! [`CouplingConfig`] (with its field docs), its `Default`, the keyword table [`KEYWORDS`] (name, doc, default text)
//! and each keyword's setter are generated. README.md's keyword table is checked against it by a unit test.

use crate::averaging::{DiffusionScheme, Smoothing};
use crate::closures::dispersion::Dispersion;
use crate::closures::{ClosureSettings, DragModel};
pub use crate::error::CLOUD_PROPERTIES;
use crate::error::{BridgeError, Result};
use crate::mesh::Interpolation;
use std::path::PathBuf;

/// A keyword's default, as the keyword table, its doc and README.md show it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DefaultText {
    /// A value in the dictionary's own syntax, what one would write after the keyword; the default value is this
    /// text read by the keyword's own parser (range check included), so value and text cannot disagree.
    Entry(&'static str),
    /// Words, for a default that is not a value one could write (computed from the grains, or none); the value
    /// is given as a Rust expression beside them.
    Prose(&'static str),
}

type Setter = fn(&mut CouplingConfig, &str) -> std::result::Result<(), String>;

/// One keyword of the dictionary: its name, what it means (with its default), its default, and how it is read.
pub struct Keyword {
    pub name: &'static str,
    /// What the keyword means, ending with its default: "(default ...)". Error messages quote it.
    pub doc: &'static str,
    pub default: DefaultText,
    set: Setter,
}

/// Generates the struct, its `Default`, `KEYWORDS` and the setters from one list of entries:
///
/// ```text
/// /// field doc (units, what it does, SediFoam's meaning)
/// field: Type = "keyword", parser, default "text", "meaning, for the error messages";
/// field: Type = "keyword", parser(|x| check, "message"), default (value, "prose"), "meaning";
/// ```
///
/// `parser` is a function of `mod parse` (`&str` to its value, then converted into `Type` by `TryFrom`); the
/// optional check is a condition on the parsed value `x`, and its message follows the value, as in "-1 is
/// negative". `default "text"` is an entry in the dictionary's syntax, read by the parser; `default (value,
/// "prose")` a Rust value and the words that describe it.
macro_rules! schema {
    ($(
        $(#[doc = $field_doc:literal])*
        $field:ident: $ty:ty = $name:literal, $parser:ident $((|$x:ident| $check:expr, $why:literal))?,
            default $default:tt, $meaning:literal;
    )*) => {
        /// Settings of the coupling, all in SI units; each field is a keyword of the dictionary.
        #[derive(Clone, Debug, PartialEq)]
        pub struct CouplingConfig {
            $(
                #[doc = concat!("`", $name, "` (default ", schema!(@doc $default), "):")]
                $(#[doc = $field_doc])*
                pub $field: $ty,
            )*
        }

        impl Default for CouplingConfig {
            fn default() -> Self {
                CouplingConfig {
                    $($field: schema!(@value $name, $ty, $parser $((|$x| $check, $why))?, $default),)*
                }
            }
        }

        /// The schema of `constant/cloudProperties`.
        pub const KEYWORDS: &[Keyword] = &[$(
            Keyword {
                name: $name,
                doc: concat!($meaning, " (default ", schema!(@text $default), ")"),
                default: schema!(@default $default),
                set: |c, v| {
                    c.$field = schema!(@parse $ty, $parser $((|$x| $check, $why))?, v)?;
                    Ok(())
                },
            },
        )*];
    };

    // The entry's value from its text: parse, check, convert to the field's type.
    (@parse $ty:ty, $parser:ident $((|$x:ident| $check:expr, $why:literal))?, $v:expr) => {{
        fn read(v: &str) -> std::result::Result<$ty, String> {
            let value = parse::$parser(v)?;
            $(
                let $x = value;
                let within: bool = $check;
                if !within {
                    return Err(format!("{} {}", $x, $why));
                }
            )?
            value.try_into().map_err(|_| format!("'{}' is out of range", v.trim()))
        }
        read($v)
    }};

    (@value $name:literal, $ty:ty, $parser:ident $((|$x:ident| $check:expr, $why:literal))?,
        ($value:expr, $prose:literal)) => {
        $value
    };
    (@value $name:literal, $ty:ty, $parser:ident $((|$x:ident| $check:expr, $why:literal))?, $text:literal) => {
        schema!(@parse $ty, $parser $((|$x| $check, $why))?, $text)
            .expect(concat!("the schema's default of ", $name, " is not a valid entry"))
    };

    (@text ($value:expr, $prose:literal)) => { $prose };
    (@text $text:literal) => { $text };
    (@doc ($value:expr, $prose:literal)) => { $prose };
    (@doc $text:literal) => { concat!("`", $text, "`") };
    (@default ($value:expr, $prose:literal)) => { DefaultText::Prose($prose) };
    (@default $text:literal) => { DefaultText::Entry($text) };
}

schema! {
    /// the LAMMPS input script, relative to the case folder.
    lammps_input: PathBuf = "lammpsInput", word, default "\"in.lammps\"",
        "LAMMPS input script, relative to the case folder";

    /// the drag law.
    drag_model: DragModel = "dragModel", drag_model, default "Stokes",
        "drag law, one of: Stokes, SchillerNaumann, SyamlalOBrien, DiFelice, Gidaspow, Beetstra";

    /// apply the drag force to the particles (and its reaction to the fluid).
    particle_drag: bool = "particleDrag", switch, default "on",
        "switch: drag on the particles and its reaction on the fluid";

    /// apply the buoyancy −rho_f V_p g to the particles.
    /// The fluid's pressure carries no hydrostatic part in this solver, so buoyancy must be added here.
    particle_buoyancy: bool = "particleBuoyancy", switch, default "on",
        "switch: buoyancy -rho_f V_p g on the particles";

    /// the pressure-gradient force −V_p grad(p_total) on the particles, p_total being the solved pressure (its
    /// gradient at the particle's cell) plus the drive's, grad(p_drive) = −rho_f a_drive
    /// (constant/driveProperties). The drag laws are written for this form.
    particle_pressure_grad: bool = "particlePressureGrad", switch, default "on",
        "switch: the pressure-gradient force -V_p grad(p + p_drive) on the particles";

    /// the time in the CFD step of the pressure whose gradient the particles' pressure-gradient force takes, as
    /// a fraction theta of the step: grad(p^(n+theta)) = (1 − theta) grad(p^n) + theta grad(p^(n+1)), p^n the
    /// solved pressure at the step's start (what the forces were computed from before the fluid step, as SediFoam:
    /// theta = 0) and p^(n+1) the one the step solves for, which the fluid's −eps_f grad(p) of the step takes. On a
    /// packed bed the pore pressure answers the grains' motion as their pore fluid counterflows (its drag and its
    /// inertia), and the explicit coupling of that answer bounds the CFD step: in a 1-D model of the bed's two
    /// phases (eps_f 0.39, rho_s / rho_f 2.65) to 0.10 tau_d at theta = 0, 0.23 tau_d at 1 and 0.49 tau_d at 0.8
    /// (tau_d = m / K, the grains' drag relaxation time; see the sheet-flow cases' READMEs).
    pressure_gradient_theta: f64 = "particlePressureGradTheta", scalar(|x| (0.0..=1.0).contains(&x), "is not between 0 and 1"),
        default "0",
        "theta in [0, 1]: the pressure-gradient force takes (1 - theta) grad(p) of the step's start + theta grad(p) of its end";

    /// Saffman lift on the particles (van Rijn's form, as SediFoam). The paper's sheet-flow runs have it on with
    /// C_l = 1.6 (its Eq. for f^lift), and so do the sheet-flow cases.
    particle_lift: bool = "particleLift", switch, default "off",
        "switch: Saffman lift C_l rho_f nu^0.5 d^2 (U_r x w)/sqrt|w| on the particles";

    /// the lift coefficient C_l; the default is Saffman's.
    lift_coefficient: f64 = "Cl", scalar(|x| x >= 0.0, "is negative"), default "1.6",
        "lift coefficient C_l, non-negative";

    /// the grains' turbulent dispersion (`closures::dispersion`): each grain sees, on top of the resolved fluid
    /// velocity, the velocity of the unresolved eddy it is in, from the turbulence model's k and epsilon
    /// (Gosman & Ioannides's discrete random walk, as OpenFOAM's `stochasticDispersionRAS`), in its drag and
    /// lift and so in their reaction on the fluid. Off by default: a RANS closure's grains see only the mean flow;
    /// an LES resolves the eddies that matter, and a laminar fluid has none (k = 0: no eddy).
    turbulent_dispersion: bool = "turbulentDispersion", switch, default "off",
        "switch: the grains see the velocity of the unresolved eddy they are in (random walk with k and epsilon)";

    /// the seed of the dispersion's eddies: runs that differ only in it are independent samples.
    dispersion_seed: u64 = "dispersionSeed", count, default "0",
        "seed of the dispersion's random eddies, a non-negative integer";

    /// c_ps of the eddies' crossing-trajectory lifetime c_ps k^(3/2) / (epsilon |U_r|); the default is
    /// OpenFOAM's.
    dispersion_crossing_coefficient: f64 = "dispersionCrossingCoeff", scalar(|x| x > 0.0, "is not positive"),
        default "0.16432",
        "c_ps of the eddy lifetime min(k / epsilon, c_ps k^1.5 / (epsilon |U_r|)), positive";

    /// how the fluid velocity reaches the particles: `cell` (the value of the particle's cell, what SediFoam does
    /// and what PCM deposition mirrors) or `cellLinear` (the cell value corrected by the cell's gradient to the
    /// particle's position: second order).
    interpolation: Interpolation = "interpolation", interpolation, default "cell",
        "fluid velocity at the particles: cell (the cell's value) or cellLinear (with the cell gradient)";

    /// gravitational acceleration (m/s^2) used for buoyancy; it must match the LAMMPS script's gravity. The
    /// default has y vertical, as in the paper's cases.
    g: [f64; 3] = "g", vector, default "(0 -9.81 0)",
        "gravitational acceleration in m/s^2, a vector";

    /// write the particle table every this many CFD steps (0: never). Never by default: it holds every grain at
    /// every step it is written (a 2,000-grain bed over 10^4 CFD steps at 1 writes 2e7 rows), and the snapshots
    /// hold the grains at the write times.
    trajectory_write_interval: u64 = "trajectoryWriteInterval", count, default "0",
        "write postProcessing/particles every this many CFD steps, 0 for never";

    /// the boundary patches through which grains leave the fluid: a grain outside the mesh that was in a cell on
    /// one of them at the last step is removed from LAMMPS, counted and written to
    /// `postProcessing/outflow/<startTime>/outflow.dat`; elsewhere a grain outside the mesh stops the run.
    outlet_patches: Vec<String> = "outletPatches", words, default "()",
        "the patches (names, a list) through which grains leave and are removed, () for none";

    /// what LAMMPS prints of the runs of the CFD steps (their thermo, "Loop time", warnings): `writeTimes`, those
    /// of the first CFD step of a run, of the steps that end on a write time and of its last step, or `everyStep`.
    lammps_output: LammpsOutput = "lammpsOutput", lammps_output, default "writeTimes",
        "LAMMPS's output of the CFD steps' runs: writeTimes (the first step's, the write times' and the last's) or \
         everyStep";

    /// write the HDF5 snapshot file (`postProcessing/snapshots/<startTime>/snapshots.h5`) at the solver's write
    /// times.
    snapshots: bool = "snapshots", switch, default "on",
        "on/off: write postProcessing/snapshots/<startTime>/snapshots.h5 (particles, fluid fields, contacts) at \
         the write times";

    /// put the contacts into every this many snapshots (0: never).
    contact_write_interval: u64 = "contactWriteInterval", count, default "1",
        "put the grain contacts into every this many snapshots, 0 for never";

    /// write LAMMPS's state (`write_restart`, contact history included) to `lammpsRestart/<time>` at the
    /// solver's write times, so that a run can continue from any of them.
    lammps_restart: bool = "lammpsRestart", switch, default "on",
        "on/off: write LAMMPS's state to lammpsRestart/<time> at the write times, for restarts";

    /// bandwidth b (m) of the diffusion-based averaging of the particle fields; 0 gives PCM. `None` stands for
    /// the default, the paper's bandwidth for its post-processing kernel (it does not give the coupling's).
    diffusion_bandwidth: Option<f64> = "diffusionBandWidth", scalar(|x| x >= 0.0, "is negative"),
        default (None, "4 times the largest particle diameter"),
        "bandwidth in m of the averaging, 0 for PCM";

    /// how the averaging reaches tau = b^2 / 4: `Chebyshev`, the exact diffusion kernel on the mesh exp(−tau A)
    /// as a Chebyshev polynomial of the operator (within 1% (L2) of the Gaussian at b = 8 h on a uniform mesh, and
    /// the mesh's own distance on the sheet-flow meshes), or `Euler`, `diffusionSteps` backward-Euler steps as
    /// SediFoam (18% from the Gaussian with 6 steps). Both conserve each field to round-off.
    diffusion_scheme: DiffusionScheme = "diffusionScheme", diffusion_scheme, default "Chebyshev",
        "the averaging's scheme: Chebyshev (the exact diffusion kernel, by a Chebyshev series) or Euler \
         (diffusionSteps backward-Euler steps)";

    /// backward-Euler steps of the averaging (`diffusionScheme Euler`); the default is that of SediFoam's example
    /// cases.
    diffusion_steps: u32 = "diffusionSteps", count(|n| (1..=10_000).contains(&n), "is not between 1 and 10000"),
        default "6",
        "backward-Euler steps of the averaging, at least 1";

    /// `Euler`: convergence of each implicit step of the averaging, OpenFOAM's normalised residual (as `tolerance`
    /// in fvSolution). The averaging conserves each field to round-off whatever the tolerance (its update is in
    /// flux form); the tolerance sets how closely the kernel is the exact backward-Euler one, which itself departs
    /// from a Gaussian by 18% (L2, 6 steps): the default is far below that, and costs a third less than 1e-6 on
    /// Case 1's mesh. `Chebyshev`: the series' largest error on the operator's spectrum is at most 1e-3 of it
    /// (less on meshes of more than a million smallest cells' volume), which keeps a non-negative field's
    /// smoothed values above −tolerance times its largest value.
    diffusion_tolerance: f64 = "diffusionTolerance", scalar(|x| x > 0.0 && x <= 0.1, "is not in (0, 0.1]"),
        default "1e-4",
        "normalised residual of each implicit step of the averaging (Euler), 1e3 times the Chebyshev series' \
         error, in (0, 0.1]";

    /// the averaging's diffusion tensor, row-major; the unit tensor is isotropic.
    smooth_direction: [[f64; 3]; 3] = "smoothDirection", tensor,
        default ([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], "the unit tensor"),
        "the averaging's diffusion tensor (xx xy xz yx yy yz zx zy zz)";

    /// cap of the solid fraction, so that eps_f >= 1 − maxPossibleAlpha. The default is the random close packing
    /// of spheres.
    max_possible_alpha: f64 = "maxPossibleAlpha", scalar(|x| x > 0.0 && x < 1.0, "is not in (0, 1)"),
        default "0.64",
        "cap of the solid fraction, in (0, 1)";

    /// a fixed, uniform bed of particles at this solid fraction, without LAMMPS (fixed porous beds, and
    /// verification of the fluid solver); 0: off, LAMMPS moves the particles.
    prescribed_solid_fraction: f64 = "prescribedSolidFraction",
        scalar(|x| (0.0..1.0).contains(&x), "is not in [0, 1)"), default "0",
        "solid fraction in [0, 1) of a fixed uniform bed without LAMMPS, 0 for off";

    /// the diameter (m) of the prescribed bed's particles. Needed when `prescribedSolidFraction` is set; 0 while
    /// unset.
    prescribed_diameter: f64 = "prescribedDiameter", scalar(|x| x > 0.0, "is not a positive length"),
        default (0.0, "none"),
        "particle diameter in m of the prescribed bed, needed with prescribedSolidFraction";

    /// the prescribed bed fills only the cells whose centre lies below this height (m), measured against gravity
    /// (along −`g`) from the origin: a bed with clear fluid above it, as under a wave. `None`: the bed fills every
    /// cell.
    prescribed_bed_height: Option<f64> = "prescribedBedHeight", scalar, default (None, "every cell"),
        "height in m (along -g) below which the prescribed bed fills the cells";
}

impl CouplingConfig {
    /// The averaging's settings, for bandwidth `bandwidth` (m).
    pub fn smoothing(&self, bandwidth: f64) -> Smoothing {
        Smoothing {
            scheme: self.diffusion_scheme,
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

    /// The grains' turbulent dispersion, if on.
    pub fn dispersion(&self) -> Option<Dispersion> {
        self.turbulent_dispersion.then_some(Dispersion {
            seed: self.dispersion_seed,
            crossing_coefficient: self.dispersion_crossing_coefficient,
        })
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

/// The parsers of the schema's entries: each reads an entry's text (its tokens, separated by blanks).
mod parse {
    use super::{DiffusionScheme, DragModel, Interpolation, LammpsOutput};

    type Parsed<T> = std::result::Result<T, String>;

    /// A word or a quoted string.
    pub fn word(v: &str) -> Parsed<String> {
        let t = v.trim();
        let t = t.strip_prefix('"').and_then(|s| s.strip_suffix('"')).unwrap_or(t);
        if t.is_empty() || t.contains(char::is_whitespace) {
            return Err(format!("'{v}' is not a single word"));
        }
        Ok(t.to_string())
    }

    /// OpenFOAM's Switch words.
    pub fn switch(v: &str) -> Parsed<bool> {
        match v.trim() {
            "on" | "true" | "yes" | "y" | "t" => Ok(true),
            "off" | "false" | "no" | "n" | "f" | "none" => Ok(false),
            other => Err(format!("'{other}' is not a switch (on/off, true/false, yes/no)")),
        }
    }

    /// A finite number.
    pub fn scalar(v: &str) -> Parsed<f64> {
        let x: f64 = v.trim().parse().map_err(|_| format!("'{v}' is not a number"))?;
        if x.is_finite() {
            Ok(x)
        } else {
            Err(format!("'{v}' is not finite"))
        }
    }

    /// A non-negative integer count.
    pub fn count(v: &str) -> Parsed<u64> {
        v.trim().parse().map_err(|_| format!("'{v}' is not a non-negative integer"))
    }

    /// N scalars in OpenFOAM's form `(a b c ...)`; `form` names it in the error ("a vector (x y z)").
    fn components<const N: usize>(v: &str, form: &str) -> Parsed<[f64; N]> {
        let inner = v
            .trim()
            .strip_prefix('(')
            .and_then(|s| s.strip_suffix(')'))
            .ok_or_else(|| format!("'{v}' is not {form}"))?;
        let parts: Vec<&str> = inner.split_whitespace().collect();
        if parts.len() != N {
            return Err(format!("'{v}' has {} components, not {N}", parts.len()));
        }
        let mut out = [0.0; N];
        for (o, p) in out.iter_mut().zip(parts) {
            *o = scalar(p)?;
        }
        Ok(out)
    }

    /// A list of names in OpenFOAM's form `(a b ...)`.
    pub fn words(v: &str) -> Parsed<Vec<String>> {
        let inner = v
            .trim()
            .strip_prefix('(')
            .and_then(|s| s.strip_suffix(')'))
            .ok_or_else(|| format!("'{v}' is not a list of names (a b ...)"))?;
        inner.split_whitespace().map(word).collect()
    }

    /// A vector in OpenFOAM's form `(x y z)`.
    pub fn vector(v: &str) -> Parsed<[f64; 3]> {
        components(v, "a vector (x y z)")
    }

    /// A tensor in OpenFOAM's form `(xx xy xz yx yy yz zx zy zz)`.
    pub fn tensor(v: &str) -> Parsed<[[f64; 3]; 3]> {
        let c: [f64; 9] = components(v, "a tensor (xx xy xz yx yy yz zx zy zz)")?;
        Ok([[c[0], c[1], c[2]], [c[3], c[4], c[5]], [c[6], c[7], c[8]]])
    }

    /// A drag law by name.
    pub fn drag_model(v: &str) -> Parsed<DragModel> {
        word(v)?.parse()
    }

    /// The averaging's scheme by name.
    pub fn diffusion_scheme(v: &str) -> Parsed<DiffusionScheme> {
        word(v)?.parse()
    }

    /// Which steps' LAMMPS output is shown.
    pub fn lammps_output(v: &str) -> Parsed<LammpsOutput> {
        let name_of = |o| match o {
            LammpsOutput::WriteTimes => "writeTimes",
            LammpsOutput::EveryStep => "everyStep",
        };
        crate::error::by_name(&word(v)?, &[LammpsOutput::WriteTimes, LammpsOutput::EveryStep], name_of, "LAMMPS output")
    }

    /// How the fluid velocity reaches the particles.
    pub fn interpolation(v: &str) -> Parsed<Interpolation> {
        let name_of = |i| match i {
            Interpolation::Cell => "cell",
            Interpolation::CellLinear => "cellLinear",
        };
        crate::error::by_name(&word(v)?, &[Interpolation::Cell, Interpolation::CellLinear], name_of, "interpolation")
    }
}

/// Which CFD steps' LAMMPS runs show their output (keyword `lammpsOutput`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LammpsOutput {
    /// the first CFD step of a run, the steps that end on a write time and its last
    WriteTimes,
    /// every CFD step (4 lines or more each)
    EveryStep,
}

impl LammpsOutput {
    /// Whether the LAMMPS run of a CFD step shows its output: `first` the run's first step, `write_time` a step that
    /// ends on a write time or the run.
    pub fn shows(self, first: bool, write_time: bool) -> bool {
        self == LammpsOutput::EveryStep || first || write_time
    }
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
        c.set("outletPatches", "( outlet \"top\" )").unwrap();
        c.set("lammpsOutput", "everyStep").unwrap();
        assert_eq!(c.outlet_patches, ["outlet", "top"]);
        assert_eq!(c.lammps_output, LammpsOutput::EveryStep);
        assert!(CouplingConfig::default().outlet_patches.is_empty());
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

    #[test]
    fn messages_quote_the_keyword_doc_with_its_default() {
        let mut c = CouplingConfig::default();
        let msg = c.set("Cl", "-1").unwrap_err().to_string();
        assert_eq!(
            msg,
            "constant/cloudProperties: entry 'Cl': -1 is negative (expected lift coefficient C_l, non-negative \
             (default 1.6))"
        );
        let msg = c.set("diffusionSteps", "0").unwrap_err().to_string();
        let expected = "0 is not between 1 and 10000 (expected backward-Euler steps of the averaging, at least 1 \
                        (default 6))";
        assert!(msg.ends_with(expected), "{msg}");
        let msg = c.set("particleBouyancy", "on").unwrap_err().to_string();
        let expected = "unknown keyword; did you mean 'particleBuoyancy'? known keywords: lammpsInput, dragModel, ";
        assert!(msg.contains(expected), "{msg}");
        c.set("diffusionBandWidth", "1e-3").unwrap();
        assert_eq!(c.diffusion_bandwidth, Some(1e-3));
        c.set("diffusionSteps", "8").unwrap();
        assert_eq!(c.diffusion_steps, 8);
    }

    #[test]
    fn pressure_gradient_theta_is_a_share_of_the_step() {
        let mut c = CouplingConfig::default();
        assert_eq!(c.pressure_gradient_theta, 0.0, "SediFoam's: the pressure of the step's start");
        c.set("particlePressureGradTheta", "0.8").unwrap();
        assert_eq!(c.pressure_gradient_theta, 0.8);
        let msg = c.set("particlePressureGradTheta", "1.5").unwrap_err().to_string();
        assert!(msg.contains("is not between 0 and 1"), "{msg}");
    }

    #[test]
    fn diffusion_scheme_selects_the_averaging() {
        let mut c = CouplingConfig::default();
        assert_eq!(c.smoothing(1e-3).scheme, DiffusionScheme::Chebyshev);
        c.set("diffusionScheme", "Euler").unwrap();
        c.set("diffusionSteps", "8").unwrap();
        let s = c.smoothing(1e-3);
        assert_eq!((s.scheme, s.steps), (DiffusionScheme::Euler, 8));
        c.set("diffusionScheme", "Chebyshev").unwrap();
        assert_eq!(c.smoothing(1e-3).scheme, DiffusionScheme::Chebyshev);
        let msg = c.set("diffusionScheme", "backward").unwrap_err().to_string();
        assert!(msg.contains("unknown diffusion scheme 'backward' (known: Euler, Chebyshev)"), "{msg}");
    }

    #[test]
    fn every_entry_default_is_what_the_default_config_holds() {
        // Default reads each Entry default with the keyword's own parser; setting the same text again must
        // leave the configuration as it is, and the drag laws listed in the doc must be all of them.
        let default = CouplingConfig::default();
        for k in KEYWORDS {
            if let DefaultText::Entry(text) = k.default {
                let mut c = default.clone();
                c.set(k.name, text).unwrap();
                assert_eq!(c, default, "{}", k.name);
            }
        }
        let drag = KEYWORDS.iter().find(|k| k.name == "dragModel").unwrap();
        for m in DragModel::ALL {
            assert!(drag.doc.contains(m.name()), "dragModel's doc misses {}", m.name());
        }
    }

    /// The rows (keyword, default cell) of README.md's `constant/cloudProperties` table.
    fn readme_rows(readme: &str) -> Vec<(String, String)> {
        let intro = readme
            .find("`constant/cloudProperties`, the coupling dictionary")
            .expect("README.md: no \"`constant/cloudProperties`, the coupling dictionary\" before the table");
        let rest = &readme[intro..];
        let header = rest.find("| keyword | meaning | default |").expect("README.md: no cloudProperties table");
        rest[header..]
            .lines()
            .skip(2)
            .take_while(|l| l.starts_with('|'))
            .map(|l| {
                let cells: Vec<&str> = l.trim().trim_matches('|').split(" | ").map(str::trim).collect();
                (cells[0].trim_matches('`').to_string(), cells[cells.len() - 1].to_string())
            })
            .collect()
    }

    #[test]
    fn readme_table_lists_the_schema() {
        let readme = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/../README.md"));
        let rows = readme_rows(readme);
        let cell = |k: &Keyword| match k.default {
            DefaultText::Entry(text) => format!("`{text}`"),
            DefaultText::Prose(words) => words.to_string(),
        };
        let mut wrong = Vec::new();
        for k in KEYWORDS {
            match rows.iter().filter(|(name, _)| name == k.name).collect::<Vec<_>>()[..] {
                [] => wrong.push(format!("missing row: | `{}` | <meaning> | {} |", k.name, cell(k))),
                [(_, default)] if *default == cell(k) => {}
                [(_, default)] => wrong.push(format!("`{}`: default column '{default}', schema '{}'", k.name, cell(k))),
                _ => wrong.push(format!("`{}`: more than one row", k.name)),
            }
        }
        for (name, _) in &rows {
            if !KEYWORDS.iter().any(|k| k.name == name) {
                wrong.push(format!("row for '{name}', which is not a keyword of the schema"));
            }
        }
        assert!(
            wrong.is_empty(),
            "README.md's constant/cloudProperties table (| keyword | meaning | default |) disagrees with the schema in \
             bridge/src/config/mod.rs (the schema! entries):\n  {}\nFix the table: one row per keyword, its default \
             column the schema's default text (in backticks when it is a dictionary value, as is when it is words); \
             or fix the schema if the README is right.",
            wrong.join("\n  ")
        );
    }
}
