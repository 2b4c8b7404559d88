//! The `tradeoff` example end to end, small: `--quick` at 40×40 pixels without the GPU and
//! without `Bake::auto` (CI has lavapipe, but the GPU timing of the sweep is a measurement, not a
//! test). Checks that the CSV holds every method × scene × view with sane figures (every row
//! with the memory and bake time of its baked data; `maxmip` exact at its default cap and less
//! accurate under a small one; the cone methods with one cone map per scene and kind, 8 bytes a
//! texel, never more fetches than their steps and halvings, and Dummer's conservative cones never
//! past the exact hit and only closer to it with more steps), that the charts and the report are
//! written and agree with the CSV, and that a bad flag writes nothing.

mod common;

use common::tools::tool_bins;
use depthrelief::bake::methods::{MethodId, MethodInfo};
use std::collections::{BTreeMap, HashSet};
use std::process::Command;

/// The sweep's variants (settings of a registry method that it charts as series of their own),
/// each with its method.
const VARIANTS: [(&str, MethodId); 3] = [
    ("depthmap-safe", MethodId::DepthMap),
    ("cone-dummer", MethodId::Cone),
    ("relaxed-cone-original", MethodId::RelaxedCone),
];

/// Every series the sweep must cover, with the registry row of its method: each registry
/// method but the ground truth (the one without a ladder), then the variants.
fn series() -> Vec<(&'static str, &'static MethodInfo)> {
    MethodId::ALL
        .into_iter()
        .filter(|m| m.info().ladder.is_some() && !m.info().gpu.stand_in)
        .map(|m| (m.name(), m.info()))
        .chain(VARIANTS.iter().map(|&(name, m)| (name, m.info())))
        .collect()
}

const SCENES: [&str; 3] = ["default", "rocks", "bevy-cube"];
const THETAS: [u32; 5] = [0, 45, 70, 80, 85];

/// A maxmip row: its cap, mean fetches and wrong-surface share.
type MaxMipPoint = (u32, f64, f64);

/// Texels of each scene's height map (the cone map has one ratio per texel).
fn texels(scene: &str) -> f64 {
    match scene {
        "default" => 256.0 * 256.0,
        "rocks" => 512.0 * 512.0,
        "bevy-cube" => 348.0 * 348.0,
        _ => panic!("scene {scene}"),
    }
}

