//! The relief pipelines: one shader module, one bind group layout, a cache of render pipelines
//! keyed by method and targets, materials (uniforms + textures) and mesh buffers, and a draw call
//! that records into the caller's render pass (so an engine can draw relief meshes among its
//! own).

use crate::context::{with_error_scopes, GpuError};
use crate::upload::{AoTexture, ConeTexture, DepthMapTexture, HeightTexture, PyramidTexture};
use crate::vertex::Vertex;
use depthrelief_bake::methods::MethodId;
use depthrelief_shaders::{self as shaders, ReliefUniforms};
use std::collections::HashMap;
use wgpu::util::DeviceExt as _;

/// Size of [`ReliefUniforms`] in bytes.
const UNIFORM_SIZE: u64 = std::mem::size_of::<ReliefUniforms>() as u64;

/// Whether `method` can trace the curved ray with silhouettes on
/// ([`ReliefPipelineKey::silhouettes`]): every method the GPU draws itself, not the dense march
/// that stands in for the exact intersector ([`depthrelief_bake::methods::GpuEntry::stand_in`]).
#[must_use]
pub fn has_curved_ray(method: MethodId) -> bool {
    !method.info().gpu.stand_in
}

/// The formats of the targets after the colour one, at locations 1 to 3 (the ray record).
pub const AOV_FORMATS: [wgpu::TextureFormat; 3] = [
    wgpu::TextureFormat::R32Uint,
    wgpu::TextureFormat::Rgba32Float,
    wgpu::TextureFormat::R32Float,
];

/// The targets of the light-record pass (`fs_*_light`), at locations 0 and 1: `(light_slope_u,
/// light_slope_v, lit code, ao)` and the fetches `shadow | ao << 16` (see
/// [`crate::HeadlessFrame::light`]). 20 bytes per sample, apart from the colour pass's 32.
pub const LIGHT_FORMATS: [wgpu::TextureFormat; 2] = [
    wgpu::TextureFormat::Rgba32Float,
    wgpu::TextureFormat::R32Uint,
];

/// What identifies a cached pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ReliefPipelineKey {
    /// The method (fragment entry point).
    pub method: MethodId,
    /// Whether the fragment writes the relief hit's depth (`frag_depth`), so relief intersects
    /// other geometry correctly; needs `depth_format`.
    pub write_depth: bool,
    /// The colour target (location 0); linear RGB is written, so an `…Srgb` format gives the
    /// usual encoding.
    pub color_format: wgpu::TextureFormat,
    /// The depth buffer, if the pass has one (depth test `Less`, depth writes on).
    pub depth_format: Option<wgpu::TextureFormat>,
    /// Whether the pass has the three ray-record targets at locations 1 to 3
    /// ([`AOV_FORMATS`]: counts, ray, hit depth). Off for an engine pass with a single colour
    /// target: the shader's other outputs are then discarded.
    pub aovs: bool,
    /// Whether the colour pass carries the shadow and AO code (the WGSL override `LIGHTING`).
    /// Needed when [`ReliefUniforms`] turns shadows or AO on
    /// ([`ReliefUniforms::needs_lighting`](crate::ReliefUniforms::needs_lighting)); off, the
    /// compiler drops that code, which makes the pass markedly cheaper on some drivers (about
    /// 130 ms of a 512² lavapipe frame). On in [`ReliefPipelineKey::headless`] and
    /// [`ReliefPipelineKey::color_only`]; `HeadlessTarget` sets it from its uniforms.
    pub lighting: bool,
    /// Whether the depth-map pipeline carries the bracket start (the WGSL override
    /// `BRACKET_START`, `StartFilter::Bracket`); off, `ReliefUniforms::start_filter` is
    /// ignored and only the paper's single bin is compiled (about 20 ms of a 512² lavapipe
    /// frame). On in the constructors; `HeadlessTarget` sets it from the method.
    pub bracket_start: bool,
    /// Footprint-aware tracing (the WGSL override `LOD`): the searching methods trace the mean
    /// mip chain at the pixel's level, shading reads the level's mean normal and fades into
    /// the visible means (`depthrelief_bake::lod`); the material's group 1 must hold its
    /// [`LodTextures`](crate::LodTextures) ([`ReliefRenderer::bind_lod`]). Off in the
    /// constructors; not with [`ReliefPipelineKey::silhouettes`].
    pub lod: bool,
    /// Curved silhouettes (the WGSL override `SILHOUETTES`): the method traces the curved ray
    /// of the mesh's per-vertex curvature (`Vertex::curvature`) and discards the fragments
    /// whose ray leaves the relief's shell. Every method but the reference march
    /// ([`has_curved_ray`]; [`GpuError::Invalid`] for it); off in the constructors.
    pub silhouettes: bool,
}

