//! One store for every mesh the renderer can draw: the world as the chapters 2–5 look draws it,
//! the same world cut into lighting cells, and the car. A draw names its mesh by handle, so any
//! pass can draw any mesh. Each mesh keeps its CPU data; the vertex data a pipeline reads
//! (positions, the edge list, smoothed normals) is uploaded the first time a draw needs it.

use nvmc_scene::material::Material;
use nvmc_scene::mesh::Mesh;
use nvmc_scene::world::Drawable;
use wgpu::util::DeviceExt;

use crate::plan::{MeshHandle, MeshSummary, Placement, VertexInput};

/// A vertex buffer per attribute and the index buffer of one kind of draw.
struct Geometry {
    streams: Vec<wgpu::Buffer>,
    indices: wgpu::Buffer,
    index_count: u32,
}

struct StoredMesh {
    summary: MeshSummary,
    material: Material,
    /// The chapters 2–5 look's colour (display values).
    fill_color: [f32; 4],
    mesh: Mesh,
    positions: Option<Geometry>,
    edges: Option<Geometry>,
    /// With normals smoothed at this crease angle (book §6.6).
    shaded: Option<(f32, Geometry)>,
    faceted: Option<Geometry>,
}

#[derive(Default)]
pub struct MeshStore {
    meshes: Vec<StoredMesh>,
}

fn buffer(device: &wgpu::Device, label: &str, contents: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
}

fn positions_of(mesh: &Mesh) -> Vec<[f32; 3]> {
    mesh.positions.iter().map(|p| p.to_array()).collect()
}

impl MeshStore {
    /// Keeps `drawable` (in world or car space) and returns how the planner sees it.
    pub fn add(&mut self, drawable: &Drawable, placement: Placement) -> MeshSummary {
        let summary = MeshSummary {
            handle: MeshHandle(self.meshes.len() as u32),
            part: drawable.part,
            placement,
            triangles: drawable.mesh.triangle_count() as u32,
            bounds: drawable.mesh.bounds(),
            model: drawable.material.model,
        };
        self.meshes.push(StoredMesh {
            summary,
            material: drawable.material,
            fill_color: drawable.color,
            mesh: drawable.mesh.clone(),
            positions: None,
            edges: None,
            shaded: None,
            faceted: None,
        });
        summary
    }

    fn get(&self, handle: MeshHandle) -> &StoredMesh {
        &self.meshes[handle.0 as usize]
    }

    pub fn summary(&self, handle: MeshHandle) -> MeshSummary {
        self.get(handle).summary
    }

    pub fn material(&self, handle: MeshHandle) -> &Material {
        &self.get(handle).material
    }

    pub fn fill_color(&self, handle: MeshHandle) -> [f32; 4] {
        self.get(handle).fill_color
    }

    /// Replaces a mesh's material (and the reflection model the planner sees).
    pub fn set_material(&mut self, handle: MeshHandle, material: Material) {
        let stored = &mut self.meshes[handle.0 as usize];
        stored.material = material;
        stored.summary.model = material.model;
    }

    /// Uploads what a draw of `handle` with `input` reads, if it is not there yet; shaded
    /// vertices are made again when the crease angle changes.
    pub fn prepare(&mut self, device: &wgpu::Device, handle: MeshHandle, input: VertexInput, crease_degrees: f32) {
        let stored = &mut self.meshes[handle.0 as usize];
        let mesh = &stored.mesh;
        match input {
            VertexInput::Positions => {
                stored.positions.get_or_insert_with(|| Geometry {
                    streams: vec![buffer(
                        device,
                        "positions",
                        bytemuck::cast_slice(&positions_of(mesh)),
                        wgpu::BufferUsages::VERTEX,
                    )],
                    indices: buffer(
                        device,
                        "triangles",
                        bytemuck::cast_slice(&mesh.indices),
                        wgpu::BufferUsages::INDEX,
                    ),
                    index_count: mesh.indices.len() as u32,
                });
            }
            VertexInput::Edges => {
                stored.edges.get_or_insert_with(|| {
                    let edges = mesh.edge_indices();
                    Geometry {
                        streams: vec![buffer(
                            device,
                            "positions",
                            bytemuck::cast_slice(&positions_of(mesh)),
                            wgpu::BufferUsages::VERTEX,
                        )],
                        indices: buffer(device, "edges", bytemuck::cast_slice(&edges), wgpu::BufferUsages::INDEX),
                        index_count: edges.len() as u32,
                    }
                });
            }
            VertexInput::Faceted => {
                stored.faceted.get_or_insert_with(|| {
                    let faces = nvmc_scene::normals::faceted(mesh);
                    let stream = |label, values: &[glam::Vec3]| {
                        let values: Vec<[f32; 3]> = values.iter().map(|v| v.to_array()).collect();
                        buffer(device, label, bytemuck::cast_slice(&values), wgpu::BufferUsages::VERTEX)
                    };
                    let corners: Vec<u32> = (0..faces.positions.len() as u32).collect();
                    Geometry {
                        streams: vec![
                            stream("face corners", &faces.positions),
                            stream("face normals", &faces.normals),
                            stream("face centroids", &faces.centroids),
                        ],
                        indices: buffer(
                            device,
                            "face triangles",
                            bytemuck::cast_slice(&corners),
                            wgpu::BufferUsages::INDEX,
                        ),
                        index_count: corners.len() as u32,
                    }
                });
            }
            VertexInput::Shaded => {
                if stored.shaded.as_ref().is_none_or(|(crease, _)| *crease != crease_degrees) {
                    let smooth = nvmc_scene::normals::smooth_normals(mesh, crease_degrees);
                    let normals: Vec<[f32; 3]> = smooth.normals.iter().map(|n| n.to_array()).collect();
                    let geometry = Geometry {
                        streams: vec![
                            buffer(
                                device,
                                "shaded positions",
                                bytemuck::cast_slice(&positions_of(&smooth)),
                                wgpu::BufferUsages::VERTEX,
                            ),
                            buffer(
                                device,
                                "shaded normals",
                                bytemuck::cast_slice(&normals),
                                wgpu::BufferUsages::VERTEX,
                            ),
                        ],
                        indices: buffer(
                            device,
                            "shaded triangles",
                            bytemuck::cast_slice(&smooth.indices),
                            wgpu::BufferUsages::INDEX,
                        ),
                        index_count: smooth.indices.len() as u32,
                    };
                    stored.shaded = Some((crease_degrees, geometry));
                }
            }
        }
    }

    fn geometry(&self, handle: MeshHandle, input: VertexInput) -> Option<&Geometry> {
        let stored = self.get(handle);
        match input {
            VertexInput::Positions => stored.positions.as_ref(),
            VertexInput::Edges => stored.edges.as_ref(),
            VertexInput::Shaded => stored.shaded.as_ref().map(|(_, g)| g),
            VertexInput::Faceted => stored.faceted.as_ref(),
        }
    }

    /// Binds the mesh's vertex and index buffers for `input` and draws it once.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, handle: MeshHandle, input: VertexInput) {
        let geometry = self.geometry(handle, input).expect("prepared before the pass");
        for (slot, stream) in geometry.streams.iter().enumerate() {
            pass.set_vertex_buffer(slot as u32, stream.slice(..));
        }
        pass.set_index_buffer(geometry.indices.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..geometry.index_count, 0, 0..1);
    }

    /// How many meshes have the vertex data of `input` on the GPU.
    pub fn uploaded(&self, input: VertexInput) -> usize {
        (0..self.meshes.len() as u32).filter(|&i| self.geometry(MeshHandle(i), input).is_some()).count()
    }
}
