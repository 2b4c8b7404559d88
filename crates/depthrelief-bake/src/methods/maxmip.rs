//! Maximum-mipmap tracing (Tevs, Ihrke, Seidel, I3D 2008; in the depth convention a *min*
//! pyramid, [`crate::baked::MinPyramid`]), `docs/method.md` §8. WGSL twin: `shaders/maxmip.wgsl`,
//! `trace_maxmip`.
//!
//! The ray walks the pyramid: at a block of level `k >= 1` it fetches the block's shallowest
//! depth `m` (one fetch); if the ray leaves the block still shallower than `m` the whole block is
//! skipped and the walk goes up a level, otherwise the ray is advanced to depth `m` (it cannot
//! hit anything in the block before) and the walk goes down. At level 0, instead of the cell's
//! minimum, it reads the cell's four corner texels (one fetch: one `textureGather` in the WGSL) and solves the
//! bilinear patch along the segment exactly ([`solve_cell`]): the hit is the exact
//! intersector's, in `f32`. Every iteration is one fetch.
//!
//! - **Climbing** ([`climb_level`]): after leaving a block, the walk resumes at the coarsest
//!   level whose block the ray has newly entered (Tevs et al.'s "go up to the level of the
//!   boundary crossed"), not one level up: crossing a cell border that is also a 16-cell
//!   border resumes at level 4.
//! - **Start level** ([`maxmip_start_level`]): the level whose blocks are about as wide as the
//!   ray's whole footprint (`ceil(log2(max(|sx|, |sy|)))`, `sx`, `sy` its texel-space slope),
//!   so a ray seen from above starts at its own cell and a grazing one high in the pyramid.
//! - **Iteration cap** (`max_iterations`): when reached, the trace returns the depth it had
//!   reached, a point known to be in free space in front of the true hit, never past it.
//! - A vertical ray (`sx = sy = 0`) stays in one cell: one fetch.
//! - Cell boundaries reached within [`crate::baked::pyramid::CELL_SNAP`] (1/256 texel) count as
//!   crossed, so `f32` rounding never stalls the walk; the leaf solve then extrapolates its
//!   patch by at most that much.

use super::common::Trace;
use super::MethodError;
use crate::baked::pyramid::{CellAxis, CellPos, CELL_FAR};
use crate::baked::MinPyramid;
use crate::height::HeightField;
use crate::ray::ViewRay;

/// Parameters of maximum-mipmap tracing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MaxMipParams {
    /// The most iterations (fetches) per ray; when reached, the trace stops where it is.
    pub max_iterations: u32,
}

impl Default for MaxMipParams {
    /// 4096 iterations. A ray grazing a field whose features reach the reference plane (the
    /// built-in pyramids and spikes at 88°) must descend to the leaf cells around every tip it
    /// passes, and one skimming a flat ridge reads every cell of it: up to 1 196 fetches on the
    /// pyramids at 88° (`tests/stability.rs`). The tests check that no ray of the acceptance
    /// and stability views reaches the cap.
    fn default() -> Self {
        Self {
            max_iterations: 4096,
        }
    }
}

impl MaxMipParams {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`MethodError::Invalid`] for 0 or more than 65536 iterations.
    pub fn validate(&self) -> Result<(), MethodError> {
        check_max_iterations("maxmip", self.max_iterations)
    }
}

/// The iteration cap of a pyramid walk (`maxmip`, `depthmap-exact`): 1 to 65536.
pub(crate) fn check_max_iterations(method: &str, n: u32) -> Result<(), MethodError> {
    if n == 0 || n > 65536 {
        return Err(MethodError::Invalid(format!(
            "{method} max_iterations {n} (1..=65536)"
        )));
    }
    Ok(())
}

/// The relief depth of a ray bent by `bend` at parameter `s`: `s − bend s²` (`bend` 0: the
/// flat ray, whose parameter is its depth; see [`crate::curved::ShellRay`]). WGSL twin:
/// `bent_depth`.
#[inline]
#[must_use]
pub fn bent_depth(s: f32, bend: f32) -> f32 {
    s - bend * s * s
}

