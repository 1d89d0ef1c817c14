//! The search over basis functions, degree by degree: for each degree n the
//! delay window grows one largest delay D at a time (every term of degree n
//! whose largest delay is D), and stops after `patience` consecutive D
//! without a significant term or at the degree's window. Targets are built
//! and projected in blocks, so the projection Qᵀ Z is one matrix product.

use super::basis::{terms, Term};
use super::legendre::Table;
use super::nodes::Basis;
use super::result::{Ipc, StrongTerm};
use super::significance::{Estimate, Tester};
use super::spec::{IpcSpec, Threshold};
use nalgebra::DMatrix;
use physrc_prng::Xoshiro256StarStar;

/// Targets built and projected together.
const BLOCK: usize = 256;

/// One evaluated term that counted.
struct Hit {
    term: Term,
    estimate: Estimate,
}

/// Fill column `c` of `z` with the centred target of `term` over the rows
/// `first..first + z.nrows()`; returns |z̃|².
fn build(table: &Table, term: &Term, first: usize, z: &mut DMatrix<f64>, c: usize) -> f64 {
    let rows = z.nrows();
    // Columns are contiguous: work on the plain slice so the loops vectorize.
    let col = &mut z.as_mut_slice()[c * rows..(c + 1) * rows];
    let window =
        |f: &super::basis::Factor| &table.degree(f.degree)[first - f.delay..first - f.delay + rows];
    let (head, rest) = term.factors.split_first().expect("a term has a factor");
    col.copy_from_slice(window(head));
    for f in rest {
        for (v, x) in col.iter_mut().zip(window(f)) {
            *v *= x;
        }
    }
    let mean = col.iter().sum::<f64>() / rows as f64;
    let mut norm = 0.0;
    for v in col.iter_mut() {
        *v -= mean;
        norm += *v * *v;
    }
    norm
}

/// Plain Ĉ of `terms` built on `table` (no significance): for surrogates.
fn raw_capacities(basis: &Basis, table: &Table, terms: &[Term], first: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(terms.len());
    for chunk in terms.chunks(BLOCK) {
        let mut z = DMatrix::zeros(basis.rows(), chunk.len());
        let norms: Vec<f64> = chunk
            .iter()
            .enumerate()
            .map(|(c, t)| build(table, t, first, &mut z, c))
            .collect();
        let beta = &basis.qt * &z;
        for (c, zz) in norms.iter().enumerate() {
            out.push(ratio(beta.column(c).norm_squared(), *zz));
        }
    }
    out
}

