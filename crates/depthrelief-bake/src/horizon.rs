//! Frames measured against what a film renderer would show: a CPU frame of any method with or
//! without footprint-aware tracing ([`render_frame`]), the supersampled reference
//! ([`supersampled_reference`]: per pixel `N × N` stratified rays traced exactly at level 0,
//! shaded exactly as [`render_frame`] shades, averaged in linear colour, coverage likewise), the
//! colour error of a frame against it ([`colour_error`]) and the flicker of a sequence of frames
//! ([`flicker`]).
//!
//! Shading is the renderers' default ([`crate::shade`]): the depth-tinted albedo at the hit,
//! Lambert with [`shade::AMBIENT`] under one directional light, the normal of the surface traced
//! (the level's, [`crate::lod::Surface::sample_with_gradient`]), no shadows or ambient
//! occlusion. A pixel that shows no surface has the background colour. Everything is computed
//! per pixel from that pixel alone: frames are identical whatever the thread count.

use crate::baked::visible::{visible_lambert, VisibleSample};
use crate::baked::{MeanMips, MeanNormals, MinPyramid, VisibleMeans};
use crate::directions::Directions;
use crate::height::HeightField;
use crate::lod::{Lod, LodParams, Surface};
use crate::methods::{MaxMipParams, Method, MethodError, Precomputed, Trace, Tracer};
use crate::record::RayRecord;
use crate::scene::{self, Camera, PixelRay, SceneError, SceneParams};
use crate::shade;
use crate::ViewRay;
use glam::{Vec2, Vec3};
use rayon::prelude::*;
use thiserror::Error;

/// Errors rendering a measured frame.
#[derive(Debug, Error)]
pub enum FrameError {
    /// Bad scene parameters.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The method could not trace (missing data, a mip chain for footprint-aware tracing).
    #[error(transparent)]
    Method(#[from] MethodError),
    /// Bad level-of-detail parameters.
    #[error(transparent)]
    Lod(#[from] crate::lod::LodError),
    /// A supersampling rate of 0 or above 64.
    #[error("supersampling {0} x {0}: the rate must be 1 to 64")]
    Rate(u32),
    /// Frames of different sizes compared.
    #[error("frames of {a:?} and {b:?} pixels compared")]
    Size {
        /// One frame's size.
        a: (u32, u32),
        /// The other's.
        b: (u32, u32),
    },
}

/// One frame in linear colour, with what each pixel cost and which level it traced.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Linear RGB per pixel, row-major (the background where no surface shows).
    pub colour: Vec<[f32; 3]>,
    /// The share of the pixel covered by the surface, `[0, 1]` (a frame traced one ray per
    /// pixel: 0 or 1).
    pub coverage: Vec<f32>,
    /// The level each pixel traced (0 without footprint-aware tracing or without relief).
    pub level: Vec<f32>,
    /// The fade of each pixel (0 without footprint-aware tracing).
    pub fade: Vec<f32>,
    /// The ray record of the traced rays (the faded ray where the relief fades), with the
    /// optional channel `lod_level` when traced with levels; empty for a reference.
    pub record: RayRecord,
}

impl Frame {
    /// Whether pixel `i` shows relief in this frame.
    #[must_use]
    pub fn is_relief(&self, i: usize) -> bool {
        self.coverage[i] > 0.0
    }

    /// The mean level over relief pixels (0 without any).
    #[must_use]
    pub fn mean_level(&self) -> f64 {
        let (mut sum, mut n) = (0.0f64, 0usize);
        for (i, &l) in self.level.iter().enumerate() {
            if self.is_relief(i) {
                sum += f64::from(l);
                n += 1;
            }
        }
        if n == 0 {
            0.0
        } else {
            sum / n as f64
        }
    }
}

/// The background colour in linear RGB ([`shade::BACKGROUND_SRGB`] decoded).
#[must_use]
pub fn background_linear() -> [f32; 3] {
    shade::BACKGROUND_SRGB.map(srgb8_to_linear)
}

/// Decodes an 8-bit sRGB code to linear `[0, 1]`.
#[must_use]
pub fn srgb8_to_linear(c: u8) -> f32 {
    let s = f32::from(c) / 255.0;
    if s <= 0.040_45 {
        s / 12.92
    } else {
        ((s + 0.055) / 1.055).powf(2.4)
    }
}

/// The linear colour of a hit at depth `hit_d` of `ray` on `surface` (see the module
/// documentation), `light_t` toward the light in tangent space.
#[must_use]
pub fn shade_hit(
    surface: &Surface<'_>,
    ray: &ViewRay,
    hit_d: f32,
    depth_scale: f32,
    light_t: Vec3,
) -> [f32; 3] {
    let uv = ray.uv_at(hit_d);
    let (_, dh_du, dh_dv) = surface.sample_with_gradient(uv.x, uv.y);
    let n = Vec3::new(depth_scale * dh_du, depth_scale * dh_dv, 1.0).normalize();
    shade::shade(shade::albedo(hit_d), n, light_t)
}

/// What a measured frame is of: the scene, the field, the light.
#[derive(Clone, Copy, Debug)]
pub struct FrameScene<'a> {
    /// The scene (its depth scale is the relief's).
    pub params: SceneParams,
    /// The height field.
    pub field: &'a HeightField,
    /// The unit world direction toward the light.
    pub light_world: Vec3,
}

