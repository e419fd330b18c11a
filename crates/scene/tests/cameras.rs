//! The cameras (book chapters 4–5) and the driver-view cockpit, as pure math.

use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
use nvmc_scene::Race;
use nvmc_scene::camera::*;
use nvmc_scene::cockpit::{self, CockpitVertex};
use nvmc_scene::race::{Aabb, StartPose, Track, Weather};
use nvmc_scene::sim::{Car, PhysicsStatic};

/// A square loop inside the book's 200 m box, with the car, photographer and observer placed
/// as in a hand-made race file.
fn race() -> Race {
    let left = vec![Vec3::new(-60.0, 0.0, -60.0), Vec3::new(60.0, 0.0, -60.0), Vec3::new(60.0, 0.0, 60.0)];
    let right = left.iter().map(|p| *p * 1.1).collect();
    Race {
        name: "cameras".into(),
        bbox: Aabb { min: Vec3::new(-100.0, 0.0, -100.0), max: Vec3::new(100.0, 10.0, 100.0) },
        track: Track { left, right },
        tunnels: vec![],
        buildings: vec![],
        trees: vec![],
        lamps: vec![],
        area_lights: vec![],
        weather: Weather {
            sun_direction: Vec3::new(0.4, 1.0, 0.6).normalize(),
            cloud_density: 0.0,
            rain_strength: 0.0,
        },
        start: StartPose { position: Vec3::new(20.0, 0.0, -62.0), heading: 4.17 },
        photographer_position: Vec3::new(30.0, 1.5, -50.0),
        observer_position: Vec3::new(0.0, 40.0, 40.0),
        car: PhysicsStatic::default(),
    }
}

fn start_frame(race: &Race) -> Mat4 {
    Car::on_start(race).state.frame()
}

/// NDC of a world point, and whether it lies inside the view volume (z in 0..1, in front).
fn project(view: &CameraView, aspect: f32, world: Vec3) -> (Vec3, bool) {
    let clip = view.projection.matrix(aspect, false) * view.view * world.extend(1.0);
    let ndc = clip.truncate() / clip.w;
    let eps = 1e-5;
    let inside =
        clip.w > 0.0 && ndc.x.abs() <= 1.0 + eps && ndc.y.abs() <= 1.0 + eps && ndc.z >= -eps && ndc.z <= 1.0 + eps;
    (ndc, inside)
}

fn assert_rigid(m: Mat4, what: &str) {
    let r = Mat3::from_mat4(m);
    assert!((r.transpose() * r).abs_diff_eq(Mat3::IDENTITY, 1e-4), "{what}: rotation not orthonormal: {m}");
    assert!((r.determinant() - 1.0).abs() < 1e-4, "{what}: not a proper rotation: {m}");
    assert!(m.row(3).abs_diff_eq(Vec4::W, 1e-6), "{what}: last row {}", m.row(3));
    assert!(m.is_finite(), "{what}: not finite");
}

fn forward_of(view: &CameraView) -> Vec3 {
    rigid_inverse(view.view).transform_vector3(Vec3::NEG_Z)
}

fn depth(projection: Projection, reversed_z: bool, view_z: f32) -> f32 {
    let clip = projection.matrix(1.5, reversed_z) * Vec4::new(0.0, 0.0, view_z, 1.0);
    clip.z / clip.w
}

#[test]
fn projections_map_near_and_far_to_the_depth_range_ends() {
    let (near, far) = (0.5, 200.0);
    let perspective = Projection::Perspective { fov_y: FOV_Y, near, far };
    let orthographic = Projection::Orthographic { half_width: 10.0, half_height: 5.0, near, far };
    for projection in [perspective, orthographic] {
        assert!(depth(projection, false, -near).abs() < 1e-6, "{projection:?}");
        assert!((depth(projection, false, -far) - 1.0).abs() < 1e-6, "{projection:?}");
        assert!((depth(projection, true, -near) - 1.0).abs() < 1e-6, "{projection:?}");
        assert!(depth(projection, true, -far).abs() < 1e-6, "{projection:?}");
    }
}

