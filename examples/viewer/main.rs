//! `viewer`: the interactive egui viewer of depthrelief. Any two of relief mapping, POM, the
//! paper's depth-map method, maximum-mipmap tracing and conservative or relaxed cone stepping
//! (by default relief against the depth maps), live, side by side with the same camera, with
//! fetch heatmaps, the error against the exact intersector, the depth maps themselves and the
//! figures.
//!
//! ```text
//! cargo run --release --example viewer
//! cargo run --release --example viewer -- --display heatmap --split
//! cargo run --release --example viewer -- --display split --screenshot docs/images/viewer_split.png
//! ```
//!
//! eframe with the wgpu renderer; the relief is drawn by `depthrelief::render` on eframe's own
//! device into an offscreen target whose colour egui shows as a texture. See
//! `examples/viewer/README.md` for the controls and the flags.

mod app;

use std::path::PathBuf;
use std::sync::mpsc::{self, Receiver};
use std::sync::{Arc, Mutex};

use anyhow::{Context as _, Result};
use app::args::{
    default_oversample, parse_angles, parse_bits, parse_depth_scale, parse_dirs, parse_height,
    parse_pair, Dirs, HeightSource,
};
use app::camera::{parse_scene, SceneChoice};
use app::{parse_method, BakeSettings, CountKind, MethodChoice, Options, ViewMode, Viewer};
use clap::{CommandFactory, Parser};
use depthrelief::bake::atomic::write_bytes_atomic;
use depthrelief::bake::baked::ConeGenerator;
use depthrelief::bake::methods::{ConeParams, MaxMipParams};
use depthrelief::bake::BitDepth;
use depthrelief::render::{AoMode, ShadowMode};

/// Frames drawn after everything settled, before the screenshot is taken.
const SETTLE_FRAMES: u32 = 3;

/// Frames drawn one after the other once the bake is done, so the GPU times on the screenshot
/// come from frames that did not share the machine with the bake.
const MEASURE_FRAMES: u32 = 7;

/// Where `--screenshot` is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    /// Waiting for the bake and the first frames.
    Wait,
    /// Drawing every frame, `n` so far.
    Measure(u32),
    /// Waiting for `n` quiet frames.
    Settle(u32),
}

/// `--display`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum DisplayArg {
    Shaded,
    Heatmap,
    Split,
    Error,
    Depthmaps,
    Level,
}

fn parse_display(s: &str) -> Result<DisplayArg, String> {
    Ok(match s {
        "shaded" => DisplayArg::Shaded,
        "heatmap" => DisplayArg::Heatmap,
        "split" => DisplayArg::Split,
        "error" => DisplayArg::Error,
        "depthmaps" => DisplayArg::Depthmaps,
        "level" => DisplayArg::Level,
        _ => return Err("expected shaded, heatmap, split, error, depthmaps or level".into()),
    })
}

fn parse_window(s: &str) -> Result<(f32, f32), String> {
    let (w, h) = parse_pair(&s.to_ascii_lowercase(), 'x', "WxH, e.g. 1280x800")
        .map(|(a, b)| (a.to_owned(), b.to_owned()))?;
    let side = |t: &str| -> Result<f32, String> {
        let v: u32 = t
            .parse()
            .map_err(|_| format!("'{t}' is not a whole number"))?;
        if !(320..=8192).contains(&v) {
            return Err(format!("each side must be 320..=8192, got {v}"));
        }
        Ok(v as f32)
    };
    Ok((side(&w)?, side(&h)?))
}

/// The interactive viewer: a baseline and an accelerated relief method (any of relief, pom,
/// depthmap, maxmip, cone, relaxed-cone on either side), live, with fetch heatmaps, the error
/// against the exact intersector and the depth maps.
///
/// The flags set how it starts (the same names as `render` where they mean the same); all of
/// them can be changed in the window. A height map, glTF scene or .drdm bake can also be
/// dropped on the window or opened with "Open file...". See examples/viewer/README.md.
#[derive(Debug, Parser)]
#[command(name = "viewer", version)]
struct Args {
    /// Method of the single view (the split view shows --baseline against --accelerated).
    #[arg(long, value_name = "METHOD", default_value = "depthmap", value_parser = parse_method)]
    method: MethodChoice,

