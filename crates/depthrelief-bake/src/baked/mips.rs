//! The mean mip chain of a height field: what a footprint-aware trace reads where one pixel
//! covers many texels ([`crate::lod`]).
//!
//! Level 0 is the field itself; level `l + 1` has `ceil(W_l / 2) × ceil(H_l / 2)` texels, each
//! the mean of the up to 2 × 2 texels `(2i, 2j) .. (2i + 1, 2j + 1)` of level `l` it covers, the
//! ones past an odd edge addressed as the field is (wrapped or clamped), down to 1 × 1. Every
//! level is a [`HeightField`] with the field's addressing, so a level is sampled exactly as the
//! field is ([`HeightField::sample`]: bilinear between texel centres) and its depths stay in
//! `[0, 1]`. The sums run in `f64` in a fixed order: the chain is byte-identical on every machine
//! and thread count.
//!
//! The mean keeps the relief's average depth at every level (so a distant surface is as dark as
//! the supersampled reference's average of its detail); it is *not* a bound of the finer
//! levels: a level's peak is never shallower than the finest level's shallowest texel under it
//! (a mean is at least the minimum), which is what keeps the min pyramid a bound (see
//! [`crate::lod`]).
//!
//! WGSL twin: the levels from 1 up are uploaded in one atlas texture with a border of one texel
//! around each level holding the addressed neighbours, so one `textureGather` reads any bilinear
//! cell of any level (`mip_cell` in `lod.wgsl`).

use super::BakedError;
use crate::height::{Addressing, HeightField};

/// The mean mip chain of a height field (module documentation). Level 0 is the field; this
/// holds levels `1..=top`.
#[derive(Clone, Debug, PartialEq)]
pub struct MeanMips {
    levels: Vec<HeightField>,
    width: u32,
    height: u32,
    addressing: Addressing,
    height_hash: u64,
}

/// The next level of `f`: the mean of each 2 × 2 block, addressed past odd edges.
fn halve(f: &HeightField) -> HeightField {
    let w = f.width().div_ceil(2);
    let h = f.height().div_ceil(2);
    let mut depth = Vec::with_capacity(w as usize * h as usize);
    for j in 0..i64::from(h) {
        for i in 0..i64::from(w) {
            let sum = f64::from(f.texel(2 * i, 2 * j))
                + f64::from(f.texel(2 * i + 1, 2 * j))
                + f64::from(f.texel(2 * i, 2 * j + 1))
                + f64::from(f.texel(2 * i + 1, 2 * j + 1));
            depth.push((0.25 * sum).clamp(0.0, 1.0) as f32);
        }
    }
    HeightField::from_depths(w, h, depth)
        .expect("a mean of depths in [0, 1] is a valid field")
        .with_addressing(f.addressing())
}

impl MeanMips {
    /// The chain of `field`, down to one texel.
    #[must_use]
    pub fn build(field: &HeightField) -> Self {
        let mut levels: Vec<HeightField> = Vec::new();
        loop {
            let last = levels.last().unwrap_or(field);
            if last.width() == 1 && last.height() == 1 {
                break;
            }
            let next = halve(last);
            levels.push(next);
        }
        Self {
            levels,
            width: field.width(),
            height: field.height(),
            addressing: field.addressing(),
            height_hash: field.content_hash(),
        }
    }

    /// The coarsest level (`ceil(log2(max(W, H)))`; 0 for a 1 × 1 field).
    #[must_use]
    pub fn top(&self) -> u32 {
        self.levels.len() as u32
    }

    /// Level `l` (`1..=top`), `None` for 0 (the field itself) or past the top.
    #[must_use]
    pub fn level(&self, l: u32) -> Option<&HeightField> {
        l.checked_sub(1).and_then(|k| self.levels.get(k as usize))
    }

    /// Level `l` of the chain whose level 0 is `field`: `field` for 0, the top for `l > top`.
    #[must_use]
    pub fn level_or_base<'a>(&'a self, field: &'a HeightField, l: u32) -> &'a HeightField {
        if l == 0 {
            return field;
        }
        self.level(l.min(self.top())).unwrap_or(field)
    }

    /// The levels `1..=top`.
    #[must_use]
    pub fn levels(&self) -> &[HeightField] {
        &self.levels
    }

    /// Bytes held (four per texel of every level).
    #[must_use]
    pub fn byte_size(&self) -> usize {
        self.levels.iter().map(|l| l.depths().len() * 4).sum()
    }

