//! The viewer's state and its egui UI, shared by the `viewer` example (`main.rs`) and its
//! egui_kittest tests (`tests/viewer.rs` includes this module with `#[path]`).
//!
//! [`Viewer::ui`] draws the whole window: settings on the left, statistics on the right, the
//! 3D view (one side, or two methods side by side with the same camera: a baseline on the left,
//! an accelerated method on the right, any of [`MethodChoice::ALL`] on either) in the middle.
//! The relief is drawn on the device egui draws with (eframe's or the harness's) into a
//! [`view::SideView`] whose colour egui shows as a texture; bakes, the baked AO, the cone maps
//! and error maps run in [`jobs`] on their own threads, so the window never waits for them.

#[path = "../../common/args.rs"]
#[allow(dead_code)]
pub mod args;
pub mod camera;
pub mod jobs;
pub mod legend;
pub mod view;

use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context as _, Result};
use args::{default_oversample, HeightSource};
use camera::{Orbit, SceneChoice};
use depthrelief::bake::{
    ao::{AoParams, BakedAo},
    baked::{ConeGenerator, ConeKind, ConeMap, MinPyramid, SafeStarts},
    builtin::Builtin,
    directions::PolarChoice,
    format::{self, FormatError},
    heatmap,
    load::{self, Convention},
    methods::{
        ConeParams, DepthMapExactParams, DepthMapParams, MaxMipParams, Method, PomParams,
        ReliefParams, StartFilter,
    },
    metrics::{self, ErrorStats, PixelError},
    record::RayRecord,
    shade, Bake, BakeError, BitDepth, DepthMapSet, HeightField,
};
use depthrelief::render::{
    set_camera, uniforms::AoMode, uniforms::ShadowMode, AoTexture, ConeTexture, DepthMapTexture,
    Display, GpuContext, HeightTexture, MaterialTextures, MeshBuffers, PyramidTexture,
    ReliefMaterial, ReliefRenderer, ReliefUniforms,
};
use egui::{Color32, RichText};
use jobs::{Job, Poll};
use rayon::prelude::*;
use view::{EguiRenderer, FrameStats, SideView};

/// The top of the error heatmap's scale, texels from the exact hit.
pub const ERROR_SCALE_TEXELS: f32 = 4.0;

/// The title of the fetch heatmap's legend (height fetches).
pub const LEGEND_HEIGHT_FETCHES: &str = "height fetches / pixel";
/// The title of the fetch heatmap's legend (depth-map fetches).
pub const LEGEND_DEPTHMAP_FETCHES: &str = "depth-map fetches / pixel";
/// The title of the fetch heatmap's legend counting the second counter where only `maxmip`
/// reads baked data: the min-pyramid blocks it read.
pub const LEGEND_PYRAMID_FETCHES: &str = "pyramid-block fetches / pixel";
/// The title of the fetch heatmap's legend (the shadow ray's fetches).
pub const LEGEND_SHADOW_FETCHES: &str = "shadow-ray fetches / pixel";
/// The start of the baked AO job's progress text.
pub const BAKED_AO_JOB: &str = "computing baked AO";
/// The start of the safe-start job's progress text (`depthmap-exact`).
pub const STARTS_JOB: &str = "baking the safe starts";
/// The start of a cone-map job's progress text (followed by the kind: `building the
/// conservative cone map`, `building the relaxed cone map`).
pub const CONE_MAP_JOB: &str = "building the";
/// The title of the error heatmap's legend.
pub const LEGEND_ERROR: &str = "distance from the exact hit, texels";

/// A relief method of the GPU renderer. Adding one: a variant here, its name and counter
/// label below, its parameters in [`Settings::method_of`] (and a control in the settings
/// panel); the menus, the flags and the sides take it from [`MethodChoice::ALL`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MethodChoice {
    /// Relief mapping (linear then binary search).
    Relief,
    /// Parallax occlusion mapping.
    Pom,
    /// The paper's depth-map method.
    Depthmap,
    /// Ours: the safe start of the ray's direction cell, then the exact pyramid walk (exact).
    DepthmapExact,
    /// Maximum-mipmap tracing through the min pyramid (exact).
    Maxmip,
    /// Conservative cone stepping (Dummer 2006; Bán et al.'s minimum step unless turned off)
    /// over the conservative cone map, then binary search.
    Cone,
    /// Relaxed cone stepping (Policarpo & Oliveira 2007) over the relaxed cone map, then
    /// binary search.
    RelaxedCone,
}

impl MethodChoice {
    /// Every method, in menu order.
    pub const ALL: [MethodChoice; 7] = [
        MethodChoice::Relief,
        MethodChoice::Pom,
        MethodChoice::Depthmap,
        MethodChoice::DepthmapExact,
        MethodChoice::Maxmip,
        MethodChoice::Cone,
        MethodChoice::RelaxedCone,
    ];

    /// `relief`, `pom`, `depthmap`, `depthmap-exact`, `maxmip`, `cone` or `relaxed-cone` (as
    /// `--method`).
    pub fn name(self) -> &'static str {
        match self {
            MethodChoice::Relief => "relief",
            MethodChoice::Pom => "pom",
            MethodChoice::Depthmap => "depthmap",
            MethodChoice::DepthmapExact => "depthmap-exact",
            MethodChoice::Maxmip => "maxmip",
            MethodChoice::Cone => "cone",
            MethodChoice::RelaxedCone => "relaxed-cone",
        }
    }

    /// What the frame's second fetch counter (`depthmap_fetches`, the reads of baked data)
    /// counts for this method: `depth-map` (depthmap), `pyramid-block` (maxmip),
    /// `safe-start + pyramid-block` (depthmap-exact: one safe start, then blocks); `None` where
    /// it stays 0: relief and POM read no baked data, and the cone methods count each fetch of
    /// their cone texture (depth and ratio in one texel) as a height fetch (`docs/method.md`
    /// §5).
    pub fn baked_fetches(self) -> Option<&'static str> {
        match self {
            MethodChoice::Relief
            | MethodChoice::Pom
            | MethodChoice::Cone
            | MethodChoice::RelaxedCone => None,
            MethodChoice::Depthmap => Some("depth-map"),
            MethodChoice::Maxmip => Some("pyramid-block"),
            MethodChoice::DepthmapExact => Some("safe-start + pyramid-block"),
        }
    }

    /// The names of every method, comma-separated.
    pub fn names() -> String {
        Self::ALL.map(Self::name).join(", ")
    }

    /// The method named `s`.
    pub fn parse(s: &str) -> Result<Self, String> {
        Self::ALL
            .into_iter()
            .find(|m| m.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| format!("'{s}' is not a method ({})", Self::names()))
    }
}

/// What the second fetch counter counts over the sides showing `methods`: each method's
/// [`MethodChoice::baked_fetches`], distinct, in menu order, joined with ` / ` (`depth-map`
/// when none reads baked data, where the counter is 0).
pub fn baked_fetch_label(methods: &[MethodChoice]) -> String {
    let mut labels: Vec<&'static str> = Vec::new();
    let shown = MethodChoice::ALL
        .into_iter()
        .filter(|m| methods.contains(m));
    for l in shown.filter_map(MethodChoice::baked_fetches) {
        if !labels.contains(&l) {
            labels.push(l);
        }
    }
    if labels.is_empty() {
        "depth-map".to_owned()
    } else {
        labels.join(" / ")
    }
}

/// What the view shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ViewMode {
    /// The shaded relief.
    Shaded,
    /// A heatmap of fetches per pixel.
    Heatmap,
    /// A heatmap of the distance from the exact hit (computed on the CPU).
    Error,
    /// The depth-map browser.
    DepthMaps,
}

impl ViewMode {
    /// The radio button's label.
    pub fn label(self) -> &'static str {
        match self {
            ViewMode::Shaded => "Shaded",
            ViewMode::Heatmap => "Fetch heatmap",
            ViewMode::Error => "Error vs exact",
            ViewMode::DepthMaps => "Depth maps",
        }
    }
}

/// Which fetches the heatmap counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CountKind {
    /// Height-map fetches.
    Height,
    /// Depth-map fetches.
    DepthMap,
    /// The shadow ray's fetches (height and depth-map together, from the light record; 0
    /// with shadows off).
    Shadow,
}

impl CountKind {
    /// Every kind, in menu order.
    pub const ALL: [CountKind; 3] = [CountKind::Height, CountKind::DepthMap, CountKind::Shadow];

    /// The kind named `s` (`height`, `depthmap` or `shadow`, as `--count`).
    pub fn parse(s: &str) -> Result<Self, String> {
        match s {
            "height" => Ok(CountKind::Height),
            "depthmap" => Ok(CountKind::DepthMap),
            "shadow" => Ok(CountKind::Shadow),
            _ => Err("expected height, depthmap or shadow".into()),
        }
    }

    /// The radio button's label with the sides showing `methods`: the second counter is
    /// named after what they read ([`baked_fetch_label`]: `depth-map`, `pyramid-block`, or
    /// both).
    pub fn label(self, methods: &[MethodChoice]) -> String {
        match self {
            CountKind::Height => "height".to_owned(),
            CountKind::DepthMap => baked_fetch_label(methods),
            CountKind::Shadow => "shadow".to_owned(),
        }
    }

    /// The title of its legend with the sides showing `methods` ([`LEGEND_DEPTHMAP_FETCHES`],
    /// [`LEGEND_PYRAMID_FETCHES`] or, with both kinds of sides, both names).
    pub fn legend(self, methods: &[MethodChoice]) -> String {
        match self {
            CountKind::Height => LEGEND_HEIGHT_FETCHES.to_owned(),
            CountKind::DepthMap => match baked_fetch_label(methods).as_str() {
                "depth-map" => LEGEND_DEPTHMAP_FETCHES.to_owned(),
                "pyramid-block" => LEGEND_PYRAMID_FETCHES.to_owned(),
                both => format!("{both} fetches / pixel"),
            },
            CountKind::Shadow => LEGEND_SHADOW_FETCHES.to_owned(),
        }
    }

    /// The display of the renderer that draws it.
    pub fn display(self) -> Display {
        match self {
            CountKind::Height => Display::HeightFetches,
            CountKind::DepthMap => Display::DepthMapFetches,
            CountKind::Shadow => Display::ShadowFetches,
        }
    }
}

/// The bake's parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BakeSettings {
    /// Azimuth bins.
    pub azimuth: u32,
    /// Polar bins.
    pub polar: u32,
    /// Stored map side R.
    pub resolution: u32,
    /// Oversampled side.
    pub oversample: u32,
    /// Bits per texel.
    pub bits: BitDepth,
}

impl BakeSettings {
    /// The bake of these settings at `depth_scale`.
    pub fn bake(&self, depth_scale: f32) -> Bake {
        Bake::new(depth_scale)
            .directions(self.azimuth, self.polar)
            .resolution(self.resolution)
            .oversample(self.oversample)
            .bits(self.bits)
    }

    /// The settings a set was baked with.
    pub fn of(set: &DepthMapSet) -> Self {
        Self {
            azimuth: set.directions.azimuth,
            polar: set.directions.polar,
            resolution: set.resolution,
            oversample: set.oversample,
            bits: set.bits,
        }
    }
}

/// Everything the user sets in the window.
#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// The method of the single view.
    pub method: MethodChoice,
    /// The baseline (left side) of the split view.
    pub baseline: MethodChoice,
    /// The accelerated method (right side) of the split view.
    pub accelerated: MethodChoice,
    /// What the view shows.
    pub view: ViewMode,
    /// Baseline and accelerated side by side.
    pub split: bool,
    /// What the fetch heatmap counts.
    pub count: CountKind,
    /// The heatmap's top follows the largest count.
    pub heatmap_auto: bool,
    /// The heatmap's top, fetches.
    pub heatmap_max: u32,
    /// Linear steps (relief, depthmap).
    pub linear: u32,
    /// Binary steps (relief, depthmap).
    pub binary: u32,
    /// POM layers at grazing incidence.
    pub layers: u32,
    /// Maximum-mipmap tracing and depthmap-exact: the most iterations (fetches) per ray.
    pub max_iterations: u32,
    /// Both cone methods: the most cone steps before the binary search (`binary` halvings).
    pub cone_steps: u32,
    /// Both cone methods: Bán et al.'s minimum step to the next cell border.
    pub cone_min_step: bool,
    /// The generator of the relaxed cone map (changing it builds the map again).
    pub cone_generator: ConeGenerator,
    /// Depth-map method on relief's sample grid.
    pub grid_aligned: bool,
    /// Depth-map method: nearest polar bin instead of the paper's zenith side.
    pub polar_nearest: bool,
    /// Depth-map method: the bracket start (shallowest over the four directions around the
    /// view) instead of the paper's single bin.
    pub bracket_start: bool,
    /// Curved silhouettes (every method but the exact reference): the ray bends with the
    /// mesh's curvature and leaves the shell near the outline.
    pub silhouettes: bool,
    /// Relief depth in uv units.
    pub depth_scale: f32,
    /// Read height-map files as depth (white = deep).
    pub depth_input: bool,
    /// The bake's parameters.
    pub bake: BakeSettings,
    /// Light azimuth, degrees.
    pub light_azimuth: f32,
    /// Light elevation, degrees.
    pub light_elevation: f32,
    /// Self-shadowing of the relief (issue 5's shadow tests).
    pub shadows: ShadowMode,
    /// Ambient occlusion: off, at run time from the depth maps, or the AO texture baked from
    /// them (computed in the background whenever the depth maps change).
    pub ao: AoMode,
    /// Render resolution relative to the view's pixels.
    pub render_scale: f32,
    /// Draw every frame (to keep measuring GPU time) instead of on change only.
    pub continuous: bool,
}

