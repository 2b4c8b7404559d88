//! The bake (paper 3.1 and 3.3): for every sampling direction and every texel centre `O` of the
//! reference plane, the depth of the first hit `Q` of the ray from `O` along that direction,
//! baked at an oversampled resolution, min-downscaled by eq. 2 and quantised toward the
//! shallower value.
//!
//! ## How the first hits are found
//!
//! Not by marching from every texel: each ray is traced exactly (the cell solver of
//! [`crate::exact`]) through a **min-depth mip pyramid** of the height field's cells. Level 0
//! holds, per bilinear cell, its shallowest corner (a bilinear patch has its extremes at its
//! corners); level `k` the minimum over `2^k × 2^k` cells. A ray skips a whole block when its
//! depth on leaving the block is still shallower than the block's minimum, and descends
//! otherwise, so a ray costs O(log N) block steps plus the cells next to its hit, and a direction
//! costs O(N² log N) for N² origins. The result is the exact first hit (to `f64` rounding), the
//! same as [`crate::exact::first_hit`].
//!
//! Directions are independent and every value is computed from its own ray, so the bake is
//! parallel (rayon) and byte-identical whatever the thread count.

use crate::directions::Directions;
use crate::height::{Addressing, HeightField};
use glam::Vec2;
use rayon::prelude::*;
use thiserror::Error;

pub(crate) mod tracer;
use tracer::{Bundles, Leaf, MipTracer};

/// Quantisation of the stored depths.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum BitDepth {
    /// 8 bits per texel (`R8Unorm` on the GPU). The default.
    #[default]
    Eight,
    /// 16 bits per texel (`R16Unorm`-style on the GPU).
    Sixteen,
}

impl BitDepth {
    /// Bits per texel.
    #[must_use]
    pub fn bits(self) -> u32 {
        match self {
            BitDepth::Eight => 8,
            BitDepth::Sixteen => 16,
        }
    }

    /// The largest code, `2^bits − 1`.
    #[must_use]
    pub fn max_code(self) -> u32 {
        (1u32 << self.bits()) - 1
    }

    /// From a bit count (8 or 16).
    #[must_use]
    pub fn from_bits(bits: u32) -> Option<Self> {
        match bits {
            8 => Some(BitDepth::Eight),
            16 => Some(BitDepth::Sixteen),
            _ => None,
        }
    }

    /// The code of depth `d`, rounded toward the shallower value: `floor(d · max_code)`, so the
    /// dequantised depth is never deeper than `d` and at most one step shallower.
    #[must_use]
    pub fn quantise(self, d: f32) -> u32 {
        let m = self.max_code() as f32;
        ((d.clamp(0.0, 1.0) * m).floor() as u32).min(self.max_code())
    }

    /// The depth of a code.
    #[must_use]
    pub fn dequantise(self, code: u32) -> f32 {
        code as f32 / self.max_code() as f32
    }

    /// One quantisation step, `1 / max_code`.
    #[must_use]
    pub fn step(self) -> f32 {
        1.0 / self.max_code() as f32
    }
}

/// Errors of the bake and of using a bake.
#[derive(Debug, Error)]
pub enum BakeError {
    /// A parameter is out of range.
    #[error("invalid bake parameter: {0}")]
    Invalid(String),
    /// The set was baked from another height map.
    #[error("depth maps were baked for another height map (hash {baked:016x}, {baked_w}x{baked_h}; this one is {got:016x}, {got_w}x{got_h})")]
    HeightMismatch {
        /// Hash recorded in the bake.
        baked: u64,
        /// Width recorded in the bake.
        baked_w: u32,
        /// Height recorded in the bake.
        baked_h: u32,
        /// Hash of the field offered.
        got: u64,
        /// Its width.
        got_w: u32,
        /// Its height.
        got_h: u32,
    },
    /// The set was baked for another depth scale.
    #[error("depth maps were baked for depth scale {baked}, not {got}")]
    DepthScaleMismatch {
        /// Depth scale recorded in the bake.
        baked: f32,
        /// Depth scale asked for.
        got: f32,
    },
    /// The set was baked with another addressing mode.
    #[error("depth maps were baked with {baked} addressing, the height field uses {got}")]
    AddressingMismatch {
        /// Addressing recorded in the bake.
        baked: &'static str,
        /// Addressing of the field.
        got: &'static str,
    },
    /// [`Bake::auto`] found no candidate within its error budget.
    #[error("no candidate bake within the memory ceiling keeps the depth-map method within {budget} of relief mapping's wrong-surface share (the closest exceeds it by {least})")]
    NoneWithinBudget {
        /// The budget, a share in `[0, 1]`.
        budget: f64,
        /// The smallest excess among the candidates within the memory ceiling (infinite when
        /// none is).
        least: f64,
    },
}

