//! `cargo bench --bench cpu_trace`: the CPU reference of every method tracing the rays of a
//! whole frame, single-threaded, reported in rays per second.
//!
//! Two scenes, 256 × 256, depth scale 0.1: the default one (built-in pyramids at 256², tiled on
//! the sphere, view `0,0`) and the rocks map (`assets/gray_rocks_disp_512.png`) on the plane at
//! view `0,60`. Methods: relief (32 linear, 6 binary), POM (16 layers), depthmap (the default
//! bake: 32 × 16 directions stored at 32², 8 bits; 32 linear, 6 binary) and its conservative
//! variant, maxmip (the min pyramid, cap 4096), cone and relaxed-cone (15 cone steps, 6 binary,
//! the minimum step; the conservative and the exact relaxed cone map) and the exact intersector.
//! The baked data and the pixel rays are made once, outside the timing; only the pixels whose ray
//! meets the surface are traced.
//!
//! Third, the ground scene (a floor to the horizon, the rocks, `SceneKind::Ground`) twice: at
//! level 0 (`ground-rocks`) and footprint-aware (`ground-rocks-lod`: each pixel traced at its
//! level, `Tracer::trace_at_level`, the pixels whose relief has faded out not traced, as
//! `depthrelief_bake::horizon::lod_pixel` does; shading is not timed in either).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use depthrelief::bake::builtin::Builtin;
use depthrelief::bake::horizon::pixel_lod;
use depthrelief::bake::load::{load, Convention};
use depthrelief::bake::lod::LodParams;
use depthrelief::bake::methods::Tracer;
use depthrelief::bake::scene::{pixel_rays, SceneKind, SceneParams};
use depthrelief::bake::{HeightField, ViewRay};
use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

#[path = "common/methods.rs"]
mod methods;
use methods::{baked, methods};

const DEPTH_SCALE: f32 = 0.1;
const SIZE: u32 = 256;

/// The view rays of the pixels of `params` that meet the surface.
fn rays_of(params: &SceneParams) -> Vec<ViewRay> {
    pixel_rays(params)
        .expect("valid scene")
        .into_iter()
        .flatten()
        .map(|p| p.ray)
        .collect()
}

fn cpu_trace(c: &mut Criterion) {
    let rocks_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/gray_rocks_disp_512.png");
    let scenes: [(&str, HeightField, SceneParams); 2] = [
        (
            "sphere-pyramids",
            Builtin::Pyramids.build(256),
            SceneParams::new(SceneKind::Sphere, SIZE, SIZE).with_depth_scale(DEPTH_SCALE),
        ),
        (
            "plane-rocks-0-60",
            load(&rocks_path, Convention::Height).expect("assets/gray_rocks_disp_512.png"),
            SceneParams::new(SceneKind::Plane, SIZE, SIZE)
                .with_view(0.0, 60.0)
                .with_depth_scale(DEPTH_SCALE),
        ),
    ];

    let mut group = c.benchmark_group("cpu_trace");
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(5));
    for (scene, field, params) in &scenes {
        let rays = rays_of(params);
        let baked = baked(field, DEPTH_SCALE);
        group.throughput(Throughput::Elements(rays.len() as u64));
        for (name, method) in methods() {
            let tracer =
                Tracer::with_precomputed(field, DEPTH_SCALE, method, baked.precomputed(&method))
                    .expect("valid method");
            group.bench_with_input(BenchmarkId::new(name, scene), &rays, |b, rays| {
                b.iter(|| {
                    for ray in rays {
                        black_box(tracer.trace(black_box(ray)));
                    }
                });
            });
        }
    }
    // The ground, at level 0 and footprint-aware.
    let rocks = load(&rocks_path, Convention::Height).expect("assets/gray_rocks_disp_512.png");
    let ground = SceneParams::new(SceneKind::Ground, SIZE, SIZE).with_depth_scale(DEPTH_SCALE);
    let pixels: Vec<_> = pixel_rays(&ground)
        .expect("valid scene")
        .into_iter()
        .flatten()
        .collect();
    let lod = LodParams::default();
    let levels: Vec<(ViewRay, f32)> = pixels
        .iter()
        .map(|p| (p.ray, pixel_lod(p, rocks.width(), rocks.height(), &lod)))
        .filter(|(_, l)| l.fade < 1.0)
        .map(|(r, l)| (r, l.level))
        .collect();
    let flat: Vec<ViewRay> = pixels.iter().map(|p| p.ray).collect();
    let baked = baked(&rocks, DEPTH_SCALE).with_mips(&rocks);
    for (name, method) in methods() {
        let tracer =
            Tracer::with_precomputed(&rocks, DEPTH_SCALE, method, baked.precomputed(&method))
                .expect("valid method");
        // Both per pixel of the frame's relief (a faded-out pixel costs no trace).
        group.throughput(Throughput::Elements(flat.len() as u64));
        group.bench_with_input(BenchmarkId::new(&name, "ground-rocks"), &flat, |b, rays| {
            b.iter(|| {
                for ray in rays {
                    black_box(tracer.trace(black_box(ray)));
                }
            });
        });
        group.bench_with_input(
            BenchmarkId::new(&name, "ground-rocks-lod"),
            &levels,
            |b, rays| {
                b.iter(|| {
                    for (ray, level) in rays {
                        black_box(tracer.trace_at_level(black_box(ray), *level).ok());
                    }
                });
            },
        );
    }
    group.finish();
}

criterion_group!(benches, cpu_trace);
criterion_main!(benches);
