//! The uniforms shared by CPU and GPU: [`MethodUniforms`] (every method's parameters, the one
//! mapping from a [`Method`]) and the renderer's [`ReliefUniforms`] around it.

use bytemuck::{Pod, Zeroable};
use depthrelief_bake::baked::SafeStarts;
use depthrelief_bake::directions::PolarChoice;
use depthrelief_bake::methods::{Method, MethodData, MethodId};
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
    /// A heatmap of the shadow ray's fetches per pixel (height and depth-map together; 0 where
    /// shadows are off).
    ShadowFetches,
    /// A heatmap of each pixel's level of detail, `log2` of its footprint in texels plus the
    /// bias (`depthrelief_bake::lod`), whether or not the pipeline traces footprint-aware;
    /// [`ReliefUniforms::heatmap_max`] levels at the top.
    Level,
}

impl Display {
    /// The code in [`ReliefUniforms::display`] (`DISPLAY_*` in `main.wgsl`).
    #[must_use]
    pub fn code(self) -> u32 {
        match self {
            Display::Shaded => 0,
            Display::HeightFetches => 1,
            Display::DepthMapFetches => 2,
            Display::ShadowFetches => 3,
            Display::Level => 4,
        }
    }
}

/// The GPU's shadow test ([`ReliefUniforms::shadow_mode`], `SHADOW_*` in `shadow.wgsl`). The
/// exact test ([`depthrelief_bake::shadow::ShadowMethod::Exact`]) is CPU only.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum ShadowMode {
    /// No shadows: every hit lit (the renderer as before).
    #[default]
    Off,
    /// The paper's depth-map shadow test ([`depthrelief_bake::shadow::shadow_depthmap`]).
    DepthMap,
    /// Relief mapping's shadow march ([`depthrelief_bake::shadow::shadow_relief`]).
    Relief,
    /// Ours: the safe start and the exact pyramid walk
    /// ([`depthrelief_bake::shadow::shadow_depthmap_exact`]); reads the pyramid (binding 4)
    /// and the safe starts (binding 6).
    DepthMapExact,
}

impl ShadowMode {
    /// Every mode.
    pub const ALL: [ShadowMode; 4] = [
        ShadowMode::Off,
        ShadowMode::DepthMap,
        ShadowMode::Relief,
        ShadowMode::DepthMapExact,
    ];

    /// The code in [`ReliefUniforms::shadow_mode`].
    #[must_use]
    pub fn code(self) -> u32 {
        match self {
            ShadowMode::Off => 0,
            ShadowMode::DepthMap => 1,
            ShadowMode::Relief => 2,
            ShadowMode::DepthMapExact => 3,
        }
    }

    /// Stable name: `off`, `depthmap`, `relief`, `depthmap-exact`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            ShadowMode::Off => "off",
            ShadowMode::DepthMap => "depthmap",
            ShadowMode::Relief => "relief",
            ShadowMode::DepthMapExact => "depthmap-exact",
        }
    }

    /// The CPU test this mode runs (`None` for off).
    #[must_use]
    pub fn method(self) -> Option<depthrelief_bake::shadow::ShadowMethod> {
        use depthrelief_bake::shadow::ShadowMethod;
        match self {
            ShadowMode::Off => None,
            ShadowMode::DepthMap => Some(ShadowMethod::DepthMap),
            ShadowMode::Relief => Some(ShadowMethod::Relief),
            ShadowMode::DepthMapExact => Some(ShadowMethod::DepthMapExact),
        }
    }
}

/// The GPU's ambient occlusion ([`ReliefUniforms::ao_mode`], `AO_*` in `ao.wgsl`). The exact
/// reference ([`depthrelief_bake::ao::AoMethod::Exact`]) is CPU only.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum AoMode {
    /// No ambient occlusion: accessibility 1, ambient [`depthrelief_bake::shade::AMBIENT`].
    #[default]
    Off,
    /// At run time from a subset of the baked directions ([`depthrelief_bake::ao::ao_runtime`]).
    Runtime,
    /// From the baked AO texture (bind one with `ReliefRenderer::bind_with_ao`).
    Baked,
}

