//! Packaging a physrc component as a co-simulation FMU: the model
//! description, the generic adapter library as the FMU's binary, and the
//! component's own plugin library with a small configuration file under
//! `resources/`. Nothing is compiled per model.

use super::describe;
use crate::plugin::{Component, Start};
use physrc_abi::{Causality, VarType};
use std::io::Write;
use std::path::{Path, PathBuf};

/// File name of the adapter library (crate `physrc-fmu`).
pub fn adapter_file() -> String {
    format!(
        "{}physrc_fmu{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    )
}

/// The configuration file the adapter reads from `resources/`.
pub const CONFIG_FILE: &str = "physrc-fmu.txt";

/// Apply `NAME=VALUE` / `NAME[i]=VALUE` assignments to the start values of
/// parameters and inputs; returns the value references changed.
fn apply_sets(
    desc: &mut crate::plugin::ComponentDesc,
    sets: &[String],
) -> Result<Vec<u32>, String> {
    let mut changed = Vec::new();
    for set in sets {
        let (name, value) = set
            .split_once('=')
            .ok_or_else(|| format!("--set '{set}': expected NAME=VALUE"))?;
        let (var, element) = desc
            .address(name.trim())
            .map_err(|e| format!("--set '{set}': {e}"))?;
        if !matches!(var.causality, Causality::Parameter | Causality::Input) {
            return Err(format!(
                "--set '{set}': '{}' is an {} and has no start value to set",
                var.name, var.causality
            ));
        }
        let (vr, range) = (var.value_ref, element.map_or(0..var.length, |e| e..e + 1));
        let var = desc
            .variables
            .iter_mut()
            .find(|v| v.value_ref == vr)
            .expect("just found");
        let bad = || {
            format!(
                "--set '{set}': '{}' is not a {}",
                value.trim(),
                var.var_type
            )
        };
        match &mut var.start {
            Start::F64(v) => {
                let x: f64 = value.trim().parse().map_err(|_| bad())?;
                v[range].fill(x);
            }
            Start::I64(v) => {
                let x: i64 = value.trim().parse().map_err(|_| bad())?;
                v[range].fill(x);
            }
        }
        if !changed.contains(&vr) {
            changed.push(vr);
        }
    }
    Ok(changed)
}

/// Structural parameter values (value reference, value) and the other `--set`s.
type SplitSets = (Vec<(u32, i64)>, Vec<String>);

/// Split `--set`s into structural parameter values and the rest.
fn structural_sets(component: &Component, sets: &[String]) -> Result<SplitSets, String> {
    let mut structural = Vec::new();
    let mut others = Vec::new();
    for set in sets {
        let (name, value) = set.split_once('=').unwrap_or((set, ""));
        match component
            .desc()
            .structural()
            .find(|v| v.name == name.trim())
        {
            Some(v) => {
                let n = value.trim().parse().map_err(|_| {
                    format!(
                        "--set '{set}': structural parameter '{}' takes an integer",
                        v.name
                    )
                })?;
                structural.push((v.value_ref, n));
            }
            None => others.push(set.clone()),
        }
    }
    Ok((structural, others))
}

/// A GUID-shaped token from the model description's content and the plugin's bytes.
fn token(seed_text: &str, plugin: &[u8]) -> String {
    use super::archive::fnv64;
    let a = fnv64(plugin, fnv64(seed_text.as_bytes(), 0xcbf2_9ce4_8422_2325));
    let b = fnv64(seed_text.as_bytes(), fnv64(plugin, 0x6c62_272e_07bb_0142));
    let h = format!("{a:016x}{b:016x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    )
}

/// Where the adapter library is: `PHYSRC_FMU_ADAPTER`, else beside the
/// plugins on the search path.
pub fn find_adapter(search: &crate::plugin::SearchPath) -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os("PHYSRC_FMU_ADAPTER") {
        return Ok(PathBuf::from(p));
    }
    search
        .dirs
        .iter()
        .map(|d| d.join(adapter_file()))
        .find(|p| p.is_file())
        .ok_or_else(|| {
            format!(
                "the FMU adapter library {} is not on the plugin search path; build it with `cargo build --release -p physrc-fmu` or set PHYSRC_FMU_ADAPTER",
                adapter_file()
            )
        })
}

/// Refuse start values the FMU could never start from: not finite, or
/// outside a variable's declared range.
fn check_starts(desc: &crate::plugin::ComponentDesc) -> Result<(), String> {
    for v in &desc.variables {
        let bad = |i: usize, x: String, why: &str| {
            let at = if v.length > 1 {
                format!("{}[{i}]", v.name)
            } else {
                v.name.clone()
            };
            Err(format!(
                "the start value {x} of '{at}' {why}; the FMU could not start from it"
            ))
        };
        match &v.start {
            Start::F64(xs) => {
                for (i, x) in xs.iter().enumerate() {
                    if !x.is_finite() {
                        return bad(i, format!("{x}"), "is not a finite number");
                    }
                    if let Some((lo, hi)) = v.range {
                        if *x < lo as f64 || *x > hi as f64 {
                            return bad(i, format!("{x}"), &format!("is outside {lo}..={hi}"));
                        }
                    }
                }
            }
            Start::I64(xs) => {
                for (i, x) in xs.iter().enumerate() {
                    if let Some((lo, hi)) = v.range {
                        if !(lo..=hi).contains(x) {
                            return bad(i, x.to_string(), &format!("is outside {lo}..={hi}"));
                        }
                    }
                }
            }
        }
    }
    Ok(())
}

/// Write `component` (with `sets` applied) as an FMI 3.0 (`v3`) or 2.0 FMU to `out`.
pub fn export(
    component: &Component,
    sets: &[String],
    v3: bool,
    adapter: &Path,
    out: &Path,
) -> Result<(), String> {
    // An imported FMU's binary is the FMU's, not a physrc plugin the adapter could load.
    let source = component.library().path();
    if super::is_fmu(source) {
        return Err(format!(
            "{} is an FMU; physrc exports physrc plugins only (export the plugin it was made from)",
            source.display()
        ));
    }
    // Before any work: a link, device or FIFO at `out` is never replaced.
    crate::files::check_replaceable(out).map_err(|e| e.to_string())?;
    remove_stale_temporaries(out);
    // Structural parameters first: they give the arrays their lengths.
    let (structural, others) = structural_sets(component, sets)?;
    let component = component.with_structure(&structural)?;
    let mut desc = component.desc().clone();
    let mut changed: Vec<u32> = structural.iter().map(|(vr, _)| *vr).collect();
    for vr in apply_sets(&mut desc, &others)? {
        if !changed.contains(&vr) {
            changed.push(vr);
        }
    }
    check_starts(&desc)?;
    let plugin_path = source;
    let limit = super::archive::MAX_UNPACKED_BYTES;
    let plugin_bytes = crate::files::read_regular(plugin_path, limit)
        .map_err(|e| format!("cannot read {}: {e}", plugin_path.display()))?;
    let adapter_bytes = crate::files::read_regular(adapter, limit)
        .map_err(|e| format!("cannot read the adapter {}: {e}", adapter.display()))?;
    let plugin_file = plugin_path
        .file_name()
        .ok_or_else(|| format!("{} has no file name", plugin_path.display()))?
        .to_string_lossy()
        .into_owned();

    let mut config = format!(
        "# Read by the physrc FMU adapter at instantiation.\nlibrary {plugin_file}\ncomponent {}\n",
        desc.id
    );
    // In `changed` order, so the adapter sets structural parameters first.
    for v in changed
        .iter()
        .filter_map(|vr| desc.variables.iter().find(|v| v.value_ref == *vr))
    {
        let (ty, values): (&str, Vec<String>) = match &v.start {
            Start::F64(x) => ("f64", x.iter().map(|x| format!("{x:?}")).collect()),
            Start::I64(x) => ("i64", x.iter().map(|x| x.to_string()).collect()),
        };
        debug_assert_eq!(ty == "f64", v.var_type == VarType::F64);
        config += &format!("start {} {ty} {}\n", v.value_ref, values.join(" "));
    }
    let token = token(&config, &plugin_bytes);
    config += &format!("token {token}\n");
    let model_description = if v3 {
        describe::fmi3(&desc, &token)
    } else {
        describe::fmi2(&desc, &token)
    };
    let binary = format!(
        "binaries/{}/{}{}",
        super::platform_folder(v3),
        describe::model_identifier(&desc.id),
        std::env::consts::DLL_SUFFIX
    );

    // Zipped in memory (an FMU is a few MB), so only the final write can
    // fail on disk, and that write is atomic: no partial file is left.
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let text = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated);
    let library = text.unix_permissions(0o755);
    let entries: [(&str, &[u8], _); 4] = [
        ("modelDescription.xml", model_description.as_bytes(), text),
        (&binary, &adapter_bytes, library),
        (&format!("resources/{plugin_file}"), &plugin_bytes, library),
        (&format!("resources/{CONFIG_FILE}"), config.as_bytes(), text),
    ];
    for (name, bytes, options) in entries {
        zip.start_file(name, options)
            .and_then(|()| zip.write_all(bytes).map_err(Into::into))
            .map_err(|e| format!("cannot pack {name}: {e}"))?;
    }
    let bytes = zip
        .finish()
        .map_err(|e| format!("cannot pack {}: {e}", out.display()))?
        .into_inner();
    crate::files::write_atomic(out, &bytes).map_err(|e| e.to_string())
}

/// Remove temporary files an export killed by a signal left beside `out`.
fn remove_stale_temporaries(out: &Path) {
    let (Some(dir), Some(name)) = (out.parent(), out.file_name()) else {
        return;
    };
    let dir = if dir.as_os_str().is_empty() {
        Path::new(".")
    } else {
        dir
    };
    let prefix = format!(".{}.partial-", name.to_string_lossy());
    let Ok(list) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in list.flatten() {
        let file = entry.file_name();
        let Some(pid) = file
            .to_str()
            .and_then(|f| f.strip_prefix(&prefix))
            .and_then(|rest| rest.split('-').next())
            .and_then(|pid| pid.parse::<u32>().ok())
        else {
            continue;
        };
        if !crate::files::process_alive(pid) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}
