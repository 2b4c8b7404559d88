//! Safe starts: for every direction *cell* and every block of entry points, a depth the whole
//! family of rays is known to reach in free space (`docs/method.md` §9). Read by
//! `depthmap-exact` ([`crate::methods::depthmap_exact`]), which walks the min pyramid from there
//! to the exact hit.
//!
//! The paper's depth maps store, per *sampled direction*, the shallowest first hit over the
//! texel centres of a block: a good start, but not a bound for the view ray, whose direction
//! lies between sampled ones and whose entry lies between texel centres. A safe start is a
//! bound for every ray of a cell:
//!
//! - **Direction cell** `(j, k)` of a [`Directions`] grid: polar angles `θ` in
//!   `[j Δθ, (j + 1) Δθ]` and azimuths `φ` in `[k Δφ, (k + 1) Δφ]` (the cell whose corners are
//!   the four directions [`Directions::bracket`] returns), widened by [`ANGLE_MARGIN`] so that a
//!   direction on a border, binned either way by `f32` rounding, lies inside. Layer `j · A + k`.
//! - **Entry block** `(bx, by)` of an `R × R` grid over the texture: entries with
//!   `floor(u R) = bx` and `floor(v R) = by` (the nearest-texel read of [`DepthMapSet::fetch`]),
//!   widened by [`BLOCK_MARGIN`] texels; with clamp addressing the edge blocks reach to infinity
//!   outward (the field is constant there along the axis).
//! - **The value** `D`: every ray with its direction in the cell and its entry in the block is
//!   in free space (`d < H`) for all `d < D`. At depth `d` the rays of the family lie in the
//!   block shifted by `d · t (cos φ, sin φ)`, `t = depth_scale · tan θ`; over a slab
//!   `[d_a, d_b]` the shifts fill an annular sector whose bounding box, added to the block's,
//!   bounds every point of every ray. If the shallowest texel `m` of the cells under that box is
//!   deeper than `d_b`, the slab is free and the bake moves on; otherwise `D = max(d_a, m)`
//!   (nothing under the box is shallower than `m`). Slabs are 1/256 deep. The last ring
//!   (`θ` up to 90°, rays as flat as you like) stores 0.
//! - Stored as a [`DepthMapSet`] (the same texture layout, one `u8` or `u16` layer per cell),
//!   quantised toward the shallower value, so a fetched start is never deeper than `D`.
//!
//! The bake is exact in the sense that matters (a bound, never an estimate) and deterministic;
//! it costs about 3 s for 32 × 16 cells at 32² on a 512² field on two cores. How close the start
//! is: 0.66 to 0.76 of the hit depth on the default scene and the rocks at up to 70°, 0.48 at
//! 80°, 0.26 at 85° (the last ring's 0 included).

use super::Progress;
use crate::bake::{BakeError, BitDepth, DepthData, DepthMapSet};
use crate::directions::Directions;
use crate::height::{Addressing, HeightField};
use rayon::prelude::*;
use std::f64::consts::{FRAC_PI_2, TAU};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Angle (radians) by which every direction cell is widened on each side.
pub const ANGLE_MARGIN: f64 = 1.0e-4;
/// Texels by which every entry block is widened on each side.
pub const BLOCK_MARGIN: f64 = 0.01;
/// Slabs per unit depth in the bake.
pub const SLABS: u32 = 256;
/// Largest square of the range-minimum table (`2^5` texels a side).
const MAX_SQUARE_LEVEL: usize = 5;

/// The safe starts of one height field and depth scale: a [`DepthMapSet`] whose layer
/// `j · A + k` holds, per entry block, the depth every ray of direction cell `(j, k)` reaches in
/// free space. GPU: uploaded as the depth maps are (binding 6 of the pipeline, `safe_starts`).
#[derive(Clone, Debug, PartialEq)]
pub struct SafeStarts {
    /// The starts, in the depth maps' layout; `oversample` equals `resolution` (nothing is
    /// downscaled).
    pub maps: DepthMapSet,
}

impl SafeStarts {
    /// Bakes the safe starts of `field` at `depth_scale` for `directions` cells and
    /// `resolution²` entry blocks, quantised to `bits`.
    ///
    /// # Errors
    /// [`BakeError::Invalid`] for a non-positive depth scale, a resolution outside 1 to 4096 or
    /// more than 2^28 texels in all.
    pub fn build(
        field: &HeightField,
        depth_scale: f32,
        directions: Directions,
        resolution: u32,
        bits: BitDepth,
    ) -> Result<Self, BakeError> {
        Self::build_with_progress(field, depth_scale, directions, resolution, bits, &|_, _| {})
    }

