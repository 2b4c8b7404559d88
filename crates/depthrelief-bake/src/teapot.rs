//! The Utah teapot as a CPU triangle mesh ([`teapot`]), independent of any GPU API, so that
//! every renderer (the wgpu one's `Mesh::teapot`, an engine plugin on another `wgpu`) builds the
//! same vertices, frames and triangles.
//!
//! Every vertex carries a unit normal, texture coordinates and a unit tangent `T` along `+u`
//! with the sign `w` such that `B = w · cross(N, T)` points along `+v` (glTF's and
//! MikkTSpace's convention); the triangles are counter-clockwise seen from outside.

use glam::DVec3;

mod data;

/// Largest `subdivisions` of [`teapot`]; larger values are clamped to it.
pub const MAX_TEAPOT_SUBDIVISIONS: u32 = 256;

/// Number of Bézier patches of the Utah teapot.
pub const TEAPOT_PATCHES: usize = data::PATCH_COUNT;

/// World length (the teapot is 1 tall) that one uv unit spans on [`teapot`], roughly:
/// each patch's `(s, t)` is scaled by whole numbers of tiles closest to its mean side lengths
/// divided by this.
pub const TEAPOT_UV_TILE: f32 = 0.25;

/// One vertex of [`teapot`]: world position, unit normal, texture coordinates and tangent.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TeapotVertex {
    /// World-space position.
    pub position: [f32; 3],
    /// Unit normal, pointing out of the surface.
    pub normal: [f32; 3],
    /// Texture coordinates (not wrapped; tiling is the sampler's business).
    pub uv: [f32; 2],
    /// Unit tangent along `+u` and the bitangent sign `w` (`B = w · cross(N, T)` along `+v`).
    pub tangent: [f32; 4],
}

/// An indexed triangle list, counter-clockwise front faces seen from outside: what [`teapot`]
/// returns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TeapotMesh {
    /// The vertices, `(n + 1)²` per patch, patch after patch.
    pub vertices: Vec<TeapotVertex>,
    /// Three indices into [`TeapotMesh::vertices`] per triangle.
    pub indices: Vec<u32>,
}

