//! A glTF 2.0 loader for car models (`.glb`, or `.gltf` with external or `data:` buffers) that
//! treats every file as hostile: sizes are bounded before anything is allocated, every accessor
//! is checked against its buffer view and buffer, external files must lie inside the model's
//! folder, and every problem is a [`ModelError`] naming the glTF element at fault, never a panic.
//!
//! The `gltf` crate only parses and validates the JSON; we read files, resolve URIs, split the
//! GLB container and read accessors ourselves, so that each of those steps is bounded. Images
//! (PNG or JPEG, in a buffer view, a `data:` URI or a file inside the model's folder) are decoded
//! within `texture`'s limits and a budget for the whole model.

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use base64::Engine;
use base64::alphabet;
use base64::engine::{DecodePaddingMode, GeneralPurpose, GeneralPurposeConfig};
use glam::{Mat3, Mat4, Quat, Vec2, Vec3, Vec4};
use gltf::accessor::{DataType, Dimensions};
use gltf::json::mesh::Semantic as JsonSemantic;
use gltf::json::validation::Checked;
use gltf::mesh::{Mode, Semantic};
use gltf::{Accessor, Document, Node, Primitive};

use crate::mesh::Mesh;

/// Why a model file was rejected: `"{file}: {field}: {message}"`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{file}: {field}: {message}")]
pub struct ModelError {
    pub file: String,
    /// Where in the model: a glTF path like `meshes[0].primitives[1].indices` or `buffers[0].uri`,
    /// `header.magic` or `chunks[0].chunkLength` for the GLB container, `line:col` for JSON syntax.
    pub field: String,
    pub message: String,
}

impl ModelError {
    fn new(file: &str, field: impl Into<String>, message: impl Into<String>) -> Self {
        ModelError { file: file.to_owned(), field: field.into(), message: message.into() }
    }
}

/// How a texture repeats beyond 0..1 along one axis (a glTF sampler's `wrapS`, `wrapT`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Wrap {
    Repeat,
    ClampToEdge,
    MirroredRepeat,
}

/// Nearest or linear, between texels or between mip levels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TexelFilter {
    Nearest,
    Linear,
}

/// A glTF sampler: wrap modes (u, v) and the filters the file asks for, if it does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SamplerInfo {
    pub wrap: [Wrap; 2],
    pub magnify: Option<TexelFilter>,
    pub minify: Option<TexelFilter>,
    /// None: the file names no mipmap filter (or asks for none).
    pub between_levels: Option<TexelFilter>,
}

/// glTF's default sampler: repeat, filters up to the renderer.
pub const DEFAULT_SAMPLER: SamplerInfo =
    SamplerInfo { wrap: [Wrap::Repeat; 2], magnify: None, minify: None, between_levels: None };

/// Which image a material map reads, with which texture coordinates and sampler.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into [`CarModel::images`].
    pub image: usize,
    /// The `TEXCOORD_n` set.
    pub tex_coord: u32,
    pub sampler: SamplerInfo,
}

/// A metallic-roughness material (glTF §3.9.2); texture-less parts use the factors alone.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: String,
    /// Linear RGBA.
    pub base_color: [f32; 4],
    pub metallic: f32,
    pub roughness: f32,
    /// sRGB colour, times `base_color`.
    pub base_color_map: Option<TextureRef>,
    /// Roughness in green and metalness in blue, linear, times the factors.
    pub metallic_roughness_map: Option<TextureRef>,
    /// Tangent-space normals, x and y scaled by `normal_scale`.
    pub normal_map: Option<TextureRef>,
    pub normal_scale: f32,
    /// sRGB light given off, times `emissive`.
    pub emissive_map: Option<TextureRef>,
    /// Linear RGB.
    pub emissive: [f32; 3],
}

impl Material {
    /// The maps the material reads, in the order base colour, metallic-roughness, normal, emissive.
    pub fn maps(&self) -> impl Iterator<Item = &TextureRef> {
        [&self.base_color_map, &self.metallic_roughness_map, &self.normal_map, &self.emissive_map].into_iter().flatten()
    }

    /// A material of these factors and no maps.
    pub fn plain(name: &str, base_color: [f32; 4], metallic: f32, roughness: f32) -> Material {
        Material {
            name: name.to_owned(),
            base_color,
            metallic,
            roughness,
            base_color_map: None,
            metallic_roughness_map: None,
            normal_map: None,
            normal_scale: 1.0,
            emissive_map: None,
            emissive: [0.0; 3],
        }
    }
}

/// A decoded image of the model: 8-bit RGBA, rows from the top as stored.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelImage {
    /// Its path relative to the model's folder (percent-decoded), or [`EMBEDDED_IMAGE`].
    pub source: String,
    /// Shared with the drawables whose maps read it ([`MaterialMaps`]).
    pub texels: Arc<crate::texture::TexelImage>,
}

/// One map of a material as a drawable carries it: the image itself (shared, not copied), the
/// uv set and the sampler. glTF's uv origin is the image's top-left corner and its rows come top
/// first, so, unlike the world's surfaces, model images are used as stored.
#[derive(Clone, Debug, PartialEq)]
pub struct MapImage {
    pub image: Arc<crate::texture::TexelImage>,
    pub tex_coord: u32,
    pub sampler: SamplerInfo,
}

/// What a model material adds per fragment to its factors (glTF 2.0 §3.9): the maps it has,
/// the normal map's scale and the emissive factor.
#[derive(Clone, Debug, PartialEq)]
pub struct MaterialMaps {
    /// The material's name, which names its maps in panels.
    pub material: String,
    pub base_color: Option<MapImage>,
    /// The base colour map's mean in linear light (1 without a map). A drawable's material
    /// colour is the factor times this mean, what untextured views show; a textured draw
    /// multiplies that colour by texel / mean, which is the factor times the texel, so edits to
    /// the material's colour carry over.
    pub base_color_mean: [f32; 3],
    /// Roughness in green, metalness in blue.
    pub metallic_roughness: Option<MapImage>,
    pub normal: Option<MapImage>,
    pub normal_scale: f32,
    pub emissive: Option<MapImage>,
    /// Linear RGB, the light given off (times the emissive map where there is one).
    pub emissive_factor: [f32; 3],
}

