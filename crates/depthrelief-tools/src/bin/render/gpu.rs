//! The GPU path of `render`: the same scenes, methods and outputs as the CPU path, drawn with
//! `depthrelief::render` on a headless wgpu device.

use anyhow::{Context, Result};
use depthrelief::bake::baked::ConeKind;
use depthrelief::bake::methods::{Method, MethodId};
use depthrelief::bake::metrics;
use depthrelief::bake::record::SIMD_GROUP_8;
use depthrelief::bake::scene::{Camera, SceneParams};
use depthrelief::render::{
    set_camera, AoMode, AoTexture, ConeTexture, DepthMapTexture, GpuContext, HeadlessFrame,
    HeadlessTarget, HeightTexture, LodTextures, MaterialTextures, Mesh, MeshBuffers,
    PyramidTexture, ReliefMaterial, ReliefRenderer, ReliefUniforms, ShadowMode,
};
use image::{Rgb, RgbImage};
use serde::Serialize;

use crate::output::{outputs, GpuInfo, Outputs, RunInfo};
use crate::setup::{ao_params, light_world, method_of, shadow_params, Prepared};
use crate::{AoArg, Args, SceneChoice, ShadowArg};

/// Half extent of the plane mesh in uv units: beyond what the plane camera sees at 88°.
const PLANE_HALF_EXTENT: f32 = 400.0;

/// Everything set up for drawing.
struct Gpu<'a> {
    ctx: &'a GpuContext,
    renderer: ReliefRenderer,
    /// The materials, by the kind of cone map bound (`None`: none).
    materials: Vec<(Option<ConeKind>, ReliefMaterial)>,
    mesh: MeshBuffers,
    target: HeadlessTarget,
    uniforms: ReliefUniforms,
    pixels: usize,
}

fn mesh_of(scene: &SceneChoice) -> Result<Mesh> {
    Ok(match scene {
        SceneChoice::Plane => Mesh::plane(PLANE_HALF_EXTENT, 64),
        SceneChoice::Ground => Mesh::plane(depthrelief::bake::scene::GROUND_HALF_EXTENT as f32, 64),
        SceneChoice::Sphere => Mesh::scene_sphere(128, 64),
        SceneChoice::Teapot => Mesh::teapot(24),
        SceneChoice::Gltf(path) => {
            Mesh::from_gltf(path).with_context(|| format!("--scene {}", path.display()))?
        }
    })
}

/// The library's orbit camera ([`depthrelief::render::orbit_view`]): azimuth around +Y,
/// latitude `theta`, the bounding sphere of the mesh (after its glTF node transforms) in frame.
fn orbit_camera(mesh: &Mesh, width: u32, height: u32, view: (f32, f32)) -> Camera {
    depthrelief::render::orbit_view(mesh, width, height, view.0, view.1).camera
}

