//! The GPU against the CPU reference, on lavapipe: the GPU's own ray record of a frame replayed
//! through the CPU reference of the same method. `hit_d` within 1e-3 on >= 99.5 % of relief
//! pixels and fetch counts identical on >= 99 %; and the comparison fails on a perturbed
//! record. Plus small colour and heatmap snapshots.
//!
//! These tests need a GPU adapter; on a machine without one they fail with the install line
//! (`apt-get install -y mesa-vulkan-drivers` brings lavapipe). They never skip.

mod common;

use common::rocks;

use common::snapshot::{self, Tolerance};
use depthrelief::bake::baked::{ConeGenerator, ConeKind, ConeMap, MinPyramid, SafeStarts};
use depthrelief::bake::builtin::Builtin;
use depthrelief::bake::methods::{
    ConeParams, DepthMapExactParams, DepthMapParams, MaxMipParams, Method, MethodId, Precomputed,
    ReliefParams, StartFilter, Tracer,
};
use depthrelief::bake::metrics::{compare_to_exact, replay, ReplayStats};
use depthrelief::bake::record::RayRecord;
use depthrelief::bake::scene::{Camera, SceneKind, SceneParams};
use depthrelief::bake::{shade, Bake, BitDepth, DepthMapSet, Directions, HeightField};
use depthrelief::render::{
    set_camera, AoTexture, ConeTexture, DepthMapTexture, Display, GpuContext, HeadlessFrame,
    HeadlessTarget, HeightTexture, MaterialTextures, Mesh, MeshBuffers, PyramidTexture,
    ReliefRenderer, ReliefUniforms,
};
use image::RgbaImage;
use std::collections::HashMap;
use std::path::Path;
use std::sync::{Arc, Mutex, OnceLock};

const DEPTH_SCALE: f32 = 0.1;

fn context() -> GpuContext {
    GpuContext::new_headless().unwrap_or_else(|e| panic!("GPU test: {e}"))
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
    render_with(ctx, field, maps, kind, view, size, method, display, false)
}

/// [`render`], with curved silhouettes on or off.
#[allow(clippy::too_many_arguments)]
fn render_with(
    ctx: &GpuContext,
    field: &HeightField,
    maps: &DepthMapSet,
    kind: SceneKind,
    view: (f32, f32),
    size: (u32, u32),
    method: &Method,
    display: Display,
    silhouettes: bool,
) -> HeadlessFrame {
    let params = SceneParams::new(kind, size.0, size.1)
        .with_view(view.0, view.1)
        .with_depth_scale(DEPTH_SCALE);
    let camera = Camera::new(&params);
    let mesh = Mesh::for_scene(kind);
    let mut renderer = ReliefRenderer::new(&ctx.device).unwrap();
    let height = HeightTexture::new(&ctx.device, &ctx.queue, field).unwrap();
    let maps_tex = DepthMapTexture::new(&ctx.device, &ctx.queue, maps).unwrap();
    let pyramid = PyramidTexture::new(&ctx.device, &ctx.queue, &MinPyramid::build(field)).unwrap();
    let cones = match method.cone_kind() {
        Some(kind) => {
            ConeTexture::new(&ctx.device, &ctx.queue, &cone_map_of(field, kind), field).unwrap()
        }
        None => ConeTexture::dummy(&ctx.device).unwrap(),
    };
    let ao = AoTexture::dummy(&ctx.device).unwrap();
    let starts = safe_starts_of(field);
    let starts_tex = DepthMapTexture::new(&ctx.device, &ctx.queue, &starts.maps).unwrap();
    let material = renderer
        .bind_textures(
            &ctx.device,
            MaterialTextures {
                height: &height,
                maps: &maps_tex,
                ao: &ao,
                pyramid: &pyramid,
                cones: &cones,
                safe_starts: &starts_tex,
            },
        )
        .unwrap();
    let buffers = MeshBuffers::new(&ctx.device, &mesh.vertices, &mesh.indices).unwrap();
    let mut target = HeadlessTarget::new(ctx, size.0, size.1).unwrap();
    target.silhouettes = silhouettes;
    let mut u = ReliefUniforms {
        display: display.code(),
        heatmap_max: 40.0,
        ..ReliefUniforms::with_depth_scale(DEPTH_SCALE)
    };
    let l = shade::default_light();
    u.light_dir = [l.x, l.y, l.z, 0.0];
    u.set_depth_maps(maps);
    u.set_safe_starts(&starts);
    u.set_addressing(field.addressing());
    set_camera(&mut u, &camera, 0.01, 1600.0);
    target
        .render(ctx, &mut renderer, &material, &buffers, method, &u)
        .unwrap();
    target.read_back(ctx).unwrap()
}

