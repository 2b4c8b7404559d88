//! Ambient occlusion of the relief from the depth maps (paper 4.2, `docs/method.md` §4). WGSL
//! twin of the run-time form: `shaders/ao.wgsl` (same names).
//!
//! ## The integral
//!
//! The ambient accessibility of a surface point `p` is the obscurance integral over the
//! hemisphere `Ω` about the **reference plane's** normal `N` (the hemisphere the depth maps
//! sample), `A_p = 1/π ∫_Ω V(p, ω) (N·ω) dω`, with `V = 1` where `p` is seen from direction `ω`
//! and 0 where it is not; `A_p` is in `[0, 1]`, 1 for a fully open point (so the occlusion of
//! the paper is `1 − A_p`).
//!
//! **Visibility.** For a direction `ω` out of the surface, let `s = −ω` be the direction into
//! the relief and `(a, b) = depth_scale · (s.x, s.y) / −s.z` its slope. The ray along `s` that
//! passes through `p = (p_uv, p_d)` enters the reference plane at `C = p_uv − (a, b) · p_d`, and
//! `p` is seen from `ω` when that ray's first hit is not shallower than `p_d − tolerance`
//! ([`AO_TOLERANCE`]). With a sampled direction of the bake, the depth map of that direction
//! stores the first hit from `C` ([`ao_visible`]), exactly along the ray (no eq. 1 projection:
//! the paper's "the approximate point lies on the vector from the sampling point"), so:
//!
//! 1. one depth-map fetch at `C`: where the stored depth `h` is not shallower than
//!    `p_d − tolerance`, `p` is seen (the stored maps keep the *shallowest* hit of their block,
//!    so a stored hit behind `p` is a safe answer) and no height fetch is spent;
//! 2. otherwise the stored hit may be an occluder, or only a shallower neighbour in the
//!    min-downscaled block: the paper's ray cast from `h` toward `p` decides, the march of the
//!    shadow test ([`crate::shadow::shadow_march`], step `1 / linear`): `p` is seen when no sample
//!    shallower than `p_d − tolerance` is solid.
//!
//! A lookup alone (step 1 as the whole test) would call every point occluded whose block holds
//! a shallower hit: with 32² maps on a 512² field that is most of them (`tests/ao.rs` measures
//! it). The exact reference ([`ao_exact`]) asks the exact intersector instead, over the whole
//! hemisphere.
//!
//! ## The quadratures
//!
//! An [`AoDirections`] is a list of baked layers with weights summing to 1:
//!
//! - [`AoDirections::all`]: every distinct baked direction, each weighted by the
//!   cosine-weighted solid angle of its cell of the `(θ, φ)` grid (polar cell
//!   `[θ_j − Δθ/2, θ_j + Δθ/2]`, the zenith cap `[0, Δθ/2]`, the last ring's cell reaching the
//!   horizon; cell weight `Δφ / 2π · (sin² θ_hi − sin² θ_lo)`). The baked form uses it.
//! - [`AoDirections::bands`]: the run-time subset. The hemisphere is cut into `rings` bands of
//!   equal cosine weight (`sin² θ` in `[i / rings, (i + 1) / rings]`), each served by the baked
//!   ring nearest its median angle `asin √((i + ½) / rings)`, at every `azimuth_stride`-th
//!   baked azimuth (odd bands shifted by half a stride, so neighbouring bands do not line up);
//!   every sample weighs the same, `1 / (rings · azimuth / azimuth_stride)`. The WGSL
//!   computes the same list in the shader.
//!
//! ## The three forms
//!
//! - **Run time** ([`ao_runtime`]): at the hit, the test above for every direction of the
//!   subset ([`AoParams::default`]: 3 bands × 8 azimuths = 24 depth-map fetches, plus the
//!   marches' height fetches).
//! - **Baked** ([`BakedAo`]): a texture over the height field's texels computed at bake time
//!   with [`AoDirections::all`] and the same test ([`BakedAo::from_maps`]), read at the hit
//!   with one bilinear fetch. It does not depend on the view.
//! - **Exact** ([`ao_exact`]): `n × n` stratified cosine-weighted rays over the continuous
//!   hemisphere per point, each traced with [`crate::exact::first_hit_from`].

