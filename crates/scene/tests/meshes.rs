//! Winding, orientation, normals and sizes of every mesh builder (spec finding 2: the book's cone
//! and cylinder are wound inconsistently, so every primitive is checked here).

use std::collections::HashMap;

use glam::{Vec2, Vec3};
use nvmc_scene::Race;
use nvmc_scene::geom::{ground_xy, signed_area_xz, triangulate_polygon_xz};
use nvmc_scene::mesh::{Mesh, cone, cube, cylinder};
use nvmc_scene::race::{Aabb, Building, Lamp, StartPose, Track, Tree, Tunnel, Weather};
use nvmc_scene::surface::Surface;
use nvmc_scene::world::{
    Part, ROAD_LIFT, WHEEL_CENTRES, building_mesh, car_body_mesh, car_drawables, car_wheels_mesh, ground_mesh,
    lamp_mesh, road_mesh, static_drawables, tree_crown_mesh, tree_trunk_mesh, tunnel_mesh,
};

const EPS: f32 = 1e-4;

// ---------------------------------------------------------------- helpers

/// Vertex ids after merging vertices at the same position (split vertices carry other normals).
fn welded_ids(mesh: &Mesh) -> Vec<usize> {
    let mut ids = HashMap::new();
    mesh.positions
        .iter()
        .map(|p| {
            let key = ((p.x / EPS).round() as i64, (p.y / EPS).round() as i64, (p.z / EPS).round() as i64);
            let next = ids.len();
            *ids.entry(key).or_insert(next)
        })
        .collect()
}

fn triangles(mesh: &Mesh) -> impl Iterator<Item = [Vec3; 3]> + '_ {
    mesh.indices.chunks_exact(3).map(|t| [0, 1, 2].map(|k| mesh.positions[t[k] as usize]))
}

fn face_normal([a, b, c]: [Vec3; 3]) -> Vec3 {
    (b - a).cross(c - a).normalize()
}

fn face_centroid([a, b, c]: [Vec3; 3]) -> Vec3 {
    (a + b + c) / 3.0
}

/// Counts of the directed edges of the welded mesh.
fn directed_edges(mesh: &Mesh) -> HashMap<(usize, usize), usize> {
    let ids = welded_ids(mesh);
    let mut edges = HashMap::new();
    for t in mesh.indices.chunks_exact(3) {
        for k in 0..3 {
            let (a, b) = (ids[t[k] as usize], ids[t[(k + 1) % 3] as usize]);
            *edges.entry((a, b)).or_insert(0) += 1;
        }
    }
    edges
}

/// Every edge is used once in each direction, except the edges `is_boundary` accepts, which
/// are used once in one direction only.
fn assert_consistent_winding(mesh: &Mesh, is_boundary: impl Fn(Vec3, Vec3) -> bool) {
    let ids = welded_ids(mesh);
    let mut position_of = HashMap::new();
    for (i, &id) in ids.iter().enumerate() {
        position_of.insert(id, mesh.positions[i]);
    }
    let edges = directed_edges(mesh);
    for (&(a, b), &count) in &edges {
        assert_eq!(count, 1, "edge {:?} -> {:?} used {count} times", position_of[&a], position_of[&b]);
        let reverse = edges.get(&(b, a)).copied().unwrap_or(0);
        if reverse == 0 {
            assert!(
                is_boundary(position_of[&a], position_of[&b]),
                "edge {:?} -> {:?} has no twin",
                position_of[&a],
                position_of[&b]
            );
        }
    }
}

fn assert_closed(mesh: &Mesh) {
    assert_consistent_winding(mesh, |_, _| false);
}

/// Signed volume with the origin as apex of every tetrahedron; positive means outward winding.
fn signed_volume(mesh: &Mesh) -> f32 {
    triangles(mesh).map(|[a, b, c]| a.dot(b.cross(c)) / 6.0).sum()
}

/// Unit per-vertex normals that agree with the faces they belong to.
fn assert_normals_agree(mesh: &Mesh) {
    assert_eq!(mesh.normals.len(), mesh.positions.len());
    assert_eq!(mesh.uvs.len(), mesh.positions.len());
    for n in &mesh.normals {
        assert!((n.length() - 1.0).abs() < 1e-4, "normal {n} is not unit");
    }
    for t in mesh.indices.chunks_exact(3) {
        let face = [0, 1, 2].map(|k| mesh.positions[t[k] as usize]);
        let (b, c) = (face[1] - face[0], face[2] - face[0]);
        if b.cross(c).length() < 1e-8 {
            continue;
        }
        let normal = face_normal(face);
        for &i in t {
            assert!(
                mesh.normals[i as usize].dot(normal) > 0.0,
                "vertex normal {} against face {normal}",
                mesh.normals[i as usize]
            );
        }
    }
}

