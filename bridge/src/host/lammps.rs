//! Hosting LAMMPS through its C library interface (liblammps.so.0, opened at run time).
//!
//! LAMMPS is opened on a communicator of the bridge's own; it does not duplicate it, so the communicator is kept
//! alive here until `lammps_close`. This LAMMPS has no exceptions: an error in an input script ends the process,
//! which is why the bridge checks what it can before handing anything to LAMMPS.

#[allow(non_upper_case_globals, non_camel_case_types, non_snake_case, dead_code, clippy::all)]
mod sys {
    include!(concat!(env!("OUT_DIR"), "/lammps_bindings.rs"));
}

use crate::error::{BridgeError, Result};
use crate::geom::SimulationBox;
use mpi::raw::AsRaw;
use mpi::topology::SimpleCommunicator;
use std::ffi::{c_void, CString};
use std::path::Path;

/// The file name under which Debian ships the LAMMPS shared library.
pub const LAMMPS_LIBRARY: &str = "liblammps.so.0";

/// The state of LAMMPS's local (owned) atoms, copied out of LAMMPS.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LocalAtoms {
    pub tag: Vec<i32>,
    /// positions (m), three per atom
    pub x: Vec<[f64; 3]>,
    /// velocities (m/s)
    pub v: Vec<[f64; 3]>,
    /// radii (m)
    pub radius: Vec<f64>,
    /// masses (kg)
    pub mass: Vec<f64>,
}

// Selectors of lammps_extract_compute (library.h).
const LMP_STYLE_ATOM: i32 = 1;
const LMP_STYLE_LOCAL: i32 = 2;
const LMP_TYPE_ARRAY: i32 = 2;
const LMP_SIZE_ROWS: i32 = 4;
const LMP_SIZE_COLS: i32 = 5;

pub struct Lammps {
    lib: sys::LammpsLibrary,
    handle: *mut c_void,
    /// LAMMPS keeps using this communicator until it is closed.
    _comm: SimpleCommunicator,
}

fn cstring(s: &str) -> Result<CString> {
    CString::new(s).map_err(|_| BridgeError::Lammps(format!("text contains a NUL byte: {s:?}")))
}

impl Lammps {
    /// Open LAMMPS on `comm` with command-line `args` (without the program name).
    pub fn open(comm: SimpleCommunicator, args: &[String]) -> Result<Self> {
        let lib = unsafe { sys::LammpsLibrary::new(LAMMPS_LIBRARY) }.map_err(|e| {
            BridgeError::Lammps(format!("cannot load {LAMMPS_LIBRARY}: {e} (is the lammps package installed?)"))
        })?;
        let mut owned: Vec<CString> = vec![cstring("sedibridge")?];
        for a in args {
            owned.push(cstring(a)?);
        }
        let mut argv: Vec<*mut i8> = owned.iter().map(|s| s.as_ptr() as *mut i8).collect();
        let fcomm = unsafe { mpi::ffi::MPI_Comm_c2f(comm.as_raw()) };
        let handle = unsafe { lib.lammps_open_fortran(argv.len() as i32, argv.as_mut_ptr(), fcomm) };
        if handle.is_null() {
            return Err(BridgeError::Lammps("lammps_open_fortran returned no instance".into()));
        }
        Ok(Lammps { lib, handle, _comm: comm })
    }

    /// The raw `LAMMPS_NS::LAMMPS*`, for registering fix styles.
    pub fn raw(&self) -> *mut c_void {
        self.handle
    }

    /// Execute one LAMMPS command.
    pub fn command(&self, cmd: &str) -> Result<()> {
        let c = cstring(cmd)?;
        unsafe { self.lib.lammps_command(self.handle, c.as_ptr()) };
        Ok(())
    }

    /// Execute an input script.
    pub fn file(&self, path: &Path) -> Result<()> {
        let c = cstring(&path.to_string_lossy())?;
        unsafe { self.lib.lammps_file(self.handle, c.as_ptr()) };
        Ok(())
    }

