//! Headless rendering: offscreen targets for colour and the ray record, one-frame renders (timed
//! or not), read-back to the CPU, and the camera of the CPU's analytic scenes as a
//! view-projection matrix.

use crate::context::{map_read, with_error_scopes, GpuContext, GpuError};
use crate::pipeline::{MeshBuffers, ReliefMaterial, ReliefPipelineKey, ReliefRenderer};
use crate::timing::{FrameTiming, PassTimer, TimingSource};
use crate::upload::check_size;
use depthrelief_bake::methods::{Method, StartFilter};
use depthrelief_bake::record::RayRecord;
use depthrelief_bake::scene::Camera;
use depthrelief_shaders::ReliefUniforms;
use std::time::Instant;

/// The view-projection matrix of a CPU scene camera: right-handed `look_to` from
/// `camera.position` along `camera.forward` with `camera.up`, perspective with the camera's
/// vertical field of view (`2 atan(tan_half_fov)`) and aspect, wgpu depth `0..1` between
/// `near` and `far` (`0 < near < far`).
///
/// Pixel `(i, j)` of a `camera.width × camera.height` target (row 0 at the top) then sees
/// exactly the direction [`Camera::pixel_dir`]`(i, j)`.
#[must_use]
pub fn view_proj_for(camera: &Camera, near: f32, far: f32) -> glam::Mat4 {
    let fov_y = 2.0 * camera.tan_half_fov.atan();
    let proj = glam::DMat4::perspective_rh(fov_y, camera.aspect, f64::from(near), f64::from(far));
    let view = glam::DMat4::look_to_rh(camera.position, camera.forward, camera.up);
    (proj * view).as_mat4()
}

/// The uniforms' camera fields for a CPU scene camera: `view_proj` ([`view_proj_for`]) and
/// `camera_pos`.
pub fn set_camera(uniforms: &mut ReliefUniforms, camera: &Camera, near: f32, far: f32) {
    uniforms.view_proj = view_proj_for(camera, near, far).to_cols_array_2d();
    let p = camera.position.as_vec3();
    uniforms.camera_pos = [p.x, p.y, p.z, 1.0];
}