fn tradeoff() -> Command {
    let mut c = Command::new(&tool_bins()["tradeoff"]);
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
            "--ground-size",
            "48",
            "--ground-rate",
            "2",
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
    // The ground scene: every point on the default data twice, at level 0 then footprint-aware.
    let mut ground = csv::Reader::from_path(out.join("ground.csv")).unwrap();
    let gh: Vec<String> = ground.headers().unwrap().iter().map(String::from).collect();
    let gcol = |n: &str| gh.iter().position(|h| h == n).unwrap();
    let grows: Vec<csv::StringRecord> = ground.records().map(Result::unwrap).collect();
    assert!(
        !grows.is_empty() && grows.len().is_multiple_of(2),
        "{} ground rows",
        grows.len()
    );
    for pair in grows.chunks(2) {
        assert_eq!(pair[0][gcol("series")], pair[1][gcol("series")]);
        assert_eq!(pair[0][gcol("params")], pair[1][gcol("params")]);
        assert_eq!(
            (
                &pair[0][gcol("footprint_aware")],
                &pair[1][gcol("footprint_aware")]
            ),
            ("false", "true")
        );
        assert!(pair[0][gcol("fade_start")].is_empty() && !pair[1][gcol("fade_start")].is_empty());
    }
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
        "max_iterations",
        "cone_steps",
        "min_step",
        "cone_generator",
        "memory_bytes",
        "bake_ms",
        "mean_err_texels",
        "p99_err_texels",
        "wrong_surface_share",
        "past_hit_share",
    ] {
        assert!(header.iter().any(|h| h == col), "no column {col}");
    }
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let all = series();
    let info_of = |method: &str| {
        all.iter()
            .find(|s| s.0 == method)
            .unwrap_or_else(|| panic!("series {method} is neither a registry method nor a variant"))
            .1
    };
    let mut seen = HashSet::new();
    let mut rows = 0;
    // maxmip per (scene, θ): (cap, mean fetches, wrong-surface share); its memory per scene.
    let mut maxmip: BTreeMap<(String, u32), Vec<MaxMipPoint>> = BTreeMap::new();
    let mut pyramid_bytes: BTreeMap<String, HashSet<String>> = BTreeMap::new();
    // depthmap-exact per (scene, θ): (cap, mean fetches, wrong-surface share).
    let mut dm_exact: BTreeMap<(String, u32), Vec<MaxMipPoint>> = BTreeMap::new();
    // Per (scene, series): the (memory, bake ms) of its rows, one cone map each.
    let mut cone_costs: BTreeMap<(String, String), HashSet<String>> = BTreeMap::new();
    // Dummer's cones per (scene, θ): (cone steps, wrong-surface share).
    let mut dummer: BTreeMap<(String, u32), Vec<(u32, f64)>> = BTreeMap::new();
    // The largest share of hits past the exact one per series.
    let mut most_past: BTreeMap<String, f64> = BTreeMap::new();
    for rec in reader.records() {
        let rec = rec.unwrap();
        rows += 1;
        let method = rec[col("method")].to_owned();
        let theta: f64 = rec[col("theta")].parse().unwrap();
        seen.insert((rec[col("scene")].to_owned(), theta as u32, method.clone()));
        let num = |c: &str| rec[col(c)].parse::<f64>().unwrap();
        let wrong = num("wrong_surface_share");
        assert!((0.0..=1.0).contains(&wrong), "{rec:?}");
        let past = num("past_hit_share");
        assert!((0.0..=1.0).contains(&past), "{rec:?}");
        let m = most_past.entry(method.clone()).or_default();
        *m = m.max(past);
        assert!(num("mean_height_fetches") > 0.0, "{rec:?}");
        assert!(num("p99_err_texels") >= 0.0, "{rec:?}");
        assert!(rec[col("gpu_ms")].is_empty(), "--no-gpu times nothing");
        // Every row has the memory and bake time of the baked data its method reads (the
        // registry's `reads`), or none (0).
        let info = info_of(&method);
        let cone = info.reads.cones.is_some();
        let baked = !info.reads.is_none();
        assert_eq!(num("memory_bytes") > 0.0, baked, "{rec:?}");
        assert_eq!(num("bake_ms") > 0.0, baked, "{rec:?}");
        assert_eq!(!rec[col("bake_sets")].is_empty(), baked, "{rec:?}");
        match method.as_str() {
            "depthmap" => assert_eq!(num("mean_depthmap_fetches"), 1.0, "{rec:?}"),
            "depthmap-safe" => assert_eq!(num("mean_depthmap_fetches"), 4.0, "{rec:?}"),
            // The safe start, then pyramid blocks; the starts (32 x 16 x 32² bytes) and the
            // pyramid in memory.
            "depthmap-exact" => {
                assert!(num("mean_depthmap_fetches") >= 1.0, "{rec:?}");
                let cap: u32 = rec[col("max_iterations")].parse().unwrap();
                assert!(num("mean_fetches") <= f64::from(cap + 1), "{rec:?}");
                assert!(
                    num("memory_bytes") >= 32.0 * 16.0 * 1024.0 + 4.0 * 256.0 * 256.0,
                    "{rec:?}"
                );
                dm_exact
                    .entry((rec[col("scene")].to_owned(), theta as u32))
                    .or_default()
                    .push((cap, num("mean_fetches"), wrong));
            }
            // Pyramid blocks, and a pyramid as large as the next power of two of the cells,
            // every level at 4 bytes a block.
            "maxmip" => {
                assert!(num("mean_depthmap_fetches") > 1.0, "{rec:?}");
                let cap: u32 = rec[col("max_iterations")].parse().unwrap();
                assert!(num("mean_fetches") <= f64::from(cap), "{rec:?}");
                assert!(num("memory_bytes") >= 4.0 * 256.0 * 256.0, "{rec:?}");
                maxmip
                    .entry((rec[col("scene")].to_owned(), theta as u32))
                    .or_default()
                    .push((cap, num("mean_fetches"), wrong));
                pyramid_bytes
                    .entry(rec[col("scene")].to_owned())
                    .or_default()
                    .insert(format!(
                        "{} {}",
                        &rec[col("memory_bytes")],
                        &rec[col("bake_ms")]
                    ));
            }
            // A method whose registry counters count no baked data.
            _ if info.counters.baked.is_none() => {
                assert_eq!(num("mean_depthmap_fetches"), 0.0, "{rec:?}");
            }
            _ => {}
        }
        if cone {
            let scene = rec[col("scene")].to_owned();
            let steps: u32 = rec[col("cone_steps")].parse().unwrap();
            let binary: u32 = rec[col("binary")].parse().unwrap();
            // A ray fetches the cone texture at most once per step, then the height at most
            // once per halving.
            assert!(num("mean_fetches") <= f64::from(steps + binary), "{rec:?}");
            // The cone texture: depth and ratio, 4 bytes each, per texel of the height map.
            assert_eq!(num("memory_bytes"), 8.0 * texels(&scene), "{rec:?}");
            assert_eq!(&rec[col("bake_sets")], "1", "{rec:?}");
            let expected = match method.as_str() {
                "cone" | "relaxed-cone" => Some(("true", "exact")),
                "cone-dummer" => Some(("false", "exact")),
                "relaxed-cone-original" => Some(("true", "original")),
                _ => None,
            };
            if let Some((min_step, generator)) = expected {
                assert_eq!(&rec[col("min_step")], min_step, "{rec:?}");
                assert_eq!(&rec[col("cone_generator")], generator, "{rec:?}");
            }
            cone_costs
                .entry((scene.clone(), method.clone()))
                .or_default()
                .insert(format!(
                    "{} {}",
                    &rec[col("memory_bytes")],
                    &rec[col("bake_ms")]
                ));
            if method == "cone-dummer" {
                // Dummer's stepping in conservative cones stays in free space: never past the
                // exact first hit (beyond the sweep's f32 tolerance).
                assert_eq!(past, 0.0, "{rec:?}");
                dummer
                    .entry((scene, theta as u32))
                    .or_default()
                    .push((steps, wrong));
            }
        } else {
            assert!(rec[col("cone_steps")].is_empty(), "{rec:?}");
        }
    }
    // One cone map per scene and kind: each series' rows share one cost; cone and cone-dummer
    // read the same conservative map; the two relaxed generators are two builds.
    for scene in SCENES {
        let cost = |series: &str| {
            let c = &cone_costs[&(scene.to_owned(), series.to_owned())];
            assert_eq!(c.len(), 1, "{scene} {series}: memory and bake ms {c:?}");
            c.iter().next().unwrap().clone()
        };
        assert_eq!(cost("cone"), cost("cone-dummer"), "{scene}");
        assert_ne!(
            cost("relaxed-cone"),
            cost("relaxed-cone-original"),
            "{scene}"
        );
    }
    // More of Dummer's steps only bring a ray closer to its hit: never more wrong surface.
    for ((scene, theta), points) in &dummer {
        let at = |steps: u32| {
            points
                .iter()
                .find(|p| p.0 == steps)
                .unwrap_or_else(|| panic!("{scene} θ {theta}: no cone-dummer at {steps} steps"))
                .1
        };
        assert!(at(64) <= at(16), "{scene} θ {theta}: {points:?}");
    }
    assert_eq!(dummer.len(), SCENES.len() * THETAS.len());
    // The check above can fail: the relaxed cones and relief do put hits past the exact one.
    for series in ["relief", "relaxed-cone"] {
        assert!(
            most_past[series] > 0.01,
            "{series}: at most {} past the exact hit",
            most_past[series]
        );
    }
    // One pyramid per scene, shared by every cap.
    for (scene, costs) in &pyramid_bytes {
        assert_eq!(
            costs.len(),
            1,
            "{scene}: maxmip memory and bake ms {costs:?}"
        );
    }
    // maxmip: exact at the default cap (never reached on these views), and a small cap costs
    // accuracy where rays are long (the grazing views), for fewer fetches.
    for ((scene, theta), points) in &maxmip {
        let at = |cap: u32| {
            points
                .iter()
                .find(|p| p.0 == cap)
                .unwrap_or_else(|| panic!("{scene} θ {theta}: no maxmip with cap {cap}"))
        };
        let (exact, capped) = (at(4096), at(16));
        assert!(
            exact.2 <= 0.001,
            "{scene} θ {theta}: maxmip wrong surface {}",
            exact.2
        );
        assert!(capped.1 <= exact.1, "{scene} θ {theta}: {points:?}");
        assert!(capped.2 >= exact.2, "{scene} θ {theta}: {points:?}");
        if *theta >= 70 {
            assert!(
                capped.2 > 0.05,
                "{scene} θ {theta}: capped at 16, {points:?}"
            );
        }
    }
    assert_eq!(maxmip.len(), SCENES.len() * THETAS.len());
    // depthmap-exact: exact at the default cap on every view, with fewer fetches than maxmip
    // at its default cap wherever rays are not straight down.
    for ((scene, theta), points) in &dm_exact {
        let ours = points
            .iter()
            .find(|p| p.0 == 4096)
            .unwrap_or_else(|| panic!("{scene} θ {theta}: no depthmap-exact at cap 4096"));
        assert!(ours.2 <= 0.001, "{scene} θ {theta}: wrong {}", ours.2);
        let theirs = maxmip[&(scene.clone(), *theta)]
            .iter()
            .find(|p| p.0 == 4096)
            .unwrap();
        if *theta > 0 {
            assert!(
                ours.1 < theirs.1,
                "{scene} θ {theta}: {} fetches, maxmip {}",
                ours.1,
                theirs.1
            );
        }
    }
    assert_eq!(dm_exact.len(), SCENES.len() * THETAS.len());
    for s in SCENES {
        for t in THETAS {
            for &(m, _) in &all {
                assert!(
                    seen.contains(&(s.to_owned(), t, m.to_owned())),
                    "no {m} row for {s} at θ {t}"
                );
            }
        }
    }
    assert!(rows >= SCENES.len() * THETAS.len() * all.len());
    let svg = std::fs::read_to_string(out.join("tradeoff.svg")).unwrap();
    assert!(svg.starts_with("<svg"), "not an SVG");
    for (m, _) in &all {
        assert!(svg.contains(m), "the chart's legend has no {m}");
    }
    let png = image::open(out.join("tradeoff.png")).unwrap().to_rgb8();
    assert_eq!(png.dimensions(), (1800, 64 + 3 * 560));
    let colours: HashSet<[u8; 3]> = png.pixels().map(|p| p.0).collect();
    assert!(colours.len() > 50, "{} colours", colours.len());
    // Not blank: many colours, the methods' among them (relief's blue, the depth maps' red,
    // maxmip's purple, cone's orange, relaxed-cone's cyan).
    for c in [
        [0x1f, 0x77, 0xb4],
        [0xd6, 0x27, 0x28],
        [0x94, 0x67, 0xbd],
        [0xff, 0x7f, 0x0e],
        [0x17, 0xbe, 0xcf],
    ] {
        assert!(colours.contains(&c), "the chart has no {c:?}");
    }
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("## Depth maps against relief at wrong-surface ≤ 1 %"));
    assert!(report.contains("## The paper's 192 KB"));
    for s in SCENES {
        assert!(report.contains(&format!("### {s}, θ = 85°")), "report: {s}");
    }
    // The ground scene's section comes last, with a row per setting and series of its own.
    let (views_part, ground_part) = report
        .split_once("## The ground scene (footprint-aware tracing)")
        .expect("the report has the ground scene's section");
    assert!(
        ground_part.contains("| maxmip | `max_iterations=4096` |"),
        "{ground_part}"
    );
    let report = views_part;
    // Every view's table of the cheapest settings at ≤ 1 % has a maxmip row (it is exact).
    assert_eq!(
        report.matches("| maxmip | `max_iterations=").count(),
        SCENES.len() * THETAS.len(),
        "report: maxmip rows"
    );
    // ... and one row per cone series: its cheapest setting, or none reaching 1 %.
    for (series, _) in all.iter().filter(|s| s.1.reads.cones.is_some()) {
        let rows = report.matches(&format!("| {series} | `steps=")).count()
            + report
                .matches(&format!(
                    "| {series} | none reaches ≤ 1 %; the most accurate: `steps="
                ))
                .count();
        assert_eq!(rows, SCENES.len() * THETAS.len(), "report: {series} rows");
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
