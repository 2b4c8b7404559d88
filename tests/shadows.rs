//! Self-shadows from the depth maps (paper 4.1) on the CPU reference, measured against the
//! exact shadow test: the acceptance floor (on the rocks plane and the default scene, light at
//! θ = 45° and 70°, at most 1 % wrong lit/shadow verdicts with at least 40 % fewer shadow
//! fetches than relief's march), the step-size sweep behind the default, the exact test
//! against a dense march, and tests of the tests (a perturbed record, a wrong light, shuffled
//! verdicts must fail).
//!
//! The verdicts are checked **from the ray record alone**: each case renders its view ray hits
//! with the depth-map method, runs the shadow test, writes the record's channels (`lit`,
//! `light_slope_u`, `light_slope_v`) and hands the record to
//! `metrics::compare_shadows_to_exact`, which recomputes the exact verdict from the record's
//! own channels.

mod common;

use common::{light_scenes, rocks};

use depthrelief::bake::baked::{MinPyramid, SafeStarts};
use depthrelief::bake::builtin::Builtin;
use depthrelief::bake::methods::{DepthMapParams, Method, Precomputed, Tracer};
use depthrelief::bake::metrics::{compare_shadows_to_exact, ShadowStats};
use depthrelief::bake::record::RayRecord;
use depthrelief::bake::scene::{pixel_rays, SceneKind, SceneParams};
use depthrelief::bake::shadow::{
    light_slope, shadow_exact, shadow_ray, ShadowMethod, ShadowParams, ShadowTracer,
    SHADOW_TOLERANCE,
};
use depthrelief::bake::{shade, Bake, DepthMapSet, HeightField};
use glam::Vec2;
use rayon::prelude::*;

const DEPTH_SCALE: f32 = 0.1;
/// Image side of the measured renders.
const SIDE: u32 = 200;

/// The world light of `--light AZ,THETA`: azimuth AZ around +Y, THETA from +Y (the plane's
/// normal).
fn light(az: f32, theta: f32) -> glam::Vec3 {
    shade::light_direction(az, 90.0 - theta)
}

/// A rendered record (depth-map view rays) with the shadow channels of `method`, and the
/// record's mean shadow fetches.
fn shadow_record(
    field: &HeightField,
    maps: &DepthMapSet,
    kind: SceneKind,
    view: (f32, f32),
    toward_light: glam::Vec3,
    method: ShadowMethod,
    params: ShadowParams,
) -> (RayRecord, f64) {
    let scene = SceneParams::new(kind, SIDE, SIDE)
        .with_view(view.0, view.1)
        .with_depth_scale(DEPTH_SCALE);
    let rays = pixel_rays(&scene).unwrap();
    let view_tracer = Tracer::new(
        field,
        DEPTH_SCALE,
        Method::DepthMap(DepthMapParams::default()),
        Some(maps),
    )
    .unwrap();
    // depthmap-exact reads the pyramid and the safe starts on the maps' grid.
    let exact_data = method.needs_safe_starts().then(|| {
        let starts = SafeStarts::build(
            field,
            DEPTH_SCALE,
            maps.directions,
            maps.resolution,
            maps.bits,
        )
        .unwrap();
        (MinPyramid::build(field), starts)
    });
    let data = Precomputed {
        maps: Some(maps),
        pyramid: exact_data.as_ref().map(|d| &d.0),
        starts: exact_data.as_ref().map(|d| &d.1),
        cones: None,
        mips: None,
    };
    let shadow = ShadowTracer::with_precomputed(field, DEPTH_SCALE, method, params, data).unwrap();
    let per: Vec<Option<_>> = rays
        .par_iter()
        .map(|p| {
            p.as_ref().map(|p| {
                let t = view_tracer.trace(&p.ray);
                let ls = light_slope(p.to_tangent(toward_light), DEPTH_SCALE);
                (p.ray, t, ls, shadow.test(&p.ray, t.hit_d, ls))
            })
        })
        .collect();
    let mut rec = RayRecord::new(SIDE, SIDE);
    let n = rec.pixels();
    let (mut su, mut sv, mut lit) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let (mut fetches, mut tested) = (0u64, 0u64);
    for (i, p) in per.iter().enumerate() {
        if let Some((ray, t, ls, s)) = p {
            rec.set(i, ray, t.hit_d, t.height_fetches, t.depthmap_fetches);
            let ls = ls.unwrap_or(Vec2::NAN);
            su[i] = ls.x;
            sv[i] = ls.y;
            lit[i] = if s.lit { 1.0 } else { 0.0 };
            if ls.is_finite() {
                fetches += u64::from(s.fetches());
                tested += 1;
            }
        }
    }
    rec.set_optional("light_slope_u", su);
    rec.set_optional("light_slope_v", sv);
    rec.set_optional("lit", lit);
    (rec, fetches as f64 / tested.max(1) as f64)
}

