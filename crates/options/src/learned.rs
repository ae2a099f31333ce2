//! Learned policies in a hierarchy: a DDPG actor as an option's low-level policy
//! ([`LearnedLowLevel`]), a DQN as the high-level policy ([`LearnedHighLevel`]),
//! loaded from the policy files a hierarchy file names ([`crate::Hierarchy::build`]).
//! Inference only: this crate knows nothing of the learners that wrote the files.
//!
//! # The policy file
//!
//! A hierarchy file's `{"learned": "path"}` names one *policy file*: a safetensors
//! file with the network's layers `net.K.weight` (in × out) and `net.K.bias`, and
//! under the metadata key `wisemove` a JSON [`PolicyMeta`] (algorithm, option,
//! dimensions, activations) with one more field, `weights_fnv1a`: the FNV-1a
//! checksum of the layers' bytes (hex), checked on reading, as checkpoints are. A
//! changed weight is refused, naming the file; files written before the checksum
//! have none and are read unchecked. (One metadata key, so that the same network
//! always gives the same bytes: safetensors writes its metadata map unordered.)
//! Training writes it next to its checkpoint ([`write_policy`], called by
//! `wisemove_experiments::export`); the checkpoint itself (with optimiser state and
//! replay buffer) is only for resuming.
//!
//! # Forward by hand
//!
//! MCTS runs these policies inside its rollouts, once per simulated world step, so
//! acting must be cheap. Measured on the development machine (release, one thread,
//! 82 → 64 → 64 → 2 actor, one observation, 20,000 calls): candle's
//! `Mlp::forward_one` (tensor from slice, three matmuls, broadcast adds,
//! activations, `to_vec1`) costs 5.3 µs per call, more than two world steps (the
//! world's target is 2 µs a step); the plain-`Vec<f32>` forward here costs 0.96 µs.
//! So the weights are copied once into [`DenseMlp`] and the forward is written out;
//! a test of the export (`wisemove_experiments::export`) checks it equals candle's.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use wisemove_host::checksum::fnv1a_chunks;
use wisemove_host::tensors::{self, NamedTensor};
use wisemove_worlds::{Action, Scenario, World, OBSERVATION_LEN};

use crate::kind::{OptionKind, OptionMask, OPTION_COUNT};
use crate::observation::OPTION_OBS_LEN;
use crate::policy::{HighLevelPolicy, LowLevelPolicy};

/// The metadata key of a policy file.
pub const META_KEY: &str = "wisemove";
/// The field of the metadata object that holds the weights checksum.
pub const CHECKSUM_FIELD: &str = "weights_fnv1a";
/// The format tag of [`PolicyMeta::format`].
pub const FORMAT: &str = "wisemove-policy-1";
/// Default softmax temperature of [`LearnedHighLevel::prior`], in units of Q (the
/// high-level return). The default high-level rewards put the goal at +10 and a
/// collision or violation at −10 (`HighLevelRewards`), so Q-values of options that
/// lead to different outcomes differ by units; a temperature of 1 makes a
/// difference of 1 in Q (a tenth of the goal) a factor e in prior, so the prior
/// follows the greedy choice without collapsing onto it.
pub const DEFAULT_PRIOR_TEMPERATURE: f32 = 1.0;
/// Widest layer (inputs included) whose forward pass runs on stack buffers.
pub const STACK_WIDTH: usize = 256;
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

/// A layer's nonlinearity, as a policy file names it (`relu`, `tanh`,
/// `identity`). The trainer's own activation type maps onto it when a network is
/// exported.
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

/// What a policy file says about its network.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyMeta {
    /// [`FORMAT`].
    pub format: String,
    /// `ddpg` (a low-level actor) or `dqn` (a high-level Q network).
    pub algorithm: String,
    /// The option a low-level policy drives (`None` for the high level).
    pub option: Option<String>,
    /// Input length.
    pub obs_dim: usize,
    /// Output length (action components, or number of options).
    pub out_dim: usize,
    /// Activation between layers.
    pub hidden_activation: Activation,
    /// Activation after the last layer.
    pub output_activation: Activation,
}

