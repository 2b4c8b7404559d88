//! Per-vertex curvature of a mesh in its tangent frame: the data a curved view ray needs to
//! bend with the surface and show the relief at the silhouette (`docs/method.md` §10),
//! estimated from the triangles alone so that any mesh a user brings gets it (the teapot, glTF
//! files), and known exactly for the UV sphere.
//!
//! ## The estimator
//!
//! For a vertex `i` with unit normal `n` (out of the surface) and tangent frame `T`, `B`
//! (`B = w · n × T`, as the renderer's), every edge to a neighbour `j` of its one-ring gives the
//! normal curvature along that edge (the circle through both points tangent to the surface at
//! `i`):
//!
//! `κ_e = 2 n · (p_i − p_j) / |p_i − p_j|²`
//!
//! positive where the surface bends away from the normal (convex, a sphere seen from outside),
//! negative where it bends toward it. Euler's formula says that in the tangent plane the normal
//! curvature along the unit direction `(cos φ, sin φ)` (in the `T`, `B` basis) is
//! `κ(φ) = A cos² φ + 2 C cos φ sin φ + D sin² φ`, `[[A, C], [C, D]]` the second fundamental form;
//! `A`, `C`, `D` are fitted to the edges by least squares, with `φ` the direction of each edge
//! projected onto the tangent plane. The vertex's curvatures are `[A, D]`: the normal curvatures
//! along `T` and `B` (the twist `C` is dropped: a quadric aligned with the tangent frame, as
//! Oliveira & Policarpo's per-vertex `a`, `b`).
//!
//! - The one-ring is taken over **welded** positions (vertices closer than [`WELD_TOLERANCE`] of
//!   the bounding box's diagonal are one point), so seams of the uv layout and patch borders
//!   do not halve it, and two copies of a point a rounding apart never make an edge (its `κ_e`
//!   would be noise over a near-zero length). Copies whose normals differ by more than 60°
//!   ([`WELD_NORMAL_COS`]) stay apart: they are other parts touching there (the teapot's handle
//!   and spout end on its body), or a crease.
//! - Where the ring spans fewer than three distinct directions (poles of a UV sphere, a lone
//!   triangle) the fit is singular; the vertex then gets the mean of its edges' `κ_e` on both
//!   axes. A vertex with no edge gets 0 (flat).
//! - Units: 1 / world length. A sphere of radius `R` gives `1/R` on both axes, a cylinder of
//!   radius `R` `1/R` around and 0 along its axis (tested, within 1 % on meshes of 64 segments).

use glam::Vec3;
use std::collections::HashMap;

/// Positions closer than this share of the mesh's bounding-box diagonal are one point (welded).
pub const WELD_TOLERANCE: f64 = 1e-6;

/// Copies of a welded point join one ring only where their normals are within this cosine
/// (60°) of each other.
pub const WELD_NORMAL_COS: f32 = 0.5;

