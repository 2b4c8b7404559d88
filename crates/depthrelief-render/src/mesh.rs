//! Triangle meshes for the renderer: the analytic plane and sphere of
//! [`depthrelief_bake::scene`] (same positions, texture coordinates and tangent frames, so that
//! GPU renders match the CPU scenes), the Utah teapot of [`depthrelief_bake::teapot`], and glTF
//! 2.0 files.
//!
//! ## Conventions
//!
//! Every [`Mesh`] is an indexed triangle list whose front faces are **counter-clockwise** seen
//! from the side the normal points to (from outside). Every [`Vertex`] carries a unit normal,
//! texture coordinates and a unit tangent `T` along `+u` with the sign `w` such that
//! `B = w · cross(N, T)` points along `+v` (the sign the `mikktspace` crate returns). A glTF
//! file's `w` is the opposite (its `w · N × T` points along `-v`, the +Y of its normal maps with
//! v growing downward, as Bevy reads it): [`Mesh::from_gltf`] negates it.
//!
//! | mesh | surface | uv | `T` | `B` | `w` |
//! |---|---|---|---|---|---|
//! | [`Mesh::plane`] | `y = 0`, `N = +Y` | `(x, z)` | `+X` | `+Z` | `−1` |
//! | [`Mesh::uv_sphere`] | unit sphere, `N = p` | `(−tiles_u φ / 2π, tiles_v ϑ / π)` | `(sin φ, 0, −cos φ)` | `(cos ϑ cos φ, −sin ϑ, cos ϑ sin φ)` | `−1` |
//! | [`Mesh::teapot`] | Newell's patches | per patch, see there | `∂p/∂u` | `∂p/∂v` | `−1` |
//!
//! with `p(φ, ϑ) = (sin ϑ cos φ, cos ϑ, sin ϑ sin φ)`. The three built-in meshes have the
//! scene's left-handed frame (`T × B = −N`): a texture seen from outside reads the right way
//! round, `u` to the right and `v` downward, as image rows do.

use crate::vertex::Vertex;
use depthrelief_bake::teapot::orthonormal_tangent;
use glam::{DVec3, Mat3, Mat4, Vec2, Vec3, Vec4};
use std::collections::HashMap;
use std::f64::consts::{PI, TAU};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Largest `subdivisions` of [`Mesh::plane`] and `segments` / `rings` of [`Mesh::uv_sphere`];
/// larger values are clamped to it (so that every index fits a `u32`).
pub const MAX_GRID: u32 = 4096;

pub use depthrelief_bake::teapot::{MAX_TEAPOT_SUBDIVISIONS, TEAPOT_PATCHES, TEAPOT_UV_TILE};

/// Errors of mesh loading and tangent generation.
#[derive(Debug, Error)]
pub enum MeshError {
    /// The file cannot be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// The glTF is malformed, or a buffer cannot be loaded or read.
    #[error("glTF {}: {reason}", path.display())]
    Gltf {
        /// The file (or the name given to [`Mesh::from_gltf_slice`]).
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A primitive has no `TEXCOORD_0`: relief mapping needs texture coordinates.
    #[error("glTF {}: a primitive has no TEXCOORD_0 (relief mapping needs texture coordinates; add a UV map in the modelling tool)", path.display())]
    NoUv {
        /// The file.
        path: PathBuf,
    },
    /// A primitive is not a triangle list.
    #[error("glTF {}: primitive mode {mode} is not supported, only triangle lists (mode 4)", path.display())]
    NotTriangles {
        /// The file.
        path: PathBuf,
        /// The primitive's mode, e.g. `TriangleStrip (5)`.
        mode: String,
    },
    /// The scene has no triangles.
    #[error("glTF {}: no triangles in the scene", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// MikkTSpace gave up: no triangles, an index out of range, or an index count that is not
    /// a multiple of 3.
    #[error("MikkTSpace could not generate tangents (no triangles, an index out of range or an index count not a multiple of 3)")]
    TangentsFailed,
}

/// An indexed triangle list, counter-clockwise front faces seen from outside (see the
/// [module documentation](self) for the frame conventions).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// The vertices.
    pub vertices: Vec<Vertex>,
    /// Three indices into [`Mesh::vertices`] per triangle.
    pub indices: Vec<u32>,
}

