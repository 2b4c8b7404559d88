//! The sweep's ground scene: a floor to the horizon (`SceneKind::Ground`) tiled with the rocks,
//! every setting of every series that reads the registry's default baked data, traced at level
//! 0 and footprint-aware (`LodParams::for_method`), each frame measured against the supersampled
//! reference (colour error, charged fetches, wrong surface on the traced pixels), the two modes'
//! GPU frames alternated. Writes the rows of `ground.csv` and the report's ground section.

use anyhow::{Context, Result};
use depthrelief::bake::baked::{ConeGenerator, ConeKind, MinPyramid};
use depthrelief::bake::horizon::{supersampled_reference, visible_base, FrameScene};
use depthrelief::bake::lod::LodParams;
use depthrelief::bake::methods::{BakedData, DataSettings, MethodData, MethodId};
use depthrelief::bake::scene::{SceneKind, SceneParams};
use depthrelief::bake::shade;
use depthrelief::render::GpuContext;
use depthrelief_tools::ground::{measure, Figures, GpuTiming};
use serde::Serialize;
use std::fmt::Write as _;

use crate::sweep::{BakeSpec, PointSpec};

/// The shared scene whose height map the ground is tiled with.
pub const GROUND_MAP: &str = "rocks";
/// The name `--scenes` selects the ground section by.
pub const GROUND: &str = "ground";

/// One row of `ground.csv`: one setting of one series, at level 0 or footprint-aware.
#[derive(Clone, Debug, Serialize)]
pub struct GroundRow {
    pub series: &'static str,
    pub params: String,
    pub footprint_aware: bool,
    /// The fade start of the footprint-aware mode (`LodParams::for_method`); empty at level 0.
    pub fade_start: Option<f32>,
    pub relief_pixels: usize,
    pub mean_fetches: f64,
    /// Height and baked-data fetches charged by 8-lane groups (each lane pays its group's
    /// longest), per relief pixel.
    pub charged_8: f64,
    /// The same for 32-lane groups.
    pub charged_32: f64,
    /// Mean absolute linear colour difference from the supersampled reference over relief
    /// pixels.
    pub colour_error_mean: f64,
    pub colour_error_p99: f64,
    /// Share of the traced pixels (not faded out) off the exact hit of level 0.
    pub wrong_surface_share: f64,
    /// Share of relief pixels faded to the level's normal-mapped plane (nothing traced).
    pub faded_share: f64,
    pub mean_level: f64,
    pub gpu_ms: Option<f64>,
}

/// What the report says of the run besides the rows.
pub struct GroundInfo {
    pub height_map: &'static str,
    pub size: (u32, u32),
    pub rate: u32,
    pub rounds: u32,
    pub seconds: f64,
}

/// Whether `p` reads only the registry's default baked data (the default bake where it reads
/// depth maps): the ground section bakes once, so points on other bakes are left to the views.
fn on_default_data(p: &PointSpec) -> bool {
    p.bake.is_none_or(|b| b == BakeSpec::DEFAULT)
}

