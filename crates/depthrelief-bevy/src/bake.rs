//! Baking from Bevy: [`BakeRelief`] on an entity with a [`DepthReliefMaterial`] bakes the
//! relief's data from a loaded height [`Image`] on Bevy's async compute pool, caches the depth
//! maps (and the safe starts) next to the image as `.drdm` files, reloads them when present and
//! compatible, and hands the textures to the material when done.

use std::path::{Path, PathBuf};
use std::time::Instant;

use bevy::asset::{Assets, Handle};
use bevy::ecs::prelude::*;
use bevy::image::Image;
use bevy::log::{error, info};
use bevy::pbr::MeshMaterial3d;
use bevy::tasks::{block_on, poll_once, AsyncComputeTaskPool, Task};
use depthrelief_bake::baked::{
    ConeGenerator, ConeKind, ConeMap, MeanNormals, MinPyramid, SafeStarts,
};
use depthrelief_bake::load::Convention;
use depthrelief_bake::methods::auto::{AutoCost, AutoMethodBudget};
use depthrelief_bake::methods::{DataSettings, Method, MethodData};
use depthrelief_bake::{format, Addressing, Bake, BitDepth, DepthMapSet, Directions, HeightField};

use crate::textures::{height_field_from_image, ReliefData, ReliefTextures};
use crate::{DepthReliefMaterial, ReliefError};

/// The folder Bevy's asset server reads files from, for [`BakeCache::NextToAsset`]. The
/// default is Bevy's: `FileAssetReader::get_base_path()` (the crate's folder under cargo, else
/// the executable's) joined with `assets`; insert your own when `AssetPlugin::file_path` says
/// otherwise.
#[derive(Resource, Clone, Debug, PartialEq, Eq)]
pub struct ReliefAssetRoot(pub PathBuf);

impl Default for ReliefAssetRoot {
    fn default() -> Self {
        Self(bevy::asset::io::file::FileAssetReader::get_base_path().join("assets"))
    }
}

/// Where the baked files go.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum BakeCache {
    /// Next to the height image's file under Bevy's asset folder
    /// (`<asset root>/<path without extension>.drdm`, and `.starts.drdm` for the safe starts),
    /// the asset root being [`ReliefAssetRoot`]. An image with no path (made in code) is not
    /// cached.
    #[default]
    NextToAsset,
    /// At this path (and the same path with `.starts.drdm` for the safe starts).
    At(PathBuf),
    /// Bake every time, write nothing.
    Off,
}

/// Bakes what a material needs from a height image, on an entity that also has a
/// `MeshMaterial3d<DepthReliefMaterial>`. When the image has loaded, the bake runs on the async
/// compute pool; when it is done, the material's textures are replaced (its method and display
/// are kept, its depth scale set to the bake's), this component is removed and [`ReliefBaked`]
/// is inserted. A failure is logged and recorded as [`ReliefBakeFailed`].
#[derive(Component, Clone, Debug)]
pub struct BakeRelief {
    /// The height image (Bevy loads PNGs of 8 or 16 bits as `R8Unorm`/`R16Unorm`, colour PNGs
    /// as `Rgba8UnormSrgb`; the first channel's raw values are used).
    pub image: Handle<Image>,
    /// How the values become depth (white = high by default).
    pub convention: Convention,
    /// Tiling (wrap) or clamp to edge.
    pub addressing: Addressing,
    /// Depth of the relief in uv units.
    pub depth_scale: f32,
    /// Directions of the depth maps (and cells of the safe starts).
    pub directions: Directions,
    /// Side of the stored maps.
    pub resolution: u32,
    /// Side of the oversampled maps.
    pub oversample: u32,
    /// Quantisation.
    pub bits: BitDepth,
    /// Bake the depth maps (`depthmap`).
    pub depth_maps: bool,
    /// Build the min pyramid (`maxmip`, `depthmap-exact`).
    pub pyramid: bool,
    /// Bake the safe starts (`depthmap-exact`).
    pub safe_starts: bool,
    /// Build this kind of cone map (`cone`: conservative, `relaxed-cone`: relaxed).
    pub cones: Option<ConeKind>,
    /// Where the bake is cached.
    pub cache: BakeCache,
    /// Choose the method for the height map first (`Method::auto` within this budget, by
    /// fetches charged by 8-lane groups), then bake what the choice reads and set the
    /// material's method to it. The choice's baked data comes from the candidates' bake (with
    /// this job's directions, resolution, oversample and bits), which is not cached; the
    /// `read` flags above are ignored. `None` (the default): the material keeps its method.
    pub auto: Option<AutoMethodBudget>,
}