impl Mesh {
    /// The mesh the GPU draws for an analytic scene of `depthrelief_bake::scene`: the plane of
    /// half extent 400 (64 × 64 quads) for the plane and the ground (beyond what their cameras
    /// see; the ground's square is [`GROUND_HALF_EXTENT`](depthrelief_bake::scene::GROUND_HALF_EXTENT)),
    /// the scene sphere (128 × 64) for the sphere.
    #[must_use]
    pub fn for_scene(kind: depthrelief_bake::scene::SceneKind) -> Self {
        use depthrelief_bake::scene::{SceneKind, GROUND_HALF_EXTENT};
        match kind {
            SceneKind::Plane | SceneKind::Ground => Self::plane(GROUND_HALF_EXTENT as f32, 64),
            SceneKind::Sphere => Self::scene_sphere(128, 64),
        }
    }

    /// The square `[−h, h] × [−h, h]` of the plane `y = 0` (`h = |half_extent|`), split into
    /// `subdivisions × subdivisions` cells (clamped to `1..=`[`MAX_GRID`]), as in
    /// [`SceneKind::Plane`](depthrelief_bake::scene::SceneKind::Plane): `N = +Y`, uv `= (x, z)`
    /// (one uv unit per world unit), `T = +X`, `B = +Z`, `w = −1`. A zero or non-finite
    /// `half_extent` gives a mesh of zero size at the origin.
    #[must_use]
    pub fn plane(half_extent: f32, subdivisions: u32) -> Mesh {
        let n = subdivisions.clamp(1, MAX_GRID);
        let h = if half_extent.is_finite() {
            f64::from(half_extent.abs())
        } else {
            0.0
        };
        let row = n + 1;
        let mut vertices = Vec::with_capacity((row * row) as usize);
        for j in 0..=n {
            let z = (-h + 2.0 * h * f64::from(j) / f64::from(n)) as f32;
            for i in 0..=n {
                let x = (-h + 2.0 * h * f64::from(i) / f64::from(n)) as f32;
                vertices.push(Vertex {
                    position: [x, 0.0, z],
                    normal: [0.0, 1.0, 0.0],
                    uv: [x, z],
                    tangent: [1.0, 0.0, 0.0, -1.0],
                    curvature: [0.0, 0.0],
                });
            }
        }
        let mut indices = Vec::with_capacity((6 * n * n) as usize);
        for j in 0..n {
            for i in 0..n {
                let a = j * row + i;
                let (b, c, d) = (a + 1, a + row + 1, a + row);
                // Seen from +Y (x to the right, z toward the viewer's bottom) these wind CCW.
                indices.extend_from_slice(&[a, c, b, a, d, c]);
            }
        }
        Mesh { vertices, indices }
    }

