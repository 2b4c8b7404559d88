//! What a distant pixel sees of the relief, baked per view direction: the mean normal and the
//! mean depth of the **visible** surface over blocks of the reference plane, level by level.
//!
//! A pixel whose footprint covers many texels shows the average of the relief it sees, and at a
//! grazing view it sees the faces turned toward it and the tops, not the whole surface: the
//! mean of all normals (a mip chain of normals, as normal mapping filters them) is brighter or
//! darker than what the pixel shows by the share of the faces it cannot see. The depth maps of
//! the paper already hold the visibility: the first hit of the ray entering at each point of the
//! reference plane along each sampled direction. Averaging the hit's unit normal and depth over
//! the entry points of a block gives exactly the mean over the surface that a pixel covering
//! that block sees along that direction (the entry points of a pixel's sub-rays are uniform over
//! its footprint on the reference plane, as are the averaged origins).
//!
//! Per direction of a [`Directions`] grid, origins on a grid of texel centres of the field (every
//! `2^(base_level − 2)`-th, so 16 per block of the base level; 64 measured no lower error) are traced exactly (the bake's
//! tracer), and at each hit its unit shading normal `n` (the renderer's,
//! `normalize(s ∂H/∂u, s ∂H/∂v, 1)`) and its depth are averaged over blocks of `2^base_level`
//! texels: level `base_level` of the chain; each further level averages 2 × 2 blocks
//! (addressed as the field is). The mean normal's length tells how far the visible normals
//! spread, which gives the mean Lambert term of any light ([`visible_lambert`]): the mean of
//! `max(0, n·l)`, not the Lambert of the mean normal, which at a grazing view is far too dark
//! where many visible faces turn away from the light. Sums run in `f64` in a fixed order:
//! byte-identical whatever the thread count.
//!
//! One texel `[n̄x, n̄y, n̄z, d̄]` per block, as the GPU stores it: a layer per direction of an
//! `Rgba16Float` array texture whose mip levels are the levels.

use super::BakedError;
use crate::bake::tracer::MipTracer;
use crate::directions::Directions;
use crate::height::{Addressing, HeightField};
use glam::{Vec2, Vec3};
use rayon::prelude::*;

/// The levels added to a pixel's level where it reads the visible means ([`VisibleMeans::sample`]).
/// A trilinear read at level `m` filters with a level-`m` block convolved with the bilinear tent
/// of the same width, a standard deviation of `2^(m−1)` texels, twice that of the pixel's box of
/// `2^L` texels at `m = L` (`2^L / √12`): matching the box of the footprint's longer axis takes
/// `m = L − 0.79`, and a grazing footprint's shorter axis asks for a sharper read still. The value
/// is the one of lowest colour error against the supersampled reference on the horizon scene
/// (the rocks and a map of thin walls; `docs/method.md` §11). WGSL twin: `VISIBLE_LEVEL_BIAS`.
pub const VISIBLE_LEVEL_BIAS: f32 = -1.5;

/// How much denser the polar rings of the visible means are toward the horizon than toward the
/// normal. Ring `j` of `P` lies at `θ_j = atan(k · tan(j · 90° / P))` (uniform in
/// `ψ = atan(tan θ / k)`): near the normal the rings are `k` times sparser than a uniform grid,
/// near the horizon `k` times denser. What a block shows changes with the horizontal travel
/// `tan θ` of a ray through the relief, slowly at a steep view and fast at a grazing one, where
/// walls start to hide the floors between them; a far pixel of a floor is seen at a grazing
/// view, so that is where the rings are spent. WGSL twin: `VISIBLE_POLAR_STRETCH`.
pub const VISIBLE_POLAR_STRETCH: f32 = 3.0;

/// The polar angle of ring `j` of `polar` (radians): `atan(k · tan(j · 90° / polar))`,
/// `k` [`VISIBLE_POLAR_STRETCH`].
#[must_use]
pub fn visible_ring_angle(j: u32, polar: u32) -> f64 {
    let psi = f64::from(j) * std::f64::consts::FRAC_PI_2 / f64::from(polar);
    (f64::from(VISIBLE_POLAR_STRETCH) * psi.tan()).atan()
}

