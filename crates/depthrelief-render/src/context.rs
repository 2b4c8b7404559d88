//! The GPU context (instance, adapter, device, queue), the crate's error type and the error-scope
//! helper that turns wgpu validation, internal and out-of-memory errors into [`GpuError`]s.
//!
//! wgpu reports most errors asynchronously to an error handler that panics by default. Every
//! call of this crate that can fail on the GPU side runs inside [`with_error_scopes`], so a bad
//! shader, pipeline or copy comes back as [`GpuError::Wgpu`] instead.

use thiserror::Error;

/// Errors of the GPU renderer.
#[derive(Debug, Error, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum GpuError {
    /// No adapter (GPU or software rasteriser) could be found.
    #[error(
        "no GPU adapter found; install lavapipe with `apt-get install -y mesa-vulkan-drivers` (Debian/Ubuntu)"
    )]
    NoAdapter,
    /// The adapter refused to open a device.
    #[error("could not open a device on the GPU adapter: {0}")]
    Device(String),
    /// wgpu reported a validation, internal or out-of-memory error (a bad shader, pipeline,
    /// copy…), caught in an error scope.
    #[error("wgpu error: {0}")]
    Wgpu(String),
    /// A texture or render-target size is 0 or above the device's `max_texture_dimension_2d`.
    #[error("size {width}x{height}: each side must be 1 to {max}")]
    BadSize {
        /// Width asked for.
        width: u32,
        /// Height asked for.
        height: u32,
        /// The device's largest side.
        max: u32,
    },
    /// The depth-map set has more layers than the device allows in a texture array.
    #[error(
        "the depth-map set has {layers} layers but this device allows at most {limit} texture array layers; bake fewer directions"
    )]
    TooManyLayers {
        /// Layers of the set.
        layers: u32,
        /// The device's `max_texture_array_layers`.
        limit: u32,
    },
    /// An argument is inconsistent (an empty mesh, an index out of range, depth-map data of the
    /// wrong length…).
    #[error("invalid input: {0}")]
    Invalid(String),
    /// Mapping a read-back buffer or waiting for the device failed.
    #[error("GPU read-back failed: {0}")]
    ReadBack(String),
}

/// Runs `f` inside validation, internal and out-of-memory error scopes of `device` and returns
/// its value, or [`GpuError::Wgpu`] with wgpu's description of the first error caught.
///
/// Error scopes are per thread: only work recorded by `f` on this thread is caught.
///
/// # Errors
/// [`GpuError::Wgpu`] when wgpu reported an error during `f`.
pub fn with_error_scopes<T>(device: &wgpu::Device, f: impl FnOnce() -> T) -> Result<T, GpuError> {
    let oom = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
    let internal = device.push_error_scope(wgpu::ErrorFilter::Internal);
    let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
    let value = f();
    // Scopes pop in reverse order of their push.
    let validation = pollster::block_on(validation.pop());
    let internal = pollster::block_on(internal.pop());
    let oom = pollster::block_on(oom.pop());
    match validation.or(internal).or(oom) {
        None => Ok(value),
        Some(e) => Err(GpuError::Wgpu(describe(&e))),
    }
}

/// wgpu's description of an error, with its source chain where the description lacks it.
fn describe(e: &wgpu::Error) -> String {
    use std::error::Error as _;
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let s_text = s.to_string();
        if !text.contains(&s_text) {
            text.push_str(": ");
            text.push_str(&s_text);
        }
        source = s.source();
    }
    if let wgpu::Error::OutOfMemory { .. } = e {
        text.insert_str(0, "out of memory: ");
    }
    text
}

/// The wgpu objects everything else is made with.
#[derive(Debug, Clone)]
pub struct GpuContext {
    /// The instance.
    pub instance: wgpu::Instance,
    /// The adapter the device was opened on.
    pub adapter: wgpu::Adapter,
    /// The device, opened with the adapter's own limits (see [`GpuContext::new_headless`]).
    pub device: wgpu::Device,
    /// The device's queue.
    pub queue: wgpu::Queue,
}