    /// The unit sphere at the origin, `segments` around the axis (clamped to
    /// `3..=`[`MAX_GRID`]) by `rings` from pole to pole (clamped to `2..=`[`MAX_GRID`]), as in
    /// [`SceneKind::Sphere`](depthrelief_bake::scene::SceneKind::Sphere):
    /// `p(φ, ϑ) = (sin ϑ cos φ, cos ϑ, sin ϑ sin φ)`, `N = p`,
    /// uv `= (−tiles_u · φ / 2π, tiles_v · ϑ / π)`, `T = (sin φ, 0, −cos φ)`,
    /// `B = (cos ϑ cos φ, −sin ϑ, cos ϑ sin φ)`, `w = −1` (for positive tiles; a negative tile
    /// count flips its axis and the frame follows; a non-finite one is taken as 0). The scene
    /// uses
    /// [`SPHERE_TILES_U`](depthrelief_bake::scene::SPHERE_TILES_U) ×
    /// [`SPHERE_TILES_V`](depthrelief_bake::scene::SPHERE_TILES_V) `= 8 × 4`, see
    /// [`Mesh::scene_sphere`].
    ///
    /// `φ` runs over `[0, 2π]`: the seam column (`φ = 0` and `φ = 2π`, `u = 0` and
    /// `u = −tiles_u`) is duplicated so that uv is continuous over every triangle. Each pole
    /// has one vertex per segment, at the segment's middle longitude, with that longitude's
    /// tangent (the ring's tangent), so the pole triangles are not degenerate.
    #[must_use]
    pub fn uv_sphere(segments: u32, rings: u32, tiles_u: f32, tiles_v: f32) -> Mesh {
        let seg = segments.clamp(3, MAX_GRID);
        let rings = rings.clamp(2, MAX_GRID);
        let finite = |x: f32| if x.is_finite() { f64::from(x) } else { 0.0 };
        let (tu, tv) = (finite(tiles_u), finite(tiles_v));
        let su = if tu < 0.0 { -1.0 } else { 1.0 };
        let sv = if tv < 0.0 { -1.0 } else { 1.0 };
        let w = -(su * sv) as f32;
        // The unit sphere curves by 1 / world unit in every direction; in uv units that is the
        // world length of a uv unit, isotropic: the geometric mean of u's at the equator and
        // v's (π/4 for the scene's tiling, `depthrelief_bake::curved::sphere_shell_curvature`).
        let k = ((TAU / tu.abs().max(1e-6)) * (PI / tv.abs().max(1e-6))).sqrt() as f32;
        let vertex = |phi: f64, theta: f64, pole: Option<f64>| {
            let (sin_p, cos_p) = phi.sin_cos();
            let (sin_t, cos_t) = theta.sin_cos();
            let p = match pole {
                Some(y) => DVec3::new(0.0, y, 0.0),
                None => DVec3::new(sin_t * cos_p, cos_t, sin_t * sin_p),
            };
            let t = su * DVec3::new(sin_p, 0.0, -cos_p);
            let p = p.as_vec3();
            let t = t.as_vec3();
            Vertex {
                position: p.into(),
                normal: p.into(),
                uv: [(-tu * phi / TAU) as f32, (tv * theta / PI) as f32],
                tangent: [t.x, t.y, t.z, w],
                curvature: [k, k],
            }
        };
        let row = seg + 1;
        let mut vertices = Vec::with_capacity((row * (rings - 1) + 2 * seg) as usize);
        // North pole: one vertex per segment, at the segment's middle.
        for i in 0..seg {
            let phi = TAU * (f64::from(i) + 0.5) / f64::from(seg);
            vertices.push(vertex(phi, 0.0, Some(1.0)));
        }
        for j in 1..rings {
            let theta = PI * f64::from(j) / f64::from(rings);
            for i in 0..=seg {
                let phi = TAU * f64::from(i) / f64::from(seg);
                vertices.push(vertex(phi, theta, None));
            }
        }
        let south = vertices.len() as u32;
        for i in 0..seg {
            let phi = TAU * (f64::from(i) + 0.5) / f64::from(seg);
            vertices.push(vertex(phi, PI, Some(-1.0)));
        }
        // Ring j (1 ≤ j < rings), column i.
        let at = |j: u32, i: u32| seg + (j - 1) * row + i;
        let mut indices = Vec::with_capacity((6 * seg * (rings - 1)) as usize);
        // Seen from outside, φ (column) grows to the left and ϑ (ring) downward.
        for i in 0..seg {
            indices.extend_from_slice(&[i, at(1, i + 1), at(1, i)]);
        }
        for j in 1..rings - 1 {
            for i in 0..seg {
                let (a, b, c, d) = (at(j, i), at(j, i + 1), at(j + 1, i + 1), at(j + 1, i));
                indices.extend_from_slice(&[a, b, c, a, c, d]);
            }
        }
        for i in 0..seg {
            indices.extend_from_slice(&[at(rings - 1, i), at(rings - 1, i + 1), south + i]);
        }
        Mesh { vertices, indices }
    }

    /// [`Mesh::uv_sphere`] with the scene's tiling,
    /// [`SPHERE_TILES_U`](depthrelief_bake::scene::SPHERE_TILES_U) ×
    /// [`SPHERE_TILES_V`](depthrelief_bake::scene::SPHERE_TILES_V).
    #[must_use]
    pub fn scene_sphere(segments: u32, rings: u32) -> Mesh {
        use depthrelief_bake::scene::{SPHERE_TILES_U, SPHERE_TILES_V};
        Mesh::uv_sphere(
            segments,
            rings,
            SPHERE_TILES_U as f32,
            SPHERE_TILES_V as f32,
        )
    }

