//! From the file's shape to a checked scene: the checks and their messages.

use std::collections::BTreeMap;

use glam::{DVec3, Vec3};
use toml::Spanned;

use super::location::{first_given, At, Checker, Table};
use super::schema::{
    CameraFile, Field, JumpFile, LightFile, MaterialFile, MeshFile, MirrorFile, ObjectFile,
    ReflectorFile, Scale, SceneFile,
};
use super::TEAPOT;
use crate::scene::{
    Camera, Jump, Material, MeshSource, Mirror, Object, PointLight, ReflectionMethod, Reflector,
    Scene, MAX_MIRRORS, MAX_TEAPOTS,
};

/// The surface fields a `[reflector]` and a `[[mirror]]` share.
struct Surface<'a> {
    alpha: &'a Field<f32>,
    fresnel: &'a Field<bool>,
    roughness: &'a Field<f32>,
    method: &'a Field<String>,
    reflection_scale: &'a Field<f32>,
    texture: &'a Field<String>,
}
use crate::Result;

/// A checked mirror's quad and its texture's path (`None`: the project's texture).
type TexturedMirror = (Reflector, Option<std::path::PathBuf>);

impl Checker<'_> {
    pub(super) fn scene(&self, file: SceneFile) -> Result<Scene> {
        let seed = Scene::default();
        let top = self.table("", None::<&Spanned<()>>);
        let clear_color = top
            .numbers(&file.clear_color, "clear_color", seed.clear_color)?
            .value;
        let camera = self.camera(file.camera.as_ref(), &seed.camera)?;
        let light = self.light(file.light.as_ref(), &seed.light)?;
        let ((reflector, ground_texture), more_mirrors) = self.mirrors(&file, &seed.reflector)?;
        let declared = self.meshes(file.meshes.as_ref())?;
        let objects = file.object.unwrap_or_default();
        let (meshes, objects) = self.objects(&objects, &declared)?;
        Ok(Scene {
            camera,
            light,
            reflector,
            ground_texture,
            more_mirrors,
            meshes,
            objects: objects.into(),
            clear_color,
        })
    }

    /// The scene's mirrors, checked: the first (the ground, with its texture) and the rest,
    /// refusing a file that gives none or more than [`MAX_MIRRORS`].
    fn mirrors(&self, file: &SceneFile, seed: &Reflector) -> Result<(TexturedMirror, Vec<Mirror>)> {
        // The mirrors: `[reflector]` (the seed's floor where it is left out) and then every
        // `[[mirror]]`; a file of `[[mirror]]`s alone has no floor.
        let mut mirrors = Vec::new();
        if file.reflector.is_some() || file.mirror.is_none() {
            mirrors.push(self.reflector(file.reflector.as_ref(), seed)?);
        }
        for (i, mirror) in file.mirror.iter().flatten().enumerate() {
            mirrors.push(self.mirror(i, mirror)?);
        }
        if mirrors.is_empty() {
            return Err(self.error(
                None,
                "`mirror = []` gives no mirror; leave it out for the seed's floor",
            ));
        }
        if mirrors.len() > MAX_MIRRORS {
            return Err(self.error(
                None,
                format!(
                    "{} mirrors; a scene holds at most {MAX_MIRRORS}",
                    mirrors.len()
                ),
            ));
        }
        let mut mirrors = mirrors.into_iter();
        let ground = mirrors.next().expect("refused above when empty");
        let more_mirrors = mirrors
            .map(|(reflector, texture)| Mirror { reflector, texture })
            .collect();
        Ok((ground, more_mirrors))
    }

    /// The `[[object]]`s, checked, and the meshes they use, each once, in the order objects
    /// first name them (each object's `mesh` is an index into that list); at most
    /// [`MAX_TEAPOTS`] objects.
    fn objects(
        &self,
        objects: &[Spanned<ObjectFile>],
        declared: &BTreeMap<String, MeshSource>,
    ) -> Result<(Vec<MeshSource>, Vec<Object>)> {
        if let Some(first_too_many) = objects.get(MAX_TEAPOTS) {
            return Err(self.error(
                Some(first_too_many.span()),
                format!(
                    "{} objects; a scene holds at most {MAX_TEAPOTS}",
                    objects.len()
                ),
            ));
        }
        let mut meshes = Vec::new();
        let mut mesh_index: BTreeMap<&str, usize> = BTreeMap::new();
        let mut scene_objects = Vec::with_capacity(objects.len());
        for (i, object) in objects.iter().enumerate() {
            let table = self.table(format!("object {}: ", i + 1), Some(object));
            let fields = object.get_ref();
            let name = fields.mesh.as_ref().map_or(TEAPOT, |name| name.get_ref());
            let mesh = match mesh_index.get(name) {
                Some(&index) => index,
                None => {
                    meshes.push(self.mesh_source(i, fields, name, declared)?);
                    mesh_index.insert(name, meshes.len() - 1);
                    meshes.len() - 1
                }
            };
            scene_objects.push(self.object(&table, fields, mesh)?);
        }
        Ok((meshes, scene_objects))
    }

    /// The mesh that object `index` names `name`: a `[meshes]` entry, or else the built-in
    /// teapot; any other name is refused with the list of the names that are defined.
    fn mesh_source(
        &self,
        index: usize,
        fields: &ObjectFile,
        name: &str,
        declared: &BTreeMap<String, MeshSource>,
    ) -> Result<MeshSource> {
        match declared.get(name) {
            Some(source) => Ok(source.clone()),
            None if name == TEAPOT => Ok(MeshSource::Teapot),
            None => {
                let mut names: Vec<&str> = declared.keys().map(String::as_str).collect();
                if !declared.contains_key(TEAPOT) {
                    names.push(TEAPOT);
                }
                names.sort_unstable();
                let list: Vec<String> = names.iter().map(|name| format!("`{name}`")).collect();
                Err(self.error(
                    fields.mesh.as_ref().map(Spanned::span),
                    format!(
                        "object {}: mesh `{name}` is not defined; defined meshes: {}",
                        index + 1,
                        list.join(", ")
                    ),
                ))
            }
        }
    }

    fn camera(&self, file: Option<&Spanned<CameraFile>>, seed: &Camera) -> Result<Camera> {
        let table = self.table("camera.", file);
        let default = CameraFile::default();
        let fields = file.map_or(&default, Spanned::get_ref);
        let eye = table.position(&fields.eye, "eye", seed.eye)?;
        let look_at = table.position(&fields.look_at, "look_at", seed.look_at)?;
        let up = table.vec3(&fields.up, "up", seed.up)?;
        let fov = table.number(&fields.fov_y_degrees, "fov_y_degrees", seed.fov_y_degrees)?;
        let near = table.number(&fields.near, "near", seed.near)?;
        let far = table.number(&fields.far, "far", seed.far)?;
        // Every value is finite by now, so plain comparisons are complete.
        if fov.value <= 0.0 || fov.value >= 180.0 {
            return Err(table.error(
                &fov,
                format!(
                    "{}fov_y_degrees must be in (0, 180), got {}",
                    table.prefix, fov.value
                ),
            ));
        }
        if near.value <= 0.0 {
            return Err(table.error(
                &near,
                format!("{}near must be > 0, got {}", table.prefix, near.value),
            ));
        }
        if far.value <= near.value {
            return Err(self.error(
                first_given(&[far.place(), near.place()]),
                format!(
                    "{0}far ({1}) must be greater than {0}near ({2})",
                    table.prefix, far.value, near.value
                ),
            ));
        }
        // In f64, so that a difference of large coordinates cannot overflow.
        let view = look_at.value - eye.value;
        if view == DVec3::ZERO {
            return Err(self.error(
                first_given(&[look_at.place(), eye.place()]),
                format!("{0}look_at must differ from {0}eye", table.prefix),
            ));
        }
        if up.value == Vec3::ZERO {
            return Err(table.error(&up, format!("{}up must be non-zero", table.prefix)));
        }
        if parallel(view, up.value.as_dvec3()) {
            return Err(self.error(
                first_given(&[up.place(), look_at.place(), eye.place()]),
                format!(
                    "{0}up is parallel to the view direction {0}look_at − {0}eye",
                    table.prefix
                ),
            ));
        }
        Ok(Camera {
            eye: eye.value,
            look_at: look_at.value,
            up: up.value,
            fov_y_degrees: fov.value,
            near: near.value,
            far: far.value,
        })
    }

    fn light(&self, file: Option<&Spanned<LightFile>>, seed: &PointLight) -> Result<PointLight> {
        let table = self.table("light.", file);
        let default = LightFile::default();
        let fields = file.map_or(&default, Spanned::get_ref);
        Ok(PointLight {
            position: table
                .position(&fields.position, "position", seed.position)?
                .value,
            emitted: table
                .number(&fields.emitted, "emitted", seed.emitted)?
                .value,
            ambient: table
                .number(&fields.ambient, "ambient", seed.ambient)?
                .value,
        })
    }

    fn reflector(
        &self,
        file: Option<&Spanned<ReflectorFile>>,
        seed: &Reflector,
    ) -> Result<TexturedMirror> {
        let table = self.table("reflector.", file);
        let default = ReflectorFile::default();
        let fields = file.map_or(&default, Spanned::get_ref);
        let placed = self.edges(
            &table,
            (&fields.origin, [&fields.u_edge, &fields.v_edge]),
            seed,
        )?;
        let surface = Surface {
            alpha: &fields.alpha,
            fresnel: &fields.fresnel,
            roughness: &fields.roughness,
            method: &fields.method,
            reflection_scale: &fields.reflection_scale,
            texture: &fields.texture,
        };
        self.surface(&table, placed, surface)
    }

    /// A parallelogram `origin + u·u_edge + v·v_edge`, checked to have an area.
    fn edges(
        &self,
        table: &Table,
        (origin, [u_edge, v_edge]): (&Field<[f64; 3]>, [&Field<[f32; 3]>; 2]),
        seed: &Reflector,
    ) -> Result<Reflector> {
        let origin = table.position(origin, "origin", seed.origin)?;
        let u_edge = table.vec3(u_edge, "u_edge", seed.u_edge)?;
        let v_edge = table.vec3(v_edge, "v_edge", seed.v_edge)?;
        for (edge, name) in [(&u_edge, "u_edge"), (&v_edge, "v_edge")] {
            if edge.value == Vec3::ZERO {
                return Err(table.error(edge, format!("{}{name} must be non-zero", table.prefix)));
            }
        }
        if parallel(u_edge.value.as_dvec3(), v_edge.value.as_dvec3()) {
            return Err(self.error(
                first_given(&[v_edge.place(), u_edge.place()]),
                format!(
                    "{0}v_edge is parallel to {0}u_edge: the quad has no area",
                    table.prefix
                ),
            ));
        }
        Ok(Reflector {
            origin: origin.value,
            u_edge: u_edge.value,
            v_edge: v_edge.value,
            ..*seed
        })
    }

    /// A `[[mirror]]`: a `size` rectangle at `centre`, turned by `rotation_degrees`
    /// (`Reflector::placed`), or a parallelogram given as the reflector's is (`origin`,
    /// `u_edge`, `v_edge`, all three, which is how scenes are written out), with the reflector's
    /// surface fields.
    fn mirror(&self, index: usize, file: &Spanned<MirrorFile>) -> Result<TexturedMirror> {
        let table = self.table(format!("mirror {}: ", index + 1), Some(file));
        let fields = file.get_ref();
        let surface = Surface {
            alpha: &fields.alpha,
            fresnel: &fields.fresnel,
            roughness: &fields.roughness,
            method: &fields.method,
            reflection_scale: &fields.reflection_scale,
            texture: &fields.texture,
        };
        let edges = (&fields.origin, [&fields.u_edge, &fields.v_edge]);
        let given = [
            fields.origin.is_some(),
            fields.u_edge.is_some(),
            fields.v_edge.is_some(),
        ];
        if given.iter().any(|&g| g) {
            let placement = [fields.centre.is_some(), fields.rotation_degrees.is_some()];
            if placement.iter().any(|&p| p) || fields.size.is_some() || given.iter().any(|&g| !g) {
                return Err(self.error(
                    Some(file.span()),
                    format!(
                        "{}give either centre, rotation_degrees and size, or all of origin, u_edge and v_edge",
                        table.prefix
                    ),
                ));
            }
            let placed = self.edges(&table, edges, &Scene::default().reflector)?;
            return self.surface(&table, placed, surface);
        }
        let centre = table.position(&fields.centre, "centre", glam::DVec3::ZERO)?;
        let rotation = table.vec3(&fields.rotation_degrees, "rotation_degrees", Vec3::ZERO)?;
        let size = table.numbers(&fields.size, "size", [2.0, 2.0])?;
        if size.value.iter().any(|&side| side <= 0.0) {
            return Err(table.error(
                &size,
                format!(
                    "{}size must be two lengths > 0, got {:?}",
                    table.prefix, size.value
                ),
            ));
        }
        let placed = Reflector::placed(centre.value, rotation.value, size.value);
        self.surface(&table, placed, surface)
    }

    /// A mirror's alpha, Fresnel weighting, roughness and texture, checked, on `placed`.
    fn surface(&self, table: &Table, placed: Reflector, fields: Surface) -> Result<TexturedMirror> {
        let alpha = table.number(fields.alpha, "alpha", placed.alpha)?;
        let roughness = table.number(fields.roughness, "roughness", placed.roughness)?;
        if !(0.0..=1.0).contains(&alpha.value) {
            return Err(table.error(
                &alpha,
                format!(
                    "{}alpha must be in [0, 1], got {}",
                    table.prefix, alpha.value
                ),
            ));
        }
        if !(0.0..=1.0).contains(&roughness.value) {
            return Err(table.error(
                &roughness,
                format!(
                    "{}roughness must be in [0, 1], got {}",
                    table.prefix, roughness.value
                ),
            ));
        }
        let (method, reflection_scale) = self.method(table, &fields)?;
        let texture = match fields.texture {
            None => None,
            Some(texture) => {
                let path = self.folder().join(texture.get_ref());
                if !self.files.is_file(&path) {
                    return Err(self.error(
                        Some(texture.span()),
                        format!(
                            "{}texture: no such texture file {}",
                            table.prefix,
                            path.display()
                        ),
                    ));
                }
                Some(path)
            }
        };
        let reflector = Reflector {
            alpha: alpha.value,
            fresnel: fields
                .fresnel
                .as_ref()
                .map_or(placed.fresnel, |fresnel| *fresnel.get_ref()),
            roughness: roughness.value,
            method,
            reflection_scale,
            ..placed
        };
        Ok((reflector, texture))
    }

    /// A mirror's `method` and `reflection_scale`, checked; `None` where absent (the frame's).
    fn method(
        &self,
        table: &Table,
        fields: &Surface,
    ) -> Result<(Option<ReflectionMethod>, Option<f32>)> {
        let method = match fields.method {
            None => None,
            Some(method) => Some(match method.get_ref().as_str() {
                "stencil" => ReflectionMethod::Stencil,
                "texture" => ReflectionMethod::Texture,
                other => {
                    return Err(self.error(
                        Some(method.span()),
                        format!(
                            "{}method must be \"stencil\" or \"texture\", got {other:?}",
                            table.prefix
                        ),
                    ))
                }
            }),
        };
        let scale = match fields.reflection_scale {
            None => None,
            Some(scale) => {
                let value = *scale.get_ref();
                if !crate::plan::REFLECTION_SCALES.contains(&value) {
                    let (low, high) = crate::plan::REFLECTION_SCALES.into_inner();
                    return Err(self.error(
                        Some(scale.span()),
                        format!(
                            "{}reflection_scale must be in [{low}, {high}], got {value}",
                            table.prefix
                        ),
                    ));
                }
                Some(value)
            }
        };
        Ok((method, scale))
    }

    /// The `[meshes]` table, each path resolved and checked to exist (used or not: a misspelt
    /// path is worth knowing about either way).
    fn meshes(
        &self,
        file: Option<&Spanned<BTreeMap<String, Spanned<MeshFile>>>>,
    ) -> Result<BTreeMap<String, MeshSource>> {
        let mut meshes = BTreeMap::new();
        for (name, mesh) in file.into_iter().flat_map(|table| table.get_ref()) {
            let path = self.folder().join(&mesh.get_ref().path);
            if !self.files.is_file(&path) {
                return Err(self.error(
                    Some(mesh.span()),
                    format!("meshes.{name}: no such mesh file {}", path.display()),
                ));
            }
            let fit = mesh.get_ref().fit;
            meshes.insert(name.clone(), MeshSource::File { path, fit });
        }
        Ok(meshes)
    }

    fn object(&self, table: &Table, fields: &ObjectFile, mesh: usize) -> Result<Object> {
        let seed = Object::seed_teapot();
        let position = table.position(&fields.position, "position", glam::DVec3::ZERO)?;
        let rotation = table.vec3(&fields.rotation_degrees, "rotation_degrees", Vec3::ZERO)?;
        let scale = object_scale(table, &fields.scale, seed.scale)?;
        let material = self.material(table, fields.material.as_ref(), &seed.material)?;
        let jump = match &fields.jump {
            None => None,
            Some(jump) => Some(self.jump(table, jump)?),
        };
        Ok(Object {
            mesh,
            position: position.value,
            rotation_degrees: rotation.value,
            scale,
            material,
            jump,
        })
    }

    /// An object's `material` table, checked: a colour and `kd`, `ks` ≥ 0 and a shininess ≥ 1,
    /// each term the seed's where absent; errors name `<object>material.<term>`.
    fn material(
        &self,
        table: &Table,
        file: Option<&Spanned<MaterialFile>>,
        seed: &Material,
    ) -> Result<Material> {
        let material_table = Table {
            checker: self,
            prefix: format!("{}material.", table.prefix),
            span: file.map(Spanned::span).or_else(|| table.span.clone()),
        };
        let default = MaterialFile::default();
        let material = file.map_or(&default, Spanned::get_ref);
        let base_color =
            material_table.vec3(&material.base_color, "base_color", seed.base_color)?;
        let kd = material_table.number(&material.kd, "kd", seed.kd)?;
        let ks = material_table.number(&material.ks, "ks", seed.ks)?;
        let shininess = material_table.number(&material.shininess, "shininess", seed.shininess)?;
        if base_color.value.min_element() < 0.0 {
            return Err(material_table.error(
                &base_color,
                format!(
                    "{}base_color must be ≥ 0, got {:?}",
                    material_table.prefix,
                    base_color.value.to_array()
                ),
            ));
        }
        for (term, name) in [(&kd, "kd"), (&ks, "ks")] {
            if term.value < 0.0 {
                return Err(material_table.error(
                    term,
                    format!(
                        "{}{name} must be ≥ 0, got {}",
                        material_table.prefix, term.value
                    ),
                ));
            }
        }
        if shininess.value < 1.0 {
            return Err(material_table.error(
                &shininess,
                format!(
                    "{}shininess must be ≥ 1, got {}",
                    material_table.prefix, shininess.value
                ),
            ));
        }
        Ok(Material {
            base_color: base_color.value,
            kd: kd.value,
            ks: ks.value,
            shininess: shininess.value,
        })
    }

    /// An object's `jump` table: each term the seed jump's ([`Jump::SEED`]) where absent.
    fn jump(&self, table: &Table, jump: &Spanned<JumpFile>) -> Result<Jump> {
        let jump_table = self.table(format!("{}jump.", table.prefix), Some(jump));
        let fields = jump.get_ref();
        let seed = Jump::SEED;
        Ok(Jump {
            base_y: jump_table
                .number(&fields.base_y, "base_y", seed.base_y)?
                .value,
            amplitude: jump_table
                .number(&fields.amplitude, "amplitude", seed.amplitude)?
                .value,
            phase: jump_table.number(&fields.phase, "phase", seed.phase)?.value,
            enabled: fields
                .enabled
                .as_ref()
                .map_or(seed.enabled, |enabled| *enabled.get_ref()),
        })
    }
}

/// An object's `scale` (one number or three; the seed teapot's where absent), refused where a
/// component is zero, which would flatten the mesh.
fn object_scale(table: &Table, field: &Field<Scale>, seed: Vec3) -> Result<Vec3> {
    let scale = match field {
        None => At {
            value: seed.to_array(),
            span: table.span.clone(),
            given: false,
        },
        Some(scale) => table.check_finite("scale", scale.get_ref().0, Some(scale.span()))?,
    };
    if scale.value.contains(&0.0) {
        return Err(table.error(
            &scale,
            format!(
                "{}scale must have no zero component, got {:?}",
                table.prefix, scale.value
            ),
        ));
    }
    Ok(Vec3::from_array(scale.value))
}

/// Whether two non-zero vectors are parallel, to a relative tolerance: `|a × b| ≤ 10⁻⁶·|a|·|b|`
/// (the sine of the angle between them below 10⁻⁶).
fn parallel(a: DVec3, b: DVec3) -> bool {
    a.cross(b).length() <= 1e-6 * a.length() * b.length()
}
