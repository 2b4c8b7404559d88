//! The material: [`DepthReliefExtension`] over Bevy's `StandardMaterial`
//! ([`DepthReliefMaterial`]), its uniform ([`DepthReliefUniform`]) and its pipeline key
//! ([`DepthReliefKey`]).

use bevy::asset::{Asset, Handle};
use bevy::image::Image;
use bevy::mesh::{Mesh, MeshVertexBufferLayoutRef};
use bevy::pbr::{
    ExtendedMaterial, MaterialExtension, MaterialExtensionKey, MaterialExtensionPipeline,
    MeshPipelineKey, StandardMaterial,
};
use bevy::reflect::TypePath;
use bevy::render::render_resource::{
    AsBindGroup, FragmentState, RenderPipelineDescriptor, ShaderType, SpecializedMeshPipelineError,
};
use bevy::shader::{ShaderDefVal, ShaderRef};
use depthrelief_bake::lod::LodParams;
use depthrelief_bake::methods::{DepthMapParams, Method, MethodId, StartFilter};
use depthrelief_bake::Addressing;
use depthrelief_shaders::MethodUniforms;

use crate::shaders::MATERIAL_SHADER;
use crate::textures::ReliefLayout;

/// Bevy's `StandardMaterial` with depthrelief's relief on top: the material to put on a mesh
/// (with normals, uvs and tangents: `Mesh::with_generated_tangents`).
pub type DepthReliefMaterial = ExtendedMaterial<StandardMaterial, DepthReliefExtension>;

/// What the material draws: the lit relief, or one of the debug views.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ReliefDisplay {
    /// Bevy's PBR at the relief hit (the default).
    #[default]
    Shaded,
    /// Heatmap of the height fetches per pixel (0 to [`DepthReliefExtension::heatmap_max`]).
    HeightFetches,
    /// Heatmap of the depth-map (and safe-start) fetches per pixel.
    DepthMapFetches,
    /// Heatmap of every texture instruction of the trace.
    AllFetches,
    /// The hit record, unlit: `(fract(u), fract(v), d, 1)` of the hit (`d` in `[0, 1]`, 0 on
    /// the polygon). Render it to an `Rgba16Float` or wider target with tonemapping off to read
    /// it back (the plugin's GPU test does).
    Hit,
    /// The depth the view's depth prepass holds at the pixel and the main pass's hit depth,
    /// unlit: `(prepass depth, hit depth, 0, 1)` in Bevy's reverse-Z NDC (the prepass depth is
    /// 0 on a camera without `DepthPrepass`). Read it back as [`ReliefDisplay::Hit`].
    PrepassDepth,
    /// The shadow at the hit as Bevy's lighting reads it, of the first directional light, or
    /// in a scene without one of the first point or spot light of the hit's light cluster
    /// (1 lit, 0 in shadow; 1 where that light casts no shadows), unlit:
    /// `(shadow, d, 0, 1)`. Read it back as [`ReliefDisplay::Hit`].
    Shadow,
    /// The view ray in uv space, unlit: `(fract(entry u), fract(entry v), slope u, slope v)`
    /// rounded to `f16`, the `ViewRay` the trace starts from (`depthrelief_bake::ViewRay::new`
    /// of the same entry and slope is the same ray on the CPU, so a tool can trace the exact hit
    /// of any mesh's pixels). Its alpha is the slope's `v`: take the coverage from a
    /// [`ReliefDisplay::Hit`] capture.
    Ray,
    /// What [`ReliefDisplay::Ray`] rounded off, times 4096: `ray + low / 4096` is the ray to
    /// about 22 bits through an `Rgba16Float` target (Bevy's HDR main texture).
    RayLow,
    /// The relief's shading normal at the hit in the tangent frame (T along +u, B along +v,
    /// the polygon's normal), unlit: `(x, y, z, 1)`, unit length. Footprint-aware, the mean
    /// normal of the level the hit lies on (before the fade blends it into Bevy's normal).
    Normal,
}