/// The first parameter at or after which a ray bent by `bend`, now at `s`, is at least `m`
/// deep: `m` itself for the flat ray; for a bent one the smaller root of `s − bend s² = m`
/// (`2m / (1 + √(1 − 4 bend m))`, exactly `m` at `bend` 0), or [`CELL_FAR`] where the ray
/// never gets that deep (a convex ray's peak `1 / (4 bend)` above `m`) or is already past its
/// deep stretch (beyond the larger root, on its way back up). The walk skips a block whose
/// shallowest depth the ray does not reach before leaving it. WGSL twin: `reach_depth`.
#[inline]
#[must_use]
pub fn reach_depth(m: f32, s: f32, bend: f32) -> f32 {
    if bend == 0.0 {
        return m;
    }
    let disc = 1.0 - 4.0 * bend * m;
    if disc < 0.0 {
        return CELL_FAR;
    }
    let root = disc.sqrt();
    if bend > 0.0 && 2.0 * bend * s > 1.0 + root {
        return CELL_FAR;
    }
    2.0 * m / (1.0 + root)
}

/// The smallest parameter in `[s, s + t_max]` where the ray meets the bilinear patch with
/// corners `h = [h00, h10, h01, h11]`, the ray being at local `(lx, ly)` at parameter `s` and
/// moving `(qx, qy)` cells per unit of it, its depth [`bent_depth`]`(s + t, bend)`; negative
/// when it does not. `f(t) = H(p(s + t)) − bent_depth(s + t)` is the quadratic `a t² + b t + c`
/// (the bend adds `bend` to `a` and `2 bend s` to `b`), solved the stable way; for the flat ray
/// (`bend` 0) the parameter is the depth. WGSL twin: `solve_cell`.
#[inline]
#[must_use]
#[allow(clippy::too_many_arguments)]
pub fn solve_cell(
    h: [f32; 4],
    lx: f32,
    ly: f32,
    qx: f32,
    qy: f32,
    s: f32,
    t_max: f32,
    bend: f32,
) -> f32 {
    let [h00, h10, h01, h11] = h;
    let d = s;
    let e1 = h10 - h00;
    let e2 = h01 - h00;
    let k = h00 - h10 - h01 + h11;
    let a = k * qx * qy + bend;
    let b = e1 * qx + e2 * qy + k * (lx * qy + qx * ly) - (1.0 - 2.0 * bend * s);
    let c = h00 + e1 * lx + e2 * ly + k * lx * ly - bent_depth(s, bend);
    if c <= 0.0 {
        return d;
    }
    let mut best = f32::INFINITY;
    let mut consider = |r: f32| {
        if r >= 0.0 && r <= t_max && r < best {
            best = r;
        }
    };
    if a.abs() <= 1.0e-6 * b.abs().max(c.abs()) {
        if b != 0.0 {
            consider(-c / b);
        }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            let sign = if b >= 0.0 { 1.0 } else { -1.0 };
            let q = -0.5 * (b + sign * disc.sqrt());
            consider(q / a);
            if q != 0.0 {
                consider(c / q);
            }
        }
    }
    if best <= t_max {
        return d + best;
    }
    // Rounding put the crossing a hair past the segment's end: the end is inside.
    if (a * t_max + b) * t_max + c <= 0.0 {
        return d + t_max;
    }
    -1.0
}

/// The level a ray starts its walk at: the smallest `k <= top` with `2^k >= footprint`, the
/// footprint `max(|sx|, |sy|)` texels over the full depth (found by doubling, so CPU and GPU agree
/// without a `log2`). WGSL twin: `maxmip_start_level`.
#[inline]
#[must_use]
pub fn maxmip_start_level(sx: f32, sy: f32, top: u32) -> u32 {
    let footprint = sx.abs().max(sy.abs());
    let mut level = 0u32;
    while level < top && ((1u32 << level) as f32) < footprint {
        level += 1;
    }
    level
}

/// The level to resume at after the ray moved from cell `left` to cell `entered` along one axis:
/// the coarsest level at which their blocks differ (the highest bit in which the cell indices
/// differ; `top` when the period changed), 0 when it did not move along the axis. The block
/// one level up is the one the walk came down from, so nothing coarser is new. WGSL twin:
/// `climb_level`.
#[inline]
#[must_use]
pub fn climb_level(left: CellPos, entered: CellPos, top: u32) -> u32 {
    if left.base != entered.base {
        return top;
    }
    let diff = (left.cell ^ entered.cell) as u32;
    if diff == 0 {
        return 0;
    }
    (31 - diff.leading_zeros()).min(top)
}

/// The texel-space depth at which a ray at `x0 + sx d` leaves `[lo, hi]` ([`CELL_FAR`] when it
/// does not move along the axis). WGSL twin: `axis_exit`.
#[inline]
#[must_use]
pub fn axis_exit(x0: f32, sx: f32, lo: f32, hi: f32) -> f32 {
    if sx > 0.0 {
        (hi - x0) / sx
    } else if sx < 0.0 {
        (lo - x0) / sx
    } else {
        CELL_FAR
    }
}

