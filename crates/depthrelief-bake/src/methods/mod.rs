//! The CPU reference of every relief method, each counting its height fetches and depth-map
//! fetches exactly.
//!
//! Each file here has a WGSL twin in `shaders/` with the same function names, so a reader can
//! hold them side by side: [`relief`] (`relief.wgsl`), [`pom`] (`pom.wgsl`), [`depthmap`]
//! (`depthmap.wgsl`), [`depthmap_exact`] (`depthmap_exact.wgsl`), [`maxmip`] (`maxmip.wgsl`),
//! [`cone`] (`cone.wgsl`, both cone methods);
//! [`common`] holds the searches they share (`common.wgsl`).
//!
//! [`registry`] lists every method once ([`MethodId`], [`MethodInfo`]): its name, parameters,
//! baked data, counters and GPU entry. [`MethodData`] builds the baked data a method reads.
//!
//! Arithmetic is `f32`, as on the GPU. One height fetch is one bilinear sample of the height
//! field ([`HeightField::sample`]); one depth-map fetch is one nearest-texel read of a depth map
//! ([`DepthMapSet::fetch`]). A search sample at depth `d >= 1` is solid by definition (`H <= 1`)
//! and costs no fetch.

pub mod auto;
pub mod common;
pub mod cone;
pub mod depthmap;
pub mod depthmap_exact;
pub mod maxmip;
pub mod pom;
pub mod registry;
pub mod relief;

mod data;

use crate::bake::{BakeError, DepthMapSet};
use crate::baked::{BakedError, ConeKind, ConeMap, MeanMips, MinPyramid, SafeStarts};
use crate::exact;
use crate::height::HeightField;
use crate::lod::Surface;
use crate::ray::ViewRay;
use thiserror::Error;

pub use common::Trace;
pub use cone::ConeParams;
pub use data::{DataSettings, MethodData};
pub use depthmap::{DepthMapParams, StartFilter};
pub use depthmap_exact::DepthMapExactParams;
pub use maxmip::MaxMipParams;
pub use pom::PomParams;
pub use registry::{
    BakedData, Counters, GpuEntry, Ladder, MethodId, MethodInfo, MethodSettings, Param,
    UnknownMethod, REGISTRY,
};
pub use relief::ReliefParams;

/// A method and its parameters: the pipeline key of the renderer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// Relief mapping: linear then binary search (Policarpo et al. 2005).
    Relief(ReliefParams),
    /// Parallax occlusion mapping as Bevy does it.
    Pom(PomParams),
    /// The paper's method: depth-map start, then linear and binary search.
    DepthMap(DepthMapParams),
    /// Ours, beyond the paper: a safe start from the depth-map bake's direction cells
    /// ([`SafeStarts`]), then the min-pyramid walk with the exact leaf solve: exact at every
    /// view.
    DepthMapExact(DepthMapExactParams),
    /// Maximum-mipmap tracing (Tevs et al. 2008) through the min pyramid, with the exact leaf
    /// solve: exact, no per-direction data.
    MaxMip(MaxMipParams),
    /// Cone step mapping (Dummer 2006) over a conservative cone map safe under bilinear
    /// filtering, with the robust minimum step (Bán et al. 2024) unless turned off, then binary
    /// search: never past the true hit without the minimum step.
    Cone(ConeParams),
    /// Relaxed cone stepping (Policarpo & Oliveira 2007) over a relaxed cone map, then binary
    /// search.
    RelaxedCone(ConeParams),
    /// The exact ground-truth intersector ([`exact::first_hit`]); its height-fetch count is the
    /// number of cells (bilinear patches) it solved.
    Exact,
}

