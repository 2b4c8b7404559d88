//! The paper's method (`docs/method.md` §3): pick the sampled direction for the view vector,
//! fetch that direction's stored first-hit depth at the entry, project it onto the view ray
//! (eq. 1), then search forward if the start is in free space or backward if it is already
//! inside, and refine by binary search. WGSL twin: `shaders/depthmap.wgsl`, `trace_depthmap`.
//!
//! ## Choices where the paper is silent
//!
//! - **Direction**: [`crate::directions::Directions::select`] (polar ring at or above `V`,
//!   nearest azimuth).
//! - **Depth-map fetch**: nearest texel at the entry `(u0, v0)` ([`DepthMapSet::fetch`]): with
//!   min-downscaled maps, the nearest texel's value is the shallowest hit over the block that
//!   contains the entry, which keeps the start in front (bilinear filtering could mix in a
//!   deeper neighbour).
//! - **Eq. 1** is evaluated in tangent space with the relief at its real depth
//!   (`depth_scale`), where the paper's angles live: with unit `s` (sampled direction) and `v`
//!   (view), the stored depth `h` puts `P'` at distance `h · depth_scale / −s.z` along `s`; its
//!   projection onto `v` has depth `d_P = h · (s·v) · v.z / s.z`, clamped to `[0, 1]`.
//! - **Searches** use relief's step `1 / linear` in depth from `d_P`, forward or backward, and
//!   the same `binary` halvings, so at equal parameters both methods have equal precision. The
//!   two directions run in one loop ([`search_from`]) so SIMD neighbours that go opposite ways
//!   do not pay for both loops.

use super::common::{binary_search, search_from, Fetcher, Trace};
use super::MethodError;
use crate::bake::DepthMapSet;
use crate::directions::PolarChoice;
use crate::height::HeightField;
use crate::lod::{lod_binary, lod_steps, Surface};
use crate::ray::ViewRay;
use glam::Vec3;

/// Where the depth-map start comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum StartFilter {
    /// The paper: the one direction [`crate::directions::Directions::select_with`] picks, one
    /// depth-map fetch.
    #[default]
    Single,
    /// Our conservative variant: the shallowest eq. 1 start over the four directions that
    /// bracket `V` ([`crate::directions::Directions::bracket`]), four depth-map fetches. The
    /// start no longer depends on which side of a bin's midpoint `V` lies, and it is in front
    /// of each bracketing direction's own start, so fewer starts land past the true hit.
    Bracket,
}

impl StartFilter {
    /// The code in the uniform (`ReliefUniforms::start_filter`, `START_*` in `depthmap.wgsl`).
    #[must_use]
    pub fn code(self) -> u32 {
        match self {
            StartFilter::Single => 0,
            StartFilter::Bracket => 1,
        }
    }

    /// Depth-map fetches per ray.
    #[must_use]
    pub fn fetches(self) -> u32 {
        match self {
            StartFilter::Single => 1,
            StartFilter::Bracket => 4,
        }
    }
}

/// Parameters of the depth-map method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct DepthMapParams {
    /// Linear search steps over the full depth (the step is `1 / linear`), at least 1.
    pub linear: u32,
    /// Binary search halvings.
    pub binary: u32,
    /// How the polar ring is chosen (the paper: [`PolarChoice::ZenithSide`]).
    pub polar_choice: PolarChoice,
    /// March forward from `P` on relief mapping's own sample grid (`k / linear`, the first
    /// sample less than a step after `P`) instead of `P + k / linear` (the paper, the
    /// default). Our variant: whenever `P` is in front of the true hit, every relief sample
    /// before the first one taken is in front of `P` and so free, both methods meet the same
    /// first solid sample, and the depth map no longer puts new sample positions where
    /// relief's would have caught a thin feature. Measured in `tests/stability.rs`-style
    /// grazing views (80° to 88°, four synthetic maps): the excess of wrong surfaces over
    /// relief drops from +0.65 to +0.13 percentage points on average; it costs half a fetch
    /// per pixel (the lattice no longer starts at the already-fetched `P`). See
    /// [`search_from`].
    pub grid_aligned: bool,
    /// Where the start comes from (the paper: [`StartFilter::Single`]).
    pub start_filter: StartFilter,
}