/// Values per texel: the mean normal and the mean depth.
pub const VISIBLE_VALUES: usize = 4;

/// One level of one direction: `w × h` texels.
#[derive(Clone, Debug, PartialEq)]
struct Level {
    w: u32,
    h: u32,
    texels: Vec<[f32; VISIBLE_VALUES]>,
}

/// What a block shows along one direction: the mean of its visible unit normals and its mean
/// depth.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VisibleSample {
    /// The mean unit normal (tangent space; shorter where the normals disagree).
    pub normal: Vec3,
    /// The mean depth of the visible surface.
    pub depth: f32,
}

impl VisibleSample {
    fn from_values(v: &[f32; VISIBLE_VALUES]) -> Self {
        Self {
            normal: Vec3::new(v[0], v[1], v[2]),
            depth: v[3],
        }
    }
}

/// The standard normal distribution function, by the Abramowitz–Stegun 7.1.26 erf
/// (absolute error below 1.5e-7). WGSL twin: `normal_cdf`.
#[must_use]
pub fn normal_cdf(x: f32) -> f32 {
    let z = x.abs() * std::f32::consts::FRAC_1_SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * z);
    let poly = t
        * (0.254_829_6
            + t * (-0.284_496_72 + t * (1.421_413_8 + t * (-1.453_152_1 + t * 1.061_405_4))));
    let erf = 1.0 - poly * (-z * z).exp();
    if x >= 0.0 {
        0.5 * (1.0 + erf)
    } else {
        0.5 * (1.0 - erf)
    }
}

/// The mean of `max(0, n·l)` over the visible normals of `s` for the unit tangent-space light
/// `l`. The normals are modelled as spread evenly around the mean's direction `μ`, so `n·l` has
/// the mean `m = n̄·l` and the variance `σ² = (1 − |n̄|²)(1 − (μ·l)²) / 2` (the spread
/// `1 − |n̄|²` shared by the two directions across `μ`), and a normal variable's positive part
/// has the mean `m Φ(m/σ) + σ φ(m/σ)`; exactly `max(0, m)` where the normals agree
/// (`|n̄| = 1`). WGSL twin: `visible_lambert`.
#[must_use]
pub fn visible_lambert(s: &VisibleSample, l: Vec3) -> f32 {
    let m = s.normal.dot(l);
    let len2 = s.normal.length_squared().min(1.0);
    let mu = s.normal.normalize_or_zero().dot(l);
    let var = (1.0 - len2) * (1.0 - mu * mu) * 0.5;
    if var < 1e-8 {
        return m.max(0.0);
    }
    let sigma = var.sqrt();
    let r = m / sigma;
    let pdf = 0.398_942_3 * (-0.5 * r * r).exp();
    (m * normal_cdf(r) + sigma * pdf).max(0.0)
}

/// The visible mean normals and depths per view direction (module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct VisibleMeans {
    directions: Directions,
    base_level: u32,
    depth_scale: f32,
    addressing: Addressing,
    height_hash: u64,
    width: u32,
    height: u32,
    /// Per layer, its levels from `base_level` up to one texel.
    layers: Vec<Vec<Level>>,
}

fn halve(l: &Level, addressing: Addressing) -> Level {
    let (w, h) = ((l.w / 2).max(1), (l.h / 2).max(1));
    let at = |i: i64, j: i64| {
        l.texels[addressing.resolve(j, l.h) * l.w as usize + addressing.resolve(i, l.w)]
    };
    let mut texels = Vec::with_capacity(w as usize * h as usize);
    for j in 0..i64::from(h) {
        for i in 0..i64::from(w) {
            let mut sum = [0.0f64; VISIBLE_VALUES];
            for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                let t = at(2 * i + di, 2 * j + dj);
                for k in 0..VISIBLE_VALUES {
                    sum[k] += f64::from(t[k]);
                }
            }
            texels.push(sum.map(|x| (0.25 * x) as f32));
        }
    }
    Level { w, h, texels }
}