    /// The Utah teapot of [`depthrelief_bake::teapot::teapot`] (see there for the details).
    #[must_use]
    pub fn teapot(subdivisions: u32) -> Mesh {
        let teapot = depthrelief_bake::teapot::teapot(subdivisions);
        let vertices = teapot
            .vertices
            .iter()
            .map(|v| Vertex {
                position: v.position,
                normal: v.normal,
                uv: v.uv,
                tangent: v.tangent,
                curvature: [0.0, 0.0],
            })
            .collect();
        let mut mesh = Mesh {
            vertices,
            indices: teapot.indices,
        };
        mesh.estimate_curvature();
        mesh
    }

    /// Fills [`Vertex::curvature`] from the triangles: the normal curvatures along the tangent
    /// and the bitangent of [`depthrelief_bake::curvature::vertex_curvatures`] times the world
    /// length of a uv unit of [`depthrelief_bake::curvature::vertex_uv_scales`] (the teapot and
    /// glTF meshes get it on loading; the UV sphere's is exact). Needs normals and tangents.
    pub fn estimate_curvature(&mut self) {
        let p: Vec<[f32; 3]> = self.vertices.iter().map(|v| v.position).collect();
        let n: Vec<[f32; 3]> = self.vertices.iter().map(|v| v.normal).collect();
        let t: Vec<[f32; 4]> = self.vertices.iter().map(|v| v.tangent).collect();
        let uv: Vec<[f32; 2]> = self.vertices.iter().map(|v| v.uv).collect();
        let kappa = depthrelief_bake::curvature::vertex_curvatures(&p, &n, &t, &self.indices);
        let scale = depthrelief_bake::curvature::vertex_uv_scales(&p, &uv, &self.indices);
        for ((v, k), w) in self.vertices.iter_mut().zip(kappa).zip(scale) {
            v.curvature = [k[0] * w, k[1] * w];
        }
    }

