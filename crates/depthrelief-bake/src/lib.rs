//! # depthrelief-bake
//!
//! The CPU half of depthrelief: height fields ([`height`]), the exact ground-truth intersector
//! ([`exact`]), the CPU reference of every relief method with exact fetch counts ([`methods`]),
//! the depth-map bake of T. Suzuki, "An Accelerated Relief Mapping Using Depth Maps"
//! ([`bake`], [`directions`]), its file format ([`format`](mod@format)), the per-pixel ray record
//! ([`record`]), the error metrics against ground truth ([`metrics`]), and the relief's own
//! shadows ([`shadow`]) and ambient occlusion ([`ao`]) from the same depth maps (paper 4),
//! bakes sized to the scene ([`auto`]), and the Utah teapot mesh ([`teapot`]), the same for
//! every renderer; for curved surfaces, the displaced-surface ground truth ([`curved`]) and the
//! per-vertex curvature of a mesh ([`curvature`]).
//!
//! ## Conventions (see `docs/method.md`)
//!
//! - A height field stores **depth** `H(u, v)` in `[0, 1]`: 0 is the reference plane (the
//!   polygon), 1 the bottom of the relief. `d < H` is free space, `d >= H` is solid.
//! - Texel centres sit at `((i + 0.5) / W, (j + 0.5) / H)`; row 0 is the first row of the image
//!   file; `v` grows downward. Sampling is bilinear, wrap by default, exactly as a GPU linear
//!   sampler computes it.
//! - A view ray is `p(d) = (u0 + a d, v0 + b d, d)` with slope `(a, b) = depth_scale * (x, y) / -z`
//!   for the tangent-space view vector `(x, y, z)`, `z < 0`.
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod ao;
pub mod atomic;
pub mod auto;
pub mod bake;
pub mod baked;
pub mod builtin;
pub mod curvature;
pub mod curved;
pub mod directions;
pub mod exact;
pub mod format;
pub mod heatmap;
pub mod height;
pub mod horizon;
pub mod load;
pub mod lod;
pub mod methods;
pub mod metrics;
pub mod ray;
pub mod record;
pub mod scene;
pub mod shade;
pub mod shadow;
pub mod teapot;

pub use bake::{Bake, BakeError, BitDepth, DepthMapSet};
pub use directions::Directions;
pub use height::{Addressing, HeightError, HeightField};
pub use ray::ViewRay;

/// The `glam` this crate is built with: its `Vec2`, `Vec3` and `DVec3` appear in public
/// signatures ([`ViewRay::from_tangent`], [`scene::Camera`], ...), so a program can use them
/// without depending on `glam` itself and guessing the version.
///
/// ```
/// use depthrelief_bake::glam::{Vec2, Vec3};
/// use depthrelief_bake::methods::{Method, ReliefParams, Tracer};
/// use depthrelief_bake::{builtin::Builtin, ViewRay};
///
/// let field = Builtin::Pyramids.build(64);
/// let tracer = Tracer::new(&field, 0.1, Method::Relief(ReliefParams::default()), None)?;
/// let ray = ViewRay::from_tangent(Vec2::new(0.25, 0.5), Vec3::new(0.3, 0.2, -1.0), 0.1);
/// let hit = tracer.trace(&ray);
/// assert!((0.0..=1.0).contains(&hit.hit_d));
/// # Ok::<(), depthrelief_bake::methods::MethodError>(())
/// ```
pub use glam;
/// The `image` this crate is built with: [`heatmap`] returns its `RgbImage`.
pub use image;
