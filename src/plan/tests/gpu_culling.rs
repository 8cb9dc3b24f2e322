//! The plan of the GPU's culling (`--cull gpu`): every object a candidate of every mesh draw,
//! taken from the scene's order the GPU keeps (nothing listed per object) or, where a view
//! chose its own meshes, from the frame's list; each draw naming its group and the group its
//! view's test.

use super::*;
use crate::scene::Scene;

#[test]
fn gpu_culling_names_every_object_per_draw_from_the_scenes_order_and_each_draws_group() {
    let mut scene = Scene::teapots(100);
    scene.reflector.u_edge *= 0.5;
    let frame = FrameState::new(&scene, Stage::Oblique, 0.3, WIDTH as f32 / HEIGHT as f32);
    let cpu = plan_of_frame(&frame, true);
    let gpu = build(
        &frame,
        &meshes(),
        &PlanOptions {
            width: WIDTH,
            height: HEIGHT,
            gpu_cull: true,
            ..PlanOptions::new(0, 0)
        },
    );
    // The same passes and draws, each mesh draw indirect and of every object.
    assert_eq!(shape(&cpu), shape(&gpu));
    assert!(cpu.culling.groups.is_empty());
    let mesh_draws: Vec<&Draw> = gpu
        .passes
        .iter()
        .flat_map(|p| &p.draws)
        .filter(|d| matches!(d.geometry, Geometry::Mesh(_)))
        .collect();
    assert_eq!(mesh_draws.len(), gpu.culling.groups.len());
    assert_eq!(mesh_draws.len(), gpu.culling.outputs.len());
    for (k, draw) in mesh_draws.iter().enumerate() {
        // Without levels picked on the GPU, one output per group.
        let output = &gpu.culling.outputs[draw.culled.expect("indirect") as usize];
        let group = &gpu.culling.groups[k];
        assert_eq!(draw.culled, Some(k as u32));
        assert_eq!(group.outputs, k as u32..k as u32 + 1);
        assert_eq!(output.instances, draw.instances);
        assert_eq!(group.count, 100);
        assert_eq!(draw.instances.len(), 100);
        assert!((group.test as usize) < gpu.culling.tests.len());
        assert_eq!(
            group.candidates,
            Candidates::Scene(0),
            "one mesh: the whole order"
        );
    }
    // The real world's test is the frustum alone; the reflection's adds the portal and the
    // mirror plane.
    let planes: Vec<(usize, bool)> = gpu
        .culling
        .tests
        .iter()
        .map(|t| (t.planes.len(), t.clip.is_some()))
        .collect();
    assert_eq!(planes, [(10, true), (6, false)]);
    assert!(cpu.instance_objects.len() < gpu.object_slots as usize);
    assert_eq!(cpu.object_slots as usize, cpu.instance_objects.len());
    assert!(
        gpu.instance_objects.is_empty(),
        "the GPU's plan listed objects"
    );
}

/// With `--lod auto` left to the GPU, each view's group of the scene's order has one output per
/// level, all sharing the group's slots; the view's draws go in the order of their meshes; the
/// test carries the view's rule (the reflection's budget over its weight); nothing is listed.
#[test]
fn levels_left_to_the_gpu_make_one_output_per_level_sharing_the_groups_slots() {
    let scene = Scene::teapots(100);
    let assets = crate::assets::SceneAssets {
        meshes: vec![teapot::tessellate(10)],
        textures: vec![image::RgbaImage::new(1, 1)],
    };
    let (extended, lod) = crate::lod::Lod::new(&scene, &assets, 0.5);
    let mut frame = FrameState::new(&scene, Stage::Oblique, 0.3, WIDTH as f32 / HEIGHT as f32);
    lod.attach(&mut frame, HEIGHT, true);
    let meshes: Vec<MeshInfo> = extended.meshes.iter().map(MeshInfo::of).collect();
    let options = PlanOptions {
        width: WIDTH,
        height: HEIGHT,
        gpu_cull: true,
        ..PlanOptions::new(0, 0)
    };
    let plan = build(&frame, &meshes, &options);
    let culling = &plan.culling;
    let levels = crate::lod::levels().len() as u32;
    assert_eq!(culling.groups.len(), 2, "one group a view");
    assert_eq!(culling.outputs.len() as u32, 2 * levels);
    assert!(plan.instance_objects.is_empty());
    assert_eq!(plan.object_slots, 2 * 100, "one slot a candidate a view");
    for group in &culling.groups {
        assert_eq!(group.candidates, Candidates::Scene(0));
        assert_eq!(group.outputs.len() as u32, levels);
        assert_eq!(group.counted_triangles, 0);
        let outputs = &culling.outputs[group.outputs.start as usize..group.outputs.end as usize];
        assert!(outputs.windows(2).all(|w| w[0].instances == w[1].instances));
        assert!(
            outputs.windows(2).all(|w| w[0].error > w[1].error),
            "coarsest first"
        );
    }
    let rules: Vec<f64> = culling
        .tests
        .iter()
        .map(|t| t.lod.expect("a rule").budget)
        .collect();
    // The reflection (drawn first) is seen through the ground at 1 − alpha = 0.5.
    assert_eq!(rules, [1.0, 0.5]);
    for pass in &plan.passes {
        let drawn: Vec<u32> = pass
            .draws
            .iter()
            .filter_map(|d| match d.geometry {
                Geometry::Mesh(m) => Some(m),
                _ => None,
            })
            .collect();
        assert!(
            drawn.windows(2).all(|w| w[0] < w[1]),
            "draws by mesh: {drawn:?}"
        );
    }
}
