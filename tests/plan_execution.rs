//! The renderer creates exactly what a frame plan names, and every pipeline variant a plan can
//! name is valid on the device.

use nvmc_core::lit_variant::{LitOutput, LitVariant};
use nvmc_core::plan::{Draw, FramePlan, PassFormat, PipelineId, VertexInput};
use nvmc_core::race_view::{self, Shot};
use nvmc_core::{DepthPrecision, Gpu, RenderSettings};
use nvmc_scene::camera::CameraKind;

fn small(msaa: u32) -> RenderSettings {
    RenderSettings { width: 64, height: 36, msaa, ..RenderSettings::default() }
}

/// A small lit frame under GGX at dusk: the sun low, the lamps and headlights on.
fn ggx_at_dusk() -> RenderSettings {
    let mut lighting = nvmc_core::Lighting { model: nvmc_scene::material::ShadingModel::Ggx, ..Default::default() };
    lighting.lights.time_of_day = nvmc_scene::lights::TimeOfDay::DUSK;
    RenderSettings { lighting: Some(lighting), edges: false, ..small(1) }
}

#[test]
fn only_what_the_plan_names_is_created() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let without_edges =
        Shot::new(&renderer, &race, CameraKind::Chase, 1.0, &RenderSettings { edges: false, ..small(1) });
    without_edges.render(&gpu, &mut renderer).expect("render");
    assert_eq!(renderer.created_pipelines(), vec![PipelineId::Fill { masked: false, under_edges: false }]);
    assert_eq!(renderer.uploaded_edge_lists(), 0, "no edge buffers for a plan without edges");

    let chase = Shot::new(&renderer, &race, CameraKind::Chase, 1.0, &small(1));
    chase.render(&gpu, &mut renderer).expect("render");
    let mut expected = [without_edges.plan.pipelines(), chase.plan.pipelines()].concat();
    expected.sort();
    assert_eq!(renderer.created_pipelines(), expected);
    let edge_draws = chase.plan.passes[0].draws.iter().filter(|d| matches!(d.pipeline(), PipelineId::Edges { .. }));
    assert_eq!(renderer.uploaded_edge_lists(), edge_draws.count(), "an edge list for each mesh in view");
    assert!(!renderer.has_cockpit_geometry(), "no cockpit buffers without the driver camera");

    let driver = Shot::new(&renderer, &race, CameraKind::Driver, 1.0, &small(1));
    driver.render(&gpu, &mut renderer).expect("render");
    assert!(renderer.has_cockpit_geometry());
    expected.extend(driver.plan.pipelines());
    expected.sort();
    expected.dedup();
    assert_eq!(renderer.created_pipelines(), expected);
}

/// Plans every camera with every depth precision, Z convention, sample count and edge setting,
/// and renders each once: wgpu validates every pipeline variant and pass against its targets.
#[test]
fn every_pipeline_variant_validates() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let mut seen = Vec::new();
    for camera in CameraKind::ALL {
        for depth in [DepthPrecision::Fixed24, DepthPrecision::Float32] {
            for reversed_z in [false, true] {
                for msaa in [1, 4] {
                    for edges in [false, true] {
                        let settings = RenderSettings { depth, reversed_z, edges, ..small(msaa) };
                        let shot = Shot::new(&renderer, &race, camera, 1.0, &settings);
                        shot.render(&gpu, &mut renderer).unwrap_or_else(|e| panic!("{camera:?} {settings:?}: {e}"));
                        let floor = FramePlan::depth_only(
                            &renderer.scene(),
                            camera,
                            &shot.view,
                            &settings,
                            renderer.capabilities(),
                        );
                        gpu.queue.submit(renderer.encode(&gpu, &floor, None, None));
                        gpu.check_errors().unwrap_or_else(|e| panic!("depth-only {camera:?} {settings:?}: {e}"));
                        seen.extend(shot.plan.pipelines());
                    }
                }
            }
        }
    }
    seen.sort();
    seen.dedup();
    let all = [
        PipelineId::Fill { masked: false, under_edges: false },
        PipelineId::Fill { masked: false, under_edges: true },
        PipelineId::Fill { masked: true, under_edges: false },
        PipelineId::Fill { masked: true, under_edges: true },
        PipelineId::Edges { masked: false },
        PipelineId::Edges { masked: true },
        PipelineId::CockpitMask,
        PipelineId::Windshield,
    ];
    assert_eq!(seen, all.to_vec(), "some pipeline variant was never exercised");
}

