//! `report.md`: the run at a glance — findings of the paper and whether
//! this run reproduces them, trials per point (done, failed, missing),
//! NMSE per target beside its baselines, capacities, and the figures.

use super::aggregate::{PointAgg, Table};
use super::figures::Figure;
use super::findings::{self, Finding};
use super::grid::num;
use super::stats::Stat;
use std::collections::BTreeMap;
use std::fmt::Write;

pub const FILE: &str = "report.md";

/// What the scenario's grid expects, when its copy could be read.
pub struct Expected {
    /// Trials per point label.
    pub trials: BTreeMap<String, u32>,
}

impl Expected {
    pub fn total(&self) -> usize {
        self.trials.values().map(|t| *t as usize).sum()
    }
}

pub struct Inputs<'a> {
    pub table: &'a Table,
    pub figures: &'a [Figure],
    pub expected: Option<&'a Expected>,
    pub version: &'a str,
    pub series_lines: usize,
    pub bad_series_lines: usize,
}

pub fn render(i: &Inputs) -> String {
    let t = i.table;
    let mut s = String::new();
    let _ = writeln!(s, "# physrc report: {}\n", or_dash(&t.scenario));
    let _ = writeln!(s, "- scenario hash: `{}`", or_dash(&t.scenario_hash));
    let _ = writeln!(
        s,
        "- report by physrc {}, from `trials.jsonl`{} alone",
        i.version,
        if i.series_lines > 0 {
            " and `series.jsonl`"
        } else {
            ""
        }
    );
    let done = t.ok() + t.failed();
    let _ = writeln!(
        s,
        "- trials: {done} done — {} ok, {} failed — over {} point(s)",
        t.ok(),
        t.failed(),
        t.points.len()
    );
    if let Some(e) = i.expected {
        let missing = missing_per_point(t, e);
        let total_missing: usize = missing.values().sum();
        let _ = writeln!(
            s,
            "- the scenario's grid expects {} trial(s) over {} point(s): {}",
            e.total(),
            e.trials.len(),
            if total_missing == 0 {
                "complete".to_string()
            } else {
                format!("**{total_missing} missing**")
            }
        );
    }
    if t.duplicates > 0 {
        let _ = writeln!(
            s,
            "- {} duplicate record(s) of an earlier (point, trial) ignored",
            t.duplicates
        );
    }
    if i.bad_series_lines > 0 {
        let _ = writeln!(
            s,
            "- {} unreadable line(s) of `series.jsonl` skipped",
            i.bad_series_lines
        );
    }
    if t.failed() > 0 {
        let _ = writeln!(s, "\nFailed trials are left out of every mean and counted in the `failed` column; see their `error` field in `trials.jsonl`.");
    }
    findings_section(&mut s, t);
    trials_section(&mut s, t, i.expected);
    nmse_section(&mut s, t);
    capacity_section(&mut s, t);
    super::ipc::section(&mut s, t);
    let _ = writeln!(s, "\n## Figures\n");
    if i.figures.is_empty() {
        let _ = writeln!(s, "(none: no successful trial to draw)");
    }
    for f in i.figures {
        let _ = writeln!(s, "- [{}]({}) — {}", f.title, f.file, f.description);
    }
    let _ = writeln!(
        s,
        "\nThe tidy table of every mean, sample std (n − 1), n and failed count is `summary.csv`."
    );
    s
}

fn or_dash(s: &str) -> &str {
    if s.is_empty() {
        "—"
    } else {
        s
    }
}

