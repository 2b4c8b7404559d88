//! One side of the 3D view on the GPU: a [`HeadlessTarget`] (colour and the ray record) that
//! the relief renderer draws into, a copy of its colour in a texture registered with egui (so
//! egui draws it like any image), and the frame read back for the statistics.

use std::collections::VecDeque;

use super::CountKind;
use anyhow::Result;
use depthrelief::bake::methods::Method;
use depthrelief::render::{
    GpuContext, HeadlessFrame, HeadlessTarget, MeshBuffers, ReliefMaterial, ReliefRenderer,
    ReliefUniforms,
};

/// How many frame times the rolling median is taken over.
pub const TIMES_KEPT: usize = 15;

/// The egui-wgpu renderer, shared with eframe or the test harness.
pub type EguiRenderer = std::sync::Arc<egui::mutex::RwLock<egui_wgpu::Renderer>>;

/// One side of the view.
pub struct SideView {
    target: HeadlessTarget,
    texture: wgpu::Texture,
    /// The texture egui draws.
    pub texture_id: egui::TextureId,
    /// The last frame read back (counts, rays, hits), if any.
    pub frame: Option<HeadlessFrame>,
    /// The method of that frame.
    pub frame_method: Option<Method>,
    /// The last frame times, milliseconds, newest last.
    pub times: VecDeque<f64>,
    /// Where the times come from: `timestamp` (GPU queries) or `wall` (submit to idle).
    pub timing: &'static str,
}

impl SideView {
    /// A side of `width × height` pixels.
    pub fn new(gpu: &GpuContext, egui: &EguiRenderer, width: u32, height: u32) -> Result<Self> {
        let target = HeadlessTarget::new(gpu, width, height)?;
        let texture = display_texture(gpu, width, height)?;
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        let texture_id =
            egui.write()
                .register_native_texture(&gpu.device, &view, wgpu::FilterMode::Linear);
        Ok(Self {
            target,
            texture,
            texture_id,
            frame: None,
            frame_method: None,
            times: VecDeque::new(),
            timing: "wall",
        })
    }

    /// Width and height, pixels.
    pub fn size(&self) -> (u32, u32) {
        (self.target.width(), self.target.height())
    }

    /// Makes the side `width × height` (new targets, same egui texture id); nothing is done
    /// when it already is.
    pub fn resize(
        &mut self,
        gpu: &GpuContext,
        egui: &EguiRenderer,
        width: u32,
        height: u32,
    ) -> Result<()> {
        if self.size() == (width, height) {
            return Ok(());
        }
        let target = HeadlessTarget::new(gpu, width, height)?;
        let texture = display_texture(gpu, width, height)?;
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        egui.write().update_egui_texture_from_wgpu_texture(
            &gpu.device,
            &view,
            wgpu::FilterMode::Linear,
            self.texture_id,
        );
        self.target = target;
        self.texture = texture;
        self.frame = None;
        self.frame_method = None;
        Ok(())
    }

    /// Draws one timed frame of `mesh` with `method` (and, with shadows or AO on, its light
    /// record), with curved silhouettes or not, copies its colour to the egui texture and reads
    /// the frame back.
    #[allow(clippy::too_many_arguments)]
    pub fn render(
        &mut self,
        gpu: &GpuContext,
        renderer: &mut ReliefRenderer,
        material: &ReliefMaterial,
        mesh: &MeshBuffers,
        method: &Method,
        uniforms: &ReliefUniforms,
        silhouettes: bool,
    ) -> Result<()> {
        self.target.silhouettes = silhouettes;
        let timing = self
            .target
            .render_timed(gpu, renderer, material, mesh, method, uniforms)?;
        // The shadow ray's and AO's fetches (and the verdicts) come from the light-record pass
        // of the same frame; it is drawn after the timed pass, so the GPU ms stay the colour
        // pass's.
        if uniforms.shadow_mode != 0 || uniforms.ao_mode != 0 {
            self.target
                .render_light_record(gpu, renderer, material, mesh, method, uniforms)?;
        }
        self.timing = timing.source.name();
        self.times.push_back(timing.ms);
        while self.times.len() > TIMES_KEPT {
            self.times.pop_front();
        }
        let (w, h) = self.size();
        gpu.scoped(|| {
            let mut encoder = gpu
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("viewer copy"),
                });
            encoder.copy_texture_to_texture(
                self.target.color_texture().as_image_copy(),
                self.texture.as_image_copy(),
                wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
            );
            gpu.queue.submit([encoder.finish()]);
        })?;
        self.frame = Some(self.target.read_back(gpu)?);
        self.frame_method = Some(*method);
        Ok(())
    }

    /// Whether the next frames trace footprint-aware (the material drawn must hold group 1,
    /// [`ReliefRenderer::bind_lod`]).
    pub fn set_lod(&mut self, on: bool) {
        self.target.lod = on;
    }

    /// The median of the kept frame times, milliseconds.
    pub fn median_ms(&self) -> Option<f64> {
        if self.times.is_empty() {
            return None;
        }
        let mut v: Vec<f64> = self.times.iter().copied().collect();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        Some(if n % 2 == 1 {
            v[n / 2]
        } else {
            0.5 * (v[n / 2 - 1] + v[n / 2])
        })
    }

    /// Frees the egui texture.
    pub fn free(&self, egui: &EguiRenderer) {
        egui.write().free_texture(&self.texture_id);
    }
}

