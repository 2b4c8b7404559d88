// depthrelief: every method behind one parameter struct, the way an engine calls it from its own
// fragment shader. WGSL twin of `depthrelief_shaders::MethodUniforms` and of
// `depthrelief_shaders::MethodUniforms::new`'s mapping. Needs common.wgsl, relief.wgsl,
// pom.wgsl, depthmap.wgsl, maxmip.wgsl, depthmap_exact.wgsl, cone.wgsl, lod.wgsl.
//
//     let ray = view_ray_from_tangent(uv, v_tangent, p.depth_scale);
//     let t = method_depthmap(height, gather_sampler, maps, ray, p);
//     let parallaxed_uv = ray.entry + ray.slope * t.hit_d;

/// The parameters of every method and the layout of the baked data they read, in one
/// host-shareable struct (16 scalars, 64 bytes). WGSL twin of
/// `depthrelief_shaders::MethodUniforms` (same fields, same order); the Rust side fills it from a
/// `Method` and its baked data, so a shader never decodes a method's parameters itself.
struct MethodUniforms {
    /// Relief depth in uv units.
    depth_scale: f32,
    /// Linear search steps over the full depth (relief, depthmap).
    linear_steps: u32,
    /// Binary search halvings (relief, depthmap, both cone kinds).
    binary_steps: u32,
    /// POM layers at grazing incidence.
    pom_max_layers: f32,
    /// Azimuth bins of the depth maps and the safe starts.
    dirs_azimuth: u32,
    /// Polar bins of the depth maps and the safe starts.
    dirs_polar: u32,
    /// 0: the paper's zenith-side polar choice, 1: nearest.
    polar_choice: u32,
    /// Largest code of the depth maps (255 or 65535).
    map_max_code: f32,
    /// ADDRESS_WRAP or ADDRESS_CLAMP.
    addressing: u32,
    /// 1: the depth-map march on relief's sample grid.
    grid_aligned: u32,
    /// START_SINGLE or START_BRACKET.
    start_filter: u32,
    /// Iteration cap of the pyramid walks (maxmip, depthmap-exact).
    max_iterations: u32,
    /// Cone steps (both cone kinds).
    cone_steps: u32,
    /// 1: Bán et al.'s minimum step (both cone kinds).
    cone_min_step: u32,
    /// Largest code of the safe starts.
    safe_max_code: f32,
    /// Linear steps of the dense march that stands in for the exact intersector.
    reference_steps: u32,
}

/// Relief mapping (`trace_relief`) with the parameters of `p`.
fn method_relief(height: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, p: MethodUniforms) -> Trace {
    return trace_relief(height, gather_sampler, ray, p.linear_steps, p.binary_steps, p.addressing);
}

/// Parallax occlusion mapping (`trace_pom`) with the parameters of `p`.
fn method_pom(height: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, p: MethodUniforms) -> Trace {
    return trace_pom(height, gather_sampler, ray, p.depth_scale, p.pom_max_layers, p.addressing);
}

/// The paper's depth-map method (`trace_depthmap`) with the parameters of `p`.
fn method_depthmap(height: texture_2d<f32>, gather_sampler: sampler, maps: texture_2d_array<u32>, ray: ViewRay, p: MethodUniforms) -> Trace {
    return trace_depthmap(height, gather_sampler, maps, ray, p.depth_scale, p.linear_steps, p.binary_steps, p.dirs_azimuth, p.dirs_polar, p.polar_choice, p.grid_aligned != 0u, p.start_filter, p.map_max_code, p.addressing);
}

/// Ours, exact at every view (`trace_depthmap_exact`), with the parameters of `p`.
fn method_depthmap_exact(height: texture_2d<f32>, gather_sampler: sampler, pyramid: texture_2d<f32>, starts: texture_2d_array<u32>, ray: ViewRay, p: MethodUniforms) -> Trace {
    return trace_depthmap_exact(height, gather_sampler, pyramid, starts, ray, p.depth_scale, p.max_iterations, p.dirs_azimuth, p.dirs_polar, p.safe_max_code, p.addressing);
}

