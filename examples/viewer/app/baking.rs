//! The viewer's baked data: the background jobs that bake the depth maps, the safe starts, the
//! baked AO, the cone maps and the error maps, polling them, and installing what they return
//! into the renderer's materials; opening dropped and chosen files.

use super::args::HeightSource;
use super::camera::{Orbit, SceneChoice};
use super::jobs::{Job, Poll};
use super::panels::error_view;
use super::{
    cone_index, load_bake, load_height, BakeSettings, BakedAoInfo, ConeData, ConeKey, LodKey,
    LodState, Materials, PyramidData, StartsInfo, ViewMode, Viewer, BAKED_AO_JOB, CONE_KINDS,
    CONE_MAP_JOB, STARTS_JOB,
};
use anyhow::{Context as _, Result};
use depthrelief::bake::{
    ao::{AoParams, BakedAo},
    baked::{ConeKind, ConeMap, SafeStarts},
    directions::PolarChoice,
    horizon::visible_base,
    lod::LodParams,
    methods::auto::{AutoCost, AutoMethodBudget},
    methods::{DataSettings, Method, MethodData, MethodSettings, StartFilter},
    metrics::{self, PixelError},
    record::RayRecord,
    DepthMapSet,
};
use depthrelief::render::{
    AoMode, AoTexture, ConeTexture, DepthMapTexture, HeightTexture, LodTextures, MaterialTextures,
    MeshBuffers, ReliefMaterial, ShadowMode,
};
use rayon::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self};
use std::sync::Arc;
use std::time::Instant;

impl Viewer {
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
    pub(super) fn cone_current(&self, kind: ConeKind) -> bool {
        let key = self.cone_key(kind);
        self.cones[cone_index(kind)]
            .data
            .as_ref()
            .is_some_and(|d| d.key == key)
    }

