//! The scene file's unit tests, and the helpers they share.

mod reading;
mod refusals;
mod writing;

use std::path::{Path, PathBuf};

use super::parse;
use crate::temp_folder::TempFolder;

/// A fresh folder, removed when dropped.
fn temp_folder(name: &str) -> TempFolder {
    TempFolder::new(&format!("scene-file-{name}"))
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
