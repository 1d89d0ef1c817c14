//! `report.md`: the run at a glance — a headline, the model's parameters,
//! trials per point (done, failed, missing), NMSE per target beside its baselines, capacities, the figures,
//! and, when the scenario names a findings profile, a paper's findings and
//! whether this run reproduces them.

use super::aggregate::{PointAgg, Table};
use super::figures::Figure;
use super::findings;
use super::grid::num;
use super::ipc::IpcAgg;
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
    /// The scenario's `[report] findings` profile, if any.
    pub findings: Option<&'a str>,
    /// The bootstrap share of each finding's verdict, if computed.
    pub confidence: Option<&'a findings::Confidence>,
    /// This run's settings and other runs for the findings' robustness table.
    pub variants: &'a findings::Variants,
    /// The model as the scenario set it; None for recordings or without a
    /// readable scenario copy.
    pub model: Option<&'a ModelSettings>,
}

/// The body as the scenario copy sets it: runs that differ only in a
/// model parameter (damping 100 or 200) must not read alike.
pub struct ModelSettings {
    /// The model plugin, or the swept plugins ("swept: a, b").
    pub plugin: String,
    /// (parameter, value) for every parameter the scenario sets or sweeps,
    /// by name; a swept one reads "swept: 50, 100, 200".
    pub parameters: Vec<(String, String)>,
}