    /// Loads the triangles of a glTF 2.0 file (`.gltf` with external or data-URI buffers, or
    /// `.glb`), in world space.
    ///
    /// - **What**: every primitive of every mesh instanced by the nodes of the default scene
    ///   (or the first scene where none is marked default; every mesh, untransformed, where
    ///   the file has no scene), with the node transforms applied: positions and tangents by
    ///   the world matrix, normals by its inverse transpose. Instances whose world matrix is
    ///   singular (zero scale) are invisible and left out. Where the matrix mirrors
    ///   (negative determinant) the triangles are rewound to stay counter-clockwise and the
    ///   tangent signs are flipped, as glTF specifies. Images are not loaded.
    /// - **Texture coordinates**: `TEXCOORD_0`, required ([`MeshError::NoUv`]); glTF's uv
    ///   origin is the image's top left, as ours.
    /// - **Normals**: used where present, else area-weighted face normals.
    /// - **Tangents**: used where present (transformed, made orthogonal to the normal; `w`
    ///   kept); else generated with MikkTSpace ([`Mesh::generate_tangents`]), per primitive.
    ///
    /// # Errors
    /// [`MeshError::Io`] if the file cannot be read, [`MeshError::Gltf`] if it is not valid
    /// glTF or a buffer cannot be loaded, [`MeshError::NotTriangles`] for a primitive that is
    /// not a triangle list, [`MeshError::NoUv`], [`MeshError::Empty`] if there is no triangle.
    pub fn from_gltf(path: &Path) -> Result<Mesh, MeshError> {
        let bytes = std::fs::read(path).map_err(|source| MeshError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let base = match path.parent() {
            Some(parent) if !parent.as_os_str().is_empty() => parent,
            _ => Path::new("."),
        };
        load_gltf(&bytes, path, Some(base))
    }

    /// [`Mesh::from_gltf`] from bytes already in memory (`.gltf` JSON or `.glb`); `name`
    /// names the data in errors. Buffers must be embedded (data URIs or the GLB binary
    /// chunk): external files are not resolved.
    ///
    /// # Errors
    /// As [`Mesh::from_gltf`], with [`MeshError::Gltf`] for an external buffer.
    pub fn from_gltf_slice(bytes: &[u8], name: &str) -> Result<Mesh, MeshError> {
        load_gltf(bytes, Path::new(name), None)
    }

    /// Replaces every tangent by MikkTSpace's (the `mikktspace` crate, the reference
    /// algorithm that glTF and Blender use) from the positions, normals and uv, made exactly
    /// orthogonal to the normal and unit, `w = ±1`. Where MikkTSpace gives one vertex
    /// different tangents in different triangles (a uv mirror seam, a tangent-space split),
    /// the vertex is duplicated so each triangle keeps its own. Vertices of no triangle keep
    /// their tangent, made orthogonal to the normal and unit (any such direction if it was
    /// zero).
    ///
    /// # Errors
    /// [`MeshError::TangentsFailed`] if the mesh has no triangle, an index out of range or an
    /// index count that is not a multiple of 3, or MikkTSpace gives up.
    pub fn generate_tangents(&mut self) -> Result<(), MeshError> {
        if self.indices.is_empty()
            || !self.indices.len().is_multiple_of(3)
            || !self.indices_in_range()
        {
            return Err(MeshError::TangentsFailed);
        }
        let corners = {
            let mut geometry = MikkGeometry {
                mesh: self,
                corners: vec![[0.0; 4]; self.indices.len()],
            };
            if !mikktspace::generate_tangents(&mut geometry) {
                return Err(MeshError::TangentsFailed);
            }
            geometry.corners
        };
        // Assign each corner's tangent to its vertex, splitting vertices whose corners
        // disagree.
        let mut assigned = vec![false; self.vertices.len()];
        let mut copies: HashMap<u32, Vec<u32>> = HashMap::new();
        for (k, raw) in corners.iter().enumerate() {
            let v = self.indices[k];
            let normal = Vec3::from(self.vertices[v as usize].normal);
            let t = orthonormal_tangent_f32(Vec3::new(raw[0], raw[1], raw[2]), normal);
            let tangent = [t.x, t.y, t.z, if raw[3] < 0.0 { -1.0 } else { 1.0 }];
            if !assigned[v as usize] {
                assigned[v as usize] = true;
                self.vertices[v as usize].tangent = tangent;
                continue;
            }
            if same_tangent(self.vertices[v as usize].tangent, tangent) {
                continue;
            }
            let list = copies.entry(v).or_default();
            if let Some(&copy) = list
                .iter()
                .find(|&&c| same_tangent(self.vertices[c as usize].tangent, tangent))
            {
                self.indices[k] = copy;
            } else {
                let copy = self.vertices.len() as u32;
                let mut vertex = self.vertices[v as usize];
                vertex.tangent = tangent;
                self.vertices.push(vertex);
                list.push(copy);
                self.indices[k] = copy;
            }
        }
        // Vertices of no triangle: their tangent made valid (orthonormal, w = ±1).
        for (vertex, _) in self.vertices.iter_mut().zip(&assigned).filter(|(_, &a)| !a) {
            let t = vertex.tangent;
            let dir = orthonormal_tangent_f32(Vec3::new(t[0], t[1], t[2]), vertex.normal.into());
            vertex.tangent = [dir.x, dir.y, dir.z, if t[3] < 0.0 { -1.0 } else { 1.0 }];
        }
        Ok(())
    }

    /// Replaces every normal by the area-weighted mean of the normals of the triangles around
    /// the vertex (`+Y` for a vertex of no non-degenerate triangle). Indices out of range are
    /// skipped.
    pub fn compute_normals(&mut self) {
        let normals = self.area_normals();
        for (vertex, n) in self.vertices.iter_mut().zip(normals) {
            vertex.normal = n.unwrap_or(Vec3::Y).into();
        }
    }

    /// The axis-aligned bounding box `(min, max)` of the vertices, `(0, 0)` for a mesh without
    /// vertices.
    #[must_use]
    pub fn bounds(&self) -> (Vec3, Vec3) {
        if self.vertices.is_empty() {
            return (Vec3::ZERO, Vec3::ZERO);
        }
        self.vertices.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), v| {
                let p = Vec3::from(v.position);
                (lo.min(p), hi.max(p))
            },
        )
    }

    /// A sphere `(centre, radius)` holding every (finite) vertex: the smaller of the sphere
    /// centred on the bounding box (radius the largest distance of a vertex from there, no
    /// more than half the box's diagonal) and Ritter's sphere (from the two vertices farthest
    /// apart along a first sweep, grown over the others), computed in `f64` and rounded up. The
    /// vertices of a glTF mesh are in world space ([`Mesh::from_gltf`] applies the node
    /// transforms), so this is the sphere of the whole scene as drawn. `(0, 0)` for a mesh
    /// without finite vertices.
    #[must_use]
    pub fn bounding_sphere(&self) -> (Vec3, f32) {
        let points: Vec<DVec3> = self
            .vertices
            .iter()
            .map(|v| Vec3::from(v.position).as_dvec3())
            .filter(|p| p.is_finite())
            .collect();
        let Some(&first) = points.first() else {
            return (Vec3::ZERO, 0.0);
        };
        let farthest = |from: DVec3| {
            points
                .iter()
                .copied()
                .max_by(|a, b| {
                    a.distance_squared(from)
                        .total_cmp(&b.distance_squared(from))
                })
                .unwrap_or(from)
        };
        let reach = |centre: DVec3| {
            points
                .iter()
                .map(|p| p.distance(centre))
                .fold(0.0, f64::max)
        };
        // Centred on the bounding box.
        let (lo, hi) = points
            .iter()
            .fold((first, first), |(lo, hi), &p| (lo.min(p), hi.max(p)));
        let box_centre = (lo + hi) * 0.5;
        let box_sphere = (box_centre, reach(box_centre));
        // Ritter's.
        let a = farthest(first);
        let b = farthest(a);
        let (mut centre, mut radius) = ((a + b) * 0.5, a.distance(b) * 0.5);
        for &p in &points {
            let d = p.distance(centre);
            if d > radius {
                let grown = (radius + d) * 0.5;
                centre += (p - centre) * ((grown - radius) / d);
                radius = grown;
            }
        }
        let ritter = (centre, reach(centre));
        let (centre, radius) = if ritter.1 < box_sphere.1 {
            ritter
        } else {
            box_sphere
        };
        // The f32 centre and radius must still hold every vertex.
        let c = centre.as_vec3();
        let slack = (c.as_dvec3() - centre).length() + radius * 1e-6;
        (c, (radius + slack) as f32)
    }

    /// Number of triangles (`indices.len() / 3`).
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    fn indices_in_range(&self) -> bool {
        let n = self.vertices.len();
        self.indices.iter().all(|&i| (i as usize) < n)
    }

    /// Per vertex, the normalised sum of the (area-weighted) normals of its triangles, `None`
    /// where that sum vanishes.
    fn area_normals(&self) -> Vec<Option<Vec3>> {
        let mut sums = vec![DVec3::ZERO; self.vertices.len()];
        for tri in self.indices.chunks_exact(3) {
            let [a, b, c] = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
            let n = self.vertices.len();
            if a >= n || b >= n || c >= n {
                continue;
            }
            let p = |i: usize| Vec3::from(self.vertices[i].position).as_dvec3();
            let face = (p(b) - p(a)).cross(p(c) - p(a));
            if !face.is_finite() {
                continue;
            }
            for i in [a, b, c] {
                sums[i] += face;
            }
        }
        sums.into_iter()
            .map(|s| {
                let s = s.normalize_or_zero().as_vec3();
                (s != Vec3::ZERO).then_some(s)
            })
            .collect()
    }

    /// Appends `other`, offsetting its indices.
    fn append(&mut self, other: Mesh, path: &Path) -> Result<(), MeshError> {
        let offset = self.vertices.len();
        if offset + other.vertices.len() > u32::MAX as usize {
            return Err(MeshError::Gltf {
                path: path.to_path_buf(),
                reason: "more than 2^32 vertices".into(),
            });
        }
        let offset = offset as u32;
        self.vertices.extend(other.vertices);
        self.indices
            .extend(other.indices.into_iter().map(|i| i + offset));
        Ok(())
    }
}

