//! The lighting shaders' own functions (book chapter 6), run on the GPU by compute kernels and
//! checked on the CPU: every reflection model stays finite and non-negative at the extremes, the
//! lit pass's light functions survive degenerate lights, the exact area-light integral agrees
//! with a dense reference, and the microfacet models pass the white-furnace test.
//!
//! Tables are printed: `cargo test --release -p nvmc-tests --test brdf -- --nocapture`.

use std::f32::consts::FRAC_PI_2;
use std::sync::OnceLock;

use glam::Vec3;
use nvmc_core::lit_variant::{LIGHT_WORDS, LitOutput, LitVariant, POINT_SPOT_WORDS, RECT_WORDS};
use nvmc_core::passes::lit::{self, FrameUniforms, ObjectUniforms};
use nvmc_core::plan::{LocalLight, LocalShadowPlan};
use nvmc_core::{AreaMode, Gpu, shaders, wgsl};
use nvmc_scene::lights::{LightCounts, RectLight, SpotLight};
use nvmc_scene::material::ShadingModel;
use wgpu::util::DeviceExt;

const WORKGROUP_SIZE: u32 = 64;
/// The largest finite 16-bit float, which `shade` clamps to.
const HALF_MAX: f32 = 65504.0;

fn open_gpu() -> Gpu {
    Gpu::headless().expect("a GPU (lavapipe in CI)")
}

/// A `const NAME: f32 = value;` of a shader, so the tests follow the shader's own choice.
fn shader_constant(source: &str, name: &str) -> f32 {
    let prefix = format!("const {name}: f32 = ");
    source
        .lines()
        .find_map(|line| line.strip_prefix(&prefix))
        .and_then(|rest| rest.trim_end_matches(';').parse().ok())
        .unwrap_or_else(|| panic!("the shader has no f32 constant {name}"))
}

fn min_roughness() -> f32 {
    shader_constant(shaders::LIGHTING.text, "MIN_ROUGHNESS")
}

// ---------------------------------------------------------------------------------------------
// Buffers: every struct the kernels read is made of 16-byte vectors, so std430 packing is just
// the vectors in order.

fn push_vec4(bytes: &mut Vec<u8>, v: [f32; 4]) {
    bytes.extend(v.iter().flat_map(|x| x.to_le_bytes()));
}

fn push_uvec4(bytes: &mut Vec<u8>, v: [u32; 4]) {
    bytes.extend(v.iter().flat_map(|x| x.to_le_bytes()));
}

/// lighting.wgsl's `Material`, with a grey base colour.
#[derive(Clone, Copy, Debug)]
struct Material {
    base_color: f32,
    ambient: f32,
    diffuse: f32,
    specular: f32,
    shininess: f32,
    roughness: f32,
    metalness: f32,
    f0: f32,
    sigma: f32,
    minnaert_k: f32,
}

impl Material {
    /// White Lambert (Phong without highlight, Minnaert with K = 1, Oren-Nayar with σ = 0),
    /// a mid-rough dielectric for the microfacet models.
    const LAMBERT: Material = Material {
        base_color: 1.0,
        ambient: 0.0,
        diffuse: 1.0,
        specular: 0.0,
        shininess: 1.0,
        roughness: 0.5,
        metalness: 0.0,
        f0: 0.04,
        sigma: 0.0,
        minnaert_k: 1.0,
    };

    /// The three vec4s of lit.wgsl's `unpack_material`.
    fn packed(&self) -> [[f32; 4]; 3] {
        let c = self.base_color;
        [
            [c, c, c, self.ambient],
            [self.diffuse, self.specular, self.shininess, self.roughness],
            [self.metalness, self.f0, self.sigma, self.minnaert_k],
        ]
    }

    fn push(&self, bytes: &mut Vec<u8>) {
        self.packed().into_iter().for_each(|v| push_vec4(bytes, v));
    }
}

/// The lit pass's group 0 (lit.rs `LitResources`), rebuilt for compute.
struct LitBindings {
    layout: wgpu::BindGroupLayout,
    bind_group: wgpu::BindGroup,
    /// The first rectangle's word in the light window.
    rect_base: u32,
}

/// Runs `entry` of `kernel` over `invocations` threads. Each input is a read-only storage buffer
/// at bindings 0, 1, … of the kernel's own bind group, the `output_floats` f32 results the
/// binding after them; that group is 0, or 1 behind the lit pass's group 0.
fn dispatch(
    gpu: &Gpu,
    kernel: &Kernel,
    entry: &str,
    lit: Option<&LitBindings>,
    inputs: &[&[u8]],
    output_floats: usize,
    invocations: u32,
) -> Vec<f32> {
    let device = &gpu.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(entry),
        source: wgpu::ShaderSource::Wgsl(kernel.source.as_str().into()),
    });
    let storage = |binding, read_only| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Storage { read_only },
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    };
    let output_binding = inputs.len() as u32;
    let layout_entries: Vec<_> =
        (0..output_binding).map(|binding| storage(binding, true)).chain([storage(output_binding, false)]).collect();
    let io_layout = device
        .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some(entry), entries: &layout_entries });
    let layouts: Vec<Option<&wgpu::BindGroupLayout>> =
        lit.map(|l| &l.layout).into_iter().chain([&io_layout]).map(Some).collect();
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(entry),
        bind_group_layouts: &layouts,
        immediate_size: 0,
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(entry),
        layout: Some(&pipeline_layout),
        module: &module,
        entry_point: Some(entry),
        compilation_options: wgpu::PipelineCompilationOptions { constants: &kernel.constants, ..Default::default() },
        cache: None,
    });

    let input_buffers: Vec<wgpu::Buffer> = inputs
        .iter()
        .map(|contents| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(entry),
                contents,
                usage: wgpu::BufferUsages::STORAGE,
            })
        })
        .collect();
    let output_size = (output_floats * 4) as u64;
    let buffer = |usage| {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(entry),
            size: output_size,
            usage,
            mapped_at_creation: false,
        })
    };
    let output = buffer(wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC);
    let readback = buffer(wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST);
    let entries: Vec<wgpu::BindGroupEntry> = input_buffers
        .iter()
        .chain([&output])
        .enumerate()
        .map(|(binding, buffer)| wgpu::BindGroupEntry { binding: binding as u32, resource: buffer.as_entire_binding() })
        .collect();
    let io = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(entry),
        layout: &io_layout,
        entries: &entries,
    });

    let workgroups = invocations.div_ceil(WORKGROUP_SIZE);
    assert!(workgroups <= gpu.device.limits().max_compute_workgroups_per_dimension, "{entry}: too many invocations");
    let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(entry) });
    {
        let mut pass =
            encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(entry), timestamp_writes: None });
        pass.set_pipeline(&pipeline);
        if let Some(lit) = lit {
            // The object uniform and the light window have dynamic offsets; both windows start at 0.
            pass.set_bind_group(0, &lit.bind_group, &[0, 0]);
        }
        pass.set_bind_group(lit.is_some() as u32, &io, &[]);
        pass.dispatch_workgroups(workgroups, 1, 1);
    }
    encoder.copy_buffer_to_buffer(&output, 0, &readback, 0, output_size);
    gpu.queue.submit([encoder.finish()]);
    let values = gpu
        .read_buffer(&readback, |bytes| {
            bytes.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect()
        })
        .unwrap_or_else(|e| panic!("{entry}: {e}"));
    if let Err(e) = gpu.check_errors() {
        panic!("{entry}: {e}");
    }
    values
}

