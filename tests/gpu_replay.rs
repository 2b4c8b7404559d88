//! The GPU against the CPU reference, on lavapipe: the GPU's own ray record of a frame replayed
//! through the CPU reference of the same method. `hit_d` within 1e-3 on >= 99.5 % of relief
//! pixels and fetch counts identical on >= 99 %; and the comparison fails on a perturbed
//! record. Plus small colour and heatmap snapshots.
//!
//! These tests need a GPU adapter; on a machine without one they fail with the install line
//! (`apt-get install -y mesa-vulkan-drivers` brings lavapipe). They never skip.

mod common;

use common::snapshot::{self, Tolerance};
use depthrelief::bake::builtin::Builtin;
use depthrelief::bake::load::{load, Convention};
use depthrelief::bake::methods::{DepthMapParams, Method, PomParams, ReliefParams, Tracer};
use depthrelief::bake::metrics::{replay, ReplayStats};
use depthrelief::bake::record::RayRecord;
use depthrelief::bake::scene::{Camera, SceneKind, SceneParams};
use depthrelief::bake::{shade, Bake, DepthMapSet, HeightField};
use depthrelief::render::{
    set_camera, DepthMapTexture, Display, GpuContext, HeadlessFrame, HeadlessTarget, HeightTexture,
    Mesh, MeshBuffers, ReliefRenderer, ReliefUniforms,
};
use image::RgbaImage;
use std::path::Path;

const DEPTH_SCALE: f32 = 0.1;

fn context() -> GpuContext {
    GpuContext::new_headless().unwrap_or_else(|e| panic!("GPU test: {e}"))
}

fn rocks() -> HeightField {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/gray_rocks_disp_512.png");
    load(&p, Convention::Height).expect("assets/gray_rocks_disp_512.png")
}

/// One frame of an analytic scene on the GPU.
#[allow(clippy::too_many_arguments)]
fn render(
    ctx: &GpuContext,
    field: &HeightField,
    maps: &DepthMapSet,
    kind: SceneKind,
    view: (f32, f32),
    size: (u32, u32),
    method: &Method,
    display: Display,
) -> HeadlessFrame {
    let params = SceneParams::new(kind, size.0, size.1)
        .with_view(view.0, view.1)
        .with_depth_scale(DEPTH_SCALE);
    let camera = Camera::new(&params);
    let mesh = match kind {
        SceneKind::Plane => Mesh::plane(400.0, 64),
        SceneKind::Sphere => Mesh::scene_sphere(128, 64),
    };
    let mut renderer = ReliefRenderer::new(&ctx.device).unwrap();
    let height = HeightTexture::new(&ctx.device, &ctx.queue, field).unwrap();
    let maps_tex = DepthMapTexture::new(&ctx.device, &ctx.queue, maps).unwrap();
    let material = renderer.bind(&ctx.device, &height, &maps_tex).unwrap();
    let buffers = MeshBuffers::new(&ctx.device, &mesh.vertices, &mesh.indices).unwrap();
    let target = HeadlessTarget::new(ctx, size.0, size.1).unwrap();
    let mut u = ReliefUniforms {
        depth_scale: DEPTH_SCALE,
        display: display.code(),
        heatmap_max: 40.0,
        ..ReliefUniforms::default()
    };
    let l = shade::default_light();
    u.light_dir = [l.x, l.y, l.z, 0.0];
    u.set_depth_maps(maps);
    u.set_addressing(field.addressing());
    set_camera(&mut u, &camera, 0.01, 1600.0);
    target
        .render(ctx, &mut renderer, &material, &buffers, method, &u)
        .unwrap();
    target.read_back(ctx).unwrap()
}

fn methods() -> [Method; 3] {
    [
        Method::Relief(ReliefParams::default()),
        Method::Pom(PomParams::default()),
        Method::DepthMap(DepthMapParams::default()),
    ]
}

fn agreement(
    field: &HeightField,
    maps: &DepthMapSet,
    method: Method,
    record: &RayRecord,
) -> ReplayStats {
    let tracer = Tracer::new(field, DEPTH_SCALE, method, Some(maps)).unwrap();
    replay(record, &tracer, 1e-3)
}

fn passes(s: &ReplayStats) -> bool {
    s.relief_pixels > 0 && s.hit_within_share >= 0.995 && s.counts_equal_share >= 0.99
}

#[test]
fn gpu_matches_the_cpu_reference_on_its_own_rays() {
    let ctx = context();
    let cases: Vec<(&str, HeightField, SceneKind, (f32, f32))> = vec![
        (
            "pyramids-sphere",
            Builtin::Pyramids.build(256),
            SceneKind::Sphere,
            (0.0, 0.0),
        ),
        ("rocks-plane-60", rocks(), SceneKind::Plane, (0.0, 60.0)),
        ("rocks-plane-80", rocks(), SceneKind::Plane, (30.0, 80.0)),
    ];
    for (name, field, kind, view) in cases {
        let maps = Bake::new(DEPTH_SCALE).build(&field).unwrap();
        for method in methods() {
            let frame = render(
                &ctx,
                &field,
                &maps,
                kind,
                view,
                (160, 120),
                &method,
                Display::Shaded,
            );
            let record = frame.to_ray_record();
            let s = agreement(&field, &maps, method, &record);
            eprintln!(
                "{name} {}: {} relief pixels, hit_d within 1e-3 {:.3} %, counts equal {:.3} %, max diff {:.2e}",
                method.name(),
                s.relief_pixels,
                s.hit_within_share * 100.0,
                s.counts_equal_share * 100.0,
                s.max_hit_diff
            );
            assert!(
                s.relief_pixels > 5000,
                "{name}: {} relief pixels",
                s.relief_pixels
            );
            assert!(passes(&s), "{name} {}: {s:?}", method.name());
        }
    }
}

