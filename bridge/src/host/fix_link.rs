//! What the bridge shares with `fix fluid/drag` inside LAMMPS.
//!
//! The bridge publishes the fluid force of every particle it coupled, keyed by atom tag, once per CFD step and
//! bumps a generation counter. Each fix instance fetches the forces of its local atoms when the generation changes
//! (at the first DEM sub-step of a CFD step) and holds them, migrating with the atoms, over the sub-steps.
//! The fix reaches this table through an opaque pointer handed to it when its style is registered.

use crate::closures::HeldForce;
use crate::error::{BridgeError, Result};
use crate::tag_map::TagMap;
use std::cell::{Cell, RefCell};

/// How `fix fluid/drag` applies the forces, from its arguments.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FixOptions {
    /// the carrier density (kg/m^3) for the added mass (`rhof`), checked against the fluid's; none without it
    pub carrier_density: Option<f64>,
    /// the added-mass coefficient C_vm (`cvm`), with `rhof`
    pub added_mass_coefficient: f64,
    /// the drag held over the DEM sub-steps of a CFD step (`substep no`, the default), not updated at each
    pub holds_drag: bool,
}

/// The forces of the atoms that LAMMPS owns on this rank, by tag.
#[derive(Default)]
pub struct ForceTable {
    generation: Cell<u64>,
    forces: RefCell<TagMap<HeldForce>>,
    fix_instances: Cell<u32>,
    /// how the fix applies the forces, as its arguments set it
    fix_options: Cell<FixOptions>,
    /// wall seconds the fix spent fetching forces
    lookup_seconds: Cell<f64>,
}

impl ForceTable {
    /// Replace the published forces by `forces` (tag, record).
    pub fn publish(&self, forces: impl IntoIterator<Item = (i32, HeldForce)>) {
        let mut map = self.forces.borrow_mut();
        map.clear();
        map.extend(forces);
        self.generation.set(self.generation.get() + 1);
    }

    /// The published records of this rank's atoms, by tag (for naming the grains LAMMPS lost since).
    pub fn records(&self) -> Vec<(i32, HeldForce)> {
        self.forces.borrow().iter().map(|(&tag, &h)| (tag, h)).collect()
    }

    pub fn generation(&self) -> u64 {
        self.generation.get()
    }

    /// Wall seconds spent in `lookup` so far.
    pub fn lookup_seconds(&self) -> f64 {
        self.lookup_seconds.get()
    }

    /// Write the records of `tags` into `out`. Without `known`, a tag the bridge did not couple at this step is an
    /// error that names it; with it, its record is zero and its `known` entry 0 (1 for the others): the fix takes
    /// that for atoms LAMMPS created since the coupling (fix pour, fix deposit), which the next one couples.
    pub fn lookup(&self, tags: &[i32], out: &mut [HeldForce], known: Option<&mut [i32]>) -> Result<()> {
        let start = std::time::Instant::now();
        let result = self.lookup_into(tags, out, known);
        self.lookup_seconds.set(self.lookup_seconds.get() + start.elapsed().as_secs_f64());
        result
    }

    fn lookup_into(&self, tags: &[i32], out: &mut [HeldForce], mut known: Option<&mut [i32]>) -> Result<()> {
        if self.generation.get() == 0 {
            return Err(BridgeError::usage(
                "fix fluid/drag asked for forces before the first coupling step (a 'run' in the LAMMPS input script \
                 with fix fluid/drag defined? Leave the runs to the solver)",
            ));
        }
        let map = self.forces.borrow();
        for (k, (tag, o)) in tags.iter().zip(out.iter_mut()).enumerate() {
            let record = map.get(tag);
            match known.as_deref_mut() {
                Some(known) => {
                    known[k] = i32::from(record.is_some());
                    *o = record.copied().unwrap_or_default();
                }
                None => {
                    *o = *record.ok_or_else(|| BridgeError::Particle {
                        tag: i64::from(*tag),
                        message: "LAMMPS owns this atom but the bridge did not couple it in this CFD step".into(),
                    })?
                }
            }
        }
        Ok(())
    }

