//! Checks of the ridge readout against direct solves and brute-force
//! cross-validation.

use nalgebra::{DMatrix, DVector};

use super::test_rng::TestRng;
use super::*;

/// Features with very different offsets and scales, one constant column and
/// one column constant over the first 4 of 5 folds (so over the training
/// rows of the last fold).
fn awkward_features(rng: &mut TestRng, rows: usize) -> DMatrix<f64> {
    let mut x = rng.normal_matrix(rows, 6);
    for (j, (offset, scale)) in [(0.0, 1.0), (500.0, 1e-3), (-3.0, 40.0), (1e-6, 1e-6)]
        .into_iter()
        .enumerate()
    {
        x.column_mut(j).apply(|v| *v = offset + scale * *v);
    }
    x.column_mut(4).fill(7.25);
    for k in 0..rows - rows / 5 {
        x[(k, 5)] = -1.5;
    }
    x
}

/// Targets linear in the features plus noise of various sizes.
fn noisy_linear_targets(rng: &mut TestRng, x: &DMatrix<f64>, noise: &[f64]) -> DMatrix<f64> {
    let z = Standardizer::fit(x).transform(x);
    let beta = rng.normal_matrix(x.ncols(), noise.len());
    let mut y = z * beta;
    for (mut column, &sigma) in y.column_iter_mut().zip(noise) {
        column.apply(|v| *v += 2.0 + sigma * rng.normal());
    }
    y
}

fn centered(y: &DMatrix<f64>) -> DMatrix<f64> {
    let mut y = y.clone();
    for mut column in y.column_iter_mut() {
        let mean = column.mean();
        column.add_scalar_mut(-mean);
    }
    y
}

/// w from (ZᵀZ + nλI) w = Zᵀ(y − ȳ), the normal equations of ridge.rs's objective.
fn direct_weights(z: &DMatrix<f64>, y_centered: &DVector<f64>, lambda: f64) -> DVector<f64> {
    let n = z.nrows() as f64;
    let lhs = z.transpose() * z + DMatrix::identity(z.ncols(), z.ncols()) * (n * lambda);
    lhs.lu().solve(&(z.transpose() * y_centered)).unwrap()
}

fn relative_difference(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).amax() / b.amax()
}

#[test]
fn weights_equal_direct_normal_equations_solve() {
    let mut rng = TestRng::new(1);
    let x = awkward_features(&mut rng, 300);
    let y = noisy_linear_targets(&mut rng, &x, &[0.0, 0.1, 3.0]);
    let lambda = 0.05;
    let ridge = Ridge::fit(&x, &y, LambdaChoice::Fixed(lambda)).unwrap();

    let z = Standardizer::fit(&x).transform(&x);
    let y_centered = centered(&y);
    let direct = DMatrix::from_columns(
        &(0..y.ncols())
            .map(|p| direct_weights(&z, &y_centered.column(p).into(), lambda))
            .collect::<Vec<_>>(),
    );
    assert!(relative_difference(ridge.weights(), &direct) < 1e-9);
    assert_eq!(ridge.lambdas(), &[lambda; 3]);
}

#[test]
fn intercept_is_an_unpenalized_column_of_ones() {
    let mut rng = TestRng::new(2);
    let x = awkward_features(&mut rng, 200);
    let y = noisy_linear_targets(&mut rng, &x, &[0.5]);
    for lambda in [1e-3, 1.0, 1e6] {
        let ridge = Ridge::fit(&x, &y, LambdaChoice::Fixed(lambda)).unwrap();

        // [Z 1] with penalty nλ on every weight but none on the intercept.
        let z = Standardizer::fit(&x).transform(&x);
        let (n, f) = (z.nrows(), z.ncols());
        let design = z.insert_column(f, 1.0);
        let mut penalty = DMatrix::identity(f + 1, f + 1) * (n as f64 * lambda);
        penalty[(f, f)] = 0.0;
        let lhs = design.transpose() * &design + penalty;
        let solution = lhs.lu().solve(&(design.transpose() * &y)).unwrap();

        let weights = solution.rows(0, f).into_owned();
        assert!(relative_difference(ridge.weights(), &weights) < 1e-9);
        assert!((ridge.intercepts()[0] - solution[(f, 0)]).abs() < 1e-9 * solution[(f, 0)].abs());
    }
}