#[test]
fn perspective_depth_is_the_books_hyperbola() {
    // Book §5.2 in the [0,1] convention: f(d) = f(d − n) / (d(f − n)) for a distance d.
    let (n, f) = (0.1, 500.0);
    let projection = Projection::Perspective { fov_y: FOV_Y, near: n, far: f };
    for d in [0.1, 0.15, 1.0, 7.5, 42.0, 300.0, 500.0] {
        let expected = f * (d - n) / (d * (f - n));
        assert!((depth(projection, false, -d) - expected).abs() < 1e-5, "d = {d}");
    }
    // Orthographic depth is linear (book §5.2).
    let ortho = Projection::Orthographic { half_width: 1.0, half_height: 1.0, near: 2.0, far: 12.0 };
    assert!((depth(ortho, false, -7.0) - 0.5).abs() < 1e-6);
}

#[test]
fn orthographic_fit_is_idempotent_and_only_enlarges() {
    let window = Projection::Orthographic { half_width: 100.0, half_height: 50.0, near: 0.0, far: 1.0 };
    for aspect in [0.25, 1.0, 2.0, 4.0] {
        let fitted = window.fitted(aspect);
        assert_eq!(fitted, fitted.fitted(aspect));
        let Projection::Orthographic { half_width, half_height, .. } = fitted else { unreachable!() };
        assert!(half_width >= 100.0 && half_height >= 50.0);
        assert!((half_width / half_height - aspect).abs() < 1e-5);
    }
}

#[test]
fn top_view_sees_the_whole_bbox_centred_with_north_up() {
    let boxes = [
        Aabb { min: Vec3::new(-100.0, 0.0, -100.0), max: Vec3::new(100.0, 10.0, 100.0) },
        Aabb { min: Vec3::new(50.0, -5.0, -400.0), max: Vec3::new(450.0, 30.0, -300.0) },
        Aabb { min: Vec3::new(-3.0, 2.0, 10.0), max: Vec3::new(-1.0, 2.0, 90.0) },
    ];
    for bbox in boxes {
        for aspect in [0.25, 1.0, 4.0] {
            let view = top_view(&bbox, aspect);
            assert_rigid(view.view, "top");
            for corner in bbox.corners() {
                let (ndc, inside) = project(&view, aspect, corner);
                assert!(inside, "corner {corner} of {bbox:?} at aspect {aspect}: ndc {ndc}");
            }
            let (centre, _) = project(&view, aspect, bbox.center());
            assert!(centre.truncate().length() < 1e-5, "not centred: {centre}");
            let (north, _) = project(&view, aspect, bbox.center() - Vec3::Z);
            let (east, _) = project(&view, aspect, bbox.center() + Vec3::X);
            assert!(north.y > 0.0 && north.x.abs() < 1e-5, "world −z must point up on screen");
            assert!(east.x > 0.0 && east.y.abs() < 1e-5, "world +x must point right on screen");
            assert!(forward_of(&view).abs_diff_eq(Vec3::NEG_Y, 1e-6));
        }
    }
}

#[test]
fn every_camera_sees_the_car_at_the_start() {
    let race = race();
    let frame = start_frame(&race);
    let cameras = Cameras::new(&race);
    let aspect = 16.0 / 9.0;
    for kind in [CameraKind::Top, CameraKind::Chase, CameraKind::Photographer, CameraKind::Observer] {
        let view = cameras.view_of(kind, frame, &race, aspect);
        assert_rigid(view.view, &format!("{kind:?}"));
        let (ndc, inside) = project(&view, aspect, race.start.position);
        assert!(inside, "{kind:?} does not see the car: ndc {ndc}");
        assert!(view.view.transform_point3(race.start.position).z < 0.0, "{kind:?}: car behind the camera");
    }
    // The driver sits in the car, so its own position is under the eye: check the road 10 m ahead
    // instead, which must show above the dashboard.
    let view = cameras.view_of(CameraKind::Driver, frame, &race, aspect);
    let ahead = frame.transform_point3(Vec3::new(0.0, 0.0, -10.0));
    let (ndc, inside) = project(&view, aspect, ahead);
    assert!(inside && ndc.y > cockpit::DASHBOARD_TOP, "driver: road ahead at ndc {ndc}");
    assert_eq!(cameras.active, CameraKind::Chase);
}