use crate::bake::{BakeError, DepthMapSet};
use crate::directions::Directions;
use crate::exact;
use crate::height::HeightField;
use crate::methods::common::Fetcher;
use crate::methods::MethodError;
use crate::ray::ViewRay;
use crate::shadow::shadow_march;
use glam::Vec2;
use rayon::prelude::*;

/// Depth tolerance of the visibility test: `p` is seen from a direction when the first hit of
/// the ray through it is not shallower than `p_d − AO_TOLERANCE` (the same in the exact
/// reference). Twin: `AO_TOLERANCE` in `ao.wgsl`.
pub const AO_TOLERANCE: f32 = 0.02;

/// Default bands of the run-time subset.
pub const DEFAULT_AO_RINGS: u32 = 3;
/// Default azimuth stride of the run-time subset (every 4th of 32 azimuths: 8).
pub const DEFAULT_AO_AZIMUTH_STRIDE: u32 = 4;
/// Default linear steps of the visibility march.
pub const DEFAULT_AO_LINEAR: u32 = 32;
/// Default rays per side of the exact reference (`16 × 16 = 256` rays per point).
pub const DEFAULT_EXACT_AO_RAYS_PER_SIDE: u32 = 16;

/// Which ambient-occlusion form.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum AoMethod {
    /// At run time from a subset of the baked directions.
    #[default]
    Runtime,
    /// From the texture baked with every direction, one fetch.
    Baked,
    /// Many exact rays per point (CPU only).
    Exact,
}

impl AoMethod {
    /// Stable name: `runtime`, `baked` or `exact`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            AoMethod::Runtime => "runtime",
            AoMethod::Baked => "baked",
            AoMethod::Exact => "exact",
        }
    }
}

/// One direction of an AO quadrature.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AoSample {
    /// The baked layer (direction).
    pub layer: u32,
    /// Its weight; the weights of a list sum to 1.
    pub weight: f32,
}

/// A quadrature of the hemisphere on baked directions.
#[derive(Clone, Debug, PartialEq)]
pub struct AoDirections {
    /// The grid the layers belong to.
    pub directions: Directions,
    /// The samples.
    pub samples: Vec<AoSample>,
}

impl AoDirections {
    /// Every distinct baked direction (the zenith ring once), weighted by its cell.
    #[must_use]
    pub fn all(directions: Directions) -> Self {
        let dt = f64::from(directions.polar_step());
        let mut samples = Vec::new();
        for j in 0..directions.polar {
            let lo = (f64::from(j) - 0.5).max(0.0) * dt;
            let hi = if j + 1 == directions.polar {
                std::f64::consts::FRAC_PI_2
            } else {
                (f64::from(j) + 0.5) * dt
            };
            let ring = hi.sin().powi(2) - lo.sin().powi(2);
            if j == 0 {
                samples.push(AoSample {
                    layer: 0,
                    weight: ring as f32,
                });
            } else {
                for k in 0..directions.azimuth {
                    samples.push(AoSample {
                        layer: directions.layer(j, k),
                        weight: (ring / f64::from(directions.azimuth)) as f32,
                    });
                }
            }
        }
        Self {
            directions,
            samples,
        }
    }

    /// The run-time subset: `rings` bands of equal cosine weight, each on the baked ring
    /// nearest its median angle, at every `azimuth_stride`-th azimuth (odd bands shifted by
    /// half a stride, rounded down). Twin: `ao_band_layer` in `ao.wgsl`.
    ///
    /// # Errors
    /// [`MethodError::Invalid`] unless `1 <= rings <= 64` and `azimuth_stride` divides the
    /// azimuth count.
    pub fn bands(
        directions: Directions,
        rings: u32,
        azimuth_stride: u32,
    ) -> Result<Self, MethodError> {
        check_bands(directions, rings, azimuth_stride)?;
        let per_ring = directions.azimuth / azimuth_stride;
        let weight = 1.0 / (rings * per_ring) as f32;
        let mut samples = Vec::with_capacity((rings * per_ring) as usize);
        for i in 0..rings {
            for m in 0..per_ring {
                samples.push(AoSample {
                    layer: ao_band_layer(directions, rings, azimuth_stride, i, m),
                    weight,
                });
            }
        }
        Ok(Self {
            directions,
            samples,
        })
    }

    /// Number of directions (= depth-map fetches of one run-time evaluation).
    #[must_use]
    pub fn len(&self) -> usize {
        self.samples.len()
    }

    /// Whether there are none.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }
}

