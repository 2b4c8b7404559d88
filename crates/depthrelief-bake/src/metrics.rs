//! Error against the exact ground truth (`docs/method.md` §5).
//!
//! Per relief pixel: the distance between the method's hit and the exact hit, in texels of the
//! height map (`√((Δu W)² + (Δv H)²)`), and whether the hit is on the **wrong surface**: more
//! than one texel away in `(u, v)` or more than 0.05 away in depth.

use crate::exact;
use crate::height::HeightField;
use crate::ray::ViewRay;
use crate::record::RayRecord;
use rayon::prelude::*;

/// Texel distance beyond which a hit is on the wrong surface.
pub const WRONG_SURFACE_TEXELS: f64 = 1.0;
/// Depth distance beyond which a hit is on the wrong surface.
pub const WRONG_SURFACE_DEPTH: f64 = 0.05;

/// The error of one hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelError {
    /// Distance from the exact hit in texels, in `(u, v)`.
    pub texels: f64,
    /// Absolute depth difference.
    pub depth: f64,
    /// The exact hit's depth.
    pub exact_d: f64,
}

impl PixelError {
    /// More than one texel or 0.05 in depth from the exact hit.
    #[must_use]
    pub fn wrong_surface(&self) -> bool {
        self.texels > WRONG_SURFACE_TEXELS || self.depth > WRONG_SURFACE_DEPTH
    }
}

/// The error of `hit_d` on `ray` against the exact first hit.
#[must_use]
pub fn pixel_error(field: &HeightField, ray: &ViewRay, hit_d: f32) -> PixelError {
    pixel_error_from(field, ray, hit_d, exact::first_hit(field, ray).d)
}

/// As [`pixel_error`], against an exact hit depth `exact_d` found before (for sweeps that hold
/// one method's rays against the ground truth many times).
#[must_use]
pub fn pixel_error_from(
    field: &HeightField,
    ray: &ViewRay,
    hit_d: f32,
    exact_d: f64,
) -> PixelError {
    let dd = f64::from(hit_d) - exact_d;
    let du = ray.slope.x as f64 * dd * f64::from(field.width());
    let dv = ray.slope.y as f64 * dd * f64::from(field.height());
    PixelError {
        texels: (du * du + dv * dv).sqrt(),
        depth: dd.abs(),
        exact_d,
    }
}

/// Error figures over the relief pixels of a record.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ErrorStats {
    /// Pixels that show relief.
    pub relief_pixels: usize,
    /// Mean distance from the exact hit, texels.
    pub mean_err_texels: f64,
    /// 99th percentile of that distance, texels.
    pub p99_err_texels: f64,
    /// Largest distance, texels.
    pub max_err_texels: f64,
    /// Share of relief pixels on the wrong surface, in `[0, 1]`.
    pub wrong_surface_share: f64,
    /// Share of relief pixels more than one texel from the exact hit, in `[0, 1]`.
    pub over_one_texel_share: f64,
}

/// Per-pixel errors of a record (`None` where the pixel shows no relief).
#[must_use]
pub fn record_errors(field: &HeightField, record: &RayRecord) -> Vec<Option<PixelError>> {
    (0..record.pixels())
        .into_par_iter()
        .map(|i| {
            record
                .is_relief(i)
                .then(|| pixel_error(field, &record.ray(i), record.hit_d[i]))
        })
        .collect()
}

/// Summarises per-pixel errors.
#[must_use]
pub fn summarise(errors: &[Option<PixelError>]) -> ErrorStats {
    let mut texels: Vec<f64> = errors.iter().flatten().map(|e| e.texels).collect();
    let n = texels.len();
    if n == 0 {
        return ErrorStats::default();
    }
    let wrong = errors
        .iter()
        .flatten()
        .filter(|e| e.wrong_surface())
        .count();
    let over = texels.iter().filter(|&&t| t > WRONG_SURFACE_TEXELS).count();
    let mean = texels.iter().sum::<f64>() / n as f64;
    texels.sort_by(f64::total_cmp);
    let p99 = texels[((n as f64 * 0.99).ceil() as usize).clamp(1, n) - 1];
    ErrorStats {
        relief_pixels: n,
        mean_err_texels: mean,
        p99_err_texels: p99,
        max_err_texels: texels[n - 1],
        wrong_surface_share: wrong as f64 / n as f64,
        over_one_texel_share: over as f64 / n as f64,
    }
}

