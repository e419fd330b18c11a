//! The race turned into meshes: static world geometry in world space, grouped by part so that
//! each part is one draw, and the chapter-4 car in car space.

use std::collections::{BTreeMap, HashMap};

use glam::{Mat4, Vec2, Vec3};

use crate::Race;
use crate::geom;
use crate::lights::{self, LightSettings, TimeOfDay};
use crate::material::Material;
use crate::mesh::{Mesh, cone, cube, cylinder};
use crate::race::{Aabb, Building, Lamp, Track, Tree, Tunnel};
use crate::surface::{FACADES, Surface};

/// What a mesh represents; decides its colour in the chapters 2–5 look.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Part {
    Ground,
    Road,
    Tunnels,
    Buildings,
    TreeTrunks,
    TreeCrowns,
    Lamps,
    CarBody,
    CarWheels,
}

impl Part {
    /// Flat colours of the chapters 2–5 clients (display sRGB, RGBA).
    pub fn color(self) -> [f32; 4] {
        match self {
            Part::Ground => [0.3, 0.7, 0.2, 1.0],
            Part::Road => [0.9, 0.8, 0.7, 1.0],
            Part::Tunnels => [0.6, 0.55, 0.5, 1.0],
            Part::Buildings => [0.8, 0.8, 0.8, 1.0],
            Part::TreeTrunks => [0.70, 0.56, 0.35, 1.0],
            Part::TreeCrowns => [0.13, 0.62, 0.39, 1.0],
            Part::Lamps => [0.35, 0.35, 0.4, 1.0],
            Part::CarBody => [0.8, 0.2, 0.2, 1.0],
            Part::CarWheels => [0.15, 0.15, 0.15, 1.0],
        }
    }
}

/// A mesh, what it is, its flat colour (display RGBA), its material for lit views and the
/// texture it wears in textured views.
#[derive(Clone, Debug, PartialEq)]
pub struct Drawable {
    pub part: Part,
    /// A model material's own name (glTF), which names it in panels and `--explain`.
    pub name: Option<String>,
    pub mesh: Mesh,
    pub color: [f32; 4],
    pub material: Material,
    pub surface: Option<Surface>,
    /// A model material's own maps and light (glTF), which textured views draw in place of a
    /// surface's.
    pub maps: Option<crate::model::MaterialMaps>,
}

impl Drawable {
    /// A drawable in its part's colour, material and surface.
    pub fn new(part: Part, mesh: Mesh) -> Drawable {
        Drawable {
            part,
            name: None,
            mesh,
            color: part.color(),
            material: Material::for_part(part),
            surface: Surface::for_part(part),
            maps: None,
        }
    }

    fn wearing(self, surface: Surface) -> Drawable {
        Drawable { surface: Some(surface), ..self }
    }
}

/// The static world, in world space: one drawable per part present in the race (a race with no
/// trees has no tree drawables).
pub fn static_drawables(race: &Race) -> Vec<Drawable> {
    let mut drawables =
        vec![Drawable::new(Part::Ground, ground_mesh(race)), Drawable::new(Part::Road, road_mesh(&race.track))];
    if !race.tunnels.is_empty() {
        drawables.push(Drawable::new(Part::Tunnels, merged(race.tunnels.iter().map(tunnel_mesh))));
    }
    // book §7.4: the facades go to the buildings in turn; the roofs have a texture of their own.
    for facade in 0..FACADES {
        let walls = race.buildings.iter().skip(facade as usize).step_by(FACADES as usize).map(building_walls_mesh);
        drawables.push(Drawable::new(Part::Buildings, merged(walls)).wearing(Surface::Facade(facade)));
    }
    let roofs = merged(race.buildings.iter().map(building_roof_mesh));
    drawables.push(Drawable::new(Part::Buildings, roofs).wearing(Surface::Roof));
    if !race.trees.is_empty() {
        drawables.push(Drawable::new(Part::TreeTrunks, merged(race.trees.iter().map(tree_trunk_mesh))));
        drawables.push(Drawable::new(Part::TreeCrowns, merged(race.trees.iter().map(tree_crown_mesh))));
    }
    if !race.lamps.is_empty() {
        drawables.push(Drawable::new(Part::Lamps, merged(race.lamps.iter().map(lamp_mesh))));
    }
    drawables.retain(|drawable| drawable.mesh.triangle_count() > 0);
    drawables
}

/// The book's chapter-4 car (§4.8.2) in car space: a body and four wheels, forward is −z.
pub fn car_drawables() -> Vec<Drawable> {
    vec![Drawable::new(Part::CarBody, car_body_mesh()), Drawable::new(Part::CarWheels, car_wheels_mesh())]
}

/// Which car the players drive.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CarChoice {
    /// The book's chapter-4 box and four wheels.
    Box,
    /// Our own glTF car (`assets/car.glb`), built into the binary.
    Default,
    /// A `.glb` or `.gltf` file.
    File(std::path::PathBuf),
}

/// The chosen car's drawables in car space.
pub fn car_choice_drawables(choice: &CarChoice) -> Result<Vec<Drawable>, crate::model::ModelError> {
    Ok(match choice {
        CarChoice::Box => car_drawables(),
        CarChoice::Default => model_drawables(&crate::model::default_car()?),
        CarChoice::File(path) => model_drawables(&crate::model::load_model(path)?),
    })
}