fn findings_section(s: &mut String, t: &Table) {
    let _ = writeln!(s, "\n## The paper's findings\n");
    let _ = writeln!(
        s,
        "Torres, Nakajima & Godage (2018), checked on this run's means over successful trials (points whose trials all failed are left out). Findings 1–4 are decided on the paper's NMSE (NMSE_paper = Σ(ŷ−y)²/Σŷ²) and, as a second opinion, on NMSE_var; 5–8 on the capacities."
    );
    let slices = t.slices();
    let mut criteria: Vec<(u8, &'static str)> = Vec::new();
    for slice in &slices {
        let found = findings::evaluate(&slice.points);
        if !slice.label.is_empty() {
            let _ = writeln!(s, "\n### {}", slice.label);
        }
        let count = |v: findings::Verdict| found.iter().filter(|f| f.check.verdict == v).count();
        let _ = writeln!(
            s,
            "\n{} reproduced, {} not reproduced, {} not testable.\n",
            count(findings::Verdict::Reproduced),
            count(findings::Verdict::NotReproduced),
            count(findings::Verdict::NotTestable)
        );
        let _ = writeln!(
            s,
            "| # | finding | verdict | numbers | NMSE_var verdict | NMSE_var numbers |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|");
        for f in &found {
            row(s, f);
            if !criteria.iter().any(|(id, _)| *id == f.id) {
                criteria.push((f.id, f.criterion));
            }
        }
    }
    let _ = writeln!(s, "\nCriteria:\n");
    for (id, c) in criteria {
        let _ = writeln!(s, "{id}. {c}");
    }
}

fn row(s: &mut String, f: &Finding) {
    let (vv, ve) = match &f.var_check {
        Some(c) => (c.verdict.text().to_string(), cell(&c.evidence)),
        None => ("—".to_string(), "—".to_string()),
    };
    let _ = writeln!(
        s,
        "| {} | {} | **{}** | {} | {} | {} |",
        f.id,
        cell(f.claim),
        f.check.verdict.text(),
        cell(&f.check.evidence),
        vv,
        ve
    );
}

/// Text safe inside a Markdown table cell.
fn cell(text: &str) -> String {
    text.replace('|', "\\|").replace('\n', " ")
}

/// A point's name for tables: the grid values by the last part of the key.
pub fn short_label(p: &PointAgg) -> String {
    if p.point.is_empty() {
        return "base".into();
    }
    p.point
        .iter()
        .map(|(k, v)| {
            format!(
                "{}={}",
                k.rsplit('.').next().unwrap_or(k),
                super::aggregate::value_text(v)
            )
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn missing_per_point(t: &Table, e: &Expected) -> BTreeMap<String, usize> {
    e.trials
        .iter()
        .map(|(label, want)| {
            let have = t
                .points
                .iter()
                .find(|p| &p.label == label)
                .map_or(0, |p| p.ok + p.failed);
            (label.clone(), (*want as usize).saturating_sub(have))
        })
        .collect()
}

fn trials_section(s: &mut String, t: &Table, e: Option<&Expected>) {
    let _ = writeln!(s, "\n## Trials per point\n");
    let missing = e.map(|e| missing_per_point(t, e));
    let _ = writeln!(s, "| point | A | τ | ok | failed | missing | errors |");
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for p in &t.points {
        let m = missing
            .as_ref()
            .and_then(|m| m.get(&p.label))
            .map_or("?".into(), |m| m.to_string());
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} |",
            cell(&short_label(p)),
            num(p.amplitude),
            num(p.tau),
            p.ok,
            p.failed,
            m,
            cell(&p.errors.join("; "))
        );
    }
    if let Some(m) = &missing {
        for (label, n) in m
            .iter()
            .filter(|(l, n)| **n > 0 && !t.points.iter().any(|p| &&p.label == l))
        {
            let _ = writeln!(s, "| {} | | | 0 | 0 | {n} | (no record) |", cell(label));
        }
    }
}

/// "1.23e-5 ± 4.0e-6 (n)".
fn pm(st: &Stat) -> String {
    if st.n == 0 {
        return "—".into();
    }
    if st.std.is_finite() {
        format!("{:.3e} ± {:.1e}", st.mean, st.std)
    } else {
        format!("{:.3e}", st.mean)
    }
}

/// "0.412 ± 0.013": fixed point for ordinary sizes, exponent otherwise.
fn pm_fixed(st: &Stat) -> String {
    if st.n == 0 {
        return "—".into();
    }
    if st.std.is_finite() {
        format!("{} ± {}", g(st.mean), g(st.std))
    } else {
        g(st.mean)
    }
}

fn g(x: f64) -> String {
    if x == 0.0 || (x.is_finite() && (0.01..1e4).contains(&x.abs())) {
        format!("{x:.3}")
    } else {
        format!("{x:.2e}")
    }
}

fn nmse_section(s: &mut String, t: &Table) {
    if t.targets.is_empty() {
        return;
    }
    let _ = writeln!(
        s,
        "\n## NMSE per target (mean ± std over successful trials)\n"
    );
    let _ = writeln!(s, "NMSE_paper is tiny even for a useless readout (NARMA targets have a large mean): read it beside the mean-only and input-only (\"no body\") baselines, and NMSE_var (1 = predicting the mean).");
    for (name, task) in &t.targets {
        let _ = writeln!(s, "\n### {name} ({task})\n");
        let _ = writeln!(s, "| point | n | NMSE_paper | mean-only | input-only | NMSE_var | mean-only | input-only | MF |");
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
        for p in &t.points {
            let Some(g) = p.target(name) else { continue };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                cell(&short_label(p)),
                g.readout.nmse_paper.n,
                pm(&g.readout.nmse_paper),
                pm(&g.mean_only.nmse_paper),
                pm(&g.input_only.nmse_paper),
                pm_fixed(&g.readout.nmse_var),
                pm_fixed(&g.mean_only.nmse_var),
                pm_fixed(&g.input_only.nmse_var),
                pm_fixed(&g.readout.mf),
            );
        }
    }
}

fn capacity_section(s: &mut String, t: &Table) {
    for (k, (task, degrees, delays)) in t.capacities.iter().enumerate() {
        let _ = writeln!(s, "\n## Capacities C_n = Σ_d MF_(n,d), {task}: {degrees} degrees × {delays} delays (mean ± std)\n");
        let head: Vec<String> = (1..=*degrees).map(|n| format!("C_{n}")).collect();
        let _ = writeln!(
            s,
            "| point | n | {} | Σ C_n | input-only Σ C_n |",
            head.join(" | ")
        );
        let _ = writeln!(s, "|---|---|{}---|---|", "---|".repeat(*degrees));
        for p in &t.points {
            let Some(c) = p.capacities.get(k) else {
                continue;
            };
            let cols: Vec<String> = c.capacity.iter().map(pm_fixed).collect();
            let n = c.capacity.first().map_or(0, |s| s.n);
            let sum = |v: &[Stat]| {
                if n == 0 {
                    "—".to_string()
                } else {
                    format!("{:.3}", v.iter().map(|s| s.mean).sum::<f64>())
                }
            };
            let _ = writeln!(
                s,
                "| {} | {n} | {} | {} | {} |",
                cell(&short_label(p)),
                cols.join(" | "),
                sum(&c.capacity),
                sum(&c.input_only)
            );
        }
    }
}
