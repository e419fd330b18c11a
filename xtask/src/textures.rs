//! `cargo xtask textures`: our own tiling textures (book §7.4), generated from integer hashes so
//! that every run writes the same bytes, into `assets/textures/`. Every noise octave repeats a
//! whole number of times across the image, so each texture tiles without a seam. Colour images
//! are sRGB; normal maps store a unit normal as 128 + 127 n (`normal_maps.wgsl`) with blue out of
//! the surface and green towards +v (up the image, as the images are flipped on load).

use std::path::{Path, PathBuf};

use glam::Vec3;
use image::{ImageEncoder, codecs::png::PngEncoder};

pub fn folder() -> PathBuf {
    crate::workspace_root().join("assets/textures")
}

/// A square grid of values that wraps at its edges.
pub(crate) struct Field {
    width: usize,
    height: usize,
    values: Vec<f32>,
}

impl Field {
    pub(crate) fn new(width: usize, height: usize, f: impl Fn(f32, f32) -> f32) -> Field {
        let mut values = Vec::with_capacity(width * height);
        for y in 0..height {
            for x in 0..width {
                values.push(f((x as f32 + 0.5) / width as f32, (y as f32 + 0.5) / height as f32));
            }
        }
        Field { width, height, values }
    }

    fn at(&self, x: isize, y: isize) -> f32 {
        let x = x.rem_euclid(self.width as isize) as usize;
        let y = y.rem_euclid(self.height as isize) as usize;
        self.values[y * self.width + x]
    }

    /// The normal map of this height field (heights in texels of relief per unit `strength`).
    pub(crate) fn normals(&self, strength: f32) -> Vec<[u8; 4]> {
        let mut texels = Vec::with_capacity(self.values.len());
        for y in 0..self.height as isize {
            for x in 0..self.width as isize {
                let du = 0.5 * (self.at(x + 1, y) - self.at(x - 1, y));
                // Rows run down the image; v runs up it.
                let dv = 0.5 * (self.at(x, y - 1) - self.at(x, y + 1));
                let n = Vec3::new(-du * strength, -dv * strength, 1.0).normalize();
                // normal_maps.wgsl's encoding: 0 is 128.
                let encode = |c: f32| (c * 127.0 + 128.0).round() as u8;
                texels.push([encode(n.x), encode(n.y), encode(n.z), 255]);
            }
        }
        texels
    }
}

/// A hash of a lattice point to [0, 1).
fn hash(x: i32, y: i32, seed: u32) -> f32 {
    let mut h =
        (x as u32).wrapping_mul(0x8da6_b343) ^ (y as u32).wrapping_mul(0xd816_3841) ^ seed.wrapping_mul(0xcb1a_b31f);
    h ^= h >> 13;
    h = h.wrapping_mul(0x5bd1_e995);
    h ^= h >> 15;
    (h & 0x00ff_ffff) as f32 / 16_777_216.0
}

/// Value noise over a lattice of `period` cells across [0, 1), wrapping at 1.
fn noise(u: f32, v: f32, period: (i32, i32), seed: u32) -> f32 {
    let (x, y) = (u * period.0 as f32, v * period.1 as f32);
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let smooth = |t: f32| t * t * (3.0 - 2.0 * t);
    let (sx, sy) = (smooth(fx), smooth(fy));
    let corner =
        |dx: i32, dy: i32| hash((x0 as i32 + dx).rem_euclid(period.0), (y0 as i32 + dy).rem_euclid(period.1), seed);
    let top = corner(0, 0) + (corner(1, 0) - corner(0, 0)) * sx;
    let bottom = corner(0, 1) + (corner(1, 1) - corner(0, 1)) * sx;
    top + (bottom - top) * sy
}