impl Settings {
    /// The method `m` with the current parameters.
    pub fn method_of(&self, m: MethodChoice) -> Method {
        match m {
            MethodChoice::Relief => Method::Relief(ReliefParams {
                linear: self.linear,
                binary: self.binary,
            }),
            MethodChoice::Pom => Method::Pom(PomParams {
                max_layers: self.layers as f32,
            }),
            MethodChoice::Depthmap => Method::DepthMap(DepthMapParams {
                linear: self.linear,
                binary: self.binary,
                grid_aligned: self.grid_aligned,
                start_filter: if self.bracket_start {
                    StartFilter::Bracket
                } else {
                    StartFilter::Single
                },
                polar_choice: if self.polar_nearest {
                    PolarChoice::Nearest
                } else {
                    PolarChoice::ZenithSide
                },
            }),
            MethodChoice::DepthmapExact => Method::DepthMapExact(DepthMapExactParams {
                max_iterations: self.max_iterations,
            }),
            MethodChoice::Maxmip => Method::MaxMip(MaxMipParams {
                max_iterations: self.max_iterations,
            }),
            MethodChoice::Cone => Method::Cone(self.cone_params()),
            MethodChoice::RelaxedCone => Method::RelaxedCone(self.cone_params()),
        }
    }

    /// The parameters of both cone methods: the cone steps, the binary steps (shared with
    /// relief and depthmap, as `render --binary`) and the minimum step.
    pub fn cone_params(&self) -> ConeParams {
        ConeParams {
            max_steps: self.cone_steps,
            binary: self.binary,
            min_step: self.cone_min_step,
        }
    }

    /// The generator the cone map of `kind` is built with: the chosen one for relaxed cones;
    /// conservative cones have one.
    pub fn cone_generator_of(&self, kind: ConeKind) -> ConeGenerator {
        match kind {
            ConeKind::Conservative => ConeGenerator::Exact,
            ConeKind::Relaxed => self.cone_generator,
        }
    }

    /// The kinds of cone map the sides read, each once, conservative first.
    pub fn cone_kinds_shown(&self) -> Vec<ConeKind> {
        let shown: Vec<ConeKind> = self
            .side_methods()
            .into_iter()
            .filter_map(|m| self.method_of(m).cone_kind())
            .collect();
        CONE_KINDS
            .into_iter()
            .filter(|k| shown.contains(k))
            .collect()
    }

    /// The methods of the sides, left to right.
    pub fn side_methods(&self) -> Vec<MethodChoice> {
        if self.split {
            vec![self.baseline, self.accelerated]
        } else {
            vec![self.method]
        }
    }
}

/// How the viewer starts (the command line, or a test).
#[derive(Clone, Debug)]
pub struct Options {
    /// The scene.
    pub scene: SceneChoice,
    /// The height map.
    pub height: HeightSource,
    /// Read the height-map file as depth.
    pub depth_input: bool,
    /// Relief depth in uv units.
    pub depth_scale: f32,
    /// Method of the single view.
    pub method: MethodChoice,
    /// Baseline (left side) of the split view.
    pub baseline: MethodChoice,
    /// Accelerated method (right side) of the split view.
    pub accelerated: MethodChoice,
    /// The view angles, or the scene's default.
    pub view: Option<(f32, f32)>,
    /// What the view shows.
    pub display: ViewMode,
    /// Split view.
    pub split: bool,
    /// Linear steps.
    pub linear: u32,
    /// Binary steps.
    pub binary: u32,
    /// POM layers.
    pub layers: u32,
    /// Maximum-mipmap tracing's iteration cap.
    pub max_iterations: u32,
    /// The cone methods' cone steps.
    pub cone_steps: u32,
    /// The cone methods' minimum step.
    pub cone_min_step: bool,
    /// The relaxed cone map's generator.
    pub cone_generator: ConeGenerator,
    /// Grid-aligned depth-map search.
    pub grid_aligned: bool,
    /// The bracket start of the depth-map method.
    pub bracket_start: bool,
    /// The bake.
    pub bake: BakeSettings,
    /// A bake file to use instead of baking.
    pub bake_file: Option<PathBuf>,
    /// Render scale, or the default (1, or 0.5 on a CPU adapter).
    pub render_scale: Option<f32>,
    /// A fixed heatmap top instead of the automatic one.
    pub heatmap_max: Option<u32>,
    /// What the fetch heatmap counts.
    pub count: CountKind,
    /// The light: azimuth and polar angle from +Y, degrees (as `render --light`).
    pub light: (f32, f32),
    /// Self-shadowing.
    pub shadows: ShadowMode,
    /// Ambient occlusion (off, run-time or baked).
    pub ao: AoMode,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            scene: SceneChoice::Sphere,
            height: HeightSource::Builtin(Builtin::Pyramids),
            depth_input: false,
            depth_scale: 0.1,
            method: MethodChoice::Depthmap,
            baseline: MethodChoice::Relief,
            accelerated: MethodChoice::Depthmap,
            view: None,
            display: ViewMode::Shaded,
            split: false,
            linear: 32,
            binary: 6,
            layers: 16,
            max_iterations: MaxMipParams::default().max_iterations,
            cone_steps: ConeParams::default().max_steps,
            cone_min_step: ConeParams::default().min_step,
            cone_generator: ConeGenerator::Exact,
            grid_aligned: false,
            bracket_start: false,
            bake: BakeSettings {
                azimuth: 32,
                polar: 16,
                resolution: 32,
                oversample: default_oversample(32),
                bits: BitDepth::Eight,
            },
            bake_file: None,
            render_scale: None,
            heatmap_max: None,
            count: CountKind::Height,
            light: (
                shade::DEFAULT_LIGHT_AZIMUTH_DEG,
                90.0 - shade::DEFAULT_LIGHT_ELEVATION_DEG,
            ),
            shadows: ShadowMode::Off,
            ao: AoMode::Off,
        }
    }
}

/// The error map of one side, against the exact intersector.
struct SideErrors {
    stats: ErrorStats,
    texture: egui::TextureHandle,
}

/// The error maps of the sides, for one rendered frame.
struct ErrorView {
    frame_gen: u64,
    sides: Vec<SideErrors>,
}

/// The result of an error job: per side, the pixels' errors and the frame size.
type ErrorOutcome = Vec<(Vec<Option<PixelError>>, u32, u32)>;

/// The result of a bake job.
type BakeOutcome = (Result<DepthMapSet, BakeError>, f64);

/// The result of a baked-AO job: the texture's values and the milliseconds it took.
type AoOutcome = (Result<BakedAo, BakeError>, f64);

/// The result of a safe-start job: the starts and the milliseconds they took.
type StartsOutcome = (Result<SafeStarts, BakeError>, f64);

/// The safe starts in use (`depthmap-exact`), baked in a job from the depth maps' grid.
struct StartsInfo {
    /// The depth maps (`Viewer::maps_gen`) whose grid (directions, resolution, bits) they share.
    maps_gen: u64,
    /// The starts, for the uniforms.
    starts: Arc<SafeStarts>,
    /// How long they took, milliseconds.
    ms: f64,
}

/// The baked AO texture in use.
struct BakedAoInfo {
    /// The depth maps (`Viewer::maps_gen`) it was computed from.
    maps_gen: u64,
    /// Its size, texels.
    size: (u32, u32),
    /// How long it took, milliseconds.
    ms: f64,
}

/// The min pyramid of the height map in use (`maxmip`), built on the UI thread whenever the
/// height map changes (a few ms at 512²).
struct PyramidData {
    /// The pyramid.
    pyramid: MinPyramid,
    /// Its texture (binding 4), or a dummy where the device refused it (`upload_error`).
    texture: PyramidTexture,
    /// Why the pyramid could not be uploaded (its level 0, the cells padded to a power of two,
    /// larger than the device's textures): maxmip cannot be drawn, the other methods can.
    upload_error: Option<String>,
    /// How long building it took, milliseconds.
    ms: f64,
}

impl PyramidData {
    /// Builds the pyramid of `field` and uploads it.
    ///
    /// # Errors
    /// Only when even the dummy texture is refused (a device that cannot draw anything).
    fn build(gpu: &GpuContext, field: &HeightField) -> Result<Self> {
        let t = Instant::now();
        let pyramid = MinPyramid::build(field);
        let ms = t.elapsed().as_secs_f64() * 1e3;
        let (texture, upload_error) = match PyramidTexture::new(&gpu.device, &gpu.queue, &pyramid) {
            Ok(t) => (t, None),
            Err(e) => (
                PyramidTexture::dummy(&gpu.device)?,
                Some(format!("the min pyramid (maxmip) cannot be uploaded: {e}")),
            ),
        };
        Ok(Self {
            pyramid,
            texture,
            upload_error,
            ms,
        })
    }
}

/// The two kinds of cone map, in the order of the viewer's cone slots.
pub const CONE_KINDS: [ConeKind; 2] = [ConeKind::Conservative, ConeKind::Relaxed];

/// The index of `kind` in [`CONE_KINDS`].
fn cone_index(kind: ConeKind) -> usize {
    match kind {
        ConeKind::Conservative => 0,
        ConeKind::Relaxed => 1,
    }
}

/// What a cone map is built for: the height map (`Viewer::height_gen`) and the generator.
type ConeKey = (u64, ConeGenerator);

/// The result of a cone-map job: the map and the milliseconds it took.
type ConeOutcome = (ConeMap, f64);

/// A cone map of the height map in use, on the device, with the material that binds it: a
/// material binds one cone texture, so `cone` and `relaxed-cone` side by side draw with two.
struct ConeData {
    /// What it was built for.
    key: ConeKey,
    /// The map.
    map: ConeMap,
    /// Its texture (binding 5).
    texture: ConeTexture,
    /// The material over [`Textures::bound`] with this cone texture.
    material: ReliefMaterial,
    /// How long building it took, milliseconds.
    ms: f64,
}

/// One kind of cone map: the one in use, the background job building the next one (0.05 s to
/// a few seconds at 256² to 512²: built only when a side shows a method of this kind, again
/// when the height map or the relaxed generator changes).
#[derive(Default)]
struct ConeSlot {
    /// The map in use (none before the first build, and after the height map changed).
    data: Option<ConeData>,
    /// The running job and what it builds for.
    job: Option<(ConeKey, Job<ConeOutcome>)>,
    /// What the last job finished for (installed or failed), so a failure is not retried.
    done: Option<ConeKey>,
    /// How many maps of this kind were installed.
    generation: u64,
    /// Why the last map built could not be uploaded (too large for the device).
    upload_error: Option<String>,
}

/// Every texture the material binds (one per binding of [`MaterialTextures`]), each replaced
/// when what it holds changes.
struct Textures {
    /// The height map in use.
    height: HeightTexture,
    /// The depth maps in use (a dummy until the first bake or loaded bake).
    maps: DepthMapTexture,
    /// The baked AO texture (a dummy until the first baked AO is done).
    ao: AoTexture,
    /// The min pyramid of the height map in use (`maxmip`).
    pyramid: PyramidData,
    /// The dummy cone texture of the material of the methods without cones (each cone map
    /// has its own material, [`ConeData`]).
    no_cones: ConeTexture,
    /// The safe starts of `depthmap-exact` (a dummy, read as start 0, until the first job is
    /// done: the walk is then exact from the entry).
    safe_starts: DepthMapTexture,
}

impl Textures {
    /// The textures for [`ReliefRenderer::bind_textures`]; a change binds a new material over
    /// these with the one it replaces (`MaterialTextures { maps: &new, ..tex.bound() }`). Its
    /// cone texture is the dummy.
    fn bound(&self) -> MaterialTextures<'_> {
        MaterialTextures {
            height: &self.height,
            maps: &self.maps,
            ao: &self.ao,
            pyramid: &self.pyramid.texture,
            cones: &self.no_cones,
            safe_starts: &self.safe_starts,
        }
    }
}

/// The materials of a change: the one of the methods without cones, and one per cone map in
/// use (the order of [`CONE_KINDS`]).
type Materials = (ReliefMaterial, [Option<ReliefMaterial>; 2]);

/// The depth-map browser's state.
struct Browser {
    azimuth_bin: u32,
    polar_bin: u32,
    texture: Option<(u64, u32, egui::TextureHandle)>,
}

