//! The CPU reference renderer: the analytic plane and sphere traced pixel by pixel (rayon), and
//! the displaced-sphere ground truth of `--method exact --silhouettes`.

use crate::output::{outputs, Outputs, RunInfo};
use crate::setup::{light_tracers, light_world, method_of, Prepared};
use crate::{AoArg, Args};
use anyhow::{Context, Result};
use depthrelief::bake::horizon::{self, FrameScene, LodData};
use depthrelief::bake::lod::LodParams;
use depthrelief::bake::{
    curved,
    methods::{Method, Trace, Tracer},
    metrics,
    record::RayRecord,
    scene::{self, PixelRay, SceneKind, SceneParams},
    shade,
    shadow::light_slope,
    HeightField,
};
use image::{Rgb, RgbImage};
use rayon::prelude::*;
use std::time::Instant;

pub(crate) fn render_cpu(
    args: &Args,
    kind: SceneKind,
    view: (f32, f32),
    prep: &Prepared,
) -> Result<Outputs> {
    if args.silhouettes {
        return render_truth(args, view, prep);
    }
    let field = &prep.field;
    let method = method_of(args, args.method);
    let params = SceneParams::new(kind, args.size.width, args.size.height)
        .with_view(view.0, view.1)
        .with_depth_scale(args.depth_scale);
    let rays = scene::pixel_rays(&params).context("scene")?;
    let tracer =
        Tracer::with_precomputed(field, args.depth_scale, method, prep.precomputed(&method))?;
    if let Some(lod) = prep.lod() {
        return render_cpu_lod(args, kind, view, prep, &params, &tracer, lod);
    }

    // Trace: the timed part.
    let t = Instant::now();
    let traces: Vec<Option<Trace>> = rays
        .par_iter()
        .map(|p| p.as_ref().map(|p| tracer.trace(&p.ray)))
        .collect();
    let wall_ms = t.elapsed().as_secs_f64() * 1e3;

    // Shadows and AO at the hits (not timed: the exact references are slow).
    let light = light_world(args);
    let (shadow, ao) = light_tracers(args, prep)?;
    if args.ao == AoArg::Exact {
        eprintln!("note: --ao exact traces 256 exact rays per pixel; this takes a while");
    }
    let lights: Vec<Option<PixelLight>> = rays
        .par_iter()
        .zip(traces.par_iter())
        .enumerate()
        .map(|(i, (p, tr))| {
            let (p, tr) = (p.as_ref()?, tr.as_ref()?);
            let ls = light_slope(p.to_tangent(light), args.depth_scale);
            let s = shadow.as_ref().map(|t| t.test(&p.ray, tr.hit_d, ls));
            let a = ao
                .as_ref()
                .map(|t| t.eval(p.ray.uv_at(tr.hit_d), tr.hit_d, i as u64));
            Some(PixelLight {
                slope: ls,
                shadow: s,
                ao: a,
            })
        })
        .collect();

    // Ray record.
    let (w, h) = (args.size.width, args.size.height);
    let mut record = RayRecord::new(w, h);
    for (i, (p, tr)) in rays.iter().zip(&traces).enumerate() {
        if let (Some(p), Some(tr)) = (p, tr) {
            record.set(i, &p.ray, tr.hit_d, tr.height_fetches, tr.depthmap_fetches);
        }
    }
    add_light_channels(&mut record, &lights, shadow.is_some(), ao.is_some());

    // Shaded image.
    let ambient = if ao.is_some() {
        shade::AO_AMBIENT
    } else {
        shade::AMBIENT
    };
    let colours: Vec<[u8; 3]> = rays
        .par_iter()
        .zip(traces.par_iter())
        .zip(lights.par_iter())
        .map(|((p, tr), l)| match (p, tr, l) {
            (Some(p), Some(tr), Some(l)) => {
                let lit = l.shadow.map_or(1.0, |s| if s.lit { 1.0 } else { 0.0 });
                let a = l.ao.map_or(1.0, |a| a.ao);
                shade_pixel(field, args.depth_scale, light, p, tr, lit, a, ambient)
            }
            _ => shade::BACKGROUND_SRGB,
        })
        .collect();
    let color = RgbImage::from_fn(w, h, |x, y| Rgb(colours[(y * w + x) as usize]));
    let info = RunInfo {
        renderer: "cpu",
        scene: kind.name().to_owned(),
        view,
        pixels: params.pixels(),
        wall_ms,
        gpu: None,
    };
    outputs(args, prep, &method, record, color, info)
}

