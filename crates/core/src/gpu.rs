//! The wgpu instance, adapter, device and queue, shared by the offscreen and window paths.

use std::sync::{Arc, Mutex};

/// Why no GPU could be opened or a GPU command failed.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error(
        "no GPU adapter found ({0}); on a machine without a GPU install Mesa lavapipe (mesa-vulkan-drivers) and set WGPU_BACKEND=vulkan"
    )]
    NoAdapter(String),
    #[error("could not open the GPU device: {0}")]
    Device(String),
    #[error("GPU validation failed: {0}")]
    Validation(String),
    #[error("reading the frame back failed: {0}")]
    Readback(String),
}

/// An opened GPU. Optional features the renderer can use are recorded so that plans can
/// depend on them (e.g. timestamp queries for the benchmark).
pub struct Gpu {
    pub instance: wgpu::Instance,
    pub adapter: wgpu::Adapter,
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    uncaptured: Arc<Mutex<Vec<String>>>,
}

/// Features we use when the adapter has them and never require.
const OPTIONAL_FEATURES: wgpu::Features = wgpu::Features::TIMESTAMP_QUERY
    .union(wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS)
    .union(wgpu::Features::DEPTH32FLOAT_STENCIL8)
    .union(wgpu::Features::DEPTH_CLIP_CONTROL);

/// Keeps Mesa's device-select Vulkan layer from reaching for the window system: call it before
/// `Gpu::headless` in a program that opens no window.
///
/// The layer, which Mesa installs as an implicit layer, lists first the GPU that drives the
/// display. To find it, it connects to the Wayland compositor (and the X server) whenever the
/// instance enables their surface extensions, as wgpu's always does; where there is none,
/// libwayland prints `error: XDG_RUNTIME_DIR is invalid or not set in the environment.` although
/// nothing failed. A headless GPU drives no display, and wgpu picks its adapter by power
/// preference, not by the order. A choice made with the layer's own variables
/// (`MESA_VK_DEVICE_SELECT`, `DRI_PRIME`, `NODEVICE_SELECT`) is kept.
///
/// # Safety
///
/// It sets an environment variable for the Vulkan loader to read: no other thread may be
/// running (see `std::env::set_var`).
pub unsafe fn skip_display_gpu_probe() {
    const LAYER_CHOICES: [&str; 3] = ["MESA_VK_DEVICE_SELECT", "DRI_PRIME", "NODEVICE_SELECT"];
    if LAYER_CHOICES.iter().all(|name| std::env::var_os(name).is_none()) {
        // SAFETY: the caller guarantees that no other thread is running.
        unsafe { std::env::set_var("NODEVICE_SELECT", "1") };
    }
}

impl Gpu {
    /// Opens a GPU for offscreen work. `WGPU_BACKEND` (e.g. `vulkan`) picks the backend, so a
    /// missing Vulkan driver fails loudly instead of falling back to GL. See
    /// `skip_display_gpu_probe` for a program that opens no window.
    pub fn headless() -> Result<Gpu, GpuError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        Self::with_instance(instance, None)
    }

    /// Opens a GPU able to present to `surface`, created from `instance`.
    pub fn with_instance(instance: wgpu::Instance, surface: Option<&wgpu::Surface<'_>>) -> Result<Gpu, GpuError> {
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: surface,
            apply_limit_buckets: false,
        }))
        .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
        let features = adapter.features() & OPTIONAL_FEATURES;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("nvmc"),
            required_features: features,
            required_limits: wgpu::Limits::default().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| GpuError::Device(e.to_string()))?;
        let uncaptured = Arc::new(Mutex::new(Vec::new()));
        let sink = uncaptured.clone();
        device.on_uncaptured_error(Arc::new(move |error: wgpu::Error| {
            if let Ok(mut errors) = sink.lock() {
                errors.push(error.to_string());
            }
        }));
        Ok(Gpu { instance, adapter, device, queue, uncaptured })
    }

    pub fn has(&self, feature: wgpu::Features) -> bool {
        self.device.features().contains(feature)
    }

    /// A one-line description of the adapter, e.g. for benchmark reports.
    pub fn adapter_name(&self) -> String {
        let info = self.adapter.get_info();
        format!("{} ({:?})", info.name, info.backend)
    }

    /// Fails with the first validation error wgpu reported since the last check.
    pub fn check_errors(&self) -> Result<(), GpuError> {
        let mut errors = self.uncaptured.lock().map_err(|_| GpuError::Validation("error log poisoned".into()))?;
        match errors.drain(..).next() {
            Some(first) => Err(GpuError::Validation(first)),
            None => Ok(()),
        }
    }

    /// Maps a `MAP_READ` buffer once the GPU is done with it, hands its bytes to `read`, and
    /// unmaps it again.
    pub fn read_buffer<R>(&self, buffer: &wgpu::Buffer, read: impl FnOnce(&[u8]) -> R) -> Result<R, GpuError> {
        let slice = buffer.slice(..);
        let (sender, receiver) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |result| {
            let _ = sender.send(result);
        });
        self.wait_idle();
        receiver
            .recv()
            .map_err(|e| GpuError::Readback(e.to_string()))?
            .map_err(|e| GpuError::Readback(e.to_string()))?;
        let result = read(&slice.get_mapped_range().map_err(|e| GpuError::Readback(e.to_string()))?);
        buffer.unmap();
        Ok(result)
    }

    /// Blocks until the GPU has finished all submitted work.
    pub fn wait_idle(&self) {
        let _ = self.device.poll(wgpu::PollType::wait_indefinitely());
    }
}
