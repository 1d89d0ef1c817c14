//! The robustness table: each finding's verdict across labelled variants
//! of the experiment, and whether it is firm (issue 24, item 4).
//!
//! A variant is one slice of this run's grid (a value of each axis besides
//! A and τ) or one slice of another run's folder (`physrc report DIR
//! --variant LABEL=OTHER`). Every variant carries its settings: the
//! scenario copy's values, flattened to dotted keys, with the slice's grid
//! values over them. The keys on which the variants differ are the
//! variant axes, each of one class:
//!
//! - numerics and statistics, [`NUMERICS`]: the seed set (`seed`), the
//!   integrator tolerance (`model.parameters.tolerance`), the readout's
//!   ridge λ (`readout.lambda`). A result of physics must not depend on
//!   them, so a verdict is **firm** only if it is the same under every
//!   value of them;
//! - modelling choices: every other key (sensor noise, node choice
//!   `readout.nodes`, the NARMA input range `task.N.parameters.u_range`,
//!   the arm's parameters, …). These change the experiment, not its
//!   numerics, so they are labelled variants: firmness is judged within
//!   each modelling choice, over the numerics variants that share it.
//!
//! Pure functions of tables and settings; the loading of other folders is
//! in [`load`].

use super::calibration::mark;
use super::{evaluate, Check, Finding, Verdict};
use crate::report::aggregate::{value_text, Table, AMPLITUDE_KEY, TAU_KEY};
use crate::report::markdown::cell;
use anyhow::{bail, Context};
use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// The numerics and statistics keys: firmness is judged over them.
pub const NUMERICS: &[&str] = &["seed", "model.parameters.tolerance", "readout.lambda"];

/// Modelling-choice keys the table is drawn for even without `--variant`
/// (a grid over them is a robustness study); a grid over other keys, such
/// as a calibration's damping × stiffness, has the per-slice overview only.
const MODELLING: &[&str] = &["readout.nodes", "readout.noise"];
/// Task parameters that set the NARMA input range (plugin `narma`).
const NARMA_RANGE: &[&str] = &["u_range", "scale"];

/// Top-level keys that do not decide results: the ones the scenario hash
/// leaves out; `sweep` sets A and τ, which are not variant axes.
const UNCOMPARED: &[&str] = crate::scenario::UNHASHED;

/// A setting's value as compared and shown; [`UNSET`] when a scenario
/// leaves the key at its default.
pub type Settings = BTreeMap<String, String>;
pub const UNSET: &str = "(default)";

/// Whether `key` is a numerics/statistics key.
pub fn is_numerics(key: &str) -> bool {
    NUMERICS.contains(&key)
}

/// Whether a grid over `key` asks for the table.
fn is_robustness_axis(key: &str) -> bool {
    if is_numerics(key) {
        return true;
    }
    let modelling = MODELLING
        .iter()
        .any(|m| key == *m || key.starts_with(&format!("{m}.")));
    let narma = key.starts_with("task.")
        && NARMA_RANGE
            .iter()
            .any(|p| key.ends_with(&format!(".parameters.{p}")));
    modelling || narma
}

/// Another run to compare with: its label, folder, table and settings.
pub struct Run {
    pub label: String,
    pub dir: PathBuf,
    pub table: Table,
    pub settings: Settings,
}

/// This run's settings and the other runs given with `--variant`.
#[derive(Default)]
pub struct Variants {
    /// This run's scenario settings (empty without a scenario copy).
    pub base: Settings,
    pub runs: Vec<Run>,
}

/// A scenario file's settings: every value by dotted key (arrays of
/// tables by index, e.g. `task.0.plugin`), without [`UNCOMPARED`] keys.
pub fn settings_of(text: &str, file: &Path) -> anyhow::Result<Settings> {
    let raw: toml::Table = toml::from_str(text)
        .with_context(|| format!("{}: not a scenario (invalid TOML)", file.display()))?;
    let mut out = Settings::new();
    for (k, v) in &raw {
        if !UNCOMPARED.contains(&k.as_str()) {
            flatten(k, v, &mut out);
        }
    }
    Ok(out)
}

