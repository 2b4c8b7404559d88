//! The methods that skip space, along the curved ray ([`ShellRay`], `docs/method.md` §10): the
//! min-pyramid walk of `maxmip` and `depthmap-exact` and both cone-stepping methods. WGSL twins
//! in `shaders/curved.wgsl`, name for name.
//!
//! - **Pyramid walks** ([`trace_maxmip_shell`], [`trace_depthmap_exact_shell`]): the flat walk
//!   ([`walk_pyramid`]) with the ray's bend. The ray's uv is the flat ray's, so the blocks and
//!   cells it crosses and where it leaves them are the flat ray's; what bends is its depth
//!   `s − bend s²`: a block is skipped where the ray does not reach the block's shallowest depth
//!   before leaving it (a convex ray may never get that deep, or be past its deepest point on
//!   its way back up), and the leaf solve meets the bilinear patch with the bent depth, still a
//!   quadratic: the hit is the exact hit of the curved ray, to `f32`. The walk ends at the
//!   bottom (depth 1: solid) or at the exit (depth 0 again: not covered).
//! - **`depthmap-exact`'s start on a curved surface.** The safe start `d_P` certifies the flat
//!   segment `[0, d_P]` free. A convex ray lies above the flat one at every `s` (same uv, depth
//!   `s − bend s² <= s`), so its own segment `[0, d_P]` is free too and the walk starts there.
//!   A concave ray (`bend < 0`) lies below the flat one and nothing certifies it: the trace
//!   falls back to `maxmip`'s walk from the entry ([`trace_maxmip_shell`]), exact by
//!   construction, without the start's fetch.
//! - **Cone steps** ([`shell_cone_march`]): at parameter `s` the ray is at depth `D`, descending
//!   at `rate = 1 − 2 bend s` and bending by `bend`; it stays in the empty cone of ratio `c`
//!   whose apex lies `gap = H − D` below it while `c (gap − rate t + bend t²) >= speed t`,
//!   the first root of which is the step ([`shell_cone_step`]). The step is exact for the
//!   curved ray, convex or concave, so conservative cones stay conservative; for the flat ray
//!   it is `cone_step`'s.

use super::shell::{shell_binary_search, ShellHit, ShellRay};
use crate::baked::{ConeMap, MinPyramid, SafeStarts};
use crate::height::HeightField;
use crate::methods::cone::{cone_min_step, cone_speed, cone_step, sample_cone, ConeMarch};
use crate::methods::depthmap_exact::exact_start_level;
use crate::methods::maxmip::{maxmip_start_level, walk_pyramid, Climb};
use crate::methods::{ConeParams, DepthMapExactParams, MaxMipParams};

/// The pyramid walk along the curved ray from the parameter `s_start` (known free), starting at
/// `start_level` with the climbing rule `climb`: the first hit before the bottom, or `None`
/// where the ray reaches its exit first (not covered). `map_fetches` is added to the walk's own
/// block fetches (the safe start's). At the iteration cap, the parameter reached (covered, as
/// the flat walk). WGSL twin: `shell_walk`.
#[must_use]
#[allow(clippy::too_many_arguments)]
pub fn shell_walk(
    field: &HeightField,
    pyramid: &MinPyramid,
    shell: &ShellRay,
    s_start: f32,
    start_level: u32,
    climb: Climb,
    max_iterations: u32,
    map_fetches: u32,
) -> Option<ShellHit> {
    let bend = shell.bend();
    let exit = shell.exit();
    let limit = shell.bottom().min(exit);
    let t = walk_pyramid(
        field,
        pyramid,
        &shell.ray,
        bend,
        (s_start, limit),
        start_level,
        climb,
        max_iterations,
    );
    if t.hit_d >= exit {
        return None;
    }
    Some(ShellHit {
        s: t.hit_d,
        d: shell.depth_at(t.hit_d),
        height_fetches: t.height_fetches,
        depthmap_fetches: t.depthmap_fetches + map_fetches,
    })
}

