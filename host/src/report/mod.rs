//! Summaries, figures and the Markdown report of a run, rebuilt from the
//! trial log alone (`trials.jsonl`, plus `series.jsonl` for the time-series
//! figure): `summary.csv`, `figures/*.svg`, `report.md`. Also the joining
//! of shard folders (`physrc merge`).

pub mod aggregate;
pub mod compare;
pub mod figures;
pub mod findings;
pub mod grid;
pub mod ipc;
pub mod markdown;
pub mod merge;
pub mod series;
pub mod stats;
pub mod summary;

use crate::run::output::{SERIES, TRIALS};
use anyhow::bail;
use std::path::{Path, PathBuf};

/// What [`write_all`] wrote.
#[derive(Debug, Clone)]
pub struct Written {
    pub report: PathBuf,
    pub summary: PathBuf,
    pub figures: Vec<PathBuf>,
    pub ok: usize,
    pub failed: usize,
}

/// Write everything derived from `dir/trials.jsonl`: `summary.csv`, the
/// figures in `figures/`, and `report.md`. With `verbose`, say where.
pub fn write_all(dir: &Path, verbose: bool) -> anyhow::Result<Written> {
    write_with(dir, verbose, &[])
}

/// [`write_all`], with other runs' folders (label, folder) as variants in
/// the findings' robustness table (`physrc report --variant`).
pub fn write_with(
    dir: &Path,
    verbose: bool,
    variants: &[(String, PathBuf)],
) -> anyhow::Result<Written> {
    let trials = dir.join(TRIALS);
    if !trials.exists() {
        bail!(
            "{} has no {TRIALS}: not a run's output folder",
            dir.display()
        );
    }
    let records = crate::run::output::read_log(dir)?;
    let (series, bad_series) = series::read(&dir.join(SERIES))?;
    let table = aggregate::Table::from_records(&records);
    let copy = scenario_copy(dir);
    let expected = copy.as_ref().and_then(expected);
    let profile = copy.as_ref().and_then(|s| s.base.report.findings.clone());
    let model = copy.as_ref().and_then(model_settings);
    let mut others = findings::Variants::default();
    if !variants.is_empty() {
        let copy_path = dir.join("scenario.toml");
        let Some(scenario) = copy.as_ref().filter(|_| profile.is_some()) else {
            bail!(
                "--variant needs a findings profile to compare: {} has none (`[report] findings`), or cannot be read",
                copy_path.display()
            );
        };
        others.base = findings::robustness::settings_of(&scenario.text, &copy_path)?;
        others.runs = findings::robustness::load(variants)?;
    } else if let Some(scenario) = copy.as_ref() {
        others.base =
            findings::robustness::settings_of(&scenario.text, &dir.join("scenario.toml"))?;
    }

    let summary_path = dir.join(summary::FILE);
    // Atomic and never through a link: a full disk keeps the old summary.
    crate::files::write_atomic(&summary_path, summary::csv(&table).as_bytes())?;
    let mut figures = figures::write(dir, &table, &series)?;
    let mut confidence = None;
    if let Some(profile) = profile.as_deref() {
        let extra = findings::figures(profile, &table)?;
        figures::save(dir, &extra)?;
        figures.extend(extra);
        confidence = findings::confidence(profile, &records);
    }
    let text = markdown::render(&markdown::Inputs {
        table: &table,
        figures: &figures,
        expected: expected.as_ref(),
        version: env!("CARGO_PKG_VERSION"),
        series_lines: series.len(),
        bad_series_lines: bad_series,
        findings: profile.as_deref(),
        confidence: confidence.as_ref(),
        variants: &others,
        model: model.as_ref(),
    });
    let report = dir.join(markdown::FILE);
    crate::files::write_atomic(&report, text.as_bytes())?;
    let written = Written {
        report,
        summary: summary_path,
        figures: figures.iter().map(|f| dir.join(&f.file)).collect(),
        ok: table.ok(),
        failed: table.failed(),
    };
    if verbose {
        crate::say!(
            "report: {} ({} trial(s) ok, {} failed; {} figure(s) in {}; {})",
            written.report.display(),
            written.ok,
            written.failed,
            written.figures.len(),
            dir.join(figures::FOLDER).display(),
            summary::FILE
        );
    }
    Ok(written)
}

/// The folder's copy of its scenario, if readable.
fn scenario_copy(dir: &Path) -> Option<crate::scenario::Scenario> {
    let path = dir.join("scenario.toml");
    let text = crate::files::read_own_text(&path).ok()?;
    crate::scenario::Scenario::parse(&path, &text).ok()
}

/// The model's plugin and the parameters the scenario sets or sweeps; None
/// for recordings, which have no model.
fn model_settings(scenario: &crate::scenario::Scenario) -> Option<markdown::ModelSettings> {
    if scenario.base.data.is_some() {
        return None;
    }
    let text = aggregate::value_text;
    let model = &scenario.base.model;
    let mut plugin = model.plugin.clone();
    let mut parameters: Vec<(String, String)> = model
        .parameters
        .iter()
        .map(|(k, v)| (k.clone(), text(v)))
        .collect();
    for (key, values) in &scenario.base.sweep.grid {
        let swept = format!(
            "swept: {}",
            values.iter().map(text).collect::<Vec<_>>().join(", ")
        );
        if key == "model.plugin" {
            plugin = swept;
        } else if let Some(name) = key.strip_prefix("model.parameters.") {
            match parameters.iter_mut().find(|(n, _)| n == name) {
                Some(p) => p.1 = swept,
                None => parameters.push((name.to_string(), swept)),
            }
        }
    }
    parameters.sort();
    Some(markdown::ModelSettings { plugin, parameters })
}

/// Trials per point that the scenario expects; None if its grid is unusable.
fn expected(scenario: &crate::scenario::Scenario) -> Option<markdown::Expected> {
    let points = scenario.points().ok()?;
    let trials = scenario.base.sweep.trials;
    Some(markdown::Expected {
        trials: points.iter().map(|p| (p.label(), trials)).collect(),
    })
}
