//! Closed-loop inference: an allocation-free forward pass written for batch size one.
//!
//! dfdx needs ~44 µs per single-row call, too slow for a 1 kHz loop. Here every buffer is
//! allocated once in [`Policy::new`]; a call normalises the observation, runs the dense layers
//! with hand-unrolled dot products (AVX2/FMA intrinsics when the CPU has them, checked once) and maps the output
//! back to physical units.

use std::path::Path;

use super::checkpoint::PolicyCheckpoint;
use super::error::PolicyError;
use super::layout::{InputLayout, OutputLayout};
use super::normaliser::Normaliser;
use super::weights::MlpWeights;

/// Lanes of one partial-sum vector; eight f32 fill an AVX register.
const LANES: usize = 8;

#[derive(Clone)]
struct Dense {
    inputs: usize,
    outputs: usize,
    weight: Vec<f32>,
    bias: Vec<f32>,
}

/// A trained policy ready for closed-loop use: `act` allocates nothing.
///
/// Clone one per thread for parallel episodes (each clone owns its scratch buffers).
#[derive(Clone)]
pub struct Policy {
    layers: Vec<Dense>,
    input_layout: InputLayout,
    output_layout: OutputLayout,
    input_normaliser: Normaliser,
    target_normaliser: Normaliser,
    buf_a: Vec<f32>,
    buf_b: Vec<f32>,
    avx2: bool,
}

impl Policy {
    /// Builds the runtime policy from a checkpoint (trained or loaded).
    pub fn new(checkpoint: &PolicyCheckpoint) -> Self {
        let layers = dense_layers(&checkpoint.weights);
        let widest = layers
            .iter()
            .map(|l| l.inputs.max(l.outputs))
            .max()
            .unwrap_or(0);
        Self {
            layers,
            input_layout: checkpoint.input_layout.clone(),
            output_layout: checkpoint.output_layout.clone(),
            input_normaliser: checkpoint.input_normaliser.clone(),
            target_normaliser: checkpoint.target_normaliser.clone(),
            buf_a: vec![0.0; widest],
            buf_b: vec![0.0; widest],
            avx2: detect_avx2(),
        }
    }

    /// Loads a checkpoint directory and builds the runtime policy.
    pub fn load(dir: &Path) -> Result<Self, PolicyError> {
        Ok(Self::new(&PolicyCheckpoint::load(dir)?))
    }

    /// Observation width the policy expects.
    pub fn input_width(&self) -> usize {
        self.layers[0].inputs
    }

    /// Number of actions it writes.
    pub fn output_width(&self) -> usize {
        self.layers[self.layers.len() - 1].outputs
    }

    /// Uses the portable kernel even where AVX2/FMA is available (for cross-checks).
    pub fn use_portable_kernel(&mut self) {
        self.avx2 = false;
    }

    /// Meaning of each observation slot.
    pub fn input_layout(&self) -> &InputLayout {
        &self.input_layout
    }

    /// Meaning of each action.
    pub fn output_layout(&self) -> &OutputLayout {
        &self.output_layout
    }

    /// Maps a raw observation (layout order, physical units) to an action in physical units.
    ///
    /// # Panics
    /// If the slice lengths differ from [`Policy::input_width`] / [`Policy::output_width`]: the
    /// caller builds both from the stored layouts, so a mismatch is a programming error. Use
    /// [`Policy::try_act`] to get an error instead.
    pub fn act(&mut self, observation: &[f64], action: &mut [f64]) {
        assert_eq!(
            observation.len(),
            self.input_width(),
            "Policy::act observation width"
        );
        assert_eq!(
            action.len(),
            self.output_width(),
            "Policy::act action width"
        );
        let d = self.input_width();
        for (j, (z, &x)) in self.buf_a[..d].iter_mut().zip(observation).enumerate() {
            *z = self.input_normaliser.normalise_one(j, x) as f32;
        }
        let out = self.run_layers();
        let a = action.len();
        let result = if out {
            &self.buf_b[..a]
        } else {
            &self.buf_a[..a]
        };
        for (j, (u, &z)) in action.iter_mut().zip(result).enumerate() {
            *u = self.target_normaliser.denormalise_one(j, z as f64);
        }
    }