fn ratio(explained: f64, total: f64) -> f64 {
    if total > 0.0 {
        (explained / total).clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// The surrogate threshold of each degree: `factor` × the largest Ĉ of
/// `count` targets of that degree built on a shuffled copy of the input
/// (so independent of the nodes), terms taken in search order.
fn surrogate_thresholds(spec: &IpcSpec, basis: &Basis, u: &[f64], first: usize) -> Vec<f64> {
    let mut rng = Xoshiro256StarStar::seed_from_u64(0x1bc_5eed);
    let mut shuffled = u.to_vec();
    for i in (1..shuffled.len()).rev() {
        let j = ((rng.next_f64() * (i + 1) as f64) as usize).min(i);
        shuffled.swap(i, j);
    }
    let table = Table::new(&shuffled, spec.max_degree);
    (1..=spec.max_degree)
        .map(|n| {
            let pool: Vec<Term> = (0..=spec.window(n)).flat_map(|d| terms(n, d)).collect();
            let picked: Vec<Term> = pool.iter().cycle().take(spec.surrogates).cloned().collect();
            let worst = raw_capacities(basis, &table, &picked, first)
                .into_iter()
                .fold(0.0, f64::max);
            spec.surrogate_factor * worst
        })
        .collect()
}

/// The capacity analysis of one trial: nodes row k was read after the
/// input u_k; rows `first..` are analysed (delays reach back before them).
/// The rank is cut at [`super::nodes::NOISE_FLOOR`].
pub fn analyse(spec: &IpcSpec, u: &[f64], nodes: &DMatrix<f64>, first: usize) -> Ipc {
    analyse_with_floor(spec, u, nodes, first, super::nodes::NOISE_FLOOR)
}

/// [`analyse`] with the rank cut at `floor` (an eigenvalue of the nodes'
/// correlation matrix), e.g. (s/σ_node)² for a declared sensor noise s.
pub fn analyse_with_floor(
    spec: &IpcSpec,
    u: &[f64],
    nodes: &DMatrix<f64>,
    first: usize,
    floor: f64,
) -> Ipc {
    let rows_total = nodes.nrows();
    assert!(u.len() == rows_total && first <= rows_total);
    let x = nodes.rows(first, rows_total - first).into_owned();
    let basis = Basis::with_floor(&x, floor);
    let rows = basis.rows();
    let table = Table::new(u, spec.max_degree);
    let mut tester = Tester::new(spec.threshold, &basis, spec.p_value);
    if spec.threshold == Threshold::Surrogate {
        tester.surrogate = surrogate_thresholds(spec, &basis, u, first);
    }

    let mut hits: Vec<Hit> = Vec::new();
    let mut by_degree_raw = vec![0.0; spec.max_degree];
    let mut single = vec![Vec::new(); spec.max_degree];
    let mut depth_reached = vec![0; spec.max_degree];
    let mut evaluated = 0;
    for n in 1..=spec.max_degree {
        // Delays cannot reach before the run's first step.
        let window = spec.window(n).min(first);
        let mut quiet = 0;
        for depth in 0..=window {
            depth_reached[n - 1] = depth;
            let candidates = terms(n, depth);
            let mut found = false;
            for chunk in candidates.chunks(BLOCK) {
                let mut z = DMatrix::zeros(rows, chunk.len());
                let norms: Vec<f64> = chunk
                    .iter()
                    .enumerate()
                    .map(|(c, t)| build(&table, t, first, &mut z, c))
                    .collect();
                let beta = &basis.qt * &z;
                let estimates: Vec<Estimate> = (0..chunk.len())
                    .map(|c| Estimate::new(ratio(beta.column(c).norm_squared(), norms[c])))
                    .collect();
                let significant = tester.significant(&basis, &z, &beta, &estimates, n);
                for (c, ((term, estimate), significant)) in
                    chunk.iter().zip(estimates).zip(significant).enumerate()
                {
                    evaluated += 1;
                    by_degree_raw[n - 1] += estimate.raw;
                    // The bias needs a residual (O(T·r)): only for the terms
                    // that are summed or listed.
                    let estimate = if significant || term.is_single_delay() {
                        estimate.debiased(&basis, &z, &beta, c, norms[c])
                    } else {
                        estimate
                    };
                    if term.is_single_delay() {
                        single[n - 1].push(estimate.adjusted);
                    }
                    if significant {
                        found = true;
                        hits.push(Hit {
                            term: term.clone(),
                            estimate,
                        });
                    }
                }
            }
            quiet = if found { 0 } else { quiet + 1 };
            if quiet >= spec.patience {
                break;
            }
        }
    }
    summarize(
        spec,
        &tester,
        &basis,
        x.ncols(),
        hits,
        by_degree_raw,
        single,
        depth_reached,
        evaluated,
    )
}

#[allow(clippy::too_many_arguments)]
fn summarize(
    spec: &IpcSpec,
    tester: &Tester,
    basis: &Basis,
    nodes: usize,
    mut hits: Vec<Hit>,
    by_degree_raw: Vec<f64>,
    single: Vec<Vec<f64>>,
    depth_reached: Vec<usize>,
    evaluated: usize,
) -> Ipc {
    let (rows, rank) = (basis.rows(), basis.rank());
    let t = rows as f64;
    let mut by_degree = vec![0.0; spec.max_degree];
    let mut by_depth = vec![0.0; depth_reached.iter().copied().max().unwrap_or(0) + 1];
    let (mut single_delay, mut variance) = (0.0, 0.0);
    for h in &hits {
        let c = h.estimate.adjusted;
        by_degree[h.term.degree() - 1] += c;
        by_depth[h.term.depth()] += c;
        if h.term.is_single_delay() {
            single_delay += c;
        }
        // Var(R²) ≈ 4c(1 − c)²/T, plus the noise floor 2r/T² of a null term.
        variance += 4.0 * c * (1.0 - c).powi(2) / t + 2.0 * rank as f64 / (t * t);
    }
    let total: f64 = by_degree.iter().sum();
    let false_positives = spec.p_value * evaluated as f64 * tester.quantile / t;
    hits.sort_by(|a, b| b.estimate.adjusted.total_cmp(&a.estimate.adjusted));
    let strongest = hits
        .iter()
        .take(spec.strongest)
        .map(|h| StrongTerm {
            label: h.term.label(),
            factors: h.term.factors.clone(),
            degree: h.term.degree(),
            capacity: h.estimate.adjusted,
            raw: h.estimate.raw,
        })
        .collect();
    Ipc {
        threshold: spec.threshold.name().into(),
        p_value: spec.p_value,
        rows,
        nodes,
        rank,
        total,
        // C_tot/r only where r does not hang on the floor's exact value.
        ratio: if rank > 0 && basis.rank_well_defined() {
            total / rank as f64
        } else {
            f64::NAN
        },
        rank_well_defined: basis.rank_well_defined(),
        rank_floor: basis.floor,
        rank_cut: basis.cut().to_vec(),
        noise: 2.0 * variance.sqrt() + false_positives,
        total_raw: by_degree_raw.iter().sum(),
        by_degree,
        by_degree_raw,
        by_depth,
        single_delay,
        single,
        functions_evaluated: evaluated,
        significant: hits.len(),
        depth_reached,
        surrogate_thresholds: tester.surrogate.clone(),
        strongest,
    }
}
