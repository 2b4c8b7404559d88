//! Meshes: the plane and sphere follow `depthrelief_bake::scene`'s conventions exactly, every
//! frame is orthonormal with `B = w · cross(N, T)` along `+v`, the teapot is the teapot, glTF
//! loads (normals computed, MikkTSpace tangents) and fails with clear errors.

use depthrelief_bake::scene::{self, Camera, SceneKind, SceneParams};
use depthrelief_render::mesh::{TEAPOT_PATCHES, TEAPOT_UV_TILE};
use depthrelief_render::{Mesh, MeshError, Vertex};
use glam::{DVec3, Vec2, Vec3};
use std::f32::consts::FRAC_1_SQRT_2;
use std::path::PathBuf;

// ---------------------------------------------------------------------------------------------
// Helpers

fn normal(v: &Vertex) -> Vec3 {
    Vec3::from(v.normal)
}

fn tangent(v: &Vertex) -> Vec3 {
    Vec3::new(v.tangent[0], v.tangent[1], v.tangent[2])
}

fn bitangent(v: &Vertex) -> Vec3 {
    v.tangent[3] * normal(v).cross(tangent(v))
}

fn pos(v: &Vertex) -> DVec3 {
    Vec3::from(v.position).as_dvec3()
}

/// Indices in range, a whole number of triangles.
fn check_indices(mesh: &Mesh) {
    assert_eq!(mesh.indices.len() % 3, 0);
    assert_eq!(mesh.triangle_count(), mesh.indices.len() / 3);
    let n = mesh.vertices.len();
    assert!(mesh.indices.iter().all(|&i| (i as usize) < n));
}

/// Unit normals, unit tangents orthogonal to them, `w = ±1`, finite everything.
fn check_frames(mesh: &Mesh, what: &str) {
    for (k, v) in mesh.vertices.iter().enumerate() {
        let (n, t) = (normal(v), tangent(v));
        assert!(
            Vec3::from(v.position).is_finite() && Vec2::from(v.uv).is_finite(),
            "{what} {k}"
        );
        assert!(
            (n.length() - 1.0).abs() < 1e-5,
            "{what} {k}: |N| = {}",
            n.length()
        );
        assert!(
            (t.length() - 1.0).abs() < 1e-5,
            "{what} {k}: |T| = {}",
            t.length()
        );
        assert!(n.dot(t).abs() < 1e-5, "{what} {k}: N·T = {}", n.dot(t));
        assert!(v.tangent[3] == 1.0 || v.tangent[3] == -1.0, "{what} {k}: w");
    }
}

/// `(∂p/∂u, ∂p/∂v)` of a triangle, `None` when it or its uv image is degenerate.
fn uv_derivatives(mesh: &Mesh, tri: &[u32]) -> Option<(DVec3, DVec3)> {
    let v: Vec<&Vertex> = tri.iter().map(|&i| &mesh.vertices[i as usize]).collect();
    let e1 = pos(v[1]) - pos(v[0]);
    let e2 = pos(v[2]) - pos(v[0]);
    let uv = |k: usize| Vec2::from(v[k].uv).as_dvec2();
    let d1 = uv(1) - uv(0);
    let d2 = uv(2) - uv(0);
    let det = d1.x * d2.y - d2.x * d1.y;
    let area = e1.cross(e2).length();
    let scale = e1.length_squared().max(e2.length_squared());
    let uv_scale = d1.length_squared().max(d2.length_squared());
    if area <= 1e-6 * scale || det.abs() <= 1e-6 * uv_scale {
        return None;
    }
    let dpdu = (d2.y * e1 - d1.y * e2) / det;
    let dpdv = (-d2.x * e1 + d1.x * e2) / det;
    Some((dpdu, dpdv))
}

/// On every non-degenerate triangle, at every corner, `T` follows `∂p/∂u` and
/// `B = w · cross(N, T)` follows `∂p/∂v`; returns the number of triangles checked.
fn check_tangents_follow_uv(mesh: &Mesh, what: &str) -> usize {
    let mut checked = 0;
    for (k, tri) in mesh.indices.chunks_exact(3).enumerate() {
        let Some((dpdu, dpdv)) = uv_derivatives(mesh, tri) else {
            continue;
        };
        checked += 1;
        for &i in tri {
            let v = &mesh.vertices[i as usize];
            let b = bitangent(v).as_dvec3();
            let t = tangent(v).as_dvec3();
            assert!(
                b.dot(dpdv) > 0.0,
                "{what} triangle {k} vertex {i}: B·∂p/∂v = {}",
                b.dot(dpdv)
            );
            assert!(
                t.dot(dpdu) > 0.0,
                "{what} triangle {k} vertex {i}: T·∂p/∂u = {}",
                t.dot(dpdu)
            );
        }
    }
    checked
}

/// Counter-clockwise seen from the normal's side: the face normal agrees with the vertex
/// normals. Returns the share of non-degenerate triangles that agree.
fn ccw_share(mesh: &Mesh) -> f64 {
    let (mut good, mut all) = (0usize, 0usize);
    for tri in mesh.indices.chunks_exact(3) {
        let v: Vec<&Vertex> = tri.iter().map(|&i| &mesh.vertices[i as usize]).collect();
        let face = (pos(v[1]) - pos(v[0])).cross(pos(v[2]) - pos(v[0]));
        if face.length() < 1e-12 {
            continue;
        }
        let n: DVec3 = v.iter().map(|v| normal(v).as_dvec3()).sum();
        all += 1;
        good += usize::from(face.dot(n) > 0.0);
    }
    good as f64 / all.max(1) as f64
}

