//! Build script of sedibridge:
//! - Rust bindings to LAMMPS's C library interface (library.h), loaded at run time through libloading;
//! - the C header `sedibridge.h` of the bridge's own C ABI, generated from the Rust sources by cbindgen into
//!   `<workspace>/build/include` (or `$SEDIBRIDGE_INCLUDE_DIR`), never edited by hand.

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

    // The soname lets the fix library, which links to sedibridge, resolve to the copy already loaded.
    println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libsedibridge.so");

    let crate_dir = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap());
    println!("cargo:rerun-if-env-changed=SEDIBRIDGE_INCLUDE_DIR");
    let include_dir = std::env::var("SEDIBRIDGE_INCLUDE_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|_| crate_dir.join("../build/include"));
    std::fs::create_dir_all(&include_dir).expect("create the include folder");
    let config = cbindgen::Config::from_file(crate_dir.join("cbindgen.toml")).expect("read cbindgen.toml");
    cbindgen::Builder::new()
        .with_crate(&crate_dir)
        .with_config(config)
        .generate()
        .expect("cbindgen: generate sedibridge.h")
        .write_to_file(include_dir.join("sedibridge.h"));
    println!("cargo:rerun-if-changed=src/ffi.rs");
    println!("cargo:rerun-if-changed=cbindgen.toml");
}
