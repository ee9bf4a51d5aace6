//! The FMI 3.0 model description, generated from the checked FMI 2.0 description (the one
//! source), deterministically: the build compares it with the committed
//! `modelDescription/fmi3/modelDescription.xml` and fails while they differ
//! (`MRDAMPER_BLESS=1` writes the committed file instead).

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::check::{ModelDescription, RawElement};
use crate::names::{Causality, VarType};
use crate::MODEL_DESCRIPTION;

/// The independent variable that FMI 3.0 requires ("exactly one variable of an FMU must be
/// defined as independent", a floating-point variable without start); FMI 2.0 needs none and
/// the FMI 2.0 description declares none. Its value reference is free in the FMI 2.0
/// description (checked below) and the FMI 3.0 code answers `fmi3GetFloat64` for it with the
/// FMU's time. (The code's side of this would belong in src/fmi/names.rs.)
pub(crate) const FMI3_TIME_NAME: &str = "time";
pub(crate) const FMI3_TIME_VR: u32 = 999;
const FMI3_TIME_DESCRIPTION: &str = "Simulation time (the independent variable)";

/// Where the value of an FMI 3.0 `<CoSimulation>` attribute comes from.
enum Capability {
    /// The value [`Code::capabilities`](crate::Code::capabilities) requires of this FMI 2.0
    /// attribute.
    Fmi2(&'static str),
    /// An FMI 3.0 capability without an FMI 2.0 counterpart, with the value true to the code.
    Fmi3Only(&'static str),
}

/// The FMI 3.0 `<CoSimulation>` attributes, in the XSD's order (the common capability flags
/// of fmi3InterfaceType, then those of fmi3CoSimulation). Not declared: `fixedInternalStepSize`
/// (the plant integrator controls its own steps) and `recommendedIntermediateInputSmoothness`
/// (no intermediate update).
const FMI3_CAPABILITIES: [(&str, Capability); 15] = [
    ("modelIdentifier", Capability::Fmi2("modelIdentifier")),
    ("needsExecutionTool", Capability::Fmi2("needsExecutionTool")),
    (
        "canBeInstantiatedOnlyOncePerProcess",
        Capability::Fmi2("canBeInstantiatedOnlyOncePerProcess"),
    ),
    (
        "canGetAndSetFMUState",
        Capability::Fmi2("canGetAndSetFMUstate"),
    ),
    (
        "canSerializeFMUState",
        Capability::Fmi2("canSerializeFMUstate"),
    ),
    (
        "providesDirectionalDerivatives",
        Capability::Fmi2("providesDirectionalDerivative"),
    ),
    ("providesAdjointDerivatives", Capability::Fmi3Only("false")),
    (
        "providesPerElementDependencies",
        Capability::Fmi3Only("false"),
    ),
    (
        "canHandleVariableCommunicationStepSize",
        Capability::Fmi2("canHandleVariableCommunicationStepSize"),
    ),
    (
        "maxOutputDerivativeOrder",
        Capability::Fmi2("maxOutputDerivativeOrder"),
    ),
    ("providesIntermediateUpdate", Capability::Fmi3Only("false")),
    ("mightReturnEarlyFromDoStep", Capability::Fmi3Only("false")),
    (
        "canReturnEarlyAfterIntermediateUpdate",
        Capability::Fmi3Only("false"),
    ),
    ("hasEventMode", Capability::Fmi3Only("false")),
    (
        "providesEvaluateDiscreteStates",
        Capability::Fmi3Only("false"),
    ),
];

/// The FMI 2.0 `<CoSimulation>` attributes of `names::CAPABILITIES` that FMI 3.0 does not have,
/// and why (named in the generated file's header).
const FMI2_ONLY_CAPABILITIES: [(&str, &str); 3] = [
    (
        "canInterpolateInputs",
        "FMI 3.0 has no input derivatives (no fmi3SetRealInputDerivatives): inputs are held over a step, x follows xdot",
    ),
    (
        "canRunAsynchronuously",
        "asynchronous stepping is gone from FMI 3.0",
    ),
    (
        "canNotUseMemoryManagementFunctions",
        "FMI 3.0 has no memory-management callbacks",
    ),
];

/// FMI 2.0 wording in descriptions and comments, with its FMI 3.0 counterpart. After these
/// replacements no text carried over may still read as FMI 2.0 ([`FMI2_WORDING`]).
const FMI3_WORDING: [(&str, &str); 2] = [
    ("fmi2SetupExperiment", "fmi3EnterInitializationMode"),
    ("; input derivatives of order 1", ""),
];

/// Text that must not reach the FMI 3.0 description (matched without regard to case).
const FMI2_WORDING: [&str; 3] = ["fmi2", "input derivative", "scalarvariable"];

/// The FMI 3.0 element of an FMI 2.0 type.
fn fmi3_type(ty: VarType) -> &'static str {
    match ty {
        VarType::Real => "Float64",
        VarType::Integer => "Int32",
        VarType::Boolean => "Boolean",
    }
}

/// `initial`, written out (FMI 3.0 table "Definition of initial"): an input or a parameter is
/// initialized with its start (exact), an output is computed by the FMU (calculated).
fn fmi3_initial(causality: Causality) -> &'static str {
    match causality {
        Causality::Input | Causality::Parameter => "exact",
        Causality::Output => "calculated",
    }
}