impl Default for DepthMapParams {
    /// 32 linear, 6 binary: the paper's zenith-side choice and its march from `P`.
    fn default() -> Self {
        Self {
            linear: 32,
            binary: 6,
            polar_choice: PolarChoice::ZenithSide,
            grid_aligned: false,
            start_filter: StartFilter::Single,
        }
    }
}

impl DepthMapParams {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`MethodError::Invalid`] for zero linear steps or too many steps.
    pub fn validate(&self) -> Result<(), MethodError> {
        if self.linear == 0 || self.linear > 4096 || self.binary > 32 {
            return Err(MethodError::Invalid(format!(
                "depthmap linear {} (1..=4096), binary {} (0..=32)",
                self.linear, self.binary
            )));
        }
        Ok(())
    }
}

/// Eq. 1: the depth of `P`, the projection onto the view ray of the stored hit `P'` at depth `h`
/// along the sampled direction `s` (both unit, pointing into the relief).
#[inline]
#[must_use]
pub fn depthmap_start(h: f32, s: Vec3, v: Vec3) -> f32 {
    (h * s.dot(v) * v.z / s.z).clamp(0.0, 1.0)
}

/// The depth-map method for one ray.
#[must_use]
pub fn trace_depthmap(
    field: &HeightField,
    maps: &DepthMapSet,
    ray: &ViewRay,
    depth_scale: f32,
    params: DepthMapParams,
) -> Trace {
    trace_depthmap_at(Surface::base(field), maps, ray, depth_scale, params)
}

/// [`trace_depthmap`] on `surface` (a level of detail, [`crate::lod`]): the same start, the
/// linear steps scaled to the level ([`lod_steps`]). WGSL twin: `trace_depthmap_at`.
#[must_use]
pub fn trace_depthmap_at(
    surface: Surface<'_>,
    maps: &DepthMapSet,
    ray: &ViewRay,
    depth_scale: f32,
    params: DepthMapParams,
) -> Trace {
    let d_start = start_of(maps, ray, depth_scale, params);
    let mut f = Fetcher::on(surface, ray);
    let start_inside = d_start > 0.0 && f.is_inside(d_start);
    let (outside, inside) = search_from(
        &mut f,
        d_start,
        start_inside,
        lod_steps(params.linear, surface.level()),
        params.grid_aligned,
    );
    let hit_d = binary_search(
        &mut f,
        outside,
        inside,
        lod_binary(params.binary, surface.level()),
    );
    Trace {
        hit_d,
        height_fetches: f.height_fetches,
        depthmap_fetches: params.start_filter.fetches(),
    }
}

/// The start of a ray from the depth maps: eq. 1 for the selected direction
/// ([`StartFilter::Single`]) or the shallowest over the four bracketing ones
/// ([`StartFilter::Bracket`]); it costs [`StartFilter::fetches`] depth-map fetches. WGSL twin:
/// `start_of` in `depthmap.wgsl`.
#[must_use]
pub fn start_of(
    maps: &DepthMapSet,
    ray: &ViewRay,
    depth_scale: f32,
    params: DepthMapParams,
) -> f32 {
    let v = ray.tangent_dir(depth_scale);
    match params.start_filter {
        StartFilter::Single => {
            let layer = maps.directions.select_with(v, params.polar_choice);
            let s = maps.directions.tangent_dir(layer);
            let h = maps.fetch(layer, ray.entry);
            depthmap_start(h, s, v)
        }
        StartFilter::Bracket => bracket_start(maps, ray.entry, v),
    }
}

/// [`StartFilter::Bracket`]: the shallowest eq. 1 start over the four bracketing directions.
#[must_use]
pub fn bracket_start(maps: &DepthMapSet, entry: glam::Vec2, v: Vec3) -> f32 {
    let mut d = 1.0f32;
    for layer in maps.directions.bracket(v) {
        let s = maps.directions.tangent_dir(layer);
        d = d.min(depthmap_start(maps.fetch(layer, entry), s, v));
    }
    d
}