/// The stored texels of a [`DepthMapSet`]: one contiguous array, layer-major, then row, then
/// column.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum DepthData {
    /// 8-bit codes.
    U8(Vec<u8>),
    /// 16-bit codes.
    U16(Vec<u16>),
}

impl DepthData {
    /// The codes of `depths` at `bits`, each rounded toward the shallower value
    /// ([`BitDepth::quantise`]).
    #[must_use]
    pub fn quantised(depths: impl IntoIterator<Item = f32>, bits: BitDepth) -> Self {
        let depths = depths.into_iter();
        match bits {
            BitDepth::Eight => DepthData::U8(depths.map(|d| bits.quantise(d) as u8).collect()),
            BitDepth::Sixteen => DepthData::U16(depths.map(|d| bits.quantise(d) as u16).collect()),
        }
    }

    /// Number of texels.
    #[must_use]
    pub fn len(&self) -> usize {
        match self {
            DepthData::U8(v) => v.len(),
            DepthData::U16(v) => v.len(),
        }
    }

    /// Whether there are no texels.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The code at flat index `i`.
    #[inline]
    #[must_use]
    pub fn code(&self, i: usize) -> u32 {
        match self {
            DepthData::U8(v) => u32::from(v[i]),
            DepthData::U16(v) => u32::from(v[i]),
        }
    }

    /// The payload as little-endian bytes (what the file format and the GPU upload store).
    #[must_use]
    pub fn to_le_bytes(&self) -> Vec<u8> {
        match self {
            DepthData::U8(v) => v.clone(),
            DepthData::U16(v) => v.iter().flat_map(|x| x.to_le_bytes()).collect(),
        }
    }
}

/// A baked set of depth maps: for each direction of [`Directions`] (layer index as documented
/// there), a `resolution × resolution` map of first-hit depths, quantised to [`BitDepth`].
#[derive(Clone, Debug, PartialEq)]
pub struct DepthMapSet {
    /// The sampling directions; layer `l` is direction `l`.
    pub directions: Directions,
    /// Side of each stored map, in texels.
    pub resolution: u32,
    /// Side of the oversampled maps the stored ones were min-downscaled from.
    pub oversample: u32,
    /// Relief depth in uv units the maps were baked for.
    pub depth_scale: f32,
    /// Quantisation.
    pub bits: BitDepth,
    /// Addressing of the height field (and of depth-map lookups).
    pub addressing: Addressing,
    /// [`HeightField::content_hash`] of the field baked.
    pub height_hash: u64,
    /// Width of the field baked.
    pub height_width: u32,
    /// Height of the field baked.
    pub height_height: u32,
    /// The codes, layer-major.
    pub data: DepthData,
}

impl DepthMapSet {
    /// Number of layers (= directions).
    #[must_use]
    pub fn layers(&self) -> u32 {
        self.directions.count()
    }

    /// Bytes of the stored maps (what the GPU holds).
    #[must_use]
    pub fn byte_size(&self) -> usize {
        self.data.len() * (self.bits.bits() as usize / 8)
    }

