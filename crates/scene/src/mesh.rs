//! Indexed triangle meshes (book §3.2) and the primitives of book §3.9, with consistent
//! counter-clockwise winding seen from outside.

use glam::{Mat4, Vec2, Vec3, Vec4};

/// An indexed triangle mesh. Triangles are counter-clockwise seen from their front (outer) side.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub uvs: Vec<Vec2>,
    pub indices: Vec<u32>,
    /// A model's second texture coordinates (glTF `TEXCOORD_1`); empty when it has none, as every
    /// mesh the world builds.
    pub uvs1: Vec<Vec2>,
    /// A model's tangents, xyz along +u of the normal map's uvs and w the bitangent's handedness
    /// (glTF `TANGENT`, or MikkTSpace's); empty when absent.
    pub tangents: Vec<Vec4>,
}

impl Mesh {
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// The box around the finite positions, or `None` when there are none.
    pub fn bounds(&self) -> Option<crate::race::Aabb> {
        let mut finite = self.positions.iter().copied().filter(|p| p.is_finite());
        let first = finite.next()?;
        let (min, max) = finite.fold((first, first), |(min, max), p| (min.min(p), max.max(p)));
        Some(crate::race::Aabb { min, max })
    }

    /// Appends `other`, re-basing its indices.
    pub fn append(&mut self, other: &Mesh) {
        let base = self.positions.len() as u32;
        self.positions.extend_from_slice(&other.positions);
        self.normals.extend_from_slice(&other.normals);
        self.uvs.extend_from_slice(&other.uvs);
        // An attribute one side lacks is zero there, so that the streams stay per vertex.
        let (count, other_count) = (base as usize, other.positions.len());
        append_or_zero(&mut self.uvs1, &other.uvs1, count, other_count);
        append_or_zero(&mut self.tangents, &other.tangents, count, other_count);
        self.indices.extend(other.indices.iter().map(|i| i + base));
    }

    /// A copy with positions moved by `m` and normals by its inverse transpose (book §6.6).
    pub fn transformed(&self, m: Mat4) -> Mesh {
        let normal_matrix = crate::normals::normal_matrix(m);
        let flips = m.determinant() < 0.0;
        let mut indices = self.indices.clone();
        if flips {
            for t in indices.chunks_exact_mut(3) {
                t.swap(1, 2);
            }
        }
        Mesh {
            positions: self.positions.iter().map(|&p| m.transform_point3(p)).collect(),
            normals: self.normals.iter().map(|&n| (normal_matrix * n).normalize_or_zero()).collect(),
            uvs: self.uvs.clone(),
            indices,
            uvs1: self.uvs1.clone(),
            // Tangents are directions along the surface: the matrix itself moves them, and a
            // mirror turns the bitangent's handedness around.
            tangents: self
                .tangents
                .iter()
                .map(|t| {
                    let along = m.transform_vector3(t.truncate()).normalize_or_zero();
                    along.extend(if flips { -t.w } else { t.w })
                })
                .collect(),
        }
    }

    /// The edges of every triangle as a line list (book §2.5.3), each edge once. The book keeps
    /// an edge shared by two triangles twice; both copies cover the same pixels, so we draw one.
    /// Edges are matched by position, so that vertices split for flat normals still pair up.
    pub fn edge_indices(&self) -> Vec<u32> {
        let key = |i: u32| self.positions[i as usize].to_array().map(f32::to_bits);
        let mut seen = std::collections::HashSet::new();
        let mut edges = Vec::with_capacity(self.indices.len() * 2);
        for t in self.indices.chunks_exact(3) {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                let (ka, kb) = (key(a), key(b));
                if seen.insert(if ka <= kb { (ka, kb) } else { (kb, ka) }) {
                    edges.extend_from_slice(&[a, b]);
                }
            }
        }
        edges
    }
}

impl Mesh {
    /// Adds one vertex and returns its index.
    pub fn push_vertex(&mut self, position: Vec3, normal: Vec3, uv: Vec2) -> u32 {
        let index = self.positions.len() as u32;
        self.positions.push(position);
        self.normals.push(normal);
        self.uvs.push(uv);
        index
    }

    pub fn push_triangle(&mut self, a: u32, b: u32, c: u32) {
        self.indices.extend_from_slice(&[a, b, c]);
    }

    /// Adds the planar quad `a, b, c, d` (counter-clockwise seen from its front) as two triangles
    /// with the flat `normal` and the UVs of a unit square.
    pub fn push_quad(&mut self, corners: [Vec3; 4], normal: Vec3) {
        let uvs = [Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(0.0, 1.0)];
        self.push_quad_with_uvs(corners, normal, uvs);
    }