impl ReliefDisplay {
    /// Every display, in the order of their codes.
    pub const ALL: [ReliefDisplay; 10] = [
        ReliefDisplay::Shaded,
        ReliefDisplay::HeightFetches,
        ReliefDisplay::DepthMapFetches,
        ReliefDisplay::AllFetches,
        ReliefDisplay::Hit,
        ReliefDisplay::PrepassDepth,
        ReliefDisplay::Shadow,
        ReliefDisplay::Ray,
        ReliefDisplay::RayLow,
        ReliefDisplay::Normal,
    ];

    /// The code of `DepthReliefUniform::display` (`DISPLAY_*` in the shader).
    #[must_use]
    pub fn code(self) -> u32 {
        match self {
            ReliefDisplay::Shaded => 0,
            ReliefDisplay::HeightFetches => 1,
            ReliefDisplay::DepthMapFetches => 2,
            ReliefDisplay::AllFetches => 3,
            ReliefDisplay::Hit => 4,
            ReliefDisplay::PrepassDepth => 5,
            ReliefDisplay::Shadow => 6,
            ReliefDisplay::Ray => 7,
            ReliefDisplay::RayLow => 8,
            ReliefDisplay::Normal => 9,
        }
    }
}

/// The relief half of [`DepthReliefMaterial`]: the method and its parameters, the depth scale,
/// the debug view, depth write, and the textures of one height map ([`crate::ReliefTextures`]).
///
/// Build it with [`DepthReliefExtension::new`] from textures you made
/// ([`crate::ReliefTextures::add`]) or let the plugin bake them ([`crate::BakeRelief`]).
#[derive(Asset, TypePath, AsBindGroup, Clone, Debug)]
#[uniform(100, DepthReliefUniform)]
#[bind_group_data(DepthReliefKey)]
pub struct DepthReliefExtension {
    /// The method and its parameters (the method is the pipeline key; its parameters go to the
    /// uniform). [`Method::Exact`] has no GPU twin: it draws as the renderer's reference, relief
    /// with [`DepthReliefExtension::reference_steps`] linear and 16 binary steps.
    pub method: Method,
    /// Depth of the relief in uv units (the bake's depth scale for the methods that use baked
    /// data).
    pub depth_scale: f32,
    /// What to draw.
    pub display: ReliefDisplay,
    /// The fetch count drawn at the hot end of the heatmaps.
    pub heatmap_max: f32,
    /// Linear steps of [`Method::Exact`]'s GPU stand-in.
    pub reference_steps: u32,
    /// Writes the hit's depth (`frag_depth`) in the main pass, so the relief intersects other
    /// geometry. On a camera with a depth prepass the prepass holds the hit's depth (and its
    /// normal with a normal prepass) and the main pass writes it whatever this says.
    pub depth_write: bool,
    /// Whether Bevy's prepasses and shadow passes hold the polygon instead of the relief. Off
    /// (the default), they trace the relief: the depth prepass holds the hit's depth (and the
    /// normal prepass its normal), and the shadow maps hold the relief as the light sees it,
    /// so it shadows itself and other meshes. On, they hold the flat polygon, as Bevy's own
    /// parallax mapping does: a trace less per pass and per light, shadows cast by the polygon,
    /// and no depth write in the main pass of a camera with a depth prepass (its hit lies
    /// behind the polygon's depth there, and would fail the depth test). Bevy's deferred
    /// prepass, the only pass of a deferred material, traces the relief whatever this says.
    pub flat_prepass: bool,
    /// Footprint-aware tracing (`None`, the default: every pixel traces the height field
    /// itself). With it, each pixel traces at the level of detail of its footprint in texels
    /// (from the uv's derivatives): the methods that search (relief, POM, the depth maps, the
    /// cone maps) trace that level of the mean mip chain ([`Self::mip_atlas`]) with step
    /// counts scaled to it, the exact ones (`maxmip`, `depthmap-exact`) trace level 0 exactly;
    /// from `fade_start` over `fade_width` levels the relief fades into the
    /// `StandardMaterial` itself (its uv, its normal, normal map included, and the polygon's
    /// depth), and a pixel faded out traces nothing. The same trace as
    /// `depthrelief_bake::methods::Tracer::trace_at_level` at the pixel's level
    /// (`LodParams::lod`); [`LodParams::validate`] says which values are usable.
    pub lod: Option<LodParams>,
    /// Layout of the baked textures (directions, quantisation, addressing).
    pub layout: ReliefLayout,
    /// Depth in `[0, 1]`, `R8Unorm` or `R32Float` ([`crate::textures::height_image`]).
    #[texture(101, sample_type = "float", filterable = false)]
    pub height: Handle<Image>,
    /// The depth maps, `R8Uint`/`R16Uint` array ([`crate::textures::depth_map_image`]).
    #[texture(102, dimension = "2d_array", sample_type = "u_int")]
    pub depth_maps: Handle<Image>,
    /// The min pyramid ([`crate::textures::pyramid_image`]).
    #[texture(103, sample_type = "float", filterable = false)]
    pub pyramid: Handle<Image>,
    /// The cone map ([`crate::textures::cone_image`]).
    #[texture(104, sample_type = "float", filterable = false)]
    pub cone_map: Handle<Image>,
    /// The safe starts of `depthmap-exact` ([`crate::textures::depth_map_image`] of
    /// `SafeStarts::maps`).
    #[texture(105, dimension = "2d_array", sample_type = "u_int")]
    pub safe_starts: Handle<Image>,
    /// The image whose sampler is the shader's `gather_sampler` (binding 106), through which
    /// every bilinear read of the height and cone textures is one `textureGather`
    /// ([`crate::textures::gather_image`]: one `R8Uint` texel with
    /// [`crate::textures::gather_sampler`], repeat and nearest). Its texel is never read. It is
    /// an image of its own because Bevy binds a non-filtering sampler only from an image whose
    /// format the device does not filter, which the height's `R8Unorm` (or `R32Float`, where
    /// the device filters it) is not; so any of the textures above may be swapped for images of
    /// your own with any sampler. (Bevy binds a sampler only beside its texture: that is
    /// binding 107, which the shader does not read.)
    #[texture(107, sample_type = "u_int")]
    #[sampler(106, sampler_type = "non_filtering")]
    pub gather: Handle<Image>,
    /// The mean mip chain's levels from 1 up in one `R32Float` atlas, read by footprint-aware
    /// tracing ([`crate::textures::mip_atlas_image`]).
    #[texture(108, sample_type = "float", filterable = false)]
    pub mip_atlas: Handle<Image>,
    /// The mean shading normals, one mip level per level, with their trilinear sampler,
    /// read by footprint-aware tracing at the traced level
    /// ([`crate::textures::mean_normals_image`]).
    #[texture(109)]
    #[sampler(110)]
    pub mean_normals: Handle<Image>,
}

