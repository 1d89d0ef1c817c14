//! Packaging a physrc component as a co-simulation FMU: the model
//! description, the generic adapter library as the FMU's binary, and the
//! component's own plugin library with a small configuration file under
//! `resources/`. Nothing is compiled per model.

use super::describe;
use crate::plugin::setting::{split_structural, Setting, Split};
use crate::plugin::{Component, Start};
use physrc_abi::VarType;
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
    sets: &[&String],
) -> Result<Vec<u32>, String> {
    let mut changed = Vec::new();
    for set in sets {
        let setting = Setting::parse(desc, set).map_err(|e| format!("--set '{set}': {e}"))?;
        let vr = setting.value_ref;
        let var = desc
            .variables
            .iter_mut()
            .find(|v| v.value_ref == vr)
            .expect("just parsed against it");
        match &mut var.start {
            Start::F64(v) => setting.fill_f64(v),
            Start::I64(v) => setting.fill_i64(v),
        }
        if !changed.contains(&vr) {
            changed.push(vr);
        }
    }
    Ok(changed)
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

/// One FMI platform: its FMI 3.0 tuple, FMI 2.0 folder (if FMI 2.0 names
/// one), library suffix, file format and processor.
struct Platform {
    v3: &'static str,
    v2: Option<&'static str>,
    suffix: &'static str,
    format: &'static str,
    arch: &'static str,
}

const PLATFORMS: &[Platform] = &[
    Platform {
        v3: "x86_64-linux",
        v2: Some("linux64"),
        suffix: ".so",
        format: "ELF",
        arch: "x86_64",
    },
    Platform {
        v3: "x86-linux",
        v2: Some("linux32"),
        suffix: ".so",
        format: "ELF",
        arch: "x86",
    },
    Platform {
        v3: "aarch64-linux",
        v2: None,
        suffix: ".so",
        format: "ELF",
        arch: "aarch64",
    },
    Platform {
        v3: "x86_64-windows",
        v2: Some("win64"),
        suffix: ".dll",
        format: "PE",
        arch: "x86_64",
    },
    Platform {
        v3: "x86-windows",
        v2: Some("win32"),
        suffix: ".dll",
        format: "PE",
        arch: "x86",
    },
    Platform {
        v3: "x86_64-darwin",
        v2: Some("darwin64"),
        suffix: ".dylib",
        format: "Mach-O",
        arch: "x86_64",
    },
    Platform {
        v3: "aarch64-darwin",
        v2: None,
        suffix: ".dylib",
        format: "Mach-O",
        arch: "aarch64",
    },
];

/// A binary built elsewhere to pack beside (or instead of) this machine's.
#[derive(Debug, Clone)]
pub struct AddedBinary {
    /// As given: an FMI 3.0 platform tuple or an FMI 2.0 folder name.
    pub platform: String,
    pub file: PathBuf,
}

/// Parse `PLATFORM=FILE` (`--add-binary`, `--add-plugin`).
pub fn parse_added(option: &str, text: &str) -> Result<AddedBinary, String> {
    let (platform, file) = text
        .split_once('=')
        .filter(|(p, f)| !p.trim().is_empty() && !f.is_empty())
        .ok_or_else(|| {
            format!(
                "{option} '{text}': expected PLATFORM=FILE (e.g. x86_64-windows=physrc_fmu.dll)"
            )
        })?;
    Ok(AddedBinary {
        platform: platform.trim().to_string(),
        file: PathBuf::from(file),
    })
}

fn platform(option: &str, given: &str, v3: bool) -> Result<&'static Platform, String> {
    let known: Vec<&str> = PLATFORMS.iter().map(|p| p.v3).collect();
    let p = PLATFORMS
        .iter()
        .find(|p| p.v3 == given || p.v2 == Some(given))
        .ok_or_else(|| {
            format!(
                "{option} {given}=…: unknown platform (FMI platforms: {})",
                known.join(", ")
            )
        })?;
    if !v3 && p.v2.is_none() {
        return Err(format!(
            "{option} {given}=…: FMI 2.0 defines no binaries folder for {}; export FMI 3.0",
            p.v3
        ));
    }
    Ok(p)
}

/// Everything `physrc fmu export` may add to the component and its start values.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// FMI 3.0, else 2.0.
    pub v3: bool,
    pub extras: describe::Extras,
    /// Adapter binaries for other platforms (`--add-binary`).
    pub binaries: Vec<AddedBinary>,
    /// The component's plugin built for other platforms (`--add-plugin`).
    pub plugins: Vec<AddedBinary>,
}

/// The FMI platform of this build, which the adapter found on the search path is for.
fn this_platform() -> &'static Platform {
    let folder = super::platform_folder(true);
    PLATFORMS
        .iter()
        .find(|p| p.v3 == folder)
        .expect("physrc builds for an FMI platform")
}

