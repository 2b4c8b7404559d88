//! # depthrelief
//!
//! Relief mapping accelerated by precomputed depth maps (T. Suzuki, "An Accelerated Relief
//! Mapping Using Depth Maps"): the CPU half ([`bake`]: height fields, the exact ground truth,
//! the CPU reference of every method, the bake) and the wgpu half ([`render`]: uploads,
//! pipelines keyed by method, the WGSL, headless rendering). See the README.
#![forbid(unsafe_code)]

pub use depthrelief_bake as bake;
pub use depthrelief_render as render;