impl DepthReliefExtension {
    /// The relief of `textures` drawn with `method` at `depth_scale`, shaded, without depth
    /// write.
    #[must_use]
    pub fn new(method: Method, depth_scale: f32, textures: &crate::ReliefTextures) -> Self {
        Self {
            method,
            depth_scale,
            display: ReliefDisplay::Shaded,
            heatmap_max: 64.0,
            reference_steps: 512,
            depth_write: false,
            flat_prepass: false,
            lod: None,
            layout: textures.layout,
            height: textures.height.clone(),
            depth_maps: textures.depth_maps.clone(),
            pyramid: textures.pyramid.clone(),
            cone_map: textures.cone_map.clone(),
            safe_starts: textures.safe_starts.clone(),
            gather: textures.gather.clone(),
            mip_atlas: textures.mip_atlas.clone(),
            mean_normals: textures.mean_normals.clone(),
        }
    }

    /// Replaces the textures (and their layout) with `textures`.
    pub fn set_textures(&mut self, textures: &crate::ReliefTextures) {
        self.layout = textures.layout;
        self.height = textures.height.clone();
        self.depth_maps = textures.depth_maps.clone();
        self.pyramid = textures.pyramid.clone();
        self.cone_map = textures.cone_map.clone();
        self.safe_starts = textures.safe_starts.clone();
        self.gather = textures.gather.clone();
        self.mip_atlas = textures.mip_atlas.clone();
        self.mean_normals = textures.mean_normals.clone();
    }
}

