//! Cone maps for cone step mapping: one cone ratio per texel, conservative (Dummer 2006, made
//! safe under bilinear filtering as Bán, Valasek, Bálint, Vad, "Robust Cone Step Mapping", EGSR
//! 2024 ask) or relaxed (Policarpo & Oliveira, GPU Gems 3 ch. 18, 2007), generated through the
//! min pyramid of the cells ([`MinPyramid`]) in the spirit of Valasek & Bán, "Quick cone map
//! generation on the GPU" (EG 2022 short paper). Read by [`crate::methods::cone`]; on the GPU
//! the depth and the ratio are the two channels of one `Rg32Float` texture, read bilinearly by
//! hand from two `textureGather`s (one per channel) exactly as [`HeightField::sample`] does
//! (WGSL twin: `sample_cone` in `shaders/cone.wgsl`). One cone step counts as one fetch, as
//! Policarpo packs both in one texture that an engine reads with one filtered sample.
//!
//! ## Units and conventions
//!
//! Everything lives in **texel space** (`x = u W − 0.5`, `y = v H − 0.5`; texel `(i, j)` sits at
//! `(i, j)`) and normalised depth `d`. A cone with apex `(p, H(p))` and ratio `c` is the set
//! `{(q, e) : |q − p| ≤ c (H(p) − e), e ≤ H(p)}`: `c` is texels of horizontal distance per unit
//! of depth, independent of `depth_scale` (a ray's texel-space horizontal speed is
//! `s = |(slope.x W, slope.y H)|`). Distances are Euclidean in texel space; with wrap addressing
//! the field is periodic and every periodic image of the surface counts (the searches below run
//! over the images in rings, nearest first). Ratios are capped at [`CONE_RATIO_MAX`] and rounded
//! *down* to `f32`.
//!
//! With clamp addressing the GPU samples `H(clamp(p))`, and clamping is the projection onto the
//! domain, which is 1-Lipschitz: for any `p` and `q`, `|clamp p − clamp q| ≤ |p − q|` with the
//! same depths, so a constraint met for points of the domain is met everywhere. The generators
//! therefore only look at the domain `[0, W − 1] × [0, H − 1]`: the pyramid's half-line border
//! cells are collapsed onto the domain's edge (the same depths on a segment of the edge).
//!
//! ## Conservative cones, safe under bilinear filtering ([`ConeKind::Conservative`])
//!
//! Dummer's step at a point `p` of the ray reads the *bilinear* depth `H(p)` and the *bilinear*
//! ratio `c(p)` and treats the cone with apex `(p, H(p))` and ratio `c(p)` as empty: it is, if
//! for every surface point `q` with `H(q) < H(p)`, `c(p) ≤ |p − q| / (H(p) − H(q))`. A ratio
//! valid only at texel centres is not enough (the robust paper's point): between them the
//! interpolated ratio belongs to an apex that no texel was computed for. Bilinear interpolation
//! is a convex combination of the four corner ratios, so `c(p)` is safe if **every corner texel
//! `t`'s ratio is valid for every apex `p` of the four cells around `t`**, i.e. for
//! `p ∈ S_t = [t − 1, t + 1]²`, with apex depth `H(p)`. The stored `c_t` is a lower bound of
//! that, in two parts:
//!
//! - **Near field** `N = [t − 2, t + 2]²` (the 4 × 4 cells around `t`: convex, contains `S_t`).
//!   `H` is continuous and bilinear per cell, so on `N` it is Lipschitz with `L_N`, the largest
//!   gradient norm over those cells; the gradient of a bilinear patch
//!   `h00 + e1 x + e2 y + k x y` is `(e1 + k y, e2 + k x)`, affine, so its norm (convex) is
//!   largest at a corner of the cell. For `q ∈ N`, `H(p) − H(q) ≤ L_N |p − q|`, so the ratio
//!   `1 / L_N` is safe against all of `N`.
//! - **Far field**, `q ∉ N`: then `dist(q, S_t) ≥ 1` (the cells outside `N` are at Chebyshev
//!   distance ≥ 1 from `S_t`) and `H(p) ≤ M_t`, the deepest of the 3 × 3 texels around `t` (a
//!   bilinear patch's extremes are at its corners). A block `B` of cells whose shallowest depth
//!   is `min_B` (the pyramid's value) bounds all its points by
//!   `dist(B, S_t) / (M_t − min_B)` when `min_B < M_t`, and constrains nothing otherwise.
//! - `c_t = min(1 / L_N, far)`, the far part found by a depth-first search of the pyramid
//!   from the top: a block is pruned when `min_B ≥ M_t` or its bound is no smaller than the
//!   best ratio so far; children are visited in order of increasing bound; a level-0 cell
//!   inside `N` is skipped (the Lipschitz bound covers it), one outside gives
//!   `max(1, dist) / (M_t − min_cell)`. In practice O(N² log N): the search only opens blocks
//!   near the cone's surface. (Measured: a best-first search, a binary heap, opens fewer blocks
//!   — 49 instead of 69 per texel for the relaxed cones of the 512² rocks — but costs more
//!   than it saves once the relaxed search starts from a good ratio, below.)
//!
//! For the conservative kind there is one generator (this one, [`ConeGenerator::Exact`]); a
//! conservative map built with [`ConeGenerator::Original`] asked for is built and recorded as
//! `Exact`.
//!
//! ## Relaxed cones ([`ConeKind::Relaxed`])
//!
//! Relaxed cone stepping (Policarpo & Oliveira) steps to the boundary of a wider cone and lets
//! the ray enter the surface, provided that the step's segment holds **at most one crossing**,
//! which the binary search then finds. The relaxed cone at texel `t` has its apex at
//! `A = (t, H(t))`, as in the chapter and in the robust paper; between texel centres the
//! interpolated ratio carries no guarantee (neither the original nor the exact relaxed cones
//! are safe under bilinear filtering; the binary search resolves what the ratios get wrong).
//!
//! **What "at most one crossing" requires.** A relaxed step starts at a free point `(t, d)`,
//! `0 ≤ d < H(t)`, of the cone's axis and goes down (depth increasing) in any direction to the
//! cone's boundary. It fails exactly when the segment goes from solid back to free somewhere,
//! at an *exit point* `E` (the ray then either comes back out — a skipped hit — or crosses
//! twice more before the binary search). Work in the vertical half-plane through the axis and
//! `E`, with `x` the distance from the axis and `h(x)` the depth of the surface along it. A
//! line through `E` going down with slope `σ > 0` (depth per texel) is solid just before `E`
//! iff `h'₋(E) ≥ σ` and free just after iff `h'₊(E) > σ`; the lines that reach `E` from the
//! axis at `d ∈ [0, h(E))` have every slope in `(0, h(E) / x_E]`. So `E` is an exit of some
//! step iff the surface **descends away from the axis** there (`h'₋, h'₊ > 0`; inside a cell:
//! `∇H(E) · (E − t) > 0`), `H(E) < H(t)`, and `E` lies inside the cone. The exact relaxed ratio
//! is therefore
//!
//! `c_t = inf { ρ(E) = |E − t| / (H(t) − H(E)) : H(E) < H(t), ∇H(E) · (E − t) > 0 }`:
//!
//! the cone may hold surface only where the surface faces the cone's axis. (This is not the
//! condition "every ray ending at the apex crosses the surface at most once", i.e. "walking up
//! from the apex, a ray that has left the solid never re-enters", which is neither sufficient
//! nor necessary for the steps: a step from an axis point just above the apex that grazes over
//! a dome in front of it passes under the dome's crest and out of its back, while every ray
//! through the apex that enters the dome stays inside until it leaves through the back; and an
//! up-ray that leaves a slope rising less steeply than itself and meets it again where it
//! steepens constrains that definition, while no step, which goes down, crosses such a slope
//! twice.) The chapter's generator only looks at steps from the top of the axis (`d = 0`),
//! whose slopes are the steepest: it misses exits on back faces gentler than `h(E) / x_E`, and
//! its cones are too wide there (a test below shows one).
//!
//! **The generator** ([`ConeGenerator::Exact`]) finds a lower bound of that infimum through the
//! pyramid, conservatively:
//!
//! - *Blocks.* Besides the shallowest depth, each block keeps, for 8 sectors of direction
//!   (`[s π/4, (s + 1) π/4]`), the shallowest depth of its cells that may descend in some
//!   direction of the sector: a cell's gradients lie in the box
//!   `[min(e1, e1 + k), max(e1, e1 + k)] × [min(e2, e2 + k), max(e2, e2 + k)]`, and
//!   `max g · w > 0` over that box and a sector (an arc shorter than `π`) is positive iff it is
//!   at one of the sector's two boundary directions. A block seen from `t` under an arc of
//!   directions uses the shallowest of the sectors the arc meets, `min'_B`, and bounds its exits
//!   by `dist(B, t) / (H(t) − min'_B)`; the search is the conservative one's (rings of images,
//!   pruned, depth first, nearest first). Sectors are told apart by comparisons only (octants),
//!   exactly. The search of a texel starts from the `ρ` of the point where its left neighbour's
//!   search ended, when that point is certainly an exit of this apex too (strictly inside a
//!   cell, by margins above rounding): the true ratio is at most that, and most blocks are then
//!   pruned at once (a third faster; the result is still a lower bound of the truth, and
//!   deterministic: it depends on the row only).
//! - *Cells.* In a level-0 cell with patch `h00 + e1 x + e2 y + k x y` (local `x, y`) and `t`
//!   at local `(−a, −b)`, three functions are bilinear in `(x, y)`, so their extremes over any
//!   sub-rectangle are at its corners: the depth difference `A = H(E) − H(t)`, the radial
//!   derivative (times `r = |E − t|`) `F = (e1 + k y)(x + a) + (e2 + k x)(y + b)`, and
//!   `G = F − A = (H(t) − P(t)) + k (x + a)(y + b)`, `P(t)` the patch extrapolated to `t`. An exit
//!   needs `A < 0 < F`, hence `0 < −A < G`, so on a sub-rectangle `Q` with none of `min A ≥ 0`,
//!   `max F ≤ 0`, `max G ≤ 0`, every exit has
//!   `ρ ≥ dist(Q, t) / min(H(t) − min H, max G)`; in the four cells that have `t` as a corner,
//!   `P(t) = H(t)`, `G = k X Y` and `r ≥ √(2 X Y)` give moreover `ρ ≥ √(2 / (|k| max G))`,
//!   which stays finite as `Q` shrinks onto the apex. The cell is split in four, recursively,
//!   smallest bound first, at most [`RELAXED_REFINE_DEPTH`] times (sub-rectangles of 1/16
//!   texel), and no further where the bound is within [`RELAXED_TOLERANCE`] of the `ρ` of a
//!   corner that passes the exit test; there the bound itself is taken. Never larger than the
//!   true relaxed ratio; smaller by little (the tests hold it against dense sampling).
//!
//! **The original generator** ([`ConeGenerator::Original`], for comparison), written from the
//! chapter's description: for texel `t` and every texel `D` of a window
//! ([`ORIGINAL_WINDOW`] texels each way) shallower than `t`, the ray from the top of `t`'s column
//! `(t, 0)` through the surface point `(D, H(D))` is marched on past `D` (steps of
//! [`ORIGINAL_STEP`] texels, at most [`ORIGINAL_MAX_STEPS`]) to the first free sample `I`, where
//! it has left the surface; if `I` is shallower than `t`, the ratio is limited to put `I` on the
//! cone, `|I − t| / (H(t) − d_I)`. Ours: the window (the chapter reads every texel) and, so that
//! texels outside it cannot matter, the ratio is also capped at `ORIGINAL_WINDOW / H(t)` (the
//! cone's radius at the top stays inside the window). O(N² W²) with the window; destinations
//! are visited nearest first and skipped where even an exit right behind them could not lower
//! the ratio, which changes nothing but the time.
//!
//! ## Cost
//!
//! Bake times on the rocks (the 2k map, box-downscaled), release, this project's 2-core
//! machine: wall time with both cores (when no other build was running), and CPU time of the
//! same build on one thread (`cargo test --release -p depthrelief-bake --lib cone_map::timing
//! -- --ignored --nocapture`):
//!
//! | size | conservative | relaxed, exact | relaxed, original (window 32) |
//! | --- | --- | --- | --- |
//! | 256² | 0.09 s (0.16 s CPU) | 0.26 s (0.47 s) | 0.83 s (1.58 s) |
//! | 512² | 0.30 s (0.49 s) | 1.45 s (2.28 s) | 3.37 s (6.62 s) |
//! | 1024² | 1.14 s (2.25 s) | 5.19 s (10.5 s) | 24.7 s, another build running (24.9 s) |
//! | 2048² | 3.65 s (7.17 s) | 22.7 s (46.0 s) | 85.9 s (100 s) |
//!
//! Per doubling: ×3.2 to ×4.6 (conservative), ×4.4 to ×4.9 (relaxed: its cones, in texels,
//! double with the resolution, so its searches reach further), ×4 (original, a fixed window).
//! Median ratios (texels per unit depth) at 256² → 2048²: conservative 6.6 → 60, relaxed 33 →
//! 197; the original's stay near 52 (its window's cap, `32 / H`).
//!
//! ## Determinism
//!
//! Every texel's ratio is a pure function of the field (and of the pyramids, themselves pure),
//! computed in `f64` and rounded down to `f32`; rows are computed in parallel with rayon and
//! written by index, so the map is byte-identical whatever the thread count.