/// The normal curvatures along the tangent and the bitangent of every vertex (1 / world length,
/// positive convex): the estimator of the module docs. `tangents[i].w` is the bitangent sign.
/// Indices out of range and degenerate triangles are skipped.
#[must_use]
pub fn vertex_curvatures(
    positions: &[[f32; 3]],
    normals: &[[f32; 3]],
    tangents: &[[f32; 4]],
    indices: &[u32],
) -> Vec<[f32; 2]> {
    let n = positions.len().min(normals.len()).min(tangents.len());
    // Weld: one id per position, to WELD_TOLERANCE of the bounding box's diagonal (patches
    // evaluated separately meet at positions that differ in the last bits).
    let (lo, hi) = positions[..n].iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(Vec3::from(*p)), hi.max(Vec3::from(*p))),
    );
    let cell = (f64::from((hi - lo).length()) * WELD_TOLERANCE).max(f64::MIN_POSITIVE);
    let mut ids: HashMap<[i64; 3], u32> = HashMap::new();
    let weld: Vec<u32> = positions[..n]
        .iter()
        .map(|p| {
            let key = p.map(|x| (f64::from(x) / cell).round() as i64);
            let next = ids.len() as u32;
            *ids.entry(key).or_insert(next)
        })
        .collect();
    let mut copies: Vec<Vec<u32>> = vec![Vec::new(); ids.len()];
    for (i, &w) in weld.iter().enumerate() {
        copies[w as usize].push(i as u32);
    }
    // Neighbours of each vertex through its own triangles.
    let mut adjacent: Vec<Vec<u32>> = vec![Vec::new(); n];
    for tri in indices.chunks_exact(3) {
        let t = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
        if t.iter().any(|&i| i >= n) {
            continue;
        }
        for (a, b) in [(0, 1), (1, 2), (2, 0)] {
            for (x, y) in [(t[a], t[b]), (t[b], t[a])] {
                if !adjacent[x].contains(&(y as u32)) {
                    adjacent[x].push(y as u32);
                }
            }
        }
    }
    let normal = |i: usize| Vec3::from(normals[i]).normalize_or_zero();
    (0..n)
        .map(|i| {
            let p = Vec3::from(positions[i]);
            let nrm = normal(i);
            let t0 = Vec3::new(tangents[i][0], tangents[i][1], tangents[i][2]);
            let t = (t0 - nrm * nrm.dot(t0)).normalize_or_zero();
            let b = tangents[i][3].signum() * nrm.cross(t);
            // The ring: the neighbours of every copy of this point on the same sheet of surface
            // (a copy whose normal turns by more than WELD_NORMAL_ANGLE belongs to another part
            // that touches here, such as the teapot's handle on its body), one per welded point.
            let mut seen: Vec<u32> = Vec::new();
            let mut ring: Vec<Vec3> = Vec::new();
            for &c in &copies[weld[i] as usize] {
                if normal(c as usize).dot(nrm) < WELD_NORMAL_COS {
                    continue;
                }
                for &j in &adjacent[c as usize] {
                    let w = weld[j as usize];
                    if w != weld[i] && !seen.contains(&w) {
                        seen.push(w);
                        ring.push(Vec3::from(positions[j as usize]));
                    }
                }
            }
            fit_curvature(p, nrm, t, b, ring.into_iter())
        })
        .collect()
}

/// The world length of one uv unit at every vertex, isotropic: over the edges of the vertex's
/// own triangles (not welded: uv seams are real), `W² = Σ |Δp|² / Σ |Δuv|²`. 0 where no edge
/// has a uv extent. With [`vertex_curvatures`], `κ · W` is the curvature in uv units that
/// depthrelief-render's meshes carry.
#[must_use]
pub fn vertex_uv_scales(positions: &[[f32; 3]], uvs: &[[f32; 2]], indices: &[u32]) -> Vec<f32> {
    let n = positions.len().min(uvs.len());
    let mut sums = vec![(0.0f64, 0.0f64); n];
    for tri in indices.chunks_exact(3) {
        let t = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
        if t.iter().any(|&i| i >= n) {
            continue;
        }
        for (a, b) in [(0, 1), (1, 2), (2, 0)] {
            let (i, j) = (t[a], t[b]);
            let dp =
                f64::from((Vec3::from(positions[i]) - Vec3::from(positions[j])).length_squared());
            let du = f64::from(uvs[i][0] - uvs[j][0]);
            let dv = f64::from(uvs[i][1] - uvs[j][1]);
            let duv = du * du + dv * dv;
            for k in [i, j] {
                sums[k].0 += dp;
                sums[k].1 += duv;
            }
        }
    }
    sums.iter()
        .map(|&(p, uv)| {
            if uv > 0.0 {
                (p / uv).sqrt() as f32
            } else {
                0.0
            }
        })
        .collect()
}

