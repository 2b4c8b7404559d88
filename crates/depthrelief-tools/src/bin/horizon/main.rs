//! `horizon`: every method on the ground scene (a floor to the horizon), with and without
//! footprint-aware tracing, measured on the CPU reference against the supersampled reference:
//! fetches (mean and charged by 8- and 32-lane groups), colour error (mean and p99 over relief
//! pixels, linear), flicker along a slow dolly (minus the reference's own), wrong surface
//! against the exact hit of the surface the method traces, the mean level.
//!
//! ```text
//! cargo run --release -p depthrelief-tools --bin horizon -- --out docs/horizon
//! ```
//!
//! Writes `horizon.json` and `horizon.md` into `--out` (all-or-nothing). See this tool's
//! `README.md`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Parser;
use depthrelief::bake::atomic::write_set_atomic;
use depthrelief::bake::baked::MinPyramid;
use depthrelief::bake::horizon::{
    dolly, flicker, reference_flicker, render_frame, supersampled_reference, visible_base, Frame,
    FrameScene,
};
use depthrelief::bake::lod::LodParams;
use depthrelief::bake::methods::{DataSettings, MethodData, MethodId};
use depthrelief::bake::scene::{SceneKind, SceneParams};
use depthrelief::bake::shade;
use depthrelief_tools::args::{parse_height, HeightSource};
use depthrelief_tools::ground::{measure, GpuTiming};
use serde::Serialize;

/// Every method on the ground scene, with and without footprint-aware tracing.
#[derive(Debug, Parser)]
#[command(name = "horizon", version)]
struct Args {
    /// Folder for horizon.json and horizon.md.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Height map: a PNG (8/16-bit) or OpenEXR file (height convention), or `builtin:NAME`.
    #[arg(long, value_name = "FILE|builtin:NAME", default_value = "assets/gray_rocks_disp_512.png", value_parser = parse_height)]
    height: HeightSource,
    /// Read the height map file as depth (white = deep).
    #[arg(long)]
    depth_input: bool,
    /// Image side, pixels (square).
    #[arg(long, default_value_t = 512)]
    size: u32,
    /// Relief depth in uv units.
    #[arg(long, default_value_t = 0.1)]
    depth_scale: f32,
    /// Supersampling of the still reference: N x N rays per pixel.
    #[arg(long, value_name = "N", default_value_t = 8)]
    rate: u32,
    /// Frames of the dolly (0: no flicker figures).
    #[arg(long, value_name = "N", default_value_t = 16)]
    frames: u32,
    /// Supersampling of the dolly's reference frames.
    #[arg(long, value_name = "N", default_value_t = 4)]
    flicker_rate: u32,
    /// The dolly's step per frame, world units (tiles).
    #[arg(long, default_value_t = 1.0 / 256.0)]
    dolly_step: f32,
    /// Only these methods (registry names), comma-separated; default every GPU method.
    #[arg(long, value_delimiter = ',')]
    methods: Vec<String>,
    /// Level bias (levels added to log2 of the footprint).
    #[arg(long, default_value_t = LodParams::default().bias, allow_negative_numbers = true)]
    lod_bias: f32,
    /// Level at which the relief starts to fade to the level's normal-mapped plane [default:
    /// each method's, `LodParams::for_method`].
    #[arg(long)]
    fade_start: Option<f32>,
    /// Levels over which it fades.
    #[arg(long, default_value_t = LodParams::default().fade_width)]
    fade_width: f32,
    /// Also measure every method footprint-aware at each of these fade starts (fetches and
    /// colour error, no dolly) and write them into fade.md and fade.json.
    #[arg(long, value_delimiter = ',', value_name = "L,L,...")]
    fade_sweep: Vec<f32>,
    /// GPU frame time with and without, alternated rounds (0: none; needs an adapter).
    #[arg(long, value_name = "N", default_value_t = 0)]
    gpu_rounds: u32,
}

/// One method, one mode.
#[derive(Debug, Serialize)]
struct Row {
    method: String,
    lod: bool,
    /// The fade start of the footprint-aware mode (none without).
    fade_start: Option<f32>,
    mean_fetches: f64,
    charged_8: f64,
    charged_32: f64,
    colour_error_mean: f64,
    colour_error_p99: f64,
    flicker: Option<f64>,
    wrong_surface_share: f64,
    faded_share: f64,
    lod_mean_level: f64,
    trace_ms: f64,
    /// Median GPU ms of the mode's frames, alternated with the other mode's.
    gpu_ms: Option<f64>,
}

