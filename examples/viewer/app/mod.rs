//! The viewer's state and its egui UI, shared by the `viewer` example (`main.rs`) and its
//! egui_kittest tests (`tests/viewer.rs` includes this module with `#[path]`).
//!
//! [`Viewer::ui`] draws the whole window: settings on the left, statistics on the right, the
//! 3D view (one side, or two methods side by side with the same camera: a baseline on the left,
//! an accelerated method on the right, any of [`viewer_methods`] on either) in the middle.
//! The relief is drawn on the device egui draws with (eframe's or the harness's) into a
//! [`view::SideView`] whose colour egui shows as a texture; bakes, the baked AO, the cone maps
//! and error maps run in [`jobs`] on their own threads, so the window never waits for them.
//!
//! This file holds the state, the options and the rendering; `baking.rs` the jobs and how their
//! results are installed, `panels.rs` the panels' egui code.

/// The flags the viewer shares with the command-line tools.
pub use depthrelief_tools::args;
mod baking;
pub mod camera;
pub mod jobs;
pub mod legend;
mod panels;
pub mod view;

use std::path::{Path, PathBuf};
use std::sync::mpsc::Receiver;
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
    lod::LodParams,
    methods::{Method, MethodData, MethodId, MethodSettings, StartFilter},
    metrics::{ErrorStats, PixelError},
    record::RayRecord,
    shade, Bake, BakeError, BitDepth, DepthMapSet, HeightField,
};
use depthrelief::render::{
    set_camera, AoMode, AoTexture, ConeTexture, DepthMapTexture, Display, GpuContext,
    HeightTexture, LodTextures, MaterialTextures, MeshBuffers, PyramidTexture, ReliefMaterial,
    ReliefRenderer, ReliefUniforms, ShadowMode,
};
use jobs::Job;
use panels::bytes;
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

/// A relief method the viewer draws: an id of the method registry
/// (`depthrelief::bake::methods::REGISTRY`). The menus, the flags and the sides take them from
/// [`viewer_methods`]; the parameters from [`Settings::method_of`].
pub type MethodChoice = MethodId;

/// Every method the viewer draws, in menu order: the registry's methods the GPU draws itself
/// ([`MethodId::gpu_methods`]).
pub fn viewer_methods() -> Vec<MethodChoice> {
    MethodId::gpu_methods()
}

