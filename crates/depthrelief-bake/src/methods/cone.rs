//! Cone step mapping, both kinds, over a [`ConeMap`] (`docs/method.md`): conservative cone
//! stepping (Dummer 2006, with the corrections of Bán, Valasek, Bálint, Vad, "Robust Cone Step
//! Mapping", EGSR 2024) and relaxed cone stepping (Policarpo & Oliveira, GPU Gems 3 ch. 18,
//! 2007), then binary search. WGSL twin: `shaders/cone.wgsl`, `trace_cone` and
//! `trace_relaxed_cone`.
//!
//! Both march the same loop ([`cone_march`]) from the reference plane: at depth `d` one fetch
//! of the cone texture at `ray.uv_at(d)` gives the bilinear depth `H` and ratio `c`
//! ([`sample_cone`]); if `d >= H` the point is solid and the march stops; otherwise the ray
//! steps to the cone's boundary, `Δ = c (H − d) / (s + c)` ([`cone_step`]), `s` the ray's
//! texel-space horizontal speed `|(slope.x W, slope.y H)|` (the ratio's unit: texels per unit
//! of depth), and `d = min(d + Δ, 1)`. After `max_steps` fetches, or at the first solid point:
//!
//! - **solid point found** at `d_in` after the free `d_out`: `binary` halvings between them on
//!   the height texture ([`binary_search`], the same `H`), returning the solid bound, as relief
//!   does (a solid first sample, `H = 0` at the entry, is the hit itself: no halvings);
//! - **none found**: the depth reached, with no halving: with conservative cones a point of free
//!   space in front of the true hit, never past it.
//!
//! - **Conservative** cones ([`trace_cone`]) are empty, also at bilinear apexes (the map is
//!   built so, [`crate::baked::cone_map`]): every step stays in free space, so the march only
//!   approaches the surface (Dummer's stepping converges to it without crossing) and the result
//!   is never past the true first hit (up to `f32` rounding) — unless the minimum step is on.
//! - **Relaxed** cones ([`trace_relaxed_cone`]) may hold surface, but only where it faces the
//!   cone's axis, so a step from the axis crosses the surface at most once: the first step that
//!   lands inside brackets the hit for the binary search. Exact at texel-centre apexes; between
//!   them the interpolated ratio carries no guarantee.
//! - **Minimum step** (`min_step`, Bán et al., on by default; off reproduces Dummer and
//!   Policarpo): `Δ = max(Δ, the depth to the ray's next cell border)` ([`cone_min_step`]; a
//!   cell is the bilinear patch between texel centres, borders at integer texel coordinates,
//!   one within [`CELL_SNAP`] of the ray counting as crossed). Near a surface the cone steps
//!   shrink geometrically; the minimum step leaves the current cell in one step, which may
//!   cross a hit inside the cell (rarely: the tests measure how often).
//!
//! Fetch counting: every texture read is one fetch and goes to `height_fetches` — a cone
//! sample (depth and ratio from one texture) or a binary-search sample; `depthmap_fetches` is
//! 0. A sample at `d >= 1` is solid without a fetch.

use super::common::{binary_search, Fetcher, Trace};
use super::MethodError;
use crate::baked::pyramid::CELL_SNAP;
use crate::baked::ConeMap;
use crate::height::HeightField;
use crate::lod::{lod_binary, lod_steps, Surface};
use crate::ray::ViewRay;

/// Parameters of both cone-stepping methods.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ConeParams {
    /// The most cone steps (fetches of the cone texture), at least 1.
    pub max_steps: u32,
    /// Binary-search halvings after a solid point is found.
    pub binary: u32,
    /// Bán et al.'s minimum step to the next cell border (off: Dummer's / Policarpo's step).
    pub min_step: bool,
}

impl Default for ConeParams {
    /// 15 cone steps and 6 halvings (the GPU Gems 3 chapter's), minimum step on.
    fn default() -> Self {
        Self {
            max_steps: 15,
            binary: 6,
            min_step: true,
        }
    }
}