/// The uniform of [`DepthReliefExtension`] at binding 100. WGSL twin: `DepthReliefUniform` in
/// `shaders/depthrelief_material.wgsl` (same fields, same order, 96 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, ShaderType, bytemuck::Pod, bytemuck::Zeroable)]
pub struct DepthReliefUniform {
    /// Depth of the relief in uv units.
    pub depth_scale: f32,
    /// Linear steps (relief, depth maps).
    pub linear_steps: u32,
    /// Binary steps (relief, depth maps, cones).
    pub binary_steps: u32,
    /// POM's most layers.
    pub pom_max_layers: f32,
    /// Azimuth bins of the depth maps.
    pub dirs_azimuth: u32,
    /// Polar bins of the depth maps.
    pub dirs_polar: u32,
    /// 0: zenith side, 1: nearest.
    pub polar_choice: u32,
    /// Largest code of the depth maps.
    pub map_max_code: f32,
    /// 0: wrap, 1: clamp.
    pub addressing: u32,
    /// 1 when the depth maps' search is grid aligned.
    pub grid_aligned: u32,
    /// The start filter's code (single bin, bracket).
    pub start_filter: u32,
    /// Iteration cap of the pyramid walks.
    pub max_iterations: u32,
    /// Cone steps.
    pub cone_steps: u32,
    /// 1 with the robust minimum step.
    pub cone_min_step: u32,
    /// Largest code of the safe starts.
    pub safe_max_code: f32,
    /// Linear steps of the reference.
    pub reference_steps: u32,
    /// [`ReliefDisplay::code`].
    pub display: u32,
    /// The heatmap's hot end.
    pub heatmap_max: f32,
    /// [`LodParams::bias`] (read with footprint-aware tracing only).
    pub lod_bias: f32,
    /// [`LodParams::fade_start`].
    pub lod_fade_start: f32,
    /// [`LodParams::fade_width`].
    pub lod_fade_width: f32,
    /// Padding to 16 bytes.
    pub _pad0: u32,
    /// Padding to 16 bytes.
    pub _pad1: u32,
    /// Padding to 16 bytes.
    pub _pad2: u32,
}

impl DepthReliefUniform {
    /// The uniform of `method` at `depth_scale` over textures of `layout`: the method block is
    /// `depthrelief_shaders::MethodUniforms`, the one mapping from a method to what the GPU
    /// reads, shared with `depthrelief-render`.
    #[must_use]
    pub fn of(method: &Method, depth_scale: f32, layout: &ReliefLayout) -> Self {
        let mut m = MethodUniforms::new(method, depth_scale);
        m.dirs_azimuth = layout.dirs_azimuth;
        m.dirs_polar = layout.dirs_polar;
        m.map_max_code = layout.map_max_code;
        m.safe_max_code = layout.safe_max_code;
        m.set_addressing(layout.addressing);
        Self::from_method(m)
    }