/// Every face points away from `centre` (for convex meshes).
fn assert_faces_point_away_from(mesh: &Mesh, centre: impl Fn(Vec3) -> Vec3) {
    for face in triangles(mesh) {
        let middle = face_centroid(face);
        assert!((middle - centre(middle)).dot(face_normal(face)) > 0.0, "face at {middle} points inward");
    }
}

fn bounds(mesh: &Mesh) -> (Vec3, Vec3) {
    let min = mesh.positions.iter().fold(Vec3::splat(f32::MAX), |m, &p| m.min(p));
    let max = mesh.positions.iter().fold(Vec3::splat(f32::MIN), |m, &p| m.max(p));
    (min, max)
}

fn assert_vec_near(actual: Vec3, expected: Vec3) {
    assert!(actual.abs_diff_eq(expected, 1e-4), "{actual} != {expected}");
}

fn mean_position(mesh: &Mesh) -> Vec3 {
    mesh.positions.iter().sum::<Vec3>() / mesh.positions.len() as f32
}

fn point_in_polygon_xz(p: Vec3, polygon: &[Vec3]) -> bool {
    let q = ground_xy(p);
    let mut inside = false;
    for i in 0..polygon.len() {
        let (a, b) = (ground_xy(polygon[i]), ground_xy(polygon[(i + 1) % polygon.len()]));
        if (a.y > q.y) != (b.y > q.y) && q.x < a.x + (q.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            inside = !inside;
        }
    }
    inside
}

fn ground_points(xz: &[(f32, f32)]) -> Vec<Vec3> {
    xz.iter().map(|&(x, z)| Vec3::new(x, 0.0, z)).collect()
}

/// Points of a ring of `radius` about the origin, counter-clockwise seen from above.
fn ring(radius: f32, count: usize, arc: f32) -> Vec<Vec3> {
    (0..count)
        .map(|i| {
            let t = arc * i as f32 / count as f32;
            Vec3::new(radius * t.cos(), 0.0, -radius * t.sin())
        })
        .collect()
}

/// A round track driven counter-clockwise seen from above: the left curb is the inner one.
fn round_track() -> Track {
    Track { left: ring(20.0, 24, std::f32::consts::TAU), right: ring(26.0, 24, std::f32::consts::TAU) }
}

fn tiny_race() -> Race {
    Race {
        name: "tiny".into(),
        bbox: Aabb { min: Vec3::new(-40.0, 0.0, -40.0), max: Vec3::new(40.0, 20.0, 40.0) },
        track: round_track(),
        tunnels: Vec::new(),
        buildings: Vec::new(),
        trees: Vec::new(),
        lamps: Vec::new(),
        area_lights: Vec::new(),
        weather: Weather { sun_direction: Vec3::Y, cloud_density: 0.0, rain_strength: 0.0 },
        start: StartPose { position: Vec3::new(23.0, 0.0, 0.0), heading: std::f32::consts::PI },
        photographer_position: Vec3::new(0.0, 5.0, 0.0),
        observer_position: Vec3::new(0.0, 10.0, 0.0),
        car: Default::default(),
    }
}

fn l_footprint() -> Vec<Vec3> {
    // An L, counter-clockwise seen from above ((x, -z) turns left).
    ground_points(&[(0.0, 0.0), (6.0, 0.0), (6.0, -2.0), (2.0, -2.0), (2.0, -5.0), (0.0, -5.0)])
}

fn u_footprint() -> Vec<Vec3> {
    ground_points(&[
        (0.0, 0.0),
        (9.0, 0.0),
        (9.0, -6.0),
        (6.0, -6.0),
        (6.0, -2.0),
        (3.0, -2.0),
        (3.0, -6.0),
        (0.0, -6.0),
    ])
}

// ---------------------------------------------------------------- primitives

#[test]
#[should_panic(expected = "edge")]
fn winding_check_catches_one_flipped_face() {
    // The book's listings fail exactly this way (spec finding 2).
    let mut mesh = cube();
    mesh.indices.swap(1, 2);
    assert_closed(&mesh);
}

#[test]
fn cube_is_closed_outward_with_flat_normals() {
    let mesh = cube();
    assert_eq!(mesh.triangle_count(), 12);
    assert_closed(&mesh);
    assert_normals_agree(&mesh);
    assert_faces_point_away_from(&mesh, |_| Vec3::ZERO);
    assert!((signed_volume(&mesh) - 8.0).abs() < 1e-4);
    assert_eq!(bounds(&mesh), (Vec3::splat(-1.0), Vec3::splat(1.0)));
    for (n, t) in mesh.indices.chunks_exact(3).map(|t| (mesh.normals[t[0] as usize], t)) {
        let face = [0, 1, 2].map(|k| mesh.positions[t[k] as usize]);
        assert_vec_near(face_normal(face), n);
    }
}

