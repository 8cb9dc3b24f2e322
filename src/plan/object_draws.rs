//! The object draws of a view: one per mesh of the objects the view's test keeps, counted, and
//! with the GPU's culling each draw's group. The scene's order of objects by mesh, which the GPU
//! keeps, gives the candidates without listing an object, so such a plan does no work per
//! object.

use std::ops::Range;
use std::sync::Arc;

use super::{Builder, Candidates, CullGroup, Draw, Geometry, PipelineId, WorldBlock, MASK};
use super::{MeshChoice, ViewTest};
use crate::culling::PixelRect;
use crate::scene::Stage;
use crate::scene_objects::{mesh_runs, MeshRun};

impl Builder<'_> {
    /// The test a stage's reflection of the first mirror keeps its objects by.
    pub(super) fn reflected_test(&self) -> ViewTest {
        let stage = self.frame.stage;
        let mirror = &self.frame.mirrors[0];
        let portal = (stage >= Stage::Stencil && self.eye_off_plane).then_some(&self.portal);
        // Stage 4 clips everything below the plane away.
        let clip = (stage >= Stage::Oblique).then_some(mirror.plane);
        ViewTest::through(mirror.reflection, &self.reflected_frustum, portal, clip)
    }

    /// The real objects, one draw per mesh.
    pub(super) fn real_draws(&mut self) -> Vec<Draw> {
        let test = ViewTest::real(&self.frustum);
        self.object_draws(PipelineId::Object, WorldBlock::REAL, None, None, test)
    }

    /// The reflected objects, one draw per mesh.
    pub(super) fn reflected_draws(
        &mut self,
        pipeline: PipelineId,
        world: WorldBlock,
        scissor: Option<PixelRect>,
    ) -> Vec<Draw> {
        let test = self.reflected_test();
        self.object_draws(pipeline, world, scissor, None, test)
    }

    /// One draw per mesh of the objects the view's `test` keeps (all of them without culling),
    /// appended to the instance array: the real objects' meshes where `meshes` is `None` and the
    /// pipeline draws the real world, their reflections' otherwise, or the view's own choice.
    /// With the GPU's culling every object is listed and each draw names the test, which the
    /// GPU evaluates before the frame (`culling_groups`).
    pub(super) fn object_draws(
        &mut self,
        pipeline: PipelineId,
        world: WorldBlock,
        scissor: Option<PixelRect>,
        meshes: Option<MeshChoice>,
        test: ViewTest,
    ) -> Vec<Draw> {
        let on_gpu = self.options.cull && self.options.gpu_cull;
        let cpu_test = (self.options.cull && !on_gpu).then_some(&test);
        let gpu_test = on_gpu.then(|| {
            self.gpu_tests.push(test.clone());
            self.gpu_tests.len() as u32 - 1
        });
        let mut draws = Vec::new();
        let frame = self.frame;
        let reflection = world != WorldBlock::REAL;
        let chosen;
        let (mesh_of, by_mesh): (&[u32], Arc<[u32]>) = match meshes {
            Some(choice) => {
                chosen = choice;
                (&chosen.mesh_of, chosen.order.clone())
            }
            None if reflection => {
                let order = self.by_reflected_mesh.as_ref().unwrap_or(&self.by_mesh);
                let meshes = frame.reflected_meshes.as_deref();
                (meshes.unwrap_or(&frame.object_meshes), order.clone())
            }
            None => (&frame.object_meshes, self.by_mesh.clone()),
        };
        // The scene's own order has its runs of meshes made once; a view's own order, here.
        let scene_order = Arc::ptr_eq(&by_mesh, &frame.resident.by_mesh);
        let own_runs;
        let runs: &[MeshRun] = match scene_order {
            true => &frame.resident.runs,
            false => {
                own_runs = mesh_runs(mesh_of, &by_mesh);
                &own_runs
            }
        };
        for run in runs {
            let candidates = if on_gpu && scene_order {
                // The GPU reads the candidates from the scene's order it keeps.
                Candidates::Scene(run.objects.start)
            } else {
                let listed = self.instance_objects.len() as u32;
                let info = &self.meshes[run.mesh as usize];
                for &object in &by_mesh[run.objects.start as usize..run.objects.end as usize] {
                    let model = || frame.objects()[object as usize].model().as_dmat4();
                    if cpu_test.is_none_or(|t| t.keeps(model(), info)) {
                        self.instance_objects.push(object);
                    }
                }
                Candidates::Listed(self.first_object + listed)
            };
            let n = match candidates {
                Candidates::Scene(_) => run.objects.len() as u32,
                Candidates::Listed(from) => {
                    self.instance_objects.len() as u32 + self.first_object - from
                }
            };
            let counts = if reflection {
                &mut self.stats.reflection
            } else {
                &mut self.stats.main
            };
            counts.skipped += run.objects.len() as u32 - n;
            let first = self.first_object + self.slots;
            self.slots += n;
            if n > 0 {
                let group = gpu_test.map(|test| (test, candidates));
                let mut draw = self.mesh_draw(run.mesh, first..first + n, reflection, group);
                draw.pipeline = pipeline;
                draw.world = world;
                draw.scissor = scissor;
                draws.push(draw);
            }
        }
        draws
    }

    /// The draw of `mesh`'s `instances` (to be given its pipeline, world and scissor), counted;
    /// with the GPU's culling, its group of `test` and `candidates`.
    pub(super) fn mesh_draw(
        &mut self,
        mesh: u32,
        instances: Range<u32>,
        reflection: bool,
        group: Option<(u32, Candidates)>,
    ) -> Draw {
        let counts = if reflection {
            &mut self.stats.reflection
        } else {
            &mut self.stats.main
        };
        let n = instances.end - instances.start;
        counts.draws += 1;
        counts.instances += n;
        counts.triangles += n as u64 * self.meshes[mesh as usize].triangles as u64;
        let culled = group.map(|(test, candidates)| {
            self.gpu_groups.push(CullGroup {
                test,
                mesh,
                instances: instances.clone(),
                candidates,
                reflection,
            });
            self.gpu_groups.len() as u32 - 1
        });
        Draw {
            pipeline: PipelineId::Object,
            world: WorldBlock::REAL,
            geometry: Geometry::Mesh(mesh),
            instances,
            scissor: None,
            stencil_reference: MASK,
            texture: None,
            reflection: None,
            culled,
        }
    }
}