#[test]
fn chase_and_driver_ride_with_the_car() {
    let race = race();
    let mut car = Car::on_start(&race);
    for step in 0..600 {
        car.step(nvmc_scene::sim::Controls::keys(true, false, step % 200 < 90, false));
        let frame = car.state.frame();
        for (view, local) in [(chase_view(frame), chase_frame()), (driver_view(frame), driver_frame())] {
            // The cheap rigid inverse equals the general one (book §4.6.1).
            assert!(view.view.abs_diff_eq((frame * local).inverse(), 1e-4));
            assert_rigid(view.view, "chase/driver");
            assert!(view.eye.abs_diff_eq(frame.transform_point3(local.w_axis.truncate()), 1e-4));
        }
        let chase = chase_view(frame);
        let forward = forward_of(&chase);
        let tilt = (-forward.y).asin();
        assert!((tilt - CHASE_TILT).abs() < 1e-4, "chase tilt {tilt}");
        assert!(forward.dot(car.state.forward()) > 0.9, "chase camera looks where the car goes");
        assert!((chase.eye.y - CHASE_OFFSET.y).abs() < 1e-4);
        let (_, sees_car) = project(&chase, 1.0, car.state.position);
        assert!(sees_car);
    }
}

#[test]
fn rigid_inverse_matches_the_general_inverse() {
    let frame = Mat4::from_rotation_translation(
        glam::Quat::from_euler(glam::EulerRot::YXZ, 1.0, -0.4, 0.3),
        Vec3::new(12.0, -3.0, 7.5),
    );
    assert!(rigid_inverse(frame).abs_diff_eq(frame.inverse(), 1e-5));
    assert!((rigid_inverse(frame) * frame).abs_diff_eq(Mat4::IDENTITY, 1e-5));
}

/// A small deterministic generator, so the random-input test always replays the same events.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u32 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (self.0 >> 33) as u32
    }
    fn below(&mut self, n: u32) -> u32 {
        self.next() % n
    }
    fn unit(&mut self) -> f32 {
        self.next() as f32 / (1u64 << 31) as f32
    }
}

const ALL_KEYS: [Key; 19] = [
    Key::W,
    Key::A,
    Key::S,
    Key::D,
    Key::Q,
    Key::E,
    Key::L,
    Key::U,
    Key::T,
    Key::C,
    Key::Up,
    Key::Down,
    Key::Left,
    Key::Right,
    Key::Digit1,
    Key::Digit2,
    Key::Digit3,
    Key::Digit4,
    Key::Digit5,
];

#[test]
fn views_stay_rigid_under_random_input() {
    let race = race();
    let mut cameras = Cameras::new(&race);
    let mut car = Car::on_start(&race);
    let mut random = Lcg(7);
    let (width, height) = (1280.0, 720.0);
    for event in 0..10_000 {
        match random.below(5) {
            0 | 1 => {
                let key = ALL_KEYS[random.below(ALL_KEYS.len() as u32) as usize];
                cameras.key(key, random.below(2) == 0);
            }
            2 => cameras.mouse_button(random.below(2) == 0, random.unit() * width, random.unit() * height),
            3 => {
                // Sometimes far outside the window, as a captured mouse can be.
                let spread = if random.below(10) == 0 { 20.0 } else { 1.0 };
                let x = (random.unit() - 0.5) * spread * width + 0.5 * width;
                let y = (random.unit() - 0.5) * spread * height + 0.5 * height;
                cameras.mouse_move(x, y, width, height);
            }
            _ => {
                car.step(cameras.car_controls());
                cameras.update(random.unit() * 0.05, car.state.frame());
            }
        }
        if event % 50 == 0 || event == 9_999 {
            for kind in CameraKind::ALL {
                let view = cameras.view_of(kind, car.state.frame(), &race, width / height);
                assert_rigid(view.view, &format!("{kind:?} after {event} events"));
                assert!(view.eye.abs_diff_eq(rigid_inverse(view.view).w_axis.truncate(), 1e-3));
            }
            let y = cameras.photographer.position.y;
            assert!((PHOTOGRAPHER_MIN_HEIGHT..=PHOTOGRAPHER_MAX_HEIGHT).contains(&y));
        }
    }
}

