//! Writing the `modelDescription.xml` of an exported physrc component.
//!
//! FMI 3.0: one variable per physrc variable, value references kept, arrays
//! with a `<Dimension>` (a fixed `start`, or the `valueReference` of the
//! `UInt64` `structuralParameter` that sizes them), and the independent
//! variable `time` at the value reference after the largest one. FMI 2.0 has no arrays: element `i` of
//! array `name` becomes the scalar `name[i]`, and value references count the
//! scalars in table order (0, 1, …), at the lengths exported (a structural
//! parameter becomes a fixed `calculatedParameter`), and an Int64 element
//! is two 32-bit Integers `.hi` and `.lo` ([`Half`]). The adapter library
//! applies the same rules when it maps FMI calls back onto the plugin.

use crate::plugin::{ComponentDesc, Start, VarDesc};
use physrc_abi::fmi_numbering::{self, Half};
use physrc_abi::{Causality, VarType};
use std::fmt::Write;

/// Escape text for an XML attribute.
fn xml(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\n' => out.push_str("&#10;"),
            c if (c as u32) < 0x20 && c != '\t' => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// The FMI model identifier (a C identifier) of a component id.
pub fn model_identifier(id: &str) -> String {
    let mut s: String = id
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect();
    if s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, '_');
    }
    s
}

/// Start values as text: exact round trip for every f64 (shortest form).
fn start_text(start: &Start, range: std::ops::Range<usize>) -> String {
    let words: Vec<String> = match start {
        Start::F64(v) => v[range].iter().map(|x| format!("{x:?}")).collect(),
        Start::I64(v) => v[range].iter().map(|x| x.to_string()).collect(),
    };
    words.join(" ")
}

fn causality_text(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
    }
}

/// `variability` and whether a start value is written (parameters and inputs only:
/// outputs and locals are calculated).
fn variability(v: &VarDesc) -> (&'static str, bool) {
    match (v.causality, v.var_type) {
        (Causality::Parameter, _) => ("fixed", true),
        (Causality::Input, VarType::F64) => ("continuous", true),
        (Causality::Input, VarType::I64) => ("discrete", true),
        (_, VarType::F64) => ("continuous", false),
        (_, VarType::I64) => ("discrete", false),
    }
}

/// The `description` attribute of a variable, empty when it has none.
fn description(v: &VarDesc) -> String {
    description_of(&v.description)
}

fn description_of(text: &str) -> String {
    if text.is_empty() {
        String::new()
    } else {
        format!(" description=\"{}\"", xml(text))
    }
}

/// Common attributes of one variable (name given separately). FMI 2.0 has
/// no structural parameters: one is fixed at the exported value.
fn attributes(v: &VarDesc) -> String {
    attributes_described(v, &description(v))
}

fn attributes_described(v: &VarDesc, description: &str) -> String {
    if v.range.is_some() {
        return format!(
            " causality=\"calculatedParameter\" variability=\"fixed\" initial=\"calculated\"{description}"
        );
    }
    let (variability, _) = variability(v);
    format!(
        " causality=\"{}\" variability=\"{variability}\"{description}",
        causality_text(v.causality),
    )
}

fn units(desc: &ComponentDesc) -> String {
    let mut units: Vec<&str> = desc
        .variables
        .iter()
        .filter(|v| v.var_type == VarType::F64 && !v.unit.is_empty())
        .map(|v| v.unit.as_str())
        .collect();
    units.sort();
    units.dedup();
    if units.is_empty() {
        return String::new();
    }
    let mut s = String::from("  <UnitDefinitions>\n");
    for u in units {
        let _ = writeln!(s, "    <Unit name=\"{}\"/>", xml(u));
    }
    s + "  </UnitDefinitions>\n"
}

fn unit_attribute(v: &VarDesc) -> String {
    if v.var_type == VarType::F64 && !v.unit.is_empty() {
        format!(" unit=\"{}\"", xml(&v.unit))
    } else {
        String::new()
    }
}

/// What the model description says beyond the component's own table.
#[derive(Debug, Clone, Default)]
pub struct Extras {
    /// `generationDateAndTime` (xs:dateTime, UTC), or None to leave it out
    /// (so the same export gives the same bytes).
    pub generated: Option<String>,
    /// `<DefaultExperiment>` stop time and step size, when given.
    pub stop_time: Option<f64>,
    pub step: Option<f64>,
}

