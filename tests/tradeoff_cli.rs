//! The `tradeoff` example end to end, small: `--quick` at 40×40 pixels without the GPU and
//! without `Bake::auto` (CI has lavapipe, but the GPU timing of the sweep is a measurement, not a
//! test). Checks that the CSV holds every method × scene × view with sane figures, that the
//! charts and the report are written and agree with the CSV, and that a bad flag writes nothing.

mod common;

use common::examples::example_bins;
use std::collections::HashSet;
use std::process::Command;

const SERIES: [&str; 4] = ["relief", "pom", "depthmap", "depthmap-safe"];
const SCENES: [&str; 3] = ["default", "rocks", "bevy-cube"];
const THETAS: [u32; 5] = [0, 45, 70, 80, 85];

fn tradeoff() -> Command {
    let mut c = Command::new(&example_bins()["tradeoff"]);
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

#[test]
fn quick_sweep_covers_every_method_scene_and_view() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t");
    let o = tradeoff()
        .args([
            "--quick",
            "--no-gpu",
            "--no-auto",
            "--size",
            "40x40",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "tradeoff failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let mut reader = csv::Reader::from_path(out.join("tradeoff.csv")).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    for col in [
        "scene",
        "height_map",
        "theta",
        "method",
        "params",
        "mean_height_fetches",
        "mean_depthmap_fetches",
        "gpu_ms",
        "memory_bytes",
        "bake_ms",
        "mean_err_texels",
        "p99_err_texels",
        "wrong_surface_share",
    ] {
        assert!(header.iter().any(|h| h == col), "no column {col}");
    }
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let mut seen = HashSet::new();
    let mut rows = 0;
    for rec in reader.records() {
        let rec = rec.unwrap();
        rows += 1;
        let method = rec[col("method")].to_owned();
        let theta: f64 = rec[col("theta")].parse().unwrap();
        seen.insert((rec[col("scene")].to_owned(), theta as u32, method.clone()));
        let num = |c: &str| rec[col(c)].parse::<f64>().unwrap();
        let wrong = num("wrong_surface_share");
        assert!((0.0..=1.0).contains(&wrong), "{rec:?}");
        assert!(num("mean_height_fetches") > 0.0, "{rec:?}");
        assert!(num("p99_err_texels") >= 0.0, "{rec:?}");
        assert!(rec[col("gpu_ms")].is_empty(), "--no-gpu times nothing");
        let dm = method.starts_with("depthmap");
        assert_eq!(num("memory_bytes") > 0.0, dm, "{rec:?}");
        assert_eq!(!rec[col("bake_ms")].is_empty(), dm, "{rec:?}");
        let expected_map_fetches = match method.as_str() {
            "depthmap" => 1.0,
            "depthmap-safe" => 4.0,
            _ => 0.0,
        };
        assert_eq!(
            num("mean_depthmap_fetches"),
            expected_map_fetches,
            "{rec:?}"
        );
    }
    for s in SCENES {
        for t in THETAS {
            for m in SERIES {
                assert!(
                    seen.contains(&(s.to_owned(), t, m.to_owned())),
                    "no {m} row for {s} at θ {t}"
                );
            }
        }
    }
    assert!(rows >= SCENES.len() * THETAS.len() * SERIES.len());
    let svg = std::fs::read_to_string(out.join("tradeoff.svg")).unwrap();
    assert!(svg.starts_with("<svg"), "not an SVG");
    for m in SERIES {
        assert!(svg.contains(m), "the chart's legend has no {m}");
    }
    let png = image::open(out.join("tradeoff.png")).unwrap().to_rgb8();
    assert_eq!(png.dimensions(), (1800, 36 + 3 * 560));
    // Not blank: many colours, the methods' among them (relief's blue, the depth maps' red).
    let colours: HashSet<[u8; 3]> = png.pixels().map(|p| p.0).collect();
    assert!(colours.len() > 50, "{} colours", colours.len());
    assert!(colours.contains(&[0x1f, 0x77, 0xb4]) && colours.contains(&[0xd6, 0x27, 0x28]));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## Depth maps against relief at wrong-surface ≤ 1 %"));
    assert!(report.contains("## The paper's 192 KB"));
    for s in SCENES {
        assert!(report.contains(&format!("### {s}, θ = 85°")), "report: {s}");
    }
}

#[test]
fn bad_scene_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t");
    let o = tradeoff()
        .args(["--quick", "--no-gpu", "--scenes", "moon", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("'moon' is not a scene"), "{err}");
    assert!(!out.exists());
}