    /// As [`SafeStarts::build`], calling `progress(layers done, layers)` as cells finish.
    ///
    /// # Errors
    /// As [`SafeStarts::build`].
    pub fn build_with_progress(
        field: &HeightField,
        depth_scale: f32,
        directions: Directions,
        resolution: u32,
        bits: BitDepth,
        progress: Progress<'_>,
    ) -> Result<Self, BakeError> {
        if !(depth_scale.is_finite() && depth_scale > 0.0) {
            return Err(BakeError::Invalid(format!(
                "depth scale {depth_scale} must be finite and > 0"
            )));
        }
        if resolution == 0 || resolution > 4096 {
            return Err(BakeError::Invalid(format!(
                "safe-start resolution {resolution} (1 to 4096)"
            )));
        }
        let texels = u64::from(directions.count()) * u64::from(resolution).pow(2);
        if texels > 1 << 28 {
            return Err(BakeError::Invalid(format!(
                "{texels} safe-start texels (at most 2^28)"
            )));
        }
        let table = RangeMin::new(field);
        let layers = directions.count() as usize;
        let done = AtomicUsize::new(0);
        let values: Vec<f32> = (0..directions.count())
            .into_par_iter()
            .flat_map_iter(|layer| {
                let out = bake_layer(
                    field,
                    &table,
                    f64::from(depth_scale),
                    directions,
                    layer,
                    resolution,
                );
                progress(done.fetch_add(1, Ordering::Relaxed) + 1, layers);
                out
            })
            .collect();
        let data = DepthData::quantised(values, bits);
        Ok(Self {
            maps: DepthMapSet {
                directions,
                resolution,
                oversample: resolution,
                depth_scale,
                bits,
                addressing: field.addressing(),
                height_hash: field.content_hash(),
                height_width: field.width(),
                height_height: field.height(),
                data,
            },
        })
    }

    /// The cell layer serving the tangent-space view direction `v` (`v.z < 0`): ring
    /// `floor(θ / Δθ)`, azimuth bin `floor(φ / Δφ)`, the first of [`Directions::bracket`]'s four.
    /// WGSL twin: `safe_cell`.
    #[must_use]
    pub fn cell(&self, v: glam::Vec3) -> u32 {
        safe_cell(&self.maps.directions, v)
    }

    /// One fetch: the safe start of the ray entering at `entry` along `v`. WGSL twin:
    /// `fetch_safe_start`.
    #[must_use]
    pub fn fetch(&self, entry: glam::Vec2, v: glam::Vec3) -> f32 {
        self.maps.fetch(self.cell(v), entry)
    }

    /// Bytes the GPU holds.
    #[must_use]
    pub fn byte_size(&self) -> usize {
        self.maps.byte_size()
    }

    /// Checks that these starts were baked for `field` and `depth_scale`.
    ///
    /// # Errors
    /// As [`DepthMapSet::check_compatible`].
    pub fn check_compatible(&self, field: &HeightField, depth_scale: f32) -> Result<(), BakeError> {
        self.maps.check_compatible(field, depth_scale)
    }
}

/// The direction cell of `v`: the layer of [`Directions::bracket`]'s first direction. WGSL twin:
/// `safe_cell` (in `depthmap_exact.wgsl`).
#[must_use]
pub fn safe_cell(directions: &Directions, v: glam::Vec3) -> u32 {
    directions.bracket(v)[0]
}