    /// The stored depth at texel `(x, y)` of `layer`, dequantised.
    #[inline]
    #[must_use]
    pub fn texel(&self, layer: u32, x: u32, y: u32) -> f32 {
        let r = self.resolution as usize;
        let i = layer as usize * r * r + y as usize * r + x as usize;
        self.bits.dequantise(self.data.code(i))
    }

    /// One depth-map fetch: the stored depth of `layer` at texture coordinates `uv`, nearest
    /// texel (`floor(uv · R)`, addressed like the height field). Mirrors `fetch_depth_map` in the
    /// WGSL.
    #[inline]
    #[must_use]
    pub fn fetch(&self, layer: u32, uv: Vec2) -> f32 {
        let r = self.resolution;
        let x = self.addressing.resolve((uv.x * r as f32).floor() as i64, r);
        let y = self.addressing.resolve((uv.y * r as f32).floor() as i64, r);
        self.texel(layer, x as u32, y as u32)
    }

    /// Checks that this set was baked for `field` and `depth_scale`.
    ///
    /// # Errors
    /// [`BakeError::HeightMismatch`], [`BakeError::DepthScaleMismatch`] or
    /// [`BakeError::AddressingMismatch`].
    pub fn check_compatible(&self, field: &HeightField, depth_scale: f32) -> Result<(), BakeError> {
        let got = field.content_hash();
        if got != self.height_hash
            || field.width() != self.height_width
            || field.height() != self.height_height
        {
            return Err(BakeError::HeightMismatch {
                baked: self.height_hash,
                baked_w: self.height_width,
                baked_h: self.height_height,
                got,
                got_w: field.width(),
                got_h: field.height(),
            });
        }
        if depth_scale.to_bits() != self.depth_scale.to_bits() {
            return Err(BakeError::DepthScaleMismatch {
                baked: self.depth_scale,
                got: depth_scale,
            });
        }
        if field.addressing() != self.addressing {
            return Err(BakeError::AddressingMismatch {
                baked: self.addressing.name(),
                got: field.addressing().name(),
            });
        }
        Ok(())
    }
}

/// Progress of a bake: `(directions done, directions in all)`.
pub type Progress<'a> = &'a (dyn Fn(usize, usize) + Sync);

/// The bake builder.
///
/// ```
/// # use depthrelief_bake::{Bake, builtin::Builtin};
/// let field = Builtin::Pyramids.build(64);
/// let set = Bake::new(0.1).directions(8, 4).oversample(64).resolution(16).build(&field)?;
/// assert_eq!(set.layers(), 32);
/// # Ok::<(), depthrelief_bake::BakeError>(())
/// ```
#[derive(Clone, Debug)]
pub struct Bake {
    depth_scale: f32,
    directions: Directions,
    resolution: u32,
    oversample: u32,
    bits: BitDepth,
}

impl Bake {
    /// A bake for a relief `depth_scale` deep (uv units), with the defaults: 32 × 16
    /// directions, 512² oversampled, 32² stored, 8 bits.
    #[must_use]
    pub fn new(depth_scale: f32) -> Self {
        Self {
            depth_scale,
            directions: Directions::default(),
            resolution: 32,
            oversample: 512,
            bits: BitDepth::Eight,
        }
    }

    /// `azimuth × polar` sampling directions.
    #[must_use]
    pub fn directions(mut self, azimuth: u32, polar: u32) -> Self {
        self.directions = Directions { azimuth, polar };
        self
    }

    /// Side of the stored maps.
    #[must_use]
    pub fn resolution(mut self, r: u32) -> Self {
        self.resolution = r;
        self
    }

    /// Side of the oversampled maps (a power-of-two multiple of the resolution).
    #[must_use]
    pub fn oversample(mut self, r: u32) -> Self {
        self.oversample = r;
        self
    }

    /// Quantisation.
    #[must_use]
    pub fn bits(mut self, bits: BitDepth) -> Self {
        self.bits = bits;
        self
    }

