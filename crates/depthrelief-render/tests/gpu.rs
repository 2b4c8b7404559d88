//! GPU tests (lavapipe on CI: `apt-get install -y mesa-vulkan-drivers`). They FAIL, not skip,
//! when no adapter is found.

use depthrelief_bake::builtin::Builtin;
use depthrelief_bake::methods::{
    DepthMapParams, Method, MethodId, PomParams, ReliefParams, Tracer,
};
use depthrelief_bake::scene::{pixel_ray, Camera, SceneKind, SceneParams};
use depthrelief_bake::{Bake, BitDepth, DepthMapSet, HeightField};
use depthrelief_render::headless::padded_bytes_per_row;
use depthrelief_render::*;

const DEPTH_SCALE: f32 = 0.1;
const NEAR: f32 = 0.05;
const FAR: f32 = 100.0;

fn ctx() -> GpuContext {
    match GpuContext::new_headless() {
        Ok(ctx) => ctx,
        Err(e) => panic!("GPU test needs an adapter: {e}"),
    }
}

/// The plane y = 0 from −1 to 1, uv = (x, z), N = +Y, T = +X, B = w·(N × T) = +Z with w = −1
/// (since +Y × +X = −Z): the CPU plane scene's frame.
fn quad() -> (Vec<Vertex>, Vec<u32>) {
    let v = |x: f32, z: f32| Vertex {
        position: [x, 0.0, z],
        normal: [0.0, 1.0, 0.0],
        uv: [x, z],
        tangent: [1.0, 0.0, 0.0, -1.0],
        curvature: [0.0, 0.0],
    };
    (
        vec![v(-1.0, -1.0), v(1.0, -1.0), v(1.0, 1.0), v(-1.0, 1.0)],
        vec![0, 2, 1, 0, 3, 2],
    )
}

fn field() -> HeightField {
    Builtin::Pyramids.build(64)
}

fn bake(field: &HeightField, bits: BitDepth) -> DepthMapSet {
    Bake::new(DEPTH_SCALE)
        .directions(8, 4)
        .oversample(64)
        .resolution(16)
        .bits(bits)
        .build(field)
        .expect("bake")
}

fn methods() -> [Method; 4] {
    [
        Method::Relief(ReliefParams::default()),
        Method::Pom(PomParams::default()),
        Method::DepthMap(DepthMapParams::default()),
        Method::Exact,
    ]
}

/// Everything one frame of the plane scene needs.
struct Scene {
    ctx: GpuContext,
    field: HeightField,
    set: DepthMapSet,
    params: SceneParams,
    camera: Camera,
    renderer: ReliefRenderer,
    material: ReliefMaterial,
    mesh: MeshBuffers,
    target: HeadlessTarget,
    uniforms: ReliefUniforms,
}

fn scene(width: u32, height: u32, bits: BitDepth) -> Scene {
    let ctx = ctx();
    let field = field();
    let set = bake(&field, bits);
    let params = SceneParams::new(SceneKind::Plane, width, height)
        .with_view(20.0, 35.0)
        .with_depth_scale(DEPTH_SCALE);
    let camera = Camera::new(&params);
    let renderer = ReliefRenderer::new(&ctx.device).expect("renderer");
    let height_tex = HeightTexture::new(&ctx.device, &ctx.queue, &field).expect("height");
    let maps = DepthMapTexture::new(&ctx.device, &ctx.queue, &set).expect("maps");
    let material = renderer
        .bind(&ctx.device, &height_tex, &maps)
        .expect("bind");
    let (vertices, indices) = quad();
    let mesh = MeshBuffers::new(&ctx.device, &vertices, &indices).expect("mesh");
    let target = HeadlessTarget::new(&ctx, width, height).expect("target");
    let mut uniforms = ReliefUniforms {
        light_dir: [0.3, 0.9, 0.3, 0.0],
        ..Default::default()
    };
    uniforms.method.depth_scale = DEPTH_SCALE;
    uniforms.set_depth_maps(&set);
    uniforms.set_addressing(field.addressing());
    set_camera(&mut uniforms, &camera, NEAR, FAR);
    Scene {
        ctx,
        field,
        set,
        params,
        camera,
        renderer,
        material,
        mesh,
        target,
        uniforms,
    }
}

impl Scene {
    fn frame(&mut self, method: &Method) -> HeadlessFrame {
        self.target
            .render(
                &self.ctx,
                &mut self.renderer,
                &self.material,
                &self.mesh,
                method,
                &self.uniforms,
            )
            .expect("render");
        self.target.read_back(&self.ctx).expect("read back")
    }
}

