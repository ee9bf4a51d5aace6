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
    println!("cargo:rerun-if-changed={FMI3_MODEL_DESCRIPTION}");
    println!("cargo:rerun-if-env-changed=MRDAMPER_BLESS");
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
    // The FMI 3.0 description, generated from the same (checked) one: the committed copy must
    // be what it gives.
    match fmi3_model_description(&md) {
        Ok(fmi3) => check_committed_fmi3(&fmi3, &out_dir),
        Err(errors) => {
            let mut message = format!(
                "{MODEL_DESCRIPTION} has no FMI 3.0 translation ({} problem(s)):",
                errors.len()
            );
            for e in &errors {
                message.push_str("\n  - ");
                message.push_str(e);
            }
            fail(message)
        }
    }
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
    /// The type element's attributes as written (`unit`, `start`, ...), in order: the FMI 3.0
    /// description carries them over.
    type_attributes: Vec<(String, String)>,
    /// The comments before the variable in `<ModelVariables>`, but for its index comment.
    comments: Vec<String>,
}

struct Unknown {
    /// 0-based position in the variable list.
    position: usize,
    /// 0-based positions of the dependencies.
    dependencies: Vec<usize>,
    /// `dependenciesKind`, as written.
    kinds: Option<String>,
    /// The comments before the `<Unknown>`.
    comments: Vec<String>,
}

/// An element as written (attributes in order, child elements; no text, no comments): the
/// parts of the FMI 2.0 description whose FMI 3.0 syntax is the same.
#[derive(Clone)]
struct RawElement {
    name: String,
    attributes: Vec<(String, String)>,
    children: Vec<RawElement>,
}

impl RawElement {
    fn of(node: Node) -> RawElement {
        RawElement {
            name: node.tag_name().name().to_owned(),
            attributes: attributes_of(node),
            children: elements(node).map(RawElement::of).collect(),
        }
    }
}

struct ModelDescription {
    guid: String,
    model_name: String,
    /// `fmiModelDescription/@description` and `@version`, if given.
    description: Option<String>,
    version: Option<String>,
    model_identifier: String,
    generation_tool: String,
    start_time: f64,
    stop_time: f64,
    step_size: f64,
    log_categories: Vec<String>,
    variables: Vec<Variable>,
    outputs: Vec<Unknown>,
    initial_unknowns: Vec<Unknown>,
    /// The parameters each output depends on directly at a communication point, from
    /// `<VendorAnnotations>` ([`check_vendor_annotations`]): output position → parameter
    /// positions, in declaration order.
    output_parameters: BTreeMap<usize, Vec<usize>>,
    /// `<UnitDefinitions>`, `<LogCategories>` and `<DefaultExperiment>` as written.
    unit_definitions: RawElement,
    log_categories_element: RawElement,
    default_experiment: RawElement,
}

type Node<'a, 'i> = roxmltree::Node<'a, 'i>;

fn line(node: Node) -> u32 {
    node.document().text_pos_at(node.range().start).row
}

fn elements<'a, 'i>(node: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    node.children().filter(|c| c.is_element())
}

fn attr(node: Node, name: &str) -> Option<String> {
    node.attribute(name).map(str::to_owned)
}

fn attributes_of(node: Node) -> Vec<(String, String)> {
    node.attributes()
        .map(|a| (a.name().to_owned(), a.value().to_owned()))
        .collect()
}

/// The comments between `node` and the element before it, in order, trimmed; those that are
/// only a number (the ScalarVariable index comments) left out.
fn leading_comments(node: Node) -> Vec<String> {
    let mut comments: Vec<String> =
        std::iter::successors(node.prev_sibling(), |n| n.prev_sibling())
            .take_while(|n| !n.is_element())
            .filter(|n| n.is_comment())
            .map(|n| n.text().unwrap_or_default().trim().to_owned())
            .filter(|c| !c.is_empty() && !c.chars().all(|ch| ch.is_ascii_digit()))
            .collect();
    comments.reverse();
    comments
}

/// The problems found so far, each with the line of the element it is about.
struct Errors(Vec<String>);

impl Errors {
    fn at(&mut self, node: Node, msg: String) {
        self.0.push(format!("line {}: {msg}", line(node)));
    }
}

/// Every problem is collected, in the order of the checks below; the checks of the children
/// run only when all the required children are there.
fn check(text: &str) -> Result<ModelDescription, Vec<String>> {
    let doc = roxmltree::Document::parse(text).map_err(|e| vec![format!("XML: {e}")])?;
    let mut errors = Errors(Vec::new());
    let root = doc.root_element();
    if root.tag_name().name() != "fmiModelDescription" {
        errors.at(
            root,
            "the root element must be <fmiModelDescription>".into(),
        );
        return Err(errors.0);
    }
    let (guid, model_name, generation_tool) = check_root_attributes(root, &mut errors);
    let children = check_children(root, &mut errors);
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
        return Err(errors.0);
    };
    let model_identifier = check_cosimulation(cs, &mut errors);
    let units = check_unit_definitions(units_node, &mut errors);
    let log_categories = check_log_categories(log_node, &mut errors);
    let (start_time, stop_time, step_size) = check_default_experiment(experiment, &mut errors);
    let variables = check_variables(vars_node, &units, &mut errors);
    let (outputs, initial_unknowns) = check_model_structure(structure, &variables, &mut errors);
    let output_parameters = match children.get("VendorAnnotations") {
        Some(annotations) => check_vendor_annotations(*annotations, &variables, &mut errors),
        None => BTreeMap::new(),
    };

    if errors.0.is_empty() {
        Ok(ModelDescription {
            guid,
            model_name,
            description: attr(root, "description"),
            version: attr(root, "version"),
            model_identifier,
            generation_tool,
            start_time,
            stop_time,
            step_size,
            log_categories,
            variables,
            outputs,
            initial_unknowns,
            output_parameters,
            unit_definitions: RawElement::of(units_node),
            log_categories_element: RawElement::of(log_node),
            default_experiment: RawElement::of(experiment),
        })
    } else {
        Err(errors.0)
    }
}