impl VisibleMeans {
    /// The means of `field` at `depth_scale` for every direction of `directions`, from level
    /// `base_level` (blocks of `2^base_level` texels, at most the field's coarsest level) up.
    #[must_use]
    pub fn build(
        field: &HeightField,
        depth_scale: f32,
        directions: Directions,
        base_level: u32,
    ) -> Self {
        let (fw, fh) = (field.width(), field.height());
        let top = 32 - fw.max(fh).saturating_sub(1).leading_zeros();
        let base_level = base_level.min(top);
        let tracer = MipTracer::new(field);
        let addressing = field.addressing();
        let block = 1u32 << base_level;
        let (bw, bh) = (fw.div_ceil(block), fh.div_ceil(block));
        let layers: Vec<Vec<Level>> = (0..directions.count())
            .into_par_iter()
            .map(|layer| {
                let (j, _) = directions.bins(layer);
                let (_, p) = directions.angles(layer);
                let t = visible_ring_angle(j, directions.polar);
                let slope = f64::from(depth_scale) * t.tan();
                let (a, b) = (slope * p.cos(), slope * p.sin());
                let mut sums = vec![[0.0f64; VISIBLE_VALUES + 1]; (bw * bh) as usize];
                let stride = 1u32 << base_level.saturating_sub(2);
                for j in (stride / 2..fh).step_by(stride as usize) {
                    let v = (f64::from(j) + 0.5) / f64::from(fh);
                    for i in (stride / 2..fw).step_by(stride as usize) {
                        let u = (f64::from(i) + 0.5) / f64::from(fw);
                        let d = tracer.first_hit(u, v, a, b);
                        let uv = Vec2::new((u + a * d) as f32, (v + b * d) as f32);
                        let n = crate::shade::tangent_normal(field, uv, depth_scale).as_dvec3();
                        let s = &mut sums[((j / block) * bw + i / block) as usize];
                        let values = [n.x, n.y, n.z, d, 1.0];
                        for (a, v) in s.iter_mut().zip(values) {
                            *a += v;
                        }
                    }
                }
                let texels = sums
                    .iter()
                    .map(|s| {
                        let k = 1.0 / s[VISIBLE_VALUES].max(1.0);
                        let mut t = [0.0f32; VISIBLE_VALUES];
                        for (o, v) in t.iter_mut().zip(s) {
                            *o = (v * k) as f32;
                        }
                        t
                    })
                    .collect();
                let mut levels = vec![Level {
                    w: bw,
                    h: bh,
                    texels,
                }];
                loop {
                    let last = levels.last().expect("the base level");
                    if last.w == 1 && last.h == 1 {
                        break;
                    }
                    let next = halve(last, addressing);
                    levels.push(next);
                }
                levels
            })
            .collect();
        Self {
            directions,
            base_level,
            depth_scale,
            addressing,
            height_hash: field.content_hash(),
            width: fw,
            height: fh,
            layers,
        }
    }

    /// The directions.
    #[must_use]
    pub fn directions(&self) -> Directions {
        self.directions
    }

    /// The finest level held (blocks of `2^base_level` texels).
    #[must_use]
    pub fn base_level(&self) -> u32 {
        self.base_level
    }

    /// The coarsest level held.
    #[must_use]
    pub fn top(&self) -> u32 {
        self.base_level + self.layers.first().map_or(1, Vec::len) as u32 - 1
    }

    /// The depth scale the means were built at.
    #[must_use]
    pub fn depth_scale(&self) -> f32 {
        self.depth_scale
    }

    /// Bytes held (sixteen per texel of every level of every direction).
    #[must_use]
    pub fn byte_size(&self) -> usize {
        self.layers
            .iter()
            .flat_map(|l| l.iter().map(|x| x.texels.len() * 16))
            .sum()
    }

    /// Checks that the means were built from `field` at `depth_scale`.
    ///
    /// # Errors
    /// [`BakedError::WrongField`] naming both fields (a depth scale that differs counts as
    /// another field).
    pub fn check_compatible(
        &self,
        field: &HeightField,
        depth_scale: f32,
    ) -> Result<(), BakedError> {
        let built = (self.width, self.height, self.height_hash, self.addressing);
        if self.depth_scale == depth_scale {
            return super::pyramid::check_field("visible means", built, field);
        }
        // Built at another depth scale: the same field, other data.
        Err(BakedError::WrongField {
            what: "visible means",
            built_w: self.width,
            built_h: self.height,
            built_hash: self.height_hash,
            built_addr: self.addressing.name(),
            w: field.width(),
            h: field.height(),
            hash: field.content_hash(),
            addr: field.addressing().name(),
        })
    }