/// A loaded car model in car space, one drawable per material (parts sharing a material merge
/// into one draw), coloured by the material's base colour and carrying its maps. A part whose
/// material has a normal map and that has no tangents of its own gets MikkTSpace's for the
/// map's uvs (glTF 2.0 §3.7.2.1). The chapters 2–5 look is opaque, so alpha is dropped until a
/// pass blends.
pub fn model_drawables(model: &crate::model::CarModel) -> Vec<Drawable> {
    (0..model.materials.len())
        .filter_map(|index| {
            let gltf_material = &model.materials[index];
            let tangent_uvs = gltf_material.normal_map.map(|map| map.tex_coord);
            let meshes = model.parts.iter().filter(|p| p.material == index).map(|p| match tangent_uvs {
                Some(set) if p.mesh.tangents.is_empty() => crate::normals::mikktspace_tangents(&p.mesh, set),
                _ => p.mesh.clone(),
            });
            let mesh = merged(meshes);
            let maps = crate::model::MaterialMaps::of(model, gltf_material);
            // Untextured views see the base colour map as its mean (`MaterialMaps::base_color_mean`).
            let mean = maps.as_ref().map_or([1.0; 3], |m| m.base_color_mean);
            let [r, g, b, _] = gltf_material.base_color;
            let linear = [r * mean[0], g * mean[1], b * mean[2]];
            let mut material = Material::from_gltf(gltf_material);
            material.base_color = linear;
            (mesh.triangle_count() > 0).then(|| Drawable {
                part: Part::CarBody,
                name: Some(gltf_material.name.clone()),
                mesh,
                color: [linear[0], linear[1], linear[2], 1.0],
                material,
                surface: None,
                maps,
            })
        })
        .collect()
}

/// Side of the XZ cells that [`chunked`] splits the world into, in metres. A draw may only
/// evaluate the lights that reach it, so draws must be spatially compact: a smaller cell means
/// fewer lights per draw but more draw calls. 40 m is a little more than the spacing of the
/// default race's lamps (about 33 m), so a few lamps reach each cell, and its 200 m square makes
/// at most 5 × 5 draws per part. Cut into 20 m everywhere, the book's chapter-4 race at dusk cost
/// about 0.85 times as much, but the default race's frame with every light out of reach went from
/// 2.3 to 2.8 times its depth-only floor: `lighting_chunks` quarters only crowded cells.
pub const LIGHTING_CELL: f32 = 40.0;

/// Lighting cells reached by more of the race's lamps and area lights than this are quartered,
/// down to `FINEST_LIGHTING_CELL`: where lights crowd (a dozen lamps a draw on the book's
/// chapter-4 start straight) each fragment then evaluates fewer of them, and elsewhere the draws
/// stay few. With 8 and 20 m that race's dusk frames cost 0.9–0.95 times the 40 m grid's and the
/// default race's unlit frame stays at 2.3 times its floor (`cargo xtask bench chase/`); with 4
/// and 5 m the tunnel, whose area lights reach 12 m, gained nothing and the unlit frame cost 2.8.
pub const CROWDED_CELL_LIGHTS: usize = 8;
/// The smallest lighting cell, metres.
pub const FINEST_LIGHTING_CELL: f32 = 20.0;

/// Splits each drawable's triangles by the XZ grid cell (side `cell` metres) of their centroid,
/// keeping part, colour and material; triangles wider than a cell (the ground's two) are first
/// bisected along their longest edge until they fit (within a budget of added triangles); cells
/// with no triangles are dropped; unreferenced vertices are dropped and indices re-based. Chunks
/// keep the input order, and a drawable's chunks come by cell, x then z. A drawable that already
/// fits in one cell comes back unchanged, and so does everything when `cell` is not a positive
/// finite size, and a mesh whose attributes or indices do not match its positions (splitting
/// cannot mend it; the renderer reports it).
pub fn chunked(drawables: &[Drawable], cell: f32) -> Vec<Drawable> {
    if !(cell.is_finite() && cell > 0.0) {
        return drawables.to_vec();
    }
    let grid = CellGrid { coarse: cell, finest: cell, crowded: &|_| false, memo: Default::default() };
    drawables.iter().flat_map(|drawable| cell_chunks(drawable, &grid)).collect()
}

/// The static world cut for lit draws: [`chunked`] into cells of `LIGHTING_CELL`, each quartered
/// while more than `CROWDED_CELL_LIGHTS` of the race's lamps and area lights (at their default
/// reach, every lamp on) can reach it, down to `FINEST_LIGHTING_CELL`. A drawable's chunks come
/// by cell size, then x, then z.
pub fn lighting_chunks(race: &Race, drawables: &[Drawable]) -> Vec<Drawable> {
    let settings = LightSettings { time_of_day: TimeOfDay::NIGHT, headlights: false, ..LightSettings::default() };
    let lights = lights::scene_lights(race, Mat4::IDENTITY, &settings);
    let boxes = drawables.iter().filter_map(|d| d.mesh.bounds());
    let (low, high) =
        boxes.fold((f32::INFINITY, f32::NEG_INFINITY), |(low, high), b| (low.min(b.min.y), high.max(b.max.y)));
    let crowded = |(min, max): (Vec2, Vec2)| {
        let column = Aabb { min: Vec3::new(min.x, low, min.y), max: Vec3::new(max.x, high, max.y) };
        let reaching = lights.reaching(&column);
        reaching.points.len() + reaching.rects.len() > CROWDED_CELL_LIGHTS
    };
    let grid =
        CellGrid { coarse: LIGHTING_CELL, finest: FINEST_LIGHTING_CELL, crowded: &crowded, memo: Default::default() };
    drawables.iter().flat_map(|drawable| cell_chunks(drawable, &grid)).collect()
}

/// A quadtree over XZ: cells of side `coarse`, each quartered while `crowded` says so of its
/// square (min and max corner) and its quarters are at least `finest` wide.
struct CellGrid<'a> {
    coarse: f32,
    finest: f32,
    crowded: &'a dyn Fn((Vec2, Vec2)) -> bool,
    memo: std::cell::RefCell<HashMap<CellKey, bool>>,
}

/// A cell by its quartering depth and its column and row at that depth's size.
type CellKey = (u8, i32, i32);

