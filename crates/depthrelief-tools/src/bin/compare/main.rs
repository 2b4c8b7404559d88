//! `compare`: the README's comparison of every method, at its usual defaults and at the cheapest
//! settings that reach ≤ 1 % and ≤ 0.1 % wrong surface, on the three scenes of the trade-off
//! sweep at θ = 0°, 45°, 60°, 70°, 80°, 85°: fetches (every texture instruction, the mean and
//! charged by 8- and 32-lane groups), GPU ms (median of alternated rounds), wrong-surface share
//! and p99 error against the exact intersector on the same pixels, memory and build time of the
//! method's baked data.
//!
//! ```text
//! cargo run --release -p depthrelief-tools --bin compare -- --out docs/comparison
//! ```
//!
//! See this tool's `README.md`. The cheapest settings are searched on the CPU reference at
//! `--search-size` (each method's ladder of steps, cheapest first, the first under each floor), then
//! measured like the defaults at `--size`. Then the ground scene: every method with and
//! without footprint-aware tracing against the supersampled reference ([`ground_rows`]).
//! Writes `comparison.csv`, `comparison.md` and `ground.csv` (all-or-nothing).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Parser;
use depthrelief::bake::atomic::write_set_atomic;
use depthrelief::bake::baked::ConeKind;
use depthrelief::bake::exact;
use depthrelief::bake::methods::auto::{AutoCost, AutoMethodBudget};
use depthrelief::bake::methods::{
    BakedData, DataSettings, Method, MethodData, MethodId, MethodSettings,
};
use depthrelief::bake::metrics::pixel_error_from;
use depthrelief::bake::record::{RayRecord, SIMD_GROUP_32, SIMD_GROUP_8};
use depthrelief::bake::scene::{self, Camera, SceneKind, SceneParams};
use depthrelief::bake::{shade, HeightField, ViewRay};
use depthrelief::render::{
    set_camera, GpuContext, HeadlessTarget, Material, Mesh, MeshBuffers, ReliefRenderer,
};
use rayon::prelude::*;

const DEPTH_SCALE: f32 = 0.1;
const THETAS: [f32; 6] = [0.0, 45.0, 60.0, 70.0, 80.0, 85.0];
/// Azimuth of the plane views (off the axes and the direction bins' centres).
const PLANE_AZIMUTH: f32 = 30.0;
const PLANE_HALF_EXTENT: f32 = 400.0;
/// The accuracy floors of the "cheapest setting" searches: at most 1 % and at most 0.1 % of the
/// pixels on a wrong surface, each with its row label.
const FLOORS: [(f64, &str); 2] = [(0.01, "cheapest ≤ 1 %"), (0.001, "cheapest ≤ 0.1 %")];

/// The comparison table of every method (README).
#[derive(Debug, Parser)]
#[command(name = "compare")]
struct Args {
    /// Folder for comparison.csv and comparison.md.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Image size of the measured points (CPU figures and GPU time), square.
    #[arg(long, default_value_t = 512)]
    size: u32,
    /// Image size of the search for the cheapest setting at ≤ 1 % (CPU), square.
    #[arg(long, default_value_t = 192)]
    search_size: u32,
    /// GPU rounds per view (every point drawn once per round, the median kept).
    #[arg(long, default_value_t = 5)]
    rounds: u32,
    /// No GPU timing (CPU figures only).
    #[arg(long)]
    no_gpu: bool,
    /// Only these scenes (default, rocks, bevy-cube, ground), comma-separated.
    #[arg(long, value_delimiter = ',')]
    scenes: Vec<String>,
    /// Only these view angles, comma-separated degrees.
    #[arg(long, value_delimiter = ',')]
    thetas: Vec<f32>,
    /// More plane scenes: height maps of your own (PNG or EXR, white = high), each compared
    /// like the rocks and named by its file stem; comma-separated.
    #[arg(long, value_name = "FILE,FILE", value_delimiter = ',')]
    height: Vec<PathBuf>,
    /// The ground scene's supersampled reference: N x N rays per pixel.
    #[arg(long, value_name = "N", default_value_t = 8, value_parser = clap::value_parser!(u32).range(1..=64))]
    ground_rate: u32,
}

/// The scene of the ground section (not one of the view-angle scenes).
const GROUND: &str = "ground";
/// The ground section's height map (one of the shared scenes).
const GROUND_MAP: &str = "rocks";

