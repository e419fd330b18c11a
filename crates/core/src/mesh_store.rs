//! One store for every mesh the renderer can draw: the world as the chapters 2–5 look draws it,
//! the same world cut into lighting cells, and the car. A draw names its mesh by handle, so any
//! pass can draw any mesh. Each mesh keeps its CPU data; the vertex data a pipeline reads
//! (positions, the triangle or edge list, smoothed normals, uvs and tangents, faces) is uploaded
//! the first time a draw needs it, and once: fills and edges share one position buffer, shaded
//! and textured draws their positions, normals and indices.

use nvmc_scene::material::Material;
use nvmc_scene::mesh::Mesh;
use nvmc_scene::model::MaterialMaps;
use nvmc_scene::world::Drawable;
use wgpu::util::DeviceExt;

use crate::plan::{MapsSummary, MeshHandle, MeshSummary, Placement, SurfaceSummary, VertexInput};

/// A vertex buffer per attribute and the index buffer of one kind of draw.
#[derive(Clone)]
struct Geometry {
    streams: Vec<wgpu::Buffer>,
    indices: wgpu::Buffer,
    index_count: u32,
}

struct StoredMesh {
    summary: MeshSummary,
    material: Material,
    maps: Option<MaterialMaps>,
    /// The chapters 2–5 look's colour (display values).
    fill_color: [f32; 4],
    mesh: Mesh,
    /// The mesh's own positions, read by its triangle and edge lists.
    positions: Option<wgpu::Buffer>,
    triangles: Option<Geometry>,
    edges: Option<Geometry>,
    /// With normals smoothed at this crease angle (book §6.6).
    shaded: Option<(f32, Geometry)>,
    /// The shaded streams (shared when both are there) with uvs and tangents.
    textured: Option<(f32, Geometry)>,
    faceted: Option<Geometry>,
    /// The model's own vertices for its maps.
    model: Option<Geometry>,
    /// Its shadow volume's geometry, and whether the mesh was closed.
    volume: Option<(Geometry, bool)>,
}

#[derive(Default)]
pub struct MeshStore {
    meshes: Vec<StoredMesh>,
}

/// A vertex buffer of one attribute (`vec2`, `vec3` or `vec4<f32>`).
fn vertex_stream<T: bytemuck::Pod>(device: &wgpu::Device, label: &str, values: &[T]) -> wgpu::Buffer {
    let usage = wgpu::BufferUsages::VERTEX;
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: Some(label),
        contents: bytemuck::cast_slice(values),
        usage,
    })
}

/// Positions and smoothed normals, drawn with the smoothed mesh's index list.
fn shaded_geometry(device: &wgpu::Device, smooth: &Mesh) -> Geometry {
    let streams = vec![
        vertex_stream(device, "shaded positions", &smooth.positions),
        vertex_stream(device, "shaded normals", &smooth.normals),
    ];
    geometry(device, "shaded triangles", streams, &smooth.indices)
}

/// Vertex streams drawn with an index list.
fn geometry(device: &wgpu::Device, label: &str, streams: Vec<wgpu::Buffer>, indices: &[u32]) -> Geometry {
    let usage = wgpu::BufferUsages::INDEX;
    let contents = bytemuck::cast_slice(indices);
    Geometry {
        streams,
        indices: device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage }),
        index_count: indices.len() as u32,
    }
}

impl MeshStore {
    /// Keeps `drawable` (in world or car space) and returns how the planner sees it.
    pub fn add(&mut self, drawable: &Drawable, placement: Placement) -> MeshSummary {
        let summary = MeshSummary {
            handle: MeshHandle(self.meshes.len() as u32),
            part: drawable.part,
            name: drawable.name.as_deref().map(Into::into),
            placement,
            triangles: drawable.mesh.triangle_count() as u32,
            bounds: drawable.mesh.bounds(),
            model: drawable.material.model,
            // Whether a normal map is there is the renderer's to say, from its texture set.
            surface: drawable.surface.map(|surface| SurfaceSummary { surface, normal_map: false }),
            maps: drawable.maps.as_ref().map(|maps| MapsSummary { normal_map: maps.normal.is_some() }),
        };
        self.meshes.push(StoredMesh {
            summary: summary.clone(),
            material: drawable.material,
            maps: drawable.maps.clone(),
            fill_color: drawable.color,
            mesh: drawable.mesh.clone(),
            positions: None,
            triangles: None,
            edges: None,
            shaded: None,
            textured: None,
            faceted: None,
            model: None,
            volume: None,
        });
        summary
    }

    fn get(&self, handle: MeshHandle) -> &StoredMesh {
        &self.meshes[handle.0 as usize]
    }

    pub fn summary(&self, handle: MeshHandle) -> &MeshSummary {
        &self.get(handle).summary
    }

    pub fn material(&self, handle: MeshHandle) -> &Material {
        &self.get(handle).material
    }

