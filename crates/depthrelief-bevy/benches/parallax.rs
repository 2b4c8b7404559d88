//! Bevy's own parallax mapping (`StandardMaterial::parallax_mapping_method`) against the
//! plugin's methods, on the same meshes and cameras: the share of pixels on the wrong surface
//! against the exact hit of each pixel's own ray, and the opaque pass's GPU time.
//!
//! ```sh
//! cargo bench -p depthrelief-bevy --bench parallax               # writes docs/bevy/
//! cargo bench -p depthrelief-bevy --bench parallax -- --quick    # one view, short blocks
//! cargo bench -p depthrelief-bevy --bench parallax -- --out DIR --size 512 --block 12
//! cargo bench -p depthrelief-bevy --bench parallax -- --view plane:60 --series occlusion-16,pom
//! cargo bench -p depthrelief-bevy --bench parallax -- --view plane:60 --series occlusion-256,cheapest-depthmap
//! ```
//!
//! Views: the rocks plane (`assets/gray_rocks_disp_512.png`, one tile, depth scale 0.1 uv)
//! seen from θ 45°, 60° and 80°, and the teapot with the built-in bricks. Series: Bevy's plain
//! `StandardMaterial` (the pass without relief), Bevy's Occlusion at 16 to 256 layers (16 is
//! Bevy's default), Bevy's Relief with 5 steps (its default), and every GPU method of the
//! plugin's registry at its defaults and at the cheapest setting of its registry ladder that
//! meets the 1 % budget on the view (`cheapest-NAME` in `--series`; searched as Bevy's layer
//! count is: Bevy's count on its GPU frames, the plugin's ladder on its CPU twin over the rays
//! the GPU traced, which the replay tests hold equal to the GPU's hits; the table's wrong
//! surface is then the GPU frame's), and footprint-aware (`lod-NAME`; depthmap-exact and
//! relief by default), timed only.
//!
//! **Accuracy.** Every pixel's ray comes from the GPU itself (the plugin's
//! [`ReliefDisplay::Ray`] view: entry and slope in uv space), so the CPU's exact hit is that of
//! the very ray the GPU traced, on any mesh. The plugin's hit is read from
//! [`ReliefDisplay::Hit`]; Bevy's from an unlit material whose base colour texture holds its
//! own uv (2048², bilinear, so the colour is the parallaxed uv to `f16` precision). A hit is on
//! the wrong surface when it lies more than one texel from the exact hit in uv, or more than
//! 0.05 from it in depth (`depthrelief_bake::metrics`); Bevy returns no depth, so its depth is
//! the uv's position along the ray, and only judged where the ray moves at least 0.02 uv per
//! unit of depth (elsewhere the uv decides alone).
//!
//! Each view runs the app twice: once for the rays (the ladders are searched on them), once for
//! the series.
//!
//! **Time.** Each series drawn until its pipelines are compiled, then rounds of alternating
//! blocks of frames; the median of the opaque pass's GPU time (timestamp queries, Bevy's
//! `RenderDiagnosticsPlugin`) per series. The relief-added time is a series' time minus the
//! plain `StandardMaterial`'s.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use anyhow::{bail, Context};
use bevy::app::ScheduleRunnerPlugin;
use bevy::asset::RenderAssetUsages;
use bevy::camera::RenderTarget;
use bevy::core_pipeline::tonemapping::{DebandDither, Tonemapping};
use bevy::diagnostic::{DiagnosticPath, DiagnosticsStore};
use bevy::image::{ImageAddressMode, ImageFilterMode, ImageSampler, ImageSamplerDescriptor};
use bevy::pbr::ParallaxMappingMethod;
use bevy::prelude::*;
use bevy::render::diagnostic::RenderDiagnosticsPlugin;
use bevy::render::render_resource::{Extent3d, TextureDimension, TextureFormat, TextureUsages};
use bevy::render::view::screenshot::{Screenshot, ScreenshotCaptured};
use bevy::window::ExitCondition;
use bevy::winit::WinitPlugin;
use depthrelief_bevy::bake_crate::baked::{
    ConeGenerator, ConeKind, ConeMap, MeanNormals, MinPyramid, SafeStarts,
};
use depthrelief_bevy::bake_crate::builtin::Builtin;
use depthrelief_bevy::bake_crate::load::{self, Convention};
use depthrelief_bevy::bake_crate::lod::LodParams;
use depthrelief_bevy::bake_crate::methods::{Method, PomParams, Tracer};
use depthrelief_bevy::bake_crate::metrics::{WRONG_SURFACE_DEPTH, WRONG_SURFACE_TEXELS};
use depthrelief_bevy::bake_crate::record::{RayRecord, SIMD_GROUP_8};
use depthrelief_bevy::bake_crate::{exact, glam, Bake, BitDepth, Directions, HeightField, ViewRay};
use depthrelief_bevy::mesh::teapot_mesh;
use depthrelief_bevy::methods::MethodId;
use depthrelief_bevy::textures::{f32_to_f16, parallax_depth_image};
use depthrelief_bevy::{
    DepthReliefExtension, DepthReliefMaterial, DepthReliefPlugin, PipelineReadiness, ReliefData,
    ReliefDisplay, ReliefTextures,
};

const DEPTH_SCALE: f32 = 0.1;
/// Bevy's Occlusion layer counts searched for the least that reaches ≤ 1 % wrong surface.
const OCCLUSION_LAYERS: [u32; 5] = [16, 32, 64, 128, 256];
/// Bevy's default steps of its Relief method.
const BEVY_RELIEF_STEPS: u32 = 5;
/// The wrong-surface budget of the comparison.
const BUDGET: f64 = 0.01;
/// Side of the uv image Bevy's series read their parallaxed uv from.
const UV_IMAGE: u32 = 2048;
/// Least uv movement per unit of depth at which Bevy's depth (recovered from its uv) is judged.
const MIN_SLOPE_FOR_DEPTH: f32 = 0.02;

