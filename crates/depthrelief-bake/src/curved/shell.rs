//! The curved ray in height-field space ([`ShellRay`]) and the marching methods along it:
//! relief mapping, POM and the paper's depth maps (`docs/method.md` §10). WGSL twins in
//! `shaders/curved.wgsl`, name for name.

use super::{SPHERE_WORLD_PER_UV, STEPS_PER_TEXEL};
use crate::height::HeightField;
use crate::methods::ReliefParams;
use crate::ray::ViewRay;

/// A view ray below a curved reference surface, in height-field space: the quadric of Oliveira
/// & Policarpo (2005), isotropic. The ray moves in `(u, v)` as the flat ray does,
/// `uv(s) = entry + slope · s`, but its relief depth is `d(s) = s − c |slope · s|²`: the
/// surface curves away under it by `c` per square uv unit (`c > 0` convex, `< 0` concave, 0 the
/// flat ray). A convex ray rises back to depth 0 at [`ShellRay::exit`] and leaves the relief's
/// shell there: the pixel is not covered.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShellRay {
    /// The flat ray: its entry, and its slope per unit of the parameter `s`.
    pub ray: ViewRay,
    /// `c`: relief depth lost per square uv unit of travel.
    pub curvature: f32,
}

impl ShellRay {
    /// The relief depth of the ray at parameter `s`.
    #[inline]
    #[must_use]
    pub fn depth_at(&self, s: f32) -> f32 {
        s - self.curvature * self.ray.slope.length_squared() * s * s
    }

    /// The ray's bend: the depth it loses per square unit of its parameter, `c |slope|²`, so
    /// that `depth_at(s) = s − bend s²` ([`crate::methods::maxmip::bent_depth`]). WGSL twin:
    /// `shell_bend`.
    #[inline]
    #[must_use]
    pub fn bend(&self) -> f32 {
        self.curvature * self.ray.slope.length_squared()
    }

    /// The parameter at which the ray first reaches the bottom of the relief (depth 1), or
    /// [`crate::baked::pyramid::CELL_FAR`] for a convex ray that rises back out first (its
    /// peak `1 / (4 bend)` above 1). WGSL twin: `shell_bottom`.
    #[must_use]
    pub fn bottom(&self) -> f32 {
        crate::methods::maxmip::reach_depth(1.0, 0.0, self.bend())
    }

    /// The parameter at which a convex ray is back at depth 0 (`f32::INFINITY` for a flat or
    /// concave one, or a vertical ray).
    #[must_use]
    pub fn exit(&self) -> f32 {
        let k = self.curvature * self.ray.slope.length_squared();
        if k > 0.0 {
            1.0 / k
        } else {
            f32::INFINITY
        }
    }

    /// Whether the point at parameter `s` is solid: deeper than the relief there, or at the
    /// bottom.
    fn is_inside(&self, field: &HeightField, s: f32) -> bool {
        let d = self.depth_at(s);
        let uv = self.ray.uv_at(s);
        d >= 1.0 || d >= field.sample(uv.x, uv.y)
    }
}

/// `c` of the sphere scene ([`ShellRay::curvature`]) at `depth_scale`: the unit sphere curves
/// away by `ρ² / 2` over a world distance `ρ`, one uv unit is [`SPHERE_WORLD_PER_UV`] world
/// units in the flat methods' own metric, and one unit of relief depth is
/// [`super::sphere_relief_world_depth`]: `c = SPHERE_WORLD_PER_UV / (2 depth_scale)`.
#[must_use]
pub fn sphere_shell_curvature(depth_scale: f32) -> f32 {
    (SPHERE_WORLD_PER_UV / (2.0 * f64::from(depth_scale))) as f32
}

