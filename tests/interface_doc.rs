//! `docs/interface.md` is generated from the model description (the variable table the build
//! reads from `modelDescription/modelDescription.xml`), so that it cannot drift: this test
//! fails when the committed file differs from what the model description gives.
//! `MRDAMPER_BLESS=1 cargo test --test interface_doc` rewrites it.

use mrdamper::fmi::description::{
    Start, Variable, DEFAULT_START_TIME, DEFAULT_STEP_SIZE, DEFAULT_STOP_TIME, GUID,
    INITIAL_UNKNOWNS, MODEL_IDENTIFIER, MODEL_NAME, OUTPUTS, OUTPUT_PARAMETERS, VARIABLES,
};
use mrdamper::fmi::names::{Causality, Variability, CAPABILITIES, LOG_CATEGORIES};
use std::fmt::Write as _;

const PATH: &str = "docs/interface.md";

fn start(v: &Variable) -> String {
    match v.start {
        None => "–".into(),
        Some(Start::Real(x)) => format!("{x:?}"),
        Some(Start::Integer(i)) => i.to_string(),
        Some(Start::Boolean(b)) => b.to_string(),
    }
}

fn range(v: &Variable) -> String {
    match (v.min, v.max) {
        (None, None) => String::new(),
        (Some(a), None) => format!("≥ {a:?}"),
        (None, Some(b)) => format!("≤ {b:?}"),
        (Some(a), Some(b)) => format!("{a:?} … {b:?}"),
    }
}

fn unit(v: &Variable) -> &str {
    if v.unit.is_empty() {
        "–"
    } else {
        v.unit
    }
}

fn cell(text: &str) -> String {
    text.replace('|', "\\|").replace('\n', " ")
}

fn names(positions: &[usize]) -> String {
    if positions.is_empty() {
        "none".into()
    } else {
        positions
            .iter()
            .map(|&p| format!("`{}`", VARIABLES[p].name))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

fn generate() -> String {
    let mut o = String::new();
    let w = &mut o;
    let _ = writeln!(
        w,
        "# FMU interface: `{MODEL_NAME}.fmu` (FMI 2.0 Co-Simulation)\n\n\
         <!-- Generated from modelDescription/modelDescription.xml by tests/interface_doc.rs; \
         do not edit. Regenerate with: MRDAMPER_BLESS=1 cargo test --test interface_doc -->\n\n\
         modelIdentifier `{MODEL_IDENTIFIER}` (binary `binaries/linux64/{MODEL_IDENTIFIER}.so`), \
         GUID `{GUID}`. Default experiment: start {DEFAULT_START_TIME:?} s, stop \
         {DEFAULT_STOP_TIME:?} s, step {DEFAULT_STEP_SIZE:?} s. All values in SI units. The \
         equations are those of [docs/model.md](model.md).\n"
    );
    let sections: [(&str, Causality, &str); 3] = [
        (
            "Inputs",
            Causality::Input,
            "Set at communication points; inside a step x follows ẋ, and first-order input \
             derivatives are honoured (docs/model.md §4).",
        ),
        (
            "Outputs",
            Causality::Output,
            "The identifier outputs are those of the latest identifier sample; `F`, `F_hat_v0` \
             and `dF_hat_dv` are evaluated with the inputs as they stand (see the dependencies \
             below).",
        ),
        (
            "Parameters",
            Causality::Parameter,
            "Fixed parameters are set before `fmi2ExitInitializationMode`, tunable ones also \
             at communication points. Invalid values are refused with `fmi2Error` and a \
             message naming the parameter and its range.",
        ),
    ];
    for (title, causality, note) in sections {
        let _ = writeln!(w, "## {title}\n\n{note}\n");
        let _ = writeln!(
            w,
            "| name | type | variability | unit | start | range | value reference | description |"
        );
        let _ = writeln!(w, "|---|---|---|---|---|---|---|---|");
        for v in VARIABLES.iter().filter(|v| v.causality == causality) {
            let variability = match v.variability {
                Variability::Fixed => "fixed",
                Variability::Tunable => "tunable",
                Variability::Continuous => "continuous",
                Variability::Discrete => "discrete",
            };
            let _ = writeln!(
                w,
                "| `{}` | {} | {variability} | {} | {} | {} | {} | {} |",
                v.name,
                v.ty.xml_name(),
                unit(v),
                start(v),
                range(v),
                v.vr,
                cell(v.description)
            );
        }
        let _ = writeln!(w);
    }
    let _ = writeln!(
        w,
        "## Model structure\n\nDirect dependencies of the outputs on the inputs at a \
         communication point (`ModelStructure/Outputs`; outputs not listed depend on none):\n"
    );
    for u in OUTPUTS.iter().filter(|u| !u.dependencies.is_empty()) {
        let _ = writeln!(
            w,
            "- `{}`: {}",
            VARIABLES[u.position].name,
            names(u.dependencies)
        );
    }
    let _ = writeln!(
        w,
        "\nThe parameters they depend on directly at a communication point (listed in the FMI \
         3.0 `<Output>` dependencies after the inputs; FMI 2.0 has no place for them, the FMI \
         2.0 file gives them in its `<VendorAnnotations>`; outputs not listed depend on none):\n"
    );
    for (output, parameters) in OUTPUT_PARAMETERS {
        let _ = writeln!(w, "- `{}`: {}", VARIABLES[output].name, names(parameters));
    }
    let _ = writeln!(
        w,
        "\nIn initialization mode (`ModelStructure/InitialUnknowns`; outputs not listed depend \
         on none):\n"
    );
    for u in INITIAL_UNKNOWNS
        .iter()
        .filter(|u| !u.dependencies.is_empty())
    {
        let _ = writeln!(
            w,
            "- `{}`: {}",
            VARIABLES[u.position].name,
            names(u.dependencies)
        );
    }
    let _ = writeln!(w, "\n## Capabilities\n");
    for (attribute, value, _) in CAPABILITIES {
        let _ = writeln!(w, "- `{attribute}` = `{value}`");
    }
    let _ = writeln!(
        w,
        "\nEvery other FMI 2.0 common and Co-Simulation function is exported too; those not \
         supported answer `fmi2Error` with a message.\n\n## Log categories\n"
    );
    for c in LOG_CATEGORIES {
        let _ = writeln!(w, "- `{c}`");
    }
    o
}

#[test]
fn docs_interface_md_is_generated_from_the_model_description() {
    let path = format!("{}/{PATH}", env!("CARGO_MANIFEST_DIR"));
    let generated = generate();
    if std::env::var_os("MRDAMPER_BLESS").is_some_and(|v| v != "0") {
        std::fs::write(&path, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "{PATH} is stale: regenerate it with `MRDAMPER_BLESS=1 cargo test --test interface_doc`"
    );
    // and it documents every variable
    for v in VARIABLES.iter() {
        assert!(
            committed.contains(&format!("| `{}` |", v.name)),
            "{}",
            v.name
        );
    }
}
