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

mod accelerated;
mod shell;

pub use accelerated::*;
pub use shell::*;

use crate::height::HeightField;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin::Builtin;
    use crate::methods::ReliefParams;
    use crate::ray::ViewRay;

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
