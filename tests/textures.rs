//! Textures on the GPU (book chapter 7): the mip level the texel footprint selects, extreme
//! minification, normal maps that change nothing when flat, and goldens of textured frames with
//! our images and with book-named images of our own.

use glam::{Mat4, Vec2, Vec3};
use nvmc_core::offscreen::{self, Image, OffscreenTarget};
use nvmc_core::plan::View;
use nvmc_core::race_view::{self, Shot};
use nvmc_core::settings::{Filter, Look, Texturing};
use nvmc_core::surface_textures::level_color;
use nvmc_core::{Gpu, Lighting, RenderSettings, Renderer, ToneMapper};
use nvmc_scene::camera::{CameraKind, Projection};
use nvmc_scene::lights::SceneLights;
use nvmc_scene::material::{ShadingModel, linear_to_srgb, srgb_to_linear};
use nvmc_scene::mesh::Mesh;
use nvmc_scene::surface::{Surface, SurfaceImages, TextureSet};
use nvmc_scene::texture::TexelImage;
use nvmc_scene::world::{Drawable, Part};
use nvmc_tests::{Tolerance, assert_golden};

const SIDE: u32 = 64;
const FOV_Y: f32 = std::f32::consts::FRAC_PI_4;

/// A square of grass facing the eye at the origin, `distance` down −z, wider than the view, uvs in
/// metres (one repeat of the 256-texel grass per metre).
fn grass_wall(distance: f32) -> Drawable {
    let s = 2.0 * distance;
    let corners = [
        Vec3::new(-s, -s, -distance),
        Vec3::new(s, -s, -distance),
        Vec3::new(s, s, -distance),
        Vec3::new(-s, s, -distance),
    ];
    let mut mesh = Mesh::default();
    mesh.push_quad_with_uvs(corners, Vec3::Z, corners.map(|c| Vec2::new(c.x, c.y)));
    Drawable::new(Part::Ground, mesh)
}

/// Texels of the grass per pixel at the centre of a `SIDE`-pixel view of a wall at `distance`:
/// the book's ρ (§7.3.2), here the same along x and y.
fn footprint(distance: f32) -> f32 {
    let metres_per_pixel = 2.0 * distance * (FOV_Y / 2.0).tan() / SIDE as f32;
    256.0 * metres_per_pixel
}

/// The grass wall at `distance`, unlit and clamped, so each pixel shows the sampled texel.
fn render_wall(gpu: &Gpu, distance: f32, texturing: Texturing) -> Image {
    let mut renderer = Renderer::new(gpu, &[grass_wall(distance)], &[]);
    let settings = RenderSettings::textures_only(SIDE, SIDE, texturing);
    let lighting = settings.lighting.expect("lit");
    let projection = Projection::Perspective { fov_y: FOV_Y, near: 0.1, far: 4.0 * distance + 10.0 };
    let view = View { view_proj: projection.matrix(1.0, true), car_frame: Mat4::IDENTITY, eye: Vec3::ZERO };
    let plan =
        renderer.plan_lit(CameraKind::Chase, &view, &settings, &lighting, offscreen::FORMAT, SceneLights::default());
    assert_eq!(plan.surfaces(), [Surface::Grass]);
    OffscreenTarget::new(gpu, SIDE, SIDE).render(gpu, &mut renderer, &plan).expect("render")
}

fn pixel(image: &Image, x: u32, y: u32) -> [u8; 3] {
    let i = 4 * (y * image.width + x) as usize;
    [image.rgba[i], image.rgba[i + 1], image.rgba[i + 2]]
}

/// The level whose false colour `rgb` is.
fn level_of(rgb: [u8; 3]) -> u32 {
    (0..9)
        .find(|&level| level_color(level).iter().zip(rgb).all(|(a, b)| a.abs_diff(b) <= 2))
        .unwrap_or_else(|| panic!("{rgb:?} is no level's colour"))
}