    /// As [`Mesh::push_quad`] with chosen UVs.
    pub fn push_quad_with_uvs(&mut self, corners: [Vec3; 4], normal: Vec3, uvs: [Vec2; 4]) {
        let first = self.positions.len() as u32;
        for (corner, uv) in corners.into_iter().zip(uvs) {
            self.push_vertex(corner, normal, uv);
        }
        self.push_triangle(first, first + 1, first + 2);
        self.push_triangle(first, first + 2, first + 3);
    }

    /// Adds a triangle with its own three vertices, all with the triangle's flat normal.
    pub fn push_flat_triangle(&mut self, corners: [Vec3; 3], uvs: [Vec2; 3]) {
        let normal = (corners[1] - corners[0]).cross(corners[2] - corners[0]).normalize_or_zero();
        let first = self.positions.len() as u32;
        for (corner, uv) in corners.into_iter().zip(uvs) {
            self.push_vertex(corner, normal, uv);
        }
        self.push_triangle(first, first + 1, first + 2);
    }
}

/// `theirs` after `mine` (`count` and `other_count` vertices), with zeros for the side that lacks
/// the attribute; both empty stay empty.
fn append_or_zero<T: Copy + Default>(mine: &mut Vec<T>, theirs: &[T], count: usize, other_count: usize) {
    if mine.is_empty() && theirs.is_empty() {
        return;
    }
    mine.resize(count, T::default());
    mine.extend_from_slice(theirs);
    mine.resize(count + other_count, T::default());
}

/// The point at `step` of `resolution` around the unit circle in the XZ plane. The last step
/// reuses the first angle exactly, so a seam's duplicated vertices have identical positions.
fn ring_direction(step: usize, resolution: usize) -> Vec3 {
    let angle = (step % resolution) as f32 * std::f32::consts::TAU / resolution as f32;
    Vec3::new(angle.cos(), 0.0, angle.sin())
}

/// The cube of book §3.9: side 2, centred at the origin. Each face has its own four vertices so
/// that its normal is flat; 12 triangles.
pub fn cube() -> Mesh {
    let mut mesh = Mesh::default();
    for normal in [Vec3::X, Vec3::NEG_X, Vec3::Y, Vec3::NEG_Y, Vec3::Z, Vec3::NEG_Z] {
        // Two axes spanning the face with `u × v = normal`, so the quad is counter-clockwise
        // seen from outside.
        let u = normal.any_orthonormal_vector();
        let v = normal.cross(u);
        let corners = [normal - u - v, normal + u - v, normal + u + v, normal - u + v];
        mesh.push_quad(corners, normal);
    }
    mesh
}

/// The cone of book §3.9 (radius 1, height 2, base on y = 0, apex at (0, 2, 0)) with outward
/// winding, which the book's listing lacks (spec finding 2): `2 * resolution` triangles, with
/// resolution at least 3. Side normals are smooth around the cone; each side triangle has its own
/// apex vertex whose normal is the mid-angle one, and the base has its own rim vertices with the
/// flat −y normal.
pub fn cone(resolution: usize) -> Mesh {
    let n = resolution.max(3);
    let apex = Vec3::new(0.0, 2.0, 0.0);
    // The side is r = 1 − y/2, so the outward normal is proportional to (2 cos, 1, 2 sin).
    let side_normal = |direction: Vec3| Vec3::new(2.0 * direction.x, 1.0, 2.0 * direction.z).normalize();
    let mut mesh = Mesh::default();

    let side_rim_first = mesh.positions.len() as u32;
    for step in 0..=n {
        let direction = ring_direction(step, n);
        mesh.push_vertex(direction, side_normal(direction), Vec2::new(step as f32 / n as f32, 0.0));
    }
    for step in 0..n {
        let half_step = (step as f32 + 0.5) * std::f32::consts::TAU / n as f32;
        let mid_direction = Vec3::new(half_step.cos(), 0.0, half_step.sin());
        let apex_vertex =
            mesh.push_vertex(apex, side_normal(mid_direction), Vec2::new((step as f32 + 0.5) / n as f32, 1.0));
        let rim = side_rim_first + step as u32;
        mesh.push_triangle(rim, apex_vertex, rim + 1);
    }

    push_disc(&mut mesh, 0.0, false, n);
    mesh
}

