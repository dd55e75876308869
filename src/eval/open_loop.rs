//! Open-loop imitation error of a trained policy on recorded expert rows: how far its action is
//! from the expert's label at the very states the expert visited, per gait and gait-phase bin,
//! on the rollouts it trained on and on the held-out ones.
//!
//! Errors are torque-equivalent (N·m, mean over joints): a PD target error `Δq*` costs
//! `kp Δq*` of torque at the recorded state, so torque and PD policies and the closed-loop
//! shadow gap (`gaitlab episode --shadow-expert`) share one unit.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;

use crate::dataset::{Dataset, DatasetError};
use crate::policy::{ActionKind, Policy, PolicyCheckpoint, PolicyError};

/// Restarted rollouts count as "early" for this long after their first row (s): the part where
/// a restarted expert may still be settling onto the command.
pub const RESTART_EARLY_S: f64 = 0.5;

/// Why the open-loop error cannot be computed.
#[derive(Debug, thiserror::Error)]
pub enum OpenLoopError {
    /// Reading the dataset.
    #[error("{0}")]
    Dataset(#[from] DatasetError),
    /// Running the policy.
    #[error("{0}")]
    Policy(#[from] PolicyError),
    /// The policy and the dataset do not fit together.
    #[error("{0}")]
    Mismatch(String),
}

/// Mean torque-equivalent error of a set of rows.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ErrorStat {
    /// Rows.
    pub rows: usize,
    /// Mean over rows and joints of |Δτ|, N·m (NaN without rows).
    pub mean_nm: f64,
}

/// Which part of a rollout a row is from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum RolloutPart {
    /// The nominal (unperturbed) rollout.
    Nominal,
    /// A perturbed restart, within [`RESTART_EARLY_S`] of its start.
    RestartEarly,
    /// A perturbed restart, later.
    RestartLate,
}

impl RolloutPart {
    /// Short name for tables.
    pub fn as_str(&self) -> &'static str {
        match self {
            RolloutPart::Nominal => "nominal",
            RolloutPart::RestartEarly => "restart<0.5s",
            RolloutPart::RestartLate => "restart>=0.5s",
        }
    }
}

/// Open-loop errors by gait × phase bin and by gait × rollout part, train and held-out.
#[derive(Debug, Clone, PartialEq)]
pub struct OpenLoopReport {
    /// Phase bins per gait cycle.
    pub bins: usize,
    /// Gait names in schema order.
    pub gaits: Vec<String>,
    /// `(gait, bin)` → (train, held-out).
    pub by_phase: BTreeMap<(usize, usize), (ErrorStat, ErrorStat)>,
    /// `(gait, part)` → (train, held-out).
    pub by_part: BTreeMap<(usize, RolloutPart), (ErrorStat, ErrorStat)>,
    /// Whole dataset (train, held-out).
    pub total: (ErrorStat, ErrorStat),
}

#[derive(Default, Clone, Copy)]
struct Sum {
    rows: usize,
    sum: f64,
}

impl Sum {
    fn add(&mut self, e: f64) {
        self.rows += 1;
        self.sum += e;
    }
    fn stat(self) -> ErrorStat {
        ErrorStat {
            rows: self.rows,
            mean_nm: if self.rows == 0 {
                f64::NAN
            } else {
                self.sum / self.rows as f64
            },
        }
    }
}

