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

use crate::baked::{MeanMips, MinPyramid};
use crate::height::HeightField;
use crate::lod::{faded_ray, Lod, LodParams, Surface};
use crate::methods::{MaxMipParams, Method, MethodError, Precomputed, Tracer};
use crate::record::RayRecord;
use crate::scene::{self, Camera, PixelRay, SceneError, SceneParams};
use crate::shade;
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
    ray: &crate::ViewRay,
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

/// The level of detail of pixel `p` under `lod` (`None`: [`Lod::FINEST`]).
#[must_use]
pub fn pixel_lod(p: &PixelRay, field: &HeightField, lod: Option<&LodParams>) -> Lod {
    lod.map_or(Lod::FINEST, |params| {
        params.lod(crate::lod::footprint_texels(
            p.duv_dx,
            p.duv_dy,
            field.width(),
            field.height(),
        ))
    })
}

/// A frame of `tracer` on `scene`, one ray per pixel centre, footprint-aware with `lod` (the
/// tracer then needs the mean mip chain, [`Precomputed::mips`]) or at level 0 without.
///
/// # Errors
/// Bad scene or level-of-detail parameters; a tracer without the mip chain given `lod`.
pub fn render_frame(
    scene: &FrameScene<'_>,
    tracer: &Tracer<'_>,
    mips: Option<&MeanMips>,
    lod: Option<&LodParams>,
) -> Result<Frame, FrameError> {
    if let Some(l) = lod {
        l.validate()?;
    }
    let params = &scene.params;
    let rays = scene::pixel_rays(params)?;
    let field = scene.field;
    let background = background_linear();
    let per_pixel: Vec<Option<(Lod, crate::ViewRay, crate::methods::Trace, [f32; 3])>> = rays
        .par_iter()
        .map(|p| -> Result<_, FrameError> {
            let Some(p) = p else { return Ok(None) };
            let l = pixel_lod(p, field, lod);
            let trace = tracer.trace_lod(&p.ray, l)?;
            let surface = match (mips, l.level > 0.0) {
                (Some(m), true) => Surface::at_level(field, m, l.level),
                _ => Surface::base(field),
            };
            let ray = faded_ray(&p.ray, l.fade.min(1.0));
            let ray = if l.fade >= 1.0 {
                crate::ViewRay::new(p.ray.entry, Vec2::ZERO)
            } else {
                ray
            };
            let colour = shade_hit(
                &surface,
                &ray,
                trace.hit_d,
                params.depth_scale,
                p.to_tangent(scene.light_world),
            );
            Ok(Some((l, ray, trace, colour)))
        })
        .collect::<Result<_, _>>()?;
    let mut record = RayRecord::new(params.width, params.height);
    let n = params.pixels();
    let (mut colour, mut coverage, mut level) = (vec![background; n], vec![0.0; n], vec![0.0; n]);
    for (i, px) in per_pixel.iter().enumerate() {
        if let Some((l, ray, trace, c)) = px {
            record.set(
                i,
                ray,
                trace.hit_d,
                trace.height_fetches,
                trace.depthmap_fetches,
            );
            colour[i] = *c;
            coverage[i] = 1.0;
            level[i] = l.level;
        }
    }
    if lod.is_some() {
        record.set_optional("lod_level", level.clone());
    }
    Ok(Frame {
        width: params.width,
        height: params.height,
        colour,
        coverage,
        level,
        record,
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
        let frame = render_frame(&scene, &tracer, None, None).unwrap();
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
        .with_mips(&field);
        let scene = FrameScene {
            params: ground(48, 32),
            field: &field,
            light_world: shade::default_light(),
        };
        let tracer = data
            .tracer(&field, Method::Relief(ReliefParams::default()))
            .unwrap();
        let flat = render_frame(&scene, &tracer, None, None).unwrap();
        let lod = render_frame(
            &scene,
            &tracer,
            data.mips.as_ref(),
            Some(&LodParams::default()),
        )
        .unwrap();
        assert!(lod.mean_level() > 1.0, "{}", lod.mean_level());
        let fetches = |f: &Frame| f.record.height_fetches.iter().map(|&x| u64::from(x)).sum::<u64>() as f64;
        assert!(fetches(&lod) < 0.5 * fetches(&flat));
        // Without the chain the trace refuses levels.
        let bare = MethodData {
            depth_scale: 0.1,
            ..MethodData::default()
        };
        let t = bare
            .tracer(&field, Method::Relief(ReliefParams::default()))
            .unwrap();
        assert!(render_frame(&scene, &t, None, Some(&LodParams::default())).is_err());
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