/// One row of the ground section: a method at its default setting, with or without
/// footprint-aware tracing.
struct GroundRow {
    method: &'static str,
    /// The fade start of the footprint-aware mode (none without).
    fade_start: Option<f32>,
    figures: depthrelief_tools::ground::Figures,
    gpu_ms: Option<f64>,
}

/// The ground section: every compared method at its default setting on the ground scene
/// (the rocks), without and with footprint-aware tracing at `LodParams::for_method`, against
/// the `rate` × `rate` supersampled reference; GPU ms of the two modes alternated.
fn ground_rows(ctx: Option<&GpuContext>, args: &Args) -> Result<(String, Vec<GroundRow>)> {
    use depthrelief::bake::baked::MinPyramid;
    use depthrelief::bake::horizon::{supersampled_reference, visible_base, FrameScene};
    use depthrelief::bake::lod::LodParams;
    use depthrelief_tools::ground::{measure, GpuTiming};

    let spec = depthrelief_tools::scenes::select(&[GROUND_MAP])?
        .into_iter()
        .next()
        .context("the ground's height map")?;
    let field = spec.load()?;
    let params =
        SceneParams::new(SceneKind::Ground, args.size, args.size).with_depth_scale(DEPTH_SCALE);
    let scene = FrameScene {
        params,
        field: &field,
        light_world: shade::default_light(),
    };
    eprintln!(
        "ground: baking, the {0} x {0} reference ...",
        args.ground_rate
    );
    // The default has the lowest fade start of `LodParams::for_method`: a base for every method.
    let data = MethodData::build_for(compared(), &field, &DataSettings::new(DEPTH_SCALE))?
        .with_lod(&field, visible_base(&field, &LodParams::default()));
    let lod_data = data.lod_data().context("footprint-aware data")?;
    let pyramid = data
        .pyramid
        .clone()
        .unwrap_or_else(|| MinPyramid::build(&field));
    let reference = supersampled_reference(&scene, &pyramid, args.ground_rate)?;
    let mut timing = match ctx {
        Some(c) => Some(GpuTiming::new(c, &field, &data, &params, &lod_data)?),
        None => None,
    };
    let mut rows = Vec::new();
    for id in compared() {
        let method = id.default_method();
        let tracer = data.tracer(&field, method)?;
        let lod = LodParams::for_method(id);
        let ms = match timing.as_mut() {
            Some(t) => Some(t.time(&method, (&lod, &lod_data), args.rounds)?),
            None => None,
        };
        for with in [false, true] {
            let l = with.then_some((&lod, &lod_data));
            let (_, figures) = measure(&scene, &tracer, l, &reference)?;
            rows.push(GroundRow {
                method: id.name(),
                fade_start: with.then_some(lod.fade_start),
                figures,
                gpu_ms: ms.map(|m| if with { m.1 } else { m.0 }),
            });
        }
        eprintln!("ground: {} done", id.name());
    }
    Ok((spec.height_map.to_owned(), rows))
}

/// A scene: its field and camera kind.
struct SceneSpec {
    name: &'static str,
    kind: SceneKind,
    field: HeightField,
}

/// The scenes of `--scenes` (the tools' shared [`depthrelief_tools::scenes`]), loaded.
fn scenes(only: &[String]) -> Result<Vec<SceneSpec>> {
    depthrelief_tools::scenes::select(only)?
        .into_iter()
        .map(|s| {
            Ok(SceneSpec {
                name: s.name,
                kind: s.kind,
                field: s.load()?,
            })
        })
        .collect()
}

/// A scene's baked data ([`MethodData`], every piece a compared method reads) with each
/// piece's GPU bytes and build time (ms).
struct Baked {
    data: MethodData,
    /// `(piece, bytes, ms)` for the depth maps, the pyramid, the safe starts and each cone map
    /// ([`BakedData`] with that piece alone).
    costs: Vec<(BakedData, usize, f64)>,
}

