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

/// `Ok` for an unset key or one of the two names `a`, `b`; the error names `key`.
pub fn one_of(v: Option<&str>, key: &str, [a, b]: [&str; 2]) -> Result<(), String> {
    match v {
        None => Ok(()),
        Some(v) if v == a || v == b => Ok(()),
        Some(v) => Err(format!("{key} must be \"{a}\" or \"{b}\", got \"{v}\"")),
    }
}