/// Read `file` as a library for `p` that exports `needed`; the reason names the file.
fn check_library(
    option: &str,
    p: &Platform,
    file: &Path,
    needed: &[String],
) -> Result<(Vec<u8>, super::exports::Library), String> {
    let limit = super::archive::MAX_UNPACKED_BYTES;
    let bytes = crate::files::read_regular(file, limit)
        .map_err(|e| format!("{option} {}={}: cannot read it: {e}", p.v3, file.display()))?;
    let bad = |why: String| format!("{option} {}={}: {why}", p.v3, file.display());
    let lib = super::exports::read(&bytes).map_err(&bad)?;
    if lib.format != p.format || lib.arch != p.arch {
        let article = |f: &str| if f == "ELF" { "an" } else { "a" };
        return Err(bad(format!(
            "it is {} {} library for {}, not {} {} library for {} as {} needs",
            article(lib.format),
            lib.format,
            lib.arch,
            article(p.format),
            p.format,
            p.arch,
            p.v3
        )));
    }
    let missing: Vec<&str> = needed
        .iter()
        .filter(|n| !lib.exports.contains(*n))
        .map(String::as_str)
        .collect();
    if !missing.is_empty() {
        let shown: Vec<&str> = missing.iter().take(5).copied().collect();
        return Err(bad(format!(
            "it does not export {} of the functions it must ({}{})",
            missing.len(),
            shown.join(", "),
            if missing.len() > shown.len() {
                ", …"
            } else {
                ""
            }
        )));
    }
    Ok((bytes, lib))
}

/// The current UTC time as an xs:dateTime, or `SOURCE_DATE_EPOCH`'s
/// (seconds since 1970) when set, as reproducible builds expect.
pub fn generation_time() -> Result<String, String> {
    let seconds = match std::env::var("SOURCE_DATE_EPOCH") {
        Ok(text) => text.trim().parse::<i64>().map_err(|_| {
            format!("SOURCE_DATE_EPOCH '{text}' is not a whole number of seconds since 1970")
        })?,
        Err(_) => std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs() as i64),
    };
    let (days, rest) = (seconds.div_euclid(86_400), seconds.rem_euclid(86_400));
    // Days since 1970-01-01 to a civil date (proleptic Gregorian calendar).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    Ok(format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        rest / 3600,
        rest / 60 % 60,
        rest % 60
    ))
}

