//! Reading an FMU's `modelDescription.xml` (FMI 3.0 and 2.0) into the few
//! facts the import shim needs: identity, co-simulation capabilities and the
//! variables physrc can hold as f64 or i64 (floats, every integer width,
//! Booleans, enumerations). Variables of other types are listed as skipped,
//! with the reason, so `inspect` can show them.

use physrc_abi::{Causality, Role};

/// The FMI major version of an FMU.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiVersion {
    V2,
    V3,
}

/// Value type of an imported variable, as the FMU stores it. Everything but
/// `Float64` is an i64 in physrc. In FMI 2.0, `Int32` is `Integer` and an
/// enumeration is read through the Integer functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    Float64,
    Int8,
    Int16,
    Int32,
    Int64,
    UInt8,
    UInt16,
    UInt32,
    UInt64,
    Boolean,
    Enumeration,
}

impl Kind {
    /// The element name of an FMI 3.0 variable of this kind.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Float64 => "Float64",
            Kind::Int8 => "Int8",
            Kind::Int16 => "Int16",
            Kind::Int32 => "Int32",
            Kind::Int64 => "Int64",
            Kind::UInt8 => "UInt8",
            Kind::UInt16 => "UInt16",
            Kind::UInt32 => "UInt32",
            Kind::UInt64 => "UInt64",
            Kind::Boolean => "Boolean",
            Kind::Enumeration => "Enumeration",
        }
    }

    fn of_v3(tag: &str) -> Option<Kind> {
        Some(match tag {
            "Float64" => Kind::Float64,
            "Int8" => Kind::Int8,
            "Int16" => Kind::Int16,
            "Int32" => Kind::Int32,
            "Int64" => Kind::Int64,
            "UInt8" => Kind::UInt8,
            "UInt16" => Kind::UInt16,
            "UInt32" => Kind::UInt32,
            "UInt64" => Kind::UInt64,
            "Boolean" => Kind::Boolean,
            "Enumeration" => Kind::Enumeration,
            _ => return None,
        })
    }

    /// FMI 2.0 numbers Real, Integer (with enumerations) and Boolean
    /// variables separately: the space a value reference belongs to.
    pub fn v2_space(self) -> u8 {
        match self {
            Kind::Float64 => 0,
            Kind::Boolean => 2,
            _ => 1,
        }
    }

    /// The range of values the kind holds, as i128 so every width fits.
    pub fn range(self) -> (i128, i128) {
        match self {
            Kind::Float64 => (i128::MIN, i128::MAX),
            Kind::Int8 => (i8::MIN.into(), i8::MAX.into()),
            Kind::Int16 => (i16::MIN.into(), i16::MAX.into()),
            Kind::Int32 => (i32::MIN.into(), i32::MAX.into()),
            Kind::Int64 | Kind::Enumeration => (i64::MIN.into(), i64::MAX.into()),
            Kind::UInt8 => (0, u8::MAX.into()),
            Kind::UInt16 => (0, u16::MAX.into()),
            Kind::UInt32 => (0, u32::MAX.into()),
            Kind::UInt64 => (0, u64::MAX.into()),
            Kind::Boolean => (0, 1),
        }
    }
}

/// A variable physrc does not show, and why.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Skipped {
    pub name: String,
    /// The element name (`String`, `Clock`, …; FMI 2.0: the type child).
    pub type_name: String,
    pub causality: String,
    pub reason: String,
}

/// One scalar or array variable of the model description.
#[derive(Debug, Clone)]
pub struct FmuVar {
    pub name: String,
    pub value_ref: u32,
    pub kind: Kind,
    pub causality: Causality,
    /// Array extent (product of the dimensions); 1 for a scalar.
    pub length: usize,
    /// The `start` attribute split on whitespace; empty when absent.
    pub start: Vec<String>,
    pub unit: String,
    pub description: String,
}

/// What physrc wrote about the component it exported (absent for FMUs from other tools).
#[derive(Debug, Clone)]
pub struct PhysrcNote {
    pub id: String,
    pub role: Role,
    pub capabilities: u64,
}

