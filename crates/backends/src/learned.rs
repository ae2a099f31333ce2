//! Learned policies in a hierarchy: a DDPG actor as an option's low-level policy
//! ([`LearnedLowLevel`]), a DQN as the high-level policy ([`LearnedHighLevel`]), the
//! resolver [`Hierarchy::build`] needs ([`resolve`]) and [`build_hierarchy`].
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
//! always gives the same bytes: safetensors writes its metadata map unordered.) Training writes it next to its checkpoint
//! ([`export_ddpg_policy`], [`export_dqn_policy`]); the checkpoint itself (with
//! optimiser state and replay buffer) is only for resuming.
//!
//! # Forward by hand
//!
//! MCTS runs these policies inside its rollouts, once per simulated world step, so
//! acting must be cheap. Measured on the development machine (release, one thread,
//! 82 → 64 → 64 → 2 actor, one observation, 20,000 calls): candle's
//! `Mlp::forward_one` (tensor from slice, three matmuls, broadcast adds,
//! activations, `to_vec1`) costs 5.3 µs per call, more than two world steps (the
//! world's target is 2 µs a step); the plain-`Vec<f32>` forward here costs 0.96 µs.
//! So the weights are copied once into [`DenseMlp`] and the
//! forward is written out; a test checks it equals candle's.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use safetensors::tensor::Dtype;
use serde::{Deserialize, Serialize};
use wisemove_options::{
    Hierarchy, HierarchyConfig, HierarchyError, HighLevelPolicy, LearnedPolicy, LearnedRef,
    LowLevelPolicy, OptionKind, OptionMask, OPTION_COUNT, OPTION_OBS_LEN,
};
use wisemove_worlds::{Action, World, OBSERVATION_LEN};

use crate::checkpoint::{self, atomic_write, NamedTensor};
use crate::ddpg::Ddpg;
use crate::dqn::{masked_argmax, Dqn};
use crate::driving::{option_mask_bits, scale_action, LOW_LEVEL_ACT_DIM};
use crate::error::TrainError;
use crate::nn::{Activation, Mlp};
use crate::replay::fnv1a;

