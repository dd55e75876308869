//! Per-feature z-score normalisation fitted on the training split.

use serde::{Deserialize, Serialize};

use super::error::PolicyError;

/// Per-feature affine map `z = (x - mean) / std`; raw features have mean 0 and std 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Normaliser {
    mean: Vec<f64>,
    std: Vec<f64>,
}

impl Normaliser {
    /// The identity map on `width` features.
    pub fn identity(width: usize) -> Self {
        Self {
            mean: vec![0.0; width],
            std: vec![1.0; width],
        }
    }

    /// Builds a normaliser from explicit statistics (e.g. read from a checkpoint).
    pub fn from_parts(mean: Vec<f64>, std: Vec<f64>) -> Result<Self, PolicyError> {
        if mean.len() != std.len() {
            return Err(PolicyError::Dimension {
                what: "normaliser std".into(),
                expected: mean.len(),
                got: std.len(),
            });
        }
        if let Some(i) = std.iter().position(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(PolicyError::InvalidConfig {
                key: format!("normaliser std[{i}]"),
                reason: format!("must be finite and positive, got {}", std[i]),
            });
        }
        if let Some(i) = mean.iter().position(|m| !m.is_finite()) {
            return Err(PolicyError::InvalidConfig {
                key: format!("normaliser mean[{i}]"),
                reason: format!("must be finite, got {}", mean[i]),
            });
        }
        Ok(Self { mean, std })
    }

    /// Fits mean and standard deviation of `rows` of a row-major matrix with `raw.len()` columns.
    ///
    /// Columns flagged in `raw` keep mean 0 / std 1. A standard deviation below `std_floor`
    /// (a constant feature) is raised to `std_floor` so that it cannot blow up at run time.
    pub fn fit(
        data: &[f64],
        raw: &[bool],
        rows: &[usize],
        std_floor: f64,
    ) -> Result<Self, PolicyError> {
        let width = raw.len();
        if width == 0 || !data.len().is_multiple_of(width) {
            return Err(PolicyError::Dimension {
                what: "normaliser data (multiple of width)".into(),
                expected: width,
                got: data.len(),
            });
        }
        if rows.is_empty() {
            return Err(PolicyError::Dataset(
                "cannot fit a normaliser on zero rows".into(),
            ));
        }
        if !(std_floor.is_finite() && std_floor > 0.0) {
            return Err(PolicyError::InvalidConfig {
                key: "train.std_floor".into(),
                reason: format!("must be finite and positive, got {std_floor}"),
            });
        }
        let n_rows = data.len() / width;
        // Welford's update: stable for large offsets such as absolute positions.
        let mut mean = vec![0.0; width];
        let mut m2 = vec![0.0; width];
        for (k, &r) in rows.iter().enumerate() {
            if r >= n_rows {
                return Err(PolicyError::Dimension {
                    what: format!("normaliser row index {r}"),
                    expected: n_rows,
                    got: r + 1,
                });
            }
            let row = &data[r * width..(r + 1) * width];
            let count = (k + 1) as f64;
            for ((&x, mu), s) in row.iter().zip(mean.iter_mut()).zip(m2.iter_mut()) {
                let delta = x - *mu;
                *mu += delta / count;
                *s += delta * (x - *mu);
            }
        }
        let n = rows.len() as f64;
        let mut std = vec![1.0; width];
        for (((&is_raw, mu), sd), s) in raw.iter().zip(mean.iter_mut()).zip(std.iter_mut()).zip(&m2)
        {
            if is_raw {
                *mu = 0.0;
            } else {
                *sd = (s / n).sqrt().max(std_floor);
            }
        }
        Self::from_parts(mean, std)
    }

    /// Number of features.
    pub fn width(&self) -> usize {
        self.mean.len()
    }

    /// Feature means (0 for raw features).
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// Feature standard deviations (1 for raw features).
    pub fn std(&self) -> &[f64] {
        &self.std
    }

    /// Normalises one value of feature `j`.
    #[inline]
    pub fn normalise_one(&self, j: usize, x: f64) -> f64 {
        (x - self.mean[j]) / self.std[j]
    }

    /// Maps a normalised value of feature `j` back to physical units.
    #[inline]
    pub fn denormalise_one(&self, j: usize, z: f64) -> f64 {
        z * self.std[j] + self.mean[j]
    }
}
