//! Finding a scenario's plugin by id or path, with its role checked, and a
//! helpful message when it cannot be found.

use super::Context;
use crate::plugin::{Component, PluginError, SearchPath};
use crate::scenario::ScenarioError;
use physrc_abi::Role;
use std::path::Path;

/// The component named at `key` for a slot of `role`.
pub(super) fn component(
    cx: &Context,
    key: &str,
    name: &str,
    role: Role,
) -> Result<Component, ScenarioError> {
    let name = if crate::catalog::looks_like_path(name) && Path::new(name).is_relative() {
        cx.scenario.dir().join(name).to_string_lossy().into_owned()
    } else {
        name.to_string()
    };
    let component = crate::catalog::resolve(cx.search, &name)
        .map_err(|e| cx.err(key, explain_not_found(cx.search, &name, e)))?;
    if component.desc().role != role {
        let article = if role == Role::Input { "an" } else { "a" };
        return Err(cx.err(
            key,
            format!(
                "'{}' is a {} plugin, this slot needs {article} {role} plugin",
                component.id(),
                component.desc().role
            ),
        ));
    }
    Ok(component)
}

/// The message for a plugin that cannot be resolved. A library named like
/// the id that fails to load (e.g. built for another ABI major) is the
/// likely culprit, so say why it failed instead of only "not found"; for a
/// mistyped id, suggest the closest one found.
fn explain_not_found(search: &SearchPath, name: &str, error: PluginError) -> String {
    let PluginError::NotFound { found, .. } = &error else {
        return error.to_string();
    };
    let conventional = format!(
        "{}{}{}",
        std::env::consts::DLL_PREFIX,
        name.replace('-', "_"),
        crate::plugin::LIBRARY_SUFFIX
    );
    for dir in &search.dirs {
        let path = dir.join(&conventional);
        if path.is_file() {
            if let Err(e) = crate::catalog::open(&path) {
                return e.to_string();
            }
        }
    }
    let closest = found
        .split(", ")
        .filter(|c| *c != "none")
        .map(|c| (edit_distance(c, name), c))
        .min()
        .filter(|(d, c)| *d <= 2.max(c.len() / 3));
    match closest {
        Some((_, c)) => format!("{error}; did you mean '{c}'?"),
        None => error.to_string(),
    }
}

/// Levenshtein distance, for "did you mean".
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (diagonal + usize::from(ca != *cb))
                .min(row[j] + 1)
                .min(above + 1);
            diagonal = above;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::edit_distance;

    #[test]
    fn edit_distance_counts_single_character_edits() {
        assert_eq!(edit_distance("dealy-line", "delay-line"), 2);
        assert_eq!(edit_distance("esn", "esn"), 0);
        assert_eq!(edit_distance("", "narma"), 5);
        assert_eq!(edit_distance("cc-arm", "cog-arm"), 2);
    }
}
