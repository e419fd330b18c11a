//! Frame timing for benchmarks and the play client: GPU timestamp queries at the start and end
//! of each pass where the adapter has them, and always the wall-clock time of the whole frame
//! (encoding, submission and the wait for the GPU: what the book client's frame time counts).

use std::time::Instant;

use crate::gpu::{Gpu, GpuError};
use crate::plan::FramePlan;
use crate::renderer::Renderer;

/// How a timer measures the GPU's share.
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

/// The most passes a timed frame may have.
pub const MAX_TIMED_PASSES: usize = 32;

/// One timed frame.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameTiming {
    /// From encoding to the GPU being idle, milliseconds.
    pub wall_ms: f64,
    /// Each pass's GPU time by name, milliseconds; empty without timestamp queries.
    pub passes: Vec<(&'static str, f64)>,
    /// From the first pass's start to the last pass's end on the GPU; the wall time without
    /// timestamp queries.
    pub gpu_ms: f64,
}

/// A timestamp query set for every pass of a frame, and the buffers its ticks are resolved into
/// and read back from.
struct QueryBuffers {
    queries: wgpu::QuerySet,
    resolved: wgpu::Buffer,
    readback: wgpu::Buffer,
}

impl QueryBuffers {
    fn new(gpu: &Gpu) -> QueryBuffers {
        let buffer = |label, usage| {
            gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: QUERY_BYTES,
                usage,
                mapped_at_creation: false,
            })
        };
        QueryBuffers {
            queries: gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2 * MAX_TIMED_PASSES as u32,
            }),
            resolved: buffer("timestamps", wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC),
            readback: buffer("timestamps readback", wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ),
        }
    }

    /// Records the copy of the first `passes` passes' ticks into the read-back buffer.
    fn resolve(&self, encoder: &mut wgpu::CommandEncoder, passes: usize) {
        let queries = 2 * passes as u32;
        encoder.resolve_query_set(&self.queries, 0..queries, &self.resolved, 0);
        encoder.copy_buffer_to_buffer(&self.resolved, 0, &self.readback, 0, 8 * queries as u64);
    }
}

struct Timestamps {
    buffers: QueryBuffers,
    nanoseconds_per_tick: f64,
}

pub struct FrameTimer {
    timestamps: Option<Timestamps>,
}

const QUERY_BYTES: u64 = 8 * 2 * MAX_TIMED_PASSES as u64;

impl FrameTimer {
    pub fn new(gpu: &Gpu) -> FrameTimer {
        let timestamps = gpu.has(wgpu::Features::TIMESTAMP_QUERY).then(|| Timestamps {
            buffers: QueryBuffers::new(gpu),
            nanoseconds_per_tick: gpu.queue.get_timestamp_period() as f64,
        });
        FrameTimer { timestamps }
    }

    pub fn clock(&self) -> Clock {
        if self.timestamps.is_some() { Clock::GpuTimestamps } else { Clock::WallClock }
    }

    /// Renders `plan` once, waits for the GPU and returns the frame's times.
    pub fn time_frame(
        &self,
        gpu: &Gpu,
        renderer: &mut Renderer,
        plan: &FramePlan,
        output: Option<&wgpu::TextureView>,
    ) -> Result<FrameTiming, GpuError> {
        let passes = plan.passes.len();
        if passes > MAX_TIMED_PASSES {
            return Err(GpuError::Validation(format!("{passes} passes: at most {MAX_TIMED_PASSES} can be timed")));
        }
        let started = Instant::now();
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        renderer.encode(gpu, &mut encoder, plan, output, self.timestamps.as_ref().map(|t| &t.buffers.queries));
        let queries = 2 * passes as u32;
        if let Some(t) = &self.timestamps
            && queries > 0
        {
            t.buffers.resolve(&mut encoder, passes);
        }
        gpu.queue.submit([encoder.finish()]);
        gpu.wait_idle();
        let wall_ms = started.elapsed().as_secs_f64() * 1000.0;
        gpu.check_errors()?;
        let Some(t) = self.timestamps.as_ref().filter(|_| queries > 0) else {
            return Ok(FrameTiming { wall_ms, passes: Vec::new(), gpu_ms: wall_ms });
        };
        let ticks: Vec<u64> = gpu.read_buffer(&t.buffers.readback, |mapped| {
            bytemuck::pod_collect_to_vec::<u8, u64>(&mapped[..8 * queries as usize])
        })?;
        let ms = |from: u64, to: u64| to.saturating_sub(from) as f64 * t.nanoseconds_per_tick / 1e6;
        let per_pass = plan.passes.iter().zip(ticks.chunks_exact(2)).map(|(p, pair)| (p.name, ms(pair[0], pair[1])));
        Ok(FrameTiming { wall_ms, passes: per_pass.collect(), gpu_ms: ms(ticks[0], ticks[ticks.len() - 1]) })
    }
}