    pub fn attach(&self) {
        self.fix_instances.set(self.fix_instances.get() + 1);
    }
    pub fn detach(&self) {
        self.fix_instances.set(self.fix_instances.get().saturating_sub(1));
    }
    pub fn fix_instances(&self) -> u32 {
        self.fix_instances.get()
    }
    pub fn set_fix_options(&self, options: FixOptions) {
        self.fix_options.set(options);
    }
    /// The fix's options; the defaults (no added mass, the drag updated) until a fix gives its own.
    pub fn fix_options(&self) -> FixOptions {
        self.fix_options.get()
    }
}

/// The calls `fix fluid/drag` makes into the bridge (the C ABI's `SediFixApi`), handed to the fix library with
/// the force table when its style is registered, so that the fix library needs no link to libsedibridge.so,
/// which loads it. Each returns a `SediStatus`; on failure `last_error` gives the message.
#[repr(C)]
pub struct FixApi {
    /// a fix instance is created (`attach`) or destroyed (`detach`)
    pub attach: unsafe extern "C" fn(table: *const ForceTable) -> i32,
    pub detach: unsafe extern "C" fn(table: *const ForceTable) -> i32,
    /// the generation of the published forces, which changes once per CFD step
    pub generation: unsafe extern "C" fn(table: *const ForceTable, out: *mut u64) -> i32,
    /// the held forces of the atoms `tags` (n of them), into `held` (n records); with `known` (n entries, or null),
    /// a tag the bridge did not couple at this step gets a zero record and 0 there (1 for the others), without
    /// it such a tag is an error
    pub forces: unsafe extern "C" fn(
        table: *const ForceTable,
        n: i32,
        tags: *const i32,
        held: *mut HeldForce,
        known: *mut i32,
    ) -> i32,
    /// the fix's options: the carrier density `rhof` (kg/m^3, 0 without it) and `cvm` of the added mass, which
    /// the bridge checks against the fluid's density, and `substep` (1: yes, 0: no, the drag held), by which
    /// it checks the held drag's stability
    pub set_options: unsafe extern "C" fn(table: *const ForceTable, rhof: f64, cvm: f64, substep: i32) -> i32,
    /// the message of the last failed call on this thread
    pub last_error: extern "C" fn() -> *const libc::c_char,
}

/// File name of the library that holds `fix fluid/drag`; it is installed beside libsedibridge.so.
pub const FIX_LIBRARY: &str = "libsedi_lammps_fix.so";

/// Where the fix library is looked for: beside libsedibridge.so when the bridge is that shared library (the solver),
/// or in `../lib` beside the executable when the bridge is linked into a program of its own (sedi-lammps).
fn fix_library_path() -> Result<std::path::PathBuf> {
    let mut info: libc::Dl_info = unsafe { std::mem::zeroed() };
    let anchor = fix_library_path as *const libc::c_void;
    if unsafe { libc::dladdr(anchor, &mut info) } != 0 && !info.dli_fname.is_null() {
        let loaded = std::path::PathBuf::from(
            unsafe { std::ffi::CStr::from_ptr(info.dli_fname) }.to_string_lossy().into_owned(),
        );
        if loaded.extension().is_some_and(|e| e == "so") {
            if let Some(dir) = loaded.parent() {
                return Ok(dir.join(FIX_LIBRARY));
            }
        }
    }
    let exe = std::env::current_exe().map_err(|e| BridgeError::Lammps(format!("cannot locate this program: {e}")))?;
    let bin = exe.parent().unwrap_or(std::path::Path::new("."));
    Ok(bin.join("..").join("lib").join(FIX_LIBRARY))
}

/// The entry points of the fix library.
pub struct FixLibrary {
    refresh: unsafe extern "C" fn(*mut libc::c_void) -> i32,
    pair_style: unsafe extern "C" fn(*mut libc::c_void) -> *const libc::c_char,
    gravity: Gravity,
    fixed_boundaries: FixedBoundaries,
    output: Output,
    problems: Problems,
    take_created: TakeCreated,
}

