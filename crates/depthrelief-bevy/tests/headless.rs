//! Headless render through Bevy on the GPU (lavapipe in CI): a plane with the rocks at θ 60°
//! in the hit-record view, read back, and compared with the CPU reference of the same method
//! for the same rays.
//!
//! Tolerance: a pixel agrees when its hit lies within one height texel of the CPU's in u and in
//! v (wrapped). The rays are not bit-identical: the GPU's entry uv and view vector are
//! interpolated over the triangle and its tangent frame normalised in `f32`, where the CPU
//! computes them analytically for the pixel's centre; a ray that grazes a ridge then finds it
//! one linear step earlier or later, so a few pixels in a hundred may land elsewhere; ≥ 99 %
//! must agree. The hit record goes through an `Rgba16Float` main texture (11-bit mantissa:
//! 1/2048 of uv at worst, a quarter of a 512² texel), then into an `Rgba32Float` target.
//!
//! The same comparison is run against a perturbed reference (the CPU with 1.25 × the depth
//! scale) and must fail, so the test can tell a wrong render.
//!
//! With a depth prepass on the camera, the prepass depth at each pixel (read in the main pass
//! through the material's depth view) must lie within one texel's travel along the ray of the
//! CPU hit's depth, the same tolerance as the hits', on ≥ 99 % of the covered pixels; the flat
//! polygon's depth must not.
//!
//! Under a shadowed directional, spot or point light, the lit / shadowed verdict Bevy's
//! lighting reads at each pixel's hit (the material's shadow view) must agree with the CPU's
//! exact shadow test at the CPU hit (toward the light's position for spot and point lights) on
//! ≥ 95 % of the relief pixels; with shadow maps of the flat polygon it must not.
//!
//! Bevy's deferred renderer (the material's `OpaqueRendererMethod::Deferred`, a deferred
//! prepass on the camera) must give the forward frame, within 1 % in every channel, on ≥ 99 %
//! of the pixels; another method's deferred frame must not.
//!
//! Footprint-aware, each pixel's hit must agree with the CPU's trace at the pixel's level, and
//! its shading normal with the CPU's mean normal of the level the hit lies on (within a degree
//! on ≥ 99 % of the traced pixels); level 0's hits and normals must not.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use bevy::app::ScheduleRunnerPlugin;
use bevy::asset::RenderAssetUsages;
use bevy::camera::RenderTarget;
use bevy::core_pipeline::prepass::{DeferredPrepass, DepthPrepass};
use bevy::core_pipeline::tonemapping::{DebandDither, Tonemapping};
use bevy::material::OpaqueRendererMethod;
use bevy::mesh::VertexAttributeValues;
use bevy::prelude::*;
use bevy::render::render_resource::{TextureFormat, TextureUsages};
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured};
use bevy::window::ExitCondition;
use bevy::winit::WinitPlugin;
use depthrelief_bevy::bake_crate::baked::{MeanMips, MeanNormals, MinPyramid, SafeStarts};
use depthrelief_bevy::bake_crate::horizon::mean_normal;
use depthrelief_bevy::bake_crate::load::{self, Convention};
use depthrelief_bevy::bake_crate::lod::{footprint_texels, LodParams};
use depthrelief_bevy::bake_crate::methods::{Method, MethodId, Precomputed, Tracer};
use depthrelief_bevy::bake_crate::shadow::{light_slope, shadow_exact, SHADOW_TOLERANCE};
use depthrelief_bevy::bake_crate::{Bake, Directions, HeightField, ViewRay};
use depthrelief_bevy::{
    BakeCache, BakeRelief, DepthReliefExtension, DepthReliefMaterial, DepthReliefPlugin,
    PipelineReadiness, ReliefBaked, ReliefDisplay, ReliefTextures,
};

const SIZE: u32 = 256;
const DEPTH_SCALE: f32 = 0.1;
const ROCKS: &str = "gray_rocks_disp_512.png";
/// θ of the camera's axis from the plane's normal.
const THETA_DEG: f32 = 60.0;

/// What one render produced.
#[derive(Default)]
struct Captured {
    images: Vec<(usize, Image)>,
}

#[derive(Resource, Clone)]
struct Shared(Arc<Mutex<Captured>>);

/// The render target and the relief material.
#[derive(Resource)]
struct Handles {
    target: Handle<Image>,
    relief: Handle<DepthReliefMaterial>,
}

#[derive(Component)]
struct Plane;

/// One render: the method, depth write, and whether the prepasses and shadow passes hold the
/// flat polygon.
#[derive(Clone, Copy, Debug)]
struct Case {
    method: Method,
    depth_write: bool,
    flat_prepass: bool,
    /// Footprint-aware tracing.
    lod: Option<LodParams>,
}

impl Case {
    /// `id` at its defaults, without depth write, the relief in the prepasses.
    fn of(id: MethodId) -> Self {
        Self {
            method: id.default_method(),
            depth_write: false,
            flat_prepass: false,
            lod: None,
        }
    }
}

/// What one app renders: the cases in turn, in one display, with or without a depth prepass
/// on the camera, with or without a shadowed light.
#[derive(Resource, Clone)]
struct Run {
    cases: Vec<Case>,
    display: ReliefDisplay,
    prepass: bool,
    light: Option<ShadowLight>,
    /// Bevy's deferred renderer: the material's `OpaqueRendererMethod::Deferred` and a
    /// deferred prepass on the camera.
    deferred: bool,
}

/// Which of Bevy's lights casts the shadows.
#[derive(Clone, Copy, Debug, PartialEq)]
enum LightKind {
    /// A `DirectionalLight`, one cascade reaching `max_distance` from the camera.
    Directional,
    /// A `SpotLight` at `LIGHT_DISTANCE` along `toward`, aimed at the plane's centre.
    Spot,
    /// A `PointLight` at `LIGHT_DISTANCE` along `toward` (cube shadow maps).
    Point,
}

impl LightKind {
    fn name(self) -> &'static str {
        match self {
            LightKind::Directional => "directional",
            LightKind::Spot => "spot",
            LightKind::Point => "point",
        }
    }
}

/// A shadowed light over the plane: its kind, the unit world direction toward it from the
/// plane's centre, its shadow map's resolution (a cube face's for a point light) and Bevy's
/// biases (world units).
#[derive(Clone, Copy, Debug)]
struct ShadowLight {
    kind: LightKind,
    toward: Vec3,
    map_size: usize,
    depth_bias: f32,
    normal_bias: f32,
    max_distance: f32,
}

