// The sun's shadow volumes (book §8.5), counted in the stencil of the main view: the faces of
// each caster's volume mesh (nvmc_scene::shadow_volume) placed by the sun, and the depth of the
// draws they are counted against. Both place a vertex as lit.wgsl does, to the bit: a wall or
// cap in place must meet the surface it starts on exactly.

struct VolumeView {
    view_proj: mat4x4<f32>,
    // xyz towards the sun, in world space.
    towards_sun: vec4<f32>,
};

struct Caster {
    model: mat4x4<f32>,
};

@group(0) @binding(0) var<uniform> view: VolumeView;
@group(0) @binding(1) var<uniform> caster: Caster;

// `Role::code` of a near cap's corner; walls are 0.
const ROLE_CAP: f32 = 1.0;

// Where lit.wgsl's vertex stages put a point of the mesh.
fn in_place(position: vec3<f32>) -> vec4<f32> {
    let world = caster.model * vec4<f32>(position, 1.0);
    return view.view_proj * world;
}

// A wall's corner stays where its face is lit and goes to the one point at infinity away from
// the sun where its face is turned away; a cap's corner stays where its face is turned away and
// collapses, with its whole face, outside the view where the face is lit. `face`: the face's
// normal in the mesh's space and the corner's role.
@vertex
fn vs_volume(@location(0) position: vec3<f32>, @location(1) face: vec4<f32>) -> @builtin(position) @invariant vec4<f32> {
    let normal = (caster.model * vec4<f32>(face.xyz, 0.0)).xyz;
    let lit = dot(normal, view.towards_sun.xyz) > 0.0;
    let at_infinity = view.view_proj * vec4<f32>(-view.towards_sun.xyz, 0.0);
    let collapsed = vec4<f32>(2.0, 2.0, 0.0, 1.0);
    let placed = in_place(position);
    if face.w == ROLE_CAP {
        return select(placed, collapsed, lit);
    }
    return select(at_infinity, placed, lit);
}

// The depth the volumes are counted against.
@vertex
fn vs_depth(@location(0) position: vec3<f32>) -> @builtin(position) @invariant vec4<f32> {
    return in_place(position);
}
