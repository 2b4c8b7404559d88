//! `cargo bench --bench gpu_frame`: one headless frame of the default scene (built-in pyramids
//! at 256², tiled on the sphere, view `0,0`, depth scale 0.1) at 512 × 512 on the GPU, per
//! method of the registry at its defaults and the depth maps' conservative setting
//! (`common/methods.rs`). Each method's material ([`ReliefRenderer::material`]) binds the baked
//! data it reads, built once by `MethodData::build_for` with the default bake (32 × 16
//! directions stored at 32², 8 bits), the min pyramid and both cone maps; the exact intersector
//! is drawn with its dense-march stand-in.
//!
//! The time is the GPU's: each frame's [`HeadlessTarget::render_timed`] milliseconds (the render
//! pass between timestamp queries where the device has them, else submit to idle), summed, so
//! the CPU's recording and submitting are not counted. Without a GPU adapter the bench fails
//! with the error, which names the package that brings lavapipe; it never skips.
//!
//! Each method the GPU draws itself ([`has_curved_ray`]) runs twice: flat (`sphere-pyramids-512`) and with curved silhouettes
//! (`sphere-pyramids-512-silhouettes`, [`HeadlessTarget::silhouettes`]: the curved ray of the
//! sphere's exact per-vertex curvature).
//!
//! Then the ground scene (`ground-rocks-512`: a floor to the horizon tiled with the rocks,
//! `SceneKind::Ground`) for every method the GPU draws itself, at level 0
//! (`ground-rocks-512`) and footprint-aware at its `LodParams::for_method`
//! (`ground-rocks-512-lod`); the colour error and fetches of the same frames are
//! `docs/horizon`'s and the comparison's ground section's.
//!
//! Flat sampling, 10 samples, 4 s each method and case: on the 2-core machine with lavapipe that is 1 or 2
//! frames a sample for relief, POM, the depth-map methods, maxmip and the cone methods, and one for exact (seconds
//! a frame; criterion warns that it cannot complete the samples in 4 s, which is expected), about
//! four minutes in all.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode};
use depthrelief::bake::builtin::Builtin;
use depthrelief::bake::methods::Method;
use depthrelief::bake::scene::{Camera, SceneKind, SceneParams};
use depthrelief::bake::shade;
use depthrelief::render::{
    has_curved_ray, set_camera, GpuContext, HeadlessTarget, Material, Mesh, MeshBuffers,
    ReliefRenderer,
};
use std::time::Duration;

#[path = "common/methods.rs"]
mod methods;
use methods::{baked, methods};

const DEPTH_SCALE: f32 = 0.1;
const SIZE: u32 = 512;
/// Near and far planes of the analytic scenes (as the `render` tool).
const NEAR: f32 = 0.01;
const FAR: f32 = 1600.0;

/// The GPU's own time of `iters` frames of `target` ([`HeadlessTarget::render_timed`]'s
/// milliseconds, summed, so the CPU's recording and submitting are not counted).
#[allow(clippy::too_many_arguments)]
fn gpu_time(
    ctx: &GpuContext,
    renderer: &mut ReliefRenderer,
    target: &HeadlessTarget,
    material: &depthrelief::render::ReliefMaterial,
    buffers: &MeshBuffers,
    method: &Method,
    uniforms: &depthrelief::render::ReliefUniforms,
    iters: u64,
) -> Duration {
    let mut gpu = Duration::ZERO;
    for _ in 0..iters {
        let t = target
            .render_timed(ctx, renderer, material, buffers, method, uniforms)
            .unwrap_or_else(|e| panic!("gpu_frame: {e}"));
        gpu += Duration::from_secs_f64(t.ms * 1.0e-3);
    }
    gpu
}

