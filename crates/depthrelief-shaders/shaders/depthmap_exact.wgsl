// depthrelief: depthmap-exact, ours beyond the paper: a safe start from the direction cell's
// and entry block's bound, then the min-pyramid walk with the exact leaf solve. WGSL twin of
// `depthrelief_bake::methods::depthmap_exact` and `depthrelief_bake::baked::safe_start`. Needs
// common.wgsl, depthmap.wgsl, maxmip.wgsl.
//
// The safe starts are a texture_2d_array<u32> laid out as the depth maps (depthmap.wgsl): layer
// j * azimuth + k holds, per entry block, a depth every ray whose direction lies in the cell of
// polar ring j and azimuth bin k reaches in free space.

/// Levels below maxmip's footprint level at which the walk starts. Twin of `START_LEVEL_DROP`.
const START_LEVEL_DROP: u32 = 4u;

/// The level the walk starts at. Twin of `exact_start_level`.
fn exact_start_level(sx: f32, sy: f32, top: u32) -> u32 {
    let level = maxmip_start_level(sx, sy, top);
    if level > START_LEVEL_DROP {
        return level - START_LEVEL_DROP;
    }
    return 0u;
}

/// The direction cell of v: the first of the four bracketing directions. Twin of `safe_cell`.
fn safe_cell(v: vec3<f32>, azimuth: u32, polar: u32) -> u32 {
    return bracket_directions(v, azimuth, polar).x;
}

/// One fetch: the safe start of the ray entering at entry along v. Twin of
/// `SafeStarts::fetch`.
fn fetch_safe_start(starts: texture_2d_array<u32>, entry: vec2<f32>, v: vec3<f32>, azimuth: u32, polar: u32, max_code: f32, addressing: u32) -> f32 {
    return fetch_depth_map(starts, safe_cell(v, azimuth, polar), entry, max_code, addressing);
}

/// depthmap-exact for one ray. Twin of `trace_depthmap_exact`.
fn trace_depthmap_exact(height: texture_2d<f32>, gather_sampler: sampler, pyramid: texture_2d<f32>, starts: texture_2d_array<u32>, ray: ViewRay, depth_scale: f32, max_iterations: u32, azimuth: u32, polar: u32, max_code: f32, addressing: u32) -> Trace {
    let v = ray_tangent_dir(ray, depth_scale);
    let d_start = fetch_safe_start(starts, ray.entry, v, azimuth, polar, max_code, addressing);
    let size = vec2<f32>(textureDimensions(height));
    let level = exact_start_level(ray.slope.x * size.x, ray.slope.y * size.y, textureNumLevels(pyramid) - 1u);
    var t = walk_pyramid(height, gather_sampler, pyramid, ray, 0.0, d_start, 1.0, level, CLIMB_ROOMY, max_iterations, addressing);
    t.depthmap_fetches = t.depthmap_fetches + 1u;
    return t;
}