/// One series of the comparison.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Series {
    /// Bevy's `StandardMaterial` without parallax.
    Plain,
    /// Bevy's Parallax Occlusion Mapping with this `max_parallax_layer_count`.
    BevyOcclusion(u32),
    /// Bevy's Relief Mapping with this `max_steps` (16 layers, Bevy's default).
    BevyRelief(u32),
    /// One of the plugin's methods at its defaults.
    Plugin(MethodId),
    /// One of the plugin's methods at the cheapest setting of its registry ladder that puts
    /// at most [`BUDGET`] of the view's pixels on the wrong surface (searched on the CPU twin
    /// over the view's own rays, as Bevy's layer count is searched on its frames).
    Cheapest(Method),
    /// One of the plugin's methods at its defaults, footprint-aware
    /// (`DepthReliefExtension::lod` at `LodParams::for_method`). Its accuracy is measured
    /// against the supersampled reference, not the exact hit (`docs/horizon/`), so the table
    /// gives its time alone.
    Lod(MethodId),
}

/// The methods drawn footprint-aware by default ([`Series::Lod`]): the registry's first
/// searching method and its first exact one (`--series lod-NAME` draws any).
fn lod_methods() -> Vec<MethodId> {
    let gpu = MethodId::gpu_methods();
    [false, true]
        .into_iter()
        .filter_map(|exact| gpu.iter().copied().find(|m| m.info().exact == exact))
        .collect()
}

impl Series {
    fn label(self) -> String {
        match self {
            Series::Plain => "StandardMaterial (no parallax)".into(),
            Series::BevyOcclusion(n) => format!("Bevy Occlusion {n} layers"),
            Series::BevyRelief(n) => format!("Bevy Relief {n} steps"),
            Series::Plugin(m) => format!("depthrelief {}", m.name()),
            Series::Cheapest(m) => format!(
                "depthrelief {} {} (cheapest ≤ 1 %)",
                m.id().name(),
                m.setting_label()
            ),
            Series::Lod(m) => format!("depthrelief {} footprint-aware", m.name()),
        }
    }

    /// The name `--series` takes: `plain`, `occlusion-N`, `bevy-relief-N`, or a method's
    /// registry name.
    fn key(self) -> String {
        match self {
            Series::Plain => "plain".into(),
            Series::BevyOcclusion(n) => format!("occlusion-{n}"),
            Series::BevyRelief(n) => format!("bevy-relief-{n}"),
            Series::Plugin(m) => m.name().into(),
            Series::Cheapest(m) => format!("cheapest-{}", m.id().name()),
            Series::Lod(m) => format!("lod-{}", m.name()),
        }
    }

    /// The plugin's method this series draws, if it is one of the plugin's.
    fn plugin_method(self) -> Option<Method> {
        match self {
            Series::Plugin(id) | Series::Lod(id) => Some(id.default_method()),
            Series::Cheapest(m) => Some(m),
            _ => None,
        }
    }

    fn bevy_method(self) -> Option<(ParallaxMappingMethod, f32)> {
        match self {
            Series::BevyOcclusion(n) => Some((ParallaxMappingMethod::Occlusion, n as f32)),
            Series::BevyRelief(steps) => {
                Some((ParallaxMappingMethod::Relief { max_steps: steps }, 16.0))
            }
            _ => None,
        }
    }
}

fn all_series() -> Vec<Series> {
    let mut s = vec![Series::Plain];
    s.extend(OCCLUSION_LAYERS.iter().map(|&n| Series::BevyOcclusion(n)));
    s.push(Series::BevyRelief(BEVY_RELIEF_STEPS));
    s.extend(MethodId::gpu_methods().into_iter().map(Series::Plugin));
    s.extend(lod_methods().into_iter().map(Series::Lod));
    s
}

/// Every series `--series` can name: [`all_series`] and the footprint-aware one of every
/// method.
fn known_series() -> Vec<Series> {
    let mut s = all_series();
    s.extend(
        MethodId::gpu_methods()
            .into_iter()
            .filter(|m| !lod_methods().contains(m))
            .map(Series::Lod),
    );
    s
}

/// What a view shows.
#[derive(Clone, Copy, Debug)]
enum Subject {
    /// The rocks plane from θ (degrees from its normal).
    Plane(f32),
    /// The teapot with the bricks.
    Teapot,
}

impl Subject {
    fn name(self) -> String {
        match self {
            Subject::Plane(t) => format!("rocks plane θ {t:.0}°"),
            Subject::Teapot => "teapot (bricks)".into(),
        }
    }
}

/// A height field and everything the plugin's methods read of it: relaxed cones in `data`,
/// conservative ones in `cone_data`.
#[derive(Clone)]
struct Surface {
    data: ReliefData,
    cone_data: ReliefData,
}

fn bake_surface(field: HeightField) -> anyhow::Result<Surface> {
    let start = std::time::Instant::now();
    let maps = Bake::new(DEPTH_SCALE).build(&field)?;
    eprintln!("  depth maps {:.1} s", start.elapsed().as_secs_f64());
    let pyramid = MinPyramid::build(&field);
    let starts = SafeStarts::build(
        &field,
        DEPTH_SCALE,
        Directions::default(),
        32,
        BitDepth::Eight,
    )?;
    eprintln!(
        "  + pyramid, safe starts {:.1} s",
        start.elapsed().as_secs_f64()
    );
    let data = ReliefData {
        maps: Some(maps),
        pyramid: Some(pyramid),
        cones: Some(ConeMap::build(
            &field,
            ConeKind::Relaxed,
            ConeGenerator::Exact,
        )),
        starts: Some(starts),
        normals: Some(MeanNormals::build(&field, DEPTH_SCALE)),
        field: field.clone(),
    };
    let cone_data = ReliefData {
        cones: Some(ConeMap::build(
            &field,
            ConeKind::Conservative,
            ConeGenerator::Exact,
        )),
        ..data.clone()
    };
    eprintln!("  + both cone maps {:.1} s", start.elapsed().as_secs_f64());
    Ok(Surface { data, cone_data })
}