#[test]
fn auto_weights_equal_direct_solve_with_each_reported_lambda() {
    let mut rng = TestRng::new(3);
    let x = awkward_features(&mut rng, 400);
    let y = noisy_linear_targets(&mut rng, &x, &[0.0, 0.3, 1.0, 30.0]);
    let ridge = Ridge::fit(&x, &y, LambdaChoice::auto()).unwrap();

    let z = Standardizer::fit(&x).transform(&x);
    let y_centered = centered(&y);
    for (p, &lambda) in ridge.lambdas().iter().enumerate() {
        let direct = direct_weights(&z, &y_centered.column(p).into(), lambda);
        let fitted = ridge.weights().column(p).into_owned();
        assert!(
            (fitted - &direct).amax() < 1e-9 * direct.amax(),
            "target {p}"
        );
    }
}

#[test]
fn cv_errors_match_brute_force_refits_per_fold() {
    let mut rng = TestRng::new(4);
    let rows = 203; // not a multiple of the fold count
    let x = awkward_features(&mut rng, rows);
    let y = noisy_linear_targets(&mut rng, &x, &[0.0, 0.2, 5.0]);
    let grid = vec![1e-6, 1e-2, 1.0, 50.0];
    let folds = 5;
    // Floor 0: the widening is free to go below the given grid.
    let options = RidgeOptions {
        noise_floor: 0.0,
        ..RidgeOptions::new(LambdaChoice::Auto {
            grid: grid.clone(),
            folds,
            rule: CvRule::Minimum,
        })
    };
    let ridge = Ridge::fit_with(&x, &y, &options).unwrap();
    let summary = ridge.cv_summary().unwrap();
    // The noise-free target's best λ is at the lower edge: the grid was
    // extended below it, and the given values are scored as given.
    assert!(summary.grid.len() > grid.len());
    let given = summary.grid.iter().position(|&l| l == grid[0]).unwrap();
    assert_eq!(&summary.grid[given..given + grid.len()], &grid[..]);
    let grid = summary.grid.clone();

    // Refit on each fold's training rows from scratch and score its block.
    let mut sse = DMatrix::zeros(grid.len(), y.ncols());
    let (base, extra) = (rows / folds, rows % folds);
    let mut start = 0;
    for b in 0..folds {
        let len = base + usize::from(b < extra);
        let train: Vec<usize> = (0..rows)
            .filter(|k| !(start..start + len).contains(k))
            .collect();
        let x_train = x.select_rows(train.iter());
        let y_train = y.select_rows(train.iter());
        let x_val = x.rows(start, len).into_owned();
        let y_val = y.rows(start, len).into_owned();
        for (g, &lambda) in grid.iter().enumerate() {
            let fixed = RidgeOptions {
                noise_floor: 0.0,
                ..RidgeOptions::new(LambdaChoice::Fixed(lambda))
            };
            let fold = Ridge::fit_with(&x_train, &y_train, &fixed).unwrap();
            let residual = fold.predict(&x_val).unwrap() - &y_val;
            for p in 0..y.ncols() {
                sse[(g, p)] += residual.column(p).norm_squared();
            }
        }
        start += len;
    }
    let brute_force_mse = sse / rows as f64;
    assert!(relative_difference(&summary.mse, &brute_force_mse) < 1e-8);
    assert_eq!(summary.grid, grid);
}