impl ShadowLight {
    /// The point and spot lights' position.
    fn position(&self) -> Vec3 {
        self.toward * LIGHT_DISTANCE
    }

    /// The unit world direction toward the light from `world`.
    fn toward_from(&self, world: Vec3) -> Vec3 {
        match self.kind {
            LightKind::Directional => self.toward,
            LightKind::Spot | LightKind::Point => (self.position() - world).normalize(),
        }
    }
}

/// The renders: every method of the registry the GPU draws itself that reads no cone map (the
/// test's bake carries none), and depthmap-exact once more with depth write (its own pipeline;
/// the hit record must not change).
fn cases() -> Vec<Case> {
    let mut cases: Vec<Case> = MethodId::gpu_methods()
        .into_iter()
        .filter(|m| m.info().reads.cones.is_none())
        .map(Case::of)
        .collect();
    cases.push(Case {
        depth_write: true,
        ..Case::of(MethodId::DepthMapExact)
    });
    cases
}

fn camera_transform() -> Transform {
    let t = THETA_DEG.to_radians();
    // Looking at the plane's centre from 1.6 units away, azimuth 30° around the normal.
    let az = 30f32.to_radians();
    let eye = Vec3::new(t.sin() * az.cos(), t.cos(), t.sin() * az.sin()) * 1.6;
    Transform::from_translation(eye).looking_at(Vec3::ZERO, Vec3::Y)
}

fn plane_mesh() -> Mesh {
    Plane3d::default()
        .mesh()
        .size(2.0, 2.0)
        .build()
        .with_generated_tangents()
        .expect("the plane has uvs and normals")
}

fn setup(
    mut commands: Commands,
    server: Res<AssetServer>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut images: ResMut<Assets<Image>>,
    mut materials: ResMut<Assets<DepthReliefMaterial>>,
    run: Res<Run>,
) {
    let mut target = Image::new_target_texture(SIZE, SIZE, TextureFormat::Rgba32Float, None);
    target.texture_descriptor.usage |= TextureUsages::COPY_SRC;
    target.asset_usage = RenderAssetUsages::default();
    let target = images.add(target);

    let mut extension = DepthReliefExtension::new(
        run.cases[0].method,
        DEPTH_SCALE,
        &ReliefTextures::placeholders(&mut images),
    );
    extension.display = run.display;
    let material = materials.add(DepthReliefMaterial {
        base: StandardMaterial {
            opaque_render_method: if run.deferred {
                OpaqueRendererMethod::Deferred
            } else {
                OpaqueRendererMethod::Forward
            },
            ..default()
        },
        extension,
    });
    commands.insert_resource(Handles {
        target: target.clone(),
        relief: material.clone(),
    });
    let mut bake = BakeRelief::new(server.load(ROCKS), DEPTH_SCALE);
    bake.cache = BakeCache::Off;
    commands.spawn((
        Mesh3d(meshes.add(plane_mesh())),
        MeshMaterial3d(material),
        bake,
        Plane,
    ));
    let mut camera = commands.spawn((
        Camera3d::default(),
        Camera {
            clear_color: ClearColorConfig::Custom(Color::NONE),
            ..default()
        },
        RenderTarget::Image(target.into()),
        bevy::camera::Hdr,
        Tonemapping::None,
        DebandDither::Disabled,
        Msaa::Off,
        camera_transform(),
    ));
    if run.prepass {
        camera.insert(DepthPrepass);
    }
    if run.deferred {
        camera.insert((DepthPrepass, DeferredPrepass));
    }
    if let Some(light) = run.light {
        camera.insert(bevy::light::ShadowFilteringMethod::Hardware2x2);
        // Spot lights' shadow maps share the directional lights' texture array and size.
        commands.insert_resource(bevy::light::DirectionalLightShadowMap {
            size: light.map_size,
        });
        commands.insert_resource(bevy::light::PointLightShadowMap {
            size: light.map_size,
        });
        let at = Transform::from_translation(light.position()).looking_at(Vec3::ZERO, Vec3::Y);
        match light.kind {
            LightKind::Directional => {
                commands.spawn((
                    DirectionalLight {
                        shadow_maps_enabled: true,
                        shadow_depth_bias: light.depth_bias,
                        shadow_normal_bias: light.normal_bias,
                        ..default()
                    },
                    bevy::light::CascadeShadowConfigBuilder {
                        num_cascades: 1,
                        minimum_distance: 0.1,
                        maximum_distance: light.max_distance,
                        first_cascade_far_bound: light.max_distance,
                        overlap_proportion: 0.0,
                    }
                    .build(),
                    Transform::default().looking_to(-light.toward, Vec3::Y),
                ));
            }
            LightKind::Spot => {
                commands.spawn((
                    SpotLight {
                        shadow_maps_enabled: true,
                        shadow_depth_bias: light.depth_bias,
                        shadow_normal_bias: light.normal_bias,
                        range: 4.0 * LIGHT_DISTANCE,
                        // The whole 2 × 2 plane inside the cone, seen from the light.
                        outer_angle: 0.75,
                        inner_angle: 0.6,
                        ..default()
                    },
                    at,
                ));
            }
            LightKind::Point => {
                commands.spawn((
                    PointLight {
                        shadow_maps_enabled: true,
                        shadow_depth_bias: light.depth_bias,
                        shadow_normal_bias: light.normal_bias,
                        range: 4.0 * LIGHT_DISTANCE,
                        ..default()
                    },
                    at,
                ));
            }
        }
    }
}