/// Why a policy file cannot be written or used.
#[derive(Debug, thiserror::Error)]
pub enum PolicyError {
    /// The file cannot be read or written.
    #[error("policy file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file is not a valid policy file (corrupt, truncated, bad metadata, a
    /// missing layer or a shape that does not chain).
    #[error("policy file {path}: corrupt or not a policy: {reason}")]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A valid policy file of the wrong kind (another algorithm, option or size).
    #[error("policy file {path}: {reason}")]
    Mismatch {
        /// The file.
        path: PathBuf,
        /// What does not fit.
        reason: String,
    },
}

/// A dense MLP on plain vectors: `layers[k] = (W in×out row-major, b, in, out)`.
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

fn activate(a: Activation, xs: &mut [f32]) {
    match a {
        Activation::Relu => xs.iter_mut().for_each(|x| *x = x.max(0.0)),
        Activation::Tanh => xs.iter_mut().for_each(|x| *x = x.tanh()),
        Activation::Identity => {}
    }
}

impl DenseMlp {
    /// From `(weight in×out, bias)` tensors in layer order; errors when shapes do
    /// not chain.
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
            if b.shape != [fan_out] || w.data.len() != fan_in * fan_out {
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

    /// The forward pass of one input into `out` (length [`Self::output_len`]).
    /// Inputs shorter or longer than [`Self::input_len`] use the common prefix.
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
            h.copy_from_slice(&l.b);
            for (i, &xi) in a[..l.fan_in].iter().enumerate() {
                if xi != 0.0 {
                    let row = &l.w[i * l.fan_out..(i + 1) * l.fan_out];
                    for (hj, wij) in h.iter_mut().zip(row) {
                        *hj += xi * wij;
                    }
                }
            }
            activate(if k == last { self.output } else { self.hidden }, h);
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

    fn tensors(&self) -> Vec<NamedTensor> {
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

/// Writes a policy file atomically.
pub fn write_policy(path: &Path, meta: &PolicyMeta, net: &DenseMlp) -> Result<(), PolicyError> {
    let corrupt = |reason: String| PolicyError::Corrupt {
        path: path.to_path_buf(),
        reason,
    };
    let tensors = net.tensors();
    let mut fields = serde_json::to_value(meta).expect("metadata serialises");
    fields
        .as_object_mut()
        .expect("metadata is an object")
        .insert(
            CHECKSUM_FIELD.into(),
            format!("{:016x}", weights_checksum(&tensors)).into(),
        );
    let info = HashMap::from([(META_KEY.to_string(), fields.to_string())]);
    let bytes = tensors::to_bytes(&tensors, Some(info)).map_err(corrupt)?;
    wisemove_host::atomic::write_bytes(path, &bytes).map_err(|e| corrupt(e.to_string()))
}

/// The FNV-1a checksum of `tensors`' data (little-endian f32, in order).
fn weights_checksum<'a>(tensors: impl IntoIterator<Item = &'a NamedTensor>) -> u64 {
    let bytes: Vec<Vec<u8>> = tensors
        .into_iter()
        .map(|t| t.data.iter().flat_map(|x| x.to_le_bytes()).collect())
        .collect();
    fnv1a_chunks(bytes.iter().map(Vec::as_slice))
}

/// Reads and checks a policy file.
pub fn read_policy(path: &Path) -> Result<(PolicyMeta, DenseMlp), PolicyError> {
    let bytes = std::fs::read(path).map_err(|source| PolicyError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let corrupt = |reason: String| PolicyError::Corrupt {
        path: path.to_path_buf(),
        reason,
    };
    let (all, metadata) = tensors::from_bytes(&bytes).map_err(corrupt)?;
    let meta_json = metadata
        .as_ref()
        .and_then(|m| m.get(META_KEY))
        .ok_or_else(|| corrupt(format!("no `{META_KEY}` metadata")))?;
    let mut fields: serde_json::Value = serde_json::from_str(meta_json)
        .map_err(|e| corrupt(format!("`{META_KEY}` metadata: {e}")))?;
    let recorded = fields
        .as_object_mut()
        .and_then(|m| m.remove(CHECKSUM_FIELD))
        .map(|v| v.as_str().map(str::to_owned).ok_or(()))
        .transpose()
        .map_err(|()| corrupt(format!("`{CHECKSUM_FIELD}` is not a string")))?;
    let meta: PolicyMeta = serde_json::from_value(fields)
        .map_err(|e| corrupt(format!("`{META_KEY}` metadata: {e}")))?;
    if meta.format != FORMAT {
        return Err(corrupt(format!(
            "format `{}`, expected `{FORMAT}`",
            meta.format
        )));
    }
    let mut all: HashMap<String, NamedTensor> =
        all.into_iter().map(|t| (t.name.clone(), t)).collect();
    let layers = all.len() / 2;
    let mut get = |name: &str| -> Result<NamedTensor, PolicyError> {
        let t = all
            .remove(name)
            .ok_or_else(|| corrupt(format!("tensor {name} is missing")))?;
        // A NaN or infinite weight would make every action garbage (or a NaN the
        // world refuses much later): refuse the file here, naming the tensor.
        if let Some((i, v)) = t.data.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(corrupt(format!(
                "tensor {name} has a non-finite weight ({v} at index {i})"
            )));
        }
        Ok(t)
    };
    let mut pairs = Vec::with_capacity(layers);
    for k in 0..layers {
        pairs.push((
            get(&format!("net.{k}.weight"))?,
            get(&format!("net.{k}.bias"))?,
        ));
    }
    if let Some(recorded) = recorded {
        let actual = format!(
            "{:016x}",
            weights_checksum(pairs.iter().flat_map(|(w, b)| [w, b]))
        );
        if recorded != actual {
            return Err(corrupt(format!(
                "the weights do not match the checksum recorded in the file ({recorded}, now {actual}): edited or damaged"
            )));
        }
    }
    let net = DenseMlp::from_tensors(pairs, meta.hidden_activation, meta.output_activation)
        .map_err(corrupt)?;
    if (net.input_len(), net.output_len()) != (meta.obs_dim, meta.out_dim) {
        return Err(corrupt(format!(
            "metadata says {} → {}, the layers are {} → {}",
            meta.obs_dim,
            meta.out_dim,
            net.input_len(),
            net.output_len()
        )));
    }
    Ok((meta, net))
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
    fn policy_file_round_trips_and_checks_its_kind() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.safetensors");
        let net = dense(&[OPTION_OBS_LEN, 16, 8, 2], Activation::Tanh, 3);
        let meta = PolicyMeta {
            format: FORMAT.into(),
            algorithm: "ddpg".into(),
            option: Some("Stop".into()),
            obs_dim: OPTION_OBS_LEN,
            out_dim: 2,
            hidden_activation: Activation::Relu,
            output_activation: Activation::Tanh,
        };
        write_policy(&path, &meta, &net).unwrap();
        let (m, n) = read_policy(&path).unwrap();
        assert_eq!((m, &n), (meta.clone(), &net));
        // the same network gives the same bytes
        let again = dir.path().join("again.safetensors");
        write_policy(&again, &meta, &net).unwrap();
        assert_eq!(
            std::fs::read(&path).unwrap(),
            std::fs::read(&again).unwrap()
        );
        // one weight changed in place (same size, valid safetensors): refused
        let mut bytes = std::fs::read(&path).unwrap();
        let last = bytes.len() - 2;
        bytes[last] ^= 0x01;
        let edited = dir.path().join("edited.safetensors");
        std::fs::write(&edited, &bytes).unwrap();
        let err = read_policy(&edited).unwrap_err().to_string();
        assert!(
            err.contains("edited.safetensors") && err.contains("checksum"),
            "{err}"
        );
        assert!(LearnedLowLevel::load(OptionKind::Stop, &path).is_ok());
        let err = LearnedLowLevel::load(OptionKind::Wait, &path)
            .unwrap_err()
            .to_string();
        assert!(err.contains("trained for option Stop"), "{err}");
        let err = LearnedHighLevel::load(&path).unwrap_err().to_string();
        assert!(err.contains("ddpg policy, expected a dqn"), "{err}");
        // truncated
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
        let err = read_policy(&path).unwrap_err().to_string();
        assert!(
            err.contains("p.safetensors") && err.contains("corrupt"),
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