/// The viewer.
pub struct Viewer {
    gpu: GpuContext,
    egui: EguiRenderer,
    renderer: ReliefRenderer,
    scene: SceneChoice,
    bounds: (glam::Vec3, glam::Vec3),
    mesh: MeshBuffers,
    height: HeightSource,
    field: Arc<HeightField>,
    maps: Option<Arc<DepthMapSet>>,
    maps_gen: u64,
    maps_from: String,
    /// Every texture bound in `material`.
    tex: Textures,
    /// What `tex.ao` holds, once a baked AO is done.
    baked_ao: Option<BakedAoInfo>,
    /// How many times the pyramid was built (once per height map).
    pyramid_gen: u64,
    /// How many height maps were used (the cone maps' [`ConeKey`]).
    height_gen: u64,
    /// The cone maps, conservative and relaxed ([`CONE_KINDS`]).
    cones: [ConeSlot; 2],
    /// The depth maps the last baked-AO job finished for (done or failed), so a failure is
    /// not retried for the same maps.
    ao_done_gen: u64,
    /// The running baked-AO job and the depth maps it works from.
    ao_job: Option<(u64, Job<AoOutcome>)>,
    /// The safe starts in use, once a job is done.
    starts: Option<StartsInfo>,
    /// The depth maps the last safe-start job finished for (done or failed).
    starts_done_gen: u64,
    /// The running safe-start job and the depth maps whose grid it bakes.
    starts_job: Option<(u64, Job<StartsOutcome>)>,
    material: ReliefMaterial,
    /// What the user set.
    pub settings: Settings,
    orbit: Orbit,
    sides: Vec<SideView>,
    side_stats: Vec<FrameStats>,
    dirty: bool,
    frame_gen: u64,
    bake_job: Option<Job<BakeOutcome>>,
    bake_pending: bool,
    error_job: Option<(u64, Job<ErrorOutcome>)>,
    errors: Option<ErrorView>,
    browser: Browser,
    messages: Vec<String>,
    dialog: Option<Receiver<Option<PathBuf>>>,
    dialog_opened: Option<Instant>,
    path_input: String,
    frames_rendered: u64,
}

/// The wgpu setup of the viewer's device, for eframe and for the test harness: the primary
/// backends (Vulkan, Metal, DX12; the GL backend cannot render the ray record), the adapter's
/// own limits (depth-map arrays need more layers than wgpu's defaults) and timestamp queries
/// where the adapter has them.
pub fn wgpu_setup() -> egui_wgpu::WgpuSetup {
    let mut setup = egui_wgpu::WgpuSetupCreateNew::without_display_handle();
    setup.instance_descriptor.backends =
        wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY);
    setup.device_descriptor = Arc::new(|adapter: &wgpu::Adapter| {
        let wanted =
            wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS;
        let available = adapter.features();
        let required_features = if available.contains(wgpu::Features::TIMESTAMP_QUERY) {
            available & wanted
        } else {
            wgpu::Features::empty()
        };
        wgpu::DeviceDescriptor {
            label: Some("depthrelief viewer"),
            required_features,
            required_limits: adapter.limits(),
            ..Default::default()
        }
    });
    egui_wgpu::WgpuSetup::CreateNew(setup)
}

/// The message of a failed GPU start.
pub const NO_ADAPTER_HINT: &str = "no usable GPU adapter (Vulkan, Metal or DX12 that can render to Rgba32Float); install lavapipe with `apt-get install -y mesa-vulkan-drivers` (Debian/Ubuntu)";

/// Loads the height map of `source`.
fn load_height(source: &HeightSource, depth_input: bool) -> Result<HeightField> {
    match source {
        HeightSource::Builtin(b) => b
            .try_build(b.default_size())
            .with_context(|| format!("height map builtin:{}", b.name())),
        HeightSource::File(path) => {
            let convention = if depth_input {
                Convention::Depth
            } else {
                Convention::Height
            };
            load::load(path, convention).context("height map")
        }
    }
}

/// Reads a bake file made for `field` and `depth_scale`, with a hint at what to change.
fn load_bake(path: &Path, field: &HeightField, depth_scale: f32) -> Result<DepthMapSet> {
    format::load_for(path, field, depth_scale).map_err(|e| {
        let hint = match &e {
            FormatError::Incompatible { source, .. } => match source {
                BakeError::HeightMismatch { .. } => {
                    " (not baked for this height map: load that height map first, or re-bake)"
                        .to_owned()
                }
                BakeError::DepthScaleMismatch { baked, .. } => {
                    format!(" (set the depth scale to {baked} first, or re-bake)")
                }
                _ => String::new(),
            },
            _ => String::new(),
        };
        anyhow::anyhow!("{e}{hint}").context(format!("bake {}", path.display()))
    })
}

/// Checks, on the CPU, what `options` name (the height map, the scene, the bake file), so a
/// bad file stops the viewer before a window opens.
///
/// # Errors
/// The first file that cannot be used, named with its problem.
pub fn check_options(options: &Options) -> Result<()> {
    let field = load_height(&options.height, options.depth_input)?;
    options.scene.mesh()?;
    if let Some(path) = &options.bake_file {
        load_bake(path, &field, options.depth_scale)?;
    }
    Ok(())
}

impl Viewer {
    /// A viewer drawing on `render_state`'s device (eframe's, or the test harness's).
    ///
    /// # Errors
    /// When the adapter cannot run the renderer, or the height map, scene or bake file of
    /// `options` cannot be used (each error names the file and the problem).
    pub fn new(render_state: &egui_wgpu::RenderState, options: Options) -> Result<Self> {
        let gpu = GpuContext {
            instance: render_state.instance.clone(),
            adapter: render_state.adapter.clone(),
            device: render_state.device.clone(),
            queue: render_state.queue.clone(),
        };
        if !gpu
            .adapter
            .get_texture_format_features(wgpu::TextureFormat::Rgba32Float)
            .allowed_usages
            .contains(wgpu::TextureUsages::RENDER_ATTACHMENT)
        {
            anyhow::bail!("{NO_ADAPTER_HINT}");
        }
        let is_cpu = gpu.adapter_info().device_type == wgpu::DeviceType::Cpu;
        let renderer = ReliefRenderer::new(&gpu.device).context("relief renderer")?;
        let field = Arc::new(load_height(&options.height, options.depth_input)?);
        let mesh_cpu = options.scene.mesh()?;
        let mesh = MeshBuffers::new(&gpu.device, &mesh_cpu.vertices, &mesh_cpu.indices)
            .with_context(|| format!("scene {}", options.scene.name()))?;
        let height_tex = HeightTexture::new(&gpu.device, &gpu.queue, &field)?;
        let (maps, maps_from, bake) = match &options.bake_file {
            Some(path) => {
                let set = load_bake(path, &field, options.depth_scale)?;
                let s = BakeSettings::of(&set);
                (Some(Arc::new(set)), path.display().to_string(), s)
            }
            None => (None, String::new(), options.bake),
        };
        let maps_tex = match &maps {
            Some(set) => DepthMapTexture::new(&gpu.device, &gpu.queue, set)?,
            None => DepthMapTexture::dummy(&gpu.device, &gpu.queue)?,
        };
        let tex = Textures {
            height: height_tex,
            maps: maps_tex,
            ao: AoTexture::dummy(&gpu.device)?,
            pyramid: PyramidData::build(&gpu, &field)?,
            no_cones: ConeTexture::dummy(&gpu.device)?,
            safe_starts: DepthMapTexture::dummy(&gpu.device, &gpu.queue)?,
        };
        let pyramid_error = tex
            .pyramid
            .upload_error
            .as_ref()
            .map(|e| format!("height map {}: {e}", options.height.name()));
        let material = renderer.bind_textures(&gpu.device, tex.bound())?;
        let view = options.view.unwrap_or_else(|| options.scene.default_view());
        let settings = Settings {
            method: options.method,
            baseline: options.baseline,
            accelerated: options.accelerated,
            view: options.display,
            split: options.split,
            count: options.count,
            heatmap_auto: options.heatmap_max.is_none(),
            heatmap_max: options.heatmap_max.unwrap_or(64),
            linear: options.linear,
            binary: options.binary,
            layers: options.layers,
            max_iterations: options.max_iterations,
            cone_steps: options.cone_steps,
            cone_min_step: options.cone_min_step,
            cone_generator: options.cone_generator,
            grid_aligned: options.grid_aligned,
            polar_nearest: false,
            bracket_start: options.bracket_start,
            silhouettes: false,
            depth_scale: options.depth_scale,
            depth_input: options.depth_input,
            bake,
            light_azimuth: options.light.0,
            light_elevation: 90.0 - options.light.1,
            shadows: options.shadows,
            ao: options.ao,
            render_scale: options
                .render_scale
                .unwrap_or(if is_cpu { 0.5 } else { 1.0 }),
            continuous: false,
        };
        let path_input = match &options.height {
            HeightSource::File(p) => p.display().to_string(),
            HeightSource::Builtin(_) => String::new(),
        };
        Ok(Self {
            egui: Arc::clone(&render_state.renderer),
            renderer,
            scene: options.scene,
            bounds: mesh_cpu.bounds(),
            mesh,
            height: options.height,
            field,
            bake_pending: maps.is_none(),
            maps,
            maps_gen: 1,
            maps_from,
            tex,
            baked_ao: None,
            pyramid_gen: 1,
            height_gen: 1,
            cones: [ConeSlot::default(), ConeSlot::default()],
            ao_done_gen: 0,
            ao_job: None,
            starts: None,
            starts_done_gen: 0,
            starts_job: None,
            material,
            settings,
            orbit: Orbit::new(view),
            sides: Vec::new(),
            side_stats: Vec::new(),
            dirty: true,
            frame_gen: 0,
            bake_job: None,
            error_job: None,
            errors: None,
            browser: Browser {
                azimuth_bin: 0,
                polar_bin: 0,
                texture: None,
            },
            messages: pyramid_error.into_iter().collect(),
            dialog: None,
            dialog_opened: None,
            path_input,
            frames_rendered: 0,
            gpu,
        })
    }

    /// Whether background work (a bake, a cone map, an error map) is running or waiting to
    /// start, or a frame is still to be drawn.
    pub fn busy(&self) -> bool {
        let jobs = self.bake_job.is_some()
            || self.bake_pending
            || self.error_job.is_some()
            || self.ao_job.is_some()
            || self.starts_job.is_some()
            || self.ao_wanted()
            || self.cones.iter().any(|s| s.job.is_some())
            || CONE_KINDS.into_iter().any(|k| self.cone_wanted(k));
        // Before the first layout there are no sides; after it, `dirty` says whether a frame
        // is still to be drawn (a side waiting for depth maps waits for the bake job).
        let drawing = self.dirty || self.sides.is_empty();
        match self.settings.view {
            ViewMode::DepthMaps => jobs || self.browser.texture.is_none(),
            ViewMode::Error => {
                jobs || drawing
                    || self
                        .errors
                        .as_ref()
                        .is_none_or(|e| e.frame_gen != self.frame_gen)
            }
            ViewMode::Shaded | ViewMode::Heatmap => jobs || drawing,
        }
    }
}

/// What the tests (`tests/viewer.rs`) look at; the example itself does not need it.
#[allow(dead_code)]
impl Viewer {
    /// Frames drawn so far (each side's frame counts once).
    pub fn frames_rendered(&self) -> u64 {
        self.frames_rendered
    }

    /// The error messages shown in the window, oldest first.
    pub fn messages(&self) -> &[String] {
        &self.messages
    }

    /// The name of the height map in use (`builtin:NAME` or the path).
    pub fn height_name(&self) -> String {
        self.height.name()
    }

    /// The figures of each side's last frame.
    pub fn side_stats(&self) -> &[FrameStats] {
        &self.side_stats
    }

    /// The colour of each side's last frame (RGBA8, sRGB) and its size.
    pub fn side_pixels(&self) -> Vec<(u32, u32, Vec<u8>)> {
        self.sides
            .iter()
            .filter_map(|s| s.frame.as_ref())
            .map(|f| (f.width, f.height, f.color_srgb.clone()))
            .collect()
    }

    /// The depth maps in use, if baked or loaded.
    pub fn depth_maps(&self) -> Option<&DepthMapSet> {
        self.maps.as_deref()
    }

    /// The height and depth-map (baked-data) fetches of each side's last frame, per pixel
    /// (`None` off the relief).
    pub fn side_fetches(&self) -> Vec<Vec<Option<(u32, u32)>>> {
        self.sides
            .iter()
            .filter_map(|s| s.frame.as_ref())
            .map(|f| {
                (0..f.hit_d.len())
                    .map(|i| {
                        f.is_relief(i)
                            .then(|| (f.height_fetches(i), f.depthmap_fetches(i)))
                    })
                    .collect()
            })
            .collect()
    }

    /// The shadow-ray fetches of each side's last frame, per pixel (`None` off the relief).
    pub fn side_shadow_fetches(&self) -> Vec<Vec<Option<u32>>> {
        self.sides
            .iter()
            .filter_map(|s| s.frame.as_ref())
            .map(|f| {
                (0..f.hit_d.len())
                    .map(|i| f.is_relief(i).then(|| f.shadow_fetches(i)))
                    .collect()
            })
            .collect()
    }

