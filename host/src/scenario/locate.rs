//! Map a dotted key path of a scenario file to its line and column, so
//! errors found after parsing (range checks, unknown plugin variables) can
//! point at the text the user wrote.

use std::ops::Range;
use toml_edit::{ImDocument, Item, Table, Value};

/// 1-based line and column of `byte` in `text`.
pub fn line_col(text: &str, byte: usize) -> (usize, usize) {
    let mut end = byte.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = &text[..end];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Where the value at `path` starts (e.g. `["timing", "tau"]`, or
/// `["task", "1", "plugin"]` for the second `[[task]]`). When the full path
/// is not spelled out, the deepest enclosing item that is.
pub fn locate(text: &str, path: &[&str]) -> Option<(usize, usize)> {
    let doc = ImDocument::parse(text).ok()?;
    item_span(doc.as_item(), path, None).map(|s| line_col(text, s.start))
}

/// The dotted key path of the key or value at `byte` (the inverse of
/// [`locate`]): `timing.tau`, `task.1.plugin`. For an error that serde
/// reports with a span but without naming the key. None when the text does
/// not parse or `byte` is outside every key.
pub fn key_at(text: &str, byte: usize) -> Option<String> {
    let doc = ImDocument::parse(text).ok()?;
    let mut path = Vec::new();
    table_key_at(doc.as_table(), byte, &mut path);
    (!path.is_empty()).then(|| path.join("."))
}

fn covers(span: Option<Range<usize>>, byte: usize) -> bool {
    span.is_some_and(|s| s.contains(&byte) || (s.is_empty() && s.start == byte))
}

/// Push the path below `table` that holds `byte`; true if found.
fn table_key_at(table: &Table, byte: usize, path: &mut Vec<String>) -> bool {
    for (name, item) in table.iter() {
        path.push(name.to_string());
        if covers(table.key(name).and_then(|k| k.span()), byte) || item_key_at(item, byte, path) {
            return true;
        }
        path.pop();
    }
    false
}

fn item_key_at(item: &Item, byte: usize, path: &mut Vec<String>) -> bool {
    match item {
        Item::Table(t) => table_key_at(t, byte, path) || covers(t.span(), byte),
        Item::ArrayOfTables(a) => {
            for (i, t) in a.iter().enumerate() {
                path.push(i.to_string());
                if table_key_at(t, byte, path) || covers(t.span(), byte) {
                    return true;
                }
                path.pop();
            }
            false
        }
        Item::Value(v) => value_key_at(v, byte, path),
        Item::None => false,
    }
}

fn value_key_at(value: &Value, byte: usize, path: &mut Vec<String>) -> bool {
    match value {
        Value::InlineTable(t) => {
            for (name, v) in t.iter() {
                path.push(name.to_string());
                if covers(t.key(name).and_then(|k| k.span()), byte) || value_key_at(v, byte, path) {
                    return true;
                }
                path.pop();
            }
        }
        Value::Array(a) => {
            for (i, v) in a.iter().enumerate() {
                path.push(i.to_string());
                if value_key_at(v, byte, path) {
                    return true;
                }
                path.pop();
            }
        }
        _ => {}
    }
    covers(value.span(), byte)
}

fn item_span(item: &Item, path: &[&str], best: Option<Range<usize>>) -> Option<Range<usize>> {
    let best = item.span().or(best);
    let Some((key, rest)) = path.split_first() else {
        return best;
    };
    match item {
        Item::Table(t) => match t.get(key) {
            Some(next) => item_span(next, rest, best),
            None => best,
        },
        Item::ArrayOfTables(a) => match key.parse::<usize>().ok().and_then(|i| a.get(i)) {
            Some(table) => {
                let here = table.span().or(best);
                match rest.split_first() {
                    Some((k, r)) => match table.get(k) {
                        Some(next) => item_span(next, r, here),
                        None => here,
                    },
                    None => here,
                }
            }
            None => best,
        },
        Item::Value(v) => value_span(v, path, best),
        Item::None => best,
    }
}

fn value_span(value: &Value, path: &[&str], best: Option<Range<usize>>) -> Option<Range<usize>> {
    let best = value.span().or(best);
    let Some((key, rest)) = path.split_first() else {
        return best;
    };
    let next = match value {
        Value::InlineTable(t) => t.get(key),
        Value::Array(a) => key.parse::<usize>().ok().and_then(|i| a.get(i)),
        _ => None,
    };
    match next {
        Some(v) => value_span(v, rest, best),
        None => best,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_nested_keys_and_array_tables() {
        let text = "seed = 1\n[timing]\ntau = -1\n[[task]]\nplugin = \"a\"\n[[task]]\nplugin = \"b\"\nparameters = { scale = 2 }\n";
        assert_eq!(locate(text, &["timing", "tau"]), Some((3, 7)));
        assert_eq!(locate(text, &["task", "1", "plugin"]), Some((7, 10)));
        assert_eq!(
            locate(text, &["task", "1", "parameters", "scale"]),
            Some((8, 24))
        );
        assert_eq!(locate(text, &["seed"]), Some((1, 8)));
    }

    #[test]
    fn names_the_key_at_a_position() {
        let text = "seed = 1\n[timing]\ntau = -1\n[[task]]\nplugin = \"a\"\n[[task]]\nplugin = \"b\"\nparameters = { scale = [2, 3] }\n";
        let at = |needle: &str| key_at(text, text.find(needle).unwrap());
        assert_eq!(at("seed").as_deref(), Some("seed"));
        assert_eq!(at("-1").as_deref(), Some("timing.tau"));
        assert_eq!(at("[timing]").as_deref(), Some("timing"));
        assert_eq!(at("\"b\"").as_deref(), Some("task.1.plugin"));
        assert_eq!(at("3]").as_deref(), Some("task.1.parameters.scale.1"));
        assert_eq!(key_at("a = [", 2), None);
    }

    #[test]
    fn line_col_survives_positions_inside_a_character() {
        assert_eq!(line_col("τ = 1", 1), (1, 1));
        assert_eq!(line_col("a\nb", 99), (2, 2));
    }
}