/// The texture egui samples: the same format as the target's colour, so a plain copy fills it.
fn display_texture(gpu: &GpuContext, width: u32, height: u32) -> Result<wgpu::Texture> {
    Ok(gpu.scoped(|| {
        gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("viewer display"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: HeadlessTarget::COLOR_FORMAT,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        })
    })?)
}

/// Per-side figures of a frame read back.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FrameStats {
    /// Pixels that show relief.
    pub relief_pixels: usize,
    /// Mean height fetches per relief pixel.
    pub mean_height: f64,
    /// Largest height fetches of a pixel.
    pub max_height: u32,
    /// Mean depth-map fetches per relief pixel.
    pub mean_depthmap: f64,
    /// Largest depth-map fetches of a pixel.
    pub max_depthmap: u32,
    /// Mean and largest shadow-ray fetches per relief pixel, where the frame was drawn with
    /// shadows on (from its light record).
    pub shadow: Option<(f64, u32)>,
    /// Mean accessibility (1 − occlusion) over the relief pixels, where the frame was drawn
    /// with AO on (from its light record).
    pub mean_ao: Option<f64>,
}

impl FrameStats {
    /// The figures of `frame`.
    pub fn of(frame: &HeadlessFrame) -> Self {
        let n = frame.hit_d.len();
        let (mut count, mut sum_h, mut sum_d, mut max_h, mut max_d) = (0usize, 0u64, 0u64, 0, 0);
        let (mut sum_s, mut max_s, mut sum_ao) = (0u64, 0u32, 0f64);
        for i in (0..n).filter(|&i| frame.is_relief(i)) {
            let (h, d) = (frame.height_fetches(i), frame.depthmap_fetches(i));
            let s = frame.shadow_fetches(i);
            count += 1;
            sum_h += u64::from(h);
            sum_d += u64::from(d);
            sum_s += u64::from(s);
            max_h = max_h.max(h);
            max_d = max_d.max(d);
            max_s = max_s.max(s);
            sum_ao += f64::from(frame.ao(i).unwrap_or(1.0));
        }
        let mean = |s: f64| {
            if count == 0 {
                0.0
            } else {
                s / count as f64
            }
        };
        Self {
            relief_pixels: count,
            mean_height: mean(sum_h as f64),
            max_height: max_h,
            mean_depthmap: mean(sum_d as f64),
            max_depthmap: max_d,
            shadow: frame.shadows_on.then(|| (mean(sum_s as f64), max_s)),
            mean_ao: frame.ao_on.then(|| mean(sum_ao)),
        }
    }

    /// The largest count of `kind` (0 for shadow fetches of a frame without shadows).
    pub fn max_of(&self, kind: CountKind) -> u32 {
        match kind {
            CountKind::Height => self.max_height,
            CountKind::DepthMap => self.max_depthmap,
            CountKind::Shadow => self.shadow.map_or(0, |(_, m)| m),
        }
    }
}

/// The fetches of `kind` of pixel `i` of `frame`.
pub fn fetches(frame: &HeadlessFrame, kind: CountKind, i: usize) -> u32 {
    match kind {
        CountKind::Height => frame.height_fetches(i),
        CountKind::DepthMap => frame.depthmap_fetches(i),
        CountKind::Shadow => frame.shadow_fetches(i),
    }
}

/// Relief pixels of `frame` per count: `hist[k]` pixels had `k` fetches of `kind`.
pub fn histogram(frame: &HeadlessFrame, kind: CountKind) -> Vec<u64> {
    let mut hist: Vec<u64> = Vec::new();
    for i in (0..frame.hit_d.len()).filter(|&i| frame.is_relief(i)) {
        let k = fetches(frame, kind, i) as usize;
        if hist.len() <= k {
            hist.resize(k + 1, 0);
        }
        hist[k] += 1;
    }
    hist
}