/// The parts of a model description physrc uses.
#[derive(Debug, Clone)]
pub struct ModelDescription {
    pub version: FmiVersion,
    pub model_name: String,
    pub description: String,
    pub component_version: String,
    pub model_identifier: String,
    /// `instantiationToken` (FMI 3.0) or `guid` (FMI 2.0).
    pub token: String,
    pub can_get_set_state: bool,
    pub can_serialize_state: bool,
    pub variable_step: bool,
    pub variables: Vec<FmuVar>,
    /// Variables of the description that are not in `variables`.
    pub skipped: Vec<Skipped>,
    pub physrc: Option<PhysrcNote>,
}

fn flag(node: roxmltree::Node, name: &str) -> bool {
    node.attribute(name) == Some("true")
}

fn child<'a, 'i>(node: roxmltree::Node<'a, 'i>, name: &str) -> Option<roxmltree::Node<'a, 'i>> {
    node.children().find(|c| c.has_tag_name(name))
}

/// The causality codes of both versions; `None` for variables physrc does not show.
fn causality(text: &str) -> Option<Causality> {
    match text {
        "parameter" => Some(Causality::Parameter),
        "input" => Some(Causality::Input),
        "output" => Some(Causality::Output),
        // A structural or calculated parameter cannot be set by physrc (no configuration mode).
        "local" | "calculatedParameter" | "structuralParameter" => Some(Causality::Local),
        _ => None,
    }
}

impl ModelDescription {
    /// Parse the XML text. Errors are one phrase, without the file name.
    pub fn parse(text: &str) -> Result<ModelDescription, String> {
        let doc = roxmltree::Document::parse(text)
            .map_err(|e| format!("modelDescription.xml is malformed XML: {e}"))?;
        let root = doc.root_element();
        if !root.has_tag_name("fmiModelDescription") {
            return Err(format!(
                "modelDescription.xml: the root element is <{}>, expected <fmiModelDescription>",
                root.tag_name().name()
            ));
        }
        let fmi_version = root.attribute("fmiVersion").unwrap_or("");
        let version = if fmi_version.starts_with("3.") {
            FmiVersion::V3
        } else if fmi_version == "2.0" {
            FmiVersion::V2
        } else {
            return Err(format!(
                "FMI version '{fmi_version}' is not supported (physrc runs FMI 3.0 and 2.0)"
            ));
        };
        let Some(cs) = child(root, "CoSimulation") else {
            return Err(if child(root, "ModelExchange").is_some() {
                "the FMU is Model Exchange only; physrc runs co-simulation FMUs".into()
            } else if child(root, "ScheduledExecution").is_some() {
                "the FMU is Scheduled Execution only (clocked partitions); physrc runs co-simulation FMUs".into()
            } else {
                "the FMU has no <CoSimulation> element".into()
            });
        };
        let model_identifier = cs
            .attribute("modelIdentifier")
            .ok_or("<CoSimulation> has no modelIdentifier")?
            .to_string();
        check_identifier(&model_identifier)?;
        let token_key = match version {
            FmiVersion::V3 => "instantiationToken",
            FmiVersion::V2 => "guid",
        };
        let serialize_key = match version {
            FmiVersion::V3 => "canSerializeFMUState",
            FmiVersion::V2 => "canSerializeFMUstate",
        };
        let state_key = match version {
            FmiVersion::V3 => "canGetAndSetFMUState",
            FmiVersion::V2 => "canGetAndSetFMUstate",
        };
        let mut skipped = Vec::new();
        let variables = match child(root, "ModelVariables") {
            Some(list) => match version {
                FmiVersion::V3 => variables_v3(list, &mut skipped)?,
                FmiVersion::V2 => variables_v2(list, &mut skipped)?,
            },
            None => Vec::new(),
        };
        check_unique(&variables, version)?;
        Ok(ModelDescription {
            version,
            model_name: root.attribute("modelName").unwrap_or("").to_string(),
            description: root.attribute("description").unwrap_or("").to_string(),
            component_version: root.attribute("version").unwrap_or("").to_string(),
            token: root.attribute(token_key).unwrap_or("").to_string(),
            can_get_set_state: flag(cs, state_key),
            can_serialize_state: flag(cs, serialize_key),
            variable_step: flag(cs, "canHandleVariableCommunicationStepSize"),
            physrc: physrc_note(root),
            model_identifier,
            variables,
            skipped,
        })
    }
}

