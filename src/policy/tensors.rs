//! An actor's weights as a safetensors file: `layers.{i}.weight` [out, in]
//! and `layers.{i}.bias` \[out\], F32, the policy's format in the
//! metadata.

use std::collections::HashMap;

use safetensors::tensor::{Dtype, SafeTensors, TensorView};

use super::actor::{ActorWeights, LayerWeights};
use super::error::WeightsError;
use super::file::FORMAT;

/// The names of layer `i`'s two tensors.
fn layer_names(i: usize) -> (String, String) {
    (format!("layers.{i}.weight"), format!("layers.{i}.bias"))
}

/// Little-endian F32 bytes as numbers.
fn f32s(bytes: &[u8]) -> Vec<f32> {
    bytes
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

/// Numbers as little-endian F32 bytes.
fn le_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Serialises actor weights as safetensors (`layers.{i}.weight` [out, in],
/// `layers.{i}.bias` \[out\], F32).
pub fn weights_to_safetensors(w: &ActorWeights) -> Result<Vec<u8>, WeightsError> {
    let bufs: Vec<(String, Vec<usize>, Vec<u8>)> = w
        .layers
        .iter()
        .enumerate()
        .flat_map(|(i, l)| {
            let (wn, bn) = layer_names(i);
            [
                (wn, vec![l.out, l.inp], le_bytes(&l.weight)),
                (bn, vec![l.out], le_bytes(&l.bias)),
            ]
        })
        .collect();
    let views = bufs
        .iter()
        .map(|(n, shape, data)| {
            TensorView::new(Dtype::F32, shape.clone(), data)
                .map(|v| (n.clone(), v))
                .map_err(|e| WeightsError::whole(e.to_string()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let info = HashMap::from([("format".to_string(), FORMAT.to_string())]);
    safetensors::serialize(views, Some(info)).map_err(|e| WeightsError::whole(e.to_string()))
}

/// Reads actor weights from safetensors bytes.
pub fn weights_from_safetensors(bytes: &[u8]) -> Result<ActorWeights, WeightsError> {
    let st = SafeTensors::deserialize(bytes)
        .map_err(|e| WeightsError::whole(format!("not a safetensors file ({e})")))?;
    let mut layers = Vec::new();
    for i in 0.. {
        let (wn, bn) = layer_names(i);
        let Ok(w) = st.tensor(&wn) else { break };
        let b = st
            .tensor(&bn)
            .map_err(|_| WeightsError::whole(format!("`{bn}` is missing")))?;
        if w.dtype() != Dtype::F32 || b.dtype() != Dtype::F32 {
            return Err(WeightsError::layer(i, "tensors must be F32"));
        }
        let (ws, bs) = (w.shape(), b.shape());
        if ws.len() != 2 || bs.len() != 1 || bs[0] != ws[0] {
            return Err(WeightsError::layer(
                i,
                format!("shapes {ws:?} and {bs:?} do not form a dense layer"),
            ));
        }
        layers.push(LayerWeights {
            out: ws[0],
            inp: ws[1],
            weight: f32s(w.data()),
            bias: f32s(b.data()),
        });
    }
    let w = ActorWeights { layers };
    w.validate()?;
    Ok(w)
}
