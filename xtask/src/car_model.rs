//! `cargo xtask car`: our own low-poly car as a binary glTF 2.0 file, `assets/car.glb`, built from
//! code so the asset has a source and the same bytes come out of every run.
//!
//! Car space: y up, forward −z, the wheels touch y = 0; about 4.2 m long, 1.8 m wide and 1.4 m
//! tall, so it takes the place of the book's 2×1×4 box car. The nodes are a root `car` whose
//! children are the body, the four window panes, the four wheels (each with its origin on its
//! axle, so it can spin) and the four lights.

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};
use serde_json::{Value, json};

/// Segments around a wheel: round enough at race distance, cheap enough for four of them.
const WHEEL_SEGMENTS: usize = 20;
const WHEEL_RADIUS: f32 = 0.33;
const WHEEL_WIDTH: f32 = 0.22;
/// How far panes and rims stand off the surface behind them, so they never fight it for depth.
const STAND_OFF: f32 = 0.01;

const GLB_MAGIC: &[u8; 4] = b"glTF";
const GLB_VERSION: u32 = 2;
const CHUNK_JSON: &[u8; 4] = b"JSON";
const CHUNK_BIN: &[u8; 4] = b"BIN\0";
const COMPONENT_FLOAT: u32 = 5126;
const COMPONENT_UNSIGNED_SHORT: u32 = 5123;
const TARGET_ARRAY_BUFFER: u32 = 34962;
const TARGET_ELEMENT_ARRAY_BUFFER: u32 = 34963;
const MODE_TRIANGLES: u32 = 4;

pub fn asset_path() -> PathBuf {
    crate::workspace_root().join("assets/car.glb")
}

/// Writes the asset and says what went into it.
pub fn write(path: &Path) -> Result<String, String> {
    let car = Car::build();
    let bytes = car.to_glb();
    std::fs::write(path, &bytes).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(format!(
        "wrote {}: {} bytes, {} triangles drawn, {} meshes, {} materials",
        path.display(),
        bytes.len(),
        car.triangles_drawn(),
        car.meshes.len(),
        Material::ALL.len()
    ))
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Material {
    Paint,
    /// The dark plastic underbody between the wheels.
    Trim,
    Glass,
    Rubber,
    Chrome,
    Headlight,
    TailLight,
}

impl Material {
    const ALL: [Material; 7] = [
        Material::Paint,
        Material::Trim,
        Material::Glass,
        Material::Rubber,
        Material::Chrome,
        Material::Headlight,
        Material::TailLight,
    ];

    fn index(self) -> usize {
        Material::ALL.iter().position(|&m| m == self).expect("every material is in ALL")
    }

    fn to_json(self) -> Value {
        let pbr = |name: &str, color: [f64; 4], metallic: f64, roughness: f64| {
            json!({
                "name": name,
                "pbrMetallicRoughness": {
                    "baseColorFactor": color,
                    "metallicFactor": metallic,
                    "roughnessFactor": roughness,
                },
            })
        };
        let mut material = match self {
            // The paint's colour is in the livery (`livery`), which the factor leaves as it is.
            Material::Paint => pbr("body_paint", [1.0, 1.0, 1.0, 1.0], 0.6, 0.35),
            Material::Trim => pbr("trim", [0.05, 0.05, 0.05, 1.0], 0.0, 0.6),
            Material::Glass => pbr("glass", [0.10, 0.14, 0.20, 0.5], 0.0, 0.05),
            Material::Rubber => pbr("tyre_rubber", [0.02, 0.02, 0.02, 1.0], 0.0, 0.9),
            Material::Chrome => pbr("chrome", [0.80, 0.80, 0.82, 1.0], 1.0, 0.15),
            Material::Headlight => pbr("headlight", [1.0, 1.0, 1.0, 1.0], 0.0, 0.2),
            Material::TailLight => pbr("tail_light", [0.60, 0.02, 0.02, 1.0], 0.0, 0.3),
        };
        match self {
            Material::Paint => material["pbrMetallicRoughness"]["baseColorTexture"] = json!({ "index": LIVERY }),
            Material::Glass => material["alphaMode"] = json!("BLEND"),
            Material::Rubber => material["normalTexture"] = json!({ "index": TREAD }),
            Material::Headlight | Material::TailLight => {
                let factor = if self == Material::Headlight { [1.0, 1.0, 0.9] } else { [0.9, 0.0, 0.0] };
                material["emissiveFactor"] = json!(factor);
                material["emissiveTexture"] = json!({ "index": LENS });
            }
            _ => {}
        }
        material
    }

    /// How the material's primitives get their uvs.
    fn mapping(self) -> Mapping {
        match self {
            Material::Paint => Mapping::Livery,
            Material::Rubber => Mapping::Tread,
            Material::Headlight | Material::TailLight => Mapping::Lens,
            Material::Trim | Material::Glass | Material::Chrome => Mapping::Metres,
        }
    }
}

/// The model's textures, in the file's `textures` (and `images`) order.
const LIVERY: usize = 0;
const TREAD: usize = 1;
const LENS: usize = 2;

/// The livery: 512 × 256 sRGB. Its top half is the body's sides, seen from outside (front to
/// the left on the left side, to the right on the right one), from `LIVERY_TOP` down to
/// `LIVERY_BOTTOM`; its bottom half the hood, roof, trunk and ends, across the car, with two
/// white stripes along it.
const LIVERY_SIZE: (usize, usize) = (512, 256);
const LIVERY_TOP: f32 = 1.45;
const LIVERY_BOTTOM: f32 = 0.35;
/// The race number's white disc on each door, in metres along the car and up.
const ROUNDEL_CENTRE: Vec2 = Vec2::new(0.0, 0.57);
const ROUNDEL_RADIUS: f32 = 0.15;
/// Tread blocks repeat this many times round a tyre; the image's first `TREAD_WIDTH` of u is
/// the tread, the rest is flat (where the sidewalls' uvs lie).
const TREAD_REPEATS: f32 = 6.0;
const TREAD_WIDTH: f32 = 0.75;

/// How a primitive's uvs are made.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Mapping {
    /// Metres on the axis plane the surface faces most (`box_mapped_uv`): untextured parts.
    Metres,
    /// The livery: sides on its top half, every other face on its bottom half.
    Livery,
    /// Across the tread and round the wheel; the sidewalls on the image's flat strip.
    Tread,
    /// A lamp's outer face (±z) over the whole lens image; its other faces, sunk in the body,
    /// on the image's dim middle row.
    Lens,
}

