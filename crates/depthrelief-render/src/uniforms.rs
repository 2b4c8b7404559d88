//! The one uniform of the relief pipeline.

use bytemuck::{Pod, Zeroable};
use depthrelief_bake::directions::PolarChoice;
use depthrelief_bake::methods::Method;
use depthrelief_bake::{Addressing, DepthMapSet};

/// What the colour target shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Display {
    /// The shaded relief.
    #[default]
    Shaded,
    /// A heatmap of height fetches per pixel.
    HeightFetches,
    /// A heatmap of depth-map fetches per pixel.
    DepthMapFetches,
}

impl Display {
    /// The code in [`ReliefUniforms::display`] (`DISPLAY_*` in `main.wgsl`).
    #[must_use]
    pub fn code(self) -> u32 {
        match self {
            Display::Shaded => 0,
            Display::HeightFetches => 1,
            Display::DepthMapFetches => 2,
        }
    }
}

/// Every parameter of the relief pipeline, in one uniform buffer. WGSL twin:
/// `struct ReliefUniforms` in `shaders/main.wgsl` (same fields, same order, 160 bytes; a test
/// checks the offsets against naga's layout).
///
/// The method itself is not here: it is the pipeline's key (its fragment entry point), so the
/// hot loop never branches on it. The parameters of every method are, so one buffer serves all
/// pipelines.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct ReliefUniforms {
    /// World to clip space, column-major.
    pub view_proj: [[f32; 4]; 4],
    /// Camera position in world space (`w` unused).
    pub camera_pos: [f32; 4],
    /// Unit direction toward the directional light, world space (`w` unused).
    pub light_dir: [f32; 4],
    /// Relief depth in uv units.
    pub depth_scale: f32,
    /// Linear search steps over the full depth (relief, depthmap).
    pub linear_steps: u32,
    /// Binary search halvings (relief, depthmap).
    pub binary_steps: u32,
    /// POM layers at grazing incidence.
    pub pom_max_layers: f32,
    /// Azimuth bins of the depth maps.
    pub dirs_azimuth: u32,
    /// Polar bins of the depth maps.
    pub dirs_polar: u32,
    /// 0: the paper's zenith-side polar choice, 1: nearest.
    pub polar_choice: u32,
    /// Largest depth-map code (255 or 65535).
    pub map_max_code: f32,
    /// 0: wrap (tiling), 1: clamp.
    pub addressing: u32,
    /// [`Display::code`].
    pub display: u32,
    /// Fetch count at the top of the heatmap scale.
    pub heatmap_max: f32,
    /// Linear steps of the dense `reference` march (pictures only).
    pub reference_steps: u32,
    /// 1: the depth-map method marches forward on relief's sample grid
    /// (`DepthMapParams::grid_aligned`), 0: from the projected start (the paper, the default).
    pub grid_aligned: u32,
    /// How the depth-map start is taken from the direction bins
    /// (`DepthMapParams::start_filter`, `StartFilter::code`): 0 the paper's single selected bin,
    /// 1 the shallowest start over the four bracketing bins.
    pub start_filter: u32,
    /// Padding.
    pub _pad1: u32,
    /// Padding.
    pub _pad2: u32,
}

impl Default for ReliefUniforms {
    fn default() -> Self {
        Self {
            view_proj: glam::Mat4::IDENTITY.to_cols_array_2d(),
            camera_pos: [0.0, 0.0, 1.0, 1.0],
            light_dir: [0.0, 1.0, 0.0, 0.0],
            depth_scale: 0.1,
            linear_steps: 32,
            binary_steps: 6,
            pom_max_layers: 16.0,
            dirs_azimuth: 1,
            dirs_polar: 1,
            polar_choice: 0,
            map_max_code: 255.0,
            addressing: 0,
            display: 0,
            heatmap_max: 64.0,
            reference_steps: 512,
            grid_aligned: 0,
            start_filter: 0,
            _pad1: 0,
            _pad2: 0,
        }
    }
}

impl ReliefUniforms {
    /// Sets the parameters of `method` (the others keep their values).
    pub fn set_method(&mut self, method: &Method) {
        match method {
            Method::Relief(p) => {
                self.linear_steps = p.linear;
                self.binary_steps = p.binary;
            }
            Method::Pom(p) => self.pom_max_layers = p.max_layers,
            Method::DepthMap(p) => {
                self.linear_steps = p.linear;
                self.binary_steps = p.binary;
                self.polar_choice = match p.polar_choice {
                    PolarChoice::ZenithSide => 0,
                    PolarChoice::Nearest => 1,
                };
                self.grid_aligned = u32::from(p.grid_aligned);
                self.start_filter = p.start_filter.code();
            }
            Method::Exact => {}
        }
    }

    /// Sets the depth-map layout of `set`.
    pub fn set_depth_maps(&mut self, set: &DepthMapSet) {
        self.dirs_azimuth = set.directions.azimuth;
        self.dirs_polar = set.directions.polar;
        self.map_max_code = set.bits.max_code() as f32;
    }

    /// Sets the addressing mode.
    pub fn set_addressing(&mut self, addressing: Addressing) {
        self.addressing = match addressing {
            Addressing::Wrap => 0,
            Addressing::Clamp => 1,
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn size_is_160_bytes() {
        assert_eq!(std::mem::size_of::<ReliefUniforms>(), 160);
    }
}
