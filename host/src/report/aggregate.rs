//! Aggregation of the trial log: per grid point, the mean, sample std and
//! count of every score over its successful trials, and the count of its
//! failed trials. Everything the summary, figures, report and findings
//! show comes from this table.

use super::stats::Stat;
use crate::experiment::{TrialRecord, TrialStatus};
use std::collections::{BTreeMap, BTreeSet};

/// Grid keys of the paper's two axes.
pub const AMPLITUDE_KEY: &str = "drive.amplitude";
pub const TAU_KEY: &str = "timing.tau";

/// One score triple of one target, aggregated.
#[derive(Debug, Clone, PartialEq)]
pub struct ScoreAgg {
    pub nmse_paper: Stat,
    pub nmse_var: Stat,
    pub mf: Stat,
}

impl ScoreAgg {
    pub const EMPTY: ScoreAgg = ScoreAgg {
        nmse_paper: Stat::EMPTY,
        nmse_var: Stat::EMPTY,
        mf: Stat::EMPTY,
    };
}

/// A named target (e.g. NARMA2) at one point: readout and both baselines.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetAgg {
    pub name: String,
    pub task: String,
    pub readout: ScoreAgg,
    pub mean_only: ScoreAgg,
    pub input_only: ScoreAgg,
    /// The ridge λ the readout used.
    pub lambda: Stat,
}

/// A capacity task at one point: C_n per degree and MF per degree and delay.
#[derive(Debug, Clone, PartialEq)]
pub struct CapacityAgg {
    pub task: String,
    pub degrees: usize,
    pub delays: usize,
    /// C_n, n = 1..degrees (index n − 1), over the significant MF terms.
    pub capacity: Vec<Stat>,
    /// C_n summed over every delay, significant or not.
    pub raw: Vec<Stat>,
    /// The significance threshold on MF (of the first successful trial).
    pub mf_threshold: f64,
    pub input_only: Vec<Stat>,
    pub mean_only: Vec<Stat>,
    /// MF of the readout, `[degree − 1][delay]`.
    pub mf: Vec<Vec<Stat>>,
}

/// One grid point.
#[derive(Debug, Clone, PartialEq)]
pub struct PointAgg {
    pub index: usize,
    pub label: String,
    /// Grid values by dotted key.
    pub point: BTreeMap<String, toml::Value>,
    pub amplitude: f64,
    pub tau: f64,
    /// Successful trials.
    pub ok: usize,
    /// Failed trials.
    pub failed: usize,
    /// Distinct error messages of the failed trials (at most a few).
    pub errors: Vec<String>,
    /// Aligned with [`Table::targets`].
    pub targets: Vec<TargetAgg>,
    /// Aligned with [`Table::capacities`].
    pub capacities: Vec<CapacityAgg>,
    /// The information processing capacity, when the trials have one.
    pub ipc: Option<super::ipc::IpcAgg>,
}

impl PointAgg {
    pub fn target(&self, name: &str) -> Option<&TargetAgg> {
        self.targets.iter().find(|t| t.name == name)
    }

    /// The first capacity task, if any.
    pub fn capacity(&self) -> Option<&CapacityAgg> {
        self.capacities.first()
    }

    /// The grid values other than A and τ, e.g. `model.parameters.damping=2`;
    /// empty when the grid has no other axis.
    pub fn slice_label(&self) -> String {
        self.point
            .iter()
            .filter(|(k, _)| k.as_str() != AMPLITUDE_KEY && k.as_str() != TAU_KEY)
            .map(|(k, v)| format!("{k}={}", value_text(v)))
            .collect::<Vec<_>>()
            .join(",")
    }
}

/// A grid value as plain text (strings without quotes).
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Capacity task shape: (task, degrees, delays).
pub type CapacityShape = (String, usize, usize);

/// The aggregated run.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub scenario: String,
    pub scenario_hash: String,
    /// Grid keys (sorted), the union over all records.
    pub keys: Vec<String>,
    /// Named targets (name, task) in order of first appearance.
    pub targets: Vec<(String, String)>,
    pub capacities: Vec<CapacityShape>,
    /// Points in grid order.
    pub points: Vec<PointAgg>,
    /// Records that repeated an earlier record's (point, trial) and were ignored.
    pub duplicates: usize,
}

/// The points of one value of the grid axes other than A and τ.
pub struct Slice<'a> {
    /// Empty when there is no other axis.
    pub label: String,
    pub points: Vec<&'a PointAgg>,
}

