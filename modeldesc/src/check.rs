//! The checks of the FMI 2.0 description: every problem is collected with the line of the
//! element it is about, so that one build names them all.

use std::collections::{BTreeMap, BTreeSet, HashMap, HashSet};

use crate::names::{self, Causality, Known, VarType, Variability};

/// What the code implements: the side of the contract the description is checked against. A
/// parameter rather than [`names`] used directly, so that the tests can check small
/// descriptions against small tables.
#[derive(Clone, Copy, Debug)]
pub struct Code<'c> {
    /// Every variable the code implements; the description must declare each, as given.
    pub known: &'c [Known],
    /// The log categories the code emits or honours; the description must declare exactly
    /// these.
    pub log_categories: &'c [&'c str],
    /// The `<CoSimulation>` attributes the code implements: (name, required value, the
    /// standard's default for an absent attribute).
    pub capabilities: &'c [(&'c str, &'c str, &'c str)],
}

impl Code<'static> {
    /// The mrdamper crate's side: the tables of [`names`].
    pub fn mrdamper() -> Code<'static> {
        Code {
            known: &names::KNOWN,
            log_categories: &names::LOG_CATEGORIES,
            capabilities: &names::CAPABILITIES,
        }
    }
}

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

/// The attributes of a `<BaseUnit>`: the SI exponents, then factor and offset.
const BASE_UNIT_ATTRIBUTES: [&str; 10] = [
    "kg", "m", "s", "A", "K", "mol", "cd", "rad", "factor", "offset",
];

/// A start value, already parsed for its type.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Start {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

/// One checked `<ScalarVariable>`.
#[derive(Debug)]
pub(crate) struct Variable {
    /// 1-based ScalarVariable index.
    pub(crate) index: usize,
    pub(crate) name: String,
    pub(crate) vr: u32,
    pub(crate) description: String,
    /// Position in [`Code::known`].
    pub(crate) known: usize,
    pub(crate) start: Option<Start>,
    pub(crate) unit: Option<String>,
    pub(crate) min: Option<f64>,
    pub(crate) max: Option<f64>,
    pub(crate) initial_exact: bool,
    /// The type element's attributes as written (`unit`, `start`, ...), in order: the FMI 3.0
    /// description carries them over.
    pub(crate) type_attributes: Vec<(String, String)>,
    /// The comments before the variable in `<ModelVariables>`, but for its index comment.
    pub(crate) comments: Vec<String>,
}

/// One checked `<Unknown>` of `<Outputs>` or `<InitialUnknowns>`.
#[derive(Debug)]
pub(crate) struct Unknown {
    /// 0-based position in the variable list.
    pub(crate) position: usize,
    /// 0-based positions of the dependencies.
    pub(crate) dependencies: Vec<usize>,
    /// `dependenciesKind`, as written.
    pub(crate) kinds: Option<String>,
    /// The comments before the `<Unknown>`.
    pub(crate) comments: Vec<String>,
}

