//! Writing files so that a failure never leaves a half-written output: write a temporary file in
//! the destination's folder, then rename it over the destination (atomic on one file system).

use std::path::Path;

use image::RgbaImage;

use crate::{Error, Result};

/// Writes `image` as PNG to `path` through a temporary file and a rename.
pub fn write_png(path: &Path, image: &RgbaImage) -> Result<()> {
    require_png(path)?;
    let mut bytes = Vec::new();
    image
        .write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .map_err(|err| Error::asset(path, format!("cannot encode PNG ({err})")))?;
    write_atomically(path, &bytes)
}

/// Refuses a path whose extension is not `.png` (checked before any work is done).
pub fn require_png(path: &Path) -> Result<()> {
    let is_png = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if is_png {
        Ok(())
    } else {
        Err(Error::InvalidArgument(format!(
            "{}: the output must be a .png file",
            path.display()
        )))
    }
}

/// Writes `bytes` to `path` through a temporary file next to it and a rename.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let io = |error| Error::Io {
        path: path.to_path_buf(),
        error,
    };
    let dir = match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(Error::asset(path, "the output folder does not exist"));
    }
    let file_name = path
        .file_name()
        .ok_or_else(|| Error::asset(path, "not a file path"))?;
    let temporary = dir.join(format!(
        ".{}.{}.tmp",
        file_name.to_string_lossy(),
        std::process::id()
    ));
    let result = std::fs::write(&temporary, bytes).and_then(|()| std::fs::rename(&temporary, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    result.map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_png_and_leaves_no_temporary() {
        let dir = crate::temp_folder::TempFolder::new("output");
        let path = dir.join("frame.png");
        write_png(&path, &RgbaImage::new(3, 2)).unwrap();
        assert_eq!(image::open(&path).unwrap().width(), 3);
        let leftovers: Vec<_> = std::fs::read_dir(&*dir)
            .unwrap()
            .filter(|e| {
                e.as_ref()
                    .unwrap()
                    .file_name()
                    .to_string_lossy()
                    .ends_with(".tmp")
            })
            .collect();
        assert!(leftovers.is_empty());
    }

    #[test]
    fn refuses_a_missing_folder_and_a_wrong_extension() {
        let err = write_png(
            Path::new("/nonexistent/dir/frame.png"),
            &RgbaImage::new(1, 1),
        );
        assert!(err.unwrap_err().to_string().contains("does not exist"));
        let err = write_png(Path::new("frame.jpg"), &RgbaImage::new(1, 1));
        assert!(err.unwrap_err().to_string().contains(".png"));
    }
}
