//! The executables of the examples, for the CLI tests.

use std::collections::HashMap;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::OnceLock;

/// The `bake`, `render`, `tradeoff` and `start_bound` executables, located through `cargo build --example …` in the
/// profile this test was built with: `cargo test` has already built the examples there, so
/// this is a no-op instead of a second full build.
pub fn example_bins() -> &'static HashMap<String, PathBuf> {
    static BINS: OnceLock<HashMap<String, PathBuf>> = OnceLock::new();
    BINS.get_or_init(|| {
        let profile = if cfg!(debug_assertions) {
            "test"
        } else {
            "release"
        };
        let out = Command::new(env!("CARGO"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args(["build", "--example", "bake", "--example", "render"])
            .args(["--example", "tradeoff", "--example", "start_bound"])
            .args([
                "--profile",
                profile,
                "--message-format=json-render-diagnostics",
            ])
            .stderr(Stdio::piped())
            .output()
            .expect("run cargo build");
        assert!(
            out.status.success(),
            "cargo build --example bake --example render --example tradeoff --example start_bound failed:\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let bins: HashMap<String, PathBuf> = String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
            .filter(|m| m["reason"] == "compiler-artifact")
            .filter_map(|m| {
                let name = m["target"]["name"].as_str()?.to_owned();
                let exe = m["executable"].as_str()?;
                Some((name, PathBuf::from(exe)))
            })
            .collect();
        for name in ["bake", "render", "tradeoff"] {
            assert!(
                bins.contains_key(name),
                "cargo reported no {name} executable"
            );
        }
        bins
    })
}