    /// The parameters checked.
    ///
    /// # Errors
    /// [`BakeError::Invalid`] naming the parameter.
    pub fn validate(&self) -> Result<(), BakeError> {
        if !(self.depth_scale.is_finite() && self.depth_scale > 0.0) {
            return Err(BakeError::Invalid(format!(
                "depth scale {} must be finite and > 0",
                self.depth_scale
            )));
        }
        if Directions::try_new(self.directions.azimuth, self.directions.polar).is_none() {
            return Err(BakeError::Invalid(format!(
                "directions {}x{} (each at least 1, at most 65536 in all)",
                self.directions.azimuth, self.directions.polar
            )));
        }
        if self.resolution == 0 || self.resolution > 4096 {
            return Err(BakeError::Invalid(format!(
                "resolution {} (1 to 4096)",
                self.resolution
            )));
        }
        if self.oversample < self.resolution
            || !self.oversample.is_multiple_of(self.resolution)
            || !(self.oversample / self.resolution).is_power_of_two()
            || self.oversample > 8192
        {
            return Err(BakeError::Invalid(format!(
                "oversample {} must be the resolution {} times a power of two, at most 8192",
                self.oversample, self.resolution
            )));
        }
        let texels = u64::from(self.directions.count()) * u64::from(self.resolution).pow(2);
        if texels > 1 << 30 {
            return Err(BakeError::Invalid(format!(
                "{texels} stored texels is above the 2^30 budget"
            )));
        }
        Ok(())
    }

    /// The relief depth the bake is made for, uv units.
    #[must_use]
    pub fn depth_scale(&self) -> f32 {
        self.depth_scale
    }

    /// The safe starts of `depthmap-exact` in this bake's layout: one cell per sampling
    /// direction, one block per stored texel, at this bake's bit depth
    /// ([`crate::baked::SafeStarts::build`]).
    ///
    /// # Errors
    /// [`BakeError::Invalid`] for bad parameters.
    pub fn safe_starts(&self, field: &HeightField) -> Result<crate::baked::SafeStarts, BakeError> {
        crate::baked::SafeStarts::build(
            field,
            self.depth_scale,
            self.directions,
            self.resolution,
            self.bits,
        )
    }

    /// Bakes `field`.
    ///
    /// # Errors
    /// [`BakeError::Invalid`] for bad parameters.
    pub fn build(&self, field: &HeightField) -> Result<DepthMapSet, BakeError> {
        self.build_with_progress(field, &|_, _| {})
    }

    /// Bakes `field`, calling `progress(done, total)` after each direction (from worker threads,
    /// in no particular order; `done` counts up to `total`).
    ///
    /// # Errors
    /// [`BakeError::Invalid`] for bad parameters.
    pub fn build_with_progress(
        &self,
        field: &HeightField,
        progress: Progress<'_>,
    ) -> Result<DepthMapSet, BakeError> {
        self.validate()?;
        let layers = self.float_layers(field, progress);
        Ok(self.assemble(field, &layers, self.resolution, self.bits))
    }

    /// Bakes `field` once and returns its maps at every resolution of `resolutions` and every
    /// bit depth of `bits` (resolution-major: `resolutions[0]` with each of `bits`, then
    /// `resolutions[1]`, ...). The directions are traced once, at the bake's own resolution,
    /// which must be the largest; the others are min-downscaled from it (eq. 2 is associative,
    /// so each set is byte-identical to a separate [`Bake::build`] with the same oversample).
    /// This is what sweeps over resolutions and [`crate::auto`] use.
    ///
    /// # Errors
    /// [`BakeError::Invalid`] for bad parameters, or a resolution that is not the bake's own
    /// divided by a power of two.
    pub fn build_family(
        &self,
        field: &HeightField,
        resolutions: &[u32],
        bits: &[BitDepth],
    ) -> Result<Vec<DepthMapSet>, BakeError> {
        self.validate()?;
        for &r in resolutions {
            if r == 0
                || !self.resolution.is_multiple_of(r)
                || !(self.resolution / r).is_power_of_two()
            {
                return Err(BakeError::Invalid(format!(
                    "family resolution {r} must be the bake's resolution {} divided by a power \
                     of two",
                    self.resolution
                )));
            }
        }
        let layers = self.float_layers(field, &|_, _| {});
        let mut out = Vec::with_capacity(resolutions.len() * bits.len());
        for &r in resolutions {
            let small: Vec<Vec<f32>> = layers
                .par_iter()
                .map(|l| min_downscale(l, self.resolution, r))
                .collect();
            for &b in bits {
                out.push(self.assemble(field, &small, r, b));
            }
        }
        Ok(out)
    }

