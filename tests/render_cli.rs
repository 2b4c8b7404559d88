//! End-to-end tests of the `render` tool: tiny renders with every method, the outputs and
//! their keys, bad flags, missing inputs, and determinism across thread counts.
//!
//! The tool is located through `cargo build -p depthrelief-tools --bin render` in the test's
//! own profile (a no-op once it is up to date), and its executable is found from cargo's JSON
//! messages, so the tests run it directly.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use depthrelief::bake::methods::MethodId;
use depthrelief::bake::record::RayRecord;

/// Image size of the tiny renders.
const W: u32 = 48;
const H: u32 = 32;
/// Height of the legend band under the heatmap (`LEGEND_HEIGHT` of the tool).
const LEGEND: u32 = 40;
/// Flags that keep a render (and its bake) small.
const TINY: [&str; 8] = [
    "--size",
    "48x32",
    "--maps",
    "8",
    "--dirs",
    "8x4",
    "--oversample",
    "64",
];

const KEYS: [&str; 25] = [
    "method",
    "depth_scale",
    "linear",
    "binary",
    "layers",
    "dirs",
    "maps",
    "bits",
    "scene",
    "view",
    "size",
    "height",
    "pixels",
    "relief_pixels",
    "mean_height_fetches",
    "max_height_fetches",
    "mean_depthmap_fetches",
    "depthmap_bytes",
    "bake_ms",
    "mean_err_texels",
    "p99_err_texels",
    "wrong_surface_share",
    "wall_ms",
    "oversample",
    "renderer",
];

const FILES: [&str; 5] = [
    "color.png",
    "steps.png",
    "aov.exr",
    "height.png",
    "stats.json",
];

fn render_bin() -> &'static Path {
    &common::tools::tool_bins()["render"]
}