/// `text` escaped for an attribute value in double quotes.
fn xml_attribute(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            '\t' => out.push_str("&#9;"),
            c => out.push(c),
        }
    }
    out
}

fn xml_attributes<'a>(attributes: impl IntoIterator<Item = (&'a str, &'a str)>) -> String {
    attributes
        .into_iter()
        .map(|(name, value)| format!(" {name}=\"{}\"", xml_attribute(value)))
        .collect()
}

/// The FMI 3.0 text being generated, and the problems found on the way.
struct Fmi3Writer {
    text: String,
    errors: Vec<String>,
}

impl Fmi3Writer {
    fn line(&mut self, indent: usize, line: &str) {
        let _ = writeln!(self.text, "{:indent$}{line}", "", indent = indent);
    }

    /// An XML comment, `text` checked to be one (no "--", no trailing "-").
    fn comment(&mut self, indent: usize, text: &str) {
        if text.contains("--") || text.ends_with('-') {
            self.errors.push(format!(
                "the comment {text:?} cannot be written as an XML comment (\"--\")"
            ));
        }
        self.line(indent, &format!("<!-- {text} -->"));
    }

    /// A description or comment of the FMI 2.0 file (`what`) in FMI 3.0 wording.
    fn wording(&mut self, what: &str, text: &str) -> String {
        let mut text = text.to_owned();
        for (fmi2, fmi3) in FMI3_WORDING {
            text = text.replace(fmi2, fmi3);
        }
        let lower = text.to_lowercase();
        for word in FMI2_WORDING {
            if lower.contains(word) {
                self.errors.push(format!(
                    "{what} reads as FMI 2.0 ({word:?}) in the FMI 3.0 description: {text:?}; \
                     give its FMI 3.0 wording in FMI3_WORDING (modeldesc/src/fmi3.rs)"
                ));
            }
        }
        text
    }

    fn raw_element(&mut self, indent: usize, element: &RawElement) {
        let open = format!(
            "<{}{}",
            element.name,
            xml_attributes(
                element
                    .attributes
                    .iter()
                    .map(|(n, v)| (n.as_str(), v.as_str()))
            )
        );
        if element.children.is_empty() {
            self.line(indent, &format!("{open}/>"));
        } else {
            self.line(indent, &format!("{open}>"));
            for child in &element.children {
                self.raw_element(indent + 2, child);
            }
            self.line(indent, &format!("</{}>", element.name));
        }
    }
}