/// Octaves of noise, each at twice the frequency and half the weight; about [0, 1).
fn fbm(u: f32, v: f32, period: (i32, i32), octaves: u32, seed: u32) -> f32 {
    let (mut sum, mut weight, mut total) = (0.0, 1.0, 0.0);
    for octave in 0..octaves {
        let scale = 1 << octave;
        sum += weight * noise(u, v, (period.0 * scale, period.1 * scale), seed + octave);
        total += weight;
        weight *= 0.5;
    }
    sum / total
}

pub(crate) fn mix(a: Vec3, b: Vec3, t: f32) -> Vec3 {
    a + (b - a) * t.clamp(0.0, 1.0)
}

/// A display-sRGB colour, 0–255 a channel.
pub(crate) fn rgb(r: u8, g: u8, b: u8) -> Vec3 {
    Vec3::new(r as f32, g as f32, b as f32) / 255.0
}

fn texel(c: Vec3) -> [u8; 4] {
    let c = c.clamp(Vec3::ZERO, Vec3::ONE) * 255.0;
    [c.x.round() as u8, c.y.round() as u8, c.z.round() as u8, 255]
}

pub(crate) fn image(width: usize, height: usize, f: impl Fn(f32, f32, usize, usize) -> Vec3) -> Vec<[u8; 4]> {
    let mut texels = Vec::with_capacity(width * height);
    for y in 0..height {
        for x in 0..width {
            texels.push(texel(f((x as f32 + 0.5) / width as f32, (y as f32 + 0.5) / height as f32, x, y)));
        }
    }
    texels
}

/// One generated image: its file name and PNG bytes.
pub struct Generated {
    pub name: &'static str,
    pub png: Vec<u8>,
}

pub(crate) fn png(name: &'static str, width: usize, texels: &[[u8; 4]]) -> Generated {
    let mut bytes = Vec::new();
    let height = texels.len() / width;
    PngEncoder::new(&mut bytes)
        .write_image(texels.as_flattened(), width as u32, height as u32, image::ExtendedColorType::Rgba8)
        .expect("encoding into memory");
    Generated { name, png: bytes }
}

const SIDE: usize = 256;

fn grass() -> Generated {
    let field = |u: f32, v: f32, x: usize, y: usize| {
        let patches = fbm(u, v, (4, 4), 4, 11);
        let blades = hash(x as i32, y as i32, 12);
        let base = mix(rgb(58, 92, 34), rgb(96, 128, 48), patches);
        base * (0.8 + 0.35 * blades)
    };
    png("grass.png", SIDE, &image(SIDE, SIDE, field))
}

/// The asphalt's relief, shared by its colour and its normal map.
fn asphalt_height(u: f32, v: f32) -> f32 {
    0.6 * fbm(u, v, (32, 32), 3, 21) + 0.4 * noise(u, v, (128, 128), 22)
}

/// Across the road (u) with curbs at both ends, white edge lines and a dashed centre line; one
/// tile is as long as the road is wide.
fn road() -> Generated {
    let field = |u: f32, v: f32, _: usize, _: usize| {
        let grain = asphalt_height(u, v);
        let mut c = mix(rgb(52, 52, 56), rgb(92, 90, 88), grain);
        let stains = fbm(u, v, (2, 2), 3, 23);
        c *= 0.85 + 0.25 * stains;
        let paint = rgb(226, 226, 218) * (0.9 + 0.1 * grain);
        if (0.05..0.075).contains(&u) || (0.925..0.95).contains(&u) {
            c = paint;
        }
        // Pattern edges stay off the tile's own edges, where the seam test looks.
        if (0.49..0.51).contains(&u) && (0.25..0.75).contains(&v) {
            c = paint;
        }
        if !(0.035..0.965).contains(&u) {
            // Kerb stones, red and white, four to a tile.
            let red = (v * 4.0 + 0.5).floor() as i32 % 2 == 0;
            c = if red { rgb(176, 40, 36) } else { rgb(224, 224, 220) } * (0.9 + 0.1 * grain);
        }
        c
    };
    png("road.png", SIDE, &image(SIDE, SIDE, field))
}

