//! A glTF model material's maps on the GPU (glTF 2.0 §3.9): white maps give the frame of the
//! factors alone under every lit model (the shader's per-fragment metallic-roughness terms are
//! `Material::from_pbr`'s), each map does its own part, the uv set and the sampler's wrap are
//! the file's, and a normal map bumps up the image with the file's tangents as with MikkTSpace's.

use std::sync::Arc;

use glam::{Mat4, Vec2, Vec3, Vec4};
use nvmc_core::offscreen::{self, Image, OffscreenTarget};
use nvmc_core::plan::View;
use nvmc_core::settings::Texturing;
use nvmc_core::{Gpu, Lighting, RenderSettings, Renderer, ToneMapper};
use nvmc_scene::camera::{CameraKind, Projection};
use nvmc_scene::lights::{SceneLights, Sun};
use nvmc_scene::material::{Material, ShadingModel};
use nvmc_scene::mesh::Mesh;
use nvmc_scene::model::{DEFAULT_SAMPLER, MapImage, MaterialMaps, SamplerInfo, TexelFilter, Wrap};
use nvmc_scene::texture::TexelImage;
use nvmc_scene::world::{Drawable, Part};

const WIDTH: u32 = 64;
const HEIGHT: u32 = 32;

/// A 4 × 2 m wall facing +z, 6 m down −z, filling the view; glTF uvs: u to the right, v down.
fn wall() -> Mesh {
    let corners = [
        Vec3::new(-2.0, -1.0, -6.0),
        Vec3::new(2.0, -1.0, -6.0),
        Vec3::new(2.0, 1.0, -6.0),
        Vec3::new(-2.0, 1.0, -6.0),
    ];
    let uvs = [Vec2::new(0.0, 1.0), Vec2::new(1.0, 1.0), Vec2::new(1.0, 0.0), Vec2::new(0.0, 0.0)];
    let mut mesh = Mesh::default();
    mesh.push_quad_with_uvs(corners, Vec3::Z, uvs);
    mesh
}

fn image(width: u32, height: u32, texels: &[[u8; 4]]) -> Arc<TexelImage> {
    assert_eq!(texels.len(), (width * height) as usize);
    Arc::new(TexelImage { width, height, rgba: texels.concat() })
}

fn map(image: Arc<TexelImage>) -> Option<MapImage> {
    Some(MapImage { image, tex_coord: 0, sampler: DEFAULT_SAMPLER })
}

/// Maps that change nothing: white base colour and metallic-roughness, a flat normal map and a
/// black emissive map (under a factor that would show any light it let through).
fn neutral_maps() -> MaterialMaps {
    let white = image(1, 1, &[[255; 4]]);
    MaterialMaps {
        material: "test".into(),
        base_color: map(white.clone()),
        base_color_mean: [1.0; 3],
        metallic_roughness: map(white),
        normal: map(image(1, 1, &[[128, 128, 255, 255]])),
        normal_scale: 1.0,
        emissive: map(image(1, 1, &[[0, 0, 0, 255]])),
        emissive_factor: [1.0; 3],
    }
}

fn drawable(mesh: Mesh, material: Material, maps: Option<MaterialMaps>) -> Drawable {
    Drawable { material, maps, ..Drawable::new(Part::CarBody, mesh) }
}