#[derive(Resource, Clone)]
struct Job {
    subject: Subject,
    surface: Surface,
    series: Vec<Series>,
    /// The plugin's methods whose ladders are searched for their cheapest setting at ≤ 1 %
    /// ([`Series::Cheapest`]).
    search: Vec<MethodId>,
    size: u32,
    block: u32,
    rounds: u32,
    /// What this run of the app does.
    stage: Stage,
}

/// The two runs of the app per view: the rays first (what the ladders are searched on), then
/// the series.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Stage {
    /// Capture the plugin's ray view (its high and low part) and the hit record of the first
    /// series (the coverage).
    Rays,
    /// Capture every series in its accuracy view, then time them.
    Series,
}

/// One step of a view's run.
#[derive(Clone, Copy, Debug)]
enum Step {
    /// Capture series `k` in its accuracy view (the plugin's hit record, Bevy's uv), or in
    /// the plugin's ray view `ray` (its high or low part).
    Capture {
        k: usize,
        ray: Option<ReliefDisplay>,
    },
    /// Draw series `k` shaded until its pipelines are compiled.
    Prepare(usize),
    /// The timed blocks.
    Time,
}

#[derive(Default)]
struct Captures {
    images: Vec<Image>,
    /// Median and least opaque-pass GPU time per series, ms.
    pass_ms: Vec<Option<(f64, f64)>>,
}

#[derive(Resource, Clone)]
struct Shared(Arc<Mutex<Captures>>);

/// The materials of one view and the mesh entity that shows them.
#[derive(Resource)]
struct Scene {
    target: Handle<Image>,
    mesh: Entity,
    relief: Handle<DepthReliefMaterial>,
    textures: ReliefTextures,
    cone_textures: ReliefTextures,
    plain: Handle<StandardMaterial>,
    /// Per Bevy series: its uv-reading material and its shaded one.
    bevy: Vec<(Series, Handle<StandardMaterial>, Handle<StandardMaterial>)>,
}

/// An image of `f16` texels from `values` (`channels` per texel), bilinear and repeating.
fn image_f16(
    width: u32,
    height: u32,
    channels: usize,
    values: &[f32],
    format: TextureFormat,
) -> Image {
    let bytes: Vec<u8> = values
        .iter()
        .flat_map(|&v| f32_to_f16(v).to_le_bytes())
        .collect();
    debug_assert_eq!(bytes.len(), (width * height) as usize * channels * 2);
    let mut image = Image::new(
        Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        TextureDimension::D2,
        bytes,
        format,
        RenderAssetUsages::default(),
    );
    image.sampler = ImageSampler::Descriptor(ImageSamplerDescriptor {
        address_mode_u: ImageAddressMode::Repeat,
        address_mode_v: ImageAddressMode::Repeat,
        mag_filter: ImageFilterMode::Linear,
        min_filter: ImageFilterMode::Linear,
        ..default()
    });
    image
}

/// The uv image: each texel holds its own centre's uv, so a bilinear read returns the uv read.
fn uv_image() -> Image {
    let n = UV_IMAGE;
    let mut v = Vec::with_capacity((n * n * 4) as usize);
    for j in 0..n {
        for i in 0..n {
            v.extend([
                (i as f32 + 0.5) / n as f32,
                (j as f32 + 0.5) / n as f32,
                0.0,
                1.0,
            ]);
        }
    }
    image_f16(n, n, 4, &v, TextureFormat::Rgba16Float)
}

fn plane_mesh() -> Mesh {
    Plane3d::default()
        .mesh()
        .size(2.0, 2.0)
        .build()
        .with_generated_tangents()
        .expect("the plane has uvs and normals")
}

fn camera_transform(subject: Subject) -> Transform {
    match subject {
        Subject::Plane(theta) => {
            let (t, az) = (theta.to_radians(), 30f32.to_radians());
            let eye = Vec3::new(t.sin() * az.cos(), t.cos(), t.sin() * az.sin()) * 1.6;
            Transform::from_translation(eye).looking_at(Vec3::ZERO, Vec3::Y)
        }
        Subject::Teapot => {
            Transform::from_xyz(1.1, 0.9, 1.8).looking_at(Vec3::new(0.0, 0.05, 0.0), Vec3::Y)
        }
    }
}

fn setup(
    mut commands: Commands,
    mut meshes: ResMut<Assets<Mesh>>,
    mut images: ResMut<Assets<Image>>,
    mut materials: ResMut<Assets<DepthReliefMaterial>>,
    mut standard: ResMut<Assets<StandardMaterial>>,
    job: Res<Job>,
) {
    let mut target =
        Image::new_target_texture(job.size, job.size, TextureFormat::Rgba32Float, None);
    target.texture_descriptor.usage |= TextureUsages::COPY_SRC;
    target.asset_usage = RenderAssetUsages::default();
    let target = images.add(target);

    let textures = ReliefTextures::add(&mut images, &job.surface.data);
    let cone_textures = ReliefTextures::add(&mut images, &job.surface.cone_data);
    let base = StandardMaterial {
        base_color: Color::srgb(0.78, 0.74, 0.68),
        perceptual_roughness: 0.85,
        ..default()
    };
    let relief = materials.add(DepthReliefMaterial {
        base: base.clone(),
        extension: DepthReliefExtension::new(
            MethodId::Relief.default_method(),
            DEPTH_SCALE,
            &textures,
        ),
    });
    let plain = standard.add(base.clone());
    let depth = images.add(parallax_depth_image(&job.surface.data.field));
    let uv = images.add(uv_image());
    let bevy = job
        .series
        .iter()
        .filter_map(|s| s.bevy_method().map(|m| (*s, m)))
        .map(|(s, (method, layers))| {
            let parallax = StandardMaterial {
                depth_map: Some(depth.clone()),
                parallax_depth_scale: DEPTH_SCALE,
                parallax_mapping_method: method,
                max_parallax_layer_count: layers,
                ..base.clone()
            };
            let reads_uv = StandardMaterial {
                base_color: Color::WHITE,
                base_color_texture: Some(uv.clone()),
                unlit: true,
                ..parallax.clone()
            };
            (s, standard.add(reads_uv), standard.add(parallax))
        })
        .collect();
    let mesh = match job.subject {
        Subject::Plane(_) => plane_mesh(),
        Subject::Teapot => teapot_mesh(12),
    };
    let mesh = commands
        .spawn((Mesh3d(meshes.add(mesh)), MeshMaterial3d(relief.clone())))
        .id();
    commands.spawn((
        Camera3d::default(),
        Camera {
            clear_color: ClearColorConfig::Custom(Color::NONE),
            ..default()
        },
        RenderTarget::Image(target.clone().into()),
        bevy::camera::Hdr,
        Tonemapping::None,
        DebandDither::Disabled,
        Msaa::Off,
        camera_transform(job.subject),
    ));
    commands.spawn((
        DirectionalLight {
            illuminance: 8000.0,
            ..default()
        },
        Transform::from_xyz(2.0, 3.0, 1.5).looking_at(Vec3::ZERO, Vec3::Y),
    ));
    commands.insert_resource(Scene {
        target,
        mesh,
        relief,
        textures,
        cone_textures,
        plain,
        bevy,
    });
}

