//! Vertex normals (book §6.6): area-weighted smoothing with a crease angle, and the matrix that
//! carries normals through a model transform.

use std::collections::HashMap;

use glam::{Mat3, Mat4, Vec3, Vec4};

use crate::mesh::Mesh;

/// Default crease angle in degrees: dihedral angles above it stay sharp, below it are smoothed.
/// Book §6.6 gives no value (spec GAP). Adjacent sides of our 16-sided wheels and trunks meet at
/// 22.5° (a 20-gon at 18°) and a finely tessellated car body at less, so they are smoothed; box
/// corners (90°) and the 45° chamfers of building footprints stay sharp, because smoothing a
/// corner of a large flat wall would shade the whole wall as a gradient.
pub const DEFAULT_CREASE_DEGREES: f32 = 40.0;

/// Per-vertex normals weighted by triangle area (book eq. 6.27), with vertices split where the
/// angle between adjacent face normals exceeds `crease_degrees` (book §6.6 creases, option (a):
/// duplicate vertices).
///
/// Vertices that share position and uv are welded first, so a mesh that arrives with flat
/// (per-face split) vertices is smoothed too; vertices with different uvs stay apart. The faces
/// around a corner are gathered by position alone, though, so a uv seam (the cylinder's) is not
/// a crease: both sides of it get the same normal.
///
/// Each corner's normal sums the faces around its position whose normal is within the crease
/// angle of its own triangle's, so smoothing groups are judged per face, not chained across a
/// mesh. Degenerate triangles (zero area, non-finite positions) add nothing; their corners take
/// all the faces around them, and a vertex whose faces are all degenerate gets a zero normal,
/// which the lit shaders must guard against. A triangle with an index past the vertices is dropped; no builder
/// makes one.
///
/// Returns a new mesh with the same triangles (same order and winding) and positions/uvs
/// preserved; `normals.len() == positions.len()`.
pub fn smooth_normals(mesh: &Mesh, crease_degrees: f32) -> Mesh {
    let triangles = indexed_triangles(mesh);
    let uv = |i: usize| mesh.uvs.get(i).copied().unwrap_or_default();

    // The cross product's length is twice the area, so summing it weights by area (eq. 6.27).
    let faces: Vec<Option<Face>> = triangles
        .iter()
        .map(|&[a, b, c]| {
            let [a, b, c] = [a, b, c].map(|i| mesh.positions[i]);
            let weighted = (b - a).cross(c - a);
            weighted.try_normalize().map(|unit| Face { weighted, unit })
        })
        .collect();

    let mut position_ids = HashMap::new();
    let position_of: Vec<usize> = mesh
        .positions
        .iter()
        .map(|&p| {
            let next = position_ids.len();
            *position_ids.entry(vec3_key(p)).or_insert(next)
        })
        .collect();
    let mut faces_at = vec![Vec::new(); position_ids.len()];
    for (face, triangle) in triangles.iter().enumerate() {
        if faces[face].is_some() {
            for &corner in triangle {
                faces_at[position_of[corner]].push(face);
            }
        }
    }

    let cos_crease = crease_degrees.to_radians().cos();
    let corner_normal = |own: usize, corner: usize| -> Vec3 {
        let in_group = |other: usize, face: &Face| match &faces[own] {
            Some(own_face) => other == own || own_face.unit.dot(face.unit) >= cos_crease,
            None => true,
        };
        faces_at[position_of[corner]]
            .iter()
            .filter_map(|&other| faces[other].as_ref().filter(|face| in_group(other, face)))
            .map(|face| face.weighted)
            .sum::<Vec3>()
            .normalize_or_zero()
    };

    let mut output = Mesh::default();
    let mut output_ids = HashMap::new();
    for (face, triangle) in triangles.iter().enumerate() {
        for &corner in triangle {
            let normal = corner_normal(face, corner);
            let (position, uv) = (mesh.positions[corner], uv(corner));
            let key = (vec3_key(position), uv.to_array().map(float_key), vec3_key(normal));
            let index = *output_ids.entry(key).or_insert_with(|| output.push_vertex(position, normal, uv));
            output.indices.push(index);
        }
    }
    output
}

/// A non-degenerate triangle's normal, both scaled by twice its area and of unit length.
struct Face {
    weighted: Vec3,
    unit: Vec3,
}

/// Bit patterns for hashing, with −0 made +0 so that the two zeros weld.
fn float_key(x: f32) -> u32 {
    (x + 0.0).to_bits()
}

fn vec3_key(v: Vec3) -> [u32; 3] {
    v.to_array().map(float_key)
}

