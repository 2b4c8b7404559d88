// depthrelief: relief mapping along a curved ray (silhouettes). WGSL twin of
// `depthrelief_bake::curved` (`shell_curvature`, `ShellRay`, `trace_relief_shell`; same names,
// same f32 arithmetic; the methods that skip space are twins of `curved::accelerated`). Needs
// common.wgsl, depthmap.wgsl, maxmip.wgsl, depthmap_exact.wgsl and cone.wgsl.
//
// The ray moves in uv as the flat ray does, entry + slope * s, but its relief depth is
// d(s) = s - c |slope|^2 s^2: the surface curves away under it by c per square uv unit (the
// isotropic quadric of Oliveira & Policarpo along the direction of travel). A convex ray rises
// back to depth 0 at s = 1 / (c |slope|^2) and leaves the relief's shell there: the pixel is not
// covered (docs/method.md §10).

/// c of a ray of `slope` over normal curvatures `k` (along T and B, in uv units): Euler's
/// formula along the direction of travel over 2 depth_scale. Twin of `shell_curvature`.
fn shell_curvature(k: vec2<f32>, slope: vec2<f32>, depth_scale: f32) -> f32 {
    let l2 = dot(slope, slope);
    var kd = 0.5 * (k.x + k.y);
    if l2 > 0.0 {
        kd = (k.x * slope.x * slope.x + k.y * slope.y * slope.y) / l2;
    }
    return kd / (2.0 * depth_scale);
}

/// The relief depth of the curved ray at parameter s. Twin of `ShellRay::depth_at`.
fn shell_depth_at(ray: ViewRay, c: f32, s: f32) -> f32 {
    return s - c * dot(ray.slope, ray.slope) * s * s;
}

/// The ray's bend: depth lost per square unit of its parameter, c |slope|^2 (its depth is
/// bent_depth(s, bend)). Twin of `ShellRay::bend`.
fn shell_bend(ray: ViewRay, c: f32) -> f32 {
    return c * dot(ray.slope, ray.slope);
}

/// Where the ray first reaches depth 1 (CELL_FAR for a convex ray that rises back out first).
/// Twin of `ShellRay::bottom`.
fn shell_bottom(ray: ViewRay, c: f32) -> f32 {
    return reach_depth(1.0, 0.0, shell_bend(ray, c));
}

/// Where a convex ray is back at depth 0 (1e30 for a flat or concave one). Twin of
/// `ShellRay::exit`.
fn shell_exit(ray: ViewRay, c: f32) -> f32 {
    let k = c * dot(ray.slope, ray.slope);
    if k > 0.0 {
        return 1.0 / k;
    }
    return 1.0e30;
}

/// Whether the curved ray is solid at s (at the bottom without a fetch, else one height fetch).
fn shell_inside(height: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, c: f32, s: f32, addressing: u32, count: ptr<function, u32>) -> bool {
    let d = shell_depth_at(ray, c, s);
    if d >= 1.0 {
        return true;
    }
    *count = *count + 1u;
    return d >= sample_height(height, gather_sampler, ray.entry + ray.slope * s, addressing);
}

/// The result of a curved trace: the hit (hit_d is the parameter s: the hit's uv is
/// entry + slope * s), its relief depth, and whether the ray met the relief at all.
struct ShellTrace {
    trace: Trace,
    depth: f32,
    covered: bool,
}

/// The bracket of a forward march: the last free parameter, the first solid one, and whether a
/// solid sample came before the exit (or the step bound).
struct ShellMarch {
    outside: f32,
    solid: f32,
    found: bool,
}

/// The forward march of the curved traces: from `outside` and the first sample `solid`, steps
/// of `step` until a solid sample; not found past the exit or after max_steps samples (solid is
/// then the sample that lay past). Twin of `shell_march`.
fn shell_march(height: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, c: f32, outside_in: f32, solid_in: f32, step: f32, max_steps: u32, addressing: u32, count: ptr<function, u32>) -> ShellMarch {
    let exit = shell_exit(ray, c);
    var outside = outside_in;
    var solid = solid_in;
    var steps = 0u;
    loop {
        steps = steps + 1u;
        if solid > exit || steps > max_steps {
            return ShellMarch(outside, solid, false);
        }
        if shell_inside(height, gather_sampler, ray, c, solid, addressing, count) {
            return ShellMarch(outside, solid, true);
        }
        outside = solid;
        solid = solid + step;
    }
    return ShellMarch(outside, solid, false);
}

