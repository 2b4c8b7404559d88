//! End-to-end tests of the `start_bound` tool: its table on a small scene (the oracle starts
//! sit at their fractions of the hit, a start close to the hit is cheaper than the baked one,
//! no group is charged less than its mean) and its errors on bad flags.

mod common;

use std::path::Path;
use std::process::{Command, Output};

fn bin() -> &'static Path {
    &common::tools::tool_bins()["start_bound"]
}

fn run(args: &[&str]) -> Output {
    Command::new(bin())
        .args(args)
        .output()
        .expect("run the start_bound tool")
}

/// The table's rows: (start, level, start / hit, fetches, charged).
fn rows(stdout: &str) -> Vec<(String, String, f64, f64, f64)> {
    stdout
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| start |") && !l.starts_with("| ---"))
        .map(|l| {
            let c: Vec<&str> = l.trim_matches('|').split('|').map(str::trim).collect();
            assert_eq!(c.len(), 5, "row {l}");
            let num = |s: &str| s.parse::<f64>().unwrap_or_else(|_| panic!("number in {l}"));
            (
                c[0].to_owned(),
                c[1].to_owned(),
                num(c[2]),
                num(c[3]),
                num(c[4]),
            )
        })
        .collect()
}

#[test]
fn table_on_a_small_plane() {
    let o = run(&[
        "--scene",
        "plane",
        "--height",
        "builtin:bumps",
        "--view",
        "30,60",
        "--size",
        "64",
        "--dirs",
        "16x8",
        "--maps",
        "32",
        "--fractions",
        "0.5,0.99",
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = rows(&out);
    assert_eq!(r.len(), 5, "{out}");
    assert_eq!(r[0].0, "the safe start (baked)");
    for (start, level, share, mean, charged) in &r {
        assert!(*mean >= 1.0, "{start} {level}: the start's fetch at least");
        assert!(
            charged >= mean,
            "{start} {level}: charged {charged} < mean {mean}"
        );
        if let Some(f) = start
            .strip_prefix("oracle ")
            .and_then(|s| s.split(' ').next())
        {
            let f: f64 = f.parse().expect("fraction");
            assert!((share - f).abs() <= 0.006, "{start}: start / hit {share}");
        }
    }
    // A start at 0.99 of the hit from level 0 costs less than the baked bound.
    let close = r
        .iter()
        .find(|x| x.0 == "oracle 0.99 × hit" && x.1 == "0")
        .expect("the 0.99 row from level 0");
    assert!(close.3 < r[0].3, "{out}");
}

#[test]
fn bad_flags_name_the_flag() {
    for (args, flag) in [
        (vec!["--fractions", "0.5,1.5"], "--fractions"),
        (vec!["--scene", "teapot"], "--scene"),
        (vec!["--view", "30"], "--view"),
        (vec!["--height", "builtin:nope"], "--height"),
    ] {
        let o = run(&args);
        assert!(!o.status.success(), "{args:?} succeeded");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(flag), "{args:?}: {err}");
    }
}