/// Puts series `s` on the mesh, in its accuracy view (`capture`; `ray`: the plugin's ray view)
/// or shaded.
fn show(
    s: Series,
    capture: bool,
    ray: Option<ReliefDisplay>,
    commands: &mut Commands,
    scene: &Scene,
    materials: &mut Assets<DepthReliefMaterial>,
) {
    let mut e = commands.entity(scene.mesh);
    match s {
        Series::Plugin(_) | Series::Cheapest(_) | Series::Lod(_) => {
            let method = s.plugin_method().expect("a plugin series");
            let id = method.id();
            if let Some(mut m) = materials.get_mut(&scene.relief) {
                m.extension.method = method;
                m.extension.lod = matches!(s, Series::Lod(_)).then(|| LodParams::for_method(id));
                m.extension.display = match (capture, ray) {
                    (false, _) => ReliefDisplay::Shaded,
                    (true, None) => ReliefDisplay::Hit,
                    (true, Some(view)) => view,
                };
                let t = if id == MethodId::Cone {
                    &scene.cone_textures
                } else {
                    &scene.textures
                };
                m.extension.set_textures(t);
                m.base.unlit = capture;
            }
            e.remove::<MeshMaterial3d<StandardMaterial>>()
                .insert(MeshMaterial3d(scene.relief.clone()));
        }
        Series::Plain => {
            e.remove::<MeshMaterial3d<DepthReliefMaterial>>()
                .insert(MeshMaterial3d(scene.plain.clone()));
        }
        _ => {
            let (_, uv, shaded) = scene
                .bevy
                .iter()
                .find(|(b, _, _)| *b == s)
                .expect("every Bevy series has materials");
            e.remove::<MeshMaterial3d<DepthReliefMaterial>>()
                .insert(MeshMaterial3d(if capture {
                    uv.clone()
                } else {
                    shaded.clone()
                }));
        }
    }
}

#[derive(Default)]
struct DriveState {
    step: usize,
    frames: u32,
    entered: bool,
    times: Vec<Vec<f64>>,
}

fn steps(job: &Job) -> Vec<Step> {
    let n = job.series.len();
    let mut v: Vec<Step> = Vec::new();
    if job.stage == Stage::Rays {
        // The rays run shows one plugin series: its ray views and its hit record.
        return vec![
            Step::Capture {
                k: 0,
                ray: Some(ReliefDisplay::Ray),
            },
            Step::Capture {
                k: 0,
                ray: Some(ReliefDisplay::RayLow),
            },
            Step::Capture { k: 0, ray: None },
        ];
    }
    // The plugin's pipeline first: `PipelineReadiness` waits for one of the material's
    // pipelines, which the plain material alone never queues.
    if let Some(k) = job.series.iter().position(|s| s.plugin_method().is_some()) {
        v.push(Step::Prepare(k));
    }
    v.extend((0..n).map(|k| Step::Capture { k, ray: None }));
    v.extend((0..n).map(Step::Prepare));
    v.push(Step::Time);
    v
}

/// Pixels of a capture the mesh covers: alpha 1 (the clear colour has 0), or for the ray view
/// (whose alpha is the slope) any non-zero channel.
fn coverage(image: &Image, ray: bool) -> usize {
    image.data.as_ref().map_or(0, |d| {
        d.chunks_exact(16)
            .filter(|px| {
                let c = |k: usize| f32::from_le_bytes(px[4 * k..4 * k + 4].try_into().unwrap());
                if ray {
                    (0..4).any(|k| c(k) != 0.0)
                } else {
                    c(3) > 0.5
                }
            })
            .count()
    })
}

/// Frames a capture may take before the run gives up (a pipeline that never compiles).
const CAPTURE_FRAMES: u32 = 2000;

