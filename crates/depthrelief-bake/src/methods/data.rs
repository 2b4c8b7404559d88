//! The baked data of a method, built one way for every front end: [`MethodData::build`] reads
//! the method's registry row ([`super::MethodInfo::reads`]) and builds exactly those pieces,
//! so a caller never decides which bake a method needs.

use super::{BakedData, Method, MethodError, MethodId, Precomputed, Tracer};
use crate::bake::{Bake, DepthMapSet};
use crate::baked::{
    ConeGenerator, ConeKind, ConeMap, MeanMips, MeanNormals, MinPyramid, SafeStarts, VisibleMeans,
};
use crate::height::HeightField;

/// How the baked data is made: the depth-map bake (whose directions, stored resolution and bit
/// depth the safe starts share) and the relaxed cones' generator.
#[derive(Clone, Debug)]
pub struct DataSettings {
    /// The depth-map bake, at the relief's depth scale. The safe starts take its directions,
    /// stored resolution and bit depth ([`Bake::safe_starts`]).
    pub bake: Bake,
    /// The generator of the relaxed cone map (the conservative one always uses
    /// [`ConeGenerator::Exact`], the only one that keeps it conservative).
    pub cone_generator: ConeGenerator,
}

impl DataSettings {
    /// The default bake at `depth_scale` ([`Bake::new`]: 32 × 16 directions, 512² oversampled,
    /// 32² stored, 8 bits) and the exact cone generator.
    #[must_use]
    pub fn new(depth_scale: f32) -> Self {
        Self {
            bake: Bake::new(depth_scale),
            cone_generator: ConeGenerator::Exact,
        }
    }

    /// These settings with `bake` as the depth-map bake.
    #[must_use]
    pub fn with_bake(mut self, bake: Bake) -> Self {
        self.bake = bake;
        self
    }

    /// The relief depth, uv units (the bake's).
    #[must_use]
    pub fn depth_scale(&self) -> f32 {
        self.bake.depth_scale()
    }
}

/// Every piece of baked data one or more methods read, owned; each `None` unless asked for.
///
/// ```
/// use depthrelief_bake::builtin::Builtin;
/// use depthrelief_bake::methods::{DataSettings, Method, MethodData, MethodId};
/// use depthrelief_bake::{Bake, ViewRay};
/// use depthrelief_bake::glam::{Vec2, Vec3};
///
/// let field = Builtin::Pyramids.build(32);
/// let settings = DataSettings::new(0.1).with_bake(Bake::new(0.1).directions(8, 4).resolution(8).oversample(32));
/// for id in MethodId::ALL {
///     let method = id.default_method();
///     let data = MethodData::build(&method, &field, &settings)?;
///     let tracer = data.tracer(&field, method)?;
///     let ray = ViewRay::from_tangent(Vec2::new(0.3, 0.6), Vec3::new(0.4, 0.1, -1.0), 0.1);
///     assert!((0.0..=1.0).contains(&tracer.trace(&ray).hit_d), "{id}");
/// }
/// # Ok::<(), depthrelief_bake::methods::MethodError>(())
/// ```
#[derive(Clone, Debug, Default)]
pub struct MethodData {
    /// The relief depth the data was built for (0 for data built without settings).
    pub depth_scale: f32,
    /// The depth maps.
    pub maps: Option<DepthMapSet>,
    /// The min pyramid of the cells.
    pub pyramid: Option<MinPyramid>,
    /// The safe starts.
    pub starts: Option<SafeStarts>,
    /// The conservative cone map.
    pub cones: Option<ConeMap>,
    /// The relaxed cone map.
    pub relaxed_cones: Option<ConeMap>,
    /// The mean mip chain, read by every method's footprint-aware trace
    /// ([`Tracer::trace_at_level`]); built by [`MethodData::with_mips`] or
    /// [`MethodData::with_lod`].
    pub mips: Option<MeanMips>,
    /// The mean shading normals (footprint-aware shading); built by [`MethodData::with_lod`].
    pub normals: Option<MeanNormals>,
    /// What distant pixels see per direction (the fade); built by [`MethodData::with_lod`].
    pub visible: Option<VisibleMeans>,
}

impl MethodData {
    /// The data `method` reads, built from `field` with `settings`.
    ///
    /// # Errors
    /// [`MethodError::Incompatible`] for a bake with bad parameters.
    pub fn build(
        method: &Method,
        field: &HeightField,
        settings: &DataSettings,
    ) -> Result<Self, MethodError> {
        Self::build_reads(method.info().reads, field, settings)
    }

    /// The data every method in `methods` reads (each piece once).
    ///
    /// # Errors
    /// As [`MethodData::build`].
    pub fn build_for(
        methods: impl IntoIterator<Item = MethodId>,
        field: &HeightField,
        settings: &DataSettings,
    ) -> Result<Self, MethodError> {
        let mut data = Self {
            depth_scale: settings.depth_scale(),
            ..Self::default()
        };
        for id in methods {
            data.add(id.info().reads, field, settings)?;
        }
        Ok(data)
    }

    /// The pieces `reads` names, built from `field` with `settings`.
    ///
    /// # Errors
    /// As [`MethodData::build`].
    pub fn build_reads(
        reads: BakedData,
        field: &HeightField,
        settings: &DataSettings,
    ) -> Result<Self, MethodError> {
        let mut data = Self {
            depth_scale: settings.depth_scale(),
            ..Self::default()
        };
        data.add(reads, field, settings)?;
        Ok(data)
    }

