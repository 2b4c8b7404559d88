//! The teapot and a rocks plane under a directional light, with depthrelief's relief as a Bevy
//! material.
//!
//! ```text
//! cargo run --release -p depthrelief-bevy --example scene
//!   -- --screenshot out.png    save a frame once the bake is in and the pipelines are compiled, then exit
//!   -- --bench 40              time the plain StandardMaterial, relief, depth maps, depthmap-exact
//!                              and Bevy's own parallax, 40 frames a block, then exit
//!   -- --size 512x512          window size (default 1024x640)
//!   -- --prepass               a depth and normal prepass on the camera (they hold the relief)
//!   -- --display hit           first view: shaded (default), fetches, height-fetches,
//!                              depthmap-fetches, hit (the hit record, unlit)
//! ```
//!
//! Keys: `M` or `Space` cycles the method (the plugin's: relief 32 + 6, the paper's depth maps,
//! depthmap-exact, maxmip, POM; then Bevy's own parallax: Occlusion with 16 layers, Relief with
//! 5 steps), `H` cycles the plugin's view (shaded, fetch heatmap, height fetches, depth-map
//! fetches).

use std::path::PathBuf;

use anyhow::{bail, Context};
use bevy::asset::io::file::FileAssetReader;
use bevy::asset::RenderAssetUsages;
use bevy::core_pipeline::prepass::{DepthPrepass, NormalPrepass};
use bevy::diagnostic::{DiagnosticPath, DiagnosticsStore};
use bevy::light::{CascadeShadowConfigBuilder, DirectionalLightShadowMap};
use bevy::mesh::VertexAttributeValues;
use bevy::pbr::ParallaxMappingMethod;
use bevy::prelude::*;
use bevy::render::diagnostic::RenderDiagnosticsPlugin;
use bevy::render::view::screenshot::{save_to_disk, Screenshot, ScreenshotCaptured};
use bevy::window::{PresentMode, WindowResolution};
use depthrelief_bevy::bake_crate::builtin::Builtin;
use depthrelief_bevy::bake_crate::load;
use depthrelief_bevy::bake_crate::load::Convention;
use depthrelief_bevy::bake_crate::lod::LodParams;
use depthrelief_bevy::bake_crate::shadow::SHADOW_TOLERANCE;
use depthrelief_bevy::mesh::teapot_mesh;
use depthrelief_bevy::methods::{Method, MethodId};
use depthrelief_bevy::textures::{height_image, parallax_depth_image};
use depthrelief_bevy::PipelineReadiness;
use depthrelief_bevy::{
    BakeRelief, DepthReliefExtension, DepthReliefMaterial, DepthReliefPlugin, ReliefAssetRoot,
    ReliefBakeFailed, ReliefBaked, ReliefDisplay, ReliefTextures,
};

/// The rocks of the repository's `assets/` (the example reads that folder).
const ROCKS: &str = "gray_rocks_disp_512.png";
/// Relief depth in uv units.
const DEPTH_SCALE: f32 = 0.1;

#[derive(Resource, Clone, Debug)]
struct Args {
    screenshot: Option<PathBuf>,
    bench: Option<u32>,
    size: (u32, u32),
    display: ReliefDisplay,
    /// A depth and normal prepass on the camera (the relief traced there too).
    prepass: bool,
}