/// `drawables` (as the car, which is never cut into cells) seen from the origin under `model`,
/// lit by `sun` alone and no ambient light; `maps_off` draws the frame untextured.
fn render(gpu: &Gpu, drawables: &[Drawable], model: ShadingModel, sun: Option<Vec3>, textured: bool) -> Image {
    let mut renderer = Renderer::new(gpu, &[], drawables);
    let lighting = Lighting { model, tone_mapper: ToneMapper::Clamp, ..Lighting::default() };
    let settings = RenderSettings {
        width: WIDTH,
        height: HEIGHT,
        edges: false,
        lighting: Some(lighting),
        texturing: textured.then_some(Texturing::default()),
        ..RenderSettings::default()
    };
    let projection = Projection::Perspective { fov_y: 0.4, near: 0.1, far: 100.0 };
    let aspect = WIDTH as f32 / HEIGHT as f32;
    let view = View { view_proj: projection.matrix(aspect, true), car_frame: Mat4::IDENTITY, eye: Vec3::ZERO };
    let sun = sun.map(|direction| Sun { direction: direction.normalize(), color: Vec3::ONE });
    let lights = SceneLights { sun, ..SceneLights::default() };
    let plan = renderer.plan_lit(CameraKind::Chase, &view, &settings, &lighting, offscreen::FORMAT, lights);
    OffscreenTarget::new(gpu, WIDTH, HEIGHT).render(gpu, &mut renderer, &plan).expect("render")
}

fn pixel(image: &Image, x: u32, y: u32) -> [i32; 3] {
    let i = 4 * (y * image.width + x) as usize;
    [0, 1, 2].map(|c| image.rgba[i + c] as i32)
}

fn close(a: [i32; 3], b: [i32; 3], tolerance: i32) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tolerance)
}

/// The four quarters of the view across, at mid height.
fn quarters(image: &Image) -> [[i32; 3]; 4] {
    [0, 1, 2, 3].map(|q| pixel(image, WIDTH / 8 + q * WIDTH / 4, HEIGHT / 2))
}

/// White maps are the factors: the frame equals the untextured one under every lit model, so
/// the shader's per-fragment derivation of the model terms from the metallic-roughness map
/// matches `Material::from_pbr`, and a flat normal map and a black emissive one add nothing.
#[test]
fn white_maps_give_the_frame_of_the_factors_under_every_model() {
    let gpu = Gpu::headless().expect("a GPU");
    let material = Material::from_pbr([0.6, 0.3, 0.2], 0.7, 0.4);
    let sun = Some(Vec3::new(0.4, 0.6, 1.0));
    for model in ShadingModel::ALL.into_iter().filter(|&m| nvmc_core::lit_variant::LitVariant::can_texture(m)) {
        let mapped = render(&gpu, &[drawable(wall(), material, Some(neutral_maps()))], model, sun, true);
        let plain = render(&gpu, &[drawable(wall(), material, None)], model, sun, false);
        let (stats, _) = nvmc_tests::flip(&plain, &mapped);
        assert!(stats.mean <= 0.001, "{model}: FLIP {:.5} between white maps and none", stats.mean);
        // The wall is there: its middle is not the sky of the corner beside it.
        assert_ne!(pixel(&mapped, WIDTH / 2, HEIGHT / 2), pixel(&mapped, 0, 0), "{model}: no wall drawn");
    }
}

