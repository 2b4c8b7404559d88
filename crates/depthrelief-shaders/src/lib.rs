//! # depthrelief-shaders
//!
//! The GPU contract of depthrelief, with no wgpu dependency, so every renderer shares it (the
//! wgpu renderer `depthrelief-render` and the Bevy plugin `depthrelief-bevy` both do):
//!
//! - [`wgsl`]: the WGSL of every method (`shaders/*.wgsl`, each the twin of a CPU module of
//!   `depthrelief_bake::methods`, function for function), the engine library
//!   ([`library_wgsl`]) and the renderer's pipeline shader ([`pipeline_wgsl`]) with its method
//!   dispatch, every method's entry points, generated from the method registry
//!   ([`method_dispatch_wgsl`]).
//! - [`MethodUniforms`]: the one `#[repr(C)]` block of every method's parameters, WGSL twin
//!   `MethodUniforms` in `shaders/method.wgsl`, and the one mapping from a
//!   [`Method`](depthrelief_bake::methods::Method) to it.
//! - [`ReliefUniforms`]: the renderer's uniform around it (camera, light, shadows, AO, display).
//!
//! ## Calling a method from your own shader
//!
//! Prepend [`library_wgsl`] to your WGSL. Each method is one function of its textures, the view
//! ray and a [`MethodUniforms`] (the registry's `GpuEntry::entry`: `method_relief`,
//! `method_pom`, `method_depthmap`, `method_depthmap_exact`, `method_maxmip`, `method_cone`,
//! `method_relaxed_cone`, `method_exact`):
//!
//! ```wgsl
//! @group(0) @binding(0) var<uniform> relief: MethodUniforms;
//! @group(0) @binding(1) var height: texture_2d<f32>;            // depth: 0 = polygon, 1 = bottom
//! @group(0) @binding(2) var depth_maps: texture_2d_array<u32>;  // the bake's depth maps
//! @group(0) @binding(3) var gather_sampler: sampler;            // repeat, nearest
//!
//! fn relief_uv(uv: vec2<f32>, v_tangent: vec3<f32>) -> vec2<f32> {
//!     // v_tangent: unit view vector in tangent space (x along +u, y along +v, z < 0 looking in)
//!     let ray = view_ray_from_tangent(uv, v_tangent, relief.depth_scale);
//!     let t = method_depthmap(height, gather_sampler, depth_maps, ray, relief);
//!     return ray.entry + ray.slope * t.hit_d;   // shade here; t.height_fetches: the cost
//! }
//! ```
//!
//! and on the Rust side fill the uniform from the method and its baked data:
//!
//! ```
//! use depthrelief_bake::builtin::Builtin;
//! use depthrelief_bake::methods::{DataSettings, MethodData, MethodId};
//! use depthrelief_bake::{Addressing, Bake};
//! use depthrelief_shaders::MethodUniforms;
//!
//! let field = Builtin::Pyramids.build(32);
//! let method = MethodId::DepthMap.default_method();
//! let settings = DataSettings::new(0.1).with_bake(Bake::new(0.1).directions(8, 4).resolution(8).oversample(32));
//! let data = MethodData::build(&method, &field, &settings)?;
//! let uniform = MethodUniforms::for_data(&method, &data, Addressing::Wrap);
//! let bytes: &[u8] = bytemuck::bytes_of(&uniform); // 64 bytes for your uniform buffer
//! assert_eq!((bytes.len(), uniform.dirs_azimuth, uniform.linear_steps), (64, 8, 32));
//! # Ok::<(), depthrelief_bake::methods::MethodError>(())
//! ```
//!
//! The height texture is an `R32Float`, `R16Float` or `R8Unorm` texture of **depth**, every
//! bilinear read of it one `textureGather` through `gather_sampler` (repeat addressing; the
//! functions wrap or clamp by `addressing` themselves). The functions bind nothing and use no
//! derivatives.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod atlas;
pub mod uniforms;
pub mod wgsl;

pub use atlas::MipAtlas;
pub use uniforms::{AoMode, Display, MethodUniforms, ReliefUniforms, ShadowMode};
pub use wgsl::{
    entry_call, fragment_entry, heatmap_table_wgsl, library_wgsl, light_fragment_entry, lod_entry,
    lod_entry_call, method_dispatch_wgsl, pipeline_wgsl, run_function,
    shader_def_dispatch_lod_wgsl, shader_def_dispatch_wgsl, shader_def_traces_levels_wgsl,
    Bindings, LIBRARY_FILES,
};

/// The `bytemuck` the uniforms are `Pod` of.
pub use bytemuck;
/// The CPU half, whose [`Method`](depthrelief_bake::methods::Method) and baked data the
/// uniforms are filled from.
pub use depthrelief_bake as bake;