    /// Whether a side shows a method reading the cone map of `kind` and a job should build it
    /// (none in use is current, and no job has finished for it yet: a failure is not retried).
    pub(super) fn cone_wanted(&self, kind: ConeKind) -> bool {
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

    pub(super) fn report(&mut self, e: anyhow::Error) {
        self.messages.push(format!("{e:#}"));
        while self.messages.len() > 8 {
            self.messages.remove(0);
        }
    }

    pub(super) fn set_scene(&mut self, scene: SceneChoice) -> Result<()> {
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

    pub(super) fn set_height(&mut self, source: HeightSource, depth_input: bool) -> Result<()> {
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

    pub(super) fn load_bake_file(&mut self, path: &Path) -> Result<()> {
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
    pub(super) fn maps_current(&self) -> bool {
        self.maps.as_ref().is_some_and(|m| {
            m.check_compatible(&self.field, self.settings.depth_scale)
                .is_ok()
        })
    }

    pub(super) fn start_bake(&mut self, ctx: &egui::Context) {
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
    pub(super) fn baked_ao_ready(&self) -> bool {
        self.baked_ao
            .as_ref()
            .is_some_and(|b| b.maps_gen == self.maps_gen)
            && self.maps_current()
    }

    /// Whether baked AO is chosen and a job should compute it for the depth maps in use (they
    /// must fit the height map and depth scale: new maps are on their way otherwise).
    pub(super) fn ao_wanted(&self) -> bool {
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
    pub(super) fn starts_ready(&self) -> bool {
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

    /// What footprint-aware tracing's data would be built for now.
    fn lod_key(&self) -> LodKey {
        (self.height_gen, self.settings.depth_scale.to_bits())
    }

    /// Whether footprint-aware tracing is on and its data is that of the height map and depth
    /// scale in use.
    pub(super) fn lod_active(&self) -> bool {
        self.settings.lod && self.lod.as_ref().is_some_and(|l| l.key == self.lod_key())
    }

    /// Whether footprint-aware tracing is on and a job should build its data.
    pub(super) fn lod_wanted(&self) -> bool {
        self.settings.lod && !self.lod_active()
    }

    /// Builds the mean mip chain, mean normals and visible means in the background, and
    /// uploads them when done (if still for the height map and depth scale in use).
    fn poll_lod_job(&mut self, ctx: &egui::Context) {
        if let Some((key, job)) = &self.lod_job {
            let key = *key;
            match job.poll() {
                Poll::Running => {}
                Poll::Done(data) => {
                    self.lod_job = None;
                    if key == self.lod_key() {
                        let installed =
                            data.lod_data()
                                .context("footprint-aware data")
                                .and_then(|d| {
                                    LodTextures::new(
                                        &self.gpu.device,
                                        &self.gpu.queue,
                                        &d,
                                        self.field.addressing(),
                                    )
                                    .context("footprint-aware textures")
                                });
                        match installed {
                            Ok(textures) => {
                                self.lod = Some(LodState {
                                    key,
                                    data,
                                    textures,
                                });
                                self.dirty = true;
                            }
                            Err(e) => {
                                self.settings.lod = false;
                                self.report(e);
                            }
                        }
                    }
                }
                Poll::Failed => {
                    self.lod_job = None;
                    self.settings.lod = false;
                    self.report(anyhow::anyhow!("the footprint-aware data thread failed"));
                }
            }
        }
        if self.lod_job.is_none() && self.lod_wanted() {
            let field = Arc::clone(&self.field);
            let depth_scale = self.settings.depth_scale;
            let what = format!(
                "mean mips and visible means: {}x{} texels",
                field.width(),
                field.height()
            );
            let job = Job::spawn(what, 0, ctx, move |_| {
                // The lowest fade start of `LodParams::for_method` sets the visible means' base.
                let base = visible_base(&field, &LodParams::default());
                MethodData {
                    depth_scale,
                    ..MethodData::default()
                }
                .with_lod(&field, base)
            });
            self.lod_job = Some((self.lod_key(), job));
        }
    }

    /// Starts `Method::auto` on the height map, depth scale and view in use (the plane at the
    /// view's angle; a curved mesh shows every angle, so the default ones), by charged fetches
    /// (a cost fitted to the GPU would time frames on the device the window draws with). It
    /// bakes what every candidate reads on its own thread first.
    pub(super) fn start_auto(&mut self, ctx: &egui::Context) {
        let field = Arc::clone(&self.field);
        let depth_scale = self.settings.depth_scale;
        let mut budget = AutoMethodBudget::default();
        if self.scene == SceneChoice::Plane {
            budget = budget.with_thetas(&[self.orbit.theta.clamp(0.0, 88.0)]);
        } else {
            budget.views_at_once = true;
        }
        let what = format!(
            "choosing a method (≤ {:.0} % wrong surface)",
            100.0 * budget.max_wrong_share
        );
        let job = Job::spawn(what, 0, ctx, move |_| {
            let data = MethodData::build_for(
                budget.methods.iter().copied(),
                &field,
                &DataSettings::new(depth_scale),
            )
            .map_err(|e| format!("auto: {e}"))?;
            Method::auto(&field, &data, &budget, &AutoCost::fetches()).map_err(|e| e.to_string())
        });
        self.auto_job = Some(job);
    }

    /// Takes `Method::auto`'s choice into the settings when its job is done.
    fn poll_auto_job(&mut self) {
        let Some(job) = &self.auto_job else { return };
        match job.poll() {
            Poll::Running => {}
            Poll::Done(Ok(choice)) => {
                self.auto_job = None;
                let m = choice.method;
                let s = MethodSettings::of(&m);
                let set = &mut self.settings;
                set.method = m.id();
                set.linear = s.linear;
                set.binary = s.binary;
                set.layers = s.layers as u32;
                set.max_iterations = s.max_iterations;
                set.cone_steps = s.cone_steps;
                set.cone_min_step = s.min_step;
                set.grid_aligned = s.grid_aligned;
                set.bracket_start = s.start_filter == StartFilter::Bracket;
                set.polar_nearest = s.polar_choice == PolarChoice::Nearest;
                self.auto_note = Some(format!("{} ({:.1} s)", choice.reason, choice.seconds));
                self.dirty = true;
            }
            Poll::Done(Err(e)) => {
                self.auto_job = None;
                self.report(anyhow::anyhow!(e));
            }
            Poll::Failed => {
                self.auto_job = None;
                self.report(anyhow::anyhow!("the auto thread failed"));
            }
        }
    }

    pub(super) fn poll_jobs(&mut self, ctx: &egui::Context) {
        self.poll_auto_job();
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
        self.poll_lod_job(ctx);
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

    pub(super) fn take_dropped(&mut self, ctx: &egui::Context) {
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

    pub(super) fn open_dialog(&mut self, ctx: &egui::Context) {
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
}
