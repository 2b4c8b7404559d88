//! Ambient occlusion from the depth maps (paper 4.2) on the CPU reference, measured against
//! the exact reference (256 stratified exact rays per point): the acceptance floor (mean
//! absolute error at most 0.05) for the run-time form at the default subset and the baked form,
//! on the rocks plane and the default scene; why the visibility test marches after the lookup;
//! the exact reference's own noise; and tests of the test (perturbed records must fail).
//!
//! The `ao` values are compared from a ray record (`metrics::compare_ao_to_exact` traces the
//! exact rays at the record's own hits).

mod common;

use common::{light_scenes, rocks};

use depthrelief::bake::ao::{
    ao_exact, AoDirections, AoMethod, AoParams, AoTracer, BakedAo, AO_TOLERANCE,
};
use depthrelief::bake::methods::{DepthMapParams, Method, Tracer};
use depthrelief::bake::metrics::{compare_ao_to_exact, AoStats};
use depthrelief::bake::record::RayRecord;
use depthrelief::bake::scene::{pixel_rays, SceneKind, SceneParams};
use depthrelief::bake::{Bake, DepthMapSet, HeightField};
use rayon::prelude::*;

const DEPTH_SCALE: f32 = 0.1;
/// Image side of the measured renders.
const SIDE: u32 = 96;
/// Relief pixels compared against the exact reference per record.
const MAX_PIXELS: usize = 3000;

/// A record of depth-map view rays with the `ao` channel from `ao` (a function of the hit), and
/// the mean AO fetches.
fn ao_record(
    field: &HeightField,
    maps: &DepthMapSet,
    kind: SceneKind,
    view: (f32, f32),
    ao: &(dyn Fn(glam::Vec2, f32, u64) -> (f32, u32) + Sync),
) -> (RayRecord, f64) {
    let scene = SceneParams::new(kind, SIDE, SIDE)
        .with_view(view.0, view.1)
        .with_depth_scale(DEPTH_SCALE);
    let rays = pixel_rays(&scene).unwrap();
    let tracer = Tracer::new(
        field,
        DEPTH_SCALE,
        Method::DepthMap(DepthMapParams::default()),
        Some(maps),
    )
    .unwrap();
    let per: Vec<Option<_>> = rays
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            p.as_ref().map(|p| {
                let t = tracer.trace(&p.ray);
                (p.ray, t, ao(p.ray.uv_at(t.hit_d), t.hit_d, i as u64))
            })
        })
        .collect();
    let mut rec = RayRecord::new(SIDE, SIDE);
    let mut values = vec![0.0; rec.pixels()];
    let (mut fetches, mut n) = (0u64, 0u64);
    for (i, p) in per.iter().enumerate() {
        if let Some((ray, t, (a, f))) = p {
            rec.set(i, ray, t.hit_d, t.height_fetches, t.depthmap_fetches);
            values[i] = *a;
            fetches += u64::from(*f);
            n += 1;
        }
    }
    rec.set_optional("ao", values);
    (rec, fetches as f64 / n.max(1) as f64)
}

fn against_exact(field: &HeightField, rec: &RayRecord) -> AoStats {
    compare_ao_to_exact(field, rec, DEPTH_SCALE, AO_TOLERANCE, 16, MAX_PIXELS).unwrap()
}

