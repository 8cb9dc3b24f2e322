//! Loading the meshes and images a scene draws: OBJ files through tobj, PNG and JPEG through
//! `image`. The project's own assets live in `assets/`; `--mesh` and `--texture` load any other.

use std::path::{Path, PathBuf};

use glam::Vec3;
use image::RgbaImage;

use crate::gpu_data::MeshVertex;
use crate::scene::{MeshSource, Scene};
use crate::teapot::Mesh;
use crate::{Error, Result};

/// `assets/` of this crate.
pub fn asset_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets")
}

pub fn default_mesh_path() -> PathBuf {
    asset_dir().join("teapot.obj")
}

pub fn default_texture_path() -> PathBuf {
    asset_dir().join("ground.png")
}

/// Where a scene's files come from: the file system ([`FileSystem`]), or the files a web page
/// carries. Paths are as the scene names them (absolute, or resolved against its folder).
pub trait Files {
    /// Whether `path` names a file.
    fn is_file(&self, path: &Path) -> bool;
    /// The bytes of the file at `path`, a `what` (mesh, texture); an error names the file.
    fn read(&self, path: &Path, what: &str) -> Result<Vec<u8>>;
}

/// The process's file system.
pub struct FileSystem;

impl Files for FileSystem {
    fn is_file(&self, path: &Path) -> bool {
        path.is_file()
    }

    fn read(&self, path: &Path, what: &str) -> Result<Vec<u8>> {
        if !path.is_file() {
            return Err(Error::asset(path, format!("no such {what} file")));
        }
        std::fs::read(path).map_err(|err| Error::asset(path, err))
    }
}

/// Loads every object of an OBJ file into one indexed mesh. Faces are triangulated; where the
/// file has no normals (or not one per position), smooth normals are computed, each the
/// area-weighted sum of the adjacent faces' normals.
pub fn load_mesh(path: &Path) -> Result<Mesh> {
    mesh_from_obj(path, &FileSystem.read(path, "mesh")?)
}

/// The mesh of the OBJ text `bytes`, read from `path` (named in errors), as [`load_mesh`].
pub fn mesh_from_obj(path: &Path, bytes: &[u8]) -> Result<Mesh> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    // Materials are not used: the scene's Blinn-Phong material shades every mesh.
    let no_materials = |_: &Path| Err(tobj::LoadError::OpenFileFailed);
    let (models, _) = tobj::load_obj_buf(&mut std::io::Cursor::new(bytes), &options, no_materials)
        .map_err(|err| Error::asset(path, format!("not a readable OBJ file ({err})")))?;
    let mut mesh = Mesh::default();
    for model in models {
        let m = &model.mesh;
        let base = mesh.vertices.len() as u32;
        let count = m.positions.len() / 3;
        let has_normals = m.normals.len() == m.positions.len();
        for i in 0..count {
            let position = [
                m.positions[3 * i],
                m.positions[3 * i + 1],
                m.positions[3 * i + 2],
            ];
            let normal = if has_normals {
                [m.normals[3 * i], m.normals[3 * i + 1], m.normals[3 * i + 2]]
            } else {
                [0.0; 3]
            };
            mesh.vertices.push(MeshVertex { position, normal });
        }
        if m.indices.iter().any(|&i| i as usize >= count) {
            return Err(Error::asset(
                path,
                "a face refers to a vertex the file lacks",
            ));
        }
        mesh.indices.extend(m.indices.iter().map(|&i| base + i));
        if !has_normals {
            compute_smooth_normals(&mut mesh, base as usize);
        }
    }
    if mesh.indices.is_empty() {
        return Err(Error::asset(path, "the OBJ file has no faces"));
    }
    let finite = mesh
        .vertices
        .iter()
        .all(|v| v.position.iter().chain(&v.normal).all(|c| c.is_finite()));
    if !finite {
        return Err(Error::asset(
            path,
            "the OBJ file has non-finite coordinates",
        ));
    }
    Ok(mesh)
}

/// Area-weighted vertex normals for the vertices from `first` on.
fn compute_smooth_normals(mesh: &mut Mesh, first: usize) {
    let mut sums = vec![Vec3::ZERO; mesh.vertices.len() - first];
    for t in mesh.indices.chunks_exact(3) {
        if (t[0] as usize) < first {
            continue;
        }
        let p = |i: u32| Vec3::from_array(mesh.vertices[i as usize].position);
        // The cross product's length is twice the area: the weight comes for free.
        let face = (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0]));
        for &i in t {
            sums[i as usize - first] += face;
        }
    }
    for (vertex, sum) in mesh.vertices[first..].iter_mut().zip(sums) {
        vertex.normal = sum.normalize_or(Vec3::Y).to_array();
    }
}