impl ConeParams {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`MethodError::Invalid`] for `max_steps` outside `1..=4096` or `binary` above 32.
    pub fn validate(&self) -> Result<(), MethodError> {
        if self.max_steps == 0 || self.max_steps > 4096 || self.binary > 32 {
            return Err(MethodError::Invalid(format!(
                "cone max_steps {} (1..=4096), binary {} (0..=32)",
                self.max_steps, self.binary
            )));
        }
        Ok(())
    }
}

/// One fetch of the cone texture: `(H, c)` at the ray's point of depth `d`. WGSL twin:
/// `sample_cone`.
#[inline]
#[must_use]
pub fn sample_cone(field: &HeightField, cones: &ConeMap, ray: &ViewRay, d: f32) -> (f32, f32) {
    let uv = ray.uv_at(d);
    cones.sample(field, uv.x, uv.y)
}

/// The ray's texel-space horizontal speed `|(slope.x W, slope.y H)|`: texels per unit of depth.
/// WGSL twin: `cone_speed`.
#[inline]
#[must_use]
pub fn cone_speed(field: &HeightField, ray: &ViewRay) -> f32 {
    let sx = ray.slope.x * field.width() as f32;
    let sy = ray.slope.y * field.height() as f32;
    (sx * sx + sy * sy).sqrt()
}

/// The depth advance to the boundary of the cone of ratio `ratio` whose apex is `gap = H − d`
/// below the ray's point, for a ray of horizontal speed `speed`: `ratio gap / (speed + ratio)`;
/// `gap` for a vertical ray. WGSL twin: `cone_step`.
#[inline]
#[must_use]
pub fn cone_step(ratio: f32, gap: f32, speed: f32) -> f32 {
    if speed <= 0.0 {
        return gap;
    }
    ratio * gap / (speed + ratio)
}

/// The depth advance from texel-space coordinate `x` to the next integer (cell border) along
/// `sx` per unit of depth; a border within [`CELL_SNAP`] ahead counts as crossed (the one after
/// it is taken). Infinite for `sx = 0`. WGSL twin: `border_step`.
#[inline]
#[must_use]
pub fn border_step(x: f32, sx: f32) -> f32 {
    if sx > 0.0 {
        let mut next = x.floor() + 1.0;
        if next - x < CELL_SNAP {
            next += 1.0;
        }
        (next - x) / sx
    } else if sx < 0.0 {
        let mut next = x.ceil() - 1.0;
        if x - next < CELL_SNAP {
            next -= 1.0;
        }
        (next - x) / sx
    } else {
        f32::INFINITY
    }
}

/// Bán et al.'s minimum step at depth `d`: the depth to the ray's next cell border (texel
/// space `x = u W − 0.5`), 0 for a vertical ray. WGSL twin: `cone_min_step`.
#[inline]
#[must_use]
pub fn cone_min_step(field: &HeightField, ray: &ViewRay, d: f32) -> f32 {
    let uv = ray.uv_at(d);
    let w = field.width() as f32;
    let h = field.height() as f32;
    let step = border_step(uv.x * w - 0.5, ray.slope.x * w)
        .min(border_step(uv.y * h - 0.5, ray.slope.y * h));
    if step.is_finite() {
        step
    } else {
        0.0
    }
}

/// The outcome of the cone march ([`cone_march`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConeMarch {
    /// The last depth found free (0 when the first sample is solid).
    pub outside: f32,
    /// The first depth found solid, if any.
    pub inside: Option<f32>,
    /// The depth reached (the next step's start; `inside` when one was found).
    pub reached: f32,
    /// Fetches of the cone texture.
    pub fetches: u32,
}

/// The cone march shared by both methods: at most `max_steps` fetches, stepping to the cone's
/// boundary (and at least to the next cell border with `min_step`) until a solid sample.
/// WGSL twin: `cone_march`.
#[must_use]
pub fn cone_march(
    field: &HeightField,
    cones: &ConeMap,
    ray: &ViewRay,
    params: ConeParams,
) -> ConeMarch {
    cone_march_at(Surface::base(field), cones, ray, params)
}

