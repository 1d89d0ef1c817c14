//! Owned, validated copies of a component's descriptor and variable table,
//! read once from the plugin's static C structs.

use physrc_abi::{dimension, ffi};
use physrc_abi::{Causality, Role, VarType};
use std::ffi::{c_char, CStr};

/// Start values of a variable.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize), serde(untagged))]
pub enum Start {
    F64(Vec<f64>),
    I64(Vec<i64>),
}

/// One variable, as the host sees it.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct VarDesc {
    pub name: String,
    pub value_ref: u32,
    #[cfg_attr(feature = "serde", serde(rename = "type"))]
    pub var_type: VarType,
    pub causality: Causality,
    pub length: usize,
    pub start: Start,
    pub unit: String,
    pub description: String,
    /// ABI 1.1: for an array sized by a structural parameter, which one.
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub length_from: Option<LengthFrom>,
    /// ABI 1.1: for a structural parameter, its legal values (inclusive).
    #[cfg_attr(feature = "serde", serde(skip_serializing_if = "Option::is_none"))]
    pub range: Option<(i64, i64)>,
}

/// How an array's length follows a structural parameter: `factor` elements
/// per unit of the parameter.
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct LengthFrom {
    pub parameter: String,
    pub value_ref: u32,
    pub factor: usize,
}

/// One entry of the plugin's dimension table, as read (for the checker).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct Dimension {
    pub value_ref: u32,
    pub length_ref: u32,
    pub factor: u32,
    pub min: i64,
    pub max: i64,
}

/// A component's descriptor, as the host sees it.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize))]
pub struct ComponentDesc {
    pub id: String,
    pub name: String,
    pub version: String,
    pub description: String,
    pub role: Role,
    pub capabilities: u64,
    pub variables: Vec<VarDesc>,
    /// ABI 1.1: the raw dimension table (empty for a 1.0 plugin).
    #[cfg_attr(feature = "serde", serde(skip))]
    pub dimensions: Vec<Dimension>,
}

impl ComponentDesc {
    pub fn supports_state(&self) -> bool {
        self.capabilities & ffi::PHYSRC_CAP_STATE != 0
    }

    pub fn deterministic(&self) -> bool {
        self.capabilities & ffi::PHYSRC_CAP_DETERMINISTIC != 0
    }

    pub fn variable(&self, name: &str) -> Option<&VarDesc> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// Variables of one causality, in table order.
    pub fn with_causality(&self, causality: Causality) -> impl Iterator<Item = &VarDesc> {
        self.variables
            .iter()
            .filter(move |v| v.causality == causality)
    }

    /// The structural parameters (ABI 1.1): the ones that size arrays.
    pub fn structural(&self) -> impl Iterator<Item = &VarDesc> {
        self.variables.iter().filter(|v| v.range.is_some())
    }

    /// This descriptor with the structural parameters at `values` (value
    /// reference, value): every sized array takes its resolved length and
    /// its start values repeat with period `factor`, as the header says.
    /// A value outside the parameter's range is an error naming it.
    pub fn with_structure(&self, values: &[(u32, i64)]) -> Result<ComponentDesc, String> {
        let mut out = self.clone();
        for &(vr, value) in values {
            let Some(param) = out.variables.iter_mut().find(|v| v.value_ref == vr) else {
                continue;
            };
            let Some((min, max)) = param.range else {
                continue;
            };
            if !(min..=max).contains(&value) {
                return Err(format!(
                    "parameter '{}' of '{}' must be in {min}..={max}, got {value}",
                    param.name, self.id
                ));
            }
            param.start = Start::I64(vec![value]);
        }
        let structure: Vec<(u32, i64)> = out
            .structural()
            .filter_map(|v| match &v.start {
                Start::I64(s) => s.first().map(|&n| (v.value_ref, n)),
                Start::F64(_) => None,
            })
            .collect();
        for var in &mut out.variables {
            let Some(rule) = &var.length_from else {
                continue;
            };
            let Some(&(_, n)) = structure.iter().find(|(r, _)| *r == rule.value_ref) else {
                continue;
            };
            let length = dimension::length(rule.factor, n);
            var.start = match &var.start {
                Start::F64(s) => Start::F64(dimension::repeat(s, rule.factor, length)),
                Start::I64(s) => Start::I64(dimension::repeat(s, rule.factor, length)),
            };
            var.length = length;
        }
        Ok(out)
    }