/// The sRGB background of the CPU renders ([`depthrelief_bake::shade::BACKGROUND_SRGB`]) as a
/// linear clear colour.
#[must_use]
pub fn background_color() -> wgpu::Color {
    let lin = |c: u8| {
        let c = f64::from(c) / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    let [r, g, b] = depthrelief_bake::shade::BACKGROUND_SRGB;
    wgpu::Color {
        r: lin(r),
        g: lin(g),
        b: lin(b),
        a: 1.0,
    }
}

/// One offscreen texture with its view.
#[derive(Debug, Clone)]
struct Target {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
}

/// The offscreen targets of a headless render: colour (`Rgba8UnormSrgb`), fetch counts
/// (`R32Uint`), ray (`Rgba32Float`), hit depth (`R32Float`) and a `Depth32Float` depth buffer;
/// and those of the light-record pass ([`crate::pipeline::LIGHT_FORMATS`], drawn by
/// [`HeadlessTarget::render_light_record`]).
#[derive(Debug, Clone)]
pub struct HeadlessTarget {
    width: u32,
    height: u32,
    color: Target,
    counts: Target,
    ray: Target,
    hit_d: Target,
    depth: Target,
    light: Target,
    light_counts: Target,
    /// `(shadows on, ao on)` of the last light-record pass since the last colour render.
    light_drawn: std::sync::Arc<std::sync::Mutex<Option<(bool, bool)>>>,
    /// What the colour target is cleared to (linear; default [`background_color`]).
    pub clear_color: wgpu::Color,
    /// Whether the pipelines write the relief hit's depth (`frag_depth`, the `_depth` entry
    /// points) instead of the polygon's. Off by default: it matters only where relief meets
    /// other geometry, and it turns off early depth tests.
    pub frag_depth: bool,
    /// Whether relief draws curved silhouettes ([`ReliefPipelineKey::silhouettes`]): the
    /// mesh's per-vertex curvature bends the ray and pixels whose ray leaves the relief's
    /// shell are not drawn. Off by default.
    pub silhouettes: bool,
    /// Whether relief is traced footprint-aware ([`ReliefPipelineKey::lod`]); the material's
    /// group 1 must hold its textures ([`ReliefRenderer::bind_lod`]). Off by default.
    pub lod: bool,
}

/// Bytes per row of a `width`-texel copy of `bytes_per_texel` texels, padded to
/// [`wgpu::COPY_BYTES_PER_ROW_ALIGNMENT`].
#[must_use]
pub fn padded_bytes_per_row(width: u32, bytes_per_texel: u32) -> u32 {
    let unpadded = width * bytes_per_texel;
    let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    unpadded.div_ceil(align) * align
}

impl HeadlessTarget {
    /// The colour format.
    pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
    /// The depth format.
    pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
    /// `hit_d` where the relief does not cover the pixel.
    pub const NO_HIT: f32 = -1.0;

    /// Targets of `width × height` pixels.
    ///
    /// # Errors
    /// [`GpuError::BadSize`] for a side of 0 or above the device's `max_texture_dimension_2d`;
    /// [`GpuError::Wgpu`] when wgpu refuses a texture.
    pub fn new(ctx: &GpuContext, width: u32, height: u32) -> Result<Self, GpuError> {
        let device = &ctx.device;
        check_size(width, height, device.limits().max_texture_dimension_2d)?;
        let make = |label: &str, format: wgpu::TextureFormat| {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width,
                    height,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            });
            let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
            Target { texture, view }
        };
        let [counts, ray, hit_d] = crate::pipeline::AOV_FORMATS;
        let [light, light_counts] = crate::pipeline::LIGHT_FORMATS;
        with_error_scopes(device, || Self {
            width,
            height,
            color: make("depthrelief color", Self::COLOR_FORMAT),
            counts: make("depthrelief counts", counts),
            ray: make("depthrelief ray", ray),
            hit_d: make("depthrelief hit_d", hit_d),
            depth: make("depthrelief depth", Self::DEPTH_FORMAT),
            light: make("depthrelief light", light),
            light_counts: make("depthrelief light counts", light_counts),
            light_drawn: std::sync::Arc::new(std::sync::Mutex::new(None)),
            clear_color: background_color(),
            frag_depth: false,
            silhouettes: false,
            lod: false,
        })
    }

    /// Width, pixels.
    #[must_use]
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height, pixels.
    #[must_use]
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The colour texture (e.g. to copy elsewhere).
    #[must_use]
    pub fn color_texture(&self) -> &wgpu::Texture {
        &self.color.texture
    }

    /// Renders one frame of `mesh` with `method` into the targets (all cleared first), and
    /// waits for nothing: follow with [`HeadlessTarget::read_back`].
    ///
    /// `uniforms` are written to `material` with the parameters of `method` applied
    /// ([`ReliefUniforms::set_method`]); the pipeline is [`ReliefPipelineKey::headless`].
    ///
    /// # Errors
    /// [`GpuError::Wgpu`] when wgpu refuses the pipeline or the commands.
    pub fn render(
        &self,
        ctx: &GpuContext,
        renderer: &mut ReliefRenderer,
        material: &ReliefMaterial,
        mesh: &MeshBuffers,
        method: &Method,
        uniforms: &ReliefUniforms,
    ) -> Result<(), GpuError> {
        self.set_light_drawn(None);
        self.submit(ctx, renderer, material, mesh, method, uniforms, None)
            .map(|_| ())
    }

    fn set_light_drawn(&self, v: Option<(bool, bool)>) {
        if let Ok(mut g) = self.light_drawn.lock() {
            *g = v;
        }
    }

    fn light_drawn(&self) -> Option<(bool, bool)> {
        self.light_drawn.lock().ok().and_then(|g| *g)
    }

    /// Draws the light-record pass of the same frame (after [`HeadlessTarget::render`] with the
    /// same arguments): the shadow verdict, light slope, accessibility and their fetches of
    /// every pixel, into the light targets, for [`HeadlessTarget::read_back`] to return in
    /// [`HeadlessFrame::light`] and [`HeadlessFrame::light_counts`] and
    /// [`HeadlessFrame::to_ray_record`] to write as the optional channels. The pass redraws the
    /// mesh with its own depth buffer cleared (the same fragments win as in the colour pass).
    /// Which channels the record gets follows `uniforms`' shadow and AO modes.
    ///
    /// # Errors
    /// [`GpuError::Wgpu`] when wgpu refuses the pipeline or the commands.
    pub fn render_light_record(
        &self,
        ctx: &GpuContext,
        renderer: &mut ReliefRenderer,
        material: &ReliefMaterial,
        mesh: &MeshBuffers,
        method: &Method,
        uniforms: &ReliefUniforms,
    ) -> Result<(), GpuError> {
        let device = &ctx.device;
        let pipeline = renderer.light_pipeline(
            device,
            method.id(),
            self.frag_depth,
            Some(Self::DEPTH_FORMAT),
            self.silhouettes,
        )?;
        let mut u = *uniforms;
        u.set_method(method);
        with_error_scopes(device, || {
            material.set_uniforms(&ctx.queue, &u);
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("depthrelief light record"),
            });
            {
                let clear = |view| {
                    Some(wgpu::RenderPassColorAttachment {
                        view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                            store: wgpu::StoreOp::Store,
                        },
                    })
                };
                let attachments = [clear(&self.light.view), clear(&self.light_counts.view)];
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("depthrelief light record"),
                    color_attachments: &attachments,
                    depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                        view: &self.depth.view,
                        depth_ops: Some(wgpu::Operations {
                            load: wgpu::LoadOp::Clear(1.0),
                            store: wgpu::StoreOp::Store,
                        }),
                        stencil_ops: None,
                    }),
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                renderer.draw(&mut pass, &pipeline, material, mesh);
            }
            ctx.queue.submit([encoder.finish()]);
        })?;
        self.set_light_drawn(Some((u.shadow_mode != 0, u.ao_mode != 0)));
        Ok(())
    }

    /// As [`HeadlessTarget::render`], then waits for the device and returns the frame's time:
    /// the render pass on the GPU from timestamp queries when the device has
    /// [`wgpu::Features::TIMESTAMP_QUERY`], else the wall-clock time from submit to idle.
    ///
    /// # Errors
    /// [`GpuError::Wgpu`] as for `render`; [`GpuError::ReadBack`] when waiting or reading the
    /// timestamps fails.
    pub fn render_timed(
        &self,
        ctx: &GpuContext,
        renderer: &mut ReliefRenderer,
        material: &ReliefMaterial,
        mesh: &MeshBuffers,
        method: &Method,
        uniforms: &ReliefUniforms,
    ) -> Result<FrameTiming, GpuError> {
        self.set_light_drawn(None);
        let timer = PassTimer::new(&ctx.device, &ctx.queue)?;
        let start = self.submit(
            ctx,
            renderer,
            material,
            mesh,
            method,
            uniforms,
            timer.as_ref(),
        )?;
        ctx.wait_idle()?;
        let wall_ms = start.elapsed().as_secs_f64() * 1.0e3;
        match timer {
            Some(timer) => Ok(FrameTiming {
                ms: timer.read_ms(&ctx.device)?,
                source: TimingSource::Timestamp,
                wall_ms,
            }),
            None => Ok(FrameTiming {
                ms: wall_ms,
                source: TimingSource::Wall,
                wall_ms,
            }),
        }
    }

    /// Records and submits the frame; returns the instant just before the submit.
    #[allow(clippy::too_many_arguments)]
    fn submit(
        &self,
        ctx: &GpuContext,
        renderer: &mut ReliefRenderer,
        material: &ReliefMaterial,
        mesh: &MeshBuffers,
        method: &Method,
        uniforms: &ReliefUniforms,
        timer: Option<&PassTimer>,
    ) -> Result<Instant, GpuError> {
        let device = &ctx.device;
        let pipeline = renderer.pipeline(
            device,
            ReliefPipelineKey {
                write_depth: self.frag_depth,
                lighting: uniforms.needs_lighting(),
                bracket_start: matches!(
                    method,
                    Method::DepthMap(p) if p.start_filter == StartFilter::Bracket
                ),
                silhouettes: self.silhouettes,
                lod: self.lod,
                ..ReliefPipelineKey::headless(method.id())
            },
        )?;
        let mut u = *uniforms;
        u.set_method(method);
        with_error_scopes(device, || {
            material.set_uniforms(&ctx.queue, &u);
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("depthrelief headless"),
            });
            {
                let clear = |view, value| {
                    Some(wgpu::RenderPassColorAttachment {
                        view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(value),
                            store: wgpu::StoreOp::Store,
                        },
                    })
                };
                let zero = wgpu::Color::TRANSPARENT;
                let no_hit = wgpu::Color {
                    r: f64::from(Self::NO_HIT),
                    g: 0.0,
                    b: 0.0,
                    a: 0.0,
                };
                let attachments = [
                    clear(&self.color.view, self.clear_color),
                    clear(&self.counts.view, zero),
                    clear(&self.ray.view, zero),
                    clear(&self.hit_d.view, no_hit),
                ];
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("depthrelief headless"),
                    color_attachments: &attachments,
                    depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                        view: &self.depth.view,
                        depth_ops: Some(wgpu::Operations {
                            load: wgpu::LoadOp::Clear(1.0),
                            store: wgpu::StoreOp::Store,
                        }),
                        stencil_ops: None,
                    }),
                    timestamp_writes: timer.map(PassTimer::timestamp_writes),
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                renderer.draw(&mut pass, &pipeline, material, mesh);
            }
            if let Some(timer) = timer {
                timer.resolve(&mut encoder);
            }
            let start = Instant::now();
            ctx.queue.submit([encoder.finish()]);
            start
        })
    }

    /// Copies every target to the CPU (rows padded to 256 bytes on the GPU, unpadded here) and
    /// waits for the device.
    ///
    /// # Errors
    /// [`GpuError::Wgpu`] when wgpu refuses the copies; [`GpuError::ReadBack`] when mapping
    /// fails.
    pub fn read_back(&self, ctx: &GpuContext) -> Result<HeadlessFrame, GpuError> {
        let device = &ctx.device;
        let (w, h) = (self.width, self.height);
        let light_drawn = self.light_drawn();
        let mut targets: Vec<(&Target, u32)> = vec![
            (&self.color, 4),
            (&self.counts, 4),
            (&self.ray, 16),
            (&self.hit_d, 4),
        ];
        if light_drawn.is_some() {
            targets.push((&self.light, 16));
            targets.push((&self.light_counts, 4));
        }
        let buffers = with_error_scopes(device, || {
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("depthrelief read-back"),
            });
            let buffers: Vec<wgpu::Buffer> = targets
                .iter()
                .map(|&(target, bpp)| {
                    let row = padded_bytes_per_row(w, bpp);
                    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
                        label: Some("depthrelief read-back"),
                        size: u64::from(row) * u64::from(h),
                        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                        mapped_at_creation: false,
                    });
                    encoder.copy_texture_to_buffer(
                        target.texture.as_image_copy(),
                        wgpu::TexelCopyBufferInfo {
                            buffer: &buffer,
                            layout: wgpu::TexelCopyBufferLayout {
                                offset: 0,
                                bytes_per_row: Some(row),
                                rows_per_image: Some(h),
                            },
                        },
                        wgpu::Extent3d {
                            width: w,
                            height: h,
                            depth_or_array_layers: 1,
                        },
                    );
                    buffer
                })
                .collect();
            ctx.queue.submit([encoder.finish()]);
            buffers
        })?;
        let refs: Vec<&wgpu::Buffer> = buffers.iter().collect();
        let bytes = map_read(device, &refs)?;
        let unpad = |data: &[u8], bpp: u32| -> Vec<u8> {
            let row = padded_bytes_per_row(w, bpp) as usize;
            let used = (w * bpp) as usize;
            data.chunks_exact(row)
                .take(h as usize)
                .flat_map(|r| &r[..used])
                .copied()
                .collect()
        };
        if bytes.len() != targets.len() {
            return Err(GpuError::ReadBack("missing read-back buffer".into()));
        }
        let mut bytes = bytes.into_iter();
        let mut next = || bytes.next().unwrap_or_default();
        let (color_bytes, count_bytes, ray_bytes, hit_bytes) = (next(), next(), next(), next());
        let (light, light_counts): (Vec<[f32; 4]>, Vec<u32>) = if light_drawn.is_some() {
            let (l, c) = (next(), next());
            (
                bytemuck::pod_collect_to_vec(&unpad(&l, 16)),
                bytemuck::pod_collect_to_vec(&unpad(&c, 4)),
            )
        } else {
            (Vec::new(), Vec::new())
        };
        let color_srgb = unpad(&color_bytes, 4);
        let counts: Vec<u32> = bytemuck::pod_collect_to_vec(&unpad(&count_bytes, 4));
        let ray: Vec<[f32; 4]> = bytemuck::pod_collect_to_vec(&unpad(&ray_bytes, 16));
        let hit_d: Vec<f32> = bytemuck::pod_collect_to_vec(&unpad(&hit_bytes, 4));
        let n = w as usize * h as usize;
        if color_srgb.len() != 4 * n
            || counts.len() != n
            || ray.len() != n
            || hit_d.len() != n
            || (light_drawn.is_some() && (light.len() != n || light_counts.len() != n))
        {
            return Err(GpuError::ReadBack("short read-back buffer".into()));
        }
        let (shadows_on, ao_on) = light_drawn.unwrap_or((false, false));
        Ok(HeadlessFrame {
            width: w,
            height: h,
            color_srgb,
            counts,
            ray,
            hit_d,
            light,
            light_counts,
            shadows_on,
            ao_on,
        })
    }
}