/// binary_steps halvings of the bracket along the curved ray; the solid end. Twin of
/// `shell_binary_search`.
fn shell_binary_search(height: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, c: f32, outside_in: f32, solid_in: f32, binary_steps: u32, addressing: u32, count: ptr<function, u32>) -> f32 {
    var outside = outside_in;
    var solid = solid_in;
    for (var i = 0u; i < binary_steps; i = i + 1u) {
        let mid = 0.5 * (outside + solid);
        if shell_inside(height, gather_sampler, ray, c, mid, addressing, count) {
            solid = mid;
        } else {
            outside = mid;
        }
    }
    return solid;
}

/// Relief mapping along the curved ray: s = k / linear_steps until the first solid sample, then
/// binary_steps halvings; not covered where a sample lies past the exit. Twin of
/// `trace_relief_shell`.
fn trace_relief_shell(height: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, c: f32, linear_steps: u32, binary_steps: u32, addressing: u32) -> ShellTrace {
    var count = 0u;
    let step = 1.0 / f32(linear_steps);
    let m = shell_march(height, gather_sampler, ray, c, 0.0, step, step, 4u * linear_steps + 2u, addressing, &count);
    if !m.found {
        return ShellTrace(Trace(m.solid, count, 0u), 0.0, false);
    }
    let solid = shell_binary_search(height, gather_sampler, ray, c, m.outside, m.solid, binary_steps, addressing, &count);
    return ShellTrace(Trace(solid, count, 0u), shell_depth_at(ray, c, solid), true);
}

/// The paper's depth maps along the curved ray: the flat ray's start (`start_of`), then forward
/// along the curved ray in steps of 1 / linear_steps (backward while the start is solid) and
/// binary_steps halvings; not covered where the ray leaves the shell first. Needs
/// depthmap.wgsl. Twin of `trace_depthmap_shell`.
fn trace_depthmap_shell(height: texture_2d<f32>, gather_sampler: sampler, maps: texture_2d_array<u32>, ray: ViewRay, c: f32, depth_scale: f32, linear_steps: u32, binary_steps: u32, azimuth: u32, polar: u32, polar_choice: u32, start_filter: u32, max_code: f32, addressing: u32) -> ShellTrace {
    let start = start_of(maps, ray, depth_scale, azimuth, polar, polar_choice, start_filter, max_code, addressing);
    let map_fetches = start_fetches(start_filter);
    var count = 0u;
    let step = 1.0 / f32(linear_steps);
    let exit = shell_exit(ray, c);
    let max_steps = 4u * linear_steps + 2u;
    if start > exit {
        return ShellTrace(Trace(start, count, map_fetches), 0.0, false);
    }
    var outside = 0.0;
    var solid = start;
    if start > 0.0 && shell_inside(height, gather_sampler, ray, c, start, addressing, &count) {
        // Backward to the last free sample (or the entry).
        var steps = 0u;
        loop {
            steps = steps + 1u;
            let prev = solid - step;
            if prev <= 0.0 || steps > max_steps {
                break;
            }
            if !shell_inside(height, gather_sampler, ray, c, prev, addressing, &count) {
                outside = prev;
                break;
            }
            solid = prev;
        }
    } else {
        let m = shell_march(height, gather_sampler, ray, c, start, start + step, step, max_steps, addressing, &count);
        if !m.found {
            return ShellTrace(Trace(m.solid, count, map_fetches), 0.0, false);
        }
        outside = m.outside;
        solid = m.solid;
    }
    solid = shell_binary_search(height, gather_sampler, ray, c, outside, solid, binary_steps, addressing, &count);
    return ShellTrace(Trace(solid, count, map_fetches), shell_depth_at(ray, c, solid), true);
}

