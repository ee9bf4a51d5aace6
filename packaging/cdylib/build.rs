//! The export list of the FMU's binary: the 34 FMI 2.0 functions and nothing else, on every
//! platform (a version script on Linux, `-exported_symbols_list` on macOS, a `.def` file on
//! Windows), from the one list the main package checks and tests (`src/fmi/names.rs`).

use std::path::PathBuf;

#[path = "../../src/fmi/names.rs"]
#[allow(dead_code)]
mod names;

fn main() {
    println!("cargo:rerun-if-changed=../../src/fmi/names.rs");
    println!("cargo:rerun-if-changed=build.rs");
    // the linkers of the Windows and macOS builds (packaging/build_fmu.py --platforms): a change
    // to one must relink the binary
    println!("cargo:rerun-if-changed=mingw-link");
    println!("cargo:rerun-if-changed=macho-link");
    let out_dir = PathBuf::from(std::env::var_os("OUT_DIR").expect("OUT_DIR is set by cargo"));
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let env = std::env::var("CARGO_CFG_TARGET_ENV").unwrap_or_default();
    match names::export_link_args(&os, &env, &out_dir, "mrdamper_fmu") {
        Ok(Some(arg)) => println!("cargo:rustc-cdylib-link-arg={arg}"),
        Ok(None) => println!(
            "cargo:warning=no export list for target_os {os}: the binary exports every \
             #[no_mangle] symbol of its dependencies"
        ),
        Err(e) => panic!("cannot write the export list: {e}"),
    }
}