/// A compute kernel's WGSL and its pipeline constants.
struct Kernel {
    source: String,
    constants: Vec<(&'static str, f64)>,
}

/// Its workgroup size, then `kernel` with its `#import` lines resolved as the renderer's shaders
/// are, from `sources` before `shaders/`.
fn compose_kernel(kernel: &str, sources: &[(&str, &str)], constants: &[(&'static str, f64)]) -> Kernel {
    let text = format!("const WORKGROUP_SIZE: u32 = {WORKGROUP_SIZE}u;\n{kernel}");
    let sources: Vec<(&str, &str)> =
        [("kernel.wgsl", text.as_str())].into_iter().chain(sources.iter().copied()).collect();
    let composed = wgsl::compose_with("kernel.wgsl", &sources).unwrap_or_else(|e| panic!("{e}"));
    Kernel { source: composed.text().into(), constants: constants.to_vec() }
}

/// Whether `value` is within `relative` of `expected`; never for NaN.
fn within<T: Into<f64>>(value: T, expected: T, relative: f64) -> bool {
    (value.into() / expected.into() - 1.0).abs() <= relative
}

fn is_finite_non_negative(rgb: &[f32]) -> bool {
    rgb.iter().all(|x| x.is_finite() && *x >= 0.0)
}

// ---------------------------------------------------------------------------------------------
// 1. Every reflect_* at the extremes.

/// The reflection models in the order of the kernel's switch.
const MODELS: [&str; 6] = ["phong", "blinn-phong", "cook-torrance", "ggx", "oren-nayar", "minnaert"];

const STABILITY_KERNEL: &str = r#"
#import lighting.wgsl

struct Subject {
    model: vec4<u32>,
    material0: vec4<f32>,
    material1: vec4<f32>,
    material2: vec4<f32>,
};

@group(0) @binding(0) var<storage, read> subjects: array<Subject>;
@group(0) @binding(1) var<storage, read> raw_normals: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> directions: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read_write> results: array<f32>;

fn reflect_by_index(model: u32, n: vec3<f32>, l: vec3<f32>, v: vec3<f32>, m: Material) -> vec3<f32> {
    switch model {
        case 0u: { return reflect_phong(n, l, v, m); }
        case 1u: { return reflect_blinn_phong(n, l, v, m); }
        case 2u: { return reflect_cook_torrance(n, l, v, m); }
        case 3u: { return reflect_ggx(n, l, v, m); }
        case 4u: { return reflect_oren_nayar(n, l, v, m); }
        default: { return reflect_minnaert(n, l, v, m); }
    }
}

// Case i: subject, normal, light direction, view direction, the view fastest.
@compute @workgroup_size(WORKGROUP_SIZE)
fn stability(@builtin(global_invocation_id) id: vec3<u32>) {
    let d = arrayLength(&directions);
    let normal_count = arrayLength(&raw_normals);
    if id.x >= arrayLength(&subjects) * normal_count * d * d {
        return;
    }
    let v = directions[id.x % d].xyz;
    let l = directions[(id.x / d) % d].xyz;
    // A degenerate normal falls back to the view direction, as fs_lit's face normal does.
    let n = safe_normalize(raw_normals[(id.x / (d * d)) % normal_count].xyz, v);
    let s = subjects[id.x / (d * d * normal_count)];
    let m = Material(s.material0.rgb, s.material0.a, s.material1.x, s.material1.y, s.material1.z, s.material1.w,
        s.material2.x, s.material2.y, s.material2.z, s.material2.w);
    let color = reflect_by_index(s.model.x, n, l, v, m);
    results[3u * id.x] = color.r;
    results[3u * id.x + 1u] = color.g;
    results[3u * id.x + 2u] = color.b;
}
"#;

/// Polar angles from the normal +z: exactly 1 and 0 for N·L or N·V, just below 0, and each
/// angle's complement, so that l = −v occurs.
const POLAR_DEGREES: [f64; 11] = [0.0, 0.01, 30.0, 60.0, 89.99, 90.0, 90.01, 120.0, 150.0, 179.99, 180.0];
const AZIMUTH_DEGREES: [f64; 3] = [0.0, 90.0, 180.0];

fn grid_directions() -> Vec<Vec3> {
    let mut directions = Vec::new();
    for polar in POLAR_DEGREES {
        for azimuth in AZIMUTH_DEGREES {
            let (s, c) = (polar.to_radians().sin(), polar.to_radians().cos());
            let (sa, ca) = (azimuth.to_radians().sin(), azimuth.to_radians().cos());
            // At exactly 90° the z component is exactly 0, so N·L = 0 exactly for n = +z.
            let z = if polar == 90.0 { 0.0 } else { c };
            directions.push(Vec3::new((s * ca) as f32, (s * sa) as f32, z as f32));
        }
    }
    directions
}

/// Each model with every combination of its own parameters at their extremes.
fn stability_subjects() -> Vec<(usize, Material)> {
    let floor = min_roughness();
    let mut subjects = Vec::new();
    for base_color in [0.0, 1.0] {
        let base = Material { base_color, specular: 1.0, ..Material::LAMBERT };
        for shininess in [1.0, 4096.0] {
            subjects.push((0, Material { shininess, ..base }));
            subjects.push((1, Material { shininess, ..base }));
        }
        for roughness in [0.0, floor, 0.5, 1.0] {
            for metalness in [0.0, 1.0] {
                subjects.push((2, Material { roughness, metalness, ..base }));
                subjects.push((3, Material { roughness, metalness, ..base }));
            }
        }
        for sigma in [0.0, 0.3, FRAC_PI_2] {
            subjects.push((4, Material { sigma, ..base }));
        }
        for minnaert_k in [0.0, 1.0, 2.0] {
            subjects.push((5, Material { minnaert_k, ..base }));
        }
    }
    subjects
}

#[test]
fn every_reflection_model_is_finite_and_non_negative_at_the_extremes() {
    let gpu = open_gpu();
    let subjects = stability_subjects();
    // Unit, tilted, zero, below safe_normalize's threshold, and short but usable.
    let raw_normals = [
        Vec3::Z,
        Vec3::new(0.3, -0.5, 0.8).normalize(),
        Vec3::ZERO,
        Vec3::new(1e-7, 0.0, 0.0),
        Vec3::new(0.0, 0.0, 1e-3),
    ];
    let directions = grid_directions();

    let mut subject_bytes = Vec::new();
    for (model, material) in &subjects {
        push_uvec4(&mut subject_bytes, [*model as u32, 0, 0, 0]);
        material.push(&mut subject_bytes);
    }
    let vectors = |list: &[Vec3]| {
        let mut bytes = Vec::new();
        list.iter().for_each(|v| push_vec4(&mut bytes, v.extend(0.0).to_array()));
        bytes
    };
    let d = directions.len();
    let cases = subjects.len() * raw_normals.len() * d * d;
    let results = dispatch(
        &gpu,
        &compose_kernel(STABILITY_KERNEL, &[], &[]),
        "stability",
        None,
        &[&subject_bytes, &vectors(&raw_normals), &vectors(&directions)],
        3 * cases,
        cases as u32,
    );

    let describe = |case: usize| {
        let (model, material) = subjects[case / (d * d * raw_normals.len())];
        format!(
            "{} {material:?} raw normal {} l {} v {}",
            MODELS[model],
            raw_normals[(case / (d * d)) % raw_normals.len()],
            directions[(case / d) % d],
            directions[case % d]
        )
    };
    let mut failures = Vec::new();
    let mut largest = [(0.0_f32, 0_usize); MODELS.len()];
    for (case, rgb) in results.chunks_exact(3).enumerate() {
        if !is_finite_non_negative(rgb) {
            failures.push(format!("{} -> {rgb:?}", describe(case)));
            continue;
        }
        let model = subjects[case / (d * d * raw_normals.len())].0;
        let peak = rgb.iter().copied().fold(0.0, f32::max);
        if peak > largest[model].0 {
            largest[model] = (peak, case);
        }
    }
    println!("largest finite value of each model over {cases} cases:");
    for (model, (peak, case)) in largest.iter().enumerate() {
        println!("  {:>13}: {peak:.4e} at {}", MODELS[model], describe(*case));
    }
    assert!(
        failures.is_empty(),
        "{} of {cases} cases are NaN, infinite or negative, e.g.\n{}",
        failures.len(),
        failures[..failures.len().min(12)].join("\n")
    );
}

// ---------------------------------------------------------------------------------------------
// 2. and 3. The lit pass's light functions, through lit.wgsl's own bindings.

const LIT_KERNEL: &str = r#"
#import lit.wgsl

struct LitCase {
    // x: 0 point_light or spot_light (by NO_CONE), 1 rect_light, 2 shade; y: the light's first
    // word in the light window.
    call: vec4<u32>,
    lights: vec4<u32>,
    position: vec4<f32>,
    normal: vec4<f32>,
    view: vec4<f32>,
    material0: vec4<f32>,
    material1: vec4<f32>,
    material2: vec4<f32>,
};

@group(1) @binding(0) var<storage, read> lit_cases: array<LitCase>;
@group(1) @binding(1) var<storage, read_write> lit_results: array<f32>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn lit_case(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= arrayLength(&lit_cases) {
        return;
    }
    let c = lit_cases[id.x];
    let m = unpack_material(c.material0, c.material1, c.material2);
    let p = c.position.xyz;
    let n = c.normal.xyz;
    let v = c.view.xyz;
    var color: vec3<f32>;
    switch c.call.x {
        case 0u: {
            let light = point_spot_at(c.call.y);
            if light.direction.w < -1.5 { color = point_light(light, p, n, v, m); } else { color = spot_light(light, p, n, v, m); }
        }
        case 1u: { color = rect_light(rect_at(c.call.y), p, n, v, m); }
        default: { color = shade(p, n, v, m, c.lights.x); }
    }
    lit_results[3u * id.x] = color.r;
    lit_results[3u * id.x + 1u] = color.g;
    lit_results[3u * id.x + 2u] = color.b;
}
"#;

/// A lamp or headlight of the light window: a spot light, and with `cos_cutoff` NO_CONE a point
/// light.
type PointSpot = SpotLight;

/// Marks a test light as a point light, so the test calls `point_light` rather than `spot_light`.
const NO_CONE: f32 = -2.0;

type Rect = RectLight;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Call {
    PointSpot(u32),
    Rect(u32),
    /// `shade` with lit.wgsl's light list: first word, points, spots, rectangles.
    Shade([u32; 4]),
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Expect {
    FiniteNonNegative,
    /// The light cannot reach the point.
    Zero,
    /// `shade`'s sum exceeds the f16 range and must be clamped to its largest value.
    HalfMax,
}

#[derive(Clone, Debug)]
struct LitCase {
    name: String,
    call: Call,
    position: Vec3,
    normal: Vec3,
    view: Vec3,
    material: Material,
    expect: Expect,
}

/// A draw's light window: the point and spot lights, then the rectangles.
struct LitScene {
    point_spots: Vec<PointSpot>,
    rects: Vec<Rect>,
    /// frame.attenuation: constant, linear, quadratic.
    attenuation: [f32; 3],
}

fn lit_bindings(gpu: &Gpu, scene: &LitScene) -> LitBindings {
    let device = &gpu.device;
    let identity = glam::Mat4::IDENTITY.to_cols_array_2d();
    let [c, l, q] = scene.attenuation;
    let frame = FrameUniforms {
        view_proj: identity,
        camera_position: [0.0, 10.0, 0.0, 1.0],
        sun_direction: Vec3::new(0.3, 1.0, 0.2).normalize().extend(0.0).to_array(),
        sun_color: [1.0, 1.0, 1.0, 0.0],
        ambient: [0.2, 0.2, 0.2, 0.0],
        attenuation: [c, l, q, 0.0],
        // The exposure of the tone-mapped entry points.
        display: [1.0, 0.0, 0.0, 0.0],
        // The constant ambient: no sky.
        sky_ambient: [[0.0; 4]; 9],
    };
    let [material0, material1, material2] = Material::LAMBERT.packed();
    let object = ObjectUniforms {
        model: identity,
        normal_matrix: [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0]],
        material0,
        material1,
        material2,
        // Read only by looped light kinds, which no test list is long enough for.
        light_counts: [0; 4],
        // Read only by textured and model draws.
        surface: [1.0, 1.0, 0.0, 0.0],
        emissive: [0.0, 0.0, 0.0, 1.0],
        base_color_scale: [1.0; 4],
    };

    let mut window = Vec::new();
    for light in &scene.point_spots {
        window.extend_from_slice(bytemuck::bytes_of(&lit::spot_light(
            light,
            LocalShadowPlan::word(None, LocalLight::Spot(0)),
        )));
    }
    for light in &scene.rects {
        window.extend_from_slice(bytemuck::bytes_of(&lit::rect_light(light)));
    }
    // lit.wgsl binds a whole window.
    window.resize(16 * LIGHT_WORDS, 0);

    let buffer = |contents: &[u8], usage| {
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some("lit test"), contents, usage })
    };
    let frame = buffer(bytemuck::bytes_of(&frame), wgpu::BufferUsages::UNIFORM);
    // The object block is bound at a dynamic offset, in a buffer of at least the alignment.
    let mut object_bytes = bytemuck::bytes_of(&object).to_vec();
    object_bytes.resize(256, 0);
    let object = buffer(&object_bytes, wgpu::BufferUsages::UNIFORM);
    let window = buffer(&window, wgpu::BufferUsages::UNIFORM);

    let entry =
        |binding, ty| wgpu::BindGroupLayoutEntry { binding, visibility: wgpu::ShaderStages::COMPUTE, ty, count: None };
    let uniform = |dynamic| wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Uniform,
        has_dynamic_offset: dynamic,
        min_binding_size: None,
    };
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("lit test"),
        entries: &[entry(0, uniform(false)), entry(1, uniform(true)), entry(2, uniform(true))],
    });
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("lit test"),
        layout: &layout,
        entries: &[
            wgpu::BindGroupEntry { binding: 0, resource: frame.as_entire_binding() },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &object,
                    offset: 0,
                    size: wgpu::BufferSize::new(size_of::<ObjectUniforms>() as u64),
                }),
            },
            wgpu::BindGroupEntry { binding: 2, resource: window.as_entire_binding() },
        ],
    });
    LitBindings { layout, bind_group, rect_base: (POINT_SPOT_WORDS * scene.point_spots.len()) as u32 }
}