    /// The level `level` (absolute, clamped to those held) of `layer`: width, height and the
    /// texels (four values each), row-major.
    #[must_use]
    pub fn level(&self, layer: u32, level: u32) -> (u32, u32, &[[f32; VISIBLE_VALUES]]) {
        let levels = &self.layers[layer as usize];
        let k = level
            .saturating_sub(self.base_level)
            .min(levels.len() as u32 - 1);
        let l = &levels[k as usize];
        (l.w, l.h, &l.texels)
    }

    /// The bilinear sample of `layer` at absolute level `level` (clamped to the levels held)
    /// and `uv`.
    #[must_use]
    pub fn sample_layer(&self, layer: u32, level: u32, uv: Vec2) -> [f32; VISIBLE_VALUES] {
        let (w, h, texels) = self.level(layer, level);
        let x = uv.x * w as f32 - 0.5;
        let y = uv.y * h as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (i, j) = (x0 as i64, y0 as i64);
        let at = |i: i64, j: i64| {
            texels[self.addressing.resolve(j, h) * w as usize + self.addressing.resolve(i, w)]
        };
        let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
        let mut out = [0.0f32; VISIBLE_VALUES];
        for k in 0..VISIBLE_VALUES {
            let top = a[k] + (b[k] - a[k]) * fx;
            let bottom = c[k] + (d[k] - c[k]) * fx;
            out[k] = top + (bottom - top) * fy;
        }
        out
    }

    /// The four directions around the tangent-space view direction `v` (`v.z < 0`) and their
    /// bilinear weights in the rings' coordinate `ψ = atan(tan θ / k)` ([`visible_ring_angle`])
    /// and azimuth (the last ring repeats past it). WGSL twin: the first half of
    /// `sample_visible`, which reads these four layers.
    #[must_use]
    pub fn around(&self, v: Vec3) -> [(u32, f32); 4] {
        let d = self.directions;
        let horizontal = (v.x * v.x + v.y * v.y).sqrt();
        let psi = horizontal.atan2(-v.z * VISIBLE_POLAR_STRETCH);
        let tp = (psi / d.polar_step()).max(0.0);
        let j0 = (tp.floor() as u32).min(d.polar - 1);
        let j1 = (j0 + 1).min(d.polar - 1);
        let wj = if j1 == j0 {
            0.0
        } else {
            (tp - j0 as f32).clamp(0.0, 1.0)
        };
        let mut phi = v.y.atan2(v.x);
        if phi < 0.0 {
            phi += std::f32::consts::TAU;
        }
        let kp = phi / d.azimuth_step();
        let k0f = kp.floor();
        let wk = (kp - k0f).clamp(0.0, 1.0);
        let k0 = (k0f as u32) % d.azimuth;
        let k1 = (k0 + 1) % d.azimuth;
        [
            (d.layer(j0, k0), (1.0 - wj) * (1.0 - wk)),
            (d.layer(j0, k1), (1.0 - wj) * wk),
            (d.layer(j1, k0), wj * (1.0 - wk)),
            (d.layer(j1, k1), wj * wk),
        ]
    }

    /// What the relief shows along `v` at `uv` to a pixel of level `level` (fractional): read at
    /// `level +` [`VISIBLE_LEVEL_BIAS`] (below the base it reads the base), blended over the four
    /// directions around `v` ([`VisibleMeans::around`]) and linearly between the two levels
    /// around it, as a GPU's trilinear filter does.
    /// [`VisibleMeans::FETCHES`] fetches.
    #[must_use]
    pub fn sample(&self, v: Vec3, uv: Vec2, level: f32) -> VisibleSample {
        let level = (level + VISIBLE_LEVEL_BIAS)
            .max(self.base_level as f32)
            .min(self.top() as f32);
        let l = level.floor() as u32;
        let wl = level - l as f32;
        let mut acc = [0.0f32; VISIBLE_VALUES];
        for (layer, w) in self.around(v) {
            let mut s = self.sample_layer(layer, l, uv);
            if wl > 0.0 {
                let c = self.sample_layer(layer, l + 1, uv);
                for k in 0..VISIBLE_VALUES {
                    s[k] += (c[k] - s[k]) * wl;
                }
            }
            for k in 0..VISIBLE_VALUES {
                acc[k] += w * s[k];
            }
        }
        VisibleSample::from_values(&acc)
    }

