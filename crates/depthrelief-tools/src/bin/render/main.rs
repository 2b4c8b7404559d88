//! `render`: a headless render of a relief-mapped plane, sphere, teapot or glTF mesh with one
//! of the methods of depthrelief, on the GPU (wgpu; lavapipe where there is no GPU) or on the
//! CPU reference, writing the shaded image, a heatmap of height fetches, the per-pixel ray
//! record (AOV), the traced height field and a JSON of the figures.
//!
//! ```text
//! cargo run --release -p depthrelief-tools --bin render                      # GPU, default scene
//! cargo run --release -p depthrelief-tools --bin render -- --cpu             # CPU reference, same scene
//! cargo run --release -p depthrelief-tools --bin render -- --compare relief,depthmap --frames 30
//! ```
//!
//! Where no GPU adapter is found, the main job says so, names the package that brings lavapipe
//! (`mesa-vulkan-drivers`) and renders the analytic scenes on the CPU instead.
//!
//! With `--bake FILE` the depth maps come from a file the `bake` tool wrote, refused unless
//! it was baked for this very height map and depth scale.
//!
//! See this tool's `README.md` for the flags and the outputs. Everything is computed
//! before anything is written, and every file is written atomically, so a failed run leaves no
//! partial output. Pixels are traced in parallel (rayon), each from its own ray alone, so the
//! images and the AOV are byte-identical whatever the thread count (`stats.json` differs only
//! in its timings).
//!
//! The flags and `main` are here; `setup.rs` turns the flags into the bake, the baked data and
//! the method's parameters, `cpu.rs` and `gpu.rs` are the two renderers, `output.rs` computes
//! and writes what a run writes, `legend.rs` draws the heatmap's legend.

mod auto;
mod cpu;
mod gpu;
mod legend;
mod output;
mod setup;

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{CommandFactory, Parser, ValueEnum};
use cpu::render_cpu;
use depthrelief::bake::ao::AoMethod;
use depthrelief::bake::baked::ConeGenerator;
use depthrelief::bake::{
    atomic::write_bytes_atomic,
    methods::{MethodId, StartFilter},
    scene::SceneKind,
    shadow::ShadowMethod,
    BitDepth,
};
use depthrelief_tools::args::{
    parse_angles, parse_bits, parse_depth_scale, parse_dirs, parse_height, parse_pair, Dirs,
    HeightSource,
};
use output::write_outputs;
use setup::{bake_of, method_of, prepare, run_methods};

/// Largest image side accepted by `--size`.
const MAX_SIDE: u32 = 8192;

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
    /// A floor to the horizon (the plane seen from 1.7 units above, 15° below the horizon).
    Ground,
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
            SceneChoice::Ground => Some(SceneKind::Ground),
            _ => None,
        }
    }

    fn name(&self) -> String {
        match self {
            SceneChoice::Plane => "plane".into(),
            SceneChoice::Sphere => "sphere".into(),
            SceneChoice::Ground => "ground".into(),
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
        "ground" => Ok(SceneChoice::Ground),
        "teapot" => Ok(SceneChoice::Teapot),
        f if f.ends_with(".gltf") || f.ends_with(".glb") => Ok(SceneChoice::Gltf(PathBuf::from(f))),
        _ => Err("expected plane, sphere, ground, teapot or a FILE.gltf / FILE.glb".to_owned()),
    }
}

/// `--method`: a name of the method registry.
fn parse_method(s: &str) -> Result<MethodId, String> {
    s.parse::<MethodId>().map_err(|e| e.to_string())
}

/// `--method`: a method of the registry, or `auto`.
#[derive(Clone, Copy, Debug, PartialEq)]
enum MethodArg {
    /// This method, its parameters from the flags.
    Id(MethodId),
    /// `Method::auto`'s choice for the run (its parameters its own).
    Auto,
}

fn parse_method_arg(s: &str) -> Result<MethodArg, String> {
    if s == "auto" {
        Ok(MethodArg::Auto)
    } else {
        parse_method(s).map(MethodArg::Id)
    }
}

/// The help of `--method`: every method of the registry with its summary, and `auto`.
fn method_help() -> String {
    let mut help = String::from("Relief method, a name of the method registry:");
    for id in MethodId::ALL {
        help.push_str(&format!("\n  {}: {}", id.name(), id.info().summary));
    }
    help.push_str(
        "\n  auto: the cheapest setting of any method within --auto-budget wrong surface on this \
         height map and view (Method::auto; cost fitted to the GPU, or charged fetches with \
         --cpu); auto.json says what it chose and why",
    );
    help
}

/// `--auto-budget`: a share in 0..=1.
fn parse_share(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && (0.0..=1.0).contains(&v) => Ok(v),
        _ => Err(format!("'{s}' is not a share of 0 to 1 (0.01 = 1 %)")),
    }
}