/// Value references as ranges: "0-3, 10-24, 300".
fn vr_ranges(mut vrs: Vec<u32>) -> String {
    vrs.sort_unstable();
    let mut ranges: Vec<(u32, u32)> = Vec::new();
    for vr in vrs {
        match ranges.last_mut() {
            Some((_, hi)) if *hi + 1 == vr => *hi = vr,
            _ => ranges.push((vr, vr)),
        }
    }
    ranges
        .iter()
        .map(|&(lo, hi)| {
            if lo == hi {
                lo.to_string()
            } else {
                format!("{lo}-{hi}")
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The FMI 3.0 model description of the checked FMI 2.0 description `md`, or the problems that
/// keep it from being one.
pub fn generate_fmi3(md: &ModelDescription) -> Result<String, Vec<String>> {
    let mut w = Fmi3Writer {
        text: String::new(),
        errors: Vec::new(),
    };
    fmi3_check(md, &mut w.errors);
    fmi3_header(md, &mut w);
    fmi3_root(md, &mut w);
    fmi3_cosimulation(md, &mut w);
    w.text.push('\n');
    w.raw_element(2, &md.unit_definitions);
    w.text.push('\n');
    // as in FMI 2.0, the descriptions in FMI 3.0 wording
    let mut categories = md.log_categories_element.clone();
    for category in &mut categories.children {
        for (name, value) in &mut category.attributes {
            if name == "description" {
                *value = w.wording(&format!("the description of log category {value:?}"), value);
            }
        }
    }
    w.raw_element(2, &categories);
    w.text.push('\n');
    w.raw_element(2, &md.default_experiment);
    w.text.push('\n');
    fmi3_variables(md, &mut w);
    w.text.push('\n');
    fmi3_structure(md, &mut w);
    w.text.push('\n');
    w.line(0, "</fmiModelDescription>");
    if w.errors.is_empty() {
        Ok(w.text)
    } else {
        Err(w.errors)
    }
}

/// What FMI 3.0 requires beyond FMI 2.0's checks: one value-reference space for all types, a
/// free name and value reference for the independent variable and a unit for it, and every
/// FMI 2.0 capability of the code translated or left out knowingly.
fn fmi3_check(md: &ModelDescription, errors: &mut Vec<String>) {
    let mut by_vr: BTreeMap<u32, &str> = BTreeMap::new();
    by_vr.insert(FMI3_TIME_VR, FMI3_TIME_NAME);
    for v in &md.variables {
        if v.name == FMI3_TIME_NAME {
            errors.push(format!(
                "variable {} {:?}: the name is that of the FMI 3.0 independent variable (FMI3_TIME_NAME in modeldesc/src/fmi3.rs)",
                v.index, v.name
            ));
        }
        if let Some(other) = by_vr.insert(v.vr, &v.name) {
            errors.push(format!(
                "variable {} {:?}: valueReference {} is also that of {other:?}; FMI 3.0 has one value-reference space for all types{}",
                v.index,
                v.name,
                v.vr,
                if other == FMI3_TIME_NAME { " (FMI3_TIME_VR in modeldesc/src/fmi3.rs)" } else { "" }
            ));
        }
    }
    for u in &md.outputs {
        if u.kinds.is_some() && md.output_parameters.contains_key(&u.position) {
            errors.push(format!(
                "output {:?}: dependenciesKind together with parameter dependencies is not translated by modeldesc",
                md.variables[u.position].name
            ));
        }
    }
    if !md
        .unit_definitions
        .children
        .iter()
        .any(|u| u.attributes.iter().any(|(n, v)| n == "name" && v == "s"))
    {
        errors.push(
            "<UnitDefinitions> has no unit \"s\", the unit of the FMI 3.0 independent variable"
                .into(),
        );
    }
    let capabilities = md.code.capabilities;
    for &(name, _, _) in capabilities {
        let translated = FMI3_CAPABILITIES
            .iter()
            .any(|(_, c)| matches!(c, Capability::Fmi2(n) if *n == name));
        let left_out = FMI2_ONLY_CAPABILITIES.iter().any(|(n, _)| *n == name);
        if translated == left_out {
            errors.push(format!(
                "capability {name:?} of src/fmi/names.rs must be either translated to FMI 3.0 \
                 (FMI3_CAPABILITIES in modeldesc/src/fmi3.rs) or left out (FMI2_ONLY_CAPABILITIES)"
            ));
        }
    }
    for (name, c) in &FMI3_CAPABILITIES {
        if let Capability::Fmi2(n) = c {
            if !capabilities.iter().any(|(m, _, _)| m == n) {
                errors.push(format!(
                    "FMI 3.0 capability {name:?} comes from {n:?}, which src/fmi/names.rs does not declare"
                ));
            }
        }
    }
}

/// `text` in lines of at most `width` columns: the first after `first`, the others after
/// `rest` (words are not split).
fn wrap(text: &str, width: usize, first: &str, rest: &str) -> String {
    let mut out = String::new();
    let mut line = first.to_owned();
    let mut empty = true;
    // "FMI 3.0" stays on one line
    let text = text.replace("FMI ", "FMI\u{1}");
    for word in text.split_whitespace() {
        let word = word.replace('\u{1}', " ");
        let word = word.as_str();
        if !empty && line.chars().count() + 1 + word.chars().count() > width {
            out.push_str(&line);
            out.push('\n');
            line = rest.to_owned();
            empty = true;
        }
        if !empty {
            line.push(' ');
        }
        line.push_str(word);
        empty = false;
    }
    out.push_str(&line);
    out.push('\n');
    out
}

/// The header comment. Its text is in the committed file, so "build.rs" stays what it names (the
/// script that regenerates the file); changing a word here means `MRDAMPER_BLESS=1` and a commit
/// of that file.
fn fmi3_header(md: &ModelDescription, w: &mut Fmi3Writer) {
    let vrs_of = |ty: VarType| -> Vec<u32> {
        md.variables
            .iter()
            .filter(|v| md.code.known[v.known].ty == ty)
            .map(|v| v.vr)
            .collect()
    };
    let mut body = String::from("\n");
    let paragraph = |body: &mut String, text: &str| body.push_str(&wrap(text, 100, "  ", "  "));
    let bullet = |body: &mut String, text: &str| body.push_str(&wrap(text, 100, "  - ", "    "));
    paragraph(
        &mut body,
        &format!(
            "{}: FMI 3.0 Co-Simulation model description.",
            md.model_name
        ),
    );
    body.push('\n');
    paragraph(
        &mut body,
        &format!(
            "GENERATED by build.rs from {MODEL_DESCRIPTION}, the FMI 2.0 description, written by \
             hand: the one source of truth. Do not edit this file: edit that one, regenerate this \
             one with `MRDAMPER_BLESS=1 cargo build` and commit both. The build fails while this \
             file differs from what build.rs generates (docs/fmi3.md)."
        ),
    );
    body.push('\n');
    paragraph(
        &mut body,
        "The same model as the FMI 2.0 description, in FMI 3.0 terms:",
    );
    bullet(
        &mut body,
        "guid is the instantiationToken (the same GUID). Real is Float64, Integer is Int32, \
         Boolean is Boolean, with the same names, value references, units, display units, \
         starts, bounds and descriptions; initial is written out (exact for inputs and \
         parameters, calculated for outputs).",
    );
    bullet(
        &mut body,
        &format!(
            "Value references: FMI 3.0 has one space for all types, and the FMI 2.0 description \
             keeps its types apart. Float64 {}, {FMI3_TIME_VR} ({FMI3_TIME_NAME}); Int32 {}; \
             Boolean {}.",
            vr_ranges(vrs_of(VarType::Real)),
            vr_ranges(vrs_of(VarType::Integer)),
            vr_ranges(vrs_of(VarType::Boolean)),
        ),
    );
    bullet(
        &mut body,
        &format!(
            "One variable more than in FMI 2.0: {FMI3_TIME_NAME} (valueReference \
             {FMI3_TIME_VR}), the independent variable that FMI 3.0 requires."
        ),
    );
    bullet(
        &mut body,
        "ModelStructure by value reference: Output and InitialUnknown with the dependencies of \
         the FMI 2.0 Outputs and InitialUnknowns, each line followed by the names. The Output \
         dependencies are the FMI 2.0 ones (inputs) followed by the parameters the output is \
         computed from, which FMI 3.0 counts among the knowns and FMI 2.0 cannot list (there \
         they are in VendorAnnotations; docs/fmi3.md).",
    );
    bullet(
        &mut body,
        "Comments are those of the FMI 2.0 file but for its index comments; descriptions and \
         comments in FMI 3.0 wording (FMI3_WORDING in modeldesc/src/fmi3.rs).",
    );
    body.push('\n');
    paragraph(&mut body, "Left out, with no FMI 3.0 counterpart:");
    bullet(
        &mut body,
        "numberOfEventIndicators: no event indicators in Co-Simulation.",
    );
    for (name, why) in FMI2_ONLY_CAPABILITIES {
        bullet(&mut body, &format!("{name}: {why}."));
    }
    if body.contains("--") {
        w.errors
            .push("the generated header comment contains \"--\"".into());
    }
    w.text
        .push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<!--");
    w.text.push_str(&body);
    w.text.push_str("-->\n");
}

fn fmi3_root(md: &ModelDescription, w: &mut Fmi3Writer) {
    let description = md
        .description
        .as_ref()
        .map(|d| w.wording("fmiModelDescription/@description", d));
    let mut attributes: Vec<(&str, &str)> = vec![
        ("fmiVersion", "3.0"),
        ("modelName", &md.model_name),
        ("instantiationToken", &md.guid),
    ];
    if let Some(d) = &description {
        attributes.push(("description", d));
    }
    if let Some(v) = &md.version {
        attributes.push(("version", v));
    }
    if let Some(d) = &md.generation_date_and_time {
        attributes.push(("generationDateAndTime", d));
    }
    let generation_tool = format!("mrdamper build.rs, from {MODEL_DESCRIPTION} (Rust cdylib)");
    attributes.push(("generationTool", &generation_tool));
    attributes.push(("variableNamingConvention", "flat"));
    w.line(0, "<fmiModelDescription");
    let last = attributes.len() - 1;
    for (i, (name, value)) in attributes.iter().enumerate() {
        let end = if i == last { ">" } else { "" };
        w.line(2, &format!("{name}=\"{}\"{end}", xml_attribute(value)));
    }
    w.text.push('\n');
}

fn fmi3_cosimulation(md: &ModelDescription, w: &mut Fmi3Writer) {
    w.line(2, "<CoSimulation");
    let last = FMI3_CAPABILITIES.len() - 1;
    for (i, (name, source)) in FMI3_CAPABILITIES.iter().enumerate() {
        let value = match source {
            Capability::Fmi3Only(v) => *v,
            Capability::Fmi2(n) => md
                .code
                .capabilities
                .iter()
                .find(|(m, _, _)| m == n)
                .map_or("", |(_, required, _)| *required),
        };
        let end = if i == last { "/>" } else { "" };
        w.line(4, &format!("{name}=\"{}\"{end}", xml_attribute(value)));
    }
}

fn fmi3_variables(md: &ModelDescription, w: &mut Fmi3Writer) {
    w.line(2, "<ModelVariables>");
    w.comment(
        4,
        "The independent variable that FMI 3.0 requires (FMI 2.0 has no counterpart in this FMU)",
    );
    w.line(
        4,
        &format!(
            "<Float64{}/>",
            xml_attributes([
                ("name", FMI3_TIME_NAME),
                ("valueReference", FMI3_TIME_VR.to_string().as_str()),
                ("causality", "independent"),
                ("variability", "continuous"),
                ("unit", "s"),
                ("description", FMI3_TIME_DESCRIPTION),
            ])
        ),
    );
    for v in &md.variables {
        let k = &md.code.known[v.known];
        for c in &v.comments {
            let c = w.wording(&format!("the comment before variable {:?}", v.name), c);
            w.text.push('\n');
            w.comment(4, &c);
        }
        let description = w.wording(&format!("the description of {:?}", v.name), &v.description);
        let vr = v.vr.to_string();
        let mut attributes: Vec<(&str, &str)> = vec![
            ("name", &v.name),
            ("valueReference", &vr),
            ("causality", k.causality.xml_name()),
            ("variability", k.variability.xml_name()),
            ("initial", fmi3_initial(k.causality)),
        ];
        attributes.extend(
            v.type_attributes
                .iter()
                .map(|(n, value)| (n.as_str(), value.as_str())),
        );
        attributes.push(("description", &description));
        w.line(
            4,
            &format!("<{}{}/>", fmi3_type(k.ty), xml_attributes(attributes)),
        );
    }
    w.line(2, "</ModelVariables>");
}

fn fmi3_structure(md: &ModelDescription, w: &mut Fmi3Writer) {
    w.line(2, "<ModelStructure>");
    for (element, list, what) in [
        (
            "Output",
            &md.outputs,
            "Outputs, in the order of the FMI 2.0 <Outputs>: their direct dependencies at a communication point, the inputs of the FMI 2.0 <Outputs> and then the parameters of its <VendorAnnotations> (FMI 3.0 counts parameters among the knowns here; FMI 2.0 does not)",
        ),
        (
            "InitialUnknown",
            &md.initial_unknowns,
            "Initialization Mode, from the FMI 2.0 <InitialUnknowns>: the knowns each output depends on",
        ),
    ] {
        if element == "InitialUnknown" {
            w.text.push('\n');
        }
        w.comment(4, what);
        for u in list {
            for c in &u.comments {
                let c = w.wording(&format!("a comment in <{element}>"), c);
                w.comment(4, &c);
            }
            let v = &md.variables[u.position];
            let vr = v.vr.to_string();
            let parameters: &[usize] = match element {
                "Output" => md
                    .output_parameters
                    .get(&u.position)
                    .map_or(&[], Vec::as_slice),
                _ => &[],
            };
            let all: Vec<usize> = u.dependencies.iter().chain(parameters).copied().collect();
            let dependencies: Vec<String> = all
                .iter()
                .map(|&p| md.variables[p].vr.to_string())
                .collect();
            let dependencies = dependencies.join(" ");
            let mut attributes: Vec<(&str, &str)> =
                vec![("valueReference", &vr), ("dependencies", &dependencies)];
            if let Some(kinds) = &u.kinds {
                attributes.push(("dependenciesKind", kinds));
            }
            let names = |list: &[usize]| -> String {
                list.iter()
                    .map(|&p| md.variables[p].name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let line = format!("<{element}{}/>", xml_attributes(attributes));
            // the names, for the reader of value references (parameters after a semicolon)
            let gloss = if parameters.is_empty() {
                format!("{}({})", v.name, names(&u.dependencies))
            } else {
                format!(
                    "{}({}; {})",
                    v.name,
                    names(&u.dependencies),
                    names(parameters)
                )
            };
            if gloss.contains("--") {
                w.errors
                    .push(format!("{gloss:?} cannot be written as an XML comment"));
            }
            w.line(4, &format!("{line} <!-- {gloss} -->"));
        }
    }
    w.line(2, "</ModelStructure>");
}

/// Where `committed` and `generated` first differ, line by line (for the message of a stale
/// committed file).
pub fn first_difference(committed: &str, generated: &str) -> String {
    let mut a = committed.lines();
    let mut b = generated.lines();
    let mut n = 1;
    loop {
        match (a.next(), b.next()) {
            (Some(x), Some(y)) if x == y => n += 1,
            (x, y) => {
                let end = "(end of file)";
                return format!(
                    "first difference at line {n}:\n      committed: {}\n      generated: {}",
                    x.unwrap_or(end),
                    y.unwrap_or(end)
                );
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::check::{check, Code};
    use crate::fixture::{self, valid_with, VALID};
    use crate::names::{Known, CAPABILITIES};

    fn fmi3_of(text: &str, code: Code) -> Result<String, Vec<String>> {
        let md = check(text, code).unwrap_or_else(|p| panic!("{p:#?}"));
        generate_fmi3(&md)
    }

    fn fmi3(text: &str) -> String {
        fmi3_of(text, fixture::code()).unwrap_or_else(|p| panic!("{p:#?}"))
    }

    fn problems(text: &str) -> Vec<String> {
        fmi3_of(text, fixture::code()).expect_err("no FMI 3.0 translation")
    }

    /// `text` with its runs of white space as one space (the header is wrapped).
    fn words(text: &str) -> String {
        text.split_whitespace().collect::<Vec<_>>().join(" ")
    }

    #[test]
    fn the_tiny_description_in_fmi_3_0() {
        let text = fmi3(VALID);
        for line in [
            "  fmiVersion=\"3.0\"",
            "  instantiationToken=\"{01234567-89ab-cdef-0123-456789abcdef}\"",
            "  generationTool=\"mrdamper build.rs, from modelDescription/modelDescription.xml (Rust cdylib)\"",
            "    canGetAndSetFMUState=\"true\"",
            "    providesDirectionalDerivatives=\"false\"",
            "    <Float64 name=\"time\" valueReference=\"999\" causality=\"independent\" variability=\"continuous\" unit=\"s\" description=\"Simulation time (the independent variable)\"/>",
            "    <!-- The input -->",
            "    <Float64 name=\"x\" valueReference=\"0\" causality=\"input\" variability=\"continuous\" initial=\"exact\" unit=\"m\" displayUnit=\"mm\" start=\"0\" description=\"Displacement\"/>",
            "    <Float64 name=\"F\" valueReference=\"1\" causality=\"output\" variability=\"continuous\" initial=\"calculated\" unit=\"N\" description=\"Force\"/>",
            "    <Float64 name=\"k\" valueReference=\"3\" causality=\"parameter\" variability=\"fixed\" initial=\"exact\" unit=\"N\" min=\"0\" max=\"1e6\" start=\"500.5\" description=\"Stiffness\"/>",
            "    <Boolean name=\"on\" valueReference=\"10\" causality=\"parameter\" variability=\"tunable\" initial=\"exact\" start=\"true\" description=\"Switch\"/>",
            "    <Int32 name=\"mode\" valueReference=\"20\" causality=\"output\" variability=\"discrete\" initial=\"calculated\" description=\"Mode\"/>",
            "    <!-- F follows x -->",
            // the inputs of <Outputs>, then the parameters of <VendorAnnotations>
            "    <Output valueReference=\"1\" dependencies=\"0 3\"/> <!-- F(x; k) -->",
            "    <Output valueReference=\"20\" dependencies=\"\"/> <!-- mode() -->",
            "    <InitialUnknown valueReference=\"1\" dependencies=\"0 3\"/> <!-- F(x, k) -->",
            "    <InitialUnknown valueReference=\"20\" dependencies=\"3 10\" dependenciesKind=\"dependent dependent\"/> <!-- mode(k, on) -->",
            "    <Unit name=\"m\">\n      <BaseUnit m=\"1\"/>\n      <DisplayUnit name=\"mm\" factor=\"1000\"/>\n    </Unit>",
            "  <DefaultExperiment startTime=\"0\" stopTime=\"2\" stepSize=\"0.001\"/>",
        ] {
            assert!(text.contains(&format!("{line}\n")), "{line:?} is not in\n{text}");
        }
        assert!(
            !text.contains("<!-- 1 -->"),
            "the index comments are left out"
        );
        assert!(
            words(&text).contains("Float64 0-1, 3, 999 (time); Int32 20; Boolean 10."),
            "{text}"
        );
        // each FMI 2.0 capability of the code either translated or named as left out
        for (name, _) in FMI2_ONLY_CAPABILITIES {
            assert!(text.contains(&format!("  - {name}: ")), "{name}");
            assert!(!text.contains(&format!("{name}=")), "{name}");
        }
        let doc = roxmltree::Document::parse(&text).expect("well-formed XML");
        let root = doc.root_element();
        assert_eq!(root.attribute("fmiVersion"), Some("3.0"));
        assert_eq!(
            root.children()
                .filter(|c| c.is_element())
                .map(|c| c.tag_name().name())
                .collect::<Vec<_>>(),
            [
                "CoSimulation",
                "UnitDefinitions",
                "LogCategories",
                "DefaultExperiment",
                "ModelVariables",
                "ModelStructure"
            ]
        );
        assert_eq!(fmi3(VALID), text, "deterministic");
    }

    #[test]
    fn fmi_2_0_wording_is_translated() {
        let text = fmi3(&valid_with(
            r#"description="Mode changes""#,
            r#"description="Mode changes, fmi2SetupExperiment""#,
        ));
        assert!(
            text.contains(r#"description="Mode changes, fmi3EnterInitializationMode""#),
            "{text}"
        );
    }

    #[test]
    fn untranslated_fmi_2_0_wording_is_rejected() {
        assert_eq!(
            problems(&valid_with(
                r#"description="Displacement""#,
                r#"description="Displacement (see the ScalarVariable)""#
            )),
            [
                r#"the description of "x" reads as FMI 2.0 ("scalarvariable") in the FMI 3.0 description: "Displacement (see the ScalarVariable)"; give its FMI 3.0 wording in FMI3_WORDING (modeldesc/src/fmi3.rs)"#
            ]
        );
        assert_eq!(
            problems(&valid_with(
                "<!-- The input -->",
                "<!-- The input of fmi2DoStep -->"
            )),
            [
                r#"the comment before variable "x" reads as FMI 2.0 ("fmi2") in the FMI 3.0 description: "The input of fmi2DoStep"; give its FMI 3.0 wording in FMI3_WORDING (modeldesc/src/fmi3.rs)"#
            ]
        );
    }

    #[test]
    fn value_references_are_unique_across_types() {
        assert_eq!(
            problems(&valid_with(
                r#"valueReference="10""#,
                r#"valueReference="0""#
            )),
            [
                r#"variable 4 "on": valueReference 0 is also that of "x"; FMI 3.0 has one value-reference space for all types"#
            ]
        );
    }

    #[test]
    fn the_time_value_reference_is_free() {
        assert_eq!(
            problems(&valid_with(
                r#"valueReference="3""#,
                r#"valueReference="999""#
            )),
            [
                r#"variable 3 "k": valueReference 999 is also that of "time"; FMI 3.0 has one value-reference space for all types (FMI3_TIME_VR in modeldesc/src/fmi3.rs)"#
            ]
        );
    }

    #[test]
    fn the_time_name_is_free() {
        let mut known = fixture::KNOWN.to_vec();
        known[0] = Known {
            name: "time",
            ..known[0]
        };
        let code = Code {
            known: &known,
            ..fixture::code()
        };
        let text = valid_with(r#"name="x""#, r#"name="time""#);
        assert_eq!(
            fmi3_of(&text, code).unwrap_err(),
            [
                r#"variable 1 "time": the name is that of the FMI 3.0 independent variable (FMI3_TIME_NAME in modeldesc/src/fmi3.rs)"#
            ]
        );
    }

    #[test]
    fn the_unit_of_time_is_defined() {
        assert_eq!(
            problems(&valid_with(
                r#"<Unit name="s"><BaseUnit s="1"/></Unit>"#,
                ""
            )),
            [r#"<UnitDefinitions> has no unit "s", the unit of the FMI 3.0 independent variable"#]
        );
    }

    #[test]
    fn dependencies_kind_is_not_combined_with_parameter_dependencies() {
        assert_eq!(
            problems(&valid_with(
                r#"dependencies="1"/>"#,
                r#"dependencies="1" dependenciesKind="dependent"/>"#
            )),
            [
                r#"output "F": dependenciesKind together with parameter dependencies is not translated by modeldesc"#
            ]
        );
    }

    #[test]
    fn every_capability_of_the_code_is_translated_or_left_out() {
        let mut capabilities = CAPABILITIES.to_vec();
        capabilities.push(("canFly", "false", "false"));
        let code = Code {
            capabilities: &capabilities,
            ..fixture::code()
        };
        assert_eq!(
            fmi3_of(VALID, code).unwrap_err(),
            [
                r#"capability "canFly" of src/fmi/names.rs must be either translated to FMI 3.0 (FMI3_CAPABILITIES in modeldesc/src/fmi3.rs) or left out (FMI2_ONLY_CAPABILITIES)"#
            ]
        );
    }

    #[test]
    fn every_translated_capability_is_one_of_the_code() {
        let capabilities: Vec<_> = CAPABILITIES
            .iter()
            .copied()
            .filter(|(name, _, _)| *name != "providesDirectionalDerivative")
            .collect();
        let code = Code {
            capabilities: &capabilities,
            ..fixture::code()
        };
        assert_eq!(
            fmi3_of(VALID, code).unwrap_err(),
            [
                r#"FMI 3.0 capability "providesDirectionalDerivatives" comes from "providesDirectionalDerivative", which src/fmi/names.rs does not declare"#
            ]
        );
    }

    #[test]
    fn the_header_stays_an_xml_comment() {
        assert_eq!(
            problems(&valid_with(r#"modelName="Tiny""#, r#"modelName="Tiny--2""#)),
            [r#"the generated header comment contains "--""#]
        );
    }

    #[test]
    fn the_names_after_a_dependency_stay_an_xml_comment() {
        let mut known = fixture::KNOWN.to_vec();
        known[0] = Known {
            name: "x--1",
            ..known[0]
        };
        let code = Code {
            known: &known,
            ..fixture::code()
        };
        let text = valid_with(r#"name="x""#, r#"name="x--1""#);
        assert_eq!(
            fmi3_of(&text, code).unwrap_err(),
            [
                r#""F(x--1; k)" cannot be written as an XML comment"#,
                r#""F(x--1, k)" cannot be written as an XML comment"#,
            ]
        );
    }

    #[test]
    fn a_comment_that_xml_cannot_hold_is_rejected() {
        let mut w = Fmi3Writer {
            text: String::new(),
            errors: Vec::new(),
        };
        w.comment(0, "a -- b");
        w.comment(0, "ends in -");
        w.comment(0, "fine");
        assert_eq!(
            w.errors,
            [
                r#"the comment "a -- b" cannot be written as an XML comment ("--")"#,
                r#"the comment "ends in -" cannot be written as an XML comment ("--")"#,
            ]
        );
    }

    #[test]
    fn attribute_values_are_escaped() {
        assert_eq!(
            xml_attribute("a&b<c>\"d\"\ne\r\tf'"),
            "a&amp;b&lt;c&gt;&quot;d&quot;&#10;e&#13;&#9;f'"
        );
        assert_eq!(
            xml_attributes([("name", "F"), ("description", "x < y")]),
            r#" name="F" description="x &lt; y""#
        );
    }

    #[test]
    fn value_references_are_written_as_ranges() {
        assert_eq!(vr_ranges(vec![20, 3, 0, 1, 4, 5, 7]), "0-1, 3-5, 7, 20");
        assert_eq!(vr_ranges(vec![999]), "999");
        assert_eq!(vr_ranges(vec![]), "");
    }

    #[test]
    fn text_is_wrapped_at_word_boundaries_and_fmi_3_0_stays_together() {
        assert_eq!(
            wrap("one two three four FMI 3.0 five", 14, "  - ", "    "),
            "  - one two\n    three four\n    FMI 3.0\n    five\n"
        );
        // a word longer than the line is not split
        assert_eq!(wrap("abcdefghij", 4, "", ""), "abcdefghij\n");
    }

    #[test]
    fn fmi3_types_and_initial() {
        assert_eq!(fmi3_type(VarType::Real), "Float64");
        assert_eq!(fmi3_type(VarType::Integer), "Int32");
        assert_eq!(fmi3_type(VarType::Boolean), "Boolean");
        assert_eq!(fmi3_initial(Causality::Input), "exact");
        assert_eq!(fmi3_initial(Causality::Parameter), "exact");
        assert_eq!(fmi3_initial(Causality::Output), "calculated");
    }

    #[test]
    fn the_first_difference_is_named_by_line() {
        assert_eq!(
            first_difference("a\nb\nc\n", "a\nB\nc\n"),
            "first difference at line 2:\n      committed: b\n      generated: B"
        );
        assert_eq!(
            first_difference("a\n", "a\nb\n"),
            "first difference at line 2:\n      committed: (end of file)\n      generated: b"
        );
    }
}
