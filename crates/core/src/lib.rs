//! The nvmc renderer on wgpu: frame plans derived from the scene, the camera and the quality
//! settings (`plan`, `planner`: pure description), and their execution (`renderer`, with one
//! module per pass in `passes/`) into an offscreen target or a window surface.

pub mod gpu;
pub mod lit_variant;
pub mod mesh_store;
pub mod model_textures;
pub mod offscreen;
pub mod passes;
pub mod plan;
pub mod planner;
pub mod race_view;
pub mod renderer;
pub mod settings;
pub mod shaders;
pub mod surface_textures;
pub mod texture_pool;
pub mod timing;
pub mod wgsl;

pub use gpu::{Gpu, GpuError};
pub use plan::FramePlan;
pub use plan::View;
pub use renderer::Renderer;
pub use settings::{AreaMode, DepthPrecision, Lighting, RenderSettings, ToneMapper};