    /// A model material's maps, which draws with `VertexInput::Model` read.
    pub fn maps(&self, handle: MeshHandle) -> Option<&MaterialMaps> {
        self.get(handle).maps.as_ref()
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
        let mut positions =
            || stored.positions.get_or_insert_with(|| vertex_stream(device, "positions", &mesh.positions)).clone();
        match input {
            VertexInput::Positions if stored.triangles.is_none() => {
                stored.triangles = Some(geometry(device, "triangles", vec![positions()], &mesh.indices));
            }
            VertexInput::Edges if stored.edges.is_none() => {
                stored.edges = Some(geometry(device, "edges", vec![positions()], &mesh.edge_indices()));
            }
            VertexInput::Faceted if stored.faceted.is_none() => {
                let faces = nvmc_scene::normals::faceted(mesh);
                let streams = vec![
                    vertex_stream(device, "face corners", &faces.positions),
                    vertex_stream(device, "face normals", &faces.normals),
                    vertex_stream(device, "face centroids", &faces.centroids),
                ];
                let corners: Vec<u32> = (0..faces.positions.len() as u32).collect();
                stored.faceted = Some(geometry(device, "face triangles", streams, &corners));
            }
            VertexInput::Shaded if stored.shaded.as_ref().is_none_or(|(crease, _)| *crease != crease_degrees) => {
                // A textured draw at this crease angle already holds the same vertices and indices.
                let shaded = match stored.textured.as_ref().filter(|(crease, _)| *crease == crease_degrees) {
                    Some((_, textured)) => Geometry { streams: textured.streams[..2].to_vec(), ..textured.clone() },
                    None => shaded_geometry(device, &nvmc_scene::normals::smooth_normals(mesh, crease_degrees)),
                };
                stored.shaded = Some((crease_degrees, shaded));
            }
            VertexInput::Textured if stored.textured.as_ref().is_none_or(|(crease, _)| *crease != crease_degrees) => {
                let smooth = nvmc_scene::normals::smooth_normals(mesh, crease_degrees);
                // The shaded vertices and indices when they are there for this crease angle.
                let mut textured = match stored.shaded.as_ref().filter(|(crease, _)| *crease == crease_degrees) {
                    Some((_, shaded)) => shaded.clone(),
                    None => shaded_geometry(device, &smooth),
                };
                textured.streams.push(vertex_stream(device, "uvs", &smooth.uvs));
                textured.streams.push(vertex_stream(device, "tangents", &nvmc_scene::normals::tangents(&smooth)));
                stored.textured = Some((crease_degrees, textured));
            }
            VertexInput::Volume if stored.volume.is_none() => {
                let volume = nvmc_scene::shadow_volume::VolumeMesh::of(mesh);
                let streams = vec![
                    vertex_stream(device, "volume positions", &volume.positions),
                    vertex_stream(device, "volume faces", &volume.faces),
                ];
                stored.volume = Some((geometry(device, "volume triangles", streams, &volume.indices), volume.closed));
            }
            VertexInput::Model if stored.model.is_none() => {
                // A mesh without a normal map has no tangents, and one with a single uv set
                // reads the first set for both: the streams are there either way.
                let tangents = match mesh.tangents.len() == mesh.positions.len() {
                    true => mesh.tangents.clone(),
                    false => nvmc_scene::normals::tangents(mesh),
                };
                let second = if mesh.uvs1.len() == mesh.positions.len() { &mesh.uvs1 } else { &mesh.uvs };
                let streams = vec![
                    positions(),
                    vertex_stream(device, "model normals", &mesh.normals),
                    vertex_stream(device, "model uvs", &mesh.uvs),
                    vertex_stream(device, "model tangents", &tangents),
                    vertex_stream(device, "model second uvs", second),
                ];
                stored.model = Some(geometry(device, "model triangles", streams, &mesh.indices));
            }
            _ => {}
        }
    }

    fn geometry(&self, handle: MeshHandle, input: VertexInput) -> Option<&Geometry> {
        let stored = self.get(handle);
        match input {
            VertexInput::Positions => stored.triangles.as_ref(),
            VertexInput::Edges => stored.edges.as_ref(),
            VertexInput::Shaded => stored.shaded.as_ref().map(|(_, g)| g),
            VertexInput::Textured => stored.textured.as_ref().map(|(_, g)| g),
            VertexInput::Faceted => stored.faceted.as_ref(),
            VertexInput::Model => stored.model.as_ref(),
            VertexInput::Volume => stored.volume.as_ref().map(|(g, _)| g),
        }
    }

    /// Each mesh whose shadow volume is made, and whether it is closed.
    pub fn volumes(&self) -> Vec<(MeshSummary, bool)> {
        self.meshes.iter().filter_map(|m| m.volume.as_ref().map(|&(_, closed)| (m.summary.clone(), closed))).collect()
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

    /// The byte size of each vertex buffer a draw of `handle` with `input` binds, in slot order;
    /// None before it is uploaded.
    pub fn stream_sizes(&self, handle: MeshHandle, input: VertexInput) -> Option<Vec<u64>> {
        self.geometry(handle, input).map(|g| g.streams.iter().map(wgpu::Buffer::size).collect())
    }

    /// How many distinct GPU buffers (vertex streams and index lists) the store holds: what two
    /// kinds of draw share counts once.
    pub fn buffers(&self) -> usize {
        let mut buffers: Vec<&wgpu::Buffer> = Vec::new();
        for stored in &self.meshes {
            let volume = stored.volume.as_ref().map(|(g, _)| g);
            let geometries =
                [&stored.triangles, &stored.edges, &stored.faceted, &stored.model].into_iter().flatten().chain(volume);
            let smoothed = [&stored.shaded, &stored.textured].into_iter().flatten().map(|(_, g)| g);
            let positions = stored.positions.iter();
            let all = geometries.chain(smoothed).flat_map(|g| g.streams.iter().chain([&g.indices]));
            for stream in all.chain(positions) {
                if !buffers.contains(&stream) {
                    buffers.push(stream);
                }
            }
        }
        buffers.len()
    }

    /// How many meshes have their own positions on the GPU (fills and edges share them).
    pub fn position_buffers(&self) -> usize {
        self.meshes.iter().filter(|m| m.positions.is_some()).count()
    }

    /// How many meshes have the vertex data of `input` on the GPU.
    pub fn uploaded(&self, input: VertexInput) -> usize {
        (0..self.meshes.len() as u32).filter(|&i| self.geometry(MeshHandle(i), input).is_some()).count()
    }
}