#[derive(Debug, Serialize)]
struct Report {
    height_map: String,
    size: u32,
    depth_scale: f32,
    view: (f32, f32),
    reference_rate: u32,
    relief_pixels: usize,
    frames: u32,
    flicker_rate: u32,
    dolly_step: f32,
    reference_flicker: Option<f64>,
    gpu_adapter: Option<String>,
    gpu_rounds: u32,
    lod: LodReport,
    rows: Vec<Row>,
}

#[derive(Debug, Serialize)]
struct LodReport {
    bias: f32,
    /// `--fade-start` where given; otherwise each method's (the rows' `fade_start`).
    fade_start: Option<f32>,
    fade_width: f32,
}

/// One point of `--fade-sweep`.
#[derive(Debug, Serialize)]
struct FadePoint {
    method: String,
    fade_start: f32,
    charged_8: f64,
    colour_error_mean: f64,
    /// Against the same method without footprint-aware tracing.
    charged_ratio: f64,
    error_ratio: f64,
}

fn methods(only: &[String]) -> Result<Vec<MethodId>> {
    if only.is_empty() {
        return Ok(MethodId::gpu_methods());
    }
    only.iter()
        .map(|n| n.parse::<MethodId>().map_err(anyhow::Error::from))
        .collect()
}

fn main() -> Result<()> {
    let args = Args::parse();
    let field = args.height.load(args.depth_input)?;
    let ids = methods(&args.methods)?;
    let lod_of = |id: MethodId, fade_start: Option<f32>| LodParams {
        bias: args.lod_bias,
        fade_start: fade_start.unwrap_or_else(|| LodParams::for_method(id).fade_start),
        fade_width: args.fade_width,
    };
    for id in &ids {
        lod_of(*id, args.fade_start)
            .validate()
            .context("--lod-bias, --fade-start, --fade-width")?;
    }
    for &f in &args.fade_sweep {
        lod_of(ids[0], Some(f)).validate().context("--fade-sweep")?;
    }
    // The visible means serve every fade start measured: their base is the lowest's.
    let lowest = ids
        .iter()
        .map(|id| lod_of(*id, args.fade_start))
        .chain(args.fade_sweep.iter().map(|f| lod_of(ids[0], Some(*f))))
        .min_by(|a, b| a.fade_start.total_cmp(&b.fade_start))
        .context("--methods: none")?;
    let params = SceneParams::new(SceneKind::Ground, args.size, args.size)
        .with_depth_scale(args.depth_scale);
    params.validate().context("scene")?;
    let scene = FrameScene {
        params,
        field: &field,
        light_world: shade::default_light(),
    };
    eprintln!("horizon: baking {} methods' data", ids.len());
    let settings = DataSettings::new(args.depth_scale);
    let data = MethodData::build_for(ids.iter().copied(), &field, &settings)?
        .with_lod(&field, visible_base(&field, &lowest));
    let lod_data = data.lod_data().context("footprint-aware data")?;
    let pyramid = match &data.pyramid {
        Some(p) => p.clone(),
        None => MinPyramid::build(&field),
    };
    eprintln!("horizon: reference {0} x {0}", args.rate);
    let reference = supersampled_reference(&scene, &pyramid, args.rate)?;
    let path = dolly(&params, args.frames, args.dolly_step);
    let reference_flicker = if args.frames >= 2 {
        eprintln!("horizon: dolly reference, {} frames", args.frames);
        Some(reference_flicker(
            &scene,
            &path,
            &pyramid,
            args.flicker_rate,
        )?)
    } else {
        None
    };
    let ctx = if args.gpu_rounds > 0 {
        Some(depthrelief::render::GpuContext::new_headless().context("--gpu-rounds")?)
    } else {
        None
    };
    let mut timing = match &ctx {
        Some(ctx) => Some(GpuTiming::new(ctx, &field, &data, &params, &lod_data)?),
        None => None,
    };
    let mut rows = Vec::new();
    for id in &ids {
        let method = id.default_method();
        let tracer = data.tracer(&field, method)?;
        let lod = lod_of(*id, args.fade_start);
        let gpu_ms = match &mut timing {
            Some(t) => {
                let ms = t.time(&method, (&lod, &lod_data), args.gpu_rounds)?;
                eprintln!(
                    "horizon: {:<15} GPU {:.2} ms without, {:.2} ms with",
                    id.name(),
                    ms.0,
                    ms.1
                );
                Some(ms)
            }
            None => None,
        };
        for with in [false, true] {
            let l = with.then_some((&lod, &lod_data));
            let (_, fig) = measure(&scene, &tracer, l, &reference)?;
            let flick = match reference_flicker {
                Some(rf) => {
                    let frames: Vec<Frame> = path
                        .iter()
                        .map(|p| {
                            render_frame(
                                &FrameScene {
                                    params: *p,
                                    ..scene
                                },
                                &tracer,
                                l,
                            )
                        })
                        .collect::<Result<_, _>>()?;
                    Some(flicker(&frames)? - rf)
                }
                None => None,
            };
            eprintln!(
                "horizon: {:<15} lod {:<5} fetches {:7.2} (8-lane {:7.2}) colour error {:.5} p99 {:.4} flicker {} wrong {:.3} % level {:.2}",
                id.name(),
                with,
                fig.mean_fetches,
                fig.charged_8,
                fig.colour_error_mean,
                fig.colour_error_p99,
                flick.map_or("-".to_owned(), |f| format!("{f:.5}")),
                100.0 * fig.wrong_surface_share,
                fig.mean_level
            );
            rows.push(Row {
                method: id.name().to_owned(),
                lod: with,
                fade_start: with.then_some(lod.fade_start),
                mean_fetches: fig.mean_fetches,
                charged_8: fig.charged_8,
                charged_32: fig.charged_32,
                colour_error_mean: fig.colour_error_mean,
                colour_error_p99: fig.colour_error_p99,
                flicker: flick,
                wrong_surface_share: fig.wrong_surface_share,
                faded_share: fig.faded_share,
                lod_mean_level: fig.mean_level,
                trace_ms: fig.trace_ms,
                gpu_ms: gpu_ms.map(|ms| if with { ms.1 } else { ms.0 }),
            });
        }
    }
    let relief_pixels = (0..reference.coverage.len())
        .filter(|&i| reference.is_relief(i))
        .count();
    let report = Report {
        height_map: args.height.name(),
        size: args.size,
        depth_scale: args.depth_scale,
        view: SceneKind::Ground.default_view(),
        reference_rate: args.rate,
        relief_pixels,
        frames: args.frames,
        flicker_rate: args.flicker_rate,
        dolly_step: args.dolly_step,
        reference_flicker,
        gpu_adapter: timing.as_ref().map(|t| t.adapter.clone()),
        gpu_rounds: args.gpu_rounds,
        lod: LodReport {
            bias: args.lod_bias,
            fade_start: args.fade_start,
            fade_width: args.fade_width,
        },
        rows,
    };
    let mut sweep = Vec::new();
    for id in &ids {
        if args.fade_sweep.is_empty() {
            break;
        }
        let tracer = data.tracer(&field, id.default_method())?;
        let off = report
            .rows
            .iter()
            .find(|r| r.method == id.name() && !r.lod)
            .context("a row without footprint-aware tracing")?;
        for &f in &args.fade_sweep {
            let lod = lod_of(*id, Some(f));
            let (_, fig) = measure(&scene, &tracer, Some((&lod, &lod_data)), &reference)?;
            let (charged_8, err) = (fig.charged_8, fig.colour_error_mean);
            eprintln!(
                "horizon: {:<15} fade start {f:4.1}: 8-lane {charged_8:7.2}, colour error {err:.5}",
                id.name()
            );
            sweep.push(FadePoint {
                method: id.name().to_owned(),
                fade_start: f,
                charged_8,
                colour_error_mean: err,
                charged_ratio: charged_8 / off.charged_8.max(f64::MIN_POSITIVE),
                error_ratio: err / off.colour_error_mean.max(f64::MIN_POSITIVE),
            });
        }
    }
    let mut json = serde_json::to_vec_pretty(&report).context("encoding horizon.json")?;
    json.push(b'\n');
    let md = markdown(&report);
    let mut files: Vec<(&str, Vec<u8>)> =
        vec![("horizon.json", json), ("horizon.md", md.into_bytes())];
    if !sweep.is_empty() {
        let mut j = serde_json::to_vec_pretty(&sweep).context("encoding fade.json")?;
        j.push(b'\n');
        files.push(("fade.json", j));
        files.push(("fade.md", fade_markdown(&report, &sweep).into_bytes()));
    }
    std::fs::create_dir_all(&args.out).with_context(|| format!("--out {}", args.out.display()))?;
    let refs: Vec<(&str, &[u8])> = files.iter().map(|(n, b)| (*n, b.as_slice())).collect();
    write_set_atomic(&args.out, &refs)
        .with_context(|| format!("writing into {}", args.out.display()))?;
    println!(
        "horizon: {} rows -> {}",
        report.rows.len(),
        args.out.display()
    );
    Ok(())
}