#[test]
fn cone_is_closed_outward_with_2n_triangles() {
    for resolution in [3, 8, 16, 33] {
        let mesh = cone(resolution);
        assert_eq!(mesh.triangle_count(), 2 * resolution);
        assert_closed(&mesh);
        assert_normals_agree(&mesh);
        assert_faces_point_away_from(&mesh, |_| Vec3::new(0.0, 0.5, 0.0));
        assert!(signed_volume(&mesh) > 0.0);
        let (min, max) = bounds(&mesh);
        assert!(min.y.abs() < EPS && (max.y - 2.0).abs() < EPS);
        for p in mesh.positions.iter().filter(|p| p.y.abs() < EPS) {
            let radius = Vec2::new(p.x, p.z).length();
            assert!(radius < EPS || (radius - 1.0).abs() < EPS, "base point {p}");
        }
    }
}

#[test]
fn cone_volume_approaches_the_round_one() {
    // A pyramid over a regular n-gon: (1/3) · base area · height.
    let n = 64;
    let base = 0.5 * n as f32 * (std::f32::consts::TAU / n as f32).sin();
    assert!((signed_volume(&cone(n)) - base * 2.0 / 3.0).abs() < 1e-3);
}

#[test]
fn cylinder_is_closed_outward_with_4n_triangles() {
    for resolution in [3, 8, 16, 33] {
        let mesh = cylinder(resolution);
        assert_eq!(mesh.triangle_count(), 4 * resolution);
        assert_closed(&mesh);
        assert_normals_agree(&mesh);
        assert_faces_point_away_from(&mesh, |_| Vec3::new(0.0, 1.0, 0.0));
        let base = 0.5 * resolution as f32 * (std::f32::consts::TAU / resolution as f32).sin();
        assert!((signed_volume(&mesh) - base * 2.0).abs() < 1e-3);
        let (min, max) = bounds(&mesh);
        assert!(min.y.abs() < EPS && (max.y - 2.0).abs() < EPS);
    }
}

#[test]
fn cylinder_side_normals_are_smooth_and_radial() {
    let mesh = cylinder(16);
    for (p, n) in mesh.positions.iter().zip(&mesh.normals) {
        if n.y.abs() < EPS {
            assert_vec_near(*n, Vec3::new(p.x, 0.0, p.z));
        }
    }
}

#[test]
fn primitive_uvs_stay_in_the_unit_square() {
    for mesh in [cube(), cone(16), cylinder(16)] {
        assert!(mesh.uvs.iter().all(|uv| uv.cmpge(Vec2::ZERO).all() && uv.cmple(Vec2::ONE).all()));
    }
}

// ---------------------------------------------------------------- triangulation

fn assert_triangulates(points: &[Vec3]) {
    let triangles = triangulate_polygon_xz(points);
    assert_eq!(triangles.len(), points.len() - 2);
    let mut covered = 0.0;
    for t in &triangles {
        let corners = t.map(|i| points[i as usize]);
        let area = signed_area_xz(&corners);
        assert!(area > 0.0, "triangle {t:?} is not counter-clockwise from above");
        let normal = (corners[1] - corners[0]).cross(corners[2] - corners[0]);
        assert!(normal.y > 0.0);
        // Each triangle lies inside the polygon.
        assert!(point_in_polygon_xz(face_centroid(corners), points));
        covered += area;
    }
    assert!((covered - signed_area_xz(points).abs()).abs() < 1e-4, "covered {covered}");
}

#[test]
fn triangulates_convex_and_concave_polygons() {
    assert_triangulates(&ground_points(&[(0.0, 0.0), (1.0, 0.0), (0.0, -1.0)]));
    assert_triangulates(&ground_points(&[(0.0, 0.0), (4.0, 0.0), (4.0, -3.0), (0.0, -3.0)]));
    assert_triangulates(&l_footprint());
    assert_triangulates(&u_footprint());
    // A star: every other corner is reflex.
    let star: Vec<Vec3> = (0..10)
        .map(|i| {
            let t = std::f32::consts::TAU * i as f32 / 10.0;
            let r = if i % 2 == 0 { 5.0 } else { 2.0 };
            Vec3::new(r * t.cos(), 0.0, -r * t.sin())
        })
        .collect();
    assert_triangulates(&star);
}

