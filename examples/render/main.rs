//! `render`: a headless render of a relief-mapped plane, sphere, teapot or glTF mesh with one
//! of the methods of depthrelief, on the GPU (wgpu; lavapipe where there is no GPU) or on the
//! CPU reference, writing the shaded image, a heatmap of height fetches, the per-pixel ray
//! record (AOV), the traced height field and a JSON of the figures.
//!
//! ```text
//! cargo run --release --example render                      # GPU, default scene
//! cargo run --release --example render -- --cpu             # CPU reference, same scene
//! cargo run --release --example render -- --compare relief,depthmap --frames 30
//! ```
//!
//! Where no GPU adapter is found, the main job says so, names the package that brings lavapipe
//! (`mesa-vulkan-drivers`) and renders the analytic scenes on the CPU instead.
//!
//! With `--bake FILE` the depth maps come from a file the `bake` example wrote, refused unless
//! it was baked for this very height map and depth scale.
//!
//! See `examples/render/README.md` for the flags and the outputs. Everything is computed
//! before anything is written, and every file is written atomically, so a failed run leaves no
//! partial output. Pixels are traced in parallel (rayon), each from its own ray alone, so the
//! images and the AOV are byte-identical whatever the thread count (`stats.json` differs only
//! in its timings).

#[path = "../common/args.rs"]
mod args;
mod gpu;
mod legend;

use std::io::Cursor;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use args::{
    default_oversample, parse_bits, parse_depth_scale, parse_dirs, parse_height, parse_pair, Dirs,
    HeightSource,
};
use clap::{CommandFactory, Parser, ValueEnum};
use depthrelief::bake::ao::{AoMethod, AoParams, AoTracer, BakedAo};
use depthrelief::bake::baked::{
    BakedFileError, ConeGenerator, ConeKind, ConeMap, MinPyramid, SafeStarts,
};
use depthrelief::bake::{
    atomic::write_bytes_atomic,
    curved,
    format::{self, FormatError},
    heatmap,
    methods::{
        ConeParams, DepthMapExactParams, DepthMapParams, MaxMipParams, Method, PomParams,
        Precomputed, ReliefParams, StartFilter, Trace, Tracer,
    },
    metrics,
    record::{RayRecord, SIMD_GROUP_32, SIMD_GROUP_8},
    scene::{self, PixelRay, SceneKind, SceneParams},
    shade,
    shadow::{light_slope, ShadowMethod, ShadowParams, ShadowTracer},
    Bake, BakeError, BitDepth, DepthMapSet, HeightField,
};
use image::{DynamicImage, ImageBuffer, ImageFormat, Luma, Rgb, RgbImage};
use rayon::prelude::*;
use serde::Serialize;

/// Largest image side accepted by `--size`.
const MAX_SIDE: u32 = 8192;
/// Relief pixels (an even subsample) whose AO is checked against the exact reference.
const AO_ERR_PIXELS: usize = 4096;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum MethodArg {
    /// Relief mapping: linear then binary search (Policarpo et al. 2005).
    Relief,
    /// Parallax occlusion mapping as Bevy ships it.
    Pom,
    /// The paper's method: depth-map start, then linear and binary search.
    Depthmap,
    /// Ours beyond the paper: a safe start per direction cell and entry block (baked like the
    /// depth maps: --dirs, --maps, --bits), then the min-pyramid walk with the exact leaf solve:
    /// exact, fewer fetches than maxmip.
    DepthmapExact,
    /// Maximum-mipmap tracing (Tevs et al. 2008) through the min pyramid, with the exact leaf
    /// solve: exact.
    Maxmip,
    /// Cone step mapping (Dummer 2006) over conservative cones, with the robust minimum step of
    /// Bán et al. 2024 (--no-min-step: Dummer's), then binary search.
    Cone,
    /// Relaxed cone stepping (Policarpo & Oliveira 2007), then binary search.
    RelaxedCone,
    /// The exact ground-truth intersector (CPU only: renders on the CPU reference).
    Exact,
}

/// `--shadows`: the relief's self-shadows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum ShadowArg {
    /// No shadows.
    Off,
    /// The paper's depth-map shadow test (depth-map start on the light ray, march to the hit).
    Depthmap,
    /// Relief mapping's shadow march from the light ray's entry (Policarpo et al.).
    Relief,
    /// Ours: the light ray's safe start, then the exact pyramid walk to the hit (the exact
    /// test's verdicts, on the GPU).
    DepthmapExact,
    /// The exact shadow test (CPU only: renders on the CPU reference).
    Exact,
}

impl ShadowArg {
    fn method(self) -> Option<ShadowMethod> {
        match self {
            ShadowArg::Off => None,
            ShadowArg::Depthmap => Some(ShadowMethod::DepthMap),
            ShadowArg::Relief => Some(ShadowMethod::Relief),
            ShadowArg::DepthmapExact => Some(ShadowMethod::DepthMapExact),
            ShadowArg::Exact => Some(ShadowMethod::Exact),
        }
    }
}

/// `--ao`: ambient occlusion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum AoArg {
    /// No ambient occlusion.
    Off,
    /// At run time from a subset of the baked directions (--ao-rings, --ao-stride).
    Runtime,
    /// From the AO texture baked from the depth maps (one fetch per pixel).
    Baked,
    /// The exact reference, many exact rays per pixel (CPU only: renders on the CPU reference;
    /// slow).
    Exact,
}

impl AoArg {
    fn method(self) -> Option<AoMethod> {
        match self {
            AoArg::Off => None,
            AoArg::Runtime => Some(AoMethod::Runtime),
            AoArg::Baked => Some(AoMethod::Baked),
            AoArg::Exact => Some(AoMethod::Exact),
        }
    }
}

/// `--scene`: an analytic scene (CPU and GPU) or a mesh (GPU only).
#[derive(Clone, Debug, PartialEq)]
enum SceneChoice {
    /// The plane y = 0, camera looking at the origin.
    Plane,
    /// The unit sphere, whole in frame, orbit camera.
    Sphere,
    /// The Utah teapot (Newell's patches), orbit camera.
    Teapot,
    /// A glTF file, orbit camera around its bounds.
    Gltf(PathBuf),
}

impl SceneChoice {
    /// The analytic scene, if this is one.
    fn analytic(&self) -> Option<SceneKind> {
        match self {
            SceneChoice::Plane => Some(SceneKind::Plane),
            SceneChoice::Sphere => Some(SceneKind::Sphere),
            _ => None,
        }
    }

    fn name(&self) -> String {
        match self {
            SceneChoice::Plane => "plane".into(),
            SceneChoice::Sphere => "sphere".into(),
            SceneChoice::Teapot => "teapot".into(),
            SceneChoice::Gltf(p) => p.display().to_string(),
        }
    }

    /// Default `--view` and the THETA range.
    fn default_view(&self) -> (f32, f32) {
        self.analytic().map_or((30.0, 20.0), |k| k.default_view())
    }

    fn theta_range(&self) -> (f32, f32) {
        self.analytic().map_or((-89.0, 89.0), |k| k.theta_range())
    }
}

fn parse_scene(s: &str) -> Result<SceneChoice, String> {
    match s {
        "plane" => Ok(SceneChoice::Plane),
        "sphere" => Ok(SceneChoice::Sphere),
        "teapot" => Ok(SceneChoice::Teapot),
        f if f.ends_with(".gltf") || f.ends_with(".glb") => Ok(SceneChoice::Gltf(PathBuf::from(f))),
        _ => Err("expected plane, sphere, teapot or a FILE.gltf / FILE.glb".to_owned()),
    }
}

/// The names `--method` and `--compare` take.
fn method_names() -> String {
    MethodArg::value_variants()
        .iter()
        .filter_map(|m| m.to_possible_value())
        .map(|v| v.get_name().to_owned())
        .collect::<Vec<_>>()
        .join(", ")
}

