//! The ridge (L2) readout: standardized features, an unpenalized intercept,
//! and λ either fixed or chosen per target by cross-validation.
//!
//! Per target p the fit minimizes
//! (1/n) Σ_k (y_kp − b_p − z_kᵀ w_p)² + λ_p |w_p|²,
//! where z_k are the features standardized with training statistics and n is
//! the number of training rows. Because the standardized training columns
//! have zero mean, the optimal intercept is exactly the training mean of the
//! target and w_p solves (ZᵀZ/n + λ_p I) w_p = Zᵀ(y_p − ȳ_p)/n: centering
//! the targets is the same as an appended, unpenalized column of ones.
//! Dividing by n makes λ dimensionless (relative to unit feature variance)
//! and keeps its meaning between a CV fold and the full training set.
//!
//! The noise floor. A node read with noise of standard deviation δ (in
//! units of the node's own standard deviation) adds δ² to the diagonal of
//! the standardized Gram on average: noise *is* a ridge penalty of δ², and
//! directions of the nodes with eigenvalue below δ² carry less signal than
//! noise. Simulated nodes carry the integrator's error, about 10⁻⁴ of a
//! node's spread at the arm's default tolerance, so the readout's default
//! floor is λ ≥ 10⁻⁸ ([`DEFAULT_NOISE_FLOOR`]): cross-validation never goes
//! below it, and directions four decades under it are dropped. Without the
//! floor the validation curve is flat from 10⁻⁸ down to 10⁻¹⁴ and which λ
//! wins is decided by rounding, so two equally valid solvers (or two
//! integrator tolerances) picked different λ and moved C_2..C_4 by per
//! cent to tens of per cent (docs/architecture.md, "The readout").

use nalgebra::{DMatrix, DVector};

use super::cv::{self, CvRule};
use super::error::RidgeError;
use super::moments::RowSums;
use super::spectral::SpectralGram;
use super::standardize::Standardizer;
use super::svd::{self, SvdFit};

/// Default number of cross-validation folds.
pub const DEFAULT_FOLDS: usize = 5;

/// The default noise floor, relative to unit feature variance: node noise
/// of 10⁻⁴ of a node's standard deviation (see the module comment).
pub const DEFAULT_NOISE_FLOOR: f64 = 1e-8;

/// Directions of the standardized Gram with eigenvalue below the floor
/// times this are dropped from every fit.
pub const CUT_BELOW_FLOOR: f64 = 1e-4;

/// Below this (relative to unit feature variance) a ridge fit is least
/// squares to rounding: the lowest a floor of 0 lets the λ grid go.
const LAMBDA_LOWEST: f64 = 1e-14;

/// Which factorization solves the ridge problem.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Solver {
    /// One eigendecomposition of the Gram ZᵀZ/n shared by every λ, target
    /// and fold (fast; the default).
    #[default]
    Gram,
    /// A thin SVD of Z itself, and explicit refits per fold: an independent
    /// path for checking that the answer does not depend on the algebra.
    Svd,
}

/// Everything that decides a readout fit besides the data.
#[derive(Debug, Clone, PartialEq)]
pub struct RidgeOptions {
    pub lambda: LambdaChoice,
    /// λ never goes below this, and directions below it times
    /// [`CUT_BELOW_FLOOR`] are dropped (0: least squares allowed).
    pub noise_floor: f64,
    pub solver: Solver,
}

impl RidgeOptions {
    /// `lambda` with the default floor and solver.
    pub fn new(lambda: LambdaChoice) -> Self {
        Self {
            lambda,
            noise_floor: DEFAULT_NOISE_FLOOR,
            solver: Solver::default(),
        }
    }

    /// The eigenvalue cut of the standardized Gram.
    fn cut(&self) -> f64 {
        self.noise_floor * CUT_BELOW_FLOOR
    }
}

/// How the ridge penalty λ is set.
#[derive(Debug, Clone, PartialEq)]
pub enum LambdaChoice {
    /// The same λ for every target.
    Fixed(f64),
    /// Per target, the λ in `grid` that `rule` picks from the validation
    /// errors over `folds` contiguous blocks of the training rows.
    Auto {
        grid: Vec<f64>,
        folds: usize,
        rule: CvRule,
    },
}

impl LambdaChoice {
    /// Cross-validation with [`DEFAULT_FOLDS`] folds over [`default_grid`],
    /// least validation error.
    pub fn auto() -> Self {
        Self::Auto {
            grid: default_grid(),
            folds: DEFAULT_FOLDS,
            rule: CvRule::default(),
        }
    }
}

impl Default for LambdaChoice {
    fn default() -> Self {
        Self::auto()
    }
}