impl MaterialMaps {
    /// The maps of `material` with the images of `model`, or None when it has neither a map
    /// nor light of its own: its factors alone then shade it.
    pub fn of(model: &CarModel, material: &Material) -> Option<MaterialMaps> {
        let map = |reference: &Option<TextureRef>| {
            reference.as_ref().map(|r| MapImage {
                image: model.images[r.image].texels.clone(),
                tex_coord: r.tex_coord,
                sampler: r.sampler,
            })
        };
        let base_color = map(&material.base_color_map);
        let maps = MaterialMaps {
            material: material.name.clone(),
            base_color_mean: base_color.as_ref().map_or([1.0; 3], |m| m.image.mean_linear_rgb()),
            base_color,
            metallic_roughness: map(&material.metallic_roughness_map),
            normal: map(&material.normal_map),
            normal_scale: material.normal_scale,
            emissive: map(&material.emissive_map),
            emissive_factor: material.emissive,
        };
        let glows = material.emissive.iter().any(|&c| c > 0.0);
        (material.maps().next().is_some() || glows).then_some(maps)
    }
}

/// The name of [`CarModel::materials`]' last entry when some primitive names no material.
pub const DEFAULT_MATERIAL_NAME: &str = "default";
/// What [`ModelImage::source`] holds for images that are not separate files.
pub const EMBEDDED_IMAGE: &str = "embedded";
/// The most memory a model's decoded images may take together.
pub const MAX_IMAGE_BYTES: u64 = crate::texture::DEFAULT_TEXTURE_BUDGET;

/// One glTF primitive placed by its node: a mesh in model space with one material.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelPart {
    pub name: String,
    pub mesh: Mesh,
    /// Index into [`CarModel::materials`].
    pub material: usize,
}

/// A loaded model, in the file's own space (glTF: metres, y up, and our cars face −z).
#[derive(Clone, Debug, PartialEq)]
pub struct CarModel {
    pub parts: Vec<ModelPart>,
    pub materials: Vec<Material>,
    pub images: Vec<ModelImage>,
}

/// Largest model file, and largest sum of the buffers it declares: far above any car, far below
/// what would hurt to read.
pub const MAX_FILE_BYTES: u64 = 64 << 20;
/// Caps on the whole model after instancing, so that a node tree reusing one mesh many times
/// cannot blow up memory.
pub const MAX_VERTICES: usize = 4_000_000;
pub const MAX_INDICES: usize = 12_000_000;

const GLB_MAGIC: &[u8; 4] = b"glTF";
const GLB_HEADER_BYTES: usize = 12;
const GLB_CHUNK_HEADER_BYTES: usize = 8;
const GLB_CHUNK_JSON: u32 = 0x4E4F_534A;
const GLB_CHUNK_BIN: u32 = 0x004E_4942;

/// Loads a `.glb` or `.gltf` model; see the module docs for what is checked.
pub fn load_model(path: &Path) -> Result<CarModel, ModelError> {
    let file = path.display().to_string();
    let fail = |field: &str, message: String| ModelError::new(&file, field, message);
    let bytes = read_at_most(path, MAX_FILE_BYTES).map_err(|message| fail("file", message))?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(fail("file", format!("larger than the {MAX_FILE_BYTES}-byte limit")));
    }
    let is_glb = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("glb")) || bytes.starts_with(GLB_MAGIC);
    let folder = model_folder(path).map_err(|message| fail("file", message))?;
    parse_model(&bytes, is_glb, &file, Some(folder))
}

/// Our own car (`assets/car.glb`, written by `cargo xtask car`), built into the binary.
pub fn default_car() -> Result<CarModel, ModelError> {
    parse_model(include_bytes!("../../../assets/car.glb"), true, "assets/car.glb", None)
}

/// Parses a self-contained model (`.glb`, or `.gltf` with its buffers and images as data URIs)
/// held in memory; `file` names it in errors. What the fuzzer feeds.
pub fn parse_self_contained(bytes: &[u8], file: &str) -> Result<CarModel, ModelError> {
    parse_model(bytes, bytes.starts_with(GLB_MAGIC), file, None)
}

/// Parses a model held in memory. External files resolve inside `folder`; without a folder the
/// model must be self-contained.
fn parse_model(bytes: &[u8], is_glb: bool, file: &str, folder: Option<PathBuf>) -> Result<CarModel, ModelError> {
    let fail = |field: &str, message: String| ModelError::new(file, field, message);
    let (json, bin) = if is_glb { split_glb(bytes, file)? } else { (bytes, None) };

    let root: gltf::json::Root = gltf::json::deserialize::from_slice(json)
        .map_err(|e| fail(&format!("{}:{}", e.line(), e.column()), format!("invalid glTF JSON: {e}")))?;
    check_position_indices(&root, file)?;
    let document = Document::from_json(root).map_err(|e| validation_error(e, file))?;
    if !document.as_json().asset.version.starts_with("2.") {
        return Err(fail(
            "asset.version",
            format!("glTF {} is not supported, only 2.x", document.as_json().asset.version),
        ));
    }
    let loader = Loader { file, folder, buffers: Vec::new() };
    loader.load(&document, bin)
}