    /// The hash of the field the chain was built from ([`HeightField::content_hash`]).
    #[must_use]
    pub fn height_hash(&self) -> u64 {
        self.height_hash
    }

    /// Checks that the chain was built from `field` (same size, hash and addressing).
    ///
    /// # Errors
    /// [`BakedError::WrongField`] naming both fields.
    pub fn check_compatible(&self, field: &HeightField) -> Result<(), BakedError> {
        super::pyramid::check_field(
            "mean mip chain",
            (self.width, self.height, self.height_hash, self.addressing),
            field,
        )
    }
}

/// The mean shading normals of a height field at one depth scale, level by level: the
/// prefiltered normals a footprint-aware trace shades with (module documentation of
/// [`crate::lod`]).
///
/// Level 0 holds, per texel, the unit tangent-space normal of the relief at the texel centre
/// (`normalize(s ∂H/∂u, s ∂H/∂v, 1)` at depth scale `s`, the derivatives by central differences
/// over the neighbouring texels, addressed); level `l + 1`, of `max(1, W_l / 2) × max(1, H_l / 2)`
/// texels (a GPU's mip sizes, so the chain uploads as one texture's mip levels), the mean of the
/// 2 × 2 vectors `(2i, 2j) .. (2i + 1, 2j + 1)` of level `l` (addressed past an edge of one
/// texel), **not** renormalised, as [`MeanMips`] averages depths. A mean normal
/// is shorter where the normals under it disagree, so Lambert's `n·l` of the mean is the mean of
/// Lambert over the texels it covers wherever none of them faces away from the light: the
/// distant relief is as dark as the average of its detail (Toksvig's observation).
#[derive(Clone, Debug, PartialEq)]
pub struct MeanNormals {
    /// Per level, `[x, y, z]` per texel, row-major; level 0 first.
    levels: Vec<(u32, u32, Vec<[f32; 3]>)>,
    addressing: Addressing,
    depth_scale: f32,
    height_hash: u64,
}