/// The nearest hit of a ray with the mesh: `(triangle, barycentric (w0, w1, w2))`.
fn intersect(mesh: &Mesh, origin: DVec3, dir: DVec3) -> Option<(usize, [f64; 3])> {
    let mut best: Option<(f64, usize, [f64; 3])> = None;
    for (k, tri) in mesh.indices.chunks_exact(3).enumerate() {
        let p: Vec<DVec3> = tri
            .iter()
            .map(|&i| pos(&mesh.vertices[i as usize]))
            .collect();
        let (e1, e2) = (p[1] - p[0], p[2] - p[0]);
        let h = dir.cross(e2);
        let a = e1.dot(h);
        if a.abs() < 1e-14 {
            continue;
        }
        let f = 1.0 / a;
        let s = origin - p[0];
        let u = f * s.dot(h);
        let q = s.cross(e1);
        let v = f * dir.dot(q);
        let t = f * e2.dot(q);
        if u < -1e-9 || v < -1e-9 || u + v > 1.0 + 1e-9 || t <= 1e-9 {
            continue;
        }
        if best.is_none_or(|(bt, _, _)| t < bt) {
            best = Some((t, k, [1.0 - u - v, u, v]));
        }
    }
    best.map(|(_, k, w)| (k, w))
}

/// The mesh's interpolated uv and frame `(T, B, N)` where the pixel's camera ray meets it.
fn mesh_frame_at(mesh: &Mesh, camera: &Camera, i: u32, j: u32) -> Option<(Vec2, [Vec3; 3])> {
    let dir = camera.pixel_dir(i, j);
    let (k, w) = intersect(mesh, camera.position, dir)?;
    let tri = &mesh.indices[3 * k..3 * k + 3];
    let mut uv = Vec2::ZERO;
    let (mut n, mut t) = (Vec3::ZERO, Vec3::ZERO);
    let sign = mesh.vertices[tri[0] as usize].tangent[3];
    for (c, &idx) in tri.iter().enumerate() {
        let v = &mesh.vertices[idx as usize];
        assert_eq!(v.tangent[3], sign, "w constant over a triangle");
        uv += w[c] as f32 * Vec2::from(v.uv);
        n += w[c] as f32 * normal(v);
        t += w[c] as f32 * tangent(v);
    }
    let n = n.normalize();
    let t = (t - n * n.dot(t)).normalize();
    let b = sign * n.cross(t);
    Some((uv, [t, b, n]))
}

/// Compares, pixel by pixel, the CPU scene's uv and frame with the mesh's; returns how many
/// pixels were compared.
fn compare_with_scene(mesh: &Mesh, params: &SceneParams, uv_period: f32, uv_tol: f32) -> usize {
    let rays = scene::pixel_rays(params).expect("valid scene");
    let camera = Camera::new(params);
    let mut compared = 0;
    for (k, ray) in rays.iter().enumerate() {
        let Some(ray) = ray else { continue };
        // Leave out grazing pixels, where the tessellation moves the hit a lot.
        if ray.view_tangent.z > -0.5 {
            continue;
        }
        let (i, j) = ((k as u32) % params.width, (k as u32) / params.width);
        let Some((uv, [t, b, n])) = mesh_frame_at(mesh, &camera, i, j) else {
            panic!("pixel ({i}, {j}) hits the scene but not the mesh");
        };
        let mut du = uv.x - ray.ray.entry.x;
        if uv_period > 0.0 {
            du -= (du / uv_period).round() * uv_period;
        }
        let dv = uv.y - ray.ray.entry.y;
        assert!(
            du.abs() < uv_tol && dv.abs() < uv_tol,
            "pixel ({i}, {j}): mesh uv {uv} vs scene {}",
            ray.ray.entry
        );
        assert!(
            n.dot(ray.normal) > 0.999,
            "pixel ({i}, {j}): N {n} vs {}",
            ray.normal
        );
        assert!(
            t.dot(ray.tangent) > 0.999,
            "pixel ({i}, {j}): T {t} vs {}",
            ray.tangent
        );
        assert!(
            b.dot(ray.bitangent) > 0.999,
            "pixel ({i}, {j}): B {b} vs {}",
            ray.bitangent
        );
        compared += 1;
    }
    compared
}

// ---------------------------------------------------------------------------------------------
// Plane

#[test]
fn plane_follows_the_scene_conventions() {
    let mesh = Mesh::plane(2.0, 4);
    check_indices(&mesh);
    check_frames(&mesh, "plane");
    assert_eq!(mesh.vertices.len(), 25);
    assert_eq!(mesh.triangle_count(), 32);
    let (lo, hi) = mesh.bounds();
    assert_eq!(lo, Vec3::new(-2.0, 0.0, -2.0));
    assert_eq!(hi, Vec3::new(2.0, 0.0, 2.0));
    for v in &mesh.vertices {
        assert_eq!(v.position[1], 0.0);
        assert_eq!(v.uv, [v.position[0], v.position[2]], "uv = (x, z)");
        assert_eq!(normal(v), Vec3::Y);
        assert_eq!(tangent(v), Vec3::X);
        assert_eq!(bitangent(v), Vec3::Z);
    }
    assert_eq!(ccw_share(&mesh), 1.0, "counter-clockwise seen from +Y");
    assert_eq!(check_tangents_follow_uv(&mesh, "plane"), 32);
}

