//! The CPU reference methods: exact fetch counts on fields where they can be worked out by
//! hand, odd / non-square / 1 × 1 maps, and the paper's claim on a small scene (depth maps
//! spend far fewer height fetches than relief mapping at equal steps, with no more wrong
//! surfaces). Fetch counts are exact and machine-independent, so they are asserted.

use depthrelief::bake::builtin::Builtin;
use depthrelief::bake::methods::{DepthMapParams, Method, PomParams, ReliefParams, Tracer};
use depthrelief::bake::metrics::pixel_error;
use depthrelief::bake::{Bake, HeightField, ViewRay};
use glam::{Vec2, Vec3};

fn flat(depth: f32, w: u32, h: u32) -> HeightField {
    HeightField::from_depths(w, h, vec![depth; (w * h) as usize]).unwrap()
}

fn down() -> ViewRay {
    ViewRay::new(Vec2::new(0.3, 0.7), Vec2::ZERO)
}

#[test]
fn relief_counts_on_a_flat_field() {
    // Depth 0.5 with 32 linear steps: samples 1/32 .. 16/32 (16 fetches), the 16th is solid;
    // then 6 binary halvings between 15/32 and 16/32, all free: the hit stays at 0.5.
    let f = flat(0.5, 8, 8);
    let t = Tracer::new(
        &f,
        0.1,
        Method::Relief(ReliefParams {
            linear: 32,
            binary: 6,
        }),
        None,
    )
    .unwrap()
    .trace(&down());
    assert_eq!(t.height_fetches, 16 + 6);
    assert_eq!(t.depthmap_fetches, 0);
    assert_eq!(t.hit_d, 0.5);
    // Depth 1 (the bottom): 31 fetches, the sample at d = 1 is solid by definition, no fetch.
    let f = flat(1.0, 8, 8);
    let t = Tracer::new(
        &f,
        0.1,
        Method::Relief(ReliefParams {
            linear: 32,
            binary: 0,
        }),
        None,
    )
    .unwrap()
    .trace(&down());
    assert_eq!((t.height_fetches, t.hit_d), (31, 1.0));
}

#[test]
fn pom_counts_on_a_flat_field() {
    // Straight down, Bevy's lerp gives one layer: fetch at 0 (0.5 deeper than 0), one layer
    // step to depth 1 (fetch, not deeper), re-fetch of the previous layer: 3 fetches, and the
    // interpolation lands exactly on 0.5.
    let f = flat(0.5, 8, 8);
    let t = Tracer::new(&f, 0.1, Method::Pom(PomParams { max_layers: 16.0 }), None)
        .unwrap()
        .trace(&down());
    assert_eq!(t.height_fetches, 3);
    assert_eq!(t.hit_d, 0.5);
}

#[test]
fn depthmap_counts_on_a_flat_field() {
    // The stored first hit is exactly 0.5 (8-bit: 127/255, floored), so the start is just
    // in front: one depth-map fetch, one fetch at the start (free), one linear step (solid),
    // 6 binary halvings.
    let f = flat(0.5, 16, 16);
    let set = Bake::new(0.1)
        .directions(8, 4)
        .oversample(16)
        .resolution(4)
        .build(&f)
        .unwrap();
    let t = Tracer::new(
        &f,
        0.1,
        Method::DepthMap(DepthMapParams::default()),
        Some(&set),
    )
    .unwrap()
    .trace(&down());
    assert_eq!(t.depthmap_fetches, 1);
    assert_eq!(t.height_fetches, 1 + 1 + 6);
    assert!(
        (t.hit_d - 0.5).abs() <= 1.0 / 32.0 / 64.0 + 1e-6,
        "{}",
        t.hit_d
    );
}

#[test]
fn search_from_forward_is_the_linear_search() {
    // The unified search, forward and off the grid, takes exactly linear_search's samples.
    use depthrelief::bake::methods::common::{linear_search, search_from, Fetcher};
    let field = Builtin::Pyramids.build(64);
    for k in 0..500u32 {
        let ph = k as f32 * 2.399_963;
        let s = 0.05 + 0.3 * ((k * 7) % 11) as f32 / 11.0;
        let ray = ViewRay::new(
            Vec2::new((k as f32 * 0.618) % 1.0, (k as f32 * 0.414) % 1.0),
            Vec2::new(s * ph.cos(), s * ph.sin()),
        );
        let d0 = ((k * 13) % 17) as f32 / 40.0;
        let mut a = Fetcher::new(&field, &ray);
        let mut b = Fetcher::new(&field, &ray);
        let x = linear_search(&mut a, d0, 1.0 / 24.0);
        let y = search_from(&mut b, d0, false, 24, false);
        assert_eq!(x, y, "ray {k}");
        assert_eq!(a.height_fetches, b.height_fetches, "ray {k}");
    }
}