/// The Utah teapot: Newell's 32 bicubic Bézier patches (see
/// `src/teapot/data.rs` for the source of the data), each evaluated on a
/// `subdivisions × subdivisions` grid (clamped to `1..=`[`MAX_TEAPOT_SUBDIVISIONS`]), with
/// the degenerate triangles at the lid's and the bottom's poles left out:
/// `32 · 2 · n² − 8 n` triangles for `n ≥ 2` (52 for `n = 1`, where the spout's lip
/// patches have their corners on one line), `32 (n + 1)²` vertices (patches do not share
/// vertices).
///
/// - **Placement**: y up, 1 tall, `y ∈ [−0.5, 0.5]`, the lid's axis on the y axis, the
///   spout toward `+x` and the handle toward `−x` (data `(x, y, z)`, z up, becomes
///   `(x, z − 1.575, −y) / 3.15`, a rotation and a uniform scale).
/// - **Normals**: `∂p/∂s × ∂p/∂t` of the patch (outward on all 32 patches), normalised;
///   where it vanishes (the lid's top and the bottom's centre, where a row of control
///   points collapses to one point) the derivatives are taken a little inside the patch,
///   toward its neighbouring samples, which gives the limit normal there.
/// - **uv**: per patch `u = k_u (1 − s)`, `v = k_v t` with `s` along the control point
///   columns and `t` along the rows (`(s, t) ∈ [0, 1]²`); `k_u`, `k_v` are the whole
///   numbers (at least 1) nearest to the patch's mean side lengths divided by
///   [`TEAPOT_UV_TILE`], so texels are roughly square and tiles meet at patch edges. `u`
///   runs against `s` so that a texture reads the right way round from outside, as on the
///   sphere.
/// - **Tangents**: `T = ∂p/∂u` made orthogonal to `N` and normalised, `w` from the
///   orientation, the sign of `cross(N, T) · ∂p/∂v` (`−1` everywhere).
///
/// The original data is not watertight: the lid sits a little inside the rim, and the
/// handle's and spout's ends go through the body.
#[must_use]
pub fn teapot(subdivisions: u32) -> TeapotMesh {
    let n = subdivisions.clamp(1, MAX_TEAPOT_SUBDIVISIONS) as usize;
    let per_patch = (n + 1) * (n + 1);
    let mut mesh = TeapotMesh {
        vertices: Vec::with_capacity(TEAPOT_PATCHES * per_patch),
        indices: Vec::with_capacity(TEAPOT_PATCHES * 6 * n * n),
    };
    let to_world = |p: [f64; 3]| DVec3::new(p[0], p[2] - 1.575, -p[1]) / 3.15;
    let mut positions = Vec::with_capacity(per_patch);
    for patch in &data::TEAPOT_PATCHES {
        let cp: [[DVec3; 4]; 4] = std::array::from_fn(|r| {
            std::array::from_fn(|c| to_world(data::TEAPOT_VERTICES[usize::from(patch[4 * r + c])]))
        });
        let (ku, kv) = tile_counts(&cp);
        let size2 = patch_size2(&cp);
        let base = mesh.vertices.len() as u32;
        positions.clear();
        for j in 0..=n {
            let t = j as f64 / n as f64;
            for i in 0..=n {
                let s = i as f64 / n as f64;
                let (p, _, _) = bezier_patch(&cp, s, t);
                let (normal, ds, dt) = patch_frame(&cp, s, t, size2);
                // u = k_u (1 − s), v = k_v t: ∂p/∂u ∝ −∂p/∂s, ∂p/∂v ∝ ∂p/∂t.
                let tangent = orthonormal_tangent(-ds, normal);
                let w = if normal.cross(tangent).dot(dt) < 0.0 {
                    -1.0
                } else {
                    1.0
                };
                positions.push(p);
                let (p, nv, tv) = (p.as_vec3(), normal.as_vec3(), tangent.as_vec3());
                mesh.vertices.push(TeapotVertex {
                    position: p.into(),
                    normal: nv.into(),
                    uv: [(ku * (1.0 - s)) as f32, (kv * t) as f32],
                    tangent: [tv.x, tv.y, tv.z, w],
                });
            }
        }
        let row = n + 1;
        for j in 0..n {
            for i in 0..n {
                let a = j * row + i;
                let (b, c, d) = (a + 1, a + row + 1, a + row);
                // (s, t) = (right, up) seen from outside: counter-clockwise.
                for [x, y, z] in [[a, b, c], [a, c, d]] {
                    if !degenerate(positions[x], positions[y], positions[z]) {
                        mesh.indices.extend_from_slice(&[
                            base + x as u32,
                            base + y as u32,
                            base + z as u32,
                        ]);
                    }
                }
            }
        }
    }
    mesh
}

/// `t` made orthogonal to the unit `n` and normalised; any unit vector orthogonal to `n` where
/// that vanishes. The tangents of [`teapot`] are made so; a renderer can use it to make the
/// tangents of other meshes (read from a file, say) orthonormal the same way.
///
/// ```
/// use depthrelief_bake::glam::DVec3;
/// use depthrelief_bake::teapot::orthonormal_tangent;
///
/// let t = orthonormal_tangent(DVec3::new(1.0, 1.0, 0.0), DVec3::Y);
/// assert!((t - DVec3::X).length() < 1e-12);
/// let t = orthonormal_tangent(DVec3::Y, DVec3::Y);
/// assert!((t.length() - 1.0).abs() < 1e-12 && t.dot(DVec3::Y).abs() < 1e-12);
/// ```
#[must_use]
pub fn orthonormal_tangent(t: DVec3, n: DVec3) -> DVec3 {
    let t = (t - n * n.dot(t)).normalize_or_zero();
    if t == DVec3::ZERO {
        n.any_orthonormal_vector()
    } else {
        t
    }
}

/// The cubic Bernstein polynomials and their derivatives at `t`.
fn bernstein(t: f64) -> ([f64; 4], [f64; 4]) {
    let u = 1.0 - t;
    (
        [u * u * u, 3.0 * t * u * u, 3.0 * t * t * u, t * t * t],
        [
            -3.0 * u * u,
            3.0 * u * u - 6.0 * t * u,
            6.0 * t * u - 3.0 * t * t,
            3.0 * t * t,
        ],
    )
}

