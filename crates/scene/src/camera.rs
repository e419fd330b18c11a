//! The book's cameras (chapters 4–5) as pure math, and [`Cameras`], the controller that owns them
//! and routes input to them.
//!
//! Conventions: world y is up; a camera frame has columns right, up, back (+z) and the eye, and
//! looks along its local −z; a view matrix is the inverse of that frame. Mouse positions are in
//! window pixels with y pointing down.
//!
//! # Keys (the book leaves the clash of car and observer keys open, spec finding 6)
//!
//! - Arrow keys always drive the car.
//! - W/A/S/D drive the car too, except while the observer camera is active: then they fly it and
//!   the car gets no W/A/S/D input (the arrows still drive it).
//! - T toggles the observer between flying (drag = mouse look) and trackball (drag = turn the world
//!   about the car). W/A/S/D fly in both modes.
//! - Q/E raise and lower the photographer while held; L locks it on the car, U unlocks.
//! - 1–5 pick a camera in the book's order (top, chase, photographer, observer, driver); C cycles.
//!
//! Give [`Cameras::key`] every press and release, but not the window system's auto-repeats (T
//! toggles on each press). Held keys are remembered by [`Cameras`], and both the camera motion
//! and [`Cameras::car_controls`] are read from that state each frame, so switching camera while
//! a key is held never leaves a key stuck on the car or on a camera.
//!
//! # Numbers the book does not give (spec finding 4, §8)
//!
//! Every perspective camera uses a 45° vertical field of view, like the book's own client. Near
//! planes are 0.1 m (the chase camera is 5 m from the car, the driver's eye is inside it); far
//! planes cover the book's 200 m circuit from anywhere on it (500 m) and from far above it for
//! the observer (1000 m). With 24-bit depth that still resolves about 6 mm at 100 m (spec §4.13).

use crate::race::{Aabb, Race};
use crate::sim::Controls;
use glam::camera::rh::view::look_to_mat4;
use glam::{Mat3, Mat4, Quat, Vec2, Vec3};

/// Which camera a frame is seen from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CameraKind {
    Top,
    Chase,
    Photographer,
    Observer,
    Driver,
}

impl CameraKind {
    /// In the order the book introduces them (chapter 4/0 … chapter 5/0); keys 1–5 follow it.
    pub const ALL: [CameraKind; 5] =
        [CameraKind::Top, CameraKind::Chase, CameraKind::Photographer, CameraKind::Observer, CameraKind::Driver];

    /// The next camera in [`CameraKind::ALL`], wrapping around.
    pub fn next(self) -> CameraKind {
        let index = CameraKind::ALL.iter().position(|&kind| kind == self).unwrap_or(0);
        CameraKind::ALL[(index + 1) % CameraKind::ALL.len()]
    }
}

/// A projection, independent of the depth convention the renderer picks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// Vertical field of view in radians.
    Perspective { fov_y: f32, near: f32, far: f32 },
    /// Half-extents of the view volume in view space, before aspect correction: [`Projection::matrix`]
    /// enlarges one side so the whole window shows in any aspect ratio.
    Orthographic { half_width: f32, half_height: f32, near: f32, far: f32 },
}

impl Projection {
    /// Clip-space matrix with z in 0..1 (WebGPU); `reversed_z` maps near to 1 and far to 0.
    pub fn matrix(&self, aspect: f32, reversed_z: bool) -> Mat4 {
        use glam::camera::rh::proj::directx;
        match self.fitted(aspect) {
            // Reversed-Z swaps near and far: depth 1 at the near plane, 0 at the far plane.
            Projection::Perspective { fov_y, near, far } if reversed_z => {
                directx::perspective(fov_y, aspect, far, near)
            }
            Projection::Perspective { fov_y, near, far } => directx::perspective(fov_y, aspect, near, far),
            Projection::Orthographic { half_width, half_height, near, far } => {
                let (n, f) = if reversed_z { (far, near) } else { (near, far) };
                directx::orthographic(-half_width, half_width, -half_height, half_height, n, f)
            }
        }
    }

