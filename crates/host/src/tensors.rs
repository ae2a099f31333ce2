//! Named `f32` tensors to and from safetensors bytes: the weights of checkpoints
//! and of policy files.

use std::collections::HashMap;

use safetensors::tensor::{Dtype, TensorView};
use safetensors::SafeTensors;

/// A named `f32` tensor.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedTensor {
    /// Unique name, e.g. `actor.0.weight` or `adam.actor.m.0`.
    pub name: String,
    /// Shape.
    pub shape: Vec<usize>,
    /// Row-major values.
    pub data: Vec<f32>,
}

/// `tensors` (f32, little-endian) as safetensors bytes, with optional metadata (the
/// file's `__metadata__` map); the error is safetensors' message.
pub fn to_bytes(tensors: &[NamedTensor], metadata: Option<Metadata>) -> Result<Vec<u8>, String> {
    let raw: Vec<(&str, &[usize], Vec<u8>)> = tensors
        .iter()
        .map(|t| {
            let bytes = t.data.iter().flat_map(|x| x.to_le_bytes()).collect();
            (t.name.as_str(), t.shape.as_slice(), bytes)
        })
        .collect();
    let mut views = Vec::with_capacity(raw.len());
    for (name, shape, bytes) in &raw {
        let view = TensorView::new(Dtype::F32, shape.to_vec(), bytes).map_err(|e| e.to_string())?;
        views.push((*name, view));
    }
    safetensors::tensor::serialize(views, metadata).map_err(|e| e.to_string())
}

/// The `__metadata__` map of a safetensors file.
pub type Metadata = HashMap<String, String>;

/// The tensors of safetensors `bytes`, sorted by name, with the file's metadata
/// map; an error (safetensors' message, or which tensor is not `f32`) otherwise.
pub fn from_bytes(bytes: &[u8]) -> Result<(Vec<NamedTensor>, Option<Metadata>), String> {
    let st = SafeTensors::deserialize(bytes).map_err(|e| e.to_string())?;
    let (_, header) = SafeTensors::read_metadata(bytes).map_err(|e| e.to_string())?;
    let mut tensors = Vec::with_capacity(st.len());
    for (name, view) in st.tensors() {
        if view.dtype() != Dtype::F32 {
            return Err(format!(
                "tensor {name} has dtype {:?}, expected F32",
                view.dtype()
            ));
        }
        let data = view
            .data()
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        tensors.push(NamedTensor {
            name,
            shape: view.shape().to_vec(),
            data,
        });
    }
    tensors.sort_by(|a, b| a.name.cmp(&b.name));
    Ok((tensors, header.metadata().clone()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_with_metadata_and_errors() {
        let tensors = vec![
            NamedTensor {
                name: "a".into(),
                shape: vec![2, 2],
                data: vec![1.0, -2.0, 3.5, f32::MIN_POSITIVE],
            },
            NamedTensor {
                name: "b".into(),
                shape: vec![1],
                data: vec![0.25],
            },
        ];
        let meta = HashMap::from([("k".to_string(), "v".to_string())]);
        let bytes = to_bytes(&tensors, Some(meta.clone())).unwrap();
        assert_eq!(from_bytes(&bytes).unwrap(), (tensors.clone(), Some(meta)));
        assert!(from_bytes(&bytes[..bytes.len() - 1]).is_err());
        let bad_shape = NamedTensor {
            shape: vec![3],
            ..tensors[1].clone()
        };
        assert!(to_bytes(&[bad_shape], None).is_err());
    }
}
