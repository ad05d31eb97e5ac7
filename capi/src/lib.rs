//! The C ABI of sedibridge (libsedibridge.so): a thin layer over `Bridge` and `ForceTable`, for the solver and
//! `fix fluid/drag`.
//!
//! Every entry point returns a `SediStatus`; on failure the message is available from `sedi_last_error` (per
//! thread, valid until the next failure). No Rust panic crosses this boundary: a panic becomes
//! `SEDI_STATUS_INTERNAL_ERROR` with its message.
//!
//! # Safety
//! The contract of every entry point, stated once: a bridge handle `b` is null or one that `sedi_bridge_create`
//! returned and `sedi_bridge_destroy` has not freed; a force table is null or the one handed to the fix library
//! with its style; every other pointer is null or valid for the number of elements its documentation gives, and
//! strings are NUL-terminated. Null pointers are reported as usage errors, not dereferenced.
#![allow(clippy::missing_safety_doc)] // the contract above holds for every function

use sedibridge::closures::{CellFlow, FluidProperties, HeldForce};
use sedibridge::error::{BridgeError, Result};
use sedibridge::host::{FixApi, FixOptions, ForceTable};
use sedibridge::io::heap::Counting;
use sedibridge::io::timing::SediTimer;
use sedibridge::mesh::{Face, MeshGraph, PolyMesh, ProcessorFace, ProcessorPatch};
use sedibridge::step::{BoundaryPatch, Bridge, MeshDirection};
use std::cell::RefCell;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

/// Outcome of a call into the bridge.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SediStatus {
    Ok = 0,
    /// The case's input (dictionaries, LAMMPS script, particle data) is wrong; the message says where.
    InputError = 1,
    /// LAMMPS or the fix library could not be loaded or used.
    LammpsError = 2,
    /// The API was called out of order or with inconsistent sizes (a bug in the caller).
    UsageError = 3,
    /// Writing results failed.
    IoError = 4,
    /// A bug in sedibridge (a caught panic).
    InternalError = 5,
    /// A computation failed its own check (the averaging did not converge, momentum was not conserved, a count
    /// is off): the run's state or its numerics are wrong, not the call.
    NumericalError = 6,
}

/// The bridge's heap is counted (see `sedi_bridge_heap`).
#[global_allocator]
static HEAP: Counting = Counting;

/// Opaque handle of one solver process's bridge.
pub struct SediBridge(Bridge);

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn set_last_error(msg: String) {
    let c = CString::new(msg.replace('\0', " ")).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = c);
}

fn status_of(e: &BridgeError) -> SediStatus {
    match e {
        BridgeError::Dictionary { .. }
        | BridgeError::File { .. }
        | BridgeError::LammpsInput { .. }
        | BridgeError::Particle { .. } => SediStatus::InputError,
        BridgeError::Lammps(_) => SediStatus::LammpsError,
        BridgeError::Usage(_) => SediStatus::UsageError,
        BridgeError::Numerical(_) => SediStatus::NumericalError,
        BridgeError::Io { .. } | BridgeError::Hdf5 { .. } => SediStatus::IoError,
    }
}

/// Run `f`, turning errors and panics into a status and a message.
fn guard(f: impl FnOnce() -> Result<()>) -> SediStatus {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => SediStatus::Ok,
        Ok(Err(e)) => {
            set_last_error(e.to_string());
            status_of(&e)
        }
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            set_last_error(format!("internal error in sedibridge (please report): {what}"));
            SediStatus::InternalError
        }
    }
}

unsafe fn text<'a>(p: *const c_char, what: &str) -> Result<&'a str> {
    if p.is_null() {
        return Err(BridgeError::usage(format!("{what} is a null pointer")));
    }
    CStr::from_ptr(p).to_str().map_err(|_| BridgeError::usage(format!("{what} is not UTF-8")))
}

unsafe fn bridge<'a>(b: *mut SediBridge) -> Result<&'a mut Bridge> {
    b.as_mut().map(|b| &mut b.0).ok_or_else(|| BridgeError::usage("the bridge handle is null"))
}

unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Result<&'a [T]> {
    if n == 0 {
        return Ok(&[]);
    }
    if p.is_null() {
        return Err(BridgeError::usage(format!("{what} is a null pointer")));
    }
    Ok(std::slice::from_raw_parts(p, n))
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Result<&'a mut [T]> {
    if n == 0 {
        return Ok(&mut []);
    }
    if p.is_null() {
        return Err(BridgeError::usage(format!("{what} is a null pointer")));
    }
    Ok(std::slice::from_raw_parts_mut(p, n))
}

/// A mesh index from C (cell, point): non-negative.
fn index(v: i32, what: &str) -> Result<u32> {
    u32::try_from(v).map_err(|_| BridgeError::usage(format!("mesh: {what} is {v}")))
}

fn count(n: i32, what: &str) -> Result<usize> {
    usize::try_from(n).map_err(|_| BridgeError::usage(format!("{what} is negative ({n})")))
}

/// The message of the last failed call on this thread (empty if none failed).
#[no_mangle]
pub extern "C" fn sedi_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// Create the bridge of the case folder `case_dir`. Initialises MPI if the caller has not (serial solver runs)
/// and then finalises it in `sedi_bridge_destroy`.
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_create(case_dir: *const c_char, out: *mut *mut SediBridge) -> SediStatus {
    guard(|| {
        if out.is_null() {
            return Err(BridgeError::usage("sedi_bridge_create: out is a null pointer"));
        }
        let dir = text(case_dir, "case_dir")?;
        *out = Box::into_raw(Box::new(SediBridge(Bridge::new(Path::new(dir), &FIX_API)?)));
        Ok(())
    })
}

/// Set one entry of `constant/cloudProperties` from its text (the entry's tokens separated by blanks).
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_set_entry(
    b: *mut SediBridge,
    keyword: *const c_char,
    value: *const c_char,
) -> SediStatus {
    guard(|| {
        let (k, v) = (text(keyword, "keyword")?, text(value, "value")?);
        bridge(b)?.set_entry(k, v)
    })
}

/// Set the fluid's density `rho` (kg/m^3) and kinematic viscosity `nu` (m^2/s).
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_set_fluid(b: *mut SediBridge, rho: f64, nu: f64) -> SediStatus {
    guard(|| {
        let fluid = FluidProperties::new(rho, nu)?;
        bridge(b)?.set_fluid(fluid);
        Ok(())
    })
}

/// The drive's acceleration a = −grad(p_drive)/rho_f (m/s^2, three components) for the next coupling step.
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_set_drive_acceleration(b: *mut SediBridge, a: *const f64) -> SediStatus {
    guard(|| {
        let a = slice(a, 3, "a")?;
        bridge(b)?.set_drive_acceleration([a[0], a[1], a[2]])
    })
}

/// What the fluid mesh is in each direction (x, y, z), the same on every rank: 0 bounded, 1 periodic (cyclic
/// patches), 2 empty (a 2-D mesh); checked against LAMMPS's box at the start.
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_set_periodic(b: *mut SediBridge, periodic: *const i32) -> SediStatus {
    guard(|| {
        let p = slice(periodic, 3, "periodic")?;
        let kind = |v: i32| match v {
            0 => Ok(MeshDirection::Bounded),
            1 => Ok(MeshDirection::Periodic),
            2 => Ok(MeshDirection::Empty),
            other => Err(BridgeError::usage(format!("periodic: {other} is not 0, 1 or 2"))),
        };
        bridge(b)?.set_periodic([kind(p[0])?, kind(p[1])?, kind(p[2])?]);
        Ok(())
    })
}

