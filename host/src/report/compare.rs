//! Two runs' summaries side by side: how far each mean of a run lies from
//! the same point, target and metric of a reference run, in standard errors
//! of the reference mean. The check for a change that should not move the
//! results (an integrator setting, a model's build, an FMU in place of a
//! plugin): run the same scenario both ways, or a converged reference of
//! some of its points, and compare.
//!
//! Trials with the same seeds give paired results, so a deviation of a few
//! standard errors is already systematic; the standard error is the
//! reference's own spread over its trials, which is what a reader of the
//! reference would take as its precision.

use super::summary;
use anyhow::{bail, Context};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One row of `summary.csv` as compared: its mean, sample std and count,
/// and where the point sits in (A, τ) (NaN when the run has no such axis).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Value {
    pub mean: f64,
    pub std: f64,
    pub n: usize,
    pub amplitude: f64,
    pub tau: f64,
}

/// (point label, task, target, metric).
pub type Key = (String, String, String, String);

/// A summary read back: every row by its key.
pub type Summary = BTreeMap<Key, Value>;

/// Where to read a summary: `summary.csv` inside a folder, or the file.
pub fn summary_path(path: &Path) -> PathBuf {
    if path.is_dir() {
        path.join(summary::FILE)
    } else {
        path.to_path_buf()
    }
}

/// Parses the text of a `summary.csv` (`file` names it in errors).
pub fn parse(file: &Path, text: &str) -> anyhow::Result<Summary> {
    let mut reader = csv::ReaderBuilder::new().from_reader(text.as_bytes());
    let header = reader
        .headers()
        .with_context(|| format!("{}: cannot read the header", file.display()))?
        .clone();
    let column = |name: &str| {
        header.iter().position(|h| h == name).ok_or_else(|| {
            anyhow::anyhow!(
                "{}: no column `{name}` in the header: not a physrc summary.csv",
                file.display()
            )
        })
    };
    let label = column(summary::LABEL)?;
    let [amplitude, tau, task, target, metric, mean, std, n, _] =
        summary::SCORE_COLUMNS.map(column);
    let (task, target, metric) = (task?, target?, metric?);
    // Only the figure uses where a point sits; a summary without it compares.
    let (amplitude, tau) = (amplitude.ok(), tau.ok());
    let (mean, std, n) = (mean?, std?, n?);
    let mut out = Summary::new();
    for (i, row) in reader.records().enumerate() {
        let line = i + 2;
        let row = row.with_context(|| format!("{}:{line}: not a CSV row", file.display()))?;
        let cell = |c: usize| row.get(c).unwrap_or("");
        if cell(metric).is_empty() {
            continue; // a point without scores (every trial failed)
        }
        let number = |c: usize, name: &str| -> anyhow::Result<f64> {
            let s = cell(c);
            if s.is_empty() {
                return Ok(f64::NAN);
            }
            s.parse().map_err(|_| {
                anyhow::anyhow!(
                    "{}:{line}: column `{name}`: {s:?} is not a number",
                    file.display()
                )
            })
        };
        let count = cell(n).parse::<usize>().map_err(|_| {
            anyhow::anyhow!(
                "{}:{line}: column `n`: {:?} is not a count",
                file.display(),
                cell(n)
            )
        })?;
        let key = (
            cell(label).to_string(),
            cell(task).to_string(),
            cell(target).to_string(),
            cell(metric).to_string(),
        );
        let value = Value {
            mean: number(mean, "mean")?,
            std: number(std, "std")?,
            n: count,
            amplitude: amplitude.map_or(Ok(f64::NAN), |c| number(c, "amplitude"))?,
            tau: tau.map_or(Ok(f64::NAN), |c| number(c, "tau"))?,
        };
        if out.insert(key.clone(), value).is_some() {
            bail!(
                "{}:{line}: a second row for point {:?}, {} {} {}",
                file.display(),
                key.0,
                key.1,
                key.2,
                key.3
            );
        }
    }
    Ok(out)
}

