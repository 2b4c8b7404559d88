// depthrelief: self-shadows of the relief from the depth maps (paper 4.1). WGSL twin of
// `depthrelief_bake::shadow` (same names, same f32 arithmetic). Needs common.wgsl,
// depthmap.wgsl, maxmip.wgsl and depthmap_exact.wgsl.
//
// The light ray leaves the hit X = (hit_uv, hit_d) toward the light with
// light_slope = depth_scale * L.xy / L.z (L the unit tangent-space direction toward the light):
// its point at depth d' <= hit_d is hit_uv + light_slope * (hit_d - d'). Seen from the light it
// enters the reference plane at C = hit_uv + light_slope * hit_d with slope -light_slope. X is
// lit when no sample of the light ray shallower than hit_d - tolerance is solid.

const SHADOW_TOLERANCE: f32 = 0.02;
const LIGHT_MIN_Z: f32 = 0.01;

/// Shadow modes (ReliefUniforms::shadow_mode): off, the paper's depth-map test, relief
/// mapping's march, ours (the safe start and the exact pyramid walk). (The exact test is CPU
/// only.)
const SHADOW_OFF: u32 = 0u;
const SHADOW_DEPTHMAP: u32 = 1u;
const SHADOW_RELIEF: u32 = 2u;
const SHADOW_DEPTHMAP_EXACT: u32 = 3u;
/// The most walk iterations of shadow_depthmap_exact. Twin of `SHADOW_MAX_ITERATIONS`.
const SHADOW_MAX_ITERATIONS: u32 = 4096u;

/// The verdict and what it cost (the shadow ray's own fetches).
struct ShadowTrace {
    lit: bool,
    height_fetches: u32,
    depthmap_fetches: u32,
}

/// The light slope of a tangent-space direction toward the light; valid false where the
/// normalised L.z is below LIGHT_MIN_Z (no test: shadowed). Twin of `light_slope`.
struct LightSlope {
    slope: vec2<f32>,
    valid: bool,
}

fn light_slope(light_t: vec3<f32>, depth_scale: f32) -> LightSlope {
    let len = length(light_t);
    if !(len > 0.0) {
        return LightSlope(vec2<f32>(0.0), false);
    }
    let l = light_t / len;
    if !(l.z >= LIGHT_MIN_Z) {
        return LightSlope(vec2<f32>(0.0), false);
    }
    return LightSlope(depth_scale * l.xy / l.z, true);
}

/// The light ray seen from the light. Twin of `shadow_ray`.
fn shadow_ray(hit_uv: vec2<f32>, hit_d: f32, slope: vec2<f32>) -> ViewRay {
    return ViewRay(hit_uv + slope * hit_d, -slope);
}

/// Samples d_from, d_from + step, ... while shallower than d_end, then d_end; depth <= 0 is
/// free without a fetch. true: every sample free (lit). Twin of `shadow_march`.
fn shadow_march(height: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, d_from: f32, d_end: f32, step: f32, addressing: u32, count: ptr<function, u32>) -> bool {
    var d = d_from;
    loop {
        let last = d >= d_end;
        var s = d;
        if last {
            s = d_end;
        }
        if s > 0.0 && is_inside(height, gather_sampler, ray, s, addressing, count) {
            return false;
        }
        if last {
            return true;
        }
        d = d + step;
    }
    return true;
}

/// Relief mapping's shadow test: samples k / linear_steps from the light ray's entry. Twin of
/// `shadow_relief`.
fn shadow_relief(height: texture_2d<f32>, gather_sampler: sampler, hit_uv: vec2<f32>, hit_d: f32, slope: vec2<f32>, linear_steps: u32, tolerance: f32, addressing: u32) -> ShadowTrace {
    let ray = shadow_ray(hit_uv, hit_d, slope);
    var count = 0u;
    let step = 1.0 / f32(linear_steps);
    let lit = shadow_march(height, gather_sampler, ray, step, hit_d - tolerance, step, addressing, &count);
    return ShadowTrace(lit, count, 0u);
}

/// The paper's shadow test: the light ray's direction bin, its stored depth at the entry, eq. 1,
/// then the march from the start toward the hit. Twin of `shadow_depthmap`.
fn shadow_depthmap(height: texture_2d<f32>, gather_sampler: sampler, maps: texture_2d_array<u32>, hit_uv: vec2<f32>, hit_d: f32, slope: vec2<f32>, depth_scale: f32, linear_steps: u32, tolerance: f32, azimuth: u32, polar: u32, polar_choice: u32, max_code: f32, addressing: u32) -> ShadowTrace {
    let ray = shadow_ray(hit_uv, hit_d, slope);
    let v = ray_tangent_dir(ray, depth_scale);
    let layer = select_direction(v, azimuth, polar, polar_choice);
    let s = direction_of_layer(layer, azimuth, polar);
    let h = fetch_depth_map(maps, layer, ray.entry, max_code, addressing);
    let d_start = depthmap_start(h, s, v);
    var count = 0u;
    let step = 1.0 / f32(linear_steps);
    let lit = shadow_march(height, gather_sampler, ray, d_start, hit_d - tolerance, step, addressing, &count);
    return ShadowTrace(lit, count, 1u);
}

/// Ours: the light ray's safe start (one fetch), then the pyramid walk of depthmap-exact up to
/// hit_d - tolerance; lit when it finds no hit before. Twin of `shadow_depthmap_exact`.
fn shadow_depthmap_exact(height: texture_2d<f32>, gather_sampler: sampler, pyramid: texture_2d<f32>, starts: texture_2d_array<u32>, hit_uv: vec2<f32>, hit_d: f32, slope: vec2<f32>, depth_scale: f32, tolerance: f32, azimuth: u32, polar: u32, max_code: f32, addressing: u32) -> ShadowTrace {
    let ray = shadow_ray(hit_uv, hit_d, slope);
    let d_end = hit_d - tolerance;
    if d_end <= 0.0 {
        return ShadowTrace(true, 0u, 0u);
    }
    let v = ray_tangent_dir(ray, depth_scale);
    let d_start = fetch_safe_start(starts, ray.entry, v, azimuth, polar, max_code, addressing);
    if d_start >= d_end {
        return ShadowTrace(true, 0u, 1u);
    }
    let size = vec2<f32>(textureDimensions(height));
    let level = exact_start_level(ray.slope.x * size.x, ray.slope.y * size.y, textureNumLevels(pyramid) - 1u);
    let t = walk_pyramid(height, gather_sampler, pyramid, ray, 0.0, d_start, d_end, level, CLIMB_ROOMY, SHADOW_MAX_ITERATIONS, addressing);
    return ShadowTrace(t.hit_d >= d_end, t.height_fetches, t.depthmap_fetches + 1u);
}