impl Table {
    /// Aggregate `records`. A record whose (point, trial) repeats an earlier
    /// one is counted in `duplicates` and otherwise ignored. The result does
    /// not depend on the order of the records (bit for bit).
    pub fn from_records(records: &[TrialRecord]) -> Table {
        let mut seen = BTreeSet::new();
        let mut duplicates = 0;
        // The first record of each (point, trial) in log order, then in
        // trial order, so the means do not depend on finishing order.
        let mut unique: Vec<&TrialRecord> = Vec::with_capacity(records.len());
        for r in records {
            if seen.insert(r.key()) {
                unique.push(r);
            } else {
                duplicates += 1;
            }
        }
        let mut t = Table::from_unique(unique, true);
        t.duplicates = duplicates;
        t
    }

    /// Aggregate records already free of repeated (point, trial) keys (a
    /// bootstrap resample repeats trials on purpose). Without `with_ipc`
    /// the information processing capacity is not aggregated (it is the
    /// costliest part and no finding reads it).
    pub fn from_unique(mut unique: Vec<&TrialRecord>, with_ipc: bool) -> Table {
        let mut by_point: BTreeMap<(usize, String), Vec<&TrialRecord>> = BTreeMap::new();
        let mut keys = BTreeSet::new();
        let mut targets: Vec<(String, String)> = Vec::new();
        let mut capacities: Vec<CapacityShape> = Vec::new();
        let first = unique.first().copied();
        unique.sort_by_key(|r| (r.point_index, r.trial));
        for r in unique {
            keys.extend(r.point.keys().cloned());
            for t in &r.targets {
                if !targets.iter().any(|(n, _)| n == &t.name) {
                    targets.push((t.name.clone(), t.task.clone()));
                }
            }
            for c in &r.capacities {
                if !capacities.iter().any(|(task, _, _)| task == &c.task) {
                    capacities.push((c.task.clone(), c.degrees, c.delays));
                }
            }
            by_point
                .entry((r.point_index, r.point_label.clone()))
                .or_default()
                .push(r);
        }
        let points = by_point
            .into_iter()
            .map(|((index, label), rs)| {
                aggregate_point(index, label, &rs, &targets, &capacities, with_ipc)
            })
            .collect();
        Table {
            scenario: first.map(|r| r.scenario.clone()).unwrap_or_default(),
            scenario_hash: first.map(|r| r.scenario_hash.clone()).unwrap_or_default(),
            keys: keys.into_iter().collect(),
            targets,
            capacities,
            points,
            duplicates: 0,
        }
    }

    pub fn ok(&self) -> usize {
        self.points.iter().map(|p| p.ok).sum()
    }

    pub fn failed(&self) -> usize {
        self.points.iter().map(|p| p.failed).sum()
    }

    /// Points grouped by their values of the axes other than A and τ, in
    /// order of first appearance.
    pub fn slices(&self) -> Vec<Slice<'_>> {
        let mut slices: Vec<Slice> = Vec::new();
        for p in &self.points {
            let label = p.slice_label();
            match slices.iter_mut().find(|s| s.label == label) {
                Some(s) => s.points.push(p),
                None => slices.push(Slice {
                    label,
                    points: vec![p],
                }),
            }
        }
        slices
    }
}

fn aggregate_point(
    index: usize,
    label: String,
    records: &[&TrialRecord],
    targets: &[(String, String)],
    capacities: &[CapacityShape],
    with_ipc: bool,
) -> PointAgg {
    let first = records[0];
    let ok: Vec<&TrialRecord> = records
        .iter()
        .copied()
        .filter(|r| r.status == TrialStatus::Ok)
        .collect();
    let mut errors: Vec<String> = Vec::new();
    for r in records.iter().filter(|r| r.status == TrialStatus::Failed) {
        let e = r.error.clone().unwrap_or_else(|| "(no message)".into());
        if errors.len() < 3 && !errors.contains(&e) {
            errors.push(e);
        }
    }
    let targets = targets
        .iter()
        .map(|(name, task)| aggregate_target(name, task, &ok))
        .collect();
    let capacities = capacities
        .iter()
        .map(|shape| aggregate_capacity(shape, &ok))
        .collect();
    PointAgg {
        index,
        label,
        point: first.point.clone(),
        amplitude: first.amplitude,
        tau: first.tau,
        ok: ok.len(),
        failed: records.len() - ok.len(),
        errors,
        targets,
        capacities,
        ipc: if with_ipc {
            super::ipc::aggregate(&ok)
        } else {
            None
        },
    }
}