/// Reads and parses a summary file.
pub fn read(path: &Path) -> anyhow::Result<Summary> {
    let file = summary_path(path);
    let text = std::fs::read_to_string(&file)
        .with_context(|| format!("cannot read {}", file.display()))?;
    parse(&file, &text)
}

/// How the trials of two runs were paired by `paired`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pairing {
    /// Trials ok in both runs with the same point, trial number and seed.
    pub common: usize,
    /// Ok trials of one run that the other lacks (not run yet, or failed).
    pub reference_only: usize,
    pub run_only: usize,
}

/// Both runs' summaries over only the trials both hold, matched by point
/// and trial number. The runs must have drawn the same seeds: then the
/// means compare the same input sequences and a run still in progress (a
/// converged reference takes many times a sweep's CPU time) can be
/// compared on what it has, without the seed-to-seed spread of comparing
/// 5 trials with 20. The reference's standard error stays that of all its
/// trials. The logs are only read, so a run may still be writing to one.
pub fn paired(reference: &Path, run: &Path) -> anyhow::Result<(Summary, Summary, Pairing)> {
    use crate::experiment::{TrialRecord, TrialStatus};
    let load = |dir: &Path| -> anyhow::Result<Vec<TrialRecord>> {
        let log = dir.join(crate::run::output::TRIALS);
        if !log.is_file() {
            bail!(
                "{}: no {} (--paired needs run folders, not summaries)",
                dir.display(),
                crate::run::output::TRIALS
            );
        }
        let records = crate::run::output::read_records(&log)?;
        Ok(crate::run::output::settle(records)
            .into_iter()
            .filter(|r| r.status == TrialStatus::Ok)
            .collect())
    };
    let (a, b) = (load(reference)?, load(run)?);
    let seeds = |records: &[TrialRecord]| -> BTreeMap<(String, u32), u64> {
        records
            .iter()
            .map(|r| ((r.point_label.clone(), r.trial), r.seed))
            .collect()
    };
    let (sa, sb) = (seeds(&a), seeds(&b));
    for (key, seed) in &sa {
        if let Some(other) = sb.get(key) {
            if other != seed {
                bail!(
                    "{} and {}: point {:?} trial {} has seed {seed} in the reference and {other} in \
                     the run: the runs did not draw the same seeds, so they cannot be paired",
                    reference.display(),
                    run.display(),
                    key.0,
                    key.1
                );
            }
        }
    }
    let common = |records: Vec<TrialRecord>, other: &BTreeMap<(String, u32), u64>| {
        records
            .into_iter()
            .filter(|r| other.contains_key(&(r.point_label.clone(), r.trial)))
            .collect::<Vec<_>>()
    };
    let summary_of = |dir: &Path, records: &[TrialRecord]| {
        let table = super::aggregate::Table::from_records(records);
        parse(&dir.join(crate::run::output::TRIALS), &summary::csv(&table))
    };
    let whole = summary_of(reference, &a)?;
    let (a, b) = (common(a, &sb), common(b, &sa));
    let pairing = Pairing {
        common: a.len(),
        reference_only: sa.len() - a.len(),
        run_only: sb.len() - b.len(),
    };
    // The means are over the common trials; the precision is that of the
    // reference as a reader has it, over all its trials, so a check run on
    // a few of a complete reference's trials is held to the full
    // reference's standard error, not to the looser one of its subset.
    let mut reference_common = summary_of(reference, &a)?;
    for (key, value) in reference_common.iter_mut() {
        if let Some(all) = whole.get(key) {
            value.std = all.std;
            value.n = all.n;
        }
    }
    Ok((reference_common, summary_of(run, &b)?, pairing))
}

/// Which metrics are compared: the named ones, or by default every metric
/// of the body's readout (the mean-only and input-only baselines do not
/// depend on the body, so they only repeat the comparison of the inputs).
pub fn selected(metric: &str, named: &[String]) -> bool {
    if named.is_empty() {
        !(metric.starts_with("mean_only_") || metric.starts_with("input_only_"))
    } else {
        named.iter().any(|m| m == metric)
    }
}