impl CellGrid<'_> {
    /// The cell a point lies in, and its side.
    fn cell_of(&self, point: Vec3) -> (CellKey, f32) {
        let mut size = self.coarse;
        let mut depth = 0u8;
        loop {
            // `as` saturates and turns NaN into 0, so far-away and broken points still get a cell.
            let key = (depth, (point.x / size).floor() as i32, (point.z / size).floor() as i32);
            if size * 0.5 < self.finest || depth == u8::MAX || !self.is_crowded(key, size) {
                return (key, size);
            }
            size *= 0.5;
            depth += 1;
        }
    }

    fn is_crowded(&self, key: CellKey, size: f32) -> bool {
        *self.memo.borrow_mut().entry(key).or_insert_with(|| {
            let min = Vec2::new(key.1 as f32, key.2 as f32) * size;
            (self.crowded)((min, min + Vec2::splat(size)))
        })
    }
}

/// One drawable split as [`chunked`] describes, in the cells of `grid`.
fn cell_chunks(drawable: &Drawable, grid: &CellGrid) -> Vec<Drawable> {
    let mesh = &drawable.mesh;
    let vertex_count = mesh.positions.len();
    let consistent = mesh.normals.len() == vertex_count
        && mesh.uvs.len() == vertex_count
        && mesh.indices.len().is_multiple_of(3)
        && mesh.indices.iter().all(|&i| (i as usize) < vertex_count);
    if !consistent {
        return vec![drawable.clone()];
    }
    let split = subdivided(mesh, &|centroid| grid.cell_of(centroid).1);
    let mesh = split.as_ref().unwrap_or(mesh);
    let mut cells: BTreeMap<CellKey, Vec<&[u32]>> = BTreeMap::new();
    for triangle in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [0, 1, 2].map(|k| mesh.positions[triangle[k] as usize]);
        cells.entry(grid.cell_of((a + b + c) / 3.0).0).or_default().push(triangle);
    }
    if cells.len() <= 1 {
        return vec![Drawable { mesh: mesh.clone(), ..drawable.clone() }];
    }
    cells.into_values().map(|triangles| Drawable { mesh: sub_mesh(mesh, &triangles), ..drawable.clone() }).collect()
}

/// Most halvings of one input triangle: 2¹² pieces, enough to cut a 2 km triangle into 40 m ones.
const MAX_BISECTIONS: u32 = 12;
/// Most triangles bisection may add to one mesh, so a hostile race cannot blow memory up.
const MAX_ADDED_TRIANGLES: usize = 16384;

/// `mesh` with every triangle wider in x or z than the cell its centroid lies in (`cell_size`)
/// bisected at the midpoint of its longest edge, recursively; None when no triangle is that wide. Triangles that share their longest
/// edge (the two halves of a quad) split it at the same point, so the ground stays crack-free.
fn subdivided(mesh: &Mesh, cell_size: &dyn Fn(Vec3) -> f32) -> Option<Mesh> {
    let wide = |p: [Vec3; 3]| {
        let (min, max) = (p[0].min(p[1]).min(p[2]), p[0].max(p[1]).max(p[2]));
        (max.x - min.x).max(max.z - min.z) > cell_size((p[0] + p[1] + p[2]) / 3.0)
    };
    let triangles: Vec<[u32; 3]> = mesh.indices.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect();
    if !triangles.iter().any(|&t| wide(t.map(|i| mesh.positions[i as usize]))) {
        return None;
    }
    let mut out = Mesh {
        positions: mesh.positions.clone(),
        normals: mesh.normals.clone(),
        uvs: mesh.uvs.clone(),
        indices: vec![],
        ..Mesh::default()
    };
    let mut midpoints: HashMap<(u32, u32), u32> = HashMap::new();
    let mut stack: Vec<([u32; 3], u32)> = triangles.into_iter().rev().map(|t| (t, 0)).collect();
    while let Some((t, depth)) = stack.pop() {
        let p = t.map(|i| out.positions[i as usize]);
        let (min, max) = (p[0].min(p[1]).min(p[2]), p[0].max(p[1]).max(p[2]));
        let fits = !wide(p);
        let budget_spent = out.indices.len() / 3 + stack.len() >= mesh.triangle_count() + MAX_ADDED_TRIANGLES;
        if fits || budget_spent || depth >= MAX_BISECTIONS || !min.is_finite() || !max.is_finite() {
            out.indices.extend_from_slice(&t);
            continue;
        }
        // The longest edge (k, k + 1), split at a midpoint shared with the neighbour across it.
        let k = (0..3).max_by(|&i, &j| {
            let length = |e: usize| p[e].distance_squared(p[(e + 1) % 3]);
            length(i).total_cmp(&length(j))
        });
        let k = k.unwrap_or(0);
        let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
        let key = (a.min(b), a.max(b));
        let m = *midpoints.entry(key).or_insert_with(|| {
            let (i, j) = (a as usize, b as usize);
            out.push_vertex(
                0.5 * (out.positions[i] + out.positions[j]),
                (out.normals[i] + out.normals[j]).normalize_or_zero(),
                0.5 * (out.uvs[i] + out.uvs[j]),
            )
        });
        // Same winding as the parent: (a, m, c) and (m, b, c).
        stack.push(([m, b, c], depth + 1));
        stack.push(([a, m, c], depth + 1));
    }
    Some(out)
}

/// The given triangles of `mesh` with only the vertices they use, in first-use order.
fn sub_mesh(mesh: &Mesh, triangles: &[&[u32]]) -> Mesh {
    let mut new_index = HashMap::new();
    let mut part = Mesh::default();
    for &old in triangles.iter().flat_map(|triangle| triangle.iter()) {
        let i = old as usize;
        let index =
            *new_index.entry(old).or_insert_with(|| part.push_vertex(mesh.positions[i], mesh.normals[i], mesh.uvs[i]));
        part.indices.push(index);
    }
    part
}

/// Sides of the round parts: more look smoother, but each costs 2 (cone) or 4 (cylinder)
/// triangles (book §3.9), and the meshes must stay small for a CPU rasterizer.
pub const TREE_RESOLUTION: usize = 16;
/// See [`TREE_RESOLUTION`].
pub const WHEEL_RESOLUTION: usize = 16;
/// See [`TREE_RESOLUTION`]; the pole is thin, so fewer sides suffice.
pub const LAMP_POLE_RESOLUTION: usize = 8;