/// The four corner texels of the cell at `(px, py)` (one fetch: the WGSL reads them with one
/// `gather_corners`, the texels of [`HeightField::corners`]): `[h00, h10, h01, h11]` and the
/// ray's local position and rate in it. WGSL twin: `fetch_cell`.
#[inline]
#[must_use]
#[allow(clippy::too_many_arguments)]
pub fn fetch_cell(
    field: &HeightField,
    ax: CellAxis,
    ay: CellAxis,
    px: CellPos,
    py: CellPos,
    x: f32,
    y: f32,
    sx: f32,
    sy: f32,
) -> ([f32; 4], f32, f32, f32, f32) {
    let cx = ax.corners(px);
    let cy = ay.corners(py);
    let t = |i: i32, j: i32| field.texel(i64::from(i), i64::from(j));
    let h = [
        t(cx.t0, cy.t0),
        t(cx.t1, cy.t0),
        t(cx.t0, cy.t1),
        t(cx.t1, cy.t1),
    ];
    let (lx, qx) = cx.origin.map_or((0.0, 0.0), |o| (x - o, sx));
    let (ly, qy) = cy.origin.map_or((0.0, 0.0), |o| (y - o, sy));
    (h, lx, ly, qx, qy)
}

/// Maximum-mipmap tracing of one ray. `height_fetches` counts the leaf cells read (four texels,
/// one `textureGather` each), `depthmap_fetches` the pyramid blocks read (the baked data's fetches).
#[must_use]
pub fn trace_maxmip(
    field: &HeightField,
    pyramid: &MinPyramid,
    ray: &ViewRay,
    params: MaxMipParams,
) -> Trace {
    let sx = ray.slope.x * field.width() as f32;
    let sy = ray.slope.y * field.height() as f32;
    let level = maxmip_start_level(sx, sy, pyramid.top());
    trace_maxmip_from(field, pyramid, ray, 0.0, level, params)
}

/// How the walk resumes after the ray leaves a block (or a leaf cell) without a hit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Climb {
    /// Tevs et al.: the coarsest level whose block the ray has newly entered
    /// ([`climb_level`]). `maxmip`'s rule.
    #[default]
    Coarsest,
    /// One level up from the block left, and only when that block had room to spare (its
    /// shallowest depth at least as far below the ray's exit as the ray travelled through it);
    /// otherwise the same level. Never above [`climb_level`]. Near the surface the coarse blocks
    /// the first rule climbs to hold the surface and are descended again at once; this rule
    /// stays low there and climbs where the ray has room. `depthmap-exact`'s rule.
    Roomy,
}

impl Climb {
    /// The code in the WGSL (`CLIMB_COARSEST` 0, `CLIMB_ROOMY` 1).
    #[must_use]
    pub fn code(self) -> u32 {
        match self {
            Climb::Coarsest => 0,
            Climb::Roomy => 1,
        }
    }
}

/// The level to resume at under `rule` after leaving a block of level `left_level`: `coarsest`
/// is [`climb_level`]'s answer, `roomy` whether the block's shallowest depth `m` was at least as
/// far below the ray's exit `d_exit` as the ray travelled through it (`m − d_exit >= d_exit −
/// d`). WGSL twin: `resume_level`.
#[inline]
#[must_use]
pub fn resume_level(rule: Climb, coarsest: u32, left_level: u32, roomy: bool) -> u32 {
    match rule {
        Climb::Coarsest => coarsest,
        Climb::Roomy => coarsest.min(left_level + u32::from(roomy)),
    }
}

/// As [`trace_maxmip`], from depth `d_start`, which the caller knows to be in front of the first
/// hit (the segment `[0, d_start]` free), starting the walk at `start_level` (clamped to the
/// top), with Tevs et al.'s climbing. WGSL twin: `trace_maxmip_from`.
#[must_use]
pub fn trace_maxmip_from(
    field: &HeightField,
    pyramid: &MinPyramid,
    ray: &ViewRay,
    d_start: f32,
    start_level: u32,
    params: MaxMipParams,
) -> Trace {
    walk_pyramid(
        field,
        pyramid,
        ray,
        0.0,
        (d_start, 1.0),
        start_level,
        Climb::Coarsest,
        params.max_iterations,
    )
}

