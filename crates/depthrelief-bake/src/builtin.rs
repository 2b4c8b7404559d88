//! Built-in procedural height fields, for tests, benchmarks and demos without an image file.
//!
//! Every field is in the depth convention (0 = reference plane, 1 = bottom), square, and
//! **tileable**: the procedural function has period 1 in `u` and in `v`, so wrap addressing
//! shows no seam. Depths are computed at texel centres `((i + 0.5) / size, (j + 0.5) / size)`.
//! Some features are sized in texels of the field being built (mortar gaps, one-texel walls,
//! spike radii), which is why [`Builtin::depth_at`] takes the size. Everything is deterministic:
//! the jitter of [`Builtin::Spikes`] comes from a fixed integer hash.

use std::f64::consts::TAU;

use crate::height::{check_dimensions, HeightError, HeightField};

/// A built-in procedural height field.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Builtin {
    /// The paper's Fig. 1: a 4 × 4 grid of square pyramids per tile, tip at depth 0 in the
    /// centre of each cell, base at depth 1 on the cell's edges:
    /// `depth = max(|2 fu - 1|, |2 fv - 1|)` for the position `(fu, fv)` in the cell.
    Pyramids,
    /// Running-bond bricks: 4 rows of 2 bricks per tile, every other row offset by half a brick;
    /// mortar gaps at depth 1, a few texels wide; brick tops at depth 0.1 with a small bevel
    /// (rising to depth 0.35 at the mortar edge).
    Bricks,
    /// Hemispherical bumps on a 4 × 4 grid: `depth = 1 - sqrt(1 - r²)` inside a disk of radius
    /// 0.45 cell (`r` the distance to the cell centre over that radius), 1 outside.
    Bumps,
    /// A grid of walls exactly one texel wide (8 walls per tile each way) at depth 0, depth 1
    /// elsewhere: the thinnest features a field can hold, where plain linear search fails.
    ThinWalls,
    /// Small sharp cones (a few texels in radius), one per cell of an 8 × 8 grid with a
    /// deterministic jitter, tip at depth 0 on a texel centre, base depth 1.
    Spikes,
    /// Terraces: a smooth periodic function (a sum of sines of integer frequencies) quantised
    /// into 6 levels of depth `0, 0.2, …, 1`, with vertical cliffs between them.
    Terraces,
}

impl Builtin {
    /// Every built-in, in a stable order.
    pub const ALL: [Builtin; 6] = [
        Builtin::Pyramids,
        Builtin::Bricks,
        Builtin::Bumps,
        Builtin::ThinWalls,
        Builtin::Spikes,
        Builtin::Terraces,
    ];

    /// Stable name used on the command line and in files (`pyramids`, `bricks`, `bumps`,
    /// `thin-walls`, `spikes`, `terraces`).
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Builtin::Pyramids => "pyramids",
            Builtin::Bricks => "bricks",
            Builtin::Bumps => "bumps",
            Builtin::ThinWalls => "thin-walls",
            Builtin::Spikes => "spikes",
            Builtin::Terraces => "terraces",
        }
    }

    /// The built-in named `name`: as [`Builtin::name`] spells it, case-insensitive, with `_`
    /// accepted for `-` and the hyphen optional (`thin-walls`, `thin_walls`, `ThinWalls`).
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        let key = |s: &str| -> String {
            s.chars()
                .filter(|c| *c != '-' && *c != '_')
                .map(|c| c.to_ascii_lowercase())
                .collect()
        };
        let wanted = key(name);
        Self::ALL.into_iter().find(|b| key(b.name()) == wanted)
    }

    /// The size (texels per side) used when none is asked for: 256.
    #[must_use]
    pub fn default_size(self) -> u32 {
        256
    }

    /// Builds the field, `size × size` texels, wrap addressing.
    ///
    /// # Panics
    /// If `size` is 0 or too large for the limits of [`check_dimensions`] (above 8192, since a
    /// square field must also fit the texel budget). Use [`Builtin::try_build`] for a size that
    /// comes from user input.
    #[must_use]
    pub fn build(self, size: u32) -> HeightField {
        HeightField::from_fn(size, size, |u, v| self.depth_at(u, v, size))
    }

    /// As [`Builtin::build`], with the size checked first.
    ///
    /// # Errors
    /// [`HeightError::Empty`] or [`HeightError::TooLarge`] (naming `builtin:<name>`) for a size
    /// outside the limits.
    pub fn try_build(self, size: u32) -> Result<HeightField, HeightError> {
        check_dimensions(&format!("builtin:{}", self.name()), size, size)?;
        Ok(self.build(size))
    }

    /// The procedural depth in `[0, 1]` at `(u, v)` for a field of `size` texels per side
    /// (features sized in texels depend on it). Periodic with period 1 in `u` and `v`; at the
    /// texel centres it gives the values [`Builtin::build`] stores.
    #[must_use]
    pub fn depth_at(self, u: f64, v: f64, size: u32) -> f64 {
        let depth = match self {
            Builtin::Pyramids => pyramids(u, v),
            Builtin::Bricks => bricks(u, v, size),
            Builtin::Bumps => bumps(u, v),
            Builtin::ThinWalls => thin_walls(u, v, size),
            Builtin::Spikes => spikes(u, v, size),
            Builtin::Terraces => terraces(u, v),
        };
        depth.clamp(0.0, 1.0)
    }
}