impl Mapping {
    /// The uv of a corner at `position` of a face facing `outward` whose centre is `centre`, in
    /// glTF's convention (v down the image). A face's corners take angles near its centre's,
    /// so the face across a wheel's seam does not span the whole image.
    fn uv(self, position: Vec3, outward: Vec3, centre: Vec3, size: Vec3) -> Vec2 {
        let n = outward.abs();
        let sideways = n.x >= n.y && n.x >= n.z;
        match self {
            Mapping::Metres => box_mapped_uv(position, outward),
            Mapping::Livery if sideways => {
                let along = (position.z + BODY_HALF_LENGTH) / (2.0 * BODY_HALF_LENGTH);
                let u = if outward.x < 0.0 { along } else { 1.0 - along };
                Vec2::new(u, 0.5 * (LIVERY_TOP - position.y) / (LIVERY_TOP - LIVERY_BOTTOM))
            }
            Mapping::Livery => Vec2::new(
                (position.x + BODY_HALF_WIDTH) / (2.0 * BODY_HALF_WIDTH),
                0.5 + 0.5 * (position.z + BODY_HALF_LENGTH) / (2.0 * BODY_HALF_LENGTH),
            ),
            Mapping::Tread if sideways => Vec2::new(0.5 * (1.0 + TREAD_WIDTH), 0.5),
            Mapping::Tread => {
                let angle = |p: Vec3| f64::from(p.z).atan2(f64::from(p.y));
                let (reference, mut turn) = (angle(centre), angle(position));
                let tau = std::f64::consts::TAU;
                if turn - reference > tau / 2.0 {
                    turn -= tau;
                } else if reference - turn > tau / 2.0 {
                    turn += tau;
                }
                let around = (turn / tau) as f32 * TREAD_REPEATS;
                Vec2::new(TREAD_WIDTH * (position.x / WHEEL_WIDTH + 0.5), around)
            }
            Mapping::Lens if n.z >= n.x && n.z >= n.y => {
                Vec2::new(position.x / size.x + 0.5, 0.5 - position.y / size.y)
            }
            Mapping::Lens => Vec2::new(0.5, 0.5),
        }
    }
}