fn run(out: &Path, args: &[&str], threads: Option<usize>) -> Output {
    let mut cmd = Command::new(render_bin());
    cmd.arg("--out").arg(out).args(args);
    if let Some(t) = threads {
        cmd.env("RAYON_NUM_THREADS", t.to_string());
    }
    cmd.output().expect("run the render tool")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn stats(dir: &Path) -> serde_json::Value {
    let s = std::fs::read_to_string(dir.join("stats.json")).expect("stats.json");
    serde_json::from_str(&s).expect("stats.json is JSON")
}

fn files_in(dir: &Path) -> Vec<String> {
    match std::fs::read_dir(dir) {
        Ok(rd) => rd
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect(),
        Err(_) => Vec::new(),
    }
}

fn tiny_render_with(method: &str) {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let mut args = vec!["--cpu", "--method", method];
    args.extend(TINY);
    let o = run(&out, &args, None);
    assert!(o.status.success(), "{method}: {}", text(&o.stderr));
    let summary = text(&o.stdout);
    assert!(
        summary.contains(method) && summary.contains("48x32"),
        "{summary}"
    );

    let mut names = files_in(&out);
    names.sort();
    let mut want: Vec<String> = FILES.iter().map(|s| s.to_string()).collect();
    want.sort();
    assert_eq!(names, want, "exactly the five outputs, no temporary files");

    let color = image::open(out.join("color.png")).unwrap();
    assert_eq!((color.width(), color.height()), (W, H));
    assert!(matches!(color, image::DynamicImage::ImageRgb8(_)));
    let steps = image::open(out.join("steps.png")).unwrap();
    assert_eq!((steps.width(), steps.height()), (W, H + LEGEND));
    assert!(matches!(steps, image::DynamicImage::ImageRgb8(_)));
    let height = image::open(out.join("height.png")).unwrap();
    assert_eq!((height.width(), height.height()), (256, 256));
    assert!(matches!(height, image::DynamicImage::ImageLuma16(_)));

    let rec = RayRecord::read_exr(&out.join("aov.exr")).unwrap();
    assert_eq!((rec.width, rec.height), (W, H));

    let s = stats(&out);
    for k in KEYS {
        assert!(s.get(k).is_some(), "{method}: stats.json lacks {k}: {s}");
    }
    assert_eq!(s["method"], method);
    assert_eq!(s["size"], serde_json::json!([48, 32]));
    assert_eq!(s["dirs"], "8x4");
    assert_eq!(s["maps"], 8);
    assert_eq!(s["scene"], "sphere");
    assert_eq!(s["view"], serde_json::json!([0.0, 0.0]));
    assert_eq!(s["height"], "builtin:pyramids");
    assert_eq!(s["pixels"], 48 * 32);
    let relief = s["relief_pixels"].as_u64().unwrap();
    assert!(relief > 0 && relief < 48 * 32, "{relief}");
    let relief_in_aov = (0..rec.pixels()).filter(|&i| rec.is_relief(i)).count();
    assert_eq!(relief as usize, relief_in_aov);
    let mean = s["mean_height_fetches"].as_f64().unwrap();
    let aov_mean = rec
        .height_fetches
        .iter()
        .map(|&f| f64::from(f))
        .sum::<f64>()
        / relief as f64;
    assert!((mean - aov_mean).abs() < 1e-9, "{mean} vs {aov_mean}");
    let max = s["max_height_fetches"].as_u64().unwrap();
    assert_eq!(max, u64::from(*rec.height_fetches.iter().max().unwrap()));
    let wrong = s["wrong_surface_share"].as_f64().unwrap();
    assert!((0.0..=1.0).contains(&wrong), "{wrong}");
    assert!(s["wall_ms"].as_f64().unwrap() >= 0.0);
    if method == "depthmap" {
        // 8 x 4 directions of 8 x 8 one-byte texels.
        assert_eq!(s["depthmap_bytes"], 8 * 4 * 8 * 8);
        assert_eq!(s["mean_depthmap_fetches"].as_f64().unwrap(), 1.0);
        assert_eq!(s["method_data_bytes"], 8 * 4 * 8 * 8);
    } else if method == "maxmip" {
        // The pyramid of 256² cells, R32Float, every level: 4 (4^9 - 1) / 3 bytes.
        assert_eq!(s["method_data_bytes"], 4 * ((1u64 << 18) - 1) / 3);
        assert_eq!(s["depthmap_bytes"], 0);
        assert!(s["mean_depthmap_fetches"].as_f64().unwrap() > 0.0, "{s}");
        assert_eq!(s["max_iterations"], 4096);
        // Exact on every pixel of this tiny view.
        assert_eq!(wrong, 0.0);
    } else if method == "cone" || method == "relaxed-cone" {
        // Rg32Float, 256² texels.
        assert_eq!(s["method_data_bytes"], 256 * 256 * 8);
        assert_eq!(s["depthmap_bytes"], 0);
        assert_eq!(s["mean_depthmap_fetches"].as_f64().unwrap(), 0.0);
        assert_eq!(s["cone_steps"], 15);
        assert_eq!(s["cone_min_step"], true);
        assert_eq!(s["cone_generator"], "exact");
        assert!(s["method_data_ms"].as_f64().unwrap() > 0.0);
        // 15 steps and 6 halvings at most.
        assert!(max <= 21, "{max}");
    } else if method == "depthmap-exact" {
        // The pyramid of 256² cells (as maxmip's) and the safe starts: 8 x 4 cells of 8 x 8
        // one-byte blocks.
        assert_eq!(
            s["method_data_bytes"],
            4 * ((1u64 << 18) - 1) / 3 + 8 * 4 * 8 * 8
        );
        assert_eq!(s["depthmap_bytes"], 0);
        // One safe start, then pyramid blocks: at least one baked-data fetch per relief pixel.
        assert!(s["mean_depthmap_fetches"].as_f64().unwrap() >= 1.0, "{s}");
        assert_eq!(s["max_iterations"], 4096);
        // Exact on every pixel of this tiny view.
        assert_eq!(wrong, 0.0);
    } else {
        assert_eq!(s["depthmap_bytes"], 0);
        assert_eq!(s["bake_ms"].as_f64().unwrap(), 0.0);
        assert_eq!(s["mean_depthmap_fetches"].as_f64().unwrap(), 0.0);
    }
    if method == "exact" {
        assert_eq!(wrong, 0.0);
        assert!(s["mean_err_texels"].as_f64().unwrap() < 1e-6);
    }
}

/// Every method of the registry renders from `--method` with its registry name and writes all
/// the outputs.
#[test]
fn every_registered_method_writes_all_outputs() {
    for id in MethodId::ALL {
        tiny_render_with(id.name());
    }
}

#[test]
fn cone_flags_reach_the_method() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let mut args = vec![
        "--cpu",
        "--method",
        "relaxed-cone",
        "--cone-steps",
        "4",
        "--binary",
        "2",
        "--no-min-step",
        "--cone-generator",
        "original",
    ];
    args.extend(TINY);
    let o = run(&out, &args, None);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s = stats(&out);
    assert_eq!(s["cone_steps"], 4);
    assert_eq!(s["cone_min_step"], false);
    assert_eq!(s["cone_generator"], "original");
    assert!(s["max_height_fetches"].as_u64().unwrap() <= 6, "{s}");
    for bad in [
        &["--method", "cone", "--cone-steps", "0"][..],
        &["--method", "relaxed-cone", "--cone-generator", "dummer"][..],
        &["--method", "maxmip", "--max-iterations", "0"][..],
        &["--method", "cones"][..],
    ] {
        let out = tmp.path().join("bad");
        let mut a = vec!["--cpu"];
        a.extend_from_slice(bad);
        a.extend(TINY);
        let o = run(&out, &a, None);
        assert!(!o.status.success(), "{bad:?} was accepted");
        assert!(!out.exists(), "{bad:?} wrote {}", out.display());
    }
}