/// `--lod` on the CPU: each pixel footprint-aware ([`horizon::lod_pixel`]), unshadowed.
fn render_cpu_lod(
    args: &Args,
    kind: SceneKind,
    view: (f32, f32),
    prep: &Prepared,
    params: &SceneParams,
    tracer: &Tracer<'_>,
    (lod, data): (&LodParams, LodData<'_>),
) -> Result<Outputs> {
    let field = &prep.field;
    let scene = FrameScene {
        params: *params,
        field,
        light_world: light_world(args),
    };
    let t = Instant::now();
    let frame = horizon::render_frame(&scene, tracer, Some((lod, &data)))?;
    let wall_ms = t.elapsed().as_secs_f64() * 1e3;
    let (w, h) = (args.size.width, args.size.height);
    let color = RgbImage::from_fn(w, h, |x, y| {
        let c = frame.colour[(y * w + x) as usize];
        Rgb(c.map(shade::linear_to_srgb8))
    });
    let info = RunInfo {
        renderer: "cpu",
        scene: kind.name().to_owned(),
        view,
        pixels: params.pixels(),
        wall_ms,
        gpu: None,
    };
    outputs(args, prep, &tracer.method(), frame.record, color, info)
}

/// What the light does at one relief pixel on the CPU.
pub(crate) struct PixelLight {
    pub(crate) slope: Option<glam::Vec2>,
    pub(crate) shadow: Option<depthrelief::bake::shadow::ShadowTrace>,
    pub(crate) ao: Option<depthrelief::bake::ao::AoTrace>,
}

/// The optional channels of the record from the CPU's light at each pixel.
pub(crate) fn add_light_channels(
    record: &mut RayRecord,
    lights: &[Option<PixelLight>],
    shadows: bool,
    ao: bool,
) {
    let n = record.pixels();
    if shadows {
        let (mut su, mut sv, mut lit, mut f) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for (i, l) in lights.iter().enumerate() {
            if let Some(l) = l {
                let s = l.slope.unwrap_or(glam::Vec2::NAN);
                su[i] = s.x;
                sv[i] = s.y;
                let t = l.shadow.unwrap_or_default();
                lit[i] = if t.lit { 1.0 } else { 0.0 };
                f[i] = t.fetches() as f32;
            }
        }
        record.set_optional("light_slope_u", su);
        record.set_optional("light_slope_v", sv);
        record.set_optional("lit", lit);
        record.set_optional("shadow_fetches", f);
    }
    if ao {
        let (mut a, mut f) = (vec![0.0; n], vec![0.0; n]);
        for (i, l) in lights.iter().enumerate() {
            if let Some(t) = l.as_ref().and_then(|l| l.ao) {
                a[i] = t.ao;
                f[i] = t.fetches() as f32;
            }
        }
        record.set_optional("ao", a);
        record.set_optional("ao_fetches", f);
    }
}

/// `--method exact --silhouettes`: the displaced-sphere ground truth itself
/// (`depthrelief_bake::curved::displaced_sphere_frame`), on the CPU. Its record holds each
/// covered pixel's flat ray with `hit_d` the truth's relief depth and no fetches (a dense
/// march); it is shaded at the truth's uv.
pub(crate) fn render_truth(args: &Args, view: (f32, f32), prep: &Prepared) -> Result<Outputs> {
    let field = &prep.field;
    let (w, h) = (args.size.width, args.size.height);
    let params = SceneParams::new(SceneKind::Sphere, w, h)
        .with_view(view.0, view.1)
        .with_depth_scale(args.depth_scale);
    let rays = scene::pixel_rays(&params).context("scene")?;
    let t = Instant::now();
    let truth = curved::displaced_sphere_frame(&params, field).context("ground truth")?;
    let wall_ms = t.elapsed().as_secs_f64() * 1e3;
    let light = light_world(args);
    let mut record = RayRecord::new(w, h);
    let mut colours = vec![shade::BACKGROUND_SRGB; rays.len()];
    for (i, (p, hit)) in rays.iter().zip(&truth).enumerate() {
        if let (Some(p), Some(hit)) = (p, hit) {
            let d = hit.d as f32;
            record.set(i, &p.ray, d, 0, 0);
            let uv = glam::Vec2::new(hit.uv.x as f32, hit.uv.y as f32);
            let n = shade::tangent_normal(field, uv, args.depth_scale);
            colours[i] =
                shade::shade(shade::albedo(d), n, p.to_tangent(light)).map(shade::linear_to_srgb8);
        }
    }
    let color = RgbImage::from_fn(w, h, |x, y| Rgb(colours[(y * w + x) as usize]));
    let info = RunInfo {
        renderer: "cpu",
        scene: SceneKind::Sphere.name().to_owned(),
        view,
        pixels: params.pixels(),
        wall_ms,
        gpu: None,
    };
    outputs(args, prep, &Method::Exact, record, color, info)
}

/// The silhouette figures of a curved sphere render and its errors against the displaced
/// sphere.
pub(crate) struct CurvedFigures {
    pub(crate) silhouette: curved::SilhouetteStats,
    pub(crate) errors: metrics::ErrorStats,
}

/// The displaced-sphere ground truth of the run's view at `width × height`
/// (`depthrelief_bake::curved`).
pub(crate) fn curved_truth(
    args: &Args,
    view: (f32, f32),
    field: &HeightField,
    width: u32,
    height: u32,
) -> Result<Vec<Option<curved::CurvedHit>>> {
    let params = SceneParams::new(SceneKind::Sphere, width, height)
        .with_view(view.0, view.1)
        .with_depth_scale(args.depth_scale);
    curved::displaced_sphere_frame(&params, field).context("ground truth")
}

/// Compares the record with the displaced-sphere ground truth `truth` ([`curved_truth`]):
/// coverage near the outline, and on the pixels both cover the hit's texel distance and depth
/// (the record's `hit_d` is the curved ray's parameter; its depth follows from the sphere's
/// curvature, as the GPU computed it).
pub(crate) fn curved_figures(
    args: &Args,
    field: &HeightField,
    truth: &[Option<curved::CurvedHit>],
    record: &RayRecord,
    mask: &[bool],
    method: &Method,
) -> CurvedFigures {
    let truth_mask: Vec<bool> = truth.iter().map(Option::is_some).collect();
    let silhouette = curved::silhouette_stats(
        mask,
        &truth_mask,
        record.width,
        record.height,
        curved::SILHOUETTE_BAND_PIXELS,
    );
    if *method == Method::Exact {
        // The ground truth itself (render_truth): no error by definition.
        let n = mask.iter().filter(|&&m| m).count();
        return CurvedFigures {
            silhouette,
            errors: metrics::ErrorStats {
                relief_pixels: n,
                ..metrics::ErrorStats::default()
            },
        };
    }
    let k = std::f32::consts::FRAC_PI_4;
    let (fw, fh) = (f64::from(field.width()), f64::from(field.height()));
    let mut texels = Vec::new();
    let mut wrong = 0usize;
    let mut over = 0usize;
    for (i, t) in truth.iter().enumerate() {
        let Some(t) = t else { continue };
        if !mask[i] {
            continue;
        }
        let ray = record.ray(i);
        let s = record.hit_d[i];
        let c = curved::shell_curvature([k, k], ray.slope, args.depth_scale);
        let d = curved::ShellRay { ray, curvature: c }.depth_at(s);
        let uv = ray.uv_at(s);
        let wrap = |a: f64| {
            let x = a.rem_euclid(1.0);
            x.min(1.0 - x)
        };
        let du = wrap(f64::from(uv.x) - t.uv.x) * fw;
        let dv = wrap(f64::from(uv.y) - t.uv.y) * fh;
        let e = du.hypot(dv);
        if e > metrics::WRONG_SURFACE_TEXELS
            || (f64::from(d) - t.d).abs() > metrics::WRONG_SURFACE_DEPTH
        {
            wrong += 1;
        }
        if e > 1.0 {
            over += 1;
        }
        texels.push(e);
    }
    texels.sort_by(f64::total_cmp);
    let n = texels.len();
    let errors = if n == 0 {
        metrics::ErrorStats::default()
    } else {
        metrics::ErrorStats {
            relief_pixels: n,
            mean_err_texels: texels.iter().sum::<f64>() / n as f64,
            p99_err_texels: texels[((n as f64 * 0.99) as usize).min(n - 1)],
            max_err_texels: texels[n - 1],
            wrong_surface_share: wrong as f64 / n as f64,
            over_one_texel_share: over as f64 / n as f64,
        }
    };
    CurvedFigures { silhouette, errors }
}

/// The shaded colour of a relief pixel: normal and albedo at the hit, the light in the
/// pixel's tangent space, the shadow verdict `lit` and the accessibility `ao`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn shade_pixel(
    field: &HeightField,
    depth_scale: f32,
    light_world: glam::Vec3,
    p: &PixelRay,
    tr: &Trace,
    lit: f32,
    ao: f32,
    ambient: f32,
) -> [u8; 3] {
    let uv = p.ray.uv_at(tr.hit_d);
    let n = shade::tangent_normal(field, uv, depth_scale);
    let l = p.to_tangent(light_world);
    shade::shade_with(shade::albedo(tr.hit_d), n, l, lit, ao, ambient).map(shade::linear_to_srgb8)
}