/// The livery's texels (see `LIVERY_SIZE`).
fn livery() -> crate::textures::Generated {
    use crate::textures::{image, mix, png, rgb};
    let (width, height) = LIVERY_SIZE;
    // The old factor (0.70, 0.05, 0.04) in sRGB, so lit views keep the red they had.
    let paint = rgb(218, 63, 56);
    let white = rgb(240, 240, 236);
    let ink = rgb(16, 16, 18);
    let texels = image(width, height, |u, v, _, _| {
        if v < 0.5 {
            // The side: metres along the car from its middle, and up.
            let along = u * 2.0 * BODY_HALF_LENGTH - BODY_HALF_LENGTH;
            let up = LIVERY_TOP - 2.0 * v * (LIVERY_TOP - LIVERY_BOTTOM);
            let p = Vec2::new(along, up) - ROUNDEL_CENTRE;
            let belt_stripe = (0.78..0.83).contains(&up);
            if p.length() < ROUNDEL_RADIUS {
                // A 7 in the disc: a bar on top and a stroke down to the left.
                let glyph = p / ROUNDEL_RADIUS;
                let bar = (0.34..0.52).contains(&glyph.y) && (-0.4..0.4).contains(&glyph.x);
                let stroke = distance_to_segment(glyph, Vec2::new(0.4, 0.43), Vec2::new(-0.12, -0.6)) < 0.09;
                if bar || stroke { ink } else { white }
            } else if belt_stripe {
                white
            } else {
                paint
            }
        } else {
            // Across the car: two stripes either side of the middle.
            let across = (u - 0.5).abs() * 2.0 * BODY_HALF_WIDTH;
            mix(paint, white, if (0.06..0.16).contains(&across) { 1.0 } else { 0.0 })
        }
    });
    png("livery.png", width, &texels)
}

/// The tread's normal map, 128 × 128: two grooves round the tyre and slanted ones across it,
/// within the first `TREAD_WIDTH` of u; flat beyond. Green points up the image, as glTF's do.
fn tread_normals() -> crate::textures::Generated {
    use crate::textures::{Field, png};
    const SIDE: usize = 128;
    let smooth_step =
        |edge: f32, x: f32| ((x / edge).clamp(0.0, 1.0)).powi(2) * (3.0 - 2.0 * (x / edge).clamp(0.0, 1.0));
    let height = Field::new(SIDE, SIDE, |u, v| {
        if u >= TREAD_WIDTH {
            return 1.0;
        }
        let across = u / TREAD_WIDTH;
        // Distance to the nearest groove, in tread widths; grooves are 0.05 wide.
        let round = [0.33f32, 0.67].iter().map(|g| (across - g).abs()).fold(f32::MAX, f32::min);
        let slant = ((v + 0.35 * (across - 0.5).abs()) * 4.0).fract();
        let lateral = slant.min(1.0 - slant) / 4.0;
        let groove = round.min(lateral);
        smooth_step(0.05, groove - 0.02)
    });
    png("tread_normal.png", SIDE, &height.normals(6.0))
}

/// The lamps' emissive map, 64 × 32: two round projector lenses at full strength on a dimmer
/// housing.
fn lens() -> crate::textures::Generated {
    use crate::textures::{image, png};
    let texels = image(64, 32, |u, v, _, _| {
        let lens = |centre: f32| Vec2::new((u - centre) * 2.0, v - 0.5).length() < 0.32;
        Vec3::splat(if lens(0.27) || lens(0.73) { 1.0 } else { 0.35 })
    });
    png("lens.png", 64, &texels)
}

fn distance_to_segment(p: Vec2, a: Vec2, b: Vec2) -> f32 {
    let t = ((p - a).dot(b - a) / (b - a).length_squared()).clamp(0.0, 1.0);
    p.distance(a + (b - a) * t)
}

/// Whether a loft's side faces show their facets or shade as one smooth surface (tyres, rims).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Sides {
    Flat,
    Smooth,
}

struct Primitive {
    material: Material,
    /// The lamp's size, for its lens mapping.
    size: Vec3,
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    uvs: Vec<Vec2>,
    indices: Vec<u16>,
    /// For a primitive with a normal map: MikkTSpace's, written into the file so that every
    /// renderer reads the map alike (the glTF validator warns where a file leaves them out).
    tangents: Vec<glam::Vec4>,
}