#[allow(clippy::too_many_arguments)]
fn drive(
    mut commands: Commands,
    job: Res<Job>,
    scene: Res<Scene>,
    shared: Res<Shared>,
    readiness: Res<PipelineReadiness>,
    diagnostics: Res<DiagnosticsStore>,
    mut materials: ResMut<Assets<DepthReliefMaterial>>,
    mut state: Local<DriveState>,
    mut exit: MessageWriter<AppExit>,
) {
    let plan = steps(&job);
    let Some(&step) = plan.get(state.step) else {
        exit.write(AppExit::Success);
        return;
    };
    let n = job.series.len();
    if state.times.is_empty() {
        state.times = vec![Vec::new(); n];
    }
    match step {
        Step::Capture { k, ray } => {
            let captured = shared.0.lock().unwrap().images.len();
            // Captures are stored in plan order: the i-th capture step's is image i.
            let index = plan[..state.step]
                .iter()
                .filter(|s| matches!(s, Step::Capture { .. }))
                .count();
            if captured > index {
                state.step += 1;
                state.entered = false;
                return;
            }
            if !state.entered {
                // The plain series has no accuracy view: its capture is its shaded frame.
                show(
                    job.series[k],
                    true,
                    ray,
                    &mut commands,
                    &scene,
                    &mut materials,
                );
                state.entered = true;
                state.frames = 0;
                return;
            }
            state.frames += 1;
            if state.frames > CAPTURE_FRAMES {
                eprintln!(
                    "parallax bench: no capture of {} after {CAPTURE_FRAMES} frames",
                    job.series[k].label()
                );
                exit.write(AppExit::error());
                return;
            }
            // One screenshot in flight at a time (each holds a frame's copy until it lands).
            if state.frames >= 3 && state.frames.is_multiple_of(16) && readiness.ready() {
                let shared = shared.0.clone();
                commands
                    .spawn(Screenshot::image(scene.target.clone()))
                    .observe(move |ev: On<ScreenshotCaptured>| {
                        let mut c = shared.lock().unwrap();
                        if c.images.len() == index && coverage(&ev.image, ray.is_some()) > 0 {
                            c.images.push(ev.image.clone());
                        }
                    });
            }
        }
        Step::Prepare(k) => {
            if !state.entered {
                show(
                    job.series[k],
                    false,
                    None,
                    &mut commands,
                    &scene,
                    &mut materials,
                );
                state.entered = true;
                state.frames = 0;
                return;
            }
            state.frames += 1;
            if state.frames > 2 && readiness.ready() {
                state.step += 1;
                state.entered = false;
            }
        }
        Step::Time => {
            // Bevy reads the GPU's timestamps back some frames late: the first frames of a
            // block still report the series before.
            const SETTLE: u32 = 10;
            let f = state.frames;
            state.frames += 1;
            let (b, i) = (f / job.block, f % job.block);
            if b >= job.rounds * n as u32 {
                let med = |v: &[f64]| {
                    let mut v = v.to_vec();
                    v.sort_by(f64::total_cmp);
                    (!v.is_empty()).then(|| (v[v.len() / 2], v[0]))
                };
                for (s, t) in job.series.iter().zip(&state.times) {
                    let mut t = t.clone();
                    t.sort_by(f64::total_cmp);
                    eprintln!(
                        "  {:<34} {} samples, min {:.2} median {:.2} max {:.2} ms",
                        s.label(),
                        t.len(),
                        t.first().copied().unwrap_or(f64::NAN),
                        t.get(t.len() / 2).copied().unwrap_or(f64::NAN),
                        t.last().copied().unwrap_or(f64::NAN)
                    );
                }
                shared.0.lock().unwrap().pass_ms = state.times.iter().map(|t| med(t)).collect();
                state.step += 1;
                return;
            }
            let which = (b % n as u32) as usize;
            if i == 0 {
                show(
                    job.series[which],
                    false,
                    None,
                    &mut commands,
                    &scene,
                    &mut materials,
                );
            } else if i >= SETTLE {
                if let Some(ms) = diagnostics
                    .get(&DiagnosticPath::const_new(
                        "render/main_opaque_pass_3d/elapsed_gpu",
                    ))
                    .and_then(|d| d.value())
                {
                    state.times[which].push(ms);
                }
            }
        }
    }
}

fn timeout(time: Res<Time<Real>>, mut exit: MessageWriter<AppExit>) {
    if time.elapsed() > Duration::from_secs(1800) {
        eprintln!("parallax bench: not done after 1800 s");
        exit.write(AppExit::error());
    }
}

fn run_view(job: Job, first: bool) -> anyhow::Result<Captures> {
    let shared = Shared(Arc::new(Mutex::new(Captures::default())));
    let mut app = App::new();
    let mut plugins = DefaultPlugins
        .set(WindowPlugin {
            primary_window: None,
            exit_condition: ExitCondition::DontExit,
            ..default()
        })
        .disable::<WinitPlugin>();
    if !first {
        // The first app's logger stays installed for the process.
        plugins = plugins.disable::<bevy::log::LogPlugin>();
    }
    app.add_plugins(plugins)
        .add_plugins(ScheduleRunnerPlugin::run_loop(Duration::from_millis(1)))
        .add_plugins((DepthReliefPlugin, RenderDiagnosticsPlugin))
        .insert_resource(shared.clone())
        .insert_resource(job)
        .add_systems(Startup, setup)
        .add_systems(Update, (drive, timeout));
    let exit = app.run();
    if !exit.is_success() {
        bail!("the Bevy app failed: {exit:?}");
    }
    let captures = std::mem::take(&mut *shared.0.lock().unwrap());
    Ok(captures)
}

fn pixel(image: &Image, x: u32, y: u32) -> [f32; 4] {
    let w = image.texture_descriptor.size.width;
    let d = image.data.as_ref().expect("captured data");
    let o = ((y * w + x) * 16) as usize;
    std::array::from_fn(|c| f32::from_le_bytes(d[o + 4 * c..o + 4 * c + 4].try_into().unwrap()))
}

/// `a - b` wrapped into `[-0.5, 0.5)` (the height map tiles).
fn wrap(a: f32, b: f32) -> f32 {
    (a - b + 0.5).rem_euclid(1.0) - 0.5
}

/// Whether a hit at `uv` (and depth `d`, where known) is on the wrong surface for `ray`, whose
/// exact hit lies at depth `exact_d`: more than [`WRONG_SURFACE_TEXELS`] from it in uv or more
/// than [`WRONG_SURFACE_DEPTH`] in depth.
fn is_wrong(
    field: &HeightField,
    ray: &ViewRay,
    exact_d: f64,
    uv: glam::Vec2,
    d: Option<f32>,
) -> bool {
    let (w, h) = (field.width() as f32, field.height() as f32);
    let exact_uv = ray.uv_at(exact_d as f32);
    let (du, dv) = (wrap(uv.x, exact_uv.x) * w, wrap(uv.y, exact_uv.y) * h);
    let texels = f64::from((du * du + dv * dv).sqrt());
    let depth = d.map_or(0.0, |d| (f64::from(d) - exact_d).abs());
    texels > WRONG_SURFACE_TEXELS || depth > WRONG_SURFACE_DEPTH
}