/// [`cone_march`] on `surface` (a level of detail, [`crate::lod`]). Above level 0 the steps are
/// scaled to the level ([`lod_steps`]), the gap `H − d` is the level's (its fetches counted
/// besides the cone texture's) and the ratio is level 0's: a conservative cone map is then no
/// longer a bound of the surface traced (the level's mean can rise into a level-0 cone), so the
/// march can step past a hit there, as the relaxed cones do everywhere. WGSL twin:
/// `cone_march_at`.
#[must_use]
pub fn cone_march_at(
    surface: Surface<'_>,
    cones: &ConeMap,
    ray: &ViewRay,
    params: ConeParams,
) -> ConeMarch {
    let field = surface.field();
    let mut level = Fetcher::on(surface, ray);
    let speed = cone_speed(field, ray);
    let max_steps = lod_steps(params.max_steps, surface.level());
    let mut d = 0.0f32;
    let mut outside = 0.0f32;
    let mut fetches = 0u32;
    for _ in 0..max_steps {
        if d >= 1.0 {
            // Depth 1 is solid by definition (H <= 1): no fetch.
            return ConeMarch {
                outside,
                inside: Some(1.0),
                reached: 1.0,
                fetches: fetches + level.height_fetches,
            };
        }
        let (mut h, c) = sample_cone(field, cones, ray, d);
        fetches += 1;
        if !surface.is_base() {
            h = level.fetch_height(d);
        }
        if d >= h {
            return ConeMarch {
                outside,
                inside: Some(d),
                reached: d,
                fetches: fetches + level.height_fetches,
            };
        }
        outside = d;
        let mut step = cone_step(c, h - d, speed);
        if params.min_step {
            step = step.max(cone_min_step(field, ray, d));
        }
        d = (d + step).min(1.0);
    }
    ConeMarch {
        outside,
        inside: None,
        reached: d,
        fetches: fetches + level.height_fetches,
    }
}

/// The march followed by the binary search (or not, where no solid point was found).
fn finish(surface: Surface<'_>, ray: &ViewRay, m: ConeMarch, binary: u32) -> Trace {
    let hit_d = match m.inside {
        Some(inside) if inside > m.outside => {
            let mut f = Fetcher::on(surface, ray);
            let hit = binary_search(
                &mut f,
                m.outside,
                inside,
                lod_binary(binary, surface.level()),
            );
            return Trace {
                hit_d: hit,
                height_fetches: m.fetches + f.height_fetches,
                depthmap_fetches: 0,
            };
        }
        Some(inside) => inside,
        None => m.reached,
    };
    Trace {
        hit_d,
        height_fetches: m.fetches,
        depthmap_fetches: 0,
    }
}

/// Conservative cone stepping of one ray (`cones` a [`crate::baked::ConeKind::Conservative`]
/// map of `field`): Dummer's march, the robust minimum step with `min_step`, then `binary`
/// halvings if a solid point was reached. WGSL twin: `trace_cone`.
#[must_use]
pub fn trace_cone(
    field: &HeightField,
    cones: &ConeMap,
    ray: &ViewRay,
    params: ConeParams,
) -> Trace {
    trace_cone_at(Surface::base(field), cones, ray, params)
}

/// [`trace_cone`] on `surface` (a level of detail; see [`cone_march_at`]). WGSL twin:
/// `trace_cone_at`.
#[must_use]
pub fn trace_cone_at(
    surface: Surface<'_>,
    cones: &ConeMap,
    ray: &ViewRay,
    params: ConeParams,
) -> Trace {
    finish(
        surface,
        ray,
        cone_march_at(surface, cones, ray, params),
        params.binary,
    )
}

/// Relaxed cone stepping of one ray (`cones` a [`crate::baked::ConeKind::Relaxed`] map of
/// `field`): relaxed cone steps until the first solid sample (the minimum step with
/// `min_step`), then `binary` halvings between the last free and the first solid point. WGSL
/// twin: `trace_relaxed_cone`.
#[must_use]
pub fn trace_relaxed_cone(
    field: &HeightField,
    cones: &ConeMap,
    ray: &ViewRay,
    params: ConeParams,
) -> Trace {
    trace_relaxed_cone_at(Surface::base(field), cones, ray, params)
}