    /// The same projection with an orthographic window enlarged along one side to the viewport's
    /// `aspect` (width / height), so nothing is cropped (book §4.6.3). Fitting twice changes
    /// nothing; a perspective projection is returned as it is.
    pub fn fitted(self, aspect: f32) -> Projection {
        match self {
            Projection::Orthographic { half_width, half_height, near, far } => {
                let (half_width, half_height) = if half_width > aspect * half_height {
                    (half_width, half_width / aspect)
                } else {
                    (aspect * half_height, half_height)
                };
                Projection::Orthographic { half_width, half_height, near, far }
            }
            perspective => perspective,
        }
    }
}

/// What the renderer needs from a camera for one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraView {
    /// World to view (the inverse of the camera frame).
    pub view: Mat4,
    pub projection: Projection,
    pub eye: Vec3,
}

impl CameraView {
    /// A view from a rigid camera frame (columns right, up, back, eye).
    pub fn from_frame(frame: Mat4, projection: Projection) -> CameraView {
        CameraView { view: rigid_inverse(frame), projection, eye: frame.w_axis.truncate() }
    }
}

/// Vertical field of view of every perspective camera (the book's client uses 45°).
pub const FOV_Y: f32 = std::f32::consts::FRAC_PI_4;
pub const CHASE_NEAR: f32 = 0.1;
pub const CHASE_FAR: f32 = 500.0;
pub const DRIVER_NEAR: f32 = 0.1;
pub const DRIVER_FAR: f32 = 500.0;
pub const PHOTOGRAPHER_NEAR: f32 = 0.1;
pub const PHOTOGRAPHER_FAR: f32 = 500.0;
pub const OBSERVER_NEAR: f32 = 0.1;
pub const OBSERVER_FAR: f32 = 1000.0;

fn perspective(near: f32, far: f32) -> Projection {
    Projection::Perspective { fov_y: FOV_Y, near, far }
}

/// The inverse of a rotation plus translation, [Rᵀ | −Rᵀo] (book §4.6.1): a transpose instead of
/// the general inverse the book's chase camera calls.
pub fn rigid_inverse(frame: Mat4) -> Mat4 {
    let rotation_inverse = Mat3::from_mat4(frame).transpose();
    Mat4::from_mat3_translation(rotation_inverse, -(rotation_inverse * frame.w_axis.truncate()))
}

/// The camera rotation for a heading `yaw` about world +y and a `pitch` above the horizon, built
/// as in book eq. 4.12–4.13: the view direction first, then x from world up, so there is no roll.
/// It equals R_y(yaw) · R_x(pitch), the book's incremental form (eq. 4.14) summed.
pub fn level_rotation(yaw: f32, pitch: f32) -> Mat3 {
    let back = Vec3::new(yaw.sin() * pitch.cos(), -pitch.sin(), yaw.cos() * pitch.cos());
    let right = Vec3::Y.cross(back).normalize();
    Mat3::from_cols(right, back.cross(right), back)
}

/// Yaw and pitch of a view direction, the inverse of [`level_rotation`]; `None` for a zero vector.
pub fn yaw_pitch_of(direction: Vec3) -> Option<(f32, f32)> {
    let forward = direction.try_normalize()?;
    let pitch = forward.y.clamp(-1.0, 1.0).asin().clamp(-MAX_PITCH, MAX_PITCH);
    Some(((-forward.x).atan2(-forward.z), pitch))
}

/// Pitch limit of every mouse-driven camera: at ±90° the x axis from world up is undefined
/// (book §4.11.1).
pub const MAX_PITCH: f32 = 89.9f32.to_radians();

// ---------------------------------------------------------------------------------------------
// Top view (book §4.8.3)

/// Space left around the race bbox by the top view, metres, so the outer curbs and the tallest
/// roofs are not cut by the screen edge or the clipping planes.
pub const TOP_MARGIN: f32 = 1.0;

