//! The renderer creates exactly what a frame plan names, and every pipeline variant a plan can
//! name is valid on the device.

use nvmc_core::plan::{FramePlan, PipelineId};
use nvmc_core::race_view::{self, Shot};
use nvmc_core::{DepthPrecision, Gpu, RenderSettings};
use nvmc_scene::camera::CameraKind;

fn small(msaa: u32) -> RenderSettings {
    RenderSettings { width: 64, height: 36, msaa, ..RenderSettings::default() }
}

#[test]
fn only_what_the_plan_names_is_created() {
    let gpu = Gpu::headless().expect("a GPU");
    let race = nvmc_scene::format::default_race();
    let mut renderer = race_view::renderer_for(&gpu, &race, &nvmc_tests::default_car());
    let without_edges =
        Shot::new(&renderer, &race, CameraKind::Chase, 1.0, &RenderSettings { edges: false, ..small(1) });
    without_edges.render(&gpu, &mut renderer).expect("render");
    assert_eq!(renderer.created_pipelines(), vec![PipelineId::Fill { masked: false }]);
    assert_eq!(renderer.uploaded_edge_lists(), 0, "no edge buffers for a plan without edges");

    let chase = Shot::new(&renderer, &race, CameraKind::Chase, 1.0, &small(1));
    chase.render(&gpu, &mut renderer).expect("render");
    let mut expected = chase.plan.pipelines();
    assert_eq!(renderer.created_pipelines(), expected);
    assert_eq!(renderer.uploaded_edge_lists(), renderer.scene().len());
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
                            &shot.frame.view(),
                            &settings,
                            renderer.capabilities(),
                        );
                        let mut encoder = gpu.device.create_command_encoder(&Default::default());
                        renderer.encode(&gpu, &mut encoder, &floor, None, None);
                        gpu.queue.submit([encoder.finish()]);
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
        PipelineId::Fill { masked: false },
        PipelineId::Fill { masked: true },
        PipelineId::Edges { masked: false },
        PipelineId::Edges { masked: true },
        PipelineId::CockpitMask,
        PipelineId::Windshield,
    ];
    assert_eq!(seen, all.to_vec(), "some pipeline variant was never exercised");
}