impl AoMode {
    /// Every mode.
    pub const ALL: [AoMode; 3] = [AoMode::Off, AoMode::Runtime, AoMode::Baked];

    /// The code in [`ReliefUniforms::ao_mode`].
    #[must_use]
    pub fn code(self) -> u32 {
        match self {
            AoMode::Off => 0,
            AoMode::Runtime => 1,
            AoMode::Baked => 2,
        }
    }

    /// Stable name: `off`, `runtime`, `baked`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            AoMode::Off => "off",
            AoMode::Runtime => "runtime",
            AoMode::Baked => "baked",
        }
    }

    /// The CPU form this mode runs (`None` for off).
    #[must_use]
    pub fn method(self) -> Option<depthrelief_bake::ao::AoMethod> {
        use depthrelief_bake::ao::AoMethod;
        match self {
            AoMode::Off => None,
            AoMode::Runtime => Some(AoMethod::Runtime),
            AoMode::Baked => Some(AoMethod::Baked),
        }
    }
}

/// The parameters of every method and the layout of the baked data they read, in one Pod block
/// (16 scalars, 64 bytes). WGSL twin: `struct MethodUniforms` in `shaders/method.wgsl` (same
/// fields, same order; a test checks the offsets against naga's layout).
///
/// This is the one mapping from a [`Method`] and its baked data to what the GPU reads
/// ([`MethodUniforms::set_method`], [`MethodUniforms::set_depth_maps`],
/// [`MethodUniforms::set_safe_starts`]); the renderer's [`ReliefUniforms`] and the Bevy
/// material's uniform both embed it. Every method's parameters are here, so one block serves
/// every pipeline; the method itself is the pipeline's entry point.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct MethodUniforms {
    /// Relief depth in uv units.
    pub depth_scale: f32,
    /// Linear search steps over the full depth (relief, depthmap).
    pub linear_steps: u32,
    /// Binary search halvings (relief, depthmap, both cone kinds).
    pub binary_steps: u32,
    /// POM layers at grazing incidence.
    pub pom_max_layers: f32,
    /// Azimuth bins of the depth maps (and of the safe starts' cells).
    pub dirs_azimuth: u32,
    /// Polar bins of the depth maps (and of the safe starts' cells).
    pub dirs_polar: u32,
    /// 0: the paper's zenith-side polar choice, 1: nearest.
    pub polar_choice: u32,
    /// Largest depth-map code (255 or 65535).
    pub map_max_code: f32,
    /// 0: wrap (tiling), 1: clamp.
    pub addressing: u32,
    /// 1: the depth-map method marches forward on relief's sample grid
    /// (`DepthMapParams::grid_aligned`), 0: from the projected start (the paper, the default).
    pub grid_aligned: u32,
    /// How the depth-map start is taken from the direction bins
    /// (`DepthMapParams::start_filter`, `StartFilter::code`): 0 the paper's single selected bin,
    /// 1 the shallowest start over the four bracketing bins.
    pub start_filter: u32,
    /// Iteration cap of the pyramid walks (`MaxMipParams::max_iterations`,
    /// `DepthMapExactParams::max_iterations`).
    pub max_iterations: u32,
    /// Cone steps of both cone methods (`ConeParams::max_steps`).
    pub cone_steps: u32,
    /// 1: the cone methods take Bán et al.'s minimum step (`ConeParams::min_step`), 0: not.
    pub cone_min_step: u32,
    /// `max_code` of the safe starts' bit depth (`depthmap-exact`).
    pub safe_max_code: f32,
    /// Linear steps of the dense march that stands in for [`Method::Exact`] on the GPU.
    pub reference_steps: u32,
}

