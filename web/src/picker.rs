//! Scene files from the page's file picker (`#scene-file`): the scene's TOML and any meshes and
//! textures it names, picked together. What the scene names is looked up among the picked files
//! by file name, then among the page's own (the teapot, the ground texture, the cube), so a
//! shipped scene file loads alone and a scene of one's own brings its meshes with it.

use std::collections::HashMap;
use std::path::Path;

use planar_reflector::assets::Files;
use planar_reflector::scene::Scene;
use planar_reflector::Error;
use wasm_bindgen::JsCast;
use wasm_bindgen_futures::JsFuture;
use web_sys::{js_sys, HtmlInputElement};

use crate::files::Embedded;

/// The picked files by name.
pub struct Picked(HashMap<String, Vec<u8>>);

fn name_of(path: &Path) -> Option<&str> {
    path.file_name()?.to_str()
}

impl Files for Picked {
    fn is_file(&self, path: &Path) -> bool {
        name_of(path).is_some_and(|n| self.0.contains_key(n)) || Embedded.is_file(path)
    }

    fn read(&self, path: &Path, what: &str) -> planar_reflector::Result<Vec<u8>> {
        match name_of(path).and_then(|n| self.0.get(n)) {
            Some(bytes) => Ok(bytes.clone()),
            None => Embedded.read(path, what).map_err(|_| Error::Asset {
                path: path.to_path_buf(),
                message: format!("no such {what} file among the picked ones or the page's"),
            }),
        }
    }
}

/// The scene the picker holds now: its one `.toml` parsed against the picked files, and the
/// name to show for it.
pub async fn scene(input: &HtmlInputElement) -> Result<(Scene, Picked, String), String> {
    let list = input.files().ok_or("the file picker holds no files")?;
    let mut files = HashMap::new();
    for i in 0..list.length() {
        let Some(file) = list.item(i) else { continue };
        let buffer = JsFuture::from(file.array_buffer())
            .await
            .map_err(|_| format!("{}: cannot be read", file.name()))?;
        let bytes = js_sys::Uint8Array::new(&buffer.unchecked_into()).to_vec();
        files.insert(file.name(), bytes);
    }
    let mut scenes = files.keys().filter(|n| n.ends_with(".toml"));
    let (name, None) = (scenes.next().cloned(), scenes.next()) else {
        return Err("pick one scene file (.toml), with the meshes and textures it names".into());
    };
    let name = name.ok_or("pick a scene file (.toml), with the meshes and textures it names")?;
    let text =
        String::from_utf8(files[&name].clone()).map_err(|_| format!("{name}: not UTF-8 text"))?;
    let picked = Picked(files);
    let scene = planar_reflector::scene_file::parse_with(&text, Path::new(&name), &picked)
        .map_err(|e| e.to_string())?;
    Ok((scene, picked, name))
}