/// Maximum-mipmap tracing along the curved ray: `maxmip`'s walk from the entry at its start
/// level with Tevs et al.'s climbing; `None` where the ray leaves the shell first. With no
/// curvature it is [`crate::methods::maxmip::trace_maxmip`] (tested). WGSL twin:
/// `trace_maxmip_shell`.
#[must_use]
pub fn trace_maxmip_shell(
    field: &HeightField,
    pyramid: &MinPyramid,
    shell: &ShellRay,
    params: MaxMipParams,
) -> Option<ShellHit> {
    let sx = shell.ray.slope.x * field.width() as f32;
    let sy = shell.ray.slope.y * field.height() as f32;
    let level = maxmip_start_level(sx, sy, pyramid.top());
    shell_walk(
        field,
        pyramid,
        shell,
        0.0,
        level,
        Climb::Coarsest,
        params.max_iterations,
        0,
    )
}

/// `depthmap-exact` along the curved ray: on a convex (or flat) surface the safe start of the
/// flat ray, then the walk with the roomy climbing; on a concave one `maxmip`'s walk from the
/// entry (module documentation). `None` where the ray leaves the shell first. With no
/// curvature it is [`crate::methods::depthmap_exact::trace_depthmap_exact`] (tested). WGSL
/// twin: `trace_depthmap_exact_shell`.
#[must_use]
pub fn trace_depthmap_exact_shell(
    field: &HeightField,
    pyramid: &MinPyramid,
    starts: &SafeStarts,
    shell: &ShellRay,
    depth_scale: f32,
    params: DepthMapExactParams,
) -> Option<ShellHit> {
    if shell.bend() < 0.0 {
        return trace_maxmip_shell(
            field,
            pyramid,
            shell,
            MaxMipParams {
                max_iterations: params.max_iterations,
            },
        );
    }
    let v = shell.ray.tangent_dir(depth_scale);
    let s_start = starts.fetch(shell.ray.entry, v);
    let sx = shell.ray.slope.x * field.width() as f32;
    let sy = shell.ray.slope.y * field.height() as f32;
    let level = exact_start_level(sx, sy, pyramid.top());
    shell_walk(
        field,
        pyramid,
        shell,
        s_start,
        level,
        Climb::Roomy,
        params.max_iterations,
        1,
    )
}

/// The parameter advance to the boundary of the cone of ratio `ratio` whose apex lies `gap`
/// below the curved ray's point, the ray moving `speed` texels per unit of its parameter,
/// descending at `rate` and bending by `bend` (its depth `D + rate t − bend t²`): the first
/// positive root of `ratio bend t² − (speed + ratio rate) t + ratio gap = 0`, infinite where
/// the ray never leaves the cone (a convex ray that rises back first); `cone_step`'s for the
/// flat ray (`bend` 0). WGSL twin: `shell_cone_step`.
#[inline]
#[must_use]
pub fn shell_cone_step(ratio: f32, gap: f32, speed: f32, rate: f32, bend: f32) -> f32 {
    if bend == 0.0 {
        return cone_step(ratio, gap, speed);
    }
    let p = speed + ratio * rate;
    let q = ratio * bend;
    let r = ratio * gap;
    let disc = p * p - 4.0 * q * r;
    if disc < 0.0 {
        return f32::INFINITY;
    }
    let den = p + disc.sqrt();
    if den <= 0.0 {
        return f32::INFINITY;
    }
    2.0 * r / den
}

