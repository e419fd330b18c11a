//! The sun's light cameras for shadow maps (book §8.2–8.3), as plain matrices: the book's one
//! camera around the whole scene, cascades fitted to slices of the view frustum, and a camera
//! fitted around one object (the car). Every camera is orthographic with depth 0 at the plane
//! nearest the sun and 1 at the farthest, and maps world space to shadow-map coordinates:
//! s, t in 0…1 with t down, as WebGPU addresses textures (the book's `· 0.5 + 0.5` on all three
//! axes is OpenGL's; spec §1.10 PORT).

use glam::{Mat4, Vec2, Vec3};

use crate::race::Aabb;

/// A light camera: world space to shadow-map coordinates (s, t, depth).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightCamera {
    /// World to clip space of the shadow pass (x, y in −1…1, y up; depth 0…1).
    pub view_proj: Mat4,
    /// Metres a texel of a `size`² map covers.
    pub texel: f32,
    /// Metres from depth 0 to depth 1.
    pub depth_range: f32,
    /// Where the camera's square is centred, in the light's frame (metres across the light).
    pub centre: Vec2,
    /// Half the side of the square, metres.
    pub half_side: f32,
    /// The share of its layer's side its map takes, from the top-left corner (1: the whole
    /// layer). Map coordinates of what it sees land in 0…extent; the rest of the layer is not
    /// its, and neither its pass nor a lookup touches it.
    pub extent: f32,
}

/// Clip space of the shadow pass to shadow-map coordinates: s = x/2 + 1/2, t = −y/2 + 1/2, the
/// depth as it is (WebGPU's texture v points down and its clip depth is already 0…1).
pub const CLIP_TO_MAP: Mat4 = Mat4::from_cols_array(&[
    0.5, 0.0, 0.0, 0.0, //
    0.0, -0.5, 0.0, 0.0, //
    0.0, 0.0, 1.0, 0.0, //
    0.5, 0.5, 0.0, 1.0,
]);

impl LightCamera {
    /// World space to shadow-map coordinates (s, t, depth).
    pub fn to_map(&self) -> Mat4 {
        CLIP_TO_MAP * self.view_proj
    }

    /// Every camera of one sun is `light_rotation(sun)` followed by a scale and an offset per
    /// axis: a point of the light's frame maps to its coordinates times `scale` plus `offset`.
    /// So a shader turns a point into the light's frame once, and each layer costs it a
    /// multiply-add per axis in place of a matrix.
    pub fn frame_to_map(&self, towards_sun: Vec3) -> (Vec3, Vec3) {
        let affine = self.to_map() * light_rotation(towards_sun).transpose();
        (Vec3::new(affine.x_axis.x, affine.y_axis.y, affine.z_axis.z), affine.w_axis.truncate())
    }
}

/// The light's frame at the world origin (book §8.2.1.1): its z axis towards the sun, its x axis
/// the cross product of z with the world axis along which z is smallest (book §4.5.1.1), so the
/// frame is defined for every direction, the zenith included. Returns world to light space.
pub fn light_rotation(towards_sun: Vec3) -> Mat4 {
    let z = towards_sun.normalize_or(Vec3::Y);
    let a = z.abs();
    let axis = if a.x <= a.y && a.x <= a.z {
        Vec3::X
    } else if a.y <= a.z {
        Vec3::Y
    } else {
        Vec3::Z
    };
    let x = axis.cross(z).normalize();
    let y = z.cross(x);
    Mat4::from_cols(x.extend(0.0), y.extend(0.0), z.extend(0.0), glam::Vec4::W).transpose()
}

/// An orthographic camera of the light's rotation, its square centred at `centre` (light x, y)
/// with half side `half_side`, depths from `near` to `far` metres along the light (towards the
/// ground: light-space −z).
fn ortho(rotation: Mat4, centre: Vec2, half_side: f32, near: f32, far: f32, size: u32) -> LightCamera {
    let projection = glam::camera::rh::proj::directx::orthographic(
        centre.x - half_side,
        centre.x + half_side,
        centre.y - half_side,
        centre.y + half_side,
        near,
        far,
    );
    LightCamera {
        view_proj: projection * rotation,
        texel: 2.0 * half_side / size.max(1) as f32,
        depth_range: far - near,
        centre,
        half_side,
        extent: 1.0,
    }
}

