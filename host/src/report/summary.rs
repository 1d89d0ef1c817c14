//! `summary.csv`: the aggregated table in tidy form, one row per grid point
//! × target × metric, with mean, sample std, successful-trial count and
//! failed-trial count.

use super::aggregate::{value_text, ScoreAgg, Table};
use super::stats::Stat;
use std::fmt::Write;

pub const FILE: &str = "summary.csv";
/// The first column: the grid point's label.
pub const LABEL: &str = "point_label";
/// The columns after the grid keys (read back by `compare`).
pub const SCORE_COLUMNS: [&str; 9] = [
    "amplitude",
    "tau",
    "task",
    "target",
    "metric",
    "mean",
    "std",
    "n",
    "failed",
];

/// The CSV text of `table`.
pub fn csv(table: &Table) -> String {
    let mut out = String::new();
    let mut header: Vec<String> = vec![LABEL.into()];
    header.extend(table.keys.iter().cloned());
    header.extend(SCORE_COLUMNS.map(String::from));
    line(&mut out, &header);
    for p in &table.points {
        let mut prefix: Vec<String> = vec![p.label.clone()];
        prefix.extend(
            table
                .keys
                .iter()
                .map(|k| p.point.get(k).map(value_text).unwrap_or_default()),
        );
        prefix.push(number(p.amplitude));
        prefix.push(number(p.tau));
        let mut row = |task: &str, target: &str, metric: &str, s: &Stat| {
            let mut cells = prefix.clone();
            cells.extend([
                task.to_string(),
                target.to_string(),
                metric.to_string(),
                number(s.mean),
                number(s.std),
                s.n.to_string(),
                p.failed.to_string(),
            ]);
            line(&mut out, &cells);
        };
        for t in &p.targets {
            for (prefix, s) in [
                ("", &t.readout),
                ("mean_only_", &t.mean_only),
                ("input_only_", &t.input_only),
            ] {
                for (metric, stat) in metrics(s) {
                    row(&t.task, &t.name, &format!("{prefix}{metric}"), stat);
                }
            }
        }
        for c in &p.capacities {
            for n in 0..c.degrees {
                let target = format!("C_{}", n + 1);
                row(&c.task, &target, "C_n", &c.capacity[n]);
                row(&c.task, &target, "C_n_raw", &c.raw[n]);
                row(&c.task, &target, "input_only_C_n", &c.input_only[n]);
                row(&c.task, &target, "mean_only_C_n", &c.mean_only[n]);
            }
        }
        if p.targets.is_empty() && p.capacities.is_empty() {
            // No scores anywhere (e.g. every trial failed): still one row, so
            // the failures are counted.
            row("", "", "", &Stat::EMPTY);
        }
    }
    out
}

fn metrics(s: &ScoreAgg) -> [(&'static str, &Stat); 3] {
    [
        ("nmse_paper", &s.nmse_paper),
        ("nmse_var", &s.nmse_var),
        ("mf", &s.mf),
    ]
}

/// Round-trip text (exponent form for very small or large values); empty
/// for NaN (no value), `inf`/`-inf` as such.
fn number(x: f64) -> String {
    if x.is_nan() {
        String::new()
    } else if x != 0.0 && x.is_finite() && !(1e-4..1e15).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

fn line(out: &mut String, cells: &[String]) {
    let quoted: Vec<String> = cells.iter().map(|c| quote(c)).collect();
    let _ = writeln!(out, "{}", quoted.join(","));
}

fn quote(cell: &str) -> String {
    if cell.contains([',', '"', '\n']) {
        format!("\"{}\"", cell.replace('"', "\"\""))
    } else {
        cell.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::aggregate::tests::record;

    #[test]
    fn rows_columns_and_failures() {
        let mf = [[1.0, 0.5], [0.25, 0.0]];
        let records = vec![
            record(1.0, 1.0, 0, Some(1.0), mf),
            record(1.0, 1.0, 1, Some(3.0), mf),
            record(1.0, 1.0, 2, None, mf),
        ];
        let text = csv(&Table::from_records(&records));
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(
            lines[0],
            "point_label,drive.amplitude,timing.tau,amplitude,tau,task,target,metric,mean,std,n,failed"
        );
        // 3 scores × 3 kinds for NARMA2 + 4 rows × 2 degrees of capacity.
        assert_eq!(lines.len(), 1 + 9 + 8);
        let nmse = lines
            .iter()
            .find(|l| l.contains(",NARMA2,nmse_paper,"))
            .unwrap();
        assert!(
            nmse.ends_with(",narma,NARMA2,nmse_paper,2,1.4142135623730951,2,1"),
            "{nmse}"
        );
        assert!(nmse.starts_with("\"drive.amplitude=1.0,timing.tau=1.0\",1.0,1.0,1,1,"));
        assert!(lines
            .iter()
            .any(|l| l.contains(",input_only_nmse_var,2.5,0,2,1")));
        assert!(lines
            .iter()
            .any(|l| l.contains(",legendre,C_1,C_n,1.5,0,2,1")));
        assert!(lines
            .iter()
            .any(|l| l.contains(",legendre,C_1,C_n_raw,1.51")));
        assert!(lines
            .iter()
            .any(|l| l.contains(",legendre,C_2,input_only_C_n,0,0,2,1")));
    }

    #[test]
    fn an_all_failed_run_still_counts_its_failures() {
        let mf = [[0.0; 2]; 2];
        let records = vec![record(1.0, 1.0, 0, None, mf), record(1.0, 1.0, 1, None, mf)];
        let text = csv(&Table::from_records(&records));
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 2);
        assert!(lines[1].ends_with(",,,,,,0,2"), "{}", lines[1]);
    }
}
