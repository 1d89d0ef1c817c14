//! The lines `physrc run` prints about the capacity analysis of one point
//! (means over its successful trials).

use super::Ipc;

fn mean(values: impl Iterator<Item = f64>) -> f64 {
    crate::metrics::mean(&values.collect::<Vec<_>>())
}

/// Empty when no trial has an analysis.
pub fn lines(ipcs: &[&Ipc]) -> Vec<String> {
    let Some(first) = ipcs.first() else {
        return Vec::new();
    };
    let total = mean(ipcs.iter().map(|i| i.total));
    let nodes = first.nodes as f64;
    let degrees = first.by_degree.len();
    let split: Vec<String> = (0..degrees)
        .map(|n| {
            format!(
                "{}: {:.2}",
                n + 1,
                mean(ipcs.iter().map(|i| i.by_degree[n]))
            )
        })
        .collect();
    // C_tot/r only where every trial's r is well defined (the record's
    // `ratio` is null otherwise): a mean over the others would hide that.
    let undefined = ipcs.iter().filter(|i| !i.ratio.is_finite()).count();
    let ratio = if undefined == 0 {
        format!("C_tot/r = {:.3}", mean(ipcs.iter().map(|i| i.ratio)))
    } else {
        format!(
            "C_tot/r not given: in {undefined} trial(s) r hangs on the noise floor (an eigenvalue of the node correlation within 10× of {:.0e})",
            first.rank_floor
        )
    };
    vec![
        format!(
            "information processing capacity ({} threshold, degree ≤ {degrees}, {} trial(s)):",
            first.threshold,
            ipcs.len()
        ),
        format!(
            "  C_tot = {total:.2} ± {:.2}   C_tot/N = {:.3} (N = {} nodes)   rank r = {:.1}   {ratio}",
            mean(ipcs.iter().map(|i| i.noise)),
            total / nodes,
            first.nodes,
            mean(ipcs.iter().map(|i| i.rank as f64)),
        ),
        format!("  by degree   {}", split.join("   ")),
        format!(
            "  single-delay terms (the legendre task's kind): {:.2} ({:.0} % of C_tot); {:.0} functions evaluated, {:.0} significant; raw sum {:.2}",
            mean(ipcs.iter().map(|i| i.single_delay)),
            100.0 * mean(ipcs.iter().map(|i| i.single_delay)) / total.max(f64::MIN_POSITIVE),
            mean(ipcs.iter().map(|i| i.functions_evaluated as f64)),
            mean(ipcs.iter().map(|i| i.significant as f64)),
            mean(ipcs.iter().map(|i| i.total_raw)),
        ),
    ]
}