/// The depths (metres along the light, light-space −z) of a box's corners: their least and most.
fn depth_span(rotation: Mat4, bounds: &Aabb) -> (f32, f32) {
    bounds.corners().iter().fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), &p| {
        let depth = -rotation.transform_point3(p).z;
        (lo.min(depth), hi.max(depth))
    })
}

/// The book's sun camera (book §8.2.1.1, its client §8.3): the light's frame at the centre of
/// the scene's box enlarged by 1 % (as the client does), an orthographic box whose every side is
/// the box's diagonal, so the whole scene is in view whatever the sun's direction.
pub fn book_sun_camera(towards_sun: Vec3, scene: &Aabb, size: u32) -> LightCamera {
    let grown = Aabb { min: scene.min - 0.005 * scene.size(), max: scene.max + 0.005 * scene.size() };
    let diagonal = grown.size().length().max(1e-3);
    let rotation = light_rotation(towards_sun);
    let centre = rotation.transform_point3(grown.center());
    // Depth measured from the centre: −z, half a diagonal either way.
    let near = -centre.z - diagonal / 2.0;
    ortho(rotation, centre.truncate(), diagonal / 2.0, near, near + diagonal, size)
}

/// The practical split scheme (Zhang et al., parallel-split shadow maps): each split distance
/// `lambda` of the way from the uniform split to the logarithmic one. Returns `count + 1`
/// distances from `near` to `far`.
pub fn cascade_splits(near: f32, far: f32, count: u32, lambda: f32) -> Vec<f32> {
    let near = near.max(1e-4);
    let far = far.max(near * 1.001);
    let count = count.max(1);
    (0..=count)
        .map(|i| {
            let t = i as f32 / count as f32;
            let logarithmic = near * (far / near).powf(t);
            let uniform = near + (far - near) * t;
            match i {
                0 => near,
                i if i == count => far,
                _ => lambda * logarithmic + (1.0 - lambda) * uniform,
            }
        })
        .collect()
}

/// The corners of a view frustum between distances `from` and `to` along its edges, given its
/// four near corners and four far corners (as `frustum_corners` returns them) and its near and far
/// distances: a frustum edge runs linearly in view depth.
pub fn frustum_slice(corners: &[Vec3; 8], near: f32, far: f32, from: f32, to: f32) -> [Vec3; 8] {
    let at = |d: f32| ((d - near) / (far - near)).clamp(0.0, 1.0);
    let (a, b) = (at(from), at(to));
    std::array::from_fn(|i| {
        let (n, f) = (corners[i % 4], corners[4 + i % 4]);
        n.lerp(f, if i < 4 { a } else { b })
    })
}

/// A view's frustum in world space: the four near corners, then the four far ones, from the
/// inverse of its world-to-clip matrix and its depth convention.
pub fn frustum_corners(view_proj: Mat4, reversed_z: bool) -> [Vec3; 8] {
    let inverse = view_proj.inverse();
    let (near, far) = if reversed_z { (1.0, 0.0) } else { (0.0, 1.0) };
    std::array::from_fn(|i| {
        let z = if i < 4 { near } else { far };
        let (x, y) = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)][i % 4];
        inverse.project_point3(Vec3::new(x, y, z))
    })
}

/// The sphere around a frustum slice: its corners' centroid and the farthest corner's distance,
/// which do not change as the camera turns (a cascade fitted to it keeps its texel size).
pub fn bounding_sphere(corners: &[Vec3; 8]) -> (Vec3, f32) {
    let centre = corners.iter().copied().sum::<Vec3>() / 8.0;
    let radius = corners.iter().map(|c| c.distance(centre)).fold(0.0, f32::max);
    (centre, radius)
}

