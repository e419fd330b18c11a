//! The driver view's cockpit (book §5.3.4): the cabin and the windshield drawn straight in
//! normalized device coordinates (x, y in [−1, 1], y up) with identity matrices, so they cover the
//! same part of the screen every frame. The book's vertex data is only in a figure, so the shapes
//! are ours: a dashboard across the bottom, two slanted pillars and a roof strip (opaque, the book's
//! cabin colour), and the glass between them with a tinted band along its top.
//!
//! The renderer draws the cabin first, writing stencil 1, then the scene where stencil is 0, then
//! the windshield blended with SRC_ALPHA / ONE_MINUS_SRC_ALPHA (book Listings 5.4–5.5).

/// One cockpit vertex: plain `f32` fields in C layout, so the renderer uploads it as it is.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct CockpitVertex {
    pub position: [f32; 2],
    pub color: [f32; 4],
}

/// The book's cabin colour (Listing 5.4).
pub const CABIN_COLOR: [f32; 4] = [0.4, 0.8, 0.9, 1.0];
/// The dashboard's bottom edge, darker so the cabin does not read as a flat sticker.
const DASHBOARD_SHADOW: [f32; 4] = [0.24, 0.48, 0.54, 1.0];
/// NDC height of the dashboard's top edge: the dashboard covers the bottom 27.5 % of the screen.
pub const DASHBOARD_TOP: f32 = -0.45;
/// NDC height of the roof strip's lower edge.
pub const ROOF_BOTTOM: f32 = 0.88;
/// |x| of the pillars' inner edges at the dashboard and at the roof: the glass narrows upwards.
const PILLAR_INNER_BOTTOM: f32 = 0.92;
const PILLAR_INNER_TOP: f32 = 0.80;
/// The tinted band runs from the roof down to this height, its alpha fading from
/// [`TINT_ALPHA`] to 0.
pub const TINT_BOTTOM: f32 = 0.5;
pub const TINT_ALPHA: f32 = 0.5;
const TINT_COLOR: [f32; 3] = [0.1, 0.15, 0.2];

/// |x| of a pillar's inner edge at height `y` between the dashboard and the roof.
fn pillar_inner_x(y: f32) -> f32 {
    let t = (y - DASHBOARD_TOP) / (ROOF_BOTTOM - DASHBOARD_TOP);
    PILLAR_INNER_BOTTOM + t * (PILLAR_INNER_TOP - PILLAR_INNER_BOTTOM)
}

/// Two counter-clockwise triangles of a convex quad whose corners are given counter-clockwise.
fn quad(corners: [([f32; 2], [f32; 4]); 4]) -> [CockpitVertex; 6] {
    let vertex = |i: usize| CockpitVertex { position: corners[i].0, color: corners[i].1 };
    [vertex(0), vertex(1), vertex(2), vertex(0), vertex(2), vertex(3)]
}

/// The opaque cabin as a non-indexed triangle list, counter-clockwise in NDC (y up).
pub fn cabin_triangles() -> Vec<CockpitVertex> {
    let (lo, hi) = (PILLAR_INNER_BOTTOM, PILLAR_INNER_TOP);
    let c = CABIN_COLOR;
    let dashboard = quad([
        ([-1.0, -1.0], DASHBOARD_SHADOW),
        ([1.0, -1.0], DASHBOARD_SHADOW),
        ([1.0, DASHBOARD_TOP], c),
        ([-1.0, DASHBOARD_TOP], c),
    ]);
    let left_pillar = quad([
        ([-1.0, DASHBOARD_TOP], c),
        ([-lo, DASHBOARD_TOP], c),
        ([-hi, ROOF_BOTTOM], c),
        ([-1.0, ROOF_BOTTOM], c),
    ]);
    let right_pillar =
        quad([([lo, DASHBOARD_TOP], c), ([1.0, DASHBOARD_TOP], c), ([1.0, ROOF_BOTTOM], c), ([hi, ROOF_BOTTOM], c)]);
    let roof = quad([([-1.0, ROOF_BOTTOM], c), ([1.0, ROOF_BOTTOM], c), ([1.0, 1.0], c), ([-1.0, 1.0], c)]);
    [dashboard, left_pillar, right_pillar, roof].concat()
}

/// The windshield's tinted band at the top of the glass, between the pillars and under the roof,
/// as a non-indexed counter-clockwise triangle list; its alpha fades from [`TINT_ALPHA`] at the
/// roof to 0 at [`TINT_BOTTOM`]. The clear glass below it would blend with alpha 0 and change
/// nothing, so it is not drawn: blending is the costliest per-pixel work of the driver view.
pub fn windshield_triangles() -> Vec<CockpitVertex> {
    let [r, g, b] = TINT_COLOR;
    let clear = [r, g, b, 0.0];
    let tinted = [r, g, b, TINT_ALPHA];
    let band = pillar_inner_x(TINT_BOTTOM);
    quad([
        ([-band, TINT_BOTTOM], clear),
        ([band, TINT_BOTTOM], clear),
        ([PILLAR_INNER_TOP, ROOF_BOTTOM], tinted),
        ([-PILLAR_INNER_TOP, ROOF_BOTTOM], tinted),
    ])
    .to_vec()
}
