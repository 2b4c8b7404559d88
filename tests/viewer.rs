//! The egui viewer (`examples/viewer`), driven by egui_kittest on the same device as its
//! snapshots (lavapipe where there is no GPU): toggling the method changes what is drawn, the
//! heatmap view shows its legend, bad files (not an image, a glTF without UVs, a bake of
//! another height map) show an error in the window and keep what the viewer had, `maxmip` on
//! either side of the split view is exact, counts its pyramid blocks and follows the height
//! map, and the cone methods (`cone` and `relaxed-cone` side by side, each over its own cone
//! map built in the background) draw what the CPU reference traces, follow the relaxed
//! generator and the height map, and, without the minimum step, never pass the exact hit.
//!
//! No adapter is a failure naming `mesa-vulkan-drivers`, never a silent pass.

#[path = "../examples/viewer/app/mod.rs"]
#[allow(dead_code)]
mod app;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use app::args::HeightSource;
use app::{BakeSettings, MethodChoice, Options, ViewMode, Viewer};
use depthrelief::bake::baked::{ConeGenerator, ConeKind, ConeMap};
use depthrelief::bake::methods::{ConeParams, Method, Precomputed, Tracer};
use depthrelief::bake::metrics::{replay, ReplayStats};
use depthrelief::bake::{builtin::Builtin, exact, format, heatmap, Bake, BitDepth, HeightField};
use depthrelief::render::{AoMode, ShadowMode};
use egui_kittest::kittest::Queryable as _;
use egui_kittest::Harness;
use rayon::prelude::*;

/// Most harness steps a test waits for the viewer to settle (a guard against a hang, not a
/// speed limit: each step sleeps a little, so this is minutes).
const MAX_STEPS: u32 = 20_000;

/// A bake small enough for tests.
fn small_bake() -> BakeSettings {
    BakeSettings {
        azimuth: 8,
        polar: 4,
        resolution: 16,
        oversample: 64,
        bits: BitDepth::Eight,
    }
}

fn options(method: MethodChoice, display: ViewMode) -> Options {
    Options {
        method,
        display,
        bake: small_bake(),
        render_scale: Some(0.5),
        ..Options::default()
    }
}

/// The viewer's device, as eframe would open it (same setup), for the harness too.
fn render_state() -> egui_wgpu::RenderState {
    let setup = app::wgpu_setup();
    let instance = pollster::block_on(setup.new_instance());
    let config = egui_wgpu::WgpuConfiguration {
        wgpu_setup: setup,
        ..Default::default()
    };
    pollster::block_on(egui_wgpu::RenderState::create(
        &config,
        &instance,
        None,
        egui_wgpu::RendererOptions::PREDICTABLE,
    ))
    .unwrap_or_else(|e| {
        panic!(
            "no GPU adapter for the viewer tests ({e}); install lavapipe with \
             `apt-get install -y mesa-vulkan-drivers` (Debian/Ubuntu)"
        )
    })
}

fn harness(options: Options) -> Harness<'static, Viewer> {
    harness_sized(options, 640.0)
}

/// A harness `height` points tall (the settings panel's lower rows need more than 640).
fn harness_sized(options: Options, height: f32) -> Harness<'static, Viewer> {
    let rs = render_state();
    let viewer = Viewer::new(&rs, options).expect("viewer starts");
    Harness::builder()
        .with_size(egui::vec2(1000.0, height))
        .renderer(egui_kittest::wgpu::WgpuTestRenderer::from_render_state(rs))
        .build_ui_state(|ui, viewer: &mut Viewer| viewer.ui(ui), viewer)
}

