// depthrelief: the paper's method (T. Suzuki, "An Accelerated Relief Mapping Using Depth
// Maps"). WGSL twin of `depthrelief_bake::methods::depthmap` and
// `depthrelief_bake::directions`. Needs common.wgsl.
//
// The depth maps are one texture_2d_array<u32> (R8Uint or R16Uint), one layer per sampling
// direction, layer = polar_bin * azimuth + azimuth_bin; polar bin j at theta_j = j * 90 / polar
// degrees (bin 0 is the zenith), azimuth bin k at phi_k = k * 360 / azimuth degrees from +u
// toward +v. A stored code c means depth c / max_code.

const PI: f32 = 3.14159265358979;
const TAU: f32 = 6.28318530717959;
const FRAC_PI_2: f32 = 1.57079632679490;

/// Polar choices: the ring at or nearer the zenith than the view (the paper), or the nearest.
const POLAR_ZENITH_SIDE: u32 = 0u;
const POLAR_NEAREST: u32 = 1u;

/// The layer serving the tangent-space view direction v (v.z < 0). Twin of
/// `Directions::select_with`.
fn select_direction(v: vec3<f32>, azimuth: u32, polar: u32, polar_choice: u32) -> u32 {
    let horizontal = sqrt(v.x * v.x + v.y * v.y);
    let theta = atan2(horizontal, -v.z);
    let t = theta / (FRAC_PI_2 / f32(polar));
    var j = floor(t);
    if polar_choice == POLAR_NEAREST {
        j = round(t);
    }
    let jj = min(u32(max(j, 0.0)), polar - 1u);
    var phi = atan2(v.y, v.x);
    if phi < 0.0 {
        phi = phi + TAU;
    }
    let k = u32(round(phi / (TAU / f32(azimuth)))) % azimuth;
    return jj * azimuth + k;
}

/// Start filters: the one selected direction (the paper), or the shallowest start over the four
/// bracketing directions. Twin of `StartFilter`.
const START_SINGLE: u32 = 0u;
const START_BRACKET: u32 = 1u;

/// The four layers whose directions bracket v: rings floor(theta / dtheta) and the next
/// (clamped), azimuth bins floor(phi / dphi) and the next (wrapping). Twin of
/// `Directions::bracket`.
fn bracket_directions(v: vec3<f32>, azimuth: u32, polar: u32) -> vec4<u32> {
    let horizontal = sqrt(v.x * v.x + v.y * v.y);
    let theta = atan2(horizontal, -v.z);
    let j0 = min(u32(max(floor(theta / (FRAC_PI_2 / f32(polar))), 0.0)), polar - 1u);
    let j1 = min(j0 + 1u, polar - 1u);
    var phi = atan2(v.y, v.x);
    if phi < 0.0 {
        phi = phi + TAU;
    }
    let k0 = u32(max(floor(phi / (TAU / f32(azimuth))), 0.0)) % azimuth;
    let k1 = (k0 + 1u) % azimuth;
    return vec4<u32>(j0 * azimuth + k0, j0 * azimuth + k1, j1 * azimuth + k0, j1 * azimuth + k1);
}

/// The unit direction of a layer, pointing into the relief. Twin of `Directions::tangent_dir`.
fn direction_of_layer(layer: u32, azimuth: u32, polar: u32) -> vec3<f32> {
    let j = layer / azimuth;
    let k = layer % azimuth;
    let theta = f32(j) * FRAC_PI_2 / f32(polar);
    let phi = f32(k) * TAU / f32(azimuth);
    return vec3<f32>(sin(theta) * cos(phi), sin(theta) * sin(phi), -cos(theta));
}

/// One depth-map fetch: the stored depth of a layer at uv, nearest texel. Twin of
/// `DepthMapSet::fetch`.
fn fetch_depth_map(maps: texture_2d_array<u32>, layer: u32, uv: vec2<f32>, max_code: f32, addressing: u32) -> f32 {
    let r = i32(textureDimensions(maps).x);
    let x = address(i32(floor(uv.x * f32(r))), r, addressing);
    let y = address(i32(floor(uv.y * f32(r))), r, addressing);
    return f32(textureLoad(maps, vec2<i32>(x, y), i32(layer), 0).r) / max_code;
}

