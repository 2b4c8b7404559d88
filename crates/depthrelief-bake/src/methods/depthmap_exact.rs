//! `depthmap-exact` (`docs/method.md` §9): the depth-map idea made exact. A fetch of the
//! [`SafeStarts`] (one per ray, the direction *cell* and entry *block* of the ray) gives a depth
//! every ray of that cell and block reaches in free space; from there the min-pyramid walk of
//! `maxmip` with its exact leaf solve finds the first hit, the exact intersector's to `f32`
//! rounding. WGSL twin: `shaders/depthmap_exact.wgsl`, `trace_depthmap_exact`.
//!
//! Two choices make the walk cheap from a start close in front of the hit (measured on the
//! default scene and the rocks, the closing figures in `docs/method.md` §9):
//! - **Start level** ([`exact_start_level`]): four levels below `maxmip`'s footprint level, so a
//!   ray that starts near the surface does not begin with blocks that surely hold it.
//! - **Climbing** ([`Climb::Roomy`]): one level up from a block left with room to spare,
//!   otherwise the same level, instead of the coarsest newly entered one.
//!
//! Counted: `height_fetches` the leaf cells read, `depthmap_fetches` the safe start and the
//! pyramid blocks.

use super::common::Trace;
use super::maxmip::{check_max_iterations, maxmip_start_level, walk_pyramid, Climb};
use super::MethodError;
use crate::baked::{MinPyramid, SafeStarts};
use crate::height::HeightField;
use crate::ray::ViewRay;

/// Levels below `maxmip`'s footprint level at which the walk starts.
pub const START_LEVEL_DROP: u32 = 4;

/// Parameters of `depthmap-exact`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct DepthMapExactParams {
    /// The most walk iterations (fetches after the start) per ray; when reached, the trace stops
    /// where it is, in front of the true hit.
    pub max_iterations: u32,
}

impl Default for DepthMapExactParams {
    /// 4096 iterations, as `maxmip` (no ray of the acceptance and stability views reaches it).
    fn default() -> Self {
        Self {
            max_iterations: 4096,
        }
    }
}

impl DepthMapExactParams {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`MethodError::Invalid`] for 0 or more than 65536 iterations.
    pub fn validate(&self) -> Result<(), MethodError> {
        check_max_iterations("depthmap-exact", self.max_iterations)
    }
}

/// The level the walk starts at: [`maxmip_start_level`] less [`START_LEVEL_DROP`], at least 0.
/// WGSL twin: `exact_start_level`.
#[inline]
#[must_use]
pub fn exact_start_level(sx: f32, sy: f32, top: u32) -> u32 {
    maxmip_start_level(sx, sy, top).saturating_sub(START_LEVEL_DROP)
}