fn aggregate_target(name: &str, task: &str, ok: &[&TrialRecord]) -> TargetAgg {
    let found: Vec<_> = ok
        .iter()
        .filter_map(|r| r.targets.iter().find(|t| t.name == name))
        .collect();
    let score = |pick: &dyn Fn(&crate::experiment::TargetResult) -> crate::metrics::TargetScore| {
        let scores: Vec<_> = found.iter().map(|t| pick(t)).collect();
        let stat = |f: &dyn Fn(&crate::metrics::TargetScore) -> f64| {
            Stat::of(&scores.iter().map(f).collect::<Vec<_>>())
        };
        ScoreAgg {
            nmse_paper: stat(&|s| s.nmse_paper),
            nmse_var: stat(&|s| s.nmse_var),
            mf: stat(&|s| s.mf),
        }
    };
    TargetAgg {
        name: name.to_string(),
        task: task.to_string(),
        readout: score(&|t| t.readout),
        mean_only: score(&|t| t.mean_only),
        input_only: score(&|t| t.input_only),
        lambda: Stat::of(&found.iter().map(|t| t.lambda).collect::<Vec<_>>()),
    }
}

fn aggregate_capacity(shape: &CapacityShape, ok: &[&TrialRecord]) -> CapacityAgg {
    let (task, degrees, delays) = shape;
    let found: Vec<_> = ok
        .iter()
        .filter_map(|r| r.capacities.iter().find(|c| &c.task == task))
        .collect();
    let per_degree = |pick: &dyn Fn(&crate::experiment::CapacityResult) -> &Vec<f64>| {
        (0..*degrees)
            .map(|n| {
                let v: Vec<f64> = found
                    .iter()
                    .filter_map(|c| pick(c).get(n).copied())
                    .collect();
                Stat::of(&v)
            })
            .collect::<Vec<_>>()
    };
    let mf = (0..*degrees)
        .map(|n| {
            (0..*delays)
                .map(|d| {
                    let v: Vec<f64> = found
                        .iter()
                        .filter_map(|c| c.mf.get(n).and_then(|row| row.get(d)).copied())
                        .collect();
                    Stat::of(&v)
                })
                .collect()
        })
        .collect();
    CapacityAgg {
        task: task.clone(),
        degrees: *degrees,
        delays: *delays,
        capacity: per_degree(&|c| &c.capacity),
        raw: per_degree(&|c| &c.capacity_raw),
        mf_threshold: found.first().map_or(f64::NAN, |c| c.mf_threshold),
        input_only: per_degree(&|c| &c.input_only_capacity),
        mean_only: per_degree(&|c| &c.mean_only_capacity),
        mf,
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::experiment::{CapacityResult, TargetResult, Timings};
    use crate::metrics::TargetScore;

    fn score(x: f64) -> TargetScore {
        TargetScore {
            nmse_paper: x,
            nmse_var: 10.0 * x,
            mf: 1.0 - x,
        }
    }

    /// A record at (A, τ) with NARMA2 readout NMSE_paper `nmse` and a
    /// two-degree, two-delay capacity whose MF is `mf`.
    pub fn record(
        a: f64,
        tau: f64,
        trial: u32,
        nmse: Option<f64>,
        mf: [[f64; 2]; 2],
    ) -> TrialRecord {
        let mut point = BTreeMap::new();
        point.insert(AMPLITUDE_KEY.to_string(), toml::Value::Float(a));
        point.insert(TAU_KEY.to_string(), toml::Value::Float(tau));
        let label = format!("{AMPLITUDE_KEY}={a:?},{TAU_KEY}={tau:?}");
        let ok = nmse.is_some();
        TrialRecord {
            scenario: "synthetic".into(),
            scenario_hash: "0123".into(),
            point_index: 0,
            point,
            point_label: label,
            trial,
            seed: trial as u64,
            status: if ok {
                TrialStatus::Ok
            } else {
                TrialStatus::Failed
            },
            error: (!ok).then(|| "plugin crashed".to_string()),
            transient: false,
            attempts: 1,
            amplitude: a,
            tau,
            input_seed: None,
            weights: vec![],
            targets: nmse
                .map(|x| {
                    vec![TargetResult {
                        name: "NARMA2".into(),
                        task: "narma".into(),
                        lambda: 1e-6,
                        readout: score(x),
                        mean_only: score(0.5),
                        input_only: score(0.25),
                    }]
                })
                .unwrap_or_default(),
            capacities: if ok {
                vec![CapacityResult {
                    task: "legendre".into(),
                    degrees: 2,
                    delays: 2,
                    capacity: mf.iter().map(|r| r.iter().sum()).collect(),
                    capacity_raw: mf.iter().map(|r| r.iter().sum::<f64>() + 0.01).collect(),
                    mf_threshold: 0.006,
                    input_only_capacity: vec![0.5, 0.0],
                    mean_only_capacity: vec![0.0, 0.0],
                    mf: mf.iter().map(|r| r.to_vec()).collect(),
                    lambda_min: 1e-6,
                    lambda_max: 1e-6,
                }]
            } else {
                vec![]
            },
            ipc: None,
            timings: Timings::default(),
            simulated_at: None,
            physrc_version: "test".into(),
        }
    }

    #[test]
    fn mean_std_n_and_failed_per_point() {
        let mf = [[1.0, 0.5], [0.25, 0.0]];
        let mut records = vec![
            record(1.0, 1.0, 0, Some(1.0), mf),
            record(1.0, 1.0, 1, Some(2.0), mf),
            record(1.0, 1.0, 2, Some(3.0), [[0.0, 0.5], [0.25, 1.0]]),
            record(1.0, 1.0, 3, None, mf),
        ];
        let mut other = record(2.0, 1.0, 0, None, mf);
        other.point_index = 1;
        records.push(other);
        let t = Table::from_records(&records);
        assert_eq!(t.points.len(), 2);
        let p = &t.points[0];
        assert_eq!((p.ok, p.failed), (3, 1));
        assert_eq!(p.errors, vec!["plugin crashed".to_string()]);
        let n2 = p.target("NARMA2").unwrap();
        assert_eq!(n2.readout.nmse_paper.n, 3);
        assert!((n2.readout.nmse_paper.mean - 2.0).abs() < 1e-12);
        assert!((n2.readout.nmse_paper.std - 1.0).abs() < 1e-12);
        assert!((n2.readout.nmse_var.mean - 20.0).abs() < 1e-12);
        assert!((n2.mean_only.nmse_paper.mean - 0.5).abs() < 1e-12);
        assert!(n2.mean_only.nmse_paper.std.abs() < 1e-12);
        let c = p.capacity().unwrap();
        // C_1 per trial: 1.5, 1.5, 0.5 → mean 7/6.
        assert!((c.capacity[0].mean - 7.0 / 6.0).abs() < 1e-12);
        assert!((c.mf[1][1].mean - 1.0 / 3.0).abs() < 1e-12);
        assert_eq!(c.input_only[0].n, 3);
        // A point with only failed trials is kept, with empty stats.
        let q = &t.points[1];
        assert_eq!((q.ok, q.failed), (0, 1));
        assert_eq!(q.target("NARMA2").unwrap().readout.nmse_paper.n, 0);
        assert!(q.target("NARMA2").unwrap().readout.nmse_paper.mean.is_nan());
        assert_eq!((t.ok(), t.failed()), (3, 2));
    }

    #[test]
    fn the_order_of_the_log_does_not_change_a_bit() {
        let mf = [[0.1, 0.2], [0.3, 0.0]];
        // Summed forwards and backwards these differ in the last bit.
        let values = [0.2, 0.7, 3.3, 0.7, 1.0 / 3.0];
        let records: Vec<TrialRecord> = values
            .iter()
            .enumerate()
            .map(|(t, &x)| record(1.0, 1.0, t as u32, Some(x), mf))
            .collect();
        let mut reversed = records.clone();
        reversed.reverse();
        let (a, b) = (
            Table::from_records(&records),
            Table::from_records(&reversed),
        );
        let bits = |t: &Table| {
            let s = t.points[0].targets[0].readout.nmse_paper;
            (s.mean.to_bits(), s.std.to_bits())
        };
        assert_eq!(bits(&a), bits(&b));
        assert_eq!(a, b);
    }

    #[test]
    fn duplicates_are_counted_once() {
        let mf = [[1.0, 0.0], [0.0, 0.0]];
        let r = record(1.0, 1.0, 0, Some(1.0), mf);
        let t = Table::from_records(&[r.clone(), r]);
        assert_eq!(t.duplicates, 1);
        assert_eq!(t.points[0].ok, 1);
    }

    #[test]
    fn slices_split_on_other_axes() {
        let mf = [[1.0, 0.0], [0.0, 0.0]];
        let mut a = record(1.0, 1.0, 0, Some(1.0), mf);
        let mut b = a.clone();
        a.point
            .insert("model.parameters.rho".into(), toml::Value::Float(0.5));
        a.point_label.push_str(",rho=0.5");
        b.point
            .insert("model.parameters.rho".into(), toml::Value::Float(0.9));
        b.point_label.push_str(",rho=0.9");
        b.point_index = 1;
        let t = Table::from_records(&[a, b]);
        let s = t.slices();
        assert_eq!(s.len(), 2);
        assert_eq!(s[0].label, "model.parameters.rho=0.5");
        assert_eq!(t.keys.len(), 3);
    }
}