impl BakeRelief {
    /// Bakes everything but cone maps for `image` at `depth_scale` with the defaults of
    /// [`Bake::new`] (32 × 16 directions, 32² maps from 512², 8 bits), wrap addressing, white =
    /// high, cached next to the asset.
    #[must_use]
    pub fn new(image: Handle<Image>, depth_scale: f32) -> Self {
        Self {
            image,
            convention: Convention::Height,
            addressing: Addressing::Wrap,
            depth_scale,
            directions: Directions::default(),
            resolution: 32,
            oversample: 512,
            bits: BitDepth::Eight,
            depth_maps: true,
            pyramid: true,
            safe_starts: true,
            cones: None,
            cache: BakeCache::NextToAsset,
            auto: None,
        }
    }

    /// Chooses the method for `image` within `budget` (`Method::auto`) and bakes what the
    /// choice reads, with the defaults of [`BakeRelief::new`] otherwise; the material's method
    /// is set to the choice when the bake is done ([`ReliefBaked::chosen`]).
    #[must_use]
    pub fn auto(image: Handle<Image>, depth_scale: f32, budget: AutoMethodBudget) -> Self {
        Self {
            auto: Some(budget),
            ..Self::new(image, depth_scale)
        }
    }

    /// Bakes exactly what `method` reads (its registry row's `MethodInfo::reads`: depth maps,
    /// min pyramid, safe starts, the cone map of its kind), with the defaults of
    /// [`BakeRelief::new`] otherwise.
    #[must_use]
    pub fn for_method(image: Handle<Image>, method: &Method, depth_scale: f32) -> Self {
        let reads = method.info().reads;
        Self {
            depth_maps: reads.depth_maps,
            pyramid: reads.pyramid,
            safe_starts: reads.safe_starts,
            cones: reads.cones,
            ..Self::new(image, depth_scale)
        }
    }

    fn bake(&self) -> Bake {
        Bake::new(self.depth_scale)
            .directions(self.directions.azimuth, self.directions.polar)
            .resolution(self.resolution)
            .oversample(self.oversample)
            .bits(self.bits)
    }
}

/// Inserted when a [`BakeRelief`] finished: what was done and how long it took.
#[derive(Component, Clone, Debug, PartialEq)]
pub struct ReliefBaked {
    /// The depth maps came from the cache.
    pub maps_from_cache: bool,
    /// The safe starts came from the cache.
    pub starts_from_cache: bool,
    /// The cache file of the depth maps, if any.
    pub cache_path: Option<PathBuf>,
    /// Seconds the task ran.
    pub seconds: f64,
    /// With [`BakeRelief::auto`]: the method chosen (now the material's) and why.
    pub chosen: Option<(Method, String)>,
}

/// Inserted when a [`BakeRelief`] failed, with the error's message.
#[derive(Component, Clone, Debug, PartialEq, Eq)]
pub struct ReliefBakeFailed(pub String);

/// The running bake of an entity.
#[derive(Component)]
pub struct BakeTask(Task<Result<(ReliefData, ReliefBaked), ReliefError>>);

/// The cache files of `job` for an image at `asset_path` (`None`: not cached).
fn cache_paths(cache: &BakeCache, asset_file: Option<PathBuf>) -> Option<(PathBuf, PathBuf)> {
    let maps = match cache {
        BakeCache::Off => return None,
        BakeCache::At(p) => p.clone(),
        BakeCache::NextToAsset => asset_file?.with_extension("drdm"),
    };
    let stem = maps.with_extension("");
    let starts = PathBuf::from(format!("{}.starts.drdm", stem.display()));
    Some((maps, starts))
}