fn parse_compare(s: &str) -> Result<(MethodId, MethodId), String> {
    let (a, b) = parse_pair(s, ',', "A,B, e.g. relief,depthmap")?;
    Ok((parse_method(a)?, parse_method(b)?))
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
    compare: Option<(MethodId, MethodId)>,

    #[arg(long = "method", value_name = "METHOD", value_parser = parse_method_arg, default_value = "depthmap", long_help = method_help(), help = "Relief method (see --help for the registry's names, and auto)")]
    method_arg: MethodArg,

    /// The method drawn: `--method`, or what `auto` chose.
    #[arg(skip = MethodId::DepthMap)]
    method: MethodId,

    /// With --method auto: the largest wrong-surface share allowed (0.01 = 1 %).
    #[arg(long, value_name = "SHARE", default_value_t = 0.01, value_parser = parse_share)]
    auto_budget: f64,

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

    /// Scene: plane, sphere, ground (a floor to the horizon), teapot (GPU) or FILE.gltf /
    /// FILE.glb (GPU).
    #[arg(long, value_name = "plane|sphere|ground|teapot|FILE.gltf", default_value = "sphere", value_parser = parse_scene)]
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

    /// Use the depth maps saved in FILE by the `bake` tool instead of baking (--method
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

    /// Footprint-aware tracing (GPU and CPU): the level of detail from each pixel's footprint,
    /// the searching methods on the mean mip chain at that level, shading with the level's
    /// mean normal, and past --fade-start the fade into what the relief shows along the view
    /// (docs/method.md §10). stats.json gets lod_mean_level; lod.png is a heatmap of the level.
    #[arg(long)]
    lod: bool,

    /// With --lod: levels added to log2 of the footprint.
    #[arg(long, value_name = "L", default_value_t = depthrelief::bake::lod::LodParams::default().bias, allow_negative_numbers = true)]
    lod_bias: f32,

    /// With --lod: the level at which the relief starts to fade [default: the method's,
    /// `LodParams::for_method`: 2 for maxmip and depthmap-exact, 0.5 for the others].
    #[arg(long, value_name = "L")]
    fade_start: Option<f32>,

    /// With --lod: the levels over which it fades.
    #[arg(long, value_name = "L", default_value_t = depthrelief::bake::lod::LodParams::default().fade_width)]
    fade_width: f32,

    /// CPU scenes: also render the N x N supersampled reference (exact rays at level 0, shaded
    /// alike) and report the colour error against it (stats.json: colour_error_mean, _p99).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=64))]
    reference: Option<u32>,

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
    let (azimuth, theta) = parse_angles(s)?;
    Ok(View { azimuth, theta })
}

fn parse_light(s: &str) -> Result<View, String> {
    let v = parse_view(s)?;
    if !(0.0..=90.0).contains(&v.theta) {
        return Err(format!("THETA must lie in 0..=90, got {}", v.theta));
    }
    Ok(v)
}

fn main() -> Result<()> {
    let mut args = Args::parse();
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
    let auto_choice = match args.method_arg {
        MethodArg::Id(m) => {
            args.method = m;
            None
        }
        MethodArg::Auto if args.compare.is_some() => {
            Args::command()
                .error(
                    clap::error::ErrorKind::ArgumentConflict,
                    "--method auto chooses one method; --compare names its two",
                )
                .exit();
        }
        MethodArg::Auto => Some(auto::resolve(&mut args, theta)?),
    };
    let auto_json = auto_choice.as_ref().map(auto::report).transpose()?;
    let light_needs_maps =
        args.shadows == ShadowArg::Depthmap || matches!(args.ao, AoArg::Runtime | AoArg::Baked);
    let methods_needing_maps =
        light_needs_maps || run_methods(&args).iter().any(|m| m.info().reads.depth_maps);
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
        && args.method == MethodId::Exact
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
    if args.lod
        && (args.silhouettes
            || args.shadows != ShadowArg::Off
            || args.ao != AoArg::Off
            || args.method == MethodId::Exact)
    {
        Args::command()
            .error(
                clap::error::ErrorKind::ArgumentConflict,
                "--lod with --silhouettes, --shadows, --ao or --method exact is not built yet (the footprint-aware shading is unshadowed, and the exact references trace level 0)",
            )
            .exit();
    }
    if args.reference.is_some() && args.scene.analytic().is_none() {
        Args::command()
            .error(
                clap::error::ErrorKind::ArgumentConflict,
                "--reference traces the analytic scenes (plane, sphere, ground) on the CPU",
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
        if let Some(m) = [a, b].into_iter().find(|m| m.info().gpu.stand_in) {
            Args::command()
                .error(
                    clap::error::ErrorKind::ArgumentConflict,
                    format!("--compare: {m} is the CPU ground truth, not a GPU method"),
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
    if light_exact && args.compare.is_none() && !args.cpu && args.method != MethodId::Exact {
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
        (args.method == MethodId::Exact || light_exact) && args.compare.is_none() && !args.cpu;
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
    let extra: Vec<(&str, &[u8])> = auto_json
        .as_deref()
        .map(|j| ("auto.json", j))
        .into_iter()
        .collect();
    write_outputs(&args.out, &out, &extra)?;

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
