//! `tradeoff`: speed against accuracy for every method of depthrelief.
//!
//! Sweeps every method of the registry but the ground truth, and a few named settings of them
//! (`sweep::VARIANTS`), over their settings on three scenes at five view angles and on the
//! ground scene with and without footprint-aware tracing (`ground`), measures each
//! point (fetches and error on the CPU reference against the exact intersector, GPU
//! milliseconds on the headless wgpu device, bake time and memory of its baked data), and
//! writes `tradeoff.csv`, the charts `tradeoff.svg` / `tradeoff.png` and `report.md`. The
//! series, their parameters and the baked data they read come from the registry
//! (`MethodId::ALL`, `MethodInfo`), so a method added there is swept without an edit here.
//! See this tool's `README.md`.

mod chart;
mod gpu;
mod ground;
mod report;
mod sweep;

use anyhow::{Context, Result};
use clap::Parser;
use depthrelief::bake::auto::{AutoBudget, AutoChoice};
use depthrelief::bake::baked::ConeMap;
use depthrelief::bake::methods::{
    BakedData, DataSettings, Method, MethodData, Precomputed, Tracer,
};
use depthrelief::bake::metrics::{pixel_error_from, summarise};
use depthrelief::bake::scene::{self, SceneParams};
use depthrelief::bake::{exact, Bake, BitDepth, DepthMapSet, HeightField, ViewRay};
use depthrelief::render::{GpuContext, GpuError};
use depthrelief_tools::args;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;
use std::path::PathBuf;
use std::time::Instant;

use sweep::{BakeSpec, ConeSpec, Grid, PointSpec};

/// Sweeps every method of the registry (and a few named settings of them) over its settings on
/// the default scene, the rocks and Bevy's cube at θ = 0°, 45°, 70°, 80°, 85°, and writes
/// tradeoff.csv, tradeoff.svg, tradeoff.png and report.md into --out. Fetch counts and errors
/// come from the CPU reference (exact, machine-independent; the GPU's counts equal them,
/// tests/gpu_replay.rs); GPU milliseconds from timestamp queries on the headless wgpu device
/// (lavapipe without a GPU), the median of --frames rounds in which every point of a view is
/// drawn in turn.
#[derive(Debug, Parser)]
#[command(name = "tradeoff", version)]
struct Args {
    /// Output folder (created if missing).
    #[arg(long, value_name = "DIR", default_value = "out/tradeoff")]
    out: PathBuf,

    /// A reduced sweep that still covers every series, scene and view (about five minutes on
    /// two cores, half of them the ground scene at its own 512²).
    #[arg(long)]
    quick: bool,

    /// Image size per view, pixels (default 256x256, --quick 192x192).
    #[arg(long, value_name = "WxH", value_parser = parse_size)]
    size: Option<(u32, u32)>,

    /// Timed GPU rounds per view (default 5, --quick 3).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=1000))]
    frames: Option<u32>,

    /// Skip the GPU timing (the gpu_ms column stays empty).
    #[arg(long)]
    no_gpu: bool,

    /// Skip `Bake::auto` (the report's "bakes sized to the scene" section).
    #[arg(long)]
    no_auto: bool,

    /// Relief depth in uv units, every scene.
    #[arg(long, value_name = "S", default_value = "0.1", value_parser = args::parse_depth_scale)]
    depth_scale: f32,

    /// Only these scenes (default, rocks, bevy-cube, and ground: the floor to the horizon,
    /// every setting on the default data with and without footprint-aware tracing),
    /// comma-separated.
    #[arg(long, value_name = "A,B", value_delimiter = ',')]
    scenes: Option<Vec<String>>,

    /// The ground scene's supersampled reference: N x N rays per pixel.
    #[arg(long, value_name = "N", default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..=64))]
    ground_rate: u32,

    /// The ground scene's image side, pixels (its own: at the views' smaller sizes a pixel of
    /// the ground covers so many texels that nearly every relief pixel fades out).
    #[arg(long, value_name = "N", default_value_t = 512, value_parser = clap::value_parser!(u32).range(16..=4096))]
    ground_size: u32,
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = args::parse_pair(s, 'x', "WxH, e.g. 256x256")?;
    let n = |x: &str| match x.parse::<u32>() {
        Ok(v) if (1..=4096).contains(&v) => Ok(v),
        _ => Err(format!("'{x}' is not a side of 1..=4096")),
    };
    Ok((n(w)?, n(h)?))
}

