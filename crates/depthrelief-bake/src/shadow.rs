//! Self-shadows of the relief (paper 4.1, `docs/method.md` §4): is the visible hit `X` lit by
//! a directional light? WGSL twin: `shaders/shadow.wgsl` (same names, same `f32` arithmetic).
//!
//! ## The light ray
//!
//! For the unit tangent-space direction **toward** the light `L` (`L.z > 0`), the light ray
//! leaves the hit `X = (hit_uv, hit_d)` toward the light with
//! `light_slope = depth_scale · (L.x, L.y) / L.z` ([`light_slope`]): its point at depth
//! `d' <= hit_d` is `hit_uv + light_slope · (hit_d − d')` (the `light_slope_u`, `light_slope_v`
//! channels of the ray record, `docs/method.md` §6). Seen from the light it is an ordinary ray
//! of height-field space ([`shadow_ray`]): it crosses the reference plane at
//! `C = hit_uv + light_slope · hit_d` and goes in with slope `−light_slope`, reaching `X` at
//! depth `hit_d`.
//!
//! ## The verdict
//!
//! `X` is lit when the light ray's first hit from `C` is `X`, within [`SHADOW_TOLERANCE`] in
//! depth: no point of the light ray shallower than `hit_d − tolerance` is solid. The tolerance
//! absorbs the view method's own error (its hit is the solid bound of a binary search, a hair
//! inside the surface) and the 8-bit depth maps' rounding; a point on a slope facing away
//! from the light is shadowed by its own surface, since the light ray then reaches it from
//! inside the solid. Where the light is below [`LIGHT_MIN_Z`] (at or under the macro
//! surface's horizon, where the shading has faded the direct light out anyway) the hit is
//! shadowed without a test and its light slope is NaN.
//!
//! ## The three tests
//!
//! - [`shadow_depthmap`], the paper's: the direction bin of the light ray (as for a view ray,
//!   [`crate::directions::Directions::select_with`]), its stored depth at `C`, eq. 1 for the
//!   start `P` on the light ray, then a march from `P` toward `X` ([`shadow_march`]).
//! - [`shadow_relief`], the baseline (Policarpo et al. 2005): the same march from `C` itself,
//!   samples `k / linear` (`k >= 1`), the view ray's step.
//! - [`shadow_depthmap_exact`], ours beyond the paper (`docs/method.md` §9): the light ray's
//!   safe start ([`crate::baked::SafeStarts`], one fetch), then the min-pyramid walk of
//!   `depthmap-exact` up to `hit_d − tolerance`: lit when it finds no hit there, the exact
//!   test's verdict to `f32` rounding.
//! - [`shadow_exact`], the ground truth: the exact first hit of the light ray
//!   ([`crate::exact::first_hit_from`], `f64`) against `hit_d − tolerance`.
//!
//! Both marches stop at the first solid sample (shadowed: the hit found is in front of `X`)
//! or after the sample at `hit_d − tolerance` itself (lit), so no binary search is spent on a
//! verdict. Their fetches are the **shadow ray's**, counted apart from the view ray's.

use crate::bake::DepthMapSet;
use crate::baked::{MinPyramid, SafeStarts};
use crate::directions::PolarChoice;
use crate::exact;
use crate::height::HeightField;
use crate::methods::common::Fetcher;
use crate::methods::depthmap::depthmap_start;
use crate::methods::depthmap_exact::exact_start_level;
use crate::methods::maxmip::{walk_pyramid, Climb};
use crate::methods::{exact_walk_data, MethodError, Precomputed};
use crate::ray::ViewRay;
use glam::{Vec2, Vec3};

/// Depth tolerance of the verdict: `X` is lit when nothing on the light ray shallower than
/// `hit_d − SHADOW_TOLERANCE` is solid. Twin: `SHADOW_TOLERANCE` in `shadow.wgsl`.
pub const SHADOW_TOLERANCE: f32 = 0.02;

/// Default linear steps of the shadow marches: the step `1 / 128` is what keeps the lit/shadow
/// verdict within 1 % of the exact test on the rocks plane with the light at 70° (at `1 / 32`,
/// the view ray's step, both marches miss the thin rock tips a grazing light ray clips on
/// 2.5 % of the pixels; `tests/shadows.rs` has the figures).
pub const DEFAULT_SHADOW_LINEAR: u32 = 128;

