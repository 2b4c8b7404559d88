// depthrelief: relief mapping (Policarpo, Oliveira, Comba 2005). WGSL twin of
// `depthrelief_bake::methods::relief`. Needs common.wgsl.

/// Relief mapping of one ray: samples at depths k / linear_steps until the first solid one, then
/// binary_steps halvings. Twin of `trace_relief`.
fn trace_relief(height: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, linear_steps: u32, binary_steps: u32, addressing: u32) -> Trace {
    return trace_relief_at(height, height, gather_sampler, surface_base(), ray, linear_steps, binary_steps, addressing);
}

/// Relief mapping on surface s (lod.wgsl), the linear steps scaled to its level. Twin of
/// `trace_relief_at`.
fn trace_relief_at(height: texture_2d<f32>, mips: texture_2d<f32>, gather_sampler: sampler, s: Surface, ray: ViewRay, linear_steps: u32, binary_steps: u32, addressing: u32) -> Trace {
    var count = 0u;
    let step = 1.0 / f32(lod_steps(linear_steps, s.level));
    let bracket = linear_search_at(height, mips, gather_sampler, s, ray, 0.0, step, addressing, &count);
    let hit_d = binary_search_at(height, mips, gather_sampler, s, ray, bracket.x, bracket.y, lod_binary(binary_steps, s.level), addressing, &count);
    return Trace(hit_d, count, 0u);
}