    /// Whether the baked AO texture in use was computed from the depth maps in use (and so
    /// is drawn with `AoMode::Baked`).
    pub fn baked_ao_current(&self) -> bool {
        self.baked_ao_ready()
    }

    /// Whether a baked-AO job is at work (its thread has not returned yet).
    pub fn baked_ao_job_running(&self) -> bool {
        self.ao_job.as_ref().is_some_and(|(_, j)| j.running())
    }

    /// How many times the depth maps were replaced (each replacement asks for a new baked
    /// AO).
    pub fn maps_generation(&self) -> u64 {
        self.maps_gen
    }

    /// The depth maps the baked AO texture in use was computed from, if any.
    pub fn baked_ao_generation(&self) -> Option<u64> {
        self.baked_ao.as_ref().map(|b| b.maps_gen)
    }

    /// How many times the min pyramid was built (once at the start, once per new height map).
    pub fn pyramid_generation(&self) -> u64 {
        self.pyramid_gen
    }

    /// How many cone maps of `kind` were installed (built in the background and uploaded).
    pub fn cone_generation(&self, kind: ConeKind) -> u64 {
        self.cones[cone_index(kind)].generation
    }

    /// The cone map of `kind` in use, if any.
    pub fn cone_map(&self, kind: ConeKind) -> Option<&ConeMap> {
        self.cones[cone_index(kind)].data.as_ref().map(|d| &d.map)
    }

    /// Whether a cone-map job of `kind` is at work (its thread has not returned yet).
    pub fn cone_job_running(&self, kind: ConeKind) -> bool {
        self.cones[cone_index(kind)]
            .job
            .as_ref()
            .is_some_and(|(_, j)| j.running())
    }

    /// The height map in use.
    pub fn field(&self) -> &HeightField {
        &self.field
    }

    /// The ray record of each side's last frame (its rays, hits and fetch counts).
    pub fn side_records(&self) -> Vec<RayRecord> {
        self.sides
            .iter()
            .filter_map(|s| s.frame.as_ref().map(|f| f.to_ray_record()))
            .collect()
    }

    /// Whether safe starts baked on the grid of the depth maps in use are bound
    /// (`depthmap-exact`; before, it walks exactly from the entry).
    pub fn starts_current(&self) -> bool {
        self.starts_ready()
    }

    /// Whether the min pyramid in use was built from the height map in use.
    pub fn pyramid_current(&self) -> bool {
        self.tex
            .pyramid
            .pyramid
            .check_compatible(&self.field)
            .is_ok()
    }

    /// The error statistics of each side against the exact intersector, once the error view
    /// has run on the frame shown (`None` before).
    pub fn side_errors(&self) -> Option<Vec<ErrorStats>> {
        self.errors
            .as_ref()
            .filter(|e| e.frame_gen == self.frame_gen)
            .map(|e| e.sides.iter().map(|s| s.stats).collect())
    }
}

impl Viewer {
    /// Opens a file as the window does for a dropped file or the file dialog: `.gltf` / `.glb`
    /// become the scene, `.drdm` the depth maps, anything else the height map. A file that
    /// cannot be used leaves everything as it was and adds an error message.
    pub fn open(&mut self, path: &Path) {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        let result = if SceneChoice::is_gltf_path(path) {
            self.set_scene(SceneChoice::Gltf(path.to_path_buf()))
        } else if ext.as_deref() == Some("drdm") {
            self.load_bake_file(path)
        } else {
            self.set_height(
                HeightSource::File(path.to_path_buf()),
                self.settings.depth_input,
            )
        };
        if let Err(e) = result {
            self.report(e);
        }
    }

    /// One line per side: the method, the frame size and the figures of its last frame.
    pub fn summary(&self) -> Vec<String> {
        let methods = self.settings.side_methods();
        let errors = self
            .errors
            .as_ref()
            .filter(|e| e.frame_gen == self.frame_gen);
        let mut lines: Vec<String> = self.sides
            .iter()
            .zip(&self.side_stats)
            .zip(methods.iter().copied())
            .enumerate()
            .filter(|(_, ((side, _), _))| side.frame.is_some())
            .map(|(k, ((side, st), m))| {
                let wrong = errors.and_then(|e| e.sides.get(k)).map_or_else(String::new, |e| {
                    format!(
                        ", wrong surface {:.2} % (mean error {:.3} texels)",
                        100.0 * e.stats.wrong_surface_share,
                        e.stats.mean_err_texels
                    )
                });
                let (w, h) = side.size();
                let ms = side.median_ms().map_or_else(
                    || "-".to_owned(),
                    |ms| format!("{ms:.2} ms ({} frames, {})", side.times.len(), side.timing),
                );
                let shadow = st.shadow.map_or_else(String::new, |(mean, max)| {
                    format!(", shadow fetches mean {mean:.2} max {max}")
                });
                let ao = st
                    .mean_ao
                    .map_or_else(String::new, |a| format!(", mean AO {a:.3}"));
                format!(
                    "{}: {w}x{h}, {} relief px, height fetches mean {:.2} max {}, {} fetches mean {:.2}{shadow}{ao}, GPU {ms}{wrong}",
                    m.name(),
                    st.relief_pixels,
                    st.mean_height,
                    st.max_height,
                    baked_fetch_label(&[m]),
                    st.mean_depthmap
                )
            })
            .collect();
        if methods
            .iter()
            .any(|m| self.settings.method_of(*m).needs_pyramid())
        {
            lines.push(self.pyramid_line());
        }
        if methods
            .iter()
            .any(|m| self.settings.method_of(*m).needs_safe_starts())
        {
            lines.push(self.starts_line());
        }
        for kind in self.settings.cone_kinds_shown() {
            lines.extend(self.cone_line(kind));
        }
        if let Some(b) = self
            .baked_ao
            .as_ref()
            .filter(|_| self.settings.ao == AoMode::Baked && self.baked_ao_ready())
        {
            lines.push(format!(
                "baked AO: {}x{} texels, computed in the viewer in {:.0} ms",
                b.size.0, b.size.1, b.ms
            ));
        }
        lines
    }

    /// The safe starts in use: grid, size and bake time, or the job's state.
    fn starts_line(&self) -> String {
        if let Some((_, job)) = &self.starts_job {
            return format!(
                "safe starts: baking ({:.0} %), exact from the entry meanwhile",
                100.0 * job.fraction()
            );
        }
        match self.starts.as_ref().filter(|_| self.starts_ready()) {
            Some(st) => format!(
                "safe starts: {}x{} cells at {}², {}, baked here in {:.0} ms",
                st.starts.maps.directions.azimuth,
                st.starts.maps.directions.polar,
                st.starts.maps.resolution,
                bytes(st.starts.byte_size()),
                st.ms
            ),
            None => "safe starts: none yet (exact from the entry)".to_owned(),
        }
    }

    /// The min pyramid in use: size, levels and build time.
    fn pyramid_line(&self) -> String {
        let p = &self.tex.pyramid;
        format!(
            "min pyramid: {} ({} levels), built here in {:.1} ms{}",
            bytes(p.pyramid.byte_size()),
            p.pyramid.levels().len(),
            p.ms,
            if p.upload_error.is_some() {
                ", too large for the device"
            } else {
                ""
            }
        )
    }

    /// The cone map of `kind`: size, generator and build time, or its job's progress; `None`
    /// before the first build.
    fn cone_line(&self, kind: ConeKind) -> Option<String> {
        let slot = &self.cones[cone_index(kind)];
        let building = slot
            .job
            .as_ref()
            .map(|(_, j)| format!(", {} ... {:.0} %", j.what, 100.0 * j.fraction()));
        match (&slot.data, building) {
            (Some(d), building) => Some(format!(
                "{} cone map: {} ({}x{} texels, {} generator), built here in {:.0} ms{}",
                kind.name(),
                bytes(d.map.byte_size()),
                d.map.width(),
                d.map.height(),
                d.map.generator().name(),
                d.ms,
                building.unwrap_or_default()
            )),
            (None, Some(building)) => Some(format!("{} cone map: none yet{building}", kind.name())),
            (None, None) => slot
                .upload_error
                .as_ref()
                .map(|_| format!("{} cone map: too large for the device", kind.name())),
        }
    }

    /// Forgets the frame times measured so far (each side's rolling median starts again).
    pub fn clear_times(&mut self) {
        for s in &mut self.sides {
            s.times.clear();
        }
    }

    /// A material over `textures`.
    fn bind(&self, textures: MaterialTextures<'_>) -> Result<ReliefMaterial> {
        self.renderer
            .bind_textures(&self.gpu.device, textures)
            .context("binding the textures")
    }

    /// Every material over `textures` (whose cone texture is the dummy): the one of the methods
    /// without cones, and one per cone map in use over the same textures with its own cone
    /// texture.
    fn bind_all(&self, textures: MaterialTextures<'_>) -> Result<Materials> {
        let base = self.bind(textures)?;
        let mut cones = [None, None];
        for (slot, out) in self.cones.iter().zip(&mut cones) {
            if let Some(d) = &slot.data {
                *out = Some(self.bind(MaterialTextures {
                    cones: &d.texture,
                    ..textures
                })?);
            }
        }
        Ok((base, cones))
    }

    /// Puts the materials of [`Viewer::bind_all`] in use.
    fn set_materials(&mut self, (base, cones): Materials) {
        self.material = base;
        for (slot, m) in self.cones.iter_mut().zip(cones) {
            if let (Some(d), Some(m)) = (&mut slot.data, m) {
                d.material = m;
            }
        }
    }

    /// What the cone map of `kind` must be built for now: the height map in use and the
    /// generator chosen.
    fn cone_key(&self, kind: ConeKind) -> ConeKey {
        (self.height_gen, self.settings.cone_generator_of(kind))
    }

    /// Whether the cone map of `kind` in use was built for the height map and generator in use.
    fn cone_current(&self, kind: ConeKind) -> bool {
        let key = self.cone_key(kind);
        self.cones[cone_index(kind)]
            .data
            .as_ref()
            .is_some_and(|d| d.key == key)
    }

    /// Whether a side shows a method reading the cone map of `kind` and a job should build it
    /// (none in use is current, and no job has finished for it yet: a failure is not retried).
    fn cone_wanted(&self, kind: ConeKind) -> bool {
        self.settings.cone_kinds_shown().contains(&kind)
            && !self.cone_current(kind)
            && self.cones[cone_index(kind)].done != Some(self.cone_key(kind))
    }

    /// Starts the job building the cone map of `kind` for the height map and generator in use.
    fn start_cone_job(&mut self, kind: ConeKind, ctx: &egui::Context) {
        let key = self.cone_key(kind);
        let generator = key.1;
        let field = Arc::clone(&self.field);
        let what = format!(
            "{CONE_MAP_JOB} {} cone map ({} generator, {}x{} texels)",
            kind.name(),
            generator.name(),
            field.width(),
            field.height()
        );
        let rows = field.height() as usize;
        let job = Job::spawn(what, rows, ctx, move |progress| {
            let t = Instant::now();
            let map = ConeMap::build_with_progress(&field, kind, generator, &|done, _| {
                progress.set(done)
            });
            (map, t.elapsed().as_secs_f64() * 1e3)
        });
        self.cones[cone_index(kind)].job = Some((key, job));
    }

    /// Takes the finished cone-map jobs: uploads and binds a map built for the height map and
    /// generator still in use (one of a replaced height map or generator is dropped); starts a
    /// job where a side needs a map.
    fn poll_cone_jobs(&mut self, ctx: &egui::Context) {
        for kind in CONE_KINDS {
            let k = cone_index(kind);
            if let Some((key, job)) = &self.cones[k].job {
                let key = *key;
                match job.poll() {
                    // A job of a replaced height map or generator runs on (it cannot be stopped
                    // half way); its result is dropped and the next job starts when it is done.
                    Poll::Running => {}
                    Poll::Done((map, ms)) => {
                        self.cones[k].job = None;
                        if key == self.cone_key(kind) {
                            self.cones[k].done = Some(key);
                            if let Err(e) = self.install_cones(key, map, ms) {
                                self.report(e);
                            }
                        }
                    }
                    Poll::Failed => {
                        self.cones[k].job = None;
                        self.cones[k].done = Some(key);
                        self.report(anyhow::anyhow!(
                            "the {} cone-map thread failed",
                            kind.name()
                        ));
                    }
                }
            }
            if self.cones[k].job.is_none() && self.cone_wanted(kind) {
                self.start_cone_job(kind, ctx);
            }
        }
    }

    /// Uploads a cone map built for `key` and binds its material.
    fn install_cones(&mut self, key: ConeKey, map: ConeMap, ms: f64) -> Result<()> {
        let kind = map.kind();
        let k = cone_index(kind);
        let texture = match ConeTexture::new(&self.gpu.device, &self.gpu.queue, &map, &self.field) {
            Ok(t) => t,
            Err(e) => {
                let e = anyhow::Error::new(e).context(format!(
                    "height map {}: the {} cone map ({}) cannot be uploaded",
                    self.height.name(),
                    kind.name(),
                    if kind == ConeKind::Conservative {
                        "cone"
                    } else {
                        "relaxed-cone"
                    }
                ));
                self.cones[k].upload_error = Some(format!("{e:#}"));
                return Err(e);
            }
        };
        let material = self.bind(MaterialTextures {
            cones: &texture,
            ..self.tex.bound()
        })?;
        let slot = &mut self.cones[k];
        slot.data = Some(ConeData {
            key,
            map,
            texture,
            material,
            ms,
        });
        slot.generation += 1;
        slot.upload_error = None;
        self.dirty = true;
        Ok(())
    }

