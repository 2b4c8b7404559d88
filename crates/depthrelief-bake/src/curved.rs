//! Ground truth for curved surfaces (the paper's future work; `docs/method.md` §10): the sphere
//! scene's relief as a real displaced surface in world space, traced independently of any
//! tangent-space approximation, and the silhouette figures that compare a method's coverage with
//! it.
//!
//! Every relief method of this crate treats the surface as locally flat: a view ray that enters
//! the sphere always finds a hit in the flat slab under its entry point, so the relief stops at
//! the smooth outline of the sphere. The truth is otherwise: near the outline a ray can cross the
//! relief's shell and leave it again without meeting the surface.
//!
//! ## The displaced sphere
//!
//! - The surface: the unit sphere of [`crate::scene::SceneKind::Sphere`] displaced **inward**
//!   along its normal by `D · H(u, v)`, with `(u, v)` the scene's texture coordinates of the
//!   direction from the centre ([`crate::scene::sphere_uv`]) and `H` the bilinear depth of the
//!   field. A world point `p` is solid when `|p| <= 1 − D · H(uv(p))`.
//! - `D` ([`sphere_relief_world_depth`]) is `depth_scale` uv units in world units along `v`,
//!   `depth_scale · π / 4` ([`SPHERE_WORLD_PER_UV`]): the world depth the flat methods imply
//!   (their tangent frame is orthonormal in world units, their height-field slope is
//!   `depth_scale · (x, y) / −z` per uv, so one unit of relief depth is `depth_scale` uv units of
//!   the surface). At the equator `u` has the same scale; toward the poles the texels shrink in
//!   `u` by `sin ϑ`, where the flat methods' relief is stretched: that is part of the error of
//!   the tangent-space approximation, which this ground truth measures.
//! - The trace ([`displaced_sphere_first_hit`]): the camera ray between the unit sphere (where
//!   the shell begins) and the inner sphere of radius `1 − D` (solid whatever `H`, since
//!   `H <= 1`), or the far side of the unit sphere when it passes the inner sphere by: samples
//!   every [`STEPS_PER_TEXEL`]-th of a texel's world size at the equator (the smaller of its
//!   `u` and `v` sizes), then 48 halvings between the last free and the first solid sample (in
//!   `f64`). A ray that leaves the shell with every sample free misses: the pixel is not covered.
//!   Like any dense march it can step over a feature thinner than its step, here an eighth of a
//!   texel.

use crate::height::HeightField;
use crate::methods::ReliefParams;
use crate::ray::ViewRay;
use crate::scene::{
    self, Camera, SceneError, SceneKind, SceneParams, SPHERE_TILES_U, SPHERE_TILES_V,
};
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use std::f64::consts::{PI, TAU};

/// World units per uv unit of the sphere scene along `v` (`π / SPHERE_TILES_V`), and along `u` at
/// the equator (`2π / SPHERE_TILES_U`, the same).
pub const SPHERE_WORLD_PER_UV: f64 = PI / SPHERE_TILES_V;

/// Samples per texel (its world size at the equator) of the ground truth's march.
pub const STEPS_PER_TEXEL: f64 = 8.0;

/// Halvings of the ground truth's bisection.
const BISECTIONS: u32 = 48;

/// The world depth `D` of a relief `depth_scale` uv units deep on the sphere scene.
#[must_use]
pub fn sphere_relief_world_depth(depth_scale: f32) -> f64 {
    f64::from(depth_scale) * SPHERE_WORLD_PER_UV
}

/// Where a camera ray meets the displaced sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CurvedHit {
    /// Distance along the unit camera ray from the eye, world units.
    pub t: f64,
    /// The hit point, world space.
    pub point: DVec3,
    /// Texture coordinates of its direction from the centre (not wrapped).
    pub uv: DVec2,
    /// Its relief depth in `[0, 1]`: `(1 − |p|) / D`.
    pub d: f64,
}

/// The distances `(t_near, t_far)` at which the ray `origin + t dir` (`dir` unit) crosses the
/// sphere of `radius` about the origin, `None` when it does not.
fn sphere_span(origin: DVec3, dir: DVec3, radius: f64) -> Option<(f64, f64)> {
    let od = origin.dot(dir);
    let disc = od * od - (origin.length_squared() - radius * radius);
    if disc.is_nan() || disc < 0.0 {
        return None;
    }
    let s = disc.sqrt();
    Some((-od - s, -od + s))
}

