//! The glTF loader on small hand-built models: hierarchy transforms, each container and URI
//! kind, hostile files that must fail with an error naming the element at fault, and random
//! corruptions of a valid GLB that must never panic.

use std::path::{Path, PathBuf};

use glam::{Vec2, Vec3};
use nvmc_scene::model::{
    CarModel, DEFAULT_SAMPLER, EMBEDDED_IMAGE, ModelError, SamplerInfo, TexelFilter, TextureRef, Wrap, load_model,
};
use serde_json::{Value, json};

/// One triangle on the plane x + y + z = 1, counter-clockwise seen from the (1, 1, 1) side.
const TRIANGLE: [Vec3; 3] = [Vec3::X, Vec3::Y, Vec3::Z];
const TRIANGLE_UVS: [Vec2; 3] = [Vec2::ZERO, Vec2::X, Vec2::Y];

/// Where the sample's views start in its buffer: positions, normals, UVs, then u16 indices.
const POSITIONS_OFFSET: usize = 0;
const INDICES_OFFSET: usize = 96;
const SAMPLE_BUFFER_BYTES: usize = 104;

const PARENT_TRANSLATION: Vec3 = Vec3::new(1.0, 2.0, 3.0);
const CHILD_SCALE: Vec3 = Vec3::new(2.0, 1.0, 1.0);

/// The sample's buffer: the triangle's positions, normals (all the face normal), UVs and indices.
fn sample_bin() -> Vec<u8> {
    let mut bin = Vec::new();
    let face_normal = Vec3::ONE.normalize();
    for value in TRIANGLE.iter().flat_map(|p| p.to_array()) {
        bin.extend_from_slice(&value.to_le_bytes());
    }
    for value in [face_normal; 3].iter().flat_map(|n| n.to_array()) {
        bin.extend_from_slice(&value.to_le_bytes());
    }
    for value in TRIANGLE_UVS.iter().flat_map(|uv| uv.to_array()) {
        bin.extend_from_slice(&value.to_le_bytes());
    }
    assert_eq!(bin.len(), INDICES_OFFSET);
    for index in [0u16, 1, 2] {
        bin.extend_from_slice(&index.to_le_bytes());
    }
    bin.resize(SAMPLE_BUFFER_BYTES, 0);
    bin
}