use super::pyramid::{check_field, CellAxis, CellPos, MinPyramid, PAD_DEPTH};
use super::{BakedError, Progress};
use crate::height::{Addressing, HeightField};
use rayon::prelude::*;
use std::f64::consts::FRAC_1_SQRT_2;
use std::sync::atomic::{AtomicUsize, Ordering};
use thiserror::Error;

/// The largest cone ratio stored (texels per unit of depth): a flat field's cones, and every
/// ratio the searches find no constraint for.
pub const CONE_RATIO_MAX: f32 = 1.0e6;

/// Half-width in texels of the window of destination texels the original relaxed generator
/// looks at (the chapter looks at every texel); its ratios are also capped at
/// `ORIGINAL_WINDOW / H(t)` so the window holds the whole cone.
pub const ORIGINAL_WINDOW: i32 = 32;

/// Horizontal length in texels of one step of the original generator's march past a
/// destination texel.
pub const ORIGINAL_STEP: f64 = 0.5;

/// The most steps of the original generator's march past one destination texel.
pub const ORIGINAL_MAX_STEPS: u32 = 64;

/// Times the exact relaxed generator halves a cell in each direction when it bounds the cell's
/// exits (4: sub-rectangles of 1/16 texel).
pub const RELAXED_REFINE_DEPTH: u32 = 4;

/// The exact relaxed generator stops refining a cell where its lower bound is within this
/// share of a value the infimum is known not to exceed much (a corner that passes the exit
/// test), and keeps the lower bound: at most 2 % narrower than the cone it bounds there.
pub const RELAXED_TOLERANCE: f64 = 0.02;

/// Direction sectors of the relaxed generator's block pyramid.
const SECTORS: usize = 8;

/// Rings of periodic images searched at most (wrap); beyond, the ratio is capped at the lower
/// bound of the images not searched, so it stays conservative. Only tiny tiles reach it.
const MAX_RINGS: i32 = 64;

/// Which cones a map holds.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ConeKind {
    /// Empty cones (Dummer), safe under bilinear filtering: read by `cone`.
    #[default]
    Conservative,
    /// Relaxed cones (Policarpo & Oliveira): any step inside crosses the surface at most once;
    /// read by `relaxed-cone`.
    Relaxed,
}

impl ConeKind {
    /// Stable name: `conservative` or `relaxed`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            ConeKind::Conservative => "conservative",
            ConeKind::Relaxed => "relaxed",
        }
    }

    /// The kind named `name` (case-insensitive), if any.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        [ConeKind::Conservative, ConeKind::Relaxed]
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(name))
    }
}

impl std::fmt::Display for ConeKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How a cone map is generated (see the [module documentation](self)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ConeGenerator {
    /// Ours through the pyramid: the bilinear-safe conservative cones, or the exact relaxed
    /// cones (no exit point of any step inside), both never wider than the truth.
    #[default]
    Exact,
    /// The relaxed-cone generator of the GPU Gems 3 chapter (rays from the top of the apex's
    /// column, windowed): for comparison; known to produce too wide cones. Relaxed kind only.
    Original,
}

impl ConeGenerator {
    /// Stable name: `exact` or `original`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            ConeGenerator::Exact => "exact",
            ConeGenerator::Original => "original",
        }
    }

    /// The generator named `name` (case-insensitive), if any.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        [ConeGenerator::Exact, ConeGenerator::Original]
            .into_iter()
            .find(|g| g.name().eq_ignore_ascii_case(name))
    }
}

impl std::fmt::Display for ConeGenerator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Errors assembling a cone map from stored parts ([`ConeMap::from_parts`]).
#[derive(Debug, Error, PartialEq)]
pub enum ConeMapError {
    /// The number of ratios is not `width * height` (or a dimension is zero).
    #[error("cone map: {got} ratios for a {width}x{height} field")]
    SizeMismatch {
        /// Width in texels.
        width: u32,
        /// Height in texels.
        height: u32,
        /// Ratios given.
        got: usize,
    },
    /// A ratio is negative, not finite, or above [`CONE_RATIO_MAX`].
    #[error(
        "cone map: texel ({x}, {y}) has ratio {value}, outside [0, {CONE_RATIO_MAX}] or not finite"
    )]
    BadRatio {
        /// Column of the first bad texel.
        x: u32,
        /// Row of the first bad texel.
        y: u32,
        /// Its value.
        value: f32,
    },
    /// A conservative map whose generator is recorded as the original one (which builds relaxed
    /// cones only).
    #[error("cone map: a conservative map cannot come from the original (relaxed) generator")]
    KindGenerator,
}

/// A cone map: one cone ratio per texel (texels per unit of depth), `W × H`, for the height
/// field it was built from. WGSL twin: the `.g` channel of the `Rg32Float` texture read by
/// `sample_cone` in `shaders/cone.wgsl` (`.r` is the depth).
#[derive(Clone, Debug, PartialEq)]
pub struct ConeMap {
    width: u32,
    height: u32,
    addressing: Addressing,
    height_hash: u64,
    kind: ConeKind,
    generator: ConeGenerator,
    ratios: Vec<f32>,
}

impl ConeMap {
    /// Builds the cone map of `field` (parallel over rows; the result does not depend on the
    /// thread count). A conservative map is always built by its one generator (recorded as
    /// [`ConeGenerator::Exact`]).
    #[must_use]
    pub fn build(field: &HeightField, kind: ConeKind, generator: ConeGenerator) -> Self {
        Self::build_with_progress(field, kind, generator, &|_, _| {})
    }