#[test]
fn cv_picks_small_lambda_for_noiseless_target_and_large_for_pure_noise() {
    let mut rng = TestRng::new(5);
    let x = rng.normal_matrix(1000, 10);
    let exact = &x * rng.normal_matrix(10, 1);
    let noise = rng.normal_matrix(1000, 1);
    let y = DMatrix::from_columns(&[exact.column(0), noise.column(0)]);
    let ridge = Ridge::fit(&x, &y, LambdaChoice::auto()).unwrap();
    let lambdas = ridge.lambdas();
    assert!(
        lambdas[0] <= 1e-5,
        "noiseless target got λ = {}",
        lambdas[0]
    );
    assert!(
        lambdas[1] >= 10.0,
        "pure-noise target got λ = {}",
        lambdas[1]
    );
}

#[test]
fn standardization_uses_training_statistics_only() {
    let mut rng = TestRng::new(6);
    let x_train = rng.normal_matrix(150, 3);
    let y_train = noisy_linear_targets(&mut rng, &x_train, &[0.1, 0.1]);
    // The eval phase has other statistics; standardizing it with its own
    // would map it back onto x_train exactly.
    let x_eval = x_train.map(|v| 100.0 + 5.0 * v);
    let ridge = Ridge::fit(&x_train, &y_train, LambdaChoice::Fixed(0.01)).unwrap();

    let n = x_train.nrows() as f64;
    let mut by_hand = x_eval.clone();
    for j in 0..3 {
        let mean = x_train.column(j).sum() / n;
        let std = (x_train.column(j).map(|v| (v - mean).powi(2)).sum() / n).sqrt();
        assert!((ridge.standardizer().mean()[j] - mean).abs() < 1e-14);
        by_hand.column_mut(j).apply(|v| *v = (*v - mean) / std);
    }
    let mut expected = by_hand * ridge.weights();
    for (mut column, &b) in expected.column_iter_mut().zip(ridge.intercepts().iter()) {
        column.add_scalar_mut(b);
    }
    let predicted = ridge.predict(&x_eval).unwrap();
    assert!(relative_difference(&predicted, &expected) < 1e-12);
    let train_predicted = ridge.predict(&x_train).unwrap();
    assert!((&predicted - train_predicted).amax() > 1.0);
}

#[test]
fn train_constant_feature_gets_zero_weight_and_cannot_leak() {
    let mut rng = TestRng::new(7);
    let x = awkward_features(&mut rng, 100);
    let y = noisy_linear_targets(&mut rng, &x, &[0.2]);
    let ridge = Ridge::fit(&x, &y, LambdaChoice::auto()).unwrap();
    assert_eq!(ridge.weights()[(4, 0)], 0.0);
    let mut shifted = x.clone();
    shifted.column_mut(4).add_scalar_mut(1e6);
    assert_eq!(ridge.predict(&shifted).unwrap(), ridge.predict(&x).unwrap());
}

#[test]
fn fit_is_deterministic() {
    let mut rng = TestRng::new(8);
    let x = awkward_features(&mut rng, 250);
    let y = noisy_linear_targets(&mut rng, &x, &[0.0, 1.0, 10.0]);
    let first = Ridge::fit(&x, &y, LambdaChoice::auto()).unwrap();
    let second = Ridge::fit(&x, &y, LambdaChoice::auto()).unwrap();
    assert_eq!(first.weights(), second.weights());
    assert_eq!(first.lambdas(), second.lambdas());
    assert_eq!(first.cv_summary(), second.cv_summary());
}