/// The directions of the visible means [`crate::methods::MethodData::with_lod`] bakes: 64
/// azimuths (twice the depth maps') and 16 polar rings from 0° to 88.1°, denser toward the
/// horizon ([`crate::baked::VISIBLE_POLAR_STRETCH`]; views beyond read the last ring). At a
/// grazing view what a block shows changes fast with the view (walls hide the floors between
/// them), so the directions matter more than the base level's resolution: on the horizon scene
/// 32 × 16 at a base of 64² texels measured a lower colour error than 16 × 8 at 128², and twice
/// the azimuths and the rings stretched toward the horizon lowered it again.
pub const VISIBLE_DIRECTIONS: Directions = Directions {
    azimuth: 64,
    polar: 16,
};

/// The most texels per side of the visible means' base level (`2^VISIBLE_MAX_SIDE_LOG2`).
pub const VISIBLE_MAX_SIDE_LOG2: u32 = 6;

/// The base level of the visible means for a field and a fade: the fade's start level, but no
/// finer than 64 texels per side (`log2(max side) − 6`), which bounds them to 64² texels per
/// direction (about 90 MB at [`VISIBLE_DIRECTIONS`] in `f32` on the CPU, half that in `f16`
/// on the GPU); a fade that starts below the base reads the base level.
#[must_use]
pub fn visible_base(field: &HeightField, lod: &LodParams) -> u32 {
    let side = field.width().max(field.height());
    let top = 32 - side.saturating_sub(1).leading_zeros();
    (lod.fade_start.max(0.0).floor() as u32).max(top.saturating_sub(VISIBLE_MAX_SIDE_LOG2))
}

/// Everything footprint-aware tracing and shading read: the mean mip chain (the traced surface
/// at a level), the mean normals (its shading) and the visible means (the fade's prefiltered
/// plane). Build it with [`crate::methods::MethodData::with_lod`].
#[derive(Clone, Copy, Debug)]
pub struct LodData<'a> {
    /// The mean mip chain.
    pub mips: &'a MeanMips,
    /// The mean shading normals.
    pub normals: &'a MeanNormals,
    /// The visible means per direction.
    pub visible: &'a VisibleMeans,
}

/// The level of detail of pixel `p` of a field `width × height` texels under `lod`.
#[must_use]
pub fn pixel_lod(p: &PixelRay, width: u32, height: u32, lod: &LodParams) -> Lod {
    lod.lod(crate::lod::footprint_texels(
        p.duv_dx, p.duv_dy, width, height,
    ))
}

/// The prefiltered shading normal at `level` and `uv`: below level 1, level 0's exact normal
/// blended linearly into the mean normals of level 1; above, the mean normals of `floor(level)`
/// blended linearly into the next level's, as a GPU's trilinear filter blends mip levels. WGSL
/// twin: `mean_normal`.
#[must_use]
pub fn mean_normal(
    field: &HeightField,
    normals: &MeanNormals,
    level: f32,
    uv: Vec2,
    depth_scale: f32,
) -> Vec3 {
    let top = normals.top() as f32;
    let level = level.clamp(0.0, top);
    let l = level.floor() as u32;
    let w = level - l as f32;
    let fine = if l == 0 {
        shade::tangent_normal(field, uv, depth_scale)
    } else {
        Vec3::from(normals.sample_level(l, uv.x, uv.y))
    };
    if w <= 0.0 {
        return fine;
    }
    let coarse = Vec3::from(normals.sample_level(l + 1, uv.x, uv.y));
    fine + (coarse - fine) * w
}