/// The starts of one cell, row-major over the blocks.
fn bake_layer(
    field: &HeightField,
    table: &RangeMin,
    depth_scale: f64,
    directions: Directions,
    layer: u32,
    resolution: u32,
) -> Vec<f32> {
    let (j, k) = directions.bins(layer);
    let blocks = (resolution * resolution) as usize;
    if j + 1 >= directions.polar {
        return vec![0.0; blocks];
    }
    let dth = FRAC_PI_2 / f64::from(directions.polar);
    let dph = TAU / f64::from(directions.azimuth);
    let t0 = depth_scale * (f64::from(j) * dth - ANGLE_MARGIN).max(0.0).tan();
    let t1 = depth_scale * (f64::from(j + 1) * dth + ANGLE_MARGIN).tan();
    let p0 = f64::from(k) * dph - ANGLE_MARGIN;
    let p1 = f64::from(k + 1) * dph + ANGLE_MARGIN;
    let (w, h) = (f64::from(field.width()), f64::from(field.height()));
    let clamp = field.addressing() == Addressing::Clamp;
    let r = f64::from(resolution);
    let block_extent = |b: u32, n: f64| {
        let far = 1.0e9;
        let lo = if clamp && b == 0 {
            -far
        } else {
            f64::from(b) * n / r - 0.5 - BLOCK_MARGIN
        };
        let hi = if clamp && b + 1 == resolution {
            far
        } else {
            f64::from(b + 1) * n / r - 0.5 + BLOCK_MARGIN
        };
        (lo, hi)
    };
    let mut out = Vec::with_capacity(blocks);
    for by in 0..resolution {
        let (y_lo, y_hi) = block_extent(by, h);
        for bx in 0..resolution {
            let (x_lo, x_hi) = block_extent(bx, w);
            let mut start = 1.0f64;
            for i in 0..SLABS {
                let da = f64::from(i) / f64::from(SLABS);
                let db = f64::from(i + 1) / f64::from(SLABS);
                let (ox0, ox1, oy0, oy1) = sector_box(da * t0, db * t1, p0, p1);
                let m = f64::from(table.min_box(
                    (x_lo + ox0 * w).floor() as i64,
                    (x_hi + ox1 * w).floor() as i64 + 1,
                    (y_lo + oy0 * h).floor() as i64,
                    (y_hi + oy1 * h).floor() as i64 + 1,
                ));
                if m <= db {
                    start = da.max(m);
                    break;
                }
            }
            out.push(start as f32);
        }
    }
    out
}

/// The bounding box `(x0, x1, y0, y1)` of `r (cos φ, sin φ)` for `r` in `[ra, rb]` and `φ` in
/// `[p0, p1]` (`0 <= ra <= rb`, `p1 - p0 < π`).
fn sector_box(ra: f64, rb: f64, p0: f64, p1: f64) -> (f64, f64, f64, f64) {
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    let mut add = |x: f64, y: f64| {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    };
    for r in [ra, rb] {
        for p in [p0, p1] {
            add(r * p.cos(), r * p.sin());
        }
    }
    // The extremes inside the arc: the axis directions it crosses (p0 may be just below 0).
    for q in -1..=8 {
        let a = f64::from(q) * FRAC_PI_2;
        if a >= p0 && a <= p1 {
            add(rb * a.cos(), rb * a.sin());
        }
    }
    (x0, x1, y0, y1)
}

/// Minimum of the texels over integer boxes, with the field's addressing: square windows of
/// `2^k` texels (`k <= MAX_SQUARE_LEVEL`), periodic, tiled over the box.
struct RangeMin {
    w: usize,
    h: usize,
    wrap: bool,
    levels: Vec<Vec<f32>>,
}

impl RangeMin {
    fn new(field: &HeightField) -> Self {
        let (w, h) = (field.width() as usize, field.height() as usize);
        let mut levels = vec![field.depths().to_vec()];
        let mut k = 0;
        while k < MAX_SQUARE_LEVEL && (2usize << k) <= w.min(h) {
            let prev = &levels[k];
            let s = 1usize << k;
            let next: Vec<f32> = (0..w * h)
                .into_par_iter()
                .map(|i| {
                    let (x, y) = (i % w, i / w);
                    let (x2, y2) = ((x + s) % w, (y + s) % h);
                    prev[i]
                        .min(prev[y * w + x2])
                        .min(prev[y2 * w + x])
                        .min(prev[y2 * w + x2])
                })
                .collect();
            levels.push(next);
            k += 1;
        }
        Self {
            w,
            h,
            wrap: field.addressing() == Addressing::Wrap,
            levels,
        }
    }

    /// The index range `[a, b]` resolved on an axis of `n` texels: wrap shifts it into the first
    /// period (a range of a whole period or more is the whole axis), clamp clamps it.
    fn axis(&self, n: usize, a: i64, b: i64) -> (i64, i64) {
        let n = n as i64;
        if self.wrap {
            if b - a + 1 >= n {
                (0, n - 1)
            } else {
                let a2 = a.rem_euclid(n);
                (a2, a2 + (b - a))
            }
        } else {
            (a.clamp(0, n - 1), b.clamp(0, n - 1))
        }
    }