    /// The method block `m` with the shaded display and the default heatmap scale. Every field
    /// of `MethodUniforms` is named here (no `..`), so a field added there is a compile error
    /// here until it is carried over.
    #[must_use]
    pub fn from_method(m: MethodUniforms) -> Self {
        let MethodUniforms {
            depth_scale,
            linear_steps,
            binary_steps,
            pom_max_layers,
            dirs_azimuth,
            dirs_polar,
            polar_choice,
            map_max_code,
            addressing,
            grid_aligned,
            start_filter,
            max_iterations,
            cone_steps,
            cone_min_step,
            safe_max_code,
            reference_steps,
        } = m;
        Self {
            depth_scale,
            linear_steps,
            binary_steps,
            pom_max_layers,
            dirs_azimuth,
            dirs_polar,
            polar_choice,
            map_max_code,
            addressing,
            grid_aligned,
            start_filter,
            max_iterations,
            cone_steps,
            cone_min_step,
            safe_max_code,
            reference_steps,
            display: 0,
            heatmap_max: 64.0,
            lod_bias: 0.0,
            lod_fade_start: 0.0,
            lod_fade_width: 1.0,
            _pad0: 0,
            _pad1: 0,
            _pad2: 0,
        }
    }
}

impl From<&DepthReliefExtension> for DepthReliefUniform {
    fn from(e: &DepthReliefExtension) -> Self {
        let mut u = Self::of(&e.method, e.depth_scale, &e.layout);
        u.display = e.display.code();
        u.heatmap_max = e.heatmap_max.max(1.0);
        u.reference_steps = e.reference_steps.max(1);
        if let Some(lod) = e.lod {
            u.lod_bias = lod.bias;
            u.lod_fade_start = lod.fade_start;
            // The fade divides by its width: a width that is not positive fades at once.
            u.lod_fade_width = if lod.fade_width > 0.0 {
                lod.fade_width
            } else {
                f32::MIN_POSITIVE
            };
        }
        u
    }
}

/// The pipeline key of [`DepthReliefExtension`]: the method's shader def and depth write.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct DepthReliefKey {
    /// The method ([`method_shader_def`] names its shader def).
    pub method: MethodId,
    /// `DEPTHRELIEF_DEPTH_WRITE`.
    pub depth_write: bool,
    /// `DEPTHRELIEF_FLAT_PREPASS`: the prepasses and shadow passes hold the polygon.
    pub flat_prepass: bool,
    /// `DEPTHRELIEF_DEBUG_VIEW`: a display other than [`ReliefDisplay::Shaded`]. The debug
    /// views live in a pipeline of their own, so the shaded one carries none of their code
    /// (on lavapipe their branches cost as much as the trace).
    pub debug_view: bool,
    /// `DEPTHRELIEF_BRACKET_START`: the depth maps' bracket start is compiled (only with
    /// `StartFilter::Bracket`; the single bin alone is cheaper to run).
    pub bracket_start: bool,
    /// `DEPTHRELIEF_LOD`: footprint-aware tracing ([`DepthReliefExtension::lod`]).
    pub lod: bool,
    /// `DEPTHRELIEF_CLAMP`: the layout's addressing is clamp (a pipeline constant, so the
    /// trace's addressing branches fold away).
    pub clamp: bool,
}

impl From<&DepthReliefExtension> for DepthReliefKey {
    fn from(e: &DepthReliefExtension) -> Self {
        Self {
            method: e.method.id(),
            depth_write: e.depth_write,
            flat_prepass: e.flat_prepass,
            debug_view: e.display != ReliefDisplay::Shaded,
            bracket_start: matches!(
                e.method,
                Method::DepthMap(DepthMapParams {
                    start_filter: StartFilter::Bracket,
                    ..
                })
            ),
            lod: e.lod.is_some(),
            clamp: e.layout.addressing == Addressing::Clamp,
        }
    }
}

/// The shader def that selects `method` in the material shader: `DEPTHRELIEF_` and the
/// registry name in upper case, `-` as `_` (`DEPTHRELIEF_RELIEF`, `DEPTHRELIEF_DEPTHMAP_EXACT`,
/// ..., `DEPTHRELIEF_EXACT` for the exact intersector's dense-march stand-in).
#[must_use]
pub fn method_shader_def(method: MethodId) -> String {
    format!(
        "DEPTHRELIEF_{}",
        method.name().replace('-', "_").to_ascii_uppercase()
    )
}

