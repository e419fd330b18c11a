//! Planar mirrors on the car (book §7.6): the rear-view mirror in the cabin and a wing mirror
//! outside. A mirror shows what a camera mirrored across its plane sees: the mirrored camera's
//! view is V' = V · R with R = M · Zm · M⁻¹ the reflection across the mirror's plane (M the
//! mirror's frame, Zm the flip of its z), the book's V' = M·Zm·M⁻¹·V written for view matrices
//! (the inverse of camera frames). R has determinant −1, so the mirrored camera sees every
//! triangle wound the other way round.
//!
//! `Mirror::view_proj` narrows that camera's window to the mirror as the main view sees it (the
//! texture holds the mirror and nothing else) and puts its near plane on the mirror's plane,
//! obliquely (Lengyel's oblique near plane): whatever lies between the mirrored eye and the
//! mirror, the car's own nose for a wing mirror, is clipped away.

use glam::{Mat4, Vec3, Vec4};

/// The closest an eye may be to a mirror's plane, metres, for the mirror to be drawn: nearer,
/// the mirror is seen edge on and shows nothing.
pub const MIN_EYE_DISTANCE: f32 = 1e-3;

/// A rectangular mirror fixed to the car.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mirror {
    /// Corners in car space, counter-clockwise seen from the side that reflects: bottom left,
    /// bottom right, top right, top left.
    pub corners: [Vec3; 4],
    /// In the cabin: seen from the driver's seat only, and reflecting the world without the car
    /// (the driver's view has none). Outside: seen from the other cameras, reflecting the car too.
    pub inside: bool,
    /// Width of the dark housing drawn round the glass, metres.
    pub rim: f32,
}

/// The rear-view mirror (GAP: the book gives no corners): 16 × 4.5 cm, 35 cm ahead of the
/// driver's eye (`camera::DRIVER_EYE`) just under the windshield's tinted band, tilted 2.5° down
/// so that the horizon behind runs across its upper part.
pub fn rear_view() -> Mirror {
    let tilt = 2.5f32.to_radians();
    Mirror::facing(Vec3::new(0.0, 1.118, -0.35), Vec3::new(0.0, -tilt.sin(), tilt.cos()), 0.08, 0.0225, true, 0.004)
}

/// The left wing mirror, 26 × 16 cm, beside the windshield's foot, facing back: the chase camera
/// sees it beside the cabin.
pub fn wing() -> Mirror {
    Mirror::facing(Vec3::new(-1.06, 1.04, -0.75), Vec3::Z, 0.13, 0.08, false, 0.012)
}

/// The mirrors of every car: a frame draws the first its camera sees.
pub fn car_mirrors() -> [Mirror; 2] {
    [rear_view(), wing()]
}

impl Mirror {
    /// A level rectangle centred on `center` whose reflecting side faces along the unit `normal`
    /// (never straight up or down), `half_width` across and `half_height` up.
    pub fn facing(center: Vec3, normal: Vec3, half_width: f32, half_height: f32, inside: bool, rim: f32) -> Mirror {
        let right = Vec3::Y.cross(normal).normalize();
        let up = normal.cross(right);
        let corner = |across: f32, along: f32| center + right * across + up * along;
        Mirror {
            corners: [
                corner(-half_width, -half_height),
                corner(half_width, -half_height),
                corner(half_width, half_height),
                corner(-half_width, half_height),
            ],
            inside,
            rim,
        }
    }

    /// The corners in world space for a car at `car_frame`.
    pub fn world_corners(&self, car_frame: Mat4) -> [Vec3; 4] {
        self.corners.map(|c| car_frame.transform_point3(c))
    }

    /// The mirror's frame M in world space: origin at the first corner, x along the bottom edge,
    /// y up the left edge, z = x × y out of the reflecting side (book §7.6).
    /// Built in car space, where the corners are near the origin and their differences exact
    /// to float precision, and made orthonormal (y = z × x), then carried by the car.
    pub fn frame(&self, car_frame: Mat4) -> Mat4 {
        car_frame * self.car_space_frame()
    }

    fn car_space_frame(&self) -> Mat4 {
        let [p0, p1, _, p3] = self.corners;
        let x = (p1 - p0).normalize();
        let z = x.cross(p3 - p0).normalize();
        Mat4::from_cols(x.extend(0.0), z.cross(x).extend(0.0), z.extend(0.0), p0.extend(1.0))
    }

