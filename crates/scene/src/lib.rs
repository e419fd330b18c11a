//! The NVMC world with no GPU dependency: race data (book Appendix A), our file format and the
//! book's importer, validation, mesh builders, the car simulation and the cameras.

pub mod book;
pub mod camera;
pub mod cockpit;
pub mod format;
pub mod geom;
pub mod laps;
pub mod lights;
pub mod material;
pub mod mesh;
pub mod mirror;
pub mod model;
pub mod normals;
pub mod race;
pub mod shadow;
pub mod shadow_volume;
pub mod sim;
pub mod sky;
pub mod surface;
pub mod texture;
pub mod validate;
pub mod world;

pub use race::Race;