#[test]
fn photographer_height_stays_clamped_and_stops_on_key_up() {
    let race = race();
    let frame = start_frame(&race);
    let mut cameras = Cameras::new(&race);
    cameras.key(Key::Digit3, true);
    assert_eq!(cameras.active, CameraKind::Photographer);
    let start_y = cameras.photographer.position.y;

    assert!(cameras.key(Key::Q, true));
    cameras.update(1.0 / 60.0, frame);
    assert!((cameras.photographer.position.y - (start_y + 0.1)).abs() < 1e-5, "0.1 m per 60 Hz frame");
    for _ in 0..10_000 {
        cameras.update(1.0 / 60.0, frame);
        assert!(cameras.photographer.position.y <= PHOTOGRAPHER_MAX_HEIGHT);
    }
    assert_eq!(cameras.photographer.position.y, PHOTOGRAPHER_MAX_HEIGHT);
    cameras.key(Key::Q, false);

    cameras.key(Key::E, true);
    for _ in 0..10_000 {
        cameras.update(0.2, frame);
        assert!(cameras.photographer.position.y >= PHOTOGRAPHER_MIN_HEIGHT);
    }
    assert_eq!(cameras.photographer.position.y, PHOTOGRAPHER_MIN_HEIGHT);

    // Key-up stops the move (the book's keyUp clears the wrong field).
    cameras.key(Key::Q, true);
    cameras.update(1.0 / 60.0, frame);
    cameras.key(Key::E, false);
    cameras.key(Key::Q, false);
    let y = cameras.photographer.position.y;
    for _ in 0..100 {
        cameras.update(1.0 / 60.0, frame);
    }
    assert_eq!(cameras.photographer.position.y, y);
    // x and z never move with Q/E.
    assert_eq!(cameras.photographer.position.x, race.photographer_position.x);
    assert_eq!(cameras.photographer.position.z, race.photographer_position.z);
}

#[test]
fn photographer_starts_clamped_and_turns_ten_pixels_per_degree() {
    let race = Race { photographer_position: Vec3::new(30.0, 7.0, -50.0), ..race() };
    let mut cameras = Cameras::new(&race);
    assert_eq!(cameras.photographer.position.y, PHOTOGRAPHER_MAX_HEIGHT);
    cameras.select(CameraKind::Photographer);
    let yaw = cameras.photographer.yaw;
    let pitch = cameras.photographer.pitch;
    cameras.mouse_button(true, 100.0, 100.0);
    cameras.mouse_move(150.0, 120.0, 800.0, 600.0);
    cameras.mouse_move(200.0, 100.0, 800.0, 600.0);
    cameras.mouse_button(false, 200.0, 100.0);
    let turned = (yaw - cameras.photographer.yaw).rem_euclid(std::f32::consts::TAU);
    assert!((turned - 10f32.to_radians()).abs() < 1e-4, "100 px right turns 10° right, got {turned}");
    assert!((cameras.photographer.pitch - pitch).abs() < 1e-5, "down then up again");
    // Moving without a button does nothing.
    let released = cameras.photographer;
    cameras.mouse_move(700.0, 500.0, 800.0, 600.0);
    assert_eq!(cameras.photographer, released);
}

#[test]
fn locked_photographer_looks_at_the_car() {
    let race = race();
    let mut cameras = Cameras::new(&race);
    cameras.select(CameraKind::Photographer);
    // Turn away first, so the lock visibly changes the view.
    cameras.mouse_button(true, 0.0, 0.0);
    cameras.mouse_move(900.0, 0.0, 800.0, 600.0);
    cameras.mouse_button(false, 900.0, 0.0);
    assert!(cameras.key(Key::L, true));
    let mut car = Car::on_start(&race);
    for step in 0..400 {
        car.step(nvmc_scene::sim::Controls::keys(true, false, false, step > 200));
        cameras.update(1.0 / 60.0, car.state.frame());
        let view = cameras.view(car.state.frame(), &race, 1.0);
        let to_car = (car.state.position - view.eye).normalize();
        assert!(forward_of(&view).abs_diff_eq(to_car, 1e-4), "step {step}");
        let right = rigid_inverse(view.view).transform_vector3(Vec3::X);
        assert!(right.y.abs() < 1e-5, "no roll: up is +y");
        let (ndc, inside) = project(&view, 1.0, car.state.position);
        assert!(inside && ndc.truncate().length() < 1e-4);
    }
    // Dragging is ignored while locked; unlocking keeps the view where it was.
    let locked = cameras.view(car.state.frame(), &race, 1.0);
    cameras.mouse_button(true, 0.0, 0.0);
    cameras.mouse_move(300.0, 300.0, 800.0, 600.0);
    cameras.mouse_button(false, 300.0, 300.0);
    assert!(cameras.key(Key::U, true));
    let unlocked = cameras.view(car.state.frame(), &race, 1.0);
    assert!(unlocked.view.abs_diff_eq(locked.view, 1e-4));
}