/// The first point where the unit camera ray `origin + t dir` meets the sphere scene's relief,
/// displaced in world space (module documentation), the longitude taken within `π` of
/// `seam_opposite` as the scene does; `None` where it misses.
#[must_use]
pub fn displaced_sphere_first_hit(
    field: &HeightField,
    depth_scale: f32,
    origin: DVec3,
    dir: DVec3,
    seam_opposite: f64,
) -> Option<CurvedHit> {
    let depth = sphere_relief_world_depth(depth_scale);
    let (t_in, t_out) = sphere_span(origin, dir, 1.0)?;
    if t_out <= 0.0 {
        return None;
    }
    let t_in = t_in.max(0.0);
    let inner = sphere_span(origin, dir, (1.0 - depth).max(0.0)).map(|(a, _)| a);
    let inner = inner.filter(|&a| a >= t_in);
    let t_end = inner.unwrap_or(t_out);
    // Free when > 0: the distance of the point above the displaced surface, radially.
    let free = |t: f64| {
        let p = origin + t * dir;
        let uv = scene::sphere_uv(p, seam_opposite);
        p.length() - (1.0 - depth * field.sample_f64(uv.x, uv.y))
    };
    let texel = (TAU / SPHERE_TILES_U / f64::from(field.width()))
        .min(SPHERE_WORLD_PER_UV / f64::from(field.height()));
    let step = texel / STEPS_PER_TEXEL;
    let n = ((t_end - t_in) / step).ceil().max(1.0) as u64;
    let mut prev = t_in;
    for k in 1..=n {
        let t = if k == n {
            t_end
        } else {
            t_in + (t_end - t_in) * (k as f64 / n as f64)
        };
        // The inner sphere is solid whatever H (rounding may put its entry a hair outside).
        if free(t) <= 0.0 || (k == n && inner.is_some()) {
            let (mut lo, mut hi) = (prev, t);
            for _ in 0..BISECTIONS {
                let mid = 0.5 * (lo + hi);
                if free(mid) <= 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            let point = origin + hi * dir;
            return Some(CurvedHit {
                t: hi,
                point,
                uv: scene::sphere_uv(point, seam_opposite),
                d: ((1.0 - point.length()) / depth).clamp(0.0, 1.0),
            });
        }
        prev = t;
    }
    None
}

/// The ground truth of every pixel of a sphere scene: the hit on the displaced sphere, `None`
/// where the pixel is not covered. Row-major, row 0 at the top, each pixel from itself alone
/// (deterministic).
///
/// # Errors
/// [`SceneError`] for bad parameters; [`SceneError::Curved`] for a scene other than the sphere.
pub fn displaced_sphere_frame(
    params: &SceneParams,
    field: &HeightField,
) -> Result<Vec<Option<CurvedHit>>, SceneError> {
    params.validate()?;
    if params.kind != SceneKind::Sphere {
        return Err(SceneError::Curved(params.kind.name()));
    }
    let camera = Camera::new(params);
    let seam = f64::from(params.view_azimuth_deg).to_radians();
    let w = params.width as usize;
    Ok((0..params.pixels())
        .into_par_iter()
        .map(|k| {
            let dir = camera.pixel_dir((k % w) as u32, (k / w) as u32);
            displaced_sphere_first_hit(field, params.depth_scale, camera.position, dir, seam)
        })
        .collect())
}

/// Width in pixels of the band around the ground truth's outline in which coverage is compared.
pub const SILHOUETTE_BAND_PIXELS: u32 = 8;

/// How a method's coverage compares with the ground truth's near the outline.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SilhouetteStats {
    /// Pixels the method covers.
    pub covered_pixels: usize,
    /// Pixels the ground truth covers.
    pub truth_covered_pixels: usize,
    /// Pixels within the band of the ground truth's outline (a pixel whose coverage differs from
    /// one of its four neighbours'), both sides of it.
    pub silhouette_band_pixels: usize,
    /// Share of the band's pixels whose covered / not covered differs from the ground truth.
    pub silhouette_band_disagree_share: f64,
}