    fn global_ptr(&self, name: &str) -> Result<*mut c_void> {
        let c = cstring(name)?;
        let p = unsafe { self.lib.lammps_extract_global(self.handle, c.as_ptr()) };
        if p.is_null() {
            Err(BridgeError::Lammps(format!("LAMMPS has no global '{name}'")))
        } else {
            Ok(p)
        }
    }

    /// The DEM time step (s), LAMMPS's `dt` (SI units assumed; see `check_units`).
    pub fn timestep(&self) -> Result<f64> {
        Ok(unsafe { *(self.global_ptr("dt")? as *const f64) })
    }

    /// The unit style of the input script.
    pub fn units(&self) -> Result<String> {
        let p = self.global_ptr("units")? as *const std::ffi::c_char;
        Ok(unsafe { std::ffi::CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }

    /// The simulation box: corners (m) and periodic directions (orthogonal boxes; a tilted one is refused).
    pub fn simulation_box(&self) -> Result<SimulationBox> {
        let (mut lo, mut hi) = ([0.0f64; 3], [0.0f64; 3]);
        let (mut xy, mut yz, mut xz) = (0.0f64, 0.0f64, 0.0f64);
        let (mut periodic, mut changes) = ([0i32; 3], 0i32);
        unsafe {
            self.lib.lammps_extract_box(
                self.handle,
                lo.as_mut_ptr(),
                hi.as_mut_ptr(),
                &mut xy,
                &mut yz,
                &mut xz,
                periodic.as_mut_ptr(),
                &mut changes,
            )
        };
        if xy != 0.0 || yz != 0.0 || xz != 0.0 {
            return Err(BridgeError::Lammps(
                "the simulation box is triclinic; the coupling needs an orthogonal box".into(),
            ));
        }
        Ok(SimulationBox { lo, hi, periodic: periodic.map(|p| p != 0) })
    }

    /// Total number of atoms in the system.
    pub fn natoms(&self) -> f64 {
        unsafe { self.lib.lammps_get_natoms(self.handle) }
    }

    fn atom_ptr(&self, name: &str) -> Result<*mut c_void> {
        let c = cstring(name)?;
        Ok(unsafe { self.lib.lammps_extract_atom(self.handle, c.as_ptr()) })
    }

    /// Copy the owned atoms' state (atom style sphere: radius and rmass per atom).
    pub fn local_atoms(&self) -> Result<LocalAtoms> {
        let nlocal = self.nlocal()?;
        let mut atoms = LocalAtoms::default();
        if nlocal == 0 {
            return Ok(atoms);
        }
        let id = self.atom_ptr("id")? as *const i32;
        let x = self.atom_ptr("x")? as *const *const f64;
        let v = self.atom_ptr("v")? as *const *const f64;
        let radius = self.atom_ptr("radius")? as *const f64;
        let rmass = self.atom_ptr("rmass")? as *const f64;
        if [id as *const c_void, x as _, v as _, radius as _, rmass as _].iter().any(|p| p.is_null()) {
            return Err(BridgeError::Lammps(
                "atoms lack id, x, v, radius or rmass: use 'atom_style sphere' (granular particles)".into(),
            ));
        }
        unsafe {
            atoms.tag = std::slice::from_raw_parts(id, nlocal).to_vec();
            let rows = |p: *const *const f64| -> Vec<[f64; 3]> {
                std::slice::from_raw_parts(p, nlocal)
                    .iter()
                    .map(|r| {
                        let r = std::slice::from_raw_parts(*r, 3);
                        [r[0], r[1], r[2]]
                    })
                    .collect()
            };
            atoms.x = rows(x);
            atoms.v = rows(v);
            atoms.radius = std::slice::from_raw_parts(radius, nlocal).to_vec();
            atoms.mass = std::slice::from_raw_parts(rmass, nlocal).to_vec();
        }
        Ok(atoms)
    }
}

impl Lammps {
    /// Number of owned atoms on this rank.
    pub fn nlocal(&self) -> Result<usize> {
        Ok(unsafe { *(self.global_ptr("nlocal")? as *const i32) } as usize)
    }

    /// The current DEM step number.
    pub fn step(&self) -> Result<u64> {
        Ok(unsafe { *(self.global_ptr("ntimestep")? as *const i64) }.max(0) as u64)
    }

    /// The simulated time (s): LAMMPS's `atime` plus the steps since `atimestep`.
    pub fn time(&self) -> Result<f64> {
        let atime = unsafe { *(self.global_ptr("atime")? as *const f64) };
        let atimestep = unsafe { *(self.global_ptr("atimestep")? as *const i64) };
        Ok(atime + (self.step()? as i64 - atimestep) as f64 * self.timestep()?)
    }

    /// The atom types of the owned atoms.
    pub fn atom_types(&self) -> Result<Vec<i32>> {
        let n = self.nlocal()?;
        let p = self.atom_ptr("type")? as *const i32;
        if p.is_null() || n == 0 {
            return Ok(Vec::new());
        }
        Ok(unsafe { std::slice::from_raw_parts(p, n) }.to_vec())
    }

    fn compute_ptr(&self, id: &str, style: i32, kind: i32) -> Result<*mut c_void> {
        let c = cstring(id)?;
        let p = unsafe { self.lib.lammps_extract_compute(self.handle, c.as_ptr(), style, kind) };
        if p.is_null() {
            return Err(BridgeError::Lammps(format!("compute '{id}' gives no such data")));
        }
        Ok(p)
    }

    /// Column `col` of a per-atom array compute, for the owned atoms.
    pub fn compute_peratom_column(&self, id: &str, col: usize) -> Result<Vec<f64>> {
        let n = self.nlocal()?;
        let p = self.compute_ptr(id, LMP_STYLE_ATOM, LMP_TYPE_ARRAY)? as *const *const f64;
        Ok(if n == 0 {
            Vec::new()
        } else {
            unsafe { std::slice::from_raw_parts(p, n).iter().map(|r| *r.add(col)).collect() }
        })
    }

    /// A local array compute's rows on this rank, flattened, and its number of columns.
    pub fn compute_local_array(&self, id: &str) -> Result<(Vec<f64>, usize)> {
        let rows = unsafe { *(self.compute_ptr(id, LMP_STYLE_LOCAL, LMP_SIZE_ROWS)? as *const i32) } as usize;
        let cols = unsafe { *(self.compute_ptr(id, LMP_STYLE_LOCAL, LMP_SIZE_COLS)? as *const i32) } as usize;
        if rows == 0 {
            return Ok((Vec::new(), cols));
        }
        let p = self.compute_ptr(id, LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)? as *const *const f64;
        let mut out = Vec::with_capacity(rows * cols);
        unsafe {
            for r in std::slice::from_raw_parts(p, rows) {
                out.extend_from_slice(std::slice::from_raw_parts(*r, cols));
            }
        }
        Ok((out, cols))
    }

    /// Create atoms of sphere style from tags, types and positions, and give them radii and masses (needs
    /// `atom_modify map array` before the box is created).
    pub fn create_spheres(
        &self,
        tag: &[i32],
        kind: &[i32],
        x: &[[f64; 3]],
        radius: &[f64],
        mass: &[f64],
    ) -> Result<()> {
        let n = tag.len();
        let flat: Vec<f64> = x.iter().flatten().copied().collect();
        let created = unsafe {
            self.lib.lammps_create_atoms(
                self.handle,
                n as i32,
                tag.as_ptr(),
                kind.as_ptr(),
                flat.as_ptr(),
                std::ptr::null(),
                std::ptr::null(),
                0,
            )
        };
        if created != n as i32 {
            return Err(BridgeError::Lammps(format!("created {created} of {n} atoms (some outside the box?)")));
        }
        for (name, values) in [("radius", radius), ("rmass", mass)] {
            let c = cstring(name)?;
            let mut data = values.to_vec();
            unsafe {
                self.lib.lammps_scatter_atoms(self.handle, c.as_ptr() as *mut _, 1, 1, data.as_mut_ptr() as *mut c_void)
            };
        }
        Ok(())
    }
}

impl Drop for Lammps {
    fn drop(&mut self) {
        unsafe { self.lib.lammps_close(self.handle) };
    }
}
