// depthrelief: the renderer's pipeline shader (vertex stage, bindings, one run_<name> per
// method). The fragment entry points, four per method (fs_<name>, fs_<name>_depth,
// fs_<name>_light, fs_<name>_light_depth), are generated from the method registry by
// `depthrelief_shaders::method_dispatch_wgsl`: each pipeline is one method's entry point, so
// the hot loop never branches on the method. Needs the whole library
// (`depthrelief_shaders::library_wgsl`) and the generated dispatch.

/// WGSL twin of `depthrelief_shaders::ReliefUniforms` (same fields, same order, 224 bytes).
struct ReliefUniforms {
    view_proj: mat4x4<f32>,
    camera_pos: vec4<f32>,
    light_dir: vec4<f32>,
    /// The method's parameters and the layout of its baked data (method.wgsl).
    method: MethodUniforms,
    display: u32,
    heatmap_max: f32,
    shadow_mode: u32,
    shadow_steps: u32,
    shadow_tolerance: f32,
    ao_mode: u32,
    ao_rings: u32,
    ao_azimuth_stride: u32,
    ao_steps: u32,
    ao_tolerance: f32,
    lod_bias: f32,
    lod_fade_start: f32,
    lod_fade_width: f32,
    visible_base: u32,
    visible_azimuth: u32,
    visible_polar: u32,
}

/// Display modes: shaded, heatmap of height fetches, heatmap of depth-map fetches, heatmap of
/// the shadow ray's fetches.
const DISPLAY_SHADED: u32 = 0u;
const DISPLAY_HEIGHT_FETCHES: u32 = 1u;
const DISPLAY_DEPTHMAP_FETCHES: u32 = 2u;
const DISPLAY_SHADOW_FETCHES: u32 = 3u;
const DISPLAY_LEVEL: u32 = 4u;

@group(0) @binding(0) var<uniform> uniforms: ReliefUniforms;
@group(0) @binding(1) var height_map: texture_2d<f32>;
@group(0) @binding(2) var depth_maps: texture_2d_array<u32>;
/// The baked ambient accessibility over the height field's texels (read only with AO_BAKED).
@group(0) @binding(3) var ao_map: texture_2d<f32>;
/// The min pyramid of the cells (maxmip), one mip level per pyramid level.
@group(0) @binding(4) var pyramid: texture_2d<f32>;
/// The cone texture (cone, relaxed-cone): Rg32Float, depth and cone ratio per texel.
@group(0) @binding(5) var cone_map: texture_2d<f32>;
/// The safe starts (depthmap-exact): one layer per direction cell, laid out as the depth maps.
@group(0) @binding(6) var safe_starts: texture_2d_array<u32>;
/// The sampler of every textureGather (height, cone texture, baked AO): repeat addressing,
/// nearest filtering (a gather ignores the filter); the functions wrap or clamp themselves.
@group(0) @binding(7) var gather_sampler: sampler;
/// Group 1, footprint-aware tracing (read with LOD; `depthrelief_render::LodTextures`): the
/// mean mip chain's atlas (lod.wgsl), gathered through gather_sampler.
@group(1) @binding(0) var mip_atlas: texture_2d<f32>;
/// The mean shading normals, one mip level per level.
@group(1) @binding(1) var mean_normals: texture_2d<f32>;
/// The visible means: one layer per direction, one mip level per level from the base.
@group(1) @binding(2) var visible_means: texture_2d_array<f32>;
/// Linear filtering in uv and between mip levels, addressed as the height field.
@group(1) @binding(3) var filter_sampler: sampler;

/// Whether the pipeline traces footprint-aware (`ReliefPipelineKey::lod`): the searching methods
/// on the mean mip chain at the pixel's level, shading with the level's mean normal and the fade
/// into the visible means (lod.wgsl).
override LOD: bool = false;

struct VertexIn {
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    // xyz: unit tangent along +u; w: sign such that B = w * cross(N, T) points along +v.
    @location(3) tangent: vec4<f32>,
    // Normal curvatures along T and B in uv units (0: flat), read with SILHOUETTES.
    @location(4) curvature: vec2<f32>,
}

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world_pos: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) tangent: vec4<f32>,
    @location(4) curvature: vec2<f32>,
}