/// MikkTSpace's view of a [`Mesh`]: faces are triangles, corner tangents are collected per
/// index.
struct MikkGeometry<'a> {
    mesh: &'a Mesh,
    corners: Vec<[f32; 4]>,
}

impl MikkGeometry<'_> {
    fn vertex(&self, face: usize, vert: usize) -> &Vertex {
        &self.mesh.vertices[self.mesh.indices[face * 3 + vert] as usize]
    }
}

impl mikktspace::Geometry for MikkGeometry<'_> {
    fn num_faces(&self) -> usize {
        self.mesh.indices.len() / 3
    }

    fn num_vertices_of_face(&self, _face: usize) -> usize {
        3
    }

    fn position(&self, face: usize, vert: usize) -> [f32; 3] {
        self.vertex(face, vert).position
    }

    fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
        self.vertex(face, vert).normal
    }

    fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
        self.vertex(face, vert).uv
    }

    fn set_tangent_encoded(&mut self, tangent: [f32; 4], face: usize, vert: usize) {
        if let Some(slot) = self.corners.get_mut(face * 3 + vert) {
            *slot = tangent;
        }
    }
}

/// Whether two tangents are the same up to rounding (same sign, directions within ~0.8°).
fn same_tangent(a: [f32; 4], b: [f32; 4]) -> bool {
    a[3] == b[3] && Vec3::new(a[0], a[1], a[2]).dot(Vec3::new(b[0], b[1], b[2])) > 0.9999
}