impl Primitive {
    fn new(material: Material) -> Self {
        Primitive {
            material,
            size: Vec3::ONE,
            positions: Vec::new(),
            normals: Vec::new(),
            uvs: Vec::new(),
            indices: Vec::new(),
            tangents: Vec::new(),
        }
    }

    /// MikkTSpace tangents for the first uv set, as the renderer would make them
    /// (`normals::mikktspace_tangents`); vertices whose corners disagree are split.
    fn with_tangents(self) -> Primitive {
        let mesh = nvmc_scene::mesh::Mesh {
            positions: self.positions,
            normals: self.normals,
            uvs: self.uvs,
            indices: self.indices.iter().map(|&i| u32::from(i)).collect(),
            ..Default::default()
        };
        let out = nvmc_scene::normals::mikktspace_tangents(&mesh, 0);
        Primitive {
            material: self.material,
            size: self.size,
            positions: out.positions,
            normals: out.normals,
            uvs: out.uvs,
            indices: out.indices.iter().map(|&i| u16::try_from(i).expect("a primitive fits u16 indices")).collect(),
            tangents: out.tangents,
        }
    }

    /// A convex planar face, wound counter-clockwise seen from outside: away from `interior`.
    fn polygon(&mut self, corners: &[Vec3], interior: Vec3) {
        let normal = outward(newell_normal(corners), centroid(corners) - interior);
        self.face(corners, &vec![normal; corners.len()], normal);
    }

    /// A convex face with a normal per corner, fanned into triangles facing `outward`.
    fn face(&mut self, corners: &[Vec3], normals: &[Vec3], outward: Vec3) {
        let first = u16::try_from(self.positions.len()).expect("a primitive fits u16 indices");
        let (mapping, centre) = (self.material.mapping(), centroid(corners));
        for (&position, &normal) in corners.iter().zip(normals) {
            self.positions.push(position);
            self.normals.push(normal);
            self.uvs.push(mapping.uv(position, outward, centre, self.size));
        }
        let flip = newell_normal(corners).dot(outward) < 0.0;
        for i in 1..corners.len() as u16 - 1 {
            let (b, c) = if flip { (i + 1, i) } else { (i, i + 1) };
            self.indices.extend([first, first + b, first + c]);
        }
    }

    /// The convex solid between two loops of corners with the same count: side quads and both caps.
    fn loft(&mut self, bottom: &[Vec3], top: &[Vec3], sides: Sides) {
        let interior = centroid(&[bottom, top].concat());
        self.polygon(bottom, interior);
        self.polygon(top, interior);
        let count = bottom.len();
        let quad = |i: usize| {
            let next = (i + 1) % count;
            [bottom[i], bottom[next], top[next], top[i]]
        };
        let face_normals: Vec<Vec3> =
            (0..count).map(|i| outward(newell_normal(&quad(i)), centroid(&quad(i)) - interior)).collect();
        for (i, &face_normal) in face_normals.iter().enumerate() {
            let normals = match sides {
                Sides::Flat => [face_normal; 4],
                Sides::Smooth => {
                    // A corner column shares the mean of its two faces' normals, hiding the facets.
                    let column = |i: usize| (face_normals[(i + count - 1) % count] + face_normals[i]).normalize();
                    let (this, next) = (column(i), column((i + 1) % count));
                    [this, next, next, this]
                }
            };
            self.face(&quad(i), &normals, face_normal);
        }
    }

    fn cuboid(&mut self, min: Vec3, max: Vec3) {
        let rectangle = |y: f32| {
            [
                Vec3::new(min.x, y, min.z),
                Vec3::new(max.x, y, min.z),
                Vec3::new(max.x, y, max.z),
                Vec3::new(min.x, y, max.z),
            ]
        };
        self.loft(&rectangle(min.y), &rectangle(max.y), Sides::Flat);
    }