#[test]
fn plane_matches_the_cpu_scene_pixel_by_pixel() {
    let mesh = Mesh::plane(40.0, 8);
    let params = SceneParams::new(SceneKind::Plane, 24, 16);
    let compared = compare_with_scene(&mesh, &params, 0.0, 1e-3);
    assert!(compared > 100, "{compared} pixels compared");
    let params = SceneParams::new(SceneKind::Plane, 24, 16).with_view(130.0, 30.0);
    let compared = compare_with_scene(&mesh, &params, 0.0, 1e-3);
    assert!(compared > 100, "{compared} pixels compared");
}

#[test]
fn plane_clamps_its_subdivisions() {
    let mesh = Mesh::plane(1.0, 0);
    assert_eq!(mesh.triangle_count(), 2);
    check_indices(&mesh);
}

// ---------------------------------------------------------------------------------------------
// Sphere

#[test]
fn sphere_follows_the_scene_conventions() {
    let (seg, rings) = (48, 24);
    let mesh = Mesh::scene_sphere(seg, rings);
    check_indices(&mesh);
    check_frames(&mesh, "sphere");
    assert_eq!(mesh.triangle_count() as u32, 2 * seg * (rings - 1));
    let (tu, tv) = (scene::SPHERE_TILES_U, scene::SPHERE_TILES_V);
    assert_eq!((tu, tv), (8.0, 4.0));
    for (k, v) in mesh.vertices.iter().enumerate() {
        let p = pos(v);
        assert!(
            (p.length() - 1.0).abs() < 1e-6,
            "vertex {k} on the unit sphere"
        );
        assert!((normal(v).as_dvec3() - p).length() < 1e-6, "N = p");
        // Recover (φ, ϑ) from u (φ ∈ [0, 2π] including the seam) and v.
        let phi = -f64::from(v.uv[0]) * std::f64::consts::TAU / tu;
        let theta = f64::from(v.uv[1]) * std::f64::consts::PI / tv;
        assert!((-1e-6..=std::f64::consts::TAU + 1e-6).contains(&phi));
        let (sp, cp) = phi.sin_cos();
        let (st, ct) = theta.sin_cos();
        let expect_p = DVec3::new(st * cp, ct, st * sp);
        assert!(
            (p - expect_p).length() < 1e-5,
            "vertex {k}: p {p} vs {expect_p}"
        );
        let t = DVec3::new(sp, 0.0, -cp);
        let b = DVec3::new(ct * cp, -st, ct * sp);
        assert!((tangent(v).as_dvec3() - t).length() < 1e-5, "vertex {k}: T");
        assert!(
            (bitangent(v).as_dvec3() - b).length() < 1e-5,
            "vertex {k}: B"
        );
        assert_eq!(v.tangent[3], -1.0);
    }
    // The seam column is duplicated: u = 0 and u = −8 both occur at the equator's φ = 0 point.
    let at_seam: Vec<&Vertex> = mesh
        .vertices
        .iter()
        .filter(|v| (pos(v) - DVec3::X).length() < 1e-6)
        .collect();
    let mut us: Vec<f32> = at_seam.iter().map(|v| v.uv[0]).collect();
    us.sort_by(f32::total_cmp);
    assert_eq!(us, vec![-8.0, 0.0]);
    assert_eq!(ccw_share(&mesh), 1.0, "counter-clockwise seen from outside");
    let checked = check_tangents_follow_uv(&mesh, "sphere");
    assert_eq!(checked, mesh.triangle_count());
}

#[test]
fn sphere_matches_the_cpu_scene_pixel_by_pixel() {
    let mesh = Mesh::scene_sphere(192, 96);
    for (az, lat) in [(0.0, 0.0), (75.0, 40.0), (200.0, -60.0)] {
        let params = SceneParams::new(SceneKind::Sphere, 20, 20).with_view(az, lat);
        let compared = compare_with_scene(&mesh, &params, scene::SPHERE_TILES_U as f32, 0.01);
        assert!(compared > 40, "view {az},{lat}: {compared} pixels compared");
    }
}

#[test]
fn sphere_tangents_follow_negative_tiles() {
    let mesh = Mesh::uv_sphere(16, 8, -2.0, 3.0);
    check_frames(&mesh, "mirrored sphere");
    check_tangents_follow_uv(&mesh, "mirrored sphere");
    let mesh = Mesh::uv_sphere(16, 8, 2.0, -3.0);
    check_tangents_follow_uv(&mesh, "flipped sphere");
}

// ---------------------------------------------------------------------------------------------
// MikkTSpace