/// Error figures of a whole record against the exact ground truth.
#[must_use]
pub fn compare_to_exact(field: &HeightField, record: &RayRecord) -> ErrorStats {
    summarise(&record_errors(field, record))
}

/// How a ray record made elsewhere (the GPU) agrees with the CPU reference of the same method,
/// replayed on the record's own rays.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReplayStats {
    /// Relief pixels compared.
    pub relief_pixels: usize,
    /// Share whose `hit_d` is within the tolerance of the CPU's.
    pub hit_within_share: f64,
    /// Share whose height and depth-map fetch counts both equal the CPU's.
    pub counts_equal_share: f64,
    /// Largest `|hit_d − cpu hit_d|`.
    pub max_hit_diff: f64,
}

/// Replays every relief pixel of `record` through `tracer` (the CPU reference of the method
/// that made the record) and measures the agreement: `hit_d` within `tolerance`, and identical
/// fetch counts.
#[must_use]
pub fn replay(
    record: &RayRecord,
    tracer: &crate::methods::Tracer<'_>,
    tolerance: f32,
) -> ReplayStats {
    let per_pixel: Vec<Option<(bool, bool, f64)>> = (0..record.pixels())
        .into_par_iter()
        .map(|i| {
            record.is_relief(i).then(|| {
                let t = tracer.trace(&record.ray(i));
                let diff = (t.hit_d - record.hit_d[i]).abs();
                (
                    diff <= tolerance,
                    t.height_fetches == record.height_fetches[i]
                        && t.depthmap_fetches == record.depthmap_fetches[i],
                    f64::from(diff),
                )
            })
        })
        .collect();
    let n = per_pixel.iter().flatten().count();
    if n == 0 {
        return ReplayStats::default();
    }
    let hits = per_pixel.iter().flatten().filter(|p| p.0).count();
    let counts = per_pixel.iter().flatten().filter(|p| p.1).count();
    let max = per_pixel.iter().flatten().map(|p| p.2).fold(0.0, f64::max);
    ReplayStats {
        relief_pixels: n,
        hit_within_share: hits as f64 / n as f64,
        counts_equal_share: counts as f64 / n as f64,
        max_hit_diff: max,
    }
}

/// The lit/shadow verdicts of a record against the exact shadow test, recomputed from the
/// record's own channels alone (`entry_u`, `entry_v`, `slope_u`, `slope_v`, `hit_d`,
/// `light_slope_u`, `light_slope_v`, `lit`): per pixel, the light ray through the recorded hit
/// is traced with the exact intersector ([`crate::shadow::shadow_exact`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShadowStats {
    /// Pixels that show relief.
    pub relief_pixels: usize,
    /// Relief pixels with a shadow ray (light above the horizon, a finite light slope): the
    /// pixels the verdicts are compared on.
    pub tested_pixels: usize,
    /// Share of the tested pixels whose `lit` differs from the exact verdict, in `[0, 1]`.
    pub lit_wrong_share: f64,
    /// Of the tested pixels, the share the record calls lit wrongly (the exact test says
    /// shadowed: an occluder missed).
    pub missed_shadow_share: f64,
    /// Of the tested pixels, the share the record calls shadowed wrongly.
    pub false_shadow_share: f64,
    /// Share of the tested pixels the exact test finds lit.
    pub exact_lit_share: f64,
}

/// The exact verdict of every pixel of `record` (`None` off the relief or where the record has
/// no shadow ray), from the record's channels and `tolerance`; `None` for the whole record when
/// it has no `light_slope_u` / `light_slope_v` channels.
#[must_use]
pub fn exact_verdicts(
    field: &HeightField,
    record: &RayRecord,
    tolerance: f32,
) -> Option<Vec<Option<bool>>> {
    let su = record.optional("light_slope_u")?;
    let sv = record.optional("light_slope_v")?;
    Some(
        (0..record.pixels())
            .into_par_iter()
            .map(|i| {
                let ls = glam::Vec2::new(su[i], sv[i]);
                (record.is_relief(i) && ls.is_finite()).then(|| {
                    let ray = record.ray(i);
                    let d = record.hit_d[i];
                    crate::shadow::shadow_exact(field, ray.uv_at(d), d, ls, tolerance).lit
                })
            })
            .collect(),
    )
}