    fn report(&mut self, e: anyhow::Error) {
        self.messages.push(format!("{e:#}"));
        while self.messages.len() > 8 {
            self.messages.remove(0);
        }
    }

    fn set_scene(&mut self, scene: SceneChoice) -> Result<()> {
        let mesh_cpu = scene.mesh()?;
        let mesh = MeshBuffers::new(&self.gpu.device, &mesh_cpu.vertices, &mesh_cpu.indices)
            .with_context(|| format!("scene {}", scene.name()))?;
        self.mesh = mesh;
        self.bounds = mesh_cpu.bounds();
        self.orbit = Orbit::new(scene.default_view());
        self.scene = scene;
        self.dirty = true;
        Ok(())
    }

    fn set_height(&mut self, source: HeightSource, depth_input: bool) -> Result<()> {
        let field = load_height(&source, depth_input)?;
        let tex = HeightTexture::new(&self.gpu.device, &self.gpu.queue, &field)
            .with_context(|| format!("height map {}", source.name()))?;
        let pyramid = PyramidData::build(&self.gpu, &field)
            .with_context(|| format!("height map {}", source.name()))?;
        let material = self.bind(MaterialTextures {
            height: &tex,
            pyramid: &pyramid.texture,
            ..self.tex.bound()
        })?;
        if let Some(e) = &pyramid.upload_error {
            self.report(anyhow::anyhow!("height map {}: {e}", source.name()));
        }
        self.field = Arc::new(field);
        self.tex.height = tex;
        self.tex.pyramid = pyramid;
        self.pyramid_gen += 1;
        self.material = material;
        // The cone maps hold the old depths: none is drawn until those of the new height map
        // are built (in the background, for the cone methods shown).
        self.height_gen += 1;
        for slot in &mut self.cones {
            slot.data = None;
            slot.upload_error = None;
        }
        if let HeightSource::File(p) = &source {
            self.path_input = p.display().to_string();
        }
        self.height = source;
        self.bake_pending = true;
        self.dirty = true;
        Ok(())
    }

    fn load_bake_file(&mut self, path: &Path) -> Result<()> {
        let set = load_bake(path, &self.field, self.settings.depth_scale)?;
        self.install_maps(set, path.display().to_string())?;
        self.bake_pending = false;
        self.bake_job = None;
        Ok(())
    }

    fn install_maps(&mut self, set: DepthMapSet, from: String) -> Result<()> {
        let tex = DepthMapTexture::new(&self.gpu.device, &self.gpu.queue, &set)
            .context("uploading the depth maps")?;
        let materials = self.bind_all(MaterialTextures {
            maps: &tex,
            ..self.tex.bound()
        })?;
        self.settings.bake = BakeSettings::of(&set);
        self.maps = Some(Arc::new(set));
        self.maps_gen += 1;
        self.tex.maps = tex;
        self.set_materials(materials);
        self.maps_from = from;
        self.browser.texture = None;
        self.dirty = true;
        Ok(())
    }

    /// Whether the depth maps in use were baked for the current height map and depth scale.
    fn maps_current(&self) -> bool {
        self.maps.as_ref().is_some_and(|m| {
            m.check_compatible(&self.field, self.settings.depth_scale)
                .is_ok()
        })
    }

    fn start_bake(&mut self, ctx: &egui::Context) {
        let bake = self.settings.bake.bake(self.settings.depth_scale);
        if let Err(e) = bake.validate() {
            self.bake_pending = false;
            self.report(anyhow::Error::new(e).context("bake settings"));
            return;
        }
        let b = self.settings.bake;
        let field = Arc::clone(&self.field);
        let what = format!(
            "baking {}x{} directions, {}^2 -> {}^2, {} bits",
            b.azimuth,
            b.polar,
            b.oversample,
            b.resolution,
            b.bits.bits()
        );
        self.bake_pending = false;
        self.bake_job = Some(Job::spawn(
            what,
            (b.azimuth * b.polar) as usize,
            ctx,
            move |progress| {
                let t = Instant::now();
                let set = bake.build_with_progress(&field, &|done, _| progress.set(done));
                (set, t.elapsed().as_secs_f64() * 1e3)
            },
        ));
    }

    /// Whether the baked AO texture in use was computed from the depth maps in use, and those
    /// fit the height map and depth scale in use: only then is it drawn (else AO is off until
    /// the job for the new maps is done).
    fn baked_ao_ready(&self) -> bool {
        self.baked_ao
            .as_ref()
            .is_some_and(|b| b.maps_gen == self.maps_gen)
            && self.maps_current()
    }

    /// Whether baked AO is chosen and a job should compute it for the depth maps in use (they
    /// must fit the height map and depth scale: new maps are on their way otherwise).
    fn ao_wanted(&self) -> bool {
        self.settings.ao == AoMode::Baked
            && self.maps.is_some()
            && self.maps_current()
            && self.ao_done_gen != self.maps_gen
    }

    /// Starts the baked-AO job for the depth maps in use.
    fn start_ao_job(&mut self, ctx: &egui::Context) {
        let Some(maps) = self.maps.clone() else {
            return;
        };
        let field = Arc::clone(&self.field);
        let what = format!(
            "{BAKED_AO_JOB}: {}x{} texels, {} directions",
            field.width(),
            field.height(),
            depthrelief::bake::ao::AoDirections::all(maps.directions).len()
        );
        // `BakedAo::from_maps` counts no progress: the bar shows the time it has run.
        let job = Job::spawn(what, 0, ctx, move |_| {
            let t = Instant::now();
            let ao = BakedAo::from_maps(&field, &maps, &AoParams::default());
            (ao, t.elapsed().as_secs_f64() * 1e3)
        });
        self.ao_job = Some((self.maps_gen, job));
    }

    /// Takes a finished baked-AO job: uploads its texture and binds it, if it was computed from
    /// the depth maps still in use; otherwise a job for the new maps starts.
    fn poll_ao_job(&mut self, ctx: &egui::Context) {
        if let Some((gen, job)) = &self.ao_job {
            let gen = *gen;
            match job.poll() {
                // A job of replaced maps runs on (it cannot be stopped half way); its result is
                // dropped and the next job starts when it is done.
                Poll::Running => {}
                Poll::Done((result, ms)) => {
                    self.ao_job = None;
                    if gen == self.maps_gen && self.maps_current() {
                        self.ao_done_gen = gen;
                        match result {
                            Ok(ao) => {
                                if let Err(e) = self.install_ao(&ao, gen, ms) {
                                    self.report(e);
                                }
                            }
                            Err(e) => self.report(anyhow::Error::new(e).context("baked AO")),
                        }
                    }
                }
                Poll::Failed => {
                    self.ao_job = None;
                    self.ao_done_gen = gen;
                    self.report(anyhow::anyhow!("the baked-AO thread failed"));
                }
            }
        }
        if self.ao_job.is_none() && self.ao_wanted() {
            self.start_ao_job(ctx);
        }
    }

    /// Whether the safe starts in use were baked on the grid of the depth maps in use, and
    /// those fit the height map and depth scale in use.
    fn starts_ready(&self) -> bool {
        self.starts
            .as_ref()
            .is_some_and(|s| s.maps_gen == self.maps_gen)
            && self.maps_current()
    }

    /// Whether a side shows `depthmap-exact` or the shadows are its test, and a job should bake
    /// the safe starts on the grid of the depth maps in use.
    fn starts_wanted(&self) -> bool {
        let s = &self.settings;
        let shown = s
            .side_methods()
            .iter()
            .any(|m| s.method_of(*m).needs_safe_starts());
        (shown || s.shadows == ShadowMode::DepthMapExact)
            && self.maps.is_some()
            && self.maps_current()
            && self.starts_done_gen != self.maps_gen
    }

    /// Starts the safe-start job on the grid of the depth maps in use.
    fn start_starts_job(&mut self, ctx: &egui::Context) {
        let Some(maps) = self.maps.clone() else {
            return;
        };
        let field = Arc::clone(&self.field);
        let depth_scale = self.settings.depth_scale;
        let what = format!(
            "{STARTS_JOB}: {}x{} cells, {}² blocks",
            maps.directions.azimuth, maps.directions.polar, maps.resolution
        );
        let layers = maps.directions.count() as usize;
        let job = Job::spawn(what, layers, ctx, move |progress| {
            let t = Instant::now();
            let starts = SafeStarts::build_with_progress(
                &field,
                depth_scale,
                maps.directions,
                maps.resolution,
                maps.bits,
                &|done, _| progress.set(done),
            );
            (starts, t.elapsed().as_secs_f64() * 1e3)
        });
        self.starts_job = Some((self.maps_gen, job));
    }

    /// Takes a finished safe-start job: uploads and binds the starts if they were baked for
    /// the depth maps still in use.
    fn poll_starts_job(&mut self, ctx: &egui::Context) {
        if let Some((gen, job)) = &self.starts_job {
            let gen = *gen;
            match job.poll() {
                Poll::Running => {}
                Poll::Done((result, ms)) => {
                    self.starts_job = None;
                    if gen == self.maps_gen && self.maps_current() {
                        self.starts_done_gen = gen;
                        match result {
                            Ok(starts) => {
                                if let Err(e) = self.install_starts(starts, gen, ms) {
                                    self.report(e);
                                }
                            }
                            Err(e) => self.report(anyhow::Error::new(e).context("safe starts")),
                        }
                    }
                }
                Poll::Failed => {
                    self.starts_job = None;
                    self.starts_done_gen = gen;
                    self.report(anyhow::anyhow!("the safe-start thread failed"));
                }
            }
        }
        if self.starts_job.is_none() && self.starts_wanted() {
            self.start_starts_job(ctx);
        }
    }

    fn install_starts(&mut self, starts: SafeStarts, gen: u64, ms: f64) -> Result<()> {
        let tex = DepthMapTexture::new(&self.gpu.device, &self.gpu.queue, &starts.maps)
            .context("uploading the safe starts")?;
        let materials = self.bind_all(MaterialTextures {
            safe_starts: &tex,
            ..self.tex.bound()
        })?;
        self.tex.safe_starts = tex;
        self.set_materials(materials);
        self.starts = Some(StartsInfo {
            maps_gen: gen,
            starts: Arc::new(starts),
            ms,
        });
        self.dirty = true;
        Ok(())
    }

    fn install_ao(&mut self, ao: &BakedAo, gen: u64, ms: f64) -> Result<()> {
        let tex = AoTexture::new(&self.gpu.device, &self.gpu.queue, ao)
            .context("uploading the baked AO")?;
        let materials = self.bind_all(MaterialTextures {
            ao: &tex,
            ..self.tex.bound()
        })?;
        self.tex.ao = tex;
        self.set_materials(materials);
        self.baked_ao = Some(BakedAoInfo {
            maps_gen: gen,
            size: (ao.width(), ao.height()),
            ms,
        });
        self.dirty = true;
        Ok(())
    }

    fn poll_jobs(&mut self, ctx: &egui::Context) {
        if let Some(job) = &self.bake_job {
            match job.poll() {
                Poll::Running => {}
                Poll::Done((result, ms)) => {
                    self.bake_job = None;
                    match result {
                        Ok(set)
                            if set
                                .check_compatible(&self.field, self.settings.depth_scale)
                                .is_ok() =>
                        {
                            let from = format!("baked here in {:.0} ms", ms);
                            if let Err(e) = self.install_maps(set, from) {
                                self.report(e);
                            }
                        }
                        // Baked for a height map or depth scale replaced meanwhile: a new
                        // bake is pending.
                        Ok(_) => self.bake_pending = true,
                        Err(e) => self.report(anyhow::Error::new(e).context("bake")),
                    }
                }
                Poll::Failed => {
                    self.bake_job = None;
                    self.report(anyhow::anyhow!("the bake thread failed"));
                }
            }
        }
        if self.bake_job.is_none() && self.bake_pending {
            self.start_bake(ctx);
        }
        self.poll_ao_job(ctx);
        self.poll_starts_job(ctx);
        self.poll_cone_jobs(ctx);
        if let Some((gen, job)) = &self.error_job {
            let gen = *gen;
            match job.poll() {
                Poll::Running => {
                    if gen != self.frame_gen {
                        self.error_job = None; // stale: dropping it cancels it
                    }
                }
                Poll::Done(outcome) => {
                    self.error_job = None;
                    if gen == self.frame_gen {
                        self.errors = Some(error_view(ctx, gen, outcome));
                    }
                }
                Poll::Failed => {
                    self.error_job = None;
                    self.report(anyhow::anyhow!("the error-map thread failed"));
                    self.settings.view = ViewMode::Shaded;
                }
            }
        }
        if self.settings.view == ViewMode::Error
            && self.error_job.is_none()
            && !self.dirty
            && self.frames_rendered > 0
            && self
                .errors
                .as_ref()
                .is_none_or(|e| e.frame_gen != self.frame_gen)
        {
            self.start_error_job(ctx);
        }
    }