/// Every kind of light, for the calls of single light functions; `shade` calls get the counts
/// of their own list (`run_lit`).
const ALL_LIGHTS: LightCounts = LightCounts { sun: true, points: 1, spots: 1, rects: 1 };

/// Each case's colour under `variant`; a `shade` case runs under the variant compiled for its
/// own list's counts, as a draw's pipeline is.
fn run_lit(gpu: &Gpu, bindings: &LitBindings, variant: LitVariant, cases: &[LitCase]) -> Vec<[f32; 3]> {
    let counts_of = |case: &LitCase| match case.call {
        Call::Shade([_, points, spots, rects]) => {
            LightCounts { sun: variant.lights.sun, points: points as u16, spots: spots as u16, rects: rects as u16 }
        }
        _ => ALL_LIGHTS,
    };
    let mut results = vec![[0.0; 3]; cases.len()];
    let mut groups: Vec<LightCounts> = cases.iter().map(counts_of).collect();
    groups.sort();
    groups.dedup();
    for counts in groups {
        let members: Vec<usize> = (0..cases.len()).filter(|&i| counts_of(&cases[i]) == counts).collect();
        let mut bytes = Vec::new();
        for &i in &members {
            let case = &cases[i];
            let (call, light, lights) = match case.call {
                Call::PointSpot(i) => (0, POINT_SPOT_WORDS as u32 * i, [0; 4]),
                Call::Rect(i) => (1, bindings.rect_base + RECT_WORDS as u32 * i, [0; 4]),
                Call::Shade(list) => (2, 0, list),
            };
            push_uvec4(&mut bytes, [call, light, 0, 0]);
            push_uvec4(&mut bytes, lights);
            for v in [case.position, case.normal, case.view] {
                push_vec4(&mut bytes, v.extend(0.0).to_array());
            }
            case.material.push(&mut bytes);
        }
        let group_variant = LitVariant::new(variant.model, counts, variant.area, variant.masked, variant.output);
        let light_sum = group_variant.light_sum();
        let sources = [
            (shaders::DRAW_LIGHTS.name, light_sum.as_str()),
            (shaders::REFLECTIONS.name, nvmc_core::lit_variant::NO_REFLECTIONS),
        ];
        let kernel = compose_kernel(LIT_KERNEL, &sources, &group_variant.constants());
        let values =
            dispatch(gpu, &kernel, "lit_case", Some(bindings), &[&bytes], 3 * members.len(), members.len() as u32);
        for (&i, c) in members.iter().zip(values.chunks_exact(3)) {
            results[i] = [c[0], c[1], c[2]];
        }
    }
    results
}

