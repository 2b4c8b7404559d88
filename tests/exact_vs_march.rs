//! The exact intersector against a dense brute-force march with bisection, on 12 000 random rays
//! over several maps (synthetic and real) and view angles from 0° to 85° (grazing).
//!
//! Agreement is required to 1e-5 in depth, except where the march provably misses a sub-step
//! intrusion: the exact hit then lies *before* the march's hit, the march's two samples around
//! the exact hit are both in free space (so a march of that step cannot see it), and the exact
//! hit really is on the surface (`|H(p(d)) − d|` tiny, and free space just before it).

use depthrelief::bake::builtin::Builtin;
use depthrelief::bake::exact::first_hit_from;
use depthrelief::bake::load::{load, Convention};
use depthrelief::bake::{Addressing, HeightField};
use std::path::Path;

/// A dense march: steps of `1 / STEPS` in depth, then 60 bisections.
fn march(field: &HeightField, u0: f64, v0: f64, a: f64, b: f64, steps: u32) -> f64 {
    let f = |d: f64| field.sample_f64(u0 + a * d, v0 + b * d) - d;
    if f(0.0) <= 0.0 {
        return 0.0;
    }
    let mut prev = 0.0;
    for k in 1..=steps {
        let d = f64::from(k) / f64::from(steps);
        if f(d) <= 0.0 {
            let (mut lo, mut hi) = (prev, d);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if f(mid) <= 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return hi;
        }
        prev = d;
    }
    1.0
}

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        // xorshift64*
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
}

fn maps() -> Vec<(String, HeightField)> {
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let rocks = load(&assets.join("gray_rocks_disp_512.png"), Convention::Height)
        .expect("assets/gray_rocks_disp_512.png");
    let cube = load(&assets.join("bevy_cube_depth.png"), Convention::Depth)
        .expect("assets/bevy_cube_depth.png");
    vec![
        ("pyramids".into(), Builtin::Pyramids.build(256)),
        ("thin-walls".into(), Builtin::ThinWalls.build(128)),
        ("spikes".into(), Builtin::Spikes.build(128)),
        (
            "bricks-clamp".into(),
            Builtin::Bricks.build(96).with_addressing(Addressing::Clamp),
        ),
        ("rocks".into(), rocks),
        ("bevy-cube".into(), cube),
    ]
}

#[test]
fn exact_agrees_with_dense_march() {
    const STEPS: u32 = 20_000;
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let thetas = [0.0f64, 20.0, 45.0, 60.0, 70.0, 80.0, 85.0];
    let mut rays = 0;
    let mut agreed = 0;
    let mut excused = 0;
    for (name, field) in maps() {
        for (t, &theta) in thetas.iter().enumerate() {
            let n = if t == thetas.len() - 1 { 400 } else { 250 };
            for _ in 0..n {
                let depth_scale = 0.02 + 0.13 * rng.next();
                let phi = rng.next() * std::f64::consts::TAU;
                let th = (theta + rng.next() - 0.5).clamp(0.0, 89.0).to_radians();
                let s = depth_scale * th.tan();
                let (a, b) = (s * phi.cos(), s * phi.sin());
                let (u0, v0) = (rng.next() * 2.0 - 0.5, rng.next() * 2.0 - 0.5);
                let exact = first_hit_from(&field, u0, v0, a, b);
                let marched = march(&field, u0, v0, a, b, STEPS);
                rays += 1;
                let f = |d: f64| field.sample_f64(u0 + a * d, v0 + b * d) - d;
                assert!(exact.d >= 0.0 && exact.d <= 1.0);
                assert!(
                    f(exact.d) <= 1e-9,
                    "{name} θ={theta}: exact hit is not solid"
                );
                if (exact.d - marched).abs() <= 1e-5 {
                    agreed += 1;
                    continue;
                }
                // The only excuse: a sub-step intrusion the march cannot see.
                let step = 1.0 / f64::from(STEPS);
                let k = (exact.d / step).floor();
                let (lo, hi) = (k * step, (k + 1.0) * step);
                let before_is_free = exact.d == 0.0 || f((exact.d - 1e-7).max(0.0)) > 0.0;
                assert!(
                    exact.d < marched && f(lo) > 0.0 && f(hi) > 0.0 && before_is_free,
                    "{name} θ={theta} u0={u0} v0={v0} a={a} b={b}: exact {} march {marched}",
                    exact.d
                );
                excused += 1;
            }
        }
    }
    assert!(rays >= 10_000, "{rays} rays");
    eprintln!(
        "{rays} rays: {agreed} agree to 1e-5, {excused} sub-step intrusions missed by the march"
    );
    assert!(
        excused * 100 < rays,
        "too many excused rays: {excused} of {rays}"
    );
}

#[test]
fn perturbed_intersector_fails_the_comparison() {
    // Test of the test: an intersector that misreads the field by one texel (diagonally) must disagree.
    let field = Builtin::Pyramids.build(64);
    let shifted = HeightField::from_fn(64, 64, |u, v| {
        field.sample_f64(u + 1.0 / 64.0, v + 1.0 / 64.0)
    });
    let mut rng = Rng(7);
    let mut disagree = 0;
    for _ in 0..200 {
        let (u0, v0) = (rng.next(), rng.next());
        let (a, b) = (0.2 * rng.next() - 0.1, 0.2 * rng.next() - 0.1);
        let wrong = first_hit_from(&shifted, u0, v0, a, b).d;
        if (wrong - march(&field, u0, v0, a, b, 2000)).abs() > 1e-5 {
            disagree += 1;
        }
    }
    assert!(
        disagree > 180,
        "only {disagree} of 200 rays noticed the perturbation"
    );
}