    fn start_error_job(&mut self, ctx: &egui::Context) {
        let records: Vec<RayRecord> = self
            .sides
            .iter()
            .filter_map(|s| s.frame.as_ref().map(|f| f.to_ray_record()))
            .collect();
        if records.len() != self.sides.len() {
            return;
        }
        let total: usize = records.iter().map(|r| r.height as usize).sum();
        let field = Arc::clone(&self.field);
        let job = Job::spawn(
            "error against the exact intersector",
            total,
            ctx,
            move |progress| {
                records
                    .iter()
                    .map(|rec| {
                        let w = rec.width as usize;
                        let rows: Vec<Vec<Option<PixelError>>> = (0..rec.height as usize)
                            .into_par_iter()
                            .map(|y| {
                                if progress.cancelled() {
                                    return vec![None; w];
                                }
                                let row = (y * w..(y + 1) * w)
                                    .map(|i| {
                                        rec.is_relief(i).then(|| {
                                            metrics::pixel_error(&field, &rec.ray(i), rec.hit_d[i])
                                        })
                                    })
                                    .collect();
                                progress.add(1);
                                row
                            })
                            .collect();
                        (rows.concat(), rec.width, rec.height)
                    })
                    .collect()
            },
        );
        self.error_job = Some((self.frame_gen, job));
    }