/// Lamps, spots and rectangles at their degenerate settings, and where they light the points
/// `degenerate_lit_cases` shades.
fn degenerate_scene() -> LitScene {
    let down = Vec3::NEG_Y;
    let lamp = |position, color| PointSpot {
        position,
        range: 10.0,
        direction: down,
        cos_cutoff: NO_CONE,
        color: Vec3::splat(color),
        falloff: 0.0,
    };
    let spot = |position, cos_cutoff, falloff| PointSpot {
        position,
        range: 20.0,
        direction: down,
        cos_cutoff,
        color: Vec3::ONE,
        falloff,
    };
    let above = Vec3::new(0.0, 5.0, 0.0);
    let rect = |half: f32, half_v: f32, color: f32| Rect {
        center: Vec3::new(0.0, 2.0, 0.0),
        range: 20.0,
        half_u: Vec3::new(half, 0.0, 0.0),
        half_v: Vec3::new(0.0, 0.0, half_v),
        normal: down,
        color: Vec3::splat(color),
    };
    LitScene {
        point_spots: vec![
            lamp(Vec3::ZERO, 1.0),
            lamp(Vec3::Y, 1e6),
            spot(above, 1.0, 8.0),
            spot(above, 1.0, 0.0),
            spot(above, 0.0, 0.0),
            spot(above, 0.0, 8.0),
            spot(Vec3::ZERO, 0.0, 0.0),
        ],
        rects: vec![rect(0.5, 0.5, 1.0), rect(0.0, 0.0, 1.0), rect(0.5, 0.0, 1.0), rect(0.5, 0.5, 1e6)],
        // Pure inverse square, so a lamp at the shaded point meets the EPSILON floor.
        attenuation: [0.0, 0.0, 1.0],
    }
}

const POINT_SPOT_NAMES: [&str; 7] = [
    "lamp at the point",
    "lamp 1 m above, colour 1e6",
    "spot 0° cutoff, falloff 8",
    "spot 0° cutoff, falloff 0",
    "spot 90° cutoff, falloff 0",
    "spot 90° cutoff, falloff 8",
    "spot at the point, 90° cutoff, falloff 0",
];
const RECT_NAMES: [&str; 4] = ["1 × 1 m", "zero area", "zero width", "1 × 1 m, colour 1e6"];

