// depthrelief: parallax occlusion mapping as Bevy ships it (`parallaxed_uv`, occlusion mode).
// WGSL twin of `depthrelief_bake::methods::pom`. Needs common.wgsl.

/// POM of one ray. Twin of `trace_pom`.
fn trace_pom(height: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, depth_scale: f32, max_layers: f32, addressing: u32) -> Trace {
    return trace_pom_at(height, height, gather_sampler, surface_base(), ray, depth_scale, max_layers, addressing);
}

/// POM on surface s (lod.wgsl), its layers scaled to the level. Twin of `trace_pom_at`.
fn trace_pom_at(height: texture_2d<f32>, mips: texture_2d<f32>, gather_sampler: sampler, s: Surface, ray: ViewRay, depth_scale: f32, max_layers_in: f32, addressing: u32) -> Trace {
    var count = 0u;
    let view_steepness = abs(ray_tangent_dir(ray, depth_scale).z);
    let max_layers = pom_lod_layers(max_layers_in, s.level);
    let layer_count = max_layers + (1.0 - max_layers) * view_steepness;
    let layer_depth = 1.0 / layer_count;
    var current_layer_depth = 0.0;
    var texture_depth = fetch_height_at(height, mips, gather_sampler, s, ray, 0.0, addressing, &count);
    var i = 0i;
    while texture_depth > current_layer_depth && i <= i32(layer_count) {
        current_layer_depth = current_layer_depth + layer_depth;
        texture_depth = fetch_height_at(height, mips, gather_sampler, s, ray, current_layer_depth, addressing, &count);
        i = i + 1i;
    }
    let previous_layer_depth = current_layer_depth - layer_depth;
    let next_depth = texture_depth - current_layer_depth;
    let previous_depth = fetch_height_at(height, mips, gather_sampler, s, ray, previous_layer_depth, addressing, &count) - previous_layer_depth;
    let denom = next_depth - previous_depth;
    var weight = 0.0;
    if denom != 0.0 {
        weight = next_depth / denom;
    }
    let hit_d = current_layer_depth + (previous_layer_depth - current_layer_depth) * weight;
    return Trace(clamp(hit_d, 0.0, 1.0), count, 0u);
}
