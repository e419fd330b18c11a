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

    /// Bisection on a log scale for the smallest gap that is told apart.
    fn resolution(&mut self, depth: DepthPrecision, reversed_z: bool, distance: f32) -> f32 {
        let (mut lo, mut hi) = (1e-9f32 * distance, distance);
        assert!(self.told_apart(depth, reversed_z, distance, hi), "a gap as large as the distance must show");
        for _ in 0..40 {
            let mid = (lo * hi).sqrt();
            if self.told_apart(depth, reversed_z, distance, mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        hi
    }
}

/// Book §5.2: a B-bit fixed-point buffer resolves about d²(f−n)/(f·n·2^B) at distance d.
fn fixed_point_theory(distance: f32, bits: i32) -> f32 {
    distance * distance * (FAR - NEAR) / (FAR * NEAR * 2f32.powi(bits))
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
    let [standard24, standard_f32, reversed24, reversed_f32] = [&table[0], &table[1], &table[2], &table[3]];
    for (i, &d) in DISTANCES.iter().enumerate() {
        // Fixed point follows the book's d² law within a small factor, in either direction.
        let theory = fixed_point_theory(d, 24);
        for (name, measured) in [("standard 24-bit", standard24[i]), ("reversed 24-bit", reversed24[i])] {
            let ratio = measured / theory;
            assert!((0.25..=4.0).contains(&ratio), "{name} at {d} m: {measured:e} vs theory {theory:e}");
        }
        // Standard Z with floats crowds its values near 1, where a float is no finer than 24 bits.
        assert!(standard_f32[i] > theory / 4.0, "standard f32 at {d} m: {:e}", standard_f32[i]);
        // Reversed-Z with floats keeps a near-constant relative precision (about 2^-23 of d).
        assert!(reversed_f32[i] < d * 1e-5, "reversed f32 at {d} m: {:e}", reversed_f32[i]);
    }
    // Far away reversed-Z f32 beats every other choice by orders of magnitude.
    for far_index in [2, 3] {
        let best_other = standard24[far_index].min(standard_f32[far_index]).min(reversed24[far_index]);
        assert!(
            reversed_f32[far_index] * 100.0 < best_other,
            "at {} m reversed f32 {:e} vs {:e}",
            DISTANCES[far_index],
            reversed_f32[far_index],
            best_other
        );
    }
    // Precision falls with distance for fixed point (book §5.2: the d² law).
    assert!(standard24.windows(2).all(|w| w[1] > w[0] * 10.0), "{standard24:?}");
}
