//! # depthrelief-render
//!
//! The wgpu half of depthrelief: upload a height field and its [`DepthMapSet`], and draw
//! relief-mapped meshes with relief mapping, parallax occlusion mapping or the paper's
//! depth-map method, with exact fetch counts per pixel and the per-pixel ray record; the
//! relief's own shadows ([`ShadowMode`]) and ambient occlusion ([`AoMode`], [`AoTexture`])
//! from the same depth maps.
//!
//! - [`shaders`]: the WGSL (`shaders/*.wgsl`), and [`shaders::RELIEF_LIBRARY_WGSL`], the
//!   engine-agnostic functions another engine can paste or import without our pipeline.
//! - [`ReliefUniforms`]: the one uniform, shared by CPU and GPU.
//! - [`Vertex`]: the vertex layout of every mesh.
//!
//! [`DepthMapSet`]: depthrelief_bake::DepthMapSet
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod context;
pub mod headless;
pub mod mesh;
pub mod pipeline;
pub mod shaders;
pub mod timing;
pub mod uniforms;
pub mod upload;
pub mod vertex;

pub use mesh::{Mesh, MeshError};
pub use uniforms::{AoMode, Display, ReliefUniforms, ShadowMode};
pub use vertex::Vertex;

pub use context::{with_error_scopes, GpuContext, GpuError};
pub use headless::{set_camera, view_proj_for, HeadlessFrame, HeadlessTarget};
pub use pipeline::{
    MeshBuffers, MethodKind, ReliefMaterial, ReliefPipelineKey, ReliefRenderer, LIGHT_FORMATS,
};
pub use timing::{FrameTiming, PassTimer, TimingSource};
pub use upload::{check_layers, AoTexture, DepthMapTexture, HeightTexture};
