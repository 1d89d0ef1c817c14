//! Findings 5–8: which degrees of capacity the body has, and where.

use super::{argmax, at, needs_taus, Check};
use crate::report::aggregate::{CapacityAgg, PointAgg};
use crate::report::grid::{num, Grid};

/// Degrees 4..=6: above 3 (finding 7) and below the vanishing ones (finding 5).
const HIGH: std::ops::RangeInclusive<usize> = 4..=6;
/// "≈ 0" for finding 5.
const VANISH: f64 = 0.1;
/// Finding 7's region.
fn in_region(grid: &Grid, ia: usize, it: usize) -> bool {
    grid.taus[it] > 1.0 && grid.amps[ia] > 4.0
}

fn cap(p: &PointAgg) -> Option<&CapacityAgg> {
    p.capacity()
}

/// Mean C_n (degree n, 1-based) at `p`; NaN if absent.
fn c(p: &PointAgg, n: usize) -> f64 {
    cap(p)
        .and_then(|c| c.capacity.get(n - 1))
        .map_or(f64::NAN, |s| s.mean)
}

fn degrees(grid: &Grid) -> usize {
    grid.cells()
        .filter_map(|(_, _, p)| cap(p).map(|c| c.degrees))
        .max()
        .unwrap_or(0)
}

/// Finding 5: every mean C_n with n ≥ 7 is below 0.1.
pub fn high_degrees_vanish(grid: &Grid) -> Check {
    let d = degrees(grid);
    if d < 7 {
        return Check::untestable(format!(
            "needs a capacity task with ≥ 7 degrees; this run has {d}"
        ));
    }
    let mut worst: Option<(usize, usize, usize, f64)> = None;
    for n in 7..=d {
        if let Some((ia, it, v)) = argmax(grid, |p| c(p, n)) {
            if worst.is_none_or(|w| v > w.3) {
                worst = Some((n, ia, it, v));
            }
        }
    }
    let Some((n, ia, it, v)) = worst else {
        return Check::untestable("no finite C_n for n ≥ 7");
    };
    // Where that capacity sits tells estimation noise (spread thinly over
    // the delays, near the MF threshold) from a real instantaneous
    // nonlinearity (concentrated at d = 0).
    let share = grid
        .get(ia, it)
        .and_then(cap)
        .and_then(|cp| cp.mf.get(n - 1).and_then(|r| r.first()))
        .map(|s| s.mean)
        .filter(|m0| m0.is_finite() && v > 0.0)
        .map_or(String::new(), |m0| {
            format!(
                "; MF_{{{n},0}} = {m0:.3} of it at d = 0 ({:.0} %)",
                100.0 * m0 / v
            )
        });
    Check::decided(
        v < VANISH,
        format!(
            "largest mean C_n for n = 7..{d}: C_{n} = {v:.3} at {} (threshold {VANISH}){share}",
            at(grid, ia, it)
        ),
    )
}

/// Finding 6, both readings: (the best cell, the best τ column).
///
/// "Highest C_1 at τ = 0.125 and highest C_2 at τ = 0.5" reads two ways
/// (issue 24). The cell reading: the single (A, τ) cell with the highest
/// mean C_n (mean over trials) has that τ. The column reading: averaging
/// the mean C_n over the A values of each τ (the occupied cells of the τ
/// column with finite C_n), the τ with the highest average is that τ — the
/// hold time best for the body whatever its amplitude. They differ when
/// one amplitude peaks at a τ where the others are low.
pub fn c1_c2_peaks(grid: &Grid) -> (Check, Check) {
    if let Some(c) = needs_taus(grid, &[0.125, 0.5], 2) {
        return (c.clone(), c);
    }
    if degrees(grid) < 2 {
        let c = Check::untestable("needs a capacity task with ≥ 2 degrees");
        return (c.clone(), c);
    }
    let (t1, t2) = (
        grid.tau_index(0.125).expect("checked"),
        grid.tau_index(0.5).expect("checked"),
    );
    let verdict = |ok: bool, paper: &str| {
        if ok {
            "as the paper".to_string()
        } else {
            format!("paper: τ = {paper}")
        }
    };
    let cell = match (argmax(grid, |p| c(p, 1)), argmax(grid, |p| c(p, 2))) {
        (Some(p1), Some(p2)) => {
            let (ok1, ok2) = (p1.1 == t1, p2.1 == t2);
            Check::decided(
                ok1 && ok2,
                format!(
                    "highest C_1 = {:.3} at {} ({}); highest C_2 = {:.3} at {} ({})",
                    p1.2,
                    at(grid, p1.0, p1.1),
                    verdict(ok1, "0.125"),
                    p2.2,
                    at(grid, p2.0, p2.1),
                    verdict(ok2, "0.5"),
                ),
            )
        }
        _ => Check::untestable("no finite C_1 or C_2"),
    };
    let column = match (best_column(grid, 1), best_column(grid, 2)) {
        (Some((i1, v1)), Some((i2, v2))) => {
            let (ok1, ok2) = (i1 == t1, i2 == t2);
            Check::decided(
                ok1 && ok2,
                format!(
                    "highest C_1 averaged over A = {v1:.3} at τ = {} ({}); highest C_2 averaged over A = {v2:.3} at τ = {} ({})",
                    num(grid.taus[i1]),
                    verdict(ok1, "0.125"),
                    num(grid.taus[i2]),
                    verdict(ok2, "0.5"),
                ),
            )
        }
        _ => Check::untestable("no finite C_1 or C_2"),
    };
    (cell, column)
}

