//! The nvmc renderer on wgpu: frame plans derived from the scene, the camera and the quality
//! settings, and their execution into an offscreen target or a window surface.

pub mod cockpit;
pub mod flat;
pub mod gpu;
pub mod lit;
pub mod offscreen;
pub mod plan;
pub mod race_view;
pub mod renderer;
pub mod settings;
pub mod shaders;
pub mod timing;
pub mod tonemap;

pub use gpu::{Gpu, GpuError};
pub use plan::FramePlan;
pub use renderer::{FrameState, Renderer};
pub use settings::{AreaMode, DepthPrecision, Lighting, RenderSettings, ToneMapper};