    /// Baseline (left side) of the split view.
    #[arg(long, value_name = "METHOD", default_value = "relief", value_parser = parse_method)]
    baseline: MethodChoice,

    /// Accelerated method (right side) of the split view.
    #[arg(long, value_name = "METHOD", default_value = "depthmap", value_parser = parse_method)]
    accelerated: MethodChoice,

    /// What the window shows: shaded, heatmap (fetches per pixel), split (baseline |
    /// accelerated, shaded), error (distance from the exact hit), depthmaps (the depth-map
    /// browser) or level (each pixel's level of detail, log2 of its footprint in texels).
    #[arg(long, value_name = "MODE", default_value = "shaded", value_parser = parse_display)]
    display: DisplayArg,

    /// Split view (baseline | accelerated) with any --display.
    #[arg(long)]
    split: bool,

    /// Height map: a PNG (8/16-bit) or OpenEXR file, or `builtin:NAME` (pyramids, bricks,
    /// bumps, thin-walls, spikes, terraces; 256 x 256).
    #[arg(long, value_name = "FILE|builtin:NAME", default_value = "builtin:pyramids", value_parser = parse_height)]
    height: HeightSource,

    /// Read the height map file as depth (white = deep) instead of height (white = high).
    #[arg(long)]
    depth_input: bool,

    /// Scene: plane, sphere, ground (a floor to the horizon), teapot or FILE.gltf / FILE.glb.
    #[arg(long, value_name = "plane|sphere|ground|teapot|FILE.gltf", default_value = "sphere", value_parser = parse_scene)]
    scene: SceneChoice,

    /// Footprint-aware tracing (`render --lod`): each pixel traces at the level of its
    /// footprint and fades into what the relief shows along the view, with each method's
    /// `LodParams::for_method`. Shadows, AO and curved silhouettes are off while it is on.
    #[arg(long)]
    lod: bool,

    /// View angles in degrees, as in `render` (plane: azimuth and polar angle 0..=88; sphere:
    /// longitude and latitude; teapot and glTF: orbit).
    #[arg(long, value_name = "AZ,THETA", value_parser = parse_angles, allow_hyphen_values = true)]
    view: Option<(f32, f32)>,

    /// Relief depth in uv units (> 0).
    #[arg(long, value_name = "S", default_value = "0.1", value_parser = parse_depth_scale, allow_negative_numbers = true)]
    depth_scale: f32,

    /// Linear search steps over the full depth (relief, depthmap).
    #[arg(long, value_name = "N", default_value_t = 32, value_parser = clap::value_parser!(u32).range(1..=4096))]
    linear: u32,

    /// Binary search steps (relief, depthmap and both cone methods, as in `render`).
    #[arg(long, value_name = "N", default_value_t = 6, value_parser = clap::value_parser!(u32).range(0..=32))]
    binary: u32,

    /// Parallax occlusion mapping: layers at grazing incidence.
    #[arg(long, value_name = "N", default_value_t = 16, value_parser = clap::value_parser!(u32).range(1..=4096))]
    layers: u32,

    /// Maximum-mipmap tracing and depthmap-exact: the most iterations (fetches) per ray; a ray
    /// that reaches it stops where it is (in front of the true hit), as in `render`.
    #[arg(long, value_name = "N", default_value_t = MaxMipParams::default().max_iterations, value_parser = clap::value_parser!(u32).range(1..=65536))]
    max_iterations: u32,

    /// Cone methods: cone steps (each one fetch of the cone texture) before the binary search
    /// (--binary halvings), as in `render`.
    #[arg(long, value_name = "N", default_value_t = ConeParams::default().max_steps, value_parser = clap::value_parser!(u32).range(1..=4096))]
    cone_steps: u32,

    /// Cone methods: without Bán et al.'s minimum step to the next cell border (Dummer's and
    /// Policarpo's stepping), as in `render`.
    #[arg(long)]
    no_min_step: bool,

