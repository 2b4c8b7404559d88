//! The scenes of the viewer and its orbit camera.
//!
//! The plane, the sphere and the ground use the CPU scenes' own cameras ([`Camera::new`]), so at zoom 1 a
//! `--view AZ,THETA` shows exactly what `render --view AZ,THETA` shows; the teapot and glTF
//! meshes get an orbit camera around their bounds, as in `render`. Zoom moves the eye toward
//! the pivot (the origin, or the centre of the mesh's bounds) along the line of sight.

use std::path::PathBuf;

use anyhow::{Context as _, Result};
use depthrelief::bake::scene::{Camera, SceneKind, SceneParams};
use depthrelief::render::Mesh;
use glam::{DVec3, Vec3};

/// Half extent of the plane mesh in uv units (beyond what the plane camera sees at 88°).
pub const PLANE_HALF_EXTENT: f32 = 400.0;

/// Vertical field of view of the orbit camera of meshes, degrees.
const ORBIT_FOV_DEG: f64 = 30.0;

/// The smallest and largest zoom factors.
pub const ZOOM_RANGE: (f32, f32) = (0.25, 8.0);

/// What is drawn with relief.
#[derive(Clone, Debug, PartialEq)]
pub enum SceneChoice {
    /// The plane y = 0 (camera of the CPU plane scene).
    Plane,
    /// The unit sphere (camera of the CPU sphere scene).
    Sphere,
    /// The plane to the horizon (camera of the CPU ground scene: 1.7 above the plane, the
    /// second view angle its pitch below the horizon).
    Ground,
    /// The Utah teapot, orbit camera.
    Teapot,
    /// A glTF file, orbit camera.
    Gltf(PathBuf),
}

impl SceneChoice {
    /// The built-in scenes, in menu order.
    pub const BUILTIN: [SceneChoice; 4] = [
        SceneChoice::Plane,
        SceneChoice::Sphere,
        SceneChoice::Ground,
        SceneChoice::Teapot,
    ];

    /// `plane`, `sphere`, `ground`, `teapot` or the glTF path.
    pub fn name(&self) -> String {
        match self {
            SceneChoice::Plane => "plane".into(),
            SceneChoice::Sphere => "sphere".into(),
            SceneChoice::Ground => "ground".into(),
            SceneChoice::Teapot => "teapot".into(),
            SceneChoice::Gltf(p) => p.display().to_string(),
        }
    }

    /// The analytic CPU scene, for the plane, the sphere and the ground.
    pub fn analytic(&self) -> Option<SceneKind> {
        match self {
            SceneChoice::Plane => Some(SceneKind::Plane),
            SceneChoice::Sphere => Some(SceneKind::Sphere),
            SceneChoice::Ground => Some(SceneKind::Ground),
            _ => None,
        }
    }

    /// The default view `(azimuth, theta)`, degrees (as `render`'s).
    pub fn default_view(&self) -> (f32, f32) {
        self.analytic().map_or((30.0, 20.0), |k| k.default_view())
    }

    /// The range of the second view angle, degrees.
    pub fn theta_range(&self) -> (f32, f32) {
        self.analytic().map_or((-89.0, 89.0), |k| k.theta_range())
    }

    /// Whether `path` names a glTF file (by its extension).
    pub fn is_gltf_path(path: &std::path::Path) -> bool {
        path.extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("gltf") || e.eq_ignore_ascii_case("glb"))
    }

    /// The mesh of the scene. Errors name the glTF file and what is wrong with it.
    pub fn mesh(&self) -> Result<Mesh> {
        Ok(match self {
            SceneChoice::Plane => Mesh::plane(PLANE_HALF_EXTENT, 64),
            SceneChoice::Sphere => Mesh::scene_sphere(128, 64),
            SceneChoice::Ground => Mesh::for_scene(SceneKind::Ground),
            SceneChoice::Teapot => Mesh::teapot(24),
            SceneChoice::Gltf(path) => Mesh::from_gltf(path).context("scene")?,
        })
    }
}

