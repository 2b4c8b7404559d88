//! The mean mip chain as the GPU reads it: every level from 1 up in one atlas, each with a
//! border of one texel holding its addressed neighbours, so one `textureGather` reads any
//! bilinear cell of any level with no fix-up (`sample_mip` in `lod.wgsl`, whose `mip_rect`
//! finds a level's block by the same rule as [`MipAtlas::rect`]).

use depthrelief_bake::baked::MeanMips;
use depthrelief_bake::HeightField;

/// The atlas of a mean mip chain: `R32Float` texels, row-major.
#[derive(Clone, Debug, PartialEq)]
pub struct MipAtlas {
    /// Width in texels (at least 1).
    pub width: u32,
    /// Height in texels (at least 1).
    pub height: u32,
    /// The texels, row-major.
    pub texels: Vec<f32>,
}

impl MipAtlas {
    /// The block of level `l >= 1` of `mips`: `(x, y, w, h)` of its first interior texel and its
    /// size. The blocks lie side by side from `x = 0` in level order, each `w + 2` wide.
    #[must_use]
    pub fn rect(mips: &MeanMips, l: u32) -> (u32, u32, u32, u32) {
        let mut x = 0;
        for k in 1..l {
            if let Some(level) = mips.level(k) {
                x += level.width() + 2;
            }
        }
        let level = mips.level(l).expect("a level of the chain");
        (x + 1, 1, level.width(), level.height())
    }

    /// The atlas of `mips` (a 1 × 1 texel of 0 for a chain with no level above 0).
    #[must_use]
    pub fn new(mips: &MeanMips) -> Self {
        let levels = mips.levels();
        if levels.is_empty() {
            return Self {
                width: 1,
                height: 1,
                texels: vec![0.0],
            };
        }
        let width: u32 = levels.iter().map(|l| l.width() + 2).sum();
        let height = levels.iter().map(|l| l.height() + 2).max().unwrap_or(1);
        let mut texels = vec![0.0f32; width as usize * height as usize];
        for (k, level) in levels.iter().enumerate() {
            let (x0, y0, w, h) = Self::rect(mips, k as u32 + 1);
            write_block(&mut texels, width, level, x0, y0, w, h);
        }
        Self {
            width,
            height,
            texels,
        }
    }
}

/// Writes `level` with its border (texel indices −1 and `w`, addressed) at interior origin
/// `(x0, y0)`.
fn write_block(
    texels: &mut [f32],
    width: u32,
    level: &HeightField,
    x0: u32,
    y0: u32,
    w: u32,
    h: u32,
) {
    for j in -1..=i64::from(h) {
        for i in -1..=i64::from(w) {
            let x = (i64::from(x0) + i) as usize;
            let y = (i64::from(y0) + j) as usize;
            texels[y * width as usize + x] = level.texel(i, j);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use depthrelief_bake::builtin::Builtin;
    use depthrelief_bake::Addressing;

    /// The atlas read as `sample_mip` reads it, bilinear from the four texels of one gather.
    fn sample(atlas: &MipAtlas, r: (u32, u32, u32, u32), u: f32, v: f32, addr: Addressing) -> f32 {
        let (rx, ry, w, h) = (r.0 as i64, r.1 as i64, r.2 as i64, r.3 as i64);
        let x = u * w as f32 - 0.5;
        let y = v * h as f32 - 0.5;
        let (x0, y0) = (x.floor(), y.floor());
        let (mut i, mut j) = (x0 as i64, y0 as i64);
        match addr {
            Addressing::Wrap => {
                i = i.rem_euclid(w);
                j = j.rem_euclid(h);
            }
            Addressing::Clamp => {
                i = i.clamp(-1, w - 1);
                j = j.clamp(-1, h - 1);
            }
        }
        let at = |a: i64, b: i64| atlas.texels[((ry + b) * atlas.width as i64 + rx + a) as usize];
        let (h00, h10, h01, h11) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
        let (fx, fy) = (x - x0, y - y0);
        let top = h00 + (h10 - h00) * fx;
        let bottom = h01 + (h11 - h01) * fx;
        top + (bottom - top) * fy
    }

    #[test]
    fn the_atlas_reads_as_the_levels_do() {
        for addr in [Addressing::Wrap, Addressing::Clamp] {
            let field = Builtin::Bumps.build(40).with_addressing(addr);
            let mips = MeanMips::build(&field);
            let atlas = MipAtlas::new(&mips);
            for l in 1..=mips.top() {
                let level = mips.level(l).unwrap();
                let r = MipAtlas::rect(&mips, l);
                for (u, v) in [(0.01, 0.02), (0.37, 0.61), (0.99, 0.995), (-0.3, 1.7)] {
                    assert_eq!(
                        sample(&atlas, r, u, v, addr),
                        level.sample(u, v),
                        "{addr:?} level {l} at {u},{v}"
                    );
                }
            }
        }
    }
}