/// The ground rows of `points` (those on the default data) at `size` against the `rate` ×
/// `rate` reference, with GPU ms of `rounds` alternated rounds where `ctx` is given. `tick` is
/// called once per point.
///
/// # Errors
/// The rocks cannot be loaded, a bake or a trace fails, the GPU fails.
pub fn run(
    ctx: Option<&GpuContext>,
    points: &[PointSpec],
    size: (u32, u32),
    depth_scale: f32,
    rate: u32,
    rounds: u32,
    tick: &dyn Fn(&str),
) -> Result<(Vec<GroundRow>, GroundInfo)> {
    let t0 = std::time::Instant::now();
    let spec = depthrelief_tools::scenes::select(&[GROUND_MAP])?
        .into_iter()
        .next()
        .context("the ground's height map")?;
    let field = spec.load()?;
    let params = SceneParams::new(SceneKind::Ground, size.0, size.1).with_depth_scale(depth_scale);
    let scene = FrameScene {
        params,
        field: &field,
        light_world: shade::default_light(),
    };
    let points: Vec<&PointSpec> = points.iter().filter(|p| on_default_data(p)).collect();
    let ids: Vec<MethodId> = points.iter().map(|p| p.method.id()).collect();
    tick("ground: baking");
    // The lowest fade start of `LodParams::for_method` (the default's) sets the base of the
    // visible means, so one build serves every method.
    let settings = DataSettings::new(depth_scale);
    let data = MethodData::build_for(ids, &field, &settings)?
        .with_lod(&field, visible_base(&field, &LodParams::default()));
    // The same data with the original generator's relaxed cones, where a point reads them.
    let original = if points
        .iter()
        .any(|p| p.cone_map() == Some((ConeKind::Relaxed, ConeGenerator::Original)))
    {
        let mut d = data.clone();
        d.relaxed_cones = None;
        let reads = BakedData {
            cones: Some(ConeKind::Relaxed),
            ..BakedData::NONE
        };
        let settings = DataSettings {
            cone_generator: ConeGenerator::Original,
            ..settings.clone()
        };
        d.add(reads, &field, &settings)?;
        Some(d)
    } else {
        None
    };
    tick(&format!("ground: the {rate} x {rate} reference"));
    let pyramid = data
        .pyramid
        .clone()
        .unwrap_or_else(|| MinPyramid::build(&field));
    let reference = supersampled_reference(&scene, &pyramid, rate)?;
    let relief_pixels = reference.coverage.iter().filter(|c| **c > 0.0).count();

    // Each row with its point's index, to put them back in the points' order.
    let mut rows: Vec<(usize, GroundRow)> = Vec::with_capacity(2 * points.len());
    for (which, d) in [(false, Some(&data)), (true, original.as_ref())] {
        let Some(d) = d else { continue };
        let lod_data = d.lod_data().context("footprint-aware data")?;
        let mut timing = match ctx {
            Some(c) => Some(GpuTiming::new(c, &field, d, &params, &lod_data)?),
            None => None,
        };
        let mine = points.iter().enumerate().filter(|(_, p)| {
            (p.cone_map() == Some((ConeKind::Relaxed, ConeGenerator::Original))) == which
        });
        for (k, p) in mine {
            let tracer = d.tracer(&field, p.method)?;
            let lod = LodParams::for_method(p.method.id());
            let ms = match timing.as_mut() {
                Some(t) => Some(t.time(&p.method, (&lod, &lod_data), rounds)?),
                None => None,
            };
            for with in [false, true] {
                let l = with.then_some((&lod, &lod_data));
                let (_, f) = measure(&scene, &tracer, l, &reference)?;
                rows.push((
                    k,
                    row(p, with.then_some(lod.fade_start), relief_pixels, &f, ms),
                ));
            }
            tick(&format!("ground: {} {}", p.series, p.params()));
        }
    }
    // Back in the points' order (the original generator's points were measured last); the
    // sort is stable, so each point's level-0 row stays before its footprint-aware one.
    rows.sort_by_key(|r| r.0);
    let rows: Vec<GroundRow> = rows.into_iter().map(|r| r.1).collect();
    let info = GroundInfo {
        height_map: spec.height_map,
        size,
        rate,
        rounds,
        seconds: t0.elapsed().as_secs_f64(),
    };
    Ok((rows, info))
}

fn row(
    p: &PointSpec,
    fade_start: Option<f32>,
    relief_pixels: usize,
    f: &Figures,
    ms: Option<(f64, f64)>,
) -> GroundRow {
    GroundRow {
        series: p.series,
        params: p.params(),
        footprint_aware: fade_start.is_some(),
        fade_start,
        relief_pixels,
        mean_fetches: f.mean_fetches,
        charged_8: f.charged_8,
        charged_32: f.charged_32,
        colour_error_mean: f.colour_error_mean,
        colour_error_p99: f.colour_error_p99,
        wrong_surface_share: f.wrong_surface_share,
        faded_share: f.faded_share,
        mean_level: f.mean_level,
        gpu_ms: ms.map(|m| if fade_start.is_some() { m.1 } else { m.0 }),
    }
}

/// `ground.csv`.
///
/// # Errors
/// A row that does not serialise.
pub fn csv(rows: &[GroundRow]) -> Result<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r).context("ground.csv")?;
    }
    let bytes = w.into_inner().context("ground.csv")?;
    String::from_utf8(bytes).context("ground.csv")
}

/// `a / b` to three places, empty where `b` is not positive.
fn ratio(a: f64, b: f64) -> String {
    if b > 0.0 {
        format!("{:.3}", a / b)
    } else {
        "–".into()
    }
}

fn ms(x: Option<f64>) -> String {
    x.map_or("–".into(), |m| format!("{m:.2}"))
}

