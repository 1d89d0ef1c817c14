//! The information processing capacity of each point, aggregated over its
//! successful trials (records without an `ipc` field leave it absent), and
//! the report's section about it.

use super::aggregate::{PointAgg, Table};
use super::markdown::short_label;
use super::stats::Stat;
use crate::experiment::TrialRecord;
use std::fmt::Write;

/// Capacity analysis of one point.
#[derive(Debug, Clone, PartialEq)]
pub struct IpcAgg {
    pub threshold: String,
    pub total: Stat,
    pub rank: Stat,
    pub ratio: Stat,
    pub noise: Stat,
    /// Index n − 1.
    pub by_degree: Vec<Stat>,
    pub single_delay: Stat,
    pub functions: Stat,
}

/// None when no successful trial has an analysis.
pub fn aggregate(ok: &[&TrialRecord]) -> Option<IpcAgg> {
    let ipcs: Vec<&crate::capacity::Ipc> = ok.iter().filter_map(|r| r.ipc.as_ref()).collect();
    let first = ipcs.first()?;
    let stat = |f: &dyn Fn(&crate::capacity::Ipc) -> f64| {
        Stat::of(&ipcs.iter().map(|i| f(i)).collect::<Vec<_>>())
    };
    Some(IpcAgg {
        threshold: first.threshold.clone(),
        total: stat(&|i| i.total),
        rank: stat(&|i| i.rank as f64),
        ratio: stat(&|i| i.ratio),
        noise: stat(&|i| i.noise),
        by_degree: (0..first.by_degree.len())
            .map(|n| stat(&|i| i.by_degree.get(n).copied().unwrap_or(f64::NAN)))
            .collect(),
        single_delay: stat(&|i| i.single_delay),
        functions: stat(&|i| i.functions_evaluated as f64),
    })
}

/// The points that have an analysis.
pub fn points(t: &Table) -> Vec<(&PointAgg, &IpcAgg)> {
    t.points
        .iter()
        .filter_map(|p| p.ipc.as_ref().map(|i| (p, i)))
        .collect()
}

/// `## Information processing capacity`: a table per point (nothing when
/// the run had no `[capacity]` section).
pub fn section(s: &mut String, t: &Table) {
    let rows = points(t);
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
