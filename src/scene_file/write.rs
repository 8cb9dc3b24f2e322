//! [`to_toml`]: a scene written out as a scene file, every field included.

use std::collections::BTreeSet;
use std::path::PathBuf;

use glam::Vec3;

use super::TEAPOT;
use crate::scene::{Camera, MeshSource, Object, PointLight, ReflectionMethod, Reflector, Scene};

/// Writes `scene` as a scene file that [`load`] reads back to an equal scene, given that every
/// mesh is used, in the order objects first name it (as in every loaded scene and in
/// `Scene::default()`); otherwise the mesh list comes back in that order, without unused
/// meshes. Paths are written as they are, so relative ones must be relative to the folder the
/// file is written to. Every field is written, defaults included.
///
/// [`load`]: super::load
pub fn to_toml(scene: &Scene) -> String {
    let mut out = String::new();
    line(
        &mut out,
        format!("clear_color = {}", numbers(&scene.clear_color)),
    );
    write_camera(&mut out, &scene.camera);
    write_light(&mut out, &scene.light);
    for (i, (reflector, texture)) in scene.mirrors().enumerate() {
        let header = if i == 0 { "[reflector]" } else { "[[mirror]]" };
        write_mirror(&mut out, header, reflector, texture);
    }
    let names = mesh_names(scene);
    write_meshes(&mut out, scene, &names);
    for object in &scene.objects {
        write_object(&mut out, object, &names);
    }
    out
}

/// Appends one line of the file, with its newline.
fn line(out: &mut String, text: impl AsRef<str>) {
    out.push_str(text.as_ref());
    out.push('\n');
}

/// Appends a blank line and a table's header: each table of the file is set apart this way.
fn table_header(out: &mut String, header: &str) {
    line(out, "");
    line(out, header);
}

/// Appends the `[camera]` table.
fn write_camera(out: &mut String, camera: &Camera) {
    table_header(out, "[camera]");
    line(out, format!("eye = {}", position(camera.eye)));
    line(out, format!("look_at = {}", position(camera.look_at)));
    line(out, format!("up = {}", vec3(camera.up)));
    line(
        out,
        format!("fov_y_degrees = {}", number(camera.fov_y_degrees)),
    );
    line(out, format!("near = {}", number(camera.near)));
    line(out, format!("far = {}", number(camera.far)));
}

/// Appends the `[light]` table.
fn write_light(out: &mut String, light: &PointLight) {
    table_header(out, "[light]");
    line(out, format!("position = {}", position(light.position)));
    line(out, format!("emitted = {}", number(light.emitted)));
    line(out, format!("ambient = {}", number(light.ambient)));
}

/// Appends one mirror under `header` (`[reflector]` for the first, `[[mirror]]` for the rest);
/// `fresnel`, `roughness`, `method`, `reflection_scale` and `texture` are written only where
/// they differ from the default.
fn write_mirror(out: &mut String, header: &str, reflector: &Reflector, texture: Option<&PathBuf>) {
    table_header(out, header);
    line(out, format!("origin = {}", position(reflector.origin)));
    line(out, format!("u_edge = {}", vec3(reflector.u_edge)));
    line(out, format!("v_edge = {}", vec3(reflector.v_edge)));
    line(out, format!("alpha = {}", number(reflector.alpha)));
    if reflector.fresnel {
        line(out, "fresnel = true");
    }
    if reflector.roughness > 0.0 {
        line(out, format!("roughness = {}", number(reflector.roughness)));
    }
    if let Some(method) = reflector.method {
        let name = match method {
            ReflectionMethod::Stencil => "stencil",
            ReflectionMethod::Texture => "texture",
        };
        line(out, format!("method = {}", string(name)));
    }
    if let Some(scale) = reflector.reflection_scale {
        line(out, format!("reflection_scale = {}", number(scale)));
    }
    if let Some(texture) = texture {
        line(
            out,
            format!("texture = {}", string(&texture.to_string_lossy())),
        );
    }
}

/// Appends the `[meshes]` table, declaring each used file mesh under its name from
/// [`mesh_names`]; nothing when only the built-in teapot is used.
fn write_meshes(out: &mut String, scene: &Scene, names: &[(usize, String)]) {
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
        table_header(out, "[meshes]");
        declared.into_iter().for_each(|text| line(out, text));
    }
}

/// Appends one `[[object]]` table, naming its mesh by `names`; the scale is one number when
/// its three components are bit-for-bit equal.
fn write_object(out: &mut String, object: &Object, names: &[(usize, String)]) {
    // An index past the mesh list has no name; one the loader refuses says what went wrong.
    let mesh = names
        .iter()
        .find(|(index, _)| *index == object.mesh)
        .map_or_else(
            || format!("undefined_mesh_{}", object.mesh),
            |(_, n)| n.clone(),
        );
    let scale = object.scale;
    let uniform = scale.x.to_bits() == scale.y.to_bits() && scale.x.to_bits() == scale.z.to_bits();
    let material = &object.material;
    table_header(out, "[[object]]");
    line(out, format!("mesh = {}", string(&mesh)));
    line(out, format!("position = {}", position(object.position)));
    line(
        out,
        format!("rotation_degrees = {}", vec3(object.rotation_degrees)),
    );
    line(
        out,
        format!(
            "scale = {}",
            if uniform {
                number(scale.x)
            } else {
                vec3(scale)
            }
        ),
    );
    line(
        out,
        format!(
            "material = {{ base_color = {}, kd = {}, ks = {}, shininess = {} }}",
            vec3(material.base_color),
            number(material.kd),
            number(material.ks),
            number(material.shininess)
        ),
    );
    if let Some(jump) = &object.jump {
        line(
            out,
            format!(
                "jump = {{ base_y = {}, amplitude = {}, phase = {}{} }}",
                number(jump.base_y),
                number(jump.amplitude),
                number(jump.phase),
                if jump.enabled {
                    ""
                } else {
                    ", enabled = false"
                }
            ),
        );
    }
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
pub(super) fn number(x: f32) -> String {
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

/// A position, whose f64 digits round-trip (Debug writes the shortest that does).
fn position(p: glam::DVec3) -> String {
    let items: Vec<String> = p.to_array().iter().map(|x| format!("{x:?}")).collect();
    format!("[{}]", items.join(", "))
}

/// A TOML basic string.
pub(super) fn string(text: &str) -> String {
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