#[test]
fn bad_values_fail_naming_the_value_and_write_nothing() {
    let cases: [(&[&str], &str); 10] = [
        (&["--method", "nope"], "nope"),
        (&["--size", "0x5"], "0x5"),
        (&["--size", "9000x5"], "9000x5"),
        (&["--dirs", "3"], "3"),
        (&["--view", "a,b"], "a,b"),
        (&["--scene", "plane", "--view", "0,89"], "0,89"),
        (&["--bits", "12"], "12"),
        (&["--depth-scale", "-1"], "-1"),
        (&["--height", "builtin:cubes"], "cubes"),
        (&["--maps", "48", "--oversample", "100"], "100"),
    ];
    for (args, value) in cases {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        let mut all = vec!["--cpu", "--size", "16x16"];
        all.extend_from_slice(args);
        // `--size` given twice: clap refuses a repeated flag, so drop our default.
        if args.contains(&"--size") {
            all.drain(1..3);
        }
        let o = run(&out, &all, None);
        let err = text(&o.stderr);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(
            err.contains(value),
            "{args:?}: message does not name {value}: {err}"
        );
        assert!(
            files_in(&out).is_empty(),
            "{args:?} left {:?}",
            files_in(&out)
        );
    }
}

#[test]
fn missing_height_file_is_named() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let missing = tmp.path().join("no-such-height.png");
    let m = missing.to_str().unwrap();
    let o = run(&out, &["--cpu", "--size", "8x8", "--height", m], None);
    assert!(!o.status.success());
    let err = text(&o.stderr);
    assert!(err.contains(m), "{err}");
    assert!(files_in(&out).is_empty());
}

#[test]
fn outputs_do_not_depend_on_the_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let mut args = vec!["--cpu", "--method", "depthmap"];
    args.extend(TINY);
    let dirs: Vec<PathBuf> = [1usize, 3]
        .iter()
        .map(|&t| {
            let d = tmp.path().join(format!("t{t}"));
            let o = run(&d, &args, Some(t));
            assert!(o.status.success(), "{}", text(&o.stderr));
            d
        })
        .collect();
    for f in ["color.png", "steps.png", "aov.exr", "height.png"] {
        let a = std::fs::read(dirs[0].join(f)).unwrap();
        let b = std::fs::read(dirs[1].join(f)).unwrap();
        assert!(a == b, "{f} differs between 1 and 3 threads");
    }
}