/// Share of the covered pixels on the wrong surface in `capture`: a pixel's hit uv and, for
/// the plugin (`has_depth`), its depth; for Bevy the depth is recovered from the uv along the
/// ray where the ray moves enough per unit of depth.
fn wrong_share(
    field: &HeightField,
    rays: &[(u32, u32, ViewRay, f64)],
    capture: &Image,
    has_depth: bool,
) -> f64 {
    let mut wrong = 0usize;
    for &(x, y, ray, exact_d) in rays {
        let p = pixel(capture, x, y);
        let uv = glam::Vec2::new(p[0], p[1]);
        let slope2 = ray.slope.length_squared();
        let d = if has_depth {
            Some(p[2])
        } else if slope2.sqrt() >= MIN_SLOPE_FOR_DEPTH {
            let off = glam::Vec2::new(wrap(p[0], ray.entry.x), wrap(p[1], ray.entry.y));
            Some((off.dot(ray.slope) / slope2).clamp(0.0, 1.0))
        } else {
            None
        };
        if is_wrong(field, &ray, exact_d, uv, d) {
            wrong += 1;
        }
    }
    wrong as f64 / rays.len().max(1) as f64
}

/// A trace's CPU twin on the rays read back: its wrong-surface share, and its fetches per relief
/// pixel: the mean, and the mean charged by lavapipe's 8-lane groups (each 4 × 2 tile of pixels
/// pays for its longest trace, `RayRecord::group_fetches`).
struct CpuFigures {
    wrong: f64,
    fetches: (f64, f64),
}

/// [`CpuFigures`] of `method` on `data` over `rays` (frame side `size`).
fn cpu_figures(
    data: &ReliefData,
    method: Method,
    rays: &[(u32, u32, ViewRay, f64)],
    size: u32,
) -> anyhow::Result<CpuFigures> {
    use rayon::prelude::*;
    let tracer = Tracer::with_precomputed(&data.field, DEPTH_SCALE, method, data.precomputed())?;
    let traces: Vec<_> = rays.par_iter().map(|r| tracer.trace(&r.2)).collect();
    let mut record = RayRecord::new(size, size);
    let (mut total, mut wrong) = (0u64, 0usize);
    for (&(x, y, ray, exact_d), t) in rays.iter().zip(&traces) {
        let i = (y * size + x) as usize;
        record.hit_d[i] = t.hit_d;
        record.height_fetches[i] = t.height_fetches;
        record.depthmap_fetches[i] = t.depthmap_fetches;
        total += u64::from(t.height_fetches + t.depthmap_fetches);
        if is_wrong(
            &data.field,
            &ray,
            exact_d,
            ray.uv_at(t.hit_d),
            Some(t.hit_d),
        ) {
            wrong += 1;
        }
    }
    let n = rays.len().max(1) as f64;
    Ok(CpuFigures {
        wrong: wrong as f64 / n,
        fetches: (total as f64 / n, record.group_fetches(SIMD_GROUP_8)),
    })
}

/// The data a plugin method reads in this bench: conservative cones for `cone`, relaxed ones
/// for every other method.
fn data_of(surface: &Surface, id: MethodId) -> &ReliefData {
    if id == MethodId::Cone {
        &surface.cone_data
    } else {
        &surface.data
    }
}

/// Fetches per relief pixel of a series' trace on the rays read back, from its CPU twin
/// ([`CpuFigures::fetches`]). Bevy's Occlusion is the plugin's `pom` twin at its layer count
/// (the loop of Bevy's `parallaxed_uv`); the plain material and Bevy's Relief have no twin here
/// (`None`).
fn fetches(
    surface: &Surface,
    s: Series,
    rays: &[(u32, u32, ViewRay, f64)],
    size: u32,
) -> anyhow::Result<Option<(f64, f64)>> {
    let (method, data) = match s {
        Series::Plugin(_) | Series::Cheapest(_) => {
            let m = s.plugin_method().expect("a plugin series");
            (m, data_of(surface, m.id()))
        }
        // Its CPU twin needs each pixel's footprint, which the rays alone do not give.
        Series::Lod(_) => return Ok(None),
        Series::BevyOcclusion(n) => (
            Method::Pom(PomParams {
                max_layers: n as f32,
            }),
            &surface.data,
        ),
        Series::Plain | Series::BevyRelief(_) => return Ok(None),
    };
    Ok(Some(cpu_figures(data, method, rays, size)?.fetches))
}

/// The cheapest setting of `id`'s registry ladder (by fetches charged by 8-lane groups) whose
/// CPU twin puts at most [`BUDGET`] of `rays` on the wrong surface, if one does.
fn cheapest_setting(
    surface: &Surface,
    id: MethodId,
    rays: &[(u32, u32, ViewRay, f64)],
    size: u32,
) -> anyhow::Result<Option<Method>> {
    use depthrelief_bevy::bake_crate::methods::MethodSettings;
    let mut best: Option<(f64, Method)> = None;
    for m in id.ladder(&MethodSettings::of(&id.default_method())) {
        let f = cpu_figures(data_of(surface, id), m, rays, size)?;
        eprintln!(
            "  {} {}: {:.3} % wrong, {:.1} / {:.1} fetches",
            id.name(),
            m.setting_label(),
            f.wrong * 100.0,
            f.fetches.0,
            f.fetches.1
        );
        if f.wrong <= BUDGET && best.is_none_or(|(c, _)| f.fetches.1 < c) {
            best = Some((f.fetches.1, m));
        }
    }
    Ok(best.map(|(_, m)| m))
}

struct Row {
    series: Series,
    wrong: Option<f64>,
    /// Mean and 8-lane charged fetches per relief pixel (`fetches`).
    fetches: Option<(f64, f64)>,
    /// Median and least opaque-pass time, ms.
    pass_ms: Option<(f64, f64)>,
}

struct ViewResult {
    subject: Subject,
    pixels: usize,
    rows: Vec<Row>,
}

