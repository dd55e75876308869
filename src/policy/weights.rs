//! Plain (framework-free) MLP weights: what is trained, saved, loaded and run.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::error::PolicyError;

/// One affine layer `y = W x + b`, `W` row-major with shape `[outputs, inputs]` (PyTorch's order).
#[derive(Debug, Clone, PartialEq)]
pub struct LayerWeights {
    /// Input width.
    pub inputs: usize,
    /// Output width.
    pub outputs: usize,
    /// Row-major `[outputs][inputs]` weight matrix.
    pub weight: Vec<f32>,
    /// Bias, one per output.
    pub bias: Vec<f32>,
}

/// A chain of affine layers with ReLU between consecutive layers (none after the last).
#[derive(Debug, Clone, PartialEq)]
pub struct MlpWeights {
    layers: Vec<LayerWeights>,
}

impl MlpWeights {
    /// Checks that the layers chain (each input width equals the previous output width).
    pub fn new(layers: Vec<LayerWeights>) -> Result<Self, PolicyError> {
        if layers.is_empty() {
            return Err(PolicyError::Layout(
                "an MLP needs at least one layer".into(),
            ));
        }
        for (k, l) in layers.iter().enumerate() {
            if l.inputs == 0 || l.outputs == 0 {
                return Err(PolicyError::Layout(format!("layer {k} has a zero width")));
            }
            if l.weight.len() != l.inputs * l.outputs {
                return Err(PolicyError::Dimension {
                    what: format!("layers.{k}.weight"),
                    expected: l.inputs * l.outputs,
                    got: l.weight.len(),
                });
            }
            if l.bias.len() != l.outputs {
                return Err(PolicyError::Dimension {
                    what: format!("layers.{k}.bias"),
                    expected: l.outputs,
                    got: l.bias.len(),
                });
            }
            if k > 0 && layers[k - 1].outputs != l.inputs {
                return Err(PolicyError::Dimension {
                    what: format!("layers.{k} input width"),
                    expected: layers[k - 1].outputs,
                    got: l.inputs,
                });
            }
            if l.weight.iter().chain(&l.bias).any(|v| !v.is_finite()) {
                return Err(PolicyError::Layout(format!(
                    "layer {k} has non-finite weights"
                )));
            }
        }
        Ok(Self { layers })
    }

    /// Seeded initialisation `U(-1/sqrt(fan_in), 1/sqrt(fan_in))` for weights and biases
    /// (PyTorch's `nn.Linear` default).
    pub fn init(
        input: usize,
        hidden: &[usize],
        output: usize,
        seed: u64,
    ) -> Result<Self, PolicyError> {
        let mut widths = Vec::with_capacity(hidden.len() + 2);
        widths.push(input);
        widths.extend_from_slice(hidden);
        widths.push(output);
        if let Some(k) = widths.iter().position(|&w| w == 0) {
            return Err(PolicyError::InvalidConfig {
                key: "network.hidden".into(),
                reason: format!("layer width {k} of {widths:?} is zero"),
            });
        }
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let layers = widths
            .windows(2)
            .map(|w| {
                let (inputs, outputs) = (w[0], w[1]);
                let bound = 1.0 / (inputs as f32).sqrt();
                let weight = (0..inputs * outputs)
                    .map(|_| rng.gen_range(-bound..bound))
                    .collect();
                let bias = (0..outputs).map(|_| rng.gen_range(-bound..bound)).collect();
                LayerWeights {
                    inputs,
                    outputs,
                    weight,
                    bias,
                }
            })
            .collect();
        Self::new(layers)
    }

    /// The layers, input first.
    pub fn layers(&self) -> &[LayerWeights] {
        &self.layers
    }

    /// Network input width.
    pub fn input_width(&self) -> usize {
        self.layers[0].inputs
    }

    /// Network output width.
    pub fn output_width(&self) -> usize {
        self.layers[self.layers.len() - 1].outputs
    }

    /// Widths of the hidden layers.
    pub fn hidden_widths(&self) -> Vec<usize> {
        self.layers[..self.layers.len() - 1]
            .iter()
            .map(|l| l.outputs)
            .collect()
    }

    /// Number of trainable scalars.
    pub fn parameter_count(&self) -> usize {
        self.layers
            .iter()
            .map(|l| l.weight.len() + l.bias.len())
            .sum()
    }
}
