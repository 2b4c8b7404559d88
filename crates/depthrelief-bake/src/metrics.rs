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
