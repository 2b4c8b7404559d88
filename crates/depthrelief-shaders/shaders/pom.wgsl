// depthrelief: parallax occlusion mapping as Bevy ships it (`parallaxed_uv`, occlusion mode).
// WGSL twin of `depthrelief_bake::methods::pom`. Needs common.wgsl.

/// POM of one ray. Twin of `trace_pom`.
fn trace_pom(height: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, depth_scale: f32, max_layers: f32, addressing: u32) -> Trace {
    var count = 0u;
    let view_steepness = abs(ray_tangent_dir(ray, depth_scale).z);
    let layer_count = max_layers + (1.0 - max_layers) * view_steepness;
    let layer_depth = 1.0 / layer_count;
    var current_layer_depth = 0.0;
    var texture_depth = fetch_height(height, gather_sampler, ray, 0.0, addressing, &count);
    var i = 0i;
    while texture_depth > current_layer_depth && i <= i32(layer_count) {
        current_layer_depth = current_layer_depth + layer_depth;
        texture_depth = fetch_height(height, gather_sampler, ray, current_layer_depth, addressing, &count);
        i = i + 1i;
    }
    let previous_layer_depth = current_layer_depth - layer_depth;
    let next_depth = texture_depth - current_layer_depth;
    let previous_depth = fetch_height(height, gather_sampler, ray, previous_layer_depth, addressing, &count) - previous_layer_depth;
    let denom = next_depth - previous_depth;
    var weight = 0.0;
    if denom != 0.0 {
        weight = next_depth / denom;
    }
    let hit_d = current_layer_depth + (previous_layer_depth - current_layer_depth) * weight;
    return Trace(clamp(hit_d, 0.0, 1.0), count, 0u);
}