/// Per-vertex tangents for tangent-space normal maps (book §7.8.3): the direction in which the
/// texture's u grows, accumulated over each vertex's triangles (weighted by their area, as the
/// normals are), made orthogonal to the vertex normal (Gram-Schmidt) and unit; w is the
/// handedness, +1 where (normal × tangent) points the way v grows and −1 where the texture is
/// mirrored. A vertex whose triangles have no uv area (or a zero normal) gets some unit vector
/// orthogonal to its normal, so no tangent is ever NaN. `mesh` carries the normals it is shaded
/// with (`smooth_normals`); the result has one tangent per position.
pub fn tangents(mesh: &Mesh) -> Vec<Vec4> {
    let count = mesh.positions.len();
    let (mut along_u, mut along_v) = (vec![Vec3::ZERO; count], vec![Vec3::ZERO; count]);
    let uv = |i: usize| mesh.uvs.get(i).copied().unwrap_or_default();
    for t in mesh.indices.chunks_exact(3) {
        let [a, b, c] = [t[0], t[1], t[2]].map(|i| i as usize);
        if [a, b, c].iter().any(|&i| i >= count) {
            continue;
        }
        let (e1, e2) = (mesh.positions[b] - mesh.positions[a], mesh.positions[c] - mesh.positions[a]);
        let (d1, d2) = (uv(b) - uv(a), uv(c) - uv(a));
        let det = d1.x * d2.y - d2.x * d1.y;
        if !det.is_finite() || det == 0.0 {
            continue;
        }
        // The edges as combinations of ∂p/∂u and ∂p/∂v; scaled by |det|, each triangle weighs by
        // its area, and a mirrored one keeps the sign of its own v direction.
        let sign = det.signum();
        let u_dir = (e1 * d2.y - e2 * d1.y) * sign;
        let v_dir = (e2 * d1.x - e1 * d2.x) * sign;
        if !(u_dir.is_finite() && v_dir.is_finite()) {
            continue;
        }
        for i in [a, b, c] {
            along_u[i] += u_dir;
            along_v[i] += v_dir;
        }
    }
    (0..count)
        .map(|i| {
            let normal = mesh.normals.get(i).copied().unwrap_or_default().try_normalize().unwrap_or(Vec3::Y);
            let tangent = (along_u[i] - normal * normal.dot(along_u[i]))
                .try_normalize()
                .unwrap_or_else(|| normal.any_orthonormal_vector());
            let handedness = if normal.cross(tangent).dot(along_v[i]) < 0.0 { -1.0 } else { 1.0 };
            tangent.extend(handedness)
        })
        .collect()
}

/// The mesh with MikkTSpace tangents for the uvs of `uv_set` (0: `uvs`, 1: `uvs1`), what glTF
/// asks of a model that has a normal map and no tangents (glTF 2.0 §3.7.2.1), so that the map
/// reads as it was baked. The uvs are glTF's, v down the image, and a normal map's green points
/// up it (glTF 2.0 §3.9.3: +Y up, as the maps are baked in a v-up space): MikkTSpace runs on
/// (u, 1 − v), so the bitangent, normal × tangent × w, points where green does. MikkTSpace gives each triangle corner its own tangent; a vertex whose
/// corners got different ones is split, so the result may have more vertices (same triangles,
/// order and winding). Corners it leaves without a tangent (degenerate triangles with no
/// neighbours) take any direction across the normal.
pub fn mikktspace_tangents(mesh: &Mesh, uv_set: u32) -> Mesh {
    struct Corners<'m> {
        mesh: &'m Mesh,
        uvs: &'m [glam::Vec2],
        triangles: Vec<[usize; 3]>,
        tangents: Vec<Option<[f32; 4]>>,
    }
    impl bevy_mikktspace::Geometry for Corners<'_> {
        fn num_faces(&self) -> usize {
            self.triangles.len()
        }
        fn num_vertices_of_face(&self, _face: usize) -> usize {
            3
        }
        fn position(&self, face: usize, vert: usize) -> [f32; 3] {
            self.mesh.positions[self.triangles[face][vert]].to_array()
        }
        fn normal(&self, face: usize, vert: usize) -> [f32; 3] {
            self.mesh.normals.get(self.triangles[face][vert]).copied().unwrap_or(Vec3::Y).to_array()
        }
        fn tex_coord(&self, face: usize, vert: usize) -> [f32; 2] {
            let uv = self.uvs.get(self.triangles[face][vert]).copied().unwrap_or_default();
            [uv.x, 1.0 - uv.y]
        }
        fn set_tangent(&mut self, space: Option<bevy_mikktspace::TangentSpace>, face: usize, vert: usize) {
            self.tangents[face * 3 + vert] = space.map(|s| s.tangent_encoded());
        }
    }
    let triangles = indexed_triangles(mesh);
    let uvs = if uv_set == 1 { &mesh.uvs1 } else { &mesh.uvs };
    let mut corners = Corners { mesh, uvs, tangents: vec![None; triangles.len() * 3], triangles };
    // It fails only on more faces than its indices hold, far past a model's limits; every
    // corner then takes the fallback below.
    let _ = bevy_mikktspace::generate_tangents(&mut corners);

    let mut output = Mesh::default();
    let mut split: HashMap<(usize, [u32; 4]), u32> = HashMap::new();
    for (corner, &vertex) in corners.triangles.iter().flatten().enumerate() {
        let normal = mesh.normals.get(vertex).copied().unwrap_or(Vec3::Y).normalize_or(Vec3::Y);
        let tangent = corners.tangents[corner]
            .map(Vec4::from_array)
            .filter(|t| t.is_finite() && t.truncate().length_squared() > 0.0)
            .unwrap_or_else(|| normal.any_orthonormal_vector().extend(1.0));
        let index = *split.entry((vertex, tangent.to_array().map(f32::to_bits))).or_insert_with(|| {
            let uv = |uvs: &[glam::Vec2]| uvs.get(vertex).copied().unwrap_or_default();
            output.positions.push(mesh.positions[vertex]);
            output.normals.push(mesh.normals.get(vertex).copied().unwrap_or_default());
            output.uvs.push(uv(&mesh.uvs));
            if !mesh.uvs1.is_empty() {
                output.uvs1.push(uv(&mesh.uvs1));
            }
            output.tangents.push(tangent);
            output.positions.len() as u32 - 1
        });
        output.indices.push(index);
    }
    output
}