/// The linear colour of what `s` shows under the tangent-space light `light_t`: the albedo of
/// its mean depth times the ambient plus the mean Lambert term of its visible normals
/// ([`visible_lambert`]), faded at the macro surface's horizon as [`shade::shade`] fades.
/// WGSL twin: `shade_visible`.
#[must_use]
pub fn shade_visible(s: &VisibleSample, light_t: Vec3) -> [f32; 3] {
    let l = light_t.normalize_or_zero();
    let horizon = (10.0 * l.z).clamp(0.0, 1.0);
    let k = shade::AMBIENT + (1.0 - shade::AMBIENT) * visible_lambert(s, l) * horizon;
    shade::albedo(s.depth).map(|a| a * k)
}

/// One footprint-aware pixel: its level of detail, the ray as traced (vertical where the
/// relief has faded out), the trace and the linear colour.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LodPixel {
    /// The pixel's level and fade.
    pub lod: Lod,
    /// The ray traced; at `fade = 1` the vertical ray at the entry (nothing is traced).
    pub ray: ViewRay,
    /// The trace (at `fade = 1`: the visible mean depth, the visible means' fetches).
    pub trace: Trace,
    /// Linear RGB.
    pub colour: [f32; 3],
}

/// The footprint-aware pixel of `p` at `lod` (see [`crate::lod`]): below the fade, the trace at
/// the level ([`Tracer::trace_at_level`]) shaded with the normal of the surface traced (the
/// level's mean normal, [`mean_normal`], for the methods that trace the level; level 0's, exactly
/// as without levels, for the exact methods, [`Tracer::traces_levels`]); in the fade, that colour blended
/// into what the relief shows along the view ([`VisibleMeans::sample`], [`shade_visible`]) by
/// the fade; at `fade = 1` only the latter, nothing traced.
///
/// # Errors
/// As [`Tracer::trace_at_level`].
pub fn lod_pixel(
    tracer: &Tracer<'_>,
    data: &LodData<'_>,
    p: &PixelRay,
    lod: Lod,
    light_world: Vec3,
) -> Result<LodPixel, MethodError> {
    let field = tracer.field();
    let depth_scale = tracer.depth_scale();
    let light_t = p.to_tangent(light_world);
    let flat = (lod.fade > 0.0).then(|| {
        let s = data.visible.sample(p.view_tangent, p.ray.entry, lod.level);
        (s, shade_visible(&s, light_t))
    });
    if let (Some((s, colour)), true) = (flat, lod.fade >= 1.0) {
        return Ok(LodPixel {
            lod,
            ray: ViewRay::new(p.ray.entry, Vec2::ZERO),
            trace: Trace {
                hit_d: s.depth,
                height_fetches: VisibleMeans::FETCHES,
                depthmap_fetches: 0,
            },
            colour,
        });
    }
    let mut trace = tracer.trace_at_level(&p.ray, lod.level)?;
    let uv = p.ray.uv_at(trace.hit_d);
    // The normal of the surface the hit lies on: the level's mean normal for the methods that
    // trace the level, level 0's where the trace is level 0's (the exact methods).
    let surface_level = if tracer.traces_levels() {
        lod.level
    } else {
        0.0
    };
    let mut colour = if surface_level > 0.0 {
        let n = mean_normal(field, data.normals, surface_level, uv, depth_scale);
        shade::shade_mean_normal(shade::albedo(trace.hit_d), n, light_t)
    } else {
        shade_hit(
            &Surface::base(field),
            &p.ray,
            trace.hit_d,
            depth_scale,
            light_t,
        )
    };
    if let Some((_, c)) = flat {
        for (a, b) in colour.iter_mut().zip(c) {
            *a += (b - *a) * lod.fade;
        }
        trace.height_fetches += VisibleMeans::FETCHES;
    }
    Ok(LodPixel {
        lod,
        ray: p.ray,
        trace,
        colour,
    })
}