/// Smallest `L.z` (unit light direction, tangent space) for which a shadow ray is traced;
/// below it the hit is shadowed without one (the shading's horizon fade,
/// `clamp(10 · L.z, 0, 1)`, is then at most 0.1).
pub const LIGHT_MIN_Z: f32 = 0.01;

/// The most walk iterations of [`shadow_depthmap_exact`] (as `depthmap-exact`'s default); at the
/// cap the hit is shadowed. Twin: `SHADOW_MAX_ITERATIONS` in `shadow.wgsl`.
pub const SHADOW_MAX_ITERATIONS: u32 = 4096;

/// Which shadow test.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ShadowMethod {
    /// The paper's: depth-map start on the light ray, then a march toward the hit.
    #[default]
    DepthMap,
    /// Relief mapping's shadow march from the light ray's entry `C` (Policarpo et al.).
    Relief,
    /// Ours: the light ray's safe start, then the exact pyramid walk up to the hit.
    DepthMapExact,
    /// The exact first hit of the light ray (CPU only).
    Exact,
}

impl ShadowMethod {
    /// Stable name: `depthmap`, `relief`, `depthmap-exact` or `exact`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            ShadowMethod::DepthMap => "depthmap",
            ShadowMethod::Relief => "relief",
            ShadowMethod::DepthMapExact => "depthmap-exact",
            ShadowMethod::Exact => "exact",
        }
    }

    /// Whether the test reads the depth maps.
    #[must_use]
    pub fn needs_depth_maps(self) -> bool {
        self == ShadowMethod::DepthMap
    }

    /// Whether the test reads the min pyramid and the safe starts.
    #[must_use]
    pub fn needs_safe_starts(self) -> bool {
        self == ShadowMethod::DepthMapExact
    }
}

/// Parameters of the shadow marches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowParams {
    /// Linear steps over the full depth: the march's step is `1 / linear`, the same for both
    /// marches. At least 1.
    pub linear: u32,
    /// [`SHADOW_TOLERANCE`] unless changed.
    pub tolerance: f32,
    /// The polar ring choice of the depth-map start (the paper's zenith side by default).
    pub polar_choice: PolarChoice,
}

impl Default for ShadowParams {
    /// [`DEFAULT_SHADOW_LINEAR`] steps, [`SHADOW_TOLERANCE`], zenith side.
    fn default() -> Self {
        Self {
            linear: DEFAULT_SHADOW_LINEAR,
            tolerance: SHADOW_TOLERANCE,
            polar_choice: PolarChoice::ZenithSide,
        }
    }
}

impl ShadowParams {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`MethodError::Invalid`] for 0 or more than 4096 steps or a tolerance outside `[0, 1]`.
    pub fn validate(&self) -> Result<(), MethodError> {
        if self.linear == 0 || self.linear > 4096 {
            return Err(MethodError::Invalid(format!(
                "shadow linear steps {} (1..=4096)",
                self.linear
            )));
        }
        if !(0.0..=1.0).contains(&self.tolerance) {
            return Err(MethodError::Invalid(format!(
                "shadow tolerance {} (0..=1)",
                self.tolerance
            )));
        }
        Ok(())
    }
}

/// The verdict of one shadow test and what it cost.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ShadowTrace {
    /// Whether the hit is lit.
    pub lit: bool,
    /// Height fetches of the shadow ray (for [`ShadowMethod::Exact`]: cells solved).
    pub height_fetches: u32,
    /// Depth-map fetches of the shadow ray.
    pub depthmap_fetches: u32,
}

impl ShadowTrace {
    /// All fetches of the shadow ray, height and depth-map together.
    #[must_use]
    pub fn fetches(&self) -> u32 {
        self.height_fetches + self.depthmap_fetches
    }
}

