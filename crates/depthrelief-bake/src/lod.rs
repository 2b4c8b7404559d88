//! Footprint-aware tracing: the level of detail a pixel calls for, the surface traced at that
//! level, and the fade to the level's normal-mapped plane. WGSL twin: `shaders/lod.wgsl` (same
//! names, same `f32` arithmetic).
//!
//! ## The level
//!
//! A pixel's **footprint** is the larger of the lengths, in texels, of its uv derivatives along
//! the screen's x and y ([`footprint_texels`]): on the GPU the `dpdx` / `dpdy` of the
//! interpolated uv, on the CPU the same derivatives from the camera model
//! ([`crate::scene::PixelRay::duv_dx`]). The level is `L = max(0, log2(footprint) + bias)`
//! ([`lod_level`]): 0 wherever a pixel covers at most one texel, so close-ups trace exactly what
//! they traced before.
//!
//! ## The surface at a level
//!
//! The trace reads the mean mip chain ([`MeanMips`]). With `l = floor(L)` and `f = L − l`, the
//! surface is level `l`'s bilinear surface while `f < 1 − LOD_BLEND_BAND`, then blends linearly
//! into level `l + 1`'s over the last [`LOD_BLEND_BAND`] of the level (weight
//! [`blend_weight`]), reaching it exactly at `f = 1`: the surface is continuous in `L`, so no
//! seam shows where the level changes, and a pixel pays the second fetch only inside the band.
//! One height fetch there is two bilinear samples (two texture instructions, counted as two
//! fetches); elsewhere one.
//!
//! ## Steps
//!
//! A ray at level `L` crosses `2^L` times fewer texels of its level than of level 0, so the
//! searches whose step count is a parameter (relief's and the depth maps' linear steps, POM's
//! layers, the cone steps) take `ceil(n / 2^L)` steps, at least [`LOD_MIN_STEPS`]
//! ([`lod_steps`]), and the binary searches one halving fewer per whole level, at least 2
//! ([`lod_binary`]).
//!
//! ## Shading and the fade
//!
//! Above level 0 the hit is shaded with the level's mean normal
//! ([`crate::baked::MeanNormals`]: normal mapping's filtering). Beyond [`LodParams::fade_start`]
//! the colour fades over [`LodParams::fade_width`] levels ([`fade_weight`]) into what the relief
//! shows along the view at that level ([`crate::baked::VisibleMeans`]: the mean normal and depth
//! of the surface visible along each baked direction, which at a grazing view are the faces
//! turned to the camera, not the mean of all faces); at `fade = 1` nothing is traced, and the
//! pixel is that view-dependent normal-mapped plane (four fetches). See
//! [`crate::horizon::lod_pixel`].
//!
//! ## The exact methods
//!
//! `maxmip` and `depthmap-exact` trace level 0 exactly at every footprint below the fade (their
//! min pyramid and safe starts bound level 0, not a level's mean surface); the fade is what
//! makes their distant pixels cheap, and their shading is filtered like the other methods'.

use crate::baked::MeanMips;
use crate::height::HeightField;
use crate::methods::MethodId;
use glam::Vec2;
use thiserror::Error;

/// The share of each level over which the surface blends into the next one.
pub const LOD_BLEND_BAND: f32 = 0.5;
/// The fewest steps a footprint-scaled search takes ([`lod_steps`]).
pub const LOD_MIN_STEPS: u32 = 4;

/// A bad [`LodParams`].
#[derive(Debug, Error, PartialEq)]
pub enum LodError {
    /// A parameter is not finite or out of range.
    #[error("level of detail: {0}")]
    Invalid(String),
}

/// How footprint-aware tracing chooses its level and fades.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LodParams {
    /// Added to `log2(footprint)`, in levels (negative: sharper, more fetches).
    pub bias: f32,
    /// The level at which the relief starts to fade to the level's normal-mapped plane (like
    /// Unity HDRP's `_PPDLodThreshold`).
    pub fade_start: f32,
    /// The levels over which it fades (> 0).
    pub fade_width: f32,
}

