//! Shadow volumes of the sun (book §8.5), made once per mesh for any sun direction: the vertex
//! shader (shadow_volume.wgsl) decides per face whether it is lit and moves each vertex by its
//! role, so a moving sun or car needs no new geometry.
//!
//! A closed mesh's volume is bounded by its silhouette's walls, every wall's far edge at the
//! single point at infinity away from a directional light (so there is no far cap), and a near
//! cap of the faces turned away from the sun, their winding reversed: the volume is the space
//! behind the mesh, and a lit face lies outside it whatever the rounding (the near-cap choice of
//! "dark caps"). A mesh that is not closed (an edge without its opposite, or with more than one)
//! cannot bound a volume through its silhouette: each of its triangles casts its own prism,
//! the triangle and its reverse as a closed pair, so both of its faces cast as in a shadow map.

use std::collections::HashMap;

use glam::{Vec3, Vec4};

use crate::mesh::Mesh;

/// What a vertex of a volume mesh becomes under a sun direction (shadow_volume.wgsl's `role`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// A wall's corner: in place where its face is lit, at infinity away from the sun where its
    /// face is turned away. A wall between two faces of the same kind has no area.
    Wall,
    /// A near cap's corner: in place where its face is turned away from the sun; a lit face's
    /// cap collapses to a point.
    Cap,
}

impl Role {
    /// Its value in the w of a vertex's `faces` entry.
    pub fn code(self) -> f32 {
        match self {
            Role::Wall => 0.0,
            Role::Cap => 1.0,
        }
    }
}

/// A mesh's shadow-volume geometry in the mesh's own space.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VolumeMesh {
    pub positions: Vec<Vec3>,
    /// Per vertex: its face's unit normal (xyz) and its `Role::code` (w).
    pub faces: Vec<Vec4>,
    pub indices: Vec<u32>,
    /// Whether the mesh is closed (its volume follows its silhouette) or casts a prism per triangle.
    pub closed: bool,
    /// Triangles of no area (or not finite), which cast nothing.
    pub degenerate: usize,
}

/// A triangle of the mesh by welded corners, with its unit normal.
struct Face {
    corners: [u32; 3],
    positions: [Vec3; 3],
    normal: Vec3,
}

/// Corners welded by exact position: a mesh split at creases or uv seams is still closed.
fn faces(mesh: &Mesh) -> (Vec<Face>, usize) {
    let mut ids: HashMap<[u32; 3], u32> = HashMap::new();
    // + 0.0 makes −0.0 the same corner as 0.0.
    let mut weld = |p: Vec3| {
        let key = [(p.x + 0.0).to_bits(), (p.y + 0.0).to_bits(), (p.z + 0.0).to_bits()];
        let next = ids.len() as u32;
        *ids.entry(key).or_insert(next)
    };
    let mut faces = Vec::with_capacity(mesh.triangle_count());
    let mut degenerate = 0;
    for t in mesh.indices.chunks_exact(3) {
        let positions = [0, 1, 2].map(|k| mesh.positions[t[k] as usize]);
        let normal = (positions[1] - positions[0]).cross(positions[2] - positions[0]).normalize_or_zero();
        let corners = positions.map(&mut weld);
        let distinct = corners[0] != corners[1] && corners[1] != corners[2] && corners[0] != corners[2];
        if normal == Vec3::ZERO || !normal.is_finite() || !distinct {
            degenerate += 1;
            continue;
        }
        faces.push(Face { corners, positions, normal });
    }
    (faces, degenerate)
}

/// For a closed mesh, each edge once as (face on whose winding it runs a→b, corner a, corner b,
/// the face that runs it b→a); None when some directed edge is missing its opposite or repeats.
fn closed_edges(faces: &[Face]) -> Option<Vec<(usize, usize, usize)>> {
    let mut directed: HashMap<(u32, u32), (usize, usize)> = HashMap::with_capacity(faces.len() * 3);
    for (f, face) in faces.iter().enumerate() {
        for k in 0..3 {
            let edge = (face.corners[k], face.corners[(k + 1) % 3]);
            if directed.insert(edge, (f, k)).is_some() {
                return None;
            }
        }
    }
    let mut edges = Vec::with_capacity(directed.len() / 2);
    for (&(a, b), &(f, k)) in &directed {
        let &(g, _) = directed.get(&(b, a))?;
        if a < b {
            edges.push((f, k, g));
        }
    }
    // The map's order is random; a sorted list makes the same mesh give the same bytes.
    edges.sort_unstable();
    Some(edges)
}

impl VolumeMesh {
    fn vertex(&mut self, position: Vec3, normal: Vec3, role: Role) -> u32 {
        self.positions.push(position);
        self.faces.push(normal.extend(role.code()));
        self.positions.len() as u32 - 1
    }