#[test]
fn triangulation_tolerates_collinear_corners() {
    // A rectangle with extra corners along its edges, and the U with a split edge.
    assert_triangulates(&ground_points(&[
        (0.0, 0.0),
        (1.0, 0.0),
        (2.0, 0.0),
        (3.0, 0.0),
        (3.0, -2.0),
        (1.5, -2.0),
        (0.0, -2.0),
        (0.0, -1.0),
    ]));
    assert_triangulates(&ground_points(&[
        (0.0, 0.0),
        (4.5, 0.0),
        (9.0, 0.0),
        (9.0, -6.0),
        (6.0, -6.0),
        (6.0, -4.0),
        (6.0, -2.0),
        (3.0, -2.0),
        (3.0, -6.0),
        (0.0, -6.0),
    ]));
}

#[test]
fn triangulation_of_a_degenerate_polygon_still_gives_n_minus_2_triangles() {
    let flat = ground_points(&[(0.0, 0.0), (1.0, 0.0), (2.0, 0.0), (3.0, 0.0), (1.5, 0.0)]);
    let triangles = triangulate_polygon_xz(&flat);
    assert_eq!(triangles.len(), 3);
    assert!(triangles.iter().flatten().all(|&i| i < 5));
    assert!(triangulate_polygon_xz(&flat[..2]).is_empty());
}

#[test]
fn triangulation_of_a_clockwise_polygon_still_faces_up() {
    let mut clockwise = u_footprint();
    clockwise.reverse();
    assert_triangulates(&clockwise);
}

// ---------------------------------------------------------------- world

#[test]
fn ground_covers_the_box_facing_up_below_the_road() {
    let race = tiny_race();
    let mesh = ground_mesh(&race);
    assert_eq!(mesh.triangle_count(), 2);
    assert_normals_agree(&mesh);
    for face in triangles(&mesh) {
        assert_vec_near(face_normal(face), Vec3::Y);
    }
    let (min, max) = bounds(&mesh);
    assert_vec_near(min, race.bbox.min);
    assert_vec_near(max, Vec3::new(race.bbox.max.x, race.bbox.min.y, race.bbox.max.z));
    let road = road_mesh(&race.track);
    assert!(bounds(&road).0.y >= race.bbox.min.y + ROAD_LIFT - EPS);
}

#[test]
fn road_is_a_closed_strip_facing_up() {
    let track = round_track();
    let mesh = road_mesh(&track);
    assert_eq!(mesh.triangle_count(), 2 * track.left.len());
    assert_normals_agree(&mesh);
    for face in triangles(&mesh) {
        assert_vec_near(face_normal(face), Vec3::Y);
    }
    // A ring: the only unpaired edges are the two curbs.
    assert_consistent_winding(&mesh, |a, b| {
        let radius = |p: Vec3| Vec2::new(p.x, p.z).length();
        (radius(a) - radius(b)).abs() < 1e-3
    });
    // The covered area is the annulus between the two 24-gons.
    let polygon_area = |r: f32| 0.5 * 24.0 * r * r * (std::f32::consts::TAU / 24.0).sin();
    let area: f32 = triangles(&mesh).map(|[a, b, c]| 0.5 * (b - a).cross(c - a).length()).sum();
    assert!((area - (polygon_area(26.0) - polygon_area(20.0))).abs() < 1e-2);
}

#[test]
fn road_uvs_go_across_and_along() {
    let track = round_track();
    let mesh = road_mesh(&track);
    let width = 6.0;
    for (p, uv) in mesh.positions.iter().zip(&mesh.uvs) {
        let radius = Vec2::new(p.x, p.z).length();
        assert_eq!(uv.x, if radius < 23.0 { 0.0 } else { 1.0 });
    }
    // Along: v grows steadily and the last (repeated first) pair ends the loop after a whole
    // number of repeats, the loop's length in road widths rounded, so the texture has no seam.
    let vs: Vec<f32> = mesh.uvs.iter().step_by(2).map(|uv| uv.y).collect();
    assert!(vs.windows(2).all(|w| w[1] > w[0]));
    let middle_perimeter = 24.0 * 2.0 * 23.0 * (std::f32::consts::PI / 24.0).sin();
    let last = *vs.last().unwrap();
    assert_eq!(last, (middle_perimeter / width).round(), "{last} repeats for {} road widths", middle_perimeter / width);
    assert_eq!(vs.len(), track.left.len() + 1);
    // Each step along the road is as long in v as it is in road widths, to within the rounding.
    let stretch = last / (middle_perimeter / width);
    assert!((stretch - 1.0).abs() <= 0.5 / last, "stretched {stretch}x");
}