    /// As [`ConeMap::build`], calling `progress(rows done, rows in all)` from the worker
    /// threads.
    #[must_use]
    pub fn build_with_progress(
        field: &HeightField,
        kind: ConeKind,
        generator: ConeGenerator,
        progress: Progress<'_>,
    ) -> Self {
        let generator = match kind {
            ConeKind::Conservative => ConeGenerator::Exact,
            ConeKind::Relaxed => generator,
        };
        let w = field.width() as usize;
        let rows = field.height() as usize;
        let mut ratios = vec![0.0f32; w * rows];
        let done = AtomicUsize::new(0);
        let tick = || progress(done.fetch_add(1, Ordering::Relaxed) + 1, rows);
        match (kind, generator) {
            (ConeKind::Conservative, _) => {
                let pyramid = MinPyramid::build(field);
                let ctx = Conservative::new(field, &pyramid);
                ratios.par_chunks_mut(w).enumerate().for_each(|(j, row)| {
                    let mut stack = Vec::new();
                    for (i, out) in row.iter_mut().enumerate() {
                        *out = ctx.ratio(i as i32, j as i32, &mut stack);
                    }
                    tick();
                });
            }
            (ConeKind::Relaxed, ConeGenerator::Exact) => {
                let ctx = Relaxed::new(field);
                ratios.par_chunks_mut(w).enumerate().for_each(|(j, row)| {
                    let mut stack = Vec::new();
                    let mut hint = (f64::NAN, f64::NAN);
                    for (i, out) in row.iter_mut().enumerate() {
                        *out = ctx.ratio(field, i as i32, j as i32, &mut stack, &mut hint);
                    }
                    tick();
                });
            }
            (ConeKind::Relaxed, ConeGenerator::Original) => {
                let offsets = original_offsets();
                ratios.par_chunks_mut(w).enumerate().for_each(|(j, row)| {
                    for (i, out) in row.iter_mut().enumerate() {
                        *out = original_ratio(field, &offsets, i as i32, j as i32);
                    }
                    tick();
                });
            }
        }
        Self {
            width: field.width(),
            height: field.height(),
            addressing: field.addressing(),
            height_hash: field.content_hash(),
            kind,
            generator,
            ratios,
        }
    }

    /// A map from stored parts (for the file format): the dimensions, addressing and hash of
    /// the field it was built for, its kind and generator, and its ratios (row-major).
    ///
    /// # Errors
    /// [`ConeMapError::SizeMismatch`], [`ConeMapError::BadRatio`] (the first bad texel), or
    /// [`ConeMapError::KindGenerator`].
    pub fn from_parts(
        width: u32,
        height: u32,
        addressing: Addressing,
        height_hash: u64,
        kind: ConeKind,
        generator: ConeGenerator,
        ratios: Vec<f32>,
    ) -> Result<Self, ConeMapError> {
        if width == 0 || height == 0 || ratios.len() as u64 != u64::from(width) * u64::from(height)
        {
            return Err(ConeMapError::SizeMismatch {
                width,
                height,
                got: ratios.len(),
            });
        }
        if let Some(k) = ratios
            .iter()
            .position(|r| !r.is_finite() || *r < 0.0 || *r > CONE_RATIO_MAX)
        {
            return Err(ConeMapError::BadRatio {
                x: (k % width as usize) as u32,
                y: (k / width as usize) as u32,
                value: ratios[k],
            });
        }
        if kind == ConeKind::Conservative && generator == ConeGenerator::Original {
            return Err(ConeMapError::KindGenerator);
        }
        Ok(Self {
            width,
            height,
            addressing,
            height_hash,
            kind,
            generator,
            ratios,
        })
    }

    /// Width in texels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The addressing of the field it was built for.
    #[must_use]
    pub fn addressing(&self) -> Addressing {
        self.addressing
    }

    /// Conservative or relaxed.
    #[must_use]
    pub fn kind(&self) -> ConeKind {
        self.kind
    }

    /// The generator that built it.
    #[must_use]
    pub fn generator(&self) -> ConeGenerator {
        self.generator
    }

    /// The hash of the height field it was built from ([`HeightField::content_hash`]).
    #[must_use]
    pub fn height_hash(&self) -> u64 {
        self.height_hash
    }

    /// The ratios, row-major, row 0 first (texels per unit of depth).
    #[must_use]
    pub fn ratios(&self) -> &[f32] {
        &self.ratios
    }

    /// The ratio of texel `(i, j)`, addressed (wrapped or clamped) like the field.
    #[inline]
    #[must_use]
    pub fn ratio(&self, i: i64, j: i64) -> f32 {
        let x = self.addressing.resolve(i, self.width);
        let y = self.addressing.resolve(j, self.height);
        self.ratios[y * self.width as usize + x]
    }

    /// One fetch of the cone texture at `(u, v)`: the bilinear depth of `field` (exactly
    /// [`HeightField::sample`]) and the bilinear ratio, from the same cell and weights
    /// (`x = u W − 0.5`, `i = floor(x)`, weight `x − i`, the same `f32` formula). `field` must
    /// be the field the map was built for ([`ConeMap::check_compatible`]). WGSL twin:
    /// `sample_cone`.
    #[inline]
    #[must_use]
    pub fn sample(&self, field: &HeightField, u: f32, v: f32) -> (f32, f32) {
        let x = u * self.width as f32 - 0.5;
        let y = v * self.height as f32 - 0.5;
        let x0 = x.floor();
        let y0 = y.floor();
        let i = x0 as i64;
        let j = y0 as i64;
        let fx = x - x0;
        let fy = y - y0;
        let lerp2 = |c00: f32, c10: f32, c01: f32, c11: f32| {
            let top = c00 + (c10 - c00) * fx;
            let bottom = c01 + (c11 - c01) * fx;
            top + (bottom - top) * fy
        };
        let depth = lerp2(
            field.texel(i, j),
            field.texel(i + 1, j),
            field.texel(i, j + 1),
            field.texel(i + 1, j + 1),
        );
        let ratio = lerp2(
            self.ratio(i, j),
            self.ratio(i + 1, j),
            self.ratio(i, j + 1),
            self.ratio(i + 1, j + 1),
        );
        (depth, ratio)
    }

    /// The GPU texture's texels, row-major: `[depth, ratio]` per texel (`Rg32Float`).
    #[must_use]
    pub fn gpu_texels(&self, field: &HeightField) -> Vec<[f32; 2]> {
        field
            .depths()
            .iter()
            .zip(&self.ratios)
            .map(|(&d, &c)| [d, c])
            .collect()
    }

    /// Bytes on the GPU: 8 per texel (`Rg32Float`: depth and ratio).
    #[must_use]
    pub fn byte_size(&self) -> usize {
        self.ratios.len() * 8
    }

    /// Checks that it was built from `field` (dimensions, content hash, addressing).
    ///
    /// # Errors
    /// [`BakedError::WrongField`].
    pub fn check_compatible(&self, field: &HeightField) -> Result<(), BakedError> {
        check_field(
            "cone map",
            (self.width, self.height, self.height_hash, self.addressing),
            field,
        )
    }
}

/// `x` rounded down to `f32` and capped at [`CONE_RATIO_MAX`].
fn ratio_down(x: f64) -> f32 {
    let x = x.clamp(0.0, f64::from(CONE_RATIO_MAX));
    let y = x as f32;
    if f64::from(y) > x {
        y.next_down()
    } else {
        y
    }
}

/// An axis-aligned rectangle of texel space (of the universal cover, with wrap).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Rect {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Rect {
    /// Euclidean distance between two rectangles (0 when they meet).
    #[inline]
    fn dist(&self, o: &Rect) -> f64 {
        self.dist2(o).sqrt()
    }

    /// Its square.
    #[inline]
    fn dist2(&self, o: &Rect) -> f64 {
        let dx = (o.x0 - self.x1).max(self.x0 - o.x1).max(0.0);
        let dy = (o.y0 - self.y1).max(self.y0 - o.y1).max(0.0);
        dx * dx + dy * dy
    }

    /// Whether `o` lies inside.
    #[inline]
    fn contains(&self, o: &Rect) -> bool {
        o.x0 >= self.x0 && o.x1 <= self.x1 && o.y0 >= self.y0 && o.y1 <= self.y1
    }
}

/// The cell grid of a field, its pyramid's level sizes, and block extents in texel space.
struct Grid {
    ax: CellAxis,
    ay: CellAxis,
    w: i32,
    h: i32,
    wrap: bool,
    /// Blocks per level, finest first (a GPU mip chain's sizes, as [`MinPyramid`]).
    dims: Vec<(u32, u32)>,
}

impl Grid {
    fn new(field: &HeightField) -> Self {
        let ax = CellAxis::new(field.width(), field.addressing());
        let ay = CellAxis::new(field.height(), field.addressing());
        let (pw, ph) = (
            (ax.cells() as u32).next_power_of_two(),
            (ay.cells() as u32).next_power_of_two(),
        );
        let count = pw.max(ph).trailing_zeros() + 1;
        let dims = (0..count)
            .map(|k| ((pw >> k).max(1), (ph >> k).max(1)))
            .collect();
        Self {
            ax,
            ay,
            w: field.width() as i32,
            h: field.height() as i32,
            wrap: field.addressing() == Addressing::Wrap,
            dims,
        }
    }

    fn top(&self) -> u32 {
        self.dims.len() as u32 - 1
    }

    /// Texel-space extent of block `(bx, by)` of `level` in the periodic image whose origin is
    /// `(ox, oy)`; clamp: collapsed onto the domain. `None` for a block of padding only.
    #[inline]
    fn block_rect(&self, level: u32, bx: i32, by: i32, ox: i32, oy: i32) -> Option<Rect> {
        let (cw, ch) = (self.ax.cells(), self.ay.cells());
        let (cx0, cy0) = (bx << level, by << level);
        if cx0 >= cw || cy0 >= ch {
            return None;
        }
        let cx1 = ((bx + 1) << level).min(cw);
        let cy1 = ((by + 1) << level).min(ch);
        // As `CellAxis::extent`: wrap, cell c spans [c, c + 1] in its period; clamp, [c − 1, c]
        // with half-lines at both ends, collapsed onto the domain.
        let (x0, x1, y0, y1) = if self.wrap {
            (ox + cx0, ox + cx1, oy + cy0, oy + cy1)
        } else {
            (
                (cx0 - 1).max(0),
                (cx1 - 1).min(self.w - 1),
                (cy0 - 1).max(0),
                (cy1 - 1).min(self.h - 1),
            )
        };
        Some(Rect {
            x0: f64::from(x0),
            x1: f64::from(x1.max(x0)),
            y0: f64::from(y0),
            y1: f64::from(y1.max(y0)),
        })
    }