/// Reads at most `limit + 1` bytes, so that the caller can tell a file longer than `limit`
/// without reading it all: metadata can lie (or be a pipe).
fn read_at_most(path: &Path, limit: u64) -> Result<Vec<u8>, String> {
    let file = File::open(path).map_err(|e| format!("cannot open: {e}"))?;
    let mut bytes = Vec::new();
    file.take(limit + 1).read_to_end(&mut bytes).map_err(|e| format!("cannot read: {e}"))?;
    Ok(bytes)
}

/// The canonical folder that external files must stay inside.
fn model_folder(path: &Path) -> Result<PathBuf, String> {
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    parent.canonicalize().map_err(|e| format!("cannot resolve the model's folder: {e}"))
}

fn read_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let word = bytes.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([word[0], word[1], word[2], word[3]]))
}

/// Splits a GLB file (glTF §4.4) into its JSON chunk and optional BIN chunk.
fn split_glb<'a>(bytes: &'a [u8], file: &str) -> Result<(&'a [u8], Option<&'a [u8]>), ModelError> {
    let fail = |field: &str, message: String| ModelError::new(file, field, message);
    if bytes.len() < GLB_HEADER_BYTES {
        return Err(fail("header", format!("{} bytes is too short for a GLB header", bytes.len())));
    }
    if !bytes.starts_with(GLB_MAGIC) {
        return Err(fail("header.magic", format!("expected \"glTF\", found {:?}", &bytes[..4])));
    }
    let version = read_u32(bytes, 4).unwrap_or_default();
    if version != 2 {
        return Err(fail("header.version", format!("GLB version {version} is not supported, only 2")));
    }
    let declared = read_u32(bytes, 8).unwrap_or_default() as usize;
    if declared != bytes.len() {
        return Err(fail("header.length", format!("declares {declared} bytes but the file has {}", bytes.len())));
    }

    let mut chunks = Vec::new();
    let mut at = GLB_HEADER_BYTES;
    while at < bytes.len() {
        let index = chunks.len();
        let (Some(length), Some(kind)) = (read_u32(bytes, at), read_u32(bytes, at + 4)) else {
            return Err(fail(&format!("chunks[{index}]"), "truncated chunk header".into()));
        };
        let start = at + GLB_CHUNK_HEADER_BYTES;
        let Some(data) = start.checked_add(length as usize).and_then(|end| bytes.get(start..end)) else {
            let left = bytes.len() - start;
            return Err(fail(&format!("chunks[{index}].chunkLength"), format!("{length} bytes but {left} remain")));
        };
        chunks.push((kind, data));
        // Chunks start on 4-byte boundaries; a writer that skipped the padding is still read.
        at = (start + data.len()).next_multiple_of(4).min(bytes.len());
    }

    match chunks.as_slice() {
        [(GLB_CHUNK_JSON, json), rest @ ..] => {
            // Chunks of other types are extensions' and must be ignored (glTF §4.4.3.1).
            let bin = rest.first().filter(|(kind, _)| *kind == GLB_CHUNK_BIN).map(|(_, data)| *data);
            Ok((json, bin))
        }
        [(kind, _), ..] => Err(fail("chunks[0].chunkType", format!("expected JSON, found {kind:#010x}"))),
        [] => Err(fail("chunks", "no JSON chunk".into())),
    }
}

/// The `gltf` crate's validation indexes `accessors` with each POSITION index before checking
/// it, which panics on a hostile file, so we check those indices first.
fn check_position_indices(root: &gltf::json::Root, file: &str) -> Result<(), ModelError> {
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            if let Some(index) = primitive.attributes.get(&Checked::Valid(JsonSemantic::Positions))
                && index.value() >= root.accessors.len()
            {
                let field = format!("meshes[{m}].primitives[{p}].attributes.POSITION");
                let message = format!("accessor {} does not exist ({} accessors)", index.value(), root.accessors.len());
                return Err(ModelError::new(file, field, message));
            }
        }
    }
    Ok(())
}

fn validation_error(error: gltf::Error, file: &str) -> ModelError {
    match error {
        gltf::Error::Validation(errors) => match errors.as_slice() {
            [(path, error), rest @ ..] => {
                let more = if rest.is_empty() { String::new() } else { format!(" (and {} more problems)", rest.len()) };
                ModelError::new(file, path.as_str(), format!("{error}{more}"))
            }
            [] => ModelError::new(file, "document", "invalid glTF"),
        },
        other => ModelError::new(file, "document", other.to_string()),
    }
}

/// Decodes the `%XX` escapes of a URI path (glTF URIs are RFC 3986, so a space is `%20`); `None`
/// for a `%` without two hex digits after it, which `percent_encoding` would keep as it is.
fn percent_decode(uri: &str) -> Option<String> {
    let escapes_are_hex = uri
        .split('%')
        .skip(1)
        .all(|after| after.get(..2).is_some_and(|hex| hex.bytes().all(|b| b.is_ascii_hexdigit())));
    let decoded = percent_encoding::percent_decode_str(uri).decode_utf8().ok()?;
    escapes_are_hex.then(|| decoded.into_owned())
}

/// Padding is optional and the unused low bits of the last digit need not be zero (RFC 4648 §3.5
/// lets a decoder accept both).
const LENIENT_BASE64: GeneralPurposeConfig = GeneralPurposeConfig::new()
    .with_decode_padding_mode(DecodePaddingMode::Indifferent)
    .with_decode_allow_trailing_bits(true);

/// Decodes standard or URL-safe base64, with or without `=` padding.
fn decode_base64(text: &str) -> Option<Vec<u8>> {
    let standard = GeneralPurpose::new(&alphabet::STANDARD, LENIENT_BASE64);
    let url_safe = GeneralPurpose::new(&alphabet::URL_SAFE, LENIENT_BASE64);
    standard.decode(text).or_else(|_| url_safe.decode(text)).ok()
}

