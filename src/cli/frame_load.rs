//! The frame flags turned into the frame they ask for: the scene (the seed's, a file's or the
//! teapot grid) changed by the flags, checked, with its assets loaded.

use anyhow::{bail, Result};
use glam::Vec3;

use super::args::{FrameArgs, LodArg, MethodArg, TextureFilterArg};
use planar_reflector::assets::SceneAssets;
use planar_reflector::frame_spec::{FrameChoices, FrameSpec};
use planar_reflector::lod::Lod;
use planar_reflector::plan::ReflectionMethod;
use planar_reflector::render_options::RenderOptions;
use planar_reflector::scene::{MeshSource, Scene, Stage};

impl FrameArgs {
    /// The frame these flags ask for, checked: the one spec every command draws or measures
    /// (`FrameSpec::frame`).
    pub(crate) fn load(&self) -> Result<FrameSpec> {
        let mut scene = self.base_scene()?;
        self.place_mesh(&mut scene)?;
        self.set_surfaces(&mut scene);
        self.set_camera(&mut scene);
        self.place_first_object(&mut scene)?;
        self.place_mirror(&mut scene);
        if let Some(offset) = self.offset {
            scene.translate(offset);
        }
        self.check_view(&scene)?;
        let choices = FrameChoices {
            stage: Stage::from_number(self.stage).expect("clap checks the range"),
            clip: self.clip.choice(),
            depth: self.depth,
        };
        let render = self.render_options();
        FrameSpec::check_choices(&scene, choices, &render)?;
        let (assets, lod) = self.assets(&scene)?;
        let spec = FrameSpec {
            scene,
            choices,
            render,
            assets,
            lod,
        };
        Ok(spec)
    }

    /// The scene the other flags change: `--scene`'s file, `--teapots`' grid, or the seed's.
    fn base_scene(&self) -> Result<Scene> {
        Ok(match (&self.scene, self.teapots) {
            (Some(path), _) => planar_reflector::scene_file::load(path)?,
            (None, Some(n)) => Scene::teapots(n as usize),
            (None, None) => Scene::default(),
        })
    }

    /// Puts `--mesh` in the scene where the teapot was, or on the first object.
    fn place_mesh(&self, scene: &mut Scene) -> Result<()> {
        if let Some(path) = &self.mesh {
            let source = MeshSource::File {
                path: path.clone(),
                fit: self.fit,
            };
            // The teapot's objects draw the mesh instead; a scene without the teapot gets it as
            // the first object's mesh.
            match scene.meshes.iter().position(|m| *m == MeshSource::Teapot) {
                Some(i) => scene.meshes[i] = source,
                None if !scene.objects.is_empty() => {
                    scene.meshes.push(source);
                    scene.objects[0].mesh = scene.meshes.len() - 1;
                }
                None => bail!("--mesh: the scene has no object to draw it"),
            }
        }
        Ok(())
    }

    /// The ground's texture and the mirror's blending and roughness, where the flags give them.
    fn set_surfaces(&self, scene: &mut Scene) {
        if let Some(path) = &self.texture {
            scene.ground_texture = Some(path.clone());
        }
        if self.fresnel {
            scene.reflector.fresnel = true;
        }
        if let Some(alpha) = self.alpha {
            scene.reflector.alpha = alpha;
        }
        if let Some(roughness) = self.roughness {
            scene.reflector.roughness = roughness;
        }
    }

    /// The camera's eye, target, field of view and planes, where the flags give them.
    fn set_camera(&self, scene: &mut Scene) {
        if let Some(eye) = self.eye {
            scene.camera.eye = eye;
        }
        if let Some(look_at) = self.look_at {
            scene.camera.look_at = look_at;
        }
        if let Some(fov) = self.fov {
            scene.camera.fov_y_degrees = fov;
        }
        if let Some(near) = self.near {
            scene.camera.near = near;
        }
        if let Some(far) = self.far {
            scene.camera.far = far;
        }
    }

    /// `--teapot` and `--teapot-scale`: the first object's position and scale.
    fn place_first_object(&self, scene: &mut Scene) -> Result<()> {
        if self.teapot.is_some() || self.teapot_scale.is_some() {
            let Some(first) = scene.objects.first_mut() else {
                bail!("--teapot and --teapot-scale move the first object, and the scene has none");
            };
            if let Some(position) = self.teapot {
                first.position = position;
            }
            if let Some(scale) = self.teapot_scale {
                first.scale = Vec3::splat(scale);
            }
        }
        Ok(())
    }

    /// `--mirror-size` and `--mirror-tilt`: the mirror's edges.
    fn place_mirror(&self, scene: &mut Scene) {
        // The seed's floor resized and tilted about its near edge; a scene's mirror is kept as
        // placed unless these are given.
        if self.mirror_size.is_some() || self.mirror_tilt.is_some() {
            let (width, depth) = self.mirror_size.unwrap_or((
                scene.reflector.u_edge.length(),
                scene.reflector.v_edge.length(),
            ));
            let tilt = self.mirror_tilt.unwrap_or(0.0).to_radians();
            scene.reflector.u_edge = Vec3::new(width, 0.0, 0.0);
            scene.reflector.v_edge = Vec3::new(0.0, depth * tilt.sin(), -depth * tilt.cos());
        }
    }

    /// Refuses a view the camera cannot be built from (no direction, or one along the up
    /// vector) and a time that is not finite.
    fn check_view(&self, scene: &Scene) -> Result<()> {
        let forward = scene.camera.look_at - scene.camera.eye;
        if forward.length() < 1e-6 {
            bail!("--eye and --look-at must differ");
        }
        if forward
            .normalize()
            .cross(scene.camera.up.as_dvec3())
            .length()
            < 1e-6
        {
            bail!(
                "the view direction is parallel to the up vector (0,1,0): move --eye or --look-at"
            );
        }
        if !self.time.is_finite() {
            bail!("--time must be a finite number of seconds");
        }
        Ok(())
    }

    /// How the backends draw the frame: `--texture-filter`, `--method`, `--reflection-scale`
    /// and `--cull`.
    fn render_options(&self) -> RenderOptions {
        RenderOptions {
            texture_filter: self.texture_filter.map(TextureFilterArg::filter),
            method: match self.method {
                MethodArg::Stencil => ReflectionMethod::Stencil,
                MethodArg::Texture => ReflectionMethod::Texture,
            },
            reflection_scale: self.reflection_scale,
            cull: self.cull.cull(),
        }
    }

    /// The scene's meshes and textures, the teapot at `--teapot-level`, and with `--lod auto`
    /// the levels it chooses among.
    fn assets(&self, scene: &Scene) -> Result<(SceneAssets, Option<Lod>)> {
        let mut assets = SceneAssets::load(scene)?;
        if let Some(level) = self.teapot_level {
            assets.tessellate_teapot(scene, level);
        }
        Ok(match self.lod {
            LodArg::Fixed => (assets, None),
            LodArg::Auto => {
                let (assets, lod) = Lod::new(scene, &assets, self.lod_budget);
                (assets, Some(lod))
            }
        })
    }
}
