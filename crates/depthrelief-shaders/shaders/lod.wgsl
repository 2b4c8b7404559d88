// depthrelief: footprint-aware tracing and shading. WGSL twin of `depthrelief_bake::lod` and of
// the footprint-aware shading of `depthrelief_bake::horizon` (same names, same f32 arithmetic).
// Needs common.wgsl.
//
// The mean mip chain's levels from 1 up live in one atlas texture (`mips`, R32Float): level l
// is a block of (w_l + 2) x (h_l + 2) texels whose border holds the addressed neighbours (the
// far side with wrap, the edge with clamp), the blocks side by side from x = 0 in level order,
// w_l = max(1, ceil(w_{l-1} / 2)) as `MeanMips` halves; so one textureGather reads any bilinear
// cell of any level, exactly as `HeightField::corners` addresses it, with no fix-up.
// `depthrelief_shaders::mip_atlas` builds it. Level 0 is the height texture itself.

/// Twin of `LOD_BLEND_BAND`.
const LOD_BLEND_BAND: f32 = 0.5;
/// Twin of `LOD_MIN_STEPS`.
const LOD_MIN_STEPS: u32 = 4u;

/// The footprint in texels of a pixel whose uv changes by duv_dx and duv_dy per pixel. Twin of
/// `footprint_texels`.
fn footprint_texels(duv_dx: vec2<f32>, duv_dy: vec2<f32>, size: vec2<f32>) -> f32 {
    let a = duv_dx * size;
    let b = duv_dy * size;
    return max(sqrt(a.x * a.x + a.y * a.y), sqrt(b.x * b.x + b.y * b.y));
}

/// max(0, log2(footprint) + bias); 0 for NaN or a footprint <= 0. Twin of `lod_level`.
fn lod_level(footprint: f32, bias: f32) -> f32 {
    if !(footprint > 0.0) {
        return 0.0;
    }
    return max(log2(min(footprint, 3.4028235e38)) + bias, 0.0);
}

/// Twin of `fade_weight`.
fn fade_weight(level: f32, start: f32, width: f32) -> f32 {
    return clamp((level - start) / width, 0.0, 1.0);
}

/// Twin of `blend_weight`.
fn blend_weight(level: f32) -> f32 {
    let f = level - floor(level);
    return clamp((f - (1.0 - LOD_BLEND_BAND)) / LOD_BLEND_BAND, 0.0, 1.0);
}

/// Twin of `lod_binary`.
fn lod_binary(n: u32, level: f32) -> u32 {
    if level < 1.0 {
        return n;
    }
    let whole = u32(min(floor(level), 32.0));
    return max(n - min(whole, n), min(n, 2u));
}

/// Twin of `lod_steps`.
fn lod_steps(n: u32, level: f32) -> u32 {
    if level <= 0.0 {
        return n;
    }
    let scaled = u32(ceil(f32(n) * exp2(-level)));
    return max(scaled, min(n, LOD_MIN_STEPS));
}

/// A pixel's level of detail. Twin of `Lod`.
struct Lod {
    level: f32,
    fade: f32,
}

/// The level and fade of a footprint. Twin of `LodParams::lod`.
fn lod_of(footprint: f32, bias: f32, fade_start: f32, fade_width: f32) -> Lod {
    let level = lod_level(footprint, bias);
    return Lod(level, fade_weight(level, fade_start, fade_width));
}

/// The number of levels above level 0 of a chain whose level 0 is `size` (halving with ceil
/// down to 1 x 1). Twin of `MeanMips::top`.
fn mip_top(size: vec2<i32>) -> u32 {
    var s = size;
    var top = 0u;
    loop {
        if s.x <= 1 && s.y <= 1 {
            break;
        }
        s = max((s + vec2<i32>(1)) >> vec2<u32>(1u), vec2<i32>(1));
        top = top + 1u;
    }
    return top;
}

/// The atlas rectangle (x of the block's first interior texel, y of it, w, h) of level l >= 1 of
/// the chain whose level 0 is `size`.
fn mip_rect(size: vec2<i32>, l: u32) -> vec4<i32> {
    var s = size;
    var x = 0;
    for (var k = 1u; k <= l; k = k + 1u) {
        s = max((s + vec2<i32>(1)) >> vec2<u32>(1u), vec2<i32>(1));
        if k < l {
            x = x + s.x + 2;
        }
    }
    return vec4<i32>(x + 1, 1, s.x, s.y);
}

/// The surface a trace reads: level floor(L) blended into the next by `weight`. `fine` and
/// `coarse` are atlas rectangles (`mip_rect`); a rectangle of width 0 is level 0, the height
/// texture. Twin of `Surface`.
struct Surface {
    fine: vec4<i32>,
    coarse: vec4<i32>,
    weight: f32,
    level: f32,
}

/// The height field itself. Twin of `Surface::base`.
fn surface_base() -> Surface {
    return Surface(vec4<i32>(0), vec4<i32>(0), 0.0, 0.0);
}

