// depthrelief: ambient occlusion of the relief from the depth maps (paper 4.2). WGSL twin of
// `depthrelief_bake::ao` (same names). Needs common.wgsl, depthmap.wgsl and shadow.wgsl (with what it needs).
//
// Accessibility A_p = 1/pi * integral over the hemisphere about the reference plane's normal of
// V(p, w) (N . w) dw, in [0, 1] (1 = open). p is seen from the baked direction s when the ray
// along s through p, entering at C = p_uv - slope_s * p_d, first hits no shallower than
// p_d - tolerance: the stored depth at C says so at once when it is not shallower; otherwise
// the march of the shadow test from the stored depth toward p decides.

const AO_TOLERANCE: f32 = 0.02;

/// AO modes (ReliefUniforms::ao_mode): off, at run time from a subset of the baked directions,
/// from the baked AO texture. (The exact reference is CPU only.)
const AO_OFF: u32 = 0u;
const AO_RUNTIME: u32 = 1u;
const AO_BAKED: u32 = 2u;

/// The accessibility and what it cost: height fetches of the marches, and depth-map fetches
/// (run time) or AO-texture fetches (baked).
struct AoTrace {
    ao: f32,
    height_fetches: u32,
    map_fetches: u32,
}

/// The baked ring serving band i of `rings` (equal cosine weight): nearest the band's median
/// angle. Twin of `ao_band_ring`.
fn ao_band_ring(polar: u32, rings: u32, i: u32) -> u32 {
    let median = asin(sqrt((f32(i) + 0.5) / f32(rings)));
    let j = round(median / (FRAC_PI_2 / f32(polar)));
    return min(u32(max(j, 0.0)), polar - 1u);
}

/// Layer of sample m of band i: every azimuth_stride-th azimuth, odd bands shifted by half a
/// stride. Twin of `ao_band_layer`.
fn ao_band_layer(azimuth: u32, polar: u32, rings: u32, azimuth_stride: u32, i: u32, m: u32) -> u32 {
    let j = ao_band_ring(polar, rings, i);
    let k = (m * azimuth_stride + (i % 2u) * (azimuth_stride / 2u)) % azimuth;
    return j * azimuth + k;
}

/// The slope of a layer's direction for a relief depth_scale deep. Twin of `layer_slope`.
fn layer_slope(layer: u32, azimuth: u32, polar: u32, depth_scale: f32) -> vec2<f32> {
    let s = direction_of_layer(layer, azimuth, polar);
    return depth_scale * s.xy / -s.z;
}

/// One visibility test (one depth-map fetch, plus the march's height fetches in `count`).
/// Twin of `ao_visible`.
fn ao_visible(height: texture_2d<f32>, gather_sampler: sampler, maps: texture_2d_array<u32>, layer: u32, slope: vec2<f32>, p_uv: vec2<f32>, p_d: f32, tolerance: f32, linear_steps: u32, max_code: f32, addressing: u32, count: ptr<function, u32>) -> bool {
    let c = p_uv - slope * p_d;
    let h = fetch_depth_map(maps, layer, c, max_code, addressing);
    let d_end = p_d - tolerance;
    if h >= d_end {
        return true;
    }
    let ray = ViewRay(c, slope);
    return shadow_march(height, gather_sampler, ray, h, d_end, 1.0 / f32(linear_steps), addressing, count);
}

/// The run-time form: the share of the subset's directions (rings bands x azimuth /
/// azimuth_stride, equal weights) p is seen from. Twin of `ao_runtime`.
fn ao_runtime(height: texture_2d<f32>, gather_sampler: sampler, maps: texture_2d_array<u32>, p_uv: vec2<f32>, p_d: f32, depth_scale: f32, rings: u32, azimuth_stride: u32, tolerance: f32, linear_steps: u32, azimuth: u32, polar: u32, max_code: f32, addressing: u32) -> AoTrace {
    let per_ring = azimuth / azimuth_stride;
    let weight = 1.0 / f32(rings * per_ring);
    var ao = 0.0;
    var count = 0u;
    for (var i = 0u; i < rings; i = i + 1u) {
        for (var m = 0u; m < per_ring; m = m + 1u) {
            let layer = ao_band_layer(azimuth, polar, rings, azimuth_stride, i, m);
            let slope = layer_slope(layer, azimuth, polar, depth_scale);
            if ao_visible(height, gather_sampler, maps, layer, slope, p_uv, p_d, tolerance, linear_steps, max_code, addressing, &count) {
                ao = ao + weight;
            }
        }
    }
    return AoTrace(clamp(ao, 0.0, 1.0), count, rings * per_ring);
}

/// The baked form: one bilinear fetch of the AO texture at uv. Twin of `BakedAo::sample`.
fn ao_baked(ao_map: texture_2d<f32>, gather_sampler: sampler, uv: vec2<f32>, addressing: u32) -> AoTrace {
    return AoTrace(sample_height(ao_map, gather_sampler, uv, addressing), 0u, 1u);
}