#[test]
fn the_ground_repeats_its_texture_once_a_metre() {
    let race = nvmc_scene::format::default_race();
    let ground = nvmc_scene::world::ground_mesh(&race);
    let (min, max) = (race.bbox.min, race.bbox.max);
    for (p, uv) in ground.positions.iter().zip(&ground.uvs) {
        // u along +x, v along −z, in metres from the race box's (min x, max z) corner.
        assert_eq!(*uv, Vec2::new(p.x - min.x, max.z - p.z));
    }
    let extent = ground.uvs.iter().fold(Vec2::ZERO, |m, uv| m.max(*uv));
    assert_eq!(extent, Vec2::new(max.x - min.x, max.z - min.z));
}

#[test]
fn road_with_swapped_curbs_still_faces_up() {
    let track = round_track();
    let swapped = Track { left: track.right.clone(), right: track.left.clone() };
    for face in triangles(&road_mesh(&swapped)) {
        assert_vec_near(face_normal(face), Vec3::Y);
    }
}

fn straight_tunnel() -> Tunnel {
    let curb = |x: f32| (0..5).map(|i| Vec3::new(x, 0.0, -3.0 * i as f32)).collect();
    Tunnel { left: curb(-3.0), right: curb(3.0), height: 4.0 }
}

fn curved_tunnel() -> Tunnel {
    Tunnel { left: ring(20.0, 7, 1.0), right: ring(26.0, 7, 1.0), height: 5.0 }
}

/// Every face has a twin with the same corners wound the other way.
fn assert_two_sided(mesh: &Mesh) {
    let edges = directed_edges(mesh);
    let ids = welded_ids(mesh);
    let mut faces = HashMap::new();
    for t in mesh.indices.chunks_exact(3) {
        let mut corners = [0, 1, 2].map(|k| ids[t[k] as usize]);
        let start = (0..3).min_by_key(|&k| corners[k]).unwrap();
        corners.rotate_left(start);
        *faces.entry(corners).or_insert(0) += 1;
    }
    for &[a, b, c] in faces.keys() {
        let twin = [a, c, b];
        assert_eq!(faces.get(&twin), Some(&1), "face {:?} has no twin", [a, b, c]);
    }
    assert!(!edges.is_empty());
}

#[test]
fn tunnel_walls_and_ceiling_face_both_ways() {
    for tunnel in [straight_tunnel(), curved_tunnel()] {
        let mesh = tunnel_mesh(&tunnel);
        let steps = tunnel.left.len() - 1;
        assert_eq!(mesh.triangle_count(), steps * 3 * 2 * 2);
        assert_two_sided(&mesh);
        assert_normals_agree(&mesh);
        let (min, max) = bounds(&mesh);
        assert!(min.y.abs() < EPS && (max.y - tunnel.height).abs() < EPS);
    }
}

#[test]
fn tunnel_inside_faces_look_into_the_tunnel() {
    let mesh = tunnel_mesh(&straight_tunnel());
    let (mut inward, mut outward) = (0, 0);
    for face in triangles(&mesh) {
        let (middle, normal) = (face_centroid(face), face_normal(face));
        let to_axis =
            if (middle.y - 4.0).abs() < EPS { Vec3::new(0.0, -middle.y, 0.0) } else { Vec3::new(-middle.x, 0.0, 0.0) };
        let facing = normal.dot(to_axis.normalize());
        assert!((facing.abs() - 1.0).abs() < EPS, "tunnel face {middle} is not axis aligned");
        if facing > 0.0 { inward += 1 } else { outward += 1 }
    }
    assert_eq!(inward, outward);
    // The floor is the road: no face lies at curb height.
    assert!(triangles(&mesh).all(|f| f.iter().any(|p| p.y > EPS)));
}

fn assert_building(building: &Building) {
    let mesh = building_mesh(building);
    let n = building.footprint.len();
    assert_eq!(mesh.triangle_count(), 2 * n + (n - 2));
    assert_normals_agree(&mesh);
    // Closed except for the missing floor.
    assert_consistent_winding(&mesh, |a, b| a.y.abs() < EPS && b.y.abs() < EPS);
    // Origin on the ground: the missing floor adds nothing, so this is the building's volume.
    assert!(signed_volume(&mesh) > 0.0);
    for face in triangles(&mesh) {
        let (middle, normal) = (face_centroid(face), face_normal(face));
        if normal.y.abs() < EPS {
            let step = 0.01 * Vec3::new(normal.x, 0.0, normal.z);
            assert!(!point_in_polygon_xz(middle + step, &building.footprint), "wall at {middle} faces inward");
            assert!(point_in_polygon_xz(middle - step, &building.footprint));
        } else {
            assert!(normal.y > 0.0, "roof face at {middle} faces down");
        }
    }
}