#[test]
fn observer_pitch_never_passes_the_limit() {
    let race = race();
    let mut cameras = Cameras::new(&race);
    cameras.select(CameraKind::Observer);
    let limit = MAX_PITCH.sin() + 1e-6;
    for (dx, dy) in [(0.0, -1e7), (0.0, 1e7), (3e5, -2e6), (-1e4, 5e5)] {
        cameras.mouse_button(true, 400.0, 300.0);
        for step in 1..=100 {
            let t = step as f32 / 100.0;
            cameras.mouse_move(400.0 + dx * t, 300.0 + dy * t, 800.0, 600.0);
            let view = cameras.view(start_frame(&race), &race, 1.0);
            let frame = rigid_inverse(view.view);
            assert!(forward_of(&view).y.abs() <= limit, "pitch past 89.9°");
            assert!(frame.transform_vector3(Vec3::X).y.abs() < 1e-5, "x from world up: no roll");
            assert!(frame.transform_vector3(Vec3::Y).y > 0.0, "never upside down");
        }
        cameras.mouse_button(false, 400.0 + dx, 300.0 + dy);
    }
    // A straight-up look hits the limit exactly.
    cameras.mouse_button(true, 400.0, 300.0);
    cameras.mouse_move(400.0, -1e9, 800.0, 600.0);
    let up = forward_of(&cameras.view(start_frame(&race), &race, 1.0));
    assert!((up.y - MAX_PITCH.sin()).abs() < 1e-5);
}

#[test]
fn observer_mouse_look_accumulates_yaw_and_pitch() {
    let race = race();
    let mut cameras = Cameras::new(&race);
    cameras.select(CameraKind::Observer);
    let before = forward_of(&cameras.view(start_frame(&race), &race, 1.0));
    let (yaw0, pitch0) = yaw_pitch_of(before).unwrap();
    // A quarter of the width right and a sixth of the height up.
    cameras.mouse_button(true, 100.0, 300.0);
    cameras.mouse_move(300.0, 200.0, 800.0, 600.0);
    cameras.mouse_button(false, 300.0, 200.0);
    let (yaw, pitch) = yaw_pitch_of(forward_of(&cameras.view(start_frame(&race), &race, 1.0))).unwrap();
    let turned = (yaw0 - yaw).rem_euclid(std::f32::consts::TAU);
    assert!((turned - 0.25 * OBSERVER_YAW_PER_WIDTH).abs() < 1e-4, "turned right by {turned}");
    assert!((pitch - pitch0 - OBSERVER_PITCH_PER_HEIGHT / 6.0).abs() < 1e-4);
}

#[test]
fn observer_flies_in_view_space() {
    let race = race();
    let frame = start_frame(&race);
    let mut cameras = Cameras::new(&race);
    cameras.select(CameraKind::Observer);
    let before = cameras.view(frame, &race, 1.0);
    assert!(cameras.key(Key::W, true));
    cameras.update(0.5, frame);
    let after = cameras.view(frame, &race, 1.0);
    let moved = after.eye - before.eye;
    assert!(moved.abs_diff_eq(forward_of(&before) * OBSERVER_SPEED * 0.5, 1e-3), "W flies forward: {moved}");
    cameras.key(Key::W, false);
    cameras.key(Key::D, true);
    cameras.update(0.5, frame);
    let right = rigid_inverse(before.view).transform_vector3(Vec3::X);
    assert!((cameras.view(frame, &race, 1.0).eye - after.eye).abs_diff_eq(right * OBSERVER_SPEED * 0.5, 1e-3));
}

#[test]
fn trackball_sphere_and_hyperbola_meet_at_r_over_root_two() {
    for radius in [0.5, 1.0, 3.0] {
        let seam = radius / 2f32.sqrt();
        for direction in [Vec2::X, Vec2::Y, Vec2::new(-0.6, 0.8)] {
            let inside = trackball_surface_z(direction * (seam - 1e-4), radius);
            let outside = trackball_surface_z(direction * (seam + 1e-4), radius);
            assert!((inside - outside).abs() < 1e-3, "jump at the seam: {inside} vs {outside}");
            assert!((inside - seam).abs() < 1e-3);
        }
        assert_eq!(trackball_surface_z(Vec2::ZERO, radius), radius);
        // Far out the hyperbola approaches the plane but never reaches it.
        let far = trackball_surface_z(Vec2::new(100.0 * radius, 0.0), radius);
        assert!(far > 0.0 && far < 0.01 * radius);
    }
}