    /// The near cap of a face: its corners in reverse order.
    fn cap(&mut self, corners: [Vec3; 3], normal: Vec3) {
        let [a, b, c] = corners.map(|p| self.vertex(p, normal, Role::Cap));
        self.indices.extend([a, c, b]);
    }

    /// The wall on edge a→b of the face of normal `front` (which the face of normal `back` runs
    /// b→a): b, a on `front`'s side, then a, b on `back`'s. Whichever face is lit keeps its two
    /// corners in place; the wall then runs the edge opposite to that face's winding, as a
    /// closed surface's neighbours do.
    fn wall(&mut self, a: Vec3, b: Vec3, front: Vec3, back: Vec3) {
        let corners = [(b, front), (a, front), (a, back), (b, back)].map(|(p, n)| self.vertex(p, n, Role::Wall));
        self.indices.extend([corners[0], corners[1], corners[2], corners[0], corners[2], corners[3]]);
    }

    /// The volume geometry of `mesh`.
    pub fn of(mesh: &Mesh) -> VolumeMesh {
        let (faces, degenerate) = faces(mesh);
        let mut volume = VolumeMesh { degenerate, ..VolumeMesh::default() };
        match closed_edges(&faces) {
            Some(edges) => {
                volume.closed = true;
                for face in &faces {
                    volume.cap(face.positions, face.normal);
                }
                for (f, k, g) in edges {
                    let (a, b) = (faces[f].positions[k], faces[f].positions[(k + 1) % 3]);
                    volume.wall(a, b, faces[f].normal, faces[g].normal);
                }
            }
            None => {
                for face in &faces {
                    let [p, q, r] = face.positions;
                    volume.cap(face.positions, face.normal);
                    volume.cap([p, r, q], -face.normal);
                    for (a, b) in [(p, q), (q, r), (r, p)] {
                        volume.wall(a, b, face.normal, -face.normal);
                    }
                }
            }
        }
        volume
    }

    /// What the vertex shader makes of vertex `i` with the sun towards `towards_sun` (in the
    /// mesh's space): a homogeneous position in that space, or None where it collapses. A CPU
    /// copy of shadow_volume.wgsl's rule, for tests.
    pub fn placed(&self, i: usize, towards_sun: Vec3) -> Option<Vec4> {
        let face = self.faces[i];
        let lit = face.truncate().dot(towards_sun) > 0.0;
        let in_place = self.positions[i].extend(1.0);
        if face.w == Role::Cap.code() {
            return (!lit).then_some(in_place);
        }
        Some(if lit { in_place } else { (-towards_sun).extend(0.0) })
    }