    /// Resolve `name` or `name[i]` (0-based) to a variable and element.
    pub fn address(&self, text: &str) -> Result<(&VarDesc, Option<usize>), String> {
        let (name, index) = parse_address(text)?;
        let var = self.variable(name).ok_or_else(|| {
            let known: Vec<&str> = self.variables.iter().map(|v| v.name.as_str()).collect();
            format!(
                "component '{}' has no variable '{name}' (it has: {})",
                self.id,
                known.join(", ")
            )
        })?;
        if let Some(i) = index {
            if i >= var.length {
                return Err(format!(
                    "'{text}': index {i} is out of range, '{name}' has {} element(s)",
                    var.length
                ));
            }
        }
        Ok((var, index))
    }

    /// Names of every element of an array or scalar, as `name[i]` / `name`.
    pub fn element_names(var: &VarDesc) -> Vec<String> {
        if var.length == 1 {
            vec![var.name.clone()]
        } else {
            (0..var.length)
                .map(|i| format!("{}[{i}]", var.name))
                .collect()
        }
    }
}

/// Split `name[i]` into the name and index.
pub fn parse_address(text: &str) -> Result<(&str, Option<usize>), String> {
    let text = text.trim();
    match text.find('[') {
        None => Ok((text, None)),
        Some(open) => {
            let inner = text[open + 1..]
                .strip_suffix(']')
                .ok_or_else(|| format!("'{text}': expected name[index]"))?;
            let index = inner
                .trim()
                .parse::<usize>()
                .map_err(|_| format!("'{text}': index '{inner}' is not a non-negative integer"))?;
            Ok((&text[..open], Some(index)))
        }
    }
}

/// Read a C string the plugin owns; NULL is an error naming the field.
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string.
unsafe fn string(p: *const c_char, what: &str) -> Result<String, String> {
    if p.is_null() {
        return Err(format!("{what} is NULL"));
    }
    Ok(CStr::from_ptr(p).to_string_lossy().into_owned())
}