/// The overhead orthographic view, with the book's errors fixed (spec §2.2, §7): centred on the
/// bbox centre rather than the world origin, a right-handed view looking down −y with world −z up
/// on screen, the whole bbox fitted in any `aspect`, and near/far spanning the bbox height.
pub fn top_view(bbox: &Aabb, aspect: f32) -> CameraView {
    let centre = bbox.center();
    let size = bbox.size();
    let eye = Vec3::new(centre.x, bbox.max.y + TOP_MARGIN, centre.z);
    let projection = Projection::Orthographic {
        half_width: 0.5 * size.x + TOP_MARGIN,
        half_height: 0.5 * size.z + TOP_MARGIN,
        near: 0.0,
        far: size.y + 2.0 * TOP_MARGIN,
    };
    CameraView { view: look_to_mat4(eye, Vec3::NEG_Y, Vec3::NEG_Z), projection: projection.fitted(aspect), eye }
}

// ---------------------------------------------------------------------------------------------
// Chase and driver cameras: fixed frames in car space (book §4.10.1, §5.3.4)

/// Where the chase camera sits in the car frame: above and behind (+z) the car, as in the book's
/// client. The book's text puts it at (0, 3, 1.5) and tilts it by −20° in its formula and code but
/// −30° in one sentence (spec §7); we follow the client's code instead.
pub const CHASE_OFFSET: Vec3 = Vec3::new(0.0, 2.5, 4.5);
/// Downward tilt of the chase camera, radians (the client's ~15°).
pub const CHASE_TILT: f32 = 15.0f32.to_radians();

/// The driver's eye in the car frame: centred, 1.1 m up, inside the 2×1×4 body (top at 1.3 m),
/// which the renderer must not draw from inside (or must cull, all its faces being back faces).
pub const DRIVER_EYE: Vec3 = Vec3::new(0.0, 1.1, 0.0);
/// Downward tilt of the driver camera, radians: enough to see the road from about 4 m ahead
/// above the cockpit's dashboard ([`crate::cockpit::DASHBOARD_TOP`]).
pub const DRIVER_TILT: f32 = 5.0f32.to_radians();

/// The chase camera frame in car space: T(offset) · R_x(−tilt) (book §4.10.1).
pub fn chase_frame() -> Mat4 {
    Mat4::from_translation(CHASE_OFFSET) * Mat4::from_rotation_x(-CHASE_TILT)
}

/// The driver camera frame in car space, built like the chase camera (book §5.3.4).
pub fn driver_frame() -> Mat4 {
    Mat4::from_translation(DRIVER_EYE) * Mat4::from_rotation_x(-DRIVER_TILT)
}

/// `car_frame` must be rigid (the simulation's frames are).
pub fn chase_view(car_frame: Mat4) -> CameraView {
    CameraView::from_frame(car_frame * chase_frame(), perspective(CHASE_NEAR, CHASE_FAR))
}

pub fn driver_view(car_frame: Mat4) -> CameraView {
    CameraView::from_frame(car_frame * driver_frame(), perspective(DRIVER_NEAR, DRIVER_FAR))
}

// ---------------------------------------------------------------------------------------------
// Photographer (book §4.11.2)

/// The photographer's eye height limits, metres (book §4.11.2).
pub const PHOTOGRAPHER_MIN_HEIGHT: f32 = 0.5;
pub const PHOTOGRAPHER_MAX_HEIGHT: f32 = 1.8;
/// Q/E speed: the book's 0.1 m per frame at the simulation's 60 Hz, scaled by the frame time.
pub const PHOTOGRAPHER_LIFT_SPEED: f32 = 0.1 / crate::sim::STEP;
/// Mouse drag to rotation: 10 pixels per degree (book §4.11.2).
pub const PHOTOGRAPHER_PIXELS_PER_RADIAN: f32 = 10.0 * 180.0 / std::f32::consts::PI;

/// A camera on a tripod beside the track. Q/E move it along world y (the book moves along its
/// own up axis, which drifts sideways once it is tilted); a drag turns it, yaw about world y and
/// pitch about its own x, as in book eq. 4.14, stored as the two summed angles so the frame
/// stays exactly orthonormal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Photographer {
    pub position: Vec3,
    pub yaw: f32,
    pub pitch: f32,
    /// Looks at the car every frame (up = +y) while set.
    pub locked: bool,
    drag_from: Option<Vec2>,
}