fn setup<'a>(
    args: &Args,
    ctx: &'a GpuContext,
    view: (f32, f32),
    prep: &Prepared,
) -> Result<Gpu<'a>> {
    let (w, h) = (args.size.width, args.size.height);
    let mesh = mesh_of(&args.scene)?;
    let (camera, near, far) = match args.scene.analytic() {
        Some(kind) => {
            let params = SceneParams::new(kind, w, h)
                .with_view(view.0, view.1)
                .with_depth_scale(args.depth_scale);
            params.validate().context("scene")?;
            (Camera::new(&params), 0.01, 4.0 * PLANE_HALF_EXTENT)
        }
        None => {
            let cam = orbit_camera(&mesh, w, h, view);
            let (lo, hi) = mesh.bounds();
            let r = (hi - lo).length();
            (cam, 0.01 * r, 10.0 * r)
        }
    };
    let renderer = ReliefRenderer::new(&ctx.device)?;
    let height = HeightTexture::new(&ctx.device, &ctx.queue, &prep.field)?;
    let maps = match &prep.maps {
        Some(set) => DepthMapTexture::new(&ctx.device, &ctx.queue, set)?,
        None => DepthMapTexture::dummy(&ctx.device, &ctx.queue)?,
    };
    let ao_texture = match &prep.baked_ao {
        Some(ao) => AoTexture::new(&ctx.device, &ctx.queue, ao)?,
        None => AoTexture::dummy(&ctx.device)?,
    };
    let pyramid = PyramidTexture::new(&ctx.device, &ctx.queue, &prep.pyramid)?;
    let safe_starts = match &prep.starts {
        Some((s, _)) => DepthMapTexture::new(&ctx.device, &ctx.queue, &s.maps)?,
        None => DepthMapTexture::dummy(&ctx.device, &ctx.queue)?,
    };
    // One material per cone map of the run (a --compare of cone and relaxed-cone reads both),
    // or one with no cone texture.
    let mut cone_textures = Vec::new();
    for (map, _) in &prep.cones {
        cone_textures.push((
            Some(map.kind()),
            ConeTexture::new(&ctx.device, &ctx.queue, map, &prep.field)?,
        ));
    }
    if cone_textures.is_empty() {
        cone_textures.push((None, ConeTexture::dummy(&ctx.device)?));
    }
    let mut materials = Vec::new();
    for (kind, cones) in &cone_textures {
        let material = renderer.bind_textures(
            &ctx.device,
            MaterialTextures {
                height: &height,
                maps: &maps,
                ao: &ao_texture,
                pyramid: &pyramid,
                cones,
                safe_starts: &safe_starts,
            },
        )?;
        materials.push((*kind, material));
    }
    let buffers = MeshBuffers::new(&ctx.device, &mesh.vertices, &mesh.indices)?;
    if let Some((_, data)) = prep.lod() {
        let textures = LodTextures::new(&ctx.device, &ctx.queue, &data, prep.field.addressing())?;
        for (_, material) in &mut materials {
            renderer.bind_lod(&ctx.device, material, &textures);
        }
    }
    let mut target = HeadlessTarget::new(ctx, w, h)?;
    target.silhouettes = args.silhouettes;
    target.lod = prep.lod.is_some();
    let mut uniforms = ReliefUniforms::with_depth_scale(args.depth_scale);
    uniforms.set_light(light_world(args));
    let shadows = match args.shadows {
        ShadowArg::Depthmap => ShadowMode::DepthMap,
        ShadowArg::Relief => ShadowMode::Relief,
        ShadowArg::DepthmapExact => ShadowMode::DepthMapExact,
        // Exact renders on the CPU (main checks); off otherwise.
        ShadowArg::Off | ShadowArg::Exact => ShadowMode::Off,
    };
    let ao = match args.ao {
        AoArg::Runtime => AoMode::Runtime,
        AoArg::Baked => AoMode::Baked,
        AoArg::Off | AoArg::Exact => AoMode::Off,
    };
    uniforms.set_shadows(shadows, &shadow_params(args));
    uniforms.set_ao(ao, &ao_params(args));
    for id in MethodId::ALL {
        uniforms.set_method(&method_of(args, id));
    }
    uniforms.set_addressing(prep.field.addressing());
    if let Some(set) = &prep.maps {
        uniforms.set_depth_maps(set);
    }
    if let Some((starts, _)) = &prep.starts {
        uniforms.set_safe_starts(starts);
    }
    if let Some((params, data)) = prep.lod() {
        uniforms.set_lod(params, data.visible);
    }
    set_camera(&mut uniforms, &camera, near, far);
    Ok(Gpu {
        ctx,
        renderer,
        materials,
        mesh: buffers,
        target,
        uniforms,
        pixels: w as usize * h as usize,
    })
}

