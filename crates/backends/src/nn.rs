//! Networks on candle: an MLP builder with seeded initialisation, Adam with
//! checkpointable moments, and target-network updates.
//!
//! Seeded initialisation: candle's `VarBuilder` draws from its own generator, so the
//! weights here are drawn from the caller's ChaCha RNG (PyTorch's `nn.Linear` default,
//! U(-1/√fan_in, 1/√fan_in) for weights and biases) and wrapped in `Var`s. Same seed,
//! same weights.
//!
//! Adam is implemented here rather than taken from `candle_nn::AdamW`, because AdamW
//! keeps its moments private and a checkpoint must contain them to resume a run
//! exactly. The update runs on plain `f32` slices (one copy of each parameter out of
//! and back into candle), which is also cheaper than a dozen tensor ops per parameter.
//!
//! Threads: candle's CPU matmul (gemm) reads `RAYON_NUM_THREADS` on every call and
//! runs single-threaded when it is `1`. For 64-wide layers one thread is faster than
//! two (a DDPG update measured 450 µs vs 946 µs), so the binary and the tests set it
//! to 1 ([`use_single_thread_matmul`]) and parallelise across runs instead.

use candle_core::{backprop::GradStore, DType, Device, Tensor, Var};
use rand::Rng;
use serde::{Deserialize, Serialize};

/// Make candle's matmul single-threaded for this process (sets `RAYON_NUM_THREADS=1`
/// unless the user set it). Call it at start-up before other threads exist; rayon
/// pools built with an explicit thread count are unaffected.
pub fn use_single_thread_matmul() {
    if std::env::var_os("RAYON_NUM_THREADS").is_none() {
        std::env::set_var("RAYON_NUM_THREADS", "1");
    }
}

/// The device everything runs on.
pub const DEVICE: Device = Device::Cpu;

/// Nonlinearity after a layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    /// max(0, x).
    Relu,
    /// tanh(x), for bounded outputs.
    Tanh,
    /// No nonlinearity.
    Identity,
}

impl Activation {
    fn apply(self, x: Tensor) -> candle_core::Result<Tensor> {
        match self {
            Activation::Relu => x.relu(),
            Activation::Tanh => x.tanh(),
            Activation::Identity => Ok(x),
        }
    }
}

/// A multilayer perceptron: affine layers with `hidden` activations between them and
/// `output` after the last. Weights are stored `in × out` so that `x·W + b` needs no
/// transpose.
#[derive(Debug, Clone)]
pub struct Mlp {
    /// `(weight in×out, bias out)` per layer.
    layers: Vec<(Var, Var)>,
    hidden: Activation,
    output: Activation,
}

impl Mlp {
    /// Layer sizes `sizes[0]` (input) … `sizes[n]` (output). `final_init` overrides the
    /// uniform bound of the last layer (e.g. 3e-3 as in the DDPG paper), `None` keeps
    /// 1/√fan_in.
    pub fn new(
        sizes: &[usize],
        hidden: Activation,
        output: Activation,
        final_init: Option<f32>,
        rng: &mut impl Rng,
    ) -> candle_core::Result<Self> {
        let mut layers = Vec::with_capacity(sizes.len().saturating_sub(1));
        for (k, pair) in sizes.windows(2).enumerate() {
            let (fan_in, fan_out) = (pair[0], pair[1]);
            let last = k + 2 == sizes.len();
            let bound = match (last, final_init) {
                (true, Some(b)) => b,
                _ => 1.0 / (fan_in as f32).sqrt(),
            };
            let mut draw = |n: usize| -> Vec<f32> {
                (0..n).map(|_| rng.random_range(-bound..=bound)).collect()
            };
            let w = Var::from_tensor(&Tensor::from_vec(
                draw(fan_in * fan_out),
                (fan_in, fan_out),
                &DEVICE,
            )?)?;
            let b = Var::from_tensor(&Tensor::from_vec(draw(fan_out), fan_out, &DEVICE)?)?;
            layers.push((w, b));
        }
        Ok(Self {
            layers,
            hidden,
            output,
        })
    }