impl Default for LodParams {
    /// The defaults of the methods that trace the level's mean surface (relief, POM, the depth
    /// maps, the cone maps; [`LodParams::for_method`]): bias 0, the fade from level 0.5 over 2
    /// levels. Their trace of a level's mean is smoother than the relief it stands for, so
    /// handing over early to what the relief shows along the view ([`crate::baked::VisibleMeans`])
    /// lowers both their colour error against the supersampled reference and their fetches;
    /// `docs/horizon/fade.md` has the measured starts.
    fn default() -> Self {
        Self {
            bias: 0.0,
            fade_start: 0.5,
            fade_width: 2.0,
        }
    }
}

/// The fade start of the exact methods ([`LodParams::for_method`]), in levels.
pub const EXACT_FADE_START: f32 = 1.75;

impl LodParams {
    /// The defaults for `method`. The methods that trace level 0 exactly (the registry's
    /// `exact` flag: `maxmip`, `depthmap-exact`) keep an unbiased point sample of the relief
    /// below the fade, which a prefiltered plane only beats at larger footprints: they fade
    /// from [`EXACT_FADE_START`]; every other method takes [`LodParams::default`].
    #[must_use]
    pub fn for_method(method: MethodId) -> Self {
        if method.info().exact {
            Self {
                fade_start: EXACT_FADE_START,
                ..Self::default()
            }
        } else {
            Self::default()
        }
    }

    /// Checks the parameters.
    ///
    /// # Errors
    /// [`LodError::Invalid`] for a bias or fade start that is not finite, a fade width that is
    /// not finite and positive, or a negative fade start.
    pub fn validate(&self) -> Result<(), LodError> {
        if !self.bias.is_finite() || self.bias.abs() > 16.0 {
            return Err(LodError::Invalid(format!("bias {} (-16..=16)", self.bias)));
        }
        if !(self.fade_start.is_finite() && (0.0..=64.0).contains(&self.fade_start)) {
            return Err(LodError::Invalid(format!(
                "fade start {} (0..=64 levels)",
                self.fade_start
            )));
        }
        if !(self.fade_width.is_finite() && self.fade_width > 0.0 && self.fade_width <= 64.0) {
            return Err(LodError::Invalid(format!(
                "fade width {} (> 0, at most 64 levels)",
                self.fade_width
            )));
        }
        Ok(())
    }

    /// The level and fade of a pixel whose footprint is `footprint` texels.
    #[must_use]
    pub fn lod(&self, footprint: f32) -> Lod {
        let level = lod_level(footprint, self.bias);
        Lod {
            level,
            fade: fade_weight(level, self.fade_start, self.fade_width),
        }
    }
}

/// The level of detail of one pixel: its level `L >= 0` and its fade in `[0, 1]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Lod {
    /// The level (0: the height field itself).
    pub level: f32,
    /// The fade toward the level's normal-mapped plane (0: full relief, 1: flat).
    pub fade: f32,
}

impl Lod {
    /// Level 0, no fade: what every trace did before levels existed.
    pub const FINEST: Lod = Lod {
        level: 0.0,
        fade: 0.0,
    };
}

/// The footprint in texels of a pixel whose uv changes by `duv_dx` and `duv_dy` per pixel
/// along the screen's x and y: `max(|duv_dx ⊙ (W, H)|, |duv_dy ⊙ (W, H)|)`. WGSL twin:
/// `footprint_texels`.
#[inline]
#[must_use]
pub fn footprint_texels(duv_dx: Vec2, duv_dy: Vec2, width: u32, height: u32) -> f32 {
    let size = Vec2::new(width as f32, height as f32);
    (duv_dx * size).length().max((duv_dy * size).length())
}

/// `max(0, log2(footprint) + bias)`: 0 for a footprint that is NaN or not positive, 128 + bias
/// for an infinite one (a pixel that reaches the horizon). WGSL twin: `lod_level`.
#[inline]
#[must_use]
pub fn lod_level(footprint: f32, bias: f32) -> f32 {
    if footprint.is_nan() || footprint <= 0.0 {
        return 0.0;
    }
    (footprint.min(f32::MAX).log2() + bias).max(0.0)
}