    /// Relaxed cones: `exact` (Bán et al.'s definition, the default) or `original` (Policarpo &
    /// Oliveira's generator, for comparison), as in `render`.
    #[arg(long, value_name = "exact|original", default_value = "exact", value_parser = parse_cone_generator)]
    cone_generator: ConeGenerator,

    /// Depth-map method on relief mapping's own sample grid.
    #[arg(long)]
    grid_aligned: bool,

    /// Depth-map method: the start from the one selected direction (`single`, the paper) or
    /// the shallowest over the four around the view (`bracket`), as in `render`.
    #[arg(long, value_name = "single|bracket", default_value = "single", value_parser = parse_start)]
    start: String,

    /// Depth-map sampling directions: azimuth x polar bins.
    #[arg(long, value_name = "AxP", default_value = "32x16", value_parser = parse_dirs)]
    dirs: Dirs,

    /// Depth-map resolution R.
    #[arg(long, value_name = "R", default_value_t = 32, value_parser = clap::value_parser!(u32).range(1..=4096))]
    maps: u32,

    /// Oversampled bake resolution: R times a power of two, at most 8192.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=8192))]
    oversample: Option<u32>,

    /// Bits per stored depth-map texel.
    #[arg(long, value_name = "8|16", default_value = "8", value_parser = parse_bits)]
    bits: BitDepth,

    /// Use the depth maps of FILE (from the `bake` example) instead of baking; it must have
    /// been baked for this height map and depth scale.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["dirs", "maps", "oversample", "bits"])]
    bake: Option<PathBuf>,

    /// Render resolution relative to the view's pixels (default 1, or 0.5 on a CPU adapter
    /// such as lavapipe).
    #[arg(long, value_name = "F", value_parser = parse_render_scale)]
    render_scale: Option<f32>,

    /// Fixed top of the fetch heatmap's scale (default: follows the largest count).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=65535))]
    heatmap_max: Option<u32>,

    /// What the fetch heatmap counts: height fetches, depth-map fetches or the shadow ray's
    /// fetches (with --shadows depthmap, relief or depthmap-exact).
    #[arg(long, value_name = "height|depthmap|shadow", default_value = "height", value_parser = CountKind::parse)]
    count: CountKind,

    /// The relief's self-shadows: the paper's depth-map test, relief mapping's march, ours
    /// (depthmap-exact: the exact test's verdicts), or off.
    #[arg(long, value_name = "off|depthmap|relief|depthmap-exact", default_value = "off", value_parser = parse_shadows)]
    shadows: ShadowMode,

    /// Ambient occlusion: at run time from a subset of the baked directions, from the texture
    /// baked from the depth maps (computed in the background; drawn without AO until it is
    /// done), or off.
    #[arg(long, value_name = "off|runtime|baked", default_value = "off", value_parser = parse_ao)]
    ao: AoMode,

    /// The directional light: azimuth around +Y from +X toward +Z and polar angle THETA from
    /// +Y, degrees, 0..=90 (as `render --light`).
    #[arg(long, value_name = "AZ,THETA", default_value = "45,40", value_parser = parse_light, allow_hyphen_values = true)]
    light: (f32, f32),

    /// Window size in points.
    #[arg(long, value_name = "WxH", default_value = "1280x800", value_parser = parse_window)]
    window: (f32, f32),

    /// Wait for the bake (and the error map with --display error), draw a few frames, save
    /// the window to this PNG (written atomically) and exit.
    #[arg(long, value_name = "PATH")]
    screenshot: Option<PathBuf>,
}

fn parse_cone_generator(s: &str) -> Result<ConeGenerator, String> {
    ConeGenerator::from_name(s).ok_or_else(|| "expected exact or original".to_owned())
}

fn parse_shadows(s: &str) -> Result<ShadowMode, String> {
    ShadowMode::ALL
        .into_iter()
        .find(|m| m.name() == s)
        .ok_or_else(|| "expected off, depthmap, relief or depthmap-exact".into())
}

fn parse_ao(s: &str) -> Result<AoMode, String> {
    AoMode::ALL
        .into_iter()
        .find(|m| m.name() == s)
        .ok_or_else(|| "expected off, runtime or baked".into())
}

