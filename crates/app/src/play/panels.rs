//! The debug panels of `nvmc play` (egui): one window per chapter's knobs, and the frame's times.

use std::collections::VecDeque;

use nvmc_core::renderer::MaterialGroup;
use nvmc_core::settings::{
    ANISOTROPY_LEVELS, AmbientSource, CUBE_FACES_PER_FRAME, CUBE_SIZE_RANGE, CubeContent, EXPOSURE_RANGE, Filter,
    MAX_CASCADES, MAX_CUBE_INTERVAL, MAX_LAMP_SHADOWS, MAX_MIRROR_INTERVAL, MIRROR_SIZE_RANGE, Reflections,
    SHADOW_SIZE_RANGE, ShadowFilter, ShadowFormat, ShadowMode, ShadowView, Shadows, SkySource, Texturing,
};
use nvmc_core::timing::PassTimes;
use nvmc_core::{AreaMode, DepthPrecision, Lighting, Renderer, ToneMapper};
use nvmc_scene::camera::{CameraKind, ObserverMode};
use nvmc_scene::lights::TimeOfDay;
use nvmc_scene::material::{MAX_MINNAERT_K, MAX_SHININESS, MIN_ROUGHNESS, Material, ShadingModel};

use super::{App, LevelImages, Windowed};

/// 23:59, the time-of-day slider's end.
const LAST_MINUTE: u32 = 24 * 60 - 1;