#[test]
fn mikktspace_on_the_plane_gives_plus_x_and_b_plus_z() {
    let mut mesh = Mesh::plane(3.0, 3);
    for v in &mut mesh.vertices {
        v.tangent = [0.0; 4];
    }
    mesh.generate_tangents().expect("tangents");
    assert_eq!(mesh.vertices.len(), 16, "no vertex split on a plane");
    for v in &mesh.vertices {
        assert!((tangent(v) - Vec3::X).length() < 1e-6, "T = {}", tangent(v));
        assert_eq!(v.tangent[3], -1.0);
        assert!(
            (bitangent(v) - Vec3::Z).length() < 1e-6,
            "B = {}",
            bitangent(v)
        );
    }
}

#[test]
fn mikktspace_on_the_sphere_agrees_with_the_analytic_frame() {
    let analytic = Mesh::scene_sphere(64, 32);
    let mut mesh = analytic.clone();
    mesh.generate_tangents().expect("tangents");
    check_frames(&mesh, "mikk sphere");
    check_indices(&mesh);
    // Away from the poles the vertices are not split and the tangents agree.
    for (a, m) in analytic.vertices.iter().zip(&mesh.vertices) {
        let sin_theta = (1.0 - a.position[1] * a.position[1]).max(0.0).sqrt();
        if sin_theta < 0.3 {
            continue;
        }
        assert_eq!(m.tangent[3], a.tangent[3]);
        assert!(
            tangent(m).dot(tangent(a)) > 0.995,
            "{} vs {}",
            tangent(m),
            tangent(a)
        );
    }
    check_tangents_follow_uv(&mesh, "mikk sphere");
}

#[test]
fn generate_tangents_refuses_bad_meshes() {
    let mut empty = Mesh::default();
    assert!(matches!(
        empty.generate_tangents(),
        Err(MeshError::TangentsFailed)
    ));
    let mut bad = Mesh::plane(1.0, 1);
    bad.indices[0] = 99;
    assert!(matches!(
        bad.generate_tangents(),
        Err(MeshError::TangentsFailed)
    ));
}

#[test]
fn compute_normals_is_area_weighted() {
    let mut mesh = Mesh::plane(1.0, 2);
    for v in &mut mesh.vertices {
        v.normal = [0.0; 3];
    }
    mesh.compute_normals();
    for v in &mesh.vertices {
        assert!((normal(v) - Vec3::Y).length() < 1e-6);
    }
}

// ---------------------------------------------------------------------------------------------
// Teapot

#[test]
fn teapot_is_the_teapot() {
    let n = 6u32;
    let mesh = Mesh::teapot(n);
    check_indices(&mesh);
    check_frames(&mesh, "teapot");
    assert_eq!(TEAPOT_PATCHES, 32);
    assert_eq!(mesh.vertices.len(), 32 * ((n + 1) * (n + 1)) as usize);
    // 32 patches of 2 n² triangles, less the n degenerate ones at each of the 8 patches that
    // meet the lid's top or the bottom's centre.
    assert_eq!(mesh.triangle_count(), (64 * n * n - 8 * n) as usize);
    let (lo, hi) = mesh.bounds();
    assert!(
        (lo.y + 0.5).abs() < 1e-6 && (hi.y - 0.5).abs() < 1e-6,
        "{lo} {hi}"
    );
    // Spout toward +x (tip at x = 3.3 of 3.15 tall), handle toward −x, symmetric in z.
    assert!(hi.x > 1.0 && hi.x < 1.13, "{hi}");
    assert!(lo.x < -0.9 && lo.x > -0.97, "{lo}");
    assert!((hi.z + lo.z).abs() < 1e-6, "{lo} {hi}");
    assert!(hi.z > 0.6 && hi.z < 0.65, "{hi}");

    // Mirror symmetric about z = 0 (a check on the transcribed data): every vertex's mirror
    // image is a vertex too.
    let key = |p: Vec3| {
        (
            (p.x * 1e4).round() as i64,
            (p.y * 1e4).round() as i64,
            (p.z * 1e4).round() as i64,
        )
    };
    let set: std::collections::HashSet<_> = mesh
        .vertices
        .iter()
        .map(|v| key(v.position.into()))
        .collect();
    let unmatched = mesh
        .vertices
        .iter()
        .filter(|v| {
            let p = Vec3::from(v.position);
            !set.contains(&key(Vec3::new(p.x, p.y, -p.z)))
        })
        .count();
    assert_eq!(unmatched, 0, "vertices without a mirror image");

    // Normals point outward. Away from the centroid for most vertices (not all: the rim's
    // curl, the knob's underside and the handle's and spout's sides that face the body)...
    let centroid: DVec3 = mesh.vertices.iter().map(pos).sum::<DVec3>() / mesh.vertices.len() as f64;
    let away = |v: &&Vertex| normal(v).as_dvec3().dot(pos(v) - centroid) > 0.0;
    let share = mesh.vertices.iter().filter(away).count() as f64 / mesh.vertices.len() as f64;
    assert!(share > 0.75, "outward share {share}");
    // ... all of them on the body (patches 4 to 11), the lid's outer part (24 to 27) and the
    // bottom (28 to 31) ...
    let per_patch = ((n + 1) * (n + 1)) as usize;
    let patch = |k: usize| &mesh.vertices[k * per_patch..(k + 1) * per_patch];
    for k in (4..12).chain(24..32) {
        assert!(
            patch(k).iter().all(|v| away(&v)),
            "patch {k} has inward normals"
        );
    }
    // ... away from the tube's axis on the handle and the spout up to its lip (pairs of
    // patches that close a cross-section: the centre of each row of both; the lip, patches
    // 18 and 19, curls back into the opening) ...
    for (a, b) in [(12, 13), (14, 15), (16, 17)] {
        let (mut out, mut all) = (0, 0);
        for j in 0..=n as usize {
            let row = |k: usize| &patch(k)[j * (n as usize + 1)..(j + 1) * (n as usize + 1)];
            let centre = row(a).iter().chain(row(b)).map(pos).sum::<DVec3>() / (2 * (n + 1)) as f64;
            for v in row(a).iter().chain(row(b)) {
                all += 1;
                out += usize::from(normal(v).as_dvec3().dot(pos(v) - centre) > 0.0);
            }
        }
        assert!(
            out as f64 >= 0.9 * all as f64,
            "patches {a}, {b}: {out} of {all} outward"
        );
    }
    // ... and the enclosed signed volume (divergence theorem, outward = positive) is positive.
    let volume: f64 = mesh
        .indices
        .chunks_exact(3)
        .map(|t| {
            let p = |i: usize| pos(&mesh.vertices[t[i] as usize]);
            p(0).dot(p(1).cross(p(2))) / 6.0
        })
        .sum();
    assert!(volume > 0.1, "signed volume {volume}");
    // The lid's top faces up, the bottom down.
    let top = mesh
        .vertices
        .iter()
        .find(|v| v.position[1] > 0.5 - 1e-6)
        .expect("lid top");
    assert!(normal(top).y > 0.999, "lid top normal {}", normal(top));
    let bottom = mesh
        .vertices
        .iter()
        .find(|v| v.position[1] < -0.5 + 1e-6 && v.position[0].abs() < 1e-6)
        .expect("bottom centre");
    assert!(
        normal(bottom).y < -0.999,
        "bottom normal {}",
        normal(bottom)
    );

    assert_eq!(ccw_share(&mesh), 1.0, "counter-clockwise seen from outside");
    let checked = check_tangents_follow_uv(&mesh, "teapot");
    assert!(
        checked as f64 > 0.99 * mesh.triangle_count() as f64,
        "{checked}"
    );
    assert!(mesh.vertices.iter().all(|v| v.tangent[3] == -1.0));
}