#[test]
fn box_building_is_closed_with_outward_walls() {
    let footprint = ground_points(&[(0.0, 0.0), (4.0, 0.0), (4.0, -3.0), (0.0, -3.0)]);
    let building = Building { footprint, heights: vec![5.0; 4] };
    assert_building(&building);
    assert!((signed_volume(&building_mesh(&building)) - 60.0).abs() < 1e-3);
}

#[test]
fn concave_buildings_work() {
    let l = Building { footprint: l_footprint(), heights: vec![3.0; 6] };
    assert_building(&l);
    let l_area = signed_area_xz(&l.footprint);
    assert!((signed_volume(&building_mesh(&l)) - 3.0 * l_area).abs() < 1e-3);
    assert_building(&Building { footprint: u_footprint(), heights: vec![7.0; 8] });
}

#[test]
fn sloped_and_stepped_roofs_follow_the_corner_heights() {
    let sloped = Building { footprint: l_footprint(), heights: vec![3.0, 6.0, 6.0, 4.0, 3.0, 3.0] };
    assert_building(&sloped);
    let stepped = Building { footprint: u_footprint(), heights: vec![4.0, 4.0, 9.0, 9.0, 9.0, 4.0, 4.0, 4.0] };
    assert_building(&stepped);
    let mesh = building_mesh(&sloped);
    for (corner, height) in sloped.footprint.iter().zip(&sloped.heights) {
        let top = *corner + Vec3::new(0.0, *height, 0.0);
        assert!(mesh.positions.iter().any(|p| p.abs_diff_eq(top, EPS)));
    }
    let (_, max) = bounds(&mesh);
    assert!((max.y - 6.0).abs() < EPS);
}

#[test]
fn clockwise_footprints_are_still_built_outward() {
    let mut footprint = l_footprint();
    footprint.reverse();
    assert_building(&Building { footprint, heights: vec![2.0, 3.0, 4.0, 5.0, 6.0, 7.0] });
}

#[test]
fn trees_are_closed_outward_and_as_tall_as_asked() {
    for tree in [
        Tree { position: Vec3::new(3.0, 0.0, -7.0), height: 4.1 },
        Tree { position: Vec3::new(-5.0, 1.0, 2.0), height: 9.0 },
    ] {
        let (trunk, crown) = (tree_trunk_mesh(&tree), tree_crown_mesh(&tree));
        for mesh in [&trunk, &crown] {
            assert_closed(mesh);
            assert_normals_agree(mesh);
            let axis = mean_position(mesh);
            assert_faces_point_away_from(mesh, |_| Vec3::new(tree.position.x, axis.y, tree.position.z));
            assert!(signed_volume(mesh) > 0.0);
        }
        let scale = tree.height / 4.1;
        let (trunk_min, trunk_max) = bounds(&trunk);
        let (crown_min, crown_max) = bounds(&crown);
        assert!((trunk_min.y - tree.position.y).abs() < EPS);
        assert!((trunk_max.y - tree.position.y - 0.8 * scale).abs() < EPS);
        assert!((crown_min.y - trunk_max.y).abs() < EPS, "crown sits on the trunk");
        assert!((crown_max.y - tree.position.y - tree.height).abs() < EPS);
        assert!(((trunk_max.x - trunk_min.x) - 0.5 * scale).abs() < EPS);
        assert!(((crown_max.x - crown_min.x) - 1.2 * scale).abs() < EPS);
    }
}

#[test]
fn lamp_is_a_closed_pole_with_a_head_as_tall_as_asked() {
    let lamp = Lamp { position: Vec3::new(4.0, 0.0, 4.0), height: 6.0 };
    let mesh = lamp_mesh(&lamp);
    assert_closed(&mesh);
    assert_normals_agree(&mesh);
    assert!(signed_volume(&mesh) > 0.0);
    let (min, max) = bounds(&mesh);
    assert!((min.y - lamp.position.y).abs() < EPS && (max.y - lamp.height).abs() < EPS);
    // Thin pole: only the head is wider than 0.1 m about the axis.
    let mut wide =
        mesh.positions.iter().filter(|p| Vec2::new(p.x - lamp.position.x, p.z - lamp.position.z).length() > 0.1);
    assert!(wide.clone().count() > 0 && wide.all(|p| p.y > 5.0));
    assert_eq!(mesh.triangle_count(), 4 * 8 + 12);
}