    /// Forward a batch `rows × in` to `rows × out`, tracking gradients of the
    /// parameters.
    pub fn forward(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        self.forward_with(x, |v| v.as_tensor().clone())
    }

    /// Forward with the parameters treated as constants: no gradient reaches them
    /// (gradients still flow to `x`). Cheaper; for targets, acting, and the DDPG actor
    /// loss through the critic.
    pub fn forward_frozen(&self, x: &Tensor) -> candle_core::Result<Tensor> {
        self.forward_with(x, Var::as_detached_tensor)
    }

    fn forward_with(
        &self,
        x: &Tensor,
        param: impl Fn(&Var) -> Tensor,
    ) -> candle_core::Result<Tensor> {
        let mut h = x.clone();
        let n = self.layers.len();
        for (k, (w, b)) in self.layers.iter().enumerate() {
            h = h.matmul(&param(w))?.broadcast_add(&param(b))?;
            h = if k + 1 == n {
                self.output.apply(h)?
            } else {
                self.hidden.apply(h)?
            };
        }
        Ok(h)
    }

    /// Forward one input vector (no gradients).
    pub fn forward_one(&self, x: &[f32]) -> candle_core::Result<Vec<f32>> {
        let t = Tensor::from_slice(x, (1, x.len()), &DEVICE)?;
        self.forward_frozen(&t)?.flatten_all()?.to_vec1()
    }

    /// The parameters, `w0, b0, w1, b1, …`.
    pub fn vars(&self) -> Vec<Var> {
        self.layers
            .iter()
            .flat_map(|(w, b)| [w.clone(), b.clone()])
            .collect()
    }

    /// Parameter names under `prefix`: `prefix.0.weight`, `prefix.0.bias`, ….
    pub fn names(&self, prefix: &str) -> Vec<String> {
        (0..self.layers.len())
            .flat_map(|k| [format!("{prefix}.{k}.weight"), format!("{prefix}.{k}.bias")])
            .collect()
    }

    /// A copy with its own parameters (for target networks).
    pub fn deep_clone(&self) -> candle_core::Result<Self> {
        let layers = self
            .layers
            .iter()
            .map(|(w, b)| {
                Ok((
                    Var::from_tensor(&w.as_tensor().copy()?)?,
                    Var::from_tensor(&b.as_tensor().copy()?)?,
                ))
            })
            .collect::<candle_core::Result<_>>()?;
        Ok(Self {
            layers,
            hidden: self.hidden,
            output: self.output,
        })
    }

    /// `self ← τ·online + (1-τ)·self`, the soft target update (τ = 1 copies).
    pub fn soft_update_from(&self, online: &Mlp, tau: f32) -> candle_core::Result<()> {
        for (t, s) in self.vars().iter().zip(online.vars()) {
            let new = if tau >= 1.0 {
                s.as_tensor().copy()?
            } else {
                let mut tv = flat(t.as_tensor())?;
                let sv = flat(s.as_tensor())?;
                for (a, b) in tv.iter_mut().zip(&sv) {
                    *a += tau * (b - *a);
                }
                Tensor::from_vec(tv, t.shape(), &DEVICE)?
            };
            t.set(&new)?;
        }
        Ok(())
    }
}

/// A tensor's values as one flat vector.
pub(crate) fn flat(t: &Tensor) -> candle_core::Result<Vec<f32>> {
    t.flatten_all()?.to_vec1::<f32>()
}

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

/// Adam (Kingma & Ba, with PyTorch's bias correction) over a fixed list of `Var`s,
/// with its moments kept as plain vectors so that they can be checkpointed.
#[derive(Debug, Clone)]
pub struct Adam {
    /// Hyperparameters.
    pub config: AdamConfig,
    vars: Vec<Var>,
    /// Updates done so far.
    pub t: u64,
    /// First moments, one per var.
    pub m: Vec<Vec<f32>>,
    /// Second moments, one per var.
    pub v: Vec<Vec<f32>>,
}