/// `depthmap-exact` for one ray.
#[must_use]
pub fn trace_depthmap_exact(
    field: &HeightField,
    pyramid: &MinPyramid,
    starts: &SafeStarts,
    ray: &ViewRay,
    depth_scale: f32,
    params: DepthMapExactParams,
) -> Trace {
    let v = ray.tangent_dir(depth_scale);
    let d_start = starts.fetch(ray.entry, v);
    let sx = ray.slope.x * field.width() as f32;
    let sy = ray.slope.y * field.height() as f32;
    let level = exact_start_level(sx, sy, pyramid.top());
    let mut t = walk_pyramid(
        field,
        pyramid,
        ray,
        0.0,
        (d_start, 1.0),
        level,
        Climb::Roomy,
        params.max_iterations,
    );
    t.depthmap_fetches += 1;
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bake::BitDepth;
    use crate::builtin::Builtin;
    use crate::directions::Directions;
    use crate::height::Addressing;
    use crate::methods::maxmip::{trace_maxmip, MaxMipParams};
    use crate::metrics::pixel_error;
    use glam::{Vec2, Vec3};

    #[test]
    fn exact_and_cheaper_than_maxmip() {
        for b in [
            Builtin::Pyramids,
            Builtin::ThinWalls,
            Builtin::Spikes,
            Builtin::Terraces,
        ] {
            for addressing in [Addressing::Wrap, Addressing::Clamp] {
                let f = b.build(64).with_addressing(addressing);
                let pyramid = MinPyramid::build(&f);
                let starts =
                    SafeStarts::build(&f, 0.1, Directions::new(32, 16), 16, BitDepth::Eight)
                        .expect("bake");
                for theta in [0.0f32, 30.0, 60.0, 80.0, 88.0] {
                    let (t, p) = (theta.to_radians(), 0.5f32);
                    let v = Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), -t.cos());
                    let (mut wrong, mut ours, mut theirs) = (0u32, 0u64, 0u64);
                    for j in 0..40 {
                        for i in 0..40 {
                            let entry =
                                Vec2::new((i as f32 + 0.37) / 40.0, (j as f32 + 0.71) / 40.0);
                            let ray = ViewRay::from_tangent(entry, v, 0.1);
                            let tr = trace_depthmap_exact(
                                &f,
                                &pyramid,
                                &starts,
                                &ray,
                                0.1,
                                DepthMapExactParams::default(),
                            );
                            wrong += u32::from(pixel_error(&f, &ray, tr.hit_d).wrong_surface());
                            ours += u64::from(tr.height_fetches + tr.depthmap_fetches);
                            let m = trace_maxmip(&f, &pyramid, &ray, MaxMipParams::default());
                            theirs += u64::from(m.height_fetches + m.depthmap_fetches);
                        }
                    }
                    assert!(wrong <= 1, "{b:?} {addressing:?} θ {theta}: {wrong} wrong");
                    if (30.0..=60.0).contains(&theta) {
                        assert!(ours < theirs, "{b:?} θ {theta}: {ours} vs maxmip {theirs}");
                    }
                }
            }
        }
    }

    /// Inputs unlike the built-in scenes: a non-square field, both addressings, another depth
    /// scale, another grid of cells, 16 bits, entries outside `[0, 1)`, any direction.
    #[test]
    fn exact_on_unseen_inputs() {
        let field = HeightField::from_fn(48, 80, |u, v| {
            let w = (u * 37.0).sin() * (v * 23.0).cos() + (u * v * 91.0).sin();
            (0.5 + 0.25 * w).clamp(0.0, 1.0)
        });
        for addressing in [Addressing::Wrap, Addressing::Clamp] {
            let f = field.clone().with_addressing(addressing);
            let pyramid = MinPyramid::build(&f);
            for (depth_scale, dirs, res, bits) in [
                (0.25, Directions::new(8, 4), 8, BitDepth::Sixteen),
                (0.04, Directions::new(24, 12), 20, BitDepth::Eight),
            ] {
                let starts = SafeStarts::build(&f, depth_scale, dirs, res, bits).expect("bake");
                let (mut wrong, mut n) = (0u32, 0u32);
                for i in 0..3000u32 {
                    let t = (i as f32 * 0.618_034).fract() * 1.55;
                    let p = (i as f32 * 0.754_877).fract() * std::f32::consts::TAU;
                    let v = Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), -t.cos());
                    let entry = Vec2::new(
                        (i as f32 * 0.569_84).fract() * 3.0 - 1.0,
                        (i as f32 * 0.362_11).fract() * 3.0 - 1.0,
                    );
                    let ray = ViewRay::from_tangent(entry, v, depth_scale);
                    let tr = trace_depthmap_exact(
                        &f,
                        &pyramid,
                        &starts,
                        &ray,
                        depth_scale,
                        DepthMapExactParams::default(),
                    );
                    wrong += u32::from(pixel_error(&f, &ray, tr.hit_d).wrong_surface());
                    n += 1;
                }
                assert!(
                    f64::from(wrong) <= 0.001 * f64::from(n),
                    "{addressing:?} scale {depth_scale}: {wrong} of {n} wrong"
                );
            }
        }
    }
}