/// A frame of `tracer` on `scene`, one ray per pixel centre: footprint-aware with `lod` and its
/// data ([`lod_pixel`]), or at level 0 without.
///
/// # Errors
/// Bad scene or level-of-detail parameters, data of another field.
pub fn render_frame(
    scene: &FrameScene<'_>,
    tracer: &Tracer<'_>,
    lod: Option<(&LodParams, &LodData<'_>)>,
) -> Result<Frame, FrameError> {
    if let Some((l, _)) = lod {
        l.validate()?;
    }
    let params = &scene.params;
    let rays = scene::pixel_rays(params)?;
    let field = scene.field;
    let background = background_linear();
    let per_pixel: Vec<Option<LodPixel>> = rays
        .par_iter()
        .map(|p| -> Result<_, FrameError> {
            let Some(p) = p else { return Ok(None) };
            Ok(Some(match lod {
                Some((params, data)) => {
                    let l = pixel_lod(p, field.width(), field.height(), params);
                    lod_pixel(tracer, data, p, l, scene.light_world)?
                }
                None => {
                    let trace = tracer.trace(&p.ray);
                    LodPixel {
                        lod: Lod::FINEST,
                        ray: p.ray,
                        trace,
                        colour: shade_hit(
                            &Surface::base(field),
                            &p.ray,
                            trace.hit_d,
                            params.depth_scale,
                            p.to_tangent(scene.light_world),
                        ),
                    }
                }
            }))
        })
        .collect::<Result<_, _>>()?;
    let mut record = RayRecord::new(params.width, params.height);
    let n = params.pixels();
    let (mut colour, mut coverage) = (vec![background; n], vec![0.0; n]);
    let (mut level, mut fade) = (vec![0.0; n], vec![0.0; n]);
    for (i, px) in per_pixel.iter().enumerate() {
        if let Some(px) = px {
            let t = &px.trace;
            record.set(i, &px.ray, t.hit_d, t.height_fetches, t.depthmap_fetches);
            colour[i] = px.colour;
            coverage[i] = 1.0;
            level[i] = px.lod.level;
            fade[i] = px.lod.fade;
        }
    }
    if lod.is_some() {
        record.set_optional("lod_level", level.clone());
        record.set_optional("lod_fade", fade.clone());
    }
    Ok(Frame {
        width: params.width,
        height: params.height,
        colour,
        coverage,
        level,
        fade,
        record,
    })
}

/// The level and fade a GPU computed at each pixel of `record`, reproduced from the record:
/// the GPU takes the uv's fine derivatives over each 2 × 2 quad (`dpdxFine`, `dpdyFine`), which
/// are the differences of the recorded entries of the quad's pixels (the entry is the
/// interpolated uv). NaN where a quad neighbour shows no relief (its uv is not recorded), 0 off
/// the relief. `field` is the traced height field (its size makes the texels).
#[must_use]
pub fn record_lod(
    record: &RayRecord,
    field: &HeightField,
    params: &LodParams,
) -> (Vec<f32>, Vec<f32>) {
    let (w, h) = (record.width as usize, record.height as usize);
    let entry = |x: usize, y: usize| -> Option<Vec2> {
        let i = y * w + x;
        (x < w && y < h && record.is_relief(i))
            .then(|| Vec2::new(record.entry_u[i], record.entry_v[i]))
    };
    let mut level = vec![0.0f32; w * h];
    let mut fade = vec![0.0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            if !record.is_relief(i) {
                continue;
            }
            let (x0, y0) = (x & !1, y & !1);
            let dx = match (entry(x0, y), entry(x0 + 1, y)) {
                (Some(a), Some(b)) => Some(b - a),
                _ => None,
            };
            let dy = match (entry(x, y0), entry(x, y0 + 1)) {
                (Some(a), Some(b)) => Some(b - a),
                _ => None,
            };
            if let (Some(dx), Some(dy)) = (dx, dy) {
                let l = params.lod(crate::lod::footprint_texels(
                    dx,
                    dy,
                    field.width(),
                    field.height(),
                ));
                level[i] = l.level;
                fade[i] = l.fade;
            } else {
                level[i] = f32::NAN;
                fade[i] = f32::NAN;
            }
        }
    }
    (level, fade)
}

/// The error figures of a footprint-aware record against the exact hit of level 0, over the
/// pixels traced: those whose `fade` is below 1 (at fade 1 nothing is traced; the record holds
/// the visible mean depth).
#[must_use]
pub fn traced_errors(
    field: &HeightField,
    record: &RayRecord,
    fade: &[f32],
) -> crate::metrics::ErrorStats {
    let errors: Vec<_> = crate::metrics::record_errors(field, record)
        .into_iter()
        .zip(fade)
        .map(|(e, &f)| if f < 1.0 { e } else { None })
        .collect();
    crate::metrics::summarise(&errors)
}