#[test]
fn trackball_rotation_identities() {
    let points = [Vec2::ZERO, Vec2::new(0.3, -0.2), Vec2::new(0.9, 0.5), Vec2::new(-2.0, 1.5)];
    for &p in &points {
        assert!(trackball_rotation(p, p, TRACKBALL_RADIUS).abs_diff_eq(glam::Quat::IDENTITY, 1e-6));
        for &q in &points {
            let there = trackball_rotation(p, q, TRACKBALL_RADIUS);
            let back = trackball_rotation(q, p, TRACKBALL_RADIUS);
            assert!((back * there).abs_diff_eq(glam::Quat::IDENTITY, 1e-5), "{p} -> {q} and back");
        }
    }
    // The point under the mouse follows it: a drag right from the centre turns +z towards +x.
    let turn = trackball_rotation(Vec2::ZERO, Vec2::new(0.2, 0.0), 1.0);
    assert!((turn * Vec3::Z).x > 0.0);
    // Arc length: a small drag turns by its length over the radius.
    let small = trackball_rotation(Vec2::ZERO, Vec2::new(0.01, 0.0), 2.0);
    assert!((small.to_axis_angle().1 - 0.005).abs() < 1e-4);
}

/// Puts the observer in trackball mode and returns its view at the start.
fn trackball_cameras(race: &Race) -> Cameras {
    let mut cameras = Cameras::new(race);
    cameras.select(CameraKind::Observer);
    assert!(cameras.key(Key::T, true));
    cameras.key(Key::T, false);
    assert_eq!(cameras.observer.mode, ObserverMode::Trackball);
    cameras.update(1.0 / 60.0, start_frame(race));
    cameras
}

fn drag(cameras: &mut Cameras, from: Vec2, to: Vec2) {
    cameras.mouse_button(true, from.x, from.y);
    cameras.mouse_move(0.5 * (from.x + to.x), 0.5 * (from.y + to.y), 800.0, 600.0);
    cameras.mouse_move(to.x, to.y, 800.0, 600.0);
    cameras.mouse_button(false, to.x, to.y);
}

#[test]
fn trackball_drags_bake_exactly_and_undo() {
    let race = race();
    let frame = start_frame(&race);
    let mut cameras = trackball_cameras(&race);
    let original = cameras.view(frame, &race, 1.0);

    drag(&mut cameras, Vec2::new(250.0, 260.0), Vec2::new(250.0, 260.0));
    assert!(cameras.view(frame, &race, 1.0).view.abs_diff_eq(original.view, 1e-5), "p to p is the identity");

    let (p0, p1) = (Vec2::new(380.0, 320.0), Vec2::new(560.0, 170.0));
    cameras.mouse_button(true, p0.x, p0.y);
    cameras.mouse_move(p1.x, p1.y, 800.0, 600.0);
    let dragged = cameras.view(frame, &race, 1.0);
    assert!(!dragged.view.abs_diff_eq(original.view, 1e-2), "the drag turns the world");
    assert_rigid(dragged.view, "dragged");
    // The pivot (the car) stays put on screen while the world turns about it.
    let car_in_view = |view: &CameraView| view.view.transform_point3(race.start.position);
    assert!(car_in_view(&dragged).abs_diff_eq(car_in_view(&original), 1e-3));
    cameras.mouse_button(false, p1.x, p1.y);
    let baked = cameras.view(frame, &race, 1.0);
    assert!(baked.view.abs_diff_eq(dragged.view, 1e-4), "release bakes the drag into the camera");
    assert!(baked.eye.abs_diff_eq(dragged.eye, 1e-3));

    drag(&mut cameras, p1, p0);
    let undone = cameras.view(frame, &race, 1.0);
    assert!(undone.view.abs_diff_eq(original.view, 1e-3), "a drag and its reverse cancel");
}

#[test]
fn trackball_can_turn_about_a_given_pivot() {
    let race = race();
    let frame = start_frame(&race);
    let mut cameras = trackball_cameras(&race);
    let pivot = race.bbox.center();
    cameras.observer.pivot = Some(pivot);
    let original = cameras.view(frame, &race, 1.0);
    drag(&mut cameras, Vec2::new(100.0, 100.0), Vec2::new(700.0, 500.0));
    let turned = cameras.view(frame, &race, 1.0);
    assert!(turned.view.transform_point3(pivot).abs_diff_eq(original.view.transform_point3(pivot), 1e-3));
    assert!((turned.eye.distance(pivot) - original.eye.distance(pivot)).abs() < 1e-3, "orbits the pivot");
}