/// The acceptance check. Measured (96 × 96, every 4th (rocks) or 2nd (sphere) relief pixel
/// against 256 exact rays, 8-bit 32² maps of 32 × 16 directions, tolerance 0.02):
///
/// | scene | form | AO fetches / px | mean abs err | p99 | mean err | mean exact |
/// | --- | --- | --- | --- | --- | --- | --- |
/// | rocks plane | run time (3 bands × 8 azimuths) | 123.9 | 0.0315 | 0.112 | +0.0195 | 0.764 |
/// | rocks plane | baked (all 481 directions) | 1 | 0.0294 | 0.235 | +0.0239 | 0.764 |
/// | pyramids sphere | run time | 147.1 | 0.0170 | 0.068 | −0.0076 | 0.866 |
/// | pyramids sphere | baked | 1 | 0.0084 | 0.029 | +0.0055 | 0.866 |
///
/// (Run-time fetches: 24 depth-map fetches and the marches' height fetches.)
#[test]
fn runtime_and_baked_ao_meet_the_floor() {
    let params = AoParams::default();
    let mut failures = Vec::new();
    for (name, field, kind, view) in light_scenes() {
        let maps = Bake::new(DEPTH_SCALE).build(&field).unwrap();
        let runtime = AoTracer::new(
            &field,
            DEPTH_SCALE,
            AoMethod::Runtime,
            params,
            Some(&maps),
            None,
        )
        .unwrap();
        let baked_map = BakedAo::from_maps(&field, &maps, &params).unwrap();
        let baked = AoTracer::new(
            &field,
            DEPTH_SCALE,
            AoMethod::Baked,
            params,
            None,
            Some(&baked_map),
        )
        .unwrap();
        for (form, tracer) in [("runtime", &runtime), ("baked", &baked)] {
            let (rec, fetches) = ao_record(&field, &maps, kind, view, &|uv, d, seed| {
                let t = tracer.eval(uv, d, seed);
                (t.ao, t.fetches())
            });
            let s = against_exact(&field, &rec);
            eprintln!(
                "{name} {form}: {} of {} relief px, {:.1} AO fetches/px, mean abs err {:.4}, p99 {:.3}, mean err {:+.4}, mean exact {:.3}",
                s.pixels, s.relief_pixels, fetches, s.mean_abs_err, s.p99_abs_err, s.mean_err, s.mean_exact
            );
            if s.pixels < 2000 {
                failures.push(format!("{name} {form}: {} pixels", s.pixels));
            }
            if s.mean_abs_err > 0.05 {
                failures.push(format!("{name} {form}: mae {:.4}", s.mean_abs_err));
            }
            // There is occlusion to get wrong.
            if s.mean_exact > 0.95 {
                failures.push(format!("{name}: mean exact {}", s.mean_exact));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Why the visibility test marches after the lookup: the lookup alone (`p` seen from a
/// direction iff the stored first hit at `C` is not shallower than `p_d − tolerance`, one fetch
/// per direction) reads the min-downscaled block's shallowest hit, which for most points is
/// another ray's. Measured on the rocks plane at 32² maps: mean abs err ≈ 0.69 (everything
/// looks occluded); at 128² still ≈ 0.35 (the nearest texel's own ray lands elsewhere on the
/// slopes: a texel offset of 1/256 uv moves the hit by more than the tolerance).
#[test]
fn a_lookup_alone_is_not_enough() {
    let field = rocks();
    let maps = Bake::new(DEPTH_SCALE).build(&field).unwrap();
    let all = AoDirections::all(maps.directions);
    let lookup = |uv: glam::Vec2, d: f32, _seed: u64| {
        let mut a = 0.0;
        for s in &all.samples {
            let slope = depthrelief::bake::ao::layer_slope(maps.directions, s.layer, DEPTH_SCALE);
            if maps.fetch(s.layer, uv - slope * d) >= d - AO_TOLERANCE {
                a += s.weight;
            }
        }
        (a, all.len() as u32)
    };
    let (rec, _) = ao_record(&field, &maps, SceneKind::Plane, (0.0, 45.0), &lookup);
    let s = against_exact(&field, &rec);
    eprintln!(
        "lookup alone, 32² maps: mean abs err {:.4}, mean err {:+.4}",
        s.mean_abs_err, s.mean_err
    );
    assert!(s.mean_abs_err > 0.3 && s.mean_err < -0.3, "{s:?}");
}

/// The exact reference's own noise: 16² against 32² rays per point differ by little on
/// average, so it can referee errors of 0.05.
#[test]
fn exact_reference_converges() {
    let field = rocks();
    let mut diff = 0.0f64;
    let n = 300u32;
    for k in 0..n {
        let h = |s: u32| {
            ((k.wrapping_mul(2654435761).wrapping_add(s * 40503)) % 10007) as f32 / 10007.0
        };
        let uv = glam::Vec2::new(h(1), h(2));
        let d = field.sample(uv.x, uv.y);
        let a = ao_exact(&field, DEPTH_SCALE, uv, d, AO_TOLERANCE, 16, u64::from(k)).ao;
        let b = ao_exact(
            &field,
            DEPTH_SCALE,
            uv,
            d,
            AO_TOLERANCE,
            32,
            u64::from(k) + 99,
        )
        .ao;
        diff += f64::from((a - b).abs());
    }
    let mean = diff / f64::from(n);
    eprintln!("exact AO, 256 vs 1024 rays: mean abs difference {mean:.4}");
    assert!(mean < 0.015, "{mean}");
}

/// Tests of the test: the default run-time record passes; scaled, shifted or shuffled `ao`
/// channels fail.
#[test]
fn perturbed_records_fail() {
    let field = rocks();
    let maps = Bake::new(DEPTH_SCALE).build(&field).unwrap();
    let params = AoParams::default();
    let tracer = AoTracer::new(
        &field,
        DEPTH_SCALE,
        AoMethod::Runtime,
        params,
        Some(&maps),
        None,
    )
    .unwrap();
    let (rec, _) = ao_record(
        &field,
        &maps,
        SceneKind::Plane,
        (0.0, 45.0),
        &|uv, d, seed| {
            let t = tracer.eval(uv, d, seed);
            (t.ao, t.fetches())
        },
    );
    assert!(against_exact(&field, &rec).mean_abs_err <= 0.05);
    let with = |f: &dyn Fn(usize, &[f32]) -> f32| {
        let mut r = rec.clone();
        let old = rec.optional("ao").unwrap().to_vec();
        let v = (0..old.len()).map(|i| f(i, &old)).collect();
        r.set_optional("ao", v);
        against_exact(&field, &r).mean_abs_err
    };
    let scaled = with(&|i, v| v[i] * 0.85);
    let shifted = with(&|i, v| (v[i] - 0.08).max(0.0));
    // A row-major shift by 7 rows and 13 pixels: every pixel gets another point's AO.
    let shuffled = with(&|i, v| v[(i + 7 * SIDE as usize + 13) % v.len()]);
    eprintln!("perturbed: scaled {scaled:.4}, shifted {shifted:.4}, shuffled {shuffled:.4}");
    assert!(scaled > 0.05 && shifted > 0.05 && shuffled > 0.05);
    assert!(compare_ao_to_exact(&field, &RayRecord::new(2, 2), DEPTH_SCALE, 0.02, 4, 10).is_none());
}