    /// The reflection across the mirror's plane in world space, R = M · Zm · M⁻¹.
    pub fn reflection(&self, car_frame: Mat4) -> Mat4 {
        let local = self.car_space_frame();
        let flip = Mat4::from_scale(Vec3::new(1.0, 1.0, -1.0));
        car_frame * local * flip * crate::camera::rigid_inverse(local) * crate::camera::rigid_inverse(car_frame)
    }

    /// The mirror's plane in world space as (n, d) with n·p + d = 0 on it and n out of the
    /// reflecting side.
    pub fn plane(&self, car_frame: Mat4) -> Vec4 {
        let frame = self.frame(car_frame);
        let normal = frame.z_axis.truncate();
        normal.extend(-normal.dot(frame.w_axis.truncate()))
    }

    /// Whether `eye` is on the reflecting side, far enough from the plane to see the glass.
    pub fn faces(&self, eye: Vec3, car_frame: Mat4) -> bool {
        self.plane(car_frame).dot(eye.extend(1.0)) > MIN_EYE_DISTANCE
    }

    /// World to clip space of the mirrored camera of a view seen through `view_proj` from `eye`,
    /// in the same depth convention: the main view's projection with its window narrowed to the
    /// mirror's corners on screen (the whole window where a corner lies behind the eye) and its
    /// near plane moved onto the mirror's plane. None when the eye is not in front of the glass
    /// or the mirror lies off the screen.
    ///
    /// The mirror's texture coordinates of a point p on the glass are this matrix times p
    /// (x, y over w, as the mirrored camera saw p): projective, divided per fragment.
    pub fn view_proj(&self, view_proj: Mat4, eye: Vec3, car_frame: Mat4, reversed_z: bool) -> Option<Mat4> {
        if !self.faces(eye, car_frame) {
            return None;
        }
        let clip = self.world_corners(car_frame).map(|c| view_proj * c.extend(1.0));
        let (mut low, mut high) = (glam::Vec2::splat(-1.0), glam::Vec2::splat(1.0));
        if clip.iter().all(|c| c.w > 0.0) {
            let ndc = clip.map(|c| c.truncate().truncate() / c.w);
            let corner_low = ndc.iter().fold(glam::Vec2::INFINITY, |a, &b| a.min(b));
            let corner_high = ndc.iter().fold(glam::Vec2::NEG_INFINITY, |a, &b| a.max(b));
            (low, high) = (low.max(corner_low), high.min(corner_high));
        }
        let size = high - low;
        if size.x <= 0.0 || size.y <= 0.0 || !size.is_finite() {
            return None;
        }
        // The window [low, high] of NDC stretched to [−1, 1]: x' = (2x − (low + high)·w) / size.
        let centre = low + high;
        let window = Mat4::from_cols(
            Vec4::new(2.0 / size.x, 0.0, 0.0, 0.0),
            Vec4::new(0.0, 2.0 / size.y, 0.0, 0.0),
            Vec4::Z,
            Vec4::new(-centre.x / size.x, -centre.y / size.y, 0.0, 1.0),
        );
        let narrowed = window * view_proj;
        Some(oblique_near_plane(narrowed, -self.plane(car_frame), reversed_z) * self.reflection(car_frame))
    }
}

