//! Saved readouts (`[dump] readouts = true`): a trial's trained ridge
//! readout as JSON in `<out>/readouts/`, and applying one to new node data
//! (`physrc predict`). The format is documented in docs/recordings.md, "Saved readouts":
//! y_p = intercept_p + Σ_f (x_f − mean_f) / scale_f · weights_f,p, every
//! number written with its shortest exact decimal, so a reader gets the
//! fitted readout bit for bit.

use crate::experiment::Layout;
use crate::readout::Ridge;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The `format` field of a saved readout.
pub const FORMAT: &str = "physrc-readout/1";

#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SavedReadout {
    pub format: String,
    pub scenario: String,
    pub point_label: String,
    pub trial: u32,
    /// The nodes as the scenario named them (model outputs or recording columns).
    pub node_names: Vec<String>,
    /// S: samples (rows of a recording) per step of every node.
    pub samples_per_step: usize,
    /// One name per feature column: the node samples, sample-major, as a
    /// dump's columns are named.
    pub features: Vec<String>,
    /// One name per target, as in the trial record.
    pub targets: Vec<String>,
    /// Training mean of each feature.
    pub mean: Vec<f64>,
    /// Training standard deviation of each feature (1 for a constant one).
    pub scale: Vec<f64>,
    /// features × targets, on the standardized features.
    pub weights: Vec<Vec<f64>>,
    /// Per target (its training mean).
    pub intercept: Vec<f64>,
    /// The ridge penalty λ of each target.
    pub lambda: Vec<f64>,
}

impl SavedReadout {
    pub fn new(
        scenario: &str,
        point_label: &str,
        trial: u32,
        layout: Layout,
        ridge: &Ridge,
    ) -> SavedReadout {
        let samples = layout.spec.timing.samples_per_step as usize;
        let w = ridge.weights();
        SavedReadout {
            format: FORMAT.into(),
            scenario: scenario.into(),
            point_label: point_label.into(),
            trial,
            node_names: layout.node_names.to_vec(),
            samples_per_step: samples,
            features: crate::run::dump::feature_names(layout.node_names, samples),
            targets: layout.target_names(),
            mean: ridge.standardizer().mean().iter().copied().collect(),
            scale: ridge.standardizer().scale().iter().copied().collect(),
            weights: (0..w.nrows())
                .map(|f| w.row(f).iter().copied().collect())
                .collect(),
            intercept: ridge.intercepts().iter().copied().collect(),
            lambda: ridge.lambdas().to_vec(),
        }
    }

    /// Reads and checks a saved readout.
    pub fn load(path: &Path) -> anyhow::Result<SavedReadout> {
        let text = crate::files::read_regular_text(path, crate::files::MAX_DATA_BYTES)
            .map_err(|e| anyhow::anyhow!("{}: cannot read the readout: {e}", path.display()))?;
        let saved: SavedReadout = serde_json::from_str(&text)
            .map_err(|e| anyhow::anyhow!("{}: not a saved readout: {e}", path.display()))?;
        let bad = |key: &str, reason: String| {
            Err(anyhow::anyhow!("{}: key `{key}`: {reason}", path.display()))
        };
        if saved.format != FORMAT {
            return bad(
                "format",
                format!("is '{}', expected '{FORMAT}'", saved.format),
            );
        }
        let (f, p) = (saved.features.len(), saved.targets.len());
        if f != saved.node_names.len() * saved.samples_per_step {
            return bad(
                "features",
                format!(
                    "{f} names for {} nodes × {} samples",
                    saved.node_names.len(),
                    saved.samples_per_step
                ),
            );
        }
        for (key, len, want) in [
            ("mean", saved.mean.len(), f),
            ("scale", saved.scale.len(), f),
            ("weights", saved.weights.len(), f),
            ("intercept", saved.intercept.len(), p),
            ("lambda", saved.lambda.len(), p),
        ] {
            if len != want {
                return bad(key, format!("has {len} entries, expected {want}"));
            }
        }
        if let Some(i) = saved.weights.iter().position(|row| row.len() != p) {
            return bad(
                "weights",
                format!(
                    "row {i} has {} entries, expected {p}",
                    saved.weights[i].len()
                ),
            );
        }
        Ok(saved)
    }

    /// Predictions (rows × targets) for feature rows `x` (rows × features).
    pub fn predict(&self, x: &DMatrix<f64>) -> DMatrix<f64> {
        let f = self.features.len();
        let z = DMatrix::from_fn(x.nrows(), f, |r, c| {
            (x[(r, c)] - self.mean[c]) / self.scale[c]
        });
        let w = DMatrix::from_fn(f, self.targets.len(), |r, c| self.weights[r][c]);
        let mut y = z * w;
        for (mut column, &b) in y.column_iter_mut().zip(&self.intercept) {
            column.add_scalar_mut(b);
        }
        y
    }
}

/// Where trial `trial` of `point_label` saves its readout in `dir`.
pub fn path(dir: &Path, point_label: &str, trial: u32) -> PathBuf {
    dir.join("readouts").join(format!(
        "{}.json",
        crate::run::dump::file_stem(point_label, trial)
    ))
}

/// Writes `saved` to [`path`] whole, through the output folder's atomic
/// write (no link followed).
pub fn write(dir: &Path, saved: &SavedReadout) -> std::io::Result<PathBuf> {
    let path = path(dir, &saved.point_label, saved.trial);
    crate::files::ensure_dir(path.parent().expect("readouts/ is a folder"))?;
    let text = serde_json::to_string_pretty(saved).map_err(std::io::Error::other)?;
    crate::files::write_atomic(&path, text.as_bytes())?;
    Ok(path)
}
