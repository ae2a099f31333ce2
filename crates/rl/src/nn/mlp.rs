//! The multilayer perceptron [`Mlp`]: seeded initialisation, its batched forward
//! and backward passes on a reusable [`Tape`], the soft target update, and its
//! checkpoint tensors.

use rand::Rng;
use wisemove_policy::{Activation, DenseMlp};

use super::kernel::{self, Epilogue, Init, Layout};
use crate::error::TrainError;

/// Outputs narrower than this use the dot-product kernel (a column block of
/// [`kernel::matmul`] would be mostly empty).
const NARROW: usize = 8;

/// Run `f` compiled for AVX2 where the CPU has it, else as it is: for the
/// elementwise loops of the passes (selects, multiplications, additions along
/// columns), which round the same at any vector width; the wider code only
/// takes fewer instructions.
#[inline(always)]
fn wide<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2")]
        unsafe fn avx2<R>(f: impl FnOnce() -> R) -> R {
            f()
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2.
            return unsafe { avx2(f) };
        }
    }
    f()
}

/// `activation` applied to `xs` in place: ReLU here as `x.max(0.0)`, the
/// expression of [`Activation::apply`], in [`wide`] code; the others by `apply`.
pub(crate) fn activate(activation: Activation, xs: &mut [f32]) {
    match activation {
        Activation::Relu => wide(
            #[inline(always)]
            || xs.iter_mut().for_each(|x| *x = x.max(0.0)),
        ),
        other => other.apply(xs),
    }
}

/// Turn the gradient with respect to the outputs `y` of `activation` into the
/// gradient with respect to its inputs, in place (from the outputs alone: ReLU's
/// derivative is `y > 0`, tanh's `1 - y²`), rows of `n` columns, and when
/// `bias_grad` is given sum each column of the result into it, rows in order
/// from zero (the bias gradient): one pass over `d` for both. ReLU, the hidden
/// layers' activation, runs in [`kernel::relu_backward`].
fn activation_backward(
    activation: Activation,
    y: &[f32],
    d: &mut [f32],
    n: usize,
    bias_grad: Option<&mut [f32]>,
) {
    if activation == Activation::Relu {
        return kernel::relu_backward(y, d, n, bias_grad);
    }
    wide(
        #[inline(always)]
        || {
            let tanh = |d: &mut f32, y: f32| *d *= 1.0 - y * y;
            match bias_grad {
                None => {
                    if activation == Activation::Tanh {
                        d.iter_mut().zip(y).for_each(|(d, &y)| tanh(d, y));
                    }
                }
                Some(gb) => {
                    let gb = &mut gb[..n];
                    gb.fill(0.0);
                    for (dr, yr) in d.chunks_exact_mut(n).zip(y.chunks_exact(n)) {
                        let row = dr.iter_mut().zip(yr).zip(gb.iter_mut());
                        if activation == Activation::Tanh {
                            row.for_each(|((d, &y), g)| {
                                tanh(d, y);
                                *g += *d;
                            });
                        } else {
                            row.for_each(|((d, _), g)| *g += *d);
                        }
                    }
                }
            }
        },
    )
}

/// A multilayer perceptron: affine layers with `hidden` activations between them and
/// `output` after the last. All parameters are one vector, layer by layer `W₀, b₀,
/// W₁, b₁, …`, each `W` stored `in × out` row-major so that a layer is `x·W + b`.
#[derive(Debug, Clone, PartialEq)]
pub struct Mlp {
    sizes: Vec<usize>,
    hidden: Activation,
    output: Activation,
    params: Vec<f32>,
}

/// The activations of one batch forward pass (kept for the backward pass) and the
/// backward pass's buffers. Reuse one per call site: nothing is allocated once
/// the buffers have grown to the batch size.
#[derive(Debug, Clone, Default)]
pub struct Tape {
    rows: usize,
    /// `acts[0]` the input, `acts[l + 1]` the output of layer `l`.
    acts: Vec<Vec<f32>>,
    dz: Vec<f32>,
    dprev: Vec<f32>,
    scratch: Vec<f32>,
}

impl Tape {
    /// The output of the last forward pass, `rows × out` row-major.
    pub fn output(&self) -> &[f32] {
        self.acts.last().map_or(&[], |v| &v[..])
    }

