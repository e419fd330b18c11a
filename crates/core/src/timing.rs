//! Frame timing for benchmarks and the play client: GPU timestamps at the start and end of each
//! pass where the adapter has them (wgpu-profiler's pass queries), and always the wall-clock time of the whole frame
//! (encoding, submission and the wait for the GPU: what the book client's frame time counts).

use std::cell::RefCell;
use std::collections::VecDeque;
use std::time::Instant;

use wgpu_profiler::{GpuProfiler, GpuProfilerSettings, GpuTimerQueryResult};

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

/// A profiler of `gpu` that keeps at most `pending` frames in flight; None where the adapter has
/// no timestamp queries.
fn profiler(gpu: &Gpu, pending: usize) -> Option<GpuProfiler> {
    let settings =
        GpuProfilerSettings { enable_timer_queries: true, enable_debug_groups: false, max_num_pending_frames: pending };
    gpu.has(wgpu::Features::TIMESTAMP_QUERY).then(|| GpuProfiler::new(&gpu.device, settings).ok()).flatten()
}

/// Milliseconds between a query's start and end.
fn milliseconds(result: &GpuTimerQueryResult) -> f64 {
    result.time.as_ref().map_or(0.0, |t| (t.end - t.start).max(0.0) * 1000.0)
}

/// Frame timing for the benchmark: each frame waits for the GPU and comes back with its times.
pub struct FrameTimer {
    profiler: Option<RefCell<GpuProfiler>>,
}

impl FrameTimer {
    pub fn new(gpu: &Gpu) -> FrameTimer {
        FrameTimer { profiler: profiler(gpu, 1).map(RefCell::new) }
    }

    pub fn clock(&self) -> Clock {
        if self.profiler.is_some() { Clock::GpuTimestamps } else { Clock::WallClock }
    }

    /// Renders `plan` once, waits for the GPU and returns the frame's times.
    pub fn time_frame(
        &self,
        gpu: &Gpu,
        renderer: &mut Renderer,
        plan: &FramePlan,
        output: Option<&wgpu::TextureView>,
    ) -> Result<FrameTiming, GpuError> {
        let started = Instant::now();
        let mut profiler = self.profiler.as_ref().map(RefCell::borrow_mut);
        let frame = renderer.encode(gpu, plan, output, profiler.as_deref());
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        if let Some(profiler) = profiler.as_deref_mut() {
            profiler.resolve_queries(&mut encoder);
        }
        gpu.queue.submit(frame.into_iter().chain([encoder.finish()]));
        if let Some(profiler) = profiler.as_deref_mut() {
            profiler.end_frame().map_err(|e| GpuError::Validation(format!("pass timestamps: {e}")))?;
        }
        gpu.wait_idle();
        let wall_ms = started.elapsed().as_secs_f64() * 1000.0;
        renderer.check_errors(gpu)?;
        // The wait above delivered the read-back that `end_frame` asked for.
        let results = profiler.as_deref_mut().and_then(|p| p.process_finished_frame(gpu.queue.get_timestamp_period()));
        let Some(results) = results.filter(|r| r.len() == plan.passes.len() && !r.is_empty()) else {
            return Ok(FrameTiming { wall_ms, passes: Vec::new(), gpu_ms: wall_ms });
        };
        let passes = plan.passes.iter().zip(&results).map(|(p, r)| (p.name, milliseconds(r))).collect();
        let span = |r: &GpuTimerQueryResult| r.time.clone().unwrap_or(0.0..0.0);
        let gpu_ms = (span(&results[results.len() - 1]).end - span(&results[0]).start).max(0.0) * 1000.0;
        Ok(FrameTiming { wall_ms, passes, gpu_ms })
    }
}

/// GPU pass times for the interactive client, read back a few frames late, so that no frame
/// waits for the GPU to measure the one before: a frame is timed while fewer than
/// `LAGGED_FRAMES` timed frames are in flight, and goes untimed otherwise.
pub struct LaggedTimer {
    profiler: GpuProfiler,
    /// The timed frames in flight, oldest first, with their passes' names.
    in_flight: VecDeque<(u64, Vec<&'static str>)>,
}

/// Frames a timestamp may lag behind before frames go untimed.
const LAGGED_FRAMES: usize = 4;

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
        Some(LaggedTimer { profiler: profiler(gpu, LAGGED_FRAMES)?, in_flight: VecDeque::new() })
    }

    /// The profiler to record this frame's passes with, or None (the frame goes untimed).
    pub fn for_frame(&self) -> Option<&GpuProfiler> {
        (self.in_flight.len() < LAGGED_FRAMES).then_some(&self.profiler)
    }

    /// Records the resolve of the timed frame's queries, after its last pass.
    pub fn resolve(&mut self, encoder: &mut wgpu::CommandEncoder) {
        self.profiler.resolve_queries(encoder);
    }

    /// Starts reading the timed frame `frame` back once its commands are submitted; `names` are
    /// its passes in the order they ran.
    pub fn submitted(&mut self, frame: u64, names: Vec<&'static str>) {
        match self.profiler.end_frame() {
            Ok(()) => self.in_flight.push_back((frame, names)),
            Err(error) => log::warn!("pass timestamps of frame {frame}: {error}"),
        }
    }

    /// The times of every frame whose read-back has arrived, oldest first; never waits.
    pub fn collect(&mut self, gpu: &Gpu) -> Vec<PassTimes> {
        let _ = gpu.device.poll(wgpu::PollType::Poll);
        let mut done = Vec::new();
        while let Some(results) = self.profiler.process_finished_frame(gpu.queue.get_timestamp_period()) {
            let Some((frame, names)) = self.in_flight.pop_front() else { break };
            let passes = names.into_iter().zip(&results).map(|(name, r)| (name, milliseconds(r))).collect();
            done.push(PassTimes { frame, passes });
        }
        done
    }
}
