// depthrelief: cone step mapping, conservative (Dummer 2006, with the corrections of Bán,
// Valasek, Bálint, Vad, "Robust Cone Step Mapping", EGSR 2024) and relaxed (Policarpo &
// Oliveira, GPU Gems 3 ch. 18), then binary search. WGSL twin of
// `depthrelief_bake::methods::cone`. Needs common.wgsl and maxmip.wgsl (CELL_SNAP, CELL_FAR).
//
// The cone texture is one Rg32Float texture_2d<f32> of the height field's size: per texel its
// depth H and its cone ratio c (texels of horizontal distance per unit of depth), read
// bilinearly by hand exactly as sample_height does, from two textureGathers (one per channel):
// one fetch gives both, as Policarpo packs them in one texture and an engine samples them with
// one filtered read. Every fetch counts in height_fetches.

/// One fetch of the cone texture: vec2(H, c) at the ray's point of depth d. Twin of
/// `sample_cone`.
fn sample_cone(cones: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, d: f32, addressing: u32) -> vec2<f32> {
    let uv = ray.entry + ray.slope * d;
    let size = vec2<i32>(textureDimensions(cones));
    let x = uv.x * f32(size.x) - 0.5;
    let y = uv.y * f32(size.y) - 0.5;
    let x0 = floor(x);
    let y0 = floor(y);
    let i = i32(x0);
    let j = i32(y0);
    let g_uv = gather_uv(i, j, size, addressing);
    let depth = gathered_corners(textureGather(0, cones, gather_sampler, g_uv), i, j, size, addressing);
    let ratio = gathered_corners(textureGather(1, cones, gather_sampler, g_uv), i, j, size, addressing);
    let fx = x - x0;
    let fy = y - y0;
    let c00 = vec2<f32>(depth.x, ratio.x);
    let c10 = vec2<f32>(depth.y, ratio.y);
    let c01 = vec2<f32>(depth.z, ratio.z);
    let c11 = vec2<f32>(depth.w, ratio.w);
    let top = c00 + (c10 - c00) * fx;
    let bottom = c01 + (c11 - c01) * fx;
    return top + (bottom - top) * fy;
}

/// The ray's texel-space horizontal speed |(slope.x W, slope.y H)|. Twin of `cone_speed`.
fn cone_speed(cones: texture_2d<f32>, ray: ViewRay) -> f32 {
    let size = vec2<f32>(textureDimensions(cones));
    let sx = ray.slope.x * size.x;
    let sy = ray.slope.y * size.y;
    return sqrt(sx * sx + sy * sy);
}

/// The depth advance to the boundary of the cone of ratio `ratio` whose apex is `gap` below the
/// ray's point: ratio gap / (speed + ratio); gap for a vertical ray. Twin of `cone_step`.
fn cone_step(ratio: f32, gap: f32, speed: f32) -> f32 {
    if speed <= 0.0 {
        return gap;
    }
    return ratio * gap / (speed + ratio);
}

/// The depth advance from texel-space x to the next cell border along sx per unit depth (a
/// border within CELL_SNAP ahead counts as crossed); CELL_FAR for sx = 0. Twin of
/// `border_step`.
fn border_step(x: f32, sx: f32) -> f32 {
    if sx > 0.0 {
        var next = floor(x) + 1.0;
        if next - x < CELL_SNAP {
            next = next + 1.0;
        }
        return (next - x) / sx;
    }
    if sx < 0.0 {
        var next = ceil(x) - 1.0;
        if x - next < CELL_SNAP {
            next = next - 1.0;
        }
        return (next - x) / sx;
    }
    return CELL_FAR;
}

/// Bán et al.'s minimum step at depth d: the depth to the ray's next cell border, 0 for a
/// vertical ray. Twin of `cone_min_step`.
fn cone_min_step(cones: texture_2d<f32>, ray: ViewRay, d: f32) -> f32 {
    let uv = ray.entry + ray.slope * d;
    let size = vec2<f32>(textureDimensions(cones));
    let step = min(border_step(uv.x * size.x - 0.5, ray.slope.x * size.x), border_step(uv.y * size.y - 0.5, ray.slope.y * size.y));
    if step < CELL_FAR {
        return step;
    }
    return 0.0;
}

/// The outcome of the cone march. Twin of `ConeMarch` (has_inside: its `inside` is Some).
struct ConeMarch {
    outside: f32,
    has_inside: bool,
    inside: f32,
    reached: f32,
    fetches: u32,
}

/// The march both methods share: at most max_steps fetches, stepping to the cone's boundary
/// (and at least to the next cell border with min_step) until a solid sample. Twin of
/// `cone_march`.
fn cone_march(cones: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, max_steps: u32, min_step: bool, addressing: u32) -> ConeMarch {
    return cone_march_at(cones, cones, cones, gather_sampler, surface_base(), ray, max_steps, min_step, addressing);
}