/// A cascade for the sphere (`centre`, `radius`): the light's square around it grown by `margin`
/// (a fraction of the radius: the slack the camera may move before the cascade is fitted again),
/// its centre snapped to the texel grid of a `size`² map so that a refit moves the map by whole
/// texels and static shadows do not shimmer; depths span `casters`, so everything between the
/// sun and the slice casts.
pub fn fit_cascade(
    towards_sun: Vec3,
    centre: Vec3,
    radius: f32,
    margin: f32,
    casters: &Aabb,
    size: u32,
) -> LightCamera {
    let rotation = light_rotation(towards_sun);
    let half_side = (radius * (1.0 + margin)).max(1e-3);
    let texel = 2.0 * half_side / size.max(1) as f32;
    let light = rotation.transform_point3(centre).truncate();
    let snapped = (light / texel).round() * texel;
    let (near, far) = depth_span(rotation, casters);
    let pad = 1e-3 * (far - near).max(1.0);
    ortho(rotation, snapped, half_side, near - pad, far + pad, size)
}

/// Whether `camera` (a cascade of the same light) still covers the sphere (`centre`, `radius`):
/// the sphere's square across the light lies inside the camera's.
pub fn covers(camera: &LightCamera, towards_sun: Vec3, centre: Vec3, radius: f32) -> bool {
    let light = light_rotation(towards_sun).transform_point3(centre).truncate();
    let reach = (light - camera.centre).abs() + Vec2::splat(radius);
    reach.max_element() <= camera.half_side
}

/// A camera fitted around `object` (world space, the car): its square just holds the object's
/// corners and `pad_texels` texels more each side (a filter's reach), its depths span the object
/// alone, so the map spends every texel and every depth step on it.
pub fn fit_around(towards_sun: Vec3, object: &Aabb, size: u32, pad_texels: f32) -> LightCamera {
    let rotation = light_rotation(towards_sun);
    let (lo, hi) =
        object.corners().iter().fold((Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)), |(lo, hi), &p| {
            let q = rotation.transform_point3(p).truncate();
            (lo.min(q), hi.max(q))
        });
    let half = ((hi - lo).max_element() / 2.0).max(1e-3);
    let half_side = half * size as f32 / (size as f32 - 2.0 * pad_texels).max(1.0);
    let (near, far) = depth_span(rotation, object);
    let pad = 1e-3 * (far - near).max(1.0);
    ortho(rotation, (lo + hi) / 2.0, half_side, near - pad, far + pad, size)
}

/// `fit_around` into the top-left `used`² texels of a `size`² layer: the object's map takes
/// only the texels it needs (the car: a centimetre each at 512²), and rendering and clearing it
/// touch only those. Map coordinates land in 0…`extent`, `used`/`size`.
pub fn fit_around_in_corner(towards_sun: Vec3, object: &Aabb, size: u32, used: u32, pad_texels: f32) -> LightCamera {
    let used = used.clamp(1, size.max(1));
    let camera = fit_around(towards_sun, object, used, pad_texels);
    let k = used as f32 / size.max(1) as f32;
    let corner = Mat4::from_translation(Vec3::new(k - 1.0, 1.0 - k, 0.0)) * Mat4::from_scale(Vec3::new(k, k, 1.0));
    LightCamera { view_proj: corner * camera.view_proj, extent: k, ..camera }
}

/// Where a local light's perspective shadow maps start and end: 5 cm from the lamp (nothing
/// nearer casts), and at its range.
pub const LOCAL_NEAR: f32 = 0.05;

/// A local light's perspective shadow camera (book §8.2's light camera for a spot): from
/// `position` along `direction`, a square frustum whose half-angle is `half_angle` (at most 80°,
/// a cone wider than that is cut), depth 0 at `LOCAL_NEAR` and 1 at `range`. World to clip space.
pub fn spot_camera(position: Vec3, direction: Vec3, half_angle: f32, range: f32) -> Mat4 {
    let forward = direction.normalize_or(Vec3::NEG_Z);
    let up = if forward.y.abs() > 0.99 { Vec3::Z } else { Vec3::Y };
    let view = glam::camera::rh::view::look_to_mat4(position, forward, up);
    let fov = 2.0 * half_angle.clamp(1e-3, 80f32.to_radians());
    glam::camera::rh::proj::directx::perspective(fov, 1.0, LOCAL_NEAR, range.max(2.0 * LOCAL_NEAR)) * view
}

