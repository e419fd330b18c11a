//! The planner: derives a frame's views, textures and passes from the scene, the camera, the
//! lights and the settings, before anything executes. Adding a pass means a pass module in
//! `passes/` and its entry here. Pure description, like `plan`: no GPU object is made here.

use std::collections::BTreeMap;

use glam::Vec3;
use nvmc_scene::camera::CameraKind;
use nvmc_scene::lights::{LightList, SceneLights};
use nvmc_scene::world::Part;

use crate::lit_variant::{self, LitOutput, LitTexture, LitVariant, ShadowLookup};
use crate::plan::{
    ColorAttachment, DepthAttachment, Draw, FramePlan, HDR_FORMAT, Kept, LightingPlan, LocalCaster, LocalLight,
    LocalShadowPlan, MeshSummary, MirrorPlan, OutputPlan, PassPlan, PipelineId, Placement, ReflectionPlan, ShadowPlan,
    SkyPlan, Target, TextureDesc, TextureId, TexturePlan, TextureSize, View, ViewId, ViewPlan,
};
use crate::settings::{
    AmbientSource, CubeContent, DepthPrecision, Lighting, MirrorSettings, ReflectionCube, Reflections, RenderSettings,
    ShadowFormat, ShadowMode, Shadows, SkySource,
};
use nvmc_scene::mirror::Mirror;
use nvmc_scene::race::Aabb;
use nvmc_scene::shadow;

use nvmc_scene::material::ShadingModel;

/// What the device can do that changes a plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capabilities {
    pub depth32_stencil8: bool,
    /// Depth clamped rather than clipped (wgpu's `DEPTH_CLIP_CONTROL`): shadow volumes reach
    /// infinity past the far plane.
    pub unclipped_depth: bool,
}

/// The sky colour of the chapters 2–5 clients (display values).
pub const CLEAR_COLOR: [f64; 4] = [0.4, 0.6, 0.8, 1.0];

/// The sky of a lit frame (linear): the book's blue by day, fading to a dark blue at night.
pub fn sky_color(lights: &SceneLights) -> Vec3 {
    let day = nvmc_scene::material::srgb_to_linear;
    let blue = Vec3::new(day(CLEAR_COLOR[0] as f32), day(CLEAR_COLOR[1] as f32), day(CLEAR_COLOR[2] as f32));
    let night = Vec3::new(0.004, 0.006, 0.015);
    let daylight = lights.sun.map_or(0.0, |sun| (sun.color.max_element() / 0.9).clamp(0.0, 1.0));
    night.lerp(blue, daylight)
}

fn opaque(color: Vec3) -> [f64; 4] {
    [color.x as f64, color.y as f64, color.z as f64, 1.0]
}

/// The analytic sky's cube faces, texels a side: 0.7° a texel, where the sky's brightness
/// changes over tens of degrees (the sun's disc is drawn apart, exactly).
pub const SKY_CUBE_SIZE: u32 = 128;

/// Mip levels of the sky's cube: 128² down to 4², the blur of the roughest reflections (each
/// level a box filter of the one above).
pub const SKY_CUBE_LEVELS: u32 = 6;

/// The bake passes of the analytic sky, one per cube face in layer order, and its mip passes.
const SKY_BAKE_PASSES: [&str; 6] = ["sky +X", "sky -X", "sky +Y", "sky -Y", "sky +Z", "sky -Z"];
const SKY_MIP_PASS: &str = "sky mips";

/// The dynamic reflection cube's views, one per face, its face passes (each seen from its face's
/// view, so one name serves frames that render different faces) and its mip passes.
const REFLECTION_VIEWS: [&str; 6] = ["cube +X", "cube -X", "cube +Y", "cube -Y", "cube +Z", "cube -Z"];
const REFLECTION_PASS: &str = "reflection face";
const REFLECTION_MIP_PASS: &str = "reflection mips";
/// Where the cube is rendered from, in car space: 1.5 m above the car's origin, as the book's
/// client does (peers.md). It lies inside the car, which the faces do not draw.
const REFLECTION_PROBE: Vec3 = Vec3::new(0.0, 1.5, 0.0);
/// The faces' projection (book §7.7.4: 90°, aspect 1; far 300, and near 0.1 as in its client).
const REFLECTION_NEAR: f32 = 0.1;
const REFLECTION_FAR: f32 = 300.0;

/// The mirror's pass and view.
const MIRROR_PASS: &str = "mirror";
/// The least area of the glass on screen, pixels, that is worth a pass: smaller, it is a dot.
const MIN_MIRROR_PIXELS: f32 = 4.0;

/// The mirror of `mirrors` a frame seen from `view` shows: the first on its camera's side of the
/// cabin (the rear-view mirror for the driver; outside ones for perspective cameras outside)
/// whose glass faces the eye and covers a few pixels on screen; with its mirrored camera.
fn seen_mirror(
    mirrors: &[Mirror],
    camera: CameraKind,
    view: &View,
    settings: &RenderSettings,
) -> Option<(Mirror, glam::Mat4)> {
    // The top view's parallel projection has no eye to mirror, and shows mirrors as dots.
    if camera == CameraKind::Top {
        return None;
    }
    let cockpit = camera == CameraKind::Driver;
    mirrors.iter().filter(|m| m.inside == cockpit).find_map(|mirror| {
        let mirrored = mirror.view_proj(view.view_proj, view.eye, view.car_frame, settings.reversed_z)?;
        let clip = mirror.world_corners(view.car_frame).map(|c| view.view_proj * c.extend(1.0));
        if clip.iter().all(|c| c.w > 0.0) {
            let pixel = |c: glam::Vec4| {
                glam::Vec2::new(c.x / c.w * settings.width as f32, c.y / c.w * settings.height as f32) / 2.0
            };
            let [a, b, c, d] = clip.map(pixel);
            let area = ((c - a).perp_dot(d - b) / 2.0).abs();
            if area < MIN_MIRROR_PIXELS {
                return None;
            }
        }
        Some((*mirror, mirrored))
    })
}

/// A cube map of `size`² faces with `levels` mip levels, rendered into and sampled.
fn cube_desc(size: u32, levels: u32) -> TextureDesc {
    TextureDesc {
        size: TextureSize::Fixed { width: size, height: size },
        format: HDR_FORMAT,
        mip_levels: levels,
        layers: 6,
        array: false,
        samples: 1,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
    }
}

/// The mip levels of a reflection cube of `size`² faces: down to 4² (a power of two).
pub fn reflection_levels(size: u32) -> u32 {
    size.max(4).ilog2() - 1
}

/// A pass that writes mip `level` of face `face` of `cube` with `draw`.
fn face_pass(
    name: &'static str,
    cube: TextureId,
    face: u32,
    level: u32,
    reads: Vec<TextureId>,
    draw: Draw,
) -> PassPlan {
    let target = Target::Layer { texture: cube, layer: face, level };
    PassPlan {
        name,
        view: None,
        color: Some(ColorAttachment { target, resolve: None, clear: Some([0.0; 4]), store: true }),
        depth: None,
        reads,
        draws: vec![draw],
    }
}

/// Each level after the first of each of `faces`, from the level above, level by level.
fn mip_passes(name: &'static str, cube: TextureId, levels: u32, faces: &[u32]) -> Vec<PassPlan> {
    (1..levels)
        .flat_map(|level| faces.iter().map(move |&face| (face, level)))
        .map(|(face, level)| face_pass(name, cube, face, level, vec![cube], Draw::SkyMip { face, level }))
        .collect()
}

/// The view of cube face `face` (+X, −X, +Y, −Y, +Z, −Z) from `probe`: what a cube lookup along
/// a direction of that face reads is what this view shows at that pixel, as wgpu's face table
/// lays faces out (the texel column along sc, the row along tc). That layout is a mirror image
/// of a right-handed camera's, so the view's determinant is −1 and its draws wind clockwise.
pub fn cube_face_view(probe: Vec3, face: u32, car_frame: glam::Mat4, reversed_z: bool) -> View {
    // (right = sc, up = −tc, forward = the major axis) per face.
    let (right, up, forward) = match face {
        0 => (-Vec3::Z, Vec3::Y, Vec3::X),
        1 => (Vec3::Z, Vec3::Y, -Vec3::X),
        2 => (Vec3::X, -Vec3::Z, Vec3::Y),
        3 => (Vec3::X, Vec3::Z, -Vec3::Y),
        4 => (Vec3::X, Vec3::Y, Vec3::Z),
        _ => (-Vec3::X, Vec3::Y, -Vec3::Z),
    };
    let rotation = glam::Mat3::from_cols(right, up, -forward).transpose();
    let look = glam::Mat4::from_mat3(rotation) * glam::Mat4::from_translation(-probe);
    let projection = nvmc_scene::camera::Projection::Perspective {
        fov_y: std::f32::consts::FRAC_PI_2,
        near: REFLECTION_NEAR,
        far: REFLECTION_FAR,
    };
    View { view_proj: projection.matrix(1.0, reversed_z) * look, car_frame, eye: probe }
}

const RENDER_ATTACHMENT_ONLY: wgpu::TextureUsages = wgpu::TextureUsages::RENDER_ATTACHMENT;

/// The sun's shadow texture, its passes and views: the book's one map, each cascade, the car's.
pub const SUN_SHADOW: &str = "sun shadow";
const SUN_SHADOW_DEPTH: &str = "sun shadow depth";
const CASCADE_PASSES: [&str; 4] = ["sun cascade 0", "sun cascade 1", "sun cascade 2", "sun cascade 3"];
const CAR_SHADOW_PASS: &str = "car shadow";
/// Texels a side of the car's own map, in a corner of its layer (a centimetre each): drawn every
/// frame, it costs what it rasterises.
const CAR_MAP_TEXELS: u32 = 512;
/// The Shadows panel's image of each sun map, its side and its pass.
pub const SHADOW_MAP_VIEW: &str = "shadow map view";
const SHADOW_MAP_VIEW_SIZE: u32 = 256;
const SHADOW_MAP_VIEW_PASS: &str = "shadow map view";
/// Shadow volumes' passes (book §8.5): the depth they are counted against, then the count.
pub const SUN_VOLUME_DEPTH_PASS: &str = "sun volume depth";
pub const SUN_VOLUMES_PASS: &str = "sun volumes";
/// The cascades' split between uniform (0) and logarithmic (1) splits.
const CASCADE_LAMBDA: f32 = 0.75;
/// How far the view may move inside a cascade before it is fitted again: a fifth of its sphere's
/// radius each side.
const CASCADE_MARGIN: f32 = 0.2;
/// Shadows end this far along the view, or at its far plane if that is nearer: a fixed distance,
/// so the cascades' sizes stay the same while the camera moves.
const MAX_SHADOW_DISTANCE: f32 = 300.0;

/// The meshes that cast the sun's shadow: everything but the ground and the road, which only
/// receive (nothing lies under them).
fn casts_shadow(mesh: &MeshSummary) -> bool {
    !matches!(mesh.part, Part::Ground | Part::Road) && mesh.triangles > 0
}

/// The world-space box of `meshes` seen with the car at `car_frame`.
fn world_bounds<'a>(meshes: impl Iterator<Item = &'a MeshSummary>, car_frame: glam::Mat4) -> Option<Aabb> {
    meshes
        .filter_map(|m| m.bounds.map(|b| if m.placement == Placement::Car { b.transformed(car_frame) } else { b }))
        .reduce(|a, b| Aabb { min: a.min.min(b.min), max: a.max.max(b.max) })
}

/// What a frame's sun shadow is before its passes exist: the plan's `ShadowPlan` and how lit
/// draws look it up.
struct ShadowSetup {
    plan: ShadowPlan,
    lookup: ShadowLookup,
}

/// The sun's shadow for a frame seen from `view` (book chapter 8), or None without a sun, with
/// shadows off or with nothing to cast one. The book's map is fitted to the scene and rendered
/// every frame; cascades are fitted to slices of the view and kept while `kept` shows the sun
/// where it was and the slice inside its cascade's margin; the car's map is rendered every frame.
fn plan_sun_shadow(
    scene: &[MeshSummary],
    view: &View,
    settings: &RenderSettings,
    shadows: &Shadows,
    lights: &SceneLights,
    kept: &Kept,
    caps: Capabilities,
) -> Option<ShadowSetup> {
    let shadows = shadows.clamped();
    let sun = lights.sun?.direction;
    let book = match shadows.mode {
        ShadowMode::Off => return None,
        // Without depth clamping the walls' ends at infinity would be clipped.
        ShadowMode::Volumes if !caps.unclipped_depth => return None,
        ShadowMode::Volumes => {
            let plan = ShadowPlan { shadows, sun, layers: Vec::new(), car: false, rendered: Vec::new() };
            return Some(ShadowSetup { plan, lookup: ShadowLookup::Stencil { sun_blocked: false } });
        }
        ShadowMode::Book => true,
        ShadowMode::Maps => false,
    };
    let filter = shadows.filter;
    let lookup = match shadows.format {
        ShadowFormat::Depth32 => ShadowLookup::Depth { filter, book },
        ShadowFormat::Rgba8 => ShadowLookup::Packed { filter, book },
    };
    let size = shadows.size;
    if book {
        let casters = world_bounds(scene.iter().filter(|m| m.part != Part::Ground), view.car_frame)?;
        let camera = shadow::book_sun_camera(sun, &casters, size);
        let plan = ShadowPlan { shadows, sun, layers: vec![camera], car: false, rendered: vec![0] };
        return Some(ShadowSetup { plan, lookup });
    }
    let statics = scene.iter().filter(|m| m.placement == Placement::World && casts_shadow(m));
    let car = world_bounds(scene.iter().filter(|m| m.placement == Placement::Car && casts_shadow(m)), view.car_frame);
    let Some(casters) = world_bounds(statics, view.car_frame) else {
        // Only the car casts: its map alone.
        let car = shadow::fit_around_in_corner(sun, &car?, size, CAR_MAP_TEXELS, filter.reach_texels() + 1.0);
        let plan = ShadowPlan {
            shadows: Shadows { cascades: 0, ..shadows },
            sun,
            layers: vec![car],
            car: true,
            rendered: vec![0],
        };
        return Some(ShadowSetup { plan, lookup });
    };
    let count = shadows.cascades;
    let layers = count + car.is_some() as u32;
    let kept = kept.sun_shadow.filter(|k| k.holds(sun, &shadows, layers));
    let corners = shadow::frustum_corners(view.view_proj, settings.reversed_z);
    let centroid = |range: std::ops::Range<usize>| corners[range].iter().copied().sum::<Vec3>() / 4.0;
    let (near_centre, far_centre) = (centroid(0..4), centroid(4..8));
    let forward = (far_centre - near_centre).normalize_or(Vec3::NEG_Z);
    let (near, far) = ((near_centre - view.eye).dot(forward), (far_centre - view.eye).dot(forward));
    let reach = far.min(MAX_SHADOW_DISTANCE).max(near * 1.01 + 1e-3);
    let splits = shadow::cascade_splits(near, reach, count, CASCADE_LAMBDA);
    let mut cameras = Vec::new();
    let mut rendered = Vec::new();
    for (k, pair) in splits.windows(2).enumerate() {
        let slice = shadow::frustum_slice(&corners, near, far, pair[0], pair[1]);
        let (centre, radius) = shadow::bounding_sphere(&slice);
        // Kept while it holds the slice and is not much larger than a fit would be (the view
        // narrowed or shortened).
        let reusable = kept.and_then(|kept| kept.cascades[k]).filter(|c| {
            shadow::covers(c, sun, centre, radius) && c.half_side <= 1.05 * radius * (1.0 + CASCADE_MARGIN)
        });
        match reusable {
            Some(camera) => cameras.push(camera),
            None => {
                cameras.push(shadow::fit_cascade(sun, centre, radius, CASCADE_MARGIN, &casters, size));
                rendered.push(k as u32);
            }
        }
    }
    if let Some(car) = car {
        cameras.push(shadow::fit_around_in_corner(sun, &car, size, CAR_MAP_TEXELS, filter.reach_texels() + 1.0));
        rendered.push(count);
    }
    let plan = ShadowPlan { shadows, sun, layers: cameras, car: car.is_some(), rendered };
    Some(ShadowSetup { plan, lookup })
}

