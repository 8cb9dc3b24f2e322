//! The scene file's unit tests, and the helpers they share.

mod reading;
mod refusals;
mod writing;

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use super::parse;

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