/// Hand over this rank's mesh as a graph: `n_cells` cells with their volumes (m^3) and centres (3 n_cells, m);
/// `n_faces` faces between two cells of this rank (internal faces and cyclic pairs) with their two cells,
/// coefficient |S_f|/|d| (m) and unit normal from the first to the second cell (3 n_faces); `n_proc` processor
/// faces with the neighbour's rank, this rank's cell, the coefficient and the outward unit normal, grouped by
/// patch in the order both ranks list them. Walls are zero-flux and are not listed.
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_set_mesh(
    b: *mut SediBridge,
    n_cells: i32,
    volumes: *const f64,
    centres: *const f64,
    n_faces: i32,
    owners: *const i32,
    neighbours: *const i32,
    coeffs: *const f64,
    normals: *const f64,
    n_proc: i32,
    proc_ranks: *const i32,
    proc_cells: *const i32,
    proc_coeffs: *const f64,
    proc_normals: *const f64,
) -> SediStatus {
    guard(|| {
        let nc = count(n_cells, "n_cells")?;
        let nf = count(n_faces, "n_faces")?;
        let np = count(n_proc, "n_proc")?;
        let volumes = slice(volumes, nc, "volumes")?.to_vec();
        let centres = slice(centres as *const [f64; 3], nc, "centres")?.to_vec();
        let (own, nei) = (slice(owners, nf, "owners")?, slice(neighbours, nf, "neighbours")?);
        let (coeff, normal) = (slice(coeffs, nf, "coeffs")?, slice(normals as *const [f64; 3], nf, "normals")?);
        let mut faces = Vec::with_capacity(nf);
        for k in 0..nf {
            faces.push(Face {
                owner: index(own[k], &format!("the owner of face {k}"))?,
                neighbour: index(nei[k], &format!("the neighbour of face {k}"))?,
                coeff: coeff[k],
                normal: normal[k],
            });
        }
        let ranks = slice(proc_ranks, np, "proc_ranks")?;
        let (pc, pk) = (slice(proc_cells, np, "proc_cells")?, slice(proc_coeffs, np, "proc_coeffs")?);
        let pn = slice(proc_normals as *const [f64; 3], np, "proc_normals")?;
        let mut patches: Vec<ProcessorPatch> = Vec::new();
        for k in 0..np {
            let face = ProcessorFace {
                cell: index(pc[k], &format!("the cell of processor face {k}"))?,
                coeff: pk[k],
                normal: pn[k],
            };
            match patches.last_mut().filter(|p| p.neighbour_rank == ranks[k]) {
                Some(p) => p.faces.push(face),
                None => patches.push(ProcessorPatch { neighbour_rank: ranks[k], faces: vec![face] }),
            }
        }
        let mesh = MeshGraph::new(volumes, centres, faces, patches)?;
        bridge(b)?.set_mesh(mesh);
        Ok(())
    })
}

/// Hand over one of this rank's boundary patches (not cyclic, processor or empty; for `outletPatches`): its name and
/// the local cell of each of its `n_faces` faces.
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_add_patch(
    b: *mut SediBridge,
    name: *const c_char,
    n_faces: i32,
    cells: *const i32,
) -> SediStatus {
    guard(|| {
        let name = text(name, "name")?.to_string();
        let n = count(n_faces, "n_faces")?;
        let cells = slice(cells, n, "cells")?
            .iter()
            .enumerate()
            .map(|(k, &c)| index(c, &format!("the cell of face {k} of patch {name}")))
            .collect::<Result<Vec<u32>>>()?;
        bridge(b)?.add_boundary_patch(BoundaryPatch { name, cells });
        Ok(())
    })
}

/// Open LAMMPS, run the case's input script and check it against the CFD step `dt_cfd` (s). `start_time` is the
/// name of the solver's start time folder.
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_start(b: *mut SediBridge, dt_cfd: f64, start_time: *const c_char) -> SediStatus {
    guard(|| {
        let t = text(start_time, "start_time")?;
        bridge(b)?.start(dt_cfd, t)
    })
}

/// The number of DEM sub-steps per CFD step.
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_substeps(b: *mut SediBridge, out: *mut u64) -> SediStatus {
    guard(|| {
        let m = bridge(b)?.substeps()?;
        *out.as_mut().ok_or_else(|| BridgeError::usage("out is a null pointer"))? = m;
        Ok(())
    })
}

/// Take `dt_cfd` (s) as the CFD step from now on and re-derive the DEM sub-steps per CFD step (call it before every
/// step: the step may have been adjusted or edited). An error if it is not a whole number of DEM steps.
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_set_time_step(b: *mut SediBridge, dt_cfd: f64) -> SediStatus {
    guard(|| bridge(b)?.set_time_step(dt_cfd))
}

