//! Quality settings of a frame: the knobs users trade speed for accuracy with.

/// How depth is stored (book §5.2: fixed point loses precision away from the near plane).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DepthPrecision {
    /// 24-bit fixed point (`Depth24Plus`).
    Fixed24,
    /// 32-bit float (`Depth32Float`).
    Float32,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    /// Samples per pixel: 1 or 4.
    pub msaa: u32,
    pub depth: DepthPrecision,
    /// Near maps to depth 1 and far to 0; with a float buffer this spreads precision evenly.
    pub reversed_z: bool,
    /// Draw every triangle's edges over the solids (book §2.5.3).
    pub edges: bool,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 1280,
            height: 720,
            msaa: 1,
            depth: DepthPrecision::Float32,
            reversed_z: true,
            edges: true,
        }
    }
}

impl RenderSettings {
    pub fn aspect(&self) -> f32 {
        self.width as f32 / self.height.max(1) as f32
    }
}