/// After the bake, for each method in turn: set it, wait until its pipeline is compiled
/// ([`PipelineReadiness`]: Bevy skips a mesh whose pipeline is still compiling, seconds on
/// lavapipe), then capture every few frames until a capture shows the plane.
fn drive(
    mut commands: Commands,
    baked: Query<(), (With<Plane>, With<ReliefBaked>)>,
    (handles, shared, readiness, run): (
        Res<Handles>,
        Res<Shared>,
        Res<PipelineReadiness>,
        Res<Run>,
    ),
    mut materials: ResMut<Assets<DepthReliefMaterial>>,
    mut state: Local<Option<(usize, u32)>>,
    mut exit: MessageWriter<AppExit>,
) {
    if baked.is_empty() {
        return;
    }
    let current = shared.0.lock().unwrap().images.len();
    if current >= run.cases.len() {
        exit.write(AppExit::Success);
        return;
    }
    let (k, frames) = state.get_or_insert((usize::MAX, 0));
    if *k != current {
        *k = current;
        *frames = 0;
        if let Some(mut m) = materials.get_mut(&handles.relief) {
            let case = run.cases[current];
            m.extension.method = case.method;
            m.extension.depth_write = case.depth_write;
            m.extension.flat_prepass = case.flat_prepass;
            m.extension.lod = case.lod;
        }
        return;
    }
    *frames += 1;
    if *frames >= 3 && *frames % 4 == 0 && readiness.ready() {
        let shared = shared.0.clone();
        let k = *k;
        commands
            .spawn(Screenshot::image(handles.target.clone()))
            .observe(move |ev: On<ScreenshotCaptured>| {
                let mut c = shared.lock().unwrap();
                if c.images.len() == k && coverage(&ev.image) > 0 {
                    c.images.push((k, ev.image.clone()));
                }
            });
    }
}

/// Pixels of an `Rgba32Float` capture that the relief covers (alpha 1; the clear colour has 0).
fn coverage(image: &Image) -> usize {
    image.data.as_ref().map_or(0, |d| {
        d.chunks_exact(16)
            .filter(|px| f32::from_le_bytes(px[12..16].try_into().unwrap()) > 0.5)
            .count()
    })
}

fn timeout(time: Res<Time<Real>>, mut exit: MessageWriter<AppExit>) {
    if time.elapsed() > Duration::from_secs(600) {
        eprintln!("headless render: no capture after 600 s");
        exit.write(AppExit::error());
    }
}

/// The Bevy app: renders each case of `run` once into the target and returns the captures.
fn render(run: Run) -> Vec<(usize, Image)> {
    let shared = Shared(Arc::new(Mutex::new(Captured::default())));
    let mut app = App::new();
    app.add_plugins(
        DefaultPlugins
            .set(AssetPlugin {
                file_path: "../../assets".into(),
                ..default()
            })
            .set(WindowPlugin {
                primary_window: None,
                exit_condition: ExitCondition::DontExit,
                ..default()
            })
            .disable::<WinitPlugin>(),
    )
    .add_plugins(ScheduleRunnerPlugin::run_loop(Duration::from_millis(1)))
    .add_plugins(DepthReliefPlugin)
    .insert_resource(shared.clone())
    .insert_resource(run)
    .add_systems(Startup, setup)
    .add_systems(Update, (drive, timeout));
    let exit = app.run();
    assert!(exit.is_success(), "the headless app failed: {exit:?}");
    let mut images = std::mem::take(&mut shared.0.lock().unwrap().images);
    images.sort_by_key(|(k, _)| *k);
    images
}

/// The plane's uv as an affine function of world (x, z), and its tangent frame, read off the
/// mesh Bevy draws.
struct PlaneFrame {
    origin: Vec2,
    du: Vec2,
    dv: Vec2,
    t: Vec3,
    b: Vec3,
    n: Vec3,
}

fn plane_frame() -> PlaneFrame {
    let mesh = plane_mesh();
    let Some(VertexAttributeValues::Float32x3(p)) = mesh.attribute(Mesh::ATTRIBUTE_POSITION) else {
        panic!("positions")
    };
    let Some(VertexAttributeValues::Float32x2(uv)) = mesh.attribute(Mesh::ATTRIBUTE_UV_0) else {
        panic!("uvs")
    };
    let Some(VertexAttributeValues::Float32x3(nrm)) = mesh.attribute(Mesh::ATTRIBUTE_NORMAL) else {
        panic!("normals")
    };
    let Some(VertexAttributeValues::Float32x4(tan)) = mesh.attribute(Mesh::ATTRIBUTE_TANGENT)
    else {
        panic!("tangents")
    };
    // uv = origin + du * x + dv * z, solved from three corners.
    let q = |i: usize| Vec2::new(p[i][0], p[i][2]);
    let (a, b, c) = (0usize, 1usize, 2usize);
    let m = Mat2::from_cols(q(b) - q(a), q(c) - q(a));
    let uva = Vec2::from(uv[a]);
    let duv = Mat2::from_cols(Vec2::from(uv[b]) - uva, Vec2::from(uv[c]) - uva);
    // uv - uva = duv * m^-1 * (xz - xz_a)
    let j = duv * m.inverse();
    // The frame from the geometry, not from a sign convention: T and B are the world
    // directions in which u and v grow (the columns of d(xz)/d(uv)).
    let n = Vec3::from(nrm[0]).normalize();
    let dxz = j.inverse();
    let t = Vec3::new(dxz.col(0).x, 0.0, dxz.col(0).y).normalize();
    let b = Vec3::new(dxz.col(1).x, 0.0, dxz.col(1).y).normalize();
    // Bevy's tangent agrees with the geometry's T, and its `w · N × T` is B's opposite (the
    // convention the material relies on).
    let t0 = Vec3::new(tan[0][0], tan[0][1], tan[0][2]);
    assert!(
        t0.normalize().dot(t) > 0.9999,
        "the mesh's tangent is not along +u"
    );
    assert!(
        (tan[0][3] * n.cross(t)).dot(b) < -0.9999,
        "Bevy's bitangent sign no longer points along -v"
    );
    PlaneFrame {
        origin: uva - j * q(a),
        du: j.col(0),
        dv: j.col(1),
        t,
        b,
        n,
    }
}

/// The uv where the camera ray through the centre of pixel (x, y) meets the plane's plane (the
/// mesh's own or its extension: the quad's neighbour of an edge pixel may miss the mesh).
fn pixel_uv(x: u32, y: u32, frame: &PlaneFrame) -> Vec2 {
    let cam = camera_transform();
    let dir = pixel_dir(x, y);
    let p = cam.translation + dir * (-cam.translation.y / dir.y);
    frame.origin + frame.du * p.x + frame.dv * p.z
}

/// The footprint in texels of pixel (x, y) as the shader's `dpdxFine` and `dpdyFine` of the uv
/// give it: the differences across the pixel's 2 × 2 quad, in its row and in its column.
fn pixel_footprint(x: u32, y: u32, frame: &PlaneFrame, field: &HeightField) -> f32 {
    let (x0, y0) = (x & !1, y & !1);
    let dx = pixel_uv(x0 + 1, y, frame) - pixel_uv(x0, y, frame);
    let dy = pixel_uv(x, y0 + 1, frame) - pixel_uv(x, y0, frame);
    let g = |v: Vec2| depthrelief_bevy::bake_crate::glam::Vec2::new(v.x, v.y);
    footprint_texels(g(dx), g(dy), field.width(), field.height())
}

