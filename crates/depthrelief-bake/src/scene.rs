//! Analytic scenes for headless renders: a camera, one surface, and per pixel the view ray in
//! height-field space ([`ViewRay`]) plus the tangent frame that shading needs.
//!
//! ## Tangent space
//!
//! For every surface point the frame is `(T, B, N)`, orthonormal, in world space:
//!
//! - `T` points along `+u` (`∂p/∂u`, normalised), `B` along `+v` (`∂p/∂v`, normalised),
//! - `N` is the surface normal pointing **out** of the surface, so a view ray going into the
//!   surface has a tangent-space `z < 0`,
//! - images have `v` growing downward (row 0 is the top of the file), so a texture seen from
//!   outside reads the right way round when `u` grows to the right and `v` downward; the frame
//!   is then **left-handed**, `T × B = −N` (the usual frame for v-down texture coordinates;
//!   components are plain dot products, so handedness changes nothing else).
//!
//! The tangent-space view vector is `V_t = (V·T, V·B, V·N)` for the unit world direction `V`
//! of the camera ray, and the pixel's ray is `ViewRay::from_tangent(entry_uv, V_t,
//! depth_scale)` with `entry_uv` the texture coordinate where the camera ray meets the
//! geometry (not wrapped). One uv unit is one world unit on the plane and `1 / (4/π) ≈ 0.785`
//! world units at the sphere's equator; tangent space is treated in uv units (as a GPU shader
//! that builds `V_t` from a normalised TBN does), so `depth_scale` is the relief depth in uv
//! units as everywhere else.
//!
//! ## Camera
//!
//! A pinhole camera, `row 0 = top` of the image, square pixels, vertical field of view
//! [`VERTICAL_FOV_DEG`] (reduced on grazing planes, see [`SceneKind::Plane`]). Pixel `(i, j)`
//! looks through the point `((2 (i + 0.5) / W − 1) · aspect · tan(fov/2), (1 − 2 (j + 0.5) / H) ·
//! tan(fov/2))` of the image plane at unit distance. See [`Camera`].
//!
//! ## Scenes
//!
//! - [`SceneKind::Plane`]: the infinite plane `y = 0`, `N = +Y`, `T = +X`, `B = +Z`
//!   (`+X × +Z = −Y`), `u = x`, `v = z` (one tile per world unit).
//! - [`SceneKind::Sphere`]: the unit sphere at the origin,
//!   `p(φ, ϑ) = (sin ϑ cos φ, cos ϑ, sin ϑ sin φ)` (`ϑ` the polar angle from the north pole
//!   `+Y`), `u = −8 φ / 2π` (so `u` grows to the right seen from outside),
//!   `v = 4 ϑ / π` (square texels at the equator), `T = (sin φ, 0, −cos φ)`,
//!   `B = (cos ϑ cos φ, −sin ϑ, cos ϑ sin φ)`, `N = p`.
//!
//! Everything is computed per pixel from the pixel alone (in `f64`, stored as `f32`), so the
//! result does not depend on the number of threads.

use crate::ray::ViewRay;
use glam::{DVec2, DVec3, Vec2, Vec3};
use rayon::prelude::*;
use thiserror::Error;

/// Vertical field of view in degrees (before the grazing reduction of the plane).
pub const VERTICAL_FOV_DEG: f64 = 30.0;
/// Largest width or height of a scene, in pixels.
pub const MAX_SIDE: u32 = 8192;
/// Tiles of the height map across the frame width, at the centre of the plane scene.
pub const PLANE_TILES_ACROSS: f32 = 1.5;
/// Largest polar angle of the plane camera, degrees (the field of view shrinks to 2° there).
pub const PLANE_MAX_THETA_DEG: f32 = 88.0;
/// Height of the ground scene's camera above the plane, world units (one tile per unit).
pub const GROUND_EYE_HEIGHT: f64 = 1.7;
/// Vertical field of view of the ground scene, degrees.
pub const GROUND_FOV_DEG: f64 = 60.0;
/// Half extent of the ground scene's plane around the origin, world units: the square
/// `|x|, |z| <= GROUND_HALF_EXTENT` (the GPU draws a quad this size).
pub const GROUND_HALF_EXTENT: f64 = 400.0;
/// Height-map tiles around the sphere (in `u`, along the equator).
pub const SPHERE_TILES_U: f64 = 8.0;
/// Height-map tiles from pole to pole of the sphere (in `v`).
pub const SPHERE_TILES_V: f64 = 4.0;
/// Share of the frame's smaller side that the sphere's outline fills.
pub const SPHERE_FILL: f64 = 0.9;
/// Where `sin ϑ` (distance from the sphere's axis) is below this, the tangent degenerates and
/// the pixel shows no relief.
pub const POLE_EPSILON: f64 = 1e-4;