fn degenerate_lit_cases() -> Vec<LitCase> {
    let generic = Material { ambient: 0.5, specular: 1.0, shininess: 32.0, sigma: 0.3, ..Material::LAMBERT };
    let extreme = Material {
        specular: 1.0,
        shininess: 4096.0,
        roughness: 0.0,
        metalness: 1.0,
        f0: 1.0,
        sigma: FRAC_PI_2,
        minnaert_k: 0.0,
        ..Material::LAMBERT
    };
    let view_of = |n: Vec3| (n + Vec3::new(0.3, 0.1, 0.4)).normalize();
    // (name, position, normal, the lamps and spots that cannot reach it)
    let spot_points: [(&str, Vec3, Vec3, &[usize]); 4] = [
        ("on the spots' axis", Vec3::ZERO, Vec3::Y, &[]),
        ("11° off the axis", Vec3::X, Vec3::Y, &[2, 3]),
        ("90° off the axis", Vec3::new(3.0, 5.0, 0.0), Vec3::NEG_X, &[2, 3, 6]),
        ("behind the spots", Vec3::new(0.0, 7.0, 0.0), Vec3::NEG_Y, &[2, 3, 4, 5, 6]),
    ];
    let below_light = Vec3::new(0.0, 1.0, 0.0);
    // (name, position, normal, whether no rectangle can reach it)
    let rect_points = [
        ("below the centre", Vec3::ZERO, Vec3::Y, false),
        ("on the plane at the centre", Vec3::new(0.0, 2.0, 0.0), Vec3::Y, true),
        ("on the plane outside", Vec3::new(2.0, 2.0, 0.0), Vec3::Y, true),
        ("0.1 mm below the centre", Vec3::new(0.0, 2.0 - 1e-4, 0.0), Vec3::Y, false),
        ("0.1 mm below a corner", Vec3::new(0.5, 2.0 - 1e-4, 0.5), Vec3::Y, false),
        ("behind", Vec3::new(0.0, 3.0, 0.0), Vec3::NEG_Y, true),
        ("two corners below the horizon", below_light, Vec3::new(1.0, 0.25, 0.2).normalize(), false),
        ("one corner below the horizon", below_light, Vec3::new(1.0, 0.6, 0.3).normalize(), false),
        ("all below the horizon", below_light, Vec3::NEG_Y, true),
    ];
    // From word 0: points 0–1, spots 2–6, then rectangles 0–3.
    let all = [0, 2, 5, 4];
    let mut cases = Vec::new();
    for (material_name, material) in [("generic", generic), ("extreme", extreme)] {
        let mut case = |name: String, call, position, normal, expect| {
            cases.push(LitCase {
                name: format!("{name} ({material_name} material)"),
                call,
                position,
                normal,
                view: view_of(normal),
                material,
                expect,
            })
        };
        for (point, position, normal, unreachable) in spot_points {
            for (light, light_name) in POINT_SPOT_NAMES.iter().enumerate() {
                let expect = if unreachable.contains(&light) { Expect::Zero } else { Expect::FiniteNonNegative };
                case(format!("{light_name}, {point}"), Call::PointSpot(light as u32), position, normal, expect);
            }
        }
        for (point, position, normal, unreachable) in rect_points {
            for (light, light_name) in RECT_NAMES.iter().enumerate() {
                let expect = if unreachable { Expect::Zero } else { Expect::FiniteNonNegative };
                case(format!("rect {light_name}, {point}"), Call::Rect(light as u32), position, normal, expect);
            }
        }
        // The 1e6 lamp 1 m straight above a white diffuse surface overflows f16 by far.
        let overflow = if material_name == "generic" { Expect::HalfMax } else { Expect::FiniteNonNegative };
        case("shade, every light, at the origin".into(), Call::Shade(all), Vec3::ZERO, Vec3::Y, overflow);
        case(
            "shade, every light, 90° off the axis".into(),
            Call::Shade(all),
            Vec3::new(3.0, 5.0, 0.0),
            Vec3::NEG_X,
            Expect::FiniteNonNegative,
        );
        case("shade, sun and ambient only".into(), Call::Shade([0; 4]), Vec3::ZERO, Vec3::Y, Expect::FiniteNonNegative);
        case(
            "shade, every light, facing away".into(),
            Call::Shade(all),
            Vec3::ZERO,
            Vec3::NEG_Y,
            Expect::FiniteNonNegative,
        );
    }
    cases
}

/// The models with a reflect_* of their own (Flat and Gouraud use Phong's).
const LIT_MODELS: [ShadingModel; 6] = [
    ShadingModel::Phong,
    ShadingModel::BlinnPhong,
    ShadingModel::CookTorrance,
    ShadingModel::Ggx,
    ShadingModel::OrenNayar,
    ShadingModel::Minnaert,
];
const AREA_MODES: [AreaMode; 3] = [AreaMode::Book, AreaMode::Exact, AreaMode::Reference(32)];