/// A two-node model: the parent "body" (translated) draws the triangle without normals, UVs or
/// indices; its child "wheel" (non-uniformly scaled) draws it with all three. `buffer_uri` is
/// the buffer's URI, or `None` for a GLB's BIN chunk.
fn sample_json(buffer_uri: Option<&str>) -> Value {
    let mut buffer = json!({ "byteLength": SAMPLE_BUFFER_BYTES });
    if let Some(uri) = buffer_uri {
        buffer["uri"] = json!(uri);
    }
    let vec3_accessor = |view: usize| {
        json!({ "bufferView": view, "componentType": 5126, "count": 3, "type": "VEC3",
                "min": [0.0, 0.0, 0.0], "max": [1.0, 1.0, 1.0] })
    };
    json!({
        "asset": { "version": "2.0" },
        "scene": 0,
        "scenes": [{ "nodes": [0] }],
        "nodes": [
            { "name": "body", "mesh": 0, "translation": PARENT_TRANSLATION.to_array(), "children": [1] },
            { "name": "wheel", "mesh": 1, "scale": CHILD_SCALE.to_array() }
        ],
        "meshes": [
            { "primitives": [{ "attributes": { "POSITION": 0 }, "material": 0 }] },
            { "primitives": [{ "attributes": { "POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2 },
                               "indices": 3, "material": 1 }] }
        ],
        "materials": [
            { "name": "paint",
              "pbrMetallicRoughness": { "baseColorFactor": [0.8, 0.1, 0.1, 1.0],
                                        "metallicFactor": 0.5, "roughnessFactor": 0.3 } },
            { "name": "rubber" }
        ],
        "accessors": [
            vec3_accessor(0),
            vec3_accessor(1),
            { "bufferView": 2, "componentType": 5126, "count": 3, "type": "VEC2" },
            { "bufferView": 3, "componentType": 5123, "count": 3, "type": "SCALAR" }
        ],
        "bufferViews": [
            { "buffer": 0, "byteOffset": POSITIONS_OFFSET, "byteLength": 36 },
            { "buffer": 0, "byteOffset": 36, "byteLength": 36 },
            { "buffer": 0, "byteOffset": 72, "byteLength": 24 },
            { "buffer": 0, "byteOffset": INDICES_OFFSET, "byteLength": 6 }
        ],
        "buffers": [buffer]
    })
}

/// A fresh, empty folder for one test, removed when the test ends.
struct TestDir(PathBuf);

impl std::ops::Deref for TestDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for TestDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn test_dir(name: &str) -> TestDir {
    let dir = std::env::temp_dir().join(format!("nvmc-model-test-{}-{name}", std::process::id()));
    if dir.exists() {
        std::fs::remove_dir_all(&dir).expect("clear the test folder");
    }
    std::fs::create_dir_all(&dir).expect("create the test folder");
    TestDir(dir)
}

fn write(path: &Path, bytes: &[u8]) {
    if let Some(parent) = path.parent() {
        std::fs::create_dir_all(parent).expect("create the parent folder");
    }
    std::fs::write(path, bytes).expect("write a test file");
}

/// Writes `model.gltf` with `json` and, when given, `model.bin`.
fn write_gltf(dir: &Path, json: &Value, bin: Option<&[u8]>) -> PathBuf {
    let path = dir.join("model.gltf");
    write(&path, json.to_string().as_bytes());
    if let Some(bin) = bin {
        write(&dir.join("model.bin"), bin);
    }
    path
}

/// A GLB file (glTF §4.4): header, JSON chunk padded with spaces, BIN chunk padded with zeros.
fn glb_bytes(json: &Value, bin: &[u8]) -> Vec<u8> {
    let mut json_chunk = json.to_string().into_bytes();
    json_chunk.resize(json_chunk.len().next_multiple_of(4), b' ');
    let mut bin_chunk = bin.to_vec();
    bin_chunk.resize(bin_chunk.len().next_multiple_of(4), 0);
    let total = 12 + 8 + json_chunk.len() + 8 + bin_chunk.len();
    let mut glb = Vec::with_capacity(total);
    glb.extend_from_slice(b"glTF");
    glb.extend_from_slice(&2u32.to_le_bytes());
    glb.extend_from_slice(&(total as u32).to_le_bytes());
    for (kind, chunk) in [(0x4E4F_534Au32, &json_chunk), (0x004E_4942, &bin_chunk)] {
        glb.extend_from_slice(&(chunk.len() as u32).to_le_bytes());
        glb.extend_from_slice(&kind.to_le_bytes());
        glb.extend_from_slice(chunk);
    }
    glb
}

fn sample_glb() -> Vec<u8> {
    glb_bytes(&sample_json(None), &sample_bin())
}

fn base64(bytes: &[u8]) -> String {
    const DIGITS: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut text = String::new();
    for group in bytes.chunks(3) {
        let bits = group.iter().enumerate().fold(0u32, |bits, (i, &byte)| bits | u32::from(byte) << (16 - 8 * i));
        for digit in 0..4 {
            let value = if digit <= group.len() { DIGITS[(bits >> (18 - 6 * digit) & 63) as usize] } else { b'=' };
            text.push(value as char);
        }
    }
    text
}

fn assert_close(actual: Vec3, expected: Vec3) {
    assert!(actual.abs_diff_eq(expected, 1e-5), "{actual} != {expected}");
}

/// Checks everything the sample should load as, whatever container it came in.
fn check_sample(model: &CarModel) {
    let names: Vec<&str> = model.parts.iter().map(|part| part.name.as_str()).collect();
    assert_eq!(names, ["body", "wheel"]);
    assert_eq!(model.materials.len(), 2);
    let paint = &model.materials[0];
    assert_eq!(
        (paint.name.as_str(), paint.base_color, paint.metallic, paint.roughness),
        ("paint", [0.8, 0.1, 0.1, 1.0], 0.5, 0.3)
    );
    let rubber = &model.materials[1];
    assert_eq!((rubber.base_color, rubber.metallic, rubber.roughness), ([1.0; 4], 1.0, 1.0), "glTF defaults");

    let (body, wheel) = (&model.parts[0], &model.parts[1]);
    assert_eq!((body.material, wheel.material), (0, 1));

    // The parent: translated; no indices, so sequential ones; no UVs, so zeros; no normals, so
    // computed from the face.
    assert_eq!(body.mesh.indices, [0, 1, 2]);
    for (&actual, corner) in body.mesh.positions.iter().zip(TRIANGLE) {
        assert_close(actual, corner + PARENT_TRANSLATION);
    }
    assert_eq!(body.mesh.uvs, [Vec2::ZERO; 3]);
    for &normal in &body.mesh.normals {
        assert_close(normal, Vec3::ONE.normalize());
    }

    // The child: scaled, then translated by its parent. Its normals go through the inverse
    // transpose, (1/sx, 1/sy, 1/sz), which keeps them perpendicular to the stretched face; the
    // scale itself would tilt them the wrong way.
    for (&actual, corner) in wheel.mesh.positions.iter().zip(TRIANGLE) {
        assert_close(actual, corner * CHILD_SCALE + PARENT_TRANSLATION);
    }
    let inverse_transpose_normal = (Vec3::ONE / CHILD_SCALE).normalize();
    let p = &wheel.mesh.positions;
    assert_close((p[1] - p[0]).cross(p[2] - p[0]).normalize(), inverse_transpose_normal);
    for &normal in &wheel.mesh.normals {
        assert_close(normal, inverse_transpose_normal);
    }
    assert_eq!(wheel.mesh.uvs, TRIANGLE_UVS);
    assert_eq!(wheel.mesh.indices, [0, 1, 2]);
}

#[test]
fn hierarchy_applies_translation_and_non_uniform_scale() {
    let dir = test_dir("hierarchy");
    let model = load_model(&write_gltf(&dir, &sample_json(Some("model.bin")), Some(&sample_bin()))).expect("loads");
    check_sample(&model);
}

#[test]
fn glb_loads_the_same_model() {
    let dir = test_dir("glb");
    let path = dir.join("model.glb");
    write(&path, &sample_glb());
    check_sample(&load_model(&path).expect("loads"));
}

/// A PNG of 3 × 2 texels, the top-left one red and the rest blue.
fn sample_png() -> Vec<u8> {
    let image = image::RgbaImage::from_fn(3, 2, |x, y| {
        if (x, y) == (0, 0) { image::Rgba([255, 0, 0, 255]) } else { image::Rgba([0, 0, 255, 128]) }
    });
    let mut bytes = std::io::Cursor::new(Vec::new());
    image.write_to(&mut bytes, image::ImageFormat::Png).expect("encodes");
    bytes.into_inner()
}

fn check_sample_image(model: &CarModel, index: usize, source: &str) {
    let image = &model.images[index];
    assert_eq!(image.source, source);
    assert_eq!((image.texels.width, image.texels.height), (3, 2));
    assert_eq!(&image.texels.rgba[..4], &[255, 0, 0, 255], "rows from the top, as stored");
}

#[test]
fn data_uri_buffer_and_embedded_image() {
    let dir = test_dir("data-uri");
    let mut json = sample_json(Some(&format!("data:application/octet-stream;base64,{}", base64(&sample_bin()))));
    // The image in a buffer view of a second buffer.
    let png = sample_png();
    let uri = format!("data:application/octet-stream;base64,{}", base64(&png));
    json["buffers"].as_array_mut().expect("buffers").push(json!({ "byteLength": png.len(), "uri": uri }));
    json["bufferViews"].as_array_mut().expect("views").push(json!({ "buffer": 1, "byteLength": png.len() }));
    json["images"] = json!([{ "bufferView": 4, "mimeType": "image/png" }, { "uri": format!("data:image/png;base64,{}", base64(&png)) }]);
    json["textures"] = json!([{ "source": 0 }, { "source": 1 }]);
    json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = json!({ "index": 1 });
    let model = load_model(&write_gltf(&dir, &json, None)).expect("loads");
    check_sample(&model);
    check_sample_image(&model, 0, EMBEDDED_IMAGE);
    check_sample_image(&model, 1, EMBEDDED_IMAGE);
    let map = model.materials[0].base_color_map.expect("a base colour map");
    assert_eq!((map.image, map.tex_coord, map.sampler), (1, 0, DEFAULT_SAMPLER));
}

#[test]
fn external_buffer_and_texture_in_subfolders() {
    let dir = test_dir("external");
    let mut json = sample_json(Some("data/car%20part.bin"));
    write(&dir.join("data/car part.bin"), &sample_bin());
    write(&dir.join("textures/paint.png"), &sample_png());
    json["images"] = json!([{ "uri": "textures/paint.png" }]);
    json["textures"] = json!([{ "source": 0 }]);
    json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = json!({ "index": 0 });
    let model = load_model(&write_gltf(&dir, &json, None)).expect("loads");
    check_sample(&model);
    check_sample_image(&model, 0, "textures/paint.png");
    assert_eq!(model.materials[0].base_color_map.map(|m| m.image), Some(0));
    assert_eq!(model.materials[1].base_color_map, None);
}

/// Every map of a metallic-roughness material, with its texture coordinate set and sampler.
#[test]
fn every_material_map_with_its_sampler_and_uv_set() {
    let dir = test_dir("maps");
    let mut json = sample_json(Some("model.bin"));
    write(&dir.join("paint.png"), &sample_png());
    json["images"] = json!([{ "uri": "paint.png" }]);
    // wrapS clamp, wrapT mirrored; magnify nearest, minify linear between the nearest two levels.
    json["samplers"] = json!([{ "wrapS": 33071, "wrapT": 33648, "magFilter": 9728, "minFilter": 9986 }]);
    json["textures"] = json!([{ "source": 0, "sampler": 0 }, { "source": 0 }]);
    let material = &mut json["materials"][0];
    material["pbrMetallicRoughness"]["baseColorTexture"] = json!({ "index": 0, "texCoord": 1 });
    material["pbrMetallicRoughness"]["metallicRoughnessTexture"] = json!({ "index": 1 });
    material["normalTexture"] = json!({ "index": 1, "scale": 0.5 });
    material["emissiveTexture"] = json!({ "index": 0 });
    material["emissiveFactor"] = json!([1.0, 0.5, 0.0]);
    json["meshes"][0]["primitives"][0]["attributes"]["TEXCOORD_1"] = json!(2);
    let model = load_model(&write_gltf(&dir, &json, Some(&sample_bin()))).expect("loads");
    assert_eq!(model.parts[0].mesh.uvs1, TRIANGLE_UVS, "the second set, read");
    assert!(model.parts[1].mesh.uvs1.is_empty(), "absent where the file has none");
    let m = &model.materials[0];
    let sampler = SamplerInfo {
        wrap: [Wrap::ClampToEdge, Wrap::MirroredRepeat],
        magnify: Some(TexelFilter::Nearest),
        minify: Some(TexelFilter::Nearest),
        between_levels: Some(TexelFilter::Linear),
    };
    assert_eq!(m.base_color_map, Some(TextureRef { image: 0, tex_coord: 1, sampler }));
    assert_eq!(m.metallic_roughness_map, Some(TextureRef { image: 0, tex_coord: 0, sampler: DEFAULT_SAMPLER }));
    assert_eq!((m.normal_map.map(|n| n.image), m.normal_scale), (Some(0), 0.5));
    assert_eq!((m.emissive_map.map(|e| e.sampler), m.emissive), (Some(sampler), [1.0, 0.5, 0.0]));
    assert_eq!(model.images.len(), 1, "one image, read once");
}

/// Maps read the first two uv sets only, and a set a material reads must be there.
#[test]
fn uv_sets_a_material_reads_must_exist_and_be_the_first_two() {
    let read_by_paint = |set: u32| {
        move |json: &mut Value, _: &mut Vec<u8>| {
            json["images"] = json!([{ "uri": format!("data:image/png;base64,{}", base64(&sample_png())) }]);
            json["textures"] = json!([{ "source": 0 }]);
            json["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = json!({ "index": 0, "texCoord": set });
        }
    };
    let error = expect_gltf_error(
        "third-uv-set",
        read_by_paint(2),
        "materials[0].pbrMetallicRoughness.baseColorTexture.texCoord",
    );
    assert!(error.message.contains("set 2"), "{error}");
    let dir = test_dir("missing-uv-set");
    let mut json = sample_json(Some("model.bin"));
    read_by_paint(1)(&mut json, &mut Vec::new());
    let error =
        expect_error(&write_gltf(&dir, &json, Some(&sample_bin())), "meshes[0].primitives[0].attributes.TEXCOORD_1");
    assert!(error.message.contains("material 0"), "{error}");
}

/// The file's tangents, moved by the node's transform with their handedness kept, and checked:
/// w must be ±1 (glTF 2.0 §3.7.2.1).
#[test]
fn tangents_are_read_moved_by_their_node_and_checked() {
    let with_tangents = |w: f32| {
        move |json: &mut Value, bin: &mut Vec<u8>| {
            // Along +u of the triangle's uvs: from X (u 0) to Y (u 1).
            let tangent = Vec3::new(-1.0, 1.0, 0.0).normalize().extend(w);
            let offset = bin.len();
            for value in [tangent; 3].iter().flat_map(|t| t.to_array()) {
                bin.extend_from_slice(&value.to_le_bytes());
            }
            json["buffers"][0]["byteLength"] = json!(bin.len());
            json["bufferViews"]
                .as_array_mut()
                .expect("views")
                .push(json!({ "buffer": 0, "byteOffset": offset, "byteLength": 48 }));
            json["accessors"]
                .as_array_mut()
                .expect("accessors")
                .push(json!({ "bufferView": 4, "componentType": 5126, "count": 3, "type": "VEC4" }));
            json["meshes"][1]["primitives"][0]["attributes"]["TANGENT"] = json!(4);
        }
    };
    let dir = test_dir("tangents");
    let (mut json, mut bin) = (sample_json(Some("model.bin")), sample_bin());
    with_tangents(-1.0)(&mut json, &mut bin);
    let model = load_model(&write_gltf(&dir, &json, Some(&bin))).expect("loads");
    let wheel = &model.parts[1].mesh;
    // The wheel is scaled by (2, 1, 1): the tangent's x doubles before it is made unit again.
    let moved = Vec3::new(-2.0, 1.0, 0.0).normalize();
    for t in &wheel.tangents {
        assert_close(t.truncate(), moved);
        assert_eq!(t.w, -1.0, "the handedness is kept");
    }
    assert_eq!(wheel.tangents.len(), 3);
    assert!(model.parts[0].mesh.tangents.is_empty());
    let error = expect_gltf_error("bad-tangent", with_tangents(0.5), "meshes[1].primitives[0].attributes.TANGENT");
    assert!(error.message.contains("tangent 0"), "{error}");
}

/// An image that is not a PNG or JPEG, or is cut short, is an error naming the image (the limits
/// of `texture::decode` on sizes and memory are tested in textures.rs).
#[test]
fn hostile_images_are_rejected_naming_them() {
    let dir = test_dir("hostile-image");
    let mut json = sample_json(Some("model.bin"));
    write(&dir.join("paint.png"), b"<svg>not a png</svg>");
    json["images"] = json!([{ "uri": "paint.png" }]);
    let path = write_gltf(&dir, &json, Some(&sample_bin()));
    let error = expect_error(&path, "images[0]");
    assert!(error.message.contains("format"), "{error}");
    let png = sample_png();
    write(&dir.join("paint.png"), &png[..png.len() / 2]);
    let error = expect_error(&path, "images[0]");
    assert!(!error.message.contains('\n'), "{error}");
}

#[test]
fn mirroring_flips_the_winding() {
    let dir = test_dir("mirror");
    let mut json = sample_json(Some("model.bin"));
    json["nodes"] = json!([{ "mesh": 1, "scale": [-1.0, 1.0, 1.0] }]);
    let model = load_model(&write_gltf(&dir, &json, Some(&sample_bin()))).expect("loads");
    let mesh = &model.parts[0].mesh;
    assert_eq!(mesh.indices, [0, 2, 1]);
    let p = &mesh.positions;
    let [a, b, c] = [0, 1, 2].map(|i| p[mesh.indices[i] as usize]);
    let front = (b - a).cross(c - a).normalize();
    assert_close(front, Vec3::new(-1.0, 1.0, 1.0).normalize());
    for &normal in &mesh.normals {
        assert_close(normal, front);
    }
    assert_eq!(model.parts[0].name, "nodes[0]", "unnamed nodes are named by their path");
}

#[test]
fn normalized_short_uvs() {
    let dir = test_dir("short-uvs");
    let (mut json, mut bin) = (sample_json(Some("model.bin")), sample_bin());
    json["accessors"][2]["componentType"] = json!(5123);
    json["accessors"][2]["normalized"] = json!(true);
    let shorts = TRIANGLE_UVS.iter().flat_map(|uv| uv.to_array()).map(|c| (c * f32::from(u16::MAX)) as u16);
    for (i, short) in shorts.enumerate() {
        bin[72 + 2 * i..][..2].copy_from_slice(&short.to_le_bytes());
    }
    let model = load_model(&write_gltf(&dir, &json, Some(&bin))).expect("loads");
    assert_eq!(model.parts[1].mesh.uvs, TRIANGLE_UVS);

    json["accessors"][2]["normalized"] = json!(false);
    expect_error(&write_gltf(&dir, &json, Some(&bin)), "meshes[1].primitives[0].attributes.TEXCOORD_0");
}

#[test]
fn primitive_without_material_gets_the_default() {
    let dir = test_dir("default-material");
    let mut json = sample_json(Some("model.bin"));
    json["meshes"][0]["primitives"][0].as_object_mut().expect("object").remove("material");
    let model = load_model(&write_gltf(&dir, &json, Some(&sample_bin()))).expect("loads");
    assert_eq!(model.materials.len(), 3);
    assert_eq!(model.parts[0].material, 2);
    assert_eq!(model.materials[2].name, "default");
}

/// Loads `path`, expecting an error whose field is `field`.
fn expect_error(path: &Path, field: &str) -> ModelError {
    let error = load_model(path).expect_err("a hostile file must be rejected");
    assert_eq!(error.field, field, "{error}");
    assert!(error.to_string().starts_with(&format!("{}: {field}: ", path.display())), "{error}");
    error
}

/// Writes the `.gltf` sample after `change` and expects an error at `field`.
fn expect_gltf_error(name: &str, change: impl FnOnce(&mut Value, &mut Vec<u8>), field: &str) -> ModelError {
    let dir = test_dir(name);
    let (mut json, mut bin) = (sample_json(Some("model.bin")), sample_bin());
    change(&mut json, &mut bin);
    expect_error(&write_gltf(&dir, &json, Some(&bin)), field)
}

fn expect_glb_error(name: &str, glb: &[u8], field: &str) -> ModelError {
    let dir = test_dir(name);
    let path = dir.join("model.glb");
    write(&path, glb);
    expect_error(&path, field)
}

#[test]
fn truncated_glb() {
    let glb = sample_glb();
    expect_glb_error("truncated", &glb[..glb.len() - 10], "header.length");
    expect_glb_error("truncated-header", &glb[..7], "header");
}

#[test]
fn wrong_glb_magic_and_version() {
    let mut glb = sample_glb();
    glb[..4].copy_from_slice(b"glTB");
    expect_glb_error("magic", &glb, "header.magic");
    let mut glb = sample_glb();
    glb[4] = 1;
    expect_glb_error("version", &glb, "header.version");
}

#[test]
fn json_chunk_longer_than_the_file() {
    let mut glb = sample_glb();
    glb[12..16].copy_from_slice(&0x7FFF_FFF0u32.to_le_bytes());
    let error = expect_glb_error("json-chunk", &glb, "chunks[0].chunkLength");
    assert!(error.message.contains("remain"), "{error}");
}

#[test]
fn bin_chunk_shorter_than_the_buffer() {
    let mut json = sample_json(None);
    json["buffers"][0]["byteLength"] = json!(SAMPLE_BUFFER_BYTES + 8);
    expect_glb_error("bin-chunk", &glb_bytes(&json, &sample_bin()), "buffers[0].byteLength");
}

#[test]
fn malformed_json() {
    let dir = test_dir("malformed");
    let path = dir.join("model.gltf");
    write(&path, b"{\"asset\": {\"version\": \"2.0\"},\n  \"nodes\": [");
    let error = load_model(&path).expect_err("rejected");
    assert_eq!(error.field, "2:12", "{error}");
}

#[test]
fn positions_of_the_wrong_type() {
    let error = expect_gltf_error(
        "vec2-positions",
        |json, _| json["accessors"][0]["type"] = json!("VEC2"),
        "meshes[0].primitives[0].attributes.POSITION",
    );
    assert!(error.message.contains("VEC3 float"), "{error}");
}

#[test]
fn indices_of_the_wrong_type() {
    expect_gltf_error(
        "float-indices",
        |json, _| {
            json["accessors"][3]["componentType"] = json!(5126);
            json["bufferViews"][3]["byteLength"] = json!(8);
        },
        "meshes[1].primitives[0].indices",
    );
}

#[test]
fn index_out_of_range() {
    let error = expect_gltf_error(
        "index-range",
        |_, bin| bin[INDICES_OFFSET + 2..INDICES_OFFSET + 4].copy_from_slice(&7u16.to_le_bytes()),
        "meshes[1].primitives[0].indices",
    );
    assert!(error.message.contains("index 1 is 7"), "{error}");
}

#[test]
fn accessor_past_its_view() {
    expect_gltf_error("count-stride", |json, _| json["accessors"][0]["count"] = json!(100), "accessors[0]");
    expect_gltf_error("stride", |json, _| json["bufferViews"][0]["byteStride"] = json!(16), "accessors[0]");
}

#[test]
fn view_past_its_buffer() {
    expect_gltf_error("view-range", |json, _| json["bufferViews"][3]["byteLength"] = json!(1000), "bufferViews[3]");
}

#[test]
fn huge_declared_buffer() {
    let error = expect_gltf_error(
        "huge-buffer",
        |json, _| json["buffers"][0]["byteLength"] = json!(1_000_000_000_000u64),
        "buffers[0].byteLength",
    );
    assert!(error.message.contains("limit"), "{error}");
}

#[test]
fn buffer_file_of_the_wrong_length() {
    expect_gltf_error("short-buffer", |_, bin| bin.truncate(100), "buffers[0].byteLength");
    expect_gltf_error("long-buffer", |_, bin| bin.extend_from_slice(&[0; 4]), "buffers[0].byteLength");
}

#[test]
fn buffer_uri_escaping_the_folder() {
    let dir = test_dir("escape");
    let model_dir = dir.join("model");
    // The file exists, so only the containment check can reject it.
    write(&dir.join("outside.bin"), &sample_bin());
    let path = write_gltf(&model_dir, &sample_json(Some("../outside.bin")), None);
    let error = expect_error(&path, "buffers[0].uri");
    assert!(error.message.contains("outside"), "{error}");
}

#[test]
fn absolute_buffer_uri() {
    let error =
        expect_gltf_error("absolute", |json, _| json["buffers"][0]["uri"] = json!("/etc/passwd"), "buffers[0].uri");
    assert!(error.message.contains("absolute"), "{error}");
    expect_gltf_error("scheme", |json, _| json["buffers"][0]["uri"] = json!("file:///etc/passwd"), "buffers[0].uri");
    expect_gltf_error("missing", |json, _| json["buffers"][0]["uri"] = json!("nowhere.bin"), "buffers[0].uri");
}

#[cfg(unix)]
#[test]
fn symlink_escaping_the_folder() {
    let dir = test_dir("symlink");
    let model_dir = dir.join("model");
    write(&dir.join("outside.bin"), &sample_bin());
    let path = write_gltf(&model_dir, &sample_json(Some("inside.bin")), None);
    std::os::unix::fs::symlink(dir.join("outside.bin"), model_dir.join("inside.bin")).expect("symlink");
    let error = expect_error(&path, "buffers[0].uri");
    assert!(error.message.contains("outside"), "{error}");
}

#[test]
fn image_uri_escaping_the_folder() {
    let dir = test_dir("image-escape");
    let model_dir = dir.join("model");
    write(&dir.join("secret.png"), b"secret");
    let mut json = sample_json(Some("model.bin"));
    json["images"] = json!([{ "uri": "textures/../../secret.png" }]);
    let path = write_gltf(&model_dir, &json, Some(&sample_bin()));
    std::fs::create_dir_all(model_dir.join("textures")).expect("create textures");
    expect_error(&path, "images[0].uri");
}

#[test]
fn image_without_a_source() {
    expect_gltf_error("image-source", |json, _| json["images"] = json!([{ "mimeType": "image/png" }]), "images[0]");
}

#[test]
fn nan_position() {
    let error = expect_gltf_error(
        "nan",
        |_, bin| bin[POSITIONS_OFFSET + 16..POSITIONS_OFFSET + 20].copy_from_slice(&f32::NAN.to_le_bytes()),
        "meshes[0].primitives[0].attributes.POSITION",
    );
    assert!(error.message.contains("position 1"), "{error}");
}

#[test]
fn lines_are_not_triangles() {
    expect_gltf_error(
        "lines",
        |json, _| json["meshes"][0]["primitives"][0]["mode"] = json!(1),
        "meshes[0].primitives[0].mode",
    );
}

#[test]
fn empty_scene() {
    expect_gltf_error("empty-scene", |json, _| json["scenes"][0]["nodes"] = json!([]), "scenes[0]");
}

#[test]
fn node_cycle() {
    expect_gltf_error("cycle", |json, _| json["nodes"][1]["children"] = json!([0]), "nodes[0]");
}

#[test]
fn position_accessor_that_does_not_exist() {
    expect_gltf_error(
        "position-index",
        |json, _| json["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(99),
        "meshes[0].primitives[0].attributes.POSITION",
    );
}

#[test]
fn zero_scale_is_singular() {
    expect_gltf_error("zero-scale", |json, _| json["nodes"][1]["scale"] = json!([0.0, 1.0, 1.0]), "nodes[1]");
}

/// A tiny deterministic PRNG (xorshift64) so that failures reproduce.
struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    fn below(&mut self, bound: usize) -> usize {
        (self.next() % bound as u64) as usize
    }
}

#[test]
fn random_corruptions_never_panic() {
    let dir = test_dir("fuzz");
    let path = dir.join("model.glb");
    let valid = sample_glb();
    let mut random = XorShift(0x9E37_79B9_7F4A_7C15);
    let mut loaded = 0;
    for round in 0..2000 {
        let mut bytes = valid.clone();
        match round % 4 {
            // Flip a few bits anywhere.
            0 => {
                for _ in 0..1 + random.below(4) {
                    let at = random.below(bytes.len());
                    bytes[at] ^= 1 << random.below(8);
                }
            }
            // Cut the file short.
            1 => bytes.truncate(random.below(bytes.len())),
            // Change a digit of the JSON, which keeps it well-formed but moves an index or size.
            2 => {
                let digits: Vec<usize> = (0..bytes.len()).filter(|&i| bytes[i].is_ascii_digit()).collect();
                let at = digits[random.below(digits.len())];
                bytes[at] = b'0' + random.below(10) as u8;
            }
            // Overwrite an aligned word (a length, a chunk type, an index or a float).
            _ => {
                let at = random.below(bytes.len() / 4) * 4;
                let word = [0, u32::MAX, 0x7FFF_FFFF, random.next() as u32][random.below(4)];
                bytes[at..at + 4].copy_from_slice(&word.to_le_bytes());
            }
        }
        write(&path, &bytes);
        if load_model(&path).is_ok() {
            loaded += 1;
        }
    }
    println!("{loaded} of 2000 corrupted files still loaded");
}

#[test]
fn our_car_model_loads() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/car.glb");
    let model = load_model(&path).unwrap_or_else(|e| panic!("{e}"));
    // Its textures: a livery on the paint, a tread normal map with the file's tangents on the
    // tyres, lens patterns on the lamps; all three images embedded.
    let material = |name: &str| model.materials.iter().position(|m| m.name == name).expect(name);
    let (paint, tyres) = (material("body_paint"), material("tyre_rubber"));
    assert!(model.materials[paint].base_color_map.is_some());
    assert!(model.materials[tyres].normal_map.is_some());
    for lamp in ["headlight", "tail_light"] {
        assert!(model.materials[material(lamp)].emissive_map.is_some(), "{lamp}");
    }
    assert!(model.images.iter().all(|image| image.source == EMBEDDED_IMAGE) && model.images.len() == 3);
    for part in model.parts.iter().filter(|p| p.material == tyres) {
        assert_eq!(part.mesh.tangents.len(), part.mesh.positions.len(), "{}", part.name);
    }
    assert!(model.materials.len() >= 4, "{} materials", model.materials.len());
    assert!(model.parts.len() >= 5, "{} parts", model.parts.len());
    let positions = model.parts.iter().flat_map(|part| &part.mesh.positions);
    let (min, max) = positions.fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(min, max), &p| (min.min(p), max.max(p)));
    let size = max - min;
    println!("{} parts, {} materials, size {size}, bottom at y = {}", model.parts.len(), model.materials.len(), min.y);
    assert!((3.0..=5.0).contains(&size.z), "length along z {}", size.z);
    assert!((1.5..=2.5).contains(&size.x), "width {}", size.x);
    assert!(min.y.abs() < 0.1, "bottom at y = {}", min.y);
}