/// Pipelines depend on formats, samples and the depth convention, never the frame size: a
/// window resized ten times compiles nothing new, and the pool remakes only frame-sized textures.
#[test]
fn a_resize_creates_no_pipeline() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let lit = RenderSettings { lighting: Some(nvmc_core::Lighting::default()), ..small(1) };
    for settings in [small(1), small(4), lit] {
        Shot::new(&renderer, &race, CameraKind::Driver, 1.0, &settings).render(&gpu, &mut renderer).expect("render");
        let (pipelines, (textures_made, textures_alive)) = (renderer.pipelines_made(), renderer.textures_made());
        for step in 1..=10u32 {
            let resized = RenderSettings { width: 16 + 7 * step, height: 9 + 5 * step, ..settings };
            let shot = Shot::new(&renderer, &race, CameraKind::Driver, 1.0, &resized);
            shot.render(&gpu, &mut renderer).expect("render");
            assert_eq!(renderer.pipelines_made(), pipelines, "resize {step} of {settings:?} compiled a pipeline");
            let frame_sized = shot.plan.textures.len();
            assert_eq!(renderer.textures_made(), (textures_made + step as usize * frame_sized, textures_alive));
        }
    }
}

/// The mesh store uploads what a draw reads and nothing else: a lit frame uploads smoothed
/// vertices and no edge lists; the chapters 2–5 look no normals.
#[test]
fn vertex_data_is_uploaded_only_for_draws_that_read_it() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let lit = RenderSettings { lighting: Some(nvmc_core::Lighting::default()), edges: false, ..small(1) };
    let shot = Shot::new(&renderer, &race, CameraKind::Chase, 1.0, &lit);
    shot.render(&gpu, &mut renderer).expect("render");
    let drawn = shot.plan.passes.iter().flat_map(|p| &p.draws).filter(|d| matches!(d, Draw::Mesh { .. })).count();
    assert_eq!(renderer.uploaded(VertexInput::Shaded), drawn);
    assert_eq!((renderer.uploaded(VertexInput::Positions), renderer.uploaded(VertexInput::Edges)), (0, 0));
    Shot::new(&renderer, &race, CameraKind::Chase, 1.0, &small(1)).render(&gpu, &mut renderer).expect("render");
    assert!(renderer.uploaded(VertexInput::Edges) > 0);
    // Fills and edges read one position buffer per mesh.
    assert_eq!(renderer.uploaded_position_buffers(), renderer.uploaded(VertexInput::Positions));
    assert_eq!(renderer.uploaded(VertexInput::Positions), renderer.uploaded(VertexInput::Edges));
    assert_eq!(renderer.uploaded(VertexInput::Shaded), drawn, "the flat look uploads no normals");
}

/// Lit frames on the GPU at every depth precision, Z convention and sample count, from the
/// chase and the driver's seat: wgpu validates each pipeline and pass against its targets.
#[test]
fn lit_frames_render_at_every_depth_and_sample_setting() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let mut lighting = nvmc_core::Lighting::default();
    lighting.lights.time_of_day = nvmc_scene::lights::TimeOfDay::NIGHT;
    for camera in [CameraKind::Chase, CameraKind::Driver] {
        for depth in [DepthPrecision::Fixed24, DepthPrecision::Float32] {
            for reversed_z in [false, true] {
                for msaa in [1, 4] {
                    let settings =
                        RenderSettings { depth, reversed_z, lighting: Some(lighting), edges: false, ..small(msaa) };
                    let shot = Shot::new(&renderer, &race, camera, 1.0, &settings);
                    let image =
                        shot.render(&gpu, &mut renderer).unwrap_or_else(|e| panic!("{camera:?} {settings:?}: {e}"));
                    let lit = image.rgba.chunks_exact(4).filter(|p| p[..3] != image.rgba[..3]).count();
                    assert!(lit > 100, "{camera:?} {settings:?}: only {lit} pixels differ from the corner");
                }
            }
        }
    }
}

