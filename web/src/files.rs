//! The files the page carries: the teapot, the ground texture and the shipped scenes with the
//! mesh they name, compiled into the module (a `file://` page can fetch nothing).

use std::path::Path;

use planar_reflector::assets::Files;
use planar_reflector::scene::Scene;
use planar_reflector::Error;

/// By file name: the scenes name `cube.obj` beside them, the defaults `teapot.obj` and
/// `ground.png` in `assets/`.
const FILES: [(&str, &[u8]); 3] = [
    ("teapot.obj", include_bytes!("../../assets/teapot.obj")),
    ("ground.png", include_bytes!("../../assets/ground.png")),
    ("cube.obj", include_bytes!("../../assets/scenes/cube.obj")),
];

/// The shipped scenes by name (`?scene=NAME`); `seed` is the seed's own.
pub const SCENES: [(&str, &str); 8] = [
    (
        "wall-mirror",
        include_str!("../../assets/scenes/wall-mirror.toml"),
    ),
    (
        "facing-mirrors",
        include_str!("../../assets/scenes/facing-mirrors.toml"),
    ),
    (
        "floor-and-wall",
        include_str!("../../assets/scenes/floor-and-wall.toml"),
    ),
    ("grid", include_str!("../../assets/scenes/grid.toml")),
    ("mixed", include_str!("../../assets/scenes/mixed.toml")),
    ("pillar", include_str!("../../assets/scenes/pillar.toml")),
    (
        "rough-floor-sharp-wall",
        include_str!("../../assets/scenes/rough-floor-sharp-wall.toml"),
    ),
    (
        "rough-facing-mirrors",
        include_str!("../../assets/scenes/rough-facing-mirrors.toml"),
    ),
];

/// The page's own files, looked up by name.
pub struct Embedded;

fn find(path: &Path) -> Option<&'static [u8]> {
    let name = path.file_name()?.to_str()?;
    FILES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, bytes)| *bytes)
}

impl Files for Embedded {
    fn is_file(&self, path: &Path) -> bool {
        find(path).is_some()
    }

    fn read(&self, path: &Path, what: &str) -> planar_reflector::Result<Vec<u8>> {
        find(path).map(<[u8]>::to_vec).ok_or_else(|| Error::Asset {
            path: path.to_path_buf(),
            message: format!("no such {what} file in the page"),
        })
    }
}

/// The scene `name` names: the seed's, or a shipped scene file parsed against the page's files.
pub fn scene(name: &str) -> planar_reflector::Result<Scene> {
    if name == "seed" {
        return Ok(Scene::default());
    }
    let (_, text) = SCENES.iter().find(|(n, _)| *n == name).ok_or_else(|| {
        let names: Vec<&str> = SCENES.iter().map(|(n, _)| *n).collect();
        Error::InvalidArgument(format!(
            "no scene {name:?}: seed or one of {}",
            names.join(", ")
        ))
    })?;
    let path = format!("assets/scenes/{name}.toml");
    planar_reflector::scene_file::parse_with(text, Path::new(&path), &Embedded)
}
