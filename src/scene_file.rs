//! Scene files: a [`Scene`] written in TOML, read by [`load`] and written by [`to_toml`].
//!
//! Every field is optional and takes the seed's value where absent (`Scene::default()`), so a
//! file says only how its scene differs from the seed's. `assets/seed.toml` is the seed's scene
//! written out in full; `assets/scenes/` holds examples.
//!
//! ```toml
//! clear_color = [0.3921, 0.5843, 0.9294, 1.0]  # RGBA, default cornflower blue
//!
//! [camera]
//! eye = [0.0, 0.0, 1.0]          # [x, y, z]
//! look_at = [0.0, 0.0, -3.0]     # must differ from eye
//! up = [0.0, 1.0, 0.0]           # not parallel to look_at − eye
//! fov_y_degrees = 65.0           # vertical field of view, in (0, 180)
//! near = 0.1                     # > 0
//! far = 50.0                     # > near
//!
//! [light]                        # a point light
//! position = [2.0, 2.0, -2.0]
//! emitted = 2.0                  # Le, the emitted radiance scale
//! ambient = 0.2                  # La, the ambient scale
//!
//! [reflector]                    # the ground quad, which is the mirror
//! origin = [-2.0, -1.0, -1.0]    # the quad is origin + u·u_edge + v·v_edge, u, v in [0, 1]
//! u_edge = [4.0, 0.0, 0.0]       # non-zero; u_edge × v_edge points to the reflecting side
//! v_edge = [0.0, 0.0, -4.0]      # non-zero, not parallel to u_edge
//! alpha = 0.5                    # the texture's weight over the reflection, in [0, 1]
//! texture = "ground.png"         # PNG or JPEG; absent: the project's assets/ground.png
//!
//! [meshes]                       # each mesh declared once by name, loaded once, shared
//! box = "box.obj"                # an OBJ file
//! cube = { path = "box.obj", fit = true }  # fit (default false): scaled and moved so that
//!                                # its bounds sit where the teapot's do
//! # `teapot` is predefined as the built-in Utah teapot unless this table redefines it.
//!
//! [[object]]                     # one per drawn object; none: the mirror alone
//! mesh = "teapot"                # a name of [meshes] or `teapot`; default "teapot"
//! position = [0.0, 0.0, -3.0]    # where the mesh's origin sits; default [0, 0, 0]
//! rotation_degrees = [0.0, 0.0, 0.0]  # about x, then y, then z; default [0, 0, 0]
//! scale = 0.25                   # a number or [x, y, z], no zero component; default 0.25
//! material = { base_color = [0.9, 0.9, 0.9], kd = 1.0, ks = 0.5, shininess = 80.0 }
//!                                # Blinn-Phong; colour and kd, ks ≥ 0, shininess ≥ 1;
//!                                # each term defaults to the seed's
//! jump = { base_y = -1.8, amplitude = 1.8, phase = 0.0 }
//!                                # y += base_y + amplitude·|sin(t + phase)|; each term defaults
//!                                # to the seed's; `enabled = false` freezes it at base_y;
//!                                # absent: no jump
//! ```
//!
//! An object's defaults are the seed teapot's ([`Object::seed_teapot`]) except that it sits at
//! the origin and does not jump. Relative mesh and texture paths are resolved against the scene
//! file's folder. [`Scene::meshes`] holds the meshes the objects use, in the order they are first
//! named; a declared mesh no object names is checked but not loaded. At most
//! [`MAX_TEAPOTS`] objects.
//!
//! Errors are one line, `file:line:column: problem`, where the line and column are those of the
//! offending value (or of its table, for a value the file leaves at its default): every number
//! must be finite, and the checks above hold. Unknown keys are refused, so that a misspelt one is
//! not silently ignored.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::{self, Display};
use std::ops::Range;
use std::path::Path;

use glam::{DVec3, Vec3};
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use toml::Spanned;

use crate::scene::{
    Camera, Jump, Material, MeshSource, Object, PointLight, Reflector, Scene, MAX_TEAPOTS,
};
use crate::{Error, Result};

/// The predefined mesh name: the built-in Utah teapot, [`MeshSource::Teapot`].
pub const TEAPOT: &str = "teapot";

/// Reads a scene file; see the module documentation for its fields.
pub fn load(path: &Path) -> Result<Scene> {
    let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse(&text, path)
}

/// Parses the text of a scene file. `path` names the file in errors, and its folder is the one
/// relative mesh and texture paths are resolved against.
pub fn parse(text: &str, path: &Path) -> Result<Scene> {
    let checker = Checker { path, text };
    let file: SceneFile =
        toml::from_str(text).map_err(|err| checker.error(err.span(), err.message()))?;
    checker.scene(file)
}