fn check_bands(directions: Directions, rings: u32, azimuth_stride: u32) -> Result<(), MethodError> {
    if !(1..=64).contains(&rings)
        || azimuth_stride == 0
        || !directions.azimuth.is_multiple_of(azimuth_stride)
    {
        return Err(MethodError::Invalid(format!(
            "AO subset of {rings} bands (1..=64) at azimuth stride {azimuth_stride} (a divisor of {})",
            directions.azimuth
        )));
    }
    Ok(())
}

/// The baked ring serving band `i` of `rings`: the one nearest the band's median polar angle
/// `asin √((i + ½) / rings)`. Twin: `ao_band_ring`.
#[must_use]
pub fn ao_band_ring(directions: Directions, rings: u32, i: u32) -> u32 {
    let median = ((i as f32 + 0.5) / rings as f32).sqrt().asin();
    let j = (median / directions.polar_step()).round();
    (j.max(0.0) as u32).min(directions.polar - 1)
}

/// Layer of sample `m` of band `i` in [`AoDirections::bands`]. Twin: `ao_band_layer`.
#[must_use]
pub fn ao_band_layer(
    directions: Directions,
    rings: u32,
    azimuth_stride: u32,
    i: u32,
    m: u32,
) -> u32 {
    let j = ao_band_ring(directions, rings, i);
    let k = (m * azimuth_stride + (i % 2) * (azimuth_stride / 2)) % directions.azimuth;
    directions.layer(j, k)
}

/// Parameters of ambient occlusion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AoParams {
    /// Bands of the run-time subset.
    pub rings: u32,
    /// Azimuth stride of the run-time subset.
    pub azimuth_stride: u32,
    /// [`AO_TOLERANCE`] unless changed.
    pub tolerance: f32,
    /// Linear steps over the full depth of the visibility march (its step is `1 / linear`).
    pub linear: u32,
    /// Rays per side of the exact reference.
    pub exact_rays_per_side: u32,
}

impl Default for AoParams {
    /// [`DEFAULT_AO_RINGS`], [`DEFAULT_AO_AZIMUTH_STRIDE`], [`AO_TOLERANCE`],
    /// [`DEFAULT_AO_LINEAR`], [`DEFAULT_EXACT_AO_RAYS_PER_SIDE`].
    fn default() -> Self {
        Self {
            rings: DEFAULT_AO_RINGS,
            azimuth_stride: DEFAULT_AO_AZIMUTH_STRIDE,
            tolerance: AO_TOLERANCE,
            linear: DEFAULT_AO_LINEAR,
            exact_rays_per_side: DEFAULT_EXACT_AO_RAYS_PER_SIDE,
        }
    }
}

impl AoParams {
    /// Checks the parameters against a direction grid.
    ///
    /// # Errors
    /// [`MethodError::Invalid`] naming the bad value.
    pub fn validate(&self, directions: Directions) -> Result<(), MethodError> {
        check_bands(directions, self.rings, self.azimuth_stride)?;
        if !(0.0..=1.0).contains(&self.tolerance) {
            return Err(MethodError::Invalid(format!(
                "AO tolerance {} (0..=1)",
                self.tolerance
            )));
        }
        if self.linear == 0 || self.linear > 4096 {
            return Err(MethodError::Invalid(format!(
                "AO linear steps {} (1..=4096)",
                self.linear
            )));
        }
        if !(1..=256).contains(&self.exact_rays_per_side) {
            return Err(MethodError::Invalid(format!(
                "exact AO rays per side {} (1..=256)",
                self.exact_rays_per_side
            )));
        }
        Ok(())
    }
}

/// The accessibility found at a point and what it cost.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AoTrace {
    /// Accessibility in `[0, 1]`.
    pub ao: f32,
    /// Height fetches of the visibility marches (run time), or cells solved (exact).
    pub height_fetches: u32,
    /// Depth-map fetches (run time: one per direction) or AO-texture fetches (baked: 1).
    pub map_fetches: u32,
}

impl AoTrace {
    /// All fetches.
    #[must_use]
    pub fn fetches(&self) -> u32 {
        self.height_fetches + self.map_fetches
    }
}

/// The slope `(a, b)` of a layer's direction for a relief `depth_scale` deep, as the shader
/// computes it from the `f32` direction. Twin: `layer_slope`.
#[inline]
#[must_use]
pub fn layer_slope(directions: Directions, layer: u32, depth_scale: f32) -> Vec2 {
    let s = directions.tangent_dir(layer);
    depth_scale * Vec2::new(s.x, s.y) / -s.z
}