/// 20 values log-spaced from 1e-8 (the default noise floor) to 1e3
/// (practically the mean only): standardized features make the Gram ZᵀZ/n
/// have unit diagonal, so its eigenvalues lie in [0, F]. Cross-validation
/// extends it past an edge that a target's choice hits (see
/// `cv::cross_validate_widening`).
pub fn default_grid() -> Vec<f64> {
    log_grid(1e-8, 1e3, 20)
}

/// `count` values from `low` to `high` inclusive, evenly spaced in log10.
///
/// # Panics
/// If `low` or `high` is not positive, or `count` is 0.
pub fn log_grid(low: f64, high: f64, count: usize) -> Vec<f64> {
    assert!(low > 0.0 && high > 0.0 && count > 0, "bad log grid");
    if count == 1 {
        return vec![low];
    }
    let (a, b) = (low.log10(), high.log10());
    let step = (b - a) / (count - 1) as f64;
    (0..count)
        .map(|i| 10f64.powf(a + step * i as f64))
        .collect()
}

/// What cross-validation saw, kept for diagnostics (e.g. a λ at the grid edge).
#[derive(Debug, Clone, PartialEq)]
pub struct CvSummary {
    /// The λ values tried.
    pub grid: Vec<f64>,
    /// Number of contiguous folds.
    pub folds: usize,
    /// Mean squared validation error, `grid.len()` × targets, pooled over
    /// all training rows (each is validated once).
    pub mse: DMatrix<f64>,
}

/// A fitted linear readout from features to targets.
#[derive(Debug, Clone)]
pub struct Ridge {
    standardizer: Standardizer,
    weights: DMatrix<f64>,
    intercepts: DVector<f64>,
    lambdas: Vec<f64>,
    cv: Option<CvSummary>,
}

impl Ridge {
    /// Fits every column of `y_train` on `x_train` (rows = timesteps of the
    /// training phase; both must be finite and have the same rows).
    ///
    /// All targets share one eigendecomposition of the standardized Gram
    /// matrix (and, with [`LambdaChoice::Auto`], one per fold), so the cost
    /// grows only mildly with the number of targets and λ values.
    pub fn fit(
        x_train: &DMatrix<f64>,
        y_train: &DMatrix<f64>,
        lambda: LambdaChoice,
    ) -> Result<Self, RidgeError> {
        Self::fit_with(x_train, y_train, &RidgeOptions::new(lambda))
    }

    /// [`Self::fit`] with an explicit noise floor and solver.
    pub fn fit_with(
        x_train: &DMatrix<f64>,
        y_train: &DMatrix<f64>,
        options: &RidgeOptions,
    ) -> Result<Self, RidgeError> {
        check_training_data(x_train, y_train)?;
        check_lambda_choice(&options.lambda, x_train.nrows())?;
        if !(options.noise_floor.is_finite() && options.noise_floor >= 0.0) {
            return Err(RidgeError::InvalidLambda(options.noise_floor));
        }
        let cut = options.cut();
        let floor = options.noise_floor.max(LAMBDA_LOWEST);
        let rows = x_train.nrows();
        let standardizer = Standardizer::fit(x_train);
        let z = standardizer.transform(x_train);
        let intercepts = y_train.row_mean_tr();
        let mut y_centered = y_train.clone();
        for (mut column, &mean) in y_centered.column_iter_mut().zip(intercepts.iter()) {
            column.add_scalar_mut(-mean);
        }

        let (lambdas, cv) = match &options.lambda {
            LambdaChoice::Fixed(lambda) => (vec![*lambda; y_train.ncols()], None),
            LambdaChoice::Auto { grid, folds, rule } => {
                // The grid starts at the floor: values under it are noise fits.
                let mut grid: Vec<f64> = grid.iter().copied().filter(|&l| l >= floor).collect();
                if grid.is_empty() {
                    grid.push(floor);
                }
                let ranges = cv::contiguous_blocks(rows, *folds);
                let (grid, errors) = match options.solver {
                    Solver::Gram => {
                        let blocks: Vec<RowSums> = ranges
                            .iter()
                            .map(|block| RowSums::over(&z, &y_centered, block.clone()))
                            .collect();
                        let total = RowSums::total(&blocks);
                        let score = |g: &[f64]| cv::cross_validate(&blocks, &total, g, cut);
                        cv::cross_validate_widening(&score, grid, floor, *rule)
                    }
                    Solver::Svd => {
                        let score = |g: &[f64]| {
                            svd::cross_validate(
                                &z,
                                &y_centered,
                                &ranges,
                                g,
                                cut,
                                cv::FOLD_CONSTANT_VARIANCE,
                            )
                        };
                        cv::cross_validate_widening(&score, grid, floor, *rule)
                    }
                };
                let lambdas = errors.best_lambdas(&grid, *rule);
                let mse = errors.mse(rows);
                (
                    lambdas,
                    Some(CvSummary {
                        grid,
                        folds: *folds,
                        mse,
                    }),
                )
            }
        };

        let mut weights = match options.solver {
            Solver::Gram => {
                // Z has zero column means (to rounding): these are the
                // centered moments.
                let total = RowSums::over(&z, &y_centered, 0..rows);
                let n = rows as f64;
                let spectral = SpectralGram::new(&total.zz / n, cut);
                spectral.solve(&spectral.rotate(&(&total.zy / n)), &lambdas)
            }
            Solver::Svd => {
                let fit = SvdFit::new(z.clone(), cut);
                fit.solve(&fit.rotate(&y_centered), &lambdas)
            }
        };
        // The exact solution already gives these zero weight; make it exact
        // so eval-phase changes in a train-constant feature cannot leak in.
        for (j, &constant) in standardizer.constant_columns().iter().enumerate() {
            if constant {
                weights.row_mut(j).fill(0.0);
            }
        }
        Ok(Self {
            standardizer,
            weights,
            intercepts,
            lambdas,
            cv,
        })
    }