fn header(
    desc: &ComponentDesc,
    version: &str,
    token_key: &str,
    token: &str,
    extras: &Extras,
) -> String {
    format!(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<fmiModelDescription fmiVersion=\"{version}\" modelName=\"{}\" description=\"{}\" version=\"{}\" {token_key}=\"{token}\" generationTool=\"physrc {}\"{}{}>\n",
        xml(&desc.name),
        xml(&desc.description),
        xml(&desc.version),
        env!("CARGO_PKG_VERSION"),
        extras
            .generated
            .as_ref()
            .map_or(String::new(), |d| format!(" generationDateAndTime=\"{}\"", xml(d))),
        if version == "2.0" { " variableNamingConvention=\"structured\"" } else { "" }
    )
}

/// `<LogCategories>` (the adapter's, one per status; see
/// docs/architecture.md, "The FMU adapter's call sequences") and
/// `<DefaultExperiment>`, which both versions place after the unit
/// definitions.
fn categories_and_experiment(extras: &Extras) -> String {
    let mut s = String::from("  <LogCategories>\n");
    for (name, what) in [
        ("logStatusOK", "information and debug messages"),
        (
            "logStatusWarning",
            "warnings: the call did what was asked, with a caveat",
        ),
        ("logStatusDiscard", "a step that could not be completed"),
        (
            "logStatusError",
            "errors: an illegal call or a refused value",
        ),
        (
            "logStatusFatal",
            "failures that leave the instance unusable",
        ),
    ] {
        let _ = writeln!(s, "    <Category name=\"{name}\" description=\"{what}\"/>");
    }
    s += "  </LogCategories>\n  <DefaultExperiment startTime=\"0.0\"";
    if let Some(t) = extras.stop_time {
        let _ = write!(s, " stopTime=\"{t:?}\"");
    }
    if let Some(h) = extras.step {
        let _ = write!(s, " stepSize=\"{h:?}\"");
    }
    s + "/>\n"
}

fn physrc_component(desc: &ComponentDesc) -> String {
    format!(
        "<Component id=\"{}\" role=\"{}\" capabilities=\"{}\"/>",
        xml(&desc.id),
        desc.role,
        desc.capabilities
    )
}

fn state_flags(desc: &ComponentDesc, word: &str) -> String {
    let s = desc.supports_state();
    format!(" canGetAndSetFMU{word}=\"{s}\" canSerializeFMU{word}=\"{s}\"")
}

/// The FMI 3.0 model description of `desc`, whose start values are already
/// the exported ones.
pub fn fmi3(desc: &ComponentDesc, token: &str, extras: &Extras) -> String {
    let mut s = header(desc, "3.0", "instantiationToken", token, extras);
    let _ = writeln!(
        s,
        "  <CoSimulation modelIdentifier=\"{}\" canHandleVariableCommunicationStepSize=\"true\"{}/>",
        model_identifier(&desc.id),
        state_flags(desc, "State")
    );
    s += &units(desc);
    s += &categories_and_experiment(extras);
    s += "  <ModelVariables>\n";
    let time_vr = fmi_numbering::time_value_ref(desc.variables.iter().map(|v| v.value_ref));
    let _ = writeln!(
        s,
        "    <Float64 name=\"time\" valueReference=\"{time_vr}\" causality=\"independent\" variability=\"continuous\"/>"
    );
    for v in &desc.variables {
        if let Some((min, max)) = v.range {
            // A structural parameter: FMI 3.0 sizes arrays by a UInt64 one.
            let _ = writeln!(
                s,
                "    <UInt64 name=\"{}\" valueReference=\"{}\" causality=\"structuralParameter\" variability=\"fixed\"{} start=\"{}\" min=\"{min}\" max=\"{max}\"/>",
                xml(&v.name),
                v.value_ref,
                description(v),
                start_text(&v.start, 0..1)
            );
            continue;
        }
        let tag = if v.var_type == VarType::F64 {
            "Float64"
        } else {
            "Int64"
        };
        let _ = write!(
            s,
            "    <{tag} name=\"{}\" valueReference=\"{}\"{}{}",
            xml(&v.name),
            v.value_ref,
            attributes(v),
            unit_attribute(v)
        );
        if variability(v).1 {
            let _ = write!(s, " start=\"{}\"", start_text(&v.start, 0..v.length));
        }
        // A sized array of `factor` elements per unit of its parameter is a
        // (parameter × factor) array, row-major as physrc stores it.
        let dimensions: Vec<String> = match &v.length_from {
            Some(rule) if rule.factor == 1 => {
                vec![format!("valueReference=\"{}\"", rule.value_ref)]
            }
            Some(rule) => vec![
                format!("valueReference=\"{}\"", rule.value_ref),
                format!("start=\"{}\"", rule.factor),
            ],
            None if v.length > 1 => vec![format!("start=\"{}\"", v.length)],
            None => Vec::new(),
        };
        if dimensions.is_empty() {
            s += "/>\n";
        } else {
            s += ">\n";
            for d in dimensions {
                let _ = writeln!(s, "      <Dimension {d}/>");
            }
            let _ = writeln!(s, "    </{tag}>");
        }
    }
    s += "  </ModelVariables>\n  <ModelStructure>\n";
    let outputs: Vec<u32> = desc
        .with_causality(Causality::Output)
        .map(|v| v.value_ref)
        .collect();
    for vr in &outputs {
        let _ = writeln!(s, "    <Output valueReference=\"{vr}\"/>");
    }
    for vr in &outputs {
        let _ = writeln!(s, "    <InitialUnknown valueReference=\"{vr}\"/>");
    }
    let _ = write!(
        s,
        "  </ModelStructure>\n  <Annotations>\n    <Annotation type=\"{}\">{}</Annotation>\n  </Annotations>\n</fmiModelDescription>\n",
        super::ANNOTATION,
        physrc_component(desc)
    );
    s
}