/// Parallax occlusion mapping along the curved ray: layers of 1 / layer_count in the ray's
/// parameter, each compared with the curved depth, then POM's interpolation between the last
/// two; not covered where a layer lies past the exit. Twin of `trace_pom_shell`.
fn trace_pom_shell(height: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, c: f32, depth_scale: f32, max_layers: f32, addressing: u32) -> ShellTrace {
    var count = 0u;
    let view_steepness = abs(ray_tangent_dir(ray, depth_scale).z);
    let layer_count = max_layers + (1.0 - max_layers) * view_steepness;
    let layer_depth = 1.0 / layer_count;
    let exit = shell_exit(ray, c);
    var s = 0.0;
    var texture_depth = fetch_height(height, gather_sampler, ray, 0.0, addressing, &count);
    var i = 0i;
    while texture_depth > shell_depth_at(ray, c, s) && i <= i32(layer_count) {
        s = s + layer_depth;
        if s > exit {
            return ShellTrace(Trace(s, count, 0u), 0.0, false);
        }
        texture_depth = fetch_height(height, gather_sampler, ray, s, addressing, &count);
        i = i + 1i;
    }
    let previous = s - layer_depth;
    let next_depth = texture_depth - shell_depth_at(ray, c, s);
    let previous_depth = fetch_height(height, gather_sampler, ray, previous, addressing, &count) - shell_depth_at(ray, c, previous);
    let denom = next_depth - previous_depth;
    var weight = 0.0;
    if denom != 0.0 {
        weight = next_depth / denom;
    }
    let hit = clamp(s + (previous - s) * weight, 0.0, 1.0);
    return ShellTrace(Trace(hit, count, 0u), shell_depth_at(ray, c, hit), true);
}

/// The pyramid walk along the curved ray from s_start (known free) at start_level with the
/// climbing rule climb: the first hit before the bottom, not covered where the ray reaches its
/// exit first; map_fetches added to the block fetches. Twin of `shell_walk`.
fn shell_walk(height: texture_2d<f32>, gather_sampler: sampler, pyramid: texture_2d<f32>, ray: ViewRay, c: f32, s_start: f32, start_level: u32, climb: u32, max_iterations: u32, map_fetches: u32, addressing: u32) -> ShellTrace {
    let bend = shell_bend(ray, c);
    let exit = shell_exit(ray, c);
    let limit = min(shell_bottom(ray, c), exit);
    var t = walk_pyramid(height, gather_sampler, pyramid, ray, bend, s_start, limit, start_level, climb, max_iterations, addressing);
    t.depthmap_fetches = t.depthmap_fetches + map_fetches;
    if t.hit_d >= exit {
        return ShellTrace(t, 0.0, false);
    }
    return ShellTrace(t, shell_depth_at(ray, c, t.hit_d), true);
}

/// Maximum-mipmap tracing along the curved ray: maxmip's walk from the entry. Twin of
/// `trace_maxmip_shell`.
fn trace_maxmip_shell(height: texture_2d<f32>, gather_sampler: sampler, pyramid: texture_2d<f32>, ray: ViewRay, c: f32, max_iterations: u32, addressing: u32) -> ShellTrace {
    let size = vec2<f32>(textureDimensions(height));
    let level = maxmip_start_level(ray.slope.x * size.x, ray.slope.y * size.y, textureNumLevels(pyramid) - 1u);
    return shell_walk(height, gather_sampler, pyramid, ray, c, 0.0, level, CLIMB_COARSEST, max_iterations, 0u, addressing);
}

/// depthmap-exact along the curved ray: the flat ray's safe start where the surface is convex
/// (or flat), maxmip's walk from the entry where it is concave. Twin of
/// `trace_depthmap_exact_shell`.
fn trace_depthmap_exact_shell(height: texture_2d<f32>, gather_sampler: sampler, pyramid: texture_2d<f32>, starts: texture_2d_array<u32>, ray: ViewRay, c: f32, depth_scale: f32, max_iterations: u32, azimuth: u32, polar: u32, max_code: f32, addressing: u32) -> ShellTrace {
    if shell_bend(ray, c) < 0.0 {
        return trace_maxmip_shell(height, gather_sampler, pyramid, ray, c, max_iterations, addressing);
    }
    let v = ray_tangent_dir(ray, depth_scale);
    let s_start = fetch_safe_start(starts, ray.entry, v, azimuth, polar, max_code, addressing);
    let size = vec2<f32>(textureDimensions(height));
    let level = exact_start_level(ray.slope.x * size.x, ray.slope.y * size.y, textureNumLevels(pyramid) - 1u);
    return shell_walk(height, gather_sampler, pyramid, ray, c, s_start, level, CLIMB_ROOMY, max_iterations, 1u, addressing);
}

