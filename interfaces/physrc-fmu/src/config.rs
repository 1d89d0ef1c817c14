//! The FMU's `resources/physrc-fmu.txt`: which plugin library and component
//! to load, the instantiation token, and the start values set at export.
//! `library` names the plugin built for the exporting machine's platform;
//! `library-for PLATFORM FILE` lines name the ones `--add-plugin` packed
//! for other platforms, of which the adapter takes its own.

use std::path::Path;

/// Start values set at export, applied after every instantiate and reset.
pub enum StartValues {
    F64(u32, Vec<f64>),
    I64(u32, Vec<i64>),
}

/// This build's FMI 3.0 platform tuple (`x86_64-windows`, `aarch64-darwin`, …).
pub fn platform() -> String {
    let os = match std::env::consts::OS {
        "macos" => "darwin",
        other => other,
    };
    format!("{}-{os}", std::env::consts::ARCH)
}

pub struct Config {
    /// The plugin library for this build's platform, relative to `resources/` ('/'-separated).
    pub library: String,
    pub component: String,
    pub token: String,
    pub starts: Vec<StartValues>,
}

/// The configuration file's name inside `resources/`.
pub const FILE: &str = "physrc-fmu.txt";

impl Config {
    pub fn read(resources: &Path) -> Result<Config, String> {
        let path = resources.join(FILE);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let mut config = Config {
            library: String::new(),
            component: String::new(),
            token: String::new(),
            starts: Vec::new(),
        };
        let own = platform();
        let mut own_set = false;
        for (n, line) in text.lines().enumerate() {
            let bad = || format!("{} line {}: cannot read '{line}'", path.display(), n + 1);
            let mut words = line.split_whitespace();
            match words.next() {
                None | Some("#") => {}
                Some(w) if w.starts_with('#') => {}
                Some("library") if config.library.is_empty() || !own_set => {
                    config.library = words.next().ok_or_else(bad)?.to_string()
                }
                Some("library") => {}
                Some("library-for") => {
                    let (Some(p), Some(file)) = (words.next(), words.next()) else {
                        return Err(bad());
                    };
                    if p == own {
                        config.library = file.to_string();
                        own_set = true;
                    }
                }
                Some("component") => config.component = words.next().ok_or_else(bad)?.to_string(),
                Some("token") => config.token = words.next().ok_or_else(bad)?.to_string(),
                Some("start") => {
                    let vr: u32 = words.next().and_then(|w| w.parse().ok()).ok_or_else(bad)?;
                    let ty = words.next().ok_or_else(bad)?;
                    let rest: Vec<&str> = words.collect();
                    config.starts.push(match ty {
                        "f64" => StartValues::F64(
                            vr,
                            rest.iter()
                                .map(|w| w.parse().map_err(|_| bad()))
                                .collect::<Result<_, _>>()?,
                        ),
                        "i64" => StartValues::I64(
                            vr,
                            rest.iter()
                                .map(|w| w.parse().map_err(|_| bad()))
                                .collect::<Result<_, _>>()?,
                        ),
                        _ => return Err(bad()),
                    });
                }
                Some(_) => return Err(bad()),
            }
        }
        if config.library.is_empty() || config.component.is_empty() {
            return Err(format!("{} names no library or component", path.display()));
        }
        Ok(config)
    }
}
