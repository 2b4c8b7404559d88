//! The WGSL of depthrelief, as strings.
//!
//! The files in `shaders/` (inside this crate, so it packages with them; the repository's
//! top-level `shaders/` points here):
//!
//! | file | what | CPU twin |
//! | --- | --- | --- |
//! | `common.wgsl` | `ViewRay`, `Trace`, `gather_uv`, `gathered_corners`, `gather_corners`, `bilinear_cell`, `sample_height`, `fetch_height`, `is_inside`, `linear_search`, `search_from`, `binary_search`, `sample_height_gradient`, `ray_tangent_dir`, `view_ray_from_tangent` | `depthrelief_bake::methods::common` |
//! | `relief.wgsl` | `trace_relief` | `methods::relief` |
//! | `pom.wgsl` | `trace_pom` | `methods::pom` |
//! | `depthmap.wgsl` | `select_direction`, `bracket_directions`, `direction_of_layer`, `fetch_depth_map`, `depthmap_start`, `bracket_start`, `trace_depthmap` | `methods::depthmap`, `directions` |
//! | `maxmip.wgsl` | `cell_count`, `locate_cell`, `cell_extent`, `cell_corners`, `bent_depth`, `reach_depth`, `solve_cell`, `maxmip_start_level`, `axis_exit`, `fetch_pyramid`, `fetch_cell`, `trace_maxmip` | `methods::maxmip`, `baked::pyramid` |
//! | `depthmap_exact.wgsl` | `exact_start_level`, `safe_cell`, `fetch_safe_start`, `trace_depthmap_exact` (and in `maxmip.wgsl`: `resume_level`, `walk_pyramid`) | `methods::depthmap_exact`, `baked::safe_start` |
//! | `cone.wgsl` | `sample_cone`, `cone_speed`, `cone_step`, `border_step`, `cone_min_step`, `ConeMarch`, `cone_march`, `cone_finish`, `trace_cone`, `trace_relaxed_cone` | `methods::cone` |
//! | `shadow.wgsl` | `light_slope`, `shadow_ray`, `shadow_march`, `shadow_relief`, `shadow_depthmap` | `depthrelief_bake::shadow` |
//! | `curved.wgsl` | `shell_curvature`, `shell_depth_at`, `shell_exit`, `shell_inside`, `ShellMarch`, `shell_march`, `shell_binary_search`, `ShellTrace`, `trace_relief_shell`, `trace_pom_shell`, `trace_depthmap_shell`, `shell_bend`, `shell_bottom`, `shell_walk`, `trace_maxmip_shell`, `trace_depthmap_exact_shell`, `shell_cone_step`, `shell_cone_march`, `shell_cone_finish`, `trace_cone_shell`, `trace_relaxed_cone_shell` | `depthrelief_bake::curved` (`shell`, `accelerated`) |
//! | `ao.wgsl` | `ao_band_ring`, `ao_band_layer`, `layer_slope`, `ao_visible`, `ao_runtime`, `ao_baked` | `depthrelief_bake::ao` |
//! | `shading.wgsl` | `tangent_normal`, `albedo`, `shade`, `shade_with` | `depthrelief_bake::shade` |
//! | `heatmap.wgsl` | `heatmap_color` (the table is generated from `depthrelief_bake::heatmap::HEATMAP_STOPS`) | `depthrelief_bake::heatmap` |
//! | `main.wgsl` | the pipeline: `ReliefUniforms`, bindings, `vs_main`, `fs_relief`, `fs_pom`, `fs_depthmap`, `fs_reference` and their `_depth` variants; the light-record entry points `fs_*_light` (and `_light_depth`) | this crate |
//!
//! ## Using the methods from another engine
//!
//! [`RELIEF_LIBRARY_WGSL`] is `common.wgsl` + `relief.wgsl` + `pom.wgsl` + `depthmap.wgsl` +
//! `maxmip.wgsl` + `depthmap_exact.wgsl` + `cone.wgsl` + `shadow.wgsl` + `ao.wgsl` +
//! `curved.wgsl`: plain
//! functions that bind nothing (textures are parameters) and use no derivatives, so they can be
//! pasted into any WGSL shader or prepended to one. From the interpolated uv and the unit
//! tangent-space view vector `v` (`x` along `+u`, `y` along `+v`, `z` out of the surface, so
//! `v.z < 0` looking in):
//!
//! ```wgsl
//! let ray = view_ray_from_tangent(uv, v, depth_scale);
//! let t = trace_depthmap(height, gather_sampler, maps, ray, depth_scale, 32u, 6u, 32u, 16u, 0u, false, 0u, 255.0, 0u);
//! let parallaxed_uv = ray.entry + ray.slope * t.hit_d;   // shade here
//! // t.height_fetches, t.depthmap_fetches: the cost
//! ```
//!
//! `height` is a `texture_2d<f32>` of **depth** (0 = the polygon, 1 = the bottom; an `R32Float`,
//! `R16Float` or `R8Unorm` texture, every bilinear read of it one `textureGather`),
//! `gather_sampler` a `sampler` with repeat addressing ([`crate::gather_sampler_descriptor`]; the
//! functions wrap or clamp by their `addressing` argument themselves), `maps` the baked
//! `texture_2d_array<u32>`; see the doc comments in the WGSL for every parameter.

