//! `start_bound`: how much a better start could save `depthmap-exact`. The min-pyramid walk of
//! `depthmap-exact` (`docs/method.md` §9) run on the CPU reference, once from the baked safe
//! start and once from each of several *oracle* starts, `F ×` the exact hit depth (known only
//! because the exact intersector ran first: no bake can give it), each with the method's start
//! level and with level 0. Prints mean fetches per relief pixel (every texture instruction: the
//! start's one, the pyramid blocks, the leaf cells) and the fetches charged by lavapipe's
//! 8-lane groups (`RayRecord::group_fetches`), the figure its time follows.
//!
//! ```text
//! cargo run --release -p depthrelief-tools --bin start_bound -- --scene plane \
//!     --height assets/gray_rocks_disp_512.png --view 30,60
//! ```
//!
//! See this tool's `README.md`. Every walk is exact (a start in front of the hit), so
//! the rows differ only in cost: they price starts at a given closeness to the hit, however
//! they were found.

use anyhow::{bail, Context, Result};
use clap::Parser;
use depthrelief::bake::baked::{MinPyramid, SafeStarts};
use depthrelief::bake::exact;
use depthrelief::bake::methods::depthmap_exact::{exact_start_level, trace_depthmap_exact};
use depthrelief::bake::methods::maxmip::{walk_pyramid, Climb};
use depthrelief::bake::methods::{DepthMapExactParams, Trace};
use depthrelief::bake::record::{RayRecord, SIMD_GROUP_8};
use depthrelief::bake::scene::{self, SceneKind, SceneParams};
use depthrelief::bake::{BitDepth, Directions, HeightField, ViewRay};
use depthrelief_tools::args::{self, parse_dirs, HeightSource};
use rayon::prelude::*;

/// What a better start could save the `depthmap-exact` walk (CPU, oracle starts).
#[derive(Debug, Parser)]
#[command(name = "start_bound")]
struct Args {
    /// Height map: a PNG or OpenEXR file, or `builtin:NAME`.
    #[arg(long, default_value = "builtin:pyramids", value_parser = args::parse_height)]
    height: HeightSource,
    /// Read the height map file as depth (white = deep).
    #[arg(long)]
    depth_input: bool,
    /// Scene: plane or sphere.
    #[arg(long, default_value = "sphere")]
    scene: String,
    /// View angles in degrees, AZ,THETA (the scene's default when absent).
    #[arg(long, value_name = "AZ,THETA", value_parser = args::parse_angles, allow_hyphen_values = true)]
    view: Option<(f32, f32)>,
    /// Image side in pixels (square).
    #[arg(long, default_value_t = 512)]
    size: u32,
    /// Relief depth in uv units.
    #[arg(long, default_value_t = 0.1, value_parser = args::parse_depth_scale)]
    depth_scale: f32,
    /// Safe starts: direction cells, azimuth x polar.
    #[arg(long, default_value = "32x16", value_parser = parse_dirs)]
    dirs: args::Dirs,
    /// Safe starts: entry blocks R x R.
    #[arg(long, default_value_t = 32)]
    maps: u32,
    /// Oracle fractions F of the exact hit depth, comma-separated, each in (0, 1).
    #[arg(long, default_value = "0.8,0.9,0.95,0.99", value_delimiter = ',')]
    fractions: Vec<f32>,
}

/// One row: mean fetches and 8-lane-charged fetches per relief pixel, and the mean start as a
/// share of the hit depth.
struct Row {
    start: String,
    level: &'static str,
    mean: f64,
    charged: f64,
    start_share: f64,
}

/// The walk's cost over every pixel: `walk` traces a ray given its exact hit depth and returns
/// the trace and the depth it started from. Returns the mean fetches, the fetches charged by
/// 8-lane groups and the mean start / hit over the rays that hit below depth 0.
fn measure(
    rays: &[Option<ViewRay>],
    size: u32,
    hits: &[f32],
    walk: impl Fn(&ViewRay, f32) -> (Trace, f32) + Sync,
) -> (f64, f64, f64) {
    let traces: Vec<Option<(Trace, f32)>> = rays
        .par_iter()
        .zip(hits.par_iter())
        .map(|(r, &hit)| r.as_ref().map(|r| walk(r, hit)))
        .collect();
    let mut record = RayRecord::new(size, size);
    let (mut sum, mut share, mut n, mut n_share) = (0u64, 0.0f64, 0u64, 0u64);
    for (i, (r, t)) in rays.iter().zip(&traces).enumerate() {
        if let (Some(r), Some((t, start))) = (r, t) {
            record.set(i, r, t.hit_d, t.height_fetches, t.depthmap_fetches);
            sum += u64::from(t.height_fetches + t.depthmap_fetches);
            n += 1;
            if hits[i] > 0.0 {
                share += f64::from(*start / hits[i]);
                n_share += 1;
            }
        }
    }
    let mean = sum as f64 / n.max(1) as f64;
    (
        mean,
        record.group_fetches(SIMD_GROUP_8),
        share / n_share.max(1) as f64,
    )
}

