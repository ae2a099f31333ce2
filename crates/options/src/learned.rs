//! Learned policies in a hierarchy: a DDPG actor as an option's low-level policy
//! ([`LearnedLowLevel`]), a DQN as the high-level policy ([`LearnedHighLevel`]),
//! loaded from the policy files a hierarchy file names ([`crate::Hierarchy::build`]).
//! Inference only: this crate knows nothing of the learners that wrote the files.
//! The file format and the forward pass are `wisemove_policy`'s; what this module
//! adds is what a policy means in a hierarchy: which algorithm, option and sizes
//! each use needs, and how its outputs become an action or a choice of option.

use std::path::Path;

use wisemove_policy::{read_policy, DenseMlp, PolicyError, PolicyMeta};
use wisemove_worlds::{Action, Scenario, World, OBSERVATION_LEN};

use crate::kind::{OptionKind, OptionMask, OPTION_COUNT};
use crate::observation::OPTION_OBS_LEN;
use crate::policy::{HighLevelPolicy, LowLevelPolicy};

/// Default softmax temperature of [`LearnedHighLevel::prior`], in units of Q (the
/// high-level return). The default high-level rewards put the goal at +10 and a
/// collision or violation at −10 (`HighLevelRewards`), so Q-values of options that
/// lead to different outcomes differ by units; a temperature of 1 makes a
/// difference of 1 in Q (a tenth of the goal) a factor e in prior, so the prior
/// follows the greedy choice without collapsing onto it.
pub const DEFAULT_PRIOR_TEMPERATURE: f32 = 1.0;
/// Components of a low-level action: acceleration and steering-angle rate.
pub const LOW_LEVEL_ACT_DIM: usize = 2;

/// Maps a normalised action `[acc, psi_dot] ∈ [-1, 1]²` (clamped) onto the
/// scenario's input bounds: acceleration in `[-max_braking, max_acceleration]`,
/// steering-angle rate in `[-max_steering_rate, max_steering_rate]`, affinely
/// (−1 → lower bound, +1 → upper bound). Training (the option environment of
/// `wisemove_experiments::driving`) and acting share it.
pub fn scale_action(scenario: &Scenario, a: [f32; LOW_LEVEL_ACT_DIM]) -> Action {
    let v = &scenario.vehicle;
    let affine = |x: f32, lo: f64, hi: f64| {
        let x = f64::from(x.clamp(-1.0, 1.0));
        lo + (x + 1.0) * 0.5 * (hi - lo)
    };
    Action {
        acc: affine(a[0], -v.max_braking, v.max_acceleration),
        psi_dot: affine(a[1], -v.max_steering_rate, v.max_steering_rate),
    }
}

fn expect(
    path: &Path,
    meta: &PolicyMeta,
    algorithm: &str,
    dims: (usize, usize),
) -> Result<(), PolicyError> {
    let mismatch = |reason: String| PolicyError::Mismatch {
        path: path.to_path_buf(),
        reason,
    };
    if meta.algorithm != algorithm {
        return Err(mismatch(format!(
            "a {} policy, expected a {algorithm} policy",
            meta.algorithm
        )));
    }
    if (meta.obs_dim, meta.out_dim) != dims {
        return Err(mismatch(format!(
            "the network maps {} → {}, expected {} → {}",
            meta.obs_dim, meta.out_dim, dims.0, dims.1
        )));
    }
    Ok(())
}

/// An option's low-level policy from a DDPG actor: the actor's `tanh` output in
/// `[-1, 1]²` mapped onto the scenario's input bounds by [`scale_action`] (as
/// during training).
#[derive(Clone, Debug)]
pub struct LearnedLowLevel {
    kind: OptionKind,
    net: DenseMlp,
}

impl LearnedLowLevel {
    /// From a DDPG actor network.
    pub fn new(kind: OptionKind, net: DenseMlp) -> LearnedLowLevel {
        LearnedLowLevel { kind, net }
    }

