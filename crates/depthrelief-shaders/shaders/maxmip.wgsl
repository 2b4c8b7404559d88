// depthrelief: maximum-mipmap tracing (Tevs, Ihrke, Seidel 2008) through the min pyramid of the
// height field's cells, with the exact leaf solve. WGSL twin of
// `depthrelief_bake::methods::maxmip` and `depthrelief_bake::baked::pyramid` (the cell grid).
// Needs common.wgsl.
//
// The pyramid is one R32Float texture_2d<f32> whose mip level k holds the shallowest depth per
// 2^k x 2^k block of cells (level 0 per cell, its shallowest corner; past the last cell 2.0). A
// cell is the bilinear patch between texel centres: with wrap W x H per period, with clamp
// (W + 1) x (H + 1), the first and last being the half-lines outside the texel centres.
// Every texture instruction counts as one fetch: a pyramid block read (depthmap_fetches, the
// baked data's counter) or a leaf cell's four texels (height_fetches: one textureGather).

/// A boundary reached within this many texels counts as crossed. Twin of `CELL_SNAP`.
const CELL_SNAP: f32 = 0.00390625;
/// Beyond every cell (the clamp half-lines). Twin of `CELL_FAR`.
const CELL_FAR: f32 = 1.0e30;

/// Where a coordinate lies on one axis: the cell and the period's offset. Twin of `CellPos`.
struct CellPos {
    cell: i32,
    base: i32,
}

/// Cells along an axis of n texels. Twin of `CellAxis::cells`.
fn cell_count(n: i32, wrap: bool) -> i32 {
    if wrap {
        return n;
    }
    return n + 1;
}

/// The cell containing texel-space x for a ray moving with sign dir (within CELL_SNAP of a
/// boundary, the cell it moves into). Twin of `CellAxis::locate`.
fn locate_cell(x: f32, dir: f32, n: i32, wrap: bool) -> CellPos {
    var f = floor(x);
    if dir != 0.0 {
        let frac = x - f;
        if frac > 1.0 - CELL_SNAP {
            f = f + 1.0;
        }
        let on_boundary = frac < CELL_SNAP || frac > 1.0 - CELL_SNAP;
        if dir < 0.0 && on_boundary {
            f = f - 1.0;
        }
    }
    let fi = i32(f);
    if wrap {
        let cell = wrap_index(fi, n);
        return CellPos(cell, fi - cell);
    }
    return CellPos(clamp(fi + 1, 0, n), 0);
}

/// Texel-space extent (lo, hi) of cells c0..c1 in the period at base. Twin of
/// `CellAxis::extent`.
fn cell_extent(c0: i32, c1: i32, base: i32, n: i32, wrap: bool) -> vec2<f32> {
    if wrap {
        return vec2<f32>(f32(base + c0), f32(base + c1));
    }
    var lo = -CELL_FAR;
    if c0 != 0 {
        lo = f32(c0 - 1);
    }
    var hi = CELL_FAR;
    if c1 <= n {
        hi = f32(c1 - 1);
    }
    return vec2<f32>(lo, hi);
}

/// The corner texels of a cell along one axis and its local origin. Twin of `CellCorners`.
struct CellCorners {
    t0: i32,
    t1: i32,
    has_origin: bool,
    origin: f32,
}

/// Twin of `CellAxis::corners`.
fn cell_corners(pos: CellPos, n: i32, wrap: bool) -> CellCorners {
    if wrap {
        return CellCorners(pos.cell, select(pos.cell + 1, 0, pos.cell + 1 >= n), true, f32(pos.base + pos.cell));
    }
    let c = pos.cell;
    return CellCorners(clamp(c - 1, 0, n - 1), clamp(c, 0, n - 1), c >= 1 && c < n, f32(c - 1));
}

/// The relief depth of a ray bent by `bend` at parameter s (bend 0: the flat ray, whose
/// parameter is its depth). Twin of `bent_depth`.
fn bent_depth(s: f32, bend: f32) -> f32 {
    return s - bend * s * s;
}