/// The fade at `level`: `clamp((level − start) / width, 0, 1)`. WGSL twin: `fade_weight`.
#[inline]
#[must_use]
pub fn fade_weight(level: f32, start: f32, width: f32) -> f32 {
    ((level - start) / width).clamp(0.0, 1.0)
}

/// The weight of level `floor(L) + 1` in the surface at `L`:
/// `clamp((f − (1 − LOD_BLEND_BAND)) / LOD_BLEND_BAND, 0, 1)`, `f` the fraction of `L`. WGSL
/// twin: `blend_weight`.
#[inline]
#[must_use]
pub fn blend_weight(level: f32) -> f32 {
    let f = level - level.floor();
    ((f - (1.0 - LOD_BLEND_BAND)) / LOD_BLEND_BAND).clamp(0.0, 1.0)
}

/// The binary halvings at `level` of a search of `n` at level 0: one fewer per whole level
/// (each level's texels are twice as wide, so the same precision in them takes one halving
/// less), at least `min(n, 2)`. WGSL twin: `lod_binary`.
#[inline]
#[must_use]
pub fn lod_binary(n: u32, level: f32) -> u32 {
    if level < 1.0 {
        return n;
    }
    let whole = level.floor().min(32.0) as u32;
    n.saturating_sub(whole).max(n.min(2))
}

/// The steps a search of `n` steps at level 0 takes at `level`: `ceil(n / 2^level)`, at least
/// `min(n, LOD_MIN_STEPS)`; `n` itself at level 0. WGSL twin: `lod_steps`.
#[inline]
#[must_use]
pub fn lod_steps(n: u32, level: f32) -> u32 {
    if level <= 0.0 {
        return n;
    }
    let scaled = (n as f32 * (-level).exp2()).ceil() as u32;
    scaled.max(n.min(LOD_MIN_STEPS))
}

/// The surface a trace reads at one level of detail: level `floor(L)` of the mean mip chain
/// blended into the next one by [`blend_weight`] (module documentation). At level 0 it is the
/// height field itself, sampled as before.
#[derive(Clone, Copy, Debug)]
pub struct Surface<'a> {
    base: &'a HeightField,
    fine: &'a HeightField,
    coarse: &'a HeightField,
    weight: f32,
    level: f32,
}

impl<'a> Surface<'a> {
    /// The height field itself (level 0).
    #[must_use]
    pub fn base(field: &'a HeightField) -> Self {
        Self {
            base: field,
            fine: field,
            coarse: field,
            weight: 0.0,
            level: 0.0,
        }
    }

    /// The surface at `level` of the chain `mips` of `field` (clamped to the chain's top, where
    /// the surface is the one-texel mean).
    #[must_use]
    pub fn at_level(field: &'a HeightField, mips: &'a MeanMips, level: f32) -> Self {
        if level <= 0.0 || level.is_nan() {
            return Self::base(field);
        }
        let top = mips.top() as f32;
        let level = level.min(top);
        let l = level.floor() as u32;
        let weight = if level >= top {
            0.0
        } else {
            blend_weight(level)
        };
        Self {
            base: field,
            fine: mips.level_or_base(field, l),
            coarse: mips.level_or_base(field, l + 1),
            weight,
            level,
        }
    }