fn parse_compare(s: &str) -> Result<(MethodArg, MethodArg), String> {
    let (a, b) = parse_pair(s, ',', "A,B, e.g. relief,depthmap")?;
    let m = |x: &str| {
        MethodArg::from_str(x, true)
            .map_err(|_| format!("'{x}' is not a method ({})", method_names()))
    };
    Ok((m(a)?, m(b)?))
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Size {
    width: u32,
    height: u32,
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct View {
    azimuth: f32,
    theta: f32,
}

/// Headless relief-mapping render of a plane, sphere, teapot or glTF mesh, on the GPU
/// (default) or the CPU reference (--cpu).
///
/// Writes into --out: color.png (shaded, 8-bit sRGB), steps.png (heatmap of height fetches per
/// pixel, with its legend), aov.exr (the per-pixel ray record of docs/method.md §6),
/// height.png (the traced field, 16-bit grey, depth convention) and stats.json (parameters,
/// fetch counts, error against the exact intersector, timings). Nothing is written unless the
/// whole render succeeds; each file is written atomically.
#[derive(Debug, Parser)]
#[command(name = "render", version)]
struct Args {
    /// Render on the CPU reference (analytic plane and sphere only) instead of the GPU.
    #[arg(long)]
    cpu: bool,

    /// GPU: timed frames after one warm-up frame (stats.json: gpu_ms_median, _min, _max).
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=10000))]
    frames: u32,

    /// GPU: render methods A and B alternately, frame by frame (--frames each), and write
    /// compare.json (a, b, a_ms_median, b_ms_median, ratio_a_over_b, each method's mean fetches
    /// and wrong-surface share) instead of the pictures.
    #[arg(long, value_name = "A,B", value_parser = parse_compare, conflicts_with = "cpu")]
    compare: Option<(MethodArg, MethodArg)>,

    /// Relief method.
    #[arg(long, value_enum, default_value_t = MethodArg::Depthmap)]
    method: MethodArg,

    /// GPU, every method: curved silhouettes (with --method exact: the displaced-sphere ground
    /// truth itself, on the CPU, sphere only). The ray bends with the mesh's per-vertex curvature
    /// (exact on the sphere, estimated on the teapot and glTF meshes) and pixels whose ray
    /// leaves the relief's shell are not drawn. On the sphere, stats.json gets the silhouette
    /// figures against the displaced-sphere ground truth.
    #[arg(long, conflicts_with = "cpu")]
    silhouettes: bool,

    /// Height map: a PNG (8/16-bit) or OpenEXR file, or `builtin:NAME` (pyramids, bricks,
    /// bumps, thin-walls, spikes, terraces; 256 x 256).
    #[arg(long, value_name = "FILE|builtin:NAME", default_value = "builtin:pyramids", value_parser = parse_height)]
    height: HeightSource,

    /// Read the height map file as depth (white = deep) instead of height (white = high).
    /// Built-ins are depth already and ignore it.
    #[arg(long)]
    depth_input: bool,

    /// Scene: plane, sphere, teapot (GPU) or FILE.gltf / FILE.glb (GPU).
    #[arg(long, value_name = "plane|sphere|teapot|FILE.gltf", default_value = "sphere", value_parser = parse_scene)]
    scene: SceneChoice,

    /// View angles in degrees: azimuth and polar angle from the normal (plane, 0..=88, default
    /// 0,45) or latitude (sphere, -90..=90, default 0,0; teapot and glTF: orbit latitude,
    /// default 30,20).
    #[arg(long, value_name = "AZ,THETA", value_parser = parse_view, allow_hyphen_values = true)]
    view: Option<View>,

    /// Image size in pixels, each side 1..=8192.
    #[arg(long, value_name = "WxH", default_value = "512x512", value_parser = parse_size)]
    size: Size,

    /// Relief depth in uv units (> 0).
    #[arg(long, value_name = "S", default_value = "0.1", value_parser = parse_depth_scale, allow_negative_numbers = true)]
    depth_scale: f32,

    /// Linear search steps over the full depth (relief, depthmap).
    #[arg(long, value_name = "N", default_value_t = 32, value_parser = clap::value_parser!(u32).range(1..=4096))]
    linear: u32,

    /// Binary search steps (relief, depthmap).
    #[arg(long, value_name = "N", default_value_t = 6, value_parser = clap::value_parser!(u32).range(0..=32))]
    binary: u32,

    /// Parallax occlusion mapping: layers at grazing incidence.
    #[arg(long, value_name = "N", default_value_t = 16, value_parser = clap::value_parser!(u32).range(1..=4096))]
    layers: u32,

    /// Maximum-mipmap tracing and depthmap-exact: the most iterations (fetches) per ray; a ray
    /// that reaches it stops where it is (in front of the true hit).
    #[arg(long, value_name = "N", default_value_t = 4096, value_parser = clap::value_parser!(u32).range(1..=65536))]
    max_iterations: u32,

    /// Cone methods: cone steps (each one fetch of the cone texture) before the binary search
    /// (--binary halvings).
    #[arg(long, value_name = "N", default_value_t = 15, value_parser = clap::value_parser!(u32).range(1..=4096))]
    cone_steps: u32,

    /// Cone methods: without Bán et al.'s minimum step to the next cell border (Dummer's and
    /// Policarpo's stepping).
    #[arg(long)]
    no_min_step: bool,

    /// Relaxed cones: `exact` (Bán et al.'s definition, the default) or `original` (Policarpo &
    /// Oliveira's generator, for comparison).
    #[arg(long, value_name = "exact|original", default_value = "exact", value_parser = parse_cone_generator)]
    cone_generator: ConeGenerator,

    /// Depth-map sampling directions: azimuth x polar bins.
    #[arg(long, value_name = "AxP", default_value = "32x16", value_parser = parse_dirs)]
    dirs: Dirs,

    /// Depth-map resolution R (R x R per direction). The bake runs at R * 2^k, the largest such
    /// size not above max(512, R), unless --oversample says otherwise.
    #[arg(long, value_name = "R", default_value_t = 32, value_parser = clap::value_parser!(u32).range(1..=4096))]
    maps: u32,

    /// Oversampled bake resolution: R times a power of two, at most 8192 (default: see --maps).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=8192))]
    oversample: Option<u32>,

    /// Depth-map method: march forward on relief mapping's own sample grid instead of from the
    /// projected start (the paper): never a wrong surface where relief is right while the start
    /// is in front, for half a fetch more per pixel.
    #[arg(long)]
    grid_aligned: bool,

    /// Depth-map method: where the start comes from: `single`, the one selected direction
    /// (the paper), or `bracket`, the shallowest start over the four directions around the
    /// view (4 depth-map fetches). `--start bracket --grid-aligned` is the conservative
    /// variant: never worse than relief at equal steps (tests/stability.rs).
    #[arg(long, value_name = "single|bracket", default_value = "single", value_parser = parse_start)]
    start: StartFilter,

    /// Bits per stored depth-map texel.
    #[arg(long, value_name = "8|16", default_value = "8", value_parser = parse_bits)]
    bits: BitDepth,

    /// Use the depth maps saved in FILE by the `bake` example instead of baking (--method
    /// depthmap only). The file must have been baked for this height map (and --depth-input)
    /// and this --depth-scale; its directions, resolution, oversample and bits are used, so
    /// --dirs, --maps, --oversample and --bits may not be given with it.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["dirs", "maps", "oversample", "bits"])]
    bake: Option<PathBuf>,

    /// Use the min pyramid (maxmip) or cone map (cone, relaxed-cone) saved in FILE by
    /// `bake --data pyramid|cones|relaxed-cones` instead of building it; it must have been built
    /// for this height map and addressing.
    #[arg(long, value_name = "FILE.drbk")]
    baked: Option<PathBuf>,

    /// The relief's self-shadows: the paper's depth-map test, relief mapping's march, the exact
    /// test (CPU only), or off.
    #[arg(long, value_enum, default_value_t = ShadowArg::Off)]
    shadows: ShadowArg,

    /// Ambient occlusion: at run time from a subset of the baked directions, from the texture
    /// baked from the depth maps, the exact reference (CPU only, slow), or off.
    #[arg(long, value_enum, default_value_t = AoArg::Off)]
    ao: AoArg,

    /// The directional light: azimuth around +Y from +X toward +Z (on the plane, from +u
    /// toward +v) and polar angle THETA from +Y (the plane's normal), degrees, 0..=90.
    #[arg(long, value_name = "AZ,THETA", default_value = "45,40", value_parser = parse_light, allow_hyphen_values = true)]
    light: View,

    /// Linear steps over the full depth of the shadow marches (both tests use the same step).
    #[arg(long, value_name = "N", default_value_t = depthrelief::bake::shadow::DEFAULT_SHADOW_LINEAR, value_parser = clap::value_parser!(u32).range(1..=4096))]
    shadow_linear: u32,

    /// Run-time AO: bands of equal cosine weight (each on one baked polar ring).
    #[arg(long, value_name = "N", default_value_t = depthrelief::bake::ao::DEFAULT_AO_RINGS, value_parser = clap::value_parser!(u32).range(1..=64))]
    ao_rings: u32,

    /// Run-time AO: every N-th baked azimuth (N divides the azimuth count of --dirs).
    #[arg(long, value_name = "N", default_value_t = depthrelief::bake::ao::DEFAULT_AO_AZIMUTH_STRIDE, value_parser = clap::value_parser!(u32).range(1..=65536))]
    ao_stride: u32,

    /// Output folder (created if missing).
    #[arg(long, value_name = "DIR", default_value = "out")]
    out: PathBuf,
}