/// The CPU ray of pixel (x, y): the camera ray through the pixel's centre meeting the plane.
fn pixel_ray(x: u32, y: u32, frame: &PlaneFrame, depth_scale: f32) -> Option<ViewRay> {
    let cam = camera_transform();
    let dir = pixel_dir(x, y);
    if dir.y >= 0.0 {
        return None;
    }
    let s = -cam.translation.y / dir.y;
    let p = cam.translation + dir * s;
    let xz = Vec2::new(p.x, p.z);
    let uv = frame.origin + frame.du * xz.x + frame.dv * xz.y;
    let v = Vec3::new(dir.dot(frame.t), dir.dot(frame.b), dir.dot(frame.n));
    let v = v.normalize();
    // depthrelief-bake's glam (Bevy's may be another version).
    ViewRay::try_from_tangent(
        depthrelief_bevy::bake_crate::glam::Vec2::new(uv.x, uv.y),
        depthrelief_bevy::bake_crate::glam::Vec3::new(v.x, v.y, v.z),
        depth_scale,
    )
}

/// `f` with the CPU tracer of `method` over `field` at `depth_scale`, its baked data built as
/// the plugin bakes it.
fn with_tracer<R>(
    field: &HeightField,
    method: Method,
    depth_scale: f32,
    f: impl FnOnce(&Tracer<'_>) -> R,
) -> R {
    let maps = method
        .needs_depth_maps()
        .then(|| Bake::new(depth_scale).build(field).expect("bake"));
    let pyramid = method.needs_pyramid().then(|| MinPyramid::build(field));
    let starts = method.needs_safe_starts().then(|| {
        SafeStarts::build(
            field,
            depth_scale,
            Directions::default(),
            32,
            depthrelief_bevy::bake_crate::BitDepth::Eight,
        )
        .expect("safe starts")
    });
    let mips = MeanMips::build(field);
    let data = Precomputed {
        maps: maps.as_ref(),
        pyramid: pyramid.as_ref(),
        starts: starts.as_ref(),
        cones: None,
        mips: Some(&mips),
    };
    let tracer = Tracer::with_precomputed(field, depth_scale, method, data).expect("tracer");
    f(&tracer)
}

/// Pixel (x, y) of an `Rgba32Float` capture.
fn pixel(data: &[u8], x: u32, y: u32) -> [f32; 4] {
    let o = ((y * SIZE + x) * 16) as usize;
    std::array::from_fn(|c| f32::from_le_bytes(data[o + 4 * c..o + 4 * c + 4].try_into().unwrap()))
}

/// The unit world direction of the camera ray through the centre of pixel (x, y).
fn pixel_dir(x: u32, y: u32) -> Vec3 {
    let cam = camera_transform();
    let h = (PerspectiveProjection::default().fov * 0.5).tan();
    let ndc = Vec2::new(
        (x as f32 + 0.5) / SIZE as f32 * 2.0 - 1.0,
        1.0 - (y as f32 + 0.5) / SIZE as f32 * 2.0,
    );
    cam.rotation * Vec3::new(ndc.x * h, ndc.y * h, -1.0).normalize()
}

/// The covered pixels of a capture whose camera ray meets the plane: `(x, y, the pixel, its
/// CPU ray at depth_scale)`.
fn relief_pixels<'a>(
    image: &'a Image,
    frame: &'a PlaneFrame,
    depth_scale: f32,
) -> impl Iterator<Item = (u32, u32, [f32; 4], ViewRay)> + 'a {
    let data = image.data.as_ref().expect("captured data");
    (0..SIZE)
        .flat_map(|y| (0..SIZE).map(move |x| (x, y)))
        .filter_map(move |(x, y)| {
            let px = pixel(data, x, y);
            if px[3] < 0.5 {
                return None;
            }
            pixel_ray(x, y, frame, depth_scale).map(|ray| (x, y, px, ray))
        })
}

/// Whether the hit record's uv `(px[0], px[1])` (the fraction of the hit's uv) lies within one
/// texel of `uv` in u and in v, wrapped.
fn within_texel(
    px: [f32; 4],
    uv: depthrelief_bevy::bake_crate::glam::Vec2,
    field: &HeightField,
) -> bool {
    let wrap = |a: f32, b: f32| {
        let d = (a - b).rem_euclid(1.0);
        d.min(1.0 - d)
    };
    wrap(px[0], uv.x) * field.width() as f32 <= 1.0
        && wrap(px[1], uv.y) * field.height() as f32 <= 1.0
}

/// Share of covered pixels whose GPU hit is within one texel of the CPU's, and the count.
fn agreement(image: &Image, field: &HeightField, method: Method, depth_scale: f32) -> (f64, usize) {
    with_tracer(field, method, depth_scale, |tracer| {
        let frame = plane_frame();
        let (mut covered, mut good) = (0usize, 0usize);
        for (_, _, px, ray) in relief_pixels(image, &frame, depth_scale) {
            covered += 1;
            let hit = tracer.trace(&ray);
            let uv = ray.uv_at(hit.hit_d);
            if within_texel(px, uv, field) {
                good += 1;
            }
        }
        (good as f64 / covered.max(1) as f64, covered)
    })
}

/// The rocks height field the plane's material bakes, as the CPU reads it.
fn rocks() -> HeightField {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../assets")
        .join(ROCKS);
    load::load(&path, Convention::Height).expect("rocks")
}

/// Fails with what to install when the machine has no Vulkan driver at all (Bevy's own panic
/// says only that no GPU was found).
fn require_vulkan() {
    let icd = ["/usr/share/vulkan/icd.d", "/etc/vulkan/icd.d"]
        .iter()
        .filter_map(|d| std::fs::read_dir(d).ok())
        .flatten()
        .count();
    assert!(
        icd > 0 || std::env::var_os("VK_ICD_FILENAMES").is_some(),
        "no Vulkan driver: install lavapipe with `sudo apt-get install -y mesa-vulkan-drivers` \
         (scripts/test.sh does it when run as root)"
    );
}