/// The first parameter at or after which a ray bent by `bend`, now at s, is at least m deep: m
/// for the flat ray, else the smaller root of s - bend s^2 = m, or CELL_FAR where it never gets
/// that deep or is past its deep stretch. Twin of `reach_depth`.
fn reach_depth(m: f32, s: f32, bend: f32) -> f32 {
    if bend == 0.0 {
        return m;
    }
    let disc = 1.0 - 4.0 * bend * m;
    if disc < 0.0 {
        return CELL_FAR;
    }
    let root = sqrt(disc);
    if bend > 0.0 && 2.0 * bend * s > 1.0 + root {
        return CELL_FAR;
    }
    return 2.0 * m / (1.0 + root);
}

/// The smallest parameter in [s, s + t_max] where the ray meets the bilinear patch h = (h00,
/// h10, h01, h11), the ray at local (lx, ly) at parameter s moving (qx, qy) per unit of it, its
/// depth bent_depth(s + t, bend); negative when it does not. Twin of `solve_cell`.
fn solve_cell(h: vec4<f32>, lx: f32, ly: f32, qx: f32, qy: f32, s: f32, t_max: f32, bend: f32) -> f32 {
    let d = s;
    let e1 = h.y - h.x;
    let e2 = h.z - h.x;
    let k = h.x - h.y - h.z + h.w;
    let a = k * qx * qy + bend;
    let b = e1 * qx + e2 * qy + k * (lx * qy + qx * ly) - (1.0 - 2.0 * bend * s);
    let c = h.x + e1 * lx + e2 * ly + k * lx * ly - bent_depth(s, bend);
    if c <= 0.0 {
        return d;
    }
    var best = CELL_FAR;
    if abs(a) <= 1.0e-6 * max(abs(b), abs(c)) {
        if b != 0.0 {
            let r = -c / b;
            if r >= 0.0 && r <= t_max && r < best {
                best = r;
            }
        }
    } else {
        let disc = b * b - 4.0 * a * c;
        if disc >= 0.0 {
            var sign = -1.0;
            if b >= 0.0 {
                sign = 1.0;
            }
            let q = -0.5 * (b + sign * sqrt(disc));
            let r1 = q / a;
            if r1 >= 0.0 && r1 <= t_max && r1 < best {
                best = r1;
            }
            if q != 0.0 {
                let r2 = c / q;
                if r2 >= 0.0 && r2 <= t_max && r2 < best {
                    best = r2;
                }
            }
        }
    }
    if best <= t_max {
        return d + best;
    }
    if (a * t_max + b) * t_max + c <= 0.0 {
        return d + t_max;
    }
    return -1.0;
}

/// The smallest level k <= top with 2^k >= max(|sx|, |sy|). Twin of `maxmip_start_level`.
fn maxmip_start_level(sx: f32, sy: f32, top: u32) -> u32 {
    let footprint = max(abs(sx), abs(sy));
    var level = 0u;
    while level < top && f32(1u << level) < footprint {
        level = level + 1u;
    }
    return level;
}

/// The level to resume at after the ray moved from cell `left` to cell `entered` along one axis: the
/// highest bit in which the cell indices differ (top when the period changed), 0 when it did
/// not move. Twin of `climb_level`.
fn climb_level(left: CellPos, entered: CellPos, top: u32) -> u32 {
    if left.base != entered.base {
        return top;
    }
    let diff = u32(left.cell ^ entered.cell);
    if diff == 0u {
        return 0u;
    }
    return min(firstLeadingBit(diff), top);
}

/// The depth at which x0 + sx d leaves [lo, hi] (CELL_FAR when not moving). Twin of `axis_exit`:
/// the same quotient, the border chosen before the one division (a SIMD group whose lanes move
/// both ways would otherwise divide twice).
fn axis_exit(x0: f32, sx: f32, lo: f32, hi: f32) -> f32 {
    let t = (select(lo, hi, sx > 0.0) - x0) / select(1.0, sx, sx != 0.0);
    return select(CELL_FAR, t, sx != 0.0);
}

