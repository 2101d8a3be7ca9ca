//! The README's run command (`cargo run --release -p ballplate`), the Python extension's build
//! (`maturin develop --release`, which builds `-p ballplate-python`) and its test command
//! (`cargo test --release --workspace`) must resolve the same features for every shared
//! dependency: where they differ, Cargo builds a second copy of that crate and of everything
//! above it, and a new user waits ten more minutes between the two commands.
//! `crates/workspace-hack` lists the features only the test build turns on; this test fails,
//! naming the package and the features to add there, when a dependency change makes the sets
//! differ again.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Command;

/// Package ("name vX.Y.Z") to the feature sets `cargo tree` resolves for it (one per
/// occurrence; a package built for the host and for the target may appear with two).
type Features = BTreeMap<String, BTreeSet<String>>;

fn resolved_features(selection: &[&str], edges: &str) -> Features {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let output = Command::new(cargo)
        .current_dir(&root)
        .args(["tree", "--offline", "--prefix", "none"])
        .args(["--format", "{p} {f}", "--edges", edges])
        .args(selection)
        .output()
        .expect("cargo tree starts");
    assert!(
        output.status.success(),
        "cargo tree {selection:?} failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    let mut features = Features::new();
    for line in String::from_utf8(output.stdout).expect("utf-8").lines() {
        let line = line.trim_end().trim_end_matches(" (*)");
        let tokens: Vec<&str> = line.split_whitespace().collect();
        if tokens.len() < 2 {
            continue;
        }
        let package = format!("{} {}", tokens[0], tokens[1]);
        // "{p}" ends with "(path)" for workspace members; "{f}" is one comma-separated token.
        let set = match tokens.last() {
            Some(last) if tokens.len() > 2 && !last.starts_with('(') => last.to_string(),
            _ => String::new(),
        };
        features.entry(package).or_default().insert(set);
    }
    features
}

fn differences(shell: &Features, workspace: &Features) -> Vec<String> {
    shell
        .iter()
        .filter_map(|(package, sets)| {
            let all = workspace.get(package)?;
            (sets != all).then(|| format!("{package}: {sets:?}, the test build {all:?}"))
        })
        .collect()
}

#[test]
fn the_run_command_and_the_python_build_share_the_test_builds_features() {
    let workspace = resolved_features(&["--workspace"], "normal,build,dev");
    assert!(
        workspace.keys().any(|p| p.starts_with("rapier3d ")),
        "cargo tree lists the workspace's dependencies"
    );
    for shell in ["ballplate", "ballplate-python"] {
        let features = resolved_features(&["--package", shell], "normal,build");
        assert!(
            features.len() > 400,
            "{shell} resolves its whole tree ({} packages)",
            features.len()
        );
        let differ = differences(&features, &workspace);
        assert!(
            differ.is_empty(),
            "`-p {shell}` resolves other features than `cargo test --workspace` for {} \
             package(s); add the test build's features to crates/workspace-hack/Cargo.toml:\n{}",
            differ.len(),
            differ.join("\n")
        );
    }
}