/// book §7.3.2: the level is L = log2 ρ, ρ the texel footprint of a pixel; sampling the nearest
/// level shows the one within ½ of L, and a mip bias moves it by the bias.
#[test]
fn the_mip_level_follows_the_texel_footprint() {
    let gpu = Gpu::headless().expect("a GPU");
    let texturing = Texturing { filter: Filter::Bilinear, level_view: true, ..Texturing::default() };
    for predicted in [0.25f32, 1.75, 3.25, 4.75, 6.25, 7.75] {
        let distance = predicted.exp2() / footprint(1.0);
        assert!((footprint(distance).log2() - predicted).abs() < 1e-4);
        let image = render_wall(&gpu, distance, texturing);
        let shown = level_of(pixel(&image, SIDE / 2, SIDE / 2)) as f32;
        assert!((shown - predicted).abs() <= 0.5, "at {distance:.3} m: level {shown}, log2 ρ = {predicted}");
        if predicted < 7.0 {
            let biased = render_wall(&gpu, distance, Texturing { mip_bias: 1.0, ..texturing });
            assert_eq!(level_of(pixel(&biased, SIDE / 2, SIDE / 2)) as f32, shown + 1.0, "a bias of 1 at {predicted}");
        }
    }
}

/// The mean of an sRGB image in linear light, display-encoded again.
fn linear_mean(image: &TexelImage) -> [f32; 3] {
    let mut sum = [0.0f64; 3];
    for texel in image.rgba.chunks_exact(4) {
        for c in 0..3 {
            sum[c] += srgb_to_linear(texel[c] as f32 / 255.0) as f64;
        }
    }
    let count = (image.width * image.height) as f64;
    sum.map(|s| 255.0 * linear_to_srgb((s / count) as f32))
}

/// 10,000 texels to a pixel: every pixel is the texture's average in linear light, with no
/// aliasing (no pixel strays from it).
#[test]
fn extreme_minification_gives_the_average() {
    let gpu = Gpu::headless().expect("a GPU");
    let distance = 10_000.0 / footprint(1.0);
    let image = render_wall(&gpu, distance, Texturing::default());
    let expected = linear_mean(&TextureSet::ours().get(Surface::Grass).albedo);
    for y in 0..SIDE {
        for x in 0..SIDE {
            let got = pixel(&image, x, y);
            for c in 0..3 {
                assert!((got[c] as f32 - expected[c]).abs() <= 1.0, "pixel ({x}, {y}): {got:?} against {expected:?}");
            }
        }
    }
}

/// A flat normal map, (0.5, 0.5, 1) everywhere, perturbs nothing: the frame is the frame with
/// normal maps off.
#[test]
fn a_flat_normal_map_changes_nothing() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let flat = TexelImage { width: 1, height: 1, rgba: vec![128, 128, 255, 255] };
    let mut set = TextureSet::ours();
    for surface in Surface::all() {
        let images = set.get(surface).clone();
        if images.normal.is_some() {
            set = set.with(surface, SurfaceImages { normal: Some(flat.clone()), ..images });
        }
    }
    renderer.set_textures(set);
    let mut settings = Look::Full.settings();
    (settings.width, settings.height) = (320, 180);
    let render = |renderer: &mut Renderer, settings: &RenderSettings| {
        Shot::new(renderer, &race, CameraKind::Chase, 4.0, settings).render(&gpu, renderer).expect("render")
    };
    let mapped = render(&mut renderer, &settings);
    settings.texturing = settings.texturing.map(|t| Texturing { normal_maps: false, ..t });
    let unmapped = render(&mut renderer, &settings);
    let (stats, _) = nvmc_tests::flip(&unmapped, &mapped);
    assert!(stats.mean <= 0.001, "FLIP {:.5} between a flat normal map and none", stats.mean);
}

/// Book-named images of our own: a checker for the road, stripes for the facades, a plain grass.
fn book_named_folder() -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("nvmc-book-named-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let save = |name: &str, image: image::RgbImage| image.save(dir.join(name)).unwrap();
    save(
        "street4.png",
        image::RgbImage::from_fn(64, 64, |x, y| {
            if (x / 16 + y / 16) % 2 == 0 { image::Rgb([40, 40, 40]) } else { image::Rgb([200, 200, 60]) }
        }),
    );
    save("grass_tile_003_col.png", image::RgbImage::from_pixel(4, 4, image::Rgb([90, 160, 70])));
    for (n, colour) in [[200, 80, 80], [80, 200, 80], [80, 80, 200]].into_iter().enumerate() {
        // Upright: a dark band at the top of each image.
        save(
            &format!("facade{}.jpg", n + 1),
            image::RgbImage::from_fn(64, 48, |_, y| if y < 12 { image::Rgb([20, 20, 20]) } else { image::Rgb(colour) }),
        );
    }
    dir
}

