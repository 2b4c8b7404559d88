//! What the methods share: the result of a trace, fetch counting, and the linear and binary
//! searches. WGSL twin: `shaders/common.wgsl` (same names).

use crate::height::HeightField;
use crate::lod::Surface;
use crate::ray::ViewRay;

/// The result of tracing one view ray with one method.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Trace {
    /// Depth of the hit found, in `[0, 1]`; the hit is `(ray.uv_at(hit_d), hit_d)`.
    pub hit_d: f32,
    /// Height-texture fetches spent.
    pub height_fetches: u32,
    /// Depth-map fetches spent.
    pub depthmap_fetches: u32,
}

/// A height field (at one level of detail) read through a fetch counter. WGSL twin:
/// `fetch_height` incrementing `height_fetches`.
pub struct Fetcher<'a> {
    /// The level-0 field.
    pub field: &'a HeightField,
    /// The surface read: the field itself, or its mean mip chain at a level ([`Surface`]).
    pub surface: Surface<'a>,
    /// The ray.
    pub ray: &'a ViewRay,
    /// Height fetches so far.
    pub height_fetches: u32,
}

impl<'a> Fetcher<'a> {
    /// A counter at zero.
    #[must_use]
    pub fn new(field: &'a HeightField, ray: &'a ViewRay) -> Self {
        Self::on(Surface::base(field), ray)
    }

    /// A counter at zero reading `surface`.
    #[must_use]
    pub fn on(surface: Surface<'a>, ray: &'a ViewRay) -> Self {
        Self {
            field: surface.field(),
            surface,
            ray,
            height_fetches: 0,
        }
    }

    /// One fetch: the relief depth under the ray at depth `d` (two texture instructions, so
    /// two fetches, inside a level's blend band: [`Surface::fetches_per_sample`]).
    #[inline]
    pub fn fetch_height(&mut self, d: f32) -> f32 {
        let uv = self.ray.uv_at(d);
        if self.surface.is_base() {
            self.height_fetches += 1;
            return self.field.sample(uv.x, uv.y);
        }
        self.height_fetches += self.surface.fetches_per_sample();
        self.surface.sample(uv.x, uv.y)
    }

    /// Whether the ray point at depth `d` is solid (`d >= H`). Depths `>= 1` are solid without
    /// a fetch.
    #[inline]
    pub fn is_inside(&mut self, d: f32) -> bool {
        d >= 1.0 || d >= self.fetch_height(d)
    }
}

/// Linear search: from `d_start` (free space), step `step` deeper until the first solid sample.
/// Returns `(outside, inside)`: the last free depth and the first solid one. WGSL twin:
/// `linear_search`.
#[inline]
pub fn linear_search(f: &mut Fetcher<'_>, d_start: f32, step: f32) -> (f32, f32) {
    let mut outside = d_start;
    loop {
        let d = (outside + step).min(1.0);
        if f.is_inside(d) {
            return (outside, d);
        }
        outside = d;
    }
}

/// Search from a start whose side is known: forward from a free start or backward from a
/// solid one, in steps of `1 / linear`, in **one** loop whose direction is data, so that on a
/// SIMD GPU neighbouring pixels that search in opposite directions share the loop instead of
/// running both. Returns `(outside, inside)`. WGSL twin: `search_from`.
///
/// Forward, with `grid_aligned`, the samples are relief mapping's own, `k / linear` for the
/// `k` after `d_start` (the first one less than a step away); without it they are
/// `d_start + k / linear` (the paper). On the grid, whenever `d_start` is in front of the true
/// hit, every relief sample before the first one taken here is in front of `d_start` and so
/// free: both searches meet the same first solid sample.
#[inline]
pub fn search_from(
    f: &mut Fetcher<'_>,
    d_start: f32,
    start_inside: bool,
    linear: u32,
    grid_aligned: bool,
) -> (f32, f32) {
    let forward = !start_inside;
    let n = linear as f32;
    let step = 1.0 / n;
    let mut k = (d_start * n).floor();
    let mut d = d_start;
    loop {
        let next = if !forward {
            (d - step).max(0.0)
        } else if grid_aligned {
            k += 1.0;
            (k / n).min(1.0)
        } else {
            (d + step).min(1.0)
        };
        // Depth 0 is free and depth 1 solid, without a fetch.
        let inside = next > 0.0 && f.is_inside(next);
        if forward && inside {
            return (d, next);
        }
        if !forward && !inside {
            return (next, d);
        }
        d = next;
    }
}

/// Binary search between a free depth `outside` and a solid depth `inside`, `steps` halvings.
/// Returns the final solid bound. WGSL twin: `binary_search`.
#[inline]
pub fn binary_search(f: &mut Fetcher<'_>, outside: f32, inside: f32, steps: u32) -> f32 {
    let (mut lo, mut hi) = (outside, inside);
    for _ in 0..steps {
        let mid = 0.5 * (lo + hi);
        if f.is_inside(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    hi
}