fn road_normal() -> Generated {
    png("road_normal.png", SIDE, &Field::new(SIDE, SIDE, asphalt_height).normals(3.0))
}

/// A facade tile (`surface::FACADE_TILE_METRES`, 8 × 6 m: two windows across, two floors up) at
/// 32 texels a metre; `style` 0 brick, 1 concrete panels, 2 glass and steel.
const FACADE_SIZE: (usize, usize) = (256, 192);

/// 1 inside a window, 0 outside; windows 2 m wide and 1.6 m tall, centred in 4 × 3 m cells.
fn window(u: f32, v: f32) -> bool {
    let (cx, cy) = ((u * 2.0).fract(), (v * 2.0).fract());
    (0.25..0.75).contains(&cx) && (0.3..0.83).contains(&cy)
}

/// Relief of a facade: joints and windows recessed.
fn facade_height(style: u8, u: f32, v: f32) -> f32 {
    if window(u, v) {
        return 0.0;
    }
    let (metres_u, metres_v) = (u * 8.0, v * 6.0);
    match style {
        0 => {
            // Bricks 0.25 × 0.0625 m... at 32 texels a metre: 8 × 3 texels, rows offset by half.
            let row = (metres_v / 0.1875).floor();
            let offset = if row as i32 % 2 == 0 { 0.0 } else { 0.125 };
            let (bu, bv) = (((metres_u + offset) / 0.25).fract(), (metres_v / 0.1875).fract());
            let joint = bu < 0.12 || bv < 0.2;
            if joint { 0.3 } else { 1.0 }
        }
        1 => {
            let (pu, pv) = ((metres_u / 2.0).fract(), (metres_v / 1.5).fract());
            let joint = pu < 0.02 || pv < 0.03;
            if joint { 0.4 } else { 1.0 - 0.1 * fbm(u, v, (16, 12), 2, 31) }
        }
        _ => {
            let mullion = (metres_u / 1.0).fract() < 0.06 || (metres_v / 3.0).fract() < 0.05;
            if mullion { 1.0 } else { 0.6 }
        }
    }
}

fn facade_color(style: u8, u: f32, v: f32, x: usize, y: usize) -> Vec3 {
    let h = facade_height(style, u, v);
    let speckle = hash(x as i32, y as i32, 40 + style as u32);
    let weather = fbm(u, v, (4, 3), 3, 41 + style as u32);
    if window(u, v) {
        // Sky reflected in the upper part of the glass, the room behind the lower.
        let (_, cy) = ((u * 2.0).fract(), (v * 2.0).fract());
        let glass = mix(rgb(120, 150, 176), rgb(40, 52, 66), (0.83 - cy) / 0.53);
        return glass * (0.9 + 0.1 * weather);
    }
    let (face, joint) = match style {
        0 => (mix(rgb(150, 66, 44), rgb(176, 92, 60), speckle), rgb(190, 184, 170)),
        1 => (mix(rgb(168, 164, 156), rgb(196, 192, 184), weather), rgb(96, 94, 90)),
        _ => (rgb(70, 78, 86), rgb(70, 78, 86)),
    };
    let c = if h < 0.5 && style != 2 { joint } else { face };
    let c = if style == 2 && h > 0.9 { rgb(150, 156, 162) } else { c };
    c * (0.85 + 0.15 * weather)
}

fn facade(style: u8) -> [Generated; 2] {
    let names = [
        ("facade1.png", "facade1_normal.png"),
        ("facade2.png", "facade2_normal.png"),
        ("facade3.png", "facade3_normal.png"),
    ];
    let (name, normal_name) = names[style as usize];
    let (w, h) = FACADE_SIZE;
    // Image rows run down while v runs up the wall: row 0 is v = 1.
    let colour = image(w, h, |u, down, x, y| facade_color(style, u, 1.0 - down, x, y));
    let relief = Field::new(w, h, |u, down| facade_height(style, u, 1.0 - down));
    [png(name, w, &colour), png(normal_name, w, &relief.normals(4.0))]
}

