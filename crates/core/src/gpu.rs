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
    /// Caught by the error scopes of a pass or a texture, which the message names first.
    #[error("GPU error in {0}")]
    Scoped(String),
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
    /// Why the device was lost, once it is (wgpu's device-lost callback).
    lost: Arc<Mutex<Option<String>>>,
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
        let lost = Arc::new(Mutex::new(None));
        let record = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            if let Ok(mut lost) = record.lock() {
                *lost = Some(format!("{reason:?}: {message}"));
            }
        });
        Ok(Gpu { instance, adapter, device, queue, uncaptured, lost })
    }

    /// Why the device was lost, if it was: every resource made on it is gone, and only a new
    /// `Gpu` draws again.
    pub fn lost(&self) -> Option<String> {
        self.lost.lock().ok().and_then(|lost| lost.clone())
    }

    pub fn has(&self, feature: wgpu::Features) -> bool {
        self.device.features().contains(feature)
    }

    /// A one-line description of the adapter, e.g. for benchmark reports.
    pub fn adapter_name(&self) -> String {
        let info = self.adapter.get_info();
        format!("{} ({:?})", info.name, info.backend)
    }

    /// Fails with the first validation error wgpu reported since the last check (errors inside an
    /// [`ErrorScopes`] are its own instead).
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

/// Validation and out-of-memory error scopes around one piece of GPU work (a pass, a texture),
/// so that an error is reported with what caused it rather than as the frame's.
pub struct ErrorScopes {
    out_of_memory: wgpu::ErrorScopeGuard,
    validation: wgpu::ErrorScopeGuard,
}

impl ErrorScopes {
    pub fn open(device: &wgpu::Device) -> ErrorScopes {
        let out_of_memory = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        ErrorScopes { out_of_memory, validation: device.push_error_scope(wgpu::ErrorFilter::Validation) }
    }

    /// The error either scope caught, as one line named by `what`.
    pub fn close(self, what: impl FnOnce() -> String) -> Option<String> {
        // The inner scope first.
        let validation = pollster::block_on(self.validation.pop());
        let out_of_memory = pollster::block_on(self.out_of_memory.pop());
        let error = validation.or(out_of_memory)?;
        let lines: Vec<String> =
            error.to_string().lines().map(str::trim).filter(|l| !l.is_empty()).map(String::from).collect();
        Some(format!("{}: {}", what(), lines.join(" | ")))
    }
}