/// `c` of [`ShellRay::curvature`] for a ray of `slope` over a surface whose normal curvatures
/// along the tangent and the bitangent are `curvature_uv` (in uv units: `κ · W`, `κ` in 1 / world
/// length, `W` the world length of one uv unit; the vertex attribute `curvature` of
/// depthrelief-render's meshes): Euler's formula along the direction of travel,
/// `κ_dir = (k_T a² + k_B b²) / (a² + b²)`, over `2 · depth_scale` (one unit of relief depth is
/// `depth_scale` uv units). The unit sphere of the sphere scene has `k = [π/4, π/4]`, and this
/// is [`sphere_shell_curvature`]. A vertical ray (no travel) gets the mean of the two. WGSL twin:
/// `shell_curvature` in `curved.wgsl`.
#[must_use]
pub fn shell_curvature(curvature_uv: [f32; 2], slope: glam::Vec2, depth_scale: f32) -> f32 {
    let l2 = slope.length_squared();
    let k = if l2 > 0.0 {
        (curvature_uv[0] * slope.x * slope.x + curvature_uv[1] * slope.y * slope.y) / l2
    } else {
        0.5 * (curvature_uv[0] + curvature_uv[1])
    };
    k / (2.0 * depth_scale)
}

/// Whether the curved ray is solid at `s`: at the bottom without a fetch, else one height fetch
/// (counted in `fetches`). WGSL twin: `shell_inside` in `curved.wgsl`.
pub fn shell_inside(field: &HeightField, shell: &ShellRay, s: f32, fetches: &mut u32) -> bool {
    let d = shell.depth_at(s);
    if d >= 1.0 {
        return true;
    }
    *fetches += 1;
    shell.is_inside(field, s)
}

/// The forward march of the curved traces: from the free parameter `outside` and the first
/// sample `solid`, steps of `step` until a solid sample, giving the bracket `(outside, solid)`;
/// `None` where a sample lies past [`ShellRay::exit`] or after `max_steps` samples. WGSL twin:
/// `shell_march` in `curved.wgsl`.
pub(super) fn shell_march(
    field: &HeightField,
    shell: &ShellRay,
    mut outside: f32,
    mut solid: f32,
    step: f32,
    max_steps: u32,
    fetches: &mut u32,
) -> Option<(f32, f32)> {
    let exit = shell.exit();
    let mut steps = 0u32;
    loop {
        steps += 1;
        if solid > exit || steps > max_steps {
            return None;
        }
        if shell_inside(field, shell, solid, fetches) {
            return Some((outside, solid));
        }
        outside = solid;
        solid += step;
    }
}

/// `binary` halvings of the bracket `(outside, solid)` along the curved ray; the solid end.
/// WGSL twin: `shell_binary_search` in `curved.wgsl`.
pub(super) fn shell_binary_search(
    field: &HeightField,
    shell: &ShellRay,
    mut outside: f32,
    mut solid: f32,
    binary: u32,
    fetches: &mut u32,
) -> f32 {
    for _ in 0..binary {
        let mid = 0.5 * (outside + solid);
        if shell_inside(field, shell, mid, fetches) {
            solid = mid;
        } else {
            outside = mid;
        }
    }
    solid
}

/// Where a curved ray met the relief: its parameter and depth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShellHit {
    /// The parameter `s`; the hit's uv is `ray.uv_at(s)`.
    pub s: f32,
    /// The relief depth there, `ShellRay::depth_at(s)`.
    pub d: f32,
    /// Height fetches spent.
    pub height_fetches: u32,
    /// Depth-map fetches spent (the depth maps' start; 0 for relief).
    pub depthmap_fetches: u32,
}

/// Relief mapping along a curved ray: samples at `s = k / linear` until the first solid one,
/// then `binary` halvings; `None` where the ray leaves the shell first (a sample past
/// [`ShellRay::exit`], the pixel not covered). A flat ray (`c = 0`) is traced exactly as
/// [`crate::methods::relief::trace_relief`] traces it.
#[must_use]
pub fn trace_relief_shell(
    field: &HeightField,
    shell: &ShellRay,
    params: ReliefParams,
) -> Option<ShellHit> {
    let step = 1.0 / params.linear as f32;
    let mut fetches = 0u32;
    // A bound that never binds (a convex ray is back out by s = 4 or deeper than 1 by s = 2;
    // a flat or concave one is deeper than 1 by s = 1): the GPU twin needs a finite loop.
    let max_steps = 4 * params.linear + 2;
    let (outside, solid) = shell_march(field, shell, 0.0, step, step, max_steps, &mut fetches)?;
    let solid = shell_binary_search(field, shell, outside, solid, params.binary, &mut fetches);
    Some(ShellHit {
        s: solid,
        d: shell.depth_at(solid),
        height_fetches: fetches,
        depthmap_fetches: 0,
    })
}