fn parse_cone_generator(s: &str) -> Result<ConeGenerator, String> {
    ConeGenerator::from_name(s).ok_or_else(|| "expected exact or original".to_owned())
}

fn parse_start(s: &str) -> Result<StartFilter, String> {
    match s {
        "single" => Ok(StartFilter::Single),
        "bracket" => Ok(StartFilter::Bracket),
        _ => Err("expected single or bracket".to_owned()),
    }
}

fn parse_size(s: &str) -> Result<Size, String> {
    let (w, h) = parse_pair(&s.to_ascii_lowercase(), 'x', "WxH, e.g. 512x512")
        .map(|(a, b)| (a.to_owned(), b.to_owned()))?;
    let side = |t: &str| -> Result<u32, String> {
        let v: u32 = t
            .parse()
            .map_err(|_| format!("'{t}' is not a whole number"))?;
        if !(1..=MAX_SIDE).contains(&v) {
            return Err(format!("each side must be 1..={MAX_SIDE}, got {v}"));
        }
        Ok(v)
    };
    Ok(Size {
        width: side(&w)?,
        height: side(&h)?,
    })
}

fn parse_view(s: &str) -> Result<View, String> {
    let (a, t) = parse_pair(s, ',', "AZ,THETA in degrees, e.g. 0,45")?;
    let angle = |x: &str| -> Result<f32, String> {
        let v: f32 = x.parse().map_err(|_| format!("'{x}' is not a number"))?;
        if !v.is_finite() {
            return Err(format!("'{x}' is not finite"));
        }
        Ok(v)
    };
    Ok(View {
        azimuth: angle(a)?,
        theta: angle(t)?,
    })
}

fn parse_light(s: &str) -> Result<View, String> {
    let v = parse_view(s)?;
    if !(0.0..=90.0).contains(&v.theta) {
        return Err(format!("THETA must lie in 0..=90, got {}", v.theta));
    }
    Ok(v)
}

/// The figures written to `stats.json`.
#[derive(Debug, Serialize)]
struct Stats {
    method: &'static str,
    renderer: &'static str,
    depth_scale: f32,
    linear: u32,
    binary: u32,
    layers: u32,
    grid_aligned: bool,
    start: &'static str,
    dirs: String,
    maps: u32,
    oversample: u32,
    bits: u32,
    scene: String,
    view: [f32; 2],
    size: [u32; 2],
    height: String,
    height_size: [u32; 2],
    pixels: usize,
    relief_pixels: usize,
    mean_height_fetches: f64,
    max_height_fetches: u32,
    mean_depthmap_fetches: f64,
    /// Mean fetches (height + depth-map) per relief pixel when each pays for the slowest lane
    /// of its SIMD group, 4 x 2 pixels (lavapipe's 8 lanes) and 8 x 4 (a 32-lane warp):
    /// `RayRecord::group_fetches`.
    simd8_fetches: f64,
    simd32_fetches: f64,
    depthmap_bytes: usize,
    bake_ms: f64,
    /// GPU bytes of the method's own baked data beside the height map: the depth maps
    /// (depthmap), the min pyramid (maxmip), the cone texture (cone, relaxed-cone); 0 for the
    /// others.
    method_data_bytes: usize,
    /// Build time of that data, ms (the depth maps' bake, the pyramid, the cone map).
    method_data_ms: f64,
    /// The cone methods' steps, minimum step and (relaxed) generator.
    #[serde(skip_serializing_if = "Option::is_none")]
    cone_steps: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    cone_min_step: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    cone_generator: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    max_iterations: Option<u32>,
    bake_file: Option<String>,
    mean_err_texels: f64,
    p99_err_texels: f64,
    wrong_surface_share: f64,
    /// What the error figures are measured against: `exact` (the flat exact intersector) or,
    /// with `--silhouettes` on the sphere, `displaced-sphere` (the ground truth of
    /// `depthrelief_bake::curved`, on the pixels both cover).
    error_reference: &'static str,
    /// Curved silhouettes on (`--silhouettes`).
    silhouettes: bool,
    /// With `--silhouettes` on the sphere: the pixels the relief covers, the ground truth's,
    /// the pixels within 8 pixels of the truth's outline and the share of those whose coverage
    /// differs from the truth's.
    #[serde(skip_serializing_if = "Option::is_none")]
    covered_pixels: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    truth_covered_pixels: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    silhouette_band_pixels: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    silhouette_band_disagree_share: Option<f64>,
    wall_ms: f64,
    shadows: &'static str,
    ao: &'static str,
    light: [f32; 2],
    /// Relief pixels' mean shadow-ray fetches (height and depth-map; 0 where the light is
    /// below the horizon), apart from the view ray's.
    #[serde(skip_serializing_if = "Option::is_none")]
    mean_shadow_fetches: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    shadow_linear: Option<u32>,
    /// Relief pixels with a shadow ray (the light above the horizon): `lit_wrong_share`'s base.
    #[serde(skip_serializing_if = "Option::is_none")]
    shadow_tested_pixels: Option<usize>,
    /// Share of `shadow_tested_pixels` whose lit/shadow verdict differs from the exact test's,
    /// recomputed from aov.exr's channels.
    #[serde(skip_serializing_if = "Option::is_none")]
    lit_wrong_share: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    lit_missed_shadow_share: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    lit_share: Option<f64>,
    /// Relief pixels' mean AO fetches (depth-map and height fetches at run time, 1 baked).
    #[serde(skip_serializing_if = "Option::is_none")]
    mean_ao_fetches: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ao_subset: Option<String>,
    /// Mean |ao - exact ao| over `ao_err_pixels` relief pixels (an even subsample), 256 exact
    /// rays each.
    #[serde(skip_serializing_if = "Option::is_none")]
    ao_mean_abs_err: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ao_err_pixels: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    mean_ao: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    ao_bake_ms: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    adapter: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    backend: Option<String>,
    /// `timestamp` (GPU timestamp queries around the render pass) or `wall` (submit to idle).
    #[serde(skip_serializing_if = "Option::is_none")]
    timing: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    frames: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    gpu_ms_median: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    gpu_ms_min: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    gpu_ms_max: Option<f64>,
}

/// Everything a run writes, computed before anything is written.
struct Outputs {
    color: Vec<u8>,
    steps: Vec<u8>,
    record: RayRecord,
    height: Vec<u8>,
    stats: Stats,
}