fn markdown(r: &Report) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "# Relief to the horizon\n\nGenerated by `cargo run --release -p depthrelief-tools --bin horizon`. Ground scene (camera {} above the plane, {}° below the horizon, vertical field of view {}°), {} at depth scale {}, {}² pixels, CPU reference. Colour error: mean absolute linear difference over R, G, B against the {r2} × {r2} supersampled reference, over the {} relief pixels. Flicker: mean absolute frame-to-frame change over a dolly of {} frames of {} tiles each, minus the reference's own ({} × {} rays per pixel; {}). Footprint-aware: bias {}, fade from level {} over {} levels. Wrong surface: against the exact hit of the ray traced (level 0).\n\n",
        depthrelief::bake::scene::GROUND_EYE_HEIGHT,
        r.view.1,
        depthrelief::bake::scene::GROUND_FOV_DEG,
        r.height_map,
        r.depth_scale,
        r.size,
        r.relief_pixels,
        r.frames,
        r.dolly_step,
        r.flicker_rate,
        r.flicker_rate,
        r.reference_flicker
            .map_or("not measured".to_owned(), |f| format!("reference flicker {f:.5}")),
        r.lod.bias,
        r.lod.fade_start.map_or_else(
            || "`LodParams::for_method` (the column fade start)".to_owned(),
            |f| f.to_string()
        ),
        r.lod.fade_width,
        r2 = r.reference_rate,
    ));
    if let Some(a) = &r.gpu_adapter {
        s.push_str(&format!(
            "GPU: `{a}`, median ms of {} rounds, the two modes' frames alternated.\n\n",
            r.gpu_rounds
        ));
    }
    s.push_str("| method | fade start | fetches | charged (8 lanes) | charged (32 lanes) | colour error | p99 | flicker | wrong surface | mean level | GPU ms | with / without (8 lanes) | error with / without | flicker with / without | GPU with / without |\n");
    s.push_str("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n");
    for pair in r.rows.chunks(2) {
        let [off, on] = pair else { continue };
        for row in [off, on] {
            let ratio = |a: f64, b: f64| {
                if b > 0.0 {
                    format!("{:.3}", a / b)
                } else {
                    "-".into()
                }
            };
            let (rf, re, rfl, rg) = if row.lod {
                (
                    ratio(on.charged_8, off.charged_8),
                    ratio(on.colour_error_mean, off.colour_error_mean),
                    match (on.flicker, off.flicker) {
                        (Some(a), Some(b)) => ratio(a, b),
                        _ => "-".into(),
                    },
                    match (on.gpu_ms, off.gpu_ms) {
                        (Some(a), Some(b)) => ratio(a, b),
                        _ => "-".into(),
                    },
                )
            } else {
                (String::new(), String::new(), String::new(), String::new())
            };
            s.push_str(&format!(
                "| {} | {} | {:.2} | {:.2} | {:.2} | {:.5} | {:.4} | {} | {:.3} % | {:.2} | {} | {} | {} | {} | {} |\n",
                row.method,
                row.fade_start.map_or("without".to_owned(), |f| f.to_string()),
                row.mean_fetches,
                row.charged_8,
                row.charged_32,
                row.colour_error_mean,
                row.colour_error_p99,
                row.flicker.map_or("-".to_owned(), |f| format!("{f:.5}")),
                100.0 * row.wrong_surface_share,
                row.lod_mean_level,
                row.gpu_ms.map_or("-".to_owned(), |g| format!("{g:.2}")),
                rf,
                re,
                rfl,
                rg
            ));
        }
    }
    s
}