/// The attributes of `<fmiModelDescription>`: (guid, modelName, generationTool).
fn check_root_attributes(root: Node, errors: &mut Errors) -> (String, String, String) {
    if root.attribute("fmiVersion") != Some("2.0") {
        errors.at(root, "fmiVersion must be \"2.0\"".into());
    }
    let guid = attr(root, "guid").unwrap_or_default();
    if !is_braced_guid(&guid) {
        errors.at(
            root,
            format!("guid {guid:?} must look like {{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}}"),
        );
    }
    let model_name = attr(root, "modelName").unwrap_or_default();
    if model_name.is_empty() {
        errors.at(root, "modelName is missing".into());
    }
    let generation_tool = attr(root, "generationTool").unwrap_or_default();
    if generation_tool.is_empty() {
        errors.at(root, "generationTool is missing".into());
    }
    if root.attribute("variableNamingConvention") != Some("flat") {
        errors.at(root, "variableNamingConvention must be \"flat\"".into());
    }
    if root.attribute("numberOfEventIndicators") != Some("0") {
        errors.at(
            root,
            "numberOfEventIndicators must be \"0\" (Co-Simulation only)".into(),
        );
    }
    (guid, model_name, generation_tool)
}

/// The children of `<fmiModelDescription>` by name: in the FMI 2.0 XSD's order (a sequence),
/// the required ones present, none the binary does not implement.
fn check_children<'a, 'i>(
    root: Node<'a, 'i>,
    errors: &mut Errors,
) -> HashMap<&'a str, Node<'a, 'i>> {
    let mut last = None;
    let mut children: HashMap<&str, Node> = HashMap::new();
    for child in elements(root) {
        let name = child.tag_name().name();
        match CHILD_ORDER.iter().position(|(n, _)| *n == name) {
            None => errors.at(
                child,
                format!("unexpected element <{name}> in <fmiModelDescription>"),
            ),
            Some(pos) => {
                if last.is_some_and(|l| pos <= l) {
                    errors.at(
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
            errors.at(root, format!("<{name}> is missing"));
        }
    }
    if let Some(me) = children.get("ModelExchange") {
        errors.at(
            *me,
            "<ModelExchange> is not implemented by the binary (Co-Simulation only)".into(),
        );
    }
    if children.contains_key("TypeDefinitions") {
        errors.at(
            root,
            "<TypeDefinitions> is not supported by build.rs (declare units on each variable)"
                .into(),
        );
    }
    children
}

/// `<CoSimulation>`: the capability flags the code implements, no children; its
/// modelIdentifier.
fn check_cosimulation(cs: Node, errors: &mut Errors) -> String {
    for (name, required, default) in names::CAPABILITIES {
        let value = cs.attribute(name).unwrap_or(default);
        if value != required {
            errors.at(cs, format!("<CoSimulation {name}=\"{value}\"> but the code implements {name}=\"{required}\""));
        }
    }
    let model_identifier = attr(cs, "modelIdentifier").unwrap_or_default();
    if elements(cs).next().is_some() {
        errors.at(
            cs,
            "<CoSimulation> must be empty (no SourceFiles: the FMU ships binaries)".into(),
        );
    }
    model_identifier
}

/// `<UnitDefinitions>`: each unit's display units by unit name.
fn check_unit_definitions(
    units_node: Node,
    errors: &mut Errors,
) -> HashMap<String, HashSet<String>> {
    let mut units: HashMap<String, HashSet<String>> = HashMap::new();
    for unit in elements(units_node) {
        if unit.tag_name().name() != "Unit" {
            errors.at(
                unit,
                format!(
                    "unexpected <{}> in <UnitDefinitions>",
                    unit.tag_name().name()
                ),
            );
            continue;
        }
        let Some(name) = unit.attribute("name") else {
            errors.at(unit, "<Unit> without name".into());
            continue;
        };
        let display = check_unit(unit, name, errors);
        if units.insert(name.to_owned(), display).is_some() {
            errors.at(unit, format!("unit {name:?} defined twice"));
        }
    }
    units
}

/// One `<Unit>`: exactly one `<BaseUnit>`, then its `<DisplayUnit>`s, whose names it returns.
fn check_unit(unit: Node, name: &str, errors: &mut Errors) -> HashSet<String> {
    let mut display = HashSet::new();
    let mut base_units = 0;
    for child in elements(unit) {
        match child.tag_name().name() {
            "BaseUnit" => {
                base_units += 1;
                if !display.is_empty() {
                    errors.at(
                        child,
                        format!("unit {name:?}: <BaseUnit> must come before <DisplayUnit>"),
                    );
                }
                check_base_unit(child, name, errors);
            }
            "DisplayUnit" => check_display_unit(child, name, &mut display, errors),
            other => errors.at(child, format!("unit {name:?}: unexpected <{other}>")),
        }
    }
    if base_units != 1 {
        errors.at(
            unit,
            format!("unit {name:?} needs exactly one <BaseUnit> (found {base_units})"),
        );
    }
    display
}

/// A `<BaseUnit>`: integer SI exponents, a numeric factor and offset.
fn check_base_unit(base: Node, name: &str, errors: &mut Errors) {
    for a in base.attributes() {
        if !BASE_UNIT_ATTRIBUTES.contains(&a.name()) {
            errors.at(
                base,
                format!("unit {name:?}: unknown BaseUnit attribute {:?}", a.name()),
            );
        } else if a.name() == "factor" || a.name() == "offset" {
            if a.value().parse::<f64>().map_or(true, |v| !v.is_finite()) {
                errors.at(base, format!("unit {name:?}: {} is not a number", a.name()));
            }
        } else if a.value().parse::<i32>().is_err() {
            errors.at(
                base,
                format!(
                    "unit {name:?}: exponent {}={:?} is not an integer",
                    a.name(),
                    a.value()
                ),
            );
        }
    }
}

/// A `<DisplayUnit>`: a name new to its unit (added to `display`) and a usable factor.
fn check_display_unit(child: Node, name: &str, display: &mut HashSet<String>, errors: &mut Errors) {
    let Some(d) = child.attribute("name") else {
        errors.at(child, format!("unit {name:?}: <DisplayUnit> without name"));
        return;
    };
    if !display.insert(d.to_owned()) {
        errors.at(
            child,
            format!("unit {name:?}: display unit {d:?} declared twice"),
        );
    }
    match child.attribute("factor").map(str::parse::<f64>) {
        Some(Ok(f)) if f.is_finite() && f != 0.0 => {}
        _ => errors.at(
            child,
            format!("unit {name:?}: display unit {d:?} needs a finite, non-zero factor"),
        ),
    }
}

/// `<LogCategories>`: exactly the categories the code logs to, each described once.
fn check_log_categories(log_node: Node, errors: &mut Errors) -> Vec<String> {
    let mut log_categories = Vec::new();
    for cat in elements(log_node) {
        let name = cat.attribute("name").unwrap_or_default().to_owned();
        if cat.tag_name().name() != "Category" || name.is_empty() {
            errors.at(
                cat,
                "<LogCategories> holds <Category name=\"...\"> elements only".into(),
            );
            continue;
        }
        if cat.attribute("description").unwrap_or_default().is_empty() {
            errors.at(cat, format!("log category {name:?} needs a description"));
        }
        if !names::LOG_CATEGORIES.contains(&name.as_str()) {
            errors.at(
                cat,
                format!(
                    "log category {name:?} is not one the code knows ({:?})",
                    names::LOG_CATEGORIES
                ),
            );
        }
        if log_categories.contains(&name) {
            errors.at(cat, format!("log category {name:?} declared twice"));
        }
        log_categories.push(name);
    }
    for known in names::LOG_CATEGORIES {
        if !log_categories.iter().any(|c| c == known) {
            errors.at(
                log_node,
                format!("log category {known:?}, which the code uses, is not declared"),
            );
        }
    }
    log_categories
}

/// `<DefaultExperiment>`: (startTime, stopTime, stepSize), an increasing interval and a
/// positive step.
fn check_default_experiment(experiment: Node, errors: &mut Errors) -> (f64, f64, f64) {
    let number = |node: Node, name: &str| node.attribute(name).and_then(|v| v.parse::<f64>().ok());
    let (start_time, stop_time, step_size) = (
        number(experiment, "startTime"),
        number(experiment, "stopTime"),
        number(experiment, "stepSize"),
    );
    match (start_time, stop_time, step_size) {
        (Some(a), Some(b), Some(h)) if a.is_finite() && b > a && h > 0.0 && h.is_finite() => {
            (a, b, h)
        }
        _ => {
            errors.at(
                experiment,
                "<DefaultExperiment> needs startTime < stopTime and stepSize > 0".into(),
            );
            (0.0, 1.0, 1.0)
        }
    }
}

/// What the variables declared so far use, to find the next one's duplicates.
#[derive(Default)]
struct Declared {
    /// Names → 1-based index.
    names: HashMap<String, usize>,
    /// (type, value reference) → name.
    value_references: HashMap<(VarType, u32), String>,
    /// Generated `VR_…` const → name.
    const_names: HashMap<String, String>,
}

/// `<ModelVariables>`: each `<ScalarVariable>` ([`check_variable`]), and every variable the
/// code implements declared.
fn check_variables(
    vars_node: Node,
    units: &HashMap<String, HashSet<String>>,
    errors: &mut Errors,
) -> Vec<Variable> {
    let mut declared = Declared::default();
    let variables = elements(vars_node)
        .enumerate()
        .filter_map(|(i, sv)| check_variable(sv, i + 1, units, &mut declared, errors))
        .collect();
    for k in &names::KNOWN {
        if !declared.names.contains_key(k.name) {
            errors.at(
                vars_node,
                format!(
                    "the code implements {:?} but <ModelVariables> does not declare it",
                    k.name
                ),
            );
        }
    }
    variables
}

/// One `<ScalarVariable>` (1-based `index`): its declaration, the code's side, the FMI 2.0
/// tables of causality, variability and initial, and its type element. `None` when a problem
/// leaves nothing further to check.
fn check_variable(
    sv: Node,
    index: usize,
    units: &HashMap<String, HashSet<String>>,
    declared: &mut Declared,
    errors: &mut Errors,
) -> Option<Variable> {
    if sv.tag_name().name() != "ScalarVariable" {
        errors.at(
            sv,
            format!("unexpected <{}> in <ModelVariables>", sv.tag_name().name()),
        );
        return None;
    }
    let name = sv.attribute("name").unwrap_or_default().to_owned();
    let here = format!("variable {index} {name:?}");
    if name.is_empty() {
        errors.at(sv, format!("{here}: no name"));
    }
    if declared.names.insert(name.clone(), index).is_some() {
        errors.at(sv, format!("{here}: the name is not unique"));
    }
    let description = sv.attribute("description").unwrap_or_default().to_owned();
    if description.trim().is_empty() {
        errors.at(sv, format!("{here}: no description"));
    }
    let vr = match sv.attribute("valueReference").map(str::parse::<u32>) {
        Some(Ok(vr)) => vr,
        _ => {
            errors.at(
                sv,
                format!("{here}: valueReference missing or not an unsigned 32-bit integer"),
            );
            return None;
        }
    };
    let causality = variable_causality(sv, &here, errors)?;
    let variability = variable_variability(sv, &here, errors)?;
    let (type_node, ty) = variable_type(sv, &here, errors)?;
    let known = check_known(sv, &here, &name, (ty, causality, variability), errors)?;
    check_unique(sv, &here, &name, (ty, vr), declared, errors);
    let initial_exact = check_initial(sv, &here, causality, variability, ty, errors);
    check_type_attributes(type_node, &here, ty, errors);
    let unit = check_unit_reference(type_node, &here, ty, units, errors);
    let (min, max) = check_bounds(type_node, &here, errors);
    let start = check_start(type_node, &here, (ty, causality), (min, max), errors);
    Some(Variable {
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
        type_attributes: attributes_of(type_node),
        comments: leading_comments(sv),
    })
}

/// `causality`, of those implemented (input, output, parameter).
fn variable_causality(sv: Node, here: &str, errors: &mut Errors) -> Option<Causality> {
    match sv.attribute("causality").unwrap_or("local") {
        "input" => Some(Causality::Input),
        "output" => Some(Causality::Output),
        "parameter" => Some(Causality::Parameter),
        other => {
            errors.at(
                sv,
                format!(
                    "{here}: causality {other:?} is not implemented (input, output, parameter)"
                ),
            );
            None
        }
    }
}

/// `variability`, of those implemented (fixed, tunable, continuous, discrete).
fn variable_variability(sv: Node, here: &str, errors: &mut Errors) -> Option<Variability> {
    match sv.attribute("variability").unwrap_or("continuous") {
        "fixed" => Some(Variability::Fixed),
        "tunable" => Some(Variability::Tunable),
        "continuous" => Some(Variability::Continuous),
        "discrete" => Some(Variability::Discrete),
        other => {
            errors.at(
                sv,
                format!(
                    "{here}: variability {other:?} is not implemented (fixed, tunable, continuous, discrete)"
                ),
            );
            None
        }
    }
}

/// The one type element and its type (Real, Integer, Boolean).
fn variable_type<'a, 'i>(
    sv: Node<'a, 'i>,
    here: &str,
    errors: &mut Errors,
) -> Option<(Node<'a, 'i>, VarType)> {
    let type_nodes: Vec<Node> = elements(sv).collect();
    let [type_node] = type_nodes[..] else {
        errors.at(
            sv,
            format!("{here}: needs exactly one type element (Real, Integer, Boolean)"),
        );
        return None;
    };
    let ty = match type_node.tag_name().name() {
        "Real" => VarType::Real,
        "Integer" => VarType::Integer,
        "Boolean" => VarType::Boolean,
        other => {
            errors.at(
                type_node,
                format!("{here}: type <{other}> is not implemented"),
            );
            return None;
        }
    };
    Some((type_node, ty))
}

/// The code's side: the variable's position in `names::KNOWN`, declared as the code
/// implements it.
fn check_known(
    sv: Node,
    here: &str,
    name: &str,
    (ty, causality, variability): (VarType, Causality, Variability),
    errors: &mut Errors,
) -> Option<usize> {
    let known = names::KNOWN.iter().position(|k| k.name == name);
    let Some(known) = known else {
        errors.at(
            sv,
            format!("{here}: the code does not know this name (src/fmi/names.rs)"),
        );
        return None;
    };
    let k: &Known = &names::KNOWN[known];
    if (k.ty, k.causality, k.variability) != (ty, causality, variability) {
        errors.at(sv, format!(
            "{here}: declared {} causality={:?} variability={:?} but the code implements {} causality={:?} variability={:?}",
            ty.xml_name(), causality.xml_name(), variability.xml_name(),
            k.ty.xml_name(), k.causality.xml_name(), k.variability.xml_name()));
    }
    Some(known)
}

/// The value reference unique within its type, the generated const unique.
fn check_unique(
    sv: Node,
    here: &str,
    name: &str,
    (ty, vr): (VarType, u32),
    declared: &mut Declared,
    errors: &mut Errors,
) {
    if let Some(other) = declared.value_references.insert((ty, vr), name.to_owned()) {
        errors.at(
            sv,
            format!(
                "{here}: valueReference {vr} of type {} is also used by {other:?}",
                ty.xml_name()
            ),
        );
    }
    let const_name = format!("VR_{}", name.to_uppercase());
    if let Some(other) = declared
        .const_names
        .insert(const_name.clone(), name.to_owned())
    {
        errors.at(
            sv,
            format!("{here}: generated const {const_name} collides with that of {other:?}"),
        );
    }
}

/// causality / variability / initial (FMI 2.0 tables); whether the variable is a known of
/// Initialization Mode (initial = "exact").
fn check_initial(
    sv: Node,
    here: &str,
    causality: Causality,
    variability: Variability,
    ty: VarType,
    errors: &mut Errors,
) -> bool {
    let initial_exact = match (causality, sv.attribute("initial")) {
        (Causality::Input, None) => true,
        (Causality::Input, Some(i)) => {
            errors.at(
                sv,
                format!("{here}: an input must not have initial (has {i:?})"),
            );
            true
        }
        (Causality::Parameter, None | Some("exact")) => true,
        (Causality::Parameter, Some(i)) => {
            errors.at(
                sv,
                format!("{here}: a parameter must have initial=\"exact\" (has {i:?})"),
            );
            true
        }
        (Causality::Output, None | Some("calculated")) => false,
        (Causality::Output, Some(i)) => {
            errors.at(sv, format!("{here}: outputs are calculated by the FMU: initial must be absent or \"calculated\" (has {i:?})"));
            false
        }
    };
    // Real outputs are continuous, the others (an Integer) discrete.
    let output_variability = if ty == VarType::Real {
        Variability::Continuous
    } else {
        Variability::Discrete
    };
    if causality == Causality::Output && variability != output_variability {
        errors.at(
            sv,
            format!(
                "{here}: a {} output must be {}",
                ty.xml_name(),
                output_variability.xml_name()
            ),
        );
    }
    if causality == Causality::Parameter && variability == Variability::Discrete {
        errors.at(sv, format!("{here}: a parameter must be fixed or tunable"));
    }
    if causality == Causality::Input && variability != Variability::Continuous {
        errors.at(sv, format!("{here}: an input must be continuous"));
    }
    if ty != VarType::Real && variability == Variability::Continuous {
        errors.at(sv, format!("{here}: only Real variables can be continuous"));
    }
    initial_exact
}

/// The type element's attributes: those of its type in FMI 2.0, without the unsupported ones.
fn check_type_attributes(type_node: Node, here: &str, ty: VarType, errors: &mut Errors) {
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
            errors.at(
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
            errors.at(
                type_node,
                format!("{here}: attribute {a:?} is not supported"),
            );
        }
    }
}

/// A Real's unit, defined in `<UnitDefinitions>`, and its displayUnit one of the unit's.
fn check_unit_reference(
    type_node: Node,
    here: &str,
    ty: VarType,
    units: &HashMap<String, HashSet<String>>,
    errors: &mut Errors,
) -> Option<String> {
    let unit = type_node.attribute("unit").map(str::to_owned);
    if ty == VarType::Real {
        match &unit {
            None => errors.at(type_node, format!("{here}: a Real needs a unit")),
            Some(u) => match units.get(u) {
                None => errors.at(
                    type_node,
                    format!("{here}: unit {u:?} is not in <UnitDefinitions>"),
                ),
                Some(display) => {
                    if let Some(d) = type_node.attribute("displayUnit") {
                        if !display.contains(d) {
                            errors.at(
                                type_node,
                                format!(
                                    "{here}: displayUnit {d:?} is not a <DisplayUnit> of {u:?}"
                                ),
                            );
                        }
                    }
                }
            },
        }
    }
    unit
}

/// (min, max): finite, min ≤ max.
fn check_bounds(type_node: Node, here: &str, errors: &mut Errors) -> (Option<f64>, Option<f64>) {
    let bound = |a: &str| -> Option<f64> {
        type_node
            .attribute(a)
            .map(|v| v.parse::<f64>().unwrap_or(f64::NAN))
    };
    let (min, max) = (bound("min"), bound("max"));
    for (a, v) in [("min", min), ("max", max)] {
        if v.is_some_and(|v| !v.is_finite()) {
            errors.at(type_node, format!("{here}: {a} is not a finite number"));
        }
    }
    if let (Some(lo), Some(hi)) = (min, max) {
        if lo > hi {
            errors.at(type_node, format!("{here}: min > max"));
        }
    }
    (min, max)
}

/// The start value: a valid finite value of the type, present exactly for inputs and
/// parameters, within [min, max].
fn check_start(
    type_node: Node,
    here: &str,
    (ty, causality): (VarType, Causality),
    (min, max): (Option<f64>, Option<f64>),
    errors: &mut Errors,
) -> Option<Start> {
    let start = type_node
        .attribute("start")
        .and_then(|s| parse_start(type_node, here, ty, s, errors));
    match (causality, start) {
        (Causality::Output, Some(_)) => errors.at(
            type_node,
            format!("{here}: a calculated output must not have a start value"),
        ),
        (Causality::Input | Causality::Parameter, None) => {
            errors.at(type_node, format!("{here}: needs a start value"))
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
            errors.at(
                type_node,
                format!("{here}: start {v} is outside [min, max]"),
            );
        }
    }
    start
}

/// The start attribute `s` as a finite value of type `ty`.
fn parse_start(
    type_node: Node,
    here: &str,
    ty: VarType,
    s: &str,
    errors: &mut Errors,
) -> Option<Start> {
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
        errors.at(
            type_node,
            format!(
                "{here}: start {s:?} is not a valid finite {}",
                ty.xml_name()
            ),
        );
    }
    parsed
}

