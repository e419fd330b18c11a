//! Depth precision, measured on the GPU (book §5.2): for standard and reversed-Z projections
//! with 24-bit fixed-point and 32-bit float depth, the smallest separation two surfaces need at
//! 1, 10, 100 and 1000 m to be told apart, with the near plane at 0.1 m.

use glam::{Mat4, Vec2, Vec3};
use nvmc_core::offscreen::OffscreenTarget;
use nvmc_core::{DepthPrecision, FrameState, Gpu, RenderSettings, Renderer};
use nvmc_scene::camera::{CameraKind, Projection};
use nvmc_scene::mesh::Mesh;
use nvmc_scene::world::{Drawable, Part};

const NEAR: f32 = 0.1;
const FAR: f32 = 2000.0;
const DISTANCES: [f32; 4] = [1.0, 10.0, 100.0, 1000.0];

/// A square facing +z, far larger than any view of it.
fn wall(part: Part) -> Drawable {
    let s = 1.0e4;
    Drawable {
        part,
        mesh: Mesh {
            positions: vec![Vec3::new(-s, -s, 0.0), Vec3::new(s, -s, 0.0), Vec3::new(s, s, 0.0), Vec3::new(-s, s, 0.0)],
            normals: vec![Vec3::Z; 4],
            uvs: vec![Vec2::ZERO; 4],
            indices: vec![0, 1, 2, 0, 2, 3],
        },
    }
}

struct Bench {
    gpu: Gpu,
    renderer: Renderer,
    target: OffscreenTarget,
}

impl Bench {
    fn new() -> Bench {
        let gpu = Gpu::headless().expect("a GPU (lavapipe in CI)");
        // The far wall is drawn first (world mesh), the near one second (placed like a car), so
        // the near wall shows only if its depth is strictly nearer after quantisation.
        let renderer = Renderer::new(&gpu, &[wall(Part::Ground)], &[wall(Part::CarBody)]);
        let target = OffscreenTarget::new(&gpu, 4, 4);
        Bench { gpu, renderer, target }
    }

    /// Whether a wall at `distance` is seen in front of one at `distance + gap`.
    fn told_apart(&mut self, depth: DepthPrecision, reversed_z: bool, distance: f32, gap: f32) -> bool {
        let settings = RenderSettings { width: 4, height: 4, msaa: 1, depth, reversed_z, edges: false };
        let plan = self.renderer.plan(CameraKind::Chase, &settings, nvmc_core::offscreen::FORMAT);
        let projection = Projection::Perspective { fov_y: 45f32.to_radians(), near: NEAR, far: FAR };
        let view = Mat4::from_translation(Vec3::new(0.0, 0.0, -(distance + gap)));
        let frame = FrameState {
            view_proj: projection.matrix(1.0, reversed_z) * view,
            car_frame: Mat4::from_translation(Vec3::new(0.0, 0.0, gap)),
        };
        let image = self.target.render(&self.gpu, &mut self.renderer, &plan, &frame).expect("render");
        let centre = &image.rgba[(2 * 4 + 2) * 4..][..4];
        centre[0] > 2 * centre[1].max(1) // the car body is red, the ground green
    }

    /// The smallest gap that is told apart wherever the near surface falls within a depth
    /// step: bisection on a log scale, at several near distances just beyond `distance`,
    /// keeping the largest (a single position only measures its distance to the next step).
    fn resolution(&mut self, depth: DepthPrecision, reversed_z: bool, distance: f32) -> f32 {
        (0..JITTERED_POSITIONS)
            .map(|j| {
                let near_surface = distance * (1.0 + 0.0137 * j as f32);
                let (mut lo, mut hi) = (1e-10f32 * distance, distance);
                assert!(
                    self.told_apart(depth, reversed_z, near_surface, hi),
                    "a gap as large as the distance must show"
                );
                for _ in 0..36 {
                    let mid = (lo * hi).sqrt();
                    if self.told_apart(depth, reversed_z, near_surface, mid) {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                hi
            })
            .fold(0.0, f32::max)
    }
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
    let mut bench = Bench::new();
    let configs = [
        ("standard, 24-bit", DepthPrecision::Fixed24, false),
        ("standard, f32", DepthPrecision::Float32, false),
        ("reversed, 24-bit", DepthPrecision::Fixed24, true),
        ("reversed, f32", DepthPrecision::Float32, true),
    ];
    let mut table = Vec::new();
    for (name, depth, reversed) in configs {
        let row: Vec<f32> = DISTANCES.iter().map(|&d| bench.resolution(depth, reversed, d)).collect();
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