/// An element as written (attributes in order, child elements; no text, no comments): the
/// parts of the FMI 2.0 description whose FMI 3.0 syntax is the same.
#[derive(Clone, Debug)]
pub(crate) struct RawElement {
    pub(crate) name: String,
    pub(crate) attributes: Vec<(String, String)>,
    pub(crate) children: Vec<RawElement>,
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

/// A model description that passed [`check()`]: what the generators need of it.
#[derive(Debug)]
pub struct ModelDescription<'c> {
    /// What it was checked against (the generators look the variables up in it).
    pub(crate) code: Code<'c>,
    pub(crate) guid: String,
    pub(crate) model_name: String,
    /// `fmiModelDescription/@description` and `@version`, if given.
    pub(crate) description: Option<String>,
    pub(crate) version: Option<String>,
    /// `fmiModelDescription/@generationDateAndTime`, if given (an xs:dateTime in UTC).
    pub(crate) generation_date_and_time: Option<String>,
    pub(crate) model_identifier: String,
    pub(crate) generation_tool: String,
    pub(crate) start_time: f64,
    pub(crate) stop_time: f64,
    pub(crate) step_size: f64,
    pub(crate) log_categories: Vec<String>,
    pub(crate) variables: Vec<Variable>,
    pub(crate) outputs: Vec<Unknown>,
    pub(crate) initial_unknowns: Vec<Unknown>,
    /// The parameters each output depends on directly at a communication point, from
    /// `<VendorAnnotations>` ([`check_vendor_annotations`]): output position → parameter
    /// positions, in declaration order.
    pub(crate) output_parameters: BTreeMap<usize, Vec<usize>>,
    /// `<UnitDefinitions>`, `<LogCategories>` and `<DefaultExperiment>` as written.
    pub(crate) unit_definitions: RawElement,
    pub(crate) log_categories_element: RawElement,
    pub(crate) default_experiment: RawElement,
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

/// Checks the FMI 2.0 description `text` against the FMI 2.0 rules and against `code`.
///
/// Every problem is collected, in the order of the checks below, each as "line N: message"
/// (the line of the element it is about); the checks of the children run only when all the
/// required children are there.
pub fn check<'c>(text: &str, code: Code<'c>) -> Result<ModelDescription<'c>, Vec<String>> {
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
    let model_identifier = check_cosimulation(cs, code.capabilities, &mut errors);
    let units = check_unit_definitions(units_node, &mut errors);
    let log_categories = check_log_categories(log_node, code.log_categories, &mut errors);
    let (start_time, stop_time, step_size) = check_default_experiment(experiment, &mut errors);
    let variables = check_variables(vars_node, &units, code.known, &mut errors);
    let (outputs, initial_unknowns) =
        check_model_structure(structure, &variables, code.known, &mut errors);
    let output_parameters = match children.get("VendorAnnotations") {
        Some(annotations) => {
            check_vendor_annotations(*annotations, &variables, code.known, &mut errors)
        }
        None => BTreeMap::new(),
    };

    if errors.0.is_empty() {
        Ok(ModelDescription {
            code,
            guid,
            model_name,
            description: attr(root, "description"),
            version: attr(root, "version"),
            generation_date_and_time: attr(root, "generationDateAndTime"),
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
    if let Some(date) = root.attribute("generationDateAndTime") {
        if !is_utc_date_time(date) {
            errors.at(
                root,
                format!(
                    "generationDateAndTime {date:?} must be an xs:dateTime in UTC, \
                     YYYY-MM-DDThh:mm:ssZ"
                ),
            );
        }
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

/// Whether `text` is YYYY-MM-DDThh:mm:ssZ with the fields in range (xs:dateTime, UTC, no
/// fractional seconds: what importers display as the generation date).
fn is_utc_date_time(text: &str) -> bool {
    let b = text.as_bytes();
    let digits = |range: std::ops::Range<usize>| -> Option<u32> {
        let part = text.get(range)?;
        if part.bytes().all(|c| c.is_ascii_digit()) {
            part.parse().ok()
        } else {
            None
        }
    };
    if b.len() != 20
        || b[4] != b'-'
        || b[7] != b'-'
        || b[10] != b'T'
        || b[13] != b':'
        || b[16] != b':'
        || b[19] != b'Z'
    {
        return false;
    }
    let fields = (
        digits(0..4),
        digits(5..7),
        digits(8..10),
        digits(11..13),
        digits(14..16),
        digits(17..19),
    );
    let (Some(_), Some(month), Some(day), Some(hour), Some(minute), Some(second)) = fields else {
        return false;
    };
    (1..=12).contains(&month) && (1..=31).contains(&day) && hour < 24 && minute < 60 && second < 60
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
            "<TypeDefinitions> is not supported by modeldesc (declare units on each variable)"
                .into(),
        );
    }
    children
}

/// `<CoSimulation>`: the capability flags the code implements, no children; its
/// modelIdentifier.
fn check_cosimulation(
    cs: Node,
    capabilities: &[(&str, &str, &str)],
    errors: &mut Errors,
) -> String {
    for &(name, required, default) in capabilities {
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
fn check_log_categories(log_node: Node, code: &[&str], errors: &mut Errors) -> Vec<String> {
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
        if !code.contains(&name.as_str()) {
            errors.at(
                cat,
                format!("log category {name:?} is not one the code knows ({code:?})"),
            );
        }
        if log_categories.contains(&name) {
            errors.at(cat, format!("log category {name:?} declared twice"));
        }
        log_categories.push(name);
    }
    for &known in code {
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
    code: &[Known],
    errors: &mut Errors,
) -> Vec<Variable> {
    let mut declared = Declared::default();
    let variables = elements(vars_node)
        .enumerate()
        .filter_map(|(i, sv)| check_variable(sv, i + 1, units, code, &mut declared, errors))
        .collect();
    for k in code {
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
    code: &[Known],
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
    let known = check_known(sv, &here, &name, (ty, causality, variability), code, errors)?;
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

/// The code's side: the variable's position in `code`, declared as the code implements it.
fn check_known(
    sv: Node,
    here: &str,
    name: &str,
    (ty, causality, variability): (VarType, Causality, Variability),
    code: &[Known],
    errors: &mut Errors,
) -> Option<usize> {
    let known = code.iter().position(|k| k.name == name);
    let Some(known) = known else {
        errors.at(
            sv,
            format!("{here}: the code does not know this name (src/fmi/names.rs)"),
        );
        return None;
    };
    let k: &Known = &code[known];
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
    // continuous included: it is what an absent variability means
    if causality == Causality::Parameter
        && !matches!(variability, Variability::Fixed | Variability::Tunable)
    {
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
    code: &[Known],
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
        code,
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
    /// What [`Variable::known`] indexes.
    code: &'v [Known],
    /// 1-based ScalarVariable index → position in `variables`.
    position_of_index: HashMap<usize, usize>,
}

impl Structure<'_, '_, '_> {
    fn causality_of(&self, pos: usize) -> Causality {
        self.code[self.variables[pos].known].causality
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
pub(crate) const VENDOR_TOOL: &str = "mrdamper";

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
    code: &[Known],
    errors: &mut Errors,
) -> BTreeMap<usize, Vec<usize>> {
    let causality = |p: usize| code[variables[p].known].causality;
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

#[cfg(test)]
mod tests;