#[test]
fn depthmap_refuses_missing_or_foreign_maps() {
    let f = flat(0.5, 16, 16);
    let g = flat(0.25, 16, 16);
    let set = Bake::new(0.1)
        .directions(8, 4)
        .oversample(16)
        .resolution(4)
        .build(&f)
        .unwrap();
    let m = Method::DepthMap(DepthMapParams::default());
    assert!(Tracer::new(&f, 0.1, m, None).is_err());
    assert!(
        Tracer::new(&g, 0.1, m, Some(&set)).is_err(),
        "another height map"
    );
    assert!(
        Tracer::new(&f, 0.2, m, Some(&set)).is_err(),
        "another depth scale"
    );
    assert!(Tracer::new(&f, 0.1, m, Some(&set)).is_ok());
}

#[test]
fn odd_non_square_and_one_texel_maps_work() {
    for (w, h) in [(1u32, 1u32), (7, 3), (33, 65)] {
        let f = HeightField::from_fn(w, h, |u, v| 0.5 + 0.4 * ((7.0 * u).sin() * (5.0 * v).cos()));
        let set = Bake::new(0.1)
            .directions(8, 4)
            .oversample(32)
            .resolution(8)
            .build(&f)
            .unwrap();
        for m in [
            Method::Relief(ReliefParams::default()),
            Method::Pom(PomParams::default()),
            Method::DepthMap(DepthMapParams::default()),
            Method::Exact,
        ] {
            let tracer = Tracer::new(&f, 0.1, m, Some(&set)).unwrap();
            for k in 0..50 {
                let th = (k as f32 * 1.7) % 1.4;
                let ph = k as f32 * 0.9;
                let v = Vec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), -th.cos());
                let ray =
                    ViewRay::from_tangent(Vec2::new(k as f32 * 0.37, k as f32 * 0.11), v, 0.1);
                let t = tracer.trace(&ray);
                assert!(
                    (0.0..=1.0).contains(&t.hit_d),
                    "{w}x{h} {}: {}",
                    m.name(),
                    t.hit_d
                );
                if !matches!(m, Method::Pom(_)) {
                    let e = pixel_error(&f, &ray, t.hit_d);
                    assert!(
                        e.texels < 1.0 && e.depth < 0.05,
                        "{w}x{h} {}: {e:?}",
                        m.name()
                    );
                }
            }
        }
    }
}

/// Mean height fetches and wrong-surface share of a method over rays on the plane at polar
/// angle `theta_deg`, every azimuth.
fn survey(field: &HeightField, tracer: &Tracer<'_>, theta_deg: f32, n: u32) -> (f64, f64) {
    let mut fetches = 0u64;
    let mut wrong = 0u64;
    for k in 0..n {
        let ph = k as f32 * 2.399_963; // golden angle
        let th = theta_deg.to_radians();
        let v = Vec3::new(th.sin() * ph.cos(), th.sin() * ph.sin(), -th.cos());
        let entry = Vec2::new((k as f32 * 0.618_034) % 1.0, (k as f32 * 0.414_214) % 1.0);
        let ray = ViewRay::from_tangent(entry, v, 0.1);
        let t = tracer.trace(&ray);
        fetches += u64::from(t.height_fetches);
        wrong += u64::from(pixel_error(field, &ray, t.hit_d).wrong_surface());
    }
    (fetches as f64 / f64::from(n), wrong as f64 / f64::from(n))
}

#[test]
fn depth_maps_halve_relief_fetches_without_more_wrong_surfaces() {
    let field = Builtin::Pyramids.build(256);
    let set = Bake::new(0.1).build(&field).unwrap();
    let relief = Tracer::new(&field, 0.1, Method::Relief(ReliefParams::default()), None).unwrap();
    let depthmap = Tracer::new(
        &field,
        0.1,
        Method::DepthMap(DepthMapParams::default()),
        Some(&set),
    )
    .unwrap();
    for theta in [30.0, 60.0, 80.0] {
        let (rf, rw) = survey(&field, &relief, theta, 4000);
        let (df, dw) = survey(&field, &depthmap, theta, 4000);
        eprintln!(
            "θ={theta}: relief {rf:.2} fetches {:.2} % wrong, depthmap {df:.2} fetches {:.2} % wrong ({:.1} %)",
            rw * 100.0,
            dw * 100.0,
            df / rf * 100.0
        );
        assert!(df <= 0.55 * rf, "θ={theta}: depthmap {df} vs relief {rf}");
        assert!(
            dw <= rw + 0.005,
            "θ={theta}: depthmap wrong {dw} vs relief {rw}"
        );
    }
}