    /// The level-0 field.
    #[must_use]
    pub fn field(&self) -> &'a HeightField {
        self.base
    }

    /// The level (clamped to the chain's top).
    #[must_use]
    pub fn level(&self) -> f32 {
        self.level
    }

    /// Whether this is the height field itself.
    #[must_use]
    pub fn is_base(&self) -> bool {
        self.level == 0.0
    }

    /// Texture instructions per sample: 1, or 2 inside the blend band.
    #[must_use]
    pub fn fetches_per_sample(&self) -> u32 {
        if self.weight > 0.0 {
            2
        } else {
            1
        }
    }

    /// The depth at `(u, v)` ([`Surface::fetches_per_sample`] fetches). WGSL twin:
    /// `sample_surface`.
    #[inline]
    #[must_use]
    pub fn sample(&self, u: f32, v: f32) -> f32 {
        let a = self.fine.sample(u, v);
        if self.weight > 0.0 {
            let b = self.coarse.sample(u, v);
            a + (b - a) * self.weight
        } else {
            a
        }
    }

    /// The depth and its gradient `(∂H/∂u, ∂H/∂v)` at `(u, v)`, blended as the depth is. WGSL
    /// twin: `sample_surface_gradient`.
    #[must_use]
    pub fn sample_with_gradient(&self, u: f32, v: f32) -> (f32, f32, f32) {
        let a = self.fine.sample_with_gradient(u, v);
        if self.weight > 0.0 {
            let b = self.coarse.sample_with_gradient(u, v);
            let w = self.weight;
            (
                a.0 + (b.0 - a.0) * w,
                a.1 + (b.1 - a.1) * w,
                a.2 + (b.2 - a.2) * w,
            )
        } else {
            a
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_from_footprint() {
        assert_eq!(lod_level(0.5, 0.0), 0.0);
        assert_eq!(lod_level(1.0, 0.0), 0.0);
        assert!((lod_level(8.0, 0.0) - 3.0).abs() < 1e-6);
        assert!((lod_level(8.0, -1.0) - 2.0).abs() < 1e-6);
        assert_eq!(lod_level(f32::NAN, 0.0), 0.0);
        assert!(lod_level(f32::INFINITY, 0.0) >= 127.0);
        let f = footprint_texels(Vec2::new(0.01, 0.0), Vec2::new(0.0, 0.002), 512, 256);
        assert!((f - 5.12).abs() < 1e-4, "{f}");
    }

    #[test]
    fn steps_and_fade() {
        assert_eq!(lod_steps(32, 0.0), 32);
        assert_eq!(lod_steps(32, 1.0), 16);
        assert_eq!(lod_steps(32, 1.5), 12);
        assert_eq!(lod_steps(32, 9.0), LOD_MIN_STEPS);
        assert_eq!(lod_steps(2, 5.0), 2);
        assert_eq!(lod_binary(6, 0.9), 6);
        assert_eq!(lod_binary(6, 2.5), 4);
        assert_eq!(lod_binary(6, 9.0), 2);
        assert_eq!(lod_binary(1, 9.0), 1);
        assert_eq!(fade_weight(4.0, 5.0, 2.0), 0.0);
        assert_eq!(LodParams::default().lod(64.0).fade, 1.0);
        assert_eq!(fade_weight(6.0, 5.0, 2.0), 0.5);
        assert_eq!(fade_weight(9.0, 5.0, 2.0), 1.0);
        assert!(LodParams::default().validate().is_ok());
        let bad = LodParams {
            fade_width: 0.0,
            ..LodParams::default()
        };
        assert!(bad.validate().is_err());
    }

    #[test]
    fn the_surface_is_continuous_across_levels() {
        let f = crate::builtin::Builtin::Bumps.build(64);
        let m = MeanMips::build(&f);
        let (u, v) = (0.37, 0.61);
        // Just below an integer level the surface is the next level's, up to the blend.
        for l in 1..m.top() {
            let below = Surface::at_level(&f, &m, l as f32 - 1e-4).sample(u, v);
            let at = Surface::at_level(&f, &m, l as f32).sample(u, v);
            assert!((below - at).abs() < 1e-3, "level {l}: {below} vs {at}");
        }
        // Level 0 is the field, one fetch.
        let s = Surface::at_level(&f, &m, 0.0);
        assert!(s.is_base());
        assert_eq!(s.sample(u, v), f.sample(u, v));
        assert_eq!(s.fetches_per_sample(), 1);
        // Inside the band: two fetches; below it: one.
        assert_eq!(Surface::at_level(&f, &m, 2.75).fetches_per_sample(), 2);
        assert_eq!(Surface::at_level(&f, &m, 2.25).fetches_per_sample(), 1);
        // Past the top: the one-texel mean.
        let top = Surface::at_level(&f, &m, 40.0);
        assert!((top.sample(u, v) - m.level(m.top()).unwrap().texel(0, 0)).abs() < 1e-7);
    }
}