#[test]
fn teapot_uv_is_whole_tiles_and_roughly_square() {
    let n = 8u32;
    let mesh = Mesh::teapot(n);
    let per_patch = ((n + 1) * (n + 1)) as usize;
    for (k, patch) in mesh.vertices.chunks_exact(per_patch).enumerate() {
        // Corner (s, t) = (0, 0) is u = k_u, v = 0; (1, 1) is u = 0, v = k_v.
        let first = patch[0].uv;
        let last = patch[per_patch - 1].uv;
        assert_eq!(first[1], 0.0, "patch {k}");
        assert_eq!(last[0], 0.0, "patch {k}");
        let (ku, kv) = (first[0], last[1]);
        assert!(ku >= 1.0 && ku.fract() == 0.0, "patch {k}: k_u {ku}");
        assert!(kv >= 1.0 && kv.fract() == 0.0, "patch {k}: k_v {kv}");
    }
    // Over the whole teapot, world length per uv unit is near TEAPOT_UV_TILE along both axes.
    let (mut su, mut sv, mut count) = (0.0, 0.0, 0);
    for tri in mesh.indices.chunks_exact(3) {
        if let Some((dpdu, dpdv)) = uv_derivatives(&mesh, tri) {
            su += dpdu.length();
            sv += dpdv.length();
            count += 1;
        }
    }
    let (su, sv) = (su / f64::from(count), sv / f64::from(count));
    let tile = f64::from(TEAPOT_UV_TILE);
    assert!(su > 0.5 * tile && su < 1.5 * tile, "mean |∂p/∂u| {su}");
    assert!(sv > 0.5 * tile && sv < 1.5 * tile, "mean |∂p/∂v| {sv}");
}

#[test]
fn mikktspace_on_the_teapot_agrees_with_the_patch_frames() {
    let analytic = Mesh::teapot(8);
    let mut mesh = analytic.clone();
    mesh.generate_tangents().expect("tangents");
    check_frames(&mesh, "mikk teapot");
    let (mut same_sign, mut close) = (0usize, 0usize);
    for (a, m) in analytic.vertices.iter().zip(&mesh.vertices) {
        same_sign += usize::from(a.tangent[3] == m.tangent[3]);
        close += usize::from(tangent(a).dot(tangent(m)) > 0.95);
    }
    let n = analytic.vertices.len() as f64;
    assert!(same_sign as f64 > 0.99 * n, "same sign {same_sign} of {n}");
    assert!(close as f64 > 0.95 * n, "close {close} of {n}");
}

#[test]
fn teapot_clamps_its_subdivisions() {
    let mesh = Mesh::teapot(0);
    assert_eq!(mesh.vertices.len(), 32 * 4);
    // One quad per patch: besides the 8 pole triangles, the spout's last two patches have
    // their four corners on one line (the lip's rim) and give no triangle.
    assert_eq!(mesh.triangle_count(), 64 - 8 - 4);
    check_indices(&mesh);
    check_frames(&mesh, "teapot(1)");
}

