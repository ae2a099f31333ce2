//! Adam over one flat parameter vector ([`Adam`], its hyperparameters
//! [`AdamConfig`]), with moments that go into and come back from a checkpoint.

use serde::{Deserialize, Serialize};

/// Adam hyperparameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdamConfig {
    /// Learning rate. Default 1e-3.
    pub lr: f32,
    /// Decay of the first moment. Default 0.9.
    pub beta1: f32,
    /// Decay of the second moment. Default 0.999.
    pub beta2: f32,
    /// Added to √v̂ in the denominator. Default 1e-8.
    pub eps: f32,
    /// Clip the global gradient norm to this before the update; `null` for none.
    /// Default none.
    pub max_grad_norm: Option<f32>,
}

impl Default for AdamConfig {
    fn default() -> Self {
        Self {
            lr: 1e-3,
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            max_grad_norm: None,
        }
    }
}

/// Adam (Kingma & Ba, with PyTorch's bias correction) over one flat parameter
/// vector, with its moments kept so that they can be checkpointed.
#[derive(Debug, Clone, PartialEq)]
pub struct Adam {
    /// Hyperparameters.
    pub config: AdamConfig,
    /// Updates done so far.
    pub t: u64,
    /// First moments, one per parameter.
    pub m: Vec<f32>,
    /// Second moments, one per parameter.
    pub v: Vec<f32>,
}

/// Moments smaller than this are set to zero. A parameter whose gradient stays zero
/// (a dead ReLU unit) would otherwise decay its first moment into the subnormal
/// range within ~800 updates, where every arithmetic operation on it takes a slow
/// microcode path (measured: Adam was 29 % of a DDPG update, 5 % after this). Its
/// contribution to an update, `lr·m/(√v + ε)`, is below 1e-24 anyway.
const MOMENT_FLUSH: f32 = 1e-30;

/// Partial sums of [`grad_norm`].
const NORM_LANES: usize = 16;

/// √(Σ g²) as [`NORM_LANES`] interleaved sums added pairwise (vectorisable, and
/// the same number on every CPU).
pub(super) fn grad_norm(g: &[f32]) -> f32 {
    let mut acc = [0f32; NORM_LANES];
    let chunks = g.chunks_exact(NORM_LANES);
    let rest = chunks.remainder();
    for c in chunks {
        for l in 0..NORM_LANES {
            acc[l] += c[l] * c[l];
        }
    }
    for (l, x) in rest.iter().enumerate() {
        acc[l] += x * x;
    }
    let mut w = NORM_LANES;
    while w > 1 {
        w /= 2;
        for l in 0..w {
            acc[l] += acc[l + w];
        }
    }
    acc[0].sqrt()
}

impl Adam {
    /// An optimiser for `n` parameters with zero moments.
    pub fn new(n: usize, config: AdamConfig) -> Self {
        Self {
            config,
            t: 0,
            m: vec![0.0; n],
            v: vec![0.0; n],
        }
    }

    /// One update of `params` from `grads` (clipped in place first if
    /// `max_grad_norm` is set).
    pub fn step(&mut self, params: &mut [f32], grads: &mut [f32]) {
        assert_eq!(params.len(), self.m.len());
        assert_eq!(grads.len(), self.m.len());
        if let Some(max) = self.config.max_grad_norm {
            let norm = grad_norm(grads);
            if norm > max {
                let s = max / (norm + 1e-6);
                grads.iter_mut().for_each(|g| *g *= s);
            }
        }
        self.t += 1;
        let c = self.config;
        let bc1 = 1.0 - c.beta1.powi(self.t as i32);
        let bc2 = 1.0 - c.beta2.powi(self.t as i32);
        let step = c.lr / bc1;
        let inv_bc2_sqrt = 1.0 / bc2.sqrt();
        let (b1, b2, eps) = (c.beta1, c.beta2, c.eps);
        let body = |p: &mut [f32], m: &mut [f32], v: &mut [f32], g: &[f32]| {
            for (((p, m), v), &g) in p.iter_mut().zip(m).zip(v).zip(g) {
                let mn = b1 * *m + (1.0 - b1) * g;
                let vn = b2 * *v + (1.0 - b2) * g * g;
                *m = if mn.abs() < MOMENT_FLUSH { 0.0 } else { mn };
                *v = if vn < MOMENT_FLUSH { 0.0 } else { vn };
                *p -= step * *m / (v.sqrt() * inv_bc2_sqrt + eps);
            }
        };
        #[cfg(target_arch = "x86_64")]
        {
            #[target_feature(enable = "avx2")]
            unsafe fn wide(
                f: impl Fn(&mut [f32], &mut [f32], &mut [f32], &[f32]),
                a: &mut [f32],
                b: &mut [f32],
                c: &mut [f32],
                d: &[f32],
            ) {
                f(a, b, c, d)
            }
            if std::arch::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2. (Only wider vectors: sqrt, division,
                // multiplication and addition round the same at any width.)
                unsafe { wide(body, params, &mut self.m, &mut self.v, grads) };
                return;
            }
        }
        body(params, &mut self.m, &mut self.v, grads);
    }
}

/// Export to and import from checkpoint tensors.
mod persist {
    use std::path::Path;

    use super::*;
    use crate::checkpoint::{Checkpoint, NamedTensor};
    use crate::error::TrainError;
    use crate::nn::mismatch;

    impl Adam {
        /// Append the moments as `prefix.m` / `prefix.v` (one flat tensor each, in
        /// the order of [`Mlp::params`](crate::nn::Mlp::params)).
        pub fn export(&self, prefix: &str, out: &mut Vec<NamedTensor>) {
            for (which, data) in [("m", &self.m), ("v", &self.v)] {
                out.push(NamedTensor {
                    name: format!("{prefix}.{which}"),
                    shape: vec![data.len()],
                    data: data.clone(),
                });
            }
        }

        /// Restore the moments and the update count `t`.
        pub fn import(
            &mut self,
            prefix: &str,
            t: u64,
            ckpt: &Checkpoint,
            dir: &Path,
        ) -> Result<(), TrainError> {
            for (which, store) in [("m", &mut self.m), ("v", &mut self.v)] {
                let name = format!("{prefix}.{which}");
                let tensor = ckpt.tensor(&name, dir)?;
                if tensor.shape != [store.len()] || tensor.data.len() != store.len() {
                    return Err(mismatch(dir, &name, &[store.len()], &tensor.shape));
                }
                store.copy_from_slice(&tensor.data);
            }
            self.t = t;
            Ok(())
        }
    }
}