/// The report's ground section: per series, the cheapest setting (charged by 8-lane groups)
/// of each mode whose colour error is within that of the series' most accurate setting at level
/// 0, then every setting with its two modes side by side.
pub fn markdown(rows: &[GroundRow], info: &GroundInfo) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "## The ground scene (footprint-aware tracing)\n\nA floor to the horizon (camera 1.7 \
         above the plane, 15° below the horizon, vertical field of view 60°) tiled with {}, \
         {}×{} pixels, {:.0} s. Every setting of the sweep that reads the registry's default \
         baked data, traced at level 0 and footprint-aware at `LodParams::for_method` \
         (`docs/method.md` §11). Colour error: mean absolute linear difference against the {r} × \
         {r} supersampled reference over relief pixels. Fetches: height and baked data, charged \
         by 8-lane groups (every lane pays its group's longest). Wrong: traced pixels (not \
         faded out) off the exact hit of level 0; the exact methods trace level 0 and must stay \
         on it, the searching methods trace their level's surface and leave it by design. GPU \
         ms: medians of {} rounds alternating the \
         two modes. `docs/horizon` has the flicker along a dolly.\n",
        info.height_map,
        info.size.0,
        info.size.1,
        info.seconds,
        info.rounds,
        r = info.rate,
    );
    let mut series: Vec<&'static str> = Vec::new();
    for r in rows {
        if !series.contains(&r.series) {
            series.push(r.series);
        }
    }
    let pairs = |name: &str| -> Vec<(&GroundRow, &GroundRow)> {
        let of: Vec<&GroundRow> = rows.iter().filter(|r| r.series == name).collect();
        of.chunks(2)
            .filter_map(|c| match c {
                [a, b] if !a.footprint_aware && b.footprint_aware => Some((*a, *b)),
                _ => None,
            })
            .collect()
    };

    let _ = writeln!(
        s,
        "### The cheapest setting at equal colour error\n\nPer series, the target is the \
         colour error of its most accurate setting at level 0; the cheapest setting of each \
         mode (fetches charged by 8 lanes) within 5 % of it.\n"
    );
    let _ = writeln!(
        s,
        "| series | target error | level 0: setting | fetches | GPU ms | footprint-aware: \
         setting | fetches | error | GPU ms | fetches with / without |"
    );
    let _ = writeln!(
        s,
        "| --- | ---: | --- | ---: | ---: | --- | ---: | ---: | ---: | ---: |"
    );
    for name in &series {
        let ps = pairs(name);
        let Some(target) = ps
            .iter()
            .map(|p| p.0.colour_error_mean)
            .min_by(f64::total_cmp)
        else {
            continue;
        };
        let within = 1.05 * target;
        let cheapest = |on: bool| {
            ps.iter()
                .map(|p| if on { p.1 } else { p.0 })
                .filter(|r| r.colour_error_mean <= within)
                .min_by(|a, b| a.charged_8.total_cmp(&b.charged_8))
        };
        let (Some(off), on) = (cheapest(false), cheapest(true)) else {
            continue;
        };
        let on_cells = on.map_or("none within it | – | – | –".into(), |r| {
            format!(
                "`{}` | {:.2} | {:.5} | {}",
                r.params,
                r.charged_8,
                r.colour_error_mean,
                ms(r.gpu_ms)
            )
        });
        let _ = writeln!(
            s,
            "| {name} | {target:.5} | `{}` | {:.2} | {} | {on_cells} | {} |",
            off.params,
            off.charged_8,
            ms(off.gpu_ms),
            on.map_or("–".into(), |r| ratio(r.charged_8, off.charged_8)),
        );
    }

    let _ = writeln!(
        s,
        "\n### Every setting, level 0 and footprint-aware\n\n| series | setting | fetches | \
         error | GPU ms | footprint-aware: fetches | error | wrong | faded | mean level | GPU ms \
         | fetches with / without | error with / without | GPU with / without |"
    );
    let _ = writeln!(
        s,
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"
    );
    for name in &series {
        for (off, on) in pairs(name) {
            let _ = writeln!(
                s,
                "| {name} | `{}` | {:.2} | {:.5} | {} | {:.2} | {:.5} | {:.3} % | {:.1} % | \
                 {:.2} | {} | {} | {} | {} |",
                off.params,
                off.charged_8,
                off.colour_error_mean,
                ms(off.gpu_ms),
                on.charged_8,
                on.colour_error_mean,
                100.0 * on.wrong_surface_share,
                100.0 * on.faded_share,
                on.mean_level,
                ms(on.gpu_ms),
                ratio(on.charged_8, off.charged_8),
                ratio(on.colour_error_mean, off.colour_error_mean),
                match (on.gpu_ms, off.gpu_ms) {
                    (Some(a), Some(b)) => ratio(a, b),
                    _ => "–".into(),
                },
            );
        }
    }
    let _ = writeln!(s);
    s
}
