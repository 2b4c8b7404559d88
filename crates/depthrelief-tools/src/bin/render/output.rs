//! The outputs of a render: `stats.json`'s figures, the images and the ray record, computed
//! before anything is written and then written atomically.

use crate::cpu::{curved_figures, curved_truth};
use crate::setup::{ao_params, shadow_params, Prepared};
use crate::{AoArg, Args};
use anyhow::{Context, Result};
use depthrelief::bake::ao::AoMethod;
use depthrelief::bake::{
    heatmap, horizon,
    methods::{Method, MethodSettings, StartFilter},
    metrics,
    record::{RayRecord, SIMD_GROUP_32, SIMD_GROUP_8},
    scene::SceneKind,
    shade,
    shadow::ShadowMethod,
    DepthMapSet, HeightField,
};
use image::{DynamicImage, ImageBuffer, ImageFormat, Luma, RgbImage};
use serde::Serialize;
use std::io::Cursor;
use std::path::Path;

/// Relief pixels (an even subsample) whose AO is checked against the exact reference.
const AO_ERR_PIXELS: usize = 4096;

/// The figures written to `stats.json`.
#[derive(Debug, Serialize)]
pub(crate) struct Stats {
    pub(crate) method: &'static str,
    pub(crate) renderer: &'static str,
    pub(crate) depth_scale: f32,
    pub(crate) linear: u32,
    pub(crate) binary: u32,
    pub(crate) layers: u32,
    pub(crate) grid_aligned: bool,
    pub(crate) start: &'static str,
    pub(crate) dirs: String,
    pub(crate) maps: u32,
    pub(crate) oversample: u32,
    pub(crate) bits: u32,
    pub(crate) scene: String,
    pub(crate) view: [f32; 2],
    pub(crate) size: [u32; 2],
    pub(crate) height: String,
    pub(crate) height_size: [u32; 2],
    pub(crate) pixels: usize,
    pub(crate) relief_pixels: usize,
    pub(crate) mean_height_fetches: f64,
    pub(crate) max_height_fetches: u32,
    pub(crate) mean_depthmap_fetches: f64,
    /// Mean fetches (height + depth-map) per relief pixel when each pays for the slowest lane
    /// of its SIMD group, 4 x 2 pixels (lavapipe's 8 lanes) and 8 x 4 (a 32-lane warp):
    /// `RayRecord::group_fetches`.
    pub(crate) simd8_fetches: f64,
    pub(crate) simd32_fetches: f64,
    pub(crate) depthmap_bytes: usize,
    pub(crate) bake_ms: f64,
    /// GPU bytes of the method's own baked data beside the height map: the depth maps
    /// (depthmap), the min pyramid (maxmip), the cone texture (cone, relaxed-cone); 0 for the
    /// others.
    pub(crate) method_data_bytes: usize,
    /// Build time of that data, ms (the depth maps' bake, the pyramid, the cone map).
    pub(crate) method_data_ms: f64,
    /// The cone methods' steps, minimum step and (relaxed) generator.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) cone_steps: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) cone_min_step: Option<bool>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) cone_generator: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) max_iterations: Option<u32>,
    pub(crate) bake_file: Option<String>,
    pub(crate) mean_err_texels: f64,
    pub(crate) p99_err_texels: f64,
    pub(crate) wrong_surface_share: f64,
    /// What the error figures are measured against: `exact` (the flat exact intersector) or,
    /// with `--silhouettes` on the sphere, `displaced-sphere` (the ground truth of
    /// `depthrelief_bake::curved`, on the pixels both cover).
    pub(crate) error_reference: &'static str,
    /// Curved silhouettes on (`--silhouettes`).
    pub(crate) silhouettes: bool,
    /// With `--silhouettes` on the sphere: the pixels the relief covers, the ground truth's,
    /// the pixels within 8 pixels of the truth's outline and the share of those whose coverage
    /// differs from the truth's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) covered_pixels: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) truth_covered_pixels: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) silhouette_band_pixels: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) silhouette_band_disagree_share: Option<f64>,
    pub(crate) wall_ms: f64,
    pub(crate) shadows: &'static str,
    pub(crate) ao: &'static str,
    pub(crate) light: [f32; 2],
    /// Relief pixels' mean shadow-ray fetches (height and depth-map; 0 where the light is
    /// below the horizon), apart from the view ray's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) mean_shadow_fetches: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) shadow_linear: Option<u32>,
    /// Relief pixels with a shadow ray (the light above the horizon): `lit_wrong_share`'s base.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) shadow_tested_pixels: Option<usize>,
    /// Share of `shadow_tested_pixels` whose lit/shadow verdict differs from the exact test's,
    /// recomputed from aov.exr's channels.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) lit_wrong_share: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) lit_missed_shadow_share: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) lit_share: Option<f64>,
    /// Relief pixels' mean AO fetches (depth-map and height fetches at run time, 1 baked).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) mean_ao_fetches: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) ao_subset: Option<String>,
    /// Mean |ao - exact ao| over `ao_err_pixels` relief pixels (an even subsample), 256 exact
    /// rays each.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) ao_mean_abs_err: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) ao_err_pixels: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) mean_ao: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) ao_bake_ms: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) adapter: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) backend: Option<String>,
    /// `timestamp` (GPU timestamp queries around the render pass) or `wall` (submit to idle).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) timing: Option<&'static str>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) frames: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) gpu_ms_median: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) gpu_ms_min: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) gpu_ms_max: Option<f64>,
    /// `--lod`: the mean level over the relief pixels whose level is known (on the GPU, those
    /// whose quad lies on the relief), and the share that faded out entirely (nothing traced;
    /// the error figures above are over the others).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) lod_mean_level: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) lod_faded_share: Option<f64>,
    /// `--reference N`: the N x N supersampled reference's rate, and the colour error against
    /// it (mean and p99 over relief pixels of the mean absolute linear RGB difference).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) reference_rate: Option<u32>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) colour_error_mean: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) colour_error_p99: Option<f64>,
}

