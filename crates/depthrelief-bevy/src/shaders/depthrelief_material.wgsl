// depthrelief-bevy: the fragment shader of `DepthReliefMaterial`
// (`ExtendedMaterial<StandardMaterial, DepthReliefExtension>`). It finds the relief hit with
// one of depthrelief's methods (imported from `depthrelief::library`: the WGSL of
// depthrelief-shaders, which depthrelief-render draws with too), moves the fragment there (uv,
// normal, world position, optionally depth) and hands it to Bevy's own PBR: lights, shadows,
// fog and tonemapping keep working. The same trace (`relief_hit`) runs in Bevy's prepass
// pipelines (PREPASS_PIPELINE): the depth prepass and the shadow passes get the hit's depth,
// the normal prepass its normal, so SSAO, fog and the shadow maps see the relief, and the
// relief shadows itself and other meshes from Bevy's lights.
//
// The method is a pipeline key: one of the shader defs DEPTHRELIEF_RELIEF, DEPTHRELIEF_POM,
// DEPTHRELIEF_DEPTHMAP, DEPTHRELIEF_MAXMIP, DEPTHRELIEF_DEPTHMAP_EXACT, DEPTHRELIEF_CONE,
// DEPTHRELIEF_RELAXED_CONE, DEPTHRELIEF_EXACT (`depthrelief_bevy::method_shader_def`, named
// after the method registry); DEPTHRELIEF_DEPTH_WRITE adds frag_depth,
// DEPTHRELIEF_BRACKET_START compiles the depth maps' bracket start, DEPTHRELIEF_FLAT_PREPASS
// makes the prepass and shadow passes hold the polygon instead of the relief,
// DEPTHRELIEF_DEBUG_VIEW compiles the debug views (`ReliefDisplay` other than shaded),
// DEPTHRELIEF_LOD traces at the pixel's footprint and fades into the polygon beyond it,
// DEPTHRELIEF_CLAMP says the height field is clamped, not tiled.
// Needs vertex normals, uvs and tangents (`Mesh::generate_tangents`).

#import bevy_pbr::{
    pbr_fragment::pbr_input_from_standard_material,
    pbr_functions::alpha_discard,
    pbr_functions::{apply_pbr_lighting, main_pass_post_lighting_processing},
    pbr_types::STANDARD_MATERIAL_FLAGS_UNLIT_BIT,
    mesh_view_bindings::view,
}
#ifdef PREPASS_PIPELINE
#import bevy_pbr::{prepass_io::VertexOutput, pbr_prepass_functions::calculate_motion_vector}
#ifdef DEFERRED_PREPASS
#import bevy_pbr::pbr_deferred_functions::deferred_output
#endif
#else
#import bevy_pbr::forward_io::VertexOutput
#import bevy_pbr::{
    mesh_view_bindings::{lights, clustered_lights},
    mesh_view_types::{DIRECTIONAL_LIGHT_FLAGS_SHADOWS_ENABLED_BIT, POINT_LIGHT_FLAGS_SHADOWS_ENABLED_BIT},
    shadows::{fetch_directional_shadow, fetch_point_shadow, fetch_spot_shadow},
    clustered_forward::{view_fragment_cluster_index, unpack_clusterable_object_index_ranges, get_clusterable_object_id},
}
#ifdef DEPTH_PREPASS
#import bevy_pbr::prepass_utils::prepass_depth
#endif
#endif
#import depthrelief::library::{
    ViewRay, Trace, MethodUniforms, view_ray_from_tangent, tangent_normal, heatmap_color,
    srgb_to_linear, Lod, Surface, lod_of, footprint_texels, surface_at_level, surface_base,
    mean_normal,
}