/// What a scene draws with, loaded once: one mesh per entry of `Scene::meshes` (shared by every
/// object that names it) and the ground texture.
#[derive(Clone, Debug)]
pub struct SceneAssets {
    pub meshes: Vec<Mesh>,
    /// The mirrors' distinct textures, in the order of [`Scene::mirror_textures`]: the first is
    /// the first mirror's.
    pub textures: Vec<RgbaImage>,
}

impl SceneAssets {
    /// Every mesh of `scene` that is the teapot tessellated at `level` instead (10 is the
    /// committed mesh).
    pub fn tessellate_teapot(&mut self, scene: &crate::scene::Scene, level: u32) {
        for (source, mesh) in scene.meshes.iter().zip(&mut self.meshes) {
            if *source == crate::scene::MeshSource::Teapot {
                *mesh = crate::teapot::tessellate(level);
            }
        }
    }

    pub fn load(scene: &Scene) -> Result<SceneAssets> {
        SceneAssets::load_from(scene, &FileSystem)
    }

    /// The assets of `scene`, its files read from `files`.
    pub fn load_from(scene: &Scene, files: &dyn Files) -> Result<SceneAssets> {
        let mesh = |path: &Path| mesh_from_obj(path, &files.read(path, "mesh")?);
        let mut teapot: Option<Mesh> = None;
        let mut load_teapot = || -> Result<Mesh> {
            if teapot.is_none() {
                teapot = Some(mesh(&default_mesh_path())?);
            }
            Ok(teapot.clone().expect("loaded above"))
        };
        let mut meshes = Vec::with_capacity(scene.meshes.len());
        for source in &scene.meshes {
            meshes.push(match source {
                MeshSource::Teapot => load_teapot()?,
                MeshSource::File { path, fit } => {
                    let mut loaded = mesh(path)?;
                    if *fit {
                        fit_to(&mut loaded, &bounds(&load_teapot()?));
                    }
                    loaded
                }
            });
        }
        if let Some(object) = scene.objects.iter().find(|o| o.mesh >= meshes.len()) {
            return Err(Error::InvalidArgument(format!(
                "an object names mesh {} of a scene with {} meshes",
                object.mesh,
                meshes.len()
            )));
        }
        let mut textures = Vec::new();
        for path in scene.mirror_textures().0 {
            let path = path.cloned().unwrap_or_else(default_texture_path);
            textures.push(texture_from_bytes(&path, &files.read(&path, "texture")?)?);
        }
        Ok(SceneAssets { meshes, textures })
    }
}

/// A mesh's axis-aligned bounds, (min, max).
pub fn bounds(mesh: &Mesh) -> (Vec3, Vec3) {
    mesh.vertices.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), v| {
            let p = Vec3::from_array(v.position);
            (lo.min(p), hi.max(p))
        },
    )
}

/// Scales `mesh` uniformly and moves it so that its bounds sit where `target` does: the same
/// largest extent and the same bottom centre. Uniform scaling keeps the normals as they are.
pub fn fit_to(mesh: &mut Mesh, target: &(Vec3, Vec3)) {
    let (lo, hi) = bounds(mesh);
    let extent = (hi - lo).max_element();
    // Also refuses NaN: a mesh of one point, or none, has nothing to scale.
    if extent.is_nan() || extent <= 0.0 {
        return;
    }
    let scale = (target.1 - target.0).max_element() / extent;
    let bottom = |(lo, hi): (Vec3, Vec3)| Vec3::new((lo.x + hi.x) / 2.0, lo.y, (lo.z + hi.z) / 2.0);
    let (from, to) = (bottom((lo, hi)), bottom(*target));
    for v in &mut mesh.vertices {
        let p = (Vec3::from_array(v.position) - from) * scale + to;
        v.position = p.to_array();
    }
}

/// Loads a PNG or JPEG as 8-bit RGBA.
pub fn load_texture(path: &Path) -> Result<RgbaImage> {
    texture_from_bytes(path, &FileSystem.read(path, "texture")?)
}

/// The PNG or JPEG `bytes`, read from `path` (named in errors), as 8-bit RGBA.
pub fn texture_from_bytes(path: &Path, bytes: &[u8]) -> Result<RgbaImage> {
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .map_err(|err| Error::asset(path, err))?;
    match reader.format() {
        Some(image::ImageFormat::Png | image::ImageFormat::Jpeg) => {}
        _ => {
            return Err(Error::asset(
                path,
                "unsupported texture format; use a PNG or JPEG file",
            ))
        }
    }
    let image = reader
        .decode()
        .map_err(|err| Error::asset(path, format!("cannot decode the image ({err})")))?;
    if image.width() == 0 || image.height() == 0 {
        return Err(Error::asset(path, "the image is empty"));
    }
    Ok(image.to_rgba8())
}