impl Photographer {
    /// At `position` (its height clamped to the limits), unlocked, facing `target`.
    pub fn new(position: Vec3, target: Vec3) -> Photographer {
        let mut photographer = Photographer { position, yaw: 0.0, pitch: 0.0, locked: false, drag_from: None };
        photographer.lift(0.0);
        photographer.aim_at(target);
        photographer
    }

    /// Moves along world y, staying within the height limits.
    pub fn lift(&mut self, metres: f32) {
        self.position.y = (self.position.y + metres).clamp(PHOTOGRAPHER_MIN_HEIGHT, PHOTOGRAPHER_MAX_HEIGHT);
    }

    /// Turns to face `target`; keeps the current angles when the target is at the eye.
    pub fn aim_at(&mut self, target: Vec3) {
        if let Some((yaw, pitch)) = yaw_pitch_of(target - self.position) {
            self.yaw = yaw;
            self.pitch = pitch;
        }
    }

    /// Starts a drag, unless locked: the book means to ignore the mouse then, but tests a misspelt
    /// flag (spec §7).
    pub fn begin_drag(&mut self, at: Vec2) {
        if !self.locked {
            self.drag_from = Some(at);
        }
    }

    /// Dragging right turns right, dragging down tilts down.
    pub fn drag_to(&mut self, at: Vec2) {
        if let Some(from) = self.drag_from {
            let delta = (at - from) / PHOTOGRAPHER_PIXELS_PER_RADIAN;
            self.yaw = (self.yaw - delta.x).rem_euclid(std::f32::consts::TAU);
            self.pitch = (self.pitch - delta.y).clamp(-MAX_PITCH, MAX_PITCH);
            self.drag_from = Some(at);
        }
    }

    pub fn end_drag(&mut self) {
        self.drag_from = None;
    }

    /// Locked: looks at `car_position`; unlocked: along its own −z.
    pub fn view(&self, car_position: Vec3) -> CameraView {
        let mut aimed = *self;
        if self.locked {
            aimed.aim_at(car_position);
        }
        let frame = Mat4::from_mat3_translation(level_rotation(aimed.yaw, aimed.pitch), self.position);
        CameraView::from_frame(frame, perspective(PHOTOGRAPHER_NEAR, PHOTOGRAPHER_FAR))
    }
}

// ---------------------------------------------------------------------------------------------
// Observer (book §4.11.1, §4.11.3)

/// W/A/S/D flying speed, m/s (the car's terminal speed, so the observer can follow it).
pub const OBSERVER_SPEED: f32 = 20.0;
/// Mouse look: a drag across the whole viewport width turns by this yaw (the book's maxYaw) …
pub const OBSERVER_YAW_PER_WIDTH: f32 = std::f32::consts::PI;
/// … and one across its height by this pitch (the book's maxPitch).
pub const OBSERVER_PITCH_PER_HEIGHT: f32 = std::f32::consts::FRAC_PI_2;
/// Trackball radius in the units of [`trackball_point`] (1 = half the viewport's shorter side).
pub const TRACKBALL_RADIUS: f32 = 1.0;

/// What a mouse drag does to the observer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ObserverMode {
    /// Mouse look (book §4.11.1).
    Fly,
    /// Virtual trackball turning the world about a pivot (book §4.11.3).
    Trackball,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum ObserverDrag {
    /// Mouse look from the angles the drag started with.
    Look { from: Vec2, yaw: f32, pitch: f32 },
    /// Trackball rotation in view space from the drag start to the mouse, about `pivot` (world).
    Orbit { from: Vec2, pivot: Vec3, rotation: Quat },
}

/// A free debugging camera. Its orientation is a full rotation because a trackball drag may roll
/// it; the next mouse look levels it again (x rebuilt from world up).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Observer {
    pub position: Vec3,
    /// Rotation of the camera frame (columns right, up, back).
    pub orientation: Quat,
    pub mode: ObserverMode,
    /// The trackball's centre; `None` turns the world about the car (the book names no pivot).
    pub pivot: Option<Vec3>,
    drag: Option<ObserverDrag>,
}

