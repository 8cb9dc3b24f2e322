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
//! fresnel = false                # true: the reflection's weight follows Schlick's Fresnel
//!                                # approximation with F0 = 1 − alpha (alpha: straight on)
//! roughness = 0.0                # in [0, 1]: the reflection's glossy blur (crate::gloss);
//!                                # drawn by the texture method only
//! method = "texture"             # "stencil" or "texture"; absent: the frame's --method
//! reflection_scale = 0.5         # the texture method's target, of the frame's size, in
//!                                # [0.25, 1]; absent: the frame's --reflection-scale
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
//!
//! [`Object::seed_teapot`]: crate::scene::Object::seed_teapot
//! [`MAX_TEAPOTS`]: crate::scene::MAX_TEAPOTS

mod location;
mod schema;
#[cfg(test)]
mod tests;
mod validate;
mod write;

use std::path::Path;

use crate::scene::Scene;
use crate::{Error, Result};

use location::Checker;
use schema::SceneFile;

pub use write::to_toml;

/// The predefined mesh name: the built-in Utah teapot,
/// [`MeshSource::Teapot`](crate::scene::MeshSource::Teapot).
pub const TEAPOT: &str = "teapot";

/// Reads a scene file; see the module documentation for its fields.
pub fn load(path: &Path) -> Result<Scene> {
    let text = std::fs::read_to_string(path).map_err(|error| Error::Io {
        path: path.to_path_buf(),
        error,
    })?;
    parse(&text, path)
}

/// Parses the text of a scene file. `path` names the file in errors, and its folder is the one
/// relative mesh and texture paths are resolved against.
pub fn parse(text: &str, path: &Path) -> Result<Scene> {
    parse_with(text, path, &crate::assets::FileSystem)
}

/// As [`parse`], the mesh and texture files the scene names looked for in `files` (a web page's
/// own files) instead of the file system.
pub fn parse_with(text: &str, path: &Path, files: &dyn crate::assets::Files) -> Result<Scene> {
    let checker = Checker { path, text, files };
    let file: SceneFile =
        toml::from_str(text).map_err(|err| checker.error(err.span(), err.message()))?;
    checker.scene(file)
}