/// `shaders/common.wgsl`.
pub const COMMON_WGSL: &str = include_str!("../shaders/common.wgsl");
/// `shaders/relief.wgsl`.
pub const RELIEF_WGSL: &str = include_str!("../shaders/relief.wgsl");
/// `shaders/pom.wgsl`.
pub const POM_WGSL: &str = include_str!("../shaders/pom.wgsl");
/// `shaders/depthmap.wgsl`.
pub const DEPTHMAP_WGSL: &str = include_str!("../shaders/depthmap.wgsl");
/// `shaders/maxmip.wgsl`.
pub const MAXMIP_WGSL: &str = include_str!("../shaders/maxmip.wgsl");
/// `shaders/depthmap_exact.wgsl`.
pub const DEPTHMAP_EXACT_WGSL: &str = include_str!("../shaders/depthmap_exact.wgsl");
/// `shaders/cone.wgsl`.
pub const CONE_WGSL: &str = include_str!("../shaders/cone.wgsl");
/// `shaders/shadow.wgsl`.
pub const SHADOW_WGSL: &str = include_str!("../shaders/shadow.wgsl");
/// `shaders/ao.wgsl`.
pub const AO_WGSL: &str = include_str!("../shaders/ao.wgsl");
/// `shaders/curved.wgsl`.
pub const CURVED_WGSL: &str = include_str!("../shaders/curved.wgsl");
/// `shaders/shading.wgsl`.
pub const SHADING_WGSL: &str = include_str!("../shaders/shading.wgsl");
/// `shaders/heatmap.wgsl` (without its table: see [`heatmap_table_wgsl`]).
pub const HEATMAP_WGSL: &str = include_str!("../shaders/heatmap.wgsl");
/// `shaders/main.wgsl`.
pub const MAIN_WGSL: &str = include_str!("../shaders/main.wgsl");

/// The engine-agnostic relief functions: `common.wgsl`, `relief.wgsl`, `pom.wgsl`,
/// `depthmap.wgsl`, `maxmip.wgsl`, `depthmap_exact.wgsl`, `cone.wgsl`, `shadow.wgsl`, `ao.wgsl`
/// and `curved.wgsl`, concatenated. Binds nothing.
pub const RELIEF_LIBRARY_WGSL: &str = concat!(
    include_str!("../shaders/common.wgsl"),
    "\n",
    include_str!("../shaders/relief.wgsl"),
    "\n",
    include_str!("../shaders/pom.wgsl"),
    "\n",
    include_str!("../shaders/depthmap.wgsl"),
    "\n",
    include_str!("../shaders/maxmip.wgsl"),
    "\n",
    include_str!("../shaders/depthmap_exact.wgsl"),
    "\n",
    include_str!("../shaders/cone.wgsl"),
    "\n",
    include_str!("../shaders/shadow.wgsl"),
    "\n",
    include_str!("../shaders/ao.wgsl"),
    "\n",
    include_str!("../shaders/curved.wgsl"),
);