#[test]
fn no_adapter_error_names_mesa_vulkan_drivers() {
    let text = GpuError::NoAdapter.to_string();
    assert_eq!(
        text,
        "no GPU adapter found; install lavapipe with `apt-get install -y mesa-vulkan-drivers` (Debian/Ubuntu)"
    );
    // No backend at all: no adapter, and that error.
    match GpuContext::with_backends(wgpu::Backends::empty()) {
        Err(e) => {
            assert_eq!(e, GpuError::NoAdapter);
            assert!(e.to_string().contains("mesa-vulkan-drivers"), "{e}");
        }
        Ok(c) => panic!("an adapter without backends: {:?}", c.adapter_info()),
    }
}

#[test]
fn context_reports_adapter_and_limits() {
    let ctx = ctx();
    let info = ctx.adapter_info();
    let limits = ctx.device.limits();
    println!(
        "adapter: {} ({:?}, driver {} {}), timestamps: {}, max_texture_array_layers {}, \
         max_color_attachment_bytes_per_sample {}",
        info.name,
        info.backend,
        info.driver,
        info.driver_info,
        ctx.has_timestamps(),
        limits.max_texture_array_layers,
        limits.max_color_attachment_bytes_per_sample
    );
    assert_eq!(
        limits,
        ctx.adapter.limits(),
        "device opened with the adapter's limits"
    );
    assert!(limits.max_color_attachment_bytes_per_sample >= 32);
}

#[test]
fn camera_matrix_maps_pixel_dirs_to_their_pixels() {
    for (kind, view) in [
        (SceneKind::Plane, (0.0, 45.0)),
        (SceneKind::Plane, (73.0, 80.0)),
        (SceneKind::Sphere, (30.0, -20.0)),
        (SceneKind::Sphere, (0.0, 89.0)),
    ] {
        let params = SceneParams::new(kind, 64, 48).with_view(view.0, view.1);
        let cam = Camera::new(&params);
        let m = view_proj_for(&cam, NEAR, FAR).as_dmat4();
        for (i, j) in [(0, 0), (63, 0), (0, 47), (63, 47), (31, 23), (10, 40)] {
            for t in [0.5, 2.0, 20.0] {
                let p = cam.position + t * cam.pixel_dir(i, j);
                let clip = m * p.extend(1.0);
                let ndc = clip.truncate() / clip.w;
                let x = (ndc.x + 1.0) / 2.0 * 64.0;
                let y = (1.0 - ndc.y) / 2.0 * 48.0;
                assert!(
                    (x - (f64::from(i) + 0.5)).abs() < 1e-3
                        && (y - (f64::from(j) + 0.5)).abs() < 1e-3,
                    "{kind} {view:?}: pixel ({i}, {j}) at t {t} projects to ({x}, {y})"
                );
                assert!((0.0..=1.0).contains(&ndc.z), "depth {} out of 0..1", ndc.z);
            }
        }
    }
}