/// The surface of a scene.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum SceneKind {
    /// The infinite plane `y = 0` seen from polar angle `θ` (0 = straight down along `−N`, 88
    /// at most) and azimuth `AZ` (the direction the camera looks toward, measured around `N`
    /// from `+u` toward `+v`: at 0 the camera stands on the `−u` side looking toward `+u`). The
    /// camera looks at the origin from a distance such that [`PLANE_TILES_ACROSS`] tiles span
    /// the frame width there. The vertical field of view is `min(30°, 2 (89° − θ))`, so even at
    /// grazing angles the top row still sees the plane.
    Plane,
    /// The unit sphere, whole in frame ([`SPHERE_FILL`] of the smaller side), orbit camera:
    /// `AZ` is the longitude `φ` of the camera around the polar axis `+Y`, `THETA` its latitude
    /// above the equator (so view `0,0` looks at the equator point `φ = 0`, `u = 0`, `v = 2`,
    /// straight on). Tiled [`SPHERE_TILES_U`] × [`SPHERE_TILES_V`] times.
    #[default]
    Sphere,
    /// A floor to the horizon: the plane `y = 0` (axes as [`SceneKind::Plane`], one tile per
    /// world unit, the square of half side [`GROUND_HALF_EXTENT`]) seen by a camera
    /// [`GROUND_EYE_HEIGHT`] above it, heading `AZ` (as the plane's azimuth), looking `THETA`
    /// degrees below the horizon (default 15), vertical field of view [`GROUND_FOV_DEG`], so
    /// the horizon is in frame. [`SceneParams::ground_dolly`] moves the camera along its
    /// heading.
    Ground,
}

impl SceneKind {
    /// Stable name: `plane`, `sphere` or `ground`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            SceneKind::Plane => "plane",
            SceneKind::Sphere => "sphere",
            SceneKind::Ground => "ground",
        }
    }

    /// The scene named `name` (case-insensitive), if any.
    #[must_use]
    pub fn from_name(name: &str) -> Option<Self> {
        [SceneKind::Plane, SceneKind::Sphere, SceneKind::Ground]
            .into_iter()
            .find(|k| k.name().eq_ignore_ascii_case(name))
    }

    /// The default view `(azimuth, theta)` in degrees: `(0, 45)` for the plane, `(0, 0)` for
    /// the sphere, `(0, 15)` for the ground.
    #[must_use]
    pub fn default_view(self) -> (f32, f32) {
        match self {
            SceneKind::Plane => (0.0, 45.0),
            SceneKind::Sphere => (0.0, 0.0),
            SceneKind::Ground => (0.0, 15.0),
        }
    }

    /// The accepted range of the view's second angle (`θ` for the plane, latitude for the
    /// sphere), degrees, inclusive.
    #[must_use]
    pub fn theta_range(self) -> (f32, f32) {
        match self {
            SceneKind::Plane => (0.0, PLANE_MAX_THETA_DEG),
            SceneKind::Sphere => (-90.0, 90.0),
            SceneKind::Ground => (0.0, 90.0),
        }
    }
}

