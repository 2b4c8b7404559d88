//! What an engine programmer writes: a winit window, the engine's own wgpu device and render
//! pass, and one relief material drawn into it with the public API of `depthrelief-render`.
//!
//! `cargo run --release -p depthrelief-render --example window [-- METHOD]`, METHOD any name of
//! the method registry (default `depthmap-exact`). Close the window to quit.

use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, Result};
use depthrelief_render::bake::builtin::Builtin;
use depthrelief_render::bake::methods::{DataSettings, Method, MethodData, MethodId};
use depthrelief_render::glam::{Mat4, Vec3};
use depthrelief_render::{Material, Mesh, MeshBuffers, ReliefRenderer};
use winit::application::ApplicationHandler;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::window::{Window, WindowId};

const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
const DEPTH_SCALE: f32 = 0.08;

/// Everything the window draws with: the engine's device and surface, and the relief.
struct Gpu {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    device: wgpu::Device,
    queue: wgpu::Queue,
    depth: wgpu::TextureView,
    renderer: ReliefRenderer,
    material: Material,
    mesh: MeshBuffers,
    pipeline: wgpu::RenderPipeline,
    start: Instant,
}

impl Gpu {
    fn new(event_loop: &ActiveEventLoop, method: Method) -> Result<Self> {
        let window = Arc::new(event_loop.create_window(
            Window::default_attributes().with_title(format!("depthrelief: {method}")),
        )?);
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle(
            Box::new(event_loop.owned_display_handle()),
        ));
        let surface = instance.create_surface(window.clone())?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            compatible_surface: Some(&surface),
            ..Default::default()
        }))
        .context("no GPU adapter (install mesa-vulkan-drivers for lavapipe)")?;
        // The adapter's limits: the default bake's 512 directions exceed WebGPU's 256 layers.
        let desc = wgpu::DeviceDescriptor {
            required_limits: adapter.limits(),
            ..Default::default()
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&desc))?;
        let size = window.inner_size();
        let config = surface
            .get_default_config(&adapter, size.width.max(1), size.height.max(1))
            .context("the surface does not suit this adapter")?;
        surface.configure(&device, &config);

        // The relief: a height field, the baked data its method reads, one material.
        let field = Builtin::Bricks.build(256);
        let data = MethodData::build(&method, &field, &DataSettings::new(DEPTH_SCALE))?;
        let renderer = ReliefRenderer::new(&device)?;
        let mut material = renderer.material(&device, &queue, &field, &method, &data)?;
        material.set_light(Vec3::new(0.4, 1.0, 0.3));
        let plane = Mesh::plane(1.0, 1);
        let mesh = MeshBuffers::new(&device, &plane.vertices, &plane.indices)?;
        let key = material.pipeline_key(config.format, Some(DEPTH_FORMAT));
        let mut renderer = renderer;
        let pipeline = renderer.pipeline(&device, key)?;
        let depth = depth_view(&device, &config);
        let start = Instant::now();
        #[rustfmt::skip]
        let gpu = Self { window, surface, config, device, queue, depth, renderer, material, mesh, pipeline, start };
        Ok(gpu)
    }

    fn draw(&mut self) {
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f)
            | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            _ => {
                self.surface.configure(&self.device, &self.config);
                return;
            }
        };
        let aspect = self.config.width as f32 / self.config.height as f32;
        let t = self.start.elapsed().as_secs_f32() * 0.3;
        let eye = Vec3::new(1.6 * t.cos(), 1.1, 1.6 * t.sin());
        let view_proj = Mat4::perspective_rh(0.9, aspect, 0.05, 20.0)
            * Mat4::look_at_rh(eye, Vec3::ZERO, Vec3::Y);
        self.material.set_camera(view_proj, eye);
        self.material.write(&self.queue);
        let view = frame.texture.create_view(&Default::default());
        let mut encoder = self.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("engine pass"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: 0.1,
                            g: 0.12,
                            b: 0.15,
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            // The engine's own draws would go here too; the relief is one more draw call.
            self.renderer
                .draw(&mut pass, &self.pipeline, self.material.gpu(), &self.mesh);
        }
        self.queue.submit([encoder.finish()]);
        self.queue.present(frame);
        self.window.request_redraw();
    }
}

fn depth_view(device: &wgpu::Device, config: &wgpu::SurfaceConfiguration) -> wgpu::TextureView {
    let size = wgpu::Extent3d {
        width: config.width,
        height: config.height,
        depth_or_array_layers: 1,
    };
    #[rustfmt::skip]
    let desc = wgpu::TextureDescriptor { label: Some("depth"), size, mip_level_count: 1, sample_count: 1,
        dimension: wgpu::TextureDimension::D2, format: DEPTH_FORMAT, usage: wgpu::TextureUsages::RENDER_ATTACHMENT, view_formats: &[] };
    device
        .create_texture(&desc)
        .create_view(&Default::default())
}

struct App {
    method: Method,
    gpu: Option<Gpu>,
    error: Option<anyhow::Error>,
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gpu.is_none() {
            match Gpu::new(event_loop, self.method) {
                Ok(gpu) => self.gpu = Some(gpu),
                Err(e) => {
                    self.error = Some(e);
                    event_loop.exit();
                }
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(gpu) = self.gpu.as_mut() else { return };
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::Resized(size) => {
                gpu.config.width = size.width.max(1);
                gpu.config.height = size.height.max(1);
                gpu.surface.configure(&gpu.device, &gpu.config);
                gpu.depth = depth_view(&gpu.device, &gpu.config);
            }
            WindowEvent::RedrawRequested => gpu.draw(),
            _ => {}
        }
    }
}

fn main() -> Result<()> {
    let name = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "depthmap-exact".into());
    let method = name.parse::<MethodId>()?.default_method();
    let mut app = App {
        method,
        gpu: None,
        error: None,
    };
    EventLoop::new()?.run_app(&mut app)?;
    app.error.map_or(Ok(()), Err)
}