    /// [`Policy::act`] that reports a width mismatch instead of panicking.
    pub fn try_act(&mut self, observation: &[f64], action: &mut [f64]) -> Result<(), PolicyError> {
        if observation.len() != self.input_width() {
            return Err(PolicyError::Dimension {
                what: "policy observation".into(),
                expected: self.input_width(),
                got: observation.len(),
            });
        }
        if action.len() != self.output_width() {
            return Err(PolicyError::Dimension {
                what: "policy action".into(),
                expected: self.output_width(),
                got: action.len(),
            });
        }
        self.act(observation, action);
        Ok(())
    }

    /// The bare network on already-normalised inputs (no normalisers): for cross-checks.
    ///
    /// # Panics
    /// On width mismatch, like [`Policy::act`].
    pub fn network_forward(&mut self, input: &[f32], output: &mut [f32]) {
        assert_eq!(
            input.len(),
            self.input_width(),
            "Policy::network_forward input width"
        );
        assert_eq!(
            output.len(),
            self.output_width(),
            "Policy::network_forward output width"
        );
        self.buf_a[..input.len()].copy_from_slice(input);
        let out = self.run_layers();
        let result = if out { &self.buf_b } else { &self.buf_a };
        output.copy_from_slice(&result[..output.len()]);
    }

    /// Runs all layers ping-ponging between the two buffers, input in `buf_a`; returns true
    /// when the result ended in `buf_b`.
    fn run_layers(&mut self) -> bool {
        let last = self.layers.len() - 1;
        let mut in_a = true;
        for (k, layer) in self.layers.iter().enumerate() {
            let (src, dst) = if in_a {
                (
                    &self.buf_a[..layer.inputs],
                    &mut self.buf_b[..layer.outputs],
                )
            } else {
                (
                    &self.buf_b[..layer.inputs],
                    &mut self.buf_a[..layer.outputs],
                )
            };
            dense(layer, src, dst, k < last, self.avx2);
            in_a = !in_a;
        }
        !in_a
    }
}

fn dense_layers(weights: &MlpWeights) -> Vec<Dense> {
    weights
        .layers()
        .iter()
        .map(|l| Dense {
            inputs: l.inputs,
            outputs: l.outputs,
            weight: l.weight.clone(),
            bias: l.bias.clone(),
        })
        .collect()
}

fn detect_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

fn dense(layer: &Dense, x: &[f32], y: &mut [f32], relu: bool, avx2: bool) {
    #[cfg(target_arch = "x86_64")]
    if avx2 {
        // SAFETY: `avx2` is true only when the running CPU reported AVX2 and FMA.
        unsafe { dense_avx2(layer, x, y, relu) };
        return;
    }
    let _ = avx2;
    dense_portable(layer, x, y, relu);
}

/// AVX2/FMA version of [`dense_portable`]: four output rows share each 8-wide load of `x`,
/// two chunks per iteration keep eight FMA chains in flight.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[allow(clippy::needless_range_loop)] // index loops over the four row accumulators are the kernel's shape
unsafe fn dense_avx2(layer: &Dense, x: &[f32], y: &mut [f32], relu: bool) {
    use std::arch::x86_64::*;

    #[inline(always)]
    unsafe fn hsum256(v: __m256) -> f32 {
        let lo = _mm256_castps256_ps128(v);
        let hi = _mm256_extractf128_ps::<1>(v);
        let s = _mm_add_ps(lo, hi);
        let s = _mm_add_ps(s, _mm_movehl_ps(s, s));
        let s = _mm_add_ss(s, _mm_shuffle_ps::<0b01>(s, s));
        _mm_cvtss_f32(s)
    }

    let n = layer.inputs;
    debug_assert_eq!(x.len(), n);
    debug_assert_eq!(y.len(), layer.outputs);
    let body16 = n - n % 16;
    let body8 = n - n % 8;
    let xp = x.as_ptr();
    let wp = layer.weight.as_ptr();
    let mut o = 0;
    // SAFETY (all pointer reads below): row `o + r` spans `weight[(o + r) * n..(o + r + 1) * n]`,
    // which exists because o + r < outputs and weight.len() == outputs * n; column offsets
    // stay below `body8 <= n`, and `x` has n elements.
    while o + 4 <= layer.outputs {
        let rows = [
            wp.add(o * n),
            wp.add((o + 1) * n),
            wp.add((o + 2) * n),
            wp.add((o + 3) * n),
        ];
        let mut a = [_mm256_setzero_ps(); 4];
        let mut b = [_mm256_setzero_ps(); 4];
        let mut c = 0;
        while c < body16 {
            let x0 = _mm256_loadu_ps(xp.add(c));
            let x1 = _mm256_loadu_ps(xp.add(c + 8));
            for r in 0..4 {
                a[r] = _mm256_fmadd_ps(_mm256_loadu_ps(rows[r].add(c)), x0, a[r]);
                b[r] = _mm256_fmadd_ps(_mm256_loadu_ps(rows[r].add(c + 8)), x1, b[r]);
            }
            c += 16;
        }
        if c < body8 {
            let x0 = _mm256_loadu_ps(xp.add(c));
            for r in 0..4 {
                a[r] = _mm256_fmadd_ps(_mm256_loadu_ps(rows[r].add(c)), x0, a[r]);
            }
        }
        for r in 0..4 {
            let mut v = hsum256(_mm256_add_ps(a[r], b[r]));
            for j in body8..n {
                v += *rows[r].add(j) * x[j];
            }
            y[o + r] = finish(v + layer.bias[o + r], relu);
        }
        o += 4;
    }
    while o < layer.outputs {
        let row = wp.add(o * n);
        let mut a = _mm256_setzero_ps();
        let mut c = 0;
        while c < body8 {
            a = _mm256_fmadd_ps(_mm256_loadu_ps(row.add(c)), _mm256_loadu_ps(xp.add(c)), a);
            c += 8;
        }
        let mut v = hsum256(a);
        for j in body8..n {
            v += *row.add(j) * x[j];
        }
        y[o] = finish(v + layer.bias[o], relu);
        o += 1;
    }
}