/// The τ index whose column has the highest average over A of mean C_n,
/// with that average (columns without a finite C_n are skipped).
fn best_column(grid: &Grid, n: usize) -> Option<(usize, f64)> {
    let mut best: Option<(usize, f64)> = None;
    for it in 0..grid.taus.len() {
        let v: Vec<f64> = (0..grid.amps.len())
            .filter_map(|ia| grid.get(ia, it))
            .map(|p| c(p, n))
            .filter(|x| x.is_finite())
            .collect();
        if v.is_empty() {
            continue;
        }
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        if best.is_none_or(|(_, b)| mean > b) {
            best = Some((it, mean));
        }
    }
    best
}

/// Cells of the region and outside it, or why the region cannot be judged.
fn region_check(grid: &Grid, need_outside: bool) -> Option<Check> {
    let (mut inside, mut outside) = (0, 0);
    for (ia, it, _) in grid.cells() {
        if in_region(grid, ia, it) {
            inside += 1;
        } else {
            outside += 1;
        }
    }
    if inside == 0 || (need_outside && outside == 0) {
        return Some(Check::untestable(format!(
            "needs cells with τ > 1 and A > 4{}; this run has A = {}, τ = {}",
            if need_outside {
                " and cells outside it to compare with"
            } else {
                ""
            },
            join(&grid.amps),
            join(&grid.taus)
        )));
    }
    None
}

fn join(v: &[f64]) -> String {
    if v.is_empty() {
        return "(none)".into();
    }
    v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(", ")
}

/// Finding 7: for most of n = 4..6 the C_n peak lies at τ > 1, A > 4.
pub fn high_degree_region(grid: &Grid) -> Check {
    let d = degrees(grid);
    if d < *HIGH.start() {
        return Check::untestable(format!(
            "needs a capacity task with ≥ 4 degrees; this run has {d}"
        ));
    }
    if let Some(c) = region_check(grid, true) {
        return c;
    }
    let mut parts = Vec::new();
    let mut hits = 0;
    for n in *HIGH.start()..=d.min(*HIGH.end()) {
        if let Some((ia, it, v)) = argmax(grid, |p| c(p, n)).filter(|x| x.2 > 0.0) {
            let inside = in_region(grid, ia, it);
            hits += usize::from(inside);
            parts.push(format!(
                "C_{n} = {v:.3} at {}{}",
                at(grid, ia, it),
                if inside { "" } else { " (outside)" }
            ));
        }
    }
    if parts.is_empty() {
        return Check::untestable("C_4..C_6 are zero or missing everywhere");
    }
    Check::decided(
        2 * hits > parts.len(),
        format!(
            "{hits} of {} peaks in τ > 1, A > 4 — {}",
            parts.len(),
            parts.join("; ")
        ),
    )
}

/// Finding 8: in the region, MF at d = 0 carries most of C_n for n = 4..6.
pub fn delay_zero_dominates(grid: &Grid) -> Check {
    let d = degrees(grid);
    if d < *HIGH.start() {
        return Check::untestable(format!(
            "needs a capacity task with ≥ 4 degrees; this run has {d}"
        ));
    }
    if let Some(c) = region_check(grid, false) {
        return c;
    }
    let region: Vec<&PointAgg> = grid
        .cells()
        .filter(|(ia, it, _)| in_region(grid, *ia, *it))
        .map(|(_, _, p)| p)
        .collect();
    if region.iter().any(|p| cap(p).is_some_and(|c| c.delays < 2)) {
        return Check::untestable("needs ≥ 2 delays in the MF profile");
    }
    let mut parts = Vec::new();
    let mut hits = 0;
    for n in *HIGH.start()..=d.min(*HIGH.end()) {
        let (mut mf0, mut total) = (0.0, 0.0);
        for p in &region {
            if let Some(cp) = cap(p) {
                let m0 = cp
                    .mf
                    .get(n - 1)
                    .and_then(|r| r.first())
                    .map_or(f64::NAN, |s| s.mean);
                let cn = c(p, n);
                if m0.is_finite() && cn.is_finite() {
                    mf0 += m0;
                    total += cn;
                }
            }
        }
        if total > 1e-9 {
            let share = mf0 / total;
            hits += usize::from(share > 0.5);
            parts.push(format!("n = {n}: MF_0/C_n = {share:.2}"));
        }
    }
    if parts.is_empty() {
        return Check::untestable("C_4..C_6 are zero in the region τ > 1, A > 4");
    }
    Check::decided(
        hits == parts.len(),
        format!(
            "over {} cell(s) with τ > 1, A > 4: {}",
            region.len(),
            parts.join("; ")
        ),
    )
}
