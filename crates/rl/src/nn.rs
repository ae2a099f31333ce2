//! Networks for the learners: an MLP with seeded initialisation, its batched forward
//! and backward passes, Adam with checkpointable moments, and target-network updates,
//! all on plain `f32` slices.
//!
//! # Why not candle here (measured; see docs/learners.md)
//!
//! The networks were candle `Var`s with autograd until the DDPG benchmark was
//! profiled (`perf record` of `wisemove bench ddpg`, and a per-phase timer of one
//! update, 2×64 MLPs, batch 64, one core; the machine shared with other jobs):
//!
//! | candle DDPG update, per phase | µs | share |
//! |---|---|---|
//! | minibatch sample + tensors | 11 | 1 % |
//! | target actor + critic forward | 53 | 7 % |
//! | critic forward + loss | 24 | 3 % |
//! | critic backward | 186 | 24 % |
//! | critic Adam | 65 | 8 % |
//! | actor forward + critic forward + backward | 371 | 47 % |
//! | actor Adam | 68 | 9 % |
//! | soft target updates | 15 | 2 % |
//! | total | 793 | |
//!
//! `perf` put the gemm micro-kernels, the only arithmetic that matters, at about
//! 20 % of the cycles; the rest went to candle's per-op machinery (strided copies
//! and elementwise maps 27 %, malloc/free and page faults about 15 %, `Arc` drops,
//! gradient-store hashing) and to moving every parameter out of and back into a
//! tensor for Adam (12 %). An update is about 5.6 MFLOP in ~80 small ops, so the
//! per-op overhead, not the matmuls, bounds the speed: candle is the obstacle for
//! one-update-per-step training at this size. The hot path is therefore written
//! out here: the layers' matrices live in one flat parameter vector, a forward pass
//! records its activations on a reusable [`Tape`], the backward pass computes
//! weight, bias and input gradients with the register-blocked kernel of
//! `kernel` (then about 70-80 GFLOP/s for a 64×64×64 product on this machine;
//! now about 90-95 % of the core's measured FMA peak on the products of
//! a driving option's update: the design is in the `kernel` module's docs), and
//! Adam and the soft updates are single loops over the flat vectors. Nothing is
//! allocated per update. `wisemove bench ddpg` went from 2,450 to about 10,000
//! environment steps per CPU second (`docs/learners.md` has the figures and the
//! profile after). candle remains the reference, as a dev-dependency only (no build
//! of a library or of the binary compiles it): tests compare forward, gradients and
//! whole DDPG and DQN updates with candle autograd and `candle_nn::AdamW` to
//! floating-point tolerance.
//!
//! # The kernel
//!
//! The products run in one kernel `C = init + A·B` (`A` row-major or transposed,
//! the bias as the initial row), chosen at run time: an AVX2+FMA micro-kernel
//! with intrinsics (6 rows × 16 columns of `C` in twelve 8-lane accumulators, two
//! vectors of `B` and one broadcast of `A` per step, masked column tails; also the
//! AVX-512 machines' path, since the development machine's Zen 4 core issues
//! 512-bit FMAs as two halves) or portable code. Every output is one FMA chain
//! over `k` in order from its initial value on every path, so the numbers do not
//! depend on the CPU; the tests compare each path with the naive chain bit for
//! bit, and pinned checksums of short trainings (`tests/pinned.rs` here and in
//! `wisemove_experiments`) fail if any arithmetic order changes. Transposes move
//! 8×8 tiles through registers; outputs narrower than 8 keep their dot-product
//! kernel and its order. [`Mlp::backward_input_cols`] computes only the input
//! gradient columns a caller needs, [`Mlp::forward_input`] runs on an input
//! written onto the tape. On the products of a driving option's update the
//! kernel runs at about 94 % of the core's FMA peak alone and about 85 % inside
//! the update ([`crate::speed`], `wisemove bench driving`, docs/benchmark.md).
//!
//! A layer's nonlinearity is [`Activation`](wisemove_policy::Activation) of
//! `wisemove_policy`, the one a policy file names, and [`Mlp::to_dense`] copies a
//! network into the inference form a policy file holds
//! ([`DenseMlp`](wisemove_policy::DenseMlp)).
//!
//! Seeded initialisation: weights and biases are drawn from the caller's RNG
//! (PyTorch's `nn.Linear` default, U(-1/√fan_in, 1/√fan_in)). Same seed, same
//! weights; same weights and data, same numbers (the kernels fix the order of
//! every sum, whatever vector width the CPU offers).

pub(crate) mod kernel;

mod adam;
mod mlp;

use std::path::Path;

#[cfg(test)]
use adam::grad_norm;
pub use adam::{Adam, AdamConfig};
#[cfg(test)]
use mlp::activate;
pub use mlp::{Mlp, Tape};

use crate::checkpoint::{CheckpointError, WEIGHTS_FILE};
use crate::error::TrainError;

#[cfg(test)]
pub(crate) mod tests;

/// The error of a checkpoint tensor whose shape is not the one a network or an
/// optimiser needs (the persistence of [`Mlp`] and of [`Adam`] both report it).
fn mismatch(dir: &Path, name: &str, want: &[usize], got: &[usize]) -> TrainError {
    TrainError::Checkpoint(CheckpointError::Weights {
        path: dir.join(WEIGHTS_FILE),
        reason: format!("tensor {name} has shape {got:?}, the network needs {want:?}"),
    })
}
