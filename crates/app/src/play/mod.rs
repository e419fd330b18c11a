//! `nvmc play`: the desktop client. winit owns the window, egui draws the debug panels, and the
//! car runs on the same fixed 60 Hz step as the headless renderer (accumulated from wall time;
//! with `--frames` exactly one step per frame, so a screenshot is repeatable).

use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use nvmc_core::offscreen;
use nvmc_core::race_view;
use nvmc_core::settings::Texturing;
use nvmc_core::timing::{LaggedTimer, PassTimes};
use nvmc_core::{Gpu, Lighting, RenderSettings, Renderer};
use nvmc_scene::Race;
use nvmc_scene::camera::{CameraKind, Cameras};
use nvmc_scene::laps::RaceProgress;
use nvmc_scene::sim::{self, Car, ScriptedDriver, StepClock};
use nvmc_scene::surface::TextureSet;
use nvmc_scene::world::Drawable;
use winit::application::ApplicationHandler;
use winit::event::{ElementState, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{KeyCode, PhysicalKey};

use keys::Command;
use winit::window::{Window, WindowId};

use crate::Failure;
use crate::cli::{Drive, PlayArgs};

mod gamepad;
mod hud;
mod keys;
mod panels;

pub use panels::PANELS;

/// Frame times kept for the graph.
const FRAME_HISTORY: usize = 240;
const LOG_LINES: usize = 50;

pub fn run(args: &PlayArgs) -> Result<(), Failure> {
    let race = crate::load_race(args.race.as_deref())?;
    let car = crate::load_car(&args.car)?;
    let textures = crate::load_textures(args.textures.as_deref())?;
    let event_loop = EventLoop::new().map_err(|e| Failure::System(format!("cannot open a window: {e}")))?;
    let mut app = App::new(args.clone(), race, car);
    app.texture_set = textures;
    event_loop.run_app(&mut app).map_err(|e| Failure::System(format!("window event loop failed: {e}")))?;
    if let Some(failure) = app.failure.take() {
        return Err(failure);
    }
    match &args.frame_times {
        Some(path) => write_frame_times(path, &app.records),
        None => Ok(()),
    }
}

/// A drawn frame's CPU times, milliseconds.
struct DrawTimes {
    cpu_ms: f64,
    present_ms: f64,
}

/// One drawn frame's times, for `--frame-times`.
struct FrameRecord {
    /// Seconds simulated since the lights came on.
    sim_time: f64,
    /// From this frame's start to the next one's: what the player sees (0 for the last frame).
    frame_ms: f64,
    /// From the frame's start to its submission: simulation, planning, egui and encoding.
    cpu_ms: f64,
    /// Handing the picture to the window system (with lavapipe: waiting for the GPU and copying).
    present_ms: f64,
    /// Arrives a few frames late; None where the adapter has no timestamps or the ring was full.
    gpu: Option<PassTimes>,
    /// Draws that used a general stand-in while their own pipeline compiled.
    stand_ins: usize,
    compiling: usize,
    /// Pipelines created so far (a frame that first draws with one may take longer).
    pipelines: usize,
    /// The process's resident memory, MiB, every `MEMORY_SAMPLE_FRAMES` frames.
    resident_mib: Option<f64>,
}

/// Resident memory is sampled in `--frame-times` once in this many frames.
const MEMORY_SAMPLE_FRAMES: usize = 100;

/// The process's resident set (`VmRSS` of /proc/self/status), MiB; None where there is none.
fn resident_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

/// Writes the records as CSV through a temporary file, so a failure leaves no half-written file.
fn write_frame_times(path: &std::path::Path, records: &[FrameRecord]) -> Result<(), Failure> {
    let mut csv = String::from(
        "frame,sim_time_s,frame_ms,cpu_ms,present_ms,gpu_ms,stand_ins,compiling,pipelines,resident_mib,gpu_passes\n",
    );
    for (frame, r) in records.iter().enumerate() {
        let gpu = r.gpu.as_ref().map_or(String::new(), |g| format!("{:.3}", g.total()));
        let passes: Vec<String> =
            r.gpu.iter().flat_map(|g| &g.passes).map(|(name, ms)| format!("{name}={ms:.3}")).collect();
        let resident = r.resident_mib.map_or(String::new(), |mib| format!("{mib:.1}"));
        csv += &format!(
            "{frame},{:.4},{:.3},{:.3},{:.3},{gpu},{},{},{},{resident},{}\n",
            r.sim_time,
            r.frame_ms,
            r.cpu_ms,
            r.present_ms,
            r.stand_ins,
            r.compiling,
            r.pipelines,
            passes.join(" ")
        );
    }
    let temporary = path.with_extension("csv.partial");
    std::fs::write(&temporary, csv).and_then(|()| std::fs::rename(&temporary, path)).map_err(|e| {
        let _ = std::fs::remove_file(&temporary);
        Failure::Input(format!("--frame-times: cannot write '{}': {e}", path.display()))
    })?;
    crate::say(&format!("wrote {} ({} frames)", path.display(), records.len()));
    Ok(())
}

/// What lives only while the window exists.
struct Windowed {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    /// Its size is the window's last non-zero size, from `Resized` events: the client never asks
    /// the window system (an X window destroyed from outside answers with an error that winit
    /// unwraps).
    config: wgpu::SurfaceConfiguration,
    /// The window reported 0×0 (minimised): nothing is drawn until it returns.
    minimised: bool,
    /// Physical pixels per logical point, from `ScaleFactorChanged` events.
    scale_factor: f32,
    /// When the window opened: egui's clock.
    opened: Instant,
    gpu: Gpu,
    renderer: Renderer,
    egui_state: egui_winit::State,
    egui_renderer: egui_wgpu::Renderer,
    timer: Option<LaggedTimer>,
    /// Each uploaded texture's mip levels as egui images (size in texels), for the Textures panel:
    /// the surfaces' by `Surface` name, the car's maps by their labels.
    level_images: LevelImages,
    /// With the lap's precompile, the pipelines made so far that the client has named: those
    /// after the precompile were not foreseen by it, and each costs a compile while racing. None
    /// without one (the chapters 2–5 look compiles its few pipelines at its first frame).
    pipelines_named: Option<usize>,
}

impl Windowed {
    /// This frame's egui input, as `egui_winit::State::take_egui_input` makes it but from the
    /// size and scale the events reported.
    fn egui_input(&mut self) -> egui::RawInput {
        let pixels_per_point = self.egui_state.egui_ctx().zoom_factor() * self.scale_factor;
        let points = egui::vec2(self.config.width as f32, self.config.height as f32) / pixels_per_point;
        let (opened, scale_factor) = (self.opened, self.scale_factor);
        let input = self.egui_state.egui_input_mut();
        input.time = Some(opened.elapsed().as_secs_f64());
        input.screen_rect = Some(egui::Rect::from_min_size(egui::Pos2::ZERO, points));
        input.viewport_id = egui::ViewportId::ROOT;
        input.viewports.entry(egui::ViewportId::ROOT).or_default().native_pixels_per_point = Some(scale_factor);
        input.take()
    }
}

type LevelImages = std::collections::BTreeMap<String, Vec<(egui::TextureId, [u32; 2])>>;

struct App {
    args: PlayArgs,
    race: Race,
    /// The car's drawables in car space, uploaded when the window opens.
    car_drawables: Vec<Drawable>,
    car: Car,
    /// The lights, the laps and their times, and the car put back on the road.
    progress: RaceProgress,
    /// Esc: the pause menu is up and the simulation stands still.
    paused: bool,
    /// The pause menu's Quit.
    quit: bool,
    /// F12: the next frame is written to a timestamped PNG.
    screenshot_requested: bool,
    /// None where no gamepad can be read (or without the `gamepad` feature).
    gamepad: Option<gamepad::Gamepad>,
    /// `--drive scripted`: the scripted driver of `nvmc render --time` holds the wheel.
    driver: Option<ScriptedDriver>,
    cameras: Cameras,
    /// Everything but the lighting, which `lit` and `lighting` decide.
    settings: RenderSettings,
    /// Lit (book chapter 6) or the chapters 2–5 look.
    lit: bool,
    /// The Lighting panel's values, kept while the frame is unlit so switching back restores them.
    lighting: Lighting,
    /// Textured (book chapter 7), when lit.
    textured: bool,
    /// The Textures panel's values, kept while the frame is untextured.
    texturing: Texturing,
    /// `--textures`: the book's images, handed to the renderer when the window opens.
    texture_set: Option<TextureSet>,
    windowed: Option<Windowed>,
    frames_drawn: u64,
    clock: StepClock,
    last_frame: Option<Instant>,
    frame_ms: VecDeque<f32>,
    /// The last frames' CPU times and GPU pass times, for the Timings panel.
    cpu_ms: VecDeque<f32>,
    gpu_times: VecDeque<PassTimes>,
    /// Every frame's times when `--frame-times` asks for them.
    records: Vec<FrameRecord>,
    frame_started: Option<Instant>,
    log: VecDeque<String>,
    cursor: (f32, f32),
    failure: Option<Failure>,
}

impl App {
    fn new(args: PlayArgs, race: Race, car_drawables: Vec<Drawable>) -> App {
        let settings = RenderSettings { msaa: args.msaa, ..RenderSettings::default() };
        let mut app = App {
            car: Car::on_start(&race),
            progress: RaceProgress::new(&race),
            paused: false,
            quit: false,
            screenshot_requested: false,
            gamepad: None,
            driver: (args.drive == Drive::Scripted).then(|| ScriptedDriver::new(&race)),
            cameras: Cameras::new(&race),
            race,
            car_drawables,
            lit: args.lighting.is_some(),
            lighting: args.lighting.unwrap_or_default(),
            textured: args.texturing.is_some(),
            texturing: args.texturing.unwrap_or_default(),
            texture_set: None,
            args,
            settings,
            windowed: None,
            frames_drawn: 0,
            clock: StepClock::default(),
            last_frame: None,
            frame_ms: VecDeque::with_capacity(FRAME_HISTORY),
            cpu_ms: VecDeque::with_capacity(FRAME_HISTORY),
            gpu_times: VecDeque::with_capacity(FRAME_HISTORY),
            records: Vec::new(),
            frame_started: None,
            log: VecDeque::new(),
            cursor: (0.0, 0.0),
            failure: None,
        };
        // `--time`: the scripted driver's part of the race, before the first frame.
        let driver = ScriptedDriver::new(&app.race);
        for _ in 0..(app.args.time / sim::STEP).round() as u64 {
            let controls = driver.controls(&app.car.state);
            app.progress.step(&mut app.car, controls);
        }
        app.log(format!("nvmc {} on race {:?}", env!("CARGO_PKG_VERSION"), app.race.name));
        match gamepad::Gamepad::open() {
            Ok(pad) => app.gamepad = Some(pad),
            Err(reason) => app.log(format!("no gamepad: {reason}")),
        }
        app.log(
            "drive: arrows (W/A/S/D unless observing); cameras: 1-5 or C; Esc: pause; the Keys panel lists every key"
                .into(),
        );
        app
    }

    /// The window's title.
    fn title(&self) -> String {
        format!("nvmc — {}", self.race.name)
    }

    fn log(&mut self, line: String) {
        if self.log.len() == LOG_LINES {
            self.log.pop_front();
        }
        self.log.push_back(line);
    }

    fn open(&mut self, event_loop: &ActiveEventLoop) -> Result<Windowed, String> {
        let attributes = Window::default_attributes()
            .with_title(self.title())
            .with_inner_size(winit::dpi::PhysicalSize::new(self.settings.width, self.settings.height));
        let window =
            Arc::new(event_loop.create_window(attributes).map_err(|e| format!("cannot create the window: {e}"))?);
        // Asked once, before anything can have destroyed the window.
        let size = window.inner_size();
        self.attach(event_loop, window, size)
    }

    /// Everything that draws into `window` of `size`, made anew: on opening, and when the GPU
    /// device is lost (the renderer is rebuilt from the scene; the race is the App's and goes on).
    fn attach(
        &mut self,
        event_loop: &ActiveEventLoop,
        window: Arc<Window>,
        size: winit::dpi::PhysicalSize<u32>,
    ) -> Result<Windowed, String> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(Box::new(
            event_loop.owned_display_handle(),
        )));
        let surface =
            instance.create_surface(window.clone()).map_err(|e| format!("cannot create the window surface: {e}"))?;
        let gpu = Gpu::with_instance(instance, Some(&surface)).map_err(|e| e.to_string())?;
        let caps = surface.get_capabilities(&gpu.adapter);
        // Display-value targets, like the offscreen path (see nvmc_core::renderer); egui also
        // blends in gamma space and expects a non-sRGB framebuffer.
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| !f.is_srgb())
            .or(caps.formats.first().copied())
            .ok_or("the surface offers no format")?;
        // COPY_SRC lets --screenshot read the window's own picture back.
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | (caps.usages & wgpu::TextureUsages::COPY_SRC);
        let config = wgpu::SurfaceConfiguration {
            usage,
            format,
            width: size.width.max(1),
            height: size.height.max(1),
            present_mode: wgpu::PresentMode::AutoVsync,
            desired_maximum_frame_latency: 2,
            alpha_mode: wgpu::CompositeAlphaMode::Auto,
            view_formats: vec![],
            color_space: wgpu::SurfaceColorSpace::Auto,
        };
        surface.configure(&gpu.device, &config);
        let mut renderer = race_view::renderer_for(&gpu, &self.race, &self.car_drawables);
        if let Some(set) = self.texture_set.take() {
            renderer.set_textures(set);
        }
        if self.lit {
            self.compile_the_lap(&gpu, &mut renderer, &window, &config);
        }
        // No frame waits for a pipeline the lap did not foresee (a light list off the road, a
        // panel's new model): a general one draws while it compiles.
        renderer.compile_in_background(&gpu);
        let timer = LaggedTimer::new(&gpu);
        let egui_ctx = egui::Context::default();
        egui_ctx.all_styles_mut(|style| {
            style.visuals.window_shadow = egui::Shadow::NONE;
            style.visuals.popup_shadow = egui::Shadow::NONE;
        });
        let egui_state = egui_winit::State::new(
            egui_ctx,
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(gpu.device.limits().max_texture_dimension_2d as usize),
        );
        let egui_renderer = egui_wgpu::Renderer::new(
            &gpu.device,
            format,
            egui_wgpu::RendererOptions { dithering: false, ..Default::default() },
        );
        self.log(format!("adapter: {}, surface {format:?}", gpu.adapter_name()));
        Ok(Windowed {
            scale_factor: window.scale_factor() as f32,
            window,
            surface,
            config,
            minimised: false,
            opened: Instant::now(),
            gpu,
            egui_state,
            egui_renderer,
            timer,
            level_images: LevelImages::new(),
            pipelines_named: self.lit.then(|| renderer.pipelines_made()),
            renderer,
        })
    }

    /// Compiles, before the first frame, the lit pipelines a lap along the road draws with from
    /// every camera (`race_view::lap_pipelines`), with a progress bar on the terminal and in the
    /// window's title.
    fn compile_the_lap(
        &mut self,
        gpu: &Gpu,
        renderer: &mut Renderer,
        window: &Window,
        config: &wgpu::SurfaceConfiguration,
    ) {
        let started = Instant::now();
        let settings = RenderSettings {
            width: config.width,
            height: config.height,
            lighting: Some(self.lighting),
            texturing: self.textured.then_some(self.texturing),
            ..self.settings
        };
        let keys = race_view::lap_pipelines(renderer, &self.race, &CameraKind::ALL, &settings, config.format);
        let planned = started.elapsed();
        let bar = indicatif::ProgressBar::new(keys.len() as u64).with_message("compiling the lap's pipelines");
        bar.set_style(
            indicatif::ProgressStyle::with_template("{msg} {bar:30} {pos}/{len} {elapsed}").expect("a valid template"),
        );
        // Not `window.title()`: winit's X11 backend answers it with an empty string, and a window
        // left without its title cannot be found by name (`.ci/resize-smoke`).
        let title = self.title();
        let made_before = renderer.pipelines_made();
        renderer.precompile(gpu, &keys, settings.texturing.as_ref(), |done, total| {
            bar.set_position(done as u64);
            window.set_title(&format!("{title} — compiling pipelines {done}/{total}"));
        });
        bar.finish_and_clear();
        window.set_title(&title);
        let line = format!(
            "compiled {} pipelines for the lap ({} foreseen, and their stand-ins) in {:.1} s (planned in {:.2} s)",
            renderer.pipelines_made() - made_before,
            keys.len(),
            started.elapsed().as_secs_f64(),
            planned.as_secs_f64()
        );
        crate::say(&line);
        self.log(line);
    }

    /// Advances the simulation by the wall time since the last frame, in fixed steps.
    fn simulate(&mut self) {
        let now = Instant::now();
        let elapsed = self.last_frame.map_or(0.0, |t| now.duration_since(t).as_secs_f32());
        self.last_frame = Some(now);
        if elapsed > 0.0 {
            push_bounded(&mut self.frame_ms, elapsed * 1000.0);
        }
        let (pad, start) = self.gamepad.as_mut().map_or((None, false), gamepad::Gamepad::poll);
        if start {
            self.set_paused(!self.paused);
        }
        if self.paused {
            return;
        }
        let steps = if self.args.frames.is_some() { 1 } else { self.clock.advance(elapsed as f64) };
        for _ in 0..steps {
            let controls = match &self.driver {
                Some(driver) => driver.controls(&self.car.state),
                None => pad.map_or(self.cameras.car_controls(), |pad| self.cameras.car_controls().or(pad)),
            };
            let laps = self.progress.laps().len();
            self.progress.step(&mut self.car, controls);
            if let Some(&time) = self.progress.laps().get(laps) {
                let best = if self.progress.best_lap() == Some(time) { " (best)" } else { "" };
                self.log(format!("lap {} in {}{best}", laps + 1, nvmc_scene::laps::lap_clock(time)));
            }
        }
        let dt = if self.args.frames.is_some() { sim::STEP } else { elapsed };
        self.cameras.update(dt, self.car.state.frame());
    }

    /// A press or release of `code`, by the bindings of `keys::BINDINGS`.
    fn key(&mut self, code: KeyCode, pressed: bool) {
        let key = match keys::command(code) {
            Some(Command::Camera(key)) => key,
            Some(command) if pressed => return self.command(command),
            _ => return,
        };
        let (camera, mode) = (self.cameras.active, self.cameras.observer.mode);
        self.cameras.key(key, pressed);
        if self.cameras.active != camera {
            self.log(format!("camera: {:?}", self.cameras.active));
        }
        if self.cameras.observer.mode != mode {
            self.log(format!("observer: {:?}", self.cameras.observer.mode));
        }
    }

    /// A key's command other than the cameras' held keys, on its press.
    fn command(&mut self, command: Command) {
        match command {
            Command::Camera(_) => {}
            Command::Headlights => {
                let headlights = &mut self.lighting.lights.headlights;
                *headlights = !*headlights;
                let state = if *headlights { "on" } else { "off" };
                self.log(format!("headlights {state}{}", if self.lit { "" } else { " (seen when lit)" }));
            }
            Command::ResetCar if !self.paused => {
                self.progress.reset_car(&mut self.car);
                self.log("the car is back on the road".into());
            }
            Command::ResetCar => {}
            Command::Pause => self.set_paused(!self.paused),
            Command::Screenshot => self.screenshot_requested = true,
        }
    }

    fn set_paused(&mut self, paused: bool) {
        self.paused = paused;
        // No held key drives on after the pause, and the paused time is not simulated.
        self.cameras.release_all();
        self.clock = StepClock::default();
    }

    /// The pause menu's restart: the car on its start pose and the lights on again.
    fn restart(&mut self) {
        self.car = Car::on_start(&self.race);
        self.progress = RaceProgress::new(&self.race);
        self.set_paused(false);
        self.log("race restarted".into());
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) {
        let started = Instant::now();
        // The previous frame lasted until this one starts.
        if let (Some(previous), Some(record)) = (self.frame_started, self.records.last_mut()) {
            record.frame_ms = started.duration_since(previous).as_secs_f64() * 1000.0;
        }
        self.frame_started = Some(started);
        self.simulate();
        let Some(mut windowed) = self.windowed.take() else { return };
        // `--lose-device N`: the device destroyed before frame N, as a driver reset would.
        if self.args.lose_device == Some(self.frames_drawn) && windowed.gpu.lost().is_none() {
            windowed.gpu.device.destroy();
            windowed.gpu.wait_idle();
        }
        if let Some(reason) = windowed.gpu.lost() {
            let line = format!("the GPU device was lost ({reason}) before frame {}; rebuilding", self.frames_drawn);
            eprintln!("note: {line}");
            self.log(line);
            let (window, config) = (windowed.window.clone(), windowed.config.clone());
            // The old surface goes before the new one is made on the same window.
            drop(windowed);
            match self.attach(event_loop, window, winit::dpi::PhysicalSize::new(config.width, config.height)) {
                Ok(rebuilt) => windowed = rebuilt,
                Err(message) => {
                    self.failure =
                        Some(Failure::System(format!("the GPU device was lost and not regained: {message}")));
                    return;
                }
            }
        }
        let outcome = self.draw(&mut windowed);
        self.windowed = Some(windowed);
        match outcome {
            Ok(Some(DrawTimes { cpu_ms, present_ms })) => {
                self.frames_drawn += 1;
                self.name_unforeseen_pipelines();
                push_bounded(&mut self.cpu_ms, cpu_ms as f32);
                if self.args.frame_times.is_some() {
                    let w = self.windowed.as_ref().expect("put back above");
                    self.records.push(FrameRecord {
                        sim_time: self.progress.simulated(),
                        frame_ms: 0.0,
                        cpu_ms,
                        present_ms,
                        gpu: None,
                        stand_ins: w.renderer.stand_ins(),
                        compiling: w.renderer.compiles_pending(),
                        pipelines: w.renderer.pipelines_made(),
                        resident_mib: self
                            .records
                            .len()
                            .is_multiple_of(MEMORY_SAMPLE_FRAMES)
                            .then(resident_mib)
                            .flatten(),
                    });
                }
            }
            Ok(None) => {}
            Err(message) => self.failure = Some(Failure::System(message)),
        }
        if let Some(w) = self.windowed.as_mut()
            && let Some(timer) = &mut w.timer
        {
            for times in timer.collect(&w.gpu) {
                if let Some(record) = self.records.get_mut(times.frame as usize) {
                    record.gpu = Some(times.clone());
                }
                if self.gpu_times.len() == FRAME_HISTORY {
                    self.gpu_times.pop_front();
                }
                self.gpu_times.push_back(times);
            }
        }
    }

    /// Names, on stderr and in the log, each pipeline made since the last frame: after the lap's
    /// precompile, one the lap did not foresee (`race_view::lap_pipelines`).
    fn name_unforeseen_pipelines(&mut self) {
        let Some(w) = self.windowed.as_mut() else { return };
        let Some(named) = w.pipelines_named else { return };
        let lines: Vec<String> = w
            .renderer
            .pipelines_made_since(named)
            .iter()
            .map(|(id, format)| {
                format!("frame {} compiled a pipeline the lap did not foresee: {id} in {format:?}", self.frames_drawn)
            })
            .collect();
        w.pipelines_named = Some(w.renderer.pipelines_made());
        for line in lines {
            eprintln!("note: {line}");
            self.log(line);
        }
    }

    /// Draws one frame and returns its CPU times; `Ok(None)` when the surface had nothing to
    /// draw into (minimised, lost).
    fn draw(&mut self, w: &mut Windowed) -> Result<Option<DrawTimes>, String> {
        let started = self.frame_started.unwrap_or_else(Instant::now);
        if w.minimised {
            return Ok(None);
        }
        let texture = match w.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t) | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => return Ok(None),
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                w.surface.configure(&w.gpu.device, &w.config);
                return Ok(None);
            }
            wgpu::CurrentSurfaceTexture::Validation => return Err("the window surface failed validation".into()),
        };
        let view = texture.texture.create_view(&Default::default());
        let plan = self.plan(&w.renderer, &w.config);

        self.refresh_level_images(w, &plan);
        let raw_input = w.egui_input();
        let ctx = w.egui_state.egui_ctx().clone();
        let level_images = &w.level_images;
        let full_output = ctx.run_ui(raw_input, |ui| {
            self.panels(ui.ctx(), &plan, &mut w.renderer, level_images);
            self.hud(ui.ctx());
        });
        w.egui_state.handle_platform_output(&w.window, full_output.platform_output);
        let jobs = ctx.tessellate(full_output.shapes, full_output.pixels_per_point);
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [w.config.width, w.config.height],
            pixels_per_point: full_output.pixels_per_point,
        };

        // The plan's passes and the panels' pass after them.
        let profiler = w.timer.as_ref().and_then(LaggedTimer::for_frame);
        let timed = profiler.is_some();
        let frame = w.renderer.encode(&w.gpu, &plan, Some(&view), profiler);
        let mut encoder = w.gpu.device.create_command_encoder(&Default::default());

        for (id, deltas) in &full_output.textures_delta.set {
            for delta in deltas {
                w.egui_renderer.update_texture(&w.gpu.device, &w.gpu.queue, *id, delta);
            }
        }
        let extra = w.egui_renderer.update_buffers(&w.gpu.device, &w.gpu.queue, &mut encoder, &jobs, &screen);
        {
            let query = profiler.map(|p| p.begin_pass_query("panels", &mut encoder));
            let mut pass = encoder
                .begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("egui"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations { load: wgpu::LoadOp::Load, store: wgpu::StoreOp::Store },
                    })],
                    depth_stencil_attachment: None,
                    timestamp_writes: query.as_ref().and_then(|q| q.render_pass_timestamp_writes()),
                    occlusion_query_set: None,
                    multiview_mask: None,
                })
                .forget_lifetime();
            w.egui_renderer.render(&mut pass, &jobs, &screen);
            drop(pass);
            if let (Some(profiler), Some(query)) = (profiler, query) {
                profiler.end_query(&mut encoder, query);
            }
        }
        for id in &full_output.textures_delta.free {
            w.egui_renderer.free_texture(id);
        }
        if let Some(timer) = w.timer.as_mut().filter(|_| timed) {
            timer.resolve(&mut encoder);
        }
        let screenshot = self.screenshot_due();
        let readback = screenshot.as_ref().map(|_| offscreen::Readback::new(&w.gpu, &texture.texture));
        if let Some(readback) = &readback {
            readback.record(&mut encoder, &texture.texture);
        }
        w.gpu.queue.submit(frame.into_iter().chain(extra).chain([encoder.finish()]));
        let cpu_ms = started.elapsed().as_secs_f64() * 1000.0;
        if let Some(timer) = w.timer.as_mut().filter(|_| timed) {
            let names = plan.passes.iter().map(|p| p.name).chain(["panels"]).collect();
            timer.submitted(self.frames_drawn, names);
        }
        w.renderer.check_errors(&w.gpu).map_err(|e| e.to_string())?;
        if let (Some(path), Some(readback)) = (screenshot, readback) {
            let image = readback.read(&w.gpu, w.config.format).map_err(|e| e.to_string())?;
            crate::render::write_png(&path, &image, "--screenshot").map_err(|f| match f {
                Failure::Input(m) | Failure::System(m) => m,
            })?;
            crate::say(&format!("wrote {}", path.display()));
        }
        w.window.pre_present_notify();
        let presenting = Instant::now();
        w.gpu.queue.present(texture);
        Ok(Some(DrawTimes { cpu_ms, present_ms: presenting.elapsed().as_secs_f64() * 1000.0 }))
    }

    /// This frame's plan for a target of `config`'s size and format.
    fn plan(&self, renderer: &Renderer, config: &wgpu::SurfaceConfiguration) -> nvmc_core::FramePlan {
        let settings = RenderSettings {
            width: config.width,
            height: config.height,
            lighting: self.lit.then_some(self.lighting),
            texturing: self.textured.then_some(self.texturing),
            ..self.settings
        };
        let camera_view = self.cameras.view(self.car.state.frame(), &self.race, settings.aspect());
        let frame_view = race_view::frame_view(&camera_view, &self.car, &settings);
        race_view::plan_frame(renderer, &self.race, self.cameras.active, &settings, config.format, &frame_view)
    }

    /// The window system destroyed the window: a `--frames` run cut short fails and writes
    /// nothing; an open-ended one ends as if closed.
    fn window_destroyed(&mut self, event_loop: &ActiveEventLoop) {
        let drawn = self.frames_drawn;
        match self.args.frames {
            Some(frames) if drawn < frames => {
                self.failure = Some(Failure::System(format!(
                    "the window was destroyed by the window system after {drawn} of {frames} frames; nothing was written"
                )))
            }
            _ => eprintln!("note: the window was destroyed by the window system after {drawn} frames"),
        }
        event_loop.exit();
    }

    /// Where this frame's picture goes: `--screenshot` on the last frame of a `--frames` run, or a
    /// timestamped file in the working directory after F12.
    fn screenshot_due(&mut self) -> Option<PathBuf> {
        let last = self.args.frames.is_some_and(|frames| frames == self.frames_drawn + 1);
        match &self.args.screenshot {
            Some(path) if last => Some(path.clone()),
            _ if self.screenshot_requested => {
                self.screenshot_requested = false;
                Some(timestamped_screenshot(std::time::SystemTime::now()))
            }
            _ => None,
        }
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.windowed.is_some() {
            return;
        }
        match self.open(event_loop) {
            Ok(windowed) => self.windowed = Some(windowed),
            Err(message) => {
                self.failure = Some(Failure::System(message));
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(w) = self.windowed.as_mut() else { return };
        let consumed = w.egui_state.on_window_event(&w.window, &event).consumed;
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            // Destroyed by the window system (`xdotool windowclose`): the surface goes first, and
            // what the run was to write is not written.
            WindowEvent::Destroyed => {
                self.windowed = None;
                self.window_destroyed(event_loop);
            }
            // A minimised window reports 0×0: keep the old configuration until it returns.
            WindowEvent::Resized(size) => {
                w.minimised = size.width == 0 || size.height == 0;
                if !w.minimised {
                    w.config.width = size.width;
                    w.config.height = size.height;
                    w.surface.configure(&w.gpu.device, &w.config);
                }
            }
            WindowEvent::ScaleFactorChanged { scale_factor, .. } => w.scale_factor = scale_factor as f32,
            WindowEvent::RedrawRequested => {
                self.redraw(event_loop);
                let done = self.args.frames.is_some_and(|n| self.frames_drawn >= n);
                if done || self.quit || self.failure.is_some() {
                    event_loop.exit();
                }
            }
            // Releases always reach the cameras, even over an egui panel, so no key stays held.
            WindowEvent::KeyboardInput { event, .. } if !consumed || event.state == ElementState::Released => {
                if let PhysicalKey::Code(code) = event.physical_key
                    && !event.repeat
                {
                    self.key(code, event.state == ElementState::Pressed);
                }
            }
            WindowEvent::Focused(false) => self.cameras.release_all(),
            WindowEvent::MouseInput { state, .. } if !consumed || state == ElementState::Released => {
                self.cameras.mouse_button(state == ElementState::Pressed, self.cursor.0, self.cursor.1);
            }
            WindowEvent::CursorMoved { position, .. } => {
                self.cursor = (position.x as f32, position.y as f32);
                let (width, height) = (w.config.width as f32, w.config.height as f32);
                self.cameras.mouse_move(self.cursor.0, self.cursor.1, width, height);
            }
            _ => {}
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(w) = &self.windowed {
            w.window.request_redraw();
        }
    }
}

fn push_bounded(history: &mut VecDeque<f32>, value: f32) {
    if history.len() == FRAME_HISTORY {
        history.pop_front();
    }
    history.push_back(value);
}

/// `nvmc-YYYYMMDD-HHMMSS.png` (UTC) in the working directory, `-2`, `-3`… after it when taken
/// within the same second.
fn timestamped_screenshot(now: std::time::SystemTime) -> PathBuf {
    let seconds = now.duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_secs());
    let (year, month, day) = civil_date(seconds / 86_400);
    let time = seconds % 86_400;
    let stem = format!("nvmc-{year:04}{month:02}{day:02}-{:02}{:02}{:02}", time / 3600, time / 60 % 60, time % 60);
    (1..)
        .map(|n| PathBuf::from(if n == 1 { format!("{stem}.png") } else { format!("{stem}-{n}.png") }))
        .find(|path| !path.exists())
        .expect("some suffix is free")
}