/// The safe starts of a field (32 x 16 cells, 32² blocks, 8 bits), built once per test binary.
fn safe_starts_of(field: &HeightField) -> Arc<SafeStarts> {
    type Cache = Mutex<HashMap<(u64, bool), Arc<SafeStarts>>>;
    static CACHE: OnceLock<Cache> = OnceLock::new();
    let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
    // The hash leaves the addressing out; the starts depend on it.
    let key = (
        field.content_hash(),
        field.addressing() == depthrelief::bake::Addressing::Wrap,
    );
    if let Some(s) = cache.lock().unwrap().get(&key) {
        return Arc::clone(s);
    }
    let s = Arc::new(
        SafeStarts::build(
            field,
            DEPTH_SCALE,
            Directions::new(32, 16),
            32,
            BitDepth::Eight,
        )
        .unwrap(),
    );
    cache.lock().unwrap().insert(key, Arc::clone(&s));
    s
}

/// The cone map of a kind for a field, built once per test binary (exact generator).
fn cone_map_of(field: &HeightField, kind: ConeKind) -> Arc<ConeMap> {
    type Cache = Mutex<HashMap<(u64, bool, ConeKind), Arc<ConeMap>>>;
    static CACHE: OnceLock<Cache> = OnceLock::new();
    let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
    let key = (
        field.content_hash(),
        field.addressing() == depthrelief::bake::Addressing::Wrap,
        kind,
    );
    if let Some(m) = cache.lock().unwrap().get(&key) {
        return Arc::clone(m);
    }
    let map = Arc::new(ConeMap::build(field, kind, ConeGenerator::Exact));
    cache.lock().unwrap().insert(key, Arc::clone(&map));
    map
}

/// Every method of the registry the GPU draws itself, at its defaults, and two settings more:
/// cone stepping without the minimum step, and the depth maps' conservative variant (bracket
/// start, 4 depth-map fetches, grid-aligned march).
fn methods() -> Vec<Method> {
    let mut out: Vec<Method> = MethodId::gpu_methods()
        .into_iter()
        .map(MethodId::default_method)
        .collect();
    out.push(Method::Cone(ConeParams {
        min_step: false,
        ..ConeParams::default()
    }));
    out.push(Method::DepthMap(DepthMapParams {
        start_filter: StartFilter::Bracket,
        grid_aligned: true,
        ..DepthMapParams::default()
    }));
    out
}

/// The methods whose WGSL takes its CPU reference's decisions step for step (the pyramid walks
/// and the cone steps), so the GPU's record replays to the same hit and count on all but the
/// pixels where f32 rounding tips a decision.
fn steps_in_lockstep(method: &Method) -> bool {
    let reads = method.info().reads;
    reads.pyramid || reads.cones.is_some()
}

fn agreement(
    field: &HeightField,
    maps: &DepthMapSet,
    method: Method,
    record: &RayRecord,
) -> ReplayStats {
    let pyramid = MinPyramid::build(field);
    let cones = method.cone_kind().map(|kind| cone_map_of(field, kind));
    let starts = safe_starts_of(field);
    let data = Precomputed {
        maps: Some(maps),
        pyramid: Some(&pyramid),
        starts: Some(&starts),
        cones: cones.as_deref(),
        mips: None,
    };
    let tracer = Tracer::with_precomputed(field, DEPTH_SCALE, method, data).unwrap();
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
        // Clamp addressing: the edge cells are half-lines, the starts' edge blocks reach out.
        (
            "rocks-plane-60-clamp",
            rocks().with_addressing(depthrelief::bake::Addressing::Clamp),
            SceneKind::Plane,
            (20.0, 60.0),
        ),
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
            if steps_in_lockstep(&method) {
                // Held to 99.9 % of hits and of fetch counts, tighter than `passes`.
                assert!(
                    s.hit_within_share >= 0.999 && s.counts_equal_share >= 0.999,
                    "{name} {}: {s:?}",
                    method.name()
                );
            }
            if method.info().exact {
                // The exact methods are exact on the GPU too: their own hits against the exact
                // intersector.
                let e = compare_to_exact(&field, &record);
                eprintln!(
                    "{name} {} on the GPU: wrong surface {:.4} %",
                    method.name(),
                    e.wrong_surface_share * 100.0
                );
                assert!(
                    e.wrong_surface_share <= 0.001,
                    "{name} {}: {e:?}",
                    method.name()
                );
            }
        }
    }
}