impl Baked {
    fn new(field: &HeightField) -> Result<Self> {
        let settings = DataSettings::new(DEPTH_SCALE);
        let mut data = MethodData {
            depth_scale: DEPTH_SCALE,
            ..MethodData::default()
        };
        let pieces = [
            BakedData {
                depth_maps: true,
                ..BakedData::NONE
            },
            BakedData {
                pyramid: true,
                ..BakedData::NONE
            },
            BakedData {
                safe_starts: true,
                ..BakedData::NONE
            },
            BakedData {
                cones: Some(ConeKind::Conservative),
                ..BakedData::NONE
            },
            BakedData {
                cones: Some(ConeKind::Relaxed),
                ..BakedData::NONE
            },
        ];
        let mut costs = Vec::new();
        for piece in pieces {
            if !compared().any(|m| reads_piece(m.info().reads, piece)) {
                continue;
            }
            let t = Instant::now();
            data.add(piece, field, &settings)
                .with_context(|| piece.names().join(", "))?;
            let ms = ms(t);
            let bytes = match piece {
                BakedData {
                    depth_maps: true, ..
                } => data.maps.as_ref().map_or(0, |m| m.byte_size()),
                BakedData { pyramid: true, .. } => {
                    data.pyramid.as_ref().map_or(0, |p| p.byte_size())
                }
                BakedData {
                    safe_starts: true, ..
                } => data.starts.as_ref().map_or(0, |s| s.byte_size()),
                BakedData { cones: Some(k), .. } => data.cone_map(k).map_or(0, |c| c.byte_size()),
                _ => 0,
            };
            costs.push((piece, bytes, ms));
        }
        Ok(Self { data, costs })
    }

    /// GPU bytes and build ms of what `method` reads beside the height map.
    fn cost(&self, method: &Method) -> (usize, f64) {
        let reads = method.info().reads;
        self.costs
            .iter()
            .filter(|(piece, _, _)| reads_piece(reads, *piece))
            .fold((0, 0.0), |(b, t), (_, bytes, ms)| (b + bytes, t + ms))
    }
}

/// Whether `reads` includes the one piece of `piece`.
fn reads_piece(reads: BakedData, piece: BakedData) -> bool {
    (piece.depth_maps && reads.depth_maps)
        || (piece.pyramid && reads.pyramid)
        || (piece.safe_starts && reads.safe_starts)
        || (piece.cones.is_some() && piece.cones == reads.cones)
}

fn ms(t: Instant) -> f64 {
    t.elapsed().as_secs_f64() * 1e3
}

/// The methods compared: every method of the registry with a ladder (all but the exact
/// intersector, the ground truth every figure is measured against).
fn compared() -> impl Iterator<Item = MethodId> {
    MethodId::ALL
        .into_iter()
        .filter(|m| m.info().ladder.is_some())
}

/// A short label of a method's setting ([`Method::setting_label`], and the layout of the
/// direction bake where the method reads one).
fn setting(method: &Method) -> String {
    let reads = method.info().reads;
    if reads.depth_maps || reads.safe_starts {
        format!("{}, 32x16 @ 32²", method.setting_label())
    } else {
        method.setting_label()
    }
}

/// The rays of a view (with their pixels) and their exact hits.
struct View {
    rays: Vec<ViewRay>,
    /// The pixel (row-major index) of each ray.
    pixels: Vec<usize>,
    /// The image side.
    size: u32,
    exact: Vec<f64>,
}

fn view_of(spec: &SceneSpec, theta: f32, size: u32) -> Result<(SceneParams, View)> {
    let az = match spec.kind {
        SceneKind::Plane => PLANE_AZIMUTH,
        SceneKind::Sphere | SceneKind::Ground => 0.0,
    };
    let params = SceneParams::new(spec.kind, size, size)
        .with_view(az, theta)
        .with_depth_scale(DEPTH_SCALE);
    let (pixels, rays): (Vec<usize>, Vec<ViewRay>) = scene::pixel_rays(&params)
        .context("scene")?
        .into_iter()
        .enumerate()
        .filter_map(|(i, p)| p.map(|p| (i, p.ray)))
        .unzip();
    let exact = rays
        .par_iter()
        .map(|r| exact::first_hit(&spec.field, r).d)
        .collect();
    Ok((
        params,
        View {
            rays,
            pixels,
            size,
            exact,
        },
    ))
}

/// CPU figures of one method on one view.
#[derive(Clone, Copy, Debug, Default)]
struct Figures {
    fetches: f64,
    /// Fetches charged by 8- and 32-lane groups (`RayRecord::group_fetches`).
    charged_8: f64,
    charged_32: f64,
    wrong: f64,
    p99: f64,
}