#[test]
fn keys_go_to_the_observer_only_while_it_is_active() {
    let race = race();
    let frame = start_frame(&race);
    let mut cameras = Cameras::new(&race);

    // Chase: W/A/S/D and the arrows drive the car; camera keys of other cameras are not consumed.
    for key in [Key::W, Key::A, Key::S, Key::D, Key::Up, Key::Q, Key::L, Key::T] {
        assert!(!cameras.key(key, true), "{key:?} consumed by the chase camera");
        cameras.key(key, false);
    }
    cameras.key(Key::W, true);
    assert_eq!(cameras.car_controls().throttle, 1.0);

    // Switching to the observer with W held: W now flies the observer and the car stops.
    assert!(cameras.key(Key::Digit4, true));
    assert_eq!(cameras.active, CameraKind::Observer);
    assert_eq!(cameras.car_controls().throttle, 0.0);
    let eye = cameras.view(frame, &race, 1.0).eye;
    cameras.update(0.1, frame);
    assert!(cameras.view(frame, &race, 1.0).eye.distance(eye) > 1.0, "held W flies the observer");
    assert!(cameras.key(Key::W, false));
    for key in [Key::W, Key::A, Key::S, Key::D, Key::T] {
        assert!(cameras.key(key, true), "{key:?} not consumed by the observer");
        cameras.key(key, false);
    }
    // Arrows always drive the car.
    assert!(!cameras.key(Key::Up, true));
    assert_eq!(cameras.car_controls().throttle, 1.0);
    cameras.key(Key::Up, false);
    cameras.key(Key::Left, true);
    cameras.key(Key::A, true);
    let controls = cameras.car_controls();
    assert_eq!((controls.steer, controls.brake), (1.0, 0.0));
    cameras.key(Key::Left, false);
    assert_eq!(cameras.car_controls().steer, 0.0, "A flies the observer, not the car");
    cameras.key(Key::A, false);

    // Photographer: Q/E/L/U are its own, W drives the car again.
    assert!(cameras.key(Key::C, true));
    assert_eq!(cameras.active, CameraKind::Driver);
    assert!(cameras.key(Key::Digit3, true));
    assert_eq!(cameras.active, CameraKind::Photographer);
    for key in [Key::Q, Key::E, Key::L, Key::U] {
        assert!(cameras.key(key, true), "{key:?}");
        cameras.key(key, false);
    }
    assert!(!cameras.key(Key::W, true));
    assert_eq!(cameras.car_controls().throttle, 1.0);
    cameras.key(Key::W, false);

    // The camera-switch mapping the app can call directly.
    assert_eq!(camera_for_key(Key::Digit1, CameraKind::Driver), Some(CameraKind::Top));
    assert_eq!(camera_for_key(Key::Digit5, CameraKind::Top), Some(CameraKind::Driver));
    assert_eq!(camera_for_key(Key::C, CameraKind::Driver), Some(CameraKind::Top));
    assert_eq!(camera_for_key(Key::W, CameraKind::Top), None);
    let mut kind = CameraKind::Top;
    for _ in 0..CameraKind::ALL.len() {
        kind = kind.next();
    }
    assert_eq!(kind, CameraKind::Top);
}

#[test]
fn t_toggles_the_observer_mode_only_when_it_is_active() {
    let race = race();
    let mut cameras = Cameras::new(&race);
    cameras.key(Key::T, true);
    cameras.key(Key::T, false);
    assert_eq!(cameras.observer.mode, ObserverMode::Fly);
    cameras.select(CameraKind::Observer);
    cameras.key(Key::T, true);
    assert_eq!(cameras.observer.mode, ObserverMode::Trackball);
    cameras.key(Key::T, false);
    assert_eq!(cameras.observer.mode, ObserverMode::Trackball, "toggles on press only");
    cameras.key(Key::T, true);
    assert_eq!(cameras.observer.mode, ObserverMode::Fly);
}

// ---------------------------------------------------------------------------------------------
// Cockpit (book §5.3.4)

fn triangles(vertices: &[CockpitVertex]) -> Vec<[Vec2; 3]> {
    assert_eq!(vertices.len() % 3, 0);
    vertices.chunks(3).map(|t| [0, 1, 2].map(|i| Vec2::from(t[i].position))).collect()
}

fn twice_area(t: &[Vec2; 3]) -> f32 {
    (t[1] - t[0]).perp_dot(t[2] - t[0])
}

/// Whether `p` is inside the triangle, by at least `margin` (negative margins include the edges).
fn inside(t: &[Vec2; 3], p: Vec2, margin: f32) -> bool {
    (0..3).all(|i| {
        let (a, b) = (t[i], t[(i + 1) % 3]);
        (b - a).perp_dot(p - a) / (b - a).length() > margin
    })
}

