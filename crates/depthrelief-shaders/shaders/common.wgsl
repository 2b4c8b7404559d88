// depthrelief: what the relief methods share. WGSL twin of
// `depthrelief_bake::methods::common` (same names, same f32 arithmetic).
//
// Conventions (docs/method.md): the height texture stores DEPTH in [0, 1] (0 = the polygon,
// 1 = the bottom), texel centres at (i + 0.5) / W, row 0 first, v down. A view ray is
// p(d) = (entry + slope * d, d). One height fetch is one bilinear sample: one textureGather of
// the four texels, interpolated by hand exactly as a GPU linear sampler weights them (so the
// CPU reference reproduces it bit for bit). No implicit derivatives, so every function here may
// be called inside loops and non-uniform control flow.
//
// Every function takes its textures as parameters: this file binds nothing and can be pasted
// into another engine's shader. gather_sampler is any sampler with repeat addressing on u and v
// (the filter is unused: a gather reads texels as stored); the functions do the wrap or clamp
// of `addressing` themselves.

/// A view ray in height-field space.
struct ViewRay {
    entry: vec2<f32>,
    slope: vec2<f32>,
}

/// The result of one trace: depth of the hit (the hit is entry + slope * hit_d) and the fetches
/// spent.
struct Trace {
    hit_d: f32,
    height_fetches: u32,
    depthmap_fetches: u32,
}

/// Addressing modes: repeat (tiling) or clamp to edge.
const ADDRESS_WRAP: u32 = 0u;
const ADDRESS_CLAMP: u32 = 1u;

/// i mod n in 0..n (the Euclidean remainder, `i32::rem_euclid`), without an integer division:
/// SIMD CPU drivers such as lavapipe run integer division lane by lane, and this runs once per
/// texel read. The quotient, i times the f32 reciprocal of n (a reciprocal the compiler can
/// hoist out of a loop: no division per read either), is off by at most one for |i| < 2^24 and
/// is corrected, so the result is exact there.
fn wrap_index(i: i32, n: i32) -> i32 {
    let q = i32(floor(f32(i) * (1.0 / f32(n))));
    var r = i - q * n;
    r = select(r, r + n, r < 0);
    r = select(r, r - n, r >= n);
    return r;
}

/// A texel index (any integer) mapped into 0..n.
fn address(i: i32, n: i32, addressing: u32) -> i32 {
    if addressing == ADDRESS_WRAP {
        return wrap_index(i, n);
    }
    return clamp(i, 0, n - 1);
}

/// The uv at which one textureGather under a repeat sampler reads the 2 x 2 texels from (i, j)
/// (wrapped into the texture first, or clamped to -1..n-1): the texel corner between their
/// centres, half a texel from every footprint boundary, so no rounding of the coordinate can
/// move the footprint.
fn gather_uv(i: i32, j: i32, size: vec2<i32>, addressing: u32) -> vec2<f32> {
    var ij = vec2<i32>(clamp(i, -1, size.x - 1), clamp(j, -1, size.y - 1));
    if addressing == ADDRESS_WRAP {
        ij = vec2<i32>(wrap_index(i, size.x), wrap_index(j, size.y));
    }
    return vec2<f32>(ij + vec2<i32>(1)) * (1.0 / vec2<f32>(size));
}

/// A gather's four texels in corner order (h00, h10, h01, h11) for the texels from (i, j), as
/// `address` maps them: a gather returns (i0 j1, i1 j1, i1 j0, i0 j0), and with clamp a corner
/// outside the texture takes its neighbour inside (the repeat sampler read the far side).
fn gathered_corners(g: vec4<f32>, i: i32, j: i32, size: vec2<i32>, addressing: u32) -> vec4<f32> {
    var h = g.wzxy;
    if addressing != ADDRESS_WRAP {
        // A corner past an edge takes its neighbour across the cell: the left pair the right
        // pair's texels, and so on.
        h = select(h, h.yyww, i < 0);
        h = select(h, h.xxzz, i >= size.x - 1);
        h = select(h, h.zwzw, j < 0);
        h = select(h, h.xyxy, j >= size.y - 1);
    }
    return h;
}

/// The depths of texels (i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1), addressed: one
/// textureGather. gather_sampler must repeat (its filter is unused). Twin of
/// `HeightField::corners`.
fn gather_corners(height: texture_2d<f32>, gather_sampler: sampler, i: i32, j: i32, addressing: u32) -> vec4<f32> {
    let size = vec2<i32>(textureDimensions(height));
    let g = textureGather(0, height, gather_sampler, gather_uv(i, j, size, addressing));
    return gathered_corners(g, i, j, size, addressing);
}

/// The bilinear cell under uv: corner depths h00, h10, h01, h11 and the position in it.
struct BilinearCell {
    h: vec4<f32>,
    f: vec2<f32>,
}