/// Every lit variant the shader tests validate with naga is also created as a pipeline on the
/// device, into the targets its output needs.
#[test]
fn every_lit_variant_is_a_pipeline_on_the_device() {
    let gpu = Gpu::headless().expect("a GPU");
    let pass = nvmc_core::passes::lit::LitPass::new(&gpu.device);
    let mut slowest = (std::time::Duration::ZERO, String::new());
    for variant in LitVariant::all() {
        let color = match variant.output {
            LitOutput::Hdr => nvmc_core::plan::HDR_FORMAT,
            LitOutput::Display(_) => nvmc_core::offscreen::FORMAT,
        };
        // The cockpit's mask and the shadow volumes' counts live in the stencil.
        let stencil = variant.masked || matches!(variant.shadow, nvmc_core::lit_variant::ShadowLookup::Stencil { .. });
        let depth = if stencil { wgpu::TextureFormat::Depth24PlusStencil8 } else { wgpu::TextureFormat::Depth32Float };
        let format = PassFormat { color: Some(color), depth: Some(depth), samples: 1, reversed_z: true };
        let started = std::time::Instant::now();
        let _pipeline = pass.pipeline(&gpu.device, variant, &format);
        gpu.check_errors().unwrap_or_else(|e| panic!("{variant:?}: {e}"));
        slowest = slowest.max((started.elapsed(), format!("{variant:?}")));
    }
    println!("slowest lit pipeline to create: {:?} for {}", slowest.0, slowest.1);
}

/// With background compiles (the play client), a frame that meets new light lists draws at once
/// with general stand-ins, which loop over the draw's lights, and the exact variants take over
/// once compiled: the two pictures agree to within one 8-bit step.
#[test]
fn stand_ins_draw_while_exact_pipelines_compile() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    renderer.compile_in_background(&gpu);
    let settings = ggx_at_dusk();
    let shot = Shot::new(&renderer, &race, CameraKind::Chase, 1.0, &settings);
    let lit_draws = shot.plan.passes[0].draws.iter().filter(|d| matches!(d.pipeline(), PipelineId::Lit(_))).count();
    let standing_in = shot.render(&gpu, &mut renderer).expect("render");
    assert_eq!(renderer.stand_ins(), lit_draws, "no exact variant was ready for the first frame");
    renderer.wait_for_compiles();
    assert_eq!(renderer.compiles_pending(), 0);
    let exact = shot.render(&gpu, &mut renderer).expect("render");
    assert_eq!(renderer.stand_ins(), 0);
    let steps = standing_in.rgba.iter().zip(&exact.rgba).map(|(a, b)| a.abs_diff(*b)).max().unwrap_or(0);
    assert!(steps <= 1, "stand-ins differ from the exact variants by {steps} steps");
    let (slowest, took) = renderer.slowest_compile().expect("pipelines were compiled");
    assert!(took.as_secs_f64() < 5.0, "{slowest} took {took:?}");
}