impl std::fmt::Display for SceneKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Errors in [`SceneParams`].
#[derive(Debug, Error, PartialEq)]
pub enum SceneError {
    /// A side is 0 or above [`MAX_SIDE`].
    #[error("image size {width}x{height}: each side must be 1 to {MAX_SIDE}")]
    Size {
        /// Width asked for.
        width: u32,
        /// Height asked for.
        height: u32,
    },
    /// The view angles are out of range or not finite.
    #[error("view {azimuth},{theta}: for the {kind} the second angle must lie in [{lo}, {hi}] degrees and both must be finite")]
    View {
        /// The scene.
        kind: SceneKind,
        /// Azimuth asked for.
        azimuth: f32,
        /// Polar angle or latitude asked for.
        theta: f32,
        /// Smallest accepted second angle.
        lo: f32,
        /// Largest accepted second angle.
        hi: f32,
    },
    /// The depth scale is not finite and positive.
    #[error("depth scale {0} must be finite and > 0")]
    DepthScale(f32),
    /// The plane's tiles across the frame are not finite and positive.
    #[error("plane tiles across {0} must be finite and > 0")]
    Tiles(f32),
    /// The ground camera's dolly is not finite.
    #[error("ground dolly {0} must be finite")]
    Dolly(f32),
    /// A curved ground truth was asked of a scene that has none (only the sphere has one,
    /// [`crate::curved`]).
    #[error("the {0} has no curved ground truth (only the sphere)")]
    Curved(&'static str),
}

/// What a scene render is made of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneParams {
    /// The surface.
    pub kind: SceneKind,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
    /// View azimuth `AZ`, degrees (see [`SceneKind`]).
    pub view_azimuth_deg: f32,
    /// View polar angle `θ` (plane) or latitude (sphere), degrees (see [`SceneKind`]).
    pub view_theta_deg: f32,
    /// Relief depth in uv units.
    pub depth_scale: f32,
    /// Plane only: tiles across the frame width at the centre ([`PLANE_TILES_ACROSS`]).
    pub plane_tiles_across: f32,
    /// Ground only: how far the camera has moved along its heading from above the origin,
    /// world units (0 by default; a dolly of frames steps it).
    pub ground_dolly: f32,
}

impl SceneParams {
    /// A scene of `kind`, `width × height` pixels, with its default view, depth scale 0.1 and
    /// [`PLANE_TILES_ACROSS`].
    #[must_use]
    pub fn new(kind: SceneKind, width: u32, height: u32) -> Self {
        let (az, theta) = kind.default_view();
        Self {
            kind,
            width,
            height,
            view_azimuth_deg: az,
            view_theta_deg: theta,
            depth_scale: 0.1,
            plane_tiles_across: PLANE_TILES_ACROSS,
            ground_dolly: 0.0,
        }
    }

    /// The same scene with the ground camera moved `dolly` world units along its heading.
    #[must_use]
    pub fn with_ground_dolly(mut self, dolly: f32) -> Self {
        self.ground_dolly = dolly;
        self
    }

    /// The same scene seen from `(azimuth, theta)` degrees.
    #[must_use]
    pub fn with_view(mut self, azimuth_deg: f32, theta_deg: f32) -> Self {
        self.view_azimuth_deg = azimuth_deg;
        self.view_theta_deg = theta_deg;
        self
    }

    /// The same scene with another depth scale.
    #[must_use]
    pub fn with_depth_scale(mut self, depth_scale: f32) -> Self {
        self.depth_scale = depth_scale;
        self
    }

    /// Checks the parameters.
    ///
    /// # Errors
    /// [`SceneError`] naming the bad value.
    pub fn validate(&self) -> Result<(), SceneError> {
        if self.width == 0 || self.height == 0 || self.width > MAX_SIDE || self.height > MAX_SIDE {
            return Err(SceneError::Size {
                width: self.width,
                height: self.height,
            });
        }
        let (lo, hi) = self.kind.theta_range();
        let theta = self.view_theta_deg;
        if !(self.view_azimuth_deg.is_finite() && (lo..=hi).contains(&theta)) {
            return Err(SceneError::View {
                kind: self.kind,
                azimuth: self.view_azimuth_deg,
                theta,
                lo,
                hi,
            });
        }
        if !(self.depth_scale.is_finite() && self.depth_scale > 0.0) {
            return Err(SceneError::DepthScale(self.depth_scale));
        }
        if self.kind == SceneKind::Plane
            && !(self.plane_tiles_across.is_finite() && self.plane_tiles_across > 0.0)
        {
            return Err(SceneError::Tiles(self.plane_tiles_across));
        }
        if !self.ground_dolly.is_finite() {
            return Err(SceneError::Dolly(self.ground_dolly));
        }
        Ok(())
    }

    /// Number of pixels.
    #[must_use]
    pub fn pixels(&self) -> usize {
        self.width as usize * self.height as usize
    }
}

