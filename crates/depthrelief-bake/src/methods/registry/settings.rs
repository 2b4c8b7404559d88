//! Every method's parameters at once ([`MethodSettings`]), as front ends set them.

use crate::methods::{ConeParams, DepthMapParams, MaxMipParams, Method, PomParams, ReliefParams};

/// Every method's parameters at once, as the tools' flags and the viewer's controls set them:
/// [`MethodId::with_settings`](super::MethodId::with_settings) takes from it the fields its method reads (the registry's
/// [`MethodInfo::params`](super::MethodInfo::params)), so a front end fills one of these and never matches on methods.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MethodSettings {
    /// Linear steps (relief, depthmap).
    pub linear: u32,
    /// Binary halvings (relief, depthmap, both cone kinds).
    pub binary: u32,
    /// POM's layers at grazing incidence.
    pub layers: f32,
    /// The depth-map march on relief's sample grid.
    pub grid_aligned: bool,
    /// The depth-map start filter.
    pub start_filter: crate::methods::StartFilter,
    /// The depth-map polar choice.
    pub polar_choice: crate::directions::PolarChoice,
    /// Iteration cap of the pyramid walks (maxmip, depthmap-exact).
    pub max_iterations: u32,
    /// Cone steps (both cone kinds).
    pub cone_steps: u32,
    /// Bán et al.'s minimum step (both cone kinds).
    pub min_step: bool,
}

impl Default for MethodSettings {
    /// Each field at the default of the methods that read it.
    fn default() -> Self {
        let relief = ReliefParams::default();
        let depthmap = DepthMapParams::default();
        let cone = ConeParams::default();
        Self {
            linear: relief.linear,
            binary: relief.binary,
            layers: PomParams::default().max_layers,
            grid_aligned: depthmap.grid_aligned,
            start_filter: depthmap.start_filter,
            polar_choice: depthmap.polar_choice,
            max_iterations: MaxMipParams::default().max_iterations,
            cone_steps: cone.max_steps,
            min_step: cone.min_step,
        }
    }
}

impl MethodSettings {
    /// Sets the field named `field` (a [`Param::field`](super::Param::field): `linear`, `binary`, `max_layers`,
    /// `max_iterations`, `max_steps`) to `value`.
    ///
    /// # Errors
    /// [`crate::methods::MethodError::Invalid`] for a field that is not a whole-number parameter.
    pub fn set(&mut self, field: &str, value: u32) -> Result<(), crate::methods::MethodError> {
        match field {
            "linear" => self.linear = value,
            "binary" => self.binary = value,
            "max_layers" => self.layers = value as f32,
            "max_iterations" => self.max_iterations = value,
            "max_steps" => self.cone_steps = value,
            _ => {
                return Err(crate::methods::MethodError::Invalid(format!(
                    "'{field}' is not a whole-number method parameter"
                )))
            }
        }
        Ok(())
    }

    /// The settings `method` was made with, its own fields taken from it and the others'
    /// defaults: `id.with_settings(&MethodSettings::of(&m)) == m` for every method `m`.
    #[must_use]
    pub fn of(method: &Method) -> Self {
        let mut s = Self::default();
        match method {
            Method::Relief(p) => {
                s.linear = p.linear;
                s.binary = p.binary;
            }
            Method::Pom(p) => s.layers = p.max_layers,
            Method::DepthMap(p) => {
                s.linear = p.linear;
                s.binary = p.binary;
                s.grid_aligned = p.grid_aligned;
                s.start_filter = p.start_filter;
                s.polar_choice = p.polar_choice;
            }
            Method::DepthMapExact(p) => s.max_iterations = p.max_iterations,
            Method::MaxMip(p) => s.max_iterations = p.max_iterations,
            Method::Cone(p) | Method::RelaxedCone(p) => {
                s.cone_steps = p.max_steps;
                s.binary = p.binary;
                s.min_step = p.min_step;
            }
            Method::Exact => {}
        }
        s
    }
}
