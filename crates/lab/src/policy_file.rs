//! A policy file: a learned control law's network as JSON, what a scene's
//! `controller.policy` names and the training scripts write.
//!
//! ```json
//! {
//!   "format": "ballplate-policy", "version": 1,
//!   "observation": ["x_hat", "vx_hat", ...],
//!   "layers": [{"weights": [[...], [...]], "bias": [0, 0], "activation": "linear"}],
//!   "training": {"method": "ars", "seed": 0, ...}
//! }
//! ```
//!
//! `observation` must be `ballplate_control::controllers::policy::OBSERVATION_NAMES` in
//! order (the scaling is the core's, documented there); `layers` chain from those inputs to
//! the two actions, `weights` row-major (one row per unit), activations `linear` or `tanh`;
//! `training` is free-form provenance. Every number must be finite; it is used as f32.

use ballplate_control::controllers::policy::{
    Activation, LAYERS_MAX, Mlp, OBSERVATION_NAMES, PolicyError, WIDTH_MAX,
};
use serde::Deserialize;
use sha2::{Digest, Sha256};
use std::path::Path;

/// The file's `format`.
pub const POLICY_FORMAT: &str = "ballplate-policy";
/// The file's `version`.
pub const POLICY_VERSION: u32 = 1;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PolicyJson {
    format: String,
    version: u32,
    observation: Vec<String>,
    layers: Vec<LayerJson>,
    #[serde(default)]
    #[allow(dead_code)]
    training: serde_json::Value,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LayerJson {
    weights: Vec<Vec<f64>>,
    bias: Vec<f64>,
    activation: String,
}

/// A policy read from its file.
#[derive(Clone, Debug)]
pub struct PolicyFile {
    /// The network, boxed: it is some 12 kB of fixed storage.
    pub net: Box<Mlp>,
    /// SHA-256 of the file's bytes, hex: what identifies the weights a run used.
    pub digest: String,
}

/// Reads and checks the policy file at `path`. Errors name the file and the key.
pub fn load_policy(path: &Path) -> Result<PolicyFile, String> {
    let at = |m: String| format!("{}: {m}", path.display());
    let bytes = std::fs::read(path).map_err(|e| at(format!("cannot read the policy file: {e}")))?;
    let net = parse_policy(&bytes).map_err(at)?;
    Ok(PolicyFile {
        net,
        digest: format!("{:x}", Sha256::digest(&bytes)),
    })
}

/// Parses and checks a policy file's bytes; errors name the key.
pub fn parse_policy(bytes: &[u8]) -> Result<Box<Mlp>, String> {
    let p: PolicyJson = serde_json::from_slice(bytes).map_err(|e| {
        format!("not a policy file (JSON with format, version, observation, layers): {e}")
    })?;
    if p.format != POLICY_FORMAT {
        return Err(format!(
            "format: expected \"{POLICY_FORMAT}\", got \"{}\"",
            p.format
        ));
    }
    if p.version != POLICY_VERSION {
        return Err(format!(
            "version: expected {POLICY_VERSION}, got {}",
            p.version
        ));
    }
    if p.observation != OBSERVATION_NAMES {
        return Err(format!(
            "observation: expected {OBSERVATION_NAMES:?} (the core's policy observation), got {:?}",
            p.observation
        ));
    }
    if p.layers.is_empty() || p.layers.len() > LAYERS_MAX {
        return Err(format!(
            "layers: expected 1 to {LAYERS_MAX} layers, got {}",
            p.layers.len()
        ));
    }
    let mut net = Box::new(Mlp::empty());
    let last = p.layers.len() - 1;
    for (l, layer) in p.layers.iter().enumerate() {
        let activation = match layer.activation.as_str() {
            "linear" => Activation::Linear,
            "tanh" => Activation::Tanh,
            other => {
                return Err(format!(
                    "layers[{l}].activation: expected \"linear\" or \"tanh\", got \"{other}\""
                ));
            }
        };
        let rows = layer.weights.len();
        let cols = layer.weights.first().map_or(0, Vec::len);
        if layer.weights.iter().any(|r| r.len() != cols) {
            return Err(format!(
                "layers[{l}].weights: every row must have the same length"
            ));
        }
        if layer.bias.len() != rows {
            return Err(format!(
                "layers[{l}].bias: expected {rows} numbers (one per row of weights), got {}",
                layer.bias.len()
            ));
        }
        if l == last && rows != 2 {
            return Err(format!(
                "layers[{l}].weights: the last layer gives the two actions: expected 2 rows, got {rows}"
            ));
        }
        let as_f32 = |v: f64| v as f32;
        net.push_layer(
            rows,
            cols,
            |r, c| as_f32(layer.weights[r][c]),
            |r| as_f32(layer.bias[r]),
            activation,
        )
        .map_err(|e| match e {
            PolicyError::Shape {
                rows,
                cols,
                expected_cols,
                ..
            } => format!(
                "layers[{l}].weights: expected 1 to {WIDTH_MAX} rows of {expected_cols} numbers, got {rows} rows of {cols}"
            ),
            PolicyError::NotFinite { .. } => format!(
                "layers[{l}]: every weight and bias must be a finite number (as f32)"
            ),
            other => format!("layers[{l}]: {other:?}"),
        })?;
    }
    let net = (*net).finish().map_err(|e| format!("layers: {e:?}"))?;
    Ok(Box::new(net))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(layers: &str) -> String {
        let names: Vec<String> = OBSERVATION_NAMES
            .iter()
            .map(|n| format!("\"{n}\""))
            .collect();
        format!(
            "{{\"format\": \"ballplate-policy\", \"version\": 1, \"observation\": [{}], \"layers\": {layers}}}",
            names.join(", ")
        )
    }

    fn row(v: f64) -> String {
        format!("[{}]", vec![v.to_string(); 10].join(", "))
    }

    #[test]
    fn a_linear_policy_is_read_and_bad_ones_name_the_key() {
        let good = file(&format!(
            "[{{\"weights\": [{}, {}], \"bias\": [0, 0.5], \"activation\": \"linear\"}}]",
            row(0.125),
            row(0.0)
        ));
        let net = parse_policy(good.as_bytes()).unwrap();
        assert_eq!(net.forward(&[1.0; 10]), [1.25, 0.5]);
        let cases = [
            (
                good.replace("\"linear\"", "\"relu\""),
                "layers[0].activation",
            ),
            (good.replace("[0, 0.5]", "[0]"), "layers[0].bias"),
            (good.replace("\"version\": 1", "\"version\": 2"), "version"),
            (good.replace("\"x_hat\"", "\"x\""), "observation"),
            (good.replace("0.5", "1e39"), "finite"),
            (
                file(&format!(
                    "[{{\"weights\": [{}], \"bias\": [0], \"activation\": \"linear\"}}]",
                    row(0.1)
                )),
                "expected 2 rows",
            ),
            (file("[]"), "layers: expected 1 to 3"),
            ("{".to_string(), "not a policy file"),
        ];
        for (text, key) in cases {
            let e = parse_policy(text.as_bytes()).unwrap_err();
            assert!(e.contains(key), "{key}: {e}");
            assert!(!e.contains('\n'), "one line: {e}");
        }
    }
}