#[test]
fn bevy_render_agrees_with_the_cpu_reference() {
    require_vulkan();
    let images = render(Run {
        cases: cases(),
        display: ReliefDisplay::Hit,
        prepass: false,
        light: None,
        deferred: false,
    });
    assert_eq!(
        images.len(),
        cases().len(),
        "expected one capture per method"
    );
    let field = rocks();
    for (k, image) in &images {
        assert_eq!(image.texture_descriptor.format, TextureFormat::Rgba32Float);
        let Case {
            method,
            depth_write,
            ..
        } = cases()[*k];
        let (share, covered) = agreement(image, &field, method, DEPTH_SCALE);
        let (perturbed, _) = agreement(image, &field, method, DEPTH_SCALE * 1.25);
        // Accuracy, reported: the same comparison against the exact intersector.
        let (exact, _) = agreement(image, &field, Method::Exact, DEPTH_SCALE);
        println!(
            "{}{}: {covered} covered pixels, {:.3} % within one texel of the CPU; against 1.25 x the depth scale {:.3} %; within one texel of the exact hit {:.3} %",
            method.name(),
            if depth_write { " (depth write)" } else { "" },
            share * 100.0,
            perturbed * 100.0,
            exact * 100.0
        );
        assert!(
            covered > (SIZE * SIZE / 4) as usize,
            "the plane covers too little"
        );
        assert!(
            share >= 0.99,
            "{}: only {:.3} % agree",
            method.name(),
            share * 100.0
        );
        assert!(
            perturbed < 0.99,
            "{}: a perturbed reference still agrees ({:.3} %): the test cannot fail",
            method.name(),
            perturbed * 100.0
        );
    }
}

/// The camera's reverse-Z NDC depth of world point `p` (Bevy's default perspective: infinite
/// far plane, `ndc = near / distance along the view axis`).
fn ndc_depth(p: Vec3) -> f32 {
    let cam = camera_transform();
    let near = PerspectiveProjection::default().near;
    near / (p - cam.translation).dot(cam.forward().as_vec3())
}

/// Share of the covered pixels whose prepass depth (the red channel of the depth view) lies
/// within one texel's travel along the ray of the CPU hit's depth, and the count. With
/// `polygon`, the CPU "hit" is the polygon's point instead (what a prepass without relief
/// holds): the check must then fail.
fn prepass_agreement(
    image: &Image,
    field: &HeightField,
    method: Method,
    polygon: bool,
) -> (f64, usize) {
    with_tracer(field, method, DEPTH_SCALE, |tracer| {
        let frame = plane_frame();
        let cam = camera_transform();
        // World units per uv unit of the plane, and a texel's width in world units.
        let world_per_uv = 1.0 / frame.du.length();
        let texel = world_per_uv / field.width() as f32;
        let (mut covered, mut good) = (0usize, 0usize);
        for (x, y, px, ray) in relief_pixels(image, &frame, DEPTH_SCALE) {
            covered += 1;
            let d = if polygon {
                0.0
            } else {
                tracer.trace(&ray).hit_d
            };
            // The pixel's world ray, its point on the plane, and the hit below it: the travel
            // along the unit ray is d · scale · (world per uv) / |v_z|.
            let dir = pixel_dir(x, y);
            let on_plane = cam.translation + dir * (-cam.translation.y / dir.y);
            let vz = dir.dot(frame.n).abs().max(1e-4);
            let travel = d * DEPTH_SCALE * world_per_uv / vz;
            // One texel of horizontal travel along the ray, in NDC around the hit.
            let horizontal = (1.0 - vz * vz).sqrt().max(1e-4);
            let slack = texel / horizontal;
            let near_ndc = ndc_depth(on_plane + dir * (travel - slack));
            let far_ndc = ndc_depth(on_plane + dir * (travel + slack));
            if px[0] <= near_ndc && px[0] >= far_ndc {
                good += 1;
            }
        }
        (good as f64 / covered.max(1) as f64, covered)
    })
}

/// With a depth prepass on the camera, the prepass holds the relief's hit depth: read back
/// through the material's depth view (the prepass texture at each pixel), it agrees with the
/// CPU reference's hit, and not with the flat polygon's depth.
#[test]
fn the_depth_prepass_holds_the_relief_hit() {
    require_vulkan();
    let methods = [
        MethodId::Relief,
        MethodId::DepthMap,
        MethodId::DepthMapExact,
    ];
    let images = render(Run {
        cases: methods.iter().copied().map(Case::of).collect(),
        display: ReliefDisplay::PrepassDepth,
        prepass: true,
        light: None,
        deferred: false,
    });
    assert_eq!(
        images.len(),
        methods.len(),
        "expected one capture per method"
    );
    let field = rocks();
    for (k, image) in &images {
        let method = methods[*k].default_method();
        let (share, covered) = prepass_agreement(image, &field, method, false);
        let (flat, _) = prepass_agreement(image, &field, method, true);
        println!(
            "{}: {covered} covered pixels, prepass depth within a texel of the CPU hit on {:.3} %; of the flat polygon on {:.3} %",
            method.name(),
            share * 100.0,
            flat * 100.0
        );
        assert!(
            covered > (SIZE * SIZE / 4) as usize,
            "the plane covers too little"
        );
        assert!(
            share >= 0.99,
            "{}: only {:.3} % agree",
            method.name(),
            share * 100.0
        );
        assert!(
            flat < 0.99,
            "{}: the flat polygon's depth agrees too ({:.3} %): the test cannot fail",
            method.name(),
            flat * 100.0
        );
    }
}

/// The light's θ from the plane's normal and its azimuth (world, from `+x` toward `+z`).
const LIGHT_THETA_DEG: f32 = 60.0;
const LIGHT_AZIMUTH_DEG: f32 = 200.0;
/// The directional shadow map's resolution.
const SHADOW_MAP_SIZE: usize = 4096;

/// The unit world direction toward the light.
fn light_toward() -> Vec3 {
    let (t, az) = (LIGHT_THETA_DEG.to_radians(), LIGHT_AZIMUTH_DEG.to_radians());
    Vec3::new(t.sin() * az.cos(), t.cos(), t.sin() * az.sin())
}

/// The point and spot lights' distance from the plane's centre.
const LIGHT_DISTANCE: f32 = 3.0;