/// Write `component` (with `sets` applied) as an FMI 3.0 or 2.0 FMU to
/// `out`, with the adapter library `adapter` as this platform's binary.
/// Returns notes for the user (the glibc the Linux binaries need).
pub fn export(
    component: &Component,
    sets: &[String],
    options: &Options,
    adapter: &Path,
    out: &Path,
) -> Result<Vec<String>, String> {
    let v3 = options.v3;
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
    let Split { structural, others } = split_structural(component.desc(), sets)
        .map_err(|(set, e)| format!("--set '{set}': {e}"))?;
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
    let mut adapter_bytes = crate::files::read_regular(adapter, limit)
        .map_err(|e| format!("cannot read the adapter {}: {e}", adapter.display()))?;
    let mut plugin_bytes = plugin_bytes;
    let plugin_file = plugin_path
        .file_name()
        .ok_or_else(|| format!("{} has no file name", plugin_path.display()))?
        .to_string_lossy()
        .into_owned();
    let prefix = if v3 { "fmi3" } else { "fmi2" };
    // What every binary must export: the FMI functions of this version that
    // this machine's adapter exports (it implements the whole interface).
    let own = super::exports::read(&adapter_bytes)
        .map_err(|e| format!("the adapter {}: {e}", adapter.display()))?;
    let needed: Vec<String> = own
        .exports
        .iter()
        .filter(|n| n.starts_with(prefix))
        .cloned()
        .collect();
    let entry = vec!["physrc_get_entry".to_string()];
    let here = this_platform();
    // (platform, adapter bytes, plugin file in resources/, plugin bytes)
    let mut others: Vec<(&Platform, Vec<u8>, String, Vec<u8>)> = Vec::new();
    let mut seen = Vec::new();
    for b in &options.binaries {
        let p = platform("--add-binary", &b.platform, v3)?;
        if seen.contains(&p.v3) {
            return Err(format!("--add-binary {}: given twice", p.v3));
        }
        seen.push(p.v3);
        let (bytes, _) = check_library("--add-binary", p, &b.file, &needed)?;
        let plugin = options
            .plugins
            .iter()
            .find(|q| platform("--add-plugin", &q.platform, v3).is_ok_and(|q| q.v3 == p.v3));
        if p.v3 == here.v3 {
            // This platform's adapter replaced, e.g. by one built against an old glibc.
            adapter_bytes = bytes;
            if let Some(q) = plugin {
                let (pb, _) = check_library("--add-plugin", p, &q.file, &entry)?;
                same_component(&q.file, &desc)?;
                plugin_bytes = pb;
            }
            continue;
        }
        let Some(q) = plugin else {
            return Err(format!(
                "--add-binary {}: the FMU also needs the component's plugin built for {}: add --add-plugin {}=FILE",
                p.v3, p.v3, p.v3
            ));
        };
        let (pb, _) = check_library("--add-plugin", p, &q.file, &entry)?;
        let name = q
            .file
            .file_name()
            .ok_or_else(|| {
                format!(
                    "--add-plugin {}: {} has no file name",
                    p.v3,
                    q.file.display()
                )
            })?
            .to_string_lossy()
            .into_owned();
        others.push((p, bytes, format!("{}/{name}", p.v3), pb));
    }
    for q in &options.plugins {
        let p = platform("--add-plugin", &q.platform, v3)?;
        if !seen.contains(&p.v3) {
            return Err(format!(
                "--add-plugin {}: no --add-binary {}=FILE for it (the adapter built for that platform)",
                p.v3, p.v3
            ));
        }
    }

    let mut config = format!(
        "# Read by the physrc FMU adapter at instantiation.\nlibrary {plugin_file}\ncomponent {}\n",
        desc.id
    );
    for (p, _, file, _) in &others {
        config += &format!("library-for {} {file}\n", p.v3);
    }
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
    let mut all_plugins = plugin_bytes.clone();
    for (_, _, _, pb) in &others {
        all_plugins.extend_from_slice(pb);
    }
    let token = token(&config, &all_plugins);
    config += &format!("token {token}\n");
    let model_description = if v3 {
        describe::fmi3(&desc, &token, &options.extras)
    } else {
        describe::fmi2(&desc, &token, &options.extras)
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
    let identifier = describe::model_identifier(&desc.id);
    let mut entries: Vec<(String, &[u8], _)> = vec![
        (
            "modelDescription.xml".into(),
            model_description.as_bytes(),
            text,
        ),
        (binary, &adapter_bytes, library),
        (format!("resources/{plugin_file}"), &plugin_bytes, library),
        (format!("resources/{CONFIG_FILE}"), config.as_bytes(), text),
    ];
    for (p, bytes, file, pb) in &others {
        let folder = if v3 { p.v3 } else { p.v2.expect("checked") };
        entries.push((
            format!("binaries/{folder}/{identifier}{}", p.suffix),
            bytes,
            library,
        ));
        entries.push((format!("resources/{file}"), pb, library));
    }
    let mut notes = Vec::new();
    for (what, bytes) in [("binary", &adapter_bytes), ("plugin", &plugin_bytes)] {
        if let Ok(super::exports::Library {
            glibc: Some((major, minor)),
            ..
        }) = super::exports::read(bytes)
        {
            if (major, minor) > (2, 17) {
                notes.push(format!(
                    "the Linux {what} needs glibc {major}.{minor} or newer; for an FMU that loads on glibc 2.17 systems build it with cargo-zigbuild (README, \"Portable FMUs\")"
                ));
            }
        }
    }
    for (name, bytes, options) in entries {
        zip.start_file(name.as_str(), options)
            .and_then(|()| zip.write_all(bytes).map_err(Into::into))
            .map_err(|e| format!("cannot pack {name}: {e}"))?;
    }
    let bytes = zip
        .finish()
        .map_err(|e| format!("cannot pack {}: {e}", out.display()))?
        .into_inner();
    crate::files::write_atomic(out, &bytes).map_err(|e| e.to_string())?;
    Ok(notes)
}

/// Check that the plugin library at `file` has the component being exported,
/// with the same variable table (it replaces the one resolved by id).
fn same_component(file: &Path, desc: &crate::plugin::ComponentDesc) -> Result<(), String> {
    let bad = |why: String| format!("--add-plugin x86_64-linux={}: {why}", file.display());
    let library = crate::plugin::Library::open(file).map_err(|e| bad(e.to_string()))?;
    let found = library.components().into_iter().find(|c| c.id() == desc.id);
    match found {
        None => Err(bad(format!("it has no component '{}'", desc.id))),
        Some(c)
            if c.desc().variables.len() != desc.variables.len()
                || c.desc()
                    .variables
                    .iter()
                    .zip(&desc.variables)
                    .any(|(a, b)| a.name != b.name || a.value_ref != b.value_ref) =>
        {
            Err(bad(format!(
                "its component '{}' has another variable table",
                desc.id
            )))
        }
        Some(_) => Ok(()),
    }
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