    /// A cylinder around the x axis through the origin.
    fn cylinder(&mut self, radius: f32, width: f32) {
        let ring = |x: f32| -> Vec<Vec3> {
            (0..WHEEL_SEGMENTS)
                .map(|k| {
                    // Angles in f64, rounded once to f32, so every libm gives the same bytes.
                    let angle = std::f64::consts::TAU * k as f64 / WHEEL_SEGMENTS as f64;
                    let radius = f64::from(radius);
                    Vec3::new(x, (radius * angle.cos()) as f32, (radius * angle.sin()) as f32)
                })
                .collect()
        };
        self.loft(&ring(-width / 2.0), &ring(width / 2.0), Sides::Smooth);
    }
}

struct Mesh {
    name: &'static str,
    primitives: Vec<Primitive>,
}

struct Node {
    name: &'static str,
    mesh: usize,
    translation: Vec3,
}

struct Car {
    meshes: Vec<Mesh>,
    /// The root's children; the root itself is written first in the file.
    nodes: Vec<Node>,
}

impl Car {
    fn build() -> Car {
        let mut meshes = Vec::new();
        let mut nodes = Vec::new();
        let mut add_mesh = |mesh: Mesh| {
            meshes.push(mesh);
            meshes.len() - 1
        };

        let (paint, cabin) = body_shell();
        let mut underbody = Primitive::new(Material::Trim);
        // Between the wheels' inner faces (x = ±0.69), up into the shell: the wells' inner walls.
        underbody.cuboid(Vec3::new(-0.66, 0.16, -2.0), Vec3::new(0.66, WHEEL_WELL_TOP + 0.02, 2.0));
        let body = add_mesh(Mesh { name: "body", primitives: vec![paint, underbody] });
        nodes.push(Node { name: "body", mesh: body, translation: Vec3::ZERO });

        for (name, corners) in cabin.panes() {
            let mut pane = Primitive::new(Material::Glass);
            pane.polygon(&corners, cabin.interior());
            let mesh = add_mesh(Mesh { name, primitives: vec![pane] });
            nodes.push(Node { name, mesh, translation: Vec3::ZERO });
        }

        let mut tyre = Primitive::new(Material::Rubber);
        tyre.cylinder(WHEEL_RADIUS, WHEEL_WIDTH);
        let tyre = tyre.with_tangents();
        let mut rim = Primitive::new(Material::Chrome);
        rim.cylinder(0.2, WHEEL_WIDTH + 2.0 * STAND_OFF);
        // One mesh for all four: the wheel is symmetric, so left and right need no mirroring.
        let wheel = add_mesh(Mesh { name: "wheel", primitives: vec![tyre, rim] });
        for (name, x, z) in [
            ("wheel_front_left", -0.8, -1.35),
            ("wheel_front_right", 0.8, -1.35),
            ("wheel_rear_left", -0.8, 1.3),
            ("wheel_rear_right", 0.8, 1.3),
        ] {
            nodes.push(Node { name, mesh: wheel, translation: Vec3::new(x, WHEEL_RADIUS, z) });
        }

        // Small boxes half sunk into the nose and the tail.
        let lamp = |material: Material, size: Vec3| {
            let mut lamp = Primitive { size, ..Primitive::new(material) };
            lamp.cuboid(-size / 2.0, size / 2.0);
            lamp
        };
        let headlight = add_mesh(Mesh {
            name: "headlight",
            primitives: vec![lamp(Material::Headlight, Vec3::new(0.34, 0.1, 0.04))],
        });
        let tail_light = add_mesh(Mesh {
            name: "tail_light",
            primitives: vec![lamp(Material::TailLight, Vec3::new(0.3, 0.1, 0.04))],
        });
        for (name, mesh, translation) in [
            ("headlight_left", headlight, Vec3::new(-0.6, 0.6, -BODY_HALF_LENGTH)),
            ("headlight_right", headlight, Vec3::new(0.6, 0.6, -BODY_HALF_LENGTH)),
            ("tail_light_left", tail_light, Vec3::new(-0.62, 0.64, BODY_HALF_LENGTH)),
            ("tail_light_right", tail_light, Vec3::new(0.62, 0.64, BODY_HALF_LENGTH)),
        ] {
            nodes.push(Node { name, mesh, translation });
        }
        Car { meshes, nodes }
    }

    fn triangles_drawn(&self) -> usize {
        let triangles = |mesh: &Mesh| mesh.primitives.iter().map(|p| p.indices.len() / 3).sum::<usize>();
        self.nodes.iter().map(|node| triangles(&self.meshes[node.mesh])).sum()
    }

