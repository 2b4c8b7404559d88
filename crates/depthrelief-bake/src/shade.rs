//! Shading of a relief hit for headless renders: the relief surface's normal from the height
//! field, a depth-tinted grey albedo, and Lambert lighting from one directional light, all in
//! tangent space (see [`crate::scene`] for the frame). Colours are linear RGB in `[0, 1]` until
//! [`linear_to_srgb8`] encodes them.

use crate::height::HeightField;
use glam::{Vec2, Vec3};

/// Azimuth of the default light, degrees (world space, see [`light_direction`]).
pub const DEFAULT_LIGHT_AZIMUTH_DEG: f32 = 45.0;
/// Elevation of the default light above the horizontal plane `y = 0`, degrees.
pub const DEFAULT_LIGHT_ELEVATION_DEG: f32 = 50.0;
/// Ambient term added to the Lambert term.
pub const AMBIENT: f32 = 0.12;
/// Ambient term when ambient occlusion is on, so that the occlusion reads (it scales this
/// term): `AO_AMBIENT · ao + (1 − AO_AMBIENT) · direct`.
pub const AO_AMBIENT: f32 = 0.35;
/// Linear grey of the shallowest relief (depth 0).
pub const ALBEDO_TOP: f32 = 0.78;
/// How much darker the deepest relief (depth 1) is than the top, as a share of it.
pub const ALBEDO_DEPTH_DARKENING: f32 = 0.4;
/// The sRGB colour of pixels that show no surface.
pub const BACKGROUND_SRGB: [u8; 3] = [22, 24, 30];

/// The unit world direction **toward** a directional light at `azimuth_deg` around `+Y`
/// (measured from `+X` toward `+Z`, which on the plane scene is from `+u` toward `+v`) and
/// `elevation_deg` above the plane `y = 0`:
/// `(cos el cos az, sin el, cos el sin az)`.
#[must_use]
pub fn light_direction(azimuth_deg: f32, elevation_deg: f32) -> Vec3 {
    let (sa, ca) = azimuth_deg.to_radians().sin_cos();
    let (se, ce) = elevation_deg.to_radians().sin_cos();
    Vec3::new(ce * ca, se, ce * sa).normalize()
}

/// The default light: [`DEFAULT_LIGHT_AZIMUTH_DEG`], [`DEFAULT_LIGHT_ELEVATION_DEG`].
#[must_use]
pub fn default_light() -> Vec3 {
    light_direction(DEFAULT_LIGHT_AZIMUTH_DEG, DEFAULT_LIGHT_ELEVATION_DEG)
}

/// The unit tangent-space normal (`z` out of the surface) of the relief surface at `uv`.
///
/// The surface lies at height `−H(u, v) · depth_scale` (depth grows into the surface), so its
/// normal is `normalize(depth_scale · ∂H/∂u, depth_scale · ∂H/∂v, 1)`; the derivatives are
/// the exact gradient of the bilinear cell the point lies in
/// ([`HeightField::sample_with_gradient`]: the four texels of one fetch, not four more
/// samples). Tangent space is measured in uv units, like the view rays.
#[must_use]
pub fn tangent_normal(field: &HeightField, uv: Vec2, depth_scale: f32) -> Vec3 {
    let (_, dh_du, dh_dv) = field.sample_with_gradient(uv.x, uv.y);
    Vec3::new(depth_scale * dh_du, depth_scale * dh_dv, 1.0).normalize()
}

/// The albedo of relief at `depth` (linear RGB): a light grey, darker with depth so the
/// structure reads (`ALBEDO_TOP · (1 − ALBEDO_DEPTH_DARKENING · depth)`).
#[must_use]
pub fn albedo(depth: f32) -> [f32; 3] {
    let g = ALBEDO_TOP * (1.0 - ALBEDO_DEPTH_DARKENING * depth.clamp(0.0, 1.0));
    [g, g, g]
}

/// Lambert shading plus [`AMBIENT`]: `albedo · (AMBIENT + (1 − AMBIENT) · max(0, n·l) · k)`
/// with `normal_t` and `light_t` (toward the light) in tangent space. `k` fades the direct light
/// out as the light sinks to the macro surface's horizon (`k = clamp(10 · l.z, 0, 1)`, with `l`
/// normalised), so no relief is lit from below its own polygon. Linear RGB.
#[must_use]
pub fn shade(albedo: [f32; 3], normal_t: Vec3, light_t: Vec3) -> [f32; 3] {
    shade_with(albedo, normal_t, light_t, 1.0, 1.0, AMBIENT)
}