/// One visibility test: whether `p = (p_uv, p_d)` is seen from the direction of `layer`
/// (slope `slope`): the stored first hit `h` at `C = p_uv − slope · p_d` (one depth-map fetch);
/// seen if `h >= p_d − tolerance`, else the march from `h` to `p_d − tolerance` along the ray
/// from `C` decides (height fetches counted in `height_fetches`). Twin: `ao_visible`.
#[allow(clippy::too_many_arguments)]
#[inline]
#[must_use]
pub fn ao_visible(
    field: &HeightField,
    maps: &DepthMapSet,
    layer: u32,
    slope: Vec2,
    p_uv: Vec2,
    p_d: f32,
    params: &AoParams,
    height_fetches: &mut u32,
) -> bool {
    let c = p_uv - slope * p_d;
    let h = maps.fetch(layer, c);
    let d_end = p_d - params.tolerance;
    if h >= d_end {
        return true;
    }
    let ray = ViewRay::new(c, slope);
    let mut f = Fetcher::new(field, &ray);
    let seen = shadow_march(&mut f, h, d_end, 1.0 / params.linear as f32);
    *height_fetches += f.height_fetches;
    seen
}

/// The run-time form at `p`: the weighted share of the subset's directions `p` is seen from
/// ([`ao_visible`] for each). Twin: `ao_runtime`.
#[must_use]
pub fn ao_runtime(
    field: &HeightField,
    maps: &DepthMapSet,
    subset: &AoDirections,
    depth_scale: f32,
    p_uv: Vec2,
    p_d: f32,
    params: &AoParams,
) -> AoTrace {
    let mut ao = 0.0f32;
    let mut height_fetches = 0u32;
    for s in &subset.samples {
        let slope = layer_slope(maps.directions, s.layer, depth_scale);
        if ao_visible(
            field,
            maps,
            s.layer,
            slope,
            p_uv,
            p_d,
            params,
            &mut height_fetches,
        ) {
            ao += s.weight;
        }
    }
    AoTrace {
        ao: ao.clamp(0.0, 1.0),
        height_fetches,
        map_fetches: subset.len() as u32,
    }
}

/// `splitmix64`: the deterministic jitter of the exact reference.
fn splitmix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

fn unit(x: u64) -> f64 {
    (x >> 11) as f64 / (1u64 << 53) as f64
}

/// The exact reference at `p`: `n × n` cosine-weighted rays, stratified (one jittered ray per
/// cell of an `n × n` grid over `(sin² θ, φ / 2π)`, the jitter a deterministic function of
/// `seed`), each traced with the exact intersector from its entry `C` through `p`; the share
/// that reach `p` (first hit not shallower than `p_d − tolerance`). `fetches` is the number of
/// cells solved.
#[must_use]
pub fn ao_exact(
    field: &HeightField,
    depth_scale: f32,
    p_uv: Vec2,
    p_d: f32,
    tolerance: f32,
    n: u32,
    seed: u64,
) -> AoTrace {
    let (pu, pv, pd) = (f64::from(p_uv.x), f64::from(p_uv.y), f64::from(p_d));
    let ds = f64::from(depth_scale);
    let limit = pd - f64::from(tolerance);
    let mut seen = 0u32;
    let mut cells = 0u32;
    for i in 0..n {
        for j in 0..n {
            let h = splitmix(seed ^ (u64::from(i) << 40) ^ (u64::from(j) << 20));
            let xi1 = (f64::from(i) + unit(h)) / f64::from(n);
            let xi2 = (f64::from(j) + unit(splitmix(h))) / f64::from(n);
            // sin² θ uniform: cosine-weighted.
            let sin_t = xi1.sqrt().min(1.0 - 1e-12);
            let cos_t = (1.0 - xi1).sqrt().max(1e-12);
            let phi = std::f64::consts::TAU * xi2;
            let t = ds * sin_t / cos_t;
            let (a, b) = (t * phi.cos(), t * phi.sin());
            if limit <= 0.0 {
                seen += 1;
                continue;
            }
            let e = exact::first_hit_from(field, pu - a * pd, pv - b * pd, a, b);
            cells += e.cells;
            if e.d >= limit {
                seen += 1;
            }
        }
    }
    AoTrace {
        ao: seen as f32 / (n * n) as f32,
        height_fetches: cells,
        map_fetches: 0,
    }
}