/// One row of `tradeoff.csv`.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    pub scene: &'static str,
    pub height_map: &'static str,
    pub theta: f32,
    pub method: &'static str,
    pub params: String,
    pub linear: Option<u32>,
    pub binary: Option<u32>,
    pub layers: Option<u32>,
    pub max_iterations: Option<u32>,
    /// The cone methods' cone steps (`ConeParams::max_steps`).
    pub cone_steps: Option<u32>,
    /// The cone methods' minimum step (Bán et al.'s; off: Dummer's and Policarpo's stepping).
    pub min_step: Option<bool>,
    /// The generator of the cone map (`exact`, or `original` for the original relaxed cones).
    pub cone_generator: Option<&'static str>,
    pub dirs: Option<String>,
    pub maps: Option<u32>,
    pub bits: Option<u32>,
    pub relief_pixels: usize,
    pub mean_height_fetches: f64,
    pub mean_depthmap_fetches: f64,
    pub mean_fetches: f64,
    pub gpu_ms: Option<f64>,
    /// Bytes of the baked data the point's method reads (its registry `reads`: depth maps, min
    /// pyramid, safe starts, cone map); 0 for a method that reads none.
    pub memory_bytes: usize,
    /// Milliseconds its baked data took to make; 0 for a method that reads none.
    pub bake_ms: Option<f64>,
    /// How many pieces of baked data of the sweep came out of that bake (depth-map sets
    /// derived from one bake share its `bake_ms`; 1 for the other pieces; none for a method
    /// that reads none).
    pub bake_sets: Option<usize>,
    pub mean_err_texels: f64,
    pub p99_err_texels: f64,
    pub wrong_surface_share: f64,
    /// Share of the relief pixels whose hit lies deeper than the exact first hit by more than
    /// [`PAST_TOLERANCE`]: the ray stepped through a surface (never for Dummer's conservative
    /// cones, `cone-dummer`).
    pub past_hit_share: f64,
}

/// How far past the exact hit (in depth) a hit may lie and not count in `past_hit_share`:
/// `f32` rounding of a cone step that ends on the surface, and a fine binary search's solid
/// bound (as `tests/stability.rs`).
pub const PAST_TOLERANCE: f64 = 1e-3;

/// The pieces of baked data the sweep builds once per scene with the registry's defaults.
const PYRAMID: BakedData = BakedData {
    pyramid: true,
    ..BakedData::NONE
};
const SAFE_STARTS: BakedData = BakedData {
    safe_starts: true,
    ..BakedData::NONE
};

/// How many times the min pyramid is built per scene; its `bake_ms` is the median (a build
/// takes a few ms, which one run would measure poorly).
const PYRAMID_BUILDS: usize = 5;

/// A scene's baked data, each piece built where some point reads it: every depth-map set of
/// the sweep (with the time of the bake it came from and how many sets that bake made), the
/// min pyramid and the safe starts (built the registry's one way, `MethodData`, with the
/// default `DataSettings`; with their build times) and every cone map the points read (with
/// its build time, one build each).
pub struct SceneBaked {
    pub sets: Vec<(BakeSpec, DepthMapSet, f64, usize)>,
    /// The min pyramid and the safe starts (those of the default bake: 32 × 16 cells at 32²,
    /// 8 bits), where some point reads them.
    pub data: MethodData,
    pub pyramid_ms: f64,
    pub starts_ms: f64,
    pub cones: Vec<(ConeSpec, ConeMap, f64)>,
}

/// The cost of a point's baked data: bytes, the milliseconds it took, the pieces of data that
/// came out of the same bake.
pub struct BakedCost {
    pub memory_bytes: usize,
    pub bake_ms: f64,
    pub bake_sets: Option<usize>,
}

impl SceneBaked {
    /// The index in `sets` of the depth maps of `p`, if it uses some.
    pub fn set_of(&self, p: &PointSpec) -> Option<usize> {
        p.bake.map(|b| {
            self.sets
                .iter()
                .position(|s| s.0 == b)
                .expect("every bake is made")
        })
    }

    /// The index in `cones` of the cone map of `p`, if it reads one.
    pub fn cone_of(&self, p: &PointSpec) -> Option<usize> {
        p.cone_map().map(|c| {
            self.cones
                .iter()
                .position(|m| m.0 == c)
                .expect("every cone map is built")
        })
    }