    /// The four corner depths `[h00, h10, h01, h11]` of cell `(cx, cy)`.
    #[inline]
    fn cell_corners(&self, field: &HeightField, cx: i32, cy: i32) -> [f64; 4] {
        let x = self.ax.corners(CellPos { cell: cx, base: 0 });
        let y = self.ay.corners(CellPos { cell: cy, base: 0 });
        let t = |i: i32, j: i32| f64::from(field.texel(i64::from(i), i64::from(j)));
        [t(x.t0, y.t0), t(x.t1, y.t0), t(x.t0, y.t1), t(x.t1, y.t1)]
    }
}

/// A block waiting on the search stack.
#[derive(Clone, Copy, Debug)]
struct Node {
    level: u32,
    bx: i32,
    by: i32,
    min: f32,
    /// The square of the block's bound `dist / (ceiling − min)`.
    bound2: f64,
}

/// The pruned depth-first search shared by the exact generators: the smallest constraint
/// `dist(B, target) / (ceiling − min_B)` over the pyramid's blocks, refined by `leaf` at level
/// 0 (`leaf(node, best)` returns the cell's constraint, `INFINITY` for none), over the periodic
/// images in rings (wrap) or the domain (clamp), depth first, nearest bound first.
/// `block_min(level, bx, by, rect, dist², best)` is the block's shallowest relevant depth
/// (anything `>= ceiling` prunes it). Lowers `best`. Squares are compared, not square roots.
#[allow(clippy::too_many_arguments)]
fn search(
    grid: &Grid,
    ceiling: f64,
    target: &Rect,
    top_min: f64,
    best: &mut f64,
    stack: &mut Vec<Node>,
    block_min: &impl Fn(u32, i32, i32, &Rect, f64, f64) -> f64,
    leaf: &mut impl FnMut(&Node, &Rect, f64) -> f64,
) {
    if ceiling <= top_min {
        return;
    }
    let top = grid.top();
    let span = f64::from(grid.w.min(grid.h));
    let mut image = |kx: i32, ky: i32, best: &mut f64| {
        let (ox, oy) = (kx * grid.w, ky * grid.h);
        let Some(rect) = grid.block_rect(top, 0, 0, ox, oy) else {
            return;
        };
        let d2 = rect.dist2(target);
        let min = block_min(top, 0, 0, &rect, d2, *best);
        if min >= ceiling {
            return;
        }
        let gap = ceiling - min;
        stack.push(Node {
            level: top,
            bx: 0,
            by: 0,
            min: min as f32,
            bound2: d2 / (gap * gap),
        });
        while let Some(n) = stack.pop() {
            if n.bound2 >= *best * *best {
                continue;
            }
            if n.level == 0 {
                let Some(rect) = grid.block_rect(0, n.bx, n.by, ox, oy) else {
                    continue;
                };
                let c = leaf(&n, &rect, *best);
                if c < *best {
                    *best = c;
                }
                continue;
            }
            let k = n.level - 1;
            let (lw, lh) = grid.dims[k as usize];
            let base = stack.len();
            for dy in 0..2 {
                for dx in 0..2 {
                    let (bx, by) = (2 * n.bx + dx, 2 * n.by + dy);
                    if bx as u32 >= lw || by as u32 >= lh {
                        continue;
                    }
                    let Some(rect) = grid.block_rect(k, bx, by, ox, oy) else {
                        continue;
                    };
                    let d2 = rect.dist2(target);
                    let min = block_min(k, bx, by, &rect, d2, *best);
                    if min >= ceiling {
                        continue;
                    }
                    let gap = ceiling - min;
                    let b2 = *best * gap;
                    if d2 >= b2 * b2 {
                        continue;
                    }
                    stack.push(Node {
                        level: k,
                        bx,
                        by,
                        min: min as f32,
                        bound2: d2 / (gap * gap),
                    });
                }
            }
            // Nearest popped first.
            stack[base..].sort_unstable_by(|a, b| b.bound2.total_cmp(&a.bound2));
        }
    };
    image(0, 0, best);
    if !grid.wrap {
        return;
    }
    for r in 1.. {
        // Every image of ring r is at least (r − 1) periods from the target.
        let lb = f64::from(r - 1) * span / (ceiling - top_min);
        if lb >= *best {
            break;
        }
        if r > MAX_RINGS {
            *best = lb;
            break;
        }
        for k in -r..=r {
            image(k, -r, best);
            image(k, r, best);
        }
        for k in (-r + 1)..r {
            image(-r, k, best);
            image(r, k, best);
        }
    }
}

/// The conservative generator's context.
struct Conservative<'a> {
    field: &'a HeightField,
    pyramid: &'a MinPyramid,
    grid: Grid,
}

impl<'a> Conservative<'a> {
    fn new(field: &'a HeightField, pyramid: &'a MinPyramid) -> Self {
        Self {
            field,
            pyramid,
            grid: Grid::new(field),
        }
    }

    /// The bilinear-safe conservative ratio of texel `(i, j)`.
    fn ratio(&self, i: i32, j: i32, stack: &mut Vec<Node>) -> f32 {
        let t = |a: i32, b: i32| f64::from(self.field.texel(i64::from(a), i64::from(b)));
        // M_t: the deepest apex of S_t.
        let mut m = f64::NEG_INFINITY;
        for b in j - 1..=j + 1 {
            for a in i - 1..=i + 1 {
                m = m.max(t(a, b));
            }
        }
        // L_N: the largest gradient norm over the 4 × 4 cells of N (at the cells' corners).
        let mut l2 = 0.0f64;
        for b in j - 2..=j + 1 {
            for a in i - 2..=i + 1 {
                let (h00, h10, h01, h11) = (t(a, b), t(a + 1, b), t(a, b + 1), t(a + 1, b + 1));
                let e1 = h10 - h00;
                let e2 = h01 - h00;
                let k = h00 - h10 - h01 + h11;
                for (gx, gy) in [(e1, e2), (e1 + k, e2), (e1, e2 + k), (e1 + k, e2 + k)] {
                    l2 = l2.max(gx * gx + gy * gy);
                }
            }
        }
        let mut best = f64::from(CONE_RATIO_MAX);
        if l2 > 0.0 {
            best = best.min(1.0 / l2.sqrt());
        }
        let (fi, fj) = (f64::from(i), f64::from(j));
        let mut s = Rect {
            x0: fi - 1.0,
            x1: fi + 1.0,
            y0: fj - 1.0,
            y1: fj + 1.0,
        };
        if !self.grid.wrap {
            let (xm, ym) = (f64::from(self.grid.w - 1), f64::from(self.grid.h - 1));
            s = Rect {
                x0: s.x0.clamp(0.0, xm),
                x1: s.x1.clamp(0.0, xm),
                y0: s.y0.clamp(0.0, ym),
                y1: s.y1.clamp(0.0, ym),
            };
        }
        let near = Rect {
            x0: fi - 2.0,
            x1: fi + 2.0,
            y0: fj - 2.0,
            y1: fj + 2.0,
        };
        let pyramid = self.pyramid;
        let top_min = f64::from(pyramid.node(pyramid.top(), 0, 0));
        search(
            &self.grid,
            m,
            &s,
            top_min,
            &mut best,
            stack,
            &|k, bx, by, _, _, _| f64::from(pyramid.node(k, bx, by)),
            &mut |n: &Node, rect: &Rect, _| {
                if near.contains(rect) {
                    f64::INFINITY
                } else {
                    rect.dist(&s).max(1.0) / (m - f64::from(n.min))
                }
            },
        );
        ratio_down(best)
    }
}

/// The 8 sector boundary directions `(cos s π/4, sin s π/4)`, exact on the axes.
const BOUNDARY_DIRS: [(f64, f64); SECTORS] = [
    (1.0, 0.0),
    (FRAC_1_SQRT_2, FRAC_1_SQRT_2),
    (0.0, 1.0),
    (-FRAC_1_SQRT_2, FRAC_1_SQRT_2),
    (-1.0, 0.0),
    (-FRAC_1_SQRT_2, -FRAC_1_SQRT_2),
    (0.0, -1.0),
    (FRAC_1_SQRT_2, -FRAC_1_SQRT_2),
];

/// The octants (`[s π/4, (s + 1) π/4]`, `s` in `0..8`) holding the direction of `(x, y) ≠ 0`:
/// `(s, s)` inside one, `(s, s + 1)` on the boundary between `s` and `s + 1` (an axis or a
/// diagonal). Comparisons only, exact.
#[inline]
fn octants(x: f64, y: f64) -> (i32, i32) {
    // Rotate by quarter turns into x > 0, y >= 0, then split at the diagonal.
    let (q, a, b) = if y >= 0.0 {
        if x > 0.0 {
            (0, x, y)
        } else {
            (2, y, -x)
        }
    } else if x < 0.0 {
        (4, -x, -y)
    } else {
        (6, -y, x)
    };
    // Now a > 0, b >= 0: angle in [0, π/2).
    if b == 0.0 {
        (q - 1, q)
    } else if b < a {
        (q, q)
    } else if b == a {
        (q, q + 1)
    } else {
        (q + 1, q + 1)
    }
}