impl GpuContext {
    /// A context without a window: backends from `WGPU_BACKEND` if set, else the primary ones
    /// (Vulkan, Metal, DX12). An adapter that cannot render to `Rgba32Float` (the ray record)
    /// counts as none.
    ///
    /// The device gets the adapter's own limits (so `max_texture_array_layers`, 2048 on
    /// lavapipe, and the colour-attachment budget are as large as the adapter allows) and
    /// [`wgpu::Features::TIMESTAMP_QUERY`] (plus `TIMESTAMP_QUERY_INSIDE_ENCODERS`) when the
    /// adapter has them.
    ///
    /// # Errors
    /// [`GpuError::NoAdapter`] when no adapter is found (its message says how to install
    /// lavapipe); [`GpuError::Device`] when the adapter refuses the device.
    pub fn new_headless() -> Result<Self, GpuError> {
        // Vulkan, Metal, DX12 only: the GL backend's downlevel adapters cannot render to the
        // Rgba32Float ray-record target, so a machine that has only GL counts as having no
        // adapter (and the message says how to get lavapipe).
        Self::with_backends(wgpu::Backends::from_env().unwrap_or(wgpu::Backends::PRIMARY))
    }

    /// As [`GpuContext::new_headless`], on the given backends only (`WGPU_BACKEND` ignored).
    ///
    /// # Errors
    /// As [`GpuContext::new_headless`].
    pub fn with_backends(backends: wgpu::Backends) -> Result<Self, GpuError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = backends;
        desc.flags = wgpu::InstanceFlags::default().with_env();
        let instance = wgpu::Instance::new(desc);
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            ..Default::default()
        }))
        .map_err(|_| GpuError::NoAdapter)?;
        // The ray record needs Rgba32Float render targets: an adapter without them (GL's
        // downlevel ones) cannot run the renderer, which is the same as having none.
        if !adapter
            .get_texture_format_features(wgpu::TextureFormat::Rgba32Float)
            .allowed_usages
            .contains(wgpu::TextureUsages::RENDER_ATTACHMENT)
        {
            return Err(GpuError::NoAdapter);
        }
        let wanted =
            wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS;
        let available = adapter.features();
        let mut required_features = wgpu::Features::empty();
        if available.contains(wgpu::Features::TIMESTAMP_QUERY) {
            required_features = available & wanted;
        }
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("depthrelief"),
            required_features,
            required_limits: adapter.limits(),
            ..Default::default()
        }))
        .map_err(|e| GpuError::Device(e.to_string()))?;
        Ok(Self {
            instance,
            adapter,
            device,
            queue,
        })
    }

    /// The adapter's name, backend, driver and type.
    #[must_use]
    pub fn adapter_info(&self) -> wgpu::AdapterInfo {
        self.adapter.get_info()
    }

    /// Whether the device can time render passes with timestamp queries.
    #[must_use]
    pub fn has_timestamps(&self) -> bool {
        self.device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
    }

    /// Runs `f` inside this device's error scopes ([`with_error_scopes`]).
    ///
    /// # Errors
    /// [`GpuError::Wgpu`] when wgpu reported an error during `f`.
    pub fn scoped<T>(&self, f: impl FnOnce() -> T) -> Result<T, GpuError> {
        with_error_scopes(&self.device, f)
    }

    /// Blocks until the device has finished all submitted work.
    ///
    /// # Errors
    /// [`GpuError::ReadBack`] when the wait fails (device lost, timeout).
    pub fn wait_idle(&self) -> Result<(), GpuError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| GpuError::ReadBack(e.to_string()))
    }
}

/// Maps every buffer in `buffers` (each `MAP_READ`, work that fills it already submitted),
/// waits for the device and returns copies of their whole contents, in order.
pub(crate) fn map_read(
    device: &wgpu::Device,
    buffers: &[&wgpu::Buffer],
) -> Result<Vec<Vec<u8>>, GpuError> {
    let (tx, rx) = std::sync::mpsc::channel();
    with_error_scopes(device, || {
        for (i, buffer) in buffers.iter().enumerate() {
            let tx = tx.clone();
            buffer.map_async(wgpu::MapMode::Read, .., move |result| {
                // The receiver outlives every callback; a send error cannot happen.
                let _ = tx.send((i, result));
            });
        }
    })?;
    drop(tx);
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| GpuError::ReadBack(e.to_string()))?;
    let mut done = vec![false; buffers.len()];
    for (i, result) in rx.try_iter() {
        result.map_err(|e| GpuError::ReadBack(e.to_string()))?;
        done[i] = true;
    }
    if done.iter().any(|d| !d) {
        return Err(GpuError::ReadBack(
            "a buffer was not mapped after waiting for the device".into(),
        ));
    }
    let mut out = Vec::with_capacity(buffers.len());
    for buffer in buffers {
        let bytes = {
            let view = buffer
                .get_mapped_range(..)
                .map_err(|e| GpuError::ReadBack(e.to_string()))?;
            view.to_vec()
        };
        buffer.unmap();
        out.push(bytes);
    }
    Ok(out)
}
