//! A network's weights on plain vectors and its inference forward pass.
//!
//! # Forward by hand
//!
//! MCTS runs policies inside its rollouts, once per simulated world step, so acting
//! must be cheap. Measured on the development machine (release, one thread,
//! 82 → 64 → 64 → 2 actor, one observation, 20,000 calls) when the learners' networks
//! were still candle tensors: candle's forward of one observation (tensor from slice,
//! three matmuls, broadcast adds, activations, `to_vec1`) cost 5.3 µs per call, more
//! than two world steps (the world's target is 2 µs a step); the plain-`Vec<f32>`
//! forward here costs 0.96 µs. So a policy's weights are copied once into a
//! [`DenseMlp`] and the forward is written out. `wisemove_rl` tests that it equals
//! the learners' own forward pass (`Mlp::to_dense`).

use wisemove_host::tensors::NamedTensor;

use crate::Activation;

/// Widest layer (inputs included) whose forward pass runs on stack buffers.
pub const STACK_WIDTH: usize = 256;

/// A dense MLP on plain vectors: affine layers `x·W + b` (each `W` `in × out`
/// row-major) with the `hidden` activation between them and `output` after the
/// last.
#[derive(Clone, Debug, PartialEq)]
pub struct DenseMlp {
    layers: Vec<DenseLayer>,
    hidden: Activation,
    output: Activation,
    width: usize,
}

#[derive(Clone, Debug, PartialEq)]
struct DenseLayer {
    w: Vec<f32>,
    b: Vec<f32>,
    fan_in: usize,
    fan_out: usize,
}

impl DenseLayer {
    /// `h = b + Σᵢ xᵢ·Wᵢ` over the inputs `xᵢ ≠ 0` in index order, each term
    /// `xᵢ * wᵢⱼ` rounded and then added (no fused multiply-add): the arithmetic
    /// every shipped policy was evaluated with, so its figures stay as published.
    /// The AVX path does exactly these operations, eight columns per instruction.
    fn affine(&self, x: &[f32], h: &mut [f32]) {
        debug_assert!(x.len() == self.fan_in && h.len() == self.fan_out);
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU supports AVX, the feature `affine_avx` is compiled for.
            return unsafe { x86::affine_avx(self, x, h) };
        }
        self.affine_portable(x, h, 0);
    }

    /// [`DenseLayer::affine`] of the columns from `first` on, one at a time.
    fn affine_portable(&self, x: &[f32], h: &mut [f32], first: usize) {
        let n = self.fan_out;
        h[first..].copy_from_slice(&self.b[first..]);
        for (i, &xi) in x.iter().enumerate() {
            if xi != 0.0 {
                let row = &self.w[i * n + first..(i + 1) * n];
                for (hj, wij) in h[first..].iter_mut().zip(row) {
                    *hj += xi * wij;
                }
            }
        }
    }
}

/// The AVX version of [`DenseLayer::affine`].
///
/// A layer's outputs stay in registers across all its inputs, 64 columns (eight
/// 8-lane accumulators) at a time; the loop over the inputs is the portable one,
/// so every column gets the same additions in the same order. Measured on the
/// development machine (AMD EPYC, one thread): the portable loop kept the outputs
/// in memory (a load and a store per input and column) and the forward pass of an
/// 82 → 64 → 64 → 2 actor took most of a learned option's evaluation
/// (`DenseMlp::forward_into` 45 % of the cycles); see docs/benchmark.md,
/// "Acting with a learned policy", for the figures.
#[cfg(target_arch = "x86_64")]
mod x86 {
    use std::arch::x86_64::*;

    use super::DenseLayer;

    /// [`DenseLayer::affine`]: blocks of 64 columns, then of 8, then the last
    /// (fewer than 8) columns by the portable loop.
    #[target_feature(enable = "avx")]
    pub(super) unsafe fn affine_avx(layer: &DenseLayer, x: &[f32], h: &mut [f32]) {
        let n = layer.fan_out;
        assert!(x.len() == layer.fan_in && h.len() == n && layer.b.len() == n);
        assert_eq!(layer.w.len(), layer.fan_in * n);
        let mut c0 = 0;
        while c0 + 64 <= n {
            block::<8>(layer, x, h, c0);
            c0 += 64;
        }
        while c0 + 8 <= n {
            block::<1>(layer, x, h, c0);
            c0 += 8;
        }
        if c0 < n {
            layer.affine_portable(x, h, c0);
        }
    }

