//! Relief to the horizon: footprint-aware tracing on the GPU against its CPU twin on the ground
//! scene (the GPU's record replayed at the levels the GPU chose, reproduced from the record's
//! own entries), shown to fail on perturbed levels; close-ups unchanged where the footprint is
//! below one texel; and the CPU figures the acceptance rests on: fewer fetches, exact methods
//! exact, less flicker beyond the supersampled reference's.
//!
//! The GPU tests need an adapter; on a machine without one they fail with the install line
//! (`apt-get install -y mesa-vulkan-drivers` brings lavapipe). They never skip.

use depthrelief::bake::builtin::Builtin;
use depthrelief::bake::horizon::{
    dolly, flicker, reference_flicker, render_frame, replay_lod, visible_base, FrameScene, LodData,
};
use depthrelief::bake::lod::LodParams;
use depthrelief::bake::methods::{DataSettings, Method, MethodData, MethodId};
use depthrelief::bake::record::RayRecord;
use depthrelief::bake::scene::{Camera, SceneKind, SceneParams};
use depthrelief::bake::{shade, Bake, HeightField};
use depthrelief::render::{
    set_camera, AoTexture, ConeTexture, DepthMapTexture, GpuContext, HeadlessTarget, HeightTexture,
    LodTextures, MaterialTextures, Mesh, MeshBuffers, PyramidTexture, ReliefRenderer,
    ReliefUniforms,
};

const DEPTH_SCALE: f32 = 0.1;

fn context() -> GpuContext {
    GpuContext::new_headless().unwrap_or_else(|e| panic!("GPU test: {e}"))
}

/// A field and the data of every GPU method with the footprint-aware data, a small bake.
fn setup(field: &HeightField) -> MethodData {
    let settings = DataSettings::new(DEPTH_SCALE).with_bake(
        Bake::new(DEPTH_SCALE)
            .directions(16, 8)
            .resolution(16)
            .oversample(128),
    );
    MethodData::build_for(MethodId::gpu_methods(), field, &settings)
        .unwrap()
        // The default has the lowest fade start of `LodParams::for_method`: a base for every method.
        .with_lod(field, visible_base(field, &LodParams::default()))
}