    /// Loads `kind`'s policy file; errors if it is not a DDPG policy for `kind` with
    /// the option observation and action sizes.
    pub fn load(kind: OptionKind, path: &Path) -> Result<LearnedLowLevel, PolicyError> {
        let (meta, net) = read_policy(path)?;
        expect(path, &meta, "ddpg", (OPTION_OBS_LEN, LOW_LEVEL_ACT_DIM))?;
        if meta.option.as_deref() != Some(kind.name()) {
            return Err(PolicyError::Mismatch {
                path: path.to_path_buf(),
                reason: format!(
                    "trained for option {}, used for {kind}",
                    meta.option.as_deref().unwrap_or("(none)")
                ),
            });
        }
        Ok(LearnedLowLevel { kind, net })
    }

    /// The option it drives.
    pub fn kind(&self) -> OptionKind {
        self.kind
    }

    /// The normalised action in `[-1, 1]²`.
    pub fn normalised(&self, obs: &[f32]) -> [f32; LOW_LEVEL_ACT_DIM] {
        let mut a = [0.0; LOW_LEVEL_ACT_DIM];
        self.net.forward_into(obs, &mut a);
        a
    }
}

impl LowLevelPolicy for LearnedLowLevel {
    fn act(&self, world: &World, obs: &[f32]) -> Action {
        scale_action(world.scenario(), self.normalised(obs))
    }
}

/// The high-level policy from a DQN: greedy among the available options; prior a
/// softmax of their Q-values at [`LearnedHighLevel::temperature`]; value the
/// largest of them.
#[derive(Clone, Debug)]
pub struct LearnedHighLevel {
    net: DenseMlp,
    /// Softmax temperature of the prior, in units of Q. Default
    /// [`DEFAULT_PRIOR_TEMPERATURE`].
    pub temperature: f32,
}

impl LearnedHighLevel {
    /// From a DQN Q network (world observation → one Q per option).
    pub fn new(net: DenseMlp) -> LearnedHighLevel {
        LearnedHighLevel {
            net,
            temperature: DEFAULT_PRIOR_TEMPERATURE,
        }
    }

    /// Loads a high-level policy file; errors if it is not a DQN over the five
    /// options on the world observation.
    pub fn load(path: &Path) -> Result<LearnedHighLevel, PolicyError> {
        let (meta, net) = read_policy(path)?;
        expect(path, &meta, "dqn", (OBSERVATION_LEN, OPTION_COUNT))?;
        Ok(LearnedHighLevel::new(net))
    }

    /// Q of each option (index order).
    pub fn q_values(&self, obs: &[f32]) -> [f32; OPTION_COUNT] {
        let mut q = [0.0; OPTION_COUNT];
        self.net.forward_into(obs, &mut q);
        q
    }
}

impl HighLevelPolicy for LearnedHighLevel {
    fn choose(&self, _world: &World, available: OptionMask, obs: &[f32]) -> OptionKind {
        // `available` is never empty (the trait's contract, as `Hierarchy::available`
        // checks), and the arg max of a non-empty mask over the five Q-values is one
        // of the five options
        let q = self.q_values(obs);
        // the first of the largest (as the DQN's greedy choice during training)
        available
            .iter()
            .fold(None, |best: Option<OptionKind>, k| match best {
                Some(b) if q[b.index()] >= q[k.index()] => best,
                _ => Some(k),
            })
            .expect("a hierarchy offers at least one option on every state")
    }

    fn prior(&self, _world: &World, available: OptionMask, obs: &[f32]) -> [f32; OPTION_COUNT] {
        let q = self.q_values(obs);
        let mut p = [0.0f32; OPTION_COUNT];
        let max = available
            .iter()
            .map(|k| q[k.index()])
            .fold(f32::NEG_INFINITY, f32::max);
        if !max.is_finite() {
            return p;
        }
        let t = self.temperature.max(f32::MIN_POSITIVE);
        let mut sum = 0.0;
        for k in available.iter() {
            let e = ((q[k.index()] - max) / t).exp();
            p[k.index()] = e;
            sum += e;
        }
        p.iter_mut().for_each(|x| *x /= sum);
        p
    }

