//! What is baked: every piece of precomputed data a method reads, one module each, in one place.
//!
//! | data | module | built by | read by |
//! | --- | --- | --- | --- |
//! | depth maps (the paper) | [`crate::bake`] ([`DepthMapSet`]) | [`Bake`] | `depthmap`, shadows, AO |
//! | min pyramid of the cells | [`pyramid`] ([`MinPyramid`]) | [`MinPyramid::build`] | `maxmip`, `depthmap-exact`; the cone generators |
//! | cone maps (conservative, relaxed) | [`cone_map`] ([`ConeMap`]) | [`ConeMap::build`] | `cone`, `relaxed-cone` |
//! | safe starts per direction cell | [`safe_start`] ([`SafeStarts`]) | [`SafeStarts::build`] | `depthmap-exact` |
//! | mean mip chain | [`mips`] ([`MeanMips`]) | [`MeanMips::build`] | every method's footprint-aware trace ([`crate::lod`]) |
//!
//! All are deterministic (byte-identical whatever the thread count), record the hash of the
//! height field they were built from, and are refused by a [`crate::methods::Tracer`] given
//! another field. The depth maps are saved as DRDM files ([`crate::format`]), the others as DRBK
//! files ([`mod@file`]): the same design, a payload kind and version of its own per piece of data.
//!
//! ## The cell grid they share
//!
//! The relief between texel centres is bilinear: **cell** `(i, j)` is the patch whose corners
//! are texels `i, i + 1` and `j, j + 1` (texel space `x = u W − 0.5`). A patch's extremes lie at
//! its corners, so a cell's shallowest point is its shallowest corner. With wrap addressing there
//! are `W × H` cells per period, cell `c` spanning `[c, c + 1]`. With clamp there are
//! `(W + 1) × (H + 1)`: cell 0 is the half-line left of texel 0 (constant along that axis),
//! cell `c` spans `[c − 1, c]`, cell `W` is the half-line right of texel `W − 1`. [`CellAxis`]
//! (WGSL twin `locate_cell`, `cell_extent`, `cell_corners` in `maxmip.wgsl`) maps a texel-space
//! coordinate to its cell.

pub mod cone_map;
pub mod file;
pub mod mips;
pub mod pyramid;
pub mod safe_start;
pub mod visible;

pub use crate::bake::{Bake, DepthMapSet};
pub use cone_map::{ConeGenerator, ConeKind, ConeMap};
pub use file::BakedFileError;
pub use mips::{MeanMips, MeanNormals};
pub use pyramid::{CellAxis, MinPyramid};
pub use safe_start::SafeStarts;
pub use visible::{visible_ring_angle, VisibleMeans, VISIBLE_LEVEL_BIAS, VISIBLE_POLAR_STRETCH};

use thiserror::Error;

/// Errors of the baked data other than the depth maps.
#[derive(Debug, Error)]
pub enum BakedError {
    /// The data was built from another height field (or the same field with another addressing).
    #[error("{what} was built for a {built_w}x{built_h} height field with hash {built_hash:016x} ({built_addr}), not this {w}x{h} field with hash {hash:016x} ({addr})")]
    WrongField {
        /// What is mismatched (`"min pyramid"`, `"cone map"`).
        what: &'static str,
        /// Width it was built for.
        built_w: u32,
        /// Height it was built for.
        built_h: u32,
        /// Hash it was built for.
        built_hash: u64,
        /// Addressing it was built for.
        built_addr: &'static str,
        /// This field's width.
        w: u32,
        /// This field's height.
        h: u32,
        /// This field's hash.
        hash: u64,
        /// This field's addressing.
        addr: &'static str,
    },
}

/// Progress of a build: `(rows done, rows in all)`, called from worker threads.
pub type Progress<'a> = &'a (dyn Fn(usize, usize) + Sync);