#[test]
fn every_method_renders_the_quad() {
    let mut s = scene(64, 48, BitDepth::Eight);
    let n = 64 * 48;
    for method in methods() {
        let frame = s.frame(&method);
        assert_eq!(frame.counts.len(), n);
        assert_eq!(frame.color_srgb.len(), 4 * n);
        let record = frame.to_ray_record();
        let tracer = Tracer::new(&s.field, DEPTH_SCALE, method, Some(&s.set)).expect("tracer");
        let (mut covered, mut same_hit, mut same_counts, mut both) = (0, 0, 0, 0);
        for i in 0..n {
            let (x, y) = ((i % 64) as u32, (i / 64) as u32);
            let cpu = pixel_ray(&s.params, &s.camera, x, y);
            if !record.is_relief(i) {
                assert_eq!(record.height_fetches[i], 0);
                assert_eq!(record.entry_u[i], 0.0);
                continue;
            }
            covered += 1;
            let d = record.hit_d[i];
            assert!(
                (0.0..=1.0).contains(&d),
                "{}: hit_d {d} at {i}",
                method.name()
            );
            for v in [
                record.entry_u[i],
                record.entry_v[i],
                record.slope_u[i],
                record.slope_v[i],
            ] {
                assert!(v.is_finite(), "{}: ray not finite at {i}", method.name());
            }
            assert!(
                record.height_fetches[i] > 0,
                "{}: no fetch at {i}",
                method.name()
            );
            let expected_maps = u32::from(matches!(method, Method::DepthMap(_)));
            assert_eq!(
                record.depthmap_fetches[i],
                expected_maps,
                "{}",
                method.name()
            );
            // The GPU's ray against the CPU scene's, where the CPU sees the quad too.
            if let Some(cpu) = cpu {
                let e = cpu.ray.entry;
                if e.x.abs() < 0.99 && e.y.abs() < 0.99 {
                    both += 1;
                    let gpu = record.ray(i);
                    assert!(
                        (gpu.entry - e).length() < 1e-3,
                        "{}: entry {} vs CPU {} at ({x}, {y})",
                        method.name(),
                        gpu.entry,
                        e
                    );
                    assert!(
                        (gpu.slope - cpu.ray.slope).length()
                            < 1e-3 * (1.0 + cpu.ray.slope.length()),
                        "{}: slope {} vs CPU {} at ({x}, {y})",
                        method.name(),
                        gpu.slope,
                        cpu.ray.slope
                    );
                }
            }
            // The CPU reference on the GPU's own ray.
            let t = tracer.trace(&record.ray(i));
            let tol = if matches!(method, Method::Exact) {
                0.01
            } else {
                1e-4
            };
            if (t.hit_d - d).abs() <= tol {
                same_hit += 1;
            }
            if t.height_fetches == record.height_fetches[i] {
                same_counts += 1;
            }
        }
        let share = |k: usize| k as f64 / covered.max(1) as f64;
        println!(
            "{}: {covered} pixels covered, {both} seen by the CPU scene too, hit_d as the CPU's \
             on {:.1} %, height fetches as the CPU's on {:.1} %",
            method.name(),
            100.0 * share(same_hit),
            100.0 * share(same_counts)
        );
        assert!(
            covered > n / 3,
            "{}: only {covered} pixels covered",
            method.name()
        );
        assert!(
            both > n / 3,
            "{}: only {both} pixels comparable",
            method.name()
        );
        assert!(
            share(same_hit) > 0.95,
            "{}: hit_d differs from the CPU",
            method.name()
        );
        if !matches!(method, Method::Exact) {
            assert!(
                share(same_counts) > 0.9,
                "{}: counts differ from the CPU",
                method.name()
            );
        }
        // The background is the CPU renders' background.
        let bg = depthrelief_bake::shade::BACKGROUND_SRGB;
        if let Some(i) = (0..n).find(|&i| !frame.is_relief(i)) {
            let px = &frame.color_srgb[4 * i..4 * i + 3];
            assert!(
                px.iter().zip(bg).all(|(&a, b)| a.abs_diff(b) <= 1),
                "background {px:?} vs {bg:?}"
            );
        }
    }
}

#[test]
fn sixteen_bit_depth_maps_render() {
    let mut s = scene(32, 24, BitDepth::Sixteen);
    let frame = s.frame(&Method::DepthMap(DepthMapParams::default()));
    let covered: Vec<usize> = (0..32 * 24).filter(|&i| frame.is_relief(i)).collect();
    assert!(!covered.is_empty());
    for &i in &covered {
        assert_eq!(frame.depthmap_fetches(i), 1);
        assert!(frame.height_fetches(i) > 0);
        assert!((0.0..=1.0).contains(&frame.hit_d[i]));
    }
}

#[test]
fn render_timed_reports_its_source() {
    let mut s = scene(64, 48, BitDepth::Eight);
    let method = Method::DepthMap(DepthMapParams::default());
    let timing = s
        .target
        .render_timed(
            &s.ctx,
            &mut s.renderer,
            &s.material,
            &s.mesh,
            &method,
            &s.uniforms,
        )
        .expect("timed render");
    println!(
        "depthmap 64x48: {:.3} ms ({}), wall {:.3} ms",
        timing.ms, timing.source, timing.wall_ms
    );
    let expected = if s.ctx.has_timestamps() {
        TimingSource::Timestamp
    } else {
        TimingSource::Wall
    };
    assert_eq!(timing.source, expected);
    assert!(timing.ms.is_finite() && timing.ms >= 0.0);
    assert!(timing.wall_ms > 0.0);
    // The frame is still there to read.
    let frame = s.target.read_back(&s.ctx).expect("read back");
    assert!((0..64 * 48).any(|i| frame.is_relief(i)));
}

