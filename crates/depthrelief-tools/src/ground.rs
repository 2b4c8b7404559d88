//! The ground scene's figures that the `horizon` tool and the comparison share: a method's frame
//! with or without footprint-aware tracing measured against the supersampled reference
//! ([`measure`]), and its GPU frame time in both modes ([`GpuTiming`]: one material per method,
//! group 1 bound for the footprint-aware one, frames of the two modes alternated round by
//! round, the medians kept).

use std::time::Instant;

use anyhow::Result;
use depthrelief::bake::horizon::{
    colour_error, render_frame, traced_errors, Frame, FrameScene, LodData,
};
use depthrelief::bake::lod::LodParams;
use depthrelief::bake::methods::Tracer;
use depthrelief::bake::methods::{Method, MethodData};
use depthrelief::bake::record::{SIMD_GROUP_32, SIMD_GROUP_8};
use depthrelief::bake::scene::{Camera, SceneParams};
use depthrelief::bake::{shade, HeightField};
use depthrelief::render::{
    set_camera, AoTexture, ConeTexture, DepthMapTexture, GpuContext, HeadlessTarget, HeightTexture,
    LodTextures, MaterialTextures, Mesh, MeshBuffers, PyramidTexture, ReliefMaterial,
    ReliefRenderer, ReliefUniforms,
};

/// What a timing needs, built once.
pub struct GpuTiming<'a> {
    ctx: &'a GpuContext,
    renderer: ReliefRenderer,
    mesh: MeshBuffers,
    plain: HeadlessTarget,
    lod_target: HeadlessTarget,
    uniforms: ReliefUniforms,
    field: &'a HeightField,
    data: &'a MethodData,
    height: HeightTexture,
    maps: DepthMapTexture,
    starts: DepthMapTexture,
    pyramid: PyramidTexture,
    lod: LodTextures,
    /// The adapter's name.
    pub adapter: String,
}

impl<'a> GpuTiming<'a> {
    /// The renderer, the ground's mesh and the textures of `data`.
    pub fn new(
        ctx: &'a GpuContext,
        field: &'a HeightField,
        data: &'a MethodData,
        params: &SceneParams,
        lod: &LodData<'_>,
    ) -> Result<Self> {
        let renderer = ReliefRenderer::new(&ctx.device)?;
        let mesh = Mesh::for_scene(params.kind);
        let mesh = MeshBuffers::new(&ctx.device, &mesh.vertices, &mesh.indices)?;
        let plain = HeadlessTarget::new(ctx, params.width, params.height)?;
        let mut lod_target = HeadlessTarget::new(ctx, params.width, params.height)?;
        lod_target.lod = true;
        let mut uniforms = ReliefUniforms::with_depth_scale(data.depth_scale);
        uniforms.set_light(shade::default_light());
        if let Some(m) = &data.maps {
            uniforms.set_depth_maps(m);
        }
        if let Some(s) = &data.starts {
            uniforms.set_safe_starts(s);
        }
        uniforms.set_addressing(field.addressing());
        set_camera(&mut uniforms, &Camera::new(params), 0.01, 1600.0);
        let dummy = || DepthMapTexture::dummy(&ctx.device, &ctx.queue);
        Ok(Self {
            height: HeightTexture::new(&ctx.device, &ctx.queue, field)?,
            maps: match &data.maps {
                Some(m) => DepthMapTexture::new(&ctx.device, &ctx.queue, m)?,
                None => dummy()?,
            },
            starts: match &data.starts {
                Some(s) => DepthMapTexture::new(&ctx.device, &ctx.queue, &s.maps)?,
                None => dummy()?,
            },
            pyramid: match &data.pyramid {
                Some(p) => PyramidTexture::new(&ctx.device, &ctx.queue, p)?,
                None => PyramidTexture::dummy(&ctx.device)?,
            },
            lod: LodTextures::new(&ctx.device, &ctx.queue, lod, field.addressing())?,
            adapter: ctx.adapter_info().name,
            ctx,
            renderer,
            mesh,
            plain,
            lod_target,
            uniforms,
            field,
            data,
        })
    }

    fn material(&self, method: &Method, lod: bool) -> Result<ReliefMaterial> {
        let ctx = self.ctx;
        let cones = match method.cone_kind().and_then(|k| self.data.cone_map(k)) {
            Some(c) => ConeTexture::new(&ctx.device, &ctx.queue, c, self.field)?,
            None => ConeTexture::dummy(&ctx.device)?,
        };
        let ao = AoTexture::dummy(&ctx.device)?;
        let mut material = self.renderer.bind_textures(
            &ctx.device,
            MaterialTextures {
                height: &self.height,
                maps: &self.maps,
                ao: &ao,
                pyramid: &self.pyramid,
                cones: &cones,
                safe_starts: &self.starts,
            },
        )?;
        if lod {
            self.renderer
                .bind_lod(&ctx.device, &mut material, &self.lod);
        }
        Ok(material)
    }

