//! Why a readout could not be fitted or applied.

use std::fmt;

/// An input the readout cannot work with.
#[derive(Debug, Clone, PartialEq)]
pub enum RidgeError {
    /// Features and targets have different numbers of rows.
    RowMismatch { features: usize, targets: usize },
    /// Too few training rows for the requested fit.
    TooFewRows { rows: usize, needed: usize },
    /// The feature or target matrix has no columns.
    NoColumns,
    /// `predict` was given a different number of features than `fit`.
    FeatureCountMismatch { fitted: usize, given: usize },
    /// A NaN or infinity in the named input.
    NonFinite(&'static str),
    /// λ must be finite and non-negative.
    InvalidLambda(f64),
    /// Automatic λ needs a non-empty grid.
    EmptyGrid,
    /// Cross-validation needs at least 2 folds.
    InvalidFolds(usize),
}

impl fmt::Display for RidgeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::RowMismatch { features, targets } => {
                write!(f, "{features} feature rows but {targets} target rows")
            }
            Self::TooFewRows { rows, needed } => {
                write!(f, "{rows} training rows, at least {needed} needed")
            }
            Self::NoColumns => write!(f, "features and targets need at least one column"),
            Self::FeatureCountMismatch { fitted, given } => {
                write!(f, "readout fitted on {fitted} features, given {given}")
            }
            Self::NonFinite(what) => write!(f, "{what} contain NaN or infinity"),
            Self::InvalidLambda(lambda) => {
                write!(f, "ridge penalty {lambda} is not finite and non-negative")
            }
            Self::EmptyGrid => write!(f, "automatic ridge penalty needs a non-empty grid"),
            Self::InvalidFolds(folds) => {
                write!(f, "cross-validation needs at least 2 folds, got {folds}")
            }
        }
    }
}

impl std::error::Error for RidgeError {}