#[test]
fn engine_pass_with_one_colour_target() {
    // An engine draws into its own pass: one colour target (no ray record), with and without
    // a depth buffer, a dummy depth-map texture for a method that needs none.
    let ctx = ctx();
    let mut renderer = ReliefRenderer::new(&ctx.device).expect("renderer");
    let height = HeightTexture::new(&ctx.device, &ctx.queue, &field()).expect("height");
    let dummy = DepthMapTexture::dummy(&ctx.device, &ctx.queue).expect("dummy");
    let material = renderer.bind(&ctx.device, &height, &dummy).expect("bind");
    let params = SceneParams::new(SceneKind::Plane, 40, 30).with_view(0.0, 30.0);
    let mut uniforms = ReliefUniforms::default();
    set_camera(&mut uniforms, &Camera::new(&params), NEAR, FAR);
    material.set_uniforms(&ctx.queue, &uniforms);
    let (vertices, indices) = quad();
    let mesh = MeshBuffers::new(&ctx.device, &vertices, &indices).expect("mesh");
    let format = wgpu::TextureFormat::Rgba8Unorm;
    let make = |format, usage| {
        ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: None,
            size: wgpu::Extent3d {
                width: 40,
                height: 30,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage,
            view_formats: &[],
        })
    };
    let color = make(
        format,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
    );
    let depth = make(
        wgpu::TextureFormat::Depth32Float,
        wgpu::TextureUsages::RENDER_ATTACHMENT,
    );
    let color_view = color.create_view(&Default::default());
    let depth_view = depth.create_view(&Default::default());
    for depth_format in [None, Some(wgpu::TextureFormat::Depth32Float)] {
        for kind in [MethodId::Relief, MethodId::Pom] {
            let key = ReliefPipelineKey::color_only(kind, format, depth_format);
            let pipeline = renderer.pipeline(&ctx.device, key).expect("pipeline");
            let again = renderer
                .pipeline(&ctx.device, key)
                .expect("cached pipeline");
            assert_eq!(pipeline, again, "the cache returns the same pipeline");
            let buffer = ctx
                .scoped(|| {
                    let mut encoder = ctx.device.create_command_encoder(&Default::default());
                    {
                        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                            label: None,
                            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                                view: &color_view,
                                depth_slice: None,
                                resolve_target: None,
                                ops: wgpu::Operations {
                                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                                    store: wgpu::StoreOp::Store,
                                },
                            })],
                            depth_stencil_attachment: depth_format.map(|_| {
                                wgpu::RenderPassDepthStencilAttachment {
                                    view: &depth_view,
                                    depth_ops: Some(wgpu::Operations {
                                        load: wgpu::LoadOp::Clear(1.0),
                                        store: wgpu::StoreOp::Store,
                                    }),
                                    stencil_ops: None,
                                }
                            }),
                            timestamp_writes: None,
                            occlusion_query_set: None,
                            multiview_mask: None,
                        });
                        renderer.draw(&mut pass, &pipeline, &material, &mesh);
                    }
                    let row = padded_bytes_per_row(40, 4);
                    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                        label: None,
                        size: u64::from(row) * 30,
                        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    });
                    encoder.copy_texture_to_buffer(
                        color.as_image_copy(),
                        wgpu::TexelCopyBufferInfo {
                            buffer: &buffer,
                            layout: wgpu::TexelCopyBufferLayout {
                                offset: 0,
                                bytes_per_row: Some(row),
                                rows_per_image: None,
                            },
                        },
                        color.size(),
                    );
                    ctx.queue.submit([encoder.finish()]);
                    buffer
                })
                .expect("engine pass");
            buffer.map_async(wgpu::MapMode::Read, .., |r| r.expect("map"));
            ctx.wait_idle().expect("wait");
            let bytes = buffer.get_mapped_range(..).expect("mapped").to_vec();
            buffer.unmap();
            let drawn = bytes.chunks_exact(4).filter(|p| p[3] == 255).count();
            assert!(
                drawn > 100,
                "{kind:?} {depth_format:?}: {drawn} pixels drawn"
            );
        }
    }
}

#[test]
fn bad_sizes_are_typed_errors() {
    let ctx = ctx();
    let max = ctx.device.limits().max_texture_dimension_2d;
    for (w, h) in [(0, 0), (0, 16), (16, 0), (max + 1, 16)] {
        match HeadlessTarget::new(&ctx, w, h) {
            Err(GpuError::BadSize {
                width,
                height,
                max: m,
            }) => {
                assert_eq!((width, height, m), (w, h, max));
            }
            other => panic!("{w}x{h}: {other:?}"),
        }
    }
    let e = HeadlessTarget::new(&ctx, 0, 0).unwrap_err();
    assert!(e.to_string().contains("0x0"), "{e}");
}