/// Goldens of textured frames: ours in the full look from the top and the driver's seat, the
/// book's chapter-4 race in the chapter-7 look, and book-named images of our own.
#[test]
fn textured_goldens() {
    let gpu = Gpu::headless().expect("a GPU");
    let tolerance = Tolerance { mean: 0.01, visible_share: 0.005 };
    let small = |look: Look| RenderSettings { width: 480, height: 270, ..look.settings() };
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    for camera in [CameraKind::Top, CameraKind::Driver] {
        let shot = Shot::new(&renderer, &race, camera, 6.0, &small(Look::Full));
        let image = shot.render(&gpu, &mut renderer).expect("render");
        assert_golden(&format!("textured-{}", format!("{camera:?}").to_lowercase()), &image, tolerance);
    }
    // The car side on, its livery's number and stripe and its tyres' tread.
    let shot = Shot::new(&renderer, &race, CameraKind::Photographer, 0.0, &small(Look::Full));
    assert_golden("textured-car-photographer", &shot.render(&gpu, &mut renderer).expect("render"), tolerance);
    let dir = book_named_folder();
    let (set, note) = TextureSet::from_book_folder(&dir, nvmc_scene::texture::DEFAULT_TEXTURE_BUDGET).unwrap();
    assert!(note.is_some_and(|n| n.contains("concreteplane2k.jpg")), "the roofs fall back to ours");
    renderer.set_textures(set.clone());
    let shot = Shot::new(&renderer, &race, CameraKind::Chase, 6.0, &small(Look::Book7_0));
    assert_golden("textured-book-named-chase", &shot.render(&gpu, &mut renderer).expect("render"), tolerance);
    std::fs::remove_dir_all(&dir).unwrap();

    let Some(book) = nvmc_tests::book_races_dir() else { return };
    let race = nvmc_scene::format::load_race(&book.join("race-chapter4.js")).expect("the chapter-4 race");
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    for camera in [CameraKind::Chase, CameraKind::Photographer] {
        let shot = Shot::new(&renderer, &race, camera, 6.0, &small(Look::Book7_0));
        let image = shot.render(&gpu, &mut renderer).expect("render");
        assert_golden(&format!("book-chapter4-textured-{}", format!("{camera:?}").to_lowercase()), &image, tolerance);
    }
    // Everything textured, with normal maps, from above and from the driver's seat.
    for camera in [CameraKind::Top, CameraKind::Driver] {
        let shot = Shot::new(&renderer, &race, camera, 6.0, &small(Look::Full));
        let image = shot.render(&gpu, &mut renderer).expect("render");
        assert_golden(&format!("book-chapter4-full-{}", format!("{camera:?}").to_lowercase()), &image, tolerance);
    }
    renderer.set_textures(set);
    let shot = Shot::new(&renderer, &race, CameraKind::Photographer, 6.0, &small(Look::Book7_0));
    assert_golden(
        "book-chapter4-book-named-photographer",
        &shot.render(&gpu, &mut renderer).expect("render"),
        tolerance,
    );
}

/// Reads mip level `level` of `texture` (RGBA8) back to the CPU.
fn read_level(gpu: &Gpu, texture: &wgpu::Texture, level: u32) -> Vec<[u8; 4]> {
    let (w, h) = ((texture.width() >> level).max(1), (texture.height() >> level).max(1));
    let row = (4 * w).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("level read-back"),
        size: (row * h) as u64,
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo { mip_level: level, ..texture.as_image_copy() },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(row), rows_per_image: None },
        },
        wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
    );
    gpu.queue.submit([encoder.finish()]);
    buffer.slice(..).map_async(wgpu::MapMode::Read, |r| r.expect("maps"));
    gpu.device.poll(wgpu::PollType::wait_indefinitely()).expect("polls");
    let bytes = buffer.slice(..).get_mapped_range().expect("mapped").to_vec();
    (0..h as usize)
        .flat_map(|y| (0..w as usize).map(move |x| (y, x)))
        .map(|(y, x)| {
            let i = y * row as usize + 4 * x;
            [bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]
        })
        .collect()
}