/// The baked form: accessibility at every texel centre of the height field (the surface point
/// `(u, v, H(u, v))`), computed at bake time over [`AoDirections::all`], read with one bilinear
/// fetch ([`BakedAo::sample`], the height field's own sampling and addressing).
#[derive(Clone, Debug, PartialEq)]
pub struct BakedAo {
    /// The accessibilities, one per height texel, held in a [`HeightField`] for its bilinear
    /// sampling and addressing (the values are accessibility in `[0, 1]`, not depth).
    pub map: HeightField,
    /// Where the visibility came from (`"maps"`: the depth maps and the height field).
    pub source: &'static str,
    /// The tolerance it was baked with.
    pub tolerance: f32,
}

impl BakedAo {
    /// Bakes from `maps`: at every texel centre, [`ao_runtime`] over [`AoDirections::all`]
    /// with `params`' tolerance and march.
    ///
    /// # Errors
    /// [`BakeError`] if `maps` were not baked for `field`.
    pub fn from_maps(
        field: &HeightField,
        maps: &DepthMapSet,
        params: &AoParams,
    ) -> Result<Self, BakeError> {
        maps.check_compatible(field, maps.depth_scale)?;
        let dirs = AoDirections::all(maps.directions);
        let (w, h) = (field.width(), field.height());
        let values: Vec<f32> = (0..w as usize * h as usize)
            .into_par_iter()
            .map(|k| {
                let (uv, d) = texel_point(field, k);
                ao_runtime(field, maps, &dirs, maps.depth_scale, uv, d, params).ao
            })
            .collect();
        Ok(Self {
            map: HeightField::from_depths(w, h, values)
                .expect("accessibilities are in [0, 1]")
                .with_addressing(field.addressing()),
            source: "maps",
            tolerance: params.tolerance,
        })
    }

    /// One fetch: the baked accessibility at `uv` (bilinear). Twin: `sample_height` on the AO
    /// texture in `ao.wgsl`'s `ao_baked`.
    #[inline]
    #[must_use]
    pub fn sample(&self, uv: Vec2) -> f32 {
        self.map.sample(uv.x, uv.y)
    }

    /// Width in texels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.map.width()
    }

    /// Height in texels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.map.height()
    }

    /// The values, row-major (what the GPU upload stores).
    #[must_use]
    pub fn values(&self) -> &[f32] {
        self.map.depths()
    }
}

/// The surface point at texel `k` (row-major) of `field`: its centre and depth.
fn texel_point(field: &HeightField, k: usize) -> (Vec2, f32) {
    let w = field.width() as usize;
    let (i, j) = (k % w, k / w);
    let uv = Vec2::new(
        (i as f32 + 0.5) / field.width() as f32,
        (j as f32 + 0.5) / field.height() as f32,
    );
    (uv, field.depths()[k])
}

/// An AO form bound to its field, depth scale, depth maps (run time) or baked texture (baked),
/// checked once; then [`AoTracer::eval`] evaluates points.
#[derive(Clone, Debug)]
pub struct AoTracer<'a> {
    field: &'a HeightField,
    maps: Option<&'a DepthMapSet>,
    baked: Option<&'a BakedAo>,
    subset: Option<AoDirections>,
    depth_scale: f32,
    method: AoMethod,
    params: AoParams,
}