fn gpu_frame(c: &mut Criterion) {
    let ctx = GpuContext::new_headless().unwrap_or_else(|e| panic!("gpu_frame: {e}"));
    let fail = |e: depthrelief::render::GpuError| -> ! { panic!("gpu_frame: {e}") };

    let field = Builtin::Pyramids.build(256);
    let baked = baked(&field, DEPTH_SCALE);
    let params = SceneParams::new(SceneKind::Sphere, SIZE, SIZE).with_depth_scale(DEPTH_SCALE);
    params.validate().expect("valid scene");
    let mesh = Mesh::scene_sphere(128, 64);

    let mut renderer = ReliefRenderer::new(&ctx.device).unwrap_or_else(|e| fail(e));
    // One material per method, each from the baked data it reads.
    let material_of = |method: &Method| {
        renderer
            .material(&ctx.device, &ctx.queue, &field, method, &baked)
            .unwrap_or_else(|e| fail(e))
    };
    let buffers =
        MeshBuffers::new(&ctx.device, &mesh.vertices, &mesh.indices).unwrap_or_else(|e| fail(e));
    let target = HeadlessTarget::new(&ctx, SIZE, SIZE).unwrap_or_else(|e| fail(e));
    // The same frame with curved silhouettes (every method but exact, whose reference march is
    // drawn flat).
    let mut curved = HeadlessTarget::new(&ctx, SIZE, SIZE).unwrap_or_else(|e| fail(e));
    curved.silhouettes = true;
    // The uniforms of a method's material, with the scene's camera and light.
    let uniforms_of = |material: &Material| {
        let mut u = *material.uniforms();
        u.set_light(shade::default_light());
        set_camera(&mut u, &Camera::new(&params), NEAR, FAR);
        u
    };

    // One frame of each method first: builds the pipelines, surfaces errors before timing, and
    // says where the times come from.
    let mut source = "";
    let materials: Vec<(String, Method, Material)> = methods()
        .into_iter()
        .map(|(name, method)| {
            let material = material_of(&method);
            (name, method, material)
        })
        .collect();
    for (_, method, material) in &materials {
        let uniforms = uniforms_of(material);
        let t = target
            .render_timed(
                &ctx,
                &mut renderer,
                material.gpu(),
                &buffers,
                method,
                &uniforms,
            )
            .unwrap_or_else(|e| fail(e));
        source = t.source.name();
    }
    let info = ctx.adapter_info();
    eprintln!(
        "gpu_frame: adapter {} ({:?}), timing {source}",
        info.name, info.backend
    );

    let mut group = c.benchmark_group("gpu_frame");
    group.sample_size(10);
    group.sampling_mode(SamplingMode::Flat);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(4));
    for (name, method, material) in &materials {
        let uniforms = uniforms_of(material);
        let mut runs = vec![("sphere-pyramids-512", &target)];
        if has_curved_ray(method.id()) {
            runs.push(("sphere-pyramids-512-silhouettes", &curved));
        }
        for (case, target) in runs {
            group.bench_function(BenchmarkId::new(name.as_str(), case), |b| {
                b.iter_custom(|iters| {
                    gpu_time(
                        &ctx,
                        &mut renderer,
                        target,
                        material.gpu(),
                        &buffers,
                        method,
                        &uniforms,
                        iters,
                    )
                });
            });
        }
    }
    group.finish();
}

fn gpu_frame_ground(c: &mut Criterion) {
    use depthrelief::bake::horizon::visible_base;
    use depthrelief::bake::lod::LodParams;
    use depthrelief::bake::methods::MethodId;
    use depthrelief::render::LodTextures;

    let ctx = GpuContext::new_headless().unwrap_or_else(|e| panic!("gpu_frame: {e}"));
    let fail = |e: depthrelief::render::GpuError| -> ! { panic!("gpu_frame: {e}") };
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/gray_rocks_disp_512.png");
    let field = depthrelief::bake::load::load(&path, depthrelief::bake::load::Convention::Height)
        .unwrap_or_else(|e| panic!("gpu_frame: {}: {e}", path.display()));
    // The default has the lowest fade start of `LodParams::for_method`: a base for every method.
    let data =
        baked(&field, DEPTH_SCALE).with_lod(&field, visible_base(&field, &LodParams::default()));
    let lod_data = data.lod_data().expect("footprint-aware data");
    let textures = LodTextures::new(&ctx.device, &ctx.queue, &lod_data, field.addressing())
        .unwrap_or_else(|e| fail(e));
    let params = SceneParams::new(SceneKind::Ground, SIZE, SIZE).with_depth_scale(DEPTH_SCALE);
    let mesh = Mesh::for_scene(SceneKind::Ground);
    let buffers =
        MeshBuffers::new(&ctx.device, &mesh.vertices, &mesh.indices).unwrap_or_else(|e| fail(e));
    let mut renderer = ReliefRenderer::new(&ctx.device).unwrap_or_else(|e| fail(e));
    let plain = HeadlessTarget::new(&ctx, SIZE, SIZE).unwrap_or_else(|e| fail(e));
    let mut lod_target = HeadlessTarget::new(&ctx, SIZE, SIZE).unwrap_or_else(|e| fail(e));
    lod_target.lod = true;

    let mut group = c.benchmark_group("gpu_frame");
    group.sample_size(10);
    group.sampling_mode(SamplingMode::Flat);
    group.warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(4));
    for id in MethodId::gpu_methods() {
        let method = id.default_method();
        let plain_material = renderer
            .material(&ctx.device, &ctx.queue, &field, &method, &data)
            .unwrap_or_else(|e| fail(e));
        let mut lod_material = renderer
            .material(&ctx.device, &ctx.queue, &field, &method, &data)
            .unwrap_or_else(|e| fail(e));
        lod_material.bind_lod(
            &renderer,
            &ctx.device,
            &textures,
            &lod_data,
            &LodParams::for_method(id),
        );
        for (case, target, material) in [
            ("ground-rocks-512", &plain, &plain_material),
            ("ground-rocks-512-lod", &lod_target, &lod_material),
        ] {
            let mut uniforms = *material.uniforms();
            uniforms.set_light(shade::default_light());
            set_camera(&mut uniforms, &Camera::new(&params), NEAR, FAR);
            group.bench_function(BenchmarkId::new(id.name(), case), |b| {
                b.iter_custom(|iters| {
                    gpu_time(
                        &ctx,
                        &mut renderer,
                        target,
                        material.gpu(),
                        &buffers,
                        &method,
                        &uniforms,
                        iters,
                    )
                });
            });
        }
    }
    group.finish();
}

criterion_group!(benches, gpu_frame, gpu_frame_ground);
criterion_main!(benches);
