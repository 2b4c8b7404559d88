// depthrelief: the heatmap colour ramp. The table HEATMAP_STOPS (sRGB) is not written here: it
// is generated from `depthrelief_bake::heatmap::HEATMAP_STOPS` (the one table) and prepended by
// `depthrelief_render::shaders`, so the CPU and GPU heatmaps are the same picture.

/// The ramp at t in [0, 1] as sRGB. Twin of `heatmap_color_f32`.
fn heatmap_color(t_in: f32) -> vec3<f32> {
    let t = clamp(t_in, 0.0, 1.0);
    let x = t * f32(HEATMAP_STOP_COUNT - 1u);
    let i = min(u32(floor(x)), HEATMAP_STOP_COUNT - 2u);
    let f = x - f32(i);
    let a = HEATMAP_STOPS[i];
    let b = HEATMAP_STOPS[i + 1u];
    return a + (b - a) * f;
}

/// sRGB component to linear (for an sRGB render target).
fn srgb_to_linear(c: vec3<f32>) -> vec3<f32> {
    let lo = c / 12.92;
    let hi = pow((c + 0.055) / 1.055, vec3<f32>(2.4));
    return select(hi, lo, c <= vec3<f32>(0.04045));
}