fn flatten(key: &str, v: &toml::Value, out: &mut Settings) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                flatten(&format!("{key}.{k}"), v, out);
            }
        }
        toml::Value::Array(a) if !a.is_empty() && a.iter().all(|x| x.is_table()) => {
            for (i, v) in a.iter().enumerate() {
                flatten(&format!("{key}.{i}"), v, out);
            }
        }
        other => {
            out.insert(key.to_string(), value_text(other));
        }
    }
}

/// Load each `LABEL=DIR` of `--variant`: its trial log and scenario copy.
/// Errors name the folder or file and why it cannot be a variant.
pub fn load(variants: &[(String, PathBuf)]) -> anyhow::Result<Vec<Run>> {
    let mut out: Vec<Run> = Vec::new();
    for (label, dir) in variants {
        if out.iter().any(|r| &r.label == label) {
            bail!(
                "--variant {label}={}: the label '{label}' is given twice",
                dir.display()
            );
        }
        let trials = dir.join(crate::run::output::TRIALS);
        if !trials.exists() {
            bail!(
                "--variant {label}={}: {} does not exist (not a run's output folder)",
                dir.display(),
                trials.display()
            );
        }
        let copy = dir.join("scenario.toml");
        let text = std::fs::read_to_string(&copy).with_context(|| {
            format!(
                "--variant {label}={}: cannot read {} (its settings decide which class of variant it is)",
                dir.display(),
                copy.display()
            )
        })?;
        let settings = settings_of(&text, &copy)?;
        let records = crate::run::output::read_log(dir)
            .with_context(|| format!("--variant {label}={}", dir.display()))?;
        out.push(Run {
            label: label.clone(),
            dir: dir.clone(),
            table: Table::from_records(&records),
            settings,
        });
    }
    Ok(out)
}

/// One row of the table: a slice of this run or of a variant run.
pub struct Column {
    /// "this run" or the `--variant` label.
    pub source: String,
    pub settings: Settings,
    pub found: Vec<Finding>,
}

/// The variants of `t` (its slices, over `base`) and of every run.
pub fn columns(t: &Table, variants: &Variants) -> Vec<Column> {
    let mut out = Vec::new();
    let mut add = |source: &str, table: &Table, base: &Settings| {
        for s in table.slices() {
            let mut settings = base.clone();
            settings.remove(AMPLITUDE_KEY);
            settings.remove(TAU_KEY);
            for (k, v) in &s.points[0].point {
                if k != AMPLITUDE_KEY && k != TAU_KEY {
                    settings.insert(k.clone(), value_text(v));
                }
            }
            out.push(Column {
                source: source.to_string(),
                settings,
                found: evaluate(&s.points),
            });
        }
    };
    add("this run", t, &variants.base);
    for r in &variants.runs {
        add(&r.label, &r.table, &r.settings);
    }
    out
}

/// The keys on which the columns differ, in key order. The information
/// processing capacity analysis (`[capacity]`) is left out: no finding is
/// decided on it, so a run with it and one without are the same variant.
pub fn differing(columns: &[Column]) -> Vec<String> {
    let keys: BTreeSet<&String> = columns.iter().flat_map(|c| c.settings.keys()).collect();
    keys.into_iter()
        .filter(|k| *k != "capacity" && !k.starts_with("capacity."))
        .filter(|k| {
            let first = value(&columns[0], k);
            columns.iter().any(|c| value(c, k) != first)
        })
        .cloned()
        .collect()
}

fn value<'a>(c: &'a Column, key: &str) -> &'a str {
    c.settings.get(key).map_or(UNSET, String::as_str)
}

/// How one finding (or reading) fares under the numerics variants of one
/// modelling choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Firmness {
    /// Reproduced under every variant.
    FirmReproduced,
    /// Not reproduced under any variant.
    FirmNotReproduced,
    /// Reproduced under some variants and not under others.
    Flips,
    /// Not testable under some variant (or all).
    Untested,
    /// No numerics key varies within this modelling choice.
    NoNumericsVariant,
}

impl Firmness {
    pub fn text(self) -> &'static str {
        match self {
            Firmness::FirmReproduced => "firm ✓",
            Firmness::FirmNotReproduced => "firm ✗",
            Firmness::Flips => "not firm",
            Firmness::Untested => "–",
            Firmness::NoNumericsVariant => "(one variant)",
        }
    }
}