/// Curved silhouettes on the GPU against each method's curved CPU reference
/// (`trace_relief_shell`, `trace_maxmip_shell`, …): the flat frame's ray
/// record gives every pixel's ray (the same rays: the curved pass changes the trace, not the
/// ray), the sphere's curvature is `sphere_shell_curvature` everywhere; the covered pixels and
/// the hits of the curved frame must be the CPU's. Perturbed (the CPU with 1.25 × the
/// curvature), the coverage must disagree.
#[test]
fn curved_silhouettes_match_the_cpu_reference() {
    use depthrelief::bake::curved::{
        shell_curvature, trace_cone_shell, trace_depthmap_exact_shell, trace_depthmap_shell,
        trace_maxmip_shell, trace_pom_shell, trace_relaxed_cone_shell, trace_relief_shell,
        ShellRay,
    };
    let ctx = context();
    let field = Builtin::Pyramids.build(256);
    let maps = Bake::new(DEPTH_SCALE).build(&field).unwrap();
    let pyramid = MinPyramid::build(&field);
    let starts = safe_starts_of(&field);
    let size = (240, 180);
    let k = std::f32::consts::FRAC_PI_4;
    for method in MethodId::gpu_methods()
        .into_iter()
        .map(MethodId::default_method)
    {
        let at = |silhouettes| {
            render_with(
                &ctx,
                &field,
                &maps,
                SceneKind::Sphere,
                (0.0, 0.0),
                size,
                &method,
                Display::Shaded,
                silhouettes,
            )
            .to_ray_record()
        };
        let (flat, curved) = (at(false), at(true));
        let compare = |scale: f32| {
            let (mut rays, mut cover_same, mut both, mut hit_same, mut gpu_n, mut cpu_n) =
                (0usize, 0usize, 0usize, 0usize, 0usize, 0usize);
            for i in 0..flat.pixels() {
                if !flat.is_relief(i) {
                    assert!(
                        !curved.is_relief(i),
                        "pixel {i}: curved covers what flat does not"
                    );
                    continue;
                }
                rays += 1;
                let ray = flat.ray(i);
                let shell = ShellRay {
                    ray,
                    curvature: scale * shell_curvature([k, k], ray.slope, DEPTH_SCALE),
                };
                let cpu = match method {
                    Method::DepthMap(p) => {
                        trace_depthmap_shell(&field, &maps, &shell, DEPTH_SCALE, p)
                    }
                    Method::Pom(p) => trace_pom_shell(&field, &shell, DEPTH_SCALE, p),
                    Method::MaxMip(p) => trace_maxmip_shell(&field, &pyramid, &shell, p),
                    Method::DepthMapExact(p) => trace_depthmap_exact_shell(
                        &field,
                        &pyramid,
                        &starts,
                        &shell,
                        DEPTH_SCALE,
                        p,
                    ),
                    Method::Cone(p) => trace_cone_shell(
                        &field,
                        &cone_map_of(&field, ConeKind::Conservative),
                        &shell,
                        p,
                    ),
                    Method::RelaxedCone(p) => trace_relaxed_cone_shell(
                        &field,
                        &cone_map_of(&field, ConeKind::Relaxed),
                        &shell,
                        p,
                    ),
                    _ => trace_relief_shell(&field, &shell, ReliefParams::default()),
                };
                let gpu = curved.is_relief(i);
                gpu_n += usize::from(gpu);
                cpu_n += usize::from(cpu.is_some());
                cover_same += usize::from(gpu == cpu.is_some());
                if let (true, Some(hit)) = (gpu, cpu) {
                    both += 1;
                    if (curved.hit_d[i] - hit.s).abs() <= 1e-3
                        && curved.height_fetches[i] == hit.height_fetches
                        && curved.depthmap_fetches[i] == hit.depthmap_fetches
                    {
                        hit_same += 1;
                    }
                }
            }
            let cover = cover_same as f64 / rays as f64;
            (
                rays,
                cover,
                hit_same as f64 / both.max(1) as f64,
                gpu_n,
                cpu_n,
            )
        };
        let (rays, cover, hits, gpu_n, cpu_n) = compare(1.0);
        println!(
            "{} with silhouettes: {rays} sphere pixels, GPU covers {gpu_n}, CPU {cpu_n}; coverage equal on {:.3} %, hits and counts equal on {:.3} % of both",
            method.name(),
            cover * 100.0,
            hits * 100.0
        );
        assert!(
            gpu_n < rays,
            "{}: the curved ray discards nothing",
            method.name()
        );
        assert!(
            cover >= 0.999,
            "{}: coverage agrees on {:.3} %",
            method.name(),
            cover * 100.0
        );
        assert!(
            hits >= 0.995,
            "{}: hits agree on {:.3} %",
            method.name(),
            hits * 100.0
        );
        let (_, perturbed, _, _, _) = compare(1.25);
        println!(
            "  against 1.25 x the curvature: coverage equal on {:.3} %",
            perturbed * 100.0
        );
        assert!(
            perturbed < 0.999,
            "{}: a perturbed curvature still agrees",
            method.name()
        );
    }
}

