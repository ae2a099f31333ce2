//! # wisemove-policy
//!
//! The policy file, and the network inside it, knowing nothing of driving or of
//! the learners that train it:
//!
//! - [`Activation`]: a layer's nonlinearity, the one type the learners train with
//!   (`wisemove_rl::nn`) and policy files name;
//! - [`DenseMlp`] (module [`net`]): a network's weights on plain vectors and its
//!   inference forward pass, cheap enough to run inside a planner's rollouts;
//! - [`file`](mod@file): the file format ([`PolicyMeta`], [`write_policy`],
//!   [`read_policy`], [`PolicyError`]);
//! - [`Mask`] (module [`mask`]): the set of allowed discrete choices a policy
//!   chooses among, the one mask of the learners' discrete actions
//!   (`wisemove_rl::DiscreteEnv::action_mask`) and of a hierarchy's options
//!   (`wisemove_options::OptionMask`).
//!
//! Training writes policy files (`wisemove_experiments::export`, from a learner's
//! network by `wisemove_rl::nn::Mlp::to_dense`); a hierarchy reads them
//! (`wisemove_options::learned`).

pub mod file;
pub mod mask;
pub mod net;

use serde::{Deserialize, Serialize};

pub use file::{
    read_policy, write_policy, PolicyError, PolicyMeta, CHECKSUM_FIELD, FORMAT, META_KEY,
};
pub use mask::{Choice, Mask, MAX_CHOICES};
pub use net::{DenseMlp, STACK_WIDTH};

/// Nonlinearity after a layer, as policy files name it (`relu`, `tanh`,
/// `identity`).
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
    /// Applies the nonlinearity to every element of `xs`, in place.
    pub fn apply(self, xs: &mut [f32]) {
        match self {
            Activation::Relu => xs.iter_mut().for_each(|x| *x = x.max(0.0)),
            Activation::Tanh => xs.iter_mut().for_each(|x| *x = x.tanh()),
            Activation::Identity => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn activations_apply_and_keep_their_file_names() {
        let mut xs = [-2.0f32, 0.0, 0.5];
        Activation::Relu.apply(&mut xs);
        assert_eq!(xs, [0.0, 0.0, 0.5]);
        let mut xs = [-2.0f32, 0.0, 0.5];
        Activation::Tanh.apply(&mut xs);
        assert_eq!(xs, [(-2.0f32).tanh(), 0.0, 0.5f32.tanh()]);
        let mut xs = [-2.0f32, 0.0, 0.5];
        Activation::Identity.apply(&mut xs);
        assert_eq!(xs, [-2.0, 0.0, 0.5]);
        for (a, name) in [
            (Activation::Relu, "\"relu\""),
            (Activation::Tanh, "\"tanh\""),
            (Activation::Identity, "\"identity\""),
        ] {
            assert_eq!(serde_json::to_string(&a).unwrap(), name);
            assert_eq!(serde_json::from_str::<Activation>(name).unwrap(), a);
        }
    }
}