impl std::fmt::Display for Builtin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Fractional part in `[0, 1)` (for negative `x` too).
#[inline]
fn fract(x: f64) -> f64 {
    let f = x - x.floor();
    // `x - floor(x)` can round up to 1 for tiny negative `x`.
    if f >= 1.0 {
        0.0
    } else {
        f
    }
}

/// The texel index of coordinate `u` in a field of `size` texels, wrapped into `0..size`.
#[inline]
fn texel_index(u: f64, size: u32) -> i64 {
    let n = i64::from(size.max(1));
    ((u * n as f64).floor() as i64).rem_euclid(n)
}

/// A fixed 32-bit integer hash (the "lowbias32" finaliser), for deterministic jitter.
#[inline]
fn hash32(mut x: u32) -> u32 {
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    x = x.wrapping_mul(0x846c_a68b);
    x ^= x >> 16;
    x
}

/// A deterministic value in `[0, 1)` for cell `(i, j)` and a salt.
#[inline]
fn cell_random(i: u32, j: u32, salt: u32) -> f64 {
    let h = hash32(i.wrapping_mul(0x9e37_79b9) ^ hash32(j ^ hash32(salt)));
    f64::from(h) / 4_294_967_296.0
}

fn pyramids(u: f64, v: f64) -> f64 {
    let fu = fract(4.0 * u);
    let fv = fract(4.0 * v);
    (2.0 * fu - 1.0).abs().max((2.0 * fv - 1.0).abs())
}

fn bricks(u: f64, v: f64, size: u32) -> f64 {
    const ROWS: f64 = 4.0;
    const BRICKS_PER_ROW: f64 = 2.0;
    const TOP: f64 = 0.1;
    const BEVEL_DEPTH: f64 = 0.25;
    let n = f64::from(size.max(1));
    // Mortar: an even number of texels (so texel centres never fall on its edge), 4 at 256.
    let mortar = 2.0 * f64::from((size / 128).max(1)) / n;
    let bevel = mortar;

    let row_f = ROWS * v;
    let row = (row_f.floor() as i64).rem_euclid(ROWS as i64);
    let ly = fract(row_f);
    let offset = if row % 2 == 1 { 0.5 } else { 0.0 };
    let lx = fract(BRICKS_PER_ROW * u + offset);
    // Distance (uv) to the nearest brick edge.
    let dy = ly.min(1.0 - ly) / ROWS;
    let dx = lx.min(1.0 - lx) / BRICKS_PER_ROW;
    let edge = dx.min(dy);
    // A point exactly on the mortar's edge (possible when `size` is not a multiple of 8) is
    // brick: the small margin keeps rounding from deciding it differently in another tile.
    if edge < 0.5 * mortar - 1e-9 / n {
        return 1.0;
    }
    let t = (edge - 0.5 * mortar) / bevel;
    if t < 1.0 {
        TOP + BEVEL_DEPTH * (1.0 - t)
    } else {
        TOP
    }
}

fn bumps(u: f64, v: f64) -> f64 {
    const CELLS: f64 = 4.0;
    const RADIUS: f64 = 0.45;
    let fu = fract(CELLS * u) - 0.5;
    let fv = fract(CELLS * v) - 0.5;
    let r2 = (fu * fu + fv * fv) / (RADIUS * RADIUS);
    if r2 < 1.0 {
        1.0 - (1.0 - r2).sqrt()
    } else {
        1.0
    }
}