/// depthmap-exact's exactness holds on the GPU, not only in the CPU reference: in the 24 grazing
/// cases of `tests/stability.rs` (thin walls, spikes, terraces, pyramids at 256², depth scale
/// 0.1, the plane at θ 80°, 85°, 88° from azimuths 0° and 30°) the GPU's own record is asserted
/// within 0.1 % wrong surface against the exact intersector, as on the CPU.
#[test]
fn depthmap_exact_is_exact_on_the_gpu_in_the_grazing_cases() {
    let ctx = context();
    let method = Method::DepthMapExact(DepthMapExactParams::default());
    let mut worst = 0.0f64;
    for b in [
        Builtin::ThinWalls,
        Builtin::Spikes,
        Builtin::Terraces,
        Builtin::Pyramids,
    ] {
        let field = b.build(256);
        let maps = Bake::new(DEPTH_SCALE).build(&field).unwrap();
        for az in [0.0, 30.0] {
            for theta in [80.0, 85.0, 88.0] {
                let frame = render(
                    &ctx,
                    &field,
                    &maps,
                    SceneKind::Plane,
                    (az, theta),
                    (160, 120),
                    &method,
                    Display::Shaded,
                );
                let e = compare_to_exact(&field, &frame.to_ray_record());
                worst = worst.max(e.wrong_surface_share);
                assert!(
                    e.relief_pixels > 5000 && e.wrong_surface_share <= 0.001,
                    "{b:?} az {az} θ {theta}: {e:?}"
                );
            }
        }
    }
    eprintln!(
        "depthmap-exact on the GPU, 24 grazing cases: worst wrong surface {:.4} %",
        100.0 * worst
    );
}

