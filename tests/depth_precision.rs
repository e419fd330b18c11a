//! Depth precision, measured on the GPU (book §5.2): for standard and reversed-Z projections
//! with 24-bit fixed-point and 32-bit float depth, the smallest separation two surfaces need at
//! 1, 10, 100 and 1000 m to be told apart, with the near plane at 0.1 m.

use glam::{Mat4, Vec2, Vec3};
use nvmc_core::offscreen::OffscreenTarget;
use nvmc_core::plan::{Draw, MeshHandle};
use nvmc_core::{DepthPrecision, Gpu, RenderSettings, Renderer, View};
use nvmc_scene::camera::{CameraKind, Projection};
use nvmc_scene::mesh::Mesh;
use nvmc_scene::world::{Drawable, Part};

const NEAR: f32 = 0.1;
const FAR: f32 = 2000.0;
const DISTANCES: [f32; 4] = [1.0, 10.0, 100.0, 1000.0];

/// A square facing +z at view depth `z`, far larger than any view of it.
fn wall(part: Part, z: f32) -> Drawable {
    let s = 1.0e4;
    Drawable::new(
        part,
        Mesh {
            positions: vec![Vec3::new(-s, -s, z), Vec3::new(s, -s, z), Vec3::new(s, s, z), Vec3::new(-s, s, z)],
            normals: vec![Vec3::Z; 4],
            uvs: vec![Vec2::ZERO; 4],
            indices: vec![0, 1, 2, 0, 2, 3],
            ..Mesh::default()
        },
    )
}

/// Two walls seen from the origin along −z: the near one stored in its vertices at `near_wall`,
/// the far one placed by the car frame. Both reach the projection as plain view-space depths,
/// so their depths differ only by what the projection and the buffer do to the gap.
struct Walls {
    near_wall: f32,
    renderer: Renderer,
}

impl Walls {
    fn new(gpu: &Gpu, near_wall: f32) -> Walls {
        // The plan draws the car before the ground (front to back), so the far wall is the one
        // placed like a car: the near wall then shows only if its depth is strictly nearer
        // after quantisation.
        let renderer = Renderer::new(gpu, &[wall(Part::Ground, -near_wall)], &[wall(Part::CarBody, 0.0)]);
        Walls { near_wall, renderer }
    }

    /// Whether the near wall is seen in front of a far wall `gap` behind it.
    fn told_apart(
        &mut self,
        gpu: &Gpu,
        target: &OffscreenTarget,
        depth: DepthPrecision,
        reversed_z: bool,
        gap: f32,
    ) -> bool {
        let settings = RenderSettings {
            width: 4,
            height: 4,
            msaa: 1,
            depth,
            reversed_z,
            edges: false,
            lighting: None,
            texturing: None,
        };
        let projection = Projection::Perspective { fov_y: 45f32.to_radians(), near: NEAR, far: FAR };
        let far_wall = -(self.near_wall as f64 + gap as f64) as f32;
        let view = View {
            view_proj: projection.matrix(1.0, reversed_z),
            car_frame: Mat4::from_translation(Vec3::new(0.0, 0.0, far_wall)),
            eye: Vec3::ZERO,
        };
        let plan = self.renderer.plan(CameraKind::Chase, &view, &settings, nvmc_core::offscreen::FORMAT);
        assert!(
            matches!(
                plan.passes[0].draws[..],
                [Draw::Mesh { mesh: MeshHandle(1), .. }, Draw::Mesh { mesh: MeshHandle(0), .. }]
            ),
            "the far wall (mesh 1) must be drawn first: {:?}",
            plan.passes[0].draws
        );
        let image = target.render(gpu, &mut self.renderer, &plan).expect("render");
        let centre = &image.rgba[(2 * 4 + 2) * 4..][..4];
        centre[1] > 2 * centre[0].max(1) // the near wall is the green ground, the far one red
    }

