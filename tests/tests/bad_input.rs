//! Bad input never panics: every numeric key a scene has, set to values no rig has, either
//! fails validation with one line naming that key, or runs to a typed end.

use ballplate_lab::overrides::{Override, parse_scene};
use ballplate_lab::{Scene, run};

/// Dotted paths of every number in a TOML table; array elements as `key[i]`.
fn numeric_keys(table: &toml::Table, prefix: &str, out: &mut Vec<(String, Option<usize>)>) {
    for (k, v) in table {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => numeric_keys(t, &key, out),
            toml::Value::Float(_) | toml::Value::Integer(_) => out.push((key, None)),
            toml::Value::Array(a) => {
                for (i, e) in a.iter().enumerate() {
                    if matches!(e, toml::Value::Float(_) | toml::Value::Integer(_)) {
                        out.push((key.clone(), Some(i)));
                    }
                }
            }
            _ => {}
        }
    }
}

fn lookup<'a>(table: &'a toml::Table, key: &str) -> &'a toml::Value {
    let mut parts = key.split('.').peekable();
    let mut t = table;
    loop {
        let p = parts.next().unwrap();
        let v = &t[p];
        if parts.peek().is_none() {
            return v;
        }
        t = v.as_table().unwrap();
    }
}

#[test]
fn every_numeric_key_refuses_or_survives_values_no_rig_has() {
    let path = ballplate_tests::repo_path("scenes/paper/fig05_mpc3.toml");
    let scene = Scene::load(&path).unwrap();
    // The whole scene with every default spelled out, so every key is there to be spoiled.
    let full = toml::to_string(&scene).unwrap();
    let table: toml::Table = toml::from_str(&full).unwrap();
    let mut keys = Vec::new();
    numeric_keys(&table, "", &mut keys);
    assert!(keys.len() > 60, "only {} numeric keys found", keys.len());

    let floats = [f64::NAN, f64::INFINITY, -1.0, 0.0, 1e-12, 1e12];
    // 10⁹ fits every unsigned field of 32 bits or more; 2⁴⁰ none of them.
    let ints = [-1i64, 0, 1_000_000_000, 1 << 40];
    let (mut refused, mut ran) = (0, 0);
    for (key, index) in &keys {
        let original = lookup(&table, key);
        let is_int = match index {
            Some(i) => original.as_array().unwrap()[*i].is_integer(),
            None => original.is_integer(),
        };
        let values: Vec<toml::Value> = if is_int {
            ints.iter().map(|&v| toml::Value::Integer(v)).collect()
        } else {
            floats.iter().map(|&v| toml::Value::Float(v)).collect()
        };
        for bad in values {
            let value = match index {
                Some(i) => {
                    let mut a = original.as_array().unwrap().clone();
                    a[*i] = bad;
                    toml::Value::Array(a)
                }
                None => bad,
            };
            let o = Override {
                key: key.clone(),
                value,
            };
            let label = o.to_string();
            match parse_scene(&full, &path, &[o]) {
                Err(e) => {
                    refused += 1;
                    assert_eq!(e.0.lines().count(), 1, "{label}: {}", e.0);
                    let last = key.rsplit('.').next().unwrap();
                    assert!(
                        e.0.contains(last),
                        "{label}: the error does not name it: {}",
                        e.0
                    );
                }
                Ok(mut s) => {
                    ran += 1;
                    // Long enough for a few control periods; the grid would take hours at 60 s.
                    s.duration_s = s.duration_s.min(0.5);
                    let outcome = std::panic::catch_unwind(|| run(&s, None));
                    let result = outcome.unwrap_or_else(|_| panic!("{label}: the run panicked"));
                    if let Ok(r) = result {
                        assert!(
                            r.duration_s <= s.duration_s + 1e-6,
                            "{label}: {}",
                            r.duration_s
                        );
                        assert!(r.metrics.ise.x.is_finite() || r.trace.is_empty(), "{label}");
                    }
                }
            }
        }
    }
    eprintln!("{refused} refused, {ran} ran");
    assert!(refused > 0 && ran > 0);
}