#[test]
fn plane_scene_with_another_builtin() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = run(
        &out,
        &[
            "--cpu",
            "--method",
            "relief",
            "--scene",
            "plane",
            "--view",
            "-30,80",
            "--size",
            "40x24",
            "--height",
            "builtin:thin-walls",
        ],
        None,
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s = stats(&out);
    assert_eq!(s["scene"], "plane");
    assert_eq!(s["view"], serde_json::json!([-30.0, 80.0]));
    assert_eq!(s["height"], "builtin:thin-walls");
    // At 80° every pixel of the frame sees the plane.
    assert_eq!(s["relief_pixels"], 40 * 24);
}

#[test]
fn height_file_is_traced_in_the_depth_convention() {
    let tmp = tempfile::tempdir().unwrap();
    let src = tmp.path().join("ramp.png");
    let ramp = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_fn(16, 8, |x, y| {
        image::Luma([(x * 4000 + y * 300) as u16])
    });
    ramp.save(&src).unwrap();
    let src_s = src.to_str().unwrap();
    for (flag, depth_input) in [(None, false), (Some("--depth-input"), true)] {
        let out = tmp.path().join(format!("out-{depth_input}"));
        let mut args = vec!["--cpu", "--method", "relief", "--size", "12x12"];
        args.extend(["--height", src_s]);
        args.extend(flag);
        let o = run(&out, &args, None);
        assert!(o.status.success(), "{}", text(&o.stderr));
        assert_eq!(stats(&out)["height"], src_s);
        let traced = image::open(out.join("height.png")).unwrap().into_luma16();
        assert_eq!(traced.dimensions(), (16, 8));
        for (a, b) in traced.pixels().zip(ramp.pixels()) {
            let want = if depth_input { b.0[0] } else { 65535 - b.0[0] };
            assert_eq!(a.0[0], want);
        }
    }
}

#[test]
fn without_cpu_flag_renders_on_the_gpu() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = run(
        &out,
        &["--method", "relief", "--size", "16x12", "--frames", "2"],
        None,
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(files_in(&out).len(), 5);
    let s = stats(&out);
    assert_eq!(s["renderer"], "gpu", "{s}");
    assert!(s["adapter"].is_string() && s["backend"].is_string(), "{s}");
    assert_eq!(s["frames"], 2);
    assert!(s["gpu_ms_median"].as_f64().unwrap() > 0.0);
    assert!(s["gpu_ms_min"].as_f64() <= s["gpu_ms_max"].as_f64());
}