/// The shader defs of the prepass vertex outputs the relief's trace needs beside Bevy's own:
/// the world normal and tangent (the tangent frame), at the locations of Bevy's
/// `prepass_io::VertexOutput`. Not `PREPASS_FRAGMENT`: a depth-only pass has no target, and
/// Bevy's `prepass_io::FragmentOutput` would have no member.
const PREPASS_TRACE_DEFS: [&str; 3] = [
    "NORMAL_PREPASS_OR_DEFERRED_PREPASS",
    "VERTEX_NORMALS",
    "VERTEX_TANGENTS",
];

/// Makes a prepass pipeline (Bevy's depth or normal prepass, or a shadow pass) trace the
/// relief: the vertex stage passes the normal and the tangent, and a depth-only pass gets the
/// material's fragment shader, which writes the hit's depth. A deferred prepass is left as Bevy
/// builds it (it has both, and the fragment shader writes the G-buffer at the hit).
fn specialize_prepass(
    descriptor: &mut RenderPipelineDescriptor,
    layout: &MeshVertexBufferLayoutRef,
) -> Result<(), SpecializedMeshPipelineError> {
    let defs = &descriptor.vertex.shader_defs;
    if !defs.contains(&ShaderDefVal::from("PREPASS_PIPELINE"))
        || defs.contains(&ShaderDefVal::from("DEFERRED_PREPASS"))
    {
        // Not a prepass, or Bevy's deferred prepass, which passes the normal and the tangent
        // and runs the material's fragment shader already.
        return Ok(());
    }
    let missing: Vec<ShaderDefVal> = PREPASS_TRACE_DEFS
        .iter()
        .map(|d| ShaderDefVal::from(*d))
        .filter(|d| !descriptor.vertex.shader_defs.contains(d))
        .collect();
    descriptor
        .vertex
        .shader_defs
        .extend(missing.iter().cloned());
    // The vertex buffer again, with the normal and the tangent (each at Bevy's location).
    let by_location = [
        Mesh::ATTRIBUTE_POSITION,
        Mesh::ATTRIBUTE_UV_0,
        Mesh::ATTRIBUTE_UV_1,
        Mesh::ATTRIBUTE_NORMAL,
        Mesh::ATTRIBUTE_TANGENT,
        Mesh::ATTRIBUTE_JOINT_INDEX,
        Mesh::ATTRIBUTE_JOINT_WEIGHT,
        Mesh::ATTRIBUTE_COLOR,
    ];
    let mut locations: Vec<u32> = descriptor
        .vertex
        .buffers
        .first()
        .map(|b| b.attributes.iter().map(|a| a.shader_location).collect())
        .unwrap_or_default();
    for l in [3, 4] {
        if !locations.contains(&l) {
            locations.push(l);
        }
    }
    locations.sort_unstable();
    let attributes: Vec<_> = locations
        .iter()
        .filter_map(|&l| {
            by_location
                .get(l as usize)
                .map(|a| a.clone().at_shader_location(l))
        })
        .collect();
    if attributes.len() == locations.len() {
        descriptor.vertex.buffers = vec![layout.0.get_layout(&attributes)?];
    } else {
        // A vertex input Bevy's prepass gained that this table does not know: keep Bevy's
        // buffer (the relief then needs a normal prepass for its tangents).
        return Ok(());
    }
    match descriptor.fragment.as_mut() {
        Some(fragment) => fragment.shader_defs.extend(missing),
        None => {
            descriptor.fragment = Some(FragmentState {
                shader: MATERIAL_SHADER,
                shader_defs: descriptor.vertex.shader_defs.clone(),
                ..Default::default()
            });
        }
    }
    Ok(())
}

impl MaterialExtension for DepthReliefExtension {
    fn fragment_shader() -> ShaderRef {
        ShaderRef::Handle(MATERIAL_SHADER)
    }

