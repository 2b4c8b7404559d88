//! A material built from a method and its baked data: the caller never picks placeholder
//! textures or fills a method's uniform fields by hand.
//!
//! [`ReliefRenderer::material`] checks the method against its data (the same check as the CPU
//! tracer's), uploads the textures the method reads ([`MethodData`], built by
//! [`MethodData::build`]), binds placeholders for the rest, and fills the uniform's method block
//! through the one mapping ([`MethodUniforms::for_data`]). The material then knows its method,
//! so [`Material::pipeline_key`] gives the pipeline that draws it.

use depthrelief_bake::methods::{Method, MethodData, StartFilter};
use depthrelief_bake::HeightField;
use depthrelief_shaders::{MethodUniforms, ReliefUniforms};

use crate::context::GpuError;
use crate::pipeline::{MaterialTextures, ReliefMaterial, ReliefPipelineKey, ReliefRenderer};
use crate::upload::{AoTexture, ConeTexture, DepthMapTexture, HeightTexture, PyramidTexture};

/// A relief material: one method over one height field, its GPU textures, its uniform buffer
/// and the uniforms last written to it.
#[derive(Debug)]
pub struct Material {
    method: Method,
    gpu: ReliefMaterial,
    uniforms: ReliefUniforms,
    _textures: Textures,
}

/// The textures the bind group holds (kept alive beside it).
#[derive(Debug)]
struct Textures {
    _height: HeightTexture,
    _maps: DepthMapTexture,
    _ao: AoTexture,
    _pyramid: PyramidTexture,
    _cones: ConeTexture,
    _starts: DepthMapTexture,
}

impl ReliefRenderer {
    /// A material that draws `method` over `field`, reading the baked data of `data` (build it
    /// with [`MethodData::build`] for `method`, or [`MethodData::build_for`] for several).
    ///
    /// ```no_run
    /// # use depthrelief_render::*;
    /// # use depthrelief_render::bake::{builtin::Builtin, methods::{DataSettings, MethodData, MethodId}};
    /// # fn f(ctx: &GpuContext, mesh: &MeshBuffers, pass: &mut wgpu::RenderPass<'_>,
    /// #      view_proj: glam::Mat4, eye: glam::Vec3) -> Result<(), Box<dyn std::error::Error>> {
    /// let field = Builtin::Pyramids.build(256);
    /// let method = MethodId::DepthMapExact.default_method();
    /// let data = MethodData::build(&method, &field, &DataSettings::new(0.1))?;
    /// let mut renderer = ReliefRenderer::new(&ctx.device)?;
    /// let mut material = renderer.material(&ctx.device, &ctx.queue, &field, &method, &data)?;
    /// material.set_camera(view_proj, eye);
    /// material.write(&ctx.queue);
    /// let key = material.pipeline_key(wgpu::TextureFormat::Bgra8UnormSrgb, Some(wgpu::TextureFormat::Depth32Float));
    /// let pipeline = renderer.pipeline(&ctx.device, key)?;
    /// renderer.draw(pass, &pipeline, material.gpu(), mesh);
    /// # Ok(()) }
    /// ```
    ///
    /// # Errors
    /// [`GpuError::Invalid`] when `data` lacks a piece `method` reads or was built for another
    /// field or depth scale (the message names it); [`GpuError::BadSize`] or
    /// [`GpuError::Wgpu`] when a texture does not fit the device or wgpu refuses it.
    pub fn material(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        field: &HeightField,
        method: &Method,
        data: &MethodData,
    ) -> Result<Material, GpuError> {
        data.tracer(field, *method)
            .map_err(|e| GpuError::Invalid(format!("material of {method}: {e}")))?;
        let height = HeightTexture::new(device, queue, field)?;
        let reads = method.info().reads;
        let maps = match (&data.maps, reads.depth_maps) {
            (Some(set), true) => DepthMapTexture::new(device, queue, set)?,
            _ => DepthMapTexture::dummy(device, queue)?,
        };
        let starts = match (&data.starts, reads.safe_starts) {
            (Some(s), true) => DepthMapTexture::new(device, queue, &s.maps)?,
            _ => DepthMapTexture::dummy(device, queue)?,
        };
        let pyramid = match (&data.pyramid, reads.pyramid) {
            (Some(p), true) => PyramidTexture::new(device, queue, p)?,
            _ => PyramidTexture::dummy(device)?,
        };
        let cones = match reads.cones.and_then(|k| data.cone_map(k)) {
            Some(c) => ConeTexture::new(device, queue, c, field)?,
            None => ConeTexture::dummy(device)?,
        };
        let ao = AoTexture::dummy(device)?;
        let gpu = self.bind_textures(
            device,
            MaterialTextures {
                height: &height,
                maps: &maps,
                ao: &ao,
                pyramid: &pyramid,
                cones: &cones,
                safe_starts: &starts,
            },
        )?;
        let uniforms = ReliefUniforms {
            method: MethodUniforms::for_data(method, data, field.addressing()),
            ..ReliefUniforms::default()
        };
        gpu.set_uniforms(queue, &uniforms);
        Ok(Material {
            method: *method,
            gpu,
            uniforms,
            _textures: Textures {
                _height: height,
                _maps: maps,
                _ao: ao,
                _pyramid: pyramid,
                _cones: cones,
                _starts: starts,
            },
        })
    }
}