impl Gpu<'_> {
    /// The material with the cone map `method` reads (the first one for the others).
    fn material(&self, method: &Method) -> &ReliefMaterial {
        let kind = method.cone_kind();
        &self
            .materials
            .iter()
            .find(|m| m.0 == kind)
            .unwrap_or(&self.materials[0])
            .1
    }

    fn timed(&mut self, method: &Method) -> Result<depthrelief::render::FrameTiming> {
        let material = self.material(method).clone();
        Ok(self.target.render_timed(
            self.ctx,
            &mut self.renderer,
            &material,
            &self.mesh,
            method,
            &self.uniforms,
        )?)
    }

    /// A timed frame (the warm-up), for the name of its timing source.
    fn timing_name(&mut self, method: &Method) -> Result<&'static str> {
        Ok(self.timed(method)?.source.name())
    }

    fn read(&mut self, method: &Method) -> Result<HeadlessFrame> {
        let material = self.material(method).clone();
        self.target.render(
            self.ctx,
            &mut self.renderer,
            &material,
            &self.mesh,
            method,
            &self.uniforms,
        )?;
        if self.uniforms.shadow_mode != 0 || self.uniforms.ao_mode != 0 {
            self.target.render_light_record(
                self.ctx,
                &mut self.renderer,
                &material,
                &self.mesh,
                method,
                &self.uniforms,
            )?;
        }
        Ok(self.target.read_back(self.ctx)?)
    }

    fn info(&self) -> (String, String) {
        let a = self.ctx.adapter_info();
        (a.name, format!("{:?}", a.backend).to_lowercase())
    }
}

/// One method on the GPU: a warm-up frame, `--frames` timed frames, the read-back.
pub fn render(args: &Args, ctx: &GpuContext, view: (f32, f32), prep: &Prepared) -> Result<Outputs> {
    let method = method_of(args, args.method);
    let mut gpu = setup(args, ctx, view, prep)?;
    let timing = gpu.timing_name(&method)?; // the warm-up
    let mut ms = Vec::with_capacity(args.frames as usize);
    let mut wall = Vec::with_capacity(args.frames as usize);
    for _ in 0..args.frames {
        let t = gpu.timed(&method)?;
        ms.push(t.ms);
        wall.push(t.wall_ms);
    }
    let frame = gpu.read(&method)?;
    let mut record = frame.to_ray_record();
    if let Some((params, _)) = prep.lod() {
        // The GPU's levels, from the quads' differences of the recorded entries.
        let (level, fade) = depthrelief::bake::horizon::record_lod(&record, &prep.field, params);
        record.set_optional("lod_level", level);
        record.set_optional("lod_fade", fade);
    }
    let color = RgbImage::from_fn(frame.width, frame.height, |x, y| {
        let i = 4 * (y * frame.width + x) as usize;
        Rgb([
            frame.color_srgb[i],
            frame.color_srgb[i + 1],
            frame.color_srgb[i + 2],
        ])
    });
    let (adapter, backend) = gpu.info();
    let info = RunInfo {
        renderer: "gpu",
        scene: args.scene.name(),
        view,
        pixels: gpu.pixels,
        // Submit to idle, median over the timed frames.
        wall_ms: crate::output::frame_stats(&wall).0,
        gpu: Some(GpuInfo {
            adapter,
            backend,
            timing,
            frames: args.frames,
            ms,
        }),
    };
    outputs(args, prep, &method, record, color, info)
}

/// `compare.json`.
#[derive(Debug, Serialize)]
pub struct CompareReport {
    pub a: &'static str,
    pub b: &'static str,
    pub adapter: String,
    pub backend: String,
    pub timing: &'static str,
    pub frames: u32,
    pub size: [u32; 2],
    pub scene: String,
    pub a_ms_median: f64,
    pub b_ms_median: f64,
    pub ratio_a_over_b: f64,
    pub a_ms_min: f64,
    pub b_ms_min: f64,
    pub a_mean_height_fetches: f64,
    pub b_mean_height_fetches: f64,
    pub a_mean_depthmap_fetches: f64,
    pub b_mean_depthmap_fetches: f64,
    /// Fetches per relief pixel when each pays for the slowest lane of its 4 x 2 SIMD group
    /// (lavapipe's 8 lanes; `RayRecord::group_fetches`): the work the frame time follows.
    pub a_simd8_fetches: f64,
    pub b_simd8_fetches: f64,
    pub a_wrong_surface_share: f64,
    pub b_wrong_surface_share: f64,
    /// Curved silhouettes on (`--silhouettes`): both methods trace the curved ray.
    pub silhouettes: bool,
    /// What the wrong-surface shares are measured against: `exact` (the flat exact hit) or,
    /// with `--silhouettes` on the sphere, `displaced-sphere`.
    pub error_reference: &'static str,
    /// With `--silhouettes` on the sphere: each method's share of the outline band whose
    /// coverage differs from the displaced sphere's.
    pub a_silhouette_band_disagree_share: Option<f64>,
    pub b_silhouette_band_disagree_share: Option<f64>,
}