/// The most array elements an FMU may declare, all variables together:
/// each element costs memory before the FMU runs, so a few bytes of XML
/// must not ask for gigabytes.
pub const MAX_ELEMENTS: usize = 1 << 24;

/// The binary is found at `binaries/<platform>/<modelIdentifier>.so`, so
/// the identifier must be a plain name (FMI asks for a C identifier): no
/// folder separators, no `..`, nothing that leaves the FMU.
fn check_identifier(id: &str) -> Result<(), String> {
    let plain = !id.is_empty()
        && id.len() <= 200
        && !id.starts_with(|c: char| c.is_ascii_digit())
        && id.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if plain {
        return Ok(());
    }
    let shown: String = id.chars().take(80).collect();
    Err(format!(
        "modelDescription.xml: <CoSimulation> modelIdentifier '{shown}' is not a plain name \
         (a C identifier of at most 200 letters, digits and '_'); it names the binary, so \
         it may not hold a path"
    ))
}

/// Two variables of one name, or (FMI 3.0) of one value reference, make
/// the table ambiguous: one of them would be silently dropped. FMI 2.0
/// aliases (one value reference of one type under several names) are the
/// standard's own and stay allowed.
fn check_unique(variables: &[FmuVar], version: FmiVersion) -> Result<(), String> {
    let mut names = std::collections::HashSet::new();
    let mut refs = std::collections::HashMap::new();
    for v in variables {
        if !names.insert(v.name.as_str()) {
            return Err(format!(
                "modelDescription.xml: variable name '{}' is declared twice",
                v.name
            ));
        }
        let key = match version {
            FmiVersion::V3 => (v.value_ref, None),
            FmiVersion::V2 => (v.value_ref, Some(v.kind.v2_space())),
        };
        if let Some(first) = refs.insert(key, v.name.as_str()) {
            if version == FmiVersion::V3 {
                return Err(format!(
                    "modelDescription.xml: variables '{first}' and '{}' share valueReference {}",
                    v.name, v.value_ref
                ));
            }
        }
    }
    Ok(())
}

fn value_ref(node: roxmltree::Node, name: &str) -> Result<u32, String> {
    let text = node.attribute("valueReference").unwrap_or("");
    text.parse()
        .map_err(|_| format!("variable '{name}': valueReference '{text}' is not a uint32"))
}

/// Why a variable of element `tag` is not shown, if it is not.
fn skip_reason(tag: &str, causality: &str) -> Option<&'static str> {
    if causality == "independent" {
        return Some("the independent variable: physrc keeps the time itself");
    }
    match tag {
        "String" => Some("physrc has no string values"),
        "Binary" => Some("physrc has no binary values"),
        "Clock" => Some("clocks need event mode, which physrc does not run"),
        "Float32" => Some("physrc maps Float64, not Float32"),
        _ => None,
    }
}

fn skip(out: &mut Vec<Skipped>, name: &str, tag: &str, causality: &str, reason: &str) {
    out.push(Skipped {
        name: name.to_string(),
        type_name: tag.to_string(),
        causality: causality.to_string(),
        reason: reason.to_string(),
    });
}

fn variables_v3(list: roxmltree::Node, skipped: &mut Vec<Skipped>) -> Result<Vec<FmuVar>, String> {
    let mut out = Vec::new();
    let elements: Vec<_> = list.children().filter(|c| c.is_element()).collect();
    let mut total = 0usize;
    for node in &elements {
        let tag = node.tag_name().name();
        let name = node.attribute("name").unwrap_or("").to_string();
        let causality_text = node.attribute("causality").unwrap_or("local");
        if let Some(reason) = skip_reason(tag, causality_text) {
            skip(skipped, &name, tag, causality_text, reason);
            continue;
        }
        let Some(kind) = Kind::of_v3(tag) else {
            skip(
                skipped,
                &name,
                tag,
                causality_text,
                "a type physrc does not know",
            );
            continue;
        };
        let Some(causality) = causality(causality_text) else {
            skip(
                skipped,
                &name,
                tag,
                causality_text,
                "a causality physrc does not use",
            );
            continue;
        };
        let mut length = 1usize;
        let too_many = || {
            format!(
                "variable '{name}': the arrays declare more than the limit of {MAX_ELEMENTS} elements"
            )
        };
        for dim in node.children().filter(|c| c.has_tag_name("Dimension")) {
            length = length
                .checked_mul(dimension(dim, &elements, &name)?)
                .filter(|n| *n <= MAX_ELEMENTS)
                .ok_or_else(too_many)?;
        }
        total = total
            .checked_add(length)
            .filter(|n| *n <= MAX_ELEMENTS)
            .ok_or_else(too_many)?;
        out.push(FmuVar {
            value_ref: value_ref(*node, &name)?,
            kind,
            causality,
            length,
            start: words(node.attribute("start")),
            unit: node.attribute("unit").unwrap_or("").to_string(),
            description: node.attribute("description").unwrap_or("").to_string(),
            name,
        });
    }
    Ok(out)
}