/// The mesh's triangles as vertex indices, those with an index past the vertices dropped.
fn indexed_triangles(mesh: &Mesh) -> Vec<[usize; 3]> {
    let count = mesh.positions.len();
    mesh.indices
        .chunks_exact(3)
        .map(|t| [t[0], t[1], t[2]].map(|i| i as usize))
        .filter(|t| t.iter().all(|&i| i < count))
        .collect()
}

/// The matrix that takes normals from model to world space: the inverse transpose of the upper
/// 3×3 (book eq. 6.29–6.30). The inverse transpose is the cofactor matrix over the determinant;
/// we keep only the determinant's sign, which keeps outward normals outward under a mirror and
/// leaves the matrix defined for singular transforms (no division). The result is a positive
/// multiple of the inverse transpose, so callers normalise the normals afterwards.
pub fn normal_matrix(model: Mat4) -> Mat3 {
    let linear = Mat3::from_mat4(model);
    let [a, b, c] = [linear.x_axis, linear.y_axis, linear.z_axis];
    let sign = if linear.determinant() < 0.0 { -1.0 } else { 1.0 };
    Mat3::from_cols(b.cross(c), c.cross(a), a.cross(b)) * sign
}

/// A mesh split into its faces for flat shading (book §6.8): every triangle has three corners
/// of its own, each carrying the face's unit normal and centroid, so a shader can light the
/// face once, at its centroid, and give all its fragments that colour.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Faceted {
    pub positions: Vec<Vec3>,
    /// Zero for a degenerate face (no area, or not finite): the lit shaders face it to the viewer.
    pub normals: Vec<Vec3>,
    pub centroids: Vec<Vec3>,
}