/// The viewer's method named `s` (`--method`), with the names it knows in the error.
pub fn parse_method(s: &str) -> Result<MethodChoice, String> {
    let names = || {
        viewer_methods()
            .iter()
            .map(|m| m.name())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let id: MethodId = s
        .parse()
        .map_err(|_| format!("'{s}' is not a method ({})", names()))?;
    if id.info().gpu.stand_in {
        return Err(format!(
            "'{s}' has no GPU drawing of its own; the viewer draws {}",
            names()
        ));
    }
    Ok(id)
}

/// What the second fetch counter counts over the sides showing `methods`: each method's
/// baked-data counter (the registry's `Counters::baked`), distinct, in menu order, joined with ` / ` (`depth-map`
/// when none reads baked data, where the counter is 0).
pub fn baked_fetch_label(methods: &[MethodChoice]) -> String {
    let mut labels: Vec<&'static str> = Vec::new();
    let shown = viewer_methods().into_iter().filter(|m| methods.contains(m));
    for l in shown.filter_map(|m| m.info().counters.baked) {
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
    /// A heatmap of each pixel's level of detail (`log2` of its footprint in texels).
    Level,
}

impl ViewMode {
    /// The radio button's label.
    pub fn label(self) -> &'static str {
        match self {
            ViewMode::Shaded => "Shaded",
            ViewMode::Heatmap => "Fetch heatmap",
            ViewMode::Error => "Error vs exact",
            ViewMode::DepthMaps => "Depth maps",
            ViewMode::Level => "Level of detail",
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
    /// Self-shadowing of the relief (the shadow tests of `depthrelief_bake::shadow`).
    pub shadows: ShadowMode,
    /// Ambient occlusion: off, at run time from the depth maps, or the AO texture baked from
    /// them (computed in the background whenever the depth maps change).
    pub ao: AoMode,
    /// Render resolution relative to the view's pixels.
    pub render_scale: f32,
    /// Draw every frame (to keep measuring GPU time) instead of on change only.
    pub continuous: bool,
    /// Footprint-aware tracing (`render --lod`) with each method's
    /// [`LodParams::for_method`]; its data is built in the background when first asked for.
    /// Shadows, AO and curved silhouettes are off while it is on, as `render --lod` refuses
    /// them.
    pub lod: bool,
}

impl Settings {
    /// The method `m` with the current parameters.
    pub fn method_of(&self, m: MethodChoice) -> Method {
        m.with_settings(&MethodSettings {
            linear: self.linear,
            binary: self.binary,
            layers: self.layers as f32,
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
            max_iterations: self.max_iterations,
            cone_steps: self.cone_steps,
            min_step: self.cone_min_step,
        })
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
    /// Footprint-aware tracing.
    pub lod: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            scene: SceneChoice::Sphere,
            height: HeightSource::Builtin(Builtin::Pyramids),
            depth_input: false,
            depth_scale: 0.1,
            method: MethodChoice::DepthMap,
            baseline: MethodChoice::Relief,
            accelerated: MethodChoice::DepthMap,
            view: None,
            display: ViewMode::Shaded,
            split: false,
            linear: 32,
            binary: 6,
            layers: 16,
            max_iterations: MethodSettings::default().max_iterations,
            cone_steps: MethodSettings::default().cone_steps,
            cone_min_step: MethodSettings::default().min_step,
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
            lod: false,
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

/// What footprint-aware tracing's data is built for: the height map (`Viewer::height_gen`) and
/// the depth scale's bits (the visible means trace the relief at that scale).
type LodKey = (u64, u32);

/// Footprint-aware tracing's data on the CPU (the visible means' grid goes into the uniforms)
/// and its textures (the material's group 1).
struct LodState {
    key: LodKey,
    data: MethodData,
    textures: LodTextures,
}

/// The top of the level heatmap's scale, levels.
pub const LEVEL_SCALE: u32 = 8;

/// The title of the level heatmap's legend.
pub const LEGEND_LEVEL: &str = "level of detail (log2 of the footprint in texels)";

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
    /// Footprint-aware tracing's data and textures, once built for a height map and depth
    /// scale ([`LodKey`]).
    lod: Option<LodState>,
    /// The running job building it, and what for.
    lod_job: Option<(LodKey, Job<MethodData>)>,
    /// The running `Method::auto` job ([`Viewer::start_auto`]).
    auto_job: Option<Job<Result<depthrelief::bake::methods::auto::MethodChoice, String>>>,
    /// What the last `Method::auto` chose and why.
    pub auto_note: Option<String>,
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
            lod: options.lod,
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
            lod: None,
            lod_job: None,
            auto_job: None,
            auto_note: None,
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
            || self.lod_job.is_some()
            || self.auto_job.is_some()
            || self.lod_wanted()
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
            ViewMode::Shaded | ViewMode::Heatmap | ViewMode::Level => jobs || drawing,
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
}

impl Viewer {
    /// The uniforms of a side seen with `camera`.
    fn uniforms(
        &self,
        camera: &depthrelief::bake::scene::Camera,
        near: f32,
        far: f32,
    ) -> ReliefUniforms {
        let s = &self.settings;
        let mut u = ReliefUniforms::default();
        u.method.depth_scale = s.depth_scale;
        let l = shade::light_direction(s.light_azimuth, s.light_elevation);
        u.light_dir = [l.x, l.y, l.z, 0.0];
        // Every method's parameters; the side's own method is applied again when drawn.
        for m in viewer_methods() {
            u.set_method(&s.method_of(m));
        }
        u.set_addressing(self.field.addressing());
        if self.lod_active() {
            // Footprint-aware frames have no shadow or AO pass (`render --lod` refuses them).
        } else if let Some(set) = &self.maps {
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
            ViewMode::Level => Display::Level,
            _ => Display::Shaded,
        }
        .code();
        u.heatmap_max = if s.view == ViewMode::Level {
            LEVEL_SCALE as f32
        } else {
            s.heatmap_max.max(1) as f32
        };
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
            let mut u = self.uniforms(&cam, near, far);
            let method = self.settings.method_of(m);
            let Some(mut material) = self.material_of(&method) else {
                continue;
            };
            // The exact reference is drawn at level 0, as `render` draws it.
            let lod = self
                .lod
                .as_ref()
                .filter(|_| self.lod_active() && !matches!(method, Method::Exact));
            if let (Some(state), Some(visible)) = (lod, lod.and_then(|l| l.data.visible.as_ref())) {
                u.set_lod(&LodParams::for_method(method.id()), visible);
                self.renderer
                    .bind_lod(&self.gpu.device, &mut material, &state.textures);
            }
            self.sides[k].set_lod(lod.is_some());
            // Every GPU method traces the curved ray; the exact reference is drawn flat.
            let silhouettes =
                self.settings.silhouettes && !matches!(method, Method::Exact) && lod.is_none();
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
}