/// The bytes of a `data:…;base64,…` URI, or `None` for a URI of another kind.
fn data_uri_payload(uri: &str) -> Option<Result<Vec<u8>, String>> {
    let rest = uri.strip_prefix("data:")?;
    let Some((header, payload)) = rest.split_once(',') else {
        return Some(Err("data: URI without a ','".into()));
    };
    if !header.ends_with(";base64") {
        return Some(Err("only base64 data: URIs are supported".into()));
    }
    Some(decode_base64(payload).ok_or_else(|| "data: URI is not valid base64".into()))
}

/// Reads accessors and walks the scene of one validated document.
struct Loader<'a> {
    file: &'a str,
    /// Canonical, and every external file must resolve inside it; `None` for a model that
    /// must be self-contained.
    folder: Option<PathBuf>,
    /// Each buffer's bytes, exactly `byteLength` long.
    buffers: Vec<Vec<u8>>,
}

/// An accessor's bytes after every bounds check: element `i` is `bytes[i * stride..][..size]`.
struct AccessorData<'b> {
    bytes: &'b [u8],
    stride: usize,
    count: usize,
    data_type: DataType,
    element_size: usize,
}

impl AccessorData<'_> {
    fn element(&self, i: usize) -> &[u8] {
        &self.bytes[i * self.stride..][..self.element_size]
    }

    /// Component `c` of element `i` as a float, normalising unsigned integers to 0..1.
    fn component(&self, i: usize, c: usize) -> f32 {
        let size = self.data_type.size();
        let bytes = &self.element(i)[c * size..][..size];
        match self.data_type {
            DataType::U8 => f32::from(bytes[0]) / f32::from(u8::MAX),
            DataType::U16 => f32::from(u16::from_le_bytes([bytes[0], bytes[1]])) / f32::from(u16::MAX),
            _ => f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]),
        }
    }

    /// Element `i` of a scalar unsigned-integer accessor.
    fn unsigned(&self, i: usize) -> u32 {
        let bytes = self.element(i);
        match self.data_type {
            DataType::U8 => u32::from(bytes[0]),
            DataType::U16 => u32::from(u16::from_le_bytes([bytes[0], bytes[1]])),
            _ => u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]),
        }
    }
}

/// What a primitive's attribute accessor must look like.
struct AttributeKind {
    dimensions: Dimensions,
    /// Whether normalised unsigned bytes and shorts are accepted besides floats.
    allows_normalized: bool,
    description: &'static str,
}

const POSITION_KIND: AttributeKind =
    AttributeKind { dimensions: Dimensions::Vec3, allows_normalized: false, description: "VEC3 float" };
const NORMAL_KIND: AttributeKind = POSITION_KIND;
const TANGENT_KIND: AttributeKind =
    AttributeKind { dimensions: Dimensions::Vec4, allows_normalized: false, description: "VEC4 float" };
const TEXCOORD_KIND: AttributeKind = AttributeKind {
    dimensions: Dimensions::Vec2,
    allows_normalized: true,
    description: "VEC2 float, or normalized unsigned byte or short",
};