impl Default for MethodUniforms {
    /// Every method at its default parameters, depth scale 0.1, one direction, 8-bit codes, wrap.
    fn default() -> Self {
        let mut u = Self {
            depth_scale: 0.1,
            linear_steps: 0,
            binary_steps: 0,
            pom_max_layers: 0.0,
            dirs_azimuth: 1,
            dirs_polar: 1,
            polar_choice: 0,
            map_max_code: 255.0,
            addressing: 0,
            grid_aligned: 0,
            start_filter: 0,
            max_iterations: 0,
            cone_steps: 0,
            cone_min_step: 0,
            safe_max_code: 255.0,
            reference_steps: 512,
        };
        for id in MethodId::ALL {
            u.set_method(&id.default_method());
        }
        u
    }
}

impl MethodUniforms {
    /// The block for `method` at `depth_scale` (the other methods at their defaults); set the
    /// layout of its baked data with [`MethodUniforms::for_data`] or the `set_*` methods.
    #[must_use]
    pub fn new(method: &Method, depth_scale: f32) -> Self {
        let mut u = Self {
            depth_scale,
            ..Self::default()
        };
        u.set_method(method);
        u
    }

    /// The block for `method` and the baked data it reads (`data`'s depth scale, the layout of
    /// its depth maps and safe starts, the field's addressing).
    #[must_use]
    pub fn for_data(method: &Method, data: &MethodData, addressing: Addressing) -> Self {
        let mut u = Self::new(method, data.depth_scale);
        if let Some(maps) = &data.maps {
            u.set_depth_maps(maps);
        }
        if let Some(starts) = &data.starts {
            u.set_safe_starts(starts);
        }
        u.set_addressing(addressing);
        u
    }

    /// Sets the parameters of `method` (the other methods' keep their values).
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
            Method::MaxMip(p) => self.max_iterations = p.max_iterations,
            Method::DepthMapExact(p) => self.max_iterations = p.max_iterations,
            Method::Cone(p) | Method::RelaxedCone(p) => {
                self.cone_steps = p.max_steps;
                self.binary_steps = p.binary;
                self.cone_min_step = u32::from(p.min_step);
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

    /// Sets the layout of the safe starts (`depthmap-exact`): their cells are the depth maps'
    /// directions, so this also sets those.
    pub fn set_safe_starts(&mut self, starts: &SafeStarts) {
        self.dirs_azimuth = starts.maps.directions.azimuth;
        self.dirs_polar = starts.maps.directions.polar;
        self.safe_max_code = starts.maps.bits.max_code() as f32;
    }

    /// Sets the addressing mode.
    pub fn set_addressing(&mut self, addressing: Addressing) {
        self.addressing = match addressing {
            Addressing::Wrap => 0,
            Addressing::Clamp => 1,
        };
    }
}

/// Every parameter of the relief pipeline, in one uniform buffer. WGSL twin:
/// `struct ReliefUniforms` in `shaders/main.wgsl` (same fields, same order, 224 bytes; a test
/// checks the offsets against naga's layout).
///
/// The method itself is not here: it is the pipeline's entry point, so the hot loop
/// never branches on it. The parameters of every method are ([`ReliefUniforms::method`]), so
/// one buffer serves all pipelines.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct ReliefUniforms {
    /// World to clip space, column-major.
    pub view_proj: [[f32; 4]; 4],
    /// Camera position in world space (`w` unused).
    pub camera_pos: [f32; 4],
    /// Unit direction toward the directional light, world space (`w` unused).
    pub light_dir: [f32; 4],
    /// The method's parameters and the layout of its baked data.
    pub method: MethodUniforms,
    /// [`Display::code`].
    pub display: u32,
    /// Fetch count at the top of the heatmap scale.
    pub heatmap_max: f32,
    /// [`ShadowMode::code`]: 0 off, 1 depth-map test, 2 relief march, 3 depthmap-exact.
    pub shadow_mode: u32,
    /// Linear steps over the full depth of the shadow marches
    /// ([`depthrelief_bake::shadow::ShadowParams::linear`]).
    pub shadow_steps: u32,
    /// Depth tolerance of the shadow verdict
    /// ([`depthrelief_bake::shadow::SHADOW_TOLERANCE`]).
    pub shadow_tolerance: f32,
    /// [`AoMode::code`]: 0 off, 1 run time, 2 baked.
    pub ao_mode: u32,
    /// Bands of the run-time AO subset ([`depthrelief_bake::ao::AoParams::rings`]).
    pub ao_rings: u32,
    /// Azimuth stride of the run-time AO subset (a divisor of the depth maps' azimuth bins).
    pub ao_azimuth_stride: u32,
    /// Linear steps of the AO visibility march.
    pub ao_steps: u32,
    /// Depth tolerance of the AO visibility test ([`depthrelief_bake::ao::AO_TOLERANCE`]).
    pub ao_tolerance: f32,
    /// Footprint-aware tracing: levels added to `log2(footprint)`
    /// ([`depthrelief_bake::lod::LodParams::bias`]); read only by pipelines with the `lod` key.
    pub lod_bias: f32,
    /// The level at which the relief starts to fade ([`depthrelief_bake::lod::LodParams::fade_start`]).
    pub lod_fade_start: f32,
    /// The levels over which it fades ([`depthrelief_bake::lod::LodParams::fade_width`]).
    pub lod_fade_width: f32,
    /// The base level of the visible means ([`depthrelief_bake::baked::VisibleMeans::base_level`]).
    pub visible_base: u32,
    /// Azimuth bins of the visible means' directions.
    pub visible_azimuth: u32,
    /// Polar bins of the visible means' directions.
    pub visible_polar: u32,
}

