//! The basis functions: products ∏_d P̃_{n_d}(s_{k−d}) over a set of
//! delays, enumerated by total degree n = Σ n_d and by their largest delay
//! (the search extends the delay window one largest delay at a time).

use serde::{Deserialize, Serialize};

/// One factor P̃_degree(s_{k−delay}).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Factor {
    pub delay: usize,
    pub degree: usize,
}

/// A basis function: factors with distinct delays, in increasing delay.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Term {
    pub factors: Vec<Factor>,
}

impl Term {
    pub fn degree(&self) -> usize {
        self.factors.iter().map(|f| f.degree).sum()
    }

    /// The largest delay: the memory depth this function needs.
    pub fn depth(&self) -> usize {
        self.factors.last().map_or(0, |f| f.delay)
    }

    /// One factor: the kind of target the `legendre` task measures.
    pub fn is_single_delay(&self) -> bool {
        self.factors.len() == 1
    }

    /// e.g. `P1(k-1)·P2(k-3)`.
    pub fn label(&self) -> String {
        self.factors
            .iter()
            .map(|f| format!("P{}(k-{})", f.degree, f.delay))
            .collect::<Vec<_>>()
            .join("·")
    }
}

/// Every term of total degree `degree` whose largest delay is exactly
/// `depth`, in a fixed order: the degree at `depth` descending, then the
/// rest (over delays below `depth`) in lexicographic order of its factors.
pub fn terms(degree: usize, depth: usize) -> Vec<Term> {
    let mut out = Vec::new();
    for top in (1..=degree).rev() {
        let mut below = Vec::new();
        spread(degree - top, depth, &mut below, &mut |factors| {
            let mut factors = factors.to_vec();
            factors.push(Factor {
                delay: depth,
                degree: top,
            });
            out.push(Term { factors });
        });
    }
    out
}

/// Call `emit` with every way to place `remaining` degrees on distinct
/// delays below `limit`, each factor at a larger delay than those in
/// `chosen`.
fn spread(
    remaining: usize,
    limit: usize,
    chosen: &mut Vec<Factor>,
    emit: &mut dyn FnMut(&[Factor]),
) {
    if remaining == 0 {
        emit(chosen);
        return;
    }
    let start = chosen.last().map_or(0, |f| f.delay + 1);
    for delay in start..limit {
        for degree in (1..=remaining).rev() {
            chosen.push(Factor { delay, degree });
            spread(remaining - degree, limit, chosen, emit);
            chosen.pop();
        }
    }
}

/// How many terms of degree `degree` have their largest delay ≤ `window`
/// (for cost estimates): the number of multisets of size `degree` over
/// `window + 1` delays.
pub fn count_up_to(degree: usize, window: usize) -> f64 {
    // C(window + degree, degree)
    (1..=degree).fold(1.0, |c, i| c * (window + i) as f64 / i as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn enumeration_is_complete_and_unique() {
        for degree in 1..=5 {
            let mut all = Vec::new();
            for depth in 0..=6 {
                let ts = terms(degree, depth);
                for t in &ts {
                    assert_eq!(t.degree(), degree);
                    assert_eq!(t.depth(), depth);
                    assert!(t.factors.windows(2).all(|w| w[0].delay < w[1].delay));
                }
                all.extend(ts);
            }
            // Multisets of `degree` delays from 7: each appears once.
            assert_eq!(all.len() as f64, count_up_to(degree, 6), "degree {degree}");
            let mut labels: Vec<String> = all.iter().map(Term::label).collect();
            labels.sort();
            labels.dedup();
            assert_eq!(labels.len(), all.len());
        }
        assert_eq!(
            terms(2, 1).iter().map(Term::label).collect::<Vec<_>>(),
            ["P2(k-1)", "P1(k-0)·P1(k-1)"]
        );
    }
}