/// The sectors (bit `s` for `[s π/4, (s + 1) π/4]`) that the directions from `(tx, ty)` to the
/// points of `r` meet; all of them when `r` holds the point.
#[inline]
fn sector_mask(r: &Rect, tx: f64, ty: f64) -> u8 {
    let (x0, x1, y0, y1) = (r.x0 - tx, r.x1 - tx, r.y0 - ty, r.y1 - ty);
    if x0 <= 0.0 && x1 >= 0.0 && y0 <= 0.0 && y1 >= 0.0 {
        return 0xff;
    }
    // The point is outside: the arc is shorter than π and contains the centre's direction;
    // its ends are at corners. Octants relative to the centre's, in [-4, 3].
    let (c, _) = octants(0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let rel = |s: i32| (s - c + 12).rem_euclid(8) - 4;
    let (mut lo, mut hi) = (0, 0);
    for (x, y) in [(x0, y0), (x1, y0), (x0, y1), (x1, y1)] {
        let (a, b) = octants(x, y);
        lo = lo.min(rel(a));
        hi = hi.max(rel(b));
    }
    let mut mask = 0u8;
    for s in lo..=hi {
        mask |= 1 << (c + s).rem_euclid(SECTORS as i32);
    }
    mask
}

/// The relaxed generator's block pyramid: per block and sector, the shallowest depth of its
/// cells that may descend along some direction of the sector ([`PAD_DEPTH`] for none).
struct SectorPyramid {
    /// Level 0, compact (it is most of the memory): per cell its shallowest corner and the
    /// sectors (bit `s`) it may descend along.
    cell_min: Vec<f32>,
    cell_sectors: Vec<u8>,
    /// Levels 1 and up (index 0 unused): per sector, then over every sector.
    levels: Vec<Vec<[f32; SECTORS + 1]>>,
}

impl SectorPyramid {
    fn build(field: &HeightField, grid: &Grid) -> Self {
        let (pw, ph) = grid.dims[0];
        let (cw, ch) = (grid.ax.cells() as usize, grid.ay.cells() as usize);
        let n0 = pw as usize * ph as usize;
        let mut cell_min = vec![PAD_DEPTH; n0];
        let mut cell_sectors = vec![0u8; n0];
        cell_min
            .par_chunks_mut(pw as usize)
            .zip(cell_sectors.par_chunks_mut(pw as usize))
            .enumerate()
            .take(ch)
            .for_each(|(cy, (mins, masks))| {
                for cx in 0..cw {
                    let [h00, h10, h01, h11] = grid.cell_corners(field, cx as i32, cy as i32);
                    let (gx_lo, gx_hi) = min_max(h10 - h00, h11 - h01);
                    let (gy_lo, gy_hi) = min_max(h01 - h00, h11 - h10);
                    let mut val = [0.0f64; SECTORS];
                    for (v, &(wx, wy)) in val.iter_mut().zip(&BOUNDARY_DIRS) {
                        *v = (gx_lo * wx).max(gx_hi * wx) + (gy_lo * wy).max(gy_hi * wy);
                    }
                    let mut mask = 0u8;
                    for s in 0..SECTORS {
                        if val[s] > 0.0 || val[(s + 1) % SECTORS] > 0.0 {
                            mask |= 1 << s;
                        }
                    }
                    mins[cx] = h00.min(h10).min(h01).min(h11) as f32;
                    masks[cx] = mask;
                }
            });
        let mut levels: Vec<Vec<[f32; SECTORS + 1]>> = vec![Vec::new()];
        for k in 1..grid.dims.len() {
            let (prev_w, prev_h) = grid.dims[k - 1];
            let (nw, nh) = grid.dims[k];
            let prev = &levels[k - 1];
            let mut next = vec![[PAD_DEPTH; SECTORS + 1]; nw as usize * nh as usize];
            next.par_chunks_mut(nw as usize)
                .enumerate()
                .for_each(|(by, row)| {
                    for (bx, out) in row.iter_mut().enumerate() {
                        for y in [2 * by, 2 * by + 1] {
                            for x in [2 * bx, 2 * bx + 1] {
                                if (x as u32) >= prev_w || (y as u32) >= prev_h {
                                    continue;
                                }
                                let c = y * prev_w as usize + x;
                                if k == 1 {
                                    let (m, mask) = (cell_min[c], cell_sectors[c]);
                                    if mask != 0 {
                                        for (s, o) in out[..SECTORS].iter_mut().enumerate() {
                                            if mask & (1 << s) != 0 {
                                                *o = o.min(m);
                                            }
                                        }
                                        out[SECTORS] = out[SECTORS].min(m);
                                    }
                                } else {
                                    for (o, &v) in out.iter_mut().zip(&prev[c]) {
                                        *o = o.min(v);
                                    }
                                }
                            }
                        }
                    }
                });
            levels.push(next);
        }
        Self {
            cell_min,
            cell_sectors,
            levels,
        }
    }

    /// The shallowest depth, over the sectors in `mask`, of block `(bx, by)` of `level`: only
    /// the cells that may descend along a direction of one of them count ([`PAD_DEPTH`] for
    /// none).
    #[inline]
    fn min_over(&self, grid: &Grid, level: u32, bx: i32, by: i32, mask: u8) -> f64 {
        let w = grid.dims[level as usize].0 as usize;
        let i = by as usize * w + bx as usize;
        if level == 0 {
            return if self.cell_sectors[i] & mask != 0 {
                f64::from(self.cell_min[i])
            } else {
                f64::from(PAD_DEPTH)
            };
        }
        let mins = &self.levels[level as usize][i];
        if mask == 0xff {
            return f64::from(mins[SECTORS]);
        }
        let mut m = f64::from(PAD_DEPTH);
        for (s, &v) in mins[..SECTORS].iter().enumerate() {
            if mask & (1 << s) != 0 {
                m = m.min(f64::from(v));
            }
        }
        m
    }
}

#[inline]
fn min_max(a: f64, b: f64) -> (f64, f64) {
    if a <= b {
        (a, b)
    } else {
        (b, a)
    }
}

/// The exact relaxed generator's context.
struct Relaxed {
    grid: Grid,
    sectors: SectorPyramid,
    /// Corner depths `[h00, h10, h01, h11]` per cell, row-major.
    cells: Vec<[f32; 4]>,
}

/// One cell's patch seen from an apex, for [`refine`]: local coordinates `(x, y)` from the
/// cell's corner `h00`, the apex at local `(−a, −b)`.
struct ApexPatch {
    h00: f64,
    e1: f64,
    e2: f64,
    k: f64,
    a: f64,
    b: f64,
    /// `H(t) − P(t)`, 0 exactly when the apex is a corner of the cell.
    g0: f64,
    corner: bool,
    apex_depth: f64,
}

impl ApexPatch {
    /// The lower bound of `ρ` over the possible exit points of `[x0, x1] × [y0, y1]` (`None`
    /// where there is none), and the smallest `ρ` of the rectangle's corners that pass the exit
    /// test (`INFINITY` for none): a value the infimum cannot be much above.
    fn eval(&self, x0: f64, x1: f64, y0: f64, y1: f64) -> Option<(f64, f64)> {
        let (mut min_h, mut max_f, mut max_g) =
            (f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        let mut upper = f64::INFINITY;
        for (x, y) in [(x0, y0), (x1, y0), (x0, y1), (x1, y1)] {
            let (xa, yb) = (x + self.a, y + self.b);
            let dh = self.h00 + self.e1 * x + self.e2 * y + self.k * x * y - self.apex_depth;
            let f = (self.e1 + self.k * y) * xa + (self.e2 + self.k * x) * yb;
            min_h = min_h.min(dh);
            max_f = max_f.max(f);
            max_g = max_g.max(self.g0 + self.k * xa * yb);
            if dh < 0.0 && f > 0.0 {
                upper = upper.min((xa * xa + yb * yb).sqrt() / -dh);
            }
        }
        if min_h >= 0.0 || max_f <= 0.0 || max_g <= 0.0 {
            return None;
        }
        let dx = (x0 + self.a).max(-(x1 + self.a)).max(0.0);
        let dy = (y0 + self.b).max(-(y1 + self.b)).max(0.0);
        let dist = (dx * dx + dy * dy).sqrt();
        let mut bound = dist / (-min_h).min(max_g);
        if self.corner && self.k != 0.0 {
            bound = bound.max((2.0 / (self.k.abs() * max_g)).sqrt());
        }
        Some((bound, upper))
    }

    /// Lowers `best` to a lower bound of `ρ` over the exit points in `[x0, x1] × [y0, y1]`,
    /// whose [`ApexPatch::eval`] is `(bound, upper)`: splits in four (two for a collapsed
    /// border cell), nearest bound first, until the bound is within [`RELAXED_TOLERANCE`] of a
    /// corner's value or [`RELAXED_REFINE_DEPTH`] is reached, and takes the bound there.
    #[allow(clippy::too_many_arguments)]
    fn refine(
        &self,
        rect: (f64, f64, f64, f64),
        bound: f64,
        upper: f64,
        depth: u32,
        best: &mut f64,
        at: &mut (f64, f64),
    ) {
        if bound >= *best {
            return;
        }
        if depth >= RELAXED_REFINE_DEPTH || upper <= bound * (1.0 + RELAXED_TOLERANCE) {
            *best = bound;
            *at = (0.5 * (rect.0 + rect.1), 0.5 * (rect.2 + rect.3));
            return;
        }
        let (x0, x1, y0, y1) = rect;
        let xm = 0.5 * (x0 + x1);
        let ym = 0.5 * (y0 + y1);
        let mut kids = [((0.0, 0.0, 0.0, 0.0), 0.0, 0.0); 4];
        let mut n = 0;
        let xs: &[(f64, f64)] = if x1 > x0 {
            &[(x0, xm), (xm, x1)]
        } else {
            &[(x0, x1)]
        };
        let ys: &[(f64, f64)] = if y1 > y0 {
            &[(y0, ym), (ym, y1)]
        } else {
            &[(y0, y1)]
        };
        for &(ya, yb) in ys {
            for &(xa, xb) in xs {
                if let Some((b, u)) = self.eval(xa, xb, ya, yb) {
                    if b < *best {
                        kids[n] = ((xa, xb, ya, yb), b, u);
                        n += 1;
                    }
                }
            }
        }
        let kids = &mut kids[..n];
        kids.sort_unstable_by(|a, b| a.1.total_cmp(&b.1));
        for &(r, b, u) in kids.iter() {
            self.refine(r, b, u, depth + 1, best, at);
        }
    }
}

impl Relaxed {
    fn new(field: &HeightField) -> Self {
        let grid = Grid::new(field);
        let sectors = SectorPyramid::build(field, &grid);
        let (cw, ch) = (grid.ax.cells(), grid.ay.cells());
        let cells = (0..ch)
            .flat_map(|cy| (0..cw).map(move |cx| (cx, cy)))
            .map(|(cx, cy)| grid.cell_corners(field, cx, cy).map(|h| h as f32))
            .collect();
        Self {
            grid,
            sectors,
            cells,
        }
    }

    /// The exact relaxed ratio (a lower bound of it) of texel `(i, j)`.
    /// The exact relaxed ratio (a lower bound of it) of texel `(i, j)`. `hint` is an exit point
    /// of a neighbouring apex (`NaN` for none): if it is one of this apex too, its `ρ` starts
    /// the search, which then opens fewer blocks (the result is still at most the true ratio);
    /// it is replaced by this apex's own.
    fn ratio(
        &self,
        field: &HeightField,
        i: i32,
        j: i32,
        stack: &mut Vec<Node>,
        hint: &mut (f64, f64),
    ) -> f32 {
        let ht = f64::from(field.texel(i64::from(i), i64::from(j)));
        let (tx, ty) = (f64::from(i), f64::from(j));
        let target = Rect {
            x0: tx,
            x1: tx,
            y0: ty,
            y1: ty,
        };
        let top = self.grid.top();
        let top_min = self.sectors.min_over(&self.grid, top, 0, 0, 0xff);
        let mut best = f64::from(CONE_RATIO_MAX);
        if let Some(r) = self.exit_ratio(hint.0, hint.1, tx, ty, ht) {
            best = best.min(r);
        }
        let grid = &self.grid;
        let sectors = &self.sectors;
        search(
            grid,
            ht,
            &target,
            top_min,
            &mut best,
            stack,
            &|k, bx, by, rect, d2, best| {
                // The shallowest over every sector first: cheap, and prunes most blocks.
                let all = sectors.min_over(grid, k, bx, by, 0xff);
                let b = best * (ht - all);
                if all >= ht || d2 >= b * b {
                    return f64::from(PAD_DEPTH);
                }
                let mask = sector_mask(rect, tx, ty);
                if mask == 0xff {
                    return all;
                }
                sectors.min_over(grid, k, bx, by, mask)
            },
            &mut |n: &Node, rect: &Rect, best: f64| self.cell(n, rect, tx, ty, ht, best, hint),
        );
        ratio_down(best)
    }

    /// The constraint of one level-0 cell (`INFINITY` for none): [`ApexPatch::refine`]; `at`
    /// gets the texel-space point it was found at (the centre of the last sub-rectangle).
    #[allow(clippy::too_many_arguments)]
    fn cell(
        &self,
        n: &Node,
        r: &Rect,
        tx: f64,
        ty: f64,
        ht: f64,
        best: f64,
        at: &mut (f64, f64),
    ) -> f64 {
        let [h00, h10, h01, h11] = self.cells
            [n.by as usize * self.grid.ax.cells() as usize + n.bx as usize]
            .map(f64::from);
        let e1 = h10 - h00;
        let e2 = h01 - h00;
        let k = h00 - h10 - h01 + h11;
        let (a, b) = (r.x0 - tx, r.y0 - ty);
        let corner = (tx == r.x0 || tx == r.x1) && (ty == r.y0 || ty == r.y1);
        let g0 = if corner {
            0.0
        } else {
            ht - (h00 - e1 * a - e2 * b + k * a * b)
        };
        let patch = ApexPatch {
            h00,
            e1,
            e2,
            k,
            a,
            b,
            g0,
            corner,
            apex_depth: ht,
        };
        let mut out = best;
        let rect = (0.0, r.x1 - r.x0, 0.0, r.y1 - r.y0);
        let mut local = (f64::NAN, f64::NAN);
        if let Some((bound, upper)) = patch.eval(rect.0, rect.1, rect.2, rect.3) {
            patch.refine(rect, bound, upper, 0, &mut out, &mut local);
        }
        if out < best {
            *at = (r.x0 + local.0, r.y0 + local.1);
            out
        } else {
            f64::INFINITY
        }
    }

    /// `ρ` of the texel-space point `(px, py)` (of any periodic image) seen from the apex
    /// `(tx, ty)` of depth `ht`, if it is certainly an exit point: strictly inside a cell,
    /// shallower than the apex and descending away from it, each by a margin above rounding.
    /// Then the relaxed ratio is at most that: a start for the search (`None` otherwise).
    fn exit_ratio(&self, px: f64, py: f64, tx: f64, ty: f64, ht: f64) -> Option<f64> {
        if !(px.is_finite() && py.is_finite()) {
            return None;
        }
        let (fx, fy) = (px.floor(), py.floor());
        let (lx, ly) = (px - fx, py - fy);
        if !(lx > 1e-6 && lx < 1.0 - 1e-6 && ly > 1e-6 && ly < 1.0 - 1e-6) {
            return None;
        }
        let (cw, ch) = (self.grid.ax.cells(), self.grid.ay.cells());
        let (cx, cy) = if self.grid.wrap {
            (
                (fx as i64).rem_euclid(i64::from(cw)),
                (fy as i64).rem_euclid(i64::from(ch)),
            )
        } else {
            // Clamp: cell c spans [c − 1, c]; only the domain's real cells.
            let (cx, cy) = (fx as i64 + 1, fy as i64 + 1);
            if cx < 1 || cx >= i64::from(cw) - 1 || cy < 1 || cy >= i64::from(ch) - 1 {
                return None;
            }
            (cx, cy)
        };
        let [h00, h10, h01, h11] =
            self.cells[cy as usize * cw as usize + cx as usize].map(f64::from);
        let e1 = h10 - h00;
        let e2 = h01 - h00;
        let k = h00 - h10 - h01 + h11;
        let (dx, dy) = (px - tx, py - ty);
        let dh = h00 + e1 * lx + e2 * ly + k * lx * ly - ht;
        let f = (e1 + k * ly) * dx + (e2 + k * lx) * dy;
        let r = (dx * dx + dy * dy).sqrt();
        (dh < -1e-9 && f > 1e-9 * r).then(|| r / -dh * (1.0 - 1e-9))
    }
}

/// Bilinear depth at texel-space `(x, y)`, `f64`, addressed like the field.
#[inline]
fn sample_texel_space(field: &HeightField, x: f64, y: f64) -> f64 {
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let (i, j) = (x0 as i64, y0 as i64);
    let t = |a: i64, b: i64| f64::from(field.texel(a, b));
    let top = t(i, j) + (t(i + 1, j) - t(i, j)) * fx;
    let bottom = t(i, j + 1) + (t(i + 1, j + 1) - t(i, j + 1)) * fx;
    top + (bottom - top) * fy
}

/// The destination offsets of the original generator's window, nearest first (ties in a fixed
/// order), with their lengths.
fn original_offsets() -> Vec<(i32, i32, f64)> {
    let r = ORIGINAL_WINDOW;
    let mut v: Vec<(i32, i32, f64)> = (-r..=r)
        .flat_map(|dj| (-r..=r).map(move |di| (di, dj)))
        .filter(|&(di, dj)| di != 0 || dj != 0)
        .map(|(di, dj)| (di, dj, f64::from(di * di + dj * dj).sqrt()))
        .collect();
    v.sort_by_key(|a| (a.0 * a.0 + a.1 * a.1, a.1, a.0));
    v
}

/// The original (GPU Gems 3) relaxed ratio of texel `(i, j)`, windowed. Destinations are
/// visited nearest first and skipped when even an exit right after them could not lower the
/// ratio (`|D − t| / (H(t) − H(D))` is a lower bound of theirs), and a march stops when its
/// next exit could not: the same ratio as visiting every destination, faster.
fn original_ratio(field: &HeightField, offsets: &[(i32, i32, f64)], i: i32, j: i32) -> f32 {
    let hs = f64::from(field.texel(i64::from(i), i64::from(j)));
    let mut best = f64::from(CONE_RATIO_MAX);
    if hs <= 0.0 {
        return ratio_down(best);
    }
    best = best.min(f64::from(ORIGINAL_WINDOW) / hs);
    let clamp = field.addressing() == Addressing::Clamp;
    let (w, h) = (field.width() as i32, field.height() as i32);
    for &(di, dj, len) in offsets {
        if len >= best * hs {
            break;
        }
        let (a, b) = (i + di, j + dj);
        if clamp && (a < 0 || a >= w || b < 0 || b >= h) {
            continue;
        }
        let hd = f64::from(field.texel(i64::from(a), i64::from(b)));
        if hd >= hs || hd <= 0.0 || len >= best * (hs - hd) {
            continue;
        }
        // The ray from (t, 0) through (D, H(D)): x(e) = t + (D − t) e / H(D).
        let (vx, vy) = (f64::from(di), f64::from(dj));
        let run = (hs - hd) * len / hd;
        let n = ((run / ORIGINAL_STEP).ceil() as u32).clamp(1, ORIGINAL_MAX_STEPS);
        let de = (hs - hd) / f64::from(n);
        for s in 1..n {
            let e = hd + de * f64::from(s);
            let f = e / hd;
            let ratio = len * f / (hs - e);
            if ratio >= best {
                break;
            }
            let q = sample_texel_space(field, f64::from(i) + vx * f, f64::from(j) + vy * f);
            if e < q {
                best = ratio;
                break;
            }
        }
    }
    ratio_down(best)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin::Builtin;

    /// A small deterministic generator (splitmix64).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    fn smooth(size: u32, seed: u64) -> HeightField {
        let mut rng = Rng(seed);
        let terms: Vec<(f64, f64, f64, f64)> = (0..6)
            .map(|_| {
                (
                    (rng.next() * 4.0).floor() + 1.0,
                    (rng.next() * 4.0).floor() + 1.0,
                    rng.next() * std::f64::consts::TAU,
                    0.05 + 0.1 * rng.next(),
                )
            })
            .collect();
        HeightField::from_fn(size, size, |u, v| {
            let s: f64 = terms
                .iter()
                .map(|&(a, b, ph, amp)| amp * (std::f64::consts::TAU * (a * u + b * v) + ph).sin())
                .sum();
            (0.5 + s).clamp(0.0, 1.0)
        })
    }

    /// Fields of every sort the tests run on: builtins, smooth random, spikes and thin walls.
    fn fields() -> Vec<(String, HeightField)> {
        let mut out = Vec::new();
        for b in [
            Builtin::Pyramids,
            Builtin::Bumps,
            Builtin::Spikes,
            Builtin::ThinWalls,
            Builtin::Terraces,
        ] {
            out.push((b.name().to_owned(), b.build(40)));
        }
        out.push(("smooth-1".into(), smooth(36, 1)));
        let s = smooth(30, 7).with_addressing(Addressing::Clamp);
        out.push(("smooth-7-clamp".into(), s));
        out.push((
            "spikes-clamp".into(),
            Builtin::Spikes.build(32).with_addressing(Addressing::Clamp),
        ));
        out
    }

    /// Dense surface samples `(x, y, H)` in texel space, `per` per texel, over one period.
    fn dense(field: &HeightField, per: u32) -> Vec<(f64, f64, f64)> {
        let (w, h) = (field.width(), field.height());
        let mut out = Vec::new();
        let clamp = field.addressing() == Addressing::Clamp;
        let (nx, ny) = if clamp {
            ((w - 1) * per + 1, (h - 1) * per + 1)
        } else {
            (w * per, h * per)
        };
        for b in 0..ny {
            for a in 0..nx {
                let x = f64::from(a) / f64::from(per);
                let y = f64::from(b) / f64::from(per);
                out.push((x, y, sample_texel_space(field, x, y)));
            }
        }
        out
    }

    /// Distance in texel space, with the nearest periodic image under wrap.
    fn tdist(field: &HeightField, px: f64, py: f64, qx: f64, qy: f64) -> f64 {
        let (mut dx, mut dy) = ((px - qx).abs(), (py - qy).abs());
        if field.addressing() == Addressing::Wrap {
            let (w, h) = (f64::from(field.width()), f64::from(field.height()));
            dx = dx.rem_euclid(w);
            dx = dx.min(w - dx);
            dy = dy.rem_euclid(h);
            dy = dy.min(h - dy);
        }
        (dx * dx + dy * dy).sqrt()
    }

    /// Per random bilinear apex `p`: the true largest empty-cone ratio (over dense samples)
    /// divided by the map's `c(p)`; below 1 is a violation.
    fn conservative_slack(field: &HeightField, map: &ConeMap, n: usize) -> Vec<f64> {
        let q = dense(field, 4);
        let mut rng = Rng(42);
        let (w, h) = (field.width() as f32, field.height() as f32);
        let mut out = Vec::new();
        for _ in 0..n {
            let (u, v) = if field.addressing() == Addressing::Clamp {
                (
                    (0.5 + rng.next() as f32 * (w - 1.0)) / w,
                    (0.5 + rng.next() as f32 * (h - 1.0)) / h,
                )
            } else {
                (rng.next() as f32, rng.next() as f32)
            };
            let (hp, c) = map.sample(field, u, v);
            let (px, py) = (f64::from(u * w - 0.5), f64::from(v * h - 0.5));
            let hp = f64::from(hp);
            let truth = q
                .iter()
                .filter(|&&(_, _, hq)| hq < hp)
                .map(|&(qx, qy, hq)| tdist(field, px, py, qx, qy) / (hp - hq))
                .fold(f64::from(CONE_RATIO_MAX), f64::min);
            out.push(truth / f64::from(c));
        }
        out
    }

    #[test]
    fn conservative_cones_are_empty_at_bilinear_apexes() {
        for (name, field) in fields() {
            let map = ConeMap::build(&field, ConeKind::Conservative, ConeGenerator::Exact);
            assert_eq!(map.generator(), ConeGenerator::Exact);
            map.check_compatible(&field).unwrap();
            let mut slack = conservative_slack(&field, &map, 300);
            slack.sort_by(f64::total_cmp);
            let (lo, med) = (slack[0], slack[slack.len() / 2]);
            println!("{name}: truth / c(p) over 300 apexes: min {lo:.3}, median {med:.3}");
            assert!(
                lo >= 1.0 - 1e-4,
                "{name}: an apex sees the surface inside its cone ({lo})"
            );
            // Wider cones are not empty: the check can fail. Ratios x 1.5 already fail
            // somewhere on most fields; the loosest (bumps) needs x 2.5.
            let bad = slack.iter().filter(|&&s| s * (1.0 - 1e-4) < 2.5).count();
            assert!(bad > 0, "{name}: ratios x 2.5 still pass");
        }
    }

    /// Brute force of the exact relaxed ratio at texel `(i, j)`: the smallest `ρ` over dense
    /// surface samples that are exits (radial derivative > 0 on the sample's own cell).
    fn brute_relaxed(field: &HeightField, i: i32, j: i32, per: u32) -> f64 {
        let ht = f64::from(field.texel(i64::from(i), i64::from(j)));
        let mut best = f64::from(CONE_RATIO_MAX);
        let (w, h) = (field.width() as i32, field.height() as i32);
        let wrap = field.addressing() == Addressing::Wrap;
        let reach = if wrap { 1 } else { 0 };
        // Sample points strictly inside cells (offset half a step) so each has one gradient.
        for ky in -reach..=reach {
            for kx in -reach..=reach {
                let (cx0, cx1) = if wrap { (0, w) } else { (0, w - 1) };
                let (cy0, cy1) = if wrap { (0, h) } else { (0, h - 1) };
                for cy in cy0..cy1 {
                    for cx in cx0..cx1 {
                        let t = |a: i32, b: i32| f64::from(field.texel(i64::from(a), i64::from(b)));
                        let (h00, h10, h01, h11) =
                            (t(cx, cy), t(cx + 1, cy), t(cx, cy + 1), t(cx + 1, cy + 1));
                        let (e1, e2, k) = (h10 - h00, h01 - h00, h00 - h10 - h01 + h11);
                        for sy in 0..per {
                            for sx in 0..per {
                                let lx = (f64::from(sx) + 0.5) / f64::from(per);
                                let ly = (f64::from(sy) + 0.5) / f64::from(per);
                                let hq = h00 + e1 * lx + e2 * ly + k * lx * ly;
                                if hq >= ht {
                                    continue;
                                }
                                let qx = f64::from(cx + kx * w) + lx - f64::from(i);
                                let qy = f64::from(cy + ky * h) + ly - f64::from(j);
                                let f = (e1 + k * ly) * qx + (e2 + k * lx) * qy;
                                if f > 0.0 {
                                    let r = (qx * qx + qy * qy).sqrt();
                                    best = best.min(r / (ht - hq));
                                }
                            }
                        }
                    }
                }
            }
        }
        best
    }

    #[test]
    fn exact_relaxed_never_exceeds_brute_force_and_is_close() {
        for (name, field) in fields() {
            let map = ConeMap::build(&field, ConeKind::Relaxed, ConeGenerator::Exact);
            let mut rng = Rng(9);
            let mut ratio_sum = 0.0;
            let mut count = 0;
            for _ in 0..60 {
                let i = (rng.next() * f64::from(field.width())) as i32;
                let j = (rng.next() * f64::from(field.height())) as i32;
                let got = f64::from(map.ratio(i64::from(i), i64::from(j)));
                let brute = brute_relaxed(&field, i, j, 8);
                assert!(
                    got <= brute * (1.0 + 1e-6),
                    "{name} ({i}, {j}): generator {got} > brute force {brute}"
                );
                if brute < f64::from(CONE_RATIO_MAX) {
                    ratio_sum += got / brute;
                    count += 1;
                }
            }
            let mean = ratio_sum / f64::from(count.max(1));
            println!("{name}: generator / brute force, mean over 60 texels: {mean:.4}");
            assert!(mean > 0.8, "{name}: mean generator / brute force {mean}");
        }
    }

    /// Whether the step segment from `(t, d)` (texel space) with direction `(wx, wy)` and
    /// horizontal speed `s` to the boundary of the cone `c` holds an exit (solid then free).
    fn segment_exits(
        field: &HeightField,
        t: (f64, f64),
        ht: f64,
        c: f64,
        d: f64,
        dir: (f64, f64),
        s: f64,
    ) -> bool {
        let step = c * (ht - d) / (s + c);
        let n = 4000;
        let mut was_solid = false;
        for k in 0..=n {
            let e = d + step * f64::from(k) / f64::from(n);
            let x = t.0 + dir.0 * s * (e - d);
            let y = t.1 + dir.1 * s * (e - d);
            let solid = e >= sample_texel_space(field, x, y);
            if was_solid && !solid {
                return true;
            }
            was_solid |= solid;
        }
        false
    }

    fn relaxed_failures(field: &HeightField, map: &ConeMap, n: usize) -> usize {
        let mut rng = Rng(5);
        let mut bad = 0;
        for _ in 0..n {
            let i = (rng.next() * f64::from(field.width())) as i32;
            let j = (rng.next() * f64::from(field.height())) as i32;
            let ht = f64::from(field.texel(i64::from(i), i64::from(j)));
            let c = f64::from(map.ratio(i64::from(i), i64::from(j)));
            if ht <= 0.0 {
                continue;
            }
            let d = ht * rng.next();
            let a = rng.next() * std::f64::consts::TAU;
            // Horizontal speeds from steep to grazing.
            let s = 0.05 * (400.0f64).powf(rng.next()) * c.min(1.0e3);
            if segment_exits(
                field,
                (f64::from(i), f64::from(j)),
                ht,
                c,
                d,
                (a.cos(), a.sin()),
                s,
            ) {
                bad += 1;
            }
        }
        bad
    }

    #[test]
    fn relaxed_steps_never_exit_the_surface() {
        for (name, field) in fields() {
            let map = ConeMap::build(&field, ConeKind::Relaxed, ConeGenerator::Exact);
            let bad = relaxed_failures(&field, &map, 400);
            let original = ConeMap::build(&field, ConeKind::Relaxed, ConeGenerator::Original);
            println!(
                "{name}: steps leaving the surface, of 400: exact cones {bad}, original cones {}",
                relaxed_failures(&field, &original, 400)
            );
            assert_eq!(
                bad, 0,
                "{name}: {bad} of 400 relaxed steps leave the surface"
            );
        }
    }

    /// A ridge with a steep front (toward −x) and a gentle back slope, on a deep floor: from a
    /// floor texel in front, the back slope's exits are missed by rays from the top of the
    /// apex's column, so the original generator's cone is wider than the exact one and a step
    /// inside it grazes in and out of the ridge.
    #[test]
    fn original_generator_is_wider_than_exact_on_a_gentle_back_slope() {
        let w = 64;
        let field = HeightField::from_fn(w, 8, |u, _| {
            let x = u * 64.0;
            if (16.0..18.0).contains(&x) {
                1.0 - (x - 16.0) * 0.3
            } else if (18.0..27.0).contains(&x) {
                0.4 + (x - 18.0) * 0.02
            } else {
                1.0
            }
        });
        let exact = ConeMap::build(&field, ConeKind::Relaxed, ConeGenerator::Exact);
        let original = ConeMap::build(&field, ConeKind::Relaxed, ConeGenerator::Original);
        assert_eq!(original.generator(), ConeGenerator::Original);
        let (i, j) = (12i64, 4i64);
        let (ce, co) = (exact.ratio(i, j), original.ratio(i, j));
        assert!(co > 1.2 * ce, "original {co}, exact {ce}");
        // A step from the axis inside the original cone leaves the ridge; none inside the
        // exact cone does.
        let t = (12.0, 4.0);
        let mut exits = (0, 0);
        for k in 1..200 {
            let d = f64::from(k) / 200.0;
            for s in [2.0, 5.0, 10.0, 20.0, 40.0, 80.0, 160.0] {
                exits.0 += usize::from(segment_exits(
                    &field,
                    t,
                    1.0,
                    f64::from(ce),
                    d,
                    (1.0, 0.0),
                    s,
                ));
                exits.1 += usize::from(segment_exits(
                    &field,
                    t,
                    1.0,
                    f64::from(co),
                    d,
                    (1.0, 0.0),
                    s,
                ));
            }
        }
        assert_eq!(exits.0, 0);
        assert!(exits.1 > 0, "no step of the original cone exits");
    }

    #[test]
    fn byte_identical_across_thread_counts() {
        let field = Builtin::Bumps.build(48);
        let clamp = smooth(40, 3).with_addressing(Addressing::Clamp);
        for f in [&field, &clamp] {
            for (kind, generator) in [
                (ConeKind::Conservative, ConeGenerator::Exact),
                (ConeKind::Relaxed, ConeGenerator::Exact),
                (ConeKind::Relaxed, ConeGenerator::Original),
            ] {
                let build = |threads: usize| {
                    rayon::ThreadPoolBuilder::new()
                        .num_threads(threads)
                        .build()
                        .unwrap()
                        .install(|| ConeMap::build(f, kind, generator))
                };
                let (a, b) = (build(1), build(4));
                let bits = |m: &ConeMap| m.ratios().iter().map(|r| r.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&a), bits(&b), "{kind} {generator}");
            }
        }
    }

    #[test]
    fn sample_is_the_height_fields_bilinear_and_progress_counts_rows() {
        let field = smooth(24, 11);
        let calls = AtomicUsize::new(0);
        let map = ConeMap::build_with_progress(
            &field,
            ConeKind::Conservative,
            ConeGenerator::Original,
            &|done, all| {
                assert!(done <= all && all == 24);
                calls.fetch_add(1, Ordering::Relaxed);
            },
        );
        assert_eq!(calls.load(Ordering::Relaxed), 24);
        assert_eq!(map.generator(), ConeGenerator::Exact);
        assert_eq!(map.byte_size(), 24 * 24 * 8);
        let mut rng = Rng(3);
        for _ in 0..1000 {
            let (u, v) = (rng.next() as f32 * 3.0 - 1.0, rng.next() as f32 * 3.0 - 1.0);
            let (d, c) = map.sample(&field, u, v);
            assert_eq!(d.to_bits(), field.sample(u, v).to_bits());
            assert!(c >= 0.0 && c.is_finite());
        }
        // At a texel centre the ratio is the texel's.
        let (_, c) = map.sample(&field, 5.5 / 24.0, 7.5 / 24.0);
        assert_eq!(c, map.ratio(5, 7));
        let other = smooth(24, 12);
        assert!(map.check_compatible(&other).is_err());
        let parts = ConeMap::from_parts(
            24,
            24,
            Addressing::Wrap,
            map.height_hash(),
            map.kind(),
            map.generator(),
            map.ratios().to_vec(),
        )
        .unwrap();
        assert_eq!(parts, map);
        assert!(matches!(
            ConeMap::from_parts(
                24,
                24,
                Addressing::Wrap,
                0,
                ConeKind::Relaxed,
                ConeGenerator::Exact,
                vec![1.0; 5]
            ),
            Err(ConeMapError::SizeMismatch { .. })
        ));
        assert!(matches!(
            ConeMap::from_parts(
                1,
                1,
                Addressing::Wrap,
                0,
                ConeKind::Relaxed,
                ConeGenerator::Exact,
                vec![f32::NAN]
            ),
            Err(ConeMapError::BadRatio { .. })
        ));
        assert_eq!(ConeKind::from_name("Relaxed"), Some(ConeKind::Relaxed));
        assert_eq!(
            ConeGenerator::from_name("original"),
            Some(ConeGenerator::Original)
        );
    }

    #[test]
    fn flat_field_has_the_largest_ratio() {
        let field = HeightField::from_depths(8, 8, vec![0.5; 64]).unwrap();
        for kind in [ConeKind::Conservative, ConeKind::Relaxed] {
            let map = ConeMap::build(&field, kind, ConeGenerator::Exact);
            assert!(map.ratios().iter().all(|&r| r == CONE_RATIO_MAX));
        }
    }
}