/// One compared value.
#[derive(Clone, Debug, PartialEq)]
pub struct Deviation {
    pub key: Key,
    pub reference: Value,
    pub run: Value,
    /// (run − reference) / (reference std / √n). Where the reference has
    /// trials but no spread (every trial gave the same value) and the run
    /// differs, the run's standard error stands in (`by_run`), and a
    /// difference with no spread on either side is infinite: a value that
    /// moved must not pass a bound for want of a spread. None for a value
    /// equal in both without a spread, a single-trial reference or a mean
    /// that is not finite.
    pub z: Option<f64>,
    pub by_run: bool,
}

/// The comparison of a run with a reference.
#[derive(Clone, Debug, Default)]
pub struct Comparison {
    /// Every key in both, selected, in key order.
    pub values: Vec<Deviation>,
    /// Selected keys in the reference only / in the run only.
    pub reference_only: usize,
    pub run_only: usize,
}

impl Comparison {
    pub fn new(reference: &Summary, run: &Summary, metrics: &[String]) -> Self {
        let mut out = Comparison::default();
        for (key, r) in reference {
            if !selected(&key.3, metrics) {
                continue;
            }
            let Some(x) = run.get(key) else {
                out.reference_only += 1;
                continue;
            };
            let se = r.std / (r.n as f64).sqrt();
            let finite = r.n >= 2 && r.mean.is_finite() && x.mean.is_finite();
            let differ = x.mean.to_bits() != r.mean.to_bits();
            let (z, by_run) = if finite && se > 0.0 {
                (Some((x.mean - r.mean) / se), false)
            } else if finite && differ {
                let se_run = x.std / (x.n as f64).sqrt();
                let z = if se_run > 0.0 {
                    (x.mean - r.mean) / se_run
                } else {
                    (x.mean - r.mean).signum() * f64::INFINITY
                };
                (Some(z), true)
            } else {
                (None, false)
            };
            out.values.push(Deviation {
                key: key.clone(),
                reference: *r,
                run: *x,
                z,
                by_run,
            });
        }
        out.run_only = run
            .keys()
            .filter(|k| selected(&k.3, metrics) && !reference.contains_key(*k))
            .count();
        out
    }

    /// Values whose means are equal to the last bit.
    pub fn identical(&self) -> usize {
        self.values
            .iter()
            .filter(|d| d.run.mean.to_bits() == d.reference.mean.to_bits())
            .count()
    }

    /// The deviations with a standard error.
    fn zs(&self) -> impl Iterator<Item = f64> + '_ {
        self.values.iter().filter_map(|d| d.z)
    }

    /// Root mean square of the deviations (in standard errors).
    pub fn rms(&self) -> Option<f64> {
        let (sum, n) = self
            .zs()
            .fold((0.0, 0usize), |(s, n), z| (s + z * z, n + 1));
        (n > 0).then(|| (sum / n as f64).sqrt())
    }

    /// The largest |deviation| (in standard errors).
    pub fn max_abs(&self) -> Option<f64> {
        self.zs().map(f64::abs).reduce(f64::max)
    }

    /// The `count` largest deviations, largest first (none of zero).
    pub fn worst(&self, count: usize) -> Vec<&Deviation> {
        let mut v: Vec<&Deviation> = self
            .values
            .iter()
            .filter(|d| d.z.is_some_and(|z| z != 0.0))
            .collect();
        v.sort_by(|a, b| b.z.unwrap().abs().total_cmp(&a.z.unwrap().abs()));
        v.truncate(count);
        v
    }

    /// Values that differ where the reference cannot judge them (a single
    /// trial, or a mean that is not finite).
    pub fn differ_without_spread(&self) -> usize {
        self.values
            .iter()
            .filter(|d| d.z.is_none() && d.run.mean.to_bits() != d.reference.mean.to_bits())
            .count()
    }

    /// Values whose deviation is in the run's standard error because the
    /// reference has no spread.
    pub fn by_run(&self) -> usize {
        self.values.iter().filter(|d| d.by_run).count()
    }

    /// Per (A, τ) cell, the largest |deviation| over the points there and
    /// the value it belongs to (cells without an (A, τ) are left out).
    pub fn worst_per_cell(&self) -> BTreeMap<(Cell, Cell), &Deviation> {
        let mut out: BTreeMap<(Cell, Cell), &Deviation> = BTreeMap::new();
        for d in &self.values {
            let (Some(z), Some(a), Some(t)) = (
                d.z,
                Cell::new(d.reference.amplitude),
                Cell::new(d.reference.tau),
            ) else {
                continue;
            };
            let slot = out.entry((a, t)).or_insert(d);
            if z.abs() > slot.z.map_or(-1.0, f64::abs) {
                *slot = d;
            }
        }
        out
    }
}