/// The CFD step (s) to take under `adjustTimeStep`, into `out`: the most whole DEM steps within `dt_wanted` (s), at
/// least one, at time `time` (s); with `write_interval` > 0 (s; writeControl adjustableRunTime, from `start_time`,
/// s) the steps before each write time share its DEM steps evenly so that one ends on it. `dt_wanted` itself
/// without LAMMPS.
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_adjusted_time_step(
    b: *mut SediBridge,
    dt_wanted: f64,
    time: f64,
    start_time: f64,
    write_interval: f64,
    out: *mut f64,
) -> SediStatus {
    guard(|| {
        let write = (write_interval > 0.0).then_some((start_time, write_interval));
        let dt = bridge(b)?.adjusted_time_step(dt_wanted, time, write)?;
        *out.as_mut().ok_or_else(|| BridgeError::usage("out is a null pointer"))? = dt;
        Ok(())
    })
}

/// One coupling step at time `time` (s), given this rank's cell fields (n_cells each): the fluid velocity `u`
/// (3 per cell, m/s), its gradient `grad_u` (9 per cell, OpenFOAM's order: d U_j / d x_i at 3 i + j, 1/s), the
/// gradient of the solved pressure `grad_p` (3 per cell, Pa/m) and the fluid's material acceleration `ddt_u`
/// (3 per cell, m/s^2), and the turbulence model's `k` (m^2/s^2) and `epsilon` (m^2/s^3), one per cell, zero for a
/// laminar fluid (the eddies of `turbulentDispersion`). The bridge routes the particles to the ranks holding their
/// cells, averages them onto the mesh and computes their forces; on return `force_density` (3 n_cells) holds their drag's reaction on the fluid
/// (N/m^3) and `fix fluid/drag` has the new forces. Collective.
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_couple(
    b: *mut SediBridge,
    time: f64,
    n_cells: i32,
    u: *const f64,
    grad_u: *const f64,
    grad_p: *const f64,
    ddt_u: *const f64,
    k: *const f64,
    epsilon: *const f64,
    force_density: *mut f64,
) -> SediStatus {
    guard(|| {
        let nc = count(n_cells, "n_cells")?;
        let flow = CellFlow {
            u: slice(u as *const [f64; 3], nc, "u")?,
            grad_u: slice(grad_u as *const [[f64; 3]; 3], nc, "grad_u")?,
            grad_p: slice(grad_p as *const [f64; 3], nc, "grad_p")?,
            ddt_u: slice(ddt_u as *const [f64; 3], nc, "ddt_u")?,
            k: slice(k, nc, "k")?,
            epsilon: slice(epsilon, nc, "epsilon")?,
        };
        let f = slice_mut(force_density as *mut [f64; 3], nc, "force_density")?;
        bridge(b)?.couple(time, &flow, f)
    })
}

/// After the fluid step, the gradient of the pressure it solved for, `grad_p` (3 per cell, n_cells, Pa/m): with
/// `particlePressureGradTheta` theta above 0 the bridge adds theta times the particles' pressure-gradient force of
/// it to the step's forces and hands them to `fix fluid/drag`; otherwise it has done so in `sedi_bridge_couple`
/// and nothing happens. Collective.
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_pressure_force(
    b: *mut SediBridge,
    n_cells: i32,
    grad_p: *const f64,
) -> SediStatus {
    guard(|| {
        let nc = count(n_cells, "n_cells")?;
        bridge(b)?.pressure_force(slice(grad_p as *const [f64; 3], nc, "grad_p")?)
    })
}

/// Hand over this rank's cells as polyhedra, for locating the particles: `n_points` points (3 each, m), `n_faces`
/// faces, face k's vertices at `face_vertices[face_offsets[k]..face_offsets[k + 1]]` (ordered so that the normal
/// points out of the owner), its owner cell and its neighbour cell (−1 on a boundary, processor faces included).
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_set_polymesh(
    b: *mut SediBridge,
    n_points: i32,
    points: *const f64,
    n_faces: i32,
    face_offsets: *const i32,
    face_vertices: *const i32,
    owners: *const i32,
    neighbours: *const i32,
) -> SediStatus {
    guard(|| {
        let np = count(n_points, "n_points")?;
        let nf = count(n_faces, "n_faces")?;
        let offsets = slice(face_offsets, nf + 1, "face_offsets")?;
        let total = count(offsets[nf], "face_offsets[n_faces]")?;
        let vertices = slice(face_vertices, total, "face_vertices")?;
        let mut faces = Vec::with_capacity(nf);
        for k in 0..nf {
            let (a, z) = (count(offsets[k], "face_offsets")?, count(offsets[k + 1], "face_offsets")?);
            if a > z || z > total {
                return Err(BridgeError::usage(format!("mesh: face {k} has offsets {a}..{z}")));
            }
            faces.push(vertices[a..z].iter().map(|&v| index(v, "a face vertex")).collect::<Result<Vec<u32>>>()?);
        }
        let owner =
            slice(owners, nf, "owners")?.iter().map(|&o| index(o, "a face owner")).collect::<Result<Vec<u32>>>()?;
        let mesh = PolyMesh {
            points: slice(points as *const [f64; 3], np, "points")?.to_vec(),
            faces,
            owner,
            neighbour: slice(neighbours, nf, "neighbours")?.to_vec(),
        };
        bridge(b)?.set_polymesh(&mesh)
    })
}

