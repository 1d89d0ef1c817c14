//! Merging shards: the union, duplicates, conflicts, a missing trial and a
//! hash mismatch; and a round trip through real folders.

use super::*;
use crate::experiment::TrialStatus;

const SCENARIO_TEXT: &str = r#"
name = "merge-test"
seed = 3
[model]
plugin = "esn"
[input]
plugin = "random-input"
[drive]
inputs = ["u"]
amplitude = 1.0
[timing]
tau = 1.0
[readout]
nodes = ["x[0..4]"]
[phases]
washout = 10
train = 50
eval = 50
[[task]]
plugin = "narma"
[sweep]
trials = 2
grid = { "drive.amplitude" = [1.0, 2.0] }
"#;

fn scenario() -> Scenario {
    Scenario::parse(Path::new("merge-test.toml"), SCENARIO_TEXT).unwrap()
}

/// An ok record of (point, trial), as a run would write it.
fn record(s: &Scenario, point: usize, trial: u32) -> TrialRecord {
    let points = s.points().unwrap();
    let mut r = crate::run::failed_record(s, &points[point], trial, String::new());
    r.status = TrialStatus::Ok;
    r.error = None;
    r.timings.simulate_s = 0.1 * trial as f64 + point as f64;
    r
}

fn shard(dir: &str, s: &Scenario, keys: &[(usize, u32)]) -> Shard {
    Shard {
        dir: PathBuf::from(dir),
        meta: Meta {
            scenario: s.name(),
            scenario_hash: s.hash.clone(),
            physrc_version: "test".into(),
        },
        scenario_text: Some(s.text.clone()),
        records: keys
            .iter()
            .map(|&(p, t)| Entry::new(record(s, p, t)))
            .collect(),
        series: keys
            .iter()
            .filter(|(_, t)| *t == 0)
            .map(|&(p, t)| Series {
                amplitude: 1.0,
                first_step: 0,
                node_names: Vec::new(),
                nodes: Vec::new(),
                point_index: p,
                point_label: record(s, p, t).point_label,
                samples_per_step: 1,
                targets: Default::default(),
                tau: 1.0,
                trial: t,
                u: Vec::new(),
            })
            .collect(),
    }
}

fn error(r: anyhow::Result<Merged>) -> String {
    match r {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

fn keys(m: &Merged) -> Vec<(usize, u32)> {
    m.records
        .iter()
        .map(|e| (e.record.point_index, e.record.trial))
        .collect()
}

#[test]
fn two_shards_merge_to_the_union_in_order() {
    let s = scenario();
    let a = shard("a", &s, &[(1, 1), (0, 0)]);
    let b = shard("b", &s, &[(0, 1), (1, 0)]);
    let m = merge(&[a, b]).unwrap();
    assert_eq!(keys(&m), vec![(0, 0), (0, 1), (1, 0), (1, 1)]);
    assert!(m.missing.is_empty() && m.extra.is_empty());
    assert_eq!(m.duplicates, 0);
    assert_eq!(m.series.len(), 2);
    assert_eq!(m.meta.scenario_hash, s.hash);
}

#[test]
fn a_missing_trial_is_reported() {
    let s = scenario();
    let a = shard("a", &s, &[(0, 0), (0, 1)]);
    let b = shard("b", &s, &[(1, 0)]);
    let m = merge(&[a, b]).unwrap();
    assert_eq!(m.missing, vec![(s.points().unwrap()[1].label(), 1)]);
    assert_eq!(m.records.len(), 3);
}

#[test]
fn different_scenario_hashes_are_refused_naming_both() {
    let s = scenario();
    let other = Scenario::parse(
        Path::new("other.toml"),
        &SCENARIO_TEXT.replace("seed = 3", "seed = 4"),
    )
    .unwrap();
    assert_ne!(s.hash, other.hash);
    let err = error(merge(&[
        shard("shard-one", &s, &[(0, 0)]),
        shard("shard-two", &other, &[(0, 1)]),
    ]));
    assert!(
        err.contains("shard-one") && err.contains("shard-two"),
        "{err}"
    );
    assert!(err.contains(&s.hash) && err.contains(&other.hash), "{err}");
}

#[test]
fn identical_duplicates_are_dropped_but_conflicts_are_errors() {
    let s = scenario();
    let make = |conflict: bool| {
        let a = shard("a", &s, &[(0, 0), (0, 1)]);
        let mut b = shard("b", &s, &[(0, 1), (1, 0), (1, 1)]);
        // Timings differ between runs of the same trial: still identical.
        let mut r = b.records[0].record.clone();
        r.timings.simulate_s = 99.0;
        if conflict {
            r.seed ^= 1;
        }
        b.records[0] = Entry::new(r);
        [a, b]
    };
    let m = merge(&make(false)).unwrap();
    assert_eq!(m.duplicates, 1);
    assert_eq!(m.records.len(), 4);
    let err = error(merge(&make(true)));
    assert!(
        err.contains("conflicting") && err.contains("trial 1"),
        "{err}"
    );
}

#[test]
fn a_record_of_another_hash_inside_a_folder_is_refused() {
    let s = scenario();
    let mut a = shard("a", &s, &[(0, 0)]);
    a.records[0].record.scenario_hash = "ffff".into();
    assert!(error(merge(&[a])).contains("ffff"));
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("physrc-merge-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn write_shard(dir: &Path, s: &Shard) {
    let m = Merged {
        meta: s.meta.clone_meta(),
        scenario_text: s.scenario_text.clone().unwrap(),
        records: s.records.clone(),
        series: s.series.clone(),
        duplicates: 0,
        missing: vec![],
        extra: vec![],
        warnings: vec![],
    };
    write(dir, &m).unwrap();
}

trait CloneMeta {
    fn clone_meta(&self) -> Meta;
}
impl CloneMeta for Meta {
    fn clone_meta(&self) -> Meta {
        Meta {
            scenario: self.scenario.clone(),
            scenario_hash: self.scenario_hash.clone(),
            physrc_version: self.physrc_version.clone(),
        }
    }
}

#[test]
fn folders_round_trip_and_the_merged_folder_gets_a_report() {
    let s = scenario();
    let (da, db, out) = (temp_dir("a"), temp_dir("b"), temp_dir("out"));
    write_shard(&da, &shard("a", &s, &[(0, 0), (1, 1)]));
    write_shard(&db, &shard("b", &s, &[(0, 1), (1, 0)]));
    // Text that a re-print would normalize: the merge must copy it as is.
    let spaced = std::fs::read_to_string(da.join(TRIALS))
        .unwrap()
        .replace("{\"scenario\"", "{ \"scenario\"");
    std::fs::write(da.join(TRIALS), &spaced).unwrap();
    let shards = vec![load(&da).unwrap(), load(&db).unwrap()];
    let m = merge(&shards).unwrap();
    write(&out, &m).unwrap();
    let back = load(&out).unwrap();
    assert_eq!(back.records.len(), 4);
    // Lines are copied, not re-printed.
    assert_eq!(spaced.lines().count(), 2);
    assert!(spaced
        .lines()
        .all(|l| l.starts_with("{ ") && back.records.iter().any(|e| e.line == l)));
    assert_eq!(back.meta.scenario_hash, s.hash);
    let written = crate::report::write_all(&out, false).unwrap();
    assert_eq!((written.ok, written.failed), (4, 0));
    let report = std::fs::read_to_string(&written.report).unwrap();
    assert!(
        report.contains("expects 4 trial(s) over 2 point(s): complete"),
        "{report}"
    );
    for d in [da, db, out] {
        let _ = std::fs::remove_dir_all(d);
    }
}
