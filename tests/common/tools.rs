//! The executables of the command-line tools (package `depthrelief-tools`), for the CLI tests.

use std::collections::HashMap;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::sync::OnceLock;

/// The tools the CLI tests run: the binaries of `depthrelief-tools`, then its example.
const BINS: [&str; 4] = ["render", "bake", "compare", "start_bound"];
const EXAMPLE: &str = "tradeoff";

/// The `render`, `bake`, `compare`, `start_bound` and `tradeoff` executables by name, located
/// once per test process by `cargo build -p depthrelief-tools --bin render --bin bake --bin
/// compare --bin start_bound --example tradeoff` in the profile this test was built with (a no-op once they are up to
/// date) and read from cargo's JSON messages. Panics with cargo's errors if the build fails, or
/// if cargo reports no executable for one of them.
pub fn tool_bins() -> &'static HashMap<String, PathBuf> {
    static TOOLS: OnceLock<HashMap<String, PathBuf>> = OnceLock::new();
    TOOLS.get_or_init(|| {
        let profile = if cfg!(debug_assertions) {
            "test"
        } else {
            "release"
        };
        let mut targets = vec!["-p", "depthrelief-tools"];
        for bin in BINS {
            targets.extend(["--bin", bin]);
        }
        targets.extend(["--example", EXAMPLE]);
        let out = Command::new(env!("CARGO"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .arg("build")
            .args(&targets)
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
            "cargo build {} --profile {profile} failed:\n{}",
            targets.join(" "),
            String::from_utf8_lossy(&out.stderr)
        );
        let wanted: Vec<&str> = BINS.iter().copied().chain([EXAMPLE]).collect();
        let bins: HashMap<String, PathBuf> = String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
            .filter(|m| m["reason"] == "compiler-artifact")
            .filter_map(|m| {
                let name = m["target"]["name"].as_str()?;
                if !wanted.contains(&name) {
                    return None;
                }
                let exe = m["executable"].as_str()?;
                Some((name.to_owned(), PathBuf::from(exe)))
            })
            .collect();
        for name in wanted {
            assert!(
                bins.contains_key(name),
                "cargo reported no {name} executable"
            );
        }
        bins
    })
}
