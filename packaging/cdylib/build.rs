//! On Linux, a linker version script so that the FMU's binary exports the 34 FMI 2.0
//! functions and nothing else (the list is the one the main package checks and tests:
//! `src/fmi/names.rs`).

use std::path::PathBuf;

#[path = "../../src/fmi/names.rs"]
#[allow(dead_code)]
mod names;

fn main() {
    println!("cargo:rerun-if-changed=../../src/fmi/names.rs");
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() != Ok("linux") {
        return;
    }
    let out_dir = PathBuf::from(std::env::var_os("OUT_DIR").expect("OUT_DIR is set by cargo"));
    let script = out_dir.join("exports.map");
    std::fs::write(&script, names::linker_version_script()).expect("write the version script");
    println!(
        "cargo:rustc-cdylib-link-arg=-Wl,--version-script={}",
        script.display()
    );
}