fn upload(gpu: &Gpu, image: &TexelImage, format: wgpu::TextureFormat, normals: bool) -> wgpu::Texture {
    let mut mipmaps = nvmc_core::passes::mipmap::MipmapPass::new(&gpu.device);
    nvmc_core::surface_textures::upload(&gpu.device, &gpu.queue, &mut mipmaps, "test", image, format, normals)
}

/// book §7.3.2's pyramid, made on the GPU: each level averages, in linear light, exactly the area
/// of the level above it that it covers, so odd sizes lose no texel; normal maps stay unit.
#[test]
fn mip_levels_average_in_linear_light_and_lose_no_texel() {
    let gpu = Gpu::headless().expect("a GPU");
    // 1-texel black and white checks: a level average of 0.5 in linear light is 188 in sRGB,
    // where averaging the stored values would give 128.
    let checks = TexelImage {
        width: 4,
        height: 4,
        rgba: (0..16)
            .flat_map(|i| if (i % 4 + i / 4) % 2 == 0 { [0, 0, 0, 255] } else { [255, 255, 255, 255] })
            .collect(),
    };
    let texture = upload(&gpu, &checks, wgpu::TextureFormat::Rgba8UnormSrgb, false);
    assert_eq!(texture.mip_level_count(), 3);
    for level in [1, 2] {
        for texel in read_level(&gpu, &texture, level) {
            assert!(texel[0].abs_diff(188) <= 1, "level {level}: {texel:?}");
        }
    }
    // 5 × 3 texels of different greys: level 1 is 2 × 1, each texel 2.5 columns wide.
    let values: Vec<u8> = (0..15).map(|i| (i * 17) as u8).collect();
    let odd = TexelImage { width: 5, height: 3, rgba: values.iter().flat_map(|&v| [v, v, v, 255]).collect() };
    let texture = upload(&gpu, &odd, wgpu::TextureFormat::Rgba8UnormSrgb, false);
    let linear = |v: u8| srgb_to_linear(v as f32 / 255.0) as f64;
    let column_weight = |x: usize, half: usize| {
        let (start, end) = (2.5 * half as f64, 2.5 * (half + 1) as f64);
        ((x + 1) as f64).min(end) - (x as f64).max(start)
    };
    let level1 = read_level(&gpu, &texture, 1);
    for (half, texel) in level1.iter().enumerate() {
        let mut sum = 0.0;
        for (i, &v) in values.iter().enumerate() {
            sum += column_weight(i % 5, half).max(0.0) * linear(v);
        }
        let expected = 255.0 * linear_to_srgb((sum / 7.5) as f32);
        assert!((texel[0] as f32 - expected).abs() <= 1.0, "level 1 texel {half}: {texel:?} against {expected}");
    }
    let whole = 255.0 * linear_to_srgb((values.iter().map(|&v| linear(v)).sum::<f64>() / 15.0) as f32);
    let last = read_level(&gpu, &texture, 2)[0];
    assert!((last[0] as f32 - whole).abs() <= 1.0, "1 × 1: {last:?} against {whole}");

    // Normals tilted ±x cancel to (0, 0, 1); a map tilted one way keeps its unit length.
    let tilted = |x: f32| {
        let n = Vec3::new(x, 0.0, 1.0).normalize();
        [n.x, n.y, n.z].map(|c| (c * 127.0 + 128.0).round() as u8)
    };
    let (left, right) = (tilted(-0.6), tilted(0.6));
    let pair =
        TexelImage { width: 2, height: 1, rgba: [left, right].iter().flat_map(|t| [t[0], t[1], t[2], 255]).collect() };
    let texture = upload(&gpu, &pair, wgpu::TextureFormat::Rgba8Unorm, true);
    let mean = read_level(&gpu, &texture, 1)[0];
    assert!(mean[0].abs_diff(128) <= 1 && mean[1].abs_diff(128) <= 1 && mean[2] >= 254, "{mean:?}");
    let same = TexelImage {
        width: 2,
        height: 2,
        rgba: std::iter::repeat_n([right[0], right[1], right[2], 255], 4).flatten().collect(),
    };
    let texture = upload(&gpu, &same, wgpu::TextureFormat::Rgba8Unorm, true);
    let kept = read_level(&gpu, &texture, 1)[0];
    assert!(kept.iter().zip(&right).all(|(a, b)| a.abs_diff(*b) <= 1), "{kept:?} against {right:?}");
}

