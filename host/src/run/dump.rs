//! Raw data of a trial (`[dump] csv = true` or `[dump] format = "csv"` /
//! `"npz"`), for re-fitting the readout elsewhere: per timestep its phase,
//! the input, every node sample and every target. Column names are plain
//! identifiers so `numpy.genfromtxt(names=True)` and pandas keep them as
//! written (see [`feature_names`]).

use crate::experiment::{Layout, Plan, TrialData};
use crate::recorded::npy::{self, Array};
use std::io::Write;
use std::path::{Path, PathBuf};

/// File name of a trial's dump inside `<out>/dumps/`, with extension `ext`.
pub fn file_stem(point_label: &str, trial: u32) -> String {
    let safe: String = point_label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '.' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!("{safe}_trial{trial}")
}

/// File name of a trial's CSV dump inside `<out>/dumps/`.
pub fn file_name(point_label: &str, trial: u32) -> String {
    format!("{}.csv", file_stem(point_label, trial))
}

/// `name` as an identifier numpy keeps: `x[3]` → `x_3`, every character
/// other than a letter, digit or `_` becomes `_` (genfromtxt deletes them,
/// which made `x[1]@11` and `x[11]@1` the same name).
pub fn identifier(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    while s.ends_with('_') && s.len() > 1 {
        s.pop();
    }
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, 'c');
    }
    s
}

/// One name per feature column of the readout (node sample): the node's
/// [`identifier`], with `_s{j}` for sample j = 1..S when S > 1. Names that
/// still coincide get `_2`, `_3`, … so every column stays distinct.
pub fn feature_names(node_names: &[String], samples: usize) -> Vec<String> {
    let mut names = Vec::with_capacity(node_names.len() * samples);
    for j in 1..=samples {
        for n in node_names {
            let base = identifier(n);
            names.push(if samples > 1 {
                format!("{base}_s{j}")
            } else {
                base
            });
        }
    }
    distinct(names, &["k", "phase", "u"])
}

/// Target names as identifiers, distinct from each other and from `taken`.
pub fn target_columns(names: &[String], taken: &[String]) -> Vec<String> {
    let reserved: Vec<&str> = ["k", "phase", "u"]
        .into_iter()
        .chain(taken.iter().map(String::as_str))
        .collect();
    distinct(names.iter().map(|n| identifier(n)).collect(), &reserved)
}

fn distinct(names: Vec<String>, reserved: &[&str]) -> Vec<String> {
    let mut seen: std::collections::BTreeSet<String> =
        reserved.iter().map(|s| s.to_string()).collect();
    names
        .into_iter()
        .map(|name| {
            let mut candidate = name.clone();
            let mut n = 2;
            while seen.contains(&candidate) {
                candidate = format!("{name}_{n}");
                n += 1;
            }
            seen.insert(candidate.clone());
            candidate
        })
        .collect()
}

fn phase_of(layout: &Layout, k: usize) -> &'static str {
    let p = &layout.spec.phases;
    if k < p.washout {
        "washout"
    } else if k < p.washout + p.train {
        "train"
    } else {
        "eval"
    }
}

pub fn write(
    dir: &Path,
    point_label: &str,
    trial: u32,
    plan: &Plan,
    data: &TrialData,
) -> std::io::Result<PathBuf> {
    write_layout(dir, point_label, trial, plan.layout(), data)
}

/// [`write`] for a trial known by its layout, in the `[dump]` format.
pub fn write_layout(
    dir: &Path,
    point_label: &str,
    trial: u32,
    layout: Layout,
    data: &TrialData,
) -> std::io::Result<PathBuf> {
    let dumps = dir.join("dumps");
    // The output folder is not trusted: no link followed, each file whole or
    // not at all.
    crate::files::ensure_dir(&dumps)?;
    let samples = layout.spec.timing.samples_per_step as usize;
    let features = feature_names(layout.node_names, samples);
    let targets = target_columns(&layout.target_names(), &features);
    let stem = file_stem(point_label, trial);
    if layout.spec.dump.format.as_deref() == Some("npz") {
        let path = dumps.join(format!("{stem}.npz"));
        let matrix = |m: &nalgebra::DMatrix<f64>| Array::Numbers {
            shape: vec![m.nrows(), m.ncols()],
            values: (0..m.nrows())
                .flat_map(|r| m.row(r).iter().copied().collect::<Vec<_>>())
                .collect(),
        };
        let strings = |v: Vec<String>| Array::Strings {
            shape: vec![v.len()],
            values: v,
        };
        let phase = (0..data.u.len())
            .map(|k| phase_of(&layout, k).to_string())
            .collect();
        npy::write_npz(
            &path,
            &[
                (
                    "u",
                    Array::Numbers {
                        shape: vec![data.u.len()],
                        values: data.u.clone(),
                    },
                ),
                ("nodes", matrix(&data.nodes)),
                ("targets", matrix(&data.targets)),
                ("phase", strings(phase)),
                ("node_names", strings(features)),
                ("target_names", strings(targets)),
            ],
        )?;
        return Ok(path);
    }
    let path = dumps.join(format!("{stem}.csv"));
    crate::files::write_atomic_with(&path, |file| {
        let mut out = std::io::BufWriter::new(file);
        let mut header = vec!["k".to_string(), "phase".into(), "u".into()];
        header.extend(features);
        header.extend(targets);
        writeln!(out, "{}", header.join(","))?;
        for k in 0..data.u.len() {
            write!(out, "{k},{},{:?}", phase_of(&layout, k), data.u[k])?;
            for v in data.nodes.row(k).iter().chain(data.targets.row(k).iter()) {
                write!(out, ",{v:?}")?;
            }
            writeln!(out)?;
        }
        out.flush()
    })?;
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_names_are_identifiers_and_stay_distinct() {
        let nodes: Vec<String> = ["x[1]", "x[11]", "tip z", "u"].map(String::from).to_vec();
        let names = feature_names(&nodes, 2);
        assert_eq!(
            names,
            ["x_1_s1", "x_11_s1", "tip_z_s1", "u_s1", "x_1_s2", "x_11_s2", "tip_z_s2", "u_s2"]
        );
        let single = feature_names(&nodes, 1);
        assert_eq!(single, ["x_1", "x_11", "tip_z", "u_2"]);
        let targets = target_columns(&["P1[0]".into(), "x_1".into()], &single);
        assert_eq!(targets, ["P1_0", "x_1_2"]);
        assert!(names
            .iter()
            .all(|n| n.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')));
    }
}