@vertex
fn vs_main(in: VertexIn) -> VertexOut {
    var out: VertexOut;
    out.clip = uniforms.view_proj * vec4<f32>(in.position, 1.0);
    out.world_pos = in.position;
    out.normal = in.normal;
    out.uv = in.uv;
    out.tangent = in.tangent;
    out.curvature = in.curvature;
    return out;
}

/// Colour, fetch counts (height | depth-map << 16), the ray (entry_u, entry_v, slope_u,
/// slope_v) and hit_d: the ray record of docs/method.md §6.
struct FragOut {
    @location(0) color: vec4<f32>,
    @location(1) counts: u32,
    @location(2) ray: vec4<f32>,
    @location(3) hit_d: f32,
}

/// As FragOut, plus the depth of the relief hit (so relief intersects other geometry).
struct FragOutDepth {
    @location(0) color: vec4<f32>,
    @location(1) counts: u32,
    @location(2) ray: vec4<f32>,
    @location(3) hit_d: f32,
    @builtin(frag_depth) depth: f32,
}

/// The fragment's view ray and tangent frame.
struct Fragment {
    ray: ViewRay,
    v_tangent: vec3<f32>,
    v_world: vec3<f32>,
    t: vec3<f32>,
    b: vec3<f32>,
    n: vec3<f32>,
    curvature: vec2<f32>,
    valid: bool,
    /// The pixel's level of detail (from the fine derivatives of the uv; used with LOD).
    lod: Lod,
}

/// The visible means of a pixel whose relief has faded out, sampled once by `faded_trace` and
/// shaded from there.
var<private> faded_sample: VisibleSample;

/// The level of the surface the trace read (set by `lod_surface`; 0 for the methods that trace
/// level 0 at every level): the hit is shaded with that surface's normal
/// (`Tracer::traces_levels`).
var<private> traced_level: f32 = 0.0;

fn fragment(in: VertexOut) -> Fragment {
    var f: Fragment;
    // In uniform control flow, before any discard: the quad's own differences of the uv (the
    // CPU replays them from the record's neighbouring entries).
    let footprint = footprint_texels(dpdxFine(in.uv), dpdyFine(in.uv), vec2<f32>(textureDimensions(height_map)));
    f.lod = lod_of(footprint, uniforms.lod_bias, uniforms.lod_fade_start, uniforms.lod_fade_width);
    f.n = normalize(in.normal);
    f.t = normalize(in.tangent.xyz - f.n * dot(f.n, in.tangent.xyz));
    f.b = in.tangent.w * cross(f.n, f.t);
    f.v_world = normalize(in.world_pos - uniforms.camera_pos.xyz);
    f.v_tangent = vec3<f32>(dot(f.v_world, f.t), dot(f.v_world, f.b), dot(f.v_world, f.n));
    f.valid = f.v_tangent.z < 0.0;
    f.curvature = in.curvature;
    f.ray = view_ray_from_tangent(in.uv, normalize(f.v_tangent), uniforms.method.depth_scale);
    return f;
}

/// What the light does at the hit: the light in tangent space, the shadow verdict and the
/// ambient accessibility, with the fetches they cost. `lit_code` is 1 (lit), 0 (shadowed) or -1
/// (light below the horizon: shadowed without a test); with shadows off it is 1 and with AO
/// off `ao` is 1.
struct Lighting {
    light_t: vec3<f32>,
    slope: vec2<f32>,
    lit_code: f32,
    lit: f32,
    ao: f32,
    shadow_fetches: u32,
    ao_fetches: u32,
}

/// Whether the pipeline carries the shadow and AO code (`ReliefPipelineKey::lighting`). With
/// it off the compiler drops that code from the colour pass: on lavapipe the unused branches
/// alone cost about 130 ms of a 512² frame (register pressure), half of the relief frame.
override LIGHTING: bool = true;

/// The relief depth of the hit: its parameter hit_d for the flat ray; with SILHOUETTES the
/// curved ray's depth there (shell_depth_at), where shading and the light rays start.
fn relief_depth(f: Fragment, trace: Trace) -> f32 {
    if SILHOUETTES {
        return shell_depth_at(f.ray, fragment_curvature(f), trace.hit_d);
    }
    return trace.hit_d;
}

