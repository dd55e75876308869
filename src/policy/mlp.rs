//! The dfdx side: an MLP of runtime depth and width, its batched forward pass and Adam step.
//!
//! dfdx 0.13's `Linear<I, O>` and tuple models fix widths and depth at compile time, so the
//! network here is a `Vec` of runtime-shaped `(usize, usize)` tensors and the optimiser drives
//! dfdx's own Adam kernel (`AdamConfig::try_update`) tensor by tensor. No dfdx type leaves this
//! file.

use dfdx::optim::WeightDecay;
use dfdx::prelude::{
    mae_loss, mse_loss, smooth_l1_loss, AdamConfig, AsArray, Axes2, Axis, Backward, BroadcastTo,
    Cpu, Gradients, HasShape, Merge, NoneTape, PermuteTo, Tape, Tensor, TensorFromVec, Trace,
    TryMatMul,
};

use super::error::PolicyError;
use super::training::LossKind;
use super::weights::{LayerWeights, MlpWeights};

type Matrix<T = NoneTape> = Tensor<(usize, usize), f32, Cpu, T>;
type Vector = Tensor<(usize,), f32, Cpu>;

fn backend(e: impl std::fmt::Debug) -> PolicyError {
    PolicyError::Backend(format!("{e:?}"))
}

/// Optimiser settings handed to [`DfdxMlp::new`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct AdamSettings {
    pub learning_rate: f64,
    pub weight_decay: f64,
    /// Dropout probability on hidden activations in training steps.
    pub dropout: f64,
    /// Seeds the dropout masks.
    pub seed: u64,
}

impl AdamSettings {
    /// Settings of a network that only predicts (no step is ever taken).
    pub(crate) fn inference() -> Self {
        Self {
            learning_rate: 0.0,
            weight_decay: 0.0,
            dropout: 0.0,
            seed: 0,
        }
    }
}

/// An MLP whose parameters live in dfdx tensors, plus its Adam state.
pub(crate) struct DfdxMlp {
    dev: Cpu,
    layers: Vec<(Matrix, Vector)>,
    adam: AdamConfig,
    step: i32,
    moment1: Gradients<f32, Cpu>,
    moment2: Gradients<f32, Cpu>,
    dropout: f64,
    /// Exponential moving average of the parameters, when kept.
    average: Option<WeightAverage>,
}

/// An exponential moving average of the parameters over optimiser steps.
struct WeightAverage {
    layers: Vec<(Matrix, Vector)>,
    decay: f64,
    updates: u64,
}

impl WeightAverage {
    /// The decay of the next update: `min(decay, (1 + k) / (10 + k))` after k updates. The
    /// warm-up lets the average forget the initial weights within the first hundred steps, so
    /// a short training's average is not pinned to its random start (`decay^T` would be).
    fn next_decay(&self) -> f64 {
        let k = self.updates as f64;
        self.decay.min((1.0 + k) / (10.0 + k))
    }
}

impl DfdxMlp {
    /// Copies `weights` into dfdx tensors.
    pub(crate) fn new(weights: &MlpWeights, settings: AdamSettings) -> Self {
        // The device's generator draws the dropout masks: seeded, so training is reproducible.
        let dev = Cpu::seed_from_u64(settings.seed);
        let layers = weights
            .layers()
            .iter()
            .map(|l| {
                let w = dev.tensor_from_vec(l.weight.clone(), (l.outputs, l.inputs));
                let b = dev.tensor_from_vec(l.bias.clone(), (l.outputs,));
                (w, b)
            })
            .collect();
        let adam = AdamConfig {
            lr: settings.learning_rate,
            betas: [0.9, 0.999],
            eps: 1e-8,
            // PyTorch's `Adam(weight_decay=..)`: L2 added to the gradient.
            weight_decay: (settings.weight_decay > 0.0)
                .then_some(WeightDecay::L2(settings.weight_decay)),
        };
        Self {
            dev,
            layers,
            adam,
            step: 0,
            moment1: Gradients::leaky(),
            moment2: Gradients::leaky(),
            dropout: settings.dropout,
            average: None,
        }
    }

    /// Starts an exponential moving average of the parameters from their current values; every
    /// later [`Self::train_step`] moves it towards the new parameters by `1 − d_k`, with
    /// `d_k = min(decay, (1 + k) / (10 + k))` at the k-th update (k from 0). It lives in
    /// tensors beside the parameters, so keeping it costs no copy out of dfdx per step.
    pub(crate) fn keep_average(&mut self, decay: f64) {
        self.average = Some(WeightAverage {
            layers: self.layers.clone(),
            decay,
            updates: 0,
        });
    }

    /// The averaged parameters, if [`Self::keep_average`] was called.
    pub(crate) fn average_weights(&self) -> Result<Option<MlpWeights>, PolicyError> {
        self.average
            .as_ref()
            .map(|average| layer_weights(&average.layers))
            .transpose()
    }

    /// Copies the current parameters out.
    pub(crate) fn weights(&self) -> Result<MlpWeights, PolicyError> {
        layer_weights(&self.layers)
    }

    fn input_width(&self) -> usize {
        self.layers[0].0.shape().1
    }

    fn output_width(&self) -> usize {
        self.layers[self.layers.len() - 1].0.shape().0
    }