    /// Every direction's stored map, before quantisation (`resolution²` values each).
    fn float_layers(&self, field: &HeightField, progress: Progress<'_>) -> Vec<Vec<f32>> {
        let tracer = MipTracer::new(field);
        let bundles = Bundles::new(
            &tracer,
            self.oversample,
            (self.oversample / self.resolution) as usize,
        );
        let dirs = self.directions;
        let n = dirs.count() as usize;
        let done = std::sync::atomic::AtomicUsize::new(0);
        // The zenith ring (j = 0) samples one direction: trace it once.
        let zenith = self.oversampled_layer(&tracer, 0);
        let zenith_small = min_downscale(&zenith, self.oversample, self.resolution);
        (0..n)
            .into_par_iter()
            .map(|layer| {
                let maps = if (layer as u32) < dirs.azimuth {
                    zenith_small.clone()
                } else {
                    self.downscaled_layer(&tracer, &bundles, layer as u32)
                };
                let k = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                progress(k, n);
                maps
            })
            .collect()
    }

    /// The set of `layers` (each `resolution²` floats), quantised to `bits`.
    fn assemble(
        &self,
        field: &HeightField,
        layers: &[Vec<f32>],
        resolution: u32,
        bits: BitDepth,
    ) -> DepthMapSet {
        let data = DepthData::quantised(layers.iter().flatten().copied(), bits);
        let r = resolution as usize;
        debug_assert_eq!(data.len(), layers.len() * r * r);
        DepthMapSet {
            directions: self.directions,
            resolution,
            oversample: self.oversample,
            depth_scale: self.depth_scale,
            bits,
            addressing: field.addressing(),
            height_hash: field.content_hash(),
            height_width: field.width(),
            height_height: field.height(),
            data,
        }
    }

    /// The oversampled first-hit depths of one direction (before downscaling and
    /// quantisation), `oversample²` values, row-major: exposed so tests can hold them against
    /// the exact intersector.
    ///
    /// # Errors
    /// [`BakeError::Invalid`] for bad parameters or a layer out of range.
    pub fn oversampled(&self, field: &HeightField, layer: u32) -> Result<Vec<f32>, BakeError> {
        self.validate()?;
        if layer >= self.directions.count() {
            return Err(BakeError::Invalid(format!(
                "layer {layer} of {}",
                self.directions.count()
            )));
        }
        Ok(self.oversampled_layer(&MipTracer::new(field), layer))
    }

    /// The slope `(a, b)` in uv per unit depth of a layer's direction.
    #[must_use]
    pub fn layer_slope(&self, layer: u32) -> (f64, f64) {
        let (t, p) = self.directions.angles(layer);
        let s = f64::from(self.depth_scale) * t.tan();
        (s * p.cos(), s * p.sin())
    }

    /// One direction's stored map: for each stored texel, the minimum over its block of
    /// `(oversample / resolution)²` oversampled first hits — exactly the values of
    /// [`min_downscale`] of [`Bake::oversampled`], found faster. The block's rays are handled
    /// as a quadtree of **bundles**: all rays of a bundle are parallel and share their depth at
    /// every step, so one traversal of a pyramid of dilated cell minima gives a lower bound of
    /// all their first hits. A bundle whose bound is not below the block's minimum so far cannot
    /// lower it and is dropped; otherwise its four quarters are tried, smallest bound first,
    /// down to single rays, which are traced exactly from their bundle's bound, no deeper than
    /// the minimum so far.
    fn downscaled_layer(&self, tracer: &MipTracer<'_>, bundles: &Bundles, layer: u32) -> Vec<f32> {
        let (a, b) = self.layer_slope(layer);
        let n = self.oversample as usize;
        let r = self.resolution as usize;
        let s = n / r;
        let mut out = vec![0f32; r * r];
        out.par_chunks_mut(r).enumerate().for_each(|(by, row)| {
            for (bx, o) in row.iter_mut().enumerate() {
                let mut m = 1.0f64;
                self.bundle(tracer, bundles, (bx * s, by * s), s, a, b, 0.0, &mut m);
                *o = m as f32;
            }
        });
        out
    }