fn roof() -> Generated {
    let field = |u: f32, v: f32, x: usize, y: usize| {
        let gravel = hash(x as i32, y as i32, 51);
        let tone = fbm(u, v, (8, 8), 4, 52);
        mix(rgb(86, 84, 80), rgb(132, 128, 120), 0.6 * tone + 0.4 * gravel)
    };
    png("roof.png", SIDE, &image(SIDE, SIDE, field))
}

fn concrete() -> Generated {
    let field = |u: f32, v: f32, x: usize, y: usize| {
        let tone = fbm(u, v, (4, 4), 5, 61);
        let pores = hash(x as i32, y as i32, 62);
        // Formwork boards every metre of the 4 m tile.
        let board = ((v * 4.0).fract() < 0.015) as i32 as f32;
        mix(rgb(120, 118, 112), rgb(162, 160, 152), tone) * (0.92 + 0.1 * pores) * (1.0 - 0.3 * board)
    };
    png("concrete.png", SIDE, &image(SIDE, SIDE, field))
}

fn bark() -> Generated {
    let (w, h) = (128, 256);
    let field = |u: f32, v: f32, _: usize, _: usize| {
        // Furrows run up the trunk: noise stretched along v.
        let furrows = fbm(u, v, (12, 2), 4, 71);
        let fine = noise(u, v, (48, 16), 72);
        mix(rgb(52, 36, 24), rgb(112, 84, 58), 0.7 * furrows + 0.3 * fine)
    };
    png("bark.png", w, &image(w, h, field))
}

fn leaves() -> Generated {
    let field = |u: f32, v: f32, x: usize, y: usize| {
        let clumps = fbm(u, v, (8, 8), 4, 81);
        let glint = hash(x as i32, y as i32, 82);
        mix(rgb(20, 70, 36), rgb(70, 140, 60), clumps) * (0.85 + 0.3 * glint * glint)
    };
    png("leaves.png", SIDE, &image(SIDE, SIDE, field))
}

/// Every image of ours, in `nvmc_scene::surface::our_file_names` order.
pub fn generate() -> Vec<Generated> {
    let [f1, f1n] = facade(0);
    let [f2, f2n] = facade(1);
    let [f3, f3n] = facade(2);
    vec![grass(), road(), road_normal(), f1, f1n, f2, f2n, f3, f3n, roof(), concrete(), bark(), leaves()]
}