fn parse_args() -> anyhow::Result<Args> {
    let mut args = Args {
        screenshot: None,
        bench: None,
        size: (1024, 640),
        display: ReliefDisplay::Shaded,
        prepass: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        match a.as_str() {
            "--screenshot" => {
                args.screenshot = Some(it.next().context("--screenshot needs a path")?.into());
            }
            "--bench" => {
                let n: u32 = it
                    .next()
                    .context("--bench needs a frame count")?
                    .parse()
                    .context("--bench: not a number")?;
                if n < 8 {
                    bail!("--bench: at least 8 frames a block");
                }
                args.bench = Some(n);
            }
            "--size" => {
                let s = it.next().context("--size needs WxH")?;
                let (w, h) = s.split_once('x').context("--size: expected WxH")?;
                args.size = (
                    w.parse().context("--size: bad width")?,
                    h.parse().context("--size: bad height")?,
                );
                if args.size.0 == 0 || args.size.1 == 0 {
                    bail!("--size: zero");
                }
            }
            "--display" => {
                let d = it.next().context("--display needs a view")?;
                args.display = match d.as_str() {
                    "shaded" => ReliefDisplay::Shaded,
                    "fetches" => ReliefDisplay::AllFetches,
                    "height-fetches" => ReliefDisplay::HeightFetches,
                    "depthmap-fetches" => ReliefDisplay::DepthMapFetches,
                    "hit" => ReliefDisplay::Hit,
                    other => bail!(
                        "--display {other:?}: shaded, fetches, height-fetches, depthmap-fetches or hit"
                    ),
                };
            }
            "--prepass" => args.prepass = true,
            "-h" | "--help" => {
                println!(
                    "scene [--screenshot PATH] [--bench FRAMES] [--size WxH] [--display VIEW] [--prepass]\n\
                     keys: M/Space method, H view"
                );
                std::process::exit(0);
            }
            other => bail!("unknown argument {other:?} (try --help)"),
        }
    }
    Ok(args)
}

/// The methods the `M` key cycles through: the registry's methods the GPU draws itself that
/// read no cone map (the scene's bakes carry none), at their defaults.
fn methods() -> Vec<Method> {
    MethodId::gpu_methods()
        .into_iter()
        .filter(|m| m.info().reads.cones.is_none())
        .map(MethodId::default_method)
        .collect()
}

/// Bevy's own parallax mapping at its defaults, after the plugin's methods in the `M` cycle:
/// `StandardMaterial` twins of the relief materials with the same surface as their depth map.
const BEVY_PARALLAX: [(&str, ParallaxMappingMethod); 2] = [
    (
        "Bevy Occlusion, 16 layers",
        ParallaxMappingMethod::Occlusion,
    ),
    (
        "Bevy Relief, 5 steps",
        ParallaxMappingMethod::Relief { max_steps: 5 },
    ),
];

/// What the meshes show: Bevy's plain `StandardMaterial`, one of the plugin's methods
/// (an index into [`methods`]), or Bevy's parallax (an index into [`BEVY_PARALLAX`]).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Shown {
    Flat,
    Method(usize),
    Bevy(usize),
}

impl Shown {
    /// The `M` cycle's entry `k`.
    fn of_choice(k: usize) -> Self {
        let n = methods().len();
        if k < n {
            Shown::Method(k)
        } else {
            Shown::Bevy(k - n)
        }
    }

    fn label(self) -> String {
        match self {
            Shown::Flat => "flat StandardMaterial".into(),
            Shown::Method(k) => method_label(&methods()[k]),
            Shown::Bevy(k) => BEVY_PARALLAX[k].0.into(),
        }
    }
}

fn method_label(m: &Method) -> String {
    format!("{} {}", m.info().label, m.setting_label())
}

/// Which method and view are shown.
#[derive(Resource, Default)]
struct Choice {
    method: usize,
    display: usize,
    /// The bench's baseline: Bevy's plain `StandardMaterial` on the meshes.
    flat: bool,
    /// Footprint-aware tracing (`L`).
    lod: bool,
}

/// The relief materials of the scene.
#[derive(Resource)]
struct Reliefs(Vec<Handle<DepthReliefMaterial>>);

/// The entity that bakes (the plane).
#[derive(Component)]
struct Baker;

fn main() -> anyhow::Result<()> {
    let args = parse_args()?;
    // The repository's assets/ (two folders up from this crate), shared with the other tools.
    let assets = "../../assets";
    App::new()
        .add_plugins(
            DefaultPlugins
                .set(AssetPlugin {
                    file_path: assets.into(),
                    ..default()
                })
                .set(WindowPlugin {
                    primary_window: Some(Window {
                        title: "depthrelief-bevy".into(),
                        resolution: WindowResolution::new(args.size.0, args.size.1)
                            .with_scale_factor_override(1.0),
                        present_mode: PresentMode::AutoNoVsync,
                        ..default()
                    }),
                    ..default()
                }),
        )
        .add_plugins((DepthReliefPlugin, RenderDiagnosticsPlugin))
        .insert_resource(ReliefAssetRoot(
            FileAssetReader::get_base_path().join(assets),
        ))
        .insert_resource(args)
        .init_resource::<Choice>()
        .add_systems(Startup, setup)
        .add_systems(Update, (keys, apply_choice, screenshot, bench, bake_failed))
        .run();
    Ok(())
}