/// Centres of an n×n grid over the screen.
fn samples(n: usize) -> impl Iterator<Item = Vec2> {
    (0..n * n).map(move |i| {
        let cell = |k: usize| -1.0 + (2.0 * k as f32 + 1.0) / n as f32;
        Vec2::new(cell(i % n), cell(i / n))
    })
}

#[test]
fn cockpit_triangles_are_ccw_on_screen_with_valid_colours() {
    for vertices in [cockpit::cabin_triangles(), cockpit::windshield_triangles()] {
        assert!(!vertices.is_empty());
        for t in triangles(&vertices) {
            assert!(twice_area(&t) > 1e-4, "clockwise or degenerate: {t:?}");
            assert!(t.iter().all(|p| p.abs().max_element() <= 1.0), "off screen: {t:?}");
        }
        assert!(vertices.iter().all(|v| v.color.iter().all(|c| (0.0..=1.0).contains(c))));
    }
    assert!(cockpit::cabin_triangles().iter().all(|v| v.color[3] == 1.0), "the cabin is opaque");
    assert_eq!(std::mem::size_of::<CockpitVertex>(), 24);
}

#[test]
fn cabin_covers_a_sensible_part_and_the_windshield_band_lies_beside_it() {
    let cabin = triangles(&cockpit::cabin_triangles());
    let band = triangles(&cockpit::windshield_triangles());
    let n = 400;
    let (mut cabin_count, mut band_count) = (0, 0);
    for p in samples(n) {
        let strictly = |ts: &[[Vec2; 3]]| ts.iter().any(|t| inside(t, p, 1e-5));
        let (in_cabin, in_band) = (strictly(&cabin), strictly(&band));
        assert!(!(in_cabin && in_band), "the windshield band overlaps the cabin at {p}");
        if in_band {
            assert!(p.y > cockpit::TINT_BOTTOM && p.y < cockpit::ROOF_BOTTOM, "band outside its rows at {p}");
        }
        cabin_count += in_cabin as usize;
        band_count += in_band as usize;
    }
    let fraction = cabin_count as f32 / (n * n) as f32;
    assert!((0.2..=0.5).contains(&fraction), "cabin covers {fraction}");
    // The band spans the glass from pillar to pillar: no gap between it and the cabin.
    let band_fraction = band_count as f32 / (n * n) as f32;
    assert!((0.1..0.2).contains(&band_fraction), "band covers {band_fraction}");
    for y in [cockpit::TINT_BOTTOM + 0.01, cockpit::ROOF_BOTTOM - 0.01] {
        for x in [-0.999, -0.5, 0.0, 0.5, 0.999] {
            let p = Vec2::new(x, y);
            let covered = cabin.iter().chain(&band).any(|t| inside(t, p, -1e-6));
            assert!(covered, "gap at {p}");
        }
    }
    // The cabin's own pieces do not overlap: their areas add up to the sampled coverage.
    let area: f32 = cabin.iter().map(|t| 0.5 * twice_area(t)).sum::<f32>() / 4.0;
    assert!((area - fraction).abs() < 0.01, "area {area} vs coverage {fraction}");
}

#[test]
fn windshield_tint_fades_from_the_top() {
    let glass = cockpit::windshield_triangles();
    for v in &glass {
        let [_, y] = v.position;
        let alpha = v.color[3];
        if y >= cockpit::ROOF_BOTTOM - 1e-6 {
            assert_eq!(alpha, cockpit::TINT_ALPHA);
        } else if y <= cockpit::TINT_BOTTOM + 1e-6 {
            assert_eq!(alpha, 0.0);
        }
    }
    assert!(glass.iter().any(|v| v.color[3] > 0.4));
    // The band ends where its alpha reaches 0.
    let lowest = glass.iter().map(|v| v.position[1]).fold(f32::INFINITY, f32::min);
    assert_eq!(lowest, cockpit::TINT_BOTTOM);
}

#[test]
fn losing_focus_releases_every_held_key() {
    let race = race();
    let mut cameras = Cameras::new(&race);
    cameras.key(Key::Up, true);
    cameras.key(Key::Left, true);
    assert_eq!((cameras.car_controls().throttle, cameras.car_controls().steer), (1.0, 1.0));
    cameras.release_all();
    assert_eq!(cameras.car_controls(), nvmc_scene::sim::Controls::default());
}
