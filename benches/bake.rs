//! `cargo bench --bench bake`: the depth-map bake of the built-in pyramids at 128², 256² and
//! 512² (height map and oversampled maps the same size, 32 × 16 directions, stored at 32², 8
//! bits), to show how the cost grows per doubling of the resolution.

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
}

criterion_group!(benches, bake);
criterion_main!(benches);
