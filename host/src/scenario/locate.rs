//! Map a dotted key path of a scenario file to its line and column, so
//! errors found after parsing (range checks, unknown plugin variables) can
//! point at the text the user wrote.

use std::ops::Range;
use toml_edit::{ImDocument, Item, Value};

/// 1-based line and column of `byte` in `text`.
pub fn line_col(text: &str, byte: usize) -> (usize, usize) {
    let before = &text[..byte.min(text.len())];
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
}