impl Default for ReliefUniforms {
    fn default() -> Self {
        Self {
            view_proj: glam::Mat4::IDENTITY.to_cols_array_2d(),
            camera_pos: [0.0, 0.0, 1.0, 1.0],
            light_dir: [0.0, 1.0, 0.0, 0.0],
            method: MethodUniforms::default(),
            display: 0,
            heatmap_max: 64.0,
            shadow_mode: 0,
            shadow_steps: depthrelief_bake::shadow::DEFAULT_SHADOW_LINEAR,
            shadow_tolerance: depthrelief_bake::shadow::SHADOW_TOLERANCE,
            ao_mode: 0,
            ao_rings: depthrelief_bake::ao::DEFAULT_AO_RINGS,
            ao_azimuth_stride: depthrelief_bake::ao::DEFAULT_AO_AZIMUTH_STRIDE,
            ao_steps: depthrelief_bake::ao::DEFAULT_AO_LINEAR,
            ao_tolerance: depthrelief_bake::ao::AO_TOLERANCE,
            lod_bias: depthrelief_bake::lod::LodParams::default().bias,
            lod_fade_start: depthrelief_bake::lod::LodParams::default().fade_start,
            lod_fade_width: depthrelief_bake::lod::LodParams::default().fade_width,
            visible_base: 0,
            visible_azimuth: depthrelief_bake::horizon::VISIBLE_DIRECTIONS.azimuth,
            visible_polar: depthrelief_bake::horizon::VISIBLE_DIRECTIONS.polar,
        }
    }
}

impl ReliefUniforms {
    /// The defaults with a relief `depth_scale` deep (uv units).
    #[must_use]
    pub fn with_depth_scale(depth_scale: f32) -> Self {
        let mut u = Self::default();
        u.method.depth_scale = depth_scale;
        u
    }

    /// Whether shadows or AO are on, or the display is the shadow-fetch heatmap, so the colour
    /// pass needs the lighting code
    /// (`depthrelief_render::ReliefPipelineKey::lighting`).
    #[must_use]
    pub fn needs_lighting(&self) -> bool {
        self.shadow_mode != 0 || self.ao_mode != 0 || self.display == Display::ShadowFetches.code()
    }
}

