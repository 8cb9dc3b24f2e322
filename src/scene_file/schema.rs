//! The file's shape, as serde reads it. Every value is `Spanned` so that a check after parsing
//! can point at it.

use std::collections::BTreeMap;
use std::fmt;

use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use toml::Spanned;

pub(super) type Field<T> = Option<Spanned<T>>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a scene table")]
pub(super) struct SceneFile {
    pub(super) clear_color: Field<[f32; 4]>,
    pub(super) camera: Field<CameraFile>,
    pub(super) light: Field<LightFile>,
    pub(super) reflector: Field<ReflectorFile>,
    pub(super) mirror: Option<Vec<Spanned<MirrorFile>>>,
    pub(super) meshes: Field<BTreeMap<String, Spanned<MeshFile>>>,
    pub(super) object: Option<Vec<Spanned<ObjectFile>>>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a camera table")]
pub(super) struct CameraFile {
    pub(super) eye: Field<[f64; 3]>,
    pub(super) look_at: Field<[f64; 3]>,
    pub(super) up: Field<[f32; 3]>,
    pub(super) fov_y_degrees: Field<f32>,
    pub(super) near: Field<f32>,
    pub(super) far: Field<f32>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a light table")]
pub(super) struct LightFile {
    pub(super) position: Field<[f64; 3]>,
    pub(super) emitted: Field<f32>,
    pub(super) ambient: Field<f32>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a reflector table")]
pub(super) struct ReflectorFile {
    pub(super) origin: Field<[f64; 3]>,
    pub(super) u_edge: Field<[f32; 3]>,
    pub(super) v_edge: Field<[f32; 3]>,
    pub(super) alpha: Field<f32>,
    pub(super) fresnel: Field<bool>,
    pub(super) roughness: Field<f32>,
    pub(super) method: Field<String>,
    pub(super) reflection_scale: Field<f32>,
    pub(super) texture: Field<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields, expecting = "a mirror table")]
pub(super) struct MirrorFile {
    pub(super) origin: Field<[f64; 3]>,
    pub(super) u_edge: Field<[f32; 3]>,
    pub(super) v_edge: Field<[f32; 3]>,
    pub(super) centre: Field<[f64; 3]>,
    pub(super) rotation_degrees: Field<[f32; 3]>,
    pub(super) size: Field<[f32; 2]>,
    pub(super) alpha: Field<f32>,
    pub(super) fresnel: Field<bool>,
    pub(super) roughness: Field<f32>,
    pub(super) method: Field<String>,
    pub(super) reflection_scale: Field<f32>,
    pub(super) texture: Field<String>,
}

/// `name = "path.obj"` or `name = { path = "path.obj", fit = true }`.
pub(super) struct MeshFile {
    pub(super) path: String,
    pub(super) fit: bool,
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
pub(super) struct ObjectFile {
    pub(super) mesh: Field<String>,
    pub(super) position: Field<[f64; 3]>,
    pub(super) rotation_degrees: Field<[f32; 3]>,
    pub(super) scale: Field<Scale>,
    pub(super) material: Field<MaterialFile>,
    pub(super) jump: Field<JumpFile>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a material table")]
pub(super) struct MaterialFile {
    pub(super) base_color: Field<[f32; 3]>,
    pub(super) kd: Field<f32>,
    pub(super) ks: Field<f32>,
    pub(super) shininess: Field<f32>,
}

#[derive(Default, Deserialize)]
#[serde(deny_unknown_fields, expecting = "a jump table")]
pub(super) struct JumpFile {
    pub(super) base_y: Field<f32>,
    pub(super) amplitude: Field<f32>,
    pub(super) phase: Field<f32>,
    pub(super) enabled: Field<bool>,
}

/// `scale = 0.5` (uniform) or `scale = [x, y, z]`.
pub(super) struct Scale(pub(super) [f32; 3]);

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