pub fn render(i: &Inputs) -> String {
    let t = i.table;
    let mut s = String::new();
    let _ = writeln!(s, "# physrc report: {}\n", or_dash(&t.scenario));
    let _ = writeln!(s, "{}\n", headline(i));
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
    if let Some(m) = i.model {
        model_section(&mut s, m);
    }
    if let Some(profile) = i.findings {
        s.push_str(&findings::section(profile, t, i.confidence, i.variants));
    }
    trials_section(&mut s, t, i.expected);
    nmse_section(&mut s, t);
    capacity_section(&mut s, t);
    ipc_section(&mut s, t);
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

/// One line that says what the run found: the findings profile's verdict
/// count when the scenario names one, else the best mean score per target
/// and the highest capacity; failures first, since they qualify the rest.
fn headline(i: &Inputs) -> String {
    let t = i.table;
    let mut parts = Vec::new();
    if t.failed() > 0 {
        parts.push(format!(
            "**{} of {} trials failed** (left out of every mean).",
            t.failed(),
            t.ok() + t.failed()
        ));
    }
    if let Some(h) = i.findings.and_then(|p| findings::headline(p, t)) {
        parts.push(h);
        return parts.join(" ");
    }
    let ok: Vec<&PointAgg> = t.points.iter().filter(|p| p.ok > 0).collect();
    if ok.is_empty() {
        parts.push("**No successful trial.**".into());
        return parts.join(" ");
    }
    let at = |p: &PointAgg| {
        if t.points.len() > 1 {
            format!(" at {}", short_label(p))
        } else {
            String::new()
        }
    };
    const SHOWN: usize = 3;
    let mut best = Vec::new();
    for (name, _) in t.targets.iter().take(SHOWN) {
        let lowest = ok
            .iter()
            .filter_map(|p| Some((*p, p.target(name)?.readout.nmse_paper.mean)))
            .filter(|(_, x)| x.is_finite())
            .min_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((p, x)) = lowest {
            best.push(format!("{name} {x:.3e}{}", at(p)));
        }
    }
    if !best.is_empty() {
        let more = t.targets.len().saturating_sub(SHOWN);
        parts.push(format!(
            "**Lowest mean NMSE_paper**: {}{}.",
            best.join("; "),
            if more > 0 {
                format!(" (and {more} more target(s) below)")
            } else {
                String::new()
            }
        ));
    }
    for (k, (task, _, _)) in t.capacities.iter().enumerate() {
        let total = |p: &PointAgg| {
            let c = p.capacities.get(k)?;
            (c.capacity.first()?.n > 0).then(|| c.capacity.iter().map(|s| s.mean).sum::<f64>())
        };
        let highest = ok
            .iter()
            .filter_map(|p| Some((*p, total(p)?)))
            .max_by(|a, b| a.1.total_cmp(&b.1));
        if let Some((p, c)) = highest {
            parts.push(format!("**Highest mean Σ C_n** ({task}): {c:.3}{}.", at(p)));
        }
    }
    if parts.is_empty() {
        parts.push(format!(
            "{} successful trial(s); no scores to summarize.",
            t.ok()
        ));
    }
    parts.join(" ")
}

fn model_section(s: &mut String, m: &ModelSettings) {
    let _ = writeln!(s, "\n## The model\n");
    let defaults = if m.plugin.starts_with("swept:") {
        "each plugin's defaults (`physrc inspect PLUGIN` lists them)".to_string()
    } else {
        format!(
            "the plugin's defaults (`physrc inspect {}` lists them)",
            m.plugin
        )
    };
    if m.parameters.is_empty() {
        let _ = writeln!(s, "`{}`, every parameter at {defaults}.", cell(&m.plugin));
        return;
    }
    let _ = writeln!(
        s,
        "`{}`, with these parameters as the scenario sets them; the others at {defaults}.\n",
        cell(&m.plugin)
    );
    let _ = writeln!(s, "| parameter | value |");
    let _ = writeln!(s, "|---|---|");
    for (name, value) in &m.parameters {
        let _ = writeln!(s, "| {} | {} |", cell(name), cell(value));
    }
}

fn or_dash(s: &str) -> &str {
    if s.is_empty() {
        "—"
    } else {
        s
    }
}

/// Text safe inside a Markdown table cell.
pub fn cell(text: &str) -> String {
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

/// The points that have an analysis.
fn ipc_points(t: &Table) -> Vec<(&PointAgg, &IpcAgg)> {
    t.points
        .iter()
        .filter_map(|p| p.ipc.as_ref().map(|i| (p, i)))
        .collect()
}

/// `## Information processing capacity`: a table per point (nothing when
/// the run had no `[capacity]` section).
fn ipc_section(s: &mut String, t: &Table) {
    let rows = ipc_points(t);
    let Some((_, first)) = rows.first() else {
        return;
    };
    let degrees = first.by_degree.len();
    let _ = writeln!(s, "\n## Information processing capacity\n");
    let _ = writeln!(
        s,
        "C_tot: Σ over every product of delayed-input Legendre polynomials up to degree {degrees} whose capacity is significant (`{}` rule), bias-adjusted, in sample over train + eval; r: the numerical rank of the node matrix (directions whose eigenvalue of the nodes' correlation matrix is above the noise floor), the bound on C_tot. C_tot/r is given only where r is well defined in every trial of the point (no eigenvalue within a factor of 10 of the floor), n/a elsewhere. Means over trials; ± is the stated estimation noise of one trial.\n",
        first.threshold
    );
    let legacy: usize = ipc_points(t).iter().map(|(_, i)| i.legacy).sum();
    if legacy > 0 {
        let _ = writeln!(
            s,
            "**{legacy} trial(s) here were analysed by an older physrc** (records without `rank_floor`): their significance rule and rank cut predate the noise floor, so C_tot and r below are that analysis's and not comparable with a current run's.\n"
        );
    }
    let heads: Vec<String> = (1..=degrees).map(|n| format!("deg {n}")).collect();
    let _ = writeln!(
        s,
        "| point | C_tot | r | C_tot/r | {} | single-delay share | functions |",
        heads.join(" | ")
    );
    let _ = writeln!(s, "|---|---|---|---|{}---|---|", "---|".repeat(degrees));
    for (p, i) in rows {
        let split: Vec<String> = i
            .by_degree
            .iter()
            .map(|c| format!("{:.2}", c.mean))
            .collect();
        let _ = writeln!(
            s,
            "| {} | {:.2} ± {:.2} | {:.1} | {} | {} | {:.0} % | {:.0} |",
            short_label(p),
            i.total.mean,
            i.noise.mean,
            i.rank.mean,
            if i.ratio.mean.is_finite() {
                format!("{:.3}", i.ratio.mean)
            } else {
                "n/a".into()
            },
            split.join(" | "),
            100.0 * i.single_delay.mean / i.total.mean.max(f64::MIN_POSITIVE),
            i.functions.mean
        );
    }
}