/// The road is drawn this far above the curb points so that it never shares a plane with the
/// ground: depth is stored in fixed point and loses precision with distance (book §5.2), so two
/// coplanar surfaces would z-fight. With a 24-bit buffer the step is about d²/(near·2²⁴), so 2 cm
/// holds out to about 180 m for a 0.1 m near plane and 580 m for a 1 m one.
pub const ROAD_LIFT: f32 = 0.02;

/// The unit tree of book §4.8.1 (trunk 0.8 m plus crown 3.3 m), scaled to each tree's height.
pub const UNIT_TREE_HEIGHT: f32 = 4.1;

/// The lamp pole's radius and the side of the cube on top (book §6 describes a lamp as a
/// cylinder with a small cube on top; sizes are ours).
pub const LAMP_POLE_RADIUS: f32 = 0.08;
pub const LAMP_HEAD_SIDE: f32 = 0.3;

/// The book's wheel centres are not given (spec §8); these are the public fork's.
pub const WHEEL_CENTRES: [Vec3; 4] =
    [Vec3::new(1.0, 0.3, 1.4), Vec3::new(-1.0, 0.3, 1.4), Vec3::new(1.0, 0.3, -1.6), Vec3::new(-1.0, 0.3, -1.6)];

fn merged(meshes: impl IntoIterator<Item = Mesh>) -> Mesh {
    let mut all = Mesh::default();
    for mesh in meshes {
        all.append(&mesh);
    }
    all
}

/// One quad over the race box at its lowest height, facing up. UVs are in metres, so a ground
/// texture repeats once per metre (the book's Ch. 7 terrain does the same).
pub fn ground_mesh(race: &Race) -> Mesh {
    let (min, max) = (race.bbox.min, race.bbox.max);
    let y = min.y;
    // Counter-clockwise seen from above: +x then −z (see `geom::ground_xy`).
    let corners = [
        Vec3::new(min.x, y, max.z),
        Vec3::new(max.x, y, max.z),
        Vec3::new(max.x, y, min.z),
        Vec3::new(min.x, y, min.z),
    ];
    let uvs = corners.map(|c| Vec2::new(c.x - min.x, max.z - c.z));
    let mut mesh = Mesh::default();
    mesh.push_quad_with_uvs(corners, Vec3::Y, uvs);
    mesh
}

/// Cumulative length along the middle of an open strip of curb pairs.
fn strip_distances(left: &[Vec3], right: &[Vec3], closed: bool) -> Vec<f32> {
    let count = left.len().min(right.len());
    let middle = |i: usize| 0.5 * (left[i % count] + right[i % count]);
    let steps = if closed { count } else { count.saturating_sub(1) };
    let mut distances = Vec::with_capacity(steps + 1);
    let mut travelled = 0.0;
    distances.push(travelled);
    for i in 0..steps {
        travelled += middle(i).distance(middle(i + 1));
        distances.push(travelled);
    }
    distances
}

fn mean_width(left: &[Vec3], right: &[Vec3]) -> f32 {
    let count = left.len().min(right.len());
    if count == 0 {
        return 1.0;
    }
    let total: f32 = left.iter().zip(right).map(|(l, r)| l.distance(*r)).sum();
    (total / count as f32).max(f32::EPSILON)
}

/// The road strip between the curbs, closed back to the first pair, lifted by [`ROAD_LIFT`].
/// UVs: u goes across (0 on the left curb, 1 on the right), v along the road in about road widths,
/// so the texture keeps its aspect; the first pair is repeated at the end, where v has counted a
/// whole number of repeats (the loop's length in road widths, rounded), so a tiling texture meets
/// itself there without a jump.
pub fn road_mesh(track: &Track) -> Mesh {
    let count = track.left.len().min(track.right.len());
    let mut mesh = Mesh::default();
    if count < 2 {
        return mesh;
    }
    let distances = strip_distances(&track.left, &track.right, true);
    let width = mean_width(&track.left, &track.right);
    let length = distances.last().copied().unwrap_or(0.0);
    let repeats = (length / width).round().max(1.0);
    // Per metre along the road; a loop of no length (every curb pair on one spot) has none.
    let scale = if length > 0.0 && length.is_finite() { repeats / length } else { 0.0 };
    let lift = Vec3::new(0.0, ROAD_LIFT, 0.0);
    for (i, distance) in distances.iter().enumerate() {
        let v = distance * scale;
        mesh.push_vertex(track.left[i % count] + lift, Vec3::Y, Vec2::new(0.0, v));
        mesh.push_vertex(track.right[i % count] + lift, Vec3::Y, Vec2::new(1.0, v));
    }
    for step in 0..count as u32 {
        let (left, right) = (2 * step, 2 * step + 1);
        let (next_left, next_right) = (left + 2, right + 2);
        push_facing_up(&mut mesh, [left, right, next_right]);
        push_facing_up(&mut mesh, [left, next_right, next_left]);
    }
    mesh
}

/// Adds a triangle of existing vertices turned to face up: with the left curb on the driver's
/// left it already does, but a curb pair given the other way round must not vanish under culling.
fn push_facing_up(mesh: &mut Mesh, [a, b, c]: [u32; 3]) {
    let p = |i: u32| mesh.positions[i as usize];
    if (p(b) - p(a)).cross(p(c) - p(a)).y >= 0.0 {
        mesh.push_triangle(a, b, c);
    } else {
        mesh.push_triangle(a, c, b);
    }
}

/// Horizontal unit vector from `from` to `to`, or `fallback` when they are on one vertical.
fn horizontal_direction(from: Vec3, to: Vec3, fallback: Vec3) -> Vec3 {
    let d = Vec3::new(to.x - from.x, 0.0, to.z - from.z);
    d.try_normalize().unwrap_or(fallback)
}