#[test]
fn without_an_adapter_the_main_job_says_what_to_install_and_renders_on_the_cpu() {
    // No Vulkan driver at all (the situation of a machine without lavapipe): the loader finds
    // no ICD. Mesa's GL, if present, is not used.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = Command::new(render_bin())
        .env("VK_ICD_FILENAMES", "/nonexistent.json")
        .env("VK_DRIVER_FILES", "/nonexistent.json")
        .env_remove("WGPU_BACKEND")
        .arg("--out")
        .arg(&out)
        .args(["--method", "relief", "--size", "16x12"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(err.contains("mesa-vulkan-drivers"), "{err}");
    assert!(err.contains("CPU reference instead"), "{err}");
    assert_eq!(files_in(&out).len(), 5);
    assert_eq!(stats(&out)["renderer"], "cpu");
}

/// Shadows and AO on the CPU reference: the optional channels in aov.exr, the figures in
/// stats.json, the exact references' zero error against themselves.
#[test]
fn shadows_and_ao_add_channels_and_figures() {
    for (shadows, ao) in [
        ("depthmap", "runtime"),
        ("relief", "baked"),
        ("exact", "exact"),
    ] {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        let mut args = vec![
            "--cpu",
            "--shadows",
            shadows,
            "--ao",
            ao,
            "--light",
            "30,60",
            "--ao-stride",
            "2",
        ];
        args.extend(TINY);
        let o = run(&out, &args, None);
        assert!(o.status.success(), "{shadows} {ao}: {}", text(&o.stderr));
        let s = stats(&out);
        assert_eq!(s["shadows"], shadows);
        assert_eq!(s["ao"], ao);
        assert_eq!(s["light"], serde_json::json!([30.0, 60.0]));
        for key in [
            "mean_shadow_fetches",
            "lit_wrong_share",
            "shadow_tested_pixels",
            "mean_ao_fetches",
            "ao_mean_abs_err",
            "ao_err_pixels",
        ] {
            assert!(s[key].is_number(), "{shadows} {ao}: {key} in {s}");
        }
        assert!(s["mean_shadow_fetches"].as_f64().unwrap() > 0.0);
        let wrong = s["lit_wrong_share"].as_f64().unwrap();
        let err = s["ao_mean_abs_err"].as_f64().unwrap();
        if shadows == "exact" {
            assert_eq!(wrong, 0.0, "the exact test against itself");
            assert_eq!(err, 0.0, "the exact AO against itself");
        } else {
            assert!(wrong < 0.1 && err < 0.2, "{s}");
        }
        let rec = RayRecord::read_exr(&out.join("aov.exr")).unwrap();
        for ch in [
            "light_slope_u",
            "light_slope_v",
            "lit",
            "ao",
            "shadow_fetches",
            "ao_fetches",
        ] {
            assert!(rec.optional(ch).is_some(), "{shadows} {ao}: channel {ch}");
        }
        let lit = rec.optional("lit").unwrap();
        assert!(lit.iter().all(|&v| v == 0.0 || v == 1.0));
        let ao_v = rec.optional("ao").unwrap();
        assert!(ao_v.iter().all(|&v| (0.0..=1.0).contains(&v)));
    }
    // Off: no optional channels, no light figures.
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let mut args = vec!["--cpu"];
    args.extend(TINY);
    assert!(run(&out, &args, None).status.success());
    let s = stats(&out);
    assert_eq!(s["shadows"], "off");
    assert!(s.get("lit_wrong_share").is_none() && s.get("ao_mean_abs_err").is_none());
    assert!(RayRecord::read_exr(&out.join("aov.exr"))
        .unwrap()
        .optional
        .is_empty());
}

/// Shadows darken the colour image: the same view with shadows on is darker on average.
#[test]
fn shadows_show_in_the_colour_image() {
    let mean = |extra: &[&str]| {
        let tmp = tempfile::tempdir().unwrap();
        let out = tmp.path().join("out");
        let mut args = vec!["--cpu", "--scene", "plane", "--light", "45,70"];
        args.extend(extra);
        args.extend(TINY);
        let o = run(&out, &args, None);
        assert!(o.status.success(), "{}", text(&o.stderr));
        let img = image::open(out.join("color.png")).unwrap().to_rgb8();
        img.pixels().map(|p| f64::from(p[0])).sum::<f64>() / f64::from(W * H)
    };
    let off = mean(&[]);
    let on = mean(&["--shadows", "depthmap"]);
    let ao = mean(&["--shadows", "depthmap", "--ao", "runtime"]);
    assert!(on < off - 3.0, "shadows {on} vs none {off}");
    assert!(ao != on, "AO changes the image");
}

#[test]
fn bad_light_and_ao_flags_fail() {
    let tmp = tempfile::tempdir().unwrap();
    for args in [
        vec!["--light", "0,95"],
        vec!["--light", "x,10"],
        vec!["--shadows", "nope"],
        vec!["--ao", "nope"],
        vec!["--ao", "runtime", "--ao-stride", "3"],
    ] {
        let out = tmp.path().join("out");
        let mut all = vec!["--cpu"];
        all.extend(TINY);
        all.extend(&args);
        let o = run(&out, &all, None);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o.stderr));
        assert!(!out.exists(), "{args:?} wrote output");
    }
    // The exact references are CPU only: no teapot.
    let out = tmp.path().join("teapot");
    let o = run(&out, &["--scene", "teapot", "--shadows", "exact"], None);
    assert!(!o.status.success());
    assert!(
        text(&o.stderr).contains("CPU ground truth"),
        "{}",
        text(&o.stderr)
    );
}