fn lighting(f: Fragment, trace: Trace) -> Lighting {
    let hit_uv = f.ray.entry + f.ray.slope * trace.hit_d;
    let hit_depth = relief_depth(f, trace);
    let l = uniforms.light_dir.xyz;
    var g: Lighting;
    g.light_t = vec3<f32>(dot(l, f.t), dot(l, f.b), dot(l, f.n));
    g.slope = vec2<f32>(0.0);
    g.lit_code = 1.0;
    g.lit = 1.0;
    g.ao = 1.0;
    g.shadow_fetches = 0u;
    g.ao_fetches = 0u;
    if !LIGHTING {
        return g;
    }
    if uniforms.shadow_mode != SHADOW_OFF {
        let ls = light_slope(g.light_t, uniforms.method.depth_scale);
        g.slope = ls.slope;
        if !ls.valid {
            g.lit = 0.0;
            g.lit_code = -1.0;
        } else {
            var st: ShadowTrace;
            if uniforms.shadow_mode == SHADOW_DEPTHMAP {
                st = shadow_depthmap(height_map, gather_sampler, depth_maps, hit_uv, hit_depth, ls.slope, uniforms.method.depth_scale, uniforms.shadow_steps, uniforms.shadow_tolerance, uniforms.method.dirs_azimuth, uniforms.method.dirs_polar, uniforms.method.polar_choice, uniforms.method.map_max_code, uniforms.method.addressing);
            } else if uniforms.shadow_mode == SHADOW_DEPTHMAP_EXACT {
                st = shadow_depthmap_exact(height_map, gather_sampler, pyramid, safe_starts, hit_uv, hit_depth, ls.slope, uniforms.method.depth_scale, uniforms.shadow_tolerance, uniforms.method.dirs_azimuth, uniforms.method.dirs_polar, uniforms.method.safe_max_code, uniforms.method.addressing);
            } else {
                st = shadow_relief(height_map, gather_sampler, hit_uv, hit_depth, ls.slope, uniforms.shadow_steps, uniforms.shadow_tolerance, uniforms.method.addressing);
            }
            g.lit = select(0.0, 1.0, st.lit);
            g.lit_code = g.lit;
            g.shadow_fetches = st.height_fetches + st.depthmap_fetches;
        }
    }
    if uniforms.ao_mode == AO_RUNTIME {
        let a = ao_runtime(height_map, gather_sampler, depth_maps, hit_uv, hit_depth, uniforms.method.depth_scale, uniforms.ao_rings, uniforms.ao_azimuth_stride, uniforms.ao_tolerance, uniforms.ao_steps, uniforms.method.dirs_azimuth, uniforms.method.dirs_polar, uniforms.method.map_max_code, uniforms.method.addressing);
        g.ao = a.ao;
        g.ao_fetches = a.height_fetches + a.map_fetches;
    } else if uniforms.ao_mode == AO_BAKED {
        let a = ao_baked(ao_map, gather_sampler, hit_uv, uniforms.method.addressing);
        g.ao = a.ao;
        g.ao_fetches = a.height_fetches + a.map_fetches;
    }
    return g;
}

/// The shaded colour of the hit (or, with the lighting code, the shadow-fetch heatmap when the
/// display asks for it).
fn shaded(f: Fragment, trace: Trace, hit_uv: vec2<f32>) -> vec3<f32> {
    if LOD {
        return shaded_lod(f, trace, hit_uv);
    }
    let normal = tangent_normal(height_map, gather_sampler, hit_uv, uniforms.method.depth_scale, uniforms.method.addressing);
    if LIGHTING {
        let g = lighting(f, trace);
        if uniforms.display == DISPLAY_SHADOW_FETCHES {
            return srgb_to_linear(heatmap_color(f32(g.shadow_fetches) / uniforms.heatmap_max));
        }
        var ambient = AMBIENT;
        if uniforms.ao_mode != AO_OFF {
            ambient = AO_AMBIENT;
        }
        return shade_with(albedo(relief_depth(f, trace)), normal, g.light_t, g.lit, g.ao, ambient);
    }
    // Unshadowed and without AO, with none of that code compiled.
    let l = uniforms.light_dir.xyz;
    let light_t = vec3<f32>(dot(l, f.t), dot(l, f.b), dot(l, f.n));
    return shade(albedo(relief_depth(f, trace)), normal, light_t);
}