// ---------------------------------------------------------------------------------------------
// glTF

fn base64(data: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in data.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ALPHABET[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// A minimal glTF 2.0 JSON with one buffer as a data URI: positions, optional uvs, normals
/// and tangents, u16 indices, one node (with `node_extra`, e.g. a transform) in scene 0.
struct GltfSpec<'a> {
    positions: &'a [[f32; 3]],
    uvs: Option<&'a [[f32; 2]]>,
    normals: Option<&'a [[f32; 3]]>,
    tangents: Option<&'a [[f32; 4]]>,
    indices: &'a [u16],
    node_extra: &'a str,
    mode: u32,
}

fn gltf_json(spec: &GltfSpec<'_>) -> String {
    let mut bytes: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut attributes = Vec::new();
    let count = spec.positions.len();
    let mut add = |bytes: &mut Vec<u8>, floats: Vec<f32>, ty: &str, name: &str, minmax: bool| {
        let offset = bytes.len();
        for f in &floats {
            bytes.extend_from_slice(&f.to_le_bytes());
        }
        let view = views.len();
        views.push(format!(
            r#"{{"buffer":0,"byteOffset":{offset},"byteLength":{}}}"#,
            bytes.len() - offset
        ));
        let mut extra = String::new();
        if minmax {
            let mut lo = [f32::INFINITY; 3];
            let mut hi = [f32::NEG_INFINITY; 3];
            for p in spec.positions {
                for c in 0..3 {
                    lo[c] = lo[c].min(p[c]);
                    hi[c] = hi[c].max(p[c]);
                }
            }
            extra = format!(
                r#","min":[{},{},{}],"max":[{},{},{}]"#,
                lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]
            );
        }
        let accessor = accessors.len();
        accessors.push(format!(
            r#"{{"bufferView":{view},"componentType":5126,"count":{count},"type":"{ty}"{extra}}}"#
        ));
        attributes.push(format!(r#""{name}":{accessor}"#));
    };
    add(
        &mut bytes,
        spec.positions.iter().flatten().copied().collect(),
        "VEC3",
        "POSITION",
        true,
    );
    if let Some(uvs) = spec.uvs {
        add(
            &mut bytes,
            uvs.iter().flatten().copied().collect(),
            "VEC2",
            "TEXCOORD_0",
            false,
        );
    }
    if let Some(normals) = spec.normals {
        add(
            &mut bytes,
            normals.iter().flatten().copied().collect(),
            "VEC3",
            "NORMAL",
            false,
        );
    }
    if let Some(tangents) = spec.tangents {
        add(
            &mut bytes,
            tangents.iter().flatten().copied().collect(),
            "VEC4",
            "TANGENT",
            false,
        );
    }
    let offset = bytes.len();
    for i in spec.indices {
        bytes.extend_from_slice(&i.to_le_bytes());
    }
    views.push(format!(
        r#"{{"buffer":0,"byteOffset":{offset},"byteLength":{}}}"#,
        bytes.len() - offset
    ));
    accessors.push(format!(
        r#"{{"bufferView":{},"componentType":5123,"count":{},"type":"SCALAR"}}"#,
        views.len() - 1,
        spec.indices.len()
    ));
    let index_accessor = accessors.len() - 1;
    format!(
        r#"{{
  "asset": {{"version": "2.0", "generator": "depthrelief-render tests/mesh.rs"}},
  "scene": 0,
  "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0{node_extra}}}],
  "meshes": [{{"primitives": [{{"attributes": {{{attributes}}}, "indices": {index_accessor}, "mode": {mode}}}]}}],
  "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{data}"}}],
  "bufferViews": [{views}],
  "accessors": [{accessors}]
}}
"#,
        node_extra = spec.node_extra,
        attributes = attributes.join(","),
        mode = spec.mode,
        len = bytes.len(),
        data = base64(&bytes),
        views = views.join(","),
        accessors = accessors.join(","),
    )
}

/// Two triangles of a quad in the plane y = z, uv along x and down the slope.
const QUAD_POSITIONS: [[f32; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [2.0, 0.0, 0.0],
    [2.0, 1.0, 1.0],
    [0.0, 1.0, 1.0],
];
/// v grows downward in images: from the top edge (y = 1) to the bottom (y = 0).
const QUAD_UVS: [[f32; 2]; 4] = [[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]];
const QUAD_INDICES: [u16; 6] = [0, 1, 2, 0, 2, 3];

fn quad_spec<'a>() -> GltfSpec<'a> {
    GltfSpec {
        positions: &QUAD_POSITIONS,
        uvs: Some(&QUAD_UVS),
        normals: None,
        tangents: None,
        indices: &QUAD_INDICES,
        node_extra: "",
        mode: 4,
    }
}

/// A scratch folder for this test process (removed by the test that made it).
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "depthrelief-render-mesh-{}-{name}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).expect("scratch folder");
    dir
}

