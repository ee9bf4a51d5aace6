//! One test per rule: the fixture broken in one place, and the exact messages that gives.

use super::*;
use crate::fixture::{self, line_of, valid_with, VALID};

/// The problems `check` finds in `text` against `code`, without their "line N: " prefixes (the
/// tests of lines are [`a_variable_problem_is_on_the_line_of_its_scalar_variable`] and the
/// next ones).
fn problems_with(text: &str, code: Code) -> Vec<String> {
    match check(text, code) {
        Ok(_) => panic!("the checker accepts:\n{text}"),
        Err(problems) => problems
            .into_iter()
            .map(|p| match p.split_once(": ") {
                Some((line, message)) if line.starts_with("line ") => message.to_owned(),
                _ => p,
            })
            .collect(),
    }
}

fn problems(text: &str) -> Vec<String> {
    problems_with(text, fixture::code())
}

/// `text` gives exactly the problems `expected`, in that order.
fn assert_problems(text: &str, expected: &[&str]) {
    assert_eq!(problems(text), expected);
}

/// `text` gives the problem `expected`, among the others it leads to.
fn assert_problem(text: &str, expected: &str) {
    let found = problems(text);
    assert!(
        found.iter().any(|p| p == expected),
        "{expected:?} is not among {found:#?}"
    );
}

/// The fixture's code with `known` for the variable of the same name (or added).
fn known_with(known: Known) -> Vec<Known> {
    let mut table = fixture::KNOWN.to_vec();
    match table.iter_mut().find(|k| k.name == known.name) {
        Some(k) => *k = known,
        None => table.push(known),
    }
    table
}

fn code_of(known: &[Known]) -> Code<'_> {
    Code {
        known,
        ..fixture::code()
    }
}

/// A fixed Real parameter named `name`, bound to a plant parameter.
fn plant(name: &'static str) -> Known {
    Known {
        name,
        ty: VarType::Real,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        binding: names::Binding::Plant,
    }
}

/// [`VALID`] with `variable` appended to `<ModelVariables>` (index 6).
fn with_variable(variable: &str) -> String {
    valid_with(
        "  </ModelVariables>",
        &format!("    {variable}\n  </ModelVariables>"),
    )
}

// ---- the fixture ----------------------------------------------------------------------------

#[test]
fn the_fixture_passes_and_is_read_as_written() {
    let md = check(VALID, fixture::code()).unwrap_or_else(|p| panic!("{p:#?}"));
    assert_eq!(md.guid, "{01234567-89ab-cdef-0123-456789abcdef}");
    assert_eq!(md.model_name, "Tiny");
    assert_eq!(md.description.as_deref(), Some("A tiny model"));
    assert_eq!(md.version.as_deref(), Some("1.0"));
    assert_eq!(md.model_identifier, "MRDamper");
    assert_eq!(md.generation_tool, "hand");
    assert_eq!(
        (md.start_time, md.stop_time, md.step_size),
        (0.0, 2.0, 0.001)
    );
    assert_eq!(md.log_categories, ["logEvents", "logAll"]);
    let rows: Vec<(usize, &str, u32, usize, Option<Start>)> = md
        .variables
        .iter()
        .map(|v| (v.index, v.name.as_str(), v.vr, v.known, v.start))
        .collect();
    assert_eq!(
        rows,
        [
            (1, "x", 0, 0, Some(Start::Real(0.0))),
            (2, "F", 1, 1, None),
            (3, "k", 3, 2, Some(Start::Real(500.5))),
            (4, "on", 10, 3, Some(Start::Boolean(true))),
            (5, "mode", 20, 4, None),
        ]
    );
    let k = &md.variables[2];
    assert_eq!(
        (k.min, k.max, k.unit.as_deref()),
        (Some(0.0), Some(1e6), Some("N"))
    );
    assert_eq!(
        md.variables[0].comments,
        ["The input"],
        "index comments left out"
    );
    let initial_exact: Vec<bool> = md.variables.iter().map(|v| v.initial_exact).collect();
    assert_eq!(initial_exact, [true, false, true, true, false]);
    let lists = |list: &[Unknown]| -> Vec<(usize, Vec<usize>, Option<String>)> {
        list.iter()
            .map(|u| (u.position, u.dependencies.clone(), u.kinds.clone()))
            .collect()
    };
    assert_eq!(lists(&md.outputs), [(1, vec![0], None), (4, vec![], None)]);
    assert_eq!(md.outputs[0].comments, ["F follows x"]);
    assert_eq!(
        lists(&md.initial_unknowns),
        [
            (1, vec![0, 2], None),
            (4, vec![2, 3], Some("dependent dependent".to_owned()))
        ]
    );
    assert_eq!(md.output_parameters, BTreeMap::from([(1, vec![2])]));
}

#[test]
fn the_vendor_annotations_are_optional() {
    let start = VALID.find("  <VendorAnnotations>").unwrap();
    let end = VALID.find("  <ModelVariables>").unwrap();
    let text = format!("{}{}", &VALID[..start], &VALID[end..]);
    let md = check(&text, fixture::code()).unwrap_or_else(|p| panic!("{p:#?}"));
    assert!(md.output_parameters.is_empty());
}

#[test]
fn the_description_is_xml() {
    let problems = check("<fmiModelDescription", fixture::code()).unwrap_err();
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert!(problems[0].starts_with("XML: "), "{problems:?}");
}

#[test]
fn the_root_is_fmi_model_description() {
    assert_problems(
        "<fmuDescription/>",
        &["the root element must be <fmiModelDescription>"],
    );
}

// ---- lines ----------------------------------------------------------------------------------