impl App {
    /// Panel `name` of `PANELS`, starting in its slot (collapsed unless `--panels` names it), kept within the screen or
    /// `LAYOUT_MIN`, whichever is larger.
    pub(super) fn panel(&self, ctx: &egui::Context, name: &'static str) -> egui::Window<'static> {
        let index = PANELS.iter().position(|p| *p == name).expect("every panel is listed in PANELS");
        let screen = ctx.content_rect();
        let layout = egui::Rect::from_min_size(screen.min, screen.size().max(LAYOUT_MIN));
        // Not in the first frame, though: egui lays a new window out at a guessed 600 points wide,
        // and would push the right-hand panels left over the others to fit that guess.
        let id = panel_id(name);
        let laid_out = ctx.memory(|m| m.area_rect(id).is_some());
        egui::Window::new(name)
            .id(id)
            .default_pos(panel_slot(index))
            .default_open(self.args.panels.contains(&name))
            .constrain_to(layout)
            .constrain(laid_out)
    }

    /// Registers with egui, as images the panels show, the textures uploaded by an earlier frame:
    /// the surfaces' and the car's mip levels, the sky's and the reflection cube's faces, the
    /// mirror's image and the sun's maps (again whenever their sizes change).
    pub(super) fn refresh_level_images(&self, w: &mut Windowed, plan: &nvmc_core::FramePlan) {
        // Textures uploaded by an earlier frame become images the Textures panel can show.
        let mut fresh: Vec<(String, nvmc_core::model_textures::LevelViews)> = Vec::new();
        if let Some(textures) = w.renderer.surface_textures() {
            for surface in plan.surfaces() {
                let (Some(views), Some(levels)) = (textures.level_views(surface), textures.levels(surface)) else {
                    continue;
                };
                fresh.push((format!("{surface:?}"), views.into_iter().zip(levels.iter().copied()).collect()));
            }
        }
        let maps = w.renderer.model_textures();
        if maps.labels().iter().any(|label| !w.level_images.contains_key(label)) {
            fresh.extend(maps.level_views());
        }
        // The sky's cube faces, once a frame has baked or uploaded them, and the reflection
        // cube's (again whenever its size changes).
        for source in [SkySource::Analytic, SkySource::Textures] {
            let name = sky_faces_name(source);
            if let (false, Some(faces)) = (w.level_images.contains_key(&name), w.renderer.sky_faces(source)) {
                let size = if source == SkySource::Analytic { nvmc_core::planner::SKY_CUBE_SIZE } else { 0 };
                fresh.push((name, faces.iter().map(|view| (view.clone(), (size, size))).collect()));
            }
        }
        let reflection_size = self.lighting.reflection_cube.clamped().size;
        let stale = w.level_images.get(REFLECTION_FACES).is_some_and(|faces| faces[0].1[0] != reflection_size);
        if stale {
            for (id, _) in w.level_images.remove(REFLECTION_FACES).unwrap_or_default() {
                w.egui_renderer.free_texture(&id);
            }
        }
        if let (false, Some(faces)) = (w.level_images.contains_key(REFLECTION_FACES), w.renderer.reflection_faces()) {
            let size = (reflection_size, reflection_size);
            fresh.push((REFLECTION_FACES.to_owned(), faces.iter().map(|view| (view.clone(), size)).collect()));
        }
        // The mirror's image (again whenever its size changes).
        let mirror = w.renderer.mirror_image();
        if w.level_images.get(MIRROR_IMAGE).is_some_and(|image| Some(image[0].1[0]) != mirror.as_ref().map(|m| m.1)) {
            for (id, _) in w.level_images.remove(MIRROR_IMAGE).unwrap_or_default() {
                w.egui_renderer.free_texture(&id);
            }
        }
        if let Some((view, size)) = mirror {
            fresh.push((MIRROR_IMAGE.to_owned(), vec![(view, (size, size))]));
        }
        // The sun's maps, grey by depth (again whenever their layer count changes).
        let maps = w.renderer.shadow_map_views();
        if w.level_images.get(SHADOW_MAPS).is_some_and(|images| Some(images.len()) != maps.as_ref().map(Vec::len)) {
            for (id, _) in w.level_images.remove(SHADOW_MAPS).unwrap_or_default() {
                w.egui_renderer.free_texture(&id);
            }
        }
        if let Some(layers) = maps {
            fresh.push((SHADOW_MAPS.to_owned(), layers.into_iter().map(|view| (view, (256, 256))).collect()));
        }
        for (name, levels) in fresh {
            if w.level_images.contains_key(&name) {
                continue;
            }
            let images = levels
                .iter()
                .map(|(view, (width, height))| {
                    let id = w.egui_renderer.register_native_texture(&w.gpu.device, view, wgpu::FilterMode::Nearest);
                    (id, [*width, *height])
                })
                .collect();
            w.level_images.insert(name, images);
        }
    }

    pub(super) fn panels(
        &mut self,
        ctx: &egui::Context,
        plan: &nvmc_core::FramePlan,
        renderer: &mut Renderer,
        level_images: &LevelImages,
    ) {
        self.panel(ctx, "Camera").show(ctx, |ui| {
            let mut active = self.cameras.active;
            for kind in CameraKind::ALL {
                ui.radio_value(&mut active, kind, format!("{kind:?}"));
            }
            if active != self.cameras.active {
                self.cameras.select(active);
            }
            ui.checkbox(&mut self.cameras.photographer.locked, "photographer locked on the car (L/U)");
            let mut trackball = self.cameras.observer.mode == ObserverMode::Trackball;
            if ui.checkbox(&mut trackball, "observer trackball (T)").changed() {
                self.cameras.observer.set_mode(if trackball { ObserverMode::Trackball } else { ObserverMode::Fly });
            }
            // The quality knobs of `nvmc render`, live: the frame-time graph shows what each costs.
            ui.separator();
            // A lit frame has no edges: they belong to the chapters 2–5 look.
            ui.add_enabled(!self.lit, egui::Checkbox::new(&mut self.settings.edges, "edges (book §2.5.3)"));
            ui.horizontal(|ui| {
                ui.label("MSAA");
                ui.radio_value(&mut self.settings.msaa, 1, "1");
                ui.radio_value(&mut self.settings.msaa, 4, "4");
            });
            ui.horizontal(|ui| {
                ui.label("depth");
                ui.radio_value(&mut self.settings.depth, DepthPrecision::Fixed24, "24-bit");
                ui.radio_value(&mut self.settings.depth, DepthPrecision::Float32, "f32");
                ui.checkbox(&mut self.settings.reversed_z, "reversed-Z");
            });
            ui.label(format!(
                "{} draws, {} triangles",
                plan.passes.iter().map(|p| p.draws.len()).sum::<usize>(),
                plan.triangles()
            ));
        });
        self.panel(ctx, "Timings")
            .show(ctx, |ui| timings_panel(ui, &self.frame_ms, &self.cpu_ms, &self.gpu_times, renderer));
        self.panel(ctx, "Car").show(ctx, |ui| {
            let s = &self.car.state;
            ui.label(format!("position  {:8.2} {:8.2} {:8.2}", s.position.x, s.position.y, s.position.z));
            ui.label(format!("heading   {:8.3} rad", s.heading));
            ui.label(format!("speed     {:8.2} m/s", s.speed()));
            let progress = &self.progress;
            ui.label(format!("race time {:8.2} s (from the lights going out)", progress.race_time()));
            ui.label(format!("laps      {:8} of {:.0} m", progress.laps().len(), progress.lap_length()));
            ui.label(format!("on road   {:>8}", if progress.on_road(s.position) { "yes" } else { "no" }));
            ui.label(format!("resets    {:8}", progress.resets()));
        });
        self.panel(ctx, "Lighting").show(ctx, |ui| lighting_panel(ui, &mut self.lit, &mut self.lighting, plan));
        self.panel(ctx, "Materials").vscroll(true).max_height(360.0).show(ctx, |ui| materials_panel(ui, renderer));
        self.panel(ctx, "Textures").vscroll(true).max_height(420.0).show(ctx, |ui| {
            textures_panel(ui, self.lit, &mut self.textured, &mut self.texturing, plan, renderer, level_images)
        });
        self.panel(ctx, "Sky")
            .show(ctx, |ui| sky_panel(ui, self.lit, &mut self.lighting, plan, renderer, level_images));
        self.panel(ctx, "Reflections")
            .show(ctx, |ui| reflections_panel(ui, self.lit, &mut self.lighting, level_images));
        self.panel(ctx, "Mirror").show(ctx, |ui| mirror_panel(ui, self.lit, &mut self.lighting, plan, level_images));
        self.panel(ctx, "Shadows").show(ctx, |ui| shadows_panel(ui, self.lit, &mut self.lighting, plan, level_images));
        self.panel(ctx, "Keys").show(ctx, |ui| {
            egui::Grid::new("keys").striped(true).show(ui, |ui| {
                for binding in super::keys::BINDINGS {
                    ui.monospace(binding.names);
                    ui.label(binding.does);
                    ui.end_row();
                }
            });
        });
        self.panel(ctx, "Log").show(ctx, |ui| {
            egui::ScrollArea::vertical().max_height(120.0).stick_to_bottom(true).show(ui, |ui| {
                for line in &self.log {
                    ui.monospace(line);
                }
            });
        });
    }
}

/// The chapter 6 switches: the chapters 2–5 look or lit, and the lit frame's knobs.
fn lighting_panel(ui: &mut egui::Ui, lit: &mut bool, lighting: &mut Lighting, plan: &nvmc_core::FramePlan) {
    ui.horizontal(|ui| {
        ui.radio_value(lit, false, "chapters 2–5 (unlit)");
        ui.radio_value(lit, true, "lit (chapter 6)");
    });
    ui.add_enabled_ui(*lit, |ui| {
        egui::ComboBox::from_label("shading model").selected_text(lighting.model.name()).show_ui(ui, |ui| {
            for model in ShadingModel::ALL {
                ui.selectable_value(&mut lighting.model, model, model.name());
            }
        });
        let lights = &mut lighting.lights;
        let mut minutes = lights.time_of_day.minutes();
        ui.add(
            egui::Slider::new(&mut minutes, 0..=LAST_MINUTE)
                .text("time of day")
                .custom_formatter(|m, _| TimeOfDay::from_minutes(m as u32).map_or_else(String::new, |t| t.to_string()))
                .custom_parser(|text| TimeOfDay::parse(text).ok().map(|t| t.minutes() as f64)),
        );
        // The book's day-time presets (spec §9).
        ui.horizontal(|ui| {
            for (name, preset) in [("noon", TimeOfDay::NOON), ("dusk", TimeOfDay::DUSK), ("night", TimeOfDay::NIGHT)] {
                if ui.button(name).clicked() {
                    minutes = preset.minutes();
                }
            }
        });
        lights.time_of_day = TimeOfDay::from_minutes(minutes).unwrap_or(lights.time_of_day);
        ui.checkbox(&mut lights.headlights, "headlights (H)");
        ui.checkbox(&mut lighting.headlight_pattern, "headlights project a lens pattern (§7.7.5)");
        ui.horizontal(|ui| {
            ui.label("tunnel area lights (§6.7.7)");
            ui.radio_value(&mut lighting.area, AreaMode::Book, "book 3×2 samples");
            ui.radio_value(&mut lighting.area, AreaMode::Exact, "exact");
        });
        egui::ComboBox::from_label("tone mapper").selected_text(lighting.tone_mapper.name()).show_ui(ui, |ui| {
            for mapper in ToneMapper::ALL {
                ui.selectable_value(&mut lighting.tone_mapper, mapper, mapper.name());
            }
        });
        ui.add(egui::Slider::new(&mut lighting.exposure, EXPOSURE_RANGE).logarithmic(true).text("exposure"));
        ui.add(egui::Slider::new(&mut lighting.crease_degrees, 0.0..=180.0).suffix("°").text("crease angle (§6.6)"));
        ui.separator();
        ui.add(egui::Slider::new(&mut lights.lamp_range, 1.0..=100.0).suffix(" m").text("lamp range"));
        // From −18° (on only once the sky is dark) to 90° (on all day, as in the book).
        ui.add(
            egui::Slider::new(&mut lights.lamps_on_below_sun_degrees, -18.0..=90.0)
                .suffix("°")
                .text("lamps on below sun elevation"),
        );
        ui.add(egui::Slider::new(&mut lights.spot_cutoff_degrees, 0.0..=90.0).suffix("°").text("spot cutoff"));
        ui.add(egui::Slider::new(&mut lights.spot_falloff, 0.0..=128.0).text("spot fall-off f (eq. 6.41)"));
        ui.label("attenuation 1 / (c + l·d + q·d²)");
        let attenuation = &mut lights.attenuation;
        // c stays positive: at 0 the factor is infinite at the light.
        ui.add(egui::Slider::new(&mut attenuation.constant, 0.01..=10.0).logarithmic(true).text("c"));
        ui.add(egui::Slider::new(&mut attenuation.linear, 0.0..=2.0).text("l"));
        ui.add(egui::Slider::new(&mut attenuation.quadratic, 0.0..=1.0).text("q"));
        if let Some(lit_plan) = &plan.lighting {
            let l = &lit_plan.lights;
            ui.label(format!(
                "this frame: sun {}, {} point, {} spot, {} area light(s)",
                if l.sun.is_some() { "on" } else { "off" },
                l.points.len(),
                l.spots.len(),
                l.rects.len()
            ));
            if lit_plan.left_out > 0 {
                ui.label(format!("{} light(s) left out: a draw keeps its nearest", lit_plan.left_out));
            }
        }
    });
}

/// The chapter 7 switches: textures or material colours, and how textures are sampled; each
/// sampled surface's mip levels.
fn textures_panel(
    ui: &mut egui::Ui,
    lit: bool,
    textured: &mut bool,
    texturing: &mut Texturing,
    plan: &nvmc_core::FramePlan,
    renderer: &Renderer,
    level_images: &LevelImages,
) {
    ui.horizontal(|ui| {
        ui.radio_value(textured, false, "material colours");
        ui.radio_value(textured, true, "textured (chapter 7)");
    });
    if !lit {
        ui.label("textures show on lit frames (Lighting panel)");
    }
    ui.add_enabled_ui(*textured, |ui| {
        egui::ComboBox::from_label("filter").selected_text(texturing.filter.name()).show_ui(ui, |ui| {
            for filter in Filter::ALL {
                ui.selectable_value(&mut texturing.filter, filter, filter.name());
            }
        });
        egui::ComboBox::from_label("anisotropy (trilinear only)")
            .selected_text(texturing.anisotropy.to_string())
            .show_ui(ui, |ui| {
                for level in ANISOTROPY_LEVELS {
                    ui.selectable_value(&mut texturing.anisotropy, level, level.to_string());
                }
            });
        ui.add(egui::Slider::new(&mut texturing.mip_bias, -4.0..=4.0).text("mip bias"));
        ui.checkbox(&mut texturing.normal_maps, "normal maps (§7.8)");
        ui.checkbox(&mut texturing.book_surfaces_only, "only what the book textures");
        ui.checkbox(&mut texturing.level_view, "mip levels in false colours (Fig. 7.9)");
        ui.separator();
        for surface in plan.surfaces() {
            let source = renderer.surface_textures().map_or(String::new(), |t| t.set().get(surface).source.clone());
            level_pyramid(ui, &format!("{surface:?}"), &source, level_images);
        }
        // The car's maps, once a frame has drawn them.
        for label in renderer.model_textures().labels() {
            level_pyramid(ui, &label, "the car model", level_images);
        }
    });
}

/// A chapter 7–8 panel's knobs, enabled only on lit frames, which alone show `what`.
fn when_lit(ui: &mut egui::Ui, lit: bool, what: &str, knobs: impl FnOnce(&mut egui::Ui)) {
    if !lit {
        ui.label(format!("{what} on lit frames (Lighting panel)"));
    }
    ui.add_enabled_ui(lit, knobs);
}

/// The level-image name of the mirror's image.
const MIRROR_IMAGE: &str = "mirror";
const SHADOW_MAPS: &str = "sun shadow maps";

/// Book §7.6's mirrors: on or off, the image's size, update interval and MSAA, and the image.
fn mirror_panel(
    ui: &mut egui::Ui,
    lit: bool,
    lighting: &mut Lighting,
    plan: &nvmc_core::FramePlan,
    level_images: &LevelImages,
) {
    when_lit(ui, lit, "the mirrors show", |ui| {
        let m = &mut lighting.mirror;
        ui.checkbox(&mut m.on, "mirrors (the rear-view mirror in the driver's view, the wing mirror outside)");
        ui.add(egui::Slider::new(&mut m.size, MIRROR_SIZE_RANGE).logarithmic(true).text("texels a side"));
        ui.add(egui::Slider::new(&mut m.interval, 1..=MAX_MIRROR_INTERVAL).text("rendered every N frames"));
        ui.horizontal(|ui| {
            ui.label("MSAA");
            ui.radio_value(&mut m.msaa, 1, "1");
            ui.radio_value(&mut m.msaa, 4, "4");
        });
        let Some(shown) = plan.lighting.as_ref().and_then(|l| l.mirror) else {
            ui.label("this camera sees no mirror");
            return;
        };
        let which = if shown.mirror.inside { "rear-view mirror" } else { "wing mirror" };
        let when = if shown.renders { "rendered this frame" } else { "kept from an earlier frame" };
        ui.label(format!("{which}, {}², {when}", shown.size));
        if let Some(image) = level_images.get(MIRROR_IMAGE).and_then(|images| images.first()) {
            ui.image((image.0, egui::vec2(192.0, 192.0)));
        }
    });
}

/// Book chapter 8: the sun's shadow technique and its knobs, and what this frame's plan renders.
fn shadows_panel(
    ui: &mut egui::Ui,
    lit: bool,
    lighting: &mut Lighting,
    plan: &nvmc_core::FramePlan,
    level_images: &LevelImages,
) {
    when_lit(ui, lit, "shadows fall", |ui| {
        let s = &mut lighting.shadows;
        ui.horizontal(|ui| {
            for mode in ShadowMode::ALL {
                // A mode brings its own defaults, as --shadows does.
                if ui.radio(s.mode == mode, mode.name()).clicked() && s.mode != mode {
                    *s = Shadows::of(mode);
                }
            }
        });
        ui.add(egui::Slider::new(&mut s.size, SHADOW_SIZE_RANGE).logarithmic(true).text("texels a side"));
        ui.add_enabled(
            s.mode == ShadowMode::Maps,
            egui::Slider::new(&mut s.cascades, 1..=MAX_CASCADES).text("cascades"),
        );
        ui.add_enabled(
            s.mode == ShadowMode::Maps,
            egui::Slider::new(&mut s.lamps, 0..=MAX_LAMP_SHADOWS).text("lamps casting (cube maps)"),
        );
        ui.add_enabled(
            s.mode == ShadowMode::Maps,
            egui::Checkbox::new(&mut s.headlights, "headlights cast (a map each)"),
        );
        ui.add(egui::Slider::new(&mut s.bias.constant, 0.0..=0.02).logarithmic(true).text("constant bias (depth)"));
        ui.add(egui::Slider::new(&mut s.bias.slope, 0.0..=8.0).text("slope-scaled bias"));
        ui.add(egui::Slider::new(&mut s.bias.normal, 0.0..=4.0).text("normal offset (texels)"));
        ui.horizontal_wrapped(|ui| {
            ui.label("filter");
            for filter in ShadowFilter::ALL {
                ui.radio_value(&mut s.filter, filter, filter.name());
            }
        });
        ui.horizontal(|ui| {
            ui.label("depth stored as");
            ui.radio_value(&mut s.format, ShadowFormat::Depth32, "Depth32Float");
            ui.radio_value(&mut s.format, ShadowFormat::Rgba8, "RGBA8 digits (book §8.3.1)");
        });
        ui.horizontal(|ui| {
            ui.label("show");
            for view in ShadowView::ALL {
                ui.radio_value(&mut s.view, view, view.name());
            }
        });
        ui.checkbox(&mut s.show_maps, "the sun's maps themselves (grey by depth)");
        if let Some(images) = level_images.get(SHADOW_MAPS).filter(|_| s.show_maps) {
            ui.horizontal_wrapped(|ui| {
                for (id, _) in images {
                    ui.image((*id, egui::vec2(128.0, 128.0)));
                }
            });
        }
        let Some(shadow) = plan.lighting.as_ref().and_then(|l| l.shadow.as_ref()) else {
            ui.label("no sun shadow this frame (the sun is down, shadows are off, or volumes on a GPU that cannot clamp depth)");
            return;
        };
        for (k, camera) in shadow.layers.iter().enumerate() {
            let what =
                if shadow.car && k + 1 == shadow.layers.len() { "the car".to_owned() } else { format!("cascade {k}") };
            let when = if shadow.rendered.contains(&(k as u32)) { "rendered this frame" } else { "kept" };
            ui.label(format!(
                "{what}: {:.0} m across, {:.1} cm a texel, {:.0} m of depth, {when}",
                2.0 * camera.half_side,
                100.0 * camera.texel,
                camera.depth_range
            ));
        }
    });
}

/// The level-image name of the dynamic reflection cube's faces.
const REFLECTION_FACES: &str = "reflection cube";

/// The level-image name of the cube faces of `source`.
fn sky_faces_name(source: SkySource) -> String {
    format!("sky: {}", source.name())
}

/// Book §7.7.3: what is drawn behind the scene, the ambient light, and the six faces of the cube
/// the frame draws, laid out as the cube unfolds (Fig. 7.18).
fn sky_panel(
    ui: &mut egui::Ui,
    lit: bool,
    lighting: &mut Lighting,
    plan: &nvmc_core::FramePlan,
    renderer: &Renderer,
    level_images: &LevelImages,
) {
    when_lit(ui, lit, "the sky shows", |ui| {
        ui.horizontal(|ui| {
            ui.label("sky");
            ui.radio_value(&mut lighting.sky, SkySource::Analytic, "analytic (Preetham)");
            ui.add_enabled(
                renderer.has_sky_photos(),
                egui::RadioButton::new(lighting.sky == SkySource::Textures, "the book's photographs"),
            )
            .clicked()
            .then(|| lighting.sky = SkySource::Textures);
            ui.radio_value(&mut lighting.sky, SkySource::Off, "off (clear colour)");
        });
        if !renderer.has_sky_photos() {
            ui.small("photographs: --textures DIR with cubemap/posx.jpg … negz.jpg");
        }
        ui.horizontal(|ui| {
            ui.label("ambient");
            ui.radio_value(&mut lighting.ambient, AmbientSource::Constant, "constant");
            ui.radio_value(&mut lighting.ambient, AmbientSource::Sky, "the sky's (9 harmonics)");
        });
        let Some(sky) = plan.lighting.as_ref().and_then(|l| l.sky) else { return };
        let d = sky.sky.sun_direction;
        ui.label(format!(
            "sun towards ({:.2}, {:.2}, {:.2}){}",
            d.x,
            d.y,
            d.z,
            if sky.bakes { ", baked this frame" } else { "" }
        ));
        cube_cross(ui, level_images.get(&sky_faces_name(sky.source)).map_or(&[][..], Vec::as_slice));
    });
}

/// Book §7.7.4's car reflections: off, the sky's cube or a cube rendered around the car, the
/// dynamic cube's knobs, and its six faces.
fn reflections_panel(ui: &mut egui::Ui, lit: bool, lighting: &mut Lighting, level_images: &LevelImages) {
    when_lit(ui, lit, "reflections show", |ui| {
        ui.horizontal(|ui| {
            ui.label("the car reflects");
            ui.radio_value(&mut lighting.reflections, Reflections::Off, "off");
            ui.radio_value(&mut lighting.reflections, Reflections::Static, "static (the sky's cube)");
            ui.radio_value(&mut lighting.reflections, Reflections::Dynamic, "dynamic (rendered)");
        });
        ui.add_enabled_ui(lighting.reflections == Reflections::Dynamic, |ui| {
            let cube = &mut lighting.reflection_cube;
            let mut exponent = cube.clamped().size.ilog2();
            let (low, high) = (CUBE_SIZE_RANGE.start().ilog2(), CUBE_SIZE_RANGE.end().ilog2());
            ui.add(
                egui::Slider::new(&mut exponent, low..=high)
                    .custom_formatter(|e, _| format!("{}²", 1u32 << e as u32))
                    .text("face size"),
            );
            cube.size = 1 << exponent;
            ui.horizontal(|ui| {
                ui.label("faces per frame");
                for k in CUBE_FACES_PER_FRAME {
                    ui.radio_value(&mut cube.faces_per_frame, k, k.to_string());
                }
            });
            ui.add(egui::Slider::new(&mut cube.interval, 1..=MAX_CUBE_INTERVAL).text("every N frames"));
            ui.horizontal(|ui| {
                ui.label("faces draw");
                for content in CubeContent::ALL {
                    ui.radio_value(&mut cube.content, content, content.name());
                }
            });
        });
        if lighting.reflections == Reflections::Dynamic {
            ui.label("the reflection cube, around the car");
            cube_cross(ui, level_images.get(REFLECTION_FACES).map_or(&[][..], Vec::as_slice));
        }
    });
}

/// Six cube faces unfolded as a cross: +Y above, −X +Z +X −Z across, −Y below (Fig. 7.18).
fn cube_cross(ui: &mut egui::Ui, faces: &[(egui::TextureId, [u32; 2])]) {
    if faces.len() != 6 {
        return;
    }
    // The unfolded cross: +Y above, −X +Z +X −Z across, −Y below.
    let side = 64.0;
    let face = |ui: &mut egui::Ui, index: usize| {
        ui.vertical(|ui| {
            ui.small(nvmc_core::plan::CUBE_FACE_NAMES[index]);
            ui.image((faces[index].0, egui::vec2(side, side)));
        });
    };
    let blank = |ui: &mut egui::Ui| {
        ui.add_space(side + 8.0);
    };
    ui.horizontal(|ui| {
        blank(ui);
        face(ui, 2);
    });
    ui.horizontal(|ui| {
        for index in [1, 4, 0, 5] {
            face(ui, index);
        }
    });
    ui.horizontal(|ui| {
        blank(ui);
        face(ui, 3);
    });
}

/// One texture's mip levels, each at its own size up to 128 points: the pyramid of book §7.3.2.
fn level_pyramid(ui: &mut egui::Ui, name: &str, source: &str, level_images: &LevelImages) {
    let levels = level_images.get(name).map_or(&[][..], Vec::as_slice);
    let sizes: Vec<String> = levels.iter().map(|(_, [w, h])| format!("{w}×{h}")).collect();
    ui.collapsing(format!("{name}: {} levels", levels.len()), |ui| {
        ui.small(source);
        ui.small(sizes.join(" "));
        ui.horizontal_wrapped(|ui| {
            for &(id, [width, height]) in levels {
                let scale = (128.0 / width.max(height) as f32).min(1.0);
                let size = egui::vec2((width as f32 * scale).max(2.0), (height as f32 * scale).max(2.0));
                ui.image((id, size));
            }
        });
    });
}

/// One entry per material group of the scene. The list is read anew every frame, because a
/// group is found by its material and an edit changes it; one pointer edits at most one value a
/// frame, so the rest of this frame's list stays valid.
fn materials_panel(ui: &mut egui::Ui, renderer: &mut Renderer) {
    ui.label("used when lit; colours are linear RGB");
    for group in renderer.material_groups() {
        let MaterialGroup { label, material: before, .. } = &group;
        let mut material = *before;
        ui.collapsing(label, |ui| material_editor(ui, &mut material));
        if material != *before {
            renderer.set_group_material(&group, material);
        }
    }
}

fn material_editor(ui: &mut egui::Ui, material: &mut Material) {
    let name = |model: Option<ShadingModel>| model.map_or("global (Lighting panel)", ShadingModel::name);
    egui::ComboBox::from_label("model").selected_text(name(material.model)).show_ui(ui, |ui| {
        for model in std::iter::once(None).chain(ShadingModel::ALL.map(Some)) {
            ui.selectable_value(&mut material.model, model, name(model));
        }
    });
    ui.horizontal(|ui| {
        ui.color_edit_button_rgb(&mut material.base_color);
        ui.label("base colour");
    });
    ui.label("Phong (§6.8)");
    ui.add(egui::Slider::new(&mut material.ambient, 0.0..=1.0).text("ambient kA"));
    ui.add(egui::Slider::new(&mut material.diffuse, 0.0..=1.0).text("diffuse kD"));
    ui.add(egui::Slider::new(&mut material.specular, 0.0..=1.0).text("specular kS"));
    ui.add(egui::Slider::new(&mut material.shininess, 1.0..=MAX_SHININESS).logarithmic(true).text("shininess ns"));
    ui.label("microfacets (§6.10.1)");
    ui.add(egui::Slider::new(&mut material.roughness, MIN_ROUGHNESS..=1.0).text("roughness"));
    ui.add(egui::Slider::new(&mut material.metalness, 0.0..=1.0).text("metalness"));
    ui.add(egui::Slider::new(&mut material.f0, 0.0..=1.0).text("F0"));
    ui.label("rough diffuse (§6.10.2–3)");
    let quarter_turn = std::f32::consts::FRAC_PI_2;
    ui.add(egui::Slider::new(&mut material.oren_nayar_sigma, 0.0..=quarter_turn).suffix(" rad").text("Oren-Nayar σ"));
    ui.add(egui::Slider::new(&mut material.minnaert_k, 0.0..=MAX_MINNAERT_K).text("Minnaert K"));
}

/// The debug panels, in the order of their start slots.
pub const PANELS: [&str; 12] = [
    "Camera",
    "Timings",
    "Car",
    "Lighting",
    "Materials",
    "Textures",
    "Sky",
    "Reflections",
    "Mirror",
    "Shadows",
    "Log",
    "Keys",
];

/// The smallest screen the panels are laid out on, points. egui keeps a window inside the rect it
/// is constrained to, moving and shrinking it, and remembers the result: constrained to the
/// screen, a window resized to 1×1 would squash every panel into its corner for good.
const LAYOUT_MIN: egui::Vec2 = egui::vec2(800.0, 450.0);

fn panel_id(name: &str) -> egui::Id {
    egui::Id::unique(("panel", name))
}

/// Where panel `index` starts, collapsed (open panels cost frame time on a software rasteriser:
/// the Timings panel shows the "panels" pass): five to a row, so that a row fits an 810-point-wide
/// screen (1280 pixels at 1.5 pixels per point), where egui would push the last ones back over
/// the others.
fn panel_slot(index: usize) -> [f32; 2] {
    const PER_ROW: usize = 5;
    [10.0 + 150.0 * (index % PER_ROW) as f32, 10.0 + 40.0 * (index / PER_ROW) as f32]
}

fn median(values: impl Iterator<Item = f64>) -> f64 {
    let mut sorted: Vec<f64> = values.collect();
    sorted.sort_by(f64::total_cmp);
    sorted.get(sorted.len() / 2).copied().unwrap_or(0.0)
}

/// Where a frame's time goes: the wall time between frames, the CPU's share until submission,
/// and each pass's GPU time (timestamp queries, read back a few frames late), over the last
/// frames, with the pipelines still compiling in the background.
fn timings_panel(
    ui: &mut egui::Ui,
    frame_ms: &VecDeque<f32>,
    cpu_ms: &VecDeque<f32>,
    gpu_times: &VecDeque<PassTimes>,
    renderer: &Renderer,
) {
    let frame = median(frame_ms.iter().map(|&v| v as f64));
    ui.label(format!(
        "frame {frame:.1} ms ({:.0} fps), CPU {:.1} ms",
        1000.0 / frame.max(1e-3),
        median(cpu_ms.iter().map(|&v| v as f64))
    ));
    let mut passes: Vec<&'static str> = Vec::new();
    for name in gpu_times.iter().flat_map(|t| t.passes.iter().map(|(name, _)| *name)) {
        if !passes.contains(&name) {
            passes.push(name);
        }
    }
    if gpu_times.is_empty() {
        ui.label("GPU: no timestamp queries on this adapter");
    } else {
        let per_pass: Vec<String> = passes
            .iter()
            .map(|name| {
                let times =
                    gpu_times.iter().flat_map(|t| t.passes.iter().filter(|(n, _)| n == name).map(|(_, ms)| *ms));
                format!("{name} {:.2}", median(times))
            })
            .collect();
        ui.label(format!("GPU {:.2} ms: {}", median(gpu_times.iter().map(PassTimes::total)), per_pass.join(", ")));
    }
    if renderer.compiles_pending() > 0 {
        ui.label(format!(
            "{} pipeline(s) compiling; {} draw(s) stand in",
            renderer.compiles_pending(),
            renderer.stand_ins()
        ));
    }
    if let Some((pipeline, took)) = renderer.slowest_compile() {
        ui.label(format!("slowest compile {:.0} ms: {pipeline}", took.as_secs_f64() * 1000.0));
    }
    let series = |values: Vec<f64>| -> egui_plot::PlotPoints<'static> {
        values.into_iter().enumerate().map(|(i, v)| [i as f64, v]).collect()
    };
    egui_plot::Plot::new("timings")
        .height(120.0)
        .width(300.0)
        .include_y(0.0)
        .legend(egui_plot::Legend::default())
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .show(ui, |plot| {
            plot.line(egui_plot::Line::new("frame", series(frame_ms.iter().map(|&v| v as f64).collect())));
            plot.line(egui_plot::Line::new("CPU", series(cpu_ms.iter().map(|&v| v as f64).collect())));
            for name in &passes {
                let times = gpu_times
                    .iter()
                    .map(|t| t.passes.iter().find(|(n, _)| n == name).map_or(0.0, |(_, ms)| *ms))
                    .collect();
                plot.line(egui_plot::Line::new(format!("GPU {name}"), series(times)));
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cli::{Command, parse};

    /// egui's input for a screen of `pixels` at 1.5 pixels per point (as on the CI's screen).
    fn input(pixels: egui::Vec2, frame: usize) -> egui::RawInput {
        const PIXELS_PER_POINT: f32 = 1.5;
        let mut input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(egui::Pos2::ZERO, pixels / PIXELS_PER_POINT)),
            time: Some(frame as f64 / 60.0),
            ..Default::default()
        };
        input.viewports.entry(egui::ViewportId::ROOT).or_default().native_pixels_per_point = Some(PIXELS_PER_POINT);
        input
    }

    #[test]
    fn panels_start_apart_and_keep_their_layout_through_a_resize_to_one_pixel() {
        let Ok(Command::Play(args)) = parse(["play", "--look", "book-4.1"].map(String::from)) else { panic!() };
        let race = crate::load_race(None).unwrap_or_else(|_| panic!("the default race"));
        let car = crate::load_car(&args.car).unwrap_or_else(|_| panic!("our car"));
        let gpu = nvmc_core::Gpu::headless().expect("a GPU (lavapipe)");
        let mut renderer = nvmc_core::race_view::renderer_for(&gpu, &race, &car);
        let mut app = App::new(args, race, car);
        let config = wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format: wgpu::TextureFormat::Rgba8Unorm,
            width: 1280,
            height: 720,
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: wgpu::CompositeAlphaMode::Auto,
            view_formats: vec![],
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        let plan = app.plan(&renderer, &config);
        let ctx = egui::Context::default();
        let mut frame = 0;
        let mut layout_after = |pixels: egui::Vec2, frames: usize| -> Vec<egui::Rect> {
            for _ in 0..frames {
                let _ = ctx
                    .run_ui(input(pixels, frame), |ui| app.panels(ui.ctx(), &plan, &mut renderer, &LevelImages::new()));
                frame += 1;
            }
            PANELS
                .iter()
                .map(|name| ctx.memory(|m| m.area_rect(panel_id(name))).expect("the panel was laid out"))
                .collect()
        };
        let start = layout_after(egui::vec2(1280.0, 720.0), 3);
        for (i, a) in start.iter().enumerate() {
            assert!(a.width() > 40.0 && a.height() > 10.0, "{}: {a:?}", PANELS[i]);
            for (j, b) in start.iter().enumerate().skip(i + 1) {
                assert!(!a.intersects(*b), "{} {a:?} overlaps {} {b:?}", PANELS[i], PANELS[j]);
            }
        }
        layout_after(egui::vec2(1.0, 1.0), 3);
        layout_after(egui::vec2(7.0, 500.0), 3);
        assert_eq!(layout_after(egui::vec2(1280.0, 720.0), 3), start);
    }
}
