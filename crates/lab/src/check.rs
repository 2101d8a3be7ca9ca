//! The checks every file's values pass, each error naming the key and what it expects: the
//! scene's and the set-point schedule's alike.

/// `Ok` for a finite number above zero; the error names `key`.
pub fn positive(v: f64, key: &str) -> Result<(), String> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(format!("{key} must be a positive number, got {v}"))
    }
}

/// `Ok` for a finite number; the error names `key`.
pub fn finite(v: f64, key: &str) -> Result<(), String> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(format!("{key} must be a finite number, got {v}"))
    }
}

/// `Ok` for an unset key or one of `names`; the error names `key` and every name.
pub fn one_of<const N: usize>(v: Option<&str>, key: &str, names: [&str; N]) -> Result<(), String> {
    match v {
        None => Ok(()),
        Some(v) if names.contains(&v) => Ok(()),
        Some(v) => {
            let quoted: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
            let expected = match quoted.split_last() {
                Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
                _ => quoted.join(""),
            };
            Err(format!("{key} must be {expected}, got \"{v}\""))
        }
    }
}