#[test]
fn car_body_is_the_books_box() {
    let mesh = car_body_mesh();
    assert_eq!(mesh.triangle_count(), 12);
    assert_closed(&mesh);
    assert_normals_agree(&mesh);
    assert_faces_point_away_from(&mesh, |_| Vec3::new(0.0, 0.8, 0.0));
    let (min, max) = bounds(&mesh);
    assert_vec_near(min, Vec3::new(-1.0, 0.3, -2.0));
    assert_vec_near(max, Vec3::new(1.0, 1.3, 2.0));
    assert!((signed_volume(&mesh) - 8.0).abs() < 1e-3);
}

#[test]
fn wheels_are_closed_outward_with_radius_0_3() {
    let mesh = car_wheels_mesh();
    assert_eq!(mesh.triangle_count(), 4 * 4 * 16);
    assert_closed(&mesh);
    assert_normals_agree(&mesh);
    assert!(signed_volume(&mesh) > 0.0);
    let nearest_centre =
        |p: Vec3| *WHEEL_CENTRES.iter().min_by(|a, b| a.distance(p).total_cmp(&b.distance(p))).unwrap();
    assert_faces_point_away_from(&mesh, nearest_centre);
    for centre in WHEEL_CENTRES {
        let around: Vec<Vec3> = mesh.positions.iter().copied().filter(|p| nearest_centre(*p) == centre).collect();
        let radius = around.iter().map(|p| Vec2::new(p.y - centre.y, p.z - centre.z).length()).fold(0.0, f32::max);
        let half_width = around.iter().map(|p| (p.x - centre.x).abs()).fold(0.0, f32::max);
        assert!((radius - 0.3).abs() < EPS, "radius {radius}");
        assert!((half_width - 0.05).abs() < EPS, "width {}", 2.0 * half_width);
    }
    // The wheels touch the ground the body floats above.
    assert!(bounds(&mesh).0.y.abs() < EPS);
}

#[test]
fn car_drawables_are_body_and_wheels() {
    let parts: Vec<Part> = car_drawables().iter().map(|d| d.part).collect();
    assert_eq!(parts, vec![Part::CarBody, Part::CarWheels]);
}

#[test]
fn static_drawables_omit_missing_parts() {
    let bare = tiny_race();
    let parts: Vec<Part> = static_drawables(&bare).iter().map(|d| d.part).collect();
    assert_eq!(parts, vec![Part::Ground, Part::Road]);

    let mut full = tiny_race();
    full.tunnels = vec![curved_tunnel()];
    full.buildings = vec![Building { footprint: u_footprint(), heights: vec![7.0; 8] }];
    full.trees = vec![
        Tree { position: Vec3::new(1.0, 0.0, 1.0), height: 5.0 },
        Tree { position: Vec3::new(-1.0, 0.0, 1.0), height: 3.0 },
    ];
    full.lamps = vec![Lamp { position: Vec3::new(1.0, 0.0, -1.0), height: 5.0 }];
    let drawables = static_drawables(&full);
    let parts: Vec<Part> = drawables.iter().map(|d| d.part).collect();
    // One building: its walls (the first facade) and its roof.
    assert_eq!(
        parts,
        vec![
            Part::Ground,
            Part::Road,
            Part::Tunnels,
            Part::Buildings,
            Part::Buildings,
            Part::TreeTrunks,
            Part::TreeCrowns,
            Part::Lamps
        ]
    );
    let surfaces: Vec<Option<Surface>> = drawables.iter().map(|d| d.surface).collect();
    assert_eq!(
        surfaces,
        [
            Some(Surface::Grass),
            Some(Surface::Road),
            Some(Surface::Concrete),
            Some(Surface::Facade(0)),
            Some(Surface::Roof),
            Some(Surface::Bark),
            Some(Surface::Leaves),
            None
        ]
    );
    let trunks = &drawables[5].mesh;
    assert_eq!(trunks.triangle_count(), 2 * 4 * 16);
    assert_closed(trunks);
    for drawable in &drawables {
        assert_normals_agree(&drawable.mesh);
        assert!(drawable.mesh.indices.iter().all(|&i| (i as usize) < drawable.mesh.positions.len()));
    }
}