impl ReliefPipelineKey {
    /// The key of the headless renderer: `Rgba8UnormSrgb` colour, `Depth32Float` depth, the
    /// ray-record targets, `frag_depth` written (`HeadlessTarget` turns that off unless its
    /// `frag_depth` is set).
    #[must_use]
    pub fn headless(method: MethodId) -> Self {
        Self {
            method,
            write_depth: true,
            color_format: wgpu::TextureFormat::Rgba8UnormSrgb,
            depth_format: Some(wgpu::TextureFormat::Depth32Float),
            aovs: true,
            lighting: true,
            bracket_start: true,
            lod: false,
            silhouettes: false,
        }
    }

    /// A key for an engine pass with one colour target of `color_format` and an optional
    /// depth buffer (`frag_depth` written when there is one).
    #[must_use]
    pub fn color_only(
        method: MethodId,
        color_format: wgpu::TextureFormat,
        depth_format: Option<wgpu::TextureFormat>,
    ) -> Self {
        Self {
            method,
            write_depth: depth_format.is_some(),
            color_format,
            depth_format,
            aovs: false,
            lighting: true,
            bracket_start: true,
            lod: false,
            silhouettes: false,
        }
    }

    /// The colour targets of the pipeline, in location order.
    #[must_use]
    pub fn targets(&self) -> Vec<Option<wgpu::ColorTargetState>> {
        let mut targets = vec![Some(wgpu::ColorTargetState {
            format: self.color_format,
            blend: None,
            write_mask: wgpu::ColorWrites::ALL,
        })];
        if self.aovs {
            targets.extend(AOV_FORMATS.iter().map(|&format| {
                Some(wgpu::ColorTargetState {
                    format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })
            }));
        }
        targets
    }
}

/// The textures of a material, one per binding of group 0 after the uniforms, for
/// [`ReliefRenderer::bind_textures`] ([`ReliefRenderer::material`] chooses them itself).
#[derive(Clone, Copy, Debug)]
pub struct MaterialTextures<'a> {
    /// Binding 1: the height field.
    pub height: &'a HeightTexture,
    /// Binding 2: the depth maps ([`DepthMapTexture::dummy`] when none).
    pub maps: &'a DepthMapTexture,
    /// Binding 3: the baked AO ([`AoTexture::dummy`] when none).
    pub ao: &'a AoTexture,
    /// Binding 4: the min pyramid ([`PyramidTexture::dummy`] when none).
    pub pyramid: &'a PyramidTexture,
    /// Binding 5: the cone texture ([`ConeTexture::dummy`] when none).
    pub cones: &'a ConeTexture,
    /// Binding 6: the safe starts of `depthmap-exact`, uploaded as depth maps
    /// ([`DepthMapTexture::new`] of [`depthrelief_bake::baked::SafeStarts::maps`];
    /// [`DepthMapTexture::dummy`] when none).
    pub safe_starts: &'a DepthMapTexture,
}

/// A relief mesh on the GPU: vertex and index buffers.
#[derive(Debug, Clone)]
pub struct MeshBuffers {
    /// Vertices ([`Vertex::layout`]).
    pub vertex_buffer: wgpu::Buffer,
    /// `u32` indices, a triangle list.
    pub index_buffer: wgpu::Buffer,
    /// Number of indices.
    pub index_count: u32,
}