/// The light slope of a unit (or any length) tangent-space direction toward the light:
/// `depth_scale · (L.x, L.y) / L.z`, `None` where `L.z` of the normalised `L` is below
/// [`LIGHT_MIN_Z`] (or `L` is not finite). Twin: `light_slope` in `shadow.wgsl`, which returns
/// NaN there.
#[must_use]
pub fn light_slope(light_t: Vec3, depth_scale: f32) -> Option<Vec2> {
    let l = light_t.normalize_or_zero();
    if !l.is_finite() || l.z.is_nan() || l.z < LIGHT_MIN_Z {
        return None;
    }
    Some(depth_scale * Vec2::new(l.x, l.y) / l.z)
}

/// The light ray seen from the light: enters the reference plane at
/// `C = hit_uv + light_slope · hit_d` and goes in with slope `−light_slope`, so that its point
/// at depth `hit_d` is the hit. Twin: `shadow_ray`.
#[inline]
#[must_use]
pub fn shadow_ray(hit_uv: Vec2, hit_d: f32, light_slope: Vec2) -> ViewRay {
    ViewRay::new(hit_uv + light_slope * hit_d, -light_slope)
}

/// The march of both shadow tests: samples `d_from`, `d_from + step`, … (added up one step at a
/// time) while they are shallower than `d_end`, then `d_end` itself; a sample at depth `<= 0`
/// is free without a fetch. Returns `true` (lit) when every sample is free, `false` at the
/// first solid one. Twin: `shadow_march`.
#[inline]
pub fn shadow_march(f: &mut Fetcher<'_>, d_from: f32, d_end: f32, step: f32) -> bool {
    let mut d = d_from;
    loop {
        let last = d >= d_end;
        let s = if last { d_end } else { d };
        if s > 0.0 && f.is_inside(s) {
            return false;
        }
        if last {
            return true;
        }
        d += step;
    }
}

/// Relief mapping's shadow test (the baseline): from the light ray's entry, samples at
/// `k / linear` (`k >= 1`) up to `hit_d − tolerance`. Twin: `shadow_relief`.
#[must_use]
pub fn shadow_relief(
    field: &HeightField,
    hit_uv: Vec2,
    hit_d: f32,
    light_slope: Vec2,
    params: ShadowParams,
) -> ShadowTrace {
    let ray = shadow_ray(hit_uv, hit_d, light_slope);
    let mut f = Fetcher::new(field, &ray);
    let step = 1.0 / params.linear as f32;
    let lit = shadow_march(&mut f, step, hit_d - params.tolerance, step);
    ShadowTrace {
        lit,
        height_fetches: f.height_fetches,
        depthmap_fetches: 0,
    }
}

/// The paper's shadow test: the light ray's direction bin, its stored first-hit depth at the
/// entry `C` (one depth-map fetch), eq. 1 for the start `P` on the light ray, then the march
/// from `P` toward the hit. Twin: `shadow_depthmap`.
#[must_use]
pub fn shadow_depthmap(
    field: &HeightField,
    maps: &DepthMapSet,
    hit_uv: Vec2,
    hit_d: f32,
    light_slope: Vec2,
    depth_scale: f32,
    params: ShadowParams,
) -> ShadowTrace {
    let ray = shadow_ray(hit_uv, hit_d, light_slope);
    let v = ray.tangent_dir(depth_scale);
    let layer = maps.directions.select_with(v, params.polar_choice);
    let s = maps.directions.tangent_dir(layer);
    let h = maps.fetch(layer, ray.entry);
    let d_start = depthmap_start(h, s, v);
    let mut f = Fetcher::new(field, &ray);
    let step = 1.0 / params.linear as f32;
    let lit = shadow_march(&mut f, d_start, hit_d - params.tolerance, step);
    ShadowTrace {
        lit,
        height_fetches: f.height_fetches,
        depthmap_fetches: 1,
    }
}

