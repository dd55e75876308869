//! MLP policies: normalisation, behaviour-cloning training, checkpoints, closed-loop inference.
//!
//! ```no_run
//! use gaitlab::policy::*;
//! # fn main() -> Result<(), PolicyError> {
//! let input = InputLayout::new(vec![FeatureGroup::normalised("state", 36), FeatureGroup::raw("contact", 4)])?;
//! let output = OutputLayout::new((0..12).map(|j| format!("joint{j}")).collect(), ActionKind::Torque)?;
//! # let (x, y, rollout) = (vec![0.0; 40 * 2], vec![0.0; 12 * 2], vec![0, 1]);
//! let data = BcDataset::new(x, 40, y, 12, rollout)?;
//! let outcome = train(&data, &input, &output, &NetworkConfig::default(), &TrainConfig::default())?;
//! outcome.checkpoint.save(std::path::Path::new("results/policy"))?;
//! let mut policy = Policy::load(std::path::Path::new("results/policy"))?;
//! let mut action = vec![0.0; 12];
//! policy.act(&vec![0.0; 40], &mut action); // allocation-free
//! # Ok(()) }
//! ```
//!
//! dfdx (unmaintained) is confined to `mlp.rs`; no dfdx type appears in a public signature.

mod checkpoint;
mod error;
mod inference;
mod layout;
mod mlp;
mod normaliser;
mod training;
mod weights;

pub use checkpoint::{PolicyCheckpoint, DESCRIPTION_FILE, WEIGHTS_FILE};
pub use error::PolicyError;
pub use inference::Policy;
pub use layout::{ActionKind, FeatureGroup, InputLayout, OutputLayout};
pub use mlp::dfdx_forward;
pub use normaliser::Normaliser;
pub use training::{
    fine_tune_with_progress, split_by_rollout, train, train_with_progress, BcDataset, EpochRecord,
    KeepWeights, LossKind, NetworkConfig, RolloutSplit, TrainConfig, TrainingMetadata,
    TrainingOutcome,
};
pub use weights::{LayerWeights, MlpWeights};
