//! FMI both ways. Import: an `.fmu` file is accepted wherever a plugin is;
//! it is unpacked into a cache ([`archive`]), its model description read
//! ([`model`]), its variables mapped onto a physrc table ([`mapping`]), and
//! its binary ([`binary`]) driven through a physrc function table
//! implemented in the host ([`shim`]), so the rest of the host sees an
//! ordinary plugin library. Export: [`describe`] writes the model
//! description of a physrc component and [`package`] zips it with the
//! generic adapter library of `interfaces/physrc-fmu`, checking binaries
//! built on other machines by their export tables ([`exports`]).

pub(crate) mod archive;
mod binary;
pub mod describe;
mod exports;
mod mapping;
mod model;
pub mod package;
pub use model::Skipped;
mod shim;
mod table;

use crate::plugin::{Library, PluginError};
use std::ffi::CString;
use std::path::Path;
use std::sync::Arc;

/// The annotation name physrc writes into exported model descriptions.
pub const ANNOTATION: &str = "org.physrc";

/// Whether a plugin name or path denotes an FMU.
pub fn is_fmu(name: &Path) -> bool {
    name.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("fmu"))
}

/// The binaries folder of this platform, as FMI 3.0 (`x86_64-linux`) or
/// FMI 2.0 (`linux64`) names it.
pub fn platform_folder(v3: bool) -> String {
    let os = std::env::consts::OS;
    if v3 {
        let os = if os == "macos" { "darwin" } else { os };
        format!("{}-{os}", std::env::consts::ARCH)
    } else {
        let os = match os {
            "macos" => "darwin",
            "windows" => "win",
            other => other,
        };
        format!(
            "{os}{}",
            if cfg!(target_pointer_width = "64") {
                64
            } else {
                32
            }
        )
    }
}

/// What the physrc table of an FMU leaves out or only stands in for, for
/// `inspect` and `check`: variables not shown (with the reason) and the
/// shown variables whose start values the FMU calculates itself.
#[derive(Debug, Clone, Default)]
pub struct ImportNotes {
    pub skipped: Vec<Skipped>,
    /// Names of the physrc variables without declared start values.
    pub calculated: Vec<String>,
    /// The model description's `version` attribute, absent or not.
    pub version: Option<String>,
}

/// The [`ImportNotes`] of the FMU at `path` (read from the unpacked cache).
pub fn import_notes(path: &Path) -> Result<ImportNotes, String> {
    let unpacked = archive::unpack(path)?;
    let md = model::ModelDescription::parse(&unpacked.model_description)?;
    let (vars, _) = mapping::map_variables(&md)?;
    let version = roxmltree::Document::parse(&unpacked.model_description)
        .ok()
        .and_then(|d| d.root_element().attribute("version").map(str::to_string));
    Ok(ImportNotes {
        skipped: md.skipped.clone(),
        calculated: vars
            .iter()
            .filter(|v| !v.declared_start)
            .map(|v| v.desc.name.clone())
            .collect(),
        version,
    })
}

/// Load an FMU as a physrc library with one component.
pub fn open_library(path: &Path) -> Result<Arc<Library>, PluginError> {
    let fail = |reason: String| PluginError::Load {
        path: path.to_path_buf(),
        reason,
    };
    let unpacked = archive::unpack(path).map_err(fail)?;
    let md = model::ModelDescription::parse(&unpacked.model_description).map_err(fail)?;
    let v3 = md.version == model::FmiVersion::V3;
    let folder = platform_folder(v3);
    let relative = format!(
        "binaries/{folder}/{}{}",
        md.model_identifier,
        std::env::consts::DLL_SUFFIX
    );
    let binary_path = unpacked.dir.join(&relative);
    // The cache holds no links (archive.rs unpacks none), so a regular file
    // here is the archive's own.
    if !std::fs::symlink_metadata(&binary_path).is_ok_and(|m| m.file_type().is_file()) {
        let found: Vec<String> = std::fs::read_dir(unpacked.dir.join("binaries"))
            .map(|d| {
                d.flatten()
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect()
            })
            .unwrap_or_default();
        return Err(fail(format!(
            "no binary for this platform: {relative} is missing (binaries present: {})",
            if found.is_empty() {
                "none".into()
            } else {
                found.join(", ")
            }
        )));
    }
    // A binary whose initializers abort or crash must not take this
    // process down: a child process loads the FMU first.
    crate::plugin::probe::check(path)
        .map_err(|reason| fail(format!("the FMU's binary {relative} {reason}")))?;
    let state = md.can_get_set_state && md.can_serialize_state;
    let kinds: Vec<model::Kind> = md.variables.iter().map(|v| v.kind).collect();
    let binary = binary::Binary::open(&binary_path, v3, state, &kinds)
        .map_err(|e| fail(format!("{relative}: {e}")))?;
    let (vars, desc) = mapping::map_variables(&md).map_err(fail)?;
    let resources = unpacked.dir.join("resources");
    let location = if v3 {
        format!("{}/", resources.display())
    } else {
        file_uri(&resources)
    };
    let shared = Arc::new(shim::Shared::new(
        path.display().to_string(),
        md,
        binary,
        CString::new(location).map_err(|_| fail("the cache path holds a NUL byte".into()))?,
        vars,
    ));
    let component = shim::ShimComponent::new(shared, &desc);
    let table = component.table();
    Ok(Library::in_process(
        path,
        vec![(desc, table)],
        Box::new(component),
    ))
}

/// A `file://` URI of an absolute path, percent-encoding all but unreserved characters.
fn file_uri(path: &Path) -> String {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut uri = String::from("file://");
    for b in absolute.to_string_lossy().bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            uri.push(b as char);
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri
}
