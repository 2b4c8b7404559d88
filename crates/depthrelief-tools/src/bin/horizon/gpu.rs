//! The GPU frame time of each method on the ground scene with and without footprint-aware
//! tracing: one material per method (group 1 bound for the footprint-aware one), frames of the
//! two modes alternated round by round, the medians kept.

use anyhow::Result;
use depthrelief::bake::horizon::LodData;
use depthrelief::bake::lod::LodParams;
use depthrelief::bake::methods::{Method, MethodData};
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
        let ms = depthrelief_tools::timing::alternated_medians(2, rounds, |k| {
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