fn parse_light(s: &str) -> Result<(f32, f32), String> {
    let (az, theta) = parse_angles(s)?;
    if !(0.0..=90.0).contains(&theta) {
        return Err(format!("THETA must lie in 0..=90, got {theta}"));
    }
    Ok((az, theta))
}

fn parse_render_scale(s: &str) -> Result<f32, String> {
    let v: f32 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if !(0.1..=2.0).contains(&v) {
        return Err("must lie in 0.1..=2".into());
    }
    Ok(v)
}

/// The eframe app: the viewer, plus the screenshot automation.
struct App {
    viewer: Viewer,
    screenshot: Option<Screenshot>,
}

/// The state of `--screenshot`.
struct Screenshot {
    path: PathBuf,
    phase: Phase,
    requested: Option<Receiver<Arc<egui::ColorImage>>>,
    outcome: Arc<Mutex<Option<Result<()>>>>,
}

impl eframe::App for App {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.viewer.ui(ui);
        let ctx = ui.ctx().clone();
        let Some(shot) = &mut self.screenshot else {
            return;
        };
        if let Some(rx) = &shot.requested {
            if let Ok(image) = rx.try_recv() {
                let result = save_png(&shot.path, &image);
                if result.is_ok() {
                    for line in self.viewer.summary() {
                        println!("viewer: {line}");
                    }
                    println!("viewer: screenshot -> {}", shot.path.display());
                }
                if let Ok(mut o) = shot.outcome.lock() {
                    *o = Some(result);
                }
                ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            }
            ctx.request_repaint();
            return;
        }
        let busy = self.viewer.busy();
        shot.phase = match shot.phase {
            Phase::Wait if !busy => {
                self.viewer.clear_times();
                self.viewer.settings.continuous = true;
                Phase::Measure(0)
            }
            Phase::Measure(n) if n + 1 >= MEASURE_FRAMES => {
                self.viewer.settings.continuous = false;
                Phase::Settle(0)
            }
            Phase::Measure(n) => Phase::Measure(n + 1),
            Phase::Settle(n) if !busy => Phase::Settle(n + 1),
            Phase::Settle(_) => Phase::Settle(0),
            p => p,
        };
        if shot.phase == Phase::Settle(SETTLE_FRAMES) {
            let (tx, rx) = mpsc::channel();
            let repaint = ctx.clone();
            ctx.send_viewport_cmd(egui::ViewportCommand::Screenshot(
                egui::ScreenshotCallback::new(move |image| {
                    let _ = tx.send(image);
                    repaint.request_repaint();
                }),
            ));
            shot.requested = Some(rx);
        }
        ctx.request_repaint();
    }
}

/// Writes `image` as an RGBA PNG at `path`, atomically.
fn save_png(path: &std::path::Path, image: &egui::ColorImage) -> Result<()> {
    let [w, h] = image.size;
    let rgba: Vec<u8> = image
        .pixels
        .iter()
        .flat_map(|c| c.to_srgba_unmultiplied())
        .collect();
    let img = image::RgbaImage::from_raw(w as u32, h as u32, rgba)
        .context("screenshot: the image has the wrong number of pixels")?;
    let mut bytes = std::io::Cursor::new(Vec::new());
    img.write_to(&mut bytes, image::ImageFormat::Png)
        .context("encoding the screenshot")?;
    write_bytes_atomic(path, bytes.get_ref())
        .with_context(|| format!("--screenshot {}", path.display()))?;
    Ok(())
}