impl ReliefUniforms {
    /// Sets footprint-aware tracing's parameters and the layout of the visible means (read only
    /// by pipelines with the `lod` key).
    pub fn set_lod(
        &mut self,
        params: &depthrelief_bake::lod::LodParams,
        visible: &depthrelief_bake::baked::VisibleMeans,
    ) {
        self.lod_bias = params.bias;
        self.lod_fade_start = params.fade_start;
        self.lod_fade_width = params.fade_width;
        self.visible_base = visible.base_level();
        self.visible_azimuth = visible.directions().azimuth;
        self.visible_polar = visible.directions().polar;
    }

    /// Sets the parameters of `method` ([`MethodUniforms::set_method`]).
    pub fn set_method(&mut self, method: &Method) {
        self.method.set_method(method);
    }

    /// Sets the depth-map layout of `set` ([`MethodUniforms::set_depth_maps`]).
    pub fn set_depth_maps(&mut self, set: &DepthMapSet) {
        self.method.set_depth_maps(set);
    }

    /// Sets the layout of the safe starts ([`MethodUniforms::set_safe_starts`]).
    pub fn set_safe_starts(&mut self, starts: &SafeStarts) {
        self.method.set_safe_starts(starts);
    }

    /// Sets the shadow test and its parameters (`mode` off leaves the parameters as they are).
    pub fn set_shadows(
        &mut self,
        mode: ShadowMode,
        params: &depthrelief_bake::shadow::ShadowParams,
    ) {
        self.shadow_mode = mode.code();
        self.shadow_steps = params.linear;
        self.shadow_tolerance = params.tolerance;
    }

    /// Sets the ambient occlusion and its parameters. With [`AoMode::Runtime`] the subset's
    /// azimuth stride must divide [`MethodUniforms::dirs_azimuth`] (of `method`) (checked on the CPU by
    /// [`depthrelief_bake::ao::AoParams::validate`]); with [`AoMode::Baked`] the material must
    /// have been bound with an AO texture.
    pub fn set_ao(&mut self, mode: AoMode, params: &depthrelief_bake::ao::AoParams) {
        self.ao_mode = mode.code();
        self.ao_rings = params.rings;
        self.ao_azimuth_stride = params.azimuth_stride;
        self.ao_steps = params.linear;
        self.ao_tolerance = params.tolerance;
    }

    /// Sets the light: the unit world direction **toward** the light.
    pub fn set_light(&mut self, toward_light: glam::Vec3) {
        let l = toward_light.normalize_or_zero();
        self.light_dir = [l.x, l.y, l.z, 0.0];
    }

    /// The shadow mode in [`ReliefUniforms::shadow_mode`] (`Off` for an unknown code).
    #[must_use]
    pub fn shadows(&self) -> ShadowMode {
        ShadowMode::ALL
            .into_iter()
            .find(|m| m.code() == self.shadow_mode)
            .unwrap_or_default()
    }

    /// The AO mode in [`ReliefUniforms::ao_mode`] (`Off` for an unknown code).
    #[must_use]
    pub fn ao(&self) -> AoMode {
        AoMode::ALL
            .into_iter()
            .find(|m| m.code() == self.ao_mode)
            .unwrap_or_default()
    }

    /// Sets the addressing mode ([`MethodUniforms::set_addressing`]).
    pub fn set_addressing(&mut self, addressing: Addressing) {
        self.method.set_addressing(addressing);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn size_is_224_bytes() {
        assert_eq!(std::mem::size_of::<MethodUniforms>(), 64);
        assert_eq!(std::mem::size_of::<ReliefUniforms>(), 224);
        assert_eq!(std::mem::size_of::<ReliefUniforms>() % 16, 0);
    }

    #[test]
    fn modes_round_trip() {
        let mut u = ReliefUniforms::default();
        assert_eq!((u.shadows(), u.ao()), (ShadowMode::Off, AoMode::Off));
        for m in ShadowMode::ALL {
            u.set_shadows(m, &depthrelief_bake::shadow::ShadowParams::default());
            assert_eq!(u.shadows(), m);
        }
        for m in AoMode::ALL {
            u.set_ao(m, &depthrelief_bake::ao::AoParams::default());
            assert_eq!(u.ao(), m);
        }
    }
}