/// A light of the shadow test. Its depth bias is the CPU verdict's tolerance
/// (`SHADOW_TOLERANCE` of the relief's depth) as a distance along the light ray in world units
/// (at the plane's centre for the point and spot lights, whose rays fan out), so both call the
/// same points lit; no normal bias (the shadow map's texel at the plane, under a height texel,
/// is below the trace's own resolution).
fn shadow_light(kind: LightKind) -> ShadowLight {
    let frame = plane_frame();
    let world_per_uv = 1.0 / frame.du.length();
    let toward = light_toward();
    ShadowLight {
        kind,
        toward,
        map_size: SHADOW_MAP_SIZE,
        depth_bias: SHADOW_TOLERANCE * DEPTH_SCALE * world_per_uv / toward.dot(frame.n),
        normal_bias: 0.0,
        max_distance: 3.0,
    }
}

/// What the shadow comparison found.
struct ShadowAgreement {
    /// Share of the compared pixels whose verdicts agree.
    share: f64,
    /// Relief pixels compared.
    compared: usize,
    /// Relief pixels left out: their light ray meets the polygon's plane beyond the mesh,
    /// where the CPU's height field goes on (it tiles) and the mesh casts nothing.
    beyond_mesh: usize,
    /// Share of the compared pixels the CPU calls lit.
    cpu_lit: f64,
}

/// The shadow view's verdict (red > 0.5: lit) against the CPU's exact shadow test at the CPU
/// hit of `method` for the same pixel's ray.
fn shadow_agreement(
    image: &Image,
    field: &HeightField,
    method: Method,
    light: &ShadowLight,
) -> ShadowAgreement {
    with_tracer(field, method, DEPTH_SCALE, |tracer| {
        let frame = plane_frame();
        let cam = camera_transform();
        let world_per_uv = 1.0 / frame.du.length();
        let (mut compared, mut good, mut beyond_mesh, mut lit_count) = (0usize, 0, 0, 0);
        for (x, y, px, ray) in relief_pixels(image, &frame, DEPTH_SCALE) {
            let hit = tracer.trace(&ray);
            // The hit in world space, and where its light ray meets the polygon's plane.
            let dir = pixel_dir(x, y);
            let on_plane = cam.translation + dir * (-cam.translation.y / dir.y);
            let travel = hit.hit_d * DEPTH_SCALE * world_per_uv / dir.dot(frame.n).abs();
            let world = on_plane + dir * travel;
            let toward = light.toward_from(world);
            let light_t = depthrelief_bevy::bake_crate::glam::Vec3::new(
                toward.dot(frame.t),
                toward.dot(frame.b),
                toward.dot(frame.n),
            );
            let slope = light_slope(light_t, DEPTH_SCALE).expect("the light is above the plane");
            let entry = world + toward * (-world.y / toward.y);
            let edge = 1.0 - world_per_uv / field.width() as f32;
            if entry.x.abs() > edge || entry.z.abs() > edge {
                beyond_mesh += 1;
                continue;
            }
            compared += 1;
            let lit = shadow_exact(
                field,
                ray.uv_at(hit.hit_d),
                hit.hit_d,
                slope,
                SHADOW_TOLERANCE,
            )
            .lit;
            lit_count += usize::from(lit);
            if lit == (px[0] > 0.5) {
                good += 1;
            }
        }
        ShadowAgreement {
            share: good as f64 / compared.max(1) as f64,
            compared,
            beyond_mesh,
            cpu_lit: lit_count as f64 / compared.max(1) as f64,
        }
    })
}

/// Renders `methods` and depthmap-exact with the flat polygon in the shadow maps under a
/// shadowed light of `kind`, and checks each capture's verdicts against the CPU's exact shadow
/// test: ≥ 95 % agree for the relief, < 95 % for the flat polygon.
fn check_shadows(kind: LightKind, methods: &[MethodId]) {
    require_vulkan();
    let mut cases: Vec<Case> = methods.iter().copied().map(Case::of).collect();
    cases.push(Case {
        flat_prepass: true,
        ..Case::of(MethodId::DepthMapExact)
    });
    let light = shadow_light(kind);
    let images = render(Run {
        cases: cases.clone(),
        display: ReliefDisplay::Shadow,
        prepass: false,
        light: Some(light),
        deferred: false,
    });
    assert_eq!(images.len(), cases.len(), "expected one capture per case");
    let field = rocks();
    for (k, image) in &images {
        let case = cases[*k];
        let a = shadow_agreement(image, &field, case.method, &light);
        println!(
            "{}{}: {} light θ {LIGHT_THETA_DEG}° azimuth {LIGHT_AZIMUTH_DEG}°{}, shadow map {SHADOW_MAP_SIZE}², depth bias {:.4}: verdict agrees with the CPU's exact shadow test on {:.3} % of {} relief pixels (CPU lit {:.2} %; {} left out, their light ray enters beyond the mesh)",
            case.method.name(),
            if case.flat_prepass { " (flat polygon in the shadow map)" } else { "" },
            kind.name(),
            if kind == LightKind::Directional { String::new() } else { format!(" at {LIGHT_DISTANCE} units") },
            light.depth_bias,
            a.share * 100.0,
            a.compared,
            a.cpu_lit * 100.0,
            a.beyond_mesh
        );
        assert!(
            a.compared > (SIZE * SIZE / 4) as usize,
            "too few relief pixels compared"
        );
        if case.flat_prepass {
            assert!(
                a.share < 0.95,
                "{} light: the flat polygon's shadow maps agree too ({:.3} %): the test cannot fail",
                kind.name(),
                a.share * 100.0
            );
        } else {
            assert!(
                a.share >= 0.95,
                "{} light, {}: the shadow verdict agrees on only {:.3} %",
                kind.name(),
                case.method.name(),
                a.share * 100.0
            );
        }
    }
}

/// Under a shadowed directional light, the shadow maps hold the relief as the light sees it
/// and the main pass reads them at the hit: Bevy's verdict at each hit agrees with the CPU's
/// exact shadow test, and the shadow maps of the flat polygon do not.
#[test]
fn the_shadow_maps_hold_the_relief() {
    check_shadows(
        LightKind::Directional,
        &[
            MethodId::Relief,
            MethodId::DepthMap,
            MethodId::DepthMapExact,
        ],
    );
}