/// One frame read back: per pixel, row-major, row 0 at the top.
#[derive(Clone, Debug, PartialEq)]
pub struct HeadlessFrame {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// RGBA8, sRGB-encoded, 4 bytes per pixel.
    pub color_srgb: Vec<u8>,
    /// `height_fetches | depthmap_fetches << 16` (each saturated at 65535).
    pub counts: Vec<u32>,
    /// `(entry_u, entry_v, slope_u, slope_v)`.
    pub ray: Vec<[f32; 4]>,
    /// The hit depth in `[0, 1]`; [`HeadlessTarget::NO_HIT`] (−1) where no relief covers the
    /// pixel.
    pub hit_d: Vec<f32>,
    /// The light record, empty unless [`HeadlessTarget::render_light_record`] drew it:
    /// `(light_slope_u, light_slope_v, lit code, ao)` per pixel, the lit code 1 (lit), 0
    /// (shadowed) or −1 (light below the horizon, no test; 1 with shadows off), `ao` 1 with AO
    /// off.
    pub light: Vec<[f32; 4]>,
    /// The light record's fetches, `shadow_fetches | ao_fetches << 16` (each saturated at
    /// 65535); empty as `light`.
    pub light_counts: Vec<u32>,
    /// Whether the light record was drawn with shadows on (its `lit` and light slope are
    /// written to the ray record).
    pub shadows_on: bool,
    /// Whether the light record was drawn with AO on (its `ao` is written to the ray record).
    pub ao_on: bool,
}