/// The pipelines `nvmc play` compiles while a race loads cover every frame of the scripted lap,
/// from the chase and the driver's seat, textured as `nvmc play` starts (the surfaces' textures
/// and the car's maps); compiled beforehand, with their stand-ins, a lap's frames compile nothing
/// and no draw stands in.
#[test]
fn the_loaded_lap_compiles_nothing_while_it_runs() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let settings = RenderSettings { texturing: nvmc_core::settings::Look::Full.texturing(), ..ggx_at_dusk() };
    assert!(settings.texturing.is_some());
    let format = nvmc_core::offscreen::FORMAT;
    let keys = race_view::lap_pipelines(&renderer, &race, &CameraKind::ALL, &settings, format);
    let lit = keys.iter().filter(|(id, _)| matches!(id, PipelineId::Lit(_))).count();
    assert!(lit > 1, "{lit} lit pipelines for a lap at dusk");

    // The scripted driver, which leaves the centreline in corners, every quarter second of a lap.
    let driver = nvmc_scene::sim::ScriptedDriver::new(&race);
    let mut car = nvmc_scene::sim::Car::on_start(&race);
    let mut unforeseen = Vec::new();
    for step in 0..(40.0 / nvmc_scene::sim::STEP) as usize {
        car.step(driver.controls(&car.state));
        if step % 15 != 0 {
            continue;
        }
        for camera in [CameraKind::Chase, CameraKind::Driver] {
            let cameras = race_view::headless_cameras(&race, camera, &car);
            let view =
                race_view::frame_view(&cameras.view(car.state.frame(), &race, settings.aspect()), &car, &settings);
            let plan = race_view::plan_frame(&renderer, &race, camera, &settings, format, &view);
            unforeseen.extend(plan.pipeline_keys().into_iter().filter(|key| !keys.contains(key)).map(|(id, _)| id));
        }
    }
    assert!(unforeseen.is_empty(), "the lap met pipelines it did not foresee: {unforeseen:?}");

    let mut progress = Vec::new();
    renderer.precompile(&gpu, &keys, settings.texturing.as_ref(), |done, total| progress.push((done, total)));
    let made = renderer.pipelines_made();
    let stand_ins = keys.iter().filter_map(|&(id, f)| match id {
        PipelineId::Lit(v) => Some((PipelineId::Lit(v.general()), f)),
        _ => None,
    });
    let mut wanted = keys.clone();
    wanted.extend(stand_ins);
    wanted.sort_by_key(|(id, _)| *id);
    wanted.dedup();
    assert_eq!(made, wanted.len(), "every foreseen pipeline and stand-in, each once");
    assert_eq!(progress.last(), Some(&(made, made)));
    assert!(progress.windows(2).all(|w| w[1].0 == w[0].0 + 1), "progress counts one by one");

    renderer.compile_in_background(&gpu);
    for time in [1.0, 6.0, 12.0] {
        let shot = Shot::new(&renderer, &race, CameraKind::Chase, time, &settings);
        shot.render(&gpu, &mut renderer).expect("render");
        assert_eq!(renderer.stand_ins(), 0, "a draw stood in at {time} s");
    }
    assert_eq!(renderer.pipelines_made(), made, "a frame of the lap compiled a pipeline");
}

/// Texture coordinates and tangents reach the GPU only for draws that read them, beside the
/// shaded streams they share, and are made again for a new crease angle.
#[test]
fn uvs_and_tangents_are_uploaded_only_for_textured_draws() {
    use nvmc_core::mesh_store::MeshStore;
    use nvmc_core::plan::Placement;
    let gpu = Gpu::headless().expect("a GPU");
    let world = nvmc_scene::world::static_drawables(&nvmc_scene::format::default_race());
    let mut store = MeshStore::default();
    let handles: Vec<_> = world.iter().map(|d| store.add(d, Placement::World).handle).collect();
    // A trunk: its sides meet at 22.5°, smooth at the default crease angle and sharp at 1°.
    let trunk = world.iter().position(|d| d.part == nvmc_scene::world::Part::TreeTrunks).expect("trees");
    let (mesh, drawable) = (handles[trunk], &world[trunk]);
    let crease = nvmc_scene::normals::DEFAULT_CREASE_DEGREES;
    store.prepare(&gpu.device, mesh, VertexInput::Shaded, crease);
    assert_eq!(store.uploaded(VertexInput::Textured), 0, "a shaded draw uploads no uvs or tangents");
    let shaded = store.buffers();
    store.prepare(&gpu.device, mesh, VertexInput::Textured, crease);
    assert_eq!(store.uploaded(VertexInput::Textured), 1);
    assert_eq!(store.buffers(), shaded + 2, "positions, normals and indices are shared, uvs and tangents added");
    let vertices = nvmc_scene::normals::smooth_normals(&drawable.mesh, crease).positions.len() as u64;
    let sizes = store.stream_sizes(mesh, VertexInput::Textured).expect("uploaded");
    assert_eq!(sizes, vec![12 * vertices, 12 * vertices, 8 * vertices, 16 * vertices]);

    // A sharper crease splits more vertices: every stream is made again.
    store.prepare(&gpu.device, mesh, VertexInput::Textured, 1.0);
    let split = nvmc_scene::normals::smooth_normals(&drawable.mesh, 1.0).positions.len() as u64;
    let sizes = store.stream_sizes(mesh, VertexInput::Textured).expect("uploaded");
    assert_eq!(sizes[2], 8 * split);
    assert!(split > vertices, "{split} vertices at 1°, {vertices} at {crease}°");

    // The other way round: a shaded draw after a textured one uploads nothing.
    let other = world.iter().position(|d| d.part == nvmc_scene::world::Part::Lamps).expect("lamps");
    store.prepare(&gpu.device, handles[other], VertexInput::Textured, crease);
    let textured = store.buffers();
    store.prepare(&gpu.device, handles[other], VertexInput::Shaded, crease);
    assert_eq!(store.buffers(), textured);
    assert_eq!(store.stream_sizes(handles[other], VertexInput::Shaded).expect("shaded").len(), 2);
}