    /// The same shader: its `PREPASS_PIPELINE` half writes the hit's depth (and normal), so the
    /// depth prepass and the shadow maps hold the relief.
    fn prepass_fragment_shader() -> ShaderRef {
        ShaderRef::Handle(MATERIAL_SHADER)
    }

    /// The same shader again: in Bevy's deferred prepass it writes the G-buffer at the hit.
    fn deferred_fragment_shader() -> ShaderRef {
        ShaderRef::Handle(MATERIAL_SHADER)
    }

    fn specialize(
        _pipeline: &MaterialExtensionPipeline,
        descriptor: &mut RenderPipelineDescriptor,
        layout: &MeshVertexBufferLayoutRef,
        key: MaterialExtensionKey<Self>,
    ) -> Result<(), SpecializedMeshPipelineError> {
        // The tangent frame needs the mesh's tangents: say so instead of failing in naga.
        layout
            .0
            .get_layout(&[Mesh::ATTRIBUTE_TANGENT.at_shader_location(4)])?;
        if !key.bind_group_data.flat_prepass {
            specialize_prepass(descriptor, layout)?;
        }
        if let Some(fragment) = descriptor.fragment.as_mut() {
            let k = key.bind_group_data;
            let has = |def: &str| fragment.shader_defs.contains(&ShaderDefVal::from(def));
            let prepass = has("PREPASS_PIPELINE");
            // Bevy's deferred prepass is the surface's only pass: it traces whatever this says.
            let deferred = has("DEFERRED_PREPASS");
            // With a depth prepass on the view, the main pass is tested against the prepass's
            // hit depths: it writes the same depth, or a polygon in front of another mesh's
            // surface would pass where its hit lies behind it. A flat prepass holds the
            // polygon's depth: the main pass then keeps it too.
            let main_after_prepass =
                key.mesh_key.contains(MeshPipelineKey::DEPTH_PREPASS) && !prepass;
            let write = if main_after_prepass {
                !k.flat_prepass
            } else {
                k.depth_write
            };
            // The key's shader defs, one table. The method's, the footprint's and the
            // addressing's go to every pass (each view traces at its own pixels' footprint:
            // the depth prepass at the main pass's, a shadow pass at its shadow map's).
            let defs = [
                (true, method_shader_def(k.method)),
                (k.lod, "DEPTHRELIEF_LOD".into()),
                (k.clamp, "DEPTHRELIEF_CLAMP".into()),
                (
                    k.flat_prepass && prepass && !deferred,
                    "DEPTHRELIEF_FLAT_PREPASS".into(),
                ),
                (write, "DEPTHRELIEF_DEPTH_WRITE".into()),
                (k.debug_view, "DEPTHRELIEF_DEBUG_VIEW".into()),
                (k.bracket_start, "DEPTHRELIEF_BRACKET_START".into()),
            ];
            fragment.shader_defs.extend(
                defs.into_iter()
                    .filter(|(on, _)| *on)
                    .map(|(_, def)| ShaderDefVal::from(def)),
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bevy::render::render_resource::ShaderSize;

    /// The fields of the struct `name` in `wgsl`, in order, with each member of a
    /// `MethodUniforms` type spelled out as that struct's own fields (`method.wgsl`).
    fn wgsl_fields(wgsl: &str, name: &str) -> Vec<String> {
        let body = wgsl
            .split(&format!("struct {name} {{"))
            .nth(1)
            .and_then(|s| s.split('}').next())
            .unwrap_or_else(|| panic!("no WGSL struct {name}"));
        let mut out = Vec::new();
        for line in body.lines().map(str::trim) {
            if line.starts_with("//") || line.is_empty() {
                continue;
            }
            let Some((field, ty)) = line.split_once(':') else {
                continue;
            };
            if ty.trim().trim_end_matches(',') == "MethodUniforms" {
                out.extend(wgsl_fields(
                    depthrelief_shaders::wgsl::METHOD_WGSL,
                    "MethodUniforms",
                ));
            } else {
                out.push(field.trim().to_owned());
            }
        }
        out
    }

    /// The uniform and its WGSL twin: the same fields in the same order, 96 bytes, the first 16
    /// those of `MethodUniforms`.
    #[test]
    fn the_uniform_matches_its_wgsl_twin() {
        assert_eq!(std::mem::size_of::<DepthReliefUniform>(), 96);
        assert_eq!(DepthReliefUniform::SHADER_SIZE.get(), 96);
        assert_eq!(
            std::mem::size_of::<MethodUniforms>() + 32,
            std::mem::size_of::<DepthReliefUniform>()
        );
        let wgsl = wgsl_fields(crate::shaders::MATERIAL_WGSL, "DepthReliefUniform");
        let rust = include_str!("material.rs");
        let rust_body = rust
            .split("pub struct DepthReliefUniform {")
            .nth(1)
            .and_then(|s| s.split("\n}").next())
            .expect("the Rust struct");
        let rust_fields: Vec<String> = rust_body
            .lines()
            .filter_map(|l| l.trim().strip_prefix("pub "))
            .filter_map(|l| l.split(':').next())
            .map(str::to_owned)
            .collect();
        assert_eq!(wgsl, rust_fields);
        // The same bytes as the method block at the front.
        let e = DepthReliefExtension::new(
            MethodId::DepthMap.default_method(),
            0.1,
            &crate::ReliefTextures::default(),
        );
        let u = DepthReliefUniform::from(&e);
        let m = MethodUniforms::new(&e.method, 0.1);
        assert_eq!(&bytemuck::bytes_of(&u)[..64], bytemuck::bytes_of(&m));
    }

    #[test]
    fn the_key_follows_the_method() {
        let layout = ReliefLayout::default();
        let mut e = DepthReliefExtension::new(
            Method::Relief(depthrelief_bake::methods::ReliefParams::default()),
            0.1,
            &crate::ReliefTextures::default(),
        );
        e.layout = layout;
        assert_eq!(
            method_shader_def(DepthReliefKey::from(&e).method),
            "DEPTHRELIEF_RELIEF"
        );
        e.method = Method::DepthMap(DepthMapParams {
            start_filter: StartFilter::Bracket,
            ..DepthMapParams::default()
        });
        let key = DepthReliefKey::from(&e);
        assert_eq!(method_shader_def(key.method), "DEPTHRELIEF_DEPTHMAP");
        assert!(key.bracket_start);
        let u = DepthReliefUniform::from(&e);
        assert_eq!((u.linear_steps, u.binary_steps, u.start_filter), (32, 6, 1));
        assert!(!key.lod);
        e.lod = Some(LodParams {
            bias: -0.5,
            fade_start: 2.0,
            fade_width: 0.0,
        });
        assert!(DepthReliefKey::from(&e).lod);
        let u = DepthReliefUniform::from(&e);
        assert_eq!((u.lod_bias, u.lod_fade_start), (-0.5, 2.0));
        // A zero width fades at once instead of dividing by zero.
        assert!(u.lod_fade_width > 0.0);
        // Every method's shader def is one the shader tests (relief is its `#else`).
        for id in MethodId::ALL.into_iter().filter(|m| *m != MethodId::Relief) {
            let def = method_shader_def(id);
            assert!(
                crate::shaders::material_wgsl().contains(&format!("ifdef {def}\n")),
                "{def}"
            );
        }
        for def in [
            "DEPTHRELIEF_DEPTH_WRITE",
            "DEPTHRELIEF_BRACKET_START",
            "DEPTHRELIEF_FLAT_PREPASS",
            "DEPTHRELIEF_DEBUG_VIEW",
            "DEPTHRELIEF_LOD",
            "DEPTHRELIEF_CLAMP",
        ] {
            assert!(
                // `#ifdef` or `#ifndef`.
                crate::shaders::MATERIAL_WGSL.contains(&format!("def {def}")),
                "{def}"
            );
        }
    }
}
