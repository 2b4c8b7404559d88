//! Relief mapping (Policarpo, Oliveira, Comba 2005; `docs/method.md` §2): linear search from the
//! reference plane in depth steps of `1 / linear`, then `binary` halvings. WGSL twin:
//! `shaders/relief.wgsl`, `trace_relief`.

use super::common::{binary_search, linear_search, Fetcher, Trace};
use super::MethodError;
use crate::height::HeightField;
use crate::lod::{lod_binary, lod_steps, Surface};
use crate::ray::ViewRay;

/// Parameters of relief mapping.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ReliefParams {
    /// Linear search steps over the full depth (`n_linear`), at least 1.
    pub linear: u32,
    /// Binary search halvings (`n_binary`).
    pub binary: u32,
}

impl Default for ReliefParams {
    /// 32 linear, 6 binary.
    fn default() -> Self {
        Self {
            linear: 32,
            binary: 6,
        }
    }
}

impl ReliefParams {
    /// Checks the parameters.
    ///
    /// # Errors
    /// [`MethodError::Invalid`] for zero linear steps or more than 4096 steps of either kind.
    pub fn validate(&self) -> Result<(), MethodError> {
        if self.linear == 0 || self.linear > 4096 || self.binary > 32 {
            return Err(MethodError::Invalid(format!(
                "relief linear {} (1..=4096), binary {} (0..=32)",
                self.linear, self.binary
            )));
        }
        Ok(())
    }
}

/// Relief mapping of one ray: samples at depths `k / linear`, `k = 1, 2, ...` until the first
/// solid one, then binary search between it and the sample before.
#[must_use]
pub fn trace_relief(field: &HeightField, ray: &ViewRay, params: ReliefParams) -> Trace {
    trace_relief_at(Surface::base(field), ray, params)
}

/// [`trace_relief`] on `surface` (a level of detail, [`crate::lod`]): the linear steps scaled
/// to the level ([`lod_steps`]). WGSL twin: `trace_relief_at`.
#[must_use]
pub fn trace_relief_at(surface: Surface<'_>, ray: &ViewRay, params: ReliefParams) -> Trace {
    let mut f = Fetcher::on(surface, ray);
    let step = 1.0 / lod_steps(params.linear, surface.level()) as f32;
    let (outside, inside) = linear_search(&mut f, 0.0, step);
    let hit_d = binary_search(
        &mut f,
        outside,
        inside,
        lod_binary(params.binary, surface.level()),
    );
    Trace {
        hit_d,
        height_fetches: f.height_fetches,
        depthmap_fetches: 0,
    }
}
