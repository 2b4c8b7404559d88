//! # depthrelief-render
//!
//! The wgpu half of depthrelief: draw relief-mapped meshes with every method of the registry
//! (`depthrelief_bake::methods::MethodId::ALL`), with exact fetch counts per pixel and the
//! per-pixel ray record; the relief's own shadows ([`ShadowMode`]) and ambient occlusion
//! ([`AoMode`], [`AoTexture`]) from the same baked data.
//!
//! - [`ReliefRenderer::material`]: a [`Material`] from a method and its baked data
//!   ([`MethodData`]); [`Material::pipeline_key`] the pipeline that draws it.
//! - [`shaders`]: the GPU contract (`depthrelief-shaders`): the WGSL, the engine library
//!   ([`shaders::library_wgsl`]) another engine can prepend to its own shader, the uniforms.
//! - [`ReliefUniforms`]: the one uniform, shared by CPU and GPU.
//! - [`Vertex`]: the vertex layout of every mesh.
//! - [`orbit_view`]: the orbit camera that frames a mesh (a glTF scene after its node
//!   transforms) whole at every view.
//!
//! [`MethodData`]: depthrelief_bake::methods::MethodData
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod context;
pub mod framing;
pub mod headless;
pub mod lod;
pub mod material;
pub mod mesh;
pub mod pipeline;
pub mod timing;
pub mod upload;
pub mod vertex;

pub use depthrelief_shaders::{AoMode, Display, MethodUniforms, ReliefUniforms, ShadowMode};
pub use framing::{orbit_view, OrbitView};
pub use lod::LodTextures;
pub use material::Material;
pub use mesh::{Mesh, MeshError};
pub use vertex::Vertex;

pub use context::{with_error_scopes, GpuContext, GpuError};
pub use headless::{set_camera, view_proj_for, HeadlessFrame, HeadlessTarget};
pub use pipeline::{
    gather_sampler_descriptor, has_curved_ray, MaterialTextures, MeshBuffers, ReliefMaterial,
    ReliefPipelineKey, ReliefRenderer, LIGHT_FORMATS,
};
pub use timing::{FrameTiming, PassTimer, TimingSource};
pub use upload::{
    check_layers, AoTexture, ConeTexture, DepthMapTexture, HeightTexture, PyramidTexture,
};

/// The `bytemuck` this crate is built with: [`Vertex`] and [`ReliefUniforms`] are its `Pod`
/// (e.g. `bytemuck::cast_slice(&mesh.vertices)` for your own vertex buffer).
pub use bytemuck;
/// The CPU half, `depthrelief-bake`, whose types ([`HeightField`](bake::HeightField),
/// [`DepthMapSet`](bake::DepthMapSet), [`Camera`](bake::scene::Camera), ...) appear in public
/// signatures of this crate.
pub use depthrelief_bake as bake;
/// The GPU contract, `depthrelief-shaders`: the WGSL, the uniforms and the method dispatch.
pub use depthrelief_shaders as shaders;
/// The `glam` this crate is built with (the same as [`bake::glam`]): [`view_proj_for`] returns
/// its `Mat4`, [`Mesh::bounds`] its `Vec3`.
///
/// ```
/// use depthrelief_render::bake::scene::{Camera, SceneKind, SceneParams};
/// use depthrelief_render::glam::{Mat4, Vec3, Vec4};
///
/// let camera = Camera::new(&SceneParams::new(SceneKind::Sphere, 64, 64));
/// let view_proj: Mat4 = depthrelief_render::view_proj_for(&camera, 0.1, 10.0);
/// let centre: Vec4 = view_proj * Vec3::ZERO.extend(1.0);
/// assert!((centre.x / centre.w).abs() < 1e-6 && (centre.y / centre.w).abs() < 1e-6);
/// ```
pub use glam;
/// The `wgpu` this crate is built with (30.0.x): its `Device`, `Queue`, `TextureFormat`,
/// `RenderPass`, ... appear in public signatures, so a program draws with exactly this version.
pub use wgpu;