fn main() -> Result<()> {
    let args = Args::parse();
    let (az, theta) = args
        .view
        .map_or_else(|| args.scene.default_view(), |v| (v.azimuth, v.theta));
    let (lo, hi) = args.scene.theta_range();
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
    let light_needs_maps =
        args.shadows == ShadowArg::Depthmap || matches!(args.ao, AoArg::Runtime | AoArg::Baked);
    let methods_needing_maps =
        light_needs_maps || run_methods(&args).contains(&MethodArg::Depthmap);
    if args.bake.is_some() && !methods_needing_maps {
        Args::command()
            .error(
                clap::error::ErrorKind::ArgumentConflict,
                "--bake is only used by --method depthmap, --shadows depthmap and --ao runtime|baked",
            )
            .exit();
    }
    if args.silhouettes && (args.shadows != ShadowArg::Off || args.ao != AoArg::Off) {
        Args::command()
            .error(
                clap::error::ErrorKind::ArgumentConflict,
                "--silhouettes with --shadows or --ao is not built yet (the light rays would start at the flat ray's depth, not the curved hit's)",
            )
            .exit();
    }
    if args.silhouettes
        && args.method == MethodArg::Exact
        && (args.scene.analytic() != Some(SceneKind::Sphere)
            || args.shadows != ShadowArg::Off
            || args.ao != AoArg::Off)
    {
        Args::command()
            .error(
                clap::error::ErrorKind::ArgumentConflict,
                "--method exact --silhouettes renders the displaced-sphere ground truth: the sphere scene only, without --shadows or --ao",
            )
            .exit();
    }
    if args.cpu && args.scene.analytic().is_none() {
        Args::command()
            .error(
                clap::error::ErrorKind::ArgumentConflict,
                format!(
                    "--cpu renders the analytic plane and sphere only, not {}",
                    args.scene.name()
                ),
            )
            .exit();
    }
    if let Some((a, b)) = args.compare {
        if a == MethodArg::Exact || b == MethodArg::Exact {
            Args::command()
                .error(
                    clap::error::ErrorKind::ArgumentConflict,
                    "--compare: exact is the CPU ground truth, not a GPU method",
                )
                .exit();
        }
    }
    if args.compare.is_some() && (args.shadows == ShadowArg::Exact || args.ao == AoArg::Exact) {
        Args::command()
            .error(
                clap::error::ErrorKind::ArgumentConflict,
                "--compare: --shadows exact and --ao exact are CPU ground truth, not GPU modes",
            )
            .exit();
    }
    // The exact references are CPU only: `--shadows exact` and `--ao exact` render on the CPU
    // reference, like `--method exact`.
    let light_exact = args.shadows == ShadowArg::Exact || args.ao == AoArg::Exact;
    if light_exact && args.compare.is_none() && !args.cpu && args.scene.analytic().is_none() {
        Args::command()
            .error(
                clap::error::ErrorKind::ArgumentConflict,
                format!(
                    "--shadows exact and --ao exact are the CPU ground truth: they render the analytic plane and sphere only, not {}",
                    args.scene.name()
                ),
            )
            .exit();
    }
    if light_exact && args.compare.is_none() && !args.cpu && args.method != MethodArg::Exact {
        eprintln!(
            "note: --shadows exact / --ao exact are the CPU ground truth; rendering on the CPU reference"
        );
    }
    if args.ao == AoArg::Runtime && !args.dirs.azimuth.is_multiple_of(args.ao_stride) {
        Args::command()
            .error(
                clap::error::ErrorKind::ValueValidation,
                format!(
                    "--ao-stride {} must divide the azimuth count {} of --dirs",
                    args.ao_stride, args.dirs.azimuth
                ),
            )
            .exit();
    }
    // The exact intersector is CPU only: `--method exact` renders on the CPU reference.
    let exact_on_cpu =
        (args.method == MethodArg::Exact || light_exact) && args.compare.is_none() && !args.cpu;
    if exact_on_cpu && args.scene.analytic().is_none() {
        Args::command()
            .error(
                clap::error::ErrorKind::ArgumentConflict,
                format!(
                    "--method exact is the CPU ground truth: it renders the analytic plane and sphere only, not {}",
                    args.scene.name()
                ),
            )
            .exit();
    }
    if exact_on_cpu {
        eprintln!("note: --method exact is the CPU ground truth; rendering on the CPU reference");
    }
    let bake = bake_of(&args);
    if methods_needing_maps && args.bake.is_none() {
        bake.validate()
            .context("depth maps (--dirs, --maps, --oversample)")?;
    }
    let view = (az, theta);
    if args.out.exists() && !args.out.is_dir() {
        anyhow::bail!("--out {}: not a folder", args.out.display());
    }

    let ctx = if args.cpu || exact_on_cpu {
        None
    } else {
        match depthrelief::render::GpuContext::new_headless() {
            Ok(ctx) => Some(ctx),
            Err(e @ depthrelief::render::GpuError::NoAdapter) => {
                if args.compare.is_some() {
                    return Err(e).context("--compare needs a GPU adapter");
                }
                let Some(_) = args.scene.analytic() else {
                    return Err(e).context(format!("--scene {}", args.scene.name()));
                };
                eprintln!("warning: {e}");
                eprintln!("warning: rendering on the CPU reference instead");
                None
            }
            Err(e) => return Err(e).context("GPU"),
        }
    };

    if let Some((a, b)) = args.compare {
        let ctx = ctx.context("--compare needs a GPU adapter")?;
        let prepared = prepare(&args, methods_needing_maps, &bake)?;
        let report = gpu::compare(
            &args,
            &ctx,
            view,
            &prepared,
            method_of(&args, a),
            method_of(&args, b),
        )?;
        std::fs::create_dir_all(&args.out)
            .with_context(|| format!("--out {}", args.out.display()))?;
        let mut json = serde_json::to_vec_pretty(&report).context("encoding compare.json")?;
        json.push(b'\n');
        let p = args.out.join("compare.json");
        write_bytes_atomic(&p, &json).with_context(|| format!("writing {}", p.display()))?;
        let band = |share: Option<f64>| {
            share.map_or(String::new(), |d| format!(" (band {:.2} %)", 100.0 * d))
        };
        println!(
            "compare on {} ({}): {} {:.3} ms{}, {} {:.3} ms{}, ratio {:.3} -> {}",
            report.adapter,
            report.timing,
            report.a,
            report.a_ms_median,
            band(report.a_silhouette_band_disagree_share),
            report.b,
            report.b_ms_median,
            band(report.b_silhouette_band_disagree_share),
            report.ratio_a_over_b,
            p.display()
        );
        return Ok(());
    }

    let prepared = prepare(&args, methods_needing_maps, &bake)?;
    let out = match (&ctx, args.scene.analytic()) {
        (Some(ctx), _) => gpu::render(&args, ctx, view, &prepared)?,
        (None, Some(kind)) => render_cpu(&args, kind, view, &prepared)?,
        (None, None) => unreachable!("checked above"),
    };
    write_outputs(&args.out, &out)?;

    let s = &out.stats;
    println!(
        "render: {} on {} {}x{} ({}): {:.2} height fetches/px, wrong surface {:.2} % (against the {}){}, {} {:.1} ms -> {}",
        s.method,
        s.scene,
        s.size[0],
        s.size[1],
        s.adapter.as_deref().unwrap_or("CPU"),
        s.mean_height_fetches,
        100.0 * s.wrong_surface_share,
        if s.error_reference == "exact" { "flat exact hit" } else { "displaced sphere" },
        s.silhouette_band_disagree_share.map_or(String::new(), |d| format!(
            ", silhouette band {:.2} % disagree",
            100.0 * d
        )),
        if s.gpu_ms_median.is_some() { "GPU frame" } else { "trace" },
        s.gpu_ms_median.unwrap_or(s.wall_ms),
        args.out.display()
    );
    Ok(())
}

/// The bake the flags describe.
fn bake_of(args: &Args) -> Bake {
    let oversample = args
        .oversample
        .unwrap_or_else(|| default_oversample(args.maps));
    Bake::new(args.depth_scale)
        .directions(args.dirs.azimuth, args.dirs.polar)
        .resolution(args.maps)
        .oversample(oversample)
        .bits(args.bits)
}

/// What every renderer starts from: the height field and, where needed, its depth maps.
struct Prepared {
    field: HeightField,
    maps: Option<DepthMapSet>,
    bake_ms: f64,
    oversample: u32,
    /// The min pyramid of the cells (`--method maxmip`, `depthmap-exact`; built for every run,
    /// a few ms).
    pyramid: MinPyramid,
    /// The safe starts (`--method depthmap-exact`) with their bake time, ms.
    starts: Option<(SafeStarts, f64)>,
    /// Its build time, ms.
    pyramid_ms: f64,
    /// The cone maps the methods of the run read (one per kind), with their build time, ms.
    cones: Vec<(ConeMap, f64)>,
    /// The baked AO texture (`--ao baked`).
    baked_ao: Option<BakedAo>,
    ao_bake_ms: f64,
}

