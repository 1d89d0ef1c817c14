//! Findings 1–4: where the NARMA tasks perform best, and whether τ matters
//! more than A.

use super::{argmin, at, needs_taus, nmse, sci, Check};
use crate::report::grid::{num, Grid};

/// Finding 1: NARMA3's best cell has τ = 1.
pub fn narma3_best_at_1(grid: &Grid) -> Check {
    if let Some(c) = needs_taus(grid, &[1.0], 2) {
        return c;
    }
    let Some((ia, it, best)) = argmin(grid, |p| nmse(p, "NARMA3")) else {
        return Check::untestable("needs target NARMA3 with finite scores");
    };
    let t1 = grid.tau_index(1.0).expect("checked");
    let other = if it == t1 {
        // The runner-up away from τ = 1.
        let rest = argmin(grid, |p| {
            if crate::report::grid::same(p.tau, 1.0) {
                f64::NAN
            } else {
                nmse(p, "NARMA3")
            }
        });
        rest.map_or(String::new(), |(ra, rt, v)| {
            format!("; best away from τ = 1: {} at {}", sci(v), at(grid, ra, rt))
        })
    } else {
        format!(
            "; best at τ = 1: {}",
            sci(best_over_amps(grid, t1, "NARMA3"))
        )
    };
    Check::decided(
        it == t1,
        format!(
            "lowest NMSE_paper {} at {}{other}",
            sci(best),
            at(grid, ia, it)
        ),
    )
}

/// Finding 2: every NARMA target but NARMA3 has its best cell at τ = 0.125.
pub fn others_best_at_0125(grid: &Grid, narma: &[String]) -> Check {
    if let Some(c) = needs_taus(grid, &[0.125], 2) {
        return c;
    }
    let others: Vec<&String> = narma.iter().filter(|n| n.as_str() != "NARMA3").collect();
    let target_it = grid.tau_index(0.125).expect("checked");
    let mut parts = Vec::new();
    let mut hits = 0;
    for name in &others {
        if let Some((ia, it, v)) = argmin(grid, |p| nmse(p, name)) {
            hits += usize::from(it == target_it);
            parts.push(format!(
                "{name}: τ = {} ({} at A = {})",
                num(grid.taus[it]),
                sci(v),
                num(grid.amps[ia])
            ));
        }
    }
    if parts.is_empty() {
        return Check::untestable("needs NARMA targets other than NARMA3 with finite scores");
    }
    Check::decided(
        hits == parts.len(),
        format!(
            "{hits} of {} best at τ = 0.125 — {}",
            parts.len(),
            parts.join("; ")
        ),
    )
}

/// Finding 3, both readings: (the paper's wording, the lenient reading).
///
/// The paper says NARMA2 also does well at τ = 1 "although it was not the
/// best" (issue 24): ranking the τ values by NARMA2's lowest mean NMSE over
/// A, the paper's reading needs τ = 1 in the best three and not first
/// (rank 2 or 3; needs ≥ 4 τ values, or "best three" holds any rank). The
/// lenient reading, the rule before issue 24, accepts rank 1 too and
/// allows the best max(2, ⌊n_τ/2⌋) (needs ≥ 3 τ values): the calibrated arm
/// passes it with τ = 1 NARMA2's best, which the paper's wording excludes.
pub fn narma2_good_at_1(grid: &Grid) -> (Check, Check) {
    let strict_untestable = needs_taus(grid, &[1.0], STRICT_TAUS);
    if let Some(c) = needs_taus(grid, &[1.0], 3) {
        return (strict_untestable.unwrap_or_else(|| c.clone()), c);
    }
    let per_tau: Vec<(usize, f64)> = (0..grid.taus.len())
        .map(|it| (it, best_over_amps(grid, it, "NARMA2")))
        .filter(|(_, v)| v.is_finite())
        .collect();
    let t1 = grid.tau_index(1.0).expect("checked");
    let Some(&(_, at_1)) = per_tau.iter().find(|(it, _)| *it == t1) else {
        let c = Check::untestable("needs target NARMA2 with finite scores at τ = 1");
        return (c.clone(), c);
    };
    let rank = 1 + per_tau.iter().filter(|(_, v)| *v < at_1).count();
    let (best_it, best) = per_tau
        .iter()
        .copied()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("τ = 1 is present");
    let numbers = format!(
        "lowest NMSE_paper over A at τ = 1 is {}; best τ = {} with {}",
        sci(at_1),
        num(grid.taus[best_it]),
        sci(best)
    );
    let strict = strict_untestable.unwrap_or_else(|| {
        Check::decided(
            (2..=STRICT_RANK).contains(&rank),
            format!(
                "τ = 1 ranks {rank} of {} (needs 2..{STRICT_RANK}: in the best three, not first): {numbers}",
                per_tau.len()
            ),
        )
    });
    let allowed = (per_tau.len() / 2).max(2);
    let lenient = Check::decided(
        rank <= allowed,
        format!(
            "τ = 1 ranks {rank} of {} (needs ≤ {allowed}, first allowed): {numbers}",
            per_tau.len()
        ),
    );
    (strict, lenient)
}