/// [`orthonormal_tangent`] in `f32` (computed in `f64`).
fn orthonormal_tangent_f32(t: Vec3, n: Vec3) -> Vec3 {
    let n = n.as_dvec3().normalize_or_zero();
    let n = if n == DVec3::ZERO { DVec3::Y } else { n };
    orthonormal_tangent(t.as_dvec3(), n).as_vec3()
}

/// The shared body of [`Mesh::from_gltf`] and [`Mesh::from_gltf_slice`].
fn load_gltf(bytes: &[u8], path: &Path, base: Option<&Path>) -> Result<Mesh, MeshError> {
    let gltf_err = |reason: String| MeshError::Gltf {
        path: path.to_path_buf(),
        reason,
    };
    let gltf::Gltf { document, blob } =
        gltf::Gltf::from_slice(bytes).map_err(|e| gltf_err(e.to_string()))?;
    let buffers =
        gltf::import_buffers(&document, base, blob).map_err(|e| gltf_err(e.to_string()))?;
    let mut mesh = Mesh::default();
    for (gltf_mesh, world) in mesh_instances(&document) {
        for primitive in gltf_mesh.primitives() {
            if let Some(part) = load_primitive(&primitive, &buffers, world, path)? {
                mesh.append(part, path)?;
            }
        }
    }
    if mesh.indices.is_empty() {
        return Err(MeshError::Empty {
            path: path.to_path_buf(),
        });
    }
    mesh.estimate_curvature();
    Ok(mesh)
}