impl HeadlessFrame {
    /// Whether pixel `i` shows relief.
    #[must_use]
    pub fn is_relief(&self, i: usize) -> bool {
        self.hit_d.get(i).is_some_and(|&d| d >= 0.0)
    }

    /// Height fetches of pixel `i`.
    #[must_use]
    pub fn height_fetches(&self, i: usize) -> u32 {
        self.counts.get(i).map_or(0, |c| c & 0xffff)
    }

    /// Depth-map fetches of pixel `i`.
    #[must_use]
    pub fn depthmap_fetches(&self, i: usize) -> u32 {
        self.counts.get(i).map_or(0, |c| c >> 16)
    }

    /// Whether pixel `i` is lit (`None` without a light record with shadows on, or off the
    /// relief).
    #[must_use]
    pub fn lit(&self, i: usize) -> Option<bool> {
        (self.shadows_on && self.is_relief(i))
            .then(|| self.light.get(i).map(|l| l[2] > 0.5))
            .flatten()
    }

    /// The accessibility of pixel `i` (`None` without a light record with AO on, or off the
    /// relief).
    #[must_use]
    pub fn ao(&self, i: usize) -> Option<f32> {
        (self.ao_on && self.is_relief(i))
            .then(|| self.light.get(i).map(|l| l[3]))
            .flatten()
    }