/// A pinhole camera in world space (`f64`): the camera ray of pixel `(i, j)` starts at
/// `position` and goes along `forward + x · right + y · up` (then normalised) with
/// `x = (2 (i + 0.5) / W − 1) · tan_half_fov · aspect` and `y = (1 − 2 (j + 0.5) / H) ·
/// tan_half_fov`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub position: DVec3,
    /// Unit view direction (the centre of the frame).
    pub forward: DVec3,
    /// Unit screen-right direction, `forward × up`.
    pub right: DVec3,
    /// Unit screen-up direction.
    pub up: DVec3,
    /// `tan(vertical fov / 2)`.
    pub tan_half_fov: f64,
    /// Width over height.
    pub aspect: f64,
    /// Image width, pixels.
    pub width: u32,
    /// Image height, pixels.
    pub height: u32,
}

impl Camera {
    /// The camera of a scene (parameters are not checked; see [`SceneParams::validate`]).
    #[must_use]
    pub fn new(params: &SceneParams) -> Self {
        let aspect = f64::from(params.width) / f64::from(params.height);
        let az = f64::from(params.view_azimuth_deg).to_radians();
        let theta = f64::from(params.view_theta_deg).to_radians();
        match params.kind {
            SceneKind::Plane => {
                // Plane axes: T = +X (u), B = +Z (v), N = +Y.
                let t = DVec3::X;
                let b = DVec3::Z;
                let n = DVec3::Y;
                let heading = az.cos() * t + az.sin() * b;
                let fov_deg = VERTICAL_FOV_DEG.min(2.0 * (89.0 - f64::from(params.view_theta_deg)));
                let tan_half_fov = (fov_deg.to_radians() / 2.0).tan();
                let distance = f64::from(params.plane_tiles_across) / (2.0 * aspect * tan_half_fov);
                let forward = theta.sin() * heading - theta.cos() * n;
                let up = theta.cos() * heading + theta.sin() * n;
                Self {
                    position: -distance * forward,
                    forward,
                    right: forward.cross(up),
                    up,
                    tan_half_fov,
                    aspect,
                    width: params.width,
                    height: params.height,
                }
            }
            SceneKind::Ground => {
                let heading = DVec3::new(az.cos(), 0.0, az.sin());
                let forward = theta.cos() * heading - theta.sin() * DVec3::Y;
                let up = theta.sin() * heading + theta.cos() * DVec3::Y;
                Self {
                    position: GROUND_EYE_HEIGHT * DVec3::Y
                        + f64::from(params.ground_dolly) * heading,
                    forward,
                    right: forward.cross(up),
                    up,
                    tan_half_fov: (GROUND_FOV_DEG.to_radians() / 2.0).tan(),
                    aspect,
                    width: params.width,
                    height: params.height,
                }
            }
            SceneKind::Sphere => {
                let tan_half_fov = (VERTICAL_FOV_DEG.to_radians() / 2.0).tan();
                // The outline of a sphere of angular radius α projects to a circle of radius
                // tan α on the image plane at unit distance.
                let tan_alpha = SPHERE_FILL * tan_half_fov * aspect.min(1.0);
                let distance = 1.0 / tan_alpha.atan().sin();
                let radial = DVec3::new(az.cos(), 0.0, az.sin());
                let dir = theta.cos() * radial + theta.sin() * DVec3::Y;
                let forward = -dir;
                let up = theta.cos() * DVec3::Y - theta.sin() * radial;
                Self {
                    position: distance * dir,
                    forward,
                    right: forward.cross(up),
                    up,
                    tan_half_fov,
                    aspect,
                    width: params.width,
                    height: params.height,
                }
            }
        }
    }

    /// The unit world direction of the camera ray through the centre of pixel `(i, j)`
    /// (`j = 0` is the top row).
    #[must_use]
    pub fn pixel_dir(&self, i: u32, j: u32) -> DVec3 {
        self.dir_at(f64::from(i) + 0.5, f64::from(j) + 0.5)
    }

    /// The unit world direction through the image point `(x, y)` in pixels from the top-left
    /// corner (a pixel's centre is `(i + 0.5, j + 0.5)`).
    #[must_use]
    pub fn dir_at(&self, x: f64, y: f64) -> DVec3 {
        let x = (2.0 * x / f64::from(self.width) - 1.0) * self.tan_half_fov * self.aspect;
        let y = (1.0 - 2.0 * y / f64::from(self.height)) * self.tan_half_fov;
        (self.forward + x * self.right + y * self.up).normalize()
    }
}

