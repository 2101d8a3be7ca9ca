//! End-to-end tests of ballplate live in `tests/`; this library holds what they share.

use std::path::PathBuf;

/// A path inside the repository. The package folder comes from the environment cargo sets
/// when it runs a test, not from the compile-time value: a target folder shared between
/// checkouts (as CI's is) can hold a test binary built in another checkout, and its baked-in
/// path would read that checkout's files.
pub fn repo_path(relative: &str) -> PathBuf {
    let package = std::env::var_os("CARGO_MANIFEST_DIR")
        .map_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")), PathBuf::from);
    package.join("..").join(relative)
}

/// The ideal lab (`scenes/labs/ideal_lab.toml`): the twin's defaults for every key the
/// calibration fits, as overrides. The paper scenes run on the calibrated rig; the tests that
/// pin the twin against the paper's *model* run them on this lab.
pub fn ideal_lab() -> Vec<ballplate_lab::overrides::Override> {
    ballplate_lab::overrides::load_plant_file(&repo_path("scenes/labs/ideal_lab.toml"))
        .expect("scenes/labs/ideal_lab.toml is a plant file")
}

/// The paper scene `scenes/paper/{name}.toml` on the ideal lab, with `extra` overrides after.
pub fn paper_on_ideal_lab(
    name: &str,
    extra: &[ballplate_lab::overrides::Override],
) -> ballplate_lab::Scene {
    let mut o = ideal_lab();
    o.extend_from_slice(extra);
    ballplate_lab::overrides::load_scene(&repo_path(&format!("scenes/paper/{name}.toml")), &o)
        .expect("the paper scene loads")
}

pub use ballplate_lab::scratch::Scratch;

/// [`Scratch`] named `name`, made unique to this process.
pub fn scratch(name: &str) -> Scratch {
    Scratch::new(name)
}