pub fn write(folder: &Path) -> Result<String, String> {
    std::fs::create_dir_all(folder).map_err(|e| format!("{}: {e}", folder.display()))?;
    let images = generate();
    for image in &images {
        let path = folder.join(image.name);
        std::fs::write(&path, &image.png).map_err(|e| format!("{}: {e}", path.display()))?;
    }
    let bytes: usize = images.iter().map(|i| i.png.len()).sum();
    Ok(format!("wrote {} textures ({} KiB) into {}", images.len(), bytes / 1024, folder.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generator_is_deterministic_and_matches_the_checked_in_images() {
        let first = generate();
        let second = generate();
        let names: Vec<&str> = first.iter().map(|g| g.name).collect();
        assert_eq!(names, nvmc_scene::surface::our_file_names(), "the scene builds in every image, in order");
        for (a, b) in first.iter().zip(&second) {
            assert!(a.png == b.png, "{}: two runs of the generator differ", a.name);
            let path = folder().join(a.name);
            let on_disk = std::fs::read(&path)
                .unwrap_or_else(|e| panic!("{}: {e}; run `cargo xtask textures` to generate it", path.display()));
            assert!(on_disk == a.png, "{} differs from its generator; run `cargo xtask textures`", path.display());
        }
    }

    /// Each image meets itself across both edges: the mean step from the last column to the
    /// first (and the last row to the first) is no larger than between some neighbouring pair of
    /// columns (rows) inside it, so the seam looks like any other place of the pattern.
    #[test]
    fn every_texture_tiles_without_a_seam() {
        for generated in generate() {
            let image = nvmc_scene::texture::decode(generated.name, &generated.png, 1 << 30).unwrap();
            let (w, h) = (image.width as usize, image.height as usize);
            let at = |x: usize, y: usize| {
                let i = 4 * (y % h * w + x % w);
                Vec3::new(image.rgba[i] as f32, image.rgba[i + 1] as f32, image.rgba[i + 2] as f32)
            };
            let column_step =
                |x: usize| (0..h).map(|y| (at(x, y) - at(x + 1, y)).abs().element_sum()).sum::<f32>() / h as f32;
            let row_step =
                |y: usize| (0..w).map(|x| (at(x, y) - at(x, y + 1)).abs().element_sum()).sum::<f32>() / w as f32;
            let worst_inside_u = (0..w - 1).map(column_step).fold(0.0, f32::max);
            let worst_inside_v = (0..h - 1).map(row_step).fold(0.0, f32::max);
            let (seam_u, seam_v) = (column_step(w - 1), row_step(h - 1));
            assert!(
                seam_u <= worst_inside_u + 1.0,
                "{}: a seam across u ({seam_u} against {worst_inside_u})",
                generated.name
            );
            assert!(
                seam_v <= worst_inside_v + 1.0,
                "{}: a seam across v ({seam_v} against {worst_inside_v})",
                generated.name
            );
        }
    }

    #[test]
    fn normal_maps_hold_unit_normals_facing_out() {
        for generated in generate().into_iter().filter(|g| g.name.ends_with("_normal.png")) {
            let image = nvmc_scene::texture::decode(generated.name, &generated.png, 1 << 30).unwrap();
            for texel in image.rgba.chunks_exact(4) {
                let n = (Vec3::new(texel[0] as f32, texel[1] as f32, texel[2] as f32) - Vec3::splat(128.0)) / 127.0;
                assert!((n.length() - 1.0).abs() < 0.02 && n.z > 0.2, "{}: {n}", generated.name);
            }
        }
    }

    /// Windows are glass in the colour image and recessed in the relief, upright: their sill is
    /// nearer the bottom of the image than their lintel is to the top.
    #[test]
    fn facade_windows_sit_at_the_same_place_in_colour_and_relief() {
        let [colour, normal] = facade(0);
        let colour = nvmc_scene::texture::decode("c", &colour.png, 1 << 30).unwrap();
        let normal = nvmc_scene::texture::decode("n", &normal.png, 1 << 30).unwrap();
        let (w, h) = (colour.width as usize, colour.height as usize);
        let texel = |image: &nvmc_scene::texture::TexelImage, u: f32, v: f32| {
            let (x, y) = ((u * w as f32) as usize, ((1.0 - v) * h as f32) as usize);
            let i = 4 * (y * w + x);
            [image.rgba[i] as i32, image.rgba[i + 1] as i32, image.rgba[i + 2] as i32]
        };
        // u = 0.25 of the first window cell is the window's left edge; v = 0.28 is inside it.
        let glass = texel(&colour, 0.25, 0.28);
        assert!(glass[2] > glass[0], "glass is bluish: {glass:?}");
        let brick = texel(&colour, 0.05, 0.02);
        assert!(brick[0] > brick[2], "brick is reddish: {brick:?}");
        let tilt = |u: f32| (texel(&normal, u, 0.28)[0] - 128).abs();
        assert!(tilt(0.125 - 0.5 / w as f32).max(tilt(0.125)) > 10, "no relief at the window's edge");
        assert!(tilt(0.2) < 4, "the glass is flat");
        // The window spans v 0.15–0.415 of the tile: above v = 0.1 there is wall, at 0.45 too.
        assert!(texel(&colour, 0.25, 0.1)[0] > texel(&colour, 0.25, 0.1)[2]);
        assert!(texel(&colour, 0.25, 0.45)[0] > texel(&colour, 0.25, 0.45)[2]);
    }
}