/// The six 90° cameras of a point light's cube map (book §7.7.2's faces), in wgpu's face order
/// (+X, −X, +Y, −Y, +Z, −Z): the face of a direction is its largest component's
/// (`cube_face`). Kept as six layers of a 2D array, each looked up through its own camera.
pub fn cube_cameras(position: Vec3, range: f32) -> [Mat4; 6] {
    let axes = [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z];
    axes.map(|axis| spot_camera(position, axis, std::f32::consts::FRAC_PI_4, range))
}

/// The face of a cube map that direction `d` falls in: its largest component's axis and sign.
pub fn cube_face(d: Vec3) -> u32 {
    let a = d.abs();
    if a.x >= a.y && a.x >= a.z {
        if d.x >= 0.0 { 0 } else { 1 }
    } else if a.y >= a.z {
        if d.y >= 0.0 { 2 } else { 3 }
    } else if d.z >= 0.0 {
        4
    } else {
        5
    }
}

/// The book's RGBA8 depth packing (book §8.3.1, eq. 8.1–8.2) with its erratum fixed (spec §4.4):
/// the digits are base 255, since an 8-bit channel stores round(x · 255). `d` in 0…1; 1 packs to
/// (1, 1, 1, 1), the cleared map's value. What shadow_packing.wgsl computes, in f64.
pub fn pack_depth(d: f64) -> [f64; 4] {
    if d >= 1.0 {
        return [1.0; 4];
    }
    let d = d.max(0.0);
    // Each channel holds one base-255 digit: channel k the k-th after the point.
    let mut rest = d;
    std::array::from_fn(|_| {
        let digit = (rest * 255.0).floor().min(254.0);
        rest = rest * 255.0 - digit;
        digit / 255.0
    })
}

/// The depth four stored channels stand for: the digits' sum, base 255.
pub fn unpack_depth(channels: [f64; 4]) -> f64 {
    if channels.iter().all(|&c| c >= 1.0) {
        return 1.0;
    }
    channels.iter().enumerate().map(|(k, &c)| c * 255.0 / 255f64.powi(k as i32 + 1)).sum()
}