    /// The smallest gap told apart, by bisection on a log scale.
    fn smallest_gap(&mut self, gpu: &Gpu, target: &OffscreenTarget, depth: DepthPrecision, reversed_z: bool) -> f32 {
        let (mut lo, mut hi) = (1e-10 * self.near_wall, self.near_wall);
        assert!(self.told_apart(gpu, target, depth, reversed_z, hi), "a gap as large as the distance must show");
        for _ in 0..36 {
            let mid = (lo * hi).sqrt();
            if self.told_apart(gpu, target, depth, reversed_z, mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        hi
    }
}

/// The smallest gap told apart wherever the near wall falls within a depth step: a single
/// position only measures its distance to the next step, so several positions just beyond
/// `distance` are tried and the largest gap kept.
fn resolution(
    gpu: &Gpu,
    walls: &mut [Walls],
    target: &OffscreenTarget,
    depth: DepthPrecision,
    reversed_z: bool,
) -> f32 {
    walls.iter_mut().map(|w| w.smallest_gap(gpu, target, depth, reversed_z)).fold(0.0, f32::max)
}

const JITTERED_POSITIONS: usize = 8;

/// What theory says: one step of the stored depth at `distance`, divided by how fast depth
/// changes with distance there. Fixed point steps by 1/(2^24 − 1) everywhere; a float steps by
/// its unit in the last place, which shrinks towards 0 — the near plane for standard Z, the far
/// plane for reversed-Z.
fn theory(depth: DepthPrecision, reversed_z: bool, distance: f32) -> f64 {
    let projection = Projection::Perspective { fov_y: 45f32.to_radians(), near: NEAR, far: FAR };
    let m = projection.matrix(1.0, reversed_z).as_dmat4();
    let stored = |d: f64| {
        let clip = m * glam::DVec4::new(0.0, 0.0, -d, 1.0);
        clip.z / clip.w
    };
    let d = distance as f64;
    let value = stored(d);
    let slope = ((stored(d * (1.0 + 1e-6)) - stored(d * (1.0 - 1e-6))) / (2e-6 * d)).abs();
    let step = match depth {
        DepthPrecision::Fixed24 => 1.0 / ((1u32 << 24) - 1) as f64,
        DepthPrecision::Float32 => {
            let v = value as f32;
            (f32::from_bits(v.to_bits() + 1) - v) as f64
        }
    };
    step / slope
}

#[test]
fn reversed_z_with_float_depth_wins_far_away() {
    let gpu = Gpu::headless().expect("a GPU (lavapipe in CI)");
    let target = OffscreenTarget::new(&gpu, 4, 4);
    let mut walls: Vec<Vec<Walls>> = DISTANCES
        .iter()
        .map(|&d| (0..JITTERED_POSITIONS).map(|j| Walls::new(&gpu, d * (1.0 + 0.0137 * j as f32))).collect())
        .collect();
    let configs = [
        ("standard, 24-bit", DepthPrecision::Fixed24, false),
        ("standard, f32", DepthPrecision::Float32, false),
        ("reversed, 24-bit", DepthPrecision::Fixed24, true),
        ("reversed, f32", DepthPrecision::Float32, true),
    ];
    let mut table = Vec::new();
    for (name, depth, reversed) in configs {
        let row: Vec<f32> = walls.iter_mut().map(|at| resolution(&gpu, at, &target, depth, reversed)).collect();
        println!("{name:>17}: {}", row.iter().map(|g| format!("{g:.3e} m")).collect::<Vec<_>>().join("  "));
        table.push(row);
    }
    for (config, (name, depth, reversed)) in configs.iter().enumerate() {
        for (i, &d) in DISTANCES.iter().enumerate() {
            let expected = theory(*depth, *reversed, d);
            let ratio = table[config][i] as f64 / expected;
            // One step, give or take the float step doubling within an octave and the jitter.
            assert!(
                (0.4..=2.5).contains(&ratio),
                "{name} at {d} m: measured {:e} m, theory {expected:e} m",
                table[config][i]
            );
        }
    }
    let [standard24, standard_f32, reversed24, reversed_f32] = [&table[0], &table[1], &table[2], &table[3]];
    // Far away reversed-Z with floats beats every other choice by orders of magnitude.
    for far in [2, 3] {
        let best_other = standard24[far].min(standard_f32[far]).min(reversed24[far]);
        assert!(
            reversed_f32[far] * 100.0 < best_other,
            "at {} m: {:e} vs {:e}",
            DISTANCES[far],
            reversed_f32[far],
            best_other
        );
    }
    // Fixed point loses precision with the square of the distance (book §5.2).
    assert!(standard24.windows(2).all(|w| w[1] > w[0] * 30.0), "{standard24:?}");
}