    /// The baked data `p`'s tracer reads (its method's registry `reads`).
    pub fn precomputed(&self, p: &PointSpec) -> Precomputed<'_> {
        let reads = p.method.info().reads;
        Precomputed {
            maps: self.set_of(p).map(|i| &self.sets[i].1),
            pyramid: self.data.pyramid.as_ref().filter(|_| reads.pyramid),
            starts: self.data.starts.as_ref().filter(|_| reads.safe_starts),
            cones: self.cone_of(p).map(|i| &self.cones[i].1),
            mips: None,
        }
    }

    /// What `p`'s baked data costs: the sum over the pieces its method reads (nothing for a
    /// method that reads none). `bake_sets` is the depth-map bake's count where it reads
    /// depth maps, else 1.
    pub fn cost(&self, p: &PointSpec) -> BakedCost {
        let reads = p.method.info().reads;
        let mut cost = BakedCost {
            memory_bytes: 0,
            bake_ms: 0.0,
            bake_sets: None,
        };
        let mut add = |bytes: usize, ms: f64| {
            cost.memory_bytes += bytes;
            cost.bake_ms += ms;
        };
        if let Some(i) = self.set_of(p) {
            let (_, set, ms, _) = &self.sets[i];
            add(set.byte_size(), *ms);
        }
        if let Some(starts) = self.data.starts.as_ref().filter(|_| reads.safe_starts) {
            add(starts.byte_size(), self.starts_ms);
        }
        if let Some(pyramid) = self.data.pyramid.as_ref().filter(|_| reads.pyramid) {
            add(pyramid.byte_size(), self.pyramid_ms);
        }
        if let Some(i) = self.cone_of(p) {
            let (_, map, ms) = &self.cones[i];
            add(map.byte_size(), *ms);
        }
        if let Some(i) = self.set_of(p) {
            cost.bake_sets = Some(self.sets[i].3);
        } else if !reads.is_none() {
            cost.bake_sets = Some(1);
        }
        cost
    }
}

/// Builds the pieces of `reads` into `data` (`MethodData::add`, the registry's one way) and
/// returns the milliseconds it took.
fn timed_add(
    data: &mut MethodData,
    reads: BakedData,
    field: &HeightField,
    settings: &DataSettings,
) -> Result<f64> {
    let t = Instant::now();
    data.add(reads, field, settings)?;
    Ok(t.elapsed().as_secs_f64() * 1e3)
}