/// Firmness of a verdict over the checks of one group's columns;
/// `varied` says whether a numerics key varies among them.
pub fn firmness(checks: &[&Check], varied: bool) -> Firmness {
    if checks.iter().any(|c| c.verdict == Verdict::NotTestable) {
        return Firmness::Untested;
    }
    if !varied {
        return Firmness::NoNumericsVariant;
    }
    let holds = checks
        .iter()
        .filter(|c| c.verdict == Verdict::Reproduced)
        .count();
    if holds == checks.len() {
        Firmness::FirmReproduced
    } else if holds == 0 {
        Firmness::FirmNotReproduced
    } else {
        Firmness::Flips
    }
}

/// One modelling choice: the columns sharing its values of the differing
/// modelling keys, the numerics keys that vary among them, and each
/// finding's firmness (findings in order, second readings after their
/// finding, as in [`readings`]).
pub struct Group {
    /// (key, value) of the modelling keys; empty when none differ.
    pub choice: Vec<(String, String)>,
    pub columns: Vec<usize>,
    /// Numerics keys with more than one value among the columns.
    pub varied: Vec<String>,
    pub firm: Vec<Firmness>,
}

/// Each finding's checks in table order: the verdict, then its second
/// reading, with the column name of each.
pub fn readings(found: &[Finding]) -> Vec<(String, &Check)> {
    let mut out = Vec::new();
    for f in found {
        out.push((f.id.to_string(), &f.check));
        if let Some(a) = &f.alt {
            out.push((format!("{} {}", f.id, a.label), &a.check));
        }
    }
    out
}

/// The columns grouped by modelling choice, with firmness per finding.
pub fn groups(columns: &[Column], keys: &[String]) -> Vec<Group> {
    let modelling: Vec<&String> = keys.iter().filter(|k| !is_numerics(k)).collect();
    let numerics: Vec<&String> = keys.iter().filter(|k| is_numerics(k)).collect();
    let mut out: Vec<Group> = Vec::new();
    for (i, c) in columns.iter().enumerate() {
        let choice: Vec<(String, String)> = modelling
            .iter()
            .map(|k| ((*k).clone(), value(c, k).to_string()))
            .collect();
        match out.iter_mut().find(|g| g.choice == choice) {
            Some(g) => g.columns.push(i),
            None => out.push(Group {
                choice,
                columns: vec![i],
                varied: Vec::new(),
                firm: Vec::new(),
            }),
        }
    }
    for g in &mut out {
        g.varied = numerics
            .iter()
            .filter(|k| {
                let v: BTreeSet<&str> = g.columns.iter().map(|&i| value(&columns[i], k)).collect();
                v.len() > 1
            })
            .map(|k| (*k).clone())
            .collect();
        let per: Vec<Vec<(String, &Check)>> = g
            .columns
            .iter()
            .map(|&i| readings(&columns[i].found))
            .collect();
        let n = per.iter().map(Vec::len).min().unwrap_or(0);
        g.firm = (0..n)
            .map(|j| {
                let checks: Vec<&Check> = per.iter().map(|r| r[j].1).collect();
                firmness(&checks, !g.varied.is_empty())
            })
            .collect();
    }
    out
}

