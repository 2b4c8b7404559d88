//! View rays in height-field space.

use glam::{DVec2, Vec2, Vec3};

/// A view ray in height-field space: `p(d) = (entry + slope * d, d)` for `d` in `[0, 1]`.
///
/// `entry` is where the ray crosses the reference plane (texture coordinates, not wrapped);
/// `slope = (a, b)` is the change of `u`, `v` per unit of depth (see `docs/method.md` §1). These
/// are exactly the `entry_u`, `entry_v`, `slope_u`, `slope_v` channels of the ray record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewRay {
    /// Entry point on the reference plane, texture coordinates.
    pub entry: Vec2,
    /// Change of `(u, v)` per unit of depth.
    pub slope: Vec2,
}

impl ViewRay {
    /// A ray from its entry and slope.
    #[must_use]
    pub const fn new(entry: Vec2, slope: Vec2) -> Self {
        Self { entry, slope }
    }

    /// The ray entering at `entry` along the tangent-space view vector `v` (`v.z < 0`), for a
    /// relief `depth_scale` deep in uv units: `slope = depth_scale * (v.x, v.y) / -v.z`.
    ///
    /// # Panics
    /// If `v.z >= 0` (the vector does not point into the surface).
    #[must_use]
    pub fn from_tangent(entry: Vec2, v: Vec3, depth_scale: f32) -> Self {
        Self::try_from_tangent(entry, v, depth_scale).expect("view vector must have z < 0")
    }

    /// As [`ViewRay::from_tangent`], `None` where `v.z >= 0` or `v` is not finite.
    #[must_use]
    pub fn try_from_tangent(entry: Vec2, v: Vec3, depth_scale: f32) -> Option<Self> {
        if v.z.is_nan() || v.z >= 0.0 || !v.is_finite() {
            return None;
        }
        Some(Self {
            entry,
            slope: depth_scale * Vec2::new(v.x, v.y) / -v.z,
        })
    }

    /// The unit tangent-space direction of the ray (`z < 0`) for a relief `depth_scale` deep:
    /// the inverse of [`ViewRay::from_tangent`].
    #[must_use]
    pub fn tangent_dir(&self, depth_scale: f32) -> Vec3 {
        Vec3::new(self.slope.x / depth_scale, self.slope.y / depth_scale, -1.0).normalize()
    }

    /// Texture coordinates of the ray at depth `d`.
    #[inline]
    #[must_use]
    pub fn uv_at(&self, d: f32) -> Vec2 {
        self.entry + self.slope * d
    }

    /// Texture coordinates of the ray at depth `d`, in double precision.
    #[inline]
    #[must_use]
    pub fn uv_at_f64(&self, d: f64) -> DVec2 {
        self.entry.as_dvec2() + self.slope.as_dvec2() * d
    }
}