    /// The median GPU ms of `method` without and with footprint-aware tracing at `lod`, over
    /// `rounds` alternated rounds (one warm-up round first).
    pub fn time(
        &mut self,
        method: &Method,
        lod: (&LodParams, &LodData<'_>),
        rounds: u32,
    ) -> Result<(f64, f64)> {
        self.uniforms.set_lod(lod.0, lod.1.visible);
        let materials = [self.material(method, false)?, self.material(method, true)?];
        let ms = crate::timing::alternated_medians(2, rounds, |k| {
            let target = if k == 0 {
                &self.plain
            } else {
                &self.lod_target
            };
            Ok(target
                .render_timed(
                    self.ctx,
                    &mut self.renderer,
                    &materials[k],
                    &self.mesh,
                    method,
                    &self.uniforms,
                )?
                .ms)
        })?;
        Ok((ms[0], ms[1]))
    }
}

/// A frame's figures against the supersampled reference.
#[derive(Clone, Copy, Debug, Default)]
pub struct Figures {
    /// Mean fetches per relief pixel (height and baked data, every texture instruction).
    pub mean_fetches: f64,
    /// Fetches charged by 8-lane groups, per relief pixel.
    pub charged_8: f64,
    /// Fetches charged by 32-lane groups, per relief pixel.
    pub charged_32: f64,
    /// Mean colour error over relief pixels (linear, mean of R, G, B).
    pub colour_error_mean: f64,
    /// Its 99th percentile.
    pub colour_error_p99: f64,
    /// Share of the traced pixels (those not faded out) off the exact hit of level 0.
    pub wrong_surface_share: f64,
    /// Share of relief pixels faded out (nothing traced).
    pub faded_share: f64,
    /// Mean level over relief pixels.
    pub mean_level: f64,
    /// CPU time of the frame, milliseconds.
    pub trace_ms: f64,
}

/// Mean fetches and those charged by 8- and 32-lane groups over the relief pixels of `frame`.
#[must_use]
pub fn fetches(frame: &Frame) -> (f64, f64, f64) {
    let r = &frame.record;
    let (mut sum, mut n) = (0u64, 0u64);
    for i in 0..r.pixels() {
        if r.is_relief(i) {
            sum += u64::from(r.height_fetches[i]) + u64::from(r.depthmap_fetches[i]);
            n += 1;
        }
    }
    let mean = if n == 0 { 0.0 } else { sum as f64 / n as f64 };
    (
        mean,
        r.group_fetches(SIMD_GROUP_8),
        r.group_fetches(SIMD_GROUP_32),
    )
}

/// The frame of `tracer` on `scene` (footprint-aware with `lod`, or at level 0 without) and
/// its figures against `reference`.
///
/// # Errors
/// Bad scene or level-of-detail parameters, data of another field, a reference of another
/// size.
pub fn measure(
    scene: &FrameScene<'_>,
    tracer: &Tracer<'_>,
    lod: Option<(&LodParams, &LodData<'_>)>,
    reference: &Frame,
) -> Result<(Frame, Figures)> {
    let t = Instant::now();
    let frame = render_frame(scene, tracer, lod)?;
    let trace_ms = t.elapsed().as_secs_f64() * 1e3;
    let (mean_fetches, charged_8, charged_32) = fetches(&frame);
    let err = colour_error(&frame, reference)?;
    // Against the exact hit of level 0, over the pixels traced (at fade 1 nothing is).
    let wrong = traced_errors(scene.field, &frame.record, &frame.fade).wrong_surface_share;
    let covered = frame.coverage.iter().filter(|c| **c > 0.0).count().max(1);
    let faded = frame
        .fade
        .iter()
        .zip(&frame.coverage)
        .filter(|(f, c)| **f >= 1.0 && **c > 0.0)
        .count();
    let figures = Figures {
        mean_fetches,
        charged_8,
        charged_32,
        colour_error_mean: err.mean,
        colour_error_p99: err.p99,
        wrong_surface_share: wrong,
        faded_share: faded as f64 / covered as f64,
        mean_level: frame.mean_level(),
        trace_ms,
    };
    Ok((frame, figures))
}