/// `<ModelStructure>`: its children in order, no `<Derivatives>`, and (outputs, initial
/// unknowns), each list checked by [`Structure::unknowns`].
fn check_model_structure(
    structure: Node,
    variables: &[Variable],
    errors: &mut Errors,
) -> (Vec<Unknown>, Vec<Unknown>) {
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
            _ => errors.at(child, format!("<{name}> is unexpected or out of order in <ModelStructure> (Outputs, Derivatives, InitialUnknowns)")),
        }
    }
    if let Some(d) = structure_children.get("Derivatives") {
        errors.at(
            *d,
            "<Derivatives> must be empty: the FMU exposes no continuous states".into(),
        );
    }
    let s = Structure {
        node: structure,
        variables,
        position_of_index: variables
            .iter()
            .enumerate()
            .map(|(p, v)| (v.index, p))
            .collect(),
    };
    let inputs = Knowns {
        contains: &|p| s.causality_of(p) == Causality::Input,
        are: "an input",
    };
    let outputs = s.unknowns(
        structure_children.get("Outputs").copied(),
        "Outputs",
        &inputs,
        errors,
    );
    // FMI 2.0 §2.2.8: the knowns of Initialization Mode are the inputs and the variables with
    // initial = "exact" (here: the parameters).
    let initial_knowns = Knowns {
        contains: &|p| variables[p].initial_exact,
        are: "a known of Initialization Mode (an input or a variable with initial=\"exact\")",
    };
    let initial_unknowns = s.unknowns(
        structure_children.get("InitialUnknowns").copied(),
        "InitialUnknowns",
        &initial_knowns,
        errors,
    );
    (outputs, initial_unknowns)
}