impl MeshBuffers {
    /// Uploads a triangle list.
    ///
    /// # Errors
    /// [`GpuError::Invalid`] for an empty mesh, an index count that is not a multiple of 3 or
    /// an index out of range; [`GpuError::Wgpu`] when wgpu refuses a buffer.
    pub fn new(
        device: &wgpu::Device,
        vertices: &[Vertex],
        indices: &[u32],
    ) -> Result<Self, GpuError> {
        if vertices.is_empty() || indices.is_empty() {
            return Err(GpuError::Invalid(format!(
                "a mesh needs vertices and indices ({} vertices, {} indices)",
                vertices.len(),
                indices.len()
            )));
        }
        if !indices.len().is_multiple_of(3) {
            return Err(GpuError::Invalid(format!(
                "{} indices do not make a triangle list",
                indices.len()
            )));
        }
        if let Some(&bad) = indices.iter().find(|&&i| i as usize >= vertices.len()) {
            return Err(GpuError::Invalid(format!(
                "index {bad} out of range for {} vertices",
                vertices.len()
            )));
        }
        let index_count = u32::try_from(indices.len())
            .map_err(|_| GpuError::Invalid(format!("{} indices are too many", indices.len())))?;
        with_error_scopes(device, || Self {
            vertex_buffer: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("depthrelief vertices"),
                contents: bytemuck::cast_slice(vertices),
                usage: wgpu::BufferUsages::VERTEX,
            }),
            index_buffer: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("depthrelief indices"),
                contents: bytemuck::cast_slice(indices),
                usage: wgpu::BufferUsages::INDEX,
            }),
            index_count,
        })
    }
}

/// What one relief object binds: its own uniform buffer and the bind group of group 0 (uniforms,
/// height map, depth maps, baked AO). Several materials can be drawn in one pass, each with its
/// own uniforms.
#[derive(Debug, Clone)]
pub struct ReliefMaterial {
    /// The uniform buffer (`UNIFORM | COPY_DST`, 144 bytes).
    pub uniform_buffer: wgpu::Buffer,
    /// Group 0.
    pub bind_group: wgpu::BindGroup,
    /// Group 1 ([`ReliefRenderer::bind_lod`]); `None`: the renderer's one-texel stand-ins.
    pub lod_group: Option<wgpu::BindGroup>,
}

impl ReliefMaterial {
    /// Writes the uniforms (takes effect at the next queue submission).
    pub fn set_uniforms(&self, queue: &wgpu::Queue, uniforms: &ReliefUniforms) {
        queue.write_buffer(&self.uniform_buffer, 0, bytemuck::bytes_of(uniforms));
    }
}

/// The sampler that `gather_sampler` (binding 7 of [`ReliefRenderer`]'s group 0, and the
/// parameter of that name in the WGSL library) must be: repeat addressing on u and v, nearest
/// filtering. Every bilinear read of the height field, the cone texture and the baked AO is one
/// `textureGather` through it; a gather reads the texels as stored, so the result is the CPU
/// reference's bit for bit, and the WGSL does the wrap or clamp of
/// [`ReliefUniforms::addressing`](crate::ReliefUniforms) itself.
#[must_use]
pub fn gather_sampler_descriptor() -> wgpu::SamplerDescriptor<'static> {
    wgpu::SamplerDescriptor {
        label: Some("depthrelief gather"),
        address_mode_u: wgpu::AddressMode::Repeat,
        address_mode_v: wgpu::AddressMode::Repeat,
        address_mode_w: wgpu::AddressMode::Repeat,
        ..wgpu::SamplerDescriptor::default()
    }
}