    /// Columns `c0 .. c0 + 8·V` of `h`, in `V` accumulators. Every load and store
    /// lies within `b`, `h` or row `i < fan_in` of `w` (`fan_in × n`), since
    /// `c0 + 8·V ≤ n` (checked by the caller's loop bounds and asserts).
    #[inline(always)]
    unsafe fn block<const V: usize>(layer: &DenseLayer, x: &[f32], h: &mut [f32], c0: usize) {
        let n = layer.fan_out;
        debug_assert!(c0 + 8 * V <= n);
        let mut acc = [_mm256_setzero_ps(); V];
        for (v, a) in acc.iter_mut().enumerate() {
            *a = _mm256_loadu_ps(layer.b.as_ptr().add(c0 + 8 * v));
        }
        let w = layer.w.as_ptr();
        for (i, &xi) in x.iter().enumerate() {
            if xi != 0.0 {
                let xv = _mm256_set1_ps(xi);
                let row = w.add(i * n + c0);
                for (v, a) in acc.iter_mut().enumerate() {
                    // rounded product, then the rounded sum: as `*h += x * w`
                    *a = _mm256_add_ps(*a, _mm256_mul_ps(xv, _mm256_loadu_ps(row.add(8 * v))));
                }
            }
        }
        for (v, a) in acc.iter().enumerate() {
            _mm256_storeu_ps(h.as_mut_ptr().add(c0 + 8 * v), *a);
        }
    }
}

impl DenseMlp {
    /// From `(weight in×out, bias)` tensors in layer order; errors when there is no
    /// layer or the shapes do not chain.
    pub fn from_tensors(
        tensors: Vec<(NamedTensor, NamedTensor)>,
        hidden: Activation,
        output: Activation,
    ) -> Result<DenseMlp, String> {
        let mut layers = Vec::with_capacity(tensors.len());
        for (w, b) in tensors {
            let (fan_in, fan_out) = match w.shape[..] {
                [i, o] => (i, o),
                _ => return Err(format!("{} has shape {:?}, expected 2-D", w.name, w.shape)),
            };
            if w.data.len() != fan_in * fan_out {
                return Err(format!(
                    "{} holds {} values, its shape {:?} needs {}",
                    w.name,
                    w.data.len(),
                    w.shape,
                    fan_in * fan_out
                ));
            }
            if b.shape != [fan_out] || b.data.len() != fan_out {
                return Err(format!(
                    "{} has shape {:?}, expected [{fan_out}]",
                    b.name, b.shape
                ));
            }
            if let Some(prev) = layers.last().map(|l: &DenseLayer| l.fan_out) {
                if prev != fan_in {
                    return Err(format!(
                        "{} takes {fan_in} inputs, the previous layer gives {prev}",
                        w.name
                    ));
                }
            }
            layers.push(DenseLayer {
                w: w.data,
                b: b.data,
                fan_in,
                fan_out,
            });
        }
        if layers.is_empty() {
            return Err("no layers".into());
        }
        let width = layers
            .iter()
            .map(|l| l.fan_in.max(l.fan_out))
            .max()
            .unwrap_or(0);
        Ok(DenseMlp {
            layers,
            hidden,
            output,
            width,
        })
    }

    /// Input length.
    pub fn input_len(&self) -> usize {
        self.layers[0].fan_in
    }

    /// Output length.
    pub fn output_len(&self) -> usize {
        self.layers[self.layers.len() - 1].fan_out
    }

    /// The activation between layers.
    pub fn hidden_activation(&self) -> Activation {
        self.hidden
    }

    /// The activation after the last layer.
    pub fn output_activation(&self) -> Activation {
        self.output
    }

    /// The forward pass of one input into `out` (length [`Self::output_len`]).
    /// Inputs shorter or longer than [`Self::input_len`] use the common prefix
    /// (missing inputs are zero).
    ///
    /// Planners call this on every simulated step, so networks up to
    /// [`STACK_WIDTH`] wide use two stack buffers and allocate nothing.
    pub fn forward_into(&self, x: &[f32], out: &mut [f32]) {
        if self.width <= STACK_WIDTH {
            let (mut a, mut b) = ([0.0f32; STACK_WIDTH], [0.0f32; STACK_WIDTH]);
            self.forward_with(x, out, &mut a[..self.width], &mut b[..self.width]);
        } else {
            let (mut a, mut b) = (vec![0.0f32; self.width], vec![0.0f32; self.width]);
            self.forward_with(x, out, &mut a, &mut b);
        }
    }

