//! Helpers shared by the integration tests: scene paths and runs of scene text.
#![allow(dead_code)] // reason: each test binary uses its own subset

use std::path::{Path, PathBuf};

use cranetwin::app::{RunRequest, run};
use cranetwin::sim::Signals;

/// A scene of the repository's `scenes/`.
pub fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
}

/// Runs scene text (written to a temporary file) for `duration_s`.
pub fn run_text(text: &str, duration_s: f64) -> Result<Signals, String> {
    let dir = tempfile::tempdir().expect("tmp");
    let path = dir.path().join("scene.toml");
    std::fs::write(&path, text).expect("write");
    run(&RunRequest {
        scene: path,
        duration_s: Some(duration_s),
        ..RunRequest::default()
    })
    .map(|o| o.signals)
    .map_err(|e| format!("{e:#}"))
}

/// A recorded column by name (a missing one fails the test, naming it).
pub fn col(s: &Signals, name: &str) -> Vec<f64> {
    s.column(name).unwrap_or_else(|| panic!("column {name}"))
}

/// Largest minus smallest value.
pub fn spread(v: &[f64]) -> f64 {
    let (lo, hi) = v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    hi - lo
}