/// The particle phase as cell fields (see `Bridge::cell_fields`): from the fluid velocity `u` (3 n_cells, m/s),
/// the solid fraction `eps_s` (n_cells), solid velocity `u_s` (3 n_cells, m/s), drag coefficient `k_d`
/// (n_cells, 1/s) and drag velocity `u_d` (3 n_cells, m/s): the fluid gets −k_d (U − u_d).
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_cell_fields(
    b: *mut SediBridge,
    n_cells: i32,
    u: *const f64,
    eps_s: *mut f64,
    u_s: *mut f64,
    k_d: *mut f64,
    u_d: *mut f64,
) -> SediStatus {
    guard(|| {
        let n = count(n_cells, "n_cells")?;
        let u = slice(u as *const [f64; 3], n, "u")?;
        let eps_s = slice_mut(eps_s, n, "eps_s")?;
        let u_s = slice_mut(u_s as *mut [f64; 3], n, "u_s")?;
        let k_d = slice_mut(k_d, n, "k_d")?;
        let u_d = slice_mut(u_d as *mut [f64; 3], n, "u_d")?;
        bridge(b)?.cell_fields(u, eps_s, u_s, k_d, u_d)
    })
}

/// Add `seconds` of wall time spent by the solver on `part` (the fluid, or the cell location).
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_add_time(b: *mut SediBridge, part: SediTimer, seconds: f64) -> SediStatus {
    guard(|| {
        bridge(b)?.add_time(part, seconds);
        Ok(())
    })
}

/// The cumulative wall seconds per part (7 values, in the order of `SediTimer`), the slowest rank's; also written
/// to postProcessing/timing at simulated time `time`. Collective: every rank calls it.
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_timing(b: *mut SediBridge, time: f64, seconds: *mut f64) -> SediStatus {
    guard(|| {
        let out = slice_mut(seconds, 7, "seconds")?;
        let t = bridge(b)?.timing(time)?;
        out.copy_from_slice(&t.seconds);
        Ok(())
    })
}

/// The bridge's own heap (2 values, see `Bridge::heap`): the most any rank's has held, and the most per grain
/// coupled on a rank (bytes). Collective.
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_heap(b: *mut SediBridge, bytes: *mut f64) -> SediStatus {
    guard(|| {
        let out = slice_mut(bytes, 2, "bytes")?;
        out.copy_from_slice(&bridge(b)?.heap());
        Ok(())
    })
}

/// At a write time (collective): LAMMPS's restart and the snapshot (see `Bridge::write`), at simulated time
/// `time` whose folder the solver names `time_name`, with the fluid velocity `u` (3 n_cells, m/s) and kinematic
/// pressure `p` (n_cells, m^2/s^2) of this rank's cells; `purge_write` is the controlDict's `purgeWrite` (0: keep
/// every LAMMPS restart; N: only those of the N latest write times of this run, as OpenFOAM keeps its time folders).
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_write(
    b: *mut SediBridge,
    time: f64,
    time_name: *const c_char,
    n_cells: i32,
    u: *const f64,
    p: *const f64,
    purge_write: i32,
) -> SediStatus {
    guard(|| {
        let name = text(time_name, "time_name")?;
        let n = count(n_cells, "n_cells")?;
        let u = slice(u as *const [f64; 3], n, "u")?;
        let p = slice(p, n, "p")?;
        let purge = count(purge_write, "purge_write")?;
        bridge(b)?.write(time, name, u, p, purge)
    })
}