/// The same under a spot light (its perspective shadow view traces from the light's
/// position) and a point light (six cube faces).
#[test]
fn the_spot_and_point_shadow_maps_hold_the_relief() {
    check_shadows(LightKind::Spot, &[MethodId::DepthMapExact]);
    check_shadows(LightKind::Point, &[MethodId::DepthMapExact]);
}

/// What the footprint-aware comparison found.
struct LodAgreement {
    /// Share of the covered pixels that agree.
    share: f64,
    covered: usize,
    mean_level: f64,
    /// Share of the covered pixels faded out (nothing traced).
    faded: f64,
    /// Mean fetches per covered pixel of the CPU twin's trace compared against.
    fetches: f64,
}

/// Share of covered pixels whose footprint-aware GPU hit is within one texel of the CPU's at
/// the pixel's level (`Tracer::trace_at_level` at `LodParams::lod` of the pixel's footprint,
/// the hit's depth scaled by `1 - fade`), or of the CPU's level-0 hit with `level0`.
fn lod_agreement(
    image: &Image,
    field: &HeightField,
    method: Method,
    lod: LodParams,
    level0: bool,
) -> LodAgreement {
    with_tracer(field, method, DEPTH_SCALE, |tracer| {
        let frame = plane_frame();
        let (mut covered, mut good, mut level_sum, mut faded) = (0usize, 0usize, 0.0f64, 0usize);
        let mut fetches = 0u64;
        for (x, y, px, ray) in relief_pixels(image, &frame, DEPTH_SCALE) {
            covered += 1;
            let l = lod.lod(pixel_footprint(x, y, &frame, field));
            level_sum += f64::from(l.level);
            faded += usize::from(l.fade >= 1.0);
            let d = if level0 || l.fade < 1.0 {
                let t = if level0 {
                    tracer.trace(&ray)
                } else {
                    tracer.trace_at_level(&ray, l.level).expect("mips")
                };
                fetches += u64::from(t.height_fetches + t.depthmap_fetches);
                t.hit_d * if level0 { 1.0 } else { 1.0 - l.fade }
            } else {
                0.0
            };
            let uv = ray.uv_at(d);
            if within_texel(px, uv, field) {
                good += 1;
            }
        }
        let n = covered.max(1) as f64;
        LodAgreement {
            share: good as f64 / n,
            covered,
            mean_level: level_sum / n,
            faded: faded as f64 / n,
            fetches: fetches as f64 / n,
        }
    })
}

/// Footprint-aware tracing (`DepthReliefExtension::lod`) traces each pixel at the level of its
/// footprint and fades into the polygon beyond `fade_start`: the GPU's hits agree with the
/// CPU's `trace_at_level` at each pixel's level on ≥ 99 % of the pixels, for a searching
/// method at the default fade and a late one, for the depth maps and for depthmap-exact (level
/// 0 exactly); the same frames against the CPU at level 0 must not agree (the searching
/// methods' control).
#[test]
fn footprint_aware_tracing_matches_the_cpu_at_each_pixels_level() {
    require_vulkan();
    let early = LodParams {
        bias: 0.0,
        fade_start: 1.0,
        fade_width: 1.0,
    };
    let late = LodParams {
        fade_start: 3.0,
        ..early
    };
    let cases: Vec<Case> = [
        (MethodId::Relief, late),
        (MethodId::Relief, early),
        (MethodId::DepthMap, late),
        (MethodId::DepthMapExact, late),
    ]
    .into_iter()
    .map(|(id, lod)| Case {
        lod: Some(lod),
        ..Case::of(id)
    })
    .collect();
    let images = render(Run {
        cases: cases.clone(),
        display: ReliefDisplay::Hit,
        prepass: false,
        light: None,
        deferred: false,
    });
    assert_eq!(images.len(), cases.len(), "expected one capture per case");
    let field = rocks();
    for (k, image) in &images {
        let case = cases[*k];
        let lod = case.lod.expect("a footprint-aware case");
        let a = lod_agreement(image, &field, case.method, lod, false);
        let a0 = lod_agreement(image, &field, case.method, lod, true);
        let (share, share0) = (a.share, a0.share);
        println!(
            "{} footprint-aware (fade from level {} over {}): hit within a texel of the CPU's at the pixel's level on {:.3} % of {} pixels (mean level {:.2}, {:.1} % faded out; {:.2} fetches per pixel against {:.2} at level 0); against the CPU at level 0: {:.3} %",
            case.method.name(),
            lod.fade_start,
            lod.fade_width,
            share * 100.0,
            a.covered,
            a.mean_level,
            a.faded * 100.0,
            a.fetches,
            a0.fetches,
            share0 * 100.0
        );
        assert!(a.covered > (SIZE * SIZE / 4) as usize, "too few pixels");
        assert!(
            share >= 0.99,
            "{}: the footprint-aware hit agrees with the CPU on only {:.3} %",
            case.method.name(),
            share * 100.0
        );
        if !case.method.info().exact {
            assert!(
                share0 < 0.99,
                "{}: the CPU at level 0 agrees too ({:.3} %): the test cannot fail",
                case.method.name(),
                share0 * 100.0
            );
        }
    }
}

/// Largest angle between the GPU's and the CPU's shading normal at which they agree. The GPU
/// reads the mean normals through its trilinear filter (lavapipe weighs with 8 fractional
/// bits) from `f16` texels (11-bit mantissa), and its hit lies within a float rounding of the
/// CPU's: a degree holds those, where a level off (level 0's normal against level 1's mean)
/// is tens of degrees on the rocks.
const NORMAL_TOLERANCE_DEG: f32 = 1.0;

/// Share of the traced pixels (not faded out) whose GPU shading normal (`ReliefDisplay::Normal`)
/// lies within [`NORMAL_TOLERANCE_DEG`] of the CPU's at the CPU's hit: the mean normal of the
/// level the hit lies on (`horizon::mean_normal` at the pixel's level for the methods that trace
/// levels, level 0 for the exact ones), or level 0's normal with `level0`; and the count.
fn normal_agreement(
    image: &Image,
    field: &HeightField,
    method: Method,
    lod: LodParams,
    level0: bool,
) -> (f64, usize) {
    let normals = MeanNormals::build(field, DEPTH_SCALE);
    let cos_tol = NORMAL_TOLERANCE_DEG.to_radians().cos();
    with_tracer(field, method, DEPTH_SCALE, |tracer| {
        let frame = plane_frame();
        let (mut traced, mut good) = (0usize, 0usize);
        for (x, y, px, ray) in relief_pixels(image, &frame, DEPTH_SCALE) {
            let l = lod.lod(pixel_footprint(x, y, &frame, field));
            if l.fade >= 1.0 {
                continue;
            }
            traced += 1;
            let t = tracer.trace_at_level(&ray, l.level).expect("mips");
            let uv = ray.uv_at(t.hit_d * (1.0 - l.fade));
            let level = if tracer.traces_levels() && !level0 {
                l.level
            } else {
                0.0
            };
            let cpu = mean_normal(field, &normals, level, uv, DEPTH_SCALE).normalize();
            let gpu = depthrelief_bevy::bake_crate::glam::Vec3::new(px[0], px[1], px[2]);
            if gpu.normalize_or_zero().dot(cpu) >= cos_tol {
                good += 1;
            }
        }
        (good as f64 / traced.max(1) as f64, traced)
    })
}