/// A plane `size` wide whose uvs repeat every world unit (the relief keeps its proportions).
fn tiled_plane(size: f32) -> Result<Mesh> {
    let mut plane = Plane3d::default()
        .mesh()
        .size(size, size)
        .build()
        .with_generated_tangents()?;
    if let Some(VertexAttributeValues::Float32x2(uvs)) = plane.attribute_mut(Mesh::ATTRIBUTE_UV_0) {
        for uv in uvs {
            uv[0] *= size;
            uv[1] *= size;
        }
    }
    Ok(plane)
}

fn setup(
    mut commands: Commands,
    server: Res<AssetServer>,
    mut meshes: ResMut<Assets<Mesh>>,
    mut images: ResMut<Assets<Image>>,
    mut materials: ResMut<Assets<DepthReliefMaterial>>,
    mut flat_materials: ResMut<Assets<StandardMaterial>>,
    (args, root): (Res<Args>, Res<ReliefAssetRoot>),
) -> Result {
    let placeholders = ReliefTextures::placeholders(&mut images);
    // Bevy's parallax twins read the same surfaces as depth maps (made here on the CPU; the
    // relief materials get theirs from the bakes).
    let rocks_path = root.0.join(ROCKS);
    let rocks_field = load::load(&rocks_path, Convention::Height)?;
    let bricks_field = Builtin::Bricks.build(256);
    let rocks_depth = images.add(parallax_depth_image(&rocks_field));
    let bricks_depth = images.add(parallax_depth_image(&bricks_field));
    let mut relief = |color: Color, depth: Handle<Image>| {
        let base = StandardMaterial {
            base_color: color,
            perceptual_roughness: 0.85,
            ..default()
        };
        let relief = materials.add(DepthReliefMaterial {
            base: base.clone(),
            extension: DepthReliefExtension::new(methods()[0], DEPTH_SCALE, &placeholders),
        });
        let parallax = BEVY_PARALLAX
            .iter()
            .map(|(_, method)| {
                flat_materials.add(StandardMaterial {
                    depth_map: Some(depth.clone()),
                    parallax_depth_scale: DEPTH_SCALE,
                    parallax_mapping_method: *method,
                    max_parallax_layer_count: 16.0,
                    ..base.clone()
                })
            })
            .collect();
        FlatTwin {
            flat: flat_materials.add(base),
            relief,
            parallax,
        }
    };
    let rocks = relief(Color::srgb(0.78, 0.74, 0.68), rocks_depth);
    let bricks = relief(Color::srgb(0.80, 0.52, 0.38), bricks_depth);
    commands.insert_resource(Reliefs(vec![rocks.relief.clone(), bricks.relief.clone()]));

    // The rocks from the asset folder: baked once, then read from gray_rocks_disp_512.drdm.
    commands.spawn((
        Mesh3d(meshes.add(tiled_plane(3.0)?)),
        MeshMaterial3d(rocks.relief.clone()),
        rocks,
        BakeRelief::new(server.load(ROCKS), DEPTH_SCALE),
        Baker,
    ));
    // The teapot with depthrelief's built-in bricks, a height image made in code (stored as
    // depth, R32Float; not cached, it has no file).
    let mut bricks_image = height_image(&bricks_field);
    bricks_image.asset_usage = RenderAssetUsages::default();
    let mut bake = BakeRelief::new(images.add(bricks_image), DEPTH_SCALE);
    bake.convention = Convention::Depth;
    commands.spawn((
        Mesh3d(meshes.add(teapot_mesh(12))),
        MeshMaterial3d(bricks.relief.clone()),
        bricks,
        bake,
        Baker,
        Transform::from_xyz(0.35, 0.5, -0.2),
    ));
    // The light 60° from the zenith, so the rocks shadow each other. Its depth bias is the
    // relief's own scale, not Bevy's default (0.02 world units, a fifth of this relief's
    // depth, which would light the rocks' shadowed flanks): a fiftieth of the relief's depth
    // along the light ray (`depthrelief_bake::shadow::SHADOW_TOLERANCE`). The cascades end
    // where the scene does, so the shadow map's texels stay below the height map's.
    let (theta, azimuth) = (60f32.to_radians(), 35f32.to_radians());
    let toward = Vec3::new(
        theta.sin() * azimuth.cos(),
        theta.cos(),
        theta.sin() * azimuth.sin(),
    );
    commands.insert_resource(DirectionalLightShadowMap { size: 4096 });
    commands.spawn((
        DirectionalLight {
            illuminance: 8000.0,
            shadow_maps_enabled: true,
            shadow_depth_bias: SHADOW_TOLERANCE * DEPTH_SCALE / theta.cos(),
            shadow_normal_bias: 0.6,
            ..default()
        },
        CascadeShadowConfigBuilder {
            num_cascades: 2,
            maximum_distance: 8.0,
            first_cascade_far_bound: 3.0,
            ..default()
        }
        .build(),
        Transform::default().looking_to(-toward, Vec3::Y),
    ));
    let mut camera = commands.spawn((
        Camera3d::default(),
        Transform::from_xyz(-0.6, 1.45, 2.3).looking_at(Vec3::new(0.05, 0.25, 0.0), Vec3::Y),
    ));
    if args.prepass {
        camera.insert((DepthPrepass, NormalPrepass));
    }
    commands.insert_resource(GlobalAmbientLight {
        brightness: 250.0,
        ..default()
    });
    Ok(())
}

