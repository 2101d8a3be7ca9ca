//! Property test of scene input: random and edge values for every key the scene schema lists,
//! values of the wrong type, and keys removed. Each spoiled scene is either refused with one
//! line naming a key it spoiled, or it validates and runs (cut to 0.5 s) to a typed end.
//!
//! Values go in through `overrides::parse_scene`, exactly as the same line in a scene file
//! would; removals are made on the scene's full text (every default written out). The seed
//! and the case count are fixed, and nothing is persisted: a failure prints its shrunk input,
//! which then goes below as a regression case.

use std::path::PathBuf;
use std::sync::LazyLock;

use ballplate_lab::overrides::{Override, parse_scene};
use ballplate_lab::schema::{KeyDoc, keys, scene_schema};
use ballplate_lab::{End, Scene, run};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

const CASES: u32 = 2048;
const SEED: u64 = 10;
/// Runs are cut to this: a few control periods, so the whole property takes seconds.
const RUN_S: f64 = 0.5;

fn proptest_config() -> Config {
    Config {
        cases: CASES,
        rng_seed: RngSeed::Fixed(SEED),
        failure_persistence: None,
        ..Config::default()
    }
}

fn repo_path(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

/// The scenes spoiled: one per controller family, each with every default written out so
/// every key is there to be spoiled or removed.
static BASES: LazyLock<Vec<(PathBuf, String)>> = LazyLock::new(|| {
    [
        "scenes/paper/fig05_mpc3.toml",
        "scenes/paper/fig09_pid.toml",
        "scenes/paper/fig10_lqr1.toml",
    ]
    .iter()
    .map(|rel| {
        let path = repo_path(rel);
        let scene = Scene::load(&path).expect("the paper scenes load");
        (path, scene.to_toml().expect("a scene writes back"))
    })
    .collect()
});

/// Every value key of the scene schema (not the tables, not the keys inside arrays of
/// tables, which no dotted override can address).
static KEYS: LazyLock<Vec<KeyDoc>> = LazyLock::new(|| {
    keys(&scene_schema())
        .into_iter()
        .filter(|k| !k.is_table && !k.key.contains("[]"))
        .collect()
});

/// The numbers a range's text names (`[0, 1]`, `> 0`, `≤ 0.5`), so the edges get tried.
fn range_numbers(range: &str) -> Vec<f64> {
    range
        .split(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | '-' | 'e' | '+')))
        .filter_map(|w| w.parse::<f64>().ok())
        .collect()
}

/// Names an enumerated string key accepts (`one of mean, median`).
fn range_words(range: &str) -> Vec<String> {
    range
        .strip_prefix("one of ")
        .map(|r| {
            r.split(',')
                .map(|w| w.trim().trim_matches('"').to_string())
                .collect()
        })
        .unwrap_or_default()
}

/// A float no rig has, or one at or just past an edge of `range`.
fn float_value(range: &str) -> BoxedStrategy<f64> {
    let mut edges: Vec<f64> = vec![
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        -1.0,
        0.0,
        -0.0,
        1e-12,
        1e12,
        f64::MAX,
        f64::MIN_POSITIVE,
    ];
    for n in range_numbers(range) {
        edges.extend([n, n * (1.0 + 1e-9) + 1e-12, n * (1.0 - 1e-9) - 1e-12]);
    }
    prop_oneof![
        2 => prop::sample::select(edges),
        1 => -10.0f64..10.0,
        1 => any::<f64>(),
    ]
    .boxed()
}

fn int_value(range: &str) -> BoxedStrategy<i64> {
    let mut edges: Vec<i64> = vec![-1, 0, 1, 1 << 31, 1 << 40, i64::MAX, i64::MIN];
    for n in range_numbers(range) {
        let n = n as i64;
        edges.extend([n.saturating_sub(1), n, n.saturating_add(1)]);
    }
    prop_oneof![2 => prop::sample::select(edges), 1 => -1000i64..100_000].boxed()
}

fn float(range: &str) -> BoxedStrategy<toml::Value> {
    float_value(range).prop_map(toml::Value::Float).boxed()
}

fn pair(range: &str) -> BoxedStrategy<toml::Value> {
    prop::collection::vec(float_value(range), 0..4)
        .prop_map(|v| toml::Value::Array(v.into_iter().map(toml::Value::Float).collect()))
        .boxed()
}

