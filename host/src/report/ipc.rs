//! The information processing capacity of each point, aggregated over its
//! successful trials (records without an `ipc` field leave it absent).
//! Aggregation only: `report.md`'s section about it is `markdown`'s and
//! the console's lines are `cli::ipc_lines`', both read from this one
//! aggregate, so the two cannot disagree.

use super::stats::Stat;
use crate::experiment::TrialRecord;

/// Capacity analysis of one point.
#[derive(Debug, Clone, PartialEq)]
pub struct IpcAgg {
    pub threshold: String,
    /// The first trial's node count and rank floor (one point, one body).
    pub nodes: usize,
    pub rank_floor: f64,
    pub total: Stat,
    pub rank: Stat,
    pub ratio: Stat,
    /// Trials whose C_tot/r is not defined (r on the noise floor).
    pub ratio_undefined: usize,
    pub noise: Stat,
    /// Index n − 1.
    pub by_degree: Vec<Stat>,
    pub single_delay: Stat,
    pub functions: Stat,
    pub significant: Stat,
    /// Σ of every capacity before the significance threshold.
    pub total_raw: Stat,
    /// Trials analysed before the rank had a noise floor (records without
    /// `rank_floor`): a different rule and rank cut, not comparable.
    pub legacy: usize,
}

/// None when no successful trial has an analysis.
pub fn aggregate(ok: &[&TrialRecord]) -> Option<IpcAgg> {
    let ipcs: Vec<&crate::ipc::Ipc> = ok.iter().filter_map(|r| r.ipc.as_ref()).collect();
    let first = ipcs.first()?;
    let stat = |f: &dyn Fn(&crate::ipc::Ipc) -> f64| {
        Stat::of(&ipcs.iter().map(|i| f(i)).collect::<Vec<_>>())
    };
    Some(IpcAgg {
        threshold: first.threshold.clone(),
        nodes: first.nodes,
        rank_floor: first.rank_floor,
        total: stat(&|i| i.total),
        rank: stat(&|i| i.rank as f64),
        ratio: stat(&|i| i.ratio),
        ratio_undefined: ipcs.iter().filter(|i| !i.ratio.is_finite()).count(),
        noise: stat(&|i| i.noise),
        by_degree: (0..first.by_degree.len())
            .map(|n| stat(&|i| i.by_degree.get(n).copied().unwrap_or(f64::NAN)))
            .collect(),
        single_delay: stat(&|i| i.single_delay),
        functions: stat(&|i| i.functions_evaluated as f64),
        significant: stat(&|i| i.significant as f64),
        total_raw: stat(&|i| i.total_raw),
        legacy: ipcs.iter().filter(|i| i.rank_floor.is_nan()).count(),
    })
}