/// One frame's query set and buffers in the lagged timer's ring.
struct Slot {
    buffers: QueryBuffers,
    /// The frame and pass names recorded into the slot, and whether its read-back is mapped.
    in_flight: Option<(u64, Vec<&'static str>, std::sync::Arc<std::sync::atomic::AtomicBool>)>,
}

/// GPU pass times for the interactive client, read back a few frames late, so that no frame
/// waits for the GPU to measure the one before: each frame takes a free slot of a small ring
/// (or goes untimed when all are in flight) and a later frame collects it.
pub struct LaggedTimer {
    slots: Vec<Slot>,
    nanoseconds_per_tick: f64,
}

/// Frames a timestamp may lag behind before frames go untimed.
const LAGGED_SLOTS: usize = 4;

/// A timed frame's GPU times, milliseconds.
#[derive(Clone, Debug, PartialEq)]
pub struct PassTimes {
    pub frame: u64,
    pub passes: Vec<(&'static str, f64)>,
}

impl PassTimes {
    /// The passes' times added up.
    pub fn total(&self) -> f64 {
        self.passes.iter().map(|(_, ms)| ms).sum()
    }
}

impl LaggedTimer {
    /// None where the adapter has no timestamp queries.
    pub fn new(gpu: &Gpu) -> Option<LaggedTimer> {
        gpu.has(wgpu::Features::TIMESTAMP_QUERY).then(|| LaggedTimer {
            slots: (0..LAGGED_SLOTS).map(|_| Slot { buffers: QueryBuffers::new(gpu), in_flight: None }).collect(),
            nanoseconds_per_tick: gpu.queue.get_timestamp_period() as f64,
        })
    }

    /// A free slot for a frame of `passes` timed passes, or None (the frame goes untimed).
    pub fn slot_for(&self, passes: usize) -> Option<usize> {
        let fits = passes > 0 && passes <= MAX_TIMED_PASSES;
        fits.then(|| self.slots.iter().position(|s| s.in_flight.is_none())).flatten()
    }

    pub fn queries(&self, slot: usize) -> &wgpu::QuerySet {
        &self.slots[slot].buffers.queries
    }

    /// Records the resolve of frame `frame`'s timestamps after its passes, which wrote queries
    /// 2i and 2i + 1 for the pass `names[i]`.
    pub fn resolve(&mut self, slot: usize, encoder: &mut wgpu::CommandEncoder, names: Vec<&'static str>, frame: u64) {
        let s = &mut self.slots[slot];
        s.buffers.resolve(encoder, names.len());
        s.in_flight = Some((frame, names, Default::default()));
    }

    /// Starts reading the slot back once the frame's commands are submitted.
    pub fn submitted(&mut self, slot: usize) {
        let Some((_, _, mapped)) = &self.slots[slot].in_flight else { return };
        let mapped = mapped.clone();
        self.slots[slot].buffers.readback.slice(..).map_async(wgpu::MapMode::Read, move |result| {
            mapped.store(result.is_ok(), std::sync::atomic::Ordering::Release);
        });
    }

    /// The times of every frame whose read-back has arrived, oldest first; never waits.
    pub fn collect(&mut self, gpu: &Gpu) -> Vec<PassTimes> {
        let _ = gpu.device.poll(wgpu::PollType::Poll);
        let mut done = Vec::new();
        for slot in &mut self.slots {
            let ready = slot.in_flight.as_ref().is_some_and(|(_, _, m)| m.load(std::sync::atomic::Ordering::Acquire));
            if !ready {
                continue;
            }
            let (frame, names, _) = slot.in_flight.take().expect("checked above");
            let ticks: Vec<u64> = match slot.buffers.readback.slice(..).get_mapped_range() {
                Ok(mapped) => bytemuck::pod_collect_to_vec(&mapped[..16 * names.len()]),
                Err(_) => Vec::new(),
            };
            slot.buffers.readback.unmap();
            let ms = |pair: &[u64]| pair[1].saturating_sub(pair[0]) as f64 * self.nanoseconds_per_tick / 1e6;
            let passes = names.into_iter().zip(ticks.chunks_exact(2).map(ms)).collect();
            done.push(PassTimes { frame, passes });
        }
        done.sort_by_key(|t| t.frame);
        done
    }
}
