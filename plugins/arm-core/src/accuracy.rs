//! The accuracy metric of the arm's integrator, shared by the accuracy test
//! and the profiling example: per readout node, the RMS over the run of
//! (x − x_ref) divided by the standard deviation of x_ref (so the large mean
//! of a tip's z does not hide errors); the worst node counts.

/// Worst node of rms(x − x_ref) / std(x_ref); `x` and `reference` hold
/// `nodes` values per sample, sample-major.
pub fn worst_node_error(x: &[f64], reference: &[f64], nodes: usize) -> f64 {
    node_errors(x, reference, nodes)
        .into_iter()
        .fold(0.0, f64::max)
}

/// rms(x − x_ref) / std(x_ref) of every node, in node order (the metric
/// before the worst node is taken).
pub fn node_errors(x: &[f64], reference: &[f64], nodes: usize) -> Vec<f64> {
    let k = x.len() / nodes;
    let at = |v: &[f64], t: usize, j: usize| v[t * nodes + j];
    (0..nodes)
        .map(|j| {
            let mean: f64 = (0..k).map(|t| at(reference, t, j)).sum::<f64>() / k as f64;
            let num: f64 = (0..k)
                .map(|t| (at(x, t, j) - at(reference, t, j)).powi(2))
                .sum();
            let den: f64 = (0..k).map(|t| (at(reference, t, j) - mean).powi(2)).sum();
            (num / den).sqrt()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::worst_node_error;

    #[test]
    fn the_worst_node_is_found_and_scaled_by_its_spread() {
        // Node 0 swings ±1 with error 0.01; node 1 swings ±0.1 with error 0.005.
        let reference: Vec<f64> = (0..100)
            .flat_map(|t| {
                let s = if t % 2 == 0 { 1.0 } else { -1.0 };
                [s, 0.1 * s + 5.0]
            })
            .collect();
        let x: Vec<f64> = reference
            .iter()
            .enumerate()
            .map(|(i, r)| r + if i % 2 == 0 { 0.01 } else { 0.005 })
            .collect();
        let e = worst_node_error(&x, &reference, 2);
        assert!((e - 0.05).abs() < 1e-12, "{e}");
        assert_eq!(worst_node_error(&reference, &reference, 2), 0.0);
    }
}