/// A 256² texture whose texel (x, y) holds (x, y, 0): a rendered pixel says which texel it sampled.
fn coordinate_texture() -> TexelImage {
    let rgba = (0..256u32).flat_map(|y| (0..256u32).flat_map(move |x| [x as u8, y as u8, 0, 255])).collect();
    TexelImage { width: 256, height: 256, rgba }
}

/// The texel of `uv` (metres: 256 texels a metre, repeating), as integer coordinates.
fn texel_of(uv: Vec2) -> [i32; 2] {
    let t = (uv * 256.0).floor();
    [(t.x as i32).rem_euclid(256), (t.y as i32).rem_euclid(256)]
}

/// How many texels apart two texels are, across the repeat.
fn texel_distance(a: [i32; 2], b: [i32; 2]) -> i32 {
    let wrap = |d: i32| d.rem_euclid(256).min((-d).rem_euclid(256));
    wrap(a[0] - b[0]).max(wrap(a[1] - b[1]))
}

/// book §7.3.3: interpolating uv linearly in screen space is wrong under perspective; the GPU
/// interpolates u/w and 1/w. A ground plane seen at a grazing angle through a texture of texel
/// coordinates shows, at every pixel, the texel the pixel's own ray meets (within the texel
/// boundary's rounding), while screen-space (affine) interpolation over the same two triangles
/// is off by many texels.
#[test]
fn textures_are_perspective_correct_at_a_grazing_angle() {
    let gpu = Gpu::headless().expect("a GPU");
    let (width, height) = (320u32, 180u32);
    let corners = [
        Vec3::new(-40.0, 0.0, -2.0),
        Vec3::new(40.0, 0.0, -2.0),
        Vec3::new(40.0, 0.0, -60.0),
        Vec3::new(-40.0, 0.0, -60.0),
    ];
    let uv = |p: Vec3| Vec2::new(p.x, -p.z);
    let mut mesh = Mesh::default();
    mesh.push_quad_with_uvs(corners, Vec3::Y, corners.map(uv));
    let mut renderer = Renderer::new(&gpu, &[Drawable::new(Part::Ground, mesh)], &[]);
    let image = SurfaceImages { albedo: coordinate_texture(), normal: None, source: "coordinates".into() };
    renderer.set_textures(TextureSet::ours().with(Surface::Grass, image));
    // Level 0 only, nearest texel: what a pixel shows is the texel at its centre's uv.
    let texturing = Texturing { filter: Filter::Nearest, mip_bias: -16.0, ..Texturing::default() };
    let settings = RenderSettings::textures_only(width, height, texturing);
    let lighting = settings.lighting.expect("lit");
    let eye = Vec3::new(0.0, 1.5, 0.0);
    let pitch = 10f32.to_radians();
    let look = glam::camera::rh::view::look_to_mat4(eye, Vec3::new(0.0, -pitch.sin(), -pitch.cos()), Vec3::Y);
    let projection = Projection::Perspective { fov_y: FOV_Y, near: 0.1, far: 100.0 };
    let view_proj = projection.matrix(width as f32 / height as f32, true) * look;
    let view = View { view_proj, car_frame: Mat4::IDENTITY, eye };
    let plan =
        renderer.plan_lit(CameraKind::Chase, &view, &settings, &lighting, offscreen::FORMAT, SceneLights::default());
    let frame = OffscreenTarget::new(&gpu, width, height).render(&gpu, &mut renderer, &plan).expect("render");

    let inverse = view_proj.inverse();
    let screen = |p: Vec3| {
        let clip = view_proj * p.extend(1.0);
        Vec2::new((clip.x / clip.w * 0.5 + 0.5) * width as f32, (0.5 - clip.y / clip.w * 0.5) * height as f32)
    };
    let triangles = [[0, 1, 2], [0, 2, 3]];
    let (mut compared, mut off, mut affine_error, mut affine_off) = (0, 0, 0i64, 0);
    for y in 0..height {
        for x in 0..width {
            let centre = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
            let ndc = Vec2::new(centre.x / width as f32 * 2.0 - 1.0, 1.0 - centre.y / height as f32 * 2.0);
            let near = inverse.project_point3(ndc.extend(1.0));
            let far = inverse.project_point3(ndc.extend(0.5));
            let direction = (far - near).normalize();
            if direction.y >= -1e-3 {
                continue;
            }
            let hit = near + direction * (-near.y / direction.y);
            if !(hit.x.abs() < 39.0 && hit.z < -2.5 && hit.z > -59.0) {
                continue;
            }
            let expected = texel_of(uv(hit));
            let shown = pixel(&frame, x, y);
            compared += 1;
            if texel_distance([shown[0] as i32, shown[1] as i32], expected) > 1 {
                off += 1;
            }
            // Screen-space barycentrics of the triangle holding the pixel.
            for triangle in triangles {
                let [a, b, c] = triangle.map(|i| screen(corners[i]));
                let area = (b - a).perp_dot(c - a);
                let (wb, wc) = ((centre - a).perp_dot(c - a) / area, (b - a).perp_dot(centre - a) / area);
                let wa = 1.0 - wb - wc;
                if wa >= 0.0 && wb >= 0.0 && wc >= 0.0 {
                    let [ua, ub, uc] = triangle.map(|i| uv(corners[i]));
                    let affine = ua * wa + ub * wb + uc * wc;
                    let error = ((affine - uv(hit)) * 256.0).abs().max_element();
                    affine_error += error as i64;
                    affine_off += (error > 1.0) as usize;
                    break;
                }
            }
        }
    }
    assert!(compared > (width * height / 3) as usize, "{compared} pixels on the plane");
    assert!(off * 1000 <= compared, "{off} of {compared} pixels show a texel more than one away");
    let affine_mean = affine_error as f64 / compared as f64;
    println!(
        "perspective-correct: {off} of {compared} pixels off by more than a texel; affine: {affine_off} off, {affine_mean:.0} texels on average"
    );
    assert!(affine_off * 2 > compared && affine_mean > 100.0, "affine interpolation would be visibly wrong here");
}