/// book §7.4: the buildings wear the facades in turn, and every roof the roof texture; the
/// walls and roofs together are the buildings' meshes.
#[test]
fn buildings_take_the_facades_in_turn() {
    let mut race = tiny_race();
    let building = |x: f32, height: f32| Building {
        footprint: [(0.0, 0.0), (4.0, 0.0), (4.0, -4.0), (0.0, -4.0)].map(|(a, b)| Vec3::new(x + a, 0.0, b)).to_vec(),
        heights: vec![height; 4],
    };
    race.buildings = (0..5).map(|i| building(10.0 * i as f32, 5.0 + i as f32)).collect();
    let drawables = static_drawables(&race);
    let wearing = |surface| drawables.iter().find(|d| d.surface == Some(surface)).map(|d| &d.mesh);
    let tops = |mesh: &Mesh| {
        let mut heights: Vec<u32> = mesh.positions.iter().map(|p| p.y as u32).filter(|&y| y > 0).collect();
        heights.sort();
        heights.dedup();
        heights
    };
    assert_eq!(tops(wearing(Surface::Facade(0)).unwrap()), [5, 8], "buildings 0 and 3");
    assert_eq!(tops(wearing(Surface::Facade(1)).unwrap()), [6, 9], "buildings 1 and 4");
    assert_eq!(tops(wearing(Surface::Facade(2)).unwrap()), [7], "building 2");
    assert_eq!(tops(wearing(Surface::Roof).unwrap()), [5, 6, 7, 8, 9]);
    let walls_and_roofs: usize =
        drawables.iter().filter(|d| d.part == Part::Buildings).map(|d| d.mesh.triangle_count()).sum();
    let whole: usize = race.buildings.iter().map(|b| building_mesh(b).triangle_count()).sum();
    assert_eq!(walls_and_roofs, whole);
    let roof = wearing(Surface::Roof).unwrap();
    assert!(roof.normals.iter().all(|n| n.y > 0.99), "roofs face up");
}

// ---------------------------------------------------------------- normals at the default crease

/// How far each corner's vertex normal turns from its own face's normal, in degrees.
fn corner_deviations(mesh: &Mesh) -> Vec<f32> {
    mesh.indices
        .chunks_exact(3)
        .flat_map(|t| {
            let face = face_normal([0, 1, 2].map(|k| mesh.positions[t[k] as usize]));
            t.iter().map(move |&i| mesh.normals[i as usize].angle_between(face).to_degrees())
        })
        .collect()
}

/// book §6.6: buildings keep their sharp corners at the default crease angle, while the round
/// parts of the car are smoothed across their facets.
#[test]
fn at_the_default_crease_buildings_stay_sharp_and_the_car_turns_smooth() {
    let crease = nvmc_scene::normals::DEFAULT_CREASE_DEGREES;
    let building = Building { footprint: u_footprint(), heights: vec![12.0; u_footprint().len()] };
    let sharp = nvmc_scene::normals::smooth_normals(&building_mesh(&building), crease);
    let worst = corner_deviations(&sharp).into_iter().fold(0.0f32, f32::max);
    assert!(worst < 0.1, "a building corner normal turns {worst}° from its face");

    let car = nvmc_scene::model::default_car().expect("the built-in car loads");
    let mut smoothed_corners = 0;
    for part in &car.parts {
        let smooth = nvmc_scene::normals::smooth_normals(&part.mesh, crease);
        smoothed_corners += corner_deviations(&smooth).into_iter().filter(|&d| d > 1.0).count();
    }
    assert!(smoothed_corners > 100, "only {smoothed_corners} car corners are smoothed");
}

/// The book's chapter-4 race crowds a dozen lamps on its start straight: its lit world is cut
/// finer there than into the plain 40 m cells, with every triangle's area kept.
#[test]
fn crowded_lighting_cells_are_cut_finer() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/nvmc-book/race-chapter4.js");
    if !path.is_file() {
        println!("note: {} is absent; skipping the crowded cells of the book's race", path.display());
        return;
    }
    let race = nvmc_scene::format::load_race(&path).unwrap_or_else(|e| panic!("{e}"));
    let world = static_drawables(&race);
    let coarse = nvmc_scene::world::chunked(&world, nvmc_scene::world::LIGHTING_CELL);
    let cells = nvmc_scene::world::lighting_chunks(&race, &world);
    assert!(cells.len() > coarse.len(), "{} chunks against {} in 40 m cells", cells.len(), coarse.len());
    let area = |drawables: &[nvmc_scene::world::Drawable], part: Part| -> f32 {
        drawables
            .iter()
            .filter(|d| d.part == part)
            .flat_map(|d| triangles(&d.mesh))
            .map(|[a, b, c]| 0.5 * (b - a).cross(c - a).length())
            .sum()
    };
    for part in world.iter().map(|d| d.part) {
        let (whole, cut) = (area(&world, part), area(&cells, part));
        assert!((whole - cut).abs() <= 1e-4 * whole.max(1.0), "{part:?}: {cut} m² of {whole}");
    }
}