/// The paper's "best three" for finding 3.
const STRICT_RANK: usize = 3;
/// τ values finding 3's paper reading needs: with three or fewer, "among
/// the best three" holds for any rank.
const STRICT_TAUS: usize = STRICT_RANK + 1;

/// Finding 4: the spread of log NMSE across τ exceeds the spread across A.
pub fn tau_dominates(grid: &Grid, narma: &[String]) -> Check {
    if grid.amps.len() < 2 || grid.taus.len() < 2 {
        return Check::untestable(format!(
            "needs ≥ 2 values of both A and τ; this run has {} A value(s) and {} τ value(s)",
            grid.amps.len(),
            grid.taus.len()
        ));
    }
    let (mut sum_tau, mut sum_amp, mut count, mut tau_wins) = (0.0, 0.0, 0usize, 0usize);
    for name in narma {
        let logs = grid.matrix(|p| {
            let v = nmse(p, name);
            if v > 0.0 {
                v.log10()
            } else {
                f64::NAN
            }
        });
        // Range over τ within each A column, and over A within each τ row.
        let over_tau =
            mean_range((0..grid.amps.len()).map(|ia| logs.iter().map(|row| row[ia]).collect()));
        let over_amp = mean_range(logs.iter().cloned());
        if let (Some(rt), Some(ra)) = (over_tau, over_amp) {
            sum_tau += rt;
            sum_amp += ra;
            count += 1;
            tau_wins += usize::from(rt > ra);
        }
    }
    if count == 0 {
        return Check::untestable(
            "needs NARMA targets with positive scores in ≥ 2 cells of a row and of a column",
        );
    }
    let (rt, ra) = (sum_tau / count as f64, sum_amp / count as f64);
    Check::decided(
        rt > ra,
        format!(
            "mean range of log10 NMSE_paper over τ {rt:.3} vs over A {ra:.3} decades; τ spreads more for {tau_wins} of {count} targets"
        ),
    )
}

/// Lowest mean NMSE of `target` over A at τ index `it` (NaN if none).
fn best_over_amps(grid: &Grid, it: usize, target: &str) -> f64 {
    (0..grid.amps.len())
        .filter_map(|ia| grid.get(ia, it))
        .map(|p| nmse(p, target))
        .filter(|v| v.is_finite())
        .fold(f64::NAN, f64::min)
}

/// Mean over lines of (max − min) of their finite values, over lines with ≥ 2.
fn mean_range(lines: impl Iterator<Item = Vec<f64>>) -> Option<f64> {
    let ranges: Vec<f64> = lines
        .filter_map(|line| {
            let v: Vec<f64> = line.into_iter().filter(|x| x.is_finite()).collect();
            (v.len() >= 2).then(|| {
                v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                    - v.iter().copied().fold(f64::INFINITY, f64::min)
            })
        })
        .collect();
    (!ranges.is_empty()).then(|| ranges.iter().sum::<f64>() / ranges.len() as f64)
}