fn main() -> Result<()> {
    let args = Args::parse();
    for &f in &args.fractions {
        if !(f > 0.0 && f < 1.0) {
            bail!("--fractions: {f} is not in (0, 1)");
        }
    }
    let kind = SceneKind::from_name(&args.scene)
        .with_context(|| format!("--scene {}: expected plane or sphere", args.scene))?;
    let view = args.view.unwrap_or_else(|| kind.default_view());
    let field: HeightField = args.height.load(args.depth_input)?;
    let params = SceneParams::new(kind, args.size, args.size)
        .with_view(view.0, view.1)
        .with_depth_scale(args.depth_scale);
    let rays: Vec<Option<ViewRay>> = scene::pixel_rays(&params)
        .with_context(|| {
            format!(
                "--size {} --view {},{} --depth-scale {}",
                args.size, view.0, view.1, args.depth_scale
            )
        })?
        .into_iter()
        .map(|p| p.map(|p| p.ray))
        .collect();
    let pyramid = MinPyramid::build(&field);
    let starts = SafeStarts::build(
        &field,
        args.depth_scale,
        Directions::new(args.dirs.azimuth, args.dirs.polar),
        args.maps,
        BitDepth::Eight,
    )
    .context("safe starts (--dirs, --maps)")?;
    let hits: Vec<f32> = rays
        .par_iter()
        .map(|r| {
            r.as_ref()
                .map_or(0.0, |r| exact::first_hit(&field, r).d as f32)
        })
        .collect();
    let dme = DepthMapExactParams::default();
    let (w, h) = (field.width() as f32, field.height() as f32);
    let own_level = |r: &ViewRay| exact_start_level(r.slope.x * w, r.slope.y * h, pyramid.top());
    // The oracle walk: as `trace_depthmap_exact`, its start F × the hit, one fetch for it.
    let oracle = |r: &ViewRay, start: f32, level: u32| {
        let mut t = walk_pyramid(
            &field,
            &pyramid,
            r,
            0.0,
            (start, 1.0),
            level,
            Climb::Roomy,
            dme.max_iterations,
        );
        t.depthmap_fetches += 1;
        t
    };

    let mut rows = Vec::new();
    let (mean, charged, start_share) = measure(&rays, args.size, &hits, |r, _| {
        let t = trace_depthmap_exact(&field, &pyramid, &starts, r, args.depth_scale, dme);
        (t, starts.fetch(r.entry, r.tangent_dir(args.depth_scale)))
    });
    rows.push(Row {
        start: "the safe start (baked)".into(),
        level: "footprint − 4",
        mean,
        charged,
        start_share,
    });
    for &f in &args.fractions {
        for (level_name, zero) in [("footprint − 4", false), ("0", true)] {
            let (mean, charged, start_share) = measure(&rays, args.size, &hits, |r, hit| {
                let start = f * hit;
                let level = if zero { 0 } else { own_level(r) };
                (oracle(r, start, level), start)
            });
            rows.push(Row {
                start: format!("oracle {f} × hit"),
                level: level_name,
                mean,
                charged,
                start_share,
            });
        }
    }

    println!(
        "{} on the {} at view {},{}, {}², depth scale {}; safe starts {}x{} cells at {}²",
        args.height.name(),
        kind.name(),
        view.0,
        view.1,
        args.size,
        args.depth_scale,
        args.dirs.azimuth,
        args.dirs.polar,
        args.maps
    );
    println!();
    println!("| start | start level | start / hit | fetches | charged by 8-lane groups |");
    println!("| --- | --- | --- | --- | --- |");
    for r in rows {
        println!(
            "| {} | {} | {:.2} | {:.2} | {:.2} |",
            r.start, r.level, r.start_share, r.mean, r.charged
        );
    }
    Ok(())
}