/// Footprint-aware, the relief shades with the mean normal of the level its hit lies on: the
/// GPU's normal agrees with the CPU's on ≥ 99 % of the traced pixels, for relief (which traces
/// the pixel's level) and depthmap-exact (level 0, exactly); relief's against level 0's normal
/// must not agree.
#[test]
fn footprint_aware_shading_uses_the_mean_normal_of_the_traced_level() {
    require_vulkan();
    let lod = LodParams {
        bias: 0.0,
        fade_start: 2.0,
        fade_width: 1.0,
    };
    let cases: Vec<Case> = [MethodId::Relief, MethodId::DepthMapExact]
        .into_iter()
        .map(|id| Case {
            lod: Some(lod),
            ..Case::of(id)
        })
        .collect();
    let images = render(Run {
        cases: cases.clone(),
        display: ReliefDisplay::Normal,
        prepass: false,
        light: None,
        deferred: false,
    });
    assert_eq!(images.len(), cases.len(), "expected one capture per case");
    let field = rocks();
    for (k, image) in &images {
        let case = cases[*k];
        let (share, traced) = normal_agreement(image, &field, case.method, lod, false);
        let (share0, _) = normal_agreement(image, &field, case.method, lod, true);
        println!(
            "{} footprint-aware: shading normal within {NORMAL_TOLERANCE_DEG}° of the CPU's on {:.3} % of {traced} traced pixels; of level 0's normal on {:.3} %",
            case.method.name(),
            share * 100.0,
            share0 * 100.0
        );
        assert!(traced > (SIZE * SIZE / 4) as usize, "too few pixels");
        assert!(
            share >= 0.99,
            "{}: the shading normal agrees with the CPU's on only {:.3} %",
            case.method.name(),
            share * 100.0
        );
        if !case.method.info().exact {
            assert!(
                share0 < 0.9,
                "{}: level 0's normal agrees too ({:.3} %): the test cannot fail",
                case.method.name(),
                share0 * 100.0
            );
        }
    }
}

/// Per-channel tolerance of the deferred frame against the forward one, relative to the
/// forward value (at least 1/256 absolute). The G-buffer stores the base colour in 8 bits and
/// the normal octahedrally in 2 × 16 bits, and the deferred lighting pass reconstructs the
/// position from the depth buffer: the lit colour then differs by a few parts in a thousand
/// (under 0.5 % on 99.3 % of the pixels of this scene, under 2 % on all).
const DEFERRED_TOLERANCE: f32 = 0.01;

/// Share of the pixels covered in either frame on which the deferred frame's colour is within
/// [`DEFERRED_TOLERANCE`] of the forward frame's in every channel, and the count.
fn frame_agreement(forward: &Image, deferred: &Image) -> (f64, usize) {
    let (a, b) = (
        forward.data.as_ref().expect("captured data"),
        deferred.data.as_ref().expect("captured data"),
    );
    let (mut covered, mut good) = (0usize, 0usize);
    for y in 0..SIZE {
        for x in 0..SIZE {
            let (p, q) = (pixel(a, x, y), pixel(b, x, y));
            if p[3] < 0.5 && q[3] < 0.5 {
                continue;
            }
            covered += 1;
            let close = (0..3)
                .all(|c| (p[c] - q[c]).abs() <= (DEFERRED_TOLERANCE * p[c].abs()).max(1.0 / 256.0))
                && (p[3] > 0.5) == (q[3] > 0.5);
            good += usize::from(close);
        }
    }
    (good as f64 / covered.max(1) as f64, covered)
}

/// Bevy's deferred renderer draws the relief as its forward renderer does: the G-buffer is
/// written at the hit (uv, normal, depth) and the deferred lighting pass lights it there, with
/// the relief's shadow maps. A deferred frame of another method must not agree.
#[test]
fn the_deferred_frame_equals_the_forward_frame() {
    require_vulkan();
    let methods = [MethodId::DepthMap, MethodId::DepthMapExact];
    let run = |deferred: bool, ids: &[MethodId]| {
        render(Run {
            cases: ids.iter().copied().map(Case::of).collect(),
            display: ReliefDisplay::Shaded,
            prepass: false,
            light: Some(shadow_light(LightKind::Directional)),
            deferred,
        })
    };
    let forward = run(false, &methods);
    let deferred = run(true, &[methods[0], methods[1], MethodId::Pom]);
    assert_eq!(
        forward.len(),
        methods.len(),
        "expected one capture per method"
    );
    assert_eq!(
        deferred.len(),
        methods.len() + 1,
        "expected one capture per method"
    );
    for (k, id) in methods.iter().enumerate() {
        let (share, covered) = frame_agreement(&forward[k].1, &deferred[k].1);
        println!(
            "{}: deferred frame within {:.1} % of the forward frame on {:.3} % of {covered} pixels",
            id.name(),
            DEFERRED_TOLERANCE * 100.0,
            share * 100.0
        );
        assert!(covered > (SIZE * SIZE / 4) as usize, "too few pixels");
        assert!(
            share >= 0.99,
            "{}: the deferred frame agrees on only {:.3} %",
            id.name(),
            share * 100.0
        );
    }
    // The control: POM's deferred frame against depthmap-exact's forward frame.
    let (control, _) = frame_agreement(&forward[1].1, &deferred[2].1);
    println!(
        "control: pom deferred against depthmap-exact forward, {:.3} %",
        control * 100.0
    );
    assert!(
        control < 0.99,
        "another method's frame agrees ({:.3} %): the test cannot fail",
        control * 100.0
    );
}