    /// The shallowest texel with index in `[x0, x1] × [y0, y1]` (addressed).
    fn min_box(&self, x0: i64, x1: i64, y0: i64, y1: i64) -> f32 {
        let (x0, x1) = self.axis(self.w, x0, x1);
        let (y0, y1) = self.axis(self.h, y0, y1);
        let side = (x1 - x0 + 1).min(y1 - y0 + 1) as usize;
        let mut k = 0;
        while k + 1 < self.levels.len() && (2usize << k) <= side {
            k += 1;
        }
        let s = 1i64 << k;
        let level = &self.levels[k];
        let (w, h) = (self.w as i64, self.h as i64);
        let mut m = f32::INFINITY;
        let mut y = y0;
        loop {
            let yy = y.min(y1 - s + 1);
            let mut x = x0;
            loop {
                let xx = x.min(x1 - s + 1);
                m = m.min(level[(yy.rem_euclid(h) * w + xx.rem_euclid(w)) as usize]);
                if xx + s > x1 {
                    break;
                }
                x += s;
            }
            if yy + s > y1 {
                break;
            }
            y += s;
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin::Builtin;
    use crate::exact;
    use crate::ray::ViewRay;
    use glam::{Vec2, Vec3};

    /// Every start is in front of the exact hit, for rays anywhere in their cell and block,
    /// both addressings, and the bound is not trivial.
    #[test]
    fn starts_are_never_past_the_hit() {
        // Rolling hills between depths 0.3 and 0.9 (the built-in maps reach the reference plane,
        // where a bound over a block is 0 by right), then the built-in maps.
        let hills = HeightField::from_fn(64, 64, |u, v| {
            0.6 + 0.3 * (TAU * u * 3.0).sin() * (TAU * v * 2.0).cos()
        });
        let fields = [
            ("hills", hills),
            ("pyramids", Builtin::Pyramids.build(64)),
            ("thin walls", Builtin::ThinWalls.build(64)),
            ("spikes", Builtin::Spikes.build(64)),
        ];
        for (b, field) in &fields {
            for addressing in [Addressing::Wrap, Addressing::Clamp] {
                let f = field.clone().with_addressing(addressing);
                let s = SafeStarts::build(&f, 0.1, Directions::new(16, 8), 8, BitDepth::Eight)
                    .expect("bake");
                let (mut sum, mut n) = (0.0f64, 0u32);
                for i in 0..4000u32 {
                    let t = (i as f32 * 0.618_034).fract() * 1.5;
                    let p = (i as f32 * 0.754_877).fract() * std::f32::consts::TAU;
                    let v = Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), -t.cos());
                    let entry = Vec2::new(
                        (i as f32 * 0.569_84).fract() * 1.4 - 0.2,
                        (i as f32 * 0.362_11).fract() * 1.4 - 0.2,
                    );
                    let ray = ViewRay::from_tangent(entry, v, 0.1);
                    let hit = exact::first_hit(&f, &ray).d as f32;
                    let d = s.fetch(entry, v);
                    assert!(
                        d <= hit + 1e-6,
                        "{b} {addressing:?} ray {i}: start {d} past {hit}"
                    );
                    if t < 1.0 {
                        sum += f64::from(d / hit.max(1e-6));
                        n += 1;
                    }
                }
                let mean = sum / f64::from(n);
                assert!(
                    *b != "hills" || mean > 0.5,
                    "{b} {addressing:?}: starts {mean}"
                );
            }
        }
    }

    #[test]
    fn deterministic_and_last_ring_zero() {
        let f = Builtin::Terraces.build(64);
        let a = SafeStarts::build(&f, 0.1, Directions::new(8, 4), 8, BitDepth::Sixteen).unwrap();
        let b = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| SafeStarts::build(&f, 0.1, Directions::new(8, 4), 8, BitDepth::Sixteen))
            .unwrap();
        assert_eq!(a, b);
        let last = a.maps.directions.layer(3, 5);
        assert!((0..8).all(|y| (0..8).all(|x| a.maps.texel(last, x, y) == 0.0)));
        assert!(SafeStarts::build(&f, 0.0, Directions::new(8, 4), 8, BitDepth::Eight).is_err());
    }

    #[test]
    fn sector_box_covers_the_arc() {
        let (x0, x1, y0, y1) = sector_box(1.0, 2.0, -0.1, 0.3);
        assert!((x1 - 2.0).abs() < 1e-12 && x0 > 0.9 && y0 < 0.0 && y1 > 0.5);
        for i in 0..=100 {
            let p = -0.1 + 0.4 * f64::from(i) / 100.0;
            for r in [1.0, 1.5, 2.0] {
                let (x, y) = (r * p.cos(), r * p.sin());
                assert!(x >= x0 - 1e-12 && x <= x1 + 1e-12 && y >= y0 - 1e-12 && y <= y1 + 1e-12);
            }
        }
    }
}
