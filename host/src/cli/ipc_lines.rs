//! The lines `physrc run` prints about the information processing capacity
//! of one point: a rendering of the report's aggregate (`report::ipc`),
//! so the console shows the means `report.md` shows.

use crate::report::ipc::IpcAgg;

/// The lines for one point's aggregate.
pub fn lines(ipc: &IpcAgg) -> Vec<String> {
    let total = ipc.total.mean;
    let nodes = ipc.nodes as f64;
    let degrees = ipc.by_degree.len();
    let split: Vec<String> = ipc
        .by_degree
        .iter()
        .enumerate()
        .map(|(n, c)| format!("{}: {:.2}", n + 1, c.mean))
        .collect();
    // C_tot/r only where every trial's r is well defined (the record's
    // `ratio` is null otherwise): a mean over the others would hide that.
    let ratio = if ipc.ratio_undefined == 0 {
        format!("C_tot/r = {:.3}", ipc.ratio.mean)
    } else {
        format!(
            "C_tot/r not given: in {} trial(s) r hangs on the noise floor (an eigenvalue of the node correlation within 10× of {:.0e})",
            ipc.ratio_undefined, ipc.rank_floor
        )
    };
    vec![
        format!(
            "information processing capacity ({} threshold, degree ≤ {degrees}, {} trial(s)):",
            ipc.threshold, ipc.total.n
        ),
        format!(
            "  C_tot = {total:.2} ± {:.2}   C_tot/N = {:.3} (N = {} nodes)   rank r = {:.1}   {ratio}",
            ipc.noise.mean,
            total / nodes,
            ipc.nodes,
            ipc.rank.mean,
        ),
        format!("  by degree   {}", split.join("   ")),
        format!(
            "  single-delay terms (the legendre task's kind): {:.2} ({:.0} % of C_tot); {:.0} functions evaluated, {:.0} significant; raw sum {:.2}",
            ipc.single_delay.mean,
            100.0 * ipc.single_delay.mean / total.max(f64::MIN_POSITIVE),
            ipc.functions.mean,
            ipc.significant.mean,
            ipc.total_raw.mean,
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::stats::Stat;

    fn agg(ratio_undefined: usize) -> IpcAgg {
        IpcAgg {
            threshold: "chi2".into(),
            nodes: 10,
            rank_floor: 1e-8,
            total: Stat::of(&[4.0, 6.0]),
            rank: Stat::of(&[8.0, 9.0]),
            ratio: Stat::of(&[0.5, 0.7]),
            ratio_undefined,
            noise: Stat::of(&[0.25, 0.25]),
            by_degree: vec![Stat::of(&[3.0, 4.0]), Stat::of(&[1.0, 2.0])],
            single_delay: Stat::of(&[2.5, 2.5]),
            functions: Stat::of(&[100.0, 120.0]),
            significant: Stat::of(&[30.0, 31.0]),
            total_raw: Stat::of(&[7.0, 8.0]),
            legacy: 0,
        }
    }

    #[test]
    fn the_lines_show_the_aggregates_means() {
        let lines = lines(&agg(0));
        assert_eq!(
            lines[0],
            "information processing capacity (chi2 threshold, degree ≤ 2, 2 trial(s)):"
        );
        assert_eq!(
            lines[1],
            "  C_tot = 5.00 ± 0.25   C_tot/N = 0.500 (N = 10 nodes)   rank r = 8.5   C_tot/r = 0.600"
        );
        assert_eq!(lines[2], "  by degree   1: 3.50   2: 1.50");
        assert_eq!(
            lines[3],
            "  single-delay terms (the legendre task's kind): 2.50 (50 % of C_tot); 110 functions evaluated, 30 significant; raw sum 7.50"
        );
    }

    #[test]
    fn an_undefined_ratio_is_not_averaged() {
        let lines = lines(&agg(1));
        assert!(
            lines[1].ends_with("C_tot/r not given: in 1 trial(s) r hangs on the noise floor (an eigenvalue of the node correlation within 10× of 1e-8)"),
            "{}",
            lines[1]
        );
    }
}