/// Whether texel `i` of `size` holds one of the 8 walls: `8 i mod size < 8` picks exactly 8
/// isolated texels per tile for any `size > 16` (`i = k size / 8` when 8 divides `size`).
fn is_wall(i: i64, size: u32) -> bool {
    const WALLS: i64 = 8;
    (i * WALLS).rem_euclid(i64::from(size.max(1))) < WALLS
}

fn thin_walls(u: f64, v: f64, size: u32) -> f64 {
    let i = texel_index(u, size);
    let j = texel_index(v, size);
    if is_wall(i, size) || is_wall(j, size) {
        0.0
    } else {
        1.0
    }
}

fn spikes(u: f64, v: f64, size: u32) -> f64 {
    const CELLS: i64 = 8;
    const JITTER: f64 = 0.25; // of a cell, each way
    let n = f64::from(size.max(1));
    // Radius: 4 texels at 256, at least 2.
    let radius = f64::from((size / 64).max(2)) / n;
    let cell = 1.0 / CELLS as f64;
    let ci = (u * CELLS as f64).floor() as i64;
    let cj = (v * CELLS as f64).floor() as i64;
    let mut best = 1.0f64;
    for dj in -1..=1 {
        for di in -1..=1 {
            let (i, j) = (ci + di, cj + dj);
            let (wi, wj) = (i.rem_euclid(CELLS) as u32, j.rem_euclid(CELLS) as u32);
            let jx = (cell_random(wi, wj, 1) * 2.0 - 1.0) * JITTER;
            let jy = (cell_random(wi, wj, 2) * 2.0 - 1.0) * JITTER;
            // Tip snapped to a texel centre of the tile, then moved to cell (i, j)'s tile copy.
            let tile_u = (wi as f64 + 0.5 + jx) * cell;
            let tile_v = (wj as f64 + 0.5 + jy) * cell;
            let tip_u = ((tile_u * n).floor() + 0.5) / n + (i - i64::from(wi)) as f64 * cell;
            let tip_v = ((tile_v * n).floor() + 0.5) / n + (j - i64::from(wj)) as f64 * cell;
            let r = ((u - tip_u).powi(2) + (v - tip_v).powi(2)).sqrt() / radius;
            best = best.min(r);
        }
    }
    best
}