struct Figures {
    stats: ShadowStats,
    dm_fetches: f64,
    relief_fetches: f64,
    relief_wrong: f64,
}

fn measure(
    field: &HeightField,
    maps: &DepthMapSet,
    kind: SceneKind,
    view: (f32, f32),
    theta: f32,
    linear: u32,
) -> Figures {
    measure_at(field, maps, kind, view, (45.0, theta), linear)
}

fn measure_at(
    field: &HeightField,
    maps: &DepthMapSet,
    kind: SceneKind,
    view: (f32, f32),
    light_dir: (f32, f32),
    linear: u32,
) -> Figures {
    let params = ShadowParams {
        linear,
        ..ShadowParams::default()
    };
    let l = light(light_dir.0, light_dir.1);
    let (rec, dm_fetches) =
        shadow_record(field, maps, kind, view, l, ShadowMethod::DepthMap, params);
    let (rrec, relief_fetches) =
        shadow_record(field, maps, kind, view, l, ShadowMethod::Relief, params);
    let stats = compare_shadows_to_exact(field, &rec, params.tolerance).unwrap();
    let relief = compare_shadows_to_exact(field, &rrec, params.tolerance).unwrap();
    Figures {
        stats,
        dm_fetches,
        relief_fetches,
        relief_wrong: relief.lit_wrong_share,
    }
}