/// Footprint-aware shading (twin of `lod_pixel`'s): the level's mean normal at the hit, blended
/// by the fade into what the relief shows along the view; at fade 1 only the latter.
fn shaded_lod(f: Fragment, trace: Trace, hit_uv: vec2<f32>) -> vec3<f32> {
    let l = uniforms.light_dir.xyz;
    let light_t = vec3<f32>(dot(l, f.t), dot(l, f.b), dot(l, f.n));
    if f.lod.fade >= 1.0 {
        return shade_visible(faded_sample, light_t);
    }
    var rgb: vec3<f32>;
    if traced_level > 0.0 {
        let n = mean_normal(height_map, gather_sampler, mean_normals, filter_sampler, traced_level, hit_uv, uniforms.method.depth_scale, uniforms.method.addressing);
        rgb = shade_mean_normal(albedo(trace.hit_d), n, light_t);
    } else {
        let n = tangent_normal(height_map, gather_sampler, hit_uv, uniforms.method.depth_scale, uniforms.method.addressing);
        rgb = shade(albedo(trace.hit_d), n, light_t);
    }
    if f.lod.fade > 0.0 {
        let s = sample_visible(visible_means, filter_sampler, f.v_tangent, f.ray.entry, f.lod.level, uniforms.visible_base, uniforms.visible_azimuth, uniforms.visible_polar);
        rgb = rgb + (shade_visible(s, light_t) - rgb) * f.lod.fade;
    }
    return rgb;
}

/// The trace of a pixel whose relief has faded out: nothing traced, the visible mean depth
/// (its fetches are counted in `finish`, with the fade's). Twin of `lod_pixel` at fade 1.
fn faded_trace(f: Fragment) -> Trace {
    faded_sample = sample_visible(visible_means, filter_sampler, f.v_tangent, f.ray.entry, f.lod.level, uniforms.visible_base, uniforms.visible_azimuth, uniforms.visible_polar);
    return Trace(faded_sample.depth, 0u, 0u);
}

/// The surface a footprint-aware trace reads at the pixel's level (its level kept for the
/// shading).
fn lod_surface(f: Fragment) -> Surface {
    let s = surface_at_level(vec2<i32>(textureDimensions(height_map)), f.lod.level);
    traced_level = s.level;
    return s;
}

fn finish(f: Fragment, trace_in: Trace) -> FragOut {
    var out: FragOut;
    var trace = trace_in;
    var ray = f.ray;
    if LOD && f.lod.fade > 0.0 {
        trace.height_fetches = trace.height_fetches + VISIBLE_FETCHES;
        if f.lod.fade >= 1.0 {
            // Nothing traced: the record holds the vertical ray at the entry, as the CPU's.
            ray.slope = vec2<f32>(0.0);
        }
    }
    let hit_uv = ray.entry + ray.slope * trace.hit_d;
    var rgb: vec3<f32>;
    if uniforms.display == DISPLAY_HEIGHT_FETCHES {
        rgb = srgb_to_linear(heatmap_color(f32(trace.height_fetches) / uniforms.heatmap_max));
    } else if uniforms.display == DISPLAY_DEPTHMAP_FETCHES {
        rgb = srgb_to_linear(heatmap_color(f32(trace.depthmap_fetches) / uniforms.heatmap_max));
    } else if uniforms.display == DISPLAY_LEVEL {
        rgb = srgb_to_linear(heatmap_color(f.lod.level / uniforms.heatmap_max));
    } else {
        rgb = shaded(f, trace, hit_uv);
    }
    out.color = vec4<f32>(rgb, 1.0);
    out.counts = min(trace.height_fetches, 0xffffu) | (min(trace.depthmap_fetches, 0xffffu) << 16u);
    out.ray = vec4<f32>(ray.entry, ray.slope);
    out.hit_d = trace.hit_d;
    return out;
}

/// The light record (the optional channels of docs/method.md §6): (light_slope_u,
/// light_slope_v, lit_code, ao) and the fetches (shadow | ao << 16, each saturated at 65535).
struct FragLight {
    @location(0) light: vec4<f32>,
    @location(1) counts: u32,
}

/// As FragLight, plus the depth of the relief hit (the colour pass's `_depth` twin).
struct FragLightDepth {
    @location(0) light: vec4<f32>,
    @location(1) counts: u32,
    @builtin(frag_depth) depth: f32,
}