/// What the unknowns of a list may depend on: the variables at the positions it contains,
/// described as `are` in messages.
struct Knowns<'k> {
    contains: &'k dyn Fn(usize) -> bool,
    are: &'k str,
}

/// The checked variables, for the lists of `<ModelStructure>`.
struct Structure<'v, 'a, 'i> {
    /// `<ModelStructure>`.
    node: Node<'a, 'i>,
    variables: &'v [Variable],
    /// 1-based ScalarVariable index → position in `variables`.
    position_of_index: HashMap<usize, usize>,
}

impl Structure<'_, '_, '_> {
    fn causality_of(&self, pos: usize) -> Causality {
        names::KNOWN[self.variables[pos].known].causality
    }

    /// One list of unknowns (`what`): each an output, once, in ascending index order, with
    /// explicit dependencies on `knowns`; every output listed.
    fn unknowns(
        &self,
        list: Option<Node>,
        what: &str,
        knowns: &Knowns,
        errors: &mut Errors,
    ) -> Vec<Unknown> {
        let Some(list) = list else {
            errors.at(self.node, format!("<ModelStructure><{what}> is missing"));
            return Vec::new();
        };
        let mut previous = 0;
        let out: Vec<Unknown> = elements(list)
            .filter_map(|u| self.unknown(u, what, &mut previous, knowns, errors))
            .collect();
        let listed: BTreeSet<usize> = out.iter().map(|u| u.position).collect();
        for (p, v) in self.variables.iter().enumerate() {
            if self.causality_of(p) == Causality::Output && !listed.contains(&p) {
                errors.at(
                    list,
                    format!(
                        "output {:?} (index {}) is missing from <{what}>",
                        v.name, v.index
                    ),
                );
            }
        }
        out
    }

    /// One `<Unknown>` of the list `what`, after the one of index `previous`.
    fn unknown(
        &self,
        u: Node,
        what: &str,
        previous: &mut usize,
        knowns: &Knowns,
        errors: &mut Errors,
    ) -> Option<Unknown> {
        if u.tag_name().name() != "Unknown" {
            errors.at(
                u,
                format!("unexpected <{}> in <{what}>", u.tag_name().name()),
            );
            return None;
        }
        let index = u.attribute("index").and_then(|v| v.parse::<usize>().ok());
        let Some(position) = index.and_then(|i| self.position_of_index.get(&i).copied()) else {
            errors.at(
                u,
                format!(
                    "<{what}><Unknown index={:?}> is out of range 1..={}",
                    u.attribute("index").unwrap_or(""),
                    self.variables.len()
                ),
            );
            return None;
        };
        let index = self.variables[position].index;
        if self.causality_of(position) != Causality::Output {
            errors.at(
                u,
                format!(
                    "<{what}> index {index} ({:?}) is not an output",
                    self.variables[position].name
                ),
            );
        }
        if index <= *previous {
            errors.at(u, format!("<{what}> must list each unknown once, in ascending index order (index {index})"));
        }
        *previous = index;
        Some(Unknown {
            position,
            dependencies: self.dependencies(u, what, index, knowns, errors),
            kinds: attr(u, "dependenciesKind"),
            comments: leading_comments(u),
        })
    }

    /// The dependencies of the unknown `u` (ScalarVariable `index`): explicit, ascending,
    /// unique, each one of the knowns; dependenciesKind, if given, as long and of FMI 2.0's
    /// kinds. Positions in `variables`.
    fn dependencies(
        &self,
        u: Node,
        what: &str,
        index: usize,
        knowns: &Knowns,
        errors: &mut Errors,
    ) -> Vec<usize> {
        let mut dependencies = Vec::new();
        match u.attribute("dependencies") {
            None => errors.at(u, format!("<{what}> index {index}: give dependencies explicitly (absent means \"depends on everything\")")),
            Some(deps) => {
                let mut last_dep = 0;
                for d in deps.split_whitespace() {
                    let dep_position = d.parse::<usize>().ok().and_then(|i| self.position_of_index.get(&i).copied());
                    let Some(dp) = dep_position else {
                        errors.at(u, format!("<{what}> index {index}: dependency {d:?} is out of range 1..={}", self.variables.len()));
                        continue;
                    };
                    let di = self.variables[dp].index;
                    if di <= last_dep {
                        errors.at(u, format!("<{what}> index {index}: dependencies must be ascending and unique"));
                    }
                    last_dep = di;
                    if !(knowns.contains)(dp) {
                        errors.at(u, format!("<{what}> index {index}: dependency {di} ({:?}) is not {}", self.variables[dp].name, knowns.are));
                    }
                    dependencies.push(dp);
                }
            }
        }
        if let Some(kinds) = u.attribute("dependenciesKind") {
            let kinds: Vec<&str> = kinds.split_whitespace().collect();
            if kinds.len() != dependencies.len() {
                errors.at(u, format!("<{what}> index {index}: dependenciesKind and dependencies differ in length"));
            }
            for k in kinds {
                if !["dependent", "constant", "fixed", "tunable", "discrete"].contains(&k) {
                    errors.at(
                        u,
                        format!("<{what}> index {index}: unknown dependenciesKind {k:?}"),
                    );
                }
            }
        }
        dependencies
    }
}