impl Adam {
    /// An optimiser for `vars` with zero moments.
    pub fn new(vars: Vec<Var>, config: AdamConfig) -> Self {
        let m: Vec<Vec<f32>> = vars.iter().map(|v| vec![0.0; v.elem_count()]).collect();
        Self {
            config,
            t: 0,
            v: m.clone(),
            m,
            vars,
        }
    }

    /// One update from the gradients of a loss. A var without gradient gets a zero
    /// gradient (its moments still decay).
    pub fn step(&mut self, grads: &GradStore) -> candle_core::Result<()> {
        let mut gs = Vec::with_capacity(self.vars.len());
        for var in &self.vars {
            gs.push(match grads.get(var.as_tensor()) {
                Some(g) => flat(g)?,
                None => vec![0.0; var.elem_count()],
            });
        }
        if let Some(max) = self.config.max_grad_norm {
            let norm = gs.iter().flatten().map(|g| g * g).sum::<f32>().sqrt();
            if norm > max {
                let s = max / (norm + 1e-6);
                gs.iter_mut().flatten().for_each(|g| *g *= s);
            }
        }
        self.t += 1;
        let c = self.config;
        let bc1 = 1.0 - c.beta1.powi(self.t as i32);
        let bc2 = 1.0 - c.beta2.powi(self.t as i32);
        let step = c.lr / bc1;
        let inv_bc2_sqrt = 1.0 / bc2.sqrt();
        for (k, var) in self.vars.iter().enumerate() {
            let mut p = flat(var.as_tensor())?;
            for (((p, m), v), &g) in p
                .iter_mut()
                .zip(self.m[k].iter_mut())
                .zip(self.v[k].iter_mut())
                .zip(&gs[k])
            {
                *m = c.beta1 * *m + (1.0 - c.beta1) * g;
                *v = c.beta2 * *v + (1.0 - c.beta2) * g * g;
                *p -= step * *m / (v.sqrt() * inv_bc2_sqrt + c.eps);
            }
            var.set(&Tensor::from_vec(p, var.shape(), &DEVICE)?)?;
        }
        Ok(())
    }
}

/// Scalar `f32` tensors as a vector (for losses).
pub(crate) fn scalar(t: &Tensor) -> candle_core::Result<f32> {
    t.to_dtype(DType::F32)?.to_vec0::<f32>()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn same_seed_same_weights_and_forward_matches_by_hand() {
        let a = Mlp::new(
            &[2, 3, 1],
            Activation::Relu,
            Activation::Identity,
            None,
            &mut ChaCha8Rng::seed_from_u64(4),
        )
        .unwrap();
        let b = Mlp::new(
            &[2, 3, 1],
            Activation::Relu,
            Activation::Identity,
            None,
            &mut ChaCha8Rng::seed_from_u64(4),
        )
        .unwrap();
        for (x, y) in a.vars().iter().zip(b.vars()) {
            assert_eq!(flat(x.as_tensor()).unwrap(), flat(y.as_tensor()).unwrap());
        }
        let v: Vec<Vec<f32>> = a
            .vars()
            .iter()
            .map(|v| flat(v.as_tensor()).unwrap())
            .collect();
        assert!(v[0].iter().all(|w| w.abs() <= 1.0 / 2f32.sqrt()));
        let x = [0.3f32, -0.7];
        let mut expect = v[3][0];
        for j in 0..3 {
            let h = (x[0] * v[0][j] + x[1] * v[0][3 + j] + v[1][j]).max(0.0);
            expect += h * v[2][j];
        }
        let got = a.forward_one(&x).unwrap()[0];
        assert!((got - expect).abs() < 1e-5, "{got} vs {expect}");
    }

    #[test]
    fn adam_minimises_a_quadratic_and_soft_update_interpolates() {
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let net = Mlp::new(
            &[1, 1],
            Activation::Relu,
            Activation::Identity,
            None,
            &mut rng,
        )
        .unwrap();
        let mut adam = Adam::new(
            net.vars(),
            AdamConfig {
                lr: 0.05,
                ..Default::default()
            },
        );
        let x = Tensor::from_slice(&[1.0f32, 2.0, -1.0], (3, 1), &DEVICE).unwrap();
        let y = Tensor::from_slice(&[3.0f32, 5.0, -1.0], (3, 1), &DEVICE).unwrap(); // y = 2x + 1
        for _ in 0..2000 {
            let loss = (net.forward(&x).unwrap() - &y)
                .unwrap()
                .sqr()
                .unwrap()
                .mean_all()
                .unwrap();
            adam.step(&loss.backward().unwrap()).unwrap();
        }
        let p: Vec<f32> = net
            .vars()
            .iter()
            .flat_map(|v| flat(v.as_tensor()).unwrap())
            .collect();
        assert!(
            (p[0] - 2.0).abs() < 1e-2 && (p[1] - 1.0).abs() < 1e-2,
            "{p:?}"
        );

        let target = Mlp::new(
            &[1, 1],
            Activation::Relu,
            Activation::Identity,
            None,
            &mut rng,
        )
        .unwrap();
        let before: Vec<f32> = target
            .vars()
            .iter()
            .flat_map(|v| flat(v.as_tensor()).unwrap())
            .collect();
        target.soft_update_from(&net, 0.25).unwrap();
        let after: Vec<f32> = target
            .vars()
            .iter()
            .flat_map(|v| flat(v.as_tensor()).unwrap())
            .collect();
        for i in 0..2 {
            assert!((after[i] - (0.75 * before[i] + 0.25 * p[i])).abs() < 1e-6);
        }
    }
}