/// The cone march along the curved ray (both kinds of cone map): at most `max_steps` fetches of
/// the cone texture at `uv(s)`, each compared with the ray's depth there, stepping by
/// [`shell_cone_step`] (and at least to the next cell border with `min_step`) until a solid
/// sample; parameters in `s`. Depth 1 (the bottom, [`ShellRay::bottom`]) is solid without a
/// fetch; `None` where the ray reaches its exit first. WGSL twin: `shell_cone_march`.
#[must_use]
pub fn shell_cone_march(
    field: &HeightField,
    cones: &ConeMap,
    shell: &ShellRay,
    params: ConeParams,
) -> Option<ConeMarch> {
    let ray = &shell.ray;
    let speed = cone_speed(field, ray);
    let bend = shell.bend();
    let exit = shell.exit();
    let bottom = shell.bottom();
    let limit = bottom.min(exit);
    let mut s = 0.0f32;
    let mut outside = 0.0f32;
    let mut fetches = 0u32;
    for _ in 0..params.max_steps {
        if s >= bottom {
            return Some(ConeMarch {
                outside,
                inside: Some(s),
                reached: s,
                fetches,
            });
        }
        if s >= exit {
            return None;
        }
        let d = shell.depth_at(s);
        let (h, c) = sample_cone(field, cones, ray, s);
        fetches += 1;
        if d >= h {
            return Some(ConeMarch {
                outside,
                inside: Some(s),
                reached: s,
                fetches,
            });
        }
        outside = s;
        let mut step = shell_cone_step(c, h - d, speed, 1.0 - 2.0 * bend * s, bend);
        if params.min_step {
            step = step.max(cone_min_step(field, ray, s));
        }
        s = (s + step).min(limit);
    }
    if s >= exit {
        return None;
    }
    Some(ConeMarch {
        outside,
        inside: None,
        reached: s,
        fetches,
    })
}

/// The march followed by the binary search along the curved ray (or not, where no solid point
/// was found), as the flat cone methods finish.
fn shell_cone_finish(field: &HeightField, shell: &ShellRay, m: ConeMarch, binary: u32) -> ShellHit {
    let mut fetches = 0u32;
    let s = match m.inside {
        Some(inside) if inside > m.outside => {
            shell_binary_search(field, shell, m.outside, inside, binary, &mut fetches)
        }
        Some(inside) => inside,
        None => m.reached,
    };
    ShellHit {
        s,
        d: shell.depth_at(s),
        height_fetches: m.fetches + fetches,
        depthmap_fetches: 0,
    }
}

/// Conservative cone stepping along the curved ray, then `binary` halvings; `None` where the
/// ray leaves the shell first. With no curvature it is [`crate::methods::cone::trace_cone`]
/// (tested). WGSL twin: `trace_cone_shell`.
#[must_use]
pub fn trace_cone_shell(
    field: &HeightField,
    cones: &ConeMap,
    shell: &ShellRay,
    params: ConeParams,
) -> Option<ShellHit> {
    let m = shell_cone_march(field, cones, shell, params)?;
    Some(shell_cone_finish(field, shell, m, params.binary))
}