/// [`trace_relaxed_cone`] on `surface` (a level of detail; see [`cone_march_at`]). WGSL twin:
/// `trace_relaxed_cone_at`.
#[must_use]
pub fn trace_relaxed_cone_at(
    surface: Surface<'_>,
    cones: &ConeMap,
    ray: &ViewRay,
    params: ConeParams,
) -> Trace {
    finish(
        surface,
        ray,
        cone_march_at(surface, cones, ray, params),
        params.binary,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baked::{ConeGenerator, ConeKind};
    use crate::builtin::Builtin;
    use crate::exact;
    use crate::methods::{relief, Method, MethodError, Precomputed, ReliefParams, Tracer};
    use crate::metrics::pixel_error;
    use glam::{Vec2, Vec3};
    use rayon::prelude::*;

    /// A smooth tileable random field (a few sines of integer frequencies).
    fn smooth(size: u32, seed: u64) -> HeightField {
        let mut state = seed;
        let mut next = move || {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let terms: Vec<(f64, f64, f64, f64)> = (0..5)
            .map(|_| {
                (
                    (next() * 3.0).floor() + 1.0,
                    (next() * 3.0).floor() + 1.0,
                    next() * std::f64::consts::TAU,
                    0.06 + 0.08 * next(),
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

    /// Rays entering on an `n × n` jittered grid of one tile, all along the tangent-space view
    /// of polar angle `theta` and azimuth `az` (degrees), depth scale `scale`.
    fn rays(n: u32, theta: f32, az: f32, scale: f32) -> Vec<ViewRay> {
        let (t, a) = (theta.to_radians(), az.to_radians());
        let v = Vec3::new(t.sin() * a.cos(), t.sin() * a.sin(), -t.cos());
        let mut out = Vec::new();
        for j in 0..n {
            for i in 0..n {
                // A fixed irrational jitter so entries do not line up with texel centres.
                let ju = ((i * 7 + j * 13) as f32 * 0.618_034).fract();
                let jv = ((i * 11 + j * 5) as f32 * 0.414_213_6).fract();
                let entry = Vec2::new((i as f32 + ju) / n as f32, (j as f32 + jv) / n as f32);
                out.push(ViewRay::from_tangent(entry, v, scale));
            }
        }
        out
    }

    #[test]
    fn params_validate() {
        assert!(ConeParams::default().validate().is_ok());
        for p in [
            ConeParams {
                max_steps: 0,
                ..ConeParams::default()
            },
            ConeParams {
                max_steps: 4097,
                ..ConeParams::default()
            },
            ConeParams {
                binary: 33,
                ..ConeParams::default()
            },
        ] {
            assert!(matches!(p.validate(), Err(MethodError::Invalid(_))));
        }
    }

    #[test]
    fn tracer_checks_the_cone_map() {
        let field = smooth(32, 1);
        let cons = ConeMap::build(&field, ConeKind::Conservative, ConeGenerator::Exact);
        let rel = ConeMap::build(&field, ConeKind::Relaxed, ConeGenerator::Exact);
        let p = ConeParams::default();
        fn with<'a>(
            field: &'a HeightField,
            m: Method,
            c: Option<&'a ConeMap>,
        ) -> Result<Tracer<'a>, MethodError> {
            Tracer::with_precomputed(
                field,
                0.1,
                m,
                Precomputed {
                    cones: c,
                    ..Precomputed::default()
                },
            )
        }
        assert!(matches!(
            with(&field, Method::Cone(p), None),
            Err(MethodError::MissingConeMap("cone"))
        ));
        assert!(matches!(
            with(&field, Method::Cone(p), Some(&rel)),
            Err(MethodError::WrongConeKind {
                method: "cone",
                expected: ConeKind::Conservative,
                got: ConeKind::Relaxed
            })
        ));
        assert!(matches!(
            with(&field, Method::RelaxedCone(p), Some(&cons)),
            Err(MethodError::WrongConeKind { .. })
        ));
        let other = smooth(32, 2);
        let foreign = ConeMap::build(&other, ConeKind::Relaxed, ConeGenerator::Exact);
        assert!(matches!(
            with(&field, Method::RelaxedCone(p), Some(&foreign)),
            Err(MethodError::IncompatibleBaked(_))
        ));
        let bad = ConeParams { max_steps: 0, ..p };
        assert!(matches!(
            with(&field, Method::Cone(bad), Some(&cons)),
            Err(MethodError::Invalid(_))
        ));
        let t = with(&field, Method::Cone(p), Some(&cons)).unwrap();
        assert_eq!(t.method().name(), "cone");
        assert!(Method::RelaxedCone(p).needs_cone_map());
        assert_eq!(Method::RelaxedCone(p).name(), "relaxed-cone");
        assert_eq!(Method::RelaxedCone(p).cone_kind(), Some(ConeKind::Relaxed));
        assert!(!Method::Exact.needs_cone_map());
        let ray = ViewRay::from_tangent(Vec2::new(0.3, 0.7), Vec3::new(0.4, 0.1, -1.0), 0.1);
        assert_eq!(t.trace(&ray), trace_cone(&field, &cons, &ray, p));
        let t = with(&field, Method::RelaxedCone(p), Some(&rel)).unwrap();
        assert_eq!(t.trace(&ray), trace_relaxed_cone(&field, &rel, &ray, p));
    }

    #[test]
    fn vertical_ray_lands_on_the_sample_and_counts_fetches() {
        let field = smooth(16, 3);
        let cons = ConeMap::build(&field, ConeKind::Conservative, ConeGenerator::Exact);
        let ray = ViewRay::new(Vec2::new(0.37, 0.61), Vec2::ZERO);
        let p = ConeParams::default();
        let t = trace_cone(&field, &cons, &ray, p);
        let h = field.sample(0.37, 0.61);
        assert_eq!(t.hit_d, h);
        // One step to H, one fetch finding it solid, then the halvings.
        assert_eq!(t.height_fetches, 2 + p.binary);
        assert_eq!(t.depthmap_fetches, 0);
        // A surface at depth 0 is hit at the first fetch, without halvings.
        let flat = HeightField::from_depths(4, 4, vec![0.0; 16]).unwrap();
        let fm = ConeMap::build(&flat, ConeKind::Conservative, ConeGenerator::Exact);
        let r = ViewRay::from_tangent(Vec2::new(0.2, 0.2), Vec3::new(0.5, 0.0, -1.0), 0.1);
        let t = trace_cone(&flat, &fm, &r, p);
        assert_eq!((t.hit_d, t.height_fetches), (0.0, 1));
    }

    #[test]
    fn border_step_leaves_the_cell() {
        assert_eq!(border_step(2.25, 0.5), 1.5);
        assert_eq!(border_step(2.25, -0.25), -(1.0 - 2.25) / 0.25 - 4.0);
        assert_eq!(border_step(3.0, 1.0), 1.0);
        assert_eq!(border_step(3.0, -1.0), 1.0);
        // Within CELL_SNAP of a border: the next one.
        assert!((border_step(2.999_9, 1.0) - 1.000_1).abs() < 1e-4);
        assert_eq!(border_step(1.0, 0.0), f32::INFINITY);
    }

    /// Rays past the exact first hit (by more than `tol`) and the largest excess.
    fn past_exact(
        field: &HeightField,
        cones: &ConeMap,
        rays: &[ViewRay],
        p: ConeParams,
        tol: f64,
    ) -> (usize, f64) {
        rays.par_iter()
            .map(|r| {
                let e = exact::first_hit(field, r).d;
                let over = f64::from(trace_cone(field, cones, r, p).hit_d) - e;
                (usize::from(over > tol), over)
            })
            .reduce(|| (0, f64::NEG_INFINITY), |a, b| (a.0 + b.0, a.1.max(b.1)))
    }

    /// Conservative cone stepping never passes the exact first hit without the minimum step,
    /// on thin walls, spikes, terraces, pyramids and a smooth field, views from 30° to grazing
    /// 88°. With the minimum step it may: measured and printed (`-- --nocapture`).
    #[test]
    fn conservative_never_past_the_exact_hit() {
        let fields = [
            ("thin-walls", Builtin::ThinWalls.build(64)),
            ("spikes", Builtin::Spikes.build(64)),
            ("terraces", Builtin::Terraces.build(64)),
            ("pyramids", Builtin::Pyramids.build(64)),
            ("smooth", smooth(64, 5)),
        ];
        let tol = 1e-4;
        let (mut skipped, mut skipped_wrong, mut solid_bound, mut total) = (0, 0, 0, 0);
        for (name, field) in &fields {
            let cones = ConeMap::build(field, ConeKind::Conservative, ConeGenerator::Exact);
            for theta in [30.0, 60.0, 80.0, 85.0, 88.0] {
                for az in [0.0, 30.0] {
                    let rays = rays(48, theta, az, 0.1);
                    for steps in [15, 64] {
                        let p = ConeParams {
                            max_steps: steps,
                            binary: 6,
                            min_step: false,
                        };
                        let (bad, worst) = past_exact(field, &cones, &rays, p, tol);
                        assert_eq!(
                            bad, 0,
                            "{name} θ {theta} az {az} {steps} steps: {bad} hits past the exact one (worst {worst:e})"
                        );
                        let robust = ConeParams {
                            min_step: true,
                            ..p
                        };
                        let (a, b, c) = min_step_skips(field, &cones, &rays, robust, tol);
                        skipped += a;
                        skipped_wrong += b;
                        solid_bound += c;
                        total += rays.len();
                    }
                }
            }
        }
        println!(
            "minimum step on: the march skips the first hit (last free depth past it) on {skipped} of {total} rays ({:.3} %), {skipped_wrong} of them on the wrong surface ({:.3} %); {solid_bound} hits ({:.1} %) are the binary search's solid bound more than {tol} past the hit (the bracket holds it)",
            100.0 * skipped as f64 / total as f64,
            100.0 * skipped_wrong as f64 / total as f64,
            100.0 * solid_bound as f64 / total as f64,
        );
    }

    /// With the minimum step: rays whose march skips the first hit (its last free depth is past
    /// it), those of them whose hit is on the wrong surface, and the other rays whose hit is
    /// more than `tol` past the exact one.
    fn min_step_skips(
        field: &HeightField,
        cones: &ConeMap,
        rays: &[ViewRay],
        p: ConeParams,
        tol: f64,
    ) -> (usize, usize, usize) {
        rays.par_iter()
            .map(|r| {
                let e = exact::first_hit(field, r).d;
                let m = cone_march(field, cones, r, p);
                let t = trace_cone(field, cones, r, p);
                let skipped = f64::from(m.outside) > e + tol;
                let wrong = skipped && pixel_error(field, r, t.hit_d).wrong_surface();
                let past = !skipped && f64::from(t.hit_d) > e + tol;
                (usize::from(skipped), usize::from(wrong), usize::from(past))
            })
            .reduce(|| (0, 0, 0), |a, b| (a.0 + b.0, a.1 + b.1, a.2 + b.2))
    }

    /// Relaxed cone stepping with many steps agrees with the exact intersector on at least 99 %
    /// of rays of smooth fields.
    #[test]
    fn relaxed_with_many_steps_agrees_with_exact_on_smooth_fields() {
        let fields = [
            ("smooth-5", smooth(64, 5)),
            ("smooth-9", smooth(48, 9)),
            ("bumps", Builtin::Bumps.build(64)),
        ];
        let p = ConeParams {
            max_steps: 256,
            binary: 16,
            min_step: true,
        };
        for (name, field) in &fields {
            let cones = ConeMap::build(field, ConeKind::Relaxed, ConeGenerator::Exact);
            for theta in [0.0, 45.0, 60.0, 80.0] {
                let rays = rays(48, theta, 30.0, 0.1);
                let wrong = rays
                    .par_iter()
                    .filter(|r| {
                        pixel_error(field, r, trace_relaxed_cone(field, &cones, r, p).hit_d)
                            .wrong_surface()
                    })
                    .count();
                let share = wrong as f64 / rays.len() as f64;
                println!(
                    "{name} θ {theta}: relaxed 256+16 wrong surface {:.3} %",
                    100.0 * share
                );
                assert!(
                    share <= 0.01,
                    "{name} θ {theta}: {:.3} % wrong",
                    100.0 * share
                );
            }
        }
    }

    /// The rocks at 256² (the 512² asset, 2 × 2 box-filtered), wrap.
    fn rocks_256() -> Option<HeightField> {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../assets/gray_rocks_disp_512.png");
        let full = crate::load::load(&path, crate::load::Convention::Height).ok()?;
        let d = full.depths();
        let w = full.width() as usize;
        let mut out = Vec::with_capacity(256 * 256);
        for j in 0..256 {
            for i in 0..256 {
                let s = d[2 * j * w + 2 * i]
                    + d[2 * j * w + 2 * i + 1]
                    + d[(2 * j + 1) * w + 2 * i]
                    + d[(2 * j + 1) * w + 2 * i + 1];
                out.push(s * 0.25);
            }
        }
        HeightField::from_depths(256, 256, out).ok()
    }

    /// The figures of the report: wrong-surface share against `exact` and mean height fetches
    /// on the rocks (256², depth scale 0.1, azimuth 30°), for cone 15+6 (minimum step on and
    /// off), relaxed 15+6 (exact and original cones) and relief 32+6. `cargo test --release -p
    /// depthrelief-bake --lib methods::cone -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn rocks_figures() {
        let Some(field) = rocks_256() else {
            println!("no rocks asset");
            return;
        };
        let cons = ConeMap::build(&field, ConeKind::Conservative, ConeGenerator::Exact);
        let rel = ConeMap::build(&field, ConeKind::Relaxed, ConeGenerator::Exact);
        let orig = ConeMap::build(&field, ConeKind::Relaxed, ConeGenerator::Original);
        for steps in [15, 32, 64] {
            let p = ConeParams {
                max_steps: steps,
                ..ConeParams::default()
            };
            let off = ConeParams {
                min_step: false,
                ..p
            };
            println!(
                "\nwrong surface / mean height fetches / share of rays that found no solid point, cones at {steps}+6"
            );
            println!("| θ | cone | cone, no min step | relaxed, exact cones | relaxed, exact cones, no min step | relaxed, original cones | relief 32+6 |");
            println!("| --- | --- | --- | --- | --- | --- | --- |");
            for theta in [0.0, 45.0, 60.0, 80.0, 85.0] {
                let rays = rays(128, theta, 30.0, 0.1);
                // The cone variants, then relief (`None`).
                let variants: [Option<(&ConeMap, ConeParams)>; 6] = [
                    Some((&cons, p)),
                    Some((&cons, off)),
                    Some((&rel, p)),
                    Some((&rel, off)),
                    Some((&orig, p)),
                    None,
                ];
                let mut row = format!("| {theta}° |");
                for variant in variants {
                    let (wrong, fetches, open) = rays
                        .par_iter()
                        .map(|r| {
                            let (t, open) = match variant {
                                Some((map, q)) => (
                                    if map.kind() == ConeKind::Relaxed {
                                        trace_relaxed_cone(&field, map, r, q)
                                    } else {
                                        trace_cone(&field, map, r, q)
                                    },
                                    cone_march(&field, map, r, q).inside.is_none(),
                                ),
                                None => (
                                    relief::trace_relief(&field, r, ReliefParams::default()),
                                    false,
                                ),
                            };
                            (
                                usize::from(pixel_error(&field, r, t.hit_d).wrong_surface()),
                                u64::from(t.height_fetches),
                                usize::from(open),
                            )
                        })
                        .reduce(|| (0, 0, 0), |a, b| (a.0 + b.0, a.1 + b.1, a.2 + b.2));
                    let n = rays.len() as f64;
                    row += &format!(
                        " {:.2} % / {:.1} / {:.1} % |",
                        100.0 * wrong as f64 / n,
                        fetches as f64 / n,
                        100.0 * open as f64 / n
                    );
                }
                println!("{row}");
            }
        }
    }
}