    /// The triangles of area the volume has under the sun towards `towards_sun`, as homogeneous
    /// corners.
    pub fn triangles(&self, towards_sun: Vec3) -> Vec<[Vec4; 3]> {
        self.indices
            .chunks_exact(3)
            .filter_map(|t| {
                let corners = [0, 1, 2].map(|k| self.placed(t[k] as usize, towards_sun));
                let [Some(a), Some(b), Some(c)] = corners else { return None };
                (a != b && b != c && a != c).then_some([a, b, c])
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh;

    /// Every directed edge of the triangles matched by its opposite: a closed, consistently
    /// wound surface.
    fn is_closed_and_oriented(triangles: &[[Vec4; 3]]) -> bool {
        let key = |p: Vec4| p.to_array().map(|c| (c + 0.0).to_bits());
        let mut count: HashMap<([u32; 4], [u32; 4]), i32> = HashMap::new();
        for t in triangles {
            for k in 0..3 {
                let (a, b) = (key(t[k]), key(t[(k + 1) % 3]));
                *count.entry((a, b)).or_default() += 1;
                *count.entry((b, a)).or_default() -= 1;
            }
        }
        count.values().all(|&c| c == 0)
    }

    /// The winding number of the volume around `point`: the triangles' signed solid angles
    /// (van Oosterom and Strackee) over 4π, points at infinity brought to `far` along them.
    fn winding(triangles: &[[Vec4; 3]], point: Vec3, far: f32) -> f32 {
        let finite = |p: Vec4| if p.w == 0.0 { point + p.truncate() * far } else { p.truncate() };
        let mut sum = 0.0f64;
        for t in triangles {
            let [a, b, c] = t.map(|p| (finite(p) - point).as_dvec3());
            let (la, lb, lc) = (a.length(), b.length(), c.length());
            let numerator = a.dot(b.cross(c));
            let denominator = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
            sum += 2.0 * numerator.atan2(denominator);
        }
        (sum / (4.0 * std::f64::consts::PI)) as f32
    }

    fn unit_cube_at(centre: Vec3) -> Mesh {
        mesh::cube().transformed(glam::Mat4::from_translation(centre) * glam::Mat4::from_scale(Vec3::splat(0.5)))
    }

    fn suns() -> Vec<Vec3> {
        vec![
            Vec3::Y,
            Vec3::new(2.4, 1.0, 0.0).normalize(),
            Vec3::new(-0.3, 0.8, 0.5).normalize(),
            Vec3::new(1.0, 0.01, 0.2).normalize(),
        ]
    }

    #[test]
    fn primitives_are_closed_and_a_square_is_not() {
        for (name, m) in [("cube", mesh::cube()), ("cone", mesh::cone(12)), ("cylinder", mesh::cylinder(12))] {
            let volume = VolumeMesh::of(&m);
            assert!(volume.closed, "{name}");
            assert_eq!(volume.degenerate, 0, "{name}");
        }
        let mut square = Mesh::default();
        square.push_quad([Vec3::ZERO, Vec3::X, Vec3::new(1.0, 0.0, -1.0), Vec3::NEG_Z], Vec3::Y);
        assert!(!VolumeMesh::of(&square).closed);
        // A cube missing a face, and one whose face winds the wrong way, are open too.
        let mut open = mesh::cube();
        open.indices.truncate(open.indices.len() - 6);
        assert!(!VolumeMesh::of(&open).closed);
        let mut flipped = mesh::cube();
        flipped.indices.swap(0, 1);
        assert!(!VolumeMesh::of(&flipped).closed);
    }

    #[test]
    fn every_volume_is_closed_and_oriented_under_any_sun() {
        let mut square = Mesh::default();
        square.push_quad([Vec3::ZERO, Vec3::X, Vec3::new(1.0, 0.0, -1.0), Vec3::NEG_Z], Vec3::Y);
        for (name, m) in [("cube", mesh::cube()), ("cone", mesh::cone(9)), ("square", square)] {
            let volume = VolumeMesh::of(&m);
            for sun in suns() {
                let triangles = volume.triangles(sun);
                assert!(!triangles.is_empty(), "{name} under {sun}");
                assert!(is_closed_and_oriented(&triangles), "{name} under {sun}");
            }
        }
    }

    /// Points behind the cube from the sun are inside its volume once; points beside it, in
    /// front of it, or on its lit faces are not.
    #[test]
    fn the_volume_holds_exactly_what_the_cube_hides_from_the_sun() {
        let centre = Vec3::new(0.0, 3.0, 0.0);
        let volume = VolumeMesh::of(&unit_cube_at(centre));
        for sun in suns() {
            let triangles = volume.triangles(sun);
            // Beyond the cube's far side (its corners reach 0.87 from the centre): the cube's
            // inside is not in the volume, whose near cap is the faces turned away.
            let behind = [0.9, 2.0, 10.0].map(|d| centre - sun * d);
            for p in behind {
                assert!((winding(&triangles, p, 1e5) - 1.0).abs() < 1e-3, "{p} under {sun}");
            }
            let side = sun.cross(Vec3::Z).normalize_or(Vec3::X).cross(sun).normalize();
            let outside = [centre + sun * 2.0, centre - sun * 3.0 + side * 1.2, centre + side * 0.9];
            for p in outside {
                assert!(winding(&triangles, p, 1e5).abs() < 1e-3, "{p} under {sun}");
            }
        }
    }

    /// An open square casts from both faces: the space under it is shadowed from above, and with
    /// the sun below, the space above.
    #[test]
    fn an_open_mesh_casts_a_prism_per_triangle_from_either_face() {
        let mut square = Mesh::default();
        square.push_quad([Vec3::ZERO, Vec3::X, Vec3::new(1.0, 0.0, -1.0), Vec3::NEG_Z], Vec3::Y);
        let volume = VolumeMesh::of(&square);
        // Off the diagonal the two triangles share.
        let centre = Vec3::new(0.7, 0.0, -0.35);
        for sun in [Vec3::Y, Vec3::NEG_Y, Vec3::new(0.3, 1.0, 0.2).normalize()] {
            let triangles = volume.triangles(sun);
            let below = centre - sun * 2.0;
            let count = winding(&triangles, below, 1e5);
            assert!((count - 1.0).abs() < 1e-3, "{below} under {sun}: {count}");
            assert!(winding(&triangles, centre + sun * 2.0, 1e5).abs() < 1e-3, "above under {sun}");
        }
    }

    #[test]
    fn degenerate_triangles_cast_nothing_and_welding_ignores_seams() {
        let mut m = mesh::cube();
        let base = m.positions.len() as u32;
        m.positions.extend([Vec3::ZERO, Vec3::X, Vec3::X * 2.0]);
        m.positions.push(Vec3::new(f32::NAN, 0.0, 0.0));
        m.indices.extend([base, base + 1, base + 2, base, base + 1, base + 3]);
        let volume = VolumeMesh::of(&m);
        assert_eq!(volume.degenerate, 2);
        assert!(volume.closed, "the cube's own faces still close");
        // The same volume twice gives the same bytes.
        assert_eq!(volume, VolumeMesh::of(&m));
    }
}