/// The relief renderer: the shader module of [`shaders::pipeline_wgsl`], the bind group layout
/// of group 0, the gather sampler ([`gather_sampler_descriptor`]) and a cache of pipelines.
///
/// ```no_run
/// # use depthrelief_render::*;
/// # use depthrelief_render::bake::{builtin::Builtin, methods::{DataSettings, MethodData, MethodId}};
/// # fn f(ctx: &GpuContext, mesh: &MeshBuffers, pass: &mut wgpu::RenderPass<'_>)
/// #     -> Result<(), Box<dyn std::error::Error>> {
/// let field = Builtin::Pyramids.build(256);
/// let method = MethodId::DepthMap.default_method();
/// let data = MethodData::build(&method, &field, &DataSettings::new(0.1))?;
/// let mut renderer = ReliefRenderer::new(&ctx.device)?;
/// let material = renderer.material(&ctx.device, &ctx.queue, &field, &method, &data)?;
/// let key = material.pipeline_key(
///     wgpu::TextureFormat::Bgra8UnormSrgb,
///     Some(wgpu::TextureFormat::Depth32Float),
/// );
/// let pipeline = renderer.pipeline(&ctx.device, key)?;
/// renderer.draw(pass, &pipeline, material.gpu(), mesh);
/// # Ok(()) }
/// ```
#[derive(Debug)]
pub struct ReliefRenderer {
    module: wgpu::ShaderModule,
    bind_group_layout: wgpu::BindGroupLayout,
    lod_layout: wgpu::BindGroupLayout,
    lod_dummy: wgpu::BindGroup,
    gather_sampler: wgpu::Sampler,
    pipeline_layout: wgpu::PipelineLayout,
    pipelines: HashMap<ReliefPipelineKey, wgpu::RenderPipeline>,
    light_pipelines:
        HashMap<(MethodId, bool, Option<wgpu::TextureFormat>, bool), wgpu::RenderPipeline>,
}

impl ReliefRenderer {
    /// A renderer with the crate's pipeline shader.
    ///
    /// # Errors
    /// [`GpuError::Wgpu`] when wgpu refuses the shader or the layouts.
    pub fn new(device: &wgpu::Device) -> Result<Self, GpuError> {
        Self::from_wgsl(device, &shaders::pipeline_wgsl())
    }

