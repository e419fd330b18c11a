//! The race model of the book's Appendix A: everything in a race except the players.
//! Units are metres, y is up, the ground is the XZ plane.

use glam::{Mat4, Vec3};
use serde::{Deserialize, Serialize};

/// A whole race as loaded from a file (ours or the book's) and validated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Race {
    pub name: String,
    /// Every element of the race lies inside this box (Appendix A.1 promises it).
    pub bbox: Aabb,
    pub track: Track,
    #[serde(default)]
    pub tunnels: Vec<Tunnel>,
    #[serde(default)]
    pub buildings: Vec<Building>,
    #[serde(default)]
    pub trees: Vec<Tree>,
    #[serde(default)]
    pub lamps: Vec<Lamp>,
    #[serde(default)]
    pub area_lights: Vec<AreaLight>,
    pub weather: Weather,
    pub start: StartPose,
    pub photographer_position: Vec3,
    pub observer_position: Vec3,
    /// Physical constants of the players' cars (book Appendix A.2).
    #[serde(default)]
    pub car: crate::sim::PhysicsStatic,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    pub fn contains(&self, p: Vec3, tolerance: f32) -> bool {
        p.cmpge(self.min - Vec3::splat(tolerance)).all() && p.cmple(self.max + Vec3::splat(tolerance)).all()
    }
    pub fn center(&self) -> Vec3 {
        0.5 * (self.min + self.max)
    }
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }
    /// The eight corners; bit 0 of the index picks max x, bit 1 max y, bit 2 max z.
    pub fn corners(&self) -> [Vec3; 8] {
        std::array::from_fn(|corner| {
            let pick = |bit: usize, lo: f32, hi: f32| if corner & bit == 0 { lo } else { hi };
            Vec3::new(pick(1, self.min.x, self.max.x), pick(2, self.min.y, self.max.y), pick(4, self.min.z, self.max.z))
        })
    }
    /// The box around this box's eight corners moved by `m`.
    pub fn transformed(&self, m: glam::Mat4) -> Aabb {
        let moved = self.corners().map(|p| m.transform_point3(p));
        let min = moved.iter().fold(Vec3::splat(f32::INFINITY), |a, &p| a.min(p));
        let max = moved.iter().fold(Vec3::splat(f32::NEG_INFINITY), |a, &p| a.max(p));
        Aabb { min, max }
    }
}

/// The road: point `i` of `left` faces point `i` of `right`. The loop is closed: the last pair
/// joins the first (a repeated first pair, as in the book's files, is removed on import).
/// Walking in index order the left curb is on the driver's left.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Track {
    pub left: Vec<Vec3>,
    pub right: Vec<Vec3>,
}

/// A tunnel: an open strip of curbs like the track, with walls and a ceiling at `height`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tunnel {
    pub left: Vec<Vec3>,
    pub right: Vec<Vec3>,
    pub height: f32,
}

/// A building: a simple polygon on the ground (stored counter-clockwise seen from above, +y)
/// with one roof height per corner, so roofs may slope or step. Concave footprints are allowed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Building {
    pub footprint: Vec<Vec3>,
    pub heights: Vec<f32>,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tree {
    pub position: Vec3,
    pub height: f32,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lamp {
    pub position: Vec3,
    pub height: f32,
}

/// A rectangle in the XZ plane of `frame`, centred on its origin, `size[0]` along the frame's
/// x axis and `size[1]` along its z axis, emitting `color` (Appendix A.1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AreaLight {
    pub frame: Mat4,
    pub size: [f32; 2],
    pub color: [f32; 3],
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Weather {
    /// Unit vector pointing from the ground towards the sun.
    pub sun_direction: Vec3,
    /// 0 clear … 1 very cloudy.
    pub cloud_density: f32,
    /// 0 none … 1 storm.
    pub rain_strength: f32,
}

/// Where the car starts. `heading` is in radians about +y; the car's forward direction is
/// `(sin heading, 0, cos heading)` (see `sim::forward_from_heading`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartPose {
    pub position: Vec3,
    pub heading: f32,
}