/// Whether a cached set is the one `bake` would make for `field`.
fn cached_matches(set: &DepthMapSet, job: &BakeRelief) -> bool {
    set.directions == job.directions && set.resolution == job.resolution && set.bits == job.bits
}

fn load_cached(path: &Path, field: &HeightField, job: &BakeRelief) -> Option<DepthMapSet> {
    match format::load_for(path, field, job.depth_scale) {
        Ok(set) if cached_matches(&set, job) => Some(set),
        Ok(_) => {
            info!(
                "{}: baked with other settings, baking again",
                path.display()
            );
            None
        }
        Err(format::FormatError::Io { .. }) => None,
        Err(e) => {
            info!("{e}; baking again");
            None
        }
    }
}

/// Runs one bake (the body of the async task; callable directly).
///
/// # Errors
/// [`ReliefError::Bake`] when the bake refuses its settings, [`ReliefError::Cache`] when a
/// cache file cannot be written.
pub fn run_bake(
    field: HeightField,
    job: &BakeRelief,
    cache: Option<(PathBuf, PathBuf)>,
) -> Result<(ReliefData, ReliefBaked), ReliefError> {
    let start = Instant::now();
    if let Some(budget) = &job.auto {
        return run_auto_bake(field, job, budget, start);
    }
    let mut report = ReliefBaked {
        maps_from_cache: false,
        starts_from_cache: false,
        cache_path: cache.as_ref().map(|c| c.0.clone()),
        seconds: 0.0,
        chosen: None,
    };
    let maps = if job.depth_maps {
        let cached = cache
            .as_ref()
            .and_then(|(p, _)| load_cached(p, &field, job));
        report.maps_from_cache = cached.is_some();
        Some(match cached {
            Some(set) => set,
            None => {
                let set = job.bake().build(&field)?;
                if let Some((p, _)) = &cache {
                    format::save(&set, p).map_err(|e| ReliefError::Cache(e.to_string()))?;
                }
                set
            }
        })
    } else {
        None
    };
    let pyramid = job.pyramid.then(|| MinPyramid::build(&field));
    let starts = if job.safe_starts {
        let cached = cache
            .as_ref()
            .and_then(|(_, p)| load_cached(p, &field, job));
        report.starts_from_cache = cached.is_some();
        Some(match cached {
            Some(maps) => SafeStarts { maps },
            None => {
                let s = SafeStarts::build(
                    &field,
                    job.depth_scale,
                    job.directions,
                    job.resolution,
                    job.bits,
                )?;
                if let Some((_, p)) = &cache {
                    format::save(&s.maps, p).map_err(|e| ReliefError::Cache(e.to_string()))?;
                }
                s
            }
        })
    } else {
        None
    };
    let cones = job
        .cones
        .map(|kind| ConeMap::build(&field, kind, ConeGenerator::Exact));
    let normals = MeanNormals::build(&field, job.depth_scale);
    report.seconds = start.elapsed().as_secs_f64();
    Ok((
        ReliefData {
            normals: Some(normals),
            field,
            maps,
            pyramid,
            cones,
            starts,
        },
        report,
    ))
}

/// [`run_bake`] with [`BakeRelief::auto`]: the candidates' data, the choice, and the pieces
/// the choice reads.
fn run_auto_bake(
    field: HeightField,
    job: &BakeRelief,
    budget: &AutoMethodBudget,
    start: Instant,
) -> Result<(ReliefData, ReliefBaked), ReliefError> {
    let settings = DataSettings::new(job.depth_scale).with_bake(job.bake());
    let data = MethodData::build_for(budget.methods.iter().copied(), &field, &settings)
        .map_err(|e| ReliefError::Auto(e.to_string()))?;
    let choice = Method::auto(&field, &data, budget, &AutoCost::fetches())
        .map_err(|e| ReliefError::Auto(e.to_string()))?;
    let method = choice.method;
    let reads = method.info().reads;
    let cones = method.cone_kind().and_then(|k| data.cone_map(k)).cloned();
    let MethodData {
        maps,
        pyramid,
        starts,
        ..
    } = data;
    let normals = MeanNormals::build(&field, job.depth_scale);
    let report = ReliefBaked {
        maps_from_cache: false,
        starts_from_cache: false,
        cache_path: None,
        seconds: start.elapsed().as_secs_f64(),
        chosen: Some((method, choice.reason)),
    };
    Ok((
        ReliefData {
            normals: Some(normals),
            field,
            maps: maps.filter(|_| reads.depth_maps),
            pyramid: pyramid.filter(|_| reads.pyramid),
            cones,
            starts: starts.filter(|_| reads.safe_starts),
        },
        report,
    ))
}