/// Every pass of a frame is timed, by name and in order (wgpu-profiler's pass queries); the lagged
/// timer of the play client hands the same back a few frames late without waiting.
#[test]
fn every_pass_is_timed_now_and_a_few_frames_late() {
    use nvmc_core::timing::{Clock, FrameTimer, LaggedTimer};
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    // Four samples keep the HDR image: a lit pass and a tone-mapping pass.
    let settings = RenderSettings { lighting: Some(nvmc_core::Lighting::default()), edges: false, ..small(4) };
    let shot = Shot::new(&renderer, &race, CameraKind::Chase, 1.0, &settings);
    let names: Vec<&str> = shot.plan.passes.iter().map(|p| p.name).collect();
    assert_eq!(names, ["lit", "tonemap"]);
    let target = nvmc_core::offscreen::OffscreenTarget::new(&gpu, 64, 36);
    let timer = FrameTimer::new(&gpu);
    assert_eq!(timer.clock(), Clock::GpuTimestamps, "lavapipe has timestamp queries");
    for _ in 0..3 {
        let timing = timer.time_frame(&gpu, &mut renderer, &shot.plan, Some(target.view())).expect("a frame");
        let timed: Vec<&str> = timing.passes.iter().map(|(name, _)| *name).collect();
        assert_eq!(timed, names);
        let sum: f64 = timing.passes.iter().map(|(_, ms)| ms).sum();
        assert!(timing.passes.iter().all(|(_, ms)| ms.is_finite() && *ms >= 0.0), "{:?}", timing.passes);
        assert!(sum > 0.0 && sum <= timing.gpu_ms + 1e-6, "{sum} ms of passes in {} ms", timing.gpu_ms);
        assert!(timing.gpu_ms <= timing.wall_ms, "{timing:?}");
    }

    let mut lagged = LaggedTimer::new(&gpu).expect("timestamps");
    let mut collected = Vec::new();
    for frame in 0..6u64 {
        let profiler = lagged.for_frame();
        let timed = profiler.is_some();
        let passes = renderer.encode(&gpu, &shot.plan, Some(target.view()), profiler);
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        if timed {
            lagged.resolve(&mut encoder);
        }
        gpu.queue.submit(passes.into_iter().chain([encoder.finish()]));
        if timed {
            lagged.submitted(frame, names.clone());
        }
        collected.extend(lagged.collect(&gpu));
    }
    gpu.wait_idle();
    collected.extend(lagged.collect(&gpu));
    let frames: Vec<u64> = collected.iter().map(|t| t.frame).collect();
    assert!(frames.windows(2).all(|w| w[0] < w[1]) && !frames.is_empty(), "{frames:?}");
    assert!(collected.iter().all(|t| t.passes.iter().map(|(n, _)| *n).eq(names.iter().copied()) && t.total() > 0.0));
}

