//! Parallax occlusion mapping the way the Rust ecosystem ships it (Bevy's
//! `parallaxed_uv` with `ParallaxMappingMethod::Occlusion`): the layer count is lerped from
//! `max_layers` at grazing to 1 looking straight down, the ray steps layer by layer from the
//! reference plane until the sampled depth is no longer deeper than the layer, then one linear
//! interpolation between the last two layers (which re-fetches the previous layer, as Bevy does).
//! WGSL twin: `shaders/pom.wgsl`, `trace_pom`.
//!
//! Two deliberate differences from Bevy, both documented in the README: the returned depth is
//! the depth *on the ray* at the interpolated uv (Bevy returns the last layer's depth with the
//! interpolated uv), and a zero denominator in the interpolation gives weight 0 instead of NaN.

use super::common::{Fetcher, Trace};
use super::MethodError;
use crate::height::HeightField;
use crate::lod::{Surface, LOD_MIN_STEPS};
use crate::ray::ViewRay;

/// Parameters of parallax occlusion mapping.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PomParams {
    /// Layers at grazing incidence (Bevy's `max_parallax_layer_count`, default 16).
    pub max_layers: f32,
}

impl Default for PomParams {
    /// Bevy's default, 16 layers.
    fn default() -> Self {
        Self { max_layers: 16.0 }
    }
}

impl PomParams {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`MethodError::Invalid`] unless `1 <= max_layers <= 4096`.
    pub fn validate(&self) -> Result<(), MethodError> {
        if !(self.max_layers >= 1.0 && self.max_layers <= 4096.0) {
            return Err(MethodError::Invalid(format!(
                "pom layers {} (1..=4096)",
                self.max_layers
            )));
        }
        Ok(())
    }
}

/// POM of one ray, for a relief `depth_scale` deep (needed for the view steepness `|V.z|`).
#[must_use]
pub fn trace_pom(field: &HeightField, ray: &ViewRay, depth_scale: f32, params: PomParams) -> Trace {
    trace_pom_at(Surface::base(field), ray, depth_scale, params)
}

/// The layers at grazing of POM at `level`: `max_layers / 2^level`, at least
/// `min(max_layers, LOD_MIN_STEPS)` ([`crate::lod::lod_steps`] for a real count). WGSL twin:
/// `pom_lod_layers`.
#[inline]
#[must_use]
pub fn pom_lod_layers(max_layers: f32, level: f32) -> f32 {
    if level <= 0.0 {
        return max_layers;
    }
    (max_layers * (-level).exp2()).max(max_layers.min(LOD_MIN_STEPS as f32))
}

/// [`trace_pom`] on `surface` (a level of detail, [`crate::lod`]), its layers scaled to the
/// level ([`pom_lod_layers`]). WGSL twin: `trace_pom_at`.
#[must_use]
pub fn trace_pom_at(
    surface: Surface<'_>,
    ray: &ViewRay,
    depth_scale: f32,
    params: PomParams,
) -> Trace {
    let mut f = Fetcher::on(surface, ray);
    let view_steepness = ray.tangent_dir(depth_scale).z.abs();
    let max_layers = pom_lod_layers(params.max_layers, surface.level());
    let layer_count = max_layers + (1.0 - max_layers) * view_steepness;
    let layer_depth = 1.0 / layer_count;
    let mut current_layer_depth = 0.0f32;
    let mut texture_depth = f.fetch_height(0.0);
    let mut i = 0i32;
    while texture_depth > current_layer_depth && i <= layer_count as i32 {
        current_layer_depth += layer_depth;
        texture_depth = f.fetch_height(current_layer_depth);
        i += 1;
    }
    let previous_layer_depth = current_layer_depth - layer_depth;
    let next_depth = texture_depth - current_layer_depth;
    let previous_depth = f.fetch_height(previous_layer_depth) - previous_layer_depth;
    let denom = next_depth - previous_depth;
    let weight = if denom != 0.0 {
        next_depth / denom
    } else {
        0.0
    };
    let hit_d = current_layer_depth + (previous_layer_depth - current_layer_depth) * weight;
    Trace {
        hit_d: hit_d.clamp(0.0, 1.0),
        height_fetches: f.height_fetches,
        depthmap_fetches: 0,
    }
}
