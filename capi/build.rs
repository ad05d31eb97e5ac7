//! Build script of the C ABI: the C header `sedibridge.h`, generated from the Rust sources by cbindgen into
//! `<workspace>/build/include` (or `$SEDIBRIDGE_INCLUDE_DIR`), never edited by hand; and the library's soname.

use std::path::PathBuf;

fn main() {
    // The soname lets the fix library, which links to libsedibridge.so, resolve to the copy already loaded.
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
    println!("cargo:rerun-if-changed=src/lib.rs");
    println!("cargo:rerun-if-changed=cbindgen.toml");
    // The types of the ABI that live in the library itself.
    for types in ["closures/grain_forces.rs", "io/timing.rs", "host/fix_link.rs"] {
        println!("cargo:rerun-if-changed=../bridge/src/{types}");
    }
}