/// A finite grid coordinate, ordered (A or τ of a cell).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cell(pub f64);

impl Cell {
    fn new(v: f64) -> Option<Cell> {
        v.is_finite().then_some(Cell(v))
    }
}

impl Eq for Cell {}

impl PartialOrd for Cell {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Cell {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const HEADER: &str =
        "point_label,drive.amplitude,amplitude,tau,task,target,metric,mean,std,n,failed\n";

    fn summary(rows: &[(&str, &str, f64, f64, usize)]) -> String {
        let mut s = HEADER.to_string();
        for (target, metric, mean, std, n) in rows {
            s += &format!(
                "\"drive.amplitude=1.0\",1.0,1,1,legendre,{target},{metric},{mean},{std},{n},0\n"
            );
        }
        s
    }

    fn parsed(rows: &[(&str, &str, f64, f64, usize)]) -> Summary {
        parse(Path::new("s.csv"), &summary(rows)).unwrap()
    }

    #[test]
    fn a_run_against_itself_is_identical_with_no_deviation() {
        let a = parsed(&[("C_1", "C_n", 3.9, 0.1, 20), ("C_2", "C_n", 2.5, 0.2, 20)]);
        let c = Comparison::new(&a, &a, &[]);
        assert_eq!(c.values.len(), 2);
        assert_eq!(c.identical(), 2);
        assert!(c.worst(5).is_empty());
        assert_eq!(c.rms(), Some(0.0));
        assert_eq!(c.max_abs(), Some(0.0));
    }

    #[test]
    fn a_shift_is_counted_in_standard_errors_of_the_reference() {
        let r = parsed(&[("C_1", "C_n", 4.0, 0.2, 16), ("C_2", "C_n", 2.0, 0.4, 16)]);
        // SE 0.05 and 0.1: shifts of −3 SE and +1 SE.
        let x = parsed(&[("C_1", "C_n", 3.85, 1.0, 16), ("C_2", "C_n", 2.1, 0.0, 3)]);
        let c = Comparison::new(&r, &x, &[]);
        let worst = c.worst(5);
        assert_eq!(worst[0].key.2, "C_1");
        assert!((worst[0].z.unwrap() + 3.0).abs() < 1e-9);
        assert!((worst[1].z.unwrap() - 1.0).abs() < 1e-9);
        assert!((c.rms().unwrap() - 5f64.sqrt()).abs() < 1e-9);
        assert_eq!(c.identical(), 0);
    }

    #[test]
    fn baselines_are_left_out_unless_named_and_unmatched_keys_are_counted() {
        let r = parsed(&[
            ("C_1", "C_n", 4.0, 0.2, 16),
            ("C_1", "input_only_C_n", 1.0, 0.0, 16),
            ("C_9", "C_n", 0.0, 0.0, 16),
        ]);
        let x = parsed(&[
            ("C_1", "C_n", 4.0, 0.2, 16),
            ("C_1", "input_only_C_n", 1.0, 0.0, 16),
            ("C_3", "C_n", 1.0, 0.1, 16),
        ]);
        let c = Comparison::new(&r, &x, &[]);
        assert_eq!(c.values.len(), 1);
        assert_eq!((c.reference_only, c.run_only), (1, 1));
        let named = Comparison::new(&r, &x, &["input_only_C_n".to_string()]);
        assert_eq!(named.values.len(), 1);
        assert_eq!(named.values[0].key.3, "input_only_C_n");
        // No spread in the reference: no z, and an equal mean is not a difference.
        assert_eq!(named.values[0].z, None);
        assert_eq!(named.differ_without_spread(), 0);
    }