/// The heatmap table as WGSL constants: [`depthrelief_bake::heatmap::heatmap_table_wgsl`].
#[must_use]
pub fn heatmap_table_wgsl() -> String {
    depthrelief_bake::heatmap::heatmap_table_wgsl()
}

/// The whole pipeline shader: the library (shadows and AO included), shading, the heatmap (with
/// its generated table) and `main.wgsl`.
#[must_use]
pub fn pipeline_wgsl() -> String {
    [
        RELIEF_LIBRARY_WGSL,
        SHADING_WGSL,
        &heatmap_table_wgsl(),
        HEATMAP_WGSL,
        MAIN_WGSL,
    ]
    .join("\n")
}

/// The fragment entry point of a method (`fs_relief`, `fs_pom`, `fs_depthmap`, `fs_reference`
/// for [`depthrelief_bake::methods::Method::Exact`], which the GPU draws with a dense march),
/// with `_depth` appended when the pipeline writes `frag_depth`.
#[must_use]
pub fn fragment_entry(
    method: &depthrelief_bake::methods::Method,
    write_depth: bool,
) -> &'static str {
    use depthrelief_bake::methods::Method;
    match (method, write_depth) {
        (Method::Relief(_), false) => "fs_relief",
        (Method::Pom(_), false) => "fs_pom",
        (Method::DepthMap(_), false) => "fs_depthmap",
        (Method::DepthMapExact(_), false) => "fs_depthmap_exact",
        (Method::MaxMip(_), false) => "fs_maxmip",
        (Method::Cone(_), false) => "fs_cone",
        (Method::RelaxedCone(_), false) => "fs_relaxed_cone",
        (Method::Exact, false) => "fs_reference",
        (Method::Relief(_), true) => "fs_relief_depth",
        (Method::Pom(_), true) => "fs_pom_depth",
        (Method::DepthMap(_), true) => "fs_depthmap_depth",
        (Method::DepthMapExact(_), true) => "fs_depthmap_exact_depth",
        (Method::MaxMip(_), true) => "fs_maxmip_depth",
        (Method::Cone(_), true) => "fs_cone_depth",
        (Method::RelaxedCone(_), true) => "fs_relaxed_cone_depth",
        (Method::Exact, true) => "fs_reference_depth",
    }
}

/// The fragment entry point of the light-record pass of a method (`fs_relief_light`, …,
/// `fs_reference_light`, with `_depth` appended when it writes `frag_depth`): the same trace,
/// shadow and AO as the colour pass, written to the light targets
/// ([`crate::pipeline::LIGHT_FORMATS`]) instead.
#[must_use]
pub fn light_fragment_entry(
    method: &depthrelief_bake::methods::Method,
    write_depth: bool,
) -> &'static str {
    use depthrelief_bake::methods::Method;
    match (method, write_depth) {
        (Method::Relief(_), false) => "fs_relief_light",
        (Method::Pom(_), false) => "fs_pom_light",
        (Method::DepthMap(_), false) => "fs_depthmap_light",
        (Method::DepthMapExact(_), false) => "fs_depthmap_exact_light",
        (Method::MaxMip(_), false) => "fs_maxmip_light",
        (Method::Cone(_), false) => "fs_cone_light",
        (Method::RelaxedCone(_), false) => "fs_relaxed_cone_light",
        (Method::Exact, false) => "fs_reference_light",
        (Method::Relief(_), true) => "fs_relief_light_depth",
        (Method::Pom(_), true) => "fs_pom_light_depth",
        (Method::DepthMap(_), true) => "fs_depthmap_light_depth",
        (Method::DepthMapExact(_), true) => "fs_depthmap_exact_light_depth",
        (Method::MaxMip(_), true) => "fs_maxmip_light_depth",
        (Method::Cone(_), true) => "fs_cone_light_depth",
        (Method::RelaxedCone(_), true) => "fs_relaxed_cone_light_depth",
        (Method::Exact, true) => "fs_reference_light_depth",
    }
}