/// The metadata key of a policy file.
pub const META_KEY: &str = "wisemove";
/// The field of the metadata object that holds the weights checksum.
pub const CHECKSUM_FIELD: &str = "weights_fnv1a";
/// The format tag of [`PolicyMeta::format`].
pub const FORMAT: &str = "wisemove-policy-1";
/// The usual file name of an exported policy in a training output directory.
pub const POLICY_FILE: &str = "policy.safetensors";
/// Default softmax temperature of [`LearnedHighLevel::prior`], in units of Q (the
/// high-level return). The default high-level rewards put the goal at +10 and a
/// collision or violation at −10 (`HighLevelRewards`), so Q-values of options that
/// lead to different outcomes differ by units; a temperature of 1 makes a
/// difference of 1 in Q (a tenth of the goal) a factor e in prior, so the prior
/// follows the greedy choice without collapsing onto it.
pub const DEFAULT_PRIOR_TEMPERATURE: f32 = 1.0;
/// Widest layer (inputs included) whose forward pass runs on stack buffers.
pub const STACK_WIDTH: usize = 256;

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
    /// The network could not be read out of candle.
    #[error(transparent)]
    Train(#[from] TrainError),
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
    fn from_tensors(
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

    /// A copy of a candle [`Mlp`]'s weights.
    pub fn from_mlp(
        mlp: &Mlp,
        hidden: Activation,
        output: Activation,
    ) -> Result<DenseMlp, TrainError> {
        let mut t = Vec::new();
        mlp.export("net", &mut t)?;
        let mut it = t.into_iter();
        let mut pairs = Vec::new();
        while let (Some(w), Some(b)) = (it.next(), it.next()) {
            pairs.push((w, b));
        }
        DenseMlp::from_tensors(pairs, hidden, output).map_err(TrainError::Config)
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
    let bytes = checkpoint::safetensors_bytes(&tensors, Some(info)).map_err(corrupt)?;
    atomic_write(path, &bytes).map_err(|e| corrupt(e.to_string()))
}

/// The FNV-1a checksum of `tensors`' data (little-endian f32, in order).
fn weights_checksum<'a>(tensors: impl IntoIterator<Item = &'a NamedTensor>) -> u64 {
    let bytes: Vec<u8> = tensors
        .into_iter()
        .flat_map(|t| t.data.iter().flat_map(|x| x.to_le_bytes()))
        .collect();
    fnv1a(&bytes)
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
    let st = safetensors::SafeTensors::deserialize(&bytes).map_err(|e| corrupt(e.to_string()))?;
    let (_, header) =
        safetensors::SafeTensors::read_metadata(&bytes).map_err(|e| corrupt(e.to_string()))?;
    let meta_json = header
        .metadata()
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
    let get = |name: &str| -> Result<NamedTensor, PolicyError> {
        let view = st
            .tensor(name)
            .map_err(|_| corrupt(format!("tensor {name} is missing")))?;
        if view.dtype() != Dtype::F32 {
            return Err(corrupt(format!("tensor {name} is not F32")));
        }
        let data: Vec<f32> = view
            .data()
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        // A NaN or infinite weight would make every action garbage (or a NaN the
        // world refuses much later): refuse the file here, naming the tensor.
        if let Some((i, v)) = data.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(corrupt(format!(
                "tensor {name} has a non-finite weight ({v} at index {i})"
            )));
        }
        Ok(NamedTensor {
            name: name.to_string(),
            shape: view.shape().to_vec(),
            data,
        })
    };
    let layers = st.len() / 2;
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

/// Writes a trained DDPG agent's actor as `kind`'s low-level policy file.
pub fn export_ddpg_policy(agent: &Ddpg, kind: OptionKind, path: &Path) -> Result<(), PolicyError> {
    let net = DenseMlp::from_mlp(&agent.actor, Activation::Relu, Activation::Tanh)?;
    let meta = PolicyMeta {
        format: FORMAT.into(),
        algorithm: "ddpg".into(),
        option: Some(kind.name().into()),
        obs_dim: net.input_len(),
        out_dim: net.output_len(),
        hidden_activation: Activation::Relu,
        output_activation: Activation::Tanh,
    };
    write_policy(path, &meta, &net)
}

/// Writes a trained DQN agent's Q network as a high-level policy file.
pub fn export_dqn_policy(agent: &Dqn, path: &Path) -> Result<(), PolicyError> {
    let net = DenseMlp::from_mlp(&agent.q, Activation::Relu, Activation::Identity)?;
    let meta = PolicyMeta {
        format: FORMAT.into(),
        algorithm: "dqn".into(),
        option: None,
        obs_dim: net.input_len(),
        out_dim: net.output_len(),
        hidden_activation: Activation::Relu,
        output_activation: Activation::Identity,
    };
    write_policy(path, &meta, &net)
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
/// during training in [`crate::driving::OptionContinuousEnv`]).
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
        masked_argmax(&self.q_values(obs), option_mask_bits(available))
            .and_then(OptionKind::from_index)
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

/// The resolver for [`Hierarchy::build`]: loads the policy file a learned entry
/// names. The message names the file and what is wrong with it; the hierarchy adds
/// the entry (`options.Stop.policy`, `high_level.policy`).
pub fn resolve(r: LearnedRef<'_>) -> Result<LearnedPolicy, String> {
    match r {
        LearnedRef::Option(kind, path) => LearnedLowLevel::load(kind, path)
            .map(|p| LearnedPolicy::Low(Box::new(p)))
            .map_err(|e| e.to_string()),
        LearnedRef::HighLevel(path) => LearnedHighLevel::load(path)
            .map(|p| LearnedPolicy::High(Box::new(p)))
            .map_err(|e| e.to_string()),
    }
}

/// Builds the hierarchy of `config` with its learned policies loaded from their
/// policy files.
pub fn build_hierarchy(config: &HierarchyConfig) -> Result<Hierarchy, HierarchyError> {
    Hierarchy::build(config, &resolve)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn actor(seed: u64) -> Mlp {
        Mlp::new(
            &[OPTION_OBS_LEN, 16, 8, 2],
            Activation::Relu,
            Activation::Tanh,
            None,
            &mut ChaCha8Rng::seed_from_u64(seed),
        )
        .unwrap()
    }

    #[test]
    fn hand_forward_equals_candle() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for (sizes, out) in [
            (vec![OPTION_OBS_LEN, 16, 8, 2], Activation::Tanh),
            (vec![7, 5, 3], Activation::Identity),
            // wider than STACK_WIDTH: the heap-buffer path
            (vec![STACK_WIDTH + 20, 9, 2], Activation::Identity),
        ] {
            let mlp = Mlp::new(&sizes, Activation::Relu, out, None, &mut rng).unwrap();
            let dense = DenseMlp::from_mlp(&mlp, Activation::Relu, out).unwrap();
            for _ in 0..20 {
                use rand::Rng;
                let x: Vec<f32> = (0..sizes[0]).map(|_| rng.random_range(-1.0..1.0)).collect();
                let want = mlp.forward_one(&x).unwrap();
                let got = dense.forward(&x);
                assert_eq!(got.len(), want.len());
                for (g, w) in got.iter().zip(&want) {
                    assert!((g - w).abs() < 1e-5, "{got:?} vs {want:?}");
                }
            }
        }
    }

    #[test]
    fn policy_file_round_trips_and_checks_its_kind() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.safetensors");
        let mlp = actor(3);
        let net = DenseMlp::from_mlp(&mlp, Activation::Relu, Activation::Tanh).unwrap();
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
        let mlp = Mlp::new(
            &[OBSERVATION_LEN, 8, OPTION_COUNT],
            Activation::Relu,
            Activation::Identity,
            None,
            &mut ChaCha8Rng::seed_from_u64(9),
        )
        .unwrap();
        let policy = LearnedHighLevel::new(
            DenseMlp::from_mlp(&mlp, Activation::Relu, Activation::Identity).unwrap(),
        );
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
