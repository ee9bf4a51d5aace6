//! Reads `modelDescription/modelDescription.xml`, checks it against the FMI 2.0 rules and against
//! what the code implements (`src/fmi/names.rs`), and generates `$OUT_DIR/model_description.rs`
//! (GUID, model identifier, one const per value reference, the variable table with start values
//! and the model structure) that `src/fmi/description.rs` includes. Any inconsistency fails the
//! build with a message naming the offending element.
//!
//! It also writes the export list of the cdylib (a version script on Linux, a symbol list on
//! macOS, a `.def` file on Windows) so that it exports the FMI functions and nothing else
//! (dependencies may carry `#[no_mangle]` symbols of their own).

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[allow(dead_code)]
#[path = "src/fmi/names.rs"]
mod names;

use names::{Causality, Known, VarType, Variability};

const MODEL_DESCRIPTION: &str = "modelDescription/modelDescription.xml";

/// The FMI 2.0 `fmiModelDescription` children, in XSD order, and whether each is required.
const CHILD_ORDER: [(&str, bool); 9] = [
    ("ModelExchange", false),
    ("CoSimulation", true),
    ("UnitDefinitions", true),
    ("TypeDefinitions", false),
    ("LogCategories", true),
    ("DefaultExperiment", true),
    ("VendorAnnotations", false),
    ("ModelVariables", true),
    ("ModelStructure", true),
];

const BASE_UNIT_ATTRIBUTES: [&str; 10] = [
    "kg", "m", "s", "A", "K", "mol", "cd", "rad", "factor", "offset",
];

