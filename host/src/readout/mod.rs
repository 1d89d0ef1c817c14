//! The linear readout: ridge regression from reservoir features (rows =
//! timesteps) to task targets, fitted on the training phase only, plus the
//! mean-only and input-only baselines that scores are compared against.

mod baseline;
mod cv;
mod error;
mod moments;
mod ridge;
mod spectral;
mod standardize;
mod svd;

#[cfg(test)]
pub(crate) mod test_rng;
#[cfg(test)]
mod tests;

pub use baseline::{fit_input_only, input_features, MeanOnly};
pub use cv::CvRule;
pub use error::RidgeError;
pub use ridge::{
    default_grid, log_grid, CvSummary, LambdaChoice, Ridge, RidgeOptions, Solver, CUT_BELOW_FLOOR,
    DEFAULT_FOLDS, DEFAULT_NOISE_FLOOR,
};
pub use standardize::Standardizer;