/// A value of some type, whatever the key wants: the wrong-type cases.
fn any_type() -> BoxedStrategy<toml::Value> {
    prop_oneof![
        any::<bool>().prop_map(toml::Value::Boolean),
        "[a-z_ ]{0,8}".prop_map(toml::Value::String),
        any::<i64>().prop_map(toml::Value::Integer),
        any::<f64>().prop_map(toml::Value::Float),
        prop::collection::vec(any::<i64>().prop_map(toml::Value::Integer), 0..3)
            .prop_map(toml::Value::Array),
        Just(toml::Value::Table(toml::Table::new())),
    ]
    .boxed()
}

/// Values of the key's own type (edges and random), from its schema entry.
fn typed_value(doc: &KeyDoc) -> BoxedStrategy<toml::Value> {
    let r = doc.range.as_str();
    let ty = doc.ty.as_str();
    if ty == "integer" {
        int_value(r).prop_map(toml::Value::Integer).boxed()
    } else if ty == "number" {
        float(r)
    } else if ty == "bool" {
        any::<bool>().prop_map(toml::Value::Boolean).boxed()
    } else if ty == "string" {
        let mut words = range_words(r);
        words.extend(["".to_string(), "none".to_string()]);
        prop_oneof![
            prop::sample::select(words).prop_map(toml::Value::String),
            "[a-z0-9_]{0,6}".prop_map(toml::Value::String),
        ]
        .boxed()
    } else if ty.contains(" or ") {
        prop_oneof![float(r), pair(r)].boxed()
    } else if ty.starts_with('[') {
        pair(r)
    } else {
        any_type()
    }
}

/// One thing done to a scene.
#[derive(Clone, Debug)]
enum Spoil {
    /// `key = value` as an override.
    Set(Override),
    /// The key's line removed from the file.
    Remove(String),
}

impl Spoil {
    fn key(&self) -> &str {
        match self {
            Spoil::Set(o) => &o.key,
            Spoil::Remove(k) => k,
        }
    }
}

fn spoil() -> impl Strategy<Value = Spoil> {
    (0..KEYS.len()).prop_flat_map(|i| {
        let doc = &KEYS[i];
        let key = doc.key.clone();
        let set = |v: BoxedStrategy<toml::Value>, key: String| {
            v.prop_map(move |value| {
                Spoil::Set(Override {
                    key: key.clone(),
                    value,
                })
            })
        };
        let component = if doc.ty.starts_with('[') || doc.ty.contains(" or ") {
            let k = key.clone();
            (0..3usize, float_value(&doc.range))
                .prop_map(move |(j, v)| {
                    Spoil::Set(Override {
                        key: format!("{k}[{j}]"),
                        value: toml::Value::Float(v),
                    })
                })
                .boxed()
        } else {
            set(typed_value(doc), key.clone()).boxed()
        };
        prop_oneof![
            4 => set(typed_value(doc), key.clone()),
            2 => set(any_type(), key.clone()),
            1 => component,
            1 => Just(Spoil::Remove(key)),
        ]
    })
}

/// Removes a dotted key from a table; true if it was there.
fn remove(table: &mut toml::Table, key: &str) -> bool {
    match key.split_once('.') {
        None => table.remove(key).is_some(),
        Some((head, rest)) => match table.get_mut(head) {
            Some(toml::Value::Table(t)) => remove(t, rest),
            _ => false,
        },
    }
}

/// The key's last part without an index: what a one-line error has to name.
fn leaf(key: &str) -> &str {
    let last = key.rsplit('.').next().unwrap_or(key);
    last.split('[').next().unwrap_or(last)
}