/// Twin of `HeightField::bilinear_cell`: x = u W - 0.5, i = floor(x), weights x - i, the four
/// texels by one gather with the addressing mode. With wrap the gather's corner, i + 1, is
/// wrapped in floats (i + 1 - W floor((i + 1) / W): exact for whole numbers below 2^24, in
/// 0..=W, a corner the repeat sampler reads as `gather_uv`'s) without the integer round trip;
/// one gather either way, as a SIMD CPU driver runs both sides of a branch.
fn bilinear_cell(height: texture_2d<f32>, gather_sampler: sampler, uv: vec2<f32>, addressing: u32) -> BilinearCell {
    let size = vec2<i32>(textureDimensions(height));
    let fsize = vec2<f32>(size);
    let inv = 1.0 / fsize;
    let x = uv.x * fsize.x - 0.5;
    let y = uv.y * fsize.y - 0.5;
    let x0 = floor(x);
    let y0 = floor(y);
    let i = i32(x0);
    let j = i32(y0);
    let n = vec2<f32>(x0, y0) + vec2<f32>(1.0);
    var corner = (n - fsize * floor(n * inv)) * inv;
    if addressing != ADDRESS_WRAP {
        // `gather_uv`'s clamp, without its wrap (which a SIMD driver would run here too).
        corner = vec2<f32>(clamp(vec2<i32>(i, j), vec2<i32>(-1), size - vec2<i32>(1)) + vec2<i32>(1)) * inv;
    }
    let h = gathered_corners(textureGather(0, height, gather_sampler, corner), i, j, size, addressing);
    return BilinearCell(h, vec2<f32>(x - x0, y - y0));
}

/// Bilinear depth at uv (not counted). Twin of `HeightField::sample`.
fn sample_height(height: texture_2d<f32>, gather_sampler: sampler, uv: vec2<f32>, addressing: u32) -> f32 {
    let c = bilinear_cell(height, gather_sampler, uv, addressing);
    let top = c.h.x + (c.h.y - c.h.x) * c.f.x;
    let bottom = c.h.z + (c.h.w - c.h.z) * c.f.x;
    return top + (bottom - top) * c.f.y;
}

/// Bilinear depth at uv and its exact gradient (d/du, d/dv) on the cell containing uv, as
/// vec3(depth, dH/du, dH/dv) (not counted). Twin of `HeightField::sample_with_gradient`.
fn sample_height_gradient(height: texture_2d<f32>, gather_sampler: sampler, uv: vec2<f32>, addressing: u32) -> vec3<f32> {
    let c = bilinear_cell(height, gather_sampler, uv, addressing);
    let size = vec2<f32>(textureDimensions(height));
    let top = c.h.x + (c.h.y - c.h.x) * c.f.x;
    let bottom = c.h.z + (c.h.w - c.h.z) * c.f.x;
    let depth = top + (bottom - top) * c.f.y;
    let ddx = (c.h.y - c.h.x) + ((c.h.w - c.h.z) - (c.h.y - c.h.x)) * c.f.y;
    let ddy = bottom - top;
    return vec3<f32>(depth, ddx * size.x, ddy * size.y);
}

/// One counted fetch: the relief depth under the ray at depth d on surface s (lod.wgsl; two
/// fetches inside a level's blend band). Twin of `Fetcher::fetch_height` (the Fetcher's
/// `surface`).
fn fetch_height_at(height: texture_2d<f32>, mips: texture_2d<f32>, gather_sampler: sampler, s: Surface, ray: ViewRay, d: f32, addressing: u32, count: ptr<function, u32>) -> f32 {
    let uv = ray.entry + ray.slope * d;
    if s.level <= 0.0 {
        *count = *count + 1u;
        return sample_height(height, gather_sampler, uv, addressing);
    }
    *count = *count + surface_fetches(s);
    return sample_surface(height, mips, gather_sampler, s, uv, addressing);
}

/// Whether the ray point at depth d is solid (d >= H) on surface s; depths >= 1 are solid
/// without a fetch. Twin of `Fetcher::is_inside`.
fn is_inside_at(height: texture_2d<f32>, mips: texture_2d<f32>, gather_sampler: sampler, s: Surface, ray: ViewRay, d: f32, addressing: u32, count: ptr<function, u32>) -> bool {
    if d >= 1.0 {
        return true;
    }
    return d >= fetch_height_at(height, mips, gather_sampler, s, ray, d, addressing, count);
}

