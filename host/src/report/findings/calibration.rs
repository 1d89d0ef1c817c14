//! The findings per value of the grid axes other than A and τ (e.g. one
//! row per (damping, stiffness) of a calibration study): which findings
//! hold in each, and how many.

use super::bootstrap::{percent, Confidence};
use super::{evaluate, Finding, Verdict};
use crate::report::aggregate::{value_text, Table, AMPLITUDE_KEY, TAU_KEY};
use crate::report::markdown::cell;
use std::collections::BTreeMap;
use std::fmt::Write;

/// The findings of one slice.
pub struct SliceFindings {
    /// Empty when the grid has no axis besides A and τ.
    pub label: String,
    /// The slice's values of the other axes, by dotted key.
    pub values: BTreeMap<String, toml::Value>,
    pub found: Vec<Finding>,
}

impl SliceFindings {
    pub fn count(&self, v: Verdict) -> usize {
        self.found.iter().filter(|f| f.check.verdict == v).count()
    }

    /// The value of axis `key` as a number, if the slice has one.
    pub fn number(&self, key: &str) -> Option<f64> {
        match self.values.get(key)? {
            toml::Value::Float(x) => Some(*x),
            toml::Value::Integer(i) => Some(*i as f64),
            _ => None,
        }
    }
}

/// Every slice of `t`, in order of first appearance, with its findings.
pub fn by_slice(t: &Table) -> Vec<SliceFindings> {
    t.slices()
        .into_iter()
        .map(|s| SliceFindings {
            values: s.points[0]
                .point
                .iter()
                .filter(|(k, _)| k.as_str() != AMPLITUDE_KEY && k.as_str() != TAU_KEY)
                .map(|(k, v)| (k.clone(), v.clone()))
                .collect(),
            found: evaluate(&s.points),
            label: s.label,
        })
        .collect()
}

/// The overview table: one row per slice, a column per finding (✓ holds,
/// ✗ does not, – not testable, with the bootstrap share), and the count.
pub fn overview(s: &mut String, slices: &[SliceFindings], conf: Option<&Confidence>) {
    let Some(first) = slices.first() else {
        return;
    };
    let keys: Vec<&String> = first.values.keys().collect();
    let ids: Vec<String> = first
        .found
        .iter()
        .flat_map(|f| {
            std::iter::once(f.id.to_string())
                .chain(f.alt.as_ref().map(|a| format!("{} {}", f.id, a.label)))
        })
        .collect();
    let _ = writeln!(s, "\n### Findings per value of the other grid axes\n");
    let _ = writeln!(
        s,
        "One row per combination of {}: ✓ reproduced, ✗ not reproduced, – not testable{}; a column named with a reading (e.g. `3 lenient`) is the finding's second reading, not counted.\n",
        keys.iter()
            .map(|k| format!("`{k}`"))
            .collect::<Vec<_>>()
            .join(", "),
        if conf.is_some() {
            "; the percentage is how often the finding holds over the bootstrap resamples"
        } else {
            ""
        }
    );
    let mut header: Vec<String> = keys
        .iter()
        .map(|k| k.rsplit('.').next().unwrap_or(k).to_string())
        .collect();
    header.extend(ids.iter().cloned());
    header.push("reproduced".into());
    let _ = writeln!(s, "| {} |", header.join(" | "));
    let _ = writeln!(s, "|{}", "---|".repeat(header.len()));
    for sl in slices {
        let mut cells: Vec<String> = keys
            .iter()
            .map(|k| sl.values.get(*k).map(value_text).unwrap_or_default())
            .map(|v| cell(&v))
            .collect();
        for f in &sl.found {
            let share = conf.and_then(|c| c.of(&sl.label, f.id));
            cells.push(marked(f.check.verdict, share));
            if let Some(alt) = &f.alt {
                let share = conf.and_then(|c| c.of_alt(&sl.label, f.id));
                cells.push(marked(alt.check.verdict, share));
            }
        }
        cells.push(format!(
            "**{}** of {}",
            sl.count(Verdict::Reproduced),
            sl.found.len()
        ));
        let _ = writeln!(s, "| {} |", cells.join(" | "));
    }
    if let Some((best, expected)) = best(slices, conf) {
        let _ = writeln!(
            s,
            "\nMost findings reproduced: {} ({} of {}{}).",
            if best.label.is_empty() {
                "the one slice"
            } else {
                &best.label
            },
            best.count(Verdict::Reproduced),
            best.found.len(),
            expected.map_or(String::new(), |e| format!(
                "; {e:.2} expected over the resamples"
            ))
        );
    }
}

/// ✓ reproduced, ✗ not reproduced, – not testable; with the bootstrap
/// share when there is one.
pub fn mark(v: Verdict) -> &'static str {
    match v {
        Verdict::Reproduced => "✓",
        Verdict::NotReproduced => "✗",
        Verdict::NotTestable => "–",
    }
}

fn marked(v: Verdict, share: Option<f64>) -> String {
    match share.filter(|_| v != Verdict::NotTestable) {
        Some(p) => format!("{} {}", mark(v), percent(p)),
        None => mark(v).to_string(),
    }
}

/// The slice with the most findings reproduced; ties go to the larger sum
/// of bootstrap shares (the expected count), then to the first.
pub fn best<'a>(
    slices: &'a [SliceFindings],
    conf: Option<&Confidence>,
) -> Option<(&'a SliceFindings, Option<f64>)> {
    let expected = |sl: &SliceFindings| {
        conf.map(|c| {
            sl.found
                .iter()
                .filter_map(|f| c.of(&sl.label, f.id))
                .sum::<f64>()
        })
    };
    let mut out: Option<(&SliceFindings, Option<f64>)> = None;
    for sl in slices {
        let e = expected(sl);
        let better = out.is_none_or(|(b, be)| {
            let (n, bn) = (sl.count(Verdict::Reproduced), b.count(Verdict::Reproduced));
            n > bn || (n == bn && e.unwrap_or(0.0) > be.unwrap_or(0.0))
        });
        if better {
            out = Some((sl, e));
        }
    }
    out
}