impl Method {
    /// Stable name: [`MethodInfo::name`] of its registry row (`relief`, `pom`, `depthmap`,
    /// `depthmap-exact`, `maxmip`, `cone`, `relaxed-cone`, `exact`).
    #[must_use]
    pub fn name(&self) -> &'static str {
        self.info().name
    }

    /// Whether the method needs a [`DepthMapSet`] ([`BakedData::depth_maps`]).
    #[must_use]
    pub fn needs_depth_maps(&self) -> bool {
        self.info().reads.depth_maps
    }

    /// Whether the method needs a [`MinPyramid`] ([`BakedData::pyramid`]).
    #[must_use]
    pub fn needs_pyramid(&self) -> bool {
        self.info().reads.pyramid
    }

    /// Whether the method needs [`SafeStarts`] ([`BakedData::safe_starts`]).
    #[must_use]
    pub fn needs_safe_starts(&self) -> bool {
        self.info().reads.safe_starts
    }

    /// Whether the method needs a [`ConeMap`] (of the kind [`Method::cone_kind`] says).
    #[must_use]
    pub fn needs_cone_map(&self) -> bool {
        self.cone_kind().is_some()
    }

    /// The kind of cone map the method reads ([`BakedData::cones`]): conservative for
    /// [`Method::Cone`], relaxed for [`Method::RelaxedCone`], `None` for the others.
    #[must_use]
    pub fn cone_kind(&self) -> Option<ConeKind> {
        self.info().reads.cones
    }
}

/// The baked data a [`Tracer`] may read, each only where its method needs it.
#[derive(Clone, Copy, Debug, Default)]
pub struct Precomputed<'a> {
    /// The depth maps ([`Method::DepthMap`]).
    pub maps: Option<&'a DepthMapSet>,
    /// The min pyramid ([`Method::MaxMip`], [`Method::DepthMapExact`]).
    pub pyramid: Option<&'a MinPyramid>,
    /// The safe starts ([`Method::DepthMapExact`]).
    pub starts: Option<&'a SafeStarts>,
    /// The cone map ([`Method::Cone`]: conservative, [`Method::RelaxedCone`]: relaxed).
    pub cones: Option<&'a ConeMap>,
    /// The mean mip chain: every method's footprint-aware trace ([`Tracer::trace_at_level`]).
    pub mips: Option<&'a MeanMips>,
}