/// The book's own packing (base 256 written through the × 255 store), kept to measure its error:
/// `unpack(store(pack(d)))` as its client computes it.
pub fn book_round_trip(d: f64) -> f64 {
    if d >= 1.0 {
        return 1.0;
    }
    let fract = |x: f64| x - x.floor();
    let shifted = [fract(d), fract(d * 256.0), fract(d * 65536.0), fract(d * 16_777_216.0)];
    let mut digits = shifted;
    for k in 0..3 {
        digits[k] -= shifted[k + 1] / 256.0;
    }
    let stored = digits.map(|c| (c * 255.0).round() / 255.0);
    stored[0] + stored[1] / 256.0 + stored[2] / 65536.0 + stored[3] / 16_777_216.0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A spot's axis lands at the map's centre and depth grows along it from 0 at the near
    /// plane to 1 at the range; every direction lands inside its cube face's frustum.
    #[test]
    fn local_cameras_see_what_their_light_reaches() {
        let position = Vec3::new(3.0, 1.0, -2.0);
        let direction = Vec3::new(0.2, -0.3, -1.0).normalize();
        let camera = spot_camera(position, direction, 20f32.to_radians(), 30.0);
        let centre = camera.project_point3(position + direction * 10.0);
        assert!(centre.truncate().length() < 1e-4, "{centre}");
        let depths: Vec<f32> =
            [LOCAL_NEAR, 1.0, 10.0, 30.0].iter().map(|&d| camera.project_point3(position + direction * d).z).collect();
        assert!((depths[0]).abs() < 1e-4 && (depths[3] - 1.0).abs() < 1e-4, "{depths:?}");
        assert!(depths.windows(2).all(|w| w[0] < w[1]), "{depths:?}");
        // Straight down works too.
        let down = spot_camera(position, Vec3::NEG_Y, 0.5, 10.0).project_point3(position - Vec3::Y * 5.0);
        assert!(down.truncate().length() < 1e-4 && down.is_finite());
        let cameras = cube_cameras(position, 30.0);
        for d in
            [Vec3::X, Vec3::new(-0.3, 0.9, 0.2), Vec3::new(0.5, -0.5, 0.49), Vec3::new(-1.0, 1.0, 1.0), Vec3::NEG_Z]
        {
            let point = position + d.normalize() * 7.0;
            let m = cameras[cube_face(d) as usize].project_point3(point);
            assert!(m.x.abs() <= 1.0 + 1e-5 && m.y.abs() <= 1.0 + 1e-5 && (0.0..=1.0).contains(&m.z), "{d}: {m}");
        }
    }

    fn race_box() -> Aabb {
        Aabb { min: Vec3::new(-100.0, 0.0, -100.0), max: Vec3::new(100.0, 10.0, 100.0) }
    }

    fn map(camera: &LightCamera, p: Vec3) -> Vec3 {
        camera.to_map().project_point3(p)
    }

    /// The light frame is a rotation with z towards the sun for every direction, the zenith and
    /// the three axes included.
    #[test]
    fn the_light_frame_is_a_rotation_towards_the_sun() {
        for d in [
            Vec3::Y,
            -Vec3::Y,
            Vec3::X,
            Vec3::Z,
            Vec3::new(0.4, 1.0, 0.6),
            Vec3::new(2.4, 1.0, 0.0),
            Vec3::new(1.0, 1e-4, 0.0),
        ] {
            let r = light_rotation(d);
            assert!((r.determinant() - 1.0).abs() < 1e-5, "{d}");
            let z = r.transform_vector3(d.normalize());
            assert!(z.distance(Vec3::Z) < 1e-5, "{d}: {z}");
        }
    }

    /// Every camera of a sun (the book's, a cascade, the car's) is the light's frame, then a
    /// scale and an offset per axis.
    #[test]
    fn every_sun_camera_is_the_light_frame_scaled_and_offset() {
        let car = Aabb { min: Vec3::new(10.0, 0.0, -3.0), max: Vec3::new(12.0, 1.5, 1.0) };
        for d in [Vec3::new(0.4, 1.0, 0.6), Vec3::new(2.4, 1.0, 0.0), Vec3::Y, Vec3::new(1.0, 0.0087, 0.0)] {
            let cameras = [
                book_sun_camera(d, &race_box(), 4096),
                fit_cascade(d, Vec3::new(5.0, 2.0, -8.0), 30.0, 0.2, &race_box(), 2048),
                fit_around(d, &car, 2048, 3.0),
            ];
            let rotation = light_rotation(d);
            for camera in cameras {
                let (scale, offset) = camera.frame_to_map(d);
                for p in [Vec3::ZERO, Vec3::new(90.0, 7.0, -60.0), car.center(), Vec3::new(-100.0, 10.0, 100.0)] {
                    let direct = map(&camera, p);
                    let shared = rotation.transform_point3(p) * scale + offset;
                    // To f32 rounding, however far outside the map.
                    let within = 1e-6 * direct.length().max(1.0);
                    assert!(direct.distance(shared) < within, "{d}, {p}: {direct} against {shared}");
                }
            }
        }
    }

    /// The book's camera sees the whole scene box whatever the sun: every corner maps inside the
    /// map and between its depths; a point nearer the sun maps to a smaller depth.
    #[test]
    fn the_book_camera_holds_the_scene() {
        for d in [Vec3::new(0.4, 1.0, 0.6), Vec3::new(2.4, 1.0, 0.0), Vec3::Y, Vec3::new(1.0, 0.0087, 0.0)] {
            let camera = book_sun_camera(d, &race_box(), 4096);
            for corner in race_box().corners() {
                let m = map(&camera, corner);
                assert!(m.cmpge(Vec3::ZERO).all() && m.cmple(Vec3::ONE).all(), "{d}: {corner} maps to {m}");
            }
            let p = Vec3::new(3.0, 2.0, -5.0);
            assert!(map(&camera, p + d.normalize()).z < map(&camera, p).z);
            // Every side is the diagonal: 283.9 m for the book's box enlarged by 1 %.
            assert!((camera.depth_range - 2.0 * camera.half_side).abs() < 1e-3);
            assert!((camera.depth_range - race_box().size().length() * 1.01).abs() < 0.01, "{}", camera.depth_range);
        }
    }

    /// WebGPU's texture coordinates: s grows with light x, t with light −y.
    #[test]
    fn map_coordinates_put_t_down() {
        let camera = book_sun_camera(Vec3::Y, &race_box(), 512);
        let centre = race_box().center();
        let r = light_rotation(Vec3::Y);
        let (x, y) = (r.row(0).truncate(), r.row(1).truncate());
        assert!(map(&camera, centre + x).x > map(&camera, centre).x);
        assert!(map(&camera, centre + y).y < map(&camera, centre).y);
        assert!((map(&camera, centre).truncate() - Vec2::splat(0.5)).length() < 1e-5);
    }

    #[test]
    fn splits_run_from_near_to_far_between_uniform_and_logarithmic() {
        let splits = cascade_splits(0.1, 300.0, 4, 0.75);
        assert_eq!(splits.len(), 5);
        assert_eq!((splits[0], splits[4]), (0.1, 300.0));
        assert!(splits.windows(2).all(|w| w[0] < w[1]), "{splits:?}");
        for (i, &s) in splits.iter().enumerate().skip(1).take(3) {
            let t = i as f32 / 4.0;
            let (log, uniform) = (0.1 * 3000f32.powf(t), 0.1 + 299.9 * t);
            assert!(s > log && s < uniform, "{i}: {s} not between {log} and {uniform}");
        }
        assert_eq!(cascade_splits(1.0, 1.0, 1, 0.5).len(), 2, "a degenerate range still splits");
    }

    /// A slice's corners lie inside the cascade fitted to its sphere, within the map's square and
    /// depths when the casters' box holds them.
    #[test]
    fn a_cascade_holds_its_slice() {
        let view = glam::camera::rh::proj::directx::perspective(0.8, 16.0 / 9.0, 0.1, 300.0)
            * glam::camera::rh::view::look_at_mat4(Vec3::new(3.0, 2.0, 5.0), Vec3::new(20.0, 0.0, -30.0), Vec3::Y);
        let corners = frustum_corners(view, false);
        let splits = cascade_splits(0.1, 300.0, 3, 0.75);
        for pair in splits.windows(2) {
            let slice = frustum_slice(&corners, 0.1, 300.0, pair[0], pair[1]);
            let (centre, radius) = bounding_sphere(&slice);
            let sun = Vec3::new(0.4, 1.0, 0.6);
            let camera = fit_cascade(
                sun,
                centre,
                radius,
                0.2,
                &Aabb { min: Vec3::splat(-400.0), max: Vec3::splat(400.0) },
                2048,
            );
            assert!(covers(&camera, sun, centre, radius));
            for c in slice {
                let m = map(&camera, c);
                assert!(m.cmpge(Vec3::ZERO).all() && m.cmple(Vec3::ONE).all(), "{c} maps to {m}");
            }
        }
    }

    /// Moving the sphere by less than a texel leaves the cascade where it is or moves it by a
    /// whole texel: a static caster lands on the same texels.
    #[test]
    fn cascades_snap_to_whole_texels() {
        let sun = Vec3::new(0.4, 1.0, 0.6);
        let casters = race_box();
        let a = fit_cascade(sun, Vec3::new(10.0, 0.0, 5.0), 20.0, 0.25, &casters, 1024);
        for step in [0.001, 0.013, 0.2, 1.7, 13.1] {
            let b = fit_cascade(sun, Vec3::new(10.0 + step, 0.0, 5.0 - step), 20.0, 0.25, &casters, 1024);
            assert_eq!(a.texel, b.texel);
            let moved = (b.centre - a.centre) / a.texel;
            assert!((moved - moved.round()).abs().max_element() < 1e-2, "{step}: moved {moved} texels");
            // A world point's texel coordinates differ by whole texels.
            let p = Vec3::new(7.3, 4.1, -2.2);
            let shift = (map(&b, p) - map(&a, p)).truncate() * 1024.0;
            assert!((shift - shift.round()).abs().max_element() < 0.02, "{step}: {shift}");
        }
    }

    #[test]
    fn a_cascade_stops_covering_once_the_sphere_leaves_its_margin() {
        let sun = Vec3::new(0.4, 1.0, 0.6);
        let camera = fit_cascade(sun, Vec3::ZERO, 10.0, 0.25, &race_box(), 1024);
        assert!(covers(&camera, sun, Vec3::new(1.0, 0.0, 1.0), 10.0));
        assert!(!covers(&camera, sun, Vec3::new(5.0, 0.0, 5.0), 10.0));
        assert!(!covers(&camera, sun, Vec3::ZERO, 13.0), "a larger sphere");
    }

    #[test]
    fn the_car_camera_just_holds_the_car() {
        let car = Aabb { min: Vec3::new(-1.0, 0.0, -2.2), max: Vec3::new(1.0, 1.4, 2.2) };
        let camera = fit_around(Vec3::new(0.4, 1.0, 0.6), &car, 512, 4.0);
        let mut lo = Vec3::splat(1.0);
        let mut hi = Vec3::ZERO;
        for c in car.corners() {
            let m = map(&camera, c);
            (lo, hi) = (lo.min(m), hi.max(m));
        }
        assert!(lo.cmpge(Vec3::ZERO).all() && hi.cmple(Vec3::ONE).all(), "{lo} {hi}");
        let pad = 4.0 / 512.0;
        assert!((lo.x.min(lo.y) - pad).abs() < 1e-3 || (1.0 - hi.x.max(hi.y) - pad).abs() < 1e-3, "{lo} {hi}");
        assert!(camera.depth_range < 6.0, "{}", camera.depth_range);
        // In the corner of a larger layer: the same texels, a quarter of the coordinates.
        let corner = fit_around_in_corner(Vec3::new(0.4, 1.0, 0.6), &car, 2048, 512, 4.0);
        assert_eq!(corner.texel, camera.texel);
        assert_eq!((camera.extent, corner.extent), (1.0, 0.25));
        for c in car.corners() {
            let (m, n) = (map(&camera, c), map(&corner, c));
            assert!((n.truncate() - m.truncate() * 0.25).abs().max_element() < 1e-5 && (n.z - m.z).abs() < 1e-6);
        }
    }

    /// Spec §4.4: the book's base-256 digits through an 8-bit store lose everything past about
    /// 8 bits (worst 0.0020 here, 1/510); base-255 digits keep 32 bits (f64 here; f32 on the GPU
    /// keeps ~1e-7).
    #[test]
    fn base_255_digits_survive_the_8_bit_store() {
        let store = |c: [f64; 4]| c.map(|x| (x * 255.0).round() / 255.0);
        let (mut ours, mut book) = (0f64, 0f64);
        for i in 0..=200_000 {
            let d = i as f64 / 200_000.0;
            ours = ours.max((unpack_depth(store(pack_depth(d))) - d).abs());
            book = book.max((book_round_trip(d) - d).abs());
        }
        assert!(ours < 1e-9, "{ours}");
        assert!(book > 1e-3, "{book}");
        assert_eq!(pack_depth(1.0), [1.0; 4]);
        assert_eq!(unpack_depth(store(pack_depth(1.0))), 1.0);
        assert_eq!(unpack_depth(store(pack_depth(0.0))), 0.0);
    }
}