/// A tunnel's two walls and ceiling over its open strip, `height` above the curbs. Every surface
/// is emitted twice, once facing into the tunnel and once out, each counter-clockwise from its own
/// viewer with its own normal, so both sides survive back-face culling. The floor is the road.
pub fn tunnel_mesh(tunnel: &Tunnel) -> Mesh {
    let count = tunnel.left.len().min(tunnel.right.len());
    let mut mesh = Mesh::default();
    if count < 2 {
        return mesh;
    }
    let up = Vec3::new(0.0, tunnel.height, 0.0);
    let distances = strip_distances(&tunnel.left, &tunnel.right, false);
    let width = mean_width(&tunnel.left, &tunnel.right);
    // Inside the tunnel is towards the other curb; the windings follow from these normals.
    let across = |i: usize| horizontal_direction(tunnel.left[i], tunnel.right[i], Vec3::X);
    for step in 0..count - 1 {
        let (l0, l1, r0, r1) = (tunnel.left[step], tunnel.left[step + 1], tunnel.right[step], tunnel.right[step + 1]);
        let (s0, s1) = (distances[step], distances[step + 1]);
        let (inward0, inward1) = (across(step), across(step + 1));
        // Left wall: inside faces towards the right curb.
        push_two_sided_wall(&mut mesh, [l0, l1, l1 + up, l0 + up], [inward0, inward1], [s0, s1], tunnel.height);
        // Right wall: inside faces towards the left curb.
        push_two_sided_wall(&mut mesh, [r0, r1, r1 + up, r0 + up], [-inward0, -inward1], [s0, s1], tunnel.height);
        // Ceiling: inside faces down.
        let ceiling = [l0 + up, l1 + up, r1 + up, r0 + up];
        // Like the road, in metres: u across from the left wall, v along.
        let ceiling_uvs = [Vec2::new(0.0, s0), Vec2::new(0.0, s1), Vec2::new(width, s1), Vec2::new(width, s0)];
        push_two_sided_quad(&mut mesh, ceiling, [Vec3::NEG_Y; 2], ceiling_uvs);
    }
    mesh
}

/// A wall quad `[bottom0, bottom1, top1, top0]` along a strip with UVs in metres (u along, v up).
fn push_two_sided_wall(
    mesh: &mut Mesh,
    corners: [Vec3; 4],
    inside_normals: [Vec3; 2],
    [s0, s1]: [f32; 2],
    height: f32,
) {
    let uvs = [Vec2::new(s0, 0.0), Vec2::new(s1, 0.0), Vec2::new(s1, height), Vec2::new(s0, height)];
    push_two_sided_quad(mesh, corners, inside_normals, uvs);
}

/// Adds the quad `[a0, a1, b1, b0]` (rows 0 and 1 at the two ends of a strip step) twice: facing
/// the `inside_normals` side (one normal per end) and facing the opposite side, each winding
/// chosen from its normal so that it is counter-clockwise seen from the side it faces.
fn push_two_sided_quad(mesh: &mut Mesh, corners: [Vec3; 4], inside_normals: [Vec3; 2], uvs: [Vec2; 4]) {
    let end_of_corner = [0, 1, 1, 0];
    let geometric = (corners[2] - corners[0]).cross(corners[3] - corners[1]);
    let mean_inside = inside_normals[0] + inside_normals[1];
    for side in [1.0f32, -1.0] {
        let first = mesh.positions.len() as u32;
        for k in 0..4 {
            mesh.push_vertex(corners[k], side * inside_normals[end_of_corner[k]], uvs[k]);
        }
        let [a, b, c, d] = [first, first + 1, first + 2, first + 3];
        if geometric.dot(side * mean_inside) >= 0.0 {
            mesh.push_triangle(a, b, c);
            mesh.push_triangle(a, c, d);
        } else {
            mesh.push_triangle(a, c, b);
            mesh.push_triangle(a, d, c);
        }
    }
}

/// A building extruded from its footprint (spec §3): one outward wall per footprint edge from
/// the ground up to the heights at its two ends, and a roof triangulated by ear clipping (the
/// footprint may be concave) and lifted to the per-corner heights, so it may slope or step.
/// No floor: it stands on the ground.
pub fn building_mesh(building: &Building) -> Mesh {
    merged([building_walls_mesh(building), building_roof_mesh(building)])
}

/// The footprint's corners, as many as it has heights for; none below three.
fn footprint(building: &Building) -> &[Vec3] {
    let n = building.footprint.len().min(building.heights.len());
    if n < 3 { &[] } else { &building.footprint[..n] }
}

/// A building's walls, UVs in metres: u along the perimeter, v up, so a facade's windows are
/// upright and the same size on every wall.
pub fn building_walls_mesh(building: &Building) -> Mesh {
    let footprint = footprint(building);
    let n = footprint.len();
    let mut mesh = Mesh::default();
    let clockwise = geom::signed_area_xz(footprint) < 0.0;
    let top = |i: usize| footprint[i] + Vec3::new(0.0, building.heights[i], 0.0);
    let mut perimeter = 0.0;
    for i in 0..n {
        // Walk counter-clockwise seen from above so that the outside is on the right.
        let (a, b) = if clockwise { ((n - i) % n, n - 1 - i) } else { (i, (i + 1) % n) };
        let along = footprint[b] - footprint[a];
        let outward = along.cross(Vec3::Y).try_normalize().unwrap_or(Vec3::X);
        let length = along.length();
        let uvs = [
            Vec2::new(perimeter, 0.0),
            Vec2::new(perimeter + length, 0.0),
            Vec2::new(perimeter + length, building.heights[b]),
            Vec2::new(perimeter, building.heights[a]),
        ];
        mesh.push_quad_with_uvs([footprint[a], footprint[b], top(b), top(a)], outward, uvs);
        perimeter += length;
    }
    mesh
}

/// A building's roof, UVs planar in metres (x, and −z so that u and v turn like x and y seen
/// from above).
pub fn building_roof_mesh(building: &Building) -> Mesh {
    let footprint = footprint(building);
    let mut mesh = Mesh::default();
    if footprint.is_empty() {
        return mesh;
    }
    let top = |i: usize| footprint[i] + Vec3::new(0.0, building.heights[i], 0.0);
    for [a, b, c] in geom::triangulate_polygon_xz(footprint) {
        let corners = [a, b, c].map(|i| top(i as usize));
        mesh.push_flat_triangle(corners, corners.map(|p| Vec2::new(p.x, -p.z)));
    }
    mesh
}