/// Errors setting up a [`Tracer`].
#[derive(Debug, Error)]
pub enum MethodError {
    /// The method needs depth maps and none were given.
    #[error("method {0} needs a depth-map set")]
    MissingDepthMaps(&'static str),
    /// The method needs a min pyramid and none was given.
    #[error("method {0} needs a min pyramid")]
    MissingPyramid(&'static str),
    /// The method needs safe starts and none were given.
    #[error("method {0} needs safe starts")]
    MissingSafeStarts(&'static str),
    /// The method needs a cone map and none was given.
    #[error("method {0} needs a cone map")]
    MissingConeMap(&'static str),
    /// The cone map is of the other kind (conservative for `relaxed-cone` or the reverse).
    #[error("method {method} needs a {expected} cone map, not a {got} one")]
    WrongConeKind {
        /// The method.
        method: &'static str,
        /// The kind it reads.
        expected: ConeKind,
        /// The kind given.
        got: ConeKind,
    },
    /// The depth maps do not belong to this field and depth scale.
    #[error(transparent)]
    Incompatible(#[from] BakeError),
    /// Other baked data (pyramid, cone map) does not belong to this field.
    #[error(transparent)]
    IncompatibleBaked(#[from] BakedError),
    /// A footprint-aware trace above level 0 was asked and no mean mip chain was given.
    #[error("method {0} traced above level 0 needs the mean mip chain")]
    MissingMips(&'static str),
    /// A parameter is out of range.
    #[error("invalid method parameter: {0}")]
    Invalid(String),
    /// [`Method::auto`] was given a bad budget, or no setting meets it (the message says
    /// which, and the most accurate setting where none does).
    #[error("auto: {0}")]
    Auto(String),
}

/// The min pyramid and the safe starts a `depthmap-exact` walk reads (the view ray's and the
/// shadow test's), checked against `field` and `depth_scale`; `name` says who asks.
pub(crate) fn exact_walk_data<'a>(
    field: &HeightField,
    depth_scale: f32,
    data: Precomputed<'a>,
    name: &'static str,
) -> Result<(&'a MinPyramid, &'a SafeStarts), MethodError> {
    let pyramid = data.pyramid.ok_or(MethodError::MissingPyramid(name))?;
    pyramid.check_compatible(field)?;
    let starts = data.starts.ok_or(MethodError::MissingSafeStarts(name))?;
    starts.check_compatible(field, depth_scale)?;
    Ok((pyramid, starts))
}

/// A method bound to its height field, depth scale and (where needed) depth maps, checked once;
/// then [`Tracer::trace`] traces rays.
#[derive(Clone, Copy, Debug)]
pub struct Tracer<'a> {
    field: &'a HeightField,
    data: Precomputed<'a>,
    depth_scale: f32,
    method: Method,
}

impl<'a> Tracer<'a> {
    /// Binds `method` to `field` at `depth_scale`, with `maps` for [`Method::DepthMap`].
    ///
    /// # Errors
    /// Missing or incompatible depth maps, or parameters out of range (zero linear steps or
    /// layers, a non-positive depth scale).
    pub fn new(
        field: &'a HeightField,
        depth_scale: f32,
        method: Method,
        maps: Option<&'a DepthMapSet>,
    ) -> Result<Self, MethodError> {
        Self::with_precomputed(
            field,
            depth_scale,
            method,
            Precomputed {
                maps,
                ..Precomputed::default()
            },
        )
    }

    /// Binds `method` to `field` at `depth_scale` with every piece of baked data it may need.
    ///
    /// # Errors
    /// As [`Tracer::new`], a missing or incompatible pyramid for [`Method::MaxMip`], missing or
    /// incompatible pyramid or safe starts for [`Method::DepthMapExact`], and a
    /// missing, incompatible or wrong-kind cone map for [`Method::Cone`] (conservative) and
    /// [`Method::RelaxedCone`] (relaxed).
    pub fn with_precomputed(
        field: &'a HeightField,
        depth_scale: f32,
        method: Method,
        data: Precomputed<'a>,
    ) -> Result<Self, MethodError> {
        if !(depth_scale.is_finite() && depth_scale > 0.0) {
            return Err(MethodError::Invalid(format!(
                "depth scale {depth_scale} must be finite and > 0"
            )));
        }
        match method {
            Method::Relief(p) => p.validate()?,
            Method::Pom(p) => p.validate()?,
            Method::DepthMap(p) => {
                p.validate()?;
                let m = data.maps.ok_or(MethodError::MissingDepthMaps("depthmap"))?;
                m.check_compatible(field, depth_scale)?;
            }
            Method::DepthMapExact(p) => {
                p.validate()?;
                exact_walk_data(field, depth_scale, data, "depthmap-exact")?;
            }
            Method::MaxMip(p) => {
                p.validate()?;
                let m = data.pyramid.ok_or(MethodError::MissingPyramid("maxmip"))?;
                m.check_compatible(field)?;
            }
            Method::Cone(p) | Method::RelaxedCone(p) => {
                p.validate()?;
                let name = method.name();
                let cones = data.cones.ok_or(MethodError::MissingConeMap(name))?;
                let expected = method.cone_kind().unwrap_or_default();
                if cones.kind() != expected {
                    return Err(MethodError::WrongConeKind {
                        method: name,
                        expected,
                        got: cones.kind(),
                    });
                }
                cones.check_compatible(field)?;
            }
            Method::Exact => {}
        }
        if let Some(mips) = data.mips {
            mips.check_compatible(field)?;
        }
        Ok(Self {
            field,
            data,
            depth_scale,
            method,
        })
    }

    /// The method.
    #[must_use]
    pub fn method(&self) -> Method {
        self.method
    }

    /// Whether [`Tracer::trace_at_level`] traces the mean mip chain at a level (the searching
    /// methods) or level 0 at every level: the exact methods of the registry
    /// ([`MethodInfo::exact`]: `maxmip`, `depthmap-exact`, `exact`), whose bounds are level 0's
    /// and which stay exact against it. A hit is shaded with the normal of the surface it lies
    /// on.
    #[must_use]
    pub fn traces_levels(&self) -> bool {
        !self.method.info().exact
    }

    /// The height field.
    #[must_use]
    pub fn field(&self) -> &'a HeightField {
        self.field
    }

    /// The relief depth, uv units.
    #[must_use]
    pub fn depth_scale(&self) -> f32 {
        self.depth_scale
    }

    /// Traces one view ray at the level of detail `level` ([`crate::lod`]): the searches of
    /// `relief`, `pom`, `depthmap` and both cone methods on the mean mip chain at `level`, their
    /// steps scaled to it; `maxmip`, `depthmap-exact` and `exact` trace level 0 exactly at every
    /// level (their bounds are level 0's). Level 0 is [`Tracer::trace`] exactly.
    ///
    /// # Errors
    /// [`MethodError::MissingMips`] above level 0 without a mip chain ([`Precomputed::mips`]).
    pub fn trace_at_level(&self, ray: &ViewRay, level: f32) -> Result<Trace, MethodError> {
        if level <= 0.0 || level.is_nan() || !self.traces_levels() {
            return Ok(self.trace(ray));
        }
        let mips = self
            .data
            .mips
            .ok_or(MethodError::MissingMips(self.method.name()))?;
        let surface = Surface::at_level(self.field, mips, level);
        Ok(match self.method {
            Method::Relief(p) => relief::trace_relief_at(surface, ray, p),
            Method::Pom(p) => pom::trace_pom_at(surface, ray, self.depth_scale, p),
            Method::DepthMap(p) => depthmap::trace_depthmap_at(
                surface,
                self.data.maps.expect("checked in Tracer::new"),
                ray,
                self.depth_scale,
                p,
            ),
            Method::Cone(p) => cone::trace_cone_at(
                surface,
                self.data.cones.expect("checked in Tracer::new"),
                ray,
                p,
            ),
            Method::RelaxedCone(p) => cone::trace_relaxed_cone_at(
                surface,
                self.data.cones.expect("checked in Tracer::new"),
                ray,
                p,
            ),
            Method::DepthMapExact(_) | Method::MaxMip(_) | Method::Exact => self.trace(ray),
        })
    }

    /// Traces one view ray.
    #[must_use]
    pub fn trace(&self, ray: &ViewRay) -> Trace {
        match self.method {
            Method::Relief(p) => relief::trace_relief(self.field, ray, p),
            Method::Pom(p) => pom::trace_pom(self.field, ray, self.depth_scale, p),
            Method::DepthMap(p) => depthmap::trace_depthmap(
                self.field,
                self.data.maps.expect("checked in Tracer::new"),
                ray,
                self.depth_scale,
                p,
            ),
            Method::DepthMapExact(p) => depthmap_exact::trace_depthmap_exact(
                self.field,
                self.data.pyramid.expect("checked in Tracer::new"),
                self.data.starts.expect("checked in Tracer::new"),
                ray,
                self.depth_scale,
                p,
            ),
            Method::MaxMip(p) => maxmip::trace_maxmip(
                self.field,
                self.data.pyramid.expect("checked in Tracer::new"),
                ray,
                p,
            ),
            Method::Cone(p) => cone::trace_cone(
                self.field,
                self.data.cones.expect("checked in Tracer::new"),
                ray,
                p,
            ),
            Method::RelaxedCone(p) => cone::trace_relaxed_cone(
                self.field,
                self.data.cones.expect("checked in Tracer::new"),
                ray,
                p,
            ),
            Method::Exact => {
                let hit = exact::first_hit(self.field, ray);
                Trace {
                    hit_d: hit.d as f32,
                    height_fetches: hit.cells,
                    depthmap_fetches: 0,
                }
            }
        }
    }
}