/// Steps until the viewer has drawn and no background work is left.
fn settle(h: &mut Harness<'_, Viewer>) {
    for _ in 0..MAX_STEPS {
        h.step();
        if !h.state().busy() {
            h.step();
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    panic!("the viewer did not settle after {MAX_STEPS} steps");
}

/// Pixels that differ by more than 8 in some channel.
fn differing(a: &image::RgbaImage, b: &image::RgbaImage) -> usize {
    assert_eq!(a.dimensions(), b.dimensions());
    a.pixels()
        .zip(b.pixels())
        .filter(|(p, q)| p.0.iter().zip(q.0.iter()).any(|(x, y)| x.abs_diff(*y) > 8))
        .count()
}

#[test]
fn toggling_the_method_changes_what_is_drawn() {
    let mut h = harness(options(MethodChoice::Relief, ViewMode::Heatmap));
    settle(&mut h);
    let before_screen = h.render().expect("harness renders");
    let before = h.state().side_pixels();
    let relief = h.state().side_stats()[0].clone();
    assert_eq!(before.len(), 1, "one side drawn");
    assert!(relief.relief_pixels > 1000, "the sphere covers the view");

    h.get_by_label("depthmap").click();
    settle(&mut h);
    assert_eq!(h.state().settings.method, MethodChoice::DepthMap);
    let after_screen = h.render().expect("harness renders");
    let after = h.state().side_pixels();
    let depthmap = h.state().side_stats()[0].clone();

    // The same pixels show relief, with fewer height fetches and one depth-map fetch each.
    assert_eq!(relief.relief_pixels, depthmap.relief_pixels);
    assert_eq!(relief.mean_depthmap, 0.0);
    assert!(depthmap.mean_depthmap >= 1.0);
    assert!(
        depthmap.mean_height < relief.mean_height,
        "depthmap {} vs relief {} height fetches per pixel",
        depthmap.mean_height,
        relief.mean_height
    );
    // What is drawn (the frame and the window) changed visibly.
    let (w, hh, ref a) = before[0];
    let (w2, hh2, ref b) = after[0];
    assert_eq!((w, hh), (w2, hh2));
    let changed = a
        .chunks_exact(4)
        .zip(b.chunks_exact(4))
        .filter(|(p, q)| p != q)
        .count();
    assert!(
        changed * 10 > relief.relief_pixels,
        "only {changed} of {} relief pixels changed",
        relief.relief_pixels
    );
    let on_screen = differing(&before_screen, &after_screen);
    assert!(
        on_screen > relief.relief_pixels,
        "only {on_screen} window pixels changed"
    );
}

/// Whether the window shows a pixel within 2 of `rgb` in each channel.
fn shows_colour(img: &image::RgbaImage, rgb: [u8; 3]) -> bool {
    img.pixels()
        .any(|p| (0..3).all(|c| p.0[c].abs_diff(rgb[c]) <= 2))
}

#[test]
fn the_heatmap_view_shows_its_legend() {
    let mut h = harness(options(MethodChoice::Relief, ViewMode::Shaded));
    settle(&mut h);
    assert!(h.query_by_label(app::LEGEND_HEIGHT_FETCHES).is_none());
    let ends = [
        heatmap::heatmap_color(0.5 / 96.0),
        heatmap::heatmap_color(95.5 / 96.0),
    ];
    let shaded = h.render().expect("harness renders");

    h.get_by_label("Fetch heatmap").click();
    settle(&mut h);
    let title = h.get_by_label(app::LEGEND_HEIGHT_FETCHES);
    let below = title.rect();
    let img = h.render().expect("harness renders");
    // The colour bar under the title: both ends of the ramp, which the shaded view lacked.
    let ppp = 1.0; // the harness's default pixels per point
    let band = image::imageops::crop_imm(
        &img,
        (below.left() * ppp) as u32,
        (below.bottom() * ppp) as u32,
        (600.0 * ppp) as u32,
        (30.0 * ppp) as u32,
    )
    .to_image();
    for rgb in ends {
        assert!(shows_colour(&band, rgb), "legend bar lacks {rgb:?}");
        assert!(
            !shows_colour(&shaded, rgb),
            "shaded view already had {rgb:?}"
        );
    }
    // The scale's top is on the legend: ticks from 0 to the automatic maximum.
    let top = h.state().settings.heatmap_max;
    assert_eq!(
        top,
        heatmap::nice_scale_max(h.state().side_stats()[0].max_height)
    );
}

/// A dropped file, as the window integration hands it over.
#[derive(Debug)]
struct Dropped(PathBuf);

impl egui::DroppedFile for Dropped {
    fn path(&self) -> &Path {
        &self.0
    }

    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

fn drop_file(h: &mut Harness<'_, Viewer>, path: &Path) {
    h.input_mut()
        .dropped_files
        .push(Arc::new(Dropped(path.to_path_buf())));
    h.step();
    settle(h);
}

/// A glTF with one triangle and no TEXCOORD_0.
const GLTF_WITHOUT_UVS: &str = r#"{
  "asset": {"version": "2.0"},
  "buffers": [{"byteLength": 36, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAA"}],
  "bufferViews": [{"buffer": 0, "byteLength": 36}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                 "min": [0, 0, 0], "max": [1, 1, 0]}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
  "nodes": [{"mesh": 0}],
  "scenes": [{"nodes": [0]}],
  "scene": 0
}"#;

#[test]
fn bad_files_show_an_error_and_keep_what_the_viewer_had() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut h = harness(options(MethodChoice::DepthMap, ViewMode::Shaded));
    settle(&mut h);
    assert!(h.state().messages().is_empty());
    let pixels = h.state().side_pixels();
    let maps = h.state().depth_maps().cloned().expect("baked");

    // Not an image.
    let not_image = dir.path().join("not_an_image.png");
    std::fs::write(&not_image, b"this is not a PNG").expect("write");
    drop_file(&mut h, &not_image);
    assert_eq!(h.state().messages().len(), 1);
    assert!(h
        .query_by_label_contains("not_an_image.png: not a readable image")
        .is_some());
    assert_eq!(h.state().height_name(), "builtin:pyramids");

    // A glTF without texture coordinates.
    let gltf = dir.path().join("no_uvs.gltf");
    std::fs::write(&gltf, GLTF_WITHOUT_UVS).expect("write");
    drop_file(&mut h, &gltf);
    assert_eq!(h.state().messages().len(), 2);
    assert!(h.query_by_label_contains("no TEXCOORD_0").is_some());

    // A bake of another height map.
    let other = Builtin::Bumps.build(64);
    let set = Bake::new(0.1)
        .directions(4, 2)
        .resolution(8)
        .oversample(16)
        .build(&other)
        .expect("bake");
    let bake = dir.path().join("bumps.drdm");
    format::save(&set, &bake).expect("save");
    drop_file(&mut h, &bake);
    assert_eq!(h.state().messages().len(), 3);
    assert!(h
        .query_by_label_contains("not baked for this height map")
        .is_some());

    // Everything as it was: the height map, the depth maps and, once the messages are
    // dismissed (the view gets its old size back), the very same picture.
    assert_eq!(h.state().height_name(), "builtin:pyramids");
    assert!(
        h.state().depth_maps() == Some(&maps),
        "the depth maps changed"
    );
    for _ in 0..3 {
        let clicked = match h.query_all_by_label("dismiss").next() {
            Some(button) => {
                button.click();
                true
            }
            None => false,
        };
        assert!(clicked, "a dismiss button per message");
        settle(&mut h);
    }
    assert!(h.state().messages().is_empty());
    assert!(h.state().side_pixels() == pixels, "the picture changed");

    // A good file is taken (so the checks above can fail): a height map PNG.
    let good = dir.path().join("ramp.png");
    image::GrayImage::from_fn(32, 32, |x, _| image::Luma([(x * 8) as u8]))
        .save(&good)
        .expect("write png");
    drop_file(&mut h, &good);
    assert!(
        h.state().messages().is_empty(),
        "{:?}",
        h.state().messages()
    );
    assert_eq!(h.state().height_name(), good.display().to_string());
    assert!(
        h.state().side_pixels() != pixels,
        "the new height map is not drawn"
    );
}

#[test]
fn the_window_keeps_drawing_while_it_re_bakes_and_then_uses_the_new_maps() {
    let mut h = harness(options(MethodChoice::DepthMap, ViewMode::Shaded));
    settle(&mut h);
    let old = h.state().depth_maps().cloned().expect("baked");
    let pixels = h.state().side_pixels();
    h.state_mut().settings.bake = BakeSettings {
        azimuth: 16,
        polar: 8,
        resolution: 32,
        oversample: 512,
        bits: BitDepth::Sixteen,
    };
    h.get_by_label("Re-bake").click_accesskit();
    h.step();
    assert!(h.state().busy(), "the bake runs in the background");
    // The harness keeps stepping (the window draws) while the bake runs, with its progress.
    let mut frames_while_baking = 0;
    for _ in 0..MAX_STEPS {
        if h.query_by_label_contains("baking 16x8 directions")
            .is_none()
        {
            break;
        }
        frames_while_baking += 1;
        h.step();
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    assert!(
        frames_while_baking >= 2,
        "the window drew {frames_while_baking} frames during the bake"
    );
    settle(&mut h);
    let new = h.state().depth_maps().expect("baked");
    assert_eq!(
        (new.directions.azimuth, new.directions.polar, new.resolution),
        (16, 8, 32)
    );
    assert_eq!(new.bits, BitDepth::Sixteen);
    assert!(*new != old);
    assert!(
        h.state().side_pixels() != pixels,
        "the new maps are not drawn"
    );
}

#[test]
fn the_error_view_measures_against_the_exact_intersector() {
    let mut h = harness(Options {
        split: true,
        ..options(MethodChoice::DepthMap, ViewMode::Shaded)
    });
    settle(&mut h);
    assert!(h.query_by_label(app::LEGEND_ERROR).is_none());
    assert!(h.query_all_by_label("wrong surface").next().is_none());
    h.get_by_label("Error vs exact").click();
    settle(&mut h);
    assert!(h.query_by_label(app::LEGEND_ERROR).is_some());
    // One share per side of the split view.
    assert_eq!(h.query_all_by_label("wrong surface").count(), 2);
}

#[test]
fn dragging_orbits_the_camera_and_redraws() {
    let mut h = harness(options(MethodChoice::Relief, ViewMode::Shaded));
    settle(&mut h);
    let before = h.state().side_pixels();
    let frames = h.state().frames_rendered();
    // The title over the view (the statistics panel, to its right, has one too).
    let view = h
        .query_all_by_role_and_label(egui::accesskit::Role::Label, "method: relief")
        .map(|n| n.rect())
        .min_by(|a, b| a.left().total_cmp(&b.left()))
        .expect("the view's title");
    // The view is just below its title.
    let start = egui::pos2(view.center().x, view.bottom() + 80.0);
    h.drag_at(start);
    h.step();
    h.hover_at(start + egui::vec2(60.0, 20.0));
    h.step();
    h.drop_at(start + egui::vec2(60.0, 20.0));
    settle(&mut h);
    assert!(h.state().frames_rendered() > frames, "no new frame");
    assert!(
        h.state().side_pixels() != before,
        "the picture did not turn"
    );
}

/// The viewer executable, built like the other examples in this test's profile.
fn viewer_bin() -> PathBuf {
    let profile = if cfg!(debug_assertions) {
        "test"
    } else {
        "release"
    };
    let out = std::process::Command::new(env!("CARGO"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["build", "--example", "viewer", "--profile", profile])
        .arg("--message-format=json-render-diagnostics")
        .stderr(std::process::Stdio::piped())
        .output()
        .expect("run cargo build");
    assert!(
        out.status.success(),
        "cargo build --example viewer failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| serde_json::from_str::<serde_json::Value>(l).ok())
        .filter(|m| m["reason"] == "compiler-artifact" && m["target"]["name"] == "viewer")
        .find_map(|m| m["executable"].as_str().map(PathBuf::from))
        .expect("cargo reported the viewer executable")
}

#[test]
fn bad_input_on_the_command_line_stops_before_a_window_opens() {
    let bin = viewer_bin();
    let dir = tempfile::tempdir().expect("temp dir");
    let run = |args: &[&str]| {
        let o = std::process::Command::new(&bin)
            .args(args)
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY")
            .env("RUST_BACKTRACE", "0")
            .output()
            .expect("run the viewer");
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (code, err) = run(&["--height", "/no/such/height.png"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("/no/such/height.png") && err.contains("cannot read"),
        "{err}"
    );

    let gltf = dir.path().join("no_uvs.gltf");
    std::fs::write(&gltf, GLTF_WITHOUT_UVS).expect("write");
    let (code, err) = run(&["--scene", gltf.to_str().expect("utf-8 path")]);
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("no_uvs.gltf") && err.contains("TEXCOORD_0"),
        "{err}"
    );

    let (code, err) = run(&["--scene", "plane", "--view", "0,95"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("0..=88"), "{err}");

    let (code, err) = run(&["--display", "fancy"]);
    assert_eq!(code, Some(2), "{err}");
    // Every method on either side, maxmip's cap and the cone methods' flags, checked like
    // render's.
    let (code, err) = run(&["--baseline", "exact"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("relief, pom, depthmap, depthmap-exact, maxmip, cone, relaxed-cone"),
        "{err}"
    );
    let (code, err) = run(&["--max-iterations", "0"]);
    assert_eq!(code, Some(2), "{err}");
    let (code, err) = run(&["--cone-steps", "0"]);
    assert_eq!(code, Some(2), "{err}");
    let (code, err) = run(&["--cone-generator", "fancy"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("expected exact or original"), "{err}");
    let (code, err) = run(&[
        "--split",
        "--baseline",
        "cone",
        "--accelerated",
        "relaxed-cone",
        "--cone-steps",
        "32",
        "--no-min-step",
        "--cone-generator",
        "original",
    ]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("the window could not run"), "{err}");
    let (code, err) = run(&[
        "--split",
        "--baseline",
        "maxmip",
        "--accelerated",
        "pom",
        "--max-iterations",
        "64",
    ]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("the window could not run"), "{err}");
    // The exact AO is the CPU reference, not a viewer mode; an unknown count is refused.
    let (code, err) = run(&["--ao", "exact"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("off, runtime or baked"), "{err}");
    let (code, err) = run(&["--count", "ao"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("height, depthmap or shadow"), "{err}");
    let (code, err) = run(&["--ao", "baked", "--shadows", "relief", "--count", "shadow"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("the window could not run"), "{err}");

    // Good flags get as far as the window, which needs a display here.
    let (code, err) = run(&["--display", "heatmap"]);
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("the window could not run"), "{err}");
}

/// Picks `item` in the combo box labelled `combo` (by accessibility actions: the settings
/// panel scrolls), one step each.
fn choose(h: &mut Harness<'_, Viewer>, combo: &str, item: &str) {
    for _ in 0..4 {
        h.get_by_role_and_label(egui::accesskit::Role::ComboBox, combo)
            .click_accesskit();
        // The popup opens on the next frame.
        h.step();
        h.step();
        if let Some(b) = h.query_by_role_and_label(egui::accesskit::Role::Button, item) {
            b.click_accesskit();
            h.step();
            return;
        }
    }
    panic!("the {combo} menu has no {item}");
}

/// Relief pixels of a side whose colour is the heatmap colour of its shadow-ray fetches on
/// the scale `0..=top` (within 3 per channel), and the relief pixels.
fn pixels_showing_shadow_fetches(
    (w, h, rgba): &(u32, u32, Vec<u8>),
    fetches: &[Option<u32>],
    top: u32,
) -> (usize, usize) {
    assert_eq!(fetches.len(), (*w * *h) as usize);
    let mut relief = 0;
    let mut matching = 0;
    for (i, f) in fetches.iter().enumerate() {
        let Some(f) = f else { continue };
        relief += 1;
        let want = heatmap::heatmap_color(*f as f32 / top as f32);
        let got = &rgba[4 * i..4 * i + 3];
        if (0..3).all(|c| got[c].abs_diff(want[c]) <= 3) {
            matching += 1;
        }
    }
    (matching, relief)
}

#[test]
fn the_shadow_fetch_heatmap_shows_its_legend_and_the_shadow_rays_counts() {
    let mut h = harness(Options {
        shadows: ShadowMode::DepthMap,
        ..options(MethodChoice::DepthMap, ViewMode::Heatmap)
    });
    settle(&mut h);
    assert!(h.query_by_label(app::LEGEND_HEIGHT_FETCHES).is_some());
    assert!(h.query_by_label(app::LEGEND_SHADOW_FETCHES).is_none());
    let height_view = h.state().side_pixels();
    let stats = h.state().side_stats()[0].clone();
    let (mean, max) = stats
        .shadow
        .expect("shadows are on: the light record was read");
    assert!(
        mean > 1.0 && max > 2,
        "shadow fetches mean {mean}, max {max}"
    );
    // The statistics panel has the shadow ray's figures.
    assert!(h.query_by_label("shadow fetches").is_some());
    // The row shows the figures of the frame drawn before the panel (a step behind).
    let mut shown = false;
    for _ in 0..10 {
        h.step();
        if let Some((mean, max)) = h.state().side_stats()[0].shadow {
            if h.query_by_label(&format!("mean {mean:.2}, max {max}"))
                .is_some()
            {
                shown = true;
                break;
            }
        }
    }
    assert!(shown, "the statistics lack the shadow fetches of the frame");

    // By accessibility action: the radio may lie below the settings panel's fold.
    h.get_by_label("shadow").click_accesskit();
    settle(&mut h);
    assert!(h.query_by_label(app::LEGEND_SHADOW_FETCHES).is_some());
    assert!(h.query_by_label(app::LEGEND_HEIGHT_FETCHES).is_none());
    let top = h.state().settings.heatmap_max;
    assert_eq!(
        top,
        heatmap::nice_scale_max(max),
        "the scale follows the shadow fetches"
    );
    let shadow_view = h.state().side_pixels();
    let fetches = h.state().side_shadow_fetches();
    // The counts vary over the view, so the colours below say something.
    let distinct: std::collections::BTreeSet<u32> = fetches[0].iter().flatten().copied().collect();
    assert!(distinct.len() >= 3, "shadow fetches {distinct:?}");

    // It differs from the height-fetch heatmap ...
    let (_, _, ref a) = height_view[0];
    let (_, _, ref b) = shadow_view[0];
    let changed = a
        .chunks_exact(4)
        .zip(b.chunks_exact(4))
        .filter(|(p, q)| p != q)
        .count();
    assert!(
        changed * 10 > stats.relief_pixels,
        "only {changed} of {} relief pixels changed",
        stats.relief_pixels
    );
    // ... and each relief pixel shows its own shadow-ray count, which the height heatmap does
    // not (so this check can fail).
    let (matching, relief) = pixels_showing_shadow_fetches(&shadow_view[0], &fetches[0], top);
    assert!(
        matching * 100 >= relief * 99,
        "{matching} of {relief} pixels show their shadow fetches"
    );
    let (matching, relief) = pixels_showing_shadow_fetches(&height_view[0], &fetches[0], top);
    assert!(
        matching * 2 < relief,
        "the height heatmap already shows the shadow fetches at {matching} of {relief} pixels"
    );

    // Shadows off: no shadow ray, no shadow figures, and a word why the heatmap is flat.
    choose(&mut h, "shadows", "off");
    settle(&mut h);
    assert_eq!(h.state().settings.shadows, ShadowMode::Off);
    assert!(h.state().side_stats()[0].shadow.is_none());
    assert!(h.query_by_label("shadow fetches").is_none());
    assert!(h.query_by_label_contains("shadows are off").is_some());
}

#[test]
fn baked_ao_is_computed_in_the_background_and_then_changes_the_picture() {
    // Directions enough that the job spans frames even on a fast machine.
    let mut h = harness(Options {
        bake: BakeSettings {
            azimuth: 16,
            polar: 8,
            ..small_bake()
        },
        ..options(MethodChoice::DepthMap, ViewMode::Shaded)
    });
    settle(&mut h);
    let no_ao = h.state().side_pixels();
    assert!(h.state().side_stats()[0].mean_ao.is_none());
    // Run-time AO, for comparison.
    choose(&mut h, "ambient occlusion", "runtime");
    settle(&mut h);
    assert_eq!(h.state().settings.ao, AoMode::Runtime);
    let runtime = h.state().side_stats()[0].mean_ao.expect("AO on");

    choose(&mut h, "ambient occlusion", "baked");
    assert_eq!(h.state().settings.ao, AoMode::Baked);
    h.step();
    assert!(
        h.state().busy(),
        "the baked AO is computed in the background"
    );
    // The window keeps drawing while the job runs, with its bar, and draws without AO
    // meanwhile (the dummy texture would read as full occlusion).
    let mut frames_while_computing = 0;
    let mut frames_while_at_work = 0;
    for _ in 0..MAX_STEPS {
        if h.query_by_label_contains(app::BAKED_AO_JOB).is_none() {
            break;
        }
        frames_while_computing += 1;
        // Drawn while the job's thread still works (not only while its result waits).
        if h.state().baked_ao_job_running() {
            frames_while_at_work += 1;
        }
        assert!(!h.state().baked_ao_current());
        // No AO in the frame's light record, and (unless the job's bar resized the view by a
        // pixel, which draws another frame) the very picture drawn without AO.
        assert!(
            h.state().side_stats()[0].mean_ao.is_none(),
            "drawn with AO before the baked AO was done"
        );
        let now = h.state().side_pixels();
        if now[0].0 == no_ao[0].0 && now[0].1 == no_ao[0].1 {
            assert!(now == no_ao, "drawn with AO before the baked AO was done");
        }
        h.step();
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    assert!(
        frames_while_computing >= 3 && frames_while_at_work >= 3,
        "the window drew {frames_while_computing} frames with the job's bar, \
         {frames_while_at_work} while its thread worked"
    );
    settle(&mut h);
    assert!(h.state().baked_ao_current());
    assert!(h
        .query_by_label_contains("baked AO: 256x256 texels")
        .is_some());
    let baked_view = h.state().side_pixels();
    let stats = h.state().side_stats()[0].clone();
    let baked = stats.mean_ao.expect("AO on");
    eprintln!(
        "baked AO: {frames_while_at_work} frames drawn while computing; mean AO baked {baked:.4}, run-time {runtime:.4}"
    );
    // Some occlusion (not off's 1, not the dummy's 0), close to the run-time form's.
    assert!(baked > 0.3 && baked < 0.99, "mean baked AO {baked}");
    assert!(
        (baked - runtime).abs() < 0.1,
        "mean baked AO {baked}, run-time {runtime}"
    );
    let (_, _, ref a) = no_ao[0];
    let (_, _, ref b) = baked_view[0];
    let changed = a
        .chunks_exact(4)
        .zip(b.chunks_exact(4))
        .filter(|(p, q)| p != q)
        .count();
    assert!(
        changed * 4 > stats.relief_pixels,
        "only {changed} of {} relief pixels changed",
        stats.relief_pixels
    );

    // New depth maps: the baked AO is computed again from them.
    let gen = h.state().maps_generation();
    h.state_mut().settings.bake = small_bake();
    h.get_by_label("Re-bake").click_accesskit();
    settle(&mut h);
    assert!(h.state().maps_generation() > gen);
    assert_eq!(
        h.state().baked_ao_generation(),
        Some(h.state().maps_generation())
    );
    assert!(h.state().side_pixels() != baked_view);
}

/// The wrong-surface share of each side, once the error view has run on the frame shown.
/// Steps until it has: the figures' new row in the statistics panel can resize the view once,
/// which draws a new frame after the error map of the old one.
fn wrong_shares(h: &mut Harness<'_, Viewer>) -> Vec<f64> {
    for _ in 0..MAX_STEPS {
        h.step();
        if !h.state().busy() {
            if let Some(errors) = h.state().side_errors() {
                return errors.iter().map(|e| e.wrong_surface_share).collect();
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    panic!("the error view did not run on the frame shown");
}

#[test]
fn maxmip_on_either_side_is_exact_counts_pyramid_blocks_and_follows_the_height_map() {
    // Thin walls first: its pyramid is deep almost everywhere, so maxmip over it would skip the
    // surface of the pyramids loaded below (the check at the end can fail).
    let mut h = harness(Options {
        split: true,
        height: HeightSource::Builtin(Builtin::ThinWalls),
        ..options(MethodChoice::DepthMap, ViewMode::Heatmap)
    });
    settle(&mut h);
    let depthmap_view = h.state().side_pixels();
    assert!(h.query_by_label("pyramid-block fetches").is_none());

    // The right side: relief | maxmip.
    choose(&mut h, "accelerated", "maxmip");
    settle(&mut h);
    assert_eq!(
        h.state().settings.side_methods(),
        vec![MethodChoice::Relief, MethodChoice::MaxMip]
    );
    let stats = h.state().side_stats().to_vec();
    let (relief, maxmip) = (&stats[0], &stats[1]);
    assert!(relief.relief_pixels > 1000, "the sphere covers the view");
    assert_eq!(relief.relief_pixels, maxmip.relief_pixels);
    // Pyramid blocks in the second counter, a few leaf cells in the first.
    assert_eq!(relief.mean_depthmap, 0.0);
    assert!(
        maxmip.mean_depthmap > 1.0,
        "maxmip read {} pyramid blocks per pixel",
        maxmip.mean_depthmap
    );
    assert!(
        maxmip.mean_height < relief.mean_height,
        "maxmip {} vs relief {} height fetches per pixel",
        maxmip.mean_height,
        relief.mean_height
    );
    assert!(h.query_by_label("pyramid-block fetches").is_some());
    assert!(
        h.state().side_pixels()[1] != depthmap_view[1],
        "the right side still shows depthmap's heatmap"
    );

    // The heatmap of the second counter is labelled after what maxmip reads.
    h.get_by_label("pyramid-block").click_accesskit();
    settle(&mut h);
    assert!(h.query_by_label(app::LEGEND_PYRAMID_FETCHES).is_some());
    assert!(h.query_by_label(app::LEGEND_DEPTHMAP_FETCHES).is_none());
    assert_eq!(
        h.state().settings.heatmap_max,
        heatmap::nice_scale_max(maxmip.max_depthmap)
    );
    let blocks_view = h.state().side_pixels();

    // On the left side too: maxmip on both sides, with the same camera and size, draws the
    // very same frame twice.
    choose(&mut h, "baseline", "maxmip");
    settle(&mut h);
    let stats = h.state().side_stats().to_vec();
    assert_eq!(stats[0], stats[1]);
    assert!(stats[0].mean_depthmap > 1.0);
    let pixels = h.state().side_pixels();
    assert!(pixels[0] == pixels[1], "maxmip differs between the sides");
    assert!(
        pixels[0] != blocks_view[0],
        "the left side still shows relief"
    );
    // maxmip | depthmap: the counter is named after both.
    choose(&mut h, "accelerated", "depthmap");
    settle(&mut h);
    let both = "depth-map / pyramid-block fetches / pixel";
    assert!(h.query_by_label(both).is_some(), "legend: {both}");
    assert!(h.state().side_stats()[1].mean_depthmap == 1.0);

    // Exact against the exact intersector; the depth maps are not.
    h.get_by_label("Error vs exact").click();
    settle(&mut h);
    let wrong = wrong_shares(&mut h);
    eprintln!(
        "wrong surface: maxmip {:.4} %, depthmap {:.4} %",
        100.0 * wrong[0],
        100.0 * wrong[1]
    );
    assert!(wrong[0] <= 0.001, "maxmip wrong surface {wrong:?}");

    // A new height map: the pyramid is built again, and maxmip stays exact over it (over the
    // old pyramid it would not).
    let gen = h.state().pyramid_generation();
    choose(&mut h, "height map", "builtin:pyramids");
    settle(&mut h);
    assert_eq!(h.state().height_name(), "builtin:pyramids");
    assert_eq!(h.state().pyramid_generation(), gen + 1);
    assert!(h.state().pyramid_current());
    let wrong = wrong_shares(&mut h);
    assert!(
        wrong[0] <= 0.001,
        "maxmip wrong surface on the pyramids {wrong:?}"
    );
}

#[test]
fn depthmap_exact_bakes_its_starts_and_stays_exact_with_fewer_fetches() {
    let run = |method| {
        let mut h = harness(options(method, ViewMode::Error));
        settle(&mut h);
        let st = h.state().side_stats()[0].clone();
        (h, st.mean_height + st.mean_depthmap)
    };
    let (mut h, ours) = run(MethodChoice::DepthMapExact);
    // The starts were baked in a job on the depth maps' grid and are bound.
    assert!(h.state().starts_current(), "no safe starts bound");
    assert!(
        h.query_by_label_contains("safe starts:").is_some(),
        "no safe-start line"
    );
    let wrong = wrong_shares(&mut h)[0];
    let (_, theirs) = run(MethodChoice::MaxMip);
    eprintln!(
        "depthmap-exact: {:.4} % wrong, {ours:.2} fetches; maxmip {theirs:.2}",
        100.0 * wrong
    );
    assert!(wrong <= 0.001, "depthmap-exact wrong surface {wrong}");
    assert!(ours < theirs, "{ours} fetches, maxmip {theirs}");
}

#[test]
fn maxmip_s_iteration_cap_stops_rays_in_front_of_the_hit() {
    let capped = |max_iterations| {
        let mut h = harness(Options {
            max_iterations,
            ..options(MethodChoice::MaxMip, ViewMode::Error)
        });
        settle(&mut h);
        let st = h.state().side_stats()[0].clone();
        // Per pixel: every iteration is one fetch, a pyramid block or a leaf cell.
        let max = h.state().side_fetches()[0]
            .iter()
            .flatten()
            .map(|(c, b)| c + b)
            .max()
            .expect("relief pixels");
        (
            wrong_shares(&mut h)[0],
            st.mean_height + st.mean_depthmap,
            max,
        )
    };
    let (exact, mean, max) = capped(4096);
    let (cut, cut_mean, cut_max) = capped(8);
    eprintln!(
        "maxmip: cap 4096 {:.4} % wrong, {mean:.2} fetches (max {max}); cap 8 {:.4} %, {cut_mean:.2} (max {cut_max})",
        100.0 * exact,
        100.0 * cut
    );
    assert!(exact <= 0.001, "uncapped maxmip wrong surface {exact}");
    assert!(max < 4096, "a ray reached the cap: {max} fetches");
    assert!(cut_max <= 8, "the cap of 8 let a ray fetch {cut_max} times");
    assert!(cut > 0.01, "capped at 8, only {cut} wrong surface");
}

/// Each side's GPU ray record replayed through the CPU reference of `methods[k]` over the cone
/// map `cones[k]` (hits within 1e-3 in depth, fetch counts equal).
fn replay_sides(
    h: &Harness<'_, Viewer>,
    field: &HeightField,
    methods: &[Method],
    cones: &[&ConeMap],
) -> Vec<ReplayStats> {
    let depth_scale = h.state().settings.depth_scale;
    let records = h.state().side_records();
    assert_eq!(records.len(), methods.len(), "one record per side");
    records
        .iter()
        .zip(methods.iter().zip(cones))
        .map(|(record, (&method, &map))| {
            let data = Precomputed {
                maps: None,
                pyramid: None,
                starts: None,
                cones: Some(map),
                mips: None,
            };
            let tracer = Tracer::with_precomputed(field, depth_scale, method, data)
                .expect("a cone map of the method's kind");
            replay(record, &tracer, 1e-3)
        })
        .collect()
}

/// Whether the GPU agrees with the CPU reference as `tests/gpu_replay.rs` holds the new
/// methods to: 99.9 % of the pixels with the same hit and the same fetch counts (the rest is
/// `f32` rounding at a step that lands on the surface).
fn agrees(s: &ReplayStats) -> bool {
    s.relief_pixels > 1000 && s.hit_within_share >= 0.999 && s.counts_equal_share >= 0.999
}

#[test]
fn cone_methods_on_either_side_match_the_cpu_reference_and_follow_their_maps() {
    // 24 cone steps, not the default 15: the replay below shows the sides use the setting.
    let mut h = harness(Options {
        split: true,
        cone_steps: 24,
        ..options(MethodChoice::DepthMap, ViewMode::Heatmap)
    });
    settle(&mut h);
    // No cone map is built before a side shows a cone method.
    for kind in [ConeKind::Conservative, ConeKind::Relaxed] {
        assert_eq!(h.state().cone_generation(kind), 0);
        assert!(h.state().cone_map(kind).is_none());
    }
    assert!(h.query_by_label_contains("cone map:").is_none());

    // cone | relaxed-cone: each side reads its own kind of cone map (two materials).
    choose(&mut h, "baseline", "cone");
    choose(&mut h, "accelerated", "relaxed-cone");
    settle(&mut h);
    assert_eq!(
        h.state().settings.side_methods(),
        vec![MethodChoice::Cone, MethodChoice::RelaxedCone]
    );
    assert_eq!(h.state().cone_generation(ConeKind::Conservative), 1);
    assert_eq!(h.state().cone_generation(ConeKind::Relaxed), 1);
    let field = h.state().field().clone();
    let conservative = ConeMap::build(&field, ConeKind::Conservative, ConeGenerator::Exact);
    let relaxed = ConeMap::build(&field, ConeKind::Relaxed, ConeGenerator::Exact);
    // The background builds are the library's (deterministic), and the statistics show their
    // bytes (8 a texel) and build time.
    assert!(h.state().cone_map(ConeKind::Conservative) == Some(&conservative));
    assert!(h.state().cone_map(ConeKind::Relaxed) == Some(&relaxed));
    for kind in ["conservative", "relaxed"] {
        let line =
            format!("{kind} cone map: 512.0 KiB (256x256 texels, exact generator), built here in");
        assert!(h.query_by_label_contains(&line).is_some(), "no '{line}'");
    }
    let stats = h.state().side_stats().to_vec();
    assert!(stats[0].relief_pixels > 1000, "the sphere covers the view");
    assert_eq!(stats[0].relief_pixels, stats[1].relief_pixels);
    // Every fetch is of the cone or the height texture: the second counter stays 0.
    assert_eq!((stats[0].mean_depthmap, stats[1].mean_depthmap), (0.0, 0.0));
    let Method::Cone(params) = h.state().settings.method_of(MethodChoice::Cone) else {
        panic!("the viewer's cone method is not a cone method");
    };
    assert_eq!(params.max_steps, 24);
    let methods = [Method::Cone(params), Method::RelaxedCone(params)];
    let s = replay_sides(&h, &field, &methods, &[&conservative, &relaxed]);
    eprintln!("cone | relaxed-cone against the CPU reference: {s:?}");
    assert!(agrees(&s[0]) && agrees(&s[1]), "{s:?}");
    // The check can fail: the relaxed side is not what conservative cones, or the default 15
    // steps, would draw.
    let crossed = replay_sides(
        &h,
        &field,
        &[Method::Cone(params), Method::Cone(params)],
        &[&conservative, &conservative],
    );
    let default_steps = replay_sides(
        &h,
        &field,
        &[
            Method::Cone(ConeParams::default()),
            Method::RelaxedCone(ConeParams::default()),
        ],
        &[&conservative, &relaxed],
    );
    eprintln!("relaxed side over conservative cones: {:?}", crossed[1]);
    eprintln!("both sides at 15 steps: {default_steps:?}");
    assert!(crossed[1].counts_equal_share < 0.9, "{crossed:?}");
    assert!(
        default_steps.iter().all(|s| s.counts_equal_share < 0.99),
        "{default_steps:?}"
    );

    // The original generator: the relaxed cone map is built again (the conservative one not),
    // in the background (about a second here): the window keeps drawing, the relaxed side with
    // the previous map, saying so, under the job's bar.
    choose(&mut h, "relaxed-cone generator", "original");
    h.step();
    let mut frames_while_building = 0;
    for _ in 0..MAX_STEPS {
        if !h.state().cone_job_running(ConeKind::Relaxed) {
            break;
        }
        frames_while_building += 1;
        assert!(h
            .query_by_label_contains("(previous cone map until the build is done)")
            .is_some());
        // The bar under the cone settings, and the statistics' line.
        let bar = format!("{} relaxed cone map (original generator", app::CONE_MAP_JOB);
        assert!(h.query_all_by_label_contains(&bar).count() >= 2, "{bar}");
        h.step();
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    eprintln!("{frames_while_building} frames drawn while the original relaxed cones were built");
    assert!(
        frames_while_building >= 2,
        "the window drew {frames_while_building} frames while the relaxed cone map was built"
    );
    settle(&mut h);
    assert_eq!(h.state().settings.cone_generator, ConeGenerator::Original);
    assert_eq!(h.state().cone_generation(ConeKind::Conservative), 1);
    assert_eq!(h.state().cone_generation(ConeKind::Relaxed), 2);
    let original = ConeMap::build(&field, ConeKind::Relaxed, ConeGenerator::Original);
    assert!(h.state().cone_map(ConeKind::Relaxed) == Some(&original));
    assert!(h
        .query_by_label_contains("relaxed cone map: 512.0 KiB (256x256 texels, original generator)")
        .is_some());
    let s = replay_sides(&h, &field, &methods, &[&conservative, &original]);
    assert!(agrees(&s[0]) && agrees(&s[1]), "original generator: {s:?}");

    // A new height map: both maps are built again from it, and the sides draw it (over the
    // old maps, which hold the old depths, they would not agree).
    choose(&mut h, "height map", "builtin:bumps");
    settle(&mut h);
    assert_eq!(h.state().height_name(), "builtin:bumps");
    assert_eq!(h.state().cone_generation(ConeKind::Conservative), 2);
    assert_eq!(h.state().cone_generation(ConeKind::Relaxed), 3);
    let bumps = h.state().field().clone();
    assert!(bumps != field, "the height map did not change");
    let conservative = ConeMap::build(&bumps, ConeKind::Conservative, ConeGenerator::Exact);
    let original = ConeMap::build(&bumps, ConeKind::Relaxed, ConeGenerator::Original);
    assert!(h.state().cone_map(ConeKind::Conservative) == Some(&conservative));
    assert!(h.state().cone_map(ConeKind::Relaxed) == Some(&original));
    let s = replay_sides(&h, &bumps, &methods, &[&conservative, &original]);
    assert!(agrees(&s[0]) && agrees(&s[1]), "bumps: {s:?}");
}

/// Relief pixels of side `k`'s last frame whose hit lies deeper than the exact first hit by
/// more than 1e-3 (the `f32` tolerance of `tests/stability.rs`), and the relief pixels.
fn past_the_exact_hit(h: &Harness<'_, Viewer>, k: usize) -> (usize, usize) {
    let field = h.state().field().clone();
    let record = &h.state().side_records()[k];
    let past: Vec<bool> = (0..record.pixels())
        .into_par_iter()
        .filter(|&i| record.is_relief(i))
        .map(|i| f64::from(record.hit_d[i]) > exact::first_hit(&field, &record.ray(i)).d + 1e-3)
        .collect();
    (past.iter().filter(|&&p| p).count(), past.len())
}

#[test]
fn conservative_cones_without_the_minimum_step_never_pass_the_exact_hit() {
    // The thin walls: the minimum step steps through some of them (so the check can fail).
    let mut h = harness(Options {
        height: HeightSource::Builtin(Builtin::ThinWalls),
        ..options(MethodChoice::Cone, ViewMode::Shaded)
    });
    settle(&mut h);
    assert!(h.state().settings.cone_min_step);
    let (with_min_step, relief) = past_the_exact_hit(&h, 0);
    let before = h.state().side_stats()[0].clone();

    h.get_by_label("cone: minimum step (Bán et al.)").click();
    settle(&mut h);
    assert!(!h.state().settings.cone_min_step);
    let (without, relief_now) = past_the_exact_hit(&h, 0);
    let after = h.state().side_stats()[0].clone();
    eprintln!(
        "thin walls, cone 15+6: past the exact hit on {with_min_step} of {relief} pixels with \
         the minimum step, {without} of {relief_now} without; height fetches {:.2} / {:.2}",
        before.mean_height, after.mean_height
    );
    assert_eq!(relief, relief_now);
    assert!(relief > 1000, "the sphere covers the view");
    assert_eq!(without, 0, "Dummer's stepping passed the exact hit");
    assert!(
        with_min_step > 0,
        "the minimum step passed no exact hit: the check above says nothing"
    );
    assert!(
        after != before,
        "turning the minimum step off changed nothing"
    );
}

#[test]
fn the_silhouettes_toggle_cuts_the_outline() {
    for method in [MethodChoice::Relief, MethodChoice::DepthMapExact] {
        let mut h = harness(options(method, ViewMode::Shaded));
        settle(&mut h);
        let flat = h.state().side_stats()[0].clone();
        h.get_by_label("curved silhouettes").click();
        settle(&mut h);
        assert!(h.state().settings.silhouettes);
        let curved = h.state().side_stats()[0].clone();
        // Near the outline the curved rays leave the shell: fewer pixels, but most of the
        // sphere.
        assert!(
            curved.relief_pixels < flat.relief_pixels
                && curved.relief_pixels * 10 > flat.relief_pixels * 8,
            "{method:?}: curved {} flat {}",
            curved.relief_pixels,
            flat.relief_pixels
        );
    }
}

/// The menus, the flags and the sides offer every method of the registry the GPU draws itself
/// (all but the exact intersector's dense-march stand-in), by its registry name.
#[test]
fn the_viewer_offers_every_gpu_method() {
    let offered = app::viewer_methods();
    for id in depthrelief::bake::methods::MethodId::ALL {
        let drawn = !id.info().gpu.stand_in;
        assert_eq!(offered.contains(&id), drawn, "{id}");
        assert_eq!(app::parse_method(id.name()).is_ok(), drawn, "{id}");
    }
}

#[test]
fn footprint_aware_tracing_on_the_ground_fetches_less_and_the_level_view_shows_its_legend() {
    let mut h = harness_sized(
        Options {
            scene: app::camera::SceneChoice::Ground,
            height: HeightSource::Builtin(Builtin::Bumps),
            ..options(MethodChoice::Relief, ViewMode::Shaded)
        },
        900.0,
    );
    settle(&mut h);
    let without = h.state().side_stats()[0].mean_height;
    let flat = h.render().expect("harness renders");
    h.get_by_label("Footprint-aware tracing").click();
    settle(&mut h);
    assert!(
        h.state().settings.lod,
        "the toggle is on: {:?}",
        h.state().messages()
    );
    let with = h.state().side_stats()[0].mean_height;
    // Far pixels trace a few fetches at their level, or none where the relief has faded out.
    assert!(
        with < 0.75 * without,
        "footprint-aware {with:.2} fetches against {without:.2} without"
    );
    let lod = h.render().expect("harness renders");
    assert!(
        differing(&flat, &lod) > 0,
        "the toggle changed nothing drawn"
    );

    assert!(h.query_by_label(app::LEGEND_LEVEL).is_none());
    h.get_by_label("Level of detail").click();
    settle(&mut h);
    let title = h.get_by_label(app::LEGEND_LEVEL).rect();
    let img = h.render().expect("harness renders");
    let band = image::imageops::crop_imm(&img, title.left() as u32, title.bottom() as u32, 600, 30)
        .to_image();
    // The legend's ends, and the view's levels: the low end near the camera, the top at the
    // horizon.
    for t in [0.5 / 96.0, 95.5 / 96.0] {
        let rgb = heatmap::heatmap_color(t);
        assert!(shows_colour(&band, rgb), "legend bar lacks {rgb:?}");
    }
    let top = heatmap::heatmap_color(1.0);
    let (w, hgt, px) = h.state().side_pixels().remove(0);
    let view = image::RgbaImage::from_raw(w, hgt, px).expect("a whole frame");
    assert!(
        shows_colour(&view, top),
        "no pixel at the scale's top (the horizon)"
    );
}

/// "Choose for this surface" runs `Method::auto` in the background and takes its choice: the
/// method and its setting in the panel's settings, and the reason shown.
#[test]
fn choosing_for_the_surface_takes_method_autos_choice() {
    let mut h = harness_sized(
        Options {
            scene: app::camera::SceneChoice::Plane,
            height: HeightSource::Builtin(Builtin::Bumps),
            ..options(MethodChoice::Pom, ViewMode::Shaded)
        },
        900.0,
    );
    settle(&mut h);
    assert!(h.state().auto_note.is_none());
    h.get_by_label("Choose for this surface").click();
    settle(&mut h);
    let note = h
        .state()
        .auto_note
        .clone()
        .unwrap_or_else(|| panic!("no choice: {:?}", h.state().messages()));
    let s = &h.state().settings;
    let chosen = s.method_of(s.method);
    assert!(
        note.starts_with(&format!("{} {}:", chosen.name(), chosen.setting_label())),
        "the settings ({} {}) are not the choice: {note}",
        chosen.name(),
        chosen.setting_label()
    );
    let head: String = note.chars().take(20).collect();
    assert!(
        h.query_by_label_contains(&head).is_some(),
        "the reason is not shown"
    );
}