    /// A renderer with another pipeline shader (same bindings and entry points as
    /// `main.wgsl`), e.g. a modified copy.
    ///
    /// # Errors
    /// [`GpuError::Wgpu`] when the WGSL does not compile or wgpu refuses the layouts.
    pub fn from_wgsl(device: &wgpu::Device, wgsl: &str) -> Result<Self, GpuError> {
        let module = with_error_scopes(device, || {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("depthrelief pipeline"),
                source: wgpu::ShaderSource::Wgsl(wgsl.into()),
            })
        })?;
        let (bind_group_layout, lod_layout, gather_sampler, pipeline_layout) =
            with_error_scopes(device, || {
                let bind_group_layout = device.create_bind_group_layout(&Self::layout_descriptor());
                let lod_layout =
                    device.create_bind_group_layout(&crate::LodTextures::layout_descriptor());
                let gather_sampler = device.create_sampler(&gather_sampler_descriptor());
                let pipeline_layout =
                    device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                        label: Some("depthrelief"),
                        bind_group_layouts: &[Some(&bind_group_layout), Some(&lod_layout)],
                        immediate_size: 0,
                    });
                (
                    bind_group_layout,
                    lod_layout,
                    gather_sampler,
                    pipeline_layout,
                )
            })?;
        let queue_less = crate::LodTextures::dummy_without_queue(device)?;
        let lod_dummy = queue_less.bind_group(device, &lod_layout);
        Ok(Self {
            module,
            bind_group_layout,
            lod_layout,
            lod_dummy,
            gather_sampler,
            pipeline_layout,
            pipelines: HashMap::new(),
            light_pipelines: HashMap::new(),
        })
    }

    /// The bind group layout of group 0 (binding 0: [`ReliefUniforms`], 1: height map, 2: depth
    /// maps, 3: baked AO).
    #[must_use]
    pub fn bind_group_layout(&self) -> &wgpu::BindGroupLayout {
        &self.bind_group_layout
    }

    /// The shader module.
    #[must_use]
    pub fn module(&self) -> &wgpu::ShaderModule {
        &self.module
    }

    fn layout_descriptor() -> wgpu::BindGroupLayoutDescriptor<'static> {
        /// A fragment-stage texture of group 0 (read with `textureLoad`, or gathered through
        /// binding 7).
        const fn texture(
            binding: u32,
            sample_type: wgpu::TextureSampleType,
            view_dimension: wgpu::TextureViewDimension,
        ) -> wgpu::BindGroupLayoutEntry {
            wgpu::BindGroupLayoutEntry {
                binding,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type,
                    view_dimension,
                    multisampled: false,
                },
                count: None,
            }
        }
        const FLOAT: wgpu::TextureSampleType = wgpu::TextureSampleType::Float { filterable: false };
        const UINT: wgpu::TextureSampleType = wgpu::TextureSampleType::Uint;
        const D2: wgpu::TextureViewDimension = wgpu::TextureViewDimension::D2;
        const D2_ARRAY: wgpu::TextureViewDimension = wgpu::TextureViewDimension::D2Array;
        const ENTRIES: [wgpu::BindGroupLayoutEntry; 8] = [
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: wgpu::BufferSize::new(UNIFORM_SIZE),
                },
                count: None,
            },
            // The height field, the depth maps, the baked AO, the min pyramid, the cone
            // texture, the safe starts (MaterialTextures, in binding order).
            texture(1, FLOAT, D2),
            texture(2, UINT, D2_ARRAY),
            texture(3, FLOAT, D2),
            texture(4, FLOAT, D2),
            texture(5, FLOAT, D2),
            texture(6, UINT, D2_ARRAY),
            // The sampler of the gathers (gather_sampler_descriptor).
            wgpu::BindGroupLayoutEntry {
                binding: 7,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::NonFiltering),
                count: None,
            },
        ];
        wgpu::BindGroupLayoutDescriptor {
            label: Some("depthrelief group 0"),
            entries: &ENTRIES,
        }
    }

    /// Lower level than [`ReliefRenderer::material`], which picks the textures and fills the
    /// method's uniforms itself; kept for tools that share one set of textures between methods.
    ///
    /// A material: a new uniform buffer (holding [`ReliefUniforms::default`] until
    /// [`ReliefMaterial::set_uniforms`]) bound with `height` and `maps` (use
    /// [`DepthMapTexture::dummy`] for methods without depth maps), and no baked AO (an
    /// [`AoTexture::dummy`]; see [`ReliefRenderer::bind_with_ao`]).
    ///
    /// # Errors
    /// [`GpuError::Wgpu`] when wgpu refuses the bind group.
    pub fn bind(
        &self,
        device: &wgpu::Device,
        height: &HeightTexture,
        maps: &DepthMapTexture,
    ) -> Result<ReliefMaterial, GpuError> {
        let ao = AoTexture::dummy(device)?;
        self.bind_with_ao(device, height, maps, &ao)
    }

    /// As [`ReliefRenderer::bind`], with a baked AO texture at binding 3 (read with
    /// `AoMode::Baked`).
    ///
    /// # Errors
    /// [`GpuError::Wgpu`] when wgpu refuses the bind group.
    pub fn bind_with_ao(
        &self,
        device: &wgpu::Device,
        height: &HeightTexture,
        maps: &DepthMapTexture,
        ao: &AoTexture,
    ) -> Result<ReliefMaterial, GpuError> {
        let pyramid = PyramidTexture::dummy(device)?;
        let cones = ConeTexture::dummy(device)?;
        self.bind_textures(
            device,
            MaterialTextures {
                height,
                maps,
                ao,
                pyramid: &pyramid,
                cones: &cones,
                safe_starts: maps,
            },
        )
    }

    /// A material over every texture of group 0 (use the `dummy` of those a method does not
    /// read). Lower level than [`ReliefRenderer::material`]: the caller chooses the textures and
    /// fills the uniforms; the tools use it to share one set of textures between methods.
    ///
    /// # Errors
    /// [`GpuError::Wgpu`] when wgpu refuses the bind group.
    pub fn bind_textures(
        &self,
        device: &wgpu::Device,
        textures: MaterialTextures<'_>,
    ) -> Result<ReliefMaterial, GpuError> {
        let MaterialTextures {
            height,
            maps,
            ao,
            pyramid,
            cones,
            safe_starts,
        } = textures;
        with_error_scopes(device, || {
            let uniform_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("depthrelief uniforms"),
                contents: bytemuck::bytes_of(&ReliefUniforms::default()),
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            });
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("depthrelief group 0"),
                layout: &self.bind_group_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: uniform_buffer.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: wgpu::BindingResource::TextureView(&height.view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: wgpu::BindingResource::TextureView(&maps.view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: wgpu::BindingResource::TextureView(&ao.view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: wgpu::BindingResource::TextureView(&pyramid.view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 5,
                        resource: wgpu::BindingResource::TextureView(&cones.view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 6,
                        resource: wgpu::BindingResource::TextureView(&safe_starts.view),
                    },
                    wgpu::BindGroupEntry {
                        binding: 7,
                        resource: wgpu::BindingResource::Sampler(&self.gather_sampler),
                    },
                ],
            });
            ReliefMaterial {
                uniform_buffer,
                bind_group,
                lod_group: None,
            }
        })
    }

    /// Binds `textures` as `material`'s group 1, for pipelines with
    /// [`ReliefPipelineKey::lod`].
    pub fn bind_lod(
        &self,
        device: &wgpu::Device,
        material: &mut ReliefMaterial,
        textures: &crate::LodTextures,
    ) {
        material.lod_group = Some(textures.bind_group(device, &self.lod_layout));
    }

    /// The pipeline of `key`, created (inside error scopes) on first use and cached. The
    /// returned handle is a cheap clone of the cached one.
    ///
    /// # Errors
    /// [`GpuError::Invalid`] when `write_depth` is asked without a depth format;
    /// [`GpuError::Wgpu`] when wgpu refuses the pipeline (a missing entry point, a target
    /// format the device cannot render to, too many colour-attachment bytes…). Nothing is
    /// cached then.
    pub fn pipeline(
        &mut self,
        device: &wgpu::Device,
        key: ReliefPipelineKey,
    ) -> Result<wgpu::RenderPipeline, GpuError> {
        if let Some(p) = self.pipelines.get(&key) {
            return Ok(p.clone());
        }
        if key.write_depth && key.depth_format.is_none() {
            return Err(GpuError::Invalid(
                "a pipeline that writes frag_depth needs a depth format".into(),
            ));
        }
        if key.lod && key.silhouettes {
            return Err(GpuError::Invalid(
                "footprint-aware tracing with curved silhouettes is not built (the levels are the flat ray's)".into(),
            ));
        }
        if key.silhouettes && !has_curved_ray(key.method) {
            return Err(GpuError::Invalid(format!(
                "curved silhouettes: {:?} has no curved ray (the reference march is drawn flat; the curved ground truth is the CPU's)",
                key.method
            )));
        }
        let targets = key.targets();
        let constants = [
            ("LIGHTING", f64::from(u8::from(key.lighting))),
            ("BRACKET_START", f64::from(u8::from(key.bracket_start))),
            ("SILHOUETTES", f64::from(u8::from(key.silhouettes))),
            ("LOD", f64::from(u8::from(key.lod))),
        ];
        let pipeline = self.create(
            device,
            &shaders::fragment_entry(key.method, key.write_depth),
            &targets,
            key.depth_format,
            &constants,
        )?;
        self.pipelines.insert(key, pipeline.clone());
        Ok(pipeline)
    }

    /// The pipeline of the light-record pass of `method` (entry point
    /// [`shaders::light_fragment_entry`]): targets [`LIGHT_FORMATS`], a depth buffer of
    /// `depth_format` if given (test `Less`, writes on), `frag_depth` written when `write_depth`,
    /// the curved ray traced when `silhouettes` (as the colour pass's
    /// [`ReliefPipelineKey::silhouettes`], so both passes cover the same pixels and light the
    /// same hits). Created on first use and cached.
    ///
    /// # Errors
    /// [`GpuError::Invalid`] for `write_depth` without a depth format or `silhouettes` with a
    /// method that has no curved ray; [`GpuError::Wgpu`] when wgpu refuses the pipeline.
    pub fn light_pipeline(
        &mut self,
        device: &wgpu::Device,
        method: MethodId,
        write_depth: bool,
        depth_format: Option<wgpu::TextureFormat>,
        silhouettes: bool,
    ) -> Result<wgpu::RenderPipeline, GpuError> {
        let key = (method, write_depth, depth_format, silhouettes);
        if let Some(p) = self.light_pipelines.get(&key) {
            return Ok(p.clone());
        }
        if write_depth && depth_format.is_none() {
            return Err(GpuError::Invalid(
                "a pipeline that writes frag_depth needs a depth format".into(),
            ));
        }
        let entry = shaders::light_fragment_entry(method, write_depth);
        let targets: Vec<Option<wgpu::ColorTargetState>> = LIGHT_FORMATS
            .iter()
            .map(|&format| {
                Some(wgpu::ColorTargetState {
                    format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })
            })
            .collect();
        if silhouettes && !has_curved_ray(method) {
            return Err(GpuError::Invalid(format!(
                "curved silhouettes: {method:?} has no curved ray (the reference march is drawn flat)"
            )));
        }
        // The light record always carries the lighting code (the other overrides' defaults).
        let constants = [("SILHOUETTES", f64::from(u8::from(silhouettes)))];
        let pipeline = self.create(device, &entry, &targets, depth_format, &constants)?;
        self.light_pipelines.insert(key, pipeline.clone());
        Ok(pipeline)
    }

    /// A pipeline of the shader module: vertex stage `vs_main`, fragment `entry` with the override
    /// `constants`, both faces, depth test `Less` with writes where `depth_format` is given;
    /// created inside error scopes.
    fn create(
        &self,
        device: &wgpu::Device,
        entry: &str,
        targets: &[Option<wgpu::ColorTargetState>],
        depth_format: Option<wgpu::TextureFormat>,
        constants: &[(&str, f64)],
    ) -> Result<wgpu::RenderPipeline, GpuError> {
        with_error_scopes(device, || {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(entry),
                layout: Some(&self.pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &self.module,
                    entry_point: Some("vs_main"),
                    compilation_options: wgpu::PipelineCompilationOptions::default(),
                    buffers: &[Some(Vertex::layout())],
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    // Both faces: the fragment discards where the view is behind the tangent
                    // plane, whatever the mesh's winding.
                    cull_mode: None,
                    ..Default::default()
                },
                depth_stencil: depth_format.map(|format| wgpu::DepthStencilState {
                    format,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: wgpu::StencilState::default(),
                    bias: wgpu::DepthBiasState::default(),
                }),
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &self.module,
                    entry_point: Some(entry),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants,
                        ..Default::default()
                    },
                    targets,
                }),
                multiview_mask: None,
                cache: None,
            })
        })
    }

    /// Records one draw of `mesh` with `pipeline` and `material` into the caller's render pass
    /// (its attachments must match the pipeline's key).
    pub fn draw(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        pipeline: &wgpu::RenderPipeline,
        material: &ReliefMaterial,
        mesh: &MeshBuffers,
    ) {
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, &material.bind_group, &[]);
        pass.set_bind_group(
            1,
            material.lod_group.as_ref().unwrap_or(&self.lod_dummy),
            &[],
        );
        pass.set_vertex_buffer(0, mesh.vertex_buffer.slice(..));
        pass.set_index_buffer(mesh.index_buffer.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..mesh.index_count, 0, 0..1);
    }
}
