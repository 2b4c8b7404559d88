//! GPU timing of the sweep's points: one scene and view at a time, every point drawn in turn,
//! round after round (alternated, so a slow spell of the machine hits every point alike), the
//! median of each point's rounds.

use anyhow::{Context, Result};
use depthrelief::bake::methods::Method;
use depthrelief::bake::scene::{Camera, SceneKind, SceneParams};
use depthrelief::bake::{shade, DepthMapSet, HeightField};
use depthrelief::render::{
    set_camera, AoTexture, ConeTexture, DepthMapTexture, GpuContext, HeadlessTarget, HeightTexture,
    MaterialTextures, Mesh, MeshBuffers, PyramidTexture, ReliefMaterial, ReliefRenderer,
    ReliefUniforms,
};

use crate::sweep::PointSpec;
use crate::SceneBaked;

/// Half extent of the plane mesh in uv units (as `render` draws it).
const PLANE_HALF_EXTENT: f32 = 400.0;

/// One scene's GPU resources: the height texture, one material per depth-map set and one per
/// cone map (a material binds one cone texture, so each cone map needs its own), each with the
/// scene's min pyramid and safe starts bound too (placeholders where no point reads them).
pub struct GpuScene<'a> {
    ctx: &'a GpuContext,
    renderer: ReliefRenderer,
    /// Index 0: no depth maps and no cone map (the methods that read neither); index `1 + i`:
    /// depth-map set `i`; index `1 + sets + k`: cone map `k` ([`GpuScene::material_of`]).
    materials: Vec<ReliefMaterial>,
    mesh: MeshBuffers,
    kind: SceneKind,
    base: ReliefUniforms,
}

impl<'a> GpuScene<'a> {
    /// Uploads `field` and every piece of `baked`.
    pub fn new(
        ctx: &'a GpuContext,
        kind: SceneKind,
        field: &HeightField,
        baked: &SceneBaked,
        depth_scale: f32,
    ) -> Result<Self> {
        let renderer = ReliefRenderer::new(&ctx.device)?;
        let height = HeightTexture::new(&ctx.device, &ctx.queue, field)?;
        let ao = AoTexture::dummy(&ctx.device)?;
        let pyramid = match &baked.data.pyramid {
            Some(p) => PyramidTexture::new(&ctx.device, &ctx.queue, p)
                .context("uploading the min pyramid")?,
            None => PyramidTexture::dummy(&ctx.device)?,
        };
        let no_maps = DepthMapTexture::dummy(&ctx.device, &ctx.queue)?;
        let starts = match &baked.data.starts {
            Some(s) => DepthMapTexture::new(&ctx.device, &ctx.queue, &s.maps)
                .context("uploading the safe starts")?,
            None => no_maps.clone(),
        };
        let no_cones = ConeTexture::dummy(&ctx.device)?;
        let mut maps = vec![no_maps.clone()];
        for (_, set, _, _) in &baked.sets {
            maps.push(
                DepthMapTexture::new(&ctx.device, &ctx.queue, set)
                    .context("uploading depth maps")?,
            );
        }
        let mut cones = Vec::new();
        for (_, map, _) in &baked.cones {
            cones.push(
                ConeTexture::new(&ctx.device, &ctx.queue, map, field)
                    .context("uploading a cone map")?,
            );
        }
        // The depth-map materials without cones, then the cone materials without depth maps.
        let textures = maps
            .iter()
            .map(|m| (m, &no_cones))
            .chain(cones.iter().map(|c| (&no_maps, c)));
        let materials = textures
            .map(|(maps, cones)| {
                renderer.bind_textures(
                    &ctx.device,
                    MaterialTextures {
                        height: &height,
                        maps,
                        ao: &ao,
                        pyramid: &pyramid,
                        cones,
                        safe_starts: &starts,
                    },
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mesh = Mesh::for_scene(kind);
        let mesh = MeshBuffers::new(&ctx.device, &mesh.vertices, &mesh.indices)?;
        let mut base = ReliefUniforms::with_depth_scale(depth_scale);
        let l = shade::default_light();
        base.light_dir = [l.x, l.y, l.z, 0.0];
        base.set_addressing(field.addressing());
        // The starts' grid; a point with depth maps sets its own on top (`time_points`).
        if let Some(starts) = &baked.data.starts {
            base.set_safe_starts(starts);
        }
        Ok(Self {
            ctx,
            renderer,
            materials,
            mesh,
            kind,
            base,
        })
    }

    /// The index of the material that draws `p` (with its depth maps or its cone map).
    pub fn material_of(baked: &SceneBaked, p: &PointSpec) -> usize {
        match (baked.set_of(p), baked.cone_of(p)) {
            (Some(i), _) => 1 + i,
            (None, Some(k)) => 1 + baked.sets.len() + k,
            (None, None) => 0,
        }
    }

    /// Median GPU milliseconds of each point (`(method, material index, depth maps)`, the index
    /// from [`GpuScene::material_of`]) at one view: a warm-up frame each, then `frames` rounds
    /// over all points. `tick` is called after every frame.
    pub fn time_points(
        &mut self,
        size: (u32, u32),
        view: (f32, f32),
        depth_scale: f32,
        points: &[(Method, usize, Option<&DepthMapSet>)],
        frames: u32,
        tick: &dyn Fn(),
    ) -> Result<Vec<f64>> {
        let params = SceneParams::new(self.kind, size.0, size.1)
            .with_view(view.0, view.1)
            .with_depth_scale(depth_scale);
        params.validate().context("scene")?;
        let camera = Camera::new(&params);
        let target = HeadlessTarget::new(self.ctx, size.0, size.1)?;
        let uniforms: Vec<ReliefUniforms> = points
            .iter()
            .map(|(m, _, set)| {
                let mut u = self.base;
                set_camera(&mut u, &camera, 0.01, 4.0 * PLANE_HALF_EXTENT);
                u.set_method(m);
                if let Some(s) = set {
                    u.set_depth_maps(s);
                }
                u
            })
            .collect();
        depthrelief_tools::timing::alternated_medians(points.len(), frames, |i| {
            let (m, material, _) = &points[i];
            let t = target.render_timed(
                self.ctx,
                &mut self.renderer,
                &self.materials[*material],
                &self.mesh,
                m,
                &uniforms[i],
            )?;
            tick();
            Ok(t.ms)
        })
    }
}
