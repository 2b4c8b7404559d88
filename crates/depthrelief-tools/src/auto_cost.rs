//! The cost model of `Method::auto` fitted to a GPU: per method, frames of two settings of its
//! ladder at three views of the user's field on the scene it will be drawn on (the plane, or
//! the sphere for a curved mesh), timed in alternated rounds, each frame's fetches charged by
//! 8-lane groups from the CPU twin on the same pixels; a line per method through its `(charged
//! fetches, ms)` points ([`AutoCost::fitted`]).

use anyhow::{Context, Result};
use depthrelief::bake::methods::auto::AutoCost;
use depthrelief::bake::methods::{Method, MethodData, MethodId, MethodSettings};
use depthrelief::bake::record::{RayRecord, SIMD_GROUP_8};
use depthrelief::bake::scene::{self, Camera, PixelRay, SceneKind, SceneParams};
use depthrelief::bake::{shade, HeightField};
use depthrelief::render::{
    set_camera, GpuContext, HeadlessTarget, Material, Mesh, MeshBuffers, ReliefRenderer,
};
use rayon::prelude::*;

/// The views of the fit: these polar angles of the plane (azimuth 30°), or latitudes of the
/// sphere.
const VIEWS: [f32; 3] = [0.0, 60.0, 80.0];
/// The side of a fit frame, pixels.
const SIZE: u32 = 256;
/// The ladder steps timed per method (indices into its ladder).
const STEPS: [usize; 2] = [0, 2];

/// The charged fetches of `method` on `rays`, the pixel rays of `params`.
fn charged(
    field: &HeightField,
    data: &MethodData,
    method: Method,
    params: &SceneParams,
    rays: &[Option<PixelRay>],
) -> Result<f64> {
    let tracer = data.tracer(field, method)?;
    let traces: Vec<_> = rays
        .par_iter()
        .map(|p| p.map(|p| (p.ray, tracer.trace(&p.ray))))
        .collect();
    let mut record = RayRecord::new(params.width, params.height);
    for (i, t) in traces.iter().enumerate() {
        if let Some((ray, t)) = t {
            record.set(i, ray, t.hit_d, t.height_fetches, t.depthmap_fetches);
        }
    }
    Ok(record.group_fetches(SIMD_GROUP_8))
}

/// Fits the cost of `methods` on `ctx`'s adapter over `rounds` alternated rounds (after one
/// warm-up), drawn on `kind` (the plane or the sphere): `data` holds every piece they read, at
/// its depth scale.
///
/// # Errors
/// A method whose data is missing, a GPU failure.
pub fn calibrate(
    ctx: &GpuContext,
    field: &HeightField,
    data: &MethodData,
    methods: &[MethodId],
    kind: SceneKind,
    rounds: u32,
) -> Result<AutoCost> {
    let mut renderer = ReliefRenderer::new(&ctx.device)?;
    let mut materials: Vec<(MethodId, Material)> = Vec::new();
    for &id in methods {
        let m = renderer.material(&ctx.device, &ctx.queue, field, &id.default_method(), data)?;
        materials.push((id, m));
    }
    let mesh = Mesh::for_scene(kind);
    let azimuth = if kind == SceneKind::Plane { 30.0 } else { 0.0 };
    let mesh = MeshBuffers::new(&ctx.device, &mesh.vertices, &mesh.indices)?;
    let target = HeadlessTarget::new(ctx, SIZE, SIZE)?;
    // The views' pixel rays, computed once for every method and setting.
    let views: Vec<(SceneParams, Vec<Option<PixelRay>>)> = VIEWS
        .iter()
        .map(|&theta| {
            let params = SceneParams::new(kind, SIZE, SIZE)
                .with_view(azimuth, theta)
                .with_depth_scale(data.depth_scale);
            Ok((params, scene::pixel_rays(&params).context("fit view")?))
        })
        .collect::<Result<_>>()?;
    // Every (method, setting, view) of the fit, with its charged fetches.
    let mut points: Vec<(MethodId, Method, SceneParams, f64)> = Vec::new();
    for &id in methods {
        let ladder = id.ladder(&MethodSettings::default());
        for &k in &STEPS {
            let Some(&method) = ladder.get(k.min(ladder.len().saturating_sub(1))) else {
                continue;
            };
            for (params, rays) in &views {
                let c = charged(field, data, method, params, rays)?;
                points.push((id, method, *params, c));
            }
        }
    }
    let ms = crate::timing::alternated_medians(points.len(), rounds, |k| {
        let (id, method, params, _) = &points[k];
        let material = &materials
            .iter()
            .find(|m| m.0 == *id)
            .context("a material per method")?
            .1;
        let mut u = *material.uniforms();
        u.set_light(shade::default_light());
        set_camera(&mut u, &Camera::new(params), 0.01, 1600.0);
        Ok(target
            .render_timed(ctx, &mut renderer, material.gpu(), &mesh, method, &u)?
            .ms)
    })?;
    let samples: Vec<(MethodId, f64, f64)> = points
        .iter()
        .zip(ms)
        .map(|(p, ms)| (p.0, p.3, ms))
        .collect();
    Ok(AutoCost::fitted(
        &samples,
        format!("ms on {}", ctx.adapter_info().name),
    ))
}