impl Observer {
    /// At `position`, level, facing `target`.
    pub fn new(position: Vec3, target: Vec3) -> Observer {
        let (yaw, pitch) = yaw_pitch_of(target - position).unwrap_or((0.0, 0.0));
        Observer {
            position,
            orientation: Quat::from_mat3(&level_rotation(yaw, pitch)),
            mode: ObserverMode::Fly,
            pivot: None,
            drag: None,
        }
    }

    /// Moves by `offset` given in view space (book eq. 4.11: +x right, −z forward).
    pub fn fly(&mut self, offset: Vec3) {
        self.position += self.orientation * offset;
    }

    /// Ends any drag, then switches mode.
    pub fn set_mode(&mut self, mode: ObserverMode) {
        self.end_drag();
        self.mode = mode;
    }

    pub fn begin_drag(&mut self, at: Vec2, car_position: Vec3) {
        self.end_drag();
        self.drag = Some(match self.mode {
            ObserverMode::Fly => {
                let forward = self.orientation * Vec3::NEG_Z;
                let (yaw, pitch) = yaw_pitch_of(forward).unwrap_or((0.0, 0.0));
                ObserverDrag::Look { from: at, yaw, pitch }
            }
            ObserverMode::Trackball => {
                ObserverDrag::Orbit { from: at, pivot: self.pivot.unwrap_or(car_position), rotation: Quat::IDENTITY }
            }
        });
    }

    /// `viewport` is the window size in pixels; a drag in an empty (minimised) window is ignored.
    pub fn drag_to(&mut self, at: Vec2, viewport: Vec2) {
        if viewport.min_element() <= 0.0 {
            return;
        }
        match &mut self.drag {
            Some(ObserverDrag::Look { from, yaw, pitch }) => {
                // Mouse right turns right, mouse down looks down (book §4.11.1, angles accumulated).
                let delta = at - *from;
                let yaw = (*yaw - delta.x * OBSERVER_YAW_PER_WIDTH / viewport.x).rem_euclid(std::f32::consts::TAU);
                let pitch = (*pitch - delta.y * OBSERVER_PITCH_PER_HEIGHT / viewport.y).clamp(-MAX_PITCH, MAX_PITCH);
                self.orientation = Quat::from_mat3(&level_rotation(yaw, pitch));
            }
            Some(ObserverDrag::Orbit { from, rotation, .. }) => {
                let start = trackball_point(*from, viewport);
                *rotation = trackball_rotation(start, trackball_point(at, viewport), TRACKBALL_RADIUS);
            }
            None => {}
        }
    }

    /// Ends a drag; a trackball rotation is baked into the camera (book §4.11.3), so the view
    /// does not change on release.
    pub fn end_drag(&mut self) {
        if let Some(ObserverDrag::Orbit { .. }) = self.drag {
            let frame = rigid_inverse(self.view().view);
            self.position = frame.w_axis.truncate();
            self.orientation = Quat::from_mat3(&Mat3::from_mat4(frame)).normalize();
        }
        self.drag = None;
    }

    fn frame(&self) -> Mat4 {
        Mat4::from_rotation_translation(self.orientation, self.position)
    }

    /// While a trackball drag is on, its rotation turns the world right after the view transform,
    /// about the pivot seen in view space (book §4.11.3).
    pub fn view(&self) -> CameraView {
        let mut view = CameraView::from_frame(self.frame(), perspective(OBSERVER_NEAR, OBSERVER_FAR));
        if let Some(ObserverDrag::Orbit { pivot, rotation, .. }) = self.drag {
            let pivot_in_view = view.view.transform_point3(pivot);
            let world_turn = Mat4::from_translation(pivot_in_view)
                * Mat4::from_quat(rotation)
                * Mat4::from_translation(-pivot_in_view);
            view.view = world_turn * view.view;
            view.eye = rigid_inverse(view.view).w_axis.truncate();
        }
        view
    }
}

/// A mouse position (pixels, y down) on the trackball plane: origin at the viewport centre, y up,
/// half the shorter side = 1, so the ball stays round in any aspect.
pub fn trackball_point(at: Vec2, viewport: Vec2) -> Vec2 {
    let half = 0.5 * viewport;
    let scale = half.min_element();
    Vec2::new((at.x - half.x) / scale, (half.y - at.y) / scale)
}