/// The bakes neither running nor failed.
type Pending = (Without<BakeTask>, Without<ReliefBakeFailed>);

/// Starts the bakes whose image has loaded.
pub fn start_bakes(
    mut commands: Commands,
    jobs: Query<(Entity, &BakeRelief), Pending>,
    images: Res<Assets<Image>>,
    root: Option<Res<ReliefAssetRoot>>,
) {
    let root = root.map_or_else(|| ReliefAssetRoot::default().0, |r| r.0.clone());
    for (entity, job) in &jobs {
        let Some(image) = images.get(&job.image) else {
            continue;
        };
        let asset_path = job.image.path().map(|p| p.path().to_path_buf());
        let name = asset_path.as_ref().map_or_else(
            || "<image made in code>".to_string(),
            |p| p.display().to_string(),
        );
        let field = match height_field_from_image(image, job.convention, &name) {
            Ok(f) => f.with_addressing(job.addressing),
            Err(e) => {
                error!("depthrelief: {e}");
                commands
                    .entity(entity)
                    .insert(ReliefBakeFailed(e.to_string()));
                continue;
            }
        };
        let asset_file = asset_path.map(|p| root.join(p));
        let cache = cache_paths(&job.cache, asset_file);
        let job = job.clone();
        let task = AsyncComputeTaskPool::get().spawn(async move { run_bake(field, &job, cache) });
        commands.entity(entity).insert(BakeTask(task));
    }
}

/// Hands finished bakes to their materials.
pub fn finish_bakes(
    mut commands: Commands,
    mut tasks: Query<(
        Entity,
        &mut BakeTask,
        &BakeRelief,
        Option<&MeshMaterial3d<DepthReliefMaterial>>,
    )>,
    mut images: ResMut<Assets<Image>>,
    mut materials: ResMut<Assets<DepthReliefMaterial>>,
) {
    for (entity, mut task, job, material) in &mut tasks {
        let Some(result) = block_on(poll_once(&mut task.0)) else {
            continue;
        };
        let mut e = commands.entity(entity);
        e.remove::<BakeTask>();
        match result {
            Ok((data, report)) => {
                let textures = ReliefTextures::add(&mut images, &data);
                if let Some(mut m) = material.and_then(|m| materials.get_mut(&m.0)) {
                    m.extension.set_textures(&textures);
                    m.extension.depth_scale = job.depth_scale;
                    if let Some((method, reason)) = &report.chosen {
                        m.extension.method = *method;
                        info!("depthrelief: auto chose {reason}");
                    }
                }
                info!(
                    "depthrelief: baked {}x{} in {:.2} s (depth maps {})",
                    data.field.width(),
                    data.field.height(),
                    report.seconds,
                    if report.maps_from_cache {
                        "from the cache"
                    } else {
                        "baked"
                    }
                );
                e.remove::<BakeRelief>()
                    .insert((report, BakedRelief(textures)));
            }
            Err(err) => {
                error!("depthrelief: {err}");
                e.insert(ReliefBakeFailed(err.to_string()));
            }
        }
    }
}

/// The textures a finished [`BakeRelief`] made, kept on the entity (to give to other
/// materials, e.g. the same relief with another method).
#[derive(Component, Clone, Debug)]
pub struct BakedRelief(pub ReliefTextures);

#[cfg(test)]
mod tests {
    use super::*;

    fn small_job(depth_scale: f32) -> BakeRelief {
        let mut job = BakeRelief::new(Handle::default(), depth_scale);
        job.directions = Directions::new(4, 2);
        job.resolution = 8;
        job.oversample = 16;
        job
    }