    fn to_glb(&self) -> Vec<u8> {
        let mut bin = Vec::new();
        let mut buffer_views = Vec::new();
        let mut accessors = Vec::new();
        // `target` for vertex and index data; an image's view has none.
        let mut view = |bytes: Vec<u8>, target: Option<u32>| {
            let offset = bin.len();
            bin.extend(&bytes);
            // Every view starts 4-byte aligned, as float accessors require.
            bin.resize(bin.len().next_multiple_of(4), 0);
            let mut json = json!({ "buffer": 0, "byteOffset": offset, "byteLength": bytes.len() });
            if let Some(target) = target {
                json["target"] = json!(target);
            }
            buffer_views.push(json);
            buffer_views.len() - 1
        };
        let mut accessor = |json: Value| {
            accessors.push(json);
            accessors.len() - 1
        };

        let mut meshes = Vec::new();
        for mesh in &self.meshes {
            let mut primitives = Vec::new();
            for primitive in &mesh.primitives {
                let count = primitive.positions.len();
                let (min, max) = primitive
                    .positions
                    .iter()
                    .fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(min, max), &p| (min.min(p), max.max(p)));
                let positions =
                    view(f32_bytes(primitive.positions.iter().flat_map(|p| p.to_array())), Some(TARGET_ARRAY_BUFFER));
                let normals =
                    view(f32_bytes(primitive.normals.iter().flat_map(|n| n.to_array())), Some(TARGET_ARRAY_BUFFER));
                let uvs = view(f32_bytes(primitive.uvs.iter().flat_map(|t| t.to_array())), Some(TARGET_ARRAY_BUFFER));
                let indices = view(
                    primitive.indices.iter().flat_map(|i| i.to_le_bytes()).collect(),
                    Some(TARGET_ELEMENT_ARRAY_BUFFER),
                );
                let mut attributes = json!({
                    "POSITION": accessor(json!({
                        "bufferView": positions, "componentType": COMPONENT_FLOAT, "count": count, "type": "VEC3",
                        "min": min.to_array().map(f64::from), "max": max.to_array().map(f64::from),
                    })),
                    "NORMAL": accessor(json!({
                        "bufferView": normals, "componentType": COMPONENT_FLOAT, "count": count, "type": "VEC3",
                    })),
                    "TEXCOORD_0": accessor(json!({
                        "bufferView": uvs, "componentType": COMPONENT_FLOAT, "count": count, "type": "VEC2",
                    })),
                });
                if !primitive.tangents.is_empty() {
                    let tangents = view(
                        f32_bytes(primitive.tangents.iter().flat_map(|t| t.to_array())),
                        Some(TARGET_ARRAY_BUFFER),
                    );
                    attributes["TANGENT"] = json!(accessor(json!({
                        "bufferView": tangents, "componentType": COMPONENT_FLOAT, "count": count, "type": "VEC4",
                    })));
                }
                let indices = accessor(json!({
                    "bufferView": indices, "componentType": COMPONENT_UNSIGNED_SHORT,
                    "count": primitive.indices.len(), "type": "SCALAR",
                }));
                primitives.push(json!({
                    "attributes": attributes,
                    "indices": indices,
                    "material": primitive.material.index(),
                    "mode": MODE_TRIANGLES,
                }));
            }
            meshes.push(json!({ "name": mesh.name, "primitives": primitives }));
        }

        // The images in the binary chunk, in `LIVERY`, `TREAD`, `LENS` order.
        let images: Vec<Value> = [livery(), tread_normals(), lens()]
            .into_iter()
            .map(|image| {
                let view = view(image.png, None);
                json!({ "name": image.name, "bufferView": view, "mimeType": "image/png" })
            })
            .collect();
        // Every map repeats and filters trilinearly (glTF's LINEAR_MIPMAP_LINEAR); the livery
        // and lenses are clamped, so their edges do not bleed across.
        let samplers = json!([
            { "magFilter": 9729, "minFilter": 9987, "wrapS": 33071, "wrapT": 33071 },
            { "magFilter": 9729, "minFilter": 9987 },
        ]);
        let textures = json!([
            { "source": LIVERY, "sampler": 0 },
            { "source": TREAD, "sampler": 1 },
            { "source": LENS, "sampler": 0 },
        ]);