fn main() -> Result<()> {
    let args = Args::parse();
    let (lo, hi) = args.scene.theta_range();
    if let Some((az, theta)) = args.view {
        if !(lo..=hi).contains(&theta) {
            Args::command()
                .error(
                    clap::error::ErrorKind::ValueValidation,
                    format!(
                        "invalid value '{az},{theta}' for '--view <AZ,THETA>': for the {} THETA must lie in {lo}..={hi}",
                        args.scene.name()
                    ),
                )
                .exit();
        }
    }
    if let Some(path) = &args.screenshot {
        if path.is_dir() {
            anyhow::bail!(
                "--screenshot {}: is a folder, expected a file",
                path.display()
            );
        }
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            if !parent.is_dir() {
                anyhow::bail!(
                    "--screenshot {}: folder {} does not exist",
                    path.display(),
                    parent.display()
                );
            }
        }
    }
    let oversample = args
        .oversample
        .unwrap_or_else(|| default_oversample(args.maps));
    let bake = BakeSettings {
        azimuth: args.dirs.azimuth,
        polar: args.dirs.polar,
        resolution: args.maps,
        oversample,
        bits: args.bits,
    };
    bake.bake(args.depth_scale)
        .validate()
        .context("depth maps (--dirs, --maps, --oversample)")?;
    let (display, split) = match args.display {
        DisplayArg::Shaded => (ViewMode::Shaded, args.split),
        DisplayArg::Heatmap => (ViewMode::Heatmap, args.split),
        DisplayArg::Split => (ViewMode::Shaded, true),
        DisplayArg::Error => (ViewMode::Error, args.split),
        DisplayArg::Depthmaps => (ViewMode::DepthMaps, args.split),
        DisplayArg::Level => (ViewMode::Level, args.split),
    };
    let options = Options {
        scene: args.scene,
        height: args.height,
        depth_input: args.depth_input,
        depth_scale: args.depth_scale,
        method: args.method,
        baseline: args.baseline,
        accelerated: args.accelerated,
        view: args.view,
        display,
        split,
        linear: args.linear,
        binary: args.binary,
        layers: args.layers,
        max_iterations: args.max_iterations,
        cone_steps: args.cone_steps,
        cone_min_step: !args.no_min_step,
        cone_generator: args.cone_generator,
        grid_aligned: args.grid_aligned,
        bracket_start: args.start == "bracket",
        bake,
        bake_file: args.bake,
        render_scale: args.render_scale,
        heatmap_max: args.heatmap_max,
        count: args.count,
        light: args.light,
        shadows: args.shadows,
        ao: args.ao,
        lod: args.lod,
    };

    app::check_options(&options)?;

    let outcome = Arc::new(Mutex::new(None));
    let shot_path = args.screenshot.clone();
    let screenshot = args.screenshot.map(|path| Screenshot {
        path,
        phase: Phase::Wait,
        requested: None,
        outcome: Arc::clone(&outcome),
    });
    let native = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("depthrelief viewer")
            .with_inner_size(args.window)
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        wgpu_options: egui_wgpu::WgpuConfiguration {
            wgpu_setup: app::wgpu_setup(),
            ..Default::default()
        },
        ..Default::default()
    };
    let startup_error: Arc<Mutex<Option<anyhow::Error>>> = Arc::new(Mutex::new(None));
    let startup = Arc::clone(&startup_error);
    let run = eframe::run_native(
        "depthrelief viewer",
        native,
        Box::new(move |cc| {
            let Some(rs) = cc.wgpu_render_state.as_ref() else {
                return Err(app::NO_ADAPTER_HINT.into());
            };
            match Viewer::new(rs, options) {
                Ok(viewer) => Ok(Box::new(App { viewer, screenshot })),
                Err(e) => {
                    let text = format!("{e:#}");
                    if let Ok(mut s) = startup.lock() {
                        *s = Some(e);
                    }
                    Err(text.into())
                }
            }
        }),
    );
    if let Some(e) = startup_error.lock().ok().and_then(|mut s| s.take()) {
        return Err(e);
    }
    if let Err(e) = run {
        let text = e.to_string();
        if text.contains("adapter") || text.contains("Adapter") {
            anyhow::bail!("{text}; {}", app::NO_ADAPTER_HINT);
        }
        anyhow::bail!("the window could not run: {text}");
    }
    match (outcome.lock().ok().and_then(|mut o| o.take()), shot_path) {
        (Some(result), _) => result,
        (None, Some(path)) => anyhow::bail!(
            "--screenshot {}: the window closed before the screenshot was taken",
            path.display()
        ),
        (None, None) => Ok(()),
    }
}

fn parse_start(s: &str) -> Result<String, String> {
    match s {
        "single" | "bracket" => Ok(s.to_owned()),
        _ => Err("expected single or bracket".to_owned()),
    }
}