/// The acceptance check at the default step (`DEFAULT_SHADOW_LINEAR` = 128). Measured
/// (200 × 200, 8-bit 32² maps of 32 × 16 directions, view rays by the depth-map method):
///
/// | scene | light θ | tested px | exact lit | lit wrong (depth map) | (relief) | shadow fetches depth map | relief | fewer |
/// | --- | --- | --- | --- | --- | --- | --- | --- | --- |
/// | rocks plane | 45° | 40000 | 70.1 % | 0.19 % | 0.19 % | 17.96 | 68.72 | 73.9 % |
/// | rocks plane | 70° | 40000 | 48.6 % | 0.67 % | 0.69 % | 17.20 | 65.31 | 73.7 % |
/// | pyramids sphere | 45° | 20647 | 74.6 % | 0.17 % | 0.14 % | 21.34 | 70.24 | 69.6 % |
/// | pyramids sphere | 70° | 22881 | 83.0 % | 0.10 % | 0.09 % | 20.43 | 73.20 | 72.1 % |
///
/// (Shadow fetches count the depth-map fetch of the depth-map test too.)
#[test]
fn depthmap_shadows_meet_the_acceptance_floor() {
    let mut failures = Vec::new();
    for (name, field, kind, view) in light_scenes() {
        let maps = Bake::new(DEPTH_SCALE).build(&field).unwrap();
        for theta in [45.0, 70.0] {
            let f = measure(
                &field,
                &maps,
                kind,
                view,
                theta,
                ShadowParams::default().linear,
            );
            let s = f.stats;
            let fewer = 1.0 - f.dm_fetches / f.relief_fetches;
            eprintln!(
                "{name} light {theta}: {} tested of {} relief px, exact lit {:.1} %, lit wrong {:.3} % (missed {:.3} %, false {:.3} %; relief {:.3} %), shadow fetches {:.2} vs relief {:.2}: {:.1} % fewer",
                s.tested_pixels,
                s.relief_pixels,
                100.0 * s.exact_lit_share,
                100.0 * s.lit_wrong_share,
                100.0 * s.missed_shadow_share,
                100.0 * s.false_shadow_share,
                100.0 * f.relief_wrong,
                f.dm_fetches,
                f.relief_fetches,
                100.0 * fewer
            );
            if s.tested_pixels < 15_000 {
                failures.push(format!("{name} {theta}: {} tested pixels", s.tested_pixels));
            }
            if s.lit_wrong_share > 0.01 {
                failures.push(format!(
                    "{name} {theta}: lit wrong {:.4}",
                    s.lit_wrong_share
                ));
            }
            if fewer < 0.40 {
                failures.push(format!("{name} {theta}: only {:.3} fewer fetches", fewer));
            }
            // Both verdicts occur: the scene has shadows to get wrong.
            if !(0.2..0.95).contains(&s.exact_lit_share) {
                failures.push(format!("{name} {theta}: lit share {}", s.exact_lit_share));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// `--shadows depthmap-exact` gives the exact test's verdict on >= 99.9 % of the tested pixels
/// at light θ 45° and 70°, on the rocks plane and the default scene, the same scenes and view
/// rays as above: its safe start and exact walk make it a replacement for the exact test, not
/// an approximation of it. Its shadow fetches are printed beside the depth-map test's so the
/// cost of that exactness can be read off the output.
#[test]
fn depthmap_exact_shadows_agree_with_the_exact_test() {
    let mut failures = Vec::new();
    for (name, field, kind, view) in light_scenes() {
        let maps = Bake::new(DEPTH_SCALE).build(&field).unwrap();
        for theta in [45.0, 70.0] {
            let params = ShadowParams::default();
            let l = light(45.0, theta);
            let (rec, fetches) = shadow_record(
                &field,
                &maps,
                kind,
                view,
                l,
                ShadowMethod::DepthMapExact,
                params,
            );
            let (_, dm_fetches) =
                shadow_record(&field, &maps, kind, view, l, ShadowMethod::DepthMap, params);
            let s = compare_shadows_to_exact(&field, &rec, params.tolerance).unwrap();
            eprintln!(
                "{name} light {theta}: {} tested, exact lit {:.1} %, depthmap-exact lit wrong {:.4} %, shadow fetches {fetches:.2} (depth-map test at 1/{}: {dm_fetches:.2})",
                s.tested_pixels,
                100.0 * s.exact_lit_share,
                100.0 * s.lit_wrong_share,
                params.linear
            );
            if s.tested_pixels < 15_000 || s.lit_wrong_share > 0.001 {
                failures.push(format!("{name} {theta}: {s:?}"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A view off the acceptance scenes that once exposed a too-coarse default step: the rocks
/// plane seen from (30°, 50°), light from (120°, 70°). At `DEFAULT_SHADOW_LINEAR` the wrong
/// verdicts stay within 1 % (asserted), while the old default step of 1/32 is asserted to be
/// measurably worse (over 1.5 %), so the default cannot silently drift back (measured
/// 200 × 200: see the output).
#[test]
fn default_step_is_within_one_percent_on_the_rocks_seen_from_30_50() {
    let field = rocks();
    let maps = Bake::new(DEPTH_SCALE).build(&field).unwrap();
    let at = |linear| {
        measure_at(
            &field,
            &maps,
            SceneKind::Plane,
            (30.0, 50.0),
            (120.0, 70.0),
            linear,
        )
    };
    let default = at(ShadowParams::default().linear);
    let old = at(32);
    eprintln!(
        "rocks view 30,50 light 120,70: lit wrong at 1/{}: {:.3} % (relief {:.3} %), {:.2} shadow fetches (relief {:.2}); at 1/32: {:.3} %",
        ShadowParams::default().linear,
        100.0 * default.stats.lit_wrong_share,
        100.0 * default.relief_wrong,
        default.dm_fetches,
        default.relief_fetches,
        100.0 * old.stats.lit_wrong_share
    );
    assert!(default.stats.lit_wrong_share <= 0.01, "{:?}", default.stats);
    // The step is what matters: the old default is measurably worse on this view.
    assert!(old.stats.lit_wrong_share > 0.015, "{:?}", old.stats);
}

/// The step sweep behind `DEFAULT_SHADOW_LINEAR`, on the hardest case (rocks plane, light at
/// 70°). Measured (200 × 200): lit wrong at steps 1/32, 1/64, 1/96, 1/128: depth map 2.47 %,
/// 1.32 %, 0.95 %, 0.67 %; relief 2.52 %, 1.36 %, 0.95 %, 0.69 %. The misses are thin rock tips
/// the grazing light ray clips between two samples (median solid stretch 0.007 in depth, a
/// quarter of the 1/32 step), the same for both marches: the error follows the step, and the
/// depth-map start does not add to it. The fetch saving holds at every step (63 % to 74 %).
#[test]
fn verdict_error_follows_the_step_for_both_marches() {
    let field = rocks();
    let maps = Bake::new(DEPTH_SCALE).build(&field).unwrap();
    let mut last = (1.0f64, 1.0f64);
    for linear in [32, 64, 128] {
        let f = measure(&field, &maps, SceneKind::Plane, (0.0, 45.0), 70.0, linear);
        let dm = f.stats.lit_wrong_share;
        eprintln!(
            "steps 1/{linear}: lit wrong depth map {:.3} %, relief {:.3} %; fetches {:.2} vs {:.2}",
            100.0 * dm,
            100.0 * f.relief_wrong,
            f.dm_fetches,
            f.relief_fetches
        );
        // Finer steps, fewer wrong verdicts, for both.
        assert!(dm < last.0 && f.relief_wrong < last.1, "1/{linear}");
        // The depth-map start costs at most a quarter point of verdicts over relief's march.
        assert!(
            dm <= f.relief_wrong + 0.0025,
            "1/{linear}: {dm} vs {}",
            f.relief_wrong
        );
        assert!(f.dm_fetches < 0.6 * f.relief_fetches, "1/{linear}");
        last = (dm, f.relief_wrong);
    }
    // At the view ray's step the floor is not met by either march (what the default avoids).
    let f = measure(&field, &maps, SceneKind::Plane, (0.0, 45.0), 70.0, 32);
    assert!(f.stats.lit_wrong_share > 0.01 && f.relief_wrong > 0.01);
}

/// The exact shadow test against a dense march (steps of 1e-4 in depth, in `f64`) on random
/// hits and lights: the same verdict wherever the dense march is not within one of its steps
/// of the tolerance boundary.
#[test]
fn exact_test_agrees_with_a_dense_march() {
    let field = rocks();
    let mut disagree = 0;
    let mut n = 0;
    for k in 0..3000u32 {
        let h = |s: u32| {
            ((k.wrapping_mul(2654435761).wrapping_add(s * 40503)) % 10007) as f32 / 10007.0
        };
        let uv = Vec2::new(h(1), h(2));
        let d = field.sample(uv.x, uv.y);
        let ang = h(3) * std::f32::consts::TAU;
        let theta = h(4) * 1.3;
        let ls = DEPTH_SCALE * theta.tan() * Vec2::new(ang.cos(), ang.sin());
        let exact = shadow_exact(&field, uv, d, ls, SHADOW_TOLERANCE).lit;
        let ray = shadow_ray(uv, d, ls);
        let end = f64::from(d) - f64::from(SHADOW_TOLERANCE);
        let mut dense_lit = true;
        let mut near_boundary = false;
        let mut t = 1e-4f64;
        while t < end {
            let u = f64::from(ray.entry.x) + f64::from(ray.slope.x) * t;
            let v = f64::from(ray.entry.y) + f64::from(ray.slope.y) * t;
            let gap = field.sample_f64(u, v) - t;
            if gap <= 0.0 {
                dense_lit = false;
                break;
            }
            if gap < 2e-4 {
                near_boundary = true;
            }
            t += 1e-4;
        }
        if near_boundary {
            continue;
        }
        n += 1;
        if exact != dense_lit {
            disagree += 1;
        }
    }
    eprintln!("exact vs dense march: {disagree} of {n} disagree");
    assert!(n > 2500);
    assert!(disagree as f64 <= 0.002 * n as f64, "{disagree} of {n}");
}

/// Tests of the test: a record whose verdicts are perturbed, a record made with another light,
/// and a record whose light slopes are perturbed must all fail the floor.
#[test]
fn perturbed_records_fail() {
    let field = rocks();
    let maps = Bake::new(DEPTH_SCALE).build(&field).unwrap();
    let params = ShadowParams::default();
    let l = light(45.0, 45.0);
    let (rec, _) = shadow_record(
        &field,
        &maps,
        SceneKind::Plane,
        (0.0, 45.0),
        l,
        ShadowMethod::DepthMap,
        params,
    );
    let good = compare_shadows_to_exact(&field, &rec, params.tolerance).unwrap();
    assert!(good.lit_wrong_share <= 0.01, "{good:?}");

    // 2 % of the relief pixels' verdicts flipped.
    let mut bad = rec.clone();
    let mut lit = bad.optional("lit").unwrap().to_vec();
    for v in lit.iter_mut().step_by(50) {
        *v = 1.0 - *v;
    }
    bad.set_optional("lit", lit);
    let s = compare_shadows_to_exact(&field, &bad, params.tolerance).unwrap();
    assert!(s.lit_wrong_share > 0.01, "flipped verdicts passed: {s:?}");

    // Verdicts made for a light 30° around: the record's light slopes say where the light was.
    let (other, _) = shadow_record(
        &field,
        &maps,
        SceneKind::Plane,
        (0.0, 45.0),
        light(75.0, 45.0),
        ShadowMethod::DepthMap,
        params,
    );
    let mut swapped = rec.clone();
    swapped.set_optional("lit", other.optional("lit").unwrap().to_vec());
    let s = compare_shadows_to_exact(&field, &swapped, params.tolerance).unwrap();
    assert!(
        s.lit_wrong_share > 0.01,
        "another light's verdicts passed: {s:?}"
    );

    // Light slopes recorded 50 % too long (a wrong depth scale): the exact test traces other
    // rays and disagrees.
    let mut stretched = rec.clone();
    for name in ["light_slope_u", "light_slope_v"] {
        let v: Vec<f32> = stretched
            .optional(name)
            .unwrap()
            .iter()
            .map(|x| x * 1.5)
            .collect();
        stretched.set_optional(name, v);
    }
    let s = compare_shadows_to_exact(&field, &stretched, params.tolerance).unwrap();
    assert!(
        s.lit_wrong_share > 0.01,
        "stretched light slopes passed: {s:?}"
    );

    // No shadow channels: no figures.
    assert!(compare_shadows_to_exact(&field, &RayRecord::new(2, 2), 0.02).is_none());
}

/// The light below the macro surface's horizon is shadowed without a fetch, and the
/// depth-map test needs maps of this very field.
#[test]
fn below_the_horizon_and_bad_inputs() {
    let field = Builtin::Bumps.build(64);
    let maps = Bake::new(DEPTH_SCALE)
        .directions(8, 4)
        .oversample(64)
        .resolution(16)
        .build(&field)
        .unwrap();
    let t = ShadowTracer::new(
        &field,
        DEPTH_SCALE,
        ShadowMethod::DepthMap,
        ShadowParams::default(),
        Some(&maps),
    )
    .unwrap();
    let ray = depthrelief::bake::ViewRay::new(Vec2::new(0.3, 0.3), Vec2::ZERO);
    let s = t.test(
        &ray,
        0.5,
        light_slope(glam::Vec3::new(1.0, 0.0, -0.1), DEPTH_SCALE),
    );
    assert!(!s.lit && s.fetches() == 0);
    let other = Builtin::Pyramids.build(64);
    assert!(ShadowTracer::new(
        &other,
        DEPTH_SCALE,
        ShadowMethod::DepthMap,
        ShadowParams::default(),
        Some(&maps)
    )
    .is_err());
    assert!(ShadowTracer::new(
        &field,
        DEPTH_SCALE,
        ShadowMethod::DepthMap,
        ShadowParams::default(),
        None
    )
    .is_err());
    let zero = ShadowParams {
        linear: 0,
        ..ShadowParams::default()
    };
    assert!(ShadowTracer::new(&field, DEPTH_SCALE, ShadowMethod::Relief, zero, None).is_err());
}