/// A tree's trunk: the unit tree's (book §4.8.1), the cylinder scaled to 0.5 m wide and 0.8 m
/// tall, then placed by [`tree_placement`].
pub fn tree_trunk_mesh(tree: &Tree) -> Mesh {
    cylinder(TREE_RESOLUTION).transformed(tree_placement(tree) * Mat4::from_scale(Vec3::new(0.25, 0.4, 0.25)))
}

/// A tree's crown: the unit tree's (book §4.8.1), the cone scaled to radius 0.6 and 3.3 m tall,
/// sitting on the trunk, then placed by [`tree_placement`].
pub fn tree_crown_mesh(tree: &Tree) -> Mesh {
    let on_trunk = Mat4::from_translation(Vec3::new(0.0, 0.8, 0.0)) * Mat4::from_scale(Vec3::new(0.6, 1.65, 0.6));
    cone(TREE_RESOLUTION).transformed(tree_placement(tree) * on_trunk)
}

/// Puts the unit tree at the tree's position, scaled to its height (the book ignores the height).
fn tree_placement(tree: &Tree) -> Mat4 {
    Mat4::from_translation(tree.position) * Mat4::from_scale(Vec3::splat(tree.height / UNIT_TREE_HEIGHT))
}

/// A street lamp: a thin pole topped by a small cube, `height` tall in all.
pub fn lamp_mesh(lamp: &Lamp) -> Mesh {
    let head_side = LAMP_HEAD_SIDE.min(lamp.height);
    let pole_height = lamp.height - head_side;
    let pole = cylinder(LAMP_POLE_RESOLUTION).transformed(
        Mat4::from_translation(lamp.position)
            * Mat4::from_scale(Vec3::new(LAMP_POLE_RADIUS, 0.5 * pole_height, LAMP_POLE_RADIUS)),
    );
    let head = cube().transformed(
        Mat4::from_translation(lamp.position + Vec3::new(0.0, pole_height + 0.5 * head_side, 0.0))
            * Mat4::from_scale(Vec3::splat(0.5 * head_side)),
    );
    merged([pole, head])
}

/// The car body M6 = T(0, 0.3, 0) · S(1, 0.5, 2) · T(0, 1, 0) (book §4.8.2): a 2 × 1 × 4 box
/// whose underside is at the wheel radius.
pub fn car_body_mesh() -> Mesh {
    cube().transformed(
        Mat4::from_translation(Vec3::new(0.0, 0.3, 0.0))
            * Mat4::from_scale(Vec3::new(1.0, 0.5, 2.0))
            * Mat4::from_translation(Vec3::new(0.0, 1.0, 0.0)),
    )
}