/// `fade.md`: every method footprint-aware at each fade start of `--fade-sweep`.
fn fade_markdown(r: &Report, sweep: &[FadePoint]) -> String {
    let mut s = format!(
        "# The fade start\n\nGenerated by `cargo run --release -p depthrelief-tools --bin horizon -- --fade-sweep …`. Ground scene, {} at depth scale {}, {}² pixels, CPU reference, bias {}, fade width {}. Each method footprint-aware at each fade start against itself without: fetches charged by 8-lane groups and the mean colour error against the {r2} × {r2} supersampled reference (the acceptance's floors: ≤ 0.5 and ≤ 0.8). `LodParams::for_method`'s start is marked *.\n\n| method | fade start | charged (8 lanes) | colour error | fetches with / without | error with / without |\n| --- | ---: | ---: | ---: | ---: | ---: |\n",
        r.height_map, r.depth_scale, r.size, r.lod.bias, r.lod.fade_width,
        r2 = r.reference_rate,
    );
    for p in sweep {
        let default = p
            .method
            .parse::<MethodId>()
            .is_ok_and(|id| LodParams::for_method(id).fade_start == p.fade_start);
        s.push_str(&format!(
            "| {} | {}{} | {:.2} | {:.5} | {:.3} | {:.3} |\n",
            p.method,
            p.fade_start,
            if default { " *" } else { "" },
            p.charged_8,
            p.colour_error_mean,
            p.charged_ratio,
            p.error_ratio
        ));
    }
    s
}