impl Loader<'_> {
    fn fail<T>(&self, field: impl Into<String>, message: impl Into<String>) -> Result<T, ModelError> {
        Err(ModelError::new(self.file, field, message))
    }

    fn load(mut self, document: &Document, bin: Option<&[u8]>) -> Result<CarModel, ModelError> {
        self.load_buffers(document, bin)?;
        self.check_views(document)?;
        let images = self.images(document)?;
        let mut materials = self.materials(document)?;
        let default_material = materials.len();

        let scene = match document.default_scene().or_else(|| document.scenes().next()) {
            Some(scene) => scene,
            None => return self.fail("scenes", "the model has no scene"),
        };
        let mut parts = Vec::new();
        let (mut vertex_total, mut index_total) = (0, 0);
        let mut visited = vec![false; document.nodes().len()];
        // Depth-first with an explicit stack: a hostile chain of nodes cannot overflow the call
        // stack. Children are pushed reversed so that parts come out in file order.
        let mut pending: Vec<(Node, Mat4)> = scene.nodes().map(|node| (node, Mat4::IDENTITY)).collect();
        pending.reverse();
        while let Some((node, parent_transform)) = pending.pop() {
            if std::mem::replace(&mut visited[node.index()], true) {
                return self.fail(format!("nodes[{}]", node.index()), "reached twice: nodes must form a tree");
            }
            let transform = parent_transform * self.local_transform(&node)?;
            if let Some(mesh) = node.mesh() {
                let multiple = mesh.primitives().len() > 1;
                let base =
                    node.name().or(mesh.name()).map_or_else(|| format!("nodes[{}]", node.index()), str::to_owned);
                for primitive in mesh.primitives() {
                    let name = if multiple { format!("{base}[{}]", primitive.index()) } else { base.clone() };
                    let model_mesh =
                        self.primitive_mesh(&node, &mesh, &primitive, transform, vertex_total, index_total)?;
                    vertex_total += model_mesh.positions.len();
                    index_total += model_mesh.indices.len();
                    let material = primitive.material().index().unwrap_or(default_material);
                    let reads_second_set = materials.get(material).is_some_and(|m| m.maps().any(|t| t.tex_coord == 1));
                    if reads_second_set && model_mesh.uvs1.is_empty() {
                        let field =
                            format!("meshes[{}].primitives[{}].attributes.TEXCOORD_1", mesh.index(), primitive.index());
                        return self.fail(field, format!("missing, and material {material} reads it"));
                    }
                    parts.push(ModelPart { name, mesh: model_mesh, material });
                }
            }
            let first_child = pending.len();
            pending.extend(node.children().map(|child| (child, transform)));
            pending[first_child..].reverse();
        }

        parts.retain(|part| part.mesh.triangle_count() > 0);
        if parts.is_empty() {
            return self.fail(format!("scenes[{}]", scene.index()), "the scene has no triangles");
        }
        if parts.iter().any(|part| part.material == default_material) {
            materials.push(Material::plain(DEFAULT_MATERIAL_NAME, [1.0; 4], 1.0, 1.0));
        }
        Ok(CarModel { parts, materials, images })
    }

    /// Loads every buffer, bounding the declared sizes before reading anything.
    fn load_buffers(&mut self, document: &Document, bin: Option<&[u8]>) -> Result<(), ModelError> {
        let mut declared_total = 0u64;
        for buffer in document.buffers() {
            declared_total = declared_total.saturating_add(buffer.length() as u64);
            if declared_total > MAX_FILE_BYTES {
                let message =
                    format!("{} bytes takes the buffers past the {MAX_FILE_BYTES}-byte limit", buffer.length());
                return self.fail(format!("buffers[{}].byteLength", buffer.index()), message);
            }
        }
        for buffer in document.buffers() {
            let index = buffer.index();
            let declared = buffer.length();
            let bytes = match buffer.source() {
                gltf::buffer::Source::Bin => {
                    let Some(bin) = bin else {
                        return self.fail(format!("buffers[{index}].uri"), "missing, and there is no GLB BIN chunk");
                    };
                    // The BIN chunk may carry up to 3 bytes of padding past byteLength (§4.4.3.3).
                    if bin.len() < declared || bin.len() - declared > 3 {
                        let message = format!("{declared} bytes but the BIN chunk has {}", bin.len());
                        return self.fail(format!("buffers[{index}].byteLength"), message);
                    }
                    bin[..declared].to_vec()
                }
                gltf::buffer::Source::Uri(uri) => self.buffer_from_uri(index, uri, declared)?,
            };
            self.buffers.push(bytes);
        }
        Ok(())
    }

    fn buffer_from_uri(&self, index: usize, uri: &str, declared: usize) -> Result<Vec<u8>, ModelError> {
        let field = format!("buffers[{index}].uri");
        let bytes = match data_uri_payload(uri) {
            Some(payload) => payload.or_else(|message| self.fail(&field, message))?,
            None => {
                let (_, path) = self.resolve_inside(uri, &field)?;
                read_at_most(&path, declared as u64).or_else(|message| self.fail(&field, message))?
            }
        };
        if bytes.len() != declared {
            let actual = if bytes.len() > declared { "more".to_owned() } else { bytes.len().to_string() };
            let message = format!("{declared} bytes but the data has {actual}");
            return self.fail(format!("buffers[{index}].byteLength"), message);
        }
        Ok(bytes)
    }

    /// The decoded relative path and the canonical path of a file URI, which must exist inside
    /// the model's folder.
    fn resolve_inside(&self, uri: &str, field: &str) -> Result<(String, PathBuf), ModelError> {
        let Some(relative) = percent_decode(uri) else {
            return self.fail(field, format!("{uri:?} has an invalid %-escape"));
        };
        if relative.contains(':') {
            return self.fail(field, format!("{uri:?}: only relative paths and base64 data: URIs are supported"));
        }
        if Path::new(&relative).has_root() {
            return self.fail(field, format!("{uri:?} is absolute; files must be relative to the model"));
        }
        let Some(folder) = &self.folder else {
            return self.fail(field, format!("{uri:?}: a built-in model cannot refer to other files"));
        };
        // Canonicalising resolves `..` and symlinks, so the prefix test sees where the file
        // really is.
        let resolved = match folder.join(&relative).canonicalize() {
            Ok(resolved) => resolved,
            Err(e) => return self.fail(field, format!("{uri:?} cannot be resolved: {e}")),
        };
        if !resolved.starts_with(folder) {
            return self.fail(field, format!("{uri:?} resolves outside the model's folder"));
        }
        if !resolved.is_file() {
            return self.fail(field, format!("{uri:?} is not a file"));
        }
        Ok((relative, resolved))
    }

    fn check_views(&self, document: &Document) -> Result<(), ModelError> {
        for view in document.views() {
            let buffer_length = self.buffers[view.buffer().index()].len();
            if view.offset().checked_add(view.length()).is_none_or(|end| end > buffer_length) {
                let message = format!(
                    "bytes {}..+{} run past the end of buffer {} ({buffer_length} bytes)",
                    view.offset(),
                    view.length(),
                    view.buffer().index()
                );
                return self.fail(format!("bufferViews[{}]", view.index()), message);
            }
        }
        Ok(())
    }

    /// Every image, decoded: from a buffer view, a `data:` URI or a file inside the folder,
    /// within `texture`'s limits and, all together, [`MAX_IMAGE_BYTES`].
    fn images(&self, document: &Document) -> Result<Vec<ModelImage>, ModelError> {
        let mut left = MAX_IMAGE_BYTES;
        let mut images = Vec::new();
        for (i, image) in document.as_json().images.iter().enumerate() {
            let field = format!("images[{i}]");
            let (source, bytes) = match (image.uri.as_deref(), image.buffer_view) {
                (Some(uri), None) if uri.starts_with("data:") => {
                    let payload = data_uri_payload(uri).unwrap_or_else(|| Err("not a data: URI".into()));
                    (EMBEDDED_IMAGE.to_owned(), payload.or_else(|m| self.fail(format!("{field}.uri"), m))?)
                }
                (Some(uri), None) => {
                    let (relative, path) = self.resolve_inside(uri, &format!("{field}.uri"))?;
                    let bytes =
                        read_at_most(&path, MAX_FILE_BYTES).or_else(|m| self.fail(format!("{field}.uri"), m))?;
                    (relative, bytes)
                }
                (None, Some(view)) => {
                    let Some(view) = document.views().nth(view.value()) else {
                        return self.fail(format!("{field}.bufferView"), "no such buffer view");
                    };
                    let buffer = &self.buffers[view.buffer().index()];
                    // `check_views` checked every view against its buffer.
                    (EMBEDDED_IMAGE.to_owned(), buffer[view.offset()..view.offset() + view.length()].to_vec())
                }
                (Some(_), Some(_)) => return self.fail(field, "has both a uri and a bufferView"),
                (None, None) => return self.fail(field, "has neither a uri nor a bufferView"),
            };
            let texels = crate::texture::decode(&field, &bytes, left)
                .or_else(|e| self.fail(field.clone(), format!("{}: {}", e.field, e.message)))?;
            left = left.saturating_sub(texels.rgba.len() as u64);
            images.push(ModelImage { source, texels: Arc::new(texels) });
        }
        Ok(images)
    }

    fn materials(&self, document: &Document) -> Result<Vec<Material>, ModelError> {
        let sampler_of = |texture: &gltf::Texture| {
            use gltf::texture::{MagFilter, MinFilter, WrappingMode};
            let sampler = texture.sampler();
            let wrap = |mode| match mode {
                WrappingMode::Repeat => Wrap::Repeat,
                WrappingMode::ClampToEdge => Wrap::ClampToEdge,
                WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
            };
            let magnify = sampler.mag_filter().map(|f| match f {
                MagFilter::Nearest => TexelFilter::Nearest,
                MagFilter::Linear => TexelFilter::Linear,
            });
            let (minify, between_levels) = match sampler.min_filter() {
                None => (None, None),
                Some(MinFilter::Nearest) => (Some(TexelFilter::Nearest), None),
                Some(MinFilter::Linear) => (Some(TexelFilter::Linear), None),
                Some(MinFilter::NearestMipmapNearest) => (Some(TexelFilter::Nearest), Some(TexelFilter::Nearest)),
                Some(MinFilter::LinearMipmapNearest) => (Some(TexelFilter::Linear), Some(TexelFilter::Nearest)),
                Some(MinFilter::NearestMipmapLinear) => (Some(TexelFilter::Nearest), Some(TexelFilter::Linear)),
                Some(MinFilter::LinearMipmapLinear) => (Some(TexelFilter::Linear), Some(TexelFilter::Linear)),
            };
            SamplerInfo { wrap: [wrap(sampler.wrap_s()), wrap(sampler.wrap_t())], magnify, minify, between_levels }
        };
        // Only the first two uv sets are read: one vertex stream each.
        let reference = |texture: gltf::Texture, tex_coord: u32, field: String| {
            if tex_coord > 1 {
                return self.fail(format!("{field}.texCoord"), format!("set {tex_coord} is not read, only 0 and 1"));
            }
            Ok(TextureRef { image: texture.source().index(), tex_coord, sampler: sampler_of(&texture) })
        };
        document
            .materials()
            .enumerate()
            .map(|(i, material)| {
                let field = |map: &str| format!("materials[{i}].{map}");
                let pbr = material.pbr_metallic_roughness();
                let base_color = pbr.base_color_factor();
                let (metallic, roughness) = (pbr.metallic_factor(), pbr.roughness_factor());
                let emissive = material.emissive_factor();
                let normal = material.normal_texture();
                let normal_scale = normal.as_ref().map_or(1.0, |n| n.scale());
                // JSON has no NaN, but 1e39 parses to an infinite f32.
                let factors = base_color.iter().chain(&emissive).chain([&metallic, &roughness, &normal_scale]);
                if !factors.into_iter().all(|f| f.is_finite()) {
                    return self.fail(format!("materials[{i}]"), "factors must be finite");
                }
                let name = material.name().map_or_else(|| format!("materials[{i}]"), str::to_owned);
                Ok(Material {
                    base_color_map: pbr
                        .base_color_texture()
                        .map(|t| reference(t.texture(), t.tex_coord(), field("pbrMetallicRoughness.baseColorTexture")))
                        .transpose()?,
                    metallic_roughness_map: pbr
                        .metallic_roughness_texture()
                        .map(|t| {
                            reference(
                                t.texture(),
                                t.tex_coord(),
                                field("pbrMetallicRoughness.metallicRoughnessTexture"),
                            )
                        })
                        .transpose()?,
                    normal_map: normal
                        .map(|t| reference(t.texture(), t.tex_coord(), field("normalTexture")))
                        .transpose()?,
                    normal_scale,
                    emissive_map: material
                        .emissive_texture()
                        .map(|t| reference(t.texture(), t.tex_coord(), field("emissiveTexture")))
                        .transpose()?,
                    emissive,
                    ..Material::plain(&name, base_color, metallic, roughness)
                })
            })
            .collect()
    }

    fn local_transform(&self, node: &Node) -> Result<Mat4, ModelError> {
        let matrix = match node.transform() {
            gltf::scene::Transform::Matrix { matrix } => Mat4::from_cols_array_2d(&matrix),
            gltf::scene::Transform::Decomposed { translation, rotation, scale } => {
                let Some(rotation) = Vec4::from_array(rotation).try_normalize().map(Quat::from_vec4) else {
                    return self.fail(format!("nodes[{}].rotation", node.index()), "not a rotation quaternion");
                };
                Mat4::from_scale_rotation_translation(scale.into(), rotation, translation.into())
            }
        };
        if !matrix.is_finite() {
            return self.fail(format!("nodes[{}]", node.index()), "the transform is not finite");
        }
        Ok(matrix)
    }

    /// An accessor's bytes, checked to lie inside its buffer view (which [`Self::check_views`]
    /// checked to lie inside its buffer).
    fn accessor_data(&self, accessor: &Accessor) -> Result<AccessorData<'_>, ModelError> {
        let field = format!("accessors[{}]", accessor.index());
        if accessor.sparse().is_some() {
            return self.fail(field, "sparse accessors are not supported");
        }
        let Some(view) = accessor.view() else {
            return self.fail(field, "has no bufferView");
        };
        let element_size = accessor.size();
        let stride = view.stride().unwrap_or(element_size);
        if stride < element_size {
            return self.fail(field, format!("{element_size}-byte elements overlap with byteStride {stride}"));
        }
        let count = accessor.count();
        let needed = match count {
            0 => Some(0),
            _ => (count - 1).checked_mul(stride).and_then(|bytes| bytes.checked_add(element_size)),
        };
        let end = needed.and_then(|needed| needed.checked_add(accessor.offset()));
        let Some(end) = end.filter(|&end| end <= view.length()) else {
            let message = format!(
                "{count} elements of {element_size} bytes every {stride} from offset {} run past the end of \
                 bufferView {} ({} bytes)",
                accessor.offset(),
                view.index(),
                view.length()
            );
            return self.fail(field, message);
        };
        let buffer = &self.buffers[view.buffer().index()];
        let bytes = &buffer[view.offset()..][accessor.offset()..end];
        Ok(AccessorData { bytes, stride, count, data_type: accessor.data_type(), element_size })
    }

    /// Checks an attribute accessor's type, then its bounds.
    fn attribute_data<'s>(
        &'s self,
        accessor: &Accessor,
        kind: &AttributeKind,
        field: &str,
    ) -> Result<AccessorData<'s>, ModelError> {
        let (data_type, normalized) = (accessor.data_type(), accessor.normalized());
        let type_fits = match data_type {
            DataType::F32 => !normalized,
            DataType::U8 | DataType::U16 => normalized && kind.allows_normalized,
            _ => false,
        };
        if accessor.dimensions() != kind.dimensions || !type_fits {
            let found =
                format!("{:?} {data_type:?}{}", accessor.dimensions(), if normalized { " normalized" } else { "" });
            let message = format!("must be {}, accessor {} is {found}", kind.description, accessor.index());
            return self.fail(field, message);
        }
        self.accessor_data(accessor)
    }

    fn primitive_mesh(
        &self,
        node: &Node,
        mesh: &gltf::Mesh,
        primitive: &Primitive,
        transform: Mat4,
        vertex_total: usize,
        index_total: usize,
    ) -> Result<Mesh, ModelError> {
        let path = format!("meshes[{}].primitives[{}]", mesh.index(), primitive.index());
        if primitive.mode() != Mode::Triangles {
            let message = format!(
                "mode {} ({:?}) is not supported, only triangles (4)",
                primitive.mode().as_gl_enum(),
                primitive.mode()
            );
            return self.fail(format!("{path}.mode"), message);
        }
        let attribute_field = |name: &str| format!("{path}.attributes.{name}");

        let Some(position_accessor) = primitive.get(&Semantic::Positions) else {
            return self.fail(attribute_field("POSITION"), "missing");
        };
        let positions = self.attribute_data(&position_accessor, &POSITION_KIND, &attribute_field("POSITION"))?;
        let vertex_count = positions.count;
        if vertex_total + vertex_count > MAX_VERTICES {
            let message = format!("{vertex_count} vertices take the model past the {MAX_VERTICES}-vertex limit");
            return self.fail(attribute_field("POSITION"), message);
        }

        let indices = match primitive.indices() {
            Some(accessor) => self.indices(&accessor, vertex_count, index_total, &format!("{path}.indices"))?,
            None if vertex_count % 3 != 0 => {
                return self
                    .fail(attribute_field("POSITION"), format!("{vertex_count} vertices is not whole triangles"));
            }
            None => (0..vertex_count as u32).collect(),
        };
        let same_count = |accessor: &Accessor, name: &str| {
            if accessor.count() == vertex_count {
                Ok(())
            } else {
                self.fail(
                    attribute_field(name),
                    format!("{} elements but POSITION has {vertex_count}", accessor.count()),
                )
            }
        };

        let mut model_mesh = Mesh { indices, ..Mesh::default() };
        model_mesh.positions = finite_vec3s(&positions)
            .or_else(|i| self.fail(attribute_field("POSITION"), format!("position {i} is not finite")))?;
        let normals = match primitive.get(&Semantic::Normals) {
            Some(accessor) => {
                same_count(&accessor, "NORMAL")?;
                let data = self.attribute_data(&accessor, &NORMAL_KIND, &attribute_field("NORMAL"))?;
                Some(
                    finite_vec3s(&data)
                        .or_else(|i| self.fail(attribute_field("NORMAL"), format!("normal {i} is not finite")))?,
                )
            }
            None => None,
        };
        // A uv set, if the primitive has it.
        let uv_set = |set: u32| -> Result<Option<Vec<Vec2>>, ModelError> {
            let Some(accessor) = primitive.get(&Semantic::TexCoords(set)) else { return Ok(None) };
            let name = format!("TEXCOORD_{set}");
            same_count(&accessor, &name)?;
            let data = self.attribute_data(&accessor, &TEXCOORD_KIND, &attribute_field(&name))?;
            let uvs: Vec<Vec2> =
                (0..data.count).map(|i| Vec2::new(data.component(i, 0), data.component(i, 1))).collect();
            match uvs.iter().position(|uv| !uv.is_finite()) {
                Some(i) => self.fail(attribute_field(&name), format!("coordinate {i} is not finite")),
                None => Ok(Some(uvs)),
            }
        };
        model_mesh.uvs = uv_set(0)?.unwrap_or_else(|| vec![Vec2::ZERO; vertex_count]);
        model_mesh.uvs1 = uv_set(1)?.unwrap_or_default();
        let tangents = match primitive.get(&Semantic::Tangents) {
            Some(accessor) => {
                same_count(&accessor, "TANGENT")?;
                let data = self.attribute_data(&accessor, &TANGENT_KIND, &attribute_field("TANGENT"))?;
                let tangents: Vec<Vec4> =
                    (0..data.count).map(|i| Vec4::from_array(std::array::from_fn(|c| data.component(i, c)))).collect();
                // glTF §3.7.2.1: w is ±1, the handedness.
                if let Some(i) = tangents.iter().position(|t| !t.is_finite() || t.w.abs() != 1.0) {
                    let message = format!("tangent {i} is not finite xyz with w ±1");
                    return self.fail(attribute_field("TANGENT"), message);
                }
                tangents
            }
            None => Vec::new(),
        };

        // Normals go through the inverse transpose; a mirroring transform turns the triangles'
        // winding around, so their corners are swapped to keep front faces counter-clockwise.
        let normal_matrix = Mat3::from_mat4(transform).inverse().transpose();
        let node_field = || format!("nodes[{}]", node.index());
        if !normal_matrix.is_finite() {
            return self.fail(node_field(), "the transform is singular");
        }
        for position in &mut model_mesh.positions {
            *position = transform.transform_point3(*position);
        }
        if !model_mesh.positions.iter().all(|p| p.is_finite()) {
            return self.fail(node_field(), "the transform takes positions past the f32 range");
        }
        if transform.determinant() < 0.0 {
            for triangle in model_mesh.indices.chunks_exact_mut(3) {
                triangle.swap(1, 2);
            }
        }
        // Tangents are directions along the surface, moved by the transform itself; a mirror
        // turns the bitangent's handedness around.
        let flips = if transform.determinant() < 0.0 { -1.0 } else { 1.0 };
        model_mesh.tangents = tangents
            .into_iter()
            .map(|t| transform.transform_vector3(t.truncate()).normalize_or(Vec3::X).extend(t.w * flips))
            .collect();
        model_mesh.normals = match normals {
            Some(normals) => normals.into_iter().map(|n| (normal_matrix * n).normalize_or(Vec3::Y)).collect(),
            None => area_weighted_normals(&model_mesh.positions, &model_mesh.indices),
        };
        Ok(model_mesh)
    }

    fn indices(
        &self,
        accessor: &Accessor,
        vertex_count: usize,
        index_total: usize,
        field: &str,
    ) -> Result<Vec<u32>, ModelError> {
        let data_type = accessor.data_type();
        let unsigned = matches!(data_type, DataType::U8 | DataType::U16 | DataType::U32);
        if accessor.dimensions() != Dimensions::Scalar || !unsigned || accessor.normalized() {
            let found = format!("{:?} {data_type:?}", accessor.dimensions());
            return self
                .fail(field, format!("must be SCALAR unsigned integers, accessor {} is {found}", accessor.index()));
        }
        let data = self.accessor_data(accessor)?;
        if data.count % 3 != 0 {
            return self.fail(field, format!("{} indices is not whole triangles", data.count));
        }
        if index_total + data.count > MAX_INDICES {
            return self
                .fail(field, format!("{} indices take the model past the {MAX_INDICES}-index limit", data.count));
        }
        let indices: Vec<u32> = (0..data.count).map(|i| data.unsigned(i)).collect();
        if let Some((i, index)) = indices.iter().enumerate().find(|&(_, &index)| index as usize >= vertex_count) {
            return self.fail(field, format!("index {i} is {index}, past the {vertex_count} vertices"));
        }
        Ok(indices)
    }
}