/// [`SilhouetteStats`] of the coverage `covered` against `truth` (row-major `width × height`
/// masks) within `band` pixels (Euclidean) of the truth's outline.
///
/// # Panics
/// If either mask is not `width × height` long.
#[must_use]
pub fn silhouette_stats(
    covered: &[bool],
    truth: &[bool],
    width: u32,
    height: u32,
    band: u32,
) -> SilhouetteStats {
    let (w, h) = (width as usize, height as usize);
    assert!(covered.len() == w * h && truth.len() == w * h, "mask size");
    let at = |x: usize, y: usize| truth[y * w + x];
    let outline: Vec<(i64, i64)> = (0..w * h)
        .filter(|&k| {
            let (x, y) = (k % w, k / w);
            let c = at(x, y);
            (x > 0 && at(x - 1, y) != c)
                || (x + 1 < w && at(x + 1, y) != c)
                || (y > 0 && at(x, y - 1) != c)
                || (y + 1 < h && at(x, y + 1) != c)
        })
        .map(|k| ((k % w) as i64, (k / w) as i64))
        .collect();
    let b = i64::from(band);
    let mut in_band = vec![false; w * h];
    for &(ox, oy) in &outline {
        for dy in -b..=b {
            for dx in -b..=b {
                let (x, y) = (ox + dx, oy + dy);
                if dx * dx + dy * dy <= b * b
                    && x >= 0
                    && y >= 0
                    && (x as usize) < w
                    && (y as usize) < h
                {
                    in_band[y as usize * w + x as usize] = true;
                }
            }
        }
    }
    let band_pixels = in_band.iter().filter(|&&v| v).count();
    let disagree = (0..w * h)
        .filter(|&k| in_band[k] && covered[k] != truth[k])
        .count();
    SilhouetteStats {
        covered_pixels: covered.iter().filter(|&&v| v).count(),
        truth_covered_pixels: truth.iter().filter(|&&v| v).count(),
        silhouette_band_pixels: band_pixels,
        silhouette_band_disagree_share: if band_pixels == 0 {
            0.0
        } else {
            disagree as f64 / band_pixels as f64
        },
    }
}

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
/// [`sphere_relief_world_depth`]: `c = SPHERE_WORLD_PER_UV / (2 depth_scale)`.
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
fn shell_march(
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
fn shell_binary_search(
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
mod tests {
    use super::*;
    use crate::builtin::Builtin;

    fn params(side: u32, depth_scale: f32) -> SceneParams {
        SceneParams::new(SceneKind::Sphere, side, side).with_depth_scale(depth_scale)
    }

    /// With `H` constant the displaced sphere is a sphere of radius `1 − D H`: the ground truth
    /// covers exactly the pixels whose ray passes the centre closer than that, and hits it there.
    #[test]
    fn a_constant_relief_is_a_smaller_sphere() {
        for h in [0.0f64, 0.5, 1.0] {
            let field = HeightField::from_fn(16, 16, |_, _| h);
            let p = params(96, 0.2);
            let truth = displaced_sphere_frame(&p, &field).unwrap();
            let radius = 1.0 - sphere_relief_world_depth(0.2) * h;
            let camera = Camera::new(&p);
            let mut mismatches = 0;
            for (k, hit) in truth.iter().enumerate() {
                let dir = camera.pixel_dir((k % 96) as u32, (k / 96) as u32);
                let analytic = sphere_span(camera.position, dir, radius).map(|s| s.0);
                match (hit, analytic) {
                    (Some(hit), Some(t)) => {
                        assert!(
                            (hit.t - t).abs() < 1e-6,
                            "h {h} pixel {k}: {} vs {t}",
                            hit.t
                        );
                        assert!((hit.d - h).abs() < 1e-6, "h {h}: depth {}", hit.d);
                    }
                    (None, None) => {}
                    // A ray that just grazes the sphere (within a step of the tangent).
                    _ => mismatches += 1,
                }
            }
            assert!(mismatches <= 2, "h {h}: {mismatches} pixels disagree");
        }
    }

    /// The hit lies on the displaced surface, and the relief changes the outline: the flat
    /// coverage (every pixel whose ray meets the unit sphere) disagrees with the truth near it.
    #[test]
    fn hits_lie_on_the_surface_and_the_outline_is_bumpy() {
        let field = Builtin::Pyramids.build(64);
        let p = params(128, 0.2);
        let truth = displaced_sphere_frame(&p, &field).unwrap();
        let depth = sphere_relief_world_depth(0.2);
        for hit in truth.iter().flatten() {
            let r = 1.0 - depth * field.sample_f64(hit.uv.x, hit.uv.y);
            assert!(
                (hit.point.length() - r).abs() < 1e-3,
                "{hit:?} off the surface"
            );
        }
        let flat: Vec<bool> = scene::pixel_rays(&p)
            .unwrap()
            .iter()
            .map(Option::is_some)
            .collect();
        let covered: Vec<bool> = truth.iter().map(Option::is_some).collect();
        let s = silhouette_stats(&flat, &covered, 128, 128, SILHOUETTE_BAND_PIXELS);
        assert!(s.truth_covered_pixels < s.covered_pixels, "{s:?}");
        assert!(s.silhouette_band_disagree_share > 0.02, "{s:?}");
        // The truth against itself: no disagreement.
        let same = silhouette_stats(&covered, &covered, 128, 128, SILHOUETTE_BAND_PIXELS);
        assert_eq!(same.silhouette_band_disagree_share, 0.0);
        assert!(same.silhouette_band_pixels > 0);
    }

    #[test]
    fn band_statistics_of_two_discs() {
        // Truth: a disc of radius 20; method: radius 22. Disagreement is the ring between.
        let (w, h) = (64u32, 64u32);
        let disc = |r: f64| -> Vec<bool> {
            (0..w * h)
                .map(|k| {
                    let (x, y) = (f64::from(k % w) - 31.5, f64::from(k / w) - 31.5);
                    x * x + y * y <= r * r
                })
                .collect()
        };
        let s = silhouette_stats(&disc(22.0), &disc(20.0), w, h, 8);
        let ring = disc(22.0)
            .iter()
            .zip(disc(20.0))
            .filter(|(a, b)| **a != *b)
            .count();
        let expected = ring as f64 / s.silhouette_band_pixels as f64;
        assert!((s.silhouette_band_disagree_share - expected).abs() < 1e-12);
        assert!(s.silhouette_band_disagree_share > 0.1);
        assert!(std::panic::catch_unwind(|| silhouette_stats(&[true], &[true], 2, 2, 8)).is_err());
    }

    #[test]
    fn only_the_sphere_has_a_curved_ground_truth() {
        let field = Builtin::Pyramids.build(16);
        let p = SceneParams::new(SceneKind::Plane, 8, 8);
        assert!(matches!(
            displaced_sphere_frame(&p, &field),
            Err(SceneError::Curved("plane"))
        ));
    }

    /// A flat shell ray is relief mapping itself; a convex one leaves the shell where it should.
    #[test]
    fn shell_rays() {
        let field = Builtin::Pyramids.build(64);
        let ray = ViewRay::from_tangent(
            glam::Vec2::new(0.3, 0.6),
            glam::Vec3::new(0.6, 0.2, -0.5),
            0.1,
        );
        let flat = ShellRay {
            ray,
            curvature: 0.0,
        };
        let t = crate::methods::relief::trace_relief(&field, &ray, ReliefParams::default());
        let s = trace_relief_shell(&field, &flat, ReliefParams::default()).unwrap();
        assert_eq!((s.s, s.height_fetches), (t.hit_d, t.height_fetches));
        assert_eq!(s.d, s.s);
        // Over a floor at depth 0.9 a convex ray whose deepest point is shallower misses.
        let floor = HeightField::from_fn(8, 8, |_, _| 0.9);
        let convex = ShellRay {
            ray,
            curvature: 1.0 / (ray.slope.length_squared() * 4.0 * 0.5),
        };
        assert!((convex.depth_at(convex.exit())).abs() < 1e-5);
        assert!(trace_relief_shell(&floor, &convex, ReliefParams::default()).is_none());
        assert!(shell_first_hit(&floor, &convex).is_none());
        // The same ray over a floor at depth 0.3 hits it where d = 0.3, on the way down.
        let floor = HeightField::from_fn(8, 8, |_, _| 0.3);
        let hit = shell_first_hit(&floor, &convex).unwrap();
        assert!((hit.d - 0.3).abs() < 1e-5 && hit.s < 0.5 * convex.exit());
        // Convex: the curved ray is above the flat one, so its hit is never before the flat's.
        for i in 0..200 {
            let e = glam::Vec2::new(i as f32 * 0.037, i as f32 * 0.011);
            let r = ViewRay::from_tangent(e, glam::Vec3::new(0.7, -0.3, -0.4), 0.1);
            let c = ShellRay {
                ray: r,
                curvature: 2.0,
            };
            let flat_hit = crate::exact::first_hit(&field, &r).d as f32;
            if let Some(h) = shell_first_hit(&field, &c) {
                assert!(h.s >= flat_hit - 1e-4, "ray {i}: {} before {flat_hit}", h.s);
            }
        }
    }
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
}
