//! A tiny valid description and the code it describes, for the tests: each test of a rule
//! breaks it in one place, so that the one message the checker gives is that rule's.

use crate::check::{check, Code, ModelDescription};
use crate::names::{
    Binding, Causality, IdentifierVar, InputVar, Known, OutputVar, VarType, Variability,
    CAPABILITIES,
};

/// The variables of [`VALID`], as the code would implement them: a Real of each causality the
/// FMU has, a Boolean parameter and an Integer output, so that each type has a lookup table.
pub(crate) static KNOWN: [Known; 5] = [
    Known {
        name: "x",
        ty: VarType::Real,
        causality: Causality::Input,
        variability: Variability::Continuous,
        binding: Binding::Input(InputVar::X),
    },
    Known {
        name: "F",
        ty: VarType::Real,
        causality: Causality::Output,
        variability: Variability::Continuous,
        binding: Binding::Output(OutputVar::F),
    },
    Known {
        name: "k",
        ty: VarType::Real,
        causality: Causality::Parameter,
        variability: Variability::Fixed,
        binding: Binding::Plant,
    },
    Known {
        name: "on",
        ty: VarType::Boolean,
        causality: Causality::Parameter,
        variability: Variability::Tunable,
        binding: Binding::Identifier(IdentifierVar::Enabled),
    },
    Known {
        name: "mode",
        ty: VarType::Integer,
        causality: Causality::Output,
        variability: Variability::Discrete,
        binding: Binding::Output(OutputVar::BwSelected),
    },
];

/// The log categories of [`VALID`].
pub(crate) const LOG_CATEGORIES: [&str; 2] = ["logEvents", "logAll"];

/// The code of [`VALID`]: its variables and log categories, and the real capabilities (the FMI
/// 3.0 translation checks those against its own table).
pub(crate) fn code() -> Code<'static> {
    Code {
        known: &KNOWN,
        log_categories: &LOG_CATEGORIES,
        capabilities: &CAPABILITIES,
    }
}

/// A valid description of [`code`]. Real value references 0, 1, 3 (a gap in the lookup table),
/// the Boolean's 10, the Integer's 20: distinct across types, as FMI 3.0 needs.
pub(crate) const VALID: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Tiny"
  guid="{01234567-89ab-cdef-0123-456789abcdef}"
  description="A tiny model"
  version="1.0"
  generationTool="hand"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="MRDamper"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="true"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/><DisplayUnit name="mm" factor="1000"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Mode changes"/>
    <Category name="logAll" description="Everything"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.001"/>
  <VendorAnnotations>
    <Tool name="mrdamper">
      <OutputParameterDependencies>
        <Output name="F" parameters="k"/>
      </OutputParameterDependencies>
    </Tool>
  </VendorAnnotations>
  <ModelVariables>
    <!-- 1 -->
    <!-- The input -->
    <ScalarVariable name="x" valueReference="0" causality="input" description="Displacement">
      <Real unit="m" displayUnit="mm" start="0"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="F" valueReference="1" causality="output" description="Force">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="k" valueReference="3" causality="parameter" variability="fixed" description="Stiffness">
      <Real unit="N" min="0" max="1e6" start="500.5"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="on" valueReference="10" causality="parameter" variability="tunable" description="Switch">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="mode" valueReference="20" causality="output" variability="discrete" description="Mode">
      <Integer/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <!-- F follows x -->
      <Unknown index="2" dependencies="1"/>
      <Unknown index="5" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2" dependencies="1 3"/>
      <Unknown index="5" dependencies="3 4" dependenciesKind="dependent dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"#;

/// [`VALID`] with `from`, which must occur exactly once, replaced by `to`.
pub(crate) fn valid_with(from: &str, to: &str) -> String {
    assert_eq!(
        VALID.matches(from).count(),
        1,
        "{from:?} must occur once in the fixture"
    );
    VALID.replacen(from, to, 1)
}

/// The 1-based line of the first `needle` in `text`.
pub(crate) fn line_of(text: &str, needle: &str) -> usize {
    let at = text.find(needle).expect("the needle is in the text");
    text[..at].matches('\n').count() + 1
}

/// [`VALID`], checked.
pub(crate) fn checked() -> ModelDescription<'static> {
    check(VALID, code()).expect("the fixture is valid")
}