#[test]
fn the_comparison_fails_on_a_perturbed_record() {
    let ctx = context();
    let field = Builtin::Pyramids.build(256);
    let maps = Bake::new(DEPTH_SCALE).build(&field).unwrap();
    for method in [
        Method::DepthMap(DepthMapParams::default()),
        Method::DepthMapExact(DepthMapExactParams::default()),
        Method::MaxMip(MaxMipParams::default()),
        Method::Cone(ConeParams::default()),
        Method::RelaxedCone(ConeParams::default()),
    ] {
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

/// One frame with shadows and AO on, and its light record (the second pass), read back.
#[allow(clippy::too_many_arguments)]
fn render_light(
    ctx: &GpuContext,
    field: &HeightField,
    maps: &DepthMapSet,
    baked: Option<&depthrelief::bake::ao::BakedAo>,
    kind: SceneKind,
    view: (f32, f32),
    size: (u32, u32),
    method: &Method,
    shadows: depthrelief::render::ShadowMode,
    ao: depthrelief::render::AoMode,
    toward_light: glam::Vec3,
) -> HeadlessFrame {
    use depthrelief::render::AoTexture;
    let params = SceneParams::new(kind, size.0, size.1)
        .with_view(view.0, view.1)
        .with_depth_scale(DEPTH_SCALE);
    let camera = Camera::new(&params);
    let mesh = Mesh::for_scene(kind);
    let mut renderer = ReliefRenderer::new(&ctx.device).unwrap();
    let height = HeightTexture::new(&ctx.device, &ctx.queue, field).unwrap();
    let maps_tex = DepthMapTexture::new(&ctx.device, &ctx.queue, maps).unwrap();
    let ao_tex = match baked {
        Some(b) => AoTexture::new(&ctx.device, &ctx.queue, b).unwrap(),
        None => AoTexture::dummy(&ctx.device).unwrap(),
    };
    // The pyramid and the safe starts: the depthmap-exact shadow test reads them.
    let pyramid = PyramidTexture::new(&ctx.device, &ctx.queue, &MinPyramid::build(field)).unwrap();
    let starts = safe_starts_of(field);
    let starts_tex = DepthMapTexture::new(&ctx.device, &ctx.queue, &starts.maps).unwrap();
    let cones = ConeTexture::dummy(&ctx.device).unwrap();
    let material = renderer
        .bind_textures(
            &ctx.device,
            MaterialTextures {
                height: &height,
                maps: &maps_tex,
                ao: &ao_tex,
                pyramid: &pyramid,
                cones: &cones,
                safe_starts: &starts_tex,
            },
        )
        .unwrap();
    let buffers = MeshBuffers::new(&ctx.device, &mesh.vertices, &mesh.indices).unwrap();
    let target = HeadlessTarget::new(ctx, size.0, size.1).unwrap();
    let mut u = ReliefUniforms::with_depth_scale(DEPTH_SCALE);
    u.set_light(toward_light);
    u.set_depth_maps(maps);
    u.set_safe_starts(&starts);
    u.set_addressing(field.addressing());
    u.set_shadows(shadows, &depthrelief::bake::shadow::ShadowParams::default());
    u.set_ao(ao, &depthrelief::bake::ao::AoParams::default());
    set_camera(&mut u, &camera, 0.01, 1600.0);
    target
        .render(ctx, &mut renderer, &material, &buffers, method, &u)
        .unwrap();
    target
        .render_light_record(ctx, &mut renderer, &material, &buffers, method, &u)
        .unwrap();
    target.read_back(ctx).unwrap()
}

fn light_passes(s: &depthrelief::bake::metrics::LightReplayStats, shadows: bool, ao: bool) -> bool {
    (!shadows
        || (s.shadow_pixels > 0
            && s.lit_equal_share >= 0.995
            && s.shadow_counts_equal_share >= 0.99))
        && (!ao
            || (s.ao_pixels > 0 && s.ao_within_share >= 0.99 && s.ao_counts_equal_share >= 0.99))
}

/// The GPU's shadow verdicts and AO against the CPU reference, replayed on the GPU's own
/// hits and light slopes (the record's channels): `lit` equal on >= 99.5 % of the pixels with
/// a shadow ray and shadow fetch counts equal on >= 99 %; `ao` within 1e-4 and AO fetch counts
/// equal on >= 99 %. Depth-map and relief shadows, run-time and baked AO, on the rocks plane
/// (light at 70°) and the default scene (light at 45°).
#[test]
fn gpu_shadows_and_ao_match_the_cpu_reference() {
    use depthrelief::bake::ao::{AoMethod, AoParams, AoTracer, BakedAo};
    use depthrelief::bake::metrics::replay_light;
    use depthrelief::bake::shadow::{ShadowParams, ShadowTracer};
    use depthrelief::render::{AoMode, ShadowMode};
    let ctx = context();
    let method = Method::DepthMap(DepthMapParams::default());
    // (name, field, scene, view, light theta)
    type Case = (&'static str, HeightField, SceneKind, (f32, f32), f32);
    let cases: Vec<Case> = vec![
        ("rocks-plane", rocks(), SceneKind::Plane, (0.0, 45.0), 70.0),
        (
            "pyramids-sphere",
            Builtin::Pyramids.build(256),
            SceneKind::Sphere,
            (0.0, 0.0),
            45.0,
        ),
    ];
    for (name, field, kind, view, theta) in cases {
        let maps = Bake::new(DEPTH_SCALE).build(&field).unwrap();
        let baked = BakedAo::from_maps(&field, &maps, &AoParams::default()).unwrap();
        let light = shade::light_direction(45.0, 90.0 - theta);
        let pyramid = MinPyramid::build(&field);
        let starts = safe_starts_of(&field);
        // (shadows, AO, light azimuth, whether the shadow fetch counts must agree). The light
        // at azimuth 45° lies, in the plane's tangent space, exactly on a border of the safe
        // starts' 11.25° azimuth cells (225°): the GPU's atan2 and the CPU's round it to
        // either cell, both of which hold the direction (the cells are widened by
        // ANGLE_MARGIN), so the verdicts agree and the walk's fetch counts may not (94 % of
        // the pixels measured). Off the border (40°) the counts agree too.
        for (shadows, ao, light_az, counts) in [
            (ShadowMode::DepthMap, AoMode::Runtime, 45.0, true),
            (ShadowMode::Relief, AoMode::Baked, 45.0, true),
            (ShadowMode::DepthMapExact, AoMode::Runtime, 45.0, false),
            (ShadowMode::DepthMapExact, AoMode::Runtime, 40.0, true),
        ] {
            let light = shade::light_direction(light_az, 90.0 - theta);
            let frame = render_light(
                &ctx,
                &field,
                &maps,
                Some(&baked),
                kind,
                view,
                (120, 90),
                &method,
                shadows,
                ao,
                light,
            );
            let record = frame.to_ray_record();
            let st = ShadowTracer::with_precomputed(
                &field,
                DEPTH_SCALE,
                shadows.method().unwrap(),
                ShadowParams::default(),
                Precomputed {
                    maps: Some(&maps),
                    pyramid: Some(&pyramid),
                    starts: Some(&starts),
                    cones: None,
                    mips: None,
                },
            )
            .unwrap();
            let at = AoTracer::new(
                &field,
                DEPTH_SCALE,
                ao.method().unwrap(),
                AoParams::default(),
                Some(&maps),
                Some(&baked),
            )
            .unwrap();
            let s = replay_light(&record, Some(&st), Some(&at), 1e-4);
            eprintln!(
                "{name} {} / {}: {} px, lit equal {:.3} %, shadow counts equal {:.3} %, ao within 1e-4 {:.3} %, ao counts equal {:.3} %, max ao diff {:.2e}",
                shadows.name(),
                ao.name(),
                s.shadow_pixels,
                100.0 * s.lit_equal_share,
                100.0 * s.shadow_counts_equal_share,
                100.0 * s.ao_within_share,
                100.0 * s.ao_counts_equal_share,
                s.max_ao_diff
            );
            assert!(s.shadow_pixels > 3000, "{name}: {s:?}");
            if counts {
                assert!(
                    light_passes(&s, true, true),
                    "{name} {shadows:?} {ao:?}: {s:?}"
                );
            } else {
                assert!(
                    s.lit_equal_share >= 0.999 && light_passes(&s, false, true),
                    "{name} {shadows:?} {ao:?} (light on a cell border): {s:?}"
                );
            }
            // The record's shadow channels are what the metrics read.
            assert!(record.optional("lit").is_some() && record.optional("ao").is_some());
        }
        // Tests of the test: flipped verdicts, another light, and the other AO form fail.
        let frame = render_light(
            &ctx,
            &field,
            &maps,
            Some(&baked),
            kind,
            view,
            (120, 90),
            &method,
            ShadowMode::DepthMap,
            AoMode::Runtime,
            light,
        );
        let record = frame.to_ray_record();
        let st = ShadowTracer::new(
            &field,
            DEPTH_SCALE,
            depthrelief::bake::shadow::ShadowMethod::DepthMap,
            ShadowParams::default(),
            Some(&maps),
        )
        .unwrap();
        let baked_tracer = AoTracer::new(
            &field,
            DEPTH_SCALE,
            AoMethod::Baked,
            AoParams::default(),
            None,
            Some(&baked),
        )
        .unwrap();
        let runtime_tracer = AoTracer::new(
            &field,
            DEPTH_SCALE,
            AoMethod::Runtime,
            AoParams::default(),
            Some(&maps),
            None,
        )
        .unwrap();
        assert!(light_passes(
            &replay_light(&record, Some(&st), Some(&runtime_tracer), 1e-4),
            true,
            true
        ));
        let mut bad = record.clone();
        let mut lit = bad.optional("lit").unwrap().to_vec();
        let relief: Vec<usize> = (0..bad.pixels()).filter(|&i| bad.is_relief(i)).collect();
        for &i in relief.iter().step_by(50) {
            lit[i] = 1.0 - lit[i];
        }
        bad.set_optional("lit", lit);
        assert!(
            !light_passes(&replay_light(&bad, Some(&st), None, 1e-4), true, false),
            "{name}: flipped verdicts passed"
        );
        assert!(
            !light_passes(
                &replay_light(&record, None, Some(&baked_tracer), 1e-4),
                false,
                true
            ),
            "{name}: run-time AO passed as baked"
        );
        let other = render_light(
            &ctx,
            &field,
            &maps,
            None,
            kind,
            view,
            (120, 90),
            &method,
            ShadowMode::DepthMap,
            AoMode::Off,
            shade::light_direction(135.0, 90.0 - theta),
        );
        let mut swapped = record.clone();
        swapped.set_optional(
            "lit",
            other.to_ray_record().optional("lit").unwrap().to_vec(),
        );
        assert!(
            !light_passes(&replay_light(&swapped, Some(&st), None, 1e-4), true, false),
            "{name}: another light's verdicts passed"
        );
    }
}
