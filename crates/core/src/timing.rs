//! Frame timing for benchmarks: GPU timestamp queries around the frame's pass where the adapter
//! has them, otherwise the wall-clock time from submission until the GPU is idle.

use std::time::Instant;

use crate::gpu::{Gpu, GpuError};
use crate::plan::FramePlan;
use crate::renderer::{FrameState, Renderer};

/// How a timer measures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Clock {
    GpuTimestamps,
    WallClock,
}

impl Clock {
    pub fn name(self) -> &'static str {
        match self {
            Clock::GpuTimestamps => "gpu-timestamps",
            Clock::WallClock => "wall-clock",
        }
    }
}

struct Timestamps {
    queries: wgpu::QuerySet,
    resolved: wgpu::Buffer,
    readback: wgpu::Buffer,
    nanoseconds_per_tick: f64,
}

pub struct FrameTimer {
    timestamps: Option<Timestamps>,
}

impl FrameTimer {
    pub fn new(gpu: &Gpu) -> FrameTimer {
        let timestamps = gpu.has(wgpu::Features::TIMESTAMP_QUERY).then(|| {
            let queries = gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("frame timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            });
            let buffer = |label, usage| {
                gpu.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(label),
                    size: 16,
                    usage,
                    mapped_at_creation: false,
                })
            };
            Timestamps {
                queries,
                resolved: buffer("timestamps", wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC),
                readback: buffer("timestamps readback", wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ),
                nanoseconds_per_tick: gpu.queue.get_timestamp_period() as f64,
            }
        });
        FrameTimer { timestamps }
    }

    pub fn clock(&self) -> Clock {
        if self.timestamps.is_some() { Clock::GpuTimestamps } else { Clock::WallClock }
    }

    /// Renders `plan` once and returns its duration in milliseconds.
    pub fn time_frame(
        &self,
        gpu: &Gpu,
        renderer: &mut Renderer,
        plan: &FramePlan,
        frame: &FrameState,
        output: Option<&wgpu::TextureView>,
    ) -> Result<f64, GpuError> {
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        let writes = self.timestamps.as_ref().map(|t| wgpu::RenderPassTimestampWrites {
            query_set: &t.queries,
            beginning_of_pass_write_index: Some(0),
            end_of_pass_write_index: Some(1),
        });
        renderer.encode(gpu, &mut encoder, plan, frame, output, writes);
        if let Some(t) = &self.timestamps {
            encoder.resolve_query_set(&t.queries, 0..2, &t.resolved, 0);
            encoder.copy_buffer_to_buffer(&t.resolved, 0, &t.readback, 0, 16);
        }
        let started = Instant::now();
        gpu.queue.submit([encoder.finish()]);
        gpu.wait_idle();
        let wall_ms = started.elapsed().as_secs_f64() * 1000.0;
        gpu.check_errors()?;
        let Some(t) = &self.timestamps else { return Ok(wall_ms) };
        let ticks: [u64; 2] = gpu.read_buffer(&t.readback, |mapped| bytemuck::pod_read_unaligned(&mapped[..16]))?;
        Ok(ticks[1].saturating_sub(ticks[0]) as f64 * t.nanoseconds_per_tick / 1e6)
    }
}