/// The local lights' shadow texture (layer k `LocalShadowPlan::layers[k]`) and its passes.
pub const LOCAL_SHADOW: &str = "local shadow";
const HEADLIGHT_SHADOW_PASS: &str = "headlight shadow";
const LAMP_SHADOW_PASS: &str = "lamp shadow";

/// The local lights that cast shadows under our maps: with `shadows.headlights` every spot (the
/// headlights), and the
/// `shadows.lamps` lamps nearest the eye among those whose reach the view may see; None
/// otherwise.
fn plan_local_shadows(shadows: &Shadows, lights: &SceneLights, view: &View) -> Option<LocalShadowPlan> {
    let shadows = shadows.clamped();
    if shadows.mode != ShadowMode::Maps {
        return None;
    }
    let size = crate::settings::LOCAL_SHADOW_SIZE;
    // The normal offset in texels, as metres per metre from the light: a texel spans
    // 2 tan(half-angle) / size radians.
    let per_metre = |half_angle: f32| shadows.bias.normal * 2.0 * half_angle.tan() / size as f32;
    let (mut layers, mut casters) = (Vec::new(), Vec::new());
    let spots = if shadows.headlights { crate::settings::MAX_SPOT_SHADOWS as usize } else { 0 };
    for (i, spot) in lights.spots.iter().enumerate().take(spots) {
        let half_angle = spot.cos_cutoff.clamp(-1.0, 1.0).acos().min(80f32.to_radians());
        let first_layer = layers.len() as u32;
        casters.push(LocalCaster {
            light: LocalLight::Spot(i as u32),
            first_layer,
            normal_per_metre: per_metre(half_angle),
        });
        layers.push(shadow::spot_camera(spot.position, spot.direction, half_angle, spot.range));
    }
    let reach =
        |position: Vec3, range: f32| Aabb { min: position - Vec3::splat(range), max: position + Vec3::splat(range) };
    let mut lamps: Vec<(f32, usize)> = (lights.points.iter().enumerate())
        .filter(|(_, lamp)| view.may_see_box(&reach(lamp.position, lamp.range), Placement::World))
        .map(|(i, lamp)| (lamp.position.distance_squared(view.eye), i))
        .collect();
    lamps.sort_by(|a, b| a.0.total_cmp(&b.0));
    for &(_, i) in lamps.iter().take(shadows.lamps as usize) {
        let lamp = &lights.points[i];
        let first_layer = layers.len() as u32;
        let normal_per_metre = per_metre(std::f32::consts::FRAC_PI_4);
        casters.push(LocalCaster { light: LocalLight::Point(i as u32), first_layer, normal_per_metre });
        layers.extend(shadow::cube_cameras(lamp.position, lamp.range));
    }
    (!casters.is_empty()).then_some(LocalShadowPlan { layers, casters, size })
}

/// The passes that render every layer of `plan` into `texture`, anew each frame (the car and
/// its headlights move): a headlight's map without the car its lamps sit in, a lamp's faces with
/// the car but without the lamp posts, whose heads hold the lamps.
fn local_shadow_passes(
    builder: &mut Builder,
    scene: &[MeshSummary],
    view: &View,
    plan: &LocalShadowPlan,
    slope_bias: f32,
    texture: TextureId,
) -> Vec<PassPlan> {
    let pipeline = PipelineId::ShadowCaster { packed: false, slope_bias: slope_bias.to_bits() };
    let mut passes = Vec::new();
    for caster in &plan.casters {
        let (name, faces, holder) = match caster.light {
            LocalLight::Spot(_) => (HEADLIGHT_SHADOW_PASS, 1, Placement::Car),
            LocalLight::Point(_) => (LAMP_SHADOW_PASS, 6, Placement::World),
        };
        let holds_the_light = |m: &MeshSummary| match holder {
            Placement::Car => m.placement == Placement::Car,
            Placement::World => m.part == Part::Lamps,
        };
        for layer in caster.first_layer..caster.first_layer + faces {
            let light = View { view_proj: plan.layers[layer as usize], car_frame: view.car_frame, eye: view.eye };
            let id = builder.view(name, light);
            let draws = scene
                .iter()
                .filter(|m| casts_shadow(m) && !holds_the_light(m) && light.may_see(m))
                .map(|m| Draw::Mesh { pipeline, mesh: m.handle })
                .collect();
            let depth = DepthAttachment { texture, layer: Some(layer), clear: Some(1.0), store: true };
            passes.push(PassPlan { name, view: Some(id), color: None, depth: Some(depth), reads: Vec::new(), draws });
        }
    }
    passes
}

/// The passes that render `plan`'s layers this frame into `texture` (and through `depth` for
/// the RGBA8 map), each seen from its light camera. A map in a corner of its layer (the car's)
/// clears only that corner: a pass's clear would fill the whole layer each frame.
fn shadow_passes(
    builder: &mut Builder,
    scene: &[MeshSummary],
    view: &View,
    plan: &ShadowPlan,
    texture: TextureId,
    depth: Option<TextureId>,
) -> Vec<PassPlan> {
    let packed = depth.is_some();
    let pipeline = PipelineId::ShadowCaster { packed, slope_bias: plan.shadows.bias.slope.to_bits() };
    let book = plan.shadows.mode == ShadowMode::Book;
    plan.rendered
        .iter()
        .map(|&layer| {
            let car_layer = plan.car && layer as usize == plan.layers.len() - 1;
            let name = if book {
                SUN_SHADOW
            } else if car_layer {
                CAR_SHADOW_PASS
            } else {
                CASCADE_PASSES[layer as usize]
            };
            let camera = &plan.layers[layer as usize];
            let light = View { view_proj: camera.view_proj, car_frame: view.car_frame, eye: view.eye };
            let id = builder.view(name, light);
            let in_corner = camera.extent < 1.0;
            let corner_clear = Draw::CornerClear { packed, extent: camera.extent.to_bits() };
            let draws = in_corner
                .then_some(corner_clear)
                .into_iter()
                .chain(
                    scene
                        .iter()
                        .filter(|m| casts_shadow(m))
                        .filter(|m| book || (m.placement == Placement::Car) == car_layer)
                        .filter(|m| light.may_see(m))
                        .map(|m| Draw::Mesh { pipeline, mesh: m.handle }),
                )
                .collect();
            let target = Target::Layer { texture, layer, level: 0 };
            let (color, depth) = match depth {
                Some(depth) => (
                    Some(ColorAttachment {
                        target,
                        resolve: None,
                        clear: (!in_corner).then_some([1.0; 4]),
                        store: true,
                    }),
                    DepthAttachment { texture: depth, layer: None, clear: Some(1.0), store: false },
                ),
                None => (
                    None,
                    DepthAttachment { texture, layer: Some(layer), clear: (!in_corner).then_some(1.0), store: true },
                ),
            };
            PassPlan { name, view: Some(id), color, depth: Some(depth), reads: Vec::new(), draws }
        })
        .collect()
}

/// The main camera's view: the first of every plan.
const MAIN_VIEW: ViewId = ViewId(0);

/// A plan under construction: textures are added as passes need them.
struct Builder {
    camera: CameraKind,
    settings: RenderSettings,
    output_format: wgpu::TextureFormat,
    views: Vec<ViewPlan>,
    textures: Vec<TexturePlan>,
}

impl Builder {
    fn new(camera: CameraKind, settings: &RenderSettings, output_format: wgpu::TextureFormat, view: &View) -> Builder {
        let views = vec![ViewPlan { name: "main", view: *view }];
        Builder { camera, settings: *settings, output_format, views, textures: Vec::new() }
    }

    /// Another view the plan's passes may be seen from.
    fn view(&mut self, name: &'static str, view: View) -> ViewId {
        self.views.push(ViewPlan { name, view });
        ViewId(self.views.len() as u8 - 1)
    }

    fn texture(&mut self, name: &'static str, desc: TextureDesc) -> TextureId {
        self.textures.push(TexturePlan { name, desc, kept: false });
        TextureId(self.textures.len() as u8 - 1)
    }

    /// A texture whose contents outlive the frame (see `TexturePlan::kept`).
    fn kept_texture(&mut self, name: &'static str, desc: TextureDesc) -> TextureId {
        self.textures.push(TexturePlan { name, desc, kept: true });
        TextureId(self.textures.len() as u8 - 1)
    }

    /// The depth buffer of the main view, cleared to the far plane and dropped after its pass.
    fn depth(&mut self, stencil: bool, caps: Capabilities, store: bool) -> DepthAttachment {
        let settings = self.settings;
        let format = depth_format(settings.depth, stencil, caps);
        let desc = TextureDesc::frame_sized(format, settings.msaa, wgpu::TextureUsages::RENDER_ATTACHMENT);
        let texture = self.texture("depth", desc);
        DepthAttachment { texture, layer: None, clear: Some(if settings.reversed_z { 0.0 } else { 1.0 }), store }
    }

    /// A colour attachment that ends up in `destination`, through a multisampled texture
    /// resolved into it when the settings ask for MSAA.
    fn color(&mut self, format: wgpu::TextureFormat, destination: Target, clear: [f64; 4]) -> ColorAttachment {
        let samples = self.settings.msaa;
        if samples > 1 {
            let desc = TextureDesc::frame_sized(format, samples, wgpu::TextureUsages::RENDER_ATTACHMENT);
            let samples = self.texture("multisampled colour", desc);
            ColorAttachment {
                target: Target::Texture(samples),
                resolve: Some(destination),
                clear: Some(clear),
                store: false,
            }
        } else {
            ColorAttachment { target: destination, resolve: None, clear: Some(clear), store: true }
        }
    }

    fn finish(
        self,
        passes: Vec<PassPlan>,
        exports: Vec<TextureId>,
        scene: &[MeshSummary],
        lighting: Option<LightingPlan>,
    ) -> FramePlan {
        let mut meshes = scene.to_vec();
        meshes.sort_by_key(|m| m.handle);
        let settings = &self.settings;
        FramePlan {
            camera: self.camera,
            output: OutputPlan { width: settings.width, height: settings.height, format: self.output_format },
            reversed_z: settings.reversed_z,
            views: self.views,
            textures: self.textures,
            passes,
            exports,
            meshes,
            lighting,
        }
        .without_unread_passes()
    }
}

impl FramePlan {
    /// Plans the chapters 2–5 look: flat solids, their edges, and for the driver camera the
    /// stencil-masked cockpit.
    pub fn flat(
        scene: &[MeshSummary],
        camera: CameraKind,
        view: &View,
        settings: &RenderSettings,
        caps: Capabilities,
        output_format: wgpu::TextureFormat,
    ) -> FramePlan {
        let cockpit = camera == CameraKind::Driver;
        let mut draws = Vec::new();
        if cockpit {
            draws.push(Draw::Cabin { pipeline: PipelineId::CockpitMask });
        }
        let order = visible_front_to_back(scene, cockpit, view);
        for &mesh in &order {
            draws.push(Draw::Mesh {
                pipeline: PipelineId::Fill { masked: cockpit, under_edges: settings.edges },
                mesh: mesh.handle,
            });
        }
        if settings.edges {
            for &mesh in &order {
                draws.push(Draw::Mesh { pipeline: PipelineId::Edges { masked: cockpit }, mesh: mesh.handle });
            }
        }
        if cockpit {
            draws.push(Draw::Windshield);
        }
        let mut builder = Builder::new(camera, settings, output_format, view);
        let pass = PassPlan {
            name: "flat",
            view: Some(MAIN_VIEW),
            color: Some(builder.color(output_format, Target::Output, CLEAR_COLOR)),
            depth: Some(builder.depth(cockpit, caps, false)),
            reads: Vec::new(),
            draws,
        };
        builder.finish(vec![pass], Vec::new(), scene, None)
    }

