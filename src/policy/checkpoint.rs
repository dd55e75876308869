//! Checkpoints: weights as safetensors with PyTorch names, everything else as JSON beside them.
//!
//! A checkpoint is a directory holding
//! - `policy.safetensors`: `layers.{k}.weight` (f32, `[out, in]`), `layers.{k}.bias` (f32,
//!   `[out]`) and the normaliser statistics `input_normaliser.{mean,std}`,
//!   `target_normaliser.{mean,std}` (f64), so that `safetensors.torch.load_file` returns a
//!   state dict and the numbers reload bit for bit;
//! - `policy.json`: format tag, architecture, input and output layouts, training metadata.

use safetensors::tensor::{Dtype, SafeTensors, TensorView};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use super::error::PolicyError;
use super::layout::{InputLayout, OutputLayout};
use super::normaliser::Normaliser;
use super::training::TrainingMetadata;
use super::weights::{LayerWeights, MlpWeights};

/// File name of the weights inside a checkpoint directory.
pub const WEIGHTS_FILE: &str = "policy.safetensors";
/// File name of the JSON description inside a checkpoint directory.
pub const DESCRIPTION_FILE: &str = "policy.json";
const FORMAT: &str = "gaitlab.policy";
const VERSION: u32 = 1;

/// Everything needed to run a trained policy and to know how it was made.
#[derive(Debug, Clone, PartialEq)]
pub struct PolicyCheckpoint {
    /// Network parameters.
    pub weights: MlpWeights,
    /// Meaning of each input slot.
    pub input_layout: InputLayout,
    /// Meaning of each output.
    pub output_layout: OutputLayout,
    /// Input z-score (training split).
    pub input_normaliser: Normaliser,
    /// Action z-score (identity when targets were not normalised).
    pub target_normaliser: Normaliser,
    /// How it was trained.
    pub metadata: TrainingMetadata,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Description {
    format: String,
    version: u32,
    activation: String,
    layer_widths: Vec<usize>,
    input_layout: InputLayout,
    output_layout: OutputLayout,
    metadata: TrainingMetadata,
}

impl PolicyCheckpoint {
    /// Bundles the parts after checking that all widths agree.
    pub fn new(
        weights: MlpWeights,
        input_layout: InputLayout,
        output_layout: OutputLayout,
        input_normaliser: Normaliser,
        target_normaliser: Normaliser,
        metadata: TrainingMetadata,
    ) -> Result<Self, PolicyError> {
        let checks = [
            ("input layout", input_layout.width(), weights.input_width()),
            (
                "input normaliser",
                input_normaliser.width(),
                weights.input_width(),
            ),
            (
                "output layout",
                output_layout.width(),
                weights.output_width(),
            ),
            (
                "target normaliser",
                target_normaliser.width(),
                weights.output_width(),
            ),
        ];
        for (what, got, expected) in checks {
            if got != expected {
                return Err(PolicyError::Layout(format!(
                    "{what} is {got} wide but the network has {expected}"
                )));
            }
        }
        Ok(Self {
            weights,
            input_layout,
            output_layout,
            input_normaliser,
            target_normaliser,
            metadata,
        })
    }

    /// Writes `policy.safetensors` and `policy.json` into `dir` (created if missing).
    pub fn save(&self, dir: &Path) -> Result<(), PolicyError> {
        std::fs::create_dir_all(dir).map_err(|source| PolicyError::Io {
            path: dir.into(),
            source,
        })?;
        let weights_path = dir.join(WEIGHTS_FILE);
        let mut named: Vec<(String, Dtype, Vec<usize>, Vec<u8>)> = Vec::new();
        for (k, l) in self.weights.layers().iter().enumerate() {
            named.push((
                format!("layers.{k}.weight"),
                Dtype::F32,
                vec![l.outputs, l.inputs],
                f32_bytes(&l.weight),
            ));
            named.push((
                format!("layers.{k}.bias"),
                Dtype::F32,
                vec![l.outputs],
                f32_bytes(&l.bias),
            ));
        }
        for (prefix, n) in [
            ("input_normaliser", &self.input_normaliser),
            ("target_normaliser", &self.target_normaliser),
        ] {
            named.push((
                format!("{prefix}.mean"),
                Dtype::F64,
                vec![n.width()],
                f64_bytes(n.mean()),
            ));
            named.push((
                format!("{prefix}.std"),
                Dtype::F64,
                vec![n.width()],
                f64_bytes(n.std()),
            ));
        }
        let views = named
            .iter()
            .map(|(name, dtype, shape, bytes)| {
                TensorView::new(*dtype, shape.clone(), bytes)
                    .map(|v| (name.clone(), v))
                    .map_err(|e| corrupt(&weights_path, format!("{name}: {e}")))
            })
            .collect::<Result<Vec<_>, _>>()?;
        // One entry: safetensors writes its metadata map in hash order, so two entries give
        // different bytes for the same weights from run to run.
        let info = Some(HashMap::from([(
            "format".to_string(),
            format!("{FORMAT}/{VERSION}"),
        )]));
        let bytes = safetensors::tensor::serialize(views, &info)
            .map_err(|e| corrupt(&weights_path, e.to_string()))?;
        write_atomic(&weights_path, &bytes)?;

        let description = Description {
            format: FORMAT.into(),
            version: VERSION,
            activation: "relu".into(),
            layer_widths: layer_widths(&self.weights),
            input_layout: self.input_layout.clone(),
            output_layout: self.output_layout.clone(),
            metadata: self.metadata.clone(),
        };
        let desc_path = dir.join(DESCRIPTION_FILE);
        let json = serde_json::to_vec_pretty(&description)
            .map_err(|e| corrupt(&desc_path, e.to_string()))?;
        write_atomic(&desc_path, &json)
    }