/// The parameter advance to the boundary of the cone of ratio `ratio` whose apex lies `gap`
/// below the curved ray's point (the ray moving `speed` texels per unit of its parameter,
/// descending at `rate`, bending by `bend`): the first positive root of
/// ratio bend t^2 - (speed + ratio rate) t + ratio gap = 0, CELL_FAR where there is none;
/// cone_step's for the flat ray. Twin of `shell_cone_step`.
fn shell_cone_step(ratio: f32, gap: f32, speed: f32, rate: f32, bend: f32) -> f32 {
    if bend == 0.0 {
        return cone_step(ratio, gap, speed);
    }
    let p = speed + ratio * rate;
    let q = ratio * bend;
    let r = ratio * gap;
    let disc = p * p - 4.0 * q * r;
    if disc < 0.0 {
        return CELL_FAR;
    }
    let den = p + sqrt(disc);
    if den <= 0.0 {
        return CELL_FAR;
    }
    return 2.0 * r / den;
}

/// The cone march along the curved ray: at most max_steps fetches of the cone texture at uv(s),
/// compared with the ray's depth there, stepping by shell_cone_step (at least to the next cell
/// border with min_step); the bottom is solid without a fetch; has_inside false and
/// reached >= exit where the ray leaves the shell first. Twin of `shell_cone_march`.
fn shell_cone_march(cones: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, c: f32, max_steps: u32, min_step: bool, addressing: u32) -> ConeMarch {
    let speed = cone_speed(cones, ray);
    let bend = shell_bend(ray, c);
    let exit = shell_exit(ray, c);
    let bottom = shell_bottom(ray, c);
    let limit = min(bottom, exit);
    var s = 0.0;
    var outside = 0.0;
    var fetches = 0u;
    for (var k = 0u; k < max_steps; k = k + 1u) {
        if s >= bottom {
            return ConeMarch(outside, true, s, s, fetches);
        }
        if s >= exit {
            return ConeMarch(outside, false, s, s, fetches);
        }
        let d = shell_depth_at(ray, c, s);
        let hc = sample_cone(cones, gather_sampler, ray, s, addressing);
        fetches = fetches + 1u;
        if d >= hc.x {
            return ConeMarch(outside, true, s, s, fetches);
        }
        outside = s;
        var step = shell_cone_step(hc.y, hc.x - d, speed, 1.0 - 2.0 * bend * s, bend);
        if min_step {
            step = max(step, cone_min_step(cones, ray, s));
        }
        s = min(s + step, limit);
    }
    return ConeMarch(outside, false, s, s, fetches);
}

/// The march followed by the binary search along the curved ray; not covered where the march
/// left the shell. Twin of `shell_cone_finish` (and the `None` of `shell_cone_march`).
fn shell_cone_finish(height: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, c: f32, m: ConeMarch, binary_steps: u32, addressing: u32) -> ShellTrace {
    if !m.has_inside && m.reached >= shell_exit(ray, c) {
        return ShellTrace(Trace(m.reached, m.fetches, 0u), 0.0, false);
    }
    var s = m.reached;
    var count = m.fetches;
    if m.has_inside && m.inside > m.outside {
        s = shell_binary_search(height, gather_sampler, ray, c, m.outside, m.inside, binary_steps, addressing, &count);
    } else if m.has_inside {
        s = m.inside;
    }
    return ShellTrace(Trace(s, count, 0u), shell_depth_at(ray, c, s), true);
}

/// Conservative cone stepping along the curved ray, then binary_steps halvings. Twin of
/// `trace_cone_shell`.
fn trace_cone_shell(height: texture_2d<f32>, gather_sampler: sampler, cones: texture_2d<f32>, ray: ViewRay, c: f32, max_steps: u32, binary_steps: u32, min_step: bool, addressing: u32) -> ShellTrace {
    return shell_cone_finish(height, gather_sampler, ray, c, shell_cone_march(cones, gather_sampler, ray, c, max_steps, min_step, addressing), binary_steps, addressing);
}

/// Relaxed cone stepping along the curved ray, then binary_steps halvings. Twin of
/// `trace_relaxed_cone_shell`.
fn trace_relaxed_cone_shell(height: texture_2d<f32>, gather_sampler: sampler, cones: texture_2d<f32>, ray: ViewRay, c: f32, max_steps: u32, binary_steps: u32, min_step: bool, addressing: u32) -> ShellTrace {
    return shell_cone_finish(height, gather_sampler, ray, c, shell_cone_march(cones, gather_sampler, ray, c, max_steps, min_step, addressing), binary_steps, addressing);
}