    /// Plans a lit frame (book chapter 6): every visible mesh shaded by the lights that reach
    /// it. A draw's pipeline carries only the light kinds that reach that draw; the cockpit's
    /// cabin masks the lit draws. Where nothing but the tone map would read the HDR image (one
    /// sample per pixel, no separate pass asked for), the lit pass tone-maps in its own fragment
    /// shader and writes display colours; otherwise it shades into a 16-bit float texture that
    /// a tone-mapping pass reads.
    ///
    /// With a sky (`Lighting::sky`), it is drawn after the opaque draws where the depth is still
    /// the far plane's (book §7.7.3 draws it first with depth writes off; last, the depth test
    /// spares every covered pixel its lookup). The analytic sky's cube is kept across frames and
    /// baked, one pass per face, only when it holds no sky or another sky than `kept.sky`.
    /// Dynamic reflections render the faces of their kept cube the round robin of
    /// `kept.reflection` is at. With mirrors on, the first of `mirrors` the camera sees is drawn,
    /// its image rendered from its mirrored camera when `kept.mirror` is older than the
    /// settings' interval (book §7.6).
    #[allow(clippy::too_many_arguments)]
    pub fn lit(
        scene: &[MeshSummary],
        camera: CameraKind,
        view: &View,
        settings: &RenderSettings,
        lighting: &Lighting,
        caps: Capabilities,
        output_format: wgpu::TextureFormat,
        lights: SceneLights,
        mirrors: &[Mirror],
        kept: &Kept,
    ) -> FramePlan {
        let cockpit = camera == CameraKind::Driver;
        let fused = settings.msaa == 1 && !lighting.separate_tonemap;
        let output = if fused { LitOutput::Display(lighting.tone_mapper) } else { LitOutput::Hdr };
        let mut left_out = 0;
        let mut reaching = BTreeMap::new();
        let mut draws = Vec::new();
        if cockpit {
            // Display colours only where display colours are written.
            let cabin = if fused { PipelineId::CockpitMask } else { PipelineId::CabinStencil };
            draws.push(Draw::Cabin { pipeline: cabin });
        }
        let texturing = settings.texturing;
        let sky_ambient = (lighting.ambient == AmbientSource::Sky).then(|| lights.sky.params().irradiance());
        // The car reflects the environment (book §7.7.4) where it is shaded per fragment.
        let reflects = lighting.reflections != Reflections::Off;
        let shadow_setup = plan_sun_shadow(scene, view, settings, &lighting.shadows, &lights, kept, caps);
        let local_setup = plan_local_shadows(&lighting.shadows, &lights, view);
        let shadow_lookup = shadow_setup.as_ref().map(|s| s.lookup);
        // The book's look darkens every draw; ours takes the sun's light from draws it reaches.
        let book_shadow = shadow_lookup.and_then(ShadowLookup::filter_and_book).is_some_and(|(_, book)| book);
        // One lit draw of `mesh` seen from `view`. Each draw's pipeline has the code of the light
        // kinds that reach it and no other: llvmpipe runs both sides of a divergent branch, so
        // unused light code still costs.
        // `albedo_only`: unlit whatever the material, for the cube's `CubeContent::Albedo`.
        let mut lit_draw =
            |mesh: &MeshSummary, view: &View, output: LitOutput, masked: bool, mirrored: bool, albedo_only: bool| {
                let surface = texturing.and_then(|t| mesh.surface.filter(|s| t.textures(s.surface)));
                // A model's maps are drawn where every surface is (the book's chapter-7 car has none).
                let maps = texturing.and_then(|t| mesh.maps.filter(|_| !t.book_surfaces_only));
                let untextured_model =
                    texturing.and_then(|t| t.untextured_model).filter(|_| surface.is_none() && maps.is_none());
                let own_model = mesh.model.or(untextured_model).unwrap_or(lighting.model);
                let model = if albedo_only { ShadingModel::Unlit } else { own_model };
                // The mesh's light window, which all its draws share; an unlit draw evaluates none of it.
                let list = if own_model == ShadingModel::Unlit {
                    LightList::default()
                } else {
                    lights_reaching(mesh, &lights, view, &mut left_out)
                };
                let counts = if model == ShadingModel::Unlit { LightList::default().counts() } else { list.counts() };
                // An unlit draw has no use for a normal.
                let normal_maps = texturing.is_some_and(|t| t.normal_maps) && model != ShadingModel::Unlit;
                let texture = match (surface, maps) {
                    (Some(s), _) if normal_maps && s.normal_map => LitTexture::NormalMapped(s.surface.normal_space()),
                    (Some(_), _) => LitTexture::Albedo,
                    (None, Some(m)) => LitTexture::Model { normal_map: normal_maps && m.normal_map },
                    (None, None) => LitTexture::None,
                };
                let variant = LitVariant::new(model, counts, lighting.area, masked, output)
                    .with_texture(texture)
                    .with_sky_ambient(sky_ambient.is_some() && model != ShadingModel::Unlit)
                    .with_reflections(reflects && mesh.placement == Placement::Car && model != ShadingModel::Unlit)
                    .with_mirrored(mirrored)
                    .with_headlight_pattern(lighting.headlight_pattern);
                let shadowed = book_shadow || (counts.sun && model != ShadingModel::Unlit);
                // Shadow volumes are counted in the main view's stencil only.
                let lookup = shadow_lookup.filter(|l| !(mirrored && matches!(l, ShadowLookup::Stencil { .. })));
                // The lights of the draw's window that cast through maps of their own go first, so
                // that only their calls look the maps up.
                let mut list = list;
                let (mut points, mut spots) = (0, 0);
                if let Some(local) = local_setup.as_ref().filter(|_| model != ShadingModel::Unlit) {
                    list.points.sort_by_key(|&i| !local.casts(LocalLight::Point(i)));
                    // Spots that cast first, in the order of their layers.
                    let layer = |i: u32| local.caster(LocalLight::Spot(i)).map(|c| c.first_layer as usize);
                    list.spots.sort_by_key(|&i| layer(i).unwrap_or(usize::MAX));
                    points = list.points.iter().filter(|&&i| local.casts(LocalLight::Point(i))).count() as u16;
                    // The k-th spot call that looks its map up reads layer k, a constant
                    // (draw_lights.wgsl): the headlights come together and take the first layers in
                    // order, so that is every spot that casts.
                    spots = (list.spots.iter().enumerate()).take_while(|&(k, &i)| layer(i) == Some(k)).count() as u16;
                }
                let variant = variant
                    .with_shadow(lookup.filter(|_| shadowed).unwrap_or_default())
                    .with_shadow_view(lighting.shadows.view)
                    .with_local_shadows(points, spots);
                reaching.insert(mesh.handle, list);
                Draw::Mesh { pipeline: PipelineId::Lit(variant), mesh: mesh.handle }
            };
        // Under shadow volumes each draw the sun lights is drawn twice over its depth (book
        // §8.5): with the sun where no volume is, without it where one is.
        let mut volume_depth = Vec::new();
        for mesh in visible_front_to_back(scene, cockpit, view) {
            let draw = lit_draw(mesh, view, output, cockpit, false, false);
            draws.push(draw);
            if let Draw::Mesh { pipeline: PipelineId::Lit(v), mesh } = draw
                && let ShadowLookup::Stencil { .. } = v.shadow
            {
                volume_depth.push(Draw::Mesh { pipeline: PipelineId::VolumeDepth, mesh });
                let blocked = v.with_shadow(ShadowLookup::Stencil { sun_blocked: true });
                draws.push(Draw::Mesh { pipeline: PipelineId::Lit(blocked), mesh });
            }
        }
        let sky = sky_color(&lights);
        let mut builder = Builder::new(camera, settings, output_format, view);
        let mut passes = Vec::new();
        let mut exports = Vec::new();
        // Book chapter 8: the sun's maps before every pass that looks them up.
        let shadow_texture =
            shadow_setup.as_ref().filter(|s| s.plan.shadows.mode != ShadowMode::Volumes).map(|setup| {
                let plan = &setup.plan;
                let (format, packed) = match plan.shadows.format {
                    ShadowFormat::Depth32 => (wgpu::TextureFormat::Depth32Float, false),
                    ShadowFormat::Rgba8 => (crate::plan::PACKED_SHADOW_FORMAT, true),
                };
                let size = plan.shadows.size;
                let desc = TextureDesc {
                    size: TextureSize::Fixed { width: size, height: size },
                    format,
                    mip_levels: 1,
                    layers: plan.layers.len() as u32,
                    array: true,
                    samples: 1,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
                };
                // The book's map is drawn anew every frame; cascades are kept between their fits.
                let texture = match plan.shadows.mode {
                    ShadowMode::Book => builder.texture(SUN_SHADOW, desc),
                    _ => builder.kept_texture(SUN_SHADOW, desc),
                };
                let depth_desc = TextureDesc {
                    format: wgpu::TextureFormat::Depth32Float,
                    layers: 1,
                    array: false,
                    usage: RENDER_ATTACHMENT_ONLY,
                    ..desc
                };
                let depth = packed.then(|| builder.texture(SUN_SHADOW_DEPTH, depth_desc));
                passes.extend(shadow_passes(&mut builder, scene, view, plan, texture, depth));
                // The Shadows panel's view of the maps themselves.
                if plan.shadows.show_maps {
                    let size = TextureSize::Fixed { width: SHADOW_MAP_VIEW_SIZE, height: SHADOW_MAP_VIEW_SIZE };
                    let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
                    let image = TextureDesc { size, format: wgpu::TextureFormat::Rgba8Unorm, usage, ..desc };
                    let shown = builder.kept_texture(SHADOW_MAP_VIEW, image);
                    // The caller reads it after the frame; no pass does.
                    exports.push(shown);
                    for (layer, camera) in (0..).zip(&plan.layers) {
                        let draw = Draw::ShadowMapView { packed, layer, extent: camera.extent.to_bits() };
                        passes.push(face_pass(SHADOW_MAP_VIEW_PASS, shown, layer, 0, vec![texture], draw));
                    }
                }
                texture
            });
        let local_texture = local_setup.as_ref().map(|plan| {
            let desc = TextureDesc {
                size: TextureSize::Fixed { width: plan.size, height: plan.size },
                format: wgpu::TextureFormat::Depth32Float,
                mip_levels: 1,
                layers: plan.layers.len() as u32,
                array: true,
                samples: 1,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            };
            let texture = builder.texture(LOCAL_SHADOW, desc);
            let slope = lighting.shadows.clamped().bias.slope;
            passes.extend(local_shadow_passes(&mut builder, scene, view, plan, slope, texture));
            texture
        });
        // The cube the sky is drawn from and static reflections show: the photographs where they
        // are drawn, otherwise the analytic sky, even when only the reflections show it.
        let source = match (lighting.sky, lighting.reflections) {
            (SkySource::Off, Reflections::Static) => Some(SkySource::Analytic),
            (SkySource::Off, _) => None,
            (source, _) => Some(source),
        };
        let sky_plan = source.map(|source| {
            let bakes = source == SkySource::Analytic && kept.sky != Some(lights.sky);
            SkyPlan { source, sky: lights.sky, bakes, drawn: lighting.sky != SkySource::Off }
        });
        let mut reads = Vec::new();
        let mut sky_cube = None;
        if let Some(plan) = sky_plan {
            let cube = (plan.source == SkySource::Analytic).then(|| {
                let desc = cube_desc(SKY_CUBE_SIZE, SKY_CUBE_LEVELS);
                builder.kept_texture("sky cube", desc)
            });
            if let (Some(cube), true) = (cube, plan.bakes) {
                for (face, name) in SKY_BAKE_PASSES.into_iter().enumerate() {
                    let face = face as u32;
                    passes.push(face_pass(name, cube, face, 0, Vec::new(), Draw::SkyBake { face }));
                }
                passes.extend(mip_passes(SKY_MIP_PASS, cube, SKY_CUBE_LEVELS, &[0, 1, 2, 3, 4, 5]));
            }
            sky_cube = cube;
            if plan.drawn {
                reads.extend(cube);
                draws.push(Draw::Sky { pipeline: PipelineId::Sky { masked: cockpit, output }, cube });
            }
        }
        // Book §7.7.4's cube rendered around the car without the car: the faces the round robin
        // is at (every face while the kept cube is new), each through the lit draws of the world
        // it sees and the sky, into linear HDR.
        let mut reflection = None;
        match lighting.reflections {
            Reflections::Off => {}
            Reflections::Static => reads.extend(sky_cube.filter(|cube| !reads.contains(cube))),
            Reflections::Dynamic => {
                let ReflectionCube { size, faces_per_frame, interval, content } = lighting.reflection_cube.clamped();
                let faces: Vec<u32> = match kept.reflection.filter(|k| k.size == size && k.content == content) {
                    None => (0..6).collect(),
                    Some(k) if k.age + 1 >= interval => (0..faces_per_frame).map(|i| (k.next_face + i) % 6).collect(),
                    Some(_) => Vec::new(),
                };
                let levels = reflection_levels(size);
                let cube = builder.kept_texture("reflection cube", cube_desc(size, levels));
                let fixed = TextureSize::Fixed { width: size, height: size };
                let depth_desc = TextureDesc {
                    size: fixed,
                    format: wgpu::TextureFormat::Depth32Float,
                    mip_levels: 1,
                    layers: 1,
                    array: false,
                    samples: 1,
                    usage: RENDER_ATTACHMENT_ONLY,
                };
                let face_depth = builder.texture("reflection depth", depth_desc);
                let probe = view.car_frame.transform_point3(REFLECTION_PROBE);
                for &face in &faces {
                    let face_view = cube_face_view(probe, face, view.car_frame, settings.reversed_z);
                    let id = builder.view(REFLECTION_VIEWS[face as usize], face_view);
                    let world = visible_front_to_back(scene, false, &face_view)
                        .into_iter()
                        .filter(|m| m.placement == Placement::World && content != CubeContent::Sky);
                    let albedo_only = content == CubeContent::Albedo;
                    let mut face_draws: Vec<Draw> =
                        world.map(|m| lit_draw(m, &face_view, LitOutput::Hdr, false, true, albedo_only)).collect();
                    let mut face_reads = Vec::new();
                    if sky_plan.is_some_and(|p| p.drawn) {
                        let pipeline = PipelineId::Sky { masked: false, output: LitOutput::Hdr };
                        face_draws.push(Draw::Sky { pipeline, cube: sky_cube });
                        face_reads.extend(sky_cube);
                    }
                    let target = Target::Layer { texture: cube, layer: face, level: 0 };
                    let far = if settings.reversed_z { 0.0 } else { 1.0 };
                    passes.push(PassPlan {
                        name: REFLECTION_PASS,
                        view: Some(id),
                        color: Some(ColorAttachment { target, resolve: None, clear: Some(opaque(sky)), store: true }),
                        depth: Some(DepthAttachment {
                            texture: face_depth,
                            layer: None,
                            clear: Some(far),
                            store: false,
                        }),
                        reads: face_reads,
                        draws: face_draws,
                    });
                }
                passes.extend(mip_passes(REFLECTION_MIP_PASS, cube, levels, &faces));
                reads.push(cube);
                reflection = Some(ReflectionPlan { size, content, faces });
            }
        }
        // Book §7.6's mirror: the scene from the mirrored camera into a texture kept across frames,
        // then the glass textured with it among the opaque draws.
        let mut mirror_plan = None;
        let mirror_settings = lighting.mirror.clamped();
        if let Some((mirror, mirrored)) = seen_mirror(mirrors, camera, view, settings).filter(|_| mirror_settings.on) {
            let MirrorSettings { size, interval, msaa, .. } = mirror_settings;
            let fresh = kept.mirror.filter(|k| k.mirror == mirror && k.size == size && k.samples == msaa);
            let renders = fresh.is_none_or(|k| k.age + 1 >= interval);
            let fixed = TextureSize::Fixed { width: size, height: size };
            let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
            let image = TextureDesc {
                size: fixed,
                format: HDR_FORMAT,
                mip_levels: 1,
                layers: 1,
                array: false,
                samples: 1,
                usage,
            };
            let texture = builder.kept_texture("mirror", image);
            let texcoords = match fresh {
                Some(k) if !renders => k.texcoords,
                _ => mirrored * view.car_frame,
            };
            if renders {
                let eye = mirror.reflection(view.car_frame).transform_point3(view.eye);
                let mirror_view = View { view_proj: mirrored, car_frame: view.car_frame, eye };
                let id = builder.view("mirror", mirror_view);
                // The rear-view mirror, like the driver, sees the world without the car.
                let mut mirror_draws: Vec<Draw> = visible_front_to_back(scene, mirror.inside, &mirror_view)
                    .into_iter()
                    .map(|m| lit_draw(m, &mirror_view, LitOutput::Hdr, false, true, false))
                    .collect();
                let mut mirror_reads = Vec::new();
                if sky_plan.is_some_and(|p| p.drawn) {
                    let pipeline = PipelineId::Sky { masked: false, output: LitOutput::Hdr };
                    mirror_draws.push(Draw::Sky { pipeline, cube: sky_cube });
                    mirror_reads.extend(sky_cube);
                }
                let attachment = RENDER_ATTACHMENT_ONLY;
                let color = if msaa > 1 {
                    let samples = TextureDesc { samples: msaa, usage: attachment, ..image };
                    let samples = builder.texture("mirror samples", samples);
                    let resolve = Some(Target::Texture(texture));
                    ColorAttachment {
                        target: Target::Texture(samples),
                        resolve,
                        clear: Some(opaque(sky)),
                        store: false,
                    }
                } else {
                    ColorAttachment {
                        target: Target::Texture(texture),
                        resolve: None,
                        clear: Some(opaque(sky)),
                        store: true,
                    }
                };
                let depth_desc = TextureDesc {
                    format: depth_format(settings.depth, false, caps),
                    samples: msaa,
                    usage: attachment,
                    ..image
                };
                let depth = builder.texture("mirror depth", depth_desc);
                let far = if settings.reversed_z { 0.0 } else { 1.0 };
                passes.push(PassPlan {
                    name: MIRROR_PASS,
                    view: Some(id),
                    color: Some(color),
                    depth: Some(DepthAttachment { texture: depth, layer: None, clear: Some(far), store: false }),
                    reads: mirror_reads,
                    draws: mirror_draws,
                });
            }
            // Opaque: among the scene's draws, before the sky fills what is left.
            let at = draws.iter().position(|d| matches!(d, Draw::Sky { .. })).unwrap_or(draws.len());
            draws.insert(at, Draw::Mirror { pipeline: PipelineId::Mirror { masked: cockpit, output }, texture });
            reads.push(texture);
            mirror_plan = Some(MirrorPlan { mirror, size, samples: msaa, renders, texcoords });
        }
        let volumes = !volume_depth.is_empty();
        let depth = builder.depth(cockpit || volumes, caps, false);
        if volumes {
            // Every caster's volume, wherever it is: one outside the view can shadow what is in it.
            let casters = scene
                .iter()
                .filter(|m| casts_shadow(m))
                .map(|m| Draw::Mesh { pipeline: PipelineId::VolumeStencil, mesh: m.handle })
                .collect();
            let stored = DepthAttachment { store: true, ..depth };
            let loaded = DepthAttachment { clear: None, ..stored };
            passes.extend([
                PassPlan {
                    name: SUN_VOLUME_DEPTH_PASS,
                    view: Some(MAIN_VIEW),
                    color: None,
                    depth: Some(stored),
                    reads: Vec::new(),
                    draws: volume_depth,
                },
                PassPlan {
                    name: SUN_VOLUMES_PASS,
                    view: Some(MAIN_VIEW),
                    color: None,
                    depth: Some(loaded),
                    reads: Vec::new(),
                    draws: casters,
                },
            ]);
        }
        let depth = Some(if volumes { DepthAttachment { clear: None, ..depth } } else { depth });
        if fused {
            if cockpit {
                draws.push(Draw::Windshield);
            }
            let clear = opaque(lighting.tone_mapper.display(sky, lighting.exposure));
            let color = Some(builder.color(output_format, Target::Output, clear));
            passes.push(PassPlan { name: "lit", view: Some(MAIN_VIEW), color, depth, reads, draws });
        } else {
            let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
            let hdr = builder.texture("hdr colour", TextureDesc::frame_sized(HDR_FORMAT, 1, usage));
            let color = Some(builder.color(HDR_FORMAT, Target::Texture(hdr), opaque(sky)));
            passes.push(PassPlan { name: "lit", view: Some(MAIN_VIEW), color, depth, reads, draws });
            let mut overlay = vec![Draw::Tonemap(lighting.tone_mapper)];
            if cockpit {
                overlay.extend([Draw::Cabin { pipeline: PipelineId::CabinOverlay }, Draw::Windshield]);
            }
            passes.push(PassPlan {
                name: "tonemap",
                view: None,
                color: Some(ColorAttachment {
                    target: Target::Output,
                    resolve: None,
                    clear: Some([0.0, 0.0, 0.0, 1.0]),
                    store: true,
                }),
                depth: None,
                reads: vec![hdr],
                draws: overlay,
            });
        }
        let lighting = LightingPlan {
            settings: *lighting,
            lights,
            reaching,
            left_out,
            texturing,
            sky: sky_plan,
            sky_ambient,
            reflection,
            mirror: mirror_plan,
            shadow: shadow_setup.map(|s| s.plan),
            local_shadow: local_setup,
        };
        if let Some(texture) = local_texture {
            for pass in &mut passes {
                let reads =
                    pass.draws.iter().any(|d| matches!(d.pipeline(), PipelineId::Lit(v) if v.has_local_shadows()));
                if reads && !pass.reads.contains(&texture) {
                    pass.reads.push(texture);
                }
            }
        }
        if let Some(texture) = shadow_texture {
            for pass in &mut passes {
                let shadowed =
                    pass.draws.iter().any(|d| matches!(d.pipeline(), PipelineId::Lit(v) if v.shadow.reads_maps()));
                if shadowed && !pass.reads.contains(&texture) {
                    pass.reads.push(texture);
                }
            }
        }
        builder.finish(passes, exports, scene, Some(lighting))
    }