    /// Reads a checkpoint directory written by [`PolicyCheckpoint::save`].
    pub fn load(dir: &Path) -> Result<Self, PolicyError> {
        let desc_path = dir.join(DESCRIPTION_FILE);
        let text = std::fs::read(&desc_path).map_err(|source| PolicyError::Io {
            path: desc_path.clone(),
            source,
        })?;
        let desc: Description =
            serde_json::from_slice(&text).map_err(|e| corrupt(&desc_path, e.to_string()))?;
        if desc.format != FORMAT || desc.version != VERSION {
            return Err(corrupt(
                &desc_path,
                format!(
                    "expected format {FORMAT} version {VERSION}, got {} version {}",
                    desc.format, desc.version
                ),
            ));
        }
        if desc.activation != "relu" {
            return Err(corrupt(
                &desc_path,
                format!("expected activation relu, got {}", desc.activation),
            ));
        }
        let output_layout =
            OutputLayout::new(desc.output_layout.names.clone(), desc.output_layout.kind)
                .map_err(|e| corrupt(&desc_path, e.to_string()))?;

        let weights_path = dir.join(WEIGHTS_FILE);
        let bytes = std::fs::read(&weights_path).map_err(|source| PolicyError::Io {
            path: weights_path.clone(),
            source,
        })?;
        let st =
            SafeTensors::deserialize(&bytes).map_err(|e| corrupt(&weights_path, e.to_string()))?;
        let widths = &desc.layer_widths;
        if widths.len() < 2 {
            return Err(corrupt(
                &desc_path,
                format!("layer_widths {widths:?} needs at least 2 entries"),
            ));
        }
        let mut layers = Vec::with_capacity(widths.len() - 1);
        for (k, w) in widths.windows(2).enumerate() {
            let (inputs, outputs) = (w[0], w[1]);
            let weight = read_f32(
                &st,
                &weights_path,
                &format!("layers.{k}.weight"),
                &[outputs, inputs],
            )?;
            let bias = read_f32(&st, &weights_path, &format!("layers.{k}.bias"), &[outputs])?;
            layers.push(LayerWeights {
                inputs,
                outputs,
                weight,
                bias,
            });
        }
        let weights = MlpWeights::new(layers).map_err(|e| corrupt(&weights_path, e.to_string()))?;
        let (d, a) = (weights.input_width(), weights.output_width());
        let read_norm = |prefix: &str, width: usize| -> Result<Normaliser, PolicyError> {
            let mean = read_f64(&st, &weights_path, &format!("{prefix}.mean"), &[width])?;
            let std = read_f64(&st, &weights_path, &format!("{prefix}.std"), &[width])?;
            Normaliser::from_parts(mean, std)
                .map_err(|e| corrupt(&weights_path, format!("{prefix}: {e}")))
        };
        let input_normaliser = read_norm("input_normaliser", d)?;
        let target_normaliser = read_norm("target_normaliser", a)?;
        Self::new(
            weights,
            desc.input_layout,
            output_layout,
            input_normaliser,
            target_normaliser,
            desc.metadata,
        )
        .map_err(|e| corrupt(&desc_path, e.to_string()))
    }
}

fn layer_widths(w: &MlpWeights) -> Vec<usize> {
    std::iter::once(w.input_width())
        .chain(w.layers().iter().map(|l| l.outputs))
        .collect()
}

fn corrupt(path: &Path, reason: String) -> PolicyError {
    PolicyError::Checkpoint {
        path: path.to_path_buf(),
        reason,
    }
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PolicyError> {
    let mut tmp: PathBuf = path.to_path_buf();
    tmp.as_mut_os_string().push(".tmp");
    std::fs::write(&tmp, bytes).map_err(|source| PolicyError::Io {
        path: tmp.clone(),
        source,
    })?;
    std::fs::rename(&tmp, path).map_err(|source| PolicyError::Io {
        path: path.into(),
        source,
    })
}

fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn f64_bytes(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn tensor<'a>(
    st: &'a SafeTensors<'a>,
    path: &Path,
    name: &str,
    dtype: Dtype,
    shape: &[usize],
) -> Result<TensorView<'a>, PolicyError> {
    let t = st
        .tensor(name)
        .map_err(|e| corrupt(path, format!("tensor `{name}`: {e}")))?;
    if t.dtype() != dtype || t.shape() != shape {
        return Err(corrupt(
            path,
            format!(
                "tensor `{name}`: expected {dtype:?} {shape:?}, got {:?} {:?}",
                t.dtype(),
                t.shape()
            ),
        ));
    }
    Ok(t)
}

fn read_f32(
    st: &SafeTensors,
    path: &Path,
    name: &str,
    shape: &[usize],
) -> Result<Vec<f32>, PolicyError> {
    let t = tensor(st, path, name, Dtype::F32, shape)?;
    Ok(t.data()
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect())
}

fn read_f64(
    st: &SafeTensors,
    path: &Path,
    name: &str,
    shape: &[usize],
) -> Result<Vec<f64>, PolicyError> {
    let t = tensor(st, path, name, Dtype::F64, shape)?;
    Ok(t.data()
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]))
        .collect())
}