/// [`shade`] with a shadow verdict and an ambient accessibility:
/// `albedo · (ambient · ao + (1 − ambient) · max(0, n·l) · k · lit)`, `lit` 1 (lit) or 0
/// (shadowed), `ao` in `[0, 1]`, `ambient` [`AMBIENT`] or, with ambient occlusion on,
/// [`AO_AMBIENT`]. With `lit = ao = 1` and [`AMBIENT`] it is [`shade`]. Twin: `shade_with`.
#[must_use]
pub fn shade_with(
    albedo: [f32; 3],
    normal_t: Vec3,
    light_t: Vec3,
    lit: f32,
    ao: f32,
    ambient: f32,
) -> [f32; 3] {
    let l = light_t.normalize_or_zero();
    let n = normal_t.normalize_or_zero();
    let horizon = (10.0 * l.z).clamp(0.0, 1.0);
    let k = ambient * ao + (1.0 - ambient) * n.dot(l).max(0.0) * horizon * lit;
    albedo.map(|a| a * k)
}

/// [`shade`] with a prefiltered normal: `normal_t` is a mean of unit normals (shorter where
/// they disagree) and is **not** renormalised, so the Lambert term is the mean of the texels'
/// Lambert terms wherever none faces away from the light ([`crate::baked::MeanNormals`]).
/// Twin: `shade_mean_normal`.
#[must_use]
pub fn shade_mean_normal(albedo: [f32; 3], normal_t: Vec3, light_t: Vec3) -> [f32; 3] {
    let l = light_t.normalize_or_zero();
    let horizon = (10.0 * l.z).clamp(0.0, 1.0);
    let k = AMBIENT + (1.0 - AMBIENT) * normal_t.dot(l).max(0.0) * horizon;
    albedo.map(|a| a * k)
}

/// Encodes a linear value in `[0, 1]` (clamped; NaN gives 0) as an 8-bit sRGB code.
#[must_use]
pub fn linear_to_srgb8(x: f32) -> u8 {
    let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
    let s = if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    };
    (s * 255.0).round() as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_field_has_the_reference_normal() {
        let f = HeightField::from_fn(8, 8, |_, _| 0.5);
        let n = tangent_normal(&f, Vec2::new(0.3, 0.7), 0.1);
        assert!((n - Vec3::Z).length() < 1e-6);
    }

    #[test]
    fn normal_leans_toward_deeper_relief() {
        // Depth grows with u: the surface falls toward +u, its normal leans toward +u.
        let f = HeightField::from_fn(64, 64, |u, _| 0.25 + 0.5 * u);
        let n = tangent_normal(&f, Vec2::new(0.5, 0.5), 0.2);
        let want = Vec3::new(0.2 * 0.5, 0.0, 1.0).normalize();
        assert!((n - want).length() < 1e-4, "{n} vs {want}");
        // And toward +v when depth grows with v.
        let f = HeightField::from_fn(64, 64, |_, v| 0.25 + 0.5 * v);
        let n = tangent_normal(&f, Vec2::new(0.5, 0.5), 0.2);
        assert!(n.y > 0.09 && n.x.abs() < 1e-6, "{n}");
    }

    #[test]
    fn lambert_and_ambient() {
        let a = [1.0, 1.0, 1.0];
        let lit = shade(a, Vec3::Z, Vec3::Z);
        assert!((lit[0] - 1.0).abs() < 1e-6);
        let side = shade(a, Vec3::X, Vec3::Z);
        assert!((side[0] - AMBIENT).abs() < 1e-6);
        let below = shade(a, Vec3::Z, Vec3::NEG_Z);
        assert!((below[0] - AMBIENT).abs() < 1e-6);
        // The relief faces the light but the light is below the polygon: ambient only.
        let under = shade(a, Vec3::new(1.0, 0.0, 0.1), Vec3::new(1.0, 0.0, -0.01));
        assert!((under[0] - AMBIENT).abs() < 1e-6);
        assert!(albedo(1.0)[0] < albedo(0.0)[0]);
        // Shadowed: ambient only; occluded ambient scales down.
        let dark = shade_with(a, Vec3::Z, Vec3::Z, 0.0, 1.0, AMBIENT);
        assert!((dark[0] - AMBIENT).abs() < 1e-6);
        let occluded = shade_with(a, Vec3::Z, Vec3::Z, 0.0, 0.5, AO_AMBIENT);
        assert!((occluded[0] - 0.5 * AO_AMBIENT).abs() < 1e-6);
        assert_eq!(shade_with(a, Vec3::Z, Vec3::Z, 1.0, 1.0, AMBIENT), lit);
    }

    #[test]
    fn light_and_srgb() {
        let l = default_light();
        assert!((l.length() - 1.0).abs() < 1e-6);
        assert!((l.y - 50f32.to_radians().sin()).abs() < 1e-6);
        assert!(l.x > 0.0 && l.z > 0.0);
        assert_eq!(linear_to_srgb8(0.0), 0);
        assert_eq!(linear_to_srgb8(1.0), 255);
        assert_eq!(linear_to_srgb8(2.0), 255);
        assert_eq!(linear_to_srgb8(f32::NAN), 0);
        assert_eq!(linear_to_srgb8(0.5), 188);
    }
}