/// Ours: the light ray's safe start at its entry `C` (one fetch), then the min-pyramid walk of
/// `depthmap-exact` from there to `hit_d − tolerance`; lit when the walk finds no hit before. A
/// hit within the tolerance of the plane is lit without a fetch. Twin: `shadow_depthmap_exact`.
#[must_use]
#[allow(clippy::too_many_arguments)]
pub fn shadow_depthmap_exact(
    field: &HeightField,
    pyramid: &MinPyramid,
    starts: &SafeStarts,
    hit_uv: Vec2,
    hit_d: f32,
    light_slope: Vec2,
    depth_scale: f32,
    params: ShadowParams,
) -> ShadowTrace {
    let ray = shadow_ray(hit_uv, hit_d, light_slope);
    let d_end = hit_d - params.tolerance;
    if d_end <= 0.0 {
        return ShadowTrace {
            lit: true,
            ..ShadowTrace::default()
        };
    }
    let v = ray.tangent_dir(depth_scale);
    let d_start = starts.fetch(ray.entry, v);
    if d_start >= d_end {
        return ShadowTrace {
            lit: true,
            height_fetches: 0,
            depthmap_fetches: 1,
        };
    }
    let sx = ray.slope.x * field.width() as f32;
    let sy = ray.slope.y * field.height() as f32;
    let level = exact_start_level(sx, sy, pyramid.top());
    let t = walk_pyramid(
        field,
        pyramid,
        &ray,
        0.0,
        (d_start, d_end),
        level,
        Climb::Roomy,
        SHADOW_MAX_ITERATIONS,
    );
    ShadowTrace {
        lit: t.hit_d >= d_end,
        height_fetches: t.height_fetches,
        depthmap_fetches: t.depthmap_fetches + 1,
    }
}

/// The exact shadow test: the exact first hit of the light ray (`f64`) is lit when it is not
/// shallower than `hit_d − tolerance`. Its height-fetch count is the number of cells solved.
#[must_use]
pub fn shadow_exact(
    field: &HeightField,
    hit_uv: Vec2,
    hit_d: f32,
    light_slope: Vec2,
    tolerance: f32,
) -> ShadowTrace {
    let ray = shadow_ray(hit_uv, hit_d, light_slope);
    let e = exact::first_hit_from(
        field,
        f64::from(ray.entry.x),
        f64::from(ray.entry.y),
        f64::from(ray.slope.x),
        f64::from(ray.slope.y),
    );
    ShadowTrace {
        lit: e.d >= f64::from(hit_d) - f64::from(tolerance),
        height_fetches: e.cells,
        depthmap_fetches: 0,
    }
}

/// A shadow test bound to its field, depth scale and (for [`ShadowMethod::DepthMap`]) depth
/// maps, checked once; then [`ShadowTracer::test`] tests hits.
#[derive(Clone, Copy, Debug)]
pub struct ShadowTracer<'a> {
    field: &'a HeightField,
    maps: Option<&'a DepthMapSet>,
    pyramid: Option<&'a MinPyramid>,
    starts: Option<&'a SafeStarts>,
    depth_scale: f32,
    method: ShadowMethod,
    params: ShadowParams,
}

impl<'a> ShadowTracer<'a> {
    /// Binds `method` to `field` at `depth_scale`, with `maps` for [`ShadowMethod::DepthMap`].
    ///
    /// # Errors
    /// Missing or incompatible depth maps, a non-positive depth scale or bad parameters.
    pub fn new(
        field: &'a HeightField,
        depth_scale: f32,
        method: ShadowMethod,
        params: ShadowParams,
        maps: Option<&'a DepthMapSet>,
    ) -> Result<Self, MethodError> {
        Self::with_precomputed(
            field,
            depth_scale,
            method,
            params,
            Precomputed {
                maps,
                ..Precomputed::default()
            },
        )
    }

    /// As [`ShadowTracer::new`] with every piece of baked data the test may read: the depth maps
    /// ([`ShadowMethod::DepthMap`]), the min pyramid and the safe starts
    /// ([`ShadowMethod::DepthMapExact`]).
    ///
    /// # Errors
    /// As [`ShadowTracer::new`], and a missing or incompatible pyramid or safe starts for
    /// [`ShadowMethod::DepthMapExact`].
    pub fn with_precomputed(
        field: &'a HeightField,
        depth_scale: f32,
        method: ShadowMethod,
        params: ShadowParams,
        data: Precomputed<'a>,
    ) -> Result<Self, MethodError> {
        let maps = data.maps;
        if !(depth_scale.is_finite() && depth_scale > 0.0) {
            return Err(MethodError::Invalid(format!(
                "depth scale {depth_scale} must be finite and > 0"
            )));
        }
        params.validate()?;
        if method.needs_depth_maps() {
            let m = maps.ok_or(MethodError::MissingDepthMaps("shadow depthmap"))?;
            m.check_compatible(field, depth_scale)?;
        }
        if method.needs_safe_starts() {
            exact_walk_data(field, depth_scale, data, "shadow depthmap-exact")?;
        }
        Ok(Self {
            field,
            maps,
            pyramid: data.pyramid,
            starts: data.starts,
            depth_scale,
            method,
            params,
        })
    }