/// The `<Tool>` of `<VendorAnnotations>` that this build reads.
const VENDOR_TOOL: &str = "mrdamper";

/// `<VendorAnnotations>`: exactly `<Tool name="mrdamper">` with one
/// `<OutputParameterDependencies>` of `<Output name="…" parameters="p q …"/>` elements, one
/// per output whose value at a communication point depends directly on parameters.
///
/// FMI 3.0 §2.4.8 counts the parameters among the knowns of `<Output>` dependencies, and an
/// unlisted real known means a partial derivative that is identically zero; FMI 2.0's knowns
/// there are inputs and states only, so the FMI 2.0 `<ModelStructure>` cannot hold them. The FMI
/// 3.0 `<Output>` lists them after its inputs; the code's side is checked by
/// `binding::tests` (a parameter changed at a communication point changes exactly these
/// outputs). Returns output position → parameter positions (declaration order, each once).
fn check_vendor_annotations(
    annotations: Node,
    variables: &[Variable],
    errors: &mut Errors,
) -> BTreeMap<usize, Vec<usize>> {
    let causality = |p: usize| names::KNOWN[variables[p].known].causality;
    let by_name: HashMap<&str, usize> = variables
        .iter()
        .enumerate()
        .map(|(p, v)| (v.name.as_str(), p))
        .collect();
    let mut out = BTreeMap::new();
    let tools: Vec<Node> = elements(annotations).collect();
    if tools.len() != 1
        || tools[0].tag_name().name() != "Tool"
        || tools[0].attribute("name") != Some(VENDOR_TOOL)
    {
        errors.at(
            annotations,
            format!("<VendorAnnotations> must hold exactly <Tool name=\"{VENDOR_TOOL}\"> (nothing else is read or translated to FMI 3.0)"),
        );
        return out;
    }
    let lists: Vec<Node> = elements(tools[0]).collect();
    if lists.len() != 1 || lists[0].tag_name().name() != "OutputParameterDependencies" {
        errors.at(
            tools[0],
            format!(
                "<Tool name=\"{VENDOR_TOOL}\"> must hold exactly <OutputParameterDependencies>"
            ),
        );
        return out;
    }
    for o in elements(lists[0]) {
        if o.tag_name().name() != "Output" {
            errors.at(
                o,
                format!(
                    "unexpected <{}> in <OutputParameterDependencies>",
                    o.tag_name().name()
                ),
            );
            continue;
        }
        let name = attr(o, "name").unwrap_or_default();
        let Some(&position) = by_name.get(name.as_str()) else {
            errors.at(o, format!("<Output name={name:?}>: no such variable"));
            continue;
        };
        if causality(position) != Causality::Output {
            errors.at(o, format!("<Output name={name:?}>: not an output"));
        }
        let mut parameters = Vec::new();
        for n in attr(o, "parameters").unwrap_or_default().split_whitespace() {
            match by_name.get(n) {
                None => errors.at(
                    o,
                    format!("<Output name={name:?}>: parameter {n:?} is no variable"),
                ),
                Some(&p) if causality(p) != Causality::Parameter => errors.at(
                    o,
                    format!("<Output name={name:?}>: {n:?} is not a parameter"),
                ),
                Some(&p) => {
                    if parameters.last().is_some_and(|&last| p <= last) {
                        errors.at(o, format!("<Output name={name:?}>: list the parameters once each, in declaration order ({n:?})"));
                    }
                    parameters.push(p);
                }
            }
        }
        if parameters.is_empty() {
            errors.at(
                o,
                format!("<Output name={name:?}>: no parameters (leave the output out instead)"),
            );
        }
        if out.insert(position, parameters).is_some() {
            errors.at(o, format!("<Output name={name:?}> is given twice"));
        }
    }
    out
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
    let _ = writeln!(
        w,
        "/// Value reference of the FMI 3.0 independent variable `{FMI3_TIME_NAME}` (the FMU's \
         time), which the FMI 2.0 description does not have ({FMI3_MODEL_DESCRIPTION})."
    );
    let _ = writeln!(w, "pub const FMI3_VR_TIME: u32 = {FMI3_TIME_VR};");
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
    let _ = writeln!(
        w,
        "/// `VendorAnnotations/Tool[@name=\"{VENDOR_TOOL}\"]/OutputParameterDependencies`: each output \
         that depends directly on parameters at a communication point, and those parameters \
         (positions in [`VARIABLES`]; the FMI 3.0 `<Output>` dependencies beyond [`OUTPUTS`]' \
         inputs)."
    );
    let _ = writeln!(
        w,
        "pub const OUTPUT_PARAMETERS: [(usize, &[usize]); {}] = [",
        md.output_parameters.len()
    );
    for (output, parameters) in &md.output_parameters {
        let _ = writeln!(w, "    ({output}, &{parameters:?}),");
    }
    let _ = writeln!(w, "];\n");
    o
}