    /// The benchmark floor: the same geometry as `flat` for this camera, depth only, its depth
    /// kept for the caller.
    pub fn depth_only(
        scene: &[MeshSummary],
        camera: CameraKind,
        view: &View,
        settings: &RenderSettings,
        caps: Capabilities,
    ) -> FramePlan {
        let draws = visible_front_to_back(scene, camera == CameraKind::Driver, view)
            .into_iter()
            .map(|mesh| Draw::Mesh { pipeline: PipelineId::DepthOnly, mesh: mesh.handle })
            .collect();
        let mut builder = Builder::new(camera, settings, wgpu::TextureFormat::Rgba8Unorm, view);
        let depth = builder.depth(false, caps, true);
        let pass = PassPlan {
            name: "depth",
            view: Some(MAIN_VIEW),
            color: None,
            depth: Some(depth),
            reads: Vec::new(),
            draws,
        };
        let exports = vec![depth.texture];
        builder.finish(vec![pass], exports, scene, None)
    }
}

/// The lights that reach `mesh`, cut to what its uniform window holds (see
/// `lit_variant::LIGHT_WORDS`); counts what was cut into `left_out`.
fn lights_reaching(mesh: &MeshSummary, lights: &SceneLights, view: &View, left_out: &mut usize) -> LightList {
    let Some(bounds) = mesh.bounds else { return LightList::default() };
    let mut list = match mesh.placement {
        Placement::World => lights.reaching(&bounds),
        Placement::Car => lights.reaching_placed(&bounds, view.car_frame),
    };
    *left_out += list.keep_nearest(
        lights,
        bounds.center(),
        lit_variant::MAX_POINT_SPOTS_PER_DRAW,
        lit_variant::MAX_RECTS_PER_DRAW,
    );
    list
}

/// The scene's meshes a camera sees, front to back. The driver sits inside the car: drawing its
/// own body would cover the view.
fn visible_front_to_back<'a>(scene: &'a [MeshSummary], cockpit: bool, view: &View) -> Vec<&'a MeshSummary> {
    let visible = |m: &MeshSummary| !(cockpit && m.placement == Placement::Car) && m.triangles > 0 && view.may_see(m);
    let mut order: Vec<&MeshSummary> = scene.iter().filter(|m| visible(m)).collect();
    order.sort_by_key(|m| front_to_back_rank(m.part));
    order
}

/// Opaque draws go roughly front to back: the car and small things beside the road first, the
/// road and then the ground that spans the whole view last, so the depth test rejects hidden
/// fragments before they are shaded (book §5.2: the z-buffer needs no order, but it pays for one).
fn front_to_back_rank(part: Part) -> u8 {
    match part {
        Part::CarBody | Part::CarWheels => 0,
        Part::Lamps | Part::TreeTrunks | Part::TreeCrowns => 1,
        Part::Buildings | Part::Tunnels => 2,
        Part::Road => 3,
        Part::Ground => 4,
    }
}

fn depth_format(precision: DepthPrecision, stencil: bool, caps: Capabilities) -> wgpu::TextureFormat {
    use wgpu::TextureFormat as F;
    match (precision, stencil) {
        (DepthPrecision::Fixed24, false) => F::Depth24Plus,
        (DepthPrecision::Fixed24, true) => F::Depth24PlusStencil8,
        (DepthPrecision::Float32, false) => F::Depth32Float,
        (DepthPrecision::Float32, true) if caps.depth32_stencil8 => F::Depth32FloatStencil8,
        // Without the feature, keep the stencil the cockpit needs and lose float depth.
        (DepthPrecision::Float32, true) => F::Depth24PlusStencil8,
    }
}

#[cfg(test)]
mod tests {
    use glam::Mat4;
    use nvmc_scene::lights::LightKinds;
    use nvmc_scene::race::Aabb;

    use super::*;
    use crate::plan::{KeptReflection, KeptSunShadow, MeshHandle};
    use nvmc_scene::sky::Sky;

    const CAPS: Capabilities = Capabilities { depth32_stencil8: true, unclipped_depth: true };
    const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

    fn scene() -> Vec<MeshSummary> {
        vec![
            summary(0, Part::Ground, Placement::World, 2),
            summary(1, Part::Road, Placement::World, 160),
            summary(2, Part::CarBody, Placement::Car, 12),
        ]
    }

    fn summary(handle: u32, part: Part, placement: Placement, triangles: u32) -> MeshSummary {
        let bounds = Some(Aabb { min: Vec3::splat(-1.0), max: Vec3::splat(1.0) });
        MeshSummary {
            handle: MeshHandle(handle),
            part,
            name: None,
            placement,
            triangles,
            bounds,
            model: None,
            surface: None,
            maps: None,
        }
    }

    /// A view that takes in every test mesh: the whole scene shrunk into the middle of clip space.
    fn everything() -> View {
        View { view_proj: Mat4::from_scale(Vec3::splat(1e-3)), car_frame: Mat4::IDENTITY, eye: Vec3::ZERO }
    }

    fn plan(camera: CameraKind, settings: RenderSettings) -> FramePlan {
        FramePlan::flat(&scene(), camera, &everything(), &settings, CAPS, FORMAT)
    }

    fn draws_of(plan: &FramePlan, handle: u32) -> usize {
        plan.passes
            .iter()
            .flat_map(|p| &p.draws)
            .filter(|d| matches!(d, Draw::Mesh { mesh, .. } if mesh.0 == handle))
            .count()
    }

    #[test]
    fn no_stencil_or_cockpit_without_the_driver_camera() {
        for camera in [CameraKind::Top, CameraKind::Chase, CameraKind::Photographer, CameraKind::Observer] {
            let p = plan(camera, RenderSettings::default());
            assert!(!p.uses_stencil(), "{camera:?}: {:?}", p.depth_format());
            assert!(!p.uses_cockpit(), "{camera:?}");
            assert!(
                p.pipelines().iter().all(|id| matches!(
                    id,
                    PipelineId::Fill { masked: false, .. } | PipelineId::Edges { masked: false }
                ))
            );
        }
    }

    #[test]
    fn the_driver_camera_masks_the_scene_with_the_cabin() {
        let p = plan(CameraKind::Driver, RenderSettings::default());
        assert!(p.uses_stencil());
        assert_eq!(p.depth_format(), Some(wgpu::TextureFormat::Depth32FloatStencil8));
        let draws = &p.passes[0].draws;
        assert_eq!(
            draws.first(),
            Some(&Draw::Cabin { pipeline: PipelineId::CockpitMask }),
            "the cabin writes the stencil before anything else"
        );
        assert_eq!(draws.last(), Some(&Draw::Windshield), "the windshield blends over everything");
        assert!(draws[1..draws.len() - 1].iter().all(|d| matches!(
            d.pipeline(),
            PipelineId::Fill { masked: true, under_edges: true } | PipelineId::Edges { masked: true }
        )));
        // The player's own car is not drawn from inside it.
        assert_eq!(draws_of(&p, 2), 0);
        // Without the float-stencil feature the stencil survives and the depth falls back.
        let fallback = FramePlan::flat(
            &scene(),
            CameraKind::Driver,
            &everything(),
            &RenderSettings::default(),
            Capabilities { depth32_stencil8: false, ..CAPS },
            FORMAT,
        );
        assert_eq!(fallback.depth_format(), Some(wgpu::TextureFormat::Depth24PlusStencil8));
    }