#[test]
fn lit_pass_lights_are_finite_at_degenerate_settings() {
    let gpu = open_gpu();
    let bindings = lit_bindings(&gpu, &degenerate_scene());
    let cases = degenerate_lit_cases();
    let mut failures = Vec::new();
    for model in LIT_MODELS {
        for area in AREA_MODES {
            let variant = LitVariant::new(model, ALL_LIGHTS, area, false, LitOutput::Hdr);
            for (case, rgb) in cases.iter().zip(run_lit(&gpu, &bindings, variant, &cases)) {
                let ok = is_finite_non_negative(&rgb)
                    && match case.expect {
                        Expect::FiniteNonNegative => true,
                        Expect::Zero => rgb == [0.0; 3],
                        Expect::HalfMax => rgb == [HALF_MAX; 3],
                    }
                    && (!matches!(case.call, Call::Shade(_)) || rgb.iter().all(|x| *x <= HALF_MAX));
                if !ok {
                    failures.push(format!(
                        "{model:?} {}: {}: expected {:?}, got {rgb:?}",
                        area.name(),
                        case.name,
                        case.expect
                    ));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} lit cases failed:\n{}",
        failures.len(),
        cases.len() * LIT_MODELS.len() * AREA_MODES.len(),
        failures.join("\n")
    );
}

/// A point below or beside the 1 × 1 m test rectangle, and the rectangle's light there in the
/// book's, the exact and the 32 × 32 reference evaluation, beside a point light of the
/// rectangle's intensity at its centre.
struct RectSample {
    name: String,
    distance: f32,
    straight_below: bool,
    book: f32,
    exact: f32,
    reference: f32,
    point: f32,
}

/// A white Lambertian surface under a 1 × 1 m rectangle at the origin facing down, at 0.5–5 m.
fn rect_agreement() -> &'static [RectSample] {
    static TABLE: OnceLock<Vec<RectSample>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let gpu = open_gpu();
        // Far beyond every point, so the range windows stay at 1.
        let range = 1e4;
        // lit.wgsl gives the rectangle the book's intensity 1 / BOOK_AREA_FACTOR per unit colour
        // along its normal; a lamp of that colour under pure inverse-square attenuation has it too.
        let intensity = 1.0 / shader_constant(shaders::LIT_LIGHTS.text, "BOOK_AREA_FACTOR");
        let scene = LitScene {
            point_spots: vec![PointSpot {
                position: Vec3::ZERO,
                range,
                direction: Vec3::NEG_Y,
                cos_cutoff: NO_CONE,
                color: Vec3::splat(intensity),
                falloff: 0.0,
            }],
            rects: vec![Rect {
                center: Vec3::ZERO,
                range,
                half_u: Vec3::new(0.5, 0.0, 0.0),
                half_v: Vec3::new(0.0, 0.0, 0.5),
                normal: Vec3::NEG_Y,
                color: Vec3::ONE,
            }],
            attenuation: [0.0, 0.0, 1.0],
        };
        let bindings = lit_bindings(&gpu, &scene);
        let mut cases = Vec::new();
        for distance in [0.5_f32, 1.0, 2.0, 5.0] {
            let below = Vec3::new(0.0, -distance, 0.0);
            let beside = Vec3::new(distance, -distance, 0.0);
            // Tangent planes through the rectangle: the exact integral clips it, the reference
            // drops the samples below the horizon.
            let horizon = |tilt: Vec3| Vec3::new(tilt.x, tilt.y / distance, tilt.z).normalize();
            for (name, position, normal) in [
                ("below", below, Vec3::Y),
                ("45° beside, facing up", beside, Vec3::Y),
                ("45° beside, facing the light", beside, -beside.normalize()),
                ("below, two corners below the horizon", below, horizon(Vec3::new(1.0, 0.25, 0.2))),
                ("below, one corner below the horizon", below, horizon(Vec3::new(1.0, 0.6, 0.3))),
            ] {
                for call in [Call::Rect(0), Call::PointSpot(0)] {
                    cases.push(LitCase {
                        name: format!("{distance} m {name}"),
                        call,
                        position,
                        normal,
                        view: normal,
                        material: Material::LAMBERT,
                        expect: Expect::FiniteNonNegative,
                    });
                }
            }
        }
        // Rows: each point's rectangle, then its point light (which ignores the area mode).
        let [book, exact, reference] = AREA_MODES.map(|area| {
            run_lit(
                &gpu,
                &bindings,
                LitVariant::new(ShadingModel::Phong, ALL_LIGHTS, area, false, LitOutput::Hdr),
                &cases,
            )
        });
        let table: Vec<RectSample> = (0..cases.len())
            .step_by(2)
            .map(|i| RectSample {
                name: cases[i].name.clone(),
                distance: -cases[i].position.y,
                straight_below: cases[i].position.x == 0.0 && cases[i].normal == Vec3::Y,
                book: book[i][0],
                exact: exact[i][0],
                reference: reference[i][0],
                point: book[i + 1][0],
            })
            .collect();
        println!("rect light on a white Lambertian surface: exact and book vs the 32 × 32 reference,");
        println!("and a point light of the same intensity at the rectangle's centre");
        println!(
            "{:<44} {:>10} {:>10} {:>10} {:>10} {:>9} {:>9} {:>9}",
            "point", "reference", "exact", "book", "point", "exact/ref", "book/ref", "ref/point"
        );
        for s in &table {
            println!(
                "{:<44} {:>10.5} {:>10.5} {:>10.5} {:>10.5} {:>9.4} {:>9.4} {:>9.4}",
                s.name,
                s.reference,
                s.exact,
                s.book,
                s.point,
                s.exact / s.reference,
                s.book / s.reference,
                s.reference / s.point
            );
        }
        table
    })
}

#[test]
fn exact_rect_integral_matches_the_dense_reference() {
    let failures: Vec<String> = rect_agreement()
        .iter()
        .filter(|s| !within(s.exact, s.reference, 0.02))
        .map(|s| format!("{}: exact {} vs reference {}", s.name, s.exact, s.reference))
        .collect();
    assert!(failures.is_empty(), "the exact integral is off by more than 2 %:\n{}", failures.join("\n"));
}

#[test]
fn book_rect_approximation_is_within_a_factor_of_three_far_from_the_light() {
    let mut failures = Vec::new();
    for s in rect_agreement() {
        let ratio = s.book / s.reference;
        // The book's 6 points have no emitter cosine and sit on the edges, so they differ by
        // design; from 2 m on they are still within a factor of 3.
        if !s.book.is_finite() || (s.distance >= 2.0 && !(0.3..=3.0).contains(&ratio)) {
            failures.push(format!("{}: book {} / reference {} = {ratio:.4}", s.name, s.book, s.reference));
        }
    }
    assert!(failures.is_empty(), "the book's approximation is off by more than 3×:\n{}", failures.join("\n"));
}

#[test]
fn rect_light_far_below_matches_a_point_light_of_its_intensity() {
    // lit.wgsl: book, exact and reference "agree straight below a light"; 5 m below a 1 m
    // square all three are within 5 % of a point light of the same intensity.
    let mut failures = Vec::new();
    for s in rect_agreement().iter().filter(|s| s.straight_below && s.distance >= 5.0) {
        for (mode, value) in [("book", s.book), ("exact", s.exact), ("reference", s.reference)] {
            if !within(value, s.point, 0.05) {
                failures.push(format!(
                    "{}: {mode} {value} vs point light {} (ratio {:.4})",
                    s.name,
                    s.point,
                    value / s.point
                ));
            }
        }
    }
    assert!(failures.is_empty(), "the area light's intensity is off:\n{}", failures.join("\n"));
}

// ---------------------------------------------------------------------------------------------
// 4. White furnace: directional albedo (1/π) ∫ reflect_*(l) dω_l of white materials.

const FURNACE_KERNEL: &str = r#"
// x: roughness, y: view angle from the normal (radians).
@group(0) @binding(0) var<storage, read> furnace_configs: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read_write> row_sums: array<f32>;

// Cosine-weighted directions, and half vectors from Beckmann's and from GGX's distribution.
const STRATEGIES: u32 = 3u;

fn furnace_material(roughness: f32, metalness: f32) -> Material {
    return Material(vec3<f32>(1.0), 0.0, 1.0, 0.0, 1.0, roughness, metalness, 0.04, 0.0, 1.0);
}

// D(h) (n·h) per solid angle of h, from t = tan²θh: exactly the densities sampled below.
fn beckmann_density(t: f32, a2: f32) -> f32 {
    return exp(-t / a2) * pow(1.0 + t, 1.5) / (PI * a2);
}

fn ggx_density(t: f32, a2: f32) -> f32 {
    let s = a2 + t;
    return a2 * pow(1.0 + t, 1.5) / (PI * s * s);
}