#[cfg(test)]
mod timing {
    use super::*;
    use crate::load::{load, Convention};
    use std::path::Path;
    use std::time::Instant;

    /// The 2k rocks (the shared copy), box-downscaled to `size`; `None` where it is absent.
    pub(crate) fn rocks(size: u32) -> Option<HeightField> {
        let candidates = [
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../../../shared/data/heightmaps/gray_rocks_disp_2k.png"),
            Path::new("/work/shared/data/heightmaps/gray_rocks_disp_2k.png").to_path_buf(),
        ];
        let path = candidates.iter().find(|p| p.exists())?;
        let full = load(path, Convention::Height).ok()?;
        Some(downscale(&full, size))
    }

    pub(crate) fn downscale(f: &HeightField, size: u32) -> HeightField {
        let k = (f.width() / size) as usize;
        if k <= 1 {
            return f.clone();
        }
        let w = f.width() as usize;
        let d = f.depths();
        let mut out = Vec::with_capacity((size * size) as usize);
        for j in 0..size as usize {
            for i in 0..size as usize {
                let mut s = 0.0f64;
                for b in 0..k {
                    for a in 0..k {
                        s += f64::from(d[(j * k + b) * w + i * k + a]);
                    }
                }
                out.push((s / (k * k) as f64) as f32);
            }
        }
        HeightField::from_depths(size, size, out).unwrap()
    }