#[test]
fn gltf_without_normals_or_tangents_loads_with_computed_frames() {
    let dir = scratch("quad");
    let path = dir.join("quad.gltf");
    std::fs::write(&path, gltf_json(&quad_spec())).expect("write");
    let mesh = Mesh::from_gltf(&path).expect("loads");
    std::fs::remove_dir_all(&dir).ok();
    check_indices(&mesh);
    check_frames(&mesh, "gltf quad");
    assert_eq!(mesh.triangle_count(), 2);
    assert_eq!(mesh.vertices.len(), 4);
    let face = Vec3::new(0.0, -1.0, 1.0).normalize(); // (2,0,0) × (0,1,1)
    for (v, p) in mesh.vertices.iter().zip(QUAD_POSITIONS) {
        assert_eq!(v.position, p);
        assert!((normal(v) - face).length() < 1e-6, "N {}", normal(v));
        // +u is +x; +v (downward in the image) is toward y = 0, i.e. −(0, 1, 1).
        assert!((tangent(v) - Vec3::X).length() < 1e-6, "T {}", tangent(v));
        let b = bitangent(v);
        assert!(
            (b + Vec3::new(0.0, 1.0, 1.0).normalize()).length() < 1e-6,
            "B {b}"
        );
    }
    check_tangents_follow_uv(&mesh, "gltf quad");

    // The same from memory.
    let from_slice =
        Mesh::from_gltf_slice(gltf_json(&quad_spec()).as_bytes(), "quad").expect("slice");
    assert_eq!(from_slice, mesh);
}

