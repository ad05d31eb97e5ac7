//! Build script of sedibridge: Rust bindings to LAMMPS's C library interface (library.h), loaded at run time
//! through libloading. (The C header of the bridge's own C ABI is the capi crate's.)

use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    let lammps_header = std::env::var("LAMMPS_LIBRARY_H").unwrap_or_else(|_| "/usr/include/lammps/library.h".into());
    println!("cargo:rerun-if-changed={lammps_header}");
    println!("cargo:rerun-if-env-changed=LAMMPS_LIBRARY_H");
    bindgen::Builder::default()
        .header(&lammps_header)
        .allowlist_function("lammps_(open_fortran|close|file|command|extract_global|extract_atom|extract_box|extract_compute|get_natoms|version|free|create_atoms|scatter_atoms)")
        .dynamic_library_name("LammpsLibrary")
        .dynamic_link_require_all(true)
        .generate()
        .unwrap_or_else(|e| panic!("bindgen could not read {lammps_header} (is liblammps-dev installed?): {e}"))
        .write_to_file(out.join("lammps_bindings.rs"))
        .expect("write lammps_bindings.rs");
}
