//! A law to compare: a preset with options, `mpc3`, `mpc3:solver=qp`,
//! `mpc3:lag_s=[0.05,0.05],n=30`, or a learned policy file, `scenes/policies/x.json` (in the
//! scene's preset's loop) or `mpc3:policy=x.json`. Each option is a `controller.*` key of the
//! scene, applied as `--set controller.KEY=VALUE` would be, so a law is checked exactly as a
//! scene line is. A caller's own law ([`OwnLaw`]: a Python function, a Rust law through the
//! trait) is named by its name and runs in the scene's preset's loop.

use crate::overrides::{self, Override};
use ballplate_design::presets::Preset;

/// A parsed law.
#[derive(Clone, Debug, PartialEq)]
pub struct Law {
    /// The law as the user wrote it (its name in tables).
    pub spec: String,
    /// The `controller.*` keys it sets, in order.
    pub overrides: Vec<Override>,
}

/// A law the caller brings: its name in tables and how it flies one run (the scene with the
/// rig's plant and the `--set` keys, the panel seed). It runs on the comparison's threads.
#[derive(Clone, Copy)]
pub struct OwnLaw<'a> {
    /// The law's name, as `--law` would give it (not a preset's name or a policy file).
    pub name: &'a str,
    /// One run.
    pub run: &'a (dyn Fn(&crate::Scene, u64) -> Result<crate::RunResult, String> + Sync),
}

/// Splits `a=1,b=[1,2]` at the commas outside brackets and quotes.
fn options(text: &str) -> Vec<&str> {
    let (mut depth, mut quoted, mut start, mut out) = (0i32, false, 0, Vec::new());
    for (i, c) in text.char_indices() {
        match c {
            '"' => quoted = !quoted,
            '[' | '{' if !quoted => depth += 1,
            ']' | '}' if !quoted => depth -= 1,
            ',' if depth == 0 && !quoted => {
                out.push(&text[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(&text[start..]);
    out
}

/// Parses a law; the error is one sentence naming the law and what was expected.
pub fn parse_law(spec: &str) -> Result<Law, String> {
    let err = |m: String| format!("law `{spec}`: {m}");
    let (head, rest) = match spec.split_once(':') {
        Some((h, r)) => (h.trim(), Some(r)),
        None => (spec.trim(), None),
    };
    let mut out = Vec::new();
    let policy = head.ends_with(".json");
    if policy {
        out.push(overrides::parse(&format!("controller.policy={head}")).map_err(err)?);
    } else if Preset::NAMES.contains(&head) {
        out.push(overrides::parse(&format!("controller.preset={head}")).map_err(err)?);
    } else {
        return Err(err(format!(
            "`{head}` is neither a preset ({}) nor a policy file (.json)",
            Preset::NAMES.join(", ")
        )));
    }
    for option in rest.map(options).unwrap_or_default() {
        let (key, value) = option.split_once('=').ok_or_else(|| {
            err(format!(
                "option `{option}` must be KEY=VALUE (a controller key)"
            ))
        })?;
        let key = key.trim();
        if key.is_empty() || key.contains('.') {
            return Err(err(format!(
                "option `{option}`: KEY is a controller key without its table (solver, lag_s, prediction, policy, n, lambda, …)"
            )));
        }
        out.push(overrides::parse(&format!("controller.{key}={value}")).map_err(err)?);
    }
    Ok(Law {
        spec: spec.to_string(),
        overrides: out,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_options_and_policies() {
        let l = parse_law("mpc3:solver=qp,lag_s=[0.05, 0.05]").unwrap();
        let keys: Vec<String> = l.overrides.iter().map(ToString::to_string).collect();
        assert_eq!(
            keys,
            [
                "controller.preset=\"mpc3\"",
                "controller.solver=\"qp\"",
                "controller.lag_s=[0.05, 0.05]"
            ]
        );
        let p = parse_law("policies/x.json").unwrap();
        assert_eq!(p.overrides[0].key, "controller.policy");
        assert!(parse_law("mpc9").unwrap_err().contains("neither a preset"));
        assert!(parse_law("mpc3:solver").unwrap_err().contains("KEY=VALUE"));
        assert!(
            parse_law("mpc3:plant.ball.mass_kg=1")
                .unwrap_err()
                .contains("controller key")
        );
    }
}