/// The proleptic Gregorian date of day `days` after 1970-01-01 (Howard Hinnant's
/// `civil_from_days`).
fn civil_date(days: u64) -> (u64, u64, u64) {
    let z = days + 719_468;
    let era = z / 146_097;
    let day_of_era = z % 146_097;
    let year_of_era = (day_of_era - day_of_era / 1460 + day_of_era / 36_524 - day_of_era / 146_096) / 365;
    let day_of_year = day_of_era - (365 * year_of_era + year_of_era / 4 - year_of_era / 100);
    let month_index = (5 * day_of_year + 2) / 153;
    let day = day_of_year - (153 * month_index + 2) / 5 + 1;
    let month = if month_index < 10 { month_index + 3 } else { month_index - 9 };
    let year = era * 400 + year_of_era + u64::from(month <= 2);
    (year, month, day)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn screenshots_are_named_by_their_utc_time() {
        assert_eq!(civil_date(0), (1970, 1, 1));
        assert_eq!(civil_date(11_016), (2000, 2, 29));
        assert_eq!(civil_date(20_804), (2026, 12, 17));
        let moment = std::time::UNIX_EPOCH + std::time::Duration::from_secs(20_804 * 86_400 + 23 * 3600 + 5 * 60 + 9);
        assert_eq!(timestamped_screenshot(moment), PathBuf::from("nvmc-20261217-230509.png"));
    }
}