/// Each map does its own part: base colour (times the factor, whatever its mean), metalness in
/// blue and roughness in green of the metallic-roughness map (each side as the untextured frame
/// of that metalness or roughness), and the emissive map lights what no light reaches.
#[test]
fn each_map_does_its_own_part() {
    let gpu = Gpu::headless().expect("a GPU");
    let sun = Some(Vec3::new(0.3, 0.5, 1.0));
    let nearest = SamplerInfo {
        wrap: [Wrap::ClampToEdge; 2],
        magnify: Some(TexelFilter::Nearest),
        minify: Some(TexelFilter::Nearest),
        between_levels: None,
    };
    let halves = |left: [u8; 4], right: [u8; 4]| {
        Some(MapImage { image: image(2, 1, &[left, right]), tex_coord: 0, sampler: nearest })
    };
    // No maps and no light of its own: a material's factors alone.
    let plain_maps = MaterialMaps {
        base_color: None,
        metallic_roughness: None,
        normal: None,
        emissive: None,
        emissive_factor: [0.0; 3],
        ..neutral_maps()
    };

    // Base colour: red | blue under a white factor, whose mean the material colour carries.
    let base = MaterialMaps {
        base_color: halves([255, 0, 0, 255], [0, 0, 255, 255]),
        base_color_mean: [0.5, 0.0, 0.5],
        ..plain_maps.clone()
    };
    let material = Material::from_pbr([0.5, 0.0, 0.5], 0.0, 0.5);
    let unlit = render(&gpu, &[drawable(wall(), material, Some(base))], ShadingModel::Unlit, None, true);
    let [left, _, _, right] = quarters(&unlit);
    assert!(close(left, [255, 0, 0], 2) && close(right, [0, 0, 255], 2), "base colour: {left:?} | {right:?}");

    // Metallic-roughness: metal and smooth on the left, a rough dielectric on the right.
    let metal_rough =
        MaterialMaps { metallic_roughness: halves([0, 51, 255, 255], [0, 255, 0, 255]), ..plain_maps.clone() };
    let factors = Material::from_pbr([0.3, 0.7, 0.3], 1.0, 1.0);
    let mapped = render(&gpu, &[drawable(wall(), factors, Some(metal_rough))], ShadingModel::Ggx, sun, true);
    let [left, _, _, right] = quarters(&mapped);
    let alone = |metalness, roughness| {
        let material = Material::from_pbr([0.3, 0.7, 0.3], metalness, roughness);
        quarters(&render(&gpu, &[drawable(wall(), material, None)], ShadingModel::Ggx, sun, false))
    };
    let (metal, rough) = (alone(1.0, 0.2)[0], alone(0.0, 1.0)[3]);
    assert!(close(left, metal, 2), "metal, roughness 0.2: {left:?} against {metal:?}");
    assert!(close(right, rough, 2), "dielectric, roughness 1: {right:?} against {rough:?}");
    assert!(!close(left, right, 10), "the two halves differ");

    // Emissive: white | black under a factor (1, 0.5, 0), in the dark.
    let glow =
        MaterialMaps { emissive: halves([255; 4], [0, 0, 0, 255]), emissive_factor: [1.0, 0.5, 0.0], ..plain_maps };
    let dark = render(
        &gpu,
        &[drawable(wall(), Material::from_pbr([0.5; 3], 0.0, 0.5), Some(glow))],
        ShadingModel::Ggx,
        None,
        true,
    );
    let [left, _, _, right] = quarters(&dark);
    assert!(close(left, [255, 188, 0], 2) && right == [0, 0, 0], "emissive: {left:?} | {right:?}");
}

/// A map reads the uv set the file names, through the file's wrap: across the wall the second
/// set runs 0 to 2 (the first is 0 everywhere), so a repeating red | blue map shows twice and a
/// clamped one once and then its edge.
#[test]
fn maps_read_their_uv_set_through_the_files_wrap() {
    let gpu = Gpu::headless().expect("a GPU");
    let mut mesh = wall();
    mesh.uvs1 = mesh.uvs.iter().map(|uv| Vec2::new(2.0 * uv.x, uv.y)).collect();
    mesh.uvs = vec![Vec2::ZERO; 4];
    let shown = |wrap: Wrap| {
        let sampler = SamplerInfo {
            wrap: [wrap; 2],
            magnify: Some(TexelFilter::Nearest),
            minify: Some(TexelFilter::Nearest),
            between_levels: None,
        };
        let base = MapImage { image: image(2, 1, &[[255, 0, 0, 255], [0, 0, 255, 255]]), tex_coord: 1, sampler };
        let maps = MaterialMaps {
            base_color: Some(base),
            metallic_roughness: None,
            normal: None,
            emissive: None,
            emissive_factor: [0.0; 3],
            ..neutral_maps()
        };
        let drawables = [drawable(mesh.clone(), Material::from_pbr([1.0; 3], 0.0, 0.5), Some(maps))];
        quarters(&render(&gpu, &drawables, ShadingModel::Unlit, None, true))
    };
    let (red, blue) = ([255, 0, 0], [0, 0, 255]);
    let repeated = shown(Wrap::Repeat);
    let clamped = shown(Wrap::ClampToEdge);
    let mirrored = shown(Wrap::MirroredRepeat);
    for (got, expected, wrap) in [
        (repeated, [red, blue, red, blue], "repeat"),
        (clamped, [red, blue, blue, blue], "clamp"),
        (mirrored, [red, blue, blue, red], "mirrored repeat"),
    ] {
        assert!(got.iter().zip(expected).all(|(&g, e)| close(g, e, 2)), "{wrap}: {got:?}");
    }
}

