//! The MRDamper FMU's binary. Everything is in the `mrdamper` crate (`mrdamper::fmi`): its
//! `#[no_mangle]` `fmi2*` functions are this cdylib's exports. This crate only exists so that the
//! binary is linked with fat LTO (see Cargo.toml).

// Linked for its exports; nothing of it is used from Rust here.
extern crate mrdamper;