    #[test]
    fn settings_pick_depth_format_samples_and_edges() {
        let p = plan(
            CameraKind::Chase,
            RenderSettings { depth: DepthPrecision::Fixed24, msaa: 4, edges: false, ..Default::default() },
        );
        assert_eq!(p.depth_format(), Some(wgpu::TextureFormat::Depth24Plus));
        assert_eq!(p.samples(), 4);
        let color = p.passes[0].color.expect("a colour attachment");
        assert_eq!((color.resolve, color.store), (Some(Target::Output), false), "samples resolved, then dropped");
        assert_eq!(p.pipelines(), vec![PipelineId::Fill { masked: false, under_edges: false }]);
        let single = plan(CameraKind::Chase, RenderSettings::default());
        assert_eq!(single.passes[0].color.map(|c| (c.target, c.resolve)), Some((Target::Output, None)));
        assert_eq!(single.depth_format(), Some(wgpu::TextureFormat::Depth32Float));
        assert_eq!(single.textures.len(), 1, "only the depth buffer");
        assert_eq!(single.passes[0].draws.len(), 6, "a fill and an edge draw per mesh");
    }

    #[test]
    fn only_meshes_the_scene_has_are_drawn() {
        let mut meshes = scene();
        meshes[1].triangles = 0;
        let p = FramePlan::flat(&meshes, CameraKind::Chase, &everything(), &RenderSettings::default(), CAPS, FORMAT);
        assert_eq!(draws_of(&p, 1), 0);
        assert_eq!(p.triangles(), 14);
        let empty = FramePlan::flat(&[], CameraKind::Chase, &everything(), &RenderSettings::default(), CAPS, FORMAT);
        assert!(empty.passes[0].draws.is_empty(), "an empty scene still clears the frame");
    }

    #[test]
    fn the_depth_only_floor_draws_the_same_triangles_without_colour() {
        for camera in CameraKind::ALL {
            let full = plan(camera, RenderSettings::default());
            let floor = FramePlan::depth_only(&scene(), camera, &everything(), &RenderSettings::default(), CAPS);
            assert_eq!(floor.pass_format(0).color, None);
            assert_eq!(floor.pipelines(), vec![PipelineId::DepthOnly]);
            assert_eq!(floor.triangles(), full.triangles(), "{camera:?}");
            assert!(!floor.uses_stencil());
            assert_eq!(floor.exports.len(), 1, "its depth is what the benchmark waits for");
        }
    }

    #[test]
    fn explain_names_views_textures_passes_and_draws() {
        let text = plan(CameraKind::Driver, RenderSettings { msaa: 4, ..Default::default() }).to_string();
        for needle in [
            "camera Driver",
            "view 0 \"main\"",
            "texture 0 \"multisampled colour\": 1280x720 (frame-sized) Rgba8UnormSrgb",
            "texture 1 \"depth\": 1280x720 (frame-sized) Depth32FloatStencil8",
            "4 sample(s), 17.58 MiB",
            "pass \"flat\" (view 0 \"main\")",
            "writes colour texture 0 \"multisampled colour\" (clear, discard), resolved into the output",
            "writes depth texture 1 \"depth\" (clear, discard)",
            "CockpitMask",
            "Windshield",
            "Road",
            "total: 162 triangles",
        ] {
            assert!(text.contains(needle), "missing {needle:?} in:\n{text}");
        }
    }

    /// A pass whose output nobody reads and the frame does not show is left out, with the
    /// textures only it named; a pass that a later pass reads from stays.
    #[test]
    fn a_pass_whose_output_nobody_reads_is_left_out() {
        let base = plan(CameraKind::Chase, RenderSettings::default());
        let mut textures = base.textures.clone();
        let desc = |format| TextureDesc {
            size: TextureSize::Fixed { width: 256, height: 256 },
            format,
            mip_levels: 1,
            layers: 1,
            array: false,
            samples: 1,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        };
        textures.push(TexturePlan { name: "unread map", desc: desc(wgpu::TextureFormat::Depth32Float), kept: false });
        textures.push(TexturePlan { name: "read map", desc: desc(wgpu::TextureFormat::Depth32Float), kept: false });
        let map_pass = |name, texture| PassPlan {
            name,
            view: Some(MAIN_VIEW),
            color: None,
            depth: Some(DepthAttachment { texture, layer: None, clear: Some(1.0), store: true }),
            reads: Vec::new(),
            draws: vec![Draw::Mesh { pipeline: PipelineId::DepthOnly, mesh: MeshHandle(0) }],
        };
        let mut main = base.passes[0].clone();
        main.reads = vec![TextureId(2)];
        let with_extra = FramePlan {
            textures,
            passes: vec![map_pass("unread", TextureId(1)), map_pass("read", TextureId(2)), main],
            ..base
        };
        let culled = with_extra.without_unread_passes();
        let names: Vec<&str> = culled.passes.iter().map(|p| p.name).collect();
        assert_eq!(names, ["read", "flat"]);
        let textures: Vec<&str> = culled.textures.iter().map(|t| t.name).collect();
        assert_eq!(textures, ["depth", "read map"]);
        assert_eq!(culled.passes[1].reads, vec![TextureId(1)], "ids renumbered");
        assert_eq!(culled.passes[0].depth.map(|d| d.texture), Some(TextureId(1)));
    }

    /// A lit plan of the chase camera seeing everything under the default lights, with no mirror.
    fn chase_plan(lighting: &Lighting, kept: &Kept) -> FramePlan {
        let (settings, lights) = (RenderSettings::default(), SceneLights::default());
        FramePlan::lit(&scene(), CameraKind::Chase, &everything(), &settings, lighting, CAPS, FORMAT, lights, &[], kept)
    }

    fn lit_plan(camera: CameraKind, lights: SceneLights, car_frame: Mat4, settings: RenderSettings) -> FramePlan {
        let view = View { car_frame, ..everything() };
        FramePlan::lit(
            &scene(),
            camera,
            &view,
            &settings,
            &Lighting::default(),
            CAPS,
            FORMAT,
            lights,
            &[],
            &Kept::default(),
        )
    }

    fn sky_plan(camera: CameraKind, source: SkySource, lights: &SceneLights, baked: Option<Sky>) -> FramePlan {
        let lighting = Lighting { sky: source, ..Lighting::default() };
        let settings = RenderSettings::default();
        let view = everything();
        let kept = Kept { sky: baked, ..Kept::default() };
        FramePlan::lit(&scene(), camera, &view, &settings, &lighting, CAPS, FORMAT, lights.clone(), &[], &kept)
    }