/// A wall of side 2 facing +z at `centre`, its uvs `uvs` at the corners (bottom-left first,
/// counter-clockwise).
fn wall_with_uvs(centre: Vec3, uvs: [Vec2; 4]) -> Mesh {
    let corners =
        [Vec3::new(-1.0, -1.0, 0.0), Vec3::new(1.0, -1.0, 0.0), Vec3::new(1.0, 1.0, 0.0), Vec3::new(-1.0, 1.0, 0.0)]
            .map(|c| c + centre);
    let mut mesh = Mesh::default();
    mesh.push_quad_with_uvs(corners, Vec3::Z, uvs);
    mesh
}

/// book §7.8.3: a tangent-space normal map tilted towards +u tilts the surface towards wherever
/// +u runs on it: on a wall whose uvs are mirrored (u running to the left, the tangent's w −1) the
/// bump turns the other way, and a wall whose uvs have no area (no tangent at all) still shades
/// finitely, as if flat. Lambert under a sun from the right: a bump towards the right is brighter.
#[test]
fn normal_maps_follow_mirrored_uvs_and_survive_degenerate_ones() {
    let gpu = Gpu::headless().expect("a GPU");
    let square = [Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0), Vec2::new(0.0, 1.0)];
    let mirrored = square.map(|uv| Vec2::new(1.0 - uv.x, uv.y));
    let degenerate = [Vec2::splat(0.5); 4];
    let walls = [
        (Vec3::new(-2.5, 0.0, -8.0), square),
        (Vec3::new(0.0, 0.0, -8.0), mirrored),
        (Vec3::new(2.5, 0.0, -8.0), degenerate),
    ];
    let drawables: Vec<Drawable> =
        walls.iter().map(|&(c, uvs)| Drawable::new(Part::Buildings, wall_with_uvs(c, uvs))).collect();
    let tilted = Vec3::new(0.5, 0.0, 0.75f32.sqrt());
    let encode = |n: Vec3| [n.x, n.y, n.z].map(|c| (c * 127.0 + 128.0).round() as u8);
    let image = |rgb: [u8; 3]| TexelImage {
        width: 4,
        height: 4,
        rgba: std::iter::repeat_n([rgb[0], rgb[1], rgb[2], 255], 16).flatten().collect(),
    };
    let render = |normal: Option<TexelImage>| {
        let mut renderer = Renderer::new(&gpu, &drawables, &[]);
        let images = SurfaceImages { albedo: image([200, 200, 200]), normal, source: "test".into() };
        renderer.set_textures(TextureSet::ours().with(Surface::Facade(0), images));
        let lighting = Lighting { model: ShadingModel::Lambert, tone_mapper: ToneMapper::Clamp, ..Lighting::default() };
        let settings = RenderSettings {
            width: 96,
            height: 32,
            edges: false,
            lighting: Some(lighting),
            texturing: Some(Texturing::default()),
            ..RenderSettings::default()
        };
        let projection = Projection::Perspective { fov_y: 0.4, near: 0.1, far: 100.0 };
        let view = View { view_proj: projection.matrix(3.0, true), car_frame: Mat4::IDENTITY, eye: Vec3::ZERO };
        let sun = nvmc_scene::lights::Sun { direction: Vec3::new(1.0, 0.0, 1.0).normalize(), color: Vec3::ONE };
        let lights = SceneLights { sun: Some(sun), ..SceneLights::default() };
        let plan = renderer.plan_lit(CameraKind::Chase, &view, &settings, &lighting, offscreen::FORMAT, lights);
        OffscreenTarget::new(&gpu, 96, 32).render(&gpu, &mut renderer, &plan).expect("render")
    };
    let bumped = render(Some(image(encode(tilted))));
    let flat = render(None);
    let at = |image: &Image, wall: usize| pixel(image, 16 + 32 * wall as u32, 16)[0] as i32;
    let (plain, mirror, none) = (at(&bumped, 0), at(&bumped, 1), at(&bumped, 2));
    let flat_value = at(&flat, 0);
    assert!(plain > flat_value + 10, "tilted towards the sun: {plain} against flat {flat_value}");
    assert!(mirror < flat_value - 10, "mirrored uvs tilt it away: {mirror} against flat {flat_value}");
    assert!(none > 0 && (none - flat_value).abs() <= 40, "no uv area: finite and lit ({none}, flat {flat_value})");
    assert_eq!(at(&flat, 1), flat_value, "without a normal map the walls agree");
}

