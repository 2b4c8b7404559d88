//! `render`: a headless render of a relief-mapped plane or sphere with one of the methods of
//! depthrelief, on the CPU reference, writing the shaded image, a heatmap of height fetches,
//! the per-pixel ray record (AOV), the traced height field and a JSON of the figures.
//!
//! ```text
//! cargo run --release --example render -- --cpu --method depthmap --scene sphere
//! ```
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
use depthrelief::bake::{
    atomic::write_bytes_atomic,
    format::{self, FormatError},
    heatmap,
    methods::{DepthMapParams, Method, PomParams, ReliefParams, Trace, Tracer},
    metrics,
    record::RayRecord,
    scene::{self, PixelRay, SceneKind, SceneParams},
    shade, Bake, BakeError, BitDepth, DepthMapSet, HeightField,
};
use image::{DynamicImage, ImageBuffer, ImageFormat, Luma, Rgb, RgbImage};
use rayon::prelude::*;
use serde::Serialize;

/// Largest image side accepted by `--size`.
const MAX_SIDE: u32 = 8192;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum MethodArg {
    /// Relief mapping: linear then binary search (Policarpo et al. 2005).
    Relief,
    /// Parallax occlusion mapping as Bevy ships it.
    Pom,
    /// The paper's method: depth-map start, then linear and binary search.
    Depthmap,
    /// The exact ground-truth intersector.
    Exact,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum SceneArg {
    /// The infinite plane y = 0, camera looking at the origin.
    Plane,
    /// The unit sphere, whole in frame, orbit camera.
    Sphere,
}

impl From<SceneArg> for SceneKind {
    fn from(s: SceneArg) -> Self {
        match s {
            SceneArg::Plane => SceneKind::Plane,
            SceneArg::Sphere => SceneKind::Sphere,
        }
    }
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

/// Headless relief-mapping render of a plane or a sphere on the CPU reference.
///
/// Writes into --out: color.png (shaded, 8-bit sRGB), steps.png (heatmap of height fetches per
/// pixel, with its legend), aov.exr (the per-pixel ray record of docs/method.md §6),
/// height.png (the traced field, 16-bit grey, depth convention) and stats.json (parameters,
/// fetch counts, error against the exact intersector, timings). Nothing is written unless the
/// whole render succeeds; each file is written atomically.
#[derive(Debug, Parser)]
#[command(name = "render", version)]
struct Args {
    /// Render on the CPU reference. Required for now: the GPU renderer comes later; without
    /// this flag the render still runs on the CPU, with a note.
    #[arg(long)]
    cpu: bool,

    /// Relief method.
    #[arg(long, value_enum, default_value_t = MethodArg::Depthmap)]
    method: MethodArg,

    /// Height map: a PNG (8/16-bit) or OpenEXR file, or `builtin:NAME` (pyramids, bricks,
    /// bumps, thin-walls, spikes, terraces; 256 x 256).
    #[arg(long, value_name = "FILE|builtin:NAME", default_value = "builtin:pyramids", value_parser = parse_height)]
    height: HeightSource,

    /// Read the height map file as depth (white = deep) instead of height (white = high).
    /// Built-ins are depth already and ignore it.
    #[arg(long)]
    depth_input: bool,

    /// Scene.
    #[arg(long, value_enum, default_value_t = SceneArg::Sphere)]
    scene: SceneArg,

    /// View angles in degrees: azimuth and polar angle from the normal (plane, 0..=88, default
    /// 0,45) or latitude (sphere, -90..=90, default 0,0).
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

    /// Bits per stored depth-map texel.
    #[arg(long, value_name = "8|16", default_value = "8", value_parser = parse_bits)]
    bits: BitDepth,

    /// Use the depth maps saved in FILE by the `bake` example instead of baking (--method
    /// depthmap only). The file must have been baked for this height map (and --depth-input)
    /// and this --depth-scale; its directions, resolution, oversample and bits are used, so
    /// --dirs, --maps, --oversample and --bits may not be given with it.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["dirs", "maps", "oversample", "bits"])]
    bake: Option<PathBuf>,

    /// Output folder (created if missing).
    #[arg(long, value_name = "DIR", default_value = "out")]
    out: PathBuf,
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

/// The figures written to `stats.json`.
#[derive(Debug, Serialize)]
struct Stats {
    method: &'static str,
    renderer: &'static str,
    depth_scale: f32,
    linear: u32,
    binary: u32,
    layers: u32,
    dirs: String,
    maps: u32,
    oversample: u32,
    bits: u32,
    scene: &'static str,
    view: [f32; 2],
    size: [u32; 2],
    height: String,
    height_size: [u32; 2],
    pixels: usize,
    relief_pixels: usize,
    mean_height_fetches: f64,
    max_height_fetches: u32,
    mean_depthmap_fetches: f64,
    depthmap_bytes: usize,
    bake_ms: f64,
    bake_file: Option<String>,
    mean_err_texels: f64,
    p99_err_texels: f64,
    wrong_surface_share: f64,
    wall_ms: f64,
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
    let kind = SceneKind::from(args.scene);
    let (az, theta) = args
        .view
        .map_or_else(|| kind.default_view(), |v| (v.azimuth, v.theta));
    let (lo, hi) = kind.theta_range();
    if !(lo..=hi).contains(&theta) {
        Args::command()
            .error(
                clap::error::ErrorKind::ValueValidation,
                format!(
                    "invalid value '{az},{theta}' for '--view <AZ,THETA>': for the {kind} THETA must lie in {lo}..={hi}"
                ),
            )
            .exit();
    }
    let oversample = args
        .oversample
        .unwrap_or_else(|| default_oversample(args.maps));
    let bake = Bake::new(args.depth_scale)
        .directions(args.dirs.azimuth, args.dirs.polar)
        .resolution(args.maps)
        .oversample(oversample)
        .bits(args.bits);
    if args.bake.is_some() && args.method != MethodArg::Depthmap {
        Args::command()
            .error(
                clap::error::ErrorKind::ArgumentConflict,
                "--bake is only used by --method depthmap",
            )
            .exit();
    }
    if args.method == MethodArg::Depthmap && args.bake.is_none() {
        bake.validate()
            .context("depth maps (--dirs, --maps, --oversample)")?;
    }
    if !args.cpu {
        eprintln!("note: the GPU renderer is not built yet; rendering on the CPU reference");
    }

    let out = render(&args, kind, (az, theta), &bake)?;
    write_outputs(&args.out, &out)?;

    let s = &out.stats;
    println!(
        "render: {} on {} {}x{} ({}): {:.2} height fetches/px, wrong surface {:.2} %, trace {:.1} ms -> {}",
        s.method,
        s.scene,
        s.size[0],
        s.size[1],
        if args.cpu {
            "CPU"
        } else {
            "CPU: GPU renderer not built yet"
        },
        s.mean_height_fetches,
        100.0 * s.wrong_surface_share,
        s.wall_ms,
        args.out.display()
    );
    Ok(())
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

fn method_of(args: &Args) -> Method {
    match args.method {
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
            ..DepthMapParams::default()
        }),
        MethodArg::Exact => Method::Exact,
    }
}

fn render(args: &Args, kind: SceneKind, view: (f32, f32), bake: &Bake) -> Result<Outputs> {
    let oversample = args
        .oversample
        .unwrap_or_else(|| default_oversample(args.maps));
    let field = args.height.load(args.depth_input)?;
    let method = method_of(args);
    let params = SceneParams::new(kind, args.size.width, args.size.height)
        .with_view(view.0, view.1)
        .with_depth_scale(args.depth_scale);
    let rays = scene::pixel_rays(&params).context("scene")?;

    // Bake (depth-map method only).
    let mut bake_ms = 0.0;
    let maps: Option<DepthMapSet> =
        if let (true, Some(path)) = (method.needs_depth_maps(), &args.bake) {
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
        } else if method.needs_depth_maps() {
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
    let tracer = Tracer::new(&field, args.depth_scale, method, maps.as_ref())?;

    // Trace: the timed part.
    let t = Instant::now();
    let traces: Vec<Option<Trace>> = rays
        .par_iter()
        .map(|p| p.as_ref().map(|p| tracer.trace(&p.ray)))
        .collect();
    let wall_ms = t.elapsed().as_secs_f64() * 1e3;

    // Ray record.
    let (w, h) = (args.size.width, args.size.height);
    let mut record = RayRecord::new(w, h);
    for (i, (p, tr)) in rays.iter().zip(&traces).enumerate() {
        if let (Some(p), Some(tr)) = (p, tr) {
            record.set(i, &p.ray, tr.hit_d, tr.height_fetches, tr.depthmap_fetches);
        }
    }
    let errors = metrics::compare_to_exact(&field, &record);

    // Shaded image.
    let light = shade::default_light();
    let colours: Vec<[u8; 3]> = rays
        .par_iter()
        .zip(traces.par_iter())
        .map(|(p, tr)| match (p, tr) {
            (Some(p), Some(tr)) => shade_pixel(&field, args.depth_scale, light, p, tr),
            _ => shade::BACKGROUND_SRGB,
        })
        .collect();
    let color = RgbImage::from_fn(w, h, |x, y| Rgb(colours[(y * w + x) as usize]));

    // Figures.
    let mask: Vec<bool> = traces.iter().map(Option::is_some).collect();
    let relief: Vec<&Trace> = traces.iter().flatten().collect();
    let relief_pixels = relief.len();
    let mean = |f: fn(&Trace) -> u32| -> f64 {
        if relief_pixels == 0 {
            0.0
        } else {
            relief.iter().map(|t| u64::from(f(t))).sum::<u64>() as f64 / relief_pixels as f64
        }
    };
    let max_height_fetches = relief.iter().map(|t| t.height_fetches).max().unwrap_or(0);
    let scale_max = heatmap::nice_scale_max(max_height_fetches);
    let steps_map = heatmap::heatmap_image(&record.height_fetches, &mask, w, h, scale_max);
    let steps = legend::with_legend(
        &steps_map,
        scale_max,
        &["height fetches / pixel", "fetches / px", "fetches"],
    );

    let stats = Stats {
        method: method.name(),
        renderer: "cpu",
        depth_scale: args.depth_scale,
        linear: args.linear,
        binary: args.binary,
        layers: args.layers,
        dirs: maps.as_ref().map_or_else(
            || format!("{}x{}", args.dirs.azimuth, args.dirs.polar),
            |m| format!("{}x{}", m.directions.azimuth, m.directions.polar),
        ),
        maps: maps.as_ref().map_or(args.maps, |m| m.resolution),
        oversample: maps.as_ref().map_or(oversample, |m| m.oversample),
        bits: maps.as_ref().map_or(args.bits, |m| m.bits).bits(),
        scene: kind.name(),
        view: [view.0, view.1],
        size: [w, h],
        height: args.height.name(),
        height_size: [field.width(), field.height()],
        pixels: params.pixels(),
        relief_pixels,
        mean_height_fetches: mean(|t| t.height_fetches),
        max_height_fetches,
        mean_depthmap_fetches: mean(|t| t.depthmap_fetches),
        depthmap_bytes: maps.as_ref().map_or(0, DepthMapSet::byte_size),
        bake_ms,
        bake_file: args
            .bake
            .as_ref()
            .filter(|_| maps.is_some())
            .map(|p| p.display().to_string()),
        mean_err_texels: errors.mean_err_texels,
        p99_err_texels: errors.p99_err_texels,
        wrong_surface_share: errors.wrong_surface_share,
        wall_ms,
    };

    Ok(Outputs {
        color: png(DynamicImage::ImageRgb8(color))?,
        steps: png(DynamicImage::ImageRgb8(steps))?,
        record,
        height: png(DynamicImage::ImageLuma16(height_image(&field)))?,
        stats,
    })
}

/// The shaded colour of a relief pixel: normal and albedo at the hit, the light in the
/// pixel's tangent space.
fn shade_pixel(
    field: &HeightField,
    depth_scale: f32,
    light_world: glam::Vec3,
    p: &PixelRay,
    tr: &Trace,
) -> [u8; 3] {
    let uv = p.ray.uv_at(tr.hit_d);
    let n = shade::tangent_normal(field, uv, depth_scale);
    let l = p.to_tangent(light_world);
    shade::shade(shade::albedo(tr.hit_d), n, l).map(shade::linear_to_srgb8)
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
    let file = |name: &str| dir.join(name);
    let write = |name: &str, bytes: &[u8]| -> Result<()> {
        let p = file(name);
        write_bytes_atomic(&p, bytes).with_context(|| format!("writing {}", p.display()))
    };
    write("color.png", &out.color)?;
    write("steps.png", &out.steps)?;
    out.record
        .write_exr(&file("aov.exr"))
        .context("writing aov.exr")?;
    write("height.png", &out.height)?;
    let mut json = serde_json::to_vec_pretty(&out.stats).context("encoding stats.json")?;
    json.push(b'\n');
    write("stats.json", &json)
}