/// One pyramid fetch: the shallowest depth of block (bx, by) at level. Twin of
/// `MinPyramid::node`.
fn fetch_pyramid(pyramid: texture_2d<f32>, level: u32, bx: i32, by: i32) -> f32 {
    return textureLoad(pyramid, vec2<i32>(bx, by), i32(level)).r;
}

/// A leaf cell's four corner texels (one fetch: one textureGather) and the ray's local position
/// and rate in it: (h, vec4(lx, ly, qx, qy)). Twin of `fetch_cell`.
struct LeafCell {
    h: vec4<f32>,
    local: vec4<f32>,
}

fn fetch_cell(height: texture_2d<f32>, gather_sampler: sampler, px: CellPos, py: CellPos, x: f32, y: f32, sx: f32, sy: f32, size: vec2<i32>, wrap: bool) -> LeafCell {
    let cx = cell_corners(px, size.x, wrap);
    let cy = cell_corners(py, size.y, wrap);
    let h = gather_corners(height, gather_sampler, select(px.cell - 1, px.cell, wrap), select(py.cell - 1, py.cell, wrap), select(ADDRESS_CLAMP, ADDRESS_WRAP, wrap));
    var local = vec4<f32>(0.0);
    if cx.has_origin {
        local.x = x - cx.origin;
        local.z = sx;
    }
    if cy.has_origin {
        local.y = y - cy.origin;
        local.w = sy;
    }
    return LeafCell(h, local);
}

/// Maximum-mipmap tracing of one ray: at most max_iterations fetches; at the cap, the depth
/// reached (in front of the true hit). Twin of `trace_maxmip`.
fn trace_maxmip(height: texture_2d<f32>, gather_sampler: sampler, pyramid: texture_2d<f32>, ray: ViewRay, max_iterations: u32, addressing: u32) -> Trace {
    let size = vec2<f32>(textureDimensions(height));
    let level = maxmip_start_level(ray.slope.x * size.x, ray.slope.y * size.y, textureNumLevels(pyramid) - 1u);
    return trace_maxmip_from(height, gather_sampler, pyramid, ray, 0.0, level, max_iterations, addressing);
}

/// Climbing rules after a block is left (twin of `Climb`): Tevs et al.'s coarsest newly entered
/// level (maxmip), or one level up only from a block with room to spare (depthmap-exact).
const CLIMB_COARSEST: u32 = 0u;
const CLIMB_ROOMY: u32 = 1u;

/// The level to resume at after leaving a block of left_level. Twin of `resume_level`.
fn resume_level(rule: u32, coarsest: u32, left_level: u32, roomy: bool) -> u32 {
    if rule == CLIMB_ROOMY {
        return min(coarsest, left_level + select(0u, 1u, roomy));
    }
    return coarsest;
}

/// As trace_maxmip, from d_start, known to be in front of the first hit, the walk starting at
/// start_level (clamped to the top), with Tevs et al.'s climbing. Twin of `trace_maxmip_from`.
fn trace_maxmip_from(height: texture_2d<f32>, gather_sampler: sampler, pyramid: texture_2d<f32>, ray: ViewRay, d_start: f32, start_level: u32, max_iterations: u32, addressing: u32) -> Trace {
    return walk_pyramid(height, gather_sampler, pyramid, ray, 0.0, d_start, 1.0, start_level, CLIMB_COARSEST, max_iterations, addressing);
}