/// Point, `∂p/∂s` and `∂p/∂t` of the bicubic patch `cp[row][column]` at `(s, t)`, `s` along
/// the columns and `t` along the rows.
fn bezier_patch(cp: &[[DVec3; 4]; 4], s: f64, t: f64) -> (DVec3, DVec3, DVec3) {
    let (bs, dbs) = bernstein(s);
    let (bt, dbt) = bernstein(t);
    let (mut p, mut ds, mut dt) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
    for (r, row) in cp.iter().enumerate() {
        for (c, &q) in row.iter().enumerate() {
            p += bt[r] * bs[c] * q;
            ds += bt[r] * dbs[c] * q;
            dt += dbt[r] * bs[c] * q;
        }
    }
    (p, ds, dt)
}

/// Squared diagonal of the control points' bounding box.
fn patch_size2(cp: &[[DVec3; 4]; 4]) -> f64 {
    let (lo, hi) = cp.iter().flatten().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), &q| (lo.min(q), hi.max(q)),
    );
    (hi - lo).length_squared()
}

/// Unit normal `∂p/∂s × ∂p/∂t` and the derivatives at `(s, t)`, or, where the normal vanishes
/// (a collapsed edge), a little way toward the patch's centre.
fn patch_frame(cp: &[[DVec3; 4]; 4], s: f64, t: f64, size2: f64) -> (DVec3, DVec3, DVec3) {
    for k in [0.0, 1e-4, 1e-3, 1e-2, 1e-1, 1.0] {
        let (s2, t2) = (s + (0.5 - s) * k, t + (0.5 - t) * k);
        let (_, ds, dt) = bezier_patch(cp, s2, t2);
        let n = ds.cross(dt);
        if n.length() > 1e-10 * size2 {
            return (n.normalize(), ds, dt);
        }
    }
    (DVec3::Y, DVec3::NEG_X, DVec3::Z)
}

/// Whole tile counts `(k_u, k_v)` along `s` and `t` of a patch: its mean side lengths divided
/// by [`TEAPOT_UV_TILE`], rounded, at least 1.
fn tile_counts(cp: &[[DVec3; 4]; 4]) -> (f64, f64) {
    const SAMPLES: usize = 16;
    const LINES: usize = 5;
    let arc = |f: &dyn Fn(f64) -> DVec3| {
        (0..SAMPLES)
            .map(|k| {
                let a = k as f64 / SAMPLES as f64;
                let b = (k + 1) as f64 / SAMPLES as f64;
                (f(b) - f(a)).length()
            })
            .sum::<f64>()
    };
    let mut along_s = 0.0;
    let mut along_t = 0.0;
    for line in 0..LINES {
        let fixed = line as f64 / (LINES - 1) as f64;
        along_s += arc(&|s| bezier_patch(cp, s, fixed).0);
        along_t += arc(&|t| bezier_patch(cp, fixed, t).0);
    }
    let tile = f64::from(TEAPOT_UV_TILE);
    let count = |len: f64| (len / LINES as f64 / tile).round().max(1.0);
    (count(along_s), count(along_t))
}

/// Whether the triangle has (numerically) no area.
fn degenerate(a: DVec3, b: DVec3, c: DVec3) -> bool {
    let longest = (b - a)
        .length_squared()
        .max((c - a).length_squared())
        .max((c - b).length_squared());
    (b - a).cross(c - a).length() <= 1e-9 * longest
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn teapot_vertex_count_and_orthonormal_tangents() {
        let n = 4u32;
        let mesh = teapot(n);
        assert_eq!(mesh.vertices.len(), 32 * ((n + 1) * (n + 1)) as usize);
        assert_eq!(mesh.indices.len() % 3, 0);
        assert!(mesh
            .indices
            .iter()
            .all(|&i| (i as usize) < mesh.vertices.len()));
        for (k, v) in mesh.vertices.iter().enumerate() {
            let normal = glam::Vec3::from(v.normal);
            let tangent = glam::Vec3::new(v.tangent[0], v.tangent[1], v.tangent[2]);
            assert!(
                (tangent.length() - 1.0).abs() < 1e-4,
                "vertex {k}: |T| = {}",
                tangent.length()
            );
            assert!(
                normal.dot(tangent).abs() < 1e-4,
                "vertex {k}: N·T = {}",
                normal.dot(tangent)
            );
        }
    }
}
