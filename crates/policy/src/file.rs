//! The policy file: one network, ready for inference, in one safetensors file.
//!
//! A hierarchy file's `{"learned": "path"}` names one policy file: a safetensors
//! file with the network's layers `net.K.weight` (in × out) and `net.K.bias`, and
//! under the metadata key [`META_KEY`] a JSON [`PolicyMeta`] (algorithm, option,
//! dimensions, activations) with one more field, [`CHECKSUM_FIELD`]: the FNV-1a
//! checksum of the layers' bytes (hex), checked on reading, as checkpoints are. A
//! changed weight is refused, naming the file; files written before the checksum
//! have none and are read unchecked. (One metadata key, so that the same network
//! always gives the same bytes: safetensors writes its metadata map unordered.)
//! Training writes it next to its checkpoint (`wisemove_experiments::export`); the
//! checkpoint itself (with optimiser state and replay buffer) is only for resuming.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use wisemove_host::checksum::fnv1a_chunks;
use wisemove_host::tensors::{self, NamedTensor};

use crate::{Activation, DenseMlp};

/// The metadata key of a policy file.
pub const META_KEY: &str = "wisemove";
/// The field of the metadata object that holds the weights checksum.
pub const CHECKSUM_FIELD: &str = "weights_fnv1a";
/// The format tag of [`PolicyMeta::format`].
pub const FORMAT: &str = "wisemove-policy-1";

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

impl PolicyMeta {
    /// The metadata of `net` as a policy of `algorithm` (for `option`, if a
    /// low-level one), in the current [`FORMAT`].
    pub fn of(net: &DenseMlp, algorithm: &str, option: Option<&str>) -> PolicyMeta {
        PolicyMeta {
            format: FORMAT.into(),
            algorithm: algorithm.into(),
            option: option.map(str::to_owned),
            obs_dim: net.input_len(),
            out_dim: net.output_len(),
            hidden_activation: net.hidden_activation(),
            output_activation: net.output_activation(),
        }
    }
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
    wisemove_host::atomic::write_bytes(path, &bytes).map_err(|source| PolicyError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// The FNV-1a checksum of `tensors`' data (little-endian f32, in order).
fn weights_checksum<'a>(tensors: impl IntoIterator<Item = &'a NamedTensor>) -> u64 {
    let bytes: Vec<Vec<u8>> = tensors
        .into_iter()
        .map(|t| t.data.iter().flat_map(|x| x.to_le_bytes()).collect())
        .collect();
    fnv1a_chunks(bytes.iter().map(Vec::as_slice))
}

/// Reads and checks a policy file: its format, its checksum, every weight finite,
/// the layers chaining into the dimensions its metadata states.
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A `sizes[0] → … → sizes[last]` network with distinct weights.
    fn net(sizes: &[usize], output: Activation) -> DenseMlp {
        let mut next = 0.0f32;
        let mut values = |n: usize| -> Vec<f32> {
            (0..n)
                .map(|_| {
                    next += 0.37;
                    (next.sin() * 0.5).clamp(-0.5, 0.5)
                })
                .collect()
        };
        let pairs = sizes
            .windows(2)
            .enumerate()
            .map(|(k, w)| {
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
    fn a_policy_file_round_trips_byte_for_byte_and_refuses_damage() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.safetensors");
        let net = net(&[12, 16, 8, 2], Activation::Tanh);
        let meta = PolicyMeta::of(&net, "ddpg", Some("Stop"));
        assert_eq!(
            (meta.obs_dim, meta.out_dim, meta.output_activation),
            (12, 2, Activation::Tanh)
        );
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
        // truncated
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
        let err = read_policy(&path).unwrap_err().to_string();
        assert!(
            err.contains("p.safetensors") && err.contains("corrupt"),
            "{err}"
        );
        // missing
        let err = read_policy(&dir.path().join("none.safetensors")).unwrap_err();
        assert!(matches!(err, PolicyError::Io { .. }), "{err}");
        // a folder that does not exist cannot be written to: an I/O error, not a
        // corrupt policy
        let err = write_policy(&dir.path().join("no/such/p.safetensors"), &meta, &net).unwrap_err();
        assert!(matches!(err, PolicyError::Io { .. }), "{err}");
        assert!(!err.to_string().contains("corrupt"), "{err}");
    }

    #[test]
    fn metadata_that_contradicts_the_layers_or_the_format_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let net = net(&[4, 3], Activation::Identity);
        let mut meta = PolicyMeta::of(&net, "dqn", None);
        meta.out_dim = 5;
        let path = dir.path().join("dims.safetensors");
        write_policy(&path, &meta, &net).unwrap();
        let err = read_policy(&path).unwrap_err().to_string();
        assert!(
            err.contains("metadata says 4 → 5, the layers are 4 → 3"),
            "{err}"
        );
        let mut meta = PolicyMeta::of(&net, "dqn", None);
        meta.format = "wisemove-policy-0".into();
        let path = dir.path().join("format.safetensors");
        write_policy(&path, &meta, &net).unwrap();
        let err = read_policy(&path).unwrap_err().to_string();
        assert!(err.contains("format `wisemove-policy-0`"), "{err}");
    }
}