impl Prepared {
    /// The baked data, for a [`Tracer`].
    fn precomputed(&self, method: &Method) -> Precomputed<'_> {
        Precomputed {
            maps: self.maps.as_ref(),
            pyramid: Some(&self.pyramid),
            starts: self.starts.as_ref().map(|s| &s.0),
            cones: self.cone_map(method).map(|c| &c.0),
        }
    }

    /// The cone map `method` reads, with its build time.
    fn cone_map(&self, method: &Method) -> Option<&(ConeMap, f64)> {
        let kind = method.cone_kind()?;
        self.cones.iter().find(|c| c.0.kind() == kind)
    }
}

/// The methods of the run: `--method`, or both of `--compare`.
fn run_methods(args: &Args) -> Vec<MethodArg> {
    match args.compare {
        Some((a, b)) => vec![a, b],
        None => vec![args.method],
    }
}

/// The kinds of cone map the run's methods read (`--method`, or both of `--compare`).
fn cone_kinds(args: &Args) -> Vec<ConeKind> {
    let mut kinds = Vec::new();
    for m in run_methods(args) {
        if let Some(k) = method_of(args, m).cone_kind() {
            if !kinds.contains(&k) {
                kinds.push(k);
            }
        }
    }
    kinds
}

fn prepare(args: &Args, needs_maps: bool, bake: &Bake) -> Result<Prepared> {
    let oversample = args
        .oversample
        .unwrap_or_else(|| default_oversample(args.maps));
    let field = args.height.load(args.depth_input)?;
    let mut bake_ms = 0.0;
    let maps: Option<DepthMapSet> = if let (true, Some(path)) = (needs_maps, &args.bake) {
        let set = load_bake(path, &field, args.depth_scale)?;
        eprintln!(
            "using the depth maps of {}: {}x{} directions, {}² -> {}², {} bits",
            path.display(),
            set.directions.azimuth,
            set.directions.polar,
            set.oversample,
            set.resolution,
            set.bits.bits()
        );
        Some(set)
    } else if needs_maps {
        eprintln!(
            "baking {}x{} directions, {oversample}² -> {}², {} bits ...",
            args.dirs.azimuth,
            args.dirs.polar,
            args.maps,
            args.bits.bits()
        );
        let t = Instant::now();
        let set = bake
            .build(&field)
            .context("depth maps (--dirs, --maps, --oversample)")?;
        bake_ms = t.elapsed().as_secs_f64() * 1e3;
        Some(set)
    } else {
        None
    };
    let mut ao_bake_ms = 0.0;
    let baked_ao = match (&maps, args.ao) {
        (Some(set), AoArg::Baked) => {
            eprintln!(
                "baking the AO texture ({}x{} texels, every baked direction) ...",
                field.width(),
                field.height()
            );
            let t = Instant::now();
            let ao = BakedAo::from_maps(&field, set, &ao_params(args)).context("--ao baked")?;
            ao_bake_ms = t.elapsed().as_secs_f64() * 1e3;
            Some(ao)
        }
        _ => None,
    };
    let t = Instant::now();
    let mut loaded_pyramid = None;
    let mut loaded_cones = None;
    if let Some(path) = &args.baked {
        match ConeMap::load_for(path, &field) {
            Ok(c) => loaded_cones = Some(c),
            Err(BakedFileError::WrongKind { .. }) => {
                loaded_pyramid = Some(
                    MinPyramid::load_for(path, &field)
                        .with_context(|| format!("--baked {}", path.display()))?,
                );
            }
            Err(e) => return Err(e).with_context(|| format!("--baked {}", path.display())),
        }
    }
    let pyramid = match loaded_pyramid {
        Some(p) => p,
        None => MinPyramid::build(&field),
    };
    let pyramid_ms = t.elapsed().as_secs_f64() * 1e3;
    let starts = if run_methods(args).contains(&MethodArg::DepthmapExact)
        || args.shadows == ShadowArg::DepthmapExact
    {
        eprintln!(
            "baking the safe starts: {}x{} direction cells, {}² blocks, {} bits ...",
            args.dirs.azimuth,
            args.dirs.polar,
            args.maps,
            args.bits.bits()
        );
        let t = Instant::now();
        let s = SafeStarts::build(
            &field,
            args.depth_scale,
            depthrelief::bake::Directions::new(args.dirs.azimuth, args.dirs.polar),
            args.maps,
            args.bits,
        )
        .context("safe starts (--dirs, --maps, --bits)")?;
        Some((s, t.elapsed().as_secs_f64() * 1e3))
    } else {
        None
    };
    let mut cones = Vec::new();
    for kind in cone_kinds(args) {
        if let Some(c) = loaded_cones.take_if(|c| c.kind() == kind) {
            eprintln!(
                "using the {} cone map of {}",
                kind.name(),
                args.baked
                    .as_ref()
                    .map_or(String::new(), |p| p.display().to_string())
            );
            cones.push((c, 0.0));
            continue;
        }
        let generator = match kind {
            ConeKind::Conservative => ConeGenerator::Exact,
            ConeKind::Relaxed => args.cone_generator,
        };
        eprintln!(
            "building the {} cone map ({} generator, {}x{} texels) ...",
            kind.name(),
            generator.name(),
            field.width(),
            field.height()
        );
        let t = Instant::now();
        let map = ConeMap::build(&field, kind, generator);
        cones.push((map, t.elapsed().as_secs_f64() * 1e3));
    }
    Ok(Prepared {
        field,
        maps,
        bake_ms,
        oversample,
        pyramid,
        pyramid_ms,
        starts,
        cones,
        baked_ao,
        ao_bake_ms,
    })
}

/// The AO parameters of the flags.
fn ao_params(args: &Args) -> AoParams {
    AoParams {
        rings: args.ao_rings,
        azimuth_stride: args.ao_stride,
        ..AoParams::default()
    }
}

/// The shadow parameters of the flags.
fn shadow_params(args: &Args) -> ShadowParams {
    ShadowParams {
        linear: args.shadow_linear,
        ..ShadowParams::default()
    }
}

/// The unit world direction toward the light of `--light AZ,THETA`.
fn light_world(args: &Args) -> glam::Vec3 {
    shade::light_direction(args.light.azimuth, 90.0 - args.light.theta)
}

/// The CPU shadow test and AO form of the flags.
fn light_tracers<'a>(
    args: &Args,
    prep: &'a Prepared,
) -> Result<(Option<ShadowTracer<'a>>, Option<AoTracer<'a>>)> {
    let shadow = args
        .shadows
        .method()
        .map(|m| {
            ShadowTracer::with_precomputed(
                &prep.field,
                args.depth_scale,
                m,
                shadow_params(args),
                Precomputed {
                    maps: prep.maps.as_ref(),
                    pyramid: Some(&prep.pyramid),
                    starts: prep.starts.as_ref().map(|s| &s.0),
                    cones: None,
                },
            )
        })
        .transpose()
        .context("--shadows")?;
    let ao = args
        .ao
        .method()
        .map(|m| {
            AoTracer::new(
                &prep.field,
                args.depth_scale,
                m,
                ao_params(args),
                prep.maps.as_ref(),
                prep.baked_ao.as_ref(),
            )
        })
        .transpose()
        .context("--ao")?;
    Ok((shadow, ao))
}

/// Reads the depth maps of `--bake FILE`, refusing a bake made for another height map, depth
/// scale or addressing mode, with a hint at what to change.
fn load_bake(path: &Path, field: &HeightField, depth_scale: f32) -> Result<DepthMapSet> {
    format::load_for(path, field, depth_scale).map_err(|e| {
        let hint = match &e {
            FormatError::Incompatible { source, .. } => match source {
                BakeError::HeightMismatch { .. } => {
                    ": not baked for this height map; bake it again (`--example bake`) with the \
                     same --height and --depth-input"
                        .to_owned()
                }
                BakeError::DepthScaleMismatch { baked, got } => format!(
                    ": baked for --depth-scale {baked}; render with that, or bake it again with \
                     --depth-scale {got}"
                ),
                BakeError::AddressingMismatch { baked, got } => format!(
                    ": baked with {baked} addressing, this render uses {got}; bake it again \
                     without --clamp"
                ),
                _ => String::new(),
            },
            _ => String::new(),
        };
        // The library error names the file and says what differs; one line of it is enough.
        anyhow::anyhow!("{e}").context(format!("--bake {}{hint}", path.display()))
    })
}