/// The pyramid walk over [d_start, d_limit] with the climbing rule climb: the first hit there,
/// or d_limit when there is none; at most max_iterations fetches. With bend not 0 the ray is
/// curved: the span and the result are its parameter, its depth bent_depth. Two nested loops,
/// a node phase down to a leaf cell and then one leaf solve: the decisions and fetches of a
/// single loop branching on the level, but a SIMD group runs the leaf body only when its lanes
/// have reached their leaves, not on every iteration (see the twin). Twin of `walk_pyramid`.
fn walk_pyramid(height: texture_2d<f32>, gather_sampler: sampler, pyramid: texture_2d<f32>, ray: ViewRay, bend: f32, d_start: f32, d_limit: f32, start_level: u32, climb: u32, max_iterations: u32, addressing: u32) -> Trace {
    let size = vec2<i32>(textureDimensions(height));
    let wrap = addressing == ADDRESS_WRAP;
    let x0 = ray.entry.x * f32(size.x) - 0.5;
    let y0 = ray.entry.y * f32(size.y) - 0.5;
    let sx = ray.slope.x * f32(size.x);
    let sy = ray.slope.y * f32(size.y);
    let top = textureNumLevels(pyramid) - 1u;
    let cells_x = cell_count(size.x, wrap);
    let cells_y = cell_count(size.y, wrap);
    var level = min(start_level, top);
    var d = d_start;
    var leaf_fetches = 0u;
    var node_fetches = 0u;
    var hit_d = -1.0;
    var left = false;
    var left_level = 0u;
    var roomy = false;
    var left_x = CellPos(0, 0);
    var left_y = CellPos(0, 0);
    var done = false;
    loop {
        // Node phase: skip and descend until the walk reaches a leaf cell (or ends).
        var x = 0.0;
        var y = 0.0;
        var px = CellPos(0, 0);
        var py = CellPos(0, 0);
        var d_exit = 0.0;
        loop {
            if leaf_fetches + node_fetches >= max_iterations {
                done = true;
                break;
            }
            x = x0 + sx * d;
            y = y0 + sy * d;
            px = locate_cell(x, sx, size.x, wrap);
            py = locate_cell(y, sy, size.y, wrap);
            if left {
                let coarsest = max(climb_level(left_x, px, top), climb_level(left_y, py, top));
                level = resume_level(climb, coarsest, left_level, roomy);
                left = false;
            }
            let bx = px.cell >> level;
            let by = py.cell >> level;
            let ex = cell_extent(bx << level, min((bx + 1) << level, cells_x), px.base, size.x, wrap);
            let ey = cell_extent(by << level, min((by + 1) << level, cells_y), py.base, size.y, wrap);
            d_exit = max(min(min(axis_exit(x0, sx, ex.x, ex.y), axis_exit(y0, sy, ey.x, ey.y)), d_limit), d);
            if level == 0u {
                break;
            }
            node_fetches = node_fetches + 1u;
            let m = fetch_pyramid(pyramid, level, bx, by);
            let reach = reach_depth(m, d, bend);
            if reach > d_exit {
                if d_exit >= d_limit {
                    hit_d = d_limit;
                    done = true;
                    break;
                }
                let depth_exit = bent_depth(d_exit, bend);
                roomy = m - depth_exit >= depth_exit - bent_depth(d, bend);
                left_level = level;
                d = d_exit;
                left = true;
                left_x = px;
                left_y = py;
            } else {
                d = max(d, reach);
                level = level - 1u;
            }
        }
        if done {
            break;
        }
        // Leaf phase: the lanes of the group that reached a leaf solve their cells together.
        leaf_fetches = leaf_fetches + 1u;
        let cell = fetch_cell(height, gather_sampler, px, py, x, y, sx, sy, size, wrap);
        let hit = solve_cell(cell.h, cell.local.x, cell.local.y, cell.local.z, cell.local.w, d, d_exit - d, bend);
        if hit >= 0.0 {
            hit_d = hit;
            break;
        }
        if d_exit >= d_limit {
            hit_d = d_limit;
            break;
        }
        let m = min(min(cell.h.x, cell.h.y), min(cell.h.z, cell.h.w));
        let depth_exit = bent_depth(d_exit, bend);
        roomy = m - depth_exit >= depth_exit - bent_depth(d, bend);
        left_level = 0u;
        d = d_exit;
        left = true;
        left_x = px;
        left_y = py;
    }
    if hit_d < 0.0 {
        hit_d = d;
    }
    return Trace(hit_d, leaf_fetches, node_fetches);
}