    /// Shadow-ray fetches of pixel `i` (0 without a light record).
    #[must_use]
    pub fn shadow_fetches(&self, i: usize) -> u32 {
        self.light_counts.get(i).map_or(0, |c| c & 0xffff)
    }

    /// AO fetches of pixel `i` (0 without a light record).
    #[must_use]
    pub fn ao_fetches(&self, i: usize) -> u32 {
        self.light_counts.get(i).map_or(0, |c| c >> 16)
    }

    /// The ray record (`docs/method.md` §6): where no relief covers a pixel (`hit_d < 0`),
    /// `hit_d` is NaN and every other channel 0. With a light record, the optional channels:
    /// with shadows on `light_slope_u`, `light_slope_v` (NaN where the light is below the
    /// horizon), `lit` and `shadow_fetches`; with AO on `ao` and `ao_fetches`.
    #[must_use]
    pub fn to_ray_record(&self) -> RayRecord {
        let mut record = RayRecord::new(self.width, self.height);
        let n = record.pixels().min(self.hit_d.len());
        for i in 0..n {
            if !self.is_relief(i) {
                continue;
            }
            let [eu, ev, su, sv] = self.ray.get(i).copied().unwrap_or_default();
            record.entry_u[i] = eu;
            record.entry_v[i] = ev;
            record.slope_u[i] = su;
            record.slope_v[i] = sv;
            record.hit_d[i] = self.hit_d[i];
            record.height_fetches[i] = self.height_fetches(i);
            record.depthmap_fetches[i] = self.depthmap_fetches(i);
        }
        let have_light = self.light.len() >= n && self.light_counts.len() >= n;
        if have_light && self.shadows_on {
            let px = record.pixels();
            let (mut su, mut sv, mut lit, mut fetches) =
                (vec![0.0; px], vec![0.0; px], vec![0.0; px], vec![0.0; px]);
            for i in (0..n).filter(|&i| self.is_relief(i)) {
                let [u, v, code, _] = self.light[i];
                let below = code < -0.5;
                su[i] = if below { f32::NAN } else { u };
                sv[i] = if below { f32::NAN } else { v };
                lit[i] = if code > 0.5 { 1.0 } else { 0.0 };
                fetches[i] = self.shadow_fetches(i) as f32;
            }
            record.set_optional("light_slope_u", su);
            record.set_optional("light_slope_v", sv);
            record.set_optional("lit", lit);
            record.set_optional("shadow_fetches", fetches);
        }
        if have_light && self.ao_on {
            let px = record.pixels();
            let (mut ao, mut fetches) = (vec![0.0; px], vec![0.0; px]);
            for i in (0..n).filter(|&i| self.is_relief(i)) {
                ao[i] = self.light[i][3];
                fetches[i] = self.ao_fetches(i) as f32;
            }
            record.set_optional("ao", ao);
            record.set_optional("ao_fetches", fetches);
        }
        record
    }
}