fn cone_params(args: &Args) -> ConeParams {
    ConeParams {
        max_steps: args.cone_steps,
        binary: args.binary,
        min_step: !args.no_min_step,
    }
}

fn method_of(args: &Args, method: MethodArg) -> Method {
    match method {
        MethodArg::Relief => Method::Relief(ReliefParams {
            linear: args.linear,
            binary: args.binary,
        }),
        MethodArg::Pom => Method::Pom(PomParams {
            max_layers: args.layers as f32,
        }),
        MethodArg::Depthmap => Method::DepthMap(DepthMapParams {
            linear: args.linear,
            binary: args.binary,
            grid_aligned: args.grid_aligned,
            start_filter: args.start,
            ..DepthMapParams::default()
        }),
        MethodArg::DepthmapExact => Method::DepthMapExact(DepthMapExactParams {
            max_iterations: args.max_iterations,
        }),
        MethodArg::Maxmip => Method::MaxMip(MaxMipParams {
            max_iterations: args.max_iterations,
        }),
        MethodArg::Cone => Method::Cone(cone_params(args)),
        MethodArg::RelaxedCone => Method::RelaxedCone(cone_params(args)),
        MethodArg::Exact => Method::Exact,
    }
}

/// What a renderer knows of its run, for `stats.json`.
struct RunInfo {
    renderer: &'static str,
    scene: String,
    view: (f32, f32),
    pixels: usize,
    wall_ms: f64,
    gpu: Option<GpuInfo>,
}

/// The GPU part of `stats.json`.
struct GpuInfo {
    adapter: String,
    backend: String,
    timing: &'static str,
    frames: u32,
    ms: Vec<f64>,
}

fn render_cpu(args: &Args, kind: SceneKind, view: (f32, f32), prep: &Prepared) -> Result<Outputs> {
    if args.silhouettes {
        return render_truth(args, view, prep);
    }
    let field = &prep.field;
    let method = method_of(args, args.method);
    let params = SceneParams::new(kind, args.size.width, args.size.height)
        .with_view(view.0, view.1)
        .with_depth_scale(args.depth_scale);
    let rays = scene::pixel_rays(&params).context("scene")?;
    let tracer =
        Tracer::with_precomputed(field, args.depth_scale, method, prep.precomputed(&method))?;

    // Trace: the timed part.
    let t = Instant::now();
    let traces: Vec<Option<Trace>> = rays
        .par_iter()
        .map(|p| p.as_ref().map(|p| tracer.trace(&p.ray)))
        .collect();
    let wall_ms = t.elapsed().as_secs_f64() * 1e3;

    // Shadows and AO at the hits (not timed: the exact references are slow).
    let light = light_world(args);
    let (shadow, ao) = light_tracers(args, prep)?;
    if args.ao == AoArg::Exact {
        eprintln!("note: --ao exact traces 256 exact rays per pixel; this takes a while");
    }
    let lights: Vec<Option<PixelLight>> = rays
        .par_iter()
        .zip(traces.par_iter())
        .enumerate()
        .map(|(i, (p, tr))| {
            let (p, tr) = (p.as_ref()?, tr.as_ref()?);
            let ls = light_slope(p.to_tangent(light), args.depth_scale);
            let s = shadow.as_ref().map(|t| t.test(&p.ray, tr.hit_d, ls));
            let a = ao
                .as_ref()
                .map(|t| t.eval(p.ray.uv_at(tr.hit_d), tr.hit_d, i as u64));
            Some(PixelLight {
                slope: ls,
                shadow: s,
                ao: a,
            })
        })
        .collect();

    // Ray record.
    let (w, h) = (args.size.width, args.size.height);
    let mut record = RayRecord::new(w, h);
    for (i, (p, tr)) in rays.iter().zip(&traces).enumerate() {
        if let (Some(p), Some(tr)) = (p, tr) {
            record.set(i, &p.ray, tr.hit_d, tr.height_fetches, tr.depthmap_fetches);
        }
    }
    add_light_channels(&mut record, &lights, shadow.is_some(), ao.is_some());

    // Shaded image.
    let ambient = if ao.is_some() {
        shade::AO_AMBIENT
    } else {
        shade::AMBIENT
    };
    let colours: Vec<[u8; 3]> = rays
        .par_iter()
        .zip(traces.par_iter())
        .zip(lights.par_iter())
        .map(|((p, tr), l)| match (p, tr, l) {
            (Some(p), Some(tr), Some(l)) => {
                let lit = l.shadow.map_or(1.0, |s| if s.lit { 1.0 } else { 0.0 });
                let a = l.ao.map_or(1.0, |a| a.ao);
                shade_pixel(field, args.depth_scale, light, p, tr, lit, a, ambient)
            }
            _ => shade::BACKGROUND_SRGB,
        })
        .collect();
    let color = RgbImage::from_fn(w, h, |x, y| Rgb(colours[(y * w + x) as usize]));
    let info = RunInfo {
        renderer: "cpu",
        scene: kind.name().to_owned(),
        view,
        pixels: params.pixels(),
        wall_ms,
        gpu: None,
    };
    outputs(args, prep, &method, record, color, info)
}

/// What the light does at one relief pixel on the CPU.
struct PixelLight {
    slope: Option<glam::Vec2>,
    shadow: Option<depthrelief::bake::shadow::ShadowTrace>,
    ao: Option<depthrelief::bake::ao::AoTrace>,
}

/// The optional channels of the record from the CPU's light at each pixel.
fn add_light_channels(
    record: &mut RayRecord,
    lights: &[Option<PixelLight>],
    shadows: bool,
    ao: bool,
) {
    let n = record.pixels();
    if shadows {
        let (mut su, mut sv, mut lit, mut f) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for (i, l) in lights.iter().enumerate() {
            if let Some(l) = l {
                let s = l.slope.unwrap_or(glam::Vec2::NAN);
                su[i] = s.x;
                sv[i] = s.y;
                let t = l.shadow.unwrap_or_default();
                lit[i] = if t.lit { 1.0 } else { 0.0 };
                f[i] = t.fetches() as f32;
            }
        }
        record.set_optional("light_slope_u", su);
        record.set_optional("light_slope_v", sv);
        record.set_optional("lit", lit);
        record.set_optional("shadow_fetches", f);
    }
    if ao {
        let (mut a, mut f) = (vec![0.0; n], vec![0.0; n]);
        for (i, l) in lights.iter().enumerate() {
            if let Some(t) = l.as_ref().and_then(|l| l.ao) {
                a[i] = t.ao;
                f[i] = t.fetches() as f32;
            }
        }
        record.set_optional("ao", a);
        record.set_optional("ao_fetches", f);
    }
}

/// Mean of an optional channel over the relief pixels of a record.
fn mean_channel(record: &RayRecord, name: &str) -> Option<f64> {
    let v = record.optional(name)?;
    let (sum, n) = (0..record.pixels())
        .filter(|&i| record.is_relief(i))
        .fold((0f64, 0u64), |(s, n), i| (s + f64::from(v[i]), n + 1));
    Some(if n == 0 { 0.0 } else { sum / n as f64 })
}

/// Mean of a per-pixel count over the relief pixels of a record.
fn mean_count(record: &RayRecord, counts: &[u32]) -> f64 {
    let (sum, n) = (0..record.pixels())
        .filter(|&i| record.is_relief(i))
        .fold((0u64, 0u64), |(s, n), i| (s + u64::from(counts[i]), n + 1));
    if n == 0 {
        0.0
    } else {
        sum as f64 / n as f64
    }
}

/// Median, min and max of frame times.
fn frame_stats(ms: &[f64]) -> (f64, f64, f64) {
    let mut v = ms.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    };
    (median, v[0], v[n - 1])
}

