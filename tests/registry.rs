//! Every method of the registry reaches every front end by its registry entry alone: the
//! comparison and the trade-off sweep measure every method but the ground truth, the benches
//! time every method. (`render --method` is `tests/render_cli.rs`'s
//! `every_registered_method_writes_all_outputs`; the viewer's menu is `tests/viewer.rs`'s
//! `the_viewer_offers_every_gpu_method`.)

mod common;

#[path = "../benches/common/methods.rs"]
mod bench_methods;

use std::collections::BTreeSet;
use std::process::Command;

use depthrelief::bake::methods::MethodId;

/// The registry names of the methods a comparison measures: all but the ground truth.
fn measured() -> BTreeSet<String> {
    MethodId::ALL
        .into_iter()
        .filter(|m| m.info().ladder.is_some())
        .map(|m| m.name().to_owned())
        .collect()
}

/// The distinct values of column `name` of a CSV file.
fn column(path: &std::path::Path, name: &str) -> BTreeSet<String> {
    let mut reader = csv::Reader::from_path(path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let col = reader
        .headers()
        .expect("a header")
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("{path:?} has no column {name}"));
    reader
        .records()
        .map(|r| r.expect("a record")[col].to_owned())
        .collect()
}

#[test]
fn the_benches_time_every_method() {
    let timed: BTreeSet<String> = bench_methods::methods().into_iter().map(|m| m.0).collect();
    for id in MethodId::ALL {
        assert!(timed.contains(id.name()), "the benches leave out {id}");
    }
    // Their baked data serves every method.
    let field = depthrelief::bake::builtin::Builtin::Pyramids.build(32);
    let data = bench_methods::baked(&field, 0.1);
    for (name, m) in bench_methods::methods() {
        assert!(data.tracer(&field, m).is_ok(), "{name}");
    }
}

#[test]
fn the_comparison_measures_every_method_but_the_ground_truth() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(&common::tools::tool_bins()["compare"])
        .args(["--no-gpu", "--scenes", "default", "--thetas", "60"])
        .args(["--size", "24", "--search-size", "16", "--out"])
        .arg(dir.path())
        .output()
        .expect("run compare");
    assert!(
        o.status.success(),
        "compare failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // Every registry method but the ground truth, and the tool's own rows: `Method::auto`'s
    // choices and the frame without a trace.
    let mut expected = measured();
    expected.extend(["auto".to_owned(), "no-fetch".to_owned()]);
    assert_eq!(
        column(&dir.path().join("comparison.csv"), "method"),
        expected
    );
}

#[test]
fn the_sweep_measures_every_method_but_the_ground_truth() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t");
    let o = Command::new(&common::tools::tool_bins()["tradeoff"])
        .args([
            "--quick",
            "--no-gpu",
            "--no-auto",
            "--size",
            "16x16",
            "--ground-size",
            "32",
            "--ground-rate",
            "2",
            "--out",
        ])
        .arg(&out)
        .output()
        .expect("run tradeoff");
    assert!(
        o.status.success(),
        "tradeoff failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // The sweep's `method` column holds its series: the registry names and named settings.
    let series = column(&out.join("tradeoff.csv"), "method");
    // The ground scene measures every method too, at level 0 and footprint-aware.
    let ground = column(&out.join("ground.csv"), "series");
    let modes = column(&out.join("ground.csv"), "footprint_aware");
    for name in measured() {
        assert!(
            series.contains(&name),
            "the sweep leaves out {name}: {series:?}"
        );
        assert!(
            ground.contains(&name),
            "the ground leaves out {name}: {ground:?}"
        );
    }
    assert_eq!(
        modes,
        BTreeSet::from(["false".to_owned(), "true".to_owned()])
    );
}