/// The surface at `level` of the chain of a height texture of `size`. Twin of
/// `Surface::at_level`.
fn surface_at_level(size: vec2<i32>, level_in: f32) -> Surface {
    if !(level_in > 0.0) {
        return surface_base();
    }
    let top = mip_top(size);
    let level = min(level_in, f32(top));
    let l = u32(floor(level));
    var weight = blend_weight(level);
    if level >= f32(top) {
        weight = 0.0;
    }
    var fine = vec4<i32>(0);
    if l >= 1u {
        fine = mip_rect(size, l);
    }
    let coarse = mip_rect(size, min(l + 1u, top));
    return Surface(fine, coarse, weight, level);
}

/// Texture instructions per sample: 1, or 2 inside the blend band. Twin of
/// `Surface::fetches_per_sample`.
fn surface_fetches(s: Surface) -> u32 {
    if s.weight > 0.0 {
        return 2u;
    }
    return 1u;
}

/// The bilinear depth at uv of the level at atlas rectangle r: one textureGather.
fn sample_mip(mips: texture_2d<f32>, gather_sampler: sampler, r: vec4<i32>, uv: vec2<f32>, addressing: u32) -> f32 {
    let x = uv.x * f32(r.z) - 0.5;
    let y = uv.y * f32(r.w) - 0.5;
    let x0 = floor(x);
    let y0 = floor(y);
    var i = i32(x0);
    var j = i32(y0);
    if addressing == ADDRESS_WRAP {
        i = wrap_index(i, r.z);
        j = wrap_index(j, r.w);
    } else {
        i = clamp(i, -1, r.z - 1);
        j = clamp(j, -1, r.w - 1);
    }
    let atlas = vec2<f32>(textureDimensions(mips));
    let corner = vec2<f32>(f32(r.x + i + 1), f32(r.y + j + 1)) / atlas;
    let h = textureGather(0, mips, gather_sampler, corner).wzxy;
    let fx = x - x0;
    let fy = y - y0;
    let top = h.x + (h.y - h.x) * fx;
    let bottom = h.z + (h.w - h.z) * fx;
    return top + (bottom - top) * fy;
}

/// The depth at uv on surface s (`surface_fetches` fetches, not counted here). Twin of
/// `Surface::sample`.
fn sample_surface(height: texture_2d<f32>, mips: texture_2d<f32>, gather_sampler: sampler, s: Surface, uv: vec2<f32>, addressing: u32) -> f32 {
    var a: f32;
    if s.fine.z == 0 {
        a = sample_height(height, gather_sampler, uv, addressing);
    } else {
        a = sample_mip(mips, gather_sampler, s.fine, uv, addressing);
    }
    if s.weight > 0.0 {
        let b = sample_mip(mips, gather_sampler, s.coarse, uv, addressing);
        return a + (b - a) * s.weight;
    }
    return a;
}

/// The layers of POM at level. Twin of `pom_lod_layers`.
fn pom_lod_layers(max_layers: f32, level: f32) -> f32 {
    if level <= 0.0 {
        return max_layers;
    }
    return max(max_layers * exp2(-level), min(max_layers, f32(LOD_MIN_STEPS)));
}

// ---- footprint-aware shading

/// The prefiltered shading normal at level and uv: level 0's exact normal blended into the mean
/// normals' level 1 below level 1, the mean normals' trilinear sample above (`normals` holds
/// them as mip levels, level 0 the per-texel normals; `filter_sampler` filters linearly in uv
/// and between levels). Twin of `mean_normal`.
fn mean_normal(height: texture_2d<f32>, gather_sampler: sampler, normals: texture_2d<f32>, filter_sampler: sampler, level_in: f32, uv: vec2<f32>, depth_scale: f32, addressing: u32) -> vec3<f32> {
    let top = f32(textureNumLevels(normals) - 1u);
    let level = clamp(level_in, 0.0, top);
    if level < 1.0 {
        let n0 = tangent_normal(height, gather_sampler, uv, depth_scale, addressing);
        if level <= 0.0 {
            return n0;
        }
        let n1 = textureSampleLevel(normals, filter_sampler, uv, 1.0).xyz;
        return n0 + (n1 - n0) * level;
    }
    return textureSampleLevel(normals, filter_sampler, uv, level).xyz;
}

/// Lambert with a mean of unit normals, not renormalised. Twin of `shade_mean_normal`.
fn shade_mean_normal(albedo_rgb: vec3<f32>, normal_t: vec3<f32>, light_t: vec3<f32>) -> vec3<f32> {
    var l = vec3<f32>(0.0);
    if dot(light_t, light_t) > 0.0 {
        l = normalize(light_t);
    }
    let horizon = clamp(10.0 * l.z, 0.0, 1.0);
    let k = AMBIENT + (1.0 - AMBIENT) * max(dot(normal_t, l), 0.0) * horizon;
    return albedo_rgb * k;
}

/// What a block shows along one direction: the mean visible normal and depth. Twin of
/// `VisibleSample`.
struct VisibleSample {
    normal: vec3<f32>,
    depth: f32,
}