/// The record's `lit` channel against the exact verdicts ([`exact_verdicts`]); `None` when the
/// record lacks the shadow channels.
#[must_use]
pub fn compare_shadows_to_exact(
    field: &HeightField,
    record: &RayRecord,
    tolerance: f32,
) -> Option<ShadowStats> {
    let lit = record.optional("lit")?;
    let exact = exact_verdicts(field, record, tolerance)?;
    let relief_pixels = (0..record.pixels())
        .filter(|&i| record.is_relief(i))
        .count();
    let mut s = ShadowStats {
        relief_pixels,
        ..ShadowStats::default()
    };
    let (mut missed, mut false_shadow, mut exact_lit) = (0usize, 0usize, 0usize);
    for (i, e) in exact.iter().enumerate() {
        let Some(e) = *e else { continue };
        s.tested_pixels += 1;
        let got = lit[i] > 0.5;
        if got && !e {
            missed += 1;
        }
        if !got && e {
            false_shadow += 1;
        }
        if e {
            exact_lit += 1;
        }
    }
    if s.tested_pixels > 0 {
        let n = s.tested_pixels as f64;
        s.missed_shadow_share = missed as f64 / n;
        s.false_shadow_share = false_shadow as f64 / n;
        s.lit_wrong_share = (missed + false_shadow) as f64 / n;
        s.exact_lit_share = exact_lit as f64 / n;
    }
    Some(s)
}

/// A record's `ao` channel against the exact reference ([`crate::ao::ao_exact`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AoStats {
    /// Relief pixels compared (every relief pixel, or an even subsample of them; see
    /// [`compare_ao_to_exact`]).
    pub pixels: usize,
    /// Relief pixels in the record.
    pub relief_pixels: usize,
    /// Mean `|ao − exact ao|`.
    pub mean_abs_err: f64,
    /// Mean `ao − exact ao` (positive: the method sees the relief more open).
    pub mean_err: f64,
    /// Mean exact accessibility.
    pub mean_exact: f64,
    /// 99th percentile of `|ao − exact ao|`.
    pub p99_abs_err: f64,
}

/// The record's `ao` channel against the exact reference at the recorded hits: `rays_per_side²`
/// exact rays per pixel with `tolerance`, the jitter seeded by the pixel index. The exact
/// reference costs hundreds of rays per pixel, so at most `max_pixels` relief pixels are
/// compared: every `k`-th relief pixel in row-major order, `k = ceil(relief / max_pixels)`
/// (`AoStats::pixels` says how many). `None` without an `ao` channel.
#[must_use]
pub fn compare_ao_to_exact(
    field: &HeightField,
    record: &RayRecord,
    depth_scale: f32,
    tolerance: f32,
    rays_per_side: u32,
    max_pixels: usize,
) -> Option<AoStats> {
    let ao = record.optional("ao")?;
    let relief: Vec<usize> = (0..record.pixels())
        .filter(|&i| record.is_relief(i))
        .collect();
    let stride = relief.len().div_ceil(max_pixels.max(1)).max(1);
    let picked: Vec<usize> = relief.iter().copied().step_by(stride).collect();
    let errs: Vec<(f64, f64)> = picked
        .par_iter()
        .map(|&i| {
            let ray = record.ray(i);
            let d = record.hit_d[i];
            let e = crate::ao::ao_exact(
                field,
                depth_scale,
                ray.uv_at(d),
                d,
                tolerance,
                rays_per_side,
                i as u64,
            );
            (f64::from(ao[i]) - f64::from(e.ao), f64::from(e.ao))
        })
        .collect();
    let n = errs.len();
    if n == 0 {
        return Some(AoStats {
            relief_pixels: relief.len(),
            ..AoStats::default()
        });
    }
    let mut abs: Vec<f64> = errs.iter().map(|e| e.0.abs()).collect();
    abs.sort_by(f64::total_cmp);
    Some(AoStats {
        pixels: n,
        relief_pixels: relief.len(),
        mean_abs_err: abs.iter().sum::<f64>() / n as f64,
        mean_err: errs.iter().map(|e| e.0).sum::<f64>() / n as f64,
        mean_exact: errs.iter().map(|e| e.1).sum::<f64>() / n as f64,
        p99_abs_err: abs[((n as f64 * 0.99).ceil() as usize).clamp(1, n) - 1],
    })
}