/// The extent of one `<Dimension>`: its `start`, or the start value of the
/// structural parameter it names.
fn dimension(dim: roxmltree::Node, all: &[roxmltree::Node], name: &str) -> Result<usize, String> {
    if let Some(start) = dim.attribute("start") {
        return start
            .parse()
            .map_err(|_| format!("variable '{name}': Dimension start '{start}' is not a count"));
    }
    let vr = dim.attribute("valueReference").ok_or_else(|| {
        format!("variable '{name}': <Dimension> has neither start nor valueReference")
    })?;
    all.iter()
        .find(|n| n.attribute("valueReference") == Some(vr))
        .and_then(|n| n.attribute("start"))
        .and_then(|s| s.trim().parse().ok())
        .ok_or_else(|| {
            format!("variable '{name}': Dimension valueReference {vr} names no structural parameter with a start count")
        })
}

fn variables_v2(list: roxmltree::Node, skipped: &mut Vec<Skipped>) -> Result<Vec<FmuVar>, String> {
    let mut out = Vec::new();
    for node in list.children().filter(|c| c.has_tag_name("ScalarVariable")) {
        let name = node.attribute("name").unwrap_or("").to_string();
        let Some(typed) = node.children().find(|c| c.is_element()) else {
            continue;
        };
        let tag = typed.tag_name().name();
        let causality_text = node.attribute("causality").unwrap_or("local");
        if let Some(reason) = skip_reason(tag, causality_text) {
            skip(skipped, &name, tag, causality_text, reason);
            continue;
        }
        let kind = match tag {
            "Real" => Kind::Float64,
            "Integer" => Kind::Int32,
            "Boolean" => Kind::Boolean,
            "Enumeration" => Kind::Enumeration,
            _ => {
                skip(
                    skipped,
                    &name,
                    tag,
                    causality_text,
                    "a type physrc does not know",
                );
                continue;
            }
        };
        let Some(causality) = causality(causality_text) else {
            skip(
                skipped,
                &name,
                tag,
                causality_text,
                "a causality physrc does not use",
            );
            continue;
        };
        out.push(FmuVar {
            value_ref: value_ref(node, &name)?,
            kind,
            causality,
            length: 1,
            start: words(typed.attribute("start")),
            unit: typed.attribute("unit").unwrap_or("").to_string(),
            description: node.attribute("description").unwrap_or("").to_string(),
            name,
        });
    }
    Ok(out)
}

fn words(text: Option<&str>) -> Vec<String> {
    text.map(|t| t.split_whitespace().map(str::to_string).collect())
        .unwrap_or_default()
}

