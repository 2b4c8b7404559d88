// depthrelief: shading of a relief hit. WGSL twin of `depthrelief_bake::shade`. Needs
// common.wgsl.

const AMBIENT: f32 = 0.12;
const AO_AMBIENT: f32 = 0.35;
const ALBEDO_TOP: f32 = 0.78;
const ALBEDO_DEPTH_DARKENING: f32 = 0.4;

/// The unit tangent-space normal (z out of the surface) of the relief at uv: the exact
/// gradient of the bilinear cell that contains uv (its four texels, one fetch's worth, not
/// counted). Twin of `tangent_normal`.
fn tangent_normal(height: texture_2d<f32>, gather_sampler: sampler, uv: vec2<f32>, depth_scale: f32, addressing: u32) -> vec3<f32> {
    let g = sample_height_gradient(height, gather_sampler, uv, addressing);
    return normalize(vec3<f32>(depth_scale * g.y, depth_scale * g.z, 1.0));
}

/// Linear albedo at a depth. Twin of `albedo`.
fn albedo(depth: f32) -> vec3<f32> {
    let g = ALBEDO_TOP * (1.0 - ALBEDO_DEPTH_DARKENING * clamp(depth, 0.0, 1.0));
    return vec3<f32>(g, g, g);
}

/// Lambert plus ambient, the direct light faded out toward the macro surface's horizon.
/// Twin of `shade`. Linear RGB.
fn shade(albedo_rgb: vec3<f32>, normal_t: vec3<f32>, light_t: vec3<f32>) -> vec3<f32> {
    return shade_with(albedo_rgb, normal_t, light_t, 1.0, 1.0, AMBIENT);
}

/// shade with a shadow verdict (lit 1 or 0) and an ambient accessibility ao in [0, 1]:
/// albedo * (ambient * ao + (1 - ambient) * max(n.l, 0) * horizon * lit). Twin of `shade_with`.
fn shade_with(albedo_rgb: vec3<f32>, normal_t: vec3<f32>, light_t: vec3<f32>, lit: f32, ao: f32, ambient: f32) -> vec3<f32> {
    let l = normalize(light_t);
    let n = normalize(normal_t);
    let horizon = clamp(10.0 * l.z, 0.0, 1.0);
    let k = ambient * ao + (1.0 - ambient) * max(dot(n, l), 0.0) * horizon * lit;
    return albedo_rgb * k;
}
