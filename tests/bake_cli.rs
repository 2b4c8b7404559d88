//! End-to-end tests of the `bake` tool and of `render --bake`: a small bake saved and read
//! back with the asked parameters, renders from the file (identical to renders that bake), bakes
//! refused for another depth scale, height map or addressing, and bad flags that write nothing.
//!
//! Both tools are built once per test run with `cargo build -p depthrelief-tools --bin bake
//! --bin render` in the test's own profile (a no-op once they are up to date), and their
//! executables are found from cargo's JSON messages, so the tests run them directly.

mod common;

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use depthrelief::bake::{builtin::Builtin, format, Addressing, Bake, BitDepth, DepthMapSet};

/// Flags that keep a bake small.
const SMALL: [&str; 8] = [
    "--maps",
    "8",
    "--dirs",
    "8x4",
    "--oversample",
    "64",
    "--height",
    "builtin:bumps",
];

/// The outputs of a render.
const FILES: [&str; 5] = [
    "color.png",
    "steps.png",
    "aov.exr",
    "height.png",
    "stats.json",
];

fn bins() -> &'static HashMap<String, PathBuf> {
    common::tools::tool_bins()
}

fn run(tool: &str, args: &[&str]) -> Output {
    Command::new(&bins()[tool])
        .args(args)
        .env_remove("RUST_BACKTRACE")
        .env_remove("RUST_LIB_BACKTRACE")
        .output()
        .unwrap_or_else(|e| panic!("run the {tool} tool: {e}"))
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().expect("temporary paths are UTF-8")
}

fn files_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = match std::fs::read_dir(dir) {
        Ok(rd) => rd
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect(),
        Err(_) => Vec::new(),
    };
    names.sort();
    names
}

fn stats(dir: &Path) -> serde_json::Value {
    let s = std::fs::read_to_string(dir.join("stats.json")).expect("stats.json");
    serde_json::from_str(&s).expect("stats.json is JSON")
}

/// Bakes `SMALL` plus `extra` into `path`, asserting success.
fn bake_small(path: &Path, extra: &[&str]) -> Output {
    let mut args = SMALL.to_vec();
    args.extend_from_slice(extra);
    args.extend(["--out", s(path)]);
    let o = run("bake", &args);
    assert!(o.status.success(), "bake {args:?}: {}", text(&o.stderr));
    o
}

/// What the library bakes in-process for `SMALL` with these settings.
fn expected(depth_scale: f32, bits: BitDepth, addressing: Addressing) -> DepthMapSet {
    let field = Builtin::Bumps
        .build(Builtin::Bumps.default_size())
        .with_addressing(addressing);
    Bake::new(depth_scale)
        .directions(8, 4)
        .resolution(8)
        .oversample(64)
        .bits(bits)
        .build(&field)
        .expect("in-process bake")
}

#[test]
fn bake_writes_a_loadable_file_with_the_asked_parameters() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("bumps.drdm");
    let o = bake_small(&path, &[]);
    assert_eq!(
        files_in(tmp.path()),
        ["bumps.drdm"],
        "only the file, no temporary"
    );

    let set = format::load(&path).expect("the file loads");
    assert_eq!((set.directions.azimuth, set.directions.polar), (8, 4));
    assert_eq!(set.layers(), 32);
    assert_eq!(set.resolution, 8);
    assert_eq!(set.oversample, 64);
    assert_eq!(set.bits, BitDepth::Eight);
    assert_eq!(set.addressing, Addressing::Wrap);
    assert_eq!(set.depth_scale, 0.1);
    let field = Builtin::Bumps.build(Builtin::Bumps.default_size());
    assert_eq!(set.height_hash, field.content_hash());
    assert_eq!((set.height_width, set.height_height), (256, 256));
    assert_eq!(set.byte_size(), 8 * 4 * 8 * 8);
    // The bake is deterministic: the file holds exactly what the library bakes.
    assert_eq!(set, expected(0.1, BitDepth::Eight, Addressing::Wrap));
    assert_eq!(
        std::fs::read(&path).unwrap(),
        format::to_bytes(&set),
        "canonical encoding"
    );

    let summary = text(&o.stdout);
    for want in [
        "builtin:bumps",
        "8x4 directions",
        "64² -> 8²",
        "8 bits",
        "2048 bytes",
        " ms ",
        s(&path),
    ] {
        assert!(summary.contains(want), "summary lacks {want:?}: {summary}");
    }
    assert_eq!(summary.lines().count(), 1, "one summary line: {summary}");
    // Not a terminal: a few progress lines, the last one complete.
    let err = text(&o.stderr);
    let progress: Vec<&str> = err.lines().filter(|l| l.starts_with("baking: ")).collect();
    assert!(
        !progress.is_empty() && progress.len() <= 4,
        "progress: {err}"
    );
    assert_eq!(progress.last(), Some(&"baking: 32/32 directions"), "{err}");
}