/// Replays a footprint-aware record (of `tracer`'s method, traced with `params`) on the CPU:
/// each relief pixel whose level [`record_lod`] reproduces is traced at that level
/// ([`Tracer::trace_at_level`], plus [`VisibleMeans::FETCHES`] in the fade), or, at fade 1,
/// checked to hold the vertical ray and the visible means' fetches alone. `level_offset` is
/// added to every level (0; a test perturbs it to show the comparison fails). Hits agree
/// within `tolerance` (at fade 1 the count alone is compared: the depth is the filtered visible
/// mean). [`crate::metrics::ReplayStats::relief_pixels`] counts the pixels replayed.
///
/// # Errors
/// As [`Tracer::trace_at_level`].
pub fn replay_lod(
    record: &RayRecord,
    tracer: &Tracer<'_>,
    params: &LodParams,
    tolerance: f32,
    level_offset: f32,
) -> Result<crate::metrics::ReplayStats, MethodError> {
    let field = tracer.field();
    let (level, fade) = record_lod(record, field, params);
    let per: Vec<Option<(bool, bool, f64)>> = (0..record.pixels())
        .into_par_iter()
        .map(|i| -> Result<_, MethodError> {
            if !record.is_relief(i) || !level[i].is_finite() {
                return Ok(None);
            }
            let counts = (record.height_fetches[i], record.depthmap_fetches[i]);
            if fade[i] >= 1.0 {
                let vertical = record.slope_u[i] == 0.0 && record.slope_v[i] == 0.0;
                let ok = vertical && counts == (VisibleMeans::FETCHES, 0);
                return Ok(Some((ok, ok, 0.0)));
            }
            let mut t = tracer.trace_at_level(&record.ray(i), level[i] + level_offset)?;
            if fade[i] > 0.0 {
                t.height_fetches += VisibleMeans::FETCHES;
            }
            let diff = (t.hit_d - record.hit_d[i]).abs();
            Ok(Some((
                diff <= tolerance,
                (t.height_fetches, t.depthmap_fetches) == counts,
                f64::from(diff),
            )))
        })
        .collect::<Result<_, _>>()?;
    let n = per.iter().flatten().count();
    if n == 0 {
        return Ok(crate::metrics::ReplayStats::default());
    }
    let hits = per.iter().flatten().filter(|p| p.0).count();
    let counts = per.iter().flatten().filter(|p| p.1).count();
    Ok(crate::metrics::ReplayStats {
        relief_pixels: n,
        hit_within_share: hits as f64 / n as f64,
        counts_equal_share: counts as f64 / n as f64,
        max_hit_diff: per.iter().flatten().map(|p| p.2).fold(0.0, f64::max),
    })
}

/// The supersampled reference of `scene`: per pixel `rate × rate` stratified rays (the centres
/// of a `rate × rate` grid of sub-pixels) traced exactly at level 0 (maximum-mipmap tracing
/// with the exact leaf solve, the exact intersector's hit in `f32`, with `pyramid` the field's
/// min pyramid), each shaded as [`render_frame`] shades level 0, averaged in linear colour with
/// the background for sub-rays that miss; the coverage is the share that hit.
///
/// # Errors
/// Bad scene parameters, a rate of 0 or above 64, a pyramid of another field.
pub fn supersampled_reference(
    scene: &FrameScene<'_>,
    pyramid: &MinPyramid,
    rate: u32,
) -> Result<Frame, FrameError> {
    if rate == 0 || rate > 64 {
        return Err(FrameError::Rate(rate));
    }
    let params = &scene.params;
    params.validate()?;
    let field = scene.field;
    let tracer = Tracer::with_precomputed(
        field,
        params.depth_scale,
        Method::MaxMip(MaxMipParams::default()),
        Precomputed {
            pyramid: Some(pyramid),
            ..Precomputed::default()
        },
    )?;
    let camera = Camera::new(params);
    let background = background_linear();
    let surface = Surface::base(field);
    let w = params.width as usize;
    let inv = 1.0 / f64::from(rate);
    let samples = f64::from(rate * rate);
    let pixels: Vec<([f32; 3], f32)> = (0..params.pixels())
        .into_par_iter()
        .map(|k| {
            let (i, j) = ((k % w) as f64, (k / w) as f64);
            let mut sum = [0.0f64; 3];
            let mut hits = 0u32;
            for sy in 0..rate {
                for sx in 0..rate {
                    let x = i + (f64::from(sx) + 0.5) * inv;
                    let y = j + (f64::from(sy) + 0.5) * inv;
                    let c = match scene::pixel_ray_at(params, &camera, x, y) {
                        Some(p) => {
                            hits += 1;
                            let t = tracer.trace(&p.ray);
                            shade_hit(
                                &surface,
                                &p.ray,
                                t.hit_d,
                                params.depth_scale,
                                p.to_tangent(scene.light_world),
                            )
                        }
                        None => background,
                    };
                    for (s, v) in sum.iter_mut().zip(c) {
                        *s += f64::from(v);
                    }
                }
            }
            (
                sum.map(|s| (s / samples) as f32),
                (f64::from(hits) / samples) as f32,
            )
        })
        .collect();
    Ok(Frame {
        width: params.width,
        height: params.height,
        colour: pixels.iter().map(|p| p.0).collect(),
        coverage: pixels.iter().map(|p| p.1).collect(),
        level: vec![0.0; params.pixels()],
        fade: vec![0.0; params.pixels()],
        record: RayRecord::new(params.width, params.height),
    })
}