/// The table, when there is something to compare: another run given, or
/// a grid axis of [`is_robustness_axis`].
pub fn write(s: &mut String, t: &Table, variants: &Variants) {
    let columns = columns(t, variants);
    let keys = differing(&columns);
    if columns.len() < 2
        || (variants.runs.is_empty() && !keys.iter().any(|k| is_robustness_axis(k)))
    {
        return;
    }
    let groups = groups(&columns, &keys);
    let names: Vec<String> = readings(&columns[0].found)
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    let _ = writeln!(s, "\n### Robustness across variants\n");
    let _ = writeln!(
        s,
        "One row per variant: a slice of this run's grid, or of another run's folder given with `physrc report --variant LABEL=DIR` (listed below). The settings in which the variants differ are classed as **numerics/statistics** (the seed set `seed`, the integrator tolerance `model.parameters.tolerance`, the readout's λ `readout.lambda`) or **modelling choices** (every other setting: sensor noise, node choice `readout.nodes`, the NARMA input range, the arm's parameters). A verdict is **firm** when it is the same under every numerics variant of one modelling choice: *firm ✓* reproduced under all, *firm ✗* reproduced under none, *not firm* when it flips, – when not testable under one of them, *(one variant)* when no numerics setting varies. Modelling choices are not used for firmness: each has its own firm row. ✓ reproduced, ✗ not reproduced, – not testable; `3 lenient` and `6 column` are second readings, not counted.\n"
    );
    if !variants.runs.is_empty() {
        for r in &variants.runs {
            let _ = writeln!(s, "- `{}`: `{}`", r.label, r.dir.display());
        }
        let _ = writeln!(s);
    }
    let unpaired: Vec<&String> = keys
        .iter()
        .filter(|k| *k != "seed" && t.keys.contains(k) && !crate::scenario::reads_only(k))
        .collect();
    if !unpaired.is_empty() {
        let list: Vec<String> = unpaired.iter().map(|k| format!("`{k}`")).collect();
        let _ = writeln!(
            s,
            "The grid axis {} also changes the trial seeds (a trial's seed follows from the scenario seed and the point's values of every axis that decides the simulation), so variants along it differ in their random inputs too. Readout, task and capacity axes keep the seeds (paired variants), and variants in separate folders with the same `seed` and (A, τ) grid share them.\n",
            list.join(", ")
        );
    }
    let mut header = vec!["variant".to_string()];
    header.extend(keys.iter().map(|k| {
        format!(
            "`{k}` ({})",
            if is_numerics(k) {
                "numerics"
            } else {
                "modelling"
            }
        )
    }));
    header.extend(names.iter().cloned());
    let _ = writeln!(s, "| {} |", header.join(" | "));
    let _ = writeln!(s, "|{}", "---|".repeat(header.len()));
    for g in &groups {
        for &i in &g.columns {
            let c = &columns[i];
            let mut cells = vec![cell(&c.source)];
            cells.extend(keys.iter().map(|k| cell(value(c, k))));
            cells.extend(
                readings(&c.found)
                    .iter()
                    .map(|(_, ch)| mark(ch.verdict).to_string()),
            );
            let _ = writeln!(s, "| {} |", cells.join(" | "));
        }
        let mut cells = vec![format!("**firm** ({})", cell(&choice_text(g)))];
        cells.extend(keys.iter().map(|_| String::new()));
        cells.extend(g.firm.iter().map(|f| format!("**{}**", f.text())));
        let _ = writeln!(s, "| {} |", cells.join(" | "));
    }
    let _ = writeln!(s);
    for g in &groups {
        let counted: Vec<&Firmness> = readings(&columns[g.columns[0]].found)
            .iter()
            .zip(&g.firm)
            .filter(|((n, _), _)| !n.contains(' '))
            .map(|(_, f)| f)
            .collect();
        let firm = counted
            .iter()
            .filter(|f| ***f == Firmness::FirmReproduced)
            .count();
        let missing: Vec<&str> = NUMERICS
            .iter()
            .copied()
            .filter(|k| !g.varied.iter().any(|v| v == k))
            .collect();
        let _ = writeln!(
            s,
            "- {}: **{firm} of {}** findings firmly reproduced{}{}.",
            choice_text(g),
            counted.len(),
            if g.varied.is_empty() {
                " (no numerics setting varies, so none can be firm)".to_string()
            } else {
                format!(
                    " over {}",
                    g.varied
                        .iter()
                        .map(|k| format!("`{k}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            },
            if missing.is_empty() || g.varied.is_empty() {
                String::new()
            } else {
                format!(
                    "; not varied: {}",
                    missing
                        .iter()
                        .map(|k| format!("`{k}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            }
        );
    }
}

/// "readout.nodes = ["q[0..9]"]", or "every variant" without modelling keys.
fn choice_text(g: &Group) -> String {
    if g.choice.is_empty() {
        return "every variant".into();
    }
    g.choice
        .iter()
        .map(|(k, v)| format!("{k} = {v}"))
        .collect::<Vec<_>>()
        .join(", ")
}