/// An unlit frame reads no normal map, even with normal maps on: its pipelines sample colours
/// alone (and the lit frame of the same settings does read them).
#[test]
fn unlit_frames_read_no_normal_maps() {
    use nvmc_core::lit_variant::LitTexture;
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let textures = |model: ShadingModel| {
        let mut settings =
            RenderSettings::textures_only(160, 90, Texturing { normal_maps: true, ..Texturing::default() });
        settings.lighting = settings.lighting.map(|l| Lighting { model, ..l });
        let shot = Shot::new(&renderer, &race, CameraKind::Chase, 2.0, &settings);
        let mut kinds: Vec<LitTexture> = shot
            .plan
            .pipeline_keys()
            .iter()
            .filter_map(|(id, _)| match id {
                nvmc_core::plan::PipelineId::Lit(v) => Some(v.texture),
                _ => None,
            })
            .collect();
        kinds.sort();
        kinds.dedup();
        kinds
    };
    let unlit = textures(ShadingModel::Unlit);
    assert!(unlit.contains(&LitTexture::Albedo), "{unlit:?}");
    assert!(
        unlit
            .iter()
            .all(|t| matches!(t, LitTexture::None | LitTexture::Albedo | LitTexture::Model { normal_map: false })),
        "{unlit:?}"
    );
    let lit = textures(ShadingModel::Lambert);
    assert!(lit.iter().any(|t| matches!(t, LitTexture::NormalMapped(_))), "{lit:?}");
    assert!(lit.contains(&LitTexture::Model { normal_map: true }), "the tyres' tread: {lit:?}");
}