    /// The input of the next [`Mlp::forward_input`], for the caller to fill
    /// (`rows × in` row-major); it holds the input of the last forward pass until
    /// then, so that another network of the same input size can run on it.
    pub fn input_mut(&mut self) -> &mut Vec<f32> {
        if self.acts.is_empty() {
            self.acts.push(Vec::new());
        }
        &mut self.acts[0]
    }

    /// The input (as [`Tape::input_mut`]) and the output (as [`Tape::output`])
    /// of the last forward pass at once, to build the next input from both.
    pub fn input_and_output(&mut self) -> (&mut Vec<f32>, &[f32]) {
        if self.acts.len() < 2 {
            self.acts.resize_with(2, Vec::new);
        }
        let (first, rest) = self.acts.split_at_mut(1);
        (&mut first[0], &rest[rest.len() - 1][..])
    }
}

fn resized(v: &mut Vec<f32>, n: usize) -> &mut [f32] {
    v.resize(n, 0.0);
    &mut v[..n]
}

/// The first `n` entries of a work buffer whose callers overwrite what they use,
/// grown when too short but never shrunk: the tape's scratch alternates between
/// a narrow layer's few weights and a 64×64 transpose, the backward pass's
/// gradient buffers between an output's width and a hidden layer's, and
/// `resize` zero-filled the 16 KB again at every growth (memset, ~1 % of a
/// driving step).
fn at_least(v: &mut Vec<f32>, n: usize) -> &mut [f32] {
    if v.len() < n {
        v.resize(n, 0.0);
    }
    &mut v[..n]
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
    ) -> Result<Self, TrainError> {
        if sizes.len() < 2 || sizes.contains(&0) {
            return Err(TrainError::Config(format!(
                "an MLP needs at least an input and an output size, all positive; got {sizes:?}"
            )));
        }
        let mut params = Vec::new();
        for (k, pair) in sizes.windows(2).enumerate() {
            let (fan_in, fan_out) = (pair[0], pair[1]);
            let last = k + 2 == sizes.len();
            let bound = match (last, final_init) {
                (true, Some(b)) => b,
                _ => 1.0 / (fan_in as f32).sqrt(),
            };
            for _ in 0..fan_in * fan_out + fan_out {
                params.push(rng.random_range(-bound..=bound));
            }
        }
        Ok(Self {
            sizes: sizes.to_vec(),
            hidden,
            output,
            params,
        })
    }

    /// Layer sizes, input first.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// Number of layers.
    pub fn num_layers(&self) -> usize {
        self.sizes.len() - 1
    }

    /// Input length.
    pub fn input_len(&self) -> usize {
        self.sizes[0]
    }

    /// Output length.
    pub fn output_len(&self) -> usize {
        self.sizes[self.sizes.len() - 1]
    }

    /// All parameters, `W₀, b₀, W₁, b₁, …`.
    pub fn params(&self) -> &[f32] {
        &self.params
    }

    /// All parameters, writable (an optimiser's view).
    pub fn params_mut(&mut self) -> &mut [f32] {
        &mut self.params
    }

    /// Offsets of layer `l`'s weight and bias in [`Mlp::params`].
    fn offsets(&self, l: usize) -> (usize, usize) {
        let mut off = 0;
        for pair in self.sizes.windows(2).take(l) {
            off += pair[0] * pair[1] + pair[1];
        }
        (off, off + self.sizes[l] * self.sizes[l + 1])
    }

    /// Layer `l`'s weight (`in × out` row-major) and bias.
    pub fn layer(&self, l: usize) -> (&[f32], &[f32]) {
        let (w, b) = self.offsets(l);
        let n = self.sizes[l + 1];
        (&self.params[w..b], &self.params[b..b + n])
    }

    /// The activation between layers.
    pub fn hidden_activation(&self) -> Activation {
        self.hidden
    }

    /// The activation after the last layer.
    pub fn output_activation(&self) -> Activation {
        self.output
    }

    pub(super) fn activation(&self, l: usize) -> Activation {
        if l + 1 == self.num_layers() {
            self.output
        } else {
            self.hidden
        }
    }

    /// Forward a batch `x` (`rows × in` row-major); returns `rows × out`. The
    /// activations stay on `tape` for [`Mlp::backward`].
    pub fn forward<'t>(&self, x: &[f32], rows: usize, tape: &'t mut Tape) -> &'t [f32] {
        assert_eq!(x.len(), rows * self.input_len(), "input is rows × in");
        let input = tape.input_mut();
        input.clear();
        input.extend_from_slice(x);
        self.forward_input(rows, tape)
    }

    /// [`Mlp::forward`] of the input already on `tape` ([`Tape::input_mut`]),
    /// without copying it there.
    pub fn forward_input<'t>(&self, rows: usize, tape: &'t mut Tape) -> &'t [f32] {
        assert!(
            tape.acts.first().map_or(0, Vec::len) >= rows * self.input_len(),
            "the tape's input is rows × in"
        );
        let layers = self.num_layers();
        tape.rows = rows;
        tape.acts.resize_with(layers + 1, Vec::new);
        for l in 0..layers {
            let (k, n) = (self.sizes[l], self.sizes[l + 1]);
            let (w, b) = self.layer(l);
            let (done, rest) = tape.acts.split_at_mut(l + 1);
            let input = &done[l][..rows * k];
            let out = resized(&mut rest[0], rows * n);
            let act = self.activation(l);
            if n >= NARROW {
                // ReLU in the kernel's registers, before the store (no pass over
                // the output); the other activations after
                let (epi, after) = match act {
                    Activation::Relu => (Epilogue::Relu, None),
                    other => (Epilogue::None, Some(other)),
                };
                let shape = (rows, k, n);
                kernel::matmul_then(
                    out,
                    input,
                    Layout::RowMajor,
                    w,
                    shape,
                    Init::Row(b),
                    epi,
                    None,
                );
                if let Some(a) = after {
                    activate(a, out);
                }
            } else {
                let wt = at_least(&mut tape.scratch, n * k);
                kernel::transpose(w, (k, n), wt);
                kernel::matmul_dot(out, input, wt, (rows, k, n), Init::Row(b));
                activate(act, out);
            }
        }
        tape.output()
    }

    /// Backward pass of the last [`Mlp::forward`] on `tape`, from `d_out`, the
    /// gradient of the loss with respect to the outputs (`rows × out`). Writes the
    /// parameter gradients into `grads` (laid out as [`Mlp::params`]; overwritten)
    /// and the gradient with respect to the input into `d_input` (`rows × in`),
    /// each when given.
    pub fn backward(
        &self,
        tape: &mut Tape,
        d_out: &[f32],
        grads: Option<&mut [f32]>,
        d_input: Option<&mut [f32]>,
    ) {
        self.backward_input_cols(tape, d_out, grads, d_input, 0..self.input_len());
    }

    /// [`Mlp::backward`], but the input gradient only for the input columns `cols`
    /// (`d_input` is `rows × cols.len()`): the same numbers as those columns of the
    /// full input gradient, without the products of the others (DDPG's actor step
    /// needs the critic's gradient with respect to the action columns only).
    pub fn backward_input_cols(
        &self,
        tape: &mut Tape,
        d_out: &[f32],
        mut grads: Option<&mut [f32]>,
        mut d_input: Option<&mut [f32]>,
        cols: std::ops::Range<usize>,
    ) {
        assert!(cols.start <= cols.end && cols.end <= self.input_len());
        let rows = tape.rows;
        let layers = self.num_layers();
        assert_eq!(tape.acts.len(), layers + 1, "forward before backward");
        assert_eq!(d_out.len(), rows * self.output_len());
        if let Some(g) = &grads {
            assert_eq!(g.len(), self.params.len());
        }
        let Tape {
            acts,
            dz,
            dprev,
            scratch,
            ..
        } = tape;
        // (not truncated to `d_out`: dz and dprev swap, and a short one would be
        // zero-filled again when it grows)
        at_least(dz, d_out.len()).copy_from_slice(d_out);
        // dZ of this layer has its activation's derivative applied and its bias
        // gradient written already (by the kernel's epilogue)
        let mut finished = false;
        for l in (0..layers).rev() {
            let (k, n) = (self.sizes[l], self.sizes[l + 1]);
            let (x, y) = (&acts[l][..rows * k], &acts[l + 1][..rows * n]);
            let dzl = &mut dz[..rows * n];
            let act = self.activation(l);
            match grads.as_deref_mut() {
                None if !finished => activation_backward(act, y, dzl, n, None),
                None => {}
                Some(g) => {
                    let (wo, bo) = self.offsets(l);
                    let (gw, gb) = g[wo..bo + n].split_at_mut(k * n);
                    // the activation's derivative, and the bias gradient (rows in
                    // order, each column its own sum), in one pass, unless the
                    // product that made dZ did both
                    if !finished {
                        activation_backward(act, y, dzl, n, Some(gb));
                    }
                    let dzl = &dz[..rows * n];
                    if n >= NARROW {
                        // dW = Xᵀ·dZ
                        kernel::matmul(gw, x, Layout::Transposed, dzl, (k, rows, n), Init::Zero);
                    } else {
                        // dWᵀ = dZᵀ·X, then transposed (narrow outputs)
                        let gwt = at_least(scratch, n * k);
                        kernel::matmul(gwt, dzl, Layout::Transposed, x, (n, rows, k), Init::Zero);
                        kernel::transpose(gwt, (n, k), gw);
                    }
                }
            }
            let dzl = &dz[..rows * n];
            if l == 0 && d_input.is_none() {
                break;
            }
            // dX = dZ·Wᵀ
            let (w, _) = self.layer(l);
            if l == 0 {
                // only the columns asked for: the rows `cols` of W
                let nc = cols.len();
                let di = d_input.as_deref_mut().expect("d_input, or the loop ended");
                assert_eq!(di.len(), rows * nc, "d_input is rows × cols");
                let wsub = &w[cols.start * n..cols.end * n];
                if k >= NARROW {
                    let wt = at_least(scratch, n * nc);
                    kernel::transpose(wsub, (nc, n), wt);
                    kernel::matmul(di, dzl, Layout::RowMajor, wt, (rows, n, nc), Init::Zero);
                } else {
                    kernel::matmul_dot(di, dzl, wsub, (rows, n, nc), Init::Zero);
                }
                break;
            }
            let dp = at_least(dprev, rows * k);
            finished = false;
            if k >= NARROW {
                let wt = at_least(scratch, n * k);
                kernel::transpose(w, (k, n), wt);
                let shape = (rows, n, k);
                if self.activation(l - 1) == Activation::Relu {
                    // layer l-1's ReLU derivative (from its outputs, this layer's
                    // inputs `x`) and bias gradient in the kernel's epilogue
                    let gb = grads.as_deref_mut().map(|g| {
                        let (_, bo) = self.offsets(l - 1);
                        &mut g[bo..bo + k]
                    });
                    let epi = Epilogue::ReluBackward(x);
                    kernel::matmul_then(dp, dzl, Layout::RowMajor, wt, shape, Init::Zero, epi, gb);
                    finished = true;
                } else {
                    kernel::matmul(dp, dzl, Layout::RowMajor, wt, shape, Init::Zero);
                }
            } else {
                kernel::matmul_dot(dp, dzl, w, (rows, n, k), Init::Zero);
            }
            std::mem::swap(dz, dprev);
        }
    }

    /// Floating-point operations of the products of [`Mlp::forward`] on `rows`
    /// rows: `2·rows·in·out` per layer (one multiply and one add per term; the
    /// bias, activations and copies are not counted).
    pub fn forward_flops(&self, rows: usize) -> u64 {
        self.sizes
            .windows(2)
            .map(|p| 2 * (rows * p[0] * p[1]) as u64)
            .sum()
    }

    /// Floating-point operations of the products of [`Mlp::backward`] on `rows`
    /// rows: the weight gradients when `grads`, the gradient with respect to the
    /// hidden layers' inputs, and that with respect to `input_cols` of the
    /// network's input (0 for none), as [`Mlp::forward_flops`] counts them.
    pub fn backward_flops(&self, rows: usize, grads: bool, input_cols: usize) -> u64 {
        let mut f = 0;
        for (l, p) in self.sizes.windows(2).enumerate() {
            let (k, n) = (p[0] as u64, p[1] as u64);
            let r = rows as u64;
            if grads {
                f += 2 * r * k * n;
            }
            f += 2 * r * n * if l == 0 { input_cols as u64 } else { k };
        }
        f
    }

    /// Forward one input vector (for acting and evaluation; allocates its result).
    pub fn forward_one(&self, x: &[f32]) -> Result<Vec<f32>, TrainError> {
        if x.len() != self.input_len() {
            return Err(TrainError::Config(format!(
                "network input has {} entries, the network takes {}",
                x.len(),
                self.input_len()
            )));
        }
        thread_local! {
            /// The tape of [`Mlp::forward_one`], reused: an evaluation forwards one
            /// row per step, and a fresh tape was four allocations each time.
            static ONE: std::cell::RefCell<Tape> = std::cell::RefCell::new(Tape::default());
        }
        Ok(ONE.with(|t| self.forward(x, 1, &mut t.borrow_mut()).to_vec()))
    }

    /// A copy of the network for inference (the forward pass of policy files,
    /// [`DenseMlp`]): same layers, same activations.
    pub fn to_dense(&self) -> DenseMlp {
        let mut tensors = Vec::new();
        self.export("net", &mut tensors);
        let mut it = tensors.into_iter();
        let mut pairs = Vec::with_capacity(self.num_layers());
        while let (Some(w), Some(b)) = (it.next(), it.next()) {
            pairs.push((w, b));
        }
        DenseMlp::from_tensors(pairs, self.hidden, self.output)
            .expect("an MLP's layers chain, and it has at least one")
    }

    /// Parameter names under `prefix`: `prefix.0.weight`, `prefix.0.bias`, ….
    pub fn names(&self, prefix: &str) -> Vec<String> {
        (0..self.num_layers())
            .flat_map(|k| [format!("{prefix}.{k}.weight"), format!("{prefix}.{k}.bias")])
            .collect()
    }

    /// `self ← τ·online + (1-τ)·self`, the soft target update (τ ≥ 1 copies).
    pub fn soft_update_from(&mut self, online: &Mlp, tau: f32) {
        assert_eq!(self.params.len(), online.params.len());
        if tau >= 1.0 {
            self.params.copy_from_slice(&online.params);
        } else {
            // AVX2 where there is: subtraction, multiplication and addition round
            // the same at any width (not fused: the expression is kept as it is)
            wide(
                #[inline(always)]
                || {
                    for (t, &s) in self.params.iter_mut().zip(&online.params) {
                        *t += tau * (s - *t);
                    }
                },
            );
        }
    }
}