/// What one pixel sees of the surface: its view ray in height-field space and its frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelRay {
    /// The view ray in height-field space (entry not wrapped).
    pub ray: ViewRay,
    /// The unit tangent-space view vector `V_t` (`z < 0`).
    pub view_tangent: Vec3,
    /// `T`, world space, unit.
    pub tangent: Vec3,
    /// `B`, world space, unit.
    pub bitangent: Vec3,
    /// `N`, world space, unit, outward.
    pub normal: Vec3,
    /// The change of the entry uv per pixel along the screen's x (toward the right): the
    /// difference of the uv where the rays through the pixel's left and right edges meet the
    /// surface's tangent plane at the entry. Infinite where one of them misses that plane.
    /// The CPU's twin of the GPU's `dpdx(uv)` ([`crate::lod::footprint_texels`]).
    pub duv_dx: Vec2,
    /// As [`PixelRay::duv_dx`] along the screen's y (downward).
    pub duv_dy: Vec2,
}

impl PixelRay {
    /// A world-space vector in this pixel's tangent space: `(w·T, w·B, w·N)`.
    #[must_use]
    pub fn to_tangent(&self, w: Vec3) -> Vec3 {
        Vec3::new(
            w.dot(self.tangent),
            w.dot(self.bitangent),
            w.dot(self.normal),
        )
    }
}

/// The surface point a camera ray meets: uv, the frame `(T, B, N)` and the uv units per world
/// unit along `T` and `B`.
struct SurfaceHit {
    p: DVec3,
    uv: DVec2,
    t: DVec3,
    b: DVec3,
    n: DVec3,
    uv_per_world: DVec2,
}

fn hit_plane(origin: DVec3, dir: DVec3) -> Option<SurfaceHit> {
    // Only rays going down from above the plane meet it (NaN fails both tests).
    let down = dir.y < 0.0 && origin.y > 0.0;
    if !down {
        return None;
    }
    let t = -origin.y / dir.y;
    let p = origin + t * dir;
    let uv = DVec2::new(p.x, p.z);
    uv.is_finite().then_some(SurfaceHit {
        p,
        uv,
        t: DVec3::X,
        b: DVec3::Z,
        n: DVec3::Y,
        uv_per_world: DVec2::ONE,
    })
}

/// [`hit_plane`] within the ground's square ([`GROUND_HALF_EXTENT`]).
fn hit_ground(origin: DVec3, dir: DVec3) -> Option<SurfaceHit> {
    let hit = hit_plane(origin, dir)?;
    (hit.uv.x.abs() <= GROUND_HALF_EXTENT && hit.uv.y.abs() <= GROUND_HALF_EXTENT).then_some(hit)
}

fn hit_sphere(origin: DVec3, dir: DVec3, seam_opposite: f64) -> Option<SurfaceHit> {
    // |o + t d|² = 1 with |d| = 1.
    let od = origin.dot(dir);
    let disc = od * od - (origin.length_squared() - 1.0);
    if disc.is_nan() || disc < 0.0 {
        return None;
    }
    let t = -od - disc.sqrt();
    if t.is_nan() || t <= 0.0 {
        return None;
    }
    let p = (origin + t * dir).normalize();
    let sin_theta = (p.x * p.x + p.z * p.z).sqrt();
    if sin_theta < POLE_EPSILON {
        return None;
    }
    let uv = sphere_uv(p, seam_opposite);
    let (cos_phi, sin_phi) = (p.x / sin_theta, p.z / sin_theta);
    Some(SurfaceHit {
        p,
        uv,
        t: DVec3::new(sin_phi, 0.0, -cos_phi),
        b: DVec3::new(p.y * cos_phi, -sin_theta, p.y * sin_phi),
        n: p,
        // |∂p/∂u| = sin ϑ · 2π / 8, |∂p/∂v| = π / 4.
        uv_per_world: DVec2::new(
            SPHERE_TILES_U / (std::f64::consts::TAU * sin_theta),
            SPHERE_TILES_V / std::f64::consts::PI,
        ),
    })
}