/// On the GPU the light record comes back too: the same channels and figures, and
/// `--shadows exact` falls back to the CPU reference with a note.
#[test]
fn gpu_renders_shadows_and_ao() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let mut args = vec!["--shadows", "depthmap", "--ao", "baked", "--ao-stride", "2"];
    args.extend(TINY);
    let o = run(&out, &args, None);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s = stats(&out);
    assert_eq!(s["renderer"], "gpu");
    assert!(s["lit_wrong_share"].as_f64().unwrap() < 0.1, "{s}");
    assert!(s["ao_mean_abs_err"].as_f64().unwrap() < 0.2, "{s}");
    assert_eq!(
        s["mean_ao_fetches"].as_f64().unwrap(),
        1.0,
        "baked: one fetch"
    );
    let rec = RayRecord::read_exr(&out.join("aov.exr")).unwrap();
    assert!(rec.optional("lit").is_some() && rec.optional("ao").is_some());

    let out = tmp.path().join("exact");
    let mut args = vec!["--shadows", "exact"];
    args.extend(TINY);
    let o = run(&out, &args, None);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("CPU ground truth"),
        "{}",
        text(&o.stderr)
    );
    assert_eq!(stats(&out)["renderer"], "cpu");
}

#[test]
fn silhouettes_cut_the_outline_and_report_it() {
    let tmp = tempfile::tempdir().unwrap();
    let (flat, curved) = (tmp.path().join("flat"), tmp.path().join("curved"));
    let common = [
        "--method",
        "relief",
        "--size",
        "96x96",
        "--depth-scale",
        "0.2",
    ];
    let o = run(&flat, &common, None);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let o = run(&curved, &[&common[..], &["--silhouettes"]].concat(), None);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let (f, c) = (stats(&flat), stats(&curved));
    assert_eq!(c["silhouettes"], true);
    assert_eq!(c["error_reference"], "displaced-sphere");
    assert_eq!(f["error_reference"], "exact");
    assert!(f.get("silhouette_band_pixels").is_none());
    // The curved ray leaves the shell near the outline: fewer pixels, close to the truth's.
    let (fr, cr) = (
        f["relief_pixels"].as_u64().unwrap(),
        c["relief_pixels"].as_u64().unwrap(),
    );
    let truth = c["truth_covered_pixels"].as_u64().unwrap();
    assert!(cr < fr, "curved {cr} flat {fr}");
    assert!(cr.abs_diff(truth) * 50 < truth, "curved {cr} truth {truth}");
    assert_eq!(c["covered_pixels"], c["relief_pixels"]);
    assert!(c["silhouette_band_pixels"].as_u64().unwrap() > 0);
    let share = c["silhouette_band_disagree_share"].as_f64().unwrap();
    assert!((0.0..0.5).contains(&share), "{share}");
}