/// The four wheels: M3 = S(0.05, 0.3, 0.3) · R_z(90°) · T(0, −1, 0) (book §4.8.2) makes a wheel
/// 0.6 m across and 0.1 m wide with its axle along x, centred; then each goes to its place.
pub fn car_wheels_mesh() -> Mesh {
    let wheel = cylinder(WHEEL_RESOLUTION).transformed(
        Mat4::from_scale(Vec3::new(0.05, 0.3, 0.3))
            * Mat4::from_rotation_z(std::f32::consts::FRAC_PI_2)
            * Mat4::from_translation(Vec3::new(0.0, -1.0, 0.0)),
    );
    merged(WHEEL_CENTRES.map(|centre| wheel.transformed(Mat4::from_translation(centre))))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::format::default_race;

    /// Every triangle as its three positions (bit patterns, so they sort and compare exactly).
    fn sorted_triangles<'a>(drawables: impl IntoIterator<Item = &'a Drawable>) -> Vec<[[u32; 3]; 3]> {
        let mut triangles: Vec<_> = drawables
            .into_iter()
            .flat_map(|d| {
                d.mesh.indices.chunks_exact(3).map(|t| corners(&d.mesh, t).map(|p| p.to_array().map(f32::to_bits)))
            })
            .collect();
        triangles.sort_unstable();
        triangles
    }

    fn area<'a>(drawables: impl Iterator<Item = &'a Drawable>) -> f64 {
        drawables
            .flat_map(|d| d.mesh.indices.chunks_exact(3).map(|t| corners(&d.mesh, t)))
            .map(|[a, b, c]| 0.5 * (b - a).cross(c - a).length() as f64)
            .sum()
    }

    /// The default race's 200 m ground quad is cut into pieces no wider than a cell, and the
    /// halves of each split edge share their midpoint (no T-junction, so no cracks).
    #[test]
    fn the_ground_is_bisected_into_cells_without_cracks() {
        let world = static_drawables(&default_race());
        let ground: Vec<Drawable> =
            chunked(&world, LIGHTING_CELL).into_iter().filter(|d| d.part == Part::Ground).collect();
        assert!(ground.len() >= 16, "{} ground chunks", ground.len());
        let mut edges: HashMap<[[u32; 3]; 2], u32> = HashMap::new();
        for chunk in &ground {
            for t in chunk.mesh.indices.chunks_exact(3) {
                let [a, b, c] = corners(&chunk.mesh, t);
                let (min, max) = (a.min(b).min(c), a.max(b).max(c));
                assert!((max.x - min.x).max(max.z - min.z) <= LIGHTING_CELL + 1e-3);
                for (p, q) in [(a, b), (b, c), (c, a)] {
                    let key = |v: Vec3| v.to_array().map(f32::to_bits);
                    let edge = if key(p) <= key(q) { [key(p), key(q)] } else { [key(q), key(p)] };
                    *edges.entry(edge).or_default() += 1;
                }
            }
        }
        // Inside the ground every edge is shared by exactly two triangles; only the border's are not.
        let bbox = default_race().bbox;
        let on_border = |v: [u32; 3]| {
            let p = Vec3::from_array(v.map(f32::from_bits));
            [p.x - bbox.min.x, bbox.max.x - p.x, p.z - bbox.min.z, bbox.max.z - p.z].iter().any(|d| d.abs() < 1e-3)
        };
        for (edge, count) in edges {
            if !(on_border(edge[0]) && on_border(edge[1])) {
                assert_eq!(count, 2, "interior edge {edge:?} has {count} triangle(s): a T-junction");
            }
        }
    }

    fn corners(mesh: &Mesh, triangle: &[u32]) -> [Vec3; 3] {
        [0, 1, 2].map(|k| mesh.positions[triangle[k] as usize])
    }

    fn cell_of(p: Vec3, cell: f32) -> (i32, i32) {
        ((p.x / cell).floor() as i32, (p.z / cell).floor() as i32)
    }

    /// A cube of side 2 centred on `centre`, plus one vertex that no triangle uses.
    fn cube_at(centre: Vec3) -> Drawable {
        let mut mesh = cube().transformed(Mat4::from_translation(centre));
        mesh.push_vertex(Vec3::ZERO, Vec3::Y, Vec2::ZERO);
        Drawable::new(Part::Buildings, mesh)
    }

    #[test]
    fn chunks_keep_every_triangle_and_only_used_vertices() {
        let world = static_drawables(&default_race());
        for cell in [LIGHTING_CELL, 10.0, 1000.0] {
            let chunks = chunked(&world, cell);
            for part in world.iter().map(|d| d.part) {
                let whole = world.iter().filter(|d| d.part == part);
                let split = chunks.iter().filter(|d| d.part == part);
                let wide = whole.clone().any(|d| subdivided(&d.mesh, &|_| cell).is_some());
                if wide {
                    // Bisected (the ground): the same surface in more, smaller triangles.
                    assert!(split.clone().count() > 1, "{part:?} at {cell} m");
                    let (before, after) = (area(whole), area(split));
                    assert!((before - after).abs() <= 1e-4 * before, "{part:?} at {cell} m: {before} vs {after}");
                } else {
                    assert_eq!(sorted_triangles(split), sorted_triangles(whole), "{part:?} at {cell} m");
                }
            }
            for chunk in chunks.iter().filter(|c| !world.contains(c)) {
                let mesh = &chunk.mesh;
                assert!(mesh.triangle_count() > 0);
                assert_eq!((mesh.normals.len(), mesh.uvs.len()), (mesh.positions.len(), mesh.positions.len()));
                let mut used = vec![false; mesh.positions.len()];
                mesh.indices.iter().for_each(|&i| used[i as usize] = true);
                assert!(used.iter().all(|&u| u), "a {:?} chunk keeps a vertex it does not use", chunk.part);
                let original = world.iter().find(|d| d.part == chunk.part).unwrap();
                assert_eq!((chunk.color, chunk.material), (original.color, original.material));
            }
        }
    }

    #[test]
    fn each_chunk_lies_in_its_cell() {
        let world = static_drawables(&default_race());
        let chunks = chunked(&world, LIGHTING_CELL);
        for chunk in chunks.iter().filter(|c| !world.contains(c)) {
            let mesh = &chunk.mesh;
            let triangles: Vec<[Vec3; 3]> = mesh.indices.chunks_exact(3).map(|t| corners(mesh, t)).collect();
            let (cx, cz) = cell_of((triangles[0][0] + triangles[0][1] + triangles[0][2]) / 3.0, LIGHTING_CELL);
            let mut reach = 0.0f32;
            for [a, b, c] in &triangles {
                assert_eq!(cell_of((*a + *b + *c) / 3.0, LIGHTING_CELL), (cx, cz));
                reach = reach.max(a.distance(*b)).max(b.distance(*c)).max(c.distance(*a));
            }
            // A triangle overhangs its centroid's cell by less than its longest side.
            let bounds = mesh.bounds().unwrap();
            let (low_x, low_z) = (cx as f32 * LIGHTING_CELL - reach, cz as f32 * LIGHTING_CELL - reach);
            let (high_x, high_z) = (low_x + LIGHTING_CELL + 2.0 * reach, low_z + LIGHTING_CELL + 2.0 * reach);
            assert!(bounds.min.x >= low_x && bounds.min.z >= low_z, "{:?} {bounds:?}", chunk.part);
            assert!(bounds.max.x <= high_x && bounds.max.z <= high_z, "{:?} {bounds:?}", chunk.part);
        }
    }

    #[test]
    fn the_default_road_splits_into_several_chunks() {
        let world = static_drawables(&default_race());
        let road_chunks = chunked(&world, LIGHTING_CELL).into_iter().filter(|d| d.part == Part::Road).count();
        assert!(road_chunks >= 4, "{road_chunks} road chunks");
    }

    #[test]
    fn crowded_cells_are_quartered_and_the_rest_kept_whole() {
        // Cells west of x = 0 count as crowded.
        let crowded = |(min, _): (Vec2, Vec2)| min.x < 0.0;
        let grid = CellGrid { coarse: 40.0, finest: 20.0, crowded: &crowded, memo: Default::default() };
        assert_eq!(grid.cell_of(Vec3::new(-30.0, 0.0, 10.0)), ((1, -2, 0), 20.0));
        assert_eq!(grid.cell_of(Vec3::new(30.0, 0.0, 10.0)), ((0, 0, 0), 40.0));
        let mut ground = Mesh::default();
        let corners = [
            Vec3::new(-80.0, 0.0, 80.0),
            Vec3::new(80.0, 0.0, 80.0),
            Vec3::new(80.0, 0.0, -80.0),
            Vec3::new(-80.0, 0.0, -80.0),
        ];
        ground.push_quad(corners, Vec3::Y);
        let area = |mesh: &Mesh| -> f32 {
            mesh.indices
                .chunks_exact(3)
                .map(|t| {
                    let [a, b, c] = [0, 1, 2].map(|k| mesh.positions[t[k] as usize]);
                    0.5 * (b - a).cross(c - a).length()
                })
                .sum()
        };
        let chunks = cell_chunks(&Drawable::new(Part::Ground, ground.clone()), &grid);
        let total: f32 = chunks.iter().map(|d| area(&d.mesh)).sum();
        assert!((total - area(&ground)).abs() < 1e-2, "{total} of {}", area(&ground));
        for chunk in &chunks {
            let bounds = chunk.mesh.bounds().expect("triangles");
            let width = (bounds.max.x - bounds.min.x).max(bounds.max.z - bounds.min.z);
            let limit = if bounds.center().x < 0.0 { 20.0 } else { 40.0 };
            assert!(width <= limit + 1e-3, "{width} m wide at {:?}", bounds.center());
        }
        let west = chunks.iter().filter(|d| d.mesh.bounds().is_some_and(|b| b.center().x < 0.0)).count();
        let east = chunks.len() - west;
        // The 160 m square: 80 × 160 m in 20 m cells to the west, in 40 m cells to the east.
        assert_eq!((west, east), (4 * 8, 2 * 4));
    }

    #[test]
    fn a_drawable_inside_one_cell_comes_back_unchanged() {
        let half = 0.5 * LIGHTING_CELL;
        let inside = cube_at(Vec3::new(half, 1.0, half));
        assert_eq!(chunked(std::slice::from_ref(&inside), LIGHTING_CELL), vec![inside.clone()]);
        // The same cube across the line x = one cell splits, and loses the unused vertex.
        let across = cube_at(Vec3::new(LIGHTING_CELL, 1.0, half));
        let halves = chunked(std::slice::from_ref(&across), LIGHTING_CELL);
        assert_eq!(halves.len(), 2);
        assert!(halves.iter().all(|d| !d.mesh.positions.contains(&Vec3::ZERO)));
    }

    #[test]
    fn unusable_cell_sizes_and_broken_meshes_do_not_panic() {
        let world = static_drawables(&default_race());
        for cell in [0.0, -40.0, f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            assert_eq!(chunked(&world, cell), world, "cell {cell}");
        }
        // Every triangle is wider than the smallest cell: bisection stops at its budget.
        let tiny = chunked(&world, f32::MIN_POSITIVE);
        let before: usize = world.iter().map(|d| d.mesh.triangle_count()).sum();
        let after: usize = tiny.iter().map(|d| d.mesh.triangle_count()).sum();
        assert!(after >= before && after <= before + world.len() * (MAX_ADDED_TRIANGLES + 1), "{before} -> {after}");
        let mut broken = cube_at(Vec3::new(40.0, 0.0, 40.0));
        broken.mesh.indices.push(999);
        assert_eq!(chunked(std::slice::from_ref(&broken), LIGHTING_CELL), vec![broken.clone()]);
        let mut not_finite = cube_at(Vec3::new(40.0, 0.0, 40.0));
        not_finite.mesh.positions[0] = Vec3::NAN;
        let pieces = chunked(std::slice::from_ref(&not_finite), LIGHTING_CELL);
        assert_eq!(pieces.iter().map(|d| d.mesh.triangle_count()).sum::<usize>(), 12);
    }

    #[test]
    fn chunking_is_deterministic_and_keeps_the_input_order() {
        let world = static_drawables(&default_race());
        let chunks = chunked(&world, LIGHTING_CELL);
        assert_eq!(chunked(&world, LIGHTING_CELL), chunks);
        let mut parts: Vec<Part> = chunks.iter().map(|d| d.part).collect();
        parts.dedup();
        let mut world_parts: Vec<Part> = world.iter().map(|d| d.part).collect();
        world_parts.dedup();
        assert_eq!(parts, world_parts);
    }

    #[test]
    fn bounds_skip_non_finite_positions() {
        assert_eq!(Mesh::default().bounds(), None);
        let mut mesh = Mesh::default();
        for p in [Vec3::new(1.0, -2.0, 3.0), Vec3::NAN, Vec3::new(-1.0, 5.0, 0.0), Vec3::INFINITY] {
            mesh.push_vertex(p, Vec3::Y, Vec2::ZERO);
        }
        let bounds = mesh.bounds().unwrap();
        assert_eq!((bounds.min, bounds.max), (Vec3::new(-1.0, -2.0, 0.0), Vec3::new(1.0, 5.0, 3.0)));
        mesh.positions.retain(|p| !p.is_finite());
        assert_eq!(mesh.bounds(), None);
    }

    #[test]
    fn drawables_carry_their_material() {
        let road = Drawable::new(Part::Road, Mesh::default());
        assert_eq!(road.material, Material::for_part(Part::Road));
        let model = crate::model::default_car().unwrap();
        let drawables = model_drawables(&model);
        assert!(!drawables.is_empty());
        for drawable in &drawables {
            // The colour of a material with a base colour map is the factor times its mean.
            let mean = drawable.maps.as_ref().map_or([1.0; 3], |m| m.base_color_mean);
            let source = model.materials.iter().map(Material::from_gltf).find(|m| {
                let base_color = std::array::from_fn(|i| m.base_color[i] * mean[i]);
                Material { base_color, ..*m } == drawable.material
            });
            assert!(source.is_some(), "{:?}", drawable.material);
        }
        let paint = drawables.iter().find(|d| d.maps.as_ref().is_some_and(|m| m.base_color.is_some()));
        let paint = paint.expect("our car's paint has a livery");
        let [r, g, b] = paint.material.base_color;
        assert!(r > 3.0 * g && r > 3.0 * b, "the livery's mean is its red paint: {:?}", paint.material.base_color);
        let tyres = drawables.iter().find(|d| d.maps.as_ref().is_some_and(|m| m.normal.is_some()));
        let tyres = tyres.expect("our car's tyres have a tread normal map");
        assert_eq!(tyres.mesh.tangents.len(), tyres.mesh.positions.len(), "the file's tangents");
    }
}