/// `view_proj` with its near plane replaced by `plane` (world space, (n, d), keeping the points
/// where n·p + d ≥ 0) and its far plane tilted to pass through the farthest corner of the view
/// volume on the kept side (Lengyel, "Oblique view frustum depth projection and clipping", for
/// depth in 0…1, and its mirror image for reversed Z). x, y and w are untouched, so the image is
/// the same; only depth and clipping change. Unchanged where the plane leaves no such corner.
pub fn oblique_near_plane(view_proj: Mat4, plane: Vec4, reversed_z: bool) -> Mat4 {
    // The plane in clip space: C_clip · (M p) = C · p.
    let clip_plane = view_proj.inverse().transpose() * plane;
    let sign = |v: f32| if v < 0.0 { -1.0 } else { 1.0 };
    let far_z = if reversed_z { 0.0 } else { 1.0 };
    let far_corner = Vec4::new(sign(clip_plane.x), sign(clip_plane.y), far_z, 1.0);
    let reach = clip_plane.dot(far_corner);
    if reach <= f32::EPSILON || !reach.is_finite() {
        return view_proj;
    }
    let scaled = clip_plane / reach;
    // Depth 0 (1 reversed) on the plane; 1 (0 reversed) at the far corner, where w = 1.
    let depth_row = if reversed_z { Vec4::W - scaled } else { scaled };
    let rows = Mat4::from_cols(Vec4::X, Vec4::Y, depth_row, Vec4::W).transpose();
    rows * view_proj
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::{self, Projection};

    fn car_frame() -> Mat4 {
        Mat4::from_translation(Vec3::new(12.0, 0.0, -40.0)) * Mat4::from_rotation_y(0.7)
    }

    fn driver_view_proj(car_frame: Mat4, reversed_z: bool) -> (Mat4, Vec3) {
        let view = camera::driver_view(car_frame);
        (view.projection.matrix(16.0 / 9.0, reversed_z) * view.view, view.eye)
    }

    /// The point `distance` beyond the centre of `mirror` along the driver's reflected sight line.
    fn along_the_reflected_ray(mirror: &Mirror, frame: Mat4, distance: f32) -> Vec3 {
        let [p0, _, p2, _] = mirror.world_corners(frame);
        let centre = (p0 + p2) / 2.0;
        let sight = (centre - frame.transform_point3(camera::DRIVER_EYE)).normalize();
        let normal = mirror.plane(frame).truncate();
        centre + (sight - 2.0 * sight.dot(normal) * normal) * distance
    }

    #[test]
    fn corners_wind_counter_clockwise_seen_from_the_front() {
        for mirror in car_mirrors() {
            let [p0, p1, p2, p3] = mirror.corners;
            let normal = (p1 - p0).cross(p3 - p0).normalize();
            let plane = mirror.plane(Mat4::IDENTITY);
            assert!((plane.truncate() - normal).length() < 1e-5);
            assert!(plane.dot(p2.extend(1.0)).abs() < 1e-6, "planar");
            assert!(((p1 - p0).dot(p3 - p0)).abs() < 1e-6, "rectangular");
        }
        assert!(rear_view().faces(camera::DRIVER_EYE, Mat4::IDENTITY));
        assert!(!rear_view().faces(Vec3::new(0.0, 1.1, -2.0), Mat4::IDENTITY), "seen from behind its glass");
    }

    #[test]
    fn the_reflection_is_an_involution_that_fixes_the_glass() {
        let frame = car_frame();
        for mirror in car_mirrors() {
            let r = mirror.reflection(frame);
            assert!((r.determinant() + 1.0).abs() < 1e-4, "determinant −1 flips the winding");
            assert!((r * r).abs_diff_eq(Mat4::IDENTITY, 1e-4), "{}", r * r);
            for c in mirror.world_corners(frame) {
                assert!(r.transform_point3(c).distance(c) < 1e-4);
            }
            let plane = mirror.plane(frame);
            let eye = frame.transform_point3(camera::DRIVER_EYE);
            let mirrored = r.transform_point3(eye);
            assert!((plane.dot(eye.extend(1.0)) + plane.dot(mirrored.extend(1.0))).abs() < 1e-4, "as far behind");
        }
    }

    /// The mirror's corners fill the mirrored camera's window, and a point behind the car shows
    /// in the mirror's texture where the main view sees its mirror image on the glass.
    #[test]
    fn the_window_is_the_mirror_and_shows_the_reflection() {
        let frame = car_frame();
        let mirror = rear_view();
        for reversed_z in [false, true] {
            let (view_proj, eye) = driver_view_proj(frame, reversed_z);
            let m = mirror.view_proj(view_proj, eye, frame, reversed_z).expect("the driver sees it");
            let corners = mirror.world_corners(frame);
            let bounds = |points: [glam::Vec2; 4]| {
                points.iter().fold((glam::Vec2::INFINITY, glam::Vec2::NEG_INFINITY), |(l, h), &p| (l.min(p), h.max(p)))
            };
            let (low, high) = bounds(corners.map(|c| m.project_point3(c).truncate()));
            assert!((low + glam::Vec2::ONE).length() < 1e-3, "{low}");
            assert!((high - glam::Vec2::ONE).length() < 1e-3, "{high}");
            let (screen_low, screen_high) = bounds(corners.map(|c| view_proj.project_point3(c).truncate()));
            assert!(screen_low.cmpgt(glam::Vec2::splat(-1.0)).all() && screen_high.cmplt(glam::Vec2::ONE).all());
            let behind = along_the_reflected_ray(&mirror, frame, 10.0);
            let image = mirror.reflection(frame).transform_point3(behind);
            let in_texture = m.project_point3(behind).truncate();
            let on_screen = view_proj.project_point3(image).truncate();
            let expected = (on_screen * 2.0 - (screen_low + screen_high)) / (screen_high - screen_low);
            assert!((expected - in_texture).length() < 1e-3, "{expected} {in_texture}");
            assert!(in_texture.abs().cmplt(glam::Vec2::ONE).all(), "seen in the mirror: {in_texture}");
        }
    }

    /// The near plane lies on the glass: a box between the mirrored eye and the mirror is
    /// clipped, what lies behind the glass keeps a depth between near and far, and depth grows
    /// away from the glass along a ray.
    #[test]
    fn the_near_plane_lies_on_the_glass() {
        let frame = car_frame();
        let mirror = rear_view();
        for reversed_z in [false, true] {
            let (view_proj, eye) = driver_view_proj(frame, reversed_z);
            let m = mirror.view_proj(view_proj, eye, frame, reversed_z).unwrap();
            let depth = |p: Vec3| {
                let c = m * p.extend(1.0);
                let d = c.z / c.w;
                if reversed_z { 1.0 - d } else { d }
            };
            // Between the mirrored eye and the glass (the car's nose side): clipped.
            let mirrored_eye = mirror.reflection(frame).transform_point3(eye);
            let centre = along_the_reflected_ray(&mirror, frame, 0.0);
            let between = mirrored_eye.lerp(centre, 0.5);
            assert!(depth(between) < 0.0, "{}", depth(between));
            // On the glass: the near plane.
            assert!(depth(centre).abs() < 1e-4);
            // Beyond the glass along what the mirror's centre shows, up to 400 m: kept, increasing.
            let mut last = 0.0;
            for distance in [0.01, 1.0, 5.0, 30.0, 400.0] {
                let d = depth(along_the_reflected_ray(&mirror, frame, distance));
                assert!(d > last && d < 1.0, "{distance} m: {d}");
                last = d;
            }
        }
    }

    #[test]
    fn edge_on_behind_or_off_screen_mirrors_are_not_drawn() {
        let frame = Mat4::IDENTITY;
        let (view_proj, eye) = driver_view_proj(frame, true);
        assert!(wing().view_proj(view_proj, eye, frame, true).is_none(), "off the driver's screen");
        let ahead = camera::CameraView::from_frame(
            Mat4::from_translation(Vec3::new(0.0, 1.0, -6.0)) * Mat4::from_rotation_y(std::f32::consts::PI),
            Projection::Perspective { fov_y: camera::FOV_Y, near: 0.1, far: 500.0 },
        );
        let vp = ahead.projection.matrix(1.0, true) * ahead.view;
        assert!(wing().view_proj(vp, ahead.eye, frame, true).is_none(), "its back seen from ahead");
        let beside = Vec3::new(-1.04, 1.0, -0.75 + 1e-4);
        assert!(!wing().faces(beside, frame), "edge on");
        // Seen from the chase camera: a window within the screen.
        let chase = camera::chase_view(frame);
        let vp = chase.projection.matrix(16.0 / 9.0, true) * chase.view;
        let m = wing().view_proj(vp, chase.eye, frame, true).expect("the chase camera sees the wing mirror");
        assert!(m.is_finite());
    }

    /// A camera with a corner of the mirror behind it keeps its whole window; huge and tiny
    /// distances give finite matrices.
    #[test]
    fn extreme_positions_stay_finite() {
        let frame = Mat4::IDENTITY;
        let projection = Projection::Perspective { fov_y: camera::FOV_Y, near: 0.1, far: 500.0 };
        for (eye, target) in [
            (Vec3::new(0.05, 1.12, -0.3499), Vec3::new(0.0, 1.118, -0.35)),
            (Vec3::new(0.0, 1.1, 0.0), Vec3::new(0.0, 1.118, -0.35)),
            (Vec3::new(0.0, 1.1, 4000.0), Vec3::new(0.0, 1.118, -0.35)),
        ] {
            let view = glam::camera::rh::view::look_to_mat4(eye, target - eye, Vec3::Y);
            let vp = projection.matrix(1.0, true) * view;
            if let Some(m) = rear_view().view_proj(vp, eye, frame, true) {
                assert!(m.is_finite(), "{eye}");
            }
        }
    }
}