/// Writes `scene` as a scene file that [`load`] reads back to an equal scene, given that every
/// mesh is used, in the order objects first name it (as in every loaded scene and in
/// `Scene::default()`); otherwise the mesh list comes back in that order, without unused
/// meshes. Paths are written as they are, so relative ones must be relative to the folder the
/// file is written to. Every field is written, defaults included.
pub fn to_toml(scene: &Scene) -> String {
    let mut out = String::new();
    let mut line = |text: String| {
        out.push_str(&text);
        out.push('\n');
    };
    line(format!("clear_color = {}", numbers(&scene.clear_color)));

    let camera = &scene.camera;
    line(String::new());
    line("[camera]".into());
    line(format!("eye = {}", vec3(camera.eye)));
    line(format!("look_at = {}", vec3(camera.look_at)));
    line(format!("up = {}", vec3(camera.up)));
    line(format!("fov_y_degrees = {}", number(camera.fov_y_degrees)));
    line(format!("near = {}", number(camera.near)));
    line(format!("far = {}", number(camera.far)));

    let light = &scene.light;
    line(String::new());
    line("[light]".into());
    line(format!("position = {}", vec3(light.position)));
    line(format!("emitted = {}", number(light.emitted)));
    line(format!("ambient = {}", number(light.ambient)));

    let reflector = &scene.reflector;
    line(String::new());
    line("[reflector]".into());
    line(format!("origin = {}", vec3(reflector.origin)));
    line(format!("u_edge = {}", vec3(reflector.u_edge)));
    line(format!("v_edge = {}", vec3(reflector.v_edge)));
    line(format!("alpha = {}", number(reflector.alpha)));
    if let Some(texture) = &scene.ground_texture {
        line(format!("texture = {}", string(&texture.to_string_lossy())));
    }

    let names = mesh_names(scene);
    let declared: Vec<String> = names
        .iter()
        .filter_map(|(index, name)| match scene.meshes.get(*index) {
            Some(MeshSource::File { path, fit }) => {
                let path = string(&path.to_string_lossy());
                Some(if *fit {
                    format!("{name} = {{ path = {path}, fit = true }}")
                } else {
                    format!("{name} = {path}")
                })
            }
            _ => None,
        })
        .collect();
    if !declared.is_empty() {
        line(String::new());
        line("[meshes]".into());
        declared.into_iter().for_each(&mut line);
    }

    for object in &scene.objects {
        // An index past the mesh list has no name; one the loader refuses says what went wrong.
        let mesh = names
            .iter()
            .find(|(index, _)| *index == object.mesh)
            .map_or_else(
                || format!("undefined_mesh_{}", object.mesh),
                |(_, n)| n.clone(),
            );
        let scale = object.scale;
        let uniform =
            scale.x.to_bits() == scale.y.to_bits() && scale.x.to_bits() == scale.z.to_bits();
        let material = &object.material;
        line(String::new());
        line("[[object]]".into());
        line(format!("mesh = {}", string(&mesh)));
        line(format!("position = {}", vec3(object.position)));
        line(format!(
            "rotation_degrees = {}",
            vec3(object.rotation_degrees)
        ));
        line(format!(
            "scale = {}",
            if uniform {
                number(scale.x)
            } else {
                vec3(scale)
            }
        ));
        line(format!(
            "material = {{ base_color = {}, kd = {}, ks = {}, shininess = {} }}",
            vec3(material.base_color),
            number(material.kd),
            number(material.ks),
            number(material.shininess)
        ));
        if let Some(jump) = &object.jump {
            line(format!(
                "jump = {{ base_y = {}, amplitude = {}, phase = {}{} }}",
                number(jump.base_y),
                number(jump.amplitude),
                number(jump.phase),
                if jump.enabled {
                    ""
                } else {
                    ", enabled = false"
                }
            ));
        }
    }
    out
}

/// The name `to_toml` gives each used mesh, as (index into `Scene::meshes`, name) in the order
/// objects first use them: `teapot` for the built-in one, the file's stem for the others, made
/// a bare TOML key and unique (never `teapot`, which would hide the built-in one).
fn mesh_names(scene: &Scene) -> Vec<(usize, String)> {
    let mut names: Vec<(usize, String)> = Vec::new();
    let mut taken: BTreeSet<String> = BTreeSet::from([TEAPOT.to_owned()]);
    for object in &scene.objects {
        if names.iter().any(|(index, _)| *index == object.mesh) {
            continue;
        }
        let name = match scene.meshes.get(object.mesh) {
            None => continue,
            Some(MeshSource::Teapot) => TEAPOT.to_owned(),
            Some(MeshSource::File { path, .. }) => {
                let stem: String = path
                    .file_stem()
                    .map(|stem| stem.to_string_lossy())
                    .unwrap_or_default()
                    .chars()
                    .map(|c| {
                        if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                            c
                        } else {
                            '_'
                        }
                    })
                    .collect();
                let stem = if stem.is_empty() {
                    "mesh".to_owned()
                } else {
                    stem
                };
                let mut name = stem.clone();
                let mut n = 2;
                while taken.contains(&name) {
                    name = format!("{stem}_{n}");
                    n += 1;
                }
                taken.insert(name.clone());
                name
            }
        };
        names.push((object.mesh, name));
    }
    names
}