    fn take_dropped(&mut self, ctx: &egui::Context) {
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .collect()
        });
        for path in dropped {
            self.open(&path);
        }
        if let Some(rx) = &self.dialog {
            match rx.try_recv() {
                Ok(Some(path)) => {
                    self.dialog = None;
                    self.open(&path);
                }
                Ok(None) => {
                    self.dialog = None;
                    // Nobody cancels a dialog that fast: there was none (rfd's portal backend
                    // answers "nothing picked" at once where no xdg-desktop-portal runs).
                    if self
                        .dialog_opened
                        .is_some_and(|t| t.elapsed().as_secs_f64() < 0.5)
                    {
                        self.report(anyhow::anyhow!(
                            "no file dialog could be shown (it needs an xdg-desktop-portal); \
                             type the path in the field below the button, or drop the file on \
                             the window"
                        ));
                    }
                }
                Err(mpsc::TryRecvError::Empty) => {}
                Err(mpsc::TryRecvError::Disconnected) => {
                    self.dialog = None;
                    self.report(anyhow::anyhow!(
                        "the file dialog failed (it needs an xdg-desktop-portal); type the path \
                         in the field below it, or drop the file on the window"
                    ));
                }
            }
        }
    }

    fn open_dialog(&mut self, ctx: &egui::Context) {
        let (tx, rx) = mpsc::channel();
        let ctx = ctx.clone();
        self.dialog_opened = Some(Instant::now());
        std::thread::spawn(move || {
            let picked = rfd::FileDialog::new()
                .set_title("Open a height map, a glTF scene or a bake")
                .add_filter(
                    "height maps, glTF, bakes",
                    &["png", "exr", "gltf", "glb", "drdm"],
                )
                .pick_file();
            let _ = tx.send(picked);
            ctx.request_repaint();
        });
        self.dialog = Some(rx);
    }

    /// The uniforms of a side seen with `camera`.
    fn uniforms(
        &self,
        camera: &depthrelief::bake::scene::Camera,
        near: f32,
        far: f32,
    ) -> ReliefUniforms {
        let s = &self.settings;
        let mut u = ReliefUniforms {
            depth_scale: s.depth_scale,
            ..ReliefUniforms::default()
        };
        let l = shade::light_direction(s.light_azimuth, s.light_elevation);
        u.light_dir = [l.x, l.y, l.z, 0.0];
        // Every method's parameters; the side's own method is applied again when drawn.
        for m in MethodChoice::ALL {
            u.set_method(&s.method_of(m));
        }
        u.set_addressing(self.field.addressing());
        if let Some(set) = &self.maps {
            u.set_depth_maps(set);
            // Until its starts are baked, depthmap-exact reads the dummy (start 0: exact from
            // the entry, as maxmip).
            if let Some(st) = self.starts.as_ref().filter(|_| self.starts_ready()) {
                u.set_safe_starts(&st.starts);
            }
            // The depth-map shadow test and run-time AO read the depth maps; without maps
            // (before the first bake) they stay off.
            u.set_shadows(
                s.shadows,
                &depthrelief::bake::shadow::ShadowParams::default(),
            );
            let ao = AoParams::default();
            match s.ao {
                AoMode::Runtime if ao.validate(set.directions).is_ok() => {
                    u.set_ao(AoMode::Runtime, &ao);
                }
                // Only the texture of the maps in use (a dummy reads as full occlusion).
                AoMode::Baked if self.baked_ao_ready() => u.set_ao(AoMode::Baked, &ao),
                _ => {}
            }
        } else if s.shadows == ShadowMode::Relief {
            u.set_shadows(
                s.shadows,
                &depthrelief::bake::shadow::ShadowParams::default(),
            );
        }
        set_camera(&mut u, camera, near, far);
        u.display = match s.view {
            ViewMode::Heatmap => s.count.display(),
            _ => Display::Shaded,
        }
        .code();
        u.heatmap_max = s.heatmap_max.max(1) as f32;
        u
    }

    /// Whether a side showing `m` can be drawn: the depth-map method needs depth maps (baked
    /// in the background); `maxmip` the min pyramid on the device (always there, unless the
    /// device refused it); the cone methods a cone map of their kind of the height map in use
    /// (built in the background; one of the previous relaxed generator is drawn until the new
    /// one is done).
    fn side_ready(&self, m: MethodChoice) -> bool {
        let method = self.settings.method_of(m);
        (!method.needs_depth_maps() || self.maps.is_some())
            && (!method.needs_pyramid() || self.tex.pyramid.upload_error.is_none())
            && method
                .cone_kind()
                .is_none_or(|k| self.cones[cone_index(k)].data.is_some())
    }

    /// The material that draws `method`: the one of its cone map for the cone methods (which
    /// must be in use, [`Viewer::side_ready`]), the other one for the rest.
    fn material_of(&self, method: &Method) -> Option<ReliefMaterial> {
        match method.cone_kind() {
            Some(k) => self.cones[cone_index(k)]
                .data
                .as_ref()
                .map(|d| d.material.clone()),
            None => Some(self.material.clone()),
        }
    }

    /// Draws every side; `changed`: something but the wish for new timings asked for it (a new
    /// frame generation, so error maps of the old one are stale).
    fn render(&mut self, changed: bool) -> Result<()> {
        let methods = self.settings.side_methods();
        let mut drawn = Vec::new();
        for (k, &m) in methods.iter().enumerate() {
            if !self.side_ready(m) {
                continue;
            }
            let (w, h) = self.sides[k].size();
            let (cam, near, far) = camera::camera(&self.scene, self.bounds, &self.orbit, w, h);
            let u = self.uniforms(&cam, near, far);
            let method = self.settings.method_of(m);
            let Some(material) = self.material_of(&method) else {
                continue;
            };
            // Every GPU method traces the curved ray; the exact reference is drawn flat.
            let silhouettes = self.settings.silhouettes && !matches!(method, Method::Exact);
            self.sides[k].render(
                &self.gpu,
                &mut self.renderer,
                &material,
                &self.mesh,
                &method,
                &u,
                silhouettes,
            )?;
            drawn.push(k);
            self.frames_rendered += 1;
        }
        if changed {
            self.frame_gen += 1;
        }
        self.side_stats = self
            .sides
            .iter()
            .map(|s| s.frame.as_ref().map(FrameStats::of).unwrap_or_default())
            .collect();
        if self.settings.heatmap_auto && !drawn.is_empty() {
            let max = self
                .side_stats
                .iter()
                .map(|s| s.max_of(self.settings.count))
                .max()
                .unwrap_or(1);
            let top = heatmap::nice_scale_max(max);
            if top != self.settings.heatmap_max {
                // Counts do not depend on the display: the next frame has the right scale.
                self.settings.heatmap_max = top;
                self.dirty = true;
            }
        }
        Ok(())
    }

    fn ensure_sides(&mut self, n: usize, w: u32, h: u32) -> Result<()> {
        while self.sides.len() > n {
            if let Some(s) = self.sides.pop() {
                s.free(&self.egui);
            }
            self.dirty = true;
        }
        for s in &mut self.sides {
            if s.size() != (w, h) {
                s.resize(&self.gpu, &self.egui, w, h)?;
                self.dirty = true;
            }
        }
        while self.sides.len() < n {
            self.sides.push(SideView::new(&self.gpu, &self.egui, w, h)?);
            self.dirty = true;
        }
        Ok(())
    }

    /// Draws the whole window.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.take_dropped(&ctx);
        self.poll_jobs(&ctx);
        let before = self.settings.clone();
        if !self.messages.is_empty() {
            egui::Panel::top("messages").show(ui, |ui| self.messages_ui(ui));
        }
        egui::Panel::left("settings")
            .resizable(true)
            .default_size(260.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.settings_ui(ui, &ctx));
            });
        egui::Panel::right("stats")
            .resizable(true)
            .default_size(280.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.stats_ui(ui));
            });
        self.apply_changes(&before);
        egui::CentralPanel::default().show(ui, |ui| self.central_ui(ui));
        // The depth-map browser draws no 3D view: nothing to redraw for it.
        let drawing = self.dirty || self.settings.continuous;
        if (drawing && self.settings.view != ViewMode::DepthMaps) || self.busy() {
            ctx.request_repaint();
        }
    }

    fn apply_changes(&mut self, before: &Settings) {
        let now = self.settings.clone();
        if now == *before {
            return;
        }
        self.dirty = true;
        if now.depth_input != before.depth_input {
            if let HeightSource::File(_) = self.height {
                if let Err(e) = self.set_height(self.height.clone(), now.depth_input) {
                    self.settings.depth_input = before.depth_input;
                    self.report(e);
                }
            }
        }
        if now.count != before.count && now.heatmap_auto {
            self.dirty = true;
        }
    }

    fn messages_ui(&mut self, ui: &mut egui::Ui) {
        let mut dismiss = None;
        for (k, m) in self.messages.iter().enumerate() {
            ui.horizontal(|ui| {
                if ui.small_button("dismiss").clicked() {
                    dismiss = Some(k);
                }
                ui.label(
                    RichText::new(format!("error: {m}")).color(Color32::from_rgb(255, 110, 100)),
                );
            });
        }
        if let Some(k) = dismiss {
            self.messages.remove(k);
        }
    }

    fn settings_ui(&mut self, ui: &mut egui::Ui, ctx: &egui::Context) {
        ui.heading("Scene");
        let mut scene = self.scene.clone();
        egui::ComboBox::from_label("scene")
            .selected_text(short_name(&scene.name()))
            .show_ui(ui, |ui| {
                for s in SceneChoice::BUILTIN {
                    let name = s.name();
                    ui.selectable_value(&mut scene, s, name);
                }
                if let SceneChoice::Gltf(_) = &self.scene {
                    let s = self.scene.clone();
                    let name = short_name(&s.name());
                    ui.selectable_value(&mut scene, s, name);
                }
            });
        if scene != self.scene {
            if let Err(e) = self.set_scene(scene) {
                self.report(e);
            }
        }
        ui.horizontal(|ui| {
            if ui.button("Reset camera").clicked() {
                self.orbit = Orbit::new(self.scene.default_view());
                self.dirty = true;
            }
            ui.label(format!(
                "view {:.0},{:.0} x{:.2}",
                self.orbit.azimuth, self.orbit.theta, self.orbit.zoom
            ));
        });

        ui.separator();
        ui.heading("Height map");
        let mut builtin = match &self.height {
            HeightSource::Builtin(b) => Some(*b),
            HeightSource::File(_) => None,
        };
        egui::ComboBox::from_label("height map")
            .selected_text(short_name(&self.height.name()))
            .show_ui(ui, |ui| {
                for b in Builtin::ALL {
                    ui.selectable_value(&mut builtin, Some(b), format!("builtin:{}", b.name()));
                }
            });
        if let Some(b) = builtin {
            if self.height != HeightSource::Builtin(b) {
                if let Err(e) = self.set_height(HeightSource::Builtin(b), self.settings.depth_input)
                {
                    self.report(e);
                }
            }
        }
        ui.checkbox(
            &mut self.settings.depth_input,
            "file is depth (white = deep)",
        );
        let ds = ui.add(
            egui::Slider::new(&mut self.settings.depth_scale, 0.01..=0.5)
                .logarithmic(true)
                .text("depth scale"),
        );
        if (ds.drag_stopped() || (ds.changed() && !ds.dragged()))
            && !self.maps_current()
            && self.bake_job.is_none()
        {
            self.bake_pending = true;
        }
        ui.horizontal(|ui| {
            if ui
                .add_enabled(self.dialog.is_none(), egui::Button::new("Open file..."))
                .clicked()
            {
                self.open_dialog(ctx);
            }
            ui.label("or drop one on the window");
        });
        ui.horizontal(|ui| {
            ui.add(
                egui::TextEdit::singleline(&mut self.path_input)
                    .hint_text("path of a PNG, EXR, glTF or .drdm")
                    .desired_width(170.0),
            );
            if ui.button("Load").clicked() && !self.path_input.trim().is_empty() {
                let path = PathBuf::from(self.path_input.trim());
                self.open(&path);
            }
        });

        ui.separator();
        ui.heading("Method");
        if self.settings.split {
            ui.label("split view: baseline on the left, accelerated on the right");
            method_menu(ui, "baseline", &mut self.settings.baseline);
            method_menu(ui, "accelerated", &mut self.settings.accelerated);
        } else {
            ui.horizontal_wrapped(|ui| {
                for m in MethodChoice::ALL {
                    ui.radio_value(&mut self.settings.method, m, m.name());
                }
            });
        }
        ui.add(egui::Slider::new(&mut self.settings.linear, 1..=256).text("linear steps"));
        ui.add(egui::Slider::new(&mut self.settings.binary, 0..=16).text("binary steps"));
        ui.label(RichText::new("(relief and depthmap share them; cones: binary)").weak());
        ui.add(egui::Slider::new(&mut self.settings.layers, 1..=256).text("POM layers"));
        ui.add(
            egui::Slider::new(&mut self.settings.max_iterations, 1..=65536)
                .logarithmic(true)
                .text("maxmip, depthmap-exact: max iterations"),
        )
        .on_hover_text(
            "The most fetches (pyramid blocks and leaf cells) per ray; a ray that reaches it \
             stops where it is, in front of the true hit",
        );
        // The cone methods' settings, when a side shows one (the panel stays short otherwise).
        let cone_kinds = self.settings.cone_kinds_shown();
        if !cone_kinds.is_empty() {
            self.cone_settings_ui(ui, &cone_kinds);
        }
        ui.checkbox(
            &mut self.settings.grid_aligned,
            "depthmap: grid-aligned search",
        );
        ui.checkbox(
            &mut self.settings.polar_nearest,
            "depthmap: nearest polar bin",
        );
        ui.checkbox(&mut self.settings.silhouettes, "curved silhouettes")
            .on_hover_text(
                "Every method but the exact reference: the ray bends with the mesh's per-vertex \
             curvature and the pixels whose ray leaves the relief's shell are not drawn, so \
             the outline shows the relief. Shadow and AO rays start at the curved hit and \
             go straight (docs/method.md §10)",
            );
        ui.checkbox(
            &mut self.settings.bracket_start,
            "depthmap: bracket start (4 map fetches)",
        )
        .on_hover_text(
            "The shallowest start over the four directions around the view; with the \
             grid-aligned search, never worse than relief (tests/stability.rs)",
        );

        ui.separator();
        ui.heading("Display");
        for v in [
            ViewMode::Shaded,
            ViewMode::Heatmap,
            ViewMode::Error,
            ViewMode::DepthMaps,
        ] {
            ui.radio_value(&mut self.settings.view, v, v.label());
        }
        ui.checkbox(
            &mut self.settings.split,
            "Split view (baseline | accelerated)",
        );
        if self.settings.view == ViewMode::Heatmap {
            let methods = self.settings.side_methods();
            ui.horizontal_wrapped(|ui| {
                ui.label("count");
                for k in CountKind::ALL {
                    ui.radio_value(&mut self.settings.count, k, k.label(&methods));
                }
            });
            if self.settings.count == CountKind::Shadow && self.settings.shadows == ShadowMode::Off
            {
                ui.label(
                    RichText::new("shadows are off: no shadow ray, 0 fetches (see Light)")
                        .color(Color32::from_rgb(255, 180, 80)),
                );
            }
            ui.checkbox(&mut self.settings.heatmap_auto, "automatic scale");
            ui.add_enabled(
                !self.settings.heatmap_auto,
                egui::Slider::new(&mut self.settings.heatmap_max, 1..=512)
                    .logarithmic(true)
                    .text("scale top"),
            );
        }

        ui.separator();
        ui.heading("Bake");
        self.bake_ui(ui, ctx);

        ui.separator();
        ui.heading("Light");
        ui.add(
            egui::Slider::new(&mut self.settings.light_azimuth, -180.0..=180.0)
                .text("azimuth (deg)"),
        );
        ui.add(
            egui::Slider::new(&mut self.settings.light_elevation, 1.0..=90.0)
                .text("elevation (deg)"),
        );
        egui::ComboBox::from_label("shadows")
            .selected_text(self.settings.shadows.name())
            .show_ui(ui, |ui| {
                for m in ShadowMode::ALL {
                    ui.selectable_value(&mut self.settings.shadows, m, m.name());
                }
            });
        egui::ComboBox::from_label("ambient occlusion")
            .selected_text(self.settings.ao.name())
            .show_ui(ui, |ui| {
                for m in AoMode::ALL {
                    ui.selectable_value(&mut self.settings.ao, m, m.name());
                }
            });
        if self.settings.ao == AoMode::Baked {
            self.baked_ao_ui(ui);
        }
        if self.settings.ao == AoMode::Runtime {
            let ok = self.maps.as_ref().is_some_and(|m| {
                depthrelief::bake::ao::AoParams::default()
                    .validate(m.directions)
                    .is_ok()
            });
            if !ok {
                ui.label(
                    RichText::new(
                        "run-time AO needs depth maps whose azimuth bins its subset divides",
                    )
                    .color(Color32::from_rgb(255, 180, 80)),
                );
            }
        }

        ui.separator();
        ui.heading("Rendering");
        ui.add(egui::Slider::new(&mut self.settings.render_scale, 0.25..=1.0).text("render scale"));
        ui.checkbox(
            &mut self.settings.continuous,
            "draw every frame (keeps measuring GPU ms)",
        );
        let info = self.gpu.adapter_info();
        ui.label(RichText::new(format!("{} ({:?})", info.name, info.backend)).weak());
    }

    /// The settings of the cone methods shown (`kinds`: the kinds of cone map their sides
    /// read): the cone steps, the minimum step, the relaxed generator (with a relaxed side), and
    /// the bars of the cone-map jobs.
    fn cone_settings_ui(&mut self, ui: &mut egui::Ui, kinds: &[ConeKind]) {
        ui.add(
            egui::Slider::new(&mut self.settings.cone_steps, 1..=4096)
                .logarithmic(true)
                .text("cone: steps"),
        )
        .on_hover_text(
            "Both cone methods: the most cone steps (each one fetch of the cone texture, depth \
             and ratio) before the binary search",
        );
        ui.checkbox(
            &mut self.settings.cone_min_step,
            "cone: minimum step (Bán et al.)",
        )
        .on_hover_text(
            "Each cone step goes at least to the ray's next cell border: few steps, but a \
             feature thinner than a cell can be stepped through. Off: Dummer's and Policarpo's \
             stepping (conservative cones then never pass the true hit, and converge slowly)",
        );
        if kinds.contains(&ConeKind::Relaxed) {
            egui::ComboBox::from_label("relaxed-cone generator")
                .selected_text(self.settings.cone_generator.name())
                .show_ui(ui, |ui| {
                    for g in [ConeGenerator::Exact, ConeGenerator::Original] {
                        ui.selectable_value(&mut self.settings.cone_generator, g, g.name());
                    }
                })
                .response
                .on_hover_text(
                    "exact: Bán et al.'s relaxed cones; original: Policarpo & Oliveira's \
                     generator (too wide on gentle back faces). A change builds the relaxed \
                     cone map again",
                );
        }
        for kind in CONE_KINDS {
            if let Some((_, job)) = &self.cones[cone_index(kind)].job {
                ui.add(egui::ProgressBar::new(job.fraction()).text(format!(
                    "{} ... {:.0} %",
                    job.what,
                    100.0 * job.fraction()
                )));
            }
        }
    }

    /// The state of the baked AO under its menu: the job's bar, or what is in use.
    fn baked_ao_ui(&self, ui: &mut egui::Ui) {
        if let Some((_, job)) = &self.ao_job {
            let text = if job.counted() {
                format!("{} ... {:.0} %", job.what, 100.0 * job.fraction())
            } else {
                format!("{} ... {:.1} s", job.what, job.elapsed_s())
            };
            ui.add(
                egui::ProgressBar::new(job.fraction())
                    .animate(!job.counted())
                    .text(text),
            );
            ui.label(RichText::new("drawn without AO until it is done").weak());
        } else if let Some(b) = self.baked_ao.as_ref().filter(|_| self.baked_ao_ready()) {
            ui.label(format!(
                "baked AO: {}x{} texels, computed here in {:.0} ms",
                b.size.0, b.size.1, b.ms
            ));
        } else if self.maps.is_none() || !self.maps_current() {
            ui.label(
                RichText::new("baked AO waits for the depth maps (drawn without AO)")
                    .color(Color32::from_rgb(255, 180, 80)),
            );
        } else {
            ui.label(
                RichText::new("no baked AO for these depth maps (see the error above)")
                    .color(Color32::from_rgb(255, 180, 80)),
            );
        }
    }

    fn bake_ui(&mut self, ui: &mut egui::Ui, ctx: &egui::Context) {
        let b = &mut self.settings.bake;
        ui.add(egui::Slider::new(&mut b.azimuth, 1..=128).text("azimuth bins"));
        ui.add(egui::Slider::new(&mut b.polar, 1..=64).text("polar bins"));
        let before_r = b.resolution;
        egui::ComboBox::from_label("map side R")
            .selected_text(b.resolution.to_string())
            .show_ui(ui, |ui| {
                for r in [8, 16, 32, 64, 128, 256] {
                    ui.selectable_value(&mut b.resolution, r, r.to_string());
                }
            });
        if b.resolution != before_r {
            b.oversample = default_oversample(b.resolution);
        }
        let r = b.resolution;
        egui::ComboBox::from_label("oversample")
            .selected_text(b.oversample.to_string())
            .show_ui(ui, |ui| {
                let mut o = r;
                while o <= 8192 {
                    ui.selectable_value(&mut b.oversample, o, o.to_string());
                    o *= 2;
                }
            });
        ui.horizontal(|ui| {
            ui.label("bits");
            ui.radio_value(&mut b.bits, BitDepth::Eight, "8");
            ui.radio_value(&mut b.bits, BitDepth::Sixteen, "16");
        });
        let baked_with = self.maps.as_ref().map(|m| BakeSettings::of(m));
        let differs = baked_with != Some(self.settings.bake) || !self.maps_current();
        ui.horizontal(|ui| {
            if ui
                .add_enabled(self.bake_job.is_none(), egui::Button::new("Re-bake"))
                .clicked()
            {
                self.start_bake(ctx);
            }
            if differs && self.bake_job.is_none() {
                ui.label(RichText::new("settings differ from the maps in use").weak());
            }
        });
        if let Some(job) = &self.bake_job {
            ui.add(egui::ProgressBar::new(job.fraction()).text(job.what.clone()));
        }
        if let Some(m) = &self.maps {
            ui.label(format!(
                "in use: {}x{} dirs, {}^2 ({}^2 oversampled), {} bits, {}; {}",
                m.directions.azimuth,
                m.directions.polar,
                m.resolution,
                m.oversample,
                m.bits.bits(),
                bytes(m.byte_size()),
                self.maps_from
            ));
            if !self.maps_current() {
                ui.label(
                    RichText::new(
                        "these maps were baked for another height map or depth scale: re-bake",
                    )
                    .color(Color32::from_rgb(255, 180, 80)),
                );
            }
        }
    }

    fn stats_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Statistics");
        let methods = self.settings.side_methods();
        for (k, m) in methods.iter().enumerate() {
            let Some(side) = self.sides.get(k) else {
                continue;
            };
            let Some(st) = self.side_stats.get(k).filter(|_| side.frame.is_some()) else {
                continue;
            };
            ui.label(RichText::new(side_title(&self.settings, k, *m)).strong());
            egui::Grid::new(("stats", k)).num_columns(2).show(ui, |ui| {
                let (w, h) = side.size();
                ui.label("frame");
                ui.label(format!("{w}x{h}, {} relief px", st.relief_pixels));
                ui.end_row();
                ui.label("height fetches");
                ui.label(format!("mean {:.2}, max {}", st.mean_height, st.max_height));
                ui.end_row();
                ui.label(format!("{} fetches", baked_fetch_label(&[*m])));
                ui.label(format!(
                    "mean {:.2}, max {}",
                    st.mean_depthmap, st.max_depthmap
                ));
                ui.end_row();
                if let Some((mean, max)) = st.shadow {
                    ui.label("shadow fetches");
                    ui.label(format!("mean {mean:.2}, max {max}"));
                    ui.end_row();
                }
                if let Some(a) = st.mean_ao {
                    ui.label("mean AO");
                    ui.label(format!("{a:.3} (accessibility)"));
                    ui.end_row();
                }
                ui.label("GPU ms");
                ui.label(side.median_ms().map_or_else(
                    || "-".into(),
                    |ms| format!("{ms:.2} (median of {}, {})", side.times.len(), side.timing),
                ));
                ui.end_row();
                if let Some(e) = self
                    .errors
                    .as_ref()
                    .filter(|e| e.frame_gen == self.frame_gen)
                    .and_then(|e| e.sides.get(k))
                {
                    ui.label("wrong surface");
                    ui.label(format!(
                        "{:.2} % (mean error {:.3} texels)",
                        100.0 * e.stats.wrong_surface_share,
                        e.stats.mean_err_texels
                    ));
                    ui.end_row();
                }
            });
            ui.add_space(6.0);
        }
        ui.label(format!(
            "depth-map memory: {}",
            self.maps
                .as_ref()
                .map_or_else(|| "none yet".into(), |m| bytes(m.byte_size()))
        ));
        ui.label(self.pyramid_line());
        let s = &self.settings;
        if s.side_methods()
            .iter()
            .any(|m| s.method_of(*m).needs_safe_starts())
            || s.shadows == ShadowMode::DepthMapExact
        {
            ui.label(self.starts_line());
        }
        for kind in CONE_KINDS {
            if let Some(line) = self.cone_line(kind) {
                ui.label(line);
            }
        }
        ui.separator();
        let kind = self.settings.count;
        ui.label(format!(
            "{} fetches per pixel (share of relief pixels, %)",
            kind.label(&methods)
        ));
        let n = self.sides.len();
        let colours = [
            Color32::from_rgb(90, 160, 255),
            Color32::from_rgb(255, 150, 60),
        ];
        let charts: Vec<egui_plot::BarChart> = self
            .sides
            .iter()
            .enumerate()
            .filter_map(|(k, s)| {
                let f = s.frame.as_ref()?;
                let hist = view::histogram(f, kind);
                let total: u64 = hist.iter().sum::<u64>().max(1);
                let width = 0.8 / n as f64;
                let offset = (k as f64 - (n as f64 - 1.0) / 2.0) * width;
                let bars = hist
                    .iter()
                    .enumerate()
                    .filter(|(_, &c)| c > 0)
                    .map(|(v, &c)| {
                        egui_plot::Bar::new(v as f64 + offset, 100.0 * c as f64 / total as f64)
                            .width(width)
                    })
                    .collect();
                let name = side_title(&self.settings, k, methods.get(k).copied()?);
                Some(egui_plot::BarChart::new(name, bars).color(colours[k % 2]))
            })
            .collect();
        egui_plot::Plot::new("histogram")
            .height(200.0)
            .legend(egui_plot::Legend::default())
            .allow_scroll(false)
            .show(ui, |plot| {
                for c in charts {
                    plot.bar_chart(c);
                }
            });
    }

    fn central_ui(&mut self, ui: &mut egui::Ui) {
        if self.settings.view == ViewMode::DepthMaps {
            self.browser_ui(ui);
            return;
        }
        let methods = self.settings.side_methods();
        let n = methods.len();
        let legend_title = match self.settings.view {
            ViewMode::Heatmap => Some(self.settings.count.legend(&methods)),
            ViewMode::Error => Some(LEGEND_ERROR.to_owned()),
            _ => None,
        };
        let avail = ui.available_size();
        let gap = 6.0;
        let legend_h = if legend_title.is_some() { 60.0 } else { 0.0 };
        let side_w = ((avail.x - gap * (n as f32 - 1.0)) / n as f32).max(32.0);
        // The views fill the panel, in single and split mode: the cameras frame the scene for
        // the smaller side and keep square pixels at any aspect, so a tall view shows more
        // around the scene, never a stretched one.
        let side_h = (avail.y - legend_h - 32.0).max(32.0);
        let scale = ui.ctx().pixels_per_point() * self.settings.render_scale;
        let px = |v: f32| ((v * scale).round() as u32).clamp(16, 4096);
        if let Err(e) = self.ensure_sides(n, px(side_w), px(side_h)) {
            self.report(e.context("view targets"));
            return;
        }
        let size = egui::vec2(side_w, side_h);
        let maps_current = self.maps_current();
        let mut responses = Vec::new();
        let errors_now = self
            .errors
            .as_ref()
            .filter(|e| e.frame_gen == self.frame_gen && self.settings.view == ViewMode::Error);
        ui.horizontal_top(|ui| {
            ui.spacing_mut().item_spacing.x = gap;
            for (k, &m) in methods.iter().enumerate() {
                ui.vertical(|ui| {
                    ui.set_width(side_w);
                    let mut title = side_title(&self.settings, k, m);
                    if self.settings.method_of(m).needs_depth_maps()
                        && self.maps.is_some()
                        && !maps_current
                    {
                        title.push_str(" (previous depth maps until the bake is done)");
                    }
                    if let Some(kind) = self.settings.method_of(m).cone_kind() {
                        if self.cones[cone_index(kind)].data.is_some() && !self.cone_current(kind) {
                            title.push_str(" (previous cone map until the build is done)");
                        }
                    }
                    if self.settings.ao == AoMode::Baked
                        && self.settings.view == ViewMode::Shaded
                        && !self.baked_ao_ready()
                    {
                        title.push_str(" (no AO until the baked AO is done)");
                    }
                    ui.label(RichText::new(title).strong());
                    if !self.side_ready(m) {
                        let (rect, r) = ui.allocate_exact_size(size, egui::Sense::click_and_drag());
                        ui.painter().rect_filled(rect, 0.0, Color32::from_gray(30));
                        let cone_kind = self.settings.method_of(m).cone_kind();
                        let text = if self.settings.method_of(m).needs_pyramid() {
                            "no min pyramid (see the error above)".to_owned()
                        } else if let Some(kind) = cone_kind {
                            let slot = &self.cones[cone_index(kind)];
                            match (&slot.job, &slot.upload_error) {
                                (Some((_, j)), _) => {
                                    format!("{} ... {:.0} %", j.what, 100.0 * j.fraction())
                                }
                                (None, Some(_)) => {
                                    format!("no {} cone map (see the error above)", kind.name())
                                }
                                (None, None) => format!("no {} cone map yet", kind.name()),
                            }
                        } else {
                            self.bake_job.as_ref().map_or_else(
                                || "no depth maps".to_owned(),
                                |j| format!("{} ... {:.0} %", j.what, 100.0 * j.fraction()),
                            )
                        };
                        ui.painter().text(
                            rect.center(),
                            egui::Align2::CENTER_CENTER,
                            text,
                            egui::FontId::proportional(14.0),
                            Color32::LIGHT_GRAY,
                        );
                        responses.push(r);
                        return;
                    }
                    let id = errors_now
                        .and_then(|e| e.sides.get(k))
                        .map_or(self.sides[k].texture_id, |e| e.texture.id());
                    let r = ui.add(
                        egui::Image::new(egui::load::SizedTexture::new(id, size))
                            .sense(egui::Sense::click_and_drag()),
                    );
                    if self.settings.view == ViewMode::Error && errors_now.is_none() {
                        let frac = self.error_job.as_ref().map_or(0.0, |(_, j)| j.fraction());
                        let bar = egui::Rect::from_center_size(
                            r.rect.center(),
                            egui::vec2(side_w * 0.8, 22.0),
                        );
                        ui.put(
                            bar,
                            egui::ProgressBar::new(frac)
                                .text(format!("error against exact ... {:.0} %", 100.0 * frac)),
                        );
                    }
                    responses.push(r);
                });
            }
        });
        if let Some(title) = legend_title {
            let (top, integer) = if self.settings.view == ViewMode::Error {
                (ERROR_SCALE_TEXELS, false)
            } else {
                (self.settings.heatmap_max as f32, true)
            };
            legend::legend(
                ui,
                &title,
                top,
                integer,
                (avail.x * 0.6).clamp(200.0, 600.0),
            );
        }
        let range = self.scene.theta_range();
        for r in &responses {
            if r.dragged() {
                let d = r.drag_delta();
                if d != egui::Vec2::ZERO {
                    self.orbit.drag(d.x, d.y, range);
                    self.dirty = true;
                }
            }
            if r.double_clicked() {
                self.orbit = Orbit::new(self.scene.default_view());
                self.dirty = true;
            }
            if r.hovered() {
                let scroll = ui.input(|i| i.smooth_scroll_delta.y);
                if scroll != 0.0 {
                    self.orbit.wheel(scroll);
                    self.dirty = true;
                }
            }
        }
        // With "draw every frame" the same view is drawn again for its timings: the frame's
        // content (and an error map of it) stays valid.
        if self.dirty || self.settings.continuous {
            let changed = std::mem::take(&mut self.dirty);
            if let Err(e) = self.render(changed) {
                self.report(e.context("drawing the view"));
            }
        }
    }

    fn browser_ui(&mut self, ui: &mut egui::Ui) {
        let Some(set) = self.maps.clone() else {
            ui.label("no depth maps yet (the bake is running)");
            return;
        };
        let d = set.directions;
        self.browser.azimuth_bin = self.browser.azimuth_bin.min(d.azimuth - 1);
        self.browser.polar_bin = self.browser.polar_bin.min(d.polar - 1);
        ui.horizontal(|ui| {
            ui.add(
                egui::Slider::new(&mut self.browser.azimuth_bin, 0..=d.azimuth - 1)
                    .text("azimuth bin"),
            );
            ui.add(
                egui::Slider::new(&mut self.browser.polar_bin, 0..=d.polar - 1).text("polar bin"),
            );
        });
        let layer = d.layer(self.browser.polar_bin, self.browser.azimuth_bin);
        let (polar, azimuth) = d.angles(layer);
        ui.label(format!(
            "layer {layer} of {}: direction polar {:.1} deg, azimuth {:.1} deg ({}^2 texels; white = deep)",
            d.count(),
            polar.to_degrees(),
            azimuth.to_degrees(),
            set.resolution
        ));
        let stale = self
            .browser
            .texture
            .as_ref()
            .is_none_or(|(g, l, _)| *g != self.maps_gen || *l != layer);
        if stale {
            let r = set.resolution;
            let pixels: Vec<Color32> = (0..r * r)
                .map(|i| {
                    let v = set.texel(layer, i % r, i / r);
                    Color32::from_gray((v.clamp(0.0, 1.0) * 255.0).round() as u8)
                })
                .collect();
            let image = egui::ColorImage::new([r as usize, r as usize], pixels);
            let tex = ui
                .ctx()
                .load_texture("depth map", image, egui::TextureOptions::NEAREST);
            self.browser.texture = Some((self.maps_gen, layer, tex));
        }
        if let Some((_, _, tex)) = &self.browser.texture {
            let side = ui.available_size().min_elem().max(64.0);
            ui.image(egui::load::SizedTexture::new(
                tex.id(),
                egui::vec2(side, side),
            ));
        }
    }
}