/// The march on surface s (lod.wgsl): above level 0 the steps scaled to the level, the gap the
/// level's depth (its fetches counted), the ratio level 0's. Twin of `cone_march_at`.
fn cone_march_at(cones: texture_2d<f32>, height: texture_2d<f32>, mips: texture_2d<f32>, gather_sampler: sampler, s: Surface, ray: ViewRay, max_steps_in: u32, min_step: bool, addressing: u32) -> ConeMarch {
    let speed = cone_speed(cones, ray);
    let max_steps = lod_steps(max_steps_in, s.level);
    var level_count = 0u;
    var d = 0.0;
    var outside = 0.0;
    var fetches = 0u;
    for (var k = 0u; k < max_steps; k = k + 1u) {
        if d >= 1.0 {
            return ConeMarch(outside, true, 1.0, 1.0, fetches + level_count);
        }
        var hc = sample_cone(cones, gather_sampler, ray, d, addressing);
        fetches = fetches + 1u;
        if s.level > 0.0 {
            hc.x = fetch_height_at(height, mips, gather_sampler, s, ray, d, addressing, &level_count);
        }
        if d >= hc.x {
            return ConeMarch(outside, true, d, d, fetches + level_count);
        }
        outside = d;
        var step = cone_step(hc.y, hc.x - d, speed);
        if min_step {
            step = max(step, cone_min_step(cones, ray, d));
        }
        d = min(d + step, 1.0);
    }
    return ConeMarch(outside, false, d, d, fetches + level_count);
}

/// The march followed by the binary search on surface s (or not, where no solid point was
/// found). Twin of `finish` in `methods::cone`.
fn cone_finish_at(height: texture_2d<f32>, mips: texture_2d<f32>, gather_sampler: sampler, s: Surface, ray: ViewRay, m: ConeMarch, binary_steps: u32, addressing: u32) -> Trace {
    if m.has_inside && m.inside > m.outside {
        var count = m.fetches;
        let hit = binary_search_at(height, mips, gather_sampler, s, ray, m.outside, m.inside, lod_binary(binary_steps, s.level), addressing, &count);
        return Trace(hit, count, 0u);
    }
    if m.has_inside {
        return Trace(m.inside, m.fetches, 0u);
    }
    return Trace(m.reached, m.fetches, 0u);
}

/// `cone_finish_at` on the height field.
fn cone_finish(height: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, m: ConeMarch, binary_steps: u32, addressing: u32) -> Trace {
    return cone_finish_at(height, height, gather_sampler, surface_base(), ray, m, binary_steps, addressing);
}

/// Conservative cone stepping of one ray (a conservative cone texture). Twin of `trace_cone`.
fn trace_cone(height: texture_2d<f32>, gather_sampler: sampler, cones: texture_2d<f32>, ray: ViewRay, max_steps: u32, binary_steps: u32, min_step: bool, addressing: u32) -> Trace {
    return cone_finish(height, gather_sampler, ray, cone_march(cones, gather_sampler, ray, max_steps, min_step, addressing), binary_steps, addressing);
}

/// Conservative cone stepping on surface s. Twin of `trace_cone_at`.
fn trace_cone_at(height: texture_2d<f32>, mips: texture_2d<f32>, gather_sampler: sampler, s: Surface, cones: texture_2d<f32>, ray: ViewRay, max_steps: u32, binary_steps: u32, min_step: bool, addressing: u32) -> Trace {
    return cone_finish_at(height, mips, gather_sampler, s, ray, cone_march_at(cones, height, mips, gather_sampler, s, ray, max_steps, min_step, addressing), binary_steps, addressing);
}

/// Relaxed cone stepping of one ray (a relaxed cone texture). Twin of `trace_relaxed_cone`.
fn trace_relaxed_cone(height: texture_2d<f32>, gather_sampler: sampler, cones: texture_2d<f32>, ray: ViewRay, max_steps: u32, binary_steps: u32, min_step: bool, addressing: u32) -> Trace {
    return cone_finish(height, gather_sampler, ray, cone_march(cones, gather_sampler, ray, max_steps, min_step, addressing), binary_steps, addressing);
}

/// Relaxed cone stepping on surface s. Twin of `trace_relaxed_cone_at`.
fn trace_relaxed_cone_at(height: texture_2d<f32>, mips: texture_2d<f32>, gather_sampler: sampler, s: Surface, cones: texture_2d<f32>, ray: ViewRay, max_steps: u32, binary_steps: u32, min_step: bool, addressing: u32) -> Trace {
    return cone_finish_at(height, mips, gather_sampler, s, ray, cone_march_at(cones, height, mips, gather_sampler, s, ray, max_steps, min_step, addressing), binary_steps, addressing);
}