/// The colour error of a frame against a reference over relief pixels (those either shows
/// surface in): per pixel the mean over R, G, B of the absolute linear difference.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ColourError {
    /// Pixels compared.
    pub pixels: usize,
    /// Mean error.
    pub mean: f64,
    /// 99th percentile of the error.
    pub p99: f64,
}

fn same_size(a: &Frame, b: &Frame) -> Result<(), FrameError> {
    if (a.width, a.height) == (b.width, b.height) {
        Ok(())
    } else {
        Err(FrameError::Size {
            a: (a.width, a.height),
            b: (b.width, b.height),
        })
    }
}

fn pixel_diff(a: [f32; 3], b: [f32; 3]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| f64::from((x - y).abs()))
        .sum::<f64>()
        / 3.0
}

/// The colour error of `frame` against `reference` ([`ColourError`]).
///
/// # Errors
/// [`FrameError::Size`] for frames of different sizes.
pub fn colour_error(frame: &Frame, reference: &Frame) -> Result<ColourError, FrameError> {
    same_size(frame, reference)?;
    let mut errs: Vec<f64> = (0..frame.colour.len())
        .filter(|&i| frame.is_relief(i) || reference.is_relief(i))
        .map(|i| pixel_diff(frame.colour[i], reference.colour[i]))
        .collect();
    if errs.is_empty() {
        return Ok(ColourError::default());
    }
    let mean = errs.iter().sum::<f64>() / errs.len() as f64;
    errs.sort_by(f64::total_cmp);
    let k = ((errs.len() as f64 * 0.99).ceil() as usize).clamp(1, errs.len()) - 1;
    Ok(ColourError {
        pixels: errs.len(),
        mean,
        p99: errs[k],
    })
}

/// The mean absolute frame-to-frame colour change of a sequence: over each pair of
/// consecutive frames, the mean of [`ColourError`]'s per-pixel difference over the pixels
/// either shows relief in, averaged over the pairs (0 for fewer than two frames).
///
/// # Errors
/// [`FrameError::Size`] for frames of different sizes.
pub fn flicker(frames: &[Frame]) -> Result<f64, FrameError> {
    if frames.len() < 2 {
        return Ok(0.0);
    }
    let mut sum = 0.0;
    for pair in frames.windows(2) {
        sum += colour_error(&pair[1], &pair[0])?.mean;
    }
    Ok(sum / (frames.len() - 1) as f64)
}