/// Height of the trackball surface over the plane point `p` (book §4.11.3): a sphere of `radius`
/// near the centre, joined at radius r/√2 to the hyperbola z = (r²/2)/|p|, so every mouse position
/// has a point and the rim has no steep edge.
pub fn trackball_surface_z(p: Vec2, radius: f32) -> f32 {
    let squared = p.length_squared();
    let half_r2 = 0.5 * radius * radius;
    if squared < half_r2 { (radius * radius - squared).sqrt() } else { half_r2 / squared.sqrt() }
}

/// The view-space rotation of a trackball drag from `from` to `to` (plane points): about the cross
/// product of the two surface points (lost from the printed eq. 4.15), by the arc length
/// |p1' − p0'| / r.
pub fn trackball_rotation(from: Vec2, to: Vec2, radius: f32) -> Quat {
    let p0 = from.extend(trackball_surface_z(from, radius));
    let p1 = to.extend(trackball_surface_z(to, radius));
    match p0.cross(p1).try_normalize() {
        Some(axis) => Quat::from_axis_angle(axis, p0.distance(p1) / radius),
        None => Quat::IDENTITY,
    }
}

// ---------------------------------------------------------------------------------------------
// Input and the controller

/// The keys the cameras and the car listen to (the app maps its window keys onto these).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Key {
    W,
    A,
    S,
    D,
    Q,
    E,
    L,
    U,
    T,
    C,
    Up,
    Down,
    Left,
    Right,
    Digit1,
    Digit2,
    Digit3,
    Digit4,
    Digit5,
}

impl Key {
    fn bit(self) -> u32 {
        1 << self as u32
    }
}

/// The camera a key switches to from `current`: 1–5 in [`CameraKind::ALL`] order, C the next one.
pub fn camera_for_key(key: Key, current: CameraKind) -> Option<CameraKind> {
    let index = match key {
        Key::Digit1 => 0,
        Key::Digit2 => 1,
        Key::Digit3 => 2,
        Key::Digit4 => 3,
        Key::Digit5 => 4,
        Key::C => return Some(current.next()),
        _ => return None,
    };
    Some(CameraKind::ALL[index])
}

/// The car's controls from the held keys (book §2.5.3): arrows always, W/A/S/D unless the
/// observer camera is active and flies with them.
pub fn car_controls_from_keys(is_held: impl Fn(Key) -> bool, active: CameraKind) -> Controls {
    let wasd = active != CameraKind::Observer;
    let pressed = |arrow: Key, letter: Key| is_held(arrow) || (wasd && is_held(letter));
    Controls::keys(
        pressed(Key::Up, Key::W),
        pressed(Key::Down, Key::S),
        pressed(Key::Left, Key::A),
        pressed(Key::Right, Key::D),
    )
}

/// All the cameras, the active one, and the input state they share. See the module docs for the
/// key bindings.
#[derive(Clone, Debug, PartialEq)]
pub struct Cameras {
    pub active: CameraKind,
    pub photographer: Photographer,
    pub observer: Observer,
    held_keys: u32,
    /// The car position of the latest `update`, the observer's default trackball pivot.
    car_position: Vec3,
}

impl Cameras {
    /// Starts on the chase camera; the photographer and observer face the car's start.
    pub fn new(race: &Race) -> Cameras {
        let car = race.start.position;
        Cameras {
            active: CameraKind::Chase,
            photographer: Photographer::new(race.photographer_position, car),
            observer: Observer::new(race.observer_position, car),
            held_keys: 0,
            car_position: car,
        }
    }

    /// The active camera's view.
    pub fn view(&self, car_frame: Mat4, race: &Race, aspect: f32) -> CameraView {
        self.view_of(self.active, car_frame, race, aspect)
    }