        let mut nodes = vec![json!({ "name": "car", "children": (1..=self.nodes.len()).collect::<Vec<_>>() })];
        for node in &self.nodes {
            let mut json = json!({ "name": node.name, "mesh": node.mesh });
            if node.translation != Vec3::ZERO {
                json["translation"] = json!(node.translation.to_array().map(f64::from));
            }
            nodes.push(json);
        }
        let document = json!({
            "asset": { "version": "2.0", "generator": "nvmc xtask car" },
            "scene": 0,
            "scenes": [{ "name": "car", "nodes": [0] }],
            "nodes": nodes,
            "meshes": meshes,
            "materials": Material::ALL.map(Material::to_json),
            "textures": textures,
            "samplers": samplers,
            "images": images,
            "accessors": accessors,
            "bufferViews": buffer_views,
            "buffers": [{ "byteLength": bin.len() }],
        });
        let mut json = serde_json::to_vec(&document).expect("JSON of plain values");
        // The JSON chunk is padded with spaces, the binary one (already aligned) with zeros.
        json.resize(json.len().next_multiple_of(4), b' ');

        let total = 12 + 8 + json.len() + 8 + bin.len();
        let mut glb = Vec::with_capacity(total);
        glb.extend(GLB_MAGIC);
        glb.extend(GLB_VERSION.to_le_bytes());
        glb.extend(u32::try_from(total).expect("GLB under 4 GiB").to_le_bytes());
        for (kind, data) in [(CHUNK_JSON, &json), (CHUNK_BIN, &bin)] {
            glb.extend(u32::try_from(data.len()).expect("chunk under 4 GiB").to_le_bytes());
            glb.extend(kind);
            glb.extend(data);
        }
        glb
    }
}

const BODY_HALF_LENGTH: f32 = 2.1;
/// The tyres' outer faces (x = ±0.91) stand flush with the sides, the rims 2 cm proud.
const BODY_HALF_WIDTH: f32 = 0.9;
/// 4 cm above the tyres' tops, so the wells clear the wheels.
const WHEEL_WELL_TOP: f32 = 0.70;

/// The greenhouse: a frustum standing on the shell's belt line, its four slopes glazed.
struct Cabin {
    /// Corners front-left, front-right, rear-right, rear-left.
    bottom: [Vec3; 4],
    top: [Vec3; 4],
}

impl Cabin {
    fn interior(&self) -> Vec3 {
        centroid(&[self.bottom, self.top].concat())
    }