/// How the light record of a render made elsewhere (the GPU) agrees with the CPU reference of
/// the same shadow test and AO form, replayed on the record's own hits and light slopes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LightReplayStats {
    /// Relief pixels with a shadow ray compared.
    pub shadow_pixels: usize,
    /// Share whose `lit` equals the CPU's.
    pub lit_equal_share: f64,
    /// Share whose `shadow_fetches` equals the CPU's.
    pub shadow_counts_equal_share: f64,
    /// Relief pixels whose `ao` was compared.
    pub ao_pixels: usize,
    /// Share whose `ao` is within the tolerance of the CPU's.
    pub ao_within_share: f64,
    /// Share whose `ao_fetches` equals the CPU's.
    pub ao_counts_equal_share: f64,
    /// Largest `|ao − cpu ao|`.
    pub max_ao_diff: f64,
}

/// Replays the light record of `record` through the CPU references: every relief pixel with a
/// finite light slope through `shadow` (its `lit` and `shadow_fetches`), every relief pixel
/// through `ao` (its `ao` within `ao_tolerance`, and `ao_fetches`). A part whose tracer or
/// channels are missing is not compared (its pixel count is 0).
#[must_use]
pub fn replay_light(
    record: &RayRecord,
    shadow: Option<&crate::shadow::ShadowTracer<'_>>,
    ao: Option<&crate::ao::AoTracer<'_>>,
    ao_tolerance: f32,
) -> LightReplayStats {
    let mut s = LightReplayStats::default();
    let channels = |a: &str, b: &str| Some((record.optional(a)?, record.optional(b)?));
    if let (Some(tracer), Some((su, sv)), Some((lit, fetches))) = (
        shadow,
        channels("light_slope_u", "light_slope_v"),
        channels("lit", "shadow_fetches"),
    ) {
        let per: Vec<Option<(bool, bool)>> = (0..record.pixels())
            .into_par_iter()
            .map(|i| {
                let ls = glam::Vec2::new(su[i], sv[i]);
                (record.is_relief(i) && ls.is_finite()).then(|| {
                    let t = tracer.test(&record.ray(i), record.hit_d[i], Some(ls));
                    (t.lit == (lit[i] > 0.5), t.fetches() as f32 == fetches[i])
                })
            })
            .collect();
        let n = per.iter().flatten().count();
        s.shadow_pixels = n;
        if n > 0 {
            s.lit_equal_share = per.iter().flatten().filter(|p| p.0).count() as f64 / n as f64;
            s.shadow_counts_equal_share =
                per.iter().flatten().filter(|p| p.1).count() as f64 / n as f64;
        }
    }
    if let (Some(tracer), Some((values, fetches))) = (ao, channels("ao", "ao_fetches")) {
        let per: Vec<Option<(f64, bool)>> = (0..record.pixels())
            .into_par_iter()
            .map(|i| {
                record.is_relief(i).then(|| {
                    let ray = record.ray(i);
                    let d = record.hit_d[i];
                    let t = tracer.eval(ray.uv_at(d), d, i as u64);
                    (
                        f64::from((t.ao - values[i]).abs()),
                        t.fetches() as f32 == fetches[i],
                    )
                })
            })
            .collect();
        let n = per.iter().flatten().count();
        s.ao_pixels = n;
        if n > 0 {
            s.ao_within_share = per
                .iter()
                .flatten()
                .filter(|p| p.0 <= f64::from(ao_tolerance))
                .count() as f64
                / n as f64;
            s.ao_counts_equal_share =
                per.iter().flatten().filter(|p| p.1).count() as f64 / n as f64;
            s.max_ao_diff = per.iter().flatten().map(|p| p.0).fold(0.0, f64::max);
        }
    }
    s
}