/// From d_start (free), step deeper until the first solid sample: (last free, first solid).
/// Twin of `linear_search`.
fn linear_search_at(height: texture_2d<f32>, mips: texture_2d<f32>, gather_sampler: sampler, s: Surface, ray: ViewRay, d_start: f32, step: f32, addressing: u32, count: ptr<function, u32>) -> vec2<f32> {
    var outside = d_start;
    loop {
        let d = min(outside + step, 1.0);
        if is_inside_at(height, mips, gather_sampler, s, ray, d, addressing, count) {
            return vec2<f32>(outside, d);
        }
        outside = d;
    }
    return vec2<f32>(outside, 1.0);
}

/// From a start whose side is known, forward if free or backward if solid, in steps of
/// 1 / linear_steps, in one loop whose direction is data (SIMD neighbours searching opposite
/// ways share it): (free, solid). Forward with grid_aligned, the samples are relief's own,
/// k / linear_steps after d_start; without, d_start + k / linear_steps (the paper). Twin of
/// `search_from`.
fn search_from_at(height: texture_2d<f32>, mips: texture_2d<f32>, gather_sampler: sampler, s: Surface, ray: ViewRay, d_start: f32, start_inside: bool, linear_steps: u32, grid_aligned: bool, addressing: u32, count: ptr<function, u32>) -> vec2<f32> {
    let forward = !start_inside;
    let n = f32(linear_steps);
    let step = 1.0 / n;
    var k = floor(d_start * n);
    var d = d_start;
    loop {
        var next: f32;
        if !forward {
            next = max(d - step, 0.0);
        } else if grid_aligned {
            k = k + 1.0;
            next = min(k / n, 1.0);
        } else {
            next = min(d + step, 1.0);
        }
        let inside = next > 0.0 && is_inside_at(height, mips, gather_sampler, s, ray, next, addressing, count);
        if forward && inside {
            return vec2<f32>(d, next);
        }
        if !forward && !inside {
            return vec2<f32>(next, d);
        }
        d = next;
    }
    return vec2<f32>(0.0, d);
}

/// Binary search between a free and a solid depth, `steps` halvings; the final solid bound.
/// Twin of `binary_search`.
fn binary_search_at(height: texture_2d<f32>, mips: texture_2d<f32>, gather_sampler: sampler, s: Surface, ray: ViewRay, outside: f32, inside: f32, steps: u32, addressing: u32, count: ptr<function, u32>) -> f32 {
    var lo = outside;
    var hi = inside;
    for (var k = 0u; k < steps; k = k + 1u) {
        let mid = 0.5 * (lo + hi);
        if is_inside_at(height, mips, gather_sampler, s, ray, mid, addressing, count) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    return hi;
}

// The same searches on the height field itself (level 0): the surface is `surface_base()`,
// which never reads `mips`, so the height texture stands in for it.

/// `fetch_height_at` on the height field. Twin of `Fetcher::fetch_height` at level 0.
fn fetch_height(height: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, d: f32, addressing: u32, count: ptr<function, u32>) -> f32 {
    return fetch_height_at(height, height, gather_sampler, surface_base(), ray, d, addressing, count);
}

/// `is_inside_at` on the height field.
fn is_inside(height: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, d: f32, addressing: u32, count: ptr<function, u32>) -> bool {
    return is_inside_at(height, height, gather_sampler, surface_base(), ray, d, addressing, count);
}

/// `linear_search_at` on the height field.
fn linear_search(height: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, d_start: f32, step: f32, addressing: u32, count: ptr<function, u32>) -> vec2<f32> {
    return linear_search_at(height, height, gather_sampler, surface_base(), ray, d_start, step, addressing, count);
}

/// `search_from_at` on the height field.
fn search_from(height: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, d_start: f32, start_inside: bool, linear_steps: u32, grid_aligned: bool, addressing: u32, count: ptr<function, u32>) -> vec2<f32> {
    return search_from_at(height, height, gather_sampler, surface_base(), ray, d_start, start_inside, linear_steps, grid_aligned, addressing, count);
}

/// `binary_search_at` on the height field.
fn binary_search(height: texture_2d<f32>, gather_sampler: sampler, ray: ViewRay, outside: f32, inside: f32, steps: u32, addressing: u32, count: ptr<function, u32>) -> f32 {
    return binary_search_at(height, height, gather_sampler, surface_base(), ray, outside, inside, steps, addressing, count);
}

/// The unit tangent-space direction of a ray for a relief depth_scale deep. Twin of
/// `ViewRay::tangent_dir`.
fn ray_tangent_dir(ray: ViewRay, depth_scale: f32) -> vec3<f32> {
    return normalize(vec3<f32>(ray.slope.x / depth_scale, ray.slope.y / depth_scale, -1.0));
}

/// The ray entering at uv along the tangent-space view vector v (v.z < 0). Twin of
/// `ViewRay::from_tangent`.
fn view_ray_from_tangent(uv: vec2<f32>, v: vec3<f32>, depth_scale: f32) -> ViewRay {
    return ViewRay(uv, depth_scale * v.xy / -v.z);
}