    /// Texture instructions per [`VisibleMeans::sample`]: one in each of four directions (the
    /// level blend is the sampler's).
    pub const FETCHES: u32 = 4;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lambert_of_agreeing_normals_is_lamberts() {
        let n = Vec3::new(0.3, -0.2, 0.9).normalize();
        let s = VisibleSample {
            normal: n,
            depth: 0.5,
        };
        let l = Vec3::new(0.5, 0.1, 0.8).normalize();
        assert!((visible_lambert(&s, l) - n.dot(l)).abs() < 1e-4);
        assert!(visible_lambert(&s, -l) < 1e-4);
        assert!((normal_cdf(0.0) - 0.5).abs() < 1e-6);
        assert!((normal_cdf(1.0) - 0.841_344_7).abs() < 1e-5);
    }

    #[test]
    fn half_the_normals_away_from_the_light_are_not_negative_light() {
        // Normals spread evenly around +z (mean length 0.6), light along +x: the Lambert of
        // the mean normal is 0, but the faces leaning toward the light are lit.
        let s = VisibleSample {
            normal: Vec3::new(0.0, 0.0, 0.6),
            depth: 0.0,
        };
        let k = visible_lambert(&s, Vec3::X);
        assert!(k > 0.1 && k < 0.5, "{k}");
        // A light along the mean keeps most of the mean's Lambert.
        assert!(visible_lambert(&s, Vec3::Z) >= 0.6 - 1e-6);
    }

    #[test]
    fn a_view_along_a_baked_direction_reads_that_direction_alone() {
        // The bake lays ring j at visible_ring_angle and `around` inverts that mapping: a view
        // along a baked direction puts all its weight on the direction's own layer.
        let f = HeightField::from_fn(16, 16, |_, _| 0.5);
        let d = Directions::new(8, 6);
        let m = VisibleMeans::build(&f, 0.1, d, 2);
        // Ring 0 is the normal itself, where every azimuth is the same direction.
        for layer in d.azimuth..d.count() {
            let (j, k) = d.bins(layer);
            let theta = visible_ring_angle(j, d.polar) as f32;
            let phi = (f64::from(k) * std::f64::consts::TAU / f64::from(d.azimuth)) as f32;
            let v = Vec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                -theta.cos(),
            );
            let weight: f32 = m
                .around(v)
                .iter()
                .filter(|(l, _)| *l == layer)
                .map(|(_, w)| w)
                .sum();
            assert!(
                weight > 0.999,
                "layer {layer} (ring {j}, bin {k}): weight {weight}"
            );
        }
        // The rings crowd toward the horizon (the last within 2° of it) and thin out toward the
        // normal (the first off the normal at three times a uniform step).
        assert!(visible_ring_angle(15, 16).to_degrees() > 88.0);
        assert!(visible_ring_angle(1, 16).to_degrees() > 16.0);
    }

    #[test]
    fn a_flat_field_shows_its_normal_and_depth_from_every_direction() {
        let f = HeightField::from_fn(64, 64, |_, _| 0.25);
        let m = VisibleMeans::build(&f, 0.1, Directions::new(8, 4), 3);
        assert_eq!(m.base_level(), 3);
        assert_eq!(m.top(), 6);
        for v in [Vec3::new(0.0, 0.0, -1.0), Vec3::new(0.7, 0.3, -0.2)] {
            let s = m.sample(v, Vec2::new(0.3, 0.8), 4.5);
            assert!((s.normal - Vec3::Z).length() < 1e-5);
            assert!((s.depth - 0.25).abs() < 1e-5);
        }
        assert!(m.check_compatible(&f, 0.1).is_ok());
        assert!(m.check_compatible(&f, 0.2).is_err());
    }
}
