//! `cargo bench --bench bake`: the depth-map bake of the built-in pyramids.
//!
//! - `bake/pyramids_32x16_to_32/N`: at 128², 256² and 512² (height map and oversampled maps the
//!   same size, 32 × 16 directions, stored at 32², 8 bits), how the cost grows per doubling of
//!   the resolution;
//! - `bake_directions/pyramids_256_to_32/AxP`: 8×4 to 64×32 directions at 256² → 32²;
//! - `bake_resolution/pyramids_256_32x16/R`: stored resolutions 16² to 128² at 256², 32 × 16.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use depthrelief::bake::builtin::Builtin;
use depthrelief::bake::Bake;
use std::hint::black_box;
use std::time::Duration;

fn bake(c: &mut Criterion) {
    let mut group = c.benchmark_group("bake");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(20));
    for size in [128u32, 256, 512] {
        let field = Builtin::Pyramids.build(size);
        let bake = Bake::new(0.1).oversample(size).resolution(32);
        group.bench_with_input(
            BenchmarkId::new("pyramids_32x16_to_32", size),
            &size,
            |b, _| {
                b.iter(|| black_box(bake.build(black_box(&field)).expect("valid bake")));
            },
        );
    }
    group.finish();

    let field = Builtin::Pyramids.build(256);
    let mut group = c.benchmark_group("bake_directions");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(20));
    for (az, polar) in [(8u32, 4u32), (16, 8), (32, 16), (64, 32)] {
        let bake = Bake::new(0.1)
            .directions(az, polar)
            .oversample(256)
            .resolution(32);
        group.bench_with_input(
            BenchmarkId::new("pyramids_256_to_32", format!("{az}x{polar}")),
            &az,
            |b, _| {
                b.iter(|| black_box(bake.build(black_box(&field)).expect("valid bake")));
            },
        );
    }
    group.finish();

    let mut group = c.benchmark_group("bake_resolution");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(20));
    for r in [16u32, 32, 64, 128] {
        let bake = Bake::new(0.1).oversample(256).resolution(r);
        group.bench_with_input(BenchmarkId::new("pyramids_256_32x16", r), &r, |b, _| {
            b.iter(|| black_box(bake.build(black_box(&field)).expect("valid bake")));
        });
    }
    group.finish();
}

criterion_group!(benches, bake);
criterion_main!(benches);