fn measure(field: &HeightField, baked: &Baked, method: &Method, view: &View) -> Result<Figures> {
    let tracer = baked.data.tracer(field, *method)?;
    let per: Vec<(u32, bool, f64, depthrelief::bake::methods::Trace)> = view
        .rays
        .par_iter()
        .zip(&view.exact)
        .map(|(r, &e)| {
            let t = tracer.trace(r);
            let err = pixel_error_from(field, r, t.hit_d, e);
            (
                t.height_fetches + t.depthmap_fetches,
                err.wrong_surface(),
                err.texels,
                t,
            )
        })
        .collect();
    let mut record = RayRecord::new(view.size, view.size);
    for ((&i, r), p) in view.pixels.iter().zip(&view.rays).zip(&per) {
        record.set(i, r, p.3.hit_d, p.3.height_fetches, p.3.depthmap_fetches);
    }
    let n = per.len().max(1) as f64;
    let mut texels: Vec<f64> = per.iter().map(|p| p.2).collect();
    texels.sort_by(f64::total_cmp);
    let p99 = texels
        .get(((texels.len() as f64 * 0.99) as usize).min(texels.len().saturating_sub(1)))
        .copied()
        .unwrap_or(0.0);
    Ok(Figures {
        fetches: per.iter().map(|p| f64::from(p.0)).sum::<f64>() / n,
        charged_8: record.group_fetches(SIMD_GROUP_8),
        charged_32: record.group_fetches(SIMD_GROUP_32),
        wrong: per.iter().filter(|p| p.1).count() as f64 / n,
        p99,
    })
}

/// The `method` of the rows `Method::auto` chose.
const AUTO: &str = "auto";
/// The `method` of the row that measures the frame without a trace: relief at one linear step
/// and no halving, whose one sample lies at depth 1, solid by definition, so it fetches nothing
/// (`docs/method.md` §5); what is left is the frame's raster, shading and record. No method
/// that fetches can be faster.
const NO_FETCH: &str = "no-fetch";

/// The trace of [`NO_FETCH`].
fn floor_method() -> Method {
    Method::Relief(depthrelief::bake::methods::ReliefParams {
        linear: 1,
        binary: 0,
    })
}

/// What `Method::auto` said at one row and floor.
struct AutoNote {
    scene: &'static str,
    theta: f32,
    floor: f64,
    /// Its reason, or why nothing was chosen.
    choice: Option<String>,
    /// Seconds the choice took (the sample's traces, shared by the floors of a row).
    seconds: f64,
}

/// The fastest row (GPU ms) among `rows` of one scene and θ that meets `floor` on the rendered
/// frame and passes `pick`.
fn fastest<'a>(
    rows: &'a [Row],
    scene: &str,
    theta: f32,
    floor: f64,
    pick: impl Fn(&Row) -> bool,
) -> Option<&'a Row> {
    rows.iter()
        .filter(|r| r.scene == scene && r.theta == theta && r.figures.wrong <= floor)
        .filter(|r| r.gpu_ms.is_some() && pick(r))
        .min_by(|a, b| a.gpu_ms.unwrap_or(0.0).total_cmp(&b.gpu_ms.unwrap_or(0.0)))
}

/// Whether a row's method is one of the project's own (the registry's `ours`).
fn ours(r: &Row) -> Option<bool> {
    r.method.parse::<MethodId>().ok().map(|m| m.info().ours)
}