/// Maximum-mipmap tracing (`trace_maxmip`) with the parameters of `p`.
fn method_maxmip(height: texture_2d<f32>, gather_sampler: sampler, pyramid: texture_2d<f32>, ray: ViewRay, p: MethodUniforms) -> Trace {
    return trace_maxmip(height, gather_sampler, pyramid, ray, p.max_iterations, p.addressing);
}

/// Conservative cone stepping (`trace_cone`) with the parameters of `p`.
fn method_cone(height: texture_2d<f32>, gather_sampler: sampler, cones: texture_2d<f32>, ray: ViewRay, p: MethodUniforms) -> Trace {
    return trace_cone(height, gather_sampler, cones, ray, p.cone_steps, p.binary_steps, p.cone_min_step != 0u, p.addressing);
}

/// Relaxed cone stepping (`trace_relaxed_cone`) with the parameters of `p`.
fn method_relaxed_cone(height: texture_2d<f32>, gather_sampler: sampler, cones: texture_2d<f32>, ray: ViewRay, p: MethodUniforms) -> Trace {
    return trace_relaxed_cone(height, gather_sampler, cones, ray, p.cone_steps, p.binary_steps, p.cone_min_step != 0u, p.addressing);
}

// ---- footprint-aware: the searching methods on a surface of the mean mip chain (lod.wgsl);
// `mips` is the chain's atlas, `s` the pixel's surface (`surface_at_level`). maxmip,
// depthmap-exact and the exact stand-in trace level 0 at every level, as their CPU twins do.

/// `method_relief` on surface s. Twin of `Tracer::trace_at_level` for relief.
fn method_relief_at(height: texture_2d<f32>, mips: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, s: Surface, p: MethodUniforms) -> Trace {
    return trace_relief_at(height, mips, gather_sampler, s, ray, p.linear_steps, p.binary_steps, p.addressing);
}

/// `method_pom` on surface s.
fn method_pom_at(height: texture_2d<f32>, mips: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, s: Surface, p: MethodUniforms) -> Trace {
    return trace_pom_at(height, mips, gather_sampler, s, ray, p.depth_scale, p.pom_max_layers, p.addressing);
}

/// `method_depthmap` on surface s.
fn method_depthmap_at(height: texture_2d<f32>, mips: texture_2d<f32>, gather_sampler: sampler, maps: texture_2d_array<u32>, ray: ViewRay, s: Surface, p: MethodUniforms) -> Trace {
    return trace_depthmap_at(height, mips, gather_sampler, s, maps, ray, p.depth_scale, p.linear_steps, p.binary_steps, p.dirs_azimuth, p.dirs_polar, p.polar_choice, p.grid_aligned != 0u, p.start_filter, p.map_max_code, p.addressing);
}

/// `method_cone` on surface s.
fn method_cone_at(height: texture_2d<f32>, mips: texture_2d<f32>, gather_sampler: sampler, cones: texture_2d<f32>, ray: ViewRay, s: Surface, p: MethodUniforms) -> Trace {
    return trace_cone_at(height, mips, gather_sampler, s, cones, ray, p.cone_steps, p.binary_steps, p.cone_min_step != 0u, p.addressing);
}

/// `method_relaxed_cone` on surface s.
fn method_relaxed_cone_at(height: texture_2d<f32>, mips: texture_2d<f32>, gather_sampler: sampler, cones: texture_2d<f32>, ray: ViewRay, s: Surface, p: MethodUniforms) -> Trace {
    return trace_relaxed_cone_at(height, mips, gather_sampler, s, cones, ray, p.cone_steps, p.binary_steps, p.cone_min_step != 0u, p.addressing);
}

/// The GPU's stand-in for the exact intersector: a dense relief march, `p.reference_steps` linear
/// and 16 binary steps.
fn method_exact(height: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, p: MethodUniforms) -> Trace {
    return trace_relief(height, gather_sampler, ray, p.reference_steps, 16u, p.addressing);
}
