//! Timing a render pass: GPU timestamps where the device has them, else wall-clock time around
//! submit and wait.

use crate::context::{map_read, with_error_scopes, GpuError};

/// Where a time comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TimingSource {
    /// GPU timestamps written at the beginning and end of the render pass (the pass alone).
    Timestamp,
    /// Wall-clock time from submit until the device is idle (includes submission overhead).
    Wall,
}

impl TimingSource {
    /// Stable name: `timestamp` or `wall`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            TimingSource::Timestamp => "timestamp",
            TimingSource::Wall => "wall",
        }
    }
}

impl std::fmt::Display for TimingSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The time of one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameTiming {
    /// Milliseconds: of the render pass on the GPU ([`TimingSource::Timestamp`]) or from
    /// submit to idle ([`TimingSource::Wall`]).
    pub ms: f64,
    /// Which.
    pub source: TimingSource,
    /// Wall-clock milliseconds from submit to idle, always measured.
    pub wall_ms: f64,
}

/// Timestamps of one render pass: a query set of two, a resolve buffer and a read-back buffer.
#[derive(Debug, Clone)]
pub struct PassTimer {
    query_set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    read: wgpu::Buffer,
    period_ns: f32,
}

impl PassTimer {
    /// A timer, or `None` when the device lacks [`wgpu::Features::TIMESTAMP_QUERY`].
    ///
    /// # Errors
    /// [`GpuError::Wgpu`] when wgpu refuses the query set or buffers.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Result<Option<Self>, GpuError> {
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return Ok(None);
        }
        let size = 2 * u64::from(wgpu::QUERY_SIZE);
        let timer = with_error_scopes(device, || Self {
            query_set: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("depthrelief pass timer"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            }),
            resolve: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("depthrelief timestamps"),
                size,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            read: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("depthrelief timestamps read"),
                size,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            period_ns: queue.get_timestamp_period(),
        })?;
        Ok(Some(timer))
    }

    /// The pass's timestamp writes (query 0 at the beginning, 1 at the end).
    #[must_use]
    pub fn timestamp_writes(&self) -> wgpu::RenderPassTimestampWrites<'_> {
        wgpu::RenderPassTimestampWrites {
            query_set: &self.query_set,
            beginning_of_pass_write_index: Some(0),
            end_of_pass_write_index: Some(1),
        }
    }

    /// Records the resolve and the copy to the read-back buffer, after the pass.
    pub fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.resolve_query_set(&self.query_set, 0..2, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.read, 0, self.resolve.size());
    }

    /// Waits for the device and reads the pass's duration, milliseconds.
    ///
    /// # Errors
    /// [`GpuError::ReadBack`] when mapping fails.
    pub fn read_ms(&self, device: &wgpu::Device) -> Result<f64, GpuError> {
        let bytes = map_read(device, &[&self.read])?;
        let ticks = bytes
            .first()
            .and_then(|b| b.get(..16))
            .ok_or_else(|| GpuError::ReadBack("short timestamp buffer".into()))?;
        let [start, end]: [u64; 2] = bytemuck::pod_read_unaligned(ticks);
        Ok(end.saturating_sub(start) as f64 * f64::from(self.period_ns) / 1.0e6)
    }
}