/// Export to and import from checkpoint tensors.
mod persist {
    use std::path::Path;

    use super::*;
    use crate::checkpoint::{Checkpoint, NamedTensor};
    use crate::nn::mismatch;

    impl Mlp {
        /// Append the parameters as `prefix.k.weight` (`[in, out]`) / `prefix.k.bias`
        /// (`[out]`).
        pub fn export(&self, prefix: &str, out: &mut Vec<NamedTensor>) {
            for l in 0..self.num_layers() {
                let (w, b) = self.layer(l);
                let (k, n) = (self.sizes[l], self.sizes[l + 1]);
                out.push(NamedTensor {
                    name: format!("{prefix}.{l}.weight"),
                    shape: vec![k, n],
                    data: w.to_vec(),
                });
                out.push(NamedTensor {
                    name: format!("{prefix}.{l}.bias"),
                    shape: vec![n],
                    data: b.to_vec(),
                });
            }
        }

        /// Overwrite the parameters from a checkpoint (shapes must match).
        pub fn import(
            &mut self,
            prefix: &str,
            ckpt: &Checkpoint,
            dir: &Path,
        ) -> Result<(), TrainError> {
            for l in 0..self.num_layers() {
                let (k, n) = (self.sizes[l], self.sizes[l + 1]);
                let (wo, bo) = self.offsets(l);
                for (name, shape, off) in [
                    (format!("{prefix}.{l}.weight"), vec![k, n], wo),
                    (format!("{prefix}.{l}.bias"), vec![n], bo),
                ] {
                    let t = ckpt.tensor(&name, dir)?;
                    if t.shape != shape || t.data.len() != shape.iter().product::<usize>() {
                        return Err(mismatch(dir, &name, &shape, &t.shape));
                    }
                    self.params[off..off + t.data.len()].copy_from_slice(&t.data);
                }
            }
            Ok(())
        }
    }
}