    /// The forward pass with two scratch buffers as wide as the widest layer.
    fn forward_with<'s>(
        &self,
        x: &[f32],
        out: &mut [f32],
        mut a: &'s mut [f32],
        mut b: &'s mut [f32],
    ) {
        let n = x.len().min(self.input_len());
        a[..n].copy_from_slice(&x[..n]);
        a[n..self.input_len()].iter_mut().for_each(|v| *v = 0.0);
        let last = self.layers.len() - 1;
        for (k, l) in self.layers.iter().enumerate() {
            let h = &mut b[..l.fan_out];
            l.affine(&a[..l.fan_in], h);
            (if k == last { self.output } else { self.hidden }).apply(h);
            std::mem::swap(&mut a, &mut b);
        }
        let m = out.len().min(self.output_len());
        out[..m].copy_from_slice(&a[..m]);
    }

    /// The forward pass of one input.
    pub fn forward(&self, x: &[f32]) -> Vec<f32> {
        let mut out = vec![0.0; self.output_len()];
        self.forward_into(x, &mut out);
        out
    }

    /// The layers as a policy file stores them: `net.K.weight` (`[in, out]`) and
    /// `net.K.bias` (`[out]`), in layer order.
    pub(crate) fn tensors(&self) -> Vec<NamedTensor> {
        self.layers
            .iter()
            .enumerate()
            .flat_map(|(k, l)| {
                [
                    NamedTensor {
                        name: format!("net.{k}.weight"),
                        shape: vec![l.fan_in, l.fan_out],
                        data: l.w.clone(),
                    },
                    NamedTensor {
                        name: format!("net.{k}.bias"),
                        shape: vec![l.fan_out],
                        data: l.b.clone(),
                    },
                ]
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tensor(name: &str, shape: Vec<usize>, data: Vec<f32>) -> NamedTensor {
        NamedTensor {
            name: name.into(),
            shape,
            data,
        }
    }

    /// `k` layers of `sizes`, weights `w_ij = (i - j) / 10`, biases `j / 10 - 0.2`.
    fn ramp(sizes: &[usize], hidden: Activation, output: Activation) -> DenseMlp {
        let pairs = sizes
            .windows(2)
            .enumerate()
            .map(|(k, s)| {
                let w = (0..s[0] * s[1])
                    .map(|ij| ((ij / s[1]) as f32 - (ij % s[1]) as f32) / 10.0)
                    .collect();
                let b = (0..s[1]).map(|j| j as f32 / 10.0 - 0.2).collect();
                (
                    tensor(&format!("net.{k}.weight"), vec![s[0], s[1]], w),
                    tensor(&format!("net.{k}.bias"), vec![s[1]], b),
                )
            })
            .collect();
        DenseMlp::from_tensors(pairs, hidden, output).unwrap()
    }

    #[test]
    fn the_forward_pass_is_affine_layers_and_activations() {
        // 2 → 2 → 1: W0 = [[0, -0.1], [0.1, 0]], b0 = [-0.2, -0.1];
        // W1 = [[0], [0.1]], b1 = [-0.2]
        let net = ramp(&[2, 2, 1], Activation::Relu, Activation::Tanh);
        let x = [3.0f32, 5.0];
        let h = [
            (3.0f32 * 0.0 + 5.0 * 0.1 - 0.2).max(0.0),
            (3.0f32 * -0.1 + 5.0 * 0.0 - 0.1).max(0.0),
        ];
        let want = (h[0] * 0.0 + h[1] * 0.1 - 0.2).tanh();
        let got = net.forward(&x);
        assert_eq!(got.len(), 1);
        assert!((got[0] - want).abs() < 1e-6, "{got:?} vs {want}");
        // a shorter input is padded with zeros, a longer one cut
        assert_eq!(net.forward(&[3.0]), net.forward(&[3.0, 0.0]));
        assert_eq!(net.forward(&[3.0, 5.0, 9.0]), got);
    }

    #[test]
    fn stack_and_heap_buffers_give_the_same_outputs() {
        // the same first layers, once within STACK_WIDTH and once wider
        let narrow = ramp(&[6, 5, 3], Activation::Relu, Activation::Identity);
        let wide = ramp(
            &[6, STACK_WIDTH + 7, 3],
            Activation::Relu,
            Activation::Identity,
        );
        assert!(narrow.width <= STACK_WIDTH && wide.width > STACK_WIDTH);
        let x = [0.5f32, -1.0, 2.0, 0.0, 1.5, -0.25];
        let out = wide.forward(&x);
        assert_eq!(out.len(), 3);
        assert!(out.iter().all(|v| v.is_finite()));
        // the wide network, evaluated by hand
        let h: Vec<f32> = (0..STACK_WIDTH + 7)
            .map(|j| {
                let s: f32 = x
                    .iter()
                    .enumerate()
                    .map(|(i, xi)| xi * (i as f32 - j as f32) / 10.0)
                    .sum();
                (s + j as f32 / 10.0 - 0.2).max(0.0)
            })
            .collect();
        for (j, o) in out.iter().enumerate() {
            let s: f32 = h
                .iter()
                .enumerate()
                .map(|(i, hi)| hi * (i as f32 - j as f32) / 10.0)
                .sum();
            let want = s + j as f32 / 10.0 - 0.2;
            assert!(
                (o - want).abs() <= 1e-3 * want.abs().max(1.0),
                "{o} vs {want}"
            );
        }
        assert_eq!(narrow.forward(&x).len(), 3);
    }

    /// Values in [-2, 2) from a fixed LCG, about a third of them exactly ±0.
    fn values(state: &mut u64, n: usize) -> Vec<f32> {
        (0..n)
            .map(|_| {
                *state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                let u = (*state >> 40) as f32 / (1u64 << 24) as f32;
                match *state >> 30 & 7 {
                    0 => 0.0,
                    1 => -0.0,
                    _ => 4.0 * u - 2.0,
                }
            })
            .collect()
    }

    #[test]
    fn every_path_of_a_layer_does_the_portable_loops_operations_bit_for_bit() {
        let mut state = 7;
        for fan_out in [1, 2, 5, 7, 8, 9, 16, 63, 64, 65, 72, 130] {
            for fan_in in [1, 3, 82] {
                let layer = DenseLayer {
                    w: values(&mut state, fan_in * fan_out),
                    b: values(&mut state, fan_out),
                    fan_in,
                    fan_out,
                };
                let x = values(&mut state, fan_in);
                let mut want = vec![f32::NAN; fan_out];
                layer.affine_portable(&x, &mut want, 0);
                let mut got = vec![f32::NAN; fan_out];
                layer.affine(&x, &mut got);
                let bits = |v: &[f32]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&got), bits(&want), "{fan_in} -> {fan_out}");
                // and the portable loop is the sum it documents
                for (j, w) in want.iter().enumerate() {
                    let mut s = layer.b[j];
                    for (i, xi) in x.iter().enumerate() {
                        if *xi != 0.0 {
                            s += xi * layer.w[i * fan_out + j];
                        }
                    }
                    assert_eq!(s.to_bits(), w.to_bits());
                }
            }
        }
    }

    #[test]
    fn shapes_that_do_not_chain_are_refused() {
        let w = |k: usize, i: usize, o: usize| {
            tensor(&format!("net.{k}.weight"), vec![i, o], vec![0.0; i * o])
        };
        let b = |k: usize, o: usize| tensor(&format!("net.{k}.bias"), vec![o], vec![0.0; o]);
        let (relu, id) = (Activation::Relu, Activation::Identity);
        let err =
            DenseMlp::from_tensors(vec![(w(0, 3, 4), b(0, 4)), (w(1, 5, 2), b(1, 2))], relu, id)
                .unwrap_err();
        assert!(
            err.contains("net.1.weight takes 5 inputs, the previous layer gives 4"),
            "{err}"
        );
        let err = DenseMlp::from_tensors(vec![(w(0, 3, 4), b(0, 3))], relu, id).unwrap_err();
        assert!(
            err.contains("net.0.bias has shape [3], expected [4]"),
            "{err}"
        );
        let flat = tensor("net.0.weight", vec![12], vec![0.0; 12]);
        let err = DenseMlp::from_tensors(vec![(flat, b(0, 4))], relu, id).unwrap_err();
        assert!(err.contains("expected 2-D"), "{err}");
        let short = tensor("net.0.weight", vec![3, 4], vec![0.0; 11]);
        let err = DenseMlp::from_tensors(vec![(short, b(0, 4))], relu, id).unwrap_err();
        assert!(err.contains("holds 11 values"), "{err}");
        assert_eq!(
            DenseMlp::from_tensors(vec![], relu, id).unwrap_err(),
            "no layers"
        );
    }
}