    /// Any camera's view, active or not (`aspect` = viewport width / height).
    pub fn view_of(&self, kind: CameraKind, car_frame: Mat4, race: &Race, aspect: f32) -> CameraView {
        match kind {
            CameraKind::Top => top_view(&race.bbox, aspect),
            CameraKind::Chase => chase_view(car_frame),
            CameraKind::Photographer => self.photographer.view(car_frame.w_axis.truncate()),
            CameraKind::Observer => self.observer.view(),
            CameraKind::Driver => driver_view(car_frame),
        }
    }

    /// Switches camera, ending any drag so nothing keeps moving unseen.
    pub fn select(&mut self, kind: CameraKind) {
        self.photographer.end_drag();
        self.observer.end_drag();
        self.active = kind;
    }

    /// Forgets every held key and ends any drag, e.g. when the window loses focus and will not
    /// see the releases.
    pub fn release_all(&mut self) {
        self.held_keys = 0;
        self.photographer.end_drag();
        self.observer.end_drag();
    }

    pub fn is_held(&self, key: Key) -> bool {
        self.held_keys & key.bit() != 0
    }

    /// Records a key press or release; returns whether a camera consumed it (the car gets the
    /// rest, through [`Cameras::car_controls`]).
    pub fn key(&mut self, key: Key, pressed: bool) -> bool {
        if pressed {
            self.held_keys |= key.bit();
        } else {
            self.held_keys &= !key.bit();
        }
        if let Some(kind) = camera_for_key(key, self.active) {
            if pressed {
                self.select(kind);
            }
            return true;
        }
        match (self.active, key) {
            (CameraKind::Observer, Key::W | Key::A | Key::S | Key::D) => true,
            (CameraKind::Observer, Key::T) => {
                if pressed {
                    let mode = match self.observer.mode {
                        ObserverMode::Fly => ObserverMode::Trackball,
                        ObserverMode::Trackball => ObserverMode::Fly,
                    };
                    self.observer.set_mode(mode);
                }
                true
            }
            (CameraKind::Photographer, Key::Q | Key::E) => true,
            (CameraKind::Photographer, Key::L | Key::U) => {
                if pressed {
                    self.photographer.end_drag();
                    self.photographer.locked = key == Key::L;
                }
                true
            }
            _ => false,
        }
    }

    /// The car's controls for this step from the held keys.
    pub fn car_controls(&self) -> Controls {
        car_controls_from_keys(|key| self.is_held(key), self.active)
    }

    /// Any mouse button starts (or ends) a drag of the active camera at (`x`, `y`) pixels.
    pub fn mouse_button(&mut self, pressed: bool, x: f32, y: f32) {
        let at = Vec2::new(x, y);
        match (self.active, pressed) {
            (CameraKind::Photographer, true) => self.photographer.begin_drag(at),
            (CameraKind::Observer, true) => self.observer.begin_drag(at, self.car_position),
            (_, false) => {
                self.photographer.end_drag();
                self.observer.end_drag();
            }
            _ => {}
        }
    }

    pub fn mouse_move(&mut self, x: f32, y: f32, viewport_w: f32, viewport_h: f32) {
        let at = Vec2::new(x, y);
        match self.active {
            CameraKind::Photographer => self.photographer.drag_to(at),
            CameraKind::Observer => self.observer.drag_to(at, Vec2::new(viewport_w, viewport_h)),
            _ => {}
        }
    }

    /// Per-frame motion of the active camera from the held keys, `dt` seconds after the last frame.
    pub fn update(&mut self, dt: f32, car_frame: Mat4) {
        self.car_position = car_frame.w_axis.truncate();
        let axis =
            |positive: Key, negative: Key| self.is_held(positive) as i32 as f32 - self.is_held(negative) as i32 as f32;
        match self.active {
            CameraKind::Photographer => {
                self.photographer.lift(axis(Key::Q, Key::E) * PHOTOGRAPHER_LIFT_SPEED * dt);
                if self.photographer.locked {
                    // Keeps the angles on the car, so unlocking does not jump.
                    self.photographer.aim_at(self.car_position);
                }
            }
            CameraKind::Observer => {
                let direction = Vec3::new(axis(Key::D, Key::A), 0.0, axis(Key::S, Key::W)).normalize_or_zero();
                self.observer.fly(direction * OBSERVER_SPEED * dt);
            }
            _ => {}
        }
    }
}