struct FurnaceSample {
    l: vec3<f32>,
    h: vec3<f32>,
};

fn furnace_sample(strategy: u32, u: vec2<f32>, v: vec3<f32>, a2: f32) -> FurnaceSample {
    let phi = 2.0 * PI * u.y;
    let around = vec2<f32>(cos(phi), sin(phi));
    if strategy == 0u {
        let l = vec3<f32>(sqrt(1.0 - u.x) * around, sqrt(u.x));
        return FurnaceSample(l, normalize(l + v));
    }
    // Inverse CDFs in tan²θh.
    var t = a2 * u.x / (1.0 - u.x);
    if strategy == 1u {
        t = -a2 * log(1.0 - u.x);
    }
    let cos_h = inverseSqrt(1.0 + t);
    let h = vec3<f32>(sqrt(t) * cos_h * around, cos_h);
    return FurnaceSample(reflect(-v, h), h);
}

// The balance heuristic's sum of the three strategies' densities per solid angle of l.
fn furnace_density(s: FurnaceSample, v: vec3<f32>, a2: f32) -> f32 {
    let t = dot(s.h.xy, s.h.xy) / (s.h.z * s.h.z);
    // dω_h / dω_l = 1 / (4 v·h).
    return s.l.z / PI + (beckmann_density(t, a2) + ggx_density(t, a2)) / (4.0 * dot(v, s.h));
}

// Invocation: config, strategy, grid row; it sums reflect / density along the row, per column
// of the table (COLUMNS in brdf.rs).
@compute @workgroup_size(WORKGROUP_SIZE)
fn furnace(@builtin(global_invocation_id) id: vec3<u32>) {
    let rows = STRATEGIES * FURNACE_GRID;
    if id.x >= arrayLength(&furnace_configs) * rows {
        return;
    }
    let config = furnace_configs[id.x / rows];
    let strategy = (id.x / FURNACE_GRID) % STRATEGIES;
    let row = id.x % FURNACE_GRID;
    let n = vec3<f32>(0.0, 0.0, 1.0);
    let v = vec3<f32>(sin(config.y), 0.0, cos(config.y));
    let metal = furnace_material(config.x, 1.0);
    let dielectric = furnace_material(config.x, 0.0);
    let alpha = slope_alpha(metal);
    let a2 = alpha * alpha;
    var oren_nayar_rough = dielectric;
    oren_nayar_rough.sigma = FURNACE_SIGMAS.x;
    var oren_nayar_roughest = dielectric;
    oren_nayar_roughest.sigma = FURNACE_SIGMAS.y;
    var minnaert_soft = dielectric;
    minnaert_soft.minnaert_k = FURNACE_KS.x;
    var minnaert_dark = dielectric;
    minnaert_dark.minnaert_k = FURNACE_KS.y;
    var sums = array<f32, FURNACE_COLUMNS>();
    for (var column = 0u; column < FURNACE_GRID; column++) {
        let u = (vec2<f32>(f32(row), f32(column)) + 0.5) / f32(FURNACE_GRID);
        let s = furnace_sample(strategy, u, v, a2);
        if s.l.z <= 0.0 {
            continue;
        }
        let weight = 1.0 / furnace_density(s, v, a2);
        let l = s.l;
        var values = array<f32, FURNACE_COLUMNS>(
            reflect_cook_torrance(n, l, v, metal).r,
            reflect_cook_torrance(n, l, v, dielectric).r,
            reflect_ggx(n, l, v, metal).r,
            reflect_ggx(n, l, v, dielectric).r,
            reflect_phong(n, l, v, dielectric).r,
            reflect_oren_nayar(n, l, v, oren_nayar_rough).r,
            reflect_oren_nayar(n, l, v, oren_nayar_roughest).r,
            reflect_minnaert(n, l, v, minnaert_soft).r,
            reflect_minnaert(n, l, v, minnaert_dark).r,
        );
        for (var c = 0u; c < FURNACE_COLUMNS; c++) {
            sums[c] += values[c] * weight;
        }
    }
    for (var c = 0u; c < FURNACE_COLUMNS; c++) {
        row_sums[id.x * FURNACE_COLUMNS + c] = sums[c];
    }
}
"#;

/// Grid cells per side, per strategy.
const FURNACE_GRID: usize = 256;
const COLUMNS: [&str; 9] =
    ["CT metal", "CT diel.", "GGX metal", "GGX diel.", "Lambert", "ON σ=0.3", "ON σ=π/2", "Minn K=.5", "Minn K=2"];
const CT_METAL: usize = 0;
const CT_DIELECTRIC: usize = 1;
const GGX_METAL: usize = 2;
const GGX_DIELECTRIC: usize = 3;
const LAMBERT: usize = 4;
/// Oren-Nayar's σ and Minnaert's K of columns 5–8, as the kernel sets them.
const OREN_NAYAR_SIGMA: [(usize, f64); 2] = [(5, 0.3), (6, std::f64::consts::FRAC_PI_2)];
const MINNAERT_K: [(usize, f64); 2] = [(7, 0.5), (8, 2.0)];
const VIEW_DEGREES: [f32; 5] = [0.0, 30.0, 60.0, 80.0, 89.0];

/// How far the integrator may miss the closed forms of Lambert, Minnaert and Oren-Nayar seen
/// along the normal; it meets them within 0.1 % on lavapipe.
const INTEGRATOR_ERROR: f64 = 0.01;
/// How far above 1 an albedo may come out: ten times the integrator's measured error, for fp32
/// rounding in a BRDF evaluated on the GPU. It does not cover a BRDF whose fp32 evaluation is
/// biased, which is what it is there to catch.
const ALBEDO_TOLERANCE: f64 = 0.01;

struct FurnaceRow {
    roughness: f32,
    view_degrees: f32,
    albedo: [f64; COLUMNS.len()],
}

fn furnace_roughness() -> [f32; 6] {
    [min_roughness(), 0.1, 0.3, 0.5, 0.8, 1.0]
}

