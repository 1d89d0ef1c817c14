//! The one-line scenario error, `FILE:LINE:COL: key 'K': reason`, and the
//! clean-up of parser messages into it.

use std::fmt;
use std::path::PathBuf;

/// A problem with a scenario file, pointing at the text.
#[derive(Debug, Clone)]
pub struct ScenarioError {
    pub file: PathBuf,
    pub position: Option<(usize, usize)>,
    /// Dotted key path, empty for syntax errors.
    pub key: String,
    pub reason: String,
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((line, col)) = self.position {
            write!(f, ":{line}:{col}")?;
        }
        if !self.key.is_empty() {
            write!(f, ": key '{}'", self.key)?;
        }
        write!(f, ": {}", self.reason)
    }
}

impl std::error::Error for ScenarioError {}

/// A message on one line: toml puts hints on lines of their own.
pub(super) fn one_line(message: &str) -> String {
    message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join("; ")
}

/// serde's wording in the scenario file's terms.
pub(super) fn plain_serde(message: &str) -> String {
    let mut m = message
        .replace("unknown field", "unknown key")
        .replace("missing field", "missing key")
        .replace("unknown variant", "unknown value");
    for (rust, plain) in [
        ("expected f64", "expected a number"),
        ("expected u32", "expected a whole number >= 0"),
        ("expected u64", "expected a whole number >= 0"),
        ("expected usize", "expected a whole number >= 0"),
        ("expected a boolean", "expected true or false"),
        ("expected a sequence", "expected an array"),
        ("expected a string", "expected a string (in quotes)"),
    ] {
        m = m.replace(rust, plain);
    }
    m
}
