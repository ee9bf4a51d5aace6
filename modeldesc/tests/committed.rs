//! The committed descriptions through the public API, as build.rs uses it: the FMI 2.0 one
//! passes against the real code, and its FMI 3.0 translation is the committed FMI 3.0 file.

use modeldesc::{names, Code, FMI3_MODEL_DESCRIPTION, MODEL_DESCRIPTION};

/// A file of the main package, whose root is this crate's parent directory.
fn read(path: &str) -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(path);
    std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()))
        // as build.rs: a checkout with CRLF line ends is not stale
        .replace("\r\n", "\n")
}

#[test]
fn the_committed_description_passes_and_translates_to_the_committed_fmi3_one() {
    let md = modeldesc::check(&read(MODEL_DESCRIPTION), Code::mrdamper())
        .unwrap_or_else(|p| panic!("{}", modeldesc::problems(MODEL_DESCRIPTION, &p)));
    let rust = modeldesc::generate_rust(&md);
    assert!(rust.contains(&format!(
        "pub static VARIABLES: [Variable; {}] = [",
        names::KNOWN.len()
    )));
    let fmi3 = modeldesc::generate_fmi3(&md)
        .unwrap_or_else(|p| panic!("{}", modeldesc::problems("FMI 3.0", &p)));
    let committed = read(FMI3_MODEL_DESCRIPTION);
    assert!(
        fmi3 == committed,
        "{FMI3_MODEL_DESCRIPTION} is stale: {}",
        modeldesc::first_difference(&committed, &fmi3)
    );
}

#[test]
fn the_problems_are_listed_under_their_heading() {
    assert_eq!(
        modeldesc::problems("x.xml is inconsistent", &["line 1: a".into(), "b".into()]),
        "x.xml is inconsistent (2 problem(s)):\n  - line 1: a\n  - b"
    );
}

#[test]
fn a_broken_committed_description_is_rejected() {
    // the real description with xdot's value reference taken by x, which comes first
    let text = read(MODEL_DESCRIPTION);
    let xdot = r#"name="xdot" valueReference="1""#;
    assert_eq!(
        text.matches(xdot).count(),
        1,
        "{xdot} once in {MODEL_DESCRIPTION}"
    );
    let broken = text.replacen(xdot, r#"name="xdot" valueReference="0""#, 1);
    let problems = modeldesc::check(&broken, Code::mrdamper()).unwrap_err();
    assert_eq!(problems.len(), 1, "{problems:#?}");
    assert!(
        problems[0]
            .ends_with(r#": variable 2 "xdot": valueReference 0 of type Real is also used by "x""#),
        "{problems:#?}"
    );
}