    /// Predicts every target for each row of `x`, standardizing `x` with the
    /// training statistics.
    pub fn predict(&self, x: &DMatrix<f64>) -> Result<DMatrix<f64>, RidgeError> {
        if x.ncols() != self.n_features() {
            return Err(RidgeError::FeatureCountMismatch {
                fitted: self.n_features(),
                given: x.ncols(),
            });
        }
        let mut y = self.standardizer.transform(x) * &self.weights;
        for (mut column, &intercept) in y.column_iter_mut().zip(self.intercepts.iter()) {
            column.add_scalar_mut(intercept);
        }
        Ok(y)
    }

    /// The λ used for each target.
    pub fn lambdas(&self) -> &[f64] {
        &self.lambdas
    }

    /// Weights on the standardized features, features × targets.
    pub fn weights(&self) -> &DMatrix<f64> {
        &self.weights
    }

    /// Intercept of each target (its training mean).
    pub fn intercepts(&self) -> &DVector<f64> {
        &self.intercepts
    }

    /// The training-phase standardization applied to features.
    pub fn standardizer(&self) -> &Standardizer {
        &self.standardizer
    }

    /// Cross-validation diagnostics, if λ was chosen automatically.
    pub fn cv_summary(&self) -> Option<&CvSummary> {
        self.cv.as_ref()
    }

    /// Number of feature columns the readout expects.
    pub fn n_features(&self) -> usize {
        self.weights.nrows()
    }

    /// Number of targets the readout predicts.
    pub fn n_targets(&self) -> usize {
        self.weights.ncols()
    }
}

fn check_training_data(x: &DMatrix<f64>, y: &DMatrix<f64>) -> Result<(), RidgeError> {
    if x.nrows() != y.nrows() {
        return Err(RidgeError::RowMismatch {
            features: x.nrows(),
            targets: y.nrows(),
        });
    }
    if x.ncols() == 0 || y.ncols() == 0 {
        return Err(RidgeError::NoColumns);
    }
    if x.nrows() < 2 {
        return Err(RidgeError::TooFewRows {
            rows: x.nrows(),
            needed: 2,
        });
    }
    if !x.iter().all(|v| v.is_finite()) {
        return Err(RidgeError::NonFinite("features"));
    }
    if !y.iter().all(|v| v.is_finite()) {
        return Err(RidgeError::NonFinite("targets"));
    }
    Ok(())
}

fn check_lambda_choice(choice: &LambdaChoice, rows: usize) -> Result<(), RidgeError> {
    let check = |lambda: f64| {
        if lambda.is_finite() && lambda >= 0.0 {
            Ok(())
        } else {
            Err(RidgeError::InvalidLambda(lambda))
        }
    };
    match choice {
        LambdaChoice::Fixed(lambda) => check(*lambda),
        LambdaChoice::Auto { grid, folds, .. } => {
            if grid.is_empty() {
                return Err(RidgeError::EmptyGrid);
            }
            grid.iter().try_for_each(|&lambda| check(lambda))?;
            if *folds < 2 {
                return Err(RidgeError::InvalidFolds(*folds));
            }
            if rows < *folds {
                return Err(RidgeError::TooFewRows {
                    rows,
                    needed: *folds,
                });
            }
            Ok(())
        }
    }
}