/// Evaluates `checkpoint` on every row of `ds`; held-out rows are those of the checkpoint's
/// validation rollouts. Phase bins read the dataset's `goal_phase` column.
pub fn open_loop_error(
    ds: &Dataset,
    checkpoint: &PolicyCheckpoint,
    bins: usize,
) -> Result<OpenLoopReport, OpenLoopError> {
    let bins = bins.max(1);
    let schema = ds.schema();
    let inputs: Vec<String> = checkpoint
        .input_layout
        .groups()
        .iter()
        .map(|g| g.name.clone())
        .collect();
    if checkpoint.input_layout.width() != inputs.len() {
        return Err(OpenLoopError::Mismatch(
            "policy input groups wider than one column; expected one dataset column each".into(),
        ));
    }
    let outputs = &checkpoint.output_layout;
    let kp: Vec<f64> = match outputs.kind {
        ActionKind::Torque => vec![1.0; outputs.width()],
        ActionKind::Pd => {
            let kp = &schema.gains().kp;
            if kp.len() != outputs.width() {
                return Err(OpenLoopError::Mismatch(format!(
                    "dataset has PD gains for {} joints, policy outputs {}",
                    kp.len(),
                    outputs.width()
                )));
            }
            kp.clone()
        }
    };
    let (x, n, d) = ds.matrix::<f64, _>(&inputs)?;
    let (y, _, a) = ds.matrix::<f64, _>(&outputs.names)?;
    let rollout = ds.rollout_column()?;
    let gait = ds.gait_indices()?;
    let phase = ds.column_f64("goal_phase")?;
    let t = ds.column_f64("t")?;
    let perturbed = ds.column_f64("perturbed")?;
    let val: BTreeSet<u64> = checkpoint.metadata.val_rollouts.iter().copied().collect();
    let mut start: BTreeMap<u32, f64> = BTreeMap::new();
    for (&r, &ti) in rollout.iter().zip(&t) {
        let s = start.entry(r).or_insert(ti);
        *s = s.min(ti);
    }

    let mut policy = Policy::new(checkpoint);
    let mut action = vec![0.0; a];
    let mut by_phase: BTreeMap<(usize, usize), (Sum, Sum)> = BTreeMap::new();
    let mut by_part: BTreeMap<(usize, RolloutPart), (Sum, Sum)> = BTreeMap::new();
    let mut total = (Sum::default(), Sum::default());
    for r in 0..n {
        policy.try_act(&x[r * d..(r + 1) * d], &mut action)?;
        let err = action
            .iter()
            .zip(&y[r * a..(r + 1) * a])
            .zip(&kp)
            .map(|((p, l), k)| (k * (p - l)).abs())
            .sum::<f64>()
            / a as f64;
        let held_out = val.contains(&u64::from(rollout[r]));
        let bin = ((phase[r] * bins as f64).floor() as usize).min(bins - 1);
        let part = if perturbed[r] == 0.0 {
            RolloutPart::Nominal
        } else if t[r] - start[&rollout[r]] < RESTART_EARLY_S {
            RolloutPart::RestartEarly
        } else {
            RolloutPart::RestartLate
        };
        let pick = |p: &mut (Sum, Sum)| {
            if held_out {
                p.1.add(err)
            } else {
                p.0.add(err)
            }
        };
        pick(by_phase.entry((gait[r], bin)).or_default());
        pick(by_part.entry((gait[r], part)).or_default());
        pick(&mut total);
    }
    let stats = |(tr, va): (Sum, Sum)| (tr.stat(), va.stat());
    Ok(OpenLoopReport {
        bins,
        gaits: schema.gaits().to_vec(),
        by_phase: by_phase.into_iter().map(|(k, v)| (k, stats(v))).collect(),
        by_part: by_part.into_iter().map(|(k, v)| (k, stats(v))).collect(),
        total: stats(total),
    })
}

fn cell(s: &ErrorStat) -> String {
    if s.rows == 0 {
        "-".to_string()
    } else {
        format!("{:.3}", s.mean_nm)
    }
}

impl fmt::Display for OpenLoopReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "open-loop |Δτ| (N·m, mean over joints; PD targets as kp·Δq*): train / held-out"
        )?;
        writeln!(
            f,
            "all        train {} ({} rows)   held-out {} ({} rows)",
            cell(&self.total.0),
            self.total.0.rows,
            cell(&self.total.1),
            self.total.1.rows
        )?;
        for (g, name) in self.gaits.iter().enumerate() {
            writeln!(f)?;
            writeln!(
                f,
                "{name:<8} {:>11} {:>8} {:>8} {:>8}",
                "phase", "train", "held-out", "rows"
            )?;
            for b in 0..self.bins {
                if let Some((tr, va)) = self.by_phase.get(&(g, b)) {
                    let lo = b as f64 / self.bins as f64;
                    let hi = (b + 1) as f64 / self.bins as f64;
                    writeln!(
                        f,
                        "{:<8} [{lo:.2},{hi:.2}) {:>8} {:>8} {:>8}",
                        "",
                        cell(tr),
                        cell(va),
                        va.rows
                    )?;
                }
            }
            for ((gi, part), (tr, va)) in &self.by_part {
                if *gi == g {
                    writeln!(
                        f,
                        "{:<8} {:>11} {:>8} {:>8} {:>8}",
                        "",
                        part.as_str(),
                        cell(tr),
                        cell(va),
                        va.rows
                    )?;
                }
            }
        }
        Ok(())
    }
}