#[test]
fn bake_16_bit_clamp_and_depth_scale() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("c.drdm");
    let o = bake_small(&path, &["--bits", "16", "--clamp", "--depth-scale", "0.05"]);
    let set = format::load(&path).expect("the file loads");
    assert_eq!(set.bits, BitDepth::Sixteen);
    assert_eq!(set.addressing, Addressing::Clamp);
    assert_eq!(set.depth_scale, 0.05);
    assert_eq!(set.byte_size(), 8 * 4 * 8 * 8 * 2);
    assert_eq!(set, expected(0.05, BitDepth::Sixteen, Addressing::Clamp));
    let summary = text(&o.stdout);
    assert!(
        summary.contains("16 bits") && summary.contains("clamp"),
        "{summary}"
    );
}

#[test]
fn bake_default_oversample_follows_render() {
    // --maps 8 without --oversample: 8 · 2^6 = 512, as render picks.
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("d.drdm");
    let o = run("bake", &["--maps", "8", "--dirs", "2x2", "--out", s(&path)]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let set = format::load(&path).unwrap();
    assert_eq!((set.resolution, set.oversample), (8, 512));
    let pyramids = Builtin::Pyramids.build(Builtin::Pyramids.default_size());
    assert_eq!(set.height_hash, pyramids.content_hash(), "default height");
    assert_eq!(set.depth_scale, 0.1, "default depth scale");
    assert_eq!(set.bits, BitDepth::Eight, "default bits");
}

#[test]
fn render_with_bake_uses_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("bumps.drdm");
    bake_small(&path, &[]);

    let from_file = tmp.path().join("from-file");
    let o = run(
        "render",
        &[
            "--cpu",
            "--height",
            "builtin:bumps",
            "--size",
            "48x32",
            "--bake",
            s(&path),
            "--out",
            s(&from_file),
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(files_in(&from_file), {
        let mut f = FILES.to_vec();
        f.sort_unstable();
        f
    });
    let st = stats(&from_file);
    assert_eq!(st["method"], "depthmap");
    assert_eq!(st["bake_file"], s(&path));
    assert_eq!(st["bake_ms"].as_f64(), Some(0.0));
    assert_eq!(st["dirs"], "8x4");
    assert_eq!(st["maps"], 8);
    assert_eq!(st["oversample"], 64);
    assert_eq!(st["bits"], 8);
    assert_eq!(st["depthmap_bytes"], 8 * 4 * 8 * 8);
    assert_eq!(st["height"], "builtin:bumps");

    // The same render baking its own maps: identical images and ray record.
    let baked_here = tmp.path().join("baked-here");
    let o = run(
        "render",
        &[
            "--cpu",
            "--height",
            "builtin:bumps",
            "--size",
            "48x32",
            "--maps",
            "8",
            "--dirs",
            "8x4",
            "--oversample",
            "64",
            "--out",
            s(&baked_here),
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let st2 = stats(&baked_here);
    assert!(st2["bake_file"].is_null(), "{st2}");
    for k in ["dirs", "maps", "oversample", "bits", "depthmap_bytes"] {
        assert_eq!(st[k], st2[k], "{k}");
    }
    for f in ["color.png", "steps.png", "aov.exr", "height.png"] {
        let a = std::fs::read(from_file.join(f)).unwrap();
        let b = std::fs::read(baked_here.join(f)).unwrap();
        assert!(
            a == b,
            "{f} differs between --bake and baking in the render"
        );
    }
}

#[test]
fn render_refuses_a_bake_made_for_something_else() {
    let tmp = tempfile::tempdir().unwrap();
    let wrap = tmp.path().join("bumps.drdm");
    bake_small(&wrap, &[]);
    let clamp = tmp.path().join("bumps-clamp.drdm");
    bake_small(&clamp, &["--clamp"]);

    let cases: [(&Path, &[&str], &str); 4] = [
        (
            &wrap,
            &["--height", "builtin:bumps", "--depth-scale", "0.2"],
            "depth scale",
        ),
        (
            &wrap,
            &["--height", "builtin:pyramids"],
            "another height map",
        ),
        // The default height map is pyramids, not bumps.
        (&wrap, &[], "another height map"),
        (&clamp, &["--height", "builtin:bumps"], "addressing"),
    ];
    for (i, (file, args, want)) in cases.into_iter().enumerate() {
        let out = tmp.path().join(format!("out{i}"));
        let mut all = vec!["--cpu", "--size", "16x16", "--bake", s(file)];
        all.extend_from_slice(args);
        all.extend(["--out", s(&out)]);
        let o = run("render", &all);
        let err = text(&o.stderr);
        assert!(!o.status.success(), "{all:?} succeeded");
        assert!(
            err.contains(s(file)),
            "{all:?}: message does not name the file: {err}"
        );
        assert!(err.contains(want), "{all:?}: message lacks {want:?}: {err}");
        assert!(
            files_in(&out).is_empty(),
            "{all:?} left {:?}",
            files_in(&out)
        );
    }
}

#[test]
fn render_bake_flag_misuse_is_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("bumps.drdm");
    bake_small(&path, &[]);
    let garbage = tmp.path().join("garbage.drdm");
    std::fs::write(&garbage, b"not a depth-map file at all").unwrap();
    let missing = tmp.path().join("missing.drdm");

    let cases: [(&[&str], &str); 6] = [
        (
            &["--method", "relief", "--bake", s(&path)],
            "--bake is only used by --method depthmap",
        ),
        (
            &["--method", "exact", "--bake", s(&path)],
            "--bake is only used by --method depthmap",
        ),
        (&["--bake", s(&path), "--maps", "8"], "--maps"),
        (&["--bake", s(&path), "--dirs", "8x4"], "--dirs"),
        (&["--bake", s(&garbage)], s(&garbage)),
        (&["--bake", s(&missing)], s(&missing)),
    ];
    for (i, (args, want)) in cases.into_iter().enumerate() {
        let out = tmp.path().join(format!("out{i}"));
        let mut all = vec!["--cpu", "--height", "builtin:bumps", "--size", "16x16"];
        all.extend_from_slice(args);
        all.extend(["--out", s(&out)]);
        let o = run("render", &all);
        let err = text(&o.stderr);
        assert!(!o.status.success(), "{all:?} succeeded");
        assert!(err.contains(want), "{all:?}: message lacks {want:?}: {err}");
        assert!(
            files_in(&out).is_empty(),
            "{all:?} left {:?}",
            files_in(&out)
        );
    }
}

#[test]
fn bake_bad_flags_write_no_file() {
    let tmp = tempfile::tempdir().unwrap();
    let missing_height = tmp.path().join("no-such-height.png");
    let cases: [(&[&str], &str); 12] = [
        (&["--dirs", "3"], "3"),
        (&["--dirs", "0x4"], "0x4"),
        (&["--dirs", "300x300"], "300x300"),
        (&["--bits", "12"], "12"),
        (&["--maps", "0"], "0"),
        (&["--maps", "48", "--oversample", "100"], "100"),
        (&["--maps", "8", "--oversample", "16384"], "16384"),
        (&["--depth-scale", "-1"], "-1"),
        (&["--depth-scale", "nan"], "nan"),
        (&["--height", "builtin:cubes"], "cubes"),
        (&["--height", s(&missing_height)], s(&missing_height)),
        (&["--frobnicate"], "--frobnicate"),
    ];
    for (i, (args, want)) in cases.into_iter().enumerate() {
        let dir = tmp.path().join(format!("case{i}"));
        std::fs::create_dir(&dir).unwrap();
        let out = dir.join("x.drdm");
        let mut all = vec!["--maps", "8", "--dirs", "4x2", "--oversample", "64"];
        // Drop our small defaults where the case sets the same flag (clap refuses repeats).
        for flag in ["--maps", "--dirs", "--oversample"] {
            if args.contains(&flag) {
                let at = all.iter().position(|a| *a == flag).unwrap();
                all.drain(at..at + 2);
            }
        }
        all.extend_from_slice(args);
        all.extend(["--out", s(&out)]);
        let o = run("bake", &all);
        let err = text(&o.stderr);
        assert!(!o.status.success(), "{all:?} succeeded");
        assert!(err.contains(want), "{all:?}: message lacks {want:?}: {err}");
        assert!(
            files_in(&dir).is_empty(),
            "{all:?} left {:?}",
            files_in(&dir)
        );
    }

    // --out missing, a folder, or in a folder that does not exist.
    let o = run("bake", &SMALL);
    assert!(!o.status.success());
    assert!(text(&o.stderr).contains("--out"), "{}", text(&o.stderr));
    let dir = tmp.path().join("a-folder");
    std::fs::create_dir(&dir).unwrap();
    let mut all = SMALL.to_vec();
    all.extend(["--out", s(&dir)]);
    let o = run("bake", &all);
    assert!(!o.status.success(), "--out a folder succeeded");
    assert!(text(&o.stderr).contains(s(&dir)), "{}", text(&o.stderr));
    assert!(files_in(&dir).is_empty());
    let nowhere = tmp.path().join("no-such-folder").join("x.drdm");
    let mut all = SMALL.to_vec();
    all.extend(["--out", s(&nowhere)]);
    let o = run("bake", &all);
    assert!(!o.status.success(), "--out in a missing folder succeeded");
    assert!(
        text(&o.stderr).contains("no-such-folder"),
        "{}",
        text(&o.stderr)
    );
    assert!(!nowhere.parent().unwrap().exists(), "no folder created");
}

#[test]
fn a_failed_bake_leaves_an_existing_file_alone() {
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("keep.drdm");
    bake_small(&path, &[]);
    let before = std::fs::read(&path).unwrap();
    let missing = tmp.path().join("no-such-height.png");
    let o = run(
        "bake",
        &["--height", s(&missing), "--maps", "8", "--out", s(&path)],
    );
    assert!(!o.status.success());
    assert_eq!(std::fs::read(&path).unwrap(), before, "file untouched");
    assert_eq!(files_in(tmp.path()), ["keep.drdm"]);
}

#[test]
fn bake_auto_writes_the_chosen_set_and_says_why() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("auto.drdm");
    let o = run(
        "bake",
        &[
            "--height",
            "builtin:bumps",
            "--auto",
            "--auto-quick",
            "--out",
            s(&out),
        ],
    );
    assert!(o.status.success(), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert!(
        err.contains("chose ") && err.contains("within budget"),
        "{err}"
    );
    let set = format::load(&out).unwrap();
    // What it chose is exactly Bake::auto's choice, byte for byte.
    let field = Builtin::Bumps.build(256);
    let budget = depthrelief::bake::auto::AutoBudget::quick().with_theta_range(0.0, 80.0);
    let choice = Bake::auto(&field, 0.1, &budget).unwrap();
    assert_eq!(set.data, choice.set.data);
    assert_eq!(set.directions, choice.set.directions);
    assert!(
        err.contains(&format!("{} bytes", choice.set.byte_size())),
        "{err}"
    );
    // --auto chooses the parameters itself.
    let bad = dir.path().join("bad.drdm");
    let o = run("bake", &["--auto", "--dirs", "8x4", "--out", s(&bad)]);
    assert!(!o.status.success());
    assert!(text(&o.stderr).contains("--dirs"), "{}", text(&o.stderr));
    assert!(!bad.exists());
}

#[test]
fn bake_peer_data_and_render_with_it() {
    use depthrelief::bake::baked::{ConeGenerator, ConeKind, ConeMap, MinPyramid};
    let tmp = tempfile::tempdir().unwrap();
    let field = depthrelief::bake::builtin::Builtin::Bumps.build(256);
    for (data, method) in [
        ("pyramid", "maxmip"),
        ("cones", "cone"),
        ("relaxed-cones", "relaxed-cone"),
    ] {
        let path = tmp.path().join(format!("{data}.drbk"));
        let o = run(
            "bake",
            &[
                "--height",
                "builtin:bumps",
                "--data",
                data,
                "--out",
                s(&path),
            ],
        );
        assert!(o.status.success(), "{data}: {}", text(&o.stderr));
        // The file holds exactly what the library builds.
        match data {
            "pyramid" => assert_eq!(
                MinPyramid::load_for(&path, &field).unwrap(),
                MinPyramid::build(&field)
            ),
            "cones" => assert_eq!(
                ConeMap::load_for(&path, &field).unwrap(),
                ConeMap::build(&field, ConeKind::Conservative, ConeGenerator::Exact)
            ),
            _ => assert_eq!(
                ConeMap::load_for(&path, &field).unwrap(),
                ConeMap::build(&field, ConeKind::Relaxed, ConeGenerator::Exact)
            ),
        }
        // render --baked FILE uses it: the same outputs as building it in the render.
        let with = tmp.path().join(format!("{data}-with"));
        let without = tmp.path().join(format!("{data}-without"));
        for (dir, extra) in [(&with, vec!["--baked", s(&path)]), (&without, vec![])] {
            let mut a = vec![
                "--cpu",
                "--height",
                "builtin:bumps",
                "--size",
                "48x32",
                "--method",
                method,
                "--out",
                s(dir),
            ];
            a.extend(extra);
            let o = run("render", &a);
            assert!(o.status.success(), "{data}: {}", text(&o.stderr));
        }
        for f in ["color.png", "aov.exr"] {
            assert!(
                std::fs::read(with.join(f)).unwrap() == std::fs::read(without.join(f)).unwrap(),
                "{data}: {f} differs with --baked"
            );
        }
        // Refused for another height map, naming the file.
        let other = tmp.path().join(format!("{data}-other"));
        let o = run(
            "render",
            &[
                "--cpu",
                "--height",
                "builtin:pyramids",
                "--size",
                "48x32",
                "--method",
                method,
                "--baked",
                s(&path),
                "--out",
                s(&other),
            ],
        );
        assert!(!o.status.success(), "{data}: another field was accepted");
        assert!(text(&o.stderr).contains(s(&path)), "{}", text(&o.stderr));
        assert!(!other.exists());
    }
}