    fn forward<T: Tape<f32, Cpu> + Merge<T>>(
        &self,
        x: Matrix<T>,
        dropout: f64,
    ) -> Result<Matrix<T>, PolicyError> {
        let last = self.layers.len() - 1;
        let mut x = x;
        for (k, (w, b)) in self.layers.iter().enumerate() {
            let wt = w
                .retaped::<T>()
                .try_permute::<(usize, usize), Axes2<1, 0>>()
                .map_err(backend)?;
            let y = x.try_matmul(wt).map_err(backend)?;
            let shape = *y.shape();
            let bias = b
                .retaped::<T>()
                .try_broadcast_like::<(usize, usize), Axis<0>>(&shape)
                .map_err(backend)?;
            let y = y + bias;
            x = if k == last {
                y
            } else if dropout > 0.0 {
                y.relu().try_dropout(dropout).map_err(backend)?
            } else {
                y.relu()
            };
        }
        Ok(x)
    }

    /// Network outputs for `rows` row-major inputs (no gradient tracking).
    pub(crate) fn predict(&self, inputs: &[f32], rows: usize) -> Result<Vec<f32>, PolicyError> {
        check_len("prediction inputs", inputs.len(), rows * self.input_width())?;
        let x = self
            .dev
            .tensor_from_vec(inputs.to_vec(), (rows, self.input_width()));
        Ok(self.forward(x, 0.0)?.as_vec())
    }

    /// One Adam step on a mini-batch; returns the batch loss before the step.
    pub(crate) fn train_step(
        &mut self,
        inputs: &[f32],
        targets: &[f32],
        rows: usize,
        loss: LossKind,
        smooth_l1_beta: f64,
    ) -> Result<f32, PolicyError> {
        let (d, a) = (self.input_width(), self.output_width());
        check_len("batch inputs", inputs.len(), rows * d)?;
        check_len("batch targets", targets.len(), rows * a)?;
        let x = self.dev.tensor_from_vec(inputs.to_vec(), (rows, d));
        let y = self.dev.tensor_from_vec(targets.to_vec(), (rows, a));
        // A fresh leaky gradient store per step: parameter gradients are allocated by the
        // backward ops themselves and everything is dropped after the update.
        let pred = self.forward(x.traced(Gradients::leaky()), self.dropout)?;
        let loss = match loss {
            LossKind::L1 => mae_loss(pred, y),
            LossKind::Mse => mse_loss(pred, y),
            LossKind::SmoothL1 => smooth_l1_loss(pred, y, smooth_l1_beta),
        };
        let value = loss.array();
        let mut grads = loss.try_backward().map_err(backend)?;
        self.step += 1;
        let Self {
            layers,
            adam,
            step,
            moment1,
            moment2,
            ..
        } = self;
        for (w, b) in layers.iter_mut() {
            adam_update(adam, *step, w, &mut grads, moment1, moment2)?;
            adam_update(adam, *step, b, &mut grads, moment1, moment2)?;
        }
        if let Some(average) = self.average.as_mut() {
            // Both factors in f32, the tensors' type: while d ≥ 0.5 (from the ninth step on,
            // for a decay of at least 0.5) 1 − d is exact and the pair sums to exactly one;
            // below 0.5 (the warm-up's first eight steps) the sum is within one f32 rounding.
            let d = average.next_decay() as f32;
            let (keep, take) = (f64::from(d), f64::from(1.0 - d));
            for ((aw, ab), (w, b)) in average.layers.iter_mut().zip(&self.layers) {
                aw.try_axpy(keep, w, take).map_err(backend)?;
                ab.try_axpy(keep, b, take).map_err(backend)?;
            }
            average.updates += 1;
        }
        Ok(value)
    }
}

fn layer_weights(layers: &[(Matrix, Vector)]) -> Result<MlpWeights, PolicyError> {
    let layers = layers
        .iter()
        .map(|(w, b)| {
            let (outputs, inputs) = *w.shape();
            LayerWeights {
                inputs,
                outputs,
                weight: w.as_vec(),
                bias: b.as_vec(),
            }
        })
        .collect();
    MlpWeights::new(layers)
}

fn adam_update<S: dfdx::shapes::Shape>(
    adam: &AdamConfig,
    step: i32,
    param: &mut Tensor<S, f32, Cpu>,
    grads: &mut Gradients<f32, Cpu>,
    moment1: &mut Gradients<f32, Cpu>,
    moment2: &mut Gradients<f32, Cpu>,
) -> Result<(), PolicyError> {
    let g = grads.get_or_alloc_mut(param).map_err(backend)?;
    let m = moment1.get_or_alloc_mut(param).map_err(backend)?;
    let v = moment2.get_or_alloc_mut(param).map_err(backend)?;
    adam.try_update(step, param, m, v, g).map_err(backend)
}

fn check_len(what: &str, got: usize, expected: usize) -> Result<(), PolicyError> {
    if got == expected {
        Ok(())
    } else {
        Err(PolicyError::Dimension {
            what: what.into(),
            expected,
            got,
        })
    }
}

/// Batched forward pass through dfdx: `rows` row-major inputs to row-major outputs.
///
/// The reference that the hand-written closed-loop pass ([`crate::policy::Policy`]) is tested
/// against; also usable for offline batch evaluation.
pub fn dfdx_forward(
    weights: &MlpWeights,
    inputs: &[f32],
    rows: usize,
) -> Result<Vec<f32>, PolicyError> {
    DfdxMlp::new(weights, AdamSettings::inference()).predict(inputs, rows)
}