fn finish_light(f: Fragment, trace: Trace) -> FragLight {
    let g = lighting(f, trace);
    var out: FragLight;
    out.light = vec4<f32>(g.slope, g.lit_code, g.ao);
    out.counts = min(g.shadow_fetches, 0xffffu) | (min(g.ao_fetches, 0xffffu) << 16u);
    return out;
}

fn light_with_depth(out: FragLight, depth: f32) -> FragLightDepth {
    return FragLightDepth(out.light, out.counts, depth);
}

/// The depth of the relief hit: the fragment pushed along the view ray by the hit's distance,
/// in world units (uv-to-world scale from the screen-space derivatives of the fragment).
fn hit_depth(f: Fragment, in: VertexOut, trace: Trace, world_per_uv: f32) -> f32 {
    let dist = trace.hit_d * uniforms.method.depth_scale * world_per_uv / max(-f.v_tangent.z, 1e-4);
    let world_hit = in.world_pos + f.v_world * dist;
    let clip = uniforms.view_proj * vec4<f32>(world_hit, 1.0);
    return clamp(clip.z / clip.w, 0.0, 1.0);
}

fn with_depth(out: FragOut, depth: f32) -> FragOutDepth {
    return FragOutDepth(out.color, out.counts, out.ray, out.hit_d, depth);
}

/// World units per uv unit at the fragment (from derivatives, in uniform control flow).
fn world_per_uv(in: VertexOut) -> f32 {
    let dw = length(dpdx(in.world_pos)) + length(dpdy(in.world_pos));
    let du = length(dpdx(in.uv)) + length(dpdy(in.uv));
    return dw / max(du, 1e-12);
}

/// Whether the pipeline traces the curved ray (`ReliefPipelineKey::silhouettes`): every
/// marching method along it (relief, POM, the depth maps, maxmip, depthmap-exact, both cone
/// kinds), the fragment discarded where the ray leaves the relief's shell.
override SILHOUETTES: bool = false;

/// c of the fragment's curved ray: its mesh curvature along its direction of travel.
fn fragment_curvature(f: Fragment) -> f32 {
    return shell_curvature(f.curvature, f.ray.slope, uniforms.method.depth_scale);
}

/// The trace of a curved method, the fragment discarded where its ray left the relief's shell.
fn covered_or_discard(st: ShellTrace) -> Trace {
    if !st.covered {
        discard;
    }
    return st.trace;
}

fn run_relief(f: Fragment) -> Trace {
    if SILHOUETTES {
        let c = fragment_curvature(f);
        return covered_or_discard(trace_relief_shell(height_map, gather_sampler, f.ray, c, uniforms.method.linear_steps, uniforms.method.binary_steps, uniforms.method.addressing));
    }
    if LOD {
        if f.lod.fade >= 1.0 {
            return faded_trace(f);
        }
        return method_relief_at(height_map, mip_atlas, gather_sampler, f.ray, lod_surface(f), uniforms.method);
    }
    return method_relief(height_map, gather_sampler, f.ray, uniforms.method);
}

fn run_pom(f: Fragment) -> Trace {
    if SILHOUETTES {
        let c = fragment_curvature(f);
        return covered_or_discard(trace_pom_shell(height_map, gather_sampler, f.ray, c, uniforms.method.depth_scale, uniforms.method.pom_max_layers, uniforms.method.addressing));
    }
    if LOD {
        if f.lod.fade >= 1.0 {
            return faded_trace(f);
        }
        return method_pom_at(height_map, mip_atlas, gather_sampler, f.ray, lod_surface(f), uniforms.method);
    }
    return method_pom(height_map, gather_sampler, f.ray, uniforms.method);
}

/// Whether the pipeline carries the bracket start (`ReliefPipelineKey::bracket_start`); off,
/// `uniforms.method.start_filter` is ignored and the paper's single bin is compiled alone (the unused
/// branch costs about 20 ms of a 512² lavapipe frame).
override BRACKET_START: bool = true;