fn keys(input: Res<ButtonInput<KeyCode>>, mut choice: ResMut<Choice>, args: Res<Args>) {
    if args.bench.is_some() {
        return;
    }
    if input.just_pressed(KeyCode::KeyM) || input.just_pressed(KeyCode::Space) {
        choice.method = (choice.method + 1) % (methods().len() + BEVY_PARALLAX.len());
    }
    if input.just_pressed(KeyCode::KeyH) {
        choice.display = (choice.display + 1) % 4;
    }
    if input.just_pressed(KeyCode::KeyL) {
        choice.lod = !choice.lod;
    }
}

const DISPLAYS: [ReliefDisplay; 4] = [
    ReliefDisplay::Shaded,
    ReliefDisplay::AllFetches,
    ReliefDisplay::HeightFetches,
    ReliefDisplay::DepthMapFetches,
];

fn apply_choice(
    mut commands: Commands,
    (choice, args, reliefs): (Res<Choice>, Res<Args>, Res<Reliefs>),
    twins: Query<(Entity, &FlatTwin)>,
    mut materials: ResMut<Assets<DepthReliefMaterial>>,
    mut window: Single<&mut Window>,
    mut on_meshes: Local<Option<Shown>>,
) {
    if !choice.is_changed() && twins.iter().count() > 0 && on_meshes.is_some() {
        return;
    }
    let shown = if choice.flat {
        Shown::Flat
    } else {
        Shown::of_choice(choice.method)
    };
    // The mesh's material: the relief (whose method changes below) or Bevy's parallax twin.
    let want = match shown {
        Shown::Method(_) => Shown::Method(0),
        other => other,
    };
    if *on_meshes != Some(want) && twins.iter().count() > 0 {
        put_materials(&mut commands, &twins, want);
        *on_meshes = Some(want);
    }
    let method = match shown {
        Shown::Method(k) => methods()[k],
        _ => methods()[0],
    };
    for handle in &reliefs.0 {
        if let Some(mut m) = materials.get_mut(handle) {
            m.extension.method = method;
            // The fade into the StandardMaterial from a footprint of 4 texels to 16.
            m.extension.lod = choice.lod.then_some(LodParams {
                bias: 0.0,
                fade_start: 2.0,
                fade_width: 2.0,
            });
            m.extension.display = if choice.display == 0 {
                args.display
            } else {
                DISPLAYS[choice.display]
            };
        }
    }
    window.title = format!(
        "depthrelief-bevy: {} ({:?}{}), M: method, H: view, L: footprint-aware",
        shown.label(),
        DISPLAYS[choice.display],
        if choice.lod { ", footprint-aware" } else { "" }
    );
    info!("{}", window.title);
}