/// An f32 as TOML, read back to the same f32. TOML floats are parsed as f64 and then rounded to
/// f32; the shortest digits that round-trip an f32 are near an f32 rounding boundary, where that
/// double rounding could, in principle, land on the neighbour: then the f64's digits (exact) are written.
fn number(x: f32) -> String {
    if x.is_nan() {
        return "nan".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "inf" } else { "-inf" }.into();
    }
    // Debug, unlike Display, always writes a `.` or an exponent, so TOML reads a float.
    let short = format!("{x:?}");
    if short.parse::<f64>().map(|wide| wide as f32) == Ok(x) {
        short
    } else {
        format!("{:?}", x as f64)
    }
}

fn numbers(values: &[f32]) -> String {
    let items: Vec<String> = values.iter().map(|&x| number(x)).collect();
    format!("[{}]", items.join(", "))
}

fn vec3(v: Vec3) -> String {
    numbers(&v.to_array())
}

/// A TOML basic string.
fn string(text: &str) -> String {
    let mut out = String::with_capacity(text.len() + 2);
    out.push('"');
    for c in text.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if c.is_control() => out.push_str(&format!("\\u{:04X}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

// The file's shape. Every value is `Spanned` so that a check after parsing can point at it.

type Field<T> = Option<Spanned<T>>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a scene table")]
struct SceneFile {
    clear_color: Field<[f32; 4]>,
    camera: Field<CameraFile>,
    light: Field<LightFile>,
    reflector: Field<ReflectorFile>,
    meshes: Field<BTreeMap<String, Spanned<MeshFile>>>,
    object: Option<Vec<Spanned<ObjectFile>>>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a camera table")]
struct CameraFile {
    eye: Field<[f32; 3]>,
    look_at: Field<[f32; 3]>,
    up: Field<[f32; 3]>,
    fov_y_degrees: Field<f32>,
    near: Field<f32>,
    far: Field<f32>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a light table")]
struct LightFile {
    position: Field<[f32; 3]>,
    emitted: Field<f32>,
    ambient: Field<f32>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a reflector table")]
struct ReflectorFile {
    origin: Field<[f32; 3]>,
    u_edge: Field<[f32; 3]>,
    v_edge: Field<[f32; 3]>,
    alpha: Field<f32>,
    texture: Field<String>,
}

/// `name = "path.obj"` or `name = { path = "path.obj", fit = true }`.
struct MeshFile {
    path: String,
    fit: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a mesh table")]
struct MeshTable {
    path: String,
    #[serde(default)]
    fit: bool,
}

impl<'de> Deserialize<'de> for MeshFile {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct MeshVisitor;
        impl<'de> Visitor<'de> for MeshVisitor {
            type Value = MeshFile;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a path to an OBJ file or a table `{ path = \"…\", fit = true }`")
            }
            fn visit_str<E: de::Error>(self, path: &str) -> Result<MeshFile, E> {
                Ok(MeshFile {
                    path: path.to_owned(),
                    fit: false,
                })
            }
            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<MeshFile, A::Error> {
                let table = MeshTable::deserialize(de::value::MapAccessDeserializer::new(map))?;
                Ok(MeshFile {
                    path: table.path,
                    fit: table.fit,
                })
            }
        }
        deserializer.deserialize_any(MeshVisitor)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "an object table")]
struct ObjectFile {
    mesh: Field<String>,
    position: Field<[f32; 3]>,
    rotation_degrees: Field<[f32; 3]>,
    scale: Field<Scale>,
    material: Field<MaterialFile>,
    jump: Field<JumpFile>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a material table")]
struct MaterialFile {
    base_color: Field<[f32; 3]>,
    kd: Field<f32>,
    ks: Field<f32>,
    shininess: Field<f32>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a jump table")]
struct JumpFile {
    base_y: Field<f32>,
    amplitude: Field<f32>,
    phase: Field<f32>,
    enabled: Field<bool>,
}

/// `scale = 0.5` (uniform) or `scale = [x, y, z]`.
struct Scale([f32; 3]);

impl<'de> Deserialize<'de> for Scale {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct ScaleVisitor;
        impl<'de> Visitor<'de> for ScaleVisitor {
            type Value = Scale;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of 3 numbers")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Scale, E> {
                Ok(Scale([v as f32; 3]))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Scale, E> {
                Ok(Scale([v as f32; 3]))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Scale, E> {
                Ok(Scale([v as f32; 3]))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Scale, A::Error> {
                let mut axes = [0.0; 3];
                for (i, axis) in axes.iter_mut().enumerate() {
                    *axis = seq
                        .next_element()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                let mut extra = 0;
                while seq.next_element::<de::IgnoredAny>()?.is_some() {
                    extra += 1;
                }
                if extra > 0 {
                    return Err(de::Error::invalid_length(3 + extra, &self));
                }
                Ok(Scale(axes))
            }
        }
        deserializer.deserialize_any(ScaleVisitor)
    }
}

// From the file's shape to a checked scene.

/// Makes errors that name the file and, from a span, the line and column.
struct Checker<'a> {
    path: &'a Path,
    text: &'a str,
}

/// A value read from the file, or its default, with where to point an error about it: at the
/// value, or at its table when the file leaves it out (`given` false).
struct At<T> {
    value: T,
    span: Option<Range<usize>>,
    given: bool,
}

impl<T> At<T> {
    fn place(&self) -> (Option<Range<usize>>, bool) {
        (self.span.clone(), self.given)
    }
}

/// Where to point an error about a relation between values: at the first of them the file
/// gives, else at the first's table.
fn first_given(places: &[(Option<Range<usize>>, bool)]) -> Option<Range<usize>> {
    places
        .iter()
        .find(|(_, given)| *given)
        .or(places.first())
        .and_then(|(span, _)| span.clone())
}

/// A table of the file: the prefix its field names take in messages and its span.
struct Table<'a> {
    checker: &'a Checker<'a>,
    prefix: String,
    span: Option<Range<usize>>,
}

impl Checker<'_> {
    fn error(&self, span: Option<Range<usize>>, message: impl Display) -> Error {
        // The crate's errors are one line; a toml message could, in principle, hold several.
        let message = message.to_string().replace('\n', "; ");
        match span {
            Some(span) => {
                let (line, column) = line_column(self.text, span.start);
                Error::SceneFile {
                    path: self.path.to_path_buf(),
                    line,
                    column,
                    message,
                }
            }
            None => Error::asset(self.path, message),
        }
    }

    fn table<T>(&self, prefix: impl Into<String>, table: Option<&Spanned<T>>) -> Table<'_> {
        Table {
            checker: self,
            prefix: prefix.into(),
            span: table.map(Spanned::span),
        }
    }

    /// The folder relative paths are resolved against.
    fn folder(&self) -> &Path {
        self.path.parent().unwrap_or(Path::new(""))
    }

    fn scene(&self, file: SceneFile) -> Result<Scene> {
        let seed = Scene::default();
        let top = self.table("", None::<&Spanned<()>>);
        let clear_color = top
            .numbers(&file.clear_color, "clear_color", seed.clear_color)?
            .value;
        let camera = self.camera(file.camera.as_ref(), &seed.camera)?;
        let light = self.light(file.light.as_ref(), &seed.light)?;
        let (reflector, ground_texture) =
            self.reflector(file.reflector.as_ref(), &seed.reflector)?;
        let declared = self.meshes(file.meshes.as_ref())?;

        let objects = file.object.unwrap_or_default();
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
                    let source = match declared.get(name) {
                        Some(source) => source.clone(),
                        None if name == TEAPOT => MeshSource::Teapot,
                        None => {
                            let mut names: Vec<&str> =
                                declared.keys().map(String::as_str).collect();
                            if !declared.contains_key(TEAPOT) {
                                names.push(TEAPOT);
                            }
                            names.sort_unstable();
                            let list: Vec<String> =
                                names.iter().map(|name| format!("`{name}`")).collect();
                            return Err(self.error(
                                fields.mesh.as_ref().map(Spanned::span),
                                format!(
                                    "object {}: mesh `{name}` is not defined; defined meshes: {}",
                                    i + 1,
                                    list.join(", ")
                                ),
                            ));
                        }
                    };
                    meshes.push(source);
                    mesh_index.insert(name, meshes.len() - 1);
                    meshes.len() - 1
                }
            };
            scene_objects.push(self.object(&table, fields, mesh)?);
        }
        Ok(Scene {
            camera,
            light,
            reflector,
            ground_texture,
            meshes,
            objects: scene_objects,
            clear_color,
        })
    }

    fn camera(&self, file: Option<&Spanned<CameraFile>>, seed: &Camera) -> Result<Camera> {
        let table = self.table("camera.", file);
        let default = CameraFile::default();
        let fields = file.map_or(&default, Spanned::get_ref);
        let eye = table.vec3(&fields.eye, "eye", seed.eye)?;
        let look_at = table.vec3(&fields.look_at, "look_at", seed.look_at)?;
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
        let view = look_at.value.as_dvec3() - eye.value.as_dvec3();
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
                .vec3(&fields.position, "position", seed.position)?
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
    ) -> Result<(Reflector, Option<std::path::PathBuf>)> {
        let table = self.table("reflector.", file);
        let default = ReflectorFile::default();
        let fields = file.map_or(&default, Spanned::get_ref);
        let origin = table.vec3(&fields.origin, "origin", seed.origin)?;
        let u_edge = table.vec3(&fields.u_edge, "u_edge", seed.u_edge)?;
        let v_edge = table.vec3(&fields.v_edge, "v_edge", seed.v_edge)?;
        let alpha = table.number(&fields.alpha, "alpha", seed.alpha)?;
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
        if !(0.0..=1.0).contains(&alpha.value) {
            return Err(table.error(
                &alpha,
                format!(
                    "{}alpha must be in [0, 1], got {}",
                    table.prefix, alpha.value
                ),
            ));
        }
        let texture = match &fields.texture {
            None => None,
            Some(texture) => {
                let path = self.folder().join(texture.get_ref());
                if !path.is_file() {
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
            origin: origin.value,
            u_edge: u_edge.value,
            v_edge: v_edge.value,
            alpha: alpha.value,
        };
        Ok((reflector, texture))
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
            if !path.is_file() {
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
        let position = table.vec3(&fields.position, "position", Vec3::ZERO)?;
        let rotation = table.vec3(&fields.rotation_degrees, "rotation_degrees", Vec3::ZERO)?;
        let scale = match &fields.scale {
            None => At {
                value: seed.scale.to_array(),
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

        let material_table = Table {
            checker: self,
            prefix: format!("{}material.", table.prefix),
            span: fields
                .material
                .as_ref()
                .map(Spanned::span)
                .or_else(|| table.span.clone()),
        };
        let default = MaterialFile::default();
        let material = fields.material.as_ref().map_or(&default, Spanned::get_ref);
        let base_color =
            material_table.vec3(&material.base_color, "base_color", seed.material.base_color)?;
        let kd = material_table.number(&material.kd, "kd", seed.material.kd)?;
        let ks = material_table.number(&material.ks, "ks", seed.material.ks)?;
        let shininess =
            material_table.number(&material.shininess, "shininess", seed.material.shininess)?;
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

        let jump = match &fields.jump {
            None => None,
            Some(jump) => {
                let jump_table = self.table(format!("{}jump.", table.prefix), Some(jump));
                let fields = jump.get_ref();
                let seed = Jump::SEED;
                Some(Jump {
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
        };

        Ok(Object {
            mesh,
            position: position.value,
            rotation_degrees: rotation.value,
            scale: Vec3::from_array(scale.value),
            material: Material {
                base_color: base_color.value,
                kd: kd.value,
                ks: ks.value,
                shininess: shininess.value,
            },
            jump,
        })
    }
}

impl Table<'_> {
    fn error<T>(&self, at: &At<T>, message: impl Display) -> Error {
        self.checker.error(at.span.clone(), message)
    }

    /// A field's values, or `default` where the file leaves it out; refused unless finite.
    fn numbers<const N: usize>(
        &self,
        field: &Field<[f32; N]>,
        name: &str,
        default: [f32; N],
    ) -> Result<At<[f32; N]>> {
        match field {
            None => Ok(At {
                value: default,
                span: self.span.clone(),
                given: false,
            }),
            Some(field) => self.check_finite(name, *field.get_ref(), Some(field.span())),
        }
    }

    fn check_finite<const N: usize>(
        &self,
        name: &str,
        value: [f32; N],
        span: Option<Range<usize>>,
    ) -> Result<At<[f32; N]>> {
        // TOML has `inf` and `nan`, and an f64 past f32's range reads as an infinite f32.
        if value.iter().all(|x| x.is_finite()) {
            Ok(At {
                value,
                span,
                given: true,
            })
        } else {
            let shown = if N == 1 {
                format!("{}", value[0])
            } else {
                format!("{value:?}")
            };
            Err(self.checker.error(
                span,
                format!(
                    "{}{name} must be finite (and within f32's range), got {shown}",
                    self.prefix
                ),
            ))
        }
    }

    fn vec3(&self, field: &Field<[f32; 3]>, name: &str, default: Vec3) -> Result<At<Vec3>> {
        let at = self.numbers(field, name, default.to_array())?;
        Ok(At {
            value: Vec3::from_array(at.value),
            span: at.span,
            given: at.given,
        })
    }

    fn number(&self, field: &Field<f32>, name: &str, default: f32) -> Result<At<f32>> {
        let at = match field {
            None => At {
                value: [default],
                span: self.span.clone(),
                given: false,
            },
            Some(field) => self.check_finite(name, [*field.get_ref()], Some(field.span()))?,
        };
        Ok(At {
            value: at.value[0],
            span: at.span,
            given: at.given,
        })
    }
}

/// Whether two non-zero vectors are parallel, to a relative tolerance: `|a × b| ≤ 10⁻⁶·|a|·|b|`
/// (the sine of the angle between them below 10⁻⁶).
fn parallel(a: DVec3, b: DVec3) -> bool {
    a.cross(b).length() <= 1e-6 * a.length() * b.length()
}

/// The 1-based line and column (in characters) of a byte offset.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use std::path::PathBuf;
    use std::sync::atomic::{AtomicUsize, Ordering};

    use super::*;

    /// A fresh folder under the system's temporary one, unique to this process and call.
    fn temp_folder(name: &str) -> PathBuf {
        static CALLS: AtomicUsize = AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!(
            "reflector-scene-file-{}-{name}-{}",
            std::process::id(),
            CALLS.fetch_add(1, Ordering::Relaxed)
        ));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        let path = dir.join(name);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, text).unwrap();
        path
    }

    fn asset(name: &str) -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("assets")
            .join(name)
    }

    /// The error `text` gives as `scenes/x.toml`, checked to be one line.
    fn refusal(text: &str) -> String {
        let message = parse(text, Path::new("scenes/x.toml"))
            .expect_err(text)
            .to_string();
        assert!(!message.contains('\n'), "{message}");
        message
    }

    fn round_trip(scene: &Scene) -> Scene {
        let text = to_toml(scene);
        let path = write(&temp_folder("round-trip"), "scene.toml", &text);
        load(&path).unwrap_or_else(|err| panic!("{err}\n{text}"))
    }

    #[test]
    fn the_seed_round_trips() {
        assert_eq!(round_trip(&Scene::default()), Scene::default());
    }

    #[test]
    fn a_scene_of_several_objects_round_trips() {
        let dir = temp_folder("several");
        let cube = write(&dir, "a cube.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
        let mut scene = Scene::default();
        scene.camera.eye = Vec3::new(0.1, 1.0 / 3.0, 2.5e-7);
        scene.camera.fov_y_degrees = 47.123_456;
        scene.light.emitted = 1.0e-3;
        scene.reflector.alpha = 0.0;
        scene.clear_color = [0.0, 0.1, 0.2, 0.7];
        scene.ground_texture = Some(asset("ground.png"));
        scene.meshes = vec![
            MeshSource::File {
                path: cube.clone(),
                fit: true,
            },
            MeshSource::Teapot,
            // A file named like the built-in mesh: written under another name.
            MeshSource::File {
                path: asset("teapot.obj"),
                fit: false,
            },
        ];
        let mut objects = Vec::new();
        for (i, mesh) in [0, 1, 0, 2].into_iter().enumerate() {
            let mut object = Object::seed_teapot();
            object.mesh = mesh;
            object.position = Vec3::new(i as f32 * 0.7 - 1.0, -0.25, -3.3);
            object.rotation_degrees = Vec3::new(10.0, 20.5 * i as f32, -30.0);
            object.scale = Vec3::new(0.1, 0.2 + i as f32, 0.3);
            object.material.base_color = Vec3::new(0.8, 0.1 * i as f32, 0.3);
            object.jump = None;
            objects.push(object);
        }
        objects[1].scale = Vec3::splat(0.125);
        objects[2].jump = Some(Jump {
            phase: 0.618_034,
            enabled: false,
            ..Jump::SEED
        });
        scene.objects = objects;
        let text = to_toml(&scene);
        assert!(text.contains("teapot_2 = "), "{text}");
        assert_eq!(round_trip(&scene), scene);
    }

    #[test]
    fn numbers_are_written_to_read_back_exactly() {
        #[derive(Deserialize)]
        struct Probe {
            x: f32,
        }
        let mut bits = 0x9e37_79b9_u32;
        let mut values = vec![
            0.1,
            0.3921,
            -0.0,
            f32::MIN_POSITIVE,
            f32::MAX,
            f32::MIN,
            f32::from_bits(1),
            f32::EPSILON,
        ];
        for _ in 0..20_000 {
            // xorshift32: bit patterns across every exponent, subnormals included.
            bits ^= bits << 13;
            bits ^= bits >> 17;
            bits ^= bits << 5;
            values.push(f32::from_bits(bits));
        }
        for x in values.into_iter().filter(|x| x.is_finite()) {
            let text = format!("x = {}", number(x));
            let read: Probe = toml::from_str(&text).unwrap_or_else(|err| panic!("{text}: {err}"));
            assert_eq!(read.x.to_bits(), x.to_bits(), "{text}");
        }
    }

    #[test]
    fn an_unknown_field_is_refused_at_its_line_and_column() {
        let text = "[camera]\nnear = 0.1\n\n[[object]]\nmaterial = { colour = [1.0, 0.0, 0.0] }\n";
        let err = parse(text, Path::new("scenes/x.toml")).unwrap_err();
        assert!(
            matches!(
                err,
                Error::SceneFile {
                    line: 5,
                    column: 14,
                    ..
                }
            ),
            "{err:?}"
        );
        assert!(err.to_string().starts_with(
            "scenes/x.toml:5:14: unknown field `colour`, expected one of `base_color`, `kd`"
        ));
        let top = refusal("[[objects]]\nmesh = \"teapot\"\n");
        assert!(
            top.starts_with("scenes/x.toml:1:3: unknown field `objects`"),
            "{top}"
        );
        // Columns count characters, not bytes.
        let wide = refusal("[meshes]\n\"é\" = { path = \"ü.obj\", fiit = true }\n");
        assert!(
            wide.starts_with("scenes/x.toml:2:25: unknown field `fiit`"),
            "{wide}"
        );
    }

    #[test]
    fn an_undefined_mesh_is_refused_naming_it_and_the_defined_ones() {
        let cube = asset("scenes/cube.obj");
        let text = format!(
            "[meshes]\nbox = {}\n\n[[object]]\nmesh = \"boxx\"\n",
            string(&cube.to_string_lossy())
        );
        let message = refusal(&text);
        assert_eq!(
            message,
            "scenes/x.toml:5:8: object 1: mesh `boxx` is not defined; defined meshes: `box`, \
             `teapot`"
        );
    }

    #[test]
    fn each_check_refuses_naming_its_field() {
        let cases = [
            ("[camera]\nnear = 0.0\n", 2, "camera.near must be > 0"),
            (
                "[camera]\nnear = 60.0\n",
                2,
                "camera.far (50) must be greater than camera.near (60)",
            ),
            (
                "[camera]\nnear = 1.0\nfar = 1.0\n",
                3,
                "camera.far (1) must be",
            ),
            (
                "[camera]\nfov_y_degrees = 180\n",
                2,
                "camera.fov_y_degrees must be in (0, 180)",
            ),
            (
                "[camera]\nfov_y_degrees = 0\n",
                2,
                "camera.fov_y_degrees must be in (0, 180)",
            ),
            (
                "[camera]\neye = [0.0, 0.0, -3.0]\n",
                2,
                "camera.look_at must differ from camera.eye",
            ),
            (
                "[camera]\nup = [0.0, 0.0, 2.0]\n",
                2,
                "camera.up is parallel to the view direction",
            ),
            (
                "[camera]\nup = [0.0, 0.0, 0.0]\n",
                2,
                "camera.up must be non-zero",
            ),
            (
                "[camera]\neye = [0.0, nan, 0.0]\n",
                2,
                "camera.eye must be finite",
            ),
            (
                "[light]\nemitted = inf\n",
                2,
                "light.emitted must be finite",
            ),
            (
                "[light]\nambient = 1e39\n",
                2,
                "light.ambient must be finite",
            ),
            (
                "clear_color = [0.0, 0.0, 0.0, -inf]\n",
                1,
                "clear_color must be finite",
            ),
            (
                "[reflector]\nu_edge = [0.0, 0.0, 0.0]\n",
                2,
                "reflector.u_edge must be non-zero",
            ),
            (
                "[reflector]\nv_edge = [8.0, 0.0, 0.0]\n",
                2,
                "reflector.v_edge is parallel to reflector.u_edge",
            ),
            (
                "[reflector]\nalpha = 1.5\n",
                2,
                "reflector.alpha must be in [0, 1]",
            ),
            (
                "[reflector]\nalpha = -0.1\n",
                2,
                "reflector.alpha must be in [0, 1]",
            ),
            (
                "[reflector]\ntexture = \"missing.png\"\n",
                2,
                "reflector.texture: no such texture file scenes/missing.png",
            ),
            (
                "[[object]]\nscale = 0\n",
                2,
                "object 1: scale must have no zero component",
            ),
            (
                "[[object]]\nscale = [1.0, 0.0, 1.0]\n",
                2,
                "object 1: scale must have no zero component",
            ),
            ("[[object]]\nscale = [1.0, 2.0]\n", 2, "invalid length 2"),
            (
                "[[object]]\nposition = [0.0, 0.0, nan]\n",
                2,
                "object 1: position must be finite",
            ),
            (
                "[[object]]\n[[object]]\nrotation_degrees = [inf, 0.0, 0.0]\n",
                3,
                "object 2: rotation_degrees must be finite",
            ),
            (
                "[[object]]\nmaterial = { kd = -1.0 }\n",
                2,
                "object 1: material.kd must be ≥ 0",
            ),
            (
                "[[object]]\nmaterial = { ks = -0.5 }\n",
                2,
                "object 1: material.ks must be ≥ 0",
            ),
            (
                "[[object]]\nmaterial = { base_color = [1.0, -0.5, 1.0] }\n",
                2,
                "object 1: material.base_color must be ≥ 0",
            ),
            (
                "[[object]]\nmaterial = { shininess = 0.5 }\n",
                2,
                "object 1: material.shininess must be ≥ 1",
            ),
            (
                "[[object]]\njump = { amplitude = nan }\n",
                2,
                "object 1: jump.amplitude must be finite",
            ),
            (
                "[meshes]\nbox = \"missing.obj\"\n",
                2,
                "meshes.box: no such mesh file scenes/missing.obj",
            ),
        ];
        for (text, line, expected) in cases {
            let message = refusal(text);
            let at = format!("scenes/x.toml:{line}:");
            assert!(
                message.starts_with(&at) && message.contains(expected),
                "{text:?} gave {message:?}, not {at} … {expected}"
            );
        }
    }

    #[test]
    fn more_objects_than_the_limit_are_refused() {
        let message = refusal(&"[[object]]\n".repeat(MAX_TEAPOTS + 1));
        let expected = format!(
            "scenes/x.toml:{}:1: {} objects; a scene holds at most {MAX_TEAPOTS}",
            MAX_TEAPOTS + 1,
            MAX_TEAPOTS + 1
        );
        assert_eq!(message, expected);
    }

    #[test]
    fn relative_paths_resolve_against_the_scene_folder() {
        let dir = temp_folder("relative");
        let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
        let cube = write(&dir, "scene/meshes/cube.obj", obj);
        let texture = write(
            &dir,
            "scene/floor.png",
            "only its existence is checked here",
        );
        let absolute = asset("scenes/cube.obj");
        let text = format!(
            "[reflector]\ntexture = \"floor.png\"\n\n[meshes]\nnear = \"meshes/cube.obj\"\n\
             far = {{ path = {}, fit = true }}\n\n[[object]]\nmesh = \"near\"\n\n\
             [[object]]\nmesh = \"far\"\n",
            string(&absolute.to_string_lossy())
        );
        let path = write(&dir, "scene/scene.toml", &text);
        let scene = load(&path).unwrap();
        assert_eq!(scene.ground_texture, Some(texture));
        assert_eq!(
            scene.meshes,
            [
                MeshSource::File {
                    path: cube,
                    fit: false
                },
                MeshSource::File {
                    path: absolute,
                    fit: true
                },
            ]
        );
    }

    #[test]
    fn left_out_fields_take_the_seeds_values() {
        let empty = parse("", Path::new("x.toml")).unwrap();
        let mirror_alone = Scene {
            meshes: Vec::new(),
            objects: Vec::new(),
            ..Scene::default()
        };
        assert_eq!(empty, mirror_alone);

        let scene = parse(
            "[[object]]\n[[object]]\njump = {}\n[[object]]\njump = { enabled = false }\n",
            Path::new("x.toml"),
        )
        .unwrap();
        let at_rest = Object {
            position: Vec3::ZERO,
            jump: None,
            ..Object::seed_teapot()
        };
        let jumping = Object {
            jump: Some(Jump::SEED),
            ..at_rest
        };
        let frozen = Object {
            jump: Some(Jump {
                enabled: false,
                ..Jump::SEED
            }),
            ..at_rest
        };
        assert_eq!(scene.meshes, [MeshSource::Teapot]);
        assert_eq!(scene.objects, [at_rest, jumping, frozen]);

        let uniform = parse("[[object]]\nscale = 2\n", Path::new("x.toml")).unwrap();
        assert_eq!(uniform.objects[0].scale, Vec3::splat(2.0));
    }

    #[test]
    fn objects_share_meshes_in_the_order_they_first_name_them() {
        let cube = string(&asset("scenes/cube.obj").to_string_lossy());
        let text = format!(
            "[meshes]\nbox = {cube}\nunused = {cube}\n\n[[object]]\nmesh = \"box\"\n\
             [[object]]\n[[object]]\nmesh = \"box\"\n[[object]]\nmesh = \"teapot\"\n"
        );
        let scene = parse(&text, Path::new("x.toml")).unwrap();
        assert_eq!(
            scene.meshes,
            [
                MeshSource::File {
                    path: asset("scenes/cube.obj"),
                    fit: false
                },
                MeshSource::Teapot,
            ]
        );
        let meshes: Vec<usize> = scene.objects.iter().map(|o| o.mesh).collect();
        assert_eq!(meshes, [0, 1, 0, 1]);

        // A file may take the built-in mesh's name, and then objects draw its mesh instead.
        let text = format!("[meshes]\nteapot = {cube}\n\n[[object]]\n");
        let scene = parse(&text, Path::new("x.toml")).unwrap();
        assert!(matches!(scene.meshes[..], [MeshSource::File { .. }]));
    }

    #[test]
    fn an_inconsistent_scene_is_written_without_panicking() {
        let mut scene = Scene::default();
        scene.objects[0].mesh = 5;
        let text = to_toml(&scene);
        let message = refusal(&text);
        assert!(
            message.contains("mesh `undefined_mesh_5` is not defined"),
            "{message}"
        );
    }

    #[test]
    fn a_missing_scene_file_is_named() {
        let path = temp_folder("missing").join("nothing.toml");
        let message = load(&path).unwrap_err().to_string();
        assert!(
            message.starts_with(&path.display().to_string()),
            "{message}"
        );
    }
}