#[test]
fn gltf_node_transforms_apply_normals_by_the_inverse_transpose() {
    // A triangle slanted in x and y, with its own normal and tangent, scaled by 2 in x and
    // moved up by 3.
    let positions = [[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let uvs = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
    let n = Vec3::new(-1.0, 1.0, 0.0).normalize();
    let normals = [n.to_array(); 3];
    let tangents = [[FRAC_1_SQRT_2, FRAC_1_SQRT_2, 0.0, 1.0]; 3];
    let spec = GltfSpec {
        positions: &positions,
        uvs: Some(&uvs),
        normals: Some(&normals),
        tangents: Some(&tangents),
        indices: &[0, 2, 1],
        node_extra: r#", "scale": [2, 1, 1], "translation": [0, 3, 0]"#,
        mode: 4,
    };
    let mesh = Mesh::from_gltf_slice(gltf_json(&spec).as_bytes(), "slanted").expect("loads");
    check_frames(&mesh, "slanted");
    assert_eq!(mesh.vertices[1].position, [2.0, 4.0, 0.0]);
    // Inverse transpose of diag(2, 1, 1) is diag(1/2, 1, 1): (−1/2, 1, 0) normalised.
    let expect_n = Vec3::new(-0.5, 1.0, 0.0).normalize();
    // Tangent transformed as a direction: (2, 1, 0), then orthogonal to N (it already is).
    let expect_t = Vec3::new(2.0, 1.0, 0.0).normalize();
    for v in &mesh.vertices {
        assert!((normal(v) - expect_n).length() < 1e-6, "N {}", normal(v));
        assert!((tangent(v) - expect_t).length() < 1e-6, "T {}", tangent(v));
        // glTF's `w · N × T` points along -v (its normal maps' +Y is up, v grows downward);
        // the renderer's along +v: the file's w = 1 is read as -1.
        assert_eq!(v.tangent[3], -1.0, "the file's w, negated");
    }
    assert_eq!(check_tangents_follow_uv(&mesh, "slanted"), 1);
    assert_eq!(mesh.indices, vec![0, 2, 1]);

    // A mirroring transform rewinds the triangle and flips w once more.
    let spec = GltfSpec {
        node_extra: r#", "scale": [-1, 1, 1]"#,
        ..spec
    };
    let mesh = Mesh::from_gltf_slice(gltf_json(&spec).as_bytes(), "mirrored").expect("loads");
    assert_eq!(mesh.indices, vec![0, 1, 2]);
    assert!(mesh.vertices.iter().all(|v| v.tangent[3] == 1.0));
    assert_eq!(check_tangents_follow_uv(&mesh, "mirrored"), 1);
    let expect_n = Vec3::new(1.0, 1.0, 0.0).normalize();
    for v in &mesh.vertices {
        assert!((normal(v) - expect_n).length() < 1e-6, "N {}", normal(v));
    }
}

#[test]
fn gltf_without_texcoord_0_is_a_clear_error() {
    let dir = scratch("nouv");
    let path = dir.join("no_uv.gltf");
    let spec = GltfSpec {
        uvs: None,
        ..quad_spec()
    };
    std::fs::write(&path, gltf_json(&spec)).expect("write");
    let err = Mesh::from_gltf(&path).expect_err("no uv");
    std::fs::remove_dir_all(&dir).ok();
    match &err {
        MeshError::NoUv { path: p } => assert_eq!(p, &path),
        other => panic!("expected NoUv, got {other:?}"),
    }
    let message = err.to_string();
    assert!(
        message.contains("no_uv.gltf") && message.contains("TEXCOORD_0"),
        "{message}"
    );
}

#[test]
fn gltf_missing_file_names_it() {
    let path = PathBuf::from("/nonexistent/depthrelief/teapot.gltf");
    let err = Mesh::from_gltf(&path).expect_err("missing");
    assert!(
        matches!(&err, MeshError::Io { path: p, .. } if p == &path),
        "{err:?}"
    );
    assert!(
        err.to_string()
            .contains("/nonexistent/depthrelief/teapot.gltf"),
        "{err}"
    );
}

#[test]
fn gltf_other_errors() {
    // Not glTF at all.
    let err = Mesh::from_gltf_slice(b"not json", "garbage.gltf").expect_err("garbage");
    assert!(matches!(err, MeshError::Gltf { .. }), "{err:?}");
    assert!(err.to_string().contains("garbage.gltf"), "{err}");
    // A triangle strip.
    let spec = GltfSpec {
        mode: 5,
        ..quad_spec()
    };
    let err = Mesh::from_gltf_slice(gltf_json(&spec).as_bytes(), "strip").expect_err("strip");
    match &err {
        MeshError::NotTriangles { mode, .. } => assert!(mode.contains("TriangleStrip"), "{mode}"),
        other => panic!("expected NotTriangles, got {other:?}"),
    }
    // An index out of range.
    let spec = GltfSpec {
        indices: &[0, 1, 7],
        ..quad_spec()
    };
    let err = Mesh::from_gltf_slice(gltf_json(&spec).as_bytes(), "oob").expect_err("oob");
    assert!(matches!(err, MeshError::Gltf { .. }), "{err:?}");
    // No meshes.
    let json = r#"{"asset": {"version": "2.0"}, "scenes": [{"nodes": []}], "scene": 0}"#;
    let err = Mesh::from_gltf_slice(json.as_bytes(), "empty.gltf").expect_err("empty");
    assert!(matches!(err, MeshError::Empty { .. }), "{err:?}");
    // An external buffer cannot be resolved from memory.
    let json =
        gltf_json(&quad_spec()).replace("data:application/octet-stream;base64,", "external.bin#");
    let err = Mesh::from_gltf_slice(json.as_bytes(), "external.gltf").expect_err("external");
    assert!(matches!(err, MeshError::Gltf { .. }), "{err:?}");
}

#[test]
fn gltf_with_external_buffer_resolves_next_to_the_file() {
    let dir = scratch("external");
    let json = gltf_json(&quad_spec());
    // Move the data URI's bytes to quad.bin.
    let start = json.find("base64,").expect("uri") + "base64,".len();
    let end = start + json[start..].find('"').expect("end");
    let encoded = &json[start..end];
    let decoded = decode_base64(encoded);
    std::fs::write(dir.join("quad.bin"), decoded).expect("write bin");
    let json = format!(
        "{}quad.bin{}",
        &json[..start - "data:application/octet-stream;base64,".len()],
        &json[end..]
    );
    let path = dir.join("quad.gltf");
    std::fs::write(&path, json).expect("write gltf");
    let mesh = Mesh::from_gltf(&path);
    std::fs::remove_dir_all(&dir).ok();
    let mesh = mesh.expect("loads");
    assert_eq!(mesh.triangle_count(), 2);
}

fn decode_base64(s: &str) -> Vec<u8> {
    let value = |c: u8| match c {
        b'A'..=b'Z' => u32::from(c - b'A'),
        b'a'..=b'z' => u32::from(c - b'a') + 26,
        b'0'..=b'9' => u32::from(c - b'0') + 52,
        b'+' => 62,
        b'/' => 63,
        _ => 0,
    };
    let mut out = Vec::new();
    for chunk in s.as_bytes().chunks(4) {
        let n = chunk.iter().fold(0u32, |acc, &c| (acc << 6) | value(c));
        let pad = chunk.iter().filter(|&&c| c == b'=').count();
        let bytes = [(n >> 16) as u8, (n >> 8) as u8, n as u8];
        out.extend_from_slice(&bytes[..3 - pad]);
    }
    out
}

#[test]
fn gltf_loads_a_generated_teapot_round_trip() {
    // Write the built-in teapot as glTF (positions and uvs; 32 × 9² vertices fit u16 indices)
    // without normals and tangents, reload: normals computed, tangents generated, all valid.
    let teapot = Mesh::teapot(8);
    let positions: Vec<[f32; 3]> = teapot.vertices.iter().map(|v| v.position).collect();
    let uvs: Vec<[f32; 2]> = teapot.vertices.iter().map(|v| v.uv).collect();
    let indices: Vec<u16> = teapot.indices.iter().map(|&i| i as u16).collect();
    let spec = GltfSpec {
        positions: &positions,
        uvs: Some(&uvs),
        normals: None,
        tangents: None,
        indices: &indices,
        node_extra: "",
        mode: 4,
    };
    let mesh = Mesh::from_gltf_slice(gltf_json(&spec).as_bytes(), "teapot").expect("loads");
    check_indices(&mesh);
    check_frames(&mesh, "teapot via glTF");
    assert_eq!(mesh.triangle_count(), teapot.triangle_count());
    // Computed normals roughly agree with the patch normals (patch seams differ).
    let agree = mesh
        .vertices
        .iter()
        .zip(&teapot.vertices)
        .filter(|(a, b)| normal(a).dot(normal(b)) > 0.9)
        .count();
    assert!(agree as f64 > 0.9 * teapot.vertices.len() as f64, "{agree}");
}