#[test]
fn too_many_layers_is_a_typed_error() {
    assert_eq!(check_layers(32, 2048), Ok(()));
    assert_eq!(check_layers(2048, 2048), Ok(()));
    let e = check_layers(4096, 2048).unwrap_err();
    assert_eq!(
        e,
        GpuError::TooManyLayers {
            layers: 4096,
            limit: 2048
        }
    );
    assert!(
        e.to_string().contains("4096") && e.to_string().contains("2048"),
        "{e}"
    );
    assert!(matches!(check_layers(0, 2048), Err(GpuError::Invalid(_))));
}

#[test]
fn bad_meshes_are_typed_errors() {
    let ctx = ctx();
    let (vertices, indices) = quad();
    for (v, i) in [
        (&vertices[..0], &indices[..]),
        (&vertices[..], &indices[..0]),
        (&vertices[..], &indices[..4]),
        (&vertices[..3], &indices[..]),
    ] {
        assert!(matches!(
            MeshBuffers::new(&ctx.device, v, i),
            Err(GpuError::Invalid(_))
        ));
    }
}

#[test]
fn broken_shaders_and_pipelines_are_errors_not_panics() {
    let ctx = ctx();
    // A pipeline shader without `fs_pom_depth`: the module compiles, POM's pipeline that writes
    // frag_depth does not.
    let src = shaders::pipeline_wgsl().replace("fn fs_pom_depth(", "fn fs_pom_depth_renamed(");
    let mut renderer = ReliefRenderer::from_wgsl(&ctx.device, &src).expect("module");
    let key = ReliefPipelineKey::headless(MethodId::Pom);
    match renderer.pipeline(&ctx.device, key) {
        Err(GpuError::Wgpu(text)) => println!("missing entry point: {text}"),
        other => panic!("a pipeline without its entry point: {other:?}"),
    }
    // Still an error the second time (nothing cached), and POM's other entry point still works.
    assert!(renderer.pipeline(&ctx.device, key).is_err());
    renderer
        .pipeline(
            &ctx.device,
            ReliefPipelineKey {
                write_depth: false,
                ..key
            },
        )
        .expect("pipeline without frag_depth");
    // WGSL that does not compile.
    let bad = shaders::pipeline_wgsl().replace("f32(linear_steps)", "linear_steps");
    match ReliefRenderer::from_wgsl(&ctx.device, &bad) {
        Err(GpuError::Wgpu(text)) => println!("bad WGSL: {text}"),
        other => panic!("bad WGSL accepted: {other:?}"),
    }
    // frag_depth without a depth buffer.
    let mut renderer = ReliefRenderer::new(&ctx.device).expect("renderer");
    let key = ReliefPipelineKey {
        depth_format: None,
        ..ReliefPipelineKey::headless(MethodId::Relief)
    };
    assert!(matches!(
        renderer.pipeline(&ctx.device, key),
        Err(GpuError::Invalid(_))
    ));
}

#[test]
fn ray_record_targets_fit_the_default_limits() {
    // Colour (Rgba8UnormSrgb counts 8 bytes in WebGPU's table) + R32Uint 4 + Rgba32Float 16 +
    // R32Float 4 = 32 bytes per sample: exactly the default limit, so an engine's device with
    // default limits can run the ray-record pipelines too.
    let ctx = ctx();
    let (device, _queue) =
        pollster::block_on(ctx.adapter.request_device(&wgpu::DeviceDescriptor {
            required_limits: wgpu::Limits::default(),
            ..Default::default()
        }))
        .expect("device with default limits");
    assert_eq!(device.limits().max_color_attachment_bytes_per_sample, 32);
    let mut renderer = ReliefRenderer::new(&device).expect("renderer");
    for kind in MethodId::ALL {
        renderer
            .pipeline(&device, ReliefPipelineKey::headless(kind))
            .expect("ray-record pipeline under default limits");
    }
    // A 16-byte colour format does not fit: a typed error, not a panic.
    let key = ReliefPipelineKey {
        color_format: wgpu::TextureFormat::Rgba32Float,
        ..ReliefPipelineKey::headless(MethodId::Relief)
    };
    match renderer.pipeline(&device, key) {
        Err(GpuError::Wgpu(text)) => println!("Rgba32Float colour + ray record: {text}"),
        other => panic!("over the attachment budget: {other:?}"),
    }
}