/// Every mesh the scene instances, with its node's world matrix, in document order.
fn mesh_instances(document: &gltf::Document) -> Vec<(gltf::Mesh<'_>, Mat4)> {
    let mut out = Vec::new();
    let Some(scene) = document
        .default_scene()
        .or_else(|| document.scenes().next())
    else {
        out.extend(document.meshes().map(|m| (m, Mat4::IDENTITY)));
        return out;
    };
    // Depth-first; a node met twice (invalid glTF: nodes form trees) is visited once, so a
    // cycle cannot loop.
    let mut visited = vec![false; document.nodes().len()];
    let roots: Vec<_> = scene.nodes().collect();
    let mut stack: Vec<(gltf::Node<'_>, Mat4)> = roots
        .into_iter()
        .rev()
        .map(|n| (n, Mat4::IDENTITY))
        .collect();
    while let Some((node, parent)) = stack.pop() {
        match visited.get_mut(node.index()) {
            Some(seen) if !*seen => *seen = true,
            _ => continue,
        }
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if let Some(m) = node.mesh() {
            out.push((m, world));
        }
        let children: Vec<_> = node.children().collect();
        stack.extend(children.into_iter().rev().map(|c| (c, world)));
    }
    out
}

/// One primitive in world space, `None` if its world matrix is singular.
fn load_primitive(
    primitive: &gltf::Primitive<'_>,
    buffers: &[gltf::buffer::Data],
    world: Mat4,
    path: &Path,
) -> Result<Option<Mesh>, MeshError> {
    let gltf_err = |reason: String| MeshError::Gltf {
        path: path.to_path_buf(),
        reason,
    };
    let mode = primitive.mode();
    if mode != gltf::mesh::Mode::Triangles {
        return Err(MeshError::NotTriangles {
            path: path.to_path_buf(),
            mode: format!("{mode:?} ({})", mode.as_gl_enum()),
        });
    }
    if primitive.get(&gltf::Semantic::TexCoords(0)).is_none() {
        return Err(MeshError::NoUv {
            path: path.to_path_buf(),
        });
    }
    let linear = Mat3::from_mat4(world);
    let det = linear.determinant();
    if !det.is_finite() || det == 0.0 || !world.is_finite() {
        return Ok(None);
    }
    let normal_matrix = linear.inverse().transpose();
    let mirrored = det < 0.0;

    let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| d.0.as_slice()));
    let positions: Vec<[f32; 3]> = reader
        .read_positions()
        .ok_or_else(|| gltf_err("a primitive's POSITION is missing or unreadable".into()))?
        .collect();
    let count = positions.len();
    let uvs: Vec<[f32; 2]> = reader
        .read_tex_coords(0)
        .ok_or_else(|| gltf_err("a primitive's TEXCOORD_0 is unreadable".into()))?
        .into_f32()
        .collect();
    let normals: Option<Vec<[f32; 3]>> = reader.read_normals().map(Iterator::collect);
    let tangents: Option<Vec<[f32; 4]>> = reader.read_tangents().map(Iterator::collect);
    let counts_match = uvs.len() == count
        && normals.as_ref().is_none_or(|n| n.len() == count)
        && tangents.as_ref().is_none_or(|t| t.len() == count);
    if !counts_match {
        return Err(gltf_err(
            "a primitive's attributes have different counts".into(),
        ));
    }
    let mut indices: Vec<u32> = match reader.read_indices() {
        Some(read) => read.into_u32().collect(),
        None => {
            let n = u32::try_from(count)
                .map_err(|_| gltf_err("more than 2^32 vertices in a primitive".into()))?;
            (0..n).collect()
        }
    };
    if !indices.len().is_multiple_of(3) {
        return Err(gltf_err(format!(
            "a triangle primitive has {} indices, not a multiple of 3",
            indices.len()
        )));
    }
    if let Some(&bad) = indices.iter().find(|&&i| i as usize >= count) {
        return Err(gltf_err(format!(
            "index {bad} out of range for a primitive of {count} vertices"
        )));
    }
    if mirrored {
        for tri in indices.chunks_exact_mut(3) {
            tri.swap(1, 2);
        }
    }

    let mut vertices = Vec::with_capacity(count);
    for (p, uv) in positions.iter().zip(&uvs) {
        let position = world.transform_point3(Vec3::from(*p));
        let uv = Vec2::from(*uv);
        if !position.is_finite() || !uv.is_finite() {
            return Err(gltf_err(
                "a primitive has a non-finite POSITION or TEXCOORD_0 value".into(),
            ));
        }
        vertices.push(Vertex {
            position: position.into(),
            normal: [0.0; 3],
            uv: uv.into(),
            tangent: [0.0; 4],
            curvature: [0.0; 2],
        });
    }
    let mut mesh = Mesh { vertices, indices };

    // Normals: the file's, transformed; area-weighted face normals where absent or unusable.
    let mut missing = true;
    if let Some(normals) = &normals {
        missing = false;
        for (vertex, n) in mesh.vertices.iter_mut().zip(normals) {
            let n = (normal_matrix * Vec3::from(*n)).normalize_or_zero();
            missing |= n == Vec3::ZERO || !n.is_finite();
            vertex.normal = n.into();
        }
    }
    if missing {
        let computed = mesh.area_normals();
        for (vertex, c) in mesh.vertices.iter_mut().zip(computed) {
            let n = Vec3::from(vertex.normal);
            if n == Vec3::ZERO || !n.is_finite() {
                vertex.normal = c.unwrap_or(Vec3::Y).into();
            }
        }
    }

    // Tangents: the file's, transformed; MikkTSpace where absent or unusable.
    let mut generate = true;
    if let Some(tangents) = &tangents {
        generate = false;
        for (vertex, t) in mesh.vertices.iter_mut().zip(tangents) {
            let n = Vec3::from(vertex.normal);
            let dir = linear * Vec4::from(*t).truncate();
            let dir = (dir - n * n.dot(dir)).normalize_or_zero();
            generate |= dir == Vec3::ZERO || !dir.is_finite();
            // glTF's bitangent `w · N × T` points along -v (the +Y of its normal maps is up
            // with v growing downward); this crate's along +v.
            let mut w = if t[3] < 0.0 { 1.0 } else { -1.0 };
            if mirrored {
                w = -w;
            }
            vertex.tangent = [dir.x, dir.y, dir.z, w];
        }
    }
    if generate && !mesh.indices.is_empty() {
        mesh.generate_tangents()?;
    }
    Ok(Some(mesh))
}