    fn value(&self, _world: &World, available: OptionMask, obs: &[f32]) -> Option<f64> {
        let q = self.q_values(obs);
        available
            .iter()
            .map(|k| f64::from(q[k.index()]))
            .reduce(f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use wisemove_host::tensors::NamedTensor;
    use wisemove_policy::{write_policy, Activation};

    /// A random `sizes[0] → … → sizes[last]` network.
    fn dense(sizes: &[usize], output: Activation, seed: u64) -> DenseMlp {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let pairs = sizes
            .windows(2)
            .enumerate()
            .map(|(k, w)| {
                let mut values = |n: usize| -> Vec<f32> {
                    (0..n).map(|_| rng.random_range(-0.5..0.5)).collect()
                };
                (
                    NamedTensor {
                        name: format!("net.{k}.weight"),
                        shape: vec![w[0], w[1]],
                        data: values(w[0] * w[1]),
                    },
                    NamedTensor {
                        name: format!("net.{k}.bias"),
                        shape: vec![w[1]],
                        data: values(w[1]),
                    },
                )
            })
            .collect();
        DenseMlp::from_tensors(pairs, Activation::Relu, output).unwrap()
    }

    #[test]
    fn a_policy_file_loads_only_for_its_algorithm_option_and_sizes() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.safetensors");
        let net = dense(&[OPTION_OBS_LEN, 16, 8, 2], Activation::Tanh, 3);
        write_policy(&path, &PolicyMeta::of(&net, "ddpg", Some("Stop")), &net).unwrap();
        let stop = LearnedLowLevel::load(OptionKind::Stop, &path).unwrap();
        let obs = vec![0.2f32; OPTION_OBS_LEN];
        let want = net.forward(&obs);
        assert_eq!(stop.normalised(&obs).to_vec(), want);
        let err = LearnedLowLevel::load(OptionKind::Wait, &path)
            .unwrap_err()
            .to_string();
        assert!(err.contains("trained for option Stop"), "{err}");
        let err = LearnedHighLevel::load(&path).unwrap_err().to_string();
        assert!(err.contains("ddpg policy, expected a dqn"), "{err}");
        // a DDPG actor on another observation
        let other = dir.path().join("other.safetensors");
        let small = dense(&[OPTION_OBS_LEN - 1, 4, 2], Activation::Tanh, 4);
        write_policy(
            &other,
            &PolicyMeta::of(&small, "ddpg", Some("Stop")),
            &small,
        )
        .unwrap();
        let err = LearnedLowLevel::load(OptionKind::Stop, &other)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains(&format!(
                "maps {} → 2, expected {OPTION_OBS_LEN} → 2",
                OPTION_OBS_LEN - 1
            )),
            "{err}"
        );
    }

    #[test]
    fn high_level_prior_and_value_respect_the_mask() {
        let policy = LearnedHighLevel::new(dense(
            &[OBSERVATION_LEN, 8, OPTION_COUNT],
            Activation::Identity,
            9,
        ));
        let world = World::new(wisemove_worlds::Scenario::default()).unwrap();
        let obs = vec![0.3f32; OBSERVATION_LEN];
        let q = policy.q_values(&obs);
        let avail: OptionMask = [OptionKind::Stop, OptionKind::Follow].into_iter().collect();
        let chosen = policy.choose(&world, avail, &obs);
        assert!(avail.contains(chosen));
        let best = if q[1] >= q[3] {
            OptionKind::Stop
        } else {
            OptionKind::Follow
        };
        assert_eq!(chosen, best);
        let p = policy.prior(&world, avail, &obs);
        assert!((p.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        assert_eq!((p[0], p[2], p[4]), (0.0, 0.0, 0.0));
        assert!(p[best.index()] >= 0.5);
        let v = policy.value(&world, avail, &obs).unwrap();
        assert!((v - f64::from(q[1].max(q[3]))).abs() < 1e-6);
    }
}