/// One GPU frame of `method` on `params`, footprint-aware with `lod`.
fn render(
    ctx: &GpuContext,
    field: &HeightField,
    data: &MethodData,
    params: &SceneParams,
    method: &Method,
    lod: Option<(&LodParams, &LodData<'_>)>,
) -> RayRecord {
    let mut renderer = ReliefRenderer::new(&ctx.device).unwrap();
    let height = HeightTexture::new(&ctx.device, &ctx.queue, field).unwrap();
    let dummy = || DepthMapTexture::dummy(&ctx.device, &ctx.queue).unwrap();
    let maps = data.maps.as_ref().map_or_else(dummy, |m| {
        DepthMapTexture::new(&ctx.device, &ctx.queue, m).unwrap()
    });
    let starts = data.starts.as_ref().map_or_else(dummy, |s| {
        DepthMapTexture::new(&ctx.device, &ctx.queue, &s.maps).unwrap()
    });
    let pyramid =
        PyramidTexture::new(&ctx.device, &ctx.queue, data.pyramid.as_ref().unwrap()).unwrap();
    let cones = match method.cone_kind().and_then(|k| data.cone_map(k)) {
        Some(c) => ConeTexture::new(&ctx.device, &ctx.queue, c, field).unwrap(),
        None => ConeTexture::dummy(&ctx.device).unwrap(),
    };
    let ao = AoTexture::dummy(&ctx.device).unwrap();
    let mut material = renderer
        .bind_textures(
            &ctx.device,
            MaterialTextures {
                height: &height,
                maps: &maps,
                ao: &ao,
                pyramid: &pyramid,
                cones: &cones,
                safe_starts: &starts,
            },
        )
        .unwrap();
    let mut u = ReliefUniforms::with_depth_scale(DEPTH_SCALE);
    u.set_light(shade::default_light());
    if let Some(m) = &data.maps {
        u.set_depth_maps(m);
    }
    if let Some(s) = &data.starts {
        u.set_safe_starts(s);
    }
    u.set_addressing(field.addressing());
    let mut target = HeadlessTarget::new(ctx, params.width, params.height).unwrap();
    if let Some((p, d)) = lod {
        let textures = LodTextures::new(&ctx.device, &ctx.queue, d, field.addressing()).unwrap();
        renderer.bind_lod(&ctx.device, &mut material, &textures);
        u.set_lod(p, d.visible);
        target.lod = true;
    }
    set_camera(&mut u, &Camera::new(params), 0.01, 1600.0);
    let mesh = Mesh::for_scene(params.kind);
    let buffers = MeshBuffers::new(&ctx.device, &mesh.vertices, &mesh.indices).unwrap();
    target
        .render(ctx, &mut renderer, &material, &buffers, method, &u)
        .unwrap();
    target.read_back(ctx).unwrap().to_ray_record()
}

fn ground(w: u32, h: u32) -> SceneParams {
    SceneParams::new(SceneKind::Ground, w, h).with_depth_scale(DEPTH_SCALE)
}

#[test]
fn the_gpu_traces_the_ground_as_its_cpu_twin_at_every_level() {
    let ctx = context();
    let field = Builtin::Bumps.build(256);
    let data = setup(&field);
    let lod_data = data.lod_data().unwrap();
    let params = ground(160, 120);
    for id in MethodId::gpu_methods() {
        // The method's defaults, and a late fade that leaves most pixels traced, at every
        // level the ground shows.
        let late = LodParams {
            fade_start: 6.0,
            ..LodParams::for_method(id)
        };
        for (what, lod) in [("defaults", LodParams::for_method(id)), ("late fade", late)] {
            let method = id.default_method();
            let record = render(
                &ctx,
                &field,
                &data,
                &params,
                &method,
                Some((&lod, &lod_data)),
            );
            let tracer = data.tracer(&field, method).unwrap();
            let s = replay_lod(&record, &tracer, &lod, 1e-3, 0.0).unwrap();
            let relief = (0..record.pixels())
                .filter(|&i| record.is_relief(i))
                .count();
            // Nearly every relief pixel's quad lies on the relief (all but the horizon's edge).
            assert!(
                s.relief_pixels as f64 >= 0.98 * relief as f64,
                "{id} ({what}): {} of {relief} replayed",
                s.relief_pixels
            );
            eprintln!(
                "{id} ({what}): {} pixels replayed, hits within 1e-3 {:.5}, counts equal {:.5}",
                s.relief_pixels, s.hit_within_share, s.counts_equal_share
            );
            assert!(
                s.hit_within_share >= 0.999 && s.counts_equal_share >= 0.999,
                "{id} ({what}): hits {:.5}, counts {:.5} (max diff {})",
                s.hit_within_share,
                s.counts_equal_share,
                s.max_hit_diff
            );
            if what == "defaults" {
                continue;
            }
            let (_, fade) = depthrelief::bake::horizon::record_lod(&record, &field, &lod);
            let traced = fade.iter().filter(|f| **f < 1.0).count();
            assert!(
                traced as f64 >= 0.9 * relief as f64,
                "{id}: {traced} of {relief} traced"
            );
            // The same record replayed a quarter level off is refused: the levels matter.
            let off = replay_lod(&record, &tracer, &lod, 1e-3, 0.25).unwrap();
            eprintln!(
                "{id}: a quarter level off, hits {:.5}, counts {:.5}",
                off.hit_within_share, off.counts_equal_share
            );
            if !id.info().exact {
                assert!(
                    off.counts_equal_share < 0.99,
                    "{id}: a perturbed level still agrees on {:.4}",
                    off.counts_equal_share
                );
            }
        }
    }
}

#[test]
fn close_ups_are_unchanged_where_a_pixel_covers_at_most_one_texel() {
    let ctx = context();
    let field = Builtin::Pyramids.build(256);
    let data = setup(&field);
    let lod_data = data.lod_data().unwrap();
    // The plane close-up: 1.5 tiles of 256 texels across 512 pixels, most under a texel each;
    // and the default scene (the sphere, whose pixels mostly cover more than a texel).
    let scenes = [(SceneKind::Plane, 100_000), (SceneKind::Sphere, 0)];
    let methods = [
        MethodId::Relief,
        MethodId::DepthMap,
        MethodId::DepthMapExact,
    ];
    for ((kind, want_fine), id) in scenes.into_iter().flat_map(|s| methods.map(|m| (s, m))) {
        let params = SceneParams::new(kind, 512, 512).with_depth_scale(DEPTH_SCALE);
        let lod = LodParams::for_method(id);
        let method = id.default_method();
        let flat = render(&ctx, &field, &data, &params, &method, None);
        let lod_rec = render(
            &ctx,
            &field,
            &data,
            &params,
            &method,
            Some((&lod, &lod_data)),
        );
        let (level, _) = depthrelief::bake::horizon::record_lod(&lod_rec, &field, &lod);
        let (mut fine, mut same, mut relief, mut changed) = (0usize, 0usize, 0usize, 0usize);
        for (i, &l) in level.iter().enumerate() {
            if !flat.is_relief(i) {
                continue;
            }
            relief += 1;
            let equal = flat.hit_d[i] == lod_rec.hit_d[i]
                && flat.height_fetches[i] == lod_rec.height_fetches[i]
                && flat.depthmap_fetches[i] == lod_rec.depthmap_fetches[i];
            if !equal {
                changed += 1;
            }
            if l == 0.0 {
                fine += 1;
                if equal {
                    same += 1;
                }
            }
        }
        eprintln!(
            "{kind} {id}: {relief} relief pixels, {fine} at level 0 (all unchanged: {}), {:.2} % changed",
            same == fine,
            100.0 * changed as f64 / relief.max(1) as f64
        );
        assert!(fine >= want_fine, "{kind} {id}: {fine} pixels at level 0");
        assert_eq!(same, fine, "{kind} {id}: level-0 pixels changed");
    }
}

#[test]
fn footprint_aware_tracing_fetches_less_flickers_less_and_keeps_the_exact_methods_exact() {
    let field = Builtin::Bumps.build(256);
    let data = setup(&field);
    let lod_data = data.lod_data().unwrap();
    let scene = FrameScene {
        params: ground(128, 96),
        field: &field,
        light_world: shade::default_light(),
    };
    let path = dolly(&scene.params, 4, 1.0 / 64.0);
    // Flicker is measured as the acceptance measures it: the frame-to-frame change beyond the
    // supersampled reference's own along the same path (the dolly itself changes the image).
    let pyramid = data
        .pyramid
        .as_ref()
        .expect("the GPU methods' data holds maxmip's pyramid");
    let reference_flicker = reference_flicker(&scene, &path, pyramid, 4).unwrap();
    for id in [MethodId::Relief, MethodId::DepthMapExact] {
        let lod = LodParams::for_method(id);
        let tracer = data.tracer(&field, id.default_method()).unwrap();
        let frames = |l: Option<(&LodParams, &LodData<'_>)>| {
            path.iter()
                .map(|p| {
                    render_frame(
                        &FrameScene {
                            params: *p,
                            ..scene
                        },
                        &tracer,
                        l,
                    )
                    .unwrap()
                })
                .collect::<Vec<_>>()
        };
        let (off, on) = (frames(None), frames(Some((&lod, &lod_data))));
        let charged = |f: &depthrelief::bake::horizon::Frame| {
            f.record
                .group_fetches(depthrelief::bake::record::SIMD_GROUP_8)
        };
        assert!(
            charged(&on[0]) <= 0.6 * charged(&off[0]),
            "{id}: {} against {}",
            charged(&on[0]),
            charged(&off[0])
        );
        let (flicker_on, flicker_off) = (
            flicker(&on).unwrap() - reference_flicker,
            flicker(&off).unwrap() - reference_flicker,
        );
        eprintln!("{id}: flicker beyond the reference's {flicker_on:.5} against {flicker_off:.5}");
        assert!(
            flicker_on < 0.5 * flicker_off,
            "{id}: flicker {flicker_on} against {flicker_off}"
        );
        if id == MethodId::DepthMapExact {
            // Traced pixels (not faded out) keep the exact hit of level 0.
            let f = &on[0];
            let wrong = depthrelief::bake::horizon::traced_errors(&field, &f.record, &f.fade);
            assert_eq!(wrong.wrong_surface_share, 0.0, "{id}");
        }
    }
}