/// What the report needs besides the rows.
pub struct RunInfo {
    pub quick: bool,
    pub size: (u32, u32),
    pub frames: u32,
    pub depth_scale: f32,
    pub adapter: Option<String>,
    pub seconds: f64,
    /// Seconds baking, tracing on the CPU, timing on the GPU.
    pub phases: [f64; 3],
    pub auto: Vec<(&'static str, Result<AutoChoice, String>, f64)>,
    pub command: String,
}

fn main() -> Result<()> {
    let args = Args::parse();
    let t0 = Instant::now();
    let grid = if args.quick {
        Grid::quick()
    } else {
        Grid::full()
    };
    let frames = args.frames.unwrap_or(if args.quick { 3 } else { 5 });
    let size = args
        .size
        .unwrap_or(if args.quick { (192, 192) } else { (256, 256) });
    let only: &[String] = args.scenes.as_deref().unwrap_or(&[]);
    let with_ground = only.is_empty() || only.iter().any(|s| s == ground::GROUND);
    let views_only: Vec<&String> = only.iter().filter(|s| *s != ground::GROUND).collect();
    let scenes = if !only.is_empty() && views_only.is_empty() {
        Vec::new()
    } else {
        depthrelief_tools::scenes::select(&views_only)?
    };
    let points = grid.points();
    let bakes = Grid::bakes_needed(&points);
    let cone_maps = Grid::cone_maps_needed(&points);
    let reads_pyramid = points.iter().any(|p| p.method.needs_pyramid());
    let reads_starts = points.iter().any(|p| p.method.needs_safe_starts());
    // The data besides the sweep's own depth-map bakes and cone maps: the registry's defaults.
    let data_settings = DataSettings::new(args.depth_scale);

    let ctx = if args.no_gpu {
        None
    } else {
        match GpuContext::new_headless() {
            Ok(ctx) => Some(ctx),
            Err(e @ GpuError::NoAdapter) => {
                eprintln!("warning: {e}; the gpu_ms column stays empty");
                None
            }
            Err(e) => return Err(e).context("opening the GPU"),
        }
    };
    let adapter = ctx.as_ref().map(|c| {
        let a = c.adapter_info();
        format!("{} ({:?})", a.name, a.backend)
    });

    // Progress: bakes, CPU points and GPU frames.
    let views = sweep::THETAS.len() as u64;
    let per_view = points.len() as u64 * (1 + u64::from(ctx.is_some()) * u64::from(frames + 1));
    let total = scenes.len() as u64 * ((bakes.len() + cone_maps.len()) as u64 + views * per_view)
        + if with_ground { points.len() as u64 } else { 0 };
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} {msg}")
            .context("progress style")?
            .progress_chars("=> "),
    );

    let mut rows = Vec::new();
    let mut auto = Vec::new();
    // Seconds spent baking, tracing on the CPU (with the exact ground truth), on the GPU.
    let mut phases = [0.0f64; 3];
    for spec in &scenes {
        let field = spec.load()?;
        // The bakes: one per direction grid, traced at the largest resolution the points
        // need; the smaller resolutions and both bit depths are derived from it
        // (`Bake::build_family`, byte-identical to their own bakes). Each set's `bake_ms` is
        // the time of the bake that produced it, shared with its siblings (`bake_sets`).
        let mut sets: Vec<(BakeSpec, DepthMapSet, f64, usize)> = Vec::new();
        let tb = Instant::now();
        let mut grids: Vec<(u32, u32)> = Vec::new();
        for b in &bakes {
            if !grids.contains(&(b.azimuth, b.polar)) {
                grids.push((b.azimuth, b.polar));
            }
        }
        for &(azimuth, polar) in &grids {
            let members: Vec<BakeSpec> = bakes
                .iter()
                .copied()
                .filter(|b| (b.azimuth, b.polar) == (azimuth, polar))
                .collect();
            let top = members.iter().map(|b| b.resolution).max().unwrap_or(32);
            let mut resolutions: Vec<u32> = members.iter().map(|b| b.resolution).collect();
            resolutions.sort_unstable();
            resolutions.dedup();
            let mut bits: Vec<BitDepth> = members.iter().map(|b| b.bits).collect();
            bits.dedup();
            bits.sort_by_key(|b| b.bits());
            bits.dedup();
            bar.set_message(format!("{}: baking {azimuth}x{polar} at {top}²", spec.name));
            let t = Instant::now();
            let family = Bake::new(args.depth_scale)
                .directions(azimuth, polar)
                .resolution(top)
                .oversample(args::default_oversample(top))
                .build_family(&field, &resolutions, &bits)
                .with_context(|| format!("{}: bake {azimuth}x{polar} at {top}²", spec.name))?;
            let ms = t.elapsed().as_secs_f64() * 1e3;
            for set in family {
                let spec_of = BakeSpec {
                    azimuth,
                    polar,
                    resolution: set.resolution,
                    bits: set.bits,
                };
                if members.contains(&spec_of) {
                    sets.push((spec_of, set, ms, members.len()));
                }
            }
            bar.inc(members.len() as u64);
        }
        // The min pyramid, where a point reads it: a few ms, the median of a few builds.
        let mut data = MethodData {
            depth_scale: args.depth_scale,
            ..MethodData::default()
        };
        let mut pyramid_ms = 0.0;
        if reads_pyramid {
            bar.set_message(format!("{}: min pyramid", spec.name));
            let mut builds = Vec::with_capacity(PYRAMID_BUILDS);
            for _ in 0..PYRAMID_BUILDS {
                let mut d = MethodData::default();
                let ms =
                    timed_add(&mut d, PYRAMID, &field, &data_settings).context("min pyramid")?;
                builds.push((ms, d.pyramid));
            }
            builds.sort_by(|a, b| a.0.total_cmp(&b.0));
            (pyramid_ms, data.pyramid) = builds.swap_remove(PYRAMID_BUILDS / 2);
        }
        // The safe starts of the default bake, where a point reads them; one build, timed once.
        let mut starts_ms = 0.0;
        if reads_starts {
            bar.set_message(format!("{}: safe starts", spec.name));
            starts_ms =
                timed_add(&mut data, SAFE_STARTS, &field, &data_settings).context("safe starts")?;
        }
        // The cone maps, each built by `MethodData` with its generator as the data settings'
        // `cone_generator`: one build each, timed once (0.05 s to 3 s here).
        let mut cones = Vec::new();
        for &(kind, generator) in &cone_maps {
            bar.set_message(format!(
                "{}: {} cone map ({} generator)",
                spec.name,
                kind.name(),
                generator.name()
            ));
            let settings = DataSettings {
                cone_generator: generator,
                ..data_settings.clone()
            };
            let mut d = MethodData::default();
            let reads = BakedData {
                cones: Some(kind),
                ..BakedData::NONE
            };
            let ms = timed_add(&mut d, reads, &field, &settings).context("cone map")?;
            let map = d.cones.or(d.relaxed_cones).context("cone map")?;
            cones.push(((kind, generator), map, ms));
            bar.inc(1);
        }
        let baked = SceneBaked {
            sets,
            data,
            pyramid_ms,
            starts_ms,
            cones,
        };
        phases[0] += tb.elapsed().as_secs_f64();
        let mut gpu = match &ctx {
            Some(ctx) => Some(gpu::GpuScene::new(
                ctx,
                spec.kind,
                &field,
                &baked,
                args.depth_scale,
            )?),
            None => None,
        };
        for &theta in &sweep::THETAS {
            bar.set_message(format!("{} θ {theta}: CPU", spec.name));
            let tc = Instant::now();
            let params = SceneParams::new(spec.kind, size.0, size.1)
                .with_view(0.0, theta)
                .with_depth_scale(args.depth_scale);
            let rays: Vec<ViewRay> = scene::pixel_rays(&params)
                .context("scene")?
                .into_iter()
                .flatten()
                .map(|p| p.ray)
                .collect();
            let exact_d: Vec<f64> = rays
                .par_iter()
                .map(|r| exact::first_hit(&field, r).d)
                .collect();
            let mut view_rows = Vec::with_capacity(points.len());
            for p in &points {
                let tracer = Tracer::with_precomputed(
                    &field,
                    args.depth_scale,
                    p.method,
                    baked.precomputed(p),
                )?;
                let per: Vec<(u32, u32, _, bool)> = rays
                    .par_iter()
                    .zip(exact_d.par_iter())
                    .map(|(r, &e)| {
                        let t = tracer.trace(r);
                        (
                            t.height_fetches,
                            t.depthmap_fetches,
                            Some(pixel_error_from(&field, r, t.hit_d, e)),
                            f64::from(t.hit_d) > e + PAST_TOLERANCE,
                        )
                    })
                    .collect();
                let n = per.len().max(1) as f64;
                let hf = per.iter().map(|x| u64::from(x.0)).sum::<u64>() as f64 / n;
                let df = per.iter().map(|x| u64::from(x.1)).sum::<u64>() as f64 / n;
                let errors: Vec<_> = per.iter().map(|x| x.2).collect();
                let e = summarise(&errors);
                let past = per.iter().filter(|x| x.3).count() as f64 / n;
                let cost = baked.cost(p);
                view_rows.push(Row {
                    scene: spec.name,
                    height_map: spec.height_map,
                    theta,
                    method: p.series,
                    params: p.params(),
                    // Each column empty where the method has no such registry parameter.
                    linear: p.value("linear"),
                    binary: p.value("binary"),
                    layers: p.value("max_layers"),
                    max_iterations: p.value("max_iterations"),
                    cone_steps: p.value("max_steps"),
                    min_step: p.min_step(),
                    cone_generator: p.cone_map().map(|c| c.1.name()),
                    dirs: p.bake.map(|b| format!("{}x{}", b.azimuth, b.polar)),
                    maps: p.bake.map(|b| b.resolution),
                    bits: p.bake.map(|b| b.bits.bits()),
                    relief_pixels: rays.len(),
                    mean_height_fetches: hf,
                    mean_depthmap_fetches: df,
                    mean_fetches: hf + df,
                    gpu_ms: None,
                    memory_bytes: cost.memory_bytes,
                    bake_ms: Some(cost.bake_ms),
                    bake_sets: cost.bake_sets,
                    mean_err_texels: e.mean_err_texels,
                    p99_err_texels: e.p99_err_texels,
                    wrong_surface_share: e.wrong_surface_share,
                    past_hit_share: past,
                });
                bar.inc(1);
            }
            phases[1] += tc.elapsed().as_secs_f64();
            if let Some(g) = gpu.as_mut() {
                bar.set_message(format!("{} θ {theta}: GPU", spec.name));
                let tg = Instant::now();
                let pts: Vec<(Method, usize, Option<&DepthMapSet>)> = points
                    .iter()
                    .map(|p| {
                        let set = baked.set_of(p);
                        (
                            p.method,
                            gpu::GpuScene::material_of(&baked, p),
                            set.map(|i| &baked.sets[i].1),
                        )
                    })
                    .collect();
                let ms =
                    g.time_points(size, (0.0, theta), args.depth_scale, &pts, frames, &|| {
                        bar.inc(1)
                    })?;
                for (row, ms) in view_rows.iter_mut().zip(ms) {
                    row.gpu_ms = Some(ms);
                }
                phases[2] += tg.elapsed().as_secs_f64();
            }
            rows.extend(view_rows);
        }
        if !args.no_auto {
            bar.set_message(format!("{}: Bake::auto", spec.name));
            let budget = if args.quick {
                AutoBudget::quick()
            } else {
                AutoBudget::default()
            };
            let budget = match spec.kind {
                // A plane is seen from 0° to grazing; the sphere shows every incidence.
                depthrelief::bake::scene::SceneKind::Plane
                | depthrelief::bake::scene::SceneKind::Ground => budget.with_theta_range(0.0, 85.0),
                depthrelief::bake::scene::SceneKind::Sphere => budget,
            };
            let t = Instant::now();
            let choice = Bake::auto(&field, args.depth_scale, &budget).map_err(|e| format!("{e}"));
            auto.push((spec.name, choice, t.elapsed().as_secs_f64()));
        }
    }
    let ground = if with_ground {
        let g = ground::run(
            ctx.as_ref(),
            &points,
            (args.ground_size, args.ground_size),
            args.depth_scale,
            args.ground_rate,
            frames,
            &|m: &str| {
                bar.set_message(m.to_owned());
                if !m.starts_with("ground: baking") && !m.starts_with("ground: the") {
                    bar.inc(1);
                }
            },
        )?;
        Some(g)
    } else {
        None
    };
    bar.finish_and_clear();

    let info = RunInfo {
        quick: args.quick,
        size,
        frames,
        depth_scale: args.depth_scale,
        adapter,
        seconds: t0.elapsed().as_secs_f64(),
        phases,
        auto,
        command: std::env::args().skip(1).collect::<Vec<_>>().join(" "),
    };
    let csv = report::csv(&rows)?;
    let svg = chart::svg(&rows)?;
    let png = chart::png(&rows)?;
    let mut md = report::markdown(&rows, &info);
    let ground_csv = match &ground {
        Some((g, gi)) => {
            md.push_str(&ground::markdown(g, gi));
            Some(ground::csv(g)?)
        }
        None => None,
    };
    let mut files: Vec<(&str, &[u8])> = vec![
        ("tradeoff.csv", csv.as_bytes()),
        ("tradeoff.svg", svg.as_bytes()),
        ("tradeoff.png", &png),
        ("report.md", md.as_bytes()),
    ];
    if let Some(g) = &ground_csv {
        files.push(("ground.csv", g.as_bytes()));
    }
    depthrelief::bake::atomic::write_set_atomic(&args.out, &files)
        .with_context(|| format!("--out {}", args.out.display()))?;
    let auto_s: f64 = info.auto.iter().map(|a| a.2).sum();
    eprintln!(
        "bakes {:.1} s, CPU traces {:.1} s, GPU {:.1} s, Bake::auto {auto_s:.1} s",
        phases[0], phases[1], phases[2]
    );
    if let Some((g, gi)) = &ground {
        eprintln!("ground: {} rows in {:.1} s", g.len(), gi.seconds);
    }
    eprintln!(
        "{} points in {:.1} s; wrote tradeoff.csv, tradeoff.svg, tradeoff.png, report.md{} to {}",
        rows.len(),
        info.seconds,
        if ground.is_some() { ", ground.csv" } else { "" },
        args.out.display()
    );
    Ok(())
}