fn measure(job: Job, first: bool) -> anyhow::Result<ViewResult> {
    let subject = job.subject;
    let surface = job.surface.clone();
    let field = surface.data.field.clone();
    let size = job.size;
    // First run: the rays, from the plugin's first series (relief where none is listed).
    let ray_series = job
        .series
        .iter()
        .copied()
        .find(|s| matches!(s, Series::Plugin(_)))
        .unwrap_or(Series::Plugin(MethodId::Relief));
    eprintln!("parallax bench: {}, the rays", subject.name());
    let ray_captures = run_view(
        Job {
            series: vec![ray_series],
            stage: Stage::Rays,
            ..job.clone()
        },
        first,
    )?;
    if ray_captures.images.len() < 3 {
        bail!(
            "{}: {} captures of the rays, not 3",
            subject.name(),
            ray_captures.images.len()
        );
    }
    let [ray_image, low_image, coverage_image] = [0, 1, 2].map(|k| &ray_captures.images[k]);
    let mut rays = Vec::new();
    for y in 0..size {
        for x in 0..size {
            if pixel(coverage_image, x, y)[3] < 0.5 {
                continue;
            }
            let (hi, lo) = (pixel(ray_image, x, y), pixel(low_image, x, y));
            let r: [f32; 4] = std::array::from_fn(|c| hi[c] + lo[c] / 4096.0);
            let ray = ViewRay::new(glam::Vec2::new(r[0], r[1]), glam::Vec2::new(r[2], r[3]));
            rays.push((x, y, ray, 0.0));
        }
    }
    {
        use rayon::prelude::*;
        rays.par_iter_mut()
            .for_each(|r| r.3 = exact::first_hit(&field, &r.2).d);
    }

    // The plugin's ladders searched on those rays; a cheapest setting that is the default
    // already listed is not drawn twice.
    let mut series = job.series.clone();
    for &id in &job.search {
        if let Some(m) = cheapest_setting(&surface, id, &rays, size)? {
            if !(m == id.default_method() && series.contains(&Series::Plugin(id))) {
                series.push(Series::Cheapest(m));
            }
        }
    }
    eprintln!(
        "parallax bench: {} ({} series)",
        subject.name(),
        series.len()
    );
    let captures = run_view(
        Job {
            series: series.clone(),
            stage: Stage::Series,
            ..job
        },
        false,
    )?;
    if captures.images.len() < series.len() {
        bail!(
            "{}: {} captures of {}",
            subject.name(),
            captures.images.len(),
            series.len()
        );
    }
    let mut rows = Vec::with_capacity(series.len());
    for (k, &s) in series.iter().enumerate() {
        rows.push(Row {
            series: s,
            wrong: (!matches!(s, Series::Plain | Series::Lod(_))).then(|| {
                wrong_share(
                    &field,
                    &rays,
                    &captures.images[k],
                    s.plugin_method().is_some(),
                )
            }),
            fetches: fetches(&surface, s, &rays, size)?,
            pass_ms: captures.pass_ms.get(k).copied().flatten(),
        });
    }
    Ok(ViewResult {
        subject,
        pixels: rays.len(),
        rows,
    })
}

fn report(results: &[ViewResult], size: u32, block: u32, rounds: u32) -> String {
    let mut md = String::from(
        "# Bevy's parallax against depthrelief's methods\n\n\
         Generated by `cargo bench -p depthrelief-bevy --bench parallax` \
         (`crates/depthrelief-bevy/benches/parallax.rs` says how each figure is measured).\n\n",
    );
    md += &format!(
        "{size}², {rounds} rounds of alternating blocks of {block} frames per series (the first 10 of each \
         block dropped: Bevy reads the timestamps back late); wrong surface: \
         more than 1 texel or 0.05 in depth from the exact hit of the pixel's own ray. Relief-added: \
         the opaque pass's GPU time minus that of the plain `StandardMaterial`. Fetches: per relief \
         pixel, from each trace's CPU twin on the same rays (Bevy's Occlusion: the plugin's `pom`, \
         the same loop, at that layer count; none for Bevy's Relief): the mean, and charged by \
         lavapipe's 8-lane groups (4 × 2 pixels pay for their longest trace); ms per fetch: the \
         median relief-added time over the 8-lane charged fetches. The plugin's methods are drawn \
         at their defaults and at the cheapest setting of their registry ladder (by 8-lane \
         charged fetches) whose CPU twin puts at most 1 % of the view's rays on the wrong \
         surface (\"cheapest ≤ 1 %\", left out where it is the default); its wrong surface in \
         the table is the GPU frame's. Footprint-aware rows (`LodParams::for_method`) give their \
         time alone: their accuracy is measured against a supersampled reference \
         (`docs/horizon/`), not the exact hit.\n\n"
    );
    for r in results {
        md += &format!("## {}\n\n{} relief pixels.\n\n", r.subject.name(), r.pixels);
        md += "| series | wrong surface | fetches, mean / 8-lane | opaque pass, median (ms) | least (ms) | relief-added, median (ms) | relief-added, least (ms) | ms per 8-lane fetch |\n|---|---|---|---|---|---|---|---|\n";
        let plain = r
            .rows
            .iter()
            .find(|w| w.series == Series::Plain)
            .and_then(|w| w.pass_ms);
        let added = |w: &Row| w.pass_ms.zip(plain).map(|(a, b)| a.0 - b.0);
        let added_least = |w: &Row| w.pass_ms.zip(plain).map(|(a, b)| a.1 - b.1);
        for w in &r.rows {
            let per_fetch = added(w)
                .zip(w.fetches)
                .filter(|(_, f)| f.1 > 0.0)
                .map(|(t, f)| t / f.1);
            md += &format!(
                "| {} | {} | {} | {} | {} | {} | {} | {} |\n",
                w.series.label(),
                w.wrong
                    .map_or("—".into(), |s| format!("{:.3} %", s * 100.0)),
                w.fetches
                    .map_or("—".into(), |f| format!("{:.1} / {:.1}", f.0, f.1)),
                w.pass_ms.map_or("n/a".into(), |t| format!("{:.2}", t.0)),
                w.pass_ms.map_or("n/a".into(), |t| format!("{:.2}", t.1)),
                added(w).map_or("n/a".into(), |t| format!("{t:.2}")),
                added_least(w).map_or("n/a".into(), |t| format!("{t:.2}")),
                per_fetch.map_or("—".into(), |t| format!("{t:.3}")),
            );
        }
        let bevy = r.rows.iter().find(|w| {
            matches!(w.series, Series::BevyOcclusion(_)) && w.wrong.is_some_and(|s| s <= BUDGET)
        });
        let ours = r
            .rows
            .iter()
            .filter(|w| {
                matches!(w.series, Series::Plugin(_) | Series::Cheapest(_))
                    && w.wrong.is_some_and(|s| s <= BUDGET)
            })
            .min_by(|a, b| {
                let t = |w: &Row| w.pass_ms.map_or(f64::MAX, |t| t.0);
                t(a).total_cmp(&t(b))
            });
        md += "\n";
        match (bevy, ours) {
            (Some(b), Some(o)) => {
                let ratio = |f: &dyn Fn(&Row) -> Option<f64>| {
                    f(b).zip(f(o))
                        .map_or("n/a".into(), |(b, o)| format!("**{:.2}**", b / o))
                };
                md += &format!(
                    "At ≤ 1 %: Bevy's least Occlusion is {}, the plugin's fastest is {}; relief-added time, Bevy / plugin: {} (medians), {} (least).\n\n",
                    b.series.label(),
                    o.series.label(),
                    ratio(&added),
                    ratio(&added_least)
                );
            }
            (None, Some(o)) => {
                md += &format!(
                    "At ≤ 1 %: no Bevy Occlusion count up to {} reaches it; the plugin's fastest is {}.\n\n",
                    OCCLUSION_LAYERS[OCCLUSION_LAYERS.len() - 1],
                    o.series.label()
                );
            }
            (_, None) => md += "At ≤ 1 %: no plugin method reaches it.\n\n",
        }
    }
    md
}

