//! Reference readouts that every reservoir score must be read against:
//! NMSE_paper looks small even for a useless readout, so reports put these
//! next to it.

use nalgebra::{DMatrix, DVector};

use super::error::RidgeError;
use super::ridge::{Ridge, RidgeOptions};

/// Predicts each target's training-phase mean, whatever the input: the
/// readout that knows nothing.
#[derive(Debug, Clone, PartialEq)]
pub struct MeanOnly {
    means: DVector<f64>,
}

impl MeanOnly {
    /// Learns the mean of every column of `y_train` (rows = timesteps).
    pub fn fit(y_train: &DMatrix<f64>) -> Result<Self, RidgeError> {
        if y_train.nrows() == 0 {
            return Err(RidgeError::TooFewRows { rows: 0, needed: 1 });
        }
        if y_train.ncols() == 0 {
            return Err(RidgeError::NoColumns);
        }
        if !y_train.iter().all(|v| v.is_finite()) {
            return Err(RidgeError::NonFinite("targets"));
        }
        Ok(Self {
            means: y_train.row_mean_tr(),
        })
    }

    /// The training mean of each target, repeated for `rows` rows.
    pub fn predict(&self, rows: usize) -> DMatrix<f64> {
        DMatrix::from_fn(rows, self.means.len(), |_, p| self.means[p])
    }

    /// Training mean of each target.
    pub fn means(&self) -> &DVector<f64> {
        &self.means
    }
}

/// The raw input sequence as a one-column feature matrix, for fitting and
/// applying the input-only readout.
pub fn input_features(u: &[f64]) -> DMatrix<f64> {
    DMatrix::from_column_slice(u.len(), 1, u)
}

/// The "no body" baseline: a ridge readout on the input u_k alone (plus the
/// unpenalized intercept). Predict with `ridge.predict(&input_features(u))`.
pub fn fit_input_only(
    u_train: &[f64],
    y_train: &DMatrix<f64>,
    options: &RidgeOptions,
) -> Result<Ridge, RidgeError> {
    Ridge::fit_with(&input_features(u_train), y_train, options)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mean_only_repeats_training_means() {
        let y = DMatrix::from_row_slice(2, 2, &[1.0, 10.0, 3.0, 20.0]);
        let baseline = MeanOnly::fit(&y).unwrap();
        let prediction = baseline.predict(3);
        assert_eq!(
            prediction,
            DMatrix::from_row_slice(3, 2, &[2.0, 15.0, 2.0, 15.0, 2.0, 15.0])
        );
    }

    #[test]
    fn input_only_recovers_an_affine_function_of_the_input() {
        let u: Vec<f64> = (0..50).map(|k| ((k * 37) % 50) as f64 / 50.0).collect();
        let y = DMatrix::from_fn(u.len(), 1, |k, _| 3.0 * u[k] - 1.0);
        let options = RidgeOptions {
            noise_floor: 0.0,
            ..RidgeOptions::new(crate::readout::LambdaChoice::Fixed(1e-12))
        };
        let ridge = fit_input_only(&u, &y, &options).unwrap();
        let prediction = ridge.predict(&input_features(&[0.0, 1.0])).unwrap();
        assert!((prediction[0] + 1.0).abs() < 1e-9 && (prediction[1] - 2.0).abs() < 1e-9);
    }
}