/// Run LAMMPS over the sub-steps of one CFD step; `write_time` is true when the step ends on a write time or the run
/// (LAMMPS's output of the run is then shown, under `lammpsOutput writeTimes`).
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_evolve(b: *mut SediBridge, write_time: bool) -> SediStatus {
    guard(|| bridge(b)?.evolve(write_time))
}

/// Close LAMMPS, free the bridge, and finalise MPI if the bridge initialised it.
#[no_mangle]
pub unsafe extern "C" fn sedi_bridge_destroy(b: *mut SediBridge) -> SediStatus {
    guard(|| {
        if !b.is_null() {
            drop(Box::from_raw(b));
        }
        Ok(())
    })
}

unsafe fn table<'a>(ctx: *const ForceTable) -> Result<&'a ForceTable> {
    ctx.as_ref().ok_or_else(|| BridgeError::usage("fix fluid/drag has no bridge"))
}

/// Called by each `fix fluid/drag` instance when it is created.
unsafe extern "C" fn fix_attach(ctx: *const ForceTable) -> i32 {
    guard_status(|| {
        table(ctx)?.attach();
        Ok(())
    })
}

/// Called by each `fix fluid/drag` instance when it is destroyed.
unsafe extern "C" fn fix_detach(ctx: *const ForceTable) -> i32 {
    guard_status(|| {
        table(ctx)?.detach();
        Ok(())
    })
}

/// The generation of the published forces: it changes once per CFD step.
unsafe extern "C" fn fix_generation(ctx: *const ForceTable, out: *mut u64) -> i32 {
    guard_status(|| {
        let g = table(ctx)?.generation();
        *out.as_mut().ok_or_else(|| BridgeError::usage("out is a null pointer"))? = g;
        Ok(())
    })
}

/// What the fix holds for the atoms `tags` (n of them) over this CFD step, written to `held` (n records); with
/// `known` (n entries, or null) the tags the bridge did not couple get a zero record and 0 there.
unsafe extern "C" fn fix_forces(
    ctx: *const ForceTable,
    n: i32,
    tags: *const i32,
    held: *mut HeldForce,
    known: *mut i32,
) -> i32 {
    guard_status(|| {
        let n = count(n, "n")?;
        let tags = slice(tags, n, "tags")?;
        let out = slice_mut(held, n, "held")?;
        let known = if known.is_null() { None } else { Some(slice_mut(known, n, "known")?) };
        table(ctx)?.lookup(tags, out, known)
    })
}

/// A fix gives its options (see `FixApi::set_options`).
unsafe extern "C" fn fix_set_options(ctx: *const ForceTable, rhof: f64, cvm: f64, substep: i32) -> i32 {
    guard_status(|| {
        table(ctx)?.set_fix_options(FixOptions {
            carrier_density: (rhof > 0.0).then_some(rhof),
            added_mass_coefficient: cvm,
            holds_drag: substep == 0,
        });
        Ok(())
    })
}

/// What `fix fluid/drag` calls, handed to it at registration (see `FixApi`).
static FIX_API: FixApi = FixApi {
    attach: fix_attach,
    detach: fix_detach,
    generation: fix_generation,
    forces: fix_forces,
    set_options: fix_set_options,
    last_error: sedi_last_error,
};

/// A fix call's status as the C enum's value.
fn guard_status(f: impl FnOnce() -> Result<()>) -> i32 {
    guard(f) as i32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_and_panics_become_statuses_with_messages() {
        let s = guard(|| Err(BridgeError::usage("wrong order")));
        assert_eq!(s, SediStatus::UsageError);
        let msg = unsafe { CStr::from_ptr(sedi_last_error()) }.to_str().unwrap().to_string();
        assert_eq!(msg, "wrong order");
        let s = guard(|| panic!("boom"));
        assert_eq!(s, SediStatus::InternalError);
        let msg = unsafe { CStr::from_ptr(sedi_last_error()) }.to_str().unwrap().to_string();
        assert!(msg.contains("boom"), "{msg}");
    }

    #[test]
    fn null_handles_are_usage_errors() {
        assert_eq!(unsafe { sedi_bridge_evolve(std::ptr::null_mut(), false) }, SediStatus::UsageError);
        let mut g = 0u64;
        assert_eq!(unsafe { (FIX_API.generation)(std::ptr::null(), &mut g) }, SediStatus::UsageError as i32);
    }
}
