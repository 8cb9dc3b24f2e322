//! Many Vulkan instances in one process, one after the other: a test process makes dozens (every
//! renderer of both backends has one), and so does any program that opens and closes renderers.
//! On NVIDIA's driver the thirtieth failed once the loader had loaded and unloaded the driver
//! that often (`src/vulkan_loader.rs`); since the drivers stay loaded, every one opens.

use planar_reflector::assets::SceneAssets;
use planar_reflector::backend::vulkan::vk::context::Validation;
use planar_reflector::backend::vulkan::vk::{Context, ContextOptions};
use planar_reflector::backend::wgpu::{WgpuRenderer, WgpuSettings};
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::Scene;

/// Vulkan contexts and wgpu renderers each, made and dropped in turn.
const ROUNDS: usize = 20;

#[test]
fn forty_instances_made_and_dropped_in_turn_all_open() {
    let assets = SceneAssets::load(&Scene::default()).unwrap();
    for round in 0..ROUNDS {
        let ctx = Context::new(&ContextOptions {
            validation: Validation::Required,
            ..ContextOptions::default()
        })
        .unwrap_or_else(|e| panic!("Vulkan context {round}: {e}"));
        let errors = ctx.validation_log().errors();
        assert!(errors.is_empty(), "Vulkan validation: {errors:#?}");
        drop(ctx);
        let settings = WgpuSettings {
            width: 16,
            height: 16,
            samples: 1,
            stencil_readback: false,
            indirect_first_instance: true,
            render: RenderOptions::default(),
        };
        let renderer = WgpuRenderer::new(None, true, settings, &assets, &[])
            .unwrap_or_else(|e| panic!("wgpu renderer {round}: {e}"));
        renderer.finish().unwrap();
    }
    assert!(
        planar_reflector::vulkan_loader::drivers_kept_loaded(),
        "the drivers are kept loaded once a context has been made"
    );
}