/// Copy a descriptor out of plugin memory, checking every field the host
/// relies on. Semantic checks (unique names, legal start values) are the
/// conformance checker's job; this only makes the copy safe to build.
///
/// # Safety
/// `raw` points to a descriptor whose struct_size bytes are readable.
pub unsafe fn read_descriptor(
    raw: *const ffi::physrc_descriptor_t,
) -> Result<ComponentDesc, String> {
    if raw.is_null() {
        return Err("the component's descriptor is NULL".into());
    }
    let size = (*raw).struct_size as usize;
    if size < ffi::PHYSRC_DESCRIPTOR_SIZE_1_0 {
        return Err(format!(
            "descriptor struct_size is {size}, at least {} expected for ABI 1",
            ffi::PHYSRC_DESCRIPTOR_SIZE_1_0
        ));
    }
    // Copy what the plugin's struct holds into a zeroed one of ours: a 1.0
    // descriptor ends before the 1.1 fields, which then read as absent.
    let mut copy: ffi::physrc_descriptor_t = std::mem::zeroed();
    std::ptr::copy_nonoverlapping(
        raw as *const u8,
        &mut copy as *mut ffi::physrc_descriptor_t as *mut u8,
        size.min(size_of::<ffi::physrc_descriptor_t>()),
    );
    let d = &copy;
    let id = string(d.id, "descriptor id")?;
    let role = Role::from_code(d.role)
        .ok_or_else(|| format!("component '{id}': unknown role code {}", d.role))?;
    if d.variable_count > 0 && d.variables.is_null() {
        return Err(format!(
            "component '{id}': {} variables but the table is NULL",
            d.variable_count
        ));
    }
    let mut variables = Vec::with_capacity(d.variable_count as usize);
    for i in 0..d.variable_count as usize {
        let v = &*d.variables.add(i);
        let what = |field: &str| format!("component '{id}' variable #{i} {field}");
        if (v.struct_size as usize) < size_of::<ffi::physrc_variable_t>() {
            return Err(format!("{} is {}", what("struct_size"), v.struct_size));
        }
        let name = string(v.name, &what("name"))?;
        let var_type = VarType::from_code(v.type_).ok_or_else(|| {
            format!(
                "component '{id}' variable '{name}': unknown type code {}",
                v.type_
            )
        })?;
        let causality = Causality::from_code(v.causality).ok_or_else(|| {
            format!(
                "component '{id}' variable '{name}': unknown causality code {}",
                v.causality
            )
        })?;
        let length = v.length as usize;
        if length == 0 {
            return Err(format!(
                "component '{id}' variable '{name}': array length is 0"
            ));
        }
        let start = match var_type {
            VarType::F64 if !v.start_f64.is_null() => {
                Start::F64(std::slice::from_raw_parts(v.start_f64, length).to_vec())
            }
            VarType::I64 if !v.start_i64.is_null() => {
                Start::I64(std::slice::from_raw_parts(v.start_i64, length).to_vec())
            }
            _ => {
                return Err(format!(
                    "component '{id}' variable '{name}': no start values of its type {var_type}"
                ))
            }
        };
        variables.push(VarDesc {
            name,
            value_ref: v.value_ref,
            var_type,
            causality,
            length,
            start,
            unit: string(v.unit, &what("unit")).unwrap_or_default(),
            description: string(v.description, &what("description")).unwrap_or_default(),
            length_from: None,
            range: None,
        });
    }
    let dimensions = read_dimensions(d, &id)?;
    for dim in &dimensions {
        let param = variables
            .iter()
            .find(|v| v.value_ref == dim.length_ref)
            .map(|v| v.name.clone());
        let Some(parameter) = param else {
            return Err(format!(
                "component '{id}': a dimension names parameter value reference {}, which is not in the table",
                dim.length_ref
            ));
        };
        if let Some(p) = variables.iter_mut().find(|v| v.value_ref == dim.length_ref) {
            p.range = Some((dim.min, dim.max));
        }
        if let Some(a) = variables.iter_mut().find(|v| v.value_ref == dim.value_ref) {
            a.length_from = Some(LengthFrom {
                parameter,
                value_ref: dim.length_ref,
                factor: dim.factor as usize,
            });
        }
    }
    Ok(ComponentDesc {
        dimensions,
        name: string(d.name, &format!("component '{id}' name"))?,
        version: string(d.version, &format!("component '{id}' version"))?,
        description: string(d.description, "description").unwrap_or_default(),
        id,
        role,
        capabilities: d.capabilities,
        variables,
    })
}

/// The ABI 1.1 dimension table (empty for a 1.0 descriptor, whose copy has
/// a zero count).
///
/// # Safety
/// The table pointer, if non-NULL, points to `dimension_count` entries.
unsafe fn read_dimensions(
    d: &ffi::physrc_descriptor_t,
    id: &str,
) -> Result<Vec<Dimension>, String> {
    if d.dimension_count == 0 {
        return Ok(Vec::new());
    }
    if d.dimensions.is_null() {
        return Err(format!(
            "component '{id}': {} dimensions but the table is NULL",
            d.dimension_count
        ));
    }
    Ok(
        std::slice::from_raw_parts(d.dimensions, d.dimension_count as usize)
            .iter()
            .map(|x| Dimension {
                value_ref: x.value_ref,
                length_ref: x.length_ref,
                factor: x.factor,
                min: x.min,
                max: x.max,
            })
            .collect(),
    )
}