    /// Builds the pieces of `reads` this data lacks (those it has are kept).
    ///
    /// # Errors
    /// As [`MethodData::build`].
    pub fn add(
        &mut self,
        reads: BakedData,
        field: &HeightField,
        settings: &DataSettings,
    ) -> Result<(), MethodError> {
        if reads.depth_maps && self.maps.is_none() {
            self.maps = Some(settings.bake.build(field)?);
        }
        if reads.pyramid && self.pyramid.is_none() {
            self.pyramid = Some(MinPyramid::build(field));
        }
        if reads.safe_starts && self.starts.is_none() {
            self.starts = Some(settings.bake.safe_starts(field)?);
        }
        match reads.cones {
            Some(ConeKind::Conservative) if self.cones.is_none() => {
                self.cones = Some(ConeMap::build(
                    field,
                    ConeKind::Conservative,
                    ConeGenerator::Exact,
                ));
            }
            Some(ConeKind::Relaxed) if self.relaxed_cones.is_none() => {
                self.relaxed_cones = Some(ConeMap::build(
                    field,
                    ConeKind::Relaxed,
                    settings.cone_generator,
                ));
            }
            _ => {}
        }
        Ok(())
    }

    /// This data with the mean mip chain of `field` (kept if already built).
    #[must_use]
    pub fn with_mips(mut self, field: &HeightField) -> Self {
        if self.mips.is_none() {
            self.mips = Some(MeanMips::build(field));
        }
        self
    }

    /// This data with everything footprint-aware tracing and shading read
    /// ([`crate::horizon::LodData`]): the mean mip chain, the mean normals and the visible
    /// means at the data's depth scale, from level `visible_base` (kept where already built).
    #[must_use]
    pub fn with_lod(mut self, field: &HeightField, visible_base: u32) -> Self {
        self = self.with_mips(field);
        if self.normals.is_none() {
            self.normals = Some(MeanNormals::build(field, self.depth_scale));
        }
        if self.visible.is_none() {
            self.visible = Some(VisibleMeans::build(
                field,
                self.depth_scale,
                crate::horizon::VISIBLE_DIRECTIONS,
                visible_base,
            ));
        }
        self
    }

    /// The footprint-aware data ([`MethodData::with_lod`]), if built.
    #[must_use]
    pub fn lod_data(&self) -> Option<crate::horizon::LodData<'_>> {
        Some(crate::horizon::LodData {
            mips: self.mips.as_ref()?,
            normals: self.normals.as_ref()?,
            visible: self.visible.as_ref()?,
        })
    }

    /// The cone map of `kind`, if built.
    #[must_use]
    pub fn cone_map(&self, kind: ConeKind) -> Option<&ConeMap> {
        match kind {
            ConeKind::Conservative => self.cones.as_ref(),
            ConeKind::Relaxed => self.relaxed_cones.as_ref(),
        }
    }

    /// The data as a tracer of `method` reads it (its cone map the kind it reads).
    #[must_use]
    pub fn precomputed(&self, method: &Method) -> Precomputed<'_> {
        Precomputed {
            maps: self.maps.as_ref(),
            pyramid: self.pyramid.as_ref(),
            starts: self.starts.as_ref(),
            cones: method.cone_kind().and_then(|k| self.cone_map(k)),
            mips: self.mips.as_ref(),
        }
    }

    /// A tracer of `method` over `field` at the data's depth scale.
    ///
    /// # Errors
    /// As [`Tracer::with_precomputed`]: a piece `method` reads is missing, or was built for
    /// another field.
    pub fn tracer<'a>(
        &'a self,
        field: &'a HeightField,
        method: Method,
    ) -> Result<Tracer<'a>, MethodError> {
        Tracer::with_precomputed(field, self.depth_scale, method, self.precomputed(&method))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin::Builtin;

    fn small() -> DataSettings {
        DataSettings::new(0.1)
            .with_bake(Bake::new(0.1).directions(8, 4).resolution(8).oversample(32))
    }

    /// `build` makes exactly what the method reads, and a tracer refuses the method without it.
    #[test]
    fn builds_what_each_method_reads_and_no_more() {
        let field = Builtin::Pyramids.build(32);
        for id in MethodId::ALL {
            let m = id.default_method();
            let data = MethodData::build(&m, &field, &small()).unwrap();
            let r = id.info().reads;
            assert_eq!(data.maps.is_some(), r.depth_maps, "{id}");
            assert_eq!(data.pyramid.is_some(), r.pyramid, "{id}");
            assert_eq!(data.starts.is_some(), r.safe_starts, "{id}");
            assert_eq!(
                (data.cones.is_some(), data.relaxed_cones.is_some()),
                (
                    r.cones == Some(ConeKind::Conservative),
                    r.cones == Some(ConeKind::Relaxed)
                ),
                "{id}"
            );
            assert!(data.tracer(&field, m).is_ok(), "{id}");
            let empty = MethodData {
                depth_scale: 0.1,
                ..MethodData::default()
            };
            assert_eq!(empty.tracer(&field, m).is_ok(), r.is_none(), "{id}");
        }
    }

    /// Data built for one field is refused for another.
    #[test]
    fn refuses_another_field() {
        let field = Builtin::Pyramids.build(32);
        let other = Builtin::Bumps.build(32);
        let data = MethodData::build_for(MethodId::ALL, &field, &small()).unwrap();
        for id in MethodId::ALL {
            let r = id.info().reads;
            assert_eq!(
                data.tracer(&other, id.default_method()).is_err(),
                !r.is_none(),
                "{id}"
            );
        }
    }
}