/// Twin of `VISIBLE_LEVEL_BIAS`: the levels added to a pixel's level where it reads the
/// visible means (a trilinear read filters twice as wide as the pixel's box).
const VISIBLE_LEVEL_BIAS: f32 = -1.5;

/// Twin of `VISIBLE_POLAR_STRETCH`: ring j of the visible means lies at
/// atan(k * tan(j * 90° / polar)), so a view's ring coordinate is atan(tan θ / k) / step.
const VISIBLE_POLAR_STRETCH: f32 = 3.0;

/// Twin of `VisibleMeans::FETCHES`.
const VISIBLE_FETCHES: u32 = 4u;

/// The visible means along the tangent-space view v at uv to a pixel of level `level`: the four
/// directions around v blended bilinearly in the rings' coordinate atan(tan θ / k) and azimuth
/// (layer = ring * azimuth + bin), each one trilinear sample of its layer (mip level = level +
/// VISIBLE_LEVEL_BIAS − base, clamped). Twin of `VisibleMeans::sample`.
fn sample_visible(visible: texture_2d_array<f32>, filter_sampler: sampler, v: vec3<f32>, uv: vec2<f32>, level: f32, base: u32, azimuth: u32, polar: u32) -> VisibleSample {
    let horizontal = sqrt(v.x * v.x + v.y * v.y);
    let psi = atan2(horizontal, -v.z * VISIBLE_POLAR_STRETCH);
    let polar_step = 1.5707964 / f32(polar);
    let azimuth_step = 6.2831855 / f32(azimuth);
    let tp = max(psi / polar_step, 0.0);
    let j0 = min(u32(floor(tp)), polar - 1u);
    let j1 = min(j0 + 1u, polar - 1u);
    var wj = 0.0;
    if j1 != j0 {
        wj = clamp(tp - f32(j0), 0.0, 1.0);
    }
    var phi = atan2(v.y, v.x);
    if phi < 0.0 {
        phi = phi + 6.2831855;
    }
    let kp = phi / azimuth_step;
    let k0f = floor(kp);
    let wk = clamp(kp - k0f, 0.0, 1.0);
    let k0 = u32(k0f) % azimuth;
    let k1 = (k0 + 1u) % azimuth;
    let top = f32(textureNumLevels(visible) - 1u);
    let m = clamp(level + VISIBLE_LEVEL_BIAS - f32(base), 0.0, top);
    let acc = textureSampleLevel(visible, filter_sampler, uv, j0 * azimuth + k0, m) * ((1.0 - wj) * (1.0 - wk))
        + textureSampleLevel(visible, filter_sampler, uv, j0 * azimuth + k1, m) * ((1.0 - wj) * wk)
        + textureSampleLevel(visible, filter_sampler, uv, j1 * azimuth + k0, m) * (wj * (1.0 - wk))
        + textureSampleLevel(visible, filter_sampler, uv, j1 * azimuth + k1, m) * (wj * wk);
    return VisibleSample(acc.xyz, acc.w);
}

/// The standard normal distribution function (Abramowitz–Stegun 7.1.26). Twin of
/// `normal_cdf`.
fn normal_cdf(x: f32) -> f32 {
    let z = abs(x) * 0.70710677;
    let t = 1.0 / (1.0 + 0.3275911 * z);
    let poly = t * (0.2548296 + t * (-0.28449672 + t * (1.4214138 + t * (-1.4531521 + t * 1.0614054))));
    let erf = 1.0 - poly * exp(-z * z);
    if x >= 0.0 {
        return 0.5 * (1.0 + erf);
    }
    return 0.5 * (1.0 - erf);
}

/// The mean of max(0, n·l) over the visible normals of s. Twin of `visible_lambert`.
fn visible_lambert(s: VisibleSample, l: vec3<f32>) -> f32 {
    let m = dot(s.normal, l);
    let len2 = min(dot(s.normal, s.normal), 1.0);
    var mu = 0.0;
    if len2 > 0.0 {
        mu = dot(normalize(s.normal), l);
    }
    let variance = (1.0 - len2) * (1.0 - mu * mu) * 0.5;
    if variance < 1e-8 {
        return max(m, 0.0);
    }
    let sigma = sqrt(variance);
    let r = m / sigma;
    let pdf = 0.3989423 * exp(-0.5 * r * r);
    return max(m * normal_cdf(r) + sigma * pdf, 0.0);
}

/// The colour of what s shows under the tangent-space light. Twin of `shade_visible`.
fn shade_visible(s: VisibleSample, light_t: vec3<f32>) -> vec3<f32> {
    var l = vec3<f32>(0.0);
    if dot(light_t, light_t) > 0.0 {
        l = normalize(light_t);
    }
    let horizon = clamp(10.0 * l.z, 0.0, 1.0);
    let k = AMBIENT + (1.0 - AMBIENT) * visible_lambert(s, l) * horizon;
    return albedo(s.depth) * k;
}