    fn field() -> HeightField {
        HeightField::from_fn(16, 16, |u, v| 0.5 + 0.4 * (6.0 * u).sin() * (4.0 * v).cos())
    }

    #[test]
    fn cache_files_sit_next_to_the_asset() {
        let (maps, starts) =
            cache_paths(&BakeCache::NextToAsset, Some("/a/rocks.png".into())).unwrap();
        assert_eq!(maps, PathBuf::from("/a/rocks.drdm"));
        assert_eq!(starts, PathBuf::from("/a/rocks.starts.drdm"));
        assert!(cache_paths(&BakeCache::NextToAsset, None).is_none());
        assert!(cache_paths(&BakeCache::Off, Some("/a/rocks.png".into())).is_none());
        let (maps, starts) = cache_paths(&BakeCache::At("/c/x.drdm".into()), None).unwrap();
        assert_eq!(
            (maps, starts),
            ("/c/x.drdm".into(), "/c/x.starts.drdm".into())
        );
    }

    #[test]
    fn a_bake_is_cached_then_reloaded_and_rebaked_when_it_no_longer_fits() {
        let dir = tempfile::tempdir().unwrap();
        let cache = Some((dir.path().join("h.drdm"), dir.path().join("h.starts.drdm")));
        let job = small_job(0.1);
        let (first, report) = run_bake(field(), &job, cache.clone()).unwrap();
        assert!(!report.maps_from_cache && !report.starts_from_cache);
        assert!(dir.path().join("h.drdm").exists() && dir.path().join("h.starts.drdm").exists());
        let (second, report) = run_bake(field(), &job, cache.clone()).unwrap();
        assert!(report.maps_from_cache && report.starts_from_cache);
        assert_eq!(first.maps, second.maps);
        assert_eq!(first.starts.unwrap().maps, second.starts.unwrap().maps);
        // Another depth scale, other directions: the cache is not used.
        let (_, report) = run_bake(field(), &small_job(0.2), cache.clone()).unwrap();
        assert!(!report.maps_from_cache);
        let mut other = small_job(0.2);
        other.directions = Directions::new(8, 2);
        let (third, report) = run_bake(field(), &other, cache).unwrap();
        assert!(!report.maps_from_cache);
        assert_eq!(third.maps.unwrap().directions, Directions::new(8, 2));
    }

    #[test]
    fn an_auto_bake_chooses_a_method_and_bakes_what_it_reads() {
        let budget = AutoMethodBudget {
            theta_deg: vec![0.0, 60.0],
            frame_size: 64,
            tile_stride: 2,
            ..AutoMethodBudget::default()
        };
        let job = BakeRelief {
            auto: Some(budget.clone()),
            ..small_job(0.1)
        };
        let (data, report) = run_bake(field(), &job, None).unwrap();
        let (method, reason) = report.chosen.expect("a choice");
        assert!(reason.starts_with(method.name()), "{reason}");
        // What the choice reads is there, and it traces with it.
        let reads = method.info().reads;
        assert_eq!(data.maps.is_some(), reads.depth_maps);
        assert_eq!(data.pyramid.is_some(), reads.pyramid);
        assert_eq!(data.starts.is_some(), reads.safe_starts);
        assert_eq!(data.cones.is_some(), reads.cones.is_some());
        // The same choice as the library's on the same data.
        let settings = DataSettings::new(0.1).with_bake(job.bake());
        let all =
            MethodData::build_for(budget.methods.iter().copied(), &field(), &settings).unwrap();
        let direct = Method::auto(&field(), &all, &budget, &AutoCost::fetches()).unwrap();
        assert_eq!(direct.method, method);
    }

    #[test]
    fn a_cache_that_cannot_be_written_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        let blocked = dir.path().join("not-a-folder");
        std::fs::write(&blocked, b"x").unwrap();
        let cache = Some((blocked.join("h.drdm"), blocked.join("h.starts.drdm")));
        let e = run_bake(field(), &small_job(0.1), cache).unwrap_err();
        assert!(matches!(e, ReliefError::Cache(_)), "{e}");
    }
}