/// Export to and import from checkpoint tensors.
mod persist {
    use std::path::Path;

    use super::*;
    use crate::checkpoint::{Checkpoint, CheckpointError, NamedTensor, WEIGHTS_FILE};
    use crate::error::TrainError;

    fn mismatch(dir: &Path, name: &str, want: &[usize], got: &[usize]) -> TrainError {
        TrainError::Checkpoint(CheckpointError::Weights {
            path: dir.join(WEIGHTS_FILE),
            reason: format!("tensor {name} has shape {got:?}, the network needs {want:?}"),
        })
    }

    impl Mlp {
        /// Append the parameters as `prefix.k.weight` / `prefix.k.bias`.
        pub fn export(&self, prefix: &str, out: &mut Vec<NamedTensor>) -> Result<(), TrainError> {
            for (name, var) in self.names(prefix).into_iter().zip(self.vars()) {
                out.push(NamedTensor {
                    name,
                    shape: var.dims().to_vec(),
                    data: flat(var.as_tensor())?,
                });
            }
            Ok(())
        }
        /// Overwrite the parameters from a checkpoint (shapes must match).
        pub fn import(
            &self,
            prefix: &str,
            ckpt: &Checkpoint,
            dir: &Path,
        ) -> Result<(), TrainError> {
            for (name, var) in self.names(prefix).into_iter().zip(self.vars()) {
                let t = ckpt.tensor(&name, dir)?;
                if t.shape != var.dims() {
                    return Err(mismatch(dir, &name, var.dims(), &t.shape));
                }
                var.set(&Tensor::from_slice(&t.data, var.shape(), &DEVICE)?)?;
            }
            Ok(())
        }
    }

    impl Adam {
        /// Append the moments as `prefix.m.k` / `prefix.v.k`.
        pub fn export(&self, prefix: &str, out: &mut Vec<NamedTensor>) {
            for (k, (m, v)) in self.m.iter().zip(&self.v).enumerate() {
                out.push(NamedTensor {
                    name: format!("{prefix}.m.{k}"),
                    shape: vec![m.len()],
                    data: m.clone(),
                });
                out.push(NamedTensor {
                    name: format!("{prefix}.v.{k}"),
                    shape: vec![v.len()],
                    data: v.clone(),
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
            for k in 0..self.m.len() {
                for (which, store) in [("m", &mut self.m[k]), ("v", &mut self.v[k])] {
                    let name = format!("{prefix}.{which}.{k}");
                    let tensor = ckpt.tensor(&name, dir)?;
                    if tensor.data.len() != store.len() {
                        return Err(mismatch(dir, &name, &[store.len()], &tensor.shape));
                    }
                    store.copy_from_slice(&tensor.data);
                }
            }
            self.t = t;
            Ok(())
        }
    }
}