    /// Lowers `m` to the smallest first hit of the `k × k` origins at `corner` (oversampled
    /// texel indices), whose rays are all free before `d_start`.
    #[allow(clippy::too_many_arguments)]
    fn bundle(
        &self,
        tracer: &MipTracer<'_>,
        bundles: &Bundles,
        corner: (usize, usize),
        k: usize,
        a: f64,
        b: f64,
        d_start: f64,
        m: &mut f64,
    ) {
        let n = self.oversample as f64;
        let origin =
            |i: usize, j: usize| tracer.to_texels((i as f64 + 0.5) / n, (j as f64 + 0.5) / n, a, b);
        if k == 1 {
            let (x0, y0, sx, sy) = origin(corner.0, corner.1);
            let hit = tracer.traverse(&tracer.cells, Leaf::Exact, x0, y0, sx, sy, d_start, *m);
            *m = m.min(hit);
            return;
        }
        let h = k / 2;
        let quarters = [
            (corner.0, corner.1),
            (corner.0 + h, corner.1),
            (corner.0, corner.1 + h),
            (corner.0 + h, corner.1 + h),
        ];
        let mut bounds = [(0.0f64, 0usize); 4];
        for (q, &(i, j)) in quarters.iter().enumerate() {
            let bound = if h == 1 {
                d_start
            } else {
                let mip = bundles.mip(h);
                let (x0, y0, sx, sy) = origin(i, j);
                tracer.traverse(mip, Leaf::Bound, x0, y0, sx, sy, d_start, *m)
            };
            bounds[q] = (bound, q);
        }
        bounds.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.cmp(&q.1)));
        for (bound, q) in bounds {
            if bound < *m {
                self.bundle(tracer, bundles, quarters[q], h, a, b, bound, m);
            }
        }
    }

    fn oversampled_layer(&self, tracer: &MipTracer<'_>, layer: u32) -> Vec<f32> {
        let (a, b) = self.layer_slope(layer);
        let n = self.oversample as usize;
        let mut out = vec![0f32; n * n];
        out.par_chunks_mut(n).enumerate().for_each(|(y, row)| {
            let v = (y as f64 + 0.5) / n as f64;
            for (x, o) in row.iter_mut().enumerate() {
                let u = (x as f64 + 0.5) / n as f64;
                *o = tracer.first_hit(u, v, a, b) as f32;
            }
        });
        out
    }
}