fn main() -> anyhow::Result<()> {
    let mut out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../docs/bevy");
    let (mut size, mut block, mut quick) = (512u32, 24u32, false);
    let (mut rounds, mut only): (Option<u32>, Option<Subject>) = (None, None);
    let mut series = all_series();
    let mut search = MethodId::gpu_methods();
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--out" => out = it.next().context("--out needs a folder")?.into(),
            "--size" => size = it.next().context("--size needs a number")?.parse()?,
            "--block" => block = it.next().context("--block needs a number")?.parse()?,
            "--quick" => quick = true,
            "--series" => {
                let keys = it
                    .next()
                    .context("--series needs a list: plain,occlusion-16,pom")?;
                let keys: Vec<&str> = keys.split(',').collect();
                let all = known_series();
                let cheapest = |id: MethodId| format!("cheapest-{}", id.name());
                let is_known = |k: &str| {
                    all.iter().any(|s| s.key() == k)
                        || MethodId::gpu_methods()
                            .into_iter()
                            .any(|id| cheapest(id) == k)
                };
                search = MethodId::gpu_methods()
                    .into_iter()
                    .filter(|&id| keys.contains(&cheapest(id).as_str()))
                    .collect();
                if let Some(k) = keys.iter().find(|k| !is_known(k)) {
                    let mut known: Vec<String> = all.iter().map(|s| s.key()).collect();
                    known.extend(MethodId::gpu_methods().into_iter().map(cheapest));
                    bail!(
                        "--series: no series {k:?}; the series: {}",
                        known.join(", ")
                    );
                }
                // The plain material stays: every relief-added time is measured against it.
                series = all
                    .into_iter()
                    .filter(|s| *s == Series::Plain || keys.contains(&s.key().as_str()))
                    .collect();
            }
            "--rounds" => rounds = Some(it.next().context("--rounds needs a number")?.parse()?),
            "--view" => {
                let v = it.next().context("--view needs plane:THETA or teapot")?;
                only = Some(match v.split_once(':') {
                    Some(("plane", t)) => Subject::Plane(t.parse().context("--view plane:THETA")?),
                    _ if v == "teapot" => Subject::Teapot,
                    _ => bail!("--view {v:?}: plane:THETA or teapot"),
                });
            }
            // cargo bench passes --bench to every bench program.
            "--bench" => {}
            other => bail!("unknown argument {other:?}"),
        }
    }
    if block < 12 {
        bail!("--block: at least 12 frames (10 settle)");
    }
    let rounds = rounds.unwrap_or(if quick { 1 } else { 3 });
    // The runs wait for the plugin's pipelines (`PipelineReadiness`): one of its series must be
    // drawn.
    if !series
        .iter()
        .any(|s| matches!(s, Series::Plugin(_) | Series::Lod(_)))
    {
        bail!("--series: name at least one of the plugin's methods or lod-NAME series");
    }
    let rocks_path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../assets/gray_rocks_disp_512.png");
    let rocks = load::load(&rocks_path, Convention::Height)
        .with_context(|| format!("{}", rocks_path.display()))?;
    eprintln!("parallax bench: baking the rocks and the bricks");
    let rocks = bake_surface(rocks)?;
    let bricks = bake_surface(Builtin::Bricks.build(256))?;
    let subjects: Vec<Subject> = if let Some(v) = only {
        vec![v]
    } else if quick {
        vec![Subject::Plane(60.0)]
    } else {
        vec![
            Subject::Plane(45.0),
            Subject::Plane(60.0),
            Subject::Plane(80.0),
            Subject::Teapot,
        ]
    };
    let mut results = Vec::new();
    for (k, subject) in subjects.into_iter().enumerate() {
        let surface = match subject {
            Subject::Plane(_) => rocks.clone(),
            Subject::Teapot => bricks.clone(),
        };
        results.push(measure(
            Job {
                subject,
                surface,
                series: series.clone(),
                search: search.clone(),
                size,
                block: if quick { 12 } else { block },
                rounds,
                stage: Stage::Series,
            },
            k == 0,
        )?);
    }
    let md = report(&results, size, block, rounds);
    print!("{md}");
    let complete = series.len() == all_series().len() && search == MethodId::gpu_methods();
    if !quick && only.is_none() && rounds >= 3 && complete {
        std::fs::create_dir_all(&out).with_context(|| format!("{}", out.display()))?;
        let path = out.join("parallax.md");
        std::fs::write(&path, md).with_context(|| format!("{}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