/// Every GPU method traces the curved ray, and `--compare` takes `--silhouettes`: both methods
/// curved, each with its band figure against the displaced sphere. Light rays from the curved
/// hit are refused in `render` (their CPU reference starts at the flat depth).
#[test]
fn silhouettes_for_every_method_and_in_compare() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = run(
        &out,
        &[
            "--method",
            "maxmip",
            "--silhouettes",
            "--size",
            "64x64",
            "--depth-scale",
            "0.2",
        ],
        None,
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s = stats(&out);
    assert_eq!(s["silhouettes"], true);
    let (covered, truth) = (
        s["covered_pixels"].as_u64().unwrap(),
        s["truth_covered_pixels"].as_u64().unwrap(),
    );
    assert!(
        covered.abs_diff(truth) * 20 < truth,
        "maxmip {covered}, truth {truth}"
    );
    let cmp = tmp.path().join("cmp");
    let o = run(
        &cmp,
        &[
            "--compare",
            "relief,depthmap-exact",
            "--silhouettes",
            "--frames",
            "1",
            "--size",
            "64x64",
            "--depth-scale",
            "0.2",
        ],
        None,
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let c: serde_json::Value =
        serde_json::from_slice(&std::fs::read(cmp.join("compare.json")).unwrap()).unwrap();
    assert_eq!(c["silhouettes"], true);
    assert_eq!(c["error_reference"], "displaced-sphere");
    for k in [
        "a_silhouette_band_disagree_share",
        "b_silhouette_band_disagree_share",
    ] {
        let share = c[k].as_f64().unwrap();
        assert!((0.0..0.5).contains(&share), "{k} {share}");
    }
    let o = run(
        &out,
        &[
            "--method",
            "relief",
            "--silhouettes",
            "--shadows",
            "relief",
            "--size",
            "8x8",
        ],
        None,
    );
    assert!(!o.status.success());
    assert!(
        text(&o.stderr).contains("not built yet"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn exact_with_silhouettes_renders_the_displaced_sphere() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let o = run(
        &out,
        &[
            "--method",
            "exact",
            "--silhouettes",
            "--size",
            "48x48",
            "--depth-scale",
            "0.2",
        ],
        None,
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let s = stats(&out);
    assert_eq!(s["renderer"], "cpu");
    assert_eq!(s["error_reference"], "displaced-sphere");
    assert_eq!(s["covered_pixels"], s["truth_covered_pixels"]);
    assert_eq!(s["silhouette_band_disagree_share"], 0.0);
    // The sphere's disc at 48² covers about 62 % of the frame; the truth's relief a little less.
    let covered = s["covered_pixels"].as_u64().unwrap();
    assert!(
        (800..48 * 48 * 7 / 10).contains(&(covered as usize)),
        "{covered}"
    );
    // Not on another scene, nor with shadows.
    let o = run(
        &tmp.path().join("x"),
        &["--method", "exact", "--silhouettes", "--scene", "plane"],
        None,
    );
    assert!(!o.status.success());
    assert!(
        text(&o.stderr).contains("ground truth"),
        "{}",
        text(&o.stderr)
    );
}

/// `--method auto` renders with `Method::auto`'s choice for the run's height map and view: the
/// method of `stats.json` is the one `auto.json` names, chosen within the budget, and a budget
/// no setting can meet fails naming it and writes nothing.
#[test]
fn method_auto_renders_its_choice_and_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("auto");
    let args = [
        "--cpu",
        "--method",
        "auto",
        "--scene",
        "plane",
        "--view",
        "30,45",
        "--height",
        "builtin:bumps",
        "--size",
        "48x32",
    ];
    let o = run(&out, &args, None);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let auto: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("auto.json")).unwrap()).unwrap();
    let s = stats(&out);
    assert_eq!(auto["method"], s["method"], "{auto}");
    assert_eq!(auto["theta_deg"], serde_json::json!([45.0]));
    let chosen = auto["candidates"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["method"] == auto["method"] && c["setting"] == auto["setting"])
        .expect("the choice is a candidate");
    assert_eq!(chosen["within_budget"], true);
    assert!(chosen["worst_wrong_share"].as_f64().unwrap() <= 0.7 * 0.01);
    // A share above 1 is refused before anything runs.
    let bad = dir.path().join("bad");
    let o = run(&bad, &[&args[..], &["--auto-budget", "2"]].concat(), None);
    assert!(!o.status.success());
    assert!(
        text(&o.stderr).contains("--auto-budget"),
        "{}",
        text(&o.stderr)
    );
    assert!(files_in(&bad).is_empty());
}