/// Parallax occlusion mapping (Bevy's, [`crate::methods::pom::trace_pom`]) along a curved ray:
/// layers of `1 / layer_count` in the ray's parameter, each compared with the curved ray's depth
/// `d(s)`, then POM's linear interpolation between the last two layers; `None` where a layer
/// lies past [`ShellRay::exit`]. With no curvature it is `trace_pom` (tested). WGSL twin:
/// `trace_pom_shell` in `curved.wgsl`.
#[must_use]
pub fn trace_pom_shell(
    field: &HeightField,
    shell: &ShellRay,
    depth_scale: f32,
    params: crate::methods::PomParams,
) -> Option<ShellHit> {
    let ray = &shell.ray;
    let mut f = crate::methods::common::Fetcher::new(field, ray);
    let view_steepness = ray.tangent_dir(depth_scale).z.abs();
    let layer_count = params.max_layers + (1.0 - params.max_layers) * view_steepness;
    let layer_depth = 1.0 / layer_count;
    let exit = shell.exit();
    let mut s = 0.0f32;
    let mut texture_depth = f.fetch_height(0.0);
    let mut i = 0i32;
    while texture_depth > shell.depth_at(s) && i <= layer_count as i32 {
        s += layer_depth;
        if s > exit {
            return None;
        }
        texture_depth = f.fetch_height(s);
        i += 1;
    }
    let previous = s - layer_depth;
    let next_depth = texture_depth - shell.depth_at(s);
    let previous_depth = f.fetch_height(previous) - shell.depth_at(previous);
    let denom = next_depth - previous_depth;
    let weight = if denom != 0.0 {
        next_depth / denom
    } else {
        0.0
    };
    let hit = (s + (previous - s) * weight).clamp(0.0, 1.0);
    Some(ShellHit {
        s: hit,
        d: shell.depth_at(hit),
        height_fetches: f.height_fetches,
        depthmap_fetches: 0,
    })
}

/// The paper's depth-map method along a curved ray: the flat ray's start
/// ([`crate::methods::depthmap::start_of`]), then forward along the curved ray in steps of
/// `1 / linear` (backward while the start is solid) and `binary` halvings; `None` where the ray
/// leaves the shell first (the start itself past [`ShellRay::exit`], or a forward sample). On a
/// convex surface the curved ray is above the flat one at every `s`, so a start in front of
/// the flat hit is in front of the curved one too. `grid_aligned` is not used (the curved march
/// always starts at the depth-map start). WGSL twin: `trace_depthmap_shell` in `curved.wgsl`.
#[must_use]
pub fn trace_depthmap_shell(
    field: &HeightField,
    maps: &crate::DepthMapSet,
    shell: &ShellRay,
    depth_scale: f32,
    params: crate::methods::DepthMapParams,
) -> Option<ShellHit> {
    let start = crate::methods::depthmap::start_of(maps, &shell.ray, depth_scale, params);
    let step = 1.0 / params.linear as f32;
    let exit = shell.exit();
    let max_steps = 4 * params.linear + 2;
    let mut fetches = 0u32;
    let inside = |s: f32, fetches: &mut u32| shell_inside(field, shell, s, fetches);
    if start > exit {
        return None;
    }
    let (mut outside, mut solid);
    if start > 0.0 && inside(start, &mut fetches) {
        // Backward to the last free sample (or the entry).
        solid = start;
        outside = 0.0;
        let mut steps = 0u32;
        loop {
            steps += 1;
            let prev = solid - step;
            if prev <= 0.0 || steps > max_steps {
                break;
            }
            if !inside(prev, &mut fetches) {
                outside = prev;
                break;
            }
            solid = prev;
        }
    } else {
        (outside, solid) = shell_march(
            field,
            shell,
            start,
            start + step,
            step,
            max_steps,
            &mut fetches,
        )?;
    }
    let solid = shell_binary_search(field, shell, outside, solid, params.binary, &mut fetches);
    Some(ShellHit {
        s: solid,
        d: shell.depth_at(solid),
        height_fetches: fetches,
        depthmap_fetches: params.start_filter.fetches(),
    })
}