/// `[A, D]` of the least-squares fit of Euler's formula to the edges from `p` to `neighbours`.
fn fit_curvature(
    p: Vec3,
    n: Vec3,
    t: Vec3,
    b: Vec3,
    neighbours: impl Iterator<Item = Vec3>,
) -> [f32; 2] {
    if n == Vec3::ZERO || t == Vec3::ZERO {
        return [0.0, 0.0];
    }
    // Normal equations of κ_e ≈ A c² + 2C c s + D s², in f64.
    let mut m = [[0.0f64; 3]; 3];
    let mut r = [0.0f64; 3];
    let (mut sum, mut count) = (0.0f64, 0u32);
    for q in neighbours {
        let e = f64::from((p - q).length_squared());
        if e <= 0.0 {
            continue;
        }
        let kappa = 2.0 * f64::from(n.dot(p - q)) / e;
        let d = q - p;
        let dt = d - n * n.dot(d);
        let len = dt.length();
        if len <= 0.0 {
            continue;
        }
        let (c, s) = (f64::from(dt.dot(t) / len), f64::from(dt.dot(b) / len));
        let row = [c * c, 2.0 * c * s, s * s];
        for a in 0..3 {
            for k in 0..3 {
                m[a][k] += row[a] * row[k];
            }
            r[a] += row[a] * kappa;
        }
        sum += kappa;
        count += 1;
    }
    if count == 0 {
        return [0.0, 0.0];
    }
    match solve3(m, r) {
        Some([a, _, d]) => [a as f32, d as f32],
        None => {
            let mean = (sum / f64::from(count)) as f32;
            [mean, mean]
        }
    }
}