// ---- The FMI 3.0 model description ------------------------------------------------------------
//
// Generated from the checked FMI 2.0 description (the one source), deterministically, and
// compared with the committed `modelDescription/fmi3/modelDescription.xml`: the build fails
// while they differ; `MRDAMPER_BLESS=1` writes the committed file instead.

/// The committed FMI 3.0 description (packaging/build_fmu.py puts it in MRDamper-fmi3.fmu).
const FMI3_MODEL_DESCRIPTION: &str = "modelDescription/fmi3/modelDescription.xml";

/// The independent variable that FMI 3.0 requires ("exactly one variable of an FMU must be
/// defined as independent", a floating-point variable without start); FMI 2.0 needs none and
/// the FMI 2.0 description declares none. Its value reference is free in the FMI 2.0
/// description (checked below) and the FMI 3.0 code answers `fmi3GetFloat64` for it with the
/// FMU's time. (The code's side of this would belong in src/fmi/names.rs.)
const FMI3_TIME_NAME: &str = "time";
const FMI3_TIME_VR: u32 = 999;
const FMI3_TIME_DESCRIPTION: &str = "Simulation time (the independent variable)";

/// Where the value of an FMI 3.0 `<CoSimulation>` attribute comes from.
enum Capability {
    /// The value `names::CAPABILITIES` requires of this FMI 2.0 attribute.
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
                     give its FMI 3.0 wording in FMI3_WORDING (build.rs)"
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
fn fmi3_model_description(md: &ModelDescription) -> Result<String, Vec<String>> {
    let mut w = Fmi3Writer {
        text: String::new(),
        errors: Vec::new(),
    };
    fmi3_check(md, &mut w.errors);
    fmi3_header(md, &mut w);
    fmi3_root(md, &mut w);
    fmi3_cosimulation(&mut w);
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
                "variable {} {:?}: the name is that of the FMI 3.0 independent variable (FMI3_TIME_NAME in build.rs)",
                v.index, v.name
            ));
        }
        if let Some(other) = by_vr.insert(v.vr, &v.name) {
            errors.push(format!(
                "variable {} {:?}: valueReference {} is also that of {other:?}; FMI 3.0 has one value-reference space for all types{}",
                v.index,
                v.name,
                v.vr,
                if other == FMI3_TIME_NAME { " (FMI3_TIME_VR in build.rs)" } else { "" }
            ));
        }
    }
    for u in &md.outputs {
        if u.kinds.is_some() && md.output_parameters.contains_key(&u.position) {
            errors.push(format!(
                "output {:?}: dependenciesKind together with parameter dependencies is not translated by build.rs",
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
    for (name, _, _) in names::CAPABILITIES {
        let translated = FMI3_CAPABILITIES
            .iter()
            .any(|(_, c)| matches!(c, Capability::Fmi2(n) if *n == name));
        let left_out = FMI2_ONLY_CAPABILITIES.iter().any(|(n, _)| *n == name);
        if translated == left_out {
            errors.push(format!(
                "capability {name:?} of src/fmi/names.rs must be either translated to FMI 3.0 \
                 (FMI3_CAPABILITIES in build.rs) or left out (FMI2_ONLY_CAPABILITIES)"
            ));
        }
    }
    for (name, c) in &FMI3_CAPABILITIES {
        if let Capability::Fmi2(n) = c {
            if !names::CAPABILITIES.iter().any(|(m, _, _)| m == n) {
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

fn fmi3_header(md: &ModelDescription, w: &mut Fmi3Writer) {
    let vrs_of = |ty: VarType| -> Vec<u32> {
        md.variables
            .iter()
            .filter(|v| names::KNOWN[v.known].ty == ty)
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
         dependencies are inputs only, as in FMI 2.0, although FMI 3.0 would also admit \
         parameters there (docs/fmi3.md).",
    );
    bullet(
        &mut body,
        "Comments are those of the FMI 2.0 file but for its index comments; descriptions and \
         comments in FMI 3.0 wording (FMI3_WORDING in build.rs).",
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

fn fmi3_cosimulation(w: &mut Fmi3Writer) {
    w.line(2, "<CoSimulation");
    let last = FMI3_CAPABILITIES.len() - 1;
    for (i, (name, source)) in FMI3_CAPABILITIES.iter().enumerate() {
        let value = match source {
            Capability::Fmi3Only(v) => *v,
            Capability::Fmi2(n) => names::CAPABILITIES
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
        let k = &names::KNOWN[v.known];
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
        Some(c) => first_difference(c, generated),
    };
    fail(format!(
        "{FMI3_MODEL_DESCRIPTION} is stale: it is generated from {MODEL_DESCRIPTION} by build.rs \
         and differs from what build.rs generates now ({difference}).\n  \
         The generated text is {}.\n  \
         Update it with `MRDAMPER_BLESS=1 cargo build` and commit it (never edit it by hand).",
        generated_copy.display()
    ))
}

/// Where `committed` and `generated` first differ, line by line.
fn first_difference(committed: &str, generated: &str) -> String {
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