/// `y = W x + b` (then ReLU), four output rows at a time so each loaded chunk of `x` feeds four
/// independent accumulators. The summation order is fixed, so results are reproducible.
#[allow(clippy::needless_range_loop)] // lane-indexed loops are what LLVM turns into vector ops
fn dense_portable(layer: &Dense, x: &[f32], y: &mut [f32], relu: bool) {
    let n = layer.inputs;
    let body = n - n % LANES;
    let (xb, xt) = x.split_at(body);
    let mut rows = layer.weight.chunks_exact(4 * n);
    let mut o = 0;
    for block in rows.by_ref() {
        let (w0, rest) = block.split_at(n);
        let (w1, rest) = rest.split_at(n);
        let (w2, w3) = rest.split_at(n);
        let mut acc = [[0.0f32; LANES]; 4];
        let chunks = xb
            .chunks_exact(LANES)
            .zip(w0.chunks_exact(LANES))
            .zip(w1.chunks_exact(LANES))
            .zip(w2.chunks_exact(LANES))
            .zip(w3.chunks_exact(LANES));
        for ((((xc, r0), r1), r2), r3) in chunks {
            for l in 0..LANES {
                acc[0][l] += r0[l] * xc[l];
                acc[1][l] += r1[l] * xc[l];
                acc[2][l] += r2[l] * xc[l];
                acc[3][l] += r3[l] * xc[l];
            }
        }
        let ws = [w0, w1, w2, w3];
        for r in 0..4 {
            let tail: f32 = ws[r][body..].iter().zip(xt).map(|(w, v)| w * v).sum();
            y[o + r] = finish(hsum(&acc[r]) + tail + layer.bias[o + r], relu);
        }
        o += 4;
    }
    for w in rows.remainder().chunks_exact(n) {
        let mut acc = [0.0f32; LANES];
        for (wc, xc) in w[..body].chunks_exact(LANES).zip(xb.chunks_exact(LANES)) {
            for l in 0..LANES {
                acc[l] += wc[l] * xc[l];
            }
        }
        let tail: f32 = w[body..].iter().zip(xt).map(|(w, v)| w * v).sum();
        y[o] = finish(hsum(&acc) + tail + layer.bias[o], relu);
        o += 1;
    }
}

#[inline(always)]
fn hsum(v: &[f32; LANES]) -> f32 {
    let s4 = [v[0] + v[4], v[1] + v[5], v[2] + v[6], v[3] + v[7]];
    (s4[0] + s4[2]) + (s4[1] + s4[3])
}

#[inline(always)]
fn finish(v: f32, relu: bool) -> f32 {
    if relu {
        v.max(0.0)
    } else {
        v
    }
}