/// Everything a run writes, from its ray record and colour image.
fn outputs(
    args: &Args,
    prep: &Prepared,
    method: &Method,
    record: RayRecord,
    color: RgbImage,
    info: RunInfo,
) -> Result<Outputs> {
    let field = &prep.field;
    let maps = &prep.maps;
    let (w, h) = (record.width, record.height);
    let mask: Vec<bool> = (0..record.pixels()).map(|i| record.is_relief(i)).collect();
    let curved = if args.silhouettes && args.scene.analytic() == Some(SceneKind::Sphere) {
        let truth = curved_truth(args, info.view, field, w, h)?;
        Some(curved_figures(args, field, &truth, &record, &mask, method))
    } else {
        None
    };
    let errors = match &curved {
        Some(c) => c.errors,
        None => metrics::compare_to_exact(field, &record),
    };
    let relief_pixels = mask.iter().filter(|&&m| m).count();
    let max_height_fetches = (0..record.pixels())
        .filter(|&i| mask[i])
        .map(|i| record.height_fetches[i])
        .max()
        .unwrap_or(0);
    let scale_max = heatmap::nice_scale_max(max_height_fetches);
    let steps_map = heatmap::heatmap_image(&record.height_fetches, &mask, w, h, scale_max);
    let steps = legend::with_legend(
        &steps_map,
        scale_max,
        &["height fetches / pixel", "fetches / px", "fetches"],
    );
    let gpu_times = info.gpu.as_ref().map(|g| frame_stats(&g.ms));
    let shadow_stats =
        metrics::compare_shadows_to_exact(field, &record, shadow_params(args).tolerance);
    let ap = ao_params(args);
    let ao_stats = metrics::compare_ao_to_exact(
        field,
        &record,
        args.depth_scale,
        ap.tolerance,
        ap.exact_rays_per_side,
        AO_ERR_PIXELS,
    );
    let stats = Stats {
        method: method.name(),
        renderer: info.renderer,
        depth_scale: args.depth_scale,
        linear: args.linear,
        binary: args.binary,
        layers: args.layers,
        grid_aligned: args.grid_aligned,
        start: match args.start {
            StartFilter::Single => "single",
            StartFilter::Bracket => "bracket",
        },
        dirs: maps.as_ref().map_or_else(
            || format!("{}x{}", args.dirs.azimuth, args.dirs.polar),
            |m| format!("{}x{}", m.directions.azimuth, m.directions.polar),
        ),
        maps: maps.as_ref().map_or(args.maps, |m| m.resolution),
        oversample: maps.as_ref().map_or(prep.oversample, |m| m.oversample),
        bits: maps.as_ref().map_or(args.bits, |m| m.bits).bits(),
        scene: info.scene,
        view: [info.view.0, info.view.1],
        size: [w, h],
        height: args.height.name(),
        height_size: [field.width(), field.height()],
        pixels: info.pixels,
        relief_pixels,
        mean_height_fetches: mean_count(&record, &record.height_fetches),
        max_height_fetches,
        mean_depthmap_fetches: mean_count(&record, &record.depthmap_fetches),
        simd8_fetches: record.group_fetches(SIMD_GROUP_8),
        simd32_fetches: record.group_fetches(SIMD_GROUP_32),
        depthmap_bytes: maps.as_ref().map_or(0, DepthMapSet::byte_size),
        bake_ms: prep.bake_ms,
        method_data_bytes: match method {
            Method::DepthMap(_) => maps.as_ref().map_or(0, DepthMapSet::byte_size),
            Method::MaxMip(_) => prep.pyramid.byte_size(),
            Method::DepthMapExact(_) => {
                prep.pyramid.byte_size() + prep.starts.as_ref().map_or(0, |s| s.0.byte_size())
            }
            Method::Cone(_) | Method::RelaxedCone(_) => {
                prep.cone_map(method).map_or(0, |c| c.0.byte_size())
            }
            _ => 0,
        },
        method_data_ms: match method {
            Method::DepthMap(_) => prep.bake_ms,
            Method::MaxMip(_) => prep.pyramid_ms,
            Method::DepthMapExact(_) => prep.pyramid_ms + prep.starts.as_ref().map_or(0.0, |s| s.1),
            Method::Cone(_) | Method::RelaxedCone(_) => prep.cone_map(method).map_or(0.0, |c| c.1),
            _ => 0.0,
        },
        cone_steps: match method {
            Method::Cone(p) | Method::RelaxedCone(p) => Some(p.max_steps),
            _ => None,
        },
        cone_min_step: match method {
            Method::Cone(p) | Method::RelaxedCone(p) => Some(p.min_step),
            _ => None,
        },
        cone_generator: prep.cone_map(method).map(|c| c.0.generator().name()),
        max_iterations: match method {
            Method::MaxMip(p) => Some(p.max_iterations),
            Method::DepthMapExact(p) => Some(p.max_iterations),
            _ => None,
        },
        bake_file: args
            .bake
            .as_ref()
            .filter(|_| maps.is_some())
            .map(|p| p.display().to_string()),
        mean_err_texels: errors.mean_err_texels,
        p99_err_texels: errors.p99_err_texels,
        wrong_surface_share: errors.wrong_surface_share,
        error_reference: if curved.is_some() {
            "displaced-sphere"
        } else {
            "exact"
        },
        silhouettes: args.silhouettes,
        covered_pixels: curved.as_ref().map(|c| c.silhouette.covered_pixels),
        truth_covered_pixels: curved.as_ref().map(|c| c.silhouette.truth_covered_pixels),
        silhouette_band_pixels: curved.as_ref().map(|c| c.silhouette.silhouette_band_pixels),
        silhouette_band_disagree_share: curved
            .as_ref()
            .map(|c| c.silhouette.silhouette_band_disagree_share),
        wall_ms: info.wall_ms,
        shadows: args.shadows.method().map_or("off", ShadowMethod::name),
        ao: args.ao.method().map_or("off", AoMethod::name),
        light: [args.light.azimuth, args.light.theta],
        mean_shadow_fetches: mean_channel(&record, "shadow_fetches"),
        shadow_linear: shadow_stats.map(|_| args.shadow_linear),
        shadow_tested_pixels: shadow_stats.map(|s| s.tested_pixels),
        lit_wrong_share: shadow_stats.map(|s| s.lit_wrong_share),
        lit_missed_shadow_share: shadow_stats.map(|s| s.missed_shadow_share),
        lit_share: mean_channel(&record, "lit"),
        mean_ao_fetches: mean_channel(&record, "ao_fetches"),
        ao_subset: (args.ao == AoArg::Runtime).then(|| {
            format!(
                "{} bands x {} azimuths",
                args.ao_rings,
                args.dirs.azimuth / args.ao_stride.max(1)
            )
        }),
        ao_mean_abs_err: ao_stats.map(|s| s.mean_abs_err),
        ao_err_pixels: ao_stats.map(|s| s.pixels),
        mean_ao: mean_channel(&record, "ao"),
        ao_bake_ms: prep.baked_ao.as_ref().map(|_| prep.ao_bake_ms),
        adapter: info.gpu.as_ref().map(|g| g.adapter.clone()),
        backend: info.gpu.as_ref().map(|g| g.backend.clone()),
        timing: info.gpu.as_ref().map(|g| g.timing),
        frames: info.gpu.as_ref().map(|g| g.frames),
        gpu_ms_median: gpu_times.map(|t| t.0),
        gpu_ms_min: gpu_times.map(|t| t.1),
        gpu_ms_max: gpu_times.map(|t| t.2),
    };

    Ok(Outputs {
        color: png(DynamicImage::ImageRgb8(color))?,
        steps: png(DynamicImage::ImageRgb8(steps))?,
        record,
        height: png(DynamicImage::ImageLuma16(height_image(field)))?,
        stats,
    })
}