/// Relaxed cone stepping along the curved ray, then `binary` halvings; `None` where the ray
/// leaves the shell first. WGSL twin: `trace_relaxed_cone_shell`.
#[must_use]
pub fn trace_relaxed_cone_shell(
    field: &HeightField,
    cones: &ConeMap,
    shell: &ShellRay,
    params: ConeParams,
) -> Option<ShellHit> {
    let m = shell_cone_march(field, cones, shell, params)?;
    Some(shell_cone_finish(field, shell, m, params.binary))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bake::BitDepth;
    use crate::baked::{ConeGenerator, ConeKind};
    use crate::builtin::Builtin;
    use crate::curved::{shell_exact_hit, shell_first_hit, sphere_shell_curvature};
    use crate::directions::Directions;
    use crate::methods::cone::{trace_cone, trace_relaxed_cone};
    use crate::methods::depthmap_exact::trace_depthmap_exact;
    use crate::methods::maxmip::trace_maxmip;
    use crate::ray::ViewRay;

    /// 400 rays over the hemisphere (θ 5° to 85°), spread entries.
    fn rays() -> Vec<ViewRay> {
        (0..400)
            .map(|i| {
                let a = i as f32 * 0.731;
                let theta = (5.0 + 80.0 * ((i * 37 % 400) as f32 / 400.0)).to_radians();
                let v = glam::Vec3::new(theta.sin() * a.cos(), theta.sin() * a.sin(), -theta.cos());
                let entry = glam::Vec2::new((i as f32 * 0.618).fract(), (i as f32 * 0.377).fract());
                ViewRay::from_tangent(entry, v, 0.1)
            })
            .collect()
    }

    struct Data {
        field: HeightField,
        pyramid: MinPyramid,
        starts: SafeStarts,
        cones: ConeMap,
        relaxed: ConeMap,
    }

    fn data(b: Builtin) -> Data {
        let field = b.build(64);
        let pyramid = MinPyramid::build(&field);
        let starts = SafeStarts::build(&field, 0.1, Directions::new(32, 16), 16, BitDepth::Eight)
            .expect("bake");
        let cones = ConeMap::build(&field, ConeKind::Conservative, ConeGenerator::Exact);
        let relaxed = ConeMap::build(&field, ConeKind::Relaxed, ConeGenerator::Exact);
        Data {
            field,
            pyramid,
            starts,
            cones,
            relaxed,
        }
    }

    /// With no curvature every curved trace is its flat method, hit and counts.
    #[test]
    fn flat_shells_are_the_flat_methods() {
        let g = data(Builtin::Pyramids);
        let f = &g.field;
        for ray in rays() {
            let shell = ShellRay {
                ray,
                curvature: 0.0,
            };
            let same = |a: Option<ShellHit>, t: crate::methods::common::Trace| {
                let a = a.expect("a flat ray is always covered");
                assert_eq!(
                    (a.s, a.height_fetches, a.depthmap_fetches),
                    (t.hit_d, t.height_fetches, t.depthmap_fetches),
                    "{ray:?}"
                );
            };
            same(
                trace_maxmip_shell(f, &g.pyramid, &shell, MaxMipParams::default()),
                trace_maxmip(f, &g.pyramid, &ray, MaxMipParams::default()),
            );
            let p = DepthMapExactParams::default();
            same(
                trace_depthmap_exact_shell(f, &g.pyramid, &g.starts, &shell, 0.1, p),
                trace_depthmap_exact(f, &g.pyramid, &g.starts, &ray, 0.1, p),
            );
            let c = ConeParams::default();
            same(
                trace_cone_shell(f, &g.cones, &shell, c),
                trace_cone(f, &g.cones, &ray, c),
            );
            same(
                trace_relaxed_cone_shell(f, &g.relaxed, &shell, c),
                trace_relaxed_cone(f, &g.relaxed, &ray, c),
            );
        }
    }

    /// The pyramid walks along the curved ray are exact, convex and concave: the exact curved
    /// intersector's coverage and hit (`f64`, [`shell_exact_hit`]) to a thousandth of the
    /// parameter on every ray but rounding grazes (at most 1 in 400); the concave
    /// `depthmap-exact` is `maxmip`'s walk. (The dense march [`shell_first_hit`] steps over
    /// crossings thinner than an eighth of a texel: on the thin walls it misses 11 of these
    /// 400 rays' first hits, which the walks find.)
    #[test]
    fn curved_pyramid_walks_are_exact() {
        for b in [Builtin::Pyramids, Builtin::ThinWalls, Builtin::Bumps] {
            let g = data(b);
            let f = &g.field;
            for scale in [1.0f32, 3.0, -1.0] {
                let (mut n, mut agree, mut covered) = (0, 0, 0);
                for ray in rays() {
                    let shell = ShellRay {
                        ray,
                        curvature: scale * sphere_shell_curvature(0.1),
                    };
                    let truth = shell_exact_hit(f, &shell);
                    let mm = trace_maxmip_shell(f, &g.pyramid, &shell, MaxMipParams::default());
                    let ex = trace_depthmap_exact_shell(
                        f,
                        &g.pyramid,
                        &g.starts,
                        &shell,
                        0.1,
                        DepthMapExactParams::default(),
                    );
                    if scale < 0.0 {
                        assert_eq!(mm, ex, "concave: the fallback is maxmip's walk");
                    }
                    n += 1;
                    covered += usize::from(truth.is_some());
                    let close = |h: Option<ShellHit>| match (truth, h) {
                        (None, None) => true,
                        (Some(t), Some(h)) => (t.s - h.s).abs() <= 1e-3,
                        _ => false,
                    };
                    agree += usize::from(close(mm) && close(ex));
                }
                assert!(agree + 1 >= n, "{b:?} × {scale}: {agree} of {n} agree");
                if scale > 2.0 {
                    assert!(covered < n, "{b:?}: no ray leaves the shell");
                }
            }
        }
    }

    /// The exact curved intersector against the dense march: the same coverage and hit on
    /// almost every ray, the march only missing crossings thinner than its step.
    #[test]
    fn the_exact_curved_hit_is_the_dense_one() {
        let g = data(Builtin::Bumps);
        for scale in [1.0f32, 3.0, -1.0] {
            let mut agree = 0;
            for ray in rays() {
                let shell = ShellRay {
                    ray,
                    curvature: scale * sphere_shell_curvature(0.1),
                };
                let (e, d) = (
                    shell_exact_hit(&g.field, &shell),
                    shell_first_hit(&g.field, &shell),
                );
                agree += usize::from(match (e, d) {
                    (None, None) => true,
                    (Some(e), Some(d)) => (e.s - d.s).abs() <= 1e-3,
                    _ => false,
                });
            }
            assert!(agree >= 398, "× {scale}: {agree} of 400");
        }
    }

    /// Conservative cones along the curved ray never step past the curved hit: without the
    /// minimum step and halvings, the march stops in front of the truth's hit (or reports no
    /// cover only where the truth has none), convex and concave.
    #[test]
    fn curved_conservative_cones_stay_in_front() {
        let g = data(Builtin::Bumps);
        let params = ConeParams {
            max_steps: 4096,
            binary: 0,
            min_step: false,
        };
        for scale in [1.0f32, 3.0, -1.0] {
            for ray in rays() {
                let shell = ShellRay {
                    ray,
                    curvature: scale * sphere_shell_curvature(0.1),
                };
                let truth = shell_exact_hit(&g.field, &shell);
                let m = shell_cone_march(&g.field, &g.cones, &shell, params);
                match (truth, m) {
                    (Some(t), Some(m)) => assert!(
                        m.outside <= t.s + 1e-4,
                        "× {scale}: free {} past the hit {}",
                        m.outside,
                        t.s
                    ),
                    (Some(t), None) => panic!("× {scale}: the cones miss the hit at {}", t.s),
                    _ => {}
                }
            }
        }
    }

    /// The curved cone step is the exact boundary of the cone: the ray's depth there is on it.
    #[test]
    fn the_curved_cone_step_lands_on_the_cone() {
        for (ratio, gap, speed, rate, bend) in [
            (0.5f32, 0.3f32, 4.0f32, 0.8f32, 0.2f32),
            (2.0, 0.1, 1.0, 1.0, -0.5),
            (0.1, 0.5, 30.0, -0.2, 0.05),
        ] {
            let t = shell_cone_step(ratio, gap, speed, rate, bend);
            assert!(t.is_finite() && t > 0.0);
            // Depth gained against the cone's half-width at that depth.
            let descent = rate * t - bend * t * t;
            assert!(
                (ratio * (gap - descent) - speed * t).abs() < 1e-4,
                "{ratio} {gap} {speed} {rate} {bend}: {t}"
            );
        }
        // A convex ray already rising never leaves a wide cone.
        assert!(shell_cone_step(1.0, 0.5, 0.1, -1.0, 0.5).is_infinite());
        assert_eq!(
            shell_cone_step(0.5, 0.2, 3.0, 1.0, 0.0),
            cone_step(0.5, 0.2, 3.0)
        );
    }
}