/// The cylinder of book §3.9 (radius 1, height 2, base on y = 0) with outward winding (spec
/// finding 2): `4 * resolution` triangles, with resolution at least 3. Side normals are smooth;
/// the caps have their own vertices with flat normals.
pub fn cylinder(resolution: usize) -> Mesh {
    let n = resolution.max(3);
    let mut mesh = Mesh::default();

    let side_first = mesh.positions.len() as u32;
    for step in 0..=n {
        let direction = ring_direction(step, n);
        let u = step as f32 / n as f32;
        mesh.push_vertex(direction, direction, Vec2::new(u, 0.0));
        mesh.push_vertex(direction + Vec3::new(0.0, 2.0, 0.0), direction, Vec2::new(u, 1.0));
    }
    for step in 0..n as u32 {
        let bottom = side_first + 2 * step;
        let top = bottom + 1;
        let (next_bottom, next_top) = (bottom + 2, top + 2);
        mesh.push_triangle(bottom, top, next_bottom);
        mesh.push_triangle(next_bottom, top, next_top);
    }

    push_disc(&mut mesh, 0.0, false, n);
    push_disc(&mut mesh, 2.0, true, n);
    mesh
}

/// A unit disc at height `y` as a fan of `n` triangles, facing +y when `facing_up`, else −y.
fn push_disc(mesh: &mut Mesh, y: f32, facing_up: bool, n: usize) {
    let normal = if facing_up { Vec3::Y } else { Vec3::NEG_Y };
    let lift = Vec3::new(0.0, y, 0.0);
    let planar_uv = |p: Vec3| Vec2::new(0.5 + 0.5 * p.x, 0.5 + 0.5 * p.z);
    let centre = mesh.push_vertex(lift, normal, Vec2::splat(0.5));
    let rim_first = mesh.positions.len() as u32;
    for step in 0..n {
        let direction = ring_direction(step, n);
        mesh.push_vertex(direction + lift, normal, planar_uv(direction));
    }
    for step in 0..n as u32 {
        let rim = rim_first + step;
        let next_rim = rim_first + (step + 1) % n as u32;
        // Going round with the angle runs clockwise seen from +y (x towards z).
        if facing_up {
            mesh.push_triangle(centre, next_rim, rim);
        } else {
            mesh.push_triangle(centre, rim, next_rim);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A model's tangents move with the mesh and a mirror turns their handedness round; meshes
    /// appended to one with a second uv set or tangents get zeros for what they lack.
    #[test]
    fn tangents_and_second_uvs_follow_transforms_and_appends() {
        let mut model = Mesh::default();
        model.push_quad([Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y], Vec3::Z);
        model.tangents = vec![Vec4::new(1.0, 0.0, 0.0, 1.0); 4];
        model.uvs1 = vec![Vec2::ONE; 4];
        let mirrored = model.transformed(Mat4::from_scale(Vec3::new(-2.0, 1.0, 1.0)));
        for t in &mirrored.tangents {
            assert_eq!(*t, Vec4::new(-1.0, 0.0, 0.0, -1.0));
        }
        assert_eq!(mirrored.uvs1, model.uvs1);

        let mut plain = cube();
        plain.append(&model);
        let count = plain.positions.len();
        assert_eq!((plain.tangents.len(), plain.uvs1.len()), (count, count));
        assert!(plain.tangents[..count - 4].iter().all(|t| *t == Vec4::ZERO));
        assert_eq!(&plain.tangents[count - 4..], &model.tangents[..]);
        let mut world = cube();
        world.append(&cube());
        assert!(world.tangents.is_empty() && world.uvs1.is_empty(), "absent on both sides stays absent");
    }

    #[test]
    fn ring_seam_repeats_the_first_point_exactly() {
        for resolution in [3, 7, 16] {
            assert_eq!(ring_direction(resolution, resolution), ring_direction(0, resolution));
        }
    }

    #[test]
    fn shared_edges_are_drawn_once() {
        // A cube has 12 sides and one diagonal per face: 18 edges, where the book's list has 36.
        let cube = cube();
        let edges = cube.edge_indices();
        assert_eq!(edges.len(), 2 * 18);
        // Every triangle side is still among them.
        let key = |i: u32| cube.positions[i as usize].to_array().map(f32::to_bits);
        let listed: std::collections::HashSet<_> = edges
            .chunks_exact(2)
            .map(|e| if key(e[0]) <= key(e[1]) { (key(e[0]), key(e[1])) } else { (key(e[1]), key(e[0])) })
            .collect();
        for t in cube.indices.chunks_exact(3) {
            for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
                let k = if key(a) <= key(b) { (key(a), key(b)) } else { (key(b), key(a)) };
                assert!(listed.contains(&k));
            }
        }
    }
}