/// Solves `m x = r` by Cramer's rule; `None` when `m` is (nearly) singular.
fn solve3(m: [[f64; 3]; 3], r: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&m);
    let scale: f64 = m
        .iter()
        .flatten()
        .map(|x| x.abs())
        .sum::<f64>()
        .max(f64::MIN_POSITIVE);
    if d.abs() <= 1e-9 * scale * scale * scale {
        return None;
    }
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut mk = m;
        for row in 0..3 {
            mk[row][k] = r[row];
        }
        *xk = det(&mk) / d;
    }
    Some(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::{PI, TAU};

    type Grid = (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<[f32; 4]>, Vec<u32>);

    /// A grid mesh of `(s, t)` in `[0, 1]²` through `f` returning position, normal, tangent.
    fn grid(nu: u32, nv: u32, f: impl Fn(f32, f32) -> ([f32; 3], [f32; 3], [f32; 4])) -> Grid {
        let (mut p, mut n, mut t, mut idx) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for j in 0..=nv {
            for i in 0..=nu {
                let (a, b, c) = f(i as f32 / nu as f32, j as f32 / nv as f32);
                p.push(a);
                n.push(b);
                t.push(c);
            }
        }
        let row = nu + 1;
        for j in 0..nv {
            for i in 0..nu {
                let (a, b, c, d) = (
                    j * row + i,
                    j * row + i + 1,
                    (j + 1) * row + i + 1,
                    (j + 1) * row + i,
                );
                idx.extend_from_slice(&[a, b, c, a, c, d]);
            }
        }
        (p, n, t, idx)
    }

    #[test]
    fn a_sphere_of_radius_two_has_curvature_one_half_on_both_axes() {
        let r = 2.0f32;
        let (p, n, t, idx) = grid(64, 32, |s, v| {
            let (phi, theta) = (TAU * s, PI * v);
            let dir = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            );
            let tan = Vec3::new(-phi.sin(), 0.0, phi.cos());
            ((dir * r).into(), dir.into(), [tan.x, tan.y, tan.z, 1.0])
        });
        let k = vertex_curvatures(&p, &n, &t, &idx);
        // Away from the poles (where the grid degenerates) and including the welded seam.
        for (i, kv) in k.iter().enumerate() {
            let j = i / 65;
            if (4..=28).contains(&j) {
                for c in kv {
                    assert!((c - 0.5).abs() < 0.005, "vertex {i}: {kv:?}");
                }
            }
        }
    }

    #[test]
    fn a_cylinder_bends_around_and_not_along_its_axis() {
        let r = 0.5f32;
        let (p, n, t, idx) = grid(64, 8, |s, v| {
            let phi = TAU * s;
            let dir = Vec3::new(phi.cos(), 0.0, phi.sin());
            let tan = Vec3::new(-phi.sin(), 0.0, phi.cos());
            let pos = dir * r + Vec3::Y * v;
            (pos.into(), dir.into(), [tan.x, tan.y, tan.z, 1.0])
        });
        let k = vertex_curvatures(&p, &n, &t, &idx);
        for (i, kv) in k.iter().enumerate() {
            let j = i / 65;
            if (1..8).contains(&j) {
                assert!((kv[0] - 2.0).abs() < 0.02, "vertex {i}: {kv:?}");
                assert!(kv[1].abs() < 0.02, "vertex {i}: {kv:?}");
            }
        }
        // Seen from inside (normals and so the sign flipped), the same surface is concave.
        let inward: Vec<[f32; 3]> = n.iter().map(|v| v.map(|x| -x)).collect();
        let k = vertex_curvatures(&p, &inward, &t, &idx);
        assert!(
            (k[3 * 65 + 10][0] + 2.0).abs() < 0.02,
            "{:?}",
            k[3 * 65 + 10]
        );
    }

    #[test]
    fn the_uv_scale_of_a_stretched_grid() {
        // x spans 2 world units per uv unit, z 2 as well: W = 2 everywhere.
        let (p, _, _, idx) = grid(4, 4, |s, v| {
            (
                [2.0 * s, 0.0, 2.0 * v],
                [0.0, 1.0, 0.0],
                [1.0, 0.0, 0.0, 1.0],
            )
        });
        let uv: Vec<[f32; 2]> = (0..25)
            .map(|i| [(i % 5) as f32 / 4.0, (i / 5) as f32 / 4.0])
            .collect();
        for w in vertex_uv_scales(&p, &uv, &idx) {
            assert!((w - 2.0).abs() < 1e-5, "{w}");
        }
    }

    #[test]
    fn a_plane_is_flat_and_bad_input_is_skipped() {
        let (p, n, t, mut idx) = grid(4, 4, |s, v| {
            ([s, 0.0, v], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0, 1.0])
        });
        idx.extend_from_slice(&[0, 1, 999]);
        let k = vertex_curvatures(&p, &n, &t, &idx);
        assert_eq!(k.len(), p.len());
        assert!(k.iter().flatten().all(|c| c.abs() < 1e-6), "{k:?}");
        assert_eq!(
            vertex_curvatures(&p, &n, &t, &[]),
            vec![[0.0, 0.0]; p.len()]
        );
    }

    #[test]
    fn the_teapot_is_mostly_convex_and_finite_everywhere() {
        let m = crate::teapot::teapot(8);
        let p: Vec<[f32; 3]> = m.vertices.iter().map(|v| v.position).collect();
        let n: Vec<[f32; 3]> = m.vertices.iter().map(|v| v.normal).collect();
        let t: Vec<[f32; 4]> = m.vertices.iter().map(|v| v.tangent).collect();
        let k = vertex_curvatures(&p, &n, &t, &m.indices);
        assert!(k.iter().flatten().all(|c| c.is_finite()));
        let convex = k.iter().filter(|c| c[0] + c[1] > 0.0).count();
        // The body, spout and lid bulge out; the handle's inner side and the lid's rim do not.
        assert!(convex * 10 > k.len() * 7, "{convex} of {} convex", k.len());
        // At the body's widest ring the normal is horizontal and the surface of revolution
        // curves by 1 / r along the parallel: one of the two axes must read that.
        // Vertices are patch-major, (8 + 1)² per patch: the body is patches 4 to 11.
        let body = 4 * 81..12 * 81;
        let radius = |q: &[f32; 3]| q[0].hypot(q[2]);
        let r_max = p[body.clone()].iter().map(radius).fold(0.0, f32::max);
        let mut checked = 0;
        for i in body {
            if radius(&p[i]) > 0.995 * r_max && n[i][1].abs() < 0.05 {
                let want = 1.0 / radius(&p[i]);
                let got = k[i];
                let err = (got[0] - want).abs().min((got[1] - want).abs());
                assert!(err < 0.05 * want, "vertex {i}: {got:?}, 1/r = {want}");
                checked += 1;
            }
        }
        assert!(checked >= 8, "{checked} vertices on the widest ring");
    }
}
