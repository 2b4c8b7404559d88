//! The bake against the exact intersector, eq. 2, quantisation, and determinism.

mod common;

use common::rocks;

use depthrelief::bake::bake::min_downscale;
use depthrelief::bake::builtin::Builtin;
use depthrelief::bake::exact::first_hit_from;
use depthrelief::bake::format;
use depthrelief::bake::{Addressing, Bake, BitDepth, HeightField};

/// Share of `got` within 1/256 of `want`, and whether every value, quantised, is never deeper
/// than `want` and at most one step shallower.
fn accuracy(got: &[f32], want: &[f64]) -> (f64, bool) {
    let within = got
        .iter()
        .zip(want)
        .filter(|(&g, &w)| (f64::from(g) - w).abs() <= 1.0 / 256.0)
        .count();
    let conservative = got.iter().zip(want).all(|(&g, &w)| {
        [BitDepth::Eight, BitDepth::Sixteen].iter().all(|bits| {
            let q = f64::from(bits.dequantise(bits.quantise(g)));
            q <= w + 1e-6 && w - q <= f64::from(bits.step()) + 1e-6
        })
    });
    (within as f64 / got.len() as f64, conservative)
}

#[test]
fn accuracy_check_fails_on_perturbed_values() {
    // Test of the test: values one 1/128 too deep on 1 % of texels break both clauses.
    let want: Vec<f64> = (0..10_000).map(|i| f64::from(i % 200) / 400.0).collect();
    let good: Vec<f32> = want.iter().map(|&w| w as f32).collect();
    assert_eq!(accuracy(&good, &want), (1.0, true));
    let mut bad = good.clone();
    for v in bad.iter_mut().step_by(50) {
        *v += 1.0 / 128.0;
    }
    let (share, conservative) = accuracy(&bad, &want);
    assert!(share < 0.999 && !conservative);
}

/// Before downscaling, every stored value against the exact first hit from its texel centre:
/// within 1/256 for >= 99.9 % of texels, and after quantisation never deeper than the exact hit
/// (and at most one quantisation step shallower).
#[test]
fn oversampled_values_match_exact_first_hits() {
    let cases: Vec<(&str, HeightField, f32)> = vec![
        ("pyramids", Builtin::Pyramids.build(256), 0.1),
        ("rocks", rocks(), 0.08),
        (
            "thin-walls-clamp",
            Builtin::ThinWalls
                .build(128)
                .with_addressing(Addressing::Clamp),
            0.1,
        ),
    ];
    for (name, field, depth_scale) in cases {
        let bake = Bake::new(depth_scale)
            .directions(16, 8)
            .oversample(128)
            .resolution(16);
        let mut texels = 0usize;
        let mut within = 0usize;
        for layer in [9u32, 37, 70, 101, 127] {
            let values = bake.oversampled(&field, layer).unwrap();
            let (a, b) = bake.layer_slope(layer);
            for (i, &got) in values.iter().enumerate() {
                let (x, y) = (i % 128, i / 128);
                let (u, v) = ((x as f64 + 0.5) / 128.0, (y as f64 + 0.5) / 128.0);
                let want = first_hit_from(&field, u, v, a, b).d;
                texels += 1;
                if (f64::from(got) - want).abs() <= 1.0 / 256.0 {
                    within += 1;
                }
                for bits in [BitDepth::Eight, BitDepth::Sixteen] {
                    let q = f64::from(bits.dequantise(bits.quantise(got)));
                    assert!(
                        q <= want + 1e-6,
                        "{name} layer {layer} texel {x},{y}: stored {q} deeper than exact {want}"
                    );
                    assert!(want - q <= f64::from(bits.step()) + 1e-6);
                }
            }
        }
        let share = within as f64 / texels as f64;
        eprintln!(
            "{name}: {within} of {texels} texels within 1/256 ({:.4} %)",
            share * 100.0
        );
        assert!(share >= 0.999, "{name}: only {share}");
    }
}

/// The stored maps are eq. 2 of the oversampled maps, quantised toward the shallower value.
#[test]
fn stored_maps_are_min_downscaled_and_floored() {
    let field = Builtin::Bumps.build(64);
    for bits in [BitDepth::Eight, BitDepth::Sixteen] {
        let bake = Bake::new(0.12)
            .directions(8, 4)
            .oversample(64)
            .resolution(8)
            .bits(bits);
        let set = bake.build(&field).unwrap();
        for layer in 0..set.layers() {
            let full = bake.oversampled(&field, layer).unwrap();
            let small = min_downscale(&full, 64, 8);
            for (i, &d) in small.iter().enumerate() {
                let got = set.texel(layer, (i % 8) as u32, (i / 8) as u32);
                assert_eq!(
                    got,
                    bits.dequantise(bits.quantise(d)),
                    "layer {layer} texel {i}"
                );
            }
        }
    }
}

/// Byte-identical bake files with one and with two worker threads.
#[test]
fn bake_is_deterministic_across_thread_counts() {
    let field = rocks();
    let bake = Bake::new(0.1)
        .directions(8, 4)
        .oversample(128)
        .resolution(16);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| format::to_bytes(&bake.build(&field).unwrap()))
    };
    let one = run(1);
    let two = run(2);
    assert!(one == two, "bake differs between 1 and 2 threads");
    // And the comparison can fail: another depth scale gives other bytes.
    let other = format::to_bytes(
        &Bake::new(0.11)
            .directions(8, 4)
            .oversample(128)
            .resolution(16)
            .build(&field)
            .unwrap(),
    );
    assert!(other != one);
}

/// Progress is reported once per direction, ending at the total.
#[test]
fn progress_counts_every_direction() {
    use std::sync::atomic::{AtomicUsize, Ordering};
    let field = Builtin::Pyramids.build(32);
    let calls = AtomicUsize::new(0);
    let last = AtomicUsize::new(0);
    Bake::new(0.1)
        .directions(4, 3)
        .oversample(32)
        .resolution(8)
        .build_with_progress(&field, &|done, total| {
            assert_eq!(total, 12);
            calls.fetch_add(1, Ordering::Relaxed);
            last.fetch_max(done, Ordering::Relaxed);
        })
        .unwrap();
    assert_eq!(calls.load(Ordering::Relaxed), 12);
    assert_eq!(last.load(Ordering::Relaxed), 12);
}

#[test]
fn bad_parameters_are_refused() {
    let field = Builtin::Pyramids.build(32);
    for bake in [
        Bake::new(0.0),
        Bake::new(f32::NAN),
        Bake::new(0.1).directions(0, 4),
        Bake::new(0.1).resolution(0),
        Bake::new(0.1).resolution(32).oversample(48),
        Bake::new(0.1).resolution(32).oversample(16),
    ] {
        assert!(bake.build(&field).is_err(), "{bake:?}");
    }
}
