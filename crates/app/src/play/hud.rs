//! What a player sees over the race (egui): the start lights, the speed, the lap and its times,
//! and the pause menu.

use nvmc_scene::laps::{Phase, START_LIGHTS, lap_clock};

use super::App;

const HUD_TEXT: egui::Color32 = egui::Color32::from_rgb(240, 240, 240);
const HUD_BACKGROUND: egui::Color32 = egui::Color32::from_rgba_premultiplied(0, 0, 0, 170);
const LIGHT_ON: egui::Color32 = egui::Color32::from_rgb(230, 30, 20);
const LIGHT_OFF: egui::Color32 = egui::Color32::from_rgb(50, 50, 50);
const GO: egui::Color32 = egui::Color32::from_rgb(40, 220, 60);
/// The lights and the GO above the middle of the screen, clear of the panels along the top.
const LIGHTS_OFFSET: egui::Vec2 = egui::vec2(0.0, -140.0);

impl App {
    pub(super) fn hud(&mut self, ctx: &egui::Context) {
        egui::Area::new(egui::Id::unique("hud"))
            .anchor(egui::Align2::RIGHT_TOP, egui::vec2(-10.0, 10.0))
            .interactable(false)
            .show(ctx, |ui| {
                egui::Frame::NONE.fill(HUD_BACKGROUND).inner_margin(8.0).corner_radius(4.0).show(ui, |ui| {
                    self.race_lines(ui);
                });
            });
        if let Phase::Lights(lit) = self.progress.phase() {
            start_lights(ctx, lit);
        } else if self.progress.race_time() < 1.0 {
            egui::Area::new(egui::Id::unique("go")).anchor(egui::Align2::CENTER_CENTER, LIGHTS_OFFSET).show(
                ctx,
                |ui| {
                    ui.label(egui::RichText::new("GO").size(48.0).strong().color(GO));
                },
            );
        }
        if self.paused {
            self.pause_menu(ctx);
        }
    }

    /// Speed, lap, this lap's time, the last and the best.
    fn race_lines(&self, ui: &mut egui::Ui) {
        let text = |s: String| egui::RichText::new(s).monospace().size(16.0).color(HUD_TEXT);
        let progress = &self.progress;
        ui.label(text(format!("{:>5.0} km/h", self.car.state.speed().abs() * 3.6)));
        ui.label(text(format!("lap {:<3} {}", progress.laps().len() + 1, lap_clock(progress.lap_time()))));
        let or_dash = |time: Option<f64>| time.map_or("–:––.––".to_owned(), lap_clock);
        ui.label(text(format!("last    {}", or_dash(progress.laps().last().copied()))));
        ui.label(text(format!("best    {}", or_dash(progress.best_lap()))));
    }

    fn pause_menu(&mut self, ctx: &egui::Context) {
        egui::Window::new("Paused")
            .id(egui::Id::unique("pause menu"))
            .anchor(egui::Align2::CENTER_CENTER, egui::Vec2::ZERO)
            .collapsible(false)
            .resizable(false)
            .show(ctx, |ui| {
                ui.vertical_centered_justified(|ui| {
                    if ui.button("Resume (Esc)").clicked() {
                        self.set_paused(false);
                    }
                    if ui.button("Restart the race").clicked() {
                        self.restart();
                    }
                    if ui.button("Quit").clicked() {
                        self.quit = true;
                    }
                });
            });
    }
}

/// The start lights across the top of the screen, `lit` of them red.
fn start_lights(ctx: &egui::Context, lit: u32) {
    const RADIUS: f32 = 18.0;
    egui::Area::new(egui::Id::unique("start lights"))
        .anchor(egui::Align2::CENTER_CENTER, LIGHTS_OFFSET)
        .interactable(false)
        .show(ctx, |ui| {
            egui::Frame::NONE.fill(HUD_BACKGROUND).inner_margin(8.0).corner_radius(RADIUS).show(ui, |ui| {
                ui.horizontal(|ui| {
                    for light in 0..START_LIGHTS {
                        let (rect, _) =
                            ui.allocate_exact_size(egui::vec2(2.0 * RADIUS, 2.0 * RADIUS), egui::Sense::hover());
                        let colour = if light < lit { LIGHT_ON } else { LIGHT_OFF };
                        ui.painter().circle_filled(rect.center(), RADIUS, colour);
                    }
                });
            });
        });
}