/// WGSL twin of `depthrelief_bevy::DepthReliefUniform` (the same 96 bytes: its first 16 fields
/// are `MethodUniforms`'s, in its order).
struct DepthReliefUniform {
    method: MethodUniforms,
    display: u32,
    heatmap_max: f32,
    lod_bias: f32,
    lod_fade_start: f32,
    lod_fade_width: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

/// Display modes (`depthrelief_bevy::ReliefDisplay`): Bevy's PBR at the hit, the heatmap of the
/// height fetches, of the depth-map fetches, of both, the hit record (fract(u), fract(v), d, 1),
/// the depths (prepass depth, hit depth, 0, 1) and the shadow at the hit of the first
/// directional light, or without one of the first point or spot light of the hit's cluster
/// (shadow, d, 0, 1), the view ray (fract(entry), slope) for tests and tools, the relief's
/// shading normal at the hit in the tangent frame (x, y, z, 1).
const DISPLAY_SHADED: u32 = 0u;
const DISPLAY_HEIGHT_FETCHES: u32 = 1u;
const DISPLAY_DEPTHMAP_FETCHES: u32 = 2u;
const DISPLAY_ALL_FETCHES: u32 = 3u;
const DISPLAY_HIT: u32 = 4u;
const DISPLAY_PREPASS_DEPTH: u32 = 5u;
const DISPLAY_SHADOW: u32 = 6u;
const DISPLAY_RAY: u32 = 7u;
const DISPLAY_RAY_LOW: u32 = 8u;
const DISPLAY_NORMAL: u32 = 9u;

/// `x` rounded to the nearest `f16` (what an `Rgba16Float` target stores exactly).
fn f16_round(x: vec4<f32>) -> vec4<f32> {
    return vec4<f32>(unpack2x16float(pack2x16float(x.xy)), unpack2x16float(pack2x16float(x.zw)));
}

@group(#{MATERIAL_BIND_GROUP}) @binding(100) var<uniform> relief: DepthReliefUniform;
/// Depth in [0, 1] (0 = the polygon), R8Unorm or R32Float, read with textureGather.
@group(#{MATERIAL_BIND_GROUP}) @binding(101) var relief_height: texture_2d<f32>;
/// The baked depth maps (R8Uint or R16Uint), one layer per direction.
@group(#{MATERIAL_BIND_GROUP}) @binding(102) var relief_depth_maps: texture_2d_array<u32>;
/// The min pyramid, one mip level per level (R32Float).
@group(#{MATERIAL_BIND_GROUP}) @binding(103) var relief_pyramid: texture_2d<f32>;
/// The cone map (Rg32Float: depth, cone ratio).
@group(#{MATERIAL_BIND_GROUP}) @binding(104) var relief_cone_map: texture_2d<f32>;
/// The safe starts of depthmap-exact, laid out as the depth maps.
@group(#{MATERIAL_BIND_GROUP}) @binding(105) var relief_safe_starts: texture_2d_array<u32>;
/// The gather image's sampler (repeat, nearest; textures::gather_sampler): every textureGather
/// of the library goes through it.
@group(#{MATERIAL_BIND_GROUP}) @binding(106) var gather_sampler: sampler;
/// The mean mip chain's atlas (R32Float, lod.wgsl), gathered: read with DEPTHRELIEF_LOD.
@group(#{MATERIAL_BIND_GROUP}) @binding(108) var relief_mip_atlas: texture_2d<f32>;
/// The mean shading normals, one mip level per level (Rgba16Float), and their trilinear
/// sampler: read with DEPTHRELIEF_LOD.
@group(#{MATERIAL_BIND_GROUP}) @binding(109) var relief_mean_normals: texture_2d<f32>;
@group(#{MATERIAL_BIND_GROUP}) @binding(110) var relief_normal_sampler: sampler;

/// The height field's addressing as a constant of the pipeline (DEPTHRELIEF_CLAMP, from the
/// layout; the uniform holds the same): every texel read and every cell of the pyramid walks
/// branches on it, and a constant folds those branches away where a uniform leaves them to run.
#ifdef DEPTHRELIEF_CLAMP
const RELIEF_ADDRESSING: u32 = 1u;
#else
const RELIEF_ADDRESSING: u32 = 0u;
#endif

/// The trace of the method the key's shader def selects (`trace_method`, generated from the
/// method registry by `depthrelief_bevy::shaders::material_wgsl`). Without the bracket start in
/// the key the depth maps' single bin is compiled alone (as depthrelief-render's BRACKET_START
/// override does). With DEPTHRELIEF_LOD, `trace_method_at` on surface `s`, the pixel's level
/// (the searching methods trace it, the exact ones level 0).
fn run_trace(ray: ViewRay, s: Surface) -> Trace {
    var p = relief.method;
    p.addressing = RELIEF_ADDRESSING;
#ifndef DEPTHRELIEF_BRACKET_START
    p.start_filter = 0u;
#endif
#ifdef DEPTHRELIEF_LOD
    return trace_method_at(ray, p, s);
#else
    return trace_method(ray, p);
#endif
}

/// The relief's shading normal in the tangent frame at hit uv `uv` of a trace of surface `s`:
/// with DEPTHRELIEF_LOD the mean normal of the level the hit lies on (`mean_normal`: the traced
/// level for the searching methods, level 0 for the exact ones, as the CPU's `lod_pixel`
/// shades), else level 0's exact normal. Unit length.
fn relief_normal_t(uv: vec2<f32>, s: Surface) -> vec3<f32> {
#ifdef DEPTHRELIEF_LOD
    var level = 0.0;
    if method_traces_levels() {
        level = s.level;
    }
    return normalize(mean_normal(relief_height, gather_sampler, relief_mean_normals, relief_normal_sampler, level, uv, relief.method.depth_scale, RELIEF_ADDRESSING));
#else
    return tangent_normal(relief_height, gather_sampler, uv, relief.method.depth_scale, RELIEF_ADDRESSING);
#endif
}

fn heat(count: u32) -> vec4<f32> {
    return vec4<f32>(srgb_to_linear(heatmap_color(f32(count) / relief.heatmap_max)), 1.0);
}

/// The unit direction from the view toward `world`: the view's own axis for an orthographic
/// view (a directional light's shadow view), from its position otherwise (as Bevy's
/// `calculate_view`).
fn view_direction(world: vec3<f32>) -> vec3<f32> {
    if view.clip_from_view[3].w == 1.0 {
        return -normalize(vec3<f32>(view.view_from_world[0].z, view.view_from_world[1].z, view.view_from_world[2].z));
    }
    return normalize(world - view.world_position);
}

/// What the view sees of the relief at a fragment of the polygon.
struct ReliefHit {
    /// The view ray in uv space (entry and slope; a zero slope where the view does not enter).
    ray: ViewRay,
    trace: Trace,
    /// The hit's uv.
    uv: vec2<f32>,
    /// The relief's unit world normal at the hit.
    normal: vec3<f32>,
    /// The same in the tangent frame (T along +u, B along +v, N).
    normal_t: vec3<f32>,
    /// The hit's world position.
    world: vec3<f32>,
    /// How far the relief has faded into the polygon (footprint-aware tracing; 0 without):
    /// `uv`, `world` and `trace.hit_d` are already blended toward the polygon's by it, the
    /// shading normal is blended by the caller (toward Bevy's own normal in the main pass).
    fade: f32,
}

/// The relief hit of the view's ray through the fragment at uv and world position `world` of
/// the polygon whose vertex normal and tangent are `world_normal` and `world_tangent`: the one
/// trace the main pass and the prepass (depth, normals, shadow maps) share. Call it first, in
/// uniform control flow (it takes derivatives).
fn relief_hit(uv: vec2<f32>, world: vec3<f32>, world_normal: vec3<f32>, world_tangent: vec4<f32>) -> ReliefHit {
    // World units per uv unit, from derivatives in uniform control flow (before any branch).
    let dw = length(dpdx(world)) + length(dpdy(world));
    let du = length(dpdx(uv)) + length(dpdy(uv));
    let world_per_uv = dw / max(du, 1e-12);
#ifdef DEPTHRELIEF_LOD
    // The pixel's footprint in texels from the quad's own differences of the uv (the CPU
    // reproduces them from neighbouring pixels' entries): its level and fade (`LodParams::lod`).
    let footprint = footprint_texels(dpdxFine(uv), dpdyFine(uv), vec2<f32>(textureDimensions(relief_height)));
    let lod = lod_of(footprint, relief.lod_bias, relief.lod_fade_start, relief.lod_fade_width);
#else
    let lod = Lod(0.0, 0.0);
#endif

    // The tangent frame: T along +u, B along +v. Bevy's tangents (its mikktspace and glTF's)
    // put `w * cross(N, T)` along -v, the "up" of an OpenGL-style normal map with v growing
    // downward, so the trace's +v is the opposite.
    let n = normalize(world_normal);
    let t = normalize(world_tangent.xyz - n * dot(n, world_tangent.xyz));
    let b = -world_tangent.w * cross(n, t);
    let v_world = view_direction(world);
    let v_t = vec3<f32>(dot(v_world, t), dot(v_world, b), dot(v_world, n));

    var h = ReliefHit(ViewRay(uv, vec2<f32>(0.0)), Trace(0.0, 0u, 0u), uv, n, vec3<f32>(0.0, 0.0, 1.0), world, lod.fade);
    if v_t.z < 0.0 {
        let ray = view_ray_from_tangent(uv, normalize(v_t), relief.method.depth_scale);
        h.ray = ray;
        // Faded out: the polygon itself, nothing traced.
        if lod.fade < 1.0 {
#ifdef DEPTHRELIEF_LOD
            let s = surface_at_level(vec2<i32>(textureDimensions(relief_height)), lod.level);
#else
            let s = surface_base();
#endif
            h.trace = run_trace(ray, s);
            h.trace.hit_d = h.trace.hit_d * (1.0 - lod.fade);
            h.uv = ray.entry + ray.slope * h.trace.hit_d;
            let nt = relief_normal_t(h.uv, s);
            h.normal_t = nt;
            h.normal = normalize(t * nt.x + b * nt.y + n * nt.z);
            let dist = h.trace.hit_d * relief.method.depth_scale * world_per_uv / max(-v_t.z, 1e-4);
            h.world = world + v_world * dist;
        }
    }
    return h;
}

/// The shading normal of hit `h` where Bevy's own normal at the polygon (its normal map
/// included) is `bevy_normal`: the relief's, blended into Bevy's by the footprint-aware fade.
fn faded_normal(h: ReliefHit, bevy_normal: vec3<f32>) -> vec3<f32> {
    if h.fade <= 0.0 {
        return h.normal;
    }
    return normalize(h.normal + (bevy_normal - h.normal) * h.fade);
}

/// The view's depth (Bevy's reverse Z) of the world position `world`: clamped to the view's
/// range, except where Bevy emulates unclipped depth for a directional light's shadow view.
fn hit_depth(world: vec3<f32>) -> f32 {
    let clip = view.clip_from_world * vec4<f32>(world, 1.0);
#ifdef UNCLIPPED_DEPTH_ORTHO_EMULATION
    return clip.z / clip.w;
#else
    return clamp(clip.z / clip.w, 0.0, 1.0);
#endif
}

#ifdef PREPASS_PIPELINE

/// The prepass's targets (Bevy's `prepass_io::FragmentOutput`, with the depth always written).
struct ReliefPrepassOutput {
#ifdef NORMAL_PREPASS
    @location(0) normal: vec4<f32>,
#endif
#ifdef MOTION_VECTOR_PREPASS
    @location(1) motion_vector: vec2<f32>,
#endif
#ifdef DEFERRED_PREPASS
    @location(2) deferred: vec4<u32>,
    @location(3) deferred_lighting_pass_id: u32,
#endif
    @builtin(frag_depth) depth: f32,
}

/// The prepass and the shadow passes: the hit's depth, and its normal with a normal prepass
/// (the motion vector is the polygon's). In Bevy's deferred prepass, the G-buffer of
/// `StandardMaterial` at the hit too: its textures read at the hit's uv, the relief's normal;
/// the deferred lighting pass then lights the hit (its position comes from the hit's depth).
@fragment
fn fragment(vertex_output: VertexOutput, @builtin(front_facing) is_front: bool) -> ReliefPrepassOutput {
    var in = vertex_output;
#ifdef DEPTHRELIEF_FLAT_PREPASS
    // The polygon, as Bevy's own prepass holds it (no trace).
    var h = ReliefHit(ViewRay(in.uv, vec2<f32>(0.0)), Trace(0.0, 0u, 0u), in.uv, vec3<f32>(0.0, 0.0, 1.0), vec3<f32>(0.0, 0.0, 1.0), in.world_position.xyz, 0.0);
#ifdef NORMAL_PREPASS_OR_DEFERRED_PREPASS
    h.normal = normalize(in.world_normal);
#endif
#else
    let h = relief_hit(in.uv, in.world_position.xyz, in.world_normal, in.world_tangent);
#endif
    var out: ReliefPrepassOutput;
    out.depth = hit_depth(h.world);
#ifdef NORMAL_PREPASS
    out.normal = vec4<f32>(faded_normal(h, normalize(in.world_normal)) * 0.5 + vec3<f32>(0.5), 1.0);
#endif
#ifdef MOTION_VECTOR_PREPASS
    out.motion_vector = calculate_motion_vector(in.world_position, in.previous_world_position);
#endif
#ifdef DEFERRED_PREPASS
    in.uv = h.uv;
    in.world_position = vec4<f32>(h.world, 1.0);
    var pbr_input = pbr_input_from_standard_material(in, is_front);
    let normal = faded_normal(h, pbr_input.N);
    pbr_input.N = normal;
    pbr_input.world_normal = normal;
    in.world_normal = normal;
    pbr_input.material.base_color = alpha_discard(pbr_input.material, pbr_input.material.base_color);
    let gbuffer = deferred_output(in, pbr_input);
    out.deferred = gbuffer.deferred;
    out.deferred_lighting_pass_id = gbuffer.deferred_lighting_pass_id;
#endif
    return out;
}

#else

struct ReliefOutput {
    @location(0) color: vec4<f32>,
#ifdef DEPTHRELIEF_DEPTH_WRITE
    @builtin(frag_depth) depth: f32,
#endif
}

@fragment
fn fragment(vertex_output: VertexOutput, @builtin(front_facing) is_front: bool) -> ReliefOutput {
    var in = vertex_output;
    let h = relief_hit(in.uv, in.world_position.xyz, in.world_normal, in.world_tangent);

    var out: ReliefOutput;
#ifdef DEPTHRELIEF_DEPTH_WRITE
    out.depth = hit_depth(h.world);
#endif
    // The debug views, compiled only into their own pipeline (DEPTHRELIEF_DEBUG_VIEW): as
    // branches on the uniform in the shaded pipeline they cost a software rasterizer as much
    // as the relief itself.
#ifdef DEPTHRELIEF_DEBUG_VIEW
    if relief.display == DISPLAY_HEIGHT_FETCHES {
        out.color = heat(h.trace.height_fetches);
        return out;
    } else if relief.display == DISPLAY_DEPTHMAP_FETCHES {
        out.color = heat(h.trace.depthmap_fetches);
        return out;
    } else if relief.display == DISPLAY_ALL_FETCHES {
        out.color = heat(h.trace.height_fetches + h.trace.depthmap_fetches);
        return out;
    } else if relief.display == DISPLAY_HIT {
        out.color = vec4<f32>(fract(h.uv), h.trace.hit_d, 1.0);
        return out;
    } else if relief.display == DISPLAY_RAY {
        out.color = f16_round(vec4<f32>(fract(h.ray.entry), h.ray.slope));
        return out;
    } else if relief.display == DISPLAY_NORMAL {
        out.color = vec4<f32>(h.normal_t, 1.0);
        return out;
    } else if relief.display == DISPLAY_RAY_LOW {
        let ray = vec4<f32>(fract(h.ray.entry), h.ray.slope);
        out.color = (ray - f16_round(ray)) * 4096.0;
        return out;
    } else if relief.display == DISPLAY_PREPASS_DEPTH {
#ifdef DEPTH_PREPASS
        out.color = vec4<f32>(prepass_depth(vertex_output.position, 0u), hit_depth(h.world), 0.0, 1.0);
#else
        out.color = vec4<f32>(0.0, hit_depth(h.world), 0.0, 1.0);
#endif
        return out;
    } else if relief.display == DISPLAY_SHADOW {
        // As Bevy's `apply_pbr_lighting` reads it at the hit: the polygon's normal for the
        // normal bias, the view depth of the hit for the cascade.
        let p = vec4<f32>(h.world, 1.0);
        let view_z = dot(vec4<f32>(view.view_from_world[0].z, view.view_from_world[1].z, view.view_from_world[2].z, view.view_from_world[3].z), p);
        let polygon_normal = normalize(in.world_normal);
        var shadow = 1.0;
        if lights.n_directional_lights > 0u {
            if (lights.directional_lights[0].flags & DIRECTIONAL_LIGHT_FLAGS_SHADOWS_ENABLED_BIT) != 0u {
                shadow = fetch_directional_shadow(0u, p, polygon_normal, view_z, in.position.xy);
            }
        } else {
            // Without a directional light: the first point or spot light of the hit's
            // cluster, as Bevy's lighting loops meet it.
            let ranges = unpack_clusterable_object_index_ranges(view_fragment_cluster_index(in.position.xy, view_z, view.clip_from_view[3].w == 1.0));
            if ranges.first_point_light_index_offset < ranges.first_spot_light_index_offset {
                let id = get_clusterable_object_id(ranges.first_point_light_index_offset);
                if (clustered_lights.data[id].flags & POINT_LIGHT_FLAGS_SHADOWS_ENABLED_BIT) != 0u {
                    shadow = fetch_point_shadow(id, p, polygon_normal, in.position.xy);
                }
            } else if ranges.first_spot_light_index_offset < ranges.first_reflection_probe_index_offset {
                let id = get_clusterable_object_id(ranges.first_spot_light_index_offset);
                if (clustered_lights.data[id].flags & POINT_LIGHT_FLAGS_SHADOWS_ENABLED_BIT) != 0u {
                    shadow = fetch_spot_shadow(id, p, polygon_normal, clustered_lights.data[id].shadow_map_near_z, in.position.xy);
                }
            }
        }
        out.color = vec4<f32>(shadow, h.trace.hit_d, 0.0, 1.0);
        return out;
    }
#endif

    // Bevy's PBR at the hit: the material's textures sampled at the hit uv, the relief's
    // normal, the lights and shadow maps evaluated at the hit's world position (the shadow
    // maps hold the relief: the shadow passes trace it from the light), with Bevy's own depth
    // and normal biases keeping the surface from shadowing itself.
    in.uv = h.uv;
    in.world_position = vec4<f32>(h.world, 1.0);
    var pbr_input = pbr_input_from_standard_material(in, is_front);
    pbr_input.N = faded_normal(h, pbr_input.N);
    pbr_input.material.base_color = alpha_discard(pbr_input.material, pbr_input.material.base_color);
    if (pbr_input.material.flags & STANDARD_MATERIAL_FLAGS_UNLIT_BIT) == 0u {
        out.color = apply_pbr_lighting(pbr_input);
    } else {
        out.color = pbr_input.material.base_color;
    }
    out.color = main_pass_post_lighting_processing(pbr_input, out.color);
    return out;
}

#endif