/// glTF normal maps' green points up the image (glTF 2.0 §3.9.3): a map tilted that way bumps
/// the wall towards +y, so a sun from above lights it more than a flat one, with the file's
/// tangents (+x, w +1: normal × tangent is +y) as with MikkTSpace's from the uvs alone; and
/// `normal_scale` 0 flattens it again.
#[test]
fn normal_maps_bump_up_the_image_with_file_and_mikktspace_tangents() {
    let gpu = Gpu::headless().expect("a GPU");
    let tilted = Vec3::new(0.0, 0.5, 0.75f32.sqrt());
    let texel = [tilted.x, tilted.y, tilted.z].map(|c| (c * 127.0 + 128.0).round() as u8);
    let bump = MaterialMaps {
        base_color: None,
        metallic_roughness: None,
        normal: map(image(1, 1, &[[texel[0], texel[1], texel[2], 255]])),
        emissive: None,
        emissive_factor: [0.0; 3],
        ..neutral_maps()
    };
    let material = Material::from_pbr([0.8; 3], 0.0, 0.9);
    let sun = Some(Vec3::new(0.0, 1.0, 1.0));
    let mut from_file = wall();
    from_file.tangents = vec![Vec4::new(1.0, 0.0, 0.0, 1.0); 4];
    let generated = nvmc_scene::normals::mikktspace_tangents(&wall(), 0);
    let shade = |mesh: &Mesh, maps: MaterialMaps| {
        render(&gpu, &[drawable(mesh.clone(), material, Some(maps))], ShadingModel::Lambert, sun, true)
    };
    let file = shade(&from_file, bump.clone());
    let mikk = shade(&generated, bump.clone());
    let flat = shade(&from_file, MaterialMaps { normal_scale: 0.0, ..bump.clone() });
    let none = shade(&from_file, MaterialMaps { normal: None, ..bump });
    let (stats, _) = nvmc_tests::flip(&file, &mikk);
    assert!(stats.mean <= 0.001, "FLIP {:.5} between the file's tangents and MikkTSpace's", stats.mean);
    let (bumped, plain) = (quarters(&file)[1][0], quarters(&none)[1][0]);
    assert!(bumped > plain + 10, "tilted towards the sun above: {bumped} against flat {plain}");
    assert!(close(quarters(&flat)[1], quarters(&none)[1], 1), "scale 0 is flat");
}

/// The Materials panel and `--explain` name the car's materials as our file does.
#[test]
fn the_car_s_materials_are_named_by_the_file() {
    let gpu = Gpu::headless().expect("a GPU (lavapipe)");
    let race = nvmc_scene::format::default_race();
    let renderer = nvmc_core::race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let car_groups: Vec<String> = renderer
        .material_groups()
        .into_iter()
        .filter(|group| group.part == Part::CarBody)
        .map(|group| group.label)
        .collect();
    let expected = ["body_paint", "trim", "glass", "tyre_rubber", "chrome", "headlight", "tail_light"];
    let mut named: Vec<&str> = car_groups.iter().filter_map(|label| label.strip_prefix("CarBody ")).collect();
    named.sort();
    let mut sorted = expected;
    sorted.sort();
    assert_eq!(named, sorted, "groups: {car_groups:?}");
}
