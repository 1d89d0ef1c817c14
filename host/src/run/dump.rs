//! Raw data of a trial as CSV (`[dump] csv = true`), for re-fitting the
//! readout elsewhere: one row per timestep with its phase, the input, every
//! node sample and every target.

use crate::experiment::{Plan, TrialData};
use std::io::Write;
use std::path::{Path, PathBuf};

/// File name of a trial's dump inside `<out>/dumps/`.
pub fn file_name(point_label: &str, trial: u32) -> String {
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
    format!("{safe}_trial{trial}.csv")
}

pub fn write(
    dir: &Path,
    point_label: &str,
    trial: u32,
    plan: &Plan,
    data: &TrialData,
) -> std::io::Result<PathBuf> {
    let dumps = dir.join("dumps");
    // The output folder is not trusted: no link followed, the file whole or not at all.
    crate::files::ensure_dir(&dumps)?;
    let path = dumps.join(file_name(point_label, trial));
    crate::files::write_atomic_with(&path, |file| {
        let mut out = std::io::BufWriter::new(file);
        rows(&mut out, plan, data)?;
        out.flush()
    })?;
    Ok(path)
}

fn rows(out: &mut impl Write, plan: &Plan, data: &TrialData) -> std::io::Result<()> {
    let samples = plan.spec.timing.samples_per_step as usize;
    let mut header = vec!["k".to_string(), "phase".into(), "u".into()];
    for j in 1..=samples {
        header.extend(plan.node_names.iter().map(|n| format!("{n}@{j}")));
    }
    header.extend(plan.tasks.iter().flat_map(|t| t.names.iter().cloned()));
    writeln!(out, "{}", header.join(","))?;
    let p = &plan.spec.phases;
    for k in 0..data.u.len() {
        let phase = if k < p.washout {
            "washout"
        } else if k < p.washout + p.train {
            "train"
        } else {
            "eval"
        };
        write!(out, "{k},{phase},{:?}", data.u[k])?;
        for v in data.nodes.row(k).iter().chain(data.targets.row(k).iter()) {
            write!(out, ",{v:?}")?;
        }
        writeln!(out)?;
    }
    Ok(())
}
