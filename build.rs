//! Checks `modelDescription/modelDescription.xml` against the FMI 2.0 rules and against what the
//! code implements (`src/fmi/names.rs`), and generates `$OUT_DIR/model_description.rs` (GUID,
//! model identifier, one const per value reference, the variable table with start values and the
//! model structure) that `src/fmi/description.rs` includes. Any inconsistency fails the build
//! with a message naming the offending element. The checks and the generators are the
//! `modeldesc` crate (where they have unit tests); this script only reads, calls and writes.
//!
//! It also checks that the committed FMI 3.0 description is the one generated from the FMI 2.0
//! one (`MRDAMPER_BLESS=1` rewrites it), and writes the export list of the cdylib (a version
//! script on Linux, a symbol list on macOS, a `.def` file on Windows) so that it exports the FMI
//! functions and nothing else (dependencies may carry `#[no_mangle]` symbols of their own).

use std::path::{Path, PathBuf};

use modeldesc::{Code, FMI3_MODEL_DESCRIPTION, MODEL_DESCRIPTION};

fn main() {
    println!("cargo:rerun-if-changed={MODEL_DESCRIPTION}");
    println!("cargo:rerun-if-changed={FMI3_MODEL_DESCRIPTION}");
    println!("cargo:rerun-if-env-changed=MRDAMPER_BLESS");
    // Compiled into modeldesc, so cargo rebuilds this script when it changes; named anyway, as
    // the input it is.
    println!("cargo:rerun-if-changed=src/fmi/names.rs");
    println!("cargo:rerun-if-changed=build.rs");

    let text = std::fs::read_to_string(MODEL_DESCRIPTION)
        .unwrap_or_else(|e| fail(format!("cannot read {MODEL_DESCRIPTION}: {e}")));
    let md = modeldesc::check(&text, Code::mrdamper()).unwrap_or_else(|errors| {
        fail(modeldesc::problems(
            &format!("{MODEL_DESCRIPTION} is inconsistent"),
            &errors,
        ))
    });
    let out_dir = PathBuf::from(std::env::var_os("OUT_DIR").expect("OUT_DIR is set by cargo"));
    write(
        &out_dir.join("model_description.rs"),
        &modeldesc::generate_rust(&md),
    );
    // The FMI 3.0 description, generated from the same (checked) one: the committed copy must
    // be what it gives.
    let fmi3 = modeldesc::generate_fmi3(&md).unwrap_or_else(|errors| {
        fail(modeldesc::problems(
            &format!("{MODEL_DESCRIPTION} has no FMI 3.0 translation"),
            &errors,
        ))
    });
    check_committed_fmi3(&fmi3, &out_dir);
    // The cdylib exports the FMI functions and nothing else, on every platform (the same list
    // as packaging/cdylib's).
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let env = std::env::var("CARGO_CFG_TARGET_ENV").unwrap_or_default();
    match modeldesc::names::export_link_args(&os, &env, &out_dir, "mrdamper") {
        Ok(Some(arg)) => println!("cargo:rustc-cdylib-link-arg={arg}"),
        Ok(None) => {}
        Err(e) => fail(format!("cannot write the export list: {e}")),
    }
}

fn fail(message: String) -> ! {
    // cargo shows a build script's stderr when it fails.
    eprintln!("error: {message}");
    std::process::exit(1)
}

fn write(path: &Path, contents: &str) {
    std::fs::write(path, contents)
        .unwrap_or_else(|e| fail(format!("cannot write {}: {e}", path.display())));
}

/// Whether `MRDAMPER_BLESS` asks for the generated files to be written (as for docs/interface.md).
fn blessing() -> bool {
    std::env::var_os("MRDAMPER_BLESS").is_some_and(|v| !v.is_empty() && v != "0")
}

/// The committed FMI 3.0 description equal to `generated` (written with MRDAMPER_BLESS=1), or
/// the build fails naming both files, the first difference and the way to update.
fn check_committed_fmi3(generated: &str, out_dir: &Path) {
    let generated_copy = out_dir.join("fmi3-modelDescription.xml");
    write(&generated_copy, generated);
    // a checkout with CRLF line ends (git's autocrlf on Windows) is not stale
    let committed = std::fs::read_to_string(FMI3_MODEL_DESCRIPTION)
        .ok()
        .map(|c| c.replace("\r\n", "\n"));
    if committed.as_deref() == Some(generated) {
        return;
    }
    if blessing() {
        if let Some(dir) = Path::new(FMI3_MODEL_DESCRIPTION).parent() {
            std::fs::create_dir_all(dir)
                .unwrap_or_else(|e| fail(format!("cannot create {}: {e}", dir.display())));
        }
        write(Path::new(FMI3_MODEL_DESCRIPTION), generated);
        println!("cargo:warning=MRDAMPER_BLESS: wrote {FMI3_MODEL_DESCRIPTION} (commit it)");
        return;
    }
    let difference = match &committed {
        None => "it is missing".to_owned(),
        Some(c) => modeldesc::first_difference(c, generated),
    };
    fail(format!(
        "{FMI3_MODEL_DESCRIPTION} is stale: it is generated from {MODEL_DESCRIPTION} by build.rs \
         and differs from what build.rs generates now ({difference}).\n  \
         The generated text is {}.\n  \
         Update it with `MRDAMPER_BLESS=1 cargo build` and commit it (never edit it by hand).",
        generated_copy.display()
    ))
}