type Gravity = unsafe extern "C" fn(*mut libc::c_void, i32, *mut f64, *mut *const libc::c_char) -> i32;
type FixedBoundaries = unsafe extern "C" fn(*mut libc::c_void, *mut i32);
type Output = unsafe extern "C" fn(*mut libc::c_void, i32);
type Problems = unsafe extern "C" fn(*mut libc::c_void) -> *const libc::c_char;
type TakeCreated = unsafe extern "C" fn(*mut libc::c_void) -> libc::c_longlong;

impl FixLibrary {
    /// Before a `run N pre no`: have every `fix fluid/drag` put the new forces into the atoms' forces, which the
    /// run's first half-step integrates (LAMMPS does no set-up for such a run).
    pub fn refresh_forces(&self, lammps: &super::Lammps) -> Result<()> {
        if unsafe { (self.refresh)(lammps.raw()) } != 0 {
            return Err(BridgeError::Lammps("the fix library could not refresh the fluid forces".into()));
        }
        Ok(())
    }

    /// Run `f` with LAMMPS's output (its screen and log file: thermo, "Loop time", warnings) on or, with `shown`
    /// false, sent nowhere; it is back on afterwards whatever `f` returns.
    pub fn with_output<T>(&self, lammps: &super::Lammps, shown: bool, f: impl FnOnce() -> T) -> T {
        if shown {
            return f();
        }
        /// Gives LAMMPS its output back when dropped, also if `f` unwinds.
        struct Silenced(Output, *mut libc::c_void);
        impl Drop for Silenced {
            fn drop(&mut self) {
                unsafe { (self.0)(self.1, 1) };
            }
        }
        unsafe { (self.output)(lammps.raw(), 0) };
        let _silenced = Silenced(self.output, lammps.raw());
        f()
    }

    /// What every `fix fluid/drag` finds wrong with the fixes around it (their order, the groups they move or hold),
    /// one line each, before LAMMPS runs (collective); none if nothing.
    pub fn fix_problems(&self, lammps: &super::Lammps) -> Option<String> {
        let text = unsafe { (self.problems)(lammps.raw()) };
        let text = if text.is_null() {
            String::new()
        } else {
            unsafe { std::ffi::CStr::from_ptr(text) }.to_string_lossy().into_owned()
        };
        (!text.is_empty()).then_some(text)
    }

    /// The atoms LAMMPS created since the last call (fix pour, fix deposit, create_atoms: those it gives the fixes'
    /// `set_arrays`), over all ranks, as `fix fluid/drag` counted them (collective).
    pub fn take_created(&self, lammps: &super::Lammps) -> u64 {
        unsafe { (self.take_created)(lammps.raw()) }.max(0) as u64
    }

    /// The name of the pair style of `lammps`, if the script defines one.
    pub fn pair_style(&self, lammps: &super::Lammps) -> Option<String> {
        let name = unsafe { (self.pair_style)(lammps.raw()) };
        (!name.is_null()).then(|| unsafe { std::ffi::CStr::from_ptr(name) }.to_string_lossy().into_owned())
    }

    /// Every `fix gravity` of `lammps`: its ID and acceleration (m/s^2), as the fix's `gvec` holds it.
    pub fn gravities(&self, lammps: &super::Lammps) -> Vec<(String, [f64; 3])> {
        let mut found = Vec::new();
        loop {
            let (mut a, mut id) = ([0.0f64; 3], std::ptr::null());
            if unsafe { (self.gravity)(lammps.raw(), found.len() as i32, a.as_mut_ptr(), &mut id) } == 0 || id.is_null()
            {
                return found;
            }
            found.push((unsafe { std::ffi::CStr::from_ptr(id) }.to_string_lossy().into_owned(), a));
        }
    }

    /// Per direction, whether both ends of LAMMPS's box are fixed (`boundary f`), not periodic or shrink-wrapped.
    pub fn fixed_boundaries(&self, lammps: &super::Lammps) -> [bool; 3] {
        let mut fixed = [0i32; 3];
        unsafe { (self.fixed_boundaries)(lammps.raw(), fixed.as_mut_ptr()) };
        fixed.map(|f| f != 0)
    }
}