impl MeanNormals {
    /// The chain of `field` at `depth_scale`, down to one texel.
    #[must_use]
    pub fn build(field: &HeightField, depth_scale: f32) -> Self {
        let (w, h) = (field.width(), field.height());
        let mut base = Vec::with_capacity(w as usize * h as usize);
        for j in 0..i64::from(h) {
            for i in 0..i64::from(w) {
                let du = (f64::from(field.texel(i + 1, j)) - f64::from(field.texel(i - 1, j)))
                    * 0.5
                    * f64::from(w);
                let dv = (f64::from(field.texel(i, j + 1)) - f64::from(field.texel(i, j - 1)))
                    * 0.5
                    * f64::from(h);
                let s = f64::from(depth_scale);
                let n = glam::DVec3::new(s * du, s * dv, 1.0).normalize();
                base.push([n.x as f32, n.y as f32, n.z as f32]);
            }
        }
        let mut levels = vec![(w, h, base)];
        let addr = field.addressing();
        loop {
            let (lw, lh, last) = levels.last().expect("level 0");
            if *lw == 1 && *lh == 1 {
                break;
            }
            let (nw, nh) = ((lw / 2).max(1), (lh / 2).max(1));
            let at = |i: i64, j: i64| -> [f32; 3] {
                let x = addr.resolve(i, *lw);
                let y = addr.resolve(j, *lh);
                last[y * *lw as usize + x]
            };
            let mut next = Vec::with_capacity(nw as usize * nh as usize);
            for j in 0..i64::from(nh) {
                for i in 0..i64::from(nw) {
                    let mut sum = [0.0f64; 3];
                    for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        let v = at(2 * i + di, 2 * j + dj);
                        for k in 0..3 {
                            sum[k] += f64::from(v[k]);
                        }
                    }
                    next.push(sum.map(|x| (0.25 * x) as f32));
                }
            }
            levels.push((nw, nh, next));
        }
        Self {
            levels,
            addressing: addr,
            depth_scale,
            height_hash: field.content_hash(),
        }
    }

    /// The coarsest level.
    #[must_use]
    pub fn top(&self) -> u32 {
        self.levels.len() as u32 - 1
    }

    /// The depth scale the normals were built at.
    #[must_use]
    pub fn depth_scale(&self) -> f32 {
        self.depth_scale
    }

    /// The hash of the field the chain was built from.
    #[must_use]
    pub fn height_hash(&self) -> u64 {
        self.height_hash
    }

    /// Level `l` (clamped to the top): width, height and the vectors, row-major.
    #[must_use]
    pub fn level(&self, l: u32) -> (u32, u32, &[[f32; 3]]) {
        let (w, h, v) = &self.levels[l.min(self.top()) as usize];
        (*w, *h, v)
    }

    /// Bytes held (twelve per texel of every level).
    #[must_use]
    pub fn byte_size(&self) -> usize {
        self.levels.iter().map(|l| l.2.len() * 12).sum()
    }

    /// The bilinear sample of level `l` at `(u, v)` (texel centres at `(i + 0.5) / W`, the
    /// field's addressing), as [`HeightField::sample`] weights depths.
    #[must_use]
    pub fn sample_level(&self, l: u32, u: f32, v: f32) -> [f32; 3] {
        let (w, h, texels) = self.level(l);
        let x = u * w as f32 - 0.5;
        let y = v * h as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (i, j) = (x0 as i64, y0 as i64);
        let at = |i: i64, j: i64| {
            texels[self.addressing.resolve(j, h) * w as usize + self.addressing.resolve(i, w)]
        };
        let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
        let mut out = [0.0f32; 3];
        for k in 0..3 {
            let top = a[k] + (b[k] - a[k]) * fx;
            let bottom = c[k] + (d[k] - c[k]) * fx;
            out[k] = top + (bottom - top) * fy;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_halve_and_keep_the_mean() {
        let f = HeightField::from_fn(12, 5, |u, v| {
            (0.5 + 0.4 * (9.0 * u).sin() * v).clamp(0.0, 1.0)
        });
        let m = MeanMips::build(&f);
        let sizes: Vec<(u32, u32)> = m.levels().iter().map(|l| (l.width(), l.height())).collect();
        assert_eq!(sizes, [(6, 3), (3, 2), (2, 1), (1, 1)]);
        assert_eq!(m.top(), 4);
        // An even level keeps the mean exactly (up to f32 rounding of the texels).
        let l1 = m.level(1).unwrap();
        let f_even = HeightField::from_depths(12, 4, f.depths()[..48].to_vec()).unwrap();
        let m_even = MeanMips::build(&f_even);
        assert!((m_even.level(1).unwrap().mean_depth() - f_even.mean_depth()).abs() < 1e-6);
        assert!(
            (l1.texel(0, 0)
                - 0.25 * (f.texel(0, 0) + f.texel(1, 0) + f.texel(0, 1) + f.texel(1, 1)))
            .abs()
                < 1e-7
        );
        // Odd rows wrap: row 2 of level 1 averages rows 4 and 0 of the field.
        let want = 0.25 * (f.texel(0, 4) + f.texel(1, 4) + f.texel(0, 0) + f.texel(1, 0));
        assert!((l1.texel(0, 2) - want).abs() < 1e-7);
        assert_eq!(m.level(0), None);
        assert_eq!(m.level(5), None);
        assert!(std::ptr::eq(m.level_or_base(&f, 0), &f));
        assert_eq!(m.level_or_base(&f, 9).width(), 1);
    }

    #[test]
    fn a_mean_is_never_shallower_than_the_finest_texel_under_it() {
        let f = crate::builtin::Builtin::Spikes.build(64);
        let m = MeanMips::build(&f);
        for (k, level) in m.levels().iter().enumerate() {
            let s = 1i64 << (k + 1);
            for j in 0..i64::from(level.height()) {
                for i in 0..i64::from(level.width()) {
                    let mut lo = 1.0f32;
                    for y in j * s..(j + 1) * s {
                        for x in i * s..(i + 1) * s {
                            lo = lo.min(f.texel(x, y));
                        }
                    }
                    assert!(level.texel(i, j) >= lo - 1e-6);
                }
            }
        }
    }

    #[test]
    fn another_field_is_refused() {
        let f = HeightField::from_fn(8, 8, |u, _| u);
        let g = HeightField::from_fn(8, 8, |_, v| v);
        let m = MeanMips::build(&f);
        assert!(m.check_compatible(&f).is_ok());
        assert!(m.check_compatible(&g).is_err());
        assert!(m
            .check_compatible(&f.clone().with_addressing(Addressing::Clamp))
            .is_err());
    }
}