fn main() {
    println!("cargo:rerun-if-changed={MODEL_DESCRIPTION}");
    println!("cargo:rerun-if-changed=src/fmi/names.rs");
    println!("cargo:rerun-if-changed=build.rs");

    let text = std::fs::read_to_string(MODEL_DESCRIPTION)
        .unwrap_or_else(|e| fail(format!("cannot read {MODEL_DESCRIPTION}: {e}")));
    let md = match check(&text) {
        Ok(md) => md,
        Err(errors) => {
            let mut message = format!(
                "{MODEL_DESCRIPTION} is inconsistent ({} problem(s)):",
                errors.len()
            );
            for e in &errors {
                message.push_str("\n  - ");
                message.push_str(e);
            }
            fail(message)
        }
    };
    let out_dir = PathBuf::from(std::env::var_os("OUT_DIR").expect("OUT_DIR is set by cargo"));
    write(&out_dir.join("model_description.rs"), &generate(&md));
    // The cdylib exports the FMI functions and nothing else, on every platform (the same list
    // as packaging/cdylib's).
    let os = std::env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let env = std::env::var("CARGO_CFG_TARGET_ENV").unwrap_or_default();
    match names::export_link_args(&os, &env, &out_dir, "mrdamper") {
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

/// A start value, already parsed for its type.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Start {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

struct Variable {
    /// 1-based ScalarVariable index.
    index: usize,
    name: String,
    vr: u32,
    description: String,
    known: usize,
    start: Option<Start>,
    unit: Option<String>,
    min: Option<f64>,
    max: Option<f64>,
    initial_exact: bool,
}

struct Unknown {
    /// 0-based position in the variable list.
    position: usize,
    /// 0-based positions of the dependencies.
    dependencies: Vec<usize>,
}

struct ModelDescription {
    guid: String,
    model_name: String,
    model_identifier: String,
    generation_tool: String,
    start_time: f64,
    stop_time: f64,
    step_size: f64,
    log_categories: Vec<String>,
    variables: Vec<Variable>,
    outputs: Vec<Unknown>,
    initial_unknowns: Vec<Unknown>,
}

type Node<'a, 'i> = roxmltree::Node<'a, 'i>;

fn line(node: Node) -> u32 {
    node.document().text_pos_at(node.range().start).row
}

fn elements<'a, 'i>(node: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    node.children().filter(|c| c.is_element())
}

fn check(text: &str) -> Result<ModelDescription, Vec<String>> {
    let doc = roxmltree::Document::parse(text).map_err(|e| vec![format!("XML: {e}")])?;
    let mut errors = Vec::new();
    let mut err = |node: Node, msg: String| errors.push(format!("line {}: {msg}", line(node)));
    let root = doc.root_element();
    if root.tag_name().name() != "fmiModelDescription" {
        err(
            root,
            "the root element must be <fmiModelDescription>".into(),
        );
        return Err(errors);
    }

    // --- root attributes
    let attr = |node: Node, name: &str| node.attribute(name).map(str::to_owned);
    if root.attribute("fmiVersion") != Some("2.0") {
        err(root, "fmiVersion must be \"2.0\"".into());
    }
    let guid = attr(root, "guid").unwrap_or_default();
    if !is_braced_guid(&guid) {
        err(
            root,
            format!("guid {guid:?} must look like {{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}}"),
        );
    }
    let model_name = attr(root, "modelName").unwrap_or_default();
    if model_name.is_empty() {
        err(root, "modelName is missing".into());
    }
    let generation_tool = attr(root, "generationTool").unwrap_or_default();
    if generation_tool.is_empty() {
        err(root, "generationTool is missing".into());
    }
    if root.attribute("variableNamingConvention") != Some("flat") {
        err(root, "variableNamingConvention must be \"flat\"".into());
    }
    if root.attribute("numberOfEventIndicators") != Some("0") {
        err(
            root,
            "numberOfEventIndicators must be \"0\" (Co-Simulation only)".into(),
        );
    }

    // --- child order (FMI 2.0 XSD: a sequence)
    let mut last = None;
    let mut children: HashMap<&str, Node> = HashMap::new();
    for child in elements(root) {
        let name = child.tag_name().name();
        match CHILD_ORDER.iter().position(|(n, _)| *n == name) {
            None => err(
                child,
                format!("unexpected element <{name}> in <fmiModelDescription>"),
            ),
            Some(pos) => {
                if last.is_some_and(|l| pos <= l) {
                    err(
                        child,
                        format!(
                            "<{name}> is out of the FMI 2.0 XSD order (or repeated): expected {}",
                            CHILD_ORDER
                                .iter()
                                .map(|(n, _)| *n)
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    );
                }
                last = Some(pos);
                children.insert(name, child);
            }
        }
    }
    for (name, required) in CHILD_ORDER {
        if required && !children.contains_key(name) {
            err(root, format!("<{name}> is missing"));
        }
    }
    if let Some(me) = children.get("ModelExchange") {
        err(
            *me,
            "<ModelExchange> is not implemented by the binary (Co-Simulation only)".into(),
        );
    }
    if children.contains_key("TypeDefinitions") {
        err(
            root,
            "<TypeDefinitions> is not supported by build.rs (declare units on each variable)"
                .into(),
        );
    }
    let (
        Some(cs),
        Some(units_node),
        Some(log_node),
        Some(experiment),
        Some(vars_node),
        Some(structure),
    ) = (
        children.get("CoSimulation").copied(),
        children.get("UnitDefinitions").copied(),
        children.get("LogCategories").copied(),
        children.get("DefaultExperiment").copied(),
        children.get("ModelVariables").copied(),
        children.get("ModelStructure").copied(),
    )
    else {
        return Err(errors);
    };

    // --- CoSimulation capabilities
    for (name, required, default) in names::CAPABILITIES {
        let value = cs.attribute(name).unwrap_or(default);
        if value != required {
            err(cs, format!("<CoSimulation {name}=\"{value}\"> but the code implements {name}=\"{required}\""));
        }
    }
    let model_identifier = attr(cs, "modelIdentifier").unwrap_or_default();
    if elements(cs).next().is_some() {
        err(
            cs,
            "<CoSimulation> must be empty (no SourceFiles: the FMU ships binaries)".into(),
        );
    }

    // --- units
    let mut units: HashMap<String, HashSet<String>> = HashMap::new();
    for unit in elements(units_node) {
        if unit.tag_name().name() != "Unit" {
            err(
                unit,
                format!(
                    "unexpected <{}> in <UnitDefinitions>",
                    unit.tag_name().name()
                ),
            );
            continue;
        }
        let Some(name) = unit.attribute("name") else {
            err(unit, "<Unit> without name".into());
            continue;
        };
        let mut display = HashSet::new();
        let mut base_units = 0;
        for child in elements(unit) {
            match child.tag_name().name() {
                "BaseUnit" => {
                    base_units += 1;
                    if !display.is_empty() {
                        err(
                            child,
                            format!("unit {name:?}: <BaseUnit> must come before <DisplayUnit>"),
                        );
                    }
                    for a in child.attributes() {
                        if !BASE_UNIT_ATTRIBUTES.contains(&a.name()) {
                            err(
                                child,
                                format!("unit {name:?}: unknown BaseUnit attribute {:?}", a.name()),
                            );
                        } else if a.name() == "factor" || a.name() == "offset" {
                            if a.value().parse::<f64>().map_or(true, |v| !v.is_finite()) {
                                err(
                                    child,
                                    format!("unit {name:?}: {} is not a number", a.name()),
                                );
                            }
                        } else if a.value().parse::<i32>().is_err() {
                            err(
                                child,
                                format!(
                                    "unit {name:?}: exponent {}={:?} is not an integer",
                                    a.name(),
                                    a.value()
                                ),
                            );
                        }
                    }
                }
                "DisplayUnit" => {
                    let Some(d) = child.attribute("name") else {
                        err(child, format!("unit {name:?}: <DisplayUnit> without name"));
                        continue;
                    };
                    if !display.insert(d.to_owned()) {
                        err(
                            child,
                            format!("unit {name:?}: display unit {d:?} declared twice"),
                        );
                    }
                    match child.attribute("factor").map(str::parse::<f64>) {
                        Some(Ok(f)) if f.is_finite() && f != 0.0 => {}
                        _ => err(
                            child,
                            format!(
                                "unit {name:?}: display unit {d:?} needs a finite, non-zero factor"
                            ),
                        ),
                    }
                }
                other => err(child, format!("unit {name:?}: unexpected <{other}>")),
            }
        }
        if base_units != 1 {
            err(
                unit,
                format!("unit {name:?} needs exactly one <BaseUnit> (found {base_units})"),
            );
        }
        if units.insert(name.to_owned(), display).is_some() {
            err(unit, format!("unit {name:?} defined twice"));
        }
    }

    // --- log categories
    let mut log_categories = Vec::new();
    for cat in elements(log_node) {
        let name = cat.attribute("name").unwrap_or_default().to_owned();
        if cat.tag_name().name() != "Category" || name.is_empty() {
            err(
                cat,
                "<LogCategories> holds <Category name=\"...\"> elements only".into(),
            );
            continue;
        }
        if cat.attribute("description").unwrap_or_default().is_empty() {
            err(cat, format!("log category {name:?} needs a description"));
        }
        if !names::LOG_CATEGORIES.contains(&name.as_str()) {
            err(
                cat,
                format!(
                    "log category {name:?} is not one the code knows ({:?})",
                    names::LOG_CATEGORIES
                ),
            );
        }
        if log_categories.contains(&name) {
            err(cat, format!("log category {name:?} declared twice"));
        }
        log_categories.push(name);
    }
    for known in names::LOG_CATEGORIES {
        if !log_categories.iter().any(|c| c == known) {
            err(
                log_node,
                format!("log category {known:?}, which the code uses, is not declared"),
            );
        }
    }

    // --- default experiment
    let number = |node: Node, name: &str| node.attribute(name).and_then(|v| v.parse::<f64>().ok());
    let (start_time, stop_time, step_size) = (
        number(experiment, "startTime"),
        number(experiment, "stopTime"),
        number(experiment, "stepSize"),
    );
    let (start_time, stop_time, step_size) = match (start_time, stop_time, step_size) {
        (Some(a), Some(b), Some(h)) if a.is_finite() && b > a && h > 0.0 && h.is_finite() => {
            (a, b, h)
        }
        _ => {
            err(
                experiment,
                "<DefaultExperiment> needs startTime < stopTime and stepSize > 0".into(),
            );
            (0.0, 1.0, 1.0)
        }
    };

    // --- variables
    let mut variables = Vec::new();
    let mut names_seen: HashMap<String, usize> = HashMap::new();
    let mut vrs_seen: HashMap<(VarType, u32), String> = HashMap::new();
    let mut const_names: HashMap<String, String> = HashMap::new();
    for (i, sv) in elements(vars_node).enumerate() {
        let index = i + 1;
        if sv.tag_name().name() != "ScalarVariable" {
            err(
                sv,
                format!("unexpected <{}> in <ModelVariables>", sv.tag_name().name()),
            );
            continue;
        }
        let name = sv.attribute("name").unwrap_or_default().to_owned();
        let here = format!("variable {index} {name:?}");
        if name.is_empty() {
            err(sv, format!("{here}: no name"));
        }
        if names_seen.insert(name.clone(), index).is_some() {
            err(sv, format!("{here}: the name is not unique"));
        }
        let description = sv.attribute("description").unwrap_or_default().to_owned();
        if description.trim().is_empty() {
            err(sv, format!("{here}: no description"));
        }
        let vr = match sv.attribute("valueReference").map(str::parse::<u32>) {
            Some(Ok(vr)) => vr,
            _ => {
                err(
                    sv,
                    format!("{here}: valueReference missing or not an unsigned 32-bit integer"),
                );
                continue;
            }
        };
        let causality = match sv.attribute("causality").unwrap_or("local") {
            "input" => Causality::Input,
            "output" => Causality::Output,
            "parameter" => Causality::Parameter,
            other => {
                err(
                    sv,
                    format!(
                        "{here}: causality {other:?} is not implemented (input, output, parameter)"
                    ),
                );
                continue;
            }
        };
        let variability = match sv.attribute("variability").unwrap_or("continuous") {
            "fixed" => Variability::Fixed,
            "tunable" => Variability::Tunable,
            "continuous" => Variability::Continuous,
            other => {
                err(sv, format!("{here}: variability {other:?} is not implemented (fixed, tunable, continuous)"));
                continue;
            }
        };
        let initial = sv.attribute("initial");
        let type_nodes: Vec<Node> = elements(sv).collect();
        let [type_node] = type_nodes[..] else {
            err(
                sv,
                format!("{here}: needs exactly one type element (Real, Integer, Boolean)"),
            );
            continue;
        };
        let ty = match type_node.tag_name().name() {
            "Real" => VarType::Real,
            "Integer" => VarType::Integer,
            "Boolean" => VarType::Boolean,
            other => {
                err(
                    type_node,
                    format!("{here}: type <{other}> is not implemented"),
                );
                continue;
            }
        };

        // the code's side
        let known = names::KNOWN.iter().position(|k| k.name == name);
        let Some(known) = known else {
            err(
                sv,
                format!("{here}: the code does not know this name (src/fmi/names.rs)"),
            );
            continue;
        };
        let k: &Known = &names::KNOWN[known];
        if (k.ty, k.causality, k.variability) != (ty, causality, variability) {
            err(sv, format!(
                "{here}: declared {} causality={:?} variability={:?} but the code implements {} causality={:?} variability={:?}",
                ty.xml_name(), causality.xml_name(), variability.xml_name(),
                k.ty.xml_name(), k.causality.xml_name(), k.variability.xml_name()));
        }
        if let Some(other) = vrs_seen.insert((ty, vr), name.clone()) {
            err(
                sv,
                format!(
                    "{here}: valueReference {vr} of type {} is also used by {other:?}",
                    ty.xml_name()
                ),
            );
        }
        let const_name = format!("VR_{}", name.to_uppercase());
        if let Some(other) = const_names.insert(const_name.clone(), name.clone()) {
            err(
                sv,
                format!("{here}: generated const {const_name} collides with that of {other:?}"),
            );
        }

        // causality / variability / initial (FMI 2.0 tables)
        let initial_exact = match (causality, initial) {
            (Causality::Input, None) => true,
            (Causality::Input, Some(i)) => {
                err(
                    sv,
                    format!("{here}: an input must not have initial (has {i:?})"),
                );
                true
            }
            (Causality::Parameter, None | Some("exact")) => true,
            (Causality::Parameter, Some(i)) => {
                err(
                    sv,
                    format!("{here}: a parameter must have initial=\"exact\" (has {i:?})"),
                );
                true
            }
            (Causality::Output, None | Some("calculated")) => false,
            (Causality::Output, Some(i)) => {
                err(sv, format!("{here}: outputs are calculated by the FMU: initial must be absent or \"calculated\" (has {i:?})"));
                false
            }
        };
        if causality == Causality::Output && variability != Variability::Continuous {
            err(sv, format!("{here}: an output must be continuous"));
        }
        if causality == Causality::Input && variability != Variability::Continuous {
            err(sv, format!("{here}: an input must be continuous"));
        }
        if ty != VarType::Real && variability == Variability::Continuous {
            err(sv, format!("{here}: only Real variables can be continuous"));
        }

        // type attributes
        let allowed: &[&str] = match ty {
            VarType::Real => &[
                "declaredType",
                "quantity",
                "unit",
                "displayUnit",
                "relativeQuantity",
                "min",
                "max",
                "nominal",
                "unbounded",
                "start",
                "derivative",
                "reinit",
            ],
            VarType::Integer => &["declaredType", "quantity", "min", "max", "start"],
            VarType::Boolean => &["declaredType", "start"],
        };
        for a in type_node.attributes() {
            if !allowed.contains(&a.name()) {
                err(
                    type_node,
                    format!(
                        "{here}: attribute {:?} is not allowed on <{}>",
                        a.name(),
                        ty.xml_name()
                    ),
                );
            }
        }
        for a in ["declaredType", "derivative", "reinit"] {
            if type_node.attribute(a).is_some() {
                err(
                    type_node,
                    format!("{here}: attribute {a:?} is not supported"),
                );
            }
        }
        let unit = type_node.attribute("unit").map(str::to_owned);
        if ty == VarType::Real {
            match &unit {
                None => err(type_node, format!("{here}: a Real needs a unit")),
                Some(u) => {
                    match units.get(u) {
                        None => err(
                            type_node,
                            format!("{here}: unit {u:?} is not in <UnitDefinitions>"),
                        ),
                        Some(display) => {
                            if let Some(d) = type_node.attribute("displayUnit") {
                                if !display.contains(d) {
                                    err(type_node, format!("{here}: displayUnit {d:?} is not a <DisplayUnit> of {u:?}"));
                                }
                            }
                        }
                    }
                }
            }
        }
        let bound = |a: &str| -> Option<f64> {
            type_node
                .attribute(a)
                .map(|v| v.parse::<f64>().unwrap_or(f64::NAN))
        };
        let (min, max) = (bound("min"), bound("max"));
        for (a, v) in [("min", min), ("max", max)] {
            if v.is_some_and(|v| !v.is_finite()) {
                err(type_node, format!("{here}: {a} is not a finite number"));
            }
        }
        if let (Some(lo), Some(hi)) = (min, max) {
            if lo > hi {
                err(type_node, format!("{here}: min > max"));
            }
        }
        let start = match type_node.attribute("start") {
            None => None,
            Some(s) => {
                let parsed = match ty {
                    VarType::Real => s
                        .parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .map(Start::Real),
                    VarType::Integer => s.parse::<i32>().ok().map(Start::Integer),
                    VarType::Boolean => match s {
                        "true" | "1" => Some(Start::Boolean(true)),
                        "false" | "0" => Some(Start::Boolean(false)),
                        _ => None,
                    },
                };
                if parsed.is_none() {
                    err(
                        type_node,
                        format!(
                            "{here}: start {s:?} is not a valid finite {}",
                            ty.xml_name()
                        ),
                    );
                }
                parsed
            }
        };
        match (causality, start) {
            (Causality::Output, Some(_)) => err(
                type_node,
                format!("{here}: a calculated output must not have a start value"),
            ),
            (Causality::Input | Causality::Parameter, None) => {
                err(type_node, format!("{here}: needs a start value"))
            }
            _ => {}
        }
        let as_f64 = |s: Start| match s {
            Start::Real(v) => v,
            Start::Integer(v) => v.into(),
            Start::Boolean(b) => f64::from(u8::from(b)),
        };
        if let Some(s) = start {
            let v = as_f64(s);
            if min.is_some_and(|lo| v < lo) || max.is_some_and(|hi| v > hi) {
                err(
                    type_node,
                    format!("{here}: start {v} is outside [min, max]"),
                );
            }
        }
        variables.push(Variable {
            index,
            name,
            vr,
            description,
            known,
            start,
            unit,
            min,
            max,
            initial_exact,
        });
    }
    for k in &names::KNOWN {
        if !names_seen.contains_key(k.name) {
            err(
                vars_node,
                format!(
                    "the code implements {:?} but <ModelVariables> does not declare it",
                    k.name
                ),
            );
        }
    }

    // --- model structure
    let causality_of = |pos: usize| names::KNOWN[variables[pos].known].causality;
    let position_of_index: HashMap<usize, usize> = variables
        .iter()
        .enumerate()
        .map(|(p, v)| (v.index, p))
        .collect();
    let parse_unknowns = |list: Option<Node>,
                          what: &str,
                          knowns: &dyn Fn(usize) -> bool,
                          knowns_are: &str,
                          errors: &mut Vec<String>|
     -> Vec<Unknown> {
        let mut err = |node: Node, msg: String| errors.push(format!("line {}: {msg}", line(node)));
        let mut out = Vec::new();
        let Some(list) = list else {
            err(structure, format!("<ModelStructure><{what}> is missing"));
            return out;
        };
        let mut previous = 0;
        for u in elements(list) {
            if u.tag_name().name() != "Unknown" {
                err(
                    u,
                    format!("unexpected <{}> in <{what}>", u.tag_name().name()),
                );
                continue;
            }
            let index = u.attribute("index").and_then(|v| v.parse::<usize>().ok());
            let Some(position) = index.and_then(|i| position_of_index.get(&i).copied()) else {
                err(
                    u,
                    format!(
                        "<{what}><Unknown index={:?}> is out of range 1..={}",
                        u.attribute("index").unwrap_or(""),
                        variables.len()
                    ),
                );
                continue;
            };
            let index = variables[position].index;
            if causality_of(position) != Causality::Output {
                err(
                    u,
                    format!(
                        "<{what}> index {index} ({:?}) is not an output",
                        variables[position].name
                    ),
                );
            }
            if index <= previous {
                err(u, format!("<{what}> must list each unknown once, in ascending index order (index {index})"));
            }
            previous = index;
            let mut dependencies = Vec::new();
            match u.attribute("dependencies") {
                None => err(u, format!("<{what}> index {index}: give dependencies explicitly (absent means \"depends on everything\")")),
                Some(deps) => {
                    let mut last_dep = 0;
                    for d in deps.split_whitespace() {
                        let dep_position = d.parse::<usize>().ok().and_then(|i| position_of_index.get(&i).copied());
                        let Some(dp) = dep_position else {
                            err(u, format!("<{what}> index {index}: dependency {d:?} is out of range 1..={}", variables.len()));
                            continue;
                        };
                        let di = variables[dp].index;
                        if di <= last_dep {
                            err(u, format!("<{what}> index {index}: dependencies must be ascending and unique"));
                        }
                        last_dep = di;
                        if !knowns(dp) {
                            err(u, format!("<{what}> index {index}: dependency {di} ({:?}) is not {knowns_are}", variables[dp].name));
                        }
                        dependencies.push(dp);
                    }
                }
            }
            if let Some(kinds) = u.attribute("dependenciesKind") {
                let kinds: Vec<&str> = kinds.split_whitespace().collect();
                if kinds.len() != dependencies.len() {
                    err(u, format!("<{what}> index {index}: dependenciesKind and dependencies differ in length"));
                }
                for k in kinds {
                    if !["dependent", "constant", "fixed", "tunable", "discrete"].contains(&k) {
                        err(
                            u,
                            format!("<{what}> index {index}: unknown dependenciesKind {k:?}"),
                        );
                    }
                }
            }
            out.push(Unknown {
                position,
                dependencies,
            });
        }
        let listed: BTreeSet<usize> = out.iter().map(|u| u.position).collect();
        for (p, v) in variables.iter().enumerate() {
            if causality_of(p) == Causality::Output && !listed.contains(&p) {
                err(
                    list,
                    format!(
                        "output {:?} (index {}) is missing from <{what}>",
                        v.name, v.index
                    ),
                );
            }
        }
        out
    };
    let mut structure_children = BTreeMap::new();
    let mut last = None;
    for child in elements(structure) {
        let name = child.tag_name().name();
        let order = ["Outputs", "Derivatives", "InitialUnknowns"];
        match order.iter().position(|n| *n == name) {
            Some(p) if last.map_or(true, |l| p > l) => {
                last = Some(p);
                structure_children.insert(name, child);
            }
            _ => errors.push(format!("line {}: <{name}> is unexpected or out of order in <ModelStructure> (Outputs, Derivatives, InitialUnknowns)", line(child))),
        }
    }
    if let Some(d) = structure_children.get("Derivatives") {
        errors.push(format!(
            "line {}: <Derivatives> must be empty: the FMU exposes no continuous states",
            line(*d)
        ));
    }
    let is_input = |p: usize| causality_of(p) == Causality::Input;
    let outputs = parse_unknowns(
        structure_children.get("Outputs").copied(),
        "Outputs",
        &is_input,
        "an input",
        &mut errors,
    );
    // FMI 2.0 §2.2.8: the knowns of Initialization Mode are the inputs and the variables with
    // initial = "exact" (here: the parameters).
    let is_initial_known = |p: usize| variables[p].initial_exact;
    let initial_unknowns = parse_unknowns(
        structure_children.get("InitialUnknowns").copied(),
        "InitialUnknowns",
        &is_initial_known,
        "a known of Initialization Mode (an input or a variable with initial=\"exact\")",
        &mut errors,
    );

    if errors.is_empty() {
        Ok(ModelDescription {
            guid,
            model_name,
            model_identifier,
            generation_tool,
            start_time,
            stop_time,
            step_size,
            log_categories,
            variables,
            outputs,
            initial_unknowns,
        })
    } else {
        Err(errors)
    }
}

fn is_braced_guid(s: &str) -> bool {
    let Some(inner) = s.strip_prefix('{').and_then(|s| s.strip_suffix('}')) else {
        return false;
    };
    let groups: Vec<&str> = inner.split('-').collect();
    groups.len() == 5
        && groups
            .iter()
            .zip([8, 4, 4, 4, 12])
            .all(|(g, n)| g.len() == n && g.chars().all(|c| c.is_ascii_hexdigit()))
}

fn f64_literal(v: f64) -> String {
    // `{:?}` prints the shortest representation that round-trips, always with '.' or 'e'.
    let s = format!("{v:?}");
    assert!(s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN"));
    format!("{s}_f64")
}

fn generate(md: &ModelDescription) -> String {
    let mut o = String::new();
    let w = &mut o;
    let _ = writeln!(
        w,
        "// @generated by build.rs from {MODEL_DESCRIPTION}: do not edit.\n"
    );
    let _ = writeln!(
        w,
        "/// The model's GUID (`fmiModelDescription/@guid`), checked by `fmi2Instantiate`."
    );
    let _ = writeln!(w, "pub const GUID: &str = {:?};", md.guid);
    let _ = writeln!(w, "/// `fmiModelDescription/@modelName`.");
    let _ = writeln!(w, "pub const MODEL_NAME: &str = {:?};", md.model_name);
    let _ = writeln!(
        w,
        "/// `CoSimulation/@modelIdentifier`: the binary's file name without extension."
    );
    let _ = writeln!(
        w,
        "pub const MODEL_IDENTIFIER: &str = {:?};",
        md.model_identifier
    );
    let _ = writeln!(w, "/// `fmiModelDescription/@generationTool`.");
    let _ = writeln!(
        w,
        "pub const GENERATION_TOOL: &str = {:?};",
        md.generation_tool
    );
    let _ = writeln!(w, "/// `DefaultExperiment/@startTime`, s.");
    let _ = writeln!(
        w,
        "pub const DEFAULT_START_TIME: f64 = {};",
        f64_literal(md.start_time)
    );
    let _ = writeln!(w, "/// `DefaultExperiment/@stopTime`, s.");
    let _ = writeln!(
        w,
        "pub const DEFAULT_STOP_TIME: f64 = {};",
        f64_literal(md.stop_time)
    );
    let _ = writeln!(w, "/// `DefaultExperiment/@stepSize`, s.");
    let _ = writeln!(
        w,
        "pub const DEFAULT_STEP_SIZE: f64 = {};",
        f64_literal(md.step_size)
    );
    let _ = writeln!(w, "/// `LogCategories`, in declaration order.");
    let _ = writeln!(
        w,
        "pub const DECLARED_LOG_CATEGORIES: [&str; {}] = {:?};",
        md.log_categories.len(),
        md.log_categories
    );
    let _ = writeln!(w, "/// Number of `ScalarVariable`s.");
    let _ = writeln!(
        w,
        "pub const VARIABLE_COUNT: usize = {};\n",
        md.variables.len()
    );

    for v in &md.variables {
        let k = &names::KNOWN[v.known];
        let _ = writeln!(
            w,
            "/// Value reference ({}) of `{}`: {}",
            k.ty.xml_name(),
            v.name,
            v.description.replace('\n', " ")
        );
        let _ = writeln!(w, "pub const VR_{}: u32 = {};", v.name.to_uppercase(), v.vr);
    }
    let _ = writeln!(w);
    let _ = writeln!(
        w,
        "/// Every `ScalarVariable`, in declaration order (position = index − 1)."
    );
    let _ = writeln!(
        w,
        // `static`: indexed at run time on every fmi2GetReal/fmi2SetReal (a `const` array
        // would be copied to the stack at each index).
        "pub static VARIABLES: [Variable; {}] = [",
        md.variables.len()
    );
    for v in &md.variables {
        let k = &names::KNOWN[v.known];
        let start = match v.start {
            None => "None".to_owned(),
            Some(Start::Real(x)) => format!("Some(Start::Real({}))", f64_literal(x)),
            Some(Start::Integer(i)) => format!("Some(Start::Integer({i}))"),
            Some(Start::Boolean(b)) => format!("Some(Start::Boolean({b}))"),
        };
        let opt =
            |x: Option<f64>| x.map_or("None".to_owned(), |x| format!("Some({})", f64_literal(x)));
        let _ = writeln!(
            w,
            "    Variable {{ index: {}, name: {:?}, vr: {}, ty: VarType::{:?}, causality: Causality::{:?}, variability: Variability::{:?}, start: {start}, unit: {:?}, min: {}, max: {}, description: {:?}, known: {} }},",
            v.index, v.name, v.vr, k.ty, k.causality, k.variability, v.unit.as_deref().unwrap_or(""), opt(v.min), opt(v.max), v.description, v.known
        );
    }
    let _ = writeln!(w, "];\n");

    // Value reference → position: one dense table per type, offset by the type's smallest
    // value reference (fmi2GetReal/fmi2SetReal look every reference up on every step; a table
    // is one bounds check and one load where a `match` over sparse values is a compare chain).
    assert!(
        md.variables.len() < u8::MAX as usize,
        "more variables than the u8 tables hold"
    );
    for (ty, table) in [
        ("Real", "REAL"),
        ("Integer", "INTEGER"),
        ("Boolean", "BOOLEAN"),
    ] {
        let of_type: Vec<(usize, u32)> = md
            .variables
            .iter()
            .enumerate()
            .filter(|(_, v)| format!("{:?}", names::KNOWN[v.known].ty) == ty)
            .map(|(p, v)| (p, v.vr))
            .collect();
        let base = of_type.iter().map(|&(_, vr)| vr).min().unwrap_or(0);
        let len = of_type
            .iter()
            .map(|&(_, vr)| vr - base + 1)
            .max()
            .unwrap_or(0) as usize;
        let mut entries = vec![u8::MAX; len];
        for &(p, vr) in &of_type {
            entries[(vr - base) as usize] = p as u8;
        }
        let _ = writeln!(w, "const {table}_BASE: u32 = {base};");
        let _ = writeln!(w, "const {table}_POSITIONS: [u8; {len}] = {entries:?};");
    }
    let _ = writeln!(
        w,
        "/// The position in [`VARIABLES`] of the variable of type `ty` with value reference `vr`."
    );
    let _ = writeln!(
        w,
        "pub const fn position(ty: VarType, vr: u32) -> Option<usize> {{"
    );
    let _ = writeln!(
        w,
        "    let (base, table): (u32, &[u8]) = match ty {{\n        VarType::Real => (REAL_BASE, &REAL_POSITIONS),\n        VarType::Integer => (INTEGER_BASE, &INTEGER_POSITIONS),\n        VarType::Boolean => (BOOLEAN_BASE, &BOOLEAN_POSITIONS),\n    }};"
    );
    let _ = writeln!(
        w,
        "    if vr < base || (vr - base) as usize >= table.len() {{\n        return None;\n    }}\n    match table[(vr - base) as usize] {{\n        u8::MAX => None,\n        p => Some(p as usize),\n    }}\n}}\n"
    );

    for (name, list, doc) in [
        ("OUTPUTS", &md.outputs, "`ModelStructure/Outputs`: each output and the inputs it depends on directly at a communication point"),
        ("INITIAL_UNKNOWNS", &md.initial_unknowns, "`ModelStructure/InitialUnknowns`: each output and the knowns (inputs, parameters) it depends on in Initialization Mode"),
    ] {
        let _ = writeln!(w, "/// {doc} (positions in [`VARIABLES`]).");
        let _ = writeln!(w, "pub const {name}: [Unknown; {}] = [", list.len());
        for u in list {
            let _ = writeln!(w, "    Unknown {{ position: {}, dependencies: &{:?} }},", u.position, u.dependencies);
        }
        let _ = writeln!(w, "];\n");
    }
    o
}