fn terraces(u: f64, v: f64) -> f64 {
    const LEVELS: f64 = 6.0;
    // Integer frequencies keep the function periodic with period 1.
    let s = (TAU * u).sin()
        + (TAU * v).sin()
        + 0.5 * (TAU * (2.0 * u + v)).sin()
        + 0.5 * (TAU * (u - 3.0 * v) + 0.7).cos();
    let amplitude = 3.0;
    let f = ((s + amplitude) / (2.0 * amplitude)).clamp(0.0, 1.0);
    let level = (f * LEVELS).floor().min(LEVELS - 1.0);
    level / (LEVELS - 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SIZES: [u32; 6] = [1, 3, 17, 64, 100, 256];

    #[test]
    fn names_round_trip() {
        for b in Builtin::ALL {
            assert_eq!(Builtin::from_name(b.name()), Some(b));
            assert_eq!(Builtin::from_name(&b.name().to_uppercase()), Some(b));
            assert_eq!(b.to_string(), b.name());
            assert_eq!(b.default_size(), 256);
        }
        assert_eq!(Builtin::from_name("thin_walls"), Some(Builtin::ThinWalls));
        assert_eq!(Builtin::from_name("ThinWalls"), Some(Builtin::ThinWalls));
        assert_eq!(Builtin::from_name("cubes"), None);
        assert_eq!(Builtin::from_name(""), None);
    }

    #[test]
    fn values_in_range_any_size() {
        for b in Builtin::ALL {
            for size in SIZES {
                let f = b.build(size);
                assert_eq!((f.width(), f.height()), (size, size));
                let (lo, hi) = f.depth_range();
                assert!(
                    (0.0..=1.0).contains(&lo) && (0.0..=1.0).contains(&hi),
                    "{b} {size}"
                );
            }
        }
    }

    #[test]
    fn build_matches_depth_at_and_is_deterministic() {
        for b in Builtin::ALL {
            let size = 64;
            let f = b.build(size);
            assert_eq!(f, b.build(size));
            for j in 0..size {
                for i in 0..size {
                    let u = (f64::from(i) + 0.5) / f64::from(size);
                    let v = (f64::from(j) + 0.5) / f64::from(size);
                    let want = b.depth_at(u, v, size) as f32;
                    assert_eq!(f.texel(i64::from(i), i64::from(j)), want, "{b} ({i}, {j})");
                }
            }
        }
    }

    #[test]
    fn every_builtin_is_periodic() {
        for b in Builtin::ALL {
            for size in [17u32, 64, 256] {
                let f = b.build(size);
                let n = f64::from(size);
                for j in 0..size {
                    for i in 0..size {
                        let u = (f64::from(i) + 0.5) / n;
                        let v = (f64::from(j) + 0.5) / n;
                        let here = f.texel(i64::from(i), i64::from(j));
                        for (du, dv) in [(1.0, 0.0), (0.0, 1.0), (-1.0, 0.0), (2.0, -1.0)] {
                            let there = b.depth_at(u + du, v + dv, size) as f32;
                            assert!(
                                (here - there).abs() < 1e-5,
                                "{b} size {size} texel ({i}, {j}) shift ({du}, {dv}): {here} vs {there}"
                            );
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn no_seam_at_the_tile_edge() {
        // The jump across the wrap (last column to first, last row to first) is no larger than
        // the largest jump between neighbours inside the tile.
        for b in Builtin::ALL {
            let size = 256i64;
            let f = b.build(256);
            let mut inner = 0.0f32;
            let mut seam = 0.0f32;
            for j in 0..size {
                for i in 0..size {
                    let h = f.texel(i, j);
                    let dx = (f.texel(i + 1, j) - h).abs();
                    let dy = (f.texel(i, j + 1) - h).abs();
                    if i + 1 < size {
                        inner = inner.max(dx);
                    } else {
                        seam = seam.max(dx);
                    }
                    if j + 1 < size {
                        inner = inner.max(dy);
                    } else {
                        seam = seam.max(dy);
                    }
                }
            }
            assert!(seam <= inner, "{b}: seam {seam} > inner {inner}");
        }
    }

    #[test]
    fn pyramids_tip_and_base() {
        // The continuous function: tip 0 at cell centres, base 1 on the cell edges.
        let b = Builtin::Pyramids;
        assert!(b.depth_at(0.125, 0.125, 256).abs() < 1e-12);
        assert!(b.depth_at(0.375, 0.875, 256).abs() < 1e-12);
        assert!((b.depth_at(0.25, 0.1, 256) - 1.0).abs() < 1e-12);
        assert!((b.depth_at(0.2, 0.0, 256) - 1.0).abs() < 1e-12);
        assert!((b.depth_at(0.125 + 0.0625, 0.125, 256) - 0.5).abs() < 1e-12);
        // Sampled at texel centres: 64 texels per cell, so the extremes are 1/64 and 63/64.
        let f = b.build(256);
        let (lo, hi) = f.depth_range();
        assert!((lo - 1.0 / 64.0).abs() < 1e-6, "{lo}");
        assert!((hi - 63.0 / 64.0).abs() < 1e-6, "{hi}");
        // Texels 31 and 32 of each cell are the four tip texels; 0 and 63 are on the base.
        assert!((f.texel(31, 32) - 1.0 / 64.0).abs() < 1e-6);
        assert!((f.texel(64 + 32, 128 + 31) - 1.0 / 64.0).abs() < 1e-6);
        assert!((f.texel(0, 40) - 63.0 / 64.0).abs() < 1e-6);
        assert!((f.texel(127, 127) - 63.0 / 64.0).abs() < 1e-6);
        // Symmetric within a cell.
        for j in 0..64 {
            for i in 0..64 {
                assert_eq!(f.texel(i, j), f.texel(63 - i, j));
                assert_eq!(f.texel(i, j), f.texel(j, i));
            }
        }
    }

    #[test]
    fn thin_walls_are_exactly_one_texel_wide() {
        for size in [64u32, 100, 256, 257] {
            let f = Builtin::ThinWalls.build(size);
            let s = i64::from(size);
            // Columns: a wall column is 0 all the way down; count them and check isolation.
            let column_is_wall = |i: i64| -> bool { (0..s).all(|j| f.texel(i, j) == 0.0) };
            let walls: Vec<i64> = (0..s).filter(|&i| column_is_wall(i)).collect();
            assert_eq!(walls.len(), 8, "size {size}: {walls:?}");
            for &i in &walls {
                assert!(
                    !column_is_wall(i - 1) && !column_is_wall(i + 1),
                    "size {size} col {i}"
                );
            }
            let row_is_wall = |j: i64| -> bool { (0..s).all(|i| f.texel(i, j) == 0.0) };
            let rows: Vec<i64> = (0..s).filter(|&j| row_is_wall(j)).collect();
            assert_eq!(rows, walls, "size {size}");
            // Everything off the walls is at depth 1, only 0 and 1 occur.
            for j in 0..s {
                for i in 0..s {
                    let want = if walls.contains(&i) || walls.contains(&j) {
                        0.0
                    } else {
                        1.0
                    };
                    assert_eq!(f.texel(i, j), want);
                }
            }
        }
        // At 256: walls on every 32nd texel, starting at 0.
        let f = Builtin::ThinWalls.build(256);
        assert_eq!(f.texel(0, 5), 0.0);
        assert_eq!(f.texel(32, 5), 0.0);
        assert_eq!(f.texel(33, 5), 1.0);
        assert_eq!(f.texel(31, 5), 1.0);
    }

    #[test]
    fn bricks_have_mortar_tops_and_offset_rows() {
        let f = Builtin::Bricks.build(256);
        // Mortar is 4 texels wide at 256: two texels each side of a boundary.
        // Row 0 (texel rows 0..64): brick boundary at u = 0 and 0.5 (texel 128).
        for i in [126, 127, 128, 129] {
            assert_eq!(f.texel(i, 32), 1.0, "mortar at ({i}, 32)");
        }
        assert!(f.texel(125, 32) < 1.0);
        assert!(f.texel(130, 32) < 1.0);
        // Row 1 (texel rows 64..128) is offset by half a brick: boundary at u = 0.25 (texel 64).
        assert_eq!(f.texel(64, 96), 1.0);
        assert!((f.texel(128, 96) - 0.1).abs() < 1e-6);
        // Horizontal mortar between rows 0 and 1.
        assert_eq!(f.texel(40, 63), 1.0);
        assert_eq!(f.texel(40, 64), 1.0);
        // Brick top and bevel.
        assert!((f.texel(64, 32) - 0.1).abs() < 1e-6);
        let bevel = f.texel(130, 32);
        assert!(bevel > 0.1 && bevel <= 0.35 + 1e-6, "{bevel}");
        let (lo, hi) = f.depth_range();
        assert!((lo - 0.1).abs() < 1e-6 && hi == 1.0);
    }

    #[test]
    fn bumps_shape() {
        let b = Builtin::Bumps;
        assert!(b.depth_at(0.125, 0.125, 256).abs() < 1e-12);
        assert_eq!(b.depth_at(0.0, 0.0, 256), 1.0);
        // At half the radius: 1 - sqrt(1 - 1/4).
        let half = 0.125 + 0.5 * 0.45 * 0.25;
        assert!((b.depth_at(half, 0.125, 256) - (1.0 - 0.75f64.sqrt())).abs() < 1e-12);
    }

    #[test]
    fn spikes_have_tips_and_flat_base() {
        let f = Builtin::Spikes.build(256);
        let zeros = f.depths().iter().filter(|&&d| d == 0.0).count();
        assert_eq!(zeros, 64, "one tip texel per cell");
        let ones = f.depths().iter().filter(|&&d| d == 1.0).count();
        assert!(ones as f64 > 0.9 * 256.0 * 256.0, "mostly base: {ones}");
    }

    #[test]
    fn terraces_have_six_levels() {
        let f = Builtin::Terraces.build(256);
        let mut levels: Vec<u32> = f
            .depths()
            .iter()
            .map(|&d| {
                let l = d * 5.0;
                assert!((l - l.round()).abs() < 1e-5, "{d}");
                l.round() as u32
            })
            .collect();
        levels.sort_unstable();
        levels.dedup();
        assert_eq!(levels, vec![0, 1, 2, 3, 4, 5]);
    }

    #[test]
    fn try_build_checks_the_size() {
        assert!(matches!(
            Builtin::Pyramids.try_build(0),
            Err(HeightError::Empty { .. })
        ));
        assert!(matches!(
            Builtin::Pyramids.try_build(16384),
            Err(HeightError::TooLarge { .. })
        ));
        assert_eq!(
            Builtin::Bumps.try_build(8).expect("small"),
            Builtin::Bumps.build(8)
        );
    }
}
