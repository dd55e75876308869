//! Summary statistics of a dataset, for `gaitlab dataset inspect <path>`.

use std::collections::BTreeSet;
use std::fmt;
use std::path::{Path, PathBuf};

use super::{ColumnDtype, Dataset, DatasetError};

/// Row and rollout counts of one gait.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitCounts {
    /// Gait name.
    pub gait: String,
    /// Rows recorded with this gait active.
    pub rows: usize,
    /// Rollouts with at least one row of this gait (a multi-segment rollout can count for
    /// several gaits).
    pub rollouts: usize,
}

/// Statistics of one numeric column (flags as 0/1); population std.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnStats {
    /// Column name.
    pub name: String,
    /// Unit.
    pub unit: String,
    /// Minimum (NaN for an empty dataset).
    pub min: f64,
    /// Mean.
    pub mean: f64,
    /// Standard deviation (ddof = 0).
    pub std: f64,
    /// Maximum.
    pub max: f64,
}

/// What `inspect` reports.
#[derive(Debug, Clone, PartialEq)]
pub struct InspectReport {
    /// Dataset directory.
    pub dir: PathBuf,
    /// Robot name.
    pub robot: String,
    /// Number of rows.
    pub rows: usize,
    /// Number of distinct rollouts.
    pub rollouts: usize,
    /// Rollouts restarted from a perturbed state.
    pub perturbed_rollouts: usize,
    /// Rows from perturbed rollouts.
    pub perturbed_rows: usize,
    /// Per-gait counts, in the schema's gait order.
    pub gaits: Vec<GaitCounts>,
    /// Per-column statistics, in file order (every column but `gait`).
    pub columns: Vec<ColumnStats>,
}

impl InspectReport {
    /// Share of rows from perturbed rollouts (0 for an empty dataset).
    pub fn perturbed_share(&self) -> f64 {
        if self.rows == 0 {
            0.0
        } else {
            self.perturbed_rows as f64 / self.rows as f64
        }
    }

    /// Statistics of the column called `name`.
    pub fn column(&self, name: &str) -> Option<&ColumnStats> {
        self.columns.iter().find(|c| c.name == name)
    }

    /// Computes the report of a loaded dataset.
    pub fn of(ds: &Dataset) -> Result<Self, DatasetError> {
        let schema = ds.schema();
        let rollout = ds.rollout_column()?;
        let gait = ds.gait_indices()?;
        let perturbed = ds.column_f64("perturbed")?;
        let n_gaits = schema.gaits().len();
        let mut gait_rows = vec![0usize; n_gaits];
        let mut gait_rollouts = vec![BTreeSet::new(); n_gaits];
        let mut all = BTreeSet::new();
        let mut pert_rollouts = BTreeSet::new();
        let mut perturbed_rows = 0;
        for ((&r, &g), &p) in rollout.iter().zip(&gait).zip(&perturbed) {
            gait_rows[g] += 1;
            gait_rollouts[g].insert(r);
            all.insert(r);
            if p != 0.0 {
                perturbed_rows += 1;
                pert_rollouts.insert(r);
            }
        }
        let gaits = schema
            .gaits()
            .iter()
            .enumerate()
            .map(|(i, name)| GaitCounts {
                gait: name.clone(),
                rows: gait_rows[i],
                rollouts: gait_rollouts[i].len(),
            })
            .collect();
        let mut columns = Vec::new();
        for spec in schema.columns() {
            if spec.dtype == ColumnDtype::Str {
                continue;
            }
            let mut acc = Accumulator::default();
            ds.for_each_value(&spec.name, |_, v| acc.add(v))?;
            let (min, mean, std, max) = acc.finish();
            columns.push(ColumnStats {
                name: spec.name.clone(),
                unit: spec.unit.clone(),
                min,
                mean,
                std,
                max,
            });
        }
        Ok(Self {
            dir: ds.dir().to_path_buf(),
            robot: schema.spec().robot.clone(),
            rows: ds.n_rows(),
            rollouts: all.len(),
            perturbed_rollouts: pert_rollouts.len(),
            perturbed_rows,
            gaits,
            columns,
        })
    }
}

/// Opens the dataset at `path` and computes its report.
pub fn inspect(path: &Path) -> Result<InspectReport, DatasetError> {
    InspectReport::of(&Dataset::open(path)?)
}

/// Welford's running mean and variance, with min and max.
#[derive(Default)]
struct Accumulator {
    n: u64,
    mean: f64,
    m2: f64,
    min: f64,
    max: f64,
}

impl Accumulator {
    fn add(&mut self, v: f64) {
        if self.n == 0 {
            self.min = v;
            self.max = v;
        } else {
            self.min = self.min.min(v);
            self.max = self.max.max(v);
        }
        self.n += 1;
        let d = v - self.mean;
        self.mean += d / self.n as f64;
        self.m2 += d * (v - self.mean);
    }

    fn finish(&self) -> (f64, f64, f64, f64) {
        if self.n == 0 {
            return (f64::NAN, f64::NAN, f64::NAN, f64::NAN);
        }
        let std = (self.m2 / self.n as f64).max(0.0).sqrt();
        (self.min, self.mean, std, self.max)
    }
}

impl fmt::Display for InspectReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "dataset   {}", self.dir.display())?;
        writeln!(f, "robot     {}", self.robot)?;
        writeln!(f, "rows      {}", self.rows)?;
        writeln!(f, "rollouts  {}", self.rollouts)?;
        writeln!(
            f,
            "perturbed {} rollouts, {} rows ({:.1}% of rows)",
            self.perturbed_rollouts,
            self.perturbed_rows,
            100.0 * self.perturbed_share()
        )?;
        writeln!(f)?;
        let gw = self
            .gaits
            .iter()
            .map(|g| g.gait.len())
            .max()
            .unwrap_or(0)
            .max(4);
        writeln!(f, "{:<gw$}  {:>10}  {:>8}", "gait", "rows", "rollouts")?;
        for g in &self.gaits {
            writeln!(f, "{:<gw$}  {:>10}  {:>8}", g.gait, g.rows, g.rollouts)?;
        }
        writeln!(f)?;
        let nw = self
            .columns
            .iter()
            .map(|c| c.name.len())
            .max()
            .unwrap_or(0)
            .max(6);
        writeln!(
            f,
            "{:<nw$}  {:<6}  {:>12}  {:>12}  {:>12}  {:>12}",
            "column", "unit", "min", "mean", "std", "max"
        )?;
        for c in &self.columns {
            writeln!(
                f,
                "{:<nw$}  {:<6}  {:>12}  {:>12}  {:>12}  {:>12}",
                c.name,
                c.unit,
                num(c.min),
                num(c.mean),
                num(c.std),
                num(c.max)
            )?;
        }
        Ok(())
    }
}

fn num(v: f64) -> String {
    if v.is_nan() {
        "-".to_string()
    } else if v != 0.0 && (v.abs() >= 1e5 || v.abs() < 1e-3) {
        format!("{v:.4e}")
    } else {
        format!("{v:.5}")
    }
}
