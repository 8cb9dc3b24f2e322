//! The object draws of a view: one per mesh of the objects the view's test keeps, counted, and
//! with the GPU's culling each draw's group and output (one per level where the GPU picks the
//! levels). The scene's order of objects by mesh, which the GPU keeps, gives the candidates
//! without listing an object, so such a plan does no work per object.

use std::ops::Range;
use std::sync::Arc;

use glam::DMat4;

use super::{Builder, Candidates, CullGroup, CullOutput, Draw, Geometry, PipelineId, WorldBlock};
use super::{MeshChoice, ViewTest, MASK};
use crate::culling::PixelRect;
use crate::gpu_data::MAX_CULL_OUTPUTS;
use crate::scene::Stage;
use crate::scene_objects::{mesh_runs, MeshRun};
use crate::view_lod::LodRule;

/// The meshes a view draws its objects with.
pub(crate) enum ViewMeshes {
    /// The frame's: the real objects' own, or their reflections' through the first mirror
    /// (`--lod auto` chose them with the frame, or none did).
    Frame,
    /// The view's own, chosen on the CPU.
    Chosen(MeshChoice),
    /// Each object's level picked by the GPU's culling pass with this rule (`--lod auto` with
    /// `--cull gpu`).
    Gpu(LodRule),
}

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
        let meshes = self.view_meshes(DMat4::IDENTITY, 1.0, true);
        self.object_draws(PipelineId::Object, WorldBlock::REAL, None, meshes, test)
    }

    /// The meshes of a view through `transform` (the real, eye-relative world to the view's)
    /// whose image reaches the screen at `weight`: with `--lod auto`, picked for it on the GPU
    /// where the plan culls there, else on the CPU; the frame's where they were chosen with it
    /// for this view (`frame_view`: the real objects and the first mirror's reflection).
    pub(super) fn view_meshes(
        &self,
        transform: DMat4,
        weight: f64,
        frame_view: bool,
    ) -> ViewMeshes {
        let frame = self.frame;
        let Some(lod) = frame.lod.as_ref() else {
            return ViewMeshes::Frame;
        };
        if !lod.on_gpu && frame_view {
            return ViewMeshes::Frame;
        }
        if lod.on_gpu && self.options.cull && self.options.gpu_cull {
            return ViewMeshes::Gpu(lod.table.rule(frame, weight, lod.height));
        }
        let base = &lod.base_meshes;
        let chosen = lod
            .table
            .meshes_through(frame, base, transform, weight, lod.height);
        ViewMeshes::Chosen(MeshChoice::new(chosen))
    }

    /// The reflected objects, one draw per mesh.
    pub(super) fn reflected_draws(
        &mut self,
        pipeline: PipelineId,
        world: WorldBlock,
        scissor: Option<PixelRect>,
    ) -> Vec<Draw> {
        let test = self.reflected_test();
        let frame = self.frame;
        let weight = frame
            .lod
            .as_ref()
            .map_or(1.0, |l| l.table.reflection_weight(frame));
        let meshes = self.view_meshes(frame.mirrors[0].reflection, weight, true);
        self.object_draws(pipeline, world, scissor, meshes, test)
    }

    /// One draw per mesh of the objects the view's `test` keeps (all of them without culling),
    /// appended to the instance array: the real objects' meshes where `meshes` is the frame's
    /// and the pipeline draws the real world, their reflections' otherwise, or the view's own
    /// choice. With the GPU's culling each draw names its group's output, which the GPU fills
    /// before the frame (`culling_groups`); where the GPU also picks the levels, one per level.
    pub(super) fn object_draws(
        &mut self,
        pipeline: PipelineId,
        world: WorldBlock,
        scissor: Option<PixelRect>,
        meshes: ViewMeshes,
        test: ViewTest,
    ) -> Vec<Draw> {
        let on_gpu = self.options.cull && self.options.gpu_cull;
        let cpu_test = (self.options.cull && !on_gpu).then_some(&test);
        let frame = self.frame;
        let reflection = world != WorldBlock::REAL;
        let chosen;
        let (mesh_of, by_mesh): (&[u32], Arc<[u32]>) = match meshes {
            ViewMeshes::Gpu(rule) => {
                let test = ViewTest {
                    lod: Some(rule),
                    ..test
                };
                return self.leveled_draws((pipeline, world, scissor), test);
            }
            ViewMeshes::Chosen(choice) => {
                chosen = choice;
                (&chosen.mesh_of, chosen.order.clone())
            }
            ViewMeshes::Frame if reflection => {
                let order = self.by_reflected_mesh.as_ref().unwrap_or(&self.by_mesh);
                let meshes = frame.reflected_meshes.as_deref();
                (meshes.unwrap_or(&frame.object_meshes), order.clone())
            }
            ViewMeshes::Frame => (&frame.object_meshes, self.by_mesh.clone()),
        };
        let gpu_test = on_gpu.then(|| self.gpu_test(test.clone()));
        let mut draws = Vec::new();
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
            let (candidates, n) = self.candidates(run, &by_mesh, cpu_test, on_gpu && scene_order);
            let triangles = self.meshes[run.mesh as usize].triangles as u64;
            let counts = self.stats.view_mut(reflection);
            counts.skipped += run.objects.len() as u32 - n;
            counts.instances += n;
            counts.triangles += n as u64 * triangles;
            if n == 0 {
                continue;
            }
            let instances = self.object_slots(n);
            let culled = gpu_test.map(|test| {
                let output = self.gpu_culling.outputs.len() as u32;
                self.gpu_culling.outputs.push(CullOutput {
                    mesh: run.mesh,
                    instances: instances.clone(),
                    error: 0.0,
                });
                self.gpu_culling.groups.push(CullGroup {
                    test,
                    mesh: run.mesh,
                    count: n,
                    candidates,
                    outputs: output..output + 1,
                    reflection,
                    counted_triangles: n as u64 * triangles,
                });
                output
            });
            let mut draw = self.mesh_draw(run.mesh, instances, reflection, culled);
            (draw.pipeline, draw.world, draw.scissor) = (pipeline, world, scissor);
            draws.push(draw);
        }
        draws
    }

    /// A run's candidates and how many: the scene's order the GPU keeps where it reads them
    /// there (`from_scene`), else the run's objects of `by_mesh` that `cpu_test` keeps (all of
    /// them without one), listed.
    fn candidates(
        &mut self,
        run: &MeshRun,
        by_mesh: &[u32],
        cpu_test: Option<&ViewTest>,
        from_scene: bool,
    ) -> (Candidates, u32) {
        if from_scene {
            return (
                Candidates::Scene(run.objects.start),
                run.objects.len() as u32,
            );
        }
        let frame = self.frame;
        let listed = self.instance_objects.len() as u32;
        let info = &self.meshes[run.mesh as usize];
        for &object in &by_mesh[run.objects.start as usize..run.objects.end as usize] {
            let model = || frame.objects()[object as usize].model().as_dmat4();
            if cpu_test.is_none_or(|t| t.keeps(model(), info)) {
                self.instance_objects.push(object);
            }
        }
        let n = self.instance_objects.len() as u32 - listed;
        (Candidates::Listed(self.first_object + listed), n)
    }

    /// The draws of a view whose levels the GPU picks by `test`'s rule: for each of the scene's
    /// runs of objects by mesh, one group whose candidates are the run and whose outputs are
    /// the mesh's levels (or the mesh, where it has none), sharing one slot a candidate (the
    /// GPU counts each level's survivors and places them one after another). The draws go in
    /// the order of their meshes, as the CPU's choice would draw them.
    fn leveled_draws(
        &mut self,
        (pipeline, world, scissor): (PipelineId, WorldBlock, Option<PixelRect>),
        test: ViewTest,
    ) -> Vec<Draw> {
        let frame = self.frame;
        let reflection = world != WorldBlock::REAL;
        let lod = frame
            .lod
            .as_ref()
            .expect("a view picks its levels with `--lod auto`");
        let test = self.gpu_test(test);
        let mut draws = Vec::new();
        for run in frame.resident.runs.iter() {
            let n = run.objects.len() as u32;
            let levels: Vec<(u32, f64)> = match lod.table.levels.get(run.mesh as usize) {
                Some(levels) if !levels.is_empty() => {
                    levels.iter().map(|l| (l.mesh, l.error)).collect()
                }
                _ => vec![(run.mesh, 0.0)],
            };
            assert!(levels.len() <= MAX_CULL_OUTPUTS, "at most 16 levels a mesh");
            let first_output = self.gpu_culling.outputs.len() as u32;
            let instances = self.object_slots(n);
            for (mesh, error) in levels {
                let output = self.gpu_culling.outputs.len() as u32;
                self.gpu_culling.outputs.push(CullOutput {
                    mesh,
                    instances: instances.clone(),
                    error,
                });
                let mut draw = self.mesh_draw(mesh, instances.clone(), reflection, Some(output));
                (draw.pipeline, draw.world, draw.scissor) = (pipeline, world, scissor);
                draws.push(draw);
            }
            let outputs = first_output..self.gpu_culling.outputs.len() as u32;
            // The candidates, their triangles counted once read back (`stats_drawn`).
            self.stats.view_mut(reflection).instances += n;
            self.gpu_culling.groups.push(CullGroup {
                test,
                mesh: run.mesh,
                count: n,
                candidates: Candidates::Scene(run.objects.start),
                outputs,
                reflection,
                counted_triangles: 0,
            });
        }
        draws.sort_by_key(|draw| match draw.geometry {
            Geometry::Mesh(mesh) => mesh,
            _ => unreachable!("object draws draw meshes"),
        });
        draws
    }

    /// Adds `test` to the GPU's culling; its index.
    fn gpu_test(&mut self, test: ViewTest) -> u32 {
        self.gpu_culling.tests.push(test);
        self.gpu_culling.tests.len() as u32 - 1
    }

    /// The next `n` object slots of the instance array.
    fn object_slots(&mut self, n: u32) -> Range<u32> {
        let first = self.first_object + self.slots;
        self.slots += n;
        first..first + n
    }

    /// The draw of `mesh`'s `instances` (to be given its pipeline, world and scissor), counted
    /// as a draw; with the GPU's culling, of the survivors in output `culled`.
    pub(super) fn mesh_draw(
        &mut self,
        mesh: u32,
        instances: Range<u32>,
        reflection: bool,
        culled: Option<u32>,
    ) -> Draw {
        self.stats.view_mut(reflection).draws += 1;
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