/// Only what the scene requires: an untextured frame makes no texture, and a textured one
/// uploads the surfaces its plan samples and no other (the chapter-7 look leaves the trees and
/// the tunnels in material colours).
#[test]
fn only_the_sampled_surfaces_are_uploaded() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let small = |look: Look| RenderSettings { width: 160, height: 90, ..look.settings() };
    let untextured = Shot::new(&renderer, &race, CameraKind::Chase, 2.0, &small(Look::Book6_3));
    assert!(untextured.plan.surfaces().is_empty());
    untextured.render(&gpu, &mut renderer).expect("render");
    assert!(renderer.surface_textures().is_none(), "no texture for an untextured frame");
    assert_eq!(renderer.uploaded(nvmc_core::plan::VertexInput::Textured), 0);

    let book_7 = Shot::new(&renderer, &race, CameraKind::Top, 2.0, &small(Look::Book7_0));
    let sampled = book_7.plan.surfaces();
    assert!(sampled.contains(&Surface::Grass) && sampled.contains(&Surface::Road), "{sampled:?}");
    assert!(sampled.iter().all(|s| s.book_file_name().is_some()), "only what the book textures: {sampled:?}");
    book_7.render(&gpu, &mut renderer).expect("render");
    let textures = renderer.surface_textures().expect("made for the textured frame");
    assert_eq!(textures.uploaded(), sampled.len());
    for surface in Surface::all() {
        assert_eq!(textures.levels(surface).is_some(), sampled.contains(&surface), "{surface:?}");
    }
    assert_eq!(renderer.model_textures().uploaded(), 0, "the book's chapter-7 car wears no maps");
    // The full look draws the car's maps: its livery, tread and lens images, each once.
    Shot::new(&renderer, &race, CameraKind::Chase, 2.0, &small(Look::Full))
        .render(&gpu, &mut renderer)
        .expect("render");
    assert_eq!(renderer.model_textures().uploaded(), 3);

    // Loading for the chapter-7 look uploads what the scene wears in it: the book's surfaces
    // (the default race has every one), not the bark, leaves or tunnel concrete.
    let mut loading = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let settings = small(Look::Book7_0);
    loading.precompile(&gpu, &book_7.plan.pipeline_keys(), settings.texturing.as_ref(), |_, _| {});
    let textures = loading.surface_textures().expect("uploaded while loading");
    let uploaded: Vec<Surface> = Surface::all().into_iter().filter(|&s| textures.levels(s).is_some()).collect();
    let book: Vec<Surface> = Surface::all().into_iter().filter(|s| s.book_file_name().is_some()).collect();
    assert_eq!(uploaded, book);
    assert_eq!(loading.model_textures().uploaded(), 0, "no car maps in the chapter-7 look");
}

/// The warm-up draws of textured variants (`Renderer::precompile` on a software rasteriser) use
/// the texture shapes each way of reading textures meets: with normal maps, the albedo-only
/// variants the power-of-two surfaces without one, the tangent-space ones the 256 × 192 facades,
/// the object-space one the road; without normal maps every shape goes to the albedo variants.
#[test]
fn warm_up_groups_follow_the_texture_shapes_each_variant_meets() {
    use nvmc_core::lit_variant::LitTexture;
    use nvmc_core::surface_textures::{SamplerKey, SurfaceTextures, bind_group_layout};
    use nvmc_scene::surface::NormalSpace;
    let gpu = Gpu::headless().expect("a GPU");
    let mut textures = SurfaceTextures::new(TextureSet::ours());
    for surface in Surface::all() {
        textures.prepare(&gpu.device, &gpu.queue, surface);
    }
    let layout = bind_group_layout(&gpu.device);
    let key = SamplerKey::of(&Texturing::default());
    let counts = |groups: Vec<(LitTexture, Vec<wgpu::BindGroup>)>| {
        let mut counts: Vec<(LitTexture, usize)> = groups.into_iter().map(|(t, g)| (t, g.len())).collect();
        counts.sort();
        counts
    };
    let mapped = counts(textures.warm_up_groups(&gpu.device, &gpu.queue, &layout, key, true));
    assert_eq!(
        mapped,
        [
            (LitTexture::Albedo, 1),
            (LitTexture::NormalMapped(NormalSpace::Tangent), 1),
            (LitTexture::NormalMapped(NormalSpace::Object), 1)
        ]
    );
    // Grass alone; the road and the facades with their (unread) normal maps; the facades are
    // not a power of two high.
    let unmapped = counts(textures.warm_up_groups(&gpu.device, &gpu.queue, &layout, key, false));
    assert_eq!(unmapped, [(LitTexture::Albedo, 3)]);
}
