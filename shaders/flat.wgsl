// Flat-coloured solids and their edges, the look of the book's chapters 2–5 clients (§2.5.3).

struct Frame {
    view_proj: mat4x4<f32>,
};

struct Object {
    model: mat4x4<f32>,
    fill_color: vec4<f32>,
    edge_color: vec4<f32>,
};

@group(0) @binding(0) var<uniform> frame: Frame;
@group(0) @binding(1) var<uniform> object: Object;

@vertex
fn vs_main(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return frame.view_proj * (object.model * vec4<f32>(position, 1.0));
}

@fragment
fn fs_fill() -> @location(0) vec4<f32> {
    return object.fill_color;
}

@fragment
fn fs_edge() -> @location(0) vec4<f32> {
    return object.edge_color;
}