    /// Each glazed slope shrunk towards its middle, leaving a painted frame, and stood off it.
    fn panes(&self) -> [(&'static str, Vec<Vec3>); 4] {
        let [b0, b1, b2, b3] = self.bottom;
        let [t0, t1, t2, t3] = self.top;
        let pane = |corners: [Vec3; 4]| {
            let middle = centroid(&corners);
            let normal = outward(newell_normal(&corners), middle - self.interior());
            corners.iter().map(|&c| middle + (c - middle) * 0.8 + normal * STAND_OFF).collect()
        };
        [
            ("windshield", pane([b0, b1, t1, t0])),
            ("rear_window", pane([b2, b3, t3, t2])),
            ("side_window_left", pane([b3, b0, t0, t3])),
            ("side_window_right", pane([b1, b2, t2, t1])),
        ]
    }
}

/// The painted shell: a side profile (hood, belt line, trunk) extruded across the car above the
/// wheels, three blocks below it that leave a well around each wheel, and the cabin.
fn body_shell() -> (Primitive, Cabin) {
    let profile: [(f32, f32); 7] = [
        (-BODY_HALF_LENGTH, WHEEL_WELL_TOP),
        (BODY_HALF_LENGTH, WHEEL_WELL_TOP),
        (BODY_HALF_LENGTH, 0.80),
        (1.95, 0.90),
        (-0.80, 0.92),
        (-2.00, 0.80),
        (-BODY_HALF_LENGTH, 0.74),
    ];
    let side = |x: f32| profile.map(|(z, y)| Vec3::new(x, y, z));
    let mut paint = Primitive::new(Material::Paint);
    paint.loft(&side(-BODY_HALF_WIDTH), &side(BODY_HALF_WIDTH), Sides::Flat);
    // Front bumper, sills between the wells, rear bumper; each reaches 2 cm into the slab above so
    // no crack opens along the seam.
    for (front, rear) in [(-BODY_HALF_LENGTH, -1.75), (-0.95, 0.90), (1.70, BODY_HALF_LENGTH)] {
        paint.cuboid(Vec3::new(-BODY_HALF_WIDTH, 0.40, front), Vec3::new(BODY_HALF_WIDTH, WHEEL_WELL_TOP + 0.02, rear));
    }

    // Sunk below the belt line (y ≥ 0.90 there), so no gap opens at its foot.
    let corners = |y: f32, half_width: f32, front: f32, rear: f32| {
        [
            Vec3::new(-half_width, y, front),
            Vec3::new(half_width, y, front),
            Vec3::new(half_width, y, rear),
            Vec3::new(-half_width, y, rear),
        ]
    };
    let cabin = Cabin { bottom: corners(0.88, 0.8, -0.7, 1.2), top: corners(1.4, 0.66, -0.05, 0.85) };
    paint.loft(&cabin.bottom, &cabin.top, Sides::Flat);
    (paint, cabin)
}

/// Twice the area times the unit normal of a planar polygon, counter-clockwise seen from its tip.
fn newell_normal(corners: &[Vec3]) -> Vec3 {
    (0..corners.len()).map(|i| corners[i].cross(corners[(i + 1) % corners.len()])).sum()
}

/// The unit normal along `direction`'s side of the plane.
fn outward(normal: Vec3, direction: Vec3) -> Vec3 {
    let unit = normal.normalize();
    if unit.dot(direction) < 0.0 { -unit } else { unit }
}

fn f32_bytes(values: impl Iterator<Item = f32>) -> Vec<u8> {
    values.flat_map(f32::to_le_bytes).collect()
}

fn centroid(points: &[Vec3]) -> Vec3 {
    points.iter().sum::<Vec3>() / points.len() as f32
}

/// Metres on the axis plane the surface faces most, so a tiling texture keeps one scale everywhere.
fn box_mapped_uv(position: Vec3, normal: Vec3) -> Vec2 {
    let n = normal.abs();
    if n.x >= n.y && n.x >= n.z {
        Vec2::new(position.z, -position.y)
    } else if n.y >= n.z {
        Vec2::new(position.x, position.z)
    } else {
        Vec2::new(position.x, -position.y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generator_is_deterministic() {
        assert!(Car::build().to_glb() == Car::build().to_glb(), "two runs of the car generator differ");
    }

    #[test]
    fn checked_in_asset_matches_generator() {
        let path = asset_path();
        let on_disk = std::fs::read(&path)
            .unwrap_or_else(|e| panic!("{}: {e}; run `cargo xtask car` to generate it", path.display()));
        assert!(
            on_disk == Car::build().to_glb(),
            "{} differs from its generator; run `cargo xtask car` and commit the result",
            path.display()
        );
    }

    #[test]
    fn triangles_face_outward_along_their_normals() {
        for mesh in &Car::build().meshes {
            for primitive in &mesh.primitives {
                for triangle in primitive.indices.chunks(3) {
                    let [a, b, c] = [0, 1, 2].map(|k| primitive.positions[usize::from(triangle[k])]);
                    let winding = (b - a).cross(c - a);
                    for &k in triangle {
                        let normal = primitive.normals[usize::from(k)];
                        assert!((normal.length() - 1.0).abs() < 1e-5, "{}: normal not unit", mesh.name);
                        assert!(winding.dot(normal) > 0.0, "{}: a triangle winds against its normals", mesh.name);
                    }
                }
            }
        }
    }

    #[test]
    fn car_fits_the_book_car_slot() {
        let car = Car::build();
        let (min, max) = car.nodes.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(min, max), node| {
            let positions = car.meshes[node.mesh].primitives.iter().flat_map(|p| &p.positions);
            positions.fold((min, max), |(min, max), &p| (min.min(p + node.translation), max.max(p + node.translation)))
        });
        assert_eq!(min.y, 0.0, "the wheels stand on the ground");
        let size = max - min;
        assert!((4.1..4.3).contains(&size.z) && (1.75..1.9).contains(&size.x) && (1.35..1.45).contains(&size.y));
        assert!(car.triangles_drawn() < 3000);
    }
}