/// The name suffix and the word for one half of an Int64 in FMI 2.0.
fn half_names(half: Half) -> (&'static str, &'static str) {
    match half {
        Half::Hi => ("hi", "high"),
        Half::Lo => ("lo", "low"),
        Half::Whole => ("", ""),
    }
}

/// The FMI 2.0 model description of `desc` (arrays scalarized, each Int64
/// a `.hi`/`.lo` pair of Integers).
pub fn fmi2(desc: &ComponentDesc, token: &str, extras: &Extras) -> String {
    let mut s = header(desc, "2.0", "guid", token, extras);
    let _ = writeln!(
        s,
        "  <CoSimulation modelIdentifier=\"{}\" canHandleVariableCommunicationStepSize=\"true\" canNotUseMemoryManagementFunctions=\"true\"{}/>",
        model_identifier(&desc.id),
        state_flags(desc, "state")
    );
    s += &units(desc);
    s += &categories_and_experiment(extras);
    let _ = writeln!(
        s,
        "  <VendorAnnotations>\n    <Tool name=\"{}\">{}</Tool>\n  </VendorAnnotations>",
        super::ANNOTATION,
        physrc_component(desc)
    );
    s += "  <ModelVariables>\n";
    let mut index = 0usize; // 1-based index of the last ScalarVariable
    let (mut outputs, mut initial) = (Vec::new(), Vec::new());
    for v in &desc.variables {
        let tag = if v.var_type == VarType::F64 {
            "Real"
        } else {
            "Integer"
        };
        for e in 0..v.length {
            let name = if v.length > 1 {
                format!("{}[{e}]", v.name)
            } else {
                v.name.clone()
            };
            // An Int64 is two 32-bit Integers, `.hi` then `.lo`.
            let halves = Half::of_element(v.var_type == VarType::I64, v.range.is_some());
            for &half in halves {
                let (name, note) = match half {
                    Half::Hi | Half::Lo => (
                        format!("{name}.{}", half_names(half).0),
                        format!(
                            "{} 32 bits of the Int64 '{name}' = hi * 2^32 + (lo as unsigned 32 bits){}",
                            half_names(half).1,
                            if v.description.is_empty() {
                                String::new()
                            } else {
                                format!(": {}", v.description)
                            }
                        ),
                    ),
                    Half::Whole => (name.clone(), String::new()),
                };
                let attrs = if note.is_empty() {
                    attributes(v)
                } else {
                    attributes_described(v, &description_of(&note))
                };
                let _ = write!(
                    s,
                    "    <ScalarVariable name=\"{}\" valueReference=\"{index}\"{attrs}>\n      <{tag}",
                    xml(&name),
                );
                index += 1;
                if variability(v).1 && v.range.is_none() {
                    let text = match (half, &v.start) {
                        (Half::Hi | Half::Lo, Start::I64(x)) => {
                            half.of(x[e]).expect("a half fits").to_string()
                        }
                        _ => start_text(&v.start, e..e + 1),
                    };
                    let _ = write!(s, " start=\"{text}\"");
                }
                let _ = writeln!(s, "{}/>\n    </ScalarVariable>", unit_attribute(v));
                if v.causality == Causality::Output {
                    outputs.push(index);
                }
                if v.causality == Causality::Output || v.range.is_some() {
                    initial.push(index);
                }
            }
        }
    }
    s += "  </ModelVariables>\n  <ModelStructure>\n";
    if !outputs.is_empty() {
        s += "    <Outputs>\n";
        for i in &outputs {
            let _ = writeln!(s, "      <Unknown index=\"{i}\"/>");
        }
        s += "    </Outputs>\n";
    }
    if !initial.is_empty() {
        s += "    <InitialUnknowns>\n";
        for i in &initial {
            let _ = writeln!(s, "      <Unknown index=\"{i}\"/>");
        }
        s += "    </InitialUnknowns>\n";
    }
    s += "  </ModelStructure>\n</fmiModelDescription>\n";
    s
}