/// The pyramid walk of [`trace_maxmip_from`] over the depths `span = (d_start, d_limit)`
/// (`d_limit <= 1`; a view ray's is 1, a shadow ray's the depth just in front of the hit it
/// tests) with the climbing rule `climb`: the first hit in the span, or `d_limit` when there is
/// none; at most `max_iterations` fetches, each one iteration. WGSL twin: `walk_pyramid`.
///
/// With `bend` not 0 the ray is curved (silhouettes, [`crate::curved`]): the span and the
/// result are its parameter `s` (its uv `entry + slope · s` as the flat ray's), its depth
/// [`bent_depth`]; a block is skipped where the ray does not reach its shallowest depth before
/// leaving it ([`reach_depth`]), and the leaf solve meets the patch with the bent depth. With
/// `bend` 0 every operation is the flat walk's.
///
/// The walk is two nested loops: a node phase that skips and descends through blocks until it
/// reaches a leaf cell, then one leaf solve. The decisions and fetches are those of a single
/// loop that branches on the level; the nesting is for SIMD hardware. In the single loop a
/// group of lanes (8 on lavapipe, 32 on most GPUs) whose lanes stand at different levels runs
/// both the node and the leaf body on every iteration; nested, the lanes that reached a leaf
/// wait for the others to reach theirs and then solve together, so the costly leaf body runs
/// about as often as the group's leaves, not as often as its iterations.
#[must_use]
#[allow(clippy::too_many_arguments)]
pub fn walk_pyramid(
    field: &HeightField,
    pyramid: &MinPyramid,
    ray: &ViewRay,
    bend: f32,
    span: (f32, f32),
    start_level: u32,
    climb: Climb,
    max_iterations: u32,
) -> Trace {
    let (d_start, d_limit) = span;
    let (ax, ay) = pyramid.axes();
    let w = field.width() as f32;
    let h = field.height() as f32;
    let x0 = ray.entry.x * w - 0.5;
    let y0 = ray.entry.y * h - 0.5;
    let sx = ray.slope.x * w;
    let sy = ray.slope.y * h;
    let top = pyramid.top();
    let cells_x = ax.cells();
    let cells_y = ay.cells();
    let mut level = start_level.min(top);
    let mut d = d_start;
    let mut leaf_fetches = 0u32;
    let mut node_fetches = 0u32;
    let mut hit_d = -1.0f32;
    // The cells the ray left a block from, when it did, the block's level and whether it had
    // room: the walk then resumes at the level `resume_level` gives.
    let mut left: Option<(CellPos, CellPos)> = None;
    let mut left_level = 0u32;
    let mut roomy = false;
    'walk: loop {
        // Node phase: skip and descend through the pyramid's blocks until the walk reaches a
        // leaf cell, the span's end or the cap.
        let (x, y, px, py, d_exit) = loop {
            if leaf_fetches + node_fetches >= max_iterations {
                break 'walk;
            }
            let x = x0 + sx * d;
            let y = y0 + sy * d;
            let px = ax.locate(x, sx);
            let py = ay.locate(y, sy);
            if let Some((ox, oy)) = left.take() {
                let coarsest = climb_level(ox, px, top).max(climb_level(oy, py, top));
                level = resume_level(climb, coarsest, left_level, roomy);
            }
            let bx = px.cell >> level;
            let by = py.cell >> level;
            let (xlo, xhi) = ax.extent(bx << level, ((bx + 1) << level).min(cells_x), px.base);
            let (ylo, yhi) = ay.extent(by << level, ((by + 1) << level).min(cells_y), py.base);
            let d_exit = axis_exit(x0, sx, xlo, xhi)
                .min(axis_exit(y0, sy, ylo, yhi))
                .min(d_limit)
                .max(d);
            if level == 0 {
                break (x, y, px, py, d_exit);
            }
            node_fetches += 1;
            let m = pyramid.node(level, bx, by);
            let reach = reach_depth(m, d, bend);
            if reach > d_exit {
                if d_exit >= d_limit {
                    hit_d = d_limit;
                    break 'walk;
                }
                let depth_exit = bent_depth(d_exit, bend);
                roomy = m - depth_exit >= depth_exit - bent_depth(d, bend);
                left_level = level;
                d = d_exit;
                left = Some((px, py));
            } else {
                d = d.max(reach);
                level -= 1;
            }
        };
        // Leaf phase: the cell's exact solve (on the GPU every lane of a SIMD group that
        // reached a leaf solves it together).
        leaf_fetches += 1;
        let (corners, lx, ly, qx, qy) = fetch_cell(field, ax, ay, px, py, x, y, sx, sy);
        let hit = solve_cell(corners, lx, ly, qx, qy, d, d_exit - d, bend);
        if hit >= 0.0 {
            hit_d = hit;
            break;
        }
        if d_exit >= d_limit {
            hit_d = d_limit;
            break;
        }
        let m = corners[0].min(corners[1]).min(corners[2]).min(corners[3]);
        let depth_exit = bent_depth(d_exit, bend);
        roomy = m - depth_exit >= depth_exit - bent_depth(d, bend);
        left_level = 0;
        d = d_exit;
        left = Some((px, py));
    }
    if hit_d < 0.0 {
        // The iteration cap: the depth reached, in front of the true hit.
        hit_d = d;
    }
    Trace {
        hit_d,
        height_fetches: leaf_fetches,
        depthmap_fetches: node_fetches,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin::Builtin;
    use crate::height::Addressing;
    use crate::metrics::pixel_error;
    use glam::{Vec2, Vec3};

    /// Wrong-surface share and mean fetches of maxmip over a grid of rays at one view.
    fn measure(field: &HeightField, theta_deg: f32, phi_deg: f32, scale: f32) -> (f64, f64, u32) {
        let pyramid = MinPyramid::build(field);
        let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
        let v = Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), -t.cos());
        let (mut wrong, mut fetches, mut n, mut most) = (0u32, 0u64, 0u32, 0u32);
        for j in 0..48 {
            for i in 0..48 {
                let entry = Vec2::new((i as f32 + 0.37) / 48.0, (j as f32 + 0.71) / 48.0);
                let ray = ViewRay::from_tangent(entry, v, scale);
                let tr = trace_maxmip(field, &pyramid, &ray, MaxMipParams::default());
                let e = pixel_error(field, &ray, tr.hit_d);
                wrong += u32::from(e.wrong_surface());
                let f = tr.height_fetches + tr.depthmap_fetches;
                fetches += u64::from(f);
                most = most.max(f);
                n += 1;
            }
        }
        (
            f64::from(wrong) / f64::from(n),
            fetches as f64 / f64::from(n),
            most,
        )
    }

    #[test]
    fn maxmip_is_exact_on_builtin_maps_at_every_view() {
        for b in [
            Builtin::Pyramids,
            Builtin::ThinWalls,
            Builtin::Spikes,
            Builtin::Terraces,
        ] {
            for addressing in [Addressing::Wrap, Addressing::Clamp] {
                let f = b.build(64).with_addressing(addressing);
                for theta in [0.0, 30.0, 60.0, 80.0, 88.0] {
                    let (wrong, mean, most) = measure(&f, theta, 30.0, 0.1);
                    assert!(
                        wrong <= 0.001 && most < MaxMipParams::default().max_iterations,
                        "{b:?} {addressing:?} θ {theta}: wrong {wrong}, mean {mean}, most {most}"
                    );
                }
            }
        }
    }

    #[test]
    fn cap_returns_a_depth_in_front_of_the_hit() {
        let f = Builtin::Spikes.build(64);
        let pyramid = MinPyramid::build(&f);
        let ray = ViewRay::from_tangent(
            Vec2::new(0.3, 0.6),
            Vec3::new(0.95, 0.2, -0.1).normalize(),
            0.1,
        );
        let exact = crate::exact::first_hit(&f, &ray).d as f32;
        for cap in 1..40 {
            let t = trace_maxmip(
                &f,
                &pyramid,
                &ray,
                MaxMipParams {
                    max_iterations: cap,
                },
            );
            assert!(
                t.hit_d <= exact + 1e-5,
                "cap {cap}: {} past {exact}",
                t.hit_d
            );
            assert!(t.height_fetches + t.depthmap_fetches <= cap);
        }
    }

    #[test]
    fn vertical_ray_costs_one_fetch() {
        let f = Builtin::Pyramids.build(64);
        let pyramid = MinPyramid::build(&f);
        let ray = ViewRay::new(Vec2::new(0.31, 0.77), Vec2::ZERO);
        let t = trace_maxmip(&f, &pyramid, &ray, MaxMipParams::default());
        assert_eq!((t.height_fetches, t.depthmap_fetches), (1, 0));
        assert!((f64::from(t.hit_d) - f.sample_f64(0.31, 0.77)).abs() < 1e-6);
    }
}