impl<'a> AoTracer<'a> {
    /// Binds `method` to `field` at `depth_scale`: [`AoMethod::Runtime`] needs `maps`,
    /// [`AoMethod::Baked`] needs `baked` (of `field`'s size).
    ///
    /// # Errors
    /// A missing or incompatible input, a non-positive depth scale or bad parameters.
    pub fn new(
        field: &'a HeightField,
        depth_scale: f32,
        method: AoMethod,
        params: AoParams,
        maps: Option<&'a DepthMapSet>,
        baked: Option<&'a BakedAo>,
    ) -> Result<Self, MethodError> {
        if !(depth_scale.is_finite() && depth_scale > 0.0) {
            return Err(MethodError::Invalid(format!(
                "depth scale {depth_scale} must be finite and > 0"
            )));
        }
        let mut subset = None;
        match method {
            AoMethod::Runtime => {
                let m = maps.ok_or(MethodError::MissingDepthMaps("ao runtime"))?;
                m.check_compatible(field, depth_scale)?;
                params.validate(m.directions)?;
                subset = Some(AoDirections::bands(
                    m.directions,
                    params.rings,
                    params.azimuth_stride,
                )?);
            }
            AoMethod::Baked => {
                let b = baked.ok_or_else(|| {
                    MethodError::Invalid("ao baked needs a baked AO texture".into())
                })?;
                if b.width() != field.width() || b.height() != field.height() {
                    return Err(MethodError::Invalid(format!(
                        "baked AO of {}x{} for a {}x{} field",
                        b.width(),
                        b.height(),
                        field.width(),
                        field.height()
                    )));
                }
            }
            AoMethod::Exact => {
                if !(1..=256).contains(&params.exact_rays_per_side) {
                    return Err(MethodError::Invalid(format!(
                        "exact AO rays per side {} (1..=256)",
                        params.exact_rays_per_side
                    )));
                }
            }
        }
        Ok(Self {
            field,
            maps,
            baked,
            subset,
            depth_scale,
            method,
            params,
        })
    }

    /// The form.
    #[must_use]
    pub fn method(&self) -> AoMethod {
        self.method
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> AoParams {
        self.params
    }

    /// The accessibility at the point `(p_uv, p_d)`; `seed` drives the exact reference's jitter
    /// (the pixel index, so a render is deterministic).
    #[must_use]
    pub fn eval(&self, p_uv: Vec2, p_d: f32, seed: u64) -> AoTrace {
        match self.method {
            AoMethod::Runtime => ao_runtime(
                self.field,
                self.maps.expect("checked in new"),
                self.subset.as_ref().expect("built in new"),
                self.depth_scale,
                p_uv,
                p_d,
                &self.params,
            ),
            AoMethod::Baked => AoTrace {
                ao: self.baked.expect("checked in new").sample(p_uv),
                height_fetches: 0,
                map_fetches: 1,
            },
            AoMethod::Exact => ao_exact(
                self.field,
                self.depth_scale,
                p_uv,
                p_d,
                self.params.tolerance,
                self.params.exact_rays_per_side,
                seed,
            ),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weights_sum_to_one() {
        for d in [
            Directions::default(),
            Directions::new(8, 4),
            Directions::new(1, 1),
        ] {
            let all = AoDirections::all(d);
            let sum: f32 = all.samples.iter().map(|s| s.weight).sum();
            assert!((sum - 1.0).abs() < 1e-5, "{d:?}: {sum}");
            assert_eq!(all.len() as u32, 1 + (d.polar - 1) * d.azimuth);
        }
        let b = AoDirections::bands(Directions::default(), 3, 4).unwrap();
        assert_eq!(b.len(), 24);
        let sum: f32 = b.samples.iter().map(|s| s.weight).sum();
        assert!((sum - 1.0).abs() < 1e-5);
        // Band medians of 3 equal-weight bands: 24.1°, 45°, 65.9° -> rings 4, 8, 12 of 16.
        let rings: Vec<u32> = (0..3)
            .map(|i| ao_band_ring(Directions::default(), 3, i))
            .collect();
        assert_eq!(rings, vec![4, 8, 12]);
        assert!(AoDirections::bands(Directions::default(), 3, 5).is_err());
        assert!(AoDirections::bands(Directions::default(), 0, 4).is_err());
    }

    #[test]
    fn a_flat_field_is_open() {
        let field = HeightField::from_depths(16, 16, vec![0.5; 256]).unwrap();
        let maps = crate::Bake::new(0.1)
            .directions(8, 4)
            .oversample(16)
            .resolution(16)
            .build(&field)
            .unwrap();
        let p = AoParams::default();
        let sub = AoDirections::bands(maps.directions, 3, 2).unwrap();
        let t = ao_runtime(&field, &maps, &sub, 0.1, Vec2::new(0.3, 0.6), 0.5, &p);
        assert!((t.ao - 1.0).abs() < 1e-5, "{t:?}");
        let e = ao_exact(&field, 0.1, Vec2::new(0.3, 0.6), 0.5, p.tolerance, 8, 7);
        assert!((e.ao - 1.0).abs() < 1e-6, "{e:?}");
        let baked = BakedAo::from_maps(&field, &maps, &p).unwrap();
        assert!(baked.values().iter().all(|&a| (a - 1.0).abs() < 1e-5));
    }
}