/// Everything a run writes, computed before anything is written.
pub(crate) struct Outputs {
    /// `--lod`: the heatmap of the level each pixel traced.
    pub(crate) lod: Option<Vec<u8>>,
    pub(crate) color: Vec<u8>,
    pub(crate) steps: Vec<u8>,
    pub(crate) record: RayRecord,
    pub(crate) height: Vec<u8>,
    pub(crate) stats: Stats,
}

/// What a renderer knows of its run, for `stats.json`.
pub(crate) struct RunInfo {
    pub(crate) renderer: &'static str,
    pub(crate) scene: String,
    pub(crate) view: (f32, f32),
    pub(crate) pixels: usize,
    pub(crate) wall_ms: f64,
    pub(crate) gpu: Option<GpuInfo>,
}

/// The GPU part of `stats.json`.
pub(crate) struct GpuInfo {
    pub(crate) adapter: String,
    pub(crate) backend: String,
    pub(crate) timing: &'static str,
    pub(crate) frames: u32,
    pub(crate) ms: Vec<f64>,
}

/// Mean of an optional channel over the relief pixels of a record.
pub(crate) fn mean_channel(record: &RayRecord, name: &str) -> Option<f64> {
    let v = record.optional(name)?;
    let (sum, n) = (0..record.pixels())
        .filter(|&i| record.is_relief(i))
        .fold((0f64, 0u64), |(s, n), i| (s + f64::from(v[i]), n + 1));
    Some(if n == 0 { 0.0 } else { sum / n as f64 })
}