    #[test]
    fn a_value_without_spread_in_the_reference_is_judged_by_the_run() {
        // C_9 is 0 in every reference trial; the run moved it, with a spread
        // (z in the run's SE, 0.01 / (0.02 / 4) = 2) or without (infinite).
        // A single-trial reference cannot judge: no z, counted apart.
        let r = parsed(&[("C_9", "C_n", 0.0, 0.0, 16), ("C_8", "C_n", 0.0, 0.0, 16)]);
        let x = parsed(&[("C_9", "C_n", 0.01, 0.02, 16), ("C_8", "C_n", 0.5, 0.0, 16)]);
        let c = Comparison::new(&r, &x, &[]);
        let by_target = |t: &str| c.values.iter().find(|d| d.key.2 == t).unwrap();
        assert!((by_target("C_9").z.unwrap() - 2.0).abs() < 1e-12);
        assert!(by_target("C_9").by_run);
        assert_eq!(by_target("C_8").z, Some(f64::INFINITY));
        assert_eq!(c.by_run(), 2);
        assert_eq!(c.max_abs(), Some(f64::INFINITY));
        let one = parsed(&[("C_9", "C_n", 0.0, 0.0, 1)]);
        let c = Comparison::new(&one, &x, &[]);
        assert_eq!((c.values[0].z, c.differ_without_spread()), (None, 1));
    }

    #[test]
    fn the_worst_value_of_each_cell_is_found_over_its_points() {
        // Two points at the same (A, τ) (another axis apart) and one elsewhere.
        let text = format!(
            "{HEADER}\"a=1,l=1\",1.0,1,0.5,legendre,C_1,C_n,1.0,0.4,16,0\n\
             \"a=1,l=2\",1.0,1,0.5,legendre,C_1,C_n,1.0,0.4,16,0\n\
             \"a=2,l=1\",2.0,2,0.5,legendre,C_1,C_n,1.0,0.4,16,0\n"
        );
        let r = parse(Path::new("r.csv"), &text).unwrap();
        let x = parse(
            Path::new("x.csv"),
            &text.replacen("C_n,1.0,", "C_n,1.1,", 1).replacen(
                ",2,0.5,legendre,C_1,C_n,1.0",
                ",2,0.5,legendre,C_1,C_n,0.7",
                1,
            ),
        )
        .unwrap();
        let c = Comparison::new(&r, &x, &[]);
        let cells = c.worst_per_cell();
        assert_eq!(cells.len(), 2);
        let z = |a: f64| cells[&(Cell(a), Cell(0.5))].z.unwrap();
        assert!((z(1.0) - 1.0).abs() < 1e-9, "{}", z(1.0));
        assert!((z(2.0) + 3.0).abs() < 1e-9, "{}", z(2.0));
        assert_eq!(cells[&(Cell(1.0), Cell(0.5))].key.0, "a=1,l=1");
    }

    #[test]
    fn bad_files_name_the_file_the_line_and_the_column() {
        let e = parse(Path::new("x/summary.csv"), "point_label,task,target\n").unwrap_err();
        assert!(
            format!("{e:#}").contains("x/summary.csv: no column `metric`"),
            "{e:#}"
        );
        let text = summary(&[("C_1", "C_n", 1.0, 0.1, 20)]).replace(",1,0.1,", ",one,0.1,");
        let e = parse(Path::new("s.csv"), &text).unwrap_err();
        assert!(
            format!("{e:#}").contains("s.csv:2: column `mean`: \"one\" is not a number"),
            "{e:#}"
        );
        let twice = summary(&[("C_1", "C_n", 1.0, 0.1, 20), ("C_1", "C_n", 1.0, 0.1, 20)]);
        let e = parse(Path::new("s.csv"), &twice).unwrap_err();
        assert!(format!("{e:#}").contains("s.csv:3: a second row"), "{e:#}");
    }
}