/// The section on speed at equal accuracy: per scene, θ and floor, the fastest row of the
/// project's methods against the fastest of the peers, and `Method::auto`'s choice against the
/// fastest of all (GPU ms, the same rounds).
fn fastest_markdown(rows: &[Row], autos: &[AutoNote]) -> String {
    let mut s = String::from(
        "## Fastest at equal accuracy, and `Method::auto`\n\nPer row and floor, among the rows above that meet the floor on the rendered frame (defaults and cheapest settings): the fastest of the project's methods (`depthmap`, `depthmap-exact`) and of the peers, by GPU ms, and their ratio (peer / ours: above 1 when ours is faster). Peer / no-fetch frame: the fastest peer over the frame without a trace (the row `no-fetch`: relief at 1 + 0 steps, whose one sample is solid by definition and fetches nothing), the most any method that fetches could be faster than that peer. Then `Method::auto` with that budget: its choice, its wrong surface on the frame, its GPU ms over the fastest row of any method that meets the floor. Its cost model: fetches charged by 8-lane groups, fitted to the adapter per method on three views of the scene itself (`depthrelief_tools::auto_cost`); its sample: the row's scene at its θ from 2 azimuths, one 8 × 4 tile in 16 of a 512² frame, within 70 % of the budget in each.\n\n| scene | θ | floor | fastest of ours | ms | fastest peer | ms | peer / ours | peer / no-fetch frame | auto's choice | wrong | ms | auto / fastest | meets | selection s |\n| --- | ---: | ---: | --- | ---: | --- | ---: | ---: | ---: | --- | ---: | ---: | ---: | --- | ---: |\n",
    );
    let label = |r: &Row| format!("{} {}", r.method, r.setting);
    for a in autos {
        let ours_best = fastest(rows, a.scene, a.theta, a.floor, |r| ours(r) == Some(true));
        let peer_best = fastest(rows, a.scene, a.theta, a.floor, |r| ours(r) == Some(false));
        let any_best = fastest(rows, a.scene, a.theta, a.floor, |r| ours(r).is_some());
        let no_fetch = rows
            .iter()
            .find(|r| r.scene == a.scene && r.theta == a.theta && r.method == NO_FETCH);
        let floor_label = FLOORS.iter().find(|f| f.0 == a.floor).map_or("", |f| f.1);
        let auto_row = rows.iter().find(|r| {
            r.scene == a.scene && r.theta == a.theta && r.method == AUTO && r.which == floor_label
        });
        let ms = |r: Option<&Row>| {
            r.and_then(|r| r.gpu_ms)
                .map_or("–".into(), |m| format!("{m:.1}"))
        };
        let ratio = |a: Option<&Row>, b: Option<&Row>| match (
            a.and_then(|r| r.gpu_ms),
            b.and_then(|r| r.gpu_ms),
        ) {
            (Some(x), Some(y)) if y > 0.0 => format!("{:.2}", x / y),
            _ => "–".into(),
        };
        let (choice, wrong, meets) = match auto_row {
            Some(r) => (
                r.setting.clone(),
                format!("{:.2} %", 100.0 * r.figures.wrong),
                if r.figures.wrong <= a.floor {
                    "yes"
                } else {
                    "no"
                },
            ),
            None => (a.choice.clone().unwrap_or_default(), "–".into(), "–"),
        };
        s.push_str(&format!(
            "| {} | {} | {} % | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1} |\n",
            a.scene,
            a.theta,
            100.0 * a.floor,
            ours_best.map_or("none".into(), label),
            ms(ours_best),
            peer_best.map_or("none".into(), label),
            ms(peer_best),
            ratio(peer_best, ours_best),
            ratio(peer_best, no_fetch),
            choice,
            wrong,
            ms(auto_row),
            ratio(auto_row, any_best),
            meets,
            a.seconds,
        ));
    }
    s.push('\n');
    s
}

/// One row of the table.
struct Row {
    scene: &'static str,
    theta: f32,
    method: &'static str,
    which: &'static str,
    setting: String,
    figures: Figures,
    gpu_ms: Option<f64>,
    bytes: usize,
    bake_ms: f64,
}

/// The GPU side of one scene: one material per compared method, each from the baked data it
/// reads.
struct GpuScene<'a> {
    ctx: &'a GpuContext,
    renderer: ReliefRenderer,
    materials: Vec<(MethodId, Material)>,
    mesh: MeshBuffers,
    target: HeadlessTarget,
}

impl<'a> GpuScene<'a> {
    fn new(ctx: &'a GpuContext, spec: &SceneSpec, baked: &Baked, size: u32) -> Result<Self> {
        let renderer = ReliefRenderer::new(&ctx.device)?;
        let mut materials = Vec::new();
        for id in compared() {
            let m = renderer.material(
                &ctx.device,
                &ctx.queue,
                &spec.field,
                &id.default_method(),
                &baked.data,
            )?;
            materials.push((id, m));
        }
        let mesh = Mesh::for_scene(spec.kind);
        let mesh = MeshBuffers::new(&ctx.device, &mesh.vertices, &mesh.indices)?;
        let target = HeadlessTarget::new(ctx, size, size)?;
        Ok(Self {
            ctx,
            renderer,
            materials,
            mesh,
            target,
        })
    }

    /// Median GPU ms of each method over `rounds` alternated rounds (after one warm-up each).
    fn time(&mut self, params: &SceneParams, methods: &[Method], rounds: u32) -> Result<Vec<f64>> {
        let near_far = (0.01, 4.0 * PLANE_HALF_EXTENT);
        depthrelief_tools::timing::alternated_medians(methods.len(), rounds, |k| {
            let m = &methods[k];
            let material = &self
                .materials
                .iter()
                .find(|x| x.0 == m.id())
                .context("a material per compared method")?
                .1;
            // The material's uniforms (its method block from its baked data), the scene's
            // camera and light; `render_timed` sets `m`'s parameters.
            let mut u = *material.uniforms();
            u.set_light(shade::default_light());
            set_camera(&mut u, &Camera::new(params), near_far.0, near_far.1);
            let t = self.target.render_timed(
                self.ctx,
                &mut self.renderer,
                material.gpu(),
                &self.mesh,
                m,
                &u,
            )?;
            Ok(t.ms)
        })
    }
}

