//! depthrelief: re-exports.
pub use depthrelief_bake as bake;