/// The flicker of the supersampled reference along `path` ([`supersampled_reference`] at `rate`
/// of each of its camera positions, then [`flicker`]): the change the motion itself makes,
/// which a frame sequence's own flicker is measured beyond.
///
/// # Errors
/// As [`supersampled_reference`].
pub fn reference_flicker(
    scene: &FrameScene<'_>,
    path: &[SceneParams],
    pyramid: &MinPyramid,
    rate: u32,
) -> Result<f64, FrameError> {
    let frames = path
        .iter()
        .map(|p| {
            supersampled_reference(
                &FrameScene {
                    params: *p,
                    ..*scene
                },
                pyramid,
                rate,
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    flicker(&frames)
}

/// The ground scene's dolly: `frames` camera positions `k · step` along the heading, for the
/// flicker measurement.
#[must_use]
pub fn dolly(params: &SceneParams, frames: u32, step: f32) -> Vec<SceneParams> {
    (0..frames)
        .map(|k| params.with_ground_dolly(params.ground_dolly + k as f32 * step))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin::Builtin;
    use crate::methods::{MethodData, ReliefParams};
    use crate::scene::SceneKind;

    fn ground(w: u32, h: u32) -> SceneParams {
        SceneParams::new(SceneKind::Ground, w, h).with_depth_scale(0.1)
    }

    #[test]
    fn the_reference_of_rate_one_is_the_exact_frame() {
        let field = Builtin::Bumps.build(64);
        let pyramid = MinPyramid::build(&field);
        let scene = FrameScene {
            params: ground(24, 16),
            field: &field,
            light_world: shade::default_light(),
        };
        let reference = supersampled_reference(&scene, &pyramid, 1).unwrap();
        let data = MethodData {
            depth_scale: 0.1,
            pyramid: Some(pyramid.clone()),
            ..MethodData::default()
        };
        let tracer = data
            .tracer(&field, Method::MaxMip(MaxMipParams::default()))
            .unwrap();
        let frame = render_frame(&scene, &tracer, None).unwrap();
        let e = colour_error(&frame, &reference).unwrap();
        assert!(e.pixels > 0);
        assert_eq!(e.mean, 0.0);
        // A perturbed frame shows an error.
        let mut bad = frame.clone();
        let last = bad.colour.len() - 1;
        bad.colour[last][0] += 0.5;
        assert!(colour_error(&bad, &reference).unwrap().mean > 0.0);
        // The sky is background and uncovered; the ground is covered.
        assert_eq!(reference.coverage[0], 0.0);
        assert_eq!(*reference.coverage.last().unwrap(), 1.0);
    }

    #[test]
    fn footprint_aware_relief_reads_levels_and_fetches_less() {
        let field = Builtin::Bumps.build(128);
        let data = MethodData {
            depth_scale: 0.1,
            ..MethodData::default()
        }
        .with_lod(&field, 3);
        let scene = FrameScene {
            params: ground(48, 32),
            field: &field,
            light_world: shade::default_light(),
        };
        let tracer = data
            .tracer(&field, Method::Relief(ReliefParams::default()))
            .unwrap();
        let flat = render_frame(&scene, &tracer, None).unwrap();
        let lod_data = data.lod_data().unwrap();
        // A fade past every level: each pixel is traced at its level (at the default's early
        // fade most of this small frame fades out and traces nothing).
        let late = LodParams {
            fade_start: 16.0,
            ..LodParams::default()
        };
        let lod = render_frame(&scene, &tracer, Some((&late, &lod_data))).unwrap();
        assert!(lod.mean_level() > 1.0, "{}", lod.mean_level());
        assert!(lod.fade.iter().all(|f| *f < 1.0));
        let fetches = |f: &Frame| {
            f.record
                .height_fetches
                .iter()
                .map(|&x| u64::from(x))
                .sum::<u64>() as f64
        };
        assert!(fetches(&lod) < 0.5 * fetches(&flat));
        // Without the chain the trace refuses levels.
        let bare = MethodData {
            depth_scale: 0.1,
            ..MethodData::default()
        };
        let t = bare
            .tracer(&field, Method::Relief(ReliefParams::default()))
            .unwrap();
        assert!(render_frame(&scene, &t, Some((&late, &lod_data))).is_err());
    }

    #[test]
    fn flicker_of_a_still_sequence_is_zero() {
        let field = Builtin::Bumps.build(32);
        let pyramid = MinPyramid::build(&field);
        let scene = FrameScene {
            params: ground(16, 12),
            field: &field,
            light_world: shade::default_light(),
        };
        let a = supersampled_reference(&scene, &pyramid, 2).unwrap();
        assert_eq!(flicker(&[a.clone(), a.clone()]).unwrap(), 0.0);
        let moved = FrameScene {
            params: scene.params.with_ground_dolly(0.05),
            ..scene
        };
        let b = supersampled_reference(&moved, &pyramid, 2).unwrap();
        assert!(flicker(&[a, b]).unwrap() > 0.0);
        assert!(supersampled_reference(&scene, &pyramid, 0).is_err());
    }
}