#[test]
fn a_variable_problem_is_on_the_line_of_its_scalar_variable() {
    let text = valid_with(
        r#"name="k" valueReference="3""#,
        r#"name="k" valueReference="0""#,
    );
    assert_eq!(
        check(&text, fixture::code()).unwrap_err(),
        [format!(
            r#"line {}: variable 3 "k": valueReference 0 of type Real is also used by "x""#,
            line_of(&text, r#"name="k""#)
        )]
    );
}

#[test]
fn a_type_element_problem_is_on_the_line_of_the_type_element() {
    let text = valid_with(r#"<Real unit="N"/>"#, r#"<Real unit="kN"/>"#);
    assert_eq!(
        check(&text, fixture::code()).unwrap_err(),
        [format!(
            r#"line {}: variable 2 "F": unit "kN" is not in <UnitDefinitions>"#,
            line_of(&text, r#"unit="kN""#)
        )]
    );
}

#[test]
fn a_root_problem_is_on_the_line_of_the_root() {
    let text = valid_with(r#"fmiVersion="2.0""#, r#"fmiVersion="3.0""#);
    assert_eq!(
        check(&text, fixture::code()).unwrap_err(),
        [format!(
            r#"line {}: fmiVersion must be "2.0""#,
            line_of(&text, "<fmiModelDescription")
        )]
    );
}

// ---- <fmiModelDescription> ------------------------------------------------------------------

#[test]
fn the_fmi_version_is_2_0() {
    assert_problems(
        &valid_with(r#"fmiVersion="2.0""#, r#"fmiVersion="3.0""#),
        &[r#"fmiVersion must be "2.0""#],
    );
}

#[test]
fn the_guid_is_braced() {
    assert_problems(
        &valid_with(
            r#"guid="{01234567-89ab-cdef-0123-456789abcdef}""#,
            r#"guid="01234567-89ab-cdef-0123-456789abcdef""#,
        ),
        &[
            r#"guid "01234567-89ab-cdef-0123-456789abcdef" must look like {xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}"#,
        ],
    );
}

#[test]
fn the_guid_is_hexadecimal_in_groups_of_8_4_4_4_12() {
    for guid in [
        "{0123456g-89ab-cdef-0123-456789abcdef}",
        "{01234567-89ab-cdef-0123-456789abcde}",
        "{01234567-89abc-def0-123-456789abcdef}",
    ] {
        assert_problems(
            &valid_with(
                r#"guid="{01234567-89ab-cdef-0123-456789abcdef}""#,
                &format!(r#"guid="{guid}""#),
            ),
            &[&format!(
                r#"guid "{guid}" must look like {{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}}"#
            )],
        );
    }
}

#[test]
fn the_model_name_is_given() {
    assert_problems(
        &valid_with("  modelName=\"Tiny\"\n", ""),
        &["modelName is missing"],
    );
}

#[test]
fn the_generation_tool_is_given() {
    assert_problems(
        &valid_with(r#"generationTool="hand""#, r#"generationTool="""#),
        &["generationTool is missing"],
    );
}

#[test]
fn the_generation_date_is_a_utc_date_time() {
    let with_date = |date: &str| {
        valid_with(
            r#"generationTool="hand""#,
            &format!(r#"generationTool="hand" generationDateAndTime="{date}""#),
        )
    };
    let accepted = check(&with_date("2026-12-23T00:00:00Z"), fixture::code())
        .expect("a valid date is accepted");
    assert_eq!(
        accepted.generation_date_and_time.as_deref(),
        Some("2026-12-23T00:00:00Z")
    );
    for bad in [
        "2026-12-23",
        "2026-12-23 00:00:00Z",
        "2026-13-01T00:00:00Z",
        "2026-12-23T24:00:00Z",
        "2026-12-23T00:00:00+01:00",
        "yesterday",
    ] {
        assert_problems(
            &with_date(bad),
            &[&format!(
                "generationDateAndTime {bad:?} must be an xs:dateTime in UTC, YYYY-MM-DDThh:mm:ssZ"
            )],
        );
    }
}

#[test]
fn the_variable_names_are_flat() {
    assert_problems(
        &valid_with(
            r#"variableNamingConvention="flat""#,
            r#"variableNamingConvention="structured""#,
        ),
        &[r#"variableNamingConvention must be "flat""#],
    );
}

#[test]
fn there_are_no_event_indicators() {
    assert_problems(
        &valid_with(
            r#"numberOfEventIndicators="0""#,
            r#"numberOfEventIndicators="1""#,
        ),
        &[r#"numberOfEventIndicators must be "0" (Co-Simulation only)"#],
    );
}

#[test]
fn an_unknown_child_is_rejected() {
    assert_problems(
        &valid_with("  <ModelVariables>", "  <Extras/>\n  <ModelVariables>"),
        &["unexpected element <Extras> in <fmiModelDescription>"],
    );
}

const XSD_ORDER: &str = "ModelExchange, CoSimulation, UnitDefinitions, TypeDefinitions, \
                         LogCategories, DefaultExperiment, VendorAnnotations, ModelVariables, \
                         ModelStructure";

#[test]
fn the_children_are_in_the_xsd_order() {
    let experiment = r#"<DefaultExperiment startTime="0" stopTime="2" stepSize="0.001"/>"#;
    let text = valid_with(&format!("  {experiment}\n"), "").replacen(
        "</ModelStructure>\n",
        &format!("</ModelStructure>\n  {experiment}\n"),
        1,
    );
    assert_problems(
        &text,
        &[&format!(
            "<DefaultExperiment> is out of the FMI 2.0 XSD order (or repeated): expected {XSD_ORDER}"
        )],
    );
}

#[test]
fn a_child_is_not_repeated() {
    let experiment = r#"<DefaultExperiment startTime="0" stopTime="2" stepSize="0.001"/>"#;
    assert_problems(
        &valid_with(experiment, &format!("{experiment}{experiment}")),
        &[&format!(
            "<DefaultExperiment> is out of the FMI 2.0 XSD order (or repeated): expected {XSD_ORDER}"
        )],
    );
}

#[test]
fn a_required_child_is_there() {
    assert_problems(
        &valid_with(
            "  <DefaultExperiment startTime=\"0\" stopTime=\"2\" stepSize=\"0.001\"/>\n",
            "",
        ),
        &["<DefaultExperiment> is missing"],
    );
}

#[test]
fn model_exchange_is_not_implemented() {
    assert_problems(
        &valid_with(
            "  <CoSimulation",
            "  <ModelExchange modelIdentifier=\"MRDamper\"/>\n  <CoSimulation",
        ),
        &["<ModelExchange> is not implemented by the binary (Co-Simulation only)"],
    );
}

#[test]
fn type_definitions_are_not_supported() {
    assert_problems(
        &valid_with(
            "</UnitDefinitions>",
            "</UnitDefinitions>\n  <TypeDefinitions/>",
        ),
        &["<TypeDefinitions> is not supported by modeldesc (declare units on each variable)"],
    );
}

// ---- <CoSimulation> -------------------------------------------------------------------------

#[test]
fn a_capability_is_as_the_code_implements_it() {
    assert_problems(
        &valid_with(
            r#"canGetAndSetFMUstate="true""#,
            r#"canGetAndSetFMUstate="false""#,
        ),
        &[
            r#"<CoSimulation canGetAndSetFMUstate="false"> but the code implements canGetAndSetFMUstate="true""#,
        ],
    );
}

#[test]
fn an_absent_capability_is_the_standards_default() {
    assert_problems(
        &valid_with("\n    canSerializeFMUstate=\"true\"", ""),
        &[
            r#"<CoSimulation canSerializeFMUstate="false"> but the code implements canSerializeFMUstate="true""#,
        ],
    );
}

#[test]
fn the_model_identifier_is_the_binarys() {
    assert_problems(
        &valid_with(r#"modelIdentifier="MRDamper""#, r#"modelIdentifier="Tiny""#),
        &[
            r#"<CoSimulation modelIdentifier="Tiny"> but the code implements modelIdentifier="MRDamper""#,
        ],
    );
}

#[test]
fn co_simulation_has_no_source_files() {
    assert_problems(
        &valid_with(
            r#"canSerializeFMUstate="true"/>"#,
            r#"canSerializeFMUstate="true"><SourceFiles/></CoSimulation>"#,
        ),
        &["<CoSimulation> must be empty (no SourceFiles: the FMU ships binaries)"],
    );
}

// ---- <UnitDefinitions> ----------------------------------------------------------------------

const UNIT_S: &str = r#"<Unit name="s"><BaseUnit s="1"/></Unit>"#;

#[test]
fn unit_definitions_hold_units_only() {
    assert_problems(
        &valid_with(UNIT_S, &format!("{UNIT_S}<Quantity/>")),
        &["unexpected <Quantity> in <UnitDefinitions>"],
    );
}

#[test]
fn a_unit_has_a_name() {
    assert_problems(
        &valid_with(UNIT_S, r#"<Unit><BaseUnit s="1"/></Unit>"#),
        &["<Unit> without name"],
    );
}

#[test]
fn a_unit_is_defined_once() {
    assert_problems(
        &valid_with(UNIT_S, &format!("{UNIT_S}{UNIT_S}")),
        &[r#"unit "s" defined twice"#],
    );
}

#[test]
fn a_unit_has_exactly_one_base_unit() {
    assert_problems(
        &valid_with(UNIT_S, r#"<Unit name="s"></Unit>"#),
        &[r#"unit "s" needs exactly one <BaseUnit> (found 0)"#],
    );
    assert_problems(
        &valid_with(
            UNIT_S,
            r#"<Unit name="s"><BaseUnit s="1"/><BaseUnit s="1"/></Unit>"#,
        ),
        &[r#"unit "s" needs exactly one <BaseUnit> (found 2)"#],
    );
}

#[test]
fn the_base_unit_comes_before_the_display_units() {
    assert_problems(
        &valid_with(
            r#"<BaseUnit m="1"/><DisplayUnit name="mm" factor="1000"/>"#,
            r#"<DisplayUnit name="mm" factor="1000"/><BaseUnit m="1"/>"#,
        ),
        &[r#"unit "m": <BaseUnit> must come before <DisplayUnit>"#],
    );
}

#[test]
fn a_unit_holds_base_and_display_units_only() {
    assert_problems(
        &valid_with(UNIT_S, r#"<Unit name="s"><BaseUnit s="1"/><Alias/></Unit>"#),
        &[r#"unit "s": unexpected <Alias>"#],
    );
}

#[test]
fn a_base_unit_has_si_exponents_factor_and_offset_only() {
    assert_problems(
        &valid_with(r#"<BaseUnit s="1"/>"#, r#"<BaseUnit s="1" sr="1"/>"#),
        &[r#"unit "s": unknown BaseUnit attribute "sr""#],
    );
}

#[test]
fn a_base_unit_exponent_is_an_integer() {
    assert_problems(
        &valid_with(r#"s="-2""#, r#"s="-2.5""#),
        &[r#"unit "N": exponent s="-2.5" is not an integer"#],
    );
}

#[test]
fn a_base_unit_factor_and_offset_are_finite_numbers() {
    assert_problems(
        &valid_with(r#"<BaseUnit s="1"/>"#, r#"<BaseUnit s="1" factor="inf"/>"#),
        &[r#"unit "s": factor is not a number"#],
    );
    assert_problems(
        &valid_with(r#"<BaseUnit s="1"/>"#, r#"<BaseUnit s="1" offset="zero"/>"#),
        &[r#"unit "s": offset is not a number"#],
    );
}

#[test]
fn a_display_unit_has_a_name() {
    assert_problems(
        &valid_with(
            r#"<DisplayUnit name="mm" factor="1000"/>"#,
            r#"<DisplayUnit factor="1000"/>"#,
        ),
        &[
            r#"unit "m": <DisplayUnit> without name"#,
            r#"variable 1 "x": displayUnit "mm" is not a <DisplayUnit> of "m""#,
        ],
    );
}

#[test]
fn a_display_unit_is_declared_once() {
    let mm = r#"<DisplayUnit name="mm" factor="1000"/>"#;
    assert_problems(
        &valid_with(mm, &format!("{mm}{mm}")),
        &[r#"unit "m": display unit "mm" declared twice"#],
    );
}

#[test]
fn a_display_unit_has_a_finite_non_zero_factor() {
    for factor in [r#" factor="0""#, r#" factor="inf""#, ""] {
        assert_problems(
            &valid_with(r#" factor="1000""#, factor),
            &[r#"unit "m": display unit "mm" needs a finite, non-zero factor"#],
        );
    }
}

// ---- <LogCategories> ------------------------------------------------------------------------

const LOG_ALL: &str = r#"<Category name="logAll" description="Everything"/>"#;

#[test]
fn log_categories_hold_named_categories_only() {
    assert_problems(
        &valid_with(LOG_ALL, r#"<Category description="Everything"/>"#),
        &[
            r#"<LogCategories> holds <Category name="..."> elements only"#,
            r#"log category "logAll", which the code uses, is not declared"#,
        ],
    );
}

#[test]
fn a_log_category_is_described() {
    assert_problems(
        &valid_with(r#"description="Everything""#, r#"description="""#),
        &[r#"log category "logAll" needs a description"#],
    );
}

#[test]
fn a_log_category_is_one_the_code_knows() {
    assert_problems(
        &valid_with(
            LOG_ALL,
            &format!(r#"{LOG_ALL}<Category name="logDebug" description="Debug"/>"#),
        ),
        &[r#"log category "logDebug" is not one the code knows (["logEvents", "logAll"])"#],
    );
}

#[test]
fn a_log_category_is_declared_once() {
    assert_problems(
        &valid_with(LOG_ALL, &format!("{LOG_ALL}{LOG_ALL}")),
        &[r#"log category "logAll" declared twice"#],
    );
}

#[test]
fn every_log_category_of_the_code_is_declared() {
    assert_problems(
        &valid_with(LOG_ALL, ""),
        &[r#"log category "logAll", which the code uses, is not declared"#],
    );
}

// ---- <DefaultExperiment> --------------------------------------------------------------------

#[test]
fn the_default_experiment_is_an_interval_and_a_positive_step() {
    for (from, to) in [
        (r#"stopTime="2""#, r#"stopTime="0""#),
        (r#"stepSize="0.001""#, r#"stepSize="0""#),
        (r#"stepSize="0.001""#, r#"stepSize="inf""#),
        (r#"startTime="0""#, r#"startTime="-inf""#),
        (r#" stepSize="0.001""#, ""),
    ] {
        assert_problems(
            &valid_with(from, to),
            &["<DefaultExperiment> needs startTime < stopTime and stepSize > 0"],
        );
    }
}

// ---- <ModelVariables>: declarations ---------------------------------------------------------

#[test]
fn every_variable_of_the_code_is_declared() {
    let known = known_with(plant("c0"));
    assert_eq!(
        problems_with(VALID, code_of(&known)),
        [r#"the code implements "c0" but <ModelVariables> does not declare it"#]
    );
}

#[test]
fn model_variables_hold_scalar_variables_only() {
    assert_problems(
        &with_variable("<Variable/>"),
        &["unexpected <Variable> in <ModelVariables>"],
    );
}

#[test]
fn a_variable_has_a_name() {
    assert_problem(
        &valid_with(r#"name="on""#, r#"name="""#),
        r#"variable 4 "": no name"#,
    );
}

#[test]
fn a_variable_name_is_unique() {
    assert_problems(
        &with_variable(
            r#"<ScalarVariable name="on" valueReference="11" causality="parameter" variability="tunable" description="Again"><Boolean start="false"/></ScalarVariable>"#,
        ),
        &[
            r#"variable 6 "on": the name is not unique"#,
            r#"variable 6 "on": generated const VR_ON collides with that of "on""#,
        ],
    );
}

#[test]
fn a_variable_has_a_description() {
    assert_problems(
        &valid_with(r#"description="Mode""#, r#"description=" ""#),
        &[r#"variable 5 "mode": no description"#],
    );
}

#[test]
fn a_value_reference_is_an_unsigned_32_bit_integer() {
    for vr in [
        r#"valueReference="-1""#,
        r#"valueReference="4294967296""#,
        "",
    ] {
        assert_problem(
            &valid_with(r#"valueReference="20""#, vr),
            r#"variable 5 "mode": valueReference missing or not an unsigned 32-bit integer"#,
        );
    }
}

#[test]
fn a_value_reference_is_unique_within_its_type() {
    assert_problems(
        &valid_with(
            r#"name="k" valueReference="3""#,
            r#"name="k" valueReference="0""#,
        ),
        &[r#"variable 3 "k": valueReference 0 of type Real is also used by "x""#],
    );
}

#[test]
fn value_references_of_different_types_may_coincide_in_fmi_2_0() {
    // (the FMI 3.0 translation rejects it: fmi3::tests)
    let text = valid_with(r#"valueReference="10""#, r#"valueReference="0""#);
    assert!(check(&text, fixture::code()).is_ok());
}

#[test]
fn the_generated_consts_do_not_collide() {
    let known = known_with(plant("X"));
    let text = with_variable(
        r#"<ScalarVariable name="X" valueReference="30" causality="parameter" variability="fixed" description="Big x"><Real unit="m" start="1"/></ScalarVariable>"#,
    );
    assert_eq!(
        problems_with(&text, code_of(&known)),
        [r#"variable 6 "X": generated const VR_X collides with that of "x""#]
    );
}

#[test]
fn a_variable_is_one_the_code_knows() {
    assert_problems(
        &with_variable(
            r#"<ScalarVariable name="c0" valueReference="30" causality="parameter" variability="fixed" description="Damping"><Real unit="N" start="1"/></ScalarVariable>"#,
        ),
        &[r#"variable 6 "c0": the code does not know this name (src/fmi/names.rs)"#],
    );
}

#[test]
fn a_variable_is_declared_as_the_code_implements_it() {
    assert_problems(
        &valid_with(r#"variability="fixed""#, r#"variability="tunable""#),
        &[
            r#"variable 3 "k": declared Real causality="parameter" variability="tunable" but the code implements Real causality="parameter" variability="fixed""#,
        ],
    );
    assert_problems(
        &valid_with("<Integer/>", r#"<Boolean/>"#),
        &[
            r#"variable 5 "mode": declared Boolean causality="output" variability="discrete" but the code implements Integer causality="output" variability="discrete""#,
        ],
    );
}

#[test]
fn a_causality_is_one_the_fmu_implements() {
    // "local" is also what an absent causality means
    for (causality, shown) in [
        (r#" causality="local""#, "local"),
        (r#" causality="calculatedParameter""#, "calculatedParameter"),
        ("", "local"),
    ] {
        assert_problem(
            &valid_with(r#" causality="input""#, causality),
            &format!(
                r#"variable 1 "x": causality "{shown}" is not implemented (input, output, parameter)"#
            ),
        );
    }
}

#[test]
fn a_variability_is_one_the_fmu_implements() {
    assert_problem(
        &valid_with(r#"variability="discrete""#, r#"variability="constant""#),
        r#"variable 5 "mode": variability "constant" is not implemented (fixed, tunable, continuous, discrete)"#,
    );
}

#[test]
fn a_variable_has_one_type_element() {
    assert_problem(
        &valid_with("<Integer/>", "<Integer/><Integer/>"),
        r#"variable 5 "mode": needs exactly one type element (Real, Integer, Boolean)"#,
    );
    assert_problem(
        &valid_with("<Integer/>", ""),
        r#"variable 5 "mode": needs exactly one type element (Real, Integer, Boolean)"#,
    );
}

#[test]
fn a_type_is_one_the_fmu_implements() {
    assert_problem(
        &valid_with("<Integer/>", "<String/>"),
        r#"variable 5 "mode": type <String> is not implemented"#,
    );
}

// ---- <ModelVariables>: the FMI 2.0 tables of causality, variability and initial -------------
//
// With the code declaring the same combination, so that the message is the standard's rule and
// not the disagreement with the code.

#[test]
fn a_parameter_is_fixed_or_tunable() {
    for variability in [Variability::Continuous, Variability::Discrete] {
        let known = known_with(Known {
            variability,
            ..plant("k")
        });
        let text = valid_with(
            r#"variability="fixed""#,
            &format!(r#"variability="{}""#, variability.xml_name()),
        );
        assert_eq!(
            problems_with(&text, code_of(&known)),
            [r#"variable 3 "k": a parameter must be fixed or tunable"#]
        );
    }
}

#[test]
fn a_parameter_without_variability_is_continuous_and_rejected() {
    let known = known_with(Known {
        variability: Variability::Continuous,
        ..plant("k")
    });
    let text = valid_with(r#" variability="fixed""#, "");
    assert_eq!(
        problems_with(&text, code_of(&known)),
        [r#"variable 3 "k": a parameter must be fixed or tunable"#]
    );
}

#[test]
fn an_input_is_continuous() {
    let known = known_with(Known {
        variability: Variability::Tunable,
        ..fixture::KNOWN[0]
    });
    let text = valid_with(
        r#"causality="input""#,
        r#"causality="input" variability="tunable""#,
    );
    assert_eq!(
        problems_with(&text, code_of(&known)),
        [r#"variable 1 "x": an input must be continuous"#]
    );
}

#[test]
fn a_real_output_is_continuous() {
    let known = known_with(Known {
        variability: Variability::Discrete,
        ..fixture::KNOWN[1]
    });
    let text = valid_with(
        r#"causality="output" description="Force""#,
        r#"causality="output" variability="discrete" description="Force""#,
    );
    assert_eq!(
        problems_with(&text, code_of(&known)),
        [r#"variable 2 "F": a Real output must be continuous"#]
    );
}

#[test]
fn an_integer_output_is_discrete_and_only_reals_are_continuous() {
    let known = known_with(Known {
        variability: Variability::Continuous,
        ..fixture::KNOWN[4]
    });
    let text = valid_with(r#"variability="discrete""#, r#"variability="continuous""#);
    assert_eq!(
        problems_with(&text, code_of(&known)),
        [
            r#"variable 5 "mode": a Integer output must be discrete"#,
            r#"variable 5 "mode": only Real variables can be continuous"#,
        ]
    );
}

#[test]
fn an_input_has_no_initial() {
    assert_problems(
        &valid_with(
            r#"causality="input""#,
            r#"causality="input" initial="exact""#,
        ),
        &[r#"variable 1 "x": an input must not have initial (has "exact")"#],
    );
}

#[test]
fn a_parameter_is_exact() {
    assert_problems(
        &valid_with(
            r#"variability="fixed""#,
            r#"variability="fixed" initial="approx""#,
        ),
        &[r#"variable 3 "k": a parameter must have initial="exact" (has "approx")"#],
    );
    let text = valid_with(
        r#"variability="fixed""#,
        r#"variability="fixed" initial="exact""#,
    );
    assert!(check(&text, fixture::code()).is_ok());
}

#[test]
fn an_output_is_calculated() {
    assert_problems(
        &valid_with(
            r#"causality="output" description="Force""#,
            r#"causality="output" initial="exact" description="Force""#,
        ),
        &[
            r#"variable 2 "F": outputs are calculated by the FMU: initial must be absent or "calculated" (has "exact")"#,
        ],
    );
    let text = valid_with(
        r#"causality="output" description="Force""#,
        r#"causality="output" initial="calculated" description="Force""#,
    );
    assert!(check(&text, fixture::code()).is_ok());
}

// ---- the type element -----------------------------------------------------------------------

#[test]
fn a_type_element_has_the_attributes_of_its_type_only() {
    assert_problems(
        &valid_with("<Integer/>", r#"<Integer unit="m"/>"#),
        &[r#"variable 5 "mode": attribute "unit" is not allowed on <Integer>"#],
    );
    assert_problems(
        &valid_with(
            r#"<Boolean start="true"/>"#,
            r#"<Boolean start="true" min="0"/>"#,
        ),
        &[r#"variable 4 "on": attribute "min" is not allowed on <Boolean>"#],
    );
}

#[test]
fn declared_types_derivatives_and_reinit_are_not_supported() {
    for a in ["declaredType", "derivative", "reinit"] {
        assert_problems(
            &valid_with(
                r#"<Real unit="N"/>"#,
                &format!(r#"<Real unit="N" {a}="1"/>"#),
            ),
            &[&format!(
                r#"variable 2 "F": attribute "{a}" is not supported"#
            )],
        );
    }
}

#[test]
fn a_real_has_a_unit() {
    assert_problems(
        &valid_with(r#"<Real unit="N"/>"#, "<Real/>"),
        &[r#"variable 2 "F": a Real needs a unit"#],
    );
}

#[test]
fn a_unit_is_one_of_the_unit_definitions() {
    assert_problems(
        &valid_with(r#"<Real unit="N"/>"#, r#"<Real unit="kN"/>"#),
        &[r#"variable 2 "F": unit "kN" is not in <UnitDefinitions>"#],
    );
}

#[test]
fn a_display_unit_is_one_of_its_units() {
    assert_problems(
        &valid_with(r#"displayUnit="mm""#, r#"displayUnit="cm""#),
        &[r#"variable 1 "x": displayUnit "cm" is not a <DisplayUnit> of "m""#],
    );
}

#[test]
fn the_bounds_are_finite_numbers() {
    assert_problems(
        &valid_with(r#"min="0""#, r#"min="-inf""#),
        &[r#"variable 3 "k": min is not a finite number"#],
    );
    assert_problems(
        &valid_with(r#"max="1e6""#, r#"max="big""#),
        &[r#"variable 3 "k": max is not a finite number"#],
    );
}

#[test]
fn min_is_not_above_max() {
    assert_problems(
        &valid_with(r#"min="0" max="1e6""#, r#"min="400" max="300""#),
        &[
            r#"variable 3 "k": min > max"#,
            r#"variable 3 "k": start 500.5 is outside [min, max]"#,
        ],
    );
}

#[test]
fn the_start_is_within_the_bounds() {
    assert_problems(
        &valid_with(r#"start="500.5""#, r#"start="-1""#),
        &[r#"variable 3 "k": start -1 is outside [min, max]"#],
    );
    assert_problems(
        &valid_with(r#"start="500.5""#, r#"start="2e6""#),
        &[r#"variable 3 "k": start 2000000 is outside [min, max]"#],
    );
}

#[test]
fn a_calculated_output_has_no_start() {
    assert_problems(
        &valid_with(r#"<Real unit="N"/>"#, r#"<Real unit="N" start="0"/>"#),
        &[r#"variable 2 "F": a calculated output must not have a start value"#],
    );
}

#[test]
fn inputs_and_parameters_have_a_start() {
    assert_problems(
        &valid_with(r#"<Boolean start="true"/>"#, "<Boolean/>"),
        &[r#"variable 4 "on": needs a start value"#],
    );
    assert_problems(
        &valid_with(r#" start="0""#, ""),
        &[r#"variable 1 "x": needs a start value"#],
    );
}

#[test]
fn a_start_is_a_finite_value_of_its_type() {
    // an unreadable start counts as none: the second message
    for (from, to, problems) in [
        (
            r#"start="true""#,
            r#"start="yes""#,
            [
                r#"variable 4 "on": start "yes" is not a valid finite Boolean"#,
                r#"variable 4 "on": needs a start value"#,
            ],
        ),
        (
            r#"start="500.5""#,
            r#"start="NaN""#,
            [
                r#"variable 3 "k": start "NaN" is not a valid finite Real"#,
                r#"variable 3 "k": needs a start value"#,
            ],
        ),
        (
            r#"start="500.5""#,
            r#"start="inf""#,
            [
                r#"variable 3 "k": start "inf" is not a valid finite Real"#,
                r#"variable 3 "k": needs a start value"#,
            ],
        ),
    ] {
        assert_problems(&valid_with(from, to), &problems);
    }
}

#[test]
fn an_integer_start_is_a_32_bit_integer() {
    let known = known_with(Known {
        ty: VarType::Integer,
        ..plant("n")
    });
    let variable = |start: &str| {
        with_variable(&format!(
            r#"<ScalarVariable name="n" valueReference="30" causality="parameter" variability="fixed" description="Count"><Integer start="{start}"/></ScalarVariable>"#
        ))
    };
    assert!(check(&variable("-2147483648"), code_of(&known)).is_ok());
    assert_eq!(
        problems_with(&variable("2147483648"), code_of(&known)),
        [
            r#"variable 6 "n": start "2147483648" is not a valid finite Integer"#,
            r#"variable 6 "n": needs a start value"#,
        ]
    );
}

#[test]
fn boolean_starts_are_true_false_1_or_0() {
    for (start, value) in [("true", true), ("1", true), ("false", false), ("0", false)] {
        let text = valid_with(r#"start="true""#, &format!(r#"start="{start}""#));
        let md = check(&text, fixture::code()).unwrap_or_else(|p| panic!("{p:#?}"));
        assert_eq!(md.variables[3].start, Some(Start::Boolean(value)));
    }
}

// ---- <ModelStructure> -----------------------------------------------------------------------

#[test]
fn model_structure_holds_its_lists_in_order() {
    assert_problems(
        &valid_with("    </Outputs>\n", "    </Outputs>\n    <Events/>\n"),
        &["<Events> is unexpected or out of order in <ModelStructure> (Outputs, Derivatives, InitialUnknowns)"],
    );
    assert_problems(
        &valid_with("    </InitialUnknowns>\n", "    </InitialUnknowns>\n    <Derivatives/>\n"),
        &["<Derivatives> is unexpected or out of order in <ModelStructure> (Outputs, Derivatives, InitialUnknowns)"],
    );
}

#[test]
fn there_are_no_derivatives() {
    assert_problems(
        &valid_with("    </Outputs>\n", "    </Outputs>\n    <Derivatives/>\n"),
        &["<Derivatives> must be empty: the FMU exposes no continuous states"],
    );
}

#[test]
fn both_lists_are_there() {
    let start = VALID.find("    <Outputs>").unwrap();
    let end = VALID.find("    <InitialUnknowns>").unwrap();
    let text = format!("{}{}", &VALID[..start], &VALID[end..]);
    assert_problems(&text, &["<ModelStructure><Outputs> is missing"]);
}

#[test]
fn every_output_is_listed() {
    assert_problems(
        &valid_with("      <Unknown index=\"5\" dependencies=\"\"/>\n", ""),
        &[r#"output "mode" (index 5) is missing from <Outputs>"#],
    );
}

#[test]
fn a_list_holds_unknowns_only() {
    assert_problems(
        &valid_with(
            "    </Outputs>",
            "      <Output index=\"5\"/>\n    </Outputs>",
        ),
        &["unexpected <Output> in <Outputs>"],
    );
}

#[test]
fn an_unknown_is_a_variable() {
    assert_problems(
        &valid_with(
            r#"<Unknown index="5" dependencies=""/>"#,
            r#"<Unknown index="9" dependencies=""/>"#,
        ),
        &[
            r#"<Outputs><Unknown index="9"> is out of range 1..=5"#,
            r#"output "mode" (index 5) is missing from <Outputs>"#,
        ],
    );
}

#[test]
fn an_unknown_is_an_output() {
    assert_problems(
        &valid_with(
            r#"<Unknown index="5" dependencies="3 4""#,
            "<Unknown index=\"3\" dependencies=\"\"/>\n      <Unknown index=\"5\" dependencies=\"3 4\"",
        ),
        &[r#"<InitialUnknowns> index 3 ("k") is not an output"#],
    );
}

#[test]
fn the_unknowns_are_ascending_and_unique() {
    assert_problems(
        &valid_with(
            "      <Unknown index=\"2\" dependencies=\"1\"/>\n      <Unknown index=\"5\" dependencies=\"\"/>",
            "      <Unknown index=\"5\" dependencies=\"\"/>\n      <Unknown index=\"2\" dependencies=\"1\"/>",
        ),
        &["<Outputs> must list each unknown once, in ascending index order (index 2)"],
    );
    assert_problems(
        &valid_with(
            r#"<Unknown index="5" dependencies=""/>"#,
            r#"<Unknown index="5" dependencies=""/><Unknown index="5" dependencies=""/>"#,
        ),
        &["<Outputs> must list each unknown once, in ascending index order (index 5)"],
    );
}

#[test]
fn dependencies_are_explicit() {
    assert_problems(
        &valid_with(
            r#"<Unknown index="5" dependencies=""/>"#,
            r#"<Unknown index="5"/>"#,
        ),
        &[
            r#"<Outputs> index 5: give dependencies explicitly (absent means "depends on everything")"#,
        ],
    );
}

#[test]
fn a_dependency_is_a_variable() {
    assert_problems(
        &valid_with(r#"dependencies="1"/>"#, r#"dependencies="7"/>"#),
        &[r#"<Outputs> index 2: dependency "7" is out of range 1..=5"#],
    );
    assert_problems(
        &valid_with(r#"dependencies="1"/>"#, r#"dependencies="one"/>"#),
        &[r#"<Outputs> index 2: dependency "one" is out of range 1..=5"#],
    );
}

#[test]
fn dependencies_are_ascending_and_unique() {
    for deps in ["3 1", "1 1"] {
        assert_problems(
            &valid_with(
                r#"dependencies="1 3""#,
                &format!(r#"dependencies="{deps}""#),
            ),
            &["<InitialUnknowns> index 2: dependencies must be ascending and unique"],
        );
    }
}

#[test]
fn an_output_depends_on_inputs_only() {
    assert_problems(
        &valid_with(r#"dependencies="1"/>"#, r#"dependencies="1 3"/>"#),
        &[r#"<Outputs> index 2: dependency 3 ("k") is not an input"#],
    );
}

#[test]
fn an_initial_unknown_depends_on_knowns_of_initialization_mode_only() {
    assert_problems(
        &valid_with(r#"dependencies="1 3""#, r#"dependencies="1 2""#),
        &[
            r#"<InitialUnknowns> index 2: dependency 2 ("F") is not a known of Initialization Mode (an input or a variable with initial="exact")"#,
        ],
    );
}

#[test]
fn dependencies_kind_is_as_long_as_dependencies() {
    assert_problems(
        &valid_with(
            r#"dependenciesKind="dependent dependent""#,
            r#"dependenciesKind="dependent""#,
        ),
        &["<InitialUnknowns> index 5: dependenciesKind and dependencies differ in length"],
    );
}

#[test]
fn dependencies_kind_is_one_of_fmi_2_0s() {
    assert_problems(
        &valid_with(
            r#"dependenciesKind="dependent dependent""#,
            r#"dependenciesKind="dependent sometimes""#,
        ),
        &[r#"<InitialUnknowns> index 5: unknown dependenciesKind "sometimes""#],
    );
}

// ---- <VendorAnnotations> --------------------------------------------------------------------

const OUTPUT_F: &str = r#"<Output name="F" parameters="k"/>"#;

#[test]
fn vendor_annotations_hold_the_mrdamper_tool_only() {
    assert_problems(
        &valid_with(r#"<Tool name="mrdamper">"#, r#"<Tool name="other">"#),
        &[
            r#"<VendorAnnotations> must hold exactly <Tool name="mrdamper"> (nothing else is read or translated to FMI 3.0)"#,
        ],
    );
}

#[test]
fn the_tool_holds_output_parameter_dependencies_only() {
    assert_problems(
        &valid_with(
            "      </OutputParameterDependencies>",
            "      </OutputParameterDependencies>\n      <Notes/>",
        ),
        &[r#"<Tool name="mrdamper"> must hold exactly <OutputParameterDependencies>"#],
    );
}

#[test]
fn output_parameter_dependencies_hold_outputs_only() {
    assert_problems(
        &valid_with(OUTPUT_F, &format!(r#"{OUTPUT_F}<Input name="x"/>"#)),
        &["unexpected <Input> in <OutputParameterDependencies>"],
    );
}

#[test]
fn an_annotated_output_is_a_variable() {
    assert_problems(
        &valid_with(OUTPUT_F, r#"<Output name="G" parameters="k"/>"#),
        &[r#"<Output name="G">: no such variable"#],
    );
}

#[test]
fn an_annotated_output_is_an_output() {
    assert_problems(
        &valid_with(OUTPUT_F, r#"<Output name="x" parameters="k"/>"#),
        &[r#"<Output name="x">: not an output"#],
    );
}

#[test]
fn an_annotated_parameter_is_a_parameter() {
    assert_problems(
        &valid_with(r#"parameters="k""#, r#"parameters="k q""#),
        &[r#"<Output name="F">: parameter "q" is no variable"#],
    );
    assert_problems(
        &valid_with(r#"parameters="k""#, r#"parameters="x k""#),
        &[r#"<Output name="F">: "x" is not a parameter"#],
    );
}

#[test]
fn annotated_parameters_are_in_declaration_order() {
    for parameters in ["on k", "k k"] {
        assert_problems(
            &valid_with(
                r#"parameters="k""#,
                &format!(r#"parameters="{parameters}""#),
            ),
            &[r#"<Output name="F">: list the parameters once each, in declaration order ("k")"#],
        );
    }
}

#[test]
fn an_annotated_output_has_parameters() {
    assert_problems(
        &valid_with(r#"parameters="k""#, r#"parameters="""#),
        &[r#"<Output name="F">: no parameters (leave the output out instead)"#],
    );
}

#[test]
fn an_output_is_annotated_once() {
    assert_problems(
        &valid_with(OUTPUT_F, &format!("{OUTPUT_F}{OUTPUT_F}")),
        &[r#"<Output name="F"> is given twice"#],
    );
}

// ---- every problem at once ------------------------------------------------------------------

#[test]
fn all_the_problems_are_reported_in_one_go() {
    let text = valid_with(r#"fmiVersion="2.0""#, r#"fmiVersion="1.0""#)
        .replacen(r#"description="Mode""#, r#"description="""#, 1)
        .replacen(r#"parameters="k""#, r#"parameters="q""#, 1);
    assert_eq!(
        problems(&text),
        [
            r#"fmiVersion must be "2.0""#,
            r#"variable 5 "mode": no description"#,
            r#"<Output name="F">: parameter "q" is no variable"#,
            r#"<Output name="F">: no parameters (leave the output out instead)"#,
        ]
    );
}