/// Eq. 1: the depth of the projection onto the view ray of the stored hit at depth h along the
/// sampled direction s (both unit, into the relief). Twin of `depthmap_start`.
fn depthmap_start(h: f32, s: vec3<f32>, v: vec3<f32>) -> f32 {
    return clamp(h * dot(s, v) * v.z / s.z, 0.0, 1.0);
}

/// START_BRACKET: the shallowest eq. 1 start over the four bracketing directions. Twin of
/// `bracket_start`.
fn bracket_start(maps: texture_2d_array<u32>, entry: vec2<f32>, v: vec3<f32>, azimuth: u32, polar: u32, max_code: f32, addressing: u32) -> f32 {
    let layers = bracket_directions(v, azimuth, polar);
    var d = 1.0;
    for (var i = 0u; i < 4u; i = i + 1u) {
        let s = direction_of_layer(layers[i], azimuth, polar);
        d = min(d, depthmap_start(fetch_depth_map(maps, layers[i], entry, max_code, addressing), s, v));
    }
    return d;
}

/// The start of a ray from the depth maps (eq. 1 of the selected direction, or the shallowest
/// of the bracket). Twin of `start_of`.
fn start_of(maps: texture_2d_array<u32>, ray: ViewRay, depth_scale: f32, azimuth: u32, polar: u32, polar_choice: u32, start_filter: u32, max_code: f32, addressing: u32) -> f32 {
    let v = ray_tangent_dir(ray, depth_scale);
    if start_filter == START_BRACKET {
        return bracket_start(maps, ray.entry, v, azimuth, polar, max_code, addressing);
    }
    let layer = select_direction(v, azimuth, polar, polar_choice);
    let s = direction_of_layer(layer, azimuth, polar);
    let h = fetch_depth_map(maps, layer, ray.entry, max_code, addressing);
    return depthmap_start(h, s, v);
}

/// Depth-map fetches of a start: 4 with the bracket, else 1.
fn start_fetches(start_filter: u32) -> u32 {
    if start_filter == START_BRACKET {
        return 4u;
    }
    return 1u;
}

/// The depth-map method for one ray. Twin of `trace_depthmap`.
/// grid_aligned: march forward on relief's sample grid (false: from d_P, the paper).
/// start_filter: START_SINGLE (the paper) or START_BRACKET.
fn trace_depthmap(height: texture_2d<f32>, gather_sampler: sampler, maps: texture_2d_array<u32>, ray: ViewRay, depth_scale: f32, linear_steps: u32, binary_steps: u32, azimuth: u32, polar: u32, polar_choice: u32, grid_aligned: bool, start_filter: u32, max_code: f32, addressing: u32) -> Trace {
    return trace_depthmap_at(height, height, gather_sampler, surface_base(), maps, ray, depth_scale, linear_steps, binary_steps, azimuth, polar, polar_choice, grid_aligned, start_filter, max_code, addressing);
}

/// The depth-map method on surface s (lod.wgsl): the same start, the linear steps scaled to the
/// level. Twin of `trace_depthmap_at`.
fn trace_depthmap_at(height: texture_2d<f32>, mips: texture_2d<f32>, gather_sampler: sampler, s: Surface, maps: texture_2d_array<u32>, ray: ViewRay, depth_scale: f32, linear_steps: u32, binary_steps: u32, azimuth: u32, polar: u32, polar_choice: u32, grid_aligned: bool, start_filter: u32, max_code: f32, addressing: u32) -> Trace {
    let d_start = start_of(maps, ray, depth_scale, azimuth, polar, polar_choice, start_filter, max_code, addressing);
    let map_fetches = start_fetches(start_filter);
    var count = 0u;
    let start_inside = d_start > 0.0 && is_inside_at(height, mips, gather_sampler, s, ray, d_start, addressing, &count);
    let bracket = search_from_at(height, mips, gather_sampler, s, ray, d_start, start_inside, lod_steps(linear_steps, s.level), grid_aligned, addressing, &count);
    let hit_d = binary_search_at(height, mips, gather_sampler, s, ray, bracket.x, bracket.y, lod_binary(binary_steps, s.level), addressing, &count);
    return Trace(hit_d, count, map_fetches);
}