/// The texture coordinates of the sphere scene at the direction `p` from its centre (any
/// length): `u = −8 φ / 2π`, `v = 4 ϑ / π` (module documentation), the longitude `φ` taken
/// within `π` of `seam_opposite` (the camera's longitude, so the seam lies behind the sphere
/// and `u` is continuous over the visible half).
#[must_use]
pub fn sphere_uv(p: DVec3, seam_opposite: f64) -> DVec2 {
    let p = p.normalize();
    let polar = p.y.clamp(-1.0, 1.0).acos();
    // φ in (seam − π, seam + π]: centred on the camera's longitude, the seam lies behind.
    let raw = p.z.atan2(p.x);
    let tau = std::f64::consts::TAU;
    let phi = seam_opposite + (raw - seam_opposite + std::f64::consts::PI).rem_euclid(tau)
        - std::f64::consts::PI;
    DVec2::new(
        -SPHERE_TILES_U * phi / tau,
        SPHERE_TILES_V * polar / std::f64::consts::PI,
    )
}

/// The ray of pixel `(i, j)`, `None` where it misses the surface (or meets it edge-on or at a
/// pole of the sphere).
#[must_use]
pub fn pixel_ray(params: &SceneParams, camera: &Camera, i: u32, j: u32) -> Option<PixelRay> {
    pixel_ray_at(params, camera, f64::from(i) + 0.5, f64::from(j) + 0.5)
}

/// The ray through the image point `(x, y)` in pixels from the top-left corner (pixel `(i, j)`'s
/// centre is `(i + 0.5, j + 0.5)`), its uv differentials over one pixel around that point;
/// `None` where it misses the surface.
#[must_use]
pub fn pixel_ray_at(params: &SceneParams, camera: &Camera, x: f64, y: f64) -> Option<PixelRay> {
    let dir = camera.dir_at(x, y);
    let hit = match params.kind {
        SceneKind::Plane => hit_plane(camera.position, dir),
        SceneKind::Ground => hit_ground(camera.position, dir),
        SceneKind::Sphere => hit_sphere(
            camera.position,
            dir,
            f64::from(params.view_azimuth_deg).to_radians(),
        ),
    }?;
    let v = DVec3::new(dir.dot(hit.t), dir.dot(hit.b), dir.dot(hit.n))
        .normalize()
        .as_vec3();
    let entry = Vec2::new(hit.uv.x as f32, hit.uv.y as f32);
    let ray = ViewRay::try_from_tangent(entry, v, params.depth_scale)?;
    let duv_dx = uv_differential(camera, &hit, (x - 0.5, y), (x + 0.5, y));
    let duv_dy = uv_differential(camera, &hit, (x, y - 0.5), (x, y + 0.5));
    ray.slope.is_finite().then_some(PixelRay {
        ray,
        view_tangent: v,
        tangent: hit.t.as_vec3(),
        bitangent: hit.b.as_vec3(),
        normal: hit.n.as_vec3(),
        duv_dx,
        duv_dy,
    })
}

/// The uv difference between the image points `a` and `b`, their rays met with the tangent
/// plane of `hit`; infinite where either ray does not go into that plane.
fn uv_differential(camera: &Camera, hit: &SurfaceHit, a: (f64, f64), b: (f64, f64)) -> Vec2 {
    let n = hit.n;
    // The eye's height above the tangent plane; a ray d meets it at eye + d h / (−d·n).
    let h = (camera.position - hit.p).dot(n);
    let meet = |(x, y): (f64, f64)| -> Option<DVec3> {
        let d = camera.dir_at(x, y);
        let down = -d.dot(n);
        (down > 0.0).then(|| d * (h / down))
    };
    match (meet(a), meet(b)) {
        (Some(pa), Some(pb)) if h > 0.0 => {
            let dp = pb - pa;
            let duv = DVec2::new(
                dp.dot(hit.t) * hit.uv_per_world.x,
                dp.dot(hit.b) * hit.uv_per_world.y,
            );
            let duv = Vec2::new(duv.x as f32, duv.y as f32);
            if duv.is_finite() {
                duv
            } else {
                Vec2::splat(f32::INFINITY)
            }
        }
        _ => Vec2::splat(f32::INFINITY),
    }
}