#[test]
fn rejects_unusable_inputs() {
    let x = DMatrix::from_element(4, 2, 1.0);
    let y = DMatrix::from_element(4, 1, 1.0);
    let fit = |x: &DMatrix<f64>, y: &DMatrix<f64>, lambda| Ridge::fit(x, y, lambda).unwrap_err();
    let auto = |grid: Vec<f64>, folds| LambdaChoice::Auto {
        grid,
        folds,
        rule: CvRule::Minimum,
    };
    assert!(matches!(
        fit(&x, &DMatrix::zeros(3, 1), LambdaChoice::Fixed(1.0)),
        RidgeError::RowMismatch { .. }
    ));
    let mut x_nan = x.clone();
    x_nan[(2, 1)] = f64::NAN;
    assert_eq!(
        fit(&x_nan, &y, LambdaChoice::Fixed(1.0)),
        RidgeError::NonFinite("features")
    );
    assert_eq!(
        fit(&x, &y, LambdaChoice::Fixed(-1.0)),
        RidgeError::InvalidLambda(-1.0)
    );
    assert_eq!(fit(&x, &y, auto(vec![], 2)), RidgeError::EmptyGrid);
    assert_eq!(fit(&x, &y, auto(vec![1.0], 1)), RidgeError::InvalidFolds(1));
    assert_eq!(
        fit(&x, &y, auto(vec![1.0], 5)),
        RidgeError::TooFewRows { rows: 4, needed: 5 }
    );
    let ridge = Ridge::fit(&x, &y, LambdaChoice::Fixed(1.0)).unwrap();
    assert!(matches!(
        ridge.predict(&DMatrix::zeros(1, 3)),
        Err(RidgeError::FeatureCountMismatch {
            fitted: 2,
            given: 3
        })
    ));
}

#[test]
fn log_grid_spans_its_endpoints() {
    let grid = default_grid();
    assert_eq!(grid.len(), 20);
    assert!((grid[0] - 1e-8).abs() < 1e-22 && (grid[19] - 1e3).abs() < 1e-9);
    assert!(grid.windows(2).all(|pair| pair[1] > pair[0]));
}

#[test]
fn a_choice_at_an_edge_of_the_grid_widens_it() {
    let mut rng = TestRng::new(21);
    let x = rng.normal_matrix(400, 5);
    // Noise-free and linear: every smaller λ validates better, down to the floor.
    // Pure noise: every larger λ validates better, up to the ceiling.
    let exact = noisy_linear_targets(&mut rng, &x, &[0.0]);
    let mut y = DMatrix::zeros(400, 2);
    y.column_mut(0).copy_from(&exact.column(0));
    y.column_mut(1)
        .copy_from(&DVector::from_fn(400, |_, _| rng.normal()));
    let grid = log_grid(1e-4, 1e-2, 3);
    let auto = |grid: Vec<f64>| LambdaChoice::Auto {
        grid,
        folds: 5,
        rule: CvRule::Minimum,
    };
    // The default floor stops the widening at 1e-8 exactly ...
    let floored = Ridge::fit(&x, &y, auto(grid.clone())).unwrap();
    let floored_grid = &floored.cv_summary().unwrap().grid;
    assert!(
        (floored_grid[0] / DEFAULT_NOISE_FLOOR - 1.0).abs() < 1e-9,
        "{floored_grid:?}"
    );
    assert_eq!(floored.lambdas()[0], floored_grid[0]);
    // ... and a floor of 0 lets it go down to least squares.
    let options = RidgeOptions {
        noise_floor: 0.0,
        ..RidgeOptions::new(auto(grid))
    };
    let fit = Ridge::fit_with(&x, &y, &options).unwrap();
    let cv = fit.cv_summary().unwrap();
    assert!(cv.grid.windows(2).all(|w| w[0] < w[1]), "{:?}", cv.grid);
    assert!(
        fit.lambdas()[0] < 1e-4,
        "{:?} over {:?}",
        fit.lambdas(),
        cv.grid
    );
    assert!(cv.grid[0] < 1e-13, "{:?}", cv.grid);
    assert!(
        fit.lambdas()[1] > 1e-2,
        "{:?} over {:?}",
        fit.lambdas(),
        cv.grid
    );
    assert_eq!(cv.mse.nrows(), cv.grid.len());
    // The widened grid's scores are those of scoring it whole at once.
    let whole = Ridge::fit_with(
        &x,
        &y,
        &RidgeOptions {
            noise_floor: 0.0,
            ..RidgeOptions::new(auto(cv.grid.clone()))
        },
    )
    .unwrap();
    assert_eq!(whole.lambdas(), fit.lambdas());
}
