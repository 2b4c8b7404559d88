// depthrelief-bevy: the fragment shader of `DepthReliefMaterial`
// (`ExtendedMaterial<StandardMaterial, DepthReliefExtension>`). It finds the relief hit with
// one of depthrelief's methods (imported from `depthrelief::library`: the WGSL of
// depthrelief-shaders, which depthrelief-render draws with too), moves the fragment there (uv, normal, world position, optionally depth)
// and hands it to Bevy's own PBR: lights, shadows of other objects, fog and tonemapping keep
// working.
//
// The method is a pipeline key: one of the shader defs DEPTHRELIEF_RELIEF, DEPTHRELIEF_POM,
// DEPTHRELIEF_DEPTHMAP, DEPTHRELIEF_MAXMIP, DEPTHRELIEF_DEPTHMAP_EXACT, DEPTHRELIEF_CONE,
// DEPTHRELIEF_RELAXED_CONE, DEPTHRELIEF_EXACT (`depthrelief_bevy::method_shader_def`, named
// after the method registry); DEPTHRELIEF_DEPTH_WRITE adds frag_depth,
// DEPTHRELIEF_BRACKET_START compiles the depth maps' bracket start.
// Needs vertex normals, uvs and tangents (`Mesh::generate_tangents`).

#import bevy_pbr::{
    pbr_fragment::pbr_input_from_standard_material,
    pbr_functions::alpha_discard,
    forward_io::VertexOutput,
    pbr_functions::{apply_pbr_lighting, main_pass_post_lighting_processing},
    pbr_types::STANDARD_MATERIAL_FLAGS_UNLIT_BIT,
    mesh_view_bindings::view,
}
#import depthrelief::library::{
    ViewRay, Trace, MethodUniforms, view_ray_from_tangent, tangent_normal, heatmap_color,
    srgb_to_linear,
}

/// WGSL twin of `depthrelief_bevy::DepthReliefUniform` (the same 80 bytes: its first 16 fields
/// are `MethodUniforms`'s, in its order).
struct DepthReliefUniform {
    method: MethodUniforms,
    display: u32,
    heatmap_max: f32,
    _pad0: u32,
    _pad1: u32,
}

/// Display modes (`depthrelief_bevy::ReliefDisplay`): Bevy's PBR at the hit, the heatmap of the
/// height fetches, of the depth-map fetches, of both, and the hit record (fract(u), fract(v),
/// d, 1) for tests and tools.
const DISPLAY_SHADED: u32 = 0u;
const DISPLAY_HEIGHT_FETCHES: u32 = 1u;
const DISPLAY_DEPTHMAP_FETCHES: u32 = 2u;
const DISPLAY_ALL_FETCHES: u32 = 3u;
const DISPLAY_HIT: u32 = 4u;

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

/// The trace of the method the key's shader def selects (`trace_method`, generated from the
/// method registry by `depthrelief_bevy::shaders::material_wgsl`). Without the bracket start in
/// the key the depth maps' single bin is compiled alone (as depthrelief-render's BRACKET_START
/// override does).
fn run_trace(ray: ViewRay) -> Trace {
    var p = relief.method;
#ifndef DEPTHRELIEF_BRACKET_START
    p.start_filter = 0u;
#endif
    return trace_method(ray, p);
}

struct ReliefOutput {
    @location(0) color: vec4<f32>,
#ifdef DEPTHRELIEF_DEPTH_WRITE
    @builtin(frag_depth) depth: f32,
#endif
}

fn heat(count: u32) -> vec4<f32> {
    return vec4<f32>(srgb_to_linear(heatmap_color(f32(count) / relief.heatmap_max)), 1.0);
}

@fragment
fn fragment(vertex_output: VertexOutput, @builtin(front_facing) is_front: bool) -> ReliefOutput {
    var in = vertex_output;
    // World units per uv unit, from derivatives in uniform control flow (before any branch).
    let dw = length(dpdx(in.world_position.xyz)) + length(dpdy(in.world_position.xyz));
    let du = length(dpdx(in.uv)) + length(dpdy(in.uv));
    let world_per_uv = dw / max(du, 1e-12);

    // The tangent frame: T along +u, B = sign * cross(N, T) along +v (mikktspace, as Bevy's
    // normal mapping and depthrelief-render use it).
    let n = normalize(in.world_normal);
    let t = normalize(in.world_tangent.xyz - n * dot(n, in.world_tangent.xyz));
    let b = in.world_tangent.w * cross(n, t);
    let v_world = normalize(in.world_position.xyz - view.world_position);
    let v_t = vec3<f32>(dot(v_world, t), dot(v_world, b), dot(v_world, n));

    var trace = Trace(0.0, 0u, 0u);
    var hit_uv = in.uv;
    var normal_world = n;
    var world_hit = in.world_position.xyz;
    if v_t.z < 0.0 {
        let ray = view_ray_from_tangent(in.uv, normalize(v_t), relief.method.depth_scale);
        trace = run_trace(ray);
        hit_uv = ray.entry + ray.slope * trace.hit_d;
        let nt = tangent_normal(relief_height, gather_sampler, hit_uv, relief.method.depth_scale, relief.method.addressing);
        normal_world = normalize(t * nt.x + b * nt.y + n * nt.z);
        let dist = trace.hit_d * relief.method.depth_scale * world_per_uv / max(-v_t.z, 1e-4);
        world_hit = in.world_position.xyz + v_world * dist;
    }

    var out: ReliefOutput;
#ifdef DEPTHRELIEF_DEPTH_WRITE
    let clip = view.clip_from_world * vec4<f32>(world_hit, 1.0);
    out.depth = clamp(clip.z / clip.w, 0.0, 1.0);
#endif
    if relief.display == DISPLAY_HEIGHT_FETCHES {
        out.color = heat(trace.height_fetches);
        return out;
    } else if relief.display == DISPLAY_DEPTHMAP_FETCHES {
        out.color = heat(trace.depthmap_fetches);
        return out;
    } else if relief.display == DISPLAY_ALL_FETCHES {
        out.color = heat(trace.height_fetches + trace.depthmap_fetches);
        return out;
    } else if relief.display == DISPLAY_HIT {
        out.color = vec4<f32>(fract(hit_uv), trace.hit_d, 1.0);
        return out;
    }

    // Bevy's PBR at the hit: the material's textures sampled at the hit uv, the relief's
    // normal. Lights and shadow maps are evaluated at the polygon, not at the hit: the shadow
    // maps hold the flat polygon (the prepass has no relief), so a point below it would
    // shadow itself.
    in.uv = hit_uv;
    var pbr_input = pbr_input_from_standard_material(in, is_front);
    pbr_input.N = normal_world;
    pbr_input.material.base_color = alpha_discard(pbr_input.material, pbr_input.material.base_color);
    if (pbr_input.material.flags & STANDARD_MATERIAL_FLAGS_UNLIT_BIT) == 0u {
        out.color = apply_pbr_lighting(pbr_input);
    } else {
        out.color = pbr_input.material.base_color;
    }
    out.color = main_pass_post_lighting_processing(pbr_input, out.color);
    return out;
}