/// One [`PixelRay`] per pixel, row-major, row 0 at the top; `None` where the pixel misses the
/// surface. Computed in parallel, each pixel from itself alone (deterministic).
///
/// # Errors
/// [`SceneError`] for bad parameters.
pub fn pixel_rays(params: &SceneParams) -> Result<Vec<Option<PixelRay>>, SceneError> {
    params.validate()?;
    let camera = Camera::new(params);
    let w = params.width as usize;
    Ok((0..params.pixels())
        .into_par_iter()
        .map(|k| pixel_ray(params, &camera, (k % w) as u32, (k / w) as u32))
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn centre(params: &SceneParams) -> Option<PixelRay> {
        // Odd sizes put a pixel centre exactly on the optical axis.
        let cam = Camera::new(params);
        pixel_ray(params, &cam, params.width / 2, params.height / 2)
    }

    #[test]
    fn frames_are_v_down_left_handed_and_orthonormal() {
        for kind in [SceneKind::Plane, SceneKind::Sphere] {
            let p = SceneParams::new(kind, 33, 21).with_view(30.0, 40.0);
            for r in pixel_rays(&p).unwrap().into_iter().flatten() {
                let tb = r.tangent.cross(r.bitangent);
                assert!(
                    (tb + r.normal).length() < 1e-4,
                    "{kind}: {tb} vs {}",
                    r.normal
                );
                assert!(r.tangent.dot(r.bitangent).abs() < 1e-5);
                assert!((r.normal.length() - 1.0).abs() < 1e-5);
                assert!(r.view_tangent.z < 0.0);
            }
        }
    }

    #[test]
    fn plane_centre_ray_has_the_view_angles() {
        for (az, theta) in [
            (0.0f32, 45.0f32),
            (90.0, 30.0),
            (-135.0, 70.0),
            (10.0, 85.0),
        ] {
            let p = SceneParams::new(SceneKind::Plane, 65, 49).with_view(az, theta);
            let r = centre(&p).expect("the centre sees the plane");
            let v = r.view_tangent;
            assert!((v.z.abs() - theta.to_radians().cos()).abs() < 1e-5, "{v}");
            // The slope points along the view azimuth (from +u toward +v).
            let (s, c) = az.to_radians().sin_cos();
            let dir = r.ray.slope.normalize();
            assert!((dir - Vec2::new(c, s)).length() < 1e-4, "{az}: {dir}");
            // The centre looks at the origin.
            assert!(r.ray.entry.length() < 1e-5, "{}", r.ray.entry);
            let want = p.depth_scale * theta.to_radians().tan();
            assert!((r.ray.slope.length() - want).abs() < 1e-4 * want.max(1.0));
        }
    }

    #[test]
    fn plane_straight_down_and_width_in_tiles() {
        let p = SceneParams::new(SceneKind::Plane, 101, 51).with_view(0.0, 0.0);
        let r = centre(&p).unwrap();
        assert!((r.view_tangent - Vec3::NEG_Z).length() < 1e-6);
        assert!(r.ray.slope.length() < 1e-6);
        // Looking straight down, the frame's width spans 1.5 tiles (pixel centres: 100/101).
        let cam = Camera::new(&p);
        let left = pixel_ray(&p, &cam, 0, 25).unwrap().ray.entry;
        let right = pixel_ray(&p, &cam, 100, 25).unwrap().ray.entry;
        let span = (right - left).length();
        assert!((span - 1.5 * 100.0 / 101.0).abs() < 1e-4, "{span}");
        // Top of the frame is the heading (+u at azimuth 0), right of the frame is +v: the
        // texture turned a quarter, not mirrored.
        let top = pixel_ray(&p, &cam, 50, 0).unwrap().ray.entry;
        assert!(top.x > 0.3 && top.y.abs() < 1e-5, "{top}");
        assert!(right.y > 0.5 && right.x.abs() < 1e-5, "{right}");
    }

    #[test]
    fn grazing_plane_fills_the_frame() {
        for theta in [85.0f32, 88.0] {
            let p = SceneParams::new(SceneKind::Plane, 40, 30).with_view(0.0, theta);
            assert!(
                pixel_rays(&p).unwrap().iter().all(Option::is_some),
                "{theta}"
            );
        }
        // At a steep view, nothing misses either.
        let p = SceneParams::new(SceneKind::Plane, 40, 30).with_view(0.0, 45.0);
        assert!(pixel_rays(&p).unwrap().iter().all(Option::is_some));
    }

    #[test]
    fn sphere_centre_hits_the_equator_head_on() {
        let p = SceneParams::new(SceneKind::Sphere, 63, 63);
        let r = centre(&p).unwrap();
        assert!(
            (r.view_tangent - Vec3::NEG_Z).length() < 1e-6,
            "{}",
            r.view_tangent
        );
        assert!(r.ray.entry.x.abs() < 1e-6, "{}", r.ray.entry);
        assert!((r.ray.entry.y - 2.0).abs() < 1e-6, "{}", r.ray.entry);
        // At latitude 30 the centre hits v = 4 · 60° / 180° and still looks straight in.
        let p = p.with_view(90.0, 30.0);
        let r = centre(&p).unwrap();
        assert!((r.view_tangent - Vec3::NEG_Z).length() < 1e-5);
        assert!((r.ray.entry.y - 4.0 / 3.0).abs() < 1e-5, "{}", r.ray.entry);
        assert!((r.ray.entry.x + 2.0).abs() < 1e-5, "{}", r.ray.entry);
    }

    #[test]
    fn sphere_misses_outside_and_fills_ninety_percent() {
        let p = SceneParams::new(SceneKind::Sphere, 101, 101);
        let rays = pixel_rays(&p).unwrap();
        assert!(rays[0].is_none() && rays[100].is_none() && rays[101 * 101 - 1].is_none());
        // The middle row: 90 % of the width (± a pixel) shows the sphere.
        let row = &rays[50 * 101..51 * 101];
        let hits = row.iter().filter(|r| r.is_some()).count();
        assert!((89..=92).contains(&hits), "{hits}");
        let column = (0..101).filter(|j| rays[j * 101 + 50].is_some()).count();
        assert!((89..=92).contains(&column), "{column}");
        // Wider than tall: the height is the smaller side and still 90 %.
        let p = SceneParams::new(SceneKind::Sphere, 200, 101);
        let rays = pixel_rays(&p).unwrap();
        let column = (0..101).filter(|j| rays[j * 200 + 100].is_some()).count();
        assert!((89..=92).contains(&column), "{column}");
    }

    #[test]
    fn sphere_uv_grows_with_longitude_and_southward() {
        let p = SceneParams::new(SceneKind::Sphere, 101, 101);
        let cam = Camera::new(&p);
        let c = pixel_ray(&p, &cam, 50, 50).unwrap().ray.entry;
        let below = pixel_ray(&p, &cam, 50, 70).unwrap().ray.entry;
        let left = pixel_ray(&p, &cam, 30, 50).unwrap().ray.entry;
        assert!(below.y > c.y, "v grows downward on screen");
        // Not mirrored: u grows to the right on screen.
        assert!(left.x < c.x, "u grows to the right");
    }

    #[test]
    fn sphere_seam_is_behind() {
        // Looking at φ = 180°, the entry u stays continuous across the frame centre.
        let p = SceneParams::new(SceneKind::Sphere, 101, 101).with_view(180.0, 0.0);
        let cam = Camera::new(&p);
        let us: Vec<f32> = (20..=80)
            .map(|i| pixel_ray(&p, &cam, i, 50).unwrap().ray.entry.x)
            .collect();
        assert!(us.windows(2).all(|w| (w[1] - w[0]).abs() < 0.1), "{us:?}");
        assert!((us[30] + 4.0).abs() < 1e-4, "{}", us[30]);
    }

    #[test]
    fn bad_parameters_are_refused() {
        let p = SceneParams::new(SceneKind::Plane, 0, 5);
        assert!(matches!(pixel_rays(&p), Err(SceneError::Size { .. })));
        let p = SceneParams::new(SceneKind::Plane, 5, 5).with_view(0.0, 89.0);
        assert!(matches!(pixel_rays(&p), Err(SceneError::View { .. })));
        let p = SceneParams::new(SceneKind::Sphere, 5, 5).with_view(f32::NAN, 0.0);
        assert!(matches!(pixel_rays(&p), Err(SceneError::View { .. })));
        let p = SceneParams::new(SceneKind::Sphere, 5, 5).with_depth_scale(0.0);
        assert!(matches!(pixel_rays(&p), Err(SceneError::DepthScale(_))));
        assert_eq!(SceneKind::from_name("Plane"), Some(SceneKind::Plane));
        assert_eq!(SceneKind::from_name("cube"), None);
    }
}