/// The faces of `mesh`, in order; corners keep their winding. A triangle with an index past the
/// vertices is dropped, as in `smooth_normals`.
pub fn faceted(mesh: &Mesh) -> Faceted {
    let mut faces = Faceted::default();
    for t in mesh.indices.chunks_exact(3) {
        let Some(corners) = [t[0], t[1], t[2]]
            .map(|i| mesh.positions.get(i as usize).copied())
            .into_iter()
            .collect::<Option<Vec<Vec3>>>()
        else {
            continue;
        };
        let normal = (corners[1] - corners[0]).cross(corners[2] - corners[0]).normalize_or_zero();
        let centroid = (corners[0] + corners[1] + corners[2]) / 3.0;
        for corner in corners {
            faces.positions.push(corner);
            faces.normals.push(normal);
            faces.centroids.push(centroid);
        }
    }
    faces
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit quad on the ground facing up, u along +x and v along −z (as the ground's uvs run).
    fn ground_quad(uvs: [glam::Vec2; 4]) -> Mesh {
        let mut mesh = Mesh::default();
        let corners =
            [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1.0, 0.0, 0.0), Vec3::new(1.0, 0.0, -1.0), Vec3::new(0.0, 0.0, -1.0)];
        mesh.push_quad_with_uvs(corners, Vec3::Y, uvs);
        mesh
    }

    #[test]
    fn tangents_follow_u_and_flip_their_handedness_where_the_texture_is_mirrored() {
        use glam::Vec2;
        let straight =
            ground_quad([Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(0.0, 1.0)]);
        for t in tangents(&straight) {
            assert!(t.truncate().abs_diff_eq(Vec3::X, 1e-6), "{t}");
            // normal × tangent = +y × +x = −z, the way v grows.
            assert_eq!(t.w, 1.0);
        }
        let mirrored =
            ground_quad([Vec2::new(1.0, 0.0), Vec2::new(0.0, 0.0), Vec2::new(0.0, 1.0), Vec2::new(1.0, 1.0)]);
        for t in tangents(&mirrored) {
            assert!(t.truncate().abs_diff_eq(-Vec3::X, 1e-6), "{t}");
            assert_eq!(t.w, -1.0);
        }
    }

    #[test]
    fn mikktspace_tangents_follow_u_of_the_chosen_set_and_flip_where_mirrored() {
        use glam::Vec2;
        let straight = [Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(0.0, 1.0)];
        let mirrored = straight.map(|uv| Vec2::new(1.0 - uv.x, uv.y));
        for (uvs, uvs1, set) in [(straight, mirrored, 0), (mirrored, straight, 1)] {
            let mut quad = ground_quad(uvs);
            quad.uvs1 = uvs1.to_vec();
            let out = mikktspace_tangents(&quad, set);
            assert_eq!(out.triangle_count(), 2);
            assert_eq!(out.positions.len(), 4, "one tangent per corner here: nothing is split");
            // v grows towards −z, so up the image is +z: normal × tangent × w = +y × +x × −1.
            for t in &out.tangents {
                assert!(t.abs_diff_eq(Vec4::new(1.0, 0.0, 0.0, -1.0), 1e-5), "set {set}: {t}");
            }
            // The other set runs the other way: −x, and the bitangent's handedness turns round.
            for t in &mikktspace_tangents(&quad, 1 - set).tangents {
                assert!(t.abs_diff_eq(Vec4::new(-1.0, 0.0, 0.0, 1.0), 1e-5), "{t}");
            }
            assert_eq!(out.uvs1, quad.uvs1, "the second set travels with its vertices");
        }
    }

    #[test]
    fn mikktspace_tangents_are_unit_and_across_the_normal_even_at_seams_and_degenerate_input() {
        // A smoothed cylinder: its uv seam and caps meet at shared positions.
        let cube = smooth_normals(&crate::mesh::cylinder(16), DEFAULT_CREASE_DEGREES);
        let out = mikktspace_tangents(&cube, 0);
        assert_eq!(out.triangle_count(), cube.triangle_count());
        assert!(out.positions.len() >= cube.positions.len());
        for (t, n) in out.tangents.iter().zip(&out.normals) {
            assert!(t.is_finite() && t.w.abs() == 1.0, "{t}");
            assert!((t.truncate().length() - 1.0).abs() < 1e-4, "{t}");
            assert!(t.truncate().dot(n.normalize_or_zero()).abs() < 1e-3, "{t} against {n}");
        }
        // Triangles keep their corners' positions, in order.
        for (a, b) in cube.indices.iter().zip(&out.indices) {
            assert_eq!(cube.positions[*a as usize], out.positions[*b as usize]);
        }
        let degenerate = ground_quad([glam::Vec2::ZERO; 4]);
        for t in mikktspace_tangents(&degenerate, 0).tangents {
            assert!(t.is_finite() && t.w.abs() == 1.0 && (t.truncate().length() - 1.0).abs() < 1e-5, "{t}");
        }
    }

    #[test]
    fn tangents_are_unit_orthogonal_and_finite_even_without_uv_area() {
        let flat_uvs = ground_quad([glam::Vec2::ZERO; 4]);
        let huge = Mesh {
            positions: flat_uvs.positions.iter().map(|p| *p * 1e30).collect(),
            ..ground_quad([
                glam::Vec2::new(0.0, 0.0),
                glam::Vec2::new(1e-30, 0.0),
                glam::Vec2::new(1e-30, 1e-30),
                glam::Vec2::new(0.0, 1e-30),
            ])
        };
        let world = crate::world::static_drawables(&crate::format::default_race());
        let smoothed = world.iter().map(|d| smooth_normals(&d.mesh, DEFAULT_CREASE_DEGREES));
        for mesh in [flat_uvs.clone(), huge].into_iter().chain(smoothed) {
            let tangents = tangents(&mesh);
            assert_eq!(tangents.len(), mesh.positions.len());
            for (t, n) in tangents.iter().zip(&mesh.normals) {
                assert!(t.is_finite() && t.w.abs() == 1.0, "{t}");
                assert!((t.truncate().length() - 1.0).abs() < 1e-5, "{t}");
                if let Some(n) = n.try_normalize() {
                    assert!(t.truncate().dot(n).abs() < 1e-5, "{t} against {n}");
                }
            }
        }
    }

    #[test]
    fn faces_carry_their_own_normal_and_centroid() {
        let mesh = Mesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z, Vec3::ONE],
            // A counter-clockwise face seen from +z, a degenerate one, and one with a bad index.
            indices: vec![0, 1, 2, 0, 0, 1, 0, 1, 9],
            ..Default::default()
        };
        let faces = faceted(&mesh);
        assert_eq!(faces.positions, vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::ZERO, Vec3::ZERO, Vec3::X]);
        assert_eq!(faces.normals[..3], [Vec3::Z; 3]);
        assert_eq!(faces.normals[3..], [Vec3::ZERO; 3], "a face without area has no normal");
        assert_eq!(faces.centroids[..3], [Vec3::new(1.0 / 3.0, 1.0 / 3.0, 0.0); 3]);
    }
    use crate::mesh::{cone, cube, cylinder};
    use glam::Vec2;

    const EPS: f32 = 1e-5;

    fn geometric_normal(mesh: &Mesh, triangle: &[u32]) -> Vec3 {
        let [a, b, c] = [0, 1, 2].map(|k| mesh.positions[triangle[k] as usize]);
        (b - a).cross(c - a)
    }

    /// A copy in which every triangle has its own three vertices, as a mesh with flat normals
    /// arrives.
    fn unwelded(mesh: &Mesh) -> Mesh {
        let mut flat = Mesh::default();
        for &i in &mesh.indices {
            let i = i as usize;
            let index = flat.push_vertex(mesh.positions[i], Vec3::ZERO, mesh.uvs[i]);
            flat.indices.push(index);
        }
        flat
    }

    /// A cube of side 2 with one vertex per corner and all uvs equal. Every face is split along
    /// the diagonal that joins its two corners of even parity, so four corners touch two
    /// triangles of each of their faces and the other four touch one: every corner gets the same
    /// area from each of its faces, and the fully smoothed normals lie on the diagonals.
    fn welded_cube() -> Mesh {
        let corner = |i: usize| Vec3::new([-1.0, 1.0][i & 1], [-1.0, 1.0][(i >> 1) & 1], [-1.0, 1.0][i >> 2]);
        let even = |i: usize| i.count_ones().is_multiple_of(2);
        let mut mesh = Mesh::default();
        for i in 0..8 {
            mesh.push_vertex(corner(i), Vec3::ZERO, Vec2::ZERO);
        }
        // Each face as four corner ids, counter-clockwise seen from outside.
        let faces = [[0, 4, 6, 2], [1, 3, 7, 5], [0, 1, 5, 4], [2, 6, 7, 3], [0, 2, 3, 1], [4, 5, 7, 6]];
        for face in faces {
            // Start the quad at an even corner so that its diagonal 0–2 joins the even pair.
            let start = if even(face[0]) { 0 } else { 1 };
            let q = [0, 1, 2, 3].map(|k| face[(start + k) % 4] as u32);
            mesh.push_triangle(q[0], q[1], q[2]);
            mesh.push_triangle(q[0], q[2], q[3]);
        }
        mesh
    }

    fn assert_same_triangles(input: &Mesh, output: &Mesh) {
        assert_eq!(output.indices.len(), input.indices.len());
        assert_eq!(output.normals.len(), output.positions.len());
        assert_eq!(output.uvs.len(), output.positions.len());
        for (&i, &o) in input.indices.iter().zip(&output.indices) {
            assert_eq!(output.positions[o as usize], input.positions[i as usize]);
            assert_eq!(output.uvs[o as usize], input.uvs[i as usize]);
        }
    }

    /// For a convex shape, every corner's normal lies on the outer side of its triangle.
    fn assert_normals_agree_with_winding(mesh: &Mesh) {
        for triangle in mesh.indices.chunks_exact(3) {
            let geometric = geometric_normal(mesh, triangle);
            for &i in triangle {
                assert!(geometric.dot(mesh.normals[i as usize]) > 0.0, "corner {i} faces against its triangle");
            }
        }
    }

    fn is_axis_aligned_unit(n: Vec3) -> bool {
        let a = n.abs();
        (a.max_element() - 1.0).abs() < EPS && a.min_element() < EPS && (a.element_sum() - 1.0).abs() < EPS
    }

    #[test]
    fn cube_corners_stay_sharp() {
        for input in [cube(), welded_cube()] {
            let output = smooth_normals(&input, DEFAULT_CREASE_DEGREES);
            assert_eq!(output.positions.len(), 24);
            assert!(output.normals.iter().all(|&n| is_axis_aligned_unit(n)), "{:?}", output.normals);
            assert_same_triangles(&input, &output);
            assert_normals_agree_with_winding(&output);
        }
    }

    #[test]
    fn cube_without_creases_is_smooth_along_the_diagonals() {
        for input in [welded_cube(), unwelded(&welded_cube())] {
            let output = smooth_normals(&input, 180.0);
            assert_eq!(output.positions.len(), 8);
            for (&p, &n) in output.positions.iter().zip(&output.normals) {
                assert!((n - p / 3f32.sqrt()).length() < EPS, "normal {n} at {p}");
            }
            assert_same_triangles(&input, &output);
        }
    }

    #[test]
    fn cylinder_side_is_smooth_and_caps_stay_flat() {
        let input = cylinder(16);
        let output = smooth_normals(&input, DEFAULT_CREASE_DEGREES);
        // No vertex is added or merged: the side's seam keeps its two uvs, the caps their own
        // rims.
        assert_eq!(output.positions.len(), input.positions.len());
        assert_same_triangles(&input, &output);
        assert_normals_agree_with_winding(&output);
        let side_triangles = 2 * 16;
        let half_step = (11.25f32).to_radians();
        for (t, triangle) in output.indices.chunks_exact(3).enumerate() {
            let face = geometric_normal(&output, triangle).normalize();
            for &i in triangle {
                let (p, n) = (output.positions[i as usize], output.normals[i as usize]);
                assert!((n.length() - 1.0).abs() < EPS);
                if t < side_triangles {
                    let radial = Vec3::new(p.x, 0.0, p.z).normalize();
                    assert!(n.y.abs() < EPS, "side normal {n} is not horizontal");
                    // Flat shading would be half a step (11.25°) off radial. Each side vertex
                    // touches two triangles of one quad and one of its neighbour, so area
                    // weighting leans towards the first by atan(tan(11.25°) / 3) = 3.8°.
                    let lean = n.angle_between(radial);
                    assert!((lean - (half_step.tan() / 3.0).atan()).abs() < 1e-3, "lean {lean} at {p}");
                    assert!(n.angle_between(face) > lean);
                } else {
                    assert!((n - face).length() < EPS, "cap normal {n} is not the cap's {face}");
                    assert!((n.y.abs() - 1.0).abs() < EPS);
                }
            }
        }
    }

    #[test]
    fn uv_seams_keep_their_vertices_but_not_a_crease() {
        let output = smooth_normals(&cylinder(16), DEFAULT_CREASE_DEGREES);
        // The cylinder's side starts and ends at x = 1, z = 0 with u = 0 and u = 1.
        let seam: Vec<usize> = (0..output.positions.len())
            .filter(|&i| output.normals[i].y == 0.0 && (output.positions[i] - Vec3::X).length() < EPS)
            .collect();
        assert_eq!(seam.len(), 2);
        let [a, b] = [seam[0], seam[1]];
        assert_eq!(output.positions[a], output.positions[b]);
        assert_ne!(output.uvs[a], output.uvs[b]);
        assert_eq!(output.normals[a], output.normals[b]);
    }

    #[test]
    fn flat_input_is_welded_and_smoothed_like_the_indexed_mesh() {
        for input in [cylinder(16), cone(16), cube()] {
            let indexed = smooth_normals(&input, DEFAULT_CREASE_DEGREES);
            assert_eq!(smooth_normals(&unwelded(&input), DEFAULT_CREASE_DEGREES), indexed);
        }
    }

    #[test]
    fn cone_apex_corners_follow_their_own_side() {
        let input = cone(16);
        let output = smooth_normals(&input, DEFAULT_CREASE_DEGREES);
        assert_same_triangles(&input, &output);
        assert_normals_agree_with_winding(&output);
        for triangle in output.indices.chunks_exact(3).take(16) {
            // The middle corner is the apex; its group is symmetric about its own side.
            let face = geometric_normal(&output, triangle).normalize();
            let apex = output.normals[triangle[1] as usize];
            let horizontal = |v: Vec3| Vec3::new(v.x, 0.0, v.z).normalize();
            assert!(horizontal(apex).dot(horizontal(face)) > 1.0 - EPS, "apex {apex} against side {face}");
        }
    }

    #[test]
    fn bigger_triangles_weigh_more() {
        // A big triangle in the ground plane and a tiny one tilted 30° up, sharing vertex 0.
        let tilt = 30f32.to_radians();
        let mut mesh = Mesh::default();
        let shared = mesh.push_vertex(Vec3::ZERO, Vec3::ZERO, Vec2::ZERO);
        let big =
            [Vec3::new(0.0, 0.0, 4.0), Vec3::new(4.0, 0.0, 0.0)].map(|p| mesh.push_vertex(p, Vec3::ZERO, Vec2::ZERO));
        let small = [Vec3::new(0.1, 0.0, 0.0), Vec3::new(0.0, 0.1 * tilt.sin(), -0.1 * tilt.cos())]
            .map(|p| mesh.push_vertex(p, Vec3::ZERO, Vec2::ZERO));
        mesh.push_triangle(shared, big[0], big[1]);
        mesh.push_triangle(shared, small[0], small[1]);
        let [big_face, small_face] = [0, 1].map(|t| geometric_normal(&mesh, &mesh.indices[3 * t..3 * t + 3]));
        assert!(big_face.normalize().angle_between(small_face.normalize()) < DEFAULT_CREASE_DEGREES.to_radians());

        let output = smooth_normals(&mesh, DEFAULT_CREASE_DEGREES);
        let normal = output.normals[output.indices[0] as usize];
        assert_eq!(output.indices[3], output.indices[0], "the shared vertex is smoothed, not split");
        assert!((normal - (big_face + small_face).normalize()).length() < EPS);
        let plain_average = (big_face.normalize() + small_face.normalize()).normalize(); // eq. 6.26
        assert!(normal.angle_between(Vec3::Y) < 0.1 * plain_average.angle_between(Vec3::Y));
    }

    #[test]
    fn smoothing_groups_are_per_face_not_chained() {
        // Three triangles hinged on the edge from the origin to +z like pages of a book, each
        // 30° from the next: the middle one takes both others, the outer two (60° apart) only
        // the middle one.
        let mut mesh = Mesh::default();
        let spine = [Vec3::ZERO, Vec3::Z].map(|p| mesh.push_vertex(p, Vec3::ZERO, Vec2::ZERO));
        for degrees in [-30.0f32, 0.0, 30.0] {
            let (sin, cos) = degrees.to_radians().sin_cos();
            let page = mesh.push_vertex(Vec3::new(cos, sin, 0.0), Vec3::ZERO, Vec2::ZERO);
            mesh.push_triangle(spine[0], page, spine[1]);
        }
        let output = smooth_normals(&mesh, DEFAULT_CREASE_DEGREES);
        let faces: Vec<Vec3> = mesh.indices.chunks_exact(3).map(|t| geometric_normal(&mesh, t)).collect();
        let expected = [faces[0] + faces[1], faces[0] + faces[1] + faces[2], faces[1] + faces[2]];
        for (triangle, expected) in output.indices.chunks_exact(3).zip(expected) {
            for corner in [0, 2] {
                let normal = output.normals[triangle[corner] as usize];
                assert!((normal - expected.normalize()).length() < EPS, "{normal} is not {expected}");
            }
        }
        // Three different normals on each spine vertex: three copies of each.
        assert_eq!(output.positions.len(), 3 * 2 + 3);
    }

    #[test]
    fn degenerate_triangles_add_nothing_and_stay_finite() {
        let mut mesh = Mesh::default();
        let p = [Vec3::ZERO, Vec3::X, Vec3::Z, Vec3::new(2.0, 0.0, 0.0), Vec3::new(5.0, 5.0, 5.0)];
        for position in p {
            mesh.push_vertex(position, Vec3::ZERO, Vec2::ZERO);
        }
        let nan = mesh.push_vertex(Vec3::NAN, Vec3::ZERO, Vec2::ZERO);
        let infinite = mesh.push_vertex(Vec3::INFINITY, Vec3::ZERO, Vec2::ZERO);
        mesh.push_triangle(0, 2, 1); // faces +y
        mesh.push_triangle(0, 1, 3); // collinear with the first's edge
        mesh.push_triangle(0, 0, 2); // repeated index
        mesh.push_triangle(4, 4, 4); // a lone point
        mesh.push_triangle(0, nan, 1);
        mesh.push_triangle(2, infinite, 0);
        let output = smooth_normals(&mesh, DEFAULT_CREASE_DEGREES);
        assert_eq!(output.triangle_count(), mesh.triangle_count());
        assert!(output.normals.iter().all(|n| n.is_finite()));
        let normal_at = |t: usize, k: usize| output.normals[output.indices[3 * t + k] as usize];
        for t in 0..6 {
            for k in 0..3 {
                let original = mesh.indices[3 * t + k] as usize;
                let expected = if original <= 2 { Vec3::Y } else { Vec3::ZERO };
                assert_eq!(normal_at(t, k), expected, "triangle {t} corner {k}");
            }
        }
    }

    #[test]
    fn the_two_zeros_weld() {
        let mut mesh = Mesh::default();
        for p in [Vec3::ZERO, Vec3::X, Vec3::NEG_Z, Vec3::new(-0.0, 0.0, -0.0), Vec3::NEG_X, Vec3::Z] {
            mesh.push_vertex(p, Vec3::ZERO, Vec2::new(-0.0, 0.0));
        }
        mesh.push_triangle(0, 1, 2);
        mesh.push_triangle(3, 4, 5);
        let output = smooth_normals(&mesh, DEFAULT_CREASE_DEGREES);
        assert_eq!(output.indices[0], output.indices[3]);
        assert_eq!(output.positions.len(), 5);
    }

    #[test]
    fn out_of_range_triangles_are_dropped() {
        let mut mesh = cube();
        mesh.push_triangle(0, 1, 999);
        let output = smooth_normals(&mesh, DEFAULT_CREASE_DEGREES);
        assert_eq!(output, smooth_normals(&cube(), DEFAULT_CREASE_DEGREES));
    }

    #[test]
    fn empty_mesh_stays_empty() {
        assert_eq!(smooth_normals(&Mesh::default(), DEFAULT_CREASE_DEGREES), Mesh::default());
    }

    #[test]
    fn default_crease_splits_boxes_and_smooths_round_parts() {
        let crease = DEFAULT_CREASE_DEGREES;
        assert!(crease < 45.0, "a building's 45° chamfer must stay sharp");
        for sides in [16.0, 20.0] {
            assert!(360.0 / sides < crease, "a {sides}-gon must be smooth");
        }
    }

    #[test]
    fn non_uniform_scale_needs_the_normal_matrix() {
        // Book Fig. 6.13: a plane tilted 45° in the xy plane, stretched by S(1, 4, 1).
        let tangent = Vec3::new(1.0, 1.0, 0.0).normalize();
        let normal = Vec3::new(1.0, -1.0, 0.0).normalize();
        let scale = Mat4::from_scale(Vec3::new(1.0, 4.0, 1.0));
        let moved_tangent = scale.transform_vector3(tangent).normalize();
        let by_upper_3x3 = Mat3::from_mat4(scale) * normal;
        let by_normal_matrix = normal_matrix(scale) * normal;
        assert!(by_upper_3x3.normalize().dot(moved_tangent).abs() > 0.5);
        assert!(by_normal_matrix.normalize().dot(moved_tangent).abs() < EPS);
    }

    #[test]
    fn normal_matrix_is_a_positive_multiple_of_the_inverse_transpose() {
        let mut state = 0x2545_f491_u32;
        let mut random = move || {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (state >> 8) as f32 / (1u32 << 24) as f32 * 4.0 - 2.0
        };
        let mut tested = 0;
        while tested < 50 {
            let m = Mat4::from_cols_array(&std::array::from_fn(|_| random()));
            let det = Mat3::from_mat4(m).determinant();
            if det.abs() < 0.1 {
                continue;
            }
            let expected = (Mat3::from_mat4(m).inverse().transpose() * det.abs()).to_cols_array();
            let largest = expected.iter().fold(0.0f32, |a, b| a.max(b.abs()));
            for (got, expected) in normal_matrix(m).to_cols_array().into_iter().zip(expected) {
                assert!((got - expected).abs() < 1e-4 * largest, "{got} against {expected} for {m}");
            }
            tested += 1;
        }
    }

    #[test]
    fn normal_matrix_is_finite_for_a_singular_transform() {
        let flatten = Mat4::from_scale(Vec3::new(2.0, 0.0, 1.0));
        let matrix = normal_matrix(flatten);
        assert!(matrix.is_finite());
        // The flattened shape is a sheet in the xz plane: its normal is ±y.
        assert!((matrix * Vec3::Y).normalize().dot(Vec3::Y) > 1.0 - EPS);
        let mesh = cube().transformed(flatten);
        assert!(mesh.normals.iter().all(|n| n.is_finite()));
    }

    #[test]
    fn mirrored_meshes_keep_normals_outward() {
        let mirror = Mat4::from_translation(Vec3::new(3.0, 0.0, 0.0)) * Mat4::from_scale(Vec3::new(-1.0, 2.0, 1.0));
        let centre = mirror.transform_point3(Vec3::ZERO);
        assert!(normal_matrix(mirror).determinant() < 0.0);
        let mirrored = cube().transformed(mirror);
        for (&p, &n) in mirrored.positions.iter().zip(&mirrored.normals) {
            assert!((n.length() - 1.0).abs() < EPS);
            assert!(n.dot(p - centre) > 0.0, "normal {n} at {p} points inward");
        }
        // `transformed` swaps the winding, so the triangles still agree with the normals.
        assert_normals_agree_with_winding(&mirrored);
        assert_normals_agree_with_winding(&smooth_normals(&mirrored, DEFAULT_CREASE_DEGREES));
    }
}
