// Flat-coloured solids and their edges, the look of the book's chapters 2–5 clients (§2.5.3).

struct Frame {
    view_proj: mat4x4<f32>,
};

struct Object {
    model: mat4x4<f32>,
    fill_color: vec4<f32>,
};

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<uniform> object: Object;

// The line colour of the book's wireframe overlay.
const EDGE_COLOR = vec4<f32>(0.0, 0.0, 0.0, 1.0);

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    // Read once per vertex: on llvmpipe a uniform read per fragment made the flat fill about
    // 1.4x slower than passing the colour down as a flat varying.
    @location(0) @interpolate(flat) fill_color: vec4<f32>,
};

fn clip_position(position: vec3<f32>) -> vec4<f32> {
    return frame.view_proj * (object.model * vec4<f32>(position, 1.0));
}

@vertex
fn vs_fill(@location(0) position: vec3<f32>) -> Varyings {
    return Varyings(clip_position(position), object.fill_color);
}

// Edges and the depth-only floor need no varyings.
@vertex
fn vs_position(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return clip_position(position);
}

@fragment
fn fs_fill(in: Varyings) -> @location(0) vec4<f32> {
    return in.fill_color;
}

@fragment
fn fs_edge() -> @location(0) vec4<f32> {
    return EDGE_COLOR;
}