    fn cpu_ns() -> u64 {
        std::fs::read_to_string("/proc/thread-self/schedstat")
            .ok()
            .and_then(|s| s.split_whitespace().next()?.parse().ok())
            .unwrap_or(0)
    }

    /// Bake times per size and kind (`cargo test --release -p depthrelief-bake --lib
    /// cone_map::timing -- --ignored --nocapture`).
    #[test]
    #[ignore]
    fn bake_times() {
        let sizes: Vec<u32> = std::env::var("CONE_SIZES")
            .ok()
            .map(|s| s.split(',').filter_map(|v| v.parse().ok()).collect())
            .unwrap_or_else(|| vec![256, 512, 1024, 2048]);
        for size in sizes {
            let Some(field) = rocks(size) else {
                println!("no rocks file");
                return;
            };
            for (kind, generator) in [
                (ConeKind::Conservative, ConeGenerator::Exact),
                (ConeKind::Relaxed, ConeGenerator::Exact),
                (ConeKind::Relaxed, ConeGenerator::Original),
            ] {
                let only = std::env::var("CONE_ONLY").unwrap_or_default();
                if !only.is_empty() && only != format!("{kind}-{generator}") {
                    continue;
                }
                if generator == ConeGenerator::Original
                    && size
                        > std::env::var("CONE_ORIGINAL_MAX")
                            .ok()
                            .and_then(|s| s.parse().ok())
                            .unwrap_or(1024)
                {
                    continue;
                }
                let t0 = Instant::now();
                let map = ConeMap::build(&field, kind, generator);
                let dt = t0.elapsed().as_secs_f64();
                // CPU time of the same build on one thread (others may load the machine).
                let cpu = rayon::ThreadPoolBuilder::new()
                    .num_threads(1)
                    .build()
                    .unwrap()
                    .install(|| {
                        let c0 = cpu_ns();
                        let _ = ConeMap::build(&field, kind, generator);
                        (cpu_ns() - c0) as f64 * 1e-9
                    });

                let mut r: Vec<f32> = map.ratios().to_vec();
                r.sort_by(f32::total_cmp);
                println!(
                    "{size}^2 {kind} {generator}: {dt:.2} s wall (2 threads), {cpu:.2} s cpu (1 thread); ratio p10 {:.1} median {:.1} p90 {:.1}",
                    r[r.len() / 10],
                    r[r.len() / 2],
                    r[r.len() * 9 / 10]
                );
            }
        }
    }
}