/// The `physrc` annotation an exported FMU carries: `<Annotation type="org.physrc">`
/// (FMI 3.0) or `<Tool name="org.physrc">` (FMI 2.0), holding `<Component id role capabilities/>`.
fn physrc_note(root: roxmltree::Node) -> Option<PhysrcNote> {
    let note = root.descendants().find(|n| {
        (n.has_tag_name("Annotation") && n.attribute("type") == Some(super::ANNOTATION))
            || (n.has_tag_name("Tool") && n.attribute("name") == Some(super::ANNOTATION))
    })?;
    let c = child(note, "Component")?;
    let role = match c.attribute("role")? {
        "model" => Role::Model,
        "input" => Role::Input,
        "task" => Role::Task,
        _ => return None,
    };
    Some(PhysrcNote {
        id: c.attribute("id")?.to_string(),
        role,
        capabilities: c.attribute("capabilities")?.parse().ok()?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const V2: &str = r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{g}">
      <CoSimulation modelIdentifier="m" canGetAndSetFMUstate="true"/>
      <ModelVariables>
        <ScalarVariable name="k" valueReference="0" causality="parameter" variability="fixed"><Integer start="3"/></ScalarVariable>
        <ScalarVariable name="b" valueReference="1" causality="input"><Boolean start="false"/></ScalarVariable>
        <ScalarVariable name="y[0]" valueReference="2" causality="output"><Real/></ScalarVariable>
      </ModelVariables></fmiModelDescription>"#;

    #[test]
    fn fmi2_keeps_real_and_integer_and_reads_capabilities() {
        let md = ModelDescription::parse(V2).unwrap();
        assert_eq!(md.version, FmiVersion::V2);
        assert_eq!(md.token, "{g}");
        assert!(md.can_get_set_state && !md.can_serialize_state && !md.variable_step);
        let names: Vec<&str> = md.variables.iter().map(|v| v.name.as_str()).collect();
        assert_eq!(names, ["k", "b", "y[0]"]);
        assert_eq!(md.variables[0].kind, Kind::Int32);
        assert_eq!(md.variables[1].kind, Kind::Boolean);
        assert_eq!(md.variables[0].start, ["3"]);
        assert_eq!(md.variables[2].causality, Causality::Output);
    }

    #[test]
    fn fmi3_dimensions_follow_start_or_a_structural_parameter() {
        let md = ModelDescription::parse(
            r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="t">
            <CoSimulation modelIdentifier="m" canHandleVariableCommunicationStepSize="true"/>
            <ModelVariables>
              <UInt64 name="n" valueReference="7" causality="structuralParameter" variability="fixed" start="4"/>
              <Float64 name="a" valueReference="1" causality="output"><Dimension start="2"/><Dimension start="3"/></Float64>
              <Float64 name="b" valueReference="2" causality="output"><Dimension valueReference="7"/></Float64>
            </ModelVariables></fmiModelDescription>"#,
        )
        .unwrap();
        assert!(md.variable_step);
        // The UInt64 structural parameter is shown too (physrc cannot set it).
        let lengths: Vec<usize> = md.variables.iter().map(|v| v.length).collect();
        assert_eq!(lengths, [1, 6, 4]);
        assert_eq!(md.variables[0].kind, Kind::UInt64);
        assert_eq!(md.variables[0].causality, Causality::Local);
    }

    #[test]
    fn unmapped_types_are_listed_as_skipped_with_the_reason() {
        let md = ModelDescription::parse(
            r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="t">
            <CoSimulation modelIdentifier="m"/>
            <ModelVariables>
              <Float64 name="time" valueReference="0" causality="independent"/>
              <String name="s" valueReference="1" causality="output"/>
              <Binary name="b" valueReference="2" causality="input"/>
              <Clock name="c" valueReference="3" causality="input"/>
              <Float32 name="f" valueReference="4" causality="output"/>
              <Boolean name="on" valueReference="5" causality="input" start="true"/>
              <Enumeration name="e" declaredType="E" valueReference="6" causality="output"/>
              <Int8 name="i" valueReference="7" causality="parameter" start="-3"/>
            </ModelVariables></fmiModelDescription>"#,
        )
        .unwrap();
        let shown: Vec<(&str, Kind)> = md
            .variables
            .iter()
            .map(|v| (v.name.as_str(), v.kind))
            .collect();
        assert_eq!(
            shown,
            [
                ("on", Kind::Boolean),
                ("e", Kind::Enumeration),
                ("i", Kind::Int8)
            ]
        );
        let skipped: Vec<(&str, &str, &str)> = md
            .skipped
            .iter()
            .map(|v| (v.name.as_str(), v.type_name.as_str(), v.causality.as_str()))
            .collect();
        assert_eq!(
            skipped,
            [
                ("time", "Float64", "independent"),
                ("s", "String", "output"),
                ("b", "Binary", "input"),
                ("c", "Clock", "input"),
                ("f", "Float32", "output"),
            ]
        );
        assert!(md.skipped.iter().all(|v| !v.reason.is_empty()));
    }

    const V3: &str = r#"<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="t">
      <CoSimulation modelIdentifier="m"/>
      <ModelVariables>
        <Float64 name="a" valueReference="1" causality="output"/>
        <Float64 name="b" valueReference="2" causality="output"/>
      </ModelVariables></fmiModelDescription>"#;

    #[test]
    fn a_model_identifier_holding_a_path_is_refused() {
        for bad in ["../../../../tmp/x", "a/b", "", "x.so", "1m", "m\\n"] {
            let xml = V3.replace(
                "modelIdentifier=\"m\"",
                &format!("modelIdentifier=\"{bad}\""),
            );
            let e = ModelDescription::parse(&xml).unwrap_err();
            assert!(e.contains("is not a plain name"), "{bad}: {e}");
            assert!(e.contains("modelIdentifier"), "{bad}: {e}");
        }
        assert!(ModelDescription::parse(&V3.replace("\"m\"/>", "\"cc_arm_2\"/>")).is_ok());
    }

    #[test]
    fn huge_or_overflowing_arrays_are_refused_before_allocating() {
        let array = |dims: &str| {
            V3.replace(
                r#"<Float64 name="b" valueReference="2" causality="output"/>"#,
                &format!(
                    r#"<Float64 name="b" valueReference="2" causality="output">{dims}</Float64>"#
                ),
            )
        };
        for dims in [
            r#"<Dimension start="1000000000"/>"#,
            r#"<Dimension start="4294967296"/><Dimension start="4294967296"/>"#,
            r#"<Dimension start="18446744073709551615"/><Dimension start="2"/>"#,
        ] {
            let started = std::time::Instant::now();
            let e = ModelDescription::parse(&array(dims)).unwrap_err();
            assert!(e.contains("variable 'b'"), "{e}");
            assert!(
                e.contains(&format!("limit of {MAX_ELEMENTS} elements")),
                "{e}"
            );
            assert!(started.elapsed() < std::time::Duration::from_secs(1));
        }
        let md = ModelDescription::parse(&array(r#"<Dimension start="1000"/>"#)).unwrap();
        assert_eq!(md.variables[1].length, 1000);
    }

    #[test]
    fn duplicate_names_and_fmi3_value_references_are_refused() {
        let e = ModelDescription::parse(&V3.replace("name=\"b\"", "name=\"a\"")).unwrap_err();
        assert!(e.contains("variable name 'a' is declared twice"), "{e}");
        let e =
            ModelDescription::parse(&V3.replace("valueReference=\"2\"", "valueReference=\"1\""))
                .unwrap_err();
        assert!(e.contains("'a' and 'b' share valueReference 1"), "{e}");
        // An FMI 2.0 alias (same value reference and type, another name) is allowed.
        let alias = V2.replace(
            "</ModelVariables>",
            r#"<ScalarVariable name="y_alias" valueReference="2" causality="output"><Real/></ScalarVariable></ModelVariables>"#,
        );
        assert!(ModelDescription::parse(&alias).is_ok());
        let e = ModelDescription::parse(&V2.replace("name=\"y[0]\"", "name=\"k\"")).unwrap_err();
        assert!(e.contains("variable name 'k' is declared twice"), "{e}");
    }

    #[test]
    fn unsupported_descriptions_are_named() {
        let fmi1 = V2.replace("fmiVersion=\"2.0\"", "fmiVersion=\"1.0\"");
        assert!(ModelDescription::parse(&fmi1)
            .unwrap_err()
            .contains("'1.0' is not supported"));
        let me = V2.replace("<CoSimulation", "<ModelExchange");
        assert!(ModelDescription::parse(&me)
            .unwrap_err()
            .contains("Model Exchange only"));
        let se = V3.replace("<CoSimulation", "<ScheduledExecution");
        assert!(ModelDescription::parse(&se)
            .unwrap_err()
            .contains("Scheduled Execution only"));
        assert!(ModelDescription::parse("<fmiModelDescription")
            .unwrap_err()
            .contains("malformed XML"));
    }
}