/// `texture` scaled down (aspect kept, a triangle filter) so that neither side exceeds
/// `max_side`, the device's largest 2D image, with a log line; as it is where it fits. Sampled
/// over the ground quad, the detail lost is below what a texel a pixel could show anyway.
pub fn fit_texture(texture: &RgbaImage, max_side: u32) -> std::borrow::Cow<'_, RgbaImage> {
    if texture.width() <= max_side && texture.height() <= max_side {
        return std::borrow::Cow::Borrowed(texture);
    }
    let scale = max_side as f64 / texture.width().max(texture.height()) as f64;
    let side = |v: u32| ((v as f64 * scale).floor() as u32).clamp(1, max_side);
    let (w, h) = (side(texture.width()), side(texture.height()));
    log::info!(
        "the ground texture is {}x{}, larger than this device's {max_side}: scaled to {w}x{h}",
        texture.width(),
        texture.height()
    );
    std::borrow::Cow::Owned(image::imageops::resize(
        texture,
        w,
        h,
        image::imageops::FilterType::Triangle,
    ))
}

/// The texture's RGBA bytes with the rows in reverse order: textures are uploaded flipped in y,
/// as the seed does, so that uv (0, 0) is the image's bottom-left corner.
pub fn rows_bottom_up(texture: &RgbaImage) -> Vec<u8> {
    let row = texture.width() as usize * 4;
    texture
        .as_raw()
        .chunks_exact(row)
        .rev()
        .flatten()
        .copied()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::temp_folder::TempFolder;

    /// A file of `content` in a folder of its own, both removed when the guard is dropped.
    fn temp_file(name: &str, content: &[u8]) -> (TempFolder, PathBuf) {
        let dir = TempFolder::new("assets");
        let path = dir.join(name);
        std::fs::write(&path, content).unwrap();
        (dir, path)
    }

    #[test]
    fn computes_normals_when_the_file_has_none() {
        let (_dir, path) = temp_file(
            "quad.obj",
            b"v 0 0 0\nv 1 0 0\nv 1 0 -1\nv 0 0 -1\nf 1 2 3 4\n",
        );
        let mesh = load_mesh(&path).unwrap();
        assert_eq!(mesh.indices.len(), 6);
        for v in &mesh.vertices {
            assert_eq!(v.normal, [0.0, 1.0, 0.0]);
        }
    }

    #[test]
    fn the_committed_teapot_loads_with_its_normals() {
        let mesh = load_mesh(&default_mesh_path()).unwrap();
        assert_eq!(mesh.indices.len() / 3, 6320);
    }

    #[test]
    fn fit_puts_a_mesh_where_the_teapot_sits() {
        let (_dir, path) = temp_file(
            "big-quad.obj",
            b"v 100 50 0\nv 300 50 0\nv 300 50 -20\nv 100 50 -20\nf 1 2 3 4\n",
        );
        let mut mesh = load_mesh(&path).unwrap();
        let teapot = bounds(&load_mesh(&default_mesh_path()).unwrap());
        fit_to(&mut mesh, &teapot);
        let (lo, hi) = bounds(&mesh);
        let size = (teapot.1 - teapot.0).max_element();
        assert!(((hi - lo).max_element() - size).abs() < 1e-4);
        assert!((lo.y - teapot.0.y).abs() < 1e-5);
        assert!(((lo.x + hi.x) - (teapot.0.x + teapot.1.x)).abs() < 1e-4);
    }

    #[test]
    fn the_seed_scene_loads_one_teapot_and_the_marble() {
        let assets = SceneAssets::load(&Scene::default()).unwrap();
        assert_eq!(assets.meshes.len(), 1);
        assert_eq!(assets.meshes[0].indices.len() / 3, 6320);
        let mut scene = Scene::default();
        scene.objects[0].mesh = 3;
        assert!(SceneAssets::load(&scene).is_err());
    }

    #[test]
    fn bad_files_are_errors_not_panics() {
        let missing = load_mesh(Path::new("/nonexistent/teapot.obj")).unwrap_err();
        assert!(missing.to_string().contains("no such mesh file"));
        let (_g, garbage) = temp_file("garbage.obj", b"f 1 2 3\n");
        assert!(load_mesh(&garbage).is_err());
        let (_n, not_png) = temp_file("fake.png", b"this is not an image");
        let err = load_texture(&not_png).unwrap_err().to_string();
        assert!(err.contains("fake.png"), "{err}");
        let (_t, truncated) = temp_file("truncated.png", &b"\x89PNG\r\n\x1a\n\0\0\0\rIHDR"[..]);
        assert!(load_texture(&truncated).is_err());
    }
}