/// The VEC3 float elements of `data`, or the index of the first one that is not finite.
fn finite_vec3s(data: &AccessorData) -> Result<Vec<Vec3>, usize> {
    let vectors: Vec<Vec3> =
        (0..data.count).map(|i| Vec3::new(data.component(i, 0), data.component(i, 1), data.component(i, 2))).collect();
    match vectors.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(i),
        None => Ok(vectors),
    }
}

/// Vertex normals for a primitive without them: each triangle adds its unnormalised cross
/// product, which is twice its area, so large faces weigh more. A vertex used only by a
/// flat-shaded (unshared) triangle gets that triangle's normal.
fn area_weighted_normals(positions: &[Vec3], indices: &[u32]) -> Vec<Vec3> {
    let mut sums = vec![Vec3::ZERO; positions.len()];
    for triangle in indices.chunks_exact(3) {
        let [a, b, c] = [triangle[0], triangle[1], triangle[2]].map(|i| i as usize);
        let weighted = (positions[b] - positions[a]).cross(positions[c] - positions[a]);
        for corner in [a, b, c] {
            sums[corner] += weighted;
        }
    }
    sums.into_iter().map(|sum| sum.normalize_or(Vec3::Y)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_in_either_alphabet_with_or_without_padding() {
        for text in ["+/8=", "+/8", "-_8=", "-_8"] {
            assert_eq!(decode_base64(text), Some(vec![0xfb, 0xff]), "{text}");
        }
        assert_eq!(decode_base64("QQ=="), Some(b"A".to_vec()));
        assert_eq!(decode_base64("QR"), Some(b"A".to_vec()), "unused low bits need not be zero");
        assert_eq!(decode_base64(""), Some(Vec::new()));
        for invalid in ["Q", "QQ=Q", "Q Q=", "QQ==!", "QQ===", "+_8="] {
            assert_eq!(decode_base64(invalid), None, "{invalid}");
        }
    }

    #[test]
    fn percent_escapes_decode_and_bad_ones_are_rejected() {
        assert_eq!(percent_decode("data/car%20part.bin").as_deref(), Some("data/car part.bin"));
        assert_eq!(percent_decode("r%C3%A4der.bin").as_deref(), Some("räder.bin"));
        assert_eq!(percent_decode("plain.bin").as_deref(), Some("plain.bin"));
        for invalid in ["a%2", "a%", "a%zz.bin", "a%ä0", "a%FF.bin"] {
            assert_eq!(percent_decode(invalid), None, "{invalid}");
        }
    }
}
