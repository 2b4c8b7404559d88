//! `cargo bench --bench gpu_frame`: one headless frame of the default scene (built-in pyramids
//! at 256², tiled on the sphere, view `0,0`, depth scale 0.1) at 512 × 512 on the GPU, per
//! method: relief (32 linear, 6 binary), POM (16 layers), depthmap (the default bake: 32 × 16
//! directions stored at 32², 8 bits) and its conservative variant, maxmip (the min pyramid at
//! binding 4, cap 4096), cone and relaxed-cone (15 cone steps, 6 binary, the minimum step; the
//! conservative and the exact relaxed cone texture at binding 5) and exact (drawn with the dense
//! reference march). A material binds every texture, so each method reads its own; it binds one
//! cone texture, so there are two materials, one per kind of cone map (the methods without cones
//! are drawn with the conservative one's: they never read binding 5).
//!
//! The time is the GPU's: each frame's [`HeadlessTarget::render_timed`] milliseconds (the render
//! pass between timestamp queries where the device has them, else submit to idle), summed, so
//! the CPU's recording and submitting are not counted. Without a GPU adapter the bench fails
//! with the error, which names the package that brings lavapipe; it never skips.
//!
//! Each method but exact runs twice: flat (`sphere-pyramids-512`) and with curved silhouettes
//! (`sphere-pyramids-512-silhouettes`, [`HeadlessTarget::silhouettes`]: the curved ray of the
//! sphere's exact per-vertex curvature).
//!
//! Flat sampling, 10 samples, 4 s each method and case: on the 2-core machine with lavapipe that is 1 or 2
//! frames a sample for relief, POM, the depth-map methods, maxmip and the cone methods, and one for exact (seconds
//! a frame; criterion warns that it cannot complete the samples in 4 s, which is expected), about
//! four minutes in all.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, SamplingMode};
use depthrelief::bake::baked::ConeKind;
use depthrelief::bake::builtin::Builtin;
use depthrelief::bake::scene::{Camera, SceneKind, SceneParams};
use depthrelief::bake::shade;
use depthrelief::render::{
    set_camera, AoTexture, ConeTexture, DepthMapTexture, GpuContext, HeadlessTarget, HeightTexture,
    MaterialTextures, Mesh, MeshBuffers, PyramidTexture, ReliefMaterial, ReliefRenderer,
    ReliefUniforms,
};
use std::time::Duration;

#[path = "common/methods.rs"]
mod methods;
use methods::{methods, Baked};

const DEPTH_SCALE: f32 = 0.1;
const SIZE: u32 = 512;
/// Near and far planes of the analytic scenes (as the `render` tool).
const NEAR: f32 = 0.01;
const FAR: f32 = 1600.0;

fn gpu_frame(c: &mut Criterion) {
    let ctx = GpuContext::new_headless().unwrap_or_else(|e| panic!("gpu_frame: {e}"));
    let fail = |e: depthrelief::render::GpuError| -> ! { panic!("gpu_frame: {e}") };

    let field = Builtin::Pyramids.build(256);
    let baked = Baked::new(&field, DEPTH_SCALE);
    let params = SceneParams::new(SceneKind::Sphere, SIZE, SIZE).with_depth_scale(DEPTH_SCALE);
    params.validate().expect("valid scene");
    let mesh = Mesh::scene_sphere(128, 64);

    let mut renderer = ReliefRenderer::new(&ctx.device).unwrap_or_else(|e| fail(e));
    let height = HeightTexture::new(&ctx.device, &ctx.queue, &field).unwrap_or_else(|e| fail(e));
    let maps_tex =
        DepthMapTexture::new(&ctx.device, &ctx.queue, &baked.maps).unwrap_or_else(|e| fail(e));
    let pyramid_tex =
        PyramidTexture::new(&ctx.device, &ctx.queue, &baked.pyramid).unwrap_or_else(|e| fail(e));
    let ao_tex = AoTexture::dummy(&ctx.device).unwrap_or_else(|e| fail(e));
    let starts_tex = DepthMapTexture::new(&ctx.device, &ctx.queue, &baked.starts.maps)
        .unwrap_or_else(|e| fail(e));
    let cone_tex = |map| ConeTexture::new(&ctx.device, &ctx.queue, map, &field);
    let cones_tex = cone_tex(&baked.cones).unwrap_or_else(|e| fail(e));
    let relaxed_tex = cone_tex(&baked.relaxed_cones).unwrap_or_else(|e| fail(e));
    let bind = |cones: &ConeTexture| {
        renderer
            .bind_textures(
                &ctx.device,
                MaterialTextures {
                    height: &height,
                    maps: &maps_tex,
                    ao: &ao_tex,
                    pyramid: &pyramid_tex,
                    cones,
                    safe_starts: &starts_tex,
                },
            )
            .unwrap_or_else(|e| fail(e))
    };
    let conservative = bind(&cones_tex);
    let relaxed = bind(&relaxed_tex);
    // The material with the cone map a method reads.
    let material_of = |method: &depthrelief::bake::methods::Method| -> ReliefMaterial {
        match method.cone_kind() {
            Some(ConeKind::Relaxed) => relaxed.clone(),
            Some(ConeKind::Conservative) | None => conservative.clone(),
        }
    };
    let buffers =
        MeshBuffers::new(&ctx.device, &mesh.vertices, &mesh.indices).unwrap_or_else(|e| fail(e));
    let target = HeadlessTarget::new(&ctx, SIZE, SIZE).unwrap_or_else(|e| fail(e));
    // The same frame with curved silhouettes (every method but exact, whose reference march is
    // drawn flat).
    let mut curved = HeadlessTarget::new(&ctx, SIZE, SIZE).unwrap_or_else(|e| fail(e));
    curved.silhouettes = true;
    let mut uniforms = ReliefUniforms {
        depth_scale: DEPTH_SCALE,
        ..ReliefUniforms::default()
    };
    let l = shade::default_light();
    uniforms.light_dir = [l.x, l.y, l.z, 0.0];
    uniforms.set_depth_maps(&baked.maps);
    uniforms.set_safe_starts(&baked.starts);
    uniforms.set_addressing(field.addressing());
    set_camera(&mut uniforms, &Camera::new(&params), NEAR, FAR);

    // One frame of each method first: builds the pipelines, surfaces errors before timing, and
    // says where the times come from.
    let mut source = "";
    for (_, method) in methods() {
        let mut uniforms = uniforms;
        uniforms.set_method(&method);
        let material = material_of(&method);
        let t = target
            .render_timed(&ctx, &mut renderer, &material, &buffers, &method, &uniforms)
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
    for (name, method) in methods() {
        let mut uniforms = uniforms;
        uniforms.set_method(&method);
        let material = material_of(&method);
        let mut runs = vec![("sphere-pyramids-512", &target)];
        if !matches!(method, depthrelief::bake::methods::Method::Exact) {
            runs.push(("sphere-pyramids-512-silhouettes", &curved));
        }
        for (case, target) in runs {
            group.bench_function(BenchmarkId::new(name, case), |b| {
                b.iter_custom(|iters| {
                    let mut gpu = Duration::ZERO;
                    for _ in 0..iters {
                        let t = target
                            .render_timed(
                                &ctx,
                                &mut renderer,
                                &material,
                                &buffers,
                                &method,
                                &uniforms,
                            )
                            .unwrap_or_else(|e| fail(e));
                        gpu += Duration::from_secs_f64(t.ms * 1.0e-3);
                    }
                    gpu
                });
            });
        }
    }
    group.finish();
}

criterion_group!(benches, gpu_frame);
criterion_main!(benches);