    /// The method.
    #[must_use]
    pub fn method(&self) -> ShadowMethod {
        self.method
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> ShadowParams {
        self.params
    }

    /// Tests the hit at depth `hit_d` of `view` for the light slope `light_slope` (`None` or a
    /// non-finite slope: the light is below the horizon, shadowed without a fetch).
    #[must_use]
    pub fn test(&self, view: &ViewRay, hit_d: f32, light_slope: Option<Vec2>) -> ShadowTrace {
        let Some(ls) = light_slope.filter(|s| s.is_finite()) else {
            return ShadowTrace::default();
        };
        let hit_uv = view.uv_at(hit_d);
        match self.method {
            ShadowMethod::DepthMap => shadow_depthmap(
                self.field,
                self.maps.expect("checked in new"),
                hit_uv,
                hit_d,
                ls,
                self.depth_scale,
                self.params,
            ),
            ShadowMethod::Relief => shadow_relief(self.field, hit_uv, hit_d, ls, self.params),
            ShadowMethod::DepthMapExact => shadow_depthmap_exact(
                self.field,
                self.pyramid.expect("checked in new"),
                self.starts.expect("checked in new"),
                hit_uv,
                hit_d,
                ls,
                self.depth_scale,
                self.params,
            ),
            ShadowMethod::Exact => {
                shadow_exact(self.field, hit_uv, hit_d, ls, self.params.tolerance)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn light_slope_follows_the_record_convention() {
        // Light at 45° toward +u: one unit of depth back toward the light moves depth_scale in u.
        let l = Vec3::new(1.0, 0.0, 1.0);
        let s = light_slope(l, 0.1).unwrap();
        assert!((s - Vec2::new(0.1, 0.0)).length() < 1e-6);
        // The shadow ray reaches the hit at its depth.
        let ray = shadow_ray(Vec2::new(0.3, 0.4), 0.5, s);
        assert!((ray.uv_at(0.5) - Vec2::new(0.3, 0.4)).length() < 1e-6);
        assert!((ray.entry - Vec2::new(0.35, 0.4)).length() < 1e-6);
        // At or under the horizon: no test.
        assert!(light_slope(Vec3::new(1.0, 0.0, 0.0), 0.1).is_none());
        assert!(light_slope(Vec3::new(1.0, 0.0, -0.5), 0.1).is_none());
    }

    #[test]
    fn a_wall_between_the_light_and_the_hit_shadows_it() {
        // Floor at depth 1 with one wall of texels at depth 0 at column 8 of 16.
        let mut d = vec![1.0f32; 16];
        d[8] = 0.0;
        let field = HeightField::from_depths(16, 1, d)
            .unwrap()
            .with_addressing(crate::Addressing::Clamp);
        let p = ShadowParams::default();
        // Hit on the floor at u = 0.25 (texel 3.5), light from +u at 45°, depth scale 0.5:
        // the light ray climbs 0.5 uv per unit depth, crossing the wall at u = 0.53.
        let ls = Vec2::new(0.5, 0.0);
        let hit = Vec2::new(0.25, 0.5);
        assert!(!shadow_relief(&field, hit, 1.0, ls, p).lit);
        assert!(!shadow_exact(&field, hit, 1.0, ls, p.tolerance).lit);
        // Light from −u: nothing in the way.
        assert!(shadow_relief(&field, hit, 1.0, -ls, p).lit);
        assert!(shadow_exact(&field, hit, 1.0, -ls, p.tolerance).lit);
        // A hit within the tolerance of the plane is lit without a fetch.
        let t = shadow_relief(&field, hit, 0.01, ls, p);
        assert!(t.lit && t.height_fetches == 0);
    }
}