/// A GPU error is reported with the texture or pass that caused it, not as a panic, and the
/// renderer draws on once the plan is sound again.
#[test]
fn a_gpu_error_names_its_texture_or_pass() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let settings = nvmc_core::settings::Look::Full.settings();
    let settings = RenderSettings { width: 64, height: 36, ..settings };
    let shot = Shot::new(&renderer, &race, CameraKind::Chase, 1.0, &settings);
    // A shadow map past every device's largest texture.
    let mut broken = Shot { plan: shot.plan.clone(), view: shot.view, car: shot.car };
    let side = gpu.device.limits().max_texture_dimension_2d + 1;
    let shadow = broken.plan.textures.iter_mut().find(|t| t.name == "sun shadow").expect("the full look's sun map");
    shadow.desc.size = nvmc_core::plan::TextureSize::Fixed { width: side, height: side };
    let error = broken.render(&gpu, &mut renderer).expect_err("an oversized texture").to_string();
    assert!(error.starts_with("GPU error in texture \"sun shadow\""), "{error}");
    assert!(error.contains(&side.to_string()), "{error}");
    // The same renderer, given the sound plan, renders.
    shot.render(&gpu, &mut renderer).expect("the sound plan renders after the broken one");

    // The lit pass drawing into the sun's map, which it samples and which is not its colour
    // target's size: an error inside a pass, not at a texture.
    let mut broken = Shot { plan: shot.plan.clone(), view: shot.view, car: shot.car };
    let sun_map = broken.plan.textures.iter().position(|t| t.name == "sun shadow").expect("the full look's sun map");
    let lit = broken.plan.passes.iter_mut().find(|p| p.name == "lit").expect("the lit pass");
    lit.depth.as_mut().expect("a depth target").texture = nvmc_core::plan::TextureId(sun_map as u8);
    let error = broken.render(&gpu, &mut renderer).expect_err("a pass drawing into what it samples").to_string();
    assert!(error.starts_with("GPU error in pass \"lit\""), "{error}");
    shot.render(&gpu, &mut renderer).expect("the sound plan renders after the broken one");
}

/// The soak's race (`cargo xtask soak`: `nvmc play --drive scripted`, 10,000 frames a step
/// apart), planned frame by frame from every camera, draws with no pipeline the lap's
/// precompile (`race_view::lap_pipelines`) did not foresee: each would compile while racing
/// and step the resident memory up after the warm-up.
#[test]
fn the_soaks_race_meets_only_pipelines_the_lap_foresaw() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let settings = RenderSettings { width: 1280, height: 720, ..nvmc_core::settings::Look::Full.settings() };
    let format = wgpu::TextureFormat::Bgra8UnormSrgb;
    let foreseen = race_view::lap_pipelines(&renderer, &race, &CameraKind::ALL, &settings, format);
    let mut progress = nvmc_scene::laps::RaceProgress::new(&race);
    let mut car = nvmc_scene::sim::Car::on_start(&race);
    let driver = nvmc_scene::sim::ScriptedDriver::new(&race);
    let mut cameras = nvmc_scene::camera::Cameras::new(&race);
    let mut unforeseen = Vec::new();
    for frame in 0..10_000 {
        let controls = driver.controls(&car.state);
        progress.step(&mut car, controls);
        cameras.update(nvmc_scene::sim::STEP, car.state.frame());
        for camera in CameraKind::ALL {
            let view = cameras.view_of(camera, car.state.frame(), &race, settings.aspect());
            let view = race_view::frame_view(&view, &car, &settings);
            let plan = race_view::plan_frame(&renderer, &race, camera, &settings, format, &view);
            for key in plan.pipeline_keys() {
                if !foreseen.contains(&key) && !unforeseen.iter().any(|(_, _, k)| *k == key) {
                    unforeseen.push((frame, camera, key));
                }
            }
        }
    }
    assert!(progress.laps().len() >= 6, "the soak's race runs lap after lap: {:?}", progress.laps());
    assert!(unforeseen.is_empty(), "{unforeseen:?}");
}