/// The exact first hit of the curved ray ([`crate::exact::first_hit_bent`]: the cell walk with
/// each cell's quadratic solved in `f64`): the tangent-space approximation's own exact answer,
/// against which the curved methods are measured. `None`: the ray leaves the shell.
#[must_use]
pub fn shell_exact_hit(field: &HeightField, shell: &ShellRay) -> Option<ShellHit> {
    let r = &shell.ray;
    let hit = crate::exact::first_hit_bent(
        field,
        f64::from(r.entry.x),
        f64::from(r.entry.y),
        f64::from(r.slope.x),
        f64::from(r.slope.y),
        f64::from(shell.bend()),
    )?;
    let s = hit.d as f32;
    Some(ShellHit {
        s,
        d: shell.depth_at(s),
        height_fetches: hit.cells,
        depthmap_fetches: 0,
    })
}

/// The first hit along a curved ray by dense sampling (an eighth of a texel of travel, the ray's
/// footprint over its whole parameter range) and 32 halvings: the tangent-space approximation's
/// own ground truth, so that its error and a method's can be told apart. `None`: the ray leaves
/// the shell.
#[must_use]
pub fn shell_first_hit(field: &HeightField, shell: &ShellRay) -> Option<ShellHit> {
    let exit = shell.exit();
    // The parameter range: to the exit, or to depth 1 for a flat or concave ray.
    let end = if exit.is_finite() { exit } else { 1.0 };
    let texels = shell.ray.slope.x.abs() * field.width() as f32
        + shell.ray.slope.y.abs() * field.height() as f32;
    let n = ((texels * end * STEPS_PER_TEXEL as f32).ceil() as u32).clamp(64, 1 << 20);
    let mut prev = 0.0f32;
    for k in 1..=n {
        let s = end * k as f32 / n as f32;
        if shell.is_inside(field, s) {
            let (mut lo, mut hi) = (prev, s);
            for _ in 0..32 {
                let mid = 0.5 * (lo + hi);
                if shell.is_inside(field, mid) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return Some(ShellHit {
                s: hi,
                d: shell.depth_at(hi),
                height_fetches: 0,
                depthmap_fetches: 0,
            });
        }
        prev = s;
    }
    None
}

#[cfg(test)]
mod depthmap_shell_tests {
    use super::*;
    use crate::builtin::Builtin;
    use crate::methods::depthmap::trace_depthmap;
    use crate::methods::DepthMapParams;
    use crate::Bake;

    fn rays() -> impl Iterator<Item = ViewRay> {
        (0..400).map(|i| {
            let a = i as f32 * 0.731;
            let theta = (5.0 + 80.0 * ((i * 37 % 400) as f32 / 400.0)).to_radians();
            let v = glam::Vec3::new(theta.sin() * a.cos(), theta.sin() * a.sin(), -theta.cos());
            let entry = glam::Vec2::new((i as f32 * 0.618).fract(), (i as f32 * 0.377).fract());
            ViewRay::from_tangent(entry, v, 0.1)
        })
    }

    /// With no curvature, POM along the shell is Bevy's POM.
    #[test]
    fn a_flat_shell_is_pom() {
        let field = Builtin::Pyramids.build(64);
        let p = crate::methods::PomParams::default();
        for ray in rays() {
            let flat = crate::methods::pom::trace_pom(&field, &ray, 0.1, p);
            let curved = trace_pom_shell(
                &field,
                &ShellRay {
                    ray,
                    curvature: 0.0,
                },
                0.1,
                p,
            )
            .unwrap();
            assert_eq!(
                (curved.s, curved.height_fetches),
                (flat.hit_d, flat.height_fetches)
            );
        }
    }

    /// With no curvature the curved march is the paper's march from the same start.
    #[test]
    fn a_flat_shell_is_the_depth_map_method() {
        let field = Builtin::Pyramids.build(64);
        let maps = Bake::new(0.1).build(&field).unwrap();
        let p = DepthMapParams::default();
        let (mut same, mut n) = (0, 0);
        for ray in rays() {
            let flat = trace_depthmap(&field, &maps, &ray, 0.1, p);
            let shell = ShellRay {
                ray,
                curvature: 0.0,
            };
            let curved = trace_depthmap_shell(&field, &maps, &shell, 0.1, p).unwrap();
            n += 1;
            if (curved.s - flat.hit_d).abs() <= 1e-5 {
                same += 1;
            }
        }
        assert!(same * 100 >= n * 99, "{same} of {n}");
    }

    /// Convex: the curved hit is never in front of the flat one, and the depth-map march along
    /// the curved ray finds the curved relief march's hit on almost every ray.
    #[test]
    fn the_curved_march_from_the_depth_maps_agrees_with_relief_along_the_shell() {
        let field = Builtin::Bumps.build(64);
        let maps = Bake::new(0.1).build(&field).unwrap();
        let p = DepthMapParams::default();
        let (mut agree, mut n) = (0, 0);
        for ray in rays() {
            let shell = ShellRay {
                ray,
                curvature: sphere_shell_curvature(0.1),
            };
            let truth = shell_first_hit(&field, &shell);
            let dm = trace_depthmap_shell(&field, &maps, &shell, 0.1, p);
            if let Some(t) = truth {
                let flat = crate::exact::first_hit(&field, &ray);
                assert!(
                    t.s + 1e-3 >= flat.d as f32,
                    "curved {} before flat {}",
                    t.s,
                    flat.d
                );
            }
            n += 1;
            match (truth, dm) {
                (None, None) => agree += 1,
                (Some(t), Some(h)) if (t.s - h.s).abs() < 0.02 => agree += 1,
                _ => {}
            }
        }
        assert!(agree * 100 >= n * 95, "{agree} of {n}");
    }

    /// Concave surfaces (the ray bends below the flat one): the flat bake's start can lie past
    /// the curved hit (measured on these 400 rays: 2–25 % of them, from Bumps at half the
    /// sphere's curvature to Pyramids at 3 ×), and the backward march from a solid start is the
    /// fallback. It finds the exact curved hit (within 0.02) as often as relief mapping along
    /// the same ray does, less at most 3 % of the rays (thin walls, where relief's 32 steps
    /// miss walls themselves: 339–345 of 400 against relief's 349–350).
    #[test]
    fn the_concave_fallback_is_as_good_as_relief() {
        let mut any_past = false;
        for b in [Builtin::Bumps, Builtin::Pyramids, Builtin::ThinWalls] {
            let field = b.build(64);
            let maps = Bake::new(0.1).build(&field).unwrap();
            let p = DepthMapParams::default();
            for scale in [-0.5f32, -1.0, -3.0] {
                let (mut n, mut dm_ok, mut rel_ok, mut past) = (0, 0, 0, 0);
                for ray in rays() {
                    let shell = ShellRay {
                        ray,
                        curvature: scale * sphere_shell_curvature(0.1),
                    };
                    let truth = shell_exact_hit(&field, &shell).expect("a concave ray hits");
                    let start = crate::methods::depthmap::start_of(&maps, &ray, 0.1, p);
                    past += usize::from(start > truth.s);
                    let dm = trace_depthmap_shell(&field, &maps, &shell, 0.1, p)
                        .expect("a concave ray hits");
                    let rel = trace_relief_shell(&field, &shell, ReliefParams::default())
                        .expect("a concave ray hits");
                    n += 1;
                    dm_ok += usize::from((dm.s - truth.s).abs() < 0.02);
                    rel_ok += usize::from((rel.s - truth.s).abs() < 0.02);
                }
                any_past |= past > 0;
                assert!(
                    (dm_ok + n * 3 / 100) >= rel_ok,
                    "{b:?} × {scale}: depth maps {dm_ok}, relief {rel_ok} of {n} (start past the hit on {past})"
                );
            }
        }
        assert!(
            any_past,
            "no concave start lay past the hit: the fallback is untested"
        );
    }
}