fn bake_failed(failed: Query<&ReliefBakeFailed>, mut exit: MessageWriter<AppExit>) {
    for f in &failed {
        error!("the bake failed: {}", f.0);
        exit.write(AppExit::error());
    }
}

/// Counts the frames since every bake arrived.
fn frames_since_bake(baked: &Query<Has<ReliefBaked>, With<Baker>>, n: &mut u32) -> bool {
    if !baked.iter().all(|done| done) {
        return false;
    }
    *n += 1;
    true
}

fn screenshot(
    mut commands: Commands,
    args: Res<Args>,
    baked: Query<Has<ReliefBaked>, With<Baker>>,
    readiness: Res<PipelineReadiness>,
    mut frames: Local<u32>,
    mut taken: Local<bool>,
) {
    let Some(path) = args.screenshot.clone() else {
        return;
    };
    // After the bakes, once the materials' pipelines are compiled (however many frames that
    // takes), one shot.
    if !frames_since_bake(&baked, &mut frames) || *frames < 2 || !readiness.ready() || *taken {
        return;
    }
    *taken = true;
    commands
        .spawn(Screenshot::primary_window())
        .observe(save_to_disk(path))
        .observe(
            |_: On<ScreenshotCaptured>, mut exit: MessageWriter<AppExit>| {
                exit.write(AppExit::Success);
            },
        );
}

/// The series of `--bench`: Bevy's plain `StandardMaterial` on the same meshes (what the frame
/// costs without relief), then three methods of the `M` list.
const BENCH_SERIES: [(&str, Shown); 6] = [
    ("flat StandardMaterial", Shown::Flat),
    ("relief 32 + 6", Shown::Method(0)),
    ("depth maps 32 + 6", Shown::Method(1)),
    ("depthmap-exact", Shown::Method(2)),
    ("Bevy Occlusion 16", Shown::Bevy(0)),
    ("Bevy Relief 5", Shown::Bevy(1)),
];

/// Alternating blocks of the series; the median frame time of each.
#[derive(Default)]
struct Bench {
    frames: u32,
    times: [Vec<f64>; BENCH_SERIES.len()],
    /// The opaque pass's GPU time (timestamp queries), where the device has them.
    pass_times: [Vec<f64>; BENCH_SERIES.len()],
    /// The series whose pipelines are compiled (each drawn once before the timed blocks), and
    /// the frames since the one being prepared was set.
    prepared: usize,
    preparing_frames: u32,
}

/// A relief entity's materials: the relief, its plain `StandardMaterial` twin (the bench's
/// baseline) and its twins with Bevy's parallax ([`BEVY_PARALLAX`]).
#[derive(Component)]
struct FlatTwin {
    flat: Handle<StandardMaterial>,
    relief: Handle<DepthReliefMaterial>,
    parallax: Vec<Handle<StandardMaterial>>,
}

/// Puts the materials of `shown` on every relief entity.
fn put_materials(commands: &mut Commands, twins: &Query<(Entity, &FlatTwin)>, shown: Shown) {
    for (e, twin) in twins {
        let mut e = commands.entity(e);
        e.remove::<MeshMaterial3d<DepthReliefMaterial>>()
            .remove::<MeshMaterial3d<StandardMaterial>>();
        match shown {
            Shown::Flat => e.insert(MeshMaterial3d(twin.flat.clone())),
            Shown::Method(_) => e.insert(MeshMaterial3d(twin.relief.clone())),
            Shown::Bevy(k) => e.insert(MeshMaterial3d(twin.parallax[k].clone())),
        };
    }
}