impl Material {
    /// The method it draws.
    #[must_use]
    pub fn method(&self) -> &Method {
        &self.method
    }

    /// The bind group and uniform buffer, for [`ReliefRenderer::draw`].
    #[must_use]
    pub fn gpu(&self) -> &ReliefMaterial {
        &self.gpu
    }

    /// The uniforms as last set (written to the GPU by [`Material::write`]).
    #[must_use]
    pub fn uniforms(&self) -> &ReliefUniforms {
        &self.uniforms
    }

    /// Sets the camera: world-to-clip `view_proj` and the eye's world position.
    pub fn set_camera(&mut self, view_proj: glam::Mat4, eye: glam::Vec3) {
        self.uniforms.view_proj = view_proj.to_cols_array_2d();
        self.uniforms.camera_pos = [eye.x, eye.y, eye.z, 1.0];
    }

    /// Makes the material footprint-aware: binds `textures` (built from `data`, shared by any
    /// number of materials) as its group 1 and sets the level-of-detail uniforms of `params`
    /// (usually [`LodParams::for_method`](depthrelief_bake::lod::LodParams::for_method) of its
    /// method). Draw it with a pipeline of [`ReliefPipelineKey::lod`](crate::ReliefPipelineKey)
    /// (`HeadlessTarget::lod`).
    pub fn bind_lod(
        &mut self,
        renderer: &ReliefRenderer,
        device: &wgpu::Device,
        textures: &crate::LodTextures,
        data: &depthrelief_bake::horizon::LodData<'_>,
        params: &depthrelief_bake::lod::LodParams,
    ) {
        renderer.bind_lod(device, &mut self.gpu, textures);
        self.uniforms.set_lod(params, data.visible);
    }

    /// Sets the unit world direction **toward** the light.
    pub fn set_light(&mut self, toward_light: glam::Vec3) {
        self.uniforms.set_light(toward_light);
    }

    /// Sets what the colour target shows.
    pub fn set_display(&mut self, display: depthrelief_shaders::Display) {
        self.uniforms.display = display.code();
    }

    /// Replaces the method's parameters with those of `method`, which must be the same method
    /// (its baked data is bound already).
    ///
    /// # Errors
    /// [`GpuError::Invalid`] when `method` is another method than the material's.
    pub fn set_params(&mut self, method: &Method) -> Result<(), GpuError> {
        if method.id() != self.method.id() {
            return Err(GpuError::Invalid(format!(
                "a {} material cannot draw {method}: make a material for it",
                self.method
            )));
        }
        self.method = *method;
        self.uniforms.set_method(method);
        Ok(())
    }

    /// Writes the uniforms to the GPU (takes effect at the next queue submission).
    pub fn write(&self, queue: &wgpu::Queue) {
        self.gpu.set_uniforms(queue, &self.uniforms);
    }

    /// The key of the pipeline that draws this material into a pass with one colour target of
    /// `color_format` and an optional depth buffer (`frag_depth` written when there is one):
    /// its method, the lighting code only when its uniforms need it, the bracket start only
    /// when its depth-map start filter asks for it.
    #[must_use]
    pub fn pipeline_key(
        &self,
        color_format: wgpu::TextureFormat,
        depth_format: Option<wgpu::TextureFormat>,
    ) -> ReliefPipelineKey {
        ReliefPipelineKey {
            lighting: self.uniforms.needs_lighting(),
            bracket_start: matches!(
                self.method,
                Method::DepthMap(p) if p.start_filter == StartFilter::Bracket
            ),
            ..ReliefPipelineKey::color_only(self.method.id(), color_format, depth_format)
        }
    }
}