/// Albedos of every column at every roughness and view angle, from a 256² grid per strategy
/// combined with the balance heuristic (the lobe at the roughness floor is far narrower than any
/// uniform grid cell, so it is sampled through its own distribution).
fn furnace_table() -> &'static [FurnaceRow] {
    static TABLE: OnceLock<Vec<FurnaceRow>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let gpu = open_gpu();
        let mut configs = Vec::new();
        let mut bytes = Vec::new();
        for roughness in furnace_roughness() {
            for view_degrees in VIEW_DEGREES {
                configs.push((roughness, view_degrees));
                push_vec4(&mut bytes, [roughness, view_degrees.to_radians(), 0.0, 0.0]);
            }
        }
        let rows_per_config = 3 * FURNACE_GRID;
        let invocations = configs.len() * rows_per_config;
        let [(_, s0), (_, s1)] = OREN_NAYAR_SIGMA;
        let [(_, k0), (_, k1)] = MINNAERT_K;
        let kernel = compose_kernel(
            &format!(
                "const FURNACE_GRID: u32 = {FURNACE_GRID}u;\nconst FURNACE_COLUMNS: u32 = {}u;\n\
             const FURNACE_SIGMAS = vec2<f32>({s0}, {s1});\nconst FURNACE_KS = vec2<f32>({k0}, {k1});\n\
             #import lighting.wgsl\n{FURNACE_KERNEL}",
                COLUMNS.len()
            ),
            &[],
            &[],
        );
        let sums = dispatch(&gpu, &kernel, "furnace", None, &[&bytes], invocations * COLUMNS.len(), invocations as u32);
        let cells = (FURNACE_GRID * FURNACE_GRID) as f64;
        let table: Vec<FurnaceRow> = configs
            .iter()
            .zip(sums.chunks_exact(rows_per_config * COLUMNS.len()))
            .map(|(&(roughness, view_degrees), rows)| {
                let mut albedo = [0.0; COLUMNS.len()];
                for row in rows.chunks_exact(COLUMNS.len()) {
                    for (total, value) in albedo.iter_mut().zip(row) {
                        *total += *value as f64 / (cells * std::f64::consts::PI);
                    }
                }
                FurnaceRow { roughness, view_degrees, albedo }
            })
            .collect();
        println!("white furnace: directional albedo (1/π)∫ reflect dω, {FURNACE_GRID}² cells × 3 strategies");
        print!("{:>9} {:>5}", "roughness", "θv");
        COLUMNS.iter().for_each(|c| print!(" {c:>9}"));
        println!();
        for row in &table {
            print!("{:>9.3} {:>4}°", row.roughness, row.view_degrees);
            row.albedo.iter().for_each(|a| print!(" {a:>9.4}"));
            println!();
        }
        table
    })
}

/// Every albedo of `columns` that is not finite or exceeds 1 + ALBEDO_TOLERANCE.
fn energy_gains(columns: &[usize]) -> Vec<String> {
    let mut failures = Vec::new();
    for row in furnace_table() {
        for &column in columns {
            let albedo = row.albedo[column];
            if !(albedo.is_finite() && albedo <= 1.0 + ALBEDO_TOLERANCE) {
                failures.push(format!(
                    "{} at roughness {} and θv {}°: albedo {albedo:.5}",
                    COLUMNS[column], row.roughness, row.view_degrees
                ));
            }
        }
    }
    failures
}

/// Oren-Nayar's A = 1 − σ²/(2(σ² + 0.33)): its albedo seen along the normal, where tan β = 0.
fn oren_nayar_a(sigma: f64) -> f64 {
    1.0 - 0.5 * sigma * sigma / (sigma * sigma + 0.33)
}

#[test]
fn furnace_integrator_reproduces_closed_forms() {
    let mut failures = Vec::new();
    for row in furnace_table() {
        let cos_view = (row.view_degrees as f64).to_radians().cos().max(1e-3);
        // Minnaert: (1/π)∫ (n·l)^K (n·v)^(K−1) dω = 2 (n·v)^(K−1) / (K + 1); Lambert is K = 1.
        let mut closed_forms = vec![(LAMBERT, 1.0)];
        closed_forms.extend(MINNAERT_K.map(|(column, k)| (column, 2.0 * cos_view.powf(k - 1.0) / (k + 1.0))));
        if row.view_degrees == 0.0 {
            closed_forms.extend(OREN_NAYAR_SIGMA.map(|(column, sigma)| (column, oren_nayar_a(sigma))));
        }
        for (column, expected) in closed_forms {
            let albedo = row.albedo[column];
            if !within(albedo, expected, INTEGRATOR_ERROR) {
                failures.push(format!(
                    "{} at roughness {} and θv {}°: {albedo:.5}, closed form {expected:.5}",
                    COLUMNS[column], row.roughness, row.view_degrees
                ));
            }
        }
        for (column, name) in COLUMNS.iter().enumerate() {
            if !row.albedo[column].is_finite() {
                failures
                    .push(format!("{name} at roughness {} and θv {}°: not finite", row.roughness, row.view_degrees));
            }
        }
    }
    assert!(failures.is_empty(), "the furnace integrator is off:\n{}", failures.join("\n"));
}

#[test]
fn white_furnace_metals_reflect_at_most_the_light_received() {
    let failures = energy_gains(&[CT_METAL, GGX_METAL]);
    assert!(failures.is_empty(), "white metals (F ≡ 1) create energy:\n{}", failures.join("\n"));
}

#[test]
fn white_furnace_dielectrics_reflect_at_most_the_light_received() {
    let failures = energy_gains(&[CT_DIELECTRIC, GGX_DIELECTRIC]);
    assert!(failures.is_empty(), "white dielectrics (f0 0.04) create energy:\n{}", failures.join("\n"));
}

const SRGB_KERNEL: &str = r#"
#import tone_curves.wgsl

@group(0) @binding(0) var<storage, read> linear: array<f32>;
@group(0) @binding(1) var<storage, read_write> encoded: array<f32>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn srgb(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x < arrayLength(&linear) {
        encoded[id.x] = srgb_encode(vec3<f32>(linear[id.x])).x;
    }
}
"#;

/// tone_curves.wgsl fits the sRGB curve with square roots instead of `pow` (twice as fast on
/// llvmpipe): on the GPU it stays within 0.05 of an 8-bit step of IEC 61966-2-1 everywhere in
/// 0…1, so at most a value rounding on a half step moves by one.
#[test]
fn the_fitted_srgb_encoding_is_within_a_twentieth_of_a_step() {
    let gpu = open_gpu();
    let samples = 1 << 16;
    let inputs: Vec<f32> = (0..=samples).map(|i| i as f32 / samples as f32).collect();
    let bytes: Vec<u8> = inputs.iter().flat_map(|x| x.to_le_bytes()).collect();
    let kernel = compose_kernel(SRGB_KERNEL, &[], &[]);
    let encoded = dispatch(&gpu, &kernel, "srgb", None, &[&bytes], inputs.len(), inputs.len() as u32);
    let exact = |c: f64| if c <= 0.003_130_8 { 12.92 * c } else { 1.055 * c.powf(1.0 / 2.4) - 0.055 };
    let (worst, at) = inputs
        .iter()
        .zip(&encoded)
        .map(|(&c, &e)| ((e as f64 - exact(c as f64)).abs() * 255.0, c))
        .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a });
    assert!(worst < 0.05, "{worst} of a step off at {at}");
    assert!(encoded.windows(2).all(|w| w[1] >= w[0]), "the fit is monotonic");
    assert_eq!(encoded[0], 0.0, "black stays black");
}