/// Mean of a per-pixel count over the relief pixels of a record.
pub(crate) fn mean_count(record: &RayRecord, counts: &[u32]) -> f64 {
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
pub(crate) fn frame_stats(ms: &[f64]) -> (f64, f64, f64) {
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
pub(crate) fn outputs(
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
    let fade = record.optional("lod_fade").map(<[f32]>::to_vec);
    let errors = match (&curved, &fade) {
        (Some(c), _) => c.errors,
        // Footprint-aware: over the pixels traced (at fade 1 nothing is).
        (None, Some(fade)) => horizon::traced_errors(field, &record, fade),
        (None, None) => metrics::compare_to_exact(field, &record),
    };
    let lod_figures = record.optional("lod_level").map(|level| {
        let known: Vec<(f32, f32)> = (0..record.pixels())
            .filter(|&i| mask[i] && level[i].is_finite())
            .map(|i| (level[i], fade.as_ref().map_or(0.0, |f| f[i])))
            .collect();
        let n = known.len().max(1) as f64;
        (
            known.iter().map(|k| f64::from(k.0)).sum::<f64>() / n,
            known.iter().filter(|k| k.1 >= 1.0).count() as f64 / n,
        )
    });
    let lod_png = match record.optional("lod_level") {
        Some(level) => {
            // Sixteenths of a level, on a scale to level 10.
            let sixteenths: Vec<u32> = level
                .iter()
                .map(|&l| {
                    if l.is_finite() {
                        (16.0 * l).round() as u32
                    } else {
                        0
                    }
                })
                .collect();
            let img = heatmap::heatmap_image(&sixteenths, &mask, w, h, 160);
            Some(png(DynamicImage::ImageRgb8(img))?)
        }
        None => None,
    };
    let colour = match (args.reference, args.scene.analytic()) {
        (Some(rate), Some(kind)) => {
            Some(reference_error(args, prep, kind, info.view, &color, rate)?)
        }
        _ => None,
    };
    let relief_pixels = mask.iter().filter(|&&m| m).count();
    let max_height_fetches = (0..record.pixels())
        .filter(|&i| mask[i])
        .map(|i| record.height_fetches[i])
        .max()
        .unwrap_or(0);
    let scale_max = heatmap::nice_scale_max(max_height_fetches);
    let steps_map = heatmap::heatmap_image(&record.height_fetches, &mask, w, h, scale_max);
    let steps = crate::legend::with_legend(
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
    // The method's baked data and parameters, from its registry row.
    let reads = method.info().reads;
    let settings = MethodSettings::of(method);
    let has_param = |field: &str| method.info().params.iter().any(|p| p.field == field);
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
        method_data_bytes: [
            (
                reads.depth_maps,
                maps.as_ref().map_or(0, DepthMapSet::byte_size),
            ),
            (reads.pyramid, prep.pyramid.byte_size()),
            (
                reads.safe_starts,
                prep.starts.as_ref().map_or(0, |s| s.0.byte_size()),
            ),
            (
                reads.cones.is_some(),
                prep.cone_map(method).map_or(0, |c| c.0.byte_size()),
            ),
        ]
        .iter()
        .filter(|(read, _)| *read)
        .map(|(_, bytes)| bytes)
        .sum(),
        method_data_ms: [
            (reads.depth_maps, prep.bake_ms),
            (reads.pyramid, prep.pyramid_ms),
            (reads.safe_starts, prep.starts.as_ref().map_or(0.0, |s| s.1)),
            (
                reads.cones.is_some(),
                prep.cone_map(method).map_or(0.0, |c| c.1),
            ),
        ]
        .iter()
        .filter(|(read, _)| *read)
        .map(|(_, ms)| ms)
        .sum(),
        cone_steps: has_param("max_steps").then_some(settings.cone_steps),
        cone_min_step: has_param("min_step").then_some(settings.min_step),
        cone_generator: prep.cone_map(method).map(|c| c.0.generator().name()),
        max_iterations: has_param("max_iterations").then_some(settings.max_iterations),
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
        lod_mean_level: lod_figures.map(|f| f.0),
        lod_faded_share: lod_figures.map(|f| f.1),
        reference_rate: args.reference,
        colour_error_mean: colour.map(|c| c.mean),
        colour_error_p99: colour.map(|c| c.p99),
    };

    Ok(Outputs {
        lod: lod_png,
        color: png(DynamicImage::ImageRgb8(color))?,
        steps: png(DynamicImage::ImageRgb8(steps))?,
        record,
        height: png(DynamicImage::ImageLuma16(height_image(field)))?,
        stats,
    })
}

/// The colour error of the rendered `color` (8-bit sRGB, decoded to linear) against the
/// `rate × rate` supersampled reference of the same analytic scene, over relief pixels.
fn reference_error(
    args: &Args,
    prep: &Prepared,
    kind: SceneKind,
    view: (f32, f32),
    color: &RgbImage,
    rate: u32,
) -> Result<horizon::ColourError> {
    let params =
        depthrelief::bake::scene::SceneParams::new(kind, args.size.width, args.size.height)
            .with_view(view.0, view.1)
            .with_depth_scale(args.depth_scale);
    let scene = horizon::FrameScene {
        params,
        field: &prep.field,
        light_world: crate::setup::light_world(args),
    };
    eprintln!("rendering the {rate} x {rate} supersampled reference ...");
    let reference = horizon::supersampled_reference(&scene, &prep.pyramid, rate)?;
    let frame = horizon::Frame {
        width: color.width(),
        height: color.height(),
        colour: color
            .pixels()
            .map(|p| p.0.map(horizon::srgb8_to_linear))
            .collect(),
        coverage: color
            .pixels()
            .map(|p| {
                if p.0 == shade::BACKGROUND_SRGB {
                    0.0
                } else {
                    1.0
                }
            })
            .collect(),
        level: Vec::new(),
        fade: Vec::new(),
        record: RayRecord::new(color.width(), color.height()),
    };
    Ok(horizon::colour_error(&frame, &reference)?)
}

/// The traced field as a 16-bit grey image in the depth convention: `round(depth · 65535)`.
pub(crate) fn height_image(field: &HeightField) -> ImageBuffer<Luma<u16>, Vec<u16>> {
    let data: Vec<u16> = field
        .depths()
        .iter()
        .map(|&d| (d.clamp(0.0, 1.0) * 65535.0).round() as u16)
        .collect();
    ImageBuffer::from_raw(field.width(), field.height(), data)
        .expect("one value per texel of the field")
}

pub(crate) fn png(img: DynamicImage) -> Result<Vec<u8>> {
    let mut buf = Cursor::new(Vec::new());
    img.write_to(&mut buf, ImageFormat::Png)
        .context("encoding a PNG")?;
    Ok(buf.into_inner())
}

/// Writes every output of `out` and the `extra` files (name, bytes) into `dir`, all or nothing.
pub(crate) fn write_outputs(dir: &Path, out: &Outputs, extra: &[(&str, &[u8])]) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("--out {}", dir.display()))?;
    let mut json = serde_json::to_vec_pretty(&out.stats).context("encoding stats.json")?;
    json.push(b'\n');
    let exr = out.record.to_exr_bytes().context("encoding aov.exr")?;
    let mut files: Vec<(&str, &[u8])> = vec![
        ("color.png", &out.color),
        ("steps.png", &out.steps),
        ("aov.exr", &exr),
        ("height.png", &out.height),
        ("stats.json", &json),
    ];
    if let Some(lod) = &out.lod {
        files.push(("lod.png", lod));
    }
    files.extend_from_slice(extra);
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