/// Register the project's fix styles (`fluid/drag`) in a LAMMPS instance, so that its input scripts can use them.
/// `ctx` is the force table of a coupled run and `api` the calls the fix makes into it, or both null when LAMMPS
/// runs without a fluid (the fix then refuses to be created, with a message that says why).
pub fn register_fix_styles(lammps: &super::Lammps, ctx: *mut ForceTable, api: *const FixApi) -> Result<FixLibrary> {
    let path = fix_library_path()?;
    if !path.is_file() {
        return Err(BridgeError::File {
            what: "the fix library".into(),
            path,
            reason: "does not exist: build the project with scripts/install".into(),
        });
    }
    type Register = unsafe extern "C" fn(*mut libc::c_void, *mut ForceTable, *const FixApi) -> i32;
    type Refresh = unsafe extern "C" fn(*mut libc::c_void) -> i32;
    type PairStyle = unsafe extern "C" fn(*mut libc::c_void) -> *const libc::c_char;
    // The library stays loaded for the life of the process: LAMMPS keeps pointers to its fix creators.
    let lib = unsafe { libloading::Library::new(&path) }
        .map_err(|e| BridgeError::Lammps(format!("cannot load {}: {e}", path.display())))?;
    let symbol_error = |e: libloading::Error| BridgeError::Lammps(format!("{}: {e}", path.display()));
    let (status, library) = unsafe {
        let register: libloading::Symbol<Register> = lib.get(b"sedi_lammps_register_fix\0").map_err(symbol_error)?;
        let refresh: libloading::Symbol<Refresh> = lib.get(b"sedi_lammps_refresh_forces\0").map_err(symbol_error)?;
        let pair_style: libloading::Symbol<PairStyle> = lib.get(b"sedi_lammps_pair_style\0").map_err(symbol_error)?;
        let gravity: libloading::Symbol<Gravity> = lib.get(b"sedi_lammps_gravity\0").map_err(symbol_error)?;
        let fixed: libloading::Symbol<FixedBoundaries> =
            lib.get(b"sedi_lammps_fixed_boundaries\0").map_err(symbol_error)?;
        let output: libloading::Symbol<Output> = lib.get(b"sedi_lammps_output\0").map_err(symbol_error)?;
        let problems: libloading::Symbol<Problems> = lib.get(b"sedi_lammps_fix_problems\0").map_err(symbol_error)?;
        let take_created: libloading::Symbol<TakeCreated> =
            lib.get(b"sedi_lammps_take_created\0").map_err(symbol_error)?;
        let library = FixLibrary {
            refresh: *refresh,
            pair_style: *pair_style,
            gravity: *gravity,
            fixed_boundaries: *fixed,
            output: *output,
            problems: *problems,
            take_created: *take_created,
        };
        (register(lammps.raw(), ctx, api), library)
    };
    std::mem::forget(lib);
    if status != 0 {
        return Err(BridgeError::Lammps(format!("{} could not register fix fluid/drag", path.display())));
    }
    Ok(library)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lookup_by_tag_and_unknown_tag_is_named() {
        let t = ForceTable::default();
        let held = |f: [f64; 3]| HeldForce { force: f, ..Default::default() };
        t.publish([(7, held([1.0, 2.0, 3.0])), (3, held([4.0, 5.0, 6.0]))]);
        let mut out = [HeldForce::default(); 2];
        t.lookup(&[3, 7], &mut out, None).unwrap();
        assert_eq!(out, [held([4.0, 5.0, 6.0]), held([1.0, 2.0, 3.0])]);
        let msg = t.lookup(&[9], &mut out[..1], None).unwrap_err().to_string();
        assert!(msg.starts_with("particle 9:"), "{msg}");
        // asked with `known`, the uncoupled tag (an atom LAMMPS created since) gets a zero record and a 0
        let mut known = [-1; 2];
        t.lookup(&[9, 7], &mut out, Some(&mut known)).unwrap();
        assert_eq!(known, [0, 1]);
        assert_eq!(out, [HeldForce::default(), held([1.0, 2.0, 3.0])]);
    }
}