fn run_depthmap(f: Fragment) -> Trace {
    var start_filter = uniforms.method.start_filter;
    if !BRACKET_START {
        start_filter = START_SINGLE;
    }
    if SILHOUETTES {
        let c = fragment_curvature(f);
        return covered_or_discard(trace_depthmap_shell(height_map, gather_sampler, depth_maps, f.ray, c, uniforms.method.depth_scale, uniforms.method.linear_steps, uniforms.method.binary_steps, uniforms.method.dirs_azimuth, uniforms.method.dirs_polar, uniforms.method.polar_choice, start_filter, uniforms.method.map_max_code, uniforms.method.addressing));
    }
    if LOD {
        if f.lod.fade >= 1.0 {
            return faded_trace(f);
        }
        return trace_depthmap_at(height_map, mip_atlas, gather_sampler, lod_surface(f), depth_maps, f.ray, uniforms.method.depth_scale, uniforms.method.linear_steps, uniforms.method.binary_steps, uniforms.method.dirs_azimuth, uniforms.method.dirs_polar, uniforms.method.polar_choice, uniforms.method.grid_aligned != 0u, start_filter, uniforms.method.map_max_code, uniforms.method.addressing);
    }
    // The fields one by one (not a modified copy of the uniform block), as the other methods'
    // method_* calls read them.
    return trace_depthmap(height_map, gather_sampler, depth_maps, f.ray, uniforms.method.depth_scale, uniforms.method.linear_steps, uniforms.method.binary_steps, uniforms.method.dirs_azimuth, uniforms.method.dirs_polar, uniforms.method.polar_choice, uniforms.method.grid_aligned != 0u, start_filter, uniforms.method.map_max_code, uniforms.method.addressing);
}

fn run_maxmip(f: Fragment) -> Trace {
    if SILHOUETTES {
        let c = fragment_curvature(f);
        return covered_or_discard(trace_maxmip_shell(height_map, gather_sampler, pyramid, f.ray, c, uniforms.method.max_iterations, uniforms.method.addressing));
    }
    if LOD && f.lod.fade >= 1.0 {
        return faded_trace(f);
    }
    return method_maxmip(height_map, gather_sampler, pyramid, f.ray, uniforms.method);
}

fn run_depthmap_exact(f: Fragment) -> Trace {
    if SILHOUETTES {
        let c = fragment_curvature(f);
        return covered_or_discard(trace_depthmap_exact_shell(height_map, gather_sampler, pyramid, safe_starts, f.ray, c, uniforms.method.depth_scale, uniforms.method.max_iterations, uniforms.method.dirs_azimuth, uniforms.method.dirs_polar, uniforms.method.safe_max_code, uniforms.method.addressing));
    }
    if LOD && f.lod.fade >= 1.0 {
        return faded_trace(f);
    }
    return method_depthmap_exact(height_map, gather_sampler, pyramid, safe_starts, f.ray, uniforms.method);
}

fn run_cone(f: Fragment) -> Trace {
    if SILHOUETTES {
        let c = fragment_curvature(f);
        return covered_or_discard(trace_cone_shell(height_map, gather_sampler, cone_map, f.ray, c, uniforms.method.cone_steps, uniforms.method.binary_steps, uniforms.method.cone_min_step != 0u, uniforms.method.addressing));
    }
    if LOD {
        if f.lod.fade >= 1.0 {
            return faded_trace(f);
        }
        return method_cone_at(height_map, mip_atlas, gather_sampler, cone_map, f.ray, lod_surface(f), uniforms.method);
    }
    return method_cone(height_map, gather_sampler, cone_map, f.ray, uniforms.method);
}

fn run_relaxed_cone(f: Fragment) -> Trace {
    if SILHOUETTES {
        let c = fragment_curvature(f);
        return covered_or_discard(trace_relaxed_cone_shell(height_map, gather_sampler, cone_map, f.ray, c, uniforms.method.cone_steps, uniforms.method.binary_steps, uniforms.method.cone_min_step != 0u, uniforms.method.addressing));
    }
    if LOD {
        if f.lod.fade >= 1.0 {
            return faded_trace(f);
        }
        return method_relaxed_cone_at(height_map, mip_atlas, gather_sampler, cone_map, f.ray, lod_surface(f), uniforms.method);
    }
    return method_relaxed_cone(height_map, gather_sampler, cone_map, f.ray, uniforms.method);
}

/// The exact intersector's GPU stand-in, a dense relief march (flat ray only: it is the
/// pictures' reference, never drawn with silhouettes).
fn run_exact(f: Fragment) -> Trace {
    if LOD && f.lod.fade >= 1.0 {
        return faded_trace(f);
    }
    return method_exact(height_map, gather_sampler, f.ray, uniforms.method);
}