fn main() -> Result<()> {
    let args = Args::parse();
    let with_ground = args.scenes.is_empty() || args.scenes.iter().any(|s| s == GROUND);
    let others: Vec<String> = args
        .scenes
        .iter()
        .filter(|s| *s != GROUND)
        .cloned()
        .collect();
    let mut specs = if !args.scenes.is_empty() && others.is_empty() {
        Vec::new()
    } else {
        scenes(&others)?
    };
    for path in &args.height {
        let field = depthrelief::bake::load::load(path, Default::default())
            .with_context(|| format!("--height {}", path.display()))?;
        let stem = path.file_stem().map_or_else(
            || path.display().to_string(),
            |s| s.to_string_lossy().into_owned(),
        );
        // A name for the tables; the tool runs once, so the few bytes stay for its life.
        specs.push(SceneSpec {
            name: Box::leak(stem.into_boxed_str()),
            kind: SceneKind::Plane,
            field,
        });
    }
    let thetas: Vec<f32> = if args.thetas.is_empty() {
        THETAS.to_vec()
    } else {
        args.thetas.clone()
    };
    let ctx = if args.no_gpu {
        None
    } else {
        Some(GpuContext::new_headless().context("GPU (--no-gpu for the CPU figures only)")?)
    };
    let adapter = ctx
        .as_ref()
        .map_or_else(|| "none".to_owned(), |c| c.adapter_info().name);
    let t0 = Instant::now();
    let mut rows: Vec<Row> = Vec::new();
    let mut autos: Vec<AutoNote> = Vec::new();
    for spec in &specs {
        eprintln!("{}: baking (depth maps, pyramid, cone maps) ...", spec.name);
        let baked = Baked::new(&spec.field)?;
        let mut gpu = match &ctx {
            Some(c) => Some(GpuScene::new(c, spec, &baked, args.size)?),
            None => None,
        };
        // `Method::auto`'s cost: fitted to the adapter on this field's plane views, or the
        // charged fetches without one.
        let auto_methods = AutoMethodBudget::default().methods;
        let cost = match &ctx {
            Some(c) => {
                eprintln!("{}: fitting the auto cost to the GPU ...", spec.name);
                depthrelief_tools::auto_cost::calibrate(
                    c,
                    &spec.field,
                    &baked.data,
                    &auto_methods,
                    spec.kind,
                    args.rounds.min(3),
                )?
            }
            None => AutoCost::fetches(),
        };
        for &theta in &thetas {
            let (_, search) = view_of(spec, theta, args.search_size)?;
            let (params, view) = view_of(spec, theta, args.size)?;
            let mut points: Vec<(&'static str, &'static str, Method)> = Vec::new();
            for id in compared() {
                points.push((id.name(), "default", id.default_method()));
                // The ladder walked once, cheapest first: the first setting under each floor.
                let ladder = id.ladder(&MethodSettings::default());
                let mut found: Vec<Option<Method>> = vec![None; FLOORS.len()];
                for m in &ladder {
                    let wrong = measure(&spec.field, &baked, m, &search)?.wrong;
                    for (k, (floor, _)) in FLOORS.iter().enumerate() {
                        if found[k].is_none() && wrong <= *floor {
                            found[k] = Some(*m);
                        }
                    }
                    if found.iter().all(Option::is_some) {
                        break;
                    }
                }
                for ((_, label), m) in FLOORS.iter().zip(found) {
                    if let Some(m) = m {
                        points.push((id.name(), label, m));
                    }
                }
            }
            points.push((NO_FETCH, "no fetch", floor_method()));
            // `Method::auto` at each floor, its sample frames of the row's own scene at its θ
            // (a plane's polar angle, the sphere's latitude). Measured once with the loosest
            // budget, chosen again per floor from the kept figures.
            let mut budget = AutoMethodBudget::default()
                .with_max_wrong_share(1.0)
                .with_thetas(&[theta]);
            budget.scene = spec.kind;
            let sample = Method::auto(&spec.field, &baked.data, &budget, &cost)?;
            for (floor, label) in FLOORS {
                match sample.rechoose(floor, &cost) {
                    Ok(c) => {
                        points.push((AUTO, label, c.method));
                        autos.push(AutoNote {
                            scene: spec.name,
                            theta,
                            floor,
                            choice: Some(c.reason.clone()),
                            seconds: c.seconds,
                        });
                    }
                    Err(e) => autos.push(AutoNote {
                        scene: spec.name,
                        theta,
                        floor,
                        choice: Some(format!("none: {e}")),
                        seconds: sample.seconds,
                    }),
                }
            }
            let figures: Vec<Figures> = points
                .iter()
                .map(|p| measure(&spec.field, &baked, &p.2, &view))
                .collect::<Result<_>>()?;
            let times = match gpu.as_mut() {
                Some(g) => {
                    let ms: Vec<Method> = points.iter().map(|p| p.2).collect();
                    g.time(&params, &ms, args.rounds)?
                        .into_iter()
                        .map(Some)
                        .collect()
                }
                None => vec![None; points.len()],
            };
            for ((p, f), t) in points.iter().zip(figures).zip(times) {
                let (bytes, bake_ms) = baked.cost(&p.2);
                rows.push(Row {
                    scene: spec.name,
                    theta,
                    method: p.0,
                    which: p.1,
                    // An auto row names the method it chose.
                    setting: if p.0 == AUTO {
                        format!("{} {}", p.2.name(), setting(&p.2))
                    } else {
                        setting(&p.2)
                    },
                    figures: f,
                    gpu_ms: t,
                    bytes,
                    bake_ms,
                });
            }
            eprintln!(
                "{} θ {theta}: {} points, {:.0} s so far",
                spec.name,
                points.len(),
                t0.elapsed().as_secs_f64()
            );
        }
    }
    let ground = if with_ground {
        Some(ground_rows(ctx.as_ref(), &args)?)
    } else {
        None
    };
    let csv = to_csv(&rows);
    let mut md = to_markdown(&rows, &args, &adapter, t0.elapsed().as_secs_f64());
    md.push_str(&fastest_markdown(&rows, &autos));
    let mut files = vec![("comparison.csv", csv.into_bytes())];
    if let Some((map, g)) = &ground {
        md.push_str(&ground_markdown(map, g, &args));
        files.push(("ground.csv", ground_csv(g).into_bytes()));
    }
    files.push(("comparison.md", md.into_bytes()));
    std::fs::create_dir_all(&args.out).with_context(|| args.out.display().to_string())?;
    let refs: Vec<(&str, &[u8])> = files.iter().map(|(n, b)| (*n, b.as_slice())).collect();
    write_set_atomic(&args.out, &refs)
        .with_context(|| format!("writing into {}", args.out.display()))?;
    println!(
        "compare: {} rows in {:.0} s -> {}",
        rows.len(),
        t0.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}

fn to_csv(rows: &[Row]) -> String {
    let mut s = String::from(
        "scene,theta,method,which,setting,mean_fetches,wrong_surface_share,p99_err_texels,gpu_ms,memory_bytes,bake_ms,charged_8,charged_32\n",
    );
    for r in rows {
        s.push_str(&format!(
            "{},{},{},{},\"{}\",{:.3},{:.6},{:.3},{},{},{:.1},{:.3},{:.3}\n",
            r.scene,
            r.theta,
            r.method,
            r.which,
            r.setting,
            r.figures.fetches,
            r.figures.wrong,
            r.figures.p99,
            r.gpu_ms.map_or(String::new(), |m| format!("{m:.2}")),
            r.bytes,
            r.bake_ms,
            r.figures.charged_8,
            r.figures.charged_32,
        ));
    }
    s
}

fn bytes_label(b: usize) -> String {
    if b == 0 {
        "–".to_owned()
    } else if b >= 1 << 20 {
        format!("{:.1} MiB", b as f64 / f64::from(1 << 20))
    } else {
        format!("{} KiB", b / 1024)
    }
}

fn to_markdown(rows: &[Row], args: &Args, adapter: &str, secs: f64) -> String {
    let mut s = format!(
        "# Every method on the same pixels\n\n`cargo run --release -p depthrelief-tools --bin compare -- {}` \
         ({}² pixels, search for the cheapest setting at {}², GPU: {adapter}, median of {} \
         alternated rounds; {secs:.0} s). Fetches: every texture instruction (docs/method.md §5), the mean and charged by 8- and 32-lane groups (each 4 × 2 or 8 × 4 tile paying for its slowest pixel). \
         Wrong: share of relief pixels more than one texel or 0.05 in depth from the exact hit. \
         Memory and bake: the method's baked data beside the height map. Depth maps: 32 × 16 \
         directions at 32², 8 bits, oversampled at 512². The default scene is the pyramids on \
         the sphere (θ is the camera's latitude); the planes are seen from azimuth \
         {PLANE_AZIMUTH}°.\n\n",
        std::env::args().skip(1).collect::<Vec<_>>().join(" "),
        args.size,
        args.search_size,
        args.rounds
    );
    let mut scenes: Vec<&str> = rows.iter().map(|r| r.scene).collect();
    scenes.dedup();
    for scene in scenes {
        s.push_str(&format!(
            "## {scene}\n\n| θ | method | setting | fetches | charged (8 / 32 lanes) | GPU ms | wrong | p99 (texels) | memory | bake |\n| ---: | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n"
        ));
        for r in rows.iter().filter(|r| r.scene == scene) {
            let which = if r.which == "default" {
                String::new()
            } else {
                format!(" ({})", r.which)
            };
            s.push_str(&format!(
                "| {} | {}{} | {} | {:.1} | {:.1} / {:.1} | {} | {:.2} % | {:.2} | {} | {} |\n",
                r.theta,
                r.method,
                which,
                r.setting,
                r.figures.fetches,
                r.figures.charged_8,
                r.figures.charged_32,
                r.gpu_ms.map_or("–".to_owned(), |m| format!("{m:.1}")),
                100.0 * r.figures.wrong,
                r.figures.p99,
                bytes_label(r.bytes),
                if r.bytes == 0 {
                    "–".to_owned()
                } else {
                    format!("{:.0} ms", r.bake_ms)
                },
            ));
        }
        s.push('\n');
    }
    s
}

fn ground_csv(rows: &[GroundRow]) -> String {
    let mut s = String::from(
        "method,footprint_aware,fade_start,mean_fetches,charged_8,charged_32,colour_error_mean,colour_error_p99,wrong_surface_share,faded_share,mean_level,gpu_ms\n",
    );
    for r in rows {
        let f = &r.figures;
        s.push_str(&format!(
            "{},{},{},{:.3},{:.3},{:.3},{:.6},{:.6},{:.6},{:.6},{:.3},{}\n",
            r.method,
            r.fade_start.is_some(),
            r.fade_start.map_or(String::new(), |f| f.to_string()),
            f.mean_fetches,
            f.charged_8,
            f.charged_32,
            f.colour_error_mean,
            f.colour_error_p99,
            f.wrong_surface_share,
            f.faded_share,
            f.mean_level,
            r.gpu_ms.map_or(String::new(), |m| format!("{m:.2}")),
        ));
    }
    s
}

fn ground_markdown(map: &str, rows: &[GroundRow], args: &Args) -> String {
    let mut s = format!(
        "## ground (footprint-aware tracing)\n\nThe ground scene (a floor to the horizon: camera 1.7 above the plane, 15° below the horizon, vertical field of view 60°), {map}, {}² pixels, each method at its default setting without and with footprint-aware tracing at `LodParams::for_method` (`docs/method.md` §11; `docs/horizon` has the flicker along a dolly). Colour error: mean absolute linear difference against the {r} × {r} supersampled reference over relief pixels. Wrong: traced pixels (not faded out) off the exact hit of level 0. Ratios: with / without.\n\n| method | fade start | fetches | charged (8 lanes) | charged (32 lanes) | colour error | p99 | wrong | faded | GPU ms | fetches (8 lanes) with / without | error with / without | GPU with / without |\n| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n",
        args.size,
        r = args.ground_rate
    );
    for pair in rows.chunks(2) {
        let [off, on] = pair else { continue };
        for r in [off, on] {
            let f = &r.figures;
            let ratio = |a: f64, b: f64| {
                if r.fade_start.is_some() && b > 0.0 {
                    format!("{:.3}", a / b)
                } else {
                    String::new()
                }
            };
            s.push_str(&format!(
                "| {} | {} | {:.2} | {:.2} | {:.2} | {:.5} | {:.4} | {:.3} % | {:.1} % | {} | {} | {} | {} |\n",
                r.method,
                r.fade_start.map_or("without".to_owned(), |f| f.to_string()),
                f.mean_fetches,
                f.charged_8,
                f.charged_32,
                f.colour_error_mean,
                f.colour_error_p99,
                100.0 * f.wrong_surface_share,
                100.0 * f.faded_share,
                r.gpu_ms.map_or("–".to_owned(), |m| format!("{m:.1}")),
                ratio(on.figures.charged_8, off.figures.charged_8),
                ratio(on.figures.colour_error_mean, off.figures.colour_error_mean),
                match (on.gpu_ms, off.gpu_ms) {
                    (Some(a), Some(b)) => ratio(a, b),
                    _ => String::new(),
                },
            ));
        }
    }
    s.push('\n');
    s
}