/// The error maps of an error job's outcome, as textures.
fn error_view(ctx: &egui::Context, frame_gen: u64, outcome: ErrorOutcome) -> ErrorView {
    let sides = outcome
        .into_iter()
        .enumerate()
        .map(|(k, (errors, w, h))| {
            let stats = metrics::summarise(&errors);
            let pixels: Vec<Color32> = errors
                .iter()
                .map(|e| {
                    let [r, g, b] = match e {
                        Some(e) => heatmap::heatmap_color(e.texels as f32 / ERROR_SCALE_TEXELS),
                        None => heatmap::NO_RELIEF_SRGB,
                    };
                    Color32::from_rgb(r, g, b)
                })
                .collect();
            let image = egui::ColorImage::new([w as usize, h as usize], pixels);
            let texture = ctx.load_texture(
                format!("error map {k}"),
                image,
                egui::TextureOptions::LINEAR,
            );
            SideErrors { stats, texture }
        })
        .collect();
    ErrorView { frame_gen, sides }
}

/// A menu labelled `label` of every method, choosing `choice`.
fn method_menu(ui: &mut egui::Ui, label: &str, choice: &mut MethodChoice) {
    egui::ComboBox::from_label(label)
        .selected_text(choice.name())
        .show_ui(ui, |ui| {
            for m in MethodChoice::ALL {
                ui.selectable_value(choice, m, m.name());
            }
        });
}

/// The title over side `k` showing method `m`.
fn side_title(settings: &Settings, k: usize, m: MethodChoice) -> String {
    if settings.split {
        if k == 0 {
            format!("baseline: {}", m.name())
        } else {
            format!("accelerated: {}", m.name())
        }
    } else {
        format!("method: {}", m.name())
    }
}

/// The last component of a path (or the whole name when it has none).
fn short_name(name: &str) -> String {
    Path::new(name)
        .file_name()
        .map_or_else(|| name.to_owned(), |f| f.to_string_lossy().into_owned())
}

/// A byte count in KiB or MiB.
fn bytes(n: usize) -> String {
    if n >= 1 << 20 {
        format!("{:.2} MiB", n as f64 / f64::from(1 << 20))
    } else {
        format!("{:.1} KiB", n as f64 / 1024.0)
    }
}