/// Min-downscales a `from × from` map to `to × to` by repeated eq. 2 (the minimum of each 2 × 2
/// block, i.e. the shallowest).
#[must_use]
pub fn min_downscale(map: &[f32], from: u32, to: u32) -> Vec<f32> {
    let mut cur = map.to_vec();
    let mut n = from as usize;
    while n > to as usize {
        let h = n / 2;
        let mut next = vec![0f32; h * h];
        for y in 0..h {
            for x in 0..h {
                let t = |xx: usize, yy: usize| cur[yy * n + xx];
                next[y * h + x] = t(2 * x, 2 * y)
                    .min(t(2 * x, 2 * y + 1))
                    .min(t(2 * x + 1, 2 * y).min(t(2 * x + 1, 2 * y + 1)));
            }
        }
        cur = next;
        n = h;
    }
    cur
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::exact::first_hit_from;

    fn wavy(w: u32, h: u32) -> HeightField {
        HeightField::from_fn(w, h, |u, v| {
            let t = std::f64::consts::TAU;
            (0.5 + 0.3 * (t * 3.0 * u).sin() * (t * 2.0 * v).cos()
                + 0.2 * (t * 5.0 * (u + v)).sin())
            .clamp(0.0, 1.0)
        })
    }

    #[test]
    fn family_equals_separate_bakes() {
        let field = wavy(48, 40);
        let bake = Bake::new(0.1)
            .directions(6, 3)
            .oversample(64)
            .resolution(16);
        let bits = [BitDepth::Eight, BitDepth::Sixteen];
        let family = bake.build_family(&field, &[16, 4, 8], &bits).unwrap();
        assert_eq!(family.len(), 6);
        for (i, set) in family.iter().enumerate() {
            let r = [16, 4, 8][i / 2];
            let single = bake
                .clone()
                .resolution(r)
                .bits(bits[i % 2])
                .build(&field)
                .unwrap();
            assert_eq!(set.resolution, r);
            assert_eq!(set.bits, single.bits);
            assert_eq!(set.data, single.data, "resolution {r}, {:?}", set.bits);
        }
        assert!(bake.build_family(&field, &[32], &bits).is_err());
        assert!(bake.build_family(&field, &[12], &bits).is_err());
    }

    #[test]
    fn mip_tracer_matches_exact_dda() {
        for (field, name) in [
            (wavy(37, 23), "wrap"),
            (wavy(37, 23).with_addressing(Addressing::Clamp), "clamp"),
            (wavy(1, 1), "1x1"),
            (wavy(64, 64), "64"),
        ] {
            let tracer = MipTracer::new(&field);
            let mut worst = 0.0f64;
            for k in 0..4000u32 {
                let h = |s: u32| {
                    ((k.wrapping_mul(2654435761).wrapping_add(s * 40503)) % 10007) as f64 / 10007.0
                };
                let u0 = h(1) * 1.5 - 0.25;
                let v0 = h(2) * 1.5 - 0.25;
                let ang = h(3) * std::f64::consts::TAU;
                let len = h(4) * h(4) * 3.0;
                let (a, b) = (len * ang.cos(), len * ang.sin());
                let want = first_hit_from(&field, u0, v0, a, b).d;
                let got = tracer.first_hit(u0, v0, a, b);
                worst = worst.max((want - got).abs());
                assert!(
                    (want - got).abs() < 1e-9,
                    "{name} ray {k}: exact {want} mip {got}"
                );
            }
            assert!(worst < 1e-9, "{name}");
        }
    }

    #[test]
    fn block_minimum_equals_downscaled_oversample() {
        for field in [
            wavy(48, 40),
            wavy(33, 64).with_addressing(Addressing::Clamp),
        ] {
            let bake = Bake::new(0.15)
                .directions(8, 4)
                .oversample(64)
                .resolution(8);
            let tracer = MipTracer::new(&field);
            for layer in [5, 13, 22, 31] {
                let full = bake.oversampled_layer(&tracer, layer);
                let want = min_downscale(&full, 64, 8);
                let bundles = Bundles::new(&tracer, 64, 8);
                let got = bake.downscaled_layer(&tracer, &bundles, layer);
                assert_eq!(want, got, "layer {layer}");
            }
        }
    }

    #[test]
    fn quantise_rounds_toward_shallow() {
        for bits in [BitDepth::Eight, BitDepth::Sixteen] {
            for i in 0..=1000 {
                let d = i as f32 / 1000.0;
                let q = bits.dequantise(bits.quantise(d));
                assert!(q <= d && d - q <= bits.step() * 1.0001, "{d} -> {q}");
            }
        }
    }

    #[test]
    fn min_downscale_keeps_the_shallowest() {
        let m: Vec<f32> = (0..16).map(|i| i as f32 / 16.0).collect();
        assert_eq!(
            min_downscale(&m, 4, 2),
            vec![0.0, 2.0 / 16.0, 8.0 / 16.0, 10.0 / 16.0]
        );
        assert_eq!(min_downscale(&m, 4, 1), vec![0.0]);
    }
}