    fn pass_names(plan: &FramePlan) -> Vec<&'static str> {
        plan.passes.iter().map(|p| p.name).collect()
    }

    /// The analytic sky is baked into its kept cube, a pass per face, when the cube holds no sky
    /// or another one; while the sun stands still the frame only reads it.
    #[test]
    fn the_sky_is_baked_only_when_the_sun_moves() {
        let lights = SceneLights::default();
        let first = sky_plan(CameraKind::Chase, SkySource::Analytic, &lights, None);
        let mips = 6 * (SKY_CUBE_LEVELS - 1) as usize;
        assert_eq!(pass_names(&first)[..6], ["sky +X", "sky -X", "sky +Y", "sky -Y", "sky +Z", "sky -Z"]);
        assert!(pass_names(&first)[6..6 + mips].iter().all(|&name| name == "sky mips"));
        assert_eq!(pass_names(&first)[6 + mips..], ["lit"]);
        let cube = first.textures.iter().position(|t| t.name == "sky cube").map(|i| TextureId(i as u8));
        let cube = cube.expect("the plan names the cube");
        assert!(first.texture(cube).kept && first.texture(cube).desc.layers == 6);
        for (face, pass) in first.passes[..6].iter().enumerate() {
            let target = Target::Layer { texture: cube, layer: face as u32, level: 0 };
            assert_eq!(pass.color.map(|c| c.target), Some(target));
            assert_eq!(pass.draws, [Draw::SkyBake { face: face as u32 }]);
        }
        // Each level of each face from the level above, level by level.
        for (i, pass) in first.passes[6..6 + mips].iter().enumerate() {
            let (face, level) = ((i % 6) as u32, (i / 6) as u32 + 1);
            assert_eq!(pass.color.map(|c| c.target), Some(Target::Layer { texture: cube, layer: face, level }));
            assert_eq!(pass.draws, [Draw::SkyMip { face, level }]);
            assert_eq!(pass.reads, [cube]);
        }
        assert!(first.lighting.as_ref().unwrap().sky.unwrap().bakes);

        let still = sky_plan(CameraKind::Chase, SkySource::Analytic, &lights, Some(lights.sky));
        assert_eq!(pass_names(&still), ["lit"], "an unchanged sun bakes nothing");
        let cube = TextureId(still.textures.iter().position(|t| t.name == "sky cube").expect("still read") as u8);
        assert_eq!(still.passes[0].reads, [cube], "the kept cube is read without being written");
        assert!(still.passes[0].draws.contains(&Draw::Sky {
            pipeline: PipelineId::Sky { masked: false, output: LitOutput::Display(Lighting::default().tone_mapper) },
            cube: Some(cube)
        }));

        let moved = SceneLights { sky: Sky { sun_direction: Vec3::new(0.0, 0.5, 0.866), ..lights.sky }, ..lights };
        let again = sky_plan(CameraKind::Chase, SkySource::Analytic, &moved, Some(lights.sky));
        assert_eq!(pass_names(&again).len(), first.passes.len(), "a moved sun bakes again");
    }

    /// The sky comes after every opaque draw (the depth test spares covered pixels) and before
    /// the windshield, masked by the cockpit's stencil like the lit draws.
    #[test]
    fn the_sky_is_drawn_after_the_opaque_scene() {
        let lights = SceneLights::default();
        for camera in [CameraKind::Chase, CameraKind::Driver] {
            let plan = sky_plan(camera, SkySource::Analytic, &lights, Some(lights.sky));
            let draws = &plan.passes.last().unwrap().draws;
            let sky = draws.iter().position(|d| matches!(d, Draw::Sky { .. })).expect("a sky draw");
            assert!(draws[..sky].iter().any(|d| matches!(d, Draw::Mesh { .. })));
            assert!(draws[sky + 1..].iter().all(|d| matches!(d, Draw::Windshield)), "{camera:?}");
            let Draw::Sky { pipeline: PipelineId::Sky { masked, .. }, .. } = draws[sky] else { unreachable!() };
            assert_eq!(masked, camera == CameraKind::Driver);
        }
    }

    /// `AmbientSource::Sky` gives every lit draw but the unlit ones the sky-ambient variant and
    /// the plan the sky's harmonics; the constant ambient neither.
    #[test]
    fn the_sky_ambient_reaches_every_lit_draw() {
        let lights = SceneLights::default();
        let view = everything();
        let settings = RenderSettings::default();
        for (ambient, expected) in [(AmbientSource::Sky, true), (AmbientSource::Constant, false)] {
            let lighting = Lighting { ambient, ..Lighting::default() };
            let plan = FramePlan::lit(
                &scene(),
                CameraKind::Chase,
                &view,
                &settings,
                &lighting,
                CAPS,
                FORMAT,
                lights.clone(),
                &[],
                &Kept::default(),
            );
            assert_eq!(plan.lighting.as_ref().unwrap().sky_ambient.is_some(), expected);
            let lit: Vec<LitVariant> = plan
                .pipelines()
                .into_iter()
                .filter_map(|p| match p {
                    PipelineId::Lit(v) => Some(v),
                    _ => None,
                })
                .collect();
            assert!(!lit.is_empty() && lit.iter().all(|v| v.sky_ambient == expected), "{ambient:?}");
        }
    }

    /// Reflections are the car's alone; with no sky drawn the analytic cube is still baked for
    /// them, and read, but not drawn.
    #[test]
    fn only_the_car_reflects_and_the_cube_is_baked_for_it() {
        let lights = SceneLights::default();
        let lighting = Lighting { sky: SkySource::Off, reflections: Reflections::Static, ..Lighting::default() };
        let settings = RenderSettings::default();
        let plan = FramePlan::lit(
            &scene(),
            CameraKind::Chase,
            &everything(),
            &settings,
            &lighting,
            CAPS,
            FORMAT,
            lights,
            &[],
            &Kept::default(),
        );
        let lit = plan.passes.last().unwrap();
        for draw in &lit.draws {
            if let Draw::Mesh { pipeline: PipelineId::Lit(v), mesh } = draw {
                assert_eq!(v.reflects, plan.mesh(*mesh).placement == Placement::Car, "{:?}", plan.mesh(*mesh).part);
            }
        }
        assert!(lit.draws.iter().any(|d| matches!(d, Draw::Mesh { pipeline: PipelineId::Lit(v), .. } if v.reflects)));
        assert!(lit.draws.iter().all(|d| !matches!(d, Draw::Sky { .. })), "no sky drawn");
        let cube = TextureId(plan.textures.iter().position(|t| t.name == "sky cube").expect("a cube") as u8);
        assert_eq!(lit.reads, [cube]);
        assert!(plan.passes.iter().any(|p| p.draws == [Draw::SkyBake { face: 0 }]));
    }

    /// Dynamic reflections (book §7.7.4): a new cube renders all six faces, each from its own
    /// 90° view at the probe through the world's lit draws without the car, mirrored and in
    /// linear HDR, then its mip levels; a kept cube only the faces the round robin is at; another
    /// size all six again. The car reads the reflection cube.
    #[test]
    fn dynamic_reflections_render_the_faces_the_round_robin_is_at() {
        let cube = ReflectionCube { size: 64, faces_per_frame: 2, ..ReflectionCube::default() };
        let lighting = Lighting { reflections: Reflections::Dynamic, reflection_cube: cube, ..Lighting::default() };
        let plan_with = |kept: &Kept| chase_plan(&lighting, kept);
        let first = plan_with(&Kept::default());
        assert_eq!(
            first.lighting.as_ref().unwrap().reflection,
            Some(ReflectionPlan { size: 64, content: CubeContent::Full, faces: (0..6).collect() })
        );
        let names: Vec<&str> = first.views.iter().map(|v| v.name).collect();
        assert_eq!(names, ["main", "cube +X", "cube -X", "cube +Y", "cube -Y", "cube +Z", "cube -Z"]);
        let faces: Vec<&PassPlan> = first.passes.iter().filter(|p| p.name == "reflection face").collect();
        assert_eq!(faces.len(), 6);
        let cube_id = TextureId(first.textures.iter().position(|t| t.name == "reflection cube").unwrap() as u8);
        assert!(first.texture(cube_id).kept);
        for (face, pass) in faces.iter().enumerate() {
            assert_eq!(pass.view, Some(ViewId(face as u8 + 1)));
            assert_eq!(pass.color.unwrap().target, Target::Layer { texture: cube_id, layer: face as u32, level: 0 });
            for draw in &pass.draws {
                let Draw::Mesh { pipeline: PipelineId::Lit(v), mesh } = draw else { continue };
                assert_eq!(first.mesh(*mesh).placement, Placement::World, "the car is not in its own reflection");
                assert!(v.mirrored && v.output == LitOutput::Hdr && !v.masked && !v.reflects);
            }
            // Every face view mirrors: its determinant is negative.
            assert!(first.view(pass.view.unwrap()).view_proj.determinant() < 0.0);
        }
        let mips = first.passes.iter().filter(|p| p.name == "reflection mips").count();
        assert_eq!(mips, 6 * (reflection_levels(64) as usize - 1));
        let main = first.passes.last().unwrap();
        assert!(main.reads.contains(&cube_id));
        assert!(main.draws.iter().any(|d| matches!(d, Draw::Mesh { pipeline: PipelineId::Lit(v), .. } if v.reflects)));

        let kept = Kept {
            reflection: Some(KeptReflection { size: 64, content: CubeContent::Full, next_face: 5, age: 0 }),
            ..Kept::default()
        };
        let next = plan_with(&kept);
        assert_eq!(next.lighting.as_ref().unwrap().reflection.as_ref().unwrap().faces, [5, 0], "round robin");
        assert_eq!(next.views.len(), 3);
        let resized = Kept {
            reflection: Some(KeptReflection { size: 128, content: CubeContent::Full, next_face: 5, age: 0 }),
            ..Kept::default()
        };
        assert_eq!(plan_with(&resized).lighting.unwrap().reflection.unwrap().faces.len(), 6);
    }

    /// The cube's update interval skips frames whole (no face, no mip pass, the kept cube read);
    /// its content knob draws the world unlit, or the sky alone; another content starts anew.
    #[test]
    fn the_cube_interval_and_content_shape_its_passes() {
        let lights = SceneLights::default();
        let plan_with = |cube: ReflectionCube, kept: &Kept| {
            let lighting = Lighting {
                sky: SkySource::Analytic,
                reflections: Reflections::Dynamic,
                reflection_cube: cube,
                ..Lighting::default()
            };
            chase_plan(&lighting, kept)
        };
        let every_third = ReflectionCube { interval: 3, ..ReflectionCube::default() };
        let kept = |age, content| Kept {
            reflection: Some(KeptReflection { size: 128, content, next_face: 2, age }),
            sky: Some(lights.sky),
            ..Kept::default()
        };
        let skipped = plan_with(every_third, &kept(1, CubeContent::Full));
        assert!(skipped.lighting.as_ref().unwrap().reflection.as_ref().unwrap().faces.is_empty());
        assert!(skipped.passes.iter().all(|p| !p.name.starts_with("reflection")), "{skipped}");
        let cube = skipped.textures.iter().position(|t| t.name == "reflection cube").unwrap() as u8;
        assert!(skipped.passes.last().unwrap().reads.contains(&TextureId(cube)));
        let due = plan_with(every_third, &kept(2, CubeContent::Full));
        assert_eq!(due.lighting.unwrap().reflection.unwrap().faces, [2]);
        let content_changed = plan_with(every_third, &kept(0, CubeContent::Albedo));
        assert_eq!(content_changed.lighting.unwrap().reflection.unwrap().faces.len(), 6);

        for content in [CubeContent::Albedo, CubeContent::Sky] {
            let cube = ReflectionCube { content, ..ReflectionCube::default() };
            let plan = plan_with(cube, &Kept { sky: Some(lights.sky), ..Kept::default() });
            let faces: Vec<&PassPlan> = plan.passes.iter().filter(|p| p.name == "reflection face").collect();
            assert!(faces.len() == 6 && faces.iter().all(|f| matches!(f.draws.last(), Some(Draw::Sky { .. }))));
            let meshes: Vec<LitVariant> = faces
                .iter()
                .flat_map(|f| &f.draws)
                .filter_map(|d| match d {
                    Draw::Mesh { pipeline: PipelineId::Lit(v), .. } => Some(*v),
                    _ => None,
                })
                .collect();
            match content {
                CubeContent::Sky => assert!(meshes.is_empty()),
                _ => assert!(!meshes.is_empty() && meshes.iter().all(|v| v.model == ShadingModel::Unlit)),
            }
        }
    }

    /// Each face view shows at a pixel what a cube lookup along that pixel's direction reads:
    /// directions into face f land inside f's view, at the texel wgpu's face table gives them.
    #[test]
    fn cube_face_views_follow_the_face_table() {
        let probe = Vec3::new(3.0, 1.5, -2.0);
        for reversed_z in [false, true] {
            for face in 0..6u32 {
                let view = cube_face_view(probe, face, Mat4::IDENTITY, reversed_z);
                for (s, t) in [(0.25, 0.25), (0.8, 0.3), (0.5, 0.5), (0.1, 0.9)] {
                    let d = crate::passes::sky::face_direction(face, glam::Vec2::new(2.0 * s - 1.0, 2.0 * t - 1.0));
                    let ndc = view.view_proj.project_point3(probe + 10.0 * d);
                    let expected = (2.0 * s - 1.0, 1.0 - 2.0 * t);
                    assert!(
                        (ndc.x - expected.0).abs() < 1e-4 && (ndc.y - expected.1).abs() < 1e-4,
                        "face {face}: {ndc}"
                    );
                }
            }
        }
    }

    #[test]
    fn no_sky_means_no_cube_and_the_photographs_need_no_bake() {
        let lights = SceneLights::default();
        let off = sky_plan(CameraKind::Chase, SkySource::Off, &lights, None);
        assert!(off.textures.iter().all(|t| t.name != "sky cube"));
        assert!(
            off.passes.iter().flat_map(|p| &p.draws).all(|d| !matches!(d, Draw::Sky { .. } | Draw::SkyBake { .. }))
        );
        assert!(off.lighting.unwrap().sky.is_none());

        let photos = sky_plan(CameraKind::Chase, SkySource::Textures, &lights, None);
        assert_eq!(pass_names(&photos), ["lit"]);
        assert!(photos.textures.iter().all(|t| t.name != "sky cube"));
        assert!(photos.passes[0].draws.iter().any(|d| matches!(d, Draw::Sky { cube: None, .. })));
    }

    fn lamp_at(position: Vec3) -> nvmc_scene::lights::PointLight {
        nvmc_scene::lights::PointLight { position, color: Vec3::ONE, range: 5.0 }
    }

    /// At one sample per pixel nothing but the tone map would read the HDR image: the lit pass
    /// writes display colours itself. With MSAA, or when asked, it shades into the 16-bit image
    /// that a tone-mapping pass reads.
    #[test]
    fn a_lit_frame_tone_maps_in_its_pass_unless_the_hdr_image_is_kept() {
        let lights = SceneLights { points: vec![lamp_at(Vec3::ZERO)], ..Default::default() };
        let fused = lit_plan(CameraKind::Chase, lights.clone(), Mat4::IDENTITY, RenderSettings::default());
        assert_eq!(fused.passes.len(), 1);
        assert!(!fused.uses_hdr());
        assert_eq!(fused.passes[0].color.map(|c| c.target), Some(Target::Output));
        assert!(fused.pipelines().iter().all(
            |id| matches!(id, PipelineId::Lit(v) if v.output == LitOutput::Display(Lighting::default().tone_mapper))
        ));

        let msaa =
            lit_plan(CameraKind::Chase, lights, Mat4::IDENTITY, RenderSettings { msaa: 4, ..Default::default() });
        assert_eq!(msaa.passes.len(), 2);
        assert!(msaa.uses_hdr());
        let (lit, tonemap) = (&msaa.passes[0], &msaa.passes[1]);
        let hdr = lit.color.and_then(|c| c.resolve).expect("resolved into the HDR image");
        assert_eq!(msaa.pass_format(0).color, Some(HDR_FORMAT));
        assert_eq!(tonemap.reads.iter().map(|&t| Target::Texture(t)).collect::<Vec<_>>(), vec![hdr]);
        assert_eq!((tonemap.depth, msaa.pass_format(1).samples), (None, 1));
        assert_eq!(tonemap.draws, vec![Draw::Tonemap(Lighting::default().tone_mapper)]);
        // One lamp and no sun: the pipelines carry the point-light path only.
        let only_points = LightKinds { point: true, ..Default::default() };
        assert_eq!(msaa.light_kinds(), only_points);
        assert!(msaa.pipelines().iter().all(|id| match id {
            PipelineId::Lit(v) => v.lights.kinds() == only_points && v.output == LitOutput::Hdr,
            PipelineId::Tonemap(_) => true,
            _ => false,
        }));
        assert!(msaa.to_string().contains("Lit(phong, 1 point)"), "{msaa}");
    }

    #[test]
    fn the_lit_driver_view_masks_the_lit_draws_with_the_cabin() {
        let fused = lit_plan(CameraKind::Driver, SceneLights::default(), Mat4::IDENTITY, RenderSettings::default());
        let draws = &fused.passes[0].draws;
        assert_eq!(draws.first(), Some(&Draw::Cabin { pipeline: PipelineId::CockpitMask }));
        assert_eq!(draws.last(), Some(&Draw::Windshield));
        assert!(fused.uses_stencil());
        let kept = lit_plan(
            CameraKind::Driver,
            SceneLights::default(),
            Mat4::IDENTITY,
            RenderSettings { msaa: 4, ..Default::default() },
        );
        assert_eq!(kept.passes[0].draws.first(), Some(&Draw::Cabin { pipeline: PipelineId::CabinStencil }));
        let overlay = &kept.passes[1].draws;
        assert_eq!(overlay[1..], [Draw::Cabin { pipeline: PipelineId::CabinOverlay }, Draw::Windshield]);
        assert!(!kept.pipelines().contains(&PipelineId::CockpitMask), "no display colour in the HDR image");
    }

    /// Car meshes are in car space: a lamp reaches the car only where the car's frame puts it.
    #[test]
    fn car_meshes_are_assigned_lights_where_the_car_is() {
        let lights = SceneLights { points: vec![lamp_at(Vec3::new(100.0, 0.0, 0.0))], ..Default::default() };
        let (car, ground) = (MeshHandle(2), MeshHandle(0));
        let at_origin = lit_plan(CameraKind::Chase, lights.clone(), Mat4::IDENTITY, RenderSettings::default());
        assert!(at_origin.lighting.as_ref().unwrap().reaching[&car].points.is_empty());
        let moved = Mat4::from_translation(Vec3::new(98.0, 0.0, 0.0));
        let moved = lit_plan(CameraKind::Chase, lights, moved, RenderSettings::default());
        let lighting = moved.lighting.as_ref().unwrap();
        assert_eq!(lighting.reaching[&car].points, vec![0]);
        assert!(lighting.reaching[&ground].points.is_empty(), "the world's ground near the origin stays unlit");
        let kinds_of = |mesh: MeshHandle| {
            moved.passes[0].draws.iter().find_map(|d| match *d {
                Draw::Mesh { pipeline: PipelineId::Lit(v), mesh: m } if m == mesh => Some(v.lights.kinds()),
                _ => None,
            })
        };
        assert_eq!(kinds_of(car), Some(LightKinds { point: true, ..Default::default() }), "the car is near the lamp");
        assert_eq!(kinds_of(ground), Some(LightKinds::default()), "the ground at the origin has no light code");
    }

    /// A draw's lights fit its uniform window: beyond the limit the farthest are left out, and
    /// `--explain` says so.
    #[test]
    fn a_draw_reached_by_too_many_lamps_keeps_the_nearest() {
        let limit = lit_variant::MAX_POINT_SPOTS_PER_DRAW;
        let extra = 5;
        let lamps = (0..limit + extra).map(|i| lamp_at(Vec3::new(0.001 * i as f32, 0.0, 0.0)));
        let lights = SceneLights { points: lamps.collect(), ..Default::default() };
        let p = lit_plan(CameraKind::Chase, lights, Mat4::IDENTITY, RenderSettings::default());
        let lighting = p.lighting.as_ref().unwrap();
        assert!(lighting.reaching.values().all(|list| list.points.len() <= limit));
        let kept = &lighting.reaching[&MeshHandle(0)].points;
        assert_eq!(*kept, (0..limit as u32).collect::<Vec<_>>(), "the nearest, in order");
        assert_eq!(lighting.left_out, extra * lighting.reaching.len());
        assert!(p.to_string().contains(&format!("{} light(s) left out", lighting.left_out)), "{p}");
        assert!(p.to_string().contains("point loop"), "a thousand lamps are one loop: {p}");
        let within = SceneLights { points: vec![lamp_at(Vec3::ZERO)], ..Default::default() };
        let within = lit_plan(CameraKind::Chase, within, Mat4::IDENTITY, RenderSettings::default());
        assert_eq!(within.lighting.as_ref().unwrap().left_out, 0);
        assert!(!within.to_string().contains("left out"));
    }

    /// Draws wholly behind the eye or beside the view are not planned; anything that reaches
    /// into the view is, even when all its corners lie outside it.
    #[test]
    fn draws_outside_the_view_are_culled() {
        let projection = glam::camera::rh::proj::directx::perspective(60f32.to_radians(), 16.0 / 9.0, 0.1, 1000.0);
        let look = glam::camera::rh::view::look_at_mat4(Vec3::ZERO, Vec3::NEG_Z, Vec3::Y);
        let view = View {
            view_proj: projection * look,
            car_frame: Mat4::from_translation(Vec3::new(0.0, 0.0, 20.0)),
            eye: Vec3::ZERO,
        };
        let at = |handle, centre: Vec3, half: Vec3, placement| MeshSummary {
            handle: MeshHandle(handle),
            part: Part::Buildings,
            name: None,
            placement,
            triangles: 12,
            bounds: Some(Aabb { min: centre - half, max: centre + half }),
            model: None,
            surface: None,
            maps: None,
        };
        let cube = Vec3::ONE;
        assert!(view.may_see(&at(0, Vec3::new(0.0, 0.0, -10.0), cube, Placement::World)), "ahead");
        assert!(!view.may_see(&at(0, Vec3::new(0.0, 0.0, 10.0), cube, Placement::World)), "behind the eye");
        assert!(!view.may_see(&at(0, Vec3::new(50.0, 0.0, -10.0), cube, Placement::World)), "far to the right");
        assert!(!view.may_see(&at(0, Vec3::new(0.0, 40.0, -10.0), cube, Placement::World)), "far above");
        // A wall across the whole view, its corners all outside it.
        assert!(view.may_see(&at(0, Vec3::new(0.0, 0.0, -5.0), Vec3::new(100.0, 100.0, 0.1), Placement::World)));
        // A ground plane under the eye reaching far ahead and behind.
        assert!(view.may_see(&at(0, Vec3::new(0.0, -1.5, 0.0), Vec3::new(500.0, 0.0, 500.0), Placement::World)));
        // The car's frame puts its box 20 m behind the eye.
        assert!(!view.may_see(&at(0, Vec3::ZERO, cube, Placement::Car)));
        assert!(view.may_see(&at(0, Vec3::new(0.0, 0.0, -30.0), cube, Placement::Car)));
        let scene = [
            at(0, Vec3::new(0.0, 0.0, -10.0), cube, Placement::World),
            at(1, Vec3::new(0.0, 0.0, 10.0), cube, Placement::World),
        ];
        let p = FramePlan::flat(&scene, CameraKind::Chase, &view, &RenderSettings::default(), CAPS, FORMAT);
        assert_eq!((draws_of(&p, 0), draws_of(&p, 1)), (2, 0), "{p}");
    }

    /// The clear colour of a lit frame that tone-maps in its pass is the display value of the
    /// sky the HDR path clears to.
    #[test]
    fn the_fused_sky_is_the_tone_mapped_hdr_sky() {
        let lights = SceneLights::default();
        let p = lit_plan(CameraKind::Chase, lights.clone(), Mat4::IDENTITY, RenderSettings::default());
        let clear = p.passes[0].color.and_then(|c| c.clear).expect("cleared");
        let expected = Lighting::default().tone_mapper.display(sky_color(&lights), 1.0);
        assert_eq!(clear, opaque(expected));
        assert!(clear[..3].iter().all(|c| (0.0..=1.0).contains(c)));
    }

    /// Book §7.6: the driver gets the rear-view mirror and the chase camera the wing mirror, each
    /// through a pass from its mirrored view (mirrored winding, the car left out inside); the top
    /// view and mirrors off get none; the glass is drawn among the opaque draws, before the sky.
    #[test]
    fn each_camera_gets_its_own_mirror() {
        use nvmc_scene::camera;
        let mirrors = nvmc_scene::mirror::car_mirrors();
        let on = Lighting {
            sky: SkySource::Analytic,
            mirror: MirrorSettings { on: true, ..MirrorSettings::default() },
            ..Lighting::default()
        };
        let settings = RenderSettings::default();
        let car = Mat4::from_translation(Vec3::new(5.0, 0.0, -3.0));
        // The world spread round the car, so every mirror sees some of it.
        let mut scene = scene();
        for mesh in scene.iter_mut().filter(|m| m.placement == Placement::World) {
            mesh.bounds = Some(Aabb { min: Vec3::new(-100.0, -1.0, -100.0), max: Vec3::new(100.0, 0.0, 100.0) });
        }
        let plan_of = |kind: CameraKind, lighting: &Lighting| {
            let camera = match kind {
                CameraKind::Driver => camera::driver_view(car),
                CameraKind::Chase => camera::chase_view(car),
                _ => camera::top_view(&Aabb { min: Vec3::splat(-50.0), max: Vec3::splat(50.0) }, settings.aspect()),
            };
            let view = View {
                view_proj: camera.projection.matrix(settings.aspect(), true) * camera.view,
                car_frame: car,
                eye: camera.eye,
            };
            let lights = SceneLights::default();
            FramePlan::lit(&scene, kind, &view, &settings, lighting, CAPS, FORMAT, lights, &mirrors, &Kept::default())
        };
        for (kind, inside) in [(CameraKind::Driver, true), (CameraKind::Chase, false)] {
            let plan = plan_of(kind, &on);
            let shown = plan.lighting.as_ref().unwrap().mirror.expect("a mirror");
            assert_eq!(shown.mirror.inside, inside, "{kind:?}");
            assert!(shown.renders);
            let pass = plan.passes.iter().find(|p| p.name == "mirror").expect("a mirror pass");
            assert_eq!(plan.views[pass.view.unwrap().0 as usize].name, "mirror");
            let mirrored_draws: Vec<&Draw> = pass.draws.iter().filter(|d| matches!(d, Draw::Mesh { .. })).collect();
            assert!(!mirrored_draws.is_empty());
            for draw in mirrored_draws {
                let Draw::Mesh { pipeline: PipelineId::Lit(v), mesh } = draw else { panic!("{draw:?}") };
                assert!(v.mirrored && !v.masked);
                assert!(!(inside && plan.mesh(*mesh).placement == Placement::Car), "the rear-view mirror sees no car");
            }
            let lit = plan.passes.iter().find(|p| p.name == "lit").unwrap();
            let glass = lit.draws.iter().position(|d| matches!(d, Draw::Mirror { .. })).expect("the glass");
            let sky = lit.draws.iter().position(|d| matches!(d, Draw::Sky { .. })).expect("the sky");
            assert!(glass < sky, "the glass is opaque: drawn before the sky");
            let Draw::Mirror { pipeline: PipelineId::Mirror { masked, .. }, texture } = lit.draws[glass] else {
                panic!()
            };
            assert_eq!(masked, inside, "masked by the cabin in the driver's view");
            assert!(lit.reads.contains(&texture) && plan.texture(texture).kept);
        }
        assert!(plan_of(CameraKind::Top, &on).lighting.unwrap().mirror.is_none());
        let off = Lighting { mirror: MirrorSettings { on: false, ..on.mirror }, ..on };
        let plan = plan_of(CameraKind::Driver, &off);
        assert!(plan.lighting.as_ref().unwrap().mirror.is_none() && plan.passes.iter().all(|p| p.name != "mirror"));
        assert!(plan.textures.iter().all(|t| !t.name.starts_with("mirror")));
    }

    /// A street of buildings and the car, under the sun, seen by a chase-like camera.
    fn shadow_scene() -> Vec<MeshSummary> {
        let mut meshes =
            vec![summary(0, Part::Ground, Placement::World, 2), summary(1, Part::Road, Placement::World, 160)];
        for i in 0..8 {
            let mut building = summary(2 + i, Part::Buildings, Placement::World, 12);
            let at = Vec3::new(if i % 2 == 0 { -12.0 } else { 12.0 }, 5.0, -30.0 * i as f32);
            building.bounds = Some(Aabb { min: at - Vec3::splat(5.0), max: at + Vec3::splat(5.0) });
            meshes.push(building);
        }
        meshes.push(summary(20, Part::CarBody, Placement::Car, 12));
        meshes
    }

    fn chase_view(eye: Vec3) -> View {
        let projection =
            nvmc_scene::camera::Projection::Perspective { fov_y: 45f32.to_radians(), near: 0.1, far: 300.0 };
        let look = glam::camera::rh::view::look_to_mat4(eye, Vec3::new(0.0, -0.2, -1.0), Vec3::Y);
        View {
            // Reversed Z, as `RenderSettings::default`.
            view_proj: projection.matrix(16.0 / 9.0, true) * look,
            car_frame: Mat4::from_translation(eye - Vec3::new(0.0, 1.5, -4.0)),
            eye,
        }
    }

    fn sun_lights(direction: Vec3) -> SceneLights {
        let sun = nvmc_scene::lights::Sun { direction: direction.normalize(), color: Vec3::ONE };
        SceneLights { sun: Some(sun), ..SceneLights::default() }
    }

    fn shadow_plan(shadows: crate::settings::Shadows, view: &View, lights: &SceneLights, kept: &Kept) -> FramePlan {
        let lighting = Lighting { shadows, ..Lighting::default() };
        let settings = RenderSettings::default();
        FramePlan::lit(
            &shadow_scene(),
            CameraKind::Chase,
            view,
            &settings,
            &lighting,
            CAPS,
            FORMAT,
            lights.clone(),
            &[],
            kept,
        )
    }

    fn after(plan: &FramePlan, kept: Kept) -> Kept {
        let shadow = plan.lighting.as_ref().and_then(|l| l.shadow.as_ref()).expect("a shadow plan");
        Kept { sun_shadow: KeptSunShadow::after(shadow, kept.sun_shadow), ..kept }
    }

    /// Book chapter 8 with our cascades: the static world's cascades are rendered only when the
    /// sun moves or the view leaves a cascade's margin, the car's map every frame; every lit draw
    /// the sun reaches looks them up, and at night there is nothing of it.
    #[test]
    fn static_cascades_are_rendered_only_when_the_sun_moves_or_the_view_leaves_them() {
        let shadows = crate::settings::Shadows::maps();
        let sun = sun_lights(Vec3::new(0.4, 1.0, 0.6));
        let view = chase_view(Vec3::new(0.0, 1.5, 10.0));
        let first = shadow_plan(shadows, &view, &sun, &Kept::default());
        assert_eq!(
            pass_names(&first)[..4],
            ["sun cascade 0", "sun cascade 1", "sun cascade 2", "car shadow"],
            "{first}"
        );
        let map = first.textures.iter().position(|t| t.name == SUN_SHADOW).expect("the maps");
        assert!(first.textures[map].kept && first.textures[map].desc.layers == 4 && first.textures[map].desc.array);
        let lit = first.passes.iter().find(|p| p.name == "lit").unwrap();
        assert!(lit.reads.contains(&TextureId(map as u8)));
        for draw in &lit.draws {
            if let Draw::Mesh { pipeline: PipelineId::Lit(v), .. } = draw {
                assert!(matches!(v.shadow, ShadowLookup::Depth { .. }), "{draw:?}");
            }
        }
        // The car's map holds the car and nothing else, in its corner, which it clears alone
        // (the rest of its layer is loaded, not cleared); the cascades hold no ground, road or
        // car and clear their whole layers.
        let car_pass = first.passes.iter().find(|p| p.name == CAR_SHADOW_PASS).unwrap();
        let corner = (CAR_MAP_TEXELS as f32 / 2048.0).to_bits();
        assert_eq!(car_pass.draws[0], Draw::CornerClear { packed: false, extent: corner });
        assert!(car_pass.draws[1..].iter().all(|d| matches!(d, Draw::Mesh { mesh, .. } if mesh.0 == 20)));
        assert!(car_pass.draws.len() > 1 && car_pass.depth.is_some_and(|d| d.clear.is_none() && d.store));
        for pass in first.passes.iter().filter(|p| p.name.starts_with("sun cascade")) {
            assert!(
                pass.draws.iter().all(|d| matches!(d, Draw::Mesh { mesh, .. } if (2..10).contains(&mesh.0))),
                "{}",
                pass.name
            );
            assert!(pass.depth.is_some_and(|d| d.clear.is_some()), "{}", pass.name);
        }
        // The RGBA8 map's corner: its digits loaded, and cleared by the draw.
        let packed = crate::settings::Shadows { format: ShadowFormat::Rgba8, ..shadows };
        let packed = shadow_plan(packed, &view, &sun, &Kept::default());
        let car_pass = packed.passes.iter().find(|p| p.name == CAR_SHADOW_PASS).unwrap();
        assert_eq!(car_pass.draws[0], Draw::CornerClear { packed: true, extent: corner });
        assert!(car_pass.color.is_some_and(|c| c.clear.is_none() && c.store), "{packed}");
        let kept = after(&first, Kept::default());
        let still = shadow_plan(shadows, &view, &sun, &kept);
        assert_eq!(pass_names(&still)[0], "car shadow", "the sun and the view stood still: {still}");
        assert!(!pass_names(&still).iter().any(|n| n.starts_with("sun cascade")));
        // A step of 20 cm stays inside every cascade's margin; 60 m leaves them.
        let near = shadow_plan(shadows, &chase_view(Vec3::new(0.0, 1.5, 9.8)), &sun, &kept);
        assert!(!pass_names(&near).iter().any(|n| n.starts_with("sun cascade")), "{near}");
        let far = shadow_plan(shadows, &chase_view(Vec3::new(0.0, 1.5, -50.0)), &sun, &kept);
        assert!(pass_names(&far).contains(&"sun cascade 0"), "{far}");
        let moved = shadow_plan(shadows, &view, &sun_lights(Vec3::new(0.5, 1.0, 0.6)), &kept);
        assert_eq!(pass_names(&moved)[..4], ["sun cascade 0", "sun cascade 1", "sun cascade 2", "car shadow"]);
        // Another map size or cascade count is another texture: every layer is rendered.
        for other in
            [crate::settings::Shadows { size: 1024, ..shadows }, crate::settings::Shadows { cascades: 2, ..shadows }]
        {
            let resized = shadow_plan(other, &view, &sun, &kept);
            let rendered = &resized.lighting.as_ref().unwrap().shadow.as_ref().unwrap().rendered;
            assert_eq!(rendered.len() as u32, other.cascades + 1, "{resized}");
        }
        let night = shadow_plan(shadows, &view, &SceneLights { sun: None, ..SceneLights::default() }, &kept);
        assert!(night.lighting.as_ref().unwrap().shadow.is_none());
        assert!(!night.textures.iter().any(|t| t.name == SUN_SHADOW), "{night}");
    }

    /// The book's map is fitted to the scene and drawn every frame with every caster, the car
    /// too; its draws darken the whole colour, the unlit ones included.
    #[test]
    fn the_book_map_is_rendered_every_frame_with_every_caster() {
        let shadows = crate::settings::Shadows::book();
        let sun = sun_lights(Vec3::new(2.4, 1.0, 0.0));
        let view = chase_view(Vec3::new(0.0, 1.5, 10.0));
        let first = shadow_plan(shadows, &view, &sun, &Kept::default());
        let second = shadow_plan(shadows, &view, &sun, &Kept::default());
        for plan in [&first, &second] {
            assert_eq!(pass_names(plan)[0], SUN_SHADOW);
            let pass = &plan.passes[0];
            let casters: Vec<u32> = pass
                .draws
                .iter()
                .filter_map(|d| match d {
                    Draw::Mesh { mesh, .. } => Some(mesh.0),
                    _ => None,
                })
                .collect();
            assert!(casters.contains(&20) && !casters.contains(&0) && !casters.contains(&1), "{casters:?}");
        }
        let map = first.textures.iter().find(|t| t.name == SUN_SHADOW).unwrap();
        assert!(!map.kept && map.desc.layers == 1 && map.desc.size == TextureSize::Fixed { width: 4096, height: 4096 });
        let lit = first.passes.iter().find(|p| p.name == "lit").unwrap();
        assert!(lit.draws.iter().all(|d| !matches!(d, Draw::Mesh { pipeline: PipelineId::Lit(v), .. }
            if v.shadow != ShadowLookup::Depth { filter: crate::settings::ShadowFilter::Single, book: true })));
        // The RGBA8 map renders colour digits through a depth buffer of its own.
        let packed = crate::settings::Shadows { format: ShadowFormat::Rgba8, ..shadows };
        let packed = shadow_plan(packed, &view, &sun, &Kept::default());
        let pass = &packed.passes[0];
        assert!(pass.color.is_some() && pass.depth.is_some_and(|d| d.layer.is_none()), "{packed}");
        assert!(pass.draws.iter().all(|d| d.pipeline() == PipelineId::ShadowCaster { packed: true, slope_bias: 0 }));
    }

    /// Shadow volumes (book §8.5): the depth of the draws the sun lights, then every caster's
    /// volume (the car's too, in view or not) into the same depth-stencil texture, then each of
    /// those draws twice over it; no map, and reflections and mirrors unshadowed. Without depth
    /// clamping, or at night, there are none.
    #[test]
    fn shadow_volumes_count_before_the_lit_pass_draws_twice() {
        let shadows = crate::settings::Shadows::of(ShadowMode::Volumes);
        let sun = sun_lights(Vec3::new(0.4, 1.0, 0.6));
        let view = chase_view(Vec3::new(0.0, 1.5, 10.0));
        let plan = shadow_plan(shadows, &view, &sun, &Kept::default());
        let names = pass_names(&plan);
        let at = names.iter().position(|&n| n == SUN_VOLUME_DEPTH_PASS).expect("the depth pass");
        assert_eq!(names[at..at + 3], [SUN_VOLUME_DEPTH_PASS, SUN_VOLUMES_PASS, "lit"], "{plan}");
        assert!(!plan.textures.iter().any(|t| t.name == SUN_SHADOW), "{plan}");
        let [depth, volumes, lit] = [at, at + 1, at + 2].map(|i| &plan.passes[i]);
        let attachment = |p: &PassPlan| p.depth.expect("a depth attachment");
        assert!(plan.texture(attachment(depth).texture).desc.format.has_stencil_aspect());
        assert!(attachment(depth).clear.is_some() && attachment(depth).store);
        assert!(attachment(volumes).clear.is_none() && attachment(volumes).store);
        assert!(attachment(lit).clear.is_none());
        assert_eq!(attachment(depth).texture, attachment(lit).texture);
        // Every caster, and nothing that only receives.
        let meshes = |p: &PassPlan| -> Vec<u32> {
            p.draws.iter().filter_map(|d| if let Draw::Mesh { mesh, .. } = d { Some(mesh.0) } else { None }).collect()
        };
        let mut casters = meshes(volumes);
        casters.sort();
        assert_eq!(casters, [2, 3, 4, 5, 6, 7, 8, 9, 20]);
        assert!(volumes.draws.iter().all(|d| d.pipeline() == PipelineId::VolumeStencil));
        // Each sun-lit draw of the lit pass twice, after its depth.
        for mesh in meshes(depth) {
            let lookups: Vec<ShadowLookup> = lit
                .draws
                .iter()
                .filter_map(|d| match d {
                    Draw::Mesh { pipeline: PipelineId::Lit(v), mesh: m } if m.0 == mesh => Some(v.shadow),
                    _ => None,
                })
                .collect();
            assert_eq!(
                lookups,
                [ShadowLookup::Stencil { sun_blocked: false }, ShadowLookup::Stencil { sun_blocked: true }],
                "mesh {mesh}"
            );
        }
        assert!(meshes(depth).contains(&0), "the ground receives: {plan}");
        // Reflections see no volumes.
        let lighting = Lighting { shadows, reflections: Reflections::Dynamic, ..Lighting::default() };
        let settings = RenderSettings::default();
        let scene = shadow_scene();
        let reflecting = FramePlan::lit(
            &scene,
            CameraKind::Chase,
            &view,
            &settings,
            &lighting,
            CAPS,
            FORMAT,
            sun.clone(),
            &[],
            &Kept::default(),
        );
        for pass in reflecting.passes.iter().filter(|p| p.name == REFLECTION_PASS) {
            assert!(
                pass.draws
                    .iter()
                    .all(|d| !matches!(d.pipeline(), PipelineId::Lit(v) if v.shadow != ShadowLookup::None))
            );
        }
        let unclamped = Capabilities { unclipped_depth: false, ..CAPS };
        let lighting = Lighting { shadows, ..Lighting::default() };
        let without = FramePlan::lit(
            &scene,
            CameraKind::Chase,
            &view,
            &settings,
            &lighting,
            unclamped,
            FORMAT,
            sun,
            &[],
            &Kept::default(),
        );
        assert!(
            without.lighting.as_ref().unwrap().shadow.is_none() && !pass_names(&without).contains(&SUN_VOLUMES_PASS)
        );
        let night = shadow_plan(shadows, &view, &SceneLights::default(), &Kept::default());
        assert!(!pass_names(&night).contains(&SUN_VOLUMES_PASS), "{night}");
    }

    /// Under our maps the headlights cast through a perspective map each, drawn every frame
    /// without the car, and `lamps` lamps (the nearest the view may see) through six faces each
    /// without the lamp posts; the draws they reach look the maps up, the others do not; the
    /// book's look and `lamps` 0 leave the lamps alone.
    #[test]
    fn headlights_and_the_nearest_lamps_cast_through_maps_of_their_own() {
        let view = chase_view(Vec3::new(0.0, 1.5, 10.0));
        let headlight = nvmc_scene::lights::SpotLight {
            position: Vec3::new(0.0, 0.7, 4.0),
            direction: Vec3::NEG_Z,
            color: Vec3::ONE,
            cos_cutoff: 0.9,
            falloff: 2.0,
            range: 40.0,
        };
        let mut scene = shadow_scene();
        scene.push(summary(30, Part::Lamps, Placement::World, 40));
        // Lamps 20, 50 and 200 m ahead of the eye.
        let points = vec![
            lamp_at(Vec3::new(3.0, 5.0, -40.0)),
            lamp_at(Vec3::new(3.0, 5.0, -10.0)),
            lamp_at(Vec3::new(3.0, 5.0, -190.0)),
        ];
        let lights = SceneLights { spots: vec![headlight; 2], points, ..SceneLights::default() };
        let plan_with = |shadows: crate::settings::Shadows| {
            let lighting = Lighting { shadows, ..Lighting::default() };
            FramePlan::lit(
                &scene,
                CameraKind::Chase,
                &view,
                &RenderSettings::default(),
                &lighting,
                CAPS,
                FORMAT,
                lights.clone(),
                &[],
                &Kept::default(),
            )
        };
        let plan = plan_with(crate::settings::Shadows { lamps: 1, ..crate::settings::Shadows::maps() });
        let local = plan.lighting.as_ref().unwrap().local_shadow.clone().expect("local maps");
        let lights_cast: Vec<LocalLight> = local.casters.iter().map(|c| c.light).collect();
        assert_eq!(lights_cast, [LocalLight::Spot(0), LocalLight::Spot(1), LocalLight::Point(1)], "{plan}");
        assert_eq!(local.layers.len(), 2 + 6);
        let texture = plan.textures.iter().position(|t| t.name == LOCAL_SHADOW).expect("the local maps");
        assert_eq!(plan.textures[texture].desc.layers, 8);
        let names = pass_names(&plan);
        assert_eq!(names.iter().filter(|&&n| n == HEADLIGHT_SHADOW_PASS).count(), 2, "{plan}");
        assert_eq!(names.iter().filter(|&&n| n == LAMP_SHADOW_PASS).count(), 6, "{plan}");
        for pass in plan.passes.iter().filter(|p| p.name == HEADLIGHT_SHADOW_PASS || p.name == LAMP_SHADOW_PASS) {
            for draw in &pass.draws {
                let Draw::Mesh { mesh, .. } = draw else { continue };
                let m = plan.mesh(*mesh);
                assert!(m.part != Part::Ground && m.part != Part::Road, "{}: {m:?}", pass.name);
                let holder = if pass.name == HEADLIGHT_SHADOW_PASS {
                    m.placement == Placement::Car
                } else {
                    m.part == Part::Lamps
                };
                assert!(!holder, "{} draws what holds its light: {m:?}", pass.name);
            }
        }
        // Draws the headlights reach read the maps; the lit pass reads the texture.
        let lit = plan.passes.iter().find(|p| p.name == "lit").unwrap();
        assert!(lit.reads.contains(&TextureId(texture as u8)));
        for draw in &lit.draws {
            let Draw::Mesh { pipeline: PipelineId::Lit(v), mesh } = draw else { continue };
            let list = &plan.lighting.as_ref().unwrap().reaching[mesh];
            // The lamp with maps first in the window, and only it and the headlights look them up.
            let lamp = list.points.contains(&1);
            assert!(!lamp || list.points[0] == 1, "mesh {mesh:?}: {list:?}");
            let expected = lit_variant::LocalShadowed { points: lamp as u16, spots: list.spots.len() as u16 };
            assert_eq!(v.local_shadows, expected, "mesh {mesh:?}: {list:?}");
            // The k-th spot's call reads layer k (draw_lights.wgsl): the window lists them so.
            let local = plan.lighting.as_ref().unwrap().local_shadow.as_ref().unwrap();
            for (k, &spot) in list.spots.iter().enumerate() {
                let caster = local.caster(LocalLight::Spot(spot)).expect("a headlight's map");
                assert_eq!(caster.first_layer as usize, k, "mesh {mesh:?}: {list:?}");
            }
        }
        // No lamp without `lamps`, no headlight without `headlights`; nothing local under the
        // book's look.
        let headlights_only = plan_with(crate::settings::Shadows::maps());
        assert_eq!(headlights_only.lighting.as_ref().unwrap().local_shadow.as_ref().unwrap().layers.len(), 2);
        let none = plan_with(crate::settings::Shadows { headlights: false, ..crate::settings::Shadows::maps() });
        assert!(none.lighting.as_ref().unwrap().local_shadow.is_none(), "{none}");
        let book = plan_with(crate::settings::Shadows { lamps: 2, ..crate::settings::Shadows::book() });
        assert!(
            book.lighting.as_ref().unwrap().local_shadow.is_none()
                && !book.textures.iter().any(|t| t.name == LOCAL_SHADOW)
        );
    }

    /// The Shadows panel's view: with `show_maps`, after the maps' passes, one pass per layer
    /// draws it from the maps into its layer of a kept image, the car's corner of its layer
    /// filling its image; without, nothing.
    #[test]
    fn the_panel_sees_each_sun_map_when_asked() {
        let sun = sun_lights(Vec3::new(0.4, 1.0, 0.6));
        let view = chase_view(Vec3::new(0.0, 1.5, 10.0));
        let shown = crate::settings::Shadows { show_maps: true, ..crate::settings::Shadows::maps() };
        let plan = shadow_plan(shown, &view, &sun, &Kept::default());
        let maps = TextureId(plan.textures.iter().position(|t| t.name == SUN_SHADOW).expect("the maps") as u8);
        let image = plan.textures.iter().position(|t| t.name == SHADOW_MAP_VIEW).expect("the panel's image");
        assert!(plan.textures[image].kept && plan.textures[image].desc.layers == 4, "{plan}");
        let names = pass_names(&plan);
        let first = names.iter().position(|&n| n == SHADOW_MAP_VIEW_PASS).expect("the view's passes");
        assert!(names[..first].contains(&CAR_SHADOW_PASS), "after the maps: {names:?}");
        let views: Vec<&PassPlan> = plan.passes.iter().filter(|p| p.name == SHADOW_MAP_VIEW_PASS).collect();
        assert_eq!(views.len(), 4);
        for (layer, pass) in views.iter().enumerate() {
            assert_eq!(pass.reads, [maps]);
            // The car's map, the last layer, fills the view from its corner.
            let extent = if layer == 3 { CAR_MAP_TEXELS as f32 / 2048.0 } else { 1.0 };
            let extent = extent.to_bits();
            assert_eq!(pass.draws, [Draw::ShadowMapView { packed: false, layer: layer as u32, extent }]);
            let target = pass.color.expect("a colour target").target;
            assert_eq!(target, Target::Layer { texture: TextureId(image as u8), layer: layer as u32, level: 0 });
        }
        let hidden = shadow_plan(crate::settings::Shadows::maps(), &view, &sun, &Kept::default());
        assert!(
            !pass_names(&hidden).contains(&SHADOW_MAP_VIEW_PASS)
                && !hidden.textures.iter().any(|t| t.name == SHADOW_MAP_VIEW)
        );
    }
}
