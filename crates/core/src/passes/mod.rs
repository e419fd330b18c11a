//! One module per render pass, each with its WGSL file in `shaders/` named the same: its
//! layouts, pipeline builder, uniform blocks and draw recording. `shared` holds what they all
//! build the same way.

pub mod cockpit;
pub mod flat;
pub mod lit;
pub mod mipmap;
pub mod mirror;
pub mod shadow;
pub mod shadow_map_view;
pub mod shadow_volume;
pub mod shared;
pub mod sky;
pub mod tonemap;