/// `--scene`: `plane`, `sphere`, `ground`, `teapot` or a `FILE.gltf` / `FILE.glb`.
pub fn parse_scene(s: &str) -> Result<SceneChoice, String> {
    match s {
        "plane" => Ok(SceneChoice::Plane),
        "sphere" => Ok(SceneChoice::Sphere),
        "ground" => Ok(SceneChoice::Ground),
        "teapot" => Ok(SceneChoice::Teapot),
        f if SceneChoice::is_gltf_path(std::path::Path::new(f)) => {
            Ok(SceneChoice::Gltf(PathBuf::from(f)))
        }
        _ => Err("expected plane, sphere, ground, teapot or a FILE.gltf / FILE.glb".to_owned()),
    }
}

/// The orbit camera's state: view angles as in `--view` and a zoom factor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    /// Azimuth, degrees.
    pub azimuth: f32,
    /// Polar angle (plane) or latitude (sphere, meshes), degrees.
    pub theta: f32,
    /// 1 = the scene's own framing; larger is closer.
    pub zoom: f32,
}

impl Orbit {
    /// The view `(azimuth, theta)` at zoom 1.
    pub fn new(view: (f32, f32)) -> Self {
        Self {
            azimuth: view.0,
            theta: view.1,
            zoom: 1.0,
        }
    }

    /// Turns the view by a drag of `(dx, dy)` points, keeping theta in `range`.
    pub fn drag(&mut self, dx: f32, dy: f32, range: (f32, f32)) {
        self.azimuth = (self.azimuth - 0.4 * dx).rem_euclid(360.0);
        self.theta = (self.theta + 0.4 * dy).clamp(range.0, range.1);
    }

    /// Zooms by a wheel movement of `dy` points (positive: closer).
    pub fn wheel(&mut self, dy: f32) {
        self.zoom = (self.zoom * (0.004 * dy).exp()).clamp(ZOOM_RANGE.0, ZOOM_RANGE.1);
    }
}

/// The camera of `scene` for a `width × height` target and its near and far planes.
/// `bounds` are the mesh's (used for the orbit of meshes).
pub fn camera(
    scene: &SceneChoice,
    bounds: (Vec3, Vec3),
    orbit: &Orbit,
    width: u32,
    height: u32,
) -> (Camera, f32, f32) {
    let (mut cam, pivot, near, far, min_distance) = match scene.analytic() {
        Some(kind) => {
            let params =
                SceneParams::new(kind, width, height).with_view(orbit.azimuth, orbit.theta);
            let min = if kind == SceneKind::Sphere {
                1.05
            } else {
                0.05
            };
            (
                Camera::new(&params),
                DVec3::ZERO,
                0.01,
                4.0 * PLANE_HALF_EXTENT,
                min,
            )
        }
        None => {
            let (lo, hi) = bounds;
            let centre = ((lo + hi) * 0.5).as_dvec3();
            let radius = f64::from((hi - lo).length() * 0.5).max(1e-6);
            let aspect = f64::from(width) / f64::from(height.max(1));
            let tan_half_fov = (ORBIT_FOV_DEG / 2.0).to_radians().tan();
            let fit = tan_half_fov * aspect.min(1.0);
            let distance = radius / fit.atan().sin() * 0.85;
            let (az, lat) = (
                f64::from(orbit.azimuth).to_radians(),
                f64::from(orbit.theta).to_radians(),
            );
            let dir = DVec3::new(lat.cos() * az.cos(), lat.sin(), lat.cos() * az.sin());
            let forward = -dir;
            let up = (DVec3::Y - forward * forward.dot(DVec3::Y)).normalize();
            let cam = Camera {
                position: centre + dir * distance,
                forward,
                right: forward.cross(up),
                up,
                tan_half_fov,
                aspect,
                width,
                height,
            };
            let r = radius as f32;
            (cam, centre, 0.01 * r, 20.0 * r, 1.05 * radius)
        }
    };
    let offset = cam.position - pivot;
    let distance = offset.length();
    let zoomed = (distance / f64::from(orbit.zoom)).max(min_distance.min(distance));
    cam.position = pivot + offset * (zoomed / distance.max(1e-12));
    (cam, near, far)
}