/// Methods A and B alternately, frame by frame, after a warm-up of each.
pub fn compare(
    args: &Args,
    ctx: &GpuContext,
    view: (f32, f32),
    prep: &Prepared,
    a: Method,
    b: Method,
) -> Result<CompareReport> {
    let mut gpu = setup(args, ctx, view, prep)?;
    // The tools' one alternated loop: a warm-up frame of each, then A and B frame by frame.
    let mut timing = "";
    let times = depthrelief_tools::timing::alternated(2, args.frames, |k| {
        let t = gpu.timed(if k == 0 { &a } else { &b })?;
        timing = t.source.name();
        Ok(t.ms)
    })?;
    let (ta, tb) = (&times[0], &times[1]);
    // The displaced-sphere truth, traced once for both methods.
    let truth = if args.silhouettes
        && args.scene.analytic() == Some(depthrelief::bake::scene::SceneKind::Sphere)
    {
        Some(crate::cpu::curved_truth(
            args,
            view,
            &prep.field,
            args.size.width,
            args.size.height,
        )?)
    } else {
        None
    };
    let figures = |gpu: &mut Gpu<'_>, m: &Method| -> Result<(f64, f64, f64, Option<f64>, f64)> {
        let rec = gpu.read(m)?.to_ray_record();
        let (wrong, band) = if let Some(truth) = &truth {
            let mask: Vec<bool> = (0..rec.pixels()).map(|i| rec.is_relief(i)).collect();
            let c = crate::cpu::curved_figures(args, &prep.field, truth, &rec, &mask, m);
            (
                c.errors.wrong_surface_share,
                Some(c.silhouette.silhouette_band_disagree_share),
            )
        } else {
            (
                metrics::compare_to_exact(&prep.field, &rec).wrong_surface_share,
                None,
            )
        };
        Ok((
            crate::output::mean_count(&rec, &rec.height_fetches),
            crate::output::mean_count(&rec, &rec.depthmap_fetches),
            wrong,
            band,
            rec.group_fetches(SIMD_GROUP_8),
        ))
    };
    let fa = figures(&mut gpu, &a)?;
    let fb = figures(&mut gpu, &b)?;
    let (am, amin, _) = crate::output::frame_stats(ta);
    let (bm, bmin, _) = crate::output::frame_stats(tb);
    let (adapter, backend) = gpu.info();
    Ok(CompareReport {
        a: a.name(),
        b: b.name(),
        adapter,
        backend,
        timing,
        frames: args.frames,
        size: [args.size.width, args.size.height],
        scene: args.scene.name(),
        a_ms_median: am,
        b_ms_median: bm,
        ratio_a_over_b: am / bm,
        a_ms_min: amin,
        b_ms_min: bmin,
        a_mean_height_fetches: fa.0,
        b_mean_height_fetches: fb.0,
        a_mean_depthmap_fetches: fa.1,
        b_mean_depthmap_fetches: fb.1,
        a_simd8_fetches: fa.4,
        b_simd8_fetches: fb.4,
        a_wrong_surface_share: fa.2,
        b_wrong_surface_share: fb.2,
        silhouettes: args.silhouettes,
        error_reference: if truth.is_some() {
            "displaced-sphere"
        } else {
            "exact"
        },
        a_silhouette_band_disagree_share: fa.3,
        b_silhouette_band_disagree_share: fb.3,
    })
}