#[test]
fn the_comparison_fails_on_a_perturbed_record() {
    let ctx = context();
    let field = Builtin::Pyramids.build(256);
    let maps = Bake::new(DEPTH_SCALE).build(&field).unwrap();
    let method = Method::DepthMap(DepthMapParams::default());
    let frame = render(
        &ctx,
        &field,
        &maps,
        SceneKind::Sphere,
        (0.0, 0.0),
        (160, 120),
        &method,
        Display::Shaded,
    );
    let record = frame.to_ray_record();
    assert!(passes(&agreement(&field, &maps, method, &record)));
    let relief: Vec<usize> = (0..record.pixels())
        .filter(|&i| record.is_relief(i))
        .collect();
    // 1 % of relief pixels with hit_d off by 0.01: the hit clause fails.
    let mut bad = record.clone();
    for &i in relief.iter().step_by(100) {
        bad.hit_d[i] =
            (bad.hit_d[i] + 0.01).min(1.0) - if bad.hit_d[i] > 0.98 { 0.02 } else { 0.0 };
    }
    assert!(
        !passes(&agreement(&field, &maps, method, &bad)),
        "perturbed hit_d passed"
    );
    // 2 % of relief pixels with one fetch more: the count clause fails.
    let mut bad = record.clone();
    for &i in relief.iter().step_by(50) {
        bad.height_fetches[i] += 1;
    }
    assert!(
        !passes(&agreement(&field, &maps, method, &bad)),
        "perturbed counts passed"
    );
    // Another method's record does not pass as this method's.
    let relief_frame = render(
        &ctx,
        &field,
        &maps,
        SceneKind::Sphere,
        (0.0, 0.0),
        (160, 120),
        &Method::Relief(ReliefParams::default()),
        Display::Shaded,
    );
    assert!(!passes(&agreement(
        &field,
        &maps,
        method,
        &relief_frame.to_ray_record()
    )));
}

fn rgba(frame: &HeadlessFrame) -> RgbaImage {
    RgbaImage::from_raw(frame.width, frame.height, frame.color_srgb.clone()).unwrap()
}

/// Small committed snapshots of the default scene, shaded and as a heatmap. Tolerance: a
/// channel may differ by 6 / 255 (different rasterisers and `fma` contraction move shading by a
/// code or two, and bilinear weights by an ulp), on at most 0.5 % of pixels (a hit that flips
/// to the neighbouring linear step at a silhouette changes its colour outright).
#[test]
fn snapshots_of_the_default_scene() {
    let ctx = context();
    let field = Builtin::Pyramids.build(256);
    let maps = Bake::new(DEPTH_SCALE).build(&field).unwrap();
    let tol = Tolerance {
        channel: 6,
        outliers: 0.005,
    };
    let method = Method::DepthMap(DepthMapParams::default());
    let mut failures = Vec::new();
    for (name, display) in [
        ("sphere_depthmap_shaded", Display::Shaded),
        ("sphere_depthmap_heatmap", Display::HeightFetches),
    ] {
        let frame = render(
            &ctx,
            &field,
            &maps,
            SceneKind::Sphere,
            (0.0, 0.0),
            (128, 128),
            &method,
            display,
        );
        if let Err(e) = snapshot::compare(name, &rgba(&frame), tol) {
            failures.push(e);
        }
    }
    let relief = Method::Relief(ReliefParams::default());
    let frame = render(
        &ctx,
        &field,
        &maps,
        SceneKind::Sphere,
        (0.0, 0.0),
        (128, 128),
        &relief,
        Display::HeightFetches,
    );
    if let Err(e) = snapshot::compare("sphere_relief_heatmap", &rgba(&frame), tol) {
        failures.push(e);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn snapshot_comparison_fails_on_a_changed_image() {
    // Test of the test: the committed snapshot against a render with one method swapped.
    let ctx = context();
    let field = Builtin::Pyramids.build(256);
    let maps = Bake::new(DEPTH_SCALE).build(&field).unwrap();
    let relief = Method::Relief(ReliefParams::default());
    let frame = render(
        &ctx,
        &field,
        &maps,
        SceneKind::Sphere,
        (0.0, 0.0),
        (128, 128),
        &relief,
        Display::HeightFetches,
    );
    let tol = Tolerance {
        channel: 6,
        outliers: 0.005,
    };
    let r = snapshot::compare("sphere_depthmap_heatmap", &rgba(&frame), tol);
    assert!(
        r.is_err(),
        "a relief heatmap passed as the depth-map heatmap"
    );
    // Clean up what the failing comparison wrote.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/snapshots");
    let _ = std::fs::remove_file(dir.join("sphere_depthmap_heatmap.new.png"));
    let _ = std::fs::remove_file(dir.join("sphere_depthmap_heatmap.diff.png"));
}

#[test]
fn height_texture_format_follows_the_source() {
    // 8-bit rocks upload as R8Unorm (exact k / 255), procedural fields as R32Float.
    assert_eq!(
        HeightTexture::format_for(&rocks()),
        wgpu::TextureFormat::R8Unorm
    );
    assert_eq!(
        HeightTexture::format_for(&Builtin::Pyramids.build(256)),
        wgpu::TextureFormat::R32Float
    );
}