fn check(base: usize, spoils: &[Spoil]) -> Result<(), TestCaseError> {
    let (path, full) = &BASES[base % BASES.len()];
    let mut table: toml::Table = toml::from_str(full).expect("the full scene is TOML");
    let mut overrides = Vec::new();
    let mut spoiled = Vec::new();
    for s in spoils {
        match s {
            Spoil::Set(o) => overrides.push(o.clone()),
            Spoil::Remove(k) => {
                if !remove(&mut table, k) {
                    continue;
                }
            }
        }
        spoiled.push(leaf(s.key()).to_string());
    }
    let text = toml::to_string(&table).expect("a table writes back");
    let label = format!("{spoils:?}");
    match parse_scene(&text, path, &overrides) {
        Err(e) => {
            prop_assert_eq!(e.0.lines().count(), 1, "{}: {}", label, e.0);
            // The label "(with k=v, …)" names every override: the key must be named before it.
            let message = e.0.split(" (with ").next().unwrap_or(&e.0);
            prop_assert!(
                spoiled.iter().any(|k| message.contains(k.as_str())),
                "{}: the error names none of {:?}: {}",
                label,
                spoiled,
                e.0
            );
        }
        Ok(mut scene) => {
            scene.duration_s = scene.duration_s.min(RUN_S);
            match run(&scene, None) {
                Ok(r) => {
                    prop_assert!(matches!(r.end, End::Completed | End::Plant(_)));
                    prop_assert!(r.duration_s <= scene.duration_s + 1e-6, "{label}");
                    for row in &r.trace {
                        prop_assert!(
                            row.u_cmd.iter().all(|u| u.is_finite()),
                            "{}: u = {:?} at {} s",
                            label,
                            row.u_cmd,
                            row.t
                        );
                    }
                }
                // A scene that validates but cannot start (a design that fails) is refused
                // the same way: one line naming a key.
                Err(e) => {
                    prop_assert_eq!(e.lines().count(), 1, "{}: {}", label, e);
                    prop_assert!(
                        spoiled.iter().any(|k| e.contains(k.as_str())),
                        "{}: the run's error names none of {:?}: {}",
                        label,
                        spoiled,
                        e
                    );
                }
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(proptest_config())]

    #[test]
    fn any_spoiled_scene_is_refused_naming_a_key_or_runs_to_a_typed_end(
        base in 0..3usize,
        spoils in prop::collection::vec(spoil(), 1..4),
    ) {
        check(base, &spoils)?;
    }
}

/// The property reaches every key: the schema lists them, and there are many.
#[test]
fn the_schema_lists_the_scene_keys() {
    let names: Vec<&str> = KEYS.iter().map(|k| k.key.as_str()).collect();
    assert!(names.len() > 60, "only {} keys: {names:?}", names.len());
    for k in ["duration_s", "plant.ball.mass_kg", "controller.preset"] {
        assert!(names.contains(&k), "{k} missing from {names:?}");
    }
}

/// What the property found, each shrunk to one spoil (base 0 = MPC3, 2 = LQR1), kept so a
/// change of seed or strategy cannot lose them. Each was refused without naming its key, or
/// (controller.n) aborted the process on a huge allocation.
#[test]
fn what_the_property_found() {
    let set = |key: &str, value: toml::Value| {
        Spoil::Set(Override {
            key: key.into(),
            value,
        })
    };
    let found = [
        (
            0,
            set("constraints.du_max_deg", toml::Value::Boolean(false)),
        ),
        (
            2,
            set(
                "controller.k",
                toml::Value::Array(vec![
                    toml::Value::Float(f64::INFINITY),
                    toml::Value::Float(0.0),
                ]),
            ),
        ),
        (0, set("plant.plate.width_m", toml::Value::Float(3.7e-119))),
        (0, set("controller.n", toml::Value::Integer(1 << 40))),
        (0, set("controller.nu", toml::Value::Integer(1 << 31))),
        (0, set("controller.ts_s", toml::Value::Float(f64::NAN))),
        (
            0,
            set("plant.servo.travel_min_rad", toml::Value::Float(-7.22)),
        ),
        (0, set("kalman.sigma_accel", toml::Value::Float(1e12))),
        (
            2,
            set(
                "plant.linkage.arm_m",
                toml::Value::Float(3.4725480079606667e-305),
            ),
        ),
        (
            0,
            set(
                "controller.lambda",
                toml::Value::Array(vec![toml::Value::Float(0.0), toml::Value::Float(1e12)]),
            ),
        ),
    ];
    for (base, spoil) in found {
        check(base, std::slice::from_ref(&spoil)).unwrap_or_else(|e| panic!("{spoil:?}: {e}"));
    }
}