/// `--method exact --silhouettes`: the displaced-sphere ground truth itself
/// (`depthrelief_bake::curved::displaced_sphere_frame`), on the CPU. Its record holds each
/// covered pixel's flat ray with `hit_d` the truth's relief depth and no fetches (a dense
/// march); it is shaded at the truth's uv.
fn render_truth(args: &Args, view: (f32, f32), prep: &Prepared) -> Result<Outputs> {
    let field = &prep.field;
    let (w, h) = (args.size.width, args.size.height);
    let params = SceneParams::new(SceneKind::Sphere, w, h)
        .with_view(view.0, view.1)
        .with_depth_scale(args.depth_scale);
    let rays = scene::pixel_rays(&params).context("scene")?;
    let t = Instant::now();
    let truth = curved::displaced_sphere_frame(&params, field).context("ground truth")?;
    let wall_ms = t.elapsed().as_secs_f64() * 1e3;
    let light = light_world(args);
    let mut record = RayRecord::new(w, h);
    let mut colours = vec![shade::BACKGROUND_SRGB; rays.len()];
    for (i, (p, hit)) in rays.iter().zip(&truth).enumerate() {
        if let (Some(p), Some(hit)) = (p, hit) {
            let d = hit.d as f32;
            record.set(i, &p.ray, d, 0, 0);
            let uv = glam::Vec2::new(hit.uv.x as f32, hit.uv.y as f32);
            let n = shade::tangent_normal(field, uv, args.depth_scale);
            colours[i] =
                shade::shade(shade::albedo(d), n, p.to_tangent(light)).map(shade::linear_to_srgb8);
        }
    }
    let color = RgbImage::from_fn(w, h, |x, y| Rgb(colours[(y * w + x) as usize]));
    let info = RunInfo {
        renderer: "cpu",
        scene: SceneKind::Sphere.name().to_owned(),
        view,
        pixels: params.pixels(),
        wall_ms,
        gpu: None,
    };
    outputs(args, prep, &Method::Exact, record, color, info)
}

/// The silhouette figures of a curved sphere render and its errors against the displaced
/// sphere.
struct CurvedFigures {
    silhouette: curved::SilhouetteStats,
    errors: metrics::ErrorStats,
}

/// The displaced-sphere ground truth of the run's view at `width × height`
/// (`depthrelief_bake::curved`).
fn curved_truth(
    args: &Args,
    view: (f32, f32),
    field: &HeightField,
    width: u32,
    height: u32,
) -> Result<Vec<Option<curved::CurvedHit>>> {
    let params = SceneParams::new(SceneKind::Sphere, width, height)
        .with_view(view.0, view.1)
        .with_depth_scale(args.depth_scale);
    curved::displaced_sphere_frame(&params, field).context("ground truth")
}

/// Compares the record with the displaced-sphere ground truth `truth` ([`curved_truth`]):
/// coverage near the outline, and on the pixels both cover the hit's texel distance and depth
/// (the record's `hit_d` is the curved ray's parameter; its depth follows from the sphere's
/// curvature, as the GPU computed it).
fn curved_figures(
    args: &Args,
    field: &HeightField,
    truth: &[Option<curved::CurvedHit>],
    record: &RayRecord,
    mask: &[bool],
    method: &Method,
) -> CurvedFigures {
    let truth_mask: Vec<bool> = truth.iter().map(Option::is_some).collect();
    let silhouette = curved::silhouette_stats(
        mask,
        &truth_mask,
        record.width,
        record.height,
        curved::SILHOUETTE_BAND_PIXELS,
    );
    if *method == Method::Exact {
        // The ground truth itself (render_truth): no error by definition.
        let n = mask.iter().filter(|&&m| m).count();
        return CurvedFigures {
            silhouette,
            errors: metrics::ErrorStats {
                relief_pixels: n,
                ..metrics::ErrorStats::default()
            },
        };
    }
    let k = std::f32::consts::FRAC_PI_4;
    let (fw, fh) = (f64::from(field.width()), f64::from(field.height()));
    let mut texels = Vec::new();
    let mut wrong = 0usize;
    let mut over = 0usize;
    for (i, t) in truth.iter().enumerate() {
        let Some(t) = t else { continue };
        if !mask[i] {
            continue;
        }
        let ray = record.ray(i);
        let s = record.hit_d[i];
        let c = curved::shell_curvature([k, k], ray.slope, args.depth_scale);
        let d = curved::ShellRay { ray, curvature: c }.depth_at(s);
        let uv = ray.uv_at(s);
        let wrap = |a: f64| {
            let x = a.rem_euclid(1.0);
            x.min(1.0 - x)
        };
        let du = wrap(f64::from(uv.x) - t.uv.x) * fw;
        let dv = wrap(f64::from(uv.y) - t.uv.y) * fh;
        let e = du.hypot(dv);
        if e > metrics::WRONG_SURFACE_TEXELS
            || (f64::from(d) - t.d).abs() > metrics::WRONG_SURFACE_DEPTH
        {
            wrong += 1;
        }
        if e > 1.0 {
            over += 1;
        }
        texels.push(e);
    }
    texels.sort_by(f64::total_cmp);
    let n = texels.len();
    let errors = if n == 0 {
        metrics::ErrorStats::default()
    } else {
        metrics::ErrorStats {
            relief_pixels: n,
            mean_err_texels: texels.iter().sum::<f64>() / n as f64,
            p99_err_texels: texels[((n as f64 * 0.99) as usize).min(n - 1)],
            max_err_texels: texels[n - 1],
            wrong_surface_share: wrong as f64 / n as f64,
            over_one_texel_share: over as f64 / n as f64,
        }
    };
    CurvedFigures { silhouette, errors }
}

/// The shaded colour of a relief pixel: normal and albedo at the hit, the light in the
/// pixel's tangent space, the shadow verdict `lit` and the accessibility `ao`.
#[allow(clippy::too_many_arguments)]
fn shade_pixel(
    field: &HeightField,
    depth_scale: f32,
    light_world: glam::Vec3,
    p: &PixelRay,
    tr: &Trace,
    lit: f32,
    ao: f32,
    ambient: f32,
) -> [u8; 3] {
    let uv = p.ray.uv_at(tr.hit_d);
    let n = shade::tangent_normal(field, uv, depth_scale);
    let l = p.to_tangent(light_world);
    shade::shade_with(shade::albedo(tr.hit_d), n, l, lit, ao, ambient).map(shade::linear_to_srgb8)
}

/// The traced field as a 16-bit grey image in the depth convention: `round(depth · 65535)`.
fn height_image(field: &HeightField) -> ImageBuffer<Luma<u16>, Vec<u16>> {
    let data: Vec<u16> = field
        .depths()
        .iter()
        .map(|&d| (d.clamp(0.0, 1.0) * 65535.0).round() as u16)
        .collect();
    ImageBuffer::from_raw(field.width(), field.height(), data)
        .expect("one value per texel of the field")
}

fn png(img: DynamicImage) -> Result<Vec<u8>> {
    let mut buf = Cursor::new(Vec::new());
    img.write_to(&mut buf, ImageFormat::Png)
        .context("encoding a PNG")?;
    Ok(buf.into_inner())
}

fn write_outputs(dir: &Path, out: &Outputs) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("--out {}", dir.display()))?;
    let mut json = serde_json::to_vec_pretty(&out.stats).context("encoding stats.json")?;
    json.push(b'\n');
    let exr = out.record.to_exr_bytes().context("encoding aov.exr")?;
    let files: [(&str, &[u8]); 5] = [
        ("color.png", &out.color),
        ("steps.png", &out.steps),
        ("aov.exr", &exr),
        ("height.png", &out.height),
        ("stats.json", &json),
    ];
    // The whole set or nothing: every target must be free to replace, every file goes to a
    // temporary beside its target first, and only when all of them are written are they
    // renamed into place.
    for (name, _) in &files {
        let target = dir.join(name);
        if target.exists() && !target.is_file() {
            anyhow::bail!(
                "{}: exists and is not a file; nothing written",
                target.display()
            );
        }
    }
    let temp = |name: &str| dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let staged: Result<()> = files.iter().try_for_each(|(name, bytes)| {
        std::fs::write(temp(name), bytes)
            .with_context(|| format!("writing {}", dir.join(name).display()))
    });
    if let Err(e) = staged {
        for (name, _) in &files {
            let _ = std::fs::remove_file(temp(name));
        }
        return Err(e);
    }
    for (name, _) in &files {
        let target = dir.join(name);
        if let Err(e) = std::fs::rename(temp(name), &target) {
            for (n, _) in &files {
                let _ = std::fs::remove_file(temp(n));
            }
            return Err(e).with_context(|| format!("writing {}", target.display()));
        }
    }
    Ok(())
}