/// Draws series `which` of [`BENCH_SERIES`]: the plain twins, the relief materials with the
/// series' method, or Bevy's parallax twins.
fn show_series(which: usize, choice: &mut Choice) {
    let shown = BENCH_SERIES[which].1;
    choice.flat = shown == Shown::Flat;
    match shown {
        Shown::Flat => {}
        Shown::Method(k) => choice.method = k,
        Shown::Bevy(k) => choice.method = methods().len() + k,
    }
}

#[allow(clippy::too_many_arguments)]
fn bench(
    args: Res<Args>,
    baked: Query<Has<ReliefBaked>, With<Baker>>,
    mut choice: ResMut<Choice>,
    time: Res<Time<Real>>,
    diagnostics: Res<DiagnosticsStore>,
    readiness: Res<PipelineReadiness>,
    mut state: Local<Bench>,
    mut exit: MessageWriter<AppExit>,
) {
    let Some(block) = args.bench else {
        return;
    };
    if !baked.iter().all(|done| done) {
        return;
    }
    // Every series drawn once first, until its pipelines are compiled: no timed block waits
    // for a compile.
    let n = BENCH_SERIES.len();
    if state.prepared < n {
        let which = state.prepared;
        if state.preparing_frames == 0 {
            show_series(which, &mut choice);
        }
        state.preparing_frames += 1;
        if state.preparing_frames > 2 && readiness.ready() {
            state.prepared += 1;
            state.preparing_frames = 0;
        }
        return;
    }
    state.frames += 1;
    const WARMUP: u32 = 20;
    const SETTLE: u32 = 4;
    const ROUNDS: u32 = 3;
    if state.frames <= WARMUP {
        return;
    }
    let f = state.frames - WARMUP - 1;
    let (b, i) = (f / block, f % block);
    let n = n as u32;
    if b >= ROUNDS * n {
        let med = |v: &[f64]| {
            let mut v = v.to_vec();
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        };
        let ms: Vec<f64> = state.times.iter().map(|t| med(t) * 1e3).collect();
        let pass: Option<Vec<f64>> = state
            .pass_times
            .iter()
            .map(|t| (!t.is_empty()).then(|| med(t) * 1e3))
            .collect();
        println!(
            "bevy frame {}x{}, median of {} frames per series ({ROUNDS} rounds of {n} blocks of {block}, {SETTLE} settling frames dropped per block):",
            args.size.0,
            args.size.1,
            state.times[0].len()
        );
        for (k, ((name, _), t)) in BENCH_SERIES.iter().zip(&ms).enumerate() {
            let p = pass.as_ref().map_or(String::from("n/a"), |p| {
                format!("{:8.2} ms (relief part {:8.2} ms)", p[k], p[k] - p[0])
            });
            println!(
                "  {name:<24} frame {t:8.2} ms (relief part {:8.2} ms)   opaque pass on the GPU {p}",
                t - ms[0]
            );
        }
        if let Some(p) = &pass {
            println!(
                "  opaque pass, relief / depth maps {:.3} (relief parts {:.3}); relief / depthmap-exact {:.3} (relief parts {:.3})",
                p[1] / p[2],
                (p[1] - p[0]) / (p[2] - p[0]),
                p[1] / p[3],
                (p[1] - p[0]) / (p[3] - p[0]),
            );
        }
        println!(
            "  ratio relief / depth maps: frame {:.3}, relief part {:.3}; relief / depthmap-exact: frame {:.3}, relief part {:.3}",
            ms[1] / ms[2],
            (ms[1] - ms[0]) / (ms[2] - ms[0]),
            ms[1] / ms[3],
            (ms[1] - ms[0]) / (ms[3] - ms[0]),
        );
        exit.write(AppExit::Success);
        return;
    }
    let which = (b % n) as usize;
    if i == 0 {
        show_series(which, &mut choice);
    } else if i >= SETTLE {
        let dt = time.delta().as_secs_f64();
        state.times[which].push(dt);
        if let Some(ms) = diagnostics
            .get(&DiagnosticPath::const_new(
                "render/main_opaque_pass_3d/elapsed_gpu",
            ))
            .and_then(|d| d.value())
        {
            state.pass_times[which].push(ms / 1e3);
        }
    }
}
